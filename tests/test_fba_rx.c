/* SPDX-License-Identifier: Zlib */
/*
 * The decoder's receiver configuration (pepfap_fba_rx_t, issue 11): on every shared .fap file,
 * encoded in several profiles, and on damaged and hand-written streams, it must give exactly the
 * results of the full decoder (pepfap_fba_dec_t: frames, errors, ends, info) and, for the FAPs
 * it keeps, exactly its values and mask bits; the FAPs it does not keep are 0 and unmasked.
 * The full decoder itself is checked against hand-derived vectors and the independent spec
 * model elsewhere (test_fba_dec.c, test_fba_roundtrip.c, make test-fba-ref); here the range
 * store both share is also checked against the independent test writer (fba_testenc.h): ranges
 * keep the fap_quant of the frame that sent them.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fapfile.h"
#include "fba_testenc.h"
#include "pepfap.h"
#include "shared_data.h"

static uint16_t model_full[PEPFAP_FBADEC_MODEL_WORDS_MAX];
static uint16_t model_rx[PEPFAP_FBADEC_MODEL_WORDS_MAX];
static uint8_t buf_full[4096], buf_rx[4096];
static pepfap_fba_dec_t full;
static pepfap_fba_rx_t rx;
static pepfap_fap_frame_t rx_out;

/* The FAPs of pepfap_servo_hobby_face (the ATmega328P receiver's servo map), and another set
 * with FAP 1 / FAP 2 and FAPs at the group edges. */
static const uint8_t hobby[] = {3, 6, 7, 12, 13, 19, 20, 23, 24, 25, 26, 31, 32, 33, 34, 35, 36, 0};
static const uint8_t edges[] = {1, 2, 3, 18, 19, 30, 31, 38, 42, 47, 48, 49, 50, 60, 64, 68, 0};

static void make_keep(const uint8_t *faps, uint8_t keep[PEPFAP_MASK_BYTES])
{
    memset(keep, 0, PEPFAP_MASK_BYTES);
    for (; *faps; faps++)
        keep[(*faps - 1u) >> 3] |= (uint8_t)(1u << ((*faps - 1u) & 7u));
}

static int kept(const uint8_t keep[PEPFAP_MASK_BYTES], unsigned n)
{
    return (keep[(n - 1u) >> 3] >> ((n - 1u) & 7u)) & 1u;
}

/* What the receiver keeps: keep, plus the left/right partner of every kept FAP while the
 * decoder's left/right fill is on (SPEC.md 5.1: the fill needs the partner's value). */
static void effective_keep(const uint8_t keep[PEPFAP_MASK_BYTES], uint8_t flags, uint8_t out[PEPFAP_MASK_BYTES])
{
    unsigned k, l, r;
    memcpy(out, keep, PEPFAP_MASK_BYTES);
    for (k = 0; !(flags & PEPFAP_FBADEC_NO_LR) && k < PEPFAP_NUM_LR_PAIRS; k++) {
        assert_int_equal(pepfap_fap_lr_pair(k, &l, &r), PEPFAP_OK);
        if (kept(keep, l) || kept(keep, r)) {
            out[(l - 1u) >> 3] |= (uint8_t)(1u << ((l - 1u) & 7u));
            out[(r - 1u) >> 3] |= (uint8_t)(1u << ((r - 1u) & 7u));
        }
    }
}

/* ---- the shared files ---- */
static shared_files_t shared;

static int load_files(void **state)
{
    fapfile_read_opts_t o;
    (void)state;
    fapfile_read_opts_default(&o);
    o.diag = NULL;
    return shared_files_load(&shared, &o);
}

static int free_files(void **state)
{
    (void)state;
    return shared_files_free(&shared);
}

