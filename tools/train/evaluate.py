#!/usr/bin/env python3
"""Test-split evaluation of a model against simple baselines, for the model card.

For every test clip with at least prefix + 10 frames, one window (196 frames or the whole clip) is
predicted from its first 50 frames: the clip's first window (default), or with --window random one at
a seeded uniformly random start, as upstream's test loader crops its items (clips often begin with
the person standing: about half of the first windows' prefix frames, against 30 % over whole clips).
Score: MPJPE (mm, global positions, mean over repetitions and joints) at 0.5 … 5.5 s, only where the
window still has ground truth. Baselines: zero velocity (the last observed pose held) and constant
velocity (the last observed velocity of every joint continued). Ablation: motion + text (guidance)
vs motion only (text masked). Local columns (`*_local`): the same with the pelvis subtracted from
every frame of prediction and ground truth, the error of the body's pose without its trajectory.
Aligned columns (`*_aligned`): the local poses with each predicted frame also turned about the vertical
axis to face as the ground truth's frame does (the best such turn), the error of the articulation
without the facing direction; local minus aligned is what the facing costs.
The text's effect: per horizon, text minus no text over the clips (the same window and noise seed in
both) with a 95 % bootstrap interval over the clips, which says whether it is more than which clips
were drawn.

With --engine build/app/mdmp the predictions come from `mdmp predict` (about 3x faster than the PyTorch
reference, the same numbers up to float rounding); by default every future starts from the observed
prefix (--reconstructed-prefix: the model's own first 50 frames, as upstream scores it).

    /usr/bin/python3 tools/train/evaluate.py --model assets/models/mdmp-cmu22-small.safetensors \\
        --data /tmp/mdmp-train/cmu22-features.npz --reps 3 --engine build/app/mdmp --json /tmp/mdmp-train/eval.json
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

# Debian's torch runs elementwise ops on an OpenMP pool and GEMMs on OpenBLAS's: busy-waiting
# OpenMP workers steal the cores from the GEMMs (3-4x slower on 2 cores). Must be set before torch.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
import torch  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.join(HERE, "..", "..")
sys.path[:0] = [os.path.join(HERE, ".."), os.path.join(HERE, "..", "reference"), os.path.join(HERE, "..", "text")]
import diffusion_ref  # noqa: E402
import glove_reference  # noqa: E402
import humanml_ref  # noqa: E402
import mdmp_ref  # noqa: E402

HORIZONS = [0.5 * k for k in range(1, 12)]


def accumulate(acc, hs, mm):
    for h, m in zip(hs, mm):
        acc.setdefault(float(h), []).append(float(m))


def root_relative(xyz):
    """Root-relative positions: every joint minus the pelvis (joint 0) of its frame."""
    return xyz - xyz[..., :1, :]


def yaw_aligned(pred, gt):
    """Root-relative pred [..., N, J, 3] turned about the vertical (y) axis, frame by frame, to fit the
    root-relative gt [N, J, 3] in least squares: the angle maximising sum_j gt_j . R(angle) pred_j."""
    p, g = root_relative(np.asarray(pred, np.float64)), root_relative(np.asarray(gt, np.float64))
    a = (g[..., 0] * p[..., 0] + g[..., 2] * p[..., 2]).sum(-1)
    b = (g[..., 0] * p[..., 2] - g[..., 2] * p[..., 0]).sum(-1)
    return p @ np.swapaxes(humanml_ref.roty(np.arctan2(b, a)), -1, -2)  # every joint j: R p_j


def paired_difference(a, b, seed=0, resamples=2000):
    """Per horizon: the mean over clips of a - b (mm; the same clips and seeds in both) and its 95 %
    bootstrap interval over clips, as [mean, low, high]."""
    rng = np.random.default_rng(seed)
    out = {}
    for h in sorted(set(a) & set(b)):
        d = np.asarray(a[h]) - np.asarray(b[h])
        means = d[rng.integers(0, len(d), (resamples, len(d)))].mean(1)
        out["%.1f" % h] = [float(d.mean()), float(np.percentile(means, 2.5)), float(np.percentile(means, 97.5))]
    return out


def summary(acc):
    return {("%.1f" % h): (float(np.mean(v)), len(v)) for h, v in sorted(acc.items())}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", required=True)
    ap.add_argument("--data", required=True)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--limit", type=int, default=0)
    ap.add_argument("--seed", type=int, default=10)
    ap.add_argument("--json", default="")
    ap.add_argument("--engine", default="", help="path of the mdmp binary: predict with it instead of the PyTorch reference")
    ap.add_argument("--reconstructed-prefix", action="store_true", help="score the model's own prefix frames (upstream); default: observed")
    ap.add_argument("--split", choices=("test", "val"), default="test", help="which split's clips (choose settings on val, report on test)")
    ap.add_argument("--guidance", type=float, default=-1.0, help="guidance of the text pass (default: the model's)")
    ap.add_argument("--every", type=int, default=1, help="use every k-th test clip")
    ap.add_argument("--window", choices=("first", "random"), default="first",
                    help="which window of a clip: its first, or one at a random start (upstream's crop)")
    ap.add_argument("--prefix-fade", type=int, default=-1, help="--engine: mdmp predict's --prefix-fade (default: mdmp's)")
    ap.add_argument("--skip-ablation", action="store_true", help="motion + text only (half the time; no motion-only column)")
    a = ap.parse_args(argv)
    tmp = tempfile.mkdtemp(prefix="mdmp-eval-")
    torch.set_num_threads(os.cpu_count())
    model, cfg, norm = mdmp_ref.load_model(a.model)
    mean, std = norm["mean"], norm["std"]
    N, P, F = cfg["n_frames"], cfg["prefix_frames"], cfg["n_feats"]
    diff = diffusion_ref.Diffusion(cfg)
    enc = glove_reference.read_vocab(os.path.join(ROOT, "assets", "text", "glove-100d.vocab"))
    d = dict(np.load(a.data))  # an NpzFile would re-read (and decompress) an array at every access
    off = d["offsets"]
    clips = [k for k in range(len(off) - 1) if d["split"][k] == a.split and off[k + 1] - off[k] >= P + 10]
    clips = clips[::a.every]
    if a.limit:
        clips = clips[:a.limit]
    rng = np.random.default_rng(a.seed)
    crop = np.random.default_rng(a.seed + 1)  # its own stream: the windows do not depend on --engine or --reps
    # model_*: mean over repetitions (upstream's MPJPE); model_text_mean_pose: the MPJPE of the mean pose
    # over repetitions; model_text_best: per horizon the best repetition (an oracle, for reference).
    res = {"zero_velocity": {}, "constant_velocity": {}, "model_text": {}, "model_motion_only": {}, "model_text_mean_pose": {}, "model_text_best": {},
           "zero_velocity_local": {}, "constant_velocity_local": {}, "model_text_local": {},
           "zero_velocity_aligned": {}, "constant_velocity_aligned": {}, "model_text_aligned": {}}

    def score(key, pred, gt, local=False):
        """Global MPJPE by horizon into res[key]; with local also the root-relative one into res[key_local]
        and the facing-aligned one into res[key_aligned]."""
        accumulate(res[key], *humanml_ref.mpjpe_by_horizon(pred, gt, P, 20, HORIZONS))
        if local:
            accumulate(res[key + "_local"], *humanml_ref.mpjpe_by_horizon(root_relative(pred), root_relative(gt), P, 20, HORIZONS))
            G = min(len(gt), pred.shape[1])
            accumulate(res[key + "_aligned"], *humanml_ref.mpjpe_by_horizon(yaw_aligned(pred[:, :G], gt[:G]), root_relative(gt), P, 20, HORIZONS))

    steps_pred, steps_gt = [], []
    t0 = time.time()
    for n, k in enumerate(clips):
        n_k = off[k + 1] - off[k]
        s = int(crop.integers(0, n_k - N + 1)) if a.window == "random" and n_k > N else 0
        feats = d["features"][off[k] + s:off[k + 1]][:N]
        G = len(feats)
        gt = humanml_ref.recover_from_ric_np(feats)                        # [G, 22, 3]
        last, prev = gt[P - 1], gt[P - 2]
        steps = np.arange(1, N - P + 1)[:, None, None]
        zero = np.concatenate([gt[:P], np.repeat(last[None], N - P, 0)])[None]
        const = np.concatenate([gt[:P], last[None] + steps * (last - prev)[None]])[None]
        score("zero_velocity", zero, gt, local=True)
        score("constant_velocity", const, gt, local=True)
        motion = np.zeros((N, F), np.float32)
        motion[:G] = (feats - mean) / std
        text = glove_reference.encode(str(d["text"][k]), *enc)[0].astype(np.float32)
        passes = (("model_text", text, cfg["guidance"] if a.guidance < 0 else a.guidance), ("model_motion_only", None, 1.0))
        for key, te, g in passes[:1] if a.skip_ablation else passes:
            if a.engine:
                np.save(os.path.join(tmp, "in.npy"), feats.astype(np.float32))
                cmd = [a.engine, "predict", os.path.join(tmp, "in.npy"), "--model", a.model, "--reps", str(a.reps), "--seed", str(a.seed + n),
                       "--guidance", str(g), "--no-denoising", "--quiet", "--out", os.path.join(tmp, "r.npz")]
                if te is not None:
                    cmd += ["--text", str(d["text"][k])]
                if a.reconstructed_prefix:
                    cmd += ["--reconstructed-prefix"]
                elif a.prefix_fade >= 0:
                    cmd += ["--prefix-fade", str(a.prefix_fade)]
                subprocess.run(cmd, check=True, capture_output=True)
                xyz = np.load(os.path.join(tmp, "r.npz"))["pred_xyz"]
            else:
                noise = rng.standard_normal((cfg["diffusion_steps"] + 1, a.reps, N, F)).astype(np.float32)
                out = diff.sample_loop(model, np.repeat(motion[None], a.reps, 0), te, g, noise)
                pred = out["final"] * std + mean
                if not a.reconstructed_prefix:
                    pred[:, :P] = feats[:P]
                xyz = np.stack([humanml_ref.recover_from_ric_np(p) for p in pred])
            score(key, xyz, gt, local=key == "model_text")
            if key == "model_text" and G > P:
                # The boundary: the mean joint step from the last observed frame to the first predicted one.
                steps_pred.append(float(np.linalg.norm(xyz[:, P] - xyz[:, P - 1], axis=-1).mean()))
                steps_gt.append(float(np.linalg.norm(gt[P] - gt[P - 1], axis=-1).mean()))
            if key == "model_text":
                score("model_text_mean_pose", xyz.mean(0)[None], gt)
                per_rep = [humanml_ref.mpjpe_by_horizon(x[None], gt, P, 20, HORIZONS) for x in xyz]
                accumulate(res["model_text_best"], per_rep[0][0], np.min([m for _, m in per_rep], axis=0))
        if (n + 1) % 10 == 0:
            print("%d/%d clips, %.0f s" % (n + 1, len(clips), time.time() - t0), flush=True)
    table = {k: summary(v) for k, v in res.items() if v}
    short = {"zero_velocity": "zero-vel", "constant_velocity": "const-vel", "model_text": "text", "model_motion_only": "no-text",
             "model_text_mean_pose": "mean-pose", "model_text_best": "best-of-R",
             "zero_velocity_local": "zero/local", "constant_velocity_local": "const/local", "model_text_local": "text/local",
             "zero_velocity_aligned": "zero/align", "constant_velocity_aligned": "const/align", "model_text_aligned": "text/align"}
    print("horizon  " + "  ".join("%9s" % short[k] for k in table) + "   clips")
    for h in sorted({h for v in table.values() for h in v}, key=float):
        print("%5s s  " % h + "  ".join("%9.1f" % table[k].get(h, (float("nan"), 0))[0] for k in table) + "   %5d" % table["zero_velocity"][h][1])
    boundary = {"pred_mm": 1000 * float(np.mean(steps_pred)), "gt_mm": 1000 * float(np.mean(steps_gt)),
                "ratio": float(np.mean(steps_pred) / np.mean(steps_gt))} if steps_gt else {}
    if boundary:
        print("boundary step (frame %d to %d, mean over joints, windows and repetitions): predicted %.1f mm, ground truth %.1f mm, ratio %.2f"
              % (P - 1, P, boundary["pred_mm"], boundary["gt_mm"], boundary["ratio"]))
    # Is the text's effect more than which clips were drawn? Paired by clip: the same window and noise seed.
    text_effect = paired_difference(res["model_text"], res["model_motion_only"]) if res["model_motion_only"] else {}
    if text_effect:
        print("text - no text (mm, mean over clips, 95 % bootstrap interval): " +
              ", ".join("%s s %+.1f [%+.1f, %+.1f]" % (h, *v) for h, v in text_effect.items()))
    # The model-selection criterion of docs/training.md: each future's error relative to holding the last pose, mean over the horizons.
    ratios = [table["model_text"][h][0] / table["zero_velocity"][h][0] for h in table["model_text"] if table["zero_velocity"][h][0] > 0]
    criterion = float(np.mean(ratios)) if ratios else float("nan")
    print("each future / zero velocity, mean over %d horizons: %.3f" % (len(ratios), criterion))
    if a.json:
        with open(a.json + ".tmp", "w") as f:  # renamed when complete
            json.dump({"model": a.model, "split": a.split, "guidance": cfg["guidance"] if a.guidance < 0 else a.guidance, "boundary_step": boundary,
                       "each_future_over_zero_velocity": criterion,
                       "text_minus_no_text_mm": text_effect, "prefix_fade": a.prefix_fade, "clips": len(clips), "window": a.window, "reps": a.reps, "prefix": "reconstructed" if a.reconstructed_prefix else "observed",
                       "engine": "mdmp" if a.engine else "pytorch", "seconds": round(time.time() - t0), "mpjpe_mm": table}, f, indent=1)
        os.replace(a.json + ".tmp", a.json)


if __name__ == "__main__":
    main()
