/* SPDX-License-Identifier: Zlib */
/* The FBA encoder (src/fba_enc.c, fba_bitw.c, fba_arith_enc.c): golden streams derived by hand
 * (tests/golden/NAME.md), buffer rules, clamping, frame-type decisions, the integrity field and the
 * false-stuffing avoidance of SPEC.md section 7. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>

#include "pepfap.h"
#include "../src/fba_internal.h"
#include "golden/golden_fba.h"

static uint16_t work[60000];
static uint8_t work_bytes[PEPFAP_FBA_FRAME_BYTES_MAX];

static void golden_streams_are_byte_exact(void **state)
{
    uint8_t out[1024];
    unsigned i;
    (void)state;
    for (i = 0; i < GOLDEN_FBA_COUNT; i++) {
        long n = golden_encode(&golden_fba[i], work, sizeof work / sizeof work[0], out, sizeof out);
        print_message("golden %s: %ld bytes\n", golden_fba[i].name, n);
        assert_int_equal(n, (long)golden_fba[i].nbytes);
        assert_memory_equal(out, golden_fba[i].bytes, golden_fba[i].nbytes);
    }
}

/* The same streams through buffers exactly as large as each call needs (the counting path). */
static void golden_streams_through_exact_buffers(void **state)
{
    unsigned i, k;
    (void)state;
    for (i = 0; i < GOLDEN_FBA_COUNT; i++) {
        const golden_fba_t *g = &golden_fba[i];
        pepfap_fba_config_t cfg;
        pepfap_fba_enc_t enc;
        pepfap_fap_frame_t f;
        uint8_t out[256];
        size_t pos = 0, need, len;
        golden_config(g, &cfg);
        assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, work, sizeof work / 2), PEPFAP_OK);
        for (k = 0; k < g->nframes; k++) {
            golden_frame(g, k, &f);
            assert_int_equal(pepfap_fba_enc_frame(&enc, &f, NULL, 0, &need), PEPFAP_OK);
            assert_int_equal(pepfap_fba_enc_frame(&enc, &f, out + pos, need, &len), PEPFAP_OK);
            assert_int_equal(len, need);
            pos += len;
        }
        assert_int_equal(pepfap_fba_enc_end(&enc, NULL, 0, &need), PEPFAP_OK);
        assert_int_equal(pepfap_fba_enc_end(&enc, out + pos, need, &len), PEPFAP_OK);
        pos += len;
        assert_int_equal(pos, g->nbytes);
        assert_memory_equal(out, g->bytes, g->nbytes);
    }
}

static void buffer_too_small_writes_nothing_and_changes_nothing(void **state)
{
    static uint16_t work_before[sizeof work / sizeof work[0]];
    const golden_fba_t *g = &golden_fba[1]; /* inter2: three frames */
    pepfap_fba_config_t cfg;
    pepfap_fba_enc_t enc, before;
    pepfap_fap_frame_t f;
    uint8_t out[64], guard[64];
    size_t need, len, pos = 0;
    unsigned k;
    (void)state;
    golden_config(g, &cfg);
    assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, work, sizeof work / 2), PEPFAP_OK);
    for (k = 0; k < g->nframes; k++) {
        golden_frame(g, k, &f);
        assert_int_equal(pepfap_fba_enc_frame(&enc, &f, NULL, 0, &need), PEPFAP_OK);
        memset(out + pos, 0xAA, sizeof out - pos);
        memcpy(guard, out, sizeof out);
        before = enc;
        memcpy(work_before, work, sizeof work);
        if (need > 0) {
            assert_int_equal(pepfap_fba_enc_frame(&enc, &f, out + pos, need - 1, &len),
                             PEPFAP_ERR_BUF_SMALL);
            assert_memory_equal(out, guard, sizeof out); /* not one byte touched */
            assert_memory_equal(&enc, &before, sizeof enc);
            assert_memory_equal(work, work_before, sizeof work); /* models, reconstruction */
        }
        assert_int_equal(pepfap_fba_enc_frame(&enc, &f, out + pos, need, &len), PEPFAP_OK);
        pos += len;
    }
    assert_int_equal(pepfap_fba_enc_end(&enc, out + pos, 4, &len), PEPFAP_ERR_BUF_SMALL);
    assert_int_equal(pepfap_fba_enc_end(&enc, out + pos, sizeof out - pos, &len), PEPFAP_OK);
    pos += len;
    assert_memory_equal(out, g->bytes, g->nbytes);
    assert_int_equal(pos, g->nbytes);
    /* and the stream is over */
    assert_int_equal(pepfap_fba_enc_frame(&enc, &f, out, sizeof out, &len), PEPFAP_ERR_STATE);
    assert_int_equal(pepfap_fba_enc_end(&enc, out, sizeof out, &len), PEPFAP_ERR_STATE);
}

static size_t encode_one(pepfap_fba_config_t *cfg, const pepfap_fap_frame_t *f, uint8_t *out,
                         size_t cap, pepfap_err_t *res)
{
    pepfap_fba_enc_t enc;
    size_t len, len2;
    assert_int_equal(pepfap_fba_enc_init(&enc, cfg, work, sizeof work / 2), PEPFAP_OK);
    *res = pepfap_fba_enc_frame(&enc, f, out, cap, &len);
    assert_true(*res >= 0);
    assert_int_equal(pepfap_fba_enc_end(&enc, out + len, cap - len, &len2), PEPFAP_OK);
    return len + len2;
}

