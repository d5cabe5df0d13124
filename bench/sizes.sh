#!/bin/sh
# SPDX-License-Identifier: Zlib
# Flash/RAM of the library for one target, and sizeof of each context.
#   sizes.sh TARGET FEATURES_H SIZE_TOOL NM_TOOL CC [CFLAGS...]
# Compiles every src/*.c with the target's flags, sums text/data/bss over the objects (what the
# whole library costs if everything is linked), and prints:
#   SIZE target=T what=library text=.. data=.. bss=.. flash=text+data ram=data+bss
#   SIZE target=T what=obj:NAME ...
#   SIZEOF target=T type=NAME bytes=N
target=$1 features=$2 size=$3 nm=$4; shift 4
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
for src in src/*.c; do
    "$@" -Iinclude -c "$src" -o "$tmp/$(basename "$src" .c).o" 2> "$tmp/err" ||
        { echo "FAIL target=$target compile $src"; sed 3q "$tmp/err" >&2; exit 0; }
done
"$size" "$tmp"/*.o | awk -v t="$target" 'NR > 1 {
    n = $6; sub(/.*\//, "", n); sub(/\.o$/, "", n)
    printf "SIZE target=%s what=obj:%s text=%d data=%d bss=%d flash=%d ram=%d\n", t, n, $1, $2, $3, $1 + $2, $2 + $3
    T += $1; D += $2; B += $3 }
    END { printf "SIZE target=%s what=library text=%d data=%d bss=%d flash=%d ram=%d\n", t, T, D, B, T + D, D + B }'
"$@" -Iinclude -include "$features" -c bench/sizeof_probe.c -o "$tmp/sizeof.o" 2> "$tmp/err" ||
    { echo "FAIL target=$target sizeof probe"; sed 3q "$tmp/err" >&2; exit 0; }
"$nm" -S "$tmp/sizeof.o" | awk -v t="$target" '
    function hex(s,   i, v) { v = 0; for (i = 1; i <= length(s); i++) v = v * 16 + index("0123456789abcdef", tolower(substr(s, i, 1))) - 1; return v }
    $4 ~ /^bench_sizeof_/ { printf "SIZEOF target=%s type=%s bytes=%d\n", t, substr($4, 14), hex($2) }'
