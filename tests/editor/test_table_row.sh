#!/usr/bin/env bash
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
