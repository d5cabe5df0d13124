/* SPDX-License-Identifier: Zlib */
/*
 * ASCII .fap files ("FAP file version 2.1"), host side.
 *
 * Reading is lenient (ref/spec/fap-files-and-data.md, A.5): LF/CRLF/CR, blank and '#'
 * lines anywhere, names with spaces or Windows paths, 68 or 69 mask tokens, float values (rounded
 * to the nearest integer, ties away from zero), Greta's single-token FAP 1/2, frame numbers out of
 * order or with gaps. Problems that do not stop the read are reported as warnings
 * ("NAME:LINE: warning: ..."); errors stop it ("NAME:LINE: error: ...").
 *
 * Writing is strict (A.3), so that both Xface and Greta play the file: version 2.1, one token
 * name, integer fps, exact count, frames 0..count-1, 68 mask tokens, FAP 1/2 never flagged,
 * integer values, LF line ends, no comments, no trailing blank line.
 */
#ifndef PEPFAP_FAPFILE_H
#define PEPFAP_FAPFILE_H

#include <stddef.h>
#include <stdio.h>

#include "pepfap.h"

/* Largest frame number the reader accepts (a bound on memory: about 29 MB of frames, i.e. more
 * than an hour at 25 fps). A record numbered higher is an error. */
#define FAPFILE_MAX_FRAME_NUMBER 99999L

/* What an unflagged FAP means in a frame that was read. */
typedef enum {
    FAPFILE_UNFLAGGED_ZERO = 0, /* as Xface plays it: 0 in that frame (default) */
    FAPFILE_UNFLAGGED_HOLD = 1  /* as a bitstream decoder does: keeps the previous frame's value */
} fapfile_unflagged_t;

typedef struct {
    char name[256];              /* header name field, as text (may hold spaces); NUL-terminated */
    double frame_rate;           /* header frame rate, as read (may be fractional; > 0) */
    long header_count;           /* frame count stated in the header */
    size_t count;                /* frames[0 .. count-1]: highest frame number read + 1 */
    size_t records;              /* records actually present (count minus gaps, plus duplicates) */
    pepfap_fap_frame_t *frames;  /* heap (host only); frame k is the record numbered k. A frame no
                                  * record fills has an empty mask (values: 0, or held). The mask
                                  * of a frame is exactly what its record flagged; value[] of an
                                  * unflagged FAP is 0 (UNFLAGGED_ZERO) or the previous frame's
                                  * value (UNFLAGGED_HOLD; 0 before the first flag). */
    unsigned warnings;           /* number of warnings reported while reading */
} fapfile_t;

typedef struct {
    fapfile_unflagged_t unflagged;
    int clamp;        /* 1: clamp values to the FAP limits (pepfap_fap_limits) with a warning;
                       * 0: keep them as they are (values must still fit int32_t) */
    FILE *diag;       /* where warnings and errors go (NULL: silent) */
    const char *name; /* name used in messages (e.g. the path); NULL: "<input>" */
} fapfile_read_opts_t;

/* unflagged = ZERO, clamp = 1, diag = stderr, name = NULL. */
void fapfile_read_opts_default(fapfile_read_opts_t *opts);

/* Reads a whole .fap file from `in`. 0 on success, -1 on error (message sent to opts->diag;
 * *out is then empty: frames NULL, count 0). opts NULL: the defaults.
 * On success the caller owns out->frames and frees it with fapfile_free(). */
int fapfile_read(FILE *in, const fapfile_read_opts_t *opts, fapfile_t *out);
/* Opens path ("-" = stdin) and reads it. opts->name NULL: messages name the path ("<stdin>"). */
int fapfile_load(const char *path, const fapfile_read_opts_t *opts, fapfile_t *out);
/* Frees out->frames and empties the struct (safe on an empty or already freed struct). */
void fapfile_free(fapfile_t *file);

/* Writing, frame by frame (for streams of unknown length, write the frames to a temporary
 * buffer or pass the final count).
 * `name` is sanitised into one printable token: every byte outside '!'..'~' and every '#'
 * becomes '_', it is cut to 64 bytes, and NULL or "" gives "pepfap".
 * fps must be >= 1 (0 returns -1 and writes nothing). */
int fapfile_write_header(FILE *out, const char *name, unsigned fps, size_t count);
/* Writes one record: the mask line (68 tokens, FAP 1/2 always 0) and the value line. A low-level
 * FAP is flagged when its mask bit is set OR its value is non-zero (A.3 rule 8: Xface plays an
 * unflagged FAP as 0). FAP 1/2 (viseme, expression) are never written. Values are written as
 * they are (no clamping: a stream may carry any value its syntax codes, issue 10; e.g. negative
 * values of unidirectional FAPs). Returns 0, or -1 on an I/O error (or a NULL argument). */
int fapfile_write_frame(FILE *out, size_t frame_number, const pepfap_fap_frame_t *frame);

/* Xface fills a lip FAP that is 0 from its inner/outer partner when that one is not (spec A.6:
 * F4-F51 .. F11-F58 both ways, F12 -> F59 and F13 -> F60 one way), flagged or not, so a frame
 * where exactly one member of such a pair is 0 shows differently in Xface and Greta. This writes
 * that 0 as 1 with the partner's sign (-1 for a negative partner) and flags it, so that both
 * players show what the frame holds to within one unit. Returns the number of values changed. */
unsigned fapfile_guard_lip_pairs(pepfap_fap_frame_t *frame);
/* 1 if FAP n is a member of one of those inner/outer lip pairs (F4..F13, F51..F60), else 0. */
int fapfile_xface_lip_fap(unsigned n);
/* Header plus every frame of `file`, numbered 0..count-1. fps = frame_rate rounded to the
 * nearest integer, at least 1. */
int fapfile_write(FILE *out, const fapfile_t *file);

#endif /* PEPFAP_FAPFILE_H */
