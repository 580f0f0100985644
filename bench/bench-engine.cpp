// Engine benchmarks at full MDMP size (263 features, 196 frames, latent 512, 8 layers, 4 heads, ff 1024).
// A random-weight model file is written once to $TMPDIR; the PyTorch peer (bench/torch_peer.py) loads the
// same file. GFLOP/s counts GEMM FLOPs only (engine/network/forward.cpp: forward_flops).
#include "engine/network/gemm.h"
#include "engine/network/model.h"
#include "engine/diffusion/sampler.h"

#include <benchmark/benchmark.h>
#include <cblas.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <random>

using namespace mdmp;

namespace {

// Upstream-sized config; `text` = working text conditioning (guidance needs two passes).
model_config full_config(bool lv, bool text) {
    model_config c;
    c.learned_variance = lv;
    c.text_always_masked = !text;
    c.name = "bench-random";
    return c;
}

std::string write_random_model(const model_config & c, const std::string & path) {
    if (std::filesystem::exists(path)) return path;
    std::mt19937 rng(1);
    std::map<std::string, tensor_blob> t;
    auto add = [&](const std::string & name, std::vector<int64_t> shape, float scale) {
        int64_t n = 1;
        for (auto d : shape) n *= d;
        std::uniform_real_distribution<float> u(-scale, scale);
        std::vector<float> v(static_cast<size_t>(n));
        for (auto & x : v) x = u(rng);
        t[name] = f32_blob(shape, v);
    };
    const int64_t F = c.n_feats, N = c.n_frames, D = c.latent_dim, Fo = c.out_feats(), FF = c.ff_size, E = c.text_embed_dim;
    add("input_process.poseEmbedding.weight", {F, D}, 1 / std::sqrt(float(D)));
    add("input_process.poseEmbedding.att", {N, N}, 1 / std::sqrt(float(D)));
    add("input_process.poseEmbedding.bias", {D}, 0.05f);
    {
        std::vector<float> pe(size_t(N + 1) * D);
        for (int64_t p = 0; p <= N; ++p)
            for (int64_t i = 0; i < D; i += 2) {
                const float div = std::exp(float(i) * (-std::log(10000.0f) / float(D)));
                pe[size_t(p * D + i)] = std::sin(float(p) * div);
                pe[size_t(p * D + i + 1)] = std::cos(float(p) * div);
            }
        t["sequence_pos_encoder.pe"] = f32_blob({N + 1, 1, D}, pe);
    }
    add("embed_timestep.time_embed.0.weight", {D, D}, 1 / std::sqrt(float(D)));
    add("embed_timestep.time_embed.0.bias", {D}, 0.05f);
    add("embed_timestep.time_embed.2.weight", {D, D}, 1 / std::sqrt(float(D)));
    add("embed_timestep.time_embed.2.bias", {D}, 0.05f);
    add("embed_text.weight", {D, E}, 1 / std::sqrt(float(E)));
    add("embed_text.bias", {D}, 0.05f);
    for (int l = 0; l < c.num_layers; ++l) {
        const std::string p = "seqTransEncoder.layers." + std::to_string(l) + ".";
        add(p + "self_attn.in_proj_weight", {3 * D, D}, 1 / std::sqrt(float(D)));
        add(p + "self_attn.in_proj_bias", {3 * D}, 0.02f);
        add(p + "self_attn.out_proj.weight", {D, D}, 1 / std::sqrt(float(D)));
        add(p + "self_attn.out_proj.bias", {D}, 0.02f);
        add(p + "linear1.weight", {FF, D}, 1 / std::sqrt(float(D)));
        add(p + "linear1.bias", {FF}, 0.02f);
        add(p + "linear2.weight", {D, FF}, 1 / std::sqrt(float(FF)));
        add(p + "linear2.bias", {D}, 0.02f);
        t[p + "norm1.weight"] = f32_blob({D}, std::vector<float>(size_t(D), 1.0f));
        t[p + "norm2.weight"] = f32_blob({D}, std::vector<float>(size_t(D), 1.0f));
        add(p + "norm1.bias", {D}, 0.02f);
        add(p + "norm2.bias", {D}, 0.02f);
    }
    add("output_process.poseFinal.weight", {D, Fo}, 1 / std::sqrt(float(D)));
    add("output_process.poseFinal.att", {N, N}, 1 / std::sqrt(float(N)));
    add("output_process.poseFinal.bias", {Fo}, 0.05f);
    t["normalization.mean"] = f32_blob({F}, std::vector<float>(size_t(F), 0.0f));
    t["normalization.std"] = f32_blob({F}, std::vector<float>(size_t(F), 1.0f));
    write_safetensors(path, t, {{"mdmp.format_version", "1"}, {"mdmp.config", model_config_to_json(c)}});
    return path;
}

std::string bench_dir() {
    const char * d = std::getenv("MDMP_BENCH_DIR");
    std::string dir = d ? d : (std::filesystem::temp_directory_path() / "mdmp-bench").string();
    std::filesystem::create_directories(dir);
    return dir;
}

const mdmp_model & model(bool lv, bool text) {
    static std::map<std::pair<bool, bool>, mdmp_model> cache;
    auto key = std::pair{lv, text};
    auto it = cache.find(key);
    if (it == cache.end()) {
        const std::string path = bench_dir() + "/full" + (lv ? "-lv" : "-fixed") + (text ? "-text" : "") + ".model.safetensors";
        it = cache.emplace(key, load_model(write_random_model(full_config(lv, text), path))).first;
    }
    return it->second;
}

thread_pool & pool() {
    static thread_pool p(0);
    return p;
}

void BM_forward(benchmark::State & state) {
    const int B = int(state.range(0));
    const mdmp_model & m = model(true, false);
    forward_state st(m, B, pool());
    const auto & c = m.config;
    std::mt19937 rng(2);
    std::normal_distribution<float> n;
    std::vector<float> x(size_t(B) * c.n_frames * c.n_feats), out(size_t(B) * c.n_frames * c.out_feats());
    for (auto & v : x) v = n(rng);
    std::vector<int64_t> t(size_t(B), 25);
    forward_inputs in;
    in.batch = B;
    in.x = x.data();
    in.t = t.data();
    in.motion = x.data();
    in.prefix_frames = c.prefix_frames;
    forward(st, in, out.data()); // warm-up
    for (auto _ : state) {
        forward(st, in, out.data());
        benchmark::DoNotOptimize(out.data());
    }
    state.counters["GFLOP/s"] = benchmark::Counter(forward_flops(c) * B, benchmark::Counter::kIsIterationInvariantRate, benchmark::Counter::kIs1000);
    state.counters["threads"] = pool().size();
}

// 50-step sample; text=1: working text with guidance 2.5 (two passes per step, batched);
// text=0: upstream-converted model (text masked, one pass).
void BM_sample(benchmark::State & state) {
    const int R = int(state.range(0));
    const bool text = state.range(1) != 0;
    const mdmp_model & m = model(true, text);
    const auto & c = m.config;
    sampler smp(m, pool(), R);
    std::vector<float> motion(size_t(c.n_frames) * c.n_feats, 0.1f), emb(size_t(c.text_embed_dim), 0.3f);
    noise_source noise = noise_source::seeded_with(10);
    sample_request req;
    req.reps = R;
    req.motion = motion.data();
    req.text_embed = emb.data();
    req.guidance = 2.5f;
    req.noise = &noise;
    int passes = 1;
    for (auto _ : state) {
        sample_result r = smp.run(req);
        passes = r.forwards_per_step;
        benchmark::DoNotOptimize(r.sample.data());
    }
    state.counters["passes"] = passes;
    state.counters["GFLOP/s"] = benchmark::Counter(forward_flops(c) * R * passes * c.diffusion_steps, benchmark::Counter::kIsIterationInvariantRate,
                                                   benchmark::Counter::kIs1000);
}

// The machine's sgemm peak as OpenBLAS reaches it with its own threads (reference point for forward).
void BM_sgemm_peak(benchmark::State & state) {
    const int n = int(state.range(0));
    std::vector<float> A(size_t(n) * n, 0.5f), B(size_t(n) * n, 0.25f), C(size_t(n) * n);
    // Split rows over the engine pool, one OpenBLAS thread per worker (as the engine does).
    blas_use_caller_threads();
    gemm(pool(), true, n, n, n, A.data(), n, B.data(), n, C.data(), n);
    for (auto _ : state) {
        gemm(pool(), true, n, n, n, A.data(), n, B.data(), n, C.data(), n);
        benchmark::DoNotOptimize(C.data());
    }
    state.counters["GFLOP/s"] = benchmark::Counter(2.0 * n * n * n, benchmark::Counter::kIsIterationInvariantRate, benchmark::Counter::kIs1000);
}

} // namespace

BENCHMARK(BM_sgemm_peak)->Arg(2048)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_forward)->Arg(1)->Arg(2)->Arg(20)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_sample)->Args({1, 1})->Args({10, 1})->Args({1, 0})->Args({10, 0})->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

BENCHMARK_MAIN();
