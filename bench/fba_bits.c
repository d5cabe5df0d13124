/* SPDX-License-Identifier: Zlib */
/*
 * bench_fba: what the FBA encoder costs on real data. For every .fap file given (and one
 * synthetic PEP-driven sequence), per profile and fap_quant: frames, mean and worst bits per
 * frame, kbit/s at 25 fps, the largest reconstruction error after decoding (FAP units, and in
 * steps: must be <= 0.5), and the encoder's RAM. Prints Markdown.
 *
 *   build/bench_fba FILE.fap...       (make bench-fba runs it over ref/data/fap)
 *   build/bench_fba --host-only FILE.fap...   only the host-encode table and where its bits go
 *                                     (run from the repository root: bench/fba_breakdown.py)
 *
 * Compare with Lavagetto & Pockaj (70 bits/frame at 25 fps for a full face) and the ~2 kbit/s
 * usually quoted for MPEG-4 face streams.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <math.h>

#include "fapenc.h"
#include "fapfile.h"
#include "pepfap.h"

#define MAX_STREAM (4u << 20)

static uint8_t stream[MAX_STREAM];
static uint8_t dec_buf[8192];
static uint16_t dec_models[PEPFAP_FBADEC_MODEL_WORDS_MAX];
static pepfap_fba_dec_t dec;

typedef struct {
    size_t frames, bytes;
    unsigned long bits_total, bits_worst;
    long max_err;       /* FAP units */
    double max_steps;   /* max error / step */
    size_t ram;         /* encoder context + workspace, bytes */
    unsigned long clamped;
    unsigned intra;
} result_t;

/* False-stuffing events over every run (SPEC.md 7). */
static unsigned long ev_omitted, ev_forced, ev_nudged, ev_appended, runs;

/* The value the encoder codes: clamped to the default intra range (SPEC.md 4.1). */
static int32_t target_of(unsigned i, int32_t v, unsigned q, int32_t *step)
{
    pepfap_fap_info_t info;
    int32_t s = q ? (int32_t)q : 1, lim;
    if (pepfap_fap_info(i + 1u, &info) != PEPFAP_OK)
        return v;
    *step = (int32_t)info.qp * (int32_t)q;
    lim = ((int32_t)info.intra_range / s) * (*step ? *step : 1);
    return v < -lim ? -lim : v > lim ? lim : v;
}

/* Encodes every frame into stream[] (*pos bytes) and the end of the stream, counting bits,
 * intra frames, clamps and the false-stuffing events (SPEC.md 7) as they happen. */
static int encode_frames(pepfap_fba_enc_t *enc, const pepfap_fap_frame_t *frames, size_t count,
                         result_t *res, size_t *pos)
{
    size_t k, len;
    pepfap_err_t r;
    for (k = 0; k < count; k++) {
        if (MAX_STREAM - *pos < PEPFAP_FBA_END_BYTES_MAX)
            return -1;
        r = pepfap_fba_enc_frame(enc, &frames[k], stream + *pos, MAX_STREAM - *pos, &len);
        if (r < 0)
            return -1;
        *pos += len;
        res->bits_total += enc->last_bits;
        if (enc->last_bits > res->bits_worst)
            res->bits_worst = enc->last_bits;
        res->clamped += enc->last_clamped;
        res->intra += (enc->last_events & PEPFAP_FBA_EV_INTRA) != 0;
        ev_omitted += (enc->last_events & PEPFAP_FBA_EV_SC_OMITTED) != 0;
        ev_nudged += (enc->last_events & PEPFAP_FBA_EV_NUDGED) != 0;
        ev_forced += (enc->last_events & PEPFAP_FBA_EV_FORCED_INTRA) != 0;
    }
    runs++;
    if (pepfap_fba_enc_end(enc, stream + *pos, MAX_STREAM - *pos, &len) != PEPFAP_OK)
        return -1;
    *pos += len;
    ev_appended += enc->frames > count;
    return 0;
}

/* One decoded frame against the frame it came from: the largest error in FAP units and in
 * steps (99 steps where a FAP has no step but an error, so the table shows it). */
static void frame_error(const pepfap_fap_frame_t *in, const pepfap_fap_frame_t *f, unsigned q, result_t *res)
{
    unsigned i;
    for (i = 2; i < PEPFAP_NUM_FAPS; i++) {
        int32_t step = 0, t, e;
        if (!pepfap_fap_is_set(in, i + 1u))
            continue;
        t = target_of(i, in->value[i], q, &step);
        e = f->value[i] - t;
        if (e < 0)
            e = -e;
        if (e > res->max_err)
            res->max_err = e;
        if (step && (double)e / step > res->max_steps)
            res->max_steps = (double)e / step;
        if (!step && e)
            res->max_steps = 99.0;
    }
}

