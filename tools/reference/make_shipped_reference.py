#!/usr/bin/env python3
"""Stored reference for the shipped model (tests/engine/prediction/test-shipped-model.cpp): the PyTorch reference samples
the model on a fixed observed prefix, text and seed, with the engine's seeded noise re-implemented in
noise_ref.py, and keeps every 13th frame of the result. Rerun when the shipped model changes:

    build/app/mdmp convert /usr/share/assimp/models/BVH/01_01.bvh /tmp/01_01.features.npy --to features --start 0.05 --uniform-skeleton
    /usr/bin/python3 tools/reference/make_shipped_reference.py --input /tmp/01_01.features.npy
"""
import argparse
import hashlib
import json
import os
import sys

import numpy as np

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path[:0] = [HERE, os.path.join(HERE, ".."), os.path.join(HERE, "..", "text")]
import diffusion_ref  # noqa: E402
import glove_reference  # noqa: E402
import mdmp_ref  # noqa: E402
import noise_ref  # noqa: E402
from mdmp_format import write_safetensors  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", default=os.path.join(ROOT, "assets", "models", "mdmp-cmu22-small.safetensors"))
    ap.add_argument("--input", required=True, help="HumanML3D features [T, 263] (.npy); the first prefix frames are used")
    ap.add_argument("--text", default="playground - forward jumps, turn around")
    ap.add_argument("--seed", type=int, default=10)
    ap.add_argument("--reps", type=int, default=2)
    ap.add_argument("--guidance", type=float, default=2.5,
                    help="guidance of the reference (default 2.5, not the model's 1: > 1 runs both passes, the guided path)")
    ap.add_argument("--every", type=int, default=13)
    ap.add_argument("-o", "--out", default=os.path.join(ROOT, "tests", "fixtures", "shipped-model.reference.safetensors"))
    a = ap.parse_args(argv)

    model, cfg, norm = mdmp_ref.load_model(a.model)
    N, F, P, T = cfg["n_frames"], cfg["n_feats"], cfg["prefix_frames"], cfg["diffusion_steps"]
    feats = np.load(a.input).astype(np.float32)
    if feats.ndim != 2 or feats.shape[1] != F or feats.shape[0] < P:
        sys.exit("%s: expected at least %d frames of %d features, got %s" % (a.input, P, F, feats.shape))
    prefix = feats[:P]
    motion = np.zeros((N, F), np.float32)
    motion[:P] = (prefix - norm["mean"]) / norm["std"]
    te = glove_reference.encode(a.text, *glove_reference.read_vocab(os.path.join(ROOT, "assets", "text", "glove-100d.vocab")))[0].astype(np.float32)
    noise = noise_ref.seeded_noise(a.seed, T + 1, a.reps, N * F).reshape(T + 1, a.reps, N, F)
    out = diffusion_ref.Diffusion(cfg).sample_loop(model, np.repeat(motion[None], a.reps, 0), te, a.guidance, noise)
    frames = np.arange(0, N, a.every, dtype=np.int64)
    with open(a.model, "rb") as f:
        sha = hashlib.sha256(f.read()).hexdigest()
    tensors = {
        "input.prefix_features": prefix,
        "input.text_embed": te,
        "expected.frames": frames,
        "expected.sample": np.ascontiguousarray(out["final"][:, frames]).astype(np.float32),
    }
    meta = {"model_sha256": sha, "text": a.text, "seed": str(a.seed), "reps": str(a.reps), "guidance": str(a.guidance),
            "made_by": "tools/reference/make_shipped_reference.py"}
    write_safetensors(a.out, tensors, meta)
    print("wrote %s: %d reps x %d frames; model %s" % (a.out, a.reps, len(frames), sha[:12]))
    print(json.dumps(meta))


if __name__ == "__main__":
    main()
