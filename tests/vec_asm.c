/* SPDX-License-Identifier: Zlib */
/*
 * The inline-asm arithmetic primitives of the codec on their own (make test-avr: ATmega1284P
 * under simavr, the AVR assembly; make test-cross: host, i686, s390x, their plain C), each against
 * the plain 32-bit product or libgcc's division, which share no code with them:
 *   fba_mulhi16()                 (fba_dec_internal.h) the top half of a 16 x 16-bit product;
 *   fba_arith_dec_divmod_small()  (fba_arith_dec.c) x / n, x % n for n 2..255 by reciprocal;
 *   fba_scale_preinv()            (fba_internal.h) floor(length * c / total) by a reciprocal,
 *                                 d, v normalised as fba_arith_enc_adaptive() does it;
 *   fba_fast_uniform(), n 129..255 (fba_arith_dec.c: div8_steps(), fast_renorm()) against the
 *                                 general decoder (fba_arith_dec_target() / _consume());
 *   link_settle()                 (fba_link_internal.h) the link encoder's renormalisation and
 *                                 bit writer against its plain C, link_settle_c(), one bit at a
 *                                 time as spec 6.2 / 6.4 write it: every field and stored byte.
 *   fba_fast_uniform(), n 256..4095 (div_steps(), odd and even step counts) against the plain
 *                                 32-bit formulas of spec 6.5.
 * The streams of vec_fba / vec_fbadec / vec_link prove the asm inside the coders; this proves the
 * rare branches too: the cases below marked "q1 one too low" take fba_scale_preinv()'s last
 * correction (found by a host search over 3.3 million random arguments: 1,504 took it).
 */
#include <stdint.h>

#include "../src/fba_dec_internal.h"
#include "../src/fba_link_internal.h"
#include "vec.h"

static uint32_t rng = 12345u;
static uint16_t next16(void)
{
    rng = rng * 1664525u + 1013904223u;
    return (uint16_t)(rng >> 12);
}

static const uint16_t edges[] = {0u, 1u, 2u, 3u, 0x7Fu, 0x80u, 0xFFu, 0x100u, 0x101u, 0x3FFFu,
                                 0x4000u, 0x7FFFu, 0x8000u, 0x8001u, 0xFFFEu, 0xFFFFu};
#define NEDGES (sizeof edges / sizeof edges[0])

static void mulhi16(void)
{
    unsigned i, j, bad = 0, k;
    for (i = 0; i < NEDGES; i++)
        for (j = 0; j < NEDGES; j++)
            if (fba_mulhi16(edges[i], edges[j]) != (uint16_t)(((uint32_t)edges[i] * edges[j]) >> 16))
                bad++;
    for (k = 0; k < 4000u; k++) {
        uint16_t a = next16(), b = next16();
        if (fba_mulhi16(a, b) != (uint16_t)(((uint32_t)a * b) >> 16))
            bad++;
    }
    VEC_EQ(bad, 0, "fba_mulhi16: products unlike (a * b) >> 16");
}

static void divmod_small(void)
{
    unsigned n, i, bad = 0;
    for (n = 2; n <= 255u; n++)
        for (i = 0; i < NEDGES + 24u; i++) {
            uint16_t x = i < NEDGES ? edges[i] : next16(), rem = 0xFFFFu;
            uint16_t q = fba_arith_dec_divmod_small(x, (uint8_t)n, &rem);
            if (q != (uint16_t)(x / n) || rem != (uint16_t)(x % n))
                bad++;
        }
    VEC_EQ(bad, 0, "fba_arith_dec_divmod_small: quotients or remainders unlike x / n, x %% n");
}

/* fba_scale_preinv(length, c << shift, total << shift, v) == length * c / total */
static int scale_ok(uint16_t total, uint16_t length, uint16_t c)
{
    uint8_t shift = 0;
    uint16_t d, v;
    while (((uint32_t)total << shift) < 0x8000u)
        shift++;
    d = (uint16_t)(total << shift);
    v = (uint16_t)(0xFFFFFFFFul / d - 0x10000ul);
    return fba_scale_preinv(length, (uint16_t)(c << shift), d, v) == (uint16_t)((uint32_t)length * c / total);
}

