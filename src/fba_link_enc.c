/* SPDX-License-Identifier: Zlib */
/* The firmware link encoder (include/pepfap_fba_link.h): intra-only frames of pep_to_fap()'s FAPs,
 * the same bytes as the general encoder (fba_enc.c) in the INTRA_ONLY profile.
 *
 * The numbers come from a generated profile (src/pepfap_tables.c, tables/gen_tables.c
 * write_link_c()): each FAP's symbol count, range minimum, step (a power of two: the quantiser is
 * a shift) and the arithmetic coder's reciprocal, instead of being derived per frame.
 *
 * The bits are written by a writer of its own (lw_*), not by fba_bitw.c, and the symbols are
 * coded by a loop of its own, not by fba_arith_enc_uniform(): the general ones handle any
 * segment, any look-ahead window open at any bit and any follow count, which costs a firmware
 * about 2 KB of flash and most of the cycles of a frame (issue 11). Here:
 *  - the only segment is the low-level one, and no false-stuffing look-ahead window (SPEC.md 7)
 *    is open while a frame is written: the one the last frame left is closed by the frame's
 *    first bits (the stuffing and start code, which the plan leaves out when they would trip
 *    it, see stuffing_trips(); or the '1' of is_intra); the window after the segment is
 *    computed from its final zero run once (seg_window());
 *  - the arithmetic is the spec's (6.2, 6.3) with fba_div_preinv()'s exact quotients, as in
 *    fba_arith_enc_uniform(), and the zero-run stuffing of 6.4 on every coded bit;
 *  - the segment's coded bits go out one at a time, the renormalisation and the writer in one
 *    step per symbol (link_settle(), src/fba_link_internal.h: on AVR one inline-asm block with
 *    the coder and the writer in registers), raw bits in pieces of up to 16 (lw_bits(): the header fields and a repacked
 *    segment; products by powers of two, no shift loops);
 *    every complete byte goes through the start-code emulation check (SPEC.md 7.1), and the
 *    integrity field's CRC (SPEC.md 6) is taken once over the stored bytes (link_crc16()).
 * The plan of a frame follows fba_enc.c make_plan() / run_plan() for an intra frame with
 * low-level FAPs only: the start code left out when the stuffing would trip the last frame's
 * window; after a start-code emulation the alternative group masks, then nudges of the first
 * FAP; after false stuffing at the segment's end nudges of the last FAP, and with each of those
 * the alternative group masks again where an emulation stays. For an alternative mask
 * the frame is coded again, the pass that found the emulation cut short (run_plan()), or
 * (PEPFAP_FBA_LINK_REPACK 1) repacked as fba_enc.c does: the same bits either way (SPEC.md 7.1).
 * tests/test_fba_link.c compares the bytes with fba_enc.c's; bench/avr/link_cycles.c does on
 * the ATmega328P. */
#include <limits.h> /* UINT_MAX */

#include "fba_link_internal.h" /* link_settle(), fba_internal.h */
#include "pepfap_tables.h"
#include "pepfap_fba_link.h"

/* The coder's division: fba_div_preinv() (fba_arith_enc.c), or with PEPFAP_FBA_LINK_INLINE_DIV 1
 * where fba_internal.h has its inline form (helper "inter" added fba_div_preinv_inline() and
 * fba_mul16(), AVR inline MULs, in session 5: marked by FBA_ALWAYS_INLINE): the same quotients,
 * no call per symbol (AVR: about 5,000 cycles a frame less, 60-130 bytes of flash more). */
#ifndef PEPFAP_FBA_LINK_INLINE_DIV
#define PEPFAP_FBA_LINK_INLINE_DIV 1
#endif
#if defined(FBA_ALWAYS_INLINE) && PEPFAP_FBA_LINK_INLINE_DIV
#define LINK_DIV(u, d, v) fba_div_preinv_inline((u), (d), (v))
#define LINK_MUL16(a, b) fba_mul16((a), (b))
#else
#define LINK_DIV(u, d, v) fba_div_preinv((u), (d), (v))
#define LINK_MUL16(a, b) ((uint32_t)(a) * (b))
#endif

/* PEPFAP_FBA_LINK_REPACK (include/pepfap_fba_link.h): 1 repacks a frame after a start-code
 * emulation instead of coding it again; 0 (default) codes it again, but the pass that found the
 * emulation stops at it (link_pass(), run_plan()): it lies within the segment's first bytes. */
#ifndef PEPFAP_FBA_LINK_REPACK
#define PEPFAP_FBA_LINK_REPACK 0
#endif

/* link->state bits */
#define LS_STARTED 0x01u     /* object start code written */
#define LS_HAVE_TABLES 0x02u /* a frame with the range tables has been written */
#define LS_ENDED 0x04u
#define LS_INIT 0x08u        /* initialised (zeroed memory is not) */

#define MAX_ATTEMPTS 24u /* as fba_enc.c */
#define NFAPS PEPFAP_TAB_LINK_FAPS

typedef struct {
    uint8_t start_code;
    uint8_t alt_group;   /* group (1..10) whose type 0 / 3 mask goes as type 1, 0: none */
    uint8_t nudging;     /* nudges tried (next_nudge()); 0: none applies */
    uint8_t nudge_first; /* 1: to the first masked FAP, 0: to the last */
    int8_t nudge;
    uint8_t probe;       /* 1: the segment stops at a start-code emulation (run_plan()) */
    uint8_t spent;       /* passes left early that fba_enc.c did not make (run_plan()) */
} link_plan_t;

/* 2^k, k = 0..15: a variable shift is a loop on AVR */
static const uint16_t pow2_tab[16] PEPFAP_FLASH = {
    0x0001, 0x0002, 0x0004, 0x0008, 0x0010, 0x0020, 0x0040, 0x0080,
    0x0100, 0x0200, 0x0400, 0x0800, 0x1000, 0x2000, 0x4000, 0x8000};

