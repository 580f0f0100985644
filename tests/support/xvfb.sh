# Sourced by the window test and the viewer benchmark: an Xvfb server on the first free display of a
# range, started in the background, waited for until it answers (xdpyinfo), a failed start retried
# once, and stopped when the calling shell exits.
#   source tests/support/xvfb.sh
#   xvfb_start 91 99 LOGFILE || exit 1     # sets XVFB_DISPLAY (":91") and XVFB_PID
XVFB_PID=
XVFB_DISPLAY=
xvfb_stop() {
  if [ -n "$XVFB_PID" ]; then kill "$XVFB_PID" 2>/dev/null || true; wait "$XVFB_PID" 2>/dev/null || true; fi
  XVFB_PID=
}
trap xvfb_stop EXIT

xvfb_try() { # FIRST LAST LOG
  local n
  for n in $(seq "$1" "$2"); do
    { [ -e "/tmp/.X$n-lock" ] || [ -e "/tmp/.X11-unix/X$n" ]; } && continue
    Xvfb ":$n" -screen 0 1280x800x24 -nolisten tcp >"$3" 2>&1 &
    XVFB_PID=$!
    for _ in $(seq 1 50); do
      if xdpyinfo -display ":$n" >/dev/null 2>&1; then XVFB_DISPLAY=":$n"; return 0; fi
      kill -0 "$XVFB_PID" 2>/dev/null || break
      sleep 0.2
    done
    xvfb_stop
    return 1
  done
  return 1
}

xvfb_start() { # FIRST LAST LOG
  xvfb_try "$@" || xvfb_try "$@"
}