/* Decodes the pos bytes of stream[] with pepfap_fba_dec, fed in whatever pieces it takes, and
 * compares every frame: the encoder is measured on what a receiver gets back, not on its own
 * bookkeeping. -2 when the decoder fails or returns fewer frames than were coded. */
static int decode_compare(const pepfap_fap_frame_t *frames, size_t count, unsigned q, size_t pos,
                          result_t *res)
{
    pepfap_fba_dec_config_t dcfg = {dec_buf, sizeof dec_buf, 0, dec_models, PEPFAP_FBADEC_MODEL_WORDS_MAX};
    size_t k, used, out = 0;
    pepfap_fap_frame_t f;
    pepfap_err_t r;
    unsigned guard, finished = 0;
    if (pepfap_fba_dec_init(&dec, &dcfg) != PEPFAP_OK)
        return -1;
    for (k = 0, guard = 0; guard < 100000000u; guard++) {
        if (k < pos) {
            if (pepfap_fba_dec_feed(&dec, stream + k, pos - k, &used) != PEPFAP_OK)
                return -1;
            k += used;
        } else if (!finished) {
            if (pepfap_fba_dec_finish(&dec) != PEPFAP_OK)
                return -1;
            finished = 1;
        }
        r = pepfap_fba_dec_poll(&dec, &f, NULL);
        if ((r == PEPFAP_NEED_INPUT || r == PEPFAP_END) && finished)
            break;
        if (r < 0)
            return -2;
        if (r != PEPFAP_FRAME)
            continue;
        if (out < count)
            frame_error(&frames[out], &f, q, res);
        out++;
    }
    if (out < count) /* an appended empty frame (SPEC.md 7) may add one, never fewer */
        return -2;
    return 0;
}

static int run(const pepfap_fap_frame_t *frames, size_t count, unsigned profile, unsigned period,
               unsigned inter_range, unsigned q, unsigned flags, result_t *res)
{
    pepfap_fba_config_t cfg;
    pepfap_fba_enc_t enc;
    uint8_t mask[PEPFAP_MASK_BYTES] = {0};
    uint16_t *work = NULL;
    size_t words = 0, k, pos = 0;
    unsigned i;

    memset(res, 0, sizeof *res);
    pepfap_fba_config_default(&cfg);
    cfg.profile = (uint8_t)profile;
    cfg.fap_quant = (uint8_t)q;
    cfg.flags = (uint8_t)flags;
    cfg.intra_period = (uint16_t)period;
    cfg.inter_range = (uint8_t)inter_range;
    /* the INTER workspace is sized for every FAP any frame sets */
    for (k = 0; k < count; k++)
        for (i = 0; i < PEPFAP_MASK_BYTES; i++)
            mask[i] = (uint8_t)(mask[i] | frames[k].mask[i]);
    if (profile == PEPFAP_FBA_INTER) {
        words = pepfap_fba_enc_work_words(&cfg, mask);
        work = malloc(words * sizeof *work);
        if (!work)
            return -1;
    }
    res->ram = sizeof enc + words * sizeof *work;
    if (pepfap_fba_enc_init(&enc, &cfg, work, words) != PEPFAP_OK)
        return -1;
    if (encode_frames(&enc, frames, count, res, &pos) != 0)
        return -1;
    free(work);
    res->frames = count;
    res->bytes = pos;
    return decode_compare(frames, count, q, pos, res);
}

/* A PEP-driven sequence: 250 frames (10 s) cycling through the paper's expressions with
 * 1-second cross-fades, through pep_to_fap (the 40 FAPs of Table 2). */
static size_t pep_sequence(pepfap_fap_frame_t *frames, size_t max)
{
    size_t k;
    for (k = 0; k < max; k++) {
        pepfap_pep_frame_t p;
        unsigned seg = (unsigned)(k / 25u), a = seg % 7u + 1u, b = (seg + 1u) % 7u + 1u;
        pepfap_q14_t w = (pepfap_q14_t)((k % 25u) * 16384u / 25u);
        if (pepfap_expression_blend((pepfap_expression_id_t)a, (pepfap_expression_id_t)b, w, PEPFAP_Q14_ONE, &p) < 0 ||
            pep_to_fap(&p, PEPFAP_DEFAULT_OPTIONS, &frames[k]) < 0)
            return k;
    }
    return max;
}

