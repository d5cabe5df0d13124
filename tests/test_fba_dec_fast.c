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

/* The decoder's byte-table CRC-16/CCITT-FALSE against the bitwise definition (poly 0x1021, MSB
 * first, no reflection, no final xor) and the check value of the catalogue: "123456789" from
 * 0xFFFF is 0x29B1. Random data of every length 0..80 and every start value kind. */
static uint16_t crc_bitwise(uint16_t crc, const uint8_t *d, size_t n)
{
    size_t i;
    unsigned k;
    for (i = 0; i < n; i++) {
        crc = (uint16_t)(crc ^ ((unsigned)d[i] << 8));
        for (k = 0; k < 8u; k++)
            crc = (uint16_t)((crc & 0x8000u) ? ((unsigned)crc << 1) ^ 0x1021u : (unsigned)crc << 1);
    }
    return crc;
}

static void crc_table_equals_the_bitwise_crc(void **state)
{
    static const uint8_t check[9] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
    uint8_t buf[80];
    uint32_t x = 1u;
    unsigned n, run, i;
    (void)state;
    assert_int_equal(fba_dec_crc16(0xFFFFu, check, sizeof check), 0x29B1u);
    for (run = 0; run < 300u; run++)
        for (n = 0; n <= sizeof buf; n++) {
            uint16_t init = (uint16_t)(run % 3u == 0u ? 0xFFFFu : x >> 7);
            for (i = 0; i < n; i++) {
                x = x * 1103515245u + 12345u;
                buf[i] = (uint8_t)(x >> 16);
            }
            assert_int_equal(fba_dec_crc16(init, buf, n), crc_bitwise(init, buf, n));
        }
}

/* The start-code scan with its skips against a plain scan: random bytes full of 00 and 01 with
 * start codes (and near misses: 00 00 01 with another last byte, 00 00 02) planted at random
 * places, every start and end. */
static int plain_scan(const uint8_t *b, uint32_t fill, uint32_t i, uint32_t last)
{
    for (; i <= last && i + 4u <= fill; i++)
        if (b[i] == 0u && b[i + 1u] == 0u && b[i + 2u] == 1u &&
            (b[i + 3u] == 0xBAu || b[i + 3u] == 0xBBu || b[i + 3u] == 0xB1u || b[i + 3u] == 0x01u ||
             b[i + 3u] == 0x03u))
            return 1;
    return 0;
}

static void start_code_scan_equals_the_plain_scan(void **state)
{
    static const uint8_t last_bytes[] = {0xBA, 0xBB, 0xB1, 0x01, 0x03, 0xB2, 0x00, 0x02};
    uint8_t buf[40];
    uint32_t x = 7u, i, from, last, found = 0;
    unsigned run;
    (void)state;
    for (run = 0; run < 20000u; run++) {
        uint32_t fill = 4u + (x >> 9) % (sizeof buf - 3u);
        for (i = 0; i < fill; i++) {
            x = x * 1103515245u + 12345u;
            buf[i] = (uint8_t)((x >> 16) % 4u == 0u ? (x >> 20) : (x >> 18) % 3u);
        }
        x = x * 1103515245u + 12345u;
        i = (x >> 12) % (fill - 3u);
        buf[i] = 0, buf[i + 1u] = 0, buf[i + 2u] = (uint8_t)((x >> 8) % 5u ? 1u : 2u);
        buf[i + 3u] = last_bytes[(x >> 4) % sizeof last_bytes];
        from = (x >> 22) % fill;
        last = from + (x >> 25) % fill;
        found += (uint32_t)plain_scan(buf, fill, from, last);
        assert_int_equal(fba_dec_has_start_code(buf, fill, from, last), plain_scan(buf, fill, from, last));
    }
    assert_true(found > 2000u && found < 18000u);
}

/* The decoder's table of default range codes against fba_default_range_v() (from the spec's
 * ranges), every FAP 3..68, intra and inter. */
static void default_codes_equal_the_spec_ranges(void **state)
{
    unsigned idx;
    (void)state;
    for (idx = 2; idx < 68u; idx++) {
        assert_int_equal(fba_dec_default_v(idx, 0), fba_default_range_v(idx, 0));
        assert_int_equal(fba_dec_default_v(idx, 1), fba_default_range_v(idx, 1));
    }
}

/* The decoder's marker mask against the rule of spec 5.5 written from the groups (mask_index of
 * spec section 4): a marker before the FAPs at 0, 4, 8, ... from each group's first FAP. */
static void marker_mask_equals_the_group_rule(void **state)
{
    static const unsigned first[] = {2, 18, 30, 38, 42, 47, 50, 60, 64, 68}; /* spec section 4 */
    unsigned g, idx, markers = 0;
    (void)state;
    for (g = 0; g + 1u < sizeof first / sizeof first[0]; g++)
        assert_int_equal(fba_group_first(g + 1u), first[g]);
    for (idx = 0; idx < 72u; idx++) {
        int want = 0;
        for (g = 0; g + 1u < sizeof first / sizeof first[0]; g++)
            if (idx >= first[g] && idx < first[g + 1u])
                want = (idx - first[g]) % 4u == 0u;
        assert_int_equal(fba_dec_marker_before(idx), want);
        markers += (unsigned)want;
    }
    assert_int_equal(markers, 18);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(range_levels_by_reciprocal_equal_the_division),
        cmocka_unit_test(intra_legality_equals_the_dequantised_test),
        cmocka_unit_test(crc_table_equals_the_bitwise_crc),
        cmocka_unit_test(start_code_scan_equals_the_plain_scan),
        cmocka_unit_test(default_codes_equal_the_spec_ranges),
        cmocka_unit_test(marker_mask_equals_the_group_rule),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
