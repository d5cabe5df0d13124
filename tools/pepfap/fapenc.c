/* SPDX-License-Identifier: Zlib */
/* Host encoding of a .fap sequence: see fapenc.h and SPEC.md 4.3, 12.1. */
#include "fapenc.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define NT 4 /* tables: intra max, intra min, inter max, inter min (PEPFAP_FBA_KEEP_* bit order) */

void fapenc_opts_default(fapenc_opts_t *o)
{
    pepfap_fba_config_default(&o->cfg);
    o->fitted = 1;
    o->keep = 1;
    o->place = 1;
    o->lr = 1;
    o->unflagged_zero = 1;
}

static uint8_t *table(pepfap_fba_ranges_t *r, unsigned t)
{
    return t == 0 ? r->intra_max : t == 1 ? r->intra_min : t == 2 ? r->inter_max : r->inter_min;
}

static int mask_ll(const uint8_t *mask, unsigned i)
{
    return (mask[i >> 3] >> (i & 7u)) & 1;
}

static void mask_put(uint8_t *mask, unsigned i, int on)
{
    if (on)
        mask[i >> 3] = (uint8_t)(mask[i >> 3] | (1u << (i & 7u)));
    else
        mask[i >> 3] = (uint8_t)(mask[i >> 3] & ~(1u << (i & 7u)));
}

/* Left/right FAP pairs (spec section 2 names: ..._l_... then ..._r_...): FAP numbers of the left
 * side, the right one is the next. MPEG-4 decoders ([DEC]'s interpolateLR) copy a pair's masked
 * side to the other when only one side is masked (SPEC.md 4.3). */
static const uint8_t lr_left[] = {6, 8, 10, 12, 19, 21, 23, 25, 27, 29, 31, 33, 35, 37, 39, 41, 53, 55,
                                  57, 59, 61, 65, 67};
#define NUM_LR (sizeof lr_left / sizeof lr_left[0])

/* The pair rule on a period's mask (array indices: FAP number - 1): never exactly one side of a
 * pair masked unless the two sides mean the same value in every frame; with o->lr, such a pair
 * is coded by its left side alone. Returns the number of right sides left to the decoder's copy,
 * and marks them in lr_filled. */
static unsigned pair_rule(const pepfap_fap_frame_t *frames, size_t a, size_t b, int lr, uint8_t *mask,
                          uint8_t *lr_filled)
{
    unsigned k, filled = 0;
    size_t f;
    for (k = 0; k < NUM_LR; k++) {
        unsigned l = lr_left[k] - 1u, r = l + 1u;
        int sym = 1;
        if (lr_filled)
            lr_filled[r] = 0;
        if (!mask_ll(mask, l) && !mask_ll(mask, r))
            continue;
        for (f = a; f < b && sym; f++)
            sym = frames[f].value[l] == frames[f].value[r];
        mask_put(mask, l, 1);
        mask_put(mask, r, !(lr && sym));
        if (lr && sym) {
            filled++;
            if (lr_filled)
                lr_filled[r] = 1;
        }
    }
    return filled;
}

typedef struct {
    pepfap_fba_enc_t enc;
    uint16_t *work;
    size_t words;
    uint8_t *buf;
    fapenc_stats_t st;
} runner_t;

/* Codes frames[0..n-1] with enc (a copy for trials); bytes to wr (NULL: dropped). */
static pepfap_err_t code_frames(pepfap_fba_enc_t *enc, const pepfap_fap_frame_t *frames, size_t n,
                                uint8_t *buf, size_t cap, fapenc_write_fn wr, void *ctx,
                                fapenc_stats_t *st, int *write_failed)
{
    size_t k, len;
    pepfap_err_t e;
    for (k = 0; k < n; k++) {
        e = pepfap_fba_enc_frame(enc, &frames[k], buf, cap, &len);
        if (e < 0)
            return e;
        st->frames++;
        st->bits += enc->last_bits;
        st->clamped += enc->last_clamped;
        st->intra += (enc->last_events & PEPFAP_FBA_EV_INTRA) != 0;
        st->nudged += (enc->last_events & PEPFAP_FBA_EV_NUDGED) != 0;
        st->forced += (enc->last_events & PEPFAP_FBA_EV_FORCED_INTRA) != 0;
        st->omitted += (enc->last_events & PEPFAP_FBA_EV_SC_OMITTED) != 0;
        if (wr && len && wr(ctx, buf, len) != 0) {
            *write_failed = 1;
            return PEPFAP_ERR_ARG;
        }
    }
    return PEPFAP_OK;
}

/* Does value x need coding when the decoder holds `held` (within half a step, it shows x)? */
static int differs(const pepfap_fap_frame_t *f, unsigned i, int32_t held, unsigned q)
{
    pepfap_fap_info_t info;
    int64_t d = (int64_t)f->value[i] - held, step;
    if (d == 0)
        return 0;
    if (q == 0 || pepfap_fap_info(i + 1u, &info) != PEPFAP_OK)
        return 1;
    step = (int64_t)info.qp * q;
    return 2 * (d < 0 ? -d : d) >= step;
}

/* The range code of a default range magnitude (spec section 2: rounded up to 60 levels). */
static uint8_t default_code(unsigned magnitude)
{
    unsigned v = (magnitude + 59u) / 60u;
    return (uint8_t)(v > 31u ? 31u : v);
}

