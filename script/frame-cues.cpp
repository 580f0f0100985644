#include "script/frame-cues.h"

#include "engine/core/error.h"
#include "script/script-json.h"

#include <algorithm>
#include <cmath>

namespace mdmp::script {

std::string caption_at(const script & s, double t) {
    for (const caption_spec & c : s.captions)
        if (t >= c.from_s && t < c.to_s) return c.text;
    return "";
}

std::vector<frame_cue> expand_timeline(const script & s, int clip_frames, const std::vector<int> & steps_of_panel) {
    if (clip_frames < 1) fail("%s: the inputs have no frames to show", s.file.c_str());
    const int last = clip_frames - 1;
    std::vector<directive> timeline = s.timeline;
    if (timeline.empty()) timeline.push_back({.what = directive::kind::play, .pointer = "/timeline"});
    std::vector<frame_cue> cues;
    double current = 0;
    auto push = [&](frame_cue c, const directive & d) {
        if ((long long)cues.size() >= max_output_frames)
            fail("%s: %s: the timeline makes more than %lld frames", s.file.c_str(), d.pointer.c_str(), max_output_frames);
        const double t = double(cues.size()) / double(s.fps);
        c.caption = d.caption.empty() ? caption_at(s, t) : d.caption;
        cues.push_back(std::move(c));
    };
    for (const directive & d : timeline) {
        switch (d.what) {
        case directive::kind::play: {
            const int to = d.to < 0 ? last : d.to;
            if (d.from > last) fail("%s: %s/play/from: frame %d is past the last frame of the inputs (%d)", s.file.c_str(), d.pointer.c_str(), d.from, last);
            if (to > last) fail("%s: %s/play/to: frame %d is past the last frame of the inputs (%d)", s.file.c_str(), d.pointer.c_str(), to, last);
            const long long n = (long long)std::floor(double(to - d.from) / d.speed + 1e-9) + 1;
            for (long long k = 0; k < n; ++k) {
                current = std::min(double(to), double(d.from) + double(k) * d.speed);
                push({.clip_frame = current}, d);
            }
            break;
        }
        case directive::kind::hold: {
            const long long n = d.frames > 0 ? d.frames : std::max<long long>(1, std::llround(d.seconds * double(s.fps)));
            for (long long k = 0; k < n; ++k) push({.clip_frame = current}, d);
            break;
        }
        case directive::kind::denoise: {
            const int steps = d.panel < int(steps_of_panel.size()) ? steps_of_panel[size_t(d.panel)] : 0;
            if (steps <= 0) fail("%s: %s/panel: panel %d's input has no denoising steps", s.file.c_str(), d.pointer.c_str(), d.panel);
            if (d.frame > last) fail("%s: %s/frame: frame %d is past the last frame of the inputs (%d)", s.file.c_str(), d.pointer.c_str(), d.frame, last);
            if (d.frame >= 0) current = d.frame;
            for (int st = 0; st < steps; ++st)
                for (int k = 0; k < d.frames_per_step; ++k) push({.clip_frame = current, .denoise_panel = d.panel, .step = st, .steps = steps, .rep = d.rep}, d);
            break;
        }
        }
    }
    return cues;
}

} // namespace mdmp::script