static void row(const char *name, const pepfap_fap_frame_t *frames, size_t count, int *bad)
{
    static const unsigned quants[4] = {1, 2, 4, 8};
    /* intra-only; inter with an intra frame every 25 frames (1 s, the default); inter with intra
     * frames only where needed (first frame, mask change, escape) */
    static const unsigned profiles[4] = {PEPFAP_FBA_INTRA_ONLY, PEPFAP_FBA_INTER, PEPFAP_FBA_INTER,
                                         PEPFAP_FBA_INTER};
    static const unsigned periods[4] = {0, 25, 0, 0};
    static const unsigned ranges[4] = {1, 1, 1, 3};
    static const char *const names[4] = {"intra", "inter/25", "inter/0", "inter/0 r3"};
    unsigned p, qi;
    for (p = 0; p < 4; p++)
        for (qi = 0; qi < 4; qi++) {
            result_t sc, plain;
            int r1 = run(frames, count, profiles[p], periods[p], ranges[p], quants[qi],
                         PEPFAP_FBA_START_CODES, &sc);
            int r2 = run(frames, count, profiles[p], periods[p], ranges[p], quants[qi], 0, &plain);
            if (r1 != 0 || r2 != 0 || sc.max_steps > 0.5 || plain.max_steps > 0.5) {
                printf("| %s | %s | %u | FAILED (%d %d) | | | | | | | |\n", name, names[p], quants[qi], r1, r2);
                *bad = 1;
                continue;
            }
            printf("| %s | %s | %u | %lu | %u | %.0f | %lu | %.0f | %.2f | %.2f | %ld (%.2f) | %lu |\n",
                   name, names[p], quants[qi], (unsigned long)sc.frames, sc.intra,
                   (double)sc.bits_total / (double)sc.frames, sc.bits_worst,
                   (double)plain.bits_total / (double)plain.frames,
                   (double)sc.bits_total / (double)sc.frames * 25.0 / 1000.0,
                   (double)plain.bits_total / (double)plain.frames * 25.0 / 1000.0, sc.max_err,
                   sc.max_steps, (unsigned long)sc.ram);
            fflush(stdout);
        }
}

/* ---- host encode (pepfap encode: fitted ranges per intra period, issue 10) ------------------ */
static uint8_t host_stream[MAX_STREAM];
static size_t host_len;
static pepfap_fap_frame_t host_dec[8192];
static size_t host_ndec;

static int host_write(void *ctx, const uint8_t *data, size_t len)
{
    (void)ctx;
    if (host_len + len > sizeof host_stream)
        return -1;
    memcpy(host_stream + host_len, data, len);
    host_len += len;
    return 0;
}

static int host_decode(void)
{
    pepfap_fba_dec_config_t dcfg = {dec_buf, sizeof dec_buf, 0, dec_models, PEPFAP_FBADEC_MODEL_WORDS_MAX};
    pepfap_fap_frame_t f;
    size_t k = 0, used;
    unsigned guard, finished = 0;
    pepfap_err_t r;
    host_ndec = 0;
    if (pepfap_fba_dec_init(&dec, &dcfg) != PEPFAP_OK)
        return -1;
    for (guard = 0; guard < 100000000u; guard++) {
        if (k < host_len) {
            if (pepfap_fba_dec_feed(&dec, host_stream + k, host_len - k, &used) != PEPFAP_OK)
                return -1;
            k += used;
        } else if (!finished) {
            if (pepfap_fba_dec_finish(&dec) != PEPFAP_OK)
                return -1;
            finished = 1;
        }
        r = pepfap_fba_dec_poll(&dec, &f, NULL);
        if (finished && (r == PEPFAP_NEED_INPUT || r == PEPFAP_END))
            break;
        if (r < 0)
            return -1;
        if (r == PEPFAP_FRAME && host_ndec < sizeof host_dec / sizeof host_dec[0])
            host_dec[host_ndec++] = f;
    }
    return 0;
}

/* MPEG-4 left/right interpolation on decoded frames (as tests/test_fapenc.c): where exactly one
 * side of a pair is masked, the other shows its value; persist: the copy stays in the state. The
 * pairs are the library's (pepfap_fap_lr_pair(), checked against the FAP names in test_fap_lr). */
