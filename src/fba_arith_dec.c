/* SPDX-License-Identifier: Zlib */
/* The 16-bit arithmetic decoder of MPEG-4 FBA (spec 6.5), model-agnostic: the caller looks the
 * target count up in whatever model it keeps and hands the symbol's bounds back.
 *
 * Speed (the receiver decodes a frame per 40 ms on an 8-bit part): the three divisions of a
 * symbol have small quotients (14 and 17 bits) and 14-bit divisors, so they are done by
 * restoring division with a 16-bit remainder (div_inplace) instead of libgcc's 32-bit loop
 * (about 650 cycles each on AVR); low and high always lie in 0..0xFFFF (see consume()), so they are 16-bit here.
 * The results are those of the plain formulas, for every input: any case outside the proven
 * ranges takes the plain formulas (renorm_plain() and the divisions as written). Intra symbols
 * take fba_arith_dec_uniform() below. */
#include "fba_dec_internal.h"

pepfap_err_t fba_arith_dec_reset(fba_arith_dec_t *ad, fba_bitr_t *r)
{
    unsigned i, b;
    pepfap_err_t e;
    ad->low = 0;
    ad->high = FBA_TOP;
    ad->code = 0;
    r->zero_run = 0;
    if (r->pos <= r->end && r->end - r->pos >= 16u) {
        /* all there: from a zero run of 0, no stuffing bit can come within 16 bits (it takes
         * 22 zeros), so the coded bits are the raw ones and the zero run their trailing zeros */
        uint16_t v = (uint16_t)fba_bitr_bits(r, 16);
        uint8_t z = 0;
        ad->code = v;
        while (z < 16u && !(v & 1u)) {
            v = (uint16_t)(v >> 1);
            z++;
        }
        r->zero_run = z;
        return PEPFAP_OK;
    }
    for (i = 0; i < 16u; i++) {
        e = fba_bitr_coded_bit(r, &b);
        if (e != PEPFAP_OK)
            return e;
        ad->code = (ad->code << 1) | (uint32_t)b;
    }
    return PEPFAP_OK;
}

#if PEPFAP_DEC_ASM
/* One restoring division step in AVR assembly for div_steps() and div8_steps() (the same step on
 * a 32- or a 24-bit register chain): SHIFT shifts the chain (dividend bits : remainder r) left by
 * one, leaving the remainder's 17th bit in the carry; then "if (carry || r >= d) { r -= d; q |= 1; }"
 * (q's bit 0 is 0 after the shift: inc sets it); RL, RH: the remainder's bytes. Labels 3 and 4
 * are its own (forward). */
#define DIV_STEP_ASM(SHIFT, Q, RL, RH)                                                             \
    SHIFT "    brcs 3f\n\t"                                                                        \
          "    cp   " RL ", %A[d]\n\t"                                                             \
          "    cpc  " RH ", %B[d]\n\t"                                                             \
          "    brcs 4f\n\t"                                                                        \
          "3:  sub  " RL ", %A[d]\n\t"                                                             \
          "    sbc  " RH ", %B[d]\n\t"                                                             \
          "    inc  " Q "\n\t"                                                                     \
          "4:\n\t"
/* n >= 1 steps, two per turn of the loop (issue 11: the loop's own 3 cycles a step were about
 * 20 % of the receiver's joy frames, three divisions per symbol): an odd n enters at the second
 * step of the turn with n + 1. n is an upper register (subi). */
#define DIV_LOOP_ASM(SHIFT, Q, RL, RH)                                                             \
    "    sbrs %[n], 0\n\t"                                                                         \
    "    rjmp 1f\n\t"                                                                              \
    "    subi %[n], 0xFF\n\t"                                                                      \
    "    rjmp 2f\n\t"                                                                              \
    "1:\n\t" DIV_STEP_ASM(SHIFT, Q, RL, RH) "2:\n\t" DIV_STEP_ASM(SHIFT, Q, RL, RH)                   \
    "    subi %[n], 2\n\t"                                                                         \
    "    brne 1b"
#endif

/* Restoring division in place: x = remainder (high 16 bits) : dividend bits, then quotient
 * bits (low 16 bits); each step shifts one dividend bit into the remainder and one quotient bit
 * in at the bottom. Needs x < d * 2^16; n steps. The remainder before the subtraction is below
 * 2d < 2^17: its 17th bit is the carry out of the shift. The high half is a register pair on
 * AVR, so a step is a 32-bit shift, a 16-bit compare and a 16-bit subtract. */
#if defined(__GNUC__)
__attribute__((noinline)) /* its few registers are call-clobbered ones: no stack; inlined, the
                             callers would save more (the stack of the receiver is measured) */
