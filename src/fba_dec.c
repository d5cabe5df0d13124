/* SPDX-License-Identifier: Zlib */
/*
 * Streaming MPEG-4 FBA FAP decoder: the syntax of spec section 5 on top of fba_bitr.c and
 * fba_arith_dec.c, plus the input buffer, start-code hunting and resynchronisation.
 *
 * How streaming works: bytes accumulate in the caller's buffer. poll() parses one frame from its
 * first bit. If a bit it needs has not arrived, the attempt is abandoned (PEPFAP_NEED_INPUT) and
 * repeated later: from the resume point inside the low-level segment if it got that far (the
 * arithmetic decoder state before the symbol that ran out, kept in dec->part), else from the
 * frame's first bit. An attempt changes nothing that a repeat would not change the same way
 * (intra headers overwrite, never accumulate; a value is written only once its symbol is
 * complete), and the adaptive inter models are updated only when a frame is accepted: within one
 * frame each table codes one symbol, so the symbols are kept and applied at the end. A dropped
 * frame leaves nothing behind: the ranges of an intra frame become current only when it is
 * accepted (irange_ok / prange_ok).
 */
#include <string.h>

#include "fba_dec_internal.h"
#include "fba_internal.h"

#define SC_OBJECT FBA_OBJECT_START_CODE
#define SC_OBJECT_OLD FBA_OLD_OBJECT_START_CODE
#define SC_PLANE FBA_PLANE_START_CODE
#define SC_PLANE_OLD FBA_OLD_PLANE_START_CODE
#define SC_END FBA_END_CODE

/* ST_CLEAN: hunting with the stream state just reset (init, an end code) and untouched since:
 * an object start code found then needs no second reset (issue 11: the two memsets were 4,000
 * cycles of the receiver's first frame). Any decode attempt leaves ST_CLEAN (ST_SYNCED), and
 * fail() hunts in ST_HUNT. */
enum { ST_HUNT = 0, ST_SYNCED = 1, ST_CLEAN = 2 };
typedef enum { HUNT_MORE = 0, HUNT_SYNCED, HUNT_END } hunt_t; /* hunt()'s results */

#define NUM_PARAMS (FBA_NUM_SUB + FBA_NUM_LL) /* model index: sub-values 0..6, then FAP 3..68 */

/* Array index (0 = FAP 1) whose mask bit says whether model `param` is coded. */
static unsigned param_fap(unsigned param)
{
    if (param < FBA_NUM_SUB)
        return param <= FBA_SUB_VIS_BLEND ? 0u : 1u;
    return param - FBA_NUM_SUB + FBA_FIRST_LL;
}

static void set_mask(uint8_t *mask, unsigned idx, unsigned bit)
{
    uint8_t m = (uint8_t)(1u << (idx & 7u));
    if (bit)
        mask[idx >> 3] = (uint8_t)(mask[idx >> 3] | m);
    else
        mask[idx >> 3] = (uint8_t)(mask[idx >> 3] & (uint8_t)~m);
}

typedef pepfap_fba_dec_core_t core_t;
typedef pepfap_fba_dec_partial_t frame_hdr_t;

/* ---- range entries ----------------------------------------------------------------------------
 * Four entries per low-level FAP (RG_IMAX, RG_IMIN, RG_PMAX, RG_PMIN), 10 bits each: the 5-bit
 * range code and the fap_quant of the intra frame that set it (the reference decoder turns a
 * code into levels with the fap_quant of the frame that carries it, spec 5.5, and keeps the
 * levels: code * 60 / fap_quant is exact again from the pair). Entry e of FAP array index i:
 * byte e of range[i - 2] holds the code (bits 0-4) and the quant's low 3 bits (bits 5-7), byte 4
 * the quant's top 2 bits of all four entries (entry e at bits 2e, 2e + 1). So an entry's code
 * and, for fap_quant < 8, its whole quant are one byte: a table commit or a lookup is a byte
 * operation (issue 11: the range-table frames were the receiver's slowest). */
enum { RG_IMAX = 0, RG_IMIN = 1, RG_PMAX = 2, RG_PMIN = 3 };

/* The AVR assembly of commit_table() and commit_defaults() steps 5 bytes per FAP (adiw 5, the
 * offsets to byte 4): a compile-time check that the entries are 5 bytes (C99: a negative array
 * size is an error). */
typedef char fba_dec_range_bytes_are_5[PEPFAP_FBADEC_RANGE_BYTES == 5 ? 1 : -1];

/* The byte-4 bits of entry e (shifts by constants: avr-gcc shifts by a variable count in a loop) */
#if defined(__GNUC__)
__attribute__((always_inline)) /* a constant where e is one (the table walks) */
#endif
static inline uint8_t rg_hi_mask(unsigned e)
{
    return (uint8_t)(e == 0u ? 0x03u : e == 1u ? 0x0Cu : e == 2u ? 0x30u : 0xC0u);
}

/* quant's top 2 bits repeated in all four fields of byte 4 */
static uint8_t rg_hi_all(unsigned quant)
{
    return (uint8_t)(((quant >> 3) & 3u) * 0x55u);
}

static unsigned rg_get(const core_t *dec, unsigned idx, unsigned e)
{
    const uint8_t *b = dec->range[idx - FBA_FIRST_LL];
    unsigned hi = b[4] & rg_hi_mask(e);
    hi = e == 0u ? hi : e == 1u ? hi >> 2 : e == 2u ? hi >> 4 : hi >> 6;
    return (unsigned)b[e] | (hi << 8);
}

/* The low byte of an entry: code | (quant & 7) << 5 (its top quant bits: rg_hi_all()). */
static uint8_t rg_lo(unsigned code, unsigned quant)
{
    return (uint8_t)((code & 31u) | ((quant & 7u) << 5));
}

/* fba_range_levels(v, quant) = v * 60 / max(quant, 1) (v <= 31) without the division: the
 * divisor's reciprocal recip = 65536 / d + 1 (d = 2..31; 0 for d = 1) gives
 * (v * 60 * recip) >> 16 = v * 60 / d for every v <= 31 (tests/test_fba_dec_fast.c checks
 * every pair against fba_range_levels()). */
static const uint16_t range_recip_tab[32] PEPFAP_FLASH = {
    0, 0, 32769, 21846, 16385, 13108, 10923, 9363,
    8193, 7282, 6554, 5958, 5462, 5042, 4682, 4370,
    4097, 3856, 3641, 3450, 3277, 3121, 2979, 2850,
    2731, 2622, 2521, 2428, 2341, 2260, 2185, 2115};

uint16_t fba_dec_range_recip(unsigned quant) /* from a table: a 32-bit division per frame on AVR */
{
    return (uint16_t)(quant < 32u ? (uint32_t)PEPFAP_RD_U16(&range_recip_tab[quant]) : 65536ul / quant + 1u);
}

#if defined(__GNUC__)
__attribute__((always_inline)) /* in line for the codes of a frame's own tables (2 per coded FAP) */
#endif
static inline int16_t levels_of(unsigned v, uint16_t recip)
{
    uint16_t x = (uint16_t)((v & 31u) * FBA_RANGE_DELTA);
    if (!recip)
        return (int16_t)x;
    return (int16_t)fba_mulhi16(x, recip);
}

int16_t fba_dec_levels(unsigned v, uint16_t recip)
{
    return levels_of(v, recip);
}

/* Magnitude in levels of a stored entry. */
static int16_t rg_levels(const core_t *dec, unsigned idx, unsigned e)
{
    unsigned v = rg_get(dec, idx, e);
    return fba_range_levels(v & 31u, v >> 5);
}

/* The default range codes of FAPs 3..68 (fba_default_range_v(idx, t): the spec's ranges / 60,
 * rounded up; t = 0 intra, 1 inter), as a table: the first frame of a stream writes them for
 * every FAP it does not code, and fba_default_range_v() computes each (issue 11: the first frame
 * is the receiver's slowest). tests/test_fba_dec_fast.c checks every entry against it. */
static const uint8_t default_codes[2][PEPFAP_FBADEC_NUM_LL] PEPFAP_FLASH = {
    {18, 10, 31, 10, 10, 10, 10, 31, 31, 10, 10, 10, 18, 18, 18, 7,  18, 18, 10, 10, 20, 20,
     15, 15, 10, 10, 7,  7,  15, 15, 15, 15, 15, 15, 15, 15, 15, 15, 10, 10, 18, 18, 18, 18,
     18, 31, 31, 31, 10, 31, 10, 10, 10, 10, 31, 31, 10, 10, 9,  9,  12, 15, 15, 15, 15, 15},
    {6, 3, 10, 3, 3, 3, 3, 10, 10, 3, 3, 3, 6, 6, 6, 3, 10, 10, 4, 4, 7, 7,
     5, 5, 3, 3, 2, 2, 6, 6, 6, 6, 6, 6, 5, 5, 5, 5, 3, 3, 7, 7, 7, 7,
     7, 10, 10, 10, 3, 10, 3, 3, 3, 3, 10, 10, 3, 3, 2, 2, 3, 3, 4, 4, 5, 5}};

unsigned fba_dec_default_v(unsigned idx, unsigned inter)
{
    return PEPFAP_RD_U8(&default_codes[inter ? 1 : 0][idx - FBA_FIRST_LL]);
}

/* The reference decoder derives the default ranges of a table pair (t = 0 intra, 1 inter) at an
 * intra frame whose stored entries of FAP 4 (array index 3) are both 0 levels, i.e. code 0
 * (code * 60 / fap_quant >= 1 for every code >= 1). */
static int rg_defaults_due(const core_t *dec, unsigned t)
{
    const uint8_t *b = dec->range[3u - FBA_FIRST_LL];
    if (t && dec->rg_pend1) /* the inter defaults are there (FAP 4's codes 3), only not written */
        return 0;
    return (b[2u * t] & 31u) == 0u && (b[2u * t + 1u] & 31u) == 0u;
}

/* Markers of a range table up to and including the one before FAP idx's entry: one before every
 * fourth FAP of each group, coded or not (spec 5.5). */
static unsigned table_markers_through(unsigned idx)
{
    unsigned g, n = 0;
    for (g = 2; g <= PEPFAP_NUM_FAP_GROUPS; g++) {
        unsigned first = fba_group_first(g - 1u), end = fba_group_first(g);
        if (idx < end)
            return n + (idx - first) / 4u + 1u;
        n += (end - first + 3u) / 4u;
    }
    return n;
}

/* The same markers as a mask over the FAP array indices (the layout of group_mask): bit idx is
 * set when a marker precedes FAP idx's entry (2, 6, 10, 14 | 18, 22, 26 | 30, 34 | 38 | 42, 46 |
 * 47 | 50, 54, 58 | 60 | 64: the first of every four of each group 2..10). The table walks test
 * it with the bit and byte they test group_mask with (issue 11: no group bookkeeping per FAP).
 * tests/test_fba_dec_fast.c checks it against the groups (fba_dec_marker_before()). */
static const uint8_t marker_mask[PEPFAP_MASK_BYTES] PEPFAP_FLASH = {0x44, 0x44, 0x44, 0x44, 0x44,
                                                                     0xC4, 0x44, 0x14, 0x01};

int fba_dec_marker_before(unsigned idx)
{
    return idx < PEPFAP_NUM_FAPS && (((unsigned)PEPFAP_RD_U8(&marker_mask[idx >> 3]) >> (idx & 7u)) & 1u);
}

/* Masks and multipliers by bit position (flash tables instead of shifts by a variable count,
 * which avr-gcc compiles to loops). */
static const uint8_t bit_msb[8] PEPFAP_FLASH = {0x80, 0x40, 0x20, 0x10, 0x08, 0x04, 0x02, 0x01};
static const uint8_t pow2[8] PEPFAP_FLASH = {1, 2, 4, 8, 16, 32, 64, 128};

/* 5 raw bits at bit offset o from p (bytes that are there; the second one is read only when the
 * field reaches into it): a 16-bit window moved left by o & 7 with a multiply. */
#if defined(__GNUC__)
__attribute__((always_inline)) /* in the table loops: a call costs as much as its body */
#endif
static inline unsigned get5(const uint8_t *p, uint16_t o)
{
    const uint8_t *b = p + (o >> 3);
    uint8_t sh = (uint8_t)(o & 7u);
    unsigned w = (unsigned)b[0] << 8; /* unsigned: the product wraps mod 2^16 on AVR */
    if (sh > 3u)
        w |= b[1];
    return (uint16_t)(w * PEPFAP_RD_U8(&pow2[sh])) >> 11;
}

/* Symbol range [min, max] in levels of a sub-value, or of low-level FAP idx in an inter frame. */
static void param_range(const core_t *dec, unsigned param, int inter, int32_t *min, int32_t *max)
{
    if (param < FBA_NUM_SUB) {
        int16_t lo, hi;
        fba_sub_range(param, dec->fap_quant, inter, &lo, &hi);
        *min = lo;
        *max = hi;
    } else {
        unsigned idx = param - FBA_NUM_SUB + FBA_FIRST_LL;
        *min = -(int32_t)rg_levels(dec, idx, inter ? RG_PMIN : RG_IMIN);
        *max = rg_levels(dec, idx, inter ? RG_PMAX : RG_IMAX);
    }
}

/* Words of the inter table of parameter p: the number of its inter symbols. */
static uint32_t model_words(const core_t *dec, unsigned p)
{
    int32_t lo, hi;
    param_range(dec, p, 1, &lo, &hi);
    return (uint32_t)(hi - lo) + 1u;
}

/* Lays the inter tables of the coded parameters out in the model memory, one after the other in
 * parameter order (sub-values 0..6, then FAP 3..68), all uniform (spec 7: every intra frame
 * resets them). A frame codes its parameters in that same order, so it finds each table at a
 * running offset and no table of offsets is kept. */
