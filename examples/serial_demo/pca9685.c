/* SPDX-License-Identifier: Zlib */
/* PCA9685 over a port's I2C write function (pca9685.h). */
#include "pca9685.h"

int pca9685_begin(const pca9685_t *dev)
{
    uint8_t buf[2];
    unsigned i;
    for (i = 0; i < PEPFAP_PCA9685_INIT_WRITES; i++) {
        size_t n = pepfap_pca9685_init_write(i, buf, sizeof buf);
        if (n == 0 || dev->i2c_write(dev->ctx, dev->addr7, buf, n) != 0)
            return -1;
        if (i == 3u && dev->delay_us) /* the oscillator needs 500 us after waking */
            dev->delay_us(dev->ctx, 500u);
    }
    return 0;
}

/* A firmware that drives fewer channels can say so (-DPCA9685_MAX_CHANNELS=9) and save the
 * stack of the rest; a map with more channels then fails cleanly (-1). */
#ifndef PCA9685_MAX_CHANNELS
#define PCA9685_MAX_CHANNELS PEPFAP_SERVO_MAX_CHANNELS
#endif

int pca9685_update(const pca9685_t *dev, const pepfap_servo_t *servo)
{
    uint8_t buf[1u + 4u * PCA9685_MAX_CHANNELS];
    size_t n = pepfap_pca9685_frame_write(servo, buf, sizeof buf);
    if (n == 0)
        return -1;
    return dev->i2c_write(dev->ctx, dev->addr7, buf, n);
}
