/* SPDX-License-Identifier: Zlib */
/* The firmware link encoder (include/pepfap_fba_link.h): intra-only frames of pep_to_fap()'s FAPs,
 * the same bytes as the general encoder (fba_enc.c) in the INTRA_ONLY profile.
 *
 * What differs from fba_enc.c is only where the numbers come from: each FAP's symbol count,
 * range minimum, step and the arithmetic coder's reciprocal are read from a generated profile
 * (src/pepfap_tables.c, tables/gen_tables.c write_link_c()) instead of being derived, and the
 * quantiser is a shift (every step is a power of two). The bit writer (fba_bitw.c) and the
 * uniform arithmetic coder (fba_arith_enc.c) are the general encoder's own, so the zero-run
 * stuffing, the CRC, the start-code emulation check and the false-stuffing look-ahead are the
 * same code. The plan of a frame follows fba_enc.c make_plan() / run_plan() step by step for an
 * intra frame with low-level FAPs only (the only segment is the low-level one): the start code
 * left out when the stuffing would trip the previous frame's look-ahead; after a start-code
 * emulation the alternative group masks, then nudges of the first FAP; after a false-stuffing
 * hazard nudges of the last FAP. fba_enc.c repacks a frame for an alternative mask; here the
 * frame is coded again (the same bits, SPEC.md 7.1; rare, and no repack code in flash). */
#include "fba_internal.h"
#include "pepfap_tables.h"
#include "pepfap_fba_link.h"

/* link->state bits */
#define LS_STARTED 0x01u     /* object start code written */
#define LS_HAVE_TABLES 0x02u /* a frame with the range tables has been written */
#define LS_ENDED 0x04u
#define LS_INIT 0x08u        /* initialised (zeroed memory is not) */

#define SEG_LOW_LEVEL 2u /* fba_enc.c's tag of the low-level segment (hazard_tag) */
#define MAX_ATTEMPTS 24u /* as fba_enc.c */
#define NFAPS PEPFAP_TAB_LINK_FAPS

typedef struct {
    uint8_t start_code;
    uint8_t alt_group;   /* group (1..10) whose type 0 / 3 mask goes as type 1, 0: none */
    uint8_t nudging;     /* 1: nudge applies */
    uint8_t nudge_first; /* 1: to the first masked FAP, 0: to the last */
    int8_t nudge;
} link_plan_t;

static const uint8_t bit_tab[8] PEPFAP_FLASH = {1, 2, 4, 8, 16, 32, 64, 128};
/* 2^k, k = 0..15: a variable shift is a loop on AVR */
static const uint16_t pow2_tab[16] PEPFAP_FLASH = {
    0x0001, 0x0002, 0x0004, 0x0008, 0x0010, 0x0020, 0x0040, 0x0080,
    0x0100, 0x0200, 0x0400, 0x0800, 0x1000, 0x2000, 0x4000, 0x8000};


PEPFAP_ALWAYS_INLINE unsigned masked(const uint8_t *mask, unsigned i)
{
    return (mask[i >> 3] & PEPFAP_RD_U8(&bit_tab[i & 7u])) != 0u;
}

static unsigned fap_quant(const pepfap_fba_link_t *lk)
{
    return PEPFAP_RD_U8(&lk->cfg.profile->fap_quant);
}

static int tables_due(const pepfap_fba_link_t *lk)
{
    return lk->cfg.table_period == 0u || !(lk->state & LS_HAVE_TABLES) ||
           (unsigned)lk->since_tables + 1u >= lk->cfg.table_period;
}

/* ---- the preamble ------------------------------------------------------------------------
 * Its fields are gathered into 16-bit pieces for the bit writer (one call each instead of one
 * per field: the call is most of the cost). The bits, and so every check the writer makes on
 * them, are the same. */
typedef struct {
    fba_bitw_t *w;
    uint16_t v; /* the n bits gathered, the last one lowest */
    uint8_t n;
} hdr_t;

static void hdr_bit(hdr_t *h, unsigned b)
{
    h->v = (uint16_t)((unsigned)(h->v << 1) | b);
    if (++h->n == 16u) {
        fba_bitw_raw_bits(h->w, h->v, 16);
        h->v = 0;
        h->n = 0;
    }
}

