// PNG encoding for the frame writer: 8-bit RGB, every row SUB-filtered, deflated by libdeflate at level 2
// (about a third faster than OpenCV's default zlib level 1 + RLE on our frames, and about 18% smaller;
// docs/rendering.md). Built without libdeflate it falls back to libpng's simplified writer.
// Holds its scratch buffers and compressor, so one encoder per thread.
//
//   png_encoder enc;
//   std::string png;
//   enc.encode(bgr, png);      // cv::Mat CV_8UC3, top row first
#pragma once
#include <cstdint>
#include <memory>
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
    static const char * method(); // "libdeflate level 2, SUB filter" or "libpng (zlib, ...)"

private:
    struct compressor;
    std::unique_ptr<compressor> z_;
    std::vector<uint8_t> scanlines_; // filter byte + filtered RGB, row after row
};

} // namespace mdmp::render