static uint8_t *encode_file(const fapfile_t *f, const pepfap_fba_config_t *cfg, size_t *len_out)
{
    static uint16_t work[1 << 18];
    pepfap_fba_enc_t enc;
    size_t k, len, n = 0, cap = f->count * PEPFAP_FBA_FRAME_BYTES_MAX + PEPFAP_FBA_END_BYTES_MAX;
    size_t words = pepfap_fba_enc_work_words(cfg, NULL);
    uint8_t *bytes = malloc(cap);
    assert_non_null(bytes);
    assert_true(words <= sizeof work / sizeof work[0]);
    assert_int_equal(pepfap_fba_enc_init(&enc, cfg, work, words), PEPFAP_OK);
    for (k = 0; k < f->count; k++) {
        pepfap_err_t e = pepfap_fba_enc_frame(&enc, &f->frames[k], bytes + n, cap - n, &len);
        assert_true(e == PEPFAP_OK || e == PEPFAP_CLAMPED);
        n += len;
    }
    assert_true(pepfap_fba_enc_end(&enc, bytes + n, cap - n, &len) >= 0);
    *len_out = n + len;
    return bytes;
}

/* Runs both decoders side by side over data, fed in pieces of `piece` bytes (0: all at once),
 * with the same buffer size, and checks every poll result against each other. Returns the
 * number of frames. */
static unsigned long compare(const uint8_t *data, size_t len, size_t piece, uint8_t flags, uint16_t buf_size,
                             const uint8_t keep_asked[PEPFAP_MASK_BYTES], int with_models)
{
    uint8_t keep[PEPFAP_MASK_BYTES];
    pepfap_fba_dec_config_t cf = {buf_full, buf_size, flags, with_models ? model_full : NULL,
                                  with_models ? PEPFAP_FBADEC_MODEL_WORDS_MAX : 0};
    pepfap_fba_dec_config_t cr = {buf_rx, buf_size, flags, with_models ? model_rx : NULL,
                                  with_models ? PEPFAP_FBADEC_MODEL_WORDS_MAX : 0};
    size_t off = 0;
    int finished = 0, ends = 0;
    unsigned long frames = 0, polls = 0;
    assert_int_equal(pepfap_fba_dec_init(&full, &cf), PEPFAP_OK);
    effective_keep(keep_asked, flags, keep);
    assert_int_equal(pepfap_fba_rx_init(&rx, &cr, keep_asked, &rx_out), PEPFAP_OK);
    for (;;) {
        if (off < len) {
            size_t want = piece && piece < len - off ? piece : len - off, u1, u2;
            assert_int_equal(pepfap_fba_dec_feed(&full, data + off, want, &u1), PEPFAP_OK);
            assert_int_equal(pepfap_fba_rx_feed(&rx, data + off, want, &u2), PEPFAP_OK);
            assert_int_equal(u1, u2);
            off += u1;
        } else if (!finished) {
            assert_int_equal(pepfap_fba_dec_finish(&full), PEPFAP_OK);
            assert_int_equal(pepfap_fba_rx_finish(&rx), PEPFAP_OK);
            finished = 1;
        }
        for (;;) {
            pepfap_fap_frame_t f;
            pepfap_fba_dec_info_t i1, i2;
            pepfap_err_t r1, r2;
            unsigned n;
            memset(&i1, 0, sizeof i1); /* padding: compared as memory below */
            memset(&i2, 0, sizeof i2);
            r1 = pepfap_fba_dec_poll(&full, &f, &i1);
            r2 = pepfap_fba_rx_poll(&rx, &i2);
            if (r1 == PEPFAP_ERR_VALUE && r2 != r1) {
                /* A damaged inter frame that only the full decoder can see is impossible: the
                 * illegal value is in a FAP the receiver does not keep (SPEC.md 5.1). From here
                 * on the two may differ. */
                assert_true(r2 == PEPFAP_FRAME || r2 == PEPFAP_NEED_INPUT); /* or its framing check waits */
                return frames;
            }
            assert_int_equal(r1, r2);
            assert_true(++polls < 100000000ul);
            if (r1 == PEPFAP_NEED_INPUT)
                break;
            if (r1 == PEPFAP_END) {
                if (finished && ++ends == 2)
                    goto done;
                continue;
            }
            ends = 0;
            if (r1 != PEPFAP_FRAME)
                continue;
            frames++;
            assert_memory_equal(&i1, &i2, sizeof i1);
            for (n = 1; n <= PEPFAP_NUM_FAPS; n++) {
                if (kept(keep, n)) {
                    assert_int_equal(pepfap_fap_is_set(&rx_out, n), pepfap_fap_is_set(&f, n));
                    if (n > 2)
                        assert_int_equal(rx_out.value[n - 1], f.value[n - 1]);
                } else {
                    assert_false(pepfap_fap_is_set(&rx_out, n));
                    assert_int_equal(rx_out.value[n - 1], 0);
                }
            }
            if (kept(keep, 1))
                assert_memory_equal(&rx_out.viseme, &f.viseme, sizeof f.viseme);
            if (kept(keep, 2))
                assert_memory_equal(&rx_out.expression, &f.expression, sizeof f.expression);
        }
    }
done:
    {
        pepfap_fba_dec_stats_t s1 = *pepfap_fba_dec_stats(&full), s2 = *pepfap_fba_rx_stats(&rx);
        s1.clamped = s2.clamped = 0; /* the receiver counts kept FAPs only */
        assert_memory_equal(&s1, &s2, sizeof s1);
        assert_int_equal(s1.frames, frames);
    }
    return frames;
}

