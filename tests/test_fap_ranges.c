/* SPDX-License-Identifier: Zlib */
/* Firmware ranges (SPEC.md "Firmware ranges"): the intra range codes of
 * pepfap_fba_pep_ranges(), derived by tables/gen_tables.c from tables/, hold every value
 * pep_to_fap() can produce, and are the smallest codes that do (both ends are reached).
 * Inputs: every PEP corner in {-1, 0, +1}^12 with symmetry + coupling (531441 frames), every
 * {-1, +1} corner of the 18 PEP instances without symmetry (262144), and 200000 random frames
 * with every option combination. Quantiser and range sizes are re-implemented here from the spec
 * (mpeg4-fap-coding.md 8.3, 5.5), not taken from the library. A value fits when the range holds
 * the value itself (levels x step >= |value|), as the encoder requires (SPEC.md 4), not only its
 * rounded level. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>

#include "pepfap.h"

static int32_t seen_min[PEPFAP_NUM_FAPS], seen_max[PEPFAP_NUM_FAPS];
static uint8_t seen_set[PEPFAP_MASK_BYTES];
static unsigned long frames_seen;

static void observe(const pepfap_pep_frame_t *pep, unsigned options)
{
    pepfap_fap_frame_t f;
    unsigned n;
    assert_true(pep_to_fap(pep, options, &f) >= 0);
    for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
        if (!pepfap_fap_is_set(&f, n))
            continue;
        seen_set[(n - 1) >> 3] |= (uint8_t)(1u << ((n - 1) & 7));
        if (f.value[n - 1] < seen_min[n - 1])
            seen_min[n - 1] = f.value[n - 1];
        if (f.value[n - 1] > seen_max[n - 1])
            seen_max[n - 1] = f.value[n - 1];
    }
    frames_seen++;
}

static uint32_t rng = 12345u;
static uint32_t next_rand(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 17;
    rng ^= rng << 5;
    return rng;
}

static pepfap_q14_t rand_pep(void)
{
    uint32_t r = next_rand();
    switch (r & 7u) { /* the ends and 0 often, anything in [-1, 1] otherwise */
    case 0: return PEPFAP_Q14_ONE;
    case 1: return (pepfap_q14_t)-PEPFAP_Q14_ONE;
    case 2: return 0;
    default: return (pepfap_q14_t)((int32_t)((r >> 3) % 32769u) - 16384);
    }
}

static int setup(void **state)
{
    static const pepfap_q14_t v3[3] = {-16384, 0, 16384};
    pepfap_pep_frame_t pep;
    unsigned long c, k;
    unsigned i;
    (void)state;
    for (i = 0; i < PEPFAP_NUM_FAPS; i++) {
        seen_min[i] = INT32_MAX;
        seen_max[i] = INT32_MIN;
    }
    memset(&pep, 0, sizeof pep);
    for (c = 0; c < 531441ul; c++) { /* 3^12 */
        for (k = c, i = 0; i < PEPFAP_NUM_PEPS; i++, k /= 3)
            pep.value[i] = v3[k % 3];
        observe(&pep, PEPFAP_DEFAULT_OPTIONS);
    }
    for (c = 0; c < (1ul << 18); c++) {
        for (i = 0; i < PEPFAP_NUM_PEPS; i++)
            pep.value[i] = (c >> i) & 1u ? 16384 : -16384;
        for (i = 0; i < PEPFAP_NUM_SIDED_PEPS; i++)
            pep.right[i] = (c >> (PEPFAP_NUM_PEPS + i)) & 1u ? 16384 : -16384;
        observe(&pep, PEPFAP_COUPLING);
    }
    for (c = 0; c < 200000ul; c++) {
        for (i = 0; i < PEPFAP_NUM_PEPS; i++)
            pep.value[i] = rand_pep();
        for (i = 0; i < PEPFAP_NUM_SIDED_PEPS; i++)
            pep.right[i] = rand_pep();
        observe(&pep, (unsigned)(c & 3u));
    }
    return 0;
}

/* spec 8.3 */
static int32_t quant(int32_t x, int32_t step)
{
    int32_t m = x < 0 ? -x : x, h = step / 2, level;
    if (step == 0)
        return x;
    level = m <= h ? 0 : (m + h) / step;
    return x < 0 ? -level : level;
}

static int32_t ceil_div(int32_t x, int32_t step) /* x >= 0 */
{
    return (x + step - 1) / step;
}

/* spec 5.5: a code v gives v * 60 / s levels, s = fap_quant or 1 */
static int32_t levels(unsigned v, unsigned q)
{
    return (int32_t)(v * 60u) / (int32_t)(q ? q : 1u);
}

