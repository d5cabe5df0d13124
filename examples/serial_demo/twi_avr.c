/* SPDX-License-Identifier: Zlib */
/* AVR TWI master (twi_avr.h). */
#include <avr/io.h>
#include <util/delay.h>

#include "twi_avr.h"

#ifndef F_CPU
#define F_CPU 16000000UL
#endif

void twi_init(uint32_t scl_hz)
{
    TWSR = 0; /* prescaler 1 */
    TWBR = (uint8_t)((F_CPU / scl_hz - 16u) / 2u);
}

#define TW_STATUS_MASK 0xF8u
/* Status after SLA+W was acknowledged: 0x18 (ATmega328P datasheet, table 22-2). simavr 1.6
 * reports 0x28 ("data acknowledged") there; -DTWI_SIMAVR builds for it. */
#ifdef TWI_SIMAVR
#define TWI_SLA_ACK 0x28u
#else
#define TWI_SLA_ACK 0x18u
#endif
static int twi_wait(uint8_t expect)
{
    uint16_t n = 0;
    while (!(TWCR & _BV(TWINT)))
        if (++n == 0u)
            return -1;
    return (TWSR & TW_STATUS_MASK) == expect ? 0 : -1;
}

int twi_write(void *ctx, uint8_t addr7, const uint8_t *data, size_t len)
{
    int r = -1;
    (void)ctx;
    TWCR = _BV(TWINT) | _BV(TWSTA) | _BV(TWEN);
    if (twi_wait(0x08u) != 0) /* START sent */
        goto stop;
    TWDR = (uint8_t)(addr7 << 1);
    TWCR = _BV(TWINT) | _BV(TWEN);
    if (twi_wait(TWI_SLA_ACK) != 0) /* SLA+W acknowledged */
        goto stop;
    while (len--) {
        TWDR = *data++;
        TWCR = _BV(TWINT) | _BV(TWEN);
        if (twi_wait(0x28u) != 0) /* data acknowledged */
            goto stop;
    }
    r = 0;
stop:
    TWCR = _BV(TWINT) | _BV(TWSTO) | _BV(TWEN);
    {
        uint16_t n = 0; /* the STOP is on the bus once TWSTO clears; bounded like every wait */
        while ((TWCR & _BV(TWSTO)) && ++n != 0u)
            ;
    }
    return r;
}

void twi_delay_us(void *ctx, uint16_t us)
{
    (void)ctx;
    while (us--)
        _delay_us(1);
}
