// render/yuv-convert.h against BT.601's limited-range formulas in floating point (ITU-R BT.601: Y from
// 16 to 235, U and V from 16 to 240): every luma sample within 1 of the formula, chroma of each 2x2 block
// within 1 of the formula applied to the block's mean colour, and the bad sizes refused.
#include "engine/core/error.h"
#include "render/yuv-convert.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

using namespace mdmp;
using namespace mdmp::render;

namespace {

double y_of(double r, double g, double b) { return 16 + (65.481 * r + 128.553 * g + 24.966 * b) / 255; }
double u_of(double r, double g, double b) { return 128 + (-37.797 * r - 74.203 * g + 112.0 * b) / 255; }
double v_of(double r, double g, double b) { return 128 + (112.0 * r - 93.786 * g - 18.214 * b) / 255; }

struct planes {
    std::vector<uint8_t> y, u, v;
    yuv420_planes view(int w, int h) {
        // Strides wider than the rows, as the encoder's pictures have them.
        y.assign(size_t(w + 16) * size_t(h), 0), u.assign(size_t(w / 2 + 8) * size_t(h / 2), 0), v.assign(u.size(), 0);
        return {y.data(), w + 16, u.data(), w / 2 + 8, v.data(), w / 2 + 8};
    }
};

} // namespace

TEST(YuvConvert, MatchesBt601LimitedRange) {
    constexpr int w = 64, h = 38;
    std::mt19937 rng(7);
    std::vector<uint8_t> rgba(size_t(w) * h * 4);
    for (uint8_t & c : rgba) c = uint8_t(rng() & 255);
    planes p;
    const yuv420_planes out = p.view(w, h);
    rgba_to_yuv420(rgba, w, h, out);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const uint8_t * s = &rgba[(size_t(y) * w + size_t(x)) * 4];
            EXPECT_NEAR(p.y[size_t(y) * size_t(out.y_stride) + size_t(x)], y_of(s[0], s[1], s[2]), 1.0) << x << ", " << y;
        }
    for (int y = 0; y < h / 2; ++y)
        for (int x = 0; x < w / 2; ++x) {
            double m[3] = {0, 0, 0};
            for (int k = 0; k < 4; ++k)
                for (int c = 0; c < 3; ++c) m[c] += rgba[(size_t(2 * y + k / 2) * w + size_t(2 * x + k % 2)) * 4 + size_t(c)] / 4.0;
            EXPECT_NEAR(p.u[size_t(y) * size_t(out.u_stride) + size_t(x)], u_of(m[0], m[1], m[2]), 1.0) << x << ", " << y;
            EXPECT_NEAR(p.v[size_t(y) * size_t(out.v_stride) + size_t(x)], v_of(m[0], m[1], m[2]), 1.0) << x << ", " << y;
        }
    // The padding between rows is left alone.
    EXPECT_EQ(p.y[size_t(w)], 0);
    EXPECT_EQ(p.u[size_t(w / 2)], 0);
}

TEST(YuvConvert, BlackAndWhiteAreTheRangeEnds) {
    constexpr int w = 4, h = 2;
    std::vector<uint8_t> rgba(size_t(w) * h * 4, 255);
    for (int x = 0; x < 2; ++x)
        for (int y = 0; y < 2; ++y) rgba[(size_t(y) * w + size_t(x)) * 4] = rgba[(size_t(y) * w + size_t(x)) * 4 + 1] = rgba[(size_t(y) * w + size_t(x)) * 4 + 2] = 0;
    planes p;
    const yuv420_planes out = p.view(w, h);
    rgba_to_yuv420(rgba, w, h, out);
    EXPECT_EQ(p.y[0], 16);
    EXPECT_EQ(p.y[3], 235);
    EXPECT_EQ(p.u[0], 128);
    EXPECT_EQ(p.v[1], 128);
}

TEST(YuvConvert, RefusesOddSizesAndShortFrames) {
    planes p;
    std::vector<uint8_t> rgba(size_t(5) * 4 * 4);
    EXPECT_THROW(rgba_to_yuv420(rgba, 5, 4, p.view(6, 4)), mdmp::error);
    EXPECT_THROW(rgba_to_yuv420(std::span<const uint8_t>(rgba).first(10), 4, 4, p.view(4, 4)), mdmp::error);
}
