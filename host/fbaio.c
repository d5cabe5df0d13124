/* SPDX-License-Identifier: Zlib */
/* FBA stream input, the decoder loop written once: see fbaio.h. */
#include "fbaio.h"
#include "outfile.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

int fbaio_init(fbaio_t *io, uint8_t flags, size_t buf_size)
{
    pepfap_fba_dec_config_t cfg;
    memset(io, 0, sizeof *io);
    if (buf_size == 0 || buf_size > FBAIO_BUF_MAX)
        buf_size = buf_size ? FBAIO_BUF_MAX : FBAIO_BUF_DEFAULT;
    io->models = calloc(PEPFAP_FBADEC_MODEL_WORDS_MAX, sizeof *io->models);
    if (!io->models)
        return -1;
    memset(&cfg, 0, sizeof cfg);
    cfg.buf = io->buf;
    cfg.buf_size = (uint16_t)buf_size;
    cfg.flags = flags;
    cfg.model_mem = io->models;
    cfg.model_words = (uint32_t)PEPFAP_FBADEC_MODEL_WORDS_MAX;
    if (pepfap_fba_dec_init(&io->dec, &cfg) != PEPFAP_OK) {
        fbaio_free(io);
        return -1;
    }
    return 0;
}

void fbaio_free(fbaio_t *io)
{
    free(io->models);
    io->models = NULL;
}

void fbaio_push(fbaio_t *io, const void *data, size_t len)
{
    io->in = data;
    io->in_len = len;
    io->in_off = 0;
}

void fbaio_finish(fbaio_t *io)
{
    io->finished = 1; /* the decoder hears it once every pushed byte is in (fbaio_next) */
}

pepfap_err_t fbaio_next(fbaio_t *io, pepfap_fap_frame_t *frame, pepfap_fba_dec_info_t *info)
{
    pepfap_fba_dec_info_t spare;
    for (;;) {
        uint32_t ends = io->dec.core.stats.end_codes;
        size_t used = 0;
        pepfap_err_t r;
        if (io->done)
            return PEPFAP_NEED_INPUT;
        /* As much as the buffer takes first (the counters then say what was received). */
        if (io->in_off < io->in_len) {
            if (pepfap_fba_dec_feed(&io->dec, io->in + io->in_off, io->in_len - io->in_off, &used) != PEPFAP_OK) {
                io->done = 1; /* cannot happen: feed fails only on NULL or after finish() */
                return PEPFAP_ERR_STATE;
            }
            io->in_off += used;
        }
        r = pepfap_fba_dec_poll(&io->dec, frame, info ? info : &spare);
        if (r == PEPFAP_NEED_INPUT) {
            if (io->in_off < io->in_len) {
                if (used > 0)
                    continue;
                io->done = 1; /* cannot happen: a full buffer is dropped as PEPFAP_ERR_OVERFLOW */
                return PEPFAP_ERR_STATE;
            }
            if (io->finished && !io->dec_finished) {
                (void)pepfap_fba_dec_finish(&io->dec);
                io->dec_finished = 1;
                continue;
            }
            io->done = io->dec_finished; /* (after finish() the decoder says END instead) */
            return PEPFAP_NEED_INPUT;
        }
        /* After finish(), an END that is no end code says every byte is used. */
        if (r == PEPFAP_END && io->dec_finished && io->dec.core.stats.end_codes == ends) {
            io->done = 1;
            return PEPFAP_NEED_INPUT;
        }
        return r;
    }
}

const pepfap_fba_dec_stats_t *fbaio_stats(const fbaio_t *io)
{
    return pepfap_fba_dec_stats(&io->dec);
}

/* Hands every event the pushed bytes allow to sink. */
static int drain(fbaio_t *io, fbaio_sink_t sink, void *ctx)
{
    pepfap_fap_frame_t f;
    pepfap_fba_dec_info_t info;
    pepfap_err_t r;
    while ((r = fbaio_next(io, &f, &info)) != PEPFAP_NEED_INPUT) {
        int s = r == PEPFAP_FRAME ? sink(ctx, r, &f, &info) : sink(ctx, r, NULL, NULL);
        if (s != 0)
            return s;
    }
    return 0;
}