/* gi, gp (NULL: fitted to each period): per period, the intra / inter tables to send when they
 * are sent (wider ones, fitted to a window of periods, let later periods leave them out). */
/* force: where a window begins (every wi-th / wp-th period; the first one for the window to the
 * end), its intra (bit 0) / inter (bit 1) tables are sent: a choice made period by period sees
 * the cost of a wide table now, not what later periods save by keeping it. */
static int encode_mode(const pepfap_fap_frame_t *frames, size_t count, const fapenc_opts_t *o,
                       const size_t *starts, size_t np,
                       const pepfap_fba_ranges_t *gi, const pepfap_fba_ranges_t *gp, size_t wi,
                       size_t wp, unsigned force,
                       fapenc_write_fn wr, void *ctx, fapenc_stats_t *st, char *err, size_t errlen)
{
    pepfap_fba_config_t cfg = o->cfg, wide;
    pepfap_fba_ranges_t widest, cur, cand, fit;
    pepfap_fba_enc_t enc, trial;
    static uint8_t buf[PEPFAP_FBA_END_BYTES_MAX];
    pepfap_fap_frame_t *per = NULL;
    uint16_t *work = NULL, *scratch = NULL;
    size_t words = 0, a, b, k, period = 0, len, pi;
    /* what the decoder holds: codes per table and FAP, and whether it is known */
    uint8_t held[NT][PEPFAP_NUM_FAPS], known[NT][PEPFAP_NUM_FAPS];
    /* what the decoder shows for each FAP: held_value if its left/right copies persist in its
     * state, held_alt if they are output post-processing only; they differ only for a right side
     * left to the copy, and a FAP is coded whenever its meant value differs from either */
    int32_t held_value[PEPFAP_NUM_FAPS], held_alt[PEPFAP_NUM_FAPS], last[PEPFAP_NUM_FAPS];
    uint8_t lr_filled[PEPFAP_NUM_FAPS];
    uint8_t isent[NT] = {0, 0, 0, 0}; /* a table of this kind was sent (read by a receiver) */
    /* with start codes a receiver may start at any intra frame, holding 0 everywhere: every
     * period codes each FAP that is not 0 in it as well */
    int late_join = (o->cfg.flags & PEPFAP_FBA_START_CODES) != 0u;
    int write_failed = 0, rc = -1, keep_ok, found;
    unsigned i, t, keep, pass, rate_keep;
    uint8_t full_imax[PEPFAP_NUM_FAPS], full_imin[PEPFAP_NUM_FAPS];
    pepfap_err_t e = PEPFAP_OK;

    memset(st, 0, sizeof *st);
    memset(held_value, 0, sizeof held_value);
    memset(held_alt, 0, sizeof held_alt);
    memset(lr_filled, 0, sizeof lr_filled);
    cfg.ranges = NULL;
    cfg.keep_tables = 0;
    if (o->fitted && cfg.profile == PEPFAP_FBA_INTER) {
        cfg.intra_period = 0; /* the periods are placed here */
        cfg.flags = (uint8_t)(cfg.flags | PEPFAP_FBA_FREE_INTER); /* intra tables: see below */
    }
    /* workspace for any ranges: every code 31 */
    memset(&widest, 31, sizeof widest);
    wide = cfg;
    if (o->fitted)
        wide.ranges = &widest;
    if (cfg.profile == PEPFAP_FBA_INTER) {
        words = pepfap_fba_enc_work_words(&wide, NULL);
        work = malloc(words * sizeof *work);
        scratch = malloc(words * sizeof *scratch);
        if (!work || !scratch) {
            snprintf(err, errlen, "out of memory");
            goto done;
        }
    }
    if (pepfap_fba_enc_init(&enc, &cfg, work, words) != PEPFAP_OK) {
        snprintf(err, errlen, "bad configuration");
        goto done;
    }
    if (!o->fitted) {
        /* frame by frame, the library's built-in ranges; each frame's mask: what it flags plus
         * every FAP whose meant value differs from what the decoder holds (the file's meaning,
         * SPEC.md 12.1), and the pair rule (both sides, or the left one of an equal pair) */
        pepfap_fap_frame_t f;
        for (k = 0; k < count; k++) {
            f = frames[k];
            for (i = 2; i < PEPFAP_NUM_FAPS; i++)
                if (differs(&f, i, held_value[i], cfg.fap_quant) || differs(&f, i, held_alt[i], cfg.fap_quant) ||
                    (late_join && differs(&f, i, 0, cfg.fap_quant)))
                    mask_put(f.mask, i, 1);
            st->lr_filled += pair_rule(frames, k, k + 1, o->lr, f.mask, lr_filled);
            e = code_frames(&enc, &f, 1, buf, sizeof buf, wr, ctx, st, &write_failed);
            if (e < 0)
                goto enc_error;
            for (i = 2; i < PEPFAP_NUM_FAPS; i++) { /* held: the value coded, clamped as coded */
                pepfap_fap_info_t info;
                int32_t v = f.value[i], lim;
                if (pepfap_fap_info(i + 1u, &info) == PEPFAP_OK) {
                    lim = (int32_t)(((unsigned)info.intra_range + 59u) / 60u * 60u /
                                    (cfg.fap_quant ? cfg.fap_quant : 1u)) *
                          (int32_t)(cfg.fap_quant ? info.qp * cfg.fap_quant : 1u);
                    v = v > lim ? lim : v < -lim ? -lim : v;
                }
                if (mask_ll(f.mask, i))
                    held_value[i] = held_alt[i] = v;
                else if (lr_filled[i])
                    held_value[i] = held_value[i - 1];
            }
        }
        goto end;
    }

    /* the decoder's default ranges are known (spec section 2; both decoders derive the intra and
     * the inter defaults at the first intra frame, SPEC.md 11.1) */
    memset(known, 0, sizeof known);
    memset(held, 0, sizeof held);
    for (i = 2; i < PEPFAP_NUM_FAPS; i++) {
        pepfap_fap_info_t info;
        if (pepfap_fap_info(i + 1u, &info) == PEPFAP_OK) {
            held[0][i] = held[1][i] = default_code(info.intra_range);
            held[2][i] = held[3][i] = default_code(info.inter_range);
            known[0][i] = known[1][i] = known[2][i] = known[3][i] = 1;
        }
    }
    for (pi = 0; pi < np; pi++)
        if ((pi + 1 < np ? starts[pi + 1] : count) - starts[pi] > period)
            period = (pi + 1 < np ? starts[pi + 1] : count) - starts[pi];
    per = malloc((period ? period : 1) * sizeof *per);
    if (!per) {
        snprintf(err, errlen, "out of memory");
        goto done;
    }
    for (pi = 0; pi < np; pi++) {
        uint8_t mask[PEPFAP_MASK_BYTES] = {0};
        unsigned long best_bits = 0;
        unsigned best_keep = 0;
        uint32_t clamped = 0;
        a = starts[pi];
        b = pi + 1 < np ? starts[pi + 1] : count;
        for (k = a; k < b; k++)
            for (i = 0; i < PEPFAP_MASK_BYTES; i++)
                mask[i] = (uint8_t)(mask[i] | frames[k].mask[i]);
        /* Which low-level FAPs this period codes: those whose value (with the source's meaning
         * of unflagged FAPs, already in value[]) is not what the decoder holds, in some frame.
         * The others it shows right without a bit: flagged or not in the source. */
        for (i = 2; i < PEPFAP_NUM_FAPS; i++) {
            int need = 0;
            for (k = a; k < b && !need; k++)
                need = differs(&frames[k], i, held_value[i], cfg.fap_quant) ||
                       differs(&frames[k], i, held_alt[i], cfg.fap_quant) ||
                       (late_join && differs(&frames[k], i, 0, cfg.fap_quant));
            if (need && !mask_ll(mask, i))
                st->explicit_zero_faps++; /* not flagged in the period: an explicit value */
            mask_put(mask, i, need);
        }
        st->lr_filled += pair_rule(frames, a, b, o->lr, mask, lr_filled);
        for (k = a; k < b; k++) {
            per[k - a] = frames[k];
            memcpy(per[k - a].mask, mask, sizeof mask);
        }
        if (pepfap_fba_fit_ranges(per, b - a, mask, cfg.fap_quant, &fit, &clamped, last) != PEPFAP_OK) {
            snprintf(err, errlen, "range fitting failed");
            goto done;
        }
        /* The intra tables need to hold the intra frame's values only (the encoder codes the
         * inter values within the widest range, PEPFAP_FBA_FREE_INTER; decoders do not clamp
         * inter reconstructions): pass 0 fits them to frame a alone. A trial that clamps more
         * than the fit says cannot be helped (an intra frame forced mid-period against false
         * stuffing or a start-code emulation, SPEC.md 7, holds its values with the intra
         * tables) is not taken; if none is left, pass 1 fits the intra tables to the whole
         * period, as before. */
        memcpy(full_imax, fit.intra_max, sizeof full_imax);
        memcpy(full_imin, fit.intra_min, sizeof full_imin);
        if (cfg.profile == PEPFAP_FBA_INTER) {
            pepfap_fba_ranges_t own;
            if (pepfap_fba_fit_ranges(per, 1, mask, cfg.fap_quant, &own, NULL, NULL) != PEPFAP_OK) {
                snprintf(err, errlen, "range fitting failed");
                goto done;
            }
            memcpy(fit.intra_max, own.intra_max, sizeof fit.intra_max);
            memcpy(fit.intra_min, own.intra_min, sizeof fit.intra_min);
        }
        rate_keep = o->keep && pi > 0 && !(cfg.flags & PEPFAP_FBA_START_CODES) ? PEPFAP_FBA_KEEP_RATE : 0u;
        found = 0;
        for (pass = 0; pass < 2 && !found; pass++)
        for (keep = 0; keep < 16u; keep++) {
            fapenc_stats_t ts;
            int dummy = 0;
            if (pass == 1) {
                memcpy(fit.intra_max, full_imax, sizeof fit.intra_max);
                memcpy(fit.intra_min, full_imin, sizeof fit.intra_min);
            }
            if (pass == 0 && (keep & 3u) && (force & 1u) && gi && pi % wi == 0u)
                continue; /* the window's intra tables go out here */
            if (pass == 0 && (keep & 12u) && (force & 2u) && gp && pi % wp == 0u && b - a > 1u)
                continue;
            /* a one-frame period never reads its inter tables (the next frame is intra again): they
             * may always be left out; other tables only without start codes */
            if (keep && !o->keep)
                break;
            /* With start codes a receiver may start at any intra frame: it holds the defaults
             * only. So a table may be left out only while none of its kind was ever read
             * (everyone has the defaults), an inter table also where nobody reads it. */
            if (cfg.flags & PEPFAP_FBA_START_CODES) {
                int bad_keep = 0;
                for (t = 0; t < NT; t++)
                    bad_keep |= ((keep >> t) & 1u) && isent[t] && !(t >= 2u && b - a == 1u);
                if (bad_keep)
                    continue;
            }
            cand = fit;
            if (gi && pass == 0) {
                memcpy(cand.intra_max, gi[pi].intra_max, sizeof cand.intra_max);
                memcpy(cand.intra_min, gi[pi].intra_min, sizeof cand.intra_min);
            }
            if (gp) {
                memcpy(cand.inter_max, gp[pi].inter_max, sizeof cand.inter_max);
                memcpy(cand.inter_min, gp[pi].inter_min, sizeof cand.inter_min);
            }
            keep_ok = 1;
            for (t = 0; t < NT && keep_ok; t++) {
                if (!((keep >> t) & 1u))
                    continue;
                if (t >= 2u && b - a == 1u)
                    continue; /* unread: nothing to hold */
                for (i = 2; i < PEPFAP_NUM_FAPS; i++)
                    if (mask_ll(mask, i)) {
                        if (!known[t][i] || held[t][i] < table(&fit, t)[i]) {
                            keep_ok = 0;
                            break;
                        }
                        table(&cand, t)[i] = held[t][i];
                    }
            }
            if (!keep_ok)
                continue;
            /* [DEC] recomputes its default ranges at an intra frame while FAP 4's entries of a
             * pair are both 0 (spec 14.4, SPEC.md 11.1): never leave them so, or a table that is
             * not sent again would be replaced by the defaults. (Only a sent entry can be 0 / 0:
             * the held ones never are.) */
            if (mask_ll(mask, 3))
                for (t = 0; t < NT; t += 2)
                    if (table(&cand, t)[3] == 0 && table(&cand, t + 1)[3] == 0)
                        table(&cand, (keep >> t) & 1u ? t + 1 : t)[3] = 1;
            trial = enc;
            trial.work = scratch;
            memset(&ts, 0, sizeof ts);
            if (pepfap_fba_enc_set_ranges(&trial, &cand, (uint8_t)(keep | rate_keep)) != PEPFAP_OK)
                continue;
            if (code_frames(&trial, per, b - a, buf, sizeof buf, NULL, NULL, &ts, &dummy) < 0)
                continue;
            if (ts.clamped > clamped)
                continue; /* a forced intra frame clamped a value (see above) */
            if (!found || ts.bits < best_bits) {
                found = 1;
                best_bits = ts.bits;
                best_keep = keep;
                memcpy(&cur, &cand, sizeof cur); /* note: cur is not in use by enc here */
            }
        }
        if (!found) {
            snprintf(err, errlen, "frame %lu: no table choice codes the period", (unsigned long)a);
            goto done;
        }
        /* cur is read by enc from here to the next period */
        e = pepfap_fba_enc_set_ranges(&enc, &cur, (uint8_t)(best_keep | rate_keep));
        if (e < 0)
            goto enc_error;
        e = code_frames(&enc, per, b - a, buf, sizeof buf, wr, ctx, st, &write_failed);
        if (e < 0)
            goto enc_error;
        for (t = 0; t < NT; t++) {
            if ((best_keep >> t) & 1u) {
                if (t >= 2u && b - a == 1u)
                    st->tables_unread++;
                else
                    st->tables_kept++;
                continue;
            }
            st->tables_sent++;
            isent[t] = 1;
            for (i = 2; i < PEPFAP_NUM_FAPS; i++)
                if (mask_ll(mask, i)) {
                    held[t][i] = table(&cur, t)[i];
                    known[t][i] = 1;
                }
        }
        for (i = 2; i < PEPFAP_NUM_FAPS; i++)
            if (mask_ll(mask, i))
                held_value[i] = held_alt[i] = last[i];
        for (i = 2; i < PEPFAP_NUM_FAPS; i++)
            if (lr_filled[i]) { /* the right side shows the left one's value, clamped alike */
                pepfap_fap_info_t info;
                int64_t lim = (int64_t)(1860u / (cfg.fap_quant ? cfg.fap_quant : 1u));
                if (pepfap_fap_info(i + 1u, &info) == PEPFAP_OK && cfg.fap_quant)
                    lim *= (int64_t)info.qp * cfg.fap_quant;
                held_value[i] = last[i - 1];
                for (k = a; k < b; k++)
                    st->clamped += frames[k].value[i] > lim || frames[k].value[i] < -lim;
            }
    }
end:
    e = pepfap_fba_enc_end(&enc, buf, sizeof buf, &len);
    if (e < 0)
        goto enc_error;
    if (len && wr && wr(ctx, buf, len) != 0) {
        write_failed = 1;
        goto enc_error;
    }
    rc = 0;
    goto done;
enc_error:
    if (write_failed)
        snprintf(err, errlen, "write");
    else
        snprintf(err, errlen, "frame %lu: %s", st->frames, pepfap_strerror(e));
done:
    free(per);
    free(work);
    free(scratch);
    return rc;
}

