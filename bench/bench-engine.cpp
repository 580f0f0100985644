// Engine benchmarks at full MDMP size (263 features, 196 frames, latent 512, 8 layers, 4 heads, ff 1024).
// A random-weight model file is written once to $TMPDIR; the PyTorch peer (bench/torch_peer.py) loads the
// same file. GFLOP/s counts GEMM FLOPs only (engine/network/forward.cpp: forward_flops).
#include "engine/network/attention.h"
#include "engine/network/forward.h"
#include "engine/network/gemm.h"
#include "engine/network/gemm-backend.h"
#include "engine/network/model.h"
#include "engine/diffusion/sampler.h"
#include "engine/prediction/builtin-assets.h"
#include "engine/prediction/pipeline.h"
#include "engine/prediction/prediction.h"

#include <benchmark/benchmark.h>
#include <cblas.h>

#include <chrono>
#include <cstdio>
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

// Benchmark argument for the GEMM backend: 0 OpenBLAS fp32, 1 oneDNN fp32, 2 oneDNN bf16.
gemm_options backend_arg(int64_t k) {
    if (k == 1) return {gemm_backend::onednn, gemm_precision::fp32};
    if (k == 2) return {gemm_backend::onednn, gemm_precision::bf16};
    return {gemm_backend::openblas, gemm_precision::fp32};
}
bool backend_skipped(benchmark::State & state, int64_t k) {
    if (k == 0 || onednn_available()) return false;
    state.SkipWithError("built without oneDNN");
    return true;
}

// Per-stage milliseconds per forward as counters (the profile of docs/benchmarks.md).
void profile_counters(benchmark::State & state, const forward_profile & p) {
    if (p.forwards == 0) return;
    const char * keys[forward_profile::n_stages] = {"ms_embed", "ms_input", "ms_qkv", "ms_attention", "ms_out_proj", "ms_norm", "ms_ff1", "ms_ff2", "ms_output"};
    for (int s = 0; s < forward_profile::n_stages; ++s) state.counters[keys[s]] = 1e3 * p.seconds[s] / p.forwards;
}

void BM_forward(benchmark::State & state) {
    const int B = int(state.range(0));
    if (backend_skipped(state, state.range(1))) return;
    const mdmp_model & m = model(true, false);
    forward_state st(m, B, pool(), backend_arg(state.range(1)));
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
    forward_profile prof;
    for (auto _ : state) {
        forward(st, in, out.data());
        benchmark::DoNotOptimize(out.data());
    }
    // Stage times from separate forwards, so the clock reads do not touch the timed ones.
    st.profile = &prof;
    for (int k = 0; k < 2; ++k) forward(st, in, out.data());
    profile_counters(state, prof);
    state.counters["GFLOP/s"] = benchmark::Counter(forward_flops(c) * B, benchmark::Counter::kIsIterationInvariantRate, benchmark::Counter::kIs1000);
    state.counters["threads"] = pool().size();
}

// One layer's attention at batch 20: 20 samples × 4 heads as pool tasks, S = 197 (hd 64: the built-in
// model; 128: full size), fused (attention.h) or as two library GEMMs and a row softmax on the backend.
void BM_attention(benchmark::State & state) {
    const int hd = int(state.range(0));
    if (backend_skipped(state, state.range(1))) return;
    const gemm_options o = backend_arg(state.range(1));
    const bool fused = state.range(2) != 0;
    const int B = 20, H = 4, S = 197, D = H * hd;
    fvec qkv(size_t(B) * S * 3 * D), out(size_t(B) * S * D);
    std::mt19937 rng(3);
    std::normal_distribution<float> n;
    for (auto & v : qkv) v = n(rng);
    const size_t stride = (attention_scratch_floats(S, hd) + 15) / 16 * 16;
    fvec scratch(stride * size_t(pool().size()));
    const float scale = 1.0f / std::sqrt(float(hd));
    blas_use_caller_threads(); // as forward_state does: OpenBLAS in the calling thread
    auto layer = [&] {
        pool().run(B * H, [&](int task, int thread) {
            const int b = task / H, h = task % H;
            const float * q = qkv.data() + size_t(b) * S * 3 * D + size_t(h) * hd;
            float * o_ = out.data() + size_t(b) * S * D + size_t(h) * hd;
            float * sc = scratch.data() + size_t(thread) * stride;
            if (fused) attention_head(o, S, hd, q, q + D, q + 2 * D, 3 * D, scale, o_, D, sc);
            else attention_head_unfused(o, S, hd, q, q + D, q + 2 * D, 3 * D, scale, o_, D, sc);
        });
    };
    layer();
    for (auto _ : state) {
        layer();
        benchmark::DoNotOptimize(out.data());
    }
    state.counters["fused"] = fused && attention_fused(o.precision, hd) ? 1 : 0;
    state.counters["GFLOP/s"] = benchmark::Counter(4.0 * S * S * hd * B * H, benchmark::Counter::kIsIterationInvariantRate, benchmark::Counter::kIs1000);
}

