/* SPDX-License-Identifier: Zlib */
/*
 * Bits per frame on the serial link: the FBA stream as the serial demo sends it, with start
 * codes and the integrity field (PEPFAP_FBA_INTEGRITY: stuffing to a byte boundary + CRC-16 per
 * frame, SPEC.md section 6), for both profiles at fap_quant 1. Counts the bytes each
 * pepfap_fba_enc_frame() call returns (integrity frames are whole bytes).
 *   link_bits FILE.fap...            the files' frames
 *   link_bits --pep-table FILE NAME  pep_to_fap() of a PEP table (the demo)
 * Prints "BITS source=NAME coding=fba_integrity profile=P quant=1 frames=N mean=BITS max=BITS".
 * Host tool.
 */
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
