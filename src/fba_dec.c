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

enum { ST_HUNT = 0, ST_SYNCED = 1 };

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

/* Symbol range [min, max] in levels of model `param`, intra or inter, for the current state. */
static void param_range(const pepfap_fba_dec_t *dec, unsigned param, int inter, int32_t *min, int32_t *max)
{
    if (param < FBA_NUM_SUB) {
        int16_t lo, hi;
        fba_sub_range(param, dec->fap_quant, inter, &lo, &hi);
        *min = lo;
        *max = hi;
    } else {
        const pepfap_fba_dec_range_t *rg = inter ? &dec->prange[param - FBA_NUM_SUB] : &dec->irange[param - FBA_NUM_SUB];
        *min = rg->min;
        *max = rg->max;
    }
}

/* Words of the inter table of parameter p: the number of its inter symbols. */
static uint32_t model_words(const pepfap_fba_dec_t *dec, unsigned p)
{
    int32_t lo, hi;
    param_range(dec, p, 1, &lo, &hi);
    return (uint32_t)(hi - lo) + 1u;
}

/* Lays the inter tables of the coded parameters out in the model memory, one after the other in
 * parameter order (sub-values 0..6, then FAP 3..68), all uniform (spec 7: every intra frame
 * resets them). A frame codes its parameters in that same order, so it finds each table at a
 * running offset and no table of offsets is kept. */
static void bind_models(pepfap_fba_dec_t *dec)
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

/* ---- the frame parser ------------------------------------------------------------------------ */

typedef pepfap_fba_dec_partial_t frame_hdr_t;

/* One symbol of model `param`; *q = its level (symbol + range min). Inter frames: the table is
 * at h->model_off; the caller moves that on once the symbol is complete. */
static pepfap_err_t decode_symbol(pepfap_fba_dec_t *dec, fba_arith_dec_t *ad, fba_bitr_t *r, frame_hdr_t *h,
                                  unsigned param, int32_t *q)
{
    int inter = !h->is_intra;
    int32_t lo, hi, cum;
    uint32_t n;
    uint16_t s, total;
    fba_model_t m;
    param_range(dec, param, inter, &lo, &hi);
    n = (uint32_t)(hi - lo) + 1u;
    if (inter) {
        m.cumul = dec->cfg.model_mem + h->model_off;
        m.n = (uint16_t)n;
    } else {
        fba_model_uniform(&m, (uint16_t)n);
    }
    total = fba_model_total(&m);
    cum = fba_arith_dec_target(ad, total);
    if (cum < 0)
        return (pepfap_err_t)cum;
    s = fba_model_find(&m, (uint16_t)cum);
    if (s >= m.n)
        return PEPFAP_ERR_SYMBOL;
    if (inter)
        h->sym[param] = s;
    *q = (int32_t)s + lo;
    return fba_arith_dec_consume(ad, r, fba_model_cumul(&m, s), fba_model_cumul(&m, (uint16_t)(s + 1u)), total);
}

/* The segment of FAP 1 (first = FBA_SUB_VIS_SEL1, 3 sub-values) or FAP 2 (FBA_SUB_EXP_SEL1, 4). */
static pepfap_err_t decode_sub_segment(pepfap_fba_dec_t *dec, fba_bitr_t *r, frame_hdr_t *h, unsigned first,
                                       unsigned count)
{
    fba_arith_dec_t ad;
    int32_t val[4];
    unsigned k;
    pepfap_err_t e = fba_arith_dec_reset(&ad, r);
    if (e != PEPFAP_OK)
        return e;
    if (first == FBA_SUB_VIS_SEL1) {
        val[0] = dec->work.viseme.select1;
        val[1] = dec->work.viseme.select2;
        val[2] = dec->work.viseme.blend;
        val[3] = 0;
    } else {
        val[0] = dec->work.expression.select1;
        val[1] = dec->work.expression.intensity1;
        val[2] = dec->work.expression.select2;
        val[3] = dec->work.expression.intensity2;
    }
    for (k = 0; k < count; k++) {
        unsigned sub = first + k;
        uint32_t st = fba_step_sub(sub, dec->fap_quant);
        int32_t lo, hi, q;
        e = decode_symbol(dec, &ad, r, h, sub, &q);
        if (e != PEPFAP_OK)
            return e;
        if (!h->is_intra)
            h->model_off += model_words(dec, sub);
        param_range(dec, sub, 0, &lo, &hi);
        if (h->is_intra)
            val[k] = fba_dequant(q, st);
        else
            val[k] = fba_clamp32(val[k] + fba_dequant(q, st), fba_dequant(lo, st), fba_dequant(hi, st), &h->clamped);
    }
    fba_bitr_rewind_segment(r);
    if (first == FBA_SUB_VIS_SEL1) {
        dec->work.viseme.select1 = (uint8_t)val[0];
        dec->work.viseme.select2 = (uint8_t)val[1];
        dec->work.viseme.blend = (uint8_t)val[2];
        dec->work.viseme.def = (uint8_t)fba_bitr_bit(r);
    } else {
        dec->work.expression.select1 = (uint8_t)val[0];
        dec->work.expression.intensity1 = (uint8_t)val[1];
        dec->work.expression.select2 = (uint8_t)val[2];
        dec->work.expression.intensity2 = (uint8_t)val[3];
        dec->work.expression.init_face = (uint8_t)fba_bitr_bit(r);
        dec->work.expression.def = (uint8_t)fba_bitr_bit(r);
    }
    return PEPFAP_OK;
}