static void fitted_codes_hold_every_output_and_are_the_smallest(void **state)
{
    pepfap_fba_ranges_t r;
    unsigned q, n;
    (void)state;
    assert_int_equal(frames_seen, 531441ul + 262144ul + 200000ul);
    for (q = 1; q <= 31; q++) {
        assert_int_equal(pepfap_fba_pep_ranges(q, 0, &r), PEPFAP_OK);
        for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
            pepfap_fap_info_t info;
            int32_t step, hi, lo;
            unsigned i = n - 1;
            assert_int_equal(pepfap_fap_info(n, &info), PEPFAP_OK);
            step = (int32_t)info.qp * (int32_t)q;
            assert_int_equal(r.inter_max[i], 1);
            assert_int_equal(r.inter_min[i], 1);
            if (!(seen_set[i >> 3] & (1u << (i & 7)))) { /* pep_to_fap() never sets it */
                assert_int_equal(r.intra_max[i], 0);
                assert_int_equal(r.intra_min[i], 0);
                continue;
            }
            /* the encoder keeps a value only up to levels x step: the whole value must fit */
            hi = ceil_div(seen_max[i], step);
            lo = -ceil_div(-seen_min[i], step);
            assert_true(quant(seen_max[i], step) <= hi);
            if (hi > levels(r.intra_max[i], q) || -lo > levels(r.intra_min[i], q))
                fail_msg("q %u FAP %u: output levels %d..%d outside codes -%u..%u", q, n, lo, hi,
                         r.intra_min[i], r.intra_max[i]);
            if ((r.intra_max[i] > 0 && hi <= levels(r.intra_max[i] - 1u, q)) ||
                (r.intra_min[i] > 0 && -lo <= levels(r.intra_min[i] - 1u, q)))
                fail_msg("q %u FAP %u: codes -%u..%u are wider than the outputs %d..%d need", q, n,
                         r.intra_min[i], r.intra_max[i], lo, hi);
            /* FAP 4 never 0 / 0: [DEC] would take that as "no table yet" (spec 5.5) */
            if (n == 4)
                assert_true(r.intra_max[i] > 0 && r.intra_min[i] > 0);
            /* never wider than the decoder's default (spec section 2) */
            assert_true(levels(r.intra_max[i], q) <= levels((info.intra_range + 59u) / 60u, q));
        }
    }
}

/* A few ends by hand, from tables/pep_keys.csv and pep_alphas.csv. */
static void hand_checked_extremes(void **state)
{
    pepfap_fba_ranges_t r;
    (void)state;
    assert_int_equal(seen_max[2], 450);     /* F3 = 4.1 t_plus */
    assert_int_equal(seen_min[2], 0);       /* unidirectional */
    assert_int_equal(seen_max[22], 60000);  /* F23 = 2.2 t_plus */
    assert_int_equal(seen_min[18], -450);   /* F19 = 2.1 t_plus (eyes wide) */
    assert_int_equal(seen_max[18], 1050);   /* F19 = 2.1 t_minus (closed) */
    /* F33 = 1.1 key (-220..270) + 1.3's -0.9008 |F31| (F31 up to 240): -220 - 216 = -436 */
    assert_int_equal(seen_min[32], -436);
    assert_int_equal(seen_max[32], 270);
    assert_int_equal(pepfap_fba_pep_ranges(1, 0, &r), PEPFAP_OK);
    assert_int_equal(r.intra_max[2], 2);    /* 450 / QP 4 = 113 levels -> code 2 (120) */
    assert_int_equal(r.intra_min[2], 0);
    assert_int_equal(r.intra_max[22], 8);   /* (60000 + 64) / 128 = 469 -> code 8 (480) */
    assert_int_equal(r.intra_min[32], 4);   /* 436 / QP 2 = 218 -> code 4 (240) */
    assert_int_equal(r.intra_max[32], 3);   /* 135 -> code 3 (180) */
}

static void arguments(void **state)
{
    pepfap_fba_ranges_t r;
    (void)state;
    assert_int_equal(pepfap_fba_pep_ranges(32, 0, &r), PEPFAP_ERR_ARG);
    assert_int_equal(pepfap_fba_pep_ranges(1, 32, &r), PEPFAP_ERR_ARG);
    assert_int_equal(pepfap_fba_pep_ranges(1, 0, NULL), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_fba_pep_ranges(8, 3, &r), PEPFAP_OK);
    assert_int_equal(r.inter_max[40], 3);
    /* fap_quant 0 (step 0, levels are FAP units): 60000 needs code 1000; the eyeballs get 31 */
    assert_int_equal(pepfap_fba_pep_ranges(0, 0, &r), PEPFAP_CLAMPED);
    assert_int_equal(r.intra_max[22], 31);
    assert_int_equal(r.intra_max[2], 8);    /* 450 -> ceil(450 / 60) */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(fitted_codes_hold_every_output_and_are_the_smallest),
        cmocka_unit_test(hand_checked_extremes),
        cmocka_unit_test(arguments),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
