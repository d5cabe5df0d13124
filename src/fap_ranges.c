/* SPDX-License-Identifier: Zlib */
/* Intra ranges fitted to what pep_to_fap() can produce (SPEC.md "Firmware ranges"): range codes
 * for one fap_quant from the generated extremes (tables/gen_tables.c compute_fit()). */
#include "fba_internal.h"
#include "pepfap_tables.h"

/* The smallest code v whose range, v * 60 / s levels of this step, holds value x itself (not
 * only its rounded level: the encoder clamps a value beyond levels * step, SPEC.md 4), i.e.
 * v * 60 / s >= ceil(|x| / step). */
static uint8_t fit_code(int32_t x, unsigned i, unsigned fap_quant, int *clamped)
{
    uint32_t step = fba_step_ll(i, fap_quant);
    uint32_t mag = x < 0 ? 0u - (uint32_t)x : (uint32_t)x;
    int32_t level = (int32_t)(step ? (mag + step - 1u) / step : mag);
    unsigned v;
    for (v = 0; v <= FBA_RANGE_V_MAX; v++)
        if ((int32_t)fba_range_levels(v, fap_quant) >= level)
            return (uint8_t)v;
    *clamped = 1; /* only at fap_quant 0 (step 0: levels are FAP units) for the eyeballs */
    return (uint8_t)FBA_RANGE_V_MAX;
}

pepfap_err_t pepfap_fba_pep_ranges(unsigned fap_quant, unsigned inter_range, pepfap_fba_ranges_t *out)
{
    unsigned i;
    int clamped = 0;
    if (!out)
        return PEPFAP_ERR_NULL;
    if (fap_quant > 31u || inter_range > FBA_RANGE_V_MAX)
        return PEPFAP_ERR_ARG;
    for (i = 0; i < PEPFAP_NUM_FAPS; i++) {
        uint8_t inter = (uint8_t)(inter_range ? inter_range : 1u);
        if (i < FBA_FIRST_LL) { /* FAP 1, 2: no low-level range */
            out->intra_max[i] = out->intra_min[i] = out->inter_max[i] = out->inter_min[i] = 0;
            continue;
        }
        out->intra_max[i] = fit_code(pepfap_rd_i32(&pepfap_tab_fit_max[i]), i, fap_quant, &clamped);
        out->intra_min[i] = fit_code(pepfap_rd_i32(&pepfap_tab_fit_min[i]), i, fap_quant, &clamped);
        out->inter_max[i] = inter;
        out->inter_min[i] = inter;
    }
    return clamped ? PEPFAP_CLAMPED : PEPFAP_OK;
}