#endif
static uint32_t div_steps(uint32_t x, uint16_t d, uint8_t n)
{
#if PEPFAP_DEC_ASM
    /* The loop of the #else in AVR assembly (issue 11: the receiver's ranges of >= 256 levels
     * take three of these per symbol, about 22 cycles a step as avr-gcc compiles the C, 12
     * here), on x in place (the argument and result registers: no moves around the call): the
     * 32-bit shift x <<= 1 leaves the remainder's 17th bit in the carry; then
     * "if (top || hi >= d) { hi -= d; lo |= 1; }" (lo's bit 0 is 0 after the shift: inc sets it).
     * Same registers out for every input; n = 0 does nothing. */
    if (n)
        __asm__(DIV_LOOP_ASM("    lsl  %A[x]\n\t"
                             "    rol  %B[x]\n\t"
                             "    rol  %C[x]\n\t"
                             "    rol  %D[x]\n\t",
                             "%A[x]", "%C[x]", "%D[x]")
                : [x] "+r"(x), [n] "+d"(n)
                : [d] "r"(d)
                : "cc");
    return x;
#else
    /* the halves as 16-bit variables: avr-gcc then keeps them in call-clobbered registers (the
     * 32-bit form took 8 saved registers, i.e. 8 bytes of the receiver's deepest stack) */
    uint16_t hi = (uint16_t)(x >> 16), lo = (uint16_t)x;
    while (n--) {
        uint16_t top = hi & 0x8000u; /* the remainder's 17th bit after the shift */
        hi = (uint16_t)(hi << 1);
        if (lo & 0x8000u)
            hi |= 1u;
        lo = (uint16_t)(lo << 1);
        if (top || hi >= d) {
            hi = (uint16_t)(hi - d); /* mod 2^16: right, the true remainder is < d */
            lo |= 1u;
        }
    }
    return ((uint32_t)hi << 16) | lo; /* remainder : (dividend bits left) quotient bits */
#endif
}

static uint16_t div_inplace(uint32_t x, uint16_t d, uint8_t n)
{
    return (uint16_t)div_steps(x, d, n);
}

/* floor(num / d) for num < d * 2^14, d in 1..0xFFFF: num << 2 < d * 2^16, and after 14 steps
 * the 2 zero bits shifted in first sit above the 14 quotient bits. */
static uint16_t div_q14(uint32_t num, uint16_t d)
{
    return div_inplace(num << 2, d, 14u);
}

/* floor(num / d) for num < d * 2^17 (and num < 2^31), d in 1..0xFFFF: the top quotient bit
 * first, then 16 steps. */
static uint32_t div_q17(uint32_t num, uint16_t d)
{
    uint32_t top = 0;
    if ((uint16_t)(num >> 16) >= d) {
        top = 0x10000u;
        num -= (uint32_t)d << 16;
    }
    return top | div_inplace(num, d, 16u);
}

int32_t fba_arith_dec_target(const fba_arith_dec_t *ad, uint32_t total)
{
    uint32_t length = ad->high - ad->low + 1u;
    uint32_t cum, num;
    /* A valid stream keeps low <= code <= high; anything else is garbage, not arithmetic. */
    if (ad->code < ad->low || ad->code > ad->high || total == 0u || total > 16383u)
        return (int32_t)PEPFAP_ERR_SYMBOL;
    /* (code - low + 1) <= length <= 65536 and total <= 16383: the product stays below 2^30,
     * and the quotient below total < 2^14. */
    num = (ad->code - ad->low + 1u) * total - 1u;
    if (length == 65536u)
        cum = num >> 16;
    else if (length < 65536u && num < ((uint32_t)length << 14))
        cum = div_q14(num, (uint16_t)length);
    else
        cum = num / length; /* not reached: the quotient is below 2^14 */
    if (cum >= total)
        return (int32_t)PEPFAP_ERR_SYMBOL;
    return (int32_t)cum;
}

/* floor(length * c / total), length <= 65536, c <= total <= 16383: the quotient is at most
 * length (17 bits). */
static uint32_t scale(uint32_t length, uint32_t c, uint32_t total)
{
    uint16_t l16 = (uint16_t)length, c16 = (uint16_t)c; /* 16 x 16 bits: avr-gcc's __umulhisi3 */
    uint32_t num = length == 65536u ? (uint32_t)c16 << 16 : (uint32_t)l16 * c16;
    return div_q17(num, (uint16_t)total);
}

/* The renormalisation loop of spec 6.5 on the registers in ad, as written there (32-bit code:
 * a garbage code value outside [low, high] wraps as it does in the plain formulas). */
static pepfap_err_t renorm_plain(fba_arith_dec_t *ad, fba_bitr_t *r)
{
    unsigned b;
    pepfap_err_t e;
    for (;;) {
        if (ad->high < FBA_Q2) {
            /* nothing subtracted */
        } else if (ad->low >= FBA_Q2) {
            ad->code -= FBA_Q2;
            ad->low -= FBA_Q2;
            ad->high -= FBA_Q2;
        } else if (ad->low >= FBA_Q1 && ad->high < FBA_Q3) {
            ad->code -= FBA_Q1;
            ad->low -= FBA_Q1;
            ad->high -= FBA_Q1;
        } else {
            break;
        }
        e = fba_bitr_coded_bit(r, &b);
        if (e != PEPFAP_OK)
            return e;
        ad->low = 2u * ad->low;
        ad->high = 2u * ad->high + 1u;
        ad->code = (2u * ad->code) | (uint32_t)b;
    }
    return PEPFAP_OK;
}

static inline pepfap_err_t renorm16(fba_arith_dec_t *ad, fba_bitr_t *r, uint16_t low, uint16_t high,
                                    uint16_t code);

