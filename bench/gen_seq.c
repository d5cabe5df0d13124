/* SPDX-License-Identifier: Zlib */
/*
 * Build-time generator: a frame sequence -> build/bench/seq_NAME.c, const tables for bench.h.
 *
 *   gen_seq --name NAME --fap FILE.fap [--stride K] -o OUT.c
 *       the file's FAP frames (encoded as they are), plus PEP frames derived from them for
 *       pep_to_fap(): PEP = sign * key FAP / (largest |key FAP| in the file), clamped to [-1, 1],
 *       0 where the key FAP is never flagged. Key FAPs and signs: paper Table 2 and
 *       ref/spec/fap-files-and-data.md B.4. This is an input with the file's timing and
 *       range, not an inverse of the mapping (the library has none).
 *       --only pep / --only fap keeps one of the two tables (the ATmega328P's flash holds one).
 *   gen_seq --name NAME --pep-table FILE [--stride K] -o OUT.c
 *       PEP frames from a text table: one frame per line, 12 decimal PEP values in Table 1 order
 *       ('#' lines ignored); the encoder then codes pep_to_fap()'s frames.
 *
 * Host tool: stdio and floating point are fine here.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fapfile.h"
#include "pepfap.h"

#define MAX_FRAMES 4000

/* Key FAP of each PEP (paper Table 2) and the sign of that FAP at PEP = +1 (B.4). */
static const unsigned key_fap[PEPFAP_NUM_PEPS] = {33, 37, 31, 19, 23, 25, 5, 12, 16, 6, 3, 15};
static const int key_sign[PEPFAP_NUM_PEPS] = {+1, +1, +1, -1, +1, +1, -1, +1, +1, +1, +1, -1};

static int16_t peps[MAX_FRAMES][PEPFAP_NUM_PEPS];

static int16_t to_q14(double x)
{
    if (x > 1.0) x = 1.0;
    if (x < -1.0) x = -1.0;
    return (int16_t)lround(x * 16384.0);
}

static int is_set(const pepfap_fap_frame_t *f, unsigned n)
{
    return (f->mask[(n - 1) >> 3] >> ((n - 1) & 7)) & 1;
}

static void write_peps(FILE *out, const char *name, size_t count)
{
    size_t i;
    unsigned p;
    fprintf(out, "static const pepfap_q14_t pep_%s[%zu][PEPFAP_NUM_PEPS] BENCH_FLASH = {\n", name,
            count);
    for (i = 0; i < count; i++) {
        fputs("    {", out);
        for (p = 0; p < PEPFAP_NUM_PEPS; p++)
            fprintf(out, "%s%d", p ? ", " : "", peps[i][p]);
        fputs("},\n", out);
    }
    fputs("};\n\n", out);
}

/* PEP frames for pep_to_fap() from the file's key FAPs (every stride-th frame): each PEP is its
 * key FAP scaled by the largest |value| in the file, so the sequence spans [-1, 1]; 0 where the
 * key FAP is not flagged. */
static void derive_peps(const fapfile_t *file, size_t count, size_t stride)
{
    double scale[PEPFAP_NUM_PEPS] = {0};
    size_t i;
    unsigned p;
    for (i = 0; i < file->count; i += stride)
        for (p = 0; p < PEPFAP_NUM_PEPS; p++)
            if (is_set(&file->frames[i], key_fap[p])) {
                double a = fabs((double)file->frames[i].value[key_fap[p] - 1]);
                if (a > scale[p]) scale[p] = a;
            }
    for (i = 0; i < count; i++)
        for (p = 0; p < PEPFAP_NUM_PEPS; p++) {
            const pepfap_fap_frame_t *f = &file->frames[i * stride];
            peps[i][p] = (scale[p] > 0 && is_set(f, key_fap[p]))
                             ? to_q14(key_sign[p] * (double)f->value[key_fap[p] - 1] / scale[p])
                             : 0;
        }
}

/* values_NAME[]: the flagged FAP values of every frame back to back, so the flash holds only
 * what the frames set. */