static void bind_models(core_t *dec)
{
    uint32_t off = 0;
    unsigned p;
    uint32_t words = dec->cfg.model_mem ? dec->cfg.model_words : 0u;
    dec->models_ok = 1;
    for (p = 0; p < NUM_PARAMS; p++) {
        uint32_t n;
        fba_model_t m;
        if (!fba_mask_bit(dec->group_mask, param_fap(p)))
            continue;
        n = model_words(dec, p);
        if (n > words - off || n > FBA_MODEL_MAX_SYMBOLS) {
            dec->models_ok = 0;
            break;
        }
        fba_model_bind(&m, dec->cfg.model_mem + off, (uint16_t)n);
        off += n;
    }
}

/* The largest magnitude a legal stream can carry for low-level FAP idx: the widest intra range
 * (code 31: 1860 levels at fap_quant 1, 1860 / q levels of QP x q, or 1860 units at fap_quant 0)
 * times QP, i.e. 1860 x QP in FAP units. */
static int32_t legal_max(unsigned idx)
{
    return (int32_t)(FBA_RANGE_V_MAX * FBA_RANGE_DELTA) * (int32_t)fba_step_ll(idx, 1u);
}

/* ---- the frame parser ------------------------------------------------------------------------ */

/* One symbol of range [lo, hi]; *s = the symbol, *q = its level (symbol + lo). Inter frames: the
 * adaptive table is at h->model_off; the caller moves that on once the symbol is complete. */
static pepfap_err_t decode_symbol(const core_t *dec, fba_arith_dec_t *ad, fba_bitr_t *r, const frame_hdr_t *h,
                                  int32_t lo, int32_t hi, uint16_t *s, int32_t *q)
{
    int32_t cum;
    uint16_t total, c_lo, c_hi;
    fba_model_t m;
    uint16_t n = (uint16_t)((uint32_t)(hi - lo) + 1u);
    if (h->is_intra) { /* the uniform model: one call (fba_arith_dec_uniform) */
        uint16_t c;
        pepfap_err_t e = fba_arith_dec_uniform(ad, r, n, &c);
        *s = (uint16_t)(n - 1u - c);
        *q = (int32_t)*s + lo;
        return e;
    }
    m.cumul = dec->cfg.model_mem + h->model_off;
    m.n = n;
    total = fba_model_total(&m);
    cum = fba_arith_dec_target(ad, total);
    if (cum < 0)
        return (pepfap_err_t)cum;
    /* the symbol and both its bounds from one descent of the tree (fba_model.c) */
    *s = fba_model_find_interval(&m, (uint16_t)cum, &c_lo, &c_hi);
    if (*s >= m.n)
        return PEPFAP_ERR_SYMBOL;
    *q = (int32_t)*s + lo;
    return fba_arith_dec_consume(ad, r, c_hi, c_lo, total);
}

/* The segment of FAP 1 (first = FBA_SUB_VIS_SEL1, 3 sub-values) or FAP 2 (FBA_SUB_EXP_SEL1, 4).
 * Their models are updated when the frame is accepted: an attempt that runs out of input before
 * the low-level segment decodes them again. */
static pepfap_err_t decode_sub_segment(core_t *dec, fba_bitr_t *r, frame_hdr_t *h, unsigned first,
                                       unsigned count)
{
    fba_arith_dec_t ad;
    int32_t val[4];
    unsigned k;
    pepfap_err_t e = fba_arith_dec_reset(&ad, r);
    if (e != PEPFAP_OK)
        return e;
    if (first == FBA_SUB_VIS_SEL1) {
        val[0] = dec->wvis.select1;
        val[1] = dec->wvis.select2;
        val[2] = dec->wvis.blend;
        val[3] = 0;
    } else {
        val[0] = dec->wexpr.select1;
        val[1] = dec->wexpr.intensity1;
        val[2] = dec->wexpr.select2;
        val[3] = dec->wexpr.intensity2;
    }
    for (k = 0; k < count; k++) {
        unsigned sub = first + k;
        uint32_t st = fba_step_sub(sub, dec->fap_quant);
        int32_t lo, hi, q;
        uint16_t s;
        param_range(dec, sub, !h->is_intra, &lo, &hi);
        e = decode_symbol(dec, &ad, r, h, lo, hi, &s, &q);
        if (e != PEPFAP_OK)
            return e;
        param_range(dec, sub, 0, &lo, &hi);
        if (h->is_intra) {
            val[k] = fba_dequant(q, st);
        } else {
            h->sym[sub] = (uint8_t)s;
            h->model_off += model_words(dec, sub);
            val[k] = fba_clamp32(val[k] + fba_dequant(q, st), fba_dequant(lo, st), fba_dequant(hi, st), &h->clamped);
        }
    }
    fba_bitr_rewind_segment(r);
    if (first == FBA_SUB_VIS_SEL1) {
        dec->wvis.select1 = (uint8_t)val[0];
        dec->wvis.select2 = (uint8_t)val[1];
        dec->wvis.blend = (uint8_t)val[2];
        dec->wvis.def = (uint8_t)fba_bitr_bit(r);
    } else {
        dec->wexpr.select1 = (uint8_t)val[0];
        dec->wexpr.intensity1 = (uint8_t)val[1];
        dec->wexpr.select2 = (uint8_t)val[2];
        dec->wexpr.intensity2 = (uint8_t)val[3];
        dec->wexpr.init_face = (uint8_t)fba_bitr_bit(r);
        dec->wexpr.def = (uint8_t)fba_bitr_bit(r);
    }
    return PEPFAP_OK;
}


/* ---- the low-level segment -------------------------------------------------------------------
 * One symbol per coded FAP 3..68 (spec 5.7); the segment always exists. The walk over the FAPs
 * keeps, instead of recomputing them per FAP: the mask byte and bit of the FAP (no variable
 * shift), its group and the range-table markers (one before every fourth FAP of a group), and in
 * an intra frame that sends its own intra tables the bit position of the FAP's code in each. */
typedef struct {
    uint8_t idx, coded, kept, mk; /* bytes: the receiver's stack is measured; mk: the marker_mask
                                     byte of idx */
    const uint8_t *gm, *km; /* the bytes of group_mask and keep that hold idx's bit */
    uint8_t bit;
    uint8_t due;            /* intra frame: the default intra ranges apply (rg_defaults_due) */
    uint8_t tables;         /* intra frame: bit e set = it sends its own intra table e */
    uint16_t recip;         /* fba_dec_range_recip(fap_quant) */
    uint8_t qlo, qhi;       /* rg_lo(0, fap_quant), rg_hi_all(fap_quant): an entry at fap_quant */
    uint16_t tab_off;       /* offset of idx's code in each of them: markers + 5 x coded FAPs */
    const uint8_t *tp[2];   /* intra tables max, min (if sent): the byte of their first bit, */
    uint8_t to[2];          /* and its bit (read with get5(): 16-bit offsets, no 32-bit sums) */
} ll_walk_t;

static void ll_walk_start(const core_t *dec, const frame_hdr_t *h, ll_walk_t *w, unsigned idx)
{
    w->idx = (uint8_t)idx;
    w->mk = PEPFAP_RD_U8(&marker_mask[idx >> 3]);
    w->gm = dec->group_mask + (idx >> 3);
    w->km = dec->keep + (idx >> 3);
    w->bit = (uint8_t)(1u << (idx & 7u));
    w->due = (uint8_t)(h->is_intra && rg_defaults_due(dec, 0));
    w->recip = fba_dec_range_recip(dec->fap_quant);
    w->qlo = rg_lo(0, dec->fap_quant);
    w->qhi = rg_hi_all(dec->fap_quant);
    w->tables = (uint8_t)(h->is_intra ? (h->table_at[RG_IMAX] ? 1u : 0u) | (h->table_at[RG_IMIN] ? 2u : 0u) : 0u);
    /* read only with tables (ll_intra_range(), ll_walk_next()): the marker count only then */
    w->tab_off = (uint16_t)(w->tables ? table_markers_through(idx) + 5u * w->coded : 0u);
    if (w->tables) {
        uint32_t at = h->frame_start + h->table_at[RG_IMAX];
        w->tp[0] = dec->cfg.buf + (at >> 3);
        w->to[0] = (uint8_t)(at & 7u);
        at = h->frame_start + h->table_at[RG_IMIN];
        w->tp[1] = dec->cfg.buf + (at >> 3);
        w->to[1] = (uint8_t)(at & 7u);
    }
}

#if defined(__GNUC__)
__attribute__((always_inline)) /* once per FAP 3..68 in both segment loops: a call costs more */
#endif
static inline void ll_walk_next(ll_walk_t *w)
{
    w->idx++;
    w->bit = (uint8_t)(w->bit << 1);
    if (!w->bit) {
        w->bit = 1u;
        w->gm++;
        w->km++;
        w->mk = PEPFAP_RD_U8(&marker_mask[w->idx >> 3]);
    }
    if (w->tables && (w->mk & w->bit)) /* a marker before this FAP's code in the frame's tables */
        w->tab_off++;
}

/* ll_walk_next() until the next coded FAP (or past the last), on local copies of the walk's
 * fields (issue 11: through the pointer, about 40 cycles per FAP skipped). */
#if defined(__GNUC__)
__attribute__((always_inline))
#endif
static inline void ll_walk_to_coded(ll_walk_t *w)
{
    uint8_t idx = w->idx, bit = w->bit, mk = w->mk, tables = w->tables;
    const uint8_t *gm = w->gm, *km = w->km;
    uint16_t tab_off = w->tab_off;
    do {
        idx++;
        bit = (uint8_t)(bit << 1);
        if (!bit) {
            bit = 1u;
            gm++;
            km++;
            mk = PEPFAP_RD_U8(&marker_mask[idx >> 3]);
        }
        if (tables && (mk & bit)) /* a marker before this FAP's code in the frame's tables */
            tab_off++;
    } while (idx < PEPFAP_NUM_FAPS && !(*gm & bit));
    w->idx = idx;
    w->bit = bit;
    w->mk = mk;
    w->gm = gm;
    w->km = km;
    w->tab_off = tab_off;
}

/* Magnitude in levels of stored intra entry e of the coded FAP w->idx; *cur is cleared when it is
 * of another fap_quant than the frame's (then the division of fba_range_levels()). */
#if defined(__GNUC__)
__attribute__((always_inline)) /* per coded FAP of an intra frame */
#endif
static inline int16_t ll_stored_levels(const core_t *dec, const ll_walk_t *w, unsigned e, uint8_t *cur)
{
    const uint8_t *b = dec->range[w->idx - FBA_FIRST_LL];
    if ((b[e] & 0xE0u) == w->qlo && !((b[4] ^ w->qhi) & rg_hi_mask(e)))
        return fba_dec_levels(b[e], w->recip);
    *cur = 0;
    return rg_levels(dec, w->idx, e);
}

/* The intra symbol range [*lo, *hi] in levels of the coded FAP w->idx: for each bound the
 * frame's own table, else the defaults if they are due, else the stored entry. Returns 1 when
 * both bounds are at the frame's fap_quant (every table and default is). */
static uint8_t ll_intra_range(const core_t *dec, const ll_walk_t *w, int16_t *lo, int16_t *hi)
{
    uint8_t cur = 1;
    if (!w->tables && !w->due) { /* the usual frame: both stored, at the frame's fap_quant? */
        const uint8_t *b = dec->range[w->idx - FBA_FIRST_LL];
        if ((b[RG_IMAX] & 0xE0u) == w->qlo && (b[RG_IMIN] & 0xE0u) == w->qlo && !((b[4] ^ w->qhi) & 0x0Fu)) {
            *hi = fba_dec_levels(b[RG_IMAX], w->recip); /* ll_stored_levels(), both bounds at once */
            *lo = (int16_t)-fba_dec_levels(b[RG_IMIN], w->recip);
            return 1;
        }
    }
    if (w->tables & 1u)
        *hi = levels_of(get5(w->tp[0], (uint16_t)(w->to[0] + w->tab_off)), w->recip);
    else if (w->due)
        *hi = fba_dec_levels(fba_dec_default_v(w->idx, 0), w->recip);
    else
        *hi = ll_stored_levels(dec, w, RG_IMAX, &cur);
    if (w->tables & 2u)
        *lo = (int16_t)-levels_of(get5(w->tp[1], (uint16_t)(w->to[1] + w->tab_off)), w->recip);
    else if (w->due)
        *lo = (int16_t)-fba_dec_levels(fba_dec_default_v(w->idx, 0), w->recip);
    else
        *lo = (int16_t)-ll_stored_levels(dec, w, RG_IMIN, &cur);
    return cur;
}

/* Can a legal stream carry intra level q of FAP idx (|dequant(q)| <= legal_max(idx))? For the
 * levels a range admits (|q| <= 1860) and fap_quant <= 31 that is |q| * fap_quant <= 1860
 * (value q * QP * fap_quant against 1860 * QP; QP >= 1 for FAPs 3..68; tests check it against
 * the plain formula for every FAP, level and fap_quant). */
int fba_dec_intra_legal(unsigned idx, int32_t q, unsigned fq)
{
    uint32_t mag = q < 0 ? 0u - (uint32_t)q : (uint32_t)q;
    int32_t v, lim;
    if (mag <= FBA_RANGE_V_MAX * FBA_RANGE_DELTA && fq <= 31u)
        return (uint16_t)((uint16_t)mag * (uint16_t)fq) <= (uint16_t)(FBA_RANGE_V_MAX * FBA_RANGE_DELTA);
    v = fba_dequant(q, fba_step_ll(idx, fq));
    lim = legal_max(idx);
    return v <= lim && v >= -lim;
}

