// One head of attention (attention.h) against softmax(scale·QKᵀ)·V in double precision: fp32, and
// bf16 against the same formula on bf16-rounded Q, K, V and probabilities. Shapes cover the row-block
// and column-vector remainders; strided rows as in the qkv buffer; scratch full of NaN, so any
// padding the kernel reads without writing it first shows up.
#include "engine/network/attention.h"
#include "engine/network/forward.h"
#include "engine/network/gemm-onednn.h"
#include "tests/test-util.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

using namespace mdmp;

namespace {

struct head_case {
    int S, hd;
    int ld, ldo;
    fvec q, k, v;
};

head_case make_case(int S, int hd, unsigned seed) {
    head_case c{S, hd, 3 * hd + 8, hd + 16, {}, {}, {}};
    std::mt19937 rng(seed);
    std::normal_distribution<float> n(0.0f, 1.0f);
    for (fvec * x : {&c.q, &c.k, &c.v}) {
        x->assign(size_t(S) * c.ld, std::numeric_limits<float>::quiet_NaN()); // columns past hd must not be read
        for (int i = 0; i < S; ++i)
            for (int d = 0; d < hd; ++d) (*x)[size_t(i) * c.ld + d] = 1.5f * n(rng);
    }
    return c;
}

float round_bf16(float x) {
    bf16_t h;
    to_bf16(&x, &h, 1);
    return bf16_to_float(h);
}

// How the reference rounds: not at all; or Q, K, V and exp(s − max) to bf16 before the division by
// their sum (the fused kernel); or Q, K, V and the probabilities after it (the unfused GEMM path).
enum class rounding { none, bf16_before_sum, bf16_after_sum };

std::vector<double> reference(const head_case & c, float scale, rounding rd) {
    const bool bf16 = rd != rounding::none;
    const auto in = [&](const fvec & x, int i, int d) { return double(bf16 ? round_bf16(x[size_t(i) * c.ld + d]) : x[size_t(i) * c.ld + d]); };
    std::vector<double> out(size_t(c.S) * c.hd, 0.0), p(size_t(c.S));
    for (int i = 0; i < c.S; ++i) {
        double mx = -1e300;
        for (int j = 0; j < c.S; ++j) {
            double s = 0;
            for (int d = 0; d < c.hd; ++d) s += in(c.q, i, d) * in(c.k, j, d);
            p[size_t(j)] = float(float(s) * scale);
            mx = std::max(mx, p[size_t(j)]);
        }
        double sum = 0;
        for (double & x : p) sum += (x = std::exp(x - mx));
        for (int j = 0; j < c.S; ++j) {
            const double e = p[size_t(j)];
            const double pj = rd == rounding::bf16_before_sum ? double(round_bf16(float(e))) / sum
                              : rd == rounding::bf16_after_sum ? double(round_bf16(float(e / sum)))
                                                               : e / sum;
            for (int d = 0; d < c.hd; ++d) out[size_t(i) * c.hd + d] += pj * in(c.v, j, d);
        }
    }
    return out;
}

// Runs one head with NaN-filled scratch and output padding; returns the max |Δ| to the reference.
double run_case(const head_case & c, gemm_options o, bool fused, const std::vector<double> & ref, float scale) {
    fvec scratch(attention_scratch_floats(c.S, c.hd), std::numeric_limits<float>::quiet_NaN());
    fvec out(size_t(c.S) * c.ldo, -7.0f);
    if (fused) attention_head(o, c.S, c.hd, c.q.data(), c.k.data(), c.v.data(), c.ld, scale, out.data(), c.ldo, scratch.data());
    else attention_head_unfused(o, c.S, c.hd, c.q.data(), c.k.data(), c.v.data(), c.ld, scale, out.data(), c.ldo, scratch.data());
    double err = 0;
    for (int i = 0; i < c.S; ++i) {
        for (int d = 0; d < c.hd; ++d) {
            const float y = out[size_t(i) * c.ldo + d];
            if (!std::isfinite(y)) return std::numeric_limits<double>::infinity();
            err = std::max(err, std::fabs(double(y) - ref[size_t(i) * c.hd + d]));
        }
        for (int d = c.hd; d < c.ldo; ++d) EXPECT_EQ(out[size_t(i) * c.ldo + d], -7.0f) << "row " << i << " written past hd";
    }
    return err;
}

const int sizes[][2] = {{1, 16}, {5, 16}, {7, 32}, {17, 48}, {33, 64}, {64, 64}, {197, 64}, {197, 128}, {6, 128}};

} // namespace