static void out_of_range_values_are_clamped_and_reported(void **state)
{
    pepfap_fba_config_t cfg;
    pepfap_fap_frame_t f;
    uint8_t a[128], b[128];
    size_t na, nb;
    pepfap_err_t ra, rb;
    pepfap_fba_enc_t enc;
    size_t len;
    (void)state;
    pepfap_fba_config_default(&cfg);
    cfg.profile = PEPFAP_FBA_INTRA_ONLY;
    cfg.flags = 0;
    /* open_jaw's intra range at q 1 is +-1080 levels of 4 = +-4320 (spec 2): 99999 -> 4320 */
    pepfap_fap_clear(&f);
    pepfap_fap_set(&f, 3, 99999);
    pepfap_fap_set(&f, 19, -5000000); /* close_t_l_eyelid: -1080 */
    na = encode_one(&cfg, &f, a, sizeof a, &ra);
    assert_int_equal(ra, PEPFAP_CLAMPED);
    pepfap_fap_set(&f, 3, 4320);
    pepfap_fap_set(&f, 19, -1080);
    nb = encode_one(&cfg, &f, b, sizeof b, &rb);
    assert_int_equal(rb, PEPFAP_OK);
    assert_int_equal(na, nb);
    assert_memory_equal(a, b, na);
    /* the count */
    pepfap_fap_set(&f, 3, 99999);
    pepfap_fap_set(&f, 19, -5000000);
    pepfap_fap_set(&f, 20, 5); /* in range */
    assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, NULL, 0), PEPFAP_OK);
    assert_int_equal(pepfap_fba_enc_frame(&enc, &f, a, sizeof a, &len), PEPFAP_CLAMPED);
    assert_int_equal(enc.last_clamped, 2);
    /* an expression select of 9 is clamped to 6 (surprise), an intensity of 200 to 63 */
    pepfap_fap_clear(&f);
    f.mask[0] = 0x02;
    f.expression.select1 = 9;
    f.expression.intensity1 = 200;
    na = encode_one(&cfg, &f, a, sizeof a, &ra);
    assert_int_equal(ra, PEPFAP_CLAMPED);
    f.expression.select1 = 6;
    f.expression.intensity1 = 63;
    nb = encode_one(&cfg, &f, b, sizeof b, &rb);
    assert_int_equal(rb, PEPFAP_OK);
    assert_int_equal(na, nb);
    assert_memory_equal(a, b, na);
}

static void frame_types_follow_period_mask_and_range(void **state)
{
    pepfap_fba_config_t cfg;
    pepfap_fba_enc_t enc;
    pepfap_fap_frame_t f;
    uint8_t out[PEPFAP_FBA_FRAME_BYTES_MAX];
    size_t len;
    unsigned k;
    (void)state;
    pepfap_fba_config_default(&cfg);
    cfg.intra_period = 4;
    assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, work, sizeof work / 2), PEPFAP_OK);
    pepfap_fap_clear(&f);
    pepfap_fap_set(&f, 3, 100);
    pepfap_fap_set(&f, 31, 20);
    for (k = 0; k < 9; k++) { /* intra at 0, 4, 8 */
        f.value[2] = (int32_t)(100 + 8 * k);
        assert_int_equal(pepfap_fba_enc_frame(&enc, &f, out, sizeof out, &len), PEPFAP_OK);
        assert_int_equal(!!(enc.last_events & PEPFAP_FBA_EV_INTRA), k % 4 == 0);
        assert_int_equal(!!(enc.last_events & PEPFAP_FBA_EV_START_CODE), 1);
        assert_true(len >= 5); /* start code at least */
    }
    /* a mask change forces an intra frame */
    pepfap_fap_set(&f, 32, 20);
    assert_int_equal(pepfap_fba_enc_frame(&enc, &f, out, sizeof out, &len), PEPFAP_OK);
    assert_true(enc.last_events & PEPFAP_FBA_EV_INTRA);
    assert_false(enc.last_events & PEPFAP_FBA_EV_FORCED_INTRA);
    assert_int_equal(pepfap_fba_enc_frame(&enc, &f, out, sizeof out, &len), PEPFAP_OK);
    assert_false(enc.last_events & PEPFAP_FBA_EV_INTRA);
    /* a jump beyond the inter range (+-60 levels of 4 = +-240 for open_jaw) escapes to intra */
    f.value[2] += 300;
    assert_int_equal(pepfap_fba_enc_frame(&enc, &f, out, sizeof out, &len), PEPFAP_OK);
    assert_true(enc.last_events & PEPFAP_FBA_EV_INTRA);
    assert_true(enc.last_events & PEPFAP_FBA_EV_FORCED_INTRA);
    f.value[2] += 240; /* exactly 60 levels: still inter */
    assert_int_equal(pepfap_fba_enc_frame(&enc, &f, out, sizeof out, &len), PEPFAP_OK);
    assert_false(enc.last_events & PEPFAP_FBA_EV_INTRA);
    /* asked for */
    pepfap_fba_enc_request_intra(&enc);
    assert_int_equal(pepfap_fba_enc_frame(&enc, &f, out, sizeof out, &len), PEPFAP_OK);
    assert_true(enc.last_events & PEPFAP_FBA_EV_INTRA);
    /* INTER frames without start codes are 4 header bits + segment: a still face costs little */
    cfg.flags = 0;
    cfg.intra_period = 0;
    assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, work, sizeof work / 2), PEPFAP_OK);
    for (k = 0; k < 30; k++)
        assert_int_equal(pepfap_fba_enc_frame(&enc, &f, out, sizeof out, &len), PEPFAP_OK);
    assert_false(enc.last_events & PEPFAP_FBA_EV_INTRA);
    /* 3 FAPs, zero difference, model adapted 29 times: p = 30/150 each, about 3 x 2.3 bits + 4 + 2 */
    assert_true(enc.last_bits <= 16);
}

