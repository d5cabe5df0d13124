/* SPDX-License-Identifier: Zlib */
/* The top half of a 16 x 16-bit product in AVR inline assembly, shared by the decoder
 * (fba_dec_internal.h: fba_mulhi16, its reciprocal divisions) and the servo mapper (servo.c:
 * the rounded product). Not public. avr-gcc -Os computes (uint32_t)a * b with a call of libgcc's
 * __umulhisi3 and then shifts; here the four 8 x 8 MULs in line, about 20 cycles. The callers
 * keep the plain C as the reference and the path for every other target (COMMON.md session 6);
 * the AVR golden vectors (vec_fbadec, vec_servo) and the receiver's pulse widths prove this. */
#ifndef PEPFAP_MUL16_H
#define PEPFAP_MUL16_H

#include <stdint.h>

#if defined(__AVR__) && defined(__GNUC__)
/* t collects bits 8..15 of the product (its carries go up), r the top 16 bits; TAIL runs before
 * r1 (avr-gcc's zero register) is cleared again at the end. */
#define PEPFAP_MUL16_HI_ASM(TAIL)                                                                  \
    __asm__("clr  %[z]\n\t"                                                                        \
            "mul  %A[a], %A[b]\n\t"                                                                \
            "mov  %[t], r1\n\t"                                                                    \
            "mul  %B[a], %B[b]\n\t"                                                                \
            "movw %A[r], r0\n\t"                                                                   \
            "mul  %B[a], %A[b]\n\t"                                                                \
            "add  %[t], r0\n\t"                                                                    \
            "adc  %A[r], r1\n\t"                                                                   \
            "adc  %B[r], %[z]\n\t"                                                                 \
            "mul  %A[a], %B[b]\n\t"                                                                \
            "add  %[t], r0\n\t"                                                                    \
            "adc  %A[r], r1\n\t"                                                                   \
            "adc  %B[r], %[z]\n\t" TAIL "clr  r1"                                                  \
            : [r] "=&r"(r), [t] "=&r"(t), [z] "=&r"(z)                                             \
            : [a] "r"(a), [b] "r"(b)                                                               \
            : "r0", "cc")

/* C: (uint16_t)(((uint32_t)a * b) >> 16) */
__attribute__((always_inline)) static inline uint16_t pepfap_mul16_hi_avr(uint16_t a, uint16_t b)
{
    uint16_t r;
    uint8_t t, z;
    PEPFAP_MUL16_HI_ASM("");
    return r;
}

/* C: (uint16_t)(((uint32_t)a * b + 32768u) >> 16), which fits (a * b + 2^15 < 2^32): the carry
 * out of the low half when 2^15 is added is bit 15 of the product, bit 7 of t; "lsl t" puts it
 * in C for the two adds. */
__attribute__((always_inline)) static inline uint16_t pepfap_mul16_hi_round_avr(uint16_t a, uint16_t b)
{
    uint16_t r;
    uint8_t t, z;
    PEPFAP_MUL16_HI_ASM("lsl  %[t]\n\t"
                        "adc  %A[r], %[z]\n\t"
                        "adc  %B[r], %[z]\n\t");
    return r;
}
#endif

#endif /* PEPFAP_MUL16_H */
