// The viewer without a display: the same view rendered headlessly (EGL) into a folder: the clip as a video
// (view.mp4) and a PNG sequence (frames/), and the current frame as a still (still.png), all through the
// viewer's scene (viewer/view-scene.h), so the layers and the orbit camera are the window's.
//
//   offline_result r = render_offline(state, "out/view");   // throws mdmp::error naming the file
//   std::fprintf(stderr, "%s\n", r.message.c_str());
//   // "no display: rendered the view headlessly into out/view (view.mp4, frames/, still.png)"
#pragma once
#include "render/egl-context.h"
#include "viewer/viewer-state.h"

#include <functional>
#include <string>

namespace mdmp::viewer {

struct offline_options {
    int width = 1280, height = 720;
    int msaa = 1;                  // with FXAA: on llvmpipe 4 samples (and 2, drawn as 4) cost several frames' worth
    bool fxaa = true;
    bool video = true, frames = true, still = true;
    render::egl_options egl;
    std::function<void(int done, int total)> on_frame;
};

struct offline_result {
    std::string dir, video, frames_dir, still; // "" for outputs not written
    int frames = 0;
    std::string message;           // the one line to print
};

// state.results must be set (else mdmp::error). The camera is framed as the window would (frame_clip) when
// state.camera.framed is false.
offline_result render_offline(const viewer_state & s, const std::string & out_dir, const offline_options & opt = {});

} // namespace mdmp::viewer
