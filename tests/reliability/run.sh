#!/usr/bin/env bash
# SPDX-License-Identifier: Zlib
# The host tool's reliability matrix (issue 14): every subcommand against bad inputs and bad
# outputs. Each case asserts: the exit status (1 for a failure while working, 2 for a usage
# error), a clear message on stderr (at most 3 lines, the last naming the command), no signal
# and no sanitizer report, no hang (a time limit per run), and that a file that existed at the -o
# path is byte for byte as it was, with no temporary file left beside it.
# Also: stdout that is full (/dev/full: exit 1, one message) or a pipe nobody reads (SIGPIPE as
# for cat; with SIGPIPE ignored: exit 1 and nothing on stderr), an output that is the input by
# another name (a hard link), the errno text for a directory and a closed stdin, a FIFO nobody
# writes with --timeout 1 (back within 5 s).
# Usage: run.sh BUILD [SUBCOMMAND...]    (PEPFAP=path: the binary to test, e.g. a sanitizer build)
set -uo pipefail
B=$1; shift
P=${PEPFAP:-$(cd "$B" && pwd)/pepfap}
W=$B/reliability; rm -rf "$W"; mkdir -p "$W"; W=$(cd "$W" && pwd)
LIMIT=20
pass=0; fail=0
ok()  { pass=$((pass + 1)); }
bad() { echo "FAIL $*"; fail=$((fail + 1)); }

# ---- inputs ----
printf '2.1 good 25 1\n' > "$W/good.fap"
printf '0 0 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n0 300\n' >> "$W/good.fap"
"$P" encode "$W/good.fap" -o "$W/good.fba" 2> /dev/null
# a source whose output is larger than the 512-byte file size limit of the full-disk cases (which
# stderr, a file here too, must stay under)
BIG=$(cd "$(dirname "$0")/../.." && pwd)/ref/data/fap/xface/joy.fap
"$P" encode "$BIG" -o "$W/big.fba" 2> /dev/null
: > "$W/empty"
head -c 4096 /dev/urandom > "$W/binary"
awk 'BEGIN { printf "2.1 x 25 1\n"; for (i = 0; i < 300000; i++) printf "1 "; printf "\n" }' > "$W/hugeline.fap"
printf '2.1 x 25 1\n0 0 1\0 0\n0 300\n' > "$W/nul.fap"
printf '2.1 x 25 1\n0 0 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n0 nan\n' > "$W/nan.fap"
sed 's/0 nan/0 inf/' "$W/nan.fap" > "$W/inf.fap"
sed 's/0 nan/0 99999999999999999999/' "$W/nan.fap" > "$W/huge.fap"
printf '2.1 x 25 3\n0 0 1\n0 300\n' > "$W/shortmask.fap"
printf '2.1 x 25 1\n' > "$W/longmask.fap"; for i in $(seq 1 90); do printf '1 ' >> "$W/longmask.fap"; done; printf '\n0 1\n' >> "$W/longmask.fap"
printf '2.1 x 25 5\n0 0 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n0 1 2 3\n' > "$W/counts.fap"
head -c 1000000 /dev/zero > "$W/zeros.fba"
mkdir -p "$W/dir" "$W/ro"

