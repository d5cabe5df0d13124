/* SPDX-License-Identifier: Zlib */
/* pepfap decode: an MPEG-4 FBA FAP stream to an ASCII .fap file (Xface and Greta play it). */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cmds.h"
#include "fapfile.h"
#include "fbaio.h"
#include "outfile.h"
#include "pepfap.h"

static const char decode_help[] =
    "usage: pepfap decode [OPTIONS] IN.fba [-o OUT.fap]\n"
    "\n"
    "Decodes an MPEG-4 FBA FAP stream (predictive mode; plane start codes optional) into an\n"
    "ASCII .fap file (version 2.1) that Xface and Greta read. IN or OUT '-' (or no -o): stdin /\n"
    "stdout.\n"
    "\n"
    "  -o FILE        output .fap file (default: stdout)\n"
    "  --name NAME    name field of the .fap header (default: the input file name)\n"
    "  --integrity    the stream carries pepfap's per-frame CRC (encode --integrity)\n"
    "  --strict       exit 1 if any frame was dropped\n"
    "  --quiet        no per-error messages, only the summary\n"
    "  --no-lip-guard write lip FAPs at 0 as 0 even where Xface fills them from their partner\n"
    "\n"
    "Each record holds the face the decoder holds after that frame (SPEC.md 11.6): every FAP\n"
    "the stream has coded so far is flagged in every frame with its held value (Xface plays an\n"
    "unflagged FAP as 0), values exactly as decoded (no clamping), and a lip FAP at 0 whose\n"
    "inner/outer partner is not 0 is written as 1 (or -1) so that Xface does not fill it from\n"
    "the partner (counted on stderr). FAP 1 (viseme) and FAP 2 (expression) are decoded but not\n"
    "written (the .fap writer never flags them). Frames\n"
    "announced as skipped (skip_frames) are filled with copies of the previous frame, so the\n"
    "file keeps the stream's timing. The frame rate is the stream's, rounded to an integer\n"
    "(30 if the stream sends none).\n"
    "\n"
    "Damaged input: a frame with a syntax or CRC error is dropped, reported on stderr, and\n"
    "decoding resumes at the next plane start code and intra frame. The summary on stderr counts\n"
    "frames, dropped frames, resyncs and skipped bytes.\n"
    "\n"
    "Exit status: 0 when at least one frame was decoded (dropped frames are warnings, unless\n"
    "--strict); 1 when no frame could be decoded, on --strict with dropped frames, or on an I/O\n"
    "error; 2 on a usage error.\n";

#define SKIP_FILL_MAX 1000u

typedef struct {
    const char *in_path, *out_path, *name;
    int strict, quiet, lip_guard;
    uint8_t flags; /* PEPFAP_FBADEC_* */
} decode_opts_t;

/* What the decoded frames become: the records of the .fap file. */
typedef struct {
    const decode_opts_t *o;
    pepfap_fap_frame_t *frames;
    size_t count, cap;
    uint32_t last_number;
    uint8_t held[PEPFAP_MASK_BYTES]; /* FAPs coded since the stream started */
    unsigned long lip_guarded;
    unsigned fps;
} decode_state_t;

static const char *base_name(const char *path)
{
    const char *s = strrchr(path, '/');
    return s ? s + 1 : path;
}

static int decode_value(int argc, char **argv, int *i, const char *what, const char **out)
{
    if (++*i >= argc) {
        fprintf(stderr, "pepfap decode: %s needs %s\n", argv[*i - 1], what);
        return 2;
    }
    *out = argv[*i];
    return -1;
}

/* The options; -1 to go on, else the exit status. */
static int decode_parse(int argc, char **argv, decode_opts_t *o)
{
    int i, r;
    memset(o, 0, sizeof *o);
    o->out_path = "-";
    o->lip_guard = 1;
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            fputs(decode_help, stdout);
            return 0;
        } else if (strcmp(a, "-o") == 0) {
            if ((r = decode_value(argc, argv, &i, "a file name", &o->out_path)) >= 0)
                return r;
        } else if (strcmp(a, "--name") == 0) {
            if ((r = decode_value(argc, argv, &i, "a value", &o->name)) >= 0)
                return r;
        } else if (strcmp(a, "--integrity") == 0) {
            o->flags |= PEPFAP_FBADEC_INTEGRITY;
        } else if (strcmp(a, "--strict") == 0) {
            o->strict = 1;
        } else if (strcmp(a, "--quiet") == 0) {
            o->quiet = 1;
        } else if (strcmp(a, "--no-lip-guard") == 0) {
            o->lip_guard = 0;
        } else if (a[0] == '-' && a[1] != '\0') {
            fprintf(stderr, "pepfap decode: unknown option '%s' (try --help)\n", a);
            return 2;
        } else if (!o->in_path) {
            o->in_path = a;
        } else {
            fprintf(stderr, "pepfap decode: more than one input ('%s')\n", a);
            return 2;
        }
    }
    if (!o->in_path) {
        fprintf(stderr, "pepfap decode: no input stream (try --help)\n");
        return 2;
    }
    if (!o->name)
        o->name = strcmp(o->in_path, "-") == 0 ? "pepfap" : base_name(o->in_path);
    if (outfile_is_input(o->out_path, &o->in_path, 1)) {
        fprintf(stderr, "pepfap decode: the output '%s' is the input (refused; nothing was changed)\n",
                o->out_path);
        return 2;
    }
    return -1;
}