/* Every shared file, intra-only (the 328P link: start codes + CRC, no model memory) and inter
 * with and without start codes, whole and byte by byte, both keep sets. */
static void same_frames_as_full_decoder_on_shared_data(void **state)
{
    static const struct {
        uint8_t profile, quant, flags, models;
        uint16_t period;
    } cfgs[] = {
        {PEPFAP_FBA_INTRA_ONLY, 1, PEPFAP_FBA_START_CODES | PEPFAP_FBA_INTEGRITY, 0, 0},
        {PEPFAP_FBA_INTRA_ONLY, 7, 0, 0, 0},
        {PEPFAP_FBA_INTER, 4, 0, 1, 25},
        {PEPFAP_FBA_INTER, 2, PEPFAP_FBA_START_CODES, 1, 10},
        {PEPFAP_FBA_INTER, 0, PEPFAP_FBA_START_CODES, 1, 0},
        {PEPFAP_FBA_INTER, 31, PEPFAP_FBA_START_CODES | PEPFAP_FBA_INTEGRITY, 1, 25},
    };
    uint8_t kh[PEPFAP_MASK_BYTES], ke[PEPFAP_MASK_BYTES];
    unsigned long frames = 0;
    size_t fi, ci;
    (void)state;
    make_keep(hobby, kh);
    make_keep(edges, ke);
    for (fi = 0; fi < shared.n; fi++)
        for (ci = 0; ci < sizeof cfgs / sizeof cfgs[0]; ci++) {
            pepfap_fba_config_t cfg;
            size_t len;
            uint8_t *s;
            uint8_t dflags = (cfgs[ci].flags & PEPFAP_FBA_INTEGRITY) ? PEPFAP_FBADEC_INTEGRITY : 0;
            pepfap_fba_config_default(&cfg);
            cfg.profile = cfgs[ci].profile;
            cfg.fap_quant = cfgs[ci].quant;
            cfg.flags = cfgs[ci].flags;
            cfg.intra_period = cfgs[ci].period;
            s = encode_file(&shared.file[fi], &cfg, &len);
            frames += compare(s, len, 0, dflags, sizeof buf_full, kh, cfgs[ci].models);
            frames += compare(s, len, fi % 2 ? 1 : 7, (uint8_t)(dflags | (ci % 2 ? PEPFAP_FBADEC_NO_LR : 0)), 300, ke,
                              cfgs[ci].models);
            free(s);
        }
    assert_true(frames > 10000ul);
}

/* An intra-only receiver (no model memory) fed an inter stream drops its inter frames exactly as
 * the full decoder does; damaged streams (bits flipped, bytes cut) give the same results. */
