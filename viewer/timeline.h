// Frame-exact playback over viewer_state::timeline (viewer/viewer-state.h). Real time is turned into whole
// frames at fps x speed; the remainder is carried, so any split of dt gives the same frames and nothing
// drifts at any speed.
//
//   timeline_state & t = state.timeline;
//   set_clip(t, clip.frames, clip.r.prefix_frames, clip.r.fps);  // on open / new results (keeps the frame if it fits)
//   advance(t, io.DeltaTime);                                     // once per UI frame
//   if (key == RIGHT) step(t, +1);   if (key == '[') set_loop_begin(t);   scrub(t, slider_frame);
#pragma once
#include "viewer/viewer-state.h"

namespace mdmp::viewer {

inline constexpr float min_speed = 0.1f, max_speed = 4.0f;

// A new clip: frames, prefix and rate; the frame is clamped into it, the loop range reset to the whole clip.
void set_clip(timeline_state & t, int frames, int prefix, float fps);

// Plays dt_s seconds of real time (no-op when paused or empty). Looping wraps inside [loop_begin, loop_end];
// not looping, playback stops (playing = false) on the last frame.
void advance(timeline_state & t, double dt_s);

// Moves by n frames (pauses, drops the carry), clamped to the clip; does not wrap.
void step(timeline_state & t, int n);
void home(timeline_state & t);   // frame 0 (or loop_begin when looping inside a range)
void end(timeline_state & t);    // the last frame (or loop_end)
void scrub(timeline_state & t, int frame); // jumps (clamped), drops the carry, keeps playing/paused
void toggle_play(timeline_state & t);      // at the end of a non-looping clip, play restarts from the start
void set_speed(timeline_state & t, float speed); // clamped to [min_speed, max_speed]

// Loop marks at the current frame ('[' and ']'); a begin after the end (or an end before the begin) moves
// the other mark to the same frame, so the range stays valid. clear_loop_marks: the whole clip.
void set_loop_begin(timeline_state & t);
void set_loop_end(timeline_state & t);
void clear_loop_marks(timeline_state & t);

// The inclusive range played: [loop_begin, loop_end] resolved (-1 -> the last frame) and clamped.
int loop_first(const timeline_state & t);
int loop_last(const timeline_state & t);
int last_frame(const timeline_state & t); // frames - 1 (0 when empty)

} // namespace mdmp::viewer