static void lr_show(pepfap_fap_frame_t *fr, size_t n, int persist)
{
    size_t k;
    unsigned p;
    for (k = 0; k < n; k++)
        for (p = 0; p < PEPFAP_NUM_LR_PAIRS; p++) {
            unsigned l, r;
            int hl, hr;
            (void)pepfap_fap_lr_pair(p, &l, &r);
            hl = pepfap_fap_is_set(&fr[k], l) != 0;
            hr = pepfap_fap_is_set(&fr[k], r) != 0;
            if (hl && !hr)
                fr[k].value[r - 1] = fr[k].value[l - 1];
            else if (hr && !hl)
                fr[k].value[l - 1] = fr[k].value[r - 1];
            else if (!hl && !hr && persist && k > 0) {
                fr[k].value[l - 1] = fr[k - 1].value[l - 1];
                fr[k].value[r - 1] = fr[k - 1].value[r - 1];
            }
        }
}

static pepfap_fap_frame_t host_shown[8192];

static int32_t qp_of(unsigned n)
{
    pepfap_fap_info_t info;
    return pepfap_fap_info(n, &info) == PEPFAP_OK ? (int32_t)info.qp : 1;
}

/* quant() of spec 8.3 (round half up on the magnitude, exactly half a step to 0) */
static int32_t level_of(int32_t x, int32_t step)
{
    int32_t m = x < 0 ? -x : x, l;
    if (step == 0)
        return x;
    l = m <= step / 2 ? 0 : (m + step / 2) / step;
    return x < 0 ? -l : l;
}

/* Zero-order entropy bound (bits per frame): for every FAP 3..68, the empirical entropy of its
 * quantised level differences between successive frames (the first against 0), over the file,
 * times their number; summed over the FAPs, divided by the frames. Values with the file's
 * meaning (unflagged = 0). What a coder with ideal fixed per-FAP probabilities would need for the
 * values alone: no headers, masks, ranges or model learning. */
static double entropy_bound(const pepfap_fap_frame_t *frames, size_t count, unsigned q)
{
    static int32_t d[8192];
    double total = 0.0;
    unsigned n;
    size_t k, j;
    if (count > sizeof d / sizeof d[0])
        count = sizeof d / sizeof d[0];
    for (n = 3; n <= 68; n++) {
        int32_t step = qp_of(n) * (int32_t)q, prev = 0;
        for (k = 0; k < count; k++) {
            int32_t l = level_of(frames[k].value[n - 1], step);
            d[k] = l - prev;
            prev = l;
        }
        for (k = 0; k < count; k++) { /* count each distinct difference once (its first place) */
            size_t c = 0, seen = 0;
            for (j = 0; j < count && !seen; j++)
                if (d[j] == d[k])
                    seen = j < k;
            if (seen)
                continue;
            for (j = k; j < count; j++)
                c += d[j] == d[k];
            total -= (double)c * log2((double)c / (double)count);
        }
    }
    return total / (double)count;
}

/* The floor the standard's adaptive models leave (bits per frame): the inter symbols alone,
 * exactly as the spec's model codes them (uniform start over the fitted range, +1 per symbol; the
 * halving at 16383 never happens here), with ideal arithmetic coding, per 25-frame period with the
 * smallest range codes that hold the period's closed-loop differences. No intra frame, header,
 * table or flush: what is left once those are free. */
static double model_floor(const pepfap_fap_frame_t *frames, size_t count, unsigned q, size_t period)
{
    static int32_t d[64];
    static uint32_t freq[3721];
    double total = 0.0;
    unsigned n;
    size_t a, b, k;
    int32_t unit_range = (int32_t)(60u / (q ? q : 1u));
    for (n = 3; n <= 68; n++) {
        int32_t step = qp_of(n) * (int32_t)q, unit = step ? step : 1;
        unsigned pr, is_right = 0;
        for (pr = 0; pr < PEPFAP_NUM_LR_PAIRS; pr++) {
            unsigned l, r;
            (void)pepfap_fap_lr_pair(pr, &l, &r);
            is_right |= r == n;
        }
        for (a = 0; a < count; a = b) {
            int32_t rec, hi = 0, lo = 0, vmax, vmin, m;
            uint32_t total_f;
            int same = is_right != 0u;
            b = a + period < count ? a + period : count;
            for (k = a; k < b && same; k++) /* the left side codes it (MPEG-4 pair copy) */
                same = frames[k].value[n - 1] == frames[k].value[n - 2];
            if (same)
                continue;
            rec = level_of(frames[a].value[n - 1], step) * unit;
            for (k = a + 1; k < b; k++) {
                int32_t l = level_of(frames[k].value[n - 1] - rec, step);
                d[k - a - 1] = l;
                rec += l * unit;
                hi = l > hi ? l : hi;
                lo = l < lo ? l : lo;
            }
            if (hi == 0 && lo == 0)
                continue;
            vmax = (hi + unit_range - 1) / unit_range;
            vmin = (-lo + unit_range - 1) / unit_range;
            m = (vmax + vmin) * unit_range + 1;
            if (m > 3721)
                m = 3721;
            for (k = 0; k < (size_t)m; k++)
                freq[k] = 1;
            total_f = (uint32_t)m;
            for (k = 0; k + a + 1 < b; k++) {
                uint32_t s = (uint32_t)(d[k] + vmin * unit_range);
                if (s >= (uint32_t)m)
                    s = (uint32_t)m - 1;
                total += log2((double)total_f / (double)freq[s]);
                freq[s]++;
                total_f++;
            }
        }
    }
    return total / (double)count;
}