pepfap_err_t fba_arith_dec_consume(fba_arith_dec_t *ad, fba_bitr_t *r, uint32_t c_hi, uint32_t c_lo,
                                   uint32_t total)
{
    uint32_t length = ad->high - ad->low + 1u;
    if (total == 0u || c_lo >= c_hi || c_hi > total)
        return PEPFAP_ERR_SYMBOL;
    /* Invariant: 0 <= low <= high <= 0xFFFF. reset() starts there; the narrowing keeps
     * low <= high because length > 2^14 > total after every renormalisation, so the two
     * quotients differ; each renormalisation step keeps high < 2^15 before doubling. */
    if (ad->high <= FBA_TOP && ad->low <= ad->high && total <= 16383u) {
        uint16_t high = (uint16_t)(ad->low - 1u + scale(length, c_hi, total));
        uint16_t low = (uint16_t)(ad->low + scale(length, c_lo, total));
        if (ad->code >= low && ad->code <= high) /* always, on a valid stream */
            return renorm16(ad, r, low, high, (uint16_t)ad->code);
        ad->low = low;
        ad->high = high;
        return renorm_plain(ad, r);
    }
    /* the plain formulas (not reached from a reset decoder) */
    ad->high = ad->low - 1u + (length * c_hi) / total;
    ad->low = ad->low + (length * c_lo) / total;
    return renorm_plain(ad, r);
}

/* ---- intra symbols: the uniform model, decoded in one call ------------------------------------
 * Every symbol of an intra frame is coded with the uniform model of its range (n symbols:
 * cumul[k] = n - k), so target, find and consume collapse. With t = code - low + 1 and
 * length = high - low + 1 (spec 6.5):
 *   cum = floor((t * n - 1) / length),  symbol n - 1 - cum, c_hi = cum + 1, c_lo = cum,
 *   low' = low + floor(length * cum / n),  high' = low - 1 + floor(length * (cum + 1) / n).
 * With length = a * n + b (0 <= b < n) and b * cum = Q * n + R (0 <= R < n):
 *   floor(length * cum / n)       = a * cum + Q
 *   floor(length * (cum + 1) / n) = a * cum + Q + a + (R + b >= n ? 1 : 0)
 * (length * (cum + 1) = n * (a * (cum + 1) + Q) + R + b, and R + b < 2n). So three divisions
 * whose quotients are small: cum < n, a < 2^16 / n, Q < n. With n < 2^k (k <= 12) the
 * restoring division of div_steps() needs k, 17 - k and k steps: 17 + k in all instead of the
 * 14 + 17 + 17 of the general path, and no step is a 32-bit shift by a variable amount (the
 * alignments are 16 x 16-bit products with 2^(16-k) and 2^(k-1)). Then the renormalisation of
 * renorm16(). Same results as fba_arith_dec_target() + consume() with the uniform model for
 * every state and input (tests/test_fba_arith_dec.c checks against the plain formulas); states
 * outside the proven ranges (length 2^16: the first symbol after a reset; n >= 4096; registers
 * outside 0..0xFFFF or code outside [low, high]: garbage) take that general path. */

/* One step of the renormalisation loop of spec 6.5 on 16-bit registers with low <= code <= high
 * (renorm16(): then every subtraction leaves code in 0..0xFFFF and 2 * code + 1 never exceeds
 * 0xFFFF). The quadrant tests look at the top two bits only: high < Q2 and low >= Q2 are "top bits
 * equal", Q1 <= low, high < Q3 (with the top bits different) is "bit 14 of low set, of high
 * clear". The subtraction and the doubling in one: minus Q2 then doubled is just doubled (bit 15
 * leaves), minus Q1 then doubled is doubled minus 2^15, i.e. bit 15 flipped (mod 2^16).
 * renorm_flip() returns 0 when the loop ends here, else the flip (1: none, 0x8000: Q1); then
 * renorm_shift() doubles the registers with the next coded bit b. The one step of every
 * renormalisation loop below (the general one, the byte reader's, the fast runs'). */
#if defined(__GNUC__)
__attribute__((always_inline))
#endif
static inline uint16_t renorm_flip(uint16_t low, uint16_t high)
{
    if ((uint8_t)((uint8_t)(low >> 8) ^ (uint8_t)(high >> 8)) & 0x80u) /* low < Q2 <= high */
        return (uint16_t)((low & 0x4000u) && !(high & 0x4000u) ? 0x8000u : 0u); /* Q1 <= low, high < Q3 */
    return 1u; /* both below Q2, or both at or above it */
}

#if defined(__GNUC__)
__attribute__((always_inline))
#endif
static inline void renorm_shift(uint16_t *low, uint16_t *high, uint16_t *code, uint16_t flip, uint8_t b)
{
    flip &= 0x8000u;
    *low = (uint16_t)((uint16_t)(*low << 1) ^ flip);
    *high = (uint16_t)(((uint16_t)(*high << 1) | 1u) ^ flip);
    *code = (uint16_t)(((uint16_t)(*code << 1) | b) ^ flip);
}

/* The bits of renorm16(): a byte pointer and a mask instead of the 32-bit bit position, the
 * bits present counted down instead of comparisons with the end; the position moves by the
 * bits taken (avail0 - avail) plus the missing ones read as 0. */
typedef struct {
    const uint8_t *p;
    uint16_t avail, missing;
    uint8_t mask, zero_run, short_read;
} bitsrc_t;

