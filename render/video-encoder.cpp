#include "render/video-encoder.h"

#include "engine/core/error.h"

#include <algorithm>
#include <cstring>
#include <vector>

#ifdef MDMP_HAVE_X264
#include "render/mp4-muxer.h"
#include "render/yuv-convert.h"
#include <cstdarg>
#include <cstdio>
#include <mutex>
extern "C" {
#include <x264.h>
}
#else
#include <opencv2/core.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#endif

namespace mdmp::render {

namespace {

// The frame with its last column and row repeated up to even sizes (4:2:0 needs them).
std::span<const uint8_t> padded_to_even(std::span<const uint8_t> rgba, int w, int h, std::vector<uint8_t> & scratch) {
    if (!(w & 1) && !(h & 1)) return rgba;
    const int W = w + (w & 1), H = h + (h & 1);
    scratch.resize(size_t(W) * size_t(H) * 4);
    for (int y = 0; y < H; ++y) {
        const uint8_t * src = rgba.data() + size_t(std::min(y, h - 1)) * size_t(w) * 4;
        uint8_t * dst = scratch.data() + size_t(y) * size_t(W) * 4;
        std::memcpy(dst, src, size_t(w) * 4);
        if (W > w) std::memcpy(dst + size_t(w) * 4, src + size_t(w - 1) * 4, 4);
    }
    return scratch;
}

} // namespace

#ifdef MDMP_HAVE_X264

namespace {

// x264's first message at error level, kept for the exception rather than printed; its threads may log.
struct x264_log {
    std::mutex mu;
    std::string first;
};

void keep_x264_log(void * to, int level, const char * fmt, va_list args) {
    if (level > X264_LOG_ERROR) return;
    char line[512];
    std::vsnprintf(line, sizeof line, fmt, args);
    x264_log & l = *static_cast<x264_log *>(to);
    std::lock_guard<std::mutex> lk(l.mu);
    if (!l.first.empty()) return;
    l.first = line;
    while (!l.first.empty() && (l.first.back() == '\n' || l.first.back() == '\r')) l.first.pop_back();
}

} // namespace

struct video_encoder::impl {
    std::string shown;
    x264_log log_state;
    int width = 0, height = 0, W = 0, H = 0;
    x264_t * enc = nullptr;
    x264_picture_t in{}, out{};
    bool have_picture = false, finished = false;
    std::unique_ptr<mp4_muxer> mux;
    int64_t next_pts = 0;
    std::string codec = "avc1", backend;
    std::vector<uint8_t> scratch;

    std::string logged() {
        std::lock_guard<std::mutex> lk(log_state.mu);
        return log_state.first;
    }

    ~impl() {
        if (enc) x264_encoder_close(enc);
        if (have_picture) x264_picture_clean(&in);
    }

    void open(const std::string & path, float fps, const std::string & preset) {
        x264_param_t p;
        if (x264_param_default_preset(&p, preset.c_str(), nullptr) < 0) fail("%s: x264 has no preset '%s'", shown.c_str(), preset.c_str());
        p.pf_log = keep_x264_log;
        p.p_log_private = &log_state;
        p.i_log_level = X264_LOG_ERROR;
        p.i_width = W, p.i_height = H;
        p.i_csp = X264_CSP_I420;
        p.i_threads = X264_THREADS_AUTO; // frame threads + lookahead; they overlap the rendering
        p.b_vfr_input = 0;
        p.i_fps_num = mp4_muxer::timescale_of(fps, shown), p.i_fps_den = mp4_muxer::frame_ticks;
        p.i_timebase_num = p.i_fps_den, p.i_timebase_den = p.i_fps_num; // pts in frames
        p.i_keyint_max = 12; // seeking lands within 0.6 s at 20 fps
        p.b_annexb = 0;      // 4-byte NAL lengths, as MP4 stores them
        p.b_repeat_headers = 0; // SPS and PPS go into the sample description
        // At ultrafast, CRF's rate control is most of x264's remaining lookahead work (a half-size copy of
        // every frame and its cost estimate). A constant QP of 19 gives the same quality on rendered clips
        // (42.9 dB PSNR against CRF 23's 43.1, a better worst frame) in a 10 % smaller file, 2-4 % faster
        // end to end (docs/benchmarks.md); slower presets keep CRF 23, which their B-frames and mb-tree need.
        if (preset == "ultrafast") p.rc.i_rc_method = X264_RC_CQP, p.rc.i_qp_constant = 19;
        enc = x264_encoder_open(&p);
        if (!enc) fail("%s: x264 cannot encode %dx%d at preset '%s'%s%s", shown.c_str(), W, H, preset.c_str(), logged().empty() ? "" : ": ", logged().c_str());
        if (x264_picture_alloc(&in, X264_CSP_I420, W, H) < 0) fail("%s: out of memory for a %dx%d video frame", shown.c_str(), W, H);
        have_picture = true;
        x264_nal_t * nal = nullptr;
        int n = 0;
        if (x264_encoder_headers(enc, &nal, &n) < 0) fail("%s: x264 gave no stream headers", shown.c_str());
        std::span<const uint8_t> sps, pps;
        for (int i = 0; i < n; ++i) {
            const std::span<const uint8_t> body(nal[i].p_payload + 4, size_t(nal[i].i_payload - 4)); // after the length
            if (nal[i].i_type == NAL_SPS) sps = body;
            if (nal[i].i_type == NAL_PPS) pps = body;
        }
        mux = std::make_unique<mp4_muxer>(path, shown, W, H, fps, sps, pps);
        backend = "libx264 (preset " + preset + "), MP4 by mdmp";
    }