/* The k (1..16) low bits of value, MSB first. */
static void hdr_field(hdr_t *h, uint16_t value, uint8_t k)
{
    uint16_t m = PEPFAP_RD_U16(&pow2_tab[k - 1u]);
    for (; m != 0u; m = (uint16_t)(m >> 1))
        hdr_bit(h, (value & m) != 0u);
}

static void hdr_flush(hdr_t *h)
{
    if (h->n != 0u)
        fba_bitw_raw_bits(h->w, h->v, h->n);
    h->v = 0;
    h->n = 0;
}

/* The group masks (spec 4): fap_mask_type 3 bits, then the mask of a type-1 group. The mask is
 * walked with a one-bit mask (a variable shift is a loop on AVR). */
static void write_masks(hdr_t *h, const uint8_t *mask, unsigned alt_group)
{
    unsigned g, i = 0;
    uint8_t bit = 1;
    for (g = 1; g <= PEPFAP_NUM_FAP_GROUPS; g++) {
        unsigned end = fba_group_first(g), set = 0, type;
        uint8_t n = (uint8_t)(end - i);
        uint16_t bits = 0;
        for (; i < end; i++) { /* the group's bits, first FAP first, and how many are set */
            unsigned b = (*mask & bit) != 0u;
            bits = (uint16_t)((unsigned)(bits << 1) | b);
            set += b;
            bit = (uint8_t)(bit << 1);
            if (bit == 0u) {
                bit = 1;
                mask++;
            }
        }
        type = set == 0u ? 0u : set == n ? 3u : 1u;
        if (g == alt_group) /* type 1 with all 0s / all 1s (SPEC.md 7.1; the plan picks 0 / 3) */
            type = 1u;
        hdr_field(h, (uint16_t)(4u | type), 3);
        if (type == 1u)
            hdr_field(h, bits, n);
    }
}

/* One intra range table (spec 5.5): a marker before every fourth FAP of a group, masked or not,
 * and the 5-bit code of each masked one; every masked FAP is one of the profile's (slot s: the
 * PEP-driven FAPs before it). */
static void write_table(hdr_t *h, const pepfap_fba_link_t *lk, const uint8_t *mask, int is_max)
{
    const pepfap_link_fap_t *t = lk->cfg.profile->fap;
    const uint8_t *ix = pepfap_tab_link_index;
    unsigned i, j = 0, g = 2;
    for (i = FBA_FIRST_LL; i < PEPFAP_NUM_FAPS; i++) {
        if (i == fba_group_first(g - 1u)) {
            j = 0;
            g++;
        }
        if (j % 4u == 0u)
            hdr_bit(h, 1u);
        if (masked(mask, i)) {
            for (; PEPFAP_RD_U8(ix) != i; ix++) /* the slot of FAP i */
                t++;
            hdr_field(h, is_max ? PEPFAP_RD_U8(&t->vmax) : PEPFAP_RD_U8(&t->vmin), 5);
        }
        j++;
    }
}

/* fba_enc.c write_preamble() + write_intra_header() for an intra frame of this link. */
static void write_preamble(const pepfap_fba_link_t *lk, const uint8_t *mask, const link_plan_t *p,
                           fba_bitw_t *w)
{
    int tables = tables_due(lk), send = tables && PEPFAP_RD_U8(&lk->cfg.profile->fitted);
    hdr_t h = {w, 0, 0};
    if (!(lk->state & LS_STARTED)) {
        fba_bitw_raw_bits(w, FBA_OBJECT_START_CODE, 32);
        w->emul = 0; /* the real one */
    }
    if (p->start_code) {
        uint8_t emul;
        if (lk->cfg.flags & PEPFAP_FBA_INTEGRITY)
            fba_bitw_crc_start(w); /* aligned here (SPEC.md 6) */
        else
            fba_bitw_next_start_code(w);
        emul = w->emul;
        fba_bitw_raw_bits(w, FBA_PLANE_START_CODE, 32);
        w->emul = emul; /* the real one does not count */
    }
    hdr_field(&h, 4u | FBA_PARAMSET_FAP, 3); /* is_intra 1, fba_object_mask */
    if (lk->cfg.table_period == 0u || tables) /* is_frame_rate 1, rate, seconds 0, offset 0 */
        hdr_field(&h, (uint16_t)((1u << 13) | (unsigned)lk->cfg.frame_rate << 5), 14);
    else
        hdr_bit(&h, 0u);
    hdr_field(&h, (uint16_t)fap_quant(lk), 7); /* is_time_code 0, skip_frames 0, fap_quant */
    write_masks(&h, mask, p->alt_group);
    hdr_field(&h, send ? 0xCu : 0u, 6); /* gender 0, coding_type 0; send I max, I min only */
    if (send) {
        write_table(&h, lk, mask, 1);
        write_table(&h, lk, mask, 0);
    }
    hdr_flush(&h);
}

