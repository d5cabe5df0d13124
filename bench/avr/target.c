/* SPDX-License-Identifier: Zlib */
/*
 * bench.h on the ATmega328P (and the ATmega1284P for the INTER profile) under simavr.
 *
 * Cycles: Timer1 at prescaler 1 counts CPU cycles (simavr models it exactly); its overflow
 * interrupt extends it to 32 bits. A probe restarts the timer at 0 and reads it at the end with
 * interrupts off (a pending overflow with a small count is added). The EMPTY probe's count (probe overhead) is printed and
 * subtracted by the report. The overflow interrupt costs some 25 cycles per 65536 (< 0.05 %).
 *
 * Stack: bench_probe_begin() paints the free RAM between the end of .bss/heap and (16 bytes below)
 * its own stack pointer; bench_probe_end() finds the deepest byte that changed. The depth is
 * counted from the caller's stack pointer (BENCH_SP(), taken where the measured call is made), so
 * it is the callee's own use (return address, saved registers, locals): what a firmware has to
 * leave free. Uses under about 20 bytes do not reach the painted area and read as 0.
 *
 * Output: UART0 (simavr prints it on stdout), then cli + sleep ends the simulation.
 */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>
#include <string.h>

#include <avr/avr_mcu_section.h> /* simavr: -I/usr/include/simavr */
#include "bench.h"
#include "bench_row.h"
#include "probe.h" /* probe_timer_start / stop: Timer1 counts cycles */

#ifndef F_CPU
#define F_CPU 16000000UL
#endif
#if defined(__AVR_ATmega1284P__)
AVR_MCU(F_CPU, "atmega1284p");
#elif defined(__AVR_ATmega2560__)
AVR_MCU(F_CPU, "atmega2560");
#else
AVR_MCU(F_CPU, "atmega328p");
#endif

#define PAINT 0xA5u
#define MAX_SEQS 2

typedef struct {
    uint32_t n, sum_lo, sum_hi, max, min;
    uint16_t stack_max;
} stat_t;

static stat_t stats[MAX_SEQS][BENCH_NUM_PROBES];
static const bench_seq_t *seq_slot[MAX_SEQS];
static uint8_t *paint_low, *paint_high;
static uintptr_t caller_sp;

extern uint8_t __heap_start;

void bench_flash_read(void *dst, const void *flash_src, size_t n) { memcpy_P(dst, flash_src, n); }

static void uart_putc(char c)
{
    while (!(UCSR0A & _BV(UDRE0)))
        ;
    UCSR0A |= _BV(TXC0); /* clear "transmit complete"; main() waits for it at the end */
    UDR0 = (uint8_t)c;
}

void bench_print(const char *text)
{
    while (*text)
        uart_putc(*text++);
}

void bench_print_u32(const char *key, uint32_t value)
{
    char digits[11];
    unsigned k = 0;
    uart_putc(' ');
    bench_print(key);
    uart_putc('=');
    do {
        digits[k++] = (char)('0' + (char)(value % 10u));
        value /= 10u;
    } while (value);
    while (k)
        uart_putc(digits[--k]);
}

__attribute__((noinline)) void bench_probe_begin_at(uintptr_t sp)
{
    uint8_t *p;
    caller_sp = sp;
    /* Paint from above the heap start to 16 bytes below this frame. */
    paint_low = &__heap_start + 16;
    paint_high = (uint8_t *)SP - 16;
    for (p = paint_low; p < paint_high; p++)
        *p = PAINT;
    probe_timer_start();
}

static stat_t *slot(const bench_seq_t *seq, bench_probe_t probe)
{
    unsigned s;
    for (s = 0; s < MAX_SEQS; s++) {
        if (seq_slot[s] == NULL) seq_slot[s] = seq;
        if (seq_slot[s] == seq) return &stats[s][probe];
    }
    return NULL;
}

static uint32_t pending_cycles;
static uint16_t pending_depth;

__attribute__((noinline)) void bench_probe_end(void)
{
    uint8_t *p;
    pending_cycles = probe_timer_stop();
    TIFR1 = _BV(TOV1);
    pending_depth = 0;
    for (p = paint_low; p < paint_high; p++)
        if (*p != PAINT) {
            /* AVR SP points at the next free byte: the call writes at SP and below */
            pending_depth = (uint16_t)(caller_sp + 1u - (uintptr_t)p);
            break;
        }
}

void bench_probe_commit(const bench_seq_t *seq, bench_probe_t probe)
{
    uint32_t cycles = pending_cycles;
    stat_t *st = slot(seq, probe);
    if (st == NULL) return;
    if (st->n == 0 || cycles < st->min) st->min = cycles;
    if (cycles > st->max) st->max = cycles;
    if (pending_depth > st->stack_max) st->stack_max = pending_depth;
    st->sum_lo += cycles;
    if (st->sum_lo < cycles) st->sum_hi++;
    st->n++;
}

static void report(void)
{
    unsigned s, p;
    for (s = 0; s < MAX_SEQS && seq_slot[s]; s++)
        for (p = 0; p < BENCH_NUM_PROBES; p++) {
            const stat_t *st = &stats[s][p];
            if (st->n == 0) continue;
            BENCH_PRINT_ROW("RESULT unit=cycles", seq_slot[s], (bench_probe_t)p, st);
            bench_print_u32("stack", st->stack_max);
            bench_print("\n");
        }
}

extern const bench_seq_t *const bench_sequences[];

int main(void)
{
    unsigned s;
    /* 8N1 at 2 Mbaud (U2X, UBRR 0): simavr sleeps 1 us on every poll of a busy UART, so a slow
     * rate would make the run take minutes of wall time. simavr prints what is sent. */
    UCSR0A = _BV(U2X0);
    UBRR0H = 0;
    UBRR0L = 0;
    UCSR0B = _BV(TXEN0);
    UCSR0C = _BV(UCSZ01) | _BV(UCSZ00);
    bench_print("BENCH start\n");
    for (s = 0; bench_sequences[s] != NULL; s++)
        (void)bench_run(bench_sequences[s]);
    report();
    bench_print("BENCH end\n");
    while (!(UCSR0A & _BV(TXC0)))
        ;
    cli();
    sleep_enable();
    sleep_cpu();
    return 0;
}