#if defined(__GNUC__)
__attribute__((always_inline))
#endif
static inline uint8_t src_raw(bitsrc_t *s)
{
    uint8_t b;
    if (s->avail == 0u) { /* not there (yet): reads as 0 */
        s->missing++;
        s->short_read = 1;
        return 0u;
    }
    s->avail--;
    b = (*s->p & s->mask) != 0u;
    s->mask = (uint8_t)(s->mask >> 1);
    if (s->mask == 0u) {
        s->mask = 0x80u;
        s->p++;
    }
    return b;
}

/* One coded bit through the stuffing filter (fba_bitr_coded_bit(), step for step): 0 or 1,
 * or 2 for a stuffing error. A missing bit is not counted in the zero run. */
#if defined(__GNUC__)
__attribute__((always_inline))
#endif
static inline uint8_t src_coded(bitsrc_t *s)
{
    uint8_t b;
    if (s->avail == 0u)
        return src_raw(s);
    b = src_raw(s);
    if (s->zero_run != FBA_STUFF_RUN) {
        s->zero_run = (uint8_t)(b ? 0u : s->zero_run + 1u);
        return b;
    }
    if (b == 0u)
        return 2u;
    if (s->avail == 0u) /* the stuffed '1' is dropped; the next bit is the coded one */
        return src_raw(s);
    b = src_raw(s);
    s->zero_run = (uint8_t)(b ? 0u : 1u);
    return b;
}

static const uint8_t bit_msb[8] PEPFAP_FLASH = {0x80, 0x40, 0x20, 0x10, 0x08, 0x04, 0x02, 0x01};

/* The usual case of renorm16() in a loop of registers only: at least 24 bits there and a zero
 * run of at most FBA_STUFF_RUN - 16. The loop takes at most 16 coded bits (the interval length,
 * >= 1, doubles with every bit and stays <= 2^16), so no stuffing bit can come and no bit is
 * missing: every coded bit is the next raw bit, and the zero run is counted as
 * fba_bitr_coded_bit() counts it. (The byte after the 16th bit is loaded too: within the 24.)
 * Returns 0 when the state does not qualify (renorm16() then runs its general loop). */
#if defined(__GNUC__)
__attribute__((always_inline))
#endif
static inline int renorm16_fast(fba_arith_dec_t *ad, fba_bitr_t *r, uint16_t low, uint16_t high,
                                uint16_t code)
{
    const uint8_t *p;
    uint8_t cur, mask, zr = r->zero_run, n = 0;
    if (zr > FBA_STUFF_RUN - 16u || r->pos >= r->end || r->end - r->pos < 24u)
        return 0;
    p = r->data + (r->pos >> 3);
    cur = *p;
    mask = PEPFAP_RD_U8(&bit_msb[r->pos & 7u]);
    for (;;) {
        uint16_t flip = renorm_flip(low, high);
        uint8_t b;
        if (!flip)
            break;
        b = (uint8_t)((cur & mask) != 0u);
        mask = (uint8_t)(mask >> 1);
        if (!mask) {
            mask = 0x80u;
            cur = *++p;
        }
        zr = (uint8_t)(b ? 0u : zr + 1u);
        n++;
        renorm_shift(&low, &high, &code, flip, b);
    }
    r->pos += n;
    r->zero_run = zr;
    ad->code = code;
    ad->low = low;
    ad->high = high;
    return 1;
}

/* The renormalisation loop of consume() for registers known to fit 16 bits with
 * low <= code <= high (then every subtraction leaves code in 0..0xFFFF and 2 * code + 1 never
 * exceeds 0xFFFF, so 16-bit code is the 32-bit one). The quadrant tests look at the top two
 * bits only: high < Q2 and low >= Q2 are "top bits equal", Q1 <= low, high < Q3 (with the top
 * bits different) is "bit 14 of low set, of high clear". Same bits, positions, flags and
 * registers (after a stuffing error too) as renorm_plain(). */
#if defined(__GNUC__)
__attribute__((always_inline)) /* in both callers: the receiver's deepest stack runs through it */
#endif
static inline pepfap_err_t renorm16(fba_arith_dec_t *ad, fba_bitr_t *r, uint16_t low, uint16_t high,
                                    uint16_t code)
{
    uint32_t left;
    bitsrc_t src;
    uint16_t avail0;
    uint8_t b;
    pepfap_err_t e = PEPFAP_OK;
    if (renorm16_fast(ad, r, low, high, code))
        return PEPFAP_OK;
    left = r->pos < r->end ? r->end - r->pos : 0u;
    src.p = r->data + (r->pos >> 3);
    src.avail = avail0 = left > 0xFFFFu ? 0xFFFFu : (uint16_t)left; /* a symbol reads far fewer */
    src.missing = 0;
    src.mask = (uint8_t)(0x80u >> (r->pos & 7u));
    src.zero_run = r->zero_run;
    src.short_read = 0;
    for (;;) {
        uint16_t flip = renorm_flip(low, high);
        if (!flip)
            break;
        b = src_coded(&src);
        if (b > 1u) { /* the quadrant's subtraction is done, the doubling not (renorm_plain()) */
            uint16_t sub = (uint16_t)(flip & 0x8000u ? 0x4000u : (low & 0x8000u));
            low = (uint16_t)(low - sub);
            high = (uint16_t)(high - sub);
            code = (uint16_t)(code - sub);
            e = PEPFAP_ERR_STUFFING;
            break;
        }
        renorm_shift(&low, &high, &code, flip, b);
    }
    r->pos += (uint32_t)(uint16_t)(avail0 - src.avail) + src.missing;
    r->zero_run = src.zero_run;
    if (src.short_read)
        r->short_read = 1;
    ad->code = code;
    ad->low = low;
    ad->high = high;
    return e;
}

