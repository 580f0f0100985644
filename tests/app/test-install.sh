#!/usr/bin/env bash
# `cmake --install` into a temporary prefix gives a working program: `mdmp --version`, `mdmp info builtin`
# and the viewer's offline fallback run from there, outside the source tree, and the desktop entry and
# icon are in place, and the built-in model's zone calibration is installed and fits it.
#   bash tests/app/test-install.sh BUILD_DIR
set -euo pipefail
build=$1
prefix=$(mktemp -d "${TMPDIR:-/tmp}/mdmp-install.XXXXXX")
trap 'rm -rf "$prefix"' EXIT
cmake --install "$build" --prefix "$prefix" > "$prefix/install.log"
for f in bin/mdmp share/applications/mdmp-studio.desktop share/icons/hicolor/scalable/apps/mdmp-studio.svg share/mdmp-studio/mdmp-cmu22-small.zones.json; do
  [ -e "$prefix/$f" ] || { echo "not installed: $f"; exit 1; }
done
grep -q '^Exec=mdmp view' "$prefix/share/applications/mdmp-studio.desktop" || { echo "desktop entry does not run mdmp view"; exit 1; }
cd "$prefix"  # nothing of the source tree is at hand
unset MDMP_ASSETS  # the built-in vocabulary
# Under AddressSanitizer: Mesa's dlopened driver keeps allocations to exit (as in tests/demo-check.sh).
export ASAN_OPTIONS="${ASAN_OPTIONS:-}:detect_leaks=0"
"$prefix/bin/mdmp" --version | grep -q '^mdmp [0-9]' || { echo "mdmp --version printed no version"; exit 1; }
"$prefix/bin/mdmp" info builtin | grep -q 'mdmp-cmu22-small' || { echo "the installed mdmp has no built-in model"; exit 1; }
if "$prefix/bin/mdmp" help view > /dev/null 2>&1; then
  if [ -e /usr/share/assimp/models/BVH/01_01.bvh ]; then
    env -u DISPLAY -u WAYLAND_DISPLAY "$prefix/bin/mdmp" view --headless --out "$prefix/view" --reps 2 --width 320 --height 180 > "$prefix/view.log" 2>&1 \
      || { echo "mdmp view --headless failed:"; cat "$prefix/view.log"; exit 1; }
    [ -s "$prefix/view/still.png" ] || { echo "mdmp view --headless wrote no still"; cat "$prefix/view.log"; exit 1; }
    "$prefix/bin/mdmp" predict /usr/share/assimp/models/BVH/01_01.bvh --reps 2 --quiet --out "$prefix/p.npz" \
      --calibration "$prefix/share/mdmp-studio/mdmp-cmu22-small.zones.json" > "$prefix/predict.log" 2>&1 \
      || { echo "mdmp predict --calibration (installed) failed:"; cat "$prefix/predict.log"; exit 1; }
    grep -q '90 % zone (calibrated on cmu22:val)' "$prefix/predict.log" || { echo "no calibrated zones printed:"; cat "$prefix/predict.log"; exit 1; }
    if grep -q 'another config' "$prefix/predict.log"; then echo "the installed calibration is for another model"; exit 1; fi
  else
    echo "note: no assimp-testmodels: the installed viewer fallback is not run"
  fi
fi
echo "install: ok ($prefix)"
