/* SPDX-License-Identifier: Zlib */
/*
 * fbaio: MPEG-4 FBA stream input for host programs, the decoder's feed/poll loop written once.
 *
 *     fbaio_t io;
 *     if (fbaio_init(&io, PEPFAP_FBADEC_INTEGRITY, 0) != 0) ... (model memory sized here)
 *     fbaio_push(&io, bytes, n);                     bytes as they arrive, any piece size
 *     while ((r = fbaio_next(&io, &frame, &info)) != PEPFAP_NEED_INPUT)
 *         PEPFAP_FRAME: a frame; PEPFAP_END: an end code; < 0: a frame was dropped (why)
 *     ... at the end of the input: fbaio_finish(&io), then fbaio_next() until PEPFAP_NEED_INPUT
 *     (io.done is then set: every byte is used); fbaio_free(&io).
 *
 * Or all at once: fbaio_run() reads a FILE to its end, fbaio_run_mem() decodes bytes in memory,
 * each handing every event to a callback. fbaio_open() / fbaio_read_all() open a path ('-' =
 * stdin) with the CLI's messages ("CMD: PATH: cannot open: ..."), fbaio_is_stream() tells an FBA
 * stream from a .fap file or PEP track, fbaio_push_frame() grows a frame array.
 *
 * Results do not depend on how the input is cut (pepfap_fba_dec.h): a program that pushes the
 * bytes of a serial port as they come sees the frames a program reading a file sees.
 */
#ifndef PEPFAP_FBAIO_H
#define PEPFAP_FBAIO_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "pepfap.h"

#define FBAIO_BUF_DEFAULT 4096u /* decoder input buffer: a whole frame of any stream, 11 x ours */
#define FBAIO_BUF_MAX 8192u

typedef struct {
    pepfap_fba_dec_t dec;
    uint8_t buf[FBAIO_BUF_MAX];
    uint16_t *models;          /* PEPFAP_FBADEC_MODEL_WORDS_MAX words: any stream's inter models */
    const uint8_t *in;         /* pushed bytes the decoder has not taken yet */
    size_t in_len, in_off;
    int finished;              /* fbaio_finish() was called */
    int dec_finished;          /* ... and the decoder was told (every pushed byte is in) */
    int done;                  /* finished and every byte used: fbaio_next() says NEED_INPUT */
} fbaio_t;

/* flags: PEPFAP_FBADEC_*; buf_size: the decoder's input buffer, 0 = FBAIO_BUF_DEFAULT, at most
 * FBAIO_BUF_MAX. 0, or -1 (out of memory; nothing to free). */
int fbaio_init(fbaio_t *io, uint8_t flags, size_t buf_size);
void fbaio_free(fbaio_t *io);

/* Bytes to decode; they must stay valid until fbaio_next() returns PEPFAP_NEED_INPUT. */
void fbaio_push(fbaio_t *io, const void *data, size_t len);
/* No more input after the bytes pushed: the last frame may end with the data. */
void fbaio_finish(fbaio_t *io);
/* The next event: PEPFAP_FRAME (*frame, *info; info may be NULL), PEPFAP_END (an end code),
 * < 0 (a frame was dropped, pepfap_fba_dec.h), or PEPFAP_NEED_INPUT: every pushed byte is used
 * (after fbaio_finish(): the input is over, io->done). */
pepfap_err_t fbaio_next(fbaio_t *io, pepfap_fap_frame_t *frame, pepfap_fba_dec_info_t *info);
const pepfap_fba_dec_stats_t *fbaio_stats(const fbaio_t *io);

/* Called with each event of fbaio_run() / fbaio_run_mem(): r = PEPFAP_FRAME (frame and info
 * set), PEPFAP_END or < 0 (frame and info NULL). A non-zero return stops the run with it. */
typedef int (*fbaio_sink_t)(void *ctx, pepfap_err_t r, const pepfap_fap_frame_t *frame,
                            const pepfap_fba_dec_info_t *info);

/* Decodes len bytes of memory to the end (finish included). 0, or the sink's non-zero value. */
int fbaio_run_mem(fbaio_t *io, const void *data, size_t len, fbaio_sink_t sink, void *ctx);
/* Reads in to its end and decodes it. 0; -1 on a read error, after "CMD: NAME: read error: ..."
 * on stderr (NAME "<stdin>" for stdin, else path); or the sink's non-zero value. */
int fbaio_run(fbaio_t *io, FILE *in, const char *cmd, const char *path, fbaio_sink_t sink, void *ctx);

/* path '-': stdin. NULL after "CMD: PATH: cannot open: ..." on diag (may be NULL: silent). */
FILE *fbaio_open(const char *cmd, const char *path, FILE *diag);
void fbaio_close(FILE *f); /* closes it unless it is stdin */
/* fbaio_open(), then fbaio_init(): the FILE, or NULL after "CMD: PATH: cannot open: ..." or, when
 * the decoder does not start (out of memory), "CMD: WHY". */
FILE *fbaio_start(fbaio_t *io, const char *cmd, const char *path, uint8_t flags, size_t buf_size, const char *why);
/* "<stdin>" for "-", else path. */
const char *fbaio_name(const char *path);

/* All of in in a heap buffer (free()), NUL-terminated after *len bytes; max: refused beyond
 * about that many bytes (0: no limit). NULL with *err = ENOMEM, EFBIG (over max) or the errno
 * of the failed read. */
unsigned char *fbaio_read_file(FILE *in, size_t max, size_t *len, int *err);
/* All of path ('-' = stdin) in a heap buffer (free()), NUL-terminated after *len bytes. NULL
 * after "CMD: PATH: cannot open / out of memory / read error: ..." on diag (NULL: silent). */
unsigned char *fbaio_read_all(const char *cmd, const char *path, FILE *diag, size_t *len);

/* 1 if the bytes start with an object start code (0x000001BA, or the old 0x00000101): an FBA
 * stream; a .fap file starts with its version text, a PEP track with '#'. */
int fbaio_is_stream(const unsigned char *data, size_t len);

/* Appends *f to a growable array (*frames of *count, room for *cap; all 0/NULL at first;
 * free(*frames) at the end). 0, or -1 out of memory (the array is kept). */
int fbaio_push_frame(pepfap_fap_frame_t **frames, size_t *count, size_t *cap, const pepfap_fap_frame_t *f);

#endif /* PEPFAP_FBAIO_H */
