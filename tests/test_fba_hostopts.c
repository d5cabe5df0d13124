/* SPDX-License-Identifier: Zlib */
/* The encoder's two opt-in choices for host encoders (issue 10; SPEC.md 4.3):
 *  - PEPFAP_FBA_FREE_INTER: inter values are bounded by the widest range only, so an intra table
 *    may span the intra frame's values alone; without the flag a value beyond the intra range is
 *    clamped to it in an inter frame; with it the value is coded, within half a step.
 *  - PEPFAP_FBA_KEEP_RATE: an intra frame sends is_frame_rate 0: exactly 13 bits less (the 8 + 4 + 1
 *    bits of spec 5.3), and the decoder keeps the rate the first frame sent.
 * The expected values come from the quantiser rule (spec 8.3, 8.4) and the syntax field sizes,
 * not from the encoder; decoded by pepfap_fba_dec. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>

#include "pepfap.h"

static uint8_t stream[8192];
static size_t stream_len;
static uint16_t work[8192];
static uint8_t dec_buf[4096];
static uint16_t dec_models[PEPFAP_FBADEC_MODEL_WORDS_MAX];
static pepfap_fap_frame_t decoded[16];
static pepfap_fba_dec_info_t infos[16];
static size_t ndecoded;

static void decode_stream(void)
{
    pepfap_fba_dec_config_t cfg = {dec_buf, sizeof dec_buf, 0, dec_models, PEPFAP_FBADEC_MODEL_WORDS_MAX};
    static pepfap_fba_dec_t dec;
    pepfap_fap_frame_t f;
    pepfap_fba_dec_info_t info;
    size_t pos = 0, used;
    unsigned guard, finished = 0;
    pepfap_err_t r;
    ndecoded = 0;
    assert_int_equal(pepfap_fba_dec_init(&dec, &cfg), PEPFAP_OK);
    for (guard = 0; guard < 100000u; guard++) {
        if (pos < stream_len) {
            assert_int_equal(pepfap_fba_dec_feed(&dec, stream + pos, stream_len - pos, &used), PEPFAP_OK);
            pos += used;
        } else if (!finished) {
            assert_int_equal(pepfap_fba_dec_finish(&dec), PEPFAP_OK);
            finished = 1;
        }
        r = pepfap_fba_dec_poll(&dec, &f, &info);
        assert_true(r >= 0);
        if (r == PEPFAP_FRAME && ndecoded < 16u) {
            infos[ndecoded] = info;
            decoded[ndecoded++] = f;
        }
        if (finished && (r == PEPFAP_NEED_INPUT || r == PEPFAP_END))
            break;
    }
    assert_true(guard < 100000u);
}

/* Ranges for FAP 3 (open_jaw, QP 4) and FAP 19 (close_t_l_eyelid, QP 1): intra codes 1 / 1
 * (+-60 levels at fap_quant 1), inter codes 2 / 2 (+-120 levels). */
static void small_ranges(pepfap_fba_ranges_t *r)
{
    memset(r, 0, sizeof *r);
    r->intra_max[2] = r->intra_min[2] = 1;
    r->inter_max[2] = r->inter_min[2] = 2;
    r->intra_max[18] = r->intra_min[18] = 1;
    r->inter_max[18] = r->inter_min[18] = 2;
}

static void frame_of(pepfap_fap_frame_t *f, int32_t jaw, int32_t lid)
{
    pepfap_fap_clear(f);
    pepfap_fap_set(f, 3, jaw);
    pepfap_fap_set(f, 19, lid);
}

/* Frame 0: jaw 200 (level 50), lid 50; frame 1: jaw 440 (level 110: beyond the intra range of 60
 * levels, a difference of 60 levels: within the inter range), lid 107 (level 107, also beyond;
 * a difference of 57). */
static unsigned encode_two(unsigned flags, uint8_t *events, unsigned *clamped)
{
    pepfap_fba_config_t cfg;
    pepfap_fba_ranges_t r;
    pepfap_fba_enc_t enc;
    pepfap_fap_frame_t f;
    size_t len;
    unsigned k, intra = 0;
    pepfap_fba_config_default(&cfg);
    small_ranges(&r);
    cfg.flags = (uint8_t)flags;
    cfg.intra_period = 0;
    cfg.ranges = &r;
    assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, work, sizeof work / sizeof work[0]), PEPFAP_OK);
    stream_len = 0;
    *clamped = 0;
    for (k = 0; k < 2; k++) {
        pepfap_err_t e;
        frame_of(&f, k ? 440 : 200, k ? 107 : 50);
        e = pepfap_fba_enc_frame(&enc, &f, stream + stream_len, sizeof stream - stream_len, &len);
        assert_true(e >= 0);
        stream_len += len;
        events[k] = enc.last_events;
        *clamped += enc.last_clamped;
        intra += (enc.last_events & PEPFAP_FBA_EV_INTRA) != 0;
    }
    assert_int_equal(pepfap_fba_enc_end(&enc, stream + stream_len, sizeof stream - stream_len, &len), PEPFAP_OK);
    stream_len += len;
    return intra;
}

