// RGBA8 frames to planar YUV 4:2:0 for the video encoder: BT.601 with limited range (Y 16..235, U and V
// 16..240), the colours FFmpeg's converter gives by default, chroma the average of each 2x2 block. Written as
// plain integer loops over rows that the compiler vectorises; FFmpeg's swscale took 1.9 ms a 1280x720 frame here.
#pragma once
#include <cstdint>
#include <span>

namespace mdmp::render {

struct yuv420_planes {
    uint8_t * y = nullptr;
    int y_stride = 0; // bytes per row
    uint8_t * u = nullptr;
    int u_stride = 0;
    uint8_t * v = nullptr;
    int v_stride = 0;
};

// rgba: width x height pixels, top row first, tightly packed; width and height even (throws otherwise).
void rgba_to_yuv420(std::span<const uint8_t> rgba, int width, int height, const yuv420_planes & out);

} // namespace mdmp::render
