/* SPDX-License-Identifier: Zlib */
/*
 * Timer1 as a CPU cycle counter on the AVR under simavr (which models it exactly), shared by the
 * cycle benches target.c (bench.h's probes) and link_cycles.c: prescaler 1, its overflow
 * interrupt extends the count to 32 bits (some 25 cycles per 65536, < 0.05 %). Include it in one
 * file of a program: it defines the overflow interrupt.
 */
#ifndef BENCH_AVR_PROBE_H
#define BENCH_AVR_PROBE_H

#include <stdint.h>

#include <avr/interrupt.h>
#include <avr/io.h>

static volatile uint16_t probe_overflows;
ISR(TIMER1_OVF_vect) { probe_overflows++; }

/* The count from 0, interrupts on; the last instruction starts the timer. */
static inline void probe_timer_start(void)
{
    probe_overflows = 0;
    TCCR1A = 0;
    TCCR1B = 0;
    TCNT1 = 0;
    TIFR1 = _BV(TOV1);
    TIMSK1 = _BV(TOIE1);
    sei();
    TCCR1B = _BV(CS10); /* prescaler 1 */
}

/* Interrupts off (they stay off), the count read, the timer stopped: the cycles since the start.
 * TCNT1 is read while the timer runs (simavr only updates it for a running timer); an overflow
 * the interrupt has not seen yet (flag set, count still small) is added. */
static inline uint32_t probe_timer_stop(void)
{
    uint32_t c;
    cli();
    c = TCNT1;
    if ((TIFR1 & _BV(TOV1)) && c < 0x8000u)
        probe_overflows++;
    TCCR1B = 0;
    return c + ((uint32_t)probe_overflows << 16);
}

#endif
