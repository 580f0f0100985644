#include "engine/diffusion/noise.h"

#include "engine/diffusion/box-muller.h"

#include "engine/core/error.h"
#include "engine/formats/npy.h"
#include "engine/formats/safetensors.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace mdmp {

namespace {

uint64_t splitmix64(uint64_t & x) {
    uint64_t z = (x += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

struct xoshiro256ss {
    uint64_t s[4];
    static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
    uint64_t next() {
        const uint64_t r = rotl(s[1] * 5, 7) * 9, t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = rotl(s[3], 45);
        return r;
    }
    double uniform() { return double(next() >> 11) * 0x1.0p-53; } // [0, 1)
};

} // namespace

noise_source noise_source::seeded_with(uint64_t seed) {
    noise_source n;
    n.type = kind::seeded;
    n.seed = seed;
    return n;
}

noise_source noise_source::injected_from(std::vector<float> data, const std::vector<int64_t> & shape, int steps, int reps, int frames, int feats,
                                         const std::string & where) {
    const std::vector<int64_t> want{steps + 1, reps, frames, feats};
    if (shape != want)
        fail("%s: noise has shape %s, expected %s ([steps + 1, repetitions, frames, features])", where.c_str(), shape_str(shape).c_str(),
             shape_str(want).c_str());
    for (size_t i = 0; i < data.size(); ++i)
        if (!std::isfinite(data[i])) fail("%s: noise contains NaN or Inf at element %zu", where.c_str(), i);
    noise_source n;
    n.type = kind::injected;
    n.data = std::move(data);
    n.draws = steps + 1;
    n.reps = reps;
    n.per_rep = int64_t(frames) * feats;
    return n;
}

noise_source noise_source::from_npy(const std::string & path, int steps, int reps, int frames, int feats) {
    npy_array a = read_npy(path);
    return injected_from(std::move(a.data), a.shape, steps, reps, frames, feats, path);
}

void noise_source::fill(int draw, int rep, float * out, int64_t n) const {
    if (type == kind::injected) {
        if (draw < 0 || draw >= draws || rep < 0 || rep >= reps || n != per_rep) fail("noise: draw %d rep %d outside the injected tensor", draw, rep);
        std::memcpy(out, data.data() + (int64_t(draw) * reps + rep) * per_rep, size_t(n) * sizeof(float));
        return;
    }
    uint64_t sm = seed;
    splitmix64(sm);
    sm ^= uint64_t(rep) * 0xD1B54A32D192ED03ull;
    splitmix64(sm);
    sm ^= uint64_t(draw) * 0x8CB92BA72F3D8DD7ull;
    xoshiro256ss g{{splitmix64(sm), splitmix64(sm), splitmix64(sm), splitmix64(sm)}};
    // The stream's uniforms a block at a time (each pair in order: u1, then u2), the transform on the block.
    constexpr int64_t block = 512;
    double u1[block], u2[block];
    for (int64_t i = 0; i < n; i += 2 * block) {
        const int64_t m = std::min(n - i, 2 * block), pairs = (m + 1) / 2;
        for (int64_t k = 0; k < pairs; ++k) {
            u1[k] = 1.0 - g.uniform();
            u2[k] = g.uniform();
        }
        box_muller(u1, u2, out + i, m);
    }
}

void noise_source::fill_reps(thread_pool & pool, int draw, int reps, float * out, int64_t n) const {
    if (type == kind::injected || reps < 2) { // a copy, or one stream: nothing to split
        for (int r = 0; r < reps; ++r) fill(draw, r, out + r * n, n);
        return;
    }
    pool.run(reps, [&](int r, int) { fill(draw, r, out + r * n, n); });
}

} // namespace mdmp
