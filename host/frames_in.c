/* SPDX-License-Identifier: Zlib */
/* Loading any input as FAP frames: see frames_in.h. */
#include "frames_in.h"
#include "outfile.h"

#include <errno.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "pepfap.h"

static unsigned char *read_all(const char *path, const frames_in_opts_t *o, size_t *len)
{
    FILE *in = strcmp(path, "-") == 0 ? stdin : fopen(path, "rb");
    unsigned char *buf = NULL;
    size_t cap = 0, n = 0;
    if (!in) {
        if (o->diag)
            fprintf(o->diag, "%s: %s: cannot open: %s\n", o->cmd, path, strerror(errno));
        return NULL;
    }
    for (;;) {
        size_t got;
        if (n == cap) {
            unsigned char *bigger = realloc(buf, cap ? 2 * cap : 65536);
            if (!bigger) {
                if (o->diag)
                    fprintf(o->diag, "%s: %s: out of memory\n", o->cmd, path);
                free(buf);
                buf = NULL;
                break;
            }
            buf = bigger;
            cap = cap ? 2 * cap : 65536;
        }
        errno = 0;
        got = fread(buf + n, 1, cap - n, in);
        n += got;
        if (got == 0) {
            if (ferror(in)) {
                if (o->diag)
                    fprintf(o->diag, "%s: %s: read error: %s\n", o->cmd, in == stdin ? "<stdin>" : path,
                            input_errstr(in, errno));
                free(buf);
                buf = NULL;
            }
            break;
        }
    }
    if (in != stdin)
        fclose(in);
    *len = n;
    return buf;
}

static int is_fba(const unsigned char *d, size_t len)
{
    return len >= 4 && d[0] == 0 && d[1] == 0 && d[2] == 1 && (d[3] == 0xBA || d[3] == 0x01);
}

static int decode_all(const char *name, const unsigned char *data, size_t len, frames_in_opts_t *o,
                      fapfile_t *out)
{
    static uint8_t inbuf[4096];
    pepfap_fba_dec_config_t cfg;
    pepfap_fba_dec_t *dec = malloc(sizeof *dec);
    uint16_t *models = malloc(PEPFAP_FBADEC_MODEL_WORDS_MAX * sizeof *models);
    pepfap_fap_frame_t frame;
    pepfap_fba_dec_info_t info;
    size_t off = 0, cap = 0;
    int finished = 0, r = -1, have_rate = 0;

    if (!dec || !models)
        goto oom;
    memset(&cfg, 0, sizeof cfg);
    cfg.buf = inbuf;
    cfg.buf_size = (uint16_t)sizeof inbuf;
    cfg.model_mem = models;
    cfg.model_words = (uint32_t)PEPFAP_FBADEC_MODEL_WORDS_MAX;
    if (pepfap_fba_dec_init(dec, &cfg) != PEPFAP_OK) {
        if (o->diag)
            fprintf(o->diag, "%s: %s: decoder init failed\n", o->cmd, name);
        goto done;
    }
    out->frame_rate = 25.0;
    for (;;) {
        pepfap_err_t e = pepfap_fba_dec_poll(dec, &frame, &info);
        if (e == PEPFAP_FRAME) {
            if (!have_rate) {
                out->frame_rate = (double)info.fps_milli / 1000.0;
                have_rate = 1;
            }
            if (out->count == cap) {
                size_t ncap = cap ? 2 * cap : 256;
                pepfap_fap_frame_t *bigger = realloc(out->frames, ncap * sizeof *bigger);
                if (!bigger)
                    goto oom;
                out->frames = bigger;
                cap = ncap;
            }
            /* The decoder holds an uncoded FAP at its last value: flag it, so that the frame
             * reads as what a receiver shows. */
            if (out->count > 0) {
                unsigned b;
                for (b = 0; b < PEPFAP_MASK_BYTES; b++)
                    frame.mask[b] |= out->frames[out->count - 1].mask[b];
            }
            out->frames[out->count++] = frame;
        } else if (e < 0) {
            o->dropped++;
        } else if (e == PEPFAP_END) {
            if (finished && off == len)
                break;
        } else if (off < len) { /* PEPFAP_NEED_INPUT */
            size_t used = 0;
            if (pepfap_fba_dec_feed(dec, data + off, len - off, &used) != PEPFAP_OK || used == 0) {
                if (o->diag)
                    fprintf(o->diag, "%s: %s: the decoder takes no more input\n", o->cmd, name);
                goto done;
            }
            off += used;
        } else if (!finished) {
            (void)pepfap_fba_dec_finish(dec);
            finished = 1;
        } else {
            break;
        }
    }
    out->records = out->count;
    out->header_count = (long)out->count;
    snprintf(out->name, sizeof out->name, "%s", "fba_stream");
    r = 0;
    goto done;
oom:
    if (o->diag)
        fprintf(o->diag, "%s: %s: out of memory\n", o->cmd, name);
done:
    free(dec);
    free(models);
    return r;
}

int frames_in_load(const char *path, frames_in_opts_t *o, fapfile_t *out)
{
    const char *name = strcmp(path, "-") == 0 ? "<stdin>" : path;
    unsigned char *data;
    size_t len = 0;
    int r;
    memset(out, 0, sizeof *out);
    o->dropped = 0;
    o->is_stream = 0;
    data = read_all(path, o, &len);
    if (!data)
        return -1;
    if (len == 0) {
        if (o->diag)
            fprintf(o->diag, "%s: %s: empty input (not a .fap file, PEP track or FBA stream)\n", o->cmd, name);
        free(data);
        return -1;
    }
    if (is_fba(data, len)) {
        o->is_stream = 1;
        r = decode_all(name, data, len, o, out);
    } else {
        fapfile_read_opts_t ro;
        FILE *mem = fmemopen(data, len, "r");
        fapfile_read_opts_default(&ro);
        ro.unflagged = o->hold ? FAPFILE_UNFLAGGED_HOLD : FAPFILE_UNFLAGGED_ZERO;
        ro.clamp = 0;
        ro.diag = o->diag;
        ro.name = name;
        r = mem ? fapfile_read(mem, &ro, out) : -1;
        if (mem)
            fclose(mem);
    }
    free(data);
    if (r == 0 && out->count == 0) {
        if (o->diag)
            fprintf(o->diag, "%s: %s: no frames%s\n", o->cmd, name, o->dropped ? " (every frame was dropped)" : "");
        fapfile_free(out);
        return -1;
    }
    if (r != 0)
        fapfile_free(out);
    return r;
}
