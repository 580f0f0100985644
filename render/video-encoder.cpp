#include "render/video-encoder.h"

#include "engine/core/error.h"

#include <algorithm>
#include <cstring>
#include <vector>

#ifdef MDMP_HAVE_LIBAV
extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/error.h>
#include <libavutil/opt.h>
}
#include "render/yuv-convert.h"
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

#ifdef MDMP_HAVE_LIBAV

namespace {

std::string av_message(int err) {
    char buf[AV_ERROR_MAX_STRING_SIZE] = {};
    av_strerror(err, buf, sizeof buf);
    return buf;
}

} // namespace

struct video_encoder::impl {
    std::string shown;
    int width = 0, height = 0, W = 0, H = 0;
    AVFormatContext * fmt = nullptr;
    AVCodecContext * enc = nullptr;
    AVStream * stream = nullptr;
    AVFrame * frame = nullptr;
    AVPacket * packet = nullptr;
    int64_t next_pts = 0;
    bool header_written = false, finished = false;
    std::string codec, backend, preset;
    std::vector<uint8_t> scratch;

    ~impl() {
        av_packet_free(&packet);
        av_frame_free(&frame);
        avcodec_free_context(&enc);
        if (fmt) {
            if (fmt->pb) avio_closep(&fmt->pb);
            avformat_free_context(fmt);
        }
    }

    // Tries H.264 (libx264), then MPEG-4 part 2; false when neither opens.
    bool open_codec(float fps) {
        struct candidate { const char * encoder; AVCodecID id; const char * fourcc; };
        for (const candidate & c : {candidate{"libx264", AV_CODEC_ID_H264, "avc1"}, candidate{"mpeg4", AV_CODEC_ID_MPEG4, "mp4v"}}) {
            const AVCodec * codec_ptr = avcodec_find_encoder_by_name(c.encoder);
            if (!codec_ptr) continue;
            avcodec_free_context(&enc);
            enc = avcodec_alloc_context3(codec_ptr);
            if (!enc) fail("%s: out of memory for the video encoder", shown.c_str());
            enc->width = W, enc->height = H;
            enc->pix_fmt = AV_PIX_FMT_YUV420P;
            enc->time_base = av_d2q(1.0 / double(fps), 1000000);
            enc->framerate = av_d2q(double(fps), 1000000);
            enc->gop_size = 12; // OpenCV's writer's choice: seeking lands within 0.6 s at 20 fps
            if (fmt->oformat->flags & AVFMT_GLOBALHEADER) enc->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
            if (c.id == AV_CODEC_ID_H264) {
                if (av_opt_set(enc->priv_data, "preset", preset.c_str(), 0) < 0) fail("%s: x264 has no preset '%s'", shown.c_str(), preset.c_str());
                enc->thread_count = 0; // x264's own choice (frame threads + lookahead); it overlaps the rendering
            } else {
                enc->bit_rate = int64_t(W) * H * 4; // MPEG-4 part 2 has no constant-quality default worth having
            }
            if (avcodec_open2(enc, codec_ptr, nullptr) == 0) {
                codec = c.fourcc;
                backend = c.id == AV_CODEC_ID_H264 ? "libavcodec (libx264, preset " + preset + ")" : "libavcodec (mpeg4)";
                return true;
            }
        }
        return false;
    }

    void open(const std::string & path, float fps) {
        if (avformat_alloc_output_context2(&fmt, nullptr, "mp4", path.c_str()) < 0 || !fmt) fail("%s: cannot create an MP4 container", shown.c_str());
        if (!open_codec(fps))
            fail("%s: no video encoder could be opened (tried H.264 'libx264' and MPEG-4 'mpeg4' in FFmpeg's libavcodec)", shown.c_str());
        stream = avformat_new_stream(fmt, nullptr);
        if (!stream) fail("%s: cannot add a video stream", shown.c_str());
        stream->time_base = enc->time_base;
        if (avcodec_parameters_from_context(stream->codecpar, enc) < 0) fail("%s: cannot set the stream's parameters", shown.c_str());
        if (const int e = avio_open(&fmt->pb, path.c_str(), AVIO_FLAG_WRITE); e < 0)
            fail("%s: cannot open for writing: %s", shown.c_str(), av_message(e).c_str());
        AVDictionary * opts = nullptr;
        av_dict_set(&opts, "fflags", "+bitexact", 0); // no encoder version strings: the same frames give the same bytes
        const int e = avformat_write_header(fmt, &opts);
        av_dict_free(&opts);
        if (e < 0) fail("%s: cannot write the MP4 header: %s", shown.c_str(), av_message(e).c_str());
        header_written = true;
        frame = av_frame_alloc();
        packet = av_packet_alloc();
        if (!frame || !packet) fail("%s: out of memory for the video frames", shown.c_str());
        frame->format = AV_PIX_FMT_YUV420P, frame->width = W, frame->height = H;
        if (av_frame_get_buffer(frame, 0) < 0) fail("%s: out of memory for a %dx%d video frame", shown.c_str(), W, H);
    }

    // Sends a frame (or the end, nullptr) and writes every packet the encoder has ready.
    void send(const AVFrame * f) {
        if (const int e = avcodec_send_frame(enc, f); e < 0) fail("%s: encoding failed: %s", shown.c_str(), av_message(e).c_str());
        for (;;) {
            const int e = avcodec_receive_packet(enc, packet);
            if (e == AVERROR(EAGAIN) || e == AVERROR_EOF) return;
            if (e < 0) fail("%s: encoding failed: %s", shown.c_str(), av_message(e).c_str());
            if (packet->duration <= 0) packet->duration = 1; // one frame: the last sample needs it, or readers drop it
            av_packet_rescale_ts(packet, enc->time_base, stream->time_base);
            packet->stream_index = stream->index;
            const int w = av_interleaved_write_frame(fmt, packet);
            if (w < 0) fail("%s: cannot write: %s", shown.c_str(), av_message(w).c_str());
        }
    }

    void encode(std::span<const uint8_t> rgba) {
        const std::span<const uint8_t> even = padded_to_even(rgba, width, height, scratch);
        if (av_frame_make_writable(frame) < 0) fail("%s: out of memory for a video frame", shown.c_str());
        rgba_to_yuv420(even, W, H, {frame->data[0], frame->linesize[0], frame->data[1], frame->linesize[1], frame->data[2], frame->linesize[2]});
        frame->pts = next_pts++;
        send(frame);
    }

    void finish() {
        if (finished) return;
        finished = true;
        send(nullptr);
        if (const int e = av_write_trailer(fmt); e < 0) fail("%s: cannot finish the MP4: %s", shown.c_str(), av_message(e).c_str());
        if (const int e = avio_closep(&fmt->pb); e < 0) fail("%s: cannot close: %s", shown.c_str(), av_message(e).c_str());
    }
};

video_encoder::video_encoder(const std::string & path, const std::string & shown_path, int width, int height, float fps, const std::string & preset)
    : p_(std::make_unique<impl>()) {
    av_log_set_level(AV_LOG_ERROR);
    p_->shown = shown_path;
    p_->preset = preset;
    p_->width = width, p_->height = height;
    p_->W = width + (width & 1), p_->H = height + (height & 1);
    p_->open(path, fps);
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