/* The low-level segment: one symbol per coded FAP 3..68 (spec 5.7). It always exists.
 * Before each symbol the decoder state is kept in h (the resume point); when the input runs out
 * the loop stops before touching the value, and the next attempt continues from there. */
static pepfap_err_t decode_ll_segment(pepfap_fba_dec_t *dec, fba_bitr_t *r, frame_hdr_t *h, int resume)
{
    fba_arith_dec_t ad;
    unsigned idx = FBA_FIRST_LL;
    pepfap_err_t e;
    if (resume) {
        idx = h->next_idx;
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
    for (; idx < PEPFAP_NUM_FAPS; idx++) {
        const pepfap_fba_dec_range_t *ir = &dec->irange[idx - FBA_FIRST_LL];
        uint32_t st;
        int32_t q;
        if (!fba_mask_bit(dec->group_mask, idx))
            continue;
        h->resumable = 1;
        h->next_idx = (uint8_t)idx;
        h->pos = r->pos;
        h->zero_run = r->zero_run;
        h->low = ad.low;
        h->high = ad.high;
        h->code = ad.code;
        e = decode_symbol(dec, &ad, r, h, FBA_NUM_SUB + idx - FBA_FIRST_LL, &q);
        if (r->short_read) /* whatever e says: not real, the bits are missing */
            return PEPFAP_OK;
        if (e != PEPFAP_OK)
            return e;
        if (!h->is_intra)
            h->model_off += model_words(dec, FBA_NUM_SUB + idx - FBA_FIRST_LL);
        st = fba_step_ll(idx, dec->fap_quant);
        if (h->is_intra)
            dec->work.value[idx] = fba_dequant(q, st);
        else
            dec->work.value[idx] = fba_clamp32(dec->work.value[idx] + fba_dequant(q, st), fba_dequant(ir->min, st),
                                           fba_dequant(ir->max, st), &h->clamped);
    }
    /* Past the last symbol: a later attempt (look-ahead or integrity bytes missing) resumes here. */
    h->resumable = 1;
    h->next_idx = PEPFAP_NUM_FAPS;
    h->pos = r->pos;
    h->zero_run = r->zero_run;
    h->low = ad.low;
    h->high = ad.high;
    h->code = ad.code;
    fba_bitr_rewind_segment(r);
    return PEPFAP_OK;
}

/* Range tables and the once-only defaults (spec 5.5). */
static pepfap_err_t decode_ranges(pepfap_fba_dec_t *dec, fba_bitr_t *r, const unsigned flags[4])
{
    unsigned t, idx, g;
    /* The reference decoder derives the defaults once, at the first intra frame, guarded by the
     * entries of FAP 4 (array index 3) being 0. We fill them in before reading the tables of
     * that frame, so a table overwrites the coded FAPs and the others keep their defaults. */
    for (t = 0; t < 2u; t++) {
        pepfap_fba_dec_range_t *tab = t ? dec->prange : dec->irange;
        if (tab[1].max != 0 || tab[1].min != 0)
            continue;
        for (idx = FBA_FIRST_LL; idx < PEPFAP_NUM_FAPS; idx++) {
            int16_t v = fba_range_levels(fba_default_range_v(idx, (int)t), dec->fap_quant);
            tab[idx - FBA_FIRST_LL].max = v;
            tab[idx - FBA_FIRST_LL].min = (int16_t)-v;
        }
    }
    /* Tables in the order intra max, intra min, inter max, inter min; a marker before every
     * fourth FAP of a group, coded or not; a 5-bit code per coded FAP. */
    for (t = 0; t < 4u; t++) {
        unsigned j = 0;
        if (!flags[t])
            continue;
        g = 1;
        for (idx = FBA_FIRST_LL; idx < PEPFAP_NUM_FAPS; idx++) {
            if (idx == fba_group_first(g)) {
                j = 0;
                g++;
            }
            if (j % 4u == 0u && fba_bitr_bit(r) != 1u)
                return PEPFAP_ERR_MARKER;
            if (fba_mask_bit(dec->group_mask, idx)) {
                int16_t v = fba_range_levels((unsigned)fba_bitr_bits(r, 5), dec->fap_quant);
                pepfap_fba_dec_range_t *rg = (t < 2u) ? &dec->irange[idx - FBA_FIRST_LL] : &dec->prange[idx - FBA_FIRST_LL];
                if (t % 2u == 0u)
                    rg->max = v;
                else
                    rg->min = (int16_t)-v;
            }
            j++;
        }
    }
    return PEPFAP_OK;
}

/* The FAP data header of an intra frame (spec 5.4), up to and including the range tables. */
static pepfap_err_t decode_intra_header(pepfap_fba_dec_t *dec, fba_bitr_t *r)
{
    unsigned g, idx, flags[4], k;
    memcpy(dec->irange, dec->irange_ok, sizeof dec->irange);
    memcpy(dec->prange, dec->prange_ok, sizeof dec->prange);
    dec->fap_quant = (uint8_t)fba_bitr_bits(r, 5);
    for (g = 1; g <= PEPFAP_NUM_FAP_GROUPS; g++) {
        unsigned type;
        if (fba_bitr_bit(r) != 1u)
            return PEPFAP_ERR_MARKER;
        type = (unsigned)fba_bitr_bits(r, 2);
        for (idx = fba_group_first(g - 1u); idx < fba_group_first(g); idx++) {
            unsigned bit = (type == 3u) ? 1u : (type == 0u) ? 0u : fba_bitr_bit(r);
            set_mask(dec->group_mask, idx, bit);
        }
    }
    dec->gender = (uint8_t)fba_bitr_bit(r);
    if (fba_bitr_bit(r) != 0u) /* coding_type 1: DCT, no syntax available (spec 10) */
        return PEPFAP_ERR_UNSUPPORTED;
    for (k = 0; k < 4u; k++)
        flags[k] = fba_bitr_bit(r);
    return decode_ranges(dec, r, flags);
}

/* The integrity field of SPEC.md section 6, after the frame's last bit: '1' stuffing to the byte
 * boundary (a whole 0xFF when aligned), then the big-endian CRC-16/CCITT-FALSE of every byte from
 * the plane start code through the stuffing. */
static pepfap_err_t check_integrity(const pepfap_fba_dec_t *dec, fba_bitr_t *r, uint32_t frame_start)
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
    crc = fba_crc16(FBA_CRC_INIT, dec->cfg.buf + sc_byte, (size_t)((r->pos - 16u) / 8u - sc_byte));
    return crc == crc_sent ? PEPFAP_OK : PEPFAP_ERR_INTEGRITY;
}

