/* SPDX-License-Identifier: Zlib */
/* MPEG-4 FBA FAP encoder, predictive mode (spec 5.x; our subset and choices: SPEC.md).
 *
 * A frame is written by one "pass" over the syntax that never changes the encoder's state; only
 * after a pass succeeded (fits, no false-stuffing hazard) does apply_frame() commit it: models,
 * reconstruction, counters. So a failed or sizing call leaves everything as it was. */
#include "fba_internal.h"
#include "pepfap_tables.h"

/* PEPFAP_FBA_ENC_INTRA_ONLY (include/pepfap_fba_enc.h): HAVE_INTER 0 leaves the INTER profile out;
 * every `if (HAVE_INTER ...)` below is then a constant the compiler drops with its code. */
#ifndef PEPFAP_FBA_ENC_INTRA_ONLY
#define PEPFAP_FBA_ENC_INTRA_ONLY 0
#endif
#define HAVE_INTER (!PEPFAP_FBA_ENC_INTRA_ONLY)

/* enc->state bits */
#define ST_STARTED 0x01u    /* object start code written */
#define ST_HAVE_INTRA 0x02u /* an intra frame has been written: inter frames may follow */
#define ST_ENDED 0x04u
#define ST_WANT_INTRA 0x08u
#define ST_HAVE_TABLES 0x10u /* a frame with the range tables has been written (cfg.table_period) */

/* Workspace layout (uint16_t words), INTER profile. */
/* Two words per FAP index: the reconstruction in levels (recon / step, or recon for step 0), then
 * that of the frame being written. A reconstruction is always a whole number of steps (intra:
 * level * step; inter: previous + level * step) and lies in the intra range, |levels| <= 1860,
 * so one int16 holds it exactly. encode_pass() leaves the new one in the second word (only when
 * it writes output, never when sizing), and apply_frame() takes it from there instead of coding
 * every FAP a second time. */
#define WS_RECON 0u
#define WS_RECON_NEXT 1u
#define WS_SUB (2u * PEPFAP_NUM_FAPS)        /* sub-value reconstructions, 7 words */
#define WS_MODELS (WS_SUB + (unsigned)FBA_NUM_SUB) /* inter models, in coding order */

/* Segment tags for the false-stuffing check. */
#define SEG_VISEME 0u
#define SEG_EXPRESSION 1u
#define SEG_LOW_LEVEL 2u
#define SEG_NONE 3u

#define MAX_ATTEMPTS 24u

typedef struct {
    uint8_t intra;
    uint8_t start_code;
    uint8_t nudge_seg;   /* SEG_* whose last symbol is moved, SEG_NONE for none */
    int8_t nudge;        /* levels added to that symbol */
    uint8_t nudge_first; /* 1: the nudge moves the segment's first symbol instead (SPEC.md 7.1) */
    uint8_t alt_group;   /* intra: group (1..10) whose mask goes in its other legal form, 0: none */
    uint8_t natural_intra; /* intra for the reasons of SPEC.md 3.1 before any forcing */
} plan_t;

/* One coded parameter's symbol and what it reconstructs to. */
typedef struct {
    int32_t recon;  /* new reconstruction (FAP units, or sub-value units) */
    int16_t level;  /* the level coded (symbol + min) */
    uint16_t symbol;
    uint16_t n;     /* symbols of its model */
    uint8_t clamped;
    uint8_t ok;     /* 0: does not fit the inter range (escape to intra), or a nudge left it */
} coded_t;

/* ---- small helpers ------------------------------------------------------------------------- */
static int mask_equal(const uint8_t *a, const uint8_t *b)
{
    unsigned k;
    for (k = 0; k < PEPFAP_MASK_BYTES; k++)
        if (a[k] != b[k])
            return 0;
    return 1;
}

/* Range codes (5-bit v) of low-level FAP index i. */
static unsigned range_v(const pepfap_fba_config_t *cfg, unsigned i, int inter, int is_max)
{
    if (cfg->ranges) {
        if (inter)
            return is_max ? cfg->ranges->inter_max[i] : cfg->ranges->inter_min[i];
        return is_max ? cfg->ranges->intra_max[i] : cfg->ranges->intra_min[i];
    }
    if (inter && cfg->profile == PEPFAP_FBA_INTER)
        return cfg->inter_range ? cfg->inter_range : 1u; /* SPEC.md 4.1: built-in inter range */
    return fba_default_range_v(i, inter);
}

static void ll_range(const pepfap_fba_config_t *cfg, unsigned i, int inter, int16_t *min,
                     int16_t *max)
{
    *max = fba_range_levels(range_v(cfg, i, inter, 1), cfg->fap_quant);
    /* without a table both codes are the same: no second look-up (perf) */
    *min = (int16_t)-(cfg->ranges ? fba_range_levels(range_v(cfg, i, inter, 0), cfg->fap_quant) : *max);
}

static uint16_t range_n(int16_t min, int16_t max)
{
    return (uint16_t)((int32_t)max - (int32_t)min + 1);
}

/* The raw value of sub-value `sub` in a frame, as an int32. */
static int32_t sub_value(const pepfap_fap_frame_t *f, unsigned sub)
{
    switch (sub) {
    case FBA_SUB_VIS_SEL1: return f->viseme.select1;
    case FBA_SUB_VIS_SEL2: return f->viseme.select2;
    case FBA_SUB_VIS_BLEND: return f->viseme.blend;
    case FBA_SUB_EXP_SEL1: return f->expression.select1;
    case FBA_SUB_EXP_INT1: return f->expression.intensity1;
    case FBA_SUB_EXP_SEL2: return f->expression.select2;
    default: return f->expression.intensity2;
    }
}

static int has_viseme(const uint8_t *mask)
{
    return (int)fba_mask_bit(mask, 0);
}
static int has_expression(const uint8_t *mask)
{
    return (int)fba_mask_bit(mask, 1);
}

/* Index of the last masked low-level FAP, or 0 if none. */
static unsigned last_ll(const uint8_t *mask)
{
    unsigned i;
    for (i = PEPFAP_NUM_FAPS; i-- > FBA_FIRST_LL;) /* from the top: usually a few steps */
        if (fba_mask_bit(mask, i))
            return i;
    return 0;
}

/* The mask bit after `bit` (a one-bit byte mask) while walking a mask upwards: the hot loops
 * walk the mask with it instead of fba_mask_bit()'s variable shift (a loop on AVR). */
static unsigned next_mask_bit(unsigned bit)
{
    return bit == 0x80u ? 1u : bit << 1;
}

/* ---- symbols --------------------------------------------------------------------------------- */
/* Symbol of a value with step `step` and symbol range [min, max] in levels, intra or inter
 * (prev = previous reconstruction). The value is first clamped to [vlo, vhi]; the
 * reconstruction must stay in [rlo, rhi] (only a nudge can break that). */
typedef struct {
    int32_t vlo, vhi, rlo, rhi;
} bounds_t;

static void code_value(int32_t value, int32_t prev, uint32_t step, int16_t min, int16_t max,
                       const bounds_t *b, int inter, int nudge, coded_t *c)
{
    int32_t target, level;
    c->clamped = 0;
    c->ok = 1;
    c->n = range_n(min, max);
    target = fba_clamp32(value, b->vlo, b->vhi, &c->clamped);
    /* Intra (the sub-values of intra frames: 0 <= target <= 63, step = fap_quant <= 31) in the
     * 16-bit forms: fba_quant_small() gives fba_quant() for |x| <= 4095 * step, and level * step
     * <= 63 * 31 is fba_dequant() without its saturation (step 0: the level). A firmware built
     * PEPFAP_FBA_ENC_INTRA_ONLY then links neither fba_quant() nor fba_dequant() (flash). */
    if (!HAVE_INTER || !inter)
        level = fba_quant_small(target, (uint16_t)step) + nudge;
    else
        level = fba_quant(target - prev, step) + nudge;
    if (level < min || level > max) {
        c->ok = 0; /* inter: escape to intra; with a nudge: that nudge is not possible */
        level = level < min ? min : max;
    }
    c->symbol = (uint16_t)(level - min);
    c->level = (int16_t)level;
    if (!HAVE_INTER || !inter) /* 0 <= level <= 63 here */
        c->recon = (int32_t)((int16_t)level * (int16_t)(step ? step : 1u));
    else
        c->recon = prev + fba_dequant(level, step);
    if (c->recon < b->rlo || c->recon > b->rhi)
        c->ok = 0;
}

/* Step of low-level FAP index i (2..67): fba_step_ll(), in 16 bits (qp <= 512, fap_quant <= 31:
 * at most 15872), with no product for the usual fap_quant 1. */
static uint16_t ll_step(unsigned i, unsigned fap_quant)
{
    uint16_t qp = PEPFAP_RD_U16(&pepfap_tab_fap_qp[i]);
    return fap_quant == 1u ? qp : (uint16_t)(qp * (uint16_t)fap_quant);
}

/* level * unit for |level| <= 1860 and unit <= 15872: exact in int32, a 16 x 16 bit product
 * (avr-gcc calls __mulsi3 for a 32-bit one) */
static int32_t mul_levels(int16_t level, uint16_t unit)
{
    return (int32_t)level * (int16_t)unit;
}

/* Intra range [*min, *max] of low-level FAP index i: from the speed table's symbol count when
 * there is one (the built-in ranges are symmetric, n = 2 max + 1; a table's minimum is one look-up),
 * else derived. */