static void widen(pepfap_fba_ranges_t *g, const pepfap_fba_ranges_t *f)
{
    unsigned i;
    for (i = 0; i < PEPFAP_NUM_FAPS; i++) {
        g->intra_max[i] = f->intra_max[i] > g->intra_max[i] ? f->intra_max[i] : g->intra_max[i];
        g->intra_min[i] = f->intra_min[i] > g->intra_min[i] ? f->intra_min[i] : g->intra_min[i];
        g->inter_max[i] = f->inter_max[i] > g->inter_max[i] ? f->inter_max[i] : g->inter_max[i];
        g->inter_min[i] = f->inter_min[i] > g->inter_min[i] ? f->inter_min[i] : g->inter_min[i];
    }
}

#define NWIN 5
#define NVARIANT 4 /* cost models of the placement (period_cost's variant) */
static const size_t windows[NWIN] = {1, 2, 3, 4, (size_t)-1}; /* periods; -1: to the end */

/* Bits of frames[a..b-1] as one intra period, from a fresh encoder, under each cost model of the
 * placement (bits[v], v < NVARIANT; held values taken as frame a-1's). Every model has the tables
 * fitted to the period (intra: the intra frame's values, PEPFAP_FBA_FREE_INTER); they differ in
 * which tables may be left to the decoder, each the smallest of its options:
 *   v0: intra tables sent or the decoder's defaults; inter tables sent;
 *   v1: as v0, the decoder's default inter tables allowed as well;
 *   v2: the intra tables held at the intra frame's fit (one table sent early and kept: its cost
 *       is not this period's); inter tables sent;   v3: as v2 with default inter tables allowed.
 * Without leaving tables out (--all-tables, start codes) every model is v0's. */
