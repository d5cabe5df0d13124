/* SPDX-License-Identifier: Zlib */
/* The speed-ups of the FBA encoder core (bit writer, arithmetic coder, quantiser, ranges, CRC)
 * must not change a single bit. Each fast routine is checked here against the plain formula it
 * replaced (the straightforward code from before, kept below as the reference), exhaustively
 * where the domain is small and on a dense grid / a pseudo-random sweep elsewhere. The golden
 * streams (test_fba_enc.c) and round trips (test_fba_roundtrip.c) check the whole encoder. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>

#include "../src/fba_internal.h"
#include "../src/pepfap_tables.h"

/* ---- the reference formulas -------------------------------------------------------------- */
static uint16_t ref_crc16_byte(uint16_t crc, uint8_t byte)
{
    unsigned i;
    crc = (uint16_t)(crc ^ (uint16_t)((uint16_t)byte << 8));
    for (i = 0; i < 8u; i++)
        crc = (uint16_t)((crc & 0x8000u) ? ((unsigned)crc << 1) ^ 0x1021u : (unsigned)crc << 1);
    return crc;
}

static int32_t ref_quant(int32_t x, uint32_t step)
{
    uint32_t mag, half, level;
    if (step == 0u)
        return x;
    mag = x < 0 ? 0u - (uint32_t)x : (uint32_t)x;
    half = step / 2u;
    if (mag <= half)
        return 0;
    level = mag / step + ((mag % step) + half) / step;
    if (level > 0x7FFFFFFFul)
        level = 0x7FFFFFFFul;
    return x < 0 ? -(int32_t)level : (int32_t)level;
}

static int32_t ref_dequant(int32_t level, uint32_t step)
{
    uint32_t mag, limit;
    if (step == 0u)
        return level;
    mag = level < 0 ? 0u - (uint32_t)level : (uint32_t)level;
    limit = 0x7FFFFFFFul / step;
    if (mag > limit)
        return level < 0 ? -0x7FFFFFFFl - 1 : 0x7FFFFFFFl;
    return level < 0 ? -(int32_t)(mag * step) : (int32_t)(mag * step);
}

static unsigned ref_range_v_ceil(uint32_t magnitude)
{
    uint32_t v = (magnitude + (FBA_RANGE_DELTA - 1u)) / FBA_RANGE_DELTA;
    return magnitude > FBA_RANGE_V_MAX * FBA_RANGE_DELTA ? FBA_RANGE_V_MAX : (unsigned)v;
}

/* The arithmetic coder of spec 6.2 with 32-bit registers and library divisions, writing through
 * the bit writer one coded bit at a time. */
typedef struct {
    uint32_t low, high, pending;
} ref_ae_t;

static void ref_emit(ref_ae_t *ae, fba_bitw_t *w, unsigned bit)
{
    fba_bitw_coded(w, bit);
    while (ae->pending > 0u) {
        fba_bitw_coded(w, bit ^ 1u);
        ae->pending--;
    }
}

static void ref_symbol(ref_ae_t *ae, fba_bitw_t *w, const fba_model_t *m, uint16_t s)
{
    uint32_t length = ae->high - ae->low + 1u;
    uint32_t total = fba_model_total(m);
    uint32_t c_hi = fba_model_cumul(m, s), c_lo = fba_model_cumul(m, (uint16_t)(s + 1u));
    ae->high = ae->low + (length * c_hi) / total - 1u;
    ae->low = ae->low + (length * c_lo) / total;
    for (;;) {
        if (ae->high < FBA_Q2) {
            ref_emit(ae, w, 0u);
        } else if (ae->low >= FBA_Q2) {
            ref_emit(ae, w, 1u);
            ae->low -= FBA_Q2;
            ae->high -= FBA_Q2;
        } else if (ae->low >= FBA_Q1 && ae->high < FBA_Q3) {
            ae->pending++;
            ae->low -= FBA_Q1;
            ae->high -= FBA_Q1;
        } else {
            break;
        }
        ae->low = 2u * ae->low;
        ae->high = 2u * ae->high + 1u;
    }
}

static void ref_flush(ref_ae_t *ae, fba_bitw_t *w)
{
    ae->pending++;
    ref_emit(ae, w, ae->low < FBA_Q1 ? 0u : 1u);
    fba_bitw_segment_end(w, 0);
}

/* The bit writer from before (one call per bit, the bit placed by a variable shift), on its
 * own copy of the state: what fba_bitw_coded_bits() must reproduce. */
typedef struct {
    uint8_t out[4096];
    size_t len;
    uint16_t crc;
    uint8_t crc_on, acc, nacc, zero_run, watch, hazard, tag, hazard_tag;
} ref_w_t;

static void ref_put(ref_w_t *w, unsigned bit)
{
    bit &= 1u;
    if (w->watch) {
        if (bit) {
            w->watch = 0;
        } else if (--w->watch == 0u && !w->hazard) {
            w->hazard = 1;
            w->hazard_tag = w->tag;
        }
    }
    w->acc = (uint8_t)(w->acc | (bit << (7u - w->nacc)));
    w->nacc++;
    if (w->nacc == 8u) {
        w->out[w->len] = w->acc;
        if (w->crc_on)
            w->crc = ref_crc16_byte(w->crc, w->acc);
        w->len++;
        w->acc = 0;
        w->nacc = 0;
    }
}

static void ref_coded(ref_w_t *w, unsigned bit)
{
    if (w->zero_run == FBA_STUFF_RUN) {
        ref_put(w, 1u);
        w->zero_run = 0;
    }
    ref_put(w, bit);
    w->zero_run = (uint8_t)((bit & 1u) ? 0u : w->zero_run + 1u);
}

/* The plain model reset and update (spec 7): cumul[k] = n - k; halve at total 16383, freq by freq
 * ((f + 1) / 2), before the increment; then cumul[0..s] += 1. */
static void ref_model_reset(uint16_t *cumul, uint16_t n)
{
    uint16_t k;
    for (k = 0; k < n; k++)
        cumul[k] = (uint16_t)(n - k);
}

