/* SPDX-License-Identifier: Zlib */
/* The decoder's per-FAP fast paths (src/fba_dec.c, issue 11) against the plain formulas they
 * replace, for every argument they can take: range levels by a reciprocal instead of a division,
 * and the intra legality test by a 16-bit product instead of dequantising. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "../src/fba_dec_internal.h"

/* v * 60 / max(q, 1), written out (spec 5.5) */
static int16_t plain_levels(unsigned v, unsigned q)
{
    return (int16_t)((v * 60u) / (q == 0u ? 1u : q));
}

static void range_levels_by_reciprocal_equal_the_division(void **state)
{
    unsigned v, q;
    (void)state;
    for (q = 0; q < 32u; q++)
        for (v = 0; v < 32u; v++) {
            assert_int_equal(fba_dec_levels(v, fba_dec_range_recip(q)), plain_levels(v, q));
            assert_int_equal(fba_dec_levels(v, fba_dec_range_recip(q)), fba_range_levels(v, q));
        }
}

/* |level x QP x fap_quant| (dequant) against 1860 x QP, written out with 64-bit products */
static int plain_legal(unsigned idx, int32_t q, unsigned fq)
{
    int64_t qp = (int64_t)fba_step_ll(idx, 1u), step = qp * (int64_t)fq;
    int64_t v = step <= 1 ? (int64_t)q : (int64_t)q * step, lim = 1860 * qp;
    return v <= lim && v >= -lim;
}

static void intra_legality_equals_the_dequantised_test(void **state)
{
    unsigned idx, fq;
    int32_t q;
    unsigned illegal = 0, checked = 0;
    (void)state;
    for (idx = 2; idx < 68u; idx++)
        for (fq = 0; fq < 32u; fq++)
            for (q = -2000; q <= 2000; q++) { /* the range's levels (|q| <= 1860) and beyond */
                int fast = fba_dec_intra_legal(idx, q, fq);
                assert_int_equal(fast, plain_legal(idx, q, fq));
                illegal += !fast;
                checked++;
            }
    assert_true(checked > 8000000u);
    assert_true(illegal > 100000u); /* both outcomes occur */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(range_levels_by_reciprocal_equal_the_division),
        cmocka_unit_test(intra_legality_equals_the_dequantised_test),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
