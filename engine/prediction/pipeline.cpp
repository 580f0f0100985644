#include "engine/prediction/pipeline.h"

#include "engine/core/error.h"
#include "engine/core/frame-rate.h"
#include "engine/diffusion/sampler.h"
#include "engine/formats/npy.h"
#include "engine/formats/safetensors.h"
#include "engine/motion/bvh.h"
#include "engine/motion/humanml-features.h"
#include "engine/motion/humanml.h"
#include "engine/motion/retarget.h"
#include "engine/motion/skeleton.h"
#include "engine/prediction/builtin-assets.h"
#include "engine/prediction/results.h"
#include "engine/prediction/text-encoder.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <utility>

namespace mdmp {

namespace {

constexpr int pose_values = skeleton::n_joints * 3; // floats per frame of positions

// The options a file kind takes; any other that is set is refused, naming the file and the field.
void refuse_options(const std::string & path, motion_file_kind kind, const motion_load_options & o, int feature_dim = 0) {
    const bool bvh = kind == motion_file_kind::bvh, pos = kind == motion_file_kind::positions_npy, res = kind == motion_file_kind::results_npz;
    const char * what = bvh ? "a BVH file" : pos ? "a joint-position file" : res ? "a results file"
                      : feature_dim == humanml::n_feats ? "a HumanML3D feature file" : "a feature file";
    auto refuse = [&](const char * field) { fail("%s: %s does not apply to %s", path.c_str(), field, what); };
    if (kind == motion_file_kind::features_npy) {
        if (o.start_s) refuse("start_s");
        if (o.duration_s) refuse("duration_s");
    }
    if (!bvh && !o.map_path.empty()) refuse("map_path");
    if (!bvh && !pos && o.fps) refuse("fps");
    if (!res && o.rep) refuse("rep");
    if (!res && o.gt) refuse("gt");
    if (res && o.rep && o.gt) fail("%s: rep and gt exclude each other (a repetition or the ground truth)", path.c_str());
}

void check_finite_positions(const std::string & path, const std::vector<float> & xyz) {
    for (size_t i = 0; i < xyz.size(); ++i)
        if (!std::isfinite(xyz[i])) fail("%s: NaN or Inf at frame %zu, joint %zu", path.c_str(), i / pose_values, (i / 3) % skeleton::n_joints);
}

void load_bvh(loaded_motion & lm, const motion_load_options & o) {
    const bvh_motion m = read_bvh(lm.path);
    if (!m.warning.empty()) lm.notes.push_back(m.warning);
    const joint_map map = o.map_path.empty() ? pick_joint_map(m, lm.path) : load_joint_map(o.map_path);
    retargeted r = retarget_bvh(m, map, o.fps.value_or(default_fps), lm.path);
    lm.frames = r.frames;
    lm.fps = r.fps;
    lm.xyz = std::move(r.positions);
    const auto joints = std::count_if(m.joints.begin(), m.joints.end(), [](const bvh_joint & j) { return !j.end_site; });
    lm.notes.push_back(format("%s: %d joints at %.4g fps -> %d joints at %g fps with map '%s' (x %.6g to metres)", lm.path.c_str(), int(joints),
                              m.fps(), skeleton::n_joints, r.fps, r.map_name.c_str(), r.scale_to_m));
}

// [T, 22, 3] positions or [T, F] features (F = 263: HumanML3D, positions recovered; F = 66: xyz).
void load_npy(loaded_motion & lm, npy_array n, const motion_load_options & o) {
    if (n.shape.size() == 3 && n.shape[1] == skeleton::n_joints && n.shape[2] == 3) {
        lm.kind = motion_file_kind::positions_npy;
        refuse_options(lm.path, lm.kind, o);
        lm.frames = int(n.shape[0]);
        lm.fps = o.fps.value_or(default_fps);
        lm.xyz = std::move(n.data);
        return;
    }
    if (n.shape.size() != 2 || n.shape[1] < 1)
        fail("%s: motion has shape %s, expected [T, F] features or [T, %d, 3] positions", lm.path.c_str(), shape_str(n.shape).c_str(), skeleton::n_joints);
    lm.kind = motion_file_kind::features_npy;
    refuse_options(lm.path, lm.kind, o, int(n.shape[1]));
    lm.frames = int(n.shape[0]);
    lm.feature_dim = int(n.shape[1]);
    lm.fps = default_fps;
    const size_t F = size_t(lm.feature_dim);
    for (size_t i = 0; i < n.data.size(); ++i)
        if (!std::isfinite(n.data[i])) fail("%s: NaN or Inf at frame %zu, feature %zu", lm.path.c_str(), i / F, i % F);
    lm.features = std::move(n.data);
    if (lm.feature_dim == humanml::n_feats) lm.xyz = humanml::recover_from_ric(lm.features, lm.frames);
    else if (lm.feature_dim == pose_values) lm.xyz = lm.features;
}

void load_results(loaded_motion & lm, const motion_load_options & o) {
    const prediction_results r = read_results(lm.path);
    lm.fps = r.fps;
    if (o.gt) {
        if (!r.gt_frames) fail("%s: the results hold no ground truth (gt)", lm.path.c_str());
        lm.frames = r.gt_frames;
        lm.xyz = r.gt_xyz;
        return;
    }
    const int rep = o.rep.value_or(0);
    if (rep < 0 || rep >= r.reps) fail("%s: rep %d outside [0, %d)", lm.path.c_str(), rep, r.reps);
    lm.frames = r.pred_frames;
    const size_t first = size_t(rep) * r.frames * pose_values;
    lm.xyz.assign(r.pred_xyz.begin() + first, r.pred_xyz.begin() + first + size_t(r.pred_frames) * pose_values);
}

// Keeps frames [round(start_s * fps), + round(duration_s * fps)) of the positions.
void trim(loaded_motion & lm, const motion_load_options & o) {
    if (!o.start_s && !o.duration_s) return;
    const double start = o.start_s.value_or(0.0);
    if (!(start >= 0)) fail("%s: start_s %g must be >= 0", lm.path.c_str(), start);
    if (o.duration_s && !(*o.duration_s > 0)) fail("%s: duration_s %g must be > 0", lm.path.c_str(), *o.duration_s);
    const int f0 = int(std::lround(start * lm.fps));
    if (f0 >= lm.frames) fail("%s: start_s %g s is past the end (%.2f s)", lm.path.c_str(), start, lm.frames / lm.fps);
    const int f1 = o.duration_s ? std::min(lm.frames, f0 + int(std::lround(*o.duration_s * lm.fps))) : lm.frames;
    if (f1 <= f0) fail("%s: duration_s %g s is shorter than a frame at %g fps", lm.path.c_str(), *o.duration_s, lm.fps);
    if (f0 == 0 && f1 == lm.frames) return;
    lm.notes.push_back(format("%s: %d frames from frame %d of %d (%.2f s from %.2f s)", lm.path.c_str(), f1 - f0, f0, lm.frames, (f1 - f0) / lm.fps, f0 / lm.fps));
    lm.xyz = std::vector<float>(lm.xyz.begin() + size_t(f0) * pose_values, lm.xyz.begin() + size_t(f1) * pose_values);
    lm.frames = f1 - f0;
}

// text -> embedding with the model's encoder (GloVe when the model names it), or a note saying why not.
void encode_text(const mdmp_model & model, const input_request & in, prepared_input & p) {
    const model_config & c = model.config;
    prediction_request & req = p.request;
    if (!in.text_embed_path.empty()) {
        req.text_embed = read_text_embedding(model, in.text_embed_path);
        return;
    }
    if (req.text.empty() || !req.text_embed.empty()) return; // no text, or the caller's embedding
    if (!c.text_cond) {
        p.notes.push_back("the model has no text conditioning; the text is only stored with the results");
    } else if (c.text_always_masked) {
        p.notes.push_back("this model ignores text (upstream MDMP masks it at every step); the text is stored with the results");
    } else if (c.text_encoder != glove_encoder_name) {
        p.notes.push_back(format("no '%s' text encoder in this build; predicting without text (give a text embedding .npy)", c.text_encoder.c_str()));
    } else {
        const glove_encoder enc = load_text_encoder();
        if (enc.dim != c.text_embed_dim)
            fail("%s: the GloVe vocabulary has %d dimensions, the model takes %d (text_embed_dim)", model.path.c_str(), enc.dim, c.text_embed_dim);
        std::vector<std::string> known;
        std::vector<float> e = enc.encode(req.text, &known);
        if (known.empty()) {
            p.notes.push_back(format("no word of \"%s\" is in the vocabulary; predicting without text", req.text.c_str()));
            return;
        }
        std::string w;
        for (const auto & k : known) w += (w.empty() ? "" : " ") + k;
        p.notes.push_back("text encoded from: " + w);
        req.text_embed = std::move(e);
    }
}

} // namespace

const char * name_of(motion_file_kind k) {
    switch (k) {
    case motion_file_kind::bvh: return "BVH";
    case motion_file_kind::positions_npy: return "joint positions (.npy)";
    case motion_file_kind::features_npy: return "features (.npy)";
    case motion_file_kind::results_npz: return "results (.npz)";
    }
    return "?";
}

loaded_motion load_motion(const std::string & path, const motion_load_options & opt) {
    loaded_motion lm;
    lm.path = path;
    const std::string ext = std::filesystem::path(path).extension().string();
    if (ext == ".bvh") {
        lm.kind = motion_file_kind::bvh;
        refuse_options(path, lm.kind, opt);
        load_bvh(lm, opt);
    } else if (ext == ".npy") {
        load_npy(lm, read_npy(path), opt); // the kind (and so the options it takes) depends on the shape
    } else if (ext == ".npz") {
        lm.kind = motion_file_kind::results_npz;
        refuse_options(path, lm.kind, opt);
        load_results(lm, opt);
    } else {
        fail("%s: unknown input type '%s' (.bvh, .npy positions [T, %d, 3] or features [T, F], .npz results)", path.c_str(), ext.c_str(), skeleton::n_joints);
    }
    check_finite_positions(path, lm.xyz);
    if (lm.kind != motion_file_kind::features_npy) trim(lm, opt);
    return lm;
}

prepared_input prepare_input(const mdmp_model & model, const input_request & in, prediction_request request) {
    const model_config & c = model.config;
    const int F = c.n_feats;
    const std::string & path = in.motion_path;
    prepared_input p;
    p.request = std::move(request);
    prediction_request & req = p.request;

    motion_load_options mo = in.motion;
    // A BVH is resampled to the model's rate unless told otherwise.
    if (std::filesystem::path(path).extension() == ".bvh" && !mo.fps) mo.fps = double(c.fps);
    p.motion = load_motion(path, mo);
    loaded_motion & lm = p.motion;
    p.notes = lm.notes;

    if (lm.kind == motion_file_kind::features_npy) {
        if (lm.feature_dim != F)
            fail("%s: motion has shape [%d, %d], expected [T, %d] features or [T, %d, 3] positions", path.c_str(), lm.frames, lm.feature_dim, F, skeleton::n_joints);
        if (in.uniform_skeleton) fail("%s: uniform_skeleton does not apply to a feature file", path.c_str());
        req.motion = lm.features;
        req.motion_frames = lm.frames;
    } else {
        if (std::fabs(lm.fps - c.fps) > 1e-3) fail("%s: motion is at %g fps, the model expects %g (fps)", path.c_str(), lm.fps, double(c.fps));
        if (c.representation == "hml_vec") {
            // Positions -> HumanML3D features (floor, origin, facing +Z; one frame fewer).
            humanml::extraction_options xo;
            if (in.uniform_skeleton) xo.uniform_offsets = humanml::cmu22_skeleton_offsets();
            humanml::extracted_features e = humanml::features_from_positions(lm.xyz, lm.frames, xo);
            req.motion = std::move(e.features);
            req.motion_frames = e.frames;
            p.notes.push_back(format("%s: %d frames of joint positions -> %d frames of HumanML3D features", path.c_str(), lm.frames, e.frames));
        } else {
            if (in.uniform_skeleton) fail("%s: uniform_skeleton does not apply to a model of representation '%s'", path.c_str(), c.representation.c_str());
            if (F != pose_values) fail("%s: the model takes %d features per frame, positions give %d", path.c_str(), F, pose_values);
            req.motion = lm.xyz;
            req.motion_frames = lm.frames;
        }
    }
    req.input_name = path;
    if (!in.text.empty()) req.text = in.text;
    if (!in.text_embed_path.empty()) req.text_embed.clear();
    check_prediction_request(model, req);
    encode_text(model, in, p);
    check_prediction_request(model, req); // the text embedding's size

    const float guidance = req.guidance < 0 ? c.guidance : req.guidance;
    const std::string note = guidance_note(c, guidance, !req.text_embed.empty());
    if (!note.empty()) p.notes.push_back(note);
    return p;
}

std::optional<joint_map_fit> fit_builtin_joint_map(const bvh_motion & m, const std::string & path) {
    try {
        const joint_map map = pick_joint_map(m, path);
        const retargeted r = retarget_bvh(m, map, default_fps, path);
        float lo = r.positions[1], hi = r.positions[1];
        for (int j = 0; j < skeleton::n_joints; ++j) lo = std::min(lo, r.positions[size_t(j) * 3 + 1]), hi = std::max(hi, r.positions[size_t(j) * 3 + 1]);
        return joint_map_fit{map.name, r.scale_to_m, double(hi - lo)};
    } catch (const mdmp::error &) {
        return std::nullopt;
    }
}

std::vector<float> read_text_embedding(const mdmp_model & model, const std::string & path) {
    npy_array te = read_npy(path);
    if (te.numel() != model.config.text_embed_dim)
        fail("%s: text embedding has %lld values, the model takes %d", path.c_str(), (long long) te.numel(), model.config.text_embed_dim);
    return std::move(te.data);
}

std::vector<float> load_normalised_features(const mdmp_model & model, const std::string & path, int prefix_frames) {
    const int N = model.config.n_frames, F = model.config.n_feats;
    const npy_array mo = read_npy(path);
    if (mo.shape.size() != 2 || mo.shape[1] != F)
        fail("%s: motion has shape %s, expected [frames, %d] feature vectors", path.c_str(), shape_str(mo.shape).c_str(), F);
    const int frames = int(mo.shape[0]);
    if (frames < prefix_frames) fail("%s: %d frames is shorter than the %d-frame prefix", path.c_str(), frames, prefix_frames);
    const size_t used = size_t(std::min(frames, N)) * size_t(F);
    for (size_t i = 0; i < used; ++i)
        if (!std::isfinite(mo.data[i])) fail("%s: NaN or Inf at frame %zu, feature %zu", path.c_str(), i / size_t(F), i % size_t(F));
    std::vector<float> motion(size_t(N) * size_t(F), 0.0f);
    std::copy(mo.data.begin(), mo.data.begin() + std::ptrdiff_t(used), motion.begin());
    humanml::normalize({motion.data(), used}, model.mean, model.std);
    return motion;
}

void denormalise_features(const mdmp_model & model, std::span<float> x) { humanml::denormalize(x, model.mean, model.std); }

} // namespace mdmp
