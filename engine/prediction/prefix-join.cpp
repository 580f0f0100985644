#include "engine/prediction/prefix-join.h"

#include "engine/core/error.h"
#include "engine/motion/humanml.h"

#include <algorithm>
#include <cstring>
#include <string_view>
#include <vector>

namespace mdmp {

prefix_join pose_channels_join(const char * representation, int feats, int prefix, int fade_frames) {
    prefix_join j;
    j.prefix = prefix;
    j.fade_frames = fade_frames;
    const std::string_view r = representation;
    if (r == "hml_vec" && feats == humanml::n_feats) {
        j.channel_begin = humanml::ric_begin - 1; // root height, then joint positions and rotations
        j.channel_end = humanml::vel_begin;
    } else if (r == "xyz") {
        j.channel_end = feats;
    }
    return j;
}

void join_observed_prefix(std::span<float> features, int reps, int frames, int feats, std::span<const float> observed, const prefix_join & j) {
    const int P = j.prefix;
    if (reps < 0 || frames < 1 || feats < 1 || features.size() != size_t(reps) * frames * feats)
        fail("prefix join: expected [%d, %d, %d] features, got %zu values", reps, frames, feats, features.size());
    if (P < 1 || P > frames || observed.size() < size_t(P) * feats) fail("prefix join: a prefix of %d frames needs %d observed frames", P, P);
    if (j.fade_frames < 0) fail("prefix join: fade of %d frames is negative", j.fade_frames);
    const int c0 = std::clamp(j.channel_begin, 0, feats), c1 = std::clamp(j.channel_end, c0, feats);
    std::vector<float> shift(size_t(feats), 0.0f);
    for (int k = 0; k < reps; ++k) {
        float * rep = features.data() + size_t(k) * frames * feats;
        const float * own_last = rep + size_t(P - 1) * feats;
        const float * obs_last = observed.data() + size_t(P - 1) * feats;
        for (int c = c0; c < c1; ++c) shift[c] = obs_last[c] - own_last[c];
        std::memcpy(rep, observed.data(), size_t(P) * feats * sizeof(float));
        const int end = std::min(frames, P + j.fade_frames);
        for (int f = P; f < end; ++f) {
            const float w = 1.0f - float(f - P) / float(j.fade_frames);
            float * row = rep + size_t(f) * feats;
            for (int c = c0; c < c1; ++c) row[c] += w * shift[c];
        }
    }
}

} // namespace mdmp