static void intra_range(const pepfap_fba_enc_t *enc, unsigned i, int16_t *min, int16_t *max)
{
    uint16_t n;
    if (!enc->table) {
        ll_range(&enc->cfg, i, 0, min, max);
        return;
    }
    n = (uint16_t)(enc->table[i - FBA_FIRST_LL].nsh & 0x0FFFu);
    if (enc->cfg.ranges)
        *min = (int16_t)-fba_range_levels(enc->cfg.ranges->intra_min[i], enc->cfg.fap_quant);
    else
        *min = (int16_t)-(int16_t)(n >> 1);
    *max = (int16_t)(*min + (int16_t)(n - 1u));
}

/* Intra coding of low-level FAP index i: what code_value() gives for inter = 0, with the 16-bit
 * operands of the intra case (perf). The clamp to
 * [min * unit, max * unit] comes first, so |x| <= 1860 * step: fba_quant_small() applies; a
 * level in [min, max] reconstructs inside the range, so only a nudge can fail. */
static void code_ll_intra(const pepfap_fba_enc_t *enc, const pepfap_fap_frame_t *f, unsigned i,
                          int nudge, coded_t *c)
{
    uint16_t step = ll_step(i, enc->cfg.fap_quant);
    int16_t min, max, level;
    int32_t x = f->value[i], lo, hi;
    intra_range(enc, i, &min, &max);
    lo = min;
    hi = max;
    c->clamped = 0;
    c->ok = 1;
    c->n = range_n(min, max);
    if (step > 1u) {
        lo = mul_levels(min, step);
        hi = mul_levels(max, step);
    }
    if (x < lo) {
        x = lo;
        c->clamped = 1;
    } else if (x > hi) {
        x = hi;
        c->clamped = 1;
    }
    level = (int16_t)(fba_quant_small(x, step) + nudge);
    if (level < min || level > max) {
        c->ok = 0; /* that nudge is not possible */
        level = level < min ? min : max;
    }
    c->symbol = (uint16_t)(level - min);
    c->level = level;
    c->recon = 0; /* not read for low-level FAPs: *next (code_ll()) carries the reconstruction */
}

/* State of the inter low-level symbols of one segment (write_ll_segment()), found with the
 * first symbol and kept for the rest (issue 11: per FAP it was derived again every frame). */
typedef struct {
    fba_recip_t rc;     /* the reciprocal of the models' total: they all share it (fba_arith_enc_adaptive) */
    int16_t min, max;   /* the inter range, when every FAP has the same (no range tables) */
    uint8_t have_range;
    uint8_t clamped;    /* values clamped so far (code_ll()) */
} inter_seg_t;

/* Forced inlining of the per-FAP steps of the INTER profile's loops (issue 11): out of line,
 * each call is a prologue and epilogue of register pushes (AVR), more than the step itself. */
#if defined(__GNUC__)
#define ENC_INLINE static inline __attribute__((always_inline))
#else
#define ENC_INLINE static inline
#endif

/* Inter range [*min, *max] of low-level FAP index i. Without range tables every FAP has the
 * same (the built-in inter range, SPEC.md 4.1): derived once per segment (seg not NULL). */
ENC_INLINE void inter_range(const pepfap_fba_enc_t *enc, unsigned i, inter_seg_t *seg, int16_t *min,
                        int16_t *max)
{
    if (seg == NULL || enc->cfg.ranges != NULL) {
        ll_range(&enc->cfg, i, 1, min, max);
        return;
    }
    if (!seg->have_range) {
        ll_range(&enc->cfg, i, 1, &seg->min, &seg->max);
        seg->have_range = 1;
    }
    *min = seg->min;
    *max = seg->max;
}

/* quant(x - prev * step, step) for a value x clamped to the intra range in FAP units (|x| <=
 * 1860 step) and prev_small (|prev| <= 1860), so that |x - prev * step| <= 3720 step: in 16
 * bits for steps 0 .. 2, by fba_quant_small() above; the general quantiser otherwise. */
static int32_t inter_level(int32_t x, int16_t prev, uint16_t step, int prev_small)
{
    if (step <= 1u) /* step 0 or 1: a level is a FAP unit, quant() is the identity */
        return x - prev;
    if (!prev_small) /* not reached: reconstructions lie in the intra range */
        return fba_quant(x - (int32_t)prev * (int32_t)step, step);
    if (step == 2u) {
        /* quant(v, 2) in 16 bits (|v| <= 7440): round half up on the magnitude, 1 to 0, as
         * fba_quant() (fba_quant.c) does it for step 2 */
        int16_t v = (int16_t)((int16_t)x - (int16_t)(prev * 2));
        uint16_t mag = (uint16_t)(v < 0 ? -v : v);
        mag = mag <= 1u ? 0u : (uint16_t)((uint16_t)(mag + 1u) >> 1);
        return v < 0 ? -(int32_t)mag : (int32_t)mag;
    }
    return fba_quant_small(x - mul_levels(prev, step), step);
}

/* The speed table when inter_bounds() may read the intra ranges from it (no FREE_INTER, no
 * range tables), else NULL. */
static const pepfap_fba_enc_fap_t *bounds_table(const pepfap_fba_enc_t *enc)
{
    if ((enc->cfg.flags & PEPFAP_FBA_FREE_INTER) || enc->cfg.ranges)
        return NULL;
    return enc->table;
}

/* The intra range [*imin, *imax] that bounds the inter coding of low-level FAP index i. With
 * tab (the speed table, no range tables: the usual setup) one look-up, inlined: the built-in
 * ranges are symmetric, n = 2 max + 1 (intra_range()). */
ENC_INLINE void inter_bounds(const pepfap_fba_enc_t *enc, const pepfap_fba_enc_fap_t *tab,
                             unsigned i, int16_t *imin, int16_t *imax)
{
    if (tab) { /* the caller's bounds_table(): found once per segment */
        uint16_t n = (uint16_t)(tab[i - FBA_FIRST_LL].nsh & 0x0FFFu);
        *imin = (int16_t)-(int16_t)(n >> 1);
        *imax = (int16_t)(*imin + (int16_t)(n - 1u));
    } else if (enc->cfg.flags & PEPFAP_FBA_FREE_INTER) { /* the widest range bounds them */
        *imax = fba_range_levels(FBA_RANGE_V_MAX, enc->cfg.fap_quant);
        *imin = (int16_t)-*imax;
    } else {
        intra_range(enc, i, imin, imax);
    }
}

/* Inter coding of low-level FAP index i with value x: *sym = its symbol, *next = the new
 * reconstruction in levels (see WS_RECON); returns 0 where the difference does not fit the
 * inter range (escape to intra) or a nudge is not possible. What code_value() gives for inter
 * with prev = prev_levels * unit and the intra range's bounds in FAP units, in levels: a
 * reconstruction (prev_levels + level) * unit lies in [imin * unit, imax * unit] exactly when
 * prev_levels + level lies in [imin, imax], and the difference to quantise is below
 * (1860 + 1860) * step, so fba_quant_small() applies (perf: 16-bit work, no general division).
 * Results in registers, not a coded_t in memory (issue 11: every store is a cycle per byte). */
ENC_INLINE int code_ll(const pepfap_fba_enc_t *enc, const pepfap_fba_enc_fap_t *tab, int32_t x, unsigned i, int nudge, int16_t min,
                   int16_t max, inter_seg_t *seg, uint16_t *sym, int16_t *next)
{
    int16_t imin, imax, level;
    int16_t prev = pepfap_i16_from_u16(enc->work[WS_RECON + 2u * i]);
    uint16_t step = ll_step(i, enc->cfg.fap_quant);
    int32_t lo, hi, d;
    /* a reconstruction lies in the intra range, |prev| <= 1860: the 16-bit paths below rely
     * on it, the general ones (never taken) do not */
    int prev_small = prev >= -(int16_t)FBA_MODEL_MAX_SYMBOLS / 2 && prev <= (int16_t)FBA_MODEL_MAX_SYMBOLS / 2;
    inter_bounds(enc, tab, i, &imin, &imax);
    lo = imin;
    hi = imax;
    if (step == 2u) { /* the usual step above 1 (qp 2): a 16-bit doubling, |2 imin| <= 3720 */
        lo = (int16_t)(imin * 2);
        hi = (int16_t)(imax * 2);
    } else if (step > 1u) { /* |imin|, |imax| <= 1860 and step <= 15872: exact in int32 */
        lo = mul_levels(imin, step);
        hi = mul_levels(imax, step);
    }
    if (x < lo) {
        x = lo;
        seg->clamped++;
    } else if (x > hi) {
        x = hi;
        seg->clamped++;
    }
    d = inter_level(x, prev, step, prev_small);
    if (prev_small) { /* always: |d| <= 3720 + 1 (the clamp above), so 16-bit work */
        level = (int16_t)((int16_t)d + nudge);
        if (level < min || level > max)
            return 0; /* escape to intra; with a nudge: that nudge is not possible */
        if ((int16_t)(prev + level) < imin || (int16_t)(prev + level) > imax)
            return 0; /* |prev + level| <= 1860 + 3723 */
    } else {
        d += nudge;
        if (d < min || d > max)
            return 0;
        level = (int16_t)d;
        if ((int32_t)prev + level < imin || (int32_t)prev + level > imax)
            return 0;
    }
    *sym = (uint16_t)(level - min);
    /* |prev + level| <= 1860 (the reconstruction is in the intra range) */
    *next = (int16_t)(prev + level);
    return 1;
}

