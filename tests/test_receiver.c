/* SPDX-License-Identifier: Zlib */
/* The receiver core (examples/receiver/receiver.c) on the host: which servo update each decoder
 * event and each half frame period causes, and the PCA9685 writes. The reference is written out
 * here: the full decoder (pepfap_fba_dec_*, not the receiver configuration the receiver uses) on
 * the same bytes, and the rules of receiver.h applied by hand. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>

#include "receiver.h"

/* ---- a PCA9685 that records every write --------------------------------------------------- */
static struct {
    unsigned n;
    uint8_t last[1 + 4 * PEPFAP_SERVO_MAX_CHANNELS];
    size_t last_len;
    uint8_t first[2];
} bus;

static int fake_write(void *ctx, uint8_t addr7, const uint8_t *data, size_t len)
{
    (void)ctx;
    assert_int_equal(addr7, PEPFAP_PCA9685_ADDR);
    assert_true(len <= sizeof bus.last);
    if (bus.n == 0)
        memcpy(bus.first, data, 2);
    memcpy(bus.last, data, len);
    bus.last_len = len;
    bus.n++;
    return 0;
}

/* ---- the stream: intra-only, start codes, CRC, as the demo link -------------------------------- */
#define NFRAMES 30
static uint8_t stream[NFRAMES * 120 + 64];
static size_t piece_at[NFRAMES + 2], npieces, stream_len;

static void make_stream(void)
{
    pepfap_fba_config_t cfg;
    pepfap_fba_enc_t enc;
    size_t len = 0, k;
    pepfap_fba_config_default(&cfg);
    cfg.profile = PEPFAP_FBA_INTRA_ONLY;
    cfg.flags = PEPFAP_FBA_START_CODES | PEPFAP_FBA_INTEGRITY;
    assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, NULL, 0), PEPFAP_OK);
    stream_len = 0;
    npieces = 0;
    for (k = 0; k < NFRAMES; k++) {
        pepfap_fap_frame_t f;
        pepfap_fap_clear(&f);
        pepfap_fap_set(&f, 3, (int32_t)(k * 20));         /* jaw opens */
        pepfap_fap_set(&f, 19, (int32_t)(k * 30));        /* lids close */
        pepfap_fap_set(&f, 20, (int32_t)(k * 30));
        pepfap_fap_set(&f, 31, (int32_t)(k * 10) - 100); /* brows */
        pepfap_fap_set(&f, 32, (int32_t)(k * 10) - 100);
        pepfap_fap_set(&f, 12, 150);                     /* corners, still */
        pepfap_fap_set(&f, 13, 150);
        piece_at[npieces++] = stream_len;
        assert_true(pepfap_fba_enc_frame(&enc, &f, stream + stream_len, sizeof stream - stream_len, &len) >= 0);
        stream_len += len;
    }
    piece_at[npieces] = stream_len; /* the end code: it completes nothing (the CRC ends a frame) */
    assert_int_equal(pepfap_fba_enc_end(&enc, stream + stream_len, sizeof stream - stream_len, &len), PEPFAP_OK);
    stream_len += len;
}

/* ---- the reference ---------------------------------------------------------------------------- */
static struct {
    pepfap_fba_dec_t dec;
    uint8_t buf[512];
    pepfap_servo_t servo;
    uint8_t expect[1 + 4 * PEPFAP_SERVO_MAX_CHANNELS];
    size_t expect_len;
    unsigned updates;
} ref;

static void ref_update(const pepfap_fap_frame_t *f)
{
    pepfap_err_t r = pepfap_servo_update(&ref.servo, f);
    assert_true(r == PEPFAP_OK || r == PEPFAP_CLAMPED);
    ref.expect_len = pepfap_pca9685_frame_write(&ref.servo, ref.expect, sizeof ref.expect);
    ref.updates++;
}

static void ref_feed(const uint8_t *d, size_t n)
{
    pepfap_fap_frame_t f;
    size_t used, off = 0, rounds = 0;
    pepfap_err_t r;
    do { /* feed takes what fits; the poll after it makes room */
        assert_int_equal(pepfap_fba_dec_feed(&ref.dec, d + off, n - off, &used), PEPFAP_OK);
        off += used;
        while ((r = pepfap_fba_dec_poll(&ref.dec, &f, NULL)) != PEPFAP_NEED_INPUT) {
            if (r == PEPFAP_FRAME)
                ref_update(&f);
            else if (r < 0)
                ref_update(NULL);
        }
        assert_true(++rounds < 100u);
    } while (off < n);
}

