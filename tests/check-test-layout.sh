#!/usr/bin/env bash
# Tests are paired with what they test: tests/engine/FOLDER/test-M.cpp tests engine/FOLDER/M.{h,cpp},
# tests/render/test-M.cpp tests render/M.{h,cpp} (likewise app/, viewer/), and every test file is compiled
# (named in, or globbed by, a CMakeLists.txt under tests/), so none is silently left out.
#   bash tests/check-test-layout.sh ROOT
set -euo pipefail
root=${1:-$(cd "$(dirname "$0")/.." && pwd)}
cd "$root"

# Test files named after a concern rather than one module: what they test is in their first comment.
not_a_module=" tests/engine/diffusion/test-fullsize.cpp tests/engine/prediction/test-shipped-model.cpp tests/app/test-cli.cpp tests/render/test-renderer-target.cpp "

bad=0
while IFS= read -r t; do
  if ! grep -qF "$(basename "$t")" $(find tests -name CMakeLists.txt) && ! grep -qF 'test-*.cpp' "$(dirname "$t")/CMakeLists.txt" 2>/dev/null; then
    echo "$t: not named in a CMakeLists.txt under tests/ (never compiled)"; bad=1
  fi
  case " $not_a_module " in *" $t "*) continue ;; esac
  rel=${t#tests/}
  dir=$(dirname "$rel")
  mod=$(basename "$rel" .cpp); mod=${mod#test-}
  case $dir in
    support) src=tests/support ;;
    *) src=$dir ;;
  esac
  if [ ! -e "$src/$mod.h" ] && [ ! -e "$src/$mod.cpp" ]; then
    echo "$t: no $src/$mod.h or $src/$mod.cpp (tests mirror the source tree: FOLDER/test-MODULE.cpp)"; bad=1
  fi
done < <(find tests -name 'test-*.cpp' | sort)
# No test file outside the mirrored folders.
for t in $(find tests -maxdepth 1 -name 'test-*.cpp'); do echo "$t: belongs in tests/engine/FOLDER/, tests/render/, tests/app/ or tests/viewer/"; bad=1; done

if [ $bad = 0 ]; then echo "test layout: ok"; fi
exit $bad
