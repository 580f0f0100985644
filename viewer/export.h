// The viewer's exports: a screenshot of the window's back buffer (or of the 3D view's viewport) as a PNG,
// and "video of this view": the clip rendered offscreen (EGL, viewer/offline-view.h) into an MP4 on a
// background thread while the window stays live.
#pragma once
#include "render/gl.h"
#include "viewer/viewer-state.h"

#include <atomic>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

namespace mdmp::viewer {

// Reads the rectangle (GL window coordinates, lower-left origin) of the bound read framebuffer (the back
// buffer before the swap) and writes it as a PNG (render/frame-writer.h). Throws mdmp::error naming path.
void save_screenshot(const render::gl_api & gl, int x, int y, int width, int height, const std::string & path);

class video_export {
public:
    video_export() = default;
    ~video_export(); // joins (the render finishes; no partial file is left under the final name)
    video_export(const video_export &) = delete;
    video_export & operator=(const video_export &) = delete;

    // Starts rendering a copy of the state into path (.mp4) at width x height; false when one is running.
    bool start(const viewer_state & s, const std::string & path, int width, int height);
    bool running() const { return running_; }
    int done() const { return done_; }
    int total() const { return total_; }
    // The last finished export's one line ("wrote F (N frames)" or the error); "" while running or none.
    std::string status() const;

private:
    void join();

    std::thread thread_;
    std::atomic<bool> running_{false};
    std::atomic<int> done_{0}, total_{0};
    mutable std::mutex mutex_;
    std::string status_;
};

} // namespace mdmp::viewer
