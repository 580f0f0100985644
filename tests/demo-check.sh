#!/usr/bin/env bash
# Runs scripts/demo.sh --quick with the built mdmp and checks what it wrote: the results (3 reps,
# built-in model, text kept, ground truth after the prefix), every PNG frame, the MP4 container, the
# strip and the still.
set -euo pipefail
root=$1 mdmp=$2 out=$3
# Under AddressSanitizer: Mesa's dlopened driver keeps a few allocations to exit, reported as leaks
# without symbols; the renderer's own code is leak-checked in process (tests/render).
export ASAN_OPTIONS="${ASAN_OPTIONS:-}:detect_leaks=0"
bvh=/usr/share/assimp/models/BVH/01_01.bvh
if [ ! -f "$bvh" ]; then echo "SKIP: $bvh missing (Debian's assimp-testmodels)"; exit 77; fi
rm -rf "$out"
bash "$root/scripts/demo.sh" --quick --no-install --mdmp "$mdmp" --out "$out" > "$out.log" 2>&1 || { cat "$out.log"; exit 1; }
cat "$out.log"
fail() { echo "FAIL: $*"; exit 1; }
info=$("$mdmp" info "$out/results.npz")
echo "$info"
grep -q "model        mdmp-cmu22-small  builtin" <<< "$info" || fail "results not made by the built-in model"
grep -q "3 repetitions x 196 frames" <<< "$info" || fail "expected 3 repetitions of 196 frames"
grep -q 'text         "playground - forward jumps, turn around"' <<< "$info" || fail "the text is not stored"
grep -q "ground truth 196 frames" <<< "$info" || fail "no ground truth"
grep -q "uncertainty  mode_divergence denoising predicted_variance" <<< "$info" || fail "uncertainty arrays missing"
n=$(ls "$out/frames" | grep -c '^frame_[0-9]*\.png$')
[ "$n" = 196 ] || fail "$n PNG frames, expected 196"
for f in "$out/strip.png" "$out/frame-100.png" "$out/frames/frame_00000.png"; do
  [ "$(head -c 8 "$f" | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ] || fail "$f is not a PNG"
done
grep -q "demo ready" "$out.log" || fail "no summary printed"
# The renderer's own tests decode MP4s back; here the container must be whole: ftyp first, moov present.
[ "$(head -c 8 "$out/demo.mp4" | tail -c 4)" = ftyp ] || fail "demo.mp4 does not start with an ftyp box"
grep -aq moov "$out/demo.mp4" || fail "demo.mp4 has no moov box (unfinished file)"
echo "demo outputs OK"