static void save_resume(frame_hdr_t *h, const fba_bitr_t *r, const fba_arith_dec_t *ad, const ll_walk_t *w)
{
    h->resumable = 1;
    h->next_idx = (uint8_t)w->idx;
    h->next_coded = (uint8_t)w->coded;
    h->next_kept = (uint8_t)w->kept;
    h->pos = r->pos;
    h->zero_run = r->zero_run;
    h->low = ad->low;
    h->high = ad->high;
    h->code = ad->code;
}

/* One coded low-level FAP: its symbol, then what a complete symbol settles (the inter model,
 * the intra legality, the kept level). Intra frames: lo, hi, cur from ll_intra_range(). */
static pepfap_err_t ll_symbol(core_t *dec, fba_arith_dec_t *ad, fba_bitr_t *r, frame_hdr_t *h, ll_walk_t *w,
                              int16_t lo, int16_t hi, uint8_t cur)
{
    /* levels: |lo|, |hi| <= 1860 and lo <= q <= hi (16 bits: the stack); intra: the range and cur
     * (both range entries at the frame's fap_quant) from ll_intra_range() */
    int16_t q;
    uint16_t s;
    pepfap_err_t e;
    if (h->is_intra) {
        uint16_t cum;
        e = fba_arith_dec_uniform(ad, r, (uint16_t)(hi - lo + 1), &cum);
        s = (uint16_t)((uint16_t)(hi - lo) - cum);
        q = (int16_t)((int16_t)s + lo);
    } else {
        int32_t q32;
        lo = (int16_t)-rg_levels(dec, w->idx, RG_PMIN);
        hi = rg_levels(dec, w->idx, RG_PMAX);
        e = decode_symbol(dec, ad, r, h, lo, hi, &s, &q32);
        q = (int16_t)q32;
    }
    if (r->short_read || e != PEPFAP_OK) /* short: whatever e says, the bits are missing */
        return e;
    if (!h->is_intra) {
        fba_model_t m;
        m.cumul = dec->cfg.model_mem + h->model_off;
        m.n = (uint16_t)((uint32_t)(hi - lo) + 1u);
        fba_model_update(&m, s);
        h->model_off += m.n;
    } else if (!cur && !fba_dec_intra_legal(w->idx, q, dec->fap_quant)) { /* see legal_max() */
        /* Only entries of another fap_quant can admit an illegal level: an entry at the frame's
         * fap_quant fq has floor(60 c / fq) levels (60 c for fq = 0), so |q| * fq <= 60 c <= 1860,
         * which is fba_dec_intra_legal() for every level it admits. */
        return PEPFAP_ERR_VALUE;
    }
    if (*w->km & w->bit)
        dec->level[w->kept++] = (int16_t)q;
    w->coded++;
    w->tab_off = (uint16_t)(w->tab_off + 5u);
    return PEPFAP_OK;
}

/* Intra frames: the coded FAP w->idx (its range lo, hi, cur from ll_intra_range(), 2..4095
 * levels) and the coded FAPs after it, their symbols as a run of fba_fast_uniform() on a 16-bit
 * copy of the decoder state (fba_dec_internal.h), while each range has 2..4095 levels and the
 * run may go on (fba_fast_ready(): no stuffing can come; a symbol that would read past the data
 * is left to ll_symbol(), so no resume point is needed here). The same per FAP as ll_symbol().
 * Returns with the state written back, past the last FAP or at the first coded FAP it does not
 * decode (ll_symbol() then does that one). */
#if defined(__GNUC__)
__attribute__((noinline)) /* the general symbol path never runs inside it: the stack is measured */
#endif
static pepfap_err_t ll_fast_run(core_t *dec, fba_arith_dec_t *ad, fba_bitr_t *r, ll_walk_t *w, int16_t lo,
                                int16_t hi, uint8_t cur)
{
    fba_fast_ad_t f;
    pepfap_err_t e = PEPFAP_OK;
    if (!fba_fast_start(&f, ad, r))
        return PEPFAP_OK;
    for (;;) {
        uint16_t n = (uint16_t)(hi - lo + 1), c;
        int16_t q;
        if (n < 2u || n > 4095u || !fba_fast_ready(&f))
            break;
        c = fba_fast_uniform(&f, n);
        if (c == 0xFFFFu) /* short of bits */
            break;
        q = (int16_t)(hi - (int16_t)c); /* symbol + lo */
        if (!cur && !fba_dec_intra_legal(w->idx, q, dec->fap_quant)) { /* see ll_symbol() */
            e = PEPFAP_ERR_VALUE;
            break;
        }
        if (*w->km & w->bit)
            dec->level[w->kept++] = q;
        w->coded++;
        w->tab_off = (uint16_t)(w->tab_off + 5u);
        ll_walk_to_coded(w);
        if (w->idx >= PEPFAP_NUM_FAPS)
            break;
        cur = ll_intra_range(dec, w, &lo, &hi);
    }
    fba_fast_end(&f, ad, r);
    return e;
}

/* Raw bits one symbol reads at most: its renormalisation doubles the interval length (>= 1,
 * <= 2^16 always) with every coded bit, so at most 16 coded bits (the 16-bit invariant of
 * fba_arith_dec.c), and 16 coded bits hold at most one stuffing bit (one per FBA_STUFF_RUN
 * zeros): 17. */
#define SYMBOL_RAW_BITS_MAX 17u

/* Before each symbol the decoder state is kept in h (the resume point); when the input runs out
 * the loop stops before touching anything, and the next attempt continues from there. A complete
 * symbol is final: its level is kept (kept FAPs only; the values are formed when the frame is
 * accepted) and its inter model is updated at once (a resumed attempt never decodes it again; a
 * dropped frame makes the decoder wait for an intra frame, which resets the models). */
static pepfap_err_t decode_ll_segment(core_t *dec, fba_bitr_t *r, frame_hdr_t *h, int resume)
{
    fba_arith_dec_t ad;
    ll_walk_t w;
    pepfap_err_t e;
    w.coded = 0;
    w.kept = 0;
    if (resume) {
        w.coded = h->next_coded;
        w.kept = h->next_kept;
        r->pos = h->pos;
        r->zero_run = h->zero_run;
        ad.low = h->low;
        ad.high = h->high;
        ad.code = h->code;
    } else {
        e = fba_arith_dec_reset(&ad, r);
        if (e != PEPFAP_OK || r->short_read)
            return e;
    }
    ll_walk_start(dec, h, &w, resume ? h->next_idx : FBA_FIRST_LL);
    for (; w.idx < PEPFAP_NUM_FAPS; ll_walk_next(&w)) {
        if (!(*w.gm & w.bit))
            continue;
        int16_t lo = 0, hi = 0;
        uint8_t cur = 1, saved;
        if (h->is_intra) {
            cur = ll_intra_range(dec, &w, &lo, &hi);
            if ((uint16_t)(hi - lo - 1) < 4094u) { /* 2..4095 levels: as many as a fast run takes */
                uint8_t at = w.idx;
                e = ll_fast_run(dec, &ad, r, &w, lo, hi, cur);
                if (e != PEPFAP_OK)
                    return e;
                if (w.idx >= PEPFAP_NUM_FAPS)
                    break;
                if (w.idx != at) /* it stopped at a later FAP: that one's range */
                    cur = ll_intra_range(dec, &w, &lo, &hi);
            }
        }
        /* The resume point is needed only if this symbol can run out of input: far from the
         * end of the bytes so far it cannot (SYMBOL_RAW_BITS_MAX), and the copy is saved. */
        saved = r->pos >= r->end || r->end - r->pos < 2u * SYMBOL_RAW_BITS_MAX;
        if (saved)
            save_resume(h, r, &ad, &w);
        e = ll_symbol(dec, &ad, r, h, &w, lo, hi, cur);
        if (r->short_read)
            return saved ? PEPFAP_OK : PEPFAP_ERR_SYMBOL; /* not reached */
        if (e != PEPFAP_OK)
            return e;
    }
    /* Past the last symbol: a later attempt (look-ahead or integrity bytes missing) resumes here. */
    save_resume(h, r, &ad, &w);
    fba_bitr_rewind_segment(r);
    return PEPFAP_OK;
}

/* Are the marker bits of all n tables '1' (every bit there: the caller checked)? One walk over
 * the FAPs for all the tables (the same layout, table t at o + t * len), 8- and 16-bit
 * arithmetic only (issue 11: the per-table walk below was 4,800 cycles of a table frame). */
#if defined(__GNUC__)
__attribute__((noinline)) /* registers of its own: inlined into poll() its loop lived on the stack */
#endif
static int markers_set(const core_t *dec, const uint8_t *p, uint16_t o, uint8_t n, uint16_t len)
{
    const uint8_t *m = dec->group_mask + (FBA_FIRST_LL >> 3), *mm = marker_mask + (FBA_FIRST_LL >> 3);
    uint8_t bit = (uint8_t)(1u << (FBA_FIRST_LL & 7u)), mk = PEPFAP_RD_U8(mm), idx, t;
    uint16_t at = o;
    for (idx = FBA_FIRST_LL; idx < PEPFAP_NUM_FAPS; idx++) {
        if (mk & bit) {
            uint16_t a = at;
            for (t = 0; t < n; t++, a = (uint16_t)(a + len))
                if (!(p[a >> 3] & PEPFAP_RD_U8(&bit_msb[a & 7u])))
                    return 0;
            at++;
        }
        if (*m & bit)
            at = (uint16_t)(at + 5u);
        bit = (uint8_t)(bit << 1);
        if (!bit) {
            bit = 1u;
            m++;
            mk = PEPFAP_RD_U8(++mm);
        }
    }
    return 1;
}

/* The range tables of the current intra frame (spec 5.5), checked. Every table has the same
 * layout, len bits: a marker before every fourth FAP of a group, coded or not (marker_mask), and
 * a 5-bit code per coded FAP; the frame's tables (n of them, 1..4) lie one after the other from
 * r->pos. Only the markers are read (the codes are committed by commit_ranges() once the frame is
 * accepted). The bits are addressed as 16-bit offsets from the first table's first byte.
 * As the stream orders them, the tables are walked one after the other: the first table in which
 * something happens decides, at the first thing that happens in it. A wrong marker:
 * PEPFAP_ERR_MARKER with the reader just after it; a missing marker: the same with a short read
 * (it reads as 0, as fba_bitr_bit() would); a missing code: a short read. */
static pepfap_err_t walk_tables(core_t *dec, fba_bitr_t *r, uint8_t n, uint16_t len)
{
    uint32_t base = r->pos & ~7u, avail = r->end > base ? r->end - base : 0u;
    const uint8_t *p = r->data + (base >> 3);
    uint16_t o = (uint16_t)(r->pos & 7u), end = avail > 0xFFFFu ? 0xFFFFu : (uint16_t)avail;
    uint8_t t;
    if ((uint32_t)o + (uint32_t)n * len <= end && markers_set(dec, p, o, n, len)) {
        r->pos += (uint32_t)n * len; /* the usual case: all there, every marker '1' */
        return PEPFAP_OK;
    }
    for (t = 0; t < n; t++, o = (uint16_t)(o + len)) {
        const uint8_t *m = dec->group_mask + (FBA_FIRST_LL >> 3), *mm = marker_mask + (FBA_FIRST_LL >> 3);
        uint8_t bit = (uint8_t)(1u << (FBA_FIRST_LL & 7u)), mk = PEPFAP_RD_U8(mm), idx;
        uint16_t at = o;
        for (idx = FBA_FIRST_LL; idx < PEPFAP_NUM_FAPS; idx++) {
            if (mk & bit) { /* the marker bit */
                if (at >= end || !(p[at >> 3] & PEPFAP_RD_U8(&bit_msb[at & 7u]))) {
                    r->pos = base + at + 1u;
                    if (at >= end)
                        r->short_read = 1;
                    return PEPFAP_ERR_MARKER;
                }
                at++;
            }
            if (*m & bit) {
                if (at > end || (uint16_t)(end - at) < 5u) { /* not all there: wait for more bytes */
                    r->pos = base + at + 5u;
                    r->short_read = 1;
                    return PEPFAP_OK;
                }
                at = (uint16_t)(at + 5u);
            }
            bit = (uint8_t)(bit << 1);
            if (!bit) {
                bit = 1u;
                m++;
                mk = PEPFAP_RD_U8(++mm);
            }
        }
    }
    r->pos += (uint32_t)n * len;
    return PEPFAP_OK;
}

#if PEPFAP_DEC_ASM
/* The codes of one mask byte's FAPs (n of them, from bit): commit_table()'s loop in AVR assembly
 * (issue 11: avr-gcc's took about 47 cycles a FAP, 3,100 a table; this about 13 for a FAP the
 * frame does not code, 43 for one it codes). The table's bits are read one at a time from cur,
 * which holds the bits of the current byte not yet read and a 1 after them (the sentinel: when
 * it is shifted out, cur is 0 and the next byte comes from *x, with a new sentinel). Per FAP:
 * the marker bit (if mk has its bit) is dropped; a coded FAP (gm) gets its 5-bit code | lo in
 * *z and, when fl is 1, byte 4 of its entries (at z + k4) its top quant bits: (b4 & nhm) | hi.
 * z moves 5 bytes per FAP. */
