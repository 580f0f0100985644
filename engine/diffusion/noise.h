// Gaussian noise for the sampler: a seeded generator or a tensor injected from a file.
//
// Seeded: each (repetition, draw) has its own stream, so repetition r's noise does not depend on how
// many repetitions run beside it. Stream = xoshiro256** seeded by splitmix64 over (seed, rep, draw);
// normals by Box–Muller in double precision (u1 in (0, 1], u2 in [0, 1), 53-bit uniforms), cast to float
// (box-muller.h: vectorised, the same bits as the scalar expression).
// Draw 0 is x_T, draw k (1 ≤ k ≤ T) is the noise of the k-th denoising step (t = T − k).
//
// Injected: float32 [T+1, R, N, F] in the same draw order (see docs/sampling.md).
#pragma once
#include "engine/core/thread-pool.h"

#include <cstdint>
#include <string>
#include <vector>

namespace mdmp {

struct noise_source {
    enum class kind { seeded, injected } type = kind::seeded;
    uint64_t seed = 0;
    std::vector<float> data;      // injected: [draws, reps, n]
    int draws = 0, reps = 0;
    int64_t per_rep = 0;          // N·F

    static noise_source seeded_with(uint64_t seed);
    // Checks the shape against [steps + 1, reps, frames, feats] and rejects NaN/Inf; `where` names the source.
    static noise_source injected_from(std::vector<float> data, const std::vector<int64_t> & shape, int steps, int reps, int frames, int feats,
                                      const std::string & where);
    static noise_source from_npy(const std::string & path, int steps, int reps, int frames, int feats);

    // Writes n standard normals for (draw, rep) into out.
    void fill(int draw, int rep, float * out, int64_t n) const;
    // The same for reps 0..reps-1, rep r's at out + r·n; seeded streams are drawn in parallel on the pool
    // (each is its own stream, so the values do not depend on the thread count).
    void fill_reps(thread_pool & pool, int draw, int reps, float * out, int64_t n) const;
};

} // namespace mdmp
