/* SPDX-License-Identifier: Zlib */
/* `say "TEXT"` -> `visemes ...` lines (sayscript.h). */
#include "sayscript.h"

#include <stdlib.h>
#include <string.h>

#include "script.h"
#include "speech.h"

typedef struct {
    char *s;
    size_t n, cap;
    int failed;
} buf_t;

static void put(buf_t *b, const char *s, size_t n)
{
    if (b->failed)
        return;
    if (b->n + n + 1 > b->cap) {
        size_t cap = (b->n + n + 1) * 2;
        char *p = realloc(b->s, cap);
        if (!p) {
            b->failed = 1;
            return;
        }
        b->s = p;
        b->cap = cap;
    }
    memcpy(b->s + b->n, s, n);
    b->n += n;
    b->s[b->n] = '\0';
}

/* The text of a say line ("say", spaces, a double-quoted text, optional comment): *text, *len.
 * 1 if the line is a say line (0 otherwise), -1 if it is one but malformed. */
static int say_line(const char *line, size_t n, const char **text, size_t *len)
{
    size_t i = 0, j;
    while (i < n && (line[i] == ' ' || line[i] == '\t'))
        i++;
    if (n - i < 3 || strncmp(line + i, "say", 3) != 0 || (n - i > 3 && line[i + 3] != ' ' && line[i + 3] != '\t' &&
                                                           line[i + 3] != '\r'))
        return 0;
    i += 3;
    while (i < n && (line[i] == ' ' || line[i] == '\t'))
        i++;
    if (i >= n || line[i] != '"')
        return -1;
    for (j = i + 1; j < n && line[j] != '"'; j++)
        ;
    if (j >= n || j == i + 1)
        return -1;
    *text = line + i + 1;
    *len = j - i - 1;
    for (j++; j < n && (line[j] == ' ' || line[j] == '\t' || line[j] == '\r'); j++)
        ;
    return j == n || line[j] == '#' ? 1 : -1;
}

int sayscript_has_say(const char *script)
{
    const char *p = script, *t;
    size_t len;
    while (*p) {
        const char *e = strchr(p, '\n');
        size_t n = e ? (size_t)(e - p) : strlen(p);
        if (say_line(p, n, &t, &len) != 0)
            return 1;
        p += n + (e ? 1u : 0u);
    }
    return 0;
}

/* Appends the keys as visemes lines. */
static void put_track(buf_t *b, const pepfap_viseme_key_t *k, size_t n)
{
    size_t a = 0;
    char line[SCRIPT_LINE_MAX + 1], item[24];
    while (a + 1u < n || a == 0u) {
        size_t i = a, len;
        uint32_t t0 = k[a].start_ms;
        len = (size_t)snprintf(line, sizeof line, "visemes");
        for (; i < n && i - a < SCRIPT_VISEMES_MAX; i++) {
            size_t m = (size_t)snprintf(item, sizeof item, " %u:%lu", (unsigned)k[i].viseme,
                                        (unsigned long)(k[i].start_ms - t0));
            if (len + m > SCRIPT_LINE_MAX)
                break;
            memcpy(line + len, item, m + 1);
            len += m;
        }
        put(b, line, len);
        put(b, "\n", 1);
        if (i >= n)
            break;
        a = i - 1u; /* the next line starts with this line's last key, at 0 */
    }
}

char *sayscript_expand(const char *script, unsigned fps, const char *prog, const char *name, FILE *diag)
{
    buf_t b = {NULL, 0, 0, 0};
    const char *p = script;
    unsigned line = 0;
    put(&b, "", 0);
    while (*p && !b.failed) {
        const char *e = strchr(p, '\n'), *t;
        size_t n = e ? (size_t)(e - p) : strlen(p), len;
        int r = say_line(p, n, &t, &len);
        line++;
        if (r < 0) {
            if (diag)
                fprintf(diag, "%s: %s:%u: say needs a text in double quotes: say \"TEXT\"\n", prog, name, line);
            free(b.s);
            return NULL;
        }
        if (r == 0) {
            put(&b, p, n);
            put(&b, "\n", 1);
        } else {
            char *text = malloc(len + 1);
            speech_t sp;
            pepfap_viseme_key_t *keys;
            size_t nk;
            if (!text) {
                b.failed = 1;
                break;
            }
            memcpy(text, t, len);
            text[len] = '\0';
            if (speech_synth(text, NULL, prog, diag, &sp) != 0) {
                free(text);
                free(b.s);
                return NULL;
            }
            keys = calloc(sp.count + 2u, sizeof *keys);
            if (!keys) {
                free(text);
                speech_free(&sp);
                b.failed = 1;
                break;
            }
            nk = speech_track(&sp, fps, keys, sp.count + 2u);
            put(&b, "# say \"", 7); /* a comment is a script line too: at most 160 characters */
            put(&b, text, len > 140u ? 140u : len);
            put(&b, len > 140u ? "...\"\n" : "\"\n", len > 140u ? 5u : 2u);
            put_track(&b, keys, nk);
            free(keys);
            free(text);
            speech_free(&sp);
        }
        p += n + (e ? 1u : 0u);
    }
    if (b.failed) {
        if (diag)
            fprintf(diag, "%s: out of memory\n", prog);
        free(b.s);
        return NULL;
    }
    return b.s;
}
