#!/usr/bin/env bash
# Skinned bodies against skeletons: 11 bodies (GT + 10 predictions) at 1280x720 headless, in process
# (docs/benchmarks.md, "Body meshes"). Run on an idle machine: llvmpipe shares the cores.
#   bash bench/bodies.sh [BUILD_DIR] [--quick]      # --quick: 60 frames instead of 196
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=$root/build
frames=196
for a in "$@"; do
  case $a in
    --quick) frames=60 ;;
    *) build=$a ;;
  esac
done
unset DISPLAY WAYLAND_DISPLAY
# 1 sample + FXAA: what sequences and videos get on a software renderer; 4: the default on a GPU.
for aa in "1 1" "4 0"; do
  set -- $aa
  echo "== MSAA $1, FXAA $2"
  "$build/render/mdmp_bench_bodies" --frames "$frames" --msaa "$1" --fxaa "$2"
done
