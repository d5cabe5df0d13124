/* SPDX-License-Identifier: Zlib */
/* The 16-bit arithmetic decoder of MPEG-4 FBA (spec 6.5), model-agnostic: the caller looks the
 * target count up in whatever model it keeps and hands the symbol's bounds back. */
#include "fba_dec_internal.h"

pepfap_err_t fba_arith_dec_reset(fba_arith_dec_t *ad, fba_bitr_t *r)
{
    unsigned i, b;
    pepfap_err_t e;
    ad->low = 0;
    ad->high = FBA_TOP;
    ad->code = 0;
    r->zero_run = 0;
    for (i = 0; i < 16u; i++) {
        e = fba_bitr_coded_bit(r, &b);
        if (e != PEPFAP_OK)
            return e;
        ad->code = (ad->code << 1) | (uint32_t)b;
    }
    return PEPFAP_OK;
}

int32_t fba_arith_dec_target(const fba_arith_dec_t *ad, uint32_t total)
{
    uint32_t length = ad->high - ad->low + 1u;
    uint32_t cum;
    /* A valid stream keeps low <= code <= high; anything else is garbage, not arithmetic. */
    if (ad->code < ad->low || ad->code > ad->high || total == 0u || total > 16383u)
        return (int32_t)PEPFAP_ERR_SYMBOL;
    /* (code - low + 1) <= 65536 and total <= 16383: the product stays below 2^30. */
    cum = ((ad->code - ad->low + 1u) * total - 1u) / length;
    if (cum >= total)
        return (int32_t)PEPFAP_ERR_SYMBOL;
    return (int32_t)cum;
}

pepfap_err_t fba_arith_dec_consume(fba_arith_dec_t *ad, fba_bitr_t *r, uint32_t c_hi, uint32_t c_lo,
                                   uint32_t total)
{
    uint32_t length = ad->high - ad->low + 1u;
    unsigned b;
    pepfap_err_t e;
    if (total == 0u || c_lo >= c_hi || c_hi > total)
        return PEPFAP_ERR_SYMBOL;
    ad->high = ad->low - 1u + (length * c_hi) / total;
    ad->low = ad->low + (length * c_lo) / total;
    for (;;) {
        if (ad->high < FBA_Q2) {
            /* nothing subtracted */
        } else if (ad->low >= FBA_Q2) {
            ad->code -= FBA_Q2;
            ad->low -= FBA_Q2;
            ad->high -= FBA_Q2;
        } else if (ad->low >= FBA_Q1 && ad->high < FBA_Q3) {
            ad->code -= FBA_Q1;
            ad->low -= FBA_Q1;
            ad->high -= FBA_Q1;
        } else {
            break;
        }
        e = fba_bitr_coded_bit(r, &b);
        if (e != PEPFAP_OK)
            return e;
        ad->low = 2u * ad->low;
        ad->high = 2u * ad->high + 1u;
        /* For garbage input code may have left [low, high] and wrapped (unsigned, defined);
         * the next fba_arith_dec_target() rejects it. */
        ad->code = (2u * ad->code) | (uint32_t)b;
    }
    return PEPFAP_OK;
}
