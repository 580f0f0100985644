#!/usr/bin/env bash
# The viewer's frame rate and worst frame time at 1280x720 (GT + 10 predictions + zones) under Xvfb +
# llvmpipe, idle and while a prediction of 10 repetitions runs on the engine thread; the time from Predict
# to the first x̂0 on screen; and the prediction's duration against `mdmp predict` of the same job.
#
#   bash bench/viewer.sh [BUILD_DIR] [VARIANT ...]
#
# VARIANT: environment assignments for one more viewer run, e.g. "LP_NUM_THREADS=1" or
# "LP_NUM_THREADS=2 OPENBLAS_CORETYPE=Haswell" (the default run takes the environment as it is).
# Frame logs: the UI script's {"frame_times": PATH} (docs/viewer.md); bench/viewer-report.py sums them up.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
[ $# -gt 0 ] && shift
mdmp=$(readlink -f "$build/app/mdmp")
dir=${MDMP_BENCH_DIR:-${TMPDIR:-/tmp}/mdmp-bench-viewer}
rm -rf "$dir" && mkdir -p "$dir"
bvh=/usr/share/assimp/models/BVH/01_01.bvh
idle_frames=${MDMP_BENCH_IDLE_FRAMES:-300}
export XDG_CONFIG_HOME=$dir/config # fresh settings: the default panel layout

command -v Xvfb >/dev/null || { echo "Xvfb is not installed (Debian package xvfb)" >&2; exit 1; }
[ -f "$bvh" ] || { echo "$bvh is missing (Debian package assimp-testmodels)" >&2; exit 1; }

source "$root/tests/support/xvfb.sh"
xvfb_start 81 89 "$dir/xvfb.log" || { echo "Xvfb did not start on :81..:89 ($(tail -1 "$dir/xvfb.log"))" >&2; exit 1; }
display=$XVFB_DISPLAY

echo "== machine"
grep -m1 '^model name' /proc/cpuinfo | sed 's/^/  /'
grep -m1 '^cpu family' /proc/cpuinfo | sed 's/^/  /'
echo "  cores: $(nproc), load average: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "  OPENBLAS_CORETYPE=${OPENBLAS_CORETYPE:-(unset)} OPENBLAS_L2_SIZE=${OPENBLAS_L2_SIZE:-(unset)} LP_NUM_THREADS=${LP_NUM_THREADS:-(unset)}"

# `mdmp predict` of the job the viewer runs (the built-in model, 10 repetitions, every step kept).
predict_s=()
time_predict() {
  /usr/bin/time -f "%e" -o "$dir/t" "$mdmp" predict "$bvh" --reps 10 --keep-steps --quiet --out "$1" >/dev/null 2>&1
  predict_s+=("$(cat "$dir/t")")
  echo "  mdmp predict --reps 10 --keep-steps: $(cat "$dir/t") s"
}
echo "== the results file and the engine alone"
time_predict "$dir/results.npz"

cat >"$dir/script.json" <<EOF
[{"frame_times": "$dir/LOG"}, "UI", "play", {"wait_frames": $idle_frames},
 {"predict": {"input": "$bvh", "reps": 10}}, "wait_predict", {"wait_frames": 30}, "quit"]
EOF

# One viewer run: the environment assignments in $1 ("" for none); the log in $dir/$2.json; $3 = hide:
# the panels hidden, so the 3D view is the whole 1280x720 window.
view_run() {
  local ui='{"wait_frames": 0}'
  [ "${3:-}" = hide ] && ui='{"toggle": "ui"}'
  sed -e "s|$dir/LOG|$dir/$2.json|" -e "s|\"UI\"|$ui|" "$dir/script.json" >"$dir/$2.script.json"
  # shellcheck disable=SC2086
  env $1 DISPLAY="$display" timeout 600 "$mdmp" view "$dir/results.npz" --ui-script "$dir/$2.script.json" \
    --width 1280 --height 720 --no-vsync >"$dir/$2.log" 2>&1 || { echo "mdmp view exited $? ($(tail -2 "$dir/$2.log"))" >&2; exit 1; }
}

logs=()
echo "== mdmp view, 1280x720, $idle_frames frames playing, then Predict (10 repetitions) while playing"
view_run "" panels
logs+=("panels shown=$dir/panels.json")
view_run "" view hide
logs+=("panels hidden=$dir/view.json")
k=0
for v in "$@"; do
  k=$((k + 1))
  view_run "$v" "variant$k"
  logs+=("$v=$dir/variant$k.json")
done
echo "== the engine alone again"
time_predict "$dir/results-2.npz"

args=()
for s in "${predict_s[@]}"; do args+=(--predict-s "$s"); done
/usr/bin/python3 "$root/bench/viewer-report.py" "${logs[@]}" "${args[@]}"
