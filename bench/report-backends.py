#!/usr/bin/env python3
"""The GEMM-backend section of docs/benchmarks.md from the files of bench/run.sh: the machine record,
the GEMM ceilings measured in the same run, and each job as a fraction of them, with per-stage profiles."""
import json
import os
import statistics
import sys

d = sys.argv[1]
STAGES = ["embed", "input", "qkv", "attention", "out_proj", "norm", "ff1", "ff2", "output"]
LABEL = {0: "OpenBLAS fp32", 1: "oneDNN fp32", 2: "oneDNN bf16"}


def load(name):
    """Benchmarks by name; with --benchmark_repetitions, the median of every number over the repetitions."""
    p = os.path.join(d, name)
    if not os.path.exists(p):
        return {}
    runs = {}
    for b in json.load(open(p))["benchmarks"]:
        if b.get("error_occurred") or b.get("run_type") == "aggregate":
            continue
        runs.setdefault(b.get("run_name", b["name"]).replace("/iterations:1", ""), []).append(b)
    out = {}
    for k, bs in runs.items():
        m = dict(bs[0])
        for f, v in bs[0].items():
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                m[f] = statistics.median(b[f] for b in bs)
        m["repetitions"] = len(bs)
        out[k] = m
    return out


def secs(b):
    return b["real_time"] * {"ms": 1e-3, "s": 1.0, "us": 1e-6, "ns": 1e-9}[b["time_unit"]]


def gflops(b):
    return b.get("GFLOP/s", 0) / 1e9


def cpu_gflops(b, gflop):
    """GFLOP per second of the main thread's CPU time: the rate with the cores to itself, if the pool's
    two threads got equal shares (the figure to read on a shared machine)."""
    return gflop / (b["cpu_time"] * {"ms": 1e-3, "s": 1.0, "us": 1e-6, "ns": 1e-9}[b["time_unit"]])


def get(runs, name):
    return runs.get(name + "/real_time")


set_, unset = load("backends-set.json"), load("backends-unset.json")
print("```")
print(open(os.path.join(d, "machine.txt")).read().rstrip())
print("```")
print()
ceil = {}
rows = [("OpenBLAS, OPENBLAS_* as set", get(set_, "BM_gemm_ceiling/2048/0")), ("OpenBLAS, OPENBLAS_* unset", get(unset, "BM_gemm_ceiling/2048/0")),
        ("oneDNN fp32", get(set_, "BM_gemm_ceiling/2048/1")), ("oneDNN bf16 (f32 out)", get(set_, "BM_gemm_ceiling/2048/2"))]
print("| GEMM ceiling (2048³, both cores, the engine's pool) | GFLOP/s (wall) | GFLOP/s (CPU time) |")
print("|---|---|---|")
ceil_cpu = {}
for k, (label, b) in enumerate(rows):
    if b:
        ceil[k] = gflops(b)
        ceil_cpu[k] = cpu_gflops(b, 2 * 2048 ** 3 / 1e9)
        print("| %s | %.0f | %.0f |" % (label, ceil[k], ceil_cpu[k]))
fp32_best = max([v for k, v in ceil.items() if k < 3] or [1])
bf16_ceil = ceil.get(3, 1)
fp32_best_cpu = max([v for k, v in ceil_cpu.items() if k < 3] or [1])
bf16_ceil_cpu = ceil_cpu.get(3, 1)
print()
print("Best fp32 ceiling: %.0f GFLOP/s wall, %.0f CPU time; bf16 ceiling: %.0f wall, %.0f CPU time." % (fp32_best, fp32_best_cpu, bf16_ceil, bf16_ceil_cpu))
print()


def ratio(g, k, cpu=False):
    c = (bf16_ceil_cpu if k == 2 else fp32_best_cpu) if cpu else (bf16_ceil if k == 2 else fp32_best)
    return "%.0f %%" % (100 * g / c)


def configs(prefix_set, prefix_unset):
    return [("OpenBLAS, variables as set", get(set_, prefix_set + "0"), 0), ("OpenBLAS, variables unset", get(unset, prefix_unset + "0"), 0),
            ("oneDNN fp32", get(set_, prefix_set + "1"), 1), ("oneDNN bf16", get(set_, prefix_set + "2"), 2)]


