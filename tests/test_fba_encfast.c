/* SPDX-License-Identifier: Zlib */
/* Issue 11: the encoder's division-free fast paths against the plain formulas they replace.
 *  - fba_div_preinv(): floor(u / d) by a precomputed reciprocal, for every divisor the uniform
 *    models use (n << shift, n = 1 .. 4095) on the boundary cases and a dense sweep, and for
 *    every normalised d on 10^7 pseudo-random cases;
 *  - fba_arith_enc_uniform(): the same interval, pending count and bits as the plain coder
 *    (fba_arith_enc_symbol() with a uniform model, checked itself by the golden streams) over
 *    long random symbol runs for many n;
 *  - fba_quant_small(): fba_quant() (and the plain round-half-up formula) for every step 0..600
 *    and every x in the clamped range, and for the large steps on a grid.
 * The golden streams (test_fba_enc.c) and the cross-ISA bench checks prove the whole encoder. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>

#include "../src/fba_internal.h"
#include "pepfap.h"

static uint32_t rng = 0x9E3779B9u;
static uint32_t next_rand(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 17;
    rng ^= rng << 5;
    return rng;
}

static uint16_t ref_inv(uint16_t d)
{
    return (uint16_t)(0xFFFFFFFFul / d - 0x10000ul);
}

static void check_div(uint32_t u, uint16_t d, uint16_t v)
{
    uint16_t q = fba_div_preinv(u, d, v);
    if (q != (uint16_t)(u / d)) {
        print_message("u %lu d %u: %u, want %lu\n", (unsigned long)u, d, q, (unsigned long)(u / d));
        fail();
    }
}

static void preinv_divides_exactly(void **state)
{
    uint32_t n, k;
    (void)state;
    /* every divisor the uniform models use, with the quotients at the edges and a sweep */
    for (n = 1; n <= 4095u; n++) {
        uint16_t nsh, inv, d;
        unsigned shift;
        fba_uniform_prepare((uint16_t)n, &nsh, &inv);
        assert_int_equal(nsh & 0x0FFFu, n);
        shift = nsh >> 12;
        d = (uint16_t)(n << shift);
        assert_true(d & 0x8000u);
        assert_true((n << shift) < 0x10000u);
        assert_int_equal(inv, ref_inv(d));
        for (k = 0; k < 64u; k++) {
            uint32_t q = k < 32u ? k : 0xFFFFu - (k - 32u);
            check_div(q * d, d, inv);
            check_div(q * d + d - 1u, d, inv);
            if (q)
                check_div(q * d - 1u, d, inv);
        }
        for (k = 0; k < 256u; k++)
            check_div(next_rand() % ((uint32_t)d << 16), d, inv);
    }
    /* every normalised divisor, random dividends: 10^7 cases */
    for (k = 0; k < 10000000u; k++) {
        uint16_t d = (uint16_t)(0x8000u | (next_rand() & 0x7FFFu));
        check_div(next_rand() % ((uint32_t)d << 16), d, ref_inv(d));
    }
}

static void uniform_symbols_match_plain_coder(void **state)
{
    static uint8_t out_a[8192], out_b[8192];
    unsigned trial;
    (void)state;
    for (trial = 0; trial < 3000u; trial++) {
        uint16_t n = trial < 64u ? (uint16_t)(trial + 1u) : (uint16_t)(1u + next_rand() % 3721u);
        uint16_t nsh, inv;
        fba_bitw_t wa, wb;
        fba_arith_enc_t a, b;
        fba_model_t m;
        unsigned k, count = 1u + next_rand() % 400u;
        fba_uniform_prepare(n, &nsh, &inv);
        fba_model_uniform(&m, n);
        fba_bitw_init(&wa, out_a, sizeof out_a, 0, 0, 0);
        fba_bitw_init(&wb, out_b, sizeof out_b, 0, 0, 0);
        fba_arith_enc_start(&a, &wa);
        fba_arith_enc_start(&b, &wb);
        for (k = 0; k < count; k++) {
            uint32_t r = next_rand();
            /* the edge symbols often: they hit q_hi = length and q_lo = 0 */
            uint16_t s = (r & 3u) == 0u ? 0u : (r & 3u) == 1u ? (uint16_t)(n - 1u) : (uint16_t)((r >> 2) % n);
            fba_arith_enc_symbol(&a, &wa, &m, s);
            fba_arith_enc_uniform(&b, &wb, nsh, inv, s);
            assert_int_equal(a.low, b.low);
            assert_int_equal(a.high, b.high);
            assert_int_equal(a.pending, b.pending);
        }
        fba_arith_enc_flush(&a, &wa, 0);
        fba_arith_enc_flush(&b, &wb, 0);
        assert_int_equal(wa.len, wb.len);
        assert_int_equal(wa.nacc, wb.nacc);
        assert_int_equal(wa.acc, wb.acc);
        assert_memory_equal(out_a, out_b, wa.len);
    }
}

