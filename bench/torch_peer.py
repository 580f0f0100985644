#!/usr/bin/env python3
"""PyTorch CPU peer of bench/mdmp_bench: the same model files, the same shapes, timed in the same run.

Uses the project's PyTorch reference (tools/reference/mdmp_ref.py, upstream's module structure:
nn.TransformerEncoder post-norm layers, GCN in/out). fp32, torch.set_num_threads(cores),
torch.inference_mode. Run with OMP_WAIT_POLICY=PASSIVE (see docs/benchmarks.md: without it Debian's
torch loses 3-4x to thread oversubscription on 2 cores, which would flatter the engine).

    OMP_WAIT_POLICY=PASSIVE /usr/bin/python3 bench/torch_peer.py --dir /tmp/mdmp-bench [--json out.json]

--bf16 runs under torch.autocast("cpu", dtype=torch.bfloat16) (bf16 matmuls, f32 elsewhere);
--jobs forward_20,sample_10_single limits the run to those jobs (bench/run.sh's backend comparison).
"""
import contextlib
import argparse
import json
import os
import statistics
import sys
import time

import numpy as np
import torch

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools"))
sys.path.insert(0, os.path.join(ROOT, "tools", "reference"))
import mdmp_ref  # noqa: E402
import diffusion_ref  # noqa: E402


AMP = contextlib.nullcontext


def time_forward(model, cfg, B, budget=4.0):
    N, F = cfg["n_frames"], cfg["n_feats"]
    g = torch.Generator().manual_seed(2)
    x = torch.randn(B, N, F, generator=g)
    t = torch.full((B,), 25, dtype=torch.int64)
    keep = torch.ones(B)
    with torch.inference_mode(), AMP():
        for _ in range(2):
            model(x, t, x, None, keep)
        times = []
        start = time.perf_counter()
        while len(times) < 3 or (time.perf_counter() - start < budget and len(times) < 40):
            t0 = time.perf_counter()
            model(x, t, x, None, keep)
            times.append(time.perf_counter() - t0)
    return statistics.median(times), min(times)


def time_sample(model, cfg, R, mode, guidance=2.5):
    """mode 'upstream': ClassifierFreeSampleModel as upstream, two separate passes every step;
    'concat': conditional and unconditional batched into one forward of 2R;
    'single': one pass (what the engine runs for a text-masked model)."""
    N, F, T = cfg["n_frames"], cfg["n_feats"], cfg["diffusion_steps"]
    diff = diffusion_ref.Diffusion(cfg)
    g = torch.Generator().manual_seed(10)
    motion = torch.full((R, N, F), 0.1)
    E = cfg.get("text_embed_dim", 0) or 1
    text = torch.full((R, E), 0.3)
    x = torch.randn(R, N, F, generator=g)
    ones, zeros = torch.ones(R), torch.zeros(R)
    start = time.perf_counter()
    with torch.inference_mode(), AMP():
        for k in range(T):
            t = torch.full((R,), T - 1 - k, dtype=torch.int64)
            if mode == "upstream":
                cond = model(x, t, motion, text, ones)
                unc = model(x, t, motion, text, zeros)
                out = unc + guidance * (cond - unc)
            elif mode == "concat":
                both = model(torch.cat([x, x]), torch.cat([t, t]), torch.cat([motion, motion]), torch.cat([text, text]),
                             torch.cat([ones, zeros]))
                cond, unc = both[:R], both[R:]
                out = unc + guidance * (cond - unc)
            else:
                out = model(x, t, motion, text, ones)
            noise = torch.randn(R, N, F, generator=g)
            x, _, _ = diff.p_sample(out.float(), x, t, noise)
    return time.perf_counter() - start


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dir", default=os.path.join(os.environ.get("TMPDIR", "/tmp"), "mdmp-bench"))
    ap.add_argument("--threads", type=int, default=os.cpu_count())
    ap.add_argument("--json")
    ap.add_argument("--skip-sample", action="store_true")
    ap.add_argument("--bf16", action="store_true", help="bf16 autocast")
    ap.add_argument("--jobs", help="comma-separated: forward_20, sample_10_single, ...")
    a = ap.parse_args()
    torch.set_num_threads(a.threads)
    res = {"torch": torch.__version__, "threads": a.threads, "OMP_WAIT_POLICY": os.environ.get("OMP_WAIT_POLICY", ""), "bf16": a.bf16}
    global AMP
    if a.bf16:
        AMP = lambda: torch.autocast("cpu", dtype=torch.bfloat16)  # noqa: E731
    model, cfg, _ = mdmp_ref.load_model(os.path.join(a.dir, "full-lv.model.safetensors"))
    if a.jobs:
        for job in a.jobs.split(","):
            kind, n = job.split("_")[0], int(job.split("_")[1])
            if kind == "forward":
                res[job] = time_forward(model, cfg, n)[0]
            else:
                res[job] = time_sample(model, cfg, n, job.split("_")[2])
            print("torch %s%s %.3f s" % (job, " (bf16 autocast)" if a.bf16 else "", res[job]), flush=True)
        if a.json:
            with open(a.json, "w") as f:
                json.dump(res, f, indent=1)
        return
    for B in (1, 2, 20):
        med, best = time_forward(model, cfg, B)
        res["forward_%d" % B] = med
        print("torch forward B=%-2d  median %8.1f ms  min %8.1f ms" % (B, med * 1e3, best * 1e3), flush=True)
    if not a.skip_sample:
        tmodel, tcfg, _ = mdmp_ref.load_model(os.path.join(a.dir, "full-lv-text.model.safetensors"))
        for R in (1, 10):
            for mode in ("upstream", "concat"):
                s = time_sample(tmodel, tcfg, R, mode)
                res["sample_%d_%s" % (R, mode)] = s
                print("torch sample R=%-2d %-8s %8.2f s" % (R, mode, s), flush=True)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(res, f, indent=1)


if __name__ == "__main__":
    main()