static void code_sub(const pepfap_fba_enc_t *enc, const pepfap_fap_frame_t *f, unsigned sub,
                     int inter, int nudge, coded_t *c)
{
    int16_t imin, imax, min, max;
    uint32_t step = fba_step_sub(sub, enc->cfg.fap_quant);
    int32_t prev = 0;
    bounds_t b;
    fba_sub_range(sub, enc->cfg.fap_quant, 0, &imin, &imax);
    if (inter) {
        fba_sub_range(sub, enc->cfg.fap_quant, 1, &min, &max);
        prev = (int32_t)enc->work[WS_SUB + sub];
    } else {
        min = imin;
        max = imax;
    }
    b.vlo = b.rlo = 0;
    if (step == 0u) { /* selects, and lossless blends: the level is the value */
        b.vhi = b.rhi = imax;
    } else { /* blend / intensity: a value is at most 63; its reconstruction up to B * step */
        b.vhi = (int32_t)FBA_SUB_VALUE_MAX;
        b.rhi = (int32_t)imax * (int32_t)step;
    }
    code_value(sub_value(f, sub), prev, step, min, max, &b, inter, nudge, c);
}

/* Words of the inter models for a mask. */
static size_t model_words(const pepfap_fba_config_t *cfg, const uint8_t *mask)
{
    size_t words = 0;
    unsigned i, sub;
    int16_t min, max;
    for (sub = 0; sub < FBA_NUM_SUB; sub++) {
        if ((sub < FBA_SUB_EXP_SEL1 && has_viseme(mask)) ||
            (sub >= FBA_SUB_EXP_SEL1 && has_expression(mask))) {
            fba_sub_range(sub, cfg->fap_quant, 1, &min, &max);
            words += range_n(min, max);
        }
    }
    for (i = FBA_FIRST_LL; i < PEPFAP_NUM_FAPS; i++)
        if (fba_mask_bit(mask, i)) {
            ll_range(cfg, i, 1, &min, &max);
            words += range_n(min, max);
        }
    return words;
}

/* ---- configuration ------------------------------------------------------------------------- */
void pepfap_fba_config_default(pepfap_fba_config_t *cfg)
{
    if (!cfg)
        return;
    cfg->profile = PEPFAP_FBA_INTER;
    cfg->fap_quant = 1;
    cfg->frame_rate = 25;
    cfg->flags = PEPFAP_FBA_START_CODES;
    cfg->intra_period = 25;
    cfg->inter_range = 1;
    cfg->ranges = NULL;
    cfg->table_period = 0;
    cfg->keep_tables = 0;
}

static int config_ok(const pepfap_fba_config_t *cfg)
{
    unsigned i;
    if (cfg->profile != PEPFAP_FBA_INTRA_ONLY && (!HAVE_INTER || cfg->profile != PEPFAP_FBA_INTER))
        return 0;
    if (cfg->fap_quant > 31u || cfg->frame_rate == 0u || cfg->inter_range > FBA_RANGE_V_MAX)
        return 0;
    if (cfg->flags & ~(unsigned)(PEPFAP_FBA_START_CODES | PEPFAP_FBA_INTEGRITY | PEPFAP_FBA_SC_INTRA |
                                 PEPFAP_FBA_FREE_INTER))
        return 0;
    if ((cfg->flags & PEPFAP_FBA_SC_INTRA) &&
        (!(cfg->flags & PEPFAP_FBA_START_CODES) || (cfg->flags & PEPFAP_FBA_INTEGRITY)))
        return 0;
    if ((cfg->flags & PEPFAP_FBA_INTEGRITY) && !(cfg->flags & PEPFAP_FBA_START_CODES))
        return 0;
    if (cfg->keep_tables > 0x1Fu)
        return 0;
    if (cfg->ranges)
        for (i = 0; i < PEPFAP_NUM_FAPS; i++)
            if (cfg->ranges->intra_max[i] > FBA_RANGE_V_MAX || cfg->ranges->intra_min[i] > FBA_RANGE_V_MAX ||
                cfg->ranges->inter_max[i] > FBA_RANGE_V_MAX || cfg->ranges->inter_min[i] > FBA_RANGE_V_MAX)
                return 0;
    return 1;
}

/* The speed table (pepfap_fba_enc_set_table()) for enc->cfg: the ranges change only with the
 * configuration, so frames read them instead of deriving them, and the arithmetic coder's
 * reciprocals cost one division per FAP here, not two per symbol. */
static void derive_faps(pepfap_fba_enc_t *enc)
{
    unsigned i;
    int16_t min, max;
    if (!enc->table)
        return;
    for (i = FBA_FIRST_LL; i < PEPFAP_NUM_FAPS; i++) {
        pepfap_fba_enc_fap_t *t = &enc->table[i - FBA_FIRST_LL];
        ll_range(&enc->cfg, i, 0, &min, &max);
        fba_uniform_prepare(range_n(min, max), &t->nsh, &t->inv); /* n <= 3721 */
    }
    for (i = 0; i < FBA_NUM_SUB; i++) {
        fba_sub_range(i, enc->cfg.fap_quant, 0, &min, &max);
        pepfap_fba_enc_fap_t *t = &enc->table[FBA_NUM_LL + i];
        fba_uniform_prepare(range_n(min, max), &t->nsh, &t->inv);
    }
}

size_t pepfap_fba_enc_work_words(const pepfap_fba_config_t *cfg, const uint8_t *mask)
{
    uint8_t all[PEPFAP_MASK_BYTES];
    unsigned k;
    if (!HAVE_INTER || !cfg || cfg->profile != PEPFAP_FBA_INTER)
        return 0;
    for (k = 0; k < PEPFAP_MASK_BYTES; k++) /* on the stack: AVR would copy a const to RAM */
        all[k] = k + 1u < PEPFAP_MASK_BYTES ? 0xFFu : 0x0Fu;
    return WS_MODELS + model_words(cfg, mask ? mask : all);
}

pepfap_err_t pepfap_fba_enc_init(pepfap_fba_enc_t *enc, const pepfap_fba_config_t *cfg,
                                 uint16_t *work, size_t work_words)
{
    unsigned k;
    if (!enc || !cfg)
        return PEPFAP_ERR_NULL;
    if (!config_ok(cfg))
        return PEPFAP_ERR_ARG;
    if (cfg->profile == PEPFAP_FBA_INTER && !work)
        return PEPFAP_ERR_ARG;
    if (cfg->profile == PEPFAP_FBA_INTER && work_words < WS_MODELS)
        return PEPFAP_ERR_BUF_SMALL; /* memory too small: one code on both sides (decoder: models) */
    enc->cfg = *cfg;
    enc->work = cfg->profile == PEPFAP_FBA_INTER ? work : NULL;
    enc->work_words = cfg->profile == PEPFAP_FBA_INTER ? work_words : 0u;
    enc->frames = 0;
    enc->since_intra = 0;
    enc->since_tables = 0;
    enc->last_bits = 0;
    enc->last_events = 0;
    enc->last_clamped = 0;
    for (k = 0; k < PEPFAP_MASK_BYTES; k++)
        enc->intra_mask[k] = enc->tables_mask[k] = 0;
    enc->acc = 0;
    enc->nacc = 0;
    enc->watch = 0;
    enc->state = 0;
    enc->table = NULL;
    return PEPFAP_OK;
}

pepfap_err_t pepfap_fba_enc_set_table(pepfap_fba_enc_t *enc, pepfap_fba_enc_fap_t *table,
                                      size_t entries)
{
    if (!enc)
        return PEPFAP_ERR_NULL;
    if (table && entries < PEPFAP_FBA_ENC_TABLE_ENTRIES)
        return PEPFAP_ERR_ARG;
    enc->table = table;
    derive_faps(enc);
    return PEPFAP_OK;
}

void pepfap_fba_enc_request_intra(pepfap_fba_enc_t *enc)
{
    if (enc) {
        enc->state = (uint8_t)(enc->state | ST_WANT_INTRA);
        enc->since_tables = 0xFFu; /* and with the range tables (cfg.table_period) */
    }
}

/* Do the range tables go into an intra frame with this mask now (SPEC.md 4.1, cfg.table_period)?
 * Also when it masks a FAP the last tables did not cover: a decoder that joined at that table
 * frame holds its default range for it, not the one the frame is coded with. */
static int tables_due(const pepfap_fba_enc_t *enc, const uint8_t *mask)
{
    if (enc->cfg.table_period == 0u || !(enc->state & ST_HAVE_TABLES) ||
        (uint32_t)enc->since_tables + 1u >= enc->cfg.table_period)
        return 1;
    if (!fba_mask_within(mask, enc->tables_mask))
        return enc->cfg.ranges != NULL || enc->cfg.profile == PEPFAP_FBA_INTER;
    return 0;
}

pepfap_err_t pepfap_fba_enc_set_ranges(pepfap_fba_enc_t *enc, const pepfap_fba_ranges_t *ranges,
                                       uint8_t keep_tables)
{
    pepfap_fba_config_t c;
    if (!enc || !ranges)
        return PEPFAP_ERR_NULL;
    c = enc->cfg;
    c.ranges = ranges;
    c.keep_tables = keep_tables;
    if (!config_ok(&c))
        return PEPFAP_ERR_ARG;
    enc->cfg = c;
    derive_faps(enc);
    /* new tables go out in that intra frame whatever cfg.table_period says */
    enc->state = (uint8_t)((enc->state | ST_WANT_INTRA) & ~ST_HAVE_TABLES);
    return PEPFAP_OK;
}

/* ---- the syntax ---------------------------------------------------------------------------- */
static void write_range_table(fba_bitw_t *w, const pepfap_fba_config_t *cfg, const uint8_t *mask,
                              int inter, int is_max)
{
    unsigned i, j = 0, g = 2;
    for (i = FBA_FIRST_LL; i < PEPFAP_NUM_FAPS; i++) {
        if (i == fba_group_first(g - 1u)) { /* first index of group g */
            j = 0;
            g++;
        }
        if (j % 4u == 0u)
            fba_bitw_raw(w, 1u); /* marker, whether or not the FAP is masked */
        if (fba_mask_bit(mask, i))
            fba_bitw_raw_bits(w, range_v(cfg, i, inter, is_max), 5);
        j++;
    }
}

