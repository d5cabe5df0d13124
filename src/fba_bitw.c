/* SPDX-License-Identifier: Zlib */
/* Bit writer of the FBA encoder: raw fields, coded bits through the zero-run stuffing filter
 * (spec 6.4), next_start_code stuffing (5.2), the CRC of the integrity field, and an exact model
 * of the decoder's 14-bit look-ahead after each segment (spec 14.6, SPEC.md section 7). */
#include "fba_internal.h"

void fba_bitw_init(fba_bitw_t *w, uint8_t *out, size_t cap, uint8_t acc, uint8_t nacc,
                   uint8_t watch)
{
    w->out = out;
    w->cap = out ? cap : 0u;
    w->len = 0;
    w->crc = FBA_CRC_INIT;
    w->crc_on = 0;
    w->acc = (uint8_t)(nacc ? acc : 0u);
    w->nacc = (uint8_t)(nacc & 7u);
    w->next_bit = (uint8_t)(0x80u >> w->nacc);
    w->nacc0 = w->nacc;
    w->overflow = 0;
    w->zero_run = 0;
    w->watch = watch;
    w->hazard = 0;
    w->tag = FBA_TAG_PREVIOUS;
    w->hazard_tag = 0;
    w->zbytes = 0;
    w->emul = 0;
}

/* The false-stuffing look-ahead sees bit `bit` (only while a window is open). */
static void watch_bit(fba_bitw_t *w, unsigned bit)
{
    if (bit) {
        w->watch = 0; /* a '1' resets the decoder's zero count: the window is safe */
    } else if (--w->watch == 0u && !w->hazard) {
        /* 22 - z zeros seen: the decoder's next look-ahead read is a stuffing check */
        w->hazard = 1;
        w->hazard_tag = w->tag;
    }
}

/* acc is a complete byte: out it goes. */
static void byte_out(fba_bitw_t *w)
{
    if (w->out) {
        if (w->len < w->cap)
            w->out[w->len] = w->acc;
        else
            w->overflow = 1;
    }
    if (w->crc_on)
        w->crc = fba_crc16_byte(w->crc, w->acc);
    /* start-code emulation (SPEC.md 7.1): 01 after two zero bytes */
    if (w->acc == 0u) {
        if (w->zbytes < 2u)
            w->zbytes++;
    } else {
        if (w->acc == 1u && w->zbytes == 2u)
            w->emul = 1;
        w->zbytes = 0;
    }
    w->len++;
    w->acc = 0;
    w->nacc = 0;
    w->next_bit = 0x80u;
}

/* Inlined into every loop below (AVR: a call per bit costs more than the bit). */
#if defined(__GNUC__)
#define FBA_HOT_INLINE static inline __attribute__((always_inline))
#else
#define FBA_HOT_INLINE static inline
#endif

/* Every bit on the wire goes through here: raw, coded and stuffing bits alike, because the
 * decoder's look-ahead reads them all raw. `bit` is 0 or 1. Kept small for AVR: the byte
 * and the look-ahead window are handled out of line. */
FBA_HOT_INLINE void put(fba_bitw_t *w, unsigned bit)
{
    if (w->watch)
        watch_bit(w, bit);
    if (bit)
        w->acc = (uint8_t)(w->acc | w->next_bit);
    w->next_bit = (uint8_t)(w->next_bit >> 1);
    if (++w->nacc == 8u)
        byte_out(w);
}

void fba_bitw_raw(fba_bitw_t *w, unsigned bit)
{
    put(w, bit & 1u);
}

void fba_bitw_raw_bits(fba_bitw_t *w, uint32_t value, unsigned n)
{
    if (n == 0u)
        return;
    value <<= 32u - n; /* MSB first from bit 31: no variable shift per bit (AVR) */
    while (n > 0u) {
        if (n >= 8u && w->nacc == 0u && w->watch == 0u) {
            /* a whole aligned byte with no window open: the same as 8 put()s */
            w->acc = (uint8_t)(value >> 24);
            value <<= 8;
            n -= 8u;
            byte_out(w);
            continue;
        }
        put(w, (unsigned)(value >> 31));
        value <<= 1;
        n--;
    }
}

