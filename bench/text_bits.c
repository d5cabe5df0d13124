/* SPDX-License-Identifier: Zlib */
/*
 * Bits per frame of the ASCII .fap text the players exchange, for the link-budget rows:
 *   text_bits FILE.fap...            every frame as the file holds it (its own record bytes:
 *                                    mask line + value line, line ends included), and as the
 *                                    strict writer (fapfile_write_frame) writes it
 *   text_bits --pep-table FILE       frames from pep_to_fap() of a PEP table (the demo), as the
 *                                    strict writer writes them
 * Prints "BITS source=NAME coding=CODING frames=N mean=BITS max=BITS" lines. Host tool.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fapfile.h"
#include "pepfap.h"
#include "pep_table.h"

#ifndef BENCH_HAVE_PEP_TO_FAP
#define BENCH_HAVE_PEP_TO_FAP 0
#endif

typedef struct {
    unsigned long n;
    double sum, max;
} stat_t;

static void add(stat_t *s, double bits)
{
    s->n++;
    s->sum += bits;
    if (bits > s->max) s->max = bits;
}

static void print(const char *source, const char *coding, const stat_t *s)
{
    if (s->n)
        printf("BITS source=%s coding=%s frames=%lu mean=%.1f max=%.0f\n", source, coding, s->n,
               s->sum / (double)s->n, s->max);
}

/* Bytes fapfile_write_frame() writes for one frame. */
static long written_bytes(size_t number, const pepfap_fap_frame_t *frame)
{
    char *buf = NULL;
    size_t len = 0;
    FILE *mem = open_memstream(&buf, &len);
    long n = -1;
    if (mem && fapfile_write_frame(mem, number, frame) == 0 && fclose(mem) == 0)
        n = (long)len;
    else if (mem)
        fclose(mem);
    free(buf);
    return n;
}

static const char *base(const char *path)
{
    const char *s = strrchr(path, '/');
    return s ? s + 1 : path;
}

/* Record sizes as the file holds them: bytes from the start of each mask line (every second
 * non-comment line after the header) to the start of the next one. */
static void file_records(const char *path, stat_t *s)
{
    FILE *in = fopen(path, "rb");
    char line[65536];
    long lineno = 0, record_start = -1, pos = 0;
    if (!in) return;
    while (fgets(line, sizeof line, in)) {
        long len = (long)strlen(line);
        if (line[0] != '#' && line[0] != '\n' && line[0] != '\r') {
            if (lineno > 0 && lineno % 2 == 1) { /* a mask line starts a record */
                if (record_start >= 0) add(s, 8.0 * (double)(pos - record_start));
                record_start = pos;
            }
            lineno++;
        }
        pos += len;
    }
    if (record_start >= 0) add(s, 8.0 * (double)(pos - record_start));
    fclose(in);
}

int main(int argc, char **argv)
{
    int i;
    if (argc >= 3 && strcmp(argv[1], "--pep-table") == 0) {
#if BENCH_HAVE_PEP_TO_FAP
        FILE *in = fopen(argv[2], "r");
        char line[1024];
        stat_t s = {0, 0, 0};
        size_t frame = 0;
        if (!in) {
            perror(argv[2]);
            return 1;
        }
        while (fgets(line, sizeof line, in)) {
            pepfap_pep_frame_t pep;
            pepfap_fap_frame_t fap;
            if (!bench_pep_line(line, &pep)) continue;
            if (pep_to_fap(&pep, PEPFAP_DEFAULT_OPTIONS, &fap) < 0) continue;
            add(&s, 8.0 * (double)written_bytes(frame++, &fap));
        }
        fclose(in);
        print(argc > 3 ? argv[3] : "demo", "fap_text", &s);
#endif
        return 0;
    }
    for (i = 1; i < argc; i++) {
        fapfile_read_opts_t opts;
        fapfile_t file;
        stat_t as_file = {0, 0, 0}, as_written = {0, 0, 0};
        size_t k;
        fapfile_read_opts_default(&opts);
        opts.diag = NULL;
        if (fapfile_load(argv[i], &opts, &file) != 0) {
            fprintf(stderr, "text_bits: cannot read %s\n", argv[i]);
            continue;
        }
        file_records(argv[i], &as_file);
        for (k = 0; k < file.count; k++)
            add(&as_written, 8.0 * (double)written_bytes(k, &file.frames[k]));
        print(base(argv[i]), "fap_text_as_file", &as_file);
        print(base(argv[i]), "fap_text", &as_written);
        fapfile_free(&file);
    }
    return 0;
}
