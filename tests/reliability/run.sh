#!/usr/bin/env bash
# SPDX-License-Identifier: Zlib
# The host tool's reliability matrix (issue 14): every subcommand against bad inputs and bad
# outputs. Each case asserts: the exit status (1 for a failure while working, 2 for a usage
# error), a clear message on stderr (at most 3 lines, the last naming the command), no signal
# and no sanitizer report, no hang (a time limit per run), and that a file that existed at the -o
# path is byte for byte as it was, with no temporary file left beside it.
# Usage: run.sh BUILD [SUBCOMMAND...]
set -uo pipefail
B=$1; shift
P=$(cd "$B" && pwd)/pepfap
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
mkdir -p "$W/dir"

# run NAME EXPECT_RC OUTFILE -- ARGS...   (OUTFILE: a path whose old content must survive, or -)
run() {
    local name=$1 want=$2 keep=$3; shift 4
    local before="" rc
    if [ "$keep" != - ] && [ -f "$keep" ]; then before=$(sha256sum < "$keep"); fi
    timeout -s KILL $LIMIT "$@" > "$W/out" 2> "$W/err" < /dev/null
    rc=$?
    if [ $rc -ge 124 ]; then bad "$name: killed or hung (status $rc): $*"; return; fi
    if grep -q 'Sanitizer\|runtime error' "$W/err"; then bad "$name: sanitizer report"; return; fi
    if [ "$rc" != "$want" ]; then bad "$name: exit $rc, want $want: $* :: $(tail -1 "$W/err")"; return; fi
    if [ "$want" != 0 ]; then
        local n; n=$(wc -l < "$W/err")
        if [ "$n" -lt 1 ] || [ "$n" -gt 3 ]; then bad "$name: $n lines on stderr: $*"; return; fi
        tail -1 "$W/err" | grep -q '^pepfap\|^<stdin>\|^/' || { bad "$name: unclear message: $(tail -1 "$W/err")"; return; }
    fi
    if [ -n "$before" ] && [ "$want" != 0 ] && [ "$(sha256sum < "$keep")" != "$before" ]; then
        bad "$name: $keep changed: $*"; return; fi
    if [ "$keep" != - ] && ls "$(dirname "$keep")"/."$(basename "$keep")".* > /dev/null 2>&1; then
        bad "$name: a temporary file was left beside $keep"; return; fi
    ok
}

reset_keep() { printf 'precious\n' > "$W/keep"; }

# every subcommand that reads a .fap / stream file and writes -o
declare -A OUTARGS=( [encode]="" [decode]="" [servo]="" [render]="" [fit]="" [fap]="" )
cmds=${*:-encode decode servo render fit fap info listen editor}
for c in $cmds; do
    case $c in
    encode|servo|render|fit|decode)
        inputs="empty binary hugeline.fap nul.fap nan.fap inf.fap huge.fap shortmask.fap longmask.fap counts.fap zeros.fba"
        [ $c = decode ] && inputs="empty binary zeros.fba good.fap"
        for i in $inputs; do reset_keep; run "$c $i" 1 "$W/keep" -- "$P" $c "$W/$i" -o "$W/keep"; done
        reset_keep; run "$c missing" 1 "$W/keep" -- "$P" $c "$W/nope.fap" -o "$W/keep"
        reset_keep; run "$c directory input" 1 "$W/keep" -- "$P" $c "$W/dir" -o "$W/keep"
        reset_keep; run "$c closed stdin" 1 "$W/keep" -- "$P" $c - -o "$W/keep"
        src=good.fap; [ $c = decode ] && src=good.fba
        reset_keep; run "$c output is a directory" 1 - -- "$P" $c "$W/$src" -o "$W/dir"
        reset_keep; run "$c output = input" 2 - -- "$P" $c "$W/keep" -o "$W/keep"
        reset_keep; run "$c unwritable output" 1 - -- "$P" $c "$W/$src" -o "$W/nodir/x"
        big=$BIG; [ $c = decode ] && big=$W/big.fba
        reset_keep; run "$c full disk (RLIMIT_FSIZE)" 1 "$W/keep" -- bash -c "ulimit -f 1; exec \"$P\" $c \"$big\" -o \"$W/keep\""
        reset_keep; run "$c unknown option" 2 "$W/keep" -- "$P" $c "$W/$src" --bogus -o "$W/keep"
        reset_keep; run "$c good" 0 - -- "$P" $c "$W/$src" -o "$W/keep"
        ;;
    fap)
        reset_keep; run "fap bad preset" 2 "$W/keep" -- "$P" fap --preset nosuch -o "$W/keep"
        reset_keep; run "fap pep out of range" 2 "$W/keep" -- "$P" fap --pep 1.1=2 -o "$W/keep"
        reset_keep; run "fap pep nan" 2 "$W/keep" -- "$P" fap --pep 1.1=nan -o "$W/keep"
        reset_keep; run "fap track missing" 1 "$W/keep" -- "$P" fap --track "$W/nope" -o "$W/keep"
        reset_keep; run "fap track not a track" 1 "$W/keep" -- "$P" fap --track "$W/good.fap" -o "$W/keep"
        reset_keep; run "fap full disk" 1 "$W/keep" -- bash -c "ulimit -f 1; exec \"$P\" fap --preset joy --table -o \"$W/keep\""
        reset_keep; run "fap to a directory" 1 - -- "$P" fap --preset joy -o "$W/dir"
        ;;
    editor)
        reset_keep; run "editor full disk" 1 "$W/keep" -- bash -c "ulimit -f 1; exec \"$P\" editor -o \"$W/keep\""
        reset_keep; run "editor to a directory" 1 - -- "$P" editor -o "$W/dir"
        ;;
    info)
        for i in empty binary zeros.fba; do run "info $i" 1 - -- "$P" info "$W/$i"; done
        run "info directory" 1 - -- "$P" info "$W/dir"
        run "info missing" 1 - -- "$P" info "$W/nope"
        ;;
    listen)
        for v in -1 0 x 1x 99999999999999999999999; do
            run "listen --frames $v" 2 - -- "$P" listen "$W/good.fba" --frames "$v" --no-integrity
            run "listen --ends $v" 2 - -- "$P" listen "$W/good.fba" --ends "$v" --no-integrity
        done
        rm -f "$W/fifo"; mkfifo "$W/fifo"
        run "listen FIFO nobody writes, --timeout 1" 1 - -- "$P" listen "$W/fifo" --timeout 1 --no-integrity --quiet
        cp "$W/good.fba" "$W/cap.fba"
        run "listen -o = the capture" 2 "$W/cap.fba" -- "$P" listen "$W/cap.fba" -o "$W/cap.fba" --no-integrity
        ;;
    esac
done
echo "reliability: $pass passed, $fail failed"
[ $fail = 0 ]
