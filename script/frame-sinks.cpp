#include "script/frame-sinks.h"

#include "engine/core/atomic-file.h"
#include "engine/core/error.h"
#include "render/png-encoder.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>

namespace mdmp::script {

namespace fs = std::filesystem;

namespace {

// Where a video keeps its finished frames until it is complete.
std::string frame_cache_dir(const std::string & video) {
    const fs::path p(video);
    return ((p.has_parent_path() ? p.parent_path() : fs::path(".")) / mdmp::format(".%s.frames", p.filename().string().c_str())).string();
}

std::vector<uint8_t> read_png_rgba(const std::string & path, int w, int h) {
    const cv::Mat bgr = cv::imread(path, cv::IMREAD_COLOR);
    if (bgr.empty() || bgr.cols != w || bgr.rows != h) return {};
    cv::Mat rgba;
    cv::cvtColor(bgr, rgba, cv::COLOR_BGR2RGBA);
    return std::vector<uint8_t>(rgba.data, rgba.data + size_t(w) * size_t(h) * 4);
}

std::vector<int> evenly(int count, int frames) {
    std::vector<int> idx;
    count = std::min(count, frames);
    for (int k = 0; k < count; ++k) idx.push_back(count == 1 ? 0 : int(std::lround(double(k) * (frames - 1) / double(count - 1))));
    return idx;
}

} // namespace

std::string png_name(const output_spec & o, int index) {
    char name[256];
    std::snprintf(name, sizeof name, o.pattern.c_str(), index);
    return name;
}

// A contact sheet: chosen frames, scaled down (area average) into a grid.
struct frame_sinks::sheet {
    std::string path;
    int columns = 1, cell_w = 2, cell_h = 2;
    std::vector<int> frames;
    cv::Mat image;
    bool done = false; // complete from a previous run (resume)

