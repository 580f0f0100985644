// Screenshots and the video of this view (see export.h).
#include "viewer/export.h"

#include "engine/core/error.h"
#include "render/frame-writer.h"
#include "viewer/offline-view.h"

#include <cstring>
#include <filesystem>
#include <vector>

namespace mdmp::viewer {

void save_screenshot(const render::gl_api & gl, int x, int y, int width, int height, const std::string & path) {
    if (width < 1 || height < 1) fail("%s: nothing to capture (%d x %d)", path.c_str(), width, height);
    std::vector<uint8_t> rgba(size_t(width) * size_t(height) * 4), flipped(rgba.size());
    GLint pack = 4;
    gl.GetIntegerv(GL_PACK_ALIGNMENT, &pack);
    gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
    gl.ReadPixels(x, y, width, height, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
    gl.PixelStorei(GL_PACK_ALIGNMENT, pack);
    const size_t row = size_t(width) * 4; // GL gives the bottom row first; PNG wants the top row first
    for (int r = 0; r < height; ++r) std::memcpy(&flipped[size_t(r) * row], &rgba[size_t(height - 1 - r) * row], row);
    for (size_t i = 3; i < flipped.size(); i += 4) flipped[i] = 255; // the back buffer's alpha is not the image's
    render::frame_writer w({render::frame_output::kind::png_file, path}, width, height);
    w.submit(std::move(flipped));
    w.finish();
}

video_export::~video_export() { join(); }

void video_export::join() {
    if (thread_.joinable()) thread_.join();
}

bool video_export::start(const viewer_state & s, const std::string & path, int width, int height) {
    if (running_) return false;
    join();
    running_ = true;
    done_ = 0;
    total_ = s.timeline.frames;
    {
        std::lock_guard lock(mutex_);
        status_.clear();
    }
    viewer_state copy = s;
    copy.live.reset();
    thread_ = std::thread([this, copy = std::move(copy), path, width, height] {
        std::string msg;
        const std::string tmp = path + ".render";
        try {
            offline_options o;
            o.width = width & ~1;
            o.height = height & ~1;
            o.frames = o.still = false;
            o.on_frame = [this](int d, int t) { done_ = d, total_ = t; };
            const offline_result r = render_offline(copy, tmp, o);
            std::filesystem::rename(r.video, path);
            std::filesystem::remove_all(tmp);
            msg = format("wrote %s (%d frames)", path.c_str(), r.frames);
        } catch (const std::exception & e) {
            std::error_code ec;
            std::filesystem::remove_all(tmp, ec);
            msg = format("video: %s", e.what());
        }
        std::lock_guard lock(mutex_);
        status_ = msg;
        running_ = false;
    });
    return true;
}

std::string video_export::status() const {
    std::lock_guard lock(mutex_);
    return status_;
}

} // namespace mdmp::viewer
