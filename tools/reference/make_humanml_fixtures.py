#!/usr/bin/env python3
"""Write the HumanML3D golden files (deterministic; float64 reference, stored as float32):

    /usr/bin/python3 tools/reference/make_humanml_fixtures.py --out tests/fixtures

Frame-major layout as tests/fixtures/README.md. Written with tools/reference/humanml_ref.py,
mdmp_ref.py and diffusion_ref.py.

tests/fixtures/humanml.golden.safetensors  (feature transforms, uncertainty, metrics)
------------------------------------------------------------------------------------------
  positions        F32 [60, 22, 3]  synthetic walk-and-turn skeleton (humanml_ref.synthetic_walk,
                                    constant bone lengths, twist 0.15 rad, not on the floor,
                                    not at the origin, heading 0.7 rad, turning 60 deg)
  features         F32 [59, 263]    features_from_positions(positions) (defaults: no retargeting,
                                    smooth_forward, gaussian mode 'nearest', upstream IK across)
  global_positions F32 [60, 22, 3]  positions after floor / origin / face +Z (upstream's
                                    "new ground truth positions")
  canonical        F32 [59, 22, 3]  what recover_from_ric(features) reproduces: the
                                    canonicalised positions of frames 0..58 (= global_positions
                                    [:-1], the first IK root rotation being the identity)
  root_quat        F32 [60, 4]      IK root rotation r_rot (w, x, y, z); root_quat[0] = identity
  features_ik_fixed F32 [59, 263]   the same with ik_across_convention="fixed": IK root rotation
                                    from (j2-j1)+(j17-j16) instead of upstream's (j1-j2)+(j17-j16)
  ric_xyz          F32 [59, 22, 3]  recover_from_ric(features), upstream float32 torch semantics
  rot_offsets      F32 [22, 3]      raw offsets x mean bone length of ric_xyz
  rot_xyz          F32 [59, 22, 3]  recover_from_rot(features, rot_offsets) (float64 reference;
                                    equals canonical to ~1e-7 m)
  random_features  F32 [3, 40, 263] random normal features, small root velocities
  random_ric_xyz   F32 [3, 40, 22, 3] recover_from_ric(random_features) (float32 torch)
  joint_map_in     F32 [5, 263]     random values
  joint_map_out    F32 [5, 22]      joint_map(joint_map_in) (corrected root indices 193..195)
  md_pred          F32 [4, 30, 22, 3] random repetitions of global positions
  md_std           F32 [30, 22, 3]  unbiased std over the 4 repetitions
  md_mean          F32 [30, 22]     md_std averaged over x, y, z
  mp_pred          F32 [3, 196, 22, 3] random predictions
  mp_gt            F32 [150, 22, 3] random ground truth (G = 150)
  mp_prefix        I64 [1]          50
  mp_fps           F32 [1]          20
  mp_horizons_s    F32 [9]          0.5 .. 4.5 (frames 60 .. 140 < G)
  mp_mm            F32 [9]          MPJPE (mm) at those horizons

tests/fixtures/tiny_hml.model.safetensors  (our model format)
------------------------------------------------------------------------------------------
  hml_vec, 263 features, 196 frames, latent 32, 2 layers, 4 heads, ff 64, gelu, learned
  variance, GCN, text (16-d embedding, encoder "none", working text conditioning), prefix 50,
  50 cosine steps, guidance 2.5, fps 20; random weights (mdmp_ref.build_model seed 201,
  perturb; then output_process.poseFinal.weight x4 and .att x3); normalization.mean/std from synthetic walks' features (std floored at 1e-2).

tests/fixtures/tiny_hml.golden.safetensors  (end-to-end prediction)
------------------------------------------------------------------------------------------
  input_features   F32 [80, 263]    features of a synthetic walk (G = 80 > P = 50)
  text_embed       F32 [16]         text embedding (fixed values)
  guidance         F32 [1]          2.5
  motion_normalized F32 [196, 263]  (input - mean) / std (float32), zero-padded to 196 frames
  step0_x0         F32 [3, 196, 263] guided x0 prediction of the first step (t = 49)
  pred_features    F32 [3, 196, 263] final sample * std + mean (float32)
  pred_xyz         F32 [3, 196, 22, 3] recover_from_ric(pred_features)
  gt_xyz           F32 [80, 22, 3]  recover_from_ric(input_features)
  unc_mode_divergence_xyz F32 [196, 22, 3]  unbiased std over the 3 repetitions
  unc_mode_divergence     F32 [196, 22]
  unc_denoising    F32 [3, 196, 22] variance over the x_{t-1} snapshots after steps
                                    k = 30, 32, ..., 48 (t = 19, 17, ..., 1), joint-mapped
  final_logvar     F32 [3, 196, 263] log-variance of the last step (t = 0), normalised space
  unc_predicted_variance F32 [3, 196, 22] joint_map(exp(final_logvar) * std^2)
  mpjpe_horizons_s F32 [2]          0.5, 1.0 (frames 60, 70 < G = 80)
  mpjpe_mm         F32 [2]
  denoising_steps  I64 [10]         30, 32, ..., 48
  noise_seed       I64 [1]          -1 (no seeded RNG: the noise is the formula below)
  The noise is not stored: noise[k, r, f, c] for k = 0..50 (0 = x_T, k+1 = step k), r = 0..2,
  f = 0..195, c = 0..262 is humanml_ref.formula_noise, metadata "noise_formula".
"""