static void scale_preinv(void)
{
    static const uint16_t rare[][3] = {/* total, length, c: q1 one too low */
                                       {65, 63373, 59}, {65, 65169, 45}, {68, 60762, 54},
                                       {68, 51044, 51}, {68, 65358, 62}, {129, 42642, 70}};
    unsigned i, bad = 0, checks = 0;
    uint16_t total;
    for (i = 0; i < sizeof rare / sizeof rare[0]; i++, checks++)
        bad += !scale_ok(rare[i][0], rare[i][1], rare[i][2]);
    for (total = 1; total <= 16383u; total = (uint16_t)(total < 300u ? total + 1u : total + 37u)) {
        uint16_t lens[8], cs[5];
        unsigned k, j;
        lens[0] = 1u;
        lens[1] = (uint16_t)(total > 1u ? total - 1u : 1u);
        lens[2] = total;
        lens[3] = 0x8000u;
        lens[4] = 0xFFFFu;
        for (k = 5; k < 8u; k++)
            lens[k] = (uint16_t)(1u + next16() % 0xFFFFu);
        cs[0] = 0;
        cs[1] = (uint16_t)(total - 1u);
        cs[2] = (uint16_t)(1u % total);
        cs[3] = (uint16_t)(next16() % total);
        cs[4] = (uint16_t)(next16() % total);
        for (k = 0; k < 8u; k++)
            for (j = 0; j < 5u; j++, checks++)
                bad += !scale_ok(total, lens[k], cs[j]);
    }
    bad += !scale_ok(16383u, 0xFFFFu, 16382u);
    VEC_EQ(bad, 0, "fba_scale_preinv: quotients unlike length * c / total (%u checks)", checks + 1u);
}

/* fba_fast_uniform() for n = 129..255 (narrow_small(): div8_steps()'s asm, which the streams of
 * vec_fbadec leave with the top-bit branch untried: the remainder reaches 2^15 only for long
 * intervals with n >= 129 and a large offset) against the general decoder's
 * fba_arith_dec_target() + fba_arith_dec_consume() of the same uniform model, symbol by symbol
 * over random data: the same cum and registers. */
static void fast_small_runs(void)
{
    static uint8_t buf[200];
    unsigned t, i, bad = 0, symbols = 0;
    for (t = 0; t < 8u; t++) {
        fba_bitr_t r1, r2;
        fba_arith_dec_t a1, a2;
        fba_fast_ad_t f;
        for (i = 0; i < sizeof buf; i++)
            buf[i] = (uint8_t)(next16() | 1u); /* no long zero runs: no stuffing bits */
        fba_bitr_init(&r1, buf, sizeof buf, 0);
        if (fba_arith_dec_reset(&a1, &r1) != PEPFAP_OK) {
            bad++;
            continue;
        }
        r2 = r1;
        a2 = a1;
        if (!fba_fast_start(&f, &a2, &r2)) {
            bad++;
            continue;
        }
        for (i = 0; i < 150u && fba_fast_ready(&f); i++, symbols++) {
            uint16_t n = (uint16_t)(129u + next16() % 127u), c = fba_fast_uniform(&f, n);
            int32_t want = fba_arith_dec_target(&a1, n);
            if (c == 0xFFFFu)
                break; /* the data ends: the general path's case */
            if (want < 0 || c != (uint16_t)want ||
                fba_arith_dec_consume(&a1, &r1, (uint32_t)want + 1u, (uint32_t)want, n) != PEPFAP_OK ||
                f.low != a1.low || f.high != a1.high || f.code != a1.code) {
                bad++;
                break;
            }
        }
    }
    VEC_EQ(bad, 0, "fba_fast_uniform: symbols or registers unlike the general decoder's (%u symbols)", symbols);
    VEC_EQ(symbols > 800u, 1, "fba_fast_uniform: only %u symbols compared", symbols);
}

/* link_settle() against link_settle_c() from random states: low <= high, owed bits 0..40, any
 * partial byte, zero runs up to 22 (the stuffing before the next bit), zero-byte counts around 2
 * (the 00 00 01 check), and a room of 0..8 bytes with n at or past it (bytes counted, not
 * stored). Low and high are often drawn with long runs of equal top bits and with zeros, so the
 * stuffing, the owed-bit and the underflow paths all run. */
