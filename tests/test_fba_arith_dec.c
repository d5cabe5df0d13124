/* SPDX-License-Identifier: Zlib */
/* The arithmetic decoder's fast paths (16-bit registers, small-quotient divisions, the local bit
 * reader of the renormalisation) against an independent model: the plain formulas of spec 6.5
 * and the stuffing filter of spec 6.4 on a plain bit position, written out here. Random states,
 * buffers with long zero runs (stuffing and stuffing errors), buffers that end early (short
 * reads) and garbage code values: every result, register, position and flag must agree. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>

#include "../src/fba_dec_internal.h"

/* ---- the model ---------------------------------------------------------------------------- */
#include "ref_bitr.h"

typedef struct {
    uint32_t low, high, code;
} ref_ad_t;

static int32_t ref_target(const ref_ad_t *a, uint32_t total)
{
    uint32_t length = a->high - a->low + 1u, cum;
    if (a->code < a->low || a->code > a->high || total == 0u || total > 16383u)
        return -1;
    cum = ((a->code - a->low + 1u) * total - 1u) / length;
    return cum >= total ? -1 : (int32_t)cum;
}

static int ref_consume(ref_ad_t *a, ref_bitr_t *r, uint32_t c_hi, uint32_t c_lo, uint32_t total)
{
    uint32_t length = a->high - a->low + 1u;
    unsigned b;
    if (total == 0u || c_lo >= c_hi || c_hi > total)
        return -2;
    a->high = a->low - 1u + (length * c_hi) / total;
    a->low = a->low + (length * c_lo) / total;
    for (;;) {
        if (a->high < 32768u) {
        } else if (a->low >= 32768u) {
            a->code -= 32768u, a->low -= 32768u, a->high -= 32768u;
        } else if (a->low >= 16384u && a->high < 49152u) {
            a->code -= 16384u, a->low -= 16384u, a->high -= 16384u;
        } else {
            break;
        }
        if (ref_coded(r, &b) != 0)
            return -1;
        a->low = 2u * a->low;
        a->high = 2u * a->high + 1u;
        a->code = (2u * a->code) | b;
    }
    return 0;
}

/* ---- random cases ------------------------------------------------------------------------- */
static uint32_t rng = 12345u;
static uint32_t rnd(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 17;
    rng ^= rng << 5;
    return rng;
}

/* Bytes mostly random, with runs of zero bytes (stuffing positions and stuffing errors). */
static void fill(uint8_t *buf, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++)
        buf[i] = (uint8_t)rnd();
    for (i = 0; i < 3; i++) {
        size_t at = rnd() % n, len = 1 + rnd() % 4;
        while (len-- && at < n)
            buf[at++] = (rnd() % 4u) ? 0u : 0x01u; /* 0x01: a stuffed-looking '1' */
    }
}

/* A model-like symbol: total in 1..16383 (small ones often), [c_lo, c_hi) inside it; now and
 * then arguments that consume() must reject. */
static void pick_symbol(uint32_t *total, uint32_t *c_hi, uint32_t *c_lo)
{
    uint32_t t = (rnd() % 3u) ? 1u + rnd() % 300u : 1u + rnd() % 16383u, a, b;
    if (rnd() % 50u == 0u)
        t = rnd() % 20000u; /* 0 or above 16383 */
    a = t ? rnd() % (t + 1u) : 0u;
    b = t ? rnd() % (t + 1u) : 0u;
    if (rnd() % 40u != 0u) { /* usually a proper interval */
        if (a == b)
            b = a + 1u <= t ? a + 1u : a - 1u;
        if (a < b) {
            uint32_t x = a;
            a = b;
            b = x;
        }
    }
    *total = t, *c_hi = a, *c_lo = b;
}

static void same_state(const fba_arith_dec_t *ad, const fba_bitr_t *r, const ref_ad_t *ra, const ref_bitr_t *rr)
{
    assert_int_equal(ad->low, ra->low);
    assert_int_equal(ad->high, ra->high);
    assert_int_equal(ad->code, ra->code);
    assert_int_equal(r->pos, rr->pos);
    assert_int_equal(r->zero_run, rr->zero_run);
    assert_int_equal(r->short_read, rr->short_read);
}

