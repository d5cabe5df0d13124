/* SPDX-License-Identifier: Zlib */
/* pepfap_anim: transitions, idle behaviour and speech as PEP frames (include/pepfap_anim.h).
 * Q14 throughout; nothing depends on the width of int.
 *
 * Cost (issue 15: <= 4,000 AVR cycles per tick, mean and worst; make bench-anim-avr, whose load
 * "forced" lines up a blink and a saccade start with a transition and speech): no division and
 * no 32-bit shift loop in a tick. Products are 16 x 16 bit (pepfap_q14.h: four inline MULs on
 * AVR, the rounding without a shift; a q < 1 known to the caller skips the q = 1 branch); the
 * divisions by constants are exact multiply-shifts (tests/test_anim.c, integer_shortcuts, checks
 * them and the one-rounding smoothstep over their whole input ranges); 1 / n for the short blink
 * and saccade phases comes from a table. Only the regions on their way are interpolated, and four
 * started together share one clock, one curve and one run of values (synced), the right values
 * that follow their left ones not even kept (right_lazy). The work of an event is spread: a
 * saccade's direction from one random number at its start, its fixation drawn in the tick after
 * it; a blink's wait and its phases drawn in the two ticks after the one before, so its start
 * costs what any of its frames does. Where both sides are alike (an expression's), the right
 * eye and lid take the left one's result. AVR assembly for the inner loops (the interpolation,
 * the region clock, the LCG step, the frame copy); the plain C elsewhere gives the same bits
 * (tests/vec_anim.c on host, i686, s390x and AVR). */
#include "pepfap_anim.h"

#include <stddef.h> /* offsetof */
#include <string.h>

#include "pepfap_q14.h"    /* pepfap_mul_q14_u16 */
#include "pepfap_tables.h" /* PEPFAP_FLASH, pepfap_rd_i16: const tables in flash on AVR */

#define ONE PEPFAP_Q14_ONE
#define NVAL (PEPFAP_NUM_PEPS + PEPFAP_NUM_SIDED_PEPS)

/* q * x / 2^14, rounded half away from zero, for a factor q in [0, 1] (Q14; every caller's q is
 * an easing value, a scale of the config or a constant in that range) and an int16_t x (every
 * caller's x is a difference of two values within [-1, 1], or smaller): one 16 x 16 bit product
 * on magnitudes (pepfap_q14.h), so no negative number is shifted; |result| <= |x|, so it is an
 * int16_t too, and the callers' sums stay 16-bit (cheap on AVR). */
PEPFAP_INLINE int16_t mul_inline(pepfap_q14_t q, int16_t x)
{
    uint16_t ax = (uint16_t)(x < 0 ? (uint16_t)-(uint16_t)x : (uint16_t)x);
    uint16_t m = (uint16_t)pepfap_mul_q14_u16((uint16_t)q, ax);
    return (int16_t)(x < 0 ? -(int32_t)m : (int32_t)m);
}

/* mul(q, x) for a factor q < 1 known to the caller, given as q4 = 4q (so q4 < 2^16): the same
 * value (pepfap_q14.h: (4q |x| + 2^15) >> 16 == (q |x| + 2^13) >> 14). AVR: one rounded 16 x 16
 * upper half, no branch on q = 1 and no register moves around it; the sign as a branch into one
 * of two copies of it (no T flag to set and test: 3 to 4 cycles less, 34 bytes more a use). */
#if defined(__AVR__) && !defined(PEPFAP_NO_AVR_ASM)
PEPFAP_INLINE int16_t mul_lt1(uint16_t q4, int16_t x)
{
    uint16_t r;
    uint8_t mid;
    __asm__("sbrc %B[x], 7\n\t"
            "rjmp 1f\n\t"
            "mul %A[q], %A[x]\n\t"
            "mov %[mid], r1\n\t"
            "mul %B[q], %B[x]\n\t"
            "movw %A[r], r0\n\t"
            "mul %A[q], %B[x]\n\t"
            "add %[mid], r0\n\t"
            "adc %A[r], r1\n\t"
            "clr __zero_reg__\n\t"
            "adc %B[r], __zero_reg__\n\t"
            "mul %B[q], %A[x]\n\t"
            "add %[mid], r0\n\t"
            "adc %A[r], r1\n\t"
            "clr __zero_reg__\n\t"
            "adc %B[r], __zero_reg__\n\t"
            "lsl %[mid]\n\t"
            "adc %A[r], __zero_reg__\n\t"
            "adc %B[r], __zero_reg__\n\t"
            "rjmp 2f\n"
            "1:\n\t" /* x < 0: the product of |x|, negated */
            "com %B[x]\n\t"
            "neg %A[x]\n\t"
            "sbci %B[x], 0xFF\n\t"
            "mul %A[q], %A[x]\n\t"
            "mov %[mid], r1\n\t"
            "mul %B[q], %B[x]\n\t"
            "movw %A[r], r0\n\t"
            "mul %A[q], %B[x]\n\t"
            "add %[mid], r0\n\t"
            "adc %A[r], r1\n\t"
            "clr __zero_reg__\n\t"
            "adc %B[r], __zero_reg__\n\t"
            "mul %B[q], %A[x]\n\t"
            "add %[mid], r0\n\t"
            "adc %A[r], r1\n\t"
            "clr __zero_reg__\n\t"
            "adc %B[r], __zero_reg__\n\t"
            "lsl %[mid]\n\t"
            "adc %A[r], __zero_reg__\n\t"
            "adc %B[r], __zero_reg__\n\t"
            "com %B[r]\n\t"
            "neg %A[r]\n\t"
            "sbci %B[r], 0xFF\n"
            "2:"
            : [r] "=&d"(r), [mid] "=&r"(mid), [x] "+d"(x)
            : [q] "r"(q4));
    return (int16_t)r;
}
#else
PEPFAP_INLINE int16_t mul_lt1(uint16_t q4, int16_t x) { return mul_inline((pepfap_q14_t)(q4 >> 2), x); }
#endif

/* mul() out of line where a call is cheap enough (flash: the ATmega328P demo is tight): q = 1
 * gives x (what the product gives), else mul_lt1 of 4q (the same value, above; on AVR no abs
 * and negation of 16-bit values in C around the product). */
static int16_t mul(pepfap_q14_t q, int16_t x)
{
    if (q == ONE)
        return x;
    return mul_lt1((uint16_t)((uint16_t)q << 2), x);
}

/* The upper half of a 16 x 16 bit product (no rounding): the exact divisions by constants
 * below, (m * 52429) >> 19 == m / 10 and >> 18 == m / 5 for every m < 2^16. */
static uint16_t mulhi(uint16_t x, uint16_t y) { return (uint16_t)(pepfap_mul_u16(x, y) >> 16); }

/* 16384 / n for the short phases (a blink's closing and opening frames, a saccade): a table
 * up to 63 frames (2.5 s at 25 fps; the division for longer ones, which only a very high frame
 * rate makes). */