typedef struct {
    double bits, bound, floor;
    unsigned long intra, beyond, wrong;
} host_result_t;

/* Where the bits go (issue 10): the stream just written, decoded by the spec model
 * (bench/fba_breakdown.py --md, from tests/golden/fba_ref.py: independent of the encoder), one
 * Markdown row per stream, collected here and printed after the table. Skipped (a note instead)
 * when python3 or the script is not there. */
static char breakdown_rows[32768];
static size_t breakdown_len;
static int breakdown_failed;

static void breakdown_row(const char *name, const char *setting, size_t frames)
{
    char path[] = "/tmp/pepfap_bench_XXXXXX", cmd[512], line[512];
    FILE *p;
    int fd = mkstemp(path);
    size_t n;
    if (fd < 0) {
        breakdown_failed = 1;
        return;
    }
    p = fdopen(fd, "wb");
    if (!p || fwrite(host_stream, 1, host_len, p) != host_len || fclose(p) != 0) {
        breakdown_failed = 1;
        remove(path);
        return;
    }
    snprintf(cmd, sizeof cmd, "python3 bench/fba_breakdown.py --md '%s' '%s' %s %lu 2>/dev/null", name, setting,
             path, (unsigned long)frames);
    p = popen(cmd, "r");
    while (p && fgets(line, sizeof line, p)) {
        n = strlen(line);
        if (line[0] == '|' && breakdown_len + n < sizeof breakdown_rows) {
            memcpy(breakdown_rows + breakdown_len, line, n);
            breakdown_len += n;
        }
    }
    if (!p || pclose(p) != 0)
        breakdown_failed = 1;
    remove(path);
}

/* pepfap encode's path on one file: bits per frame, entropy bound, and the decoded check: every
 * value the syntax can code (|level| <= 1860 / s) within half a step of the file's meaning
 * (`wrong` counts the others: must be 0), and the values beyond the syntax (`beyond`). */
static int host_lr_state; /* fapenc_opts_t.lr_state of the next host_run() */

static int host_run(const fapfile_t *file, unsigned q, unsigned period, unsigned flags, int fitted,
                    host_result_t *res, const char *name, const char *setting)
{
    fapenc_opts_t o;
    fapenc_stats_t st;
    char err[128];
    size_t k;
    unsigned n;
    int persist;
    memset(res, 0, sizeof *res);
    fapenc_opts_default(&o);
    o.cfg.fap_quant = (uint8_t)q;
    o.cfg.intra_period = (uint16_t)period;
    o.cfg.flags = (uint8_t)flags;
    o.cfg.frame_rate = 25;
    o.fitted = fitted;
    o.lr_state = host_lr_state;
    host_len = 0;
    if (fapenc_encode(file->frames, file->count, &o, host_write, NULL, &st, err, sizeof err) != 0)
        return -1;
    if (host_decode() != 0 || host_ndec < file->count)
        return -2;
    if (name)
        breakdown_row(name, setting, file->count);
    res->bits = (double)st.bits / (double)file->count;
    res->intra = st.intra;
    res->bound = entropy_bound(file->frames, file->count, q);
    res->floor = model_floor(file->frames, file->count, q, 25);
    for (persist = 0; persist < 2; persist++) {
    memcpy(host_shown, host_dec, host_ndec * sizeof host_shown[0]);
    lr_show(host_shown, host_ndec, persist);
    res->beyond = 0;
    for (k = 0; k < file->count; k++)
        for (n = 3; n <= 68; n++) {
            int32_t step = qp_of(n) * (int32_t)q, unit = step ? step : 1;
            int64_t v = file->frames[k].value[n - 1], e = (int64_t)host_shown[k].value[n - 1] - v;
            int64_t lim = (int64_t)(1860 / (q ? q : 1)) * unit;
            if (v > lim || v < -lim) {
                res->beyond++;
                continue;
            }
            if (2 * (e < 0 ? -e : e) > step)
                res->wrong++;
        }
    }
    return 0;
}

