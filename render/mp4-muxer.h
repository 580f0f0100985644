// An MP4 (ISO/IEC 14496-12 and -15) with one H.264 video track, written as the encoder hands out access
// units: `ftyp`, then the samples into `mdat` as they come, then `moov` with the sample tables when the file
// is finished. Constant frame rate; samples in decoding order with their presentation index, so reordered
// (B-) frames get a `ctts` and an edit list that starts the track at its first picture. Nothing in the file
// depends on the time or the library version: the same samples give the same bytes.
//
//   mp4_muxer m("clip.mp4.tmp", "clip.mp4", 1280, 720, 20.0f, sps, pps);  // throws naming shown_path
//   m.add(sample, /*presentation index*/ 0, /*keyframe*/ true);          // NALs, each after a 4-byte length
//   m.finish();                                                          // writes moov and closes
#pragma once
#include <cstdint>
#include <cstdio>
#include <span>
#include <string>
#include <vector>

namespace mdmp::render {

class mp4_muxer {
public:
    // sps, pps: one NAL each, without a start code or a length; width and height as coded (even).
    mp4_muxer(const std::string & path, const std::string & shown_path, int width, int height, float fps, std::span<const uint8_t> sps,
              std::span<const uint8_t> pps);
    ~mp4_muxer();
    mp4_muxer(const mp4_muxer &) = delete;
    mp4_muxer & operator=(const mp4_muxer &) = delete;

    // One access unit in decoding order; `pts` counts frames from 0 in presentation order.
    void add(std::span<const uint8_t> sample, int64_t pts, bool keyframe);
    void finish(); // idempotent; throws on a failed write, naming the file
    // The frame rate as timescale / frame_ticks (ticks of the media clock per frame); throws naming
    // shown_path outside 0 < fps <= 1000.
    static uint32_t timescale_of(float fps, const std::string & shown_path);
    static constexpr uint32_t frame_ticks = 1000;

private:
    void write(const void * p, size_t n);
    std::vector<uint8_t> moov() const;

    std::string shown_;
    FILE * f_ = nullptr;
    int width_ = 0, height_ = 0;
    uint32_t timescale_ = 0;
    std::vector<uint8_t> sps_, pps_;
    uint64_t mdat_start_ = 0, offset_ = 0; // the mdat box's offset, the next sample's
    std::vector<uint32_t> sizes_;
    std::vector<uint64_t> offsets_;
    std::vector<int64_t> pts_;
    std::vector<uint32_t> keyframes_; // 1-based sample numbers
    bool finished_ = false;
};

} // namespace mdmp::render
