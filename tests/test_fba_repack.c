/* SPDX-License-Identifier: Zlib */
/*
 * The encoder's repack (issue 11, src/fba_enc.c repack_frame()): when an intra frame writes a
 * start-code emulation (SPEC.md 7.1) the encoder tries a group mask in its other legal form. With
 * an output buffer of PEPFAP_FBA_FRAME_BYTES_MAX or more it no longer codes the frame again for
 * that, it moves the coded segments behind the new preamble in the buffer; with a smaller buffer
 * it still counts each variant by coding it (the old way) and then writes the chosen one once.
 * Both must give the same bytes, frame by frame and over whole streams (the carried partial byte,
 * the look-ahead window), and the stream must decode (the independent decoder of fba_foreign.h)
 * to the values given.
 *
 * The frames: the ramp of bench/seq_slowfap.c (its frame 19 of each ramp is the bench's slowest,
 * an emulation in the low-level segment), the family of issue 10 (test_fba_enc_emulation.c:
 * range tops coded as zero runs next to sparse group masks, many emulations) and random values
 * near the range limits.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fba_foreign.h" /* fd_decode(), te_spec_* */
#include "pepfap.h"

static uint32_t rng = 11u;
static uint32_t rnd(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 17;
    rng ^= rng << 5;
    return rng;
}

#define STREAM_BYTES (64u * PEPFAP_FBA_FRAME_BYTES_MAX)
static uint8_t direct_bytes[STREAM_BYTES], counted_bytes[STREAM_BYTES];
static pepfap_fap_frame_t frames[64];
static unsigned mismatches, decode_failures, streams;

/* Encodes frames[0..n-1] twice: into a buffer that holds any frame (the repack) and through a
 * buffer one byte too small for that (counting passes first); compares, then decodes. */
static void check_stream(unsigned n, unsigned q, unsigned flags)
{
    pepfap_fba_config_t cfg;
    pepfap_fba_enc_t a, b;
    size_t la = 0, lb = 0, l1, l2;
    unsigned k, v;
    fd_result_t r;
    pepfap_fba_config_default(&cfg);
    cfg.profile = PEPFAP_FBA_INTRA_ONLY;
    cfg.fap_quant = (uint8_t)q;
    cfg.flags = (uint8_t)flags;
    assert_int_equal(pepfap_fba_enc_init(&a, &cfg, NULL, 0), PEPFAP_OK);
    assert_int_equal(pepfap_fba_enc_init(&b, &cfg, NULL, 0), PEPFAP_OK);
    streams++;
    for (k = 0; k < n; k++) {
        assert_true(pepfap_fba_enc_frame(&a, &frames[k], direct_bytes + la, PEPFAP_FBA_FRAME_BYTES_MAX, &l1) >= 0);
        assert_true(pepfap_fba_enc_frame(&b, &frames[k], counted_bytes + lb, PEPFAP_FBA_FRAME_BYTES_MAX - 1u, &l2) >=
                    0);
        if (l1 != l2 || memcmp(direct_bytes + la, counted_bytes + lb, l1) != 0 || a.last_bits != b.last_bits ||
            a.last_events != b.last_events || a.acc != b.acc || a.nacc != b.nacc || a.watch != b.watch) {
            if (mismatches < 5)
                fprintf(stderr, "q %u flags %u frame %u: %zu / %zu bytes, %u / %u bits differ\n", q, flags, k, l1, l2,
                        a.last_bits, b.last_bits);
            mismatches++;
            return;
        }
        la += l1;
        lb += l2;
    }
    assert_true(pepfap_fba_enc_end(&a, direct_bytes + la, STREAM_BYTES - la, &l1) >= 0);
    la += l1;
    fd_decode(direct_bytes, la, (uint8_t)(flags & PEPFAP_FBA_INTEGRITY), 0, &r);
    if (r.nerrors || r.count < n) {
        decode_failures++;
    } else {
        for (k = 0; k < n; k++)
            for (v = 3; v <= 68; v++) {
                int32_t step = (int32_t)te_spec_qp[v] * (int32_t)q, e;
                if (!pepfap_fap_is_set(&frames[k], v))
                    continue;
                e = r.frames[k].value[v - 1] - frames[k].value[v - 1];
                e = e < 0 ? -e : e;
                /* intra: within half a step (a nudged frame: 2.5 steps, SPEC.md 7) */
                if (2 * e > 5 * (step ? step : 1)) {
                    decode_failures++;
                    k = n;
                    break;
                }
            }
    }
    fd_free(&r);
}

