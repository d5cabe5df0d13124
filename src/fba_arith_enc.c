/* SPDX-License-Identifier: Zlib */
/* The 16-bit arithmetic encoder of MPEG-4 FBA (spec 6.2, 6.3). Registers are uint32_t so the
 * products length * cumul (< 2^16 * 2^14) are exact on 16-bit-int targets too. */
#include "fba_internal.h"
#include "pepfap_tables.h"

#ifndef PEPFAP_FBA_ENC_INTRA_ONLY /* fba_enc.c, fba_bitw.c: 1 for an INTRA_ONLY firmware */
#define PEPFAP_FBA_ENC_INTRA_ONLY 0
#endif

/* Forced inlining for the uniform fast path (fba_arith_enc_uniform()): on AVR each call saved
 * there is a prologue and epilogue of up to 18 register pushes and pops, more than the work. */
#if defined(__GNUC__)
#define FBA_INLINE static inline __attribute__((always_inline))
#else
#define FBA_INLINE static inline
#endif

/* emit(b): b, then the owed opposite bits; all through the stuffing filter. */
static void emit(fba_arith_enc_t *ae, fba_bitw_t *w, unsigned bit)
{
    fba_bitw_coded_follow(w, bit, ae->pending);
    ae->pending = 0;
}

void fba_arith_enc_start(fba_arith_enc_t *ae, fba_bitw_t *w)
{
    ae->low = 0;
    ae->high = FBA_TOP;
    ae->pending = 0;
    fba_bitw_segment_start(w);
}

/* One quotient bit of div_q17(): the top half holds the remainder */
#define DIV_STEP(acc, d)                                                                           \
    do {                                                                                           \
        (acc) <<= 1;                                                                               \
        if ((uint16_t)((acc) >> 16) >= (d)) {                                                      \
            (acc) -= (uint32_t)(d) << 16;                                                          \
            (acc) |= 1u;                                                                           \
        }                                                                                          \
    } while (0)

/* num / d for num < d * 2^17 and 1 <= d < 2^15: the 17 quotient bits by shift and subtract with
 * a 16-bit remainder (rem < d before each shift). AVR has no divider; this costs well under half
 * of the 32-bit library division. */
static uint32_t div_q17(uint32_t num, uint16_t d, uint16_t *rem_out)
{
    uint16_t hi = (uint16_t)(num >> 16);
    uint16_t rem = (uint16_t)(hi >> 1);
    uint32_t q16 = 0; /* quotient bit 16 */
    uint32_t acc;     /* rem : lo, one register: a shift moves lo's top bit into rem */
    uint8_t k;
    rem = (uint16_t)((unsigned)(rem << 1) | (hi & 1u));
    if (rem >= d) {
        rem = (uint16_t)(rem - d);
        q16 = (uint32_t)1u << 16;
    }
    /* lo's bits leave at the top while the quotient bits enter at the bottom; rem < d < 2^15,
     * so the shifted remainder never loses a bit */
    acc = ((uint32_t)rem << 16) | (uint16_t)num;
    /* four steps per pass: a quarter of the loop overhead (AVR) */
    for (k = 0; k < 4u; k++) {
        DIV_STEP(acc, d);
        DIV_STEP(acc, d);
        DIV_STEP(acc, d);
        DIV_STEP(acc, d);
    }
    *rem_out = (uint16_t)(acc >> 16);
    return q16 | (uint16_t)acc;
}

/* num / d for num < d * 2^8 (8 quotient bits) and for num < d * 2^12 (12), d < 2^15: the same
 * steps, started where the quotient's top bit is */
static uint16_t div_q8(uint32_t num, uint16_t d)
{
    uint32_t acc = ((uint32_t)(uint16_t)(num >> 8) << 16) | (uint16_t)((uint16_t)num << 8);
    uint8_t k;
    for (k = 0; k < 2u; k++) {
        DIV_STEP(acc, d);
        DIV_STEP(acc, d);
        DIV_STEP(acc, d);
        DIV_STEP(acc, d);
    }
    return (uint16_t)(acc & 0xFFu);
}

static uint16_t div_q12(uint32_t num, uint16_t d)
{
    uint32_t acc = ((uint32_t)(uint16_t)(num >> 12) << 16) | (uint16_t)((uint16_t)num << 4);
    uint8_t k;
    for (k = 0; k < 3u; k++) {
        DIV_STEP(acc, d);
        DIV_STEP(acc, d);
        DIV_STEP(acc, d);
        DIV_STEP(acc, d);
    }
    return (uint16_t)(acc & 0xFFFu);
}