/* Over every host encode of host_table(): the clamp counts, and the q1 sums for the mean row. */
typedef struct {
    unsigned long wrong, beyond, runs;
    double sum_bits, sum_bound, sum_builtin, sum_floor, sum_lr_state;
    unsigned nfiles;
} host_tally_t;

static void tally_run(host_tally_t *t, const host_result_t *r)
{
    t->wrong += r->wrong;
    t->beyond += r->beyond;
    t->runs++;
}

/* What the host table measures and how, then its header. */
static void host_intro(void)
{
    printf("\n### Host encode (`pepfap encode`): fitted ranges per intra period (issue 10)\n\n");
    printf("`pepfap encode FILE --quant Q --intra-period 25 [start codes]` (tools/pepfap/fapenc.c): per "
           "intra period the mask codes the FAPs whose shown value changes (a FAP unflagged in a frame is 0 "
           "there, as Xface plays it), a left/right pair whose sides are equal in the whole period by "
           "its left side (MPEG-4 decoders copy it to the right), range tables fitted to the period's data (the intra tables to the intra frame's values alone: "
           "inter values are not bound by them, PEPFAP_FBA_FREE_INTER) or left out where the decoder holds "
           "wider ones (its defaults, or tables sent earlier: windows of periods, chosen over the whole file), "
           "the frame rate in the first intra frame only (without start codes), intra frames at most 25 "
           "frames apart where they cost least (dynamic programming under four cost models and an exact-path "
           "dynamic programming, each placement measured over the whole file, then a local search); a FAP "
           "within half a step of what the decoder holds is not coded; a value exactly half-way between two "
           "steps is coded as the multiple chosen per FAP over the whole file (SPEC.md 4.3: the face stays put "
           "where it can); all measured by trial encodes. *built-in*: the same frames through the firmware's ranges "
           "(`--builtin-ranges`: decoder default intra ranges, inter code 1, a mask change forces an "
           "intra frame). Bits count start codes and stuffing. *Bound*: zero-order entropy of the "
           "quantised level differences (per FAP, over the file), bits per frame: values alone, no "
           "headers, masks, ranges or model learning (per FAP: the pair copy is not counted). Decoded with pepfap_fba_dec, "
           "left/right copy applied (both as output post-processing and kept in the decoder's state), and checked: every "
           "value the syntax can code within half a step of the file's meaning.\n\n");
    printf("*Model floor*: the inter symbols alone as the standard's adaptive models code them (uniform "
           "start over the smallest range codes that hold a 25-frame period's closed-loop differences, "
           "+1 per symbol, ideal arithmetic coding; a right side equal to its left side in the period "
           "left out), bits per frame: what remains when intra frames, "
           "headers, tables and flushes cost nothing. The syntax's range unit (60 / fap_quant levels) "
           "and the model reset at every intra frame put it well above the entropy bound at fap_quant 1.\n\n");
    printf("Plane start codes are shown both ways: *before intra frames* (`--intra-start-codes`: where a "
           "receiver can resynchronise, as spec 5.2 recommends; the issue's figure \"with plane start codes\", "
           "target 110) and *before every frame* (`pepfap encode`'s default, needed for `--integrity`).\n\n");
    printf("| file | fap_quant | start codes | frames | intra | bits/frame | target | built-in | entropy bound | "
           "model floor |\n");
    printf("|---|---|---|---|---|---|---|---|---|---|\n");
}

/* The rows of one file: q1 without start codes (every file, the mean row); the file at
 * q4 with the three start-code settings; then q0 and q8 with start codes, which only add to the
 * clamp count. */