print("| job | backend | time (wall) | GFLOP/s | of the ceiling (fp32 best / bf16) | by CPU time: GFLOP/s, of the ceiling |")
print("|---|---|---|---|---|---|")


def cpu_cols(b, gflop, k):
    g = cpu_gflops(b, gflop)
    return "%.0f, %s" % (g, ratio(g, k, True))


for label, b, k in configs("BM_forward/20/", "BM_forward/20/"):
    if b:
        gf = gflops(b) * secs(b)
        print("| forward, batch 20 | %s | %.0f ms | %.0f | %s | %s |" % (label, secs(b) * 1e3, gflops(b), ratio(gflops(b), k), cpu_cols(b, gf, k)))
samples = {"OpenBLAS, variables as set": ("sample-openblas-set.json", 0), "OpenBLAS, variables unset": ("sample-openblas-unset.json", 0),
           "oneDNN fp32": ("sample-onednn-fp32.json", 1), "oneDNN bf16": ("sample-onednn-bf16.json", 2)}
sample_runs = {}
for label, (f, k) in samples.items():
    r = load(f)
    b = get(r, "BM_sample/10/0/%d" % k)
    if b:
        sample_runs[label] = (b, k)
        print("| full size, 10 reps × 50 steps (%.2f TFLOP) | %s | %.2f s | %.0f | %s | %s |"
              % (gflops(b) * secs(b) / 1e3, label, secs(b), gflops(b), ratio(gflops(b), k), cpu_cols(b, gflops(b) * secs(b), k)))
builtin = {}
for label, b, k in configs("BM_builtin_predict/1/", "BM_builtin_predict/1/"):
    if b:
        builtin[label] = (b, k)
        g = b["GFLOP"] / secs(b)
        print("| built-in model, demo clip, 10 guided reps, whole prediction (%.0f GFLOP) | %s | %.2f s (sampling %.2f s) | %.0f | %s | %s |"
              % (b["GFLOP"], label, secs(b), b["sampling_s"], g, ratio(g, k), cpu_cols(b, b["GFLOP"], k)))
for label, b, k in configs("BM_builtin_predict/0/", "BM_builtin_predict/0/"):
    if b:
        print("| built-in model, first x̂0 preview (request to step 1's positions) | %s | %.3f s | | | |" % (label, b["first_preview_s"]))
print()
print("PyTorch peer (%s, OMP_WAIT_POLICY=PASSIVE, torch.set_num_threads(cores), one forward per step):" % "bench/torch_peer.py")
print()
print("| PyTorch | forward, batch 20 | full size, 10 reps × 50 steps |")
print("|---|---|---|")
for label, f in (("fp32, OPENBLAS_* as set", "torch-fp32-set.json"), ("fp32, OPENBLAS_* unset", "torch-fp32-unset.json"),
                 ("bf16 autocast", "torch-bf16.json")):
    p = os.path.join(d, f)
    if os.path.exists(p):
        t = json.load(open(p))
        print("| %s (torch %s) | %.0f ms | %.2f s |" % (label, t["torch"], t["forward_20"] * 1e3, t["sample_10_single"]))
print()
print("Per-stage profile (ms per forward; the forward at batch 20, and the built-in model's forwards at batch 20 = 10 reps × 2 guidance passes):")
print()
print("| job | backend | " + " | ".join(STAGES) + " |")
print("|---|---|" + "---|" * len(STAGES))
for label, b, k in configs("BM_forward/20/", "BM_forward/20/"):
    if b and "ms_qkv" in b:
        print("| forward, full size | %s | " % label + " | ".join("%.1f" % b["ms_" + s] for s in STAGES) + " |")
for label, (b, k) in builtin.items():
    if "ms_qkv" in b:
        print("| built-in predict | %s | " % label + " | ".join("%.2f" % b["ms_" + s] for s in STAGES) + " |")
print()
for label, (b, k) in builtin.items():
    n_fwd = 50
    fwd = sum(b.get("ms_" + s, 0) for s in STAGES) * n_fwd / 1e3
    print("- built-in predict, %s: total %.2f s = network %.2f s + rest of sampling %.2f s + after sampling %.2f s (positions, uncertainty, MPJPE)"
          % (label, secs(b), fwd, b["sampling_s"] - fwd, secs(b) - b["sampling_s"]))