#define COMMIT_BYTE_ASM(x, z, cur, bit, n, mk, gm, lo, fl, k4, nhm, hi)                            \
    do {                                                                                           \
        uint8_t u_;                                                                                \
        __asm__ __volatile__("1:  mov  %[u], %[mk]\n\t"                                             \
                             "    and  %[u], %[bit]\n\t"                                            \
                             "    breq 2f\n\t"                                                      \
                             "    lsl  %[cur]\n\t"                                                  \
                             "    brne 2f\n\t"                                                      \
                             "    ld   %[cur], X+\n\t"                                              \
                             "    sec\n\t"                                                          \
                             "    rol  %[cur]\n\t"                                                  \
                             "2:  mov  %[u], %[gm]\n\t"                                             \
                             "    and  %[u], %[bit]\n\t"                                            \
                             "    breq 4f\n\t"                                                      \
                             "    clr  %[u]\n\t"                                                    \
                             "    .rept 5\n\t"                                                      \
                             "    lsl  %[cur]\n\t"                                                  \
                             "    brne 3f\n\t"                                                      \
                             "    ld   %[cur], X+\n\t"                                              \
                             "    sec\n\t"                                                          \
                             "    rol  %[cur]\n\t"                                                  \
                             "3:  rol  %[u]\n\t"                                                    \
                             "    .endr\n\t"                                                        \
                             "    or   %[u], %[lo]\n\t"                                             \
                             "    st   Z, %[u]\n\t"                                                 \
                             "    sbrs %[fl], 0\n\t"                                                \
                             "    rjmp 4f\n\t"                                                      \
                             "    add  r30, %[k4]\n\t"                                              \
                             "    adc  r31, __zero_reg__\n\t"                                       \
                             "    ld   %[u], Z\n\t"                                                 \
                             "    and  %[u], %[nhm]\n\t"                                            \
                             "    or   %[u], %[hi]\n\t"                                             \
                             "    st   Z, %[u]\n\t"                                                 \
                             "    sub  r30, %[k4]\n\t"                                              \
                             "    sbc  r31, __zero_reg__\n\t"                                       \
                             "4:  adiw r30, 5\n\t"                                                  \
                             "    lsl  %[bit]\n\t"                                                  \
                             "    dec  %[n]\n\t"                                                    \
                             "    brne 1b"                                                         \
                             : "+x"(x), "+z"(z), [cur] "+r"(cur), [bit] "+r"(bit), [n] "+r"(n),   \
                               [u] "=&r"(u_)                                                       \
                             : [mk] "r"(mk), [gm] "r"(gm), [lo] "r"(lo), [fl] "r"(fl), [k4] "r"(k4), \
                               [nhm] "r"(nhm), [hi] "r"(hi)                                        \
                             : "memory", "cc");                                                    \
    } while (0)
#endif

/* Commits the codes of one range table (all there, checked) at bit offset at from p to entry e
 * with the frame's fap_quant (lo: its code byte bits; hi, hmask: its top bits in byte 4, written
 * when hmask is not 0). AVR: COMMIT_BYTE_ASM() per mask byte. Else the bits through a 16-bit
 * window, MSB first, refilled a byte at a time; the entry bytes by a pointer moved along with
 * the FAP (issue 11: get5() per code was 6,600 cycles of a table frame). The window reads at
 * most one byte past the table's last (a table is followed by the low-level segment's 16 or more
 * bits); the AVR loop none. */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static void commit_table(core_t *dec, const uint8_t *p, uint16_t at, uint8_t e, uint8_t lo, uint8_t hmask, uint8_t hi)
{
    const uint8_t *q = p + (at >> 3);
#if PEPFAP_DEC_ASM
    uint8_t *z = dec->range[0] + e, o = (uint8_t)(at & 7u), bit = (uint8_t)(1u << (FBA_FIRST_LL & 7u));
    uint8_t n = 8u - (FBA_FIRST_LL & 7u), i, fl = hmask ? 1u : 0u, k4 = (uint8_t)(4u - e), nhm = (uint8_t)~hmask;
    uint8_t cur = 0x80u; /* the sentinel alone: the first bit comes from q[0] */
    if (o) /* the bits of q[0] from o on, then the sentinel */
        cur = (uint8_t)((uint8_t)(*q++ * PEPFAP_RD_U8(&pow2[o])) | PEPFAP_RD_U8(&pow2[o - 1u]));
    for (i = FBA_FIRST_LL >> 3; i < PEPFAP_MASK_BYTES; i++, n = i + 1u < PEPFAP_MASK_BYTES ? 8u : 4u, bit = 1u) {
        uint8_t mk = PEPFAP_RD_U8(&marker_mask[i]), gm = dec->group_mask[i];
        COMMIT_BYTE_ASM(q, z, cur, bit, n, mk, gm, lo, fl, k4, nhm, hi);
    }
#else
    const uint8_t *m = dec->group_mask + (FBA_FIRST_LL >> 3), *mm = marker_mask + (FBA_FIRST_LL >> 3);
    uint8_t *b = dec->range[0], bit = (uint8_t)(1u << (FBA_FIRST_LL & 7u)), mk = PEPFAP_RD_U8(mm), idx;
    uint8_t have = (uint8_t)(16u - (at & 7u)); /* bits of the window still to be used */
    uint16_t win = (uint16_t)((unsigned)(((unsigned)q[0] << 8) | q[1]) * PEPFAP_RD_U8(&pow2[at & 7u]));
    q += 2;
    for (idx = FBA_FIRST_LL; idx < PEPFAP_NUM_FAPS; idx++, b += PEPFAP_FBADEC_RANGE_BYTES) {
        if (have < 6u) { /* a FAP takes up to 6 bits: the next byte below the bits left */
            win = (uint16_t)(win | (uint16_t)((unsigned)((unsigned)*q++ * PEPFAP_RD_U8(&pow2[7u - have])) << 1));
            have = (uint8_t)(have + 8u);
        }
        if (mk & bit) { /* the marker */
            win = (uint16_t)(win << 1);
            have--;
        }
        if (*m & bit) {
            b[e] = (uint8_t)(lo | (uint8_t)((uint8_t)(win >> 8) >> 3));
            if (hmask)
                b[4] = (uint8_t)((b[4] & (uint8_t)~hmask) | hi);
            win = (uint16_t)(win << 5);
            have = (uint8_t)(have - 5u);
        }
        bit = (uint8_t)(bit << 1);
        if (!bit) {
            bit = 1u;
            m++;
            mk = PEPFAP_RD_U8(++mm);
        }
    }
#endif
}

/* The default entries (spec 5.5, 14.4) of table pair t (0 intra: bytes 0, 1 and the low nibble
 * of byte 4; 1 inter: bytes 2, 3, the high nibble) at fap_quant quant: of every FAP 3..68, or
 * (uncoded) only of those the current frame does not code (its tables, sent for both entries of
 * the pair, are committed over the others: issue 11, the first frame of the demo link). Mask
 * byte by mask byte (gm: the FAPs skipped), FAP by FAP within it. */
static void commit_defaults(core_t *dec, unsigned t, unsigned quant, int uncoded)
{
    const uint8_t *d = default_codes[t], *m = dec->group_mask;
    uint8_t *b = dec->range[0] + 2u * t, bit = (uint8_t)(1u << (FBA_FIRST_LL & 7u)), i, n = 8u - (FBA_FIRST_LL & 7u);
    uint8_t qlo = rg_lo(0, quant), nib = (uint8_t)(t ? 0xF0u : 0x0Fu), hi = (uint8_t)(rg_hi_all(quant) & nib);
    for (i = 0; i < PEPFAP_MASK_BYTES; i++, n = i + 1u < PEPFAP_MASK_BYTES ? 8u : 4u, bit = 1u) {
        uint8_t gm = (uint8_t)(uncoded ? m[i] : 0u);
#if PEPFAP_DEC_ASM
        /* The C of the #else in AVR assembly (issue 11: avr-gcc moved b between X and Z around
         * each store, about 33 cycles a FAP, this 27, 9 for a FAP skipped): b walks the entries
         * of pair t, k1 = 2 - 2t and k2 = 2t the steps to byte 4 and on to the next FAP's. */
        uint8_t k1 = (uint8_t)(2u - 2u * t), k2 = (uint8_t)(2u * t), nnib = (uint8_t)~nib, u;
        __asm__ __volatile__("1:  lpm  __tmp_reg__, Z+\n\t"
                             "    mov  %[u], %[gm]\n\t"
                             "    and  %[u], %[bit]\n\t"
                             "    brne 2f\n\t"
                             "    or   __tmp_reg__, %[qlo]\n\t"
                             "    st   X+, __tmp_reg__\n\t"
                             "    st   X+, __tmp_reg__\n\t"
                             "    add  r26, %[k1]\n\t"
                             "    adc  r27, __zero_reg__\n\t"
                             "    ld   %[u], X\n\t"
                             "    and  %[u], %[nnib]\n\t"
                             "    or   %[u], %[hi]\n\t"
                             "    st   X+, %[u]\n\t"
                             "    add  r26, %[k2]\n\t"
                             "    adc  r27, __zero_reg__\n\t"
                             "    rjmp 3f\n\t"
                             "2:  adiw r26, 5\n\t"
                             "3:  lsl  %[bit]\n\t"
                             "    dec  %[n]\n\t"
                             "    brne 1b"
                             : "+x"(b), "+z"(d), [bit] "+r"(bit), [n] "+r"(n), [u] "=&r"(u)
                             : [gm] "r"(gm), [qlo] "r"(qlo), [k1] "r"(k1), [k2] "r"(k2), [nnib] "r"(nnib), [hi] "r"(hi)
                             : "memory", "cc");
#else
        for (; n; n--, bit = (uint8_t)(bit << 1), d++) {
            uint8_t lo = (uint8_t)(PEPFAP_RD_U8(d) | qlo); /* rg_lo(code, quant): codes <= 31 */
            if (!(gm & bit)) {
                b[0] = lo;
                b[1] = lo;
                b[4u - 2u * t] = (uint8_t)((b[4u - 2u * t] & (uint8_t)~nib) | hi);
            }
            b += PEPFAP_FBADEC_RANGE_BYTES;
        }
#endif
    }
}

/* The inter entries an earlier intra frame left as defaults without writing them (dec->rg_pend1:
 * 0x80 | its fap_quant), written before anything reads or overwrites an inter entry: the inter
 * frames (and their models) and an intra frame's inter tables. An intra-only stream never reads
 * them (issue 11: half of the first frame's default commit). */
static void rg_unpend(core_t *dec)
{
    if (dec->rg_pend1) {
        commit_defaults(dec, 1, dec->rg_pend1 & 31u, 0);
        dec->rg_pend1 = 0;
    }
}

/* Commits an accepted intra frame's ranges, all at its fap_quant: the defaults where due (spec
 * 5.5: at a frame whose stored entries of FAP 4 are 0), then its tables over the FAPs they code;
 * of a pair whose two tables it sends, only the FAPs it does not code get defaults, and the
 * inter defaults of a frame without inter tables are left pending (rg_unpend(); issue 11: the
 * default commit was 1,850 cycles of the receiver's first frame). The tables lie where
 * check_tables() found them (table_at: their offsets from the frame start, never 0). */
static void commit_ranges(core_t *dec, const frame_hdr_t *h)
{
    unsigned e, sent = 0, due0 = (unsigned)rg_defaults_due(dec, 0), due1 = (unsigned)rg_defaults_due(dec, 1);
    uint8_t hmask = 0, lo = rg_lo(0, dec->fap_quant), hi;
    for (e = 0; e < 4u; e++)
        if (h->table_at[e]) {
            sent |= 1u << e;
            hmask = (uint8_t)(hmask | rg_hi_mask(e));
        }
    if (sent & 0x0Cu)
        rg_unpend(dec);
    if (due0)
        commit_defaults(dec, 0, dec->fap_quant, (sent & 3u) == 3u);
    if (due1 && !(sent & 0x0Cu))
        dec->rg_pend1 = (uint8_t)(0x80u | dec->fap_quant); /* read by nothing before rg_unpend() */
    else if (due1)
        commit_defaults(dec, 1, dec->fap_quant, (sent & 0x0Cu) == 0x0Cu);
    hi = (uint8_t)(rg_hi_all(dec->fap_quant) & hmask);
    for (e = 0; e < 4u; e++) { /* stream order; the quant's top bits of all of them with the first */
        uint32_t at = h->frame_start + h->table_at[e];
        if (!((sent >> e) & 1u))
            continue;
        commit_table(dec, dec->cfg.buf + (at >> 3), (uint16_t)(at & 7u), (uint8_t)e, lo, hmask, hi);
        hmask = 0;
    }
}

/* Bits of each range table of the current intra frame: the markers and 5 per coded FAP 3..68. */
static uint16_t table_bits(const core_t *dec)
{
    static const uint8_t ones[16] PEPFAP_FLASH = {0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4};
    unsigned i, coded = 0, markers = 0;
    for (i = 0; i < PEPFAP_MASK_BYTES; i++) {
        uint8_t b = dec->group_mask[i], mk = PEPFAP_RD_U8(&marker_mask[i]);
        if (i == 0u)
            b &= 0xFCu; /* not FAP 1 / FAP 2 */
        if (i == PEPFAP_MASK_BYTES - 1u)
            b &= 0x0Fu; /* FAPs 65..68 */
        coded += (unsigned)PEPFAP_RD_U8(&ones[b & 15u]) + (unsigned)PEPFAP_RD_U8(&ones[b >> 4]);
        markers += (unsigned)PEPFAP_RD_U8(&ones[mk & 15u]) + (unsigned)PEPFAP_RD_U8(&ones[mk >> 4]);
    }
    /* markers: table_markers_through(PEPFAP_NUM_FAPS), counted in marker_mask (issue 11: the
     * group loop, twice per table frame, was 1,500 cycles) */
    return (uint16_t)(markers + 5u * coded);
}

