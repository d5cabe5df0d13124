/* SPDX-License-Identifier: Zlib */
/* AVR TWI (I2C) master, polled, every wait bounded: a missing chip or a stuck bus never hangs the
 * caller. Shared by the serial demo (port_avr.c) and the receiver (examples/receiver). */
#ifndef SERIAL_DEMO_TWI_AVR_H
#define SERIAL_DEMO_TWI_AVR_H

#include <stddef.h>
#include <stdint.h>

/* Prescaler 1, SCL = scl_hz (400 kHz: TWBR 12 at 16 MHz). */
void twi_init(uint32_t scl_hz);

/* One write transaction: START, addr7 + W, the bytes, STOP. 0, or -1 on a NACK or a timeout.
 * Matches pca9685_t.i2c_write (ctx unused). */
int twi_write(void *ctx, uint8_t addr7, const uint8_t *data, size_t len);

/* delay_us for pca9685_t (ctx unused). */
void twi_delay_us(void *ctx, uint16_t us);

#endif /* SERIAL_DEMO_TWI_AVR_H */
