/* SPDX-License-Identifier: Zlib */
/* Start-code emulation (issue 10, SPEC.md 7.1): raw header zeros followed by a segment's leading
 * coded zeros can form a byte-aligned 00 00 01 inside a frame, which a decoder takes for a start
 * code (`pepfap decode` then finds no frame). The encoder must never write one: these tests scan
 * the bytes for every 00 00 01 and accept only the real start codes. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>

#include "fbaio.h"
#include "pepfap.h"
#include "../src/fba_internal.h"

static uint16_t work[120000];
static uint8_t stream[1u << 16];

/* Byte-aligned 00 00 01 prefixes in data[0..n-1] (counted independently of the encoder). */
static unsigned prefixes(const uint8_t *data, size_t n)
{
    unsigned c = 0;
    size_t i;
    for (i = 0; i + 2 < n; i++)
        if (data[i] == 0 && data[i + 1] == 0 && data[i + 2] == 1)
            c++;
    return c;
}

static void decode_all(const uint8_t *data, size_t len, unsigned *frames, unsigned *errors,
                       pepfap_fap_frame_t *last)
{
    static fbaio_t io; /* the host library's decoder loop (host/fbaio.h) */
    pepfap_fap_frame_t f;
    pepfap_err_t r;
    *frames = *errors = 0;
    assert_int_equal(fbaio_init(&io, 0, 4096), 0);
    fbaio_push(&io, data, len);
    fbaio_finish(&io);
    while ((r = fbaio_next(&io, &f, NULL)) != PEPFAP_NEED_INPUT) {
        if (r == PEPFAP_FRAME) {
            ++*frames;
            if (last)
                *last = f;
        } else if (r < 0) {
            ++*errors;
        }
    }
    fbaio_free(&io);
}

/* The detector in the bit writer: 01 after two zero bytes, aligned, and nothing else. */
static void bit_writer_flags_aligned_prefixes_only(void **state)
{
    fba_bitw_t w;
    (void)state;
    fba_bitw_init(&w, NULL, 0, 0, 0, 0);
    fba_bitw_raw_bits(&w, 0x000002u, 24);
    fba_bitw_raw_bits(&w, 0x0001u, 16); /* 02 00 01: one zero byte only */
    assert_int_equal(w.emul, 0);
    fba_bitw_raw(&w, 0u);
    fba_bitw_raw_bits(&w, 0x000001u, 24); /* 0 00000000 00000000 00000001: not aligned */
    assert_int_equal(w.emul, 0);
    fba_bitw_raw_bits(&w, 0x7Fu, 7);     /* to the boundary */
    fba_bitw_raw_bits(&w, 0x00000001u, 32); /* 00 00 00 01: aligned */
    assert_int_equal(w.emul, 1);
}

/* The issue's reproduction: one clean frame, FAP 3 = 4320, FAP 4 = 1200, FAP 6 = 1200 and eleven
 * other FAPs flagged at 0, INTRA_ONLY, fap_quant 2. Before the fix its bytes held a third 00 00 01
 * (raw header zeros + 22 leading coded zeros) and the decoder found no frame. */