static void write_values(FILE *out, const char *name, const fapfile_t *file, size_t count, size_t stride)
{
    size_t i, nvalues = 0;
    unsigned n;
    fprintf(out, "static const int16_t values_%s[] BENCH_FLASH = {\n", name);
    for (i = 0; i < count; i++) {
        const pepfap_fap_frame_t *f = &file->frames[i * stride];
        fputs("   ", out);
        for (n = 3; n <= PEPFAP_NUM_FAPS; n++)
            if (is_set(f, n)) {
                /* One int16 word per value; values beyond +-32767 (eye rotations in AU)
                 * as the escape INT16_MIN followed by the high and the low 16 bits. */
                int32_t v = f->value[n - 1];
                if (v >= -32767 && v <= 32767) {
                    fprintf(out, " %ld,", (long)v);
                    nvalues++;
                } else {
                    uint32_t u = (uint32_t)v;
                    fprintf(out, " INT16_MIN, %d, %d,", (int16_t)(u >> 16), (int16_t)(u & 0xffffu));
                    nvalues += 3;
                }
            }
        fputs("\n", out);
    }
    if (nvalues == 0) /* C allows no empty initialiser */
        fputs("    0\n", out);
    fputs("};\n\n", out);
}

/* fap_NAME[]: per frame its mask, viseme, expression and the offset of its first word in
 * values_NAME[] (counted the way write_values() wrote them). */
static void write_fap_recs(FILE *out, const char *name, const fapfile_t *file, size_t count, size_t stride)
{
    size_t i, nvalues = 0;
    unsigned n;
    fprintf(out, "static const bench_fap_rec_t fap_%s[%zu] BENCH_FLASH = {\n", name, count);
    for (i = 0; i < count; i++) {
        const pepfap_fap_frame_t *f = &file->frames[i * stride];
        fputs("    {{", out);
        for (n = 0; n < PEPFAP_MASK_BYTES; n++)
            fprintf(out, "%s0x%02x", n ? ", " : "", f->mask[n]);
        fprintf(out, "}, {%u, %u, %u, %u}, {%u, %u, %u, %u, %u, %u}, %zu},\n", f->viseme.select1,
                f->viseme.select2, f->viseme.blend, f->viseme.def, f->expression.select1,
                f->expression.intensity1, f->expression.select2, f->expression.intensity2,
                f->expression.init_face, f->expression.def, nvalues);
        for (n = 3; n <= PEPFAP_NUM_FAPS; n++)
            if (is_set(f, n)) {
                int32_t v = f->value[n - 1];
                nvalues += (v >= -32767 && v <= 32767) ? 1u : 3u;
            }
    }
    fputs("};\n\n", out);
}

static int gen_from_fap(FILE *out, const char *name, const char *path, size_t stride, const char *only)
{
    fapfile_read_opts_t opts;
    fapfile_t file;
    size_t count;

    fapfile_read_opts_default(&opts);
    opts.diag = stderr;
    opts.name = path;
    if (fapfile_load(path, &opts, &file) != 0)
        return 1;
    count = (file.count + stride - 1) / stride;
    if (count == 0 || count > MAX_FRAMES) {
        fprintf(stderr, "gen_seq: %s: %zu frames (1..%d supported)\n", path, count, MAX_FRAMES);
        fapfile_free(&file);
        return 1;
    }
    derive_peps(&file, count, stride);

    fprintf(out, "/* Generated by bench/gen_seq.c from %s (every %zu. frame of %zu). */\n", path,
            stride, file.count);
    fputs("#include \"bench.h\"\n\n", out);
    if (only && strcmp(only, "pep") == 0) {
        write_peps(out, name, count);
        fprintf(out, "const bench_seq_t bench_seq_%s = {\"%s\", %zu, pep_%s, NULL, NULL, NULL, NULL};\n", name,
                name, count, name);
        fapfile_free(&file);
        return 0;
    }
    write_values(out, name, &file, count, stride);
    write_fap_recs(out, name, &file, count, stride);
    if (only && strcmp(only, "fap") == 0) {
        fprintf(out, "const bench_seq_t bench_seq_%s = {\"%s\", %zu, NULL, fap_%s, values_%s, NULL, NULL};\n",
                name, name, count, name, name);
    } else {
        write_peps(out, name, count);
        fprintf(out,
                "const bench_seq_t bench_seq_%s = {\"%s\", %zu, pep_%s, fap_%s, values_%s, NULL, NULL};\n",
                name, name, count, name, name, name);
    }
    fapfile_free(&file);
    return 0;
}