static void ref_model_update(uint16_t *cumul, uint16_t n, uint16_t s)
{
    static uint16_t freq[FBA_MODEL_MAX_SYMBOLS];
    uint16_t k, sum = 0;
    if (s >= n)
        return;
    if (cumul[0] == FBA_MAX_FREQ) {
        for (k = 0; k < n; k++)
            freq[k] = (uint16_t)(cumul[k] - (k + 1u < n ? cumul[k + 1u] : 0u));
        for (k = n; k-- > 0u;) {
            sum = (uint16_t)(sum + (freq[k] + 1u) / 2u);
            cumul[k] = sum;
        }
    }
    for (k = 0; k <= s; k++)
        cumul[k]++;
}

static uint32_t rng_state = 12345u;
static uint32_t rnd(void) /* LCG (Numerical Recipes constants): reproducible, no libc rand */
{
    rng_state = rng_state * 1664525u + 1013904223u;
    return rng_state >> 8;
}

/* ---- the checks -------------------------------------------------------------------------- */
static void crc_table_matches_bitwise(void **state)
{
    uint32_t crc;
    unsigned b;
    (void)state;
    for (crc = 0; crc <= 0xFFFFu; crc += 7u) /* every byte with 9363 CRC states */
        for (b = 0; b < 256u; b++)
            assert_int_equal(fba_crc16_byte((uint16_t)crc, (uint8_t)b),
                             ref_crc16_byte((uint16_t)crc, (uint8_t)b));
}

static void range_ceil_matches_division(void **state)
{
    uint32_t m;
    (void)state;
    for (m = 0; m <= 70000u; m++) /* exhaustive through the 16-bit domain and past the clamp */
        assert_int_equal(fba_range_v_ceil(m), ref_range_v_ceil(m));
    assert_int_equal(fba_range_v_ceil(0xFFFFFFFFul), ref_range_v_ceil(0xFFFFFFFFul));
}

static void quant_dequant_match_reference(void **state)
{
    static const uint32_t steps[] = {0, 1, 2, 3, 4, 7, 31, 60, 128, 170, 255, 256, 512, 5270,
                                     15872, 0x7FFF, 0x8000, 0xFFFF, 0x10000, 0x12345, 0x7FFFFFFF,
                                     0x80000000ul, 0xFFFFFFFFul};
    size_t k;
    int32_t x;
    unsigned n;
    (void)state;
    for (k = 0; k < sizeof steps / sizeof steps[0]; k++) {
        for (x = -70000; x <= 70000; x++) {
            assert_int_equal(fba_quant(x, steps[k]), ref_quant(x, steps[k]));
            assert_int_equal(fba_dequant(x, steps[k]), ref_dequant(x, steps[k]));
        }
        for (x = -40000000; x <= 40000000; x += 1237) { /* quotients of 16 bits and a few more */
            assert_int_equal(fba_quant(x, steps[k]), ref_quant(x, steps[k]));
            assert_int_equal(fba_dequant(x, steps[k]), ref_dequant(x, steps[k]));
        }
        for (n = 0; n < 20000u; n++) {
            x = (int32_t)(rnd() ^ (rnd() << 24));
            assert_int_equal(fba_quant(x, steps[k]), ref_quant(x, steps[k]));
            assert_int_equal(fba_dequant(x, steps[k]), ref_dequant(x, steps[k]));
        }
        assert_int_equal(fba_quant(INT32_MIN, steps[k]), ref_quant(INT32_MIN, steps[k]));
        assert_int_equal(fba_quant(INT32_MAX, steps[k]), ref_quant(INT32_MAX, steps[k]));
        assert_int_equal(fba_dequant(INT32_MIN, steps[k]), ref_dequant(INT32_MIN, steps[k]));
        assert_int_equal(fba_dequant(INT32_MAX, steps[k]), ref_dequant(INT32_MAX, steps[k]));
    }
}

static void group_mask_type_matches_count(void **state)
{
    uint8_t mask[PEPFAP_MASK_BYTES];
    unsigned trial, g, i, k, set, size, expect;
    (void)state;
    for (trial = 0; trial < 3000u; trial++) {
        for (k = 0; k < PEPFAP_MASK_BYTES; k++) /* sparse, dense, full and empty masks */
            mask[k] = (uint8_t)(trial % 4u == 0u ? 0xFFu : trial % 4u == 1u ? 0u
                                : trial % 4u == 2u ? rnd() : rnd() & rnd() & rnd());
        for (g = 1; g <= PEPFAP_NUM_FAP_GROUPS; g++) {
            set = 0;
            for (i = fba_group_first(g - 1u); i < fba_group_first(g); i++)
                set += (unsigned)(mask[i / 8u] >> (i % 8u)) & 1u;
            size = fba_group_first(g) - fba_group_first(g - 1u);
            expect = set == 0u ? 0u : set == size ? 3u : 1u;
            assert_int_equal(fba_group_mask_type(mask, g), expect);
        }
    }
}

/* The coder under test (writing to a) and the reference (to b) at a segment start. */
static void start_pair(fba_bitw_t *wa, fba_bitw_t *wb, uint8_t *a, uint8_t *b, size_t cap,
                       fba_arith_enc_t *ae, ref_ae_t *re)
{
    fba_bitw_init(wa, a, cap, 0, 0, 0);
    fba_bitw_init(wb, b, cap, 0, 0, 0);
    fba_arith_enc_start(ae, wa);
    re->low = 0;
    re->high = FBA_TOP;
    re->pending = 0;
    fba_bitw_segment_start(wb);
}

/* Both flushed: the same bytes and the same partial byte, nothing dropped. */
static void finish_pair(fba_bitw_t *wa, fba_bitw_t *wb, const uint8_t *a, const uint8_t *b,
                        fba_arith_enc_t *ae, ref_ae_t *re)
{
    fba_arith_enc_flush(ae, wa, 0);
    ref_flush(re, wb);
    assert_false(wa->overflow);
    assert_int_equal(wa->len, wb->len);
    assert_memory_equal(a, b, wa->len);
    assert_int_equal(wa->nacc, wb->nacc);
    assert_int_equal(wa->acc, wb->acc);
}

/* Random symbol runs through the encoder and the reference: same bytes, same partial byte,
 * same look-ahead state; uniform models of every intra size class and dense models with
 * totals up to the 16383 limit. */
