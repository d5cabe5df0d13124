#!/bin/sh
# SPDX-License-Identifier: Zlib
# Runs the host bench program under callgrind (one dump per measured call) and prints
# RESULT lines (instructions: n, sum, min, max per sequence and probe) plus its CHECK line.
name=$1 prog=$2
command -v valgrind >/dev/null || { echo "FAIL target=$name valgrind not installed"; exit 0; }
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
valgrind --tool=callgrind --collect-atstart=no --dump-instr=no --compress-strings=no \
    --combine-dumps=yes --callgrind-out-file="$tmp/cg.out" "$prog" > "$tmp/out" 2> "$tmp/err"
grep -q 'BENCH end' "$tmp/out" || { echo "FAIL target=$name valgrind run failed"; tail -5 "$tmp/err" >&2; exit 0; }
sed -n "s/^\(CHECK\|NOTE\|ENCBITS\) /\1 target=$name /p" "$tmp/out"
awk -v target="$name" '
/^desc: Trigger: Client Request: / { what = $5 }
/^summary: / && what != "" {
    c = $2; k = what; what = ""
    n[k]++; sum[k] += c
    if (!(k in mx) || c > mx[k]) mx[k] = c
    if (!(k in mn) || c < mn[k]) mn[k] = c
}
END {
    for (k in n) {
        split(k, p, "/")
        printf "RESULT target=%s unit=instructions seq=%s probe=%s n=%d sum=%.0f min=%.0f max=%.0f\n", target, p[1], p[2], n[k], sum[k], mn[k], mx[k]
    }
}' "$tmp/cg.out"
