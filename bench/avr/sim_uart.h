/* SPDX-License-Identifier: Zlib */
/*
 * UART0 output of the small AVR measurement programs run under simavr (anim_cycles.c,
 * rx_cycles.c): simavr prints what UART0 sends on its stdout, polled, no interrupts. The caller
 * enables the transmitter (UCSR0B = _BV(TXEN0)) before the first character.
 */
#ifndef BENCH_AVR_SIM_UART_H
#define BENCH_AVR_SIM_UART_H

#include <stdint.h>

#include <avr/io.h>

static void putc0(char c)
{
    while (!(UCSR0A & _BV(UDRE0)))
        ;
    UDR0 = (uint8_t)c;
}

/* label, then v in decimal */
static void putu(const char *label, uint32_t v)
{
    char d[11];
    int n = 0;
    while (*label)
        putc0(*label++);
    do {
        d[n++] = (char)('0' + v % 10u);
        v /= 10u;
    } while (v);
    while (n)
        putc0(d[--n]);
}

#endif
