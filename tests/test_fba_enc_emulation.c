/* SPDX-License-Identifier: Zlib */
/*
 * "A frame we write that we cannot read" (issue 10; on main 8870ed0 58 of these 3000 frames were
 * not read back; fixed by enc 3e916c7).
 *
 * The issue's frame: FAP 3 = 4320, FAP 4 = 1200, FAP 6 = 1200 (the tops of their default intra
 * ranges at fap_quant 2: 540 x 8, 300 x 4, 300 x 4) and eleven other FAPs flagged at 0,
 * intra-only, fap_quant 2. The top symbols are coded as runs of zero bits; next to the raw zeros
 * of sparse group masks and of the header they form a byte-aligned 00 00 01 (SPEC.md 7.1) and the
 * decoder finds no frame. An encoder must never emit a start-code emulation: every frame of this
 * family (any 0..20 other FAPs at 0, fap_quant 1..31 with the tops scaled, both profiles, start
 * codes on and off) must come back, each given value as the quantiser rule says (spec 8.3:
 * dequant(quant(x)) for an intra frame; the tops are multiples of the step, so exactly x), or,
 * in a frame the encoder reports as nudged (SPEC.md 7), within 2.5 steps.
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
#include "fba_foreign.h" /* fd_decode(), te_spec_* */
#include "pepfap.h"

static uint32_t rng = 7u;
static uint32_t rnd(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 17;
    rng ^= rng << 5;
    return rng;
}

static unsigned failures, frames_checked;

static void check_one(const pepfap_fap_frame_t *f, unsigned q, unsigned profile, unsigned flags, unsigned nframes)
{
    static uint16_t work[1 << 18];
    static uint8_t bytes[8 * PEPFAP_FBA_FRAME_BYTES_MAX];
    pepfap_fba_config_t cfg;
    pepfap_fba_enc_t enc;
    fd_result_t r;
    size_t len = 0, l, k;
    unsigned n, nudged = 0;
    pepfap_fba_config_default(&cfg);
    cfg.fap_quant = (uint8_t)q;
    cfg.profile = (uint8_t)profile;
    cfg.flags = (uint8_t)flags;
    assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, work, pepfap_fba_enc_work_words(&cfg, NULL)), PEPFAP_OK);
    for (k = 0; k < nframes; k++) {
        assert_true(pepfap_fba_enc_frame(&enc, f, bytes + len, sizeof bytes - len, &l) >= 0);
        len += l;
        nudged |= (enc.last_events & PEPFAP_FBA_EV_NUDGED) != 0;
    }
    assert_true(pepfap_fba_enc_end(&enc, bytes + len, sizeof bytes - len, &l) >= 0);
    len += l;
    fd_decode(bytes, len, (uint8_t)(flags & PEPFAP_FBA_INTEGRITY), 0, &r);
    if (r.nerrors || (r.count != nframes && r.count != nframes + 1)) {
        if (failures < 10) {
            fprintf(stderr, "q %u profile %u flags %u: %zu of %u frames decoded, %zu errors (first %d); given:", q,
                    profile, flags, r.count, nframes, r.nerrors, r.nerrors ? r.errors[0] : 0);
            for (n = 3; n <= 68; n++)
                if (pepfap_fap_is_set(f, n))
                    fprintf(stderr, " F%u=%d", n, f->value[n - 1]);
            fprintf(stderr, "\n");
        }
        failures++;
    } else {
        for (k = 0; k < nframes; k++)
            for (n = 3; n <= 68; n++) {
                int32_t step = (int32_t)te_spec_qp[n] * (int32_t)q, e;
                if (!pepfap_fap_is_set(f, n))
                    continue;
                e = r.frames[k].value[n - 1] - f->value[n - 1];
                if (e < 0)
                    e = -e;
                if (nudged ? 2 * e > 5 * (step ? step : 1) : e != 0) {
                    if (failures < 10)
                        fprintf(stderr, "q %u: frame %zu F%u = %d, given %d\n", q, k, n, r.frames[k].value[n - 1],
                                f->value[n - 1]);
                    failures++;
                }
            }
        frames_checked += nframes;
    }
    fd_free(&r);
}

static void issue_frame_family(void **state)
{
    unsigned t;
    (void)state;
    for (t = 0; t < 3000; t++) {
        pepfap_fap_frame_t f;
        unsigned q = t < 1000 ? 2u : 1u + t % 31u, s = q, k = 0, nz = t % 21u, n;
        unsigned profile = t % 3 == 2 ? PEPFAP_FBA_INTER : PEPFAP_FBA_INTRA_ONLY;
        unsigned flags = t % 2 ? PEPFAP_FBA_START_CODES : 0u;
        pepfap_fap_clear(&f);
        /* the tops of the default intra ranges: (R60 / s) levels x QP x s */
        pepfap_fap_set(&f, 3, (int32_t)(te_spec_intra[3] / s * te_spec_qp[3] * q));
        pepfap_fap_set(&f, 4, (int32_t)(te_spec_intra[4] / s * te_spec_qp[4] * q));
        pepfap_fap_set(&f, 6, (int32_t)(te_spec_intra[6] / s * te_spec_qp[6] * q));
        if (q == 2) {
            assert_int_equal(f.value[2], 4320);
            assert_int_equal(f.value[3], 1200);
            assert_int_equal(f.value[5], 1200);
        }
        while (k < nz) {
            n = 5 + rnd() % 64;
            if (n > 68 || pepfap_fap_is_set(&f, n))
                continue;
            pepfap_fap_set(&f, n, 0);
            k++;
        }
        check_one(&f, q, profile, flags, profile == PEPFAP_FBA_INTER ? 3 : 1);
    }
    if (failures)
        fail_msg("%u frames of the issue's family were not read back (%u checked)", failures, frames_checked);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(issue_frame_family),
    };
    (void)fe_encode;
    (void)fd_expect_exact;
    (void)tw_init;
    (void)tw_free;
    (void)tw_bytes;
    return cmocka_run_group_tests(tests, NULL, NULL);
}
