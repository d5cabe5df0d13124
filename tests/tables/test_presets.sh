#!/usr/bin/env bash
# SPDX-License-Identifier: Zlib
# test-presets: user presets in tables/expressions.csv (rows after the paper's 8).
#   tests/tables/test_presets.sh GEN_TABLES
# 1. The generator rejects broken expression tables, each for its own reason (the message is
#    checked, so a table that fails for another reason does not pass).
# 2. In a COPY of the source tree, a 9th row (id 8) is added, `make` rebuilds, and the rebuilt
#    tool and library know it: pepfap fap --preset/--help, pepfap_expression_count() (test_expression).
set -euo pipefail
gen=$1
repo=$(pwd)
tmp=$(mktemp -d "${TMPDIR:-/tmp}/pepfap-presets.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
fail() { echo "test-presets: FAIL: $*"; exit 1; }

# A preset with mouth corners up by half: PEP 3.2 = 0.5 -> Q14 8192 (0.5 * 16384). With 3.2's
# t_plus = 480 (tables/pep_keys.csv, F12 and F13), F12 = F13 = 0.5 * 480 = 240; no other PEP is set
# and 3.2 drives no coupling, so every other PEP-driven FAP stays 0.
preset='8,half_smile,0,0,0,0,0,0,0,0.5,0,0,0,0,test preset of tests/tables/test_presets.sh'

# ---- 1. rejections -------------------------------------------------------------------------
# "what;expected message;shell edit of expressions.csv in the current directory"
n=0
while IFS=';' read -r what want edit; do
    [ -n "$what" ] || continue
    d=$tmp/bad$n && n=$((n + 1))
    mkdir -p "$d/out" && cp "$repo"/tables/*.csv "$d/"
    (cd "$d" && eval "$edit")
    cmp -s "$d/expressions.csv" "$repo/tables/expressions.csv" && fail "$what: the edit did not apply"
    if "$gen" "$d" "$d/out" 2>"$d/err"; then fail "the generator accepted $what"; fi
    grep -q -F -- "$want" "$d/err" || fail "$what: want a message with '$want', got: $(cat "$d/err")"
    echo "ok   rejected: $what ($(sed 's/^.*expressions.csv:/line /' "$d/err"))"
done <<'CASES'
a preset named like a paper row;is already expression 1;echo '8,joy,0,0,0,0,0,0,0,0.5,0,0,0,0,dup' >> expressions.csv
two presets with one name;is already expression 8;printf '%s\n' '8,a1,0,0,0,0,0,0,0,0,0,0,0,0,x' '9,a1,0,0,0,0,0,0,0,0,0,0,0,0,x' >> expressions.csv
paper rows joy and disgust swapped;must be the paper's 'joy';sed -i -e 's/^1,joy,/1,disgust,/' -e 's/^2,disgust,/2,joy,/' expressions.csv
a paper row replaced by a preset;must be the paper's 'anxiety';sed -i 's/^7,anxiety,/7,half_smile,/' expressions.csv
a paper row missing;out of order;sed -i '/^3,anger,/d' expressions.csv
a preset value above 1;outside [-1, 1];echo '8,big,0,0,0,0,0,0,0,1.5,0,0,0,0,x' >> expressions.csv
a preset value below -1;outside [-1, 1];echo '8,small,0,0,0,0,0,0,0,-1.0001,0,0,0,0,x' >> expressions.csv
an id that skips one;out of order;echo '9,gap,0,0,0,0,0,0,0,0,0,0,0,0,x' >> expressions.csv
an uppercase name;lowercase letters;echo '8,Smile,0,0,0,0,0,0,0,0,0,0,0,0,x' >> expressions.csv
a name with a colon (--blend A:B:W);lowercase letters;echo '8,a:b,0,0,0,0,0,0,0,0,0,0,0,0,x' >> expressions.csv
a name of 24 characters;1 to 23 characters;echo '8,abcdefghijklmnopqrstuvwx,0,0,0,0,0,0,0,0,0,0,0,0,x' >> expressions.csv
an empty source;source column is empty;echo '8,nosrc,0,0,0,0,0,0,0,0,0,0,0,0,' >> expressions.csv
CASES

# ---- 2. a 9th row compiles in ----------------------------------------------------------------
mkdir -p "$tmp/ok/out" && cp "$repo"/tables/*.csv "$tmp/ok/"
printf '%s\n' "$preset" >> "$tmp/ok/expressions.csv"
"$gen" "$tmp/ok" "$tmp/ok/out" || fail "the generator refused a valid 9th row"
grep -q -x '#define PEPFAP_EXPR_TABLE_COUNT 9' "$tmp/ok/out/pepfap_tables.h" || fail "PEPFAP_EXPR_TABLE_COUNT is not 9"
grep -q -F '"anxiety", "half_smile"}' "$tmp/ok/out/pepfap_tables.h" || fail "half_smile is not the name of id 8"
grep -q -F '{0, 0, 0, 0, 0, 0, 0, 8192, 0, 0, 0, 0}, /* half_smile */' "$tmp/ok/out/pepfap_tables.c" ||
    fail "row 8 is not 3.2 = 8192"
echo "ok   the generator takes a 9th row: count 9, name and Q14 values of id 8"

mkdir -p "$tmp/tree"
tar --exclude=./build --exclude=./.git -C "$repo" -cf - . | tar -x -C "$tmp/tree"
printf '%s\n' "$preset" >> "$tmp/tree/tables/expressions.csv"
if ! (cd "$tmp/tree" && make -j2 build/pepfap build/tests/test_expression >"$tmp/make.log" 2>&1); then
    tail -20 "$tmp/make.log"
    fail "the rebuild with a 9th row failed"
fi
t=$tmp/tree/build/pepfap
"$t" fap --preset half_smile --table > "$tmp/half.txt" || fail "the rebuilt tool does not know half_smile"
grep -q '^F12  raise_l_cornerlip  *240  MNS' "$tmp/half.txt" || fail "half_smile: F12 != 240"
grep -q '^F13  raise_r_cornerlip  *240  MNS' "$tmp/half.txt" || fail "half_smile: F13 != 240"
"$t" fap --preset half_smile@0.5 >/dev/null || fail "half_smile@0.5 refused"
"$t" fap --blend joy:half_smile:0.5 >/dev/null || fail "a blend with half_smile refused"
"$t" fap --help | tr -s ' \n' '  ' | grep -q -F ' anxiety half_smile ' || fail "--help does not list half_smile"
for p in neutral joy disgust anger sadness fear surprise anxiety; do
    "$t" fap --preset "$p" | cmp -s - <("$repo/build/pepfap" fap --preset "$p") || fail "the 9th row changed $p"
done
echo "ok   the rebuilt pepfap fap --preset half_smile gives F12 = F13 = 240; --help lists it; the paper's 8 unchanged"
# test_expression of the rebuilt tree: pepfap_expression_count() == 9 CSV rows, id 8 found by name
(cd "$tmp/tree" && build/tests/test_expression >"$tmp/test_expression.log" 2>&1) || { cat "$tmp/test_expression.log"; fail "test_expression with a 9th row"; }
grep -q 'OK \] count_matches_the_tables' "$tmp/test_expression.log" || fail "count_matches_the_tables did not run"
echo "ok   the rebuilt library: pepfap_expression_count() == 9, id 8 found by name (test_expression)"
