#!/usr/bin/env bash
# The include rules of the architecture (docs/architecture.md), checked on the sources:
#   app -> script|viewer -> render -> engine, never back; render/ and engine/ know no window system;
#   inside engine/: core <- formats <- network <- diffusion <- prediction <- evaluation, core <- motion <- prediction,
#   and core <- motion <- body (rigged and procedural bodies, no GL);
#   production code includes nothing from tests/.
#   bash tests/check-layering.sh ROOT
set -euo pipefail
root=${1:-$(cd "$(dirname "$0")/.." && pwd)}
cd "$root"

# Layer rank of a path; an include may only name a layer of lower or equal rank, and equal rank only
# within the same folder.
rank() {
  case $1 in
    engine/core/*) echo 0 ;;
    engine/formats/*|engine/motion/*) echo 1 ;;
    engine/network/*|engine/body/*) echo 2 ;;
    engine/diffusion/*) echo 3 ;;
    engine/prediction/*) echo 4 ;;
    engine/evaluation/*) echo 5 ;;
    render/*) echo 6 ;;
    script/*|viewer/*) echo 7 ;;
    app/*) echo 8 ;;
    tests/*) echo 9 ;;
    *) echo 99 ;;
  esac
}
folder() { dirname "$1"; }

bad=0
while IFS= read -r f; do
  rf=$(rank "$f")
  [ "$rf" = 99 ] && continue
  [ "$rf" = 9 ] && continue
  while IFS= read -r inc; do
    [ -z "$inc" ] && continue
    [ -e "$inc" ] || continue # generated or system header
    ri=$(rank "$inc")
    if [ "$ri" = 9 ]; then
      echo "$f includes $inc: production code must not include test fixtures"; bad=1
    elif [ "$ri" -gt "$rf" ]; then
      echo "$f includes $inc: includes run app -> script|viewer -> render -> engine and, in engine/, core <- formats|motion <- network <- diffusion <- prediction <- evaluation"; bad=1
    elif [ "$ri" = "$rf" ] && [ "$(folder "$inc")" != "$(folder "$f")" ]; then
      echo "$f includes $inc: folders of the same layer must not include each other"; bad=1
    fi
  done < <(sed -n 's/^[[:space:]]*#[[:space:]]*include[[:space:]]*"\([^"]*\)".*/\1/p' "$f")
done < <(git ls-files --cached --others --exclude-standard 'engine/*.h' 'engine/*.cpp' 'render/*.h' 'render/*.cpp' 'viewer/*.h' 'viewer/*.cpp' 'script/*.h' 'script/*.cpp' 'app/*.h' 'app/*.cpp' 2>/dev/null || find engine render script viewer app -name '*.h' -o -name '*.cpp')

# The window system stays out of engine/ and render/ (the caller owns the window).
if grep -rlE '#[[:space:]]*include[[:space:]]*[<"](GLFW/|X11/|imgui)' engine render 2>/dev/null; then
  echo "engine/ or render/ includes a window-system or UI header"; bad=1
fi
# EGL only in the headless context.
for f in $(grep -rlE '#[[:space:]]*include[[:space:]]*<EGL/' engine render app 2>/dev/null); do
  [ "$f" = render/egl-context.cpp ] || { echo "$f includes EGL: only render/egl-context.cpp may"; bad=1; }
done

if [ $bad = 0 ]; then echo "layering: ok"; fi
exit $bad