static const uint16_t q14_recip[64] PEPFAP_FLASH = {
    0,    16384, 8192, 5461, 4096, 3276, 2730, 2340, 2048, 1820, 1638, 1489, 1365, 1260, 1170, 1092,
    1024, 963,  910,  862,  819,  780,  744,  712,  682,  655,  630,  606,  585,  564,  546,  528,
    512,  496,  481,  468,  455,  442,  431,  420,  409,  399,  390,  381,  372,  364,  356,  348,
    341,  334,  327,  321,  315,  309,  303,  297,  292,  287,  282,  277,  273,  268,  264,  260};
static uint16_t recip(uint8_t n)
{
    if (n < 64u)
        return PEPFAP_RD_U16(&q14_recip[n]);
    return (uint16_t)(ONE / n);
}

/* int: every caller's sum is of two Q14 values (int arithmetic on every target, 16-bit on AVR) */
static pepfap_q14_t clamp1(int v) { return (pepfap_q14_t)(v > ONE ? ONE : v < -ONE ? -ONE : v); }

/* 1 - (1 + 6t) e^(-6t), divided by its value at t = 1 so that it ends at exactly 1: 65 points in
 * Q14 (t = k / 64, computed in double from the formula; test_anim.c checks the curve against
 * it), linear in between (at most 18 Q14 steps off the formula). */
static const int16_t damped[65] PEPFAP_FLASH = {
    0,     69,    259,   548,   917,   1349,  1829,  2347,  2890,  3452,  4023,  4597,  5171,  5738,  6296,  6841,  7373,
    7887,  8384,  8863,  9322,  9762,  10181, 10582, 10962, 11323, 11665, 11989, 12295, 12584, 12856, 13112, 13353,
    13579, 13792, 13991, 14177, 14352, 14515, 14668, 14811, 14944, 15068, 15184, 15292, 15393, 15486, 15574, 15655,
    15730, 15800, 15865, 15925, 15981, 16033, 16082, 16126, 16168, 16206, 16242, 16275, 16305, 16334, 16360, 16384};

/* round(x^2 (3 - 2x) / 2^28), halves up, for x in [0, 16384]: with y = x^2 = yh 2^16 + yl and
 * b = 3 - 2x, (y b + 2^27) >> 28 == (yh b + ((yl b) >> 16) + 2^11) >> 12, every term < 2^29
 * (the same value as the first form, x^2 split in 14-bit halves and rounded twice, for every x:
 * tests/test_anim.c integer_shortcuts). Three 16 x 16 products, all inline (no call for the
 * middle one), and the final >> 12 as two 16-bit shifts of the halves: avr-gcc shifts a 32-bit
 * value by 4 in a loop (some 30 cycles). v >> 12 <= 16384, so the upper half shifted by 4 fits
 * 16 bits, and the two pieces are bits 16..27 and 12..15 of v: the same bits as (v << 4) >> 16.
 * The blink and the breath call it directly (their x is in range: no clamp, no switch). */
static pepfap_q14_t smoothstep(uint16_t x)
{
    uint32_t y = pepfap_mul_u16(x, x), v;
    uint16_t b = (uint16_t)(3u * ONE - 2u * x);
    v = pepfap_mul_u16((uint16_t)(y >> 16), b) + (uint16_t)(pepfap_mul_u16((uint16_t)y, b) >> 16) + 2048u;
    return (pepfap_q14_t)(uint16_t)((uint16_t)((uint16_t)(v >> 16) << 4) | (uint16_t)((uint16_t)v >> 12));
}

/* The damped curve at x in [0, 16384]: the table, linear in between. A segment's rise d = d1 -
 * d0 is below 2^10 (the curve rises, by at most 518), so (d f + 128) >> 8 for the fraction f <
 * 256 is dh f + ((dl f + 128) >> 8) on d's bytes dh, dl: dl f + 128 < 2^16 and dh f < 2^10, two
 * 8 x 8 bit products (one MUL each on AVR) instead of a 16 x 16 bit one and a 32-bit sum; the
 * same value. */
static pepfap_q14_t damped_ease(uint16_t x)
{
    uint8_t k = (uint8_t)(x >> 8), f = (uint8_t)x; /* 64 segments of 256 */
    int16_t d0;
    uint16_t d, lo, hi;
    if (k >= 64u)
        return ONE;
    d0 = pepfap_rd_i16(&damped[k]);
    d = (uint16_t)(pepfap_rd_i16(&damped[k + 1u]) - d0);
    lo = (uint16_t)((uint16_t)((uint8_t)d * f) + 128u);
    hi = (uint16_t)((uint8_t)(d >> 8) * f);
    return (pepfap_q14_t)(d0 + (int16_t)(uint16_t)(hi + (uint16_t)(uint8_t)(lo >> 8)));
}

pepfap_q14_t pepfap_ease(pepfap_ease_t ease, pepfap_q14_t t)
{
    uint16_t x = (uint16_t)(t < 0 ? 0 : t > ONE ? ONE : t);
    switch (ease) {
    case PEPFAP_EASE_INOUT:
        return smoothstep(x);
    case PEPFAP_EASE_DAMPED:
        return damped_ease(x);
    default:
        return (pepfap_q14_t)x;
    }
}

/* ---- values by region ------------------------------------------------------------------------- */

/* Value j (0..17: value[0..11], then right[0..5]) of a frame. */
static pepfap_q14_t *val(pepfap_pep_frame_t *f, unsigned j)
{
    return j < PEPFAP_NUM_PEPS ? &f->value[j] : &f->right[j - PEPFAP_NUM_PEPS];
}


/* base[k] = from[k] + e * (to[k] - from[k]) for k < n, rounded as mul() (e < 1: the caller
 * copies at e = 1): the difference as a 16-bit magnitude (it can be 2, beyond int16_t), the
 * product below it, so the sum lies between from and to. Every caller's from and to are the
 * same element of a->from and a->to. */
#if defined(__AVR__) && !defined(PEPFAP_NO_AVR_ASM)
/* AVR: one loop in assembly, 39 to 43 cycles a value (avr-gcc's took 61): `to` read at its fixed
 * displacement from `from` (the next member of pepfap_anim_t), the sign as the branch into one
 * of two copies of the body (adding or subtracting the product: no T flag to set and test), the
 * product pepfap_mulhi_round_u16()'s (pepfap_q14.h: (4e d + 2^15) >> 16 == (e d + 2^13) >> 14). */
#define TO_OFF (offsetof(pepfap_anim_t, to) - offsetof(pepfap_anim_t, from))
typedef char to_off_fits_ldd[TO_OFF + 1u <= 63u && TO_OFF == sizeof(pepfap_pep_frame_t) ? 1 : -1];
/* m = (e4 t + 2^15) >> 16 (the rounded upper half of the 16 x 16 bit product, z = 0), in each of
 * the loop's two copies */
