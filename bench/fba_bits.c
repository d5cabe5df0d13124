/* SPDX-License-Identifier: Zlib */
/*
 * bench_fba: what the FBA encoder costs on real data. For every .fap file given (and one
 * synthetic PEP-driven sequence), per profile and fap_quant: frames, mean and worst bits per
 * frame, kbit/s at 25 fps, the largest reconstruction error after decoding (FAP units, and in
 * steps: must be <= 0.5), and the encoder's RAM. Prints Markdown.
 *
 *   build/bench_fba FILE.fap...       (make bench-fba runs it over ref/data/fap)
 *
 * Compare with Lavagetto & Pockaj (70 bits/frame at 25 fps for a full face) and the ~2 kbit/s
 * usually quoted for MPEG-4 face streams.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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

static int run(const pepfap_fap_frame_t *frames, size_t count, unsigned profile, unsigned period,
               unsigned inter_range, unsigned q, unsigned flags, result_t *res)
{
    pepfap_fba_config_t cfg;
    pepfap_fba_enc_t enc;
    pepfap_fba_dec_config_t dcfg = {dec_buf, sizeof dec_buf, 0, dec_models, PEPFAP_FBADEC_MODEL_WORDS_MAX};
    uint8_t mask[PEPFAP_MASK_BYTES] = {0};
    uint16_t *work = NULL;
    size_t words = 0, k, len, pos = 0, used, out = 0;
    pepfap_fap_frame_t f;
    pepfap_err_t r;
    unsigned i, guard, finished = 0;

    memset(res, 0, sizeof *res);
    pepfap_fba_config_default(&cfg);
    cfg.profile = (uint8_t)profile;
    cfg.fap_quant = (uint8_t)q;
    cfg.flags = (uint8_t)flags;
    cfg.intra_period = (uint16_t)period;
    cfg.inter_range = (uint8_t)inter_range;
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
    for (k = 0; k < count; k++) {
        if (MAX_STREAM - pos < PEPFAP_FBA_END_BYTES_MAX)
            return -1;
        r = pepfap_fba_enc_frame(&enc, &frames[k], stream + pos, MAX_STREAM - pos, &len);
        if (r < 0)
            return -1;
        pos += len;
        res->bits_total += enc.last_bits;
        if (enc.last_bits > res->bits_worst)
            res->bits_worst = enc.last_bits;
        res->clamped += enc.last_clamped;
        res->intra += (enc.last_events & PEPFAP_FBA_EV_INTRA) != 0;
        ev_omitted += (enc.last_events & PEPFAP_FBA_EV_SC_OMITTED) != 0;
        ev_nudged += (enc.last_events & PEPFAP_FBA_EV_NUDGED) != 0;
        ev_forced += (enc.last_events & PEPFAP_FBA_EV_FORCED_INTRA) != 0;
    }
    runs++;
    if (pepfap_fba_enc_end(&enc, stream + pos, MAX_STREAM - pos, &len) != PEPFAP_OK)
        return -1;
    pos += len;
    ev_appended += enc.frames > count;
    free(work);
    res->frames = count;
    res->bytes = pos;

    /* decode and compare */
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
            for (i = 2; i < PEPFAP_NUM_FAPS; i++) {
                int32_t step = 0, t, e;
                if (!pepfap_fap_is_set(&frames[out], i + 1u))
                    continue;
                t = target_of(i, frames[out].value[i], q, &step);
                e = f.value[i] - t;
                if (e < 0)
                    e = -e;
                if (e > res->max_err)
                    res->max_err = e;
                if (step && (double)e / step > res->max_steps)
                    res->max_steps = (double)e / step;
                if (!step && e)
                    res->max_steps = 99.0;
            }
        out++;
    }
    if (out < count) /* an appended empty frame (SPEC.md 7) may add one, never fewer */
        return -2;
    return 0;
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
        if (pepfap_expression_blend((pepfap_expr_id_t)a, (pepfap_expr_id_t)b, w, PEPFAP_Q14_ONE, &p) < 0 ||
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

int main(int argc, char **argv)
{
    static pepfap_fap_frame_t pep[250];
    fapfile_read_opts_t ro;
    int i, bad = 0;
    size_t n;
    pepfap_fba_config_t cfg;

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
    return bad;
}