#define NOPT 6
static int period_cost(const pepfap_fap_frame_t *frames, size_t a, size_t b, const fapenc_opts_t *o,
                       pepfap_fap_frame_t *per, uint16_t *work, size_t words, unsigned long *bits)
{
    /* options: intra (0 sent, 1 defaults, 2 held at the fit) x inter (0 sent, 1 defaults) */
    static const uint8_t opt_intra[NOPT] = {0, 1, 0, 1, 2, 2}, opt_inter[NOPT] = {0, 0, 1, 1, 0, 1};
    /* the options each model may take (bit o) */
    static const uint8_t allowed[NVARIANT] = {0x03u, 0x0Fu, 0x10u, 0x30u};
    uint8_t mask[PEPFAP_MASK_BYTES] = {0};
    pepfap_fba_ranges_t fit, def, own, full;
    pepfap_fba_config_t cfg = o->cfg;
    uint32_t nclamped = 0;
    unsigned rate_keep, opt, v, valid = 0, retried = 0;
    unsigned long cost[NOPT];
    pepfap_fba_enc_t enc;
    static uint8_t buf[PEPFAP_FBA_END_BYTES_MAX];
    unsigned i;
    size_t k, len;
    int leave_out = o->keep && !(o->cfg.flags & PEPFAP_FBA_START_CODES);
    for (i = 2; i < PEPFAP_NUM_FAPS; i++) {
        int need = 0;
        for (k = a; k < b && !need; k++)
            need = differs(&frames[k], i, a ? frames[a - 1].value[i] : 0, cfg.fap_quant) ||
                   ((cfg.flags & PEPFAP_FBA_START_CODES) && differs(&frames[k], i, 0, cfg.fap_quant));
        mask_put(mask, i, need);
    }
    (void)pair_rule(frames, a, b, o->lr, mask, NULL);
    for (k = a; k < b; k++) {
        per[k - a] = frames[k];
        memcpy(per[k - a].mask, mask, sizeof mask);
    }
    if (pepfap_fba_fit_ranges(per, b - a, mask, cfg.fap_quant, &fit, &nclamped, NULL) != PEPFAP_OK)
        return -1;
    full = fit;
    if (pepfap_fba_fit_ranges(per, 1, mask, cfg.fap_quant, &own, NULL, NULL) != PEPFAP_OK)
        return -1;
    memcpy(fit.intra_max, own.intra_max, sizeof fit.intra_max);
    memcpy(fit.intra_min, own.intra_min, sizeof fit.intra_min);
    cfg.flags = (uint8_t)(cfg.flags | PEPFAP_FBA_FREE_INTER);
    cfg.intra_period = 0;
    rate_keep = leave_out && a > 0 ? PEPFAP_FBA_KEEP_RATE : 0u;
    for (i = 2; i < PEPFAP_NUM_FAPS; i++) {
        pepfap_fap_info_t info;
        if (pepfap_fap_info(i + 1u, &info) != PEPFAP_OK)
            return -1;
        def.intra_max[i] = def.intra_min[i] = default_code(info.intra_range);
        def.inter_max[i] = def.inter_min[i] = default_code(info.inter_range);
    }
again:
    if (fit.intra_max[3] == 0 && fit.intra_min[3] == 0)
        fit.intra_max[3] = 1;
    if (fit.inter_max[3] == 0 && fit.inter_min[3] == 0)
        fit.inter_max[3] = 1;
    for (opt = 0; opt < NOPT; opt++) {
        unsigned long sum = 0, clamped_now = 0;
        pepfap_fba_ranges_t r = fit;
        unsigned keep = 0;
        int ok = 1;
        if (opt && (!leave_out || retried))
            break;
        if (opt_inter[opt] && b - a == 1u)
            continue; /* unread anyway: the same as sending none */
        for (i = 2; i < PEPFAP_NUM_FAPS; i++) {
            if (!(mask[i >> 3] & (1u << (i & 7u))))
                continue;
            if (opt_intra[opt] == 1u) {
                ok &= def.intra_max[i] >= fit.intra_max[i] && def.intra_min[i] >= fit.intra_min[i];
                r.intra_max[i] = def.intra_max[i];
                r.intra_min[i] = def.intra_min[i];
            }
            if (opt_inter[opt]) {
                ok &= def.inter_max[i] >= fit.inter_max[i] && def.inter_min[i] >= fit.inter_min[i];
                r.inter_max[i] = def.inter_max[i];
                r.inter_min[i] = def.inter_min[i];
            }
        }
        if (!ok)
            continue;
        keep = (opt_intra[opt] ? 3u : 0u) | (opt_inter[opt] || b - a == 1u ? 12u : 0u);
        cfg.ranges = &r;
        cfg.keep_tables = (uint8_t)(keep | rate_keep);
        if (pepfap_fba_enc_init(&enc, &cfg, work, words) != PEPFAP_OK)
            return -1;
        enc.state |= 0x01u; /* ST_STARTED: no object start code in the cost */
        for (k = 0; k < b - a; k++) {
            if (pepfap_fba_enc_frame(&enc, &per[k], buf, sizeof buf, &len) < 0)
                return -1;
            sum += enc.last_bits;
            clamped_now += enc.last_clamped;
        }
        if (clamped_now > nclamped)
            continue; /* a forced intra frame clamped: see encode_mode's pass 1 */
        cost[opt] = sum;
        valid |= 1u << opt;
    }
    for (v = 0; v < NVARIANT; v++) {
        unsigned m = valid & (leave_out && !retried ? allowed[v] : 1u);
        int have = 0;
        for (opt = 0; opt < NOPT; opt++)
            if ((m >> opt) & 1u) {
                if (!have || cost[opt] < bits[v])
                    bits[v] = cost[opt];
                have = 1;
            }
        if (!have) { /* as encode_mode's pass 1: intra tables over the whole period, sent */
            if (retried)
                return -1;
            retried = 1;
            fit = full;
            valid = 0;
            goto again;
        }
    }
    return 0;
}