/* 2^k, k = 0..7 */
static const uint8_t bit8_tab[8] PEPFAP_FLASH = {0x01, 0x02, 0x04, 0x08, 0x10, 0x20, 0x40, 0x80};

static unsigned masked(const uint8_t *mask, unsigned i)
{
    return (mask[i >> 3] & PEPFAP_RD_U8(&bit8_tab[i & 7u])) != 0u;
}

static unsigned fap_quant(const pepfap_fba_link_t *lk)
{
    return PEPFAP_RD_U8(&lk->cfg.profile->fap_quant);
}

/* Do the range tables go into this frame (fba_enc.c tables_due())? Also, with fitted ranges,
 * when the frame masks a FAP the last tables did not cover (SPEC.md 4.1): a decoder that joined
 * at that table frame would read it with its default range, not the fitted one it is coded with. */
PEPFAP_NOINLINE static int tables_due(const pepfap_fba_link_t *lk, const uint8_t *mask)
{
    if (lk->cfg.table_period == 0u || !(lk->state & LS_HAVE_TABLES) ||
        (unsigned)lk->since_tables + 1u >= lk->cfg.table_period)
        return 1;
    if (!fba_mask_within(mask, lk->tables_mask))
        return PEPFAP_RD_U8(&lk->cfg.profile->fitted);
    return 0;
}

/* ---- the bit writer ------------------------------------------------------------------------ */
typedef struct {
    uint8_t *out;
    size_t cap, len;  /* cap 0 without out: counting only */
    size_t crc_from;  /* with the integrity field: its CRC-16 covers out[crc_from .. ] (link_finish()) */
    uint8_t zbytes, emul, overflow;
    uint8_t acc, nacc; /* the partial byte: its nacc low bits, the first one highest */
    uint8_t run;       /* coded zeros in a row in the segment (spec 6.4) */
} lw_t;

static void lw_init(lw_t *w, uint8_t *out, size_t cap, uint8_t acc, uint8_t nacc)
{
    w->out = out;
    w->cap = out ? cap : 0u;
    w->len = w->crc_from = 0;
    w->zbytes = w->emul = w->overflow = 0;
    w->acc = acc;
    w->nacc = (uint8_t)(nacc & 7u);
    w->run = 0;
}

/* A complete byte: stored (never at or past out + cap: overflow instead), counted, and checked
 * for a byte-aligned 00 00 01 (start-code emulation, SPEC.md 7.1). The CRC is taken over the
 * stored bytes once, at the end (link_finish()). */
FBA_ALWAYS_INLINE void lw_byte(lw_t *w, uint8_t b)
{
    if (w->len < w->cap)
        w->out[w->len] = b;
    else if (w->out)
        w->overflow = 1;
    w->len++;
    if (b == 0u) { /* (no wrap: a frame is under 256 bytes, and lw_init() sets 0) */
        w->zbytes++;
        return;
    }
    if (b == 1u && w->zbytes >= 2u)
        w->emul = 1;
    w->zbytes = 0;
}

/* Raw bits: the m (0..16) high bits of v after the partial byte in one piece (the bits below
 * them are ignored; the segment's coded bits go through link_settle()): lined up with the partial
 * byte by two 8 x 8 bit products by 2^(8 - nacc) (a variable shift is a loop on AVR), whole bytes
 * out, the rest back as the partial byte (the high byte of a product by 2^rest).
 * Every product is a byte times 2^k, k <= 7 (nacc 1..7, total < 8): at most 255 x 128 = 32,640.
 * Each has an unsigned operand: uint8_t x uint8_t would be a signed int product (16 bits on AVR),
 * which stays under INT_MAX only because of that bound; unsigned, it cannot overflow whatever
 * the operands (and 32,640 < 2^16 does not even wrap). The same instructions as with int on AVR
 * and Cortex-M0+ (checked: identical objects), so the same bytes and cycles. */
static void lw_bits(lw_t *w, uint16_t v, uint8_t m)
{
    uint8_t b0 = (uint8_t)(v >> 8), b1 = (uint8_t)v, b2 = 0, total = (uint8_t)(w->nacc + m);
    if (w->nacc != 0u) {
        uint8_t f = (uint8_t)PEPFAP_RD_U16(&pow2_tab[8u - w->nacc]);
        uint16_t ph = (uint16_t)((unsigned)b0 * f), pl = (uint16_t)((unsigned)b1 * f);
        b0 = (uint8_t)((uint8_t)((unsigned)w->acc * f) | (uint8_t)(ph >> 8));
        b1 = (uint8_t)((uint8_t)ph | (uint8_t)(pl >> 8));
        b2 = (uint8_t)pl;
    }
    for (; total >= 8u; total = (uint8_t)(total - 8u)) {
        lw_byte(w, b0);
        b0 = b1;
        b1 = b2;
    }
    w->acc = (uint8_t)((uint16_t)((unsigned)b0 * PEPFAP_RD_U16(&pow2_tab[total])) >> 8);
    w->nacc = total;
}

/* A raw field: the m (0..16) low bits of value, MSB first. (The product unsigned as in
 * lw_bits(): with 32-bit int, uint16_t x uint16_t is an int product, up to 65,535 x 2^15, 32,767
 * under INT_MAX; unsigned it wraps to the same 16 bits.) */
static void lw_raw(lw_t *w, uint16_t value, uint8_t m)
{
    if (m != 0u)
        lw_bits(w, (uint16_t)((unsigned)value * PEPFAP_RD_U16(&pow2_tab[16u - m])), m);
}

static void lw_raw32(lw_t *w, uint32_t value)
{
    lw_raw(w, (uint16_t)(value >> 16), 16);
    lw_raw(w, (uint16_t)value, 16);
}

/* next_start_code (spec 5.2): '0', then '1's to the byte boundary (0x7F when aligned) */
static void lw_next_start_code(lw_t *w)
{
    uint8_t m = (uint8_t)(8u - w->nacc);
    lw_raw(w, (uint16_t)(PEPFAP_RD_U16(&pow2_tab[m - 1u]) - 1u), m);
}