/* The mask bits of group g from its field (types 1 and 2: one bit per FAP, at most 16, read at
 * once, the first FAP's the highest; 0: none coded; 3: all, group_bits_of_type()), written from
 * the group's last FAP down: its bit is the lowest of the value read, so the bits are taken with
 * a shift right by one (no shift by the group size, no moving 16-bit test mask: avr-gcc shifts
 * by a variable count in a loop). */
static void set_group_bits(core_t *dec, unsigned g, uint16_t bits)
{
    uint8_t last = (uint8_t)(fba_group_first(g) - 1u), n = (uint8_t)(last + 1u - fba_group_first(g - 1u));
    uint8_t *m = dec->group_mask + (last >> 3), bit = PEPFAP_RD_U8(&bit_msb[7u - (last & 7u)]);
    for (;;) {
        if (bits & 1u)
            *m = (uint8_t)(*m | bit);
        else
            *m = (uint8_t)(*m & (uint8_t)~bit);
        if (!--n)
            break;
        bits = (uint16_t)(bits >> 1);
        bit = (uint8_t)(bit >> 1);
        if (!bit) {
            bit = 0x80u;
            m--;
        }
    }
}

/* The bits of group g's mask field for its type (0: none coded, 3: all, 1 and 2: the field). */
static uint16_t group_bits_of_type(unsigned type)
{
    return type == 3u ? 0xFFFFu : 0u;
}

/* Locates and checks the range tables the header announces (h->table_at[k] = 1), in the order
 * intra max, intra min, inter max, inter min, from r->pos: h->table_at[k] becomes the table's
 * bit offset from the frame start. All at once with walk_tables() where every offset fits in 16
 * bits, else one by one, so that a table beyond 0xFFFF bits is PEPFAP_ERR_OVERFLOW exactly when
 * the walk gets there. */
static pepfap_err_t check_tables(core_t *dec, fba_bitr_t *r, frame_hdr_t *h)
{
    uint16_t len;
    uint32_t at = r->pos - h->frame_start;
    uint8_t k, n = 0;
    for (k = 0; k < 4u; k++)
        n = (uint8_t)(n + h->table_at[k]);
    if (!n)
        return PEPFAP_OK;
    len = table_bits(dec); /* only for a frame with tables (issue 11: 400 cycles per frame) */
    if (at + (uint32_t)(n - 1u) * len <= 0xFFFFu) {
        for (k = 0; k < 4u; k++)
            if (h->table_at[k]) {
                h->table_at[k] = (uint16_t)at;
                at += len;
            }
        return walk_tables(dec, r, n, len);
    }
    for (k = 0; k < 4u; k++) {
        pepfap_err_t e;
        at = r->pos - h->frame_start;
        if (!h->table_at[k])
            continue;
        if (at > 0xFFFFu) /* tens of thousands of skip bits before it: not a stream we keep */
            return PEPFAP_ERR_OVERFLOW;
        h->table_at[k] = (uint16_t)at;
        e = walk_tables(dec, r, 1, len);
        if (e != PEPFAP_OK)
            return e;
    }
    return PEPFAP_OK;
}

/* A bit cursor for a header whose bits are all there, read one at a time: the byte and the mask
 * of the next bit. */
typedef struct {
    const uint8_t *p;
    uint8_t mask;
} seq_t;

#if defined(__GNUC__)
__attribute__((always_inline))
#endif
static inline uint8_t seq_bit(seq_t *c)
{
    uint8_t b = (uint8_t)((*c->p & c->mask) != 0u);
    c->mask = (uint8_t)(c->mask >> 1);
    if (!c->mask) {
        c->mask = 0x80u;
        c->p++;
    }
    return b;
}

/* n = 1..8 bits, MSB first. */
static uint8_t seq_bits(seq_t *c, uint8_t n)
{
    uint8_t v = 0;
    while (n--)
        v = (uint8_t)((uint8_t)(v << 1) | seq_bit(c));
    return v;
}

/* The bit position of the cursor: base + its bits from start (a loop of at most 7 for the bit). */
static uint32_t seq_pos(const seq_t *c, const uint8_t *start, uint32_t base)
{
    uint8_t off = 0, m;
    for (m = 0x80u; m != c->mask; m = (uint8_t)(m >> 1))
        off++;
    return base + 8u * (uint32_t)(uint16_t)(c->p - start) + off;
}

/* The group fields of an intra header into group_mask, FAP by FAP as they come (a field's first
 * bit is its group's first FAP): a byte of the mask is gathered LSB first in acc and stored
 * whole (issue 11: set_group_bits() and the field reads were 3,600 cycles of every frame). A zero
 * marker: PEPFAP_ERR_MARKER with the cursor just after it and the mask written up to the group
 * before, as decode_intra_header() leaves it. */
#if defined(__GNUC__)
__attribute__((noinline)) /* its cursor in registers (inlined into poll(), it lived on the stack) */
#endif
static pepfap_err_t seq_group_fields(core_t *dec, seq_t *c)
{
    const uint8_t *p = c->p;
    uint8_t *out = dec->group_mask, acc = 0, obit = 1u, g, first = 0, mask = c->mask, cur = *p;
    pepfap_err_t e = PEPFAP_OK;
#define SEQ_NEXT() /* the cursor to the next bit */                                                 \
    do {                                                                                           \
        mask = (uint8_t)(mask >> 1);                                                               \
        if (!mask) {                                                                               \
            mask = 0x80u;                                                                          \
            cur = *++p;                                                                            \
        }                                                                                          \
    } while (0)
    for (g = 1; g <= PEPFAP_NUM_FAP_GROUPS; g++) {
        uint8_t end = (uint8_t)fba_group_first(g), n = (uint8_t)(end - first), type;
        first = end;
        if (!(cur & mask)) {
            SEQ_NEXT();
            *out = (uint8_t)((*out & (uint8_t)(0u - obit)) | acc);
            e = PEPFAP_ERR_MARKER;
            break;
        }
        SEQ_NEXT();
        type = (uint8_t)((cur & mask) ? 2u : 0u);
        SEQ_NEXT();
        type = (uint8_t)(type | ((cur & mask) ? 1u : 0u));
        SEQ_NEXT();
        while (n--) {
            if (type == 3u)
                acc = (uint8_t)(acc | obit);
            else if (type != 0u) {
                if (cur & mask)
                    acc = (uint8_t)(acc | obit);
                SEQ_NEXT();
            }
            obit = (uint8_t)(obit << 1);
            if (!obit) {
                *out++ = acc;
                acc = 0;
                obit = 1u;
            }
        }
    }
#undef SEQ_NEXT
    if (e == PEPFAP_OK)
        *out = acc; /* FAPs 65..68; bits 4..7 of the last byte are 0 */
    c->p = p;
    c->mask = mask;
    return e;
}

/* The bits an intra FAP data header can take before its range tables: fap_quant, per group a
 * marker, the type and up to 16 mask bits, gender, coding_type and the four table flags. */
#define INTRA_HEADER_BITS_MAX (5u + PEPFAP_NUM_FAP_GROUPS * 19u + 6u)

/* decode_intra_header() up to the tables when all of it has arrived: the same fields, errors
 * and reader position, with cheaper reads (issue 11: the header's 45 calls of the bit reader
 * were 8,000 cycles of every frame). */
static pepfap_err_t intra_header_fast(core_t *dec, fba_bitr_t *r, frame_hdr_t *h)
{
    uint32_t base = r->pos & ~7u;
    const uint8_t *start = r->data + (base >> 3);
    seq_t c;
    uint8_t v;
    pepfap_err_t e;
    c.p = start;
    c.mask = PEPFAP_RD_U8(&bit_msb[r->pos & 7u]);
    dec->fap_quant = seq_bits(&c, 5);
    e = seq_group_fields(dec, &c);
    v = e == PEPFAP_OK ? seq_bits(&c, 2) : 0u; /* gender, coding_type */
    r->pos = seq_pos(&c, start, base);
    if (e != PEPFAP_OK)
        return e;
    dec->gender = (uint8_t)(v >> 1);
    if (v & 1u) /* coding_type 1: DCT, no syntax available (spec 10) */
        return PEPFAP_ERR_UNSUPPORTED;
    v = seq_bits(&c, 4);
    r->pos += 4u;
    h->table_at[RG_IMAX] = (uint16_t)((v >> 3) & 1u);
    h->table_at[RG_IMIN] = (uint16_t)((v >> 2) & 1u);
    h->table_at[RG_PMAX] = (uint16_t)((v >> 1) & 1u);
    h->table_at[RG_PMIN] = (uint16_t)(v & 1u);
    return PEPFAP_OK;
}

/* The FAP data header of an intra frame (spec 5.4), up to and including the range tables, which
 * are only checked and located here (they become the decoder's when the frame is accepted). */
static pepfap_err_t decode_intra_header(core_t *dec, fba_bitr_t *r, frame_hdr_t *h)
{
    unsigned g, k;
    pepfap_err_t e;
    if (r->pos <= r->end && r->end - r->pos >= INTRA_HEADER_BITS_MAX + 24u) {
        e = intra_header_fast(dec, r, h);
        return e != PEPFAP_OK ? e : check_tables(dec, r, h);
    }
    dec->fap_quant = (uint8_t)fba_bitr_bits(r, 5);
    for (g = 1; g <= PEPFAP_NUM_FAP_GROUPS; g++) {
        unsigned type;
        if (fba_bitr_bit(r) != 1u)
            return PEPFAP_ERR_MARKER;
        type = (unsigned)fba_bitr_bits(r, 2);
        set_group_bits(dec, g, type == 1u || type == 2u ? (uint16_t)fba_bitr_bits(r, fba_group_first(g) - fba_group_first(g - 1u))
                                                        : group_bits_of_type(type));
    }
    dec->gender = (uint8_t)fba_bitr_bit(r);
    if (fba_bitr_bit(r) != 0u) /* coding_type 1: DCT, no syntax available (spec 10) */
        return PEPFAP_ERR_UNSUPPORTED;
    for (k = 0; k < 4u; k++)
        h->table_at[k] = (uint16_t)fba_bitr_bit(r);
    return check_tables(dec, r, h);
}

/* CRC-16/CCITT-FALSE (the integrity field's, fba_crc16()) a byte at a time from a 256-entry
 * table: the receiver checks every frame's bytes (35 to 71 per frame on the demo link), and
 * fba_crc16()'s two nibble steps per byte (32 bytes of table, shared with the encoder, whose
 * flash is tight) took about 90 cycles a byte on AVR, this about 20 (512 bytes of flash, the
 * decoder's only). tests/test_fba_dec_fast.c checks it against a bitwise CRC. */
static const uint16_t crc_byte_tab[256] PEPFAP_FLASH = {
    0x0000, 0x1021, 0x2042, 0x3063, 0x4084, 0x50A5, 0x60C6, 0x70E7,
    0x8108, 0x9129, 0xA14A, 0xB16B, 0xC18C, 0xD1AD, 0xE1CE, 0xF1EF,
    0x1231, 0x0210, 0x3273, 0x2252, 0x52B5, 0x4294, 0x72F7, 0x62D6,
    0x9339, 0x8318, 0xB37B, 0xA35A, 0xD3BD, 0xC39C, 0xF3FF, 0xE3DE,
    0x2462, 0x3443, 0x0420, 0x1401, 0x64E6, 0x74C7, 0x44A4, 0x5485,
    0xA56A, 0xB54B, 0x8528, 0x9509, 0xE5EE, 0xF5CF, 0xC5AC, 0xD58D,
    0x3653, 0x2672, 0x1611, 0x0630, 0x76D7, 0x66F6, 0x5695, 0x46B4,
    0xB75B, 0xA77A, 0x9719, 0x8738, 0xF7DF, 0xE7FE, 0xD79D, 0xC7BC,
    0x48C4, 0x58E5, 0x6886, 0x78A7, 0x0840, 0x1861, 0x2802, 0x3823,
    0xC9CC, 0xD9ED, 0xE98E, 0xF9AF, 0x8948, 0x9969, 0xA90A, 0xB92B,
    0x5AF5, 0x4AD4, 0x7AB7, 0x6A96, 0x1A71, 0x0A50, 0x3A33, 0x2A12,
    0xDBFD, 0xCBDC, 0xFBBF, 0xEB9E, 0x9B79, 0x8B58, 0xBB3B, 0xAB1A,
    0x6CA6, 0x7C87, 0x4CE4, 0x5CC5, 0x2C22, 0x3C03, 0x0C60, 0x1C41,
    0xEDAE, 0xFD8F, 0xCDEC, 0xDDCD, 0xAD2A, 0xBD0B, 0x8D68, 0x9D49,
    0x7E97, 0x6EB6, 0x5ED5, 0x4EF4, 0x3E13, 0x2E32, 0x1E51, 0x0E70,
    0xFF9F, 0xEFBE, 0xDFDD, 0xCFFC, 0xBF1B, 0xAF3A, 0x9F59, 0x8F78,
    0x9188, 0x81A9, 0xB1CA, 0xA1EB, 0xD10C, 0xC12D, 0xF14E, 0xE16F,
    0x1080, 0x00A1, 0x30C2, 0x20E3, 0x5004, 0x4025, 0x7046, 0x6067,
    0x83B9, 0x9398, 0xA3FB, 0xB3DA, 0xC33D, 0xD31C, 0xE37F, 0xF35E,
    0x02B1, 0x1290, 0x22F3, 0x32D2, 0x4235, 0x5214, 0x6277, 0x7256,
    0xB5EA, 0xA5CB, 0x95A8, 0x8589, 0xF56E, 0xE54F, 0xD52C, 0xC50D,
    0x34E2, 0x24C3, 0x14A0, 0x0481, 0x7466, 0x6447, 0x5424, 0x4405,
    0xA7DB, 0xB7FA, 0x8799, 0x97B8, 0xE75F, 0xF77E, 0xC71D, 0xD73C,
    0x26D3, 0x36F2, 0x0691, 0x16B0, 0x6657, 0x7676, 0x4615, 0x5634,
    0xD94C, 0xC96D, 0xF90E, 0xE92F, 0x99C8, 0x89E9, 0xB98A, 0xA9AB,
    0x5844, 0x4865, 0x7806, 0x6827, 0x18C0, 0x08E1, 0x3882, 0x28A3,
    0xCB7D, 0xDB5C, 0xEB3F, 0xFB1E, 0x8BF9, 0x9BD8, 0xABBB, 0xBB9A,
    0x4A75, 0x5A54, 0x6A37, 0x7A16, 0x0AF1, 0x1AD0, 0x2AB3, 0x3A92,
    0xFD2E, 0xED0F, 0xDD6C, 0xCD4D, 0xBDAA, 0xAD8B, 0x9DE8, 0x8DC9,
    0x7C26, 0x6C07, 0x5C64, 0x4C45, 0x3CA2, 0x2C83, 0x1CE0, 0x0CC1,
    0xEF1F, 0xFF3E, 0xCF5D, 0xDF7C, 0xAF9B, 0xBFBA, 0x8FD9, 0x9FF8,
    0x6E17, 0x7E36, 0x4E55, 0x5E74, 0x2E93, 0x3EB2, 0x0ED1, 0x1EF0};