static void integrity_frames_carry_a_crc(void **state)
{
    pepfap_fba_config_t cfg;
    pepfap_fba_enc_t enc;
    pepfap_fap_frame_t f;
    uint8_t out[PEPFAP_FBA_FRAME_BYTES_MAX];
    size_t len, k, start;
    unsigned frame;
    (void)state;
    pepfap_fba_config_default(&cfg);
    cfg.flags = PEPFAP_FBA_START_CODES | PEPFAP_FBA_INTEGRITY;
    assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, work, sizeof work / 2), PEPFAP_OK);
    pepfap_fap_clear(&f);
    pepfap_fap_set(&f, 3, 700);
    pepfap_fap_set(&f, 48, -9000);
    for (frame = 0; frame < 4; frame++) {
        f.value[2] += 16;
        assert_int_equal(pepfap_fba_enc_frame(&enc, &f, out, sizeof out, &len), PEPFAP_OK);
        start = frame == 0 ? 4 : 0; /* the object start code goes out with the first frame */
        if (frame == 0)
            assert_memory_equal(out, "\x00\x00\x01\xBA", 4);
        /* 00 00 01 BB directly (no 0x7F: aligned), CRC over start code .. stuffing */
        assert_memory_equal(out + start, "\x00\x00\x01\xBB", 4);
        assert_int_equal(enc.nacc, 0); /* every integrity frame ends on a byte boundary */
        assert_int_equal(fba_crc16(FBA_CRC_INIT, out + start, len - start - 2),
                         ((unsigned)out[len - 2] << 8) | out[len - 1]);
        assert_int_not_equal(out[len - 3], 0); /* the stuffing byte ends in '1' */
        assert_int_equal(out[len - 3] & 1, 1);
        /* one flipped bit anywhere is caught */
        for (k = start; k < len - 2; k++) {
            out[k] ^= 0x10;
            assert_int_not_equal(fba_crc16(FBA_CRC_INIT, out + start, len - start - 2),
                                 ((unsigned)out[len - 2] << 8) | out[len - 1]);
            out[k] ^= 0x10;
        }
    }
    /* the end code follows the CRC directly */
    assert_int_equal(pepfap_fba_enc_end(&enc, out, sizeof out, &len), PEPFAP_OK);
    assert_int_equal(len, 4);
    assert_memory_equal(out, "\x00\x00\x01\xB1", 4);
}

static void configuration_is_checked(void **state)
{
    pepfap_fba_config_t cfg;
    pepfap_fba_enc_t enc;
    pepfap_fba_ranges_t ranges;
    uint8_t mask[PEPFAP_MASK_BYTES] = {0x04}; /* FAP 3 */
    (void)state;
    pepfap_fba_config_default(&cfg);
    assert_int_equal(pepfap_fba_enc_init(NULL, &cfg, NULL, 0), PEPFAP_ERR_NULL);
    assert_int_equal(cfg.profile, PEPFAP_FBA_INTER);
    assert_int_equal(cfg.fap_quant, 1);
    assert_int_equal(cfg.frame_rate, 25);
    assert_int_equal(cfg.flags, PEPFAP_FBA_START_CODES);
    assert_int_equal(cfg.intra_period, 25);
    assert_int_equal(cfg.inter_range, 1);
    assert_null(cfg.ranges);
    assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, NULL, 0), PEPFAP_ERR_ARG); /* no workspace */
    cfg.fap_quant = 32;
    assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, work, 1000), PEPFAP_ERR_ARG);
    cfg.fap_quant = 1;
    cfg.frame_rate = 0;
    assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, work, 1000), PEPFAP_ERR_ARG);
    cfg.frame_rate = 25;
    cfg.flags = PEPFAP_FBA_INTEGRITY;
    assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, work, 1000), PEPFAP_ERR_ARG);
    cfg.flags = 0x80;
    assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, work, 1000), PEPFAP_ERR_ARG);
    cfg.flags = 0;
    cfg.profile = 7;
    assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, work, 1000), PEPFAP_ERR_ARG);
    cfg.profile = PEPFAP_FBA_INTER;
    memset(&ranges, 1, sizeof ranges);
    ranges.inter_max[5] = 32;
    cfg.ranges = &ranges;
    assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, work, 1000), PEPFAP_ERR_ARG);
    cfg.ranges = NULL;
    /* RAM: 136 words of reconstruction + 7 sub-values + n words per model (SPEC.md 5):
     * FAP 3 at q 1 with inter code 1: 2 * 60 + 1 = 121; at q 4: 2 * 15 + 1 = 31 */
    assert_int_equal(pepfap_fba_enc_work_words(&cfg, mask), 143 + 121);
    cfg.fap_quant = 4;
    assert_int_equal(pepfap_fba_enc_work_words(&cfg, mask), 143 + 31);
    cfg.inter_range = 3; /* +-180 / 4 = 45 levels: 91 symbols */
    assert_int_equal(pepfap_fba_enc_work_words(&cfg, mask), 143 + 91);
    cfg.inter_range = 32;
    assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, work, 1000), PEPFAP_ERR_ARG);
    cfg.inter_range = 1;
    cfg.profile = PEPFAP_FBA_INTRA_ONLY;
    assert_int_equal(pepfap_fba_enc_work_words(&cfg, mask), 0);
    assert_int_equal(pepfap_fba_enc_work_words(&cfg, NULL), 0);
}

