// Reading a PNG back as RGBA8 (a resumed render re-encodes a video from the frames it kept), through
// libpng's simplified API: any bit depth, palette, grey or alpha, converted to 8-bit RGBA.
//
//   std::vector<uint8_t> rgba = read_png_rgba("frame_00012.png", 1280, 720); // empty: missing, corrupt or another size
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace mdmp::render {

// width*height*4 bytes, top row first; empty when the file is missing, is not a readable PNG or has another
// size (the caller then renders the frame again).
std::vector<uint8_t> read_png_rgba(const std::string & path, int width, int height);

} // namespace mdmp::render
