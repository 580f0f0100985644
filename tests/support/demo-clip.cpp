#include "tests/support/demo-clip.h"

#include "engine/motion/bvh.h"
#include "engine/motion/retarget.h"
#include "engine/motion/skeleton.h"
#include "engine/prediction/uncertainty.h"

#include <cmath>
#include <exception>
#include <numbers>

namespace mdmp::render {

namespace {

constexpr int J = skeleton::n_joints;

// A stylised walk along +z, 1.1 m/s, from the rest-pose directions (metres, Y up, feet at y = 0).
std::vector<float> procedural_walk(int frames, float fps) {
    static const float len[J] = {0, 0.1f, 0.1f, 0.12f, 0.38f, 0.38f, 0.13f, 0.4f, 0.4f, 0.06f, 0.13f, 0.13f,
                                 0.2f, 0.08f, 0.08f, 0.12f, 0.11f, 0.11f, 0.27f, 0.27f, 0.25f, 0.25f};
    std::vector<float> out(size_t(frames) * J * 3);
    for (int f = 0; f < frames; ++f) {
        const float t = float(f) / fps, ph = t * 2 * std::numbers::pi_v<float> * 0.9f;
        float p[J][3];
        for (int j = 0; j < J; ++j) {
            const int par = skeleton::parents[size_t(j)];
            float d[3] = {skeleton::raw_offsets[size_t(j)][0], skeleton::raw_offsets[size_t(j)][1], skeleton::raw_offsets[size_t(j)][2]};
            // swing legs and arms about x
            float swing = 0;
            using namespace skeleton;
            if (j == l_knee || j == l_ankle) swing = 0.45f * std::sin(ph);
            if (j == r_knee || j == r_ankle) swing = -0.45f * std::sin(ph);
            if (j == l_elbow || j == l_wrist) swing = -0.35f * std::sin(ph);
            if (j == r_elbow || j == r_wrist) swing = 0.35f * std::sin(ph);
            if (swing != 0) {
                const float y = d[1] * std::cos(swing) - d[2] * std::sin(swing), z = d[1] * std::sin(swing) + d[2] * std::cos(swing);
                d[1] = y, d[2] = z;
            }
            if (par < 0) {
                p[j][0] = 0.15f * std::sin(t * 0.7f);
                p[j][1] = 0.93f + 0.02f * std::cos(2 * ph);
                p[j][2] = 1.1f * t;
            } else {
                for (int k = 0; k < 3; ++k) p[j][k] = p[par][k] + d[k] * len[j];
            }
        }
        for (int j = 0; j < J; ++j)
            for (int k = 0; k < 3; ++k) out[(size_t(f) * J + size_t(j)) * 3 + size_t(k)] = p[j][k];
    }
    return out;
}

} // namespace

prediction_results make_demo_results(const demo_clip_options & opt) {
    prediction_results r;
    r.reps = opt.reps;
    r.frames = opt.frames;
    r.pred_frames = opt.frames;
    r.prefix_frames = opt.prefix_frames;
    r.fps = 20;
    r.text = opt.text;
    r.model_name = "demo";
    r.representation = "hml_vec";
    r.noise_kind = "demo";
    std::vector<float> gt;
    if (!opt.bvh_path.empty()) {
        try {
            const bvh_motion m = read_bvh(opt.bvh_path);
            const retargeted t = retarget_bvh(m, pick_joint_map(m, opt.bvh_path), 20, opt.bvh_path);
            if (t.frames >= 1) {
                gt.resize(size_t(opt.frames) * J * 3);
                for (int f = 0; f < opt.frames; ++f)
                    for (int i = 0; i < J * 3; ++i) gt[size_t(f) * J * 3 + size_t(i)] = t.positions[size_t(std::min(f, t.frames - 1)) * J * 3 + size_t(i)];
            }
        } catch (const std::exception &) {
            gt.clear();
        }
    }
    if (gt.empty()) gt = procedural_walk(opt.frames, 20);
    // Predictions: GT plus a smooth, per-repetition drift that starts at the prefix and grows.
    const size_t NJ3 = size_t(opt.frames) * J * 3;
    r.pred_xyz.resize(size_t(opt.reps) * NJ3);
    for (int k = 0; k < opt.reps; ++k)
        for (int f = 0; f < opt.frames; ++f) {
            const float u = f < opt.prefix_frames ? 0.0f : float(f - opt.prefix_frames) / float(std::max(1, opt.frames - opt.prefix_frames));
            for (int j = 0; j < J; ++j) {
                const bool end = j == 10 || j == 11 || j == 15 || j == 20 || j == 21;
                for (int c = 0; c < 3; ++c) {
                    const float root = std::sin(1.3f * float(k) + 0.7f * float(c) + 2.0f * u);
                    const float limb = end ? 0.35f * std::sin(2.1f * float(k) + float(j) + 5.0f * u + float(c)) : 0.0f;
                    const float d = opt.drift_m * u * (c == 1 ? 0.15f * limb : root + limb);
                    r.pred_xyz[size_t(k) * NJ3 + (size_t(f) * J + size_t(j)) * 3 + size_t(c)] = gt[(size_t(f) * J + size_t(j)) * 3 + size_t(c)] + d;
                }
            }
        }
    if (opt.with_gt) {
        r.gt_frames = opt.frames;
        r.gt_xyz = gt;
    }
    if (opt.reps >= 2) {
        mode_divergence md = compute_mode_divergence(r.pred_xyz, opt.reps, opt.frames);
        r.unc_md = md.mean;
        r.unc_md_xyz = md.xyz;
        r.unc_denoising.resize(size_t(opt.reps) * size_t(opt.frames) * J);
        r.unc_predicted_variance.resize(r.unc_denoising.size());
        for (size_t i = 0; i < r.unc_denoising.size(); ++i) {
            const float s = r.unc_md[i % r.unc_md.size()];
            r.unc_denoising[i] = 0.5f * s * s;
            r.unc_predicted_variance[i] = s * s;
        }
    }
    return r;
}

} // namespace mdmp::render
