/* SPDX-License-Identifier: Zlib */
/*
 * The servo-puppet receiver (issue 11 item 3): UART bytes -> the streaming FBA decoder ->
 * pepfap_servo -> PCA9685 register writes. Target-independent; a port (port_avr.c,
 * port_cortexm.c) owns main(), the UART receive interrupt, the frame-period timer and the I2C
 * bus, and calls the three functions below.
 *
 * One servo update per decoder event, exactly as `pepfap servo` does on the host:
 *   a decoded frame      -> pepfap_servo_update(frame), then one PCA9685 write
 *   a dropped frame (<0) -> pepfap_servo_update(NULL): a period without a valid frame; a damaged
 *                           frame never moves a servo toward a new target
 * and, when the sender stops (no decoder event and no byte for one and a half frame periods,
 * then every further period; bytes that decode to nothing for 1 s count as stopped too), pepfap_servo_update(NULL) as well, until the relax state of pepfap_servo has
 * brought every horn to neutral and switched the outputs off. Then the receiver stays silent
 * until the next frame. So the PCA9685 writes equal those of `pepfap servo --pca9685 --relax`
 * on the same bytes, which is what the CI tests check (mk/receiver.mk).
 */
#ifndef RECEIVER_H
#define RECEIVER_H

#include <stddef.h>
#include <stdint.h>

#include "pca9685.h"
#include "pepfap.h"

typedef struct {
    pepfap_fba_rx_t dec;      /* the decoder's receiver configuration: only the mapped FAPs */
    pepfap_servo_t servo;
    pepfap_fap_frame_t frame; /* the decoder's output and reconstruction (read only) */
    pca9685_t pca;
    uint8_t pca_ok;           /* the PCA9685 answered its power-up sequence */
    uint8_t idle_halves;      /* half frame periods since the last servo update (saturates) */
    uint8_t quiet_halves;     /* half frame periods since the last byte arrived (saturates) */
    uint8_t went_off;         /* the relax state ran to OFF after frames stopped (once per stop) */
    uint8_t i2c_errors;       /* failed PCA9685 writes (wraps); frames and drops: the decoder's
                                 stats (pepfap_fba_rx_stats: frames, errors) */
    uint16_t idles;           /* frame periods without a decoder event (wraps) */
} receiver_t;

/* Starts the decoder (buf: the input buffer, one whole frame + 8 bytes; model_mem/model_words:
 * the inter models, NULL/0 for an intra-only receiver; it keeps the values of the FAPs the servo
 * map reads, pepfap_fba_rx_init()), the servo state (hobby face, OFF at neutral) and the PCA9685 (power-up sequence through pca->i2c_write). PEPFAP_OK or the error
 * of the decoder / servo init; a PCA9685 that does not answer is not an error (pca_ok = 0: the
 * receiver keeps decoding, it drives nothing). */
pepfap_err_t receiver_init(receiver_t *rx, uint8_t *buf, uint16_t buf_size, uint16_t *model_mem,
                           uint32_t model_words, const pca9685_t *pca);

/* Bytes from the UART, in pieces of any size, into the decoder's buffer. Cheap (a copy) unless
 * the buffer is full, in which case it decodes first (receiver_poll()) to make room. */
void receiver_feed(receiver_t *rx, const uint8_t *data, size_t len);

/* Decodes what has arrived and acts on every result. The decoder continues a frame that is not
 * complete yet, but re-reads its header at every call, so a port calls this when the line goes
 * quiet (the sender writes a frame in one burst) or after a few dozen bytes, not per byte. */
void receiver_poll(receiver_t *rx);

/* Call every half frame period (20 ms at 25 fps) from the main loop. */
void receiver_half_tick(receiver_t *rx);

#endif /* RECEIVER_H */