/* length * c for length = len16 (1 .. 2^16 - 1) or 2^16 (len16 = 0): a 16 x 16 bit product.
 * Out of line and with 16-bit parameters on purpose: otherwise avr-gcc loses the operand widths
 * and calls __mulsi3. */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static uint32_t mul_len(uint16_t len16, uint16_t c)
{
    if (len16 == 0u)
        return (uint32_t)c << 16;
    return (uint32_t)len16 * c;
}

/* *q_lo = (length * c_lo) / total, *q_hi = (length * c_hi) / total for length <= 2^16 (as in
 * mul_len()),
 * c_lo < c_hi <= total. One full division: with length * c_lo = q_lo * total + r,
 * q_hi = q_lo + (r + length * (c_hi - c_lo)) / total, and that second quotient is small
 * (uniform models: about length / total), so it takes 8 or 12 steps instead of 17. */
static void scale_pair(uint16_t length, uint16_t c_lo, uint16_t c_hi, uint16_t total,
                       uint32_t *q_lo, uint32_t *q_hi)
{
    uint32_t num = mul_len(length, c_lo), num2;
    uint16_t r = 0;
    if (total >= 0x8000u) { /* never: totals stay below 16384 (spec 7) */
        *q_lo = num / total;
        *q_hi = mul_len(length, c_hi) / total;
        return;
    }
    *q_lo = c_lo == 0u ? 0u : div_q17(num, total, &r);
    num2 = (uint32_t)r + mul_len(length, (uint16_t)(c_hi - c_lo));
    if ((uint16_t)(num2 >> 8) < total && (num2 >> 24) == 0u)
        *q_hi = *q_lo + div_q8(num2, total);
    else if ((uint16_t)(num2 >> 12) < total && (num2 >> 28) == 0u)
        *q_hi = *q_lo + div_q12(num2, total);
    else
        *q_hi = *q_lo + div_q17(num2, total, &r);
}


/* Leading zeros of a nibble (4 for 0): 16 bytes of flash rather than a 256-byte byte table. */
static const uint8_t clz4_tab[16] PEPFAP_FLASH = {4, 3, 2, 2, 1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0, 0};

/* Leading zeros of a 16-bit value (16 for 0) */
FBA_INLINE uint8_t clz16(uint16_t x)
{
    uint8_t n = 0, b = (uint8_t)(x >> 8);
    if (b == 0u) {
        b = (uint8_t)x;
        n = 8;
    }
    if ((b & 0xF0u) == 0u) {
        b = (uint8_t)(b << 4);
        n = (uint8_t)(n + 4u);
    }
    return (uint8_t)(n + PEPFAP_RD_U8(&clz4_tab[b >> 4]));
}
/* 2^k for k = 0..7 */
static const uint8_t pow2_8_tab[8] PEPFAP_FLASH = {1, 2, 4, 8, 16, 32, 64, 128};

/* x << n for n = 0..16: a byte move for n >= 8, then x * 2^(n & 7) from two 8 x 8 bit
 * products (AVR: one MUL instruction each; a variable shift is a loop) */
FBA_INLINE uint16_t shl16(uint16_t x, uint8_t n)
{
    uint8_t f, lo, hi;
    if (n >= 16u)
        return 0;
    if (n >= 8u) {
        x = (uint16_t)(x << 8);
        n = (uint8_t)(n - 8u);
    }
    f = PEPFAP_RD_U8(&pow2_8_tab[n]);
    lo = (uint8_t)x;
    hi = (uint8_t)(x >> 8);
    return (uint16_t)((uint16_t)((uint16_t)lo * f) + (uint16_t)((uint8_t)(hi * f) << 8));
}

/* The interval update of 6.2 with the two quotients q_lo = (length * c_lo) / total and q_hi =
 * (length * c_hi) / total, then the renormalisation. Both lines use the old low. q_hi >= 1
 * because c_hi >= 1 and length > total, so the "- 1" never wraps; neither result exceeds the old
 * high. */
