/* SPDX-License-Identifier: Zlib */
/* PEP -> FAP (paper eq. 1-4, Tables 2-3): validation, left/right symmetry, primary-secondary
 * coupling, the piecewise-linear key FAP, the alpha-proportional non-key FAPs, the sum and its
 * saturation. Numbers: the generated tables (tables/ CSV files -> pepfap_tables.c).
 *
 * Speed (issue 11; ATmega328P 44k, then 8.6k -> 7.0k cycles worst case, Cortex-M0+ 2.65k -> 2.3k
 * instructions; bench/seq_slowpep.c): every product is formed on magnitudes as one 16 x 16 -> 32
 * bit multiply (a Q14 factor <= 2^14 times a value < 2^17, the bounds the
 * generator enforces), the sign put back afterwards; the result is the same as
 * pepfap_q14_mul() for every input, and tests/test_fba_perf.c checks it against the plain code
 * this replaced (tests/vec_core.c checks the product against the plain formula on every ISA,
 * the AVR assembly included). The set of FAPs pep_to_fap() writes, and which of them can leave their range at
 * all, are known from the tables: the generator emits them (pepfap_tab_pep_mask,
 * pepfap_tab_sat_fap), so only those are saturated. */
#include <stddef.h> /* offsetof */

#include "pepfap.h"
#include "pepfap_tables.h"
#include "pepfap_q14.h" /* the product: 4 inline MULs on AVR */

/* The AVR assembly of this file (clear_frame(), add_instance()); PEPFAP_NO_AVR_ASM builds the
 * plain C, the reference, on the AVR too (make test-avr-c) */
#if defined(__AVR__) && !defined(PEPFAP_NO_AVR_ASM)
#define PEP_AVR_ASM 1
#else
#define PEP_AVR_ASM 0
#endif

#define Q14_HALF 8192u
#define Q14_MAG_MAX 16384     /* |a| bound of pepfap_q14_mul */
#define FAP_MAG_MAX 131071L   /* |b| bound: 16384 * 131071 < 2^31 */

#define PEP_INLINE PEPFAP_INLINE
#define mul_q14_u16 pepfap_mul_q14_u16
typedef pepfap_mag_t pep_mag_t;

/* The same for b <= 131071 (< 2^17, pepfap_q14_mul's bound): b's bit 16 is rare (only extremes
 * beyond 65535 FAP units set it) and takes the plain 32-bit product. */