/* The false-stuffing look-ahead window a segment leaves (fba_bitw.c fba_bitw_segment_end(), SPEC.md
 * 7): its final run z of coded zeros, z >= 22: a hazard now (returns 0xFF); 9 <= z < 22: the
 * next 22 - z bits must hold a '1'; else none (0). */
static uint8_t seg_window(uint8_t z)
{
    if (z >= FBA_STUFF_RUN)
        return 0xFFu;
    return (uint8_t)(z >= FBA_HAZARD_MIN_ZEROS ? FBA_STUFF_RUN - z : 0u);
}

/* Would next_start_code and the start code after it trip the window `watch` (fba_enc.c
 * stuffing_trips() with fba_bitw_would_trip())? The first '1' of those bits: one stuffing bit
 * '0' and the start code's 23 zeros put it at bit 24, beyond every window (watch <= 13);
 * longer stuffing '01...' at bit 1, beyond a window of 1 bit only. */
static int stuffing_trips(uint8_t watch, uint8_t nacc)
{
    return watch != 0u && (nacc == 7u || watch == 1u);
}

/* ---- the preamble -------------------------------------------------------------------------- */
/* The group masks (spec 4): fap_mask_type 3 bits, then the mask of a type-1 group; alt_group's
 * type 0 / 3 as type 1 with all 0s / all 1s (SPEC.md 7.1; the plan picks only such a group).
 * The mask is walked with a one-bit mask (a variable shift is a loop on AVR). The fields are
 * gathered in acc (its na low bits not written yet: first the header's na bits, last the 6-bit
 * tail) and written one lw_raw() per up to 16 bits, not one a field (lw_bits() is ~120 cycles on
 * AVR). Returns the groups of type 0 or 3 (bit g), the plan's choices for alt_group. The group
 * boundaries (here and in write_table()) come from fba_group_first_tab[] (src/fba_syntax.c, the
 * one copy), read in the loop, not from fba_group_first() (a call per group: ~2.1k AVR cycles a
 * table frame); write_table() reads its entry 11 (68 again). */
PEPFAP_NOINLINE static uint16_t write_masks(lw_t *w, const uint8_t *mask, unsigned alt_group, uint16_t acc, uint8_t na,
                            uint8_t tail)
{
    uint8_t g, i = 0, bit = 1, cur = *mask;
    uint16_t alt_ok = 0;
    for (g = 1; g <= PEPFAP_NUM_FAP_GROUPS; g++) {
        uint8_t end = PEPFAP_RD_U8(&fba_group_first_tab[g]), n = (uint8_t)(end - i), set = 0, type;
        uint16_t bits = 0;
        for (; i < end; i++) { /* the group's bits, first FAP first, and how many are set */
            bits = (uint16_t)(bits << 1);
            if (cur & bit) {
                bits |= 1u;
                set++;
            }
            bit = (uint8_t)(bit << 1);
            if (bit == 0u) {
                bit = 1;
                cur = *++mask; /* (the last FAP is bit 3 of mask[8]: never read past it) */
            }
        }
        type = (uint8_t)(set == 0u ? 0u : set == n ? 3u : 1u);
        if (type != 1u)
            alt_ok = (uint16_t)(alt_ok | PEPFAP_RD_U16(&pow2_tab[g]));
        if (g == alt_group)
            type = 1u;
        if (type != 1u) { /* marker_bit, fap_mask_type (then the mask: one field, no shift loop) */
            bits = (uint16_t)(4u | type);
            n = 3;
        } else if (n <= 13u) {
            bits = (uint16_t)((uint16_t)(5u * PEPFAP_RD_U16(&pow2_tab[n])) | bits);
            n = (uint8_t)(n + 3u);
        } else { /* (16 bits: the acc out first) */
            lw_raw(w, acc, na);
            lw_raw(w, 5u, 3);
            acc = 0;
            na = 0;
        }
        if ((uint8_t)(na + n) > 16u) {
            lw_raw(w, acc, na);
            acc = 0;
            na = 0;
        }
        acc = (uint16_t)((uint16_t)((unsigned)acc * PEPFAP_RD_U16(&pow2_tab[n & 15u])) | bits); /* (n 16: acc 0) */
        na = (uint8_t)(na + n);
    }
    if (na > 10u) {
        lw_raw(w, acc, na);
        acc = 0;
        na = 0;
    }
    lw_raw(w, (uint16_t)((uint16_t)(acc * 64u) | tail), (uint8_t)(na + 6u));
    return alt_ok;
}

/* One intra range table (spec 5.5): a marker before every fourth FAP of a group, masked or not,
 * and the 5-bit code of each masked one (one of the profile's: mask_ok()). A marker and the
 * code after it go in one field. */
static void write_table(lw_t *w, const pepfap_fba_link_t *lk, const uint8_t *mask, int is_max)
{
    const pepfap_link_fap_t *t = lk->cfg.profile->fap;
    const uint8_t *ix = pepfap_tab_link_index;
    uint8_t i, j = 0, g = 1, next = PEPFAP_RD_U8(&fba_group_first_tab[1]), nb = 0, bit = 1u << FBA_FIRST_LL, cur = *mask;
    uint16_t bits = 0; /* nb bits not written yet: one lw_raw() per 11..16 bits, not per field */
    for (i = FBA_FIRST_LL; i < PEPFAP_NUM_FAPS; i++) {
        if (i == next) {
            j = 0;
            next = PEPFAP_RD_U8(&fba_group_first_tab[++g]);
        }
        if ((j++ & 3u) == 0u) {
            bits = (uint16_t)((unsigned)(bits << 1) | 1u);
            nb++;
        }
        if (cur & bit) {
            for (; PEPFAP_RD_U8(ix) != i; ix++) /* the slot of FAP i */
                t++;
            bits = (uint16_t)((unsigned)(bits << 5) | (is_max ? PEPFAP_RD_U8(&t->vmax) : PEPFAP_RD_U8(&t->vmin)));
            nb = (uint8_t)(nb + 5u);
        }
        if (nb > 10u) { /* at most 6 more next time */
            lw_raw(w, bits, nb);
            bits = 0;
            nb = 0;
        }
        bit = (uint8_t)(bit << 1);
        if (bit == 0u) {
            bit = 1;
            cur = *++mask; /* (never past mask[8]) */
        }
    }
    lw_raw(w, bits, nb);
}