static void workspace_too_small_for_the_mask(void **state)
{
    pepfap_fba_config_t cfg;
    pepfap_fba_enc_t enc;
    pepfap_fap_frame_t f;
    uint8_t out[PEPFAP_FBA_FRAME_BYTES_MAX];
    size_t len;
    (void)state;
    pepfap_fba_config_default(&cfg);
    assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, work, 143 + 121), PEPFAP_OK);
    pepfap_fap_clear(&f);
    pepfap_fap_set(&f, 3, 100);
    assert_int_equal(pepfap_fba_enc_frame(&enc, &f, out, sizeof out, &len), PEPFAP_OK);
    pepfap_fap_set(&f, 4, 100);
    /* memory too small: the code the decoder gives for too little model memory, nothing written */
    memset(out, 0xA5, sizeof out);
    len = 7;
    assert_int_equal(pepfap_fba_enc_frame(&enc, &f, out, sizeof out, &len), PEPFAP_ERR_BUF_SMALL);
    assert_int_equal(out[0], 0xA5);
    assert_int_equal(len, 7);
    /* at init: a workspace below the reconstruction part */
    assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, work, 1), PEPFAP_ERR_BUF_SMALL);
}

/* Writer model of the decoder's look-ahead (SPEC.md 7). */
static void lookahead_hazard_model(void **state)
{
    fba_bitw_t w;
    uint8_t buf[3];
    unsigned i;
    (void)state;
    /* z = 22: any next bit trips */
    fba_bitw_init(&w, NULL, 0, 0, 0, 0);
    for (i = 0; i < 22; i++)
        fba_bitw_coded(&w, 0);
    fba_bitw_segment_end(&w, 7);
    assert_int_equal(w.hazard, 1);
    assert_int_equal(w.hazard_tag, 7);
    /* z = 9: 13 following raw zeros trip, a '1' among them does not */
    fba_bitw_init(&w, NULL, 0, 0, 0, 0);
    fba_bitw_coded(&w, 1);
    for (i = 0; i < 9; i++)
        fba_bitw_coded(&w, 0);
    fba_bitw_segment_end(&w, 1);
    assert_int_equal(w.watch, 13);
    assert_int_equal(fba_bitw_would_trip(&w, 0x0008u, 16), 0); /* '1' is the 13th bit */
    assert_int_equal(fba_bitw_would_trip(&w, 0x0004u, 16), 1); /* 13 zeros first */
    assert_int_equal(fba_bitw_would_trip(&w, 0x0000u, 16), 1);
    assert_int_equal(fba_bitw_would_trip(&w, 0x0000u, 5), 1); /* too few known: assume so */
    fba_bitw_raw_bits(&w, 0, 12);
    assert_int_equal(w.hazard, 0);
    fba_bitw_raw(&w, 0);
    assert_int_equal(w.hazard, 1);
    assert_int_equal(w.hazard_tag, 1);
    /* z = 8: never */
    fba_bitw_init(&w, NULL, 0, 0, 0, 0);
    fba_bitw_coded(&w, 1);
    for (i = 0; i < 8; i++)
        fba_bitw_coded(&w, 0);
    fba_bitw_segment_end(&w, 1);
    assert_int_equal(w.watch, 0);
    fba_bitw_raw_bits(&w, 0, 32);
    assert_int_equal(w.hazard, 0);
    /* the stuffing filter: 22 zeros, then '1' before the 23rd */
    fba_bitw_init(&w, buf, sizeof buf, 0, 0, 0);
    for (i = 0; i < 23; i++)
        fba_bitw_coded(&w, 0);
    assert_int_equal(fba_bitw_bits(&w), 24);
    assert_int_equal(w.len, 3);
    assert_memory_equal(buf, "\x00\x00\x02", 3); /* 22 zeros, the stuffed '1', the 23rd zero */
    fba_bitw_raw_bits(&w, 0xFF, 8);
    assert_int_equal(w.overflow, 1); /* a 4th byte does not fit a 3-byte buffer */
    assert_int_equal(w.len, 4);
}

