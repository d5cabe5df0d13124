/* SPDX-License-Identifier: Zlib */
/*
 * bench.h on Cortex-M0+ (qemu machine "microbit", an ARMv6-M core like the M0+) and Cortex-M4
 * (qemu machine "mps2-an386"), bare metal, output by semihosting.
 *
 * Debian's qemu has no instruction-count plugin. Two ways of counting, both exact, one program:
 *
 *  icount (default, fast): qemu runs with "-icount shift=BENCH_ICOUNT_SHIFT", so its virtual
 *    clock advances exactly 2^shift ns per instruction executed, and a read of a timer register
 *    sees the count up to that very instruction. SysTick, clocked by the board's system clock
 *    (period BENCH_TICK_PS), is read before and after each call; instructions =
 *    ticks * period / 2^shift, rounded. With 2^shift larger than the tick period, every
 *    instruction advances the timer by more than one tick, so the rounding is exact.
 *  trace (bench-arm-trace, slow, a cross-check): bench/arm/count.awk reads qemu's
 *    "-d in_asm,exec,nochain" log, learns how many instructions each translated block holds, and
 *    adds up the blocks executed between bench_mark_begin() and bench_mark_end(); the
 *    bench_mark_tag_*() function called next names the sequence and probe.
 * No interrupts are enabled in either mode.
 *
 * Stack: painted below the probe's stack pointer before the call and scanned after it, counted
 * from the caller's stack pointer (BENCH_SP()), as on AVR.
 */
#include <string.h>

#include "bench.h"
#include "bench_row.h"

#define PAINT 0xA5A5A5A5u
#define PAINT_WORDS 1024u /* 4 KB below the caller's frame (the M0 board has 16 KB RAM) */

#ifndef BENCH_ICOUNT_SHIFT
#define BENCH_ICOUNT_SHIFT 8 /* 256 ns per instruction */
#endif
#ifndef BENCH_TICK_PS
#define BENCH_TICK_PS 40000u /* mps2-an386: 25 MHz system clock */
#endif
#define MAX_SEQS 2

#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)

typedef struct {
    uint32_t n, sum_lo, sum_hi, min, max;
} stat_t;

static uint32_t *paint_top;
static uint32_t stack_max[BENCH_NUM_PROBES];
static stat_t stats[MAX_SEQS][BENCH_NUM_PROBES];
static const bench_seq_t *seq_slot[MAX_SEQS];
static uint32_t tick_start, pending_ticks;

void bench_flash_read(void *dst, const void *flash_src, size_t n) { memcpy(dst, flash_src, n); }