uint16_t fba_dec_crc16(uint16_t crc, const uint8_t *data, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++) {
        uint8_t k = (uint8_t)((uint8_t)(crc >> 8) ^ data[i]);
        crc = (uint16_t)((uint16_t)(crc << 8) ^ PEPFAP_RD_U16(&crc_byte_tab[k]));
    }
    return crc;
}

/* The integrity field of SPEC.md section 6, after the frame's last bit: '1' stuffing to the byte
 * boundary (a whole 0xFF when aligned), then the big-endian CRC-16/CCITT-FALSE of every byte from
 * the plane start code through the stuffing. */
static pepfap_err_t check_integrity(const core_t *dec, fba_bitr_t *r, uint32_t frame_start)
{
    unsigned n = 8u - (unsigned)(r->pos & 7u);
    uint32_t stuffing = fba_bitr_bits(r, n), sc_byte, crc_sent;
    uint16_t crc;
    crc_sent = fba_bitr_bits(r, 16);
    if (r->short_read)
        return PEPFAP_OK; /* the caller waits for the bytes */
    if (stuffing != (1u << n) - 1u || frame_start < 32u)
        return PEPFAP_ERR_INTEGRITY;
    sc_byte = (frame_start - 32u) >> 3;
    crc = fba_dec_crc16(FBA_CRC_INIT, dec->cfg.buf + sc_byte, (size_t)((r->pos - 16u) / 8u - sc_byte));
    return crc == crc_sent ? PEPFAP_OK : PEPFAP_ERR_INTEGRITY;
}

/* The frame header (spec 5.3): is_intra, the object mask, an intra frame's rate and time code,
 * the frames to skip. */
static pepfap_err_t decode_frame_header(fba_bitr_t *r, frame_hdr_t *h)
{
    unsigned mask;
    h->is_intra = (uint8_t)fba_bitr_bit(r);
    mask = (unsigned)fba_bitr_bits(r, 2);
    if (r->short_read)
        return PEPFAP_OK;
    if (mask == 0u)
        return PEPFAP_ERR_SYNTAX;
    if (mask != 1u) /* BAP data: not decoded, and its length is unknown */
        return PEPFAP_ERR_UNSUPPORTED;
    if (h->is_intra) {
        h->has_rate = (uint8_t)fba_bitr_bit(r);
        if (h->has_rate) {
            unsigned rate = (unsigned)fba_bitr_bits(r, 8);
            unsigned frac = (unsigned)fba_bitr_bits(r, 4);
            h->rate16 = (uint16_t)(rate * 16u + frac);
            h->rate_offset = (uint8_t)fba_bitr_bit(r);
        }
        h->has_time_code = (uint8_t)fba_bitr_bit(r);
        if (h->has_time_code) {
            uint32_t hh = fba_bitr_bits(r, 5), mm = fba_bitr_bits(r, 6), ss;
            if (fba_bitr_bit(r) != 1u && !r->short_read)
                return PEPFAP_ERR_MARKER;
            ss = fba_bitr_bits(r, 6);
            h->time_code_ms = (hh * 3600u + mm * 60u + ss) * 1000u;
        }
    }
    if (fba_bitr_bit(r)) { /* skip_frames: 4-bit chunks while the chunk is 15 */
        uint32_t chunk;
        do {
            chunk = fba_bitr_bits(r, 4);
            h->skip = (uint16_t)(h->skip + chunk > 65535u ? 65535u : h->skip + chunk);
        } while (chunk == 15u && !r->short_read);
    }
    return PEPFAP_OK;
}

/* One frame from r->pos (after any plane start code); resume: continue in its low-level
 * segment where the last attempt stopped. */
static pepfap_err_t decode_frame(core_t *dec, fba_bitr_t *r, frame_hdr_t *h, uint32_t frame_start,
                                int resume)
{
    pepfap_err_t e;
    if (resume)
        goto low_level;
    e = decode_frame_header(r, h);
    if (e != PEPFAP_OK || r->short_read)
        return e;
    if (!h->is_intra && !dec->have_intra)
        return PEPFAP_ERR_NO_INTRA;
    if (h->is_intra) {
        e = decode_intra_header(dec, r, h);
        if (e != PEPFAP_OK || r->short_read)
            return e;
    } else {
        rg_unpend(dec); /* the inter entries: written before anything reads them */
        if (!dec->models_bound) { /* uniform: nothing was updated since the intra frame */
            bind_models(dec);
            dec->models_bound = 1;
        }
        if (!dec->models_ok)
            return PEPFAP_ERR_BUF_SMALL;
    }
    if (fba_mask_bit(dec->group_mask, 0)) {
        e = decode_sub_segment(dec, r, h, FBA_SUB_VIS_SEL1, 3);
        if (e != PEPFAP_OK)
            return e;
    }
    if (fba_mask_bit(dec->group_mask, 1)) {
        e = decode_sub_segment(dec, r, h, FBA_SUB_EXP_SEL1, 4);
        if (e != PEPFAP_OK)
            return e;
    }
low_level:
    e = decode_ll_segment(dec, r, h, resume);
    if (e != PEPFAP_OK || r->short_read)
        return e;
    if (dec->cfg.flags & PEPFAP_FBADEC_INTEGRITY)
        e = check_integrity(dec, r, frame_start);
    return e;
}

/* ---- streaming ------------------------------------------------------------------------------- */

static void reset_stream_state(core_t *dec)
{
    dec->have_intra = 0;
    dec->part.resumable = 0;
    memset(dec->range, 0, sizeof dec->range);
    memset(dec->group_mask, 0, sizeof dec->group_mask);
    pepfap_fap_clear(dec->recon);
    memset(&dec->vis, 0, sizeof dec->vis);
    memset(&dec->expr, 0, sizeof dec->expr);
    dec->have_rate = 0;
    dec->rate16 = 30u * 16u;
    dec->rate_offset = 0;
    dec->time_ms = 0;
    dec->time_rem = 0;
    dec->number = 0;
    dec->emitted_any = 0;
}

static pepfap_err_t core_init(core_t *dec, const pepfap_fba_dec_config_t *cfg, const uint8_t *keep,
                              pepfap_fap_frame_t *recon, int16_t *level)
{
    memset(dec, 0, sizeof *dec);
    dec->cfg = *cfg;
    dec->recon = recon;
    dec->level = level;
    memcpy(dec->keep, keep, sizeof dec->keep);
    dec->keep[PEPFAP_MASK_BYTES - 1u] &= 0x0Fu; /* FAPs 1..68 */
    reset_stream_state(dec);
    dec->state = ST_CLEAN;
    return PEPFAP_OK;
}

/* PEPFAP_OK, or why cfg is refused: memory too small (one code on both sides: the encoder's
 * workspace, the decoder's model memory) or unknown flags. */
static pepfap_err_t cfg_check(const pepfap_fba_dec_config_t *cfg)
{
    if (cfg->buf_size < PEPFAP_FBADEC_MIN_BUF)
        return PEPFAP_ERR_BUF_SMALL;
    if (cfg->flags & ~(unsigned)(PEPFAP_FBADEC_INTEGRITY | PEPFAP_FBADEC_NO_LR))
        return PEPFAP_ERR_ARG;
    return PEPFAP_OK;
}

pepfap_err_t pepfap_fba_dec_init(pepfap_fba_dec_t *dec, const pepfap_fba_dec_config_t *cfg)
{
    static const uint8_t all[PEPFAP_MASK_BYTES] = {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0x0F};
    pepfap_err_t r;
    if (!dec || !cfg || !cfg->buf)
        return PEPFAP_ERR_NULL;
    r = cfg_check(cfg);
    if (r != PEPFAP_OK)
        return r;
    return core_init(&dec->core, cfg, all, &dec->recon, dec->level);
}

pepfap_err_t pepfap_fba_rx_init(pepfap_fba_rx_t *rx, const pepfap_fba_dec_config_t *cfg,
                                const uint8_t keep[PEPFAP_MASK_BYTES], pepfap_fap_frame_t *out)
{
    unsigned idx, k, n = 0;
    uint8_t want[PEPFAP_MASK_BYTES];
    pepfap_err_t err;
    if (!rx || !cfg || !cfg->buf || !keep || !out)
        return PEPFAP_ERR_NULL;
    memcpy(want, keep, sizeof want);
    /* With the left/right fill on, a kept FAP may take its partner's value: keep both. */
    for (k = 0; !(cfg->flags & PEPFAP_FBADEC_NO_LR) && k < PEPFAP_NUM_LR_PAIRS; k++) {
        unsigned l, r;
        if (pepfap_fap_lr_pair(k, &l, &r) == PEPFAP_OK && (fba_mask_bit(want, l - 1u) || fba_mask_bit(want, r - 1u))) {
            set_mask(want, l - 1u, 1);
            set_mask(want, r - 1u, 1);
        }
    }
    for (idx = FBA_FIRST_LL; idx < PEPFAP_NUM_FAPS; idx++)
        n += fba_mask_bit(want, idx);
    err = cfg_check(cfg);
    if (err != PEPFAP_OK)
        return err;
    if (n > PEPFAP_FBADEC_RX_KEEP_MAX)
        return PEPFAP_ERR_ARG;
    return core_init(&rx->core, cfg, want, out, rx->level);
}

/* Bytes before the current position that compaction must keep: the plane start code that the
 * hunt stopped after, in integrity streams (the CRC of SPEC.md 6 covers it). Any other start code of the
 * frame lies at or after the current position. */
static uint32_t compact_keep(const core_t *dec)
{
    return dec->after_plane_code && (dec->cfg.flags & PEPFAP_FBADEC_INTEGRITY) ? 4u : 0u;
}

/* The buffer is full and compaction cannot free a byte: the frame does not fit. */
static int buffer_stuck(const core_t *dec)
{
    return dec->fill == dec->cfg.buf_size && (dec->pos >> 3) <= compact_keep(dec);
}

/* Drops the bytes before the current position (they are parsed or skipped). */
static void compact(core_t *dec)
{
    uint32_t keep = compact_keep(dec);
    uint32_t drop = dec->pos >> 3;
    if (drop <= keep)
        return;
    drop -= keep;
    if (drop > dec->fill)
        drop = dec->fill;
    memmove(dec->cfg.buf, dec->cfg.buf + drop, (size_t)(dec->fill - drop));
    dec->fill = (uint16_t)(dec->fill - drop);
    dec->pos -= drop * 8u;
    if (dec->part.resumable) { /* the resume point lies at or after pos */
        dec->part.frame_start -= drop * 8u;
        dec->part.pos -= drop * 8u;
    }
}

static pepfap_err_t core_feed(core_t *dec, const uint8_t *data, size_t len, size_t *consumed)
{
    size_t room;
    if (!dec || !consumed || (!data && len))
        return PEPFAP_ERR_NULL;
    *consumed = 0;
    if (dec->finished || !dec->cfg.buf) /* finished, or never initialised (zeroed memory) */
        return PEPFAP_ERR_STATE;
    if (dec->fill == dec->cfg.buf_size)
        compact(dec);
    room = (size_t)(dec->cfg.buf_size - dec->fill);
    if (len < room)
        room = len;
    if (room) {
        memcpy(dec->cfg.buf + dec->fill, data, room);
        dec->fill = (uint16_t)(dec->fill + room);
        dec->stats.bytes_in += (uint32_t)room;
    }
    *consumed = room;
    return PEPFAP_OK;
}

static pepfap_err_t core_finish(core_t *dec)
{
    if (!dec)
        return PEPFAP_ERR_NULL;
    dec->finished = 1;
    return PEPFAP_OK;
}

static pepfap_err_t fail(core_t *dec, pepfap_err_t e, uint32_t hunt_from)
{
    dec->after_plane_code = 0;
    dec->part.resumable = 0;
    dec->stats.errors++;
    dec->stats.last_error = (int16_t)e;
    dec->have_intra = 0;
    dec->pending_resync = 1;
    dec->state = ST_HUNT;
    dec->pos = hunt_from & ~7u;
    return e;
}

/* Looks for a start code at byte positions from dec->pos: HUNT_SYNCED at an object start code,
 * or a plane start code followed by an intra frame; HUNT_END at an end code; HUNT_MORE when the
 * bytes fed so far hold neither. */
