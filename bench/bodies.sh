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
for msaa in 4 2; do
  echo "== MSAA $msaa"
  "$build/render/mdmp_bench_bodies" --frames "$frames" --msaa "$msaa"
done
