/* SPDX-License-Identifier: Zlib */
/* Internal: the Q14 product of the hot paths (src/pep.c, src/anim.c), the same bits on every ISA.
 *
 * pepfap_mul_q14_u16(a, b) = round(a * b / 2^14) on magnitudes a <= 2^14, b <= 0xFFFF (ties away
 * from zero, i.e. up: (a * b + 2^13) >> 14); the result is <= 0xFFFF.
 * AVR: (a * b + 2^13) >> 14 == (4a * b + 2^15) >> 16, the upper half of one 16 x 16 bit product
 * of 4a and b, rounded: no shift at all (avr-gcc -Os shifts a 32-bit value by 14 in a 14-step
 * loop, some 70 cycles). The product is four MULs inline, 23 cycles: libgcc's __umulhisi3 forms
 * all 32 bits behind a call, and avr-gcc moves its operands and result around it (some 40
 * cycles in all). Adding 2^15 carries into the upper half exactly when bit 15 of the product is
 * set, so the rounding is that bit added. 4a fits 16 bits unless a = 2^14, where the result is
 * b (a PEP at +-1, an alpha of 1, a finished easing). Elsewhere the plain expression (one MUL,
 * two shifts). tests/vec_core.c checks it (through pepfap_q14_mul) against the plain formula on
 * every ISA. */
#ifndef PEPFAP_Q14_H
#define PEPFAP_Q14_H

#include <stdint.h>

#if defined(__GNUC__)
#define PEPFAP_INLINE static inline __attribute__((always_inline))
#else
#define PEPFAP_INLINE static inline
#endif

/* A magnitude below 2^16: 16 bits on AVR, 32 elsewhere (no halfword truncations on ARM) */
#if defined(__AVR__)
typedef uint16_t pepfap_mag_t; /* (PEPFAP_NO_AVR_ASM: the plain C product, for comparison) */
#else
typedef uint32_t pepfap_mag_t;
#endif

#if defined(__AVR__) && !defined(PEPFAP_NO_AVR_ASM)
/* (x * y + 2^15) >> 16 */
PEPFAP_INLINE uint16_t pepfap_mulhi_round_u16(uint16_t x, uint16_t y)
{
    uint16_t r;
    uint8_t mid; /* bits 8..15 of the product */
    __asm__("mul %A[x], %A[y]\n\t"
            "mov %[mid], r1\n\t"
            "mul %B[x], %B[y]\n\t"
            "movw %A[r], r0\n\t"
            "mul %A[x], %B[y]\n\t"
            "add %[mid], r0\n\t"
            "adc %A[r], r1\n\t"
            "clr __zero_reg__\n\t"
            "adc %B[r], __zero_reg__\n\t"
            "mul %B[x], %A[y]\n\t"
            "add %[mid], r0\n\t"
            "adc %A[r], r1\n\t"
            "clr __zero_reg__\n\t"
            "adc %B[r], __zero_reg__\n\t"
            "lsl %[mid]\n\t" /* bit 15 into carry: the rounding */
            "adc %A[r], __zero_reg__\n\t"
            "adc %B[r], __zero_reg__"
            : [r] "=&r"(r), [mid] "=&r"(mid)
            : [x] "r"(x), [y] "r"(y));
    return r;
}

/* x * y, all 32 bits (four MULs inline: libgcc's __umulhisi3 is the same work behind a call) */
PEPFAP_INLINE uint32_t pepfap_mul_u16(uint16_t x, uint16_t y)
{
    uint32_t r;
    __asm__("mul %A[x], %A[y]\n\t"
            "movw %A[r], r0\n\t"
            "mul %B[x], %B[y]\n\t"
            "movw %C[r], r0\n\t"
            "mul %A[x], %B[y]\n\t"
            "add %B[r], r0\n\t"
            "adc %C[r], r1\n\t"
            "clr __zero_reg__\n\t"
            "adc %D[r], __zero_reg__\n\t"
            "mul %B[x], %A[y]\n\t"
            "add %B[r], r0\n\t"
            "adc %C[r], r1\n\t"
            "clr __zero_reg__\n\t"
            "adc %D[r], __zero_reg__"
            : [r] "=&r"(r)
            : [x] "r"(x), [y] "r"(y));
    return r;
}

PEPFAP_INLINE pepfap_mag_t pepfap_mul_q14_u16(pepfap_mag_t a, pepfap_mag_t b)
{
    if (a == 0x4000u)
        return b;
    return pepfap_mulhi_round_u16((uint16_t)(a << 2), b);
}
#else
PEPFAP_INLINE uint32_t pepfap_mul_u16(uint16_t x, uint16_t y) { return (uint32_t)x * y; }

PEPFAP_INLINE pepfap_mag_t pepfap_mul_q14_u16(pepfap_mag_t a, pepfap_mag_t b)
{
    /* (x + 2^13) >> 14 == ((x >> 13) + 1) >> 1: the same rounding without the constant 2^13,
     * which Thumb-1 cannot add as an immediate (it took a register, and the loop of
     * pep_to_fap() then spilled to the stack) */
    return (pepfap_mag_t)(((((uint32_t)a * b) >> 13) + 1u) >> 1);
}
#endif

#endif /* PEPFAP_Q14_H */
