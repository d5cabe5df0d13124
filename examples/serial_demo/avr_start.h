/* SPDX-License-Identifier: Zlib */
/* Start-up parts shared by the AVR examples (the serial demo's port_avr.c and the receiver's
 * ../receiver/port_avr.c): USART0 at AVR_START_BAUD, 8N1; with AVR_START_SIMAVR defined before
 * the include (the simavr builds) also the ELF tag simavr reads and the stack high-water mark
 * (free RAM painted at start-up). F_CPU must be defined first. Include it in one file of a
 * firmware only: it places the stack paint in .init3. */
#ifndef EXAMPLES_AVR_START_H
#define EXAMPLES_AVR_START_H

#include <avr/io.h>
#include <stdint.h>

#ifndef AVR_START_BAUD
#define AVR_START_BAUD 115200UL
#endif

/* 115200 baud from 16 MHz: U2X0 on, UBRR0 = 16: 16e6 / (8 * 17) = 117647 baud, +2.1 %, inside
 * the tolerance of a UART receiver (about +-4 % for 8N1); the host side runs at 115200. */
#define BAUD AVR_START_BAUD
#define BAUD_TOL 3
#include <util/setbaud.h>

/* USART0 at the baud rate above, 8 data bits, no parity, 1 stop bit; ucsr0b says what runs
 * (TXEN0, RXEN0, RXCIE0). Inline, with a constant ucsr0b: the code of the port's own. */
static inline void avr_uart_init(uint8_t ucsr0b)
{
    UBRR0H = UBRRH_VALUE;
    UBRR0L = UBRRL_VALUE;
#if USE_2X
    UCSR0A = _BV(U2X0);
#else
    UCSR0A = 0;
#endif
    UCSR0C = _BV(UCSZ01) | _BV(UCSZ00); /* 8N1 */
    UCSR0B = ucsr0b;
}

#ifdef AVR_START_SIMAVR
#include <avr/avr_mcu_section.h>
#if defined(__AVR_ATmega1284P__)
AVR_MCU(F_CPU, "atmega1284p");
#else
AVR_MCU(F_CPU, "atmega328p");
#endif

/* Stack high-water mark: paint the free RAM before main, find the untouched part at the end. */
extern uint8_t __heap_start;
#define AVR_STACK_PAINT 0xA5u
static void avr_paint_stack(void) __attribute__((naked, used, section(".init3")));
static void avr_paint_stack(void)
{
    uint8_t *p = &__heap_start;
    while (p < (uint8_t *)SP - 4)
        *p++ = AVR_STACK_PAINT;
}

/* Bytes of stack used so far: from the end of RAM down to the lowest byte written. */
static inline uint16_t avr_stack_used(void)
{
    const uint8_t *p = &__heap_start;
    while (*p == AVR_STACK_PAINT && p < (const uint8_t *)RAMEND)
        p++;
    return (uint16_t)(RAMEND - (uint16_t)p + 1u);
}
#endif

#endif