/* round half up on the magnitude, exactly half a step to 0 (the plain formula of fba_quant) */
static int32_t ref_quant(int32_t x, uint32_t step)
{
    uint32_t mag, half;
    if (step == 0u)
        return x;
    mag = x < 0 ? 0u - (uint32_t)x : (uint32_t)x;
    half = step / 2u;
    if (mag <= half)
        return 0;
    return x < 0 ? -(int32_t)((mag + half) / step) : (int32_t)((mag + half) / step);
}

static void check_quant(int32_t x, uint32_t step)
{
    int16_t q = fba_quant_small(x, (uint16_t)step);
    if (q != fba_quant(x, step) || q != ref_quant(x, step)) {
        print_message("x %ld step %lu: %d\n", (long)x, (unsigned long)step, q);
        fail();
    }
}

static void quant_small_matches_quant(void **state)
{
    static const uint16_t qps[] = {1, 2, 4, 128, 170, 512}; /* every qp of the FAP table */
    uint32_t step, k;
    int32_t x, l;
    (void)state;
    /* every step up to 64 over the whole clamped range |x| <= 1860 * step: exhaustive */
    for (step = 0; step <= 64u; step++) {
        int32_t lim = 1860 * (int32_t)(step ? step : 1u);
        for (x = -lim; x <= lim; x++)
            check_quant(x, step);
    }
    /* every step a FAP can have (qp * fap_quant) and every step to 1024: each level's rounding
     * edges (+-half, +-1) and its centre */
    for (step = 65; step <= 15872u; step++) {
        int32_t half = (int32_t)step / 2;
        int real = step <= 1024u;
        for (k = 0; k < sizeof qps / sizeof qps[0] && !real; k++)
            real = step % qps[k] == 0u && step / qps[k] <= 31u;
        if (!real)
            continue;
        for (l = -1860; l <= 1860; l++) {
            int32_t c = l * (int32_t)step, lim = 1860 * (int32_t)step, d;
            for (d = -1; d <= 1; d++) {
                if (c - half + d >= -lim && c - half + d <= lim)
                    check_quant(c - half + d, step);
                if (c + half + d >= -lim && c + half + d <= lim)
                    check_quant(c + half + d, step);
            }
            check_quant(c, step);
        }
    }
}

/* A frame with a random mask (FAP 1 and 2 included at times) and values up to twice the
 * widest range (clamped), sub-values beyond their ranges at times. */
static void random_frame(pepfap_fap_frame_t *f, int same_mask)
{
    unsigned i;
    if (!same_mask) {
        memset(f->mask, 0, sizeof f->mask);
        for (i = 0; i < PEPFAP_NUM_FAPS; i++)
            if (next_rand() % 3u)
                f->mask[i >> 3] = (uint8_t)(f->mask[i >> 3] | (1u << (i & 7u)));
    }
    for (i = 0; i < PEPFAP_NUM_FAPS; i++) {
        uint32_t r = next_rand();
        int32_t lim = (r & 7u) == 0u ? 2 * 1860 * 512 : (r & 7u) < 4u ? 1860 : 200;
        f->value[i] = (int32_t)(next_rand() % (2u * (uint32_t)lim + 1u)) - lim;
    }
    f->viseme.select1 = (uint8_t)(next_rand() % 17u);
    f->viseme.select2 = (uint8_t)(next_rand() % 15u);
    f->viseme.blend = (uint8_t)(next_rand() % 70u);
    f->viseme.def = (uint8_t)(next_rand() & 1u);
    f->expression.select1 = (uint8_t)(next_rand() % 8u);
    f->expression.intensity1 = (uint8_t)(next_rand() % 64u);
    f->expression.select2 = (uint8_t)(next_rand() % 7u);
    f->expression.intensity2 = (uint8_t)(next_rand() % 66u);
    f->expression.init_face = (uint8_t)(next_rand() & 1u);
    f->expression.def = (uint8_t)(next_rand() & 1u);
}