#define LERP_PRODUCT                                                                                                   \
    "mul %A[e4], %A[t]\n\tmov %[mid], r1\n\tmul %B[e4], %B[t]\n\tmovw %A[m], r0\n\t"                                 \
    "mul %A[e4], %B[t]\n\tadd %[mid], r0\n\tadc %A[m], r1\n\tadc %B[m], %[z]\n\t"                                    \
    "mul %B[e4], %A[t]\n\tadd %[mid], r0\n\tadc %A[m], r1\n\tadc %B[m], %[z]\n\t"                                    \
    "lsl %[mid]\n\tadc %A[m], %[z]\n\tadc %B[m], %[z]\n\t"
static void lerp_run(pepfap_q14_t *base, const pepfap_q14_t *from, const pepfap_q14_t *to, uint8_t n, uint16_t e)
{
    uint16_t e4 = (uint16_t)(e << 2), f, t, m;
    uint8_t mid, z;
    (void)to;
    (void)sizeof(to_off_fits_ldd);
    __asm__ volatile("clr %[z]\n"
                     "1:\n\t"
                     "ldd %A[t], Z+%[off]\n\t"
                     "ldd %B[t], Z+%[off]+1\n\t"
                     "ld %A[f], Z+\n\t"
                     "ld %B[f], Z+\n\t"
                     "sub %A[t], %A[f]\n\t"
                     "sbc %B[t], %B[f]\n\t"
                     "brlt 3f\n\t" /* to < from: the magnitude, subtracted (second copy) */
                     LERP_PRODUCT
                     "add %A[f], %A[m]\n\t"
                     "adc %B[f], %B[m]\n\t"
                     "st X+, %A[f]\n\t"
                     "st X+, %B[f]\n\t"
                     "dec %[n]\n\t"
                     "brne 1b\n\t"
                     "rjmp 4f\n"
                     "3:\n\t"
                     "com %B[t]\n\t"
                     "neg %A[t]\n\t"
                     "sbci %B[t], 0xFF\n\t"
                     LERP_PRODUCT
                     "sub %A[f], %A[m]\n\t"
                     "sbc %B[f], %B[m]\n\t"
                     "st X+, %A[f]\n\t"
                     "st X+, %B[f]\n\t"
                     "dec %[n]\n\t"
                     "brne 1b\n"
                     "4:\n\t"
                     "clr __zero_reg__"
                     : [f] "=&r"(f), [t] "=&d"(t), [m] "=&r"(m), [mid] "=&r"(mid), [z] "=&r"(z), "+z"(from),
                       "+x"(base), [n] "+r"(n)
                     : [e4] "r"(e4), [off] "I"(TO_OFF)
                     : "memory");
}
#else
static void lerp_run(pepfap_q14_t *base, const pepfap_q14_t *from, const pepfap_q14_t *to, uint8_t n, uint16_t e)
{
    do {
        pepfap_q14_t f = *from++, t = *to++;
        if (t >= f)
            *base = (pepfap_q14_t)(f + (pepfap_q14_t)pepfap_mul_q14_u16(e, (uint16_t)((uint16_t)t - (uint16_t)f)));
        else
            *base = (pepfap_q14_t)(f - (pepfap_q14_t)pepfap_mul_q14_u16(e, (uint16_t)((uint16_t)f - (uint16_t)t)));
        base++;
    } while (--n != 0u);
}
#endif

/* The first PEP id of each region (Table 1 order), and the end; the sided PEPs (ids < 6) are
 * regions 0 and 1, so a region's right values have the same ids. */
static const uint8_t region_first[5] PEPFAP_FLASH = {0, 3, 6, 10, 12};

static unsigned region_of(unsigned j)
{
    unsigned id = j < PEPFAP_NUM_PEPS ? j : j - PEPFAP_NUM_PEPS;
    return id < 3u ? 0u : id < 6u ? 1u : id < 10u ? 2u : 3u;
}

/* ---- random ----------------------------------------------------------------------------------- */

/* A 32-bit linear congruential generator (Numerical Recipes' constants), of which only bits 8
 * to 31 are used (bit k of an LCG modulo 2^32 repeats every 2^(k+1) numbers): one 32-bit
 * multiply (the three variable-length 32-bit shifts of a xorshift are loops on AVR and cost
 * more). Plenty for blink timing and glances; one number gives several fields (drift: both axes;
 * a saccade: yaw, pitch and its length). */
#if defined(__AVR__) && !defined(PEPFAP_NO_AVR_ASM)
/* r * 1664525 + 1013904223 mod 2^32 on the bytes: 1664525 = 0x19660D, so nine 8 x 8 bit MULs
 * (the partial products below bit 32), then the constant added as the subtraction of its
 * negative 0xC3910CA1 (AVR has no add-immediate). libgcc's __mulsi3 forms all sixteen, and
 * avr-gcc saves eight registers around it. tests/vec_anim.c (simavr) checks it. */
static uint32_t lcg_next(uint32_t r)
{
    uint32_t p;
    uint8_t k, z;
    __asm__("ldi %[k], 0x0D\n\t"
            "mul %A[r], %[k]\n\t"
            "movw %A[p], r0\n\t"
            "mul %C[r], %[k]\n\t"
            "movw %C[p], r0\n\t"
            "mul %B[r], %[k]\n\t"
            "clr %[z]\n\t"
            "add %B[p], r0\n\t"
            "adc %C[p], r1\n\t"
            "adc %D[p], %[z]\n\t"
            "mul %D[r], %[k]\n\t"
            "add %D[p], r0\n\t"
            "ldi %[k], 0x66\n\t"
            "mul %A[r], %[k]\n\t"
            "add %B[p], r0\n\t"
            "adc %C[p], r1\n\t"
            "adc %D[p], %[z]\n\t"
            "mul %B[r], %[k]\n\t"
            "add %C[p], r0\n\t"
            "adc %D[p], r1\n\t"
            "mul %C[r], %[k]\n\t"
            "add %D[p], r0\n\t"
            "ldi %[k], 0x19\n\t"
            "mul %A[r], %[k]\n\t"
            "add %C[p], r0\n\t"
            "adc %D[p], r1\n\t"
            "mul %B[r], %[k]\n\t"
            "add %D[p], r0\n\t"
            "clr __zero_reg__\n\t"
            "subi %A[p], 0xA1\n\t"
            "sbci %B[p], 0x0C\n\t"
            "sbci %C[p], 0x91\n\t"
            "sbci %D[p], 0xC3"
            : [p] "=&d"(p), [k] "=&d"(k), [z] "=&r"(z)
            : [r] "r"(r));
    return p;
}
#else
static uint32_t lcg_next(uint32_t r) { return (uint32_t)(r * 1664525u + 1013904223u); }
#endif

static uint32_t rnd(pepfap_anim_t *a)
{
    a->rng = lcg_next(a->rng);
    return a->rng;
}

/* Uniform in [0, 16384). */
/* (the upper half shifted by 2: no 32-bit shift) */
static uint16_t rnd_q14(pepfap_anim_t *a) { return (uint16_t)((uint16_t)(rnd(a) >> 16) >> 2); }

/* ms * fps / 1000 by a multiply with fps * 2^16 / 1000 (set once in init): no division per
 * tick. ms is capped at one minute, so the product stays below 2^32. */
