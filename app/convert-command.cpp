// `mdmp convert IN OUT`: BVH, joint positions, HumanML3D features and results files to positions,
// features or BVH. Loading (map, trim, resampling, refusal of options that do not apply) is
// engine/prediction/pipeline.h's load_motion.
#include "app/commands.h"
#include "engine/body/mesh-export.h"
#include "engine/body/rig-loader.h"
#include "engine/core/atomic-file.h"
#include "engine/formats/npy.h"
#include "engine/motion/bvh-export.h"
#include "engine/motion/bvh.h"
#include "engine/motion/humanml-features.h"
#include "engine/motion/humanml.h"
#include "engine/motion/skeleton.h"
#include "engine/prediction/pipeline.h"

#include <cstdio>
#include <filesystem>
#include <string>

namespace mdmp {

const option_table & convert_options() {
    using t = option_type;
    static const option_table tb{
        .command = "convert",
        .args = "IN.{bvh,npy,npz} OUT.{npy,bvh,glb} | OUT_%04d.obj | OUTDIR",
        .min_args = 2,
        .max_args = 2,
        .summary = "converts motion: BVH, 22-joint positions [T, 22, 3], HumanML3D features [T, 263], a results file's repetition",
        .options = {
            {.name = "to", .type = t::choice, .choices = "positions|features|bvh", .help = "what OUT holds", .default_help = "bvh for .bvh, else positions"},
            {.name = "fps", .type = t::number, .min = 0, .min_exclusive = true, .value_name = "F",
             .help = "BVH: resample to F; positions .npy: their rate", .default_help = "20"},
            {.name = "map", .type = t::string, .value_name = "MAP.json", .help = "BVH: the joint map", .default_help = "the first built-in map that fits"},
            {.name = "start", .type = t::number, .min = 0, .value_name = "S", .help = "BVH, positions, results: start at S seconds"},
            {.name = "duration", .type = t::number, .min = 0, .min_exclusive = true, .value_name = "S", .help = "BVH, positions, results: keep S seconds"},
            {.name = "rep", .type = t::integer, .min = 0, .value_name = "R", .help = "results: repetition R's prediction", .default_help = "0"},
            {.name = "gt", .help = "results: the ground truth instead of a repetition"},
            {.name = "uniform-skeleton", .help = "--to features: retarget to the CMU 22-joint skeleton's offsets first"},
            {.name = "mesh", .help = "a posed body: OUT.glb (glTF 2.0, skinned, animated), OUT_%04d.obj or a folder of OBJ frames"},
            {.name = "body-model", .type = t::string, .value_name = "PATH|procedural", .help = "--mesh: the body (a rigged mesh with a skin)",
             .default_help = "BCN_Epileptic.X of assimp-testmodels, else procedural"},
            {.name = "bone-map", .type = t::string, .value_name = "MAP.json", .help = "--mesh: the rig's bones at the 22 joints", .default_help = "a built-in map that fits"},
        },
        .footer = "Options that do not apply to IN's kind (--map for an .npy, --rep for a BVH, a trim of a feature file) are refused.\n",
    };
    return tb;
}

int cmd_convert(int argc, char ** argv) {
    const option_values v = parse_options(convert_options(), argc, argv, 2);
    const std::string & in = v.args[0], & out = v.args[1];
    const std::string oext = std::filesystem::path(out).extension().string();
    const bool mesh = v.flag("mesh");
    if (!mesh && (v.given("body-model") || v.given("bone-map"))) fail_usage("--%s: applies to --mesh only", v.given("body-model") ? "body-model" : "bone-map");
    if (mesh && v.given("to")) fail_usage("--to and --mesh: give one");
    if (mesh && oext != ".glb" && oext != ".obj" && !oext.empty())
        fail_usage("%s: --mesh writes OUT.glb, OUT_%%04d.obj or a folder, not '%s'", out.c_str(), oext.c_str());
    if (mesh && oext == ".obj" && out.find('%') == std::string::npos) fail_usage("%s: an OBJ sequence needs a frame number field (OUT_%%04d.obj) or a folder", out.c_str());
    const std::string to = mesh ? "mesh" : v.given("to") ? v.text("to") : oext == ".bvh" ? "bvh" : "positions";
    if (!mesh && ((to == "bvh") != (oext == ".bvh") || (to != "bvh" && oext != ".npy")))
        fail_usage("%s: output type '%s' does not match --to %s (BVH goes to .bvh, positions and features to .npy)", out.c_str(), oext.c_str(), to.c_str());
    if (v.flag("uniform-skeleton") && to != "features") fail_usage("--uniform-skeleton: applies to --to features only");

    motion_load_options mo;
    mo.start_s = v.given_number("start");
    mo.duration_s = v.given_number("duration");
    mo.map_path = v.text("map");
    mo.fps = v.given_number("fps");
    if (v.given("rep")) mo.rep = int(v.integer("rep"));
    mo.gt = v.flag("gt");
    const loaded_motion m = load_motion(in, mo);
    for (const auto & n : m.notes) std::fprintf(stderr, "note: %s\n", n.c_str());
    if (m.xyz.empty()) fail("%s: a %d-value feature file has no joint positions to convert", in.c_str(), m.feature_dim);
    if (to == "mesh") {
        std::string note;
        const body::body_rig rig = body::open_body_rig(v.text("body-model"), v.text("bone-map"), note);
        if (!note.empty()) std::fprintf(stderr, "note: body: %s\n", note.c_str());
        if (oext == ".glb") {
            check_writable(out);
            body::write_gltf_track(out, rig, m.xyz, m.frames, m.fps, rig.name);
            std::printf("%s: %s (%zu vertices) skinned to 22 joints, %d frames at %g fps (glTF 2.0)\n", out.c_str(), rig.name.c_str(), rig.positions.size(), m.frames, m.fps);
        } else {
            const int n = body::write_obj_sequence(out, rig, m.xyz, m.frames);
            std::printf("%s: %d OBJ frames of %s (%zu vertices)\n", out.c_str(), n, rig.name.c_str(), rig.positions.size());
        }
        return 0;
    }
    check_writable(out);

    if (to == "positions") {
        write_npy(out, {m.frames, skeleton::n_joints, 3}, m.xyz.data());
        std::printf("%s: %d frames of 22-joint positions at %g fps (metres, Y up)\n", out.c_str(), m.frames, m.fps);
    } else if (to == "features") {
        humanml::extraction_options xo;
        if (v.flag("uniform-skeleton")) xo.uniform_offsets = humanml::cmu22_skeleton_offsets();
        const humanml::extracted_features e = humanml::features_from_positions(m.xyz, m.frames, xo);
        write_npy(out, {e.frames, humanml::n_feats}, e.features.data());
        std::printf("%s: %d frames of HumanML3D features (%d) at %g fps\n", out.c_str(), e.frames, humanml::n_feats, m.fps);
    } else {
        write_bvh(out, bvh_from_positions(m.xyz, m.frames, m.fps));
        std::printf("%s: %d frames of the 22-joint SMPL skeleton at %g fps (metres, Y up)\n", out.c_str(), m.frames, m.fps);
    }
    return 0;
}

} // namespace mdmp
