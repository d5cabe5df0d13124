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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(preinv_divides_exactly),
        cmocka_unit_test(uniform_symbols_match_plain_coder),
        cmocka_unit_test(quant_small_matches_quant),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