/* The level of value x for FAP slot t, as fba_enc.c code_ll_intra() finds it: x clamped to
 * [min * step, max * step] (*clamped set if it moved), quantised (spec 8.3: round half up on the
 * magnitude, exactly half a step to 0; the step is 2^k, so a shift), the nudge added. Here the
 * level is quantised first and clamped after: the same level, as quant() is monotone and exact
 * on multiples of the step; only a level at or beyond a bound needs the value compared with
 * bound * step for *clamped (the products are computed there only). Returns 0 when the nudge
 * leaves the range. */
static int fap_level(const pepfap_link_fap_t *t, int32_t x, int nudge, uint16_t *sym, uint8_t *clamped)
{
    int16_t min = pepfap_rd_i16(&t->min);
    int16_t max = (int16_t)(min + (int16_t)((PEPFAP_RD_U16(&t->nsh) & 0x0FFFu) - 1u)), level;
    uint8_t k = PEPFAP_RD_U8(&t->shift), j;
    uint32_t mag = x < 0 ? 0u - (uint32_t)x : (uint32_t)x, lm = mag;
    if (k != 0u) {
        uint32_t half = PEPFAP_RD_U16(&pow2_tab[k - 1u]);
        lm = mag <= half ? 0u : mag + half;
        for (j = k; j > 0u; j--) /* k <= 10 single shifts: no library call */
            lm >>= 1;
    }
    if (lm > 0x7FFFu)
        lm = 0x7FFFu; /* far beyond every range: clamped below */
    level = (int16_t)(x < 0 ? -(int16_t)lm : (int16_t)lm);
    if (level >= max) { /* at or above the top: was x above max * step? */
        if (level > max || x > (int32_t)max * (int32_t)PEPFAP_RD_U16(&pow2_tab[k]))
            *clamped = 1;
        level = max;
    } else if (level <= min) {
        if (level < min || x < (int32_t)min * (int32_t)PEPFAP_RD_U16(&pow2_tab[k]))
            *clamped = 1;
        level = min;
    }
    level = (int16_t)(level + nudge);
    if (level < min || level > max)
        return 0;
    *sym = (uint16_t)(level - min);
    return 1;
}

/* ---- the low-level segment ------------------------------------------------------------------
 * The general coder (fba_arith_enc_uniform() and the bit writer's pieces) costs about 1,000 AVR
 * cycles a symbol, most of it in calls, register saves and its general cases (any look-ahead
 * window, any follow count). In this segment no look-ahead window is open (the preamble always
 * closes the last frame's: see link_pass()), so the segment is coded here in one loop with the
 * coder's registers and the partial byte in locals: the interval update of spec 6.2 with
 * fba_div_preinv()'s quotients (as fba_arith_enc_uniform()), the renormalisation of 6.2 bit by
 * bit, and the zero-run stuffing of 6.4 on each coded bit. The bytes are the same: the
 * arithmetic is the spec's, step for step. The flush and the look-ahead window after it are the
 * general coder's (fba_arith_enc_flush()). */

/* A complete byte of the segment: stored (or counted: out NULL), into the CRC of the integrity
 * field, and checked for a byte-aligned 00 00 01 (start-code emulation, SPEC.md 7.1): the
 * checks every byte the bit writer produces gets. */