static receiver_t rx;
static uint8_t rx_buf[96];
#define RX_TEST_DEAD_HALVES 50u /* receiver.c's RX_DEAD_HALVES, by its spec: 1 s at 25 fps */

static int setup(void **state)
{
    pca9685_t pca = {NULL, fake_write, NULL, PEPFAP_PCA9685_ADDR};
    pepfap_fba_dec_config_t dc;
    (void)state;
    memset(&bus, 0, sizeof bus);
    memset(&ref, 0, sizeof ref);
    make_stream();
    assert_int_equal(receiver_init(&rx, rx_buf, sizeof rx_buf, NULL, 0, &pca), PEPFAP_OK);
    memset(&dc, 0, sizeof dc);
    dc.buf = ref.buf;
    dc.buf_size = sizeof ref.buf;
    dc.flags = PEPFAP_FBADEC_INTEGRITY;
    assert_int_equal(pepfap_fba_dec_init(&ref.dec, &dc), PEPFAP_OK);
    assert_int_equal(pepfap_servo_init(&ref.servo, &pepfap_servo_hobby_face), PEPFAP_OK);
    return 0;
}

static void same_write(void)
{
    assert_int_equal(bus.n, PEPFAP_PCA9685_INIT_WRITES + ref.updates);
    assert_int_equal(bus.last_len, ref.expect_len);
    assert_memory_equal(bus.last, ref.expect, ref.expect_len);
}

/* one frame period of a paced sender: half tick, the piece, decode, half tick */
static void period_with_piece(size_t k)
{
    receiver_half_tick(&rx);
    receiver_feed(&rx, stream + piece_at[k], piece_at[k + 1] - piece_at[k]);
    receiver_poll(&rx);
    ref_feed(stream + piece_at[k], piece_at[k + 1] - piece_at[k]);
    receiver_half_tick(&rx);
    same_write();
}

static void power_up_then_silent_until_a_frame(void **state)
{
    unsigned i;
    (void)state;
    assert_int_equal(bus.n, PEPFAP_PCA9685_INIT_WRITES);
    assert_true(rx.pca_ok);
    assert_int_equal(bus.first[0], PEPFAP_PCA9685_MODE1);
    for (i = 0; i < 20; i++) /* OFF: nothing to relax, nothing written */
        receiver_half_tick(&rx);
    assert_int_equal(bus.n, PEPFAP_PCA9685_INIT_WRITES);
    assert_int_equal(rx.idles, 0);
}

static void one_write_per_frame_as_the_full_decoder(void **state)
{
    size_t k;
    (void)state;
    for (k = 0; k < NFRAMES; k++)
        period_with_piece(k);
    assert_int_equal(ref.updates, NFRAMES);
    assert_int_equal(pepfap_fba_rx_stats(&rx.dec)->frames, NFRAMES);
    assert_int_equal(rx.idles, 0); /* two half ticks a period never count as a missing frame */
    assert_int_equal(rx.servo.state, PEPFAP_SERVO_ACTIVE);
}

static void frames_stop_then_relax_to_off(void **state)
{
    size_t k;
    unsigned half, writes_before, nulls = 0;
    (void)state;
    for (k = 0; k < NFRAMES; k++)
        period_with_piece(k);
    /* silence: the first missing period at the 3rd half tick after the last frame (one came
     * with the last period already), then at every 2nd */
    for (half = 2; half <= 2000u && !rx.went_off; half++) {
        writes_before = bus.n;
        receiver_half_tick(&rx);
        if (half % 2u == 1u) {
            ref_update(NULL);
            nulls++;
            same_write();
        } else {
            assert_int_equal(bus.n, writes_before);
        }
    }
    assert_true(rx.went_off);
    assert_int_equal(ref.servo.state, PEPFAP_SERVO_OFF);
    assert_int_equal(rx.idles, nulls);
    for (k = 0; k < PEPFAP_SERVO_FACE_CHANNELS; k++) /* every output full off */
        assert_int_equal(bus.last[1 + 4 * k + 3], 0x10);
    writes_before = bus.n;
    for (half = 0; half < 50u; half++) /* and then silent */
        receiver_half_tick(&rx);
    assert_int_equal(bus.n, writes_before);
}