static void arith_coder_matches_reference(void **state)
{
    enum { CAP = 4096, NSYM = 200 };
    static uint8_t a[CAP], b[CAP];
    static uint16_t cumul[FBA_MODEL_MAX_SYMBOLS];
    unsigned trial, k;
    (void)state;
    for (trial = 0; trial < 600u; trial++) {
        fba_bitw_t wa, wb;
        fba_arith_enc_t ae;
        ref_ae_t re;
        fba_model_t m;
        uint16_t n = (uint16_t)(1u + rnd() % (trial % 3u == 0u ? 8u : FBA_MODEL_MAX_SYMBOLS));
        int dense = trial % 2u == 1u;
        if (dense) { /* random frequencies 1..f, total <= 16383, through the model's own updates */
            uint32_t f = 1u + rnd() % (16383u / n), total = 0, u;
            fba_model_bind(&m, cumul, n);
            for (k = n; k-- > 0u;) {
                uint32_t freq = 1u + rnd() % f;
                total += freq;
                for (u = 1; u < freq; u++)
                    fba_model_update(&m, (uint16_t)k);
            }
            assert_true(total <= 16383u);
            assert_int_equal(fba_model_total(&m), total);
        } else {
            fba_model_uniform(&m, n);
        }
        start_pair(&wa, &wb, a, b, CAP, &ae, &re);
        for (k = 0; k < NSYM; k++) {
            /* skewed choice: long runs of the first / last symbols give long pending runs and
             * long zero runs (the stuffing filter) */
            uint16_t s = (uint16_t)(k % 5u == 0u ? rnd() % n : (trial & 4u) ? n - 1u : 0u);
            fba_arith_enc_symbol(&ae, &wa, &m, s);
            ref_symbol(&re, &wb, &m, s);
            assert_int_equal(ae.low, re.low);
            assert_int_equal(ae.high, re.high);
            assert_int_equal(ae.pending, re.pending);
        }
        fba_arith_enc_flush(&ae, &wa, 0);
        ref_flush(&re, &wb);
        fba_bitw_raw_bits(&wa, 0x1u, 20); /* raw bits through an armed look-ahead window */
        fba_bitw_raw_bits(&wb, 0x1u, 20);
        assert_int_equal(wa.len, wb.len);
        assert_memory_equal(a, b, wa.len);
        assert_int_equal(wa.nacc, wb.nacc);
        assert_int_equal(wa.acc, wb.acc);
        assert_int_equal(wa.hazard, wb.hazard);
        assert_int_equal(fba_bitw_bits(&wa), fba_bitw_bits(&wb));
    }
}

/* fba_arith_enc_adaptive() with one reciprocal kept across the symbols (as the INTER encoder's
 * low-level segment keeps it): models of equal totals (the common case, the reciprocal reused),
 * of other totals (recomputed), each updated after its symbol so that totals move on, up to
 * the 16383 limit and through halvings; the interval after every symbol is the reference's
 * (spec 6.2 with library divisions), and so are the bytes. */
static void adaptive_coder_with_shared_reciprocal(void **state)
{
    enum { CAP = 8192, NMOD = 6, NSYM = 3000 };
    static uint8_t a[CAP], b[CAP];
    static uint16_t mem[NMOD][FBA_MODEL_MAX_SYMBOLS];
    unsigned trial, k, j;
    (void)state;
    for (trial = 0; trial < 40u; trial++) {
        fba_model_t m[NMOD];
        fba_bitw_t wa, wb;
        fba_arith_enc_t ae;
        fba_recip_t rc;
        ref_ae_t re;
        /* trial % 4 == 0: all models alike (one total per round); else sizes of their own */
        uint16_t n0 = (uint16_t)(1u + rnd() % (trial % 8u == 1u ? 6u : 400u));
        for (j = 0; j < NMOD; j++) {
            uint16_t n = trial % 4u == 0u ? n0 : (uint16_t)(1u + rnd() % FBA_MODEL_MAX_SYMBOLS);
            fba_model_bind(&m[j], mem[j], n);
            if (trial % 5u == 2u) /* near the halving: totals 16383 - a few */
                for (k = n; k < 16383u - 3u * NMOD; k++)
                    fba_model_update(&m[j], (uint16_t)(rnd() % n));
        }
        start_pair(&wa, &wb, a, b, CAP, &ae, &re);
        rc.total = 0;
        for (k = 0; k < NSYM; k++) {
            fba_model_t *mm = &m[k % NMOD];
            uint32_t r = rnd();
            /* mostly the middle symbol (an inter difference of 0) and its neighbours, the
             * ends, sometimes any */
            uint16_t s = (uint16_t)((r & 7u) == 0u ? (r >> 3) % mm->n
                                    : (r & 7u) == 1u ? 0u
                                    : (r & 7u) == 2u ? mm->n - 1u
                                                     : (mm->n / 2u + (r >> 3) % 3u) % mm->n);
            fba_arith_enc_adaptive(&ae, &wa, mm, s, &rc);
            ref_symbol(&re, &wb, mm, s);
            assert_int_equal(ae.low, re.low);
            assert_int_equal(ae.high, re.high);
            assert_int_equal(ae.pending, re.pending);
            if (k % NMOD == NMOD - 1u) /* a "frame" done: every model updated once */
                for (j = 0; j < NMOD; j++)
                    fba_model_update(&m[j], (uint16_t)(rnd() % m[j].n));
        }
        finish_pair(&wa, &wb, a, b, &ae, &re);
    }
}

/* fba_scale_preinv() (AVR: inline asm; here its C) against the plain quotient length * c / total,
 * for every total the models allow (1 .. 16383) normalised as fba_arith_enc_adaptive() does it
 * (d = total << shift with bit 15 set, c << shift), at the edges of length and c and at random
 * points between. */
