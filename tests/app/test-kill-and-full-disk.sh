#!/usr/bin/env bash
# No data lost: `mdmp predict`, `mdmp render` (PNG sequence and MP4) and `mdmp eval` killed with SIGKILL
# half-way leave no partial file under a final name, and rerun (eval resumes) end byte-identical to an
# uninterrupted run. A full disk (a 64 KiB tmpfs when this runs as root and may mount one) and a file
# size limit (ulimit -f: EFBIG, the same failed write) give a one-line error naming the file and leave
# the previous output intact. (tests/script/test-render-script.sh does the same for scripted renders.)
#   bash tests/app/test-kill-and-full-disk.sh MDMP
set -euo pipefail
mdmp=$1
bvh=/usr/share/assimp/models/BVH/01_01.bvh
if [ ! -f "$bvh" ]; then echo "SKIP: $bvh is missing (Debian's assimp-testmodels)"; exit 77; fi
unset DISPLAY
export ASAN_OPTIONS="${ASAN_OPTIONS:-}:detect_leaks=0" # Mesa's driver, see test-render-script.sh
t=$(mktemp -d /tmp/mdmp-kill-XXXXXX)
mounted=""
cleanup() { [ -n "$mounted" ] && umount "$mounted" 2>/dev/null; rm -rf "$t"; }
trap cleanup EXIT
fail() { echo "FAIL: $*"; exit 1; }
no_temporaries() { ! find "$1" -name '*.tmp-*' | grep -q . || fail "temporary files are left in $1: $(find "$1" -name '*.tmp-*')"; }

# Starts "$@" in the background, kills it with SIGKILL once `ready` (a shell condition) holds, and fails
# when the command finished before that (the test would prove nothing).
kill_when() {
  local ready=$1; shift
  "$@" > /dev/null 2>&1 &
  local pid=$!
  for _ in $(seq 1200); do
    eval "$ready" && break
    kill -0 $pid 2>/dev/null || fail "$* finished before it could be killed"
    sleep 0.05
  done
  kill -9 $pid 2>/dev/null || fail "$* finished before it was killed"
  wait $pid 2>/dev/null || true
}

predict=(predict "$bvh" --start 0.05 --uniform-skeleton --reps 3 --seed 4 --threads 1 --quiet)

echo "== predict"
"$mdmp" "${predict[@]}" --out "$t/whole.npz" > /dev/null
start=$(date +%s%N)
kill_when '[ $(( ($(date +%s%N) - start) / 1000000 )) -ge 700 ]' "$mdmp" "${predict[@]}" --out "$t/killed.npz"
[ ! -e "$t/killed.npz" ] || fail "the killed predict left killed.npz"
"$mdmp" "${predict[@]}" --out "$t/killed.npz" > /dev/null
cmp -s "$t/whole.npz" "$t/killed.npz" || fail "the rerun predict differs from the uninterrupted one"
no_temporaries "$t"
echo "killed after 0.7 s: no output; rerun: identical"

echo "== render: PNG sequence and MP4"
render=(render "$t/whole.npz" --width 320 --height 180 --quiet)
"$mdmp" "${render[@]}" --out "$t/rw" --video "$t/rw.mp4"
total=$(find "$t/rw" -name 'frame_*.png' | wc -l)
mkdir -p "$t/rk"
kill_when '[ "$(find "$t/rk" -name "frame_*.png" | wc -l)" -ge 30 ]' "$mdmp" "${render[@]}" --out "$t/rk" --video "$t/rk.mp4"
[ ! -e "$t/rk.mp4" ] || fail "the killed render left a video under its final name"
done_frames=$(find "$t/rk" -name 'frame_*.png' | wc -l)
[ "$done_frames" -lt "$total" ] || fail "the render finished before it was killed"
for f in "$t"/rk/frame_*.png; do cmp -s "$f" "$t/rw/$(basename "$f")" || fail "$f is not a complete frame"; done
"$mdmp" "${render[@]}" --out "$t/rk" --video "$t/rk.mp4"
diff -r "$t/rw" "$t/rk" > /dev/null || fail "the rerun PNG frames differ from the uninterrupted ones"
cmp -s "$t/rw.mp4" "$t/rk.mp4" || fail "the rerun video differs from the uninterrupted one"
no_temporaries "$t"
echo "killed after $done_frames of $total frames (every one complete, no video); rerun: identical"