    // Hands a picture (or, with nullptr, a request for a delayed frame) to x264; a frame out goes to the file.
    void send(x264_picture_t * pic) {
        x264_nal_t * nal = nullptr;
        int n = 0;
        const int bytes = x264_encoder_encode(enc, &nal, &n, pic, &out);
        if (bytes < 0) fail("%s: encoding failed%s%s", shown.c_str(), logged().empty() ? "" : ": ", logged().c_str());
        // x264 keeps a frame's NALs next to each other: one MP4 sample.
        if (bytes > 0) mux->add({nal[0].p_payload, size_t(bytes)}, out.i_pts, out.b_keyframe != 0);
    }

    void encode(std::span<const uint8_t> rgba) {
        const std::span<const uint8_t> even = padded_to_even(rgba, width, height, scratch);
        rgba_to_yuv420(even, W, H, {in.img.plane[0], in.img.i_stride[0], in.img.plane[1], in.img.i_stride[1], in.img.plane[2], in.img.i_stride[2]});
        in.i_pts = next_pts++;
        send(&in);
    }

    void finish() {
        if (finished) return;
        finished = true;
        while (x264_encoder_delayed_frames(enc) > 0) send(nullptr);
        mux->finish();
    }
};

video_encoder::video_encoder(const std::string & path, const std::string & shown_path, int width, int height, float fps, const std::string & preset)
    : p_(std::make_unique<impl>()) {
    p_->shown = shown_path;
    p_->width = width, p_->height = height;
    p_->W = width + (width & 1), p_->H = height + (height & 1);
    p_->open(path, fps, preset);
}

#else // OpenCV's VideoWriter

struct video_encoder::impl {
    std::string shown;
    int width = 0, height = 0;
    cv::VideoWriter writer;
    cv::Mat bgr;
    std::vector<uint8_t> scratch;
    std::string codec, backend = "OpenCV VideoWriter";
    bool finished = false;

    void encode(std::span<const uint8_t> rgba) {
        const std::span<const uint8_t> even = padded_to_even(rgba, width, height, scratch);
        const cv::Mat m(height + (height & 1), width + (width & 1), CV_8UC4, const_cast<uint8_t *>(even.data()));
        cv::cvtColor(m, bgr, cv::COLOR_RGBA2BGR);
        writer.write(bgr);
    }
    void finish() {
        if (!finished) writer.release();
        finished = true;
    }
};

video_encoder::video_encoder(const std::string & path, const std::string & shown_path, int width, int height, float fps, const std::string &)
    : p_(std::make_unique<impl>()) {
    p_->shown = shown_path;
    p_->width = width, p_->height = height;
    const cv::Size size(width + (width & 1), height + (height & 1));
    const auto level = cv::utils::logging::getLogLevel();
    cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
    for (const char * cc : {"avc1", "mp4v"}) {
        if (p_->writer.open(path, cv::CAP_FFMPEG, cv::VideoWriter::fourcc(cc[0], cc[1], cc[2], cc[3]), double(fps), size, true)) {
            p_->codec = cc;
            break;
        }
    }
    cv::utils::logging::setLogLevel(level);
    if (p_->codec.empty())
        fail("%s: no video encoder could be opened (tried H.264 'avc1' and MPEG-4 'mp4v' through OpenCV's FFmpeg "
             "backend; is libopencv-videoio built with FFmpeg?)", shown_path.c_str());
}

#endif

video_encoder::~video_encoder() = default;

void video_encoder::encode(std::span<const uint8_t> rgba) {
    if (rgba.size() != size_t(p_->width) * size_t(p_->height) * 4) fail("%s: a frame of %zu bytes for %dx%d RGBA", p_->shown.c_str(), rgba.size(), p_->width, p_->height);
    p_->encode(rgba);
}

void video_encoder::finish() { p_->finish(); }
const std::string & video_encoder::codec() const { return p_->codec; }
const std::string & video_encoder::backend() const { return p_->backend; }

} // namespace mdmp::render