/* 16-bit LCG, the same on every target */
static uint32_t lcg(uint32_t *s)
{
    *s = *s * 1103515245u + 12345u;
    return (*s >> 16) & 0x7FFFu;
}

/* Decodes a whole stream with the library's decoder (which reproduces the reference decoder's
 * look-ahead, spec 14.6): frames out and errors. */
static uint8_t dec_buf[1024];
static uint16_t dec_models[4096];
static void decode_all(const uint8_t *data, size_t len, unsigned *frames, unsigned *errors,
                       pepfap_fap_frame_t *last)
{
    pepfap_fba_dec_config_t cfg = {dec_buf, sizeof dec_buf, 0, dec_models, 4096};
    static pepfap_fba_dec_t dec;
    pepfap_fap_frame_t f;
    size_t used;
    pepfap_err_t r;
    unsigned guard, ends = 0;
    *frames = *errors = 0;
    assert_int_equal(pepfap_fba_dec_init(&dec, &cfg), PEPFAP_OK);
    assert_int_equal(pepfap_fba_dec_feed(&dec, data, len, &used), PEPFAP_OK);
    assert_int_equal(used, len);
    assert_int_equal(pepfap_fba_dec_finish(&dec), PEPFAP_OK);
    /* After finish(), END comes at the end code and again once every byte is used. */
    for (guard = 0; guard < 10000u; guard++) {
        r = pepfap_fba_dec_poll(&dec, &f, NULL);
        if (r == PEPFAP_NEED_INPUT || (r == PEPFAP_END && ends++ > 0))
            break;
        if (r == PEPFAP_FRAME) {
            ++*frames;
            *last = f;
        } else if (r < 0) {
            ++*errors;
        }
    }
    assert_true(guard < 10000u);
}

/* Finds frames whose low-level segment ends in >= 9 coded zeros one bit before a byte boundary:
 * the next frame's plane start code must be left out, and at the end an empty intra frame goes
 * before the end code (SPEC.md 7). The same streams written without that care (the encoder told
 * that no window is open) make the decoder fail: the hazard is real. */
static void false_stuffing_is_avoided(void **state)
{
    pepfap_fba_config_t cfg;
    pepfap_fba_enc_t enc, copy;
    pepfap_fap_frame_t f, got;
    static uint8_t good[3 * PEPFAP_FBA_FRAME_BYTES_MAX], naive[3 * PEPFAP_FBA_FRAME_BYTES_MAX];
    size_t n1, len, glen, nlen;
    uint32_t seed = 1;
    unsigned trial, i, omitted = 0, appended = 0, frames, errors;
    (void)state;
    pepfap_fba_config_default(&cfg);
    cfg.profile = PEPFAP_FBA_INTRA_ONLY;
    for (trial = 0; trial < 40000u && (omitted < 3 || appended < 3); trial++) {
        assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, NULL, 0), PEPFAP_OK);
        pepfap_fap_clear(&f);
        for (i = 3; i <= 68; i++)
            if (lcg(&seed) % 8u == 0u)
                pepfap_fap_set(&f, i, (int32_t)(lcg(&seed) % 601u) - 300);
        assert_true(pepfap_fba_enc_frame(&enc, &f, good, sizeof good, &n1) >= 0);
        if (enc.watch == 0 || enc.nacc != 7)
            continue; /* z < 9, or the stuffing would be longer than 1 bit */
        memcpy(naive, good, n1);

        /* the stream ends here: one empty intra frame before the end code */
        copy = enc;
        assert_int_equal(pepfap_fba_enc_end(&copy, good + n1, sizeof good - n1, &len), PEPFAP_OK);
        assert_int_equal(copy.frames, 2);
        assert_int_equal(good[n1] & 1, 1); /* its is_intra '1' completes the partial byte */
        assert_memory_equal(good + n1 + len - 4, "\x00\x00\x01\xB1", 4);
        decode_all(good, n1 + len, &frames, &errors, &got);
        assert_int_equal(errors, 0);
        assert_int_equal(frames, 2); /* the frame, and its repetition */
        copy = enc;
        copy.watch = 0; /* naive: the encoder does not know */
        assert_int_equal(pepfap_fba_enc_end(&copy, naive + n1, sizeof naive - n1, &len), PEPFAP_OK);
        assert_int_equal(copy.frames, 1);
        decode_all(naive, n1 + len, &frames, &errors, &got);
        assert_true(errors >= 1 || frames == 0);
        appended++;

        /* another frame follows: its plane start code is left out */
        copy = enc;
        assert_true(pepfap_fba_enc_frame(&enc, &f, good + n1, sizeof good - n1, &len) >= 0);
        assert_true(enc.last_events & PEPFAP_FBA_EV_SC_OMITTED);
        assert_false(enc.last_events & PEPFAP_FBA_EV_START_CODE);
        assert_int_equal(good[n1] & 1, 1);
        glen = n1 + len;
        assert_int_equal(pepfap_fba_enc_end(&enc, good + glen, sizeof good - glen, &len), PEPFAP_OK);
        glen += len;
        decode_all(good, glen, &frames, &errors, &got);
        assert_int_equal(errors, 0);
        assert_true(frames >= 2);
        copy.watch = 0;
        assert_true(pepfap_fba_enc_frame(&copy, &f, naive + n1, sizeof naive - n1, &len) >= 0);
        assert_true(copy.last_events & PEPFAP_FBA_EV_START_CODE);
        nlen = n1 + len;
        assert_int_equal(pepfap_fba_enc_end(&copy, naive + nlen, sizeof naive - nlen, &len), PEPFAP_OK);
        nlen += len;
        decode_all(naive, nlen, &frames, &errors, &got);
        assert_true(errors >= 1);
        omitted++;
    }
    print_message("found %u cases in %u trials\n", omitted, trial);
    assert_true(omitted >= 3);
    assert_true(appended >= 3);
}

