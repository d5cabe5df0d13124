/* SPDX-License-Identifier: Zlib */
/*
 * Minimal harness for the vector programs tests/vec_*.c (make test-cross): each is one
 * self-contained C99 program (own main, no CMocka, only stdio) built with the library for the
 * host, i686 (32-bit) and s390x (big-endian) and run under qemu-user. Convention:
 *   - compare with VEC_EQ(got, want, "printf format", ...) (integers, compared as long long);
 *   - end main with `return vec_report();`: it prints "N passed, N failed" as the last line and
 *     returns non-zero if anything failed;
 *   - golden data lives in the program (no files), so it runs the same on every target.
 * On AVR (make test-avr: simavr, ATmega1284P for its 16 KB RAM; same core and 16-bit int as the
 * ATmega328P) stdout goes to UART0, which simavr prints, and vec_report() ends the simulation
 * by sleeping with interrupts off; the make rule reads the last line.
 */
#ifndef PEPFAP_TESTS_VEC_H
#define PEPFAP_TESTS_VEC_H

#include <stdio.h>

#if defined(__AVR__)
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>
typedef long vec_int_t; /* avr-libc's printf has no %lld; 32 bits cover every FAP value */
#define VEC_FMT "%ld"
static int vec_uart_putc(char c, FILE *f)
{
    (void)f;
    while (!(UCSR0A & _BV(UDRE0)))
        ;
    UDR0 = (uint8_t)c;
    return 0;
}
static FILE vec_uart = FDEV_SETUP_STREAM(vec_uart_putc, NULL, _FDEV_SETUP_WRITE);
/* runs before main (avr-libc .init8): no call needed in the programs */
static void vec_avr_init(void) __attribute__((naked, used, section(".init8")));
static void vec_avr_init(void)
{
    UCSR0B = _BV(TXEN0);
    stdout = &vec_uart;
}
#else
typedef long long vec_int_t;
#define VEC_FMT "%lld"
#endif

static unsigned long vec_passed, vec_failed;

#define VEC_EQ(got, want, ...)                                                                    \
    do {                                                                                          \
        vec_int_t vec_g_ = (vec_int_t)(got), vec_w_ = (vec_int_t)(want);                          \
        if (vec_g_ == vec_w_) {                                                                   \
            vec_passed++;                                                                         \
        } else {                                                                                  \
            vec_failed++;                                                                         \
            printf("FAIL %s:%d: got " VEC_FMT ", want " VEC_FMT ": ", __FILE__, __LINE__, vec_g_,     \
                   vec_w_);                                                                       \
            printf(__VA_ARGS__);                                                                  \
            printf("\n");                                                                         \
        }                                                                                         \
    } while (0)

static int vec_report(void)
{
    printf("%lu passed, %lu failed\n", vec_passed, vec_failed);
#if defined(__AVR__)
    while (!(UCSR0A & _BV(UDRE0)))
        ;
    UCSR0A = _BV(TXC0); /* clear, then wait until the last byte has left */
    UDR0 = '\n';
    while (!(UCSR0A & _BV(TXC0)))
        ;
    cli();
    sleep_enable();
    sleep_cpu();
#endif
    return vec_failed ? 1 : 0;
}

#endif /* PEPFAP_TESTS_VEC_H */