/* Symbol chains from a reset decoder, as a segment decodes them, on random data. */
static void chains_from_reset_match_the_plain_formulas(void **state)
{
    uint8_t buf[96];
    unsigned run, k, compared = 0, short_reads = 0, stuffing = 0, rejected = 0;
    (void)state;
    for (run = 0; run < 4000u; run++) {
        fba_bitr_t r;
        ref_bitr_t rr;
        fba_arith_dec_t ad;
        ref_ad_t ra;
        uint32_t nbytes = 1u + rnd() % sizeof buf, pos = rnd() % 16u;
        pepfap_err_t e;
        fill(buf, sizeof buf);
        fba_bitr_init(&r, buf, nbytes, pos);
        rr.data = buf, rr.end = nbytes * 8u, rr.pos = pos, rr.short_read = 0, rr.zero_run = 0;
        e = fba_arith_dec_reset(&ad, &r);
        ra.low = 0, ra.high = 65535u, ra.code = 0;
        for (k = 0; k < 16u; k++) {
            unsigned b;
            assert_int_equal(ref_coded(&rr, &b), 0);
            ra.code = (ra.code << 1) | b;
        }
        assert_int_equal(e, PEPFAP_OK);
        same_state(&ad, &r, &ra, &rr);
        for (k = 0; k < 60u; k++) {
            uint32_t total, c_hi, c_lo;
            int32_t t1, t2;
            int c2;
            pepfap_err_t c1;
            pick_symbol(&total, &c_hi, &c_lo);
            if (rnd() % 8u == 0u) /* garbage code values, including far outside [low, high] */
                ad.code = ra.code = (rnd() % 2u) ? rnd() : ra.low + rnd() % 70000u;
            t1 = fba_arith_dec_target(&ad, total);
            t2 = ref_target(&ra, total);
            assert_int_equal(t1 < 0, t2 < 0);
            if (t1 >= 0)
                assert_int_equal(t1, t2);
            c1 = fba_arith_dec_consume(&ad, &r, c_hi, c_lo, total);
            c2 = ref_consume(&ra, &rr, c_hi, c_lo, total);
            compared++;
            if (c2 == -2) {
                assert_int_equal(c1, PEPFAP_ERR_SYMBOL);
                rejected++;
                continue;
            }
            assert_int_equal(c1, c2 == 0 ? PEPFAP_OK : PEPFAP_ERR_STUFFING);
            same_state(&ad, &r, &ra, &rr);
            if (c2 != 0) {
                stuffing++;
                break;
            }
            if (rr.short_read) {
                short_reads++;
                break;
            }
        }
    }
    /* the cases the fast paths must get right did occur */
    assert_true(compared > 50000u);
    assert_true(short_reads > 500u);
    assert_true(stuffing > 10u);
    assert_true(rejected > 100u);
}

/* fba_arith_dec_uniform() (every intra symbol) against the plain formulas with the uniform
 * model (cumul[k] = n - k): symbol chains from a reset decoder, n from 1 to beyond the fast
 * path's 4095, garbage code values now and then. */