/* One frame from r->pos (after any plane start code). */
static pepfap_err_t decode_frame(pepfap_fba_dec_t *dec, fba_bitr_t *r, frame_hdr_t *h, uint32_t frame_start,
                                int resume)
{
    unsigned mask;
    pepfap_err_t e;
    if (resume)
        goto low_level;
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
            h->skip += chunk;
        } while (chunk == 15u && !r->short_read);
    }
    if (r->short_read)
        return PEPFAP_OK;
    if (!h->is_intra && !dec->have_intra)
        return PEPFAP_ERR_NO_INTRA;
    if (h->is_intra) {
        e = decode_intra_header(dec, r);
        if (e != PEPFAP_OK || r->short_read)
            return e;
    } else {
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

static void reset_stream_state(pepfap_fba_dec_t *dec)
{
    dec->have_intra = 0;
    dec->part.resumable = 0;
    memset(dec->irange, 0, sizeof dec->irange);
    memset(dec->prange, 0, sizeof dec->prange);
    memset(dec->irange_ok, 0, sizeof dec->irange_ok);
    memset(dec->prange_ok, 0, sizeof dec->prange_ok);
    memset(dec->group_mask, 0, sizeof dec->group_mask);
    pepfap_fap_clear(&dec->recon);
    dec->have_rate = 0;
    dec->rate16 = 30u * 16u;
    dec->rate_offset = 0;
    dec->time_ms = 0;
    dec->time_rem = 0;
    dec->number = 0;
    dec->emitted_any = 0;
}

pepfap_err_t pepfap_fba_dec_init(pepfap_fba_dec_t *dec, const pepfap_fba_dec_config_t *cfg)
{
    if (!dec || !cfg || !cfg->buf)
        return PEPFAP_ERR_NULL;
    if (cfg->buf_size < PEPFAP_FBADEC_MIN_BUF || (cfg->flags & ~(unsigned)PEPFAP_FBADEC_INTEGRITY))
        return PEPFAP_ERR_ARG;
    memset(dec, 0, sizeof *dec);
    dec->cfg = *cfg;
    dec->state = ST_HUNT;
    reset_stream_state(dec);
    return PEPFAP_OK;
}

/* Bytes before the current position that compaction must keep: the plane start code that the
 * hunt stopped after (the integrity CRC of SPEC.md 6 covers it). Any other start code of the
 * frame lies at or after the current position. */
static uint32_t compact_keep(const pepfap_fba_dec_t *dec)
{
    return dec->after_plane_code ? 4u : 0u;
}

/* The buffer is full and compaction cannot free a byte: the frame does not fit. */
static int buffer_stuck(const pepfap_fba_dec_t *dec)
{
    return dec->fill == dec->cfg.buf_size && (dec->pos >> 3) <= compact_keep(dec);
}

/* Drops the bytes before the current position (they are parsed or skipped). */
static void compact(pepfap_fba_dec_t *dec)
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

pepfap_err_t pepfap_fba_dec_feed(pepfap_fba_dec_t *dec, const uint8_t *data, size_t len, size_t *consumed)
{
    size_t room;
    if (!dec || !consumed || (!data && len))
        return PEPFAP_ERR_NULL;
    *consumed = 0;
    if (dec->finished)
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

pepfap_err_t pepfap_fba_dec_finish(pepfap_fba_dec_t *dec)
{
    if (!dec)
        return PEPFAP_ERR_NULL;
    dec->finished = 1;
    return PEPFAP_OK;
}

const pepfap_fba_dec_stats_t *pepfap_fba_dec_stats(const pepfap_fba_dec_t *dec)
{
    return dec ? &dec->stats : NULL;
}

static pepfap_err_t fail(pepfap_fba_dec_t *dec, pepfap_err_t e, uint32_t hunt_from)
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

/* Looks for a start code at byte positions from dec->pos. Returns PEPFAP_OK when synced (an
 * object start code, or a plane start code followed by an intra frame), PEPFAP_END on an end
 * code, PEPFAP_NEED_INPUT otherwise. */
static pepfap_err_t hunt(pepfap_fba_dec_t *dec)
{
    const uint8_t *b = dec->cfg.buf;
    uint32_t i = (dec->pos + 7u) >> 3, start = i;
    pepfap_err_t res = PEPFAP_NEED_INPUT;
    for (; i + 4u <= dec->fill; i++) {
        uint8_t c;
        if (b[i] != 0u || b[i + 1u] != 0u || b[i + 2u] != 1u)
            continue;
        c = b[i + 3u];
        if (c == (SC_END & 0xFFu)) {
            dec->pos = (i + 4u) * 8u;
            dec->stats.end_codes++;
            reset_stream_state(dec);
            res = PEPFAP_END;
            break;
        }
        if (c == (SC_OBJECT & 0xFFu) || c == (SC_OBJECT_OLD & 0xFFu)) {
            reset_stream_state(dec);
            dec->pos = (i + 4u) * 8u;
            dec->state = ST_SYNCED;
            dec->after_plane_code = 0;
            res = PEPFAP_OK;
            break;
        }
        if (c == (SC_PLANE & 0xFFu) || c == (SC_PLANE_OLD & 0xFFu)) {
            if (i + 5u > dec->fill)
                break; /* wait for the is_intra bit */
            if (b[i + 4u] & 0x80u) {
                dec->pos = (i + 4u) * 8u;
                dec->state = ST_SYNCED;
                dec->after_plane_code = 1;
                res = PEPFAP_OK;
                break;
            }
        }
    }
    if (res == PEPFAP_NEED_INPUT) {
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

/* Time, frame number and frame rate of an accepted frame. */
static void advance_time(pepfap_fba_dec_t *dec, const frame_hdr_t *h, pepfap_fba_dec_info_t *info)
{
    uint32_t skip = h->skip > 65535u ? 65535u : h->skip;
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
        dec->time_rem += frames * (dec->rate_offset ? 16016u : 16000u);
        dec->time_ms += dec->time_rem / rate16;
        dec->time_rem %= rate16;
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

/* Does a byte-aligned start code we recognise begin in the frame's bytes, after its first byte
 * and at or before last_byte? Then the frame was cut short by the next start code (whatever it
 * parsed to), or it ran over one while misparsing damage.
 * A stream the reference decoder reads correctly does not emulate a start code inside a frame
 * (its arithmetic data has at most 22 zeros in a row; see SPEC.md for the one contrived
 * exception at a segment end), so this costs nothing on valid streams and keeps a damaged frame
 * from swallowing the start code the decoder must resume at. */
static int span_has_start_code(const pepfap_fba_dec_t *dec, uint32_t from_bit, uint32_t last_byte)
{
    uint32_t i = (from_bit >> 3) + 1u;
    const uint8_t *b = dec->cfg.buf;
    for (; i <= last_byte && i + 4u <= dec->fill; i++) {
        uint8_t c = b[i + 3u];
        if (b[i] == 0u && b[i + 1u] == 0u && b[i + 2u] == 1u &&
            (c == 0xBAu || c == 0xBBu || c == 0xB1u || c == 0x01u || c == 0x03u))
            return 1;
    }
    return 0;
}

pepfap_err_t pepfap_fba_dec_poll(pepfap_fba_dec_t *dec, pepfap_fap_frame_t *frame, pepfap_fba_dec_info_t *info)
{
    fba_bitr_t r;
    frame_hdr_t *h;
    uint32_t prev_end, frame_start;
    pepfap_err_t e;
    unsigned k;
    int start_code = 0, resume;

    if (!dec || !frame)
        return PEPFAP_ERR_NULL;
    h = &dec->part;
    if (dec->state == ST_HUNT) {
        e = hunt(dec);
        if (e == PEPFAP_NEED_INPUT && dec->finished)
            return PEPFAP_END;
        if (e != PEPFAP_OK)
            return e;
    }
    fba_bitr_init(&r, dec->cfg.buf, dec->fill, dec->pos);
    prev_end = dec->pos;
    frame_start = dec->pos;
    if (dec->after_plane_code) {
        start_code = 1;
    } else {
        /* nextbits_bytealigned(): 32 bits after the stuffing (spec 5.2). Integrity streams have
         * no stuffing between frames: the start code follows the CRC directly (SPEC.md 6). */
        int integrity = (dec->cfg.flags & PEPFAP_FBADEC_INTEGRITY) != 0;
        uint32_t a = integrity ? dec->pos : fba_bitr_next_aligned(dec->pos);
        int ok;
        uint32_t v = fba_bitr_peek32_at(&r, a, &ok);
        if (!ok) {
            if (!dec->finished)
                return PEPFAP_NEED_INPUT;
            if (a >= r.end) { /* at most the stuffing of a last byte is left */
                dec->pos = (uint32_t)dec->fill * 8u;
                return PEPFAP_END;
            }
        } else if (v == SC_PLANE || v == SC_PLANE_OLD) {
            frame_start = a + 32u;
            start_code = 1;
        } else if (v == SC_END) {
            dec->pos = a + 32u;
            dec->stats.end_codes++;
            dec->state = ST_HUNT;
            reset_stream_state(dec);
            return PEPFAP_END;
        } else if (integrity) { /* every integrity frame has its start code */
            return fail(dec, PEPFAP_ERR_INTEGRITY, dec->pos);
        }
        if (!ok && integrity)
            return fail(dec, PEPFAP_ERR_TRUNCATED, (uint32_t)dec->fill * 8u);
    }
    /* Continue the last attempt of this frame if it got into the low-level segment. */
    resume = h->resumable && h->frame_start == frame_start;
    if (!resume) {
        memset(h, 0, sizeof *h);
        h->frame_start = frame_start;
        memcpy(&dec->work, &dec->recon, sizeof dec->work);
    }
    h->start_code = (uint8_t)start_code;
    r.pos = frame_start;
    e = decode_frame(dec, &r, h, frame_start, resume);
    if (r.short_read) {
        /* Some bit was not there. Before finish() the same frame is tried again with more bytes
         * (whatever error the missing bits caused is not real); after it, the frame is cut
         * short, unless only arithmetic look-ahead beyond the frame was missing. */
        if (!dec->finished) {
            if (buffer_stuck(dec))
                return fail(dec, PEPFAP_ERR_OVERFLOW, frame_start + 8u);
            return PEPFAP_NEED_INPUT;
        }
        if (e != PEPFAP_OK || r.pos > r.end)
            return fail(dec, PEPFAP_ERR_TRUNCATED, (uint32_t)dec->fill * 8u);
    }
    /* A fixed field broken by the zeros of a start code that begins in the bytes read (or the
     * next byte) means the frame was cut short by that code: PEPFAP_ERR_TRUNCATED. Other errors
     * keep their names: a stuffing error looks exactly like the reference decoder's false
     * stuffing in the look-ahead (spec 14.6), and an unsupported or inter-before-intra frame
     * followed by a start code is just that. The check waits for the code's bytes, so that the
     * same input gives the same result however it is cut into pieces. An accepted frame must not
     * contain a start code at all (start codes after r.pos belong to what follows). */
    if (e != PEPFAP_OK) {
        uint32_t last = (r.pos - 1u) >> 3;
        if (e == PEPFAP_ERR_MARKER || e == PEPFAP_ERR_SYNTAX) {
            if (last + 5u > dec->fill && !dec->finished && !buffer_stuck(dec))
                return PEPFAP_NEED_INPUT;
            if (span_has_start_code(dec, frame_start, last + 1u))
                e = PEPFAP_ERR_TRUNCATED;
        }
        return fail(dec, e, frame_start);
    }
    if ((r.pos >> 3) >= 4u && span_has_start_code(dec, frame_start, (r.pos >> 3) - 4u))
        return fail(dec, PEPFAP_ERR_TRUNCATED, frame_start);

    /* Accepted. */
    dec->after_plane_code = 0;
    h->resumable = 0;
    if (!h->is_intra) {
        uint32_t off = 0;
        for (k = 0; k < NUM_PARAMS; k++) {
            fba_model_t m;
            if (!fba_mask_bit(dec->group_mask, param_fap(k)))
                continue;
            m.cumul = dec->cfg.model_mem + off;
            m.n = (uint16_t)model_words(dec, k);
            off += m.n;
            fba_model_update(&m, h->sym[k]);
        }
    }
    if (h->is_intra) {
        /* The inter models restart uniform at every intra frame (spec 7); they are laid out at
         * the first inter frame that needs them (an intra-only stream never pays for that). */
        dec->models_bound = 0;
        memcpy(dec->irange_ok, dec->irange, sizeof dec->irange_ok);
        memcpy(dec->prange_ok, dec->prange, sizeof dec->prange_ok);
        dec->have_intra = 1;
        dec->stats.intra_frames++;
        if (dec->pending_resync) {
            dec->pending_resync = 0;
            dec->stats.resyncs++;
        }
    }
    if (h->clamped)
        dec->stats.clamped++;
    memcpy(dec->work.mask, dec->group_mask, sizeof dec->work.mask);
    memcpy(&dec->recon, &dec->work, sizeof dec->recon);
    memcpy(frame, &dec->work, sizeof *frame);
    /* The internal blend / intensities may reach B * fap_quant (up to 75); the output is 0..63. */
    if (frame->viseme.blend > 63u)
        frame->viseme.blend = 63u;
    if (frame->expression.intensity1 > 63u)
        frame->expression.intensity1 = 63u;
    if (frame->expression.intensity2 > 63u)
        frame->expression.intensity2 = 63u;
    dec->stats.frames++;
    advance_time(dec, h, info);
    if (info)
        info->bits = r.pos - prev_end;
    dec->pos = r.pos;
    return PEPFAP_FRAME;
}
