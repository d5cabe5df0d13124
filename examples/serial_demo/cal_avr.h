/* SPDX-License-Identifier: Zlib */
/*
 * Servo calibration on the ATmega328P (issue 15): the record in EEPROM (address 0, loaded at
 * boot, the compiled-in defaults when it is missing or damaged), the command frames of
 * pepfap_servo.h received on USART0 by the RX interrupt (parse only), handled in the main loop
 * between stream frames, where the replies go out on the same TX line as the FBA stream.
 */
#ifndef SERIAL_DEMO_CAL_AVR_H
#define SERIAL_DEMO_CAL_AVR_H

#include "pepfap.h"

#define CAL_AVR_EEPROM_ADDR 0u

typedef struct {
    pepfap_servo_cmd_t cmd;
    pepfap_servo_channel_t ram[PEPFAP_SERVO_FACE_CHANNELS];
    uint8_t loaded; /* 1: the stored record was used at boot, 0: the defaults */
} cal_avr_t;

/* Reads the EEPROM record, initialises servo on it (or on the defaults), enables the UART
 * receiver and its interrupt (and interrupts). write sends reply bytes on the UART. 0 or -1. */
int cal_avr_begin(cal_avr_t *cal, pepfap_servo_t *servo, const pepfap_servo_map_t *hard,
                  int (*write)(void *ctx, const uint8_t *data, size_t len));

/* Main loop, between frames: handles a received command (reply, store). */
void cal_avr_poll(cal_avr_t *cal);

#endif
