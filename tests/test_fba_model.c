/* SPDX-License-Identifier: Zlib */
/* The shared FBA codec core (src/fba_model.c): frequency models of spec 7 (read through
 * fba_model_cumul(): the memory holds a Fenwick tree, not the table), quantiser of spec 8,
 * ranges of spec 5.5/5.6, group masks of spec 4, the CRC of SPEC.md. Expected values are the
 * spec's own examples or hand computations written next to them. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "../src/fba_internal.h"

static void uniform_model_is_closed_form(void **state)
{
    fba_model_t m;
    uint16_t k;
    (void)state;
    fba_model_uniform(&m, 2161); /* open_jaw intra at fap_quant 1 (spec 7) */
    assert_int_equal(fba_model_total(&m), 2161);
    for (k = 0; k <= 2161; k++)
        assert_int_equal(fba_model_cumul(&m, k), 2161 - k);
    assert_int_equal(fba_model_cumul(&m, 2161), 0); /* cumul[n] = 0 */
    /* Symbol s owns [n-s-1, n-s): cum 0 is the last symbol, cum n-1 the first. */
    assert_int_equal(fba_model_find(&m, 0), 2160);
    assert_int_equal(fba_model_find(&m, 2160), 0);
    assert_int_equal(fba_model_find(&m, 1000), 1160);
    fba_model_update(&m, 5); /* no storage: no effect */
    assert_int_equal(fba_model_total(&m), 2161);
}

static void bound_model_starts_uniform(void **state)
{
    uint16_t mem[8];
    fba_model_t m;
    uint16_t k;
    (void)state;
    fba_model_bind(&m, mem, 7);
    for (k = 0; k < 7; k++)
        assert_int_equal(fba_model_cumul(&m, k), 7 - k);
    assert_int_equal(fba_model_cumul(&m, 7), 0);
    assert_int_equal(fba_model_cumul(&m, 8), 0);
}

static void update_adds_one_to_cumul_0_to_s(void **state)
{
    uint16_t mem[5];
    fba_model_t m;
    (void)state;
    fba_model_bind(&m, mem, 5); /* freq 1 1 1 1 1, cumul 5 4 3 2 1 */
    fba_model_update(&m, 2);    /* freq 1 1 2 1 1 -> cumul 6 5 4 2 1 */
    assert_int_equal(fba_model_cumul(&m, 0), 6);
    assert_int_equal(fba_model_cumul(&m, 1), 5);
    assert_int_equal(fba_model_cumul(&m, 2), 4);
    assert_int_equal(fba_model_cumul(&m, 3), 2);
    assert_int_equal(fba_model_cumul(&m, 4), 1);
    fba_model_update(&m, 4); /* freq 1 1 2 1 2 -> cumul 7 6 5 3 2 */
    assert_int_equal(fba_model_cumul(&m, 0), 7);
    assert_int_equal(fba_model_cumul(&m, 3), 3);
    assert_int_equal(fba_model_cumul(&m, 4), 2);
    fba_model_update(&m, 9); /* outside the model: nothing */
    assert_int_equal(fba_model_cumul(&m, 0), 7);
    fba_model_reset(&m);
    assert_int_equal(fba_model_cumul(&m, 0), 5);
    assert_int_equal(fba_model_cumul(&m, 4), 1);
}

