// The MP4 muxer (render/mp4-muxer.h), read back by a box parser of the test's own written from ISO/IEC
// 14496-12: the boxes add up to the file, the sample tables point at the samples' bytes, decoding plus
// composition offsets minus the edit list give each sample's presentation time, keyframes are listed. Then
// a video with reordered (B-) frames through the encoder, decoded by FFmpeg (OpenCV's reader): every
// picture comes back in presentation order.
#include "render/mp4-muxer.h"
#include "render/video-encoder.h"
#include "tests/render/render-test-util.h"

#include <opencv2/videoio.hpp>

#include <map>

using namespace mdmp;
using namespace mdmp::render;
using mdmp::render::test::error_message;
using mdmp::render::test::out_dir;

namespace {

std::string read_file(const std::string & path) {
    std::ifstream f(path, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(f)), {});
}

uint64_t be(const std::string & s, size_t at, int bytes) {
    uint64_t v = 0;
    for (int k = 0; k < bytes; ++k) v = v << 8 | uint8_t(s.at(at + size_t(k)));
    return v;
}

// Every box by its path ("moov/trak/mdia/mdhd"): where its payload starts and how long it is.
struct box { size_t payload = 0, size = 0; };
using box_map = std::map<std::string, box>;

void parse_boxes(const std::string & s, size_t from, size_t to, const std::string & prefix, box_map & out, size_t & top_total) {
    static const std::map<std::string, size_t> containers = {{"moov", 0}, {"trak", 0}, {"edts", 0}, {"mdia", 0}, {"minf", 0}, {"dinf", 0},
                                                             {"stbl", 0}, {"stsd", 8}, {"avc1", 78}};
    for (size_t at = from; at < to;) {
        uint64_t size = be(s, at, 4);
        const std::string type = s.substr(at + 4, 4);
        size_t header = 8;
        if (size == 1) size = be(s, at + 8, 8), header = 16;
        ASSERT_GE(size, header) << type;
        ASSERT_LE(at + size, to) << type << " runs past its parent";
        const std::string path = prefix.empty() ? type : prefix + "/" + type;
        out[path] = {at + header, size_t(size) - header};
        if (prefix.empty()) top_total += size_t(size);
        if (auto c = containers.find(type); c != containers.end()) parse_boxes(s, at + header + c->second, at + size_t(size), path, out, top_total);
        at += size_t(size);
    }
}

box_map parse(const std::string & s) {
    box_map m;
    size_t total = 0;
    parse_boxes(s, 0, s.size(), "", m, total);
    EXPECT_EQ(total, s.size()) << "the top-level boxes do not add up to the file";
    return m;
}

const std::vector<uint8_t> sps = {0x67, 100, 0, 31, 0xac, 0xd9, 0x40}, pps = {0x68, 0xeb, 0xe3, 0xcb};

std::vector<uint8_t> sample_bytes(int i) { return std::vector<uint8_t>(size_t(10 + 7 * i), uint8_t(0x30 + i)); }

std::string mux(const std::string & name, const std::vector<int64_t> & pts, const std::vector<bool> & key, float fps) {
    const std::string path = out_dir() + "/" + name;
    mp4_muxer m(path, name, 160, 90, fps, sps, pps);
    for (size_t i = 0; i < pts.size(); ++i) m.add(sample_bytes(int(i)), pts[i], key[i]);
    m.finish();
    return read_file(path);
}

} // namespace

