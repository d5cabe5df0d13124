/* SPDX-License-Identifier: Zlib */
/*
 * Cycles of the firmware link encoder (include/pepfap_fba_link.h) on the ATmega328P under
 * simavr (make bench-link-avr): one frame, and the frame path pep_to_fap() + one frame, over the
 * serial demo's script (bench/demo_peps.c), the slow PEPs (bench/seq_slowpep.c: every sign
 * corner + random) and the slow FAP frames (bench/seq_slowfap.c: limits, ramps, random, 2x range),
 * in two configurations:
 *   q1    issue 11's: fap_quant 1, built-in ranges, start codes, all 40 PEP-driven FAPs
 *   demo  the serial demo's link: fap_quant 8, fitted ranges (tables every 50 frames), start
 *         codes, CRC, symmetric mode (pepfap_fap_lr_drop_right())
 * Timer1 at prescaler 1 counts CPU cycles, its overflow interrupt the high bits; the cost of an
 * empty measurement is subtracted. Every frame is also encoded by the general encoder (not
 * timed) and the bytes compared: "equal" counts the frames whose bytes agree, on a 16-bit-int
 * core (tests/test_fba_link.c does the same on the host), and "hash" is an FNV-1a of the link's
 * bytes. Output: RESULT lines (bench/report.sh) and a CHECK line per run on UART0.
 */
#include <string.h>

#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>
#include <avr/avr_mcu_section.h>

#include "bench.h"
#include "pepfap_fba_link.h"
#include "probe.h"    /* probe_timer_start / stop: Timer1 counts cycles */
#include "sim_uart.h" /* putc0, putu */

AVR_MCU(16000000UL, "atmega328p");

extern const bench_seq_t bench_seq_slowpep, bench_seq_slowfap;
#ifdef LINK_HAVE_DEMO
extern const bench_seq_t bench_seq_demo;
#endif

/* For bench/avr/avrprof.c (a per-function profile): called after each timed link frame, the
 * probe number in r22 as bench_probe_commit() has it. */
volatile uint8_t prof_sink;
__attribute__((noinline)) void link_prof_commit(const void *where, uint8_t probe);
__attribute__((noinline)) void link_prof_commit(const void *where, uint8_t probe)
{
    prof_sink = (uint8_t)(probe + (where != NULL));
}

typedef struct {
    uint32_t n, sum, max, at; /* at: the frame of the max */
} stat_t;

static void stat_add(stat_t *s, uint32_t c)
{
    if (c > s->max) {
        s->max = c;
        s->at = s->n;
    }
    s->n++;
    s->sum += c;
}

void bench_print(const char *text)
{
    while (*text)
        putc0(*text++);
}

static void put_result(const char *cfg, const char *seq, const char *probe, const stat_t *s)
{
    bench_print("RESULT seq=");
    bench_print(cfg);
    putc0('_');
    bench_print(seq);
    bench_print(" probe=");
    bench_print(probe);
    putu(" n=", s->n);
    putu(" sum=", s->sum);
    putu(" max=", s->max);
    bench_print(" unit=cycles\n");
}

void bench_flash_read(void *dst, const void *flash_src, size_t n) { memcpy_P(dst, flash_src, n); }

static pepfap_pep_frame_t pep;
static pepfap_fap_frame_t fap;
static pepfap_fba_link_t link;
static pepfap_fba_enc_t enc;
static pepfap_fba_ranges_t ranges;
static uint8_t out_link[PEPFAP_FBA_LINK_FRAME_BYTES_MAX], out_gen[PEPFAP_FBA_FRAME_BYTES_MAX];
static uint32_t overhead;

static const pepfap_fba_link_config_t configs[2] = {
    {&pepfap_fba_link_q1, 25, PEPFAP_FBA_START_CODES, 0},
    {&pepfap_fba_link_q8_fitted, 25, PEPFAP_FBA_START_CODES | PEPFAP_FBA_INTEGRITY, 50}};
static const char *const config_names[2] = {"q1", "demo"};

/* One run: every frame of seq through pep_to_fap() (PEP sequences) and the link encoder. */
static void run(unsigned ci, const bench_seq_t *seq)
{
    pepfap_fba_config_t ec;
    stat_t st_link = {0, 0, 0, 0}, st_path = {0, 0, 0, 0};
    uint32_t equal = 0, hash = 2166136261u, c;
    unsigned i;
    size_t k, la = 0, lb = 0;
    int has_pep = seq->gen_pep != NULL || seq->pep != NULL, bad = 0;
    if (pepfap_fba_link_enc_config(&configs[ci], &ec, &ranges) < 0 || pepfap_fba_link_init(&link, &configs[ci]) < 0 ||
        pepfap_fba_enc_init(&enc, &ec, NULL, 0) < 0)
        bad = 1;
    for (i = 0; i < seq->count && !bad; i++) {
        uint32_t c_pep = 0;
        if (has_pep) { /* pep_to_fap() timed too: the frame path of this frame */
            if (seq->gen_pep)
                seq->gen_pep(i, pep.value);
            else
                memcpy_P(pep.value, seq->pep[i], sizeof pep.value);
            memcpy(pep.right, pep.value, sizeof pep.right);
            probe_timer_start();
            bad |= pep_to_fap(&pep, PEPFAP_DEFAULT_OPTIONS, &fap) < 0;
            c_pep = probe_timer_stop() - overhead;
        } else {
            memset(&fap, 0, sizeof fap);
            seq->gen_fap(i, &fap);
        }
        if (ci == 1u) /* symmetric mode, as the demo (not timed: the demo's own step) */
            (void)pepfap_fap_lr_drop_right(&fap);
        probe_timer_start();
        bad |= pepfap_fba_link_frame(&link, &fap, out_link, sizeof out_link, &la) < 0;
        c = probe_timer_stop() - overhead;
        link_prof_commit(seq, (uint8_t)(1u + ci));
        stat_add(&st_link, c);
        stat_add(&st_path, c_pep + c);
        bad |= pepfap_fba_enc_frame(&enc, &fap, out_gen, sizeof out_gen, &lb) < 0;
        equal += la == lb && memcmp(out_link, out_gen, la) == 0;
        for (k = 0; k < la; k++)
            hash = (hash ^ out_link[k]) * 16777619u;
    }
    put_result(config_names[ci], seq->name, "link_frame", &st_link);
    if (has_pep)
        put_result(config_names[ci], seq->name, "frame_path", &st_path);
    bench_print("CHECK seq=");
    bench_print(config_names[ci]);
    putc0('_');
    bench_print(seq->name);
    putu(" frames=", seq->count);
    putu(" equal=", equal);
    putu(" failures=", (uint32_t)bad);
    putu(" hash=", hash);
    putu(" worst_frame=", st_link.at); /* the frame of the link_frame max (from 0) */
    putc0('\n');
}

int main(void)
{
    unsigned ci;
    UCSR0B = _BV(TXEN0);
    probe_timer_start();
    overhead = probe_timer_stop();
    for (ci = 0; ci < 2u; ci++) {
#ifdef LINK_HAVE_DEMO
        run(ci, &bench_seq_demo);
#endif
        run(ci, &bench_seq_slowpep);
        run(ci, &bench_seq_slowfap);
    }
    bench_print("BENCH end\n");
    while (!(UCSR0A & _BV(TXC0)))
        ;
    cli();
    sleep_cpu();
    return 0;
}
