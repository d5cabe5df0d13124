/* SPDX-License-Identifier: Zlib */
/*
 * Bits per frame on the serial link: the FBA stream as the serial demo sends it, with start
 * codes and the integrity field (PEPFAP_FBA_INTEGRITY: stuffing to a byte boundary + CRC-16 per
 * frame, SPEC.md section 6), for both profiles at fap_quant 1. Counts the bytes each
 * pepfap_fba_enc_frame() call returns (integrity frames are whole bytes).
 *   link_bits FILE.fap...            the files' frames
 *   link_bits --pep-table FILE NAME  pep_to_fap() of a PEP table (the demo)
 * Prints "BITS source=NAME coding=fba_integrity profile=P quant=1 frames=N mean=BITS max=BITS".
 * For a PEP table also the firmware link (examples/serial_demo's default, SPEC.md "Firmware
 * ranges"): INTRA_ONLY, fap_quant 8, symmetric mode, fitted intra ranges with tables every 50
 * frames, CRC: "BITS ... coding=fba_integrity_fit ... payload=U h0_levels=H h0_diffs=D", where
 * U is the uniform intra code of the coded values (sum of log2 of the symbol counts, what the
 * syntax must spend on them), H the zero-order entropy of their quantised levels (per FAP,
 * over the stream) and D that of the level differences between frames (the bound of a
 * predictive coder), all in bits per frame.
 * Host tool.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fapfile.h"
#include "pepfap.h"
#include "pep_table.h"

#define MAX_FRAMES 4000

static pepfap_fap_frame_t frames[MAX_FRAMES];
static uint16_t work[16384];

static void run(const char *name, const pepfap_fap_frame_t *f, size_t count)
{
    unsigned profile;
    for (profile = 0; profile < 2; profile++) {
        pepfap_fba_config_t cfg;
        pepfap_fba_enc_t enc;
        uint8_t out[PEPFAP_FBA_FRAME_BYTES_MAX];
        size_t i, len;
        double sum = 0, max = 0;
        pepfap_fba_config_default(&cfg);
        cfg.profile = profile ? PEPFAP_FBA_INTER : PEPFAP_FBA_INTRA_ONLY;
        cfg.flags = PEPFAP_FBA_START_CODES | PEPFAP_FBA_INTEGRITY;
        if (pepfap_fba_enc_init(&enc, &cfg, profile ? work : NULL, profile ? sizeof work / sizeof work[0] : 0) < 0) {
            fprintf(stderr, "link_bits: %s: encoder refused the configuration\n", name);
            continue;
        }
        for (i = 0; i < count; i++) {
            double bits;
            if (pepfap_fba_enc_frame(&enc, &f[i], out, sizeof out, &len) < 0) {
                fprintf(stderr, "link_bits: %s: frame %zu failed\n", name, i);
                break;
            }
            /* the first call also carries the object start code (32 bits), like the stream */
            bits = 8.0 * (double)len;
            sum += bits;
            if (bits > max) max = bits;
        }
        if (i == count && count > 0)
            printf("BITS source=%s coding=fba_integrity profile=%s quant=1 frames=%zu mean=%.1f max=%.0f\n",
                   name, profile ? "INTER" : "INTRA_ONLY", count, sum / (double)count, max);
    }
}

/* spec 8.3 */
static int32_t quant(int32_t x, int32_t step)
{
    int32_t m = x < 0 ? -x : x, h = step / 2, level = m <= h ? 0 : (m + h) / step;
    return x < 0 ? -level : level;
}

#define LEVELS 1861 /* |level| <= 1860 */
static unsigned hist_level[PEPFAP_NUM_FAPS][2 * LEVELS], hist_diff[PEPFAP_NUM_FAPS][4 * LEVELS];

static double entropy(const unsigned *h, size_t n, size_t total)
{
    double e = 0;
    size_t k;
    for (k = 0; k < n; k++)
        if (h[k])
            e -= (double)h[k] / (double)total * log2((double)h[k] / (double)total);
    return e * (double)total;
}

