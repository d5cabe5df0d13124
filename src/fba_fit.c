/* SPDX-License-Identifier: Zlib */
/* Range tables fitted to one intra period (SPEC.md 4.3): for host encoders that see the data
 * before they code it (`pepfap encode`). The closed loop is simulated exactly as fba_enc.c codes
 * it (fba_quant, the clamp to the intra range, prev + level * step). */
#include "fba_internal.h"

/* Smallest range code whose magnitude in levels (v * 60 / s) is at least m; 31 when none is. */
static uint8_t code_for(int32_t m, unsigned q)
{
    unsigned v;
    if (m <= 0)
        return 0;
    for (v = 0; v < FBA_RANGE_V_MAX; v++)
        if ((int32_t)fba_range_levels(v, q) >= m)
            break;
    return (uint8_t)v;
}

/* ceil(x / unit) for x >= 0, x limited first so nothing overflows. */
static int32_t ceil_div(int32_t x, int32_t unit, int32_t cap)
{
    if (x > cap)
        x = cap;
    return (x + unit - 1) / unit;
}

pepfap_err_t pepfap_fba_fit_ranges(const pepfap_fap_frame_t *frames, size_t count,
                                   const uint8_t *mask, unsigned fap_quant,
                                   pepfap_fba_ranges_t *out, uint32_t *clamped, int32_t *last)
{
    unsigned i;
    size_t k;
    uint32_t nclamped = 0;
    if (!frames || !mask || !out)
        return PEPFAP_ERR_NULL;
    if (count == 0u || fap_quant > 31u)
        return PEPFAP_ERR_ARG;
    for (i = 0; i < PEPFAP_NUM_FAPS; i++)
        out->intra_max[i] = out->intra_min[i] = out->inter_max[i] = out->inter_min[i] = 0;
    for (i = FBA_FIRST_LL; i < PEPFAP_NUM_FAPS; i++) {
        uint32_t step = fba_step_ll(i, fap_quant);
        int32_t unit = step ? (int32_t)step : 1;
        /* one level more than the widest range: enough to tell "beyond" */
        int32_t cap = ((int32_t)fba_range_levels(FBA_RANGE_V_MAX, fap_quant) + 1) * unit;
        int32_t hi = 0, lo = 0, vlo, vhi, recon = 0, dhi = 0, dlo = 0;
        if (!fba_mask_bit(mask, i))
            continue;
        /* the intra range holds every value of the period (so every reconstruction too: it is
         * within half a step of its value, on a multiple of the step) */
        for (k = 0; k < count; k++) {
            int32_t x = frames[k].value[i], m;
            if (x > 0 && (m = ceil_div(x, unit, cap)) > hi)
                hi = m;
            if (x < 0 && (m = ceil_div(x == INT32_MIN ? INT32_MAX : -x, unit, cap)) > lo)
                lo = m;
        }
        out->intra_max[i] = code_for(hi, fap_quant);
        out->intra_min[i] = code_for(lo, fap_quant);
        vhi = (int32_t)fba_range_levels(out->intra_max[i], fap_quant) * unit;
        vlo = -(int32_t)fba_range_levels(out->intra_min[i], fap_quant) * unit;
        /* the closed loop of the encoder: frame 0 intra, then differences from the previous
         * reconstruction */
        for (k = 0; k < count; k++) {
            uint8_t c = 0;
            int32_t t = fba_clamp32(frames[k].value[i], vlo, vhi, &c), level;
            nclamped += c;
            level = fba_quant(k == 0u ? t : t - recon, step);
            if (k > 0u) {
                if (level > dhi)
                    dhi = level;
                if (level < dlo)
                    dlo = level;
            }
            recon = (k == 0u ? 0 : recon) + level * unit;
        }
        out->inter_max[i] = code_for(dhi, fap_quant);
        out->inter_min[i] = code_for(-dlo, fap_quant);
        if (last)
            last[i] = recon;
    }
    if (clamped)
        *clamped = nclamped;
    return PEPFAP_OK;
}
