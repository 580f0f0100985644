#include "engine/network/forward.h"
#include "tests/test-util.h"

#include <algorithm>
#include <cstring>

using namespace mdmp;
using namespace mdmp::test;

namespace {

struct golden_forward {
    safetensors_file g;
    std::vector<int64_t> t;
    int B = 0;
    explicit golden_forward(const std::string & name) : g(fixture(name + ".golden.safetensors")) {
        t = g.i64("forward.t");
        B = int(t.size());
    }
    forward_inputs inputs(const mdmp_model & m) const {
        forward_inputs in;
        in.batch = B;
        in.x = g.f32("forward.x").data();
        in.t = t.data();
        in.motion = g.f32("forward.motion").data();
        in.prefix_frames = m.config.prefix_frames;
        if (g.has("forward.text_embed")) {
            in.text_embed = g.f32("forward.text_embed").data();
            in.text_keep = g.f32("forward.text_keep").data();
        }
        return in;
    }
};

void check_forward(const std::string & name, int threads) {
    mdmp_model m = load_model(fixture(name + ".model.safetensors"));
    golden_forward gf(name);
    thread_pool pool(threads);
    forward_state st(m, gf.B, pool);
    const auto & c = m.config;
    std::vector<float> out(size_t(gf.B) * c.n_frames * c.out_feats());
    forward_trace trace;
    forward(st, gf.inputs(m), out.data(), &trace);

    auto ref = gf.g.f32("forward.out", {gf.B, c.n_frames, c.out_feats()});
    EXPECT_GT(max_abs(ref.data(), ref.size()), 0.05f) << "golden output is degenerate";
    EXPECT_LE(max_abs_diff(out.data(), ref.data(), out.size()), 1e-4f) << name << " output";
    auto in_ref = gf.g.f32("forward.act.input", {gf.B, c.n_frames, c.latent_dim});
    EXPECT_LE(max_abs_diff(trace.input.data(), in_ref.data(), in_ref.size()), 1e-4f) << name << " input process";
    for (int l = 0; l < c.num_layers; ++l) {
        auto lr = gf.g.f32("forward.act.layer" + std::to_string(l), {gf.B, c.seq_len(), c.latent_dim});
        EXPECT_LE(max_abs_diff(trace.layers[size_t(l)].data(), lr.data(), lr.size()), 1e-4f) << name << " layer " << l;
    }
}

} // namespace

TEST(Forward, FixedVarianceMatchesReference) { check_forward("tiny_fixed", 2); }
TEST(Forward, LearnedVarianceWithTextMatchesReference) { check_forward("tiny_lv", 2); }
TEST(Forward, LinearNoTextMatchesReference) { check_forward("tiny_linear", 2); }
TEST(Forward, SingleThreadMatchesReference) { check_forward("tiny_lv", 1); }

// With upstream's text masking the caption cannot reach the network; with working text it must.
TEST(Forward, TextMaskingAndPrefixInjection) {
    for (const char * name : {"tiny_fixed", "tiny_lv"}) {
        mdmp_model m = load_model(fixture(std::string(name) + ".model.safetensors"));
        golden_forward gf(name);
        thread_pool pool(2);
        forward_state st(m, gf.B, pool);
        const auto & c = m.config;
        const size_t n_out = size_t(gf.B) * c.n_frames * c.out_feats();
        std::vector<float> a(n_out), b(n_out);
        forward_inputs in = gf.inputs(m);
        std::vector<float> keep_all(size_t(gf.B), 1.0f), text(size_t(gf.B) * c.text_embed_dim);
        for (size_t i = 0; i < text.size(); ++i) text[i] = float(i % 7) - 3.0f;
        in.text_embed = gf.g.f32("forward.text_embed").data();
        in.text_keep = keep_all.data();
        forward(st, in, a.data());
        in.text_embed = text.data();
        forward(st, in, b.data());
        if (c.text_always_masked) EXPECT_EQ(a, b) << name;
        else EXPECT_GT(max_abs_diff(a.data(), b.data(), n_out), 1e-3f) << name;

        // Changing x_t inside the prefix changes nothing; outside it does.
        std::vector<float> x(gf.g.f32("forward.x").begin(), gf.g.f32("forward.x").end());
        in.x = x.data();
        forward(st, in, a.data());
        x[0] += 5.0f; // frame 0 of sample 0 is a prefix frame
        forward(st, in, b.data());
        EXPECT_EQ(a, b) << name;
        x[size_t(c.prefix_frames) * c.n_feats] += 5.0f; // first predicted frame
        forward(st, in, b.data());
        EXPECT_GT(max_abs_diff(a.data(), b.data(), n_out), 1e-4f) << name;
    }
}

