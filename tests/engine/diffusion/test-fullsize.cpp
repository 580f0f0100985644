// Full-size parity (263 features, 196 frames, latent 512, 8 layers, 4 heads), against goldens that
// tests/fullsize-generate.sh makes with PyTorch at test time (CTest fixture "fullsize").
#include "engine/diffusion/sampler.h"
#include "tests/test-util.h"

using namespace mdmp;
using namespace mdmp::test;

namespace {

void fullsize(const std::string & variant) {
    const std::string dir = MDMP_FULLSIZE_DIR;
    const std::string model_path = dir + "/" + variant + ".model.safetensors", golden_path = dir + "/" + variant + ".golden.safetensors";
    if (!std::filesystem::exists(golden_path)) GTEST_SKIP() << "no full-size golden at " << golden_path << " (run through ctest; needs python3-torch)";
    mdmp_model m = load_model(model_path);
    const auto & c = m.config;
    ASSERT_EQ(c.n_feats, 263);
    ASSERT_EQ(c.n_frames, 196);
    ASSERT_EQ(c.latent_dim, 512);
    ASSERT_EQ(c.num_layers, 8);
    ASSERT_EQ(c.num_heads, 4);
    ASSERT_EQ(c.learned_variance, variant == "lv");
    safetensors_file g(golden_path);
    auto t = g.i64("forward.t");
    const int B = int(t.size());
    thread_pool pool(0);
    forward_state st(m, B, pool);
    forward_inputs in;
    in.batch = B;
    in.x = g.f32("forward.x").data();
    in.t = t.data();
    in.motion = g.f32("forward.motion").data();
    in.prefix_frames = c.prefix_frames;
    if (g.has("forward.text_embed")) {
        in.text_embed = g.f32("forward.text_embed").data();
        in.text_keep = g.f32("forward.text_keep").data();
    }
    std::vector<float> out(size_t(B) * c.n_frames * c.out_feats());
    forward(st, in, out.data());
    auto ref = g.f32("forward.out", {B, c.n_frames, c.out_feats()});
    EXPECT_GT(max_abs(ref.data(), ref.size()), 0.05f);
    const float err = max_abs_diff(out.data(), ref.data(), ref.size());
    std::printf("full-size %s: forward max |C++ - torch| = %.3g (output max |x| = %.3g)\n", variant.c_str(), double(err),
                double(max_abs(ref.data(), ref.size())));
    EXPECT_LE(err, 1e-4f);

    if (!g.has("sample.xt")) return;
    const auto & s = g.get("sample.xt").shape;
    const int K = int(s[0]), R = int(s[1]);
    const size_t rnf = size_t(R) * c.n_frames * c.n_feats;
    sampler smp(m, pool, R);
    std::vector<float> x0(rnf), lv(rnf), next(rnf);
    const float * text = g.has("sample.text_embed") ? g.f32("sample.text_embed").data() : nullptr;
    const float guidance = g.f32("sample.guidance")[0];
    for (int k = 0; k < K; ++k) {
        const int tt = c.diffusion_steps - 1 - k;
        smp.step(tt, R, g.f32("sample.xt").data() + size_t(k) * rnf, g.f32("sample.motion").data(), true, c.prefix_frames, text, guidance,
                 g.f32("sample.noise").data() + size_t(k + 1) * rnf, x0.data(), lv.data(), next.data());
        const float e0 = max_abs_diff(x0.data(), g.f32("sample.x0").data() + size_t(k) * rnf, rnf);
        std::printf("full-size %s: teacher-forced step %d x0 max diff %.3g\n", variant.c_str(), k, double(e0));
        EXPECT_LE(e0, 1e-4f) << "step " << k;
        EXPECT_LE(max_abs_diff(lv.data(), g.f32("sample.logvar").data() + size_t(k) * rnf, rnf), 1e-4f) << "step " << k;
        if (k + 1 < K) {
            EXPECT_LE(max_abs_diff(next.data(), g.f32("sample.xt").data() + size_t(k + 1) * rnf, rnf), 1e-4f) << "step " << k;
        }
    }
}

} // namespace

TEST(FullSize, ParityFixedVariance) { fullsize("fixed"); }
TEST(FullSize, ParityLearnedVariance) { fullsize("lv"); }
