# SPDX-License-Identifier: Zlib
# Instruction counts from qemu's "-d in_asm,exec,nochain" log (see bench/arm/target.c).
#  "IN: fn" starts a translated block; its "0x...:" lines are its instructions.
#  "Trace N: host [flags/PC/...] fn" says the block at PC ran once.
# Output: one RESULT line per tag: n, sum, min, max of the instructions between bench_mark_begin
# and bench_mark_end (the markers' own blocks excluded); the bench_mark_tag_SEQ_PROBE called
# after the end names the count.
/^IN:/ { inblock = 1; pc = ""; n = 0; next }
inblock && /^0x[0-9a-f]+:/ { if (pc == "") pc = substr($1, 3, 8); n++; next }
inblock { if (pc != "") { sub(/^0+/, "", pc); size[pc] = n }; inblock = 0 }
/^Trace / {
    split($4, f, "/"); p = f[2]; sub(/^0+/, "", p)
    fn = $NF
    if (fn == "bench_mark_begin") { counting = 1; c = 0; next }
    if (counting && fn == "bench_mark_end") { counting = 0; pending = c; have = 1; next }
    if (have && fn ~ /^bench_mark_tag_/) {
        have = 0; k = substr(fn, 16)
        cnt[k]++; sum[k] += pending
        if (!(k in mx) || pending > mx[k]) mx[k] = pending
        if (!(k in mn) || pending < mn[k]) mn[k] = pending
        next
    }
    if (counting) {
        if (!(p in size)) { unknown++; next }
        c += size[p]
    }
}
END {
    for (k in cnt) {
        split(k, parts, "_"); seq = parts[1]; probe = substr(k, length(seq) + 2)
        printf "RESULT unit=instructions seq=%s probe=%s n=%d sum=%.0f min=%.0f max=%.0f\n", seq, probe, cnt[k], sum[k], mn[k], mx[k]
    }
    if (unknown) printf "WARN blocks_without_size=%d\n", unknown
}