static void find_inverts_cumul_on_an_adapted_model(void **state)
{
    uint16_t mem[6];
    fba_model_t m;
    uint16_t cum, s;
    (void)state;
    fba_model_bind(&m, mem, 6);
    fba_model_update(&m, 0);
    fba_model_update(&m, 3);
    fba_model_update(&m, 3);
    fba_model_update(&m, 5); /* freq 2 1 1 3 1 2: cumul 10 8 7 6 3 2 */
    assert_int_equal(fba_model_cumul(&m, 0), 10);
    assert_int_equal(fba_model_cumul(&m, 1), 8);
    assert_int_equal(fba_model_cumul(&m, 2), 7);
    assert_int_equal(fba_model_cumul(&m, 3), 6);
    assert_int_equal(fba_model_cumul(&m, 4), 3);
    assert_int_equal(fba_model_cumul(&m, 5), 2);
    for (cum = 0; cum < 10; cum++) {
        s = fba_model_find(&m, cum);
        assert_true(fba_model_cumul(&m, (uint16_t)(s + 1)) <= cum);
        assert_true(cum < fba_model_cumul(&m, s));
    }
    assert_int_equal(fba_model_find(&m, 0), 5); /* [0, 2) */
    assert_int_equal(fba_model_find(&m, 5), 3); /* [3, 6) */
    assert_int_equal(fba_model_find(&m, 9), 0); /* [8, 10) */
}

/* Spec 7: "If cumul[0] == 16383 (tested before the increment), halve the table first". */
static void halving_at_total_16383(void **state)
{
    uint16_t mem[3];
    fba_model_t m;
    unsigned i;
    (void)state;
    fba_model_bind(&m, mem, 3); /* total 3 */
    for (i = 0; i < 16380u; i++)
        fba_model_update(&m, 0);
    /* freq 16381 1 1, total 16383: no halving yet (the test comes before each increment, and
     * the last increment started from 16382). */
    assert_int_equal(fba_model_cumul(&m, 0), 16383);
    assert_int_equal(fba_model_cumul(&m, 1), 2);
    assert_int_equal(fba_model_cumul(&m, 2), 1);
    fba_model_update(&m, 2);
    /* Halve: (16381+1)/2 = 8191, (1+1)/2 = 1, 1 -> cumul 8193 2 1; then freq[2] += 1:
     * cumul 8194 3 2. */
    assert_int_equal(fba_model_cumul(&m, 0), 8194);
    assert_int_equal(fba_model_cumul(&m, 1), 3);
    assert_int_equal(fba_model_cumul(&m, 2), 2);
    assert_int_equal(fba_model_cumul(&m, 3), 0);
}

/* Spec 7's implementation note: halving starts after 16383 - n updates; with n = 721 that is
 * 15662 updates. Symbols that were never coded keep frequency 1. */
static void halving_on_a_wide_table_keeps_unseen_symbols_at_one(void **state)
{
    static uint16_t mem[721];
    fba_model_t m;
    unsigned i;
    uint16_t k;
    (void)state;
    fba_model_bind(&m, mem, 721);
    for (i = 0; i < 15662u; i++)
        fba_model_update(&m, 360); /* the zero difference of an inter range of +-360 */
    assert_int_equal(fba_model_cumul(&m, 0), 16383);
    fba_model_update(&m, 360);
    /* freq[360] = 15663 -> (15663+1)/2 = 7832, + 1 = 7833; 720 others stay 1: total 8553. */
    assert_int_equal(fba_model_cumul(&m, 0), 8553);
    for (k = 0; k < 721; k++) {
        uint16_t f = (uint16_t)(fba_model_cumul(&m, k) - fba_model_cumul(&m, (uint16_t)(k + 1)));
        assert_int_equal(f, k == 360 ? 7833 : 1);
    }
}

