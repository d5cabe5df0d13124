/* SPDX-License-Identifier: Zlib */
/* PEP -> FAP (paper eq. 1-4, Tables 2-3): validation, left/right symmetry, primary-secondary
 * coupling, the piecewise-linear key FAP, the alpha-proportional non-key FAPs, the sum and its
 * saturation. Numbers: the generated tables (tables/ CSV files -> pepfap_tables.c).
 *
 * Speed (issue 11; ATmega328P 44k -> see BENCHMARKS.md): every product is formed on magnitudes
 * as one 16 x 16 -> 32 bit multiply (a Q14 factor <= 2^14 times a value < 2^17, the bounds the
 * generator enforces), the sign put back afterwards; the result is the same as
 * pepfap_q14_mul() for every input, and tests/test_fba_perf.c checks it against the plain code
 * this replaced. The set of FAPs pep_to_fap() writes, and which of them can leave their range at
 * all, are known from the tables: the generator emits them (pepfap_tab_pep_mask,
 * pepfap_tab_sat_fap), so only those are saturated. */
#include "pepfap.h"
#include "pepfap_tables.h"

#define Q14_HALF 8192u
#define Q14_MAG_MAX 16384     /* |a| bound of pepfap_q14_mul */
#define FAP_MAG_MAX 131071L   /* |b| bound: 16384 * 131071 < 2^31 */

#if defined(__GNUC__)
#define PEP_INLINE static inline __attribute__((always_inline))
#else
#define PEP_INLINE static inline
#endif

/* round(a * b / 2^14) on magnitudes a <= 2^14, b <= 0xFFFF; the result is <= 0xFFFF.
 * AVR: one 16 x 16 -> 32 bit product (__umulhisi3, some 20 cycles, against __mulsi3's 32 x 32)
 * of 4a and b, whose upper half is the result (avr-gcc -Os shifts a 32-bit value by 14 in a
 * 14-step loop); out of line on purpose: inlined, avr-gcc loses the 16-bit operand widths and
 * calls __mulsi3. Elsewhere the plain expression (one MUL, one shift). */
#if defined(__AVR__)
__attribute__((noinline)) static uint16_t mul_q14_u16(uint16_t a, uint16_t b)
{
    /* (a * b + 2^13) >> 14 == (4a * b + 2^15) >> 16: the result is the upper half of the
     * product, no shift at all; 4a fits 16 bits unless a = 2^14, where the result is b */
    if (a == 0x4000u)
        return b;
    return (uint16_t)(((uint32_t)(uint16_t)(a << 2) * b + 0x8000u) >> 16);
}
#else
PEP_INLINE uint16_t mul_q14_u16(uint16_t a, uint16_t b)
{
    return (uint16_t)(((uint32_t)a * b + Q14_HALF) >> 14);
}
#endif

/* The same for b <= 131071 (< 2^17, pepfap_q14_mul's bound): b's bit 16 is rare (only extremes
 * beyond 65535 FAP units set it) and takes the plain 32-bit product. */
PEP_INLINE uint32_t mul_q14_mag(uint16_t a, uint32_t b)
{
    if (b <= 0xFFFFu)
        return mul_q14_u16(a, (uint16_t)b);
    return ((uint32_t)a * b + Q14_HALF) >> 14;
}

int32_t pepfap_q14_mul(int32_t a, int32_t b)
{
    uint32_t ma, mb, m;
    int neg = (a < 0) != (b < 0);
    if (a > Q14_MAG_MAX)
        a = Q14_MAG_MAX;
    else if (a < -Q14_MAG_MAX)
        a = -Q14_MAG_MAX;
    if (b > FAP_MAG_MAX)
        b = FAP_MAG_MAX;
    else if (b < -FAP_MAG_MAX)
        b = -FAP_MAG_MAX;
    /* magnitudes, so that no negative number is shifted; the product fits 31 bits */
    ma = a < 0 ? (uint32_t)-a : (uint32_t)a;
    mb = b < 0 ? (uint32_t)-b : (uint32_t)b;
    m = mul_q14_mag((uint16_t)ma, mb); /* round to nearest, ties away from zero */
    return neg ? -(int32_t)m : (int32_t)m;
}

