/* SPDX-License-Identifier: Zlib */
/*
 * "Another MPEG-4 encoder" for the foreign-stream tests (issue 10): a FAP encoder written from
 * ../shared/spec/mpeg4-fap-coding.md alone on top of tests/fba_testenc.h (the independent bit
 * writer), NOT from src/fba_enc.c. It makes the choices pepfap's encoder does not make but the
 * syntax allows, as a data-driven encoder would:
 *   - range tables sent in every intra frame, fitted to the data: either to every reconstruction
 *     of the intra period (FE_FIT_PERIOD) or only to the intra frame's own values
 *     (FE_FIT_IFRAME: inter reconstructions then leave the intra range, legally);
 *   - negative values of unidirectional FAPs (a min table is just a table);
 *   - one mask per intra period (the union of the period's flags; an unflagged FAP is sent as 0,
 *     the Xface meaning of a .fap file), inter ranges fitted to the largest difference.
 * and says what the reference decoder outputs for it: recon = prev + dequant(q) (spec 8.4), no
 * clamp, FAPs outside the mask hold their previous value (spec 5.7).
 * Test-only (heap, asserts).
 */
#ifndef FBA_FOREIGN_H
#define FBA_FOREIGN_H

#include "fba_testenc.h"
#include "pepfap.h"

enum { FE_FIT_PERIOD = 0, FE_FIT_IFRAME = 1 };

typedef struct {
    unsigned q;          /* fap_quant 0..31 */
    unsigned period;     /* an intra frame every `period` frames (0: only the first) */
    int fit;             /* FE_FIT_* */
    int start_codes;     /* plane start code before every frame */
} fe_opts_t;

/* spec 8.3 */
static int32_t fe_quant(int32_t x, int32_t step)
{
    int32_t h, a, lv;
    if (step == 0)
        return x;
    h = step / 2;
    a = x < 0 ? -x : x;
    lv = a <= h ? 0 : (a + h) / step;
    return x < 0 ? -lv : lv;
}

static int fe_is_set(const pepfap_fap_frame_t *f, unsigned n)
{
    return (f->mask[(n - 1u) >> 3] >> ((n - 1u) & 7u)) & 1u;
}

/* The smallest range code v (spec 5.5: v * 60 / s levels) that holds `levels`; 31 at most. */
static uint8_t fe_code(int32_t levels, unsigned s)
{
    unsigned v = 0;
    while (v < 31u && (int32_t)(v * 60u / s) < levels)
        v++;
    return (uint8_t)v;
}

/* Encodes frames[0..n-1] (low-level FAPs; FAP 1/2 ignored) into w, a complete stream (object
 * start code ... end code). expect[k]: what the reference decoder outputs for frame k (values of
 * every FAP, mask = the FAPs coded in frame k). Returns the number of intra frames. */
static unsigned fe_encode_x(const pepfap_fap_frame_t *frames, size_t n, const fe_opts_t *o, tw_t *w,
                            pepfap_fap_frame_t *expect, pepfap_fap_frame_t *given);

/* Frames of the last fe_encode() whose end the reference decoder misreads (spec 14.6 / 14.10:
 * the segment ends in z >= 9 coded zeros and the next 22 - z bits are zeros: the decoder's
 * 14-bit look-ahead takes the following bit for stuffing). A straightforward encoder, the
 * reference encoder included, writes such streams now and then; no decoder that follows [DEC]
 * reads them, so the tests leave them out (and count them). */
static unsigned fe_hazards;

static int fe_bit(const tw_t *w, uint32_t pos)
{
    return pos < w->nbits ? (w->buf[pos >> 3] >> (7u - (pos & 7u))) & 1 : 0;
}

static unsigned fe_encode(const pepfap_fap_frame_t *frames, size_t n, const fe_opts_t *o, tw_t *w,
                          pepfap_fap_frame_t *expect)
{
    return fe_encode_x(frames, n, o, w, expect, NULL);
}

/* fe_encode() into a fresh w (tw_init, freed by the caller), moving on to the next fap_quant while the
 * stream has a frame end the reference decoder cannot read either (fe_hazards, spec 14.6); *skips counts
 * the moves, more than 8 fail the test. Returns the options actually used. */
static inline fe_opts_t fe_encode_readable(const pepfap_fap_frame_t *frames, size_t n, const fe_opts_t *o, tw_t *w,
                                           pepfap_fap_frame_t *expect, const char *what, unsigned *skips)
{
    fe_opts_t oq = *o;
    unsigned tries;
    tw_init(w, (uint32_t)(n * 600 + 64));
    for (tries = 0;; tries++) {
        (void)fe_encode(frames, n, &oq, w, expect);
        if (!fe_hazards)
            return oq;
        if (tries == 8)
            fail_msg("%s: q %u..%u: every stream has false-stuffing frame ends", what, o->q, oq.q);
        ++*skips;
        oq.q = (oq.q + 1) % 32;
        tw_free(w);
        tw_init(w, (uint32_t)(n * 600 + 64));
    }
}

