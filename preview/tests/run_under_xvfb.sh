#!/bin/sh
# Runs a command under a private Xvfb server (Debian's xvfb): picks a free display number,
# starts `Xvfb :N -screen 0 1280x1024x24 -noreset` (without -noreset the server resets when its
# last client disconnects, and a test opening the next window during the reset cannot connect),
# waits until it accepts clients, runs the command with
# DISPLAY=:N and stops the server on exit. If Xvfb cannot start, fails with its log.
set -u
log=$(mktemp "${TMPDIR:-/tmp}/dustdome-xvfb.XXXXXX")
# Start from a number derived from our pid, so that concurrent runs rarely race for one.
n=$((100 + $$ % 400))
while [ -e "/tmp/.X$n-lock" ] || [ -e "/tmp/.X11-unix/X$n" ]; do n=$((n + 1)); done
Xvfb ":$n" -screen 0 1280x1024x24 -nolisten tcp -noreset >"$log" 2>&1 &
xvfb=$!
cleanup() { kill "$xvfb" 2>/dev/null; wait "$xvfb" 2>/dev/null; rm -f "$log"; }
trap cleanup EXIT INT TERM
i=0
until [ -e "/tmp/.X11-unix/X$n" ]; do
  if ! kill -0 "$xvfb" 2>/dev/null || [ $i -ge 100 ]; then
    echo "run_under_xvfb: Xvfb :$n did not start; its log:" >&2
    cat "$log" >&2
    exit 1
  fi
  i=$((i + 1))
  sleep 0.1
done
# The socket may belong to a server that another run started at the same moment: ours must
# still be running.
sleep 0.2
if ! kill -0 "$xvfb" 2>/dev/null; then
  echo "run_under_xvfb: Xvfb :$n exited; its log:" >&2
  cat "$log" >&2
  exit 1
fi
DISPLAY=":$n" "$@"