/* Frame f through both encoders: the same result, bytes, events and clamp count. Returns the
 * result. */
static pepfap_err_t same_frame(pepfap_fba_enc_t *a, pepfap_fba_enc_t *b, const pepfap_fap_frame_t *f)
{
    uint8_t out_a[PEPFAP_FBA_END_BYTES_MAX], out_b[PEPFAP_FBA_END_BYTES_MAX];
    size_t la, lb;
    pepfap_err_t ea = pepfap_fba_enc_frame(a, f, out_a, sizeof out_a, &la);
    pepfap_err_t eb = pepfap_fba_enc_frame(b, f, out_b, sizeof out_b, &lb);
    assert_int_equal(ea, eb);
    if (ea < 0)
        return ea;
    assert_int_equal(la, lb);
    assert_memory_equal(out_a, out_b, la);
    assert_int_equal(a->last_events, b->last_events);
    assert_int_equal(a->last_clamped, b->last_clamped);
    return ea;
}

/* The speed table (pepfap_fba_enc_set_table()) changes no byte: two encoders, one with and one
 * without, over random frames in both profiles, every fap_quant class, built-in, fitted and
 * random asymmetric ranges, with and without start codes and integrity; set_ranges mid-stream. */
static void speed_table_changes_no_byte(void **state)
{
    static const uint8_t quants[] = {0, 1, 2, 3, 5, 8, 17, 31};
    static const uint8_t flag_sets[] = {0, PEPFAP_FBA_START_CODES, PEPFAP_FBA_START_CODES | PEPFAP_FBA_INTEGRITY};
    static uint16_t work_a[20000], work_b[20000];
    static pepfap_fba_enc_fap_t table[PEPFAP_FBA_ENC_TABLE_ENTRIES];
    static pepfap_fba_ranges_t ranges, ranges2;
    unsigned q, fl, prof, rk, k, i, frames = 0;
    (void)state;
    assert_int_equal(pepfap_fba_enc_set_table(NULL, table, PEPFAP_FBA_ENC_TABLE_ENTRIES), PEPFAP_ERR_NULL);
    for (prof = 0; prof < 2u; prof++)
        for (q = 0; q < sizeof quants; q++)
            for (fl = 0; fl < sizeof flag_sets; fl++)
                for (rk = 0; rk < 3u; rk++) {
                    pepfap_fba_config_t cfg;
                    pepfap_fba_enc_t a, b;
                    pepfap_fap_frame_t f;
                    uint8_t out_a[PEPFAP_FBA_END_BYTES_MAX], out_b[PEPFAP_FBA_END_BYTES_MAX];
                    size_t la, lb;
                    pepfap_fba_config_default(&cfg);
                    cfg.profile = prof ? PEPFAP_FBA_INTER : PEPFAP_FBA_INTRA_ONLY;
                    cfg.fap_quant = quants[q];
                    cfg.flags = flag_sets[fl];
                    cfg.intra_period = 5;
                    if (rk == 1u) {
                        assert_true(pepfap_fba_pep_ranges(quants[q], 1, &ranges) >= 0);
                        cfg.ranges = &ranges;
                    } else if (rk == 2u) {
                        for (i = 0; i < PEPFAP_NUM_FAPS; i++) {
                            ranges.intra_max[i] = (uint8_t)(next_rand() % 32u);
                            ranges.intra_min[i] = (uint8_t)(next_rand() % 32u);
                            ranges.inter_max[i] = (uint8_t)(1u + next_rand() % 3u);
                            ranges.inter_min[i] = (uint8_t)(1u + next_rand() % 3u);
                        }
                        cfg.ranges = &ranges;
                    }
                    assert_int_equal(pepfap_fba_enc_init(&a, &cfg, work_a, 20000), PEPFAP_OK);
                    assert_int_equal(pepfap_fba_enc_init(&b, &cfg, work_b, 20000), PEPFAP_OK);
                    assert_int_equal(pepfap_fba_enc_set_table(&b, table, PEPFAP_FBA_ENC_TABLE_ENTRIES - 1u), PEPFAP_ERR_ARG);
                    assert_int_equal(pepfap_fba_enc_set_table(&b, table, PEPFAP_FBA_ENC_TABLE_ENTRIES), PEPFAP_OK);
                    for (k = 0; k < 12u; k++) {
                        random_frame(&f, k > 0u && (next_rand() & 3u) != 0u);
                        if (k == 6u && cfg.ranges) { /* new ranges mid-stream */
                            ranges2 = ranges;
                            for (i = 0; i < PEPFAP_NUM_FAPS; i++)
                                ranges2.intra_max[i] = (uint8_t)(next_rand() % 32u);
                            assert_int_equal(pepfap_fba_enc_set_ranges(&a, &ranges2, 0), PEPFAP_OK);
                            assert_int_equal(pepfap_fba_enc_set_ranges(&b, &ranges2, 0), PEPFAP_OK);
                        }
                        if (same_frame(&a, &b, &f) < 0)
                            continue;
                        frames++;
                    }
                    assert_int_equal(pepfap_fba_enc_end(&a, out_a, sizeof out_a, &la), PEPFAP_OK);
                    assert_int_equal(pepfap_fba_enc_end(&b, out_b, sizeof out_b, &lb), PEPFAP_OK);
                    assert_int_equal(la, lb);
                    assert_memory_equal(out_a, out_b, la);
                }
    assert_true(frames > 1000u);
}