static void uniform_symbols_match_the_plain_formulas(void **state)
{
    uint8_t buf[96];
    unsigned run, k, compared = 0, short_reads = 0, stuffing = 0, garbage = 0, fast = 0;
    (void)state;
    for (run = 0; run < 6000u; run++) {
        fba_bitr_t r;
        ref_bitr_t rr;
        fba_arith_dec_t ad;
        ref_ad_t ra;
        uint32_t nbytes = 1u + rnd() % sizeof buf, pos = rnd() % 16u;
        fill(buf, sizeof buf);
        fba_bitr_init(&r, buf, nbytes, pos);
        rr.data = buf, rr.end = nbytes * 8u, rr.pos = pos, rr.short_read = 0, rr.zero_run = 0;
        assert_int_equal(fba_arith_dec_reset(&ad, &r), PEPFAP_OK);
        ra.low = 0, ra.high = 65535u, ra.code = 0;
        for (k = 0; k < 16u; k++) {
            unsigned b;
            assert_int_equal(ref_coded(&rr, &b), 0);
            ra.code = (ra.code << 1) | b;
        }
        for (k = 0; k < 60u; k++) {
            uint32_t pick = rnd() % 8u;
            uint16_t n = (uint16_t)(pick < 5u ? 1u + rnd() % 400u : pick < 7u ? 1u + rnd() % 4095u : 1u + rnd() % 16383u);
            uint16_t cum = 0xFFFFu;
            int32_t t2;
            int c2;
            pepfap_err_t c1;
            if (rnd() % 10u == 0u) { /* garbage code values, including far outside [low, high] */
                ad.code = ra.code = (rnd() % 2u) ? rnd() : ra.low + rnd() % 70000u;
                garbage++;
            }
            if (ra.high <= 0xFFFFu && ra.low <= ra.code && ra.code <= ra.high && n <= 4095u &&
                !(ra.low == 0u && ra.high == 0xFFFFu))
                fast++;
            c1 = fba_arith_dec_uniform(&ad, &r, n, &cum);
            t2 = ref_target(&ra, n);
            compared++;
            if (t2 < 0) {
                assert_int_equal(c1, PEPFAP_ERR_SYMBOL);
                same_state(&ad, &r, &ra, &rr);
                break;
            }
            assert_int_equal(cum, (uint16_t)t2);
            c2 = ref_consume(&ra, &rr, (uint32_t)t2 + 1u, (uint32_t)t2, n);
            assert_int_equal(c1, c2 == 0 ? PEPFAP_OK : PEPFAP_ERR_STUFFING);
            same_state(&ad, &r, &ra, &rr);
            if (c2 != 0) {
                stuffing++;
                break;
            }
            if (rr.short_read) {
                short_reads++;
                break;
            }
        }
    }
    assert_true(compared > 50000u);
    assert_true(fast > 30000u);
    assert_true(short_reads > 500u);
    assert_true(stuffing > 10u);
    assert_true(garbage > 1000u);
}

/* The longest renormalisations (16 coded bits: an interval of length 1, low == code == high,
 * and the one-symbol uniform model, which keeps it) after every zero run 0..22, over zeros, ones
 * and stuffing patterns, at every bit offset and with the data ending at every point around the
 * 16 + 8 bits the byte-wise loop of renorm16() needs: its boundaries (zero run <= 6, 24 bits
 * there) and the general loop beyond them must agree with the model, stuffing errors included. */
static void longest_renormalisations_at_every_zero_run(void **state)
{
    static const uint8_t patterns[][6] = {{0, 0, 0, 0, 0, 0},       {0, 0, 0x01, 0, 0, 0},
                                          {0, 0x02, 0, 0, 0, 0},    {0xFF, 0xFF, 0xFF, 0xFF, 0, 0},
                                          {0, 0, 0x80, 0x40, 0, 0}, {0x00, 0x01, 0xFF, 0x00, 0x00, 0x01}};
    unsigned p, z, off, nb, errors = 0, shorts = 0, fine = 0;
    uint16_t x;
    (void)state;
    for (p = 0; p < sizeof patterns / sizeof patterns[0]; p++)
        for (z = 0; z <= 22u; z++)
            for (off = 0; off < 8u; off++)
                for (nb = 1; nb <= 6u; nb++)
                    for (x = 0x0123u; x != 0u && x < 0xF000u; x = (uint16_t)(x + 0x3C71u)) {
                        fba_bitr_t r;
                        ref_bitr_t rr;
                        fba_arith_dec_t ad;
                        ref_ad_t ra;
                        uint16_t cum = 0xFFFFu;
                        pepfap_err_t c1;
                        int c2;
                        fba_bitr_init(&r, patterns[p], nb, off);
                        r.zero_run = (uint8_t)z;
                        rr.data = patterns[p], rr.end = nb * 8u, rr.pos = off, rr.short_read = 0, rr.zero_run = z;
                        ad.low = ad.high = ad.code = x;
                        ra.low = ra.high = ra.code = x;
                        c1 = fba_arith_dec_uniform(&ad, &r, 1u, &cum);
                        assert_int_equal(cum, 0);
                        c2 = ref_consume(&ra, &rr, 1u, 0u, 1u);
                        assert_int_equal(c1, c2 == 0 ? PEPFAP_OK : PEPFAP_ERR_STUFFING);
                        same_state(&ad, &r, &ra, &rr);
                        if (c2 != 0)
                            errors++;
                        else if (rr.short_read)
                            shorts++;
                        else
                            fine++;
                    }
    assert_true(errors > 100u);
    assert_true(shorts > 100u);
    assert_true(fine > 1000u);
}