/* alt_group: 0, or the group (1..10) whose fap_mask_type 0 / 3 is written as type 1 with a group
 * mask of zeros / ones instead: the same mask, other bits and length (SPEC.md 7.1). tables: the
 * range tables (and, with cfg.table_period, the frame rate) go into this frame. */
static void write_intra_header(fba_bitw_t *w, const pepfap_fba_config_t *cfg, const uint8_t *mask,
                               int tables, unsigned alt_group)
{
    unsigned g, i, type, send_i, send_p, bit;
    /* with cfg.table_period the frame rate travels with the tables (SPEC.md 4.1) */
    unsigned rate = (cfg->table_period == 0u || tables) &&
                    !(cfg->ranges && (cfg->keep_tables & PEPFAP_FBA_KEEP_RATE));
    /* Fields in as few calls as the bit writer allows (up to 16 bits each: one piece) */
    if (rate) /* is_frame_rate 1, frame_rate, seconds 0 (sixteenths of the rate), frequency_offset 0 */
        fba_bitw_raw_bits(w, (1u << 13) | (unsigned)cfg->frame_rate << 5, 14);
    else
        fba_bitw_raw(w, 0u);
    fba_bitw_raw_bits(w, cfg->fap_quant, 7); /* is_time_code 0, skip_frames 0, fap_quant */
    for (g = 1; g <= PEPFAP_NUM_FAP_GROUPS; g++) {
        unsigned first = fba_group_first(g - 1u), end = fba_group_first(g);
        uint16_t bits = 0;
        type = fba_group_mask_type(mask, g);
        if (g == alt_group && type != 1u) { /* type 1 with a group mask of all 0s or all 1s */
            fba_bitw_raw_bits(w, 4u | 1u, 3); /* marker_bit, type */
            fba_bitw_raw_bits(w, type == 3u ? (1u << (end - first)) - 1u : 0u, end - first);
            continue;
        }
        fba_bitw_raw_bits(w, 4u | type, 3); /* marker_bit, fap_mask_type */
        if (type == 1u) { /* the group mask, first FAP first (at most 16 bits, one call) */
            for (i = first, bit = 1u << (i & 7u); i < end; i++, bit = next_mask_bit(bit))
                bits = (uint16_t)((unsigned)(bits << 1) | ((mask[i >> 3] & bit) != 0u));
            fba_bitw_raw_bits(w, bits, end - first);
        }
    }
    fba_bitw_raw_bits(w, 0u, 2); /* suggested_gender, coding_type: predictive */
    send_i = cfg->ranges != NULL;
    send_p = cfg->ranges != NULL || cfg->profile == PEPFAP_FBA_INTER;
    /* send bits: I max, I min, P max, P min (SPEC.md 4.1, 4.3) */
    send_i = (send_i ? 3u : 0u) | (send_p ? 12u : 0u);
    if (cfg->ranges)
        send_i &= ~(unsigned)cfg->keep_tables & 0xFu;
    if (cfg->profile == PEPFAP_FBA_INTRA_ONLY) /* an intra-only stream never reads inter tables */
        send_i &= 3u;
    if (!tables) /* cfg.table_period: the decoder holds the last tables */
        send_i = 0;
    /* the four send bits, I max first: send_i's bits 0..3 in that order */
    fba_bitw_raw_bits(w, (send_i & 1u) << 3 | (send_i & 2u) << 1 | (send_i & 4u) >> 1 | (send_i & 8u) >> 3, 4);
    for (i = 0; i < 4u; i++)
        if ((send_i >> i) & 1u)
            write_range_table(w, cfg, mask, i >= 2u, !(i & 1u));
}

/* Model of a coded parameter: uniform for intra; for inter the dense table at *mem. */
static void param_model(fba_model_t *m, int inter, uint16_t **mem, uint16_t n)
{
    if (inter) {
        m->cumul = *mem;
        m->n = n;
        *mem += n;
    } else {
        fba_model_uniform(m, n);
    }
}

/* Symbol s of a uniform model of n symbols (every intra table): with the reciprocal from the speed
 * table t, or (t NULL) one computed here. One routine for both, so an INTRA_ONLY firmware links
 * no general model code (PEPFAP_FBA_ENC_INTRA_ONLY). */
static void uniform_symbol(const pepfap_fba_enc_fap_t *t, uint16_t n, fba_arith_enc_t *ae,
                           fba_bitw_t *w, uint16_t s)
{
    pepfap_fba_enc_fap_t own;
    if (!t) {
        fba_uniform_prepare(n, &own.nsh, &own.inv);
        t = &own;
    }
    fba_arith_enc_uniform(ae, w, t->nsh, t->inv, s);
}

/* The object start code (first frame), the plane start code (p->start_code) and the frame
 * header up to the first segment. */
static void write_preamble(const pepfap_fba_enc_t *enc, const uint8_t *mask, const plan_t *p,
                           fba_bitw_t *w)
{
    uint8_t emul;
    if (!(enc->state & ST_STARTED)) {
        fba_bitw_raw_bits(w, FBA_OBJECT_START_CODE, 32);
        w->emul = 0; /* the real one */
    }
    if (p->start_code) {
        if (enc->cfg.flags & PEPFAP_FBA_INTEGRITY)
            fba_bitw_crc_start(w); /* integrity streams are aligned here (SPEC.md 6) */
        else
            fba_bitw_next_start_code(w);
        emul = w->emul;
        fba_bitw_raw_bits(w, FBA_PLANE_START_CODE, 32);
        w->emul = emul; /* the real one does not count */
    }
    fba_bitw_raw(w, p->intra);
    fba_bitw_raw_bits(w, FBA_PARAMSET_FAP, 2);
    if (p->intra)
        write_intra_header(w, &enc->cfg, mask, tables_due(enc, mask), p->alt_group); /* from is_frame_rate on */
    else
        fba_bitw_raw(w, 0u); /* skip_frames */
}

/* The FAP 1 (seg SEG_VISEME) or FAP 2 (SEG_EXPRESSION) segment and the flags after it; *mem
 * walks the inter models. Returns the clamped count, or -1 as encode_pass(). */
static int write_sub_segment(const pepfap_fba_enc_t *enc, const pepfap_fap_frame_t *f,
                             const plan_t *p, fba_bitw_t *w, unsigned seg, uint16_t **mem)
{
    unsigned sub, first = seg == SEG_VISEME ? FBA_SUB_VIS_SEL1 : FBA_SUB_EXP_SEL1;
    unsigned end = seg == SEG_VISEME ? FBA_SUB_EXP_SEL1 : FBA_NUM_SUB;
    int inter = HAVE_INTER && !p->intra, clamped = 0;
    fba_arith_enc_t ae;
    fba_model_t m;
    coded_t c;
    fba_arith_enc_start(&ae, w);
    for (sub = first; sub < end; sub++) {
        code_sub(enc, f, sub, inter,
                 (p->nudge_seg == seg && sub == end - 1u && !p->nudge_first) ? p->nudge : 0, &c);
        if (!c.ok)
            return -1;
        clamped += c.clamped;
        if (!inter) {
            uniform_symbol(enc->table ? &enc->table[FBA_NUM_LL + sub] : NULL, c.n, &ae, w, c.symbol);
        } else {
            param_model(&m, inter, mem, c.n);
            fba_arith_enc_symbol(&ae, w, &m, c.symbol);
        }
    }
    fba_arith_enc_flush(&ae, w, (uint8_t)seg);
    if (seg == SEG_VISEME) {
        fba_bitw_raw(w, f->viseme.def);
    } else {
        fba_bitw_raw(w, f->expression.init_face);
        fba_bitw_raw(w, f->expression.def);
    }
    return clamped;
}

/* The FAP a low-level nudge moves: the last masked one, or with p->nudge_first the first. */
static unsigned nudged_ll(const uint8_t *mask, const plan_t *p)
{
    unsigned i;
    if (!p->nudge_first)
        return last_ll(mask);
    for (i = FBA_FIRST_LL; i < PEPFAP_NUM_FAPS && !fba_mask_bit(mask, i); i++)
        ;
    return i;
}

/* One low-level FAP of an intra segment: its symbol coded (the per-FAP table and the coder's
 * uniform fast path; inter frames: ll_inter_symbols()), its new reconstruction in levels to *next.
 * Returns 0 / 1 (clamped), or -1 as encode_pass(). (Left to the compiler to inline: out of
 * line it costs the 328P serial demo 40 bytes of its last 50 of stack for 2 % of the time.) */
static int ll_symbol(const pepfap_fba_enc_t *enc, const pepfap_fap_frame_t *f,
                                  unsigned i, int nudge, fba_arith_enc_t *ae,
                                  fba_bitw_t *w, int16_t *next)
{
    coded_t c;
    code_ll_intra(enc, f, i, nudge, &c);
    *next = c.level;
    if (!c.ok)
        return -1;
    uniform_symbol(enc->table ? &enc->table[i - FBA_FIRST_LL] : NULL, c.n, ae, w, c.symbol);
    return c.clamped;
}

/* Mask bits of the low-level FAPs in each mask byte: not FAP 1, 2; nothing past FAP 68. */
static const uint8_t ll_bits_tab[PEPFAP_MASK_BYTES] PEPFAP_FLASH = {
    0xFC, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0x0F};

