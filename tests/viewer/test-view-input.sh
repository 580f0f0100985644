#!/usr/bin/env bash
# Real input in a real window: `mdmp view` under Xvfb, with xdotool dragging the mouse over the 3D view
# (orbit), turning the wheel (zoom) and pressing the right arrow (one frame on). The UI script dumps the
# state before and after; the test checks that each input changed what it should.
#   tests/viewer/test-view-input.sh BUILD/app/mdmp tests/fixtures
# Exit 0 pass, 1 fail, 77 skip (Xvfb or xdotool not installed).
set -euo pipefail
MDMP=$(readlink -f "$1")
FIXTURES=$(readlink -f "$2")
W=$(mktemp -d /tmp/mdmp-view-input.XXXXXX)
BVH=/usr/share/assimp/models/BVH/01_01.bvh
export LP_NUM_THREADS=1 XDG_CONFIG_HOME=$W/config
export ASAN_OPTIONS="${ASAN_OPTIONS:-}:detect_leaks=0" # Mesa and libX11 keep allocations to exit (see test-view-window.sh)
command -v Xvfb >/dev/null || { echo "skip: Xvfb is not installed"; exit 77; }
command -v xdotool >/dev/null || { echo "skip: xdotool is not installed"; exit 77; }
fail() { echo "FAIL: $*" >&2; exit 1; }
[ -f "$BVH" ] || fail "$BVH is missing (Debian package assimp-testmodels)"

source "$(dirname "$0")/../support/xvfb.sh"
viewer_pid=
stop_all() { [ -z "$viewer_pid" ] || kill "$viewer_pid" 2>/dev/null || true; xvfb_stop; rm -rf "$W"; }
trap stop_all EXIT
xvfb_start 71 79 "$W/xvfb.log" || fail "Xvfb did not start on :71..:79"
export DISPLAY=$XVFB_DISPLAY

"$MDMP" predict "$BVH" --model "$FIXTURES/tiny_hml.model.safetensors" --reps 2 --quiet --out "$W/tiny.npz" >"$W/predict.log" 2>&1 \
  || fail "predict: $(tail -1 "$W/predict.log")"
# The script waits long enough (in frames) for the inputs sent between the two dumps.
cat >"$W/script.json" <<JSON
["pause", {"frame": 60}, {"wait_frames": 5}, {"dump_state": "$W/a.json"}, {"wait_frames": 800},
 {"dump_state": "$W/b.json"}, "quit"]
JSON
"$MDMP" view "$W/tiny.npz" --ui-script "$W/script.json" --width 1024 --height 640 --no-vsync >"$W/view.log" 2>&1 &
viewer_pid=$!
for _ in $(seq 1 300); do [ -s "$W/a.json" ] && break; kill -0 "$viewer_pid" 2>/dev/null || break; sleep 0.1; done
[ -s "$W/a.json" ] || fail "the viewer dumped no state: $(tail -3 "$W/view.log")"

# The 3D view is right of the sidebar and above the timeline; without a window manager the window sits at 0,0.
xdotool mousemove 700 250 sleep 0.2 mousedown 1 sleep 0.1 mousemove 740 260 sleep 0.1 mousemove 790 270 sleep 0.1 mouseup 1 sleep 0.2
xdotool click 4 sleep 0.1 click 4 sleep 0.2
xdotool key Right sleep 0.2
kill -0 "$viewer_pid" 2>/dev/null || fail "the viewer ended early: $(tail -3 "$W/view.log")"
wait "$viewer_pid" || fail "mdmp view exited $?: $(tail -3 "$W/view.log")"
viewer_pid=
[ -s "$W/b.json" ] || fail "no second state dump"

/usr/bin/python3 - "$W/a.json" "$W/b.json" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
ca, cb = a["camera"], b["camera"]
errors = []
if abs(cb["yaw_deg"] - ca["yaw_deg"]) < 1: errors.append(f"dragging did not orbit: yaw {ca['yaw_deg']} -> {cb['yaw_deg']}")
if not cb["distance_m"] < ca["distance_m"] * 0.95: errors.append(f"the wheel did not zoom in: {ca['distance_m']} -> {cb['distance_m']} m")
if b["timeline"]["frame"] != a["timeline"]["frame"] + 1: errors.append(f"right arrow: frame {a['timeline']['frame']} -> {b['timeline']['frame']}")
if errors: sys.exit("FAIL: " + "; ".join(errors))
print(f"input ok: yaw {ca['yaw_deg']:.1f} -> {cb['yaw_deg']:.1f} deg, distance {ca['distance_m']:.2f} -> {cb['distance_m']:.2f} m, frame {a['timeline']['frame']} -> {b['timeline']['frame']}")
PY