import argparse
import json
import math
import os
import sys

import numpy as np

_HERE = os.path.dirname(os.path.abspath(__file__))
_TOOLS = os.path.dirname(_HERE)
for p in (_HERE, _TOOLS):
    if p not in sys.path:
        sys.path.insert(0, p)

import mdmp_format  # noqa: E402
import humanml_ref as H  # noqa: E402

GOLDEN_VERSION = "1"

TINY_HML_CONFIG = {
    "arch": "mdmp",
    "representation": "hml_vec",
    "n_feats": 263,
    "n_frames": 196,
    "latent_dim": 32,
    "num_layers": 2,
    "num_heads": 4,
    "ff_size": 64,
    "activation": "gelu",
    "learned_variance": True,
    "use_gcn": True,
    "cond_mode": "text",
    "text_embed_dim": 16,
    "text_encoder": "none",
    "text_always_masked": False,
    "cond_mask_prob": 0.1,
    "prefix_frames": 50,
    "diffusion_steps": 50,
    "noise_schedule": "cosine",
    "guidance": 2.5,
    "fps": 20.0,
    "layer_norm_eps": 1e-5,
    "name": "tiny_hml",
    "source": ("random weights, tools/reference/make_humanml_fixtures.py (seed 201; "
               "output_process.poseFinal.weight x4, .att x3)"),
}
TINY_HML_SEED = 201
OUTPUT_WEIGHT_SCALE = 4.0
OUTPUT_ATT_SCALE = 3.0
TINY_HML_REPS = 3

GOLDEN_WALK = dict(T=60, twist=0.15, phase=0.8)
INPUT_WALK = dict(T=81, speed=1.1, heading0=-0.4, turn_deg=-45.0, turn_start=30,
                  start_xz=(-0.6, 2.0), y_offset=-0.1, twist=0.1, phase=0.3)
STATS_WALKS = [
    dict(T=120, speed=0.8, turn_deg=90.0, turn_start=10, heading0=0.0),
    dict(T=120, speed=1.2, turn_deg=-60.0, turn_start=40, heading0=1.0, twist=0.1, phase=1.0),
    dict(T=120, speed=1.6, turn_deg=30.0, turn_start=0, heading0=-2.0, stride_frames=16.0, phase=2.0),
    dict(T=120, speed=1.0, turn_deg=-120.0, turn_start=20, heading0=2.5, twist=0.2, phase=0.5,
         stride_frames=24.0),
]


def _f32(a):
    return np.ascontiguousarray(np.asarray(a, dtype=np.float32))