/* Intra frames where they cost least: periods of 1..max frames, chosen by dynamic programming
 * over the period costs (SPEC.md 4.3), one placement per cost model: np[v] periods starting at
 * starts[v * count ..]. Returns 0, or -1 (out of memory, an encoder error: the caller places
 * them every max frames). */
static int place_intra(const pepfap_fap_frame_t *frames, size_t count, const fapenc_opts_t *o,
                       size_t max, size_t *starts, size_t *np)
{
    unsigned long *best = calloc((count + 1) * NVARIANT, sizeof *best);
    size_t *from = calloc((count + 1) * NVARIANT, sizeof *from), a, b, k;
    pepfap_fap_frame_t *per = malloc(max * sizeof *per);
    pepfap_fba_ranges_t widest;
    pepfap_fba_config_t wide = o->cfg;
    size_t words;
    uint16_t *work;
    unsigned v;
    int rc = -1;
    memset(&widest, 31, sizeof widest);
    wide.ranges = &widest;
    words = pepfap_fba_enc_work_words(&wide, NULL);
    work = malloc(words * sizeof *work);
    if (!best || !from || !per || !work)
        goto out;
    for (b = 1; b <= count; b++) {
        for (a = b > max ? b - max : 0; a < b; a++) {
            unsigned long c[NVARIANT];
            if (period_cost(frames, a, b, o, per, work, words, c) != 0)
                goto out;
            for (v = 0; v < NVARIANT; v++) {
                unsigned long *bv = best + v * (count + 1);
                if (a == (b > max ? b - max : 0) || bv[a] + c[v] < bv[b]) {
                    bv[b] = bv[a] + c[v];
                    from[v * (count + 1) + b] = a;
                }
            }
        }
    }
    for (v = 0; v < NVARIANT; v++) {
        const size_t *fv = from + v * (count + 1);
        np[v] = 0;
        for (b = count; b > 0; b = fv[b])
            np[v]++;
        k = np[v];
        for (b = count; b > 0; b = fv[b])
            starts[v * count + --k] = fv[b];
    }
    rc = 0;
out:
    free(best);
    free(from);
    free(per);
    free(work);
    return rc;
}
/* For periods starts[0..np-1]: each FAP's fit per period (it depends on the FAP's own values
 * only) and, for each window of w periods starting at a period, the widest of those. */
