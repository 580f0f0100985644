// The shipped model (assets/models/mdmp-cmu22-small.safetensors): it loads, names its text encoder,
// and its prediction on a fixed prefix, text and seed matches the PyTorch reference stored by
// tools/reference/make_shipped_reference.py (same seeded noise, re-implemented in noise_ref.py); its
// zone calibration (assets/models/mdmp-cmu22-small.zones.json) is for this model.
#include "engine/diffusion/sampler.h"
#include "engine/core/sha256.h"
#include "engine/evaluation/calibration.h"
#include "engine/prediction/text-encoder.h"
#include "tests/test-util.h"

using namespace mdmp;
using namespace mdmp::test;

namespace {

const std::string shipped = std::string(MDMP_ASSETS_DIR) + "/models/mdmp-cmu22-small.safetensors";

} // namespace

TEST(ShippedModel, LoadsWithItsTextEncoder) {
    mdmp_model m = load_model(shipped);
    EXPECT_EQ(m.config.name, "mdmp-cmu22-small");
    EXPECT_EQ(m.config.text_encoder, glove_encoder_name);
    EXPECT_FALSE(m.config.text_always_masked);
    EXPECT_TRUE(m.config.learned_variance);
    EXPECT_EQ(m.config.n_frames, 196);
    EXPECT_EQ(m.config.prefix_frames, 50);
    EXPECT_LE(std::filesystem::file_size(shipped), 30u << 20) << "a shipped model stays under 30 MB";
}

TEST(ShippedModel, PredictionMatchesStoredReference) {
    safetensors_file ref(fixture("shipped-model.reference.safetensors"));
    const auto & meta = ref.metadata();
    ASSERT_EQ(sha256_hex(read_bytes(shipped)), meta.at("model_sha256"))
        << "the reference was made for another model file: rerun tools/reference/make_shipped_reference.py";
    mdmp_model m = load_model(shipped);
    const model_config & c = m.config;
    const int N = c.n_frames, F = c.n_feats, P = c.prefix_frames, R = std::stoi(meta.at("reps"));

    // The stored text embedding is what the C++ encoder makes of the stored text.
    const glove_encoder enc = glove_encoder::load(std::string(MDMP_ASSETS_DIR) + "/text/glove-100d.vocab");
    const std::vector<float> te = enc.encode(meta.at("text"));
    auto te_ref = ref.f32("input.text_embed", {c.text_embed_dim});
    ASSERT_EQ(te.size(), te_ref.size());
    EXPECT_LE(max_abs_diff(te.data(), te_ref.data(), te.size()), 1e-6f);

    auto prefix = ref.f32("input.prefix_features", {P, F});
    std::vector<float> motion(size_t(N) * F, 0.0f);
    for (int i = 0; i < P; ++i)
        for (int f = 0; f < F; ++f) motion[size_t(i) * F + f] = (prefix[size_t(i) * F + f] - m.mean[f]) / m.std[f];

    const noise_source noise = noise_source::seeded_with(uint64_t(std::stoll(meta.at("seed"))));
    thread_pool pool(2);
    sampler smp(m, pool, R);
    sample_request req;
    req.reps = R;
    req.motion = motion.data();
    req.text_embed = te.data();
    req.guidance = std::stof(meta.at("guidance"));
    req.noise = &noise;
    const sample_result r = smp.run(req);
    EXPECT_EQ(r.forwards_per_step, 2) << "a text and guidance > 1 need both passes";

    const std::vector<int64_t> frames = ref.i64("expected.frames");
    auto want = ref.f32("expected.sample", {R, int64_t(frames.size()), F});
    float worst = 0, scale = 0;
    for (int k = 0; k < R; ++k)
        for (size_t j = 0; j < frames.size(); ++j)
            for (int f = 0; f < F; ++f) {
                const float a = r.sample[(size_t(k) * N + size_t(frames[j])) * F + f], b = want[(size_t(k) * frames.size() + j) * F + f];
                worst = std::max(worst, std::fabs(a - b));
                scale = std::max(scale, std::fabs(b));
            }
    std::printf("max abs diff %.3g over values up to %.3g\n", double(worst), double(scale));
    EXPECT_GT(scale, 0.1f) << "the reference holds a real motion";
    // 50 free-running guided steps of a trained model, float32 on both sides.
    EXPECT_LE(worst, 2e-4f) << "max |C++ - PyTorch| over " << R << " reps x " << frames.size() << " frames (normalised features)";
}

TEST(ShippedModel, ZoneCalibrationIsForThisModel) {
    const std::string path = std::string(MDMP_ASSETS_DIR) + "/models/mdmp-cmu22-small.zones.json";
    const zone_calibration z = read_zone_calibration(path);
    const mdmp_model m = load_model(shipped);
    EXPECT_EQ(z.model, m.config.name);
    EXPECT_EQ(z.config_hash, sha256_hex(m.config_text)) << "recalibrate: mdmp eval --data cmu22:val --calibrate (the model card)";
    EXPECT_EQ(z.calibrated_on, "cmu22:val");
    EXPECT_EQ(z.items, 132) << "the whole validation split";
    EXPECT_DOUBLE_EQ(z.target, 0.9);
    ASSERT_EQ(z.horizons_s.size(), 11u);
    EXPECT_FLOAT_EQ(z.horizons_s.front(), 0.5f);
    EXPECT_FLOAT_EQ(z.horizons_s.back(), 5.5f);
    ASSERT_EQ(z.groups.size(), default_joint_groups().size());
    for (const auto & g : z.scale)
        for (double k : g) EXPECT_TRUE(std::isfinite(k) && k > 0) << k;
    EXPECT_EQ(z.label(), "90 % zone (calibrated on cmu22:val)");
}
