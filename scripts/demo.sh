#!/usr/bin/env bash
# The demo: installs what is missing, builds mdmp, predicts 10 futures of the CMU clip 01_01 (Debian's
# assimp-testmodels) with the built-in model, and renders them headlessly into out/demo/:
# a comparison video, PNG frames and a stop-motion strip.
#
#   bash scripts/demo.sh [--out DIR] [--quick] [--no-install] [--mdmp PATH] [--input FILE.bvh]
#
# --quick: 3 repetitions, 640x360, no MSAA (the test suite runs this); --mdmp: use this binary
# instead of building one.
set -euo pipefail
cd "$(dirname "$0")/.."

out=out/demo
quick=0
install=1
mdmp=""
input=/usr/share/assimp/models/BVH/01_01.bvh
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out="$2"; shift 2 ;;
    --quick) quick=1; shift ;;
    --no-install) install=0; shift ;;
    --mdmp) mdmp="$2"; shift 2 ;;
    --input) input="$2"; shift 2 ;;
    -h|--help) sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "demo.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done

if [ "$install" = 1 ]; then bash scripts/install-deps.sh; fi
if [ -z "$mdmp" ]; then
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release > /dev/null
  cmake --build build --target mdmp
  mdmp=build/app/mdmp
fi
if [ ! -f "$input" ]; then
  echo "demo.sh: $input is missing (it comes with Debian's assimp-testmodels: bash scripts/install-deps.sh)" >&2
  exit 1
fi

reps=10 size=(--width 1280 --height 720) msaa=auto still_msaa=4
if [ "$quick" = 1 ]; then reps=3 size=(--width 640 --height 360) msaa=1 still_msaa=1; fi
mkdir -p "$out"
start=$SECONDS

# 01_01 is "playground - forward jumps, turn around". Its first 120-fps frame is a T-pose, skipped by
# starting 0.05 s in; the model sees 2.5 s and predicts the next 7.3 s, against the real continuation.
# --uniform-skeleton puts the actor on the training corpus's skeleton (its proportions, not its motion).
"$mdmp" predict "$input" --start 0.05 --uniform-skeleton --text "playground - forward jumps, turn around" --reps "$reps" --seed 10 --quiet --out "$out/results.npz"
"$mdmp" render "$out/results.npz" --video "$out/demo.mp4" --out "$out/frames" "${size[@]}" --msaa "$msaa" --camera follow --quiet
"$mdmp" render "$out/results.npz" --strip 8 --out "$out/strip.png" --width 1600 --height 500 --msaa "$still_msaa" --camera side --quiet
"$mdmp" render "$out/results.npz" --still 100 --out "$out/frame-100.png" "${size[@]}" --msaa "$still_msaa" --camera follow --quiet

echo
echo "demo ready ($((SECONDS - start)) s after the build):"
echo "  video   $out/demo.mp4"
echo "  frames  $out/frames/ ($(ls "$out/frames" | wc -l) PNGs)"
echo "  strip   $out/strip.png"
echo "  still   $out/frame-100.png"
echo "  results $out/results.npz (mdmp info $out/results.npz)"