/* fba_enc.c write_preamble() + write_intra_header() for an intra frame of this link: the object
 * start code (first frame), the plane start code (p->start_code), the header. Returns
 * write_masks()'s groups. */
static uint16_t write_preamble(const pepfap_fba_link_t *lk, const uint8_t *mask, const link_plan_t *p, lw_t *w)
{
    int tables = tables_due(lk, mask), send = tables && PEPFAP_RD_U8(&lk->cfg.profile->fitted);
    uint16_t alt_ok, acc;
    uint8_t na;
    if (!(lk->state & LS_STARTED))
        lw_raw32(w, FBA_OBJECT_START_CODE);
    w->emul = 0; /* the real one does not count */
    if (p->start_code) {
        uint8_t emul;
        if (lk->cfg.flags & PEPFAP_FBA_INTEGRITY) { /* aligned here (SPEC.md 6) */
            w->crc_from = w->len;
        } else {
            lw_next_start_code(w);
        }
        emul = w->emul;
        lw_raw32(w, FBA_PLANE_START_CODE);
        w->emul = emul; /* the real one does not count */
    }
    /* is_intra 1, fba_object_mask; is_frame_rate 1, rate (8 bits), then seconds 0, offset 0 (5 bits)
     * or is_frame_rate 0; is_time_code 0, skip_frames 0, fap_quant (7 bits); gender 0, coding_type
     * 0, send I max, I min only (the tail) */
    if (lk->cfg.table_period == 0u || tables) {
        lw_raw(w, (uint16_t)(((4u | FBA_PARAMSET_FAP) << 9) | 0x100u | lk->cfg.frame_rate), 12);
        acc = (uint16_t)fap_quant(lk);
        na = 12;
    } else {
        acc = (uint16_t)((((4u | FBA_PARAMSET_FAP) << 1) << 7) | fap_quant(lk));
        na = 11;
    }
    alt_ok = write_masks(w, mask, p->alt_group, acc, na, send ? 0xCu : 0u);
    if (send) {
        write_table(w, lk, mask, 1);
        write_table(w, lk, mask, 0);
    }
    return alt_ok;
}

/* The level of x (fba_quant() with the step 2^k, rounded half away from zero as mag <= half ? 0 :
 * (mag + half) >> k), clamped to min .. max (++*clamped when x lies beyond the range), then the
 * nudge: the symbol, level - min; 0xFFFF when the nudged level leaves the range. With 16-bit int
 * and |x| < 2^15 (every value in range): 16-bit arithmetic, the shift as the high half of a
 * product by 2^(16 - k). */
static uint16_t fap_level(const pepfap_link_fap_t *t, uint16_t nsh, int32_t x, int8_t nudge, uint8_t *clamped)
{
    int16_t min = pepfap_rd_i16(&t->min);
    int16_t max = (int16_t)(min + (int16_t)((nsh & 0x0FFFu) - 1u)), level;
    uint8_t k = PEPFAP_RD_U8(&t->shift), j;
#if UINT_MAX == 0xFFFFu /* (16-bit int: the 8- and 16-bit cores; 32-bit ones take the other path) */
    if ((uint32_t)x + 0x7FFFu <= 0xFFFEu) {
        uint16_t mag = (uint16_t)(x < 0 ? -(int16_t)x : (int16_t)x), lm = mag;
        if (k != 0u)
            lm = mag <= PEPFAP_RD_U16(&pow2_tab[k - 1u])
                     ? 0u
                     : (uint16_t)(LINK_MUL16((uint16_t)(mag + PEPFAP_RD_U16(&pow2_tab[k - 1u])),
                                             PEPFAP_RD_U16(&pow2_tab[16u - k])) >> 16);
        level = (int16_t)(x < 0 ? -(int16_t)lm : (int16_t)lm);
    } else
#endif
    {
        uint32_t mag = x < 0 ? 0u - (uint32_t)x : (uint32_t)x, lm = mag;
        if (k != 0u) {
            uint16_t half = PEPFAP_RD_U16(&pow2_tab[k - 1u]);
            lm = mag <= half ? 0u : mag + half;
            for (j = k; j > 0u; j--) /* k <= 10 single shifts: no library call */
                lm >>= 1;
        }
        if (lm > 0x7FFFu)
            lm = 0x7FFFu; /* far beyond every range: clamped below */
        level = (int16_t)(x < 0 ? -(int16_t)lm : (int16_t)lm);
    }
    if (level >= max) { /* at or above the top: was x above max * step? */
        if (level > max || x > (int32_t)max * (int32_t)PEPFAP_RD_U16(&pow2_tab[k]))
            ++*clamped;
        level = max;
    } else if (level <= min) {
        if (level < min || x < (int32_t)min * (int32_t)PEPFAP_RD_U16(&pow2_tab[k]))
            ++*clamped;
        level = min;
    }
    level = (int16_t)(level + nudge);
    if (level < min || level > max)
        return 0xFFFFu;
    return (uint16_t)(level - min);
}

/* ---- the low-level segment ----------------------------------------------------------------- */
/* floor(length * c / d) (c < d, d normalised, inv as fba_div_preinv()'s) for length 1 .. 2^16,
 * 0 standing for 2^16 (low 0, high 0xFFFF: the first symbol, rare after). On AVR
 * fba_scale_preinv() (fba_internal.h: one inline-asm block of 11 MULs); for 2^16 that of 0xFFFF,
 * q0, and one more if its remainder r0 = 0xFFFF * c - q0 * d (< d: exact mod 2^16) and c reach d
 * (2^16 * c = q0 * d + r0 + c, r0 + c < 2 * d): no second copy of the division. Elsewhere the
 * product and the inline division. */
