// Joining the observed prefix to each predicted future. The sampler returns every repetition's own
// reconstruction of the first P frames too; its future continues that reconstruction, not the observed
// motion. Replacing the first P frames by the observed ones therefore leaves a step at frame P as large
// as the reconstruction's error (for the built-in model 2-5x the motion's own step). The join moves
// the future's pose by the difference at frame P - 1 and fades that shift out over a few frames, so
// frame P continues frame P - 1 and later frames are the model's own.
#pragma once
#include <span>

namespace mdmp {

// `mdmp predict --prefix-fade`'s default: 2 s at 20 fps (chosen on the validation split, docs/sampling.md).
inline constexpr int default_prefix_fade_frames = 40;

struct prefix_join {
    int prefix = 0;         // P: frames < P are replaced by the observed ones
    int fade_frames = 0;    // the shift falls linearly from 1 at frame P to 0 at frame P + fade_frames; 0: no shift
    int channel_begin = 0;  // the pose channels [begin, end) that are shifted (HumanML3D: root height,
    int channel_end = 0;    // joint positions and rotations; its velocities and contacts are left alone)
};

// The pose channels of a representation: "hml_vec" [3, 193), "xyz" every channel; others none.
prefix_join pose_channels_join(const char * representation, int feats, int prefix, int fade_frames);

// features: [reps, frames, feats], the sampled futures (not normalised), changed in place.
// observed: [>= prefix, feats] in the same units.
void join_observed_prefix(std::span<float> features, int reps, int frames, int feats, std::span<const float> observed, const prefix_join & j);

} // namespace mdmp