/* As fe_encode(); given (may be NULL): per frame, the value each coded FAP was encoded from (the
 * frame's value, 0 where the frame does not flag it, limited to what the syntax can code). */
static unsigned fe_encode_x(const pepfap_fap_frame_t *frames, size_t n, const fe_opts_t *o, tw_t *w,
                            pepfap_fap_frame_t *expect, pepfap_fap_frame_t *given)
{
    tst_t st;
    tfr_t fr;
    size_t a, b, k;
    unsigned i, s = o->q ? o->q : 1u, intra_frames = 0;
    int32_t held[68] = {0};
    int32_t (*lv)[68] = (int32_t(*)[68])calloc(n ? n : 1, sizeof *lv);
    int32_t (*rec)[68] = (int32_t(*)[68])calloc(n ? n : 1, sizeof *rec);
    uint32_t *end_pos = (uint32_t *)calloc(n ? n : 1, sizeof *end_pos);
    unsigned *end_z = (unsigned *)calloc(n ? n : 1, sizeof *end_z);
    tst_init(&st);
    tw_putn(w, 0x1BAu, 32);
    for (a = 0; a < n; a = b) {
        uint8_t mask[9] = {0};
        int32_t imax[68] = {0}, imin[68] = {0}, pmax[68] = {0}, pmin[68] = {0};
        b = o->period ? a + o->period : n;
        if (b > n)
            b = n;
        for (k = a; k < b; k++) /* the period's mask: the union of its flags */
            for (i = 2; i < 68; i++)
                if (fe_is_set(&frames[k], i + 1))
                    mask[i >> 3] |= (uint8_t)(1u << (i & 7u));
        for (i = 2; i < 68; i++) {
            int32_t step = (int32_t)te_spec_qp[i + 1] * (int32_t)o->q, u = step ? step : 1;
            int32_t lim = (int32_t)(1860u / s), r = 0;
            if (!((mask[i >> 3] >> (i & 7u)) & 1u))
                continue;
            for (k = a; k < b; k++) {
                int32_t x = fe_is_set(&frames[k], i + 1) ? frames[k].value[i] : 0, l;
                /* what the syntax cannot code, no encoder can send */
                if (x > lim * u)
                    x = lim * u;
                if (x < -lim * u)
                    x = -lim * u;
                if (given)
                    given[k].value[i] = x;
                l = k == a ? fe_quant(x, step) : fe_quant(x - r, step);
                if (l > lim)
                    l = lim;
                if (l < -lim)
                    l = -lim;
                lv[k][i] = l;
                r = k == a ? l * u : r + l * u;
                rec[k][i] = r;
                if (k == a || o->fit == FE_FIT_PERIOD) {
                    if (r / u > imax[i])
                        imax[i] = r / u;
                    if (-r / u > imin[i])
                        imin[i] = -r / u;
                }
                if (k > a) {
                    if (l > pmax[i])
                        pmax[i] = l;
                    if (-l > pmin[i])
                        pmin[i] = -l;
                }
            }
        }
        for (k = a; k < b; k++) {
            int intra = k == a;
            tfr_clear(&fr);
            fr.fq = o->q;
            memcpy(fr.mask, mask, 9);
            if (intra) {
                fr.has_rate = 1;
                fr.rate = 25;
                fr.tflags[0] = fr.tflags[1] = fr.tflags[2] = fr.tflags[3] = 1;
                for (i = 2; i < 68; i++) {
                    fr.tv[0][i] = fe_code(imax[i], s);
                    fr.tv[1][i] = fe_code(imin[i], s);
                    fr.tv[2][i] = fe_code(pmax[i], s);
                    fr.tv[3][i] = fe_code(pmin[i], s);
                }
                intra_frames++;
            }
            for (i = 2; i < 68; i++)
                fr.level[i] = lv[k][i];
            if (o->start_codes)
                tw_start_code(w, 0x1BBu);
            tw_frame(w, &st, &fr, intra);
            end_pos[k] = w->nbits;
            end_z[k] = w->zrun;
            pepfap_fap_clear(&expect[k]);
            memcpy(expect[k].mask, mask, 9);
            if (given)
                memcpy(given[k].mask, expect[k].mask, 9);
            expect[k].mask[0] &= 0xFCu;
            for (i = 2; i < 68; i++) {
                if ((mask[i >> 3] >> (i & 7u)) & 1u)
                    held[i] = rec[k][i];
                expect[k].value[i] = held[i];
            }
        }
    }
    tw_start_code(w, 0x1B1u);
    fe_hazards = 0;
    for (k = 0; k < n; k++) {
        uint32_t j;
        int zeros = 1;
        if (end_z[k] < 9u)
            continue;
        for (j = 0; j < 22u - end_z[k]; j++)
            zeros &= !fe_bit(w, end_pos[k] + j);
        fe_hazards += (unsigned)zeros;
    }
    tst_free(&st);
    free(end_pos);
    free(end_z);
    free(lv);
    free(rec);
    return intra_frames;
}

