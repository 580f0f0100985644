#!/usr/bin/env bash
# Scripted render vs the upstream tooling, in one run: docs/examples/paper-comparison.json (GT | motion +
# text | motion only, 196 frames at 1920x1080 to MP4, its two 10-repetition predictions included), against
# three matplotlib renders of the same predictions (one per panel, 640x1080, upstream style) and their
# side-by-side composition (`ffmpeg hstack`, or numpy into PNGs where no ffmpeg is installed).
#   bash bench/script.sh [BUILD_DIR]
# Run on an idle machine; the CPU and the BLAS variables are printed with the figures.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
dir=${MDMP_BENCH_DIR:-${TMPDIR:-/tmp}/mdmp-bench-script}
rm -rf "$dir" && mkdir -p "$dir"
py=/usr/bin/python3
unset DISPLAY WAYLAND_DISPLAY
echo "== machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), family $(grep -m1 'cpu family' /proc/cpuinfo | cut -d: -f2 | xargs), $(nproc) cores"
echo "== BLAS: OPENBLAS_CORETYPE=${OPENBLAS_CORETYPE:-unset} OPENBLAS_L2_SIZE=${OPENBLAS_L2_SIZE:-unset}; $("$build/app/mdmp" --version)"

echo "== mdmp render docs/examples/paper-comparison.json (predictions not cached)"
/usr/bin/time -f "%e %U %S" -o "$dir/t" "$build/app/mdmp" render "$root/docs/examples/paper-comparison.json" \
  --cache "$dir/cache" --out-dir "$dir/mdmp" > "$dir/mdmp.txt" 2> "$dir/mdmp.err"
read -r wall user sys < "$dir/t"
tail -1 "$dir/mdmp.txt"
echo "mdmp: $wall s wall (CPU $user s user + $sys s sys)"
echo "mdmp $wall" > "$dir/times.txt"

echo "== upstream tooling: 3 matplotlib renders (640x1080, 196 frames) + hstack"
results=("$dir"/cache/*.npz)
[ ${#results[@]} = 2 ] || { echo "expected 2 cached predictions"; exit 1; }
start=$(date +%s.%N)
# Panel 1 the ground truth, panels 2 and 3 the two predictions: each an upstream-style figure.
"$py" "$root/tools/bench/matplotlib_baseline.py" "${results[0]}" --out "$dir/mpl0" --size 640x1080 | tail -1
"$py" "$root/tools/bench/matplotlib_baseline.py" "${results[0]}" --out "$dir/mpl1" --size 640x1080 | tail -1
"$py" "$root/tools/bench/matplotlib_baseline.py" "${results[1]}" --out "$dir/mpl2" --size 640x1080 | tail -1
if command -v ffmpeg > /dev/null; then
  ffmpeg -loglevel error -framerate 20 -i "$dir/mpl0/frame_%05d.png" -framerate 20 -i "$dir/mpl1/frame_%05d.png" -framerate 20 -i "$dir/mpl2/frame_%05d.png" \
    -filter_complex hstack=inputs=3 -c:v libx264 -pix_fmt yuv420p "$dir/upstream.mp4"
  how="ffmpeg hstack to MP4"
else
  "$py" - "$dir" <<'PY'
import glob, os, sys
import numpy as np
import matplotlib.image as im
d = sys.argv[1]
os.makedirs(f"{d}/hstack", exist_ok=True)
for f in sorted(glob.glob(f"{d}/mpl0/frame_*.png")):
    n = os.path.basename(f)
    im.imsave(f"{d}/hstack/{n}", np.hstack([im.imread(f"{d}/mpl{k}/{n}")[..., :3] for k in range(3)]))
PY
  how="numpy hstack to PNGs (no ffmpeg here: the peer's MP4 encoding is not counted)"
fi
end=$(date +%s.%N)
peer=$("$py" -c "print('%.1f' % ($end - $start))")
echo "upstream tooling: $peer s wall ($how; predictions not counted)"
"$py" -c "import sys; m, p = float(sys.argv[1]), float(sys.argv[2]); print(f'== ratio: mdmp {m:.1f} s (predictions included) vs upstream tooling {p:.1f} s (rendering only): {p / m:.1f}x')" "$wall" "$peer"