static void issue_frame_has_no_emulation_and_decodes(void **state)
{
    static const unsigned zeros[11] = {59, 37, 40, 10, 49, 64, 55, 12, 9, 57, 16};
    unsigned sc, k, frames, errors;
    (void)state;
    for (sc = 0; sc < 2; sc++) {
        pepfap_fba_config_t cfg;
        pepfap_fba_enc_t enc;
        pepfap_fap_frame_t f, got;
        size_t len, len2;
        pepfap_fba_config_default(&cfg);
        cfg.profile = PEPFAP_FBA_INTRA_ONLY;
        cfg.fap_quant = 2;
        cfg.flags = sc ? PEPFAP_FBA_START_CODES : 0u;
        assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, NULL, 0), PEPFAP_OK);
        pepfap_fap_clear(&f);
        pepfap_fap_set(&f, 3, 4320);
        pepfap_fap_set(&f, 4, 1200);
        pepfap_fap_set(&f, 6, 1200);
        for (k = 0; k < 11; k++)
            pepfap_fap_set(&f, zeros[k], 0);
        assert_int_equal(pepfap_fba_enc_frame(&enc, &f, stream, sizeof stream, &len), PEPFAP_OK);
        /* fixed without touching a value: a group mask in its other legal form (SPEC.md 7.1) */
        assert_false(enc.last_events & PEPFAP_FBA_EV_NUDGED);
        assert_int_equal(pepfap_fba_enc_end(&enc, stream + len, sizeof stream - len, &len2), PEPFAP_OK);
        /* object start code, [plane start code], end code: nothing else */
        assert_int_equal(prefixes(stream, len + len2), 2u + sc);
        decode_all(stream, len + len2, &frames, &errors, &got);
        assert_int_equal(errors, 0);
        assert_int_equal(frames, 1);
        for (k = 3; k <= 68; k++) {
            pepfap_fap_info_t info;
            int32_t step, e;
            if (!pepfap_fap_is_set(&f, k))
                continue; /* F7: filled from F6 by the decoder's left/right interpolation */
            assert_int_equal(pepfap_fap_info(k, &info), PEPFAP_OK);
            step = (int32_t)info.qp * 2;
            e = got.value[k - 1] - f.value[k - 1];
            if (e < 0)
                e = -e;
            assert_true(2 * e <= step); /* as any frame: within half a step */
        }
    }
}

static uint32_t rnd(uint32_t *s)
{
    *s = *s * 1103515245u + 12345u;
    return *s >> 8;
}

/* rt's frame (tests/rt_random stream 616): INTER, fap_quant 8, range tables, FAP 2 and six FAPs,
 * coded intra at a byte boundary. Every first-symbol nudge left an emulation, so the encoder gave
 * up (PEPFAP_ERR_VALUE); a group mask in its other legal form moves every later bit instead. */
static void rts_frame_is_coded_without_a_nudge(void **state)
{
    static const unsigned faps[6] = {3, 6, 7, 19, 39, 64};
    static const uint8_t im[6] = {0, 25, 4, 1, 0, 4}, imin[6] = {0, 0, 5, 2, 3, 4};
    static const uint8_t pm[6] = {2, 2, 2, 3, 2, 3}, pmin[6] = {2, 2, 3, 3, 1, 1};
    static const int32_t v[6] = {0, 2992, 480, 56, 0, -240};
    static pepfap_fba_ranges_t r;
    pepfap_fba_config_t cfg;
    pepfap_fba_enc_t enc;
    pepfap_fap_frame_t f, got;
    size_t len, len2;
    unsigned k, frames, errors;
    (void)state;
    memset(&r, 0, sizeof r);
    for (k = 0; k < 6; k++) {
        r.intra_max[faps[k] - 1] = im[k];
        r.intra_min[faps[k] - 1] = imin[k];
        r.inter_max[faps[k] - 1] = pm[k];
        r.inter_min[faps[k] - 1] = pmin[k];
    }
    pepfap_fba_config_default(&cfg);
    cfg.fap_quant = 8;
    cfg.flags = 0;
    cfg.intra_period = 0;
    cfg.ranges = &r;
    assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, work, sizeof work / sizeof work[0]), PEPFAP_OK);
    pepfap_fap_clear(&f);
    for (k = 0; k < 6; k++)
        pepfap_fap_set(&f, faps[k], v[k]);
    f.mask[0] |= 0x02; /* FAP 2 */
    f.expression.select1 = 3;
    f.expression.intensity1 = 25;
    f.expression.select2 = 4;
    f.expression.intensity2 = 8;
    /* the object start code first (4 bytes): the frame starts byte-aligned, as in rt's stream */
    assert_int_equal(pepfap_fba_enc_frame(&enc, &f, stream, sizeof stream, &len), PEPFAP_OK);
    assert_false(enc.last_events & PEPFAP_FBA_EV_NUDGED);
    assert_int_equal(pepfap_fba_enc_end(&enc, stream + len, sizeof stream - len, &len2), PEPFAP_OK);
    assert_int_equal(prefixes(stream, len + len2), 2);
    decode_all(stream, len + len2, &frames, &errors, &got);
    assert_int_equal(errors, 0);
    assert_int_equal(frames, 1);
    assert_int_equal(got.value[5], 2992); /* 2992 = 187 x 16 (QP 2 x 8): exact */
    assert_int_equal(got.expression.select1, 3);
    assert_int_equal(got.expression.select2, 4);
}

