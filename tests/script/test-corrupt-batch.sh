#!/usr/bin/env bash
# A corrupt batch: `mdmp render SCRIPT.json` over 200 results files of which 10 (5 %) are damaged
# (truncated, NaN, a wrong shape, random bytes, empty) renders every good item, reports each bad one in
# one line naming its file, and exits 3 (partial). Small images so it stays well under a minute.
#   bash tests/script/test-corrupt-batch.sh MDMP
set -euo pipefail
mdmp=$1
bvh=/usr/share/assimp/models/BVH/01_01.bvh
if [ ! -f "$bvh" ]; then echo "SKIP: $bvh is missing (Debian's assimp-testmodels)"; exit 77; fi
if ! /usr/bin/python3 -c 'import numpy' 2> /dev/null; then echo "SKIP: numpy is missing (python3-numpy)"; exit 77; fi
if [ -n "${ASAN_OPTIONS:-}" ]; then echo "SKIP: 200 renders under the sanitizers take minutes; the Release pass runs this"; exit 77; fi
unset DISPLAY
t=$(mktemp -d /tmp/mdmp-batch-XXXXXX)
trap 'rm -rf "$t"' EXIT
export MDMP_CACHE=$t/cache
fail() { echo "FAIL: $*"; exit 1; }

"$mdmp" predict "$bvh" --start 0.05 --uniform-skeleton --reps 2 --quiet --out "$t/good.npz" > /dev/null 2>&1
mkdir -p "$t/items"
# 190 good inputs and 10 damaged ones, at indices spread over the batch.
/usr/bin/python3 - "$t/good.npz" "$t/items" <<'PY'
import os, sys
import numpy as np
good, out = sys.argv[1], sys.argv[2]
raw = open(good, 'rb').read()
a = dict(np.load(good))
bad = {7: 'truncated', 23: 'truncated', 41: 'nan', 66: 'nan', 88: 'shape', 101: 'shape', 130: 'random', 155: 'random', 177: 'empty', 199: 'truncated'}
rng = np.random.default_rng(3)
for i in range(200):
    p = os.path.join(out, 'clip%03d.npz' % i)
    kind = bad.get(i)
    if kind is None:
        open(p, 'wb').write(raw)
    elif kind == 'truncated':
        open(p, 'wb').write(raw[:len(raw) * (i % 5 + 1) // 7])
    elif kind == 'nan':
        b = dict(a)
        b['pred_xyz'] = b['pred_xyz'].copy()
        b['pred_xyz'][0, i % b['pred_xyz'].shape[1], 3, 1] = np.nan
        np.savez(p, **b)
    elif kind == 'shape':
        b = dict(a)
        b['pred_xyz'] = b['pred_xyz'][:, :, :21, :]
        np.savez(p, **b)
    elif kind == 'random':
        open(p, 'wb').write(rng.integers(0, 256, 3000, dtype=np.uint8).tobytes())
    else:
        open(p, 'wb').write(b'')
open(os.path.join(out, '..', 'bad.txt'), 'w').write('\n'.join('clip%03d' % i for i in sorted(bad)) + '\n')
PY
cat > "$t/batch.json" <<JSON
{"batch": {"inputs": ["items/*.npz"]}, "size": [96, 54],
 "inputs": {"r": {"results": "{input}"}}, "panels": [{"tracks": ["reps"]}],
 "timeline": [{"play": {"to": 2}}],
 "outputs": [{"strip": "out/{name}.png", "keyframes": 2}]}
JSON
start=$(date +%s)
set +e
"$mdmp" render "$t/batch.json" --out-dir "$t" --quiet > "$t/out.txt" 2> "$t/err.txt"; rc=$?
set -e
secs=$(($(date +%s) - start))
[ "$rc" = 3 ] || fail "the batch exited $rc, expected 3 (partial): $(tail -3 "$t/err.txt")"
[ "$(grep -c 'failed: ' "$t/err.txt")" = 10 ] || fail "expected 10 failed items, got: $(cat "$t/err.txt")"
while read -r name; do
  line=$(grep "($name) failed: " "$t/err.txt") || fail "$name is not reported"
  echo "$line" | grep -q "$name.npz" || fail "the report of $name does not name its file: $line"
  [ ! -e "$t/out/$name.png" ] || fail "$name has an output"
done < "$t/bad.txt"
[ "$(ls "$t/out" | wc -l)" = 190 ] || fail "expected 190 outputs, got $(ls "$t/out" | wc -l)"
[ "$(grep -c . "$t/err.txt")" = 10 ] || fail "more than the 10 reports on stderr: $(grep -v 'failed: ' "$t/err.txt" | head -3)"
echo "200 items, 10 damaged: 190 rendered, 10 reported, exit 3 ($secs s)"
sed 's/^/  /' "$t/err.txt"