static void a_damaged_frame_holds_the_servos(void **state)
{
    size_t k, m = NFRAMES / 2;
    uint8_t before[sizeof bus.last];
    (void)state;
    stream[piece_at[m] + (piece_at[m + 1] - piece_at[m]) / 2] ^= 0x5Au; /* CRC fails */
    for (k = 0; k < NFRAMES; k++) {
        memcpy(before, bus.last, sizeof before);
        period_with_piece(k);
        if (k == m) /* a period without a valid frame: written, but nothing moved */
            assert_memory_equal(bus.last, before, bus.last_len);
    }
    assert_int_equal(pepfap_fba_rx_stats(&rx.dec)->errors, 1);
    assert_int_equal(pepfap_fba_rx_stats(&rx.dec)->frames, NFRAMES - 1);
    assert_int_equal(rx.idles, 0);
}

/* Known failure (a) of issue 11: a frame whose result comes late (its bytes trickle in over
 * several half periods, as a damaged frame that is dropped only when the next one fills the
 * buffer) is no missing frame period while bytes arrive: the writes stay those of the host. */
static void bytes_on_the_line_are_no_missing_period(void **state)
{
    size_t k, m = NFRAMES / 2, at, len;
    (void)state;
    for (k = 0; k < m; k++)
        period_with_piece(k);
    at = piece_at[m];
    len = piece_at[m + 1] - at;
    for (k = 0; k + 1u < len && k < 8u; k++) { /* one byte per half period: 8 half periods */
        receiver_feed(&rx, stream + at + k, 1);
        receiver_poll(&rx);
        receiver_half_tick(&rx);
        assert_int_equal(bus.n, PEPFAP_PCA9685_INIT_WRITES + ref.updates); /* nothing written */
    }
    receiver_feed(&rx, stream + at + k, len - k);
    receiver_poll(&rx);
    ref_feed(stream + at, len);
    same_write();
    for (k = m + 1u; k < NFRAMES; k++)
        period_with_piece(k);
    assert_int_equal(rx.idles, 0);
    assert_int_equal(pepfap_fba_rx_stats(&rx.dec)->frames, NFRAMES);
}

/* Bytes that never decode (noise) do not keep the face up for good: after 1 s without a decoder
 * event the missing periods start, one per period, and the relax runs to OFF. */
static void noise_on_the_line_still_relaxes(void **state)
{
    size_t k;
    unsigned half;
    static const uint8_t noise[4] = {0x55, 0xAA, 0x12, 0x34};
    (void)state;
    for (k = 0; k < NFRAMES; k++)
        period_with_piece(k);
    /* the first noise bytes after a frame's CRC are a drop (no start code follows): one update */
    receiver_feed(&rx, noise, sizeof noise);
    receiver_poll(&rx);
    ref_feed(noise, sizeof noise);
    same_write();
    for (half = 1; half < RX_TEST_DEAD_HALVES; half++) {
        receiver_feed(&rx, noise, sizeof noise);
        receiver_poll(&rx);
        receiver_half_tick(&rx);
        assert_int_equal(rx.idles, 0);
        assert_int_equal(bus.n, PEPFAP_PCA9685_INIT_WRITES + ref.updates);
    }
    for (half = 0; half <= 4000u && !rx.went_off; half++) {
        unsigned before = rx.idles;
        receiver_feed(&rx, noise, sizeof noise);
        receiver_poll(&rx);
        receiver_half_tick(&rx);
        if (half % 2u == 0u) { /* the first at the 50th half period, then one per period */
            assert_int_equal(rx.idles, before + 1u);
            ref_update(NULL);
            same_write();
        } else {
            assert_int_equal(rx.idles, before);
        }
    }
    assert_true(rx.went_off);
    assert_int_equal(ref.servo.state, PEPFAP_SERVO_OFF);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(power_up_then_silent_until_a_frame, setup),
        cmocka_unit_test_setup(one_write_per_frame_as_the_full_decoder, setup),
        cmocka_unit_test_setup(frames_stop_then_relax_to_off, setup),
        cmocka_unit_test_setup(a_damaged_frame_holds_the_servos, setup),
        cmocka_unit_test_setup(bytes_on_the_line_are_no_missing_period, setup),
        cmocka_unit_test_setup(noise_on_the_line_still_relaxes, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