static void scale_preinv_matches_division(void **state)
{
    uint32_t total;
    unsigned k, j, checks = 0;
    (void)state;
    for (total = 1; total <= 16383u; total++) {
        uint8_t shift = 0;
        uint16_t d, v;
        uint32_t lens[12], cs[6];
        while ((total << shift) < 0x8000u)
            shift++;
        d = (uint16_t)(total << shift);
        v = (uint16_t)(0xFFFFFFFFul / d - 0x10000ul);
        lens[0] = 1u;
        lens[1] = 2u;
        lens[2] = total > 1u ? total - 1u : 1u;
        lens[3] = total;
        lens[4] = total + 1u;
        lens[5] = 0x7FFFu;
        lens[6] = 0x8000u;
        lens[7] = 0xFFFFu;
        for (k = 8; k < 12u; k++)
            lens[k] = 1u + rnd() % 0xFFFFu;
        cs[0] = 0;
        cs[1] = 1u % total;
        cs[2] = total - 1u;
        for (k = 3; k < 6u; k++)
            cs[k] = rnd() % total;
        for (k = 0; k < 12u; k++)
            for (j = 0; j < 6u; j++, checks++)
                assert_int_equal(fba_scale_preinv((uint16_t)lens[k], (uint16_t)(cs[j] << shift), d, v),
                                 lens[k] * cs[j] / total);
    }
    assert_true(checks > 1000000u);
}

/* fba_arith_enc_adaptive_run() (the INTER encoder's low-level segment: all models of one size,
 * one after the other in one array, one symbol each per frame, then all updated) against the
 * reference symbol by symbol: the interval after every frame and the bytes at the end; model
 * sizes from 1 to the largest, skewed symbols (long pending and zero runs), totals up to the
 * 16383 limit and through halvings. */
static void adaptive_run_matches_reference(void **state)
{
    enum { CAP = 8192, NMOD = 8, NFRAMES = 300 };
    static uint8_t a[CAP], b[CAP];
    static uint16_t mem[NMOD * FBA_MODEL_MAX_SYMBOLS];
    unsigned trial, k, j;
    (void)state;
    for (trial = 0; trial < 40u; trial++) {
        uint16_t n = (uint16_t)(trial == 0u ? 1u : trial == 1u ? FBA_MODEL_MAX_SYMBOLS
                                : 1u + rnd() % (trial % 3u == 0u ? 8u : trial % 3u == 1u ? 400u : FBA_MODEL_MAX_SYMBOLS));
        uint16_t syms[NMOD];
        fba_model_t m[NMOD];
        fba_bitw_t wa, wb;
        fba_arith_enc_t ae;
        fba_recip_t rc;
        ref_ae_t re;
        for (j = 0; j < NMOD; j++) {
            fba_model_bind(&m[j], mem + j * n, n);
            if (trial % 5u == 2u) /* near the halving */
                for (k = n; k < 16383u - 20u; k++)
                    fba_model_update(&m[j], (uint16_t)(rnd() % n));
        }
        start_pair(&wa, &wb, a, b, CAP, &ae, &re);
        rc.total = 0;
        for (k = 0; k < NFRAMES && wb.len + 64u < CAP; k++) {
            for (j = 0; j < NMOD; j++) {
                uint32_t r = rnd();
                syms[j] = (uint16_t)((r & 7u) == 0u ? (r >> 3) % n
                                     : (r & 7u) == 1u ? 0u
                                     : (r & 7u) == 2u ? n - 1u
                                     : (trial & 8u) ? n / 2u : (n / 2u + (r >> 3) % 3u) % n);
                ref_symbol(&re, &wb, &m[j], syms[j]);
            }
            fba_arith_enc_adaptive_run(&ae, &wa, mem, n, syms, NMOD, &rc);
            assert_int_equal(ae.low, re.low);
            assert_int_equal(ae.high, re.high);
            assert_int_equal(ae.pending, re.pending);
            for (j = 0; j < NMOD; j++)
                fba_model_update(&m[j], syms[(j + k) % NMOD]);
        }
        finish_pair(&wa, &wb, a, b, &ae, &re);
    }
}

/* raw_bits writes aligned bytes whole when no window is open: the same bits as one at a time,
 * from every starting alignment, with and without a window and the CRC. */
static void raw_bits_match_single_bits(void **state)
{
    uint8_t a[64], b[64];
    unsigned trial, k;
    (void)state;
    for (trial = 0; trial < 4000u; trial++) {
        fba_bitw_t wa, wb;
        uint8_t nacc = (uint8_t)(trial % 8u), acc = (uint8_t)(rnd() & (0xFF00u >> nacc));
        uint8_t watch = (uint8_t)(trial % 3u == 0u ? 1u + rnd() % 13u : 0u);
        fba_bitw_init(&wa, a, sizeof a, acc, nacc, watch);
        fba_bitw_init(&wb, b, sizeof b, acc, nacc, watch);
        if (trial % 2u) {
            fba_bitw_crc_start(&wa);
            fba_bitw_crc_start(&wb);
        }
        for (k = 0; k < 10u; k++) {
            unsigned n = rnd() % 33u, i;
            uint32_t v = rnd() ^ (rnd() << 16);
            if (trial % 5u == 0u)
                v &= 0xFu; /* mostly zeros: trips an open window */
            fba_bitw_raw_bits(&wa, v, n);
            for (i = n; i-- > 0u;)
                fba_bitw_raw(&wb, (unsigned)(v >> i) & 1u);
        }
        assert_int_equal(wa.len, wb.len);
        assert_memory_equal(a, b, wa.len);
        assert_int_equal(wa.acc, wb.acc);
        assert_int_equal(wa.nacc, wb.nacc);
        assert_int_equal(wa.crc, wb.crc);
        assert_int_equal(wa.watch, wb.watch);
        assert_int_equal(wa.hazard, wb.hazard);
        assert_int_equal(fba_bitw_bits(&wa), fba_bitw_bits(&wb));
    }
}

/* Coded-bit runs (mostly zeros: stuffing every 22), pending follows, raw bits and segment ends
 * that arm the look-ahead window, from every alignment, with the CRC on and off. */
