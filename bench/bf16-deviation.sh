#!/usr/bin/env bash
# bf16 against fp32 GEMMs (both on oneDNN, same seed and noise): max and mean |Δ| of x̂0 after 50 steps
# (the final prediction, model features) on the demo clip, and MPJPE on test-split windows of the
# cmu22 corpus (skipped without /work/shared/data/cmu22, or with N_WINDOWS 0). For scale, the same
# differences between the two fp32 backends (OpenBLAS against oneDNN) on the demo clip.
#   bash bench/bf16-deviation.sh [BUILD_DIR] [N_WINDOWS]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
mdmp=${1:-$root/build}/app/mdmp
n=${2:-6}
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
py=/usr/bin/python3
demo=/usr/share/assimp/models/BVH/01_01.bvh
for p in fp32 bf16 openblas; do
  g="--gemm onednn --precision $p"
  [ $p = openblas ] && g="--gemm openblas --precision fp32"
  "$mdmp" predict "$demo" --start 0.05 --uniform-skeleton --text "playground - forward jumps, turn around" --reps 10 --seed 10 --quiet \
    $g --out "$dir/demo-$p.npz" > /dev/null 2>&1
done
corpus=$root/../shared/data/cmu22
[ -d "$corpus" ] || corpus=/work/shared/data/cmu22
if [ -f "$corpus/cmu22.npz" ] && [ "$n" -gt 0 ]; then
  "$py" - "$corpus" "$dir" "$n" <<'PY'
import json, sys, numpy as np
corpus, d, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
z = np.load(corpus + "/cmu22.npz")
idx = json.load(open(corpus + "/index.json"))
off, pos = z["clip_offsets"], z["positions_mm"]
k = 0
for c, meta in enumerate(idx):
    if meta["split"] != "test" or off[c + 1] - off[c] < 196: continue
    np.save("%s/win%d.npy" % (d, k), pos[off[c]:off[c] + 196].astype(np.float32) / 1000)
    k += 1
    if k == n: break
print(k)
PY
  for w in "$dir"/win*.npy; do
    for p in fp32 bf16; do
      "$mdmp" predict "$w" --uniform-skeleton --reps 10 --seed 10 --quiet --gemm onednn --precision $p --out "${w%.npy}-$p.npz" > /dev/null 2>&1
    done
  done
fi
"$py" - "$dir" <<'PY'
import glob, sys, numpy as np
d = sys.argv[1]
a = np.load(d + "/demo-fp32.npz")
P = int(a["prefix_frames"]) if "prefix_frames" in a else 0
for other, label in (("bf16", "oneDNN bf16 vs oneDNN fp32"), ("openblas", "OpenBLAS fp32 vs oneDNN fp32 (scale)")):
    b = np.load(d + "/demo-%s.npz" % other)
    dd = np.abs(a["pred_features"] - b["pred_features"])[:, P:]
    dx = 1000 * np.abs(a["pred_xyz"] - b["pred_xyz"])[:, P:]
    print("demo clip, %s: x̂0 after 50 steps (features, predicted frames) max |Δ| %.4g, mean |Δ| %.4g (feature std %.3g); "
          "positions max |Δ| %.1f mm, mean %.2f mm; mean MPJPE %.1f vs %.1f mm"
          % (label, dd.max(), dd.mean(), a["pred_features"][:, P:].std(), dx.max(), dx.mean(), b["mpjpe_mm"].mean(), a["mpjpe_mm"].mean()))
rows = []
for f in sorted(glob.glob(d + "/win*-fp32.npz")):
    ra, rb = np.load(f), np.load(f.replace("-fp32", "-bf16"))
    rows.append((ra["mpjpe_mm"].mean(), rb["mpjpe_mm"].mean()))
if rows:
    r = np.array(rows)
    print("test-split windows (%d, 196 frames, 10 reps): mean MPJPE over horizons fp32 %.1f mm, bf16 %.1f mm; per window |Δ| max %.2f mm, mean %.2f mm"
          % (len(r), r[:, 0].mean(), r[:, 1].mean(), np.abs(r[:, 0] - r[:, 1]).max(), np.abs(r[:, 0] - r[:, 1]).mean()))
PY