static int build_windows(const pepfap_fap_frame_t *frames, size_t count, const fapenc_opts_t *o,
                         const size_t *starts, size_t np, pepfap_fba_ranges_t *fits,
                         pepfap_fba_ranges_t *const *win)
{
    uint8_t all[PEPFAP_MASK_BYTES];
    size_t p, q, a, b;
    unsigned wi;
    memset(all, 0xFF, sizeof all);
    for (p = 0; p < np; p++) {
        a = starts[p];
        b = p + 1 < np ? starts[p + 1] : count;
        if (pepfap_fba_fit_ranges(frames + a, b - a, all, o->cfg.fap_quant, &fits[p], NULL, NULL) != PEPFAP_OK)
            return -1;
        if (o->cfg.profile == PEPFAP_FBA_INTER) { /* intra tables: the intra frame's values */
            pepfap_fba_ranges_t own;
            if (pepfap_fba_fit_ranges(frames + a, 1, all, o->cfg.fap_quant, &own, NULL, NULL) != PEPFAP_OK)
                return -1;
            memcpy(fits[p].intra_max, own.intra_max, sizeof own.intra_max);
            memcpy(fits[p].intra_min, own.intra_min, sizeof own.intra_min);
        }
    }
    for (wi = 0; wi < NWIN; wi++)
        for (p = 0; p < np; p++) {
            memset(&win[wi][p], 0, sizeof win[wi][p]);
            for (q = p; q < np && q - p < windows[wi]; q++)
                widen(&win[wi][p], &fits[q]);
        }
    return 0;
}