// 50-step sample; text=1: working text with guidance 2.5 (two passes per step, batched);
// text=0: upstream-converted model (text masked, one pass).
void BM_sample(benchmark::State & state) {
    const int R = int(state.range(0));
    const bool text = state.range(1) != 0;
    if (backend_skipped(state, state.range(2))) return;
    const mdmp_model & m = model(true, text);
    const auto & c = m.config;
    sampler smp(m, pool(), R, backend_arg(state.range(2)));
    forward_profile prof;
    smp.set_profile(&prof);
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
    profile_counters(state, prof);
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

// The GEMM ceiling of one backend: an n³ product split by rows over the engine's pool, as the network
// runs its projections (B a weight: bf16 pre-converted, as the model's are).
void BM_gemm_ceiling(benchmark::State & state) {
    const int n = int(state.range(0));
    if (backend_skipped(state, state.range(1))) return;
    const gemm_options o = backend_arg(state.range(1));
    std::vector<float> A(size_t(n) * n, 0.5f), B(size_t(n) * n, 0.25f), C(size_t(n) * n);
    // bf16: the weight packed as the engine packs its weights (the library's best case, like the engine's).
    const bf16_weight Bw = o.precision == gemm_precision::bf16 ? make_bf16_weight(true, n, n, B.data(), n) : bf16_weight{};
    const bf16_weight * bh = o.precision == gemm_precision::bf16 ? &Bw : nullptr;
    blas_use_caller_threads();
    gemm_run(o, pool(), true, n, n, n, A.data(), nullptr, n, B.data(), bh, n, C.data(), n);
    for (auto _ : state) {
        gemm_run(o, pool(), true, n, n, n, A.data(), nullptr, n, B.data(), bh, n, C.data(), n);
        benchmark::DoNotOptimize(C.data());
    }
    state.counters["GFLOP/s"] = benchmark::Counter(2.0 * n * n * n, benchmark::Counter::kIsIterationInvariantRate, benchmark::Counter::kIs1000);
}

// The built-in model on the demo clip (01_01.bvh from 0.05 s, uniform skeleton, its text), 10 guided
// repetitions: the whole prediction, and the latency of its first x̂0 preview (request to the first
// step's positions, sampler set-up included).
void BM_builtin_predict(benchmark::State & state) {
    if (backend_skipped(state, state.range(1))) return;
    const bool preview_only = state.range(0) == 0;
    const std::string bvh = "/usr/share/assimp/models/BVH/01_01.bvh";
    if (!std::filesystem::exists(bvh)) {
        state.SkipWithError("no demo clip (assimp-testmodels)");
        return;
    }
    const mdmp_model m = load_model_or_builtin(builtin_model_name);
    input_request in;
    in.motion_path = bvh;
    in.motion.start_s = 0.05;
    in.uniform_skeleton = true;
    in.text = "playground - forward jumps, turn around";
    prediction_request req;
    req.reps = 10;
    req.seed = 10;
    req.guidance = 2.5f; // guided (batch 20 per forward), as the figures in docs/benchmarks.md; the model's default is 1
    req.gemm = backend_arg(state.range(1));
    const prepared_input p = prepare_input(m, in, req);
    forward_profile prof;
    double first = 0, sampled = 0;
    for (auto _ : state) {
        prediction_callbacks cb;
        cb.want_x0 = preview_only; // the whole prediction as `mdmp predict` runs it (no previews)
        cb.profile = &prof;
        const auto t0 = std::chrono::steady_clock::now();
        cb.on_step = [&](const prediction_progress & s) {
            const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            if (s.step == 0) first = t;
            if (s.step + 1 == s.steps) sampled = t;
            return !preview_only;
        };
        try {
            prediction_results r = run_prediction(m, pool(), p.request, cb);
            benchmark::DoNotOptimize(r.pred_xyz.data());
        } catch (const sample_cancelled &) {
        }
    }
    state.counters["first_preview_s"] = first;
    if (!preview_only) {
        state.counters["sampling_s"] = sampled;
        state.counters["GFLOP"] = forward_flops(m.config) * 2 * req.reps * m.config.diffusion_steps / 1e9;
        profile_counters(state, prof);
    }
}

} // namespace

BENCHMARK(BM_gemm_ceiling)->Args({2048, 0})->Args({2048, 1})->Args({2048, 2})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_sgemm_peak)->Arg(2048)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_forward)->Args({1, 0})->Args({2, 0})->Args({20, 0})->Args({1, 1})->Args({20, 1})->Args({1, 2})->Args({20, 2})
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_attention)->ArgsProduct({{64, 128}, {0, 1, 2}, {0, 1}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_sample)->Args({1, 1, 0})->Args({10, 1, 0})->Args({1, 0, 0})->Args({10, 0, 0})->Args({10, 0, 1})->Args({10, 0, 2})
    ->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);
BENCHMARK(BM_builtin_predict)->Args({0, 0})->Args({0, 1})->Args({0, 2})->Args({1, 0})->Args({1, 1})->Args({1, 2})
    ->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

// --kernels: prints the kernels the GEMM libraries chose on this machine (for the run's record).
int main(int argc, char ** argv) {
    for (int i = 1; i < argc; ++i)
        if (std::string(argv[i]) == "--kernels") {
            blas_use_caller_threads();
            std::printf("openblas_core=%s\nonednn=%s\nonednn_f32=%s\nonednn_bf16=%s\n", blas_core_name(), onednn_version().c_str(),
                        onednn_available() ? onednn_kernel_name(false).c_str() : "none", onednn_available() ? onednn_kernel_name(true).c_str() : "none");
            return 0;
        }
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
