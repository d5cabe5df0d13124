/* SPDX-License-Identifier: Zlib */
/* ASCII .fap reader (lenient, spec A.5) and writer (strict, spec A.3). See fapfile.h. */
#include "fapfile.h"
#include "fbaio.h"
#include "peptrack.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

/* ---- FAP limits ------------------------------------------------------------------------------
 * The core library's saturation limits: +-(default intra range x QP), min 0 for the
 * unidirectional FAPs (open_jaw, thrust_jaw, lift cheeks, tongue_roll). */
static void fap_limits(unsigned n, int32_t *min, int32_t *max)
{
    if (pepfap_fap_limits(n, min, max) != PEPFAP_OK) {
        *min = 0; /* n is always 3..68 here, so this does not happen */
        *max = 0;
    }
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
            fprintf(out, " %ld", (long)frame->value[n - 1u]) < 0)
            return -1;
    }
    if (fputc('\n', out) == EOF)
        return -1;
    return ferror(out) ? -1 : 0;
}

/* Xface's adjustFAPs pairs (spec A.6): inner lip FAP, outer lip FAP, 1 if the fill goes both ways. */
static const uint8_t lip_pairs[10][3] = {{4, 51, 1}, {5, 52, 1}, {6, 53, 1}, {7, 54, 1}, {8, 55, 1},
                                          {9, 56, 1}, {10, 57, 1}, {11, 58, 1}, {12, 59, 0}, {13, 60, 0}};

/* The zero member `to` that Xface would fill from `from`: written as +-1, flagged. */
static unsigned guard_one(pepfap_fap_frame_t *f, unsigned to, unsigned from)
{
    int32_t src = f->value[from - 1u];
    if (f->value[to - 1u] != 0 || src == 0)
        return 0;
    pepfap_fap_set(f, to, src < 0 ? -1 : 1);
    return 1;
}

int fapfile_xface_lip_fap(unsigned n)
{
    unsigned k;
    for (k = 0; k < 10u; k++)
        if (lip_pairs[k][0] == n || lip_pairs[k][1] == n)
            return 1;
    return 0;
}

