#include "render/yuv-convert.h"

#include "engine/core/error.h"

namespace mdmp::render {

namespace {

// 8-bit fixed point (x 256) BT.601 limited-range coefficients; chroma sums four pixels, hence >> 10.
inline uint8_t luma(int r, int g, int b) { return uint8_t(((66 * r + 129 * g + 25 * b + 128) >> 8) + 16); }
inline uint8_t chroma_u(int r4, int g4, int b4) { return uint8_t(((-38 * r4 - 74 * g4 + 112 * b4 + 512) >> 10) + 128); }
inline uint8_t chroma_v(int r4, int g4, int b4) { return uint8_t(((112 * r4 - 94 * g4 - 18 * b4 + 512) >> 10) + 128); }

// Two source rows to two luma rows and one row of each chroma plane.
void convert_row_pair(const uint8_t * __restrict s0, const uint8_t * __restrict s1, uint8_t * __restrict y0, uint8_t * __restrict y1,
                      uint8_t * __restrict u, uint8_t * __restrict v, int width) {
    for (int x = 0; x < width; ++x) {
        y0[x] = luma(s0[4 * x], s0[4 * x + 1], s0[4 * x + 2]);
        y1[x] = luma(s1[4 * x], s1[4 * x + 1], s1[4 * x + 2]);
    }
    for (int x = 0; x < width / 2; ++x) {
        const int r = s0[8 * x] + s0[8 * x + 4] + s1[8 * x] + s1[8 * x + 4];
        const int g = s0[8 * x + 1] + s0[8 * x + 5] + s1[8 * x + 1] + s1[8 * x + 5];
        const int b = s0[8 * x + 2] + s0[8 * x + 6] + s1[8 * x + 2] + s1[8 * x + 6];
        u[x] = chroma_u(r, g, b);
        v[x] = chroma_v(r, g, b);
    }
}

} // namespace

void rgba_to_yuv420(std::span<const uint8_t> rgba, int width, int height, const yuv420_planes & out) {
    if (width < 2 || height < 2 || (width & 1) || (height & 1))
        fail("rgba_to_yuv420: %dx%d is not an even size of at least 2x2", width, height);
    const size_t row = size_t(width) * 4;
    if (rgba.size() != row * size_t(height)) fail("rgba_to_yuv420: %zu bytes for a %dx%d RGBA frame (expected %zu)", rgba.size(), width, height, row * size_t(height));
    for (int y = 0; y < height; y += 2) {
        const uint8_t * s0 = rgba.data() + size_t(y) * row;
        convert_row_pair(s0, s0 + row, out.y + size_t(y) * size_t(out.y_stride), out.y + size_t(y + 1) * size_t(out.y_stride),
                         out.u + size_t(y / 2) * size_t(out.u_stride), out.v + size_t(y / 2) * size_t(out.v_stride), width);
    }
}

} // namespace mdmp::render