    void add(int index, const std::vector<uint8_t> & rgba, int w, int h) {
        const auto it = std::find(frames.begin(), frames.end(), index);
        if (done || it == frames.end()) return;
        const int k = int(it - frames.begin());
        const cv::Mat src(h, w, CV_8UC4, const_cast<uint8_t *>(rgba.data()));
        cv::Mat small, bgr;
        cv::resize(src, small, cv::Size(cell_w, cell_h), 0, 0, cv::INTER_AREA);
        cv::cvtColor(small, bgr, cv::COLOR_RGBA2BGR);
        bgr.copyTo(image(cv::Rect((k % columns) * cell_w, (k / columns) * cell_h, cell_w, cell_h)));
    }
};

frame_sinks::frame_sinks(const script & s, const render_options & o, int frames) : s_(s), o_(o) {
    for (const output_spec & out : s.outputs) {
        if (out.what == output_spec::kind::png) pngs_.push_back(&out);
        if (out.what == output_spec::kind::video) videos_.push_back(&out);
        if (out.what != output_spec::kind::contact_sheet) continue;
        auto sh = std::make_unique<sheet>();
        sh->path = output_path(o, out.path);
        sh->columns = out.columns;
        sh->frames = evenly(out.count, frames);
        sh->cell_w = std::max(2, (out.width > 0 ? out.width : s.width) / out.columns);
        sh->cell_h = std::max(2, int(std::lround(double(sh->cell_w) * s.height / s.width)));
        const int rows = (int(sh->frames.size()) + out.columns - 1) / out.columns;
        sh->image = cv::Mat(rows * sh->cell_h, out.columns * sh->cell_w, CV_8UC3, cv::Scalar(255, 255, 255));
        sh->done = o.resume && fs::exists(sh->path);
        sheets_.push_back(std::move(sh));
    }
    // A video's frames are kept until it is complete: in the script's PNG sequence when it has one,
    // else in a folder beside the video.
    if (!videos_.empty() && pngs_.empty()) {
        cache_ = {.what = output_spec::kind::png, .path = frame_cache_dir(output_path(o, videos_[0]->path))};
        if (!o.resume) fs::remove_all(cache_.path);
    }
    // What a killed run left under temporary names goes; its complete frames stay for --resume.
    for (const output_spec & out : s.outputs) {
        const fs::path p(output_path(o, out.path));
        remove_stale_temporaries(out.what == output_spec::kind::png ? p.string() : (p.has_parent_path() ? p.parent_path().string() : "."));
    }
    if (!cache_.path.empty()) remove_stale_temporaries(cache_.path);

    using render::frame_output;
    for (const output_spec * out : pngs_)
        png_w_.push_back(std::make_unique<render::frame_writer>(
            frame_output{.what = frame_output::kind::png_sequence, .path = output_path(o, out->path), .workers = 2, .pattern = out->pattern}, s.width, s.height));
    if (!cache_.path.empty())
        cache_w_ = std::make_unique<render::frame_writer>(frame_output{.what = frame_output::kind::png_sequence, .path = cache_.path, .workers = 2}, s.width, s.height);
    for (const output_spec * out : videos_)
        video_w_.push_back(std::make_unique<render::frame_writer>(
            frame_output{.what = frame_output::kind::video, .path = output_path(o, out->path), .fps = out->fps > 0 ? out->fps : s.fps}, s.width, s.height));
}

frame_sinks::~frame_sinks() = default;

std::string frame_sinks::png_path(const output_spec & out, int index) const {
    const std::string dir = &out == &cache_ ? out.path : output_path(o_, out.path);
    return (fs::path(dir) / png_name(out, index)).string();
}

bool frame_sinks::png_done(const output_spec & out, int index) const { return o_.resume && fs::exists(png_path(out, index)); }

bool frame_sinks::needed(int index) const {
    if (!video_w_.empty()) return true; // a video is encoded whole on every run
    for (const output_spec * p : pngs_)
        if (!png_done(*p, index)) return true;
    for (const auto & sh : sheets_)
        if (!sh->done && std::count(sh->frames.begin(), sh->frames.end(), index)) return true;
    return false;
}

bool frame_sinks::reuse(int index, std::vector<uint8_t> & rgba) const {
    if (!o_.resume) return false;
    rgba.clear();
    for (const output_spec * p : pngs_)
        if (png_done(*p, index) && !(rgba = read_png_rgba(png_path(*p, index), s_.width, s_.height)).empty()) return true;
    if (cache_w_ && png_done(cache_, index)) rgba = read_png_rgba(png_path(cache_, index), s_.width, s_.height);
    return !rgba.empty();
}

void frame_sinks::deliver(int index, std::vector<uint8_t> && rgba) {
    for (auto & sh : sheets_) sh->add(index, rgba, s_.width, s_.height);
    std::vector<render::frame_writer *> to;
    for (size_t k = 0; k < pngs_.size(); ++k)
        if (!png_done(*pngs_[k], index)) to.push_back(png_w_[k].get());
    if (cache_w_ && !png_done(cache_, index)) to.push_back(cache_w_.get());
    for (auto & w : video_w_) to.push_back(w.get());
    for (size_t k = 0; k < to.size(); ++k) {
        if (k + 1 == to.size()) { // the last writer takes the frame
            to[k]->submit(std::move(rgba), index);
            break;
        }
        std::vector<uint8_t> copy = to[k]->take_buffer();
        copy.assign(rgba.begin(), rgba.end());
        to[k]->submit(std::move(copy), index);
    }
}

std::vector<uint8_t> frame_sinks::take_buffer() {
    for (auto & w : video_w_)
        if (std::vector<uint8_t> b = w->take_buffer(); !b.empty()) return b;
    if (cache_w_)
        if (std::vector<uint8_t> b = cache_w_->take_buffer(); !b.empty()) return b;
    for (auto & w : png_w_)
        if (std::vector<uint8_t> b = w->take_buffer(); !b.empty()) return b;
    return {};
}

void frame_sinks::finish() {
    for (auto & w : png_w_) w->finish();
    if (cache_w_) cache_w_->finish();
    for (auto & w : video_w_) w->finish();
    if (!cache_.path.empty()) fs::remove_all(cache_.path);
    for (auto & sh : sheets_) {
        if (sh->done) continue;
        render::png_encoder enc;
        std::string bytes;
        enc.encode(sh->image, bytes);
        write_file_atomically(sh->path, bytes);
    }
}

} // namespace mdmp::script
