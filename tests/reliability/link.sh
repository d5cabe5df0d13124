#!/usr/bin/env bash
# SPDX-License-Identifier: Zlib
# The long link run (issue 14 item 3): the demo's stream with the CRC-16 per frame, 50,000 frames
# per case (33 minutes of link at 25 fps), through tests/e2e/faultsim at bit error rates 1e-4
# and 1e-3, bursts (runs of lost bytes), dropped and duplicated bytes, and all at once; intra-only
# and inter (intra period 25). faultsim --strict fails the case if any frame the decoder emitted
# equals no sent frame value for value (same mask, same value for every masked FAP:
# tests/e2e/same_frame.h), if a value left its range, if the servo mapper stepped beyond its slew
# limit, if a clean frame was lost or a resync came later than the first clean intra frame.
# The frames lost per case (sent - received) are reported in the log (and in
# BUILD/reliability/link.txt). About 30 s on one core.
# Usage: link.sh BUILD
set -uo pipefail
B=$1
F=$B/e2e/faultsim
FRAMES=50000
LOG=$B/reliability/link.txt
mkdir -p "$B/reliability"
: > "$LOG"
fail=0
printf '%-50s %-6s %8s %8s %8s %7s %6s\n' "faults" "mode" "sent" "received" "lost" "lost%" "bad" | tee -a "$LOG"
for p in "--flip 1e-4" "--flip 1e-3" "--cut 1e-4:40" "--cut 1e-3:8" "--drop 1e-3" "--dup 1e-3" \
         "--flip 1e-4 --drop 1e-4 --dup 1e-4 --cut 1e-5:100"; do
    for m in intra inter; do
        args="--strict --frames $FRAMES --seed 14"
        [ $m = inter ] && args="$args --inter --intra-period 25"
        # shellcheck disable=SC2086
        out=$(timeout 120 "$F" $args $p 2>&1); rc=$?
        recv=$(printf '%s\n' "$out" | sed -n 's/^  received \([0-9]*\);.*/\1/p')
        bad=$(printf '%s\n' "$out" | sed -n 's/.*corrupted frames passed on \([0-9]*\);.*/\1/p')
        if [ $rc != 0 ] || [ -z "$recv" ] || [ "$bad" != 0 ]; then
            echo "FAIL link $m $p (exit $rc):"; printf '%s\n' "$out" | sed 's/^/  /'
            fail=$((fail + 1)); continue
        fi
        lost=$((FRAMES - recv))
        printf '%-50s %-6s %8d %8d %8d %6.2f%% %6d\n' "$p" $m $FRAMES "$recv" $lost \
            "$(echo "100 * $lost / $FRAMES" | bc -l)" "$bad" | tee -a "$LOG"
    done
done
if [ $fail != 0 ]; then echo "link: $fail case(s) failed"; exit 1; fi
echo "link: every emitted frame equals a sent frame in all cases (lost frames above; $LOG)"
