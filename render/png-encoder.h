// PNG encoding for the frame writer: 8-bit RGB, rows unfiltered, deflated by libdeflate at level 1 (on the
// renderer's frames faster and smaller than SUB-filtered rows at level 2, and than OpenCV's default zlib;
// docs/rendering.md). Built without libdeflate it falls back to libpng's simplified writer.
// Holds its scratch buffers and compressor, so one encoder per thread.
//
//   png_encoder enc;
//   std::string png;
//   enc.encode(bgr, png);                 // cv::Mat CV_8UC3, top row first
//   enc.encode_rgba(rgba, w, h, png);     // RGBA bytes as renderer::read_rgba gives them (alpha dropped)
#pragma once
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace cv { class Mat; }

namespace mdmp::render {

class png_encoder {
public:
    png_encoder();
    ~png_encoder();
    png_encoder(const png_encoder &) = delete;
    png_encoder & operator=(const png_encoder &) = delete;

    // Replaces `out` with the PNG file of an 8-bit BGR image; throws mdmp::error when encoding fails.
    void encode(const cv::Mat & bgr, std::string & out);
    // The same from w*h RGBA pixels, top row first (the alpha is not written); throws on a size mismatch.
    void encode_rgba(std::span<const uint8_t> rgba, int w, int h, std::string & out);
    static const char * method(); // "libdeflate level 1, unfiltered rows" or "libpng (zlib, ...)"

private:
    void fill_rows(const uint8_t * src, size_t stride, int w, int h, int bytes, int r, int g, int b); // -> scanlines_
    void compress(int w, int h, std::string & out); // scanlines_ -> out
    struct compressor;
    std::unique_ptr<compressor> z_;
    std::vector<uint8_t> scanlines_; // filter byte + RGB, row after row
};

} // namespace mdmp::render
