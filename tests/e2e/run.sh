#!/bin/sh
# SPDX-License-Identifier: Zlib
# End-to-end tests of the serial demo (issue 4), run by `make test-e2e`:
#  1. pty pair at 115200 baud, clean: the demo sends the built-in script, is restarted and sends
#     again; `pepfap listen` must receive every frame equal to the sender's --dump, nothing dropped.
#  2. the same link with faults injected by the relay (bit flips, drops, duplicates, cuts), for
#     the intra-only and the inter profile: no received frame may differ from a sent one, no
#     value out of range, no servo step above its slew limit, the gaps bounded by the intra
#     period, the faults counted in the listener's status.
#  3. offline fault measurement (faultsim --strict): every resync at the first clean intra frame,
#     no corrupted frame passed on with the CRC-16; without it, the figures are reported.
# Every step is bounded by `timeout`; no step waits a guessed time for another: the listener
# stops at the sender's end code (--ends) or frame count (--frames), its idle timeout only ends
# a run whose end code was lost; the link is cut only once drained. The whole script takes
# about 20 s. Each run has its own work directory (build/e2e/work.XXXXXX, removed
# when the run passes), so two runs in one tree (`make test` twice at once) do not collide.
set -eu
B=${1:-build}
E=$B/e2e
W=$(mktemp -d "$E/work.XXXXXX")
LINK=
LISTEN=

stop_children() {
    [ -n "$LINK" ] && kill "$LINK" 2>/dev/null || true
    [ -n "$LISTEN" ] && kill "$LISTEN" 2>/dev/null || true
    LINK=
    LISTEN=
}
trap stop_children EXIT
trap 'stop_children; exit 130' INT TERM

fail() {
    echo "test-e2e: FAIL: $*" >&2
    stop_children
    for f in "$W"/*.err; do [ -f "$f" ] && sed "s|^|  $(basename "$f"): |" "$f" >&2; done
    echo "test-e2e: the run's files are in $W" >&2
    exit 1
}

start_link() {
    : > "$W/link.out"
    "$E/ptylink" "$W/ttyA" "$W/ttyB" "$@" > "$W/link.out" 2> "$W/link.err" &
    LINK=$!
    i=0
    while ! grep -q ready "$W/link.out"; do
        i=$((i + 1))
        [ $i -gt 100 ] && fail "ptylink did not start"
        sleep 0.05
    done
}

# stop_link: cuts the link at once (the listener is done). drain_link: cuts it once the relay
# has passed on what the sender wrote and the listener has read it (ptylink, SIGUSR1).
stop_link() {
    kill "$LINK"
    wait "$LINK" || true
    LINK=
}
drain_link() {
    kill -USR1 "$LINK"
    wait "$LINK" || true
    LINK=
}

# start_listen OUT.fap [IDLE [OPTION...]]: listens on ttyB until the line has been idle for
# IDLE s (3), or until an OPTION such as --frames N stops it.
start_listen() {
    out=$1
    idle=${2:-3}
    [ $# -ge 2 ] && shift 2 || shift $#
    timeout 60 "$B/pepfap" listen "$W/ttyB" --baud 115200 --timeout "$idle" -o "$out" "$@" 2> "$W/listen.err" &
    LISTEN=$!
}

wait_listen() {
    wait "$LISTEN" || fail "pepfap listen failed"
    LISTEN=
    grep '^pepfap listen: frames' "$W/listen.err" | sed 's/^/  /'
}

# field NAME: the number after NAME in the listener's summary.
field() {
    sed -n "s/^pepfap listen: frames.* $1 \([0-9]*\).*/\1/p" "$W/listen.err"
}

send() {
    timeout 60 "$B/serial_demo" "$W/ttyA" --baud 115200 --fast "$@" 2> "$W/send.err" || fail "serial_demo $*"
}

echo "== e2e 1: pty pair at 115200 baud, clean line, sender restarted"
start_link --baud 115200
start_listen "$W/got1.fap" 10 --ends 2
send --dump "$W/sent1a.fap"
send --frames 60 --dump "$W/sent1b.fap"
wait_listen
stop_link
"$E/fapcheck" "$W/got1.fap" "$W/sent1a.fap" "$W/sent1b.fap" --expect-all || fail "clean link: frames differ"
[ "$(field errors)" = 0 ] || fail "clean link: the listener counted errors"
[ "$(field end_codes)" = 2 ] || fail "clean link: expected 2 end codes (one per sender run)"

echo "== e2e 1b: the link goes away (both ptys closed) and comes back; listen reopens the device"
# The listener stops when it has all 50 + 40 frames; the idle bound only ends a failing run
# (frames lost), and must outlast a slow pty teardown on a loaded machine.
start_link --baud 115200
start_listen "$W/got1b.fap" 20 --frames 90
send --frames 50 --dump "$W/sent1c.fap"
drain_link
start_link --baud 115200
send --frames 40 --dump "$W/sent1d.fap"
wait_listen
stop_link
"$E/fapcheck" "$W/got1b.fap" "$W/sent1c.fap" "$W/sent1d.fap" --expect-all || fail "reconnect: frames differ"
[ "$(field disconnects)" -ge 1 ] || fail "reconnect: the listener saw no disconnect"

