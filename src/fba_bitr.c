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

/* Masks and multipliers by bit position, from flash: avr-gcc shifts by a variable count one bit
 * at a time (a loop), a table read is one instruction and a multiply by 2^k two. */
static const uint8_t bit_msb[8] PEPFAP_FLASH = {0x80, 0x40, 0x20, 0x10, 0x08, 0x04, 0x02, 0x01};
static const uint8_t pow2[8] PEPFAP_FLASH = {1, 2, 4, 8, 16, 32, 64, 128};

static unsigned bit_at(const fba_bitr_t *r, uint32_t pos)
{
    return (r->data[pos >> 3] & PEPFAP_RD_U8(&bit_msb[(uint8_t)pos & 7u])) != 0u;
}

unsigned fba_bitr_bit(fba_bitr_t *r)
{
    uint32_t pos = r->pos;
    r->pos = pos + 1u;
    if (pos < r->end)
        return bit_at(r, pos);
    r->short_read = 1;
    return 0;
}

/* n (1..16) bits at pos, all there, byte-wise: the (up to) three bytes they span, moved left
 * by pos & 7 with multiplies (the third byte's part is its top bits: (b * 2^off) >> 8), then the
 * top n bits of the 16-bit window. Only the bytes the field touches are read. */
static uint16_t bits16_at(const uint8_t *data, uint32_t pos, uint8_t n)
{
    const uint8_t *p = data + (pos >> 3);
    uint8_t off = (uint8_t)((uint8_t)pos & 7u), span = (uint8_t)(off + n), m = PEPFAP_RD_U8(&pow2[off]);
    unsigned w = (unsigned)p[0] << 8; /* unsigned: the product wraps mod 2^16 on AVR (16-bit int) */
    if (span > 8u)
        w |= p[1];
    w = (uint16_t)(w * m);
    if (span > 16u)
        w |= ((unsigned)p[2] * m) >> 8;
    if (n < 8u) /* the top byte's top n bits: (t * 2^n) >> 8 */
        return (uint16_t)(((unsigned)(uint8_t)(w >> 8) * PEPFAP_RD_U8(&pow2[n])) >> 8);
    if (n == 8u)
        return (uint16_t)(w >> 8);
    return (uint16_t)((uint16_t)w >> (16u - n)); /* a shift by at most 7 */
}

uint32_t fba_bitr_bits(fba_bitr_t *r, unsigned n)
{
    uint32_t v = 0;
    unsigned i;
    if (n == 0u)
        return 0;
    if (r->pos <= r->end && r->end - r->pos >= n) {
        uint32_t pos = r->pos;
        r->pos = pos + n;
        if (n <= 16u) /* the usual widths */
            return bits16_at(r->data, pos, (uint8_t)n);
        for (i = 0; i < n; i++)
            v = (v << 1) | (uint32_t)bit_at(r, pos + i);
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