/* Random frames of the same kind (values at the range extremes next to zeros, which make the
 * long zero runs), every profile, fap_quant 0..31, start codes on and off, built-in or random
 * range tables (codes 0..3, some left out): the encoder never gives up, the only 00 00 01 in the
 * bytes are the real start codes, and every frame decodes. */
static void random_frames_never_emulate(void **state)
{
    static pepfap_fba_ranges_t ranges;
    uint32_t seed = 7;
    unsigned run, k, n, nudged = 0, forced = 0;
    (void)state;
    for (run = 0; run < 1200; run++) {
        pepfap_fba_config_t cfg;
        pepfap_fba_enc_t enc;
        pepfap_fap_frame_t f;
        size_t pos = 0, len;
        unsigned legit = 2, frames, errors, nframes = 1 + run % 8;
        pepfap_fba_config_default(&cfg);
        cfg.profile = (uint8_t)(run & 1u ? PEPFAP_FBA_INTER : PEPFAP_FBA_INTRA_ONLY);
        cfg.fap_quant = (uint8_t)(rnd(&seed) % 32u);
        cfg.flags = (run & 2u) ? PEPFAP_FBA_START_CODES : 0u;
        if (run & 4u) { /* range tables, codes 0..3: their zeros make raw runs too */
            for (k = 0; k < PEPFAP_NUM_FAPS; k++) {
                ranges.intra_max[k] = (uint8_t)(rnd(&seed) % 4u);
                ranges.intra_min[k] = (uint8_t)(rnd(&seed) % 4u);
                ranges.inter_max[k] = (uint8_t)(rnd(&seed) % 4u);
                ranges.inter_min[k] = (uint8_t)(rnd(&seed) % 4u);
            }
            cfg.ranges = &ranges;
            cfg.keep_tables = (uint8_t)(rnd(&seed) % 16u);
        }
        assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, work, sizeof work / sizeof work[0]), PEPFAP_OK);
        pepfap_fap_clear(&f);
        for (k = 0; k < 3 + rnd(&seed) % 12u; k++) /* the same mask for the whole run */
            pepfap_fap_set(&f, 3 + rnd(&seed) % 66u, 0);
        for (n = 0; n < nframes; n++) {
            for (k = 3; k <= 68; k++) {
                pepfap_fap_info_t info;
                uint32_t r = rnd(&seed) % 8u;
                int32_t lim;
                if (!pepfap_fap_is_set(&f, k))
                    continue;
                assert_int_equal(pepfap_fap_info(k, &info), PEPFAP_OK);
                lim = (int32_t)info.intra_range;
                f.value[k - 1] = r < 3 ? 0 : r < 5 ? lim : r < 6 ? -lim : (int32_t)(rnd(&seed) % 64u);
            }
            if (pepfap_fba_enc_frame(&enc, &f, stream + pos, sizeof stream - pos, &len) < 0) {
                print_message("run %u frame %u: the encoder gave up\n", run, n);
                fail();
            }
            pos += len;
            legit += (enc.last_events & PEPFAP_FBA_EV_START_CODE) != 0;
            nudged += (enc.last_events & PEPFAP_FBA_EV_NUDGED) != 0;
            forced += (enc.last_events & PEPFAP_FBA_EV_FORCED_INTRA) != 0;
        }
        assert_int_equal(pepfap_fba_enc_end(&enc, stream + pos, sizeof stream - pos, &len), PEPFAP_OK);
        pos += len;
        assert_int_equal(prefixes(stream, pos), legit);
        if (!cfg.keep_tables) { /* kept tables: the decoder holds other codes, values differ */
            decode_all(stream, pos, &frames, &errors, NULL);
            assert_int_equal(errors, 0);
            assert_true(frames >= nframes);
        }
    }
    print_message("%u frames nudged, %u forced intra\n", nudged, forced);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(bit_writer_flags_aligned_prefixes_only),
        cmocka_unit_test(issue_frame_has_no_emulation_and_decodes),
        cmocka_unit_test(rts_frame_is_coded_without_a_nudge),
        cmocka_unit_test(random_frames_never_emulate),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