FBA_INLINE void narrow_body(fba_arith_enc_t *ae, fba_bitw_t *w, uint16_t q_lo, uint16_t q_hi)
{
    /* low and high always fit 16 bits (0 .. FBA_TOP); 16-bit locals halve the work on AVR.
     * q_hi may be 2^16 (the whole interval), passed mod 2^16: the sum is taken mod 2^16 anyway. */
    uint16_t low = (uint16_t)ae->low, high;
    uint8_t under;
    high = (uint16_t)(low + q_hi - 1u);
    low = (uint16_t)(low + q_lo);
    /* The renormalisation of 6.2 in two runs, the same steps in the same order:
     * 1. while the top bits of low and high agree (high < Q2: a 0; low >= Q2: a 1), that bit
     *    goes out and both shift (low in 0s, high in 1s); after 16 steps they differ for sure.
     *    The bits are written in one call, the first one followed by the pending opposites.
     * 2. then low < Q2 <= high, and each underflow step (Q1 <= low, high < Q3) keeps it so:
     *    low - Q1 < Q1 doubles to below Q2, high - Q1 >= Q1 to above it; so no bit can follow. */
    {
        /* n = the leading bits low and high share (16 if equal): the leading zeros of
         * low ^ high, by a nibble table. Shifted by n in one go: low in 0s, high in 1s (~(~high << n)), the
         * shift as a byte move and an 8 x 8 bit product by 2^(n & 7) (no 16-step loop). */
        uint16_t out = low;
        uint8_t n = clz16((uint16_t)(low ^ high));
        if (n > 0u) {
            low = shl16(low, n);
            high = (uint16_t)~shl16((uint16_t)~high, n);
            fba_bitw_coded_bits(w, out, n, ae->pending);
            ae->pending = 0;
        }
    }
    /* The underflow steps in one go. Each step (Q1 <= low, high < Q3, with low < Q2 <= high:
     * bit 14 of low 1, of high 0) drops bit 14: low to (low << 1) & 0x7FFF, high to
     * (high << 1) | 0x8001. So their number k is the run, from bit 14 down, of positions where
     * low has a 1 and high a 0: the leading zeros of (~low | high) << 1 (at most 15, each
     * step doubles high - low > 0), and then low = (low << k) & 0x7FFF, high = (high << k) |
     * (2^k - 1) | 0x8000, by the same shifts as above (no loop of k steps). */
    if (low >= (uint16_t)FBA_Q1 && high < (uint16_t)FBA_Q3) { /* k >= 1 */
        under = clz16((uint16_t)((uint16_t)((uint16_t)((uint16_t)~low | high) << 1) | 1u));
        low = (uint16_t)(shl16(low, under) & 0x7FFFu);
        high = (uint16_t)(~shl16((uint16_t)~high, under) | 0x8000u);
        ae->pending += under;
    }
    ae->low = low;
    ae->high = high;
}

/* The two loops of narrow_loop() on *low and *high: *n bits out, then *under underflow steps
 * (both counted from 0). */
FBA_INLINE void renorm_steps(uint16_t *lowp, uint16_t *highp, uint8_t *np, uint8_t *underp)
{
    uint16_t low = *lowp, high = *highp;
    uint8_t n = 0, under = 0;
#if defined(__AVR__) && !defined(PEPFAP_NO_AVR_ASM)
    /* Both loops of the C below, 11 cycles a bit instead of 15 (avr-gcc tests bit 15 of low ^ high
     * through a 16-bit xor and sets high's bit 0 by set / bld). Bit 15 of high is set and of low
     * cleared after an underflow step by bld from T (no immediate operands: any registers do).
     * Both counts start at 0 (inputs), the bounds are shifted in place. */
    __asm__("1:\n\t"
            "mov __tmp_reg__, %B[lo]\n\t"
            "eor __tmp_reg__, %B[hi]\n\t"
            "brmi 2f\n\t"          /* top bits differ: done */
            "lsl %A[lo]\n\t"
            "rol %B[lo]\n\t"       /* low in a 0 */
            "sec\n\t"
            "rol %A[hi]\n\t"
            "rol %B[hi]\n\t"       /* high in a 1 */
            "inc %[n]\n\t"
            "rjmp 1b\n"
            "2:\n\t"
            "sbrs %B[lo], 6\n\t"   /* low < Q1 + Q2 (bit 14 clear): no underflow */
            "rjmp 3f\n\t"
            "sbrc %B[hi], 6\n\t"   /* high >= Q3 (bit 14 set): none */
            "rjmp 3f\n\t"
            "lsl %A[lo]\n\t"
            "rol %B[lo]\n\t"
            "clt\n\t"
            "bld %B[lo], 7\n\t"    /* (low << 1) & 0x7FFF */
            "sec\n\t"
            "rol %A[hi]\n\t"
            "rol %B[hi]\n\t"
            "set\n\t"
            "bld %B[hi], 7\n\t"    /* (high << 1) | 0x8001 */
            "inc %[u]\n\t"
            "rjmp 2b\n"
            "3:"
            : [lo] "+r"(low), [hi] "+r"(high), [n] "+r"(n), [u] "+r"(under));
#else
    while (((low ^ high) & 0x8000u) == 0u) {
        low = (uint16_t)(low << 1);
        high = (uint16_t)((uint16_t)(high << 1) | 1u);
        n++;
    }
    while ((low & 0x4000u) != 0u && (high & 0x4000u) == 0u) {
        low = (uint16_t)((uint16_t)(low << 1) & 0x7FFFu);
        high = (uint16_t)((uint16_t)(high << 1) | 0x8001u);
        under++;
    }
#endif
    *lowp = low;
    *highp = high;
    *np = n;
    *underp = under;
}

