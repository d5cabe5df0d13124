/* SPDX-License-Identifier: Zlib */
/* The 16-bit arithmetic encoder of MPEG-4 FBA (spec 6.2, 6.3). Registers are uint32_t so the
 * products length * cumul (< 2^16 * 2^14) are exact on 16-bit-int targets too. */
#include "fba_internal.h"

/* emit(b): b, then the owed opposite bits; all through the stuffing filter. */
static void emit(fba_arith_enc_t *ae, fba_bitw_t *w, unsigned bit)
{
    fba_bitw_coded_follow(w, bit, ae->pending);
    ae->pending = 0;
}

void fba_arith_enc_start(fba_arith_enc_t *ae, fba_bitw_t *w)
{
    ae->low = 0;
    ae->high = FBA_TOP;
    ae->pending = 0;
    fba_bitw_segment_start(w);
}

/* num / d for num < d * 2^17 and 1 <= d < 2^15: the 17 quotient bits by shift and subtract with
 * a 16-bit remainder (rem < d before each shift). AVR has no divider; this costs well under half
 * of the 32-bit library division. */
static uint32_t div_q17(uint32_t num, uint16_t d)
{
    uint16_t hi = (uint16_t)(num >> 16);
    uint16_t rem = (uint16_t)(hi >> 1);
    uint32_t q16 = 0; /* quotient bit 16 */
    uint32_t acc;     /* rem : lo, one register: a shift moves lo's top bit into rem */
    uint8_t k;
    rem = (uint16_t)((unsigned)(rem << 1) | (hi & 1u));
    if (rem >= d) {
        rem = (uint16_t)(rem - d);
        q16 = (uint32_t)1u << 16;
    }
    /* lo's bits leave at the top while the quotient bits enter at the bottom; rem < d < 2^15,
     * so the shifted remainder never loses a bit */
    acc = ((uint32_t)rem << 16) | (uint16_t)num;
    for (k = 0; k < 16u; k++) {
        acc <<= 1;
        if ((uint16_t)(acc >> 16) >= d) {
            acc -= (uint32_t)d << 16;
            acc |= 1u;
        }
    }
    return q16 | (uint16_t)acc;
}

/* (length * c) / total, length <= 2^16, c <= total */
static uint32_t scale(uint32_t length, uint16_t c, uint16_t total)
{
    uint32_t num = length * c;
    if (total < 0x8000u) /* always: totals stay below 16384 (spec 7) */
        return div_q17(num, total);
    return num / total;
}

void fba_arith_enc_symbol(fba_arith_enc_t *ae, fba_bitw_t *w, const fba_model_t *m, uint16_t s)
{
    /* low and high always fit 16 bits (0 .. FBA_TOP); 16-bit locals halve the work on AVR */
    uint16_t low = (uint16_t)ae->low, high = (uint16_t)ae->high;
    uint32_t length = (uint32_t)high - low + 1u;
    uint16_t total, c_hi, c_lo;
    if (m->cumul == NULL && s < m->n) { /* uniform (every intra table): cumul[k] = n - k */
        total = m->n;
        c_hi = (uint16_t)(m->n - s);
        c_lo = (uint16_t)(c_hi - 1u);
    } else {
        total = fba_model_total(m);
        c_hi = fba_model_cumul(m, s);
        c_lo = fba_model_cumul(m, (uint16_t)(s + 1u));
    }
    /* Both lines use the old low. (length * c_hi) / total >= 1 because c_hi >= 1 and
     * length > total, so the "- 1" never wraps; neither result exceeds the old high. */
    high = (uint16_t)(low + scale(length, c_hi, total) - 1u);
    low = (uint16_t)(low + scale(length, c_lo, total));
    /* The renormalisation of 6.2 in two runs, the same steps in the same order:
     * 1. while the top bits of low and high agree (high < Q2: a 0; low >= Q2: a 1), that bit
     *    goes out and both shift (low in 0s, high in 1s); after 16 steps they differ for sure.
     *    The bits are written in one call, the first one followed by the pending opposites.
     * 2. then low < Q2 <= high, and each underflow step (Q1 <= low, high < Q3) keeps it so:
     *    low - Q1 < Q1 doubles to below Q2, high - Q1 >= Q1 to above it; so no bit can follow. */
    {
        uint16_t out = low;
        unsigned n = 0;
        while (((low ^ high) & 0x8000u) == 0u) {
            low = (uint16_t)(low << 1);
            high = (uint16_t)((unsigned)(high << 1) | 1u);
            n++;
        }
        if (n > 0u) {
            fba_bitw_coded_bits(w, out, n, ae->pending);
            ae->pending = 0;
        }
    }
    while (low >= (uint16_t)FBA_Q1 && high < (uint16_t)FBA_Q3) {
        ae->pending++;
        low = (uint16_t)((unsigned)(low - (uint16_t)FBA_Q1) << 1);
        high = (uint16_t)(((unsigned)(high - (uint16_t)FBA_Q1) << 1) | 1u);
    }
    ae->low = low;
    ae->high = high;
}

void fba_arith_enc_flush(fba_arith_enc_t *ae, fba_bitw_t *w, uint8_t tag)
{
    ae->pending++;
    emit(ae, w, ae->low < FBA_Q1 ? 0u : 1u);
    ae->low = 0;
    ae->high = FBA_TOP;
    fba_bitw_segment_end(w, tag);
}