# run NAME EXPECT_RC OUTFILE -- ARGS...   (OUTFILE: a path whose old content must survive, or -)
#   MSG=REGEX run ...     the last line on stderr must match REGEX too
#   STDIN=closed run ...  stdin closed instead of /dev/null
run() {
    local name=$1 want=$2 keep=$3; shift 4
    local before="" rc
    if [ "$keep" != - ] && [ -f "$keep" ]; then before=$(sha256sum < "$keep"); fi
    if [ "${STDIN:-}" = closed ]; then
        timeout -s KILL $LIMIT "$@" > "$W/out" 2> "$W/err" <&-
    else
        timeout -s KILL $LIMIT "$@" > "$W/out" 2> "$W/err" < /dev/null
    fi
    rc=$?
    if [ $rc -ge 124 ]; then
        [ "$keep" != - ] && rm -f "$(dirname "$keep")"/."$(basename "$keep")".*
        bad "$name: killed or hung (status $rc): $*"; return; fi
    if grep -q 'Sanitizer\|runtime error\|LeakSanitizer' "$W/err"; then bad "$name: sanitizer report"; return; fi
    if [ "$rc" != "$want" ]; then bad "$name: exit $rc, want $want: $* :: $(tail -1 "$W/err")"; return; fi
    if [ "$want" != 0 ]; then
        local n; n=$(wc -l < "$W/err")
        if [ "$n" -lt 1 ] || [ "$n" -gt 3 ]; then bad "$name: $n lines on stderr: $*"; return; fi
        tail -1 "$W/err" | grep -q '^pepfap\|^<stdin>\|^/' || { bad "$name: unclear message: $(tail -1 "$W/err")"; return; }
        if [ -n "${MSG:-}" ] && ! grep -q -- "$MSG" "$W/err"; then
            bad "$name: no '$MSG' in the message: $(tail -1 "$W/err")"; return; fi
    fi
    if [ -n "$before" ] && [ "$want" != 0 ] && [ "$(sha256sum < "$keep")" != "$before" ]; then
        bad "$name: $keep changed: $*"; return; fi
    if [ "$keep" != - ] && ls "$(dirname "$keep")"/."$(basename "$keep")".* > /dev/null 2>&1; then
        rm -f "$(dirname "$keep")"/."$(basename "$keep")".* # one failure, not every case after it
        bad "$name: a temporary file was left beside $keep"; return; fi
    ok
}

# stdout_cases NAME ARGS...: the command writing to stdout: /dev/full is exit 1, the last line
# on stderr naming the problem; a pipe whose reader is gone ends it by SIGPIPE (as cat), or,
# with SIGPIPE ignored, exit 1 with no word about the pipe on stderr (a summary may stay).
stdout_cases() {
    local name=$1 rc n; shift
    if [ -w /dev/full ]; then
        timeout -s KILL $LIMIT "$@" > /dev/full 2> "$W/err" < /dev/null; rc=$?
        n=$(wc -l < "$W/err")
        if [ $rc != 1 ] || ! tail -1 "$W/err" | grep -q '^pepfap.*No space left on device'; then
            bad "$name: stdout /dev/full: exit $rc, $n lines: $(tail -1 "$W/err")"; else ok; fi
    fi
    for sig in dfl ign; do
        timeout -s KILL $LIMIT python3 -c '
import os, signal, sys
r, w = os.pipe(); os.close(r)            # a reader that is already gone
signal.signal(signal.SIGPIPE, signal.SIG_DFL if sys.argv[1] == "dfl" else signal.SIG_IGN)
os.dup2(w, 1); os.close(w)
os.execv(sys.argv[2], sys.argv[2:])' $sig "$@" 2> "$W/err" < /dev/null; rc=$?
        if [ $sig = dfl ] && [ $rc != $((128 + 13)) ]; then
            bad "$name: closed pipe: status $rc, want SIGPIPE ($((128 + 13)))"
        elif [ $sig = ign ] && [ $rc != 1 ]; then
            bad "$name: closed pipe, SIGPIPE ignored: exit $rc, want 1"
        elif grep -qi 'broken pipe\|write error\|cannot write' "$W/err"; then
            bad "$name: closed pipe ($sig): noise on stderr: $(grep -i 'pipe\|write' "$W/err" | head -1)"
        else ok; fi
    done
}

reset_keep() { printf 'precious\n' > "$W/keep"; }

