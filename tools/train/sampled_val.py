#!/usr/bin/env python3
"""Validation by sampling: the error of whole sampled futures, not of one denoising step.

The trainer's validation losses score one denoising step at a random t. They do not rank models by
the futures that 50 steps of sampling give (docs/training.md, "A larger network from scratch in
bf16": at the same validation MSE the larger network sampled worse futures). This runs the sampler
on a fixed set of validation windows, joins each future to the observed prefix as `mdmp predict`
does, and scores the first seconds of the future in joint positions: MPJPE in mm, global and local
(pelvis subtracted), mean over windows, joints and valid frames.

train.py logs it every --val-sample-every steps. As a command it compares model files on the
same windows:

    /usr/bin/python3 tools/train/sampled_val.py --data /tmp/mdmp-train/cmu22-features.npz \\
        assets/models/mdmp-cmu22-small.safetensors /tmp/mdmp-train/big2.safetensors
"""
import argparse
import os
import sys

import numpy as np
import torch

HERE = os.path.dirname(os.path.abspath(__file__))
for sub in ("..", "../reference", "../text"):
    sys.path.insert(0, os.path.normpath(os.path.join(HERE, sub)))
import diffusion_ref  # noqa: E402
import humanml_ref  # noqa: E402


def fixed_noise(shape, steps, seed):
    """The sampler's noise for every step, [steps + 1, B, N, F], from its own generator (the
    training run's random streams stay untouched)."""
    return torch.randn((steps + 1,) + tuple(shape), generator=torch.Generator().manual_seed(seed))


# --variance: the reverse steps' variance as the model predicts it, or forced to either end of its
# learned range (the posterior's, or beta_t), to see what the variance head does to the futures.
VARIANCE_FRACTION = {"model": None, "small": -1.0, "large": 1.0}


def sampled_errors(model, diff, x0, mask, te, prefix, norm, noise, guidance, seconds=2.0, fps=20.0, variance="model"):
    """(global mm, local mm): the sampled futures of the windows x0 [B,N,F] (normalised, on the
    model's device), joined to their observed prefix, against the truth over the frames
    prefix .. prefix + seconds * fps where the window is valid (mask [B,N])."""
    forced = VARIANCE_FRACTION[variance]
    if forced is not None and not diff.learned_variance:
        raise ValueError("--variance %s needs a model with learned variance" % variance)
    dev = x0.device
    T = diff.T
    x = noise[0].to(dev)
    was_training = model.training
    model.eval()
    with torch.no_grad():
        for k in range(T):
            t = torch.full((x0.shape[0],), T - 1 - k, dtype=torch.int64, device=dev)
            out = diffusion_ref.guided_output(model, diff.config, x, t, x0, te, guidance).float()
            if forced is not None:
                out[..., diff.F:] = forced
            x, _, _ = diff.p_sample(out, x, t, noise[k + 1].to(dev))
    model.train(was_training)
    joined = torch.cat([x0[:, :prefix], x[:, prefix:]], dim=1)
    return future_errors(joints(joined, norm), joints(x0, norm), mask, prefix, seconds, fps)


def joints(x, norm):
    """Global joint positions [B,N,J,3] of normalised features x [B,N,F]."""
    mean, std = norm
    return humanml_ref.recover_from_ric_torch(x * std + mean)


def future_errors(pred, truth, mask, prefix, seconds=2.0, fps=20.0):
    """(global mm, local mm) of the joint positions pred against truth [B,N,J,3] over the frames
    prefix .. prefix + seconds * fps where the window is valid (mask [B,N])."""
    last = min(truth.shape[1], prefix + int(round(seconds * fps)) + 1)
    w = mask[:, prefix:last]
    d = (pred - truth)[:, prefix:last]
    d_local = ((pred - pred[..., :1, :]) - (truth - truth[..., :1, :]))[:, prefix:last]
    n = (w.sum() * d.shape[-2]).clamp(min=1)

    def mm(v):
        return float((v.norm(dim=-1) * w.unsqueeze(-1)).sum() / n) * 1000.0

    return mm(d), mm(d_local)


