/* SPDX-License-Identifier: Zlib */
/* The FBA quantiser shared by encoder and decoder: steps, quantisation and dequantisation
 * (spec 8), and the saturating clamp of reconstructions. */
#include "fba_internal.h"
#include "pepfap_tables.h"

/* ---- quantiser ----------------------------------------------------------------------------- */
/* num / d for num < d * 2^16 and d < 2^15: 16 quotient bits by shift and subtract, the
 * remainder in the top half (AVR has no divider; __udivmodsi4 takes some 600 cycles) */
static uint16_t div_q16(uint32_t num, uint16_t d)
{
    uint32_t acc = num;
    uint8_t k;
    for (k = 0; k < 16u; k++) {
        acc <<= 1;
        if ((uint16_t)(acc >> 16) >= d) {
            acc -= (uint32_t)d << 16;
            acc |= 1u;
        }
    }
    return (uint16_t)acc;
}

/* fba_quant() for steps > 2. Out of line, so that the usual steps pay no prologue for its
 * registers (AVR). */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static int32_t quant_general(int32_t x, uint32_t step)
{
    /* Magnitude in unsigned arithmetic: -INT32_MIN does not exist in int32_t. */
    uint32_t mag = x < 0 ? 0u - (uint32_t)x : (uint32_t)x, half = step / 2u, level, num;
    if (mag <= half)
        return 0;
    /* (mag + half) / step; mag <= 2^31 and half < 2^31, so mag + half never wraps. AVR: a
     * 16-bit division when it fits, a 16-bit quotient by shift and subtract when that fits
     * (every level of a range: |level| <= 1860), the 32-bit library division otherwise. */
    num = mag + half;
    if (num <= 0xFFFFu && step <= 0xFFFFu)
        level = (uint16_t)num / (uint16_t)step;
    else if (step < 0x8000u && (num >> 16) < step)
        level = div_q16(num, (uint16_t)step);
    else
        level = num / step;
    if (level > 0x7FFFFFFFul)
        level = 0x7FFFFFFFul;
    return x < 0 ? -(int32_t)level : (int32_t)level;
}

int32_t fba_quant(int32_t x, uint32_t step)
{
    uint32_t mag, level;
    if (step == 0u)
        return x;
    if (step == 1u && x != INT32_MIN) /* the usual steps (qp 1 and 2, fap_quant 1) first */
        return x;
    if (step == 2u) { /* round half up on the magnitude: (mag + 1) / 2, exactly 1 to 0 */
        mag = x < 0 ? 0u - (uint32_t)x : (uint32_t)x;
        level = mag <= 1u ? 0u : (mag + 1u) >> 1;
        return x < 0 ? -(int32_t)level : (int32_t)level;
    }
    return quant_general(x, step);
}

int16_t fba_quant_small(int32_t x, uint16_t step)
{
    uint32_t mag, num, acc;
    uint16_t half;
    uint8_t k;
    if (step <= 1u) /* |x| <= 4095: the level is the value */
        return (int16_t)x;
    mag = x < 0 ? 0u - (uint32_t)x : (uint32_t)x;
    half = (uint16_t)(step >> 1);
    if (mag <= half)
        return 0;
    num = mag + half; /* < 4096 * step: 12 quotient bits */
    if (step == 2u) {
        acc = num >> 1;
    } else {
        /* shift and subtract as div_q16() above, started 12 bits from the end: num >> 12 <
         * step is the remainder before the first step, the low 12 bits of num enter below */
        acc = ((uint32_t)(uint16_t)(num >> 12) << 16) | (uint16_t)((uint16_t)num << 4);
        for (k = 0; k < 12u; k++) {
            acc <<= 1;
            if ((uint16_t)(acc >> 16) >= step) {
                acc -= (uint32_t)step << 16;
                acc |= 1u;
            }
        }
        acc &= 0xFFFu;
    }
    return x < 0 ? (int16_t)-(int16_t)acc : (int16_t)acc;
}

/* fba_dequant() beyond the usual steps; out of line as quant_general() */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static int32_t dequant_general(int32_t level, uint32_t step)
{
    uint32_t mag = level < 0 ? 0u - (uint32_t)level : (uint32_t)level, limit;
    if (mag <= 0xFFFFu && step <= 0x7FFFu) { /* < 2^31, no division for the limit (AVR) */
        uint32_t prod = (uint32_t)(uint16_t)mag * (uint16_t)step;
        return level < 0 ? -(int32_t)prod : (int32_t)prod;
    }
    limit = 0x7FFFFFFFul / step;
    if (mag > limit)
        return level < 0 ? -0x7FFFFFFFl - 1 : 0x7FFFFFFFl;
    return level < 0 ? -(int32_t)(mag * step) : (int32_t)(mag * step);
}

int32_t fba_dequant(int32_t level, uint32_t step)
{
    uint32_t mag;
    if (step <= 1u) /* 0: levels are values; 1: level * 1 never saturates */
        return level;
    if (step == 2u) { /* the usual step (qp 2): a shift */
        mag = level < 0 ? 0u - (uint32_t)level : (uint32_t)level;
        if (mag <= 0x3FFFFFFFul)
            return level < 0 ? -(int32_t)(mag << 1) : (int32_t)(mag << 1);
    }
    return dequant_general(level, step);
}

uint32_t fba_step_ll(unsigned i, unsigned fap_quant)
{
    /* straight from the table (pepfap_fap_info() would read every column) */
    if (i >= PEPFAP_NUM_FAPS)
        return (uint32_t)fap_quant;
    if (fap_quant <= 0xFFFFu) /* always (<= 31): a 16 x 16 bit product (AVR) */
        return (uint32_t)PEPFAP_RD_U16(&pepfap_tab_fap_qp[i]) * (uint16_t)fap_quant;
    return (uint32_t)PEPFAP_RD_U16(&pepfap_tab_fap_qp[i]) * (uint32_t)fap_quant;
}

uint32_t fba_step_sub(unsigned sub, unsigned fap_quant)
{
    /* Selects are sent as they are (5.6); blend and intensities with step fap_quant (8.2). */
    if (sub == FBA_SUB_VIS_BLEND || sub == FBA_SUB_EXP_INT1 || sub == FBA_SUB_EXP_INT2)
        return (uint32_t)fap_quant;
    return 0u;
}

/* v limited to [lo, hi]; sets *clamped when it had to move it (encoder and decoder). */
int32_t fba_clamp32(int32_t v, int32_t lo, int32_t hi, uint8_t *clamped)
{
    if (v < lo) {
        *clamped = 1;
        return lo;
    }
    if (v > hi) {
        *clamped = 1;
        return hi;
    }
    return v;
}
