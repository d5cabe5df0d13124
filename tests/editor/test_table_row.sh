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

# The generator takes a fixed number of expression rows (PEPFAP_NUM_EXPRESSIONS): a row with a new
# id is appended when it accepts one, otherwise the row replaces the last preset (same id).
cp "$tmp/tables/expressions.csv" "$tmp/expressions.orig"
printf '%s\n' "$row" >> "$tmp/tables/expressions.csv"
mkdir -p "$tmp/probe"
(cd "$tmp" && make -s build/gen/gen_tables >/dev/null)
if ! "$tmp/build/gen/gen_tables" "$tmp/tables" "$tmp/probe" 2>"$tmp/probe.err"; then
    last=$(grep -E '^[0-9]+,' "$tmp/expressions.orig" | tail -1 | cut -d, -f1)
    echo "test-editor: NOTE: the table generator refuses a new expression row ($(cat "$tmp/probe.err"));"
    echo "test-editor: NOTE: testing the same row as a replacement of preset id $last instead"
    grep -v -E "^$last," "$tmp/expressions.orig" > "$tmp/tables/expressions.csv"
    printf '%s\n' "$last,${rest}" >> "$tmp/tables/expressions.csv"
fi
if ! (cd "$tmp" && make -j2 build/pepfap >"$tmp/make.log" 2>&1); then
    tail -20 "$tmp/make.log"
    echo "test-editor: FAIL: the rebuild with the exported row failed"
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
echo "ok   the exported row '$name' compiles in: the rebuilt pepfap fap --preset $name == the editor's .fap, byte for byte"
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
