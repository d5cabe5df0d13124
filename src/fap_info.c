/* SPDX-License-Identifier: Zlib */
/* Per-FAP data of the MPEG-4 table (tables/fap_table.csv), read from flash. */
#include "pepfap.h"
#include "pepfap_tables.h"

pepfap_err_t pepfap_fap_info(unsigned n, pepfap_fap_info_t *out)
{
    unsigned i;
    if (!out)
        return PEPFAP_ERR_NULL;
    if (n < 1u || n > PEPFAP_NUM_FAPS)
        return PEPFAP_ERR_ARG;
    i = n - 1u;
    out->group = PEPFAP_RD_U8(&pepfap_tab_fap_group[i]);
    out->unit = PEPFAP_RD_U8(&pepfap_tab_fap_unit[i]);
    out->unidirectional = PEPFAP_RD_U8(&pepfap_tab_fap_unidir[i]);
    out->qp = PEPFAP_RD_U16(&pepfap_tab_fap_qp[i]);
    out->intra_range = PEPFAP_RD_U16(&pepfap_tab_fap_intra[i]);
    out->inter_range = PEPFAP_RD_U16(&pepfap_tab_fap_inter[i]);
    return PEPFAP_OK;
}

pepfap_err_t pepfap_fap_limits(unsigned n, int32_t *min, int32_t *max)
{
    int32_t span;
    unsigned i;
    if (!min || !max)
        return PEPFAP_ERR_NULL;
    /* FAP 1 and 2 carry sub-values (viseme, expression), not one value with a range. */
    if (n < 3u || n > PEPFAP_NUM_FAPS)
        return PEPFAP_ERR_ARG;
    i = n - 1u;
    span = (int32_t)PEPFAP_RD_U16(&pepfap_tab_fap_intra[i]) * (int32_t)PEPFAP_RD_U16(&pepfap_tab_fap_qp[i]);
    *max = span;
    *min = PEPFAP_RD_U8(&pepfap_tab_fap_unidir[i]) ? 0 : -span;
    return PEPFAP_OK;
}

unsigned pepfap_fap_saturate(pepfap_fap_frame_t *frame)
{
    unsigned n, changed = 0;
    if (!frame)
        return 0;
    for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
        int32_t lo, hi, *v = &frame->value[n - 1u];
        if (!pepfap_fap_is_set(frame, n) || pepfap_fap_limits(n, &lo, &hi) != PEPFAP_OK)
            continue;
        if (*v > hi) {
            *v = hi;
            changed++;
        } else if (*v < lo) {
            *v = lo;
            changed++;
        }
    }
    return changed;
}