static void host_file(const fapfile_t *file, const char *base, int interp, host_tally_t *t, int *bad)
{
    static const struct {
        const char *name, *target;
        unsigned flags;
    } scs[3] = {{"none", "<= 90", 0},
                {"before intra frames", "<= 110", PEPFAP_FBA_START_CODES | PEPFAP_FBA_SC_INTRA},
                {"before every frame (default)", "", PEPFAP_FBA_START_CODES}};
    host_result_t r, b;
    unsigned si;
    /* q1, no start codes: every file (the mean row) */
    if (host_run(file, 1, 25, 0, 1, &r, base, "1, none") != 0 ||
        host_run(file, 1, 25, 0, 0, &b, NULL, NULL) != 0) {
        printf("| %s | 1 | none | FAILED | | | | | | |\n", base);
        *bad = 1;
    } else {
        printf("| %s | 1 | none | %lu | %lu | %.1f | | %.1f | %.1f | %.1f |\n", base, (unsigned long)file->count,
               r.intra, r.bits, b.bits, r.bound, r.floor);
        t->sum_floor += r.floor;
        t->sum_bits += r.bits;
        t->sum_builtin += b.bits;
        host_lr_state = 1; /* the same for decoders that keep the left/right copy in their state */
        if (host_run(file, 1, 25, 0, 1, &b, NULL, NULL) != 0)
            *bad = 1;
        host_lr_state = 0;
        t->sum_lr_state += b.bits;
        t->sum_bound += r.bound;
        t->nfiles++;
        tally_run(t, &r);
    }
    if (interp) /* the file at q4, the three start-code settings */
        for (si = 0; si < 3; si++) {
            char setting[64];
            snprintf(setting, sizeof setting, "4, %s", scs[si].name);
            if (host_run(file, 4, 25, scs[si].flags, 1, &r, base, setting) != 0 ||
                host_run(file, 4, 25, scs[si].flags, 0, &b, NULL, NULL) != 0) {
                printf("| %s | 4 | %s | FAILED | | | | | | |\n", base, scs[si].name);
                *bad = 1;
                continue;
            }
            printf("| %s | 4 | %s | %lu | %lu | %.1f | %s | %.1f | %.1f | %.1f |\n", base, scs[si].name,
                   (unsigned long)file->count, r.intra, r.bits, scs[si].target, b.bits, r.bound, r.floor);
            tally_run(t, &r);
        }
    /* more settings for the clamp count: q 0 (lossless), q 8 with start codes */
    if (host_run(file, 0, 25, 0, 1, &r, NULL, NULL) == 0)
        tally_run(t, &r);
    else
        *bad = 1;
    if (host_run(file, 8, 25, PEPFAP_FBA_START_CODES, 1, &r, NULL, NULL) == 0)
        tally_run(t, &r);
    else
        *bad = 1;
}

/* Where the bits go: the spec model's breakdown of every stream the host table encoded. */
static void host_breakdown(void)
{
    printf("\n#### Where the bits go\n\n");
    if (breakdown_failed || !breakdown_len) {
        printf("(not measured: bench/fba_breakdown.py needs python3 and the repository root as the working "
               "directory)\n");
        return;
    }
    printf("Each stream above decoded by the spec model (`bench/fba_breakdown.py`, on tests/golden/fba_ref.py: "
           "independent of the encoder) and every bit charged to what it codes, in bits per frame of the "
           "file. *Values*: the ideal cost of the symbols (intra: log2 n, uniform; inter: -log2 p under the "
           "standard's adaptive model); *segment overhead*: the arithmetic coder's real bits minus that "
           "(flush, rounding, stuffing); *intra header*: the fixed fields (frame rate in the first intra "
           "frame only, without start codes), *masks*: marker, type and group bits; *tables*: flags, "
           "markers, codes; *ends*: the object start code and the end code with its stuffing. "
           "With plane start codes before every frame the cost is the start-code setting's base (its "
           "values, headers, tables) + 32 bits + 1..8 stuffing bits per frame: no coder choice moves "
           "these 33..40 bits.\n\n");
    printf("| file | q, start codes | intra | start codes + stuffing | intra header | masks | tables | "
           "intra values | inter header | inter values | segment overhead | def bits | ends | total |\n");
    printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    fwrite(breakdown_rows, 1, breakdown_len, stdout);
}

static void host_table(int argc, char **argv, int *bad)
{
    fapfile_read_opts_t ro;
    host_tally_t t;
    int i;
    memset(&t, 0, sizeof t);
    host_intro();
    fapfile_read_opts_default(&ro);
    ro.diag = NULL;
    ro.clamp = 0;
    for (i = 1; i < argc; i++) {
        fapfile_t file;
        const char *base = strrchr(argv[i], '/');
        int interp = strstr(argv[i], "interpolation_emot") != NULL;
        if (fapfile_load(argv[i], &ro, &file) != 0)
            continue;
        base = base ? base + 1 : argv[i];
        host_file(&file, base, interp, &t, bad);
        fapfile_free(&file);
    }
    if (t.nfiles)
        printf("| **mean of the %u files** | 1 | none | | | **%.1f** | <= 150 | %.1f | %.1f | %.1f |\n", t.nfiles,
               t.sum_bits / t.nfiles, t.sum_builtin / t.nfiles, t.sum_bound / t.nfiles, t.sum_floor / t.nfiles);
    if (t.nfiles)
        printf("\nThe same mean with `--lr-state` (a side left to the left/right copy is not coded again "
               "while it stays: for decoders that keep the copy in their state, as pepfap's does; by default "
               "it is also right for decoders that copy on output only, SPEC.md 4.3): **%.1f** bits/frame.\n",
               t.sum_lr_state / t.nfiles);
    printf("\nValues clamped that the syntax can code (decoded more than half a step from the file's "
           "value, |level| <= 1860 / s), over %lu host encodes of these files (q 0, 1, 4, 8; start codes "
           "none / before intra frames / before every frame): **%lu**. Values beyond the syntax (clamped to the widest "
           "range, counted by `pepfap encode` on stderr): %lu (the eyeball rotations of "
           "interpolation_emot.fap, 600000 AU against 1860 x QP = 238080).\n",
           t.runs, t.wrong, t.beyond);
    if (t.wrong)
        *bad = 1;
    host_breakdown();
}