static void coded_bits_match_reference(void **state)
{
    static uint8_t a[4096];
    static ref_w_t r;
    unsigned trial, k;
    (void)state;
    for (trial = 0; trial < 3000u; trial++) {
        fba_bitw_t w;
        uint8_t nacc = (uint8_t)(trial % 8u), acc = (uint8_t)(rnd() & (0xFF00u >> nacc));
        uint8_t watch = (uint8_t)(trial % 4u == 0u ? 1u + rnd() % 13u : 0u);
        fba_bitw_init(&w, a, sizeof a, acc, nacc, watch);
        r.len = 0;
        r.crc = FBA_CRC_INIT;
        r.crc_on = 0;
        r.acc = nacc ? acc : 0u;
        r.nacc = nacc;
        r.zero_run = 0;
        r.watch = watch;
        r.hazard = 0;
        r.tag = FBA_TAG_PREVIOUS;
        r.hazard_tag = 0;
        if (trial % 2u) {
            fba_bitw_crc_start(&w);
            r.crc = FBA_CRC_INIT;
            r.crc_on = 1;
        }
        for (k = 0; k < 40u; k++) {
            unsigned what = rnd() % 8u, n, i;
            if (what < 5u) { /* a run of coded bits, maybe with pending opposites */
                uint16_t bits = (uint16_t)rnd();
                uint32_t follow = what == 0u ? rnd() % 30u : 0u;
                if (trial % 3u != 0u)
                    bits = (uint16_t)(bits & rnd() & rnd()); /* mostly zeros */
                n = 1u + rnd() % 16u;
                fba_bitw_coded_bits(&w, bits, n, follow);
                for (i = 0; i < n; i++) {
                    unsigned b = (unsigned)(bits >> (15u - i)) & 1u;
                    ref_coded(&r, b);
                    if (i == 0u)
                        for (; follow > 0u; follow--)
                            ref_coded(&r, b ^ 1u);
                }
            } else if (what == 5u) { /* raw bits, mostly zeros (they run through a window) */
                uint32_t v = rnd() & 0x7u;
                n = rnd() % 20u;
                fba_bitw_raw_bits(&w, v, n);
                for (i = n; i-- > 0u;)
                    ref_put(&r, (unsigned)(v >> i) & 1u);
            } else if (what == 6u) { /* segment end: arms the window like the encoder does */
                uint8_t tag = (uint8_t)(rnd() % 3u), z = r.zero_run;
                fba_bitw_segment_end(&w, tag);
                r.tag = tag;
                if (z >= FBA_STUFF_RUN) {
                    r.watch = 0;
                    if (!r.hazard) {
                        r.hazard = 1;
                        r.hazard_tag = tag;
                    }
                } else {
                    r.watch = (uint8_t)(z >= FBA_HAZARD_MIN_ZEROS ? FBA_STUFF_RUN - z : 0u);
                }
                r.zero_run = 0;
            } else { /* segment start */
                fba_bitw_segment_start(&w);
                r.zero_run = 0;
            }
            if (r.len > 3000u)
                break;
        }
        assert_int_equal(w.len, r.len);
        assert_memory_equal(a, r.out, r.len);
        assert_int_equal(w.acc, r.acc);
        assert_int_equal(w.nacc, r.nacc);
        assert_int_equal(w.next_bit, 0x80u >> r.nacc);
        assert_int_equal(w.zero_run, r.zero_run);
        assert_int_equal(w.watch, r.watch);
        assert_int_equal(w.hazard, r.hazard);
        assert_int_equal(w.hazard_tag, r.hazard_tag);
        assert_int_equal(w.crc, r.crc);
    }
}

/* fba_model_reset / fba_model_update (local pointer, two words a step) against the plain loops,
 * for odd and even n and s, through several halvings, with guard words past n untouched. */
/* The model's view (cumul, total, find) equals the plain table ref[0..n-1]; the words past
 * the model's n are untouched (0xBEEF). */
static void check_model(const fba_model_t *m, const uint16_t *ref, uint16_t n, const uint16_t *mem)
{
    uint16_t k, cum, lo, hi;
    for (k = 0; k < n; k++) {
        assert_int_equal(fba_model_cumul(m, k), ref[k]);
        /* the encoder's one-walk view: total, cumul[k], cumul[k + 1] */
        lo = hi = 0xDEADu;
        assert_int_equal(fba_model_interval(m, k, &lo, &hi), ref[0]);
        assert_int_equal(hi, ref[k]);
        assert_int_equal(lo, k + 1u < n ? ref[k + 1u] : 0u);
    }
    assert_int_equal(fba_model_cumul(m, n), 0);
    assert_int_equal(fba_model_total(m), ref[0]);
    for (cum = 0; cum < ref[0]; cum = (uint16_t)(cum + 1u + cum / 64u)) {
        uint16_t s = fba_model_find(m, cum);
        assert_true(s < n);
        assert_true((s + 1u < n ? ref[s + 1u] : 0u) <= cum && cum < ref[s]);
        /* the decoder's one-descent view: the same symbol and its bounds from the plain table */
        lo = hi = 0xDEADu;
        assert_int_equal(fba_model_find_interval(m, cum, &lo, &hi), s);
        assert_int_equal(hi, ref[s]);
        assert_int_equal(lo, s + 1u < n ? ref[s + 1u] : 0u);
    }
    /* a count at or past the total (no valid stream has one): symbol 0 and its bounds */
    lo = hi = 0xDEADu;
    assert_int_equal(fba_model_find_interval(m, ref[0], &lo, &hi), 0);
    assert_int_equal(hi, ref[0]);
    assert_int_equal(lo, n > 1u ? ref[1] : 0u);
    assert_int_equal(mem[n], 0xBEEFu);
    assert_int_equal(mem[n + 1u], 0xBEEFu);
}

static void model_sizes_match_reference(const uint16_t *sizes, unsigned count)
{
    static uint16_t mem[FBA_MODEL_MAX_SYMBOLS + 2u], ref[FBA_MODEL_MAX_SYMBOLS + 2u];
    unsigned t, k, u;
    for (t = 0; t < count; t++) {
        uint16_t n = sizes[t];
        fba_model_t m;
        for (k = 0; k < FBA_MODEL_MAX_SYMBOLS + 2u; k++)
            mem[k] = ref[k] = 0xBEEFu;
        fba_model_bind(&m, mem, n);
        ref_model_reset(ref, n);
        check_model(&m, ref, n, mem);
        for (u = 0; u < 40000u; u++) {
            /* mostly near the middle (small inter differences), sometimes anywhere, and s >= n */
            uint32_t r = rnd();
            uint16_t s = (uint16_t)((r & 3u) == 0u ? (r >> 2) % (n + 2u)
                                                    : (n / 2u + (r >> 2) % 5u) % n);
            fba_model_update(&m, s);
            ref_model_update(ref, n, s);
            if (u % 997u == 0u || u + 1u == 40000u)
                check_model(&m, ref, n, mem);
        }
        fba_model_reset(&m);
        ref_model_reset(ref, n);
        check_model(&m, ref, n, mem);
    }
}