TEST(Mp4Muxer, TablesDescribeTheSamples) {
    // Decoding order of a stream with two B-frames between references; keyframes at pts 0 and 6.
    const std::vector<int64_t> pts = {0, 3, 1, 2, 6, 4, 5, 9, 7, 8};
    const std::vector<bool> key = {true, false, false, false, true, false, false, false, false, false};
    const std::string s = mux("tables.mp4", pts, key, 12.5f);
    const box_map b = parse(s);
    for (const char * p : {"ftyp", "mdat", "moov/mvhd", "moov/trak/tkhd", "moov/trak/edts/elst", "moov/trak/mdia/mdhd", "moov/trak/mdia/hdlr",
                           "moov/trak/mdia/minf/stbl/stsd/avc1/avcC", "moov/trak/mdia/minf/stbl/stts", "moov/trak/mdia/minf/stbl/ctts",
                           "moov/trak/mdia/minf/stbl/stss", "moov/trak/mdia/minf/stbl/stsz", "moov/trak/mdia/minf/stbl/stco"})
        ASSERT_TRUE(b.count(p)) << p;
    const std::string stbl = "moov/trak/mdia/minf/stbl/";
    const size_t n = pts.size();

    // Sizes and offsets find every sample's bytes; mdat holds exactly the samples.
    const box stsz = b.at(stbl + "stsz"), stco = b.at(stbl + "stco"), mdat = b.at("mdat");
    ASSERT_EQ(be(s, stsz.payload + 8, 4), n);
    ASSERT_EQ(be(s, stco.payload + 4, 4), n);
    size_t total = 0;
    for (size_t i = 0; i < n; ++i) {
        const std::vector<uint8_t> want = sample_bytes(int(i));
        EXPECT_EQ(be(s, stsz.payload + 12 + 4 * i, 4), want.size()) << "sample " << i;
        const size_t off = size_t(be(s, stco.payload + 8 + 4 * i, 4));
        EXPECT_EQ(s.substr(off, want.size()), std::string(want.begin(), want.end())) << "sample " << i;
        total += want.size();
    }
    EXPECT_EQ(mdat.size, total);

    // 12.5 frames/s: the media clock's timescale over the one decoding delta.
    const box mdhd = b.at("moov/trak/mdia/mdhd"), stts = b.at(stbl + "stts");
    const uint64_t timescale = be(s, mdhd.payload + 12, 4);
    ASSERT_EQ(be(s, stts.payload + 4, 4), 1u);
    EXPECT_EQ(be(s, stts.payload + 8, 4), n);
    const uint64_t delta = be(s, stts.payload + 12, 4);
    EXPECT_DOUBLE_EQ(double(timescale) / double(delta), 12.5);
    EXPECT_EQ(be(s, mdhd.payload + 16, 4), n * delta);
    EXPECT_EQ(be(s, b.at("moov/mvhd").payload + 16, 4), 800u) << "10 frames at 12.5 fps are 800 ms";

    // Presentation time = decoding time + composition offset - the edit's start, for every sample.
    const box ctts = b.at(stbl + "ctts"), elst = b.at("moov/trak/edts/elst");
    ASSERT_EQ(be(s, elst.payload + 4, 4), 1u);
    const uint64_t media_start = be(s, elst.payload + 12, 4);
    std::vector<uint64_t> offsets;
    for (uint64_t e = 0, runs = be(s, ctts.payload + 4, 4); e < runs; ++e)
        for (uint64_t k = 0, count = be(s, ctts.payload + 8 + 8 * e, 4); k < count; ++k) offsets.push_back(be(s, ctts.payload + 12 + 8 * e, 4));
    ASSERT_EQ(offsets.size(), n);
    for (size_t i = 0; i < n; ++i) EXPECT_EQ(int64_t(i * delta + offsets[i]) - int64_t(media_start), pts[i] * int64_t(delta)) << "sample " << i;

    // Keyframes by 1-based sample number; the sample description carries the SPS's profile and both NALs.
    const box stss = b.at(stbl + "stss");
    ASSERT_EQ(be(s, stss.payload + 4, 4), 2u);
    EXPECT_EQ(be(s, stss.payload + 8, 4), 1u);
    EXPECT_EQ(be(s, stss.payload + 12, 4), 5u);
    const box avcc = b.at(stbl + "stsd/avc1/avcC");
    EXPECT_EQ(be(s, avcc.payload + 1, 1), 100u);
    EXPECT_EQ(be(s, avcc.payload + 6, 2), sps.size());
    EXPECT_EQ(s.substr(avcc.payload + 8, sps.size()), std::string(sps.begin(), sps.end()));
    EXPECT_EQ(s.substr(avcc.payload + 8 + sps.size() + 3, pps.size()), std::string(pps.begin(), pps.end()));
    EXPECT_EQ(avcc.size, 8 + sps.size() + 3 + pps.size() + 4) << "High profile: the chroma and bit-depth bytes follow";

    EXPECT_EQ(mux("tables-again.mp4", pts, key, 12.5f), s) << "the same samples gave different bytes";
}

