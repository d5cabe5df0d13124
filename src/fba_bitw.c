/* SPDX-License-Identifier: Zlib */
/* Bit writer of the FBA encoder: raw fields, coded bits through the zero-run stuffing filter
 * (spec 6.4), next_start_code stuffing (5.2), the CRC of the integrity field, and an exact model
 * of the decoder's 14-bit look-ahead after each segment (spec 14.6, SPEC.md section 7). */
#include "fba_internal.h"
#include "pepfap_tables.h"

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

static void raw_piece(fba_bitw_t *w, uint16_t value, uint8_t n);

void fba_bitw_raw_bits(fba_bitw_t *w, uint32_t value, unsigned n)
{
    if (n == 0u)
        return;
    if (n <= 16u && w->watch == 0u) { /* the header's fields, in one piece */
        raw_piece(w, (uint16_t)value, (uint8_t)n);
        return;
    }
    /* else (a look-ahead window open: rare) bit by bit */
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

/* The general form: every bit through the look-ahead window (watch_bit()) as well. Out of
 * line, so that its registers do not cost the fast loop below a prologue of 18 pushes (AVR). */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static void coded_bits_watched(fba_bitw_t *w, uint16_t bits, unsigned n, uint32_t follow)
{
    unsigned first = (unsigned)(bits >> 15), b = first;
    uint8_t acc = w->acc, next = w->next_bit, nacc = w->nacc, run = w->zero_run;
    for (;;) { /* one bit through the zero-run filter (6.4) */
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

/* The k (1..16) high bits of `bits` appended as coded bits in one piece, for a call that cannot
 * stuff (zero_run + k <= 22: the run can reach 22 only before the last bit) with no look-ahead
 * window open: the partial byte and the new bits are lined up in one 24-bit word and whole
 * bytes go out, instead of one bit at a time (about 25 cycles a bit on AVR). No variable shift
 * (a loop on AVR): the line-up is two 8 x 8 bit products by 2^(8 - nacc) (one MUL instruction
 * each), the trailing zeros and the next bit's position come from small tables. */
/* byte_out() of b inlined (the coded path writes a byte every 8 bits: the call and its pushes cost
 * as much as the work). cap is 0 without a buffer (fba_bitw_init()), so len < cap means out. */
FBA_HOT_INLINE void byte_out_fast(fba_bitw_t *w, uint8_t b)
{
    if (w->len < w->cap)
        w->out[w->len] = b;
    else if (w->out)
        w->overflow = 1;
    if (w->crc_on)
        w->crc = fba_crc16_byte(w->crc, b);
    if (b == 0u) { /* start-code emulation (SPEC.md 7.1), as byte_out() */
        if (w->zbytes < 2u)
            w->zbytes++;
    } else {
        if (b == 1u && w->zbytes == 2u)
            w->emul = 1;
        w->zbytes = 0;
    }
    w->len++;
}

static const uint16_t high_mask_tab[17] PEPFAP_FLASH = {
    0x0000, 0x8000, 0xC000, 0xE000, 0xF000, 0xF800, 0xFC00, 0xFE00, 0xFF00,
    0xFF80, 0xFFC0, 0xFFE0, 0xFFF0, 0xFFF8, 0xFFFC, 0xFFFE, 0xFFFF};
/* trailing zeros of a nibble (tz4[0] unused), 2^(8 - nacc) for nacc 1..7, 0x80 >> nacc */
static const uint8_t tz4_tab[16] PEPFAP_FLASH = {4, 0, 1, 0, 2, 0, 1, 0, 3, 0, 1, 0, 2, 0, 1, 0};
static const uint8_t pow2_tab[8] PEPFAP_FLASH = {0, 128, 64, 32, 16, 8, 4, 2};
static const uint8_t next_tab[8] PEPFAP_FLASH = {0x80, 0x40, 0x20, 0x10, 0x08, 0x04, 0x02, 0x01};

/* a * b of two 8-bit values: one MUL on AVR (avr-gcc made a 16 x 16 bit product of these, three
 * MULs and the moves around them), the plain product elsewhere and with PEPFAP_NO_AVR_ASM */
FBA_HOT_INLINE uint16_t mul8(uint8_t a, uint8_t b)
{
#if defined(__AVR__) && !defined(PEPFAP_NO_AVR_ASM)
    uint16_t r; /* r1:r0 = a * b; r1 is the zero register again afterwards */
    __asm__("mul %[a], %[b]\n\t"
            "movw %A[r], r0\n\t"
            "clr __zero_reg__"
            : [r] "=r"(r)
            : [a] "r"(a), [b] "r"(b));
    return r;
#else
    return (uint16_t)((uint16_t)a * b);
#endif
}

/* The k (1..16) high bits of `bits` (the rest 0) appended to the partial byte; whole bytes go out. */
FBA_HOT_INLINE void piece_out(fba_bitw_t *w, uint16_t bits, uint8_t k)
{
    uint8_t nacc = w->nacc, total, b0, b1, b2;
    /* b0 b1 b2: the nacc valid bits of acc, then the piece, then 0s */
    if (nacc == 0u) {
        b0 = (uint8_t)(bits >> 8);
        b1 = (uint8_t)bits;
        b2 = 0;
    } else {
        uint8_t f = PEPFAP_RD_U8(&pow2_tab[nacc]);
        uint16_t ph = mul8((uint8_t)(bits >> 8), f), pl = mul8((uint8_t)bits, f);
        b0 = (uint8_t)(w->acc | (uint8_t)(ph >> 8));
        b1 = (uint8_t)((uint8_t)ph | (uint8_t)(pl >> 8));
        b2 = (uint8_t)pl;
    }
    total = (uint8_t)(nacc + k);
    if (total >= 8u) {
        byte_out_fast(w, b0);
        b0 = b1;
        b1 = b2;
        total = (uint8_t)(total - 8u);
        if (total >= 8u) {
            byte_out_fast(w, b0);
            b0 = b1;
            total = (uint8_t)(total - 8u);
        }
    }
    w->acc = b0;
    w->nacc = total;
    w->next_bit = PEPFAP_RD_U8(&next_tab[total]);
}

FBA_HOT_INLINE void coded_piece_body(fba_bitw_t *w, uint16_t bits, uint8_t k)
{
    bits = (uint16_t)(bits & PEPFAP_RD_U16(&high_mask_tab[k]));
    /* the zero run after the piece: its trailing zeros, or the old run grown by k */
    if (bits == 0u) {
        w->zero_run = (uint8_t)(w->zero_run + k);
    } else {
        uint8_t t = (uint8_t)bits, tz = 0;
        if (t == 0u) {
            t = (uint8_t)(bits >> 8);
            tz = 8;
        }
        if ((t & 0x0Fu) == 0u) {
            t = (uint8_t)(t >> 4);
            tz = (uint8_t)(tz + 4u);
        }
        tz = (uint8_t)(tz + PEPFAP_RD_U8(&tz4_tab[t & 0x0Fu]));
        w->zero_run = (uint8_t)(tz - (16u - k));
    }
    piece_out(w, bits, k);
}

void fba_bitw_coded_piece(fba_bitw_t *w, uint16_t bits, uint8_t k)
{
    coded_piece_body(w, bits, k);
}

/* The INTER profile's inter symbols end here once per symbol with bits: the body inlined
 * there (AVR: the call's pushes and pops); an INTRA_ONLY firmware keeps the call (flash). */
#if defined(PEPFAP_FBA_ENC_INTRA_ONLY) && PEPFAP_FBA_ENC_INTRA_ONLY
#define coded_piece_last fba_bitw_coded_piece
#else
#define coded_piece_last coded_piece_body
#endif

/* Raw bits (no zero-run filter) in one piece: the n (1..16) low bits of value, while no
 * look-ahead window is open (put() would test every bit against it). The line-up to the top of
 * 16 bits is a product by 2^(16 - n) (a variable shift is a loop on AVR). */
static void raw_piece(fba_bitw_t *w, uint16_t value, uint8_t n)
{
    uint16_t bits;
    if (n <= 8u)
        bits = (uint16_t)((uint16_t)(n == 8u ? (uint8_t)value : (uint16_t)((uint8_t)value * PEPFAP_RD_U8(&pow2_tab[n])))
                          << 8);
    else
        bits = n == 16u ? value : (uint16_t)(value * PEPFAP_RD_U8(&pow2_tab[n - 8u]));
    /* coded_piece() without its zero-run update (raw bits do not count): one copy of the byte
     * merge in flash. The run is only read inside a segment, raw fields lie between segments. */
    {
        uint8_t run = w->zero_run;
        fba_bitw_coded_piece(w, bits, n);
        w->zero_run = run;
    }
}

void fba_bitw_coded_bits(fba_bitw_t *w, uint16_t bits, unsigned n, uint32_t follow)
{
    /* The look-ahead window is open only right after a segment; a stuffing '1' can be due
     * within the call only if the zero run can reach 22. Both are rare: the bit-by-bit form.
     * Otherwise the bits go out in pieces: with owed opposites, the first bit and the run of
     * opposites (all equal), then the rest. */
    /* (8-bit sums once follow <= 16: zero_run <= 22, n <= 16) */
    if (w->watch != 0u || follow > 16u || (uint8_t)(w->zero_run + (uint8_t)n + (uint8_t)follow) > FBA_STUFF_RUN) {
        coded_bits_watched(w, bits, n, follow);
        return;
    }
    if (follow > 0u && (uint8_t)((uint8_t)follow + (uint8_t)n) <= 16u) {
        /* all in one piece of follow + n bits: the first bit, its follow opposites, the other
         * n - 1 bits (the adaptive symbols' usual case: one piece_out() instead of two). The
         * line-up moves the rest right one bit per opposite (follow is small: a few steps) */
        uint16_t first = (uint16_t)(bits & 0x8000u), opp = (uint16_t)(first ^ 0x8000u);
        uint16_t v = (uint16_t)(bits << 1);
        uint8_t j;
        for (j = (uint8_t)follow; j > 0u; j--)
            v = (uint16_t)((v >> 1) | opp);
        bits = (uint16_t)((v >> 1) | first);
        n += (unsigned)follow;
    } else if (follow > 0u) {
        /* the first bit and its follow opposites as one piece of follow + 1 bits: 1 0...0 or
         * 0 1...1 (coded_piece() keeps the high k bits) */
        uint16_t first = (uint16_t)(bits & 0x8000u);
        if (follow <= 15u) {
            fba_bitw_coded_piece(w, first ? 0x8000u : 0x7FFFu, (uint8_t)(follow + 1u));
        } else {
            fba_bitw_coded_piece(w, first, 1u);
            fba_bitw_coded_piece(w, first ? 0u : 0xFFFFu, (uint8_t)follow);
        }
        if (--n == 0u)
            return;
        bits = (uint16_t)(bits << 1);
    }
    coded_piece_last(w, bits, (uint8_t)n);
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

void fba_bitw_copy(fba_bitw_t *w, const uint8_t *src, uint16_t pos, uint16_t n)
{
    uint8_t off, f = 0;
    src += pos >> 3;
    off = (uint8_t)(pos & 7u);
    if (off)
        f = PEPFAP_RD_U8(&pow2_tab[8u - off]); /* 2^off */
    /* Whole bytes while no look-ahead window is open (put() would only test it): a byte from
     * src at bit offset off, merged with the partial byte. The shifts are 8 x 8 bit products by
     * powers of two (a variable shift is a loop on AVR). The second source byte is read only
     * when off > 0, and then its bits belong to the n still to copy. */
    while (n >= 8u && w->watch == 0u) {
        uint8_t b = off ? (uint8_t)((uint8_t)(src[0] * f) | (uint8_t)((uint16_t)(src[1] * f) >> 8)) : src[0];
        src++;
        n = (uint16_t)(n - 8u);
        if (w->nacc == 0u) {
            w->acc = b;
            byte_out(w);
        } else { /* b completes acc; its low nacc bits start the next byte */
            uint8_t keep = w->nacc;
            uint16_t p = (uint16_t)(b * PEPFAP_RD_U8(&pow2_tab[keep])); /* b << (8 - nacc) */
            w->acc = (uint8_t)(w->acc | (uint8_t)(p >> 8));
            byte_out(w); /* acc 0, nacc 0, next_bit 0x80 */
            w->acc = (uint8_t)p;
            w->nacc = keep;
            w->next_bit = PEPFAP_RD_U8(&next_tab[keep]);
        }
    }
    for (; n > 0u; n--) { /* the rest bit by bit */
        put(w, (unsigned)(src[0] >> (7u - off)) & 1u);
        if (++off == 8u) {
            off = 0;
            src++;
        }
    }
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