static void model_update_matches_reference(void **state)
{
    static const uint16_t sizes[] = {1, 2, 3, 4, 121, 122, 241, FBA_MODEL_MAX_SYMBOLS};
    (void)state;
    model_sizes_match_reference(sizes, sizeof sizes / sizeof sizes[0]);
}

/* The encoder's inlined model steps (issue 11): its commit loop (fba_enc.c apply_ll_models())
 * adds with fba_fen_add() while no halving is due and calls fba_model_update() at total 16383;
 * its adaptive coder reads the bounds with fba_fen_interval(). Both against the plain table,
 * through several halvings, every symbol's bounds checked now and then. */
static void fen_inline_steps_match_reference(void **state)
{
    static const uint16_t sizes[] = {1, 2, 3, 121, 128, 129, FBA_MODEL_MAX_SYMBOLS};
    static uint16_t mem[FBA_MODEL_MAX_SYMBOLS + 2u], ref[FBA_MODEL_MAX_SYMBOLS + 2u];
    unsigned t, k, u, halvings;
    (void)state;
    for (t = 0; t < sizeof sizes / sizeof sizes[0]; t++) {
        uint16_t n = sizes[t], lo, hi;
        fba_model_t m;
        for (k = 0; k < FBA_MODEL_MAX_SYMBOLS + 2u; k++)
            mem[k] = ref[k] = 0xBEEFu;
        fba_model_bind(&m, mem, n);
        ref_model_reset(ref, n);
        halvings = 0;
        for (u = 0; u < 50000u; u++) {
            uint32_t r = rnd();
            uint16_t s = (uint16_t)((r & 3u) == 0u ? (r >> 2) % n : (n / 2u + (r >> 2) % 3u) % n);
            if (mem[n - 1u] != FBA_MAX_FREQ) {
                fba_fen_add(mem, n, s);
            } else {
                fba_model_update(&m, s);
                halvings++;
            }
            ref_model_update(ref, n, s);
            assert_int_equal(mem[n - 1u], ref[0]);
            /* the usual symbols every step, all of them now and then */
            for (k = (u % 4999u == 0u) ? 0u : s; k < n && (k == s || u % 4999u == 0u); k++) {
                assert_int_equal(fba_fen_interval(mem, n, (uint16_t)k, &lo, &hi), ref[0]);
                assert_int_equal(hi, ref[k]);
                assert_int_equal(lo, k + 1u < n ? ref[k + 1u] : 0u);
            }
        }
        assert_true(halvings >= 2u); /* 50000 updates pass 16383 at least twice */
        check_model(&m, ref, n, mem);
    }
}

/* The dense model keeps the total in its last word (fba_model.c): sizes where n is a power of
 * two (its tree node would cover all of them), one past it, and small ones, through halvings. */
static void model_total_word_matches_reference(void **state)
{
    static const uint16_t sizes[] = {5, 7, 8, 9, 16, 17, 128, 256, 2048, 2049};
    uint16_t n, cum, lo, hi;
    fba_model_t m;
    (void)state;
    model_sizes_match_reference(sizes, sizeof sizes / sizeof sizes[0]);
    /* uniform models (no storage): the closed form cumul[k] = n - k */
    for (n = 1; n < 300u; n = (uint16_t)(n + 7u)) {
        fba_model_uniform(&m, n);
        for (cum = 0; cum <= n; cum++) {
            uint16_t s = fba_model_find_interval(&m, cum, &lo, &hi);
            uint16_t want = cum < n ? (uint16_t)(n - 1u - cum) : 0u;
            assert_int_equal(s, want);
            assert_int_equal(hi, n - want);
            assert_int_equal(lo, want + 1u < n ? n - want - 1u : 0u);
            assert_int_equal(fba_model_interval(&m, want, &lo, &hi), n);
            assert_int_equal(hi, n - want);
            assert_int_equal(lo, n - want - 1u);
        }
    }
}

/* The INTER encoder keeps each FAP's reconstruction in levels and takes the new one from the
 * pass that wrote the frame (fba_enc.c, WS_RECON) instead of coding the frame a second time.
 * Checked here: sizing calls and too-small buffers with some other frame in between leave the
 * whole workspace as it was, and the stream written directly (buffer >= FRAME_BYTES_MAX) or
 * sized first (exact buffer) is the same as that of an encoder that only writes, byte for byte,
 * through random walks, big jumps (escapes to intra), intra periods and no start codes. */
static void random_fba_frame(pepfap_fap_frame_t *f, int32_t *walk, int jump)
{
    unsigned n;
    memset(f, 0, sizeof *f);
    for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
        if (n % 3u != 0u && n != 48u && n != 49u) /* 48, 49: qp 512 and 170 */
            continue;
        if (jump)
            walk[n - 1u] = (int32_t)(rnd() % 4001u) * 16 - 32000;
        else
            walk[n - 1u] += (int32_t)(rnd() % 121u) - 60;
        pepfap_fap_set(f, n, walk[n - 1u]);
    }
    f->mask[0] |= 3u; /* FAP 1 and 2 */
    f->viseme.select1 = (uint8_t)(rnd() % 15u);
    f->viseme.select2 = (uint8_t)(rnd() % 15u);
    f->viseme.blend = (uint8_t)(rnd() % 64u);
    f->expression.select1 = (uint8_t)(rnd() % 7u);
    f->expression.intensity1 = (uint8_t)(rnd() % 64u);
    f->expression.select2 = (uint8_t)(rnd() % 7u);
    f->expression.intensity2 = (uint8_t)(rnd() % 64u);
}

