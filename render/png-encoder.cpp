#include "render/png-encoder.h"

#include "engine/core/error.h"

#include <opencv2/core.hpp>

#include <cstring>

#ifdef MDMP_HAVE_LIBDEFLATE
#include <libdeflate.h>
#else
#include <opencv2/imgproc.hpp>
#include <png.h>
#endif

namespace mdmp::render {

#ifdef MDMP_HAVE_LIBDEFLATE

// Level 1 on unfiltered rows: on the renderer's frames (flat background, checkered floor) faster than any PNG
// filter at level 1 or 2 and smaller than them (docs/rendering.md): the rows repeat, and deflate finds that.
constexpr int deflate_level = 1;

struct png_encoder::compressor {
    libdeflate_compressor * c = libdeflate_alloc_compressor(deflate_level);
    ~compressor() {
        if (c) libdeflate_free_compressor(c);
    }
};

png_encoder::png_encoder() : z_(std::make_unique<compressor>()) {
    if (!z_->c) fail("PNG encoding: libdeflate could not allocate a compressor");
}

const char * png_encoder::method() { return "libdeflate level 1, unfiltered rows"; }

namespace {

void put32(std::string & s, uint32_t v) {
    const char b[4] = {char(v >> 24), char(v >> 16), char(v >> 8), char(v)};
    s.append(b, 4);
}

// Appends a chunk whose data is already in `s` from `data_at` on, after 8 reserved bytes (length, type).
void close_chunk(std::string & s, size_t chunk_at) {
    const size_t data = s.size() - chunk_at - 8;
    const uint32_t n = uint32_t(data);
    for (int k = 0; k < 4; ++k) s[chunk_at + size_t(k)] = char(n >> (24 - 8 * k));
    put32(s, uint32_t(libdeflate_crc32(0, s.data() + chunk_at + 4, data + 4)));
}

} // namespace

// PNG rows (filter byte 0, then R, G, B) from pixels of `bytes` bytes each, R, G and B at offsets r, g, b.
void png_encoder::fill_rows(const uint8_t * src, size_t stride, int w, int h, int bytes, int r, int g, int b) {
    const size_t row = 1 + 3 * size_t(w);
    scanlines_.resize(row * size_t(h));
    for (int y = 0; y < h; ++y) {
        const uint8_t * s = src + size_t(y) * stride;
        uint8_t * d = &scanlines_[size_t(y) * row];
        d[0] = 0; // filter: none
        for (int x = 0; x < w; ++x, s += bytes) d[1 + 3 * x] = s[r], d[2 + 3 * x] = s[g], d[3 + 3 * x] = s[b];
    }
}

void png_encoder::encode(const cv::Mat & bgr, std::string & out) {
    CV_Assert(bgr.type() == CV_8UC3);
    fill_rows(bgr.data, bgr.step[0], bgr.cols, bgr.rows, 3, 2, 1, 0);
    compress(bgr.cols, bgr.rows, out);
}

void png_encoder::encode_rgba(std::span<const uint8_t> rgba, int w, int h, std::string & out) {
    if (w <= 0 || h <= 0 || rgba.size() != size_t(w) * size_t(h) * 4) fail("PNG encoding: %zu bytes for a %dx%d RGBA image", rgba.size(), w, h);
    fill_rows(rgba.data(), size_t(w) * 4, w, h, 4, 0, 1, 2);
    compress(w, h, out);
}

void png_encoder::compress(int w, int h, std::string & out) {
    const size_t bound = libdeflate_zlib_compress_bound(z_->c, scanlines_.size());
    out.clear();
    out.reserve(8 + 25 + 12 + bound + 12);
    out.append("\x89PNG\r\n\x1a\n", 8);
    size_t at = out.size();
    out.append("\0\0\0\0IHDR", 8);
    put32(out, uint32_t(w));
    put32(out, uint32_t(h));
    out.append("\x08\x02\0\0\0", 5); // 8 bits, RGB, deflate, adaptive filtering, no interlace
    close_chunk(out, at);
    at = out.size();
    out.append("\0\0\0\0IDAT", 8);
    out.resize(at + 8 + bound);
    const size_t n = libdeflate_zlib_compress(z_->c, scanlines_.data(), scanlines_.size(), out.data() + at + 8, bound);
    if (n == 0) fail("PNG encoding failed (libdeflate)");
    out.resize(at + 8 + n);
    close_chunk(out, at);
    at = out.size();
    out.append("\0\0\0\0IEND", 8);
    close_chunk(out, at);
}

#else

struct png_encoder::compressor {};
png_encoder::png_encoder() = default;
const char * png_encoder::method() { return "libpng (zlib, its default filters)"; }

void png_encoder::encode_rgba(std::span<const uint8_t> rgba, int w, int h, std::string & out) {
    if (w <= 0 || h <= 0 || rgba.size() != size_t(w) * size_t(h) * 4) fail("PNG encoding: %zu bytes for a %dx%d RGBA image", rgba.size(), w, h);
    cv::Mat bgr;
    cv::cvtColor(cv::Mat(h, w, CV_8UC4, const_cast<uint8_t *>(rgba.data())), bgr, cv::COLOR_RGBA2BGR);
    encode(bgr, out);
}

void png_encoder::encode(const cv::Mat & bgr, std::string & out) {
    png_image img;
    std::memset(&img, 0, sizeof img);
    img.version = PNG_IMAGE_VERSION;
    img.width = png_uint_32(bgr.cols), img.height = png_uint_32(bgr.rows);
    img.format = PNG_FORMAT_BGR;
    png_alloc_size_t size = 0;
    const png_int_32 stride = png_int_32(bgr.step[0] / 3);
    if (!png_image_write_to_memory(&img, nullptr, &size, 0, bgr.data, stride, nullptr)) fail("PNG encoding failed: %s", img.message);
    out.resize(size);
    if (!png_image_write_to_memory(&img, out.data(), &size, 0, bgr.data, stride, nullptr)) fail("PNG encoding failed: %s", img.message);
    out.resize(size);
}

#endif

png_encoder::~png_encoder() = default;

} // namespace mdmp::render