static void quantiser_matches_spec_8_3(void **state)
{
    (void)state;
    /* spec 8.3, step 4 */
    assert_int_equal(fba_quant(2, 4), 0);
    assert_int_equal(fba_quant(3, 4), 1);
    assert_int_equal(fba_quant(6, 4), 2);
    assert_int_equal(fba_quant(-6, 4), -2);
    assert_int_equal(fba_quant(-2, 4), 0);
    /* spec 8.5 worked example: 250 with step 4 -> 63, difference 10 -> 3 */
    assert_int_equal(fba_quant(250, 4), 63);
    assert_int_equal(fba_quant(10, 4), 3);
    /* odd step 3: h = 1; 1 -> 0, 2 -> (2+1)/3 = 1, 4 -> 5/3 = 1, 5 -> 2 */
    assert_int_equal(fba_quant(1, 3), 0);
    assert_int_equal(fba_quant(2, 3), 1);
    assert_int_equal(fba_quant(4, 3), 1);
    assert_int_equal(fba_quant(5, 3), 2);
    assert_int_equal(fba_quant(-123456, 0), -123456); /* step 0: unchanged */
    /* No overflow at the extremes: (2^31 - 1 + 1) / 2 = 2^30 */
    assert_int_equal(fba_quant(INT32_MAX, 2), 1073741824);
    assert_int_equal(fba_quant(INT32_MIN, 2), -1073741824);
    assert_int_equal(fba_quant(INT32_MIN, 1), INT32_MIN + 1); /* saturated, not wrapped */
    assert_int_equal(fba_dequant(63, 4), 252);
    assert_int_equal(fba_dequant(-3, 4), -12);
    assert_int_equal(fba_dequant(7, 0), 7);
    assert_int_equal(fba_dequant(2000000000, 2), INT32_MAX);
}

static void quantiser_error_is_at_most_half_a_step(void **state)
{
    uint32_t step;
    int32_t x, r;
    (void)state;
    for (step = 1; step <= 40; step++)
        for (x = -300; x <= 300; x++) {
            r = fba_dequant(fba_quant(x, step), step);
            assert_true((uint32_t)(x > r ? x - r : r - x) * 2u <= step);
        }
}

static void steps_use_qp_times_fap_quant(void **state)
{
    (void)state;
    assert_int_equal(fba_step_ll(2, 1), 4);      /* open_jaw QP 4 */
    assert_int_equal(fba_step_ll(2, 3), 12);
    assert_int_equal(fba_step_ll(22, 2), 256);   /* yaw_l_eyeball QP 128 */
    assert_int_equal(fba_step_ll(46, 1), 512);   /* tongue_roll QP 512 */
    assert_int_equal(fba_step_ll(47, 5), 850);   /* head_pitch QP 170 */
    assert_int_equal(fba_step_ll(2, 0), 0);
    assert_int_equal(fba_step_sub(FBA_SUB_VIS_BLEND, 4), 4);
    assert_int_equal(fba_step_sub(FBA_SUB_EXP_INT2, 4), 4);
    assert_int_equal(fba_step_sub(FBA_SUB_VIS_SEL1, 4), 0);
    assert_int_equal(fba_step_sub(FBA_SUB_EXP_SEL2, 4), 0);
}

static void ranges_in_quantised_levels(void **state)
{
    int16_t lo, hi;
    (void)state;
    /* spec 5.5: v * 60 / s, s = fap_quant or 1 */
    assert_int_equal(fba_range_levels(18, 1), 1080);
    assert_int_equal(fba_range_levels(18, 0), 1080);
    assert_int_equal(fba_range_levels(18, 7), 154); /* 1080 / 7 = 154.3 */
    assert_int_equal(fba_range_levels(31, 1), 1860);
    assert_int_equal(fba_range_levels(1, 31), 1);   /* 60 / 31 */
    assert_int_equal(fba_range_levels(0, 1), 0);
    /* spec section 2 defaults (rounded up to 60): open_jaw 1080/360, raise_nose 680 -> 720 */
    assert_int_equal(fba_default_range_v(2, 0), 18);
    assert_int_equal(fba_default_range_v(2, 1), 6);
    assert_int_equal(fba_default_range_v(62, 0), 12);
    assert_int_equal(fba_default_range_v(62, 1), 3);
    assert_int_equal(fba_default_range_v(47, 0), 31); /* head_pitch 1860 */
    /* encoder rounding of 5.5: (max + 59) / 60 */
    assert_int_equal(fba_range_v_ceil(1000), 17);
    assert_int_equal(fba_range_v_ceil(1020), 17);
    assert_int_equal(fba_range_v_ceil(1021), 18);
    assert_int_equal(fba_range_v_ceil(0), 0);
    assert_int_equal(fba_range_v_ceil(99999), 31);
    /* 5.6 and 14.3: B = (63 + q/2) / q */
    fba_sub_range(FBA_SUB_VIS_BLEND, 1, 0, &lo, &hi);
    assert_int_equal(lo, 0);
    assert_int_equal(hi, 63);
    fba_sub_range(FBA_SUB_EXP_INT1, 2, 1, &lo, &hi); /* (63 + 1) / 2 = 32, the decoder's value */
    assert_int_equal(lo, -32);
    assert_int_equal(hi, 32);
    fba_sub_range(FBA_SUB_EXP_INT2, 0, 0, &lo, &hi);
    assert_int_equal(hi, 63);
    fba_sub_range(FBA_SUB_VIS_BLEND, 31, 0, &lo, &hi); /* (63 + 15) / 31 = 2 */
    assert_int_equal(hi, 2);
    fba_sub_range(FBA_SUB_VIS_SEL2, 5, 1, &lo, &hi);
    assert_int_equal(lo, -14);
    assert_int_equal(hi, 14);
    fba_sub_range(FBA_SUB_EXP_SEL1, 5, 0, &lo, &hi);
    assert_int_equal(lo, 0);
    assert_int_equal(hi, 6);
}