/* The reciprocal division of the small uniform ranges: every 16-bit x for every n in 2..255. */
static void small_divisions_are_exact(void **state)
{
    unsigned n;
    uint32_t x;
    (void)state;
    for (n = 2; n < 256u; n++)
        for (x = 0; x < 65536u; x++) {
            uint16_t rem = 0xFFFFu, q = fba_arith_dec_divmod_small((uint16_t)x, (uint8_t)n, &rem);
            if (q != x / n || rem != x % n)
                fail_msg("%lu / %u: %u rem %u", (unsigned long)x, n, q, rem);
        }
}

/* One uniform symbol of n at low / high / code on buf from bit pos (zero run z) against the
 * plain formulas: cum, result, registers, position and flags; fast: by fba_fast_uniform() where
 * it takes it (else fba_arith_dec_uniform(), as the low-level segment does). */
static void one_uniform(const uint8_t *buf, uint32_t nbytes, uint32_t pos, unsigned z, uint32_t low,
                        uint32_t high, uint32_t code, uint16_t n, int fast)
{
    fba_bitr_t r;
    ref_bitr_t rr;
    fba_arith_dec_t ad;
    ref_ad_t ra;
    uint16_t cum = 0xFFFFu;
    int32_t t2;
    int c2;
    pepfap_err_t c1;
    fba_bitr_init(&r, buf, nbytes, pos);
    r.zero_run = (uint8_t)z;
    rr.data = buf, rr.end = nbytes * 8u, rr.pos = pos, rr.short_read = 0, rr.zero_run = z;
    ad.low = ra.low = low, ad.high = ra.high = high, ad.code = ra.code = code;
    if (fast) { /* fba_fast_uniform() where it takes the symbol */
        fba_fast_ad_t f;
        c1 = PEPFAP_OK;
        if (n >= 2u && n <= 4095u && fba_fast_start(&f, &ad, &r) && fba_fast_ready(&f) &&
            (cum = fba_fast_uniform(&f, n)) != 0xFFFFu)
            fba_fast_end(&f, &ad, &r);
        else
            c1 = fba_arith_dec_uniform(&ad, &r, n, &cum);
    } else {
        c1 = fba_arith_dec_uniform(&ad, &r, n, &cum);
    }
    t2 = ref_target(&ra, n);
    if (t2 < 0) {
        assert_int_equal(c1, PEPFAP_ERR_SYMBOL);
        return;
    }
    if (cum != (uint16_t)t2)
        fail_msg("n %u low %lu high %lu code %lu: cum %u, plain %ld", n, (unsigned long)low, (unsigned long)high,
                 (unsigned long)code, cum, (long)t2);
    c2 = ref_consume(&ra, &rr, (uint32_t)t2 + 1u, (uint32_t)t2, n);
    assert_int_equal(c1, c2 == 0 ? PEPFAP_OK : PEPFAP_ERR_STUFFING);
    same_state(&ad, &r, &ra, &rr);
}

/* The byte-sized uniform ranges (n = 2..255, fba_fast_uniform() in fba_arith_dec.c: the demo
 * link's intra symbols; at random codes also fba_arith_dec_uniform()) at every interval length a decoder holds between symbols (16385..65535
 * after a renormalisation, 65536 after a reset) for every n, at code = low, code = high and a
 * random code in between; the short lengths 1..16384 and stuffing (zero runs up to 22, data
 * ending early) at random. */
