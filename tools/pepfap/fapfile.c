/* ASCII .fap reader (lenient, spec A.5) and writer (strict, spec A.3). See fapfile.h. */
#include "fapfile.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

/* ---- FAP limits -------------------------------------------------------------------------------
 * LOCAL FALLBACK until src/fap_info.c (CORE) lands: the intra spans at fap_quant 1 of
 * ../shared/spec/mpeg4-fap-coding.md section 2 (range x QP; FAP 63 uses the decoder's 720), min 0
 * for the unidirectional FAPs 3, 14, 41, 42, 47. Same rule as pepfap_fap_limits(). */
static const int32_t fallback_span[PEPFAP_NUM_FAPS] = {
    0,      0,      4320,   1200,   3720,   1200,   1200,   1200,   1200,   3720,  /*  1..10 */
    3720,   1200,   1200,   600,    1080,   1080,   1080,   420,    1080,   1080,  /* 11..20 */
    600,    600,    153600, 153600, 115200, 115200, 600,    600,    420,    420,   /* 21..30 */
    1800,   1800,   1800,   1800,   1800,   1800,   900,    900,    1800,   1800,  /* 31..40 */
    1200,   1200,   1080,   1080,   1080,   1080,   552960, 316200, 316200, 316200, /* 41..50 */
    1200,   3720,   1200,   1200,   1200,   1200,   3720,   3720,   1200,   1200,  /* 51..60 */
    540,    540,    720,    900,    900,    900,    900,    900                    /* 61..68 */
};

static void fap_limits(unsigned n, int32_t *min, int32_t *max)
{
    int32_t span = fallback_span[n - 1u];
    *max = span;
    *min = (n == 3u || n == 14u || n == 41u || n == 42u || n == 47u) ? 0 : -span;
}

static int32_t clamp_to_limits(unsigned n, int32_t v)
{
    int32_t lo, hi;
    fap_limits(n, &lo, &hi);
    return v < lo ? lo : v > hi ? hi : v;
}

/* ---- writer ----------------------------------------------------------------------------------- */

#define WRITE_NAME_MAX 64

int fapfile_write_header(FILE *out, const char *name, unsigned fps, size_t count)
{
    char token[WRITE_NAME_MAX + 1];
    size_t len = 0;

    if (!out || fps == 0u)
        return -1;
    if (name) {
        for (; name[len] != '\0' && len < WRITE_NAME_MAX; len++) {
            unsigned char c = (unsigned char)name[len];
            token[len] = (c > ' ' && c <= '~' && c != '#') ? (char)c : '_';
        }
    }
    if (len == 0) {
        strcpy(token, "pepfap");
        len = strlen(token);
    }
    token[len] = '\0';
    if (fprintf(out, "2.1 %s %u %zu\n", token, fps, count) < 0)
        return -1;
    return ferror(out) ? -1 : 0;
}

/* Flagged in the written file: masked, or non-zero (A.3 rule 8). Never FAP 1 or 2 (rule 6). */
static int written_flag(const pepfap_fap_frame_t *frame, unsigned n)
{
    return n >= 3u && (pepfap_fap_is_set(frame, n) || frame->value[n - 1u] != 0);
}

int fapfile_write_frame(FILE *out, size_t frame_number, const pepfap_fap_frame_t *frame)
{
    unsigned n;

    if (!out || !frame)
        return -1;
    for (n = 1; n <= PEPFAP_NUM_FAPS; n++) {
        if (fputs(written_flag(frame, n) ? "1" : "0", out) == EOF)
            return -1;
        if (fputc(n < PEPFAP_NUM_FAPS ? ' ' : '\n', out) == EOF)
            return -1;
    }
    if (fprintf(out, "%zu", frame_number) < 0)
        return -1;
    for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
        if (written_flag(frame, n) &&
            fprintf(out, " %ld", (long)clamp_to_limits(n, frame->value[n - 1u])) < 0)
            return -1;
    }
    if (fputc('\n', out) == EOF)
        return -1;
    return ferror(out) ? -1 : 0;
}

int fapfile_write(FILE *out, const fapfile_t *file)
{
    unsigned fps = 1;
    size_t k;

    if (!out || !file || (file->count > 0 && !file->frames))
        return -1;
    if (file->frame_rate >= 1.5 && file->frame_rate < 65535.0)
        fps = (unsigned)(file->frame_rate + 0.5);
    else if (file->frame_rate >= 65535.0)
        fps = 65535u;
    if (fapfile_write_header(out, file->name, fps, file->count) != 0)
        return -1;
    for (k = 0; k < file->count; k++)
        if (fapfile_write_frame(out, k, &file->frames[k]) != 0)
            return -1;
    return 0;
}

/* ---- reader ----------------------------------------------------------------------------------- */

void fapfile_read_opts_default(fapfile_read_opts_t *opts)
{
    if (!opts)
        return;
    opts->unflagged = FAPFILE_UNFLAGGED_ZERO;
    opts->clamp = 1;
    opts->diag = stderr;
    opts->name = NULL;
}

static void empty_file(fapfile_t *out)
{
    memset(out, 0, sizeof *out);
}

void fapfile_free(fapfile_t *file)
{
    if (!file)
        return;
    free(file->frames);
    empty_file(file);
}

int fapfile_read(FILE *in, const fapfile_read_opts_t *opts, fapfile_t *out)
{
    fapfile_read_opts_t defaults;

    if (!out)
        return -1;
    empty_file(out);
    if (!opts) {
        fapfile_read_opts_default(&defaults);
        opts = &defaults;
    }
    if (!in)
        return -1;
    /* The lenient reader lands in the next commit. */
    if (opts->diag)
        fprintf(opts->diag, "%s: error: .fap reading is not implemented yet\n",
                opts->name ? opts->name : "<input>");
    return -1;
}

int fapfile_load(const char *path, const fapfile_read_opts_t *opts, fapfile_t *out)
{
    fapfile_read_opts_t local;
    FILE *in;
    int rc;

    if (!out)
        return -1;
    empty_file(out);
    if (!path)
        return -1;
    if (opts)
        local = *opts;
    else
        fapfile_read_opts_default(&local);
    if (!local.name)
        local.name = path;
    if (strcmp(path, "-") == 0)
        return fapfile_read(stdin, &local, out);
    in = fopen(path, "rb");
    if (!in) {
        if (local.diag)
            fprintf(local.diag, "%s: error: cannot open: %s\n", path, strerror(errno));
        return -1;
    }
    rc = fapfile_read(in, &local, out);
    fclose(in);
    return rc;
}