static uint16_t ms_to_frames(const pepfap_anim_t *a, uint16_t ms)
{
    /* a 16 x 16 bit product (ms <= 60000), its upper half rounded */
    uint32_t f = (pepfap_mul_u16((uint16_t)(ms > 60000u ? 60000u : ms), a->frames_per_ms16) + 32768u) >> 16;
    return (uint16_t)f;
}

/* (u * k) >> 14 for u < 2^14, k < 2^16: the upper half of (4u) k, one 16 x 16 product */
static uint16_t mul_shr14(uint16_t u, uint16_t k) { return mulhi((uint16_t)(u << 2), k); }

/* ---- idle: blinks ------------------------------------------------------------------------------ */

/* The wait to the next blink from a random number r (its top 14 bits). */
static void schedule_blink(pepfap_anim_t *a, uint32_t r)
{
    /* 1000 + 6000 u^2 ms: 1 to 7 s, mean 3 s, most of them short */
    uint16_t u = (uint16_t)((uint16_t)(r >> 16) >> 2), ms = (uint16_t)(1000u + mul_shr14(mul_shr14(u, u), 6000u)), ph, pl;
    if (a->cfg.blink_rate <= 0) {
        a->blink_wait = 65535u;
        return;
    }
    /* a higher rate, a shorter wait (1/rate set in init): (ms * per_rate16 mod 2^32) >> 16 for
     * ms < 2^13, per_rate16 = ph 2^16 + pl, is ms ph + ((ms pl) >> 16), mod 2^16 */
    ph = (uint16_t)(a->per_rate16 >> 16);
    pl = (uint16_t)a->per_rate16;
    ms = (uint16_t)((uint16_t)(ms * ph) + mulhi(ms, pl));
    a->blink_wait = ms_to_frames(a, ms);
    if (a->blink_wait == 0u)
        a->blink_wait = 1u;
}

/* The next blink, planned over the two ticks after a blink (and in init), not in the costlier
 * ones of its start and end. The wait: a double blink (may_double, bits 8..15 of one random
 * number: 21 / 256, about 1 in 12) 100 ms on, the same again; else the wait from its top bits,
 * and new phases to draw (blink_close 0). */
static void plan_wait(pepfap_anim_t *a, uint8_t may_double)
{
    uint32_t r = rnd(a);
    if (may_double && !a->blink_again && (uint8_t)((uint16_t)r >> 8) < 21u) {
        a->blink_again = 1;
        a->blink_wait = ms_to_frames(a, 100u);
        if (a->blink_wait == 0u)
            a->blink_wait = 1u;
    } else {
        a->blink_again = 0;
        a->blink_close = 0;
        schedule_blink(a, r);
    }
}

/* Then its closing (70 to 94 ms) and opening (160 to 259 ms) frames, from the two top bytes of a
 * second random number, in a tick after that. */
static void plan_phases(pepfap_anim_t *a)
{
    uint32_t r = rnd(a);
    uint8_t c = (uint8_t)ms_to_frames(a, (uint16_t)(70u + ((uint16_t)((uint8_t)(r >> 24) * 25u) >> 8)));
    uint8_t o = (uint8_t)ms_to_frames(a, (uint16_t)(160u + ((uint16_t)((uint8_t)(r >> 16) * 100u) >> 8)));
    a->blink_close = c ? c : 1u;
    a->blink_open = o ? o : 1u;
    a->blink_rc = recip(a->blink_close); /* 1 / phase, once a blink, from the table */
    a->blink_ro = recip(a->blink_open);
}

/* How closed the lids are in this frame of a blink, Q14: up to 1 over the closing frames, down
 * over the opening ones, smoothed. */
static pepfap_q14_t blink_amount(const pepfap_anim_t *a)
{
    /* 16-bit products: p * (2^14 / c) < 2^14 for p < c, likewise for the opening */
    uint16_t p = a->blink_pos, c = a->blink_close, o = a->blink_open, t;
    if (p == c) /* the closed frame: exactly 1 */
        t = ONE;
    else if (p < c)
        t = (uint16_t)(p * a->blink_rc);
    else
        t = (uint16_t)((uint16_t)(c + o - p) * a->blink_ro);
    return smoothstep(t); /* t <= 16384 */
}

static pepfap_q14_t step_blink(pepfap_anim_t *a)
{
    pepfap_q14_t b = 0;
    if (a->blink_pos) {
        b = blink_amount(a);
        if (++a->blink_pos > a->blink_close + a->blink_open) {
            a->blink_pos = 0;
            a->blink_wait = 0; /* the next one: its wait in the next tick, its phases after */
        }
        return b;
    }
    if (a->blink_wait == 0u)
        plan_wait(a, 1u);
    else if (a->blink_close == 0u)
        plan_phases(a);
    if (a->blink_wait != 65535u && --a->blink_wait == 0u) {
        if (a->blink_close == 0u) /* a wait of one frame (a frame rate of 1) */
            plan_phases(a);
        a->blink_pos = 1u;
        b = blink_amount(a);
        a->blink_pos++;
    }
    return b;
}

/* ---- idle: gaze -------------------------------------------------------------------------------- */

static void step_gaze(pepfap_anim_t *a, unsigned idle)
{
    unsigned k;
    if ((idle & PEPFAP_IDLE_SACCADE) && !a->saccade_pos && a->saccade_wait == 0u) {
        /* the fixation after a saccade, 0.8 to 3 s: a random number of its own, in the tick
         * after the move rather than the costlier ones of its start and end */
        a->saccade_wait = ms_to_frames(a, (uint16_t)(800u + mul_shr14(rnd_q14(a), 2200u)));
        if (a->saccade_wait == 0u)
            a->saccade_wait = 1u;
    }
    if ((idle & PEPFAP_IDLE_SACCADE) && !a->saccade_pos && --a->saccade_wait == 0u) {
        /* a new direction from one random number: yaw within +-0.35 (bits 16..31), pitch within
         * +-0.2 (bits 8..14, the middle of each of 128 steps) of the expression's gaze, one or
         * two frames (bit 15) */
        uint32_t r = rnd(a);
        uint16_t lo = (uint16_t)r;
        int16_t yaw = (int16_t)((int16_t)mulhi((uint16_t)(r >> 16), 11469u) - 5734);
        int16_t pitch = (int16_t)((int16_t)mulhi((uint16_t)((uint16_t)(lo << 1) & 0xFE00u) | 0x100u, 6554u) - 3277);
        a->gaze_from[0] = a->gaze_now[0];
        a->gaze_from[1] = a->gaze_now[1];
        a->gaze_to[0] = mul(a->cfg.gaze_scale, yaw);
        a->gaze_to[1] = mul(a->cfg.gaze_scale, pitch);
        a->saccade_len = (uint8_t)((a->cfg.fps >= 40u ? 2u : 1u) + (lo & 0x8000u ? 1u : 0u));
        a->saccade_pos = 1;
        a->saccade_r = recip(a->saccade_len);
    }
    if (a->saccade_pos) {
        pepfap_q14_t e = (pepfap_q14_t)(a->saccade_pos >= a->saccade_len ? ONE : (uint16_t)(a->saccade_pos * a->saccade_r));
        for (k = 0; k < 2u; k++)
            a->gaze_now[k] = (pepfap_q14_t)(a->gaze_from[k] + mul(e, (int16_t)(a->gaze_to[k] - a->gaze_from[k])));
        if (++a->saccade_pos > a->saccade_len) {
            a->saccade_pos = 0;
            a->saccade_wait = 0; /* there: the fixation drawn in the next tick */
        }
    }
    if (idle & PEPFAP_IDLE_DRIFT) {
        /* a slow random walk pulled back to 0: steps of at most 0.004, 1/32 of the way home; one
         * random number gives both axes (its top two 14-bit fields) */
        uint32_t r = rnd(a);
        for (k = 0; k < 2u; k++) {
            /* 16-bit arithmetic on offsets (no 32-bit division: a library call on AVR): a step
             * in -128..127 (a 14-bit random field / 64, floored), scaled, then 1/32 of the way
             * back to 0 (on the magnitude) */
            /* the 14-bit field (r >> 4 or r >> 18) / 64 is bits 10..17 or 24..31 of r: a byte */
            int16_t step = (int16_t)((int16_t)(k ? (uint8_t)((uint16_t)(r >> 8) >> 2) : (uint8_t)(r >> 24)) - 128);
            int16_t d = (int16_t)(a->drift[k] + mul(a->cfg.gaze_scale, step));
            d = (int16_t)(d >= 0 ? d - (d >> 5) : d + ((int16_t)-d >> 5));
            a->drift[k] = d;
        }
    }
}

