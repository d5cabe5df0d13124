/* SPDX-License-Identifier: Zlib */
/*
 * PCA9685 servo driver on the firmware side: sends the register bytes of the library
 * (pepfap_pca9685_init_write(), pepfap_pca9685_frame_write()) as I2C write transactions through
 * a port's I2C function. No heap, no stdio.
 */
#ifndef SERIAL_DEMO_PCA9685_H
#define SERIAL_DEMO_PCA9685_H

#include <stddef.h>
#include <stdint.h>

#include "pepfap.h"

typedef struct {
    void *ctx;
    /* One write transaction: START, address (7-bit) + W, the bytes, STOP. 0, or -1 on a NACK or
     * a bus timeout. */
    int (*i2c_write)(void *ctx, uint8_t addr7, const uint8_t *data, size_t len);
    void (*delay_us)(void *ctx, uint16_t us);
    uint8_t addr7; /* PEPFAP_PCA9685_ADDR unless A0..A5 are strapped */
} pca9685_t;

/* The power-up sequence (sleep, prescale 121 for 50 Hz, totem pole, wake, 500 us, restart).
 * 0, or -1 if the chip did not answer. */
int pca9685_begin(const pca9685_t *dev);

/* Writes every channel of the servo state in one auto-increment transaction. 0 or -1. */
int pca9685_update(const pca9685_t *dev, const pepfap_servo_t *servo);

#endif /* SERIAL_DEMO_PCA9685_H */