static void small_uniform_ranges_at_every_length(void **state)
{
    uint8_t buf[8];
    uint32_t len;
    unsigned n;
    (void)state;
    for (n = 2; n < 256u; n++) {
        size_t i;
        for (i = 0; i < sizeof buf; i++)
            buf[i] = (uint8_t)rnd();
        for (len = 16385u; len <= 65536u; len++) {
            uint32_t low = rnd() % (65537u - len), high = low + len - 1u, pos = rnd() % 8u;
            one_uniform(buf, sizeof buf, pos, 0, low, high, low, (uint16_t)n, 1);
            one_uniform(buf, sizeof buf, pos, 0, low, high, high, (uint16_t)n, 1);
            one_uniform(buf, sizeof buf, pos, rnd() % 7u, low, high, low + rnd() % len, (uint16_t)n, (int)(len & 1u));
        }
        for (len = 1; len <= 16384u; len += 1u + rnd() % 16u) {
            uint32_t low = rnd() % (65537u - len), nb = 1u + rnd() % sizeof buf;
            fill(buf, sizeof buf);
            one_uniform(buf, nb, rnd() % 16u, rnd() % 23u, low, low + len - 1u, low + rnd() % len, (uint16_t)n, 1);
        }
    }
}

/* The ranges of 256..4095 levels (fba_fast_uniform() through narrow_k(), and
 * fba_arith_dec_uniform() through uniform_k(): the intra ranges of fap_quant 1..7, e.g. the
 * xface files') at every interval length a decoder holds (16385..65536) for n sampled over the
 * whole span (every 31st n, with the powers of 2 and their neighbours, where k changes), at
 * code = low, code = high and a random code; for every other n 256..4095 the lengths 16385 and
 * 65536 and 18 around multiples of n (where divmod(length, n) wraps), and a few random lengths
 * with stuffing and data ending early. */
/* One length of large_uniform_ranges_at_every_length(): code = low, code = high, a random code. */
static void large_at(const uint8_t *buf, size_t nbuf, uint32_t len, unsigned n)
{
    uint32_t low = rnd() % (65537u - len), high = low + len - 1u, pos = rnd() % 8u;
    one_uniform(buf, (uint32_t)nbuf, pos, 0, low, high, low, (uint16_t)n, 1);
    one_uniform(buf, (uint32_t)nbuf, pos, 0, low, high, high, (uint16_t)n, 1);
    one_uniform(buf, (uint32_t)nbuf, pos, rnd() % 7u, low, high, low + rnd() % len, (uint16_t)n, (int)(len & 1u));
}

static void large_uniform_ranges_at_every_length(void **state)
{
    uint8_t buf[8];
    uint32_t len;
    unsigned n, i;
    (void)state;
    for (n = 256; n < 4096u; n++) {
        int every = n % 31u == 0u || ((n & (n - 1u)) == 0u) || (((n + 1u) & n) == 0u) || (((n - 1u) & (n - 2u)) == 0u);
        for (i = 0; i < sizeof buf; i++)
            buf[i] = (uint8_t)rnd();
        if (every) {
            for (len = 16385u; len <= 65536u; len++)
                large_at(buf, sizeof buf, len, n);
        } else { /* the edges, and around multiples of n (b = 0 and b = n - 1 in divmod(length, n)) */
            large_at(buf, sizeof buf, 16385u, n);
            large_at(buf, sizeof buf, 65536u, n);
            for (i = 0; i < 6u; i++) {
                uint32_t j = 16385u / n + 1u + rnd() % (65535u / n - 16385u / n);
                large_at(buf, sizeof buf, j * n - 1u, n);
                large_at(buf, sizeof buf, j * n, n);
                large_at(buf, sizeof buf, j * n + 1u, n);
            }
        }
        for (i = 0; i < 8u; i++) { /* stuffing, data ending early */
            uint32_t nb = 1u + rnd() % sizeof buf, low;
            len = 16385u + rnd() % 49152u;
            low = rnd() % (65537u - len);
            fill(buf, sizeof buf);
            one_uniform(buf, nb, rnd() % 16u, rnd() % 23u, low, low + len - 1u, low + rnd() % len, (uint16_t)n,
                        (int)(i & 1u));
        }
    }
}