/* narrow_body() with the renormalisation as two plain loops, one step a bit: the adaptive
 * (inter) symbols' form. Their models are skewed to the likely symbols, so a symbol shifts out
 * about two or three bits, and a loop step (a 16-bit shift of each bound and a test) costs less
 * than the table look-ups and products of narrow_body() (issue 11: some 100 cycles a symbol
 * less on AVR); the uniform intra symbols shift out up to 12 and keep narrow_body(). The same
 * steps in the same order as narrow_body(): 1. while the top bits agree, out and shift (low in
 * a 0, high in a 1); after 16 steps low is 0 and high 0xFFFF, so the loop ends by itself.
 * 2. the underflow steps while low has bit 14 set and high has not (with low < Q2 <= high
 * after 1, that is Q1 <= low and high < Q3). */
FBA_INLINE void narrow_loop(fba_arith_enc_t *ae, fba_bitw_t *w, uint16_t q_lo, uint16_t q_hi)
{
    uint16_t low = (uint16_t)ae->low, high, out;
    uint8_t n = 0, under = 0;
    high = (uint16_t)(low + q_hi - 1u);
    low = (uint16_t)(low + q_lo);
    out = low;
    renorm_steps(&low, &high, &n, &under);
    /* the bits (with the opposites owed before this symbol), then the new underflows owed: the
     * order of 6.2, the underflow steps do not depend on the bits */
    if (n > 0u) {
        fba_bitw_coded_bits_inline(w, out, n, ae->pending);
        ae->pending = under;
    } else if (under > 0u) {
        ae->pending += under;
    }
    ae->low = low;
    ae->high = high;
}

/* narrow_body() for the general path (fba_arith_enc_symbol()), out of line: one copy. */
static void narrow(fba_arith_enc_t *ae, fba_bitw_t *w, uint32_t q_lo, uint32_t q_hi)
{
    narrow_body(ae, w, (uint16_t)q_lo, (uint16_t)q_hi);
}

/* The interval's length high - low + 1: 1 .. 2^16, with 0 standing for 2^16 (low 0, high 0xFFFF). */
static uint16_t length16(const fba_arith_enc_t *ae)
{
    return (uint16_t)((uint16_t)ae->high - (uint16_t)ae->low + 1u);
}

/* 2^k, k = 0..15: the shift of a normalisation as a product (a variable shift is a loop on AVR) */
static const uint16_t pow2_16_tab[16] PEPFAP_FLASH = {
    0x0001, 0x0002, 0x0004, 0x0008, 0x0010, 0x0020, 0x0040, 0x0080,
    0x0100, 0x0200, 0x0400, 0x0800, 0x1000, 0x2000, 0x4000, 0x8000};

