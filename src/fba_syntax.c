/* SPDX-License-Identifier: Zlib */
/* What the FBA syntax fixes, shared by encoder and decoder: the mask groups of spec section 4
 * and the range codes (spec 5.5). */
#include "fba_internal.h"
#include "pepfap_tables.h"

/* mask_index of spec section 4, in flash (AVR keeps nothing in RAM): fba_internal.h. */
const uint8_t fba_group_first_tab[PEPFAP_NUM_FAP_GROUPS + 2u] PEPFAP_FLASH = {
    0, 2, 18, 30, 38, 42, 47, 50, 60, 64, 68, 68};

unsigned fba_group_first(unsigned g)
{
    if (g > PEPFAP_NUM_FAP_GROUPS)
        g = PEPFAP_NUM_FAP_GROUPS;
    return PEPFAP_RD_U8(&fba_group_first_tab[g]);
}

unsigned fba_group_mask_type(const uint8_t *mask, unsigned g)
{
    unsigned first = fba_group_first(g - 1u), end = fba_group_first(g);
    /* walks the mask byte by byte with a one-bit mask and 8-bit counters: no variable shift and
     * no index arithmetic per bit (AVR) */
    const uint8_t *p = &mask[first >> 3];
    uint8_t bit = (uint8_t)(1u << (first & 7u)), set = 0, k = (uint8_t)(end - first), left = k;
    for (; left > 0u; left--) {
        if (*p & bit)
            set++;
        bit = (uint8_t)(bit << 1);
        if (bit == 0u) {
            bit = 1u;
            p++;
        }
    }
    if (set == 0u)
        return 0u;
    return set == k ? 3u : 1u;
}

/* ---- ranges -------------------------------------------------------------------------------- */
int16_t fba_range_levels(unsigned v, unsigned fap_quant)
{
    if (v > FBA_RANGE_V_MAX)
        v = FBA_RANGE_V_MAX;
    if (fap_quant <= 1u) /* the usual case, no division */
        return (int16_t)((uint16_t)v * FBA_RANGE_DELTA);
    return (int16_t)(((uint16_t)v * FBA_RANGE_DELTA) / fba_range_divisor(fap_quant));
}

unsigned fba_default_range_v(unsigned i, int inter)
{
    if (i >= PEPFAP_NUM_FAPS)
        return 0u;
    return fba_range_v_ceil(inter ? PEPFAP_RD_U16(&pepfap_tab_fap_inter[i])
                                  : PEPFAP_RD_U16(&pepfap_tab_fap_intra[i]));
}

unsigned fba_range_v_ceil(uint32_t magnitude)
{
    if (magnitude > FBA_RANGE_V_MAX * FBA_RANGE_DELTA)
        return FBA_RANGE_V_MAX;
    /* x = magnitude + 59 <= 1919 here, and x / 60 == (x * 2185) >> 17 for every x <= 1919
     * (2185 = ceil(2^17 / 60); checked exhaustively in tests/test_fba_perf.c): a multiply
     * instead of a division (AVR) */
    return (unsigned)((uint16_t)(((uint32_t)(uint16_t)(magnitude + (FBA_RANGE_DELTA - 1u)) * 2185u) >> 16) >> 1);
}

void fba_sub_range(unsigned sub, unsigned fap_quant, int inter, int16_t *min, int16_t *max)
{
    int16_t top;
    if (sub == FBA_SUB_VIS_SEL1 || sub == FBA_SUB_VIS_SEL2)
        top = (int16_t)(FBA_NUM_VISEMES - 1u);
    else if (sub == FBA_SUB_EXP_SEL1 || sub == FBA_SUB_EXP_SEL2)
        top = (int16_t)(FBA_NUM_EXPR_SELECTS - 1u);
    else if (fap_quant <= 1u) /* 0, and the usual 1: (63 + 0) / 1; no division (AVR) */
        top = (int16_t)FBA_SUB_VALUE_MAX;
    else /* the decoder's B (spec 14.3), not the reference encoder's 63 / fap_quant */
        top = (int16_t)((FBA_SUB_VALUE_MAX + fap_quant / 2u) / fap_quant);
    *max = top;
    *min = inter ? (int16_t)-top : 0;
}
