#!/bin/sh
# SPDX-License-Identifier: Zlib
# Compares the Cortex-M instruction counts of the two methods (bench/arm/target.c): icount
# (results/T.txt) against the block trace (results/trace/T.txt), each with its own marker
# overhead (the "empty" probe) subtracted, as in the report. Prints one line per probe; exit 1
# if any differs.
res=$1; shift
for t in "$@"; do
    for f in "$res/$t.txt" "$res/trace/$t.txt"; do grep '^RESULT' "$f" | sed "s|^|$f |"; done
done | awk '
{ m = ($1 ~ /\/trace\//) ? "trace" : "icount"; n = split($0, f, " ")
  for (i = 2; i <= n; i++) { e = index(f[i], "="); if (e) v[substr(f[i], 1, e - 1)] = substr(f[i], e + 1) }
  k = v["target"] " " v["seq"] " " v["probe"]
  S[k, m] = ("sum_lo" in v) ? v["sum_hi"] * 4294967296 + v["sum_lo"] : v["sum"]
  N[k, m] = v["n"]; MX[k, m] = v["max"]
  if (v["probe"] != "empty") K[k] = v["target"] " " v["seq"] " empty"
  delete v }
END { bad = 0
  for (k in K) {
    e = K[k]
    for (m = 0; m < 2; m++) { mm = m ? "trace" : "icount"; ov = ((e, mm) in S && N[e, mm] > 0) ? S[e, mm] / N[e, mm] : 0
      NET[mm] = S[k, mm] - N[k, mm] * ov; NMX[mm] = MX[k, mm] - ov }
    same = ((k, "icount") in S && (k, "trace") in S && NET["icount"] == NET["trace"] && NMX["icount"] == NMX["trace"])
    if (!same) bad++
    printf "%s %s: icount sum=%.0f max=%.0f, trace sum=%.0f max=%.0f (overhead subtracted)\n", same ? "same" : "DIFF", k, NET["icount"], NMX["icount"], NET["trace"], NMX["trace"] }
  exit bad != 0 }'
