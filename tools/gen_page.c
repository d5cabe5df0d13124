/* SPDX-License-Identifier: Zlib */
/*
 * Build-time generator of the single-file pages the tool serves (the editor, `pepfap editor`,
 * mk/editor.mk; the live view, `pepfap view`, mk/view.mk): fills the template's @@KEY@@
 * placeholders with files, as text or as base64, writes the page and the same bytes as a C array
 * for tools/pepfap/cmd_editor.c / cmd_view.c.
 *
 *   gen_page NAME PAGE.html OUT.html OUT.h KEY=FILE|KEY=base64:FILE ...
 *
 * Each @@KEY@@ must appear exactly once in the template (an empty FILE fills it with nothing:
 * the pages then go without the 3-D face). The C array is NAME[] (NUL-terminated), with
 * NAME_len, and NAME_has_wasm = 1 when the file of the key WASM_BASE64 is not empty (a failed
 * wasm build leaves an empty module; the page says so).
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_PARTS 16

typedef struct {
    unsigned char *data;
    size_t len;
} blob_t;

static void die(const char *what, const char *arg)
{
    fprintf(stderr, "gen_page: %s: %s\n", what, arg);
    exit(1);
}

static blob_t slurp(const char *path)
{
    blob_t b = {NULL, 0};
    size_t cap = 0, got;
    FILE *f = fopen(path, "rb");
    if (!f)
        die("cannot open", path);
    do {
        if (b.len + 4096 > cap) {
            cap = cap ? cap * 2 : 65536;
            b.data = realloc(b.data, cap + 1);
            if (!b.data)
                die("out of memory reading", path);
        }
        got = fread(b.data + b.len, 1, cap - b.len, f);
        b.len += got;
    } while (got > 0);
    if (ferror(f))
        die("cannot read", path);
    fclose(f);
    b.data[b.len] = '\0';
    return b;
}

static void append(blob_t *out, size_t *cap, const void *p, size_t n)
{
    if (out->len + n + 1 > *cap) {
        while (out->len + n + 1 > *cap)
            *cap = *cap ? *cap * 2 : 65536;
        out->data = realloc(out->data, *cap);
        if (!out->data)
            die("out of memory", "page");
    }
    memcpy(out->data + out->len, p, n);
    out->len += n;
}

static blob_t base64(const blob_t *in)
{
    static const char abc[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    blob_t out = {malloc(in->len / 3 * 4 + 8), 0};
    size_t i;
    if (!out.data)
        die("out of memory", "base64");
    for (i = 0; i + 2 < in->len; i += 3) {
        unsigned long v = (unsigned long)in->data[i] << 16 | (unsigned long)in->data[i + 1] << 8 | in->data[i + 2];
        out.data[out.len++] = (unsigned char)abc[v >> 18 & 63];
        out.data[out.len++] = (unsigned char)abc[v >> 12 & 63];
        out.data[out.len++] = (unsigned char)abc[v >> 6 & 63];
        out.data[out.len++] = (unsigned char)abc[v & 63];
    }
    if (in->len - i == 1) {
        unsigned long v = (unsigned long)in->data[i] << 16;
        out.data[out.len++] = (unsigned char)abc[v >> 18 & 63];
        out.data[out.len++] = (unsigned char)abc[v >> 12 & 63];
        out.data[out.len++] = '=';
        out.data[out.len++] = '=';
    } else if (in->len - i == 2) {
        unsigned long v = (unsigned long)in->data[i] << 16 | (unsigned long)in->data[i + 1] << 8;
        out.data[out.len++] = (unsigned char)abc[v >> 18 & 63];
        out.data[out.len++] = (unsigned char)abc[v >> 12 & 63];
        out.data[out.len++] = (unsigned char)abc[v >> 6 & 63];
        out.data[out.len++] = '=';
    }
    return out;
}

int main(int argc, char **argv)
{
    char keys[MAX_PARTS][64];
    blob_t page, parts[MAX_PARTS], out = {NULL, 0};
    int nparts = 0, has_wasm = 0, k;
    size_t cap = 0, i;
    const unsigned char *p;
    FILE *f;
    const char *name;
    if (argc < 5 || argc - 5 > MAX_PARTS) {
        fprintf(stderr, "usage: gen_page NAME PAGE.html OUT.html OUT.h KEY=FILE|KEY=base64:FILE ...\n");
        return 2;
    }
    name = argv[1];
    argv++, argc--;
    page = slurp(argv[1]);
    for (k = 4; k < argc; k++, nparts++) {
        const char *eq = strchr(argv[k], '=');
        const char *path;
        if (!eq || eq == argv[k] || (size_t)(eq - argv[k]) > sizeof keys[0] - 5)
            die("bad KEY=FILE argument", argv[k]);
        snprintf(keys[nparts], sizeof keys[nparts], "@@%.*s@@", (int)(eq - argv[k]), argv[k]);
        path = eq + 1;
        if (strncmp(path, "base64:", 7) == 0) {
            blob_t raw = slurp(path + 7);
            if (strcmp(keys[nparts], "@@WASM_BASE64@@") == 0)
                has_wasm = raw.len > 0;
            parts[nparts] = base64(&raw);
            free(raw.data);
        } else
            parts[nparts] = slurp(path);
        {
            const char *first = strstr((const char *)page.data, keys[nparts]);
            if (!first || strstr(first + 1, keys[nparts]))
                die("placeholder missing or repeated in the template", keys[nparts]);
        }
    }
    for (p = page.data; *p;) {
        int hit = 0;
        for (k = 0; k < nparts && !hit; k++) {
            size_t n = strlen(keys[k]);
            if (strncmp((const char *)p, keys[k], n) == 0) {
                append(&out, &cap, parts[k].data, parts[k].len);
                p += n;
                hit = 1;
            }
        }
        if (!hit)
            append(&out, &cap, p++, 1);
    }
    f = fopen(argv[2], "wb");
    if (!f || fwrite(out.data, 1, out.len, f) != out.len || fclose(f) != 0)
        die("cannot write", argv[2]);
    f = fopen(argv[3], "w");
    if (!f)
        die("cannot write", argv[3]);
    fprintf(f, "/* Generated by tools/gen_page.c from %s: do not edit. */\n", argv[1]);
    fprintf(f, "static const int %s_has_wasm = %d;\n", name, has_wasm);
    fprintf(f, "static const size_t %s_len = %zu;\n", name, out.len);
    fprintf(f, "static const unsigned char %s[%zu] = {\n", name, out.len + 1);
    for (i = 0; i < out.len; i++)
        fprintf(f, "%u,%s", out.data[i], i % 24 == 23 ? "\n" : "");
    fprintf(f, "0};\n");
    if (fclose(f) != 0)
        die("cannot write", argv[3]);
    return 0;
}