/* Whole-file bits for periods starts[0..np-1] and window pair (wi, wp). */
static int measure(const pepfap_fap_frame_t *frames, size_t count, const fapenc_opts_t *o,
                   const size_t *starts, size_t np, pepfap_fba_ranges_t *const *win, unsigned wi,
                   unsigned wp, unsigned force, unsigned long *bits, char *err, size_t errlen)
{
    fapenc_stats_t st;
    if (encode_mode(frames, count, o, starts, np, win[wi], win[wp], windows[wi], windows[wp], force, NULL, NULL,
                    &st, err, errlen) != 0)
        return -1;
    *bits = st.bits;
    return 0;
}

int fapenc_encode(const pepfap_fap_frame_t *frames, size_t count, const fapenc_opts_t *o,
                  fapenc_write_fn wr, void *ctx, fapenc_stats_t *st, char *err, size_t errlen)
{
    pepfap_fba_ranges_t *fits = NULL, *win[NWIN] = {NULL};
    size_t a, period, np, best_np = 0, *starts = NULL, *best_starts = NULL, *all_starts = NULL;
    size_t all_np[NVARIANT];
    int placed;
    unsigned wi, wp, best_i = 0, best_p = 0, variant, best_force = 0;
    unsigned long best_bits = 0, bits;
    int rc = -1, first = 1;
    if (!o->fitted || count == 0)
        return encode_mode(frames, count, o, NULL, 0, NULL, NULL, 0, 0, 0, wr, ctx, st, err, errlen);
    period = o->cfg.profile == PEPFAP_FBA_INTRA_ONLY ? 1u : o->cfg.intra_period ? o->cfg.intra_period : count;
    starts = malloc(count * sizeof *starts);
    best_starts = malloc(count * sizeof *best_starts);
    all_starts = malloc(count * NVARIANT * sizeof *all_starts);
    fits = calloc(count, sizeof *fits);
    for (wi = 0; wi < NWIN; wi++)
        win[wi] = calloc(count, sizeof *win[wi]);
    for (wi = 0; wi < NWIN; wi++)
        if (!win[wi])
            fits = (free(fits), NULL);
    if (!starts || !best_starts || !all_starts || !fits) {
        snprintf(err, errlen, "out of memory");
        goto out;
    }
    /* Candidate placements: the dynamic programming under each variant of its cost model (which
     * sees each period alone, from a fresh encoder, so neither is exact), each measured over the
     * whole file with every pair of windows (intra tables, inter tables; window 1 is the
     * period's own fit); the smallest is written. */
    placed = o->cfg.profile == PEPFAP_FBA_INTER && o->cfg.intra_period > 1u && o->place &&
             place_intra(frames, count, o, period, all_starts, all_np) == 0;
    for (variant = 0; variant < NVARIANT; variant++) {
        size_t v2;
        if (!placed && variant)
            break;
        if ((!o->keep || (o->cfg.flags & PEPFAP_FBA_START_CODES)) && variant)
            break; /* every model is the first there */
        if (placed) {
            np = all_np[variant];
            memcpy(starts, all_starts + variant * count, np * sizeof *starts);
        } else {
            for (np = 0, a = 0; a < count; a += period)
                starts[np++] = a;
        }
        for (v2 = 0; v2 < variant; v2++) /* the same placement as an earlier model: measured */
            if (placed && all_np[v2] == np && !memcmp(all_starts + v2 * count, starts, np * sizeof *starts))
                break;
        if (v2 < variant)
            continue;
        if (build_windows(frames, count, o, starts, np, fits, win) != 0) {
            snprintf(err, errlen, "range fitting failed");
            goto out;
        }
        /* every pair of windows with the tables chosen period by period; then, from the best
         * pair of this placement, sending the window's tables where it begins (force), for the
         * intra and the inter tables in turn (two rounds) */
        {
            unsigned cand_i = 0, cand_p = 0, cand_f = 0, round, side, w, f;
            unsigned long cand_bits = 0;
            int have = 0;
            for (wi = 0; wi < NWIN; wi++)
                for (wp = 0; wp < NWIN; wp++) {
                    if (np == 1 && (wi || wp))
                        break; /* one period: nothing to choose */
                    if (measure(frames, count, o, starts, np, win, wi, wp, 0, &bits, err, errlen) != 0)
                        goto out;
                    if (!have || bits < cand_bits) {
                        cand_bits = bits;
                        cand_i = wi;
                        cand_p = wp;
                        have = 1;
                    }
                }
            for (round = 0; round < 2u && np > 1; round++)
                for (side = 0; side < 2u; side++)
                    for (w = 1; w < NWIN; w++) {
                        unsigned ti = side ? cand_i : w, tp = side ? w : cand_p;
                        f = cand_f | (1u << side);
                        if (measure(frames, count, o, starts, np, win, ti, tp, f, &bits, err, errlen) != 0)
                            goto out;
                        if (bits < cand_bits) {
                            cand_bits = bits;
                            cand_i = ti;
                            cand_p = tp;
                            cand_f = f;
                        }
                    }
            if (first || cand_bits < best_bits) {
                best_bits = cand_bits;
                best_i = cand_i;
                best_p = cand_p;
                best_force = cand_f;
                best_np = np;
                memcpy(best_starts, starts, np * sizeof *starts);
                first = 0;
            }
        }
    }
    np = best_np;
    memcpy(starts, best_starts, np * sizeof *starts);
    /* Local search on the real cost (the placement's model sees each period alone): move each
     * intra frame by up to 3 frames either way, or drop it where the gap allows, keeping a change
     * that makes the whole file smaller; two rounds. */
    if (placed) {
        unsigned round;
        size_t j, maxgap = period;
        for (round = 0; round < 2u; round++) {
            int better = 0;
            for (j = 1; j < np; j++) {
                static const int moves[7] = {-3, -2, -1, 1, 2, 3, 0}; /* 0: drop it */
                unsigned mi;
                for (mi = 0; mi < 7u; mi++) {
                    size_t lo = best_starts[j - 1], hi = j + 1 < np ? best_starts[j + 1] : count, pos;
                    size_t tnp = np;
                    if (moves[mi] == 0) {
                        if (hi - lo > maxgap)
                            continue;
                        memcpy(starts, best_starts, j * sizeof *starts);
                        memcpy(starts + j, best_starts + j + 1, (np - j - 1) * sizeof *starts);
                        tnp = np - 1;
                    } else {
                        if ((moves[mi] < 0 && best_starts[j] < lo + 1u + (size_t)-moves[mi]) ||
                            (moves[mi] > 0 && best_starts[j] + (size_t)moves[mi] + 1u > hi))
                            continue; /* it would pass a neighbour */
                        pos = moves[mi] < 0 ? best_starts[j] - (size_t)-moves[mi] : best_starts[j] + (size_t)moves[mi];
                        if (pos - lo > maxgap || hi - pos > maxgap)
                            continue;
                        memcpy(starts, best_starts, np * sizeof *starts);
                        starts[j] = pos;
                    }
                    if (build_windows(frames, count, o, starts, tnp, fits, win) != 0) {
                        snprintf(err, errlen, "range fitting failed");
                        goto out;
                    }
                    if (measure(frames, count, o, starts, tnp, win, best_i, best_p, best_force, &bits, err,
                                errlen) != 0)
                        goto out;
                    if (bits < best_bits) {
                        best_bits = bits;
                        np = tnp;
                        memcpy(best_starts, starts, np * sizeof *starts);
                        better = 1;
                        break;
                    }
                }
            }
            /* or one more intra frame inside a period (at a quarter, half, three quarters) */
            for (j = 0; j < np && !better; j++) {
                size_t lo = best_starts[j], hi = j + 1 < np ? best_starts[j + 1] : count, pos;
                unsigned qi;
                for (qi = 1; qi < 4u && !better; qi++) {
                    pos = lo + (hi - lo) * qi / 4u;
                    if (pos <= lo || pos >= hi)
                        continue;
                    memcpy(starts, best_starts, (j + 1) * sizeof *starts);
                    starts[j + 1] = pos;
                    memcpy(starts + j + 2, best_starts + j + 1, (np - j - 1) * sizeof *starts);
                    if (build_windows(frames, count, o, starts, np + 1, fits, win) != 0) {
                        snprintf(err, errlen, "range fitting failed");
                        goto out;
                    }
                    if (measure(frames, count, o, starts, np + 1, win, best_i, best_p, best_force, &bits, err,
                                errlen) != 0)
                        goto out;
                    if (bits < best_bits) {
                        best_bits = bits;
                        np++;
                        memcpy(best_starts, starts, np * sizeof *starts);
                        better = 1;
                    }
                }
            }
            if (!better)
                break;
        }
        memcpy(starts, best_starts, np * sizeof *starts);
    }
    if (build_windows(frames, count, o, starts, np, fits, win) != 0) {
        snprintf(err, errlen, "range fitting failed");
        goto out;
    }
    rc = encode_mode(frames, count, o, starts, np, win[best_i], win[best_p], windows[best_i], windows[best_p],
                     best_force, wr, ctx, st, err, errlen);
out:
    free(starts);
    free(best_starts);
    free(all_starts);
    free(fits);
    for (wi = 0; wi < NWIN; wi++)
        free(win[wi]);
    return rc;
}