TEST(Attention, Fp32MatchesDoubleReference) {
    if (!attention_fused(gemm_precision::fp32, 64)) GTEST_SKIP() << "no fused fp32 attention in this build (no AVX-512)";
    unsigned seed = 1;
    for (const auto & sz : sizes) {
        const head_case c = make_case(sz[0], sz[1], seed++);
        const float scale = 1.0f / std::sqrt(float(c.hd));
        const std::vector<double> ref = reference(c, scale, rounding::none);
        EXPECT_LT(run_case(c, {gemm_backend::openblas, gemm_precision::fp32}, true, ref, scale), 2e-5) << "S " << c.S << " hd " << c.hd;
        // The unfused path is the yardstick: the fused one must be as close.
        EXPECT_LT(run_case(c, {gemm_backend::openblas, gemm_precision::fp32}, false, ref, scale), 2e-5) << "S " << c.S << " hd " << c.hd;
    }
}

TEST(Attention, Bf16MatchesRoundedReference) {
    if (!onednn_available()) GTEST_SKIP() << "bf16 needs oneDNN in this build";
    unsigned seed = 100;
    for (const auto & sz : sizes) {
        const head_case c = make_case(sz[0], sz[1], seed++);
        const float scale = 1.0f / std::sqrt(float(c.hd));
        const std::vector<double> ref16 = reference(c, scale, rounding::bf16_before_sum), ref16n = reference(c, scale, rounding::bf16_after_sum),
                                  ref32 = reference(c, scale, rounding::none);
        const bool fused = attention_fused(gemm_precision::bf16, c.hd);
        const gemm_options o{gemm_backend::onednn, gemm_precision::bf16};
        // A probability can round the other way from the double reference's: one bf16 step of one
        // term, at most 2^-8 · |v| ≈ 0.03 here, and rarely more than one per row.
        EXPECT_LT(run_case(c, o, true, fused ? ref16 : ref16n, scale), 0.03) << "S " << c.S << " hd " << c.hd;
        EXPECT_LT(run_case(c, o, false, ref16n, scale), 0.03) << "S " << c.S << " hd " << c.hd;
        // And bf16 stays a rounding of fp32, not something else.
        EXPECT_LT(run_case(c, o, true, ref32, scale), 0.15) << "S " << c.S << " hd " << c.hd;
    }
}

TEST(Attention, FusedTypicalErrorIsAtRoundingLevel) {
    // The max above bounds outliers; the mean shows the kernel is as accurate as the library path.
    if (!attention_fused(gemm_precision::bf16, 64) || !onednn_available()) GTEST_SKIP() << "no fused bf16 attention in this build";
    const head_case c = make_case(197, 64, 7);
    const float scale = 0.125f;
    for (bool fused : {true, false}) {
        const std::vector<double> ref = reference(c, scale, fused ? rounding::bf16_before_sum : rounding::bf16_after_sum);
        fvec scratch(attention_scratch_floats(c.S, c.hd)), out(size_t(c.S) * c.ldo);
        const gemm_options o{gemm_backend::onednn, gemm_precision::bf16};
        if (fused) attention_head(o, c.S, c.hd, c.q.data(), c.k.data(), c.v.data(), c.ld, scale, out.data(), c.ldo, scratch.data());
        else attention_head_unfused(o, c.S, c.hd, c.q.data(), c.k.data(), c.v.data(), c.ld, scale, out.data(), c.ldo, scratch.data());
        double mean = 0;
        for (int i = 0; i < c.S; ++i)
            for (int d = 0; d < c.hd; ++d) mean += std::fabs(out[size_t(i) * c.ldo + d] - ref[size_t(i) * c.hd + d]);
        mean /= double(c.S) * c.hd;
        EXPECT_LT(mean, 2e-4) << (fused ? "fused" : "unfused");
    }
}

