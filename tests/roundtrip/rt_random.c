/* SPDX-License-Identifier: Zlib */
/*
 * Round trip is a test (issue 10, item 5): random frames through pepfap's encoder
 * (src/fba_enc.c) and back through pepfap's decoder (src/fba_dec.c), over every profile,
 * fap_quant 0..31, plane start codes on and off, the integrity field on and off, built-in and
 * random ("fitted") range tables, random masks, FAP 1 / FAP 2 segments.
 *
 * What each decoded frame must be (spec 8.3 / 8.4 written out here, not taken from the library):
 *   intra frame:  value = dequant(quant(x))                         (spec 8.3, 8.4)
 *   inter frame:  value = prev + dequant(quant(x - prev))           (closed loop, spec 8.4)
 * where x is the value given to the encoder and prev the previous decoded value; the frame
 * type is the one the decoder reports (the encoder may escape to intra, SPEC.md 3.1; in the
 * INTRA_ONLY profile every frame must be intra). Every value generated lies inside the range the
 * stream codes, so nothing may be clamped: the encoder must return PEPFAP_OK, never
 * PEPFAP_CLAMPED. FAPs not coded in a frame hold their previous value. The only tolerated
 * deviation is a frame the encoder reports as nudged (SPEC.md 7): within 2.5 steps of x.
 *
 * Every `sample`-th stream is also written to DIR (sNNNN.fba + sNNNN.txt: the encoder's input and
 * our decoder's output) for tests/golden/fba_ref.py check-rt, the spec model written from the
 * spec alone, which decodes it on its own and checks the same rules and agreement with us.
 *
 *     rt_random [-n FRAMES] [-s SEED] [-d DIR] [-k SAMPLE] [-x PERCENT] [-v STREAM]
 *
 * -x: that percentage of frames holds only range ends and zeros (the frames of issue 10's "a frame
 * we write that we cannot read": raw zero fields next to coded zero runs, start-code emulation).
 * -v: print the configuration and every frame given to the encoder for stream number STREAM (a
 * reproduction for a bug report).
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fba_testenc.h" /* spec section 2 tables (QP, default ranges) */
#include "pepfap.h"

static uint32_t rng = 1;
static uint32_t rnd(void) /* xorshift32 */
{
    rng ^= rng << 13;
    rng ^= rng >> 17;
    rng ^= rng << 5;
    return rng;
}
static int32_t rnd_in(int32_t lo, int32_t hi) /* inclusive */
{
    return lo + (int32_t)(rnd() % (uint32_t)(hi - lo + 1));
}

static unsigned long failures;
#define CHECK(cond, ...)                                                                          \
    do {                                                                                          \
        if (!(cond)) {                                                                            \
            if (failures < 400) {                                                                \
                fprintf(stderr, "rt_random: stream %lu (seed %u, q %u, profile %u, flags %u, %s "  \
                                "ranges): ",                                                      \
                        stream_no, seed, cfg.fap_quant, cfg.profile, cfg.flags,                   \
                        cfg.ranges ? "sent" : "built-in");                                        \
                fprintf(stderr, __VA_ARGS__);                                                     \
                fputc('\n', stderr);                                                              \
            }                                                                                     \
            failures++;                                                                           \
        }                                                                                         \
    } while (0)

/* spec 8.3 */
static int32_t quant(int32_t x, int32_t step)
{
    int32_t h, a, lv;
    if (step == 0)
        return x;
    h = step / 2;
    a = x < 0 ? -x : x;
    lv = a <= h ? 0 : (a + h) / step;
    return x < 0 ? -lv : lv;
}
static int32_t dequant(int32_t q, int32_t step)
{
    return step ? q * step : q;
}

static int is_set(const uint8_t *mask, unsigned n)
{
    return (mask[(n - 1u) >> 3] >> ((n - 1u) & 7u)) & 1u;
}

#define MAXF 80
static pepfap_fap_frame_t in[MAXF + 1], out[MAXF + 2];
static pepfap_fba_dec_info_t info[MAXF + 2];
static uint8_t nudged[MAXF + 1];
static uint8_t bytes[(MAXF + 2) * PEPFAP_FBA_FRAME_BYTES_MAX];
static uint16_t model_mem[PEPFAP_FBADEC_MODEL_WORDS_MAX];
static uint8_t dec_buf[4096];
static uint16_t *work;
static size_t work_cap;

