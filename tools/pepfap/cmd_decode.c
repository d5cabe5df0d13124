/* SPDX-License-Identifier: Zlib */
/* pepfap decode: an MPEG-4 FBA FAP stream to an ASCII .fap file (Xface and Greta play it). */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cmds.h"
#include "fapfile.h"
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
    pepfap_fap_frame_t *frames;
    size_t count, cap;
} frame_list_t;

static int push_frame(frame_list_t *l, const pepfap_fap_frame_t *f)
{
    if (l->count == l->cap) {
        size_t cap = l->cap ? l->cap * 2u : 256u;
        pepfap_fap_frame_t *p = realloc(l->frames, cap * sizeof *p);
        if (!p)
            return -1;
        l->frames = p;
        l->cap = cap;
    }
    l->frames[l->count++] = *f;
    return 0;
}

static const char *base_name(const char *path)
{
    const char *s = strrchr(path, '/');
    return s ? s + 1 : path;
}

int cmd_decode(int argc, char **argv)
{
    static uint8_t inbuf[4096];
    static uint8_t decbuf[4096];
    static uint16_t models[PEPFAP_FBADEC_MODEL_WORDS_MAX];
    static pepfap_fba_dec_t dec;
    const char *in_path = NULL, *out_path = "-", *name = NULL;
    int strict = 0, quiet = 0, lip_guard = 1, i, status = 0;
    unsigned fps = 0;
    FILE *in;
    outfile_t of;
    pepfap_fba_dec_config_t cfg;
    frame_list_t list = {NULL, 0, 0};
    uint32_t last_number = 0;
    uint8_t held[PEPFAP_MASK_BYTES] = {0}; /* FAPs coded since the stream started */
    unsigned long lip_guarded = 0;
    const pepfap_fba_dec_stats_t *st;
    int finished = 0;
    size_t k;

    memset(&cfg, 0, sizeof cfg);
    for (i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            fputs(decode_help, stdout);
            return 0;
        } else if (strcmp(argv[i], "-o") == 0) {
            if (++i >= argc) {
                fprintf(stderr, "pepfap decode: -o needs a file name\n");
                return 2;
            }
            out_path = argv[i];
        } else if (strcmp(argv[i], "--name") == 0) {
            if (++i >= argc) {
                fprintf(stderr, "pepfap decode: --name needs a value\n");
                return 2;
            }
            name = argv[i];
        } else if (strcmp(argv[i], "--integrity") == 0) {
            cfg.flags |= PEPFAP_FBADEC_INTEGRITY;
        } else if (strcmp(argv[i], "--strict") == 0) {
            strict = 1;
        } else if (strcmp(argv[i], "--quiet") == 0) {
            quiet = 1;
        } else if (strcmp(argv[i], "--no-lip-guard") == 0) {
            lip_guard = 0;
        } else if (argv[i][0] == '-' && argv[i][1] != '\0') {
            fprintf(stderr, "pepfap decode: unknown option '%s' (try --help)\n", argv[i]);
            return 2;
        } else if (!in_path) {
            in_path = argv[i];
        } else {
            fprintf(stderr, "pepfap decode: more than one input ('%s')\n", argv[i]);
            return 2;
        }
    }
    if (!in_path) {
        fprintf(stderr, "pepfap decode: no input stream (try --help)\n");
        return 2;
    }
    if (!name)
        name = strcmp(in_path, "-") == 0 ? "pepfap" : base_name(in_path);

    if (outfile_is_input(out_path, &in_path, 1)) {
        fprintf(stderr, "pepfap decode: the output '%s' is the input (refused; nothing was changed)\n", out_path);
        return 2;
    }
    in = strcmp(in_path, "-") == 0 ? stdin : fopen(in_path, "rb");
    if (!in) {
        fprintf(stderr, "pepfap decode: %s: cannot open: %s\n", in_path, strerror(errno));
        return 1;
    }
    cfg.buf = decbuf;
    cfg.buf_size = (uint16_t)sizeof decbuf;
    cfg.model_mem = models;
    cfg.model_words = PEPFAP_FBADEC_MODEL_WORDS_MAX;
    if (pepfap_fba_dec_init(&dec, &cfg) != PEPFAP_OK) {
        fprintf(stderr, "pepfap decode: decoder setup failed\n");
        return 1;
    }

    for (;;) {
        size_t got = 0, off = 0;
        if (!finished) {
            errno = 0;
            got = fread(inbuf, 1, sizeof inbuf, in);
            if (got == 0) {
                if (ferror(in)) {
                    /* a directory, a closed stdin, an I/O error: a failure, nothing written */
                    fprintf(stderr, "pepfap decode: %s: read error: %s\n",
                            in == stdin ? "<stdin>" : in_path, input_errstr(in, errno));
                    if (in != stdin)
                        fclose(in);
                    free(list.frames);
                    return 1;
                }
                (void)pepfap_fba_dec_finish(&dec);
                finished = 1;
            }
        }
        do {
            size_t used = 0;
            pepfap_err_t r;
            if (off < got && pepfap_fba_dec_feed(&dec, inbuf + off, got - off, &used) != PEPFAP_OK)
                break; /* cannot happen: feed fails only on NULL or after finish() */
            off += used;
            for (;;) {
                pepfap_fap_frame_t f;
                pepfap_fba_dec_info_t info;
                r = pepfap_fba_dec_poll(&dec, &f, &info);
                if (r == PEPFAP_NEED_INPUT || (r == PEPFAP_END && finished && off >= got))
                    break;
                if (r == PEPFAP_END) /* a new stream starts from nothing held */
                    memset(held, 0, sizeof held);
                if (r == PEPFAP_FRAME) {
                    unsigned b;
                    /* what the decoder holds, as Xface and Greta show it (SPEC.md 11.6) */
                    for (b = 0; b < PEPFAP_MASK_BYTES; b++) {
                        held[b] = (uint8_t)(held[b] | f.mask[b]);
                        f.mask[b] = held[b];
                    }
                    if (lip_guard)
                        lip_guarded += fapfile_guard_lip_pairs(&f);
                    if (!fps)
                        fps = (info.fps_milli + 500u) / 1000u;
                    /* skipped frames: repeat the previous one to keep the timing (at most
                     * SKIP_FILL_MAX per gap, so a damaged skip count cannot eat the memory;
                     * a new stream after an end code restarts the numbering) */
                    if (list.count && info.number > last_number + 1u) {
                        uint32_t gap = info.number - last_number - 1u;
                        if (gap > SKIP_FILL_MAX)
                            gap = SKIP_FILL_MAX;
                        while (gap-- > 0u)
                            if (push_frame(&list, &list.frames[list.count - 1]) != 0)
                                goto oom;
                    }
                    last_number = info.number;
                    if (push_frame(&list, &f) != 0)
                        goto oom;
                } else if (r < 0 && !quiet) {
                    fprintf(stderr, "pepfap decode: %s: frame dropped after %zu frames: %s\n", in_path,
                            list.count, pepfap_strerror(r));
                }
            }
        } while (off < got);
        if (finished)
            break;
    }
    if (in != stdin)
        fclose(in);

    st = pepfap_fba_dec_stats(&dec);
    fprintf(stderr, "pepfap decode: %s: %lu frames (%lu intra), %lu dropped, %lu resyncs, %lu bytes skipped\n",
            in_path, (unsigned long)st->frames, (unsigned long)st->intra_frames, (unsigned long)st->errors,
            (unsigned long)st->resyncs, (unsigned long)st->bytes_skipped);
    if (lip_guarded && !quiet)
        fprintf(stderr, "pepfap decode: %s: %lu lip values written as 1 or -1 instead of 0 (Xface would show "
                        "their partner's value, SPEC.md 11.6)\n", in_path, lip_guarded);
    if (list.count == 0) {
        fprintf(stderr, "pepfap decode: %s: no frame could be decoded\n", in_path);
        free(list.frames);
        return 1;
    }
    if (fps == 0)
        fps = 1;

    if (strict && st->errors) {
        fprintf(stderr, "pepfap decode: %s: --strict: %lu frame%s dropped (nothing written)\n", in_path,
                (unsigned long)st->errors, st->errors == 1 ? "" : "s");
        free(list.frames);
        return 1;
    }
    /* the output rule (outfile.h): a temporary file renamed over OUT only when all is written */
    if (outfile_open(&of, "pepfap decode", out_path, &in_path, 1) != 0) {
        free(list.frames);
        return 1;
    }
    errno = 0;
    if (fapfile_write_header(of.fp, name, fps, list.count) != 0)
        status = 1;
    for (k = 0; k < list.count && status == 0; k++)
        if (fapfile_write_frame(of.fp, k, &list.frames[k]) != 0)
            status = 1;
    free(list.frames);
    if (status) {
        outfile_fail(&of, errno);
        return 1;
    }
    return outfile_commit(&of) == 0 ? 0 : 1;

oom:
    fprintf(stderr, "pepfap decode: out of memory\n");
    free(list.frames);
    if (in != stdin)
        fclose(in);
    return 1;
}
