#include "render/mp4-muxer.h"

#include "engine/core/error.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

namespace mdmp::render {

namespace {

// Big-endian boxes into a byte vector; open() returns the box's offset for close() to patch its size.
struct box_writer {
    std::vector<uint8_t> b;

    void u8(uint32_t v) { b.push_back(uint8_t(v)); }
    void u16(uint32_t v) { u8(v >> 8), u8(v); }
    void u32(uint32_t v) { u16(v >> 16), u16(v & 0xffff); }
    void u64(uint64_t v) { u32(uint32_t(v >> 32)), u32(uint32_t(v)); }
    void zeros(size_t n) { b.insert(b.end(), n, 0); }
    void bytes(std::span<const uint8_t> s) { b.insert(b.end(), s.begin(), s.end()); }
    void tag(const char * t) { b.insert(b.end(), t, t + 4); }
    size_t open(const char * type) {
        const size_t at = b.size();
        u32(0), tag(type);
        return at;
    }
    size_t open_full(const char * type, int version, uint32_t flags) {
        const size_t at = open(type);
        u32(uint32_t(version) << 24 | flags);
        return at;
    }
    void close(size_t at) {
        const uint32_t n = uint32_t(b.size() - at);
        for (int k = 0; k < 4; ++k) b[at + size_t(k)] = uint8_t(n >> (24 - 8 * k));
    }
    void unity_matrix() {
        for (uint32_t v : {0x00010000u, 0u, 0u, 0u, 0x00010000u, 0u, 0u, 0u, 0x40000000u}) u32(v);
    }
};

} // namespace

uint32_t mp4_muxer::timescale_of(float fps, const std::string & shown_path) {
    if (!(fps > 0.0f) || !(fps <= 1000.0f)) fail("%s: a video frame rate of %g (0 < fps <= 1000)", shown_path.c_str(), double(fps));
    return uint32_t(std::lround(double(fps) * frame_ticks));
}

mp4_muxer::mp4_muxer(const std::string & path, const std::string & shown_path, int width, int height, float fps, std::span<const uint8_t> sps,
                     std::span<const uint8_t> pps)
    : shown_(shown_path), width_(width), height_(height), sps_(sps.begin(), sps.end()), pps_(pps.begin(), pps.end()) {
    if (width <= 0 || height <= 0 || width > 16384 || height > 16384) fail("%s: a %dx%d video", shown_.c_str(), width, height);
    if (sps_.size() < 4 || pps_.empty() || sps_.size() > 0xffff || pps_.size() > 0xffff) fail("%s: the encoder gave no usable SPS/PPS", shown_.c_str());
    timescale_ = timescale_of(fps, shown_);
    f_ = std::fopen(path.c_str(), "wb");
    if (!f_) fail("%s: cannot open for writing: %s", shown_.c_str(), std::strerror(errno));
    box_writer w;
    const size_t ftyp = w.open("ftyp");
    w.tag("isom"), w.u32(0x200);
    for (const char * t : {"isom", "iso2", "avc1", "mp41"}) w.tag(t);
    w.close(ftyp);
    // mdat with a 64-bit size, patched by finish(): a file past 4 GB needs no second pass.
    mdat_start_ = w.b.size();
    w.u32(1), w.tag("mdat"), w.u64(0);
    write(w.b.data(), w.b.size());
    offset_ = w.b.size();
}

mp4_muxer::~mp4_muxer() {
    if (f_) std::fclose(f_);
}

void mp4_muxer::write(const void * p, size_t n) {
    if (std::fwrite(p, 1, n, f_) != n) fail("%s: cannot write: %s", shown_.c_str(), std::strerror(errno));
}

void mp4_muxer::add(std::span<const uint8_t> sample, int64_t pts, bool keyframe) {
    if (finished_) fail("%s: a sample after the file was finished", shown_.c_str());
    if (sample.empty() || sample.size() > 0xffffffffu) fail("%s: a video sample of %zu bytes", shown_.c_str(), sample.size());
    write(sample.data(), sample.size());
    sizes_.push_back(uint32_t(sample.size()));
    offsets_.push_back(offset_);
    pts_.push_back(pts);
    if (keyframe) keyframes_.push_back(uint32_t(sizes_.size()));
    offset_ += sample.size();
}

std::vector<uint8_t> mp4_muxer::moov() const {
    const uint32_t n = uint32_t(sizes_.size());
    // Decoding times are i ticks apart; a sample shows at pts. The largest lead of decoding over presentation
    // (i - pts) shifts every composition offset to >= 0, and the edit list skips it again.
    int64_t shift = 0;
    for (uint32_t i = 0; i < n; ++i) shift = std::max<int64_t>(shift, int64_t(i) - pts_[i]);
    bool reordered = false;
    for (uint32_t i = 0; i < n; ++i) reordered |= pts_[i] != int64_t(i);
    const uint64_t media_duration = uint64_t(n) * frame_ticks;
    const uint64_t movie_duration = uint64_t(std::llround(double(n) * 1000.0 * frame_ticks / timescale_)); // mvhd in ms
    if (media_duration > 0xffffffffu) fail("%s: %u frames are more than one MP4 track of 32-bit durations holds", shown_.c_str(), n);

    box_writer w;
    const size_t moov = w.open("moov");
    const size_t mvhd = w.open_full("mvhd", 0, 0);
    w.u32(0), w.u32(0), w.u32(1000), w.u32(uint32_t(movie_duration)); // creation, modification, timescale, duration
    w.u32(0x00010000), w.u16(0x0100), w.zeros(10);                    // rate 1.0, volume 1.0, reserved
    w.unity_matrix(), w.zeros(24), w.u32(2);                          // pre_defined, next_track_ID
    w.close(mvhd);

    const size_t trak = w.open("trak");
    const size_t tkhd = w.open_full("tkhd", 0, 3); // enabled, in the movie
    w.u32(0), w.u32(0), w.u32(1), w.u32(0), w.u32(uint32_t(movie_duration));
    w.zeros(8), w.u16(0), w.u16(0), w.u16(0), w.u16(0); // reserved, layer, alternate group, volume, reserved
    w.unity_matrix(), w.u32(uint32_t(width_) << 16), w.u32(uint32_t(height_) << 16);
    w.close(tkhd);
    const size_t edts = w.open("edts");
    const size_t elst = w.open_full("elst", 0, 0);
    w.u32(1), w.u32(uint32_t(movie_duration)), w.u32(uint32_t(uint64_t(shift) * frame_ticks)), w.u32(0x00010000);
    w.close(elst);
    w.close(edts);

    const size_t mdia = w.open("mdia");
    const size_t mdhd = w.open_full("mdhd", 0, 0);
    w.u32(0), w.u32(0), w.u32(timescale_), w.u32(uint32_t(media_duration));
    w.u16(0x55c4), w.u16(0); // language "und"
    w.close(mdhd);
    const size_t hdlr = w.open_full("hdlr", 0, 0);
    w.u32(0), w.tag("vide"), w.zeros(12);
    static const char handler[] = "VideoHandler";
    w.bytes({reinterpret_cast<const uint8_t *>(handler), sizeof handler});
    w.close(hdlr);

    const size_t minf = w.open("minf");
    const size_t vmhd = w.open_full("vmhd", 0, 1);
    w.zeros(8);
    w.close(vmhd);
    const size_t dinf = w.open("dinf");
    const size_t dref = w.open_full("dref", 0, 0);
    w.u32(1);
    w.close(w.open_full("url ", 0, 1)); // the media is in this file
    w.close(dref);
    w.close(dinf);

    const size_t stbl = w.open("stbl");
    const size_t stsd = w.open_full("stsd", 0, 0);
    w.u32(1);
    const size_t avc1 = w.open("avc1");
    w.zeros(6), w.u16(1);                      // reserved, data_reference_index
    w.zeros(16), w.u16(uint32_t(width_)), w.u16(uint32_t(height_));
    w.u32(0x00480000), w.u32(0x00480000), w.u32(0), w.u16(1); // 72 dpi, reserved, one frame per sample
    w.zeros(32), w.u16(0x18), w.u16(0xffff);   // compressor name, depth, pre_defined
    const size_t avcc = w.open("avcC");
    w.u8(1), w.u8(sps_[1]), w.u8(sps_[2]), w.u8(sps_[3]); // version, profile, compatibility, level
    w.u8(0xff), w.u8(0xe1);                              // 4-byte NAL lengths, one SPS
    w.u16(uint32_t(sps_.size())), w.bytes(sps_);
    w.u8(1), w.u16(uint32_t(pps_.size())), w.bytes(pps_);
    if (const int profile = sps_[1]; profile == 100 || profile == 110 || profile == 122 || profile == 144)
        w.u8(0xfc | 1), w.u8(0xf8), w.u8(0xf8), w.u8(0); // 4:2:0, 8 bits, no SPS extensions
    w.close(avcc);
    w.close(avc1);
    w.close(stsd);

    const size_t stts = w.open_full("stts", 0, 0);
    w.u32(n ? 1 : 0);
    if (n) w.u32(n), w.u32(frame_ticks);
    w.close(stts);
    if (reordered) {
        std::vector<std::pair<uint32_t, uint32_t>> runs; // (count, offset)
        for (uint32_t i = 0; i < n; ++i) {
            const uint32_t off = uint32_t(uint64_t(pts_[i] - int64_t(i) + shift) * frame_ticks);
            if (!runs.empty() && runs.back().second == off) ++runs.back().first;
            else runs.push_back({1, off});
        }
        const size_t ctts = w.open_full("ctts", 0, 0);
        w.u32(uint32_t(runs.size()));
        for (auto [count, off] : runs) w.u32(count), w.u32(off);
        w.close(ctts);
    }
    if (keyframes_.size() != n) { // without stss every sample is a keyframe
        const size_t stss = w.open_full("stss", 0, 0);
        w.u32(uint32_t(keyframes_.size()));
        for (uint32_t k : keyframes_) w.u32(k);
        w.close(stss);
    }
    const size_t stsc = w.open_full("stsc", 0, 0); // one sample per chunk
    w.u32(n ? 1 : 0);
    if (n) w.u32(1), w.u32(1), w.u32(1);
    w.close(stsc);
    const size_t stsz = w.open_full("stsz", 0, 0);
    w.u32(0), w.u32(n);
    for (uint32_t s : sizes_) w.u32(s);
    w.close(stsz);
    const bool wide = !offsets_.empty() && offsets_.back() > 0xffffffffu;
    const size_t stco = w.open_full(wide ? "co64" : "stco", 0, 0);
    w.u32(n);
    for (uint64_t o : offsets_) wide ? w.u64(o) : w.u32(uint32_t(o));
    w.close(stco);
    w.close(stbl);
    w.close(minf);
    w.close(mdia);
    w.close(trak);
    w.close(moov);
    return std::move(w.b);
}

void mp4_muxer::finish() {
    if (finished_) return;
    finished_ = true;
    const std::vector<uint8_t> m = moov();
    write(m.data(), m.size());
    box_writer size;
    size.u64(offset_ - mdat_start_);
    if (std::fseek(f_, long(mdat_start_ + 8), SEEK_SET) != 0) fail("%s: cannot seek: %s", shown_.c_str(), std::strerror(errno));
    write(size.b.data(), size.b.size());
    const bool flushed = std::fflush(f_) == 0;
    const int err = errno;
    const bool closed = std::fclose(f_) == 0;
    f_ = nullptr;
    if (!flushed || !closed) fail("%s: cannot write: %s", shown_.c_str(), std::strerror(flushed ? errno : err));
}

} // namespace mdmp::render
