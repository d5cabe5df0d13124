/*
 * bench.h on Cortex-M0+ (qemu machine "microbit", an ARMv6-M core like the M0+) and Cortex-M4
 * (qemu machine "mps2-an386"), bare metal, output by semihosting.
 *
 * Debian's qemu has no instruction-count plugin, so counting happens outside the program:
 * bench/arm/count.awk reads qemu's "-d in_asm,exec,nochain" log, learns how many instructions
 * each translated block holds, and adds up the blocks executed between a call of
 * bench_mark_begin() and the next call of one of the bench_mark_end_*() functions; the end
 * function's name says which sequence and probe the count belongs to. Nothing interrupts the
 * program (no timers, no IRQs enabled), so every block that starts also runs to its end and the
 * count is exact. The EMPTY probe gives the overhead of the markers themselves.
 *
 * Stack: painted below the stack pointer before the probe and scanned after it, as on AVR.
 */
#include <string.h>

#include "bench.h"

#define PAINT 0xA5A5A5A5u
#define PAINT_WORDS 1024u /* 4 KB below the caller's frame (the M0 board has 16 KB RAM) */

static uint32_t *paint_top;
static uint32_t stack_max[BENCH_NUM_PROBES];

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

/* Markers: empty and never inlined, so that each is a block of its own in the trace. */
#define MARK(name) \
    __attribute__((noinline, used)) void bench_mark_##name(void) { __asm__ volatile(""); }
MARK(begin)
#define MARK_PROBES(seq) \
    MARK(end_##seq##_empty) MARK(end_##seq##_pep_to_fap) MARK(end_##seq##_enc_intra_only) \
    MARK(end_##seq##_enc_inter_intra) MARK(end_##seq##_enc_inter_inter)
MARK_PROBES(emot)
MARK_PROBES(demo)
MARK(end_other)

typedef void (*mark_fn)(void);
static const mark_fn marks_emot[BENCH_NUM_PROBES] = {
    bench_mark_end_emot_empty, bench_mark_end_emot_pep_to_fap, bench_mark_end_emot_enc_intra_only,
    bench_mark_end_emot_enc_inter_intra, bench_mark_end_emot_enc_inter_inter};
static const mark_fn marks_demo[BENCH_NUM_PROBES] = {
    bench_mark_end_demo_empty, bench_mark_end_demo_pep_to_fap, bench_mark_end_demo_enc_intra_only,
    bench_mark_end_demo_enc_inter_intra, bench_mark_end_demo_enc_inter_inter};

__attribute__((noinline)) void bench_probe_begin(void)
{
    uint32_t *p;
    uint32_t here;
    paint_top = (uint32_t *)((uintptr_t)&here & ~(uintptr_t)3) - 8;
    for (p = paint_top - PAINT_WORDS; p < paint_top; p++) *p = PAINT;
    bench_mark_begin();
}

__attribute__((noinline)) void bench_probe_end(const bench_seq_t *seq, bench_probe_t probe)
{
    const mark_fn *marks = seq->name[0] == 'e' ? marks_emot : seq->name[0] == 'd' ? marks_demo : NULL;
    uint32_t *p;
    if (marks) marks[probe]();
    else bench_mark_end_other();
    for (p = paint_top - PAINT_WORDS; p < paint_top; p++)
        if (*p != PAINT) {
            uint32_t depth = (uint32_t)((uintptr_t)paint_top - (uintptr_t)p) + 32u;
            if (depth > stack_max[probe]) stack_max[probe] = depth;
            break;
        }
}

extern const bench_seq_t *const bench_sequences[];

int main(void)
{
    unsigned s, p;
    bench_print("BENCH start\n");
    for (s = 0; bench_sequences[s] != NULL; s++)
        (void)bench_run(bench_sequences[s]);
    for (p = 0; p < BENCH_NUM_PROBES; p++) {
        bench_print("STACK probe=");
        bench_print(bench_probe_name((bench_probe_t)p));
        bench_print_u32("bytes", stack_max[p]);
        bench_print("\n");
    }
    bench_print("BENCH end\n");
    return 0;
}