static void settle_runs(void)
{
    static uint8_t buf_a[64], buf_b[64];
    unsigned t, k, bad = 0, stuffed = 0, owed = 0, under = 0, bytewise = 0;
    for (t = 0; t < 3000u; t++) {
        link_seg_t a, b;
        uint16_t r = next16(), lo = next16(), hi = next16();
        if (r & 1u) { /* long settled runs: high = low with its low bits set */
            hi = (uint16_t)(lo | (uint16_t)(0xFFFFu >> (next16() % 16u)));
            if (r & 2u)
                lo = (uint16_t)(lo & (uint16_t)(0xFFFFu << (next16() % 16u))); /* zeros */
        }
        if (lo > hi) {
            uint16_t x = lo;
            lo = hi;
            hi = x;
        }
        a.low = lo;
        a.high = hi;
        a.pending = (uint16_t)((r & 4u) ? next16() % 41u : 0u);
        a.p = buf_a;
        a.room = (uint8_t)(next16() % 9u);
        a.n = (uint8_t)(next16() % ((unsigned)a.room + 3u));
        a.acc = (uint8_t)next16();
        a.cnt = (uint8_t)(1u + next16() % 8u);
        a.run = (uint8_t)((r & 8u) ? 22u - next16() % 4u : next16() % 23u);
        a.zb = (uint8_t)(next16() % 4u);
        a.em = (uint8_t)(next16() & 1u);
        b = a;
        b.p = buf_b;
        for (k = 0; k < sizeof buf_a; k++)
            buf_a[k] = buf_b[k] = (uint8_t)k;
        stuffed += a.run == 22u && ((a.low ^ a.high) & 0x8000u) == 0u;
        bytewise += ((a.low ^ a.high) >> 8) == 0u && a.run < 14u; /* (the asm's byte-at-a-time path) */
        owed += a.pending != 0u && ((a.low ^ a.high) & 0x8000u) == 0u;
        link_settle(&a);
        link_settle_c(&b);
        under += b.pending != 0u;
        if (a.low != b.low || a.high != b.high || a.pending != b.pending || a.n != b.n || a.acc != b.acc ||
            a.cnt != b.cnt || a.run != b.run || a.zb != b.zb || a.em != b.em)
            bad++;
        for (k = 0; k < sizeof buf_a; k++)
            bad += buf_a[k] != buf_b[k];
    }
    VEC_EQ(bad, 0, "link_settle: fields or bytes unlike link_settle_c()");
    VEC_EQ(stuffed > 100u && owed > 300u && under > 300u && bytewise > 100u, 1,
           "link_settle: paths not covered (%u stuffing, %u owed, %u underflow, %u a byte at a time)", stuffed, owed, under,
           bytewise);
}

/* pep_to_fap() (src/pep.c: on AVR the assembly of add_instance() and couple_terms_avr(), built
 * with PEPFAP_NO_AVR_ASM its plain C) against eq. 1-4 computed here from the plain tables (key
 * FAPs and extremes, alphas, the five coupling rows: not the generator's term program and
 * per-instance coupling rows the code walks), the products rounded half away from zero in plain
 * 32-bit arithmetic, options none, coupling, symmetry + coupling in turn: PEPs at +-1 in random
 * sign combinations (the slow inputs), random PEPs with zeros and edges mixed in. */
#include <string.h>

#include "../src/pepfap_tables.h"

static int32_t pepref_term(int32_t a, int32_t b) /* round(a * b / 2^14), ties away from zero */
{
    uint32_t m = ((uint32_t)(a < 0 ? -a : a) * (uint32_t)(b < 0 ? -b : b) + 8192u) >> 14;
    return (a < 0) != (b < 0) ? -(int32_t)m : (int32_t)m;
}

static void pepref_frame(const int16_t p[PEPFAP_TAB_NUM_INST], int32_t f[PEPFAP_NUM_FAPS])
{
    unsigned i, j, n;
    for (n = 0; n < PEPFAP_NUM_FAPS; n++)
        f[n] = 0;
    for (i = 0; i < PEPFAP_TAB_NUM_INST; i++) {
        int32_t t, key;
        if (p[i] == 0)
            continue;
        t = pepfap_rd_i32(p[i] > 0 ? &pepfap_tab_key_plus[i] : &pepfap_tab_key_minus[i]);
        key = pepref_term(p[i] < 0 ? -p[i] : p[i], t); /* eq. 1: |P| * T+ or T- */
        f[PEPFAP_RD_U8(&pepfap_tab_key_fap[i]) - 1u] += key;
        for (j = PEPFAP_RD_U8(&pepfap_tab_dep_first[i]); j < PEPFAP_RD_U8(&pepfap_tab_dep_first[i + 1u]); j++) {
            int32_t alpha = pepfap_rd_i16(t >= 0 ? &pepfap_tab_dep_alpha_pos[j] : &pepfap_tab_dep_alpha_neg[j]);
            f[PEPFAP_RD_U8(&pepfap_tab_dep_fap[j]) - 1u] += pepref_term(alpha, key); /* eq. 2 */
        }
    }
    for (n = 1; n <= PEPFAP_NUM_FAPS; n++) {
        int32_t lo, hi;
        if (pepfap_fap_limits(n, &lo, &hi) == PEPFAP_OK)
            f[n - 1u] = f[n - 1u] > hi ? hi : f[n - 1u] < lo ? lo : f[n - 1u];
    }
}