TEST(Mp4Muxer, FramesInOrderHaveNoOffsetsAndAllKeyframesNoList) {
    const std::string s = mux("in-order.mp4", {0, 1, 2, 3}, {true, true, true, true}, 20.0f);
    const box_map b = parse(s);
    EXPECT_FALSE(b.count("moov/trak/mdia/minf/stbl/ctts"));
    EXPECT_FALSE(b.count("moov/trak/mdia/minf/stbl/stss")) << "without stss every sample is a keyframe";
    EXPECT_EQ(be(s, b.at("moov/trak/edts/elst").payload + 12, 4), 0u);
    EXPECT_EQ(be(s, b.at("moov/mvhd").payload + 16, 4), 200u);
    EXPECT_EQ(be(s, b.at("moov/trak/mdia/mdhd").payload + 12, 4), 20000u);
}

TEST(Mp4Muxer, ErrorsNameTheFile) {
    EXPECT_NE(error_message([] { mp4_muxer("/nonexistent-dir/x.mp4", "shown.mp4", 160, 90, 20.0f, sps, pps); }).find("shown.mp4: cannot open"), std::string::npos);
    EXPECT_NE(error_message([] { mp4_muxer(out_dir() + "/bad.mp4", "shown.mp4", 160, 90, 0.0f, sps, pps); }).find("frame rate"), std::string::npos);
    EXPECT_NE(error_message([] { mp4_muxer(out_dir() + "/bad.mp4", "shown.mp4", 160, 90, 20.0f, {}, pps); }).find("shown.mp4: the encoder gave no usable SPS"),
              std::string::npos);
}

// x264's "medium" codes B-frames: the file stores them in decoding order, and a reader must show each picture
// at its own time. A bright bar moves 5 pixels a frame; the decoded bar must be where that frame drew it.
TEST(Mp4Muxer, ReorderedFramesDecodeInPresentationOrder) {
    constexpr int w = 160, h = 90, frames = 24;
    const std::string path = out_dir() + "/reordered.mp4";
    std::string backend;
    {
        video_encoder v(path, path, w, h, 20.0f, "medium");
        backend = v.backend();
        for (int f = 0; f < frames; ++f) {
            std::vector<uint8_t> rgba(size_t(w) * h * 4, 0);
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x) {
                    uint8_t * p = &rgba[(size_t(y) * w + size_t(x)) * 4];
                    const bool bar = x >= 10 + 5 * f && x < 18 + 5 * f;
                    p[0] = p[1] = p[2] = bar ? 235 : uint8_t(30 + y / 3);
                    p[3] = 255;
                }
            v.encode(rgba);
        }
        v.finish();
    }
    if (backend.rfind("libx264", 0) == 0) {
        const box_map b = parse(read_file(path));
        EXPECT_TRUE(b.count("moov/trak/mdia/minf/stbl/ctts")) << "x264 medium coded no B-frames: the test shows nothing";
    }
    cv::VideoCapture cap(path, cv::CAP_FFMPEG);
    ASSERT_TRUE(cap.isOpened()) << path;
    EXPECT_NEAR(cap.get(cv::CAP_PROP_FPS), 20.0, 1e-6);
    cv::Mat m;
    int n = 0;
    while (cap.read(m)) {
        // The bar's centre: the mean column of the bright pixels on the middle row.
        double sum = 0, count = 0;
        for (int x = 0; x < m.cols; ++x)
            if (m.at<cv::Vec3b>(h / 2, x)[1] > 150) sum += x, ++count;
        ASSERT_GT(count, 0) << "frame " << n;
        EXPECT_NEAR(sum / count, 13.5 + 5 * n, 1.0) << "frame " << n << " shows another frame's picture";
        ++n;
    }
    EXPECT_EQ(n, frames);
}
