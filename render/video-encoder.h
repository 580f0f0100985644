// MP4 files from RGBA frames. With FFmpeg's libraries (libavcodec, libavformat, libswscale: the packages
// libopencv-dev pulls in) the encoder is driven directly: H.264 through libx264 at a preset of the caller's
// ("ultrafast" by default: about a third of the CPU of the "medium" that OpenCV's writer leaves it at, for
// the same constant quality, in files about twice as large), RGBA converted to 4:2:0 in one swscale pass. Without them, OpenCV's VideoWriter does it. Either way
// 'avc1' (H.264) comes first and 'mp4v' (MPEG-4 part 2) is the fallback; odd sizes are padded to even by
// repeating the last column and row.
//
//   video_encoder v("clip.mp4.tmp", 1280, 720, 20.0f);   // throws naming the file when nothing opens
//   v.encode(rgba);                                       // width*height*4 bytes, top row first
//   v.finish();                                           // flushes and closes; the caller renames
#pragma once
#include <cstdint>
#include <memory>
#include <span>
#include <string>

namespace mdmp::render {

inline constexpr const char * default_video_preset = "ultrafast";

class video_encoder {
public:
    // `shown_path` names the file in errors (the caller writes to a temporary `path`).
    // `preset`: x264's (ultrafast ... veryslow); ignored by the OpenCV fallback.
    video_encoder(const std::string & path, const std::string & shown_path, int width, int height, float fps,
                  const std::string & preset = default_video_preset);
    ~video_encoder();
    video_encoder(const video_encoder &) = delete;
    video_encoder & operator=(const video_encoder &) = delete;

    void encode(std::span<const uint8_t> rgba);
    void finish();                                // idempotent; the destructor closes an unfinished file too
    const std::string & codec() const;            // "avc1" or "mp4v"
    const std::string & backend() const;          // "libavcodec (libx264, preset ultrafast)" or "OpenCV VideoWriter"

    struct impl;

private:
    std::unique_ptr<impl> p_;
};

} // namespace mdmp::render
