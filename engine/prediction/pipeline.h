// Input preparation for a prediction, as a library: any supported motion file -> trimmed, retargeted,
// resampled 22-joint positions -> the model's features; text -> embedding; the model (a file or the
// built-in one). Used by `mdmp predict`, the viewer's predict panel and scripted renders. Prints nothing:
// what it did comes back as notes, for the caller to show.
//
//   input_request in;  in.motion_path = "01_01.bvh";  in.text = "jump";
//   mdmp_model m = load_model_or_builtin("");                // engine/prediction/builtin-assets.h
//   prepared_input p = prepare_input(m, in);                 // throws mdmp::error naming file and field
//   for (auto & n : p.notes) std::fprintf(stderr, "note: %s\n", n.c_str()); // after the checks that may fail
//   prediction_results r = run_prediction(m, pool, p.request);
#pragma once
#include "engine/core/frame-rate.h"
#include "engine/network/model.h"
#include "engine/prediction/prediction.h"

#include <optional>
#include <span>
#include <string>
#include <vector>

namespace mdmp {

enum class motion_file_kind { bvh, positions_npy, features_npy, results_npz };
const char * name_of(motion_file_kind k); // "BVH", "joint positions (.npy)", ...

// How a motion file is read. An option that does not apply to the file's kind (a trim of a feature
// file, a joint map for an .npy, a repetition of a BVH) is refused with an error naming the file and
// the field ("walk.npy: start_s does not apply to a HumanML3D feature file"), never ignored.
// Applies:  start_s, duration_s: BVH, positions, results;  map_path: BVH;  fps: BVH, positions;
//           rep, gt: results.
struct motion_load_options {
    std::optional<double> start_s, duration_s; // trim, seconds of the file
    std::string map_path;                      // BVH: joint map JSON ("": the first built-in map that fits)
    std::optional<double> fps;                 // BVH: resample to (20; prepare_input: the model's); positions .npy: their rate (20)
    std::optional<int> rep;                    // results .npz: this repetition's prediction (0)
    bool gt = false;                           // results .npz: the ground truth instead of a repetition
};

// A motion of any supported file as 22-joint positions (metres, Y up).
struct loaded_motion {
    std::string path;
    motion_file_kind kind = motion_file_kind::bvh;
    int frames = 0;
    double fps = default_fps;
    std::vector<float> xyz;            // [frames, 22, 3]; features_npy: recovered (263) or the features (66), else empty
    std::vector<float> features;       // features_npy only: the file's feature vectors [frames, feature_dim]
    int feature_dim = 0;               // their width (263 for HumanML3D)
    std::vector<std::string> notes;    // what was done: map, units, frame rates, frames
};

// Throws mdmp::error naming the file and the field; NaN or Inf names the frame and the joint (feature).
loaded_motion load_motion(const std::string & path, const motion_load_options & opt = {});

struct input_request {
    std::string motion_path;           // .bvh, .npy positions [T, 22, 3] or features [T, F]
    motion_load_options motion;
    bool uniform_skeleton = false;     // hml_vec models: features with the CMU 22-joint offsets
    std::string text;                  // encoded with the model's text encoder when it has one
    std::string text_embed_path;       // .npy with E values, used instead of encoding `text`
};

struct prepared_input {
    prediction_request request;        // motion in the model's features, text embedding, input name
    loaded_motion motion;              // the positions the request was made from (features_npy: recovered)
    std::vector<std::string> notes;    // loading, feature extraction, text encoding, guidance
};

// Fills `request` (keeping its other fields: reps, seed, guidance, ...) from the input, checked against
// the model (check_prediction_request). `in.text` (when set) replaces request.text; a text embedding
// already in the request is kept unless text_embed_path is given. Throws mdmp::error naming the file
// and the field.
prepared_input prepare_input(const mdmp_model & model, const input_request & in, prediction_request request = {});

// How the built-in joint maps fit a BVH (`mdmp info`): the first that fits, its scale to metres and the
// first frame's height from the feet to the head joint. nullopt when none fits.
struct bvh_motion;
struct joint_map_fit {
    std::string map_name;
    double scale_to_m = 1;
    double first_frame_height_m = 0;
};
std::optional<joint_map_fit> fit_builtin_joint_map(const bvh_motion & m, const std::string & path);

// A text embedding file (.npy with the model's text_embed_dim values). Throws naming the file.
std::vector<float> read_text_embedding(const mdmp_model & model, const std::string & path);

// The raw sampler's motion (`mdmp sample`): a feature file [T, F] in the model's features, normalised
// with the model's mean and std into the window [N, F] the sampler takes; frames past the input stay
// zero (upstream padding). Throws naming the file: the shape, fewer frames than `prefix_frames`, a NaN
// or Inf (frame, feature).
std::vector<float> load_normalised_features(const mdmp_model & model, const std::string & path, int prefix_frames);

// Sampler output [..., F] (normalised) back into the model's feature space.
void denormalise_features(const mdmp_model & model, std::span<float> x);

} // namespace mdmp