/* A false-stuffing window inside a frame: the viseme segment ends in >= 9 coded zeros, viseme_def
 * is 0 and the low-level segment starts with zeros (FAP 3 at the top of its range). No choice of
 * preamble helps there: the encoder moves the blend by a level (SPEC.md 7). The decoder must read
 * every such frame without error, and the blend must be within 2.5 steps. */
static void false_stuffing_inside_a_frame_is_nudged_away(void **state)
{
    pepfap_fba_config_t cfg;
    pepfap_fba_enc_t enc;
    pepfap_fap_frame_t f, got;
    uint8_t out[2 * PEPFAP_FBA_FRAME_BYTES_MAX];
    size_t len, len2;
    unsigned s1, s2, blend, nudged = 0, frames, errors;
    (void)state;
    pepfap_fba_config_default(&cfg);
    cfg.profile = PEPFAP_FBA_INTRA_ONLY;
    cfg.flags = 0;
    for (s1 = 0; s1 < 15; s1++)
        for (s2 = 0; s2 < 15; s2++)
            for (blend = 0; blend < 64; blend++) {
                assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, NULL, 0), PEPFAP_OK);
                pepfap_fap_clear(&f);
                pepfap_fap_set(&f, 3, 4320);
                f.mask[0] |= 0x01; /* FAP 1 */
                f.viseme.select1 = (uint8_t)s1;
                f.viseme.select2 = (uint8_t)s2;
                f.viseme.blend = (uint8_t)blend;
                assert_int_equal(pepfap_fba_enc_frame(&enc, &f, out, sizeof out, &len), PEPFAP_OK);
                if (!(enc.last_events & PEPFAP_FBA_EV_NUDGED))
                    continue;
                nudged++;
                assert_int_equal(pepfap_fba_enc_end(&enc, out + len, sizeof out - len, &len2), PEPFAP_OK);
                decode_all(out, len + len2, &frames, &errors, &got);
                assert_int_equal(errors, 0);
                assert_true(frames >= 1);
                assert_int_equal(got.viseme.select1, s1);
                assert_int_equal(got.viseme.select2, s2);
                assert_true(got.viseme.blend + 2u >= blend && got.viseme.blend <= blend + 2u);
                assert_int_not_equal(got.viseme.blend, blend);
                assert_int_equal(got.value[2], 4320);
            }
    print_message("%u of %u frames nudged\n", nudged, 15u * 15u * 64u);
    assert_true(nudged >= 10);
}

/* PEPFAP_FBA_FRAME_BYTES_MAX holds the heaviest frames: every FAP masked, all four range tables at
 * code 31, FAP 1 and FAP 2, the integrity field, a carried partial byte, values at the extremes
 * and at random. */