/* ---- idle: breath ------------------------------------------------------------------------------- */

/* 0..1 over a 4 s breath: in and out as a smoothed triangle. */
static pepfap_q14_t breath(pepfap_anim_t *a)
{
    uint16_t ph = a->breath_pos, tri = (uint16_t)((ph < 32768u ? ph : (uint16_t)(65535u - ph)) >> 1);
    a->breath_pos = (uint16_t)(ph + a->breath_inc); /* a phase that wraps every 4 s */
    return smoothstep(tri); /* tri < 16384 */
}

/* ---- speech ------------------------------------------------------------------------------------ */

/* Mouth shape per MPEG-4 viseme: PEPs 3.1 (lips part), 3.3 (pushed forward), 3.4 (corners apart),
 * 4.1 (jaw down), Q14. Chosen by hand from the lab's viseme targets (ref/spec/fap-files-and-data.md
 * B.1: open vowels open the jaw most, 'o'/'u' round and push the lips, 'i'/'e' spread them,
 * bilabials close and press the lips, labiodentals tuck the lower lip). */
static const int16_t viseme_mouth[15][4] PEPFAP_FLASH = {
    {0, 0, 0, 0},                /* 0 none: at rest */
    {-9830, 0, 0, 0},            /* 1 p b m: closed, pressed (-0.6) */
    {-3277, -1638, 0, 1638},     /* 2 f v: lower lip to the teeth */
    {3277, 0, 0, 3277},          /* 3 th */
    {3277, 0, 1638, 3277},       /* 4 t d */
    {4915, 0, 0, 4915},          /* 5 k g */
    {3277, 6554, -1638, 2458},   /* 6 ch j sh: rounded, forward */
    {2458, 0, 3277, 1638},       /* 7 s z: teeth together, spread */
    {3277, 0, 1638, 3277},       /* 8 n l */
    {3277, 4915, -1638, 3277},   /* 9 r */
    {11469, 0, 1638, 13107},     /* 10 a: wide open (0.7, jaw 0.8) */
    {6554, 0, 6554, 6554},       /* 11 e */
    {4096, 0, 11469, 3277},      /* 12 i: spread */
    {8192, 9830, -6554, 8192},   /* 13 o: round */
    {3277, 14746, -9830, 3277},  /* 14 u: round, pushed */
};


static void step_speech(pepfap_anim_t *a, pepfap_pep_frame_t *out)
{
    uint32_t t_ms = a->speech_ms;
    const pepfap_viseme_key_t *key, *next = NULL;
    const int16_t *target, *target_next = NULL;
    int16_t w = 0;
    unsigned k, v;
    while (a->track_key + 1u < a->track_len && a->track[a->track_key + 1u].start_ms <= t_ms)
        a->track_key++;
    key = &a->track[a->track_key];
    if (a->track_key + 1u < a->track_len)
        next = key + 1;
    v = key->viseme;
    target = viseme_mouth[v];
    /* Coarticulation: in the last 80 ms of a viseme the mouth already moves toward the next
     * one (up to half way), then a one-pole smoothing at about 40 ms. A bilabial closure is
     * reached exactly in its frame: p, b and m must close the lips to sound. The weight
     * (80 - left) * 8192 / 80 is m / 5 for m = (80 - left) * 512 < 2^16: a multiply-shift. */
    if (next) {
        uint32_t left = next->start_ms - t_ms;
        target_next = viseme_mouth[next->viseme];
        if (left < 80u && v != 1u)
            w = (int16_t)(mulhi((uint16_t)((80u - (uint16_t)left) * 512u), 52429u) >> 2);
    }
    /* 16-bit sums: the shapes, their blends and the smoothed mouth lie within the table's
     * [-0.6, 0.9], their differences within +-1.5, the mouth plus a value within +-1.9 */
    {
        int16_t goal[4];
        pepfap_q14_t *m = a->mouth;
        uint16_t w4 = (uint16_t)((uint16_t)w << 2); /* w <= 8192 */
        for (k = 0; k < 4u; k++) {
            int16_t g = pepfap_rd_i16(&target[k]);
            if (w4)
                g = (int16_t)(g + mul_lt1(w4, (int16_t)(pepfap_rd_i16(&target_next[k]) - g)));
            goal[k] = g;
        }
        k = 0;
        if (v == 1u)
            m[k++] = goal[0];
        for (; k < 4u; k++)
            m[k] = (pepfap_q14_t)(m[k] + mul_lt1(4u * 10923u, (int16_t)(goal[k] - m[k]))); /* 2/3 a frame */
        out->value[PEPFAP_PEP_3_1] = clamp1(out->value[PEPFAP_PEP_3_1] + m[0]);
        out->value[PEPFAP_PEP_3_3] = clamp1(out->value[PEPFAP_PEP_3_3] + m[1]);
        out->value[PEPFAP_PEP_3_4] = clamp1(out->value[PEPFAP_PEP_3_4] + m[2]);
        out->value[PEPFAP_PEP_4_1] = clamp1(out->value[PEPFAP_PEP_4_1] + m[3]);
    }
    a->speech_ms += a->ms_per_frame; /* the speech clock in whole ms, exact over time: */
    a->speech_rem = (uint8_t)(a->speech_rem + a->ms_rem);
    if (a->speech_rem >= a->cfg.fps) {
        a->speech_rem = (uint8_t)(a->speech_rem - a->cfg.fps);
        a->speech_ms++;
    }
    if (!next && t_ms >= key->start_ms + 200u) {
        a->speaking = 0; /* the last key held 200 ms: the mouth is the expression's again */
        a->track = NULL;
    }
}

