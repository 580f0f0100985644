#!/usr/bin/env bash
# `mdmp render` of two builds at their default options, interleaved (A B A B), to PNGs and to an MP4:
# what a user gets from each (docs/benchmarks.md, "Renderer at the default quality").
#   bash bench/render-ab.sh OLD_BUILD NEW_BUILD [ROUNDS]
set -euo pipefail
old=$1 new=$2 rounds=${3:-2}
dir=${MDMP_BENCH_DIR:-${TMPDIR:-/tmp}/mdmp-render-ab}
rm -rf "$dir" && mkdir -p "$dir"
unset DISPLAY WAYLAND_DISPLAY
"$new/render/mdmp_bench_render" --write-results "$dir/clip.npz" > /dev/null
for r in $(seq 1 "$rounds"); do
  for which in old new; do
    b=${!which}
    for what in png mp4; do
      if [ $what = png ]; then out=(--out "$dir/png-$which"); else out=(--video "$dir/v-$which.mp4"); fi
      /usr/bin/time -f "%e %U %S" -o "$dir/t" "$b/app/mdmp" render "$dir/clip.npz" "${out[@]}" --quiet
      read -r wall user sys < "$dir/t"
      echo "round $r $which $what: $wall s wall ($user s user + $sys s sys)"
    done
  done
done
