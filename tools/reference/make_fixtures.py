#!/usr/bin/env python3
"""Write golden test data for the C++ engine with the PyTorch reference (tools/reference).

Committed tiny fixtures (see tests/fixtures/README.md):

    /usr/bin/python3 tools/reference/make_fixtures.py --tiny --out tests/fixtures

Golden data for any model file in our format (the full-size parity test):

    /usr/bin/python3 tools/reference/make_fixtures.py --model MODEL.safetensors \
        --golden OUT.golden.safetensors [--forward-only] [--batch B] [--reps R] \
        [--sample-steps K] [--max-sample-seconds S] [--seed S]

The golden file holds forward.* (one batched forward pass with intermediate activations) and,
unless --forward-only, sample.* (a sampling run of R repetitions with injected noise). At full
size, if the whole run would take longer than --max-sample-seconds (60), only the first 3 steps
are written; the metadata key "sample.steps" always says how many steps sample.* holds.
"""

import argparse
import json
import os
import sys

import numpy as np
import torch

_HERE = os.path.dirname(os.path.abspath(__file__))
_TOOLS = os.path.dirname(_HERE)
for p in (_HERE, _TOOLS):
    if p not in sys.path:
        sys.path.insert(0, p)

import mdmp_format  # noqa: E402
import mdmp_ref  # noqa: E402
import diffusion_ref  # noqa: E402

GOLDEN_VERSION = "1"

_TINY_BASE = {
    "arch": "mdmp",
    "representation": "xyz",
    "n_feats": 12,
    "n_frames": 24,
    "latent_dim": 32,
    "num_layers": 2,
    "num_heads": 4,
    "ff_size": 64,
    "activation": "gelu",
    "learned_variance": False,
    "use_gcn": True,
    "cond_mode": "text",
    "text_embed_dim": 16,
    "text_encoder": "none",
    "text_always_masked": True,
    "cond_mask_prob": 0.1,
    "prefix_frames": 8,
    "diffusion_steps": 50,
    "noise_schedule": "cosine",
    "guidance": 2.5,
    "fps": 20.0,
    "layer_norm_eps": 1e-5,
}


def tiny_configs():
    fixed = dict(_TINY_BASE, name="tiny_fixed",
                 source="random weights, tools/reference/make_fixtures.py --tiny (seed 101)")
    lv = dict(_TINY_BASE, learned_variance=True, text_always_masked=False, name="tiny_lv",
              source="random weights, tools/reference/make_fixtures.py --tiny (seed 102)")
    linear = dict(_TINY_BASE, use_gcn=False, activation="relu", noise_schedule="linear",
                  cond_mode="none", text_embed_dim=0, text_encoder="none", learned_variance=False,
                  guidance=1.0, name="tiny_linear",
                  source="random weights, tools/reference/make_fixtures.py --tiny (seed 103)")
    return [("tiny_fixed", fixed, 101), ("tiny_lv", lv, 102), ("tiny_linear", linear, 103)]


