#include "engine/core/error.h"
#include "engine/network/model.h"
#include "tests/test-util.h"

#include <cstring>

#include <nlohmann/json.hpp>

using namespace mdmp;
using namespace mdmp::test;

namespace {

struct model_file_edit {
    std::map<std::string, raw_tensor> tensors;
    std::map<std::string, std::string> meta;
    explicit model_file_edit(const std::string & path) {
        safetensors_file f(path);
        tensors = read_raw(f);
        meta = f.metadata();
    }
    nlohmann::json config() const { return nlohmann::json::parse(meta.at("mdmp.config")); }
    void set_config(const nlohmann::json & j) { meta["mdmp.config"] = j.dump(); }
    std::string save(const temp_dir & d, const std::string & name) const {
        write_safetensors(d.file(name), tensors, meta);
        return d.file(name);
    }
};

} // namespace

TEST(ModelLoad, LoadsTinyFixture) {
    mdmp_model m = load_model(fixture("tiny_fixed.model.safetensors"));
    EXPECT_EQ(m.config.n_feats, 12);
    EXPECT_EQ(m.config.n_frames, 24);
    EXPECT_EQ(m.config.latent_dim, 32);
    EXPECT_EQ(m.config.num_layers, 2);
    EXPECT_EQ(m.layers.size(), 2u);
    EXPECT_TRUE(m.config.text_always_masked);
    EXPECT_FALSE(m.config.learned_variance);
    // Parameter count from the shapes: input GCN F·D + N² + D, time MLP 2(D²+D), text D·E + D,
    // per layer 3D²+3D + D²+D + 2·ff·D + ff + D + 4D, output GCN D·F + N² + F.
    const size_t F = 12, N = 24, D = 32, E = 16, ff = 64;
    const size_t per_layer = 3 * D * D + 3 * D + D * D + D + 2 * ff * D + ff + D + 4 * D;
    EXPECT_EQ(m.n_params, F * D + N * N + D + 2 * (D * D + D) + D * E + D + 2 * per_layer + D * F + N * N + F);
    mdmp_model lv = load_model(fixture("tiny_lv.model.safetensors"));
    EXPECT_TRUE(lv.config.learned_variance);
    EXPECT_EQ(lv.config.out_feats(), 24);
}

TEST(ModelLoad, FromMemoryEqualsFromFile) {
    const std::string bytes = read_bytes(fixture("tiny_lv.model.safetensors"));
    // An aligned copy, as .incbin places the built-in model; the view must outlive the model.
    std::vector<uint64_t> buf((bytes.size() + 7) / 8);
    std::memcpy(buf.data(), bytes.data(), bytes.size());
    const std::span<const uint8_t> view(reinterpret_cast<const uint8_t *>(buf.data()), bytes.size());
    mdmp_model a = load_model(fixture("tiny_lv.model.safetensors")), b = load_model(view, "builtin");
    EXPECT_EQ(b.path, "builtin");
    EXPECT_EQ(a.config_text, b.config_text);
    EXPECT_EQ(a.n_params, b.n_params);
    ASSERT_EQ(a.output_w.size(), b.output_w.size());
    EXPECT_EQ(std::memcmp(a.output_w.data(), b.output_w.data(), a.output_w.size() * 4), 0);
    const auto * p = reinterpret_cast<const uint8_t *>(b.output_w.data());
    EXPECT_TRUE(p >= view.data() && p + b.output_w.size() * 4 <= view.data() + view.size()) << "tensors are views into the caller's bytes";
    try {
        load_model(view.first(view.size() / 2), "builtin");
        FAIL() << "a truncated model must be refused";
    } catch (const mdmp::error & e) {
        EXPECT_EQ(std::string(e.what()).rfind("builtin: ", 0), 0u) << e.what();
    }
}

