#!/usr/bin/env bash
# `mdmp render SCRIPT.json` end to end: the examples of docs/examples render (at a fifth of their size);
# a render killed with SIGKILL leaves no partial file under a final name and, resumed, ends with the
# same bytes as an uninterrupted one; --shard over 3 shards renders exactly the items of an unsharded
# batch; a bad batch item fails alone; a wrong script writes nothing.
#   bash tests/script/test-render-script.sh MDMP SOURCE_DIR
set -euo pipefail
mdmp=$1 src=$2
bvh=/usr/share/assimp/models/BVH/01_01.bvh
if [ ! -f "$bvh" ]; then echo "SKIP: $bvh is missing (Debian's assimp-testmodels)"; exit 77; fi
unset DISPLAY
# Under AddressSanitizer: Mesa's dlopened driver keeps a few allocations to exit, reported as leaks
# without symbols; the renderer's own code is leak-checked in process (tests/render, tests/script).
sanitized=0
if [ -n "${ASAN_OPTIONS:-}" ]; then sanitized=1; fi
export ASAN_OPTIONS="${ASAN_OPTIONS:-}:detect_leaks=0"
t=$(mktemp -d /tmp/mdmp-script-XXXXXX)
trap 'rm -rf "$t"' EXIT
export MDMP_CACHE=$t/cache
fail() { echo "FAIL: $*"; exit 1; }

echo "== the examples"
# Their predictions (about 50 repetitions) take minutes under the sanitizers: there they run in the
# Release pass only.
examples=("$src"/docs/examples/*.json)
if [ $sanitized = 1 ]; then echo "(skipped under the sanitizers)"; examples=(); fi
for ex in "${examples[@]}"; do
  name=$(basename "$ex" .json)
  "$mdmp" render "$ex" --scale 0.2 --out-dir "$t/ex/$name" --quiet || fail "$name did not render"
  n=$(find "$t/ex/$name" -type f | wc -l)
  [ "$n" -ge 1 ] || fail "$name wrote nothing"
  echo "$name: $n files"
done

echo "== SIGKILL and --resume"
"$mdmp" predict "$bvh" --start 0.05 --uniform-skeleton --reps 2 --quiet --out "$t/r.npz" > /dev/null
cat > "$t/kill.json" <<JSON
{"size": [320, 180], "inputs": {"r": {"results": "r.npz"}},
 "panels": [{"tracks": ["gt"]}, {"tracks": ["reps", "mean"]}],
 "timeline": [{"play": {"speed": 0.25}}],
 "outputs": [{"png": "frames"}, {"video": "v.mp4"}]}
JSON
"$mdmp" render "$t/kill.json" --out-dir "$t/whole" --quiet
"$mdmp" render "$t/kill.json" --out-dir "$t/killed" --quiet &
pid=$!
for _ in $(seq 600); do
  [ "$(find "$t/killed/frames" -name 'frame_*.png' 2>/dev/null | wc -l)" -ge 40 ] && break
  sleep 0.05
done
kill -9 $pid 2>/dev/null || true
wait $pid 2>/dev/null || true
[ ! -e "$t/killed/v.mp4" ] || fail "the killed render left a video under its final name"
done_frames=$(find "$t/killed/frames" -name 'frame_*.png' | wc -l)
total=$(find "$t/whole/frames" -name 'frame_*.png' | wc -l)
[ "$done_frames" -lt "$total" ] || fail "the render finished before it was killed ($done_frames of $total frames)"
for f in "$t"/killed/frames/frame_*.png; do cmp -s "$f" "$t/whole/frames/$(basename "$f")" || fail "$f is not a complete frame"; done
out=$("$mdmp" render "$t/kill.json" --out-dir "$t/killed" --resume)
echo "$out" | tail -1
echo "$out" | grep -q "($((total - done_frames)) drawn)" || fail "the resumed render drew other than the $((total - done_frames)) missing frames"
find "$t/killed" -name '.*' | grep -q . && fail "temporary files are left: $(find "$t/killed" -name '.*')"
diff -r "$t/whole" "$t/killed" > /dev/null || fail "the resumed render differs from the uninterrupted one"
echo "killed after $done_frames of $total frames; resumed: identical"

echo "== --shard"
mkdir -p "$t/items"
for i in 0 1 2 3 4; do cp "$t/r.npz" "$t/items/clip$i.npz"; done
printf 'not a zip' > "$t/items/clip5.npz"
cat > "$t/batch.json" <<JSON
{"batch": {"inputs": ["items/*.npz"]}, "size": [160, 90],
 "inputs": {"r": {"results": "{input}"}}, "panels": [{"title": "{name}"}],
 "timeline": [{"play": {"to": 5}}],
 "outputs": [{"contact-sheet": "{name}.png", "count": 3}, {"strip": "{name}-strip.png", "keyframes": 3}]}
JSON
set +e
"$mdmp" render "$t/batch.json" --out-dir "$t/all" --quiet 2> "$t/all.err"; rc=$?
set -e
[ "$rc" = 3 ] || fail "a batch with a bad item exited $rc, expected 3 (partial)"
grep -q "item 5 (clip5) failed: .*clip5.npz" "$t/all.err" || fail "the bad item is not named: $(cat "$t/all.err")"
[ "$(grep -c 'failed' "$t/all.err")" = 1 ] || fail "more than the bad item failed: $(cat "$t/all.err")"
[ "$(ls "$t/all" | wc -l)" = 10 ] || fail "the good items are not all rendered: $(ls "$t/all")"
for s in 0 1 2; do "$mdmp" render "$t/batch.json" --out-dir "$t/sharded" --shard $s/3 --quiet 2> /dev/null || true; done
diff -r "$t/all" "$t/sharded" > /dev/null || fail "3 shards differ from the unsharded batch"
echo "3 shards = the unsharded batch ($(ls "$t/all" | wc -l) files); the bad item failed alone"

echo "== a wrong script"
cat > "$t/bad.json" <<JSON
{"inputs": {"r": {"results": "r.npz"}}, "panels": [{"zones": {"scale": -1}}, {"tracks": ["gt", 5]}], "outputs": [{"video": "bad.mp4"}]}
JSON
set +e
err=$("$mdmp" render "$t/bad.json" --out-dir "$t/bad" 2>&1); rc=$?
set -e
[ "$rc" = 1 ] || fail "a wrong script exited $rc"
echo "$err" | grep -q "bad.json: /panels/0/zones/scale: must be > 0 (got -1)" || fail "$err"
[ ! -e "$t/bad/bad.mp4" ] || fail "a wrong script wrote its output"
echo "ok"