static void free_inter_codes_beyond_the_intra_range(void **state)
{
    uint8_t ev[2];
    unsigned clamped;
    (void)state;
    /* without the flag: both values of the second frame are clamped to the intra range (SPEC.md 4) */
    assert_int_equal(encode_two(0, ev, &clamped), 1);
    assert_int_equal(clamped, 2);
    decode_stream();
    assert_int_equal(ndecoded, 2);
    assert_int_equal(decoded[1].value[2], 240); /* 60 levels x 4 */
    assert_int_equal(decoded[1].value[18], 60);  /* 60 levels x 1 */
    /* with it: nothing clamped, and decoded as prev + dequant(quant(x - prev)) = 200 + 60 x 4 */
    assert_int_equal(encode_two(PEPFAP_FBA_FREE_INTER, ev, &clamped), 1);
    assert_int_equal(clamped, 0);
    assert_false(ev[1] & PEPFAP_FBA_EV_INTRA);
    decode_stream();
    assert_int_equal(ndecoded, 2);
    assert_int_equal(decoded[0].value[2], 200);
    assert_int_equal(decoded[1].value[2], 440);
    assert_int_equal(decoded[0].value[18], 50);
    assert_int_equal(decoded[1].value[18], 107);
    assert_false(infos[1].is_intra);
}

static void free_inter_is_a_known_flag(void **state)
{
    pepfap_fba_config_t cfg;
    pepfap_fba_enc_t enc;
    (void)state;
    pepfap_fba_config_default(&cfg);
    cfg.flags = (uint8_t)(PEPFAP_FBA_START_CODES | PEPFAP_FBA_FREE_INTER);
    assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, work, sizeof work / sizeof work[0]), PEPFAP_OK);
    cfg.flags = 0x10u; /* still unknown */
    assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, work, sizeof work / sizeof work[0]), PEPFAP_ERR_ARG);
}

/* Two intra frames with the same values, the second with or without KEEP_RATE. */
static unsigned second_intra_bits(uint8_t keep)
{
    pepfap_fba_config_t cfg;
    pepfap_fba_ranges_t r;
    pepfap_fba_enc_t enc;
    pepfap_fap_frame_t f;
    size_t len;
    unsigned bits = 0, k;
    pepfap_fba_config_default(&cfg);
    small_ranges(&r);
    cfg.flags = 0;
    cfg.profile = PEPFAP_FBA_INTRA_ONLY;
    cfg.frame_rate = 24;
    cfg.ranges = &r;
    assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, NULL, 0), PEPFAP_OK);
    stream_len = 0;
    for (k = 0; k < 2; k++) {
        if (k)
            assert_int_equal(pepfap_fba_enc_set_ranges(&enc, &r, keep), PEPFAP_OK);
        frame_of(&f, 200, 50);
        assert_true(pepfap_fba_enc_frame(&enc, &f, stream + stream_len, sizeof stream - stream_len, &len) >= 0);
        stream_len += len;
        bits = enc.last_bits;
    }
    assert_int_equal(pepfap_fba_enc_end(&enc, stream + stream_len, sizeof stream - stream_len, &len), PEPFAP_OK);
    stream_len += len;
    return bits;
}

static void keep_rate_leaves_the_frame_rate_out(void **state)
{
    unsigned with_rate, without;
    (void)state;
    with_rate = second_intra_bits(0);
    without = second_intra_bits(PEPFAP_FBA_KEEP_RATE);
    assert_int_equal(with_rate - without, 13u); /* frame_rate 8, seconds 4, frequency_offset 1 */
    decode_stream();
    assert_int_equal(ndecoded, 2);
    assert_int_equal(decoded[1].value[2], 200);
    assert_int_equal(decoded[1].value[18], 50);
    assert_int_equal(infos[1].fps_milli, 24000u); /* the rate of the first frame, kept */
    /* with the tables left out as well: only the 4 table flags remain of the ranges */
    assert_int_equal(second_intra_bits((uint8_t)(PEPFAP_FBA_KEEP_RATE | PEPFAP_FBA_KEEP_INTRA_MAX |
                                                 PEPFAP_FBA_KEEP_INTRA_MIN)),
                     without - 2u * (18u + 5u * 2u)); /* two tables: 18 markers + 5 bits per FAP */
    decode_stream();
    assert_int_equal(decoded[1].value[2], 200);
}

static void keep_bits_beyond_rate_are_refused(void **state)
{
    pepfap_fba_config_t cfg;
    pepfap_fba_ranges_t r;
    pepfap_fba_enc_t enc;
    (void)state;
    pepfap_fba_config_default(&cfg);
    small_ranges(&r);
    cfg.ranges = &r;
    assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, work, sizeof work / sizeof work[0]), PEPFAP_OK);
    assert_int_equal(pepfap_fba_enc_set_ranges(&enc, &r, 0x1Fu), PEPFAP_OK);
    assert_int_equal(pepfap_fba_enc_set_ranges(&enc, &r, 0x20u), PEPFAP_ERR_ARG);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(free_inter_codes_beyond_the_intra_range),
        cmocka_unit_test(free_inter_is_a_known_flag),
        cmocka_unit_test(keep_rate_leaves_the_frame_rate_out),
        cmocka_unit_test(keep_bits_beyond_rate_are_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