TEST(ModelLoad, BadFilesGiveOneLineErrors) {
    temp_dir d;
    const std::string src = fixture("tiny_fixed.model.safetensors");
    const std::string key = "seqTransEncoder.layers.1.linear1.weight";

    {
        model_file_edit e(src);
        e.tensors.erase(key);
        const auto p = e.save(d, "missing.safetensors");
        expect_error([&] { load_model(p); }, {"missing.safetensors", "missing tensor '" + key + "'"});
    }
    {
        model_file_edit e(src);
        e.tensors[key] = f32_tensor({64, 31}, std::vector<float>(64 * 31, 0.1f));
        const auto p = e.save(d, "shape.safetensors");
        expect_error([&] { load_model(p); }, {"shape.safetensors", key, "expected [64, 32]", "got [64, 31]"});
    }
    {
        model_file_edit e(src);
        e.tensors[key] = raw_tensor{dtype::f64, {64, 32}, std::string(64 * 32 * 8, '\0')};
        const auto p = e.save(d, "dtype.safetensors");
        expect_error([&] { load_model(p); }, {"dtype.safetensors", key, "dtype F64, expected F32"});
    }
    {
        model_file_edit e(src);
        std::vector<float> v(64 * 32, 0.0f);
        v[77] = std::nanf("");
        e.tensors[key] = f32_tensor({64, 32}, v);
        const auto p = e.save(d, "nan.safetensors");
        expect_error([&] { load_model(p); }, {"nan.safetensors", key, "NaN or Inf", "77"});
    }
    {
        model_file_edit e(src);
        e.tensors["seqTransEncoder.layers.2.linear1.weight"] = e.tensors[key];
        const auto p = e.save(d, "extra.safetensors");
        expect_error([&] { load_model(p); }, {"extra.safetensors", "unexpected tensor 'seqTransEncoder.layers.2.linear1.weight'"});
    }
    {
        model_file_edit e(src);
        auto j = e.config();
        j["num_heads"] = 5;
        e.set_config(j);
        const auto p = e.save(d, "heads.safetensors");
        expect_error([&] { load_model(p); }, {"heads.safetensors", "not divisible by num_heads"});
    }
    {
        model_file_edit e(src);
        auto j = e.config();
        j["prefix_frames"] = 24;
        e.set_config(j);
        const auto p = e.save(d, "prefix.safetensors");
        expect_error([&] { load_model(p); }, {"prefix.safetensors", "prefix_frames"});
    }
    {
        model_file_edit e(src);
        auto j = e.config();
        j.erase("latent_dim");
        e.set_config(j);
        const auto p = e.save(d, "field.safetensors");
        expect_error([&] { load_model(p); }, {"field.safetensors", "missing field 'latent_dim'"});
    }
    {
        model_file_edit e(src);
        auto j = e.config();
        j["n_frames"] = "twenty";
        e.set_config(j);
        const auto p = e.save(d, "type.safetensors");
        expect_error([&] { load_model(p); }, {"type.safetensors", "'n_frames'", "wrong type"});
    }
    {
        model_file_edit e(src);
        e.meta.erase("mdmp.format_version");
        const auto p = e.save(d, "nover.safetensors");
        expect_error([&] { load_model(p); }, {"nover.safetensors", "not an MDMP model file"});
    }
    {
        model_file_edit e(src);
        e.meta["mdmp.config"] = "{not json";
        const auto p = e.save(d, "badjson.safetensors");
        expect_error([&] { load_model(p); }, {"badjson.safetensors", "not valid JSON"});
    }
    {
        model_file_edit e(src);
        e.tensors["normalization.std"] = f32_tensor({12}, std::vector<float>(12, 0.0f));
        const auto p = e.save(d, "std.safetensors");
        expect_error([&] { load_model(p); }, {"std.safetensors", "normalization.std", "> 0"});
    }
    {
        model_file_edit e(src);
        e.tensors["sequence_pos_encoder.pe"] = f32_tensor({10, 1, 32}, std::vector<float>(320, 0.0f));
        const auto p = e.save(d, "pe.safetensors");
        expect_error([&] { load_model(p); }, {"pe.safetensors", "sequence_pos_encoder.pe", "rows"});
    }
    {
        std::string bytes = read_bytes(src);
        write_bytes(d.file("trunc.safetensors"), bytes.substr(0, bytes.size() / 2));
        expect_error([&] { load_model(d.file("trunc.safetensors")); }, {"trunc.safetensors", "outside"});
    }
    expect_error([&] { load_model(d.file("nothing-here.safetensors")); }, {"nothing-here.safetensors", "cannot open"});
}

// Resource limits: the sizes of a config are bounded (the forward pass sizes its buffers from them, and
// without a GCN no weight is shaped by n_frames).
TEST(ModelLoad, ConfigSizesBeyondTheMaximaAreRefused) {
    model_file_edit e(fixture("tiny_fixed.model.safetensors"));
    for (const char * field : {"n_frames", "latent_dim", "num_layers", "ff_size"}) {
        auto j = e.config();
        j[field] = 2000000000;
        expect_error([&] { parse_model_config(j.dump(), "big.safetensors"); }, {"big.safetensors", "mdmp.config", "beyond the maxima"});
    }
    auto j = e.config();
    j["fps"] = -1;
    expect_error([&] { parse_model_config(j.dump(), "fps.safetensors"); }, {"fps.safetensors", "fps must be"});
    // Numbers beyond the field's type, and fractions for integers, are refused before any conversion.
    for (const nlohmann::json & bad : {nlohmann::json(2.2e68), nlohmann::json(1e10), nlohmann::json(12.5), nlohmann::json(-3e9)}) {
        auto k = e.config();
        k["n_frames"] = bad;
        expect_error([&] { parse_model_config(k.dump(), "n.safetensors"); }, {"n.safetensors", "n_frames", "integer in range"});
    }
    auto f = e.config();
    f["cond_mask_prob"] = 1e300;
    expect_error([&] { parse_model_config(f.dump(), "p.safetensors"); }, {"p.safetensors", "cond_mask_prob", "finite number in range"});
    auto w = e.config();
    w["n_frames"] = 64.0; // a whole number written as a float is the integer
    EXPECT_EQ(parse_model_config(w.dump(), "w.safetensors").n_frames, 64);
}

// Inputs fuzz_model_config found crashing (tests/fuzz/regressions/model-config/): a float beyond int's
// range converted by nlohmann with a plain cast (UBSan).
TEST(ModelLoad, FuzzRegressions) {
    replay_fuzz_regressions("model-config", [](const std::string & bytes, const std::string & name) { parse_model_config(bytes, name); });
}
