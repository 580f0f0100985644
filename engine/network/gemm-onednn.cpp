#include "engine/network/gemm-onednn.h"

#include "engine/core/error.h"

#include <cstring>
#include <vector>

#if defined(__AVX512BF16__) && defined(__AVX512BW__)
#include "engine/network/simd-tail.h"
#endif

#if MDMP_HAVE_ONEDNN
#include <oneapi/dnnl/dnnl.hpp>
#include <omp.h>

#include <memory>
#include <unordered_map>
#endif

namespace mdmp {

void to_bf16(const float * x, bf16_t * y, size_t n) {
    size_t i = 0;
#if defined(__AVX512BF16__) && defined(__AVX512BW__)
    // vcvtneps2bf16: twice the rate of the integer rounding below, which gives the same bits.
    for (; i < n; i += 16) {
        const __mmask16 m = tail_mask16(int64_t(n - i));
        _mm256_mask_storeu_epi16(y + i, m, __m256i(_mm512_cvtneps_pbh(_mm512_maskz_loadu_ps(m, x + i))));
    }
#endif
    for (; i < n; ++i) y[i] = round_to_bf16(x[i]);
}

bf16_t round_to_bf16(float x) {
    uint32_t u;
    std::memcpy(&u, &x, 4);
    // NaN: keep a quiet NaN instead of rounding into Inf. Subnormals become signed zero, as the
    // instruction makes them.
    const bool nan = (u & 0x7fffffffu) > 0x7f800000u;
    if ((u & 0x7f800000u) == 0) u &= 0x80000000u;
    u = nan ? (u | 0x00400000u) : u + 0x7fffu + ((u >> 16) & 1u);
    return bf16_t(u >> 16);
}

float bf16_to_float(bf16_t h) {
    const uint32_t u = uint32_t(h) << 16;
    float f;
    std::memcpy(&f, &u, 4);
    return f;
}

#if MDMP_HAVE_ONEDNN

namespace {

using dnnl::memory;

dnnl::engine & cpu_engine() {
    static dnnl::engine e(dnnl::engine::kind::cpu, 0);
    return e;
}

struct mm_key {
    bool bf16, trans_b, packed_b;
    int M, N, K, lda, ldb, ldc;
    float beta;
    bool operator==(const mm_key &) const = default;
};
struct mm_key_hash {
    size_t operator()(const mm_key & k) const {
        size_t h = size_t(k.bf16) | size_t(k.trans_b) << 1 | size_t(k.packed_b) << 2;
        for (int v : {k.M, k.N, k.K, k.lda, k.ldb, k.ldc}) h = h * 1000003u ^ size_t(v);
        uint32_t b;
        std::memcpy(&b, &k.beta, 4);
        return h * 31u ^ b;
    }
};

// A primitive and its memory objects for one shape; the handles are pointed at each call's data.
struct mm_entry {
    dnnl::matmul prim;
    memory src, wei, dst;
};

struct thread_ctx {
    dnnl::stream stream{cpu_engine()};
    std::unordered_map<mm_key, std::unique_ptr<mm_entry>, mm_key_hash> cache;
    std::vector<bf16_t> a16, b16;
    thread_ctx() { omp_set_num_threads(1); } // this thread's OpenMP team size: oneDNN runs inline
};

thread_ctx & ctx() {
    thread_local thread_ctx c;
    return c;
}

// The layout oneDNN's bf16 product picks for B when free to (the same for every M: checked on the
// network's shapes, and a product given it runs correctly whatever it would have picked).
memory::desc packed_weight_desc(int K, int N) {
    const memory::desc src({64, K}, memory::data_type::bf16, memory::dims{K, 1});
    const memory::desc wei({K, N}, memory::data_type::bf16, memory::format_tag::any);
    const memory::desc dst({64, N}, memory::data_type::f32, memory::dims{N, 1});
    return dnnl::matmul::primitive_desc(dnnl::matmul::desc(src, wei, dst), cpu_engine()).weights_desc();
}

mm_entry & entry(thread_ctx & t, const mm_key & k) {
    auto it = t.cache.find(k);
    if (it != t.cache.end()) return *it->second;
    const auto dt = k.bf16 ? memory::data_type::bf16 : memory::data_type::f32;
    const memory::desc src({k.M, k.K}, dt, memory::dims{k.lda, 1});
    const memory::desc wei = k.packed_b ? packed_weight_desc(k.K, k.N)
                                        : memory::desc({k.K, k.N}, dt, k.trans_b ? memory::dims{1, k.ldb} : memory::dims{k.ldb, 1});
    const memory::desc dst({k.M, k.N}, memory::data_type::f32, memory::dims{k.ldc, 1});
    dnnl::primitive_attr attr;
    if (k.beta != 0.0f) {
        dnnl::post_ops po;
        po.append_sum(k.beta);
        attr.set_post_ops(po);
    }
    const dnnl::matmul::primitive_desc pd(dnnl::matmul::desc(src, wei, dst), attr, cpu_engine());
    auto e = std::make_unique<mm_entry>();
    e->prim = dnnl::matmul(pd);
    e->src = memory(src, cpu_engine(), DNNL_MEMORY_NONE);
    e->wei = memory(wei, cpu_engine(), DNNL_MEMORY_NONE);
    e->dst = memory(dst, cpu_engine(), DNNL_MEMORY_NONE);
    return *t.cache.emplace(k, std::move(e)).first->second;
}

void run(thread_ctx & t, const mm_key & k, const void * A, const void * B, float * C) {
    mm_entry & e = entry(t, k);
    e.src.set_data_handle(const_cast<void *>(A));
    e.wei.set_data_handle(const_cast<void *>(B));
    e.dst.set_data_handle(C);
    e.prim.execute(t.stream, {{DNNL_ARG_SRC, e.src}, {DNNL_ARG_WEIGHTS, e.wei}, {DNNL_ARG_DST, e.dst}});
}

// Copies a strided [rows, cols] f32 block into a dense bf16 one. The buffer only grows: resizing it
// down and up again between products of different K would zero-fill it each time.
const bf16_t * convert(std::vector<bf16_t> & buf, const float * x, int rows, int cols, int ld) {
    if (buf.size() < size_t(rows) * cols) buf.resize(size_t(rows) * cols);
    for (int r = 0; r < rows; ++r) to_bf16(x + int64_t(r) * ld, buf.data() + size_t(r) * cols, size_t(cols));
    return buf.data();
}

} // namespace

bool onednn_available() { return true; }

void onednn_sgemm(bool trans_b, int M, int N, int K, const float * A, int lda, const float * B, int ldb, float * C, int ldc, float beta) {
    if (M <= 0 || N <= 0) return;
    thread_ctx & t = ctx();
    run(t, {false, trans_b, false, M, N, K, lda, ldb, ldc, beta}, A, B, C);
}

bf16_weight make_bf16_weight(bool trans_b, int K, int N, const float * B, int ldb) {
    bf16_weight w{trans_b, K, N, true, {}};
    thread_ctx & t = ctx(); // this thread runs oneDNN inline, the reorder too
    const bf16_t * plain = trans_b ? convert(t.b16, B, N, K, ldb) : convert(t.b16, B, K, N, ldb);
    const memory::desc from({K, N}, memory::data_type::bf16, trans_b ? memory::dims{1, K} : memory::dims{N, 1});
    const memory::desc to = packed_weight_desc(K, N);
    w.data.assign((to.get_size() + 1) / 2, 0); // the blocks' padding stays zero
    memory src(from, cpu_engine(), const_cast<bf16_t *>(plain)), dst(to, cpu_engine(), w.data.data());
    dnnl::reorder(src, dst).execute(t.stream, src, dst);
    t.stream.wait();
    return w;
}

void onednn_gemm_bf16(bool trans_b, int M, int N, int K, const float * A, const bf16_t * Ah, int lda, const float * B, const bf16_weight * Bw,
                      int ldb, float * C, int ldc, float beta) {
    if (M <= 0 || N <= 0) return;
    if (Bw && (Bw->trans_b != trans_b || Bw->K != K || Bw->N != N || !Bw->packed))
        fail("gemm: a bf16 weight made for %s%d x %d used as %s%d x %d", Bw->trans_b ? "transposed " : "", Bw->K, Bw->N, trans_b ? "transposed " : "", K, N);
    thread_ctx & t = ctx();
    const bf16_t * a = Ah;
    if (!a) {
        a = convert(t.a16, A, M, K, lda);
        lda = K;
    }
    const bf16_t * b = Bw ? Bw->data.data() : nullptr;
    if (!b) {
        // Activations as B: converted densely, so the leading dimension becomes the row width.
        b = trans_b ? convert(t.b16, B, N, K, ldb) : convert(t.b16, B, K, N, ldb);
        ldb = trans_b ? K : N;
    }
    run(t, {true, trans_b, Bw != nullptr, M, N, K, lda, Bw ? 0 : ldb, ldc, beta}, a, b, C);
}

std::string onednn_kernel_name(bool bf16) {
    const auto dt = bf16 ? memory::data_type::bf16 : memory::data_type::f32;
    const memory::desc a({512, 512}, dt, memory::dims{512, 1}), b({512, 512}, dt, memory::dims{1, 512});
    const memory::desc c({512, 512}, memory::data_type::f32, memory::dims{512, 1});
    return dnnl::matmul::primitive_desc(dnnl::matmul::desc(a, b, c), cpu_engine()).impl_info_str();
}

std::string onednn_version() {
    const dnnl_version_t * v = dnnl_version();
    return format("%d.%d.%d", v->major, v->minor, v->patch);
}

#else

bool onednn_available() { return false; }

[[noreturn]] static void no_onednn() { fail("gemm: this build has no oneDNN (install libdnnl-dev and rebuild)"); }
void onednn_sgemm(bool, int, int, int, const float *, int, const float *, int, float *, int, float) { no_onednn(); }
void onednn_gemm_bf16(bool, int, int, int, const float *, const bf16_t *, int, const float *, const bf16_weight *, int, float *, int, float) { no_onednn(); }

bf16_weight make_bf16_weight(bool trans_b, int K, int N, const float * B, int ldb) {
    bf16_weight w{trans_b, K, N, false, std::vector<bf16_t>(size_t(K) * N)};
    const int rows = trans_b ? N : K, cols = trans_b ? K : N;
    for (int r = 0; r < rows; ++r) to_bf16(B + int64_t(r) * ldb, w.data.data() + size_t(r) * cols, size_t(cols));
    return w;
}
std::string onednn_kernel_name(bool) { return "none"; }
std::string onednn_version() { return "none"; }

#endif

} // namespace mdmp