/* Runs of fba_fast_uniform() (the low-level segment's intra loop) from a reset decoder on random
 * data with zero runs, n = 2..255 or 2..4095, against the plain formulas after every symbol; where the run
 * may not go on (fba_fast_ready(): zero run above FBA_STUFF_RUN - 16, fewer than 24 bits left)
 * or where a symbol needs bits past the data (0xFFFF, nothing changed) a symbol through
 * fba_arith_dec_uniform(), and the run starts again. */
static void fast_runs_match_the_plain_formulas(void **state)
{
    uint8_t buf[64];
    unsigned run, k, fast = 0, slow = 0, long_runs = 0, short_runs = 0;
    (void)state;
    for (run = 0; run < 3000u; run++) {
        fba_bitr_t r;
        ref_bitr_t rr;
        fba_arith_dec_t ad;
        ref_ad_t ra;
        fba_fast_ad_t f;
        uint32_t nbytes = 3u + rnd() % (sizeof buf - 3u), pos = rnd() % 16u;
        int on;
        fill(buf, sizeof buf);
        if (run % 3u == 0u) /* long zero runs: the run must hand over to the stuffing filter */
            memset(buf + rnd() % 32u, 0, 4u + rnd() % 8u);
        fba_bitr_init(&r, buf, nbytes, pos);
        rr.data = buf, rr.end = nbytes * 8u, rr.pos = pos, rr.short_read = 0, rr.zero_run = 0;
        assert_int_equal(fba_arith_dec_reset(&ad, &r), PEPFAP_OK);
        ra.low = 0, ra.high = 65535u, ra.code = 0;
        for (k = 0; k < 16u; k++) {
            unsigned b;
            assert_int_equal(ref_coded(&rr, &b), 0);
            ra.code = (ra.code << 1) | b;
        }
        on = fba_fast_start(&f, &ad, &r);
        for (k = 0; k < 80u; k++) {
            uint16_t n = (uint16_t)(run & 1u ? 2u + rnd() % 254u : 2u + rnd() % 4094u), cum;
            int32_t t2 = ref_target(&ra, n);
            int c2;
            pepfap_err_t c1 = PEPFAP_OK;
            assert_true(t2 >= 0);
            int was_fast = on && fba_fast_ready(&f);
            if (was_fast) { /* the run goes on; its state is compared through a copy */
                fba_fast_ad_t before = f;
                cum = fba_fast_uniform(&f, n);
                if (cum == 0xFFFFu) { /* short of bits: nothing changed, the general path */
                    assert_memory_equal(&before, &f, sizeof f);
                    was_fast = 0;
                    short_runs++;
                } else {
                    fba_fast_end(&f, &ad, &r);
                    fast++;
                }
            }
            if (!was_fast) {
                if (on)
                    fba_fast_end(&f, &ad, &r);
                c1 = fba_arith_dec_uniform(&ad, &r, n, &cum);
                slow++;
            }
            assert_int_equal(cum, (uint16_t)t2);
            c2 = ref_consume(&ra, &rr, (uint32_t)t2 + 1u, (uint32_t)t2, n);
            assert_int_equal(c1, c2 == 0 ? PEPFAP_OK : PEPFAP_ERR_STUFFING);
            same_state(&ad, &r, &ra, &rr);
            if (c2 != 0 || rr.short_read)
                break;
            if (!was_fast)
                on = fba_fast_start(&f, &ad, &r);
        }
        if (k >= 20u)
            long_runs++;
    }
    assert_true(fast > 20000u);
    assert_true(slow > 1000u);
    assert_true(short_runs > 500u);
    assert_true(long_runs > 1000u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(chains_from_reset_match_the_plain_formulas),
        cmocka_unit_test(uniform_symbols_match_the_plain_formulas),
        cmocka_unit_test(longest_renormalisations_at_every_zero_run),
        cmocka_unit_test(small_divisions_are_exact),
        cmocka_unit_test(small_uniform_ranges_at_every_length),
        cmocka_unit_test(large_uniform_ranges_at_every_length),
        cmocka_unit_test(fast_runs_match_the_plain_formulas),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