FBA_ALWAYS_INLINE uint16_t seg_scale(uint16_t length, uint16_t c, uint16_t d, uint16_t inv)
{
#if defined(__AVR__) && !defined(PEPFAP_NO_AVR_ASM)
    uint16_t q = fba_scale_preinv(length == 0u ? 0xFFFFu : length, c, d, inv);
    if (length == 0u && (uint16_t)(0u - c - (uint16_t)(q * d)) >= (uint16_t)(d - c))
        q++;
    return q;
#else
    return LINK_DIV(length == 0u ? (uint32_t)c << 16 : LINK_MUL16(length, c), d, inv);
#endif
}

/* Symbol s of the uniform model of n symbols (nsh = n | shift << 12, inv: fba_uniform_prepare()):
 * the interval update as fba_arith_enc_uniform() does it (d = n << shift, c << shift < d, so the
 * quotients are (length * c) / n exactly); the renormalisation and the bits out follow
 * (link_settle(), src/fba_link_internal.h: on AVR one inline-asm block). */
FBA_ALWAYS_INLINE void seg_update(link_seg_t *sg, uint16_t nsh, uint16_t inv, uint16_t s)
{
    uint16_t pow = PEPFAP_RD_U16(&pow2_tab[nsh >> 12]), n = (uint16_t)(nsh & 0x0FFFu);
    uint16_t d = (uint16_t)(n * pow), c_hi = (uint16_t)((uint16_t)(n - s) * pow);
    uint16_t length = (uint16_t)(sg->high - sg->low + 1u), c = (uint16_t)(c_hi - pow), q_hi = length;
    /* (length * c_lo) / n, 0 for c_lo = 0; (length * c_hi) / n, length for s = 0 ((length * n) /
     * n; 2^16 as 0: the sums are mod 2^16) */
    if (s != 0u)
        q_hi = seg_scale(length, c_hi, d, inv);
    if (c != 0u)
        c = seg_scale(length, c, d, inv);
    sg->high = (uint16_t)(sg->low + q_hi - 1u);
    sg->low = (uint16_t)(sg->low + c);
}

/* The writer's state into a segment's (link_seg_t: bytes from out[len], stored while they fit,
 * at most 255 of them: a frame is under 256 bytes) and back: the same bytes and counts as
 * lw_byte() would give. */
static void seg_begin(link_seg_t *sg, const lw_t *w)
{
    size_t room = w->len < w->cap ? w->cap - w->len : 0u;
    sg->low = 0;
    sg->high = 0xFFFFu;
    sg->pending = 0;
    sg->p = room != 0u ? w->out + w->len : w->out;
    sg->n = 0;
    sg->room = (uint8_t)(room < 255u ? room : 255u);
    sg->acc = w->acc;
    sg->cnt = (uint8_t)(8u - w->nacc);
    sg->run = 0; /* a segment starts its zero run afresh */
    sg->zb = w->zbytes;
    sg->em = w->emul;
}

static void seg_end(const link_seg_t *sg, lw_t *w)
{
    w->len += sg->n;
    if (w->out && w->len > w->cap)
        w->overflow = 1;
    w->acc = sg->acc;
    w->nacc = (uint8_t)(8u - sg->cnt);
    w->run = sg->run;
    w->zbytes = sg->zb;
    w->emul = sg->em;
}

/* The low-level segment: every masked FAP's uniform symbol, the flush (spec 6.3: one more owed
 * bit, then 0 if low < Q1, else 1: as a settled bit of low = that bit << 15, high = low | 0x7FFF,
 * which settles nothing after it), one link_settle() for both (one copy of the asm). The slots
 * in FAP order (pepfap_tab_link_index; the frame's mask is a subset of them, mask_ok()). Returns
 * the clamped count, or -1 when the plan's nudge is not possible, or LINK_LEFT_EARLY (p->probe)
 * once a start-code emulation was written (the segment's live flag sg.em). */
#define LINK_LEFT_EARLY (-2)
static int write_segment(const pepfap_fba_link_t *lk, const pepfap_fap_frame_t *f, const link_plan_t *p, lw_t *w)
{
    const pepfap_link_fap_t *t = lk->cfg.profile->fap;
    uint8_t s, first = NFAPS, last = NFAPS, nudged, clamped = 0;
    link_seg_t sg;
    if (p->nudging) { /* the slot the nudge moves */
        for (s = 0; s < NFAPS; s++)
            if (masked(f->mask, PEPFAP_RD_U8(&pepfap_tab_link_index[s]))) {
                if (first == NFAPS)
                    first = s;
                last = s;
            }
    }
    nudged = p->nudge_first ? first : last; /* (NFAPS: none) */
    seg_begin(&sg, w);
    for (s = 0;; s++, t++) {
        if (s < NFAPS) {
            uint8_t i = PEPFAP_RD_U8(&pepfap_tab_link_index[s]);
            uint16_t sym, nsh;
            if (!(f->mask[i >> 3] & PEPFAP_RD_U8(&bit8_tab[i & 7u])))
                continue;
            nsh = PEPFAP_RD_U16(&t->nsh);
            sym = fap_level(t, nsh, f->value[i], (int8_t)(s == nudged ? p->nudge : 0), &clamped);
            if (sym == 0xFFFFu)
                return -1;
            seg_update(&sg, nsh, PEPFAP_RD_U16(&t->inv), sym);
        } else { /* the flush */
            sg.low = sg.low < (uint16_t)FBA_Q1 ? 0u : 0x8000u;
            sg.high = (uint16_t)(sg.low | 0x7FFFu);
            sg.pending++;
        }
        link_settle(&sg);
        if (sg.em && p->probe) /* this pass is not the last (run_plan()): no need to finish it */
            return LINK_LEFT_EARLY;
        if (s >= NFAPS)
            break;
    }
    seg_end(&sg, w);
    return clamped;
}