int main(int argc, char **argv)
{
    static pepfap_fap_frame_t pep[250];
    fapfile_read_opts_t ro;
    int i, bad = 0;
    size_t n;
    pepfap_fba_config_t cfg;

    if (argc > 1 && strcmp(argv[1], "--host-only") == 0) { /* only the host-encode table */
        host_table(argc - 1, argv + 1, &bad);
        return bad;
    }
    printf("### FBA encoder: bits per frame on real data\n\n");
    printf("Encoder: pepfap_fba_enc (SPEC.md); intra = INTRA_ONLY profile; inter/25 = INTER profile "
           "with an intra frame every 25 frames (the default), inter/0 = INTER with intra frames only "
           "where needed (first frame, mask change, a jump beyond the inter range); both with the "
           "built-in inter range code 1 (+-60/q levels per frame); inter/0 r3 = the same with "
           "inter range code 3 (--inter-range 3: three times the model RAM, fewer escapes). *sc* = plane start "
           "code before every frame (the default), *plain* = frames back to back as the reference "
           "encoder writes them. Bits of a frame count its start code and stuffing. kbit/s at 25 fps. "
           "Error: largest |decoded - coded value| over every masked FAP (FAP units; in steps, must be "
           "<= 0.5), decoded with pepfap_fba_dec. RAM: encoder context + INTER workspace for the "
           "file's FAPs (host sizes; sizeof(pepfap_fba_enc_t) = %u here, 36 on AVR: make size-fba).\n\n",
           (unsigned)sizeof(pepfap_fba_enc_t));
    printf("| sequence | profile | fap_quant | frames | intra | bits/frame sc | worst sc | bits/frame plain "
           "| kbit/s sc | kbit/s plain | max error (steps) | RAM bytes |\n");
    printf("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    n = pep_sequence(pep, 250);
    row("PEP blend sequence (40 FAPs, 250 frames)", pep, n, &bad);
    fapfile_read_opts_default(&ro);
    for (i = 1; i < argc; i++) {
        fapfile_t file;
        const char *base = strrchr(argv[i], '/');
        char name[128];
        const char *dir;
        ro.diag = NULL;
        ro.name = argv[i];
        if (fapfile_load(argv[i], &ro, &file) != 0) {
            printf("| %s | cannot read | | | | | | | | | | |\n", argv[i]);
            bad = 1;
            continue;
        }
        /* "folder/file" */
        dir = base;
        if (base) {
            for (dir = base - 1; dir > argv[i] && *dir != '/'; dir--)
                ;
            if (*dir == '/')
                dir++;
        }
        snprintf(name, sizeof name, "%s", dir ? dir : argv[i]);
        row(name, file.frames, file.count, &bad);
        fapfile_free(&file);
    }
    pepfap_fba_config_default(&cfg);
    printf("\nFalse stuffing (SPEC.md 7) over these %lu encodes: %lu plane start codes left out, %lu "
           "empty intra frames appended at the end, %lu values nudged; intra frames forced "
           "(escape or stuffing): %lu.\n", runs, ev_omitted, ev_appended, ev_nudged, ev_forced);
    printf("\nContexts: sizeof(pepfap_fba_enc_t) = %u, sizeof(pepfap_fba_config_t) = %u, "
           "sizeof(pepfap_fba_ranges_t) = %u (host); INTER workspace for the 40 PEP FAPs: "
           "%u words at fap_quant 1 (see `make size-fba` for AVR / Cortex-M sizes).\n",
           (unsigned)sizeof(pepfap_fba_enc_t), (unsigned)sizeof(pepfap_fba_config_t),
           (unsigned)sizeof(pepfap_fba_ranges_t), (unsigned)pepfap_fba_enc_work_words(&cfg, pep[0].mask));
    host_table(argc, argv, &bad);
    return bad;
}
