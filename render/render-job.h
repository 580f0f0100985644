// One render, described by one struct and run by one function: results file -> clip -> scene per frame
// -> renderer -> frame writers (PNG sequence, MP4, a still or a keyframe strip). The struct is filled
// from one option table, so `mdmp render` and scripted renders (JSON) share names, defaults and checks.
// Prints nothing: the caller shows the setup, the progress and the summary.
//
//   option_values v = parse_options(render_job_options(), argc, argv, 2);  // or options_from_json(...)
//   render_job job = job_from_options(v);                                   // every check, once
//   render_summary s = run_render_job(job, {.on_frame = [](int done, int total) { ... }});
#pragma once
#include "engine/core/option-table.h"
#include "render/build-scene.h"
#include "render/egl-context.h"

#include <functional>
#include <span>
#include <string>

namespace mdmp::render {

inline constexpr int min_image_size = 16, max_image_size = 8192; // pixels, either side
inline constexpr int max_ghosts = 50;

struct render_job {
    std::string input;            // the results file (.npz)
    scene_options scene;          // layers, zones, camera; its width and height follow the job's
    int width = 1280, height = 720;
    int msaa = -1;                // samples per pixel; -1: auto (4, or 1 + FXAA for many frames on a software renderer)
    int fxaa = -1;                // post-process antialiasing: 1 on, 0 off, -1 auto (with the auto MSAA's choice)
    float fps = 0;                // video frame rate; 0: the results' rate
    std::string png_dir;          // a PNG sequence DIR/frame_00000.png ... ("": none)
    std::string video;            // an MP4 ("": none)
    std::string video_preset = "ultrafast"; // x264's (render/video-encoder.h)
    int still = -1;               // this frame as one PNG (-1: none)
    int strip = 0;                // this many keyframes in one PNG (0: none)
    std::string image;            // the PNG of the still or the strip
    std::string calibration;      // calibrated zones (mdmp eval --calibrate), read by run_render_job ("": k·σ)
    std::string body_model;       // --body-model: a rigged file, "procedural", or "" (the default rigged body)
    std::string bone_map;         // --bone-map: the rig's bone map ("": a built-in one)
    egl_options egl;
};

// The options of a render: `mdmp render --help` prints them; JSON keys are the same names.
const option_table & render_job_options();

// Fills a job from parsed options, with every check that needs no file: throws usage_error naming the
// option (two single images, a video not ending in .mp4, a bad --msaa), or mdmp::error when there is
// nothing to render or a camera or zones name is unknown.
render_job job_from_options(const option_values & v);

struct render_setup {             // known once the GL context exists, before the first frame
    std::string context;          // egl_context::describe()
    int width = 0, height = 0;
    int msaa = 0;                 // the samples used (clamped to the context's maximum)
    bool fxaa = false;            // FXAA after the composite
    std::string msaa_why;         // " (auto)", " (auto: software renderer, ...)" or ""
    std::string transparency;     // renderer::transparency()
    std::string body;             // the body drawn ("": skeletons only), and a note when the default fell back
    std::string helpers;          // "": one renderer; else who draws the frames besides it (render/frame-loop.h)
};

struct render_summary {
    std::string image;            // the still or strip PNG ("": none)
    std::string image_what;       // "frame 12" or "8 keyframes"
    int frames = 0;               // frames of the sequence and/or video (0: none rendered)
    double seconds = 0;           // their render time
    int helper_frames = 0;        // of them, drawn by the helper renderer (render_setup::helpers)
    float video_fps = 0;
    std::string codec;            // the video's ("avc1" or "mp4v")
    std::string video_backend;    // video_encoder::backend()
};

struct render_callbacks {
    std::function<void(const render_setup &)> on_setup;
    std::function<void(int done, int total)> on_frame; // after each frame of a sequence or video
};

// Reads the results, checks the outputs before the GL context exists (a bad path fails fast), renders.
// Throws mdmp::error naming the file and the field.
render_summary run_render_job(const render_job & job, const render_callbacks & cb = {});

} // namespace mdmp::render