/* Intra range of FAP n in levels (max, min magnitude) for this stream: table code * 60 / s
 * (spec 5.5), default codes are the spec's section 2 defaults / 60. */
static void intra_levels(const pepfap_fba_config_t *cfg, unsigned n, int32_t *hi, int32_t *lo)
{
    int32_t s = cfg->fap_quant ? cfg->fap_quant : 1;
    if (cfg->ranges) {
        *hi = cfg->ranges->intra_max[n - 1] * 60 / s;
        *lo = cfg->ranges->intra_min[n - 1] * 60 / s;
    } else {
        *hi = *lo = (int32_t)te_spec_intra[n] / s;
    }
}
static int32_t inter_levels(const pepfap_fba_config_t *cfg, unsigned n)
{
    int32_t s = cfg->fap_quant ? cfg->fap_quant : 1;
    unsigned v = cfg->ranges ? cfg->ranges->inter_max[n - 1] : cfg->inter_range ? cfg->inter_range : 1u;
    return (int32_t)v * 60 / s;
}

static void random_mask(uint8_t *mask)
{
    unsigned g, n, mode;
    memset(mask, 0, PEPFAP_MASK_BYTES);
    for (g = 2; g <= 10; g++) { /* group 1 (FAP 1, 2) is set by the caller */
        mode = rnd() % 4; /* none, all, some (two densities) */
        for (n = te_group_first[g - 1] + 1; n <= te_group_first[g]; n++)
            if (mode == 1 || (mode == 2 && rnd() % 2) || (mode == 3 && rnd() % 5 == 0))
                mask[(n - 1) >> 3] |= (uint8_t)(1u << ((n - 1) & 7u));
    }
}

