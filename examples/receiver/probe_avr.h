/* SPDX-License-Identifier: Zlib */
/* Measurement pins of the AVR receiver under simavr (RX_PROBE_HEADER, receiver.c): PB0 is high
 * while the decoder or the servo mapper runs (not the PCA9685 write), PB1 toggles after every
 * servo update. The harness (tests/receiver/simavr_rx.c) sums the cycles PB0 is high per
 * update: decode one frame (every poll() that worked on it) + the servo update. Both pins are
 * outputs from main(). */
#include <avr/io.h>
#define RX_BUSY_ON() (PORTB |= _BV(PB0))
#define RX_BUSY_OFF() (PORTB &= (uint8_t)~_BV(PB0))
#define RX_UPDATED() (PINB = _BV(PB1)) /* writing 1 to PINx toggles the pin */
