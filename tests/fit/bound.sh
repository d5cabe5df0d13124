#!/usr/bin/env bash
# SPDX-License-Identifier: Zlib
# The fidelity bound (issue 17), computed twice: `pepfap fidelity --bound` (C, reads tables/,
# golden-section inner solves) and tests/fit/bound.py (Python, the model written out from the
# paper, exact piecewise-quadratic inner solves). They must agree per preset and constraint set
# (r within 0.003, the sign bound exactly); each bound's own face must reach it; and no preset's
# achieved r (hand-set or calibrated tables) may exceed its bound. Usage: bound.sh BUILD LAB.fap
set -euo pipefail
B=$1; LAB=$2; T=$B/bound-test
rm -rf "$T"; mkdir -p "$T"
pass=0; fail=0
ok()  { echo "ok   $*"; pass=$((pass + 1)); }
bad() { echo "FAIL $*"; fail=$((fail + 1)); }

"$B/pepfap" fidelity "$LAB" --bound > "$T/c.md" 2> "$T/c.err"
"$B/pepfap" fidelity "$LAB" --bound --tables tables/calibrated > "$T/cal.md" 2>> "$T/c.err" || true
python3 tests/fit/bound.py "$LAB" --joint > "$T/py.txt"
# C rows -> "SCEN NAME R AGREE BOTH"
for f in c cal; do
    awk -F'|' 'NR > 4 && $2 !~ /mean/ && NF > 10 {
        name = $2; gsub(/ /, "", name); split("A0 A A13 B C", sc, " ")
        for (s = 1; s <= 5; s++) {
            r = $(3 + s); gsub(/ /, "", r); sg = $(9 + s); split(sg, w, " ")
            printf "%s %s %.4f %s %s now %s\n", sc[s], name, r, w[1], w[3], $3
        }
    }' "$T/$f.md" > "$T/$f.rows"
done
[ -s "$T/c.err" ] && bad "a bound's face does not reach it: $(head -2 "$T/c.err")" || ok "every C bound is reached by its own face (witness r = bound)"
n=$(wc -l < "$T/c.rows")
[ "$n" = 30 ] && ok "30 bounds (6 presets x 5 constraint sets) from pepfap fidelity --bound" || bad "$n bound rows"
mism=$(awk 'NR == FNR { if ($3 == "r" && $2 != "mean") { split($8, s, "/"); r[$1 " " $2] = $4; a[$1 " " $2] = s[1]; b[$1 " " $2] = s[2] } ; next }
    { k = $1 " " $2; if (!(k in r)) { print "missing " k; next }
      d = $3 - r[k]; if (d < 0) d = -d
      if (d > 0.003 || $4 != a[k] || $5 != b[k]) print k ": C r " $3 " signs " $4 "/" $5 ", Python r " r[k] " signs " a[k] "/" b[k] }' \
    "$T/py.txt" "$T/c.rows")
[ -z "$mism" ] && ok "C and Python bounds agree (r within 0.003, sign bounds exactly) on all 30" || bad "C vs Python: $mism"
wit=$(awk '$3 == "r" && $2 != "mean" && ($4 - $6 > 1e-3 || $6 - $4 > 1e-3) { print $1 " " $2 ": bound " $4 ", its face " $6 }' "$T/py.txt")
[ -z "$wit" ] && ok "every Python bound is reached by its own face" || bad "Python witness: $wit"
for f in c cal; do
    over=$(awk '{ now = $7; gsub(/[ +]/, "", now); if (now + 0 > $3 + 0.0005) print $1 " " $2 ": achieved " now " > bound " $3 }' "$T/$f.rows")
    [ -z "$over" ] && ok "no preset's achieved r exceeds its bound ($f tables)" || bad "$f: $over"
done
# nesting: every relaxation can only raise the bound
nest=$(awk '{ r[$1 " " $2] = $3; n[$2] = 1 } END { for (p in n) {
        if (r["A0 " p] > r["A " p] + 1e-3 || r["A " p] > r["A13 " p] + 1e-3 || r["A " p] > r["B " p] + 1e-3 || r["B " p] > r["C " p] + 1e-3)
            print p } }' "$T/c.rows")
