// The script's timeline, expanded into one cue per output frame: which clip frame every panel shows
// (fractional in slow motion), whether a panel shows a denoising step instead, and the caption. Pure and
// deterministic, so a resumed render and a sharded one cut the same frames.
//
//   std::vector<frame_cue> cues = expand_timeline(s, 196, {50, 50, 0});   // 196 clip frames; steps per panel
#pragma once
#include "script/script.h"

#include <string>
#include <vector>

namespace mdmp::script {

struct frame_cue {
    double clip_frame = 0;     // the shared clip time in frames; each panel clamps it to its own clip
    int denoise_panel = -1;    // >= 0: this panel shows x̂0 of sampler step `step` of repetition `rep`
    int step = 0, steps = 0, rep = 0;
    std::string caption{};       // "" : none
};

// `clip_frames`: frames of the longest panel clip; `steps_of_panel[i]`: sampler steps recorded for panel
// i's input (0: none). Throws mdmp::error naming the script and the directive's pointer (a play range
// past the clip, a denoise of a panel with no steps, more than max_output_frames frames).
std::vector<frame_cue> expand_timeline(const script & s, int clip_frames, const std::vector<int> & steps_of_panel);

// The overlay caption at a time of the video ("" when none is shown).
std::string caption_at(const script & s, double t_s);

} // namespace mdmp::script
