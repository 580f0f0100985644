#!/usr/bin/env python3
"""Turns the JSON of bench/run.sh into the markdown table of docs/benchmarks.md."""
import json
import sys

d = sys.argv[1]
eng = {b["name"]: b for b in json.load(open(d + "/engine.json"))["benchmarks"]}
tor = json.load(open(d + "/torch.json"))


def e(name):
    # Google Benchmark inserts "iterations:N/" into fixed-iteration names.
    key = name if name in eng else name.replace("/real_time", "/iterations:1/real_time")
    b = eng[key]
    scale = {"ms": 1e-3, "s": 1.0, "us": 1e-6, "ns": 1e-9}[b["time_unit"]]
    return b["real_time"] * scale, b.get("GFLOP/s", 0) / 1e9


peak = e("BM_sgemm_peak/2048/real_time")[1]
print("measured sgemm peak (2048^3, both cores): %.0f GFLOP/s" % peak)
print()
print("| job | engine | PyTorch | speed-up | engine GFLOP/s (% of sgemm peak) |")
print("|---|---|---|---|---|")
for B in (1, 2, 20):
    t, g = e("BM_forward/%d/0/real_time" % B)
    pt = tor["forward_%d" % B]
    print("| forward, batch %d | %.1f ms | %.1f ms | %.2fx | %.0f (%.0f %%) |" % (B, t * 1e3, pt * 1e3, pt / t, g, 100 * g / peak))
for R in (1, 10):
    t, g = e("BM_sample/%d/1/0/real_time" % R)
    for mode, label in (("concat", "both passes batched"), ("upstream", "two separate passes, as upstream")):
        pt = tor["sample_%d_%s" % (R, mode)]
        print("| 50-step guided sample, %d rep%s, text model (PyTorch: %s) | %.2f s | %.2f s | %.2fx | %.0f (%.0f %%) |"
              % (R, "s" if R > 1 else "", label, t, pt, pt / t, g, 100 * g / peak))
for R in (1, 10):
    t, g = e("BM_sample/%d/0/0/real_time" % R)
    pt = tor["sample_%d_upstream" % R]
    print("| 50-step sample, %d rep%s, upstream-converted model (engine: one pass; PyTorch: two, as upstream) | %.2f s | %.2f s | %.2fx | %.0f (%.0f %%) |"
          % (R, "s" if R > 1 else "", t, pt, pt / t, g, 100 * g / peak))
try:
    print()
    print("peak memory, 10-rep guided sample: mdmp sample %s; PyTorch %s"
          % (open(d + "/cli.time").read().strip(), open(d + "/torch-cli.time").read().strip()))
except OSError:
    pass
try:
    print("mdmp predict, full size, 10 repetitions, all three uncertainty indices: %s" % open(d + "/predict.time").read().strip())
except OSError:
    pass