/* The value range [lo, hi] the encoder codes for FAP v at fap_quant q: the default intra range,
 * (R60 / s) levels of QP * q (as test_fba_enc_emulation.c). */
static void range_of(unsigned v, unsigned q, int32_t *lo, int32_t *hi)
{
    unsigned s = q ? q : 1u;
    *hi = (int32_t)(te_spec_intra[v] / s * te_spec_qp[v] * (q ? q : 1u));
    *lo = -*hi;
}

static void slowfap_ramp(void **state)
{
    pepfap_pep_frame_t zero;
    unsigned j, v, flags;
    (void)state;
    memset(&zero, 0, sizeof zero);
    for (j = 0; j < 25u; j++) {
        /* bench/seq_slowfap.c, block 1: the FAPs pep_to_fap() sets, from the lower limit up by
         * 60 quantised levels a frame */
        assert_true(pep_to_fap(&zero, PEPFAP_DEFAULT_OPTIONS, &frames[j]) >= 0);
        for (v = 3; v <= PEPFAP_NUM_FAPS; v++) {
            int32_t lo, hi, x;
            pepfap_fap_info_t info;
            if (!pepfap_fap_is_set(&frames[j], v) || pepfap_fap_limits(v, &lo, &hi) != PEPFAP_OK ||
                pepfap_fap_info(v, &info) != PEPFAP_OK)
                continue;
            x = lo + (int32_t)j * 60 * (int32_t)info.qp;
            frames[j].value[v - 1] = x > hi ? hi : x;
        }
    }
    for (flags = 0; flags <= PEPFAP_FBA_START_CODES; flags++)
        check_stream(25, 1, flags);
    check_stream(25, 1, PEPFAP_FBA_START_CODES | PEPFAP_FBA_INTEGRITY);
    if (mismatches || decode_failures)
        fail_msg("%u streams differ, %u do not decode (of %u)", mismatches, decode_failures, streams);
}

static void issue10_family_and_limits(void **state)
{
    unsigned t, k, v;
    (void)state;
    for (t = 0; t < 400u; t++) {
        unsigned q = 1u + t % 4u, flags = t % 3u == 0u ? 0u : PEPFAP_FBA_START_CODES;
        for (k = 0; k < 8u; k++) {
            pepfap_fap_frame_t *f = &frames[k];
            unsigned nz = rnd() % 21u, n;
            int32_t lo, hi;
            pepfap_fap_clear(f);
            if (t % 2u == 0u) { /* issue 10: the tops of FAP 3, 4, 6 and FAPs at 0 */
                for (v = 3; v <= 6; v += v == 4 ? 2 : 1) {
                    range_of(v, q, &lo, &hi);
                    pepfap_fap_set(f, v, hi);
                }
                for (n = 0; n < nz; n++)
                    pepfap_fap_set(f, 5u + rnd() % 64u, 0);
            } else { /* random FAPs at or near a limit of their range */
                for (n = 0; n < 10u + nz; n++) {
                    v = 3u + rnd() % 66u;
                    range_of(v, q, &lo, &hi);
                    pepfap_fap_set(f, v, (rnd() & 1u ? hi : lo) + (int32_t)(rnd() % 3u) - 1);
                }
            }
        }
        check_stream(8, q, flags);
    }
    if (mismatches || decode_failures)
        fail_msg("%u streams differ, %u do not decode (of %u)", mismatches, decode_failures, streams);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(slowfap_ramp),
        cmocka_unit_test(issue10_family_and_limits),
    };
    (void)fe_encode; /* the rest of fba_foreign.h / fba_testenc.h */
    (void)fd_expect_exact;
    (void)tw_init;
    (void)tw_free;
    (void)tw_bytes;
    return cmocka_run_group_tests(tests, NULL, NULL);
}