static void inter_stream_independent_of_sizing_and_buffers(void **state)
{
    static uint16_t wa[8000], wb[8000], wb_before[8000];
    static int32_t walk[PEPFAP_NUM_FAPS], other_walk[PEPFAP_NUM_FAPS];
    uint8_t oa[PEPFAP_FBA_END_BYTES_MAX], ob[PEPFAP_FBA_END_BYTES_MAX];
    unsigned flags, k, inter = 0, intra = 0;
    (void)state;
    for (flags = 0; flags < 2u; flags++) {
        pepfap_fba_config_t cfg;
        pepfap_fba_enc_t a, b, b_before;
        pepfap_fap_frame_t f, g;
        size_t la, lb, need;
        pepfap_err_t ra, rb;
        pepfap_fba_config_default(&cfg);
        cfg.flags = flags ? PEPFAP_FBA_START_CODES : 0u;
        cfg.intra_period = flags ? 25u : 40u;
        assert_int_equal(pepfap_fba_enc_init(&a, &cfg, wa, sizeof wa / sizeof wa[0]), PEPFAP_OK);
        assert_int_equal(pepfap_fba_enc_init(&b, &cfg, wb, sizeof wb / sizeof wb[0]), PEPFAP_OK);
        memset(walk, 0, sizeof walk);
        memset(other_walk, 0, sizeof other_walk);
        for (k = 0; k < 300u; k++) {
            random_fba_frame(&f, walk, rnd() % 29u == 0u);
            random_fba_frame(&g, other_walk, rnd() % 3u == 0u);
            ra = pepfap_fba_enc_frame(&a, &f, oa, sizeof oa, &la);
            /* b: another frame sized, then refused for a one-byte buffer: nothing changes */
            b_before = b;
            memcpy(wb_before, wb, sizeof wb);
            assert_true(pepfap_fba_enc_frame(&b, &g, NULL, 0, &need) >= 0);
            assert_true(need > 1u);
            assert_int_equal(pepfap_fba_enc_frame(&b, &g, ob, 1, &lb), PEPFAP_ERR_BUF_SMALL);
            assert_memory_equal(&b, &b_before, sizeof b);
            assert_memory_equal(wb, wb_before, sizeof wb);
            /* then f, half the time into an exact buffer (sized first), else directly */
            if (k & 1u) {
                assert_true(pepfap_fba_enc_frame(&b, &f, NULL, 0, &need) >= 0);
                rb = pepfap_fba_enc_frame(&b, &f, ob, need, &lb);
            } else {
                rb = pepfap_fba_enc_frame(&b, &f, ob, sizeof ob, &lb);
            }
            assert_int_equal(ra, rb);
            assert_true(ra >= 0);
            assert_int_equal(la, lb);
            assert_memory_equal(oa, ob, la);
            assert_int_equal(a.last_events, b.last_events);
            if (a.last_events & PEPFAP_FBA_EV_INTRA)
                intra++;
            else
                inter++;
        }
        assert_int_equal(pepfap_fba_enc_end(&a, oa, sizeof oa, &la), PEPFAP_OK);
        assert_int_equal(pepfap_fba_enc_end(&b, ob, sizeof ob, &lb), PEPFAP_OK);
        assert_int_equal(la, lb);
        assert_memory_equal(oa, ob, la);
    }
    assert_true(inter > 400u); /* mostly inter frames, and a fair number of intra ones */
    assert_true(intra > 30u);
}

/* ---- pep_to_fap(): the plain code it replaced (src/pep.c before issue 11) ------------------
 * 32 x 32 bit products with the operand clamps, coupling summed over every instance, every
 * FAP set through pepfap_fap_set() and the whole frame saturated with pepfap_fap_saturate():
 * the fast path (16-bit magnitudes, the generator's mask and saturation list, couplings run
 * by secondary) must give the same frame and the same return value for every input. */
static int32_t ref_q14_mul(int32_t a, int32_t b)
{
    uint32_t ma, mb, m;
    int neg = (a < 0) != (b < 0);
    a = a > 16384 ? 16384 : a < -16384 ? -16384 : a;
    b = b > 131071 ? 131071 : b < -131071 ? -131071 : b;
    ma = a < 0 ? (uint32_t)-a : (uint32_t)a;
    mb = b < 0 ? (uint32_t)-b : (uint32_t)b;
    m = (ma * mb + 8192u) >> 14;
    return neg ? -(int32_t)m : (int32_t)m;
}

static pepfap_q14_t ref_clamp_pep(int32_t v)
{
    return (pepfap_q14_t)(v > 16384 ? 16384 : v < -16384 ? -16384 : v);
}

static pepfap_q14_t *ref_inst(pepfap_pep_frame_t *f, unsigned i)
{
    return i < PEPFAP_NUM_PEPS ? &f->value[i] : &f->right[i - PEPFAP_NUM_PEPS];
}

static pepfap_err_t ref_couple(const pepfap_pep_frame_t *in, unsigned options, pepfap_pep_frame_t *out)
{
    pepfap_pep_frame_t user;
    pepfap_err_t ret = PEPFAP_OK;
    unsigned i, c, s;
    if (options & ~(unsigned)PEPFAP_DEFAULT_OPTIONS)
        return PEPFAP_ERR_ARG;
    for (i = 0; i < PEPFAP_NUM_PEPS; i++) {
        user.value[i] = ref_clamp_pep(in->value[i]);
        if (user.value[i] != in->value[i])
            ret = PEPFAP_CLAMPED;
    }
    for (i = 0; i < PEPFAP_NUM_SIDED_PEPS; i++) {
        user.right[i] = (options & PEPFAP_SYMMETRY) ? user.value[i] : ref_clamp_pep(in->right[i]);
        if (!(options & PEPFAP_SYMMETRY) && user.right[i] != in->right[i])
            ret = PEPFAP_CLAMPED;
    }
    *out = user;
    if (options & PEPFAP_COUPLING) {
        int32_t sum[PEPFAP_TAB_NUM_INST];
        for (i = 0; i < PEPFAP_TAB_NUM_INST; i++)
            sum[i] = *ref_inst(&user, i);
        for (c = 0; c < PEPFAP_TAB_NUM_COUPLINGS; c++) {
            unsigned pri = pepfap_tab_couple_primary[c], sec = pepfap_tab_couple_secondary[c];
            for (s = 0; s < (pri < PEPFAP_NUM_SIDED_PEPS ? 2u : 1u); s++) {
                unsigned off = s ? (unsigned)PEPFAP_NUM_PEPS : 0u;
                sum[sec + off] += ref_q14_mul(pepfap_tab_couple_coef[c], *ref_inst(&user, pri + off));
            }
        }
        for (i = 0; i < PEPFAP_TAB_NUM_INST; i++)
            *ref_inst(out, i) = ref_clamp_pep(sum[i]);
    }
    return ret;
}

