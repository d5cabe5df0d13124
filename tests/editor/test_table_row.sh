#!/usr/bin/env bash
# SPDX-License-Identifier: Zlib
# test-editor, part 2: a preset exported by the editor as a tables row compiles in after a rebuild.
#   test_table_row.sh OUT_DIR
# OUT_DIR holds what test_editor.py saved from the page: row.csv (the tables row) and row.fap (the
# page's .fap export of the same state). In a COPY of the source tree, the row goes into
# tables/expressions.csv, `make build/pepfap` regenerates the tables and rebuilds, and
# `pepfap fap --preset NAME` of that build must print row.fap byte for byte.
set -euo pipefail
out=$1
repo=$(pwd)
row=$(cat "$out/row.csv")
id=${row%%,*}
rest=${row#*,}
name=${rest%%,*}
tmp=$(mktemp -d "${TMPDIR:-/tmp}/pepfap-editor-rebuild.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
tar --exclude=./build --exclude=./.git -C "$repo" -cf - . | tar -x -C "$tmp"

# The row must be a NEW preset: the next id after the last row of tables/expressions.csv (8 for
# the shipped tables: neutral + Table 4's seven rows are ids 0..7), appended as it is.
next_id=$(grep -c -E '^[0-9]+,' "$tmp/tables/expressions.csv")
if [ "$id" != "$next_id" ]; then
    echo "test-editor: FAIL: the exported row has id $id, want the next free id $next_id (a new preset)"
    exit 1
fi
printf '%s\n' "$row" >> "$tmp/tables/expressions.csv"
if ! (cd "$tmp" && make -j2 build/pepfap >"$tmp/make.log" 2>&1); then
    tail -20 "$tmp/make.log"
    echo "test-editor: FAIL: the rebuild with the exported row failed"
    exit 1
fi
if ! grep -q -x "#define PEPFAP_EXPR_TABLE_COUNT $((id + 1))" "$tmp/src/pepfap_tables.h"; then
    echo "test-editor: FAIL: the regenerated src/pepfap_tables.h does not count $((id + 1)) expressions"
    exit 1
fi
if ! "$tmp/build/pepfap" fap --preset "$name" > "$tmp/preset.fap"; then
    echo "test-editor: FAIL: the rebuilt tool does not know the preset '$name'"
    exit 1
fi
if ! cmp -s "$tmp/preset.fap" "$out/row.fap"; then
    echo "test-editor: FAIL: pepfap fap --preset $name (rebuilt) differs from the editor's .fap export:"
    diff "$out/row.fap" "$tmp/preset.fap" | head -10
    exit 1
fi
echo "ok   the exported row '$name' compiles in as new preset id $id: the rebuilt pepfap fap --preset $name == the editor's .fap, byte for byte"
# It is listed with the others, after the paper's, and the paper's presets did not move.
if ! "$tmp/build/pepfap" fap --help | tr -s ' \n' '  ' | grep -q -F " anxiety $name "; then
    "$tmp/build/pepfap" fap --help | grep -A2 -e '--preset' || true
    echo "test-editor: FAIL: the rebuilt pepfap fap --help does not list '$name' after anxiety"
    exit 1
fi
for paper in neutral joy anxiety; do
    if ! "$tmp/build/pepfap" fap --preset "$paper" --table | cmp -s - <("$repo/build/pepfap" fap --preset "$paper" --table); then
        echo "test-editor: FAIL: adding '$name' changed the paper preset '$paper'"
        exit 1
    fi
done
echo "ok   the rebuilt pepfap fap --help lists '$name' after the paper's 8; neutral, joy, anxiety unchanged"
# The same regenerated tables in firmware: the ATmega328P build of the library's table file.
if command -v avr-gcc >/dev/null 2>&1; then
    if avr-gcc -mmcu=atmega328p -Os -std=c99 -Wall -Wextra -Werror -I"$tmp/include" \
            -c "$tmp/src/pepfap_tables.c" -o "$tmp/tables_avr.o" 2>"$tmp/avr.log" &&
       grep -q "$name" "$tmp/src/pepfap_tables.c"; then
        echo "ok   the regenerated tables with '$name' compile for the ATmega328P (avr-gcc)"
    else
        cat "$tmp/avr.log"
        echo "test-editor: FAIL: the regenerated tables do not build for the ATmega328P"
        exit 1
    fi
else
    echo "test-editor: NOTE: avr-gcc not installed: the firmware build of the tables was not tried"
fi

# The serial demo's script plays the new preset by name: its parser, rebuilt in the copy, reads
# "expr NAME" as the row's values (Q14 of the row's decimals, both sides alike: before coupling,
# intensity 1), and the e2e script test (every compiled-in name agrees with the library's, now 9)
# passes there.
if ! (cd "$tmp" && make -j2 build/editor/script_check build/e2e/test_script >>"$tmp/make.log" 2>&1); then
    tail -20 "$tmp/make.log"
    echo "test-editor: FAIL: the demo's script parser does not build with the exported row"
    exit 1
fi
if ! "$tmp/build/editor/script_check" "expr $name in 0.5 hold 1" > "$tmp/script_target.txt"; then
    echo "test-editor: FAIL: the rebuilt demo script parser refuses 'expr $name'"
    exit 1
fi
want=$(python3 - "$row" <<'PY'
import sys
from fractions import Fraction
f = sys.argv[1].rstrip("\n").split(",")
labels = ["1.1", "1.2", "1.3", "2.1", "2.2", "2.3", "3.1", "3.2", "3.3", "3.4", "4.1", "4.2"]
def q14(t):  # round half away from zero of d * 16384 (tables/README.md, "Fixed point")
    d = Fraction(t)
    q = int(abs(d) * 16384 + Fraction(1, 2))
    return -q if d < 0 else q
for i, label in enumerate(labels):
    sides = "LR" if i < 6 else "-"
    for s in sides:
        print(label, s, q14(f[2 + i]))
print("in_ms 500 hold_ms 1000 sided 0")
PY
)
if [ "$want" != "$(cat "$tmp/script_target.txt")" ]; then
    diff <(printf '%s\n' "$want") "$tmp/script_target.txt" | head -10
    echo "test-editor: FAIL: 'expr $name' in the rebuilt demo script does not move to the row's PEPs"
    exit 1
fi
if ! "$tmp/build/editor/script_check" "expr ${name}x" >/dev/null 2>&1 &&
   "$tmp/build/editor/script_check" "expr ANXIETY" >/dev/null; then
    echo "ok   the rebuilt demo script plays 'expr $name' as the row's 12 PEPs; 'expr ${name}x' is still unknown, the paper's names still work"
else
    echo "test-editor: FAIL: the rebuilt demo script's name lookup is off (${name}x / ANXIETY)"
    exit 1
fi
if ! (cd "$tmp" && ./build/e2e/test_script > "$tmp/test_script.log" 2>&1); then
    cat "$tmp/test_script.log"
    echo "test-editor: FAIL: the e2e script test fails in the tree with '$name'"
    exit 1
fi
echo "ok   the e2e script test passes with '$name' compiled in (the script's names == pepfap_expression_name() for all 9)"

# The rebuilt page lists the preset and offers to replace it (and only it).
timeout 600 python3 "$(dirname "$0")/test_page_presets.py" "$tmp/build/pepfap" "$tmp" "$out" \
    "$tmp/build/editor/script_check"