def humanml_golden():
    g = {}
    P = H.synthetic_walk(**GOLDEN_WALK)
    out = H.features_from_positions(P, return_all=True)
    feats = _f32(out["features"])
    g["positions"] = _f32(P)
    g["features"] = feats
    g["global_positions"] = _f32(out["global_positions"])
    g["canonical"] = _f32(out["canonical"])
    g["root_quat"] = _f32(out["root_quat"])
    g["features_ik_fixed"] = _f32(H.features_from_positions(P, ik_across_convention="fixed"))
    g["ric_xyz"] = H.recover_from_ric(feats)
    offs = H.offsets_from_positions(H.recover_from_ric_np(feats))
    g["rot_offsets"] = _f32(offs)
    g["rot_xyz"] = _f32(H.recover_from_rot(feats, g["rot_offsets"]))

    rng = np.random.default_rng(7001)
    rf = rng.standard_normal((3, 40, 263))
    rf[..., 0] *= 0.05
    rf[..., 1:3] *= 0.05
    rf[..., 3] = 0.9 + 0.05 * rf[..., 3]
    rf[..., 4:67] *= 0.3
    g["random_features"] = _f32(rf)
    g["random_ric_xyz"] = H.recover_from_ric(g["random_features"])

    jm = _f32(rng.standard_normal((5, 263)))
    g["joint_map_in"] = jm
    g["joint_map_out"] = _f32(H.joint_map(jm))

    md = _f32(rng.standard_normal((4, 30, 22, 3)) * 0.1 + np.array([0.0, 1.0, 0.0]))
    g["md_pred"] = md
    s, m = H.mode_divergence(md)
    g["md_std"] = _f32(s)
    g["md_mean"] = _f32(m)

    mp_pred = _f32(rng.standard_normal((3, 196, 22, 3)) * 0.2)
    mp_gt = _f32(rng.standard_normal((150, 22, 3)) * 0.2)
    hs, mm = H.mpjpe_by_horizon(mp_pred, mp_gt, 50, 20.0)
    g["mp_pred"] = mp_pred
    g["mp_gt"] = mp_gt
    g["mp_prefix"] = np.array([50], dtype=np.int64)
    g["mp_fps"] = np.array([20.0], dtype=np.float32)
    g["mp_horizons_s"] = _f32(hs)
    g["mp_mm"] = _f32(mm)

    meta = {
        "mdmp.golden_version": GOLDEN_VERSION,
        "generator": "tools/reference/make_humanml_fixtures.py",
        "description": (
            "HumanML3D feature transforms, uncertainty indices and metrics; tensor list in the "
            "docstring of tools/reference/make_humanml_fixtures.py. Positions metres, Y up, "
            "frame-major."),
        "features": ("features_from_positions defaults: no retargeting (own bone lengths), floor, "
                     "origin, face +Z with across (j2-j1)+(j17-j16) of frame 0; IK root rotation with "
                     "upstream's across (j1-j2)+(j17-j16) (features_ik_fixed: (j2-j1)+(j17-j16)), "
                     "forward smoothed by a Gaussian sigma 20, truncate 4, mode 'nearest' (scipy "
                     "semantics), root rotation of frame 0 forced to identity (as MDM/MDMP's "
                     "skeleton.py); foot threshold 0.002 on the squared displacement"),
        "canonical": ("global_positions[:-1] = what recover_from_ric(features) reproduces (the first "
                      "IK root rotation being the identity)"),
        "rot_xyz": "upstream recover_from_rot with rot_offsets (raw offsets x mean bone length of ric_xyz)",
        "joint_map": ("joint 0 = f0+f1+f2+f3+f193+f194+f195; joint j>=1 = sum f[4+3(j-1)..+2] + "
                      "f[67+6(j-1)..+5] + f[193+3j..+2]; contacts 259..262 ignored"),
        "mpjpe": ("horizons 0.5..5.5 s at frame P+round(h*fps), kept where frame < G and < N; mean "
                  "over repetitions and 22 joints of the L2 distance, x1000"),
    }
    return g, meta


def stats_features():
    feats = []
    for kw in STATS_WALKS:
        feats.append(H.features_from_positions(H.synthetic_walk(**kw)))
    feats.append(H.features_from_positions(H.synthetic_walk(**GOLDEN_WALK)))
    return np.concatenate(feats, axis=0)


def tiny_hml_mean_std():
    f = stats_features()
    mean = f.mean(axis=0)
    std = np.maximum(f.std(axis=0), 1e-2)
    return _f32(mean), _f32(std)


def text_embed_values(E=16):
    return _f32([0.5 * math.cos(0.7 * i + 0.3) for i in range(E)])


