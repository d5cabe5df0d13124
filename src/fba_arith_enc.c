/* The 16-bit arithmetic encoder of MPEG-4 FBA (spec 6.2, 6.3). Registers are uint32_t so the
 * products length * cumul (< 2^16 * 2^14) are exact on 16-bit-int targets too. */
#include "fba_internal.h"

/* emit(b): b, then the owed opposite bits; all through the stuffing filter. */
static void emit(fba_arith_enc_t *ae, fba_bitw_t *w, unsigned bit)
{
    fba_bitw_coded(w, bit);
    while (ae->pending > 0u) {
        fba_bitw_coded(w, bit ^ 1u);
        ae->pending--;
    }
}

void fba_arith_enc_start(fba_arith_enc_t *ae, fba_bitw_t *w)
{
    ae->low = 0;
    ae->high = FBA_TOP;
    ae->pending = 0;
    fba_bitw_segment_start(w);
}

void fba_arith_enc_symbol(fba_arith_enc_t *ae, fba_bitw_t *w, const fba_model_t *m, uint16_t s)
{
    uint32_t length = ae->high - ae->low + 1u;
    uint32_t total = fba_model_total(m);
    uint32_t c_hi = fba_model_cumul(m, s);
    uint32_t c_lo = fba_model_cumul(m, (uint16_t)(s + 1u));
    /* Both lines use the old low. (length * c_hi) / total >= 1 because c_hi >= 1 and
     * length > total, so the "- 1" never wraps. */
    ae->high = ae->low + (length * c_hi) / total - 1u;
    ae->low = ae->low + (length * c_lo) / total;
    for (;;) {
        if (ae->high < FBA_Q2) {
            emit(ae, w, 0u);
        } else if (ae->low >= FBA_Q2) {
            emit(ae, w, 1u);
            ae->low -= FBA_Q2;
            ae->high -= FBA_Q2;
        } else if (ae->low >= FBA_Q1 && ae->high < FBA_Q3) {
            ae->pending++;
            ae->low -= FBA_Q1;
            ae->high -= FBA_Q1;
        } else {
            break;
        }
        ae->low = 2u * ae->low;
        ae->high = 2u * ae->high + 1u;
    }
}

void fba_arith_enc_flush(fba_arith_enc_t *ae, fba_bitw_t *w, uint8_t tag)
{
    ae->pending++;
    emit(ae, w, ae->low < FBA_Q1 ? 0u : 1u);
    ae->low = 0;
    ae->high = FBA_TOP;
    fba_bitw_segment_end(w, tag);
}