static void seg_byte(fba_bitw_t *w, uint8_t b)
{
    if (w->len < w->cap)
        w->out[w->len] = b;
    else if (w->out)
        w->overflow = 1;
    w->len++;
    if (w->crc_on)
        w->crc = fba_crc16_byte(w->crc, b);
    if (b == 0u) {
        w->zbytes = (uint8_t)(w->zbytes < 2u ? w->zbytes + 1u : 2u);
        return;
    }
    if (b == 1u && w->zbytes == 2u)
        w->emul = 1;
    w->zbytes = 0;
}

/* The segment's partial byte (the nacc high bits of acc are valid) and its zero run. */
typedef struct {
    fba_bitw_t *w;
    uint8_t acc, nacc, run;
} seg_sink_t;

static const uint8_t next_tab[8] PEPFAP_FLASH = {0x80, 0x40, 0x20, 0x10, 0x08, 0x04, 0x02, 0x01};
/* trailing zeros of a nibble (entry 0 unused) */
static const uint8_t tz4_tab[16] PEPFAP_FLASH = {4, 0, 1, 0, 2, 0, 1, 0, 3, 0, 1, 0, 2, 0, 1, 0};

/* One coded bit (0 / 1), a stuffing '1' first when 22 coded zeros went before it (spec 6.4). */
static void seg_bit(seg_sink_t *k, unsigned b)
{
    unsigned stuff = k->run == FBA_STUFF_RUN, j;
    if (stuff)
        k->run = 0;
    for (j = 0; j <= stuff; j++) { /* the stuffing '1', then b */
        unsigned bit = j < stuff ? 1u : b;
        if (bit)
            k->acc = (uint8_t)(k->acc | PEPFAP_RD_U8(&next_tab[k->nacc]));
        if (++k->nacc == 8u) {
            seg_byte(k->w, k->acc);
            k->acc = 0;
            k->nacc = 0;
        }
    }
    k->run = (uint8_t)(b ? 0u : k->run + 1u);
}

/* The m (1..16) high bits of v (the rest 0) as coded bits, when no stuffing can fall inside
 * them (run + m <= 22: the run reaches 22 at the last bit at most): the partial byte and v lined
 * up in 24 bits, whole bytes out. */
static void seg_piece(seg_sink_t *k, uint16_t v, uint8_t m)
{
    uint8_t b0 = (uint8_t)(v >> 8), b1 = (uint8_t)v, b2 = 0, total = (uint8_t)(k->nacc + m);
    if (k->nacc != 0u) { /* v >> nacc as two 8 x 8 bit products by 2^(8 - nacc) */
        uint8_t f = (uint8_t)PEPFAP_RD_U16(&pow2_tab[8u - k->nacc]);
        uint16_t ph = (uint16_t)(b0 * f), pl = (uint16_t)(b1 * f);
        b0 = (uint8_t)(k->acc | (uint8_t)(ph >> 8));
        b1 = (uint8_t)((uint8_t)ph | (uint8_t)(pl >> 8));
        b2 = (uint8_t)pl;
    }
    if (v == 0u) {
        k->run = (uint8_t)(k->run + m);
    } else { /* the run after the piece: its trailing zeros (below the 16 - m padding bits) */
        uint8_t lo = (uint8_t)v, tz = 0;
        if (lo == 0u) {
            lo = (uint8_t)(v >> 8);
            tz = 8;
        }
        if ((lo & 0x0Fu) == 0u) {
            lo = (uint8_t)(lo >> 4);
            tz = (uint8_t)(tz + 4u);
        }
        tz = (uint8_t)(tz + PEPFAP_RD_U8(&tz4_tab[lo & 0x0Fu]));
        k->run = (uint8_t)(tz - (uint8_t)(16u - m)); /* tz >= 16 - m: v has m bits */
    }
    for (; total >= 8u; total = (uint8_t)(total - 8u)) {
        seg_byte(k->w, b0);
        b0 = b1;
        b1 = b2;
    }
    k->acc = b0;
    k->nacc = total;
}

/* The m (1..16) high bits of v (the rest 0) as coded bits: in one piece when no stuffing bit can
 * fall inside, else one at a time. */
