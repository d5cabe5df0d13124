/* SPDX-License-Identifier: Zlib */
/* The receiver core: decoder events -> servo updates -> PCA9685 writes (receiver.h). */
#include "receiver.h"

#include <string.h>

/* Instrumentation for the measurements under simavr: -DRX_PROBE_HEADER='"probe_avr.h"' defines
 * RX_BUSY_ON() / RX_BUSY_OFF() around the decoder and servo work and RX_UPDATED(event) after each
 * servo update (GPIO pins the harness times). Nothing otherwise. */
#ifdef RX_PROBE_HEADER
#include RX_PROBE_HEADER
#else
#define RX_BUSY_ON() ((void)0)
#define RX_BUSY_OFF() ((void)0)
#define RX_UPDATED(event) ((void)0)
#endif

/* Half periods without a decoder event, and without a byte on the line, before the first frame
 * period counted as missing: one and a half periods, so that the jitter of a paced sender never
 * counts as a missing frame. While bytes keep arriving the sender has not stopped: the result of
 * what it sends comes when its frame is complete, however long that takes (issue 11, known
 * failure (a): a damaged 71-byte range-table frame of the demo was dropped only once 11 bytes of
 * the next frame had filled the 82-byte buffer, 64 ms after the previous update; counted from
 * the update alone that was a missing period, a servo update the host tool does not make).
 * Bytes that never decode (noise on the line) still relax the face: after RX_DEAD_HALVES half
 * periods without a decoder event, one missing period per period whatever arrives. */
#define RX_FIRST_IDLE_HALVES 3u
#define RX_DEAD_HALVES 50u /* 1 s at 25 fps */

/* The FAPs the map's channels read (the map's channel array is in flash on AVR). */
static void map_faps(const pepfap_servo_map_t *map, uint8_t keep[PEPFAP_MASK_BYTES])
{
    unsigned c, t;
    memset(keep, 0, PEPFAP_MASK_BYTES);
    for (c = 0; c < map->count; c++) {
        pepfap_servo_channel_t ch;
#if defined(__AVR__)
        memcpy_P(&ch, &map->channel[c], sizeof ch);
#else
        ch = map->channel[c];
#endif
        for (t = 0; t < PEPFAP_SERVO_MAX_TERMS && ch.term[t].fap != 0u; t++) {
            unsigned n = ch.term[t].fap;
            if (n >= 1u && n <= PEPFAP_NUM_FAPS)
                keep[(n - 1u) >> 3] = (uint8_t)(keep[(n - 1u) >> 3] | (1u << ((n - 1u) & 7u)));
        }
    }
}

pepfap_err_t receiver_init(receiver_t *rx, uint8_t *buf, uint16_t buf_size, uint16_t *model_mem,
                           uint32_t model_words, const pca9685_t *pca)
{
    pepfap_fba_dec_config_t dc;
    uint8_t keep[PEPFAP_MASK_BYTES];
    pepfap_err_t r;
    memset(rx, 0, sizeof *rx);
    memset(&dc, 0, sizeof dc);
    dc.buf = buf;
    dc.buf_size = buf_size;
    dc.flags = PEPFAP_FBADEC_INTEGRITY; /* the link carries the CRC-16 (SPEC.md section 6) */
    dc.model_mem = model_mem;
    dc.model_words = model_words;
    r = pepfap_servo_init(&rx->servo, &pepfap_servo_hobby_face);
    if (r != PEPFAP_OK)
        return r;
    map_faps(&pepfap_servo_hobby_face, keep);
    r = pepfap_fba_rx_init(&rx->dec, &dc, keep, &rx->frame);
    if (r != PEPFAP_OK)
        return r;
    rx->pca = *pca;
    rx->pca_ok = pca9685_begin(&rx->pca) == 0;
    return PEPFAP_OK;
}

/* One frame period: frame, or NULL for a period without a valid frame. The servo library does
 * the limits, the slew and the relax; the bytes go to the PCA9685 at once. */
static void period(receiver_t *rx, const pepfap_fap_frame_t *frame, int event)
{
    pepfap_err_t r = pepfap_servo_update(&rx->servo, frame);
    (void)r; /* PEPFAP_CLAMPED (a target beyond a limit: the limit is used) is the only other result */
    RX_BUSY_OFF();
    RX_UPDATED(event); /* event: 1 after a decoder result, 0 for a missing frame period */
    (void)event;
    rx->idle_halves = 0;
    if (rx->pca_ok && pca9685_update(&rx->pca, &rx->servo) != 0)
        rx->i2c_errors++;
    RX_BUSY_ON();
}

void receiver_poll(receiver_t *rx)
{
    pepfap_err_t r;
    RX_BUSY_ON();
    while ((r = pepfap_fba_rx_poll(&rx->dec, NULL)) != PEPFAP_NEED_INPUT) {
        if (r == PEPFAP_FRAME) {
            rx->went_off = 0;
            period(rx, &rx->frame, 1);
        } else if (r < 0) {
            period(rx, NULL, 1);
        }
        /* PEPFAP_END: the sender ended its stream; the half ticks relax the face. */
    }
    RX_BUSY_OFF();
}

void receiver_feed(receiver_t *rx, const uint8_t *data, size_t len)
{
    /* A feed into a full buffer takes nothing, but the poll after it makes room: a frame longer
     * than the buffer is dropped (PEPFAP_ERR_OVERFLOW). So 2 * len + 2 rounds bound the loop. */
    size_t off = 0, rounds = 2u * len + 2u;
    while (off < len && rounds--) {
        size_t used = 0;
        if (pepfap_fba_rx_feed(&rx->dec, data + off, len - off, &used) != PEPFAP_OK)
            return; /* only after finish(), which the receiver never calls */
        off += used;
        if (off < len)
            receiver_poll(rx);
    }
    if (len)
        rx->quiet_halves = 0;
}

void receiver_half_tick(receiver_t *rx)
{
    int dead;
    /* Nothing to relax before the first frame, or once the outputs are off. */
    if (rx->servo.state == PEPFAP_SERVO_OFF)
        return;
    if (rx->quiet_halves < 255u)
        rx->quiet_halves++;
    if (rx->idle_halves < 255u)
        rx->idle_halves++;
    if (rx->idle_halves < RX_FIRST_IDLE_HALVES)
        return;
    dead = rx->quiet_halves < RX_FIRST_IDLE_HALVES; /* bytes arrive, nothing decodes */
    if (dead && rx->idle_halves < RX_DEAD_HALVES)
        return;
    rx->idles++;
    RX_BUSY_ON();
    period(rx, NULL, 0);
    RX_BUSY_OFF();
    /* the next one a whole period later */
    rx->idle_halves = (uint8_t)(dead ? RX_DEAD_HALVES - 2u : 1u);
    if (rx->servo.state == PEPFAP_SERVO_OFF)
        rx->went_off = 1;
}