/* ---- transitions --------------------------------------------------------------------------------- */

/* The values of PEP ids [lo, hi) (one region, or all of them) at curve value e: at e = 1 their
 * targets, else interpolated; the right values of the sided ids (< 6) along (unless right_lazy):
 * one whose from and to are its left value's (right_same, set by pepfap_anim_target: an
 * expression, both sides alike) takes the left one's result, the same inputs, the same bits, no
 * product. */
static void range_values(pepfap_anim_t *a, uint8_t lo, uint8_t hi, pepfap_q14_t e)
{
    uint8_t j, end = (uint8_t)(hi < PEPFAP_NUM_SIDED_PEPS ? hi : PEPFAP_NUM_SIDED_PEPS), same;
    if (a->right_lazy)
        end = lo; /* the right values are the left ones: not kept */
    if (e == ONE) {
        for (j = lo; j < hi; j++)
            a->base.value[j] = a->to.value[j];
        for (j = lo; j < end; j++)
            a->base.right[j] = a->to.right[j];
        return;
    }
    lerp_run(&a->base.value[lo], &a->from.value[lo], &a->to.value[lo], (uint8_t)(hi - lo), (uint16_t)e);
    if (lo < end) {
        pepfap_q14_t *b = &a->base.right[lo];
        const pepfap_q14_t *v = &a->base.value[lo];
        same = (uint8_t)(a->right_same >> lo);
        j = (uint8_t)(end - lo);
        do {
            if (same & 1u)
                *b = *v;
            else
                lerp_run(b, &a->from.right[b - a->base.right], &a->to.right[b - a->base.right], 1u, (uint16_t)e);
            b++;
            v++;
            same = (uint8_t)(same >> 1);
        } while (--j != 0u);
    }
}

/* A region's clock for a tick: if it is not at its last frame, elapsed one more and t = elapsed
 * / frames advanced (step and remainder, exact), the new t returned; else nothing changed and
 * 0xFFFF returned (t <= 16384 otherwise). */
#define CLOCK_ARRIVED 0xFFFFu
#if defined(__AVR__) && !defined(PEPFAP_NO_AVR_ASM)
/* AVR: avr-gcc keeps the region pointer in X (no displacement loads: an ADIW/SBIW pair around
 * each field, some 70 cycles a region); here through Y or Z with LDD/STD at the fields' offsets,
 * the remainder's register reused for elapsed: some 40. The same arithmetic as the C below
 * (16-bit sums; t_rem + t_step_rem < 2 frames < 2^16). tests/vec_anim.c (simavr) checks it. */
#define RG_OFF(m) offsetof(struct pepfap_anim_region_s, m)
typedef char region_layout_fits_ldd[RG_OFF(t_step_rem) + 1u <= 63u && sizeof(((struct pepfap_anim_region_s *)0)->frames) == 2u ? 1 : -1];
PEPFAP_INLINE uint16_t clock_tick(struct pepfap_anim_region_s *g)
{
    uint16_t t, r, fr, s;
    (void)sizeof(region_layout_fits_ldd);
    __asm__ volatile("ldd %A[r], %a[g]+%[el]\n\t"
                     "ldd %B[r], %a[g]+%[el]+1\n\t"
                     "subi %A[r], 0xFF\n\t" /* elapsed + 1 */
                     "sbci %B[r], 0xFF\n\t"
                     "ldd %A[fr], %a[g]+%[frm]\n\t"
                     "ldd %B[fr], %a[g]+%[frm]+1\n\t"
                     "ldi %A[t], 0xFF\n\t"
                     "ldi %B[t], 0xFF\n\t"
                     "cp %A[r], %A[fr]\n\t"
                     "cpc %B[r], %B[fr]\n\t"
                     "brsh 1f\n\t" /* elapsed + 1 >= frames: the last frame, CLOCK_ARRIVED */
                     "std %a[g]+%[el]+1, %B[r]\n\t"
                     "std %a[g]+%[el], %A[r]\n\t"
                     "ldd %A[t], %a[g]+%[tt]\n\t"
                     "ldd %B[t], %a[g]+%[tt]+1\n\t"
                     "ldd %A[s], %a[g]+%[ts]\n\t"
                     "ldd %B[s], %a[g]+%[ts]+1\n\t"
                     "add %A[t], %A[s]\n\t"
                     "adc %B[t], %B[s]\n\t"
                     "ldd %A[r], %a[g]+%[tr]\n\t"
                     "ldd %B[r], %a[g]+%[tr]+1\n\t"
                     "ldd %A[s], %a[g]+%[tsr]\n\t"
                     "ldd %B[s], %a[g]+%[tsr]+1\n\t"
                     "add %A[r], %A[s]\n\t"
                     "adc %B[r], %B[s]\n\t"
                     "cp %A[r], %A[fr]\n\t"
                     "cpc %B[r], %B[fr]\n\t"
                     "brlo 2f\n\t"
                     "sub %A[r], %A[fr]\n\t" /* a whole frame in the remainder: t one more */
                     "sbc %B[r], %B[fr]\n\t"
                     "subi %A[t], 0xFF\n\t"
                     "sbci %B[t], 0xFF\n"
                     "2:\n\t"
                     "std %a[g]+%[tt]+1, %B[t]\n\t"
                     "std %a[g]+%[tt], %A[t]\n\t"
                     "std %a[g]+%[tr]+1, %B[r]\n\t"
                     "std %a[g]+%[tr], %A[r]\n"
                     "1:"
                     : [t] "=&d"(t), [r] "=&d"(r), [fr] "=&r"(fr), [s] "=&r"(s)
                     : [g] "b"(g), [el] "I"(RG_OFF(elapsed)), [frm] "I"(RG_OFF(frames)), [tt] "I"(RG_OFF(t)),
                       [tr] "I"(RG_OFF(t_rem)), [ts] "I"(RG_OFF(t_step)), [tsr] "I"(RG_OFF(t_step_rem))
                     : "memory");
    return t;
}
#else
static uint16_t clock_tick(struct pepfap_anim_region_s *g)
{
    uint16_t t, rem;
    if ((uint16_t)(g->elapsed + 1u) >= g->frames)
        return CLOCK_ARRIVED;
    t = (uint16_t)(g->t + g->t_step);
    rem = (uint16_t)(g->t_rem + g->t_step_rem);
    g->elapsed++;
    if (rem >= g->frames) {
        rem = (uint16_t)(rem - g->frames);
        t++;
    }
    g->t = t;
    g->t_rem = rem;
    return t;
}
#endif

/* A region's curve value at t (<= 16384: no clamp), the curves called directly: no switch,
 * the linear one without a call (it is t). */
static pepfap_q14_t region_ease(uint8_t ease, uint16_t t)
{
    if (ease == PEPFAP_EASE_INOUT)
        return smoothstep(t);
    if (ease == PEPFAP_EASE_DAMPED)
        return damped_ease(t);
    return (pepfap_q14_t)t;
}