static const uint16_t pow2_16[16] PEPFAP_FLASH = {0x1u,    0x2u,    0x4u,    0x8u,    0x10u,   0x20u,
                                                   0x40u,   0x80u,   0x100u,  0x200u,  0x400u,  0x800u,
                                                   0x1000u, 0x2000u, 0x4000u, 0x8000u};
static const uint8_t nibble_length[16] PEPFAP_FLASH = {0, 1, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 4, 4, 4, 4};

/* Bits of n, 1 <= n < 4096 (the smallest k with n < 2^k), from a nibble table. */
static uint8_t bit_length12(uint16_t n)
{
    uint8_t h = (uint8_t)(n >> 8), l = (uint8_t)n;
    if (h)
        return (uint8_t)(8u + PEPFAP_RD_U8(&nibble_length[h & 15u]));
    if (l >> 4)
        return (uint8_t)(4u + PEPFAP_RD_U8(&nibble_length[l >> 4]));
    return PEPFAP_RD_U8(&nibble_length[l]);
}

/* floor(2^16 / n) for n = 2..255 (0 for n < 2, not used). */
static const uint16_t recip_small[256] PEPFAP_FLASH = {
    0, 0, 32768, 21845, 16384, 13107, 10922, 9362, 8192, 7281,
    6553, 5957, 5461, 5041, 4681, 4369, 4096, 3855, 3640, 3449,
    3276, 3120, 2978, 2849, 2730, 2621, 2520, 2427, 2340, 2259,
    2184, 2114, 2048, 1985, 1927, 1872, 1820, 1771, 1724, 1680,
    1638, 1598, 1560, 1524, 1489, 1456, 1424, 1394, 1365, 1337,
    1310, 1285, 1260, 1236, 1213, 1191, 1170, 1149, 1129, 1110,
    1092, 1074, 1057, 1040, 1024, 1008, 992, 978, 963, 949,
    936, 923, 910, 897, 885, 873, 862, 851, 840, 829,
    819, 809, 799, 789, 780, 771, 762, 753, 744, 736,
    728, 720, 712, 704, 697, 689, 682, 675, 668, 661,
    655, 648, 642, 636, 630, 624, 618, 612, 606, 601,
    595, 590, 585, 579, 574, 569, 564, 560, 555, 550,
    546, 541, 537, 532, 528, 524, 520, 516, 512, 508,
    504, 500, 496, 492, 489, 485, 481, 478, 474, 471,
    468, 464, 461, 458, 455, 451, 448, 445, 442, 439,
    436, 434, 431, 428, 425, 422, 420, 417, 414, 412,
    409, 407, 404, 402, 399, 397, 394, 392, 390, 387,
    385, 383, 381, 378, 376, 374, 372, 370, 368, 366,
    364, 362, 360, 358, 356, 354, 352, 350, 348, 346,
    344, 343, 341, 339, 337, 336, 334, 332, 330, 329,
    327, 326, 324, 322, 321, 319, 318, 316, 315, 313,
    312, 310, 309, 307, 306, 304, 303, 302, 300, 299,
    297, 296, 295, 293, 292, 291, 289, 288, 287, 286,
    284, 283, 282, 281, 280, 278, 277, 276, 275, 274,
    273, 271, 270, 269, 268, 267, 266, 265, 264, 263,
    262, 261, 260, 259, 258, 257};

/* x / n and x % n for n in 2..255, any 16-bit x, without division steps: q' = (x * r) >> 16 with
 * r = floor(2^16 / n) = (2^16 - s) / n, 0 <= s < n, is x / n - x * s / (n * 2^16) rounded down,
 * so q - 1 <= q' <= q for q = floor(x / n); then x - q' * n (no overflow: q' * n <= x) is below
 * 2n, and one correction step gives q and the remainder. A 16 x 16-bit product and an 8 x 16
 * one instead of up to 16 restoring steps (the demo link's intra ranges have n < 256). */
#if defined(__GNUC__)
__attribute__((always_inline)) /* a call per division costs more than its body */
#endif
static inline uint16_t divmod_small(uint16_t x, uint8_t n, uint16_t *rem)
{
    uint16_t q = fba_mulhi16(x, PEPFAP_RD_U16(&recip_small[n]));
    uint16_t rm = (uint16_t)(x - (uint16_t)((unsigned)q * n)); /* unsigned: 16-bit on AVR */
    if (rm >= n) {
        rm = (uint16_t)(rm - n);
        q++;
    }
    *rem = rm;
    return q;
}

uint16_t fba_arith_dec_divmod_small(uint16_t x, uint8_t n, uint16_t *rem) /* for the tests */
{
    return divmod_small(x, n, rem);
}

/* 8 restoring steps of div_steps() on the remainder rm and one byte of dividend bits: the
 * quotient byte (rm < d on entry: the quotient fits 8 bits). */