static pepfap_q14_t clamp_pep(int32_t v)
{
    if (v > PEPFAP_Q14_ONE)
        return PEPFAP_Q14_ONE;
    if (v < -PEPFAP_Q14_ONE)
        return (pepfap_q14_t)-PEPFAP_Q14_ONE;
    return (pepfap_q14_t)v;
}

/* PEP value of instance i: ids 0..11 (left side or single), 12..17 (right side of ids 0..5) */
static pepfap_q14_t *inst_value(pepfap_pep_frame_t *f, unsigned i)
{
    return i < PEPFAP_NUM_PEPS ? &f->value[i] : &f->right[i - PEPFAP_NUM_PEPS];
}

/* q * c / 2^14 rounded, for Q14 values |q|, |c| <= 2^14 (the coupling terms) */
PEP_INLINE int32_t mul_q14_q14(int16_t c, int16_t q)
{
    uint16_t mc = (uint16_t)(c < 0 ? -c : c), mq = (uint16_t)(q < 0 ? -q : q);
    int32_t m = (int32_t)mul_q14_u16(mc, mq);
    return (c < 0) != (q < 0) ? -m : m;
}

/* dst[k] = src[k] clamped to [-1, +1], k < n, and copied to also[k] for k < n_also (the right
 * side under PEPFAP_SYMMETRY: in this loop, not a separate copy, which arm-none-eabi-gcc would
 * make a memcpy() call); PEPFAP_CLAMPED if one had to move. */
static pepfap_err_t clamp_into(const pepfap_q14_t *src, pepfap_q14_t *dst, uint_fast8_t n,
                               pepfap_q14_t *also, uint_fast8_t n_also)
{
    pepfap_err_t ret = PEPFAP_OK;
    uint_fast8_t k;
    for (k = 0; k < n; k++) {
        pepfap_q14_t x = src[k];
        if (x > PEPFAP_Q14_ONE || x < -PEPFAP_Q14_ONE) {
            x = x > 0 ? PEPFAP_Q14_ONE : (pepfap_q14_t)-PEPFAP_Q14_ONE;
            ret = PEPFAP_CLAMPED;
        }
        dst[k] = x;
        if (k < n_also)
            also[k] = x;
    }
    return ret;
}

/* Symmetry and coupling from in (not aliasing v) into v[instance id]: the work of
 * pepfap_pep_couple() once the arguments are checked. */
static pepfap_err_t couple(const pepfap_pep_frame_t *in, unsigned options, pepfap_q14_t v[PEPFAP_TAB_NUM_INST])
{
    pepfap_err_t ret;
    uint_fast8_t c;

    /* eq. 3 under PEPFAP_SYMMETRY: the left value drives both sides */
    ret = clamp_into(in->value, v, PEPFAP_NUM_PEPS, v + PEPFAP_NUM_PEPS,
                     (options & PEPFAP_SYMMETRY) ? PEPFAP_NUM_SIDED_PEPS : 0u);
    if (!(options & PEPFAP_SYMMETRY) &&
        clamp_into(in->right, v + PEPFAP_NUM_PEPS, PEPFAP_NUM_SIDED_PEPS, v, 0u) != PEPFAP_OK)
        ret = PEPFAP_CLAMPED;
    if (!(options & PEPFAP_COUPLING))
        return ret;
    /* eq. 4 with the neutral face as reference state: secondary += sign * alpha * primary, per
     * side for the sided PEPs (a coupling joins two sided or two single PEPs: generator). All
     * contributions to one secondary are summed first (in int32: a few terms of up to 2^14
     * overflow int16) and clamped once, so that the result does not depend on the order of the
     * rows in coupling.csv (2.1 has three primaries). The generator lists the rows per instance
     * (pepfap_tab_couple_term_*: both sides of a sided pair) sorted by secondary, so one run of
     * rows makes one sum; it rejects chains, so no primary is a secondary and every primary read
     * below is still the user's (clamped) value. */
    for (c = 0; c < PEPFAP_TAB_NUM_COUPLE_TERMS;) {
        uint_fast8_t sec = PEPFAP_RD_U8(&pepfap_tab_couple_term_sec[c]);
        int32_t sum = v[sec];
        do {
            /* |coef| <= 2^14 (generator), |primary| <= 2^14: no clamp needed */
            sum += mul_q14_q14(pepfap_rd_i16(&pepfap_tab_couple_term_coef[c]),
                               v[PEPFAP_RD_U8(&pepfap_tab_couple_term_pri[c])]);
        } while (++c < PEPFAP_TAB_NUM_COUPLE_TERMS && PEPFAP_RD_U8(&pepfap_tab_couple_term_sec[c]) == sec);
        v[sec] = clamp_pep(sum);
    }
    return ret;
}