/* One tick of the regions on their way (upd: interpolated this tick, arriving ones too). All four
 * started together (synced): region 0's clock is theirs, one clock, one curve, one run of values.
 * Else region by region in one pass (clock, curve, values: no array of curve values between two
 * loops, which cost some 60 cycles a region on AVR), through a pointer and a bit that shifts
 * instead of 1 << r loops; regions at the same t and curve share the curve. */
static void step_regions(pepfap_anim_t *a)
{
    uint8_t upd = a->moving, bit = 1u, r;
    pepfap_q14_t e = 0;
    uint16_t prev_t = 0xFFFFu; /* no region's t yet (t <= 16384) */
    uint8_t prev_ease = 0xFFu;
    /* every right value follows its left one (expressions, both sides alike): base.right[j] ==
     * base.value[j] since the last target, so it is not kept on the way (right_lazy; the tick
     * copies the left values, a target writes them back first) */
    a->right_lazy = (uint8_t)(a->right_same == 0x3Fu);
    if (a->synced) {
        struct pepfap_anim_region_s *g = &a->region[0];
        uint16_t t = clock_tick(g);
        e = ONE;
        if (t != CLOCK_ARRIVED) {
            e = region_ease(g->ease, t);
        } else {
            g->elapsed = g->frames; /* arrived: exactly the target, then still */
            a->moving = 0;
        }
        range_values(a, 0, PEPFAP_NUM_PEPS, e);
        return;
    }
    for (r = 0; r < 4u; r++, bit = (uint8_t)(bit << 1)) {
        struct pepfap_anim_region_s *g = &a->region[r];
        uint8_t lo, hi;
        uint16_t t;
        if (!(upd & bit))
            continue;
        lo = PEPFAP_RD_U8(&region_first[r]);
        hi = PEPFAP_RD_U8(&region_first[r + 1u]);
        t = clock_tick(g);
        if (t != CLOCK_ARRIVED) {
            if (t != prev_t || g->ease != prev_ease) {
                prev_t = t;
                prev_ease = g->ease;
                e = region_ease(g->ease, t);
            }
        } else {
            g->elapsed = g->frames;
            a->moving = (uint8_t)(a->moving & ~bit);
            prev_t = 0xFFFFu; /* e is not that curve's any more */
            e = ONE;
        }
        if (a->right_lazy && e != ONE) /* the common case without the call */
            lerp_run(&a->base.value[lo], &a->from.value[lo], &a->to.value[lo], (uint8_t)(hi - lo), (uint16_t)e);
        else
            range_values(a, lo, hi, e);
    }
}

#if defined(__AVR__)
/* n4 * 4 bytes from src to dst, four at a time through post-incremented pointers (LD Z+ / ST X+,
 * 4.75 cycles a byte; avr-gcc's struct copy loop takes 7); returns the end of dst. */
PEPFAP_INLINE uint8_t *copy4(uint8_t *dst, const uint8_t *src, uint8_t n4)
{
    __asm__ volatile("1:\n\t"
                     "ld __tmp_reg__, %a0+\n\tst %a1+, __tmp_reg__\n\t"
                     "ld __tmp_reg__, %a0+\n\tst %a1+, __tmp_reg__\n\t"
                     "ld __tmp_reg__, %a0+\n\tst %a1+, __tmp_reg__\n\t"
                     "ld __tmp_reg__, %a0+\n\tst %a1+, __tmp_reg__\n\t"
                     "dec %2\n\t"
                     "brne 1b"
                     : "+z"(src), "+x"(dst), "+r"(n4)
                     :
                     : "memory");
    return dst;
}
#endif

/* ---- API ---------------------------------------------------------------------------------------- */

void pepfap_anim_config_default(pepfap_anim_config_t *cfg)
{
    if (!cfg)
        return;
    cfg->fps = 25;
    cfg->idle = PEPFAP_IDLE_ALL;
    cfg->blink_rate = ONE;
    cfg->gaze_scale = ONE;
    cfg->breath_scale = ONE;
    cfg->seed = 1;
}

pepfap_err_t pepfap_anim_init(pepfap_anim_t *a, const pepfap_anim_config_t *cfg)
{
    if (!a || !cfg)
        return PEPFAP_ERR_NULL;
    if (cfg->fps == 0u || (cfg->idle & ~PEPFAP_IDLE_ALL) || cfg->blink_rate < 0 || cfg->gaze_scale < 0 ||
        cfg->gaze_scale > ONE || cfg->breath_scale < 0 || cfg->breath_scale > ONE)
        return PEPFAP_ERR_ARG;
    memset(a, 0, sizeof *a);
    a->cfg = *cfg;
    a->rng = cfg->seed ? cfg->seed : 1u;
    /* the divisions of the whole run, done once */
    a->frames_per_ms16 = (uint16_t)(((uint32_t)cfg->fps * 65536u + 500u) / 1000u);
    a->per_rate16 = cfg->blink_rate > 0 ? ((uint32_t)ONE << 16) / (uint32_t)(uint16_t)cfg->blink_rate : 0u;
    a->ms_per_frame = (uint16_t)(1000u / cfg->fps);
    a->ms_rem = (uint8_t)(1000u % cfg->fps);
    a->breath_inc = (uint16_t)((65536u + 2u * cfg->fps) / (4u * cfg->fps));
    plan_wait(a, 0u);
    plan_phases(a);
    a->saccade_wait = ms_to_frames(a, (uint16_t)(800u + mul_shr14(rnd_q14(a), 2200u)));
    if (a->saccade_wait == 0u)
        a->saccade_wait = 1u;
    return PEPFAP_OK;
}

pepfap_err_t pepfap_anim_target(pepfap_anim_t *a, const pepfap_pep_frame_t *to, unsigned regions,
                                uint32_t duration_ms, pepfap_ease_t ease)
{
    pepfap_err_t ret = PEPFAP_OK;
    unsigned j, r;
    if (!a || !to)
        return PEPFAP_ERR_NULL;
    if (!(regions & PEPFAP_REGION_ALL) || (regions & ~PEPFAP_REGION_ALL) || (unsigned)ease > PEPFAP_EASE_DAMPED ||
        duration_ms > 60000u)
        return PEPFAP_ERR_ARG;
    if (a->right_lazy) { /* the right values the tick took from the left ones, written back */
        memcpy(a->base.right, a->base.value, sizeof a->base.right);
        a->right_lazy = 0;
    }
    for (j = 0; j < NVAL; j++) {
        pepfap_q14_t v = *val((pepfap_pep_frame_t *)to, j);
        r = region_of(j);
        if (!(regions & (1u << r)))
            continue;
        if (v > ONE || v < -ONE)
            ret = PEPFAP_CLAMPED;
        *val(&a->from, j) = *val(&a->base, j);
        *val(&a->to, j) = clamp1(v);
    }
    /* the sided values that follow their left ones (range_values) */
    a->right_same = 0;
    for (j = 0; j < PEPFAP_NUM_SIDED_PEPS; j++)
        if (a->from.right[j] == a->from.value[j] && a->to.right[j] == a->to.value[j])
            a->right_same = (uint8_t)(a->right_same | (1u << j));
    /* the four regions' clocks are region 0's while synced: theirs again before one changes */
    if (a->synced)
        for (r = 1; r < 4u; r++)
            a->region[r] = a->region[0];
    a->synced = (uint8_t)(regions == PEPFAP_REGION_ALL);
    {
        /* t = elapsed / frames in Q14 without a division per tick: step and remainder */
        struct pepfap_anim_region_s g;
        memset(&g, 0, sizeof g);
        g.frames = ms_to_frames(a, (uint16_t)duration_ms);
        g.ease = (uint8_t)ease;
        if (g.frames) {
            g.t_step = (uint16_t)(16384u / g.frames);
            g.t_step_rem = (uint16_t)(16384u % g.frames);
        }
        for (r = 0; r < 4u; r++)
            if (regions & (1u << r))
                a->region[r] = g;
    }
    a->moving = (uint8_t)(a->moving | regions);
    return ret;
}