static void seg_bits(seg_sink_t *k, uint16_t v, uint8_t m)
{
    if ((uint8_t)(k->run + m) <= FBA_STUFF_RUN) {
        seg_piece(k, v, m);
        return;
    }
    for (; m > 0u; m--, v = (uint16_t)(v << 1))
        seg_bit(k, v >> 15);
}

/* Leading zeros of x (0 < x < 2^16) */
static uint8_t seg_clz16(uint16_t x)
{
    uint8_t n = 0, hi = (uint8_t)(x >> 8);
    if (hi == 0u) {
        hi = (uint8_t)x;
        n = 8;
    }
    while (!(hi & 0x80u)) { /* at most 7 steps */
        hi = (uint8_t)(hi << 1);
        n++;
    }
    return n;
}

/* The coder's interval (spec 6.2) in 16 bits: low, high 0 .. 0xFFFF, and the opposite bits owed. */
typedef struct {
    uint16_t low, high, pending;
} seg_coder_t;

/* length * c for length 1 .. 2^16 (0 standing for 2^16) and c < 2^16: a 16 x 16 bit product */
static uint32_t seg_mul(uint16_t length, uint16_t c)
{
    return length == 0u ? (uint32_t)c << 16 : (uint32_t)length * c;
}

/* The renormalisation of spec 6.2 after an interval update, in two runs with the same steps in
 * the same order: first the m leading bits low and high share go out at once (each such step
 * emits that bit, the owed opposites after the first one, and doubles both); then low < Q2 <=
 * high, and only underflow steps can follow (each keeps it so). */
static void seg_renorm(seg_coder_t *ac, seg_sink_t *k)
{
    uint16_t x = (uint16_t)(ac->low ^ ac->high);
    uint8_t m = x == 0u ? 16u : seg_clz16(x); /* 16 only if low = high: not seen */
    if (m > 0u) {
        uint16_t pow = m < 16u ? PEPFAP_RD_U16(&pow2_tab[m]) : 0u;
        /* the m bits going out: the top m of low (2^16 - 2^(16 - m) keeps them) */
        uint16_t bits = (uint16_t)(ac->low & (uint16_t)(0u - PEPFAP_RD_U16(&pow2_tab[16u - m])));
        if (ac->pending == 0u) {
            seg_bits(k, bits, m);
        } else { /* the first bit, the owed opposites after it, the other m - 1 bits */
            uint16_t first = (uint16_t)(bits & 0x8000u);
            if (ac->pending < 16u) {
                uint8_t len = (uint8_t)(ac->pending + 1u);
                seg_bits(k, (uint16_t)((first ? 0x8000u : 0x7FFFu) & (uint16_t)(0u - PEPFAP_RD_U16(&pow2_tab[16u - len]))), len);
            } else { /* (not seen: 15 underflow steps in a row) */
                seg_bit(k, first != 0u);
                for (; ac->pending > 0u; ac->pending--)
                    seg_bit(k, first == 0u);
            }
            ac->pending = 0;
            if (m > 1u)
                seg_bits(k, (uint16_t)(bits << 1), (uint8_t)(m - 1u));
        }
        ac->low = (uint16_t)(ac->low * pow);                        /* low << m, 0s in */
        ac->high = (uint16_t)~(uint16_t)((uint16_t)~ac->high * pow); /* high << m, 1s in */
    }
    while (ac->low >= (uint16_t)FBA_Q1 && ac->high < (uint16_t)FBA_Q3) {
        ac->pending++;
        ac->low = (uint16_t)((uint16_t)(ac->low - (uint16_t)FBA_Q1) << 1);
        ac->high = (uint16_t)((uint16_t)((uint16_t)(ac->high - (uint16_t)FBA_Q1) << 1) | 1u);
    }
}

/* Symbol s of the uniform model of t (n symbols; nsh, inv as fba_uniform_prepare() gives them):
 * the interval update as fba_arith_enc_uniform() does it (d = n << shift, c << shift < d, so
 * fba_div_preinv() applies), then the renormalisation. */