def forward_timesteps(T, B):
    base = [0, 1, T // 2, T - 1]
    return np.array([base[i % 4] for i in range(B)], dtype=np.int64)


def make_golden(model, config, seed, batch=4, reps=2, forward_only=False, sample_steps=None,
                max_sample_seconds=None):
    """Returns (tensors, metadata) of a golden file for ``model``."""
    rng = np.random.default_rng(seed)
    F, N, T = config["n_feats"], config["n_frames"], config["diffusion_steps"]
    text = config["cond_mode"] == "text"
    E = config["text_embed_dim"]
    g = {}

    # ---- forward case ----
    x = rng.standard_normal((batch, N, F)).astype(np.float32)
    t = forward_timesteps(T, batch)
    motion = rng.standard_normal((batch, N, F)).astype(np.float32)
    keep = np.array([1.0 if i % 2 == 0 else 0.0 for i in range(batch)], dtype=np.float32)
    te = rng.standard_normal((batch, E)).astype(np.float32) if text else None
    if not text:
        keep[:] = 1.0
    res = mdmp_ref.run_forward(model, x, t, motion, te, keep)
    g["forward.x"] = x
    g["forward.t"] = t
    g["forward.motion"] = motion
    if text:
        g["forward.text_embed"] = te
    g["forward.text_keep"] = keep
    g["forward.out"] = res["out"]
    g["forward.act.input"] = res["act.input"]
    for l in range(config["num_layers"]):
        g["forward.act.layer%d" % l] = res["act.layer%d" % l]

    meta = {
        "mdmp.golden_version": GOLDEN_VERSION,
        "mdmp.config": json.dumps(config),
        "generator": "tools/reference/make_fixtures.py (PyTorch %s)" % torch.__version__,
        "seed": str(seed),
        "forward.batch": str(batch),
    }

    # ---- sampling case ----
    if not forward_only:
        m1 = rng.standard_normal((N, F)).astype(np.float32)
        s_motion = np.repeat(m1[None], reps, axis=0)
        s_text = rng.standard_normal((E,)).astype(np.float32) if text else None
        noise = rng.standard_normal((T + 1, reps, N, F)).astype(np.float32)
        guidance = float(config["guidance"])
        diff = diffusion_ref.Diffusion(config)
        out = diff.sample_loop(model, s_motion, s_text, guidance, noise, steps=sample_steps,
                               max_seconds=max_sample_seconds)
        g["sample.motion"] = s_motion
        if text:
            g["sample.text_embed"] = s_text
        g["sample.guidance"] = np.array([guidance], dtype=np.float32)
        g["sample.noise"] = out["noise"]
        g["sample.xt"] = out["xt"]
        g["sample.x0"] = out["x0"]
        g["sample.logvar"] = out["logvar"]
        g["sample.final"] = out["final"]
        meta["sample.steps"] = str(out["steps"])
        meta["sample.repetitions"] = str(reps)
        meta["sample.guidance_passes"] = "2" if diffusion_ref.uses_two_passes(config, guidance) else "1"
    return g, meta


def write_schedule_golden(path, steps=50):
    tensors = {}
    for name in ("cosine", "linear"):
        s = diffusion_ref.make_schedule(name, steps)
        for k, v in s.arrays().items():
            tensors["%s%d.%s" % (name, steps, k)] = np.asarray(v, dtype=np.float64)
    meta = {"mdmp.golden_version": GOLDEN_VERSION,
            "generator": "tools/reference/make_fixtures.py",
            "note": "upstream SpacedDiffusion schedules (float64); T = %d" % steps}
    mdmp_format.write_safetensors(path, tensors, meta)


def write_tiny(out_dir):
    os.makedirs(out_dir, exist_ok=True)
    written = []
    p = os.path.join(out_dir, "schedule.golden.safetensors")
    write_schedule_golden(p)
    written.append(p)
    for name, config, seed in tiny_configs():
        model = mdmp_ref.build_model(config, seed=seed, perturb=True)
        rng = np.random.default_rng(seed)
        F = config["n_feats"]
        mean = rng.standard_normal(F).astype(np.float32)
        std = rng.uniform(0.1, 2.0, F).astype(np.float32)
        mp = os.path.join(out_dir, name + ".model.safetensors")
        mdmp_ref.save_model(mp, model, config, mean, std)
        # golden data from the model as read back from the file
        model2, config2, _ = mdmp_ref.load_model(mp)
        g, meta = make_golden(model2, config2, seed=seed + 1000, batch=4, reps=2)
        meta["model"] = os.path.basename(mp)
        gp = os.path.join(out_dir, name + ".golden.safetensors")
        mdmp_format.write_safetensors(gp, g, meta)
        written += [mp, gp]
    return written


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tiny", action="store_true", help="write the committed tiny fixtures")
    ap.add_argument("--out", help="output folder for --tiny")
    ap.add_argument("--model", help="a model file in our format")
    ap.add_argument("--golden", help="golden file to write for --model")
    ap.add_argument("--forward-only", action="store_true", help="no sampling case")
    ap.add_argument("--batch", type=int, default=4, help="forward batch size (default 4)")
    ap.add_argument("--reps", type=int, default=2, help="sampling repetitions (default 2)")
    ap.add_argument("--sample-steps", type=int, default=None,
                    help="number of sampling steps to run (default: all T, or 3 if too slow)")
    ap.add_argument("--max-sample-seconds", type=float, default=60.0,
                    help="write only 3 steps when the whole loop would take longer (default 60)")
    ap.add_argument("--seed", type=int, default=1234, help="seed of the inputs and noise (--model)")
    args = ap.parse_args(argv)

    torch.set_num_threads(os.cpu_count() or 1)
    if args.tiny:
        if not args.out:
            ap.error("--tiny needs --out")
        for p in write_tiny(args.out):
            print("%8d  %s" % (os.path.getsize(p), p))
        return 0
    if not args.model or not args.golden:
        ap.error("give --tiny --out DIR, or --model PATH --golden OUT")
    if args.batch < 1 or args.reps < 1:
        ap.error("--batch and --reps must be positive")
    try:
        model, config, _ = mdmp_ref.load_model(args.model)
    except (OSError, mdmp_format.FormatError) as e:
        print("make_fixtures: error: %s" % e, file=sys.stderr)
        return 1
    g, meta = make_golden(model, config, seed=args.seed, batch=args.batch, reps=args.reps,
                          forward_only=args.forward_only, sample_steps=args.sample_steps,
                          max_sample_seconds=args.max_sample_seconds)
    meta["model"] = os.path.basename(args.model)
    mdmp_format.write_safetensors(args.golden, g, meta)
    print("wrote %s (%d bytes%s)" % (args.golden, os.path.getsize(args.golden),
                                     "" if args.forward_only else ", %s sampling steps" % meta["sample.steps"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