static void frame_bytes_max_is_an_upper_bound(void **state)
{
    pepfap_fba_config_t cfg;
    pepfap_fba_enc_t enc;
    pepfap_fba_ranges_t wide;
    pepfap_fap_frame_t f;
    size_t need, worst = 0, e;
    uint32_t seed = 7;
    unsigned i, k, flags;
    (void)state;
    memset(&wide, 31, sizeof wide);
    /* inter codes 1: the models of 66 FAPs fit the workspace (121 words each); the tables are as
     * long as ever (codes 0 would write runs of zeros, a start-code emulation, SPEC.md 7.1) */
    memset(wide.inter_max, 1, sizeof wide.inter_max);
    memset(wide.inter_min, 1, sizeof wide.inter_min);
    for (flags = 0; flags < 3; flags++)
        for (k = 0; k < 60; k++) {
            pepfap_fba_config_default(&cfg);
            cfg.profile = PEPFAP_FBA_INTER; /* intra frames are the heaviest: all four tables */
            cfg.ranges = &wide;
            cfg.fap_quant = 0; /* widest symbol ranges: 3721 symbols */
            cfg.flags = (uint8_t)(flags == 0 ? 0 : flags == 1 ? PEPFAP_FBA_START_CODES
                                                             : PEPFAP_FBA_START_CODES | PEPFAP_FBA_INTEGRITY);
            assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, work, sizeof work / 2), PEPFAP_OK);
            pepfap_fap_clear(&f);
            for (i = 3; i <= 68; i++)
                pepfap_fap_set(&f, i, k % 3 == 0 ? 1860 : k % 3 == 1 ? -1860 : (int32_t)(lcg(&seed) % 3721u) - 1860);
            f.mask[0] |= 0x03;
            f.viseme.select1 = 14;
            f.viseme.blend = (uint8_t)(lcg(&seed) % 64u);
            f.expression.select2 = 6;
            f.expression.intensity1 = (uint8_t)(lcg(&seed) % 64u);
            /* a first tiny frame leaves a partial byte (plain streams) */
            assert_true(pepfap_fba_enc_frame(&enc, &f, NULL, 0, &need) >= 0);
            assert_true(pepfap_fba_enc_frame(&enc, &f, work_bytes, sizeof work_bytes, &e) >= 0);
            assert_true(pepfap_fba_enc_frame(&enc, &f, NULL, 0, &need) >= 0);
            if (need > worst)
                worst = need;
            assert_true(need <= PEPFAP_FBA_FRAME_BYTES_MAX);
            pepfap_fba_enc_request_intra(&enc);
            assert_true(pepfap_fba_enc_frame(&enc, &f, NULL, 0, &need) >= 0);
            assert_true(need <= PEPFAP_FBA_FRAME_BYTES_MAX);
            if (need > worst)
                worst = need;
        }
    print_message("heaviest frame: %u bytes (bound %u)\n", (unsigned)worst, PEPFAP_FBA_FRAME_BYTES_MAX);
}

/* Property test: random configurations, masks, values (in and out of range), FAP 1 / FAP 2, random
 * buffer sizes. Sizing always predicts the bytes; the decoder reads every stream without error and
 * every masked value comes back within half a step of the (clamped) input, except in frames the
 * encoder reports as nudged. */