static void run_fit(const char *name, const pepfap_fap_frame_t *src, size_t count)
{
    const unsigned q = 8, period = 50;
    pepfap_fba_config_t cfg;
    pepfap_fba_enc_t enc;
    pepfap_fba_ranges_t ranges;
    uint8_t out[PEPFAP_FBA_FRAME_BYTES_MAX];
    int32_t prev[PEPFAP_NUM_FAPS] = {0};
    size_t i, len;
    unsigned n;
    double sum = 0, max = 0, payload = 0, h0 = 0, h1 = 0;
    pepfap_fba_config_default(&cfg);
    cfg.profile = PEPFAP_FBA_INTRA_ONLY;
    cfg.flags = PEPFAP_FBA_START_CODES | PEPFAP_FBA_INTEGRITY;
    cfg.fap_quant = (uint8_t)q;
    cfg.table_period = (uint8_t)period;
    if (pepfap_fba_pep_ranges(q, 1, &ranges) < 0)
        return;
    cfg.ranges = &ranges;
    if (pepfap_fba_enc_init(&enc, &cfg, NULL, 0) < 0)
        return;
    memset(hist_level, 0, sizeof hist_level);
    memset(hist_diff, 0, sizeof hist_diff);
    for (i = 0; i < count; i++) {
        pepfap_fap_frame_t f = src[i];
        pepfap_fap_lr_drop_right(&f);
        if (pepfap_fba_enc_frame(&enc, &f, out, sizeof out, &len) != PEPFAP_OK) {
            fprintf(stderr, "link_bits: %s: fitted frame %zu failed or clamped\n", name, i);
            return;
        }
        sum += 8.0 * (double)len;
        if (8.0 * (double)len > max)
            max = 8.0 * (double)len;
        for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
            pepfap_fap_info_t info;
            int32_t step, level;
            if (!pepfap_fap_is_set(&f, n) || pepfap_fap_info(n, &info) != PEPFAP_OK)
                continue;
            step = (int32_t)(info.qp * q);
            level = quant(f.value[n - 1], step);
            hist_level[n - 1][level + LEVELS]++;
            hist_diff[n - 1][level - prev[n - 1] + 2 * LEVELS]++;
            prev[n - 1] = level;
            payload += log2((double)((ranges.intra_max[n - 1] * 60u) / q + (ranges.intra_min[n - 1] * 60u) / q + 1u));
        }
    }
    for (n = 0; n < PEPFAP_NUM_FAPS; n++) {
        h0 += entropy(hist_level[n], 2 * LEVELS, count);
        h1 += entropy(hist_diff[n], 4 * LEVELS, count);
    }
    printf("BITS source=%s coding=fba_integrity_fit profile=INTRA_ONLY quant=%u table_period=%u frames=%zu "
           "mean=%.1f max=%.0f payload=%.1f h0_levels=%.1f h0_diffs=%.1f\n",
           name, q, period, count, sum / (double)count, max, payload / (double)count, h0 / (double)count,
           h1 / (double)count);
}

static const char *base(const char *path)
{
    const char *s = strrchr(path, '/');
    return s ? s + 1 : path;
}

int main(int argc, char **argv)
{
    int i;
    if (argc >= 3 && strcmp(argv[1], "--pep-table") == 0) {
        FILE *in = fopen(argv[2], "r");
        char line[1024];
        size_t n = 0;
        if (!in) {
            perror(argv[2]);
            return 1;
        }
        while (n < MAX_FRAMES && fgets(line, sizeof line, in)) {
            pepfap_pep_frame_t pep;
            if (!bench_pep_line(line, &pep)) continue;
            if (pep_to_fap(&pep, PEPFAP_DEFAULT_OPTIONS, &frames[n]) >= 0) n++;
        }
        fclose(in);
        run(argc > 3 ? argv[3] : "demo", frames, n);
        run_fit(argc > 3 ? argv[3] : "demo", frames, n);
        return 0;
    }
    for (i = 1; i < argc; i++) {
        fapfile_read_opts_t opts;
        fapfile_t file;
        fapfile_read_opts_default(&opts);
        opts.diag = NULL;
        if (fapfile_load(argv[i], &opts, &file) != 0) {
            fprintf(stderr, "link_bits: cannot read %s\n", argv[i]);
            continue;
        }
        run(base(argv[i]), file.frames, file.count);
        fapfile_free(&file);
    }
    return 0;
}