/* The inter level of a value x clamped to [imin * step, imax * step] (code_ll()'s first part) for
 * steps up to 2, in 16 bits: |x| <= 3720 after the clamp. *clamped counts a clamp. */
ENC_INLINE int16_t level_small(int32_t x, int16_t prev, uint16_t step, int16_t imin, int16_t imax,
                               uint8_t *clamped)
{
    int16_t v;
    if (step == 2u) {
        imin = (int16_t)(imin * 2);
        imax = (int16_t)(imax * 2);
    }
    if (x < imin) {
        v = imin;
        (*clamped)++;
    } else if (x > imax) {
        v = imax;
        (*clamped)++;
    } else {
        v = (int16_t)x;
    }
    if (step == 2u) { /* quant(v - 2 prev, 2) as inter_level() */
        uint16_t mag;
        v = (int16_t)(v - (int16_t)(prev * 2));
        mag = (uint16_t)(v < 0 ? -v : v);
        mag = mag <= 1u ? 0u : (uint16_t)((uint16_t)(mag + 1u) >> 1);
        return v < 0 ? (int16_t)-(int16_t)mag : (int16_t)mag;
    }
    return (int16_t)(v - prev);
}

/* code_ll() for every masked low-level FAP in the usual setup (no range tables, the speed table,
 * no PEPFAP_FBA_FREE_INTER: bounds_table() not NULL, every FAP the inter range [min, max]): the
 * same values in plain locals, the symbols to syms[], the new reconstructions to recon_next
 * (NULL: not kept). Out of line with few live values, so that avr-gcc keeps them in registers
 * (issue 11: code_ll() inside ll_inter_symbols() spilled a dozen to the stack, some 150 cycles a
 * FAP). Returns the number of symbols (*clamped += the clamped values), -1 where code_ll()
 * fails, or -2 for a reconstruction outside the intra range (never: the caller takes
 * code_ll()). */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static int ll_fast_symbols(const pepfap_fba_enc_t *enc, const pepfap_fap_frame_t *f, unsigned nudged,
                           int nudge, int16_t min, int16_t max, uint16_t *recon_next,
                           uint16_t *syms, uint8_t *clamped)
{
    /* the pointers in locals: the stores below could alias them, and avr-gcc would load them
     * again for every FAP */
    const uint16_t *recon = enc->work + WS_RECON;
    const pepfap_fba_enc_fap_t *tab = enc->table;
    const int32_t *value = f->value;
    unsigned k, fq = enc->cfg.fap_quant;
    uint8_t i, count = 0;
    for (k = 0; k < PEPFAP_MASK_BYTES; k++) {
        uint8_t bits = (uint8_t)(f->mask[k] & PEPFAP_RD_U8(&ll_bits_tab[k]));
        for (i = (uint8_t)(8u * k); bits != 0u; bits = (uint8_t)(bits >> 1), i++) {
            int16_t prev, imin, imax, level;
            uint16_t step, n;
            if (!(bits & 1u))
                continue;
            prev = pepfap_i16_from_u16(recon[2u * i]);
            if (prev < -(int16_t)(FBA_MODEL_MAX_SYMBOLS / 2u) || prev > (int16_t)(FBA_MODEL_MAX_SYMBOLS / 2u))
                return -2;
            step = ll_step(i, fq);
            n = (uint16_t)(tab[i - FBA_FIRST_LL].nsh & 0x0FFFu); /* inter_bounds() */
            imin = (int16_t)-(int16_t)(n >> 1);
            imax = (int16_t)(imin + (int16_t)(n - 1u));
            if (step <= 2u) {
                level = level_small(value[i], prev, step, imin, imax, clamped);
            } else { /* code_ll()'s general clamp and quantiser */
                int32_t x = value[i], lo = mul_levels(imin, step), hi = mul_levels(imax, step);
                if (x < lo) {
                    x = lo;
                    (*clamped)++;
                } else if (x > hi) {
                    x = hi;
                    (*clamped)++;
                }
                level = (int16_t)inter_level(x, prev, step, 1);
            }
            if (i == nudged)
                level = (int16_t)(level + nudge);
            if (level < min || level > max || (int16_t)(prev + level) < imin || (int16_t)(prev + level) > imax)
                return -1;
            syms[count++] = (uint16_t)(level - min);
            if (recon_next)
                recon_next[2u * i] = (uint16_t)(prev + level);
        }
    }
    return count;
}

/* The inter symbols of the low-level segment (write_ll_segment()): each FAP's model follows the
 * one before in mem. When all models have the same size (no range tables: the usual case) the
 * symbols are found first and then coded in one fba_arith_enc_adaptive_run() (one call, not
 * one a symbol: issue 11); else each is coded as it is found. syms: room for the symbols (one
 * word per low-level FAP). Returns the clamped count, or -1 as encode_pass(). */
#if defined(__GNUC__)
__attribute__((noinline)) /* its own small frame: inlined into encode_pass(), its locals lay past
                           * Y+63, where every access costs two more instructions (AVR) */
#endif
static int ll_inter_symbols(const pepfap_fba_enc_t *enc, const pepfap_fap_frame_t *f,
                            unsigned nudged, int nudge, fba_arith_enc_t *ae, fba_bitw_t *w,
                            uint16_t *mem, uint16_t *recon_next, uint16_t *syms)
{
    unsigned k;
    uint8_t i, count = 0; /* FAP index < 68: 8-bit arithmetic in the mask walk (AVR) */
    uint16_t sym;
    int16_t next, min, max;
    fba_model_t m;
    inter_seg_t seg; /* what the symbols share (code_ll()) */
    int fixed = enc->cfg.ranges == NULL; /* every FAP the same inter range (inter_range()) */
    uint16_t *mem0 = mem;
    const pepfap_fba_enc_fap_t *tab = bounds_table(enc);
    seg.rc.total = 0;
    seg.have_range = 0;
    seg.clamped = 0;
    /* an inter frame is of the INTER profile: the built-in range does not depend on the FAP */
    inter_range(enc, FBA_FIRST_LL, &seg, &min, &max);
    m.n = range_n(min, max);
    if (fixed && tab) {
        int r = ll_fast_symbols(enc, f, nudged, nudge, min, max, recon_next, syms, &seg.clamped);
        if (r == -1)
            return -1;
        if (r >= 0) {
            fba_arith_enc_adaptive_run(ae, w, mem0, m.n, syms, (uint8_t)r, &seg.rc);
            return seg.clamped;
        }
        seg.clamped = 0; /* -2: the general loop below, from the start */
    }
    for (k = 0; k < PEPFAP_MASK_BYTES; k++) {
        uint8_t bits = (uint8_t)(f->mask[k] & PEPFAP_RD_U8(&ll_bits_tab[k]));
        for (i = (uint8_t)(8u * k); bits != 0u; bits = (uint8_t)(bits >> 1), i++) {
            if (!(bits & 1u))
                continue;
            if (!fixed) {
                inter_range(enc, i, &seg, &min, &max);
                m.n = range_n(min, max);
            }
            if (!code_ll(enc, tab, f->value[i], i, i == nudged ? nudge : 0, min, max, &seg, &sym, &next))
                return -1;
            if (recon_next)
                recon_next[2u * i] = (uint16_t)next;
            if (fixed) {
                syms[count++] = sym;
                continue;
            }
            m.cumul = mem;
            mem += m.n;
            fba_arith_enc_adaptive(ae, w, &m, sym, &seg.rc);
        }
    }
    if (fixed)
        fba_arith_enc_adaptive_run(ae, w, mem0, m.n, syms, count, &seg.rc);
    return seg.clamped;
}

/* ll_inter_symbols() with the room for its symbols, out of line: the array is on the stack only
 * while an inter segment is coded, not in write_ll_segment()'s frame for every frame, and not
 * in ll_inter_symbols()' frame, whose locals it would push past Y+63 (AVR: two more
 * instructions an access). */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static int ll_inter_segment(const pepfap_fba_enc_t *enc, const pepfap_fap_frame_t *f,
                            unsigned nudged, int nudge, fba_arith_enc_t *ae, fba_bitw_t *w,
                            uint16_t *mem, uint16_t *recon_next)
{
    uint16_t syms[PEPFAP_NUM_FAPS];
    return ll_inter_symbols(enc, f, nudged, nudge, ae, w, mem, recon_next, syms);
}

/* The low-level segment, always present. A pass that writes output leaves the new
 * reconstructions in the workspace (WS_RECON_NEXT). The mask is walked byte by byte (a zero
 * byte costs one test) with a one-bit shift per FAP. Returns the clamped count, or -1 as
 * encode_pass(). */
static int write_ll_segment(const pepfap_fba_enc_t *enc, const pepfap_fap_frame_t *f,
                            const plan_t *p, fba_bitw_t *w, uint16_t *mem)
{
    uint16_t *recon_next = enc->work && w->out ? enc->work + WS_RECON + WS_RECON_NEXT : NULL;
    unsigned nudged = p->nudge_seg == SEG_LOW_LEVEL ? nudged_ll(f->mask, p) : PEPFAP_NUM_FAPS;
    unsigned k;
    uint8_t i; /* FAP index < 68: 8-bit arithmetic in the mask walk (AVR) */
    int clamped = 0, r;
    int16_t next;
    fba_arith_enc_t ae;
    fba_arith_enc_start(&ae, w);
    if (HAVE_INTER && !p->intra) {
        clamped = ll_inter_segment(enc, f, nudged, p->nudge, &ae, w, mem, recon_next);
        if (clamped < 0)
            return -1;
    } else {
        for (k = 0; k < PEPFAP_MASK_BYTES; k++) {
            uint8_t bits = (uint8_t)(f->mask[k] & PEPFAP_RD_U8(&ll_bits_tab[k]));
            for (i = (uint8_t)(8u * k); bits != 0u; bits = (uint8_t)(bits >> 1), i++) {
                if (!(bits & 1u))
                    continue;
                r = ll_symbol(enc, f, i, i == nudged ? p->nudge : 0, &ae, w, &next);
                if (r < 0)
                    return -1;
                if (recon_next)
                    recon_next[2u * i] = (uint16_t)next;
                clamped += r;
            }
        }
    }
    fba_arith_enc_flush(&ae, w, SEG_LOW_LEVEL);
    return clamped;
}