#if defined(__GNUC__)
__attribute__((always_inline))
#endif
static inline uint8_t div8_steps(uint16_t rm, uint8_t bits, uint16_t d)
{
#if PEPFAP_DEC_ASM
    /* the C below in AVR assembly (issue 11: avr-gcc's loop took about 20 cycles a step, this
     * 11): the 24-bit shift rm:bits <<= 1 leaves the remainder's 17th bit in the carry, then
     * "if (top || rm >= d) { rm -= d; bits |= 1; }" (bit 0 is 0 after the shift: inc sets it) */
    uint8_t i = 8;
    __asm__(DIV_LOOP_ASM("    lsl  %[q]\n\t"
                         "    rol  %A[r]\n\t"
                         "    rol  %B[r]\n\t",
                         "%[q]", "%A[r]", "%B[r]")
            : [r] "+r"(rm), [q] "+r"(bits), [n] "+d"(i)
            : [d] "r"(d)
            : "cc");
#else
    uint8_t i;
    for (i = 0; i < 8u; i++) {
        uint8_t top = (uint8_t)(rm >> 15); /* the remainder's 17th bit after the shift */
        rm = (uint16_t)((uint16_t)(rm << 1) | (uint8_t)(bits >> 7));
        bits = (uint8_t)(bits << 1);
        if (top || rm >= d) {
            rm = (uint16_t)(rm - d); /* mod 2^16: the true remainder is < d */
            bits |= 1u;
        }
    }
#endif
    return bits;
}

/* The narrowing of a uniform symbol of n = 2..255 (the demo link's intra ranges at fap_quant 8:
 * every symbol) on 16-bit registers with low <= code <= high, length = high - low + 1 in
 * 1..65536 (65536: the first symbol of a segment). u = code - low, x = t * n - 1 = u * n + n - 1:
 *   cum = floor(x / length) < n < 2^8: length = 2^16 gives x >> 16; else x < length * 2^8, so
 *   x >> 8 < length and 8 restoring steps shift the low byte through (the quotient bits come in
 *   at the bottom as the dividend bits leave: a 16-bit remainder, a carry and one byte);
 *   a, b = divmod(length, n) as divmod(length - 1, n) plus one (length itself may be 2^16);
 *   then the offsets as in fba_arith_dec_uniform() below, b * cum < n^2 < 2^16.
 * x from two 8 x 8-bit products (u's bytes times n: avr-gcc multiplies those in line).
 * Returns cum; *nlow, *nhigh: the bounds of the symbol (16-bit sums: they lie in [low, high]). */
#if defined(__GNUC__)
__attribute__((always_inline))
#endif
static inline uint8_t narrow_small(uint16_t low, uint16_t high, uint16_t code, uint8_t n, uint16_t *nlow,
                                   uint16_t *nhigh)
{
    uint16_t lm1 = (uint16_t)(high - low), u = (uint16_t)(code - low);
    uint16_t a, b, q, rem, lo_off, hi_off;
    /* x = u * n + n - 1 = xh * 2^8 + xl: xl = (u & 0xFF) * n + n - 1 <= 65279, then its carry */
    uint16_t xl = (uint16_t)((unsigned)(uint8_t)u * n + (unsigned)n - 1u);
    uint16_t rm = (uint16_t)((unsigned)(uint8_t)(u >> 8) * n + (unsigned)(xl >> 8)); /* x >> 8 */
    uint8_t bits = (uint8_t)xl, cum;
    if (lm1 == 0xFFFFu)
        cum = (uint8_t)(rm >> 8); /* x >> 16 */
    else
        cum = div8_steps(rm, bits, (uint16_t)(lm1 + 1u));
    a = divmod_small(lm1, n, &b);
    if (++b == n) { /* length = (lm1 + 1) = a * n + b */
        b = 0;
        a++;
    }
    q = divmod_small((uint16_t)((unsigned)(uint8_t)b * cum), n, &rem); /* unsigned: up to 254 * 254 */
    lo_off = (uint16_t)((uint16_t)(a * cum) + q);
    hi_off = (uint16_t)(lo_off + a + ((uint16_t)(rem + b) >= n ? 1u : 0u));
    *nlow = (uint16_t)(low + lo_off);
    *nhigh = (uint16_t)(low - 1u + hi_off);
    return cum;
}

/* ---- runs of uniform symbols, n = 2..4095 (fba_fast_*, fba_dec_internal.h) --------------------
 * The state of a run is 16-bit: registers, a byte pointer and a bit offset; a symbol is the
 * narrowing above and a renormalisation that takes its bits from one 16-bit window S of the
 * input (a symbol takes at most 16 coded bits, and with a zero run of at most FBA_STUFF_RUN - 16
 * no stuffing bit can come among them, so they are the next raw bits). */
int fba_fast_start(fba_fast_ad_t *f, const fba_arith_dec_t *ad, const fba_bitr_t *r)
{
    uint32_t bytes = r->end >> 3;
    if ((ad->low | ad->high | ad->code) > 0xFFFFu || ad->low > ad->code || ad->code > ad->high ||
        r->pos >= r->end || bytes > 0xFFFFu || (r->end & 7u))
        return 0;
    f->p = r->data + (r->pos >> 3);
    f->end = r->data + bytes;
    f->off = (uint8_t)(r->pos & 7u);
    f->zero_run = r->zero_run;
    f->low = (uint16_t)ad->low;
    f->high = (uint16_t)ad->high;
    f->code = (uint16_t)ad->code;
    return 1;
}

