#!/usr/bin/env python3
"""Write a fake *upstream-style* MDMP training folder (random weights) for converter tests:

    OUT/model000000100.pt   torch.save of an OrderedDict state_dict with upstream's key names and
                            order: the positional table with 5000 rows under both
                            sequence_pos_encoder.pe and embed_timestep.sequence_pos_encoder.pe,
                            embed_text present, no clip_model.* keys (upstream deletes them before
                            saving; --with-clip-keys adds a few small fake ones)
    OUT/args.json           the training arguments, with upstream's argument names
    OUT/Mean.npy, Std.npy   float32 (F,), std > 0

Usage:
    /usr/bin/python3 tools/reference/make_upstream_checkpoint.py --out DIR [--small] [--lv]
        [--seed S] [--with-clip-keys] [--no-gcn] [--step N]

Full size (default): 263 features, 196 frames, latent 512, 8 layers, 4 heads, ff 1024 (upstream's
HumanML3D configuration). --small: 263 features and 196 frames, latent 64, 2 layers.
"""

import argparse
import collections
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

import mdmp_ref  # noqa: E402


def upstream_args(latent_dim, layers, lv, use_gcn, save_dir):
    """args.json as upstream's train_mdmp writes it (vars(args), sorted, indent 4): base,
    dataset, model, diffusion and training option groups of utils/parser_util.py."""
    return {
        # base
        "cuda": True,
        "device": 0,
        "seed": 10,
        "batch_size": 64,
        "lv": bool(lv),
        # dataset
        "dataset": "humanml",
        "data_dir": "",
        # model
        "arch": "trans_enc",
        "emb_trans_dec": False,
        "use_gcn": bool(use_gcn),
        "emb_motion_len": 50,
        "layers": layers,
        "latent_dim": latent_dim,
        "cond_mask_prob": 0.1,
        "lambda_rcxyz": 0.0,
        "lambda_vel": 0.0,
        "lambda_fc": 0.0,
        "unconstrained": False,
        # diffusion
        "noise_schedule": "cosine",
        "diffusion_steps": 50,
        "sigma_small": True,
        # training
        "save_dir": save_dir,
        "overwrite": False,
        "train_platform_type": "NoPlatform",
        "lr": 0.0001,
        "weight_decay": 0.0,
        "lr_anneal_steps": 0,
        "eval_batch_size": 32,
        "eval_split": "test",
        "eval_during_training": False,
        "eval_rep_times": 3,
        "eval_num_samples": 1000,
        "log_interval": 1000,
        "save_interval": 50000,
        "num_steps": 600000,
        "num_frames": 60,
        "resume_checkpoint": "",
        "tensorboard_log_dir": "./logs/mdmp",
    }


def model_config(latent_dim, layers, lv, use_gcn):
    """Our config for the network upstream builds from those arguments."""
    return {
        "arch": "mdmp", "representation": "hml_vec", "n_feats": 263, "n_frames": 196,
        "latent_dim": latent_dim, "num_layers": layers, "num_heads": 4, "ff_size": 1024,
        "activation": "gelu", "learned_variance": bool(lv), "use_gcn": bool(use_gcn),
        "cond_mode": "text", "text_embed_dim": 512, "text_encoder": "clip-vit-b32",
        "text_always_masked": True, "cond_mask_prob": 0.1, "prefix_frames": 50,
        "diffusion_steps": 50, "noise_schedule": "cosine", "guidance": 2.5, "fps": 20.0,
        "layer_norm_eps": 1e-5,
    }


def fake_clip_keys():
    g = torch.Generator().manual_seed(7)
    return collections.OrderedDict([
        ("clip_model.positional_embedding", torch.randn(77, 8, generator=g)),
        ("clip_model.ln_final.weight", torch.ones(8)),
        ("clip_model.ln_final.bias", torch.zeros(8)),
        ("clip_model.logit_scale", torch.tensor(4.6052)),
    ])


def make_state_dict(config, seed, with_clip_keys=False):
    model = mdmp_ref.build_model(config, pe_rows=mdmp_ref.UPSTREAM_PE_ROWS, seed=seed, perturb=True)
    sd = model.state_dict()  # upstream key order, both pe copies (same storage, as upstream)
    out = collections.OrderedDict()
    for k, v in sd.items():
        if with_clip_keys and k.startswith("output_process."):
            # upstream registers clip_model after embed_text, before output_process
            for ck, cv in fake_clip_keys().items():
                if ck not in out:
                    out[ck] = cv
        out[k] = v
    return out, model


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, help="folder to write (created)")
    ap.add_argument("--small", action="store_true", help="latent 64, 2 layers (quick)")
    ap.add_argument("--lv", action="store_true", help="learned variance (2F output channels)")
    ap.add_argument("--no-gcn", action="store_true", help="per-frame linear input/output (use_gcn False)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the random weights and Mean/Std")
    ap.add_argument("--with-clip-keys", action="store_true", help="add a few fake clip_model.* tensors")
    ap.add_argument("--step", type=int, default=100, help="training step in the file name (default 100)")
    args = ap.parse_args(argv)

    latent, layers = (64, 2) if args.small else (512, 8)
    use_gcn = not args.no_gcn
    config = model_config(latent, layers, args.lv, use_gcn)
    os.makedirs(args.out, exist_ok=True)
    torch.set_num_threads(os.cpu_count() or 1)

    sd, _ = make_state_dict(config, args.seed, with_clip_keys=args.with_clip_keys)
    ckpt = os.path.join(args.out, "model%09d.pt" % args.step)
    torch.save(sd, ckpt)

    with open(os.path.join(args.out, "args.json"), "w") as f:
        json.dump(upstream_args(latent, layers, args.lv, use_gcn, "./save/" + os.path.basename(os.path.abspath(args.out))),
                  f, indent=4, sort_keys=True)

    rng = np.random.default_rng(args.seed + 17)
    mean = (0.5 * rng.standard_normal(263)).astype(np.float32)
    std = rng.uniform(0.05, 1.5, 263).astype(np.float32)
    np.save(os.path.join(args.out, "Mean.npy"), mean)
    np.save(os.path.join(args.out, "Std.npy"), std)
    print(ckpt)
    return 0


if __name__ == "__main__":
    sys.exit(main())
