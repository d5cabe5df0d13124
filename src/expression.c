/* SPDX-License-Identifier: Zlib */
/* Expressions (tables/expressions.csv: neutral + paper Table 4, then any user presets): one row at
 * an intensity, or a blend of two rows. The result is a PEP frame for pep_to_fap(), both sides
 * equal. */
#include "pepfap.h"
#include "pepfap_tables.h"

static pepfap_q14_t clamp_unit(pepfap_q14_t v, pepfap_err_t *ret)
{
    if (v < 0) {
        *ret = PEPFAP_CLAMPED;
        return 0;
    }
    if (v > PEPFAP_Q14_ONE) {
        *ret = PEPFAP_CLAMPED;
        return PEPFAP_Q14_ONE;
    }
    return v;
}

/* round(x / 16384), ties away from zero, for |x| < 2^31 */
static int32_t round_q14(int32_t x)
{
    uint32_t m = x < 0 ? (uint32_t)0 - (uint32_t)x : (uint32_t)x;
    m = (m + 8192u) >> 14;
    return x < 0 ? -(int32_t)m : (int32_t)m;
}

unsigned pepfap_expression_count(void) { return PEPFAP_EXPR_TABLE_COUNT; }

pepfap_err_t pepfap_expression_blend(pepfap_expression_id_t a, pepfap_expression_id_t b, pepfap_q14_t weight_b,
                                     pepfap_q14_t intensity, pepfap_pep_frame_t *out)
{
    pepfap_err_t ret = PEPFAP_OK;
    unsigned k;
    int32_t wa;
    if (!out)
        return PEPFAP_ERR_NULL;
    if ((unsigned)a >= PEPFAP_EXPR_TABLE_COUNT || (unsigned)b >= PEPFAP_EXPR_TABLE_COUNT)
        return PEPFAP_ERR_ARG;
    weight_b = clamp_unit(weight_b, &ret);
    intensity = clamp_unit(intensity, &ret);
    wa = (int32_t)PEPFAP_Q14_ONE - weight_b;
    for (k = 0; k < PEPFAP_NUM_PEPS; k++) {
        int32_t va = pepfap_rd_i16(&pepfap_tab_expr_pep[a][k]);
        int32_t vb = pepfap_rd_i16(&pepfap_tab_expr_pep[b][k]);
        /* |va|, |vb| <= 2^14 and wa + weight_b = 2^14: the sum stays below 2^29 */
        int32_t mix = round_q14(va * wa + vb * (int32_t)weight_b);
        out->value[k] = (pepfap_q14_t)pepfap_q14_mul(mix, intensity);
    }
    for (k = 0; k < PEPFAP_NUM_SIDED_PEPS; k++)
        out->right[k] = out->value[k];
    return ret;
}

pepfap_err_t pepfap_expression_pep(pepfap_expression_id_t id, pepfap_q14_t intensity, pepfap_pep_frame_t *out)
{
    /* weight 0 of b: exactly row id times intensity (one rounding) */
    return pepfap_expression_blend(id, id, 0, intensity, out);
}