static void seg_symbol(seg_coder_t *ac, seg_sink_t *k, uint16_t nsh, uint16_t inv, uint16_t s)
{
    uint16_t pow = PEPFAP_RD_U16(&pow2_tab[nsh >> 12]), n = (uint16_t)(nsh & 0x0FFFu);
    uint16_t d = (uint16_t)(n * pow), c_hi = (uint16_t)((uint16_t)(n - s) * pow);
    uint16_t length = (uint16_t)(ac->high - ac->low + 1u), q_lo = 0, q_hi = length;
    if (c_hi != pow) /* c_lo = c_hi - pow > 0 */
        q_lo = fba_div_preinv(seg_mul(length, (uint16_t)(c_hi - pow)), d, inv);
    if (s != 0u) /* s = 0: (length * n) / n = length (2^16 as 0: the sums are mod 2^16) */
        q_hi = fba_div_preinv(seg_mul(length, c_hi), d, inv);
    ac->high = (uint16_t)(ac->low + q_hi - 1u);
    ac->low = (uint16_t)(ac->low + q_lo);
    seg_renorm(ac, k);
}

/* The low-level segment: every masked FAP's uniform symbol, the flush. Returns the clamped
 * count, or -1 when the plan's nudge is not possible. */
static int write_segment(const pepfap_fba_link_t *lk, const pepfap_fap_frame_t *f, const link_plan_t *p,
                         fba_bitw_t *w)
{
    const pepfap_link_fap_t *t = lk->cfg.profile->fap;
    unsigned s, j, first = NFAPS, last = NFAPS, nudged;
    int clamped = 0;
    seg_coder_t ac = {0, 0xFFFFu, 0};
    seg_sink_t k;
    fba_arith_enc_t ae;
    if (p->nudging) { /* the slot the nudge moves */
        for (s = 0; s < NFAPS; s++)
            if (masked(f->mask, PEPFAP_RD_U8(&pepfap_tab_link_index[s]))) {
                if (first == NFAPS)
                    first = s;
                last = s;
            }
    }
    nudged = p->nudge_first ? first : last;
    k.w = w;
    k.acc = w->acc;
    k.nacc = w->nacc;
    k.run = 0; /* a segment starts its zero run afresh */
    /* the slots in FAP order: the set bits of pepfap_tab_pep_mask, walked byte by byte (the
     * frame's mask is a subset of it, mask_ok()) */
    for (s = 0, j = 0; j < PEPFAP_MASK_BYTES; j++) {
        uint8_t pm = PEPFAP_RD_U8(&pepfap_tab_pep_mask[j]), fm = f->mask[j];
        const int32_t *x = &f->value[8u * j];
        for (; pm != 0u; pm = (uint8_t)(pm >> 1), fm = (uint8_t)(fm >> 1), x++) {
            uint16_t sym;
            uint8_t c = 0;
            if (!(pm & 1u))
                continue;
            if (fm & 1u) {
                if (!fap_level(t, *x, p->nudging && s == nudged ? p->nudge : 0, &sym, &c))
                    return -1;
                clamped += c;
                seg_symbol(&ac, &k, PEPFAP_RD_U16(&t->nsh), PEPFAP_RD_U16(&t->inv), sym);
            }
            s++;
            t++;
        }
    }
    /* back into the writer and the general coder for the flush and its look-ahead window */
    w->acc = k.acc;
    w->nacc = k.nacc;
    w->next_bit = PEPFAP_RD_U8(&next_tab[k.nacc]);
    w->zero_run = k.run;
    ae.low = ac.low;
    ae.high = ac.high;
    ae.pending = ac.pending;
    fba_arith_enc_flush(&ae, w, SEG_LOW_LEVEL);
    return clamped;
}

/* One pass: the whole frame into w. Returns the clamped count, -1 (write_segment()) or -2 (a
 * window still open, not seen); *emul:
 * a start-code emulation up to the end of the segment (the integrity field is not checked, as
 * in fba_enc.c encode_pass()). */