unsigned fapfile_guard_lip_pairs(pepfap_fap_frame_t *frame)
{
    unsigned k, n = 0;
    if (!frame)
        return 0;
    for (k = 0; k < 10u; k++) {
        n += guard_one(frame, lip_pairs[k][1], lip_pairs[k][0]);
        if (lip_pairs[k][2])
            n += guard_one(frame, lip_pairs[k][0], lip_pairs[k][1]);
    }
    return n;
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

/* The reader works on the whole input in memory: lines are spans of that buffer, tokens are spans
 * of a line, and numbers are parsed from a bounded copy of one token (the buffer may hold any
 * byte, NUL included). */

#define READ_MAX_BYTES (256ul * 1024ul * 1024ul) /* refuse larger inputs */
#define TOKEN_MAX 63                             /* longest numeric token accepted */
#define WARNINGS_SHOWN 50                        /* later warnings are counted, not printed */

typedef struct {
    const char *p;
    size_t len;
} span_t;

typedef struct {
    const fapfile_read_opts_t *opts;
    const char *name;
    unsigned warnings;
    const char *buf; /* whole input */
    size_t size;
    size_t pos;      /* start of the next physical line */
    unsigned long line; /* number of the line last returned (1-based) */
    /* Clamped low-level values, summarised per FAP at the end (one warning per FAP, not one per
     * value: the Xface samples have dozens of slightly negative lift_cheek values). */
    unsigned long clamped[PEPFAP_NUM_FAPS + 1];
    unsigned long clamped_line[PEPFAP_NUM_FAPS + 1];
    char clamped_first[PEPFAP_NUM_FAPS + 1][TOKEN_MAX + 1];
} reader_t;

static void report(reader_t *r, unsigned long line, const char *kind, const char *fmt, va_list ap)
{
    if (!r->opts->diag)
        return;
    if (line)
        fprintf(r->opts->diag, "%s:%lu: %s: ", r->name, line, kind);
    else
        fprintf(r->opts->diag, "%s: %s: ", r->name, kind);
    vfprintf(r->opts->diag, fmt, ap);
    fputc('\n', r->opts->diag);
}

#if defined(__GNUC__) || defined(__clang__)
#define PRINTF_LIKE(f, a) __attribute__((format(printf, f, a)))
#else
#define PRINTF_LIKE(f, a)
#endif

static void warn(reader_t *r, unsigned long line, const char *fmt, ...) PRINTF_LIKE(3, 4);
static void fail(reader_t *r, unsigned long line, const char *fmt, ...) PRINTF_LIKE(3, 4);

static void warn(reader_t *r, unsigned long line, const char *fmt, ...)
{
    va_list ap;
    r->warnings++;
    if (r->warnings > WARNINGS_SHOWN)
        return;
    va_start(ap, fmt);
    report(r, line, "warning", fmt, ap);
    va_end(ap);
    if (r->warnings == WARNINGS_SHOWN && r->opts->diag)
        fprintf(r->opts->diag, "%s: note: further warnings are counted but not shown\n", r->name);
}

static void fail(reader_t *r, unsigned long line, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    report(r, line, "error", fmt, ap);
    va_end(ap);
}

/* Whole stream into one heap buffer. */
static int slurp(FILE *in, reader_t *r, char **buf, size_t *size)
{
    int err;
    *buf = (char *)fbaio_read_file(in, READ_MAX_BYTES, size, &err);
    if (*buf)
        return 0;
    if (err == EFBIG)
        fail(r, 0, "input larger than %lu bytes", READ_MAX_BYTES);
    else if (err == ENOMEM)
        fail(r, 0, "out of memory");
    else /* the errno text: "Is a directory", and a closed stdin said as such */
        fail(r, 0, "read error: %s", err == EBADF && in == stdin ? "stdin is closed" : strerror(err));
    return -1;
}

static int is_blank(char c)
{
    return c == ' ' || c == '\t' || c == '\v' || c == '\f';
}

/* Next physical line (LF, CRLF or lone CR ends it). 0 at end of input. */
static int next_physical_line(reader_t *r, span_t *line)
{
    size_t start = r->pos, end = r->pos;
    if (start >= r->size)
        return 0;
    while (end < r->size && r->buf[end] != '\n' && r->buf[end] != '\r')
        end++;
    line->p = r->buf + start;
    line->len = end - start;
    if (end < r->size && r->buf[end] == '\r' && end + 1 < r->size && r->buf[end + 1] == '\n')
        end++;
    r->pos = end < r->size ? end + 1 : end;
    r->line++;
    return 1;
}

/* Next line that is neither blank nor a '#' comment. 0 at end of input. */
static int next_line(reader_t *r, span_t *line)
{
    while (next_physical_line(r, line)) {
        size_t i = 0;
        while (i < line->len && is_blank(line->p[i]))
            i++;
        if (i < line->len && line->p[i] != '#')
            return 1;
    }
    return 0;
}

/* Next whitespace-separated token of *rest (consumed from it). 0 if none is left. */
static int next_token(span_t *rest, span_t *tok)
{
    size_t i = 0, j;
    while (i < rest->len && is_blank(rest->p[i]))
        i++;
    if (i == rest->len)
        return 0;
    j = i;
    while (j < rest->len && !is_blank(rest->p[j]))
        j++;
    tok->p = rest->p + i;
    tok->len = j - i;
    rest->p += j;
    rest->len -= j;
    return 1;
}

static size_t count_tokens(span_t s)
{
    span_t t;
    size_t n = 0;
    while (next_token(&s, &t))
        n++;
    return n;
}

/* The token as a C string for messages and strto*: cut to TOKEN_MAX bytes, 0 if it was longer. */
static int token_text(span_t tok, char text[TOKEN_MAX + 1])
{
    size_t n = tok.len < TOKEN_MAX ? tok.len : TOKEN_MAX;
    memcpy(text, tok.p, n);
    text[n] = '\0';
    return tok.len <= TOKEN_MAX && memchr(tok.p, '\0', tok.len) == NULL;
}

/* A decimal integer (optional sign); 0 on failure. */
static int parse_long(span_t tok, long *v)
{
    char text[TOKEN_MAX + 1], *end;
    if (!token_text(tok, text))
        return 0;
    errno = 0;
    *v = strtol(text, &end, 10);
    return end != text && *end == '\0' && errno == 0;
}

/* Any strtod number (integers, decimals, exponents); 0 on failure. NaN and inf pass: the caller
 * rejects them with its own message. */
static int parse_double(span_t tok, double *v)
{
    char text[TOKEN_MAX + 1], *end;
    if (!token_text(tok, text))
        return 0;
    *v = strtod(text, &end);
    return end != text && *end == '\0';
}

/* A quoted, bounded form of a token for messages. */
static const char *shown(span_t tok, char text[TOKEN_MAX + 1])
{
    size_t i, n = tok.len < TOKEN_MAX ? tok.len : TOKEN_MAX;
    for (i = 0; i < n; i++) {
        unsigned char c = (unsigned char)tok.p[i];
        text[i] = (c < ' ' || c > '~') ? '?' : (char)c;
    }
    text[n] = '\0';
    if (tok.len > TOKEN_MAX && n >= 3)
        memcpy(text + n - 3, "...", 3);
    return text;
}

static int parse_header(reader_t *r, span_t line, fapfile_t *out)
{
    span_t rest = line, tok, first, rate, count, name;
    size_t ntok = count_tokens(line), i;
    char text[TOKEN_MAX + 1];
    double version;
    long n;

    if (ntok < 4) {
        fail(r, r->line, "header has %zu fields; expected 'version name frame_rate frame_count'",
             ntok);
        return -1;
    }
    next_token(&rest, &first);
    if (!parse_double(first, &version) || !isfinite(version)) {
        fail(r, r->line, "header version '%s' is not a number", shown(first, text));
        return -1;
    }
    if (fabs(version - 2.0) > 1e-9 && fabs(version - 2.1) > 1e-9 && fabs(version - 2.2) > 1e-9)
        warn(r, r->line, "unknown .fap version '%s' (2.0, 2.1, 2.2 are known); reading on",
             shown(first, text));
    name = rest; /* from after the version to the frame rate */
    for (i = 1; i < ntok - 2; i++)
        next_token(&rest, &tok);
    next_token(&rest, &rate);
    next_token(&rest, &count);
    name.len = (size_t)(rate.p - name.p);
    while (name.len && is_blank(name.p[0])) {
        name.p++;
        name.len--;
    }
    while (name.len && is_blank(name.p[name.len - 1]))
        name.len--;
    if (name.len >= sizeof out->name) {
        warn(r, r->line, "name of %zu bytes cut to %zu", name.len, sizeof out->name - 1);
        name.len = sizeof out->name - 1;
    }
    memcpy(out->name, name.p, name.len);
    out->name[name.len] = '\0';

    if (!parse_double(rate, &out->frame_rate) || !isfinite(out->frame_rate) ||
        out->frame_rate <= 0.0) {
        fail(r, r->line, "header frame rate '%s' is not a positive number", shown(rate, text));
        return -1;
    }
    if (!parse_long(count, &n) || n < 0) {
        fail(r, r->line, "header frame count '%s' is not a non-negative integer",
             shown(count, text));
        return -1;
    }
    out->header_count = n;
    return 0;
}

/* Mask line -> flags[1..68] (0/1). 69 tokens: the 69th (Greta's spare slot) is ignored. */
static int parse_mask(reader_t *r, span_t line, unsigned char flags[PEPFAP_NUM_FAPS + 1])
{
    size_t ntok = count_tokens(line);
    span_t tok;
    unsigned n;
    char text[TOKEN_MAX + 1];

    if (ntok != 68 && ntok != 69) {
        fail(r, r->line, "mask line has %zu tokens; expected 68 (or 69)", ntok);
        return -1;
    }
    for (n = 1; n <= PEPFAP_NUM_FAPS; n++) {
        long v;
        next_token(&line, &tok);
        if (!parse_long(tok, &v) || (v != 0 && v != 1)) {
            fail(r, r->line, "mask token %u (FAP %u) is '%s', not 0 or 1", n, n,
                 shown(tok, text));
            return -1;
        }
        flags[n] = (unsigned char)v;
    }
    return 0;
}

/* One FAP 1/2 sub-value, an integer in lo..hi (floats are rounded; outside: clamped, warned). */
static int parse_small(reader_t *r, span_t tok, const char *what, long lo, long hi, uint8_t *out)
{
    char text[TOKEN_MAX + 1];
    double d;
    if (!parse_double(tok, &d) || !isfinite(d)) {
        fail(r, r->line, "%s '%s' is not a finite number", what, shown(tok, text));
        return -1;
    }
    d = round(d);
    if (d < (double)lo || d > (double)hi) {
        warn(r, r->line, "%s %s outside %ld..%ld, clamped", what, shown(tok, text), lo, hi);
        d = d < (double)lo ? (double)lo : (double)hi;
    }
    *out = (uint8_t)(long)d;
    return 0;
}

static int parse_viseme(reader_t *r, span_t *rest, int single, pepfap_viseme_t *v)
{
    static const char *const what[4] = {"viseme_select1", "viseme_select2", "viseme_blend",
                                        "viseme_def"};
    static const long hi[4] = {14, 14, 63, 1};
    uint8_t *field[4];
    span_t tok;
    int i;
    field[0] = &v->select1;
    field[1] = &v->select2;
    field[2] = &v->blend;
    field[3] = &v->def;
    for (i = 0; i < (single ? 1 : 4); i++) {
        next_token(rest, &tok);
        if (parse_small(r, tok, what[i], 0, hi[i], field[i]) != 0)
            return -1;
    }
    return 0;
}

static int parse_expression(reader_t *r, span_t *rest, int single, pepfap_expression_t *e)
{
    static const char *const what[6] = {"expression_select1", "expression_intensity1",
                                        "expression_select2", "expression_intensity2",
                                        "init_face", "expression_def"};
    static const long hi[6] = {6, 63, 6, 63, 1, 1};
    uint8_t *field[6];
    span_t tok;
    int i;
    field[0] = &e->select1;
    field[1] = &e->intensity1;
    field[2] = &e->select2;
    field[3] = &e->intensity2;
    field[4] = &e->init_face;
    field[5] = &e->def;
    for (i = 0; i < (single ? 1 : 6); i++) {
        next_token(rest, &tok);
        if (parse_small(r, tok, what[i], 0, hi[i], field[i]) != 0)
            return -1;
    }
    return 0;
}

/* One low-level FAP value: rounded to nearest, ties away from zero (C99 round()). */
static int parse_fap_value(reader_t *r, span_t tok, unsigned n, int32_t *out)
{
    char text[TOKEN_MAX + 1];
    double d;
    if (!parse_double(tok, &d)) {
        fail(r, r->line, "FAP %u value '%s' is not a number", n, shown(tok, text));
        return -1;
    }
    if (!isfinite(d)) {
        fail(r, r->line, "FAP %u value '%s' is not finite", n, shown(tok, text));
        return -1;
    }
    d = round(d);
    if (d < -2147483647.0 || d > 2147483647.0) { /* no FAP means that: an error, clamping or not */
        fail(r, r->line, "FAP %u value '%s' does not fit 32 bits", n, shown(tok, text));
        return -1;
    }
    if (r->opts->clamp) {
        int32_t lo, hi;
        fap_limits(n, &lo, &hi);
        if (d < (double)lo || d > (double)hi) {
            if (r->clamped[n]++ == 0) {
                r->clamped_line[n] = r->line;
                shown(tok, r->clamped_first[n]);
            }
            d = d < (double)lo ? (double)lo : (double)hi;
        }
    }
    *out = (int32_t)d;
    return 0;
}

/* Value line of one record, with the flags of its mask line. */
static int parse_values(reader_t *r, span_t line, const unsigned char flags[PEPFAP_NUM_FAPS + 1],
                        long *frame_number, pepfap_fap_frame_t *rec)
{
    span_t rest = line, tok;
    size_t c = count_tokens(line) - 1u, low = 0, standard, single;
    unsigned n;
    char text[TOKEN_MAX + 1];
    int greta;

    next_token(&rest, &tok);
    if (!parse_long(tok, frame_number) || *frame_number < 0) {
        fail(r, r->line, "frame number '%s' is not a non-negative integer", shown(tok, text));
        return -1;
    }
    if (*frame_number > FAPFILE_MAX_FRAME_NUMBER) {
        fail(r, r->line, "frame number %ld is above the limit %ld", *frame_number,
             FAPFILE_MAX_FRAME_NUMBER);
        return -1;
    }
    for (n = 3; n <= PEPFAP_NUM_FAPS; n++)
        low += flags[n];
    standard = low + 4u * flags[1] + 6u * flags[2];
    single = low + flags[1] + flags[2];
    if (c != standard && c != single) {
        if (standard == single)
            fail(r, r->line, "value line has %zu values after the frame number; its mask flags "
                 "%zu FAPs", c, low);
        else
            fail(r, r->line, "value line has %zu values after the frame number; its mask expects "
                 "%zu (FAP 1 as 4 and FAP 2 as 6 values) or %zu (one value each)", c, standard,
                 single);
        return -1;
    }
    greta = c != standard;
    pepfap_fap_clear(rec);
    for (n = 1; n <= PEPFAP_NUM_FAPS; n++) {
        if (!flags[n])
            continue;
        if (n == 1) {
            if (parse_viseme(r, &rest, greta, &rec->viseme) != 0)
                return -1;
            pepfap_fap_set(rec, 1, 0);
        } else if (n == 2) {
            if (parse_expression(r, &rest, greta, &rec->expression) != 0)
                return -1;
            pepfap_fap_set(rec, 2, 0);
        } else {
            int32_t v;
            next_token(&rest, &tok);
            if (parse_fap_value(r, tok, n, &v) != 0)
                return -1;
            pepfap_fap_set(rec, n, v);
        }
    }
    return 0;
}

/* Frames and the line of the record that filled each (0: none), grown as numbers come in. */
typedef struct {
    pepfap_fap_frame_t *frames;
    unsigned long *line_of;
    size_t cap;
    size_t count;
} frame_store_t;

static int store_reserve(reader_t *r, frame_store_t *s, size_t need)
{
    size_t ncap;
    pepfap_fap_frame_t *nf;
    unsigned long *nl;
    if (need <= s->cap)
        return 0;
    ncap = s->cap ? s->cap : 64u;
    while (ncap < need)
        ncap *= 2u;
    nf = realloc(s->frames, ncap * sizeof *nf);
    if (nf)
        s->frames = nf;
    nl = realloc(s->line_of, ncap * sizeof *nl);
    if (nl)
        s->line_of = nl;
    if (!nf || !nl) {
        fail(r, r->line, "out of memory");
        return -1;
    }
    memset(s->frames + s->cap, 0, (ncap - s->cap) * sizeof *nf);
    memset(s->line_of + s->cap, 0, (ncap - s->cap) * sizeof *nl);
    s->cap = ncap;
    return 0;
}

static int read_records(reader_t *r, fapfile_t *out, frame_store_t *s)
{
    unsigned char flags[PEPFAP_NUM_FAPS + 1];
    span_t line;
    pepfap_fap_frame_t rec;

    while (next_line(r, &line)) {
        unsigned long mask_line = r->line;
        long fn;
        size_t k;
        if (parse_mask(r, line, flags) != 0)
            return -1;
        if (!next_line(r, &line)) {
            fail(r, mask_line, "mask line without a value line at the end of the file");
            return -1;
        }
        if (parse_values(r, line, flags, &fn, &rec) != 0)
            return -1;
        k = (size_t)fn;
        if (store_reserve(r, s, k + 1u) != 0)
            return -1;
        if (s->line_of[k])
            warn(r, r->line, "frame %ld was already given at line %lu; this record replaces it",
                 fn, s->line_of[k]);
        s->frames[k] = rec;
        s->line_of[k] = r->line;
        if (k + 1u > s->count)
            s->count = k + 1u;
        out->records++;
    }
    return 0;
}

/* Gaps, header count, and the meaning of unflagged FAPs. */
static void finish(reader_t *r, fapfile_t *out, frame_store_t *s, unsigned long header_line)
{
    size_t k, gap_start = 0;
    int in_gap = 0;
    unsigned n;

    for (k = 0; k < s->count; k++) {
        if (!s->line_of[k]) {
            if (!in_gap)
                gap_start = k;
            in_gap = 1;
        } else if (in_gap) {
            if (gap_start + 1u == k)
                warn(r, s->line_of[k], "frame %zu has no record (it stays empty)", gap_start);
            else
                warn(r, s->line_of[k], "frames %zu..%zu have no record (they stay empty)",
                     gap_start, k - 1u);
            in_gap = 0;
        }
    }
    for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
        int32_t lo, hi;
        if (!r->clamped[n])
            continue;
        fap_limits(n, &lo, &hi);
        warn(r, r->clamped_line[n], "FAP %u: %lu value%s outside %ld..%ld clamped (first: %s)", n,
             r->clamped[n], r->clamped[n] == 1 ? "" : "s", (long)lo, (long)hi,
             r->clamped_first[n]);
    }
    /* Xface pre-allocates header_count frames and indexes them by frame number unchecked. */
    if (s->count == 0 && out->header_count != 0)
        warn(r, header_line, "header says %ld frames; the file has no records",
             out->header_count);
    else if ((unsigned long)out->header_count != out->records ||
             (unsigned long)out->header_count != s->count)
        warn(r, header_line, "header says %ld frames; the file has %zu records for frames 0..%zu",
             out->header_count, out->records, s->count - 1u);

    if (r->opts->unflagged == FAPFILE_UNFLAGGED_HOLD) {
        for (k = 1; k < s->count; k++) {
            pepfap_fap_frame_t *f = &s->frames[k];
            const pepfap_fap_frame_t *prev = &s->frames[k - 1u];
            if (!pepfap_fap_is_set(f, 1))
                f->viseme = prev->viseme;
            if (!pepfap_fap_is_set(f, 2))
                f->expression = prev->expression;
            for (n = 3; n <= PEPFAP_NUM_FAPS; n++)
                if (!pepfap_fap_is_set(f, n))
                    f->value[n - 1u] = prev->value[n - 1u];
        }
    }
    out->count = s->count;
    out->frames = s->count ? s->frames : NULL;
    if (!s->count)
        free(s->frames);
    s->frames = NULL;
}

