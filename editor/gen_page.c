/* SPDX-License-Identifier: Zlib */
/*
 * Build-time generator of the editor page: fills the template's placeholders with the CSS, the
 * JavaScript and the WebAssembly module (as base64), writes the page, and writes the same bytes
 * as a C array for tools/pepfap/cmd_editor.c.
 *
 *   gen_page PAGE.html STYLE.css SCRIPT.js MODULE.wasm OUT.html OUT.h [FACE3D.js FACE3D.wasm]
 *
 * Placeholders (each exactly once in the template): @@CSS@@, @@JS@@, @@WASM_BASE64@@, and, when
 * the 3-D face's script and module are given (face3d/), @@FACE3D_JS@@ and @@FACE3D_WASM_BASE64@@
 * (without them these two become empty: the page then shows the 2-D face only).
 * An empty module is allowed (failed wasm build): the page then reports it.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    unsigned char *data;
    size_t len;
} blob_t;

static void die(const char *what, const char *path)
{
    fprintf(stderr, "gen_page: %s: %s\n", what, path);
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
    static const char *const keys[] = {"@@CSS@@", "@@JS@@", "@@WASM_BASE64@@", "@@FACE3D_JS@@", "@@FACE3D_WASM_BASE64@@"};
    enum { NKEYS = 5 };
    blob_t page, parts[NKEYS], out = {NULL, 0};
    int has_wasm;
    size_t cap = 0, i, k;
    const unsigned char *p;
    FILE *f;
    if (argc != 7 && argc != 9) {
        fprintf(stderr, "usage: gen_page PAGE.html STYLE.css SCRIPT.js MODULE.wasm OUT.html OUT.h [FACE3D.js FACE3D.wasm]\n");
        return 2;
    }
    page = slurp(argv[1]);
    parts[0] = slurp(argv[2]);
    parts[1] = slurp(argv[3]);
    {
        blob_t wasm = slurp(argv[4]);
        has_wasm = wasm.len > 0;
        parts[2] = base64(&wasm);
        free(wasm.data);
    }
    if (argc == 9) {
        blob_t wasm = slurp(argv[8]);
        parts[3] = slurp(argv[7]);
        parts[4] = base64(&wasm);
        free(wasm.data);
    } else {
        parts[3].data = parts[4].data = NULL;
        parts[3].len = parts[4].len = 0;
    }
    for (k = 0; k < NKEYS; k++) {
        const char *first = strstr((const char *)page.data, keys[k]);
        if (!first || strstr(first + 1, keys[k]))
            die("placeholder missing or repeated in the template", keys[k]);
    }
    /* Replace placeholders in one pass over the template. */
    for (p = page.data; *p;) {
        int hit = 0;
        for (k = 0; k < NKEYS && !hit; k++) {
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

    f = fopen(argv[5], "wb");
    if (!f || fwrite(out.data, 1, out.len, f) != out.len || fclose(f) != 0)
        die("cannot write", argv[5]);

    f = fopen(argv[6], "w");
    if (!f)
        die("cannot write", argv[6]);
    fprintf(f, "/* Generated by editor/gen_page.c from %s, %s, %s, %s: do not edit. */\n",
            argv[1], argv[2], argv[3], argv[4]);
    fprintf(f, "static const int editor_page_has_wasm = %d;\n", has_wasm);
    fprintf(f, "static const size_t editor_page_len = %zu;\n", out.len);
    fprintf(f, "static const unsigned char editor_page[%zu] = {\n", out.len + 1);
    for (i = 0; i < out.len; i++)
        fprintf(f, "%u,%s", out.data[i], i % 24 == 23 ? "\n" : "");
    fprintf(f, "0};\n");
    if (fclose(f) != 0)
        die("cannot write", argv[6]);
    return 0;
}