static void same_results_on_damaged_streams(void **state)
{
    uint8_t kh[PEPFAP_MASK_BYTES];
    size_t fi;
    (void)state;
    make_keep(hobby, kh);
    for (fi = 0; fi < shared.n; fi += 3) {
        pepfap_fba_config_t cfg;
        size_t len, k;
        uint8_t *s;
        uint32_t seed = 12345u + (uint32_t)fi;
        pepfap_fba_config_default(&cfg);
        cfg.fap_quant = 3;
        s = encode_file(&shared.file[fi], &cfg, &len);
        (void)compare(s, len, 0, 0, sizeof buf_full, kh, 0); /* inter frames: PEPFAP_ERR_BUF_SMALL */
        for (k = 0; k < 40; k++) { /* 40 flipped bits */
            seed = seed * 1103515245u + 12345u;
            s[(seed >> 8) % len] ^= (uint8_t)(1u << ((seed >> 4) & 7u));
        }
        (void)compare(s, len, 0, 0, sizeof buf_full, kh, 1);
        (void)compare(s, len, 3, 0, 200, kh, 1);
        (void)compare(s, len / 2, 1, 0, 200, kh, 1);
        free(s);
    }
}

/* Ranges are kept with the fap_quant of the intra frame that sent them (spec 5.5): frame 1
 * (fap_quant 2) sends intra and inter tables, frame 2 (fap_quant 7) sends none, so its ranges are
 * still 3 x 60 / 2 = 90 and 2 x 60 / 2 = 60 levels, where recomputing them at fap_quant 7 would
 * give 25 / 17. The stream comes from the independent test writer; the values are derived by
 * hand: level x QP x fap_quant (QP of FAP 3 = 4, FAP 19 = 1). */
static void ranges_keep_the_quant_they_came_with(void **state)
{
    tw_t w;
    tst_t st;
    tfr_t f;
    uint8_t keep[PEPFAP_MASK_BYTES];
    static const uint8_t k319[] = {3, 19, 0};
    pepfap_fba_dec_config_t cr = {buf_rx, sizeof buf_rx, 0, model_rx, PEPFAP_FBADEC_MODEL_WORDS_MAX};
    static const int32_t want3[4] = {88 * 4 * 2, -59 * 4 * 7, (-59 + 29) * 4 * 7, 89 * 4 * 7};
    static const int32_t want19[4] = {-60 * 2, 90 * 7, (90 - 30) * 7, -60 * 7};
    static const int32_t sub_intra[7] = {3, 5, 4, 2, 3, 6, 1}, sub_inter[7] = {1, -1, 1, 0, -1, 0, 1};
    size_t used;
    int n = 0, k;
    (void)state;
    tw_init(&w, 4096);
    tst_init(&st);
    tfr_clear(&f);
    f.mask[0] = 0x07; /* FAP 1, 2, 3 */
    memcpy(f.sub, sub_intra, sizeof f.sub);
    f.mask[2] = 0x04; /* FAP 19 */
    tw_start_code(&w, 0x1BA);
    f.fq = 2;
    for (k = 0; k < 4; k++)
        f.tflags[k] = 1;
    f.tv[0][2] = 3;  /* FAP 3 intra max 90 levels */
    f.tv[1][2] = 2;  /* intra min -60 */
    f.tv[2][2] = 1;  /* inter +-30 */
    f.tv[3][2] = 1;
    f.tv[0][18] = 3; /* FAP 19 likewise */
    f.tv[1][18] = 2;
    f.tv[2][18] = 1;
    f.tv[3][18] = 1;
    f.level[2] = 88;
    f.level[18] = -60;
    tw_frame(&w, &st, &f, 1);
    f.fq = 7;
    memset(f.tflags, 0, sizeof f.tflags);
    f.level[2] = -59;
    f.level[18] = 90;
    tw_frame(&w, &st, &f, 1);
    memcpy(f.sub, sub_inter, sizeof f.sub);
    f.level[2] = 29; /* inter differences at the edge of the +-30 inter range */
    f.level[18] = -30;
    tw_frame(&w, &st, &f, 0);
    f.fq = 7;
    f.tflags[0] = 1; /* intra max only: FAP 3 code 31 -> 265 levels, FAP 19 code 0 -> 0 levels, */
    f.tv[0][2] = 31; /* while the intra min stays -60 levels from frame 1 */
    f.tv[0][18] = 0;
    f.level[2] = 89;
    f.level[18] = -60;
    memcpy(f.sub, sub_intra, sizeof f.sub);
    tw_frame(&w, &st, &f, 1);
    tw_start_code(&w, 0x1B1);
    make_keep(k319, keep);
    assert_int_equal(pepfap_fba_rx_init(&rx, &cr, keep, &rx_out), PEPFAP_OK);
    assert_int_equal(pepfap_fba_rx_feed(&rx, w.buf, tw_bytes(&w), &used), PEPFAP_OK);
    assert_int_equal(used, tw_bytes(&w));
    assert_int_equal(pepfap_fba_rx_finish(&rx), PEPFAP_OK);
    for (k = 0; k < 20; k++) {
        pepfap_err_t r = pepfap_fba_rx_poll(&rx, NULL);
        if (r == PEPFAP_END)
            break;
        assert_int_equal(r, PEPFAP_FRAME);
        assert_true(n < 4);
        assert_int_equal(rx_out.value[2], want3[n]);
        assert_int_equal(rx_out.value[18], want19[n]);
        n++;
    }
    assert_int_equal(n, 4);
    /* the same stream through the full decoder and the receiver: same frames */
    {
        uint8_t ke[PEPFAP_MASK_BYTES];
        make_keep(edges, ke);
        assert_int_equal(compare(w.buf, tw_bytes(&w), 1, 0, 64, ke, 1), 4);
        assert_int_equal(compare(w.buf, tw_bytes(&w), 0, 0, 64, keep, 1), 4);
    }
    tst_free(&st);
    tw_free(&w);
}