int fapfile_read(FILE *in, const fapfile_read_opts_t *opts, fapfile_t *out)
{
    fapfile_read_opts_t defaults;
    reader_t r;
    frame_store_t store;
    char *buf = NULL;
    size_t size = 0;
    span_t line;
    unsigned long header_line;
    int rc = -1;

    if (!out)
        return -1;
    empty_file(out);
    if (!opts) {
        fapfile_read_opts_default(&defaults);
        opts = &defaults;
    }
    memset(&r, 0, sizeof r);
    memset(&store, 0, sizeof store);
    r.opts = opts;
    r.name = opts->name ? opts->name : "<input>";
    if (!in) {
        fail(&r, 0, "no input stream");
        return -1;
    }
    if (slurp(in, &r, &buf, &size) != 0)
        return -1;
    r.buf = buf;
    r.size = size;
    if (peptrack_is(buf, size)) { /* a PEP track (peptrack.h): played into FAP frames */
        rc = peptrack_read(buf, size, r.name, opts->diag, out, NULL);
        free(buf);
        return rc;
    }
    if (size >= 3 && memcmp(buf, "\xEF\xBB\xBF", 3) == 0) {
        warn(&r, 1, "UTF-8 byte-order mark skipped");
        r.pos = 3;
    }
    if (!next_line(&r, &line)) {
        fail(&r, r.line, "no header line (empty file)");
        goto done;
    }
    header_line = r.line;
    if (parse_header(&r, line, out) != 0 || read_records(&r, out, &store) != 0)
        goto done;
    finish(&r, out, &store, header_line);
    rc = 0;
done:
    free(buf);
    free(store.line_of);
    if (rc != 0) {
        free(store.frames);
        empty_file(out);
    }
    out->warnings = r.warnings;
    return rc;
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
    if (strcmp(path, "-") == 0) {
        if (!local.name)
            local.name = "<stdin>";
        return fapfile_read(stdin, &local, out);
    }
    if (!local.name)
        local.name = path;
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