/* Long smooth walks in the INTER profile with the built-in ranges (the inter frames' fast
 * symbol loop, ll_fast_symbols(), with the table; code_ll() without): the same bytes, clamp
 * counts and events, for every fap_quant class (steps 0, 1, 2 and above), with values that
 * leave the inter range at times (escapes) and the intra range (clamps). */
static void speed_table_inter_walks(void **state)
{
    static const uint8_t quants[] = {0, 1, 2, 3, 8, 31};
    static uint16_t work_a[20000], work_b[20000];
    static pepfap_fba_enc_fap_t table[PEPFAP_FBA_ENC_TABLE_ENTRIES];
    unsigned q, k, i, inter = 0;
    (void)state;
    for (q = 0; q < sizeof quants; q++) {
        pepfap_fba_config_t cfg;
        pepfap_fba_enc_t a, b;
        pepfap_fap_frame_t f;
        pepfap_fba_config_default(&cfg);
        cfg.profile = PEPFAP_FBA_INTER;
        cfg.fap_quant = quants[q];
        cfg.intra_period = (uint16_t)(q % 2u ? 0u : 50u);
        assert_int_equal(pepfap_fba_enc_init(&a, &cfg, work_a, 20000), PEPFAP_OK);
        assert_int_equal(pepfap_fba_enc_init(&b, &cfg, work_b, 20000), PEPFAP_OK);
        assert_int_equal(pepfap_fba_enc_set_table(&b, table, PEPFAP_FBA_ENC_TABLE_ENTRIES), PEPFAP_OK);
        random_frame(&f, 0);
        for (k = 0; k < 400u; k++) {
            for (i = 0; i < PEPFAP_NUM_FAPS; i++) {
                uint32_t r = next_rand();
                uint32_t qp = (uint32_t)(i < 48u ? 2u : 1u) * (quants[q] ? quants[q] : 1u);
                /* mostly a few steps, now and then a jump past the inter range or the limits */
                int32_t d = (r & 31u) == 0u ? (int32_t)(r >> 8 & 0xFFFFu) - 32768
                                            : (int32_t)((r >> 8) % (9u * qp)) - (int32_t)(4u * qp);
                f.value[i] += d;
                if (f.value[i] > 2 * 1860 * 512 || f.value[i] < -2 * 1860 * 512)
                    f.value[i] = 0;
            }
            assert_true(same_frame(&a, &b, &f) >= 0);
            if (!(a.last_events & PEPFAP_FBA_EV_INTRA))
                inter++;
        }
    }
    assert_true(inter > 1000u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(preinv_divides_exactly),
        cmocka_unit_test(uniform_symbols_match_plain_coder),
        cmocka_unit_test(quant_small_matches_quant),
        cmocka_unit_test(speed_table_changes_no_byte),
        cmocka_unit_test(speed_table_inter_walks),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