static hunt_t hunt(core_t *dec)
{
    const uint8_t *b = dec->cfg.buf;
    uint32_t i = (dec->pos + 7u) >> 3, start = i;
    hunt_t res = HUNT_MORE;
    for (; i + 4u <= dec->fill; i++) {
        uint8_t c;
        if (b[i] != 0u || b[i + 1u] != 0u || b[i + 2u] != 1u)
            continue;
        c = b[i + 3u];
        if (c == (SC_END & 0xFFu)) {
            dec->pos = (i + 4u) * 8u;
            dec->stats.end_codes++;
            reset_stream_state(dec);
            dec->state = ST_CLEAN;
            res = HUNT_END;
            break;
        }
        if (c == (SC_OBJECT & 0xFFu) || c == (SC_OBJECT_OLD & 0xFFu)) {
            if (dec->state != ST_CLEAN)
                reset_stream_state(dec);
            dec->pos = (i + 4u) * 8u;
            dec->state = ST_SYNCED;
            dec->after_plane_code = 0;
            res = HUNT_SYNCED;
            break;
        }
        if (c == (SC_PLANE & 0xFFu) || c == (SC_PLANE_OLD & 0xFFu)) {
            if (i + 5u > dec->fill)
                break; /* wait for the is_intra bit */
            if (b[i + 4u] & 0x80u) {
                dec->pos = (i + 4u) * 8u;
                dec->state = ST_SYNCED;
                dec->after_plane_code = 1;
                res = HUNT_SYNCED;
                break;
            }
        }
    }
    if (res == HUNT_MORE) {
        /* Keep the last 3 bytes: a start code may straddle the next piece. */
        if (dec->finished)
            i = dec->fill;
        else if (i + 4u > dec->fill)
            i = dec->fill > 3u ? (uint32_t)dec->fill - 3u : 0u;
        if (i < start)
            i = start;
        dec->pos = i * 8u;
    }
    if (i > start) /* the bytes before the start code (or before the kept tail) */
        dec->stats.bytes_skipped += i - start;
    return res;
}

/* (uint32_t)a * b. avr-gcc -Os, where it sees 16-bit operands widened inside 32-bit code (a
 * level times a step in new_value(), frames times the period in advance_time()), multiplies
 * with libgcc's 32 x 32 __mulsi3 (about 70 cycles); out of line the operands are 16-bit and it
 * calls __umulhisi3 (about 25: issue 11, the receiver's kept FAPs). */
#if defined(__GNUC__) && defined(__AVR__)
__attribute__((noinline))
#endif
static uint32_t mul16x16(uint16_t a, uint16_t b)
{
    return (uint32_t)a * b;
}

/* Time, frame number and frame rate of an accepted frame. */
static void advance_time(core_t *dec, const frame_hdr_t *h, pepfap_fba_dec_info_t *info)
{
    uint32_t skip = h->skip; /* saturated at 65535 */
    uint32_t frames = dec->emitted_any ? skip + 1u : skip;
    uint32_t rate16;
    if (h->has_rate) {
        dec->have_rate = 1;
        dec->rate16 = h->rate16;
        dec->rate_offset = h->rate_offset;
    }
    rate16 = dec->rate16 ? dec->rate16 : 30u * 16u;
    if (h->has_time_code) {
        dec->time_ms = h->time_code_ms;
        dec->time_rem = 0;
    } else {
        /* period = 16000 / rate16 ms (x 1001/1000 with frequency_offset), kept exact. */
        uint16_t per = (uint16_t)(dec->rate_offset ? 16016u : 16000u);
        uint32_t rem = dec->time_rem + (frames <= 0xFFFFu ? mul16x16((uint16_t)frames, per) : frames * per);
        if (rem <= 0xFFFFu) { /* the usual frames <= 3 (time_rem < rate16 < 2^12): a 16-bit
                                 division, a third of libgcc's 32-bit one on AVR */
            dec->time_ms += (uint32_t)((unsigned)(uint16_t)rem / (unsigned)(uint16_t)rate16); /* unsigned:
                                                                                 16-bit on AVR */
            dec->time_rem = (uint16_t)((unsigned)(uint16_t)rem % (unsigned)(uint16_t)rate16);
        } else {
            dec->time_ms += rem / rate16;
            dec->time_rem = (uint16_t)(rem % rate16);
        }
    }
    dec->number += frames;
    dec->emitted_any = 1;
    if (info) {
        info->time_ms = dec->time_ms;
        info->fps_milli = rate16 * 1000000u / (16u * (dec->rate_offset ? 1001u : 1000u));
        info->number = dec->number;
        info->skipped = (uint16_t)skip;
        info->is_intra = h->is_intra;
        info->fap_quant = dec->fap_quant;
        info->start_code = h->start_code;
        info->gender = dec->gender;
    }
}

/* a + b, saturating (never reached: held values are legal, |dequant| < 2^25). */
static int32_t add_sat32(int32_t a, int32_t b)
{
    if (b > 0 && a > 0x7FFFFFFFl - b)
        return 0x7FFFFFFFl;
    if (b < 0 && a < (-0x7FFFFFFFl - 1) - b)
        return -0x7FFFFFFFl - 1;
    return a + b;
}

/* The value of kept coded FAP idx in the frame being accepted, from its level: intra
 * dequant(q), inter the previous value + dequant(q) (spec 8: no clamping; the reference decoder
 * does none). */
static int32_t new_value(const core_t *dec, const frame_hdr_t *h, unsigned idx, int32_t q)
{
    uint32_t step = fba_step_ll(idx, dec->fap_quant), mag = q < 0 ? 0u - (uint32_t)q : (uint32_t)q;
    int32_t d;
    /* fba_dequant(q, step) for the levels a frame carries (|q| <= 1860 < 2^16) and steps below
     * 2^15: step 0 gives the level, else one 16 x 16-bit product (dequant_general()'s first case,
     * the same as its shift for step 2), with no calls (issue 11: 100 cycles per kept FAP) */
    if (step != 0u && step <= 0x7FFFu && mag <= 0xFFFFu) {
        uint32_t prod = mul16x16((uint16_t)mag, (uint16_t)step);
        d = q < 0 ? -(int32_t)prod : (int32_t)prod;
    } else {
        d = fba_dequant(q, step);
    }
    if (h->is_intra)
        return d;
    return add_sat32(dec->recon->value[idx], d);
}

/* Can the inter frame's values be legal? A reconstruction beyond legal_max() (a spliced or
 * damaged stream: prediction from another stream's values or fap_quant) cannot. Intra values are
 * checked as they are decoded; here only kept FAPs have values to check. */
/* The kept coded FAPs 3..68 of mask byte i (FAP 8i + 1 .. 8i + 8), as bits. */
static uint8_t kept_coded(const core_t *dec, unsigned i)
{
    uint8_t m = (uint8_t)(dec->group_mask[i] & dec->keep[i]);
    return i == 0u ? (uint8_t)(m & 0xFCu) : m; /* not FAP 1 / FAP 2 */
}

static int values_legal(const core_t *dec, const frame_hdr_t *h)
{
    unsigned i, idx, kept = 0;
    if (h->is_intra)
        return 1;
    for (i = 0; i < PEPFAP_MASK_BYTES; i++) {
        uint8_t m = kept_coded(dec, i), bit = 1u;
        for (idx = 8u * i; m; idx++, bit = (uint8_t)(bit << 1)) {
            int32_t v, lim;
            if (!(m & bit))
                continue;
            m = (uint8_t)(m & (uint8_t)~bit);
            v = new_value(dec, h, idx, dec->level[kept++]);
            lim = legal_max(idx);
            if (v > lim || v < -lim)
                return 0;
        }
    }
    return 1;
}

/* The values of an accepted frame, from the levels of its kept FAPs. */
static void commit_values(core_t *dec, const frame_hdr_t *h)
{
    unsigned i, idx, kept = 0;
    for (i = 0; i < PEPFAP_MASK_BYTES; i++) {
        uint8_t m = kept_coded(dec, i), bit = 1u;
        for (idx = 8u * i; m; idx++, bit = (uint8_t)(bit << 1)) {
            if (!(m & bit))
                continue;
            m = (uint8_t)(m & (uint8_t)~bit);
            dec->recon->value[idx] = new_value(dec, h, idx, dec->level[kept++]);
        }
    }
}

/* Are the bits [from, to) of the input buffer next_start_code stuffing (spec 5.2): a '0' and
 * then '1's up to the byte boundary, or the whole byte 0x7F when `from` is aligned? An empty
 * span (to <= from) counts as stuffing. to - from is at most 8. */
static int only_stuffing(const core_t *dec, uint32_t from, uint32_t to)
{
    fba_bitr_t r;
    unsigned n;
    if (to <= from)
        return 1;
    n = (unsigned)(to - from);
    fba_bitr_init(&r, dec->cfg.buf, dec->fill, from);
    return fba_bitr_bits(&r, n) == (1u << (n - 1u)) - 1u;
}

/* Could the bits [from, to) before a code be a frame the code hides (SPEC.md 2.4)? Such a frame
 * is a short inter frame (header 0 01) lying with at least one stuffing bit in one byte: at
 * least 7 bits. */
static int hidden_frame_header(const core_t *dec, uint32_t from, uint32_t to)
{
    fba_bitr_t r;
    if (to < from + 7u)
        return 0;
    fba_bitr_init(&r, dec->cfg.buf, dec->fill, from);
    return fba_bitr_bits(&r, 3) == 1u;
}

/* Does a byte-aligned start code we recognise begin in the frame's bytes, after its first byte
 * and at or before last_byte? Then the frame was cut short by the next start code (whatever it
 * parsed to), or it ran over one while misparsing damage.
 * A stream the reference decoder reads correctly does not emulate a start code inside a frame
 * (its arithmetic data has at most 22 zeros in a row; see SPEC.md for the one contrived
 * exception at a segment end), so this costs nothing on valid streams and keeps a damaged frame
 * from swallowing the start code the decoder must resume at. */
static int span_has_start_code(const core_t *dec, uint32_t from_bit, uint32_t last_byte)
{
    return fba_dec_has_start_code(dec->cfg.buf, dec->fill, (from_bit >> 3) + 1u, last_byte);
}

int fba_dec_has_start_code(const uint8_t *b, uint32_t fill, uint32_t i, uint32_t last)
{
    for (; i <= last && i + 4u <= fill; i++) {
        uint8_t c = b[i + 3u];
        if (b[i + 2u] > 1u) { /* no code begins at i, i + 1 or i + 2 (each needs a 0 or 1 there) */
            i += 2u;
            continue;
        }
        if (b[i] == 0u && b[i + 1u] == 0u && b[i + 2u] == 1u &&
            (c == 0xBAu || c == 0xBBu || c == 0xB1u || c == 0x01u || c == 0x03u))
            return 1;
    }
    return 0;
}

/* ---- poll(): the stages of one call ----------------------------------------------------------
 *
 *          init / end code / error
 *                  |
 *                  v                      no start code yet: NEED_INPUT (after finish(): END)
 *   +-----> [ HUNT ] ---------------------------------------------------------------------+
 *   |          | object start code, or plane start code + intra frame                    |
 *   |          v                                                                         |
 *   |     [ SYNCED ] 1. stage_boundary: where does the next frame start?                 |
 *   |          |       end code -> END (back to HUNT); bytes missing -> NEED_INPUT         |
 *   |          |       bits before a code that are not stuffing -> drop (TRUNCATED)        |
 *   |          v                                                                         |
 *   |        2. stage_resume: continue the last attempt of this frame (its low-level     |
 *   |          |       segment's resume point), or start it afresh                        |
 *   |          v                                                                         |
 *   |        3. decode_frame: header, FAP 1 / FAP 2, low-level segment, integrity field  |
 *   |          v                                                                         |
 *   |        4. stage_classify: bits missing -> NEED_INPUT (the next poll resumes);      |
 *   |          |       an error -> its name (a start code inside: TRUNCATED)             |
 *   |          v                                                                         |
 *   |        5. stage_framing: legal values, the frame ends where the framing says       |
 *   |          v                                                                         |
 *   |        6. stage_commit: models, values, ranges, output, time -> FRAME (SYNCED)     |
 *   |                                                                                    |
 *   +-- drop(): any failure returns the error (< 0); the decoder hunts from the frame  <-+
 *
 * Each stage returns an internal step_t: go on, wait for bytes, or return *res to the caller
 * (the public pepfap_err_t is only ever what poll() returns). */
typedef enum {
    STEP_NEXT = 0, /* go on with the next stage */
    STEP_MORE,     /* the bytes so far do not settle it: poll() says PEPFAP_NEED_INPUT */
    STEP_RETURN    /* poll() returns *res: an end code, or a dropped frame */
} step_t;

static step_t drop(core_t *dec, pepfap_err_t e, uint32_t hunt_from, pepfap_err_t *res)
{
    *res = fail(dec, e, hunt_from);
    return STEP_RETURN;
}

/* HUNT: look for the next object start code (or plane start code + intra frame). */
static step_t stage_sync(core_t *dec, pepfap_err_t *res)
{
    hunt_t hr;
    if (dec->state == ST_SYNCED)
        return STEP_NEXT;
    hr = hunt(dec);
    if (hr == HUNT_MORE && !dec->finished)
        return STEP_MORE;
    if (hr != HUNT_SYNCED) { /* an end code, or every byte used after finish() */
        *res = PEPFAP_END;
        return STEP_RETURN;
    }
    return STEP_NEXT;
}

/* 1. Where the next frame starts: after a plane start code (the hunt stopped there, or one
 * follows the next_start_code stuffing), or right here (an inter frame without one). */