int main(int argc, char **argv)
{
    unsigned long total_frames = 100000, frames_done = 0, stream_no = 0, values = 0, sampled = 0;
    unsigned long intra_count = 0, inter_count = 0, nudges = 0, sampled_frames = 0;
    unsigned long by_q[32] = {0}, by_kind[2][2][2] = {{{0}}};
    unsigned seed = 1, sample = 50, extremes = 0;
    unsigned long verbose = 0;
    const char *dir = NULL;
    int a;
    for (a = 1; a + 1 < argc; a += 2) {
        if (strcmp(argv[a], "-n") == 0)
            total_frames = strtoul(argv[a + 1], NULL, 10);
        else if (strcmp(argv[a], "-s") == 0)
            seed = (unsigned)strtoul(argv[a + 1], NULL, 10);
        else if (strcmp(argv[a], "-d") == 0)
            dir = argv[a + 1];
        else if (strcmp(argv[a], "-k") == 0)
            sample = (unsigned)strtoul(argv[a + 1], NULL, 10);
        else if (strcmp(argv[a], "-v") == 0)
            verbose = strtoul(argv[a + 1], NULL, 10);
        else if (strcmp(argv[a], "-x") == 0)
            extremes = (unsigned)strtoul(argv[a + 1], NULL, 10);
    }
    rng = seed ? seed : 1;
    while (frames_done < total_frames) {
        pepfap_fba_config_t cfg;
        pepfap_fba_ranges_t ranges;
        pepfap_fba_enc_t enc;
        pepfap_fba_dec_t dec;
        pepfap_fba_dec_config_t dcfg;
        uint8_t mask[PEPFAP_MASK_BYTES];
        int32_t cur[PEPFAP_NUM_FAPS + 1];
        size_t len = 0, used, words, k, nout = 0;
        unsigned nframes = 1 + rnd() % (rnd() % 4 == 0 ? MAXF : 30), n, q;
        int has_v = 0, has_e = 0, finished = 0, ends = 0, calm, hostile;
        unsigned hostile_stream;
        int enc_failed = 0;
        pepfap_err_t r;
        stream_no++;
        pepfap_fba_config_default(&cfg);
        q = (unsigned)(stream_no % 32);
        cfg.fap_quant = (uint8_t)q;
        cfg.profile = (uint8_t)(rnd() % 3 == 0 ? PEPFAP_FBA_INTRA_ONLY : PEPFAP_FBA_INTER);
        switch (rnd() % 4) {
        case 0: cfg.flags = 0; break;
        case 1: cfg.flags = PEPFAP_FBA_START_CODES; break;
        default: cfg.flags = PEPFAP_FBA_START_CODES | (rnd() % 2 ? PEPFAP_FBA_INTEGRITY : 0u); break;
        }
        cfg.intra_period = (uint16_t)(rnd() % 3 == 0 ? 0 : rnd() % 30);
        cfg.inter_range = (uint8_t)(rnd() % 8);
        cfg.frame_rate = (uint8_t)rnd_in(1, 255);
        if (rnd() % 2) { /* a fitted table of another shape for every FAP */
            for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
                ranges.intra_max[n - 1] = (uint8_t)(rnd() % 5 == 0 ? rnd() % 32 : rnd() % 6);
                ranges.intra_min[n - 1] = (uint8_t)(rnd() % 5 == 0 ? rnd() % 32 : rnd() % 6);
                ranges.inter_max[n - 1] = (uint8_t)(rnd() % 8 == 0 ? rnd() % 12 : 1 + rnd() % 3);
                ranges.inter_min[n - 1] = (uint8_t)(rnd() % 8 == 0 ? rnd() % 12 : 1 + rnd() % 3);
            }
            ranges.intra_max[0] = ranges.intra_max[1] = ranges.intra_min[0] = ranges.intra_min[1] = 0;
            ranges.inter_max[0] = ranges.inter_max[1] = ranges.inter_min[0] = ranges.inter_min[1] = 0;
            cfg.ranges = &ranges;
        }
        by_q[q]++;
        by_kind[cfg.profile][cfg.flags & 1u][(cfg.flags >> 1) & 1u]++;
        random_mask(mask);
        for (n = 0; n <= PEPFAP_NUM_FAPS; n++)
            cur[n] = 0;
        words = pepfap_fba_enc_work_words(&cfg, NULL);
        if (words > work_cap) {
            free(work);
            work = calloc(words, sizeof *work);
            work_cap = words;
        }
        r = pepfap_fba_enc_init(&enc, &cfg, work, words);
        CHECK(r == PEPFAP_OK, "enc_init %d", r);
        if (r != PEPFAP_OK)
            continue;
        has_v = rnd() % 5 == 0;
        has_e = rnd() % 5 == 0;
        hostile_stream = extremes && rnd() % 2 ? 1u | (rnd() & 6u) : 0u;
        for (k = 0; k < nframes; k++) {
            pepfap_fap_frame_t *f = &in[k];
            size_t l;
            pepfap_fap_clear(f);
            if (rnd() % 20 == 0) {
                random_mask(mask);
                has_v = rnd() % 5 == 0;
                has_e = rnd() % 5 == 0;
            }
            memcpy(f->mask, mask, sizeof mask);
            if (hostile_stream && k == 0) /* sparse masks: raw zeros before the segment */
                for (n = 3; n <= PEPFAP_NUM_FAPS; n++)
                    if (rnd() % 8 != 0 && !(n <= 6 && (hostile_stream & 2u)))
                        mask[(n - 1) >> 3] &= (uint8_t)~(1u << ((n - 1) & 7u));
            memcpy(f->mask, mask, sizeof mask);
            calm = rnd() % 5 != 0; /* most frames stay within the inter ranges */
            hostile = hostile_stream && rnd() % 100 < extremes;
            for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
                int32_t hi, lo, st = (int32_t)te_spec_qp[n] * (int32_t)q, u = st ? st : 1;
                int32_t w = inter_levels(&cfg, n) * u, c = rnd() % 100;
                intra_levels(&cfg, n, &hi, &lo);
                if (calm)
                    c = c < 95 ? 0 : 99;
                w = calm ? w * 7 / 8 : w * 5 / 4 + 1;
                if (hostile) /* the ends of the ranges and 0: long runs of zero bits (issue 10) */
                    c = c < 20 ? 75 : c < 80 ? 70 : 72;
                if (c == 70 || c == 72)
                    cur[n] = c == 70 ? hi * u : -lo * u;
                else if (c < 60)
                    cur[n] += rnd_in(-w, w);
                else if (c < 70)
                    cur[n] = rnd_in(-lo * u, hi * u);
                else if (c < 75)
                    cur[n] = rnd() % 2 ? hi * u : -lo * u;
                else if (c < 80)
                    cur[n] = 0;
                if (cur[n] > hi * u)
                    cur[n] = hi * u;
                if (cur[n] < -lo * u)
                    cur[n] = -lo * u;
                f->value[n - 1] = is_set(mask, n) ? cur[n] : 0;
            }
            if (has_v) {
                f->mask[0] |= 1u;
                f->viseme.select1 = (uint8_t)(rnd() % 15);
                f->viseme.select2 = (uint8_t)(rnd() % 15);
                f->viseme.blend = (uint8_t)(rnd() % 64);
                f->viseme.def = (uint8_t)(rnd() % 2);
            }
            if (has_e) {
                f->mask[0] |= 2u;
                f->expression.select1 = (uint8_t)(rnd() % 7);
                f->expression.intensity1 = (uint8_t)(rnd() % 64);
                f->expression.select2 = (uint8_t)(rnd() % 7);
                f->expression.intensity2 = (uint8_t)(rnd() % 64);
                f->expression.init_face = (uint8_t)(rnd() % 2);
                f->expression.def = (uint8_t)(rnd() % 2);
            }
            r = pepfap_fba_enc_frame(&enc, f, bytes + len, sizeof bytes - len, &l);
            CHECK(r == PEPFAP_OK, "frame %zu: enc_frame returned %d (%s)", k, r,
                  r == PEPFAP_CLAMPED ? "a codable value clamped" : pepfap_strerror(r));
            if (verbose == stream_no) { /* the reproduction of one stream */
                printf("stream %lu frame %zu: enc_frame %d, events 0x%02x, fap_quant %u profile %u flags %u "
                       "intra_period %u inter_range %u frame_rate %u ranges %s\n  given:",
                       stream_no, k, r, enc.last_events, q, cfg.profile, cfg.flags, cfg.intra_period,
                       cfg.inter_range, cfg.frame_rate, cfg.ranges ? "sent" : "built-in");
                for (n = 3; n <= PEPFAP_NUM_FAPS; n++)
                    if (is_set(f->mask, n))
                        printf(" F%u=%d", n, f->value[n - 1]);
                if (is_set(f->mask, 1))
                    printf(" viseme %u,%u,%u,%u", f->viseme.select1, f->viseme.select2, f->viseme.blend, f->viseme.def);
                if (is_set(f->mask, 2))
                    printf(" expression %u,%u,%u,%u,%u,%u", f->expression.select1, f->expression.intensity1,
                           f->expression.select2, f->expression.intensity2, f->expression.init_face,
                           f->expression.def);
                printf("\n");
                if (k == 0 && cfg.ranges) {
                    printf("  ranges (intra max/min, inter max/min codes by FAP):");
                    for (n = 3; n <= PEPFAP_NUM_FAPS; n++)
                        printf(" F%u=%u/%u/%u/%u", n, ranges.intra_max[n - 1], ranges.intra_min[n - 1],
                               ranges.inter_max[n - 1], ranges.inter_min[n - 1]);
                    printf("\n");
                }
            }
            if (r < 0) {
                enc_failed = 1;
                break;
            }
            len += l;
            nudged[k] = (enc.last_events & PEPFAP_FBA_EV_NUDGED) != 0;
            nudges += nudged[k];
        }
        if (enc_failed) {
            frames_done += nframes;
            continue; /* reported; the rest of the stream would only repeat it */
        }
        r = pepfap_fba_enc_end(&enc, bytes + len, sizeof bytes - len, &used);
        CHECK(r >= 0, "enc_end %d", r);
        len += used;

        /* decode, in random pieces */
        dcfg.buf = dec_buf;
        dcfg.buf_size = sizeof dec_buf;
        dcfg.flags = cfg.flags & PEPFAP_FBA_INTEGRITY ? PEPFAP_FBADEC_INTEGRITY : 0u;