/* put() on local copies of the partial byte (registers on AVR) for the coded-bit loop:
 * watch_bit() touches none of them, and byte_out() gets acc written back first. */
FBA_HOT_INLINE void put_local(fba_bitw_t *w, uint8_t *acc, uint8_t *next, uint8_t *nacc,
                              unsigned bit)
{
    if (w->watch)
        watch_bit(w, bit);
    if (bit)
        *acc = (uint8_t)(*acc | *next);
    *next = (uint8_t)(*next >> 1);
    if (++*nacc == 8u) {
        w->acc = *acc;
        byte_out(w); /* acc 0, nacc 0, next_bit 0x80 */
        *acc = 0;
        *next = 0x80u;
        *nacc = 0;
    }
}

void fba_bitw_coded(fba_bitw_t *w, unsigned bit)
{
    fba_bitw_coded_follow(w, bit, 0u); /* one inlined copy of the filter, not two (flash) */
}

void fba_bitw_coded_follow(fba_bitw_t *w, unsigned bit, uint32_t follow)
{
    fba_bitw_coded_bits(w, (bit & 1u) ? 0x8000u : 0u, 1u, follow);
}

void fba_bitw_coded_bits(fba_bitw_t *w, uint16_t bits, unsigned n, uint32_t follow)
{
    unsigned first = (unsigned)(bits >> 15), b = first;
    uint8_t acc = w->acc, next = w->next_bit, nacc = w->nacc, run = w->zero_run;
    for (;;) { /* one bit through the zero-run filter (6.4); the only inlined copy (flash) */
        if (run == FBA_STUFF_RUN) {
            put_local(w, &acc, &next, &nacc, 1u);
            run = 0;
        }
        put_local(w, &acc, &next, &nacc, b);
        run = (uint8_t)(b ? 0u : run + 1u);
        if (follow > 0u) {
            follow--;
            b = first ^ 1u;
            continue;
        }
        if (--n == 0u)
            break;
        bits = (uint16_t)(bits << 1);
        b = (unsigned)(bits >> 15);
    }
    w->acc = acc;
    w->next_bit = next;
    w->nacc = nacc;
    w->zero_run = run;
}

void fba_bitw_segment_start(fba_bitw_t *w)
{
    w->zero_run = 0;
}

void fba_bitw_segment_end(fba_bitw_t *w, uint8_t tag)
{
    unsigned z = w->zero_run;
    /* Every segment holds a '1' (a flush writes "0 1..." or "1 0..."), so an earlier window has
     * been closed by now and this one simply replaces it. */
    w->tag = tag;
    if (z >= FBA_STUFF_RUN) {
        /* the decoder's very next look-ahead read is a stuffing check, whatever follows */
        w->watch = 0;
        if (!w->hazard) {
            w->hazard = 1;
            w->hazard_tag = tag;
        }
    } else if (z >= FBA_HAZARD_MIN_ZEROS) {
        w->watch = (uint8_t)(FBA_STUFF_RUN - z);
    } else {
        w->watch = 0;
    }
    w->zero_run = 0;
}

int fba_bitw_would_trip(const fba_bitw_t *w, uint32_t bits, unsigned nbits)
{
    unsigned i;
    if (w->hazard)
        return 1;
    if (w->watch == 0u)
        return 0;
    for (i = 0; i < nbits && i < w->watch; i++)
        if ((bits >> (nbits - 1u - i)) & 1u)
            return 0;
    return 1; /* watch zeros in a row, or too few bits known to tell: assume the worst */
}

void fba_bitw_next_start_code(fba_bitw_t *w)
{
    fba_bitw_raw(w, 0u);
    while (w->nacc != 0u)
        fba_bitw_raw(w, 1u);
}

void fba_bitw_crc_start(fba_bitw_t *w)
{
    w->crc = FBA_CRC_INIT;
    w->crc_on = 1;
}