/* What a pass gave: the clamped count or -1 (write_segment()); a start-code emulation up to the
 * end of the segment (the integrity field is not checked, as in fba_enc.c encode_pass()); the
 * window after the segment (seg_window()). */
typedef struct {
    int r;
    uint16_t alt_ok;   /* write_masks() */
    uint16_t pre, end; /* where the segment starts and ends: bits from out[0]'s MSB (lw_pos()) */
    uint8_t emul, window;
} pass_t;

/* The writer's position: bits from out[0]'s MSB, the carried partial byte's first (a frame is at
 * most PEPFAP_FBA_LINK_FRAME_BYTES_MAX bytes: 16 bits hold it). */
static uint16_t lw_pos(const lw_t *w)
{
    return (uint16_t)(w->len * 8u + w->nacc);
}

/* The integrity field's CRC-16 (fba_crc16(), CRC-16/CCITT-FALSE, SPEC.md 6) of the stored
 * out[crc_from .. len - 1], a byte at a time without a table: with x = the top byte of crc ^ the
 * data byte and x ^= x >> 4, the eight steps of poly 0x1021 come to crc << 8 ^ x << 12 ^ x << 5 ^ x
 * (the same values as fba_crc16_byte() for every crc and byte, checked exhaustively; about 30 AVR
 * cycles a byte against 60). 0 when counting only or too small (not sent). */
static uint16_t link_crc16(const lw_t *w)
{
    uint16_t crc = FBA_CRC_INIT;
    size_t k;
    if (!w->out || w->len > w->cap)
        return 0;
    for (k = w->crc_from; k < w->len; k++) {
        uint8_t x = (uint8_t)((crc >> 8) ^ w->out[k]);
        x = (uint8_t)(x ^ (x >> 4));
        crc = (uint16_t)((uint16_t)(crc << 8) ^ (uint16_t)((uint16_t)x << 12) ^ (uint16_t)((uint16_t)x << 5) ^ x);
    }
    return crc;
}

/* After the segment: the integrity field ('1' stuffing to the byte boundary, at least one bit,
 * then the CRC-16; the '1' closes the window). */
static void link_finish(const pepfap_fba_link_t *lk, lw_t *w, pass_t *res)
{
    res->end = lw_pos(w);
    res->emul = w->emul;
    if (res->r >= 0 && (lk->cfg.flags & PEPFAP_FBA_INTEGRITY)) {
        uint16_t crc;
        uint8_t m = (uint8_t)(8u - w->nacc);
        lw_raw(w, (uint16_t)(PEPFAP_RD_U16(&pow2_tab[m]) - 1u), m); /* '1's to the boundary (>= 1) */
        crc = link_crc16(w);
        lw_raw(w, crc, 16);
        if (res->window != 0xFFu)
            res->window = 0; /* a '1' closed it */
    }
}

/* The segment of the last pass again, without coding it (fba_enc.c repack_frame(): a start-code
 * emulation would otherwise cost two frames' time, the worst case of bench/avr/link_cycles.c):
 * the segment is the same bit string wherever it lies (the coder and its zero run see only its
 * own bits), so after the new preamble its old bits are moved, and every byte passes the
 * writer's checks again; the window after it is the old one. repack_src() first puts the old
 * bits at the top of out (the new preamble is at most 16 bits longer: the writer stays below
 * what it reads) and returns them, or NULL (nothing done: the frame is coded again) when
 * counting only or with too little room. copy_segment() feeds them from bit off of src[0]. */
#if PEPFAP_FBA_LINK_REPACK
PEPFAP_NOINLINE static const uint8_t *repack_src(lw_t *w, const pass_t *res)
{
    uint8_t *out = w->out, *src, first = (uint8_t)(res->pre >> 3), n;
    if (!out || w->len + 8u > w->cap || res->end == res->pre)
        return NULL;
    n = (uint8_t)((unsigned)((res->end - 1u) >> 3) - (unsigned)first + 1u); /* bytes holding the segment */
    out[w->len] = (uint8_t)(w->acc << (8u - w->nacc)); /* the partial byte, if the segment ends in it */
    src = out + w->cap - n;
    while (n-- > 0u) /* from the top down: src lies above */
        src[n] = out[first + n];
    return src;
}

PEPFAP_NOINLINE static void copy_segment(lw_t *w, const uint8_t *src, uint8_t off, uint16_t left)
{
    uint16_t v = (uint16_t)((unsigned)*src << 8);
    uint8_t take = (uint8_t)(8u - off);
    for (; off > 0u; off--) /* the first byte's bits from bit off */
        v = (uint16_t)(v << 1);
    for (;;) { /* a byte at a time: lw_bits() takes the top take bits */
        if (take > left)
            take = (uint8_t)left;
        lw_bits(w, v, take);
        left = (uint16_t)(left - take);
        if (left == 0u)
            break;
        v = (uint16_t)((unsigned)*++src << 8);
        take = 8;
    }
}
#else
#define repack_src(w, res) NULL /* the frame is coded again */
#define copy_segment(w, src, off, left) ((void)0)
#endif

/* One pass: the whole frame into w; with src (repack_src()) the last pass's segment, moved.
 * p->probe (run_plan()): without nudges a start-code emulation makes the frame try the next
 * alternative group mask, if there is one (a group after p->alt_group in alt_ok): then the
 * segment stops at the emulation (the repack needs the whole segment: not with it). */
