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

static unsigned masked(const uint8_t *mask, unsigned i)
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

/* The group masks (spec 4): fap_mask_type 3 bits, then the mask of a type-1 group. */
static void write_masks(fba_bitw_t *w, const uint8_t *mask, unsigned alt_group)
{
    unsigned g, i = 0;
    for (g = 1; g <= PEPFAP_NUM_FAP_GROUPS; g++) {
        unsigned end = fba_group_first(g), n = end - i, set = 0, type;
        uint16_t bits = 0;
        for (; i < end; i++) { /* the group's bits, first FAP first, and how many are set */
            unsigned b = masked(mask, i);
            bits = (uint16_t)((unsigned)(bits << 1) | b);
            set += b;
        }
        type = set == 0u ? 0u : set == n ? 3u : 1u;
        if (g == alt_group && type != 1u) { /* type 1 with all 0s / all 1s (SPEC.md 7.1) */
            fba_bitw_raw_bits(w, 4u | 1u, 3);
            fba_bitw_raw_bits(w, bits, n);
            continue;
        }
        fba_bitw_raw_bits(w, 4u | type, 3);
        if (type == 1u)
            fba_bitw_raw_bits(w, bits, n);
    }
}

/* One intra range table (spec 5.5): a marker before every fourth FAP of a group, masked or not,
 * and the 5-bit code of each masked one; every masked FAP is one of the profile's. */
static void write_table(fba_bitw_t *w, const pepfap_fba_link_t *lk, const uint8_t *mask, int is_max)
{
    const pepfap_link_fap_t *t = lk->cfg.profile->fap;
    unsigned i, j = 0, g = 2, s = 0;
    for (i = FBA_FIRST_LL; i < PEPFAP_NUM_FAPS; i++) {
        if (i == fba_group_first(g - 1u)) {
            j = 0;
            g++;
        }
        if (j % 4u == 0u)
            fba_bitw_raw(w, 1u);
        if (masked(mask, i)) {
            while (PEPFAP_RD_U8(&pepfap_tab_link_index[s]) != i) /* the slot of FAP i */
                s++;
            fba_bitw_raw_bits(w, is_max ? PEPFAP_RD_U8(&t[s].vmax) : PEPFAP_RD_U8(&t[s].vmin), 5);
        }
        j++;
    }
}

/* fba_enc.c write_preamble() + write_intra_header() for an intra frame of this link. */
static void write_preamble(const pepfap_fba_link_t *lk, const uint8_t *mask, const link_plan_t *p,
                           fba_bitw_t *w)
{
    int tables = tables_due(lk), send = tables && PEPFAP_RD_U8(&lk->cfg.profile->fitted);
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
    fba_bitw_raw_bits(w, 4u | FBA_PARAMSET_FAP, 3); /* is_intra 1, fba_object_mask */
    if (lk->cfg.table_period == 0u || tables) /* is_frame_rate 1, rate, seconds 0, offset 0 */
        fba_bitw_raw_bits(w, (1u << 13) | (unsigned)lk->cfg.frame_rate << 5, 14);
    else
        fba_bitw_raw(w, 0u);
    fba_bitw_raw_bits(w, fap_quant(lk), 7); /* is_time_code 0, skip_frames 0, fap_quant */
    write_masks(w, mask, p->alt_group);
    fba_bitw_raw_bits(w, 0u, 2); /* suggested_gender, coding_type: predictive */
    fba_bitw_raw_bits(w, send ? 0xCu : 0u, 4); /* send I max, I min; never the inter tables */
    if (send) {
        write_table(w, lk, mask, 1);
        write_table(w, lk, mask, 0);
    }
}

/* The level of value x for FAP slot t (clamped to its range first: *clamped), as fba_enc.c
 * code_ll_intra(): quant() of a power-of-two step 2^k is a shift, round half up on the
 * magnitude and exactly half a step to 0 (spec 8.3); nudge added after. Clamping the level
 * instead of the value gives the same level (quant() is monotone and exact on multiples of the
 * step), but the value is compared with the range in FAP units so that *clamped is the general
 * encoder's. Returns 0 when the nudge leaves the range. */
static int fap_level(const pepfap_link_fap_t *t, int32_t x, int nudge, uint16_t *sym, uint8_t *clamped)
{
    int16_t min = pepfap_rd_i16(&t->min);
    uint16_t n = (uint16_t)(PEPFAP_RD_U16(&t->nsh) & 0x0FFFu);
    uint8_t k = PEPFAP_RD_U8(&t->shift);
    int16_t max = (int16_t)(min + (int16_t)(n - 1u)), level;
    /* |min|, |max| <= 1860 and the step 2^k <= 2^10: products exact in int32 */
    int32_t lo = (int32_t)min * (int16_t)(1u << k), hi = (int32_t)max * (int16_t)(1u << k);
    uint32_t mag;
    if (x < lo || x > hi) {
        *clamped = 1;
        x = x < lo ? lo : hi;
    }
    mag = x < 0 ? 0u - (uint32_t)x : (uint32_t)x; /* <= 1860 * 2^k */
    if (k != 0u) {
        uint32_t half = (uint32_t)1u << (k - 1u);
        mag = mag <= half ? 0u : (mag + half) >> k;
    }
    level = (int16_t)(x < 0 ? -(int16_t)mag : (int16_t)mag);
    level = (int16_t)(level + nudge);
    if (level < min || level > max)
        return 0;
    *sym = (uint16_t)(level - min);
    return 1;
}

/* The low-level segment: every masked FAP's uniform symbol, the flush. Returns the clamped
 * count, or -1 when the plan's nudge is not possible. */
static int write_segment(const pepfap_fba_link_t *lk, const pepfap_fap_frame_t *f, const link_plan_t *p,
                         fba_bitw_t *w)
{
    const pepfap_link_fap_t *t = lk->cfg.profile->fap;
    unsigned s, first = NFAPS, last = NFAPS, nudged;
    int clamped = 0;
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
    fba_arith_enc_start(&ae, w);
    for (s = 0; s < NFAPS; s++, t++) {
        unsigned i = PEPFAP_RD_U8(&pepfap_tab_link_index[s]);
        uint16_t sym;
        uint8_t c = 0;
        if (!masked(f->mask, i))
            continue;
        if (!fap_level(t, f->value[i], p->nudging && s == nudged ? p->nudge : 0, &sym, &c))
            return -1;
        clamped += c;
        fba_arith_enc_uniform(&ae, w, PEPFAP_RD_U16(&t->nsh), PEPFAP_RD_U16(&t->inv), sym);
    }
    fba_arith_enc_flush(&ae, w, SEG_LOW_LEVEL);
    return clamped;
}

/* One pass: the whole frame into w. Returns the clamped count or -1 (write_segment()); *emul:
 * a start-code emulation up to the end of the segment (the integrity field is not checked, as
 * in fba_enc.c encode_pass()). */
static int link_pass(const pepfap_fba_link_t *lk, const pepfap_fap_frame_t *f, const link_plan_t *p,
                     fba_bitw_t *w, uint8_t *out, size_t cap, uint8_t *emul)
{
    int r;
    fba_bitw_init(w, out, cap, lk->acc, lk->nacc, lk->watch);
    write_preamble(lk, f->mask, p, w);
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