/* eq. 4: secondary += round(coef * primary / 2^14) per coupling row, per side for a sided pair
 * (both ends sided), summed from the user's values and clamped to [-1, 1] once */
static void pepref_couple(int16_t p[PEPFAP_TAB_NUM_INST])
{
    int32_t sum[PEPFAP_TAB_NUM_INST];
    int sec_of[PEPFAP_TAB_NUM_INST];
    unsigned i, j, side;
    for (i = 0; i < PEPFAP_TAB_NUM_INST; i++) {
        sum[i] = p[i];
        sec_of[i] = 0;
    }
    for (j = 0; j < PEPFAP_TAB_NUM_COUPLINGS; j++) {
        unsigned pri = PEPFAP_RD_U8(&pepfap_tab_couple_primary[j]), sec = PEPFAP_RD_U8(&pepfap_tab_couple_secondary[j]);
        for (side = 0; side < (pri < PEPFAP_NUM_SIDED_PEPS ? 2u : 1u); side++) {
            unsigned pi = pri + side * PEPFAP_NUM_PEPS, si = sec + side * PEPFAP_NUM_PEPS;
            sum[si] += pepref_term(pepfap_rd_i16(&pepfap_tab_couple_coef[j]), p[pi]);
            sec_of[si] = 1;
        }
    }
    for (i = 0; i < PEPFAP_TAB_NUM_INST; i++)
        if (sec_of[i])
            p[i] = (int16_t)(sum[i] > 16384 ? 16384 : sum[i] < -16384 ? -16384 : sum[i]);
}

/* a frame of zeros (padding included) with the mask of every key and non-key FAP of the tables */
static void pepref_mask(pepfap_fap_frame_t *f)
{
    unsigned i;
    memset(f, 0, sizeof *f);
    for (i = 0; i < PEPFAP_TAB_NUM_INST; i++)
        pepfap_fap_set(f, PEPFAP_RD_U8(&pepfap_tab_key_fap[i]), 0);
    for (i = 0; i < PEPFAP_TAB_NUM_DEPS; i++)
        pepfap_fap_set(f, PEPFAP_RD_U8(&pepfap_tab_dep_fap[i]), 0);
}

static void pep_instances(void)
{
    static const int16_t edge[] = {16384, -16384, 16383, -16383, 1, -1, 0, 8192, -8192, 12345};
    pepfap_pep_frame_t in;
    pepfap_fap_frame_t out, ref;
    int16_t p[PEPFAP_TAB_NUM_INST];
    int32_t want[PEPFAP_NUM_FAPS];
    unsigned k, i, n, opt, bad = 0, errs = 0, rest = 0;
    for (k = 0; k < 1200u; k++) {
        for (i = 0; i < PEPFAP_TAB_NUM_INST; i++) {
            uint16_t r = next16();
            if (k < 600u) /* +-1 in every instance */
                p[i] = (r & 1u) ? 16384 : -16384;
            else if ((r & 7u) == 0u)
                p[i] = edge[(r >> 3) % (sizeof edge / sizeof edge[0])];
            else /* in [-16384, 16384] */
                p[i] = (int16_t)((int32_t)(r % 32769u) - 16384);
            if (i < PEPFAP_NUM_PEPS)
                in.value[i] = p[i];
            else
                in.right[i - PEPFAP_NUM_PEPS] = p[i];
        }
        opt = k % 3u == 0u ? 0u : k % 3u == 1u ? PEPFAP_COUPLING : PEPFAP_SYMMETRY | PEPFAP_COUPLING;
        if (opt & PEPFAP_SYMMETRY)
            for (i = 0; i < PEPFAP_NUM_SIDED_PEPS; i++)
                p[i + PEPFAP_NUM_PEPS] = p[i];
        if (opt & PEPFAP_COUPLING)
            pepref_couple(p);
        pepref_frame(p, want);
        memset(&out, 0xA5, sizeof out); /* every byte must be written */
        errs += pep_to_fap(&in, opt, &out) != PEPFAP_OK;
        for (n = 0; n < PEPFAP_NUM_FAPS; n++)
            bad += out.value[n] != want[n];
        pepref_mask(&ref);
        for (n = 0; n < PEPFAP_NUM_FAPS; n++)
            ref.value[n] = out.value[n];
        rest += memcmp(&ref, &out, sizeof out) != 0;
    }
    VEC_EQ(rest, 0, "pep_to_fap: mask, viseme, expression or padding unlike the plain tables / 0");
    VEC_EQ(errs, 0, "pep_to_fap: errors on PEPs inside [-1, 1]");
    VEC_EQ(bad, 0, "pep_to_fap: FAP values unlike eq. 1-4 from the plain tables");
}

