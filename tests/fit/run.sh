#!/usr/bin/env bash
# SPDX-License-Identifier: Zlib
# pepfap fit end to end (issue 17): every shared .fap file is fitted to a PEP track, and the
# track plays through `pepfap fap --track`, `encode` (then `decode`), `render` and the serial
# demo with the same number of frames; the CLI's errors and exit codes; the track file is
# only replaced when the run succeeds. Usage: run.sh BUILD SHARED
set -euo pipefail
B=$1; SHARED=$2; T=$B/fit-test; P=$B/pepfap
rm -rf "$T"; mkdir -p "$T"
pass=0; fail=0
ok()  { echo "ok   $*"; pass=$((pass + 1)); }
bad() { echo "FAIL $*"; fail=$((fail + 1)); }
frames_of_fap() { awk 'NR == 1 { print $NF }' "$1"; }

for f in "$SHARED"/data/fap/*/*.fap; do
    n=$(basename "$f" .fap); d=$(basename "$(dirname "$f")")
    out=$T/$d-$n.pep
    if ! "$P" fit "$f" -o "$out" --quiet > "$T/$d-$n.report" 2> "$T/$d-$n.err"; then
        bad "fit $d/$n: $(head -1 "$T/$d-$n.err")"; continue
    fi
    want=$("$P" fap --track "$out" | awk 'NR == 1 { print $NF }')
    src=$(awk '/frames,/ { print $2; exit }' "$T/$d-$n.report")
    lines=$(grep -c '^frame ' "$out")
    [ "$lines" = "$src" ] && [ "$want" = "$src" ] || { bad "$d/$n: $src source frames, $lines track lines, fap --track $want"; continue; }
    "$P" encode "$out" -o "$T/$d-$n.fba" 2> "$T/enc.err" || { bad "encode $d/$n: $(cat "$T/enc.err")"; continue; }
    "$P" decode "$T/$d-$n.fba" -o "$T/$d-$n.back.fap" 2> /dev/null || { bad "decode $d/$n"; continue; }
    got=$(frames_of_fap "$T/$d-$n.back.fap")
    [ "$got" = "$src" ] || { bad "$d/$n: encode -> decode gives $got frames, not $src"; continue; }
    "$P" render "$out" --html -o "$T/$d-$n.html" 2> /dev/null && [ -s "$T/$d-$n.html" ] || { bad "render $d/$n"; continue; }
    "$B/serial_demo" - --script "$out" --fast --dump "$T/$d-$n.demo.fap" > "$T/$d-$n.demo.fba" 2> /dev/null \
        || { bad "serial_demo --script $d/$n"; continue; }
    got=$(frames_of_fap "$T/$d-$n.demo.fap")
    [ "$got" = "$src" ] || { bad "$d/$n: the serial demo played $got frames, not $src"; continue; }
    err=$(sed -n 's/^mean reconstruction error over the PEP-driven FAPs: \([0-9.]*\) FAP units (\([0-9.]*\) %.*/\1 \2/p' "$T/$d-$n.report")
    ok "$d/$n: $src frames fitted (mean error $err % of range) and played by fap, encode+decode, render, serial_demo"
    echo "$d/$n $src $err" >> "$T/summary"
done

# The CLI: usage errors exit 2, failures 1 and leave an existing output as it was.
echo "precious" > "$T/keep.pep"
set +e
"$P" fit > /dev/null 2>&1; r1=$?
"$P" fit a b > /dev/null 2>&1; r2=$?
"$P" fit --smooth -1 x.fap > /dev/null 2>&1; r3=$?
"$P" fit "$T/keep.pep" -o "$T/keep.pep" > /dev/null 2>&1; r4=$?
"$P" fit "$T/missing.fap" -o "$T/keep.pep" > /dev/null 2> "$T/missing.err"; r5=$?
printf '2.1 x 25 1\nnot a mask\n' > "$T/broken.fap"
"$P" fit "$T/broken.fap" -o "$T/keep.pep" > /dev/null 2>&1; r6=$?
"$P" fit "$SHARED/data/fap/xface/joy.fap" -o "$T/nodir/x.pep" > /dev/null 2>&1; r7=$?
set -e
[ "$r1 $r2 $r3 $r4" = "2 2 2 2" ] && ok "usage errors exit 2 (no input, two inputs, --smooth -1, output = input)" \
    || bad "usage exits: $r1 $r2 $r3 $r4"
[ "$r5 $r6 $r7" = "1 1 1" ] && grep -q 'missing.fap: cannot open' "$T/missing.err" \
    && ok "a missing or broken input and an unwritable output exit 1 with the file named" || bad "failure exits: $r5 $r6 $r7"
[ "$(cat "$T/keep.pep")" = precious ] && ! ls "$T"/keep.pep.tmp.* > /dev/null 2>&1 \
    && ok "failed runs leave the existing output as it was, no temporary file behind" || bad "keep.pep changed"
# stdin and stdout
v=$("$P" fap --preset joy | "$P" fit - 2> /dev/null | awk '/^frame/ { print $2 }')
awk -v v="$v" 'BEGIN { d = v - 0.78; exit !(d < 1 / 256 && d > -1 / 256) }' \
    && ok "stdin to stdout: joy's PEP 1.1 (Table 4: 0.78) comes back as $v" || bad "fit - (stdin) to stdout: 1.1 = '$v'"
echo "fit: $pass passed, $fail failed"
[ "$fail" = 0 ]
