#!/usr/bin/env python3
"""Turns the CMU 22-joint corpus into HumanML3D features for training (the project's feature
extraction, tools/reference/humanml_ref.py, which the C++ engine matches), with Mean/Std of the
train split (HumanML3D's cal_mean_variance: the std of each feature group replaced by its mean).

    /usr/bin/python3 tools/train/prepare_cmu22.py --corpus ../shared/data/cmu22 -o /tmp/mdmp-train/cmu22-features.npz

With --mirror every train clip is added a second time mirrored left/right (x negated, left and right
joints swapped, "left" and "right" swapped in its text; id + "_M"), as HumanML3D mirrors its clips.
Mean/Std then cover both, as HumanML3D's do. With --speeds 0.8,1.25 every train clip (and its
mirror image) is added once more per factor, played that much faster (the joints resampled in time,
linearly; id + "_S0.8"), its text unchanged; Mean/Std cover these too.

Output (np.savez): features float32 [sum(T_k - 1), 263], offsets int64 [n + 1], split, text, id
(unicode [n]), mean, std float32 [263].
"""
import argparse
import json
import os
import re
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [os.path.join(HERE, ".."), os.path.join(HERE, "..", "reference")]
import humanml_ref  # noqa: E402

# Left/right joint pairs of the 22 SMPL joints (humanml_ref.JOINT_NAMES).
MIRROR_PAIRS = [(1, 2), (4, 5), (7, 8), (10, 11), (13, 14), (16, 17), (18, 19), (20, 21)]
GROUPS = [(0, 1), (1, 3), (3, 4), (4, 67), (67, 193), (193, 259), (259, 263)]


def group_std(std):
    std = std.copy()
    for a, b in GROUPS:
        std[a:b] = std[a:b].mean()
    return std


def mirrored(clip):
    """The clip seen in a mirror: x negated, left and right joints swapped. [T, 22, 3]."""
    m = clip.copy()
    m[..., 0] *= -1
    for l, r in MIRROR_PAIRS:
        m[:, [l, r]] = m[:, [r, l]]
    return m


def resampled(clip, speed):
    """The clip played `speed` times as fast at the same frame rate: frame i shows the original at
    time i * speed, the joints interpolated linearly. [T, 22, 3] -> [1 + floor((T - 1) / speed), 22, 3]."""
    if not speed > 0:
        raise ValueError("speed must be > 0, got %r" % speed)
    t = np.arange(int(np.floor((len(clip) - 1) / speed + 1e-9)) + 1) * speed
    i = np.minimum(np.floor(t).astype(np.int64), len(clip) - 1)
    j = np.minimum(i + 1, len(clip) - 1)
    w = (t - i).astype(clip.dtype)[:, None, None]
    return clip[i] * (1 - w) + clip[j] * w


def mirrored_text(text):
    swap = {"left": "right", "right": "left", "Left": "Right", "Right": "Left", "LEFT": "RIGHT", "RIGHT": "LEFT"}
    return re.sub(r"left|right|Left|Right|LEFT|RIGHT", lambda w: swap[w.group(0)], text)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--corpus", default=os.path.join(HERE, "..", "..", "..", "shared", "data", "cmu22"))
    ap.add_argument("-o", "--out", required=True)
    ap.add_argument("--mirror", action="store_true", help="add every train clip mirrored left/right")
    ap.add_argument("--speeds", default="", help="comma-separated speed factors: add every train clip played that much faster")
    ap.add_argument("--limit", type=int, default=0, help="first N clips only (smoke tests)")
    a = ap.parse_args(argv)
    try:
        d = np.load(os.path.join(a.corpus, "cmu22.npz"))
        with open(os.path.join(a.corpus, "index.json"), encoding="utf-8") as f:
            index = json.load(f)
    except OSError as e:
        sys.exit("prepare_cmu22: error: %s" % e)
    pos, off = d["positions_mm"], d["clip_offsets"]
    try:
        speeds = [float(v) for v in a.speeds.split(",") if v.strip()]
    except ValueError:
        sys.exit("prepare_cmu22: error: --speeds: not a comma-separated list of numbers: %r" % a.speeds)
    if any(not (0.25 <= v <= 4) for v in speeds):
        sys.exit("prepare_cmu22: error: --speeds: every factor must be in [0.25, 4], got %r" % a.speeds)
    feats, offsets, split, text, ids = [], [0], [], [], []
    t0 = time.time()
    n = len(index) if not a.limit else min(a.limit, len(index))
    for k in range(n):
        clip = pos[off[k]:off[k + 1]].astype(np.float32) / 1000.0
        variants = [(clip, index[k]["text"], index[k]["id"])]
        if index[k]["split"] == "train":
            if a.mirror:
                variants.append((mirrored(clip), mirrored_text(index[k]["text"]), index[k]["id"] + "_M"))
            unscaled = list(variants)
            copies = [(resampled(c, v), tx, i + "_S%g" % v) for v in speeds for c, tx, i in unscaled]
            variants += [cp for cp in copies if len(cp[0]) >= 2]  # a copy of a 2-frame clip played faster has 1
        for c, tx, i in variants:
            f = humanml_ref.features_from_positions(c).astype(np.float32)
            feats.append(f)
            offsets.append(offsets[-1] + len(f))
            split.append(index[k]["split"])
            text.append(tx)
            ids.append(i)
    features = np.concatenate(feats)
    train = np.concatenate([f for f, s in zip(feats, split) if s == "train"] or [features])
    mean = train.mean(axis=0).astype(np.float32)
    std = group_std(train.std(axis=0)).astype(np.float32)
    std[std < 1e-6] = 1.0
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    tmp = a.out + ".tmp.npz"
    np.savez(tmp, features=features, offsets=np.asarray(offsets, np.int64), split=np.asarray(split), text=np.asarray(text),
             id=np.asarray(ids), mean=mean, std=std)
    os.replace(tmp, a.out)
    print("%s: %d clips, %d feature frames, %.0f s" % (a.out, len(ids), len(features), time.time() - t0))


if __name__ == "__main__":
    main()