static void link_pass(const pepfap_fba_link_t *lk, const pepfap_fap_frame_t *f, link_plan_t *p,
                      lw_t *w, uint8_t *out, size_t cap, pass_t *res, const uint8_t *src)
{
    uint16_t old = res->pre;
    (void)old; /* (without PEPFAP_FBA_LINK_REPACK) */
    lw_init(w, out, cap, lk->acc, lk->nacc);
    res->alt_ok = write_preamble(lk, f->mask, p, w);
    res->pre = lw_pos(w);
    p->probe = (uint8_t)(!PEPFAP_FBA_LINK_REPACK && !p->nudging &&
                         res->alt_ok >= PEPFAP_RD_U16(&pow2_tab[p->alt_group + 1u])); /* a bit above */
    if (src) { /* res->r and res->window stay */
        copy_segment(w, src, (uint8_t)(old & 7u), (uint16_t)(res->end - old));
    } else {
        res->r = write_segment(lk, f, p, w);
        res->window = seg_window(w->run);
    }
    link_finish(lk, w, res);
}

/* The next nudge, in fba_enc.c's order for the low-level segment: +1, -1, +2, -2 levels
 * (stored + 2); 0: none left. p->nudging counts the nudges tried. */
static const uint8_t nudge_tab[4] PEPFAP_FLASH = {3, 1, 4, 0};

static int next_nudge(link_plan_t *p)
{
    if (p->nudging >= 4u)
        return 0;
    p->nudge = (int8_t)((int)PEPFAP_RD_U8(&nudge_tab[p->nudging]) - 2);
    p->nudging++;
    return 1;
}

/* After a start-code emulation: the next group (after g) whose mask has type 0 or 3 (bit g of
 * alt_ok), as fba_enc.c run_plan(); 0 when there is none. */
static unsigned next_alt_group(uint16_t alt_ok, unsigned g)
{
    while (++g <= PEPFAP_NUM_FAP_GROUPS && !(alt_ok & PEPFAP_RD_U16(&pow2_tab[g])))
        ;
    return g <= PEPFAP_NUM_FAP_GROUPS ? g : 0u;
}

/* fba_enc.c run_plan() for an intra frame: passes until one without emulation or false
 * stuffing, in its order and within its MAX_ATTEMPTS passes: where the link went back from
 * passes it left early (below), fba_enc.c made one whole pass for them, so they do not count
 * (p->spent; tried with both caps at 3: 39,129 of a million frames differ without it). A
 * counter of its own in the plan, not a change of `attempt`: that cost every frame ~550 to
 * ~2,000 AVR cycles (register allocation of the inlined pass). Returns the clamped count (>= 0)
 * with w and res final, or PEPFAP_ERR_VALUE. */
static int run_plan(const pepfap_fba_link_t *lk, const pepfap_fap_frame_t *f, link_plan_t *p, lw_t *w,
                    uint8_t *out, size_t cap, pass_t *res)
{
    unsigned attempt;
    const uint8_t *src = NULL;
    uint8_t guess = 0; /* 1 + p->alt_group of the first pass left early, 0: none */
    for (attempt = 0; attempt < MAX_ATTEMPTS + (unsigned)p->spent; attempt++) {
        link_pass(lk, f, p, w, out, cap, res, src);
        src = NULL;
        if (res->r == LINK_LEFT_EARLY) {
            /* a start-code emulation before the segment's end (SPEC.md 7.1: it can only lie in
             * the preamble or where the segment's first zeros meet it): the next group mask
             * (link_pass(): there is one), as fba_enc.c does unless the window after the
             * segment is a hazard. The segment is the same in every such pass, so the next
             * whole pass tells; if it is one, the plan goes back to that first pass's mask. */
            if (!guess)
                guess = (uint8_t)(p->alt_group + 1u);
            p->alt_group = (uint8_t)next_alt_group(res->alt_ok, p->alt_group);
            continue;
        }
        if (guess && res->window == 0xFFu) { /* false stuffing after the segment: below */
            p->alt_group = (uint8_t)(guess - 1u);
            p->spent = (uint8_t)attempt; /* the passes before this one (from 0: no nudge yet) */
        }
        guess = 0;
        if (res->r < 0) { /* the nudge is not possible: the next one */
            if (!next_nudge(p))
                break;
            continue;
        }
        if (res->emul && res->window != 0xFFu) { /* emulation in the frame (SPEC.md 7.1) */
            /* the group masks without a nudge, and again with each nudge of the last FAP against
             * false stuffing (it keeps the segment's first bits, and so the emulation) */
            if (!p->nudge_first) { /* (no nudge yet: nudge_first is 0 too) */
                p->alt_group = (uint8_t)next_alt_group(res->alt_ok, p->alt_group);
                if (p->alt_group != 0u) {
                    src = repack_src(w, res);
                    continue;
                }
                p->nudge_first = (uint8_t)!p->nudging; /* else the next nudge of the last FAP */
            }
            if (!next_nudge(p))
                break;
            continue;
        }
        if (res->window != 0xFFu)
            return res->r;
        p->nudge_first = 0; /* false stuffing after the segment (SPEC.md 7) */
        if (!next_nudge(p))
            break;
    }
    return (int)PEPFAP_ERR_VALUE;
}

/* Every masked FAP one of the link's (pepfap_tab_pep_mask: pep_to_fap()'s FAPs, not FAP 1, 2). */
static int mask_ok(const uint8_t *mask)
{
    unsigned k;
    for (k = 0; k < PEPFAP_MASK_BYTES; k++)
        if (mask[k] & (uint8_t)~PEPFAP_RD_U8(&pepfap_tab_pep_mask[k]))
            return 0;
    return 1;
}

pepfap_err_t pepfap_fba_link_init(pepfap_fba_link_t *link, const pepfap_fba_link_config_t *cfg)
{
    unsigned k;
    if (!link || !cfg || !cfg->profile)
        return PEPFAP_ERR_NULL;
    if (cfg->frame_rate == 0u || (cfg->flags & ~(unsigned)(PEPFAP_FBA_START_CODES | PEPFAP_FBA_INTEGRITY)) ||
        ((cfg->flags & PEPFAP_FBA_INTEGRITY) && !(cfg->flags & PEPFAP_FBA_START_CODES)))
        return PEPFAP_ERR_ARG;
    for (k = 0; k < sizeof *link; k++) /* every counter and flag 0 (no memset: no libc) */
        ((uint8_t *)link)[k] = 0;
    link->cfg = *cfg;
    link->state = LS_INIT;
    return PEPFAP_OK;
}