[ -z "$nest" ] && ok "the bounds nest: A0 <= A <= A13, A <= B <= C for every preset" || bad "nesting broken: $nest"
# the joint sign bound (alpha signs shared between presets) cannot exceed the per-preset one
jt=$(awk '$2 == "mean" { pp[$1] = $9 } $2 == "joint" { split($4, f, "/"); j = 100.0 * f[1] / f[2]; if (j > pp[$1] + 0.05) print $1 ": joint " j " > per preset " pp[$1]; n++ }
          END { if (n != 3) print n " joint lines" }' "$T/py.txt")
[ -z "$jt" ] && ok "the joint sign bounds (A0, A, B) are at most the per-preset ones" || bad "$jt"
# one sign per coupling for all presets: the best pattern lies between ours (A0 is one pattern)
# and the per-preset bound with free signs (A); likewise for B
js=$(awk -F'|' '/\*\*mean/ && !done { for (i = 4; i <= 8; i++) { v = $i; gsub(/[ *+]/, "", v); split(v, a, "("); m[i - 3] = a[1] } done = 1 }
    /with one sign per coupling/ { split($0, w, "at most "); j = w[2] + 0; if ($0 ~ /^\(a\)/) ja = j; else jb = j }
    END { if (!(ja >= m[1] - 0.002 && ja <= m[2] + 0.002 && jb <= m[4] + 0.002 && jb >= ja - 0.002)) print "A0 " m[1] " A " m[2] " B " m[4] ": shared-sign (a) " ja " (b) " jb }' "$T/c.md")
[ -z "$js" ] && ok "the shared-coupling-sign bounds lie between A0's and the per-preset ones" || bad "$js"
# (c) with the tables held: the presets re-fitted (tables/calibrated/presets_fitted.pep), played by
# the converter, measured here in Python (not by calib_fidelity) against the issue's figures
"$B/pepfap" fap --track tables/calibrated/presets_fitted.pep -o "$T/fitted.fap"
"$B/pepfap" fidelity "$LAB" --faces "$T/fitted.fap" > "$T/fitted.md"
python3 - "$LAB" "$T/fitted.fap" > "$T/fitted.py.txt" <<'PY'
import sys
sys.path.insert(0, "tests/fit")
import bound
lab = bound.read_lab(sys.argv[1])
rows = [l.split() for l in open(sys.argv[2]) if l.strip() and not l.startswith("#")][1:]
names = ["anger", "disgust", "fear", "sadness", "surprise", "joy", "neutral"]
rs, ag, bo = [], 0, 0
for i, nm in enumerate(names[:6]):
    mask = [int(t) for t in rows[2 * i]]
    vals = [float(t) for t in rows[2 * i + 1]]
    fr, k = {}, 1
    for n in range(68):
        if mask[n]:
            fr[n + 1] = vals[k]
            k += 1
    x = [fr.get(n, 0.0) for n in bound.DRIVEN]
    y = [lab[nm].get(n, 0.0) for n in bound.DRIVEN]
    rs.append(bound.pearson(x, y))
    pairs = [(p, q) for p, q in zip(x, y) if abs(p) >= 5 and abs(q) >= 5]
    ag += sum(1 for p, q in pairs if (p > 0) == (q > 0))
    bo += len(pairs)
print("%.4f %.4f %d %d" % (sum(rs) / 6, min(rs), ag, bo))
PY
read -r pm pmin pag pbo < "$T/fitted.py.txt"
cm=$(awk -F'|' '/\*\*mean/ { v = $3; gsub(/[ *+]/, "", v); split(v, a, "("); print a[1] }' "$T/fitted.md")
awk -v m="$pm" -v mn="$pmin" -v a="$pag" -v b="$pbo" -v c="$cm" 'BEGIN {
    d = m - c; if (d < 0) d = -d
    exit !(m >= 0.85 && mn >= 0.6 && a >= 0.9 * b && d < 0.006) }' \
    && ok "(c) presets re-fitted, tables held: mean r $pm, lowest $pmin, signs $pag of $pbo (Python; the tool says $cm): the issue's figures" \
    || bad "(c) re-fitted presets: Python mean $pm lowest $pmin signs $pag/$pbo, tool $cm"
# (d) the joint search (tests/fit/jointfit.py, numpy + scipy): the witnesses in tests/fit/joint/
# (best coefficient sets found for all six presets, and for the two groups of the partition
# bound) must keep the issue's constraints, give the r they record, and give it through the
# tool's own model too (pepfap fidelity --tables on the CSV files they write); the six-preset
# witness cannot beat either group's optimum on that group's presets; and a fresh short search
# of the joy+surprise group from random starts must not beat its witness.
PYN=""
for p in python3 /usr/bin/python3; do "$p" -c 'import numpy, scipy' 2> /dev/null && { PYN=$p; break; }; done
if [ -z "$PYN" ]; then
    bad "(d) no python3 with numpy and scipy (scripts/setup-debian.sh installs python3-numpy python3-scipy)"
else
    JF=tests/fit/jointfit.py
    for w in tests/fit/joint/*.json; do
        nm=$(basename "$w" .json)
        "$PYN" "$JF" "$LAB" --check "$w" --tables "$T/joint_$nm" > "$T/joint_$nm.txt"
        "$B/pepfap" fidelity "$LAB" --tables "$T/joint_$nm" > "$T/joint_$nm.md"
        rec=$("$PYN" -c 'import json,sys; print("%.4f" % json.load(open(sys.argv[1]))["objective"])' "$w")
        awk -v rec="$rec" -v nm="$nm" 'FILENAME ~ /txt$/ && $1 == "objective" { o = $2 + 0 }
            FILENAME ~ /txt$/ && $1 == "constraints" { c = $2 }
            FILENAME ~ /txt$/ && $1 == "r" { for (i = 2; i < NF; i += 2) r[$i] = $(i + 1) + 0 }
            FILENAME ~ /md$/ && /^\| [a-z]+ \|/ { n = $2; v = $4; gsub(/[+ ]/, "", v); d = v - r[n]; if (d < 0) d = -d; if (d > 0.006) bad = bad " " n }
            END { d = o - rec; if (d < 0) d = -d; exit !(c == "ok" && d < 1e-4 && bad == "") }' "$T/joint_$nm.txt" "$T/joint_$nm.md" \
            && ok "(d) witness $nm: constraints kept, objective $rec as recorded, the tool's model agrees per preset" \
            || bad "(d) witness $nm: $(cat "$T/joint_$nm.txt" | tr '\n' ' ')"
    done
    "$PYN" "$JF" "$LAB" --check-all tests/fit/joint/*.json tests/fit/joint/pairs/*.json tests/fit/joint/triples/*.json > "$T/joint_all.txt" \
        && ok "(d) $(tail -1 "$T/joint_all.txt"): every witness as recorded, none beats a group's (or pair's) optimum on its presets" \
        || bad "(d) $(grep FAIL "$T/joint_all.txt" | head -3 | tr '\n' ' ')"
    # tables/calibrated/joint/ (the search with every face within 2x of the lab's size,
    # tests/fit/joint/all6_size2.json, extremes rounded to whole units): a table set the generator
    # takes, and through the library's own fixed-point pep_to_fap() built with it (every src/*.c
    # compiled with its generated tables) the figures the witness records
    V=$T/variant; rm -rf "$V"; mkdir -p "$V/tables" "$V/src"
    cp tables/*.csv "$V/tables/" && cp tables/calibrated/joint/*.csv "$V/tables/"
    cp src/*.c src/*.h "$V/src/" && rm -f "$V/src/pepfap_tables.c" "$V/src/pepfap_tables.h"
    if "$B/gen/gen_tables" "$V/tables" "$V/src" > /dev/null 2> "$V/gen.err" &&
       cc -std=c99 -O2 -Iinclude -I"$V/src" -o "$V/faces" tests/fit/variant_faces.c "$V"/src/*.c &&
       "$V/faces" > "$V/faces.fap" && "$B/pepfap" fidelity "$LAB" --faces "$V/faces.fap" > "$V/faces.md"; then
        vm=$(awk -F'|' '/\*\*mean/ { v = $3; gsub(/[ *+]/, "", v); split(v, a, "("); print a[1] }' "$V/faces.md")
        vs=$(awk -F'|' '/\*\*mean/ { gsub(/[*]/, "", $5); print $5 }' "$V/faces.md")
        wm=$("$PYN" "$JF" "$LAB" --check tests/fit/joint/all6_size2.json | awk '$1 == "objective" { print $2 }')
        awk -v a="$vm" -v b="$wm" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d < 0.006) }' \
            && ok "(d) tables/calibrated/joint: the generator takes it; fixed-point pep_to_fap() with it: mean r $vm (witness $wm), signs$vs" \
            || bad "(d) tables/calibrated/joint: fixed point mean $vm, witness $wm"
    else
        bad "(d) tables/calibrated/joint: not built ($(head -2 "$V/gen.err"))"
    fi
    # the fixed-point converter against the real-valued model the proof is about: the faces of the
    # joint table set and of the default tables (both through pep_to_fap()) within the rounding
    # bound of bnb.py's fp_delta on every FAP
    for set in joint default; do
        if [ $set = joint ]; then fx=$V/faces.fap; td=$V/tables; else
            cc -std=c99 -O2 -Iinclude -Isrc -o "$T/faces_default" tests/fit/variant_faces.c src/*.c && "$T/faces_default" > "$T/faces_default.fap"
            fx=$T/faces_default.fap; td=tables; fi
        "$PYN" tests/fit/bnb.py "$LAB" --fp-gap "$fx" "$td" > "$T/fpgap_$set.txt" \
            && ok "(e) fixed point vs real-valued model, $set tables: every FAP within the rounding bound (largest $(awk '{ for (i = 1; i <= NF; i++) if ($i == "max") { v = $(i + 1) + 0; if (v > m) m = v } } END { print m }' "$T/fpgap_$set.txt") FAP units)" \
            || bad "(e) fixed point vs real, $set: $(tail -2 "$T/fpgap_$set.txt" | tr '\n' ' ')"
    done
    "$PYN" "$JF" "$LAB" --relaxed > "$T/relaxed.txt"
    rel=$(awk 'NR == FNR { if ($1 == "A" && $3 == "r") r[$2] = $4; next }
        $1 == "A" && $3 == "r" && $2 != "mean" { n++; d = $4 - r[$2]; if (d < 0) d = -d; if (d > 0.002) print $2 ": SLSQP " r[$2] " bound.py " $4 }
        END { if (n != 6) print n " presets" }' "$T/relaxed.txt" "$T/py.txt")
    [ -z "$rel" ] && ok "(d) the per-preset bounds (A) once more, as convex QPs by SLSQP: bound.py's within 0.002" || bad "(d) $rel"
    pb=$(awk '$1 == "proven:" { print $5 }' "$T/relaxed.txt")
    j6=$("$PYN" -c 'import json,sys; print("%.4f" % json.load(open(sys.argv[1]))["objective"])' tests/fit/joint/all6.json)
    awk -v p="$pb" -v j="$j6" 'BEGIN { exit !(p + 0 >= j + 0 && p + 0 <= 0.9155 + 1e-4) }' \
        && ok "(d) proven: mean r <= $pb (joy+surprise sharing F12:F33, the other four, per coupling-sign pattern), between the joint witness ($j6) and the shared-sign bound" \
        || bad "(d) proven bound '$pb'"
    part=$("$PYN" - tests/fit/joint <<'PY'
import json, sys
d = sys.argv[1]
a6 = json.load(open(d + "/all6.json"))
tot, msg = 0.0, []
for g in ("joy_surprise", "anger_disgust_fear_sadness"):
    w = json.load(open("%s/%s.json" % (d, g)))
    s = w["objective"] * len(w["presets"])
    tot += s
    j = sum(a6["r"][p] for p in w["presets"])
    if j > s + 1e-3:
        msg.append("the six-preset witness beats group %s: %.4f > %.4f" % (g, j, s))
print("%.4f %.4f %s" % (tot / 6, a6["objective"], "; ".join(msg) or "-"))
PY
)
    read -r pmean jmean pmsg <<< "$part"
    awk -v p="$pmean" -v j="$jmean" 'BEGIN { exit !(j <= p + 1e-4 && p < 0.85) }' && [ "$pmsg" = "-" ] \
        && ok "(d) partition value $pmean (joy+surprise, anger+disgust+fear+sadness) >= joint found $jmean, below the issue's 0.85" \
        || bad "(d) partition $pmean joint $jmean: $pmsg"
    # (e) the proof (tests/fit/bnb.py): the certificate tests/fit/joint/proof.json.gz, every leaf's
    # bound recomputed from the paper's tables and the lab file (the checker takes only the tree of
    # scale boxes, the tangent points and the residuals from it); broken copies must be refused;
    # the proven group bounds cannot lie below the group optima the searches found (each witness
    # is a feasible point of its group's problem)
    PROOF=tests/fit/joint/proof.json.gz
    if "$PYN" tests/fit/bnb.py "$LAB" --check "$PROOF" > "$T/proof.txt"; then
        ok "(e) $(tail -1 "$T/proof.txt") ($(grep -c leaves "$T/proof.txt") trees, $(awk '/leaves/ { n += $4 } END { print n }' "$T/proof.txt") leaves)"
    else
        bad "(e) proof: $(tail -3 "$T/proof.txt" | tr '\n' ' ')"
    fi
    wv=$(awk '/^js k/ { if ($NF > j) j = $NF } /^four k/ { if ($NF > f) f = $NF } END { print j + 0, f + 0 }' "$T/proof.txt")
    read -r pj pf <<< "$wv"
    ws=$("$PYN" -c 'import json,sys; print(" ".join("%.4f" % (json.load(open(f))["objective"] * len(json.load(open(f))["presets"])) for f in sys.argv[1:]))' \
        tests/fit/joint/joy_surprise.json tests/fit/joint/anger_disgust_fear_sadness.json tests/fit/joint/all6.json)
    read -r wj wf w6 <<< "$ws"
    awk -v pj="$pj" -v pf="$pf" -v wj="$wj" -v wf="$wf" -v w6="$w6" 'BEGIN { exit !(pj >= wj && pf >= wf && pj + pf >= w6) }' \
        && ok "(e) the proven group bounds (js $pj, four $pf) lie above the groups' witnesses ($wj, $wf) and their sum above the six-preset one ($w6)" \
        || bad "(e) proven js $pj four $pf against witnesses $wj $wf $w6"
    "$PYN" tests/fit/bnb.py "$LAB" --break-tests "$PROOF" > "$T/break.txt" \
        && ok "(e) the checker refuses $(grep -c refused "$T/break.txt") broken copies of the certificate ($(sed -n 's/^break test, \([^:]*\):.*/\1/p' "$T/break.txt" | paste -sd ';' | sed 's/;/; /g'))" \
        || bad "(e) $(grep -v refused "$T/break.txt" | head -3 | tr '\n' ' ')"
    "$PYN" "$JF" "$LAB" --presets joy,surprise --seconds "${JOINT_SECONDS:-15}" --seed 7 -o "$T/js.json" > "$T/js.txt" 2> /dev/null
    fresh=$("$PYN" -c 'import json,sys; print("%.4f" % json.load(open(sys.argv[1]))["objective"])' "$T/js.json")
    rec=$("$PYN" -c 'import json,sys; print("%.4f" % json.load(open(sys.argv[1]))["objective"])' tests/fit/joint/joy_surprise.json)
    awk -v f="$fresh" -v r="$rec" 'BEGIN { exit !(f <= r + 1e-3 && f >= r - 0.05) }' \
        && ok "(d) a fresh search of joy+surprise (${JOINT_SECONDS:-15} s, seed 7) reaches $fresh, not above the witness $rec" \
        || bad "(d) fresh joy+surprise search $fresh against the witness $rec"
fi
echo "bound: $pass passed, $fail failed"
[ "$fail" = 0 ]