TEST(Attention, SameBitsWhateverTheScratchHeld) {
    const head_case c = make_case(197, 64, 3);
    for (gemm_precision p : {gemm_precision::fp32, gemm_precision::bf16}) {
        if (p == gemm_precision::bf16 && !onednn_available()) continue;
        const gemm_options o{p == gemm_precision::bf16 ? gemm_backend::onednn : gemm_backend::openblas, p};
        fvec a(size_t(c.S) * c.ldo), b(size_t(c.S) * c.ldo);
        fvec s1(attention_scratch_floats(c.S, c.hd), 0.0f), s2(attention_scratch_floats(c.S, c.hd), 1e30f);
        attention_head(o, c.S, c.hd, c.q.data(), c.k.data(), c.v.data(), c.ld, 0.125f, a.data(), c.ldo, s1.data());
        attention_head(o, c.S, c.hd, c.q.data(), c.k.data(), c.v.data(), c.ld, 0.125f, b.data(), c.ldo, s2.data());
        EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.size() * sizeof(float))) << gemm_precision_name(p);
    }
}

// Rows already rounded to bf16 (the forward's qkv epilogue) give the same bits as the f32 rows rounded
// inside the kernel; the NaN columns past hd are not read either way.
TEST(Attention, Bf16RowsGiveTheSameBitsAsRoundingInside) {
    if (!attention_fused(gemm_precision::bf16, 64) || !onednn_available()) GTEST_SKIP() << "no fused bf16 attention in this build";
    const gemm_options o{gemm_backend::onednn, gemm_precision::bf16};
    for (auto [S, hd] : {std::pair{197, 64}, std::pair{51, 128}, std::pair{1, 32}, std::pair{32, 64}}) {
        const head_case c = make_case(S, hd, 5);
        std::vector<bf16_t> q16(c.q.size()), k16(c.k.size()), v16(c.v.size());
        to_bf16(c.q.data(), q16.data(), q16.size());
        to_bf16(c.k.data(), k16.data(), k16.size());
        to_bf16(c.v.data(), v16.data(), v16.size());
        fvec a(size_t(S) * c.ldo), b(size_t(S) * c.ldo), scratch(attention_scratch_floats(S, hd));
        attention_head(o, S, hd, c.q.data(), c.k.data(), c.v.data(), c.ld, 0.125f, a.data(), c.ldo, scratch.data());
        attention_head_bf16(S, hd, q16.data(), k16.data(), v16.data(), c.ld, 0.125f, b.data(), c.ldo, scratch.data());
        EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.size() * sizeof(float))) << "S " << S << " hd " << hd;
        EXPECT_TRUE(std::isfinite(b[0])) << "S " << S << " hd " << hd;
        // Output in bf16: the rounding of the f32 output, and nothing written past hd in a row.
        std::vector<bf16_t> o16(size_t(S) * c.ldo, 0x1234), want(static_cast<size_t>(hd));
        attention_head_bf16(S, hd, q16.data(), k16.data(), v16.data(), c.ld, 0.125f, o16.data(), c.ldo, scratch.data());
        for (int i = 0; i < S; ++i) {
            to_bf16(b.data() + size_t(i) * c.ldo, want.data(), size_t(hd));
            ASSERT_EQ(0, std::memcmp(want.data(), o16.data() + size_t(i) * c.ldo, size_t(hd) * sizeof(bf16_t))) << "S " << S << " hd " << hd << " row " << i;
            ASSERT_EQ(o16[size_t(i) * c.ldo + size_t(hd)], 0x1234) << "S " << S << " hd " << hd;
        }
    }
}