/* The integrity field: '1' stuffing to the byte boundary (at least one bit), the CRC-16. */
static void write_integrity(fba_bitw_t *w)
{
    uint16_t crc;
    do
        fba_bitw_raw(w, 1u);
    while (w->nacc != 0u);
    crc = w->crc;
    w->crc_on = 0;
    fba_bitw_raw_bits(w, crc, 16);
}

/* Where a pass's parts ended, in fba_bitw_bits(): the preamble, then each segment (SEG_*, with
 * the flags after it; LAYOUT_NONE when the segment is absent). For repack_frame(). */
#define LAYOUT_NONE 0xFFFFu
typedef struct {
    uint16_t pre;
    uint16_t seg[3];
} layout_t;

/* Writes the whole frame (preamble included) to w. Returns the number of clamped values, or -1
 * if an inter difference does not fit (escape to intra) or the plan's nudge is not possible.
 * *emul_seg: the segment during which a start-code emulation (SPEC.md 7.1) was written, or
 * SEG_NONE. *lay: where the parts ended. */
static int encode_pass(const pepfap_fba_enc_t *enc, const pepfap_fap_frame_t *f, const plan_t *p,
                       fba_bitw_t *w, uint8_t *emul_seg, layout_t *lay)
{
    uint16_t *mem = enc->work ? enc->work + WS_MODELS : NULL;
    unsigned seg;
    int clamped = 0, r;
    *emul_seg = SEG_NONE;
    write_preamble(enc, f->mask, p, w);
    lay->pre = (uint16_t)fba_bitw_bits(w); /* a frame is at most PEPFAP_FBA_FRAME_BYTES_MAX */
    for (seg = SEG_VISEME; seg <= SEG_EXPRESSION; seg++) {
        lay->seg[seg] = LAYOUT_NONE;
        if (!(seg == SEG_VISEME ? has_viseme(f->mask) : has_expression(f->mask)))
            continue;
        if ((r = write_sub_segment(enc, f, p, w, seg, &mem)) < 0)
            return -1;
        clamped += r;
        lay->seg[seg] = (uint16_t)fba_bitw_bits(w);
        if (w->emul && *emul_seg == SEG_NONE)
            *emul_seg = (uint8_t)seg;
    }
    if ((r = write_ll_segment(enc, f, p, w, mem)) < 0)
        return -1;
    clamped += r;
    lay->seg[SEG_LOW_LEVEL] = (uint16_t)fba_bitw_bits(w);
    if (w->emul && *emul_seg == SEG_NONE)
        *emul_seg = SEG_LOW_LEVEL;
    if (enc->cfg.flags & PEPFAP_FBA_INTEGRITY)
        write_integrity(w);
    return clamped;
}

/* The counters and the intra mask after a frame coded with plan p. */
static void count_frame(pepfap_fba_enc_t *enc, const pepfap_fap_frame_t *f, const plan_t *p)
{
    unsigned i;
    if (p->intra && tables_due(enc, f->mask)) {
        for (i = 0; i < PEPFAP_MASK_BYTES; i++)
            enc->tables_mask[i] = f->mask[i];
        enc->since_tables = 0;
        enc->state = (uint8_t)(enc->state | ST_HAVE_TABLES);
    } else if (enc->since_tables < 0xFFu) {
        enc->since_tables++;
    }
    if (p->intra) {
        for (i = 0; i < PEPFAP_MASK_BYTES; i++)
            enc->intra_mask[i] = f->mask[i];
        enc->since_intra = 0;
        enc->state = (uint8_t)((enc->state | ST_HAVE_INTRA) & ~ST_WANT_INTRA);
    } else if (enc->since_intra < 0xFFFFu) {
        enc->since_intra++;
    }
}

/* apply_ll_models() of an inter frame whose models all have n symbols (no range tables): the
 * same steps with plain locals, out of line (as ll_fast_symbols(): issue 11, some 60 cycles a
 * FAP less on AVR). */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static void apply_inter_fixed(uint16_t *recon, const uint8_t *mask, uint16_t *mem, uint16_t n,
                              int16_t min)
{
    unsigned k;
    uint8_t i;
    for (k = 0; k < PEPFAP_MASK_BYTES; k++) {
        uint8_t bits = (uint8_t)(mask[k] & PEPFAP_RD_U8(&ll_bits_tab[k]));
        for (i = (uint8_t)(8u * k); bits != 0u; bits = (uint8_t)(bits >> 1), i++) {
            uint16_t *r, s;
            if (!(bits & 1u))
                continue;
            r = recon + 2u * i;
            s = (uint16_t)((uint16_t)(r[WS_RECON_NEXT] - r[0]) - (uint16_t)min); /* mod 2^16 */
            r[0] = r[WS_RECON_NEXT];
            if (mem[n - 1u] != FBA_MAX_FREQ) { /* the update inlined, no halving due */
                fba_fen_add(mem, n, s);
            } else {
                fba_model_t m;
                m.cumul = mem;
                m.n = n;
                fba_model_update(&m, s);
            }
            mem += n;
        }
    }
}

/* Low-level FAPs of a committed frame (INTER profile): the last pass (it wrote the output) left
 * the new reconstruction in levels beside the old one; the inter symbol is their difference
 * minus the range's min. Intra: the models start again. The mask is walked byte by byte as in
 * write_ll_segment(), and the inter range is derived once when all FAPs share it (perf). */
#if defined(__GNUC__)
__attribute__((noinline)) /* its frame not beside the encoding pass's (stack) */
#endif
static void apply_ll_models(pepfap_fba_enc_t *enc, const pepfap_fap_frame_t *f, const plan_t *p,
                            uint16_t *mem)
{
    unsigned k;
    uint8_t i; /* FAP index < 68: 8-bit arithmetic in the mask walk (AVR) */
    fba_model_t m;
    inter_seg_t seg;
    int16_t min = 0, max = 0;
    uint16_t n = 0;
    int fixed = !enc->cfg.ranges && !p->intra; /* as in ll_inter_symbols() */
    seg.have_range = 0;
    if (fixed) {
        inter_range(enc, FBA_FIRST_LL, &seg, &min, &max);
        apply_inter_fixed(enc->work + WS_RECON, f->mask, mem, range_n(min, max), min);
        return;
    }
    for (k = 0; k < PEPFAP_MASK_BYTES; k++) {
        uint8_t bits = (uint8_t)(f->mask[k] & PEPFAP_RD_U8(&ll_bits_tab[k]));
        for (i = (uint8_t)(8u * k); bits != 0u; bits = (uint8_t)(bits >> 1), i++) {
            uint16_t *r = enc->work + WS_RECON + 2u * i, s;
            if (!(bits & 1u))
                continue;
            if (!fixed) {
                inter_range(enc, i, &seg, &min, &max);
                n = range_n(min, max);
            }
            s = (uint16_t)((uint16_t)(r[WS_RECON_NEXT] - r[0]) - (uint16_t)min); /* mod 2^16 */
            r[0] = r[WS_RECON_NEXT];
            if (!p->intra && mem[n - 1u] != FBA_MAX_FREQ) { /* the update inlined, no halving due */
                fba_fen_add(mem, n, s);
            } else {
                m.cumul = mem;
                m.n = n;
                if (p->intra)
                    fba_model_reset(&m);
                else
                    fba_model_update(&m, s);
            }
            mem += n;
        }
    }
}

/* Commits a frame coded with plan p: counters, mask, and (INTER profile) models and
 * reconstruction. */
static void apply_frame(pepfap_fba_enc_t *enc, const pepfap_fap_frame_t *f, const plan_t *p)
{
    unsigned sub, seg;
    int inter = !p->intra;
    uint16_t *mem;
    fba_model_t m;
    coded_t c;

    count_frame(enc, f, p);
    if (!HAVE_INTER || !enc->work)
        return;
    /* INTER profile: new reconstruction; inter models reset (intra) or updated (inter). */
    mem = enc->work + WS_MODELS;
    for (sub = 0; sub < FBA_NUM_SUB; sub++) {
        seg = sub < FBA_SUB_EXP_SEL1 ? SEG_VISEME : SEG_EXPRESSION;
        if (!(seg == SEG_VISEME ? has_viseme(f->mask) : has_expression(f->mask)))
            continue;
        code_sub(enc, f, sub, inter,
                 (p->nudge_seg == seg && !p->nudge_first &&
                  (sub == FBA_SUB_VIS_BLEND || sub == FBA_SUB_EXP_INT2)) ? p->nudge : 0,
                 &c);
        enc->work[WS_SUB + sub] = (uint16_t)c.recon;
        if (p->intra) {
            int16_t min, max;
            fba_sub_range(sub, enc->cfg.fap_quant, 1, &min, &max);
            fba_model_bind(&m, mem, range_n(min, max));
        } else {
            m.cumul = mem;
            m.n = c.n;
            fba_model_update(&m, c.symbol);
        }
        mem += m.n;
    }
    apply_ll_models(enc, f, p, mem);
}