static step_t stage_boundary(core_t *dec, fba_bitr_t *r, uint32_t *frame_start, int *start_code,
                             pepfap_err_t *res)
{
    /* nextbits_bytealigned(): 32 bits after the stuffing (spec 5.2). Integrity streams have no
     * stuffing between frames: the start code follows the CRC directly (SPEC.md 6). */
    int integrity = (dec->cfg.flags & PEPFAP_FBADEC_INTEGRITY) != 0, ok;
    uint32_t a = integrity ? dec->pos : fba_bitr_next_aligned(dec->pos), v;
    *frame_start = dec->pos;
    *start_code = 0;
    if (dec->after_plane_code) {
        *start_code = 1;
        return STEP_NEXT;
    }
    v = fba_bitr_peek32_at(r, a, &ok);
    if (!ok) {
        if (!dec->finished)
            return STEP_MORE;
        if (a >= r->end && only_stuffing(dec, dec->pos, r->end)) { /* nothing but stuffing left */
            dec->pos = (uint32_t)dec->fill * 8u;
            *res = PEPFAP_END;
            return STEP_RETURN;
        }
        /* else what is left is decoded as a frame (the end of the data is its end) */
        return integrity ? drop(dec, PEPFAP_ERR_TRUNCATED, (uint32_t)dec->fill * 8u, res) : STEP_NEXT;
    }
    if (!integrity && (v == SC_PLANE || v == SC_PLANE_OLD || v == SC_END) && !only_stuffing(dec, dec->pos, a))
        /* Bits before the code that are not next_start_code stuffing: a frame a decoder of the
         * standard cannot see, as nextbits_bytealigned() finds the code first (issue 18).
         * Counted as dropped; its update is lost, so resync at an intra frame. */
        return drop(dec, PEPFAP_ERR_TRUNCATED, a, res);
    if (v == SC_PLANE || v == SC_PLANE_OLD) {
        *frame_start = a + 32u;
        *start_code = 1;
    } else if (v == SC_END) {
        dec->pos = a + 32u;
        dec->stats.end_codes++;
        reset_stream_state(dec);
        dec->state = ST_CLEAN;
        *res = PEPFAP_END;
        return STEP_RETURN;
    } else if (integrity) { /* every integrity frame has its start code */
        return drop(dec, PEPFAP_ERR_INTEGRITY, dec->pos, res);
    }
    return STEP_NEXT;
}

/* 2. Continue the last attempt of this frame if it got into the low-level segment, else start
 * the frame afresh (from the held FAP 1 / FAP 2). Returns 1 to resume. */
static int stage_resume(core_t *dec, uint32_t frame_start, int start_code)
{
    frame_hdr_t *h = &dec->part;
    int resume = h->resumable && h->frame_start == frame_start;
    if (!resume) {
        memset(h, 0, sizeof *h);
        h->frame_start = frame_start;
        dec->wvis = dec->vis;
        dec->wexpr = dec->expr;
    }
    h->start_code = (uint8_t)start_code;
    return resume;
}

/* The buffer is full with a frame not complete yet: it can never be (PEPFAP_ERR_OVERFLOW). */
static step_t wait_or_overflow(core_t *dec, uint32_t frame_start, pepfap_err_t *res)
{
    if (buffer_stuck(dec))
        return drop(dec, PEPFAP_ERR_OVERFLOW, frame_start + 8u, res);
    return STEP_MORE;
}

/* 4. The attempt's outcome. Some bit was not there: before finish() the same frame is tried
 * again with more bytes (whatever error the missing bits caused is not real); after it, the
 * frame is cut short, unless only arithmetic look-ahead beyond the frame was missing.
 * A fixed field broken by the zeros of a start code that begins in the bytes read (or the
 * next byte) means the frame was cut short by that code: PEPFAP_ERR_TRUNCATED. Other errors
 * keep their names: a stuffing error looks exactly like the reference decoder's false
 * stuffing in the look-ahead (spec 14.6), and an unsupported or inter-before-intra frame
 * followed by a start code is just that. The check waits for the code's bytes, so that the
 * same input gives the same result however it is cut into pieces. An accepted frame must not
 * contain a start code at all (start codes after r->pos belong to what follows). */
static step_t stage_classify(core_t *dec, const fba_bitr_t *r, pepfap_err_t e, uint32_t frame_start,
                             pepfap_err_t *res)
{
    if (r->short_read) {
        if (!dec->finished)
            return wait_or_overflow(dec, frame_start, res);
        if (e != PEPFAP_OK || r->pos > r->end)
            return drop(dec, PEPFAP_ERR_TRUNCATED, (uint32_t)dec->fill * 8u, res);
    }
    if (e != PEPFAP_OK) {
        uint32_t last = (r->pos - 1u) >> 3;
        if (e == PEPFAP_ERR_MARKER || e == PEPFAP_ERR_SYNTAX) {
            if (last + 5u > dec->fill && !dec->finished && !buffer_stuck(dec))
                return STEP_MORE;
            if (span_has_start_code(dec, frame_start, last + 1u))
                e = PEPFAP_ERR_TRUNCATED;
        }
        return drop(dec, e, frame_start, res);
    }
    if ((r->pos >> 3) >= 4u && span_has_start_code(dec, frame_start, (r->pos >> 3) - 4u))
        return drop(dec, PEPFAP_ERR_TRUNCATED, frame_start, res);
    return STEP_NEXT;
}

/* 5. Values a legal stream can carry; without the integrity field, does the frame end where the
 * stream's framing says? If a start or end code follows at the next byte boundary, only
 * next_start_code stuffing may lie before it. Other bits there mean the frame was misread (a
 * flipped bit that changed its mask or symbols: it ended early, or ran into the stuffing),
 * unless they are a short inter frame that the code hides (SPEC.md 2.4: the next poll reports
 * that one as dropped). The check waits for the code's 32 bits, so that however the input is
 * cut the result is the same. */
static step_t stage_framing(core_t *dec, const fba_bitr_t *r, uint32_t frame_start, pepfap_err_t *res)
{
    uint32_t a, v;
    int ok;
    if (!values_legal(dec, &dec->part))
        return drop(dec, PEPFAP_ERR_VALUE, frame_start, res);
    if (dec->cfg.flags & PEPFAP_FBADEC_INTEGRITY)
        return STEP_NEXT;
    a = fba_bitr_next_aligned(r->pos);
    v = fba_bitr_peek32_at(r, a, &ok);
    if (!ok && !dec->finished)
        return wait_or_overflow(dec, frame_start, res);
    if (ok && (v == SC_PLANE || v == SC_PLANE_OLD || v == SC_END) && !only_stuffing(dec, r->pos, a) &&
        !hidden_frame_header(dec, r->pos, a))
        return drop(dec, PEPFAP_ERR_TRUNCATED, frame_start, res);
    /* nor may a start code begin before its end (it ran into the code: misread too); the bytes
     * of such a code have arrived, they lie before a + 32 */
    if (r->pos > 0u && span_has_start_code(dec, frame_start, (r->pos - 1u) >> 3))
        return drop(dec, PEPFAP_ERR_TRUNCATED, frame_start, res);
    return STEP_NEXT;
}

/* 6a. The sub-value models of an accepted inter frame (those of FAPs 3..68 are updated already). */
static void commit_sub_models(core_t *dec, const frame_hdr_t *h)
{
    uint32_t off = 0;
    unsigned k;
    for (k = 0; k < FBA_NUM_SUB; k++) {
        fba_model_t m;
        if (!fba_mask_bit(dec->group_mask, param_fap(k)))
            continue;
        m.cumul = dec->cfg.model_mem + off;
        m.n = (uint16_t)model_words(dec, k);
        off += m.n;
        fba_model_update(&m, h->sym[k]);
    }
}

/* 6b. The frame the decoder holds becomes the output: mask, left/right fill, FAP 1 / FAP 2. */
static void commit_output(core_t *dec, pepfap_fap_frame_t *frame)
{
    uint8_t *mask = dec->recon->mask;
    unsigned k;
    for (k = 0; k < PEPFAP_MASK_BYTES; k++) /* the pointer in a register (avr-gcc reloaded it) */
        mask[k] = (uint8_t)(dec->group_mask[k] & dec->keep[k]);
    /* MPEG-4 left/right fill (SPEC.md 11.1), on the frame the decoder holds: the filled side is
     * held like a decoded one. The receiver keeps both members of a pair (rx_init), so it fills
     * exactly as the full decoder does. */
    if (!(dec->cfg.flags & PEPFAP_FBADEC_NO_LR))
        (void)pepfap_fap_interpolate_lr(dec->recon);
    dec->vis = dec->wvis;
    dec->expr = dec->wexpr;
    /* The internal blend / intensities may reach B * fap_quant (up to 75); the output is 0..63. */
    dec->recon->viseme = dec->vis;
    dec->recon->expression = dec->expr;
    if (dec->recon->viseme.blend > 63u)
        dec->recon->viseme.blend = 63u;
    if (dec->recon->expression.intensity1 > 63u)
        dec->recon->expression.intensity1 = 63u;
    if (dec->recon->expression.intensity2 > 63u)
        dec->recon->expression.intensity2 = 63u;
    if (frame && frame != dec->recon)
        memcpy(frame, dec->recon, sizeof *frame);
}

/* 6. Accepted: everything the frame changes becomes the decoder's. */
static void stage_commit(core_t *dec, const fba_bitr_t *r, pepfap_fap_frame_t *frame,
                         pepfap_fba_dec_info_t *info, uint32_t prev_end)
{
    frame_hdr_t *h = &dec->part;
    dec->after_plane_code = 0;
    h->resumable = 0;
    if (!h->is_intra)
        commit_sub_models(dec, h);
    commit_values(dec, h);
    if (h->is_intra) {
        /* The inter models restart uniform at every intra frame (spec 7); they are laid out at
         * the first inter frame that needs them (an intra-only stream never pays for that). */
        dec->models_bound = 0;
        commit_ranges(dec, h);
        dec->have_intra = 1;
        dec->stats.intra_frames++;
        if (dec->pending_resync) {
            dec->pending_resync = 0;
            dec->stats.resyncs++;
        }
    }
    if (h->clamped)
        dec->stats.clamped++;
    commit_output(dec, frame);
    dec->stats.frames++;
    advance_time(dec, h, info);
    if (info)
        info->bits = r->pos - prev_end;
    dec->pos = r->pos;
}

static pepfap_err_t core_poll(core_t *dec, pepfap_fap_frame_t *frame, pepfap_fba_dec_info_t *info)
{
    fba_bitr_t r;
    uint32_t prev_end, frame_start = 0;
    pepfap_err_t res = PEPFAP_NEED_INPUT;
    int start_code = 0;
    step_t st;
    if (!dec->cfg.buf) /* never initialised (zeroed memory): init always sets buf */
        return PEPFAP_ERR_STATE;
    st = stage_sync(dec, &res);
    fba_bitr_init(&r, dec->cfg.buf, dec->fill, dec->pos);
    prev_end = dec->pos;
    if (st == STEP_NEXT)
        st = stage_boundary(dec, &r, &frame_start, &start_code, &res);
    if (st == STEP_NEXT) {
        int resume = stage_resume(dec, frame_start, start_code);
        r.pos = frame_start;
        st = stage_classify(dec, &r, decode_frame(dec, &r, &dec->part, frame_start, resume), frame_start, &res);
    }
    if (st == STEP_NEXT)
        st = stage_framing(dec, &r, frame_start, &res);
    if (st == STEP_NEXT) {
        stage_commit(dec, &r, frame, info, prev_end);
        return PEPFAP_FRAME;
    }
    return st == STEP_MORE ? PEPFAP_NEED_INPUT : res;
}

/* ---- the two configurations ------------------------------------------------------------------ */

pepfap_err_t pepfap_fba_dec_feed(pepfap_fba_dec_t *dec, const uint8_t *data, size_t len, size_t *consumed)
{
    if (!dec)
        return PEPFAP_ERR_NULL;
    return core_feed(&dec->core, data, len, consumed);
}

pepfap_err_t pepfap_fba_dec_poll(pepfap_fba_dec_t *dec, pepfap_fap_frame_t *frame, pepfap_fba_dec_info_t *info)
{
    if (!dec || !frame)
        return PEPFAP_ERR_NULL;
    return core_poll(&dec->core, frame, info);
}

pepfap_err_t pepfap_fba_dec_finish(pepfap_fba_dec_t *dec)
{
    return dec ? core_finish(&dec->core) : PEPFAP_ERR_NULL;
}

const pepfap_fba_dec_stats_t *pepfap_fba_dec_stats(const pepfap_fba_dec_t *dec)
{
    return dec ? &dec->core.stats : NULL;
}

pepfap_err_t pepfap_fba_rx_feed(pepfap_fba_rx_t *rx, const uint8_t *data, size_t len, size_t *consumed)
{
    if (!rx)
        return PEPFAP_ERR_NULL;
    return core_feed(&rx->core, data, len, consumed);
}

pepfap_err_t pepfap_fba_rx_poll(pepfap_fba_rx_t *rx, pepfap_fba_dec_info_t *info)
{
    if (!rx)
        return PEPFAP_ERR_NULL;
    return core_poll(&rx->core, NULL, info);
}

pepfap_err_t pepfap_fba_rx_finish(pepfap_fba_rx_t *rx)
{
    return rx ? core_finish(&rx->core) : PEPFAP_ERR_NULL;
}

const pepfap_fba_dec_stats_t *pepfap_fba_rx_stats(const pepfap_fba_rx_t *rx)
{
    return rx ? &rx->core.stats : NULL;
}
