"""Shared helpers of the python tests (run from the repo root:
/usr/bin/python3 -m unittest discover -s tools/tests -v)."""

import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
TOOLS = os.path.dirname(HERE)
REPO = os.path.dirname(TOOLS)
REFERENCE = os.path.join(TOOLS, "reference")
FIXTURES = os.path.join(REPO, "tests", "fixtures")
PYTHON = sys.executable or "/usr/bin/python3"

for p in (TOOLS, REFERENCE):
    if p not in sys.path:
        sys.path.insert(0, p)

TINY = {
    "arch": "mdmp", "representation": "xyz", "n_feats": 12, "n_frames": 24, "latent_dim": 32,
    "num_layers": 2, "num_heads": 4, "ff_size": 64, "activation": "gelu",
    "learned_variance": False, "use_gcn": True, "cond_mode": "text", "text_embed_dim": 16,
    "text_encoder": "none", "text_always_masked": True, "cond_mask_prob": 0.1,
    "prefix_frames": 8, "diffusion_steps": 50, "noise_schedule": "cosine", "guidance": 2.5,
    "fps": 20.0, "layer_norm_eps": 1e-5,
}


def tiny(**kw):
    c = dict(TINY)
    c.update(kw)
    return c