/* The next nudge to try after a hazard in segment `seg`: +1, -1, +2, -2 levels; 0 when there is
 * none left. */
static int next_nudge(plan_t *p, uint8_t seg)
{
    if (seg > SEG_LOW_LEVEL)
        return 0; /* a window from before this frame: the preamble plan already handled it */
    if (p->nudge_seg != seg) {
        p->nudge_seg = seg;
        p->nudge = 1;
        return 1;
    }
    if (p->nudge == -2)
        return 0;
    p->nudge = (int8_t)(p->nudge > 0 ? -p->nudge : 1 - p->nudge);
    return 1;
}

/* What a pass with p->alt_group changed writes, without coding the frame again (the worst case
 * of issue 11: a start-code emulation cost a second pass, twice the frame's time). The plan
 * differs from the pass in w only in its alternative group mask, which lies in the preamble;
 * every segment is the same bit string wherever it lies (the arithmetic coder and its zero-run
 * filter see only the segment's own bits), so the new frame is the new preamble followed by the
 * old bits after the old preamble, shifted. Those are moved to the top of the buffer first
 * (the new preamble is at most 16 bits longer, so the writer stays 4 or more bytes below what it
 * reads), then copied back through the writer, whose byte checks find the emulations of the new
 * alignment; *emul_seg and *lay become what the pass would have given. The look-ahead windows
 * after the segments are unchanged too: every preamble closes the previous frame's window with a
 * '1' long before its group masks, and the old pass tripped none (w->hazard 0), so the new one
 * ends with the old window. Returns 0 (w unusable, the caller codes the frame again) where that
 * does not hold: counting only, integrity field (its stuffing depends on the alignment), too
 * little room. */
static int repack_frame(const pepfap_fba_enc_t *enc, const pepfap_fap_frame_t *f, const plan_t *p,
                        fba_bitw_t *w, layout_t *lay, uint8_t *emul_seg)
{
    uint8_t *out = w->out, *src, watch = w->watch, tag = w->tag;
    size_t cap = w->cap, first, m, k;
    uint16_t pos, prev, pre;
    unsigned seg;
    if (!out || w->overflow || w->hazard || (enc->cfg.flags & PEPFAP_FBA_INTEGRITY) ||
        w->len + 8u > cap)
        return 0;
    pos = (uint16_t)(lay->pre + w->nacc0); /* the old tail's first bit, from out[0]'s MSB */
    first = pos >> 3;
    m = w->len - first + 1u; /* its bytes, the partial one last */
    src = out + cap - m;     /* >= out + first + 7: cap >= len + 8 */
    src[m - 1u] = w->acc;
    for (k = m - 1u; k-- > 0u;) /* upwards, overlapping: from the top down */
        src[k] = out[first + k];
    pos = (uint16_t)(pos & 7u);
    fba_bitw_init(w, out, cap, enc->acc, enc->nacc, enc->watch);
    write_preamble(enc, f->mask, p, w);
    if (w->watch != 0u || w->hazard)
        return 0; /* not seen: a preamble always closes the window (see above) */
    pre = (uint16_t)fba_bitw_bits(w);
    prev = lay->pre;
    *emul_seg = SEG_NONE;
    for (seg = SEG_VISEME; seg <= SEG_LOW_LEVEL; seg++) {
        if (lay->seg[seg] == LAYOUT_NONE)
            continue;
        fba_bitw_copy(w, src, pos, (uint16_t)(lay->seg[seg] - prev));
        pos = (uint16_t)(pos + lay->seg[seg] - prev);
        prev = lay->seg[seg];
        lay->seg[seg] = (uint16_t)fba_bitw_bits(w);
        if (w->emul && *emul_seg == SEG_NONE)
            *emul_seg = (uint8_t)seg;
    }
    lay->pre = pre;
    w->watch = watch;
    w->tag = tag;
    return 1;
}

/* After a start-code emulation in an intra frame (SPEC.md 7.1): the next group after p->alt_group
 * whose mask has type 0 or 3 into p->alt_group (its type-1 form), or 0 when none is left. */
static unsigned next_alt_group(const uint8_t *mask, plan_t *p)
{
    unsigned g = p->alt_group;
    while (++g <= PEPFAP_NUM_FAP_GROUPS && fba_group_mask_type(mask, g) == 1u)
        ;
    p->alt_group = (uint8_t)(g <= PEPFAP_NUM_FAP_GROUPS ? g : 0u);
    return p->alt_group;
}

/* The plan's answer to a start-code emulation (SPEC.md 7.1) in segment emul_seg: 1 to code the
 * frame again with the changed plan (*alt: with the next alternative group mask, the only
 * change), 0 when nothing is left to try, -1 for an inter frame (coded intra instead: the same
 * values, other header bits). Lossless first: a group mask of type 0 / 3 in its type-1 form
 * shifts and changes every bit after it; tried without a nudge, and again with each nudge of the
 * low-level segment's last symbol against false stuffing after it (that nudge keeps the
 * segment's first bits, where the emulation lies). Then the segment's symbols: its first (the
 * low-level segment) or last one (a viseme / expression segment) moves by a step. */
static int emulation_replan(const uint8_t *mask, plan_t *p, uint8_t emul_seg, int *alt)
{
    int stuffing = p->nudge_seg == SEG_LOW_LEVEL && !p->nudge_first;
    *alt = 0;
    if (!p->intra && p->nudge_seg == SEG_NONE)
        return -1;
    if (p->intra && (p->nudge_seg == SEG_NONE || stuffing)) {
        if (next_alt_group(mask, p) != 0u) {
            *alt = 1;
            return 1;
        }
        if (stuffing) /* every mask with this nudge: the next one against the stuffing */
            return next_nudge(p, SEG_LOW_LEVEL);
    }
    if (p->nudge_seg != emul_seg)
        p->nudge_first = emul_seg == SEG_LOW_LEVEL;
    return next_nudge(p, emul_seg);
}

/* Runs the plan (and nudged variants) until a pass without hazard. With out == NULL only counts.
 * Returns clamped count (>= 0) with *p and *w final, or a negative pepfap_err_t. */
static int run_plan(const pepfap_fba_enc_t *enc, const pepfap_fap_frame_t *f, plan_t *p,
                    fba_bitw_t *w, uint8_t *out, size_t cap)
{
    unsigned attempt;
    uint8_t emul_seg;
    int r = 0, repacked = 0, alt;
    layout_t lay;
    for (attempt = 0; attempt < MAX_ATTEMPTS; attempt++) {
        if (!repacked) { /* else w holds the repacked frame: judge it as a pass */
            fba_bitw_init(w, out, cap, enc->acc, enc->nacc, enc->watch);
            r = encode_pass(enc, f, p, w, &emul_seg, &lay);
        }
        repacked = 0;
        if (r < 0) {
            if (p->nudge_seg == SEG_NONE)
                return (int)PEPFAP_ERR_STATE; /* escape: the caller re-plans as intra */
            if (!next_nudge(p, p->nudge_seg))
                break;
            continue;
        }
        if (emul_seg != SEG_NONE && !w->hazard) {
            int next = emulation_replan(f->mask, p, emul_seg, &alt);
            if (next < 0)
                return (int)PEPFAP_ERR_STATE;
            if (next == 0)
                break;
            if (alt) /* the same pass but for the mask: moved, not coded again */
                repacked = repack_frame(enc, f, p, w, &lay, &emul_seg);
            continue;
        }
        if (!w->hazard)
            return r;
        p->nudge_first = 0; /* false stuffing: the last symbol of the segment before it moves */
        if (!next_nudge(p, w->hazard_tag))
            break;
    }
    return (int)PEPFAP_ERR_VALUE;
}

/* Would the planned next_start_code (and the start code or end code after it) trip the window
 * the previous frame left open? */
static int stuffing_trips(const fba_bitw_t *probe)
{
    unsigned stuff = fba_bitw_stuffing_len(probe);
    if (stuff == 1u) /* '0', then the start code's 23 zeros and its '1' */
        return fba_bitw_would_trip(probe, 0x1u, 25u);
    /* '0' then stuff - 1 ones */
    return fba_bitw_would_trip(probe, (1u << (stuff - 1u)) - 1u, stuff);
}

/* Plans the preamble and frame type; see SPEC.md 3.1 and 7. */
static void make_plan(const pepfap_fba_enc_t *enc, const pepfap_fap_frame_t *f, plan_t *p)
{
    fba_bitw_t probe;
    int integrity = (enc->cfg.flags & PEPFAP_FBA_INTEGRITY) != 0u;

    p->nudge_seg = SEG_NONE;
    p->nudge = 0;
    p->nudge_first = 0;
    p->alt_group = 0;
    p->intra = (uint8_t)(!HAVE_INTER || enc->cfg.profile == PEPFAP_FBA_INTRA_ONLY || !(enc->state & ST_HAVE_INTRA) ||
                         (enc->state & ST_WANT_INTRA) || !mask_equal(f->mask, enc->intra_mask) ||
                         (enc->cfg.intra_period != 0u &&
                          (uint32_t)enc->since_intra + 1u >= enc->cfg.intra_period));
    p->natural_intra = p->intra;
    p->start_code = (enc->cfg.flags & PEPFAP_FBA_START_CODES) != 0u &&
                    (!(enc->cfg.flags & PEPFAP_FBA_SC_INTRA) || p->intra);
    if (integrity)
        return; /* aligned here, and the previous frame's '1' stuffing closed any window */

    /* The false-stuffing window the previous frame left open (SPEC.md 7). */
    fba_bitw_init(&probe, NULL, 0, enc->acc, enc->nacc, enc->watch);
    if (p->start_code && stuffing_trips(&probe))
        p->start_code = 0;
    if (!p->start_code && !p->intra && fba_bitw_would_trip(&probe, 0x1u, 3u)) /* header 0 01 */
        p->intra = 1;
}