# every subcommand that reads a .fap / stream file and writes -o
cmds=${*:-encode decode servo render fit fap info listen view editor options}
for c in $cmds; do
    case $c in
    encode|servo|render|fit|decode)
        inputs="empty binary hugeline.fap nul.fap nan.fap inf.fap huge.fap shortmask.fap longmask.fap counts.fap zeros.fba"
        [ $c = decode ] && inputs="empty binary zeros.fba good.fap"
        for i in $inputs; do reset_keep; run "$c $i" 1 "$W/keep" -- "$P" $c "$W/$i" -o "$W/keep"; done
        reset_keep; MSG='No such file' run "$c missing" 1 "$W/keep" -- "$P" $c "$W/nope.fap" -o "$W/keep"
        reset_keep; MSG='Is a directory' run "$c directory input" 1 "$W/keep" -- "$P" $c "$W/dir" -o "$W/keep"
        reset_keep; run "$c empty stdin" 1 "$W/keep" -- "$P" $c - -o "$W/keep"
        reset_keep; STDIN=closed MSG='stdin is closed' run "$c closed stdin" 1 "$W/keep" -- "$P" $c - -o "$W/keep"
        src=good.fap; [ $c = decode ] && src=good.fba
        reset_keep; run "$c output is a directory" 1 - -- "$P" $c "$W/$src" -o "$W/dir"
        reset_keep; run "$c output = input" 2 - -- "$P" $c "$W/keep" -o "$W/keep"
        reset_keep; rm -f "$W/keep2"; ln "$W/keep" "$W/keep2"
        run "$c output = input by another name (hard link)" 2 "$W/keep" -- "$P" $c "$W/keep2" -o "$W/keep"
        rm -f "$W/keep2"
        reset_keep; cp "$W/$src" "$W/src.copy"
        run "$c output = input, the input untouched" 2 "$W/src.copy" -- "$P" $c "$W/src.copy" -o "$W/src.copy"
        reset_keep; MSG='No such file' run "$c unwritable output" 1 - -- "$P" $c "$W/$src" -o "$W/nodir/x"
        if [ "$(id -u)" != 0 ]; then
            chmod 500 "$W/ro"; MSG='Permission denied' run "$c read-only folder" 1 - -- "$P" $c "$W/$src" -o "$W/ro/x"; fi
        big=$BIG; [ $c = decode ] && big=$W/big.fba
        reset_keep; run "$c full disk (RLIMIT_FSIZE)" 1 "$W/keep" -- bash -c "ulimit -f 1; exec \"$P\" $c \"$big\" -o \"$W/keep\""
        reset_keep; run "$c unknown option" 2 "$W/keep" -- "$P" $c "$W/$src" --bogus -o "$W/keep"
        reset_keep; run "$c good" 0 - -- "$P" $c "$W/$src" -o "$W/keep"
        "$P" $c "$W/$src" -o - > "$W/good.stdout" 2> /dev/null
        if cmp -s "$W/keep" "$W/good.stdout"; then ok; else bad "$c good: -o FILE differs from -o -"; fi
        q=""; [ $c = fit ] && q=--quiet
        stdout_cases "$c to stdout" "$P" $c "$big" $q -o -
        ;;
    fap)
        reset_keep; run "fap bad preset" 2 "$W/keep" -- "$P" fap --preset nosuch -o "$W/keep"
        reset_keep; run "fap pep out of range" 2 "$W/keep" -- "$P" fap --pep 1.1=2 -o "$W/keep"
        reset_keep; run "fap pep nan" 2 "$W/keep" -- "$P" fap --pep 1.1=nan -o "$W/keep"
        reset_keep; run "fap pep inf" 2 "$W/keep" -- "$P" fap --pep 1.1=inf -o "$W/keep"
        reset_keep; run "fap pep junk" 2 "$W/keep" -- "$P" fap --pep 1.1=0.5x -o "$W/keep"
        reset_keep; MSG='No such file' run "fap track missing" 1 "$W/keep" -- "$P" fap --track "$W/nope" -o "$W/keep"
        reset_keep; run "fap track not a track" 1 "$W/keep" -- "$P" fap --track "$W/good.fap" -o "$W/keep"
        reset_keep; run "fap track = output" 2 "$W/keep" -- "$P" fap --track "$W/keep" -o "$W/keep"
        reset_keep; run "fap full disk" 1 "$W/keep" -- bash -c "ulimit -f 1; exec \"$P\" fap --preset joy --table -o \"$W/keep\""
        reset_keep; run "fap to a directory" 1 - -- "$P" fap --preset joy -o "$W/dir"
        reset_keep; run "fap unknown option" 2 "$W/keep" -- "$P" fap --bogus -o "$W/keep"
        stdout_cases "fap to stdout" "$P" fap --preset joy --table
        ;;
    editor)
        reset_keep; run "editor full disk" 1 "$W/keep" -- bash -c "ulimit -f 1; exec \"$P\" editor -o \"$W/keep\""
        reset_keep; run "editor to a directory" 1 - -- "$P" editor -o "$W/dir"
        reset_keep; run "editor unwritable" 1 - -- "$P" editor -o "$W/nodir/x"
        reset_keep; run "editor unknown option" 2 "$W/keep" -- "$P" editor --bogus -o "$W/keep"
        stdout_cases "editor to stdout" "$P" editor -o -
        ;;
    info)
        for i in empty binary zeros.fba good.fap; do run "info $i" 1 - -- "$P" info "$W/$i"; done
        MSG='Is a directory' run "info directory" 1 - -- "$P" info "$W/dir"
        MSG='No such file' run "info missing" 1 - -- "$P" info "$W/nope"
        STDIN=closed MSG='stdin is closed' run "info closed stdin" 1 - -- "$P" info -
        run "info unknown option" 2 - -- "$P" info "$W/good.fba" --bogus
        stdout_cases "info to stdout" "$P" info "$W/big.fba"
        ;;
    listen|view)
        x=""; [ $c = view ] && x="--port 0 --now --linger 0.001"
        for v in -1 0 x 1x +1 " 1" 99999999999999999999999; do
            run "$c --frames '$v'" 2 - -- "$P" $c "$W/good.fba" --frames "$v" --no-integrity $x
            run "$c --ends '$v'" 2 - -- "$P" $c "$W/good.fba" --ends "$v" --no-integrity $x
        done
        for v in 0 -1 nan inf 1e3 x 1s; do
            run "$c --timeout '$v'" 2 - -- "$P" $c "$W/good.fba" --timeout "$v" --no-integrity $x
        done
        for v in -1 12345 x 115200x; do
            run "$c --baud '$v'" 2 - -- "$P" $c "$W/good.fba" --baud "$v" --no-integrity $x
        done
        run "$c unknown option" 2 - -- "$P" $c "$W/good.fba" --bogus $x
        rm -f "$W/fifo"; mkfifo "$W/fifo"
        t0=$(date +%s%N)
        reset_keep; run "$c FIFO nobody writes, --timeout 1" 1 "$W/keep" -- "$P" $c "$W/fifo" --timeout 1 --no-integrity --quiet -o "$W/keep" $x
        ms=$(( ($(date +%s%N) - t0) / 1000000 ))
        if [ $ms -gt 5000 ]; then bad "$c FIFO --timeout 1 took $ms ms"; else ok; fi
        cp "$W/good.fba" "$W/cap.fba"
        run "$c -o = the capture" 2 "$W/cap.fba" -- "$P" $c "$W/cap.fba" -o "$W/cap.fba" --no-integrity $x
        inputs="empty binary zeros.fba"; [ $c = listen ] && inputs="$inputs good.fap"
        for i in $inputs; do
            reset_keep; run "$c $i" 1 "$W/keep" -- "$P" $c "$W/$i" --no-integrity --quiet -o "$W/keep" $x; done
        reset_keep; MSG='No such file' run "$c missing" 1 "$W/keep" -- "$P" $c "$W/nope" -o "$W/keep" $x
        reset_keep; MSG='Is a directory' run "$c directory input" 1 "$W/keep" -- "$P" $c "$W/dir" -o "$W/keep" $x
        reset_keep; STDIN=closed run "$c closed stdin" 1 "$W/keep" -- "$P" $c - --quiet -o "$W/keep" $x
        reset_keep; run "$c output is a directory" 1 - -- "$P" $c "$W/good.fba" --no-integrity -o "$W/dir" $x
        reset_keep; run "$c unwritable output" 1 - -- "$P" $c "$W/good.fba" --no-integrity -o "$W/nodir/x" $x
        reset_keep; run "$c full disk (RLIMIT_FSIZE)" 1 "$W/keep" -- bash -c "ulimit -f 1; exec \"$P\" $c \"$W/big.fba\" --no-integrity --quiet -o \"$W/keep\" $x"
        reset_keep; run "$c good" 0 - -- "$P" $c "$W/good.fba" --no-integrity --quiet -o "$W/keep" $x
        [ $c = listen ] && stdout_cases "listen --print to stdout" "$P" listen "$W/big.fba" --no-integrity --quiet --print
        ;;
    options) # numeric options of the writers: one strict parser, a usage error (2) for anything else
        for v in -1 +1 " 1" 1x 0x10 1e1 nan inf 99999999999999999999; do
            reset_keep; run "encode --quant '$v'" 2 "$W/keep" -- "$P" encode "$W/good.fap" --quant "$v" -o "$W/keep"
            reset_keep; run "encode --fps '$v'" 2 "$W/keep" -- "$P" encode "$W/good.fap" --fps "$v" -o "$W/keep"
            reset_keep; run "encode --intra-period '$v'" 2 "$W/keep" -- "$P" encode "$W/good.fap" --intra-period "$v" -o "$W/keep"
            reset_keep; run "render --every '$v'" 2 "$W/keep" -- "$P" render "$W/good.fap" --every "$v" -o "$W/keep"
            reset_keep; run "render --fps '$v'" 2 "$W/keep" -- "$P" render "$W/good.fap" --fps "$v" -o "$W/keep"
            run "calibrate --rounds '$v'" 2 - -- "$P" calibrate "$W/good.fap" --rounds "$v" -o "$W/dir"
        done
        reset_keep; run "encode --quant 32" 2 "$W/keep" -- "$P" encode "$W/good.fap" --quant 32 -o "$W/keep"
        reset_keep; run "encode --fps 0" 2 "$W/keep" -- "$P" encode "$W/good.fap" --fps 0 -o "$W/keep"
        reset_keep; run "encode --fps 256" 2 "$W/keep" -- "$P" encode "$W/good.fap" --fps 256 -o "$W/keep"
        reset_keep; run "encode --intra-period 65536" 2 "$W/keep" -- "$P" encode "$W/good.fap" --intra-period 65536 -o "$W/keep"
        reset_keep; run "encode --inter-range 0" 2 "$W/keep" -- "$P" encode "$W/good.fap" --inter-range 0 -o "$W/keep"
        reset_keep; run "render --columns 65" 2 "$W/keep" -- "$P" render "$W/good.fap" --sheet --columns 65 -o "$W/keep"
        reset_keep; run "render --yaw 181" 2 "$W/keep" -- "$P" render "$W/good.fap" --3d --yaw 181 -o "$W/keep"
        reset_keep; run "render --yaw -181" 2 "$W/keep" -- "$P" render "$W/good.fap" --3d --yaw -181 -o "$W/keep"
        reset_keep; run "render --scale 0" 2 "$W/keep" -- "$P" render "$W/good.fap" --scale 0 -o "$W/keep"
        reset_keep; run "render --yaw -30 (good)" 0 - -- "$P" render "$W/good.fap" --3d --yaw -30 -o "$W/keep"
        reset_keep; run "servo --map missing" 1 "$W/keep" -- "$P" servo "$W/good.fap" --map "$W/nope" -o "$W/keep"
        printf 'jaw 1500 1000 2000 +1 -1 65536 10 3:1\n' > "$W/bad.map"
        reset_keep; run "servo --map with a negative gain" 1 "$W/keep" -- "$P" servo "$W/good.fap" --map "$W/bad.map" -o "$W/keep"
        ;;
    esac
done
echo "reliability: $pass passed, $fail failed"
[ $fail = 0 ]