/* ---- pepfap's decoder over a whole buffer ---- */
typedef struct {
    pepfap_fap_frame_t *frames;
    pepfap_fba_dec_info_t *info;
    size_t count;
    int errors[64]; /* the first poll() errors, in order */
    size_t nerrors;
    pepfap_fba_dec_stats_t stats;
} fd_result_t;

static uint16_t fd_model_mem[PEPFAP_FBADEC_MODEL_WORDS_MAX];
static uint8_t fd_buf[4096];

/* piece: feed that many bytes at a time (0: all at once). */
static void fd_decode(const uint8_t *bytes, size_t len, uint8_t flags, size_t piece, fd_result_t *res)
{
    pepfap_fba_dec_t *dec = (pepfap_fba_dec_t *)calloc(1, sizeof *dec);
    pepfap_fba_dec_config_t cfg = {fd_buf, sizeof fd_buf, flags, fd_model_mem, PEPFAP_FBADEC_MODEL_WORDS_MAX};
    size_t off = 0, cap = 0, guard = 0;
    int finished = 0, ends = 0;
    memset(res, 0, sizeof *res);
#ifdef PEPFAP_FBADEC_NO_LR
    /* values as decoded: the left/right interpolation of one-sided pairs (the reference
     * decoder's post-processing, spec 5.4) is tested on its own */
    cfg.flags = (uint8_t)(cfg.flags | PEPFAP_FBADEC_NO_LR);
#endif
    assert_int_equal(pepfap_fba_dec_init(dec, &cfg), PEPFAP_OK);
    while (guard++ < 10000000u) {
        pepfap_fap_frame_t f;
        pepfap_fba_dec_info_t fi;
        pepfap_err_t r;
        if (off < len) {
            size_t want = piece && piece < len - off ? piece : len - off, used;
            assert_int_equal(pepfap_fba_dec_feed(dec, bytes + off, want, &used), PEPFAP_OK);
            off += used;
        } else if (!finished) {
            assert_int_equal(pepfap_fba_dec_finish(dec), PEPFAP_OK);
            finished = 1;
        }
        while ((r = pepfap_fba_dec_poll(dec, &f, &fi)) != PEPFAP_NEED_INPUT) {
            if (r == PEPFAP_END) {
                if (finished && ++ends >= 2)
                    goto done;
                continue;
            }
            ends = 0;
            if (r < 0) {
                if (res->nerrors < 64)
                    res->errors[res->nerrors] = r;
                res->nerrors++;
                continue;
            }
            assert_int_equal(r, PEPFAP_FRAME);
            if (res->count == cap) {
                cap = cap ? 2 * cap : 64;
                res->frames = (pepfap_fap_frame_t *)realloc(res->frames, cap * sizeof *res->frames);
                res->info = (pepfap_fba_dec_info_t *)realloc(res->info, cap * sizeof *res->info);
                assert_non_null(res->frames);
                assert_non_null(res->info);
            }
            res->frames[res->count] = f;
            res->info[res->count++] = fi;
        }
    }
    fail_msg("decoder did not finish");
done:
    res->stats = *pepfap_fba_dec_stats(dec);
    free(dec);
}

static void fd_free(fd_result_t *res)
{
    free(res->frames);
    free(res->info);
    memset(res, 0, sizeof *res);
}

/* Every decoded frame equals the reference decoder's output: same count, masks, values of every
 * low-level FAP (coded or held); no error, nothing clamped. */
static void fd_expect_exact(const fd_result_t *res, const pepfap_fap_frame_t *expect, size_t n, const char *what)
{
    size_t k;
    unsigned i;
    if (res->count != n || res->nerrors != 0)
        fail_msg("%s: %zu frames decoded of %zu, %zu errors (first %d)", what, res->count, n, res->nerrors,
                 res->nerrors ? res->errors[0] : 0);
    for (k = 0; k < n; k++) {
        for (i = 2; i < 68; i++) {
            if (res->frames[k].value[i] != expect[k].value[i])
                fail_msg("%s: frame %zu FAP %u: decoded %d, the reference decoder gives %d", what, k, i + 1,
                         res->frames[k].value[i], expect[k].value[i]);
            if (fe_is_set(&res->frames[k], i + 1) != fe_is_set(&expect[k], i + 1))
                fail_msg("%s: frame %zu FAP %u: mask bit %d", what, k, i + 1, fe_is_set(&res->frames[k], i + 1));
        }
    }
    if (res->stats.clamped != 0)
        fail_msg("%s: %u values clamped", what, (unsigned)res->stats.clamped);
}

#endif /* FBA_FOREIGN_H */
