#include "render/frame-writer.h"

#include "engine/core/atomic-file.h"
#include "engine/core/error.h"
#include "render/png-encoder.h"
#include "render/video-encoder.h"


#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <unistd.h>

namespace mdmp::render {

namespace fs = std::filesystem;

struct frame_writer::worker_state {
    png_encoder png;
    std::string file;     // the encoded PNG
};

frame_writer::frame_writer(const frame_output & out, int width, int height)
    : out_(out), width_(width), height_(height) {
    const int n_workers = out_.what == frame_output::kind::png_sequence ? std::clamp(out_.workers, 1, 16) : 1;
    for (int i = 0; i < n_workers; ++i) state_.push_back(std::make_unique<worker_state>());
    if (out_.what == frame_output::kind::png_sequence) {
        std::error_code ec;
        fs::create_directories(out_.path, ec);
        if (!fs::is_directory(out_.path)) fail("%s: cannot create the output directory: %s", out_.path.c_str(), ec.message().c_str());
        if (access(out_.path.c_str(), W_OK) != 0) fail("%s: the output directory is not writable", out_.path.c_str());
    } else if (out_.what == frame_output::kind::video) {
        const fs::path p(out_.path);
        const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
        tmp_path_ = (dir / mdmp::format(".%s.tmp-%d.mp4", p.stem().string().c_str(), int(getpid()))).string();
        // Fail on an unwritable place before blaming the encoder.
        FILE * f = std::fopen(tmp_path_.c_str(), "wb");
        if (!f) fail("%s: cannot open for writing: %s", out_.path.c_str(), std::strerror(errno));
        std::fclose(f);
        std::remove(tmp_path_.c_str());
        try {
            video_ = std::make_unique<video_encoder>(tmp_path_, out_.path, width_, height_, out_.fps, out_.video_preset);
        } catch (...) {
            std::remove(tmp_path_.c_str());
            throw;
        }
        codec_ = video_->codec();
        video_backend_ = video_->backend();
    }
    for (int i = 0; i < n_workers; ++i) workers_.emplace_back([this, i] { run(i); });
}

frame_writer::~frame_writer() {
    {
        std::lock_guard<std::mutex> lk(mu_);
        closing_ = true;
        if (!finished_) queue_.clear(); // abandoned: drop pending frames
    }
    cv_.notify_all();
    for (auto & w : workers_)
        if (w.joinable()) w.join();
    if (!finished_ && !tmp_path_.empty()) {
        video_.reset();
        std::remove(tmp_path_.c_str());
    }
}

void frame_writer::submit(std::vector<uint8_t> && rgba) { submit(std::move(rgba), submitted_); }

void frame_writer::submit(std::vector<uint8_t> && rgba, int index) {
    std::unique_lock<std::mutex> lk(mu_);
    cv_.wait(lk, [&] { return queue_.size() < 2 * workers_.size() + 1 || error_; });
    if (error_) std::rethrow_exception(error_);
    submitted_ = index + 1;
    queue_.push_back({std::move(rgba), index});
    lk.unlock();
    cv_.notify_all();
}

std::vector<uint8_t> frame_writer::take_buffer() {
    std::lock_guard<std::mutex> lk(mu_);
    if (spare_.empty()) return {};
    std::vector<uint8_t> b = std::move(spare_.back());
    spare_.pop_back();
    return b;
}

void frame_writer::run(int worker) {
    for (;;) {
        job j;
        {
            std::unique_lock<std::mutex> lk(mu_);
            cv_.wait(lk, [&] { return !queue_.empty() || closing_; });
            if (queue_.empty()) return;
            j = std::move(queue_.front());
            queue_.pop_front();
        }
        cv_.notify_all();
        try {
            write(j, *state_[size_t(worker)]);
            std::lock_guard<std::mutex> lk(mu_);
            // Kept for take_buffer() up to what a frame loop has in flight (the queue, the renderers' frames
            // waiting for their turn, those being drawn): a buffer dropped and made again later costs a
            // fresh 3.7 MB (1280x720) to touch, about 8 ms here.
            if (spare_.size() < 2 * workers_.size() + 10) spare_.push_back(std::move(j.rgba));
        } catch (...) {
            std::lock_guard<std::mutex> lk(mu_);
            error_ = std::current_exception();
            queue_.clear();
            cv_.notify_all();
            return;
        }
    }
}

void frame_writer::write(job & j, worker_state & w) {
    if (j.rgba.size() != size_t(width_) * size_t(height_) * 4) fail("frame_writer: frame has the wrong size");
    const int index = j.index;
    if (out_.what == frame_output::kind::video) {
        video_->encode(j.rgba); // RGBA straight to YUV: no BGR step
    } else {
        w.png.encode_rgba(j.rgba, width_, height_, w.file); // top row first: no flip
        std::string path = out_.path;
        if (out_.what == frame_output::kind::png_sequence) {
            char name[256];
            std::snprintf(name, sizeof name, out_.pattern.c_str(), out_.first_index + index);
            path = (fs::path(out_.path) / name).string();
        }
        write_file_atomically(path, w.file);
    }
    ++written_;
}

namespace {

// Whether an MP4 holds its index (the 'moov' box, written last) whole: its top-level boxes tile the file.
bool has_complete_moov(const std::string & path) {
    std::FILE * f = std::fopen(path.c_str(), "rb");
    if (!f) return false;
    bool moov = false;
    const uint64_t size = uint64_t(fs::file_size(path));
    uint64_t at = 0;
    unsigned char h[16];
    while (at + 8 <= size && std::fseek(f, long(at), SEEK_SET) == 0 && std::fread(h, 1, 8, f) == 8) {
        uint64_t n = (uint64_t(h[0]) << 24) | (uint64_t(h[1]) << 16) | (uint64_t(h[2]) << 8) | h[3];
        if (n == 1) {
            if (std::fread(h + 8, 1, 8, f) != 8) break;
            n = 0;
            for (int i = 8; i < 16; ++i) n = (n << 8) | h[i];
        } else if (n == 0) {
            n = size - at;
        }
        if (n < 8 || at + n > size) break;
        if (std::memcmp(h + 4, "moov", 4) == 0) moov = true;
        at += n;
    }
    std::fclose(f);
    return moov && at == size;
}

} // namespace

void frame_writer::finish() {
    {
        std::lock_guard<std::mutex> lk(mu_);
        closing_ = true;
    }
    cv_.notify_all();
    for (auto & w : workers_)
        if (w.joinable()) w.join();
    if (error_) std::rethrow_exception(error_);
    if (video_) {
        try {
            video_->finish();
        } catch (...) {
            video_.reset();
            std::remove(tmp_path_.c_str());
            throw;
        }
        video_.reset();
        if (written_ == 0) {
            std::remove(tmp_path_.c_str());
            fail("%s: no frames were written", out_.path.c_str());
        }
        // An encoder may not report a failed write (OpenCV's does not: a full disk, EFBIG): a video cut
        // short lacks its index, written last, and must not replace a previous one.
        if (!has_complete_moov(tmp_path_)) {
            std::remove(tmp_path_.c_str());
            fail("%s: write failed (disk full?): the video is cut short (no complete 'moov' index)", out_.path.c_str());
        }
        std::error_code ec;
        fs::rename(tmp_path_, out_.path, ec);
        if (ec) {
            std::remove(tmp_path_.c_str());
            fail("%s: cannot rename the finished video into place: %s", out_.path.c_str(), ec.message().c_str());
        }
    }
    finished_ = true;
}

} // namespace mdmp::render
