#!/usr/bin/env python3
"""Summarises `mdmp view` frame logs (the UI script's {"frame_times": PATH}, viewer/viewer-app.h frame_log).

  bench/viewer-report.py LOG.json [LABEL=LOG.json ...] [--predict-s S ...]

Per log: the framebuffer, the 3D view, then for idle frames and frames while a prediction runs the count,
frames/s (frames over their summed wall time), median, 99th percentile and worst frame time, the frames
slower than 100 ms; then each prediction's Predict-to-first-x̂0 time and duration. --predict-s: the same
job's wall time under `mdmp predict` (seconds, repeatable), for the slowdown the UI causes.
"""
import json
import statistics
import sys


def pct(v, q):
    s = sorted(v)
    return s[min(len(s) - 1, max(0, int(round(q / 100 * (len(s) - 1)))))]


def row(name, v):
    if not v:
        return f"  {name:<11} no frames"
    return (f"  {name:<11} {len(v):5d} frames  {1000 * len(v) / sum(v):6.1f} frames/s  median {statistics.median(v):6.1f} ms"
            f"  p99 {pct(v, 99):6.1f} ms  worst {max(v):6.1f} ms  >100 ms: {sum(1 for x in v if x > 100)}")


def report(label, path, predict_s):
    j = json.load(open(path))
    ms, pred = j["frame_ms"], j["predicting"]
    views = ", ".join(f"{w}x{h} from frame {i}" for i, w, h in j["views"])
    print(f"== {label}: window {j['window'][0]}x{j['window'][1]}, framebuffer {j['framebuffer'][0]}x{j['framebuffer'][1]},"
          f" 3D view {views}, MSAA {j['msaa']} (while predicting {j.get('msaa_predicting', j['msaa'])}), vsync {'on' if j['vsync'] else 'off'}")
    # The first frames after the script started hold shader compilation and the first clip: left out.
    skip = 5
    print(row("idle", [m for i, (m, p) in enumerate(zip(ms, pred)) if not p and i >= skip]))
    print(row("predicting", [m for m, p in zip(ms, pred) if p]))
    for k, p in enumerate(j["predictions"]):
        line = f"  prediction {k + 1}: {p['outcome'] or 'running'}"
        if p["first_x0_ms"] >= 0:
            line += f", Predict to the first x̂0 on screen {p['first_x0_ms']:.0f} ms (frame {p['first_x0_frame'] - p['start_frame']} after Predict)"
        if p["duration_ms"] >= 0:
            line += f", Predict to the results {p['duration_ms'] / 1000:.2f} s"
            if predict_s:
                base = statistics.median(predict_s)
                line += f" = {p['duration_ms'] / 1000 / base:.2f}x `mdmp predict` ({base:.2f} s)"
        print(line)


def main(argv):
    logs, predict_s, i = [], [], 0
    while i < len(argv):
        if argv[i] == "--predict-s":
            predict_s.append(float(argv[i + 1]))
            i += 2
            continue
        label, _, path = argv[i].rpartition("=")
        logs.append((label or path, path))
        i += 1
    if not logs:
        print(__doc__)
        return 2
    for label, path in logs:
        report(label, path, predict_s)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