echo "== e2e 2: faults on the line, intra-only (every frame intra)"
start_link --baud 115200 --flip 1e-4 --drop 5e-5 --dup 5e-5 --cut 3e-5:30 --seed 11 --clean 1500
start_listen "$W/got2.fap" 3 --ends 1
send --dump "$W/sent2.fap"
wait_listen
stop_link
sed 's/^/  /' "$W/link.err"
"$E/fapcheck" "$W/got2.fap" "$W/sent2.fap" --max-gap 6 || fail "intra-only with faults"
[ "$(field errors)" -ge 1 ] || fail "faults were injected but the listener counted no error"
[ "$(field resyncs)" -ge 1 ] || fail "faults were injected but the listener counted no resync"

echo "== e2e 3: faults on the line, inter profile, intra every 25 frames"
# (the fitted fap_quant 8 link sends about 4.4 KB here: faults from byte 300 on)
start_link --baud 115200 --flip 1e-4 --drop 1e-5 --dup 1e-5 --seed 5 --clean 300
start_listen "$W/got3.fap" 3 --ends 1
send --inter --intra-period 25 --dump "$W/sent3.fap"
wait_listen
stop_link
sed 's/^/  /' "$W/link.err"
# A fault costs the rest of its intra period (25 frames) plus the frame it hit; the decoder's
# start-code compaction (README, "The link") can cost one period more.
"$E/fapcheck" "$W/got3.fap" "$W/sent3.fap" --max-gap 52 || fail "inter with faults"
[ "$(field errors)" -ge 1 ] || fail "faults were injected but the listener counted no error"

echo "== e2e 4: pepfap servo on the received file"
"$B/pepfap" servo "$W/got1.fap" > "$W/servo.csv" || fail "pepfap servo"
[ "$(wc -l < "$W/servo.csv")" -eq "$(($(sed -n '1s/.* //p' "$W/got1.fap") + 1))" ] || fail "servo: one line per frame"
"$B/pepfap" servo "$W/got1.fap" --pca9685 > "$W/servo.pca" || fail "pepfap servo --pca9685"
grep -q '^init FE 79' "$W/servo.pca" || fail "servo --pca9685: no PRESCALE write"
# The map file format round-trips: the printed built-in map gives the same pulses.
"$B/pepfap" servo --print-map > "$W/face.map" || fail "pepfap servo --print-map"
"$B/pepfap" servo "$W/got1.fap" --map "$W/face.map" | cmp -s - "$W/servo.csv" || fail "servo --map of the printed map differs"
# The stream itself gives the same pulses as the received .fap.
"$B/serial_demo" --fast 2> /dev/null > "$W/demo.fba"
"$B/pepfap" servo "$W/sent1a.fap" > "$W/servo_a.csv"
"$B/pepfap" servo "$W/demo.fba" | cmp -s - "$W/servo_a.csv" || fail "servo of the .fba differs from servo of its .fap"

echo "== e2e 4b: the symmetric link shows the same face as both sides sent (decode, servo, render)"
"$B/serial_demo" --fast --no-integrity 2> /dev/null > "$W/sym.fba"
"$B/serial_demo" --fast --no-integrity --both-sides 2> /dev/null > "$W/both.fba"
[ "$(wc -c < "$W/sym.fba")" -lt "$(wc -c < "$W/both.fba")" ] || fail "symmetric mode: the stream is not shorter"
"$B/pepfap" decode "$W/sym.fba" -o "$W/sym.fap" 2> /dev/null || fail "decode of the symmetric stream"
"$B/pepfap" decode "$W/both.fba" -o "$W/both.fap" 2> /dev/null || fail "decode of the both-sides stream"
tail -n +2 "$W/sym.fap" > "$W/sym.body"  # line 1 names the file
tail -n +2 "$W/both.fap" > "$W/both.body"
cmp -s "$W/sym.body" "$W/both.body" || fail "symmetric mode: decoded frames differ"
"$B/pepfap" servo "$W/sym.fap" > "$W/sym.csv" && "$B/pepfap" servo "$W/both.fap" > "$W/both.csv" || fail "pepfap servo"
cmp -s "$W/sym.csv" "$W/both.csv" || fail "symmetric mode: servo pulses differ"
"$B/pepfap" render "$W/sym.fba" --frame 150 -o "$W/sym.svg" 2> /dev/null && "$B/pepfap" render "$W/both.fba" --frame 150 -o "$W/both.svg" 2> /dev/null || fail "pepfap render"
cmp -s "$W/sym.svg" "$W/both.svg" || fail "symmetric mode: render differs"
echo "  $(wc -c < "$W/sym.fba") bytes symmetric, $(wc -c < "$W/both.fba") both sides: same frames, pulses, picture"