void fba_arith_enc_symbol(fba_arith_enc_t *ae, fba_bitw_t *w, const fba_model_t *m, uint16_t s)
{
    uint16_t total, c_hi, c_lo;
    uint32_t q_lo, q_hi;
    if (m->cumul == NULL && s < m->n) { /* uniform (every intra table): cumul[k] = n - k */
        total = m->n;
        c_hi = (uint16_t)(m->n - s);
        c_lo = (uint16_t)(c_hi - 1u);
    } else if (!PEPFAP_FBA_ENC_INTRA_ONLY && m->cumul != NULL && s < m->n) {
        fba_recip_t rc;
        rc.total = 0;
        fba_arith_enc_adaptive(ae, w, m, s, &rc);
        return;
    } else { /* s outside the model: the plain formulas on the bounds it reads (0, 0); and a
              * firmware of the INTRA_ONLY profile (no dense models) keeps this one path only */
        total = fba_model_interval(m, s, &c_lo, &c_hi);
    }
    scale_pair(length16(ae), c_lo, c_hi, total, &q_lo, &q_hi);
    narrow(ae, w, q_lo, q_hi);
}

uint16_t fba_div_preinv(uint32_t u, uint16_t d, uint16_t v)
{
    return fba_div_preinv_inline(u, d, v);
}

/* floor(length * c / d) for the interval's length16() (0 for 2^16), c < d: the per-symbol
 * quotient of both fast paths. Length 2^16 (only the first symbol of a segment) keeps the plain
 * form, fba_scale_preinv() the rest (AVR: inline asm). */
#if defined(__GNUC__)
__attribute__((noinline)) /* once a segment: one copy in flash, not one per quotient */
#endif
static uint16_t scale_full(uint16_t c, uint16_t d, uint16_t v)
{
    return fba_div_preinv_inline((uint32_t)c << 16, d, v);
}

FBA_INLINE uint16_t scale_len16(uint16_t length, uint16_t c, uint16_t d, uint16_t v)
{
    if (length == 0u)
        return scale_full(c, d, v);
    return fba_scale_preinv(length, c, d, v);
}

/* scale_len16() with the 2^16 case inline: the adaptive loop's form (a call there, even a rare
 * one, makes avr-gcc keep the loop's values out of the call-clobbered registers: 2,600 cycles
 * more on the worst inter frame) */
FBA_INLINE uint16_t scale_len16_inline(uint16_t length, uint16_t c, uint16_t d, uint16_t v)
{
    if (length == 0u)
        return fba_div_preinv_inline((uint32_t)c << 16, d, v);
    return fba_scale_preinv(length, c, d, v);
}

/* The reciprocal of rc->total (1 .. 16383) for fba_div_preinv(): d = total << shift has bit 15
 * set, inv = floor((2^32 - 1) / d) - 2^16, computed as in fba_uniform_prepare() (d is even:
 * total < 2^14, so shift >= 2). Out of line: once per segment (see fba_arith_enc_adaptive()). */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static void recip_prepare(fba_recip_t *rc, uint16_t total)
{
    uint16_t rem;
    rc->total = total;
    rc->shift = clz16(total);
    rc->pow = PEPFAP_RD_U16(&pow2_16_tab[rc->shift & 15u]);
    rc->d = (uint16_t)(total * rc->pow);
    rc->inv = (uint16_t)(div_q17(0x7FFFFFFFul, (uint16_t)(rc->d >> 1), &rem) - 0x10000ul);
}

/* One symbol s of the dense model t[0..n-1] (fba_arith_enc_adaptive()), inlined into both
 * callers below. */
FBA_INLINE void adaptive_body(fba_arith_enc_t *ae, fba_bitw_t *w, const uint16_t *t, uint16_t n,
                              uint16_t s, fba_recip_t *rc)
{
    uint16_t total, c_hi, c_lo, length = length16(ae), q_lo = 0, q_hi;
    /* Both bounds and the total in one walk (inlined). The two quotients (length * c) / total
     * by one reciprocal of the total and two multiply-and-correct steps (fba_div_preinv)
     * instead of two shift-and-subtract divisions of 17 steps (issue 11). The reciprocal costs
     * one such division, but the inter models of one frame share their total (the same range,
     * reset by the same intra frame, one update per frame each), so the caller keeps it in rc
     * across a segment and it is computed once. With d = total << shift and c < total,
     * c << shift < d: length * (c << shift) < d * 2^16, fba_div_preinv()'s condition, and its
     * quotient by d is (length * c) / total. Everything (walk, products, quotients, interval
     * update) is inlined, as in fba_arith_enc_uniform(): on AVR each call saved is a prologue
     * and epilogue of pushes and pops, more than the work. */
    total = fba_fen_interval(t, n, s, &c_lo, &c_hi);
    if (total != rc->total)
        recip_prepare(rc, total);
    if (c_lo != 0u)
        q_lo = scale_len16_inline(length, (uint16_t)(c_lo * rc->pow), rc->d, rc->inv);
    if (c_hi == total) /* symbol 0: (length * total) / total = length (2^16 for 0: mod 2^16) */
        q_hi = length;
    else
        q_hi = scale_len16_inline(length, (uint16_t)(c_hi * rc->pow), rc->d, rc->inv);
    narrow_loop(ae, w, q_lo, q_hi);
}

