/* SPDX-License-Identifier: Zlib */
/* Host encoding of a .fap sequence: see fapenc.h and SPEC.md 4.3, 12.1. */
#include "fapenc.h"
#include "fapfile.h"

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
    o->lr_state = 0;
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

/* pair_rule() modes (per period, chosen by whole-file trials, SPEC.md 4.3) */
#define PAIR_SIDE 1u /* an equal pair may be coded by its right side, the left one copied */
#define PAIR_BOTH 2u /* a pair equal and constant over the period is coded on both sides */

/* Does value x need coding when the decoder holds `held` (within half a step, it shows x)? */
static int differs(const pepfap_fap_frame_t *f, unsigned i, int32_t held, unsigned q);

/* The pair rule on a period's mask (array indices: FAP number - 1): never exactly one side of a
 * pair masked unless the two sides mean the same value in every frame; with lr, such a pair is
 * coded by one side alone, the left one, except (PAIR_SIDE, alt given: what a decoder that keeps
 * the copy out of its state holds per FAP) by the right one where only the left one holds the
 * period's last value there: after the period that decoder then holds the pair on both sides, and
 * a later period need not code it while it stays. PAIR_BOTH: a pair whose value is the same in
 * every frame of the period is coded on both sides (the same, at the cost of a second symbol).
 * Returns the number of sides left to the decoder's copy; lr_filled[side] = its partner + 1. */
