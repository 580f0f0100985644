#!/usr/bin/env bash
# End to end: `mdmp view` in a real window under Xvfb, driven by a UI script (scrub, step, layers, zone index,
# a prediction started and cancelled, the denoising slider, screenshots with and without the panels, the
# state dumped), then checks on the dumped state, the UI-less screenshot against `mdmp render --still` of
# the same frame and camera, and the offline fallback (--headless, and DISPLAY unset) exiting 0.
#
#   tests/viewer/test-view-window.sh BUILD/app/mdmp tests/fixtures [WORK_DIR]
# Exit 0 pass, 1 fail, 77 skip (Xvfb not installed).
set -euo pipefail

MDMP=$(readlink -f "$1")
FIXTURES=$(readlink -f "$2")
W=${3:-$(mktemp -d /tmp/mdmp-view-test.XXXXXX)}
[ -n "${3:-}" ] || REMOVE_WORK=1
mkdir -p "$W"
W=$(readlink -f "$W")
BVH=/usr/share/assimp/models/BVH/01_01.bvh
TINY=$FIXTURES/tiny_hml.model.safetensors
WIDTH=1024 HEIGHT=640 FRAME=80
export LP_NUM_THREADS=1 XDG_CONFIG_HOME=$W/config # fresh settings: the default panel layout
# Under AddressSanitizer: Mesa's dlopened driver and libX11 keep allocations to exit, reported as leaks
# without symbols; the viewer's logic is leak-checked in process (mdmp_viewer_tests).
export ASAN_OPTIONS="${ASAN_OPTIONS:-}:detect_leaks=0"

command -v Xvfb >/dev/null || { echo "skip: Xvfb is not installed"; exit 77; }
fail() { echo "FAIL: $*" >&2; exit 1; }