pepfap_err_t pepfap_fba_link_frame(pepfap_fba_link_t *link, const pepfap_fap_frame_t *frame,
                                   uint8_t *out, size_t cap, size_t *len)
{
    lw_t w;
    pass_t res;
    link_plan_t p = {0, 0, 0, 0, 0, 0, 0};
    int r;
    if (!link || !frame || !len)
        return PEPFAP_ERR_NULL;
    if ((link->state & (LS_INIT | LS_ENDED)) != LS_INIT)
        return PEPFAP_ERR_STATE;
    if (!mask_ok(frame->mask))
        return PEPFAP_ERR_ARG;
    /* SPEC.md 7: no start code where its stuffing would trip the last frame's window */
    p.start_code = (uint8_t)((link->cfg.flags & PEPFAP_FBA_START_CODES) != 0u &&
                             ((link->cfg.flags & PEPFAP_FBA_INTEGRITY) || !stuffing_trips(link->watch, link->nacc)));
    r = run_plan(link, frame, &p, &w, out, out ? cap : 0u, &res);
    if (r < 0)
        return (pepfap_err_t)r;
    *len = w.len;
    if (!out)
        return PEPFAP_OK; /* sizing */
    if (w.overflow)
        return PEPFAP_ERR_BUF_SMALL;
    if (tables_due(link, frame->mask)) {
        unsigned k;
        /* the next frames must mask within these, or send the tables again: a receiver that
         * joins here knows only these FAPs' codes (SPEC.md 4.1) */
        for (k = 0; k < PEPFAP_MASK_BYTES; k++)
            link->tables_mask[k] = frame->mask[k];
        link->since_tables = 0;
        link->state = (uint8_t)(link->state | LS_HAVE_TABLES);
    } else if (link->since_tables < 0xFFu) {
        link->since_tables++;
    }
    link->state = (uint8_t)(link->state | LS_STARTED);
    link->acc = w.acc;
    link->nacc = w.nacc;
    link->watch = res.window;
    link->last_clamped = (uint8_t)(r > 255 ? 255 : r);
    return r > 0 ? PEPFAP_CLAMPED : PEPFAP_OK;
}

pepfap_err_t pepfap_fba_link_end(pepfap_fba_link_t *link, uint8_t *out, size_t cap, size_t *len)
{
    lw_t w;
    int integrity;
    if (!link || !len)
        return PEPFAP_ERR_NULL;
    if ((link->state & (LS_INIT | LS_ENDED)) != LS_INIT)
        return PEPFAP_ERR_STATE;
    integrity = (link->cfg.flags & PEPFAP_FBA_INTEGRITY) != 0u;
    lw_init(&w, out, out ? cap : 0u, link->acc, link->nacc);
    /* fba_enc.c pepfap_fba_enc_end(): if the stuffing would trip the last frame's window, an
     * empty intra frame (no start code, nothing masked, the empty segment "01") goes first. (Its
     * other case, a last frame hidden in the partial byte, needs a frame under 8 bits: never an
     * intra frame.) A window is open only after a frame: the object start code is out. */
    if (!integrity && stuffing_trips(link->watch, link->nacc)) {
        uint8_t none[PEPFAP_MASK_BYTES] = {0}; /* on the stack: AVR would copy a const to RAM */
        const link_plan_t p = {0, 0, 0, 0, 0, 0, 0};
        (void)write_preamble(link, none, &p, &w);
        lw_raw(&w, 1u, 2); /* the flush of an empty segment: 0, then the owed 1 (no stuffing: 2 bits) */
    } else if (!(link->state & LS_STARTED)) {
        lw_raw32(&w, FBA_OBJECT_START_CODE);
    }
    if (!integrity)
        lw_next_start_code(&w);
    lw_raw32(&w, FBA_END_CODE);
    *len = w.len;
    if (!out)
        return PEPFAP_OK;
    if (w.overflow)
        return PEPFAP_ERR_BUF_SMALL;
    link->state = (uint8_t)(link->state | LS_ENDED | LS_STARTED);
    link->acc = link->nacc = link->watch = 0;
    return PEPFAP_OK;
}

pepfap_err_t pepfap_fba_link_enc_config(const pepfap_fba_link_config_t *cfg, pepfap_fba_config_t *out,
                                        pepfap_fba_ranges_t *ranges_out)
{
    const pepfap_link_fap_t *t;
    unsigned i, s;
    if (!cfg || !cfg->profile || !out || !ranges_out)
        return PEPFAP_ERR_NULL;
    t = cfg->profile->fap;
    out->profile = PEPFAP_FBA_INTRA_ONLY;
    out->fap_quant = PEPFAP_RD_U8(&cfg->profile->fap_quant);
    out->frame_rate = cfg->frame_rate;
    out->flags = cfg->flags;
    out->intra_period = 0;
    out->inter_range = 0;
    out->table_period = cfg->table_period;
    out->keep_tables = 0;
    out->ranges = NULL;
    if (!PEPFAP_RD_U8(&cfg->profile->fitted))
        return PEPFAP_OK;
    for (i = 0; i < PEPFAP_NUM_FAPS; i++) { /* pepfap_fba_pep_ranges(): inter codes 1 */
        ranges_out->intra_max[i] = ranges_out->intra_min[i] = 0;
        ranges_out->inter_max[i] = ranges_out->inter_min[i] = (uint8_t)(i < FBA_FIRST_LL ? 0u : 1u);
    }
    for (s = 0; s < NFAPS; s++) {
        i = PEPFAP_RD_U8(&pepfap_tab_link_index[s]);
        ranges_out->intra_max[i] = PEPFAP_RD_U8(&t[s].vmax);
        ranges_out->intra_min[i] = PEPFAP_RD_U8(&t[s].vmin);
    }
    out->ranges = ranges_out;
    return PEPFAP_OK;
}