pepfap_err_t pepfap_pep_couple(const pepfap_pep_frame_t *in, unsigned options, pepfap_pep_frame_t *out)
{
    pepfap_q14_t v[PEPFAP_TAB_NUM_INST];
    pepfap_err_t ret;
    unsigned i;

    if (!in || !out)
        return PEPFAP_ERR_NULL;
    if (options & ~(unsigned)PEPFAP_DEFAULT_OPTIONS)
        return PEPFAP_ERR_ARG;
    ret = couple(in, options, v); /* in and out may alias: out is written only from v */
    for (i = 0; i < PEPFAP_TAB_NUM_INST; i++)
        *inst_value(out, i) = v[i];
    return ret;
}

/* The frame to 0 (padding included: callers compare frames with memcmp) and the mask of the
 * PEP-driven FAPs: the values four at a time (memset() stores one byte per 6 cycles on AVR,
 * this about one per 3); the rest field by field, the mask as nine statements: as loops or a
 * memset(), arm-none-eabi-gcc calls memset() and memcpy() for them (some 130 instructions on
 * Cortex-M0+), while the stores below merge into a few word stores. */
typedef char fap_count_is_multiple_of_4[PEPFAP_NUM_FAPS % 4 == 0 ? 1 : -1];
typedef char mask_is_9_bytes[PEPFAP_MASK_BYTES == 9 ? 1 : -1];
#define PEP_MASK_BYTE(k) (out->mask[k] = PEPFAP_RD_U8(&pepfap_tab_pep_mask[k]))
static void clear_frame(pepfap_fap_frame_t *out)
{
    int32_t *v = out->value;
    uint8_t *pad;
    uint_fast8_t k;
    for (k = 0; k < PEPFAP_NUM_FAPS / 4u; k++) {
        v[0] = 0;
        v[1] = 0;
        v[2] = 0;
        v[3] = 0;
        v += 4;
    }
    PEP_MASK_BYTE(0);
    PEP_MASK_BYTE(1);
    PEP_MASK_BYTE(2);
    PEP_MASK_BYTE(3);
    PEP_MASK_BYTE(4);
    PEP_MASK_BYTE(5);
    PEP_MASK_BYTE(6);
    PEP_MASK_BYTE(7);
    PEP_MASK_BYTE(8);
    out->viseme.select1 = 0;
    out->viseme.select2 = 0;
    out->viseme.blend = 0;
    out->viseme.def = 0;
    out->expression.select1 = 0;
    out->expression.intensity1 = 0;
    out->expression.select2 = 0;
    out->expression.intensity2 = 0;
    out->expression.init_face = 0;
    out->expression.def = 0;
    /* trailing padding, if the target has any (bytes of the object: character access) */
    for (pad = (uint8_t *)&out->expression + sizeof out->expression; pad < (uint8_t *)(out + 1); pad++)
        *pad = 0;
}

/* One term of pepfap_tab_pep_prog added to (bit 15 of at: subtracted from) the value at byte
 * offset at & PEPFAP_TERM_AT_MASK of out->value: the generator scales the index, so that the
 * hot loop does not (4 * index costs shifts on AVR). */
PEP_INLINE void add_term(pepfap_fap_frame_t *out, uint16_t at, uint32_t m)
{
    int32_t *v = (int32_t *)(void *)((uint8_t *)out->value + (at & PEPFAP_TERM_AT_MASK));
    if (at & PEPFAP_TERM_NEG)
        *v -= (int32_t)m;
    else
        *v += (int32_t)m;
}