pepfap_err_t pepfap_anim_expression(pepfap_anim_t *a, pepfap_expression_id_t id, pepfap_q14_t intensity,
                                    unsigned regions, uint32_t duration_ms, pepfap_ease_t ease)
{
    pepfap_pep_frame_t p;
    pepfap_err_t r;
    unsigned i;
    if (!a)
        return PEPFAP_ERR_NULL;
    r = pepfap_expression_pep(id, intensity, &p);
    if (r < 0)
        return r;
    for (i = 0; i < PEPFAP_NUM_SIDED_PEPS; i++)
        p.right[i] = p.value[i];
    return pepfap_anim_target(a, &p, regions, duration_ms, ease);
}

pepfap_err_t pepfap_anim_say(pepfap_anim_t *a, const pepfap_viseme_key_t *track, uint16_t n)
{
    uint16_t i;
    if (!a)
        return PEPFAP_ERR_NULL;
    if (!track || n == 0u) {
        a->track = NULL;
        a->speaking = 0;
        return PEPFAP_OK;
    }
    for (i = 0; i < n; i++)
        if (track[i].viseme > 14u || (i && track[i].start_ms < track[i - 1u].start_ms))
            return PEPFAP_ERR_ARG;
    a->track = track;
    a->track_len = n;
    a->track_key = 0;
    a->speech_ms = 0;
    a->speech_rem = 0;
    a->speaking = 1;
    return PEPFAP_OK;
}

int pepfap_anim_speaking(const pepfap_anim_t *a) { return a && a->speaking; }

/* The eyes of the frame: gaze (saccades and drift, both eyes alike) and blinks, on top of the
 * expression's values. */
static void eyes(pepfap_anim_t *a, pepfap_pep_frame_t *out, unsigned idle)
{
    pepfap_q14_t b;
    /* gaze: saccades and drift, both eyes alike */
    step_gaze(a, idle);
    if (idle & (PEPFAP_IDLE_SACCADE | PEPFAP_IDLE_DRIFT)) {
        pepfap_q14_t dy = (pepfap_q14_t)(a->gaze_now[0] + a->drift[0]), dp = (pepfap_q14_t)(a->gaze_now[1] + a->drift[1]);
        /* both eyes alike (an expression's): the right one is the left one's result */
        pepfap_q14_t y = out->value[PEPFAP_PEP_2_2], p = out->value[PEPFAP_PEP_2_3];
        out->value[PEPFAP_PEP_2_2] = clamp1(y + dy);
        out->value[PEPFAP_PEP_2_3] = clamp1(p + dp);
        out->right[PEPFAP_PEP_2_2] = (pepfap_q14_t)(out->right[PEPFAP_PEP_2_2] == y ? out->value[PEPFAP_PEP_2_2]
                                                                                : clamp1(out->right[PEPFAP_PEP_2_2] + dy));
        out->right[PEPFAP_PEP_2_3] = (pepfap_q14_t)(out->right[PEPFAP_PEP_2_3] == p ? out->value[PEPFAP_PEP_2_3]
                                                                                : clamp1(out->right[PEPFAP_PEP_2_3] + dp));
    }
    /* blink: the lids (2.1 both sides) toward closed (-1), then back to the expression's */
    if (idle & PEPFAP_IDLE_BLINK) {
        b = step_blink(a);
        if (b) {
            /* -1 - lid in [-2, 0]: -2 is -32768, an int16_t */
            /* both lids alike (an expression's): the right one is the left one's result, the
             * same inputs, the same bits, one product */
            pepfap_q14_t l = out->value[PEPFAP_PEP_2_1], rl = out->right[PEPFAP_PEP_2_1];
            out->value[PEPFAP_PEP_2_1] = (pepfap_q14_t)(l + mul(b, (int16_t)(-(int32_t)ONE - l)));
            out->right[PEPFAP_PEP_2_1] = (pepfap_q14_t)(rl == l ? out->value[PEPFAP_PEP_2_1]
                                                                : (pepfap_q14_t)(rl + mul(b, (int16_t)(-(int32_t)ONE - rl))));
        }
    }
}

pepfap_err_t pepfap_anim_tick(pepfap_anim_t *a, pepfap_pep_frame_t *out)
{
    unsigned idle;
    if (!a || !out)
        return PEPFAP_ERR_NULL;
    idle = a->cfg.idle;
    /* transitions, per region: only the regions on their way cost anything */
    if (a->moving)
        step_regions(a);
    /* the frame; with right_lazy the right values are the left ones */
#if defined(__AVR__)
    {
        typedef char frame_is_4_byte_steps[sizeof out->value % 4u == 0 && sizeof out->right % 4u == 0 &&
                                                   offsetof(pepfap_pep_frame_t, right) == sizeof out->value
                                               ? 1
                                               : -1];
        uint8_t *dst = (uint8_t *)out;
        (void)sizeof(frame_is_4_byte_steps);
        dst = copy4(dst, (const uint8_t *)a->base.value, (uint8_t)(sizeof out->value / 4u));
        (void)copy4(dst, (const uint8_t *)(a->right_lazy ? a->base.value : a->base.right),
                    (uint8_t)(sizeof out->right / 4u));
    }
#else
    *out = a->base;
    if (a->right_lazy)
        memcpy(out->right, a->base.value, sizeof out->right);
#endif
    /* speech: lips and jaw, on top of the expression's mouth */
    if (a->speaking && a->track) {
        step_speech(a, out);
    } else if (idle & PEPFAP_IDLE_BREATH) {
        /* s * 0.04 and s * 0.03 for s in [0, 1]: the same product as mul(s, c), the factor
         * the constant */
        pepfap_q14_t s = mul(a->cfg.breath_scale, breath(a));
        out->value[PEPFAP_PEP_4_1] = clamp1(out->value[PEPFAP_PEP_4_1] + mul_lt1(4u * (ONE / 25), s)); /* 0.04 */
        out->value[PEPFAP_PEP_3_1] = clamp1(out->value[PEPFAP_PEP_3_1] + mul_lt1(4u * (ONE / 33), s)); /* 0.03 */
    }
    eyes(a, out, idle);
    return PEPFAP_OK;
}
