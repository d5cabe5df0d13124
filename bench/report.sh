#!/bin/sh
# SPDX-License-Identifier: Zlib
# Collects build/bench/results/*.txt (RESULT, STACK, SIZE, SIZEOF, BITS, FAIL lines; key=value
# fields) into one Markdown table, writes it to OUT and prints it.
#   report.sh RESULTS_DIR OUT.md
# Environment (from mk/bench.mk): AVR_FLAGS ARM_FLAGS LIB_CFLAGS AVR_CC ARM_CC CC, and FBA_BITS
# (a file with the encoder's bits table from build/bench_fba, if it ran).
res=$1 out=$2
ver() { "$@" 2>&1 | head -n 1; }
pkgver() { dpkg-query -W -f='${Version}' "$1" 2>/dev/null || echo "?"; }
{
echo "# pepfap benchmarks"
echo
if [ -n "$BENCH_REV" ]; then rev=$BENCH_REV; else
    rev=$(git rev-parse --short HEAD 2>/dev/null || echo '?')
    git diff --quiet HEAD -- src include examples 2>/dev/null || rev="$rev, with uncommitted changes to src/include/examples"
fi
echo "Written by \`make bench\` on $(date -u '+%Y-%m-%d %H:%M UTC') ($(uname -m) host, $(nproc 2>/dev/null || echo '?') cores, git $rev)."
echo "Every number below is measured by the build; methods and caveats follow the table."
echo
echo "| tool | version | flags |"
echo "|---|---|---|"
echo "| AVR compiler | $(ver ${AVR_CC:-avr-gcc} --version) | \`-mmcu=atmega328p ${AVR_FLAGS}\` |"
echo "| ARM compiler | $(ver ${ARM_CC:-arm-none-eabi-gcc} --version) | \`-mcpu=cortex-m0plus / -mcpu=cortex-m4 -mfloat-abi=soft ${ARM_FLAGS}\` |"
echo "| host compiler | $(ver ${CC:-cc} --version) | \`${LIB_CFLAGS}\` |"
echo "| simavr | Debian $(pkgver simavr) | ATmega328P and ATmega1284P at 16 MHz |"
echo "| qemu-system-arm | $(ver qemu-system-arm --version) | \`-M microbit\` (M0+ code), \`-M mps2-an386\` (M4), \`-icount shift=8,sleep=off\` (cross-check: \`-d in_asm,exec,nochain\`) |"
echo "| valgrind | $(ver valgrind --version) | \`--tool=callgrind --collect-atstart=no\` |"
echo
{ cat "$res"/*.txt 2>/dev/null
  # the encoder's Markdown table (bench/fba_bits.c): its rows, fields separated by "|"
  [ -f "$res/fba_bits.md" ] && grep '^| ' "$res/fba_bits.md" | grep -v '^| sequence ' | sed 's/^/FBAROW /'
  # the Cortex-M cross-check (make bench-arm-trace), if it ran on the current programs
  for t in m0plus m4; do
      tr="$res/trace/$t.txt" elf="$res/../$t/bench.elf"
      if [ -f "$tr" ] && [ -f "$elf" ] && [ "$tr" -nt "$elf" ]; then
          sh "$(dirname "$0")/compare_trace.sh" "$res" "$t" | awk -v t="$t" '
              { if ($1 == "same") s++; else d++ } END { printf "TRACECHECK target=%s same=%d diff=%d\n", t, s, d }'
      fi
  done
} | awk -v fba_bits="${FBA_BITS:-}" '
function kv(line,   i, n, f, e) {
    delete F; n = split(line, f, " "); F["kind"] = f[1]
    for (i = 2; i <= n; i++) { e = index(f[i], "="); if (e) F[substr(f[i], 1, e - 1)] = substr(f[i], e + 1) }
}
function row(area, what, target, config, mean, worst, unit, note) {
    printf "| %s | %s | %s | %s | %s | %s | %s | %s |\n", area, what, target, config, mean, worst, unit, note
}
function fmt(x) { return (x >= 100 || x == int(x)) ? sprintf("%d", x + 0.5) : sprintf("%.1f", x) }
function probe_text(p) {
    if (p == "pep_to_fap") return "`pep_to_fap()` (symmetry + coupling)"
    if (p == "enc_intra_only") return "encode 1 frame, INTRA_ONLY profile"
    if (p == "enc_inter_intra") return "encode 1 intra frame, INTER profile"
    if (p == "enc_inter_inter") return "encode 1 inter frame, INTER profile"
    if (p == "link_frame") return "firmware link encoder (`pepfap_fba_link_frame()`), 1 frame"
    if (p == "frame_path") return "frame path: `pep_to_fap()` + firmware link encoder, 1 frame"
    return p
}
function seq_text(s) {
    if (s == "emot") return "interpolation_emot.fap"
    if (s == "demo") return "demo default script"
    if (s == "slowpep") return "slow PEPs: all 4096 +-1 sign combinations + 1024 random (bench/seq_slowpep.c)"
    if (s == "slowfap") return "slow FAP frames: limits, max inter ramps, random, 2x range (bench/seq_slowfap.c)"
    # bench/avr/link_cycles.c: configuration _ sequence
    if (s ~ /^q1_/) return "link q1: fap_quant 1, built-in ranges, start codes, 40 FAPs; " seq_text(substr(s, 4))
    if (s ~ /^demo_/) return "demo link: fap_quant 8, fitted (tables every 50), CRC, symmetric; " seq_text(substr(s, 6))
    return s
}
function target_text(t) {
    if (t == "avr328p_linkrepack") return "ATmega328P, `PEPFAP_FBA_LINK_REPACK=1`"
    if (t ~ /^avr328p/) return "ATmega328P"
    if (t ~ /^avr1284p/) return "ATmega1284P (328P core timing)"
    if (t == "m0plus") return "Cortex-M0+"
    if (t == "m4") return "Cortex-M4"
    if (t == "host") return "host " host_arch
    return t
}
# smallest standard UART rate that carries bytes_per_s at 8N1 (10 bits per byte)
function baud(bits_per_frame, fps,   need, i, n, r) {
    need = int((bits_per_frame + 7) / 8) * 10 * fps
    n = split("300 600 1200 2400 4800 9600 19200 38400 57600 115200 230400 460800 921600 1000000 2000000", r, " ")
    for (i = 1; i <= n; i++) if (r[i] + 0 >= need) return r[i]
    return "> 2 Mbaud"
}
function time_row(k,   p, e, ov, mean, worst, note) {
    split(k, p, SUBSEP)
    e = p[1] SUBSEP p[2] SUBSEP "empty"
    ov = (e in N && N[e] > 0) ? SUM[e] / N[e] : 0
    mean = SUM[k] / N[k] - ov; worst = MAX[k] - ov
    note = N[k] " calls"
    if (p[1] == "avr328p" && p[2] == "emot" && p[3] ~ /^enc/) note = note " (every 2nd frame: flash)"
    if (UNIT[k] == "cycles") {
        note = note sprintf("; %.0f / %.0f us at 16 MHz = %.1f %% / %.1f %% of a 40 ms frame", mean / 16, worst / 16, mean / 6400, worst / 6400)
        if (k in STK) note = note "; stack " STK[k] " B"
    } else if ((p[1], p[3]) in ASTK) {
        note = note "; stack " ASTK[p[1], p[3]] " B"
    }
    row(UNIT[k] == "cycles" ? "time" : "instructions", probe_text(p[3]), target_text(p[1]), seq_text(p[2]), fmt(mean), fmt(worst), UNIT[k] "/call", note)
}
BEGIN { host_arch = ENVIRON["HOST_ARCH"] }
/^FBAROW / {
    # | sequence | profile | fap_quant | frames | intra | bits/frame sc | worst sc | ...
    n = split(substr($0, 8), c, "|"); for (i = 1; i <= n; i++) gsub(/^ +| +$/, "", c[i])
    if (c[4] == "1" && c[7] ~ /^[0-9.]+$/) FBA[++nfba] = c[2] "|" c[3] "|" c[5] "|" c[7] "|" c[8]
    delete c
    next
}
{ kv($0) }
F["kind"] == "RESULT" {
    t = F["target"]; sub(/_(emot|demo|slow).*$/, "", t)
    k = t SUBSEP F["seq"] SUBSEP F["probe"]
    sum = ("sum_lo" in F) ? F["sum_hi"] * 4294967296 + F["sum_lo"] : F["sum"]
    N[k] = F["n"]; SUM[k] = sum; MAX[k] = F["max"]; UNIT[k] = F["unit"]
    if (F["stack"] != "") STK[k] = F["stack"]
    if (!(k in ORDER)) { ORDER[k] = ++nres; KEYS[nres] = k }
    next
}
F["kind"] == "STACK" { ASTK[F["target"] SUBSEP F["probe"]] = F["bytes"]; next }
F["kind"] == "SIZE" && F["what"] == "library" { LIBSZ[++nlib] = $0; next }
F["kind"] == "SIZE" && F["what"] ~ /^elf:/ { ELFSZ[++nelf] = $0; next }
F["kind"] == "SIZEOF" { SZOF[++nszof] = $0; next }
F["kind"] == "BITS" { BITS[++nbits] = $0; next }
F["kind"] == "ENCBITS" && F["target"] == "host" { ENCB[++nencb] = $0; next }
F["kind"] == "FAIL" || F["kind"] == "WARN" { FAILS[++nfail] = $0; next }
F["kind"] == "NOTE" { if (F["target"] ~ /^avr328p_/) NOTES[++nnote] = $0; next }
F["kind"] == "TRACECHECK" { TRC[++ntrc] = $0; next }
F["kind"] == "CHECK" && ("equal" in F) {
    # bench/avr/link_cycles.c: each link frame against the general encoder, on the target
    LCHK[++nlchk] = $0
    next
}
F["kind"] == "CHECK" {
    # every target must compute the same outputs: compare each checksum among the programs
    # that computed it
    s = F["seq"] " " F["frames"] # the 328P encodes every second frame of emot: its own group
    if (!(s in CHKT)) { CHKS[++nchk] = s; CHKT[s] = 0 }
    CHKT[s]++
    for (f in F) if (f == "pep" || f == "enc_intra" || f == "enc_inter") {
        if (!((s, f) in CHK)) CHK[s, f] = F[f]
        else if (CHK[s, f] != F[f]) CHKBAD[s] = CHKBAD[s] " " F["target"] "(" f ")"
        CHKN[s, f]++
    }
    if (F["failures"] + 0) CHKFAIL[s] = CHKFAIL[s] " " F["target"] "(" F["failures"] " failed calls)"
    next
}
END {
    print "| area | measurement | target | input / configuration | mean | worst | unit | notes |"
    print "|---|---|---|---|---|---|---|---|"
    # time per call, overhead (the empty probe) subtracted; fixed order of targets and probes
    nt = split("avr328p avr1284p m0plus m4 host", TL, " ")
    nq = split("demo emot slowpep slowfap", SL, " ")
    np = split("pep_to_fap enc_intra_only enc_inter_intra enc_inter_inter", PL, " ")
    for (pi = 1; pi <= np; pi++) for (ti = 1; ti <= nt; ti++) for (si = 1; si <= nq; si++) {
        k = TL[ti] SUBSEP SL[si] SUBSEP PL[pi]
        if (k in N) { time_row(k); DONE[k] = 1 }
    }
    for (i = 1; i <= nres; i++) {
        k = KEYS[i]; split(k, p, SUBSEP)
        if (p[3] != "empty" && !(k in DONE)) time_row(k)
    }
    # the whole frame path on AVR: pep_to_fap + one INTRA_ONLY frame of its output (the demo;
    # emot encodes the file frames, not pep_to_fap output)
    for (ti = 1; ti <= nt; ti++) for (si = 1; si <= nq; si++) if (SL[si] == "demo" || SL[si] == "slowpep") {
        a = TL[ti] SUBSEP SL[si] SUBSEP "pep_to_fap"; b = TL[ti] SUBSEP SL[si] SUBSEP "enc_intra_only"
        e = TL[ti] SUBSEP SL[si] SUBSEP "empty"
        if (!(a in N) || !(b in N) || N[a] != N[b] || UNIT[a] != "cycles") continue
        ov = (e in N && N[e] > 0) ? SUM[e] / N[e] : 0
        mean = SUM[a] / N[a] + SUM[b] / N[b] - 2 * ov; worst = MAX[a] + MAX[b] - 2 * ov
        row("time", "frame path: `pep_to_fap()` + encode 1 frame INTRA_ONLY", target_text(TL[ti]), seq_text(SL[si]), fmt(mean), "<= " fmt(worst), "cycles/frame",
            sprintf("%.1f %% of a 40 ms frame (mean); the worst case is bounded by the sum of both worst cases (%.1f %%)", mean / 6400, worst / 6400))
    }
    for (i = 1; i <= nlib; i++) {
        kv(LIBSZ[i])
        row("size", "library, all of src/ (sum of objects)", target_text(F["target"]), "every function, flags above", F["flash"], "", "bytes flash", "RAM (data+bss): " F["ram"] " B")
    }
    for (i = 1; i <= nelf; i++) {
        kv(ELFSZ[i]); w = substr(F["what"], 5); cfg = F["config"]; gsub(/,/, ", ", cfg)
        if (w == "frame_path") w = "firmware: PEPs -> `pep_to_fap()` -> 1 encoded frame (`bench/size_frame.c`)"
        if (w == "serial_demo") w = "firmware: serial demo (examples/serial_demo, mk/demo.mk)"
        row("size", w, target_text(F["target"]), cfg ", linked with --gc-sections", F["flash"], "", "bytes flash", "static RAM (data+bss): " F["ram"] " B, stack not included")
    }
    # sizeof: one row per type, the targets side by side
    for (i = 1; i <= nszof; i++) {
        kv(SZOF[i]); ty = F["type"]
        if (!(ty in SZT)) { SZT[ty] = ++ntypes; TYPES[ntypes] = ty }
        SZV[ty] = SZV[ty] (SZV[ty] == "" ? "" : " / ") F["bytes"]
        SZW[ty] = SZW[ty] (SZW[ty] == "" ? "" : " / ") target_text(F["target"])
    }
    for (i = 1; i <= ntypes; i++)
        row("size", "`sizeof(" TYPES[i] ")`", SZW[TYPES[i]], "", SZV[TYPES[i]], "", "bytes", TYPES[i] == "pepfap_fba_enc_t" ? "INTER adds a caller-owned workspace: see the workspace rows and SPEC.md section 5" : "")
    for (i = 1; i <= nnote; i++) {
        kv(NOTES[i])
        row("size", "INTER workspace the sequence needs", target_text(F["target"]), seq_text(F["target"] ~ /demo/ ? "demo" : "emot"), 2 * F["need"], "", "bytes", F["need"] " words (pepfap_fba_enc_work_words); this program has " 2 * F["have"] " B, so it runs no INTER stream")
    }
    row("bits", "raw 16-bit FAPs (comparison)", "", "40 PEP FAPs x 16 bit", 640, 640, "bits/frame", sprintf("%.1f kbit/s at 25 fps; lowest 8N1 rate: %s baud", 640 * 25 / 1000, baud(640, 25)))
    for (i = 1; i <= nencb; i++) {
        kv(ENCB[i]); m = F["sum"] / F["frames"]
        row("bits", "MPEG-4 FBA stream, frame path above", "", seq_text(F["seq"]) ", " F["profile"] ", fap_quant " F["quant"] ", start codes", sprintf("%.1f", m), F["max"], "bits/frame",
            sprintf("%d frames; %.2f kbit/s at 25 fps (mean); lowest 8N1 rate for the worst frame in 40 ms: %s baud", F["frames"], m * 25 / 1000, baud(F["max"], 25)))
    }
    for (i = 1; i <= nfba; i++) {
        split(FBA[i], fr, "|")
        prof = fr[2] == "intra" ? "INTRA_ONLY" : fr[2] == "inter/25" ? "INTER, intra every 25" : fr[2] == "inter/0" ? "INTER, intra when needed" : fr[2]
        row("bits", "MPEG-4 FBA stream (bench_fba)", "", fr[1] ", " prof ", fap_quant 1, start codes", fr[4], fr[5], "bits/frame",
            sprintf("%s frames; %.2f kbit/s at 25 fps (mean); lowest 8N1 rate for the worst frame in 40 ms: %s baud", fr[3], fr[4] * 25 / 1000, baud(fr[5], 25)))
    }
    for (i = 1; i <= nbits; i++) {
        kv(BITS[i])
        cfg = F["source"] " " F["coding"]
        if (F["profile"] != "") cfg = F["source"] ", " F["profile"] ", fap_quant " F["quant"]
        if (F["coding"] == "fba_integrity") cfg = seq_text(F["source"] == "interpolation_emot.fap" ? "emot" : F["source"]) ", " F["profile"] ", fap_quant " F["quant"] ", start codes + integrity field (CRC-16), as on the UART"
        if (F["coding"] == "fba_integrity_fit") cfg = seq_text(F["source"]) ", " F["profile"] ", fap_quant " F["quant"] ", symmetric mode, fitted intra ranges (tables every " F["table_period"] " frames), start codes + CRC-16: the serial demo link"
        if (F["coding"] == "fap_text") cfg = F["source"] ", ASCII .fap as the strict writer writes it"
        if (F["coding"] == "fap_text_as_file") cfg = F["source"] ", ASCII .fap as the file holds it"
        row("bits", F["coding"] ~ /fap_text/ ? "ASCII .fap text (comparison)" : "MPEG-4 FBA stream on the link", "", cfg, F["mean"], F["max"], "bits/frame",
            sprintf("%d frames; %.2f kbit/s at 25 fps (mean); lowest 8N1 rate for the worst frame in 40 ms: %s baud", F["frames"], F["mean"] * 25 / 1000, baud(F["max"], 25)) \
            (F["h0_levels"] == "" ? "" : sprintf("; coded values: %s bits/frame as uniform intra symbols, zero-order entropy %s (levels) / %s (level differences)", F["payload"], F["h0_levels"], F["h0_diffs"])))
    }
    for (i = 1; i <= nlchk; i++) {
        kv(LCHK[i])
        row("check", "link encoder bytes = general encoder bytes, frame by frame", target_text(F["target"]), seq_text(F["seq"]) ", " F["frames"] " frames", "", "", "",
            (F["equal"] == F["frames"] && F["failures"] + 0 == 0 ? "yes" : "NO") ": " F["equal"] " of " F["frames"] " frames equal, " F["failures"] " failed calls")
    }
    for (i = 1; i <= nchk; i++) {
        g = CHKS[i]; split(g, gs, " ")
        row("check", "outputs identical on every target", CHKT[g] " programs", seq_text(gs[1]) ", " gs[2] " frames", "", "", "",
            (CHKBAD[g] == "" ? "yes" : "NO, differ:" CHKBAD[g]) sprintf(" (FNV-1a of every output: pep_to_fap on %d, INTRA_ONLY stream on %d, INTER stream on %d programs)", CHKN[g, "pep"], CHKN[g, "enc_intra"], CHKN[g, "enc_inter"]) (CHKFAIL[g] == "" ? "" : "; errors:" CHKFAIL[g]))
    }
    for (i = 1; i <= ntrc; i++) {
        kv(TRC[i])
        row("check", "icount = block-trace instruction counts", target_text(F["target"]), "every sequence and probe", "", "", "",
            (F["diff"] == 0 ? "yes: " : "NO: ") F["same"] " of " F["same"] + F["diff"] " probes identical (sum and worst case; `make bench-arm-trace`)")
    }
    for (i = 1; i <= nfail; i++) print "| n/a | " FAILS[i] " | | | | | | |"
}' || { echo "report.sh: the table could not be made" >&2; exit 1; }
if [ -f "$res/fba_bits.md" ]; then
    echo
    echo "## Encoder bit rates per file, profile and fap_quant (\`bench/fba_bits.c\`)"
    echo
    sed 's/^###* .*//' "$res/fba_bits.md" | sed '/./,$!d'
fi
cat <<'NOTES'

## How each number is measured

- **Time on the ATmega328P** (`bench/avr/target.c`): the library and the harness are built with
  avr-gcc and run under simavr at 16 MHz. The 328P's 2 KB RAM cannot hold the INTER workspace
  (about 10 KB, see the workspace rows), so the INTER profile runs on an ATmega1284P (16 KB RAM, the
  same AVR core, 2-byte program counter, identical instruction timings: its `pep_to_fap()` rows and the demo's
  INTRA_ONLY row equal the 328P's). The 328P's 32 KB flash holds either the PEP or the FAP frames of
  `interpolation_emot.fap` with the library, not both: one program each, and the FAP program encodes
  every second frame (an INTRA_ONLY frame does not depend on the frames before it). Timer1 at
  prescaler 1 counts CPU cycles; it is restarted before each call and read right after it, with
  an overflow interrupt extending it to 32 bits.
  The cost of an empty measurement is subtracted. "worst" is the slowest single call of the
  sequence. The share of a frame is cycles / (16 MHz x 40 ms = 640 000 cycles).
- **Stack**: before each call the free RAM below the stack pointer is painted with a pattern;
  after it, the deepest changed byte, counted from the caller's stack pointer, gives the call's
  own stack use (return address, saved registers, locals). AVR: simavr; Cortex-M: qemu. This is
  a measurement along the paths the sequences exercised, not a static bound.
- **Instructions on Cortex-M0+ / M4** (`bench/arm/`): bare-metal ELFs run in qemu-system-arm
  (`microbit` is a Cortex-M0, the same ARMv6-M instruction set as the M0+ the code is compiled for;
  `mps2-an386` is a Cortex-M4). Debian's qemu has no instruction-count plugins. With
  `-icount shift=8` qemu's virtual clock advances exactly 256 ns per executed instruction, and a
  timer read sees the clock up to that instruction; SysTick (board clock: 62.5 ns / 40 ns per
  tick) is read before and after each call, so instructions = ticks x tick period / 256 ns, exact
  because one instruction is several ticks. `make bench-arm-trace` counts the same programs a second
  way, from qemu's log of every executed translated block (`-d in_asm,exec,nochain`, summed by
  `bench/arm/count.awk`; about 10 minutes), and compares: when it has run on the current programs
  the table has a "check" row. These are instructions, not cycles: on an M0+ most take 1 cycle,
  loads/stores 2, taken branches 2-3, so cycles are roughly 1.2-1.5x the count; the M0+ has no
  hardware divider (divisions are `__aeabi_idiv` calls, counted); M4 flash wait states are not
  modelled.
- **Instructions on the host**: `valgrind --tool=callgrind`, collection switched on only around each
  call (client requests), one dump per call; repeatable to the instruction.
- **Sizes**: every `src/*.c` compiled for the target with the flags above; "library" is the sum over
  the objects (everything, as if all were linked). `sizeof` values are read from symbol sizes of
  arrays declared as large as each type (`bench/sizeof_probe.c`), so nothing has to run.
- **Inputs**: `interpolation_emot.fap` (224 frames, crystal-ttvs) is turned into const tables at build
  time (`bench/gen_seq.c`); its FAP frames are encoded as they are, and for `pep_to_fap()` PEP frames
  are derived from it (each PEP = its key FAP / the file's largest |key FAP|, with the sign of paper
  Table 2 / B.4). The demo script is the serial demo's built-in default, played on the host by its own
  player (`examples/serial_demo/script.c`) into a PEP table; its frames go through `pep_to_fap()` and
  then the encoder.
- **Worst case** (issue 11): the `slow PEPs` and `slow FAP frames` rows come from inputs chosen to be
  slow, generated on the target from the frame number (`bench/slow.h`, `bench/seq_slowpep.c`,
  `bench/seq_slowfap.c`; own programs `*_slow`): all 4096 combinations of every PEP at +1 or -1 (every
  key extreme, alpha sign and coupling saturation; no PEP is 0, so nothing is skipped) and 1024
  pseudo-random PEP frames in [-1.25, 1.25]; FAP frames of the 40 PEP FAPs at their range limits,
  ramps of +60 quantised levels a frame (the largest difference the default inter range codes: the
  slowest adaptive-model updates), random values in and beyond the range. "worst" is the largest
  count over all of them; the CHECK lines prove the same outputs on every target.
- **Link budget**: kbit/s = bits/frame x 25 / 1000. The baud column is the lowest standard UART rate
  that sends the **worst** frame, rounded up to whole bytes at 10 bits per byte (8N1), within one
  40 ms frame period (no buffering across frames).
NOTES
# the live view (make bench-view, bench/view_bench.py), when it ran: its lines as they are
if [ -f "$res/../view.txt" ]; then
    echo
    echo "## Live view: \`pepfap view\` (make bench-view, bench/view_bench.py)"
    echo
    echo "Latency from the pty write of a frame's last byte to the event at an SSE client on loopback, the"
    echo "server's own share, and the frames a headless Chromium page draws per second (software WebGL,"
    echo "no GPU). Wall-clock figures on a loaded 2-core host: indicative, not a test."
    echo
    echo '```'
    cat "$res/../view.txt"
    echo '```'
fi
} > "$out.tmp" || { rm -f "$out.tmp"; exit 1; }
mv "$out.tmp" "$out"
cat "$out"