def write_tiny_hml_model(path):
    import mdmp_ref
    import torch
    model = mdmp_ref.build_model(TINY_HML_CONFIG, seed=TINY_HML_SEED, perturb=True)
    # larger output weights so that the repetitions differ visibly (mode divergence of cm, not mm)
    with torch.no_grad():
        model.output_process.poseFinal.weight.mul_(OUTPUT_WEIGHT_SCALE)
        model.output_process.poseFinal.att.mul_(OUTPUT_ATT_SCALE)
    mean, std = tiny_hml_mean_std()
    mdmp_ref.save_model(path, model, TINY_HML_CONFIG, mean, std)


def tiny_hml_golden(model_path):
    import mdmp_ref
    import torch
    model, config, norm = mdmp_ref.load_model(model_path)
    T, N, F = config["diffusion_steps"], config["n_frames"], config["n_feats"]
    R = TINY_HML_REPS
    inp = _f32(H.features_from_positions(H.synthetic_walk(**INPUT_WALK)))
    te = text_embed_values(config["text_embed_dim"])
    guidance = float(config["guidance"])
    noise = H.formula_noise(T + 1, R, N, F)
    res = H.predict(model, config, norm["mean"], norm["std"], inp, te, noise, guidance)
    g = {
        "input_features": inp,
        "text_embed": te,
        "guidance": np.array([guidance], dtype=np.float32),
        "noise_seed": np.array([-1], dtype=np.int64),
    }
    for k in ("motion_normalized", "step0_x0", "pred_features", "pred_xyz", "gt_xyz",
              "unc_mode_divergence_xyz", "unc_mode_divergence", "unc_denoising", "final_logvar",
              "unc_predicted_variance", "mpjpe_horizons_s", "mpjpe_mm", "denoising_steps"):
        g[k] = res[k]
    meta = {
        "mdmp.golden_version": GOLDEN_VERSION,
        "generator": "tools/reference/make_humanml_fixtures.py (PyTorch %s)" % torch.__version__,
        "model": os.path.basename(model_path),
        "mdmp.config": json.dumps(config),
        "description": (
            "End-to-end prediction with tiny_hml.model.safetensors: normalise input_features "
            "(float32 (x-mean)/std), zero-pad to 196 frames, 50 guided steps (conditional pass with "
            "text_embed, unconditional with zeros, out = uncond + 2.5*(cond-uncond) on all 526 "
            "channels), prefix = first 50 frames, R = 3; tensor list in the docstring of "
            "tools/reference/make_humanml_fixtures.py. pred_features holds all 3 repetitions."),
        "noise_formula": H.NOISE_FORMULA,
        "noise_shape": "[51, 3, 196, 263]",
        "repetitions": str(R),
        "prefix_frames": str(config["prefix_frames"]),
        "fps": "20",
        "denoising": "unbiased variance over x_{t-1} after steps k=30,32,...,48 (t=19,17,...,1), normalised space, joint-mapped",
        "predicted_variance": "joint_map(exp(final_logvar) * std^2), final_logvar = log-variance of the t=0 step",
        "mode_divergence": "unbiased std over the 3 repetitions of pred_xyz; mean over xyz",
        "mpjpe": "gt_xyz vs pred_xyz at frames 50+round(20h) < 80: h = 0.5, 1.0",
    }
    return g, meta


def write_all(out_dir):
    os.makedirs(out_dir, exist_ok=True)
    written = []
    p = os.path.join(out_dir, "humanml.golden.safetensors")
    g, meta = humanml_golden()
    mdmp_format.write_safetensors(p, g, meta)
    written.append(p)
    mp = os.path.join(out_dir, "tiny_hml.model.safetensors")
    write_tiny_hml_model(mp)
    written.append(mp)
    gp = os.path.join(out_dir, "tiny_hml.golden.safetensors")
    g, meta = tiny_hml_golden(mp)
    mdmp_format.write_safetensors(gp, g, meta)
    written.append(gp)
    return written


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, help="output folder (tests/fixtures)")
    args = ap.parse_args(argv)
    import torch
    torch.set_num_threads(os.cpu_count() or 1)
    for p in write_all(args.out):
        print("%8d  %s" % (os.path.getsize(p), p))
    return 0


if __name__ == "__main__":
    sys.exit(main())
