/* SPDX-License-Identifier: Zlib */
/* Measurement pins of the AVR receiver under simavr (RX_PROBE_HEADER, receiver.c): PB0 is high
 * while the decoder or the servo mapper runs (not the PCA9685 write), PB1 toggles after every
 * servo update. The harness (tests/receiver/simavr_rx.c) sums the cycles PB0 is high per
 * update: decode one frame (every poll() that worked on it) + the servo update. PB2 tells the
 * decoder's updates from the relax ones. The pins are outputs from main(). */
#include <avr/io.h>
#define RX_BUSY_ON() (PORTB |= _BV(PB0))
#define RX_BUSY_OFF() (PORTB &= (uint8_t)~_BV(PB0))
/* PB2 = 1: the update followed a decoder result (frame or dropped frame), 0: a frame period
 * without one (relax); set before PB1 toggles. Writing 1 to PINx toggles the pin. */
#define RX_UPDATED(event)                                                                          \
    do {                                                                                           \
        if (event)                                                                                 \
            PORTB |= _BV(PB2);                                                                     \
        else                                                                                       \
            PORTB &= (uint8_t)~_BV(PB2);                                                           \
        PINB = _BV(PB1);                                                                           \
    } while (0)
