#!/bin/sh
# SPDX-License-Identifier: Zlib
# `make demo`: the serial demo end to end.
#   run_demo.sh BUILD_DIR BAUD FAST DEVICE LISTEN_DEVICE [VIEW [VIEW_PORT]]
# Without DEVICE: a pty pair joined by build/e2e/ptylink, paced at BAUD; the sender plays the
# built-in script on one end, `pepfap listen` decodes it on the other and writes build/demo.fap.
# With DEVICE: the sender writes to DEVICE and the listener reads LISTEN_DEVICE (default: the
# same device, for a loopback plug or a TX-RX jumper on a USB-serial adapter).
# With VIEW (make demo VIEW=1): the listener also serves the live view (pepfap listen --view) on
# http://127.0.0.1:VIEW_PORT/ (8765); the sender starts DEMO_VIEW_WAIT s (5) after the URL is
# printed, and the page stays up DEMO_VIEW_LINGER s (15) after the end.
set -eu
B=$1
BAUD=$2
FAST=$3
DEVICE=${4:-}
LISTEN_DEVICE=${5:-$DEVICE}
VIEW=${6:-}
VIEW_PORT=${7:-8765}
VIEW_ARGS=
[ -n "$VIEW" ] && VIEW_ARGS="--view --port $VIEW_PORT --linger ${DEMO_VIEW_LINGER:-15}"
OUT=$B/demo.fap
LINK=
LISTEN=
cleanup() {
    [ -n "$LISTEN" ] && kill "$LISTEN" 2>/dev/null || true
    [ -n "$LINK" ] && kill "$LINK" 2>/dev/null || true
}
trap cleanup EXIT INT TERM
SPEED=
[ -n "$FAST" ] && SPEED=--fast

if [ -z "$DEVICE" ]; then
    mkdir -p "$B/demo"
    rm -f "$B/demo/link.out" # the loop below must not see the "ready" of an earlier run
    "$B/e2e/ptylink" "$B/demo/ttyA" "$B/demo/ttyB" --baud "$BAUD" > "$B/demo/link.out" 2> "$B/demo/link.err" &
    LINK=$!
    i=0
    while ! grep -q ready "$B/demo/link.out" 2>/dev/null; do
        i=$((i + 1))
        [ $i -gt 100 ] && { echo "make demo: the pty pair did not come up" >&2; exit 1; }
        sleep 0.05
    done
    DEVICE=$B/demo/ttyA
    LISTEN_DEVICE=$B/demo/ttyB
    echo "make demo: pty pair $DEVICE -> $LISTEN_DEVICE at $BAUD baud (8N1, raw)"
else
    echo "make demo: sending on $DEVICE, listening on $LISTEN_DEVICE at $BAUD baud"
fi
# The listener stops at the sender's end code; 10 s without a byte ends it if that was lost.
# shellcheck disable=SC2086
timeout 120 "$B/pepfap" listen "$LISTEN_DEVICE" --baud "$BAUD" --ends 1 --timeout 10 -o "$OUT" $VIEW_ARGS &
LISTEN=$!
# A real port loses what arrives before the listener has opened it (a pty keeps it): wait until
# the listener (the child of timeout) holds the device, as /proc shows; 5 s at most, and where
# there is no /proc, a short sleep.
listener_has() { # DEVICE (resolved path)
    for pid in $(pgrep -P "$LISTEN"); do
        for fd in /proc/"$pid"/fd/*; do
            [ "$(readlink "$fd" 2>/dev/null)" = "$1" ] && return 0
        done
    done
    return 1
}
if [ -d /proc/self/fd ]; then
    dev=$(readlink -f "$LISTEN_DEVICE")
    i=0
    until listener_has "$dev"; do
        i=$((i + 1))
        [ $i -gt 100 ] && break
        sleep 0.05
    done
else
    sleep 0.5
fi
if [ -n "$VIEW" ]; then
    URL=http://127.0.0.1:$VIEW_PORT/
    echo "make demo: live view at $URL (open it now: the demo starts in ${DEMO_VIEW_WAIT:-5} s)"
    if [ -n "${DISPLAY:-}${WAYLAND_DISPLAY:-}" ] && command -v xdg-open > /dev/null 2>&1; then
        xdg-open "$URL" > /dev/null 2>&1 &
    fi
    sleep "${DEMO_VIEW_WAIT:-5}"
fi
"$B/serial_demo" "$DEVICE" --baud "$BAUD" $SPEED
wait "$LISTEN"
LISTEN=
echo "make demo: wrote $OUT (ASCII .fap, plays in Xface and Greta)"