static int gen_from_pep_table(FILE *out, const char *name, const char *path, size_t stride)
{
    FILE *in = fopen(path, "r");
    char line[1024];
    size_t count = 0, lineno = 0;
    if (!in) {
        perror(path);
        return 1;
    }
    while (fgets(line, sizeof line, in)) {
        char *s = line, *end;
        unsigned p;
        double v[PEPFAP_NUM_PEPS];
        lineno++;
        while (*s == ' ' || *s == '\t') s++;
        if (*s == '#' || *s == '\n' || *s == '\0') continue;
        for (p = 0; p < PEPFAP_NUM_PEPS; p++) {
            v[p] = strtod(s, &end);
            if (end == s) {
                fprintf(stderr, "gen_seq: %s:%zu: expected 12 PEP values\n", path, lineno);
                fclose(in);
                return 1;
            }
            s = end;
        }
        if ((lineno - 1) % stride != 0) continue;
        if (count == MAX_FRAMES) {
            fprintf(stderr, "gen_seq: %s: more than %d frames\n", path, MAX_FRAMES);
            fclose(in);
            return 1;
        }
        for (p = 0; p < PEPFAP_NUM_PEPS; p++)
            peps[count][p] = to_q14(v[p]);
        count++;
    }
    fclose(in);
    if (count == 0) {
        fprintf(stderr, "gen_seq: %s: no frames\n", path);
        return 1;
    }
    fprintf(out, "/* Generated by bench/gen_seq.c from %s. */\n#include \"bench.h\"\n\n", path);
    write_peps(out, name, count);
    fprintf(out, "const bench_seq_t bench_seq_%s = {\"%s\", %zu, pep_%s, NULL, NULL, NULL, NULL};\n", name,
            name, count, name);
    return 0;
}

int main(int argc, char **argv)
{
    const char *name = NULL, *fap = NULL, *table = NULL, *outpath = NULL, *only = NULL;
    size_t stride = 1;
    FILE *out;
    int i, rc;
    for (i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--help") == 0) {
            puts("usage: gen_seq --name NAME (--fap FILE [--only pep|fap] | --pep-table FILE) [--stride K] -o OUT.c");
            return 0;
        } else if (i + 1 < argc && strcmp(argv[i], "--name") == 0) name = argv[++i];
        else if (i + 1 < argc && strcmp(argv[i], "--fap") == 0) fap = argv[++i];
        else if (i + 1 < argc && strcmp(argv[i], "--pep-table") == 0) table = argv[++i];
        else if (i + 1 < argc && strcmp(argv[i], "--stride") == 0) stride = (size_t)atol(argv[++i]);
        else if (i + 1 < argc && strcmp(argv[i], "-o") == 0) outpath = argv[++i];
        else if (i + 1 < argc && strcmp(argv[i], "--only") == 0) only = argv[++i];
        else {
            fprintf(stderr, "gen_seq: unknown argument '%s'\n", argv[i]);
            return 2;
        }
    }
    if (!name || !outpath || stride == 0 || (!fap == !table)) {
        fputs("gen_seq: need --name, -o and one of --fap / --pep-table\n", stderr);
        return 2;
    }
    out = fopen(outpath, "w");
    if (!out) {
        perror(outpath);
        return 1;
    }
    rc = fap ? gen_from_fap(out, name, fap, stride, only) : gen_from_pep_table(out, name, table, stride);
    if (fclose(out) != 0) rc = 1;
    if (rc != 0) remove(outpath);
    return rc;
}
