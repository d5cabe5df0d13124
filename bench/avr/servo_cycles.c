/* SPDX-License-Identifier: Zlib */
/*
 * Cycles of pepfap_servo_update() alone on the ATmega328P under simavr (issue 11: the servo
 * part of the receiver's per-frame work): the hobby face (9 channels, 17 FAP terms), 200 frames
 * with every face FAP set to a pseudo-random value (eyeballs +-60000, the others +-900), each
 * update timed with Timer1 at prescaler 1. Prints "SERVO n N mean C max C hash H" on UART0 (H:
 * of the pulses and results, so that a faster build shows the same outputs), then sleeps with
 * interrupts off. bench_probe_end() / bench_probe_commit(0, 1) after each update mark the window
 * for bench/avr/avrprof.c (start: pepfap_servo_update). make bench-servo-avr (mk/servobench.mk).
 */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>
#include <string.h>

#include <avr/avr_mcu_section.h>
#include "pepfap.h"
#include "sim_uart.h" /* putc0, putu */

AVR_MCU(16000000UL, "atmega328p");

__attribute__((noinline)) void bench_probe_end(void);
__attribute__((noinline)) void bench_probe_commit(uint8_t unused, uint8_t probe);
__attribute__((noinline)) void bench_probe_end(void) { __asm__ volatile(""); }
__attribute__((noinline)) void bench_probe_commit(uint8_t unused, uint8_t probe)
{
    __asm__ volatile("" ::"r"(unused), "r"(probe));
}

static pepfap_servo_t sv;
static pepfap_fap_frame_t fr;
static uint32_t seed = 12345u;
static uint32_t rnd(void)
{
    seed = seed * 1103515245u + 12345u;
    return seed >> 8;
}
static const uint8_t faps[] = {3, 31, 33, 35, 32, 34, 36, 19, 20, 23, 24, 25, 26, 12, 6, 13, 7};

int main(void)
{
    uint32_t sum = 0, max = 0, h = 0;
    unsigned i, k, n = 200;
    UCSR0B = _BV(TXEN0);
    if (pepfap_servo_init(&sv, &pepfap_servo_hobby_face) != PEPFAP_OK)
        n = 0;
    memset(&fr, 0, sizeof fr);
    for (k = 0; k < sizeof faps; k++)
        fr.mask[(faps[k] - 1u) >> 3] = (uint8_t)(fr.mask[(faps[k] - 1u) >> 3] | (1u << ((faps[k] - 1u) & 7u)));
    for (i = 0; i < n; i++) {
        uint32_t c;
        pepfap_err_t r;
        for (k = 0; k < sizeof faps; k++) {
            int32_t span = (faps[k] >= 23u && faps[k] <= 26u) ? 60000 : 900;
            fr.value[faps[k] - 1u] = (int32_t)(rnd() % (uint32_t)(2 * span + 1)) - span;
        }
        TCCR1B = 0;
        TCNT1 = 0;
        TIFR1 = _BV(TOV1);
        TCCR1B = _BV(CS10);
        r = pepfap_servo_update(&sv, &fr);
        c = TCNT1;
        TCCR1B = 0;
        bench_probe_end();
        bench_probe_commit(0, 1);
        sum += c;
        if (c > max)
            max = c;
        for (k = 0; k < PEPFAP_SERVO_FACE_CHANNELS; k++)
            h = h * 31u + sv.pulse_us[k];
        h += (uint32_t)r;
    }
    putu("SERVO n ", n);
    putu(" mean ", n ? sum / n : 0);
    putu(" max ", max);
    putu(" hash ", h);
    putc0('\n');
    while (!(UCSR0A & _BV(TXC0)))
        ;
    cli();
    sleep_cpu();
    return 0;
}
