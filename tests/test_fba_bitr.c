/* SPDX-License-Identifier: Zlib */
/* The decoder's bit reader (src/fba_bitr.c: byte-wise fields with multiplies, masks from tables)
 * against a plain bit-by-bit model written out here: (data[pos / 8] >> (7 - pos % 8)) & 1, a
 * missing bit reads as 0 and sets the short-read flag, and for coded bits the stuffing filter of
 * spec 6.4 (after 22 coded zeros a '1' is dropped, a '0' there is an error; a missing bit does
 * not count). Random buffers with long zero runs, every start offset, widths 0..32, reads that
 * run past the end and start beyond it, and mixed sequences as the frame parser makes them:
 * every value, position, flag and zero run must agree. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "../src/fba_dec_internal.h"
#include "ref_bitr.h" /* the plain model */

static uint32_t m_bits(ref_bitr_t *m, unsigned n)
{
    uint32_t v = 0;
    while (n--)
        v = (v << 1) | ref_raw(m);
    return v;
}

static uint32_t rng = 987654321u;
static uint32_t rnd(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 17;
    rng ^= rng << 5;
    return rng;
}

/* exactly n bytes (so that a read past them is an out-of-bounds read under ASan) */
static void fill(uint8_t *buf, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++)
        buf[i] = (uint8_t)rnd();
    if (rnd() % 2u) { /* a long run of zeros (stuffing positions), maybe with a '1' after it */
        size_t at = rnd() % n, len = 1 + rnd() % 5;
        while (len-- && at < n)
            buf[at++] = (rnd() % 3u) ? 0u : (uint8_t)(1u << (rnd() % 8u));
    }
}

static void same(const fba_bitr_t *r, const ref_bitr_t *m)
{
    assert_int_equal(r->pos, m->pos);
    assert_int_equal(r->short_read, m->short_read);
    assert_int_equal(r->zero_run, m->zero_run);
}

static void fields_match_the_bit_model(void **state)
{
    unsigned run, widths[33] = {0};
    (void)state;
    for (run = 0; run < 20000u; run++) {
        size_t nbytes = 1u + rnd() % 12u;
        uint8_t *buf = malloc(nbytes); /* plain: ASan (make unit-tests-san) sees a read past it */
        fba_bitr_t r;
        ref_bitr_t m;
        uint32_t pos = rnd() % (uint32_t)(nbytes * 8u + 12u); /* now and then beyond the end */
        unsigned k;
        fill(buf, nbytes);
        fba_bitr_init(&r, buf, (uint32_t)nbytes, pos);
        m.data = buf, m.end = (uint32_t)nbytes * 8u, m.pos = pos, m.short_read = 0, m.zero_run = 0;
        for (k = 0; k < 8u; k++) {
            unsigned n = rnd() % 4u ? rnd() % 17u : rnd() % 33u, op = rnd() % 4u;
            if (op == 0u) {
                assert_int_equal(fba_bitr_bit(&r), ref_raw(&m));
            } else {
                uint32_t v = fba_bitr_bits(&r, n), w = m_bits(&m, n);
                if (v != w)
                    fail_msg("n %u at %lu of %lu bits: %lx, model %lx", n, (unsigned long)(m.pos - n),
                             (unsigned long)m.end, (unsigned long)v, (unsigned long)w);
                if (!m.short_read)
                    widths[n]++;
            }
            same(&r, &m);
        }
        free(buf);
    }
    for (run = 1; run <= 16u; run++) /* every fast width was read in full many times */
        assert_true(widths[run] > 200u);
}

static void coded_bits_match_the_stuffing_model(void **state)
{
    unsigned run, stuffed = 0, errors = 0, shorts = 0;
    (void)state;
    for (run = 0; run < 20000u; run++) {
        size_t nbytes = 1u + rnd() % 12u;
        uint8_t *buf = malloc(nbytes); /* plain: ASan (make unit-tests-san) sees a read past it */
        fba_bitr_t r;
        ref_bitr_t m;
        uint32_t pos = rnd() % (uint32_t)(nbytes * 8u + 4u);
        unsigned k, z = rnd() % 3u ? rnd() % 23u : 0u;
        fill(buf, nbytes);
        if (rnd() % 2u) /* zeros up to the end: runs reach 22 */
            memset(buf + nbytes / 2u, 0, nbytes - nbytes / 2u);
        fba_bitr_init(&r, buf, (uint32_t)nbytes, pos);
        r.zero_run = (uint8_t)z;
        m.data = buf, m.end = (uint32_t)nbytes * 8u, m.pos = pos, m.short_read = 0, m.zero_run = z;
        for (k = 0; k < 120u; k++) {
            unsigned b1 = 9, b2 = 9, was = m.zero_run;
            pepfap_err_t e = fba_bitr_coded_bit(&r, &b1);
            int e2 = ref_coded(&m, &b2);
            assert_int_equal(e, e2 ? PEPFAP_ERR_STUFFING : PEPFAP_OK);
            same(&r, &m);
            if (e2) {
                errors++;
                break;
            }
            assert_int_equal(b1, b2);
            if (was == 22u)
                stuffed++;
            if (m.short_read) {
                shorts++;
                break;
            }
        }
        free(buf);
    }
    assert_true(stuffed > 100u);
    assert_true(errors > 100u);
    assert_true(shorts > 1000u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(fields_match_the_bit_model),
        cmocka_unit_test(coded_bits_match_the_stuffing_model),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
