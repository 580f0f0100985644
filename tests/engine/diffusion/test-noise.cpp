#include "engine/diffusion/noise.h"
#include "tests/test-util.h"

#include <numeric>

using namespace mdmp;
using namespace mdmp::test;

TEST(Noise, SeededIsDeterministicAndIndependentOfRepetitionCount) {
    noise_source a = noise_source::seeded_with(10), b = noise_source::seeded_with(10), c = noise_source::seeded_with(11);
    std::vector<float> x(1001), y(1001), z(1001);
    a.fill(3, 2, x.data(), 1001);
    b.fill(3, 2, y.data(), 1001);
    c.fill(3, 2, z.data(), 1001);
    EXPECT_EQ(x, y);
    EXPECT_NE(x, z);
    b.fill(3, 1, y.data(), 1001);
    EXPECT_NE(x, y); // another repetition, another stream
    b.fill(4, 2, y.data(), 1001);
    EXPECT_NE(x, y); // another draw, another stream
}

TEST(Noise, SeededIsStandardNormal) {
    noise_source a = noise_source::seeded_with(1234);
    const int n = 200000;
    std::vector<float> x(n);
    a.fill(0, 0, x.data(), n);
    double m = 0, v = 0, k = 0;
    for (float f : x) m += f;
    m /= n;
    for (float f : x) {
        v += (f - m) * (f - m);
        k += std::pow(f - m, 4);
    }
    v /= n;
    k /= n * v * v;
    EXPECT_NEAR(m, 0.0, 0.01);   // 4.5 sigma of the mean's spread
    EXPECT_NEAR(v, 1.0, 0.015);
    EXPECT_NEAR(k, 3.0, 0.06);   // Gaussian kurtosis
    const auto within1 = std::count_if(x.begin(), x.end(), [](float f) { return std::fabs(f) < 1.0f; });
    EXPECT_NEAR(double(within1) / n, 0.682689, 0.005);
}

TEST(Noise, InjectedChecksShapeAndValues) {
    std::vector<float> v(3 * 2 * 4 * 5);
    std::iota(v.begin(), v.end(), 0.0f);
    noise_source n = noise_source::injected_from(v, {3, 2, 4, 5}, 2, 2, 4, 5, "noise.npy");
    std::vector<float> out(20);
    n.fill(2, 1, out.data(), 20);
    EXPECT_EQ(out[0], float((2 * 2 + 1) * 20));
    expect_error([&] { noise_source::injected_from(v, {3, 2, 5, 4}, 2, 2, 4, 5, "noise.npy"); }, {"noise.npy", "expected [3, 2, 4, 5]"});
    v[7] = INFINITY;
    expect_error([&] { noise_source::injected_from(v, {3, 2, 4, 5}, 2, 2, 4, 5, "noise.npy"); }, {"noise.npy", "NaN or Inf", "7"});
}

TEST(Noise, FillRepsOnThePoolEqualsOneStreamAtATime) {
    // The sampler draws every repetition's noise in parallel: the values must be each stream's own.
    const int reps = 7, n = 1001;
    noise_source a = noise_source::seeded_with(10);
    std::vector<float> serial(size_t(reps) * n), pooled(size_t(reps) * n, -1.0f), one(size_t(reps) * n, -1.0f);
    for (int r = 0; r < reps; ++r) a.fill(5, r, serial.data() + size_t(r) * n, n);
    thread_pool pool(3), single(1);
    a.fill_reps(pool, 5, reps, pooled.data(), n);
    a.fill_reps(single, 5, reps, one.data(), n);
    EXPECT_EQ(serial, pooled);
    EXPECT_EQ(serial, one);
    // Injected noise goes through the same call: a copy of its slice per repetition.
    noise_source inj = noise_source::injected_from(serial, {1, reps, 1, n}, 0, reps, 1, n, "test");
    std::vector<float> copy(serial.size());
    inj.fill_reps(pool, 0, reps, copy.data(), n);
    EXPECT_EQ(serial, copy);
}