int fbaio_run_mem(fbaio_t *io, const void *data, size_t len, fbaio_sink_t sink, void *ctx)
{
    int s;
    fbaio_push(io, data, len);
    if ((s = drain(io, sink, ctx)) != 0)
        return s;
    fbaio_finish(io);
    return drain(io, sink, ctx);
}

int fbaio_run(fbaio_t *io, FILE *in, const char *cmd, const char *path, fbaio_sink_t sink, void *ctx)
{
    static uint8_t chunk[4096];
    for (;;) {
        size_t got;
        int s;
        errno = 0;
        got = fread(chunk, 1, sizeof chunk, in);
        if (got == 0) {
            if (ferror(in)) { /* a directory, a closed stdin, an I/O error */
                fprintf(stderr, "%s: %s: read error: %s\n", cmd, in == stdin ? "<stdin>" : path,
                        input_errstr(in, errno));
                return -1;
            }
            fbaio_finish(io);
        }
        fbaio_push(io, chunk, got);
        if ((s = drain(io, sink, ctx)) != 0)
            return s;
        if (io->done)
            return 0;
    }
}

FILE *fbaio_open(const char *cmd, const char *path, FILE *diag)
{
    FILE *f = strcmp(path, "-") == 0 ? stdin : fopen(path, "rb");
    if (!f && diag)
        fprintf(diag, "%s: %s: cannot open: %s\n", cmd, path, strerror(errno));
    return f;
}

FILE *fbaio_start(fbaio_t *io, const char *cmd, const char *path, uint8_t flags, size_t buf_size, const char *why)
{
    FILE *in = fbaio_open(cmd, path, stderr);
    if (in && fbaio_init(io, flags, buf_size) != 0) {
        fprintf(stderr, "%s: %s\n", cmd, why);
        fbaio_close(in);
        return NULL;
    }
    return in;
}

void fbaio_close(FILE *f)
{
    if (f && f != stdin)
        fclose(f);
}

const char *fbaio_name(const char *path)
{
    return strcmp(path, "-") == 0 ? "<stdin>" : path;
}

unsigned char *fbaio_read_file(FILE *in, size_t max, size_t *len, int *err)
{
    unsigned char *buf = NULL;
    size_t cap = 0, n = 0;
    *err = 0;
    for (;;) {
        size_t got;
        if (n == cap) {
            size_t ncap = cap ? 2 * cap : 65536;
            unsigned char *bigger;
            if (max && cap >= max) {
                free(buf);
                *err = EFBIG;
                return NULL;
            }
            if (!(bigger = realloc(buf, ncap + 1))) {
                free(buf);
                *err = ENOMEM;
                return NULL;
            }
            buf = bigger;
            cap = ncap;
        }
        errno = 0;
        got = fread(buf + n, 1, cap - n, in);
        n += got;
        if (got == 0) {
            if (ferror(in)) { /* a directory, a closed stdin, an I/O error: not an empty input */
                *err = errno ? errno : EIO;
                free(buf);
                return NULL;
            }
            break;
        }
    }
    buf[n] = '\0';
    *len = n;
    return buf;
}

unsigned char *fbaio_read_all(const char *cmd, const char *path, FILE *diag, size_t *len)
{
    FILE *in = fbaio_open(cmd, path, diag);
    unsigned char *buf;
    int err;
    if (!in)
        return NULL;
    buf = fbaio_read_file(in, 0, len, &err);
    if (!buf && diag && err == ENOMEM)
        fprintf(diag, "%s: %s: out of memory\n", cmd, path);
    else if (!buf && diag)
        fprintf(diag, "%s: %s: read error: %s\n", cmd, fbaio_name(path), input_errstr(in, err));
    fbaio_close(in);
    return buf;
}

int fbaio_is_stream(const unsigned char *d, size_t len)
{
    return len >= 4 && d[0] == 0 && d[1] == 0 && d[2] == 1 && (d[3] == 0xBA || d[3] == 0x01);
}

int fbaio_push_frame(pepfap_fap_frame_t **frames, size_t *count, size_t *cap, const pepfap_fap_frame_t *f)
{
    if (*count == *cap) {
        size_t ncap = *cap ? 2 * *cap : 256;
        pepfap_fap_frame_t *bigger = realloc(*frames, ncap * sizeof *bigger);
        if (!bigger)
            return -1;
        *frames = bigger;
        *cap = ncap;
    }
    (*frames)[(*count)++] = *f;
    return 0;
}
