/* SPDX-License-Identifier: Zlib */
/* Bit reader of the FBA decoder: raw fields, the stuffing filter of arithmetic-coded bits
 * (spec 6.4) and the 14-bit rewind after each segment (spec 6.6). */
#include "fba_dec_internal.h"

void fba_bitr_init(fba_bitr_t *r, const uint8_t *data, uint32_t nbytes, uint32_t pos)
{
    r->data = data;
    r->end = nbytes * 8u;
    r->pos = pos;
    r->short_read = 0;
    r->zero_run = 0;
}

/* The mask instead of a shift by 7 - (pos & 7): avr-gcc shifts by a variable amount in a loop. */
static unsigned bit_at(const fba_bitr_t *r, uint32_t pos)
{
    return (r->data[pos >> 3] & (uint8_t)(0x80u >> (pos & 7u))) != 0u;
}

unsigned fba_bitr_bit(fba_bitr_t *r)
{
    unsigned b = 0;
    if (r->pos < r->end)
        b = bit_at(r, r->pos);
    else
        r->short_read = 1;
    r->pos++;
    return b;
}

uint32_t fba_bitr_bits(fba_bitr_t *r, unsigned n)
{
    uint32_t v = 0;
    unsigned i;
    if (r->pos <= r->end && r->end - r->pos >= n) {
        /* all there: a byte pointer and a mask instead of a bit position per bit */
        const uint8_t *p = r->data + (r->pos >> 3);
        uint8_t mask = (uint8_t)(0x80u >> (r->pos & 7u));
        r->pos += n;
        if (n <= 16u) { /* the usual widths: a 16-bit accumulator (AVR: half the shifting) */
            uint16_t v16 = 0;
            for (i = 0; i < n; i++) {
                v16 = (uint16_t)((uint16_t)(v16 << 1) | ((*p & mask) != 0u));
                mask = (uint8_t)(mask >> 1);
                if (!mask) {
                    mask = 0x80u;
                    p++;
                }
            }
            return v16;
        }
        for (i = 0; i < n; i++) {
            v = (v << 1) | ((*p & mask) != 0u);
            mask = (uint8_t)(mask >> 1);
            if (!mask) {
                mask = 0x80u;
                p++;
            }
        }
        return v;
    }
    for (i = 0; i < n; i++)
        v = (v << 1) | (uint32_t)fba_bitr_bit(r);
    return v;
}

/* Called once per arithmetic-coded bit: the position is read and written once, the bit taken
 * with bit_at() directly (the checks of fba_bitr_bit() are already done here). */
pepfap_err_t fba_bitr_coded_bit(fba_bitr_t *r, unsigned *bit)
{
    uint32_t pos = r->pos;
    unsigned b;
    if (pos >= r->end) { /* not there (yet): the caller retries or drops the frame */
        r->short_read = 1;
        r->pos = pos + 1u;
        *bit = 0;
        return PEPFAP_OK;
    }
    b = bit_at(r, pos);
    pos++;
    if (r->zero_run == FBA_STUFF_RUN) {
        if (b == 0) {
            r->pos = pos;
            return PEPFAP_ERR_STUFFING;
        }
        if (pos >= r->end) {
            r->short_read = 1;
            r->pos = pos + 1u;
            *bit = 0;
            return PEPFAP_OK;
        }
        b = bit_at(r, pos);
        pos++;
        r->zero_run = (uint8_t)(b == 0 ? 1u : 0u);
    } else {
        r->zero_run = (uint8_t)(b == 0 ? r->zero_run + 1u : 0u);
    }
    r->pos = pos;
    *bit = b;
    return PEPFAP_OK;
}

void fba_bitr_rewind_segment(fba_bitr_t *r)
{
    /* Every segment reads at least 16 bits, so pos >= 14 here; the guard keeps it that way. */
    r->pos = r->pos >= FBA_REWIND_BITS ? r->pos - FBA_REWIND_BITS : 0u;
}

uint32_t fba_bitr_next_aligned(uint32_t pos)
{
    return (pos | 7u) + 1u;
}

uint32_t fba_bitr_peek32_at(const fba_bitr_t *r, uint32_t pos, int *ok)
{
    uint32_t v = 0;
    unsigned i;
    if (pos > r->end || r->end - pos < 32u) {
        *ok = 0;
        return 0;
    }
    *ok = 1;
    if ((pos & 7u) == 0u) { /* byte-aligned: the usual case (start codes) */
        const uint8_t *p = r->data + (pos >> 3);
        return ((uint32_t)p[0] << 24) | ((uint32_t)p[1] << 16) | ((uint32_t)p[2] << 8) | p[3];
    }
    for (i = 0; i < 32u; i++)
        v = (v << 1) | (uint32_t)bit_at(r, pos + i);
    *ok = 1;
    return v;
}