// bf16 GEMM inputs (oneDNN): close to the fp32 reference, but visibly rounded (not silently fp32).
TEST(Forward, Bf16StaysNearTheReference) {
    if (!onednn_available()) GTEST_SKIP() << "built without oneDNN";
    mdmp_model m = load_model(fixture("tiny_lv.model.safetensors"));
    golden_forward gf("tiny_lv");
    thread_pool pool(2);
    forward_state st(m, gf.B, pool, {gemm_backend::onednn, gemm_precision::bf16});
    const auto & c = m.config;
    std::vector<float> out(size_t(gf.B) * c.n_frames * c.out_feats());
    forward(st, gf.inputs(m), out.data());
    auto ref = gf.g.f32("forward.out", {gf.B, c.n_frames, c.out_feats()});
    const float d = max_abs_diff(out.data(), ref.data(), out.size());
    EXPECT_LE(d, 0.02f * max_abs(ref.data(), ref.size()));
    EXPECT_GT(d, 1e-5f) << "bf16 path gave fp32 results";
    EXPECT_GT(m.bf16->bytes(), 0u);
    // A second state reuses the model's converted weights.
    const size_t bytes = m.bf16->bytes();
    forward_state st2(m, 1, pool, {gemm_backend::onednn, gemm_precision::bf16});
    EXPECT_EQ(m.bf16->bytes(), bytes);
    EXPECT_EQ(st2.w16[0].qkv, st.w16[0].qkv);
}

// Guidance's two passes share x and motion: with forward_inputs::distinct the input process runs once
// for both, and every output, and the traced input process, is the same bits as with the inputs repeated.
TEST(Forward, DistinctInputsGiveTheSameBitsAsRepeatedOnes) {
    mdmp_model m = load_model(fixture("tiny_lv.model.safetensors"));
    golden_forward gf("tiny_lv");
    const auto & c = m.config;
    const int D = std::max(1, gf.B / 2), B = 2 * D;
    const size_t NF = size_t(c.n_frames) * c.n_feats;
    forward_inputs in = gf.inputs(m);
    std::vector<float> x(in.x, in.x + D * NF), motion(in.motion, in.motion + D * NF);
    std::vector<float> x2 = x, motion2 = motion;
    x2.insert(x2.end(), x.begin(), x.end());
    motion2.insert(motion2.end(), motion.begin(), motion.end());
    std::vector<int64_t> t(static_cast<size_t>(B));
    std::vector<float> keep(static_cast<size_t>(B)), text;
    for (int b = 0; b < B; ++b) t[size_t(b)] = (gf.t[size_t(b % gf.B)] + b) % c.diffusion_steps; // every sample its own step
    for (int b = 0; b < B; ++b) keep[size_t(b)] = b < D ? 1.0f : 0.0f;   // the conditional pass, then the unconditional
    if (in.text_embed)
        for (int b = 0; b < B; ++b) text.insert(text.end(), in.text_embed + size_t(b % gf.B) * c.text_embed_dim, in.text_embed + size_t(b % gf.B + 1) * c.text_embed_dim);
    for (int threads : {1, 2}) {
        thread_pool pool(threads);
        forward_state st(m, B, pool);
        forward_inputs a = in;
        a.batch = B;
        a.t = t.data();
        a.text_keep = keep.data();
        a.text_embed = in.text_embed ? text.data() : nullptr;
        a.x = x2.data();
        a.motion = motion2.data();
        forward_inputs b = a;
        b.x = x.data();
        b.motion = motion.data();
        b.distinct = D;
        const size_t n = size_t(B) * c.n_frames * c.out_feats();
        std::vector<float> oa(n), ob(n);
        forward_trace ta, tb;
        forward(st, a, oa.data(), &ta);
        forward(st, b, ob.data(), &tb);
        EXPECT_EQ(0, std::memcmp(oa.data(), ob.data(), n * sizeof(float))) << threads << " threads";
        EXPECT_EQ(ta.input, tb.input);
        b.distinct = 3 * D; // more distinct inputs than samples, or not a divisor: a one-line error
        expect_error([&] { forward(st, b, ob.data()); }, {"forward", "distinct"});
    }
}