PEP_INLINE uint32_t mul_q14_mag(uint16_t a, uint32_t b)
{
    if (b <= 0xFFFFu)
        return mul_q14_u16(a, (pep_mag_t)b);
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

/* dst[k] = src[k] clamped to [-1, +1], k < n; PEPFAP_CLAMPED if one had to move. One unsigned
 * compare finds both cases (x + 1 outside [0, 2]); int_fast16_t: 16 bits on AVR, a register
 * on ARM (no halfword truncations). */
static pepfap_err_t clamp_into(const pepfap_q14_t *src, pepfap_q14_t *dst, uint_fast8_t n)
{
    pepfap_err_t ret = PEPFAP_OK;
    uint_fast8_t k;
    for (k = 0; k < n; k++) {
        int_fast16_t x = src[k];
        if ((uint_fast16_t)(x + PEPFAP_Q14_ONE) > 2u * PEPFAP_Q14_ONE) {
            x = x > 0 ? PEPFAP_Q14_ONE : -PEPFAP_Q14_ONE;
            ret = PEPFAP_CLAMPED;
        }
        dst[k] = (pepfap_q14_t)x;
    }
    return ret;
}

#if PEP_AVR_ASM
/* AVR: (x * y + 2^15) >> 16 of the 16-bit operands x, y into the 16-bit r, mid a byte for bits
 * 8..15: pepfap_mulhi_round_u16() of pepfap_q14.h (four MULs, rounded by bit 15) as assembly
 * text for the loops below (operand names as strings) */
#define PEP_MULHI_ROUND(x, y, mid, r)                                                              \
    "mul %A[" x "], %A[" y "]\n\t"                                                                 \
    "mov %A[" mid "], r1\n\t"                                                                      \
    "mul %B[" x "], %B[" y "]\n\t"                                                                 \
    "movw %A[" r "], r0\n\t"                                                                       \
    "mul %A[" x "], %B[" y "]\n\t"                                                                 \
    "add %A[" mid "], r0\n\t"                                                                      \
    "adc %A[" r "], r1\n\t"                                                                        \
    "clr __zero_reg__\n\t"                                                                         \
    "adc %B[" r "], __zero_reg__\n\t"                                                              \
    "mul %B[" x "], %A[" y "]\n\t"                                                                 \
    "add %A[" mid "], r0\n\t"                                                                      \
    "adc %A[" r "], r1\n\t"                                                                        \
    "clr __zero_reg__\n\t"                                                                         \
    "adc %B[" r "], __zero_reg__\n\t"                                                              \
    "lsl %A[" mid "]\n\t"                                                                          \
    "adc %A[" r "], __zero_reg__\n\t"                                                              \
    "adc %B[" r "], __zero_reg__\n\t"

/* The coupling rows (couple() below) in assembly: the loop of its C, with the table entries
 * addressed from their symbols (LDI of lo8/hi8: no pointer registers held), the signs compared
 * by one EOR into T, the product PEP_MULHI_ROUND (a primary at +-1 takes |coef| itself), the sum
 * in four registers and clamped to [-2^14, 2^14] once per secondary: about half the cycles of
 * avr-gcc's code for it (some 100 a row, with its address forming). */
#define PEP_COUPLE_ASM                                                                            \
    "clr %[c]\n\t"                                                                                \
    "ldi %A[z], lo8(%[tsec])\n\t"                                                                 \
    "ldi %B[z], hi8(%[tsec])\n\t"                                                                 \
    "lpm %[sec], %a[z]\n\t"                                                                       \
    "0:\n\t" /* a run of rows: sum = v[sec] */                                                    \
    "movw %A[x], %A[v]\n\t"                                                                       \
    "add %A[x], %[sec]\n\t"                                                                       \
    "adc %B[x], __zero_reg__\n\t"                                                                 \
    "add %A[x], %[sec]\n\t"                                                                       \
    "adc %B[x], __zero_reg__\n\t"                                                                 \
    "ld %A[s01], %a[x]+\n\t"                                                                      \
    "ld %B[s01], %a[x]\n\t"                                                                       \
    "mov %A[s23], %B[s01]\n\t"                                                                    \
    "lsl %A[s23]\n\t"                                                                             \
    "sbc %A[s23], %A[s23]\n\t"                                                                    \
    "mov %B[s23], %A[s23]\n\t"                                                                    \
    "1:\n\t" /* row c: q = v[pri] */                                                              \
    "ldi %A[z], lo8(%[tpri])\n\t"                                                                 \
    "ldi %B[z], hi8(%[tpri])\n\t"                                                                 \
    "add %A[z], %[c]\n\t"                                                                         \
    "adc %B[z], __zero_reg__\n\t"                                                                 \
    "lpm %[t], %a[z]\n\t"                                                                         \
    "movw %A[x], %A[v]\n\t"                                                                       \
    "add %A[x], %[t]\n\t"                                                                         \
    "adc %B[x], __zero_reg__\n\t"                                                                 \
    "add %A[x], %[t]\n\t"                                                                         \
    "adc %B[x], __zero_reg__\n\t"                                                                 \
    "ld %A[q], %a[x]+\n\t"                                                                        \
    "ld %B[q], %a[x]\n\t"                                                                         \
    "cp %A[q], __zero_reg__\n\t"                                                                  \
    "cpc %B[q], __zero_reg__\n\t"                                                                 \
    "brne 2f\n\t"                                                                                 \
    "rjmp 3f\n\t" /* q = 0: the term is 0 */                                                      \
    "2:\n\t"                                                                                      \
    "ldi %A[z], lo8(%[tcoef])\n\t"                                                                \
    "ldi %B[z], hi8(%[tcoef])\n\t"                                                                \
    "add %A[z], %[c]\n\t"                                                                         \
    "adc %B[z], __zero_reg__\n\t"                                                                 \
    "add %A[z], %[c]\n\t"                                                                         \
    "adc %B[z], __zero_reg__\n\t"                                                                 \
    "lpm %A[cf], %a[z]+\n\t"                                                                      \
    "lpm %B[cf], %a[z]\n\t"                                                                       \
    "mov %[t], %B[q]\n\t"                                                                         \
    "eor %[t], %B[cf]\n\t"                                                                        \
    "bst %[t], 7\n\t" /* T: the signs differ */                                                   \
    "sbrs %B[q], 7\n\t"                                                                           \
    "rjmp 4f\n\t"                                                                                 \
    "neg %B[q]\n\t"                                                                               \
    "neg %A[q]\n\t"                                                                               \
    "sbc %B[q], __zero_reg__\n\t"                                                                 \
    "4:\n\t"                                                                                      \
    "sbrs %B[cf], 7\n\t"                                                                          \
    "rjmp 5f\n\t"                                                                                 \
    "neg %B[cf]\n\t"                                                                              \
    "neg %A[cf]\n\t"                                                                              \
    "sbc %B[cf], __zero_reg__\n\t"                                                                \
    "5:\n\t"                                                                                      \
    "movw %A[r], %A[cf]\n\t"                                                                      \
    "cpi %B[q], 0x40\n\t" /* |q| = 2^14: |coef| */                                                \
    "cpc %A[q], __zero_reg__\n\t"                                                                 \
    "breq 6f\n\t"                                                                                 \
    "lsl %A[q]\n\t"                                                                               \
    "rol %B[q]\n\t"                                                                               \
    "lsl %A[q]\n\t"                                                                               \
    "rol %B[q]\n\t" PEP_MULHI_ROUND("q", "cf", "t", "r")                                          \
    "6:\n\t"                                                                                      \
    "brts 7f\n\t"                                                                                 \
    "add %A[s01], %A[r]\n\t"                                                                      \
    "adc %B[s01], %B[r]\n\t"                                                                      \
    "adc %A[s23], __zero_reg__\n\t"                                                               \
    "adc %B[s23], __zero_reg__\n\t"                                                               \
    "rjmp 3f\n\t"                                                                                 \
    "7:\n\t"                                                                                      \
    "sub %A[s01], %A[r]\n\t"                                                                      \
    "sbc %B[s01], %B[r]\n\t"                                                                      \
    "sbc %A[s23], __zero_reg__\n\t"                                                               \
    "sbc %B[s23], __zero_reg__\n\t"                                                               \
    "3:\n\t" /* next row: the same secondary? */                                                  \
    "inc %[c]\n\t"                                                                                \
    "cpi %[c], %[nt]\n\t"                                                                         \
    "breq 8f\n\t"                                                                                 \
    "ldi %A[z], lo8(%[tsec])\n\t"                                                                 \
    "ldi %B[z], hi8(%[tsec])\n\t"                                                                 \
    "add %A[z], %[c]\n\t"                                                                         \
    "adc %B[z], __zero_reg__\n\t"                                                                 \
    "lpm %[t], %a[z]\n\t"                                                                         \
    "cpse %[t], %[sec]\n\t"                                                                       \
    "rjmp 8f\n\t"                                                                                 \
    "rjmp 1b\n\t"                                                                                 \
    "8:\n\t" /* v[sec] = sum clamped to [-2^14, 2^14] */                                          \
    "cpi %A[s01], 0x01\n\t"                                                                       \
    "ldi %[tmp], 0x40\n\t"                                                                        \
    "cpc %B[s01], %[tmp]\n\t"                                                                     \
    "cpc %A[s23], __zero_reg__\n\t"                                                               \
    "cpc %B[s23], __zero_reg__\n\t"                                                               \
    "brlt 10f\n\t" /* sum < 2^14 + 1 */                                                           \
    "ldi %A[s01], 0x00\n\t"                                                                       \
    "ldi %B[s01], 0x40\n\t"                                                                       \
    "rjmp 11f\n\t"                                                                                \
    "10:\n\t"                                                                                     \
    "cpi %A[s01], 0x00\n\t"                                                                       \
    "ldi %[tmp], 0xC0\n\t"                                                                        \
    "cpc %B[s01], %[tmp]\n\t"                                                                     \
    "ldi %[tmp], 0xFF\n\t"                                                                        \
    "cpc %A[s23], %[tmp]\n\t"                                                                     \
    "cpc %B[s23], %[tmp]\n\t"                                                                     \
    "brge 11f\n\t" /* sum >= -2^14 */                                                             \
    "ldi %A[s01], 0x00\n\t"                                                                       \
    "ldi %B[s01], 0xC0\n\t"                                                                       \
    "11:\n\t"                                                                                     \
    "movw %A[x], %A[v]\n\t"                                                                       \
    "add %A[x], %[sec]\n\t"                                                                       \
    "adc %B[x], __zero_reg__\n\t"                                                                 \
    "add %A[x], %[sec]\n\t"                                                                       \
    "adc %B[x], __zero_reg__\n\t"                                                                 \
    "st %a[x]+, %A[s01]\n\t"                                                                      \
    "st %a[x], %B[s01]\n\t"                                                                       \
    "cpi %[c], %[nt]\n\t"                                                                         \
    "breq 9f\n\t"                                                                                 \
    "mov %[sec], %[t]\n\t"                                                                        \
    "rjmp 0b\n\t"                                                                                 \
    "9:"
typedef char couple_terms_fit_a_byte[PEPFAP_TAB_NUM_COUPLE_TERMS > 0 && PEPFAP_TAB_NUM_COUPLE_TERMS < 256 ? 1 : -1];
PEP_INLINE void couple_terms_avr(pepfap_q14_t v[PEPFAP_TAB_NUM_INST])
{
    const uint8_t *z, *x;
    uint8_t c, sec, t, tmp;
    uint16_t s01, s23, q, cf, r;
    __asm__ volatile(PEP_COUPLE_ASM
                     : [z] "=&z"(z), [x] "=&x"(x), [c] "=&d"(c), [sec] "=&r"(sec), [t] "=&r"(t),
                       [tmp] "=&d"(tmp), [s01] "=&d"(s01), [s23] "=&r"(s23), [q] "=&d"(q), [cf] "=&r"(cf),
                       [r] "=&r"(r)
                     : [v] "r"(v), [tsec] "i"(pepfap_tab_couple_term_sec), [tpri] "i"(pepfap_tab_couple_term_pri),
                       [tcoef] "i"(pepfap_tab_couple_term_coef), [nt] "M"(PEPFAP_TAB_NUM_COUPLE_TERMS)
                     : "memory");
}
#endif

/* Symmetry and coupling from in (not aliasing v) into v[instance id]: the work of
 * pepfap_pep_couple() once the arguments are checked. */
static pepfap_err_t couple(const pepfap_pep_frame_t *in, unsigned options, pepfap_q14_t v[PEPFAP_TAB_NUM_INST])
{
    pepfap_err_t ret;
    uint_fast8_t c;
    typedef char six_sided_peps[PEPFAP_NUM_SIDED_PEPS == 6 ? 1 : -1];
    (void)sizeof(six_sided_peps);

    ret = clamp_into(in->value, v, PEPFAP_NUM_PEPS);
    if (options & PEPFAP_SYMMETRY) {
        /* eq. 3: the left value drives both sides. Six statements: as a loop,
         * arm-none-eabi-gcc calls memcpy() for it. */
        v[PEPFAP_NUM_PEPS + 0] = v[0];
        v[PEPFAP_NUM_PEPS + 1] = v[1];
        v[PEPFAP_NUM_PEPS + 2] = v[2];
        v[PEPFAP_NUM_PEPS + 3] = v[3];
        v[PEPFAP_NUM_PEPS + 4] = v[4];
        v[PEPFAP_NUM_PEPS + 5] = v[5];
    } else if (clamp_into(in->right, v + PEPFAP_NUM_PEPS, PEPFAP_NUM_SIDED_PEPS) != PEPFAP_OK) {
        ret = PEPFAP_CLAMPED;
    }
    if (!(options & PEPFAP_COUPLING))
        return ret;
#if PEP_AVR_ASM
    couple_terms_avr(v); /* the loop below in assembly */
    return ret;
#endif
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
            /* round(coef * primary / 2^14) on magnitudes, the sign put back by adding or
             * subtracting; |coef| <= 2^14 (generator), |primary| <= 2^14: no clamp needed. The
             * primary is the product's first operand: at +-1 (often, and every slow bench
             * input) mul_q14_u16() returns |coef| without a product; at 0 the term is 0. */
            int16_t q = v[PEPFAP_RD_U8(&pepfap_tab_couple_term_pri[c])];
            if (q != 0) {
                int16_t coef = pepfap_rd_i16(&pepfap_tab_couple_term_coef[c]);
                pep_mag_t m = mul_q14_u16((pep_mag_t)(q < 0 ? -q : q), (pep_mag_t)(coef < 0 ? -coef : coef));
                if ((q ^ coef) < 0) /* the signs differ */
                    sum -= (int32_t)m;
                else
                    sum += (int32_t)m;
            }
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
#if PEP_AVR_ASM
PEP_INLINE void clear_frame_avr(pepfap_fap_frame_t *out)
{
    /* AVR: 16 bytes a step, ST through one post-incremented pointer (2 cycles a byte: 600 for
     * the values). In assembly because avr-gcc 5 picks X for any C form of this loop and, X
     * having no displacement, brackets every store with SBIW/ADIW (4 to 6 cycles a byte). Then,
     * through the same pointer, the mask from flash (LPM Z+ / ST X+, 5 cycles a byte against 9)
     * and every byte after it to 0 (viseme, expression, any padding: what the C below writes). */
    uint8_t *b = (uint8_t *)out->value;
    const uint8_t *z;
    uint8_t n16 = (uint8_t)(sizeof out->value / 16u);
    typedef char values_are_16_byte_steps[sizeof out->value % 16u == 0 && sizeof out->value / 16u < 256u ? 1 : -1];
    typedef char mask_follows_values[offsetof(pepfap_fap_frame_t, mask) == sizeof out->value ? 1 : -1];
    (void)sizeof(values_are_16_byte_steps);
    (void)sizeof(mask_follows_values);
    __asm__ volatile("1:\n\t"
                     "st %a0+, __zero_reg__\n\tst %a0+, __zero_reg__\n\t"
                     "st %a0+, __zero_reg__\n\tst %a0+, __zero_reg__\n\t"
                     "st %a0+, __zero_reg__\n\tst %a0+, __zero_reg__\n\t"
                     "st %a0+, __zero_reg__\n\tst %a0+, __zero_reg__\n\t"
                     "st %a0+, __zero_reg__\n\tst %a0+, __zero_reg__\n\t"
                     "st %a0+, __zero_reg__\n\tst %a0+, __zero_reg__\n\t"
                     "st %a0+, __zero_reg__\n\tst %a0+, __zero_reg__\n\t"
                     "st %a0+, __zero_reg__\n\tst %a0+, __zero_reg__\n\t"
                     "dec %1\n\t"
                     "brne 1b\n\t"
                     "ldi %A2, lo8(%3)\n\t"
                     "ldi %B2, hi8(%3)\n\t"
                     ".rept %4\n\t"
                     "lpm __tmp_reg__, %a2+\n\t"
                     "st %a0+, __tmp_reg__\n\t"
                     ".endr\n\t"
                     ".rept %5\n\t"
                     "st %a0+, __zero_reg__\n\t"
                     ".endr"
                     : "+x"(b), "+r"(n16), "=&z"(z)
                     : "i"(pepfap_tab_pep_mask), "n"(PEPFAP_MASK_BYTES),
                       "n"(sizeof *out - sizeof out->value - PEPFAP_MASK_BYTES)
                     : "memory");
}
#endif
static void clear_frame(pepfap_fap_frame_t *out)
{
#if PEP_AVR_ASM
    clear_frame_avr(out);
#else
    uint8_t *pad;
    int32_t *v = out->value;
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
#endif
}

/* One term of pepfap_tab_pep_prog added to (bit 15 of at: subtracted from) the value at byte
 * offset at & PEPFAP_TERM_AT_MASK of out->value: the generator scales the index, so that the
 * hot loop does not (4 * index costs shifts on AVR). */
PEP_INLINE void add_term(pepfap_fap_frame_t *out, uint16_t at, uint32_t m)
{
    int32_t *v = (int32_t *)(void *)((uint8_t *)out->value + (at & PEPFAP_TERM_AT_MASK));
#if defined(__AVR__)
    /* two branches: a 32-bit negation would cost more than the SUB/SBC chain */
    if (at & PEPFAP_TERM_NEG)
        *v -= (int32_t)m;
    else
        *v += (int32_t)m;
#else
    /* the term negated in its register, one add: Thumb-1 has 8 low registers, and the two
     * branches made gcc keep the old value and both results at once (stack spills) */
    int32_t d = (int32_t)m;
    if (at & PEPFAP_TERM_NEG)
        d = -d;
    *v += d;
#endif
}

/* at and mag of the term at t: on AVR one 4-byte flash read (four sequential LPM Z+, against
 * two address set-ups for two words; the struct is little-endian there, at first); elsewhere
 * two halfword loads (a word load could be unaligned, or big-endian). */
#if defined(__AVR__)
#define TERM_READ(t, at_, mag_)                                                                   \
    do {                                                                                          \
        uint32_t w_ = PEPFAP_RD_U32(t);                                                           \
        (at_) = (uint16_t)w_;                                                                     \
        (mag_) = (uint16_t)(w_ >> 16);                                                            \
    } while (0)
#else
#define TERM_READ(t, at_, mag_) ((at_) = (t)->at, (mag_) = (t)->mag)
#endif

/* The terms t .. end-1 of an instance whose key (the first term) may exceed 16 bits. Out of line
 * (rare: an extreme beyond 65535 FAP units), so that its 32-bit values do not take the main
 * loop's registers. */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static void add_terms_wide(pepfap_fap_frame_t *out, const pepfap_pep_term_t *t,
                           const pepfap_pep_term_t *end, uint32_t key)
{
    add_term(out, PEPFAP_RD_U16(&t->at), key);
    for (t++; t < end; t++)
        add_term(out, PEPFAP_RD_U16(&t->at), mul_q14_mag(PEPFAP_RD_U16(&t->mag), key));
}

/* Contributions add; the sum saturates at the FAP's range (unidirectional: at 0). Only the FAPs
 * whose sum can leave the range at all are listed (the generator bounds every sum from the
 * tables): for the others the clamp of pepfap_fap_saturate() never moves a value. */
static void saturate_sums(pepfap_fap_frame_t *out)
{
    uint_fast8_t k, n;
    for (k = 0; (n = PEPFAP_RD_U8(&pepfap_tab_sat_fap[k])) != 0u; k++) { /* 0 ends the list */
        int32_t lo, hi, *v = &out->value[n - 1u];
        if (pepfap_fap_limits(n, &lo, &hi) != PEPFAP_OK)
            continue;
        if (*v > hi)
            *v = hi;
        else if (*v < lo)
            *v = lo;
    }
}

/* The terms of one instance (n >= 1, t its first: the key's) for the PEP magnitude ap: eq. 1,
 * key = round(ap * |T| / 2^14), then eq. 2, round(|alpha| * key / 2^14) per non-key FAP, each
 * added to or subtracted from its FAP (the sign is in the term). */
#if PEP_AVR_ASM
/* AVR: the C of pep_to_fap()'s loop below as one assembly loop (a term 48 cycles, 71 with a
 * product, against 61 and 85 from avr-gcc): the term read with four LPM Z+, the value's address
 * formed in X, the product pepfap_mulhi_round_u16() of pepfap_q14.h (the same four MULs: 4 * mag
 * times the key, rounded by bit 15 of the product; mag 0x4000 takes the key itself), the sign
 * kept in T, the 32-bit value read with LD X+ and written back with ST -X. The key term enters
 * at 4: with the key as its product (|P| = 1: |T| itself). A key whose extreme exceeds 65535 (bit
 * 14 of its at) leaves at once with n untouched, for add_terms_wide(). */
/* The loop of add_instance() below (operands named there) */
#define PEP_TERMS_ASM                                                                              \
    "lpm %A[a01], Z+\n\t"                                                                          \
    "lpm %B[a01], Z+\n\t"                                                                          \
    "lpm %A[k], Z+\n\t"                                                                            \
    "lpm %B[k], Z+\n\t"                                                                            \
    "sbrc %B[a01], 6\n\t" /* PEPFAP_TERM_MAG_BIT16 */                                              \
    "rjmp 9f\n\t"                                                                                  \
    "cpi %B[ap], 0x40\n\t" /* ap == 2^14: key = |T| */                                             \
    "cpc %A[ap], __zero_reg__\n\t"                                                                 \
    "breq 2f\n\t"                                                                                  \
    "movw %A[m], %A[ap]\n\t"                                                                       \
    "lsl %A[m]\n\t"                                                                                \
    "rol %B[m]\n\t"                                                                                \
    "lsl %A[m]\n\t"                                                                                \
    "rol %B[m]\n\t" PEP_MULHI_ROUND("m", "k", "a23", "v")                                                      \
    "movw %A[k], %A[v]\n\t"                                                                        \
    "2:\n\t"                                                                                       \
    "movw %A[v], %A[k]\n\t"                                                                        \
    "rjmp 4f\n\t"                                                                                  \
    "1:\n\t"                                                                                       \
    "lpm %A[a01], Z+\n\t"                                                                          \
    "lpm %B[a01], Z+\n\t"                                                                          \
    "lpm %A[m], Z+\n\t"                                                                            \
    "lpm %B[m], Z+\n\t"                                                                            \
    "movw %A[v], %A[k]\n\t"                                                                        \
    "cpi %B[m], 0x40\n\t" /* alpha 1: the key itself */                                            \
    "cpc %A[m], __zero_reg__\n\t"                                                                  \
    "breq 4f\n\t"                                                                                  \
    "lsl %A[m]\n\t"                                                                                \
    "rol %B[m]\n\t"                                                                                \
    "lsl %A[m]\n\t"                                                                                \
    "rol %B[m]\n\t" PEP_MULHI_ROUND("m", "k", "a23", "v")                                                      \
    "4:\n\t"                                                                                       \
    "movw %A[x], %A[base]\n\t"                                                                     \
    "add %A[x], %A[a01]\n\t"                                                                       \
    "bst %B[a01], 7\n\t"         /* PEPFAP_TERM_NEG */                                             \
    "andi %B[a01], 0x3f\n\t"     /* PEPFAP_TERM_AT_MASK (ANDI keeps C) */                          \
    "adc %B[x], %B[a01]\n\t"                                                                       \
    "ld %A[a01], %a[x]+\n\t"                                                                       \
    "ld %B[a01], %a[x]+\n\t"                                                                       \
    "ld %A[a23], %a[x]+\n\t"                                                                       \
    "ld %B[a23], %a[x]\n\t"                                                                        \
    "brts 5f\n\t"                                                                                  \
    "add %A[a01], %A[v]\n\t"                                                                       \
    "adc %B[a01], %B[v]\n\t"                                                                       \
    "adc %A[a23], __zero_reg__\n\t"                                                                \
    "adc %B[a23], __zero_reg__\n\t"                                                                \
    "rjmp 6f\n\t"                                                                                  \
    "5:\n\t"                                                                                       \
    "sub %A[a01], %A[v]\n\t"                                                                       \
    "sbc %B[a01], %B[v]\n\t"                                                                       \
    "sbc %A[a23], __zero_reg__\n\t"                                                                \
    "sbc %B[a23], __zero_reg__\n\t"                                                                \
    "6:\n\t"                                                                                       \
    "st %a[x], %B[a23]\n\t"                                                                        \
    "st -%a[x], %A[a23]\n\t"                                                                       \
    "st -%a[x], %B[a01]\n\t"                                                                       \
    "st -%a[x], %A[a01]\n\t"                                                                       \
    "dec %[n]\n\t"                                                                                 \
    "brne 1b\n\t"                                                                                  \
    "9:"
PEP_INLINE void add_instance(pepfap_fap_frame_t *out, const pepfap_pep_term_t *t, uint8_t n, uint16_t ap)
{
    const pepfap_pep_term_t *z = t;
    uint8_t *x;
    uint16_t a01, a23, m, k, v;
    __asm__ volatile(PEP_TERMS_ASM
                     : [z] "+z"(z), [n] "+r"(n), [x] "=&x"(x), [a01] "=&d"(a01), [a23] "=&r"(a23),
                       [m] "=&d"(m), [k] "=&r"(k), [v] "=&r"(v)
                     : [base] "r"(out->value), [ap] "d"(ap)
                     : "memory");
    if (n != 0u) { /* an extreme beyond 65535 FAP units: 32-bit terms */
        add_terms_wide(out, t, t + n, mul_q14_mag(ap, 0x10000ul | PEPFAP_RD_U16(&t->mag)));
    }
}
#endif

/* The generator lists the terms of each instance for the sign of P (pepfap_tab_pep_prog): eq. 1
 * with signed extremes, F = P * T+ (P > 0) or |P| * T- (P < 0), the key FAP's sign being the
 * extreme's; then eq. 2 with k = 1, F_j = alpha_j * key, with the alpha the key's sign selects
 * and the sign of the product already in the term. The count of terms in a byte (a dec/brne on
 * AVR, no pointer compare). */
pepfap_err_t pep_to_fap(const pepfap_pep_frame_t *pep, unsigned options, pepfap_fap_frame_t *out)
{
    pepfap_q14_t c[PEPFAP_TAB_NUM_INST];
    pepfap_err_t ret;
    /* uint_fast8_t: a byte on AVR (8-bit counters and indices), a word on ARM */
    uint_fast8_t i, n;

    if (!pep || !out)
        return PEPFAP_ERR_NULL;
    if (options & ~(unsigned)PEPFAP_DEFAULT_OPTIONS)
        return PEPFAP_ERR_ARG;
    ret = couple(pep, options, c);
    clear_frame(out);
    for (i = 0; i < PEPFAP_TAB_NUM_INST; i++) {
        int_fast16_t p = c[i];
        uint_fast8_t sel = (uint_fast8_t)(2u * i + (p < 0)), first;
        const pepfap_pep_term_t *t;
#if !defined(__AVR__)
        const pepfap_pep_term_t *end;
#endif
        uint16_t at, mag;
        pep_mag_t ap, key;
        if (p == 0) /* every term of this instance is round(0) = 0 */
            continue;
        first = PEPFAP_RD_U8(&pepfap_tab_pep_prog_first[sel]);
        n = (uint_fast8_t)(PEPFAP_RD_U8(&pepfap_tab_pep_prog_first[sel + 1u]) - first);
        if (n == 0u) /* a zero extreme: key and terms are 0 */
            continue;
        t = &pepfap_tab_pep_prog[first];
#if PEP_AVR_ASM
        add_instance(out, t, (uint8_t)n, (uint16_t)(p < 0 ? -p : p)); /* the C below in asm */
        continue;
#endif
        TERM_READ(t, at, mag);
        /* |P| <= 2^14, |T| <= 131071 (generator) */
        ap = (pep_mag_t)(p < 0 ? -p : p);
        if (at & PEPFAP_TERM_MAG_BIT16) { /* an extreme beyond 65535 FAP units: 32-bit terms */
            add_terms_wide(out, t, t + n, mul_q14_mag((uint16_t)ap, 0x10000ul | mag));
            continue;
        }
        /* the usual case: key and every term fit 16 bits */
        key = mul_q14_u16(ap, mag);
        add_term(out, at, key);
        /* the alpha terms: on AVR a byte counter (DEC/BRNE), elsewhere an end pointer (the
         * counter took one of Thumb-1's high registers, 6 instructions a step) */
#if defined(__AVR__)
        while (--n != 0u) {
            t++;
#else
        for (end = t + n; ++t != end;) {
#endif
            TERM_READ(t, at, mag);
            /* |alpha| <= 2^14 (generator) */
            add_term(out, at, mul_q14_u16(mag, key));
        }
    }
    /* every PEP-driven FAP is masked, whatever its value: clear_frame() wrote the mask */
    saturate_sums(out);
    return ret;
}