static int link_pass(const pepfap_fba_link_t *lk, const pepfap_fap_frame_t *f, const link_plan_t *p,
                     fba_bitw_t *w, uint8_t *out, size_t cap, uint8_t *emul)
{
    int r;
    fba_bitw_init(w, out, cap, lk->acc, lk->nacc, lk->watch);
    write_preamble(lk, f->mask, p, w);
    /* The look-ahead window the last frame left open is closed by now: its first bits are the
     * stuffing and start code that stuffing_trips() found to hold a '1' inside the window, or
     * the '1' of is_intra. write_segment() relies on it (not seen otherwise: ERR_VALUE). */
    if (w->watch != 0u)
        return -2;
    r = write_segment(lk, f, p, w);
    *emul = w->emul;
    if (r >= 0 && (lk->cfg.flags & PEPFAP_FBA_INTEGRITY)) {
        uint16_t crc;
        do /* '1' stuffing to the byte boundary (at least one bit), the CRC-16 */
            fba_bitw_raw(w, 1u);
        while (w->nacc != 0u);
        crc = w->crc;
        w->crc_on = 0;
        fba_bitw_raw_bits(w, crc, 16);
    }
    return r;
}

/* The next nudge (fba_enc.c next_nudge() for the low-level segment): +1, -1, +2, -2; 0: none
 * left. */
static int next_nudge(link_plan_t *p)
{
    if (!p->nudging) {
        p->nudging = 1;
        p->nudge = 1;
        return 1;
    }
    if (p->nudge == -2)
        return 0;
    p->nudge = (int8_t)(p->nudge > 0 ? -p->nudge : 1 - p->nudge);
    return 1;
}

/* After a start-code emulation: the next group (after p->alt_group) whose mask has type 0 or 3,
 * as fba_enc.c run_plan(); 0 when there is none. */
static unsigned next_alt_group(const uint8_t *mask, unsigned g)
{
    while (++g <= PEPFAP_NUM_FAP_GROUPS && fba_group_mask_type(mask, g) == 1u)
        ;
    return g <= PEPFAP_NUM_FAP_GROUPS ? g : 0u;
}

/* Would next_start_code and the start code after it trip the window the last frame left open
 * (fba_enc.c stuffing_trips())? One stuffing bit: '0' and the start code's 23 zeros and its
 * '1'; else '0' and ones. */
static int stuffing_trips(const fba_bitw_t *probe)
{
    unsigned stuff = fba_bitw_stuffing_len(probe);
    return stuff == 1u ? fba_bitw_would_trip(probe, 0x1u, 25u)
                       : fba_bitw_would_trip(probe, (1u << (stuff - 1u)) - 1u, stuff);
}

/* fba_enc.c run_plan() for an intra frame: passes until one without emulation or hazard.
 * Returns the clamped count (>= 0) with w final, or PEPFAP_ERR_VALUE. */