static int ws_too_small(const pepfap_fba_enc_t *enc, const pepfap_fap_frame_t *f)
{
    return HAVE_INTER && enc->work != NULL && WS_MODELS + model_words(&enc->cfg, f->mask) > enc->work_words;
}

/* Codes frame f with plan p: sizing (out == NULL), or writes and commits. */
static pepfap_err_t frame_common(pepfap_fba_enc_t *enc, const pepfap_fap_frame_t *f, plan_t *p,
                                 uint8_t *out, size_t cap, size_t *len)
{
    fba_bitw_t w;
    int r;
    /* A buffer that holds any frame is written at once; otherwise count first, so that a frame
     * that does not fit leaves the buffer untouched. */
    int direct = out != NULL && cap >= PEPFAP_FBA_FRAME_BYTES_MAX;
    plan_t first = *p;

    if (p->intra && ws_too_small(enc, f))
        return PEPFAP_ERR_BUF_SMALL;
    r = run_plan(enc, f, p, &w, direct ? out : NULL, cap);
    if (r == (int)PEPFAP_ERR_STATE) { /* an inter difference left the inter range */
        *p = first;
        p->intra = 1;
        if (ws_too_small(enc, f))
            return PEPFAP_ERR_BUF_SMALL;
        r = run_plan(enc, f, p, &w, direct ? out : NULL, cap);
    }
    if (r < 0)
        return (pepfap_err_t)r;
    if (!out) {
        *len = w.len;
        return PEPFAP_OK;
    }
    if (w.len > cap || w.overflow)
        return PEPFAP_ERR_BUF_SMALL;
    if (!direct) {
        uint8_t emul_seg;
        layout_t lay;
        fba_bitw_init(&w, out, cap, enc->acc, enc->nacc, enc->watch);
        r = encode_pass(enc, f, p, &w, &emul_seg, &lay);
    }
    *len = w.len;
    apply_frame(enc, f, p);
    enc->state = (uint8_t)(enc->state | ST_STARTED);
    enc->acc = w.acc;
    enc->nacc = w.nacc;
    enc->watch = w.watch;
    enc->frames++;
    {
        uint32_t bits = fba_bitw_bits(&w);
        enc->last_bits = (uint16_t)(bits > 0xFFFFu ? 0xFFFFu : bits);
    }
    enc->last_clamped = (uint8_t)(r > 255 ? 255 : r);
    enc->last_events = (uint8_t)((p->intra ? PEPFAP_FBA_EV_INTRA : 0u) |
                                 (p->start_code ? PEPFAP_FBA_EV_START_CODE : 0u) |
                                 ((enc->cfg.flags & PEPFAP_FBA_START_CODES) && !p->start_code &&
                                  (!(enc->cfg.flags & PEPFAP_FBA_SC_INTRA) || p->natural_intra)
                                      ? PEPFAP_FBA_EV_SC_OMITTED : 0u) |
                                 (p->intra && !p->natural_intra ? PEPFAP_FBA_EV_FORCED_INTRA : 0u) |
                                 (p->nudge_seg != SEG_NONE ? PEPFAP_FBA_EV_NUDGED : 0u));
    return r > 0 ? PEPFAP_CLAMPED : PEPFAP_OK;
}

pepfap_err_t pepfap_fba_enc_frame(pepfap_fba_enc_t *enc, const pepfap_fap_frame_t *frame,
                                  uint8_t *out, size_t cap, size_t *len)
{
    plan_t p;
    if (!enc || !frame || !len)
        return PEPFAP_ERR_NULL;
    if ((enc->state & ST_ENDED) || enc->cfg.frame_rate == 0u) /* ended, or never initialised */
        return PEPFAP_ERR_STATE;
    make_plan(enc, frame, &p);
    return frame_common(enc, frame, &p, out, cap, len);
}

/* Issue 18: would the last frame vanish? A decoder checks nextbits_bytealigned() for a start or
 * end code before every frame (spec 5.2). A frame written without a plane start code that lies,
 * with its stuffing, entirely in the byte where the previous frame ended is followed there by
 * the end code: the decoder sees the end code before the frame and never reads it. That frame's
 * bits are all still in the partial byte (nothing of it went out), so end() can move it behind a
 * plane start code instead (SPEC.md 2.4). */
static int last_frame_hidden(const pepfap_fba_enc_t *enc)
{
    return !(enc->cfg.flags & PEPFAP_FBA_INTEGRITY) && enc->frames > 0u &&
           !(enc->last_events & PEPFAP_FBA_EV_START_CODE) && enc->last_bits > 0u &&
           enc->last_bits <= enc->nacc;
}

/* The bit writer state before the last frame, and that frame's bits (last_frame_hidden()). */
static void split_last_frame(const pepfap_fba_enc_t *enc, uint8_t *acc, uint8_t *nacc, uint8_t *bits)
{
    unsigned n = enc->last_bits, before = (unsigned)enc->nacc - n;
    *bits = (uint8_t)(((unsigned)enc->acc >> (8u - enc->nacc)) & ((1u << n) - 1u));
    *acc = (uint8_t)(before ? (unsigned)enc->acc & (0xFFu << (8u - before)) & 0xFFu : 0u);
    *nacc = (uint8_t)before;
}

/* The moved last frame: next_start_code after the previous frame, a plane start code, the frame's
 * bits again (the same bits: nothing in them depends on where they lie), its false-stuffing
 * window. The previous frame's window is closed by the stuffing's "01": the last frame is a
 * short inter frame, so its own "001" header did not trip that window, i.e. it is not 1 or 2
 * bits long. */
static void write_moved_frame(const pepfap_fba_enc_t *enc, fba_bitw_t *w, uint8_t *out, size_t cap)
{
    uint8_t acc, nacc, bits;
    split_last_frame(enc, &acc, &nacc, &bits);
    fba_bitw_init(w, out, cap, acc, nacc, 0);
    fba_bitw_next_start_code(w);
    fba_bitw_raw_bits(w, FBA_PLANE_START_CODE, 32);
    fba_bitw_raw_bits(w, bits, enc->last_bits);
    w->watch = enc->watch;
}

/* Object start code if no frame went out, the empty intra frame if the tail would trip the
 * false-stuffing window (SPEC.md 7), next_start_code (not in integrity streams) and the end
 * code. */
static void write_tail(const pepfap_fba_enc_t *enc, int empty_frame, fba_bitw_t *w)
{
    if (empty_frame) {
        /* What encode_pass() writes for an intra frame with nothing masked and no start code,
         * without a 300-byte pepfap_fap_frame_t on a small stack. A window is open only after a
         * frame, so the object start code is already out. */
        uint8_t none[PEPFAP_MASK_BYTES] = {0};
        fba_arith_enc_t ae;
        fba_bitw_raw(w, 1u); /* is_intra */
        fba_bitw_raw_bits(w, FBA_PARAMSET_FAP, 2);
        write_intra_header(w, &enc->cfg, none, tables_due(enc, none), 0u);
        fba_arith_enc_start(&ae, w); /* the empty low-level segment: "01" */
        fba_arith_enc_flush(&ae, w, SEG_LOW_LEVEL);
    } else if (!(enc->state & ST_STARTED)) {
        fba_bitw_raw_bits(w, FBA_OBJECT_START_CODE, 32);
    }
    if (!(enc->cfg.flags & PEPFAP_FBA_INTEGRITY))
        fba_bitw_next_start_code(w);
    fba_bitw_raw_bits(w, FBA_END_CODE, 32);
}

pepfap_err_t pepfap_fba_enc_end(pepfap_fba_enc_t *enc, uint8_t *out, size_t cap, size_t *len)
{
    fba_bitw_t w;
    int empty_frame, move = 0;
    if (!enc || !len)
        return PEPFAP_ERR_NULL;
    if ((enc->state & ST_ENDED) || enc->cfg.frame_rate == 0u) /* ended, or never initialised */
        return PEPFAP_ERR_STATE;
    if (last_frame_hidden(enc)) {
        write_moved_frame(enc, &w, NULL, 0);
        move = !stuffing_trips(&w);
        /* Otherwise (not seen: the stuffing after the frame trips its window wherever it lies)
         * the empty intra frame follows it, which makes it visible too. */
    }
    if (!move)
        fba_bitw_init(&w, NULL, 0, enc->acc, enc->nacc, enc->watch);
    empty_frame = !(enc->cfg.flags & PEPFAP_FBA_INTEGRITY) && (stuffing_trips(&w) || (!move && last_frame_hidden(enc)));
    write_tail(enc, empty_frame, &w);
    if (!out) {
        *len = w.len;
        return PEPFAP_OK;
    }
    if (w.len > cap)
        return PEPFAP_ERR_BUF_SMALL;
    if (move)
        write_moved_frame(enc, &w, out, cap);
    else
        fba_bitw_init(&w, out, cap, enc->acc, enc->nacc, enc->watch);
    write_tail(enc, empty_frame, &w);
    *len = w.len;
    if (empty_frame) {
        enc->frames++;
        enc->last_events = PEPFAP_FBA_EV_INTRA | PEPFAP_FBA_EV_FORCED_INTRA;
    }
    enc->state = (uint8_t)(enc->state | ST_ENDED | ST_STARTED);
    enc->acc = 0;
    enc->nacc = 0;
    enc->watch = 0;
    return PEPFAP_OK;
}