static void groups_follow_mask_index(void **state)
{
    static const unsigned expect[11] = {0, 2, 18, 30, 38, 42, 47, 50, 60, 64, 68};
    uint8_t mask[PEPFAP_MASK_BYTES] = {0};
    unsigned g;
    (void)state;
    for (g = 0; g <= 10; g++)
        assert_int_equal(fba_group_first(g), expect[g]);
    mask[0] = 0x04; /* FAP 3 only */
    assert_int_equal(fba_group_mask_type(mask, 1), 0);
    assert_int_equal(fba_group_mask_type(mask, 2), 1);
    mask[0] = 0x03; /* FAP 1 and 2: all of group 1 */
    assert_int_equal(fba_group_mask_type(mask, 1), 3);
    mask[8] = 0x0F; /* FAPs 65..68: all of group 10 */
    assert_int_equal(fba_group_mask_type(mask, 10), 3);
    assert_int_equal(fba_group_mask_type(mask, 9), 0);
}

static void crc16_ccitt_false_check_value(void **state)
{
    static const uint8_t digits[9] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
    static const uint8_t sc[4] = {0x00, 0x00, 0x01, 0xBB};
    (void)state;
    assert_int_equal(fba_crc16(FBA_CRC_INIT, digits, 9), 0x29B1); /* the catalogued check */
    assert_int_equal(fba_crc16(FBA_CRC_INIT, digits, 0), 0xFFFF);
    /* byte at a time == block */
    assert_int_equal(fba_crc16(fba_crc16(FBA_CRC_INIT, digits, 4), digits + 4, 5), 0x29B1);
    /* A bit flip changes it (a CRC catches every single-bit error). */
    assert_int_not_equal(fba_crc16(FBA_CRC_INIT, sc, 4),
                         fba_crc16_byte(fba_crc16(FBA_CRC_INIT, sc, 3), 0xBA));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(uniform_model_is_closed_form),
        cmocka_unit_test(bound_model_starts_uniform),
        cmocka_unit_test(update_adds_one_to_cumul_0_to_s),
        cmocka_unit_test(find_inverts_cumul_on_an_adapted_model),
        cmocka_unit_test(halving_at_total_16383),
        cmocka_unit_test(halving_on_a_wide_table_keeps_unseen_symbols_at_one),
        cmocka_unit_test(quantiser_matches_spec_8_3),
        cmocka_unit_test(quantiser_error_is_at_most_half_a_step),
        cmocka_unit_test(steps_use_qp_times_fap_quant),
        cmocka_unit_test(ranges_in_quantised_levels),
        cmocka_unit_test(groups_follow_mask_index),
        cmocka_unit_test(crc16_ccitt_false_check_value),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
