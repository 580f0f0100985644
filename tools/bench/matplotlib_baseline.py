#!/usr/bin/env python3
"""Upstream-style matplotlib renderer of an MDMP results file, used as the speed baseline for `mdmp render`.

It mirrors MDMP's plot_3d_motion_with_gt (upstream data_loaders/humanml/utils/plot_script.py): ground truth
(blue palette) and one prediction (orange palette) as 5 kinematic-chain polylines, linewidth 4, both
scaled x1.3 and dropped to the floor; a translucent grey floor quad; 6 presence-zone spheres (joints
0, 10, 11, 12, 20, 21; radius = mean sigma * 10/3; 20x10 parametric surfaces, cyan, alpha 0.1) on the
prediction; caption as the title; limits x [-1.5, 1.5], y [0, 3], z [-1, 2]; view_init(elev=120, azim=-90).
Modern matplotlib needs fig.add_subplot(projection='3d') (Axes3D(fig) renders blank from 3.6) and
ax.cla() instead of assigning ax.lines = [], so each frame is redrawn from scratch, as upstream does.

Frames go to PNG files (Agg); timing covers drawing and writing, after a 3-frame warm-up.

  /usr/bin/python3 tools/bench/matplotlib_baseline.py results.npz --out /tmp/mpl [--frames 196] [--size 300x300]
"""
import argparse
import json
import os
import sys
import textwrap
import time

import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

CHAINS = [[0, 2, 5, 8, 11], [0, 1, 4, 7, 10], [0, 3, 6, 9, 12, 15], [9, 14, 17, 19, 21], [9, 13, 16, 18, 20]]
GT_COLORS = ["#4D84AA", "#5B9965", "#61CEB9", "#34C1E2", "#80B79A"]
PRED_COLORS = ["#DD5A37", "#D69E00", "#B75A39", "#FF6D00", "#DDB50E"]
ZONE_JOINTS = [0, 10, 11, 12, 20, 21]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results")
    ap.add_argument("--out", required=True, help="directory for frame_00000.png ...")
    ap.add_argument("--frames", type=int, default=0, help="frames to draw (0: all)")
    ap.add_argument("--size", default="300x300", help="pixels WxH at 100 dpi (upstream: 300x300)")
    ap.add_argument("--rep", type=int, default=0)
    a = ap.parse_args()

    r = np.load(a.results)
    meta = json.loads(r["meta"][()])
    pred = r["pred_xyz"][a.rep].astype(np.float64) * 1.3
    gt = r["gt_xyz"].astype(np.float64) * 1.3 if "gt_xyz" in r.files else pred.copy()
    sigma = r["unc_mode_divergence"] if "unc_mode_divergence" in r.files else np.zeros(pred.shape[:2])
    n = min(pred.shape[0], gt.shape[0])
    if a.frames > 0:
        n = min(n, a.frames)
    floor = min(pred[:n, :, 1].min(), gt[:n, :, 1].min())
    pred[..., 1] -= floor
    gt[..., 1] -= floor
    title = "\n".join(textwrap.wrap(meta.get("text", "") or "(no text)", 20))
    w, h = (int(v) for v in a.size.split("x"))
    os.makedirs(a.out, exist_ok=True)

    fig = plt.figure(figsize=(w / 100, h / 100), dpi=100)
    ax = fig.add_subplot(projection="3d")
    u = np.linspace(0, 2 * np.pi, 20)
    v = np.linspace(0, np.pi, 10)
    su, sv = np.outer(np.cos(u), np.sin(v)), np.outer(np.sin(u), np.sin(v))
    sw = np.outer(np.ones_like(u), np.cos(v))
    mins, maxs = np.minimum(pred[:n].min((0, 1)), gt[:n].min((0, 1))), np.maximum(pred[:n].max((0, 1)), gt[:n].max((0, 1)))

    def draw(f):
        ax.cla()
        ax.set_xlim3d([-1.5, 1.5])
        ax.set_ylim3d([0, 3])
        ax.set_zlim3d([-1, 2])
        ax.grid(False)
        ax.set_axis_off()
        ax.view_init(elev=120, azim=-90)
        fig.suptitle(title, fontsize=10)
        for skel in (gt, pred):
            verts = [[mins[0] - skel[f, 0, 0], 0, mins[2] - skel[f, 0, 2]], [mins[0] - skel[f, 0, 0], 0, maxs[2] - skel[f, 0, 2]],
                     [maxs[0] - skel[f, 0, 0], 0, maxs[2] - skel[f, 0, 2]], [maxs[0] - skel[f, 0, 0], 0, mins[2] - skel[f, 0, 2]]]
            quad = Poly3DCollection([verts])
            quad.set_facecolor((0.5, 0.5, 0.5, 0.5))
            ax.add_collection3d(quad)
        for skel, colors in ((gt, GT_COLORS), (pred, PRED_COLORS)):
            for chain, color in zip(CHAINS, colors):
                ax.plot3D(skel[f, chain, 0], skel[f, chain, 1], skel[f, chain, 2], linewidth=4.0, color=color)
        for j in ZONE_JOINTS:
            rad = float(sigma[f, j]) * 10 / 3
            c = pred[f, j]
            ax.plot_surface(c[0] + rad * su, c[1] + rad * sv, c[2] + rad * sw, color="c", alpha=0.1)
        fig.savefig(os.path.join(a.out, "frame_%05d.png" % f), dpi=100)

    for f in range(min(3, n)):  # warm-up (font cache, first-draw costs)
        draw(f)
    t0 = time.perf_counter()
    c0 = time.process_time()
    for f in range(n):
        draw(f)
    secs = time.perf_counter() - t0
    cpu = time.process_time() - c0
    print("matplotlib %s (%dx%d): %d frames in %.2f s, %.2f frames/s (%.1f ms CPU/frame)" % (
        matplotlib.__version__, w, h, n, secs, n / secs, 1000 * cpu / n))
    return 0


if __name__ == "__main__":
    sys.exit(main())