static void random_streams_size_exactly_and_decode(void **state)
{
    static uint8_t stream[64 * PEPFAP_FBA_FRAME_BYTES_MAX];
    static pepfap_fap_frame_t in[40];
    static uint8_t nudged[40];
    static pepfap_fba_dec_t dec;
    pepfap_fba_config_t cfg;
    pepfap_fba_enc_t enc;
    pepfap_fap_frame_t f;
    uint32_t seed = 12345;
    unsigned run, k, i, nframes, out_frames;
    size_t pos, need, len, cap, used;
    (void)state;
    for (run = 0; run < 150; run++) {
        pepfap_fba_config_default(&cfg);
        cfg.profile = (uint8_t)(lcg(&seed) % 2u);
        cfg.fap_quant = (uint8_t)(lcg(&seed) % 32u);
        cfg.intra_period = (uint16_t)(lcg(&seed) % 12u);
        cfg.inter_range = (uint8_t)(1u + lcg(&seed) % 3u);
        cfg.flags = (uint8_t)(lcg(&seed) % 3u); /* plain, start codes, (1 | 2) below */
        if (cfg.flags == 2u)
            cfg.flags = PEPFAP_FBA_START_CODES | PEPFAP_FBA_INTEGRITY;
        assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, work, sizeof work / 2), PEPFAP_OK);
        nframes = 10u + lcg(&seed) % 30u;
        pos = 0;
        pepfap_fap_clear(&f);
        for (k = 0; k < nframes; k++) {
            if (k == 0 || lcg(&seed) % 8u == 0u) { /* a new mask now and then */
                pepfap_fap_clear(&f);
                for (i = 3; i <= 68; i++)
                    if (lcg(&seed) % 3u == 0u)
                        pepfap_fap_set(&f, i, 0);
                if (lcg(&seed) % 4u == 0u)
                    f.mask[0] |= 0x01;
                if (lcg(&seed) % 4u == 0u)
                    f.mask[0] |= 0x02;
            }
            for (i = 2; i < 68; i++) /* small steps mostly, a jump or an outlier sometimes */
                f.value[i] += (int32_t)(lcg(&seed) % 41u) - 20 +
                              (lcg(&seed) % 16u == 0u ? (int32_t)(lcg(&seed) % 20001u) - 10000 : 0);
            f.viseme.select1 = (uint8_t)(lcg(&seed) % 17u);
            f.viseme.select2 = (uint8_t)(lcg(&seed) % 15u);
            f.viseme.blend = (uint8_t)(lcg(&seed) % 70u);
            f.viseme.def = (uint8_t)(lcg(&seed) % 2u);
            f.expression.select1 = (uint8_t)(lcg(&seed) % 7u);
            f.expression.intensity1 = (uint8_t)(lcg(&seed) % 64u);
            f.expression.select2 = (uint8_t)(lcg(&seed) % 8u);
            f.expression.intensity2 = (uint8_t)(lcg(&seed) % 64u);
            f.expression.init_face = (uint8_t)(lcg(&seed) % 2u);
            f.expression.def = (uint8_t)(lcg(&seed) % 2u);
            in[k] = f;
            assert_true(pepfap_fba_enc_frame(&enc, &f, NULL, 0, &need) >= 0);
            cap = lcg(&seed) % 2u ? need : sizeof stream - pos;
            assert_true(pepfap_fba_enc_frame(&enc, &f, stream + pos, cap, &len) >= 0);
            assert_int_equal(len, need);
            nudged[k] = (enc.last_events & PEPFAP_FBA_EV_NUDGED) != 0;
            pos += len;
        }
        assert_int_equal(pepfap_fba_enc_end(&enc, NULL, 0, &need), PEPFAP_OK);
        assert_int_equal(pepfap_fba_enc_end(&enc, stream + pos, need, &len), PEPFAP_OK);
        assert_int_equal(len, need);
        pos += len;

        {
            pepfap_fba_dec_config_t dcfg = {dec_buf, sizeof dec_buf,
                                            (uint8_t)((cfg.flags & PEPFAP_FBA_INTEGRITY) ? PEPFAP_FBADEC_INTEGRITY : 0u),
                                            NULL, 0};
            static uint16_t big_models[66u * 361u + 400u];
            pepfap_err_t r;
            unsigned guard;
            dcfg.model_mem = big_models;
            dcfg.model_words = sizeof big_models / sizeof big_models[0];
            assert_int_equal(pepfap_fba_dec_init(&dec, &dcfg), PEPFAP_OK);
            out_frames = 0;
            for (used = 0, k = 0, guard = 0; guard < 1000000u; guard++) {
                size_t u;
                if (used < pos) {
                    assert_int_equal(pepfap_fba_dec_feed(&dec, stream + used, pos - used, &u), PEPFAP_OK);
                    used += u;
                    if (used == pos)
                        assert_int_equal(pepfap_fba_dec_finish(&dec), PEPFAP_OK);
                }
                r = pepfap_fba_dec_poll(&dec, &f, NULL);
                if ((r == PEPFAP_NEED_INPUT || r == PEPFAP_END) && used == pos)
                    break;
                assert_true(r >= 0);
                if (r != PEPFAP_FRAME)
                    continue;
                if (out_frames < nframes && !nudged[out_frames]) {
                    const pepfap_fap_frame_t *x = &in[out_frames];
                    for (i = 2; i < 68; i++) {
                        uint32_t step = fba_step_ll(i, cfg.fap_quant), unit = step ? step : 1u;
                        int32_t lim = (int32_t)fba_range_levels(fba_default_range_v(i, 0), cfg.fap_quant) * (int32_t)unit;
                        int32_t t = x->value[i] < -lim ? -lim : x->value[i] > lim ? lim : x->value[i];
                        int32_t e = f.value[i] - t;
                        if (!pepfap_fap_is_set(x, i + 1u))
                            continue;
                        if (e < 0)
                            e = -e;
                        assert_true(2u * (uint32_t)e <= step);
                    }
                    if (pepfap_fap_is_set(x, 1)) {
                        assert_int_equal(f.viseme.select1, x->viseme.select1 > 14 ? 14 : x->viseme.select1);
                        assert_int_equal(f.viseme.select2, x->viseme.select2);
                        assert_int_equal(f.viseme.def, x->viseme.def);
                    }
                    if (pepfap_fap_is_set(x, 2)) {
                        assert_int_equal(f.expression.select2, x->expression.select2 > 6 ? 6 : x->expression.select2);
                        assert_int_equal(f.expression.init_face, x->expression.init_face);
                    }
                }
                out_frames++;
            }
            assert_true(out_frames >= nframes);
            assert_int_equal(pepfap_fba_dec_stats(&dec)->errors, 0);
        }
    }
}

static void context_sizes(void **state)
{
    (void)state;
    print_message("sizeof(pepfap_fba_enc_t) = %u, sizeof(pepfap_fba_config_t) = %u\n",
                  (unsigned)sizeof(pepfap_fba_enc_t), (unsigned)sizeof(pepfap_fba_config_t));
    /* a few dozen bytes (less on AVR): 72 on x86-64 since the config has table_period and
     * keep_tables beside its pointer, 80 with the pointer to the optional speed table (issue 11:
     * the table itself is the caller's, 4 bytes per entry), 88 with the mask of the last table
     * frame (SPEC.md 4.7, a new mask sends the tables) */
    assert_int_equal(sizeof(pepfap_fba_enc_fap_t), 4);
    assert_true(sizeof(pepfap_fba_enc_t) <= 96);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(golden_streams_are_byte_exact),
        cmocka_unit_test(golden_streams_through_exact_buffers),
        cmocka_unit_test(buffer_too_small_writes_nothing_and_changes_nothing),
        cmocka_unit_test(out_of_range_values_are_clamped_and_reported),
        cmocka_unit_test(frame_types_follow_period_mask_and_range),
        cmocka_unit_test(integrity_frames_carry_a_crc),
        cmocka_unit_test(configuration_is_checked),
        cmocka_unit_test(workspace_too_small_for_the_mask),
        cmocka_unit_test(lookahead_hazard_model),
        cmocka_unit_test(false_stuffing_is_avoided),
        cmocka_unit_test(false_stuffing_inside_a_frame_is_nudged_away),
        cmocka_unit_test(frame_bytes_max_is_an_upper_bound),
        cmocka_unit_test(random_streams_size_exactly_and_decode),
        cmocka_unit_test(context_sizes),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
