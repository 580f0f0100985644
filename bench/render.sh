#!/usr/bin/env bash
# Renderer vs an upstream-style matplotlib renderer on the same 196-frame clip (GT + 10 predictions +
# zones), in one run; prints frames/s and the ratio (docs/rendering.md).
#   bash bench/render.sh [BUILD_DIR] [--quick]      # --quick: matplotlib on 49 frames only
#   MDMP_BENCH_ROUNDS=N bash bench/render.sh         # rounds of the default-quality comparison (default 3)
# Run on an idle machine: llvmpipe, x264 and the PNG worker share the cores.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=$root/build
quick=0
rounds=${MDMP_BENCH_ROUNDS:-3}
for a in "$@"; do
  case $a in
    --quick) quick=1 ;;
    *) build=$a ;;
  esac
done
dir=${MDMP_BENCH_DIR:-${TMPDIR:-/tmp}/mdmp-bench-render}
rm -rf "$dir" && mkdir -p "$dir"
py=/usr/bin/python3
unset DISPLAY WAYLAND_DISPLAY
mpl_frames=196
[ $quick = 1 ] && mpl_frames=49

echo "== clip: 196 frames, GT + 10 predictions, mode-divergence zones"
"$build/render/mdmp_bench_render" --write-results "$dir/clip.npz"

echo "== mdmp_bench_render (in process, after 3 warm-up frames), 1280x720"
for aa in "1 1" "4 0" "1 0"; do
  set -- $aa
  echo "-- MSAA $1, FXAA $2"
  "$build/render/mdmp_bench_render" --msaa "$1" --fxaa "$2" --dir "$dir/inproc" | tail -n 3
done

echo "== startup: mdmp render --still at 160x90 (process start, load, EGL, shader JIT, one PNG), best of 3"
for i in 1 2 3; do
  /usr/bin/time -f "%e" -a -o "$dir/still.txt" "$build/app/mdmp" render "$dir/clip.npz" --still 0 --width 160 --height 90 --out "$dir/still.png" --quiet
done
echo "startup $(sort -n "$dir/still.txt" | head -1) s"

echo "== mdmp render CLI, end to end (process start, load, EGL, shader JIT, all frames written)"
fps_of() { "$py" -c "import sys; print('%.1f' % (196 / float(sys.argv[1])))" "$1"; }
cli_run() { # MSAA (default | N), png | mp4
  local aa=$1 what=$2 out opt=()
  if [ "$what" = png ]; then out=(--out "$dir/png-$aa"); else out=(--video "$dir/clip-$aa.mp4"); fi
  [ "$aa" != default ] && opt=(--msaa "$aa")
  /usr/bin/time -f "%e %U %S" -o "$dir/t" "$build/app/mdmp" render "$dir/clip.npz" "${out[@]}" "${opt[@]}" --quiet
  read -r wall user sys < "$dir/t"
  echo "mdmp render ${opt[*]:---msaa auto} to $what: 196 frames in $wall s = $(fps_of "$wall") frames/s (CPU $user s user + $sys s sys)"
  echo "$aa $what $wall" >> "$dir/cli.txt"
}
for aa in 4 1; do for what in png mp4; do cli_run $aa $what; done; done

echo "== matplotlib baseline ($mpl_frames frames, upstream style: GT + prediction + 6 zone spheres, PNG per frame)"
"$py" "$root/tools/bench/matplotlib_baseline.py" "$dir/clip.npz" --out "$dir/mpl300" --frames $mpl_frames --size 300x300 | tee "$dir/mpl300.txt"
# The quality a user gets ("default": --msaa auto, 1 sample + FXAA on a software renderer) against matplotlib
# at 1280x720, interleaved for $rounds rounds and compared by medians: one slow run of either (a busy
# neighbour on the host) would otherwise move the ratio by half.
for r in $(seq 1 "$rounds"); do
  "$py" "$root/tools/bench/matplotlib_baseline.py" "$dir/clip.npz" --out "$dir/mpl720" --frames $mpl_frames --size 1280x720 | tee -a "$dir/mpl720.txt"
  for what in png mp4; do cli_run default $what; done
done

"$py" - "$dir" <<'PY'
import re, sys
d = sys.argv[1]
import statistics
mpl = {k: statistics.median(float(x) for x in re.findall(r"([\d.]+) frames/s", open(f"{d}/mpl{k}.txt").read())) for k in ("300", "720")}
walls = {}
for line in open(f"{d}/cli.txt"):
    msaa, what, wall = line.split()
    walls.setdefault((msaa, what), []).append(float(wall))
print("== ratio (end-to-end CLI frames/s at 1280x720 over matplotlib frames/s; medians where there are several runs)")
for (msaa, what), w in walls.items():
    fps = 196 / statistics.median(w)
    msaa = f"auto (1 + FXAA), median of {len(w)}" if msaa == "default" else msaa
    print(f"mdmp render 1280x720 MSAA {msaa} -> {what}: {fps:.1f} frames/s = {fps / mpl['720']:.1f}x matplotlib at 1280x720 "
          f"({mpl['720']:.2f} frames/s), {fps / mpl['300']:.1f}x matplotlib at 300x300 ({mpl['300']:.2f} frames/s)")
PY
