/* SPDX-License-Identifier: Zlib */
/* Loading any input as FAP frames: see frames_in.h. */
#include "frames_in.h"
#include "fbaio.h"

#include <errno.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "pepfap.h"

/* Collects the frames of a stream (fbaio sink). */
typedef struct {
    frames_in_opts_t *o;
    const char *name;
    fapfile_t *out;
    size_t cap;
    int have_rate;
} collect_t;

static int collect(void *ctx, pepfap_err_t r, const pepfap_fap_frame_t *f, const pepfap_fba_dec_info_t *info)
{
    collect_t *c = ctx;
    fapfile_t *out = c->out;
    pepfap_fap_frame_t frame;
    if (r < 0 && c->o->dropped++ < c->o->warn_drops && c->o->diag)
        fprintf(c->o->diag, "%s: %s: warning: a frame was dropped: %s\n", c->o->cmd, c->name, pepfap_strerror(r));
    if (r != PEPFAP_FRAME)
        return 0;
    if (!c->have_rate) {
        out->frame_rate = (double)info->fps_milli / 1000.0;
        c->have_rate = 1;
    }
    /* The decoder holds an uncoded FAP at its last value: flag it, so that the frame reads as
     * what a receiver shows. */
    frame = *f;
    if (out->count > 0) {
        unsigned b;
        for (b = 0; b < PEPFAP_MASK_BYTES; b++)
            frame.mask[b] |= out->frames[out->count - 1].mask[b];
    }
    return fbaio_push_frame(&out->frames, &out->count, &c->cap, &frame) != 0 ? -1 : 0;
}

static int decode_all(const char *name, const unsigned char *data, size_t len, frames_in_opts_t *o,
                      fapfile_t *out)
{
    fbaio_t *io = malloc(sizeof *io);
    collect_t c;
    int r;
    if (!io || fbaio_init(io, 0, 0) != 0) {
        if (o->diag)
            fprintf(o->diag, "%s: %s: out of memory\n", o->cmd, name);
        free(io);
        return -1;
    }
    memset(&c, 0, sizeof c);
    c.o = o;
    c.name = name;
    c.out = out;
    out->frame_rate = 25.0;
    r = fbaio_run_mem(io, data, len, collect, &c);
    fbaio_free(io);
    free(io);
    if (r != 0) {
        if (o->diag)
            fprintf(o->diag, "%s: %s: out of memory\n", o->cmd, name);
        return -1;
    }
    if (o->dropped && o->warn_drops && o->diag)
        fprintf(o->diag, "%s: %s: %zu frame%s dropped\n", o->cmd, name, o->dropped, o->dropped == 1 ? "" : "s");
    out->records = out->count;
    out->header_count = (long)out->count;
    snprintf(out->name, sizeof out->name, "%s", "fba_stream");
    return 0;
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
    data = fbaio_read_all(o->cmd, path, o->diag, &len);
    if (!data)
        return -1;
    if (len == 0) {
        if (o->diag)
            fprintf(o->diag, "%s: %s: empty input (%s)\n", o->cmd, name,
                    o->empty_what ? o->empty_what : "not a .fap file, PEP track or FBA stream");
        free(data);
        return -1;
    }
    if (fbaio_is_stream(data, len)) {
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
        if (o->diag && o->is_stream && o->no_frames)
            fprintf(o->diag, "%s: %s: %s\n", o->cmd, name, o->no_frames);
        else if (o->diag)
            fprintf(o->diag, "%s: %s: no frames%s\n", o->cmd, name, o->dropped ? " (every frame was dropped)" : "");
        fapfile_free(out);
        return -1;
    }
    if (r != 0)
        fapfile_free(out);
    return r;
}