void fba_fast_end(const fba_fast_ad_t *f, fba_arith_dec_t *ad, fba_bitr_t *r)
{
    r->pos = (uint32_t)(uint16_t)(f->p - r->data) * 8u + f->off;
    r->zero_run = f->zero_run;
    ad->low = f->low;
    ad->high = f->high;
    ad->code = f->code;
}

static const uint8_t pow2_8[8] PEPFAP_FLASH = {1, 2, 4, 8, 16, 32, 64, 128};

/* The 16 raw bits from f->p / f->off, 0 for bits past the data; *avail: how many are there
 * (16 when all are). Three bytes moved left by off with multiplies (no shift loop). */
static uint16_t fast_window(const fba_fast_ad_t *f, uint8_t *avail)
{
    const uint8_t *p = f->p;
    uint8_t k = PEPFAP_RD_U8(&pow2_8[f->off]), left = 3;
    uint16_t s;
    if (f->end - p < 3) { /* the last bytes: only those there are read */
        left = (uint8_t)(f->end - p);
        *avail = (uint8_t)(8u * left - f->off);
        s = (uint16_t)((unsigned)(left ? p[0] : 0u) << 8);
        if (left > 1u)
            s = (uint16_t)(s | p[1]);
        return (uint16_t)(s * k); /* wraps mod 2^16: the bits moved out are consumed ones */
    }
    *avail = 16;
    s = (uint16_t)((uint16_t)(((unsigned)p[0] << 8) | p[1]) * k);
    return (uint16_t)(s | (uint16_t)((uint16_t)((unsigned)p[2] * k) >> 8)); /* unsigned: no int overflow */
}

/* The narrowing of a uniform symbol of n = 1..4095 (uniform_k(), and the fast runs of ranges of
 * 256..4095 levels): as narrow_small() above with the three divisions as restoring divisions
 * of k, 17 - k and k steps for n < 2^k (k = 1..12; the alignments are 16 x 16-bit products with
 * 2^(16-k) and 2^(k-1), no variable shift). lm1 = length - 1 and u = code - low:
 *   cum = floor(x / length), x = (u + 1) * n - 1: length = 2^16 gives x >> 16; else
 *     x * 2^(16-k) < length * 2^16 (u < length, n < 2^k): k steps;
 *   a, b = divmod(lm1, n) (lm1 * 2^(k-1) < 2^16 * n: 17 - k steps), plus one for length;
 *   Q, R = divmod(b * cum, n) (b * cum * 2^(16-k) < n * 2^16, cum * 2^(16-k) < 2^16: k steps).
 * Returns cum; *nlow, *nhigh the symbol's bounds. */
#if defined(__GNUC__)
__attribute__((always_inline)) /* a frame of its own would be on the receiver's deepest stack */
#endif
static inline uint16_t narrow_k(uint16_t low, uint16_t high, uint16_t code, uint16_t n, uint16_t *nlow,
                         uint16_t *nhigh)
{
    uint16_t lm1 = (uint16_t)(high - low), u = (uint16_t)(code - low), one, half, cum, a, b, lo_off;
    uint8_t k = bit_length12(n);
    uint32_t x;
    one = PEPFAP_RD_U16(&pow2_16[16u - k]);
    half = PEPFAP_RD_U16(&pow2_16[k - 1u]);
    if (lm1 == 0xFFFFu)
        cum = (uint16_t)(((uint32_t)u * n + n - 1u) >> 16);
    else /* unsigned: n * one wraps mod 2^16 on AVR (16-bit int); it is below 2^16 */
        cum = (uint16_t)div_steps((uint32_t)(uint16_t)(u + 1u) * (uint16_t)((unsigned)n * one) - one,
                                  (uint16_t)(lm1 + 1u), k);
    x = div_steps((uint32_t)lm1 * half, n, (uint8_t)(17u - k));
    a = (uint16_t)x;
    b = (uint16_t)((uint16_t)(x >> 16) + 1u);
    if (b == n) { /* length = lm1 + 1 = a * n + b */
        b = 0;
        a++;
    }
    x = div_steps((uint32_t)b * (uint16_t)(cum * one), n, k);
    lo_off = (uint16_t)((uint16_t)(a * cum) + (uint16_t)x);
    *nlow = (uint16_t)(low + lo_off);
    *nhigh = (uint16_t)(low - 1u + lo_off + a + ((uint16_t)((uint16_t)(x >> 16) + b) >= n ? 1u : 0u));
    return cum;
}

/* renorm16()'s loop with the 16-bit window s as the bit source (all there, no stuffing): the
 * registers and the zero run *zr updated, returns the bits taken. */