/* One decoded frame as a record: what the decoder holds, as Xface and Greta show it (SPEC.md
 * 11.6); skipped frames repeat the previous one to keep the timing (at most SKIP_FILL_MAX per
 * gap, so a damaged skip count cannot eat the memory). -1: out of memory. */
static int decode_frame(decode_state_t *st, const pepfap_fap_frame_t *frame, const pepfap_fba_dec_info_t *info)
{
    pepfap_fap_frame_t f = *frame;
    unsigned b;
    for (b = 0; b < PEPFAP_MASK_BYTES; b++) {
        st->held[b] = (uint8_t)(st->held[b] | f.mask[b]);
        f.mask[b] = st->held[b];
    }
    if (st->o->lip_guard)
        st->lip_guarded += fapfile_guard_lip_pairs(&f);
    if (!st->fps)
        st->fps = (info->fps_milli + 500u) / 1000u;
    /* a new stream after an end code restarts the numbering */
    if (st->count && info->number > st->last_number + 1u) {
        uint32_t gap = info->number - st->last_number - 1u;
        if (gap > SKIP_FILL_MAX)
            gap = SKIP_FILL_MAX;
        while (gap-- > 0u) {
            pepfap_fap_frame_t prev = st->frames[st->count - 1];
            if (fbaio_push_frame(&st->frames, &st->count, &st->cap, &prev) != 0)
                return -1;
        }
    }
    st->last_number = info->number;
    return fbaio_push_frame(&st->frames, &st->count, &st->cap, &f);
}

static int decode_sink(void *ctx, pepfap_err_t r, const pepfap_fap_frame_t *f, const pepfap_fba_dec_info_t *info)
{
    decode_state_t *st = ctx;
    if (r == PEPFAP_END) /* a new stream starts from nothing held */
        memset(st->held, 0, sizeof st->held);
    else if (r == PEPFAP_FRAME)
        return decode_frame(st, f, info) != 0 ? 1 : 0; /* 1: out of memory */
    else if (r < 0 && !st->o->quiet)
        fprintf(stderr, "pepfap decode: %s: frame dropped after %zu frames: %s\n", st->o->in_path, st->count,
                pepfap_strerror(r));
    return 0;
}

/* The summary on stderr; 0 if the records are to be written, else 1. */
static int decode_report(const decode_state_t *st, const pepfap_fba_dec_stats_t *s)
{
    const char *in = st->o->in_path;
    fprintf(stderr, "pepfap decode: %s: %lu frames (%lu intra), %lu dropped, %lu resyncs, %lu bytes skipped\n",
            in, (unsigned long)s->frames, (unsigned long)s->intra_frames, (unsigned long)s->errors,
            (unsigned long)s->resyncs, (unsigned long)s->bytes_skipped);
    if (st->lip_guarded && !st->o->quiet)
        fprintf(stderr, "pepfap decode: %s: %lu lip values written as 1 or -1 instead of 0 (Xface would show "
                        "their partner's value, SPEC.md 11.6)\n", in, st->lip_guarded);
    if (st->count == 0) {
        fprintf(stderr, "pepfap decode: %s: no frame could be decoded\n", in);
        return 1;
    }
    if (st->o->strict && s->errors) {
        fprintf(stderr, "pepfap decode: %s: --strict: %lu frame%s dropped (nothing written)\n", in,
                (unsigned long)s->errors, s->errors == 1 ? "" : "s");
        return 1;
    }
    return 0;
}

/* The output rule (outfile.h): a temporary file renamed over OUT only when all is written. */
static int decode_write(const decode_state_t *st)
{
    const decode_opts_t *o = st->o;
    outfile_t of;
    int status = 0;
    size_t k;
    if (outfile_open(&of, "pepfap decode", o->out_path, &o->in_path, 1) != 0)
        return 1;
    errno = 0;
    if (fapfile_write_header(of.fp, o->name, st->fps ? st->fps : 1u, st->count) != 0)
        status = 1;
    for (k = 0; k < st->count && status == 0; k++)
        if (fapfile_write_frame(of.fp, k, &st->frames[k]) != 0)
            status = 1;
    if (status) {
        outfile_fail(&of, errno);
        return 1;
    }
    return outfile_commit(&of) == 0 ? 0 : 1;
}

static int decode_run(const decode_opts_t *o)
{
    static fbaio_t io;
    decode_state_t st;
    FILE *in;
    int r;
    memset(&st, 0, sizeof st);
    st.o = o;
    if (!(in = fbaio_start(&io, "pepfap decode", o->in_path, o->flags, 0, "decoder setup failed")))
        return 1;
    /* -1: a read error (a directory, a closed stdin): a failure, nothing written */
    r = fbaio_run(&io, in, "pepfap decode", o->in_path, decode_sink, &st);
    fbaio_close(in);
    if (r > 0)
        fprintf(stderr, "pepfap decode: out of memory\n");
    if (r != 0)
        r = 1;
    else
        r = decode_report(&st, fbaio_stats(&io)) || decode_write(&st);
    fbaio_free(&io);
    free(st.frames);
    return r;
}

int cmd_decode(int argc, char **argv)
{
    decode_opts_t o;
    int r = decode_parse(argc, argv, &o);
    return r >= 0 ? r : decode_run(&o);
}
