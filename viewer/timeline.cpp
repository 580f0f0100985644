#include "viewer/timeline.h"

#include <algorithm>
#include <cmath>

namespace mdmp::viewer {

int last_frame(const timeline_state & t) { return std::max(t.frames - 1, 0); }

int loop_last(const timeline_state & t) {
    const int e = t.loop_end < 0 ? last_frame(t) : std::min(t.loop_end, last_frame(t));
    return std::max(e, loop_first(t));
}

int loop_first(const timeline_state & t) { return std::clamp(t.loop_begin, 0, last_frame(t)); }

void set_clip(timeline_state & t, int frames, int prefix, float fps) {
    t.frames = std::max(frames, 0);
    t.prefix = std::clamp(prefix, 0, t.frames);
    t.fps = fps > 0 ? fps : 20;
    t.frame = std::clamp(t.frame, 0, last_frame(t));
    clear_loop_marks(t);
    t.carry_s = 0;
}

void advance(timeline_state & t, double dt_s) {
    if (!t.playing || t.frames <= 0 || !(dt_s > 0)) return;
    // Whole frames from the accumulated time; the remainder stays in carry_s. A frame lasts exactly
    // 1 / (fps * speed) seconds, so the frames shown depend only on the total time, not on its split.
    const double frame_s = 1.0 / (double(t.fps) * double(t.speed));
    t.carry_s += dt_s;
    const double whole = std::floor(t.carry_s / frame_s + 1e-9);
    if (whole <= 0) return;
    t.carry_s = std::max(t.carry_s - whole * frame_s, 0.0);
    const long long n = (long long)whole;
    if (t.loop) {
        const int a = loop_first(t), b = loop_last(t), len = b - a + 1;
        // Outside the range (scrubbed away): playback jumps into it first.
        const long long from = (t.frame < a || t.frame > b) ? a - 1 : t.frame;
        t.frame = a + int(((from - a + n) % len + len) % len);
        return;
    }
    const long long f = t.frame + n;
    if (f >= last_frame(t)) {
        t.frame = last_frame(t);
        t.playing = false;
        t.carry_s = 0;
    } else {
        t.frame = int(f);
    }
}

void step(timeline_state & t, int n) {
    t.playing = false;
    t.carry_s = 0;
    t.frame = std::clamp(t.frame + n, 0, last_frame(t));
}

void home(timeline_state & t) { scrub(t, t.loop ? loop_first(t) : 0); }
void end(timeline_state & t) { scrub(t, t.loop ? loop_last(t) : last_frame(t)); }

void scrub(timeline_state & t, int frame) {
    t.frame = std::clamp(frame, 0, last_frame(t));
    t.carry_s = 0;
}

void toggle_play(timeline_state & t) {
    if (!t.playing && !t.loop && t.frame >= last_frame(t)) t.frame = 0;
    t.playing = !t.playing;
    t.carry_s = 0;
}

void set_speed(timeline_state & t, float speed) {
    if (!std::isfinite(speed)) return;
    t.speed = std::clamp(speed, min_speed, max_speed);
}

void set_loop_begin(timeline_state & t) {
    t.loop_begin = t.frame;
    if (loop_last(t) < t.frame || (t.loop_end >= 0 && t.loop_end < t.frame)) t.loop_end = t.frame;
}

void set_loop_end(timeline_state & t) {
    t.loop_end = t.frame;
    if (t.loop_begin > t.frame) t.loop_begin = t.frame;
}

void clear_loop_marks(timeline_state & t) {
    t.loop_begin = 0;
    t.loop_end = -1;
}

} // namespace mdmp::viewer