#if defined(__GNUC__)
__attribute__((always_inline))
#endif
static inline uint8_t fast_renorm(uint16_t *lowp, uint16_t *highp, uint16_t *codep, uint16_t s, uint8_t *zrp)
{
    uint16_t low = *lowp, high = *highp, code = *codep;
    uint8_t m = 0, zr = *zrp;
#if PEPFAP_DEC_ASM
    /* The C of the #else in AVR assembly (issue 11: avr-gcc kept the flip as a 16-bit value and
     * took about 45 cycles a bit, this 19, 26 with a Q1 subtraction): renorm_flip()'s tests on
     * the top bytes (eor: the N flag is bit 15 of low ^ high; sbrs/sbrc: bit 14), the Q1 flip of
     * bit 15 as a flip of bit 14 before the doubling (eor with 0x40), then renorm_shift() with the
     * top bit of S shifted into code through the carry, and the zero run: zr + 1, or 0 after a 1. */
    {
        uint8_t t, k40 = 0x40;
        __asm__("1:  mov  %[t], %B[lo]\n\t"
                "    eor  %[t], %B[hi]\n\t"
                "    brpl 2f\n\t"
                "    sbrs %B[lo], 6\n\t"
                "    rjmp 3f\n\t"
                "    sbrc %B[hi], 6\n\t"
                "    rjmp 3f\n\t"
                "    eor  %B[lo], %[k]\n\t"
                "    eor  %B[hi], %[k]\n\t"
                "    eor  %B[c], %[k]\n\t"
                "2:  lsl  %A[lo]\n\t"
                "    rol  %B[lo]\n\t"
                "    lsl  %A[hi]\n\t"
                "    rol  %B[hi]\n\t"
                "    inc  %A[hi]\n\t"
                "    inc  %[zr]\n\t"
                "    lsl  %A[s]\n\t"
                "    rol  %B[s]\n\t"
                "    rol  %A[c]\n\t"
                "    rol  %B[c]\n\t"
                "    sbrc %A[c], 0\n\t"
                "    clr  %[zr]\n\t"
                "    inc  %[m]\n\t"
                "    rjmp 1b\n\t"
                "3:"
                : [lo] "+r"(low), [hi] "+r"(high), [c] "+r"(code), [s] "+r"(s), [zr] "+r"(zr), [m] "+r"(m),
                  [t] "=&r"(t)
                : [k] "r"(k40)
                : "cc");
    }
#else
    for (;;) {
        uint16_t flip = renorm_flip(low, high);
        uint8_t b = (uint8_t)(s >> 15);
        if (!flip)
            break;
        zr = (uint8_t)(b ? 0u : zr + 1u);
        renorm_shift(&low, &high, &code, flip, b);
        s = (uint16_t)(s << 1);
        m++;
    }
#endif
    *lowp = low;
    *highp = high;
    *codep = code;
    *zrp = zr;
    return m;
}

uint16_t fba_fast_uniform(fba_fast_ad_t *f, uint16_t n)
{
    uint16_t low, high, code = f->code, s, cum;
    uint8_t m, zr = f->zero_run, avail;
    if (n <= 255u)
        cum = narrow_small(f->low, f->high, code, (uint8_t)n, &low, &high);
    else
        cum = narrow_k(f->low, f->high, code, n, &low, &high);
    s = fast_window(f, &avail);
    m = fast_renorm(&low, &high, &code, s, &zr);
    if (m > avail) /* it needs bits that are not there: the caller takes the general path */
        return 0xFFFFu;
    m = (uint8_t)(m + f->off);
    f->p += m >> 3;
    f->off = (uint8_t)(m & 7u);
    f->zero_run = zr;
    f->low = low;
    f->high = high;
    f->code = code;
    return cum;
}

/* The three functions below are out of line so that fba_arith_dec_uniform() keeps no frame
 * while the general path runs (the deepest stack of the receiver goes through it: measured). */
#if defined(__GNUC__)
#define UNIFORM_OUT_OF_LINE __attribute__((noinline))
#else
#define UNIFORM_OUT_OF_LINE
#endif

/* States and n outside the proven ranges of uniform_k(): the general path. */
UNIFORM_OUT_OF_LINE static int uniform_is_general(const fba_arith_dec_t *ad, uint16_t n)
{
    return ad->high > FBA_TOP || ad->low > ad->code || ad->code > ad->high || n == 0u || n > 4095u ||
           (ad->low == 0u && ad->high == FBA_TOP);
}

UNIFORM_OUT_OF_LINE static pepfap_err_t uniform_general(fba_arith_dec_t *ad, fba_bitr_t *r, uint16_t n,
                                                        uint16_t *cum_out)
{
    int32_t c = fba_arith_dec_target(ad, n);
    if (c < 0)
        return (pepfap_err_t)c;
    *cum_out = (uint16_t)c;
    return fba_arith_dec_consume(ad, r, (uint32_t)c + 1u, (uint32_t)c, n);
}

UNIFORM_OUT_OF_LINE static pepfap_err_t uniform_k(fba_arith_dec_t *ad, fba_bitr_t *r, uint16_t n,
                                                  uint16_t *cum_out)
{
    uint16_t low, high, code = (uint16_t)ad->code;
    uint16_t cum = narrow_k((uint16_t)ad->low, (uint16_t)ad->high, code, n, &low, &high);
    if (cum >= n)
        return PEPFAP_ERR_SYMBOL; /* not reached: code <= high */
    *cum_out = cum;
    return renorm16(ad, r, low, high, code);
}

pepfap_err_t fba_arith_dec_uniform(fba_arith_dec_t *ad, fba_bitr_t *r, uint16_t n, uint16_t *cum_out)
{
    if (uniform_is_general(ad, n))
        return uniform_general(ad, r, n, cum_out);
    return uniform_k(ad, r, n, cum_out);
}