static int semihost(int op, const void *arg)
{
    register int r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

void bench_print(const char *text) { (void)semihost(0x04 /* SYS_WRITE0 */, text); }

void bench_print_u32(const char *key, uint32_t value)
{
    char buf[48];
    char digits[11];
    unsigned k = 0, n = 0;
    buf[n++] = ' ';
    while (*key && n < 30) buf[n++] = *key++;
    buf[n++] = '=';
    do {
        digits[k++] = (char)('0' + (char)(value % 10u));
        value /= 10u;
    } while (value);
    while (k) buf[n++] = digits[--k];
    buf[n] = '\0';
    bench_print(buf);
}

/* Markers: empty and never inlined, so that each is a block of its own in the trace.
 * begin / end bracket the call; a tag marker right after names the count (sequence_probe). */
#define MARK(name) \
    __attribute__((noinline, used)) void bench_mark_##name(void) { __asm__ volatile(""); }
MARK(begin)
MARK(end)
#define MARK_PROBES(seq) \
    MARK(tag_##seq##_empty) MARK(tag_##seq##_pep_to_fap) MARK(tag_##seq##_enc_intra_only) \
    MARK(tag_##seq##_enc_inter_intra) MARK(tag_##seq##_enc_inter_inter)
MARK_PROBES(emot)
MARK_PROBES(demo)
MARK(tag_other)

typedef void (*mark_fn)(void);
static const mark_fn tags_emot[BENCH_NUM_PROBES] = {
    bench_mark_tag_emot_empty, bench_mark_tag_emot_pep_to_fap, bench_mark_tag_emot_enc_intra_only,
    bench_mark_tag_emot_enc_inter_intra, bench_mark_tag_emot_enc_inter_inter};
static const mark_fn tags_demo[BENCH_NUM_PROBES] = {
    bench_mark_tag_demo_empty, bench_mark_tag_demo_pep_to_fap, bench_mark_tag_demo_enc_intra_only,
    bench_mark_tag_demo_enc_inter_intra, bench_mark_tag_demo_enc_inter_inter};

extern uint32_t _ebss;
static uint32_t *paint_low;
static uint32_t pending_depth;

static uintptr_t caller_sp;

__attribute__((noinline)) void bench_probe_begin_at(uintptr_t sp)
{
    uint32_t *p;
    uint32_t here;
    caller_sp = sp;
    paint_top = (uint32_t *)((uintptr_t)&here & ~(uintptr_t)3) - 8;
    paint_low = paint_top - PAINT_WORDS;
    if (paint_low < &_ebss) paint_low = &_ebss; /* never over .bss (16 KB board) */
    for (p = paint_low; p < paint_top; p++) *p = PAINT;
    SYST_CSR = 0;
    SYST_RVR = 0xFFFFFFu;
    SYST_CVR = 0; /* any write clears it; it reloads on the first tick */
    SYST_CSR = 5; /* enable, processor clock, no interrupt */
    bench_mark_begin();
    tick_start = SYST_CVR;
}

__attribute__((noinline)) void bench_probe_end(void)
{
    uint32_t *p;
    uint32_t now = SYST_CVR;
    bench_mark_end();
    pending_ticks = (tick_start - now) & 0xFFFFFFu; /* 24-bit down counter */
    SYST_CSR = 0;
    pending_depth = 0;
    for (p = paint_low; p < paint_top; p++)
        if (*p != PAINT) {
            /* full descending stack: the callee's pushes go below the caller's SP */
            pending_depth = (uint32_t)(caller_sp - (uintptr_t)p);
            break;
        }
}

void bench_probe_commit(const bench_seq_t *seq, bench_probe_t probe)
{
    const mark_fn *tags = seq->name[0] == 'e' ? tags_emot : seq->name[0] == 'd' ? tags_demo : NULL;
    unsigned k;
    uint32_t insns;
    stat_t *st = NULL;
    if (tags) tags[probe]();
    else bench_mark_tag_other();
    if (pending_depth > stack_max[probe]) stack_max[probe] = pending_depth;
    insns = (uint32_t)(((uint64_t)pending_ticks * BENCH_TICK_PS + (1u << BENCH_ICOUNT_SHIFT) * 500u) /
                       ((1u << BENCH_ICOUNT_SHIFT) * 1000u));
    for (k = 0; k < MAX_SEQS && st == NULL; k++) {
        if (seq_slot[k] == NULL) seq_slot[k] = seq;
        if (seq_slot[k] == seq) st = &stats[k][probe];
    }
    if (st == NULL) return;
    if (st->n == 0 || insns < st->min) st->min = insns;
    if (insns > st->max) st->max = insns;
    st->sum_lo += insns;
    if (st->sum_lo < insns) st->sum_hi++;
    st->n++;
}

extern const bench_seq_t *const bench_sequences[];

int main(void)
{
    unsigned s, p;
    bench_print("BENCH start\n");
    for (s = 0; bench_sequences[s] != NULL; s++)
        (void)bench_run(bench_sequences[s]);
    for (s = 0; s < MAX_SEQS && seq_slot[s]; s++)
        for (p = 0; p < BENCH_NUM_PROBES; p++) {
            const stat_t *st = &stats[s][p];
            if (st->n == 0) continue;
            BENCH_PRINT_ROW("ICOUNT unit=instructions", seq_slot[s], (bench_probe_t)p, st);
            bench_print("\n");
        }
    for (p = 0; p < BENCH_NUM_PROBES; p++) {
        bench_print("STACK probe=");
        bench_print(bench_probe_name((bench_probe_t)p));
        bench_print_u32("bytes", stack_max[p]);
        bench_print("\n");
    }
    bench_print("BENCH end\n");
    return 0;
}
