/* SPDX-License-Identifier: Zlib */
/* PEP tracks: see peptrack.h. Reading goes through the serial demo's own script player, so the
 * host and the board play a track the same way. */
#include "peptrack.h"

#include <stdlib.h>
#include <string.h>

#include "fit.h"
#include "script.h"

int peptrack_is(const char *text, size_t len)
{
    size_t n = strlen(PEPTRACK_MAGIC);
    return len >= n && memcmp(text, PEPTRACK_MAGIC, n) == 0;
}

/* The rate of the magic line "... track 1: fps N"; 25 when absent. 0 if malformed. */
static unsigned track_fps(const char *text)
{
    const char *p = text + strlen(PEPTRACK_MAGIC);
    unsigned long v;
    char *end;
    if (*p == '\n' || *p == '\r' || *p == '\0')
        return 25;
    if (strncmp(p, ": fps ", 6) != 0)
        return 0;
    v = strtoul(p + 6, &end, 10);
    if (end == p + 6 || v < 1 || v > 255)
        return 0;
    return (unsigned)v;
}

int peptrack_read(const char *text, size_t len, const char *name, FILE *diag, fapfile_t *out,
                  pepfap_pep_frame_t **peps)
{
    script_player_t player;
    pepfap_pep_frame_t pep, *pl = NULL;
    pepfap_fap_frame_t *frames = NULL;
    size_t count = 0, cap = 0;
    char *buf;
    unsigned fps;
    pepfap_err_t r;

    memset(out, 0, sizeof *out);
    if (peps)
        *peps = NULL;
    name = name ? name : "<input>";
    if (memchr(text, '\0', len)) {
        if (diag)
            fprintf(diag, "%s: a NUL byte in a PEP track\n", name);
        return -1;
    }
    buf = malloc(len + 1u);
    if (!buf)
        goto oom;
    memcpy(buf, text, len);
    buf[len] = '\0';
    fps = track_fps(buf);
    if (fps == 0) {
        if (diag)
            fprintf(diag, "%s:1: the track line must be '" PEPTRACK_MAGIC ": fps N' with N in 1..255\n", name);
        free(buf);
        return -1;
    }
    script_begin(&player, buf, (uint8_t)fps);
    while ((r = script_next(&player, &pep)) == PEPFAP_OK) {
        if (count == cap) {
            size_t ncap = cap ? 2u * cap : 256u;
            pepfap_fap_frame_t *nf = realloc(frames, ncap * sizeof *nf);
            pepfap_pep_frame_t *np;
            if (!nf)
                goto oom;
            frames = nf;
            np = realloc(pl, ncap * sizeof *np);
            if (!np)
                goto oom;
            pl = np;
            cap = ncap;
        }
        if (pep_to_fap(&pep, player.sided ? FIT_OPTIONS : PEPFAP_DEFAULT_OPTIONS, &frames[count]) < 0) {
            r = PEPFAP_ERR_ARG;
            break;
        }
        pl[count++] = pep;
    }
    if (r != PEPFAP_END) {
        if (diag)
            fprintf(diag, "%s:%u: %s\n", name, (unsigned)player.line, script_strerror(r));
        free(buf);
        free(frames);
        free(pl);
        return -1;
    }
    free(buf);
    snprintf(out->name, sizeof out->name, "%s", "pep_track");
    out->frame_rate = fps;
    out->header_count = (long)count;
    out->count = out->records = count;
    out->frames = frames;
    if (peps)
        *peps = pl;
    else
        free(pl);
    return 0;
oom:
    if (diag)
        fprintf(diag, "%s: out of memory\n", name);
    free(buf);
    free(frames);
    free(pl);
    return -1;
}

int peptrack_write_header(FILE *out, unsigned fps, const char *source)
{
    unsigned j;
    fprintf(out, PEPTRACK_MAGIC ": fps %u\n", fps);
    if (source && *source) {
        const char *s;
        fputs("# ", out);
        for (s = source; *s; s++)
            fputc(*s == '\n' || *s == '\r' ? ' ' : *s, out);
        fputc('\n', out);
    }
    fputs("# frame", out);
    for (j = 0; j < FIT_NUM_VALUES; j++)
        fprintf(out, " %s", fit_value_name(j));
    fputs("   (PEPs before coupling, played with the couplings on)\n", out);
    return ferror(out) ? -1 : 0;
}

/* q/16384 with 5 decimals, the shortest form: "0", "1", "-1", ".5", "-.12345". */
static void put_value(FILE *out, pepfap_q14_t q)
{
    long a = q < 0 ? -(long)q : (long)q;
    long d = (a * 100000L + 8192L) / 16384L; /* 1e-5 units, rounded half up */
    char digits[8];
    int k;
    if (q < 0)
        fputc('-', out);
    if (d >= 100000L) {
        fputc('1', out);
        return;
    }
    if (d == 0) {
        fputc('0', out);
        return;
    }
    snprintf(digits, sizeof digits, "%05ld", d);
    for (k = 4; k > 0 && digits[k] == '0'; k--)
        digits[k] = '\0';
    fprintf(out, ".%s", digits);
}

int peptrack_write_frame(FILE *out, const pepfap_pep_frame_t *pep)
{
    unsigned j;
    fputs("frame", out);
    for (j = 0; j < FIT_NUM_VALUES; j++) {
        fputc(' ', out);
        put_value(out, fit_get(pep, j));
    }
    fputc('\n', out);
    return ferror(out) ? -1 : 0;
}