static int run_plan(const pepfap_fba_link_t *lk, const pepfap_fap_frame_t *f, link_plan_t *p,
                    fba_bitw_t *w, uint8_t *out, size_t cap)
{
    unsigned attempt;
    uint8_t emul;
    for (attempt = 0; attempt < MAX_ATTEMPTS; attempt++) {
        int r = link_pass(lk, f, p, w, out, cap, &emul);
        if (r == -2)
            break;
        if (r < 0) { /* the nudge is not possible: the next one */
            if (!next_nudge(p))
                break;
            continue;
        }
        if (emul && !w->hazard) { /* emulation in the frame (SPEC.md 7.1) */
            if (!p->nudging) {
                p->alt_group = (uint8_t)next_alt_group(f->mask, p->alt_group);
                if (p->alt_group != 0u)
                    continue;
                p->nudge_first = 1;
            }
            if (!next_nudge(p))
                break;
            continue;
        }
        if (!w->hazard)
            return r;
        p->nudge_first = 0; /* false stuffing after the segment (SPEC.md 7) */
        if (w->hazard_tag != SEG_LOW_LEVEL || !next_nudge(p))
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
    if (!link || !cfg || !cfg->profile)
        return PEPFAP_ERR_NULL;
    if (cfg->frame_rate == 0u || (cfg->flags & ~(unsigned)(PEPFAP_FBA_START_CODES | PEPFAP_FBA_INTEGRITY)) ||
        ((cfg->flags & PEPFAP_FBA_INTEGRITY) && !(cfg->flags & PEPFAP_FBA_START_CODES)))
        return PEPFAP_ERR_ARG;
    link->cfg = *cfg;
    link->state = LS_INIT;
    link->since_tables = 0;
    link->acc = link->nacc = link->watch = 0;
    link->last_clamped = 0;
    return PEPFAP_OK;
}

pepfap_err_t pepfap_fba_link_frame(pepfap_fba_link_t *link, const pepfap_fap_frame_t *frame,
                                   uint8_t *out, size_t cap, size_t *len)
{
    fba_bitw_t w;
    link_plan_t p = {0, 0, 0, 0, 0};
    int r;
    if (!link || !frame || !len)
        return PEPFAP_ERR_NULL;
    if ((link->state & (LS_INIT | LS_ENDED)) != LS_INIT)
        return PEPFAP_ERR_STATE;
    if (!mask_ok(frame->mask))
        return PEPFAP_ERR_ARG;
    p.start_code = (link->cfg.flags & PEPFAP_FBA_START_CODES) != 0u;
    if (p.start_code && !(link->cfg.flags & PEPFAP_FBA_INTEGRITY)) {
        fba_bitw_init(&w, NULL, 0, link->acc, link->nacc, link->watch);
        p.start_code = (uint8_t)!stuffing_trips(&w); /* SPEC.md 7 */
    }
    r = run_plan(link, frame, &p, &w, out, out ? cap : 0u);
    if (r < 0)
        return (pepfap_err_t)r;
    *len = w.len;
    if (!out)
        return PEPFAP_OK; /* sizing */
    if (w.overflow)
        return PEPFAP_ERR_BUF_SMALL;
    if (tables_due(link)) {
        link->since_tables = 0;
        link->state = (uint8_t)(link->state | LS_HAVE_TABLES);
    } else if (link->since_tables < 0xFFu) {
        link->since_tables++;
    }
    link->state = (uint8_t)(link->state | LS_STARTED);
    link->acc = w.acc;
    link->nacc = w.nacc;
    link->watch = w.watch;
    link->last_clamped = (uint8_t)(r > 255 ? 255 : r);
    return r > 0 ? PEPFAP_CLAMPED : PEPFAP_OK;
}

pepfap_err_t pepfap_fba_link_end(pepfap_fba_link_t *link, uint8_t *out, size_t cap, size_t *len)
{
    fba_bitw_t w;
    int integrity, empty;
    if (!link || !len)
        return PEPFAP_ERR_NULL;
    if ((link->state & (LS_INIT | LS_ENDED)) != LS_INIT)
        return PEPFAP_ERR_STATE;
    integrity = (link->cfg.flags & PEPFAP_FBA_INTEGRITY) != 0u;
    fba_bitw_init(&w, NULL, 0, link->acc, link->nacc, link->watch);
    /* fba_enc.c pepfap_fba_enc_end(): if the stuffing would trip the last frame's window, an
     * empty intra frame (no start code, nothing masked, the empty segment "01") goes first. (Its
     * other case, a last frame hidden in the partial byte, needs a frame under 8 bits: never an
     * intra frame.) A window is open only after a frame: the object start code is out. */
    empty = !integrity && stuffing_trips(&w);
    fba_bitw_init(&w, out, out ? cap : 0u, link->acc, link->nacc, link->watch);
    if (empty) {
        uint8_t none[PEPFAP_MASK_BYTES] = {0}; /* on the stack: AVR would copy a const to RAM */
        const link_plan_t p = {0, 0, 0, 0, 0};
        fba_arith_enc_t ae;
        write_preamble(link, none, &p, &w);
        fba_arith_enc_start(&ae, &w);
        fba_arith_enc_flush(&ae, &w, SEG_LOW_LEVEL);
    } else if (!(link->state & LS_STARTED)) {
        fba_bitw_raw_bits(&w, FBA_OBJECT_START_CODE, 32);
    }
    if (!integrity)
        fba_bitw_next_start_code(&w);
    fba_bitw_raw_bits(&w, FBA_END_CODE, 32);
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