/* The terms t .. end-1 of an instance whose key (the first term) may exceed 16 bits. */
static void add_terms_wide(pepfap_fap_frame_t *out, const pepfap_pep_term_t *t,
                           const pepfap_pep_term_t *end, uint32_t key)
{
    add_term(out, PEPFAP_RD_U16(&t->at), key);
    for (t++; t < end; t++)
        add_term(out, PEPFAP_RD_U16(&t->at), mul_q14_mag(PEPFAP_RD_U16(&t->mag), key));
}

pepfap_err_t pep_to_fap(const pepfap_pep_frame_t *pep, unsigned options, pepfap_fap_frame_t *out)
{
    pepfap_q14_t c[PEPFAP_TAB_NUM_INST];
    pepfap_err_t ret;
    /* uint_fast8_t: a byte on AVR (8-bit counters and indices), a word on ARM */
    uint_fast8_t i, k, n;

    if (!pep || !out)
        return PEPFAP_ERR_NULL;
    if (options & ~(unsigned)PEPFAP_DEFAULT_OPTIONS)
        return PEPFAP_ERR_ARG;
    ret = couple(pep, options, c);

    clear_frame(out);
    for (i = 0; i < PEPFAP_TAB_NUM_INST; i++) {
        int16_t p = c[i];
        uint_fast8_t sel = (uint_fast8_t)(2u * i + (p < 0));
        const pepfap_pep_term_t *t, *end;
        uint16_t at, ap, key;
        if (p == 0) /* every term of this instance is round(0) = 0 */
            continue;
        /* The generator lists the terms of this instance for the sign of P (pepfap_tab_pep_prog):
         * eq. 1 with signed extremes, F = P * T+ (P > 0) or |P| * T- (P < 0), the key FAP's sign
         * being the extreme's; then eq. 2 with k = 1, F_j = alpha_j * key, with the alpha the
         * key's sign selects and the sign of the product already in the term. */
        t = &pepfap_tab_pep_prog[PEPFAP_RD_U8(&pepfap_tab_pep_prog_first[sel])];
        end = &pepfap_tab_pep_prog[PEPFAP_RD_U8(&pepfap_tab_pep_prog_first[sel + 1u])];
        if (t == end) /* a zero extreme: key and terms are 0 */
            continue;
        /* |P| <= 2^14, |T| <= 131071 (generator) */
        at = PEPFAP_RD_U16(&t->at);
        ap = (uint16_t)(p < 0 ? -p : p);
        if (at & PEPFAP_TERM_MAG_BIT16) { /* an extreme beyond 65535 FAP units: 32-bit terms */
            add_terms_wide(out, t, end, mul_q14_mag(ap, 0x10000ul | PEPFAP_RD_U16(&t->mag)));
            continue;
        }
        /* the usual case: key and every term fit 16 bits */
        key = mul_q14_u16(ap, PEPFAP_RD_U16(&t->mag));
        add_term(out, at, key);
        for (t++; t < end; t++) {
            uint16_t a = PEPFAP_RD_U16(&t->mag); /* |alpha| <= 2^14 (generator) */
#if defined(__AVR__)
            /* alpha 1 (half of Table 2): round(2^14 * key / 2^14) is key itself, no product
             * (on AVR a call of some 50 cycles; elsewhere MUL is one instruction) */
            add_term(out, PEPFAP_RD_U16(&t->at), a == (uint16_t)PEPFAP_Q14_ONE ? key : mul_q14_u16(a, key));
#else
            add_term(out, PEPFAP_RD_U16(&t->at), mul_q14_u16(a, key));
#endif
        }
    }
    /* every PEP-driven FAP is masked, whatever its value: clear_frame() wrote the mask */
    /* contributions add; the sum saturates at the FAP's range (unidirectional: at 0). Only the
     * FAPs whose sum can leave the range at all are listed (the generator bounds every sum from
     * the tables): for the others the clamp of pepfap_fap_saturate() never moves a value. */
    for (k = 0; (n = PEPFAP_RD_U8(&pepfap_tab_sat_fap[k])) != 0u; k++) { /* 0 ends the list */
        int32_t lo, hi, *v = &out->value[n - 1u];
        if (pepfap_fap_limits(n, &lo, &hi) != PEPFAP_OK)
            continue;
        if (*v > hi)
            *v = hi;
        else if (*v < lo)
            *v = lo;
    }
    return ret;
}