// qkv and ff1 go through a per-thread stage a block of rows at a time when only their bf16 result is
// wanted: the same bits as the whole product written out at once, with blocks of 16 rows (several per
// thread, and a short last one).
TEST(Forward, Bf16StagedProductsGiveTheSameBitsAsWhole) {
    if (!onednn_available()) GTEST_SKIP() << "built without oneDNN";
    mdmp_model m = load_model(fixture("tiny_lv.model.safetensors"));
    golden_forward gf("tiny_lv");
    thread_pool pool(2);
    forward_state staged(m, gf.B, pool, {gemm_backend::onednn, gemm_precision::bf16});
    forward_state whole(m, gf.B, pool, {gemm_backend::onednn, gemm_precision::bf16});
    const auto & c = m.config;
    ASSERT_FALSE(staged.stage.empty());
    staged.stage_stride = size_t(16) * size_t(std::max(3 * c.latent_dim, c.ff_size));
    ASSERT_LT(16, gf.B * c.seq_len() / 2) << "the fixture is too small for several blocks per thread";
    whole.stage.clear();
    whole.stage_stride = 0;
    const size_t n = size_t(gf.B) * c.n_frames * c.out_feats();
    std::vector<float> a(n), b(n);
    forward(staged, gf.inputs(m), a.data());
    forward(whole, gf.inputs(m), b.data());
    EXPECT_EQ(0, std::memcmp(a.data(), b.data(), n * sizeof(float)));
}

// With bf16 the layer norms and ff1's epilogue round h and ff where they are made; the products then
// convert nothing. The same numbers as each product rounding its own input (the GELU's last float can
// differ where a row's tail is computed apart), on the second of two different inputs as on the first.
TEST(Forward, Bf16RoundedWhereMadeMatchesPerProductRounding) {
    if (!onednn_available()) GTEST_SKIP() << "built without oneDNN";
    mdmp_model m = load_model(fixture("tiny_lv.model.safetensors"));
    golden_forward gf("tiny_lv");
    thread_pool pool(2);
    forward_state fused(m, gf.B, pool, {gemm_backend::onednn, gemm_precision::bf16});
    forward_state per_product(m, gf.B, pool, {gemm_backend::onednn, gemm_precision::bf16});
    per_product.round_where_made = false;
    const auto & c = m.config;
    const size_t n = size_t(gf.B) * c.n_frames * c.out_feats();
    std::vector<float> a(n), b(n);
    forward_inputs in = gf.inputs(m);
    std::vector<float> x(in.x, in.x + size_t(gf.B) * c.n_frames * c.n_feats);
    in.x = x.data();
    for (int round = 0; round < 2; ++round) {
        forward(fused, in, a.data());
        forward(per_product, in, b.data());
        EXPECT_LE(max_abs_diff(a.data(), b.data(), n), 1e-5f * max_abs(b.data(), n)) << "round " << round;
        for (auto & v : x) v = -0.5f * v + 0.1f;
    }
}
