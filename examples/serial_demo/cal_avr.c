/* SPDX-License-Identifier: Zlib */
/* Servo calibration on the ATmega328P: EEPROM storage and the USART0 receive interrupt. */
#include <avr/eeprom.h>
#include <avr/interrupt.h>
#include <avr/io.h>

#include "cal_avr.h"

/* The interrupt needs to find the parser: the one mutable global of the port. */
static pepfap_servo_cmd_t *volatile rx_cmd;

ISR(USART_RX_vect)
{
    uint8_t b = UDR0; /* read even when nobody listens: clears RXC0 */
    pepfap_servo_cmd_t *c = rx_cmd;
    if (c)
        (void)pepfap_servo_cmd_parse(c, b);
}

static int ee_store(void *ctx, const uint8_t *data, size_t len)
{
    (void)ctx;
    if (!data) { /* erase: a damaged magic is as good as no record */
        eeprom_update_byte((uint8_t *)CAL_AVR_EEPROM_ADDR, 0xFFu);
        return 0;
    }
    if (len > PEPFAP_SERVO_CAL_BYTES_MAX || CAL_AVR_EEPROM_ADDR + len > E2END + 1u)
        return -1;
    eeprom_update_block(data, (void *)CAL_AVR_EEPROM_ADDR, len);
    return 0;
}

int cal_avr_begin(cal_avr_t *cal, pepfap_servo_t *servo, const pepfap_servo_map_t *hard,
                  int (*write)(void *ctx, const uint8_t *data, size_t len))
{
    uint8_t buf[PEPFAP_SERVO_CAL_BYTES(PEPFAP_SERVO_FACE_CHANNELS)];
    pepfap_err_t e;
    if (hard->count > PEPFAP_SERVO_FACE_CHANNELS)
        return -1;
    eeprom_read_block(buf, (const void *)CAL_AVR_EEPROM_ADDR, sizeof buf);
    e = pepfap_servo_cmd_init(&cal->cmd, servo, hard, cal->ram, buf, sizeof buf);
    if (e < 0)
        return -1;
    cal->loaded = e == PEPFAP_OK;
    cal->cmd.ctx = NULL;
    cal->cmd.write = write;
    cal->cmd.store = ee_store;
    rx_cmd = &cal->cmd;
    UCSR0B |= _BV(RXEN0) | _BV(RXCIE0);
    sei();
    return 0;
}

void cal_avr_poll(cal_avr_t *cal)
{
    (void)pepfap_servo_cmd_handle(&cal->cmd);
}