echo "== e2e 5: command lines"
"$B/pepfap" listen --help > /dev/null || fail "listen --help"
"$B/pepfap" servo --help > /dev/null || fail "servo --help"
"$B/serial_demo" --help > /dev/null || fail "serial_demo --help"
for bad in "listen" "listen - --baud 12345" "listen - --frames 0" "listen - --ends x" "listen - --bogus" "servo" "servo x --bogus"; do
    # shellcheck disable=SC2086
    set +e; "$B/pepfap" $bad > /dev/null 2> "$W/usage.err"; rc=$?; set -e
    [ $rc -eq 2 ] || fail "pepfap $bad: exit $rc, expected 2"
    [ "$(wc -l < "$W/usage.err")" -eq 1 ] || fail "pepfap $bad: the usage error is not one line"
done
set +e; "$B/pepfap" listen /nonexistent/tty 2> "$W/usage.err"; rc=$?; set -e
[ $rc -eq 1 ] && grep -q '^pepfap listen: cannot open /nonexistent/tty: ' "$W/usage.err" ||
    fail "listen on a missing device: exit $rc, expected 1 and a message naming it"
set +e; timeout 10 "$B/pepfap" listen "$W" 2> "$W/usage.err"; rc=$?; set -e
[ $rc -eq 1 ] || fail "listen on a directory: exit $rc, expected 1"
set +e; "$B/pepfap" servo "$W" > /dev/null 2>&1; rc=$?; set -e
[ $rc -eq 1 ] || fail "servo on a directory: exit $rc, expected 1"
set +e; "$B/pepfap" servo - < /dev/null > /dev/null 2>&1; rc=$?; set -e
[ $rc -eq 1 ] || fail "servo on an empty input: exit $rc, expected 1"
set +e; timeout 10 "$B/pepfap" listen - -o "$W/no/such/dir.fap" < "$W/demo.fba" 2> /dev/null; rc=$?; set -e
[ $rc -eq 1 ] || fail "listen with an unwritable -o: exit $rc, expected 1"
# A regular file as DEVICE is read once, like stdin (it is not reopened as a vanished tty).
timeout 10 "$B/pepfap" listen "$W/demo.fba" --quiet -o "$W/from_file.fap" || fail "listen FILE"
timeout 10 "$B/pepfap" listen - --quiet -o "$W/from_stdin.fap" < "$W/demo.fba" || fail "listen - < FILE"
cmp -s "$W/from_file.fap" "$W/from_stdin.fap" || fail "listen FILE and listen - < FILE differ"
"$E/fapcheck" "$W/from_file.fap" "$W/sent1a.fap" --expect-all || fail "listen FILE: frames differ"
set +e; "$B/serial_demo" --fast --script /nonexistent > /dev/null 2>&1; rc=$?; set -e
[ $rc -eq 1 ] || fail "serial_demo with a missing script: exit $rc, expected 1"
printf 'neutral in 0.1\nexpr joy 2\n' > "$W/bad.script"
set +e; "$B/serial_demo" --fast --script "$W/bad.script" > /dev/null 2> "$W/script.err"; rc=$?; set -e
[ $rc -eq 1 ] && grep -q 'bad.script:2:' "$W/script.err" || fail "serial_demo: a bad script line is reported with its number"

# faultsim ARGS...: runs it, indents its report, fails the test if it fails.
faultsim() {
    timeout 60 "$E/faultsim" "$@" > "$W/faultsim.out" 2> "$W/faultsim.err" || {
        cat "$W/faultsim.out" >&2
        fail "faultsim $*"
    }
    sed 's/^/  /' "$W/faultsim.out"
}

echo "== e2e 6: fault measurement (faultsim), CRC-16 on: checked"
for p in "--flip 1e-4" "--flip 1e-3" "--drop 1e-3 --dup 1e-3" "--cut 1e-4:40"; do
    # shellcheck disable=SC2086
    faultsim --strict --frames 1380 --runs 2 $p
    # shellcheck disable=SC2086
    faultsim --strict --inter --intra-period 25 --frames 1380 --runs 2 $p
done
echo "== e2e 6b: the demo link (faultsim --link: q 8, fitted tables every 50 frames, symmetric): no"
echo "   corrupted frame passed on, no value out of range, no servo violation (checked); lost frames reported"
for p in "--flip 1e-4" "--flip 1e-3" "--drop 1e-3 --dup 1e-3" "--cut 1e-4:40"; do
    # shellcheck disable=SC2086
    faultsim --link --frames 1380 --runs 2 $p
    grep -q "corrupted frames passed on 0;" "$W/faultsim.out" || fail "faultsim --link $p: corrupted frames passed on"
    grep -q "values out of range 0; servo limit/slew violations 0" "$W/faultsim.out" || fail "faultsim --link $p: range or servo"
done
echo "== e2e 7: fault measurement without the integrity field (reported, not checked)"
for p in "--flip 1e-4" "--flip 1e-3"; do
    # shellcheck disable=SC2086
    faultsim --no-integrity --frames 1380 --runs 2 $p
    # shellcheck disable=SC2086
    faultsim --no-integrity --inter --intra-period 25 --frames 1380 --runs 2 $p
done
rm -rf "$W"
echo "test-e2e: all passed"