static void init_checks_its_arguments(void **state)
{
    pepfap_fba_dec_config_t cr = {buf_rx, sizeof buf_rx, 0, NULL, 0};
    uint8_t keep[PEPFAP_MASK_BYTES];
    unsigned n;
    (void)state;
    memset(keep, 0, sizeof keep);
    for (n = 3; n < 3 + PEPFAP_FBADEC_RX_KEEP_MAX; n++)
        keep[(n - 1) >> 3] |= (uint8_t)(1u << ((n - 1) & 7u));
    keep[0] |= 3; /* FAP 1 and 2 do not count */
    assert_int_equal(pepfap_fba_rx_init(&rx, &cr, keep, &rx_out), PEPFAP_OK);
    keep[(n - 1) >> 3] |= (uint8_t)(1u << ((n - 1) & 7u)); /* one too many */
    assert_int_equal(pepfap_fba_rx_init(&rx, &cr, keep, &rx_out), PEPFAP_ERR_ARG);
    assert_int_equal(pepfap_fba_rx_init(NULL, &cr, keep, &rx_out), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_fba_rx_init(&rx, &cr, NULL, &rx_out), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_fba_rx_init(&rx, &cr, keep, NULL), PEPFAP_ERR_NULL);
    cr.buf_size = PEPFAP_FBADEC_MIN_BUF - 1;
    memset(keep, 0, sizeof keep);
    assert_int_equal(pepfap_fba_rx_init(&rx, &cr, keep, &rx_out), PEPFAP_ERR_BUF_SMALL);
    assert_int_equal(pepfap_fba_rx_poll(NULL, NULL), PEPFAP_ERR_NULL);
    assert_null(pepfap_fba_rx_stats(NULL));
    /* the context stays far below the full decoder's (AVR figures: make size-fbadec) */
    assert_true(sizeof(pepfap_fba_rx_t) + sizeof(pepfap_fap_frame_t) < sizeof(pepfap_fba_dec_t));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(init_checks_its_arguments),
        cmocka_unit_test(ranges_keep_the_quant_they_came_with),
        cmocka_unit_test(same_frames_as_full_decoder_on_shared_data),
        cmocka_unit_test(same_results_on_damaged_streams),
    };
    return cmocka_run_group_tests(tests, load_files, free_files);
}
