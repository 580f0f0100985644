// Renders a checked script: inputs resolved (predictions run or taken from the cache), panels drawn by
// one renderer each into viewports of one canvas with the title and caption bars, every frame handed
// to the outputs (PNG sequence, MP4, contact sheet) and the strips drawn at the end. Every output is
// written under a temporary name and renamed when complete. A video's frames are also kept as PNGs
// beside it until the video is complete (or taken from the script's PNG sequence), so that a render
// killed half-way resumes (`resume`) without drawing those frames again and ends byte-identical to
// an uninterrupted one.
//
//   std::vector<batch_item> items = read_script_file("compare.json");
//   render_report r = render_script(items[0].s, {.out_dir = "out"}, {.on_frame = ...});
#pragma once
#include "render/egl-context.h"
#include "script/script-inputs.h"
#include "script/script.h"

#include <functional>
#include <string>
#include <vector>

namespace mdmp::script {

struct render_options {
    std::string out_dir{};            // outputs are relative to it ("": the current folder)
    bool resume = false;            // keep the frames (and single images) already complete
    input_options inputs{};         // prediction cache, threads
    render::egl_options egl{};
};

struct render_callbacks {
    std::function<void(const std::string & what)> on_stage{};      // "checking", "predicting with-text", "rendering"
    std::function<void(const std::string & input, int step, int steps, bool cached)> on_predict{};
    std::function<void(const std::string & setup)> on_setup{};      // the GL context, size and MSAA
    std::function<void(int done, int total)> on_frame{};
    std::function<void(const std::string & note)> on_note{};
};

struct render_report {
    int frames = 0;                 // output frames of the timeline
    int drawn = 0;                  // of those, drawn now (the rest: taken from a previous run)
    double seconds = 0;             // wall time of the whole render, predictions included
    double predict_seconds = 0;
    std::vector<std::string> written{}; // every output, in script order
};

// The outputs' paths, resolved against out_dir.
std::string output_path(const render_options & o, const std::string & path);

// Every check before anything runs (check_inputs, then the outputs' places are writable). Throws
// mdmp::error, one line per error, naming the script and the JSON pointer.
void check_script(script & s, const render_options & o);

// check_script, then the whole render. Throws mdmp::error naming the script and the field or file.
render_report render_script(script s, const render_options & o, const render_callbacks & cb = {});

} // namespace mdmp::script