static unsigned pair_rule(const pepfap_fap_frame_t *frames, size_t a, size_t b, int lr, unsigned mode,
                          const int32_t *alt, unsigned q, uint8_t *mask, uint8_t *lr_filled)
{
    unsigned k, filled = 0;
    size_t f;
    for (k = 0; k < NUM_LR; k++) {
        unsigned l = lr_left[k] - 1u, r = l + 1u, keep = l, fill = r;
        int sym = 1;
        if (lr_filled)
            lr_filled[l] = lr_filled[r] = 0;
        if (!mask_ll(mask, l) && !mask_ll(mask, r))
            continue;
        for (f = a; f < b && sym; f++)
            sym = frames[f].value[l] == frames[f].value[r];
        if (sym && (mode & PAIR_BOTH)) {
            int cst = 1;
            for (f = a + 1; f < b && cst; f++)
                cst = frames[f].value[l] == frames[a].value[l];
            sym = !cst;
        }
        if (sym && (mode & PAIR_SIDE) && alt && !differs(&frames[b - 1], l, alt[l], q) &&
            differs(&frames[b - 1], r, alt[r], q)) {
            keep = r;
            fill = l;
        }
        mask_put(mask, keep, 1);
        mask_put(mask, fill, !(lr && sym));
        if (lr && sym) {
            filled++;
            if (lr_filled)
                lr_filled[fill] = (uint8_t)(keep + 1u);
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

/* encode_mode()'s step results: MODE_FAIL with err already written, MODE_ENC_ERROR with the
 * encoder's error in e (or write_failed): encode_mode() words it once, with the frame count. */
#define MODE_FAIL (-1)
#define MODE_ENC_ERROR (-2)

/* A window size with EPOCH_BIT set is a set of periods (bit p: period p, p < EPOCH_MAX) where the
 * tables of that kind go out, each fitted to the periods up to the next one (search_epochs()). */
#define EPOCH_BIT ((size_t)1 << 31)
#define EPOCH_MAX 30u
#define EPOCH_ALL 8u /* up to this many periods, search_epochs() measures every set */

/* Output buffer of the real encoder and of its trials (one frame at a time, never both at once). */
static uint8_t mode_buf[PEPFAP_FBA_END_BYTES_MAX];

/* One encode_mode() run, passed by pointer between its steps: the plan the caller chose, the
 * encoder, and what the decoder holds so far (which decides what each period must code). */
typedef struct {
    const pepfap_fap_frame_t *frames;
    size_t count;
    const fapenc_opts_t *o;
    const size_t *starts; /* the periods: np of them */
    size_t np;
    const pepfap_fba_ranges_t *gi, *gp; /* see encode_mode() */
    size_t wi, wp;
    unsigned force;
    const uint8_t *lrc; /* per period: pair_rule()'s mode (NULL: 0) */
    fapenc_write_fn wr;
    void *ctx;
    fapenc_stats_t *st;
    char *err;
    size_t errlen;
    pepfap_fba_config_t cfg; /* enc's configuration: it lives as long as enc */
    pepfap_fba_ranges_t cur; /* the tables enc reads, from one period's choice to the next */
    pepfap_fba_enc_t enc;
    uint16_t *work, *scratch; /* enc's workspace, and the trials' */
    size_t words;
    pepfap_fap_frame_t *per; /* the period's frames, as coded (the period's mask) */
    /* what the decoder holds: codes per table and FAP, and whether it is known */
    uint8_t held[NT][PEPFAP_NUM_FAPS], known[NT][PEPFAP_NUM_FAPS];
    /* what the decoder shows for each FAP: held_value if its left/right copies persist in its
     * state, held_alt if they are output post-processing only; they differ only for a right side
     * left to the copy, and a FAP is coded whenever its meant value differs from either */
    int32_t held_value[PEPFAP_NUM_FAPS], held_alt[PEPFAP_NUM_FAPS];
    int32_t last[PEPFAP_NUM_FAPS]; /* the period's last values, as the fit codes them */
    uint8_t lr_filled[PEPFAP_NUM_FAPS];
    uint8_t isent[NT]; /* a table of this kind was sent (read by a receiver) */
    /* with start codes a receiver may start at any intra frame, holding 0 everywhere: every
     * period codes each FAP that is not 0 in it as well */
    int late_join;
    unsigned pending; /* bit 0 / 1: a window's forced intra / inter tables still to send */
    int write_failed;
    pepfap_err_t e;
} mode_run_t;

/* The encoder and its workspace. With fitted tables in the inter profile the periods are placed
 * here (intra_period 0), and the intra tables need hold the intra frame only (FREE_INTER, see
 * choose_tables()); the workspace is sized for the widest ranges, every code 31, so that any
 * table choice fits in it. */
static int mode_setup(mode_run_t *m)
{
    pepfap_fba_config_t wide;
    pepfap_fba_ranges_t widest;
    m->cfg = m->o->cfg;
    m->cfg.ranges = NULL;
    m->cfg.keep_tables = 0;
    if (m->o->fitted && m->cfg.profile == PEPFAP_FBA_INTER) {
        m->cfg.intra_period = 0; /* the periods are placed here */
        m->cfg.flags = (uint8_t)(m->cfg.flags | PEPFAP_FBA_FREE_INTER);
    }
    memset(&widest, 31, sizeof widest);
    wide = m->cfg;
    if (m->o->fitted)
        wide.ranges = &widest;
    if (m->cfg.profile == PEPFAP_FBA_INTER) {
        m->words = pepfap_fba_enc_work_words(&wide, NULL);
        m->work = malloc(m->words * sizeof *m->work);
        m->scratch = malloc(m->words * sizeof *m->scratch);
        if (!m->work || !m->scratch) {
            snprintf(m->err, m->errlen, "out of memory");
            return MODE_FAIL;
        }
    }
    if (pepfap_fba_enc_init(&m->enc, &m->cfg, m->work, m->words) != PEPFAP_OK) {
        snprintf(m->err, m->errlen, "bad configuration");
        return MODE_FAIL;
    }
    return 0;
}

/* What the decoder holds after unfitted frame f: the value coded, clamped as coded (the default
 * intra range); a right side left to the decoder's copy shows the left one's. */
static void hold_coded(mode_run_t *m, const pepfap_fap_frame_t *f)
{
    unsigned i;
    for (i = 2; i < PEPFAP_NUM_FAPS; i++) {
        pepfap_fap_info_t info;
        int32_t v = f->value[i], lim;
        if (pepfap_fap_info(i + 1u, &info) == PEPFAP_OK) {
            lim = (int32_t)(((unsigned)info.intra_range + 59u) / 60u * 60u /
                            (m->cfg.fap_quant ? m->cfg.fap_quant : 1u)) *
                  (int32_t)(m->cfg.fap_quant ? info.qp * m->cfg.fap_quant : 1u);
            v = v > lim ? lim : v < -lim ? -lim : v;
        }
        if (mask_ll(f->mask, i))
            m->held_value[i] = m->held_alt[i] = v;
    }
    for (i = 2; i < PEPFAP_NUM_FAPS; i++)
        if (m->lr_filled[i])
            m->held_value[i] = m->held_value[m->lr_filled[i] - 1u];
}

/* Without fitted tables: frame by frame, the library's built-in ranges; each frame's mask: what
 * it flags plus every FAP whose meant value differs from what the decoder holds (the file's
 * meaning, SPEC.md 12.1), and the pair rule (both sides, or the left one of an equal pair). */
static int encode_unfitted(mode_run_t *m)
{
    pepfap_fap_frame_t f;
    unsigned i, q = m->cfg.fap_quant;
    size_t k;
    for (k = 0; k < m->count; k++) {
        f = m->frames[k];
        for (i = 2; i < PEPFAP_NUM_FAPS; i++)
            if (differs(&f, i, m->held_value[i], q) ||
                (!m->o->lr_state && differs(&f, i, m->held_alt[i], q)) || (m->late_join && differs(&f, i, 0, q)))
                mask_put(f.mask, i, 1);
        m->st->lr_filled += pair_rule(m->frames, k, k + 1, m->o->lr, 0, NULL, q, f.mask, m->lr_filled);
        m->e = code_frames(&m->enc, &f, 1, mode_buf, sizeof mode_buf, m->wr, m->ctx, m->st, &m->write_failed);
        if (m->e < 0)
            return MODE_ENC_ERROR;
        hold_coded(m, &f);
    }
    return 0;
}

/* The decoder's default ranges are known (spec section 2; both decoders derive the intra and the
 * inter defaults at the first intra frame, SPEC.md 11.1). */
static void defaults_known(mode_run_t *m)
{
    unsigned i;
    memset(m->known, 0, sizeof m->known);
    memset(m->held, 0, sizeof m->held);
    for (i = 2; i < PEPFAP_NUM_FAPS; i++) {
        pepfap_fap_info_t info;
        if (pepfap_fap_info(i + 1u, &info) == PEPFAP_OK) {
            m->held[0][i] = m->held[1][i] = default_code(info.intra_range);
            m->held[2][i] = m->held[3][i] = default_code(info.inter_range);
            m->known[0][i] = m->known[1][i] = m->known[2][i] = m->known[3][i] = 1;
        }
    }
}

/* Which low-level FAPs period frames[a..b-1] codes: those whose value (with the source's meaning
 * of unflagged FAPs, already in value[]) is not what the decoder holds, in some frame. The others
 * it shows right without a bit: flagged or not in the source. Then the pair rule. */
static void period_mask(mode_run_t *m, size_t pi, size_t a, size_t b, uint8_t *mask)
{
    const pepfap_fap_frame_t *frames = m->frames;
    unsigned i, q = m->cfg.fap_quant;
    size_t k;
    for (k = a; k < b; k++)
        for (i = 0; i < PEPFAP_MASK_BYTES; i++)
            mask[i] = (uint8_t)(mask[i] | frames[k].mask[i]);
    for (i = 2; i < PEPFAP_NUM_FAPS; i++) {
        int need = 0;
        for (k = a; k < b && !need; k++)
            need = differs(&frames[k], i, m->held_value[i], q) ||
                   (!m->o->lr_state && differs(&frames[k], i, m->held_alt[i], q)) ||
                   (m->late_join && differs(&frames[k], i, 0, q));
        if (need && !mask_ll(mask, i))
            m->st->explicit_zero_faps++; /* not flagged in the period: an explicit value */
        mask_put(mask, i, need);
    }
    m->st->lr_filled += pair_rule(frames, a, b, m->o->lr, m->lrc ? m->lrc[pi] : 0u, m->held_alt, q, mask, m->lr_filled);
}

/* With start codes a receiver may start at any intra frame: it holds the defaults only. So a
 * table may be left out only while none of its kind was ever read (everyone has the defaults),
 * an inter table also where nobody reads it (a period of n == 1 frame). */
static int keep_allowed(const mode_run_t *m, unsigned keep, size_t n)
{
    int bad_keep = 0;
    unsigned t;
    if (!(m->cfg.flags & PEPFAP_FBA_START_CODES))
        return 1;
    for (t = 0; t < NT; t++)
        bad_keep |= ((keep >> t) & 1u) && m->isent[t] && !(t >= 2u && n == 1u);
    return !bad_keep;
}

/* The tables period pi (n frames, mask) would send for keep (bit t: table t left to the decoder,
 * which must hold entries at least as wide as the fit's): 0 if it cannot be left out. */
static int keep_candidate(const mode_run_t *m, size_t pi, size_t n, const uint8_t *mask,
                          pepfap_fba_ranges_t *fit, unsigned pass, unsigned keep, pepfap_fba_ranges_t *cand)
{
    unsigned i, t;
    *cand = *fit;
    if (m->gi && pass == 0) {
        memcpy(cand->intra_max, m->gi[pi].intra_max, sizeof cand->intra_max);
        memcpy(cand->intra_min, m->gi[pi].intra_min, sizeof cand->intra_min);
    }
    if (m->gp) {
        memcpy(cand->inter_max, m->gp[pi].inter_max, sizeof cand->inter_max);
        memcpy(cand->inter_min, m->gp[pi].inter_min, sizeof cand->inter_min);
    }
    for (t = 0; t < NT; t++) {
        if (!((keep >> t) & 1u))
            continue;
        if (t >= 2u && n == 1u)
            continue; /* unread: nothing to hold */
        for (i = 2; i < PEPFAP_NUM_FAPS; i++)
            if (mask_ll(mask, i)) {
                if (!m->known[t][i] || m->held[t][i] < table(fit, t)[i])
                    return 0;
                table(cand, t)[i] = m->held[t][i];
            }
    }
    /* [DEC] recomputes its default ranges at an intra frame while FAP 4's entries of a pair are
     * both 0 (spec 14.4, SPEC.md 11.1): never leave them so, or a table that is not sent again
     * would be replaced by the defaults. (Only a sent entry can be 0 / 0: the held ones never
     * are.) Not needed in the file's last period: no intra frame follows that would read them
     * (trial_bits() refuses such tables where an intra frame is forced inside the period). */
    if (mask_ll(mask, 3) && m->starts[pi] + n < m->count)
        for (t = 0; t < NT; t += 2)
            if (table(cand, t)[3] == 0 && table(cand, t + 1)[3] == 0)
                table(cand, (keep >> t) & 1u ? t + 1 : t)[3] = 1;
    return 1;
}

/* Bits of the period (per[0..n-1]) with tables cand, from a copy of enc on the scratch
 * workspace; -1 if it fails or clamps more than the fit says cannot be helped (clamped). */
static int trial_bits(const mode_run_t *m, const pepfap_fba_ranges_t *cand, unsigned keep, size_t n,
                      uint32_t clamped, unsigned long *bits)
{
    pepfap_fba_enc_t trial = m->enc;
    fapenc_stats_t ts;
    int dummy = 0;
    trial.work = m->scratch;
    memset(&ts, 0, sizeof ts);
    if (pepfap_fba_enc_set_ranges(&trial, cand, (uint8_t)keep) != PEPFAP_OK)
        return -1;
    if (code_frames(&trial, m->per, n, mode_buf, sizeof mode_buf, NULL, NULL, &ts, &dummy) < 0)
        return -1;
    if (ts.clamped > clamped)
        return -1; /* a forced intra frame clamped a value (see choose_tables()) */
    if (ts.forced && ((cand->intra_max[3] == 0 && cand->intra_min[3] == 0) ||
                      (cand->inter_max[3] == 0 && cand->inter_min[3] == 0)))
        return -1; /* FAP 4 at 0 / 0 (the last period, keep_candidate()) before a forced intra frame */
    *bits = ts.bits;
    return 0;
}

/* Does a window of the intra (side 0) / inter (side 1) tables begin at period pi? Every wi-th /
 * wp-th period; the window to the end at period 0, or at the period the force names (bits 2-4 /
 * 5-7, see encode_mode()). */
static int win_start(const mode_run_t *m, size_t pi, unsigned side)
{
    size_t w = side ? m->wp : m->wi, at = (m->force >> (2u + 5u * side)) & 31u;
    if (w == (size_t)-1)
        return pi == at;
    if (w & EPOCH_BIT) /* an epoch mask (search_epochs()): bit pi */
        return pi < EPOCH_MAX && ((w >> pi) & 1u);
    return pi % w == 0u;
}

/* The intra tables need to hold the intra frame's values only (the encoder codes the inter
 * values within the widest range, PEPFAP_FBA_FREE_INTER; decoders do not clamp inter
 * reconstructions): pass 0 fits them to frame a alone. A trial that clamps more than the fit
 * says cannot be helped (an intra frame forced mid-period against false stuffing or a
 * start-code emulation, SPEC.md 7, holds its values with the intra tables) is not taken; if
 * none is left, pass 1 fits the intra tables to the whole period, as before. Of the 16 keep
 * choices (tables left to the decoder) the one of fewest bits goes to m->cur, *best_keep. */
static int choose_tables(mode_run_t *m, size_t pi, size_t n, const uint8_t *mask, pepfap_fba_ranges_t *fit,
                         uint32_t clamped, unsigned rate_keep, unsigned *best_keep)
{
    uint8_t full_imax[PEPFAP_NUM_FAPS], full_imin[PEPFAP_NUM_FAPS];
    pepfap_fba_ranges_t cand;
    unsigned long best_bits = 0, bits;
    unsigned pass, keep;
    int found = 0;
    memcpy(full_imax, fit->intra_max, sizeof full_imax);
    memcpy(full_imin, fit->intra_min, sizeof full_imin);
    if (m->cfg.profile == PEPFAP_FBA_INTER) {
        pepfap_fba_ranges_t own;
        if (pepfap_fba_fit_ranges(m->per, 1, mask, m->cfg.fap_quant, &own, NULL, NULL) != PEPFAP_OK) {
            snprintf(m->err, m->errlen, "range fitting failed");
            return MODE_FAIL;
        }
        memcpy(fit->intra_max, own.intra_max, sizeof fit->intra_max);
        memcpy(fit->intra_min, own.intra_min, sizeof fit->intra_min);
    }
    for (pass = 0; pass < 2 && !found; pass++)
        for (keep = 0; keep < 16u; keep++) {
            if (pass == 1) {
                memcpy(fit->intra_max, full_imax, sizeof fit->intra_max);
                memcpy(fit->intra_min, full_imin, sizeof fit->intra_min);
            }
            if (pass == 0 && (keep & 3u) && (m->force & 1u) && m->gi && (win_start(m, pi, 0) || m->pending & 1u))
                continue; /* the window's intra tables go out here */
            if (pass == 0 && (keep & 12u) && (m->force & 2u) && m->gp && (win_start(m, pi, 1) || m->pending & 2u) &&
                n > 1u)
                continue;
            /* a one-frame period never reads its inter tables (the next frame is intra again):
             * they may always be left out; other tables only without start codes */
            if (keep && !m->o->keep)
                break;
            if (!keep_allowed(m, keep, n) || !keep_candidate(m, pi, n, mask, fit, pass, keep, &cand))
                continue;
            if (trial_bits(m, &cand, keep | rate_keep, n, clamped, &bits) != 0)
                continue;
            if (!found || bits < best_bits) {
                found = 1;
                best_bits = bits;
                *best_keep = keep;
                memcpy(&m->cur, &cand, sizeof m->cur); /* note: cur is not in use by enc here */
            }
        }
    if (!found) {
        snprintf(m->err, m->errlen, "frame %lu: no table choice codes the period", (unsigned long)m->starts[pi]);
        return MODE_FAIL;
    }
    return 0;
}

/* After period frames[a..b-1] went out with keep: the tables the decoder now holds (and the
 * statistics of what was sent), and the values it shows. */
static void hold_period(mode_run_t *m, size_t a, size_t b, const uint8_t *mask, unsigned keep)
{
    unsigned i, t;
    size_t k;
    for (t = 0; t < NT; t++) {
        if ((keep >> t) & 1u) {
            if (t >= 2u && b - a == 1u)
                m->st->tables_unread++;
            else
                m->st->tables_kept++;
            continue;
        }
        m->st->tables_sent++;
        m->isent[t] = 1;
        for (i = 2; i < PEPFAP_NUM_FAPS; i++)
            if (mask_ll(mask, i)) {
                m->held[t][i] = table(&m->cur, t)[i];
                m->known[t][i] = 1;
            }
    }
    for (i = 2; i < PEPFAP_NUM_FAPS; i++)
        if (mask_ll(mask, i))
            m->held_value[i] = m->held_alt[i] = m->last[i];
    for (i = 2; i < PEPFAP_NUM_FAPS; i++)
        if (m->lr_filled[i]) { /* a copied side shows its partner's value, clamped alike */
            pepfap_fap_info_t info;
            int64_t lim = (int64_t)(1860u / (m->cfg.fap_quant ? m->cfg.fap_quant : 1u));
            if (pepfap_fap_info(i + 1u, &info) == PEPFAP_OK && m->cfg.fap_quant)
                lim *= (int64_t)info.qp * m->cfg.fap_quant;
            m->held_value[i] = m->last[m->lr_filled[i] - 1u];
            for (k = a; k < b; k++)
                m->st->clamped += m->frames[k].value[i] > lim || m->frames[k].value[i] < -lim;
        }
}

/* Period pi: its mask, its frames with it, the tables fitted to it, the choice of what to send
 * (choose_tables()), then the period coded for real and what the decoder holds after it. */
static int encode_period(mode_run_t *m, size_t pi)
{
    uint8_t mask[PEPFAP_MASK_BYTES] = {0};
    pepfap_fba_ranges_t fit;
    uint32_t clamped = 0;
    unsigned best_keep = 0, rate_keep;
    size_t a = m->starts[pi], b = pi + 1 < m->np ? m->starts[pi + 1] : m->count, k;
    int rc;
    period_mask(m, pi, a, b, mask);
    for (k = a; k < b; k++) {
        m->per[k - a] = m->frames[k];
        memcpy(m->per[k - a].mask, mask, sizeof mask);
    }
    if (pepfap_fba_fit_ranges(m->per, b - a, mask, m->cfg.fap_quant, &fit, &clamped, m->last) != PEPFAP_OK) {
        snprintf(m->err, m->errlen, "range fitting failed");
        return MODE_FAIL;
    }
    rate_keep = m->o->keep && a > 0 && !(m->cfg.flags & PEPFAP_FBA_START_CODES) ? PEPFAP_FBA_KEEP_RATE : 0u;
    rc = choose_tables(m, pi, b - a, mask, &fit, clamped, rate_keep, &best_keep);
    if (rc != 0)
        return rc;
    /* cur is read by enc from here to the next period */
    m->e = pepfap_fba_enc_set_ranges(&m->enc, &m->cur, (uint8_t)(best_keep | rate_keep));
    if (m->e < 0)
        return MODE_ENC_ERROR;
    m->e = code_frames(&m->enc, m->per, b - a, mode_buf, sizeof mode_buf, m->wr, m->ctx, m->st, &m->write_failed);
    if (m->e < 0)
        return MODE_ENC_ERROR;
    /* a window's forced tables sent by a period that masks nothing hold nothing (and inter tables
     * of a one-frame period are not read): the next period sends them (force; an empty first
     * intra frame, for instance) */
    for (k = 0, rc = 0; k < PEPFAP_MASK_BYTES; k++)
        rc |= mask[k];
    m->pending = (unsigned)((!rc && m->gi && (win_start(m, pi, 0) || m->pending & 1u) ? 1u : 0u) |
                            ((!rc || b - a == 1u) && m->gp && (win_start(m, pi, 1) || m->pending & 2u) ? 2u : 0u));
    hold_period(m, a, b, mask, best_keep);
    return 0;
}

/* With fitted tables: period by period, from the decoder's defaults, in a buffer of the longest
 * period's frames. */
static int encode_fitted(mode_run_t *m)
{
    size_t pi, period = 0, n;
    int rc;
    defaults_known(m);
    for (pi = 0; pi < m->np; pi++) {
        n = (pi + 1 < m->np ? m->starts[pi + 1] : m->count) - m->starts[pi];
        if (n > period)
            period = n;
    }
    m->per = malloc((period ? period : 1) * sizeof *m->per);
    if (!m->per) {
        snprintf(m->err, m->errlen, "out of memory");
        return MODE_FAIL;
    }
    for (pi = 0; pi < m->np; pi++)
        if ((rc = encode_period(m, pi)) != 0)
            return rc;
    return 0;
}

/* The stream's end (and its bytes written). */
static int mode_end(mode_run_t *m)
{
    size_t len;
    m->e = pepfap_fba_enc_end(&m->enc, mode_buf, sizeof mode_buf, &len);
    if (m->e < 0)
        return MODE_ENC_ERROR;
    if (len && m->wr && m->wr(m->ctx, mode_buf, len) != 0) {
        m->write_failed = 1;
        return MODE_ENC_ERROR;
    }
    return 0;
}

/* gi, gp (NULL: fitted to each period): per period, the intra / inter tables to send when they
 * are sent (wider ones, fitted to a window of periods, let later periods leave them out). */
/* force: where a window begins (every wi-th / wp-th period; the first one for the window to the
 * end), its intra (bit 0) / inter (bit 1) tables are sent: a choice made period by period sees
 * the cost of a wide table now, not what later periods save by keeping it. lrc (NULL: all 0):
 * pair_rule()'s mode per period. */
static int encode_mode(const pepfap_fap_frame_t *frames, size_t count, const fapenc_opts_t *o,
                       const size_t *starts, size_t np,
                       const pepfap_fba_ranges_t *gi, const pepfap_fba_ranges_t *gp, size_t wi,
                       size_t wp, unsigned force, const uint8_t *lrc,
                       fapenc_write_fn wr, void *ctx, fapenc_stats_t *st, char *err, size_t errlen)
{
    mode_run_t m;
    int rc;
    memset(&m, 0, sizeof m);
    m.frames = frames;
    m.count = count;
    m.o = o;
    m.starts = starts;
    m.np = np;
    m.gi = gi;
    m.gp = gp;
    m.wi = wi;
    m.wp = wp;
    m.force = force;
    m.lrc = lrc;
    m.wr = wr;
    m.ctx = ctx;
    m.st = st;
    m.err = err;
    m.errlen = errlen;
    m.late_join = (o->cfg.flags & PEPFAP_FBA_START_CODES) != 0u;
    m.e = PEPFAP_OK;
    memset(st, 0, sizeof *st);
    rc = mode_setup(&m);
    if (rc == 0)
        rc = o->fitted ? encode_fitted(&m) : encode_unfitted(&m);
    if (rc == 0)
        rc = mode_end(&m);
    if (rc == MODE_ENC_ERROR) {
        if (m.write_failed)
            snprintf(err, errlen, "write");
        else
            snprintf(err, errlen, "frame %lu: %s", st->frames, pepfap_strerror(m.e));
    }
    free(m.per);
    free(m.work);
    free(m.scratch);
    return rc == 0 ? 0 : -1;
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

/* As widen(), the intra (side 0) or the inter (side 1) tables only. */
static void widen_side(pepfap_fba_ranges_t *g, const pepfap_fba_ranges_t *f, unsigned side)
{
    pepfap_fba_ranges_t w = *g;
    widen(&w, f);
    if (side) {
        memcpy(g->inter_max, w.inter_max, sizeof g->inter_max);
        memcpy(g->inter_min, w.inter_min, sizeof g->inter_min);
    } else {
        memcpy(g->intra_max, w.intra_max, sizeof g->intra_max);
        memcpy(g->intra_min, w.intra_min, sizeof g->intra_min);
    }
}

#define NWIN 5
#define WCUSTOM NWIN       /* the window slot of the epoch masks (search_epochs()) */
#define NSLOT (NWIN + 1)
#define NVARIANT 4 /* cost models of the placement (period_cost's variant) */
static const size_t windows[NWIN] = {1, 2, 3, 4, (size_t)-1}; /* periods; -1: to the end */

#define NOPT 6
/* period_cost()'s options: intra (0 sent, 1 defaults, 2 held at the fit) x inter (0 sent,
 * 1 defaults) */
static const uint8_t opt_intra[NOPT] = {0, 1, 0, 1, 2, 2}, opt_inter[NOPT] = {0, 0, 1, 1, 0, 1};
/* the options each cost model may take (bit o) */
static const uint8_t opt_allowed[NVARIANT] = {0x03u, 0x0Fu, 0x10u, 0x30u};

/* One period_cost() run, passed by pointer between its steps. */
typedef struct {
    const pepfap_fap_frame_t *per; /* the period's n frames, with its mask */
    size_t n;
    uint8_t mask[PEPFAP_MASK_BYTES];
    pepfap_fba_config_t cfg;
    pepfap_fba_ranges_t fit, def, full; /* full: the intra tables fitted to the whole period */
    uint32_t nclamped; /* what the fit says cannot be helped */
    unsigned rate_keep, valid, retried; /* valid: bit o, cost[o] is set */
    int leave_out; /* tables may be left to the decoder */
    uint16_t *work;
    size_t words;
    unsigned long cost[NOPT];
} cost_run_t;

/* The mask of frames[a..b-1] (what differs from frame a-1's values, or from 0 with start codes,
 * and the pair rule), and the period's frames with it in per[]. */
static void cost_mask(const pepfap_fap_frame_t *frames, size_t a, size_t b, const fapenc_opts_t *o,
                      pepfap_fap_frame_t *per, uint8_t *mask)
{
    unsigned i;
    size_t k;
    for (i = 2; i < PEPFAP_NUM_FAPS; i++) {
        int need = 0;
        for (k = a; k < b && !need; k++)
            need = differs(&frames[k], i, a ? frames[a - 1].value[i] : 0, o->cfg.fap_quant) ||
                   ((o->cfg.flags & PEPFAP_FBA_START_CODES) && differs(&frames[k], i, 0, o->cfg.fap_quant));
        mask_put(mask, i, need);
    }
    (void)pair_rule(frames, a, b, o->lr, 0, NULL, 0, mask, NULL);
    for (k = a; k < b; k++) {
        per[k - a] = frames[k];
        memcpy(per[k - a].mask, mask, PEPFAP_MASK_BYTES);
    }
}

/* The decoder's default ranges (spec section 2) as range codes, FAPs 3..68. */
static int default_ranges(pepfap_fba_ranges_t *def)
{
    unsigned i;
    for (i = 2; i < PEPFAP_NUM_FAPS; i++) {
        pepfap_fap_info_t info;
        if (pepfap_fap_info(i + 1u, &info) != PEPFAP_OK)
            return -1;
        def->intra_max[i] = def->intra_min[i] = default_code(info.intra_range);
        def->inter_max[i] = def->inter_min[i] = default_code(info.inter_range);
    }
    return 0;
}

/* Bits of the period under option opt, from a fresh encoder (no object start code): cost[opt]
 * and its bit in valid, unless the defaults it takes are narrower than the fit or a forced intra
 * frame clamped (see encode_mode's pass 1). -1: an encoder error. */
static int option_cost(cost_run_t *c, unsigned opt)
{
    static uint8_t buf[PEPFAP_FBA_END_BYTES_MAX];
    unsigned long sum = 0, clamped_now = 0;
    pepfap_fba_ranges_t r = c->fit;
    pepfap_fba_enc_t enc;
    unsigned i, keep;
    size_t k, len;
    int ok = 1;
    for (i = 2; i < PEPFAP_NUM_FAPS; i++) {
        if (!(c->mask[i >> 3] & (1u << (i & 7u))))
            continue;
        if (opt_intra[opt] == 1u) {
            ok &= c->def.intra_max[i] >= c->fit.intra_max[i] && c->def.intra_min[i] >= c->fit.intra_min[i];
            r.intra_max[i] = c->def.intra_max[i];
            r.intra_min[i] = c->def.intra_min[i];
        }
        if (opt_inter[opt]) {
            ok &= c->def.inter_max[i] >= c->fit.inter_max[i] && c->def.inter_min[i] >= c->fit.inter_min[i];
            r.inter_max[i] = c->def.inter_max[i];
            r.inter_min[i] = c->def.inter_min[i];
        }
    }
    if (!ok)
        return 0;
    keep = (opt_intra[opt] ? 3u : 0u) | (opt_inter[opt] || c->n == 1u ? 12u : 0u);
    c->cfg.ranges = &r;
    c->cfg.keep_tables = (uint8_t)(keep | c->rate_keep);
    if (pepfap_fba_enc_init(&enc, &c->cfg, c->work, c->words) != PEPFAP_OK)
        return -1;
    enc.state |= 0x01u; /* ST_STARTED: no object start code in the cost */
    for (k = 0; k < c->n; k++) {
        if (pepfap_fba_enc_frame(&enc, &c->per[k], buf, sizeof buf, &len) < 0)
            return -1;
        sum += enc.last_bits;
        clamped_now += enc.last_clamped;
    }
    if (clamped_now > c->nclamped)
        return 0; /* a forced intra frame clamped: see encode_mode's pass 1 */
    c->cost[opt] = sum;
    c->valid |= 1u << opt;
    return 0;
}

/* Every option open to this run (only sending everything without leaving tables out, or on the
 * retry). */
static int cost_options(cost_run_t *c)
{
    unsigned opt;
    for (opt = 0; opt < NOPT; opt++) {
        if (opt && (!c->leave_out || c->retried))
            break;
        if (opt_inter[opt] && c->n == 1u)
            continue; /* unread anyway: the same as sending none */
        if (option_cost(c, opt) != 0)
            return -1;
    }
    return 0;
}

/* bits[v]: the smallest valid option of each model; -1 if a model has none. */
static int pick_variants(const cost_run_t *c, unsigned long *bits)
{
    unsigned v, opt;
    for (v = 0; v < NVARIANT; v++) {
        unsigned m = c->valid & (c->leave_out && !c->retried ? opt_allowed[v] : 1u);
        int have = 0;
        for (opt = 0; opt < NOPT; opt++)
            if ((m >> opt) & 1u) {
                if (!have || c->cost[opt] < bits[v])
                    bits[v] = c->cost[opt];
                have = 1;
            }
        if (!have)
            return -1;
    }
    return 0;
}

/* Bits of frames[a..b-1] as one intra period, from a fresh encoder, under each cost model of the
 * placement (bits[v], v < NVARIANT; held values taken as frame a-1's). Every model has the tables
 * fitted to the period (intra: the intra frame's values, PEPFAP_FBA_FREE_INTER); they differ in
 * which tables may be left to the decoder, each the smallest of its options:
 *   v0: intra tables sent or the decoder's defaults; inter tables sent;
 *   v1: as v0, the decoder's default inter tables allowed as well;
 *   v2: the intra tables held at the intra frame's fit (one table sent early and kept: its cost
 *       is not this period's); inter tables sent;   v3: as v2 with default inter tables allowed.
 * Without leaving tables out (--all-tables, start codes) every model is v0's. */
static int period_cost(const pepfap_fap_frame_t *frames, size_t a, size_t b, const fapenc_opts_t *o,
                       pepfap_fap_frame_t *per, uint16_t *work, size_t words, unsigned long *bits)
{
    cost_run_t c;
    pepfap_fba_ranges_t own;
    memset(&c, 0, sizeof c);
    c.per = per;
    c.n = b - a;
    c.work = work;
    c.words = words;
    c.leave_out = o->keep && !(o->cfg.flags & PEPFAP_FBA_START_CODES);
    cost_mask(frames, a, b, o, per, c.mask);
    if (pepfap_fba_fit_ranges(per, b - a, c.mask, o->cfg.fap_quant, &c.fit, &c.nclamped, NULL) != PEPFAP_OK)
        return -1;
    c.full = c.fit;
    if (pepfap_fba_fit_ranges(per, 1, c.mask, o->cfg.fap_quant, &own, NULL, NULL) != PEPFAP_OK)
        return -1;
    memcpy(c.fit.intra_max, own.intra_max, sizeof c.fit.intra_max);
    memcpy(c.fit.intra_min, own.intra_min, sizeof c.fit.intra_min);
    c.cfg = o->cfg;
    c.cfg.flags = (uint8_t)(c.cfg.flags | PEPFAP_FBA_FREE_INTER);
    c.cfg.intra_period = 0;
    c.rate_keep = c.leave_out && a > 0 ? PEPFAP_FBA_KEEP_RATE : 0u;
    if (default_ranges(&c.def) != 0)
        return -1;
    for (;;) {
        /* FAP 4's pair never 0 / 0: see keep_candidate() */
        if (c.fit.intra_max[3] == 0 && c.fit.intra_min[3] == 0)
            c.fit.intra_max[3] = 1;
        if (c.fit.inter_max[3] == 0 && c.fit.inter_min[3] == 0)
            c.fit.inter_max[3] = 1;
        if (cost_options(&c) != 0)
            return -1;
        if (pick_variants(&c, bits) == 0)
            return 0;
        if (c.retried) /* as encode_mode's pass 1: intra tables over the whole period, sent */
            return -1;
        c.retried = 1;
        c.fit = c.full;
        c.valid = 0;
    }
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
                   unsigned wp, const size_t *wsz, unsigned force, const uint8_t *lrc, unsigned long *bits,
                   char *err, size_t errlen)
{
    fapenc_stats_t st;
    if (encode_mode(frames, count, o, starts, np, win[wi], win[wp], wsz[0], wsz[1], force, lrc, NULL, NULL, &st,
                    err, errlen) != 0)
        return -1;
    *bits = st.bits;
    return 0;
}

/* A plan as measured: its periods, pair modes per period, the windows and epoch masks chosen
 * (slot indices into plan_t.win), and its whole-file bits. */
typedef struct {
    size_t *starts, np, cw[2];
    uint8_t *lrc;
    unsigned wi, wp, force;
    unsigned long bits;
    int valid;
    int full; /* the best plan of the candidates main measured: refined with two rounds */
} snap_t;

#define NSTART 3 /* refine() runs from this many of the best candidate placements (multi_start()) */

/* The planner's state in fapenc_encode(), passed by pointer between its steps: the candidate
 * placements, the windows of fitted tables, and the best choice measured so far. */
typedef struct {
    const pepfap_fap_frame_t *frames;
    size_t count;
    const fapenc_opts_t *o;
    char *err;
    size_t errlen;
    pepfap_fba_ranges_t *fits, *win[NSLOT];
    size_t cw[2]; /* the epoch masks of slot WCUSTOM: intra, inter tables (EPOCH_BIT set) */
    size_t *starts;      /* the placement being measured */
    size_t *best_starts; /* the best one: best_np periods */
    size_t *all_starts;  /* place_intra()'s, all_np[v] for model v at all_starts + v * count */
    uint8_t *lrc;        /* per period of the best placement: pair_rule()'s mode (0 while placing) */
    size_t all_np[NVARIANT];
    size_t period, best_np;
    int placed; /* place_intra() succeeded: placements to try and to search around */
    unsigned best_i, best_p, best_force;
    unsigned long best_bits;
    int first; /* nothing measured yet */
    snap_t top[NSTART]; /* the best candidate placements, fewest bits first (best_windows()) */
} plan_t;

static int plan_alloc(plan_t *p)
{
    unsigned wi;
    p->starts = malloc(p->count * sizeof *p->starts);
    p->best_starts = malloc(p->count * sizeof *p->best_starts);
    p->all_starts = malloc(p->count * NVARIANT * sizeof *p->all_starts);
    p->lrc = malloc(p->count);
    if (p->lrc)
        memset(p->lrc, (int)PAIR_SIDE, p->count);
    p->fits = calloc(p->count, sizeof *p->fits);
    for (wi = 0; wi < NSLOT; wi++)
        p->win[wi] = calloc(p->count, sizeof *p->win[wi]);
    p->cw[0] = p->cw[1] = EPOCH_BIT | 1u;
    for (wi = 0; wi < NSLOT; wi++)
        if (!p->win[wi])
            p->fits = (free(p->fits), NULL);
    for (wi = 0; wi < NSTART; wi++) {
        p->top[wi].starts = malloc(p->count * sizeof *p->top[wi].starts);
        p->top[wi].lrc = malloc(p->count);
        if (!p->top[wi].starts || !p->top[wi].lrc)
            p->fits = (free(p->fits), NULL);
    }
    return !p->starts || !p->best_starts || !p->all_starts || !p->lrc || !p->fits ? -1 : 0;
}

static void plan_free(plan_t *p)
{
    unsigned wi;
    free(p->starts);
    free(p->best_starts);
    free(p->all_starts);
    free(p->lrc);
    free(p->fits);
    for (wi = 0; wi < NSLOT; wi++)
        free(p->win[wi]);
    for (wi = 0; wi < NSTART; wi++) {
        free(p->top[wi].starts);
        free(p->top[wi].lrc);
    }
}

/* The plan in p->starts[0..np-1] with p->lrc, p->cw and the windows (wi, wp, force) into s. */
static void snap_save(const plan_t *p, snap_t *s, size_t np, unsigned wi, unsigned wp, unsigned force,
                      unsigned long bits)
{
    memcpy(s->starts, p->starts, np * sizeof *s->starts);
    memcpy(s->lrc, p->lrc, p->count);
    s->np = np;
    s->cw[0] = p->cw[0];
    s->cw[1] = p->cw[1];
    s->wi = wi;
    s->wp = wp;
    s->force = force;
    s->bits = bits;
    s->valid = 1;
}

/* Plan s as the best one so far (p->best_*, p->starts, p->lrc, p->cw). */
static void snap_load(plan_t *p, const snap_t *s)
{
    memcpy(p->starts, s->starts, s->np * sizeof *p->starts);
    memcpy(p->best_starts, s->starts, s->np * sizeof *p->best_starts);
    memcpy(p->lrc, s->lrc, p->count);
    p->best_np = s->np;
    p->cw[0] = s->cw[0];
    p->cw[1] = s->cw[1];
    p->best_i = s->wi;
    p->best_p = s->wp;
    p->best_force = s->force;
    p->best_bits = s->bits;
    p->first = 0;
}

/* A candidate placement measured (p->starts[0..np-1], p->lrc): into the list of the best NSTART
 * distinct ones. */
static void top_insert(plan_t *p, size_t np, unsigned wi, unsigned wp, unsigned force, unsigned long bits)
{
    snap_t tmp;
    unsigned k, j;
    for (k = 0; k < NSTART; k++)
        if (p->top[k].valid && p->top[k].np == np && !memcmp(p->top[k].starts, p->starts, np * sizeof *p->starts)) {
            if (bits >= p->top[k].bits)
                return;
            break; /* the same placement, better: replaced in place below */
        }
    if (k == NSTART) {
        for (k = 0; k < NSTART && p->top[k].valid && p->top[k].bits <= bits; k++)
            ;
        if (k == NSTART)
            return;
        tmp = p->top[NSTART - 1u]; /* the last one's buffers are reused */
        for (j = NSTART - 1u; j > k; j--)
            p->top[j] = p->top[j - 1u];
        p->top[k] = tmp;
        p->top[k].full = 0;
    }
    snap_save(p, &p->top[k], np, wi, wp, force, bits);
    for (; k > 0 && p->top[k].bits < p->top[k - 1u].bits; k--) {
        tmp = p->top[k];
        p->top[k] = p->top[k - 1u];
        p->top[k - 1u] = tmp;
    }
}

/* The windows for periods p->starts[0..np-1]. */
/* Slot WCUSTOM from the fits: period q's intra / inter tables fitted to the periods from q to the
 * next one of its epoch mask. */
static void custom_windows(plan_t *p, size_t np)
{
    unsigned side;
    size_t q, r;
    for (q = 0; q < np; q++)
        memset(&p->win[WCUSTOM][q], 0, sizeof p->win[WCUSTOM][q]);
    for (side = 0; side < 2u; side++)
        for (q = 0; q < np; q++)
            for (r = q; r < np && (r == q || r >= EPOCH_MAX || !((p->cw[side] >> r) & 1u)); r++)
                widen_side(&p->win[WCUSTOM][q], &p->fits[r], side);
}

static int plan_windows(plan_t *p, size_t np)
{
    if (build_windows(p->frames, p->count, p->o, p->starts, np, p->fits, p->win) != 0) {
        snprintf(p->err, p->errlen, "range fitting failed");
        return -1;
    }
    custom_windows(p, np);
    return 0;
}

/* The window size of slot w for the intra (side 0) / inter (side 1) tables. */
static size_t slot_size(const plan_t *p, unsigned w, unsigned side)
{
    return w == WCUSTOM ? p->cw[side] : windows[w];
}

static int plan_measure(plan_t *p, size_t np, unsigned wi, unsigned wp, unsigned force, unsigned long *bits)
{
    size_t wsz[2];
    wsz[0] = slot_size(p, wi, 0);
    wsz[1] = slot_size(p, wp, 1);
    return measure(p->frames, p->count, p->o, p->starts, np, p->win, wi, wp, wsz, force, p->lrc, bits, p->err,
                   p->errlen);
}

/* Whole-file bits of placement p->starts[0..np-1] with the best windows and force found. */
static int plan_try(plan_t *p, size_t np, unsigned long *bits)
{
    if (plan_windows(p, np) != 0)
        return -1;
    return plan_measure(p, np, p->best_i, p->best_p, p->best_force, bits);
}

/* From the windows chosen (*wi, *wp, *force): the intra (side 0) or inter (side 1) tables of the
 * window to the end sent first at period 1..31 instead of 0 (force bits 2-6 / 7-11; the periods
 * before it choose their tables alone), kept where that makes the whole file smaller. */
static int best_late_start(plan_t *p, size_t np, unsigned *wi, unsigned *wp, unsigned *force, unsigned long *best)
{
    unsigned side, at, f, ti, tp;
    unsigned long bits;
    for (side = 0; side < 2u; side++)
        for (at = 1; at < 32u && at < np; at++) {
            ti = side ? *wi : NWIN - 1u;
            tp = side ? NWIN - 1u : *wp;
            f = ((*force & ~(31u << (2u + 5u * side))) | (at << (2u + 5u * side))) | (1u << side);
            if (plan_measure(p, np, ti, tp, f, &bits) != 0)
                return -1;
            if (bits < *best) {
                *best = bits;
                *force = f;
                *wi = ti;
                *wp = tp;
            }
        }
    return 0;
}

/* For placement p->starts[0..np-1] (windows built): every pair of windows with the tables chosen
 * period by period; then, from the best pair, sending the window's tables where it begins
 * (force), for the intra and the inter tables in turn (two rounds). The best goes to p->best_*
 * if it beats it. */
static int best_windows(plan_t *p, size_t np)
{
    unsigned cand_i = 0, cand_p = 0, cand_f = 0, round, side, w, f, wi, wp;
    unsigned long cand_bits = 0, bits;
    int have = 0;
    for (wi = 0; wi < NWIN; wi++)
        for (wp = 0; wp < NWIN; wp++) {
            if (np == 1 && (wi || wp))
                break; /* one period: nothing to choose */
            if (plan_measure(p, np, wi, wp, 0, &bits) != 0)
                return -1;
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
                if (plan_measure(p, np, ti, tp, f, &bits) != 0)
                    return -1;
                if (bits < cand_bits) {
                    cand_bits = bits;
                    cand_i = ti;
                    cand_p = tp;
                    cand_f = f;
                }
            }
    if (np > 1 && best_late_start(p, np, &cand_i, &cand_p, &cand_f, &cand_bits) != 0)
        return -1;
    top_insert(p, np, cand_i, cand_p, cand_f, cand_bits);
    if (p->first || cand_bits < p->best_bits) {
        p->best_bits = cand_bits;
        p->best_i = cand_i;
        p->best_p = cand_p;
        p->best_force = cand_f;
        p->best_np = np;
        memcpy(p->best_starts, p->starts, np * sizeof *p->starts);
        p->first = 0;
    }
    return 0;
}

/* Candidate placements: the dynamic programming under each variant of its cost model (which sees
 * each period alone, from a fresh encoder, so neither is exact), or intra frames every period
 * frames; each measured over the whole file with every pair of windows (intra tables, inter
 * tables; window 1 is the period's own fit), best_windows(). */
static int plan_placements(plan_t *p)
{
    unsigned variant;
    size_t np, a, v2;
    for (variant = 0; variant < NVARIANT; variant++) {
        if (!p->placed && variant)
            break;
        if ((!p->o->keep || (p->o->cfg.flags & PEPFAP_FBA_START_CODES)) && variant)
            break; /* every model is the first there */
        if (p->placed) {
            np = p->all_np[variant];
            memcpy(p->starts, p->all_starts + variant * p->count, np * sizeof *p->starts);
        } else {
            for (np = 0, a = 0; a < p->count; a += p->period)
                p->starts[np++] = a;
        }
        for (v2 = 0; v2 < variant; v2++) /* the same placement as an earlier model: measured */
            if (p->placed && p->all_np[v2] == np &&
                !memcmp(p->all_starts + v2 * p->count, p->starts, np * sizeof *p->starts))
                break;
        if (v2 < variant)
            continue;
        if (plan_windows(p, np) != 0 || best_windows(p, np) != 0)
            return -1;
    }
    return 0;
}

/* In p->starts, the best placement with intra frame j moved by `move` frames (0: dropped), into
 * *tnp periods; 1 if that passes a neighbour or leaves a gap over the intra period. */
static int moved_starts(plan_t *p, size_t j, int move, size_t *tnp)
{
    size_t np = p->best_np, maxgap = p->period, pos;
    size_t lo = p->best_starts[j - 1], hi = j + 1 < np ? p->best_starts[j + 1] : p->count;
    const size_t *bs = p->best_starts;
    if (move == 0) {
        if (hi - lo > maxgap)
            return 1;
        memcpy(p->starts, bs, j * sizeof *p->starts);
        memcpy(p->starts + j, bs + j + 1, (np - j - 1) * sizeof *p->starts);
        *tnp = np - 1;
        return 0;
    }
    if ((move < 0 && bs[j] < lo + 1u + (size_t)-move) || (move > 0 && bs[j] + (size_t)move + 1u > hi))
        return 1; /* it would pass a neighbour */
    pos = move < 0 ? bs[j] - (size_t)-move : bs[j] + (size_t)move;
    if (pos - lo > maxgap || hi - pos > maxgap)
        return 1;
    memcpy(p->starts, bs, np * sizeof *p->starts);
    p->starts[j] = pos;
    *tnp = np;
    return 0;
}

/* Each intra frame moved by up to 3 frames either way, or dropped; the first change that makes
 * the whole file smaller is kept (and the search goes on from it). */
static int search_moves(plan_t *p, int *better)
{
    static const int moves[13] = {-6, -5, -4, -3, -2, -1, 1, 2, 3, 4, 5, 6, 0}; /* 0: drop it */
    unsigned long bits;
    unsigned mi;
    size_t j, tnp;
    for (j = 1; j < p->best_np; j++)
        for (mi = 0; mi < 13u; mi++) {
            if (moved_starts(p, j, moves[mi], &tnp) != 0)
                continue;
            if (plan_try(p, tnp, &bits) != 0)
                return -1;
            if (bits < p->best_bits) {
                p->best_bits = bits;
                p->best_np = tnp;
                memcpy(p->best_starts, p->starts, tnp * sizeof *p->starts);
                *better = 1;
                break;
            }
        }
    return 0;
}

/* Or one more intra frame inside a period (at a quarter, half, three quarters). */
static int search_inserts(plan_t *p, int *better)
{
    unsigned long bits;
    unsigned qi;
    size_t j, lo, hi, pos, np;
    for (j = 0; j < p->best_np && !*better; j++) {
        np = p->best_np;
        lo = p->best_starts[j];
        hi = j + 1 < np ? p->best_starts[j + 1] : p->count;
        for (qi = 1; qi < 4u && !*better; qi++) {
            pos = lo + (hi - lo) * qi / 4u;
            if (pos <= lo || pos >= hi)
                continue;
            memcpy(p->starts, p->best_starts, (j + 1) * sizeof *p->starts);
            p->starts[j + 1] = pos;
            memcpy(p->starts + j + 2, p->best_starts + j + 1, (np - j - 1) * sizeof *p->starts);
            if (plan_try(p, np + 1, &bits) != 0)
                return -1;
            if (bits < p->best_bits) {
                p->best_bits = bits;
                p->best_np = np + 1;
                memcpy(p->best_starts, p->starts, p->best_np * sizeof *p->starts);
                *better = 1;
            }
        }
    }
    return 0;
}

/* Local search on the real cost (the placement's model sees each period alone): moves, drops and
 * insertions of intra frames, keeping a change that makes the whole file smaller; two rounds. */
static int local_search(plan_t *p)
{
    unsigned round;
    for (round = 0; round < 4u; round++) {
        int better = 0;
        if (search_moves(p, &better) != 0 || (!better && search_inserts(p, &better) != 0))
            return -1;
        if (!better)
            break;
    }
    return 0;
}

/* For the best placement (windows built for it): pair_rule()'s mode period by period, each of
 * PAIR_SIDE, PAIR_BOTH and both kept where the whole file gets smaller (SPEC.md 4.3). */
static int search_pairs(plan_t *p)
{
    static const uint8_t modes[3] = {0, PAIR_BOTH, PAIR_SIDE | PAIR_BOTH};
    unsigned long bits;
    unsigned mi;
    size_t j;
    for (j = 0; j < p->best_np; j++)
        for (mi = 0; mi < 3u; mi++) {
            uint8_t was = p->lrc[j];
            p->lrc[j] = modes[mi];
            if (plan_measure(p, p->best_np, p->best_i, p->best_p, p->best_force, &bits) != 0)
                return -1;
            if (bits < p->best_bits)
                p->best_bits = bits;
            else
                p->lrc[j] = was;
        }
    return 0;
}

/* ---- Intra placement by dynamic programming over exact period costs (SPEC.md 4.3) ---------- */

/* What encoder and decoder hold at a period boundary (mode_run_t's state), and the cheapest path
 * of periods found to it. */
typedef struct {
    pepfap_fba_enc_t enc; /* enc.cfg.ranges points to the run's cur, enc.work to its work */
    pepfap_fba_ranges_t cur;
    uint8_t held[NT][PEPFAP_NUM_FAPS], known[NT][PEPFAP_NUM_FAPS];
    int32_t held_value[PEPFAP_NUM_FAPS], held_alt[PEPFAP_NUM_FAPS];
    uint8_t isent[NT];
    unsigned long bits; /* the path's bits so far */
    size_t from;        /* where its last period starts */
    uint8_t lrc;        /* that period's pair_rule() mode */
    uint8_t valid;
} dp_node_t;

/* The state from the run into node n (save 1) or back (save 0); the workspace is not copied:
 * every period starts with an intra frame, which sets every reconstruction and model it reads
 * (as choose_tables()'s trials rely on). */
static void dp_copy(mode_run_t *m, dp_node_t *n, int save)
{
    struct {
        void *run, *node;
        size_t size;
    } f[7];
    unsigned k;
    f[0].run = &m->enc, f[0].node = &n->enc, f[0].size = sizeof n->enc;
    f[1].run = &m->cur, f[1].node = &n->cur, f[1].size = sizeof n->cur;
    f[2].run = m->held, f[2].node = n->held, f[2].size = sizeof n->held;
    f[3].run = m->known, f[3].node = n->known, f[3].size = sizeof n->known;
    f[4].run = m->held_value, f[4].node = n->held_value, f[4].size = sizeof n->held_value;
    f[5].run = m->held_alt, f[5].node = n->held_alt, f[5].size = sizeof n->held_alt;
    f[6].run = m->isent, f[6].node = n->isent, f[6].size = sizeof n->isent;
    for (k = 0; k < 7u; k++)
        memcpy(save ? f[k].node : f[k].run, save ? f[k].run : f[k].node, f[k].size);
}

/* Frames [a, b) as one period after node[a]'s path: node[b] keeps the cheaper path. The period
 * is coded for real (encode_period(): its mask from what the decoder holds, its tables chosen by
 * trial encodes, pairs by PAIR_SIDE; the other pair modes are left to search_pairs(), which
 * measured as well with them here), so the path's bits are exact. */
static void dp_relax(mode_run_t *m, dp_node_t *node, size_t a, size_t b)
{
    size_t span[2];
    fapenc_stats_t st;
    uint8_t mode = PAIR_SIDE;
    span[0] = a;
    span[1] = b;
    dp_copy(m, &node[a], 0);
    m->starts = span;
    m->np = 2;
    m->lrc = &mode;
    memset(&st, 0, sizeof st);
    m->st = &st;
    if (encode_period(m, 0) != 0)
        return; /* no table choice codes it: not a candidate */
    if (!node[b].valid || node[a].bits + st.bits < node[b].bits) {
        dp_copy(m, &node[b], 1);
        node[b].bits = node[a].bits + st.bits;
        node[b].from = a;
        node[b].lrc = mode;
        node[b].valid = 1;
    }
}

/* The run the dynamic programming codes its periods with (no output). */
static int dp_setup(const plan_t *p, mode_run_t *m, char *err, size_t errlen)
{
    memset(m, 0, sizeof *m);
    m->frames = p->frames;
    m->count = p->count;
    m->o = p->o;
    m->err = err;
    m->errlen = errlen;
    m->late_join = (p->o->cfg.flags & PEPFAP_FBA_START_CODES) != 0u;
    if (mode_setup(m) != 0)
        return -1;
    defaults_known(m);
    m->per = malloc(p->period * sizeof *m->per);
    return m->per ? 0 : -1;
}

/* Periods of 1..p->period frames by dynamic programming over the frames: for each end b the
 * cheapest path of periods to it, each period coded exactly after its predecessor's path (the
 * decoder's tables, values and left/right copies carried along: the cost the placement models of
 * place_intra() only estimate, from a fresh encoder). One state per frame: a dearer path to b
 * whose tables or values would serve later periods better is not kept, so the plan is real and
 * its bits (*bits) exact, but it is not proved optimal. Into p->starts, *np periods, p->lrc. */
static int dp_place(plan_t *p, size_t *np, unsigned long *bits)
{
    char err[128];
    mode_run_t m;
    dp_node_t *node = calloc(p->count + 1, sizeof *node);
    size_t a, b, k;
    int rc = -1;
    memset(&m, 0, sizeof m);
    if (!node || dp_setup(p, &m, err, sizeof err) != 0)
        goto out;
    dp_copy(&m, &node[0], 1);
    node[0].valid = 1;
    for (b = 1; b <= p->count; b++)
        for (a = b > p->period ? b - p->period : 0; a < b; a++)
            if (node[a].valid)
                dp_relax(&m, node, a, b);
    if (!node[p->count].valid)
        goto out;
    *bits = node[p->count].bits;
    for (*np = 0, b = p->count; b > 0; b = node[b].from)
        ++*np;
    for (k = *np, b = p->count; b > 0; b = node[b].from) {
        p->starts[--k] = node[b].from;
        p->lrc[k] = node[b].lrc;
    }
    rc = 0;
out:
    free(m.per);
    free(m.work);
    free(m.scratch);
    free(node);
    return rc;
}

/* The dynamic programming's plan as one more candidate (measured over the whole file with every
 * pair of windows, best_windows()); its pair modes kept if it is the best, else all PAIR_SIDE
 * again. A failure (out of memory) leaves the other candidates. *dp_bits: its path's bits. */
static int plan_dp(plan_t *p, unsigned long *dp_bits)
{
    unsigned long before = p->best_bits;
    size_t np = 0;
    if (dp_place(p, &np, dp_bits) != 0) {
        memset(p->lrc, (int)PAIR_SIDE, p->count);
        return 0;
    }
    if (plan_windows(p, np) != 0 || best_windows(p, np) != 0)
        return -1;
    if (!p->first && p->best_bits < before)
        return 0;
    memset(p->lrc, (int)PAIR_SIDE, p->count);
    return 0;
}

/* One more candidate placement: the exact-path dynamic programming run for a decoder that keeps
 * the left/right copy in its state (lr_state 1; its plan then coded for both readings like every
 * other, best_windows()). Its paths leave pairs to the copy where the safe reading would pay for
 * it at once; measured for both readings over the whole file, its plan can still be the better
 * start (hate.fap, SPEC.md 4.3). Out of memory: no candidate. */
static int plan_dp_state(plan_t *p)
{
    const fapenc_opts_t *o = p->o;
    fapenc_opts_t state_reading = *o;
    unsigned long bits = 0, before = p->best_bits;
    size_t np = 0;
    int rc;
    uint8_t *lrc = malloc(p->count);
    if (!lrc)
        return 0;
    memcpy(lrc, p->lrc, p->count);
    state_reading.lr_state = 1;
    p->o = &state_reading;
    rc = dp_place(p, &np, &bits);
    p->o = o;
    if (rc == 0 && (plan_windows(p, np) != 0 || best_windows(p, np) != 0)) {
        free(lrc);
        return -1;
    }
    if (!(p->best_bits < before)) /* the best plan's pair modes back (dp_place() wrote its own) */
        memcpy(p->lrc, lrc, p->count);
    free(lrc);
    return 0;
}

/* fapenc_opts_t.place 2: the dynamic programming's plan alone, coded as it coded it (each
 * period's own tables, its pair modes): st->bits is then its path's bits (st->dp_bits). */
static int encode_dp_only(plan_t *p, fapenc_write_fn wr, void *ctx, fapenc_stats_t *st)
{
    unsigned long bits = 0;
    size_t np = 0;
    int rc;
    if (dp_place(p, &np, &bits) != 0) {
        snprintf(p->err, p->errlen, "out of memory, or no plan codes the file");
        return -1;
    }
    rc = encode_mode(p->frames, p->count, p->o, p->starts, np, NULL, NULL, 0, 0, 0, p->lrc, wr, ctx, st, p->err,
                     p->errlen);
    st->dp_bits = bits;
    return rc;
}

/* From the best plan so far: the local search of intra frames, then the pair modes, twice; the
 * best plan's windows built, in p->starts. */
/* The epoch mask side's tables of the best plan go out with now: its window's starts. */
static size_t epoch_of_best(const plan_t *p, unsigned side)
{
    unsigned w = side ? p->best_p : p->best_i;
    size_t mask = 0, q, ws;
    if (w == WCUSTOM)
        return p->cw[side];
    ws = windows[w];
    for (q = 0; q < p->best_np && q < EPOCH_MAX; q++)
        if (ws == (size_t)-1 ? q == ((p->best_force >> (2u + 5u * side)) & 31u) : q % ws == 0u)
            mask |= (size_t)1 << q;
    return EPOCH_BIT | mask;
}

/* For the best placement (windows built): the periods that send the intra (side 0) / inter
 * (side 1) tables as any set, not only every w-th (the windows), each set's tables sent where it
 * says (force) and fitted to the periods up to the next: with up to EPOCH_ALL periods every set
 * is measured, else from the best window's set each period's bit is flipped while that makes the
 * whole file smaller (up to 3 rounds); the inter tables first. */
static int search_epochs(plan_t *p)
{
    unsigned side, round, f, wi, wp;
    size_t k, np = p->best_np, was, ncand = np <= EPOCH_ALL ? (size_t)1 << np : np;
    unsigned long bits;
    if (np < 2u || np > EPOCH_MAX)
        return 0;
    for (side = 2u; side-- > 0u;) {
        p->cw[side] = epoch_of_best(p, side);
        for (round = 0; round < (np <= EPOCH_ALL ? 1u : 3u); round++) {
            int better = 0;
            for (k = 0; k < ncand; k++) {
                was = p->cw[side];
                p->cw[side] = np <= EPOCH_ALL ? EPOCH_BIT | k : p->cw[side] ^ ((size_t)1 << k);
                custom_windows(p, np);
                wi = side ? p->best_i : WCUSTOM;
                wp = side ? WCUSTOM : p->best_p;
                f = (p->best_force & ~(31u << (2u + 5u * side))) | (1u << side);
                if (plan_measure(p, np, wi, wp, f, &bits) != 0)
                    return -1;
                if (bits < p->best_bits) {
                    p->best_bits = bits;
                    p->best_i = wi;
                    p->best_p = wp;
                    p->best_force = f;
                    better = 1;
                } else {
                    p->cw[side] = was;
                }
            }
            if (!better)
                break;
        }
        custom_windows(p, np);
    }
    return 0;
}

static int refine(plan_t *p, unsigned rounds)
{
    unsigned round;
    for (round = 0; round < rounds; round++) {
        if (p->placed && local_search(p) != 0)
            return -1;
        memcpy(p->starts, p->best_starts, p->best_np * sizeof *p->starts);
        if (plan_windows(p, p->best_np) != 0)
            return -1;
        if (!p->o->lr || p->o->cfg.profile != PEPFAP_FBA_INTER)
            break;
        if (search_pairs(p) != 0 || search_epochs(p) != 0)
            return -1;
    }
    return 0;
}

/* refine() from each of the best NSTART candidate placements in turn (the local search ends in a
 * local minimum: another start may end lower), the best result as p's best plan, windows built.
 * The best candidate and the plan main refined alone (snap_t.full) get two rounds, so the result
 * is never bigger than main's; the others one (two found no more on the shared files). */
static int multi_start(plan_t *p)
{
    snap_t res;
    unsigned k;
    int rc = -1;
    memset(&res, 0, sizeof res);
    res.starts = malloc(p->count * sizeof *res.starts);
    res.lrc = malloc(p->count);
    if (!res.starts || !res.lrc) {
        snprintf(p->err, p->errlen, "out of memory");
        goto out;
    }
    for (k = 0; k < NSTART && p->top[k].valid; k++) {
        snap_load(p, &p->top[k]);
        if (refine(p, k == 0 || p->top[k].full ? 2u : 1u) != 0)
            goto out;
        if (!res.valid || p->best_bits < res.bits)
            snap_save(p, &res, p->best_np, p->best_i, p->best_p, p->best_force, p->best_bits);
    }
    if (!res.valid) { /* nothing measured (cannot happen: the first placement always is) */
        snprintf(p->err, p->errlen, "no plan");
        goto out;
    }
    snap_load(p, &res);
    rc = plan_windows(p, res.np);
out:
    free(res.starts);
    free(res.lrc);
    return rc;
}

/* What value x of FAP n is coded as at quantiser step `step`: x itself, or at a tie (x exactly
 * half-way between two multiples of the step, both within half a step of it, SPEC.md 4.3) the two
 * multiples, the lower first; never 0 for an Xface lip FAP. Returns how many (1 or 2) in c. */
static unsigned tie_values(unsigned n, int64_t x, int64_t step, int64_t *c)
{
    c[0] = x;
    if (step <= 0 || step % 2 != 0 || (2 * x) % step != 0 || ((2 * x) / step) % 2 == 0)
        return 1; /* an odd step has no integer value half-way */
    c[0] = x - step / 2;
    c[1] = x + step / 2;
    if (fapfile_xface_lip_fap(n) && (c[0] == 0 || c[1] == 0)) { /* Xface would fill a 0 (spec A.6) */
        c[0] = c[0] == 0 ? c[1] : c[0];
        return 1;
    }
    return 2;
}

/* The quantiser's ties: the syntax does not say which multiple a value half-way decodes to (the
 * library's quantiser, spec 8.3, decides by the coded difference alone: half a step to 0, 1.5 or
 * more steps away from the prediction). Per FAP over the file the choice is a shortest path over
 * the frames (two states at a tie, one elsewhere): a change from the previous frame's value costs
 * TIE_CHANGE steps plus its size in steps, so the face stays put where the file allows and a FAP
 * moving back and forth by 1.5 steps moves by one. The chosen values replace the
 * file's (every later choice - masks, ranges, pairs, placement - sees values on the grid, decoded
 * exactly); two FAPs with the same value in every frame (the sides of a symmetric pair) get the
 * same choices. Returns the number of values at a tie; -1 out of memory. */
#define TIE_CHANGE 3
static long choose_ties(pepfap_fap_frame_t *fr, size_t count, unsigned q)
{
    uint8_t *back = malloc(count * 2u);
    long ties = 0;
    unsigned n;
    if (!back)
        return -1;
    for (n = 3; n <= PEPFAP_NUM_FAPS && q > 0u; n++) {
        pepfap_fap_info_t info;
        int64_t step, cost[2] = {0, 0}, prev[2] = {0, 0}, c[2];
        unsigned nprev = 1, nc, j, k;
        size_t t;
        if (pepfap_fap_info(n, &info) != PEPFAP_OK)
            continue;
        step = (int64_t)info.qp * q;
        for (t = 0; t < count; t++) {
            int64_t best[2] = {0, 0};
            nc = tie_values(n, fr[t].value[n - 1u], step, c);
            ties += nc == 2u;
            for (j = 0; j < nc; j++)
                for (k = 0; k < nprev; k++) {
                    int64_t d = c[j] > prev[k] ? c[j] - prev[k] : prev[k] - c[j];
                    int64_t cc = cost[k] + (d ? TIE_CHANGE * step : 0) + d;
                    if (k == 0 || cc < best[j]) {
                        best[j] = cc;
                        back[2u * t + j] = (uint8_t)k;
                    }
                }
            for (j = 0; j < nc; j++) {
                cost[j] = best[j];
                prev[j] = c[j];
            }
            nprev = nc;
        }
        k = nprev == 2u && cost[1] < cost[0] ? 1u : 0u;
        for (t = count; t-- > 0;) { /* back along the cheapest path */
            (void)tie_values(n, fr[t].value[n - 1u], step, c);
            fr[t].value[n - 1u] = (int32_t)c[k];
            k = back[2u * t + k];
        }
    }
    free(back);
    return ties;
}

int fapenc_encode(const pepfap_fap_frame_t *frames, size_t count, const fapenc_opts_t *o,
                  fapenc_write_fn wr, void *ctx, fapenc_stats_t *st, char *err, size_t errlen)
{
    plan_t p;
    unsigned long dp_bits = 0;
    pepfap_fap_frame_t *tied;
    long ties;
    int rc = -1;
    if (!o->fitted || count == 0)
        return encode_mode(frames, count, o, NULL, 0, NULL, NULL, 0, 0, 0, NULL, wr, ctx, st, err, errlen);
    memset(&p, 0, sizeof p);
    tied = malloc(count * sizeof *tied);
    ties = -1;
    if (tied) {
        memcpy(tied, frames, count * sizeof *tied);
        ties = choose_ties(tied, count, o->cfg.fap_quant);
    }
    if (ties < 0) {
        free(tied);
        snprintf(err, errlen, "out of memory");
        return -1;
    }
    frames = tied;
    p.frames = frames;
    p.count = count;
    p.o = o;
    p.err = err;
    p.errlen = errlen;
    p.first = 1;
    p.period = o->cfg.profile == PEPFAP_FBA_INTRA_ONLY ? 1u : o->cfg.intra_period ? o->cfg.intra_period : count;
    if (plan_alloc(&p) != 0) {
        snprintf(err, errlen, "out of memory");
        goto out;
    }
    if (o->place == 2 && o->cfg.profile == PEPFAP_FBA_INTER && o->cfg.intra_period > 1u) {
        rc = encode_dp_only(&p, wr, ctx, st);
        goto out;
    }
    p.placed = o->cfg.profile == PEPFAP_FBA_INTER && o->cfg.intra_period > 1u && o->place &&
               place_intra(frames, count, o, p.period, p.all_starts, p.all_np) == 0;
    if (plan_placements(&p) != 0 || (p.placed && plan_dp(&p, &dp_bits) != 0))
        goto out;
    p.top[0].full = 1;
    if (p.placed && !o->lr_state && o->lr && plan_dp_state(&p) != 0)
        goto out;
    if (multi_start(&p) != 0)
        goto out;
    rc = encode_mode(frames, count, o, p.starts, p.best_np, p.win[p.best_i], p.win[p.best_p], slot_size(&p, p.best_i, 0),
                     slot_size(&p, p.best_p, 1), p.best_force, p.lrc, wr, ctx, st, err, errlen);
    st->dp_bits = dp_bits;
out:
    if (rc == 0)
        st->ties = (unsigned long)ties;
    plan_free(&p);
    free(tied);
    return rc;
}