void fba_arith_enc_adaptive(fba_arith_enc_t *ae, fba_bitw_t *w, const fba_model_t *m, uint16_t s,
                            fba_recip_t *rc)
{
    /* a run of one: one inlined copy of the symbol step in flash, not two (AVR: 1.2 KB) */
    fba_arith_enc_adaptive_run(ae, w, m->cumul, m->n, &s, 1u, rc);
}

void fba_arith_enc_adaptive_run(fba_arith_enc_t *ae, fba_bitw_t *w, const uint16_t *mem,
                                uint16_t n, const uint16_t *syms, uint8_t count, fba_recip_t *rc)
{
    /* one loop around the inlined symbol step: one prologue and epilogue a segment instead of
     * one a symbol (AVR: 18 register pushes and pops, some 100 cycles; issue 11). The coder's
     * registers in a local copy: the bit writer's calls cannot reach it, so avr-gcc keeps it in
     * registers instead of storing and loading it around every call. */
    fba_arith_enc_t st = *ae;
    for (; count > 0u; count--, mem += n)
        adaptive_body(&st, w, mem, n, *syms++, rc);
    *ae = st;
}

void fba_uniform_prepare(uint16_t n, uint16_t *nsh, uint16_t *inv)
{
    uint8_t shift = clz16(n);
    uint16_t d = (uint16_t)(n * PEPFAP_RD_U16(&pow2_16_tab[shift & 15u]));
    uint16_t rem;
    *nsh = (uint16_t)(n | (uint16_t)((uint16_t)shift << 12));
    /* floor((2^32 - 1) / d) - 2^16 = floor((2^31 - 1) / (d / 2)) - 2^16 (d is even: shift >= 4),
     * and 2^14 <= d / 2 < 2^15 meets div_q17()'s bounds: 17 shift-and-subtract steps, no library
     * division (so a per-symbol use without the speed table costs what scale_pair() did) */
    *inv = (uint16_t)(div_q17(0x7FFFFFFFul, (uint16_t)(d >> 1), &rem) - 0x10000ul);
}

void fba_arith_enc_uniform(fba_arith_enc_t *ae, fba_bitw_t *w, uint16_t nsh, uint16_t inv, uint16_t s)
{
    /* With d = n << shift, c << shift < d for c < n: length * (c << shift) < d * 2^16, the
     * condition of fba_div_preinv(), and its quotient by d is (length * c) / n. Everything below
     * is inlined into this one function (see FBA_INLINE). */
    uint16_t n = (uint16_t)(nsh & 0x0FFFu), pow = PEPFAP_RD_U16(&pow2_16_tab[nsh >> 12]);
    uint16_t d = (uint16_t)(n * pow), c_hi = (uint16_t)((uint16_t)(n - s) * pow);
    uint16_t c_lo = (uint16_t)(c_hi - pow), length = length16(ae);
    uint16_t q_lo = 0, q_hi;
    /* length * c for length 2^16 (length16() 0) is c << 16: u1 = c, u0 = 0 */
    if (c_lo != 0u)
        q_lo = scale_len16(length, c_lo, d, inv);
    /* s = 0: c_hi = n, and (length * n) / n = length (2^16 for 0: q_hi goes mod 2^16) */
    if (s == 0u)
        q_hi = length;
    else
        q_hi = scale_len16(length, c_hi, d, inv);
    narrow_body(ae, w, q_lo, q_hi);
}

void fba_arith_enc_flush(fba_arith_enc_t *ae, fba_bitw_t *w, uint8_t tag)
{
    ae->pending++;
    emit(ae, w, ae->low < FBA_Q1 ? 0u : 1u);
    ae->low = 0;
    ae->high = FBA_TOP;
    fba_bitw_segment_end(w, tag);
}
