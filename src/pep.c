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
 * One 16 x 16 -> 32 bit product (avr-gcc: __umulhisi3, some 20 cycles, against __mulsi3's
 * 32 x 32), and the shift by 14 as (upper half << 2) | (bits 14, 15): avr-gcc -Os shifts a
 * 32-bit value by 14 in a 14-step loop. Out of line on purpose: inlined, avr-gcc loses the
 * 16-bit operand widths and calls __mulsi3. */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static uint16_t mul_q14_u16(uint16_t a, uint16_t b)
{
    uint32_t m = (uint32_t)a * b + Q14_HALF; /* < 2^30 + 2^13: no wrap */
    return (uint16_t)((uint16_t)((uint16_t)(m >> 16) << 2) | (uint8_t)((uint8_t)(m >> 8) >> 6));
}

/* The same for b <= 131071 (< 2^17, pepfap_q14_mul's bound): b's bit 16 is rare (only extremes
 * beyond 65535 FAP units set it) and takes the plain 32-bit product. */
static uint32_t mul_q14_mag(uint16_t a, uint32_t b)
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

/* The same for an int16 input: 16-bit compares (avr-gcc widens an int16 argument of
 * clamp_pep() and compares 32 bits) */
static pepfap_q14_t clamp_pep16(int16_t v)
{
    if (v > PEPFAP_Q14_ONE)
        return PEPFAP_Q14_ONE;
    if (v < -PEPFAP_Q14_ONE)
        return (pepfap_q14_t)-PEPFAP_Q14_ONE;
    return v;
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

/* Symmetry and coupling from in (not aliasing v) into v[instance id]: the work of
 * pepfap_pep_couple() once the arguments are checked. */
static pepfap_err_t couple(const pepfap_pep_frame_t *in, unsigned options, pepfap_q14_t v[PEPFAP_TAB_NUM_INST])
{
    pepfap_err_t ret = PEPFAP_OK;
    unsigned i, c;

    for (i = 0; i < PEPFAP_NUM_PEPS; i++) {
        v[i] = clamp_pep16(in->value[i]);
        if (v[i] != in->value[i])
            ret = PEPFAP_CLAMPED;
    }
    for (i = 0; i < PEPFAP_NUM_SIDED_PEPS; i++) {
        if (options & PEPFAP_SYMMETRY) {
            v[PEPFAP_NUM_PEPS + i] = v[i]; /* eq. 3: one value drives both sides */
        } else {
            v[PEPFAP_NUM_PEPS + i] = clamp_pep16(in->right[i]);
            if (v[PEPFAP_NUM_PEPS + i] != in->right[i])
                ret = PEPFAP_CLAMPED;
        }
    }
    if (!(options & PEPFAP_COUPLING))
        return ret;
    /* eq. 4 with the neutral face as reference state: secondary += sign * alpha * primary, per
     * side for the sided PEPs (a coupling joins two sided or two single PEPs: generator). All
     * contributions to one secondary are summed first (in int32: a few terms of up to 2^14
     * overflow int16) and clamped once, so that the result does not depend on the order of the
     * rows in coupling.csv (2.1 has three primaries). The generator sorts the rows by secondary,
     * so one run of rows makes one sum; it rejects chains, so no primary is a secondary and
     * every primary read below is still the user's (clamped) value. */
    for (c = 0; c < PEPFAP_TAB_NUM_COUPLINGS;) {
        unsigned sec = PEPFAP_RD_U8(&pepfap_tab_couple_secondary[c]), end = c, s;
        while (end < PEPFAP_TAB_NUM_COUPLINGS && PEPFAP_RD_U8(&pepfap_tab_couple_secondary[end]) == sec)
            end++;
        for (s = 0; s < (sec < PEPFAP_NUM_SIDED_PEPS ? 2u : 1u); s++) {
            unsigned off = s ? (unsigned)PEPFAP_NUM_PEPS : 0u, k;
            int32_t sum = v[sec + off];
            for (k = c; k < end; k++) {
                unsigned pri = PEPFAP_RD_U8(&pepfap_tab_couple_primary[k]);
                /* |coef| <= 2^14 (generator), |primary| <= 2^14: no clamp needed */
                sum += mul_q14_q14(pepfap_rd_i16(&pepfap_tab_couple_coef[k]), v[pri + off]);
            }
            v[sec + off] = clamp_pep(sum);
        }
        c = end;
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

/* All 291 bytes of the frame to 0, the values four at a time: memset() stores one byte per 6
 * cycles on AVR, this about one per 3. */
typedef char fap_count_is_multiple_of_4[PEPFAP_NUM_FAPS % 4 == 0 ? 1 : -1];
static void clear_frame(pepfap_fap_frame_t *out)
{
    int32_t *v = out->value;
    uint8_t *b;
    unsigned k;
    for (k = 0; k < PEPFAP_NUM_FAPS / 4u; k++) {
        v[0] = 0;
        v[1] = 0;
        v[2] = 0;
        v[3] = 0;
        v += 4;
    }
    b = out->mask;
    for (k = 0; k < sizeof *out - offsetof(pepfap_fap_frame_t, mask); k++)
        *b++ = 0;
}

pepfap_err_t pep_to_fap(const pepfap_pep_frame_t *pep, unsigned options, pepfap_fap_frame_t *out)
{
    pepfap_q14_t c[PEPFAP_TAB_NUM_INST];
    pepfap_err_t ret;
    unsigned i, d, k, n;

    if (!pep || !out)
        return PEPFAP_ERR_NULL;
    if (options & ~(unsigned)PEPFAP_DEFAULT_OPTIONS)
        return PEPFAP_ERR_ARG;
    ret = couple(pep, options, c);

    clear_frame(out);
    d = 0;          /* the dependents of instance i are dep_first[i] .. dep_first[i+1]-1, in order */
    for (i = 0; i < PEPFAP_TAB_NUM_INST; i++) {
        int16_t p = c[i];
        unsigned end = PEPFAP_RD_U8(&pepfap_tab_dep_first[i + 1u]);
        uint32_t t, key;
        uint8_t key_neg;
        int32_t *fv;
        if (p == 0) { /* every term of this instance is round(0) = 0 */
            d = end;
            continue;
        }
        /* eq. 1 with signed extremes: F = P * T+ (P >= 0), F = |P| * T- (P < 0); the key's
         * sign is the extreme's, |P| <= 2^14 and |T| <= 131071 (generator) */
        t = PEPFAP_RD_U32(p > 0 ? (const uint32_t *)&pepfap_tab_key_plus[i]
                                : (const uint32_t *)&pepfap_tab_key_minus[i]);
        key_neg = (uint8_t)(t >> 31);
        if (key_neg)
            t = 0u - t;
        key = mul_q14_mag((uint16_t)(p < 0 ? -p : p), t);
        fv = &out->value[PEPFAP_RD_U8(&pepfap_tab_key_fap[i]) - 1u];
        *fv += key_neg ? -(int32_t)key : (int32_t)key;
        /* eq. 2, k = 1: F_j = alpha_j * key, alpha chosen by the key FAP's sign (key 0 counts as
         * >= 0; its terms are 0 either way) */
        for (; d < end; d++) {
            uint16_t a = PEPFAP_RD_U16(key_neg ? (const uint16_t *)&pepfap_tab_dep_alpha_neg[d]
                                               : (const uint16_t *)&pepfap_tab_dep_alpha_pos[d]);
            uint8_t neg = key_neg;
            uint32_t m;
            if (a & 0x8000u) { /* a negative alpha: |alpha| <= 2^14 (generator) */
                a = (uint16_t)(0u - a);
                neg ^= 1u;
            }
            m = mul_q14_mag(a, key);
            fv = &out->value[PEPFAP_RD_U8(&pepfap_tab_dep_fap[d]) - 1u];
            *fv += neg ? -(int32_t)m : (int32_t)m;
        }
    }
    /* every PEP-driven FAP is masked, whatever its value */
    for (k = 0; k < PEPFAP_MASK_BYTES; k++)
        out->mask[k] = PEPFAP_RD_U8(&pepfap_tab_pep_mask[k]);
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