static pepfap_err_t ref_pep_to_fap(const pepfap_pep_frame_t *pep, unsigned options, pepfap_fap_frame_t *out)
{
    pepfap_pep_frame_t c;
    pepfap_err_t ret = ref_couple(pep, options, &c);
    unsigned i, d;
    if (ret < 0)
        return ret;
    pepfap_fap_clear(out);
    for (i = 0; i < PEPFAP_TAB_NUM_INST; i++) {
        int32_t p = *ref_inst(&c, i), key;
        unsigned key_fap = pepfap_tab_key_fap[i];
        key = p >= 0 ? ref_q14_mul(p, pepfap_tab_key_plus[i]) : ref_q14_mul(-p, pepfap_tab_key_minus[i]);
        pepfap_fap_set(out, key_fap, out->value[key_fap - 1u] + key);
        for (d = pepfap_tab_dep_first[i]; d < pepfap_tab_dep_first[i + 1u]; d++) {
            unsigned f = pepfap_tab_dep_fap[d];
            int32_t alpha = key >= 0 ? pepfap_tab_dep_alpha_pos[d] : pepfap_tab_dep_alpha_neg[d];
            pepfap_fap_set(out, f, out->value[f - 1u] + ref_q14_mul(alpha, key));
        }
    }
    (void)pepfap_fap_saturate(out);
    return ret;
}

static void check_pep_frame(const pepfap_pep_frame_t *in, unsigned options)
{
    pepfap_fap_frame_t got, want;
    pepfap_pep_frame_t cgot, cwant, alias = *in;
    memset(&got, 0x5A, sizeof got);
    memset(&want, 0xA5, sizeof want);
    assert_int_equal(pep_to_fap(in, options, &got), ref_pep_to_fap(in, options, &want));
    if (options <= PEPFAP_DEFAULT_OPTIONS) {
        assert_memory_equal(got.value, want.value, sizeof got.value);
        assert_memory_equal(got.mask, want.mask, sizeof got.mask);
        assert_memory_equal(&got.viseme, &want.viseme, sizeof got.viseme);
        assert_memory_equal(&got.expression, &want.expression, sizeof got.expression);
        assert_int_equal(pepfap_pep_couple(in, options, &cgot), ref_couple(in, options, &cwant));
        assert_memory_equal(&cgot, &cwant, sizeof cgot);
        assert_int_equal(pepfap_pep_couple(&alias, options, &alias), ref_couple(in, options, &cwant));
        assert_memory_equal(&alias, &cwant, sizeof alias); /* in == out */
    }
}

static uint32_t pep_rng = 12345u;
static int16_t pep_random(void)
{
    static const int16_t edge[] = {0, 1, -1, 8191, 8192, -8192, 16383, -16383, 16384, -16384, 16385,
                                   -16385, 32767, -32768};
    pep_rng = pep_rng * 1103515245u + 12345u;
    if ((pep_rng >> 28) < 4u)
        return edge[(pep_rng >> 16) % (sizeof edge / sizeof edge[0])];
    return (int16_t)((int32_t)((pep_rng >> 8) % 40961u) - 20480);
}

static void pep_to_fap_matches_reference(void **state)
{
    pepfap_pep_frame_t in;
    unsigned i, k, o;
    (void)state;
    /* every PEP at +1 / -1 in every combination, both sides alike and the sides opposite */
    for (i = 0; i < 4096u; i++) {
        for (k = 0; k < PEPFAP_NUM_PEPS; k++)
            in.value[k] = ((i >> k) & 1u) ? -16384 : 16384;
        for (k = 0; k < PEPFAP_NUM_SIDED_PEPS; k++)
            in.right[k] = (i & 1u) ? in.value[k] : (pepfap_q14_t)-in.value[k];
        for (o = 0; o <= PEPFAP_DEFAULT_OPTIONS; o++)
            check_pep_frame(&in, o);
    }
    /* random and edge values, every option set, and a bad option */
    for (i = 0; i < 20000u; i++) {
        for (k = 0; k < PEPFAP_NUM_PEPS; k++)
            in.value[k] = pep_random();
        for (k = 0; k < PEPFAP_NUM_SIDED_PEPS; k++)
            in.right[k] = pep_random();
        check_pep_frame(&in, i % 5u == 4u ? 8u : i % 4u);
    }
}

static void q14_mul_matches_reference(void **state)
{
    int32_t a, b;
    static const int32_t wide[] = {INT32_MIN, -131072, -131071, -65537, -65536, -65535, 65535,
                                   65536, 65537, 131071, 131072, INT32_MAX};
    unsigned k;
    (void)state;
    for (a = -16400; a <= 16400; a += 7)
        for (b = -140000; b <= 140000; b += 997)
            assert_int_equal(pepfap_q14_mul(a, b), ref_q14_mul(a, b));
    for (a = -16384; a <= 16384; a++)
        for (k = 0; k < sizeof wide / sizeof wide[0]; k++) {
            assert_int_equal(pepfap_q14_mul(a, wide[k]), ref_q14_mul(a, wide[k]));
            assert_int_equal(pepfap_q14_mul(wide[k], a), ref_q14_mul(wide[k], a));
        }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(crc_table_matches_bitwise),
        cmocka_unit_test(pep_to_fap_matches_reference),
        cmocka_unit_test(q14_mul_matches_reference),
        cmocka_unit_test(range_ceil_matches_division),
        cmocka_unit_test(quant_dequant_match_reference),
        cmocka_unit_test(group_mask_type_matches_count),
        cmocka_unit_test(arith_coder_matches_reference),
        cmocka_unit_test(raw_bits_match_single_bits),
        cmocka_unit_test(coded_bits_match_reference),
        cmocka_unit_test(model_update_matches_reference),
        cmocka_unit_test(inter_stream_independent_of_sizing_and_buffers),
        cmocka_unit_test(model_total_word_matches_reference),
        cmocka_unit_test(adaptive_coder_with_shared_reciprocal),
        cmocka_unit_test(scale_preinv_matches_division),
        cmocka_unit_test(adaptive_run_matches_reference),
        cmocka_unit_test(fen_inline_steps_match_reference),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
