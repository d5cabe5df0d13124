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

int fapenc_encode(const pepfap_fap_frame_t *frames, size_t count, const fapenc_opts_t *o,
                  fapenc_write_fn wr, void *ctx, fapenc_stats_t *st, char *err, size_t errlen)
{
    pepfap_fba_config_t cfg = o->cfg, wide;
    pepfap_fba_ranges_t widest, cur, cand, fit;
    pepfap_fba_enc_t enc, trial;
    static uint8_t buf[PEPFAP_FBA_END_BYTES_MAX];
    pepfap_fap_frame_t *per = NULL;
    uint16_t *work = NULL, *scratch = NULL;
    size_t words = 0, a, b, k, period, len;
    /* what the decoder holds: codes per table and FAP, and whether it is known */
    uint8_t held[NT][PEPFAP_NUM_FAPS], known[NT][PEPFAP_NUM_FAPS];
    int32_t held_value[PEPFAP_NUM_FAPS], last[PEPFAP_NUM_FAPS];
    int write_failed = 0, rc = -1, keep_ok;
    unsigned i, t, keep;
    pepfap_err_t e = PEPFAP_OK;

    memset(st, 0, sizeof *st);
    memset(held_value, 0, sizeof held_value);
    cfg.ranges = NULL;
    cfg.keep_tables = 0;
    if (o->fitted && cfg.profile == PEPFAP_FBA_INTER)
        cfg.intra_period = 0; /* the periods are placed here */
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
        e = code_frames(&enc, frames, count, buf, sizeof buf, wr, ctx, st, &write_failed);
        if (e < 0)
            goto enc_error;
        goto end;
    }

    /* the decoder's intra defaults are known (spec section 2); inter tables only once sent */
    memset(known, 0, sizeof known);
    memset(held, 0, sizeof held);
    for (i = 2; i < PEPFAP_NUM_FAPS; i++) {
        pepfap_fap_info_t info;
        if (pepfap_fap_info(i + 1u, &info) == PEPFAP_OK) {
            unsigned v = ((unsigned)info.intra_range + 59u) / 60u;
            held[0][i] = held[1][i] = (uint8_t)(v > 31u ? 31u : v);
            known[0][i] = known[1][i] = 1;
        }
    }
    period = cfg.profile == PEPFAP_FBA_INTRA_ONLY ? 1u : o->cfg.intra_period ? o->cfg.intra_period : count;
    if (period == 0)
        period = 1;
    per = malloc((period ? period : 1) * sizeof *per);
    if (!per) {
        snprintf(err, errlen, "out of memory");
        goto done;
    }
    for (a = 0; a < count; a = b) {
        uint8_t mask[PEPFAP_MASK_BYTES] = {0};
        unsigned long best_bits = 0;
        unsigned best_keep = 0;
        uint32_t clamped = 0;
        b = a + period < count ? a + period : count;
        for (k = a; k < b; k++)
            for (i = 0; i < PEPFAP_MASK_BYTES; i++)
                mask[i] = (uint8_t)(mask[i] | frames[k].mask[i]);
        if (o->unflagged_zero) /* the decoder holds a non-zero value the source does not show */
            for (i = 2; i < PEPFAP_NUM_FAPS; i++)
                if (!mask_ll(mask, i) && held_value[i] != 0) {
                    mask[i >> 3] = (uint8_t)(mask[i >> 3] | (1u << (i & 7u)));
                    st->explicit_zero_faps++;
                }
        for (k = a; k < b; k++) {
            per[k - a] = frames[k];
            memcpy(per[k - a].mask, mask, sizeof mask);
        }
        if (pepfap_fba_fit_ranges(per, b - a, mask, cfg.fap_quant, &fit, &clamped, last) != PEPFAP_OK) {
            snprintf(err, errlen, "range fitting failed");
            goto done;
        }
        (void)clamped; /* the encoder counts the same values (st->clamped) */
        /* [DEC] recomputes its default ranges at an intra frame while FAP 4's entries of a
         * pair are both 0 (spec 14.4, SPEC.md 11.1): never leave them so, or a table that is not
         * sent again would be replaced by the defaults */
        if (mask_ll(mask, 3)) {
            if (fit.intra_max[3] == 0 && fit.intra_min[3] == 0)
                fit.intra_max[3] = 1;
            if (fit.inter_max[3] == 0 && fit.inter_min[3] == 0)
                fit.inter_max[3] = 1;
        }
        /* every allowed choice of tables to leave out, measured by a trial encode */
        for (keep = 0; keep < 16u; keep++) {
            fapenc_stats_t ts;
            int dummy = 0;
            if (keep && (!o->keep || (cfg.flags & PEPFAP_FBA_START_CODES)))
                break;
            cand = fit;
            keep_ok = 1;
            for (t = 0; t < NT && keep_ok; t++) {
                if (!((keep >> t) & 1u))
                    continue;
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
            trial = enc;
            trial.work = scratch;
            memset(&ts, 0, sizeof ts);
            if (pepfap_fba_enc_set_ranges(&trial, &cand, (uint8_t)keep) != PEPFAP_OK)
                continue;
            if (code_frames(&trial, per, b - a, buf, sizeof buf, NULL, NULL, &ts, &dummy) < 0)
                continue;
            if (keep == 0 || ts.bits < best_bits) {
                best_bits = ts.bits;
                best_keep = keep;
                memcpy(&cur, &cand, sizeof cur); /* note: cur is not in use by enc here */
            }
        }
        /* cur is read by enc from here to the next period */
        e = pepfap_fba_enc_set_ranges(&enc, &cur, (uint8_t)best_keep);
        if (e < 0)
            goto enc_error;
        e = code_frames(&enc, per, b - a, buf, sizeof buf, wr, ctx, st, &write_failed);
        if (e < 0)
            goto enc_error;
        for (t = 0; t < NT; t++) {
            if ((best_keep >> t) & 1u) {
                st->tables_kept++;
                continue;
            }
            st->tables_sent++;
            for (i = 2; i < PEPFAP_NUM_FAPS; i++)
                if (mask_ll(mask, i)) {
                    held[t][i] = table(&cur, t)[i];
                    known[t][i] = 1;
                }
        }
        for (i = 2; i < PEPFAP_NUM_FAPS; i++)
            if (mask_ll(mask, i))
                held_value[i] = last[i];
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
