// MP4 files from RGBA frames. With libx264 (libx264-dev) the encoder is driven directly: H.264 at a preset
// of the caller's ("ultrafast" by default: about a third of the CPU of "medium", for the same constant
// quality, in files about twice as large), RGBA converted to 4:2:0 by yuv-convert.h, the file written by
// mp4-muxer.h. Without it, OpenCV's VideoWriter does it, 'avc1' (H.264) first and 'mp4v' (MPEG-4 part 2)
// as the fallback. Odd sizes are padded to even by repeating the last column and row.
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
    const std::string & backend() const;          // "libx264 (preset ultrafast), MP4 by mdmp" or "OpenCV VideoWriter"

    struct impl;

private:
    std::unique_ptr<impl> p_;
};

} // namespace mdmp::render
