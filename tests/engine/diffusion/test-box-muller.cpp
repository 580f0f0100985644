#include "engine/diffusion/box-muller.h"
#include "engine/diffusion/noise.h"
#include "tests/test-util.h"

#include <cmath>
#include <cstring>
#include <numbers>
#include <random>

using namespace mdmp;

namespace {

struct pairs {
    std::vector<double> u1, u2;
    void add(double a, double b) {
        u1.push_back(a);
        u2.push_back(b);
    }
};

// The transform's result and the scalar expression's, for every pair, compared as bits.
int64_t count_differences(const pairs & p) {
    const int64_t n = int64_t(p.u1.size()) * 2;
    std::vector<float> fast(static_cast<size_t>(n)), ref(static_cast<size_t>(n));
    box_muller(p.u1.data(), p.u2.data(), fast.data(), n);
    for (size_t i = 0; i < p.u1.size(); ++i) box_muller_scalar(p.u1[i], p.u2[i], ref.data() + 2 * i, 2);
    int64_t d = 0;
    for (int64_t i = 0; i < n; ++i) d += std::memcmp(&fast[size_t(i)], &ref[size_t(i)], sizeof(float)) != 0;
    return d;
}

} // namespace

TEST(BoxMuller, RandomPairsGiveTheScalarExpressionsBits) {
    std::mt19937_64 g(7);
    pairs p;
    for (int i = 0; i < 1 << 20; ++i) {
        const double a = 1.0 - double(g() >> 11) * 0x1.0p-53, b = double(g() >> 11) * 0x1.0p-53;
        p.add(a, b);
    }
    EXPECT_EQ(count_differences(p), 0);
}

TEST(BoxMuller, HardArgumentsGiveTheScalarExpressionsBits) {
    // th = 2π u2 next to the multiples of π/2 (sin or cos near zero, where the argument reduction must hold
    // its relative accuracy), u1 next to 1 (log near zero, the radius near zero, zero itself) and the
    // smallest u1 the stream makes (the largest radius).
    pairs p;
    for (int q = 0; q < 4; ++q)
        for (int d = -3000; d <= 3000; ++d) {
            const double b = q * 0.25 + d * 0x1.0p-54;
            if (b >= 0 && b < 1) p.add(0.5 + d * 0x1.0p-40, b);
        }
    for (int d = 0; d < 5000; ++d) p.add(1.0 - d * 0x1.0p-53, d * 0x1.0p-13);
    for (int d = 1; d < 5000; ++d) p.add(d * 0x1.0p-53, 1.0 - d * 0x1.0p-53);
    for (double x = 0x1.0p-53; x < 1.0; x *= 1.01) p.add(x, 0.3);
    EXPECT_EQ(count_differences(p), 0);
}

TEST(BoxMuller, DoubtfulRoundingsTakeTheScalarPathAndAreRare) {
    // u1 = 1 gives a radius of zero, which always goes through the scalar expression (the sign of zero).
    pairs zero;
    for (int i = 0; i < 16; ++i) zero.add(1.0, i / 16.0);
    const int64_t before = box_muller_fallbacks();
    EXPECT_EQ(count_differences(zero), 0);
#if defined(__AVX512F__)
    EXPECT_EQ(box_muller_fallbacks() - before, 16);
#endif
    std::mt19937_64 g(8);
    pairs p;
    for (int i = 0; i < 1 << 18; ++i) p.add(1.0 - double(g() >> 11) * 0x1.0p-53, double(g() >> 11) * 0x1.0p-53);
    const int64_t start = box_muller_fallbacks();
    EXPECT_EQ(count_differences(p), 0);
    EXPECT_LT(box_muller_fallbacks() - start, (1 << 18) / 1000); // expected about 5e-5 of the pairs
#if defined(__AVX512F__)
    EXPECT_GT(box_muller_fallbacks() - start, 0); // the check is live: some values fall within 2^-40 of a boundary
#endif
}

TEST(BoxMuller, EveryLengthWritesExactlyItsValues) {
    pairs p;
    for (int i = 0; i < 40; ++i) p.add(0.01 + i / 41.0, i / 40.0);
    for (int n = 0; n <= 80; ++n) {
        std::vector<float> out(size_t(n) + 8, 1234.0f), ref(2);
        box_muller(p.u1.data(), p.u2.data(), out.data(), n);
        for (int i = 0; i < n; i += 2) {
            box_muller_scalar(p.u1[size_t(i / 2)], p.u2[size_t(i / 2)], ref.data(), 2);
            EXPECT_EQ(out[size_t(i)], ref[0]) << "n " << n << " value " << i;
            if (i + 1 < n) {
                EXPECT_EQ(out[size_t(i) + 1], ref[1]) << "n " << n << " value " << i + 1;
            }
        }
        for (size_t i = size_t(n); i < out.size(); ++i) ASSERT_EQ(out[i], 1234.0f) << "n " << n << " wrote past its end at " << i;
    }
}

TEST(BoxMuller, SeededNoiseIsTheDocumentedStream) {
    // docs/sampling.md written out again: splitmix64 over (seed, rep, draw) seeds xoshiro256**; each pair takes
    // u1 = 1 - uniform, then u2 = uniform; normals r cos th, r sin th in double, cast to float.
    auto splitmix = [](uint64_t & x) {
        uint64_t z = (x += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    };
    auto rotl = [](uint64_t v, int k) { return (v << k) | (v >> (64 - k)); };
    const uint64_t seed = 10;
    for (auto [draw, rep, n] : {std::tuple{0, 0, 2049}, std::tuple{7, 3, 51548}, std::tuple{50, 9, 1}}) {
        uint64_t sm = seed;
        splitmix(sm);
        sm ^= uint64_t(rep) * 0xD1B54A32D192ED03ull;
        splitmix(sm);
        sm ^= uint64_t(draw) * 0x8CB92BA72F3D8DD7ull;
        uint64_t s[4] = {splitmix(sm), splitmix(sm), splitmix(sm), splitmix(sm)};
        auto uniform = [&] {
            const uint64_t r = rotl(s[1] * 5, 7) * 9, t = s[1] << 17;
            s[2] ^= s[0];
            s[3] ^= s[1];
            s[1] ^= s[2];
            s[0] ^= s[3];
            s[2] ^= t;
            s[3] = rotl(s[3], 45);
            return double(r >> 11) * 0x1.0p-53;
        };
        std::vector<float> want(static_cast<size_t>(n) + 1), got(static_cast<size_t>(n));
        for (int i = 0; i < n; i += 2) {
            const double u1 = 1.0 - uniform(), u2 = uniform();
            const double r = std::sqrt(-2.0 * std::log(u1)), th = 2.0 * std::numbers::pi * u2;
            want[size_t(i)] = float(r * std::cos(th));
            want[size_t(i) + 1] = float(r * std::sin(th));
        }
        want.resize(size_t(n));
        noise_source::seeded_with(seed).fill(draw, rep, got.data(), n);
        EXPECT_EQ(0, std::memcmp(got.data(), want.data(), size_t(n) * sizeof(float))) << "draw " << draw << " rep " << rep;
    }
}