#ifdef PEPFAP_FBADEC_NO_LR
        /* the codec itself: no left/right interpolation of one-sided pairs (post-processing of the
         * reference decoder, spec 5.4, tested on its own) */
        dcfg.flags |= PEPFAP_FBADEC_NO_LR;
#endif
        dcfg.model_mem = model_mem;
        dcfg.model_words = PEPFAP_FBADEC_MODEL_WORDS_MAX;
        r = pepfap_fba_dec_init(&dec, &dcfg);
        CHECK(r == PEPFAP_OK, "dec_init %d", r);
        {
            size_t off = 0, piece = rnd() % 3 == 0 ? 1 + rnd() % 40 : len;
            unsigned guard = 0;
            while (guard++ < 1000000u) {
                pepfap_fap_frame_t f;
                pepfap_fba_dec_info_t fi;
                if (off < len) {
                    size_t want = piece < len - off ? piece : len - off;
                    r = pepfap_fba_dec_feed(&dec, bytes + off, want, &used);
                    off += used;
                } else if (!finished) {
                    (void)pepfap_fba_dec_finish(&dec);
                    finished = 1;
                }
                while ((r = pepfap_fba_dec_poll(&dec, &f, &fi)) != PEPFAP_NEED_INPUT) {
                    if (r == PEPFAP_END) {
                        if (finished && ++ends >= 2)
                            goto decoded;
                        continue;
                    }
                    CHECK(r == PEPFAP_FRAME, "decoder error %d after %zu frames", r, nout);
                    if (r == PEPFAP_FRAME && nout < MAXF + 2) {
                        out[nout] = f;
                        info[nout++] = fi;
                    }
                    ends = 0;
                }
            }
        }
    decoded:
        /* the encoder may append one empty intra frame at the end (SPEC.md 7) */
        if (nout == nframes + 1u) {
            unsigned b, any = 0;
            for (b = 0; b < PEPFAP_MASK_BYTES; b++)
                any |= out[nframes].mask[b];
            CHECK(any == 0 && info[nframes].is_intra, "an extra frame that is not an empty intra frame");
        } else {
            CHECK(nout == nframes, "%zu frames decoded, %u encoded", nout, nframes);
        }
        for (k = 0; k < nframes && k < nout; k++) {
            const pepfap_fap_frame_t *x = &in[k], *d = &out[k];
            int intra = info[k].is_intra;
            int32_t qq = (int32_t)q, tol = nudged[k] ? 5 * (q ? qq : 1) : qq; /* 2 x the allowed error */
            intra_count += intra != 0;
            inter_count += intra == 0;
            CHECK(k > 0 || intra, "the first frame is inter");
            CHECK(cfg.profile == PEPFAP_FBA_INTER || intra, "frame %zu: inter frame in an INTRA_ONLY stream", k);
            CHECK(info[k].fap_quant == q, "frame %zu: fap_quant %u", k, info[k].fap_quant);
            for (n = 1; n <= PEPFAP_NUM_FAPS; n++) {
                int32_t st, want, v, prev;
                if (!is_set(x->mask, n)) {
                    /* not given: not coded, or (a mask of the intra period) coded; if it is
                     * not coded it holds */
                    if (n >= 3 && !is_set(d->mask, n)) {
                        prev = k ? out[k - 1].value[n - 1] : 0;
                        CHECK(d->value[n - 1] == prev, "frame %zu FAP %u uncoded: %d, held %d", k, n,
                              d->value[n - 1], prev);
                    }
                    continue;
                }
                CHECK(is_set(d->mask, n), "frame %zu: FAP %u given, not coded", k, n);
                values++;
                if (n == 1) {
                    CHECK(d->viseme.select1 == x->viseme.select1 && d->viseme.select2 == x->viseme.select2 &&
                              d->viseme.def == x->viseme.def,
                          "frame %zu: viseme selects/def", k);
                    v = d->viseme.blend - x->viseme.blend;
                    CHECK(2 * (v < 0 ? -v : v) <= tol, "frame %zu: blend %u for %u", k, d->viseme.blend,
                          x->viseme.blend);
                    continue;
                }
                if (n == 2) {
                    const pepfap_expression_t *de = &d->expression, *xe = &x->expression;
                    int32_t v1 = de->intensity1 - xe->intensity1, v2 = de->intensity2 - xe->intensity2;
                    CHECK(de->select1 == xe->select1 && de->select2 == xe->select2 &&
                              de->init_face == xe->init_face && de->def == xe->def,
                          "frame %zu: expression selects/bits", k);
                    CHECK(2 * (v1 < 0 ? -v1 : v1) <= tol && 2 * (v2 < 0 ? -v2 : v2) <= tol,
                          "frame %zu: intensities %u %u for %u %u", k, de->intensity1, de->intensity2,
                          xe->intensity1, xe->intensity2);
                    continue;
                }
                st = (int32_t)te_spec_qp[n] * qq;
                v = x->value[n - 1];
                prev = k ? out[k - 1].value[n - 1] : 0;
                want = intra ? dequant(quant(v, st), st) : prev + dequant(quant(v - prev, st), st);
                if (nudged[k]) {
                    int32_t e = d->value[n - 1] - v;
                    CHECK(2 * (e < 0 ? -e : e) <= 5 * (st ? st : 1), "frame %zu FAP %u (nudged): %d for %d",
                          k, n, d->value[n - 1], v);
                } else {
                    CHECK(d->value[n - 1] == want, "frame %zu (%s) FAP %u: decoded %d, want %d (x %d, prev %d, step %d)",
                          k, intra ? "intra" : "inter", n, d->value[n - 1], want, v, prev, st);
                }
            }
        }
        frames_done += nframes;

        if (dir && stream_no % sample == 0) { /* for the spec model */
            char path[1024];
            FILE *fo;
            snprintf(path, sizeof path, "%s/s%05lu.fba", dir, stream_no);
            fo = fopen(path, "wb");
            if (!fo || fwrite(bytes, 1, len, fo) != len || fclose(fo) != 0) {
                fprintf(stderr, "rt_random: cannot write %s\n", path);
                return 1;
            }
            snprintf(path, sizeof path, "%s/s%05lu.txt", dir, stream_no);
            fo = fopen(path, "w");
            if (!fo) {
                fprintf(stderr, "rt_random: cannot write %s\n", path);
                return 1;
            }
            fprintf(fo, "C q=%u profile=%u integrity=%u frames=%u\n", q, cfg.profile,
                    (cfg.flags & PEPFAP_FBA_INTEGRITY) ? 1u : 0u, nframes);
            for (k = 0; k < nframes; k++) {
                const pepfap_fap_frame_t *x = &in[k];
                fprintf(fo, "X %u", nudged[k]);
                if (is_set(x->mask, 1))
                    fprintf(fo, " V=%u,%u,%u,%u", x->viseme.select1, x->viseme.select2, x->viseme.blend, x->viseme.def);
                if (is_set(x->mask, 2))
                    fprintf(fo, " E=%u,%u,%u,%u,%u,%u", x->expression.select1, x->expression.intensity1,
                            x->expression.select2, x->expression.intensity2, x->expression.init_face,
                            x->expression.def);
                for (n = 3; n <= PEPFAP_NUM_FAPS; n++)
                    if (is_set(x->mask, n))
                        fprintf(fo, " %u=%d", n, x->value[n - 1]);
                fprintf(fo, "\nD");
                if (k < nout)
                    for (n = 3; n <= PEPFAP_NUM_FAPS; n++)
                        if (is_set(out[k].mask, n))
                            fprintf(fo, " %u=%d", n, out[k].value[n - 1]);
                fputc('\n', fo);
            }
            if (fclose(fo) != 0)
                return 1;
            sampled++;
            sampled_frames += nframes;
        }
    }
    printf("rt_random: %lu streams, %lu frames (%lu intra, %lu inter), %lu coded values, %lu nudged "
           "frames; %lu streams (%lu frames) written for the spec model\n",
           stream_no, frames_done, intra_count, inter_count, values, nudges, sampled, sampled_frames);
    printf("rt_random: streams per profile/start codes/integrity: intra-only %lu/%lu/%lu, inter %lu/%lu/%lu "
           "(plain, start codes, start codes + integrity); every fap_quant 0..31 at least %lu times\n",
           by_kind[0][0][0], by_kind[0][1][0], by_kind[0][1][1], by_kind[1][0][0], by_kind[1][1][0],
           by_kind[1][1][1], stream_no / 32);
    free(work);
    if (failures) {
        printf("rt_random: %lu FAILURES\n", failures);
        return 1;
    }
    return 0;
}