echo "== eval: resumed after a kill"
mkdir -p "$t/items"
for i in 0 1 2 3 4 5; do "$mdmp" convert "$bvh" "$t/items/m$i.npy" --start "0.$i" --to features --uniform-skeleton > /dev/null 2>&1; done
evalc=(eval "$t"/items/m*.npy --reps 2 --no-ablation --no-plots --threads 1 --quiet)
"$mdmp" "${evalc[@]}" --out "$t/ew" > /dev/null 2>&1
kill_when '[ -f "$t/ek/per_item.csv" ] && [ "$(wc -l < "$t/ek/per_item.csv")" -ge 3 ]' "$mdmp" "${evalc[@]}" --out "$t/ek"
[ ! -e "$t/ek/metrics.json" ] || fail "the killed eval wrote metrics.json"
rows=$(($(wc -l < "$t/ek/per_item.csv") - 1))
[ "$rows" -lt 6 ] || fail "the eval finished before it was killed"
"$mdmp" "${evalc[@]}" --out "$t/ek" > /dev/null 2>&1
# run.json keeps the first run's command line (its --out differs): not compared.
for f in metrics.json per_item.csv; do cmp -s "$t/ew/$f" "$t/ek/$f" || fail "eval: $f of the resumed run differs"; done
no_temporaries "$t"
echo "killed after $rows of 6 items; resumed: identical"

echo "== a file size limit (ulimit -f: EFBIG)"
cp "$t/whole.npz" "$t/prev.npz"
set +e
err=$(trap '' XFSZ; ulimit -f 16; "$mdmp" "${predict[@]}" --seed 5 --out "$t/prev.npz" 2>&1); rc=$?
set -e
[ "$rc" = 1 ] || fail "predict over the size limit exited $rc: $err"
[ "$(echo "$err" | grep -c 'error:')" = 1 ] || fail "not one error line: $err"
err=$(echo "$err" | grep 'error:')
echo "$err" | grep -q "prev.npz: write failed" || fail "the error does not name the file: $err"
cmp -s "$t/whole.npz" "$t/prev.npz" || fail "the previous output was changed"
no_temporaries "$t"
echo "predict: $err"
mkdir -p "$t/lim"
set +e
err=$(trap '' XFSZ; ulimit -f 16; "$mdmp" "${render[@]}" --out "$t/lim" 2>&1); rc=$?
set -e
[ "$rc" = 1 ] || fail "render over the size limit exited $rc: $err"
[ "$(echo "$err" | grep -c 'error:')" = 1 ] || fail "not one error line: $err"
err=$(echo "$err" | grep 'error:')
echo "render: $err"
# OpenCV reports no failed write: a video cut short must not replace the previous one.
cp "$t/rw.mp4" "$t/prev.mp4"
set +e
err=$(trap '' XFSZ; ulimit -f 16; "$mdmp" "${render[@]}" --video "$t/prev.mp4" 2>&1); rc=$?
set -e
[ "$rc" = 1 ] || fail "an MP4 over the size limit exited $rc: $err"
[ "$(echo "$err" | grep -c 'error:')" = 1 ] || fail "not one error line: $err"
err=$(echo "$err" | grep 'error:')
echo "$err" | grep -q "prev.mp4" || fail "the error does not name the video: $err"
cmp -s "$t/rw.mp4" "$t/prev.mp4" || fail "the previous video was changed"
no_temporaries "$t"
echo "video: $err"

echo "== a full disk (tmpfs of 64 KiB)"
mkdir -p "$t/small"
if [ "$(id -u)" = 0 ] && mount -t tmpfs -o size=64k tmpfs "$t/small" 2>/dev/null; then
  mounted=$t/small
  cp "$t/whole.npz" "$t/small/prev.npz" 2>/dev/null || true
  head -c 20000 /dev/zero > "$t/small/prev.npz"
  cp "$t/small/prev.npz" "$t/prev-small.npz"
  set +e
  err=$("$mdmp" "${predict[@]}" --out "$t/small/prev.npz" 2>&1); rc=$?
  set -e
  [ "$rc" = 1 ] || fail "predict onto a full disk exited $rc: $err"
  [ "$(echo "$err" | grep -c 'error:')" = 1 ] || fail "not one error line: $err"
err=$(echo "$err" | grep 'error:')
  echo "$err" | grep -q "prev.npz: write failed" || fail "the error does not name the file: $err"
  cmp -s "$t/prev-small.npz" "$t/small/prev.npz" || fail "the previous output on the full disk was changed"
  no_temporaries "$t/small"
  echo "predict: $err"
else
  echo "SKIP (this part): cannot mount a tmpfs here (needs root); the file size limit above covers the same failed write"
fi
echo "ok"