def zero_velocity_errors(x0, mask, prefix, norm, seconds=2.0, fps=20.0):
    """The same scores for the last observed pose held: the reference a future has to beat."""
    truth = joints(x0, norm)
    held = torch.cat([truth[:, :prefix], truth[:, prefix - 1:prefix].expand(-1, truth.shape[1] - prefix, -1, -1)], dim=1)
    return future_errors(held, truth, mask, prefix, seconds, fps)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("models", nargs="+", help="model files (.safetensors)")
    ap.add_argument("--data", required=True, help="prepare_cmu22.py's features (.npz)")
    ap.add_argument("--split", default="val", choices=("train", "val", "test"))
    ap.add_argument("--windows", type=int, default=32)
    ap.add_argument("--seconds", type=float, default=2.0)
    ap.add_argument("--seed", type=int, default=10)
    ap.add_argument("--guidance", type=float, default=-1.0, help="default: each model's")
    ap.add_argument("--variance", default="model", choices=sorted(VARIANCE_FRACTION),
                    help="the reverse steps' variance: the model's, or its learned range's small (posterior) or large (beta_t) end")
    a = ap.parse_args(argv)
    import glove_reference
    import mdmp_ref
    import windows

    def fail(path, why):
        sys.exit("sampled_val: error: %s" % (why if str(why).startswith(path) else "%s: %s" % (path, why)))

    for path in [a.data] + a.models:
        if not os.path.isfile(path):
            fail(path, "no such file")
    models = {}
    for path in a.models:  # every file read before the features are
        try:
            models[path] = mdmp_ref.load_model(path)
        except (OSError, ValueError, KeyError) as e:
            fail(path, e)
    torch.set_num_threads(os.cpu_count())
    try:
        base = dict(np.load(a.data))
    except (OSError, ValueError) as e:
        fail(a.data, "not prepare_cmu22.py's features (%s)" % e)
    missing = [k for k in ("features", "offsets", "split", "text") if k not in base]
    if missing:
        fail(a.data, "not prepare_cmu22.py's features (no %s)" % missing[0])
    enc = glove_reference.read_vocab(os.path.join(HERE, "..", "..", "assets", "text", "glove-100d.vocab"))
    what = "model (%d %s windows, first %.1f s%s)" % (a.windows, a.split, a.seconds, "" if a.variance == "model" else ", variance " + a.variance)
    print("%-56s %12s %12s" % (what, "global mm", "local mm"))
    baselines = []
    for path in a.models:
        model, cfg, normalization = models[path]
        data = dict(base, **normalization)
        P, N = cfg["prefix_frames"], cfg["n_frames"]
        w = windows.Windows(data, a.split, N, P + 10, enc, np.random.default_rng(a.seed))
        x, mask, te = w.batch(a.windows)
        norm = tuple(torch.from_numpy(np.asarray(data[k], np.float32)) for k in ("mean", "std"))
        diff = diffusion_ref.Diffusion(cfg)
        g = cfg["guidance"] if a.guidance < 0 else a.guidance
        try:
            e, el = sampled_errors(model, diff, x, mask, te, P, norm, fixed_noise(x.shape, diff.T, a.seed), g, a.seconds, cfg["fps"], a.variance)
        except ValueError as why:
            fail(path, why)
        baselines.append(tuple(round(v, 1) for v in zero_velocity_errors(x, mask, P, norm, a.seconds, cfg["fps"])))
        print("%-56s %12.1f %12.1f" % (os.path.basename(path), e, el), flush=True)
    label = "zero velocity (last pose held)"
    if len(set(baselines)) == 1:  # the same windows for every model unless their frame counts differ
        print("%-56s %12.1f %12.1f" % ((label,) + baselines[0]))
    else:
        for path, b in zip(a.models, baselines):
            print("%-56s %12.1f %12.1f" % (("%s: %s's windows" % (label, os.path.basename(path)),) + b))


if __name__ == "__main__":
    main()
