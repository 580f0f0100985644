"""The engine's seeded noise (engine/diffusion/noise.h), written again from its description so a PyTorch run can
use exactly the noise of `mdmp predict --seed S`: per (seed, repetition, draw) a xoshiro256** stream
seeded by splitmix64, normals by Box-Muller in double precision, cast to float32.

    noise = seeded_noise(seed=10, draws=51, reps=2, n=196 * 263)   # [draws, reps, n] float32

All streams advance together as numpy uint64 vectors (one element per stream)."""
import numpy as np

M64 = np.uint64(0xFFFFFFFFFFFFFFFF)


def _splitmix64(state):
    """state: python int; returns (new_state, output) as python ints (mod 2^64)."""
    state = (state + 0x9E3779B97F4A7C15) & 0xFFFFFFFFFFFFFFFF
    z = state
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & 0xFFFFFFFFFFFFFFFF
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & 0xFFFFFFFFFFFFFFFF
    return state, z ^ (z >> 31)


def _stream_seed(seed, rep, draw):
    sm = seed & 0xFFFFFFFFFFFFFFFF
    sm, _ = _splitmix64(sm)
    sm ^= (rep * 0xD1B54A32D192ED03) & 0xFFFFFFFFFFFFFFFF
    sm, _ = _splitmix64(sm)
    sm ^= (draw * 0x8CB92BA72F3D8DD7) & 0xFFFFFFFFFFFFFFFF
    out = []
    for _ in range(4):
        sm, z = _splitmix64(sm)
        out.append(z)
    return out


def _rotl(x, k):
    return (x << np.uint64(k)) | (x >> np.uint64(64 - k))


def seeded_noise(seed, draws, reps, n):
    streams = [(d, r) for d in range(draws) for r in range(reps)]
    s = np.array([_stream_seed(seed, r, d) for d, r in streams], dtype=np.uint64).T.copy()  # [4, S]
    out = np.empty((len(streams), n), np.float32)
    scale = 2.0 ** -53
    with np.errstate(over="ignore"):
        def uniform():
            r = _rotl(s[1] * np.uint64(5), 7) * np.uint64(9)
            t = s[1] << np.uint64(17)
            s[2] ^= s[0]
            s[3] ^= s[1]
            s[1] ^= s[2]
            s[0] ^= s[3]
            s[2] ^= t
            s[3] = _rotl(s[3], 45)
            return (r >> np.uint64(11)).astype(np.float64) * scale
        for i in range(0, n, 2):
            u1 = 1.0 - uniform()
            u2 = uniform()
            rad = np.sqrt(-2.0 * np.log(u1))
            th = 2.0 * np.pi * u2
            out[:, i] = (rad * np.cos(th)).astype(np.float32)
            if i + 1 < n:
                out[:, i + 1] = (rad * np.sin(th)).astype(np.float32)
    return out.reshape(draws, reps, n)
