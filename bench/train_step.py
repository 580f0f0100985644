#!/usr/bin/env python3
"""Time of one training step of tools/train/train.py, fp32 against --bf16 in the same run: the shipped
recipe's losses (velocity, boundary, position, learned variance) on random features, batch 32, the
optimiser step included. Prints the CPU, the BLAS variables and the median of the steps after warm-up.

    /usr/bin/python3 bench/train_step.py [--latent 256 384 512] [--steps 6]
"""
import argparse
import os
import statistics
import sys
import time

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
import torch  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "tools", "train"))
import train  # noqa: E402


def cpu_name():
    try:
        with open("/proc/cpuinfo") as f:
            info = {k.strip(): v for k, v in (line.split(":", 1) for line in f if ":" in line)}
        return "%s (family %s, model %s)" % (info["model name"].strip(), info["cpu family"].strip(), info["model"].strip())
    except (OSError, KeyError):
        return "unknown CPU"


def step_times(latent, bf16, steps, batch=32):
    a = argparse.Namespace(frames=196, latent=latent, layers=4, heads=4, ff=2 * latent, lv=1, cond_mask_prob=0.1, prefix=50,
                           guidance=1.0, name="bench")
    cfg = train.make_config(a)
    torch.manual_seed(0)
    model = train.mdmp_ref.build_model(cfg, seed=0)
    model.train()
    diff = train.diffusion_ref.Diffusion(cfg)
    opt = torch.optim.AdamW(model.parameters(), lr=1e-4)
    g = torch.Generator().manual_seed(1)
    x0, te = torch.randn(batch, 196, 263, generator=g), torch.randn(batch, 100, generator=g)
    mask, keep = torch.ones(batch, 196), torch.ones(batch)
    norm = (torch.zeros(263), torch.ones(263) * 0.1)  # features of a tenth: positions within metres
    times = []
    for _ in range(steps):
        t = torch.randint(0, 50, (batch,), generator=g)
        noise = torch.randn(x0.shape, generator=g)
        s = time.perf_counter()
        loss, _, _ = train.losses(model, diff, diff.schedule, x0, mask, te, keep, t, noise, 1, 0.05, 1.0, 1.0, 50, 10.0, 1.0, norm, bf16=bf16)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        times.append(time.perf_counter() - s)
    return times


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--latent", type=int, nargs="+", default=[256])
    ap.add_argument("--steps", type=int, default=6, help="steps per configuration; the first 2 are warm-up")
    a = ap.parse_args()
    torch.set_num_threads(os.cpu_count())
    blas = " ".join("%s=%s" % (k, v) for k, v in sorted(os.environ.items()) if k.startswith("OPENBLAS_")) or "(no OPENBLAS_ variables)"
    print("%s, %d threads, torch %s, %s" % (cpu_name(), torch.get_num_threads(), torch.__version__, blas))
    for latent in a.latent:
        med = {}
        for bf16 in (False, True):
            med[bf16] = statistics.median(step_times(latent, bf16, a.steps)[2:])
        print("latent %d: fp32 %.2f s a step, bf16 %.2f s (%.2fx)" % (latent, med[False], med[True], med[False] / med[True]), flush=True)


if __name__ == "__main__":
    main()