/* The uniform narrowing of spec 6.5 with the plain 32-bit formulas (libgcc's divisions on AVR,
 * no code shared with div_steps()), then its renormalisation, bit by bit from buf at *pos (no
 * stuffing: the data below has no long zero runs). Returns cum. */
static uint16_t plain_uniform(uint32_t *low, uint32_t *high, uint32_t *code, const uint8_t *buf, uint32_t *pos,
                              uint16_t n)
{
    uint32_t length = *high - *low + 1u, cum = ((*code - *low + 1u) * n - 1u) / length;
    uint32_t nh = *low - 1u + length * (cum + 1u) / n;
    *low += length * cum / n;
    *high = nh;
    for (;;) {
        uint32_t sub = *high < 0x8000u ? 0u : *low >= 0x8000u ? 0x8000u : *low >= 0x4000u && *high < 0xC000u ? 0x4000u : 1u;
        if (sub == 1u)
            break;
        *code -= sub;
        *low -= sub;
        *high -= sub;
        *low = 2u * *low;
        *high = 2u * *high + 1u;
        *code = (2u * *code) | (uint32_t)((buf[*pos >> 3] >> (7u - (*pos & 7u))) & 1u);
        (*pos)++;
    }
    return (uint16_t)cum;
}

/* fba_fast_uniform() for n = 256..4095 (narrow_k(): three div_steps() per symbol, the asm's odd
 * and even step counts: k and 17 - k for k = 9..12) against plain_uniform(), symbol by symbol
 * over random data: the same cum, registers and bit position. */
static void fast_k_runs(void)
{
    static uint8_t buf[200];
    unsigned t, i, bad = 0, symbols = 0;
    for (t = 0; t < 8u; t++) {
        fba_bitr_t r;
        fba_arith_dec_t a;
        fba_fast_ad_t f;
        uint32_t low, high, code, pos;
        for (i = 0; i < sizeof buf; i++)
            buf[i] = (uint8_t)(next16() | 1u); /* no long zero runs: no stuffing bits */
        fba_bitr_init(&r, buf, sizeof buf, 0);
        if (fba_arith_dec_reset(&a, &r) != PEPFAP_OK || !fba_fast_start(&f, &a, &r)) {
            bad++;
            continue;
        }
        low = a.low, high = a.high, code = a.code, pos = r.pos;
        for (i = 0; i < 100u && fba_fast_ready(&f); i++, symbols++) {
            uint16_t n = (uint16_t)(256u + next16() % 3840u), c = fba_fast_uniform(&f, n), want;
            if (c == 0xFFFFu)
                break; /* the data ends: the general path's case */
            want = plain_uniform(&low, &high, &code, buf, &pos, n);
            if (c != want || f.low != low || f.high != high || f.code != code ||
                (uint32_t)(f.p - buf) * 8u + f.off != pos) {
                bad++;
                break;
            }
        }
    }
    VEC_EQ(bad, 0, "fba_fast_uniform: n >= 256 unlike the plain formulas (%u symbols)", symbols);
    VEC_EQ(symbols > 400u, 1, "fba_fast_uniform: only %u symbols of n >= 256 compared", symbols);
}

int main(void)
{
    mulhi16();
    divmod_small();
    scale_preinv();
    fast_small_runs();
    settle_runs();
    pep_instances();
    fast_k_runs();
    return vec_report();
}
