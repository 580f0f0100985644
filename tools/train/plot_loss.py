#!/usr/bin/env python3
"""Plots a training log (train.py --log) as a PNG: training MSE and variational term (moving average
over 50 steps) and the validation MSE; where the log has it (train.py since --pos-weight), the
validation error of the future's global joint positions on a second axis. A resumed run appends to
the log; the last row of a step wins.
Several logs are stages of one model (a run, then fine-tuning with --init): they are drawn one after
the other, steps and time counted on, with a line where each new stage starts. A log whose first
step follows the previous log's last is a resumed run's (train.py --resume with a new --log) and
continues it as it is; --mark STEP=LABEL draws a labelled line where, for example, its losses changed.

    /usr/bin/python3 tools/train/plot_loss.py /tmp/mdmp-train/loss.csv [stage2.csv ...] -o docs/images/training-loss.png
"""
import argparse
import csv
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def read_log(path):
    rows = {}
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            rows[int(r["step"])] = r
    steps = sorted(rows)
    col = lambda k: np.array([float(rows[s][k]) if rows[s].get(k) else np.nan for s in steps])  # noqa: E731
    return np.array(steps), col("seconds"), col("mse"), col("vb"), col("val_mse"), col("val_position_m2")


def smooth(x, n=50):
    k = np.ones(n) / n
    return np.convolve(np.pad(x, (n - 1, 0), mode="edge"), k, mode="valid")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("log", nargs="+")
    ap.add_argument("-o", "--out", required=True)
    ap.add_argument("--mark", action="append", default=[], metavar="STEP=LABEL", help="a labelled vertical line after STEP")
    ap.add_argument("--title", default="", help="default: the model's steps and minutes")
    a = ap.parse_args(argv)
    marks = []
    for m in a.mark:
        step, sep, label = m.partition("=")
        if not sep or not step.strip().isdigit() or not label:
            ap.error("--mark %r: expected STEP=LABEL" % m)
        marks.append((int(step), label))
    parts, starts, s0, t0 = [], [], 0, 0.0
    for path in a.log:
        st, se, ms, v, vl, vp = read_log(path)
        if parts and st[0] > parts[-1][0][-1]:
            # a resumed run's log (train.py --resume --log NEW): its steps and seconds already count on
            parts.append((st, se, ms, v, vl, vp))
        else:
            parts.append((st + s0, se + t0, ms, v, vl, vp))
            starts.append(s0)
        s0, t0 = parts[-1][0][-1], parts[-1][1][-1]
    step, sec, mse, vb, val, vpos = (np.concatenate(c) for c in zip(*parts))
    fig, ax = plt.subplots(figsize=(7, 3.6), dpi=110)
    for i, s in enumerate(starts[1:]):
        ax.axvline(s, color="#888888", lw=0.8, ls="--", label="fine-tuning starts" if i == 0 else None)
    for i, (s, label) in enumerate(marks):
        ax.axvline(s, color=("#9467bd", "#8c564b", "#e377c2")[i % 3], lw=0.9, ls=":", label=label)
    ax.plot(step, smooth(mse), label="train MSE (x0, normalised)", color="#1f77b4")
    ax.plot(step, smooth(vb) * 0.05, label="train 0.05 · variational term (bits)", color="#aaaaaa", lw=0.8)
    ok = ~np.isnan(val)
    ax.plot(step[ok], val[ok], "o-", label="validation MSE", color="#e8772e", ms=3)
    ax.set_yscale("log")
    ax.set_xlabel("step (batch 32)")
    ax.set_title(a.title or "mdmp-cmu22-small: %d steps, %.0f min on 2 CPU cores" % (step[-1], sec[-1] / 60), fontsize=10)
    ax.grid(alpha=0.3, which="both")
    handles, labels = ax.get_legend_handles_labels()
    okp = ~np.isnan(vpos)
    if okp.any():
        ax2 = ax.twinx()
        ax2.plot(step[okp], vpos[okp], "s-", label="validation position error (m², right)", color="#2ca02c", ms=3)
        ax2.set_ylabel("future's global joints, m²", fontsize=8)
        ax2.set_ylim(bottom=0)
        h2, l2 = ax2.get_legend_handles_labels()
        handles, labels = handles + h2, labels + l2
    ax.legend(handles, labels, fontsize=8)
    fig.tight_layout()
    tmp = a.out + ".partial.png"  # written whole, then renamed
    fig.savefig(tmp)
    os.replace(tmp, a.out)
    print("wrote %s: %d steps, final validation MSE %.4f" % (a.out, step[-1], val[ok][-1]))


if __name__ == "__main__":
    main()