remove_work() { [ -z "${REMOVE_WORK:-}" ] || rm -rf "$W"; }
source "$(dirname "$0")/../support/xvfb.sh"
xvfb_start 91 99 "$W/xvfb.log" || fail "Xvfb did not start on :91..:99 ($(tail -1 "$W/xvfb.log" 2>/dev/null))"
DISPLAY_NUM=${XVFB_DISPLAY#:}

# A small results file with recorded steps: the tiny HumanML3D fixture model on the CMU clip.
[ -f "$BVH" ] || fail "$BVH is missing (Debian package assimp-testmodels)"
"$MDMP" predict "$BVH" --model "$TINY" --reps 3 --keep-steps --quiet --out "$W/tiny.npz" >"$W/predict.log" 2>&1

# 32 repetitions: the tiny model predicts 2 in 0.1 s, less than a screenshot can take under load, and the
# cancel after the live screenshot must find the prediction still running (about 1 s).
cat >"$W/script.json" <<EOF
["pause", {"frame": $FRAME}, {"wait_frames": 2}, {"expect": {"timeline.frame": $FRAME, "timeline.playing": false}},
 {"toggle": "ui"}, {"wait_frames": 2}, {"screenshot": "$W/view.png"}, {"toggle": "ui"},
 {"wait_frames": 1}, {"screenshot": "$W/ui.png"},
 {"step": 1}, {"expect": {"timeline.frame": $((FRAME + 1))}},
 {"toggle": "gt"}, {"toggle": "trails"}, {"zones": "denoising"}, {"zone_scale": 1.5}, {"reps": "all"},
 {"wait_frames": 1}, {"screenshot": "$W/ui-layers.png"},
 {"predict": {"model": "$TINY", "reps": 32, "seed": 3}}, {"wait_predict": {"step": 2}},
 {"expect": {"predict.running": true}}, {"screenshot": "$W/ui-live.png"}, "cancel", "wait_predict",
 {"expect": {"predict.running": false, "live": false, "status": "prediction cancelled"}},
 {"denoise": 10}, {"wait_frames": 2}, {"screenshot": "$W/ui-denoise.png"},
 {"dump_state": "$W/state.json"}, "quit"]
EOF
DISPLAY=":$DISPLAY_NUM" timeout 300 "$MDMP" view "$W/tiny.npz" --ui-script "$W/script.json" --width $WIDTH --height $HEIGHT --no-vsync \
    >"$W/view.log" 2>&1 || fail "mdmp view --ui-script exited $? ($(tail -2 "$W/view.log"))"
for f in view.png ui.png ui-layers.png ui-live.png ui-denoise.png state.json; do [ -s "$W/$f" ] || fail "$f was not written"; done
[ -s "$XDG_CONFIG_HOME/mdmp/imgui.ini" ] || fail "imgui.ini was not written to the config dir"
grep -q "1024 640" "$XDG_CONFIG_HOME/mdmp/window.txt" || fail "the window size was not saved"

python3 - "$W/state.json" "$W/tiny.npz" <<'EOF' || fail "dumped state"
import json, sys
s = json.load(open(sys.argv[1]))
checks = {
    "timeline.frame": (s["timeline"]["frame"], 81), "timeline.playing": (s["timeline"]["playing"], False),
    "timeline.prefix": (s["timeline"]["prefix"], 50), "timeline.frames": (s["timeline"]["frames"], 196),
    "layers.gt": (s["layers"]["gt"], False), "layers.trails": (s["layers"]["trails"], False),
    "layers.zones": (s["layers"]["zones"], "denoising"), "layers.zone_scale": (s["layers"]["zone_scale"], 1.5),
    "layers.reps": (s["layers"]["reps"], "all"), "predict.running": (s["predict"]["running"], False),
    "live": (s["live"], False), "denoise.active": (s["denoise"]["active"], True), "denoise.step": (s["denoise"]["step"], 10),
    "results.reps": (s["results"]["reps"], 3), "results.steps": (s["results"]["steps"], 50),
    "results.path": (s["results"]["path"], sys.argv[2]), "show_ui": (s["show_ui"], True), "camera.framed": (s["camera"]["framed"], True),
}
bad = [f"{k} is {v!r}, expected {e!r}" for k, (v, e) in checks.items() if v != e]
print("\n".join(bad) or "state ok"); sys.exit(1 if bad else 0)
EOF

# The window without panels shows what `mdmp render --still` draws for the same frame, camera and size.
"$MDMP" render "$W/tiny.npz" --still $FRAME --width $WIDTH --height $HEIGHT --out "$W/still.png" --quiet
python3 - "$W/view.png" "$W/still.png" "$W/ui.png" <<'EOF' || fail "window screenshot against mdmp render --still"
import struct, sys, zlib
def png(path):  # 8-bit RGB/RGBA, non-interlaced
    d = open(path, "rb").read()
    assert d[:8] == b"\x89PNG\r\n\x1a\n", path
    i, idat, w = 8, b"", 0
    while i < len(d):
        n, t = struct.unpack(">I4s", d[i:i + 8]); c = d[i + 8:i + 8 + n]; i += 12 + n
        if t == b"IHDR": w, h, depth, ctype = struct.unpack(">IIBB", c[:10])
        elif t == b"IDAT": idat += c
    bpp = {2: 3, 6: 4}[ctype]; raw = zlib.decompress(idat); stride = w * bpp; rows = []; prev = bytearray(stride)
    for y in range(h):
        f = raw[y * (stride + 1)]; cur = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for x in range(stride):
            a = cur[x - bpp] if x >= bpp else 0; b = prev[x]; c = prev[x - bpp] if x >= bpp else 0
            if f == 1: cur[x] = (cur[x] + a) & 255
            elif f == 2: cur[x] = (cur[x] + b) & 255
            elif f == 3: cur[x] = (cur[x] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c; pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                cur[x] = (cur[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(bytes(cur[k] for k in range(stride) if k % bpp < 3)); prev = cur
    return w, h, b"".join(rows)
(w1, h1, a), (w2, h2, b), (w3, h3, u) = png(sys.argv[1]), png(sys.argv[2]), png(sys.argv[3])
assert (w1, h1) == (w2, h2) == (w3, h3), f"sizes {w1}x{h1}, {w2}x{h2}, {w3}x{h3}"
mad = sum(abs(x - y) for x, y in zip(a, b)) / len(a)
mad_ui = sum(abs(x - y) for x, y in zip(u, b)) / len(u)
print(f"window vs mdmp render --still: mean abs difference {mad:.3f} levels; with the panels {mad_ui:.2f}")
sys.exit(0 if mad < 1.5 and mad_ui > 5 else 1)  # same pixels up to rasterisation; the panels do change the window
EOF

# Offline fallback: --headless, and no display at all; both render the view into a folder and exit 0.
DISPLAY= "$MDMP" view "$W/tiny.npz" --headless --out "$W/off-headless" --width 320 --height 240 >"$W/off1.log" 2>&1 || fail "--headless exited $?"
env -u DISPLAY "$MDMP" view "$W/tiny.npz" --out "$W/off-nodisplay" --width 320 --height 240 >"$W/off2.log" 2>&1 || fail "without DISPLAY exited $?"
for d in off-headless off-nodisplay; do
    for f in view.mp4 still.png frames/frame_00000.png frames/frame_00195.png; do [ -s "$W/$d/$f" ] || fail "$d/$f was not written"; done
done
grep -q "^no display: .*$W/off-nodisplay.*DISPLAY" "$W/off2.log" || fail "the fallback's line: $(cat "$W/off2.log")"
[ "$(wc -l <"$W/off2.log")" -eq 1 ] || fail "the fallback printed more than one line: $(cat "$W/off2.log")"
echo "ok: window, script, screenshots, state, fallback"
remove_work
