/* SPDX-License-Identifier: Zlib */
/*
 * The output rule of every subcommand (issue 14): nothing lost.
 *
 *   -o FILE  the output goes to a temporary file beside FILE (same folder, so the rename cannot
 *            cross file systems), which is flushed, fsync'ed and renamed over FILE only when the
 *            run succeeded; on any error (a bad input found late, a full disk, a quota,
 *            RLIMIT_FSIZE) FILE is left exactly as it was and the temporary file is removed.
 *            FILE that is not a regular file (a tty, /dev/null, a FIFO) is written in place:
 *            there is nothing to keep and a rename would replace the device.
 *   -o -     stdout, streamed; a write error is an error (exit 1). A closed pipe ends the
 *            program as it ends cat (SIGPIPE), or, with SIGPIPE ignored, exits 1 quietly.
 *   An output that names an input of the same run (the same file, by device and inode, or the
 *   same path) is refused before anything is opened.
 */
#ifndef PEPFAP_OUTFILE_H
#define PEPFAP_OUTFILE_H

#include <stdio.h>

typedef struct {
    FILE *fp;           /* write here */
    const char *cmd;    /* "pepfap encode" ... for messages */
    const char *path;   /* the target ("-": stdout) */
    char tmp[4096];     /* the temporary file ("" when writing in place or to stdout) */
    int in_place;       /* 1: stdout or a non-regular file */
} outfile_t;

/* 1 if `out` is one of the inputs (same path, or same device and inode). */
int outfile_is_input(const char *out, const char *const *inputs, int ninputs);

/* Checks `path` against the inputs and opens the temporary file (or stdout, or the device).
 * Returns 0, or -1 after one message "CMD: PATH: what" on stderr (nothing created). */
int outfile_open(outfile_t *o, const char *cmd, const char *path, const char *const *inputs, int ninputs);

/* Success: flush, fsync, close, rename over the target. 0, or -1 after a message (the target
 * is then as it was and the temporary file gone). */
int outfile_commit(outfile_t *o);

/* Failure: closes and removes the temporary file; the target stays as it was. */
void outfile_abort(outfile_t *o);

/* A write to o->fp failed with errno `err`: one message "CMD: PATH: write error: ..." (none for
 * EPIPE, a reader that went away), then outfile_abort(). Returns -1. */
int outfile_fail(outfile_t *o, int err);

/* The errno text for a failed read of input `in`: "stdin is closed" for a closed stdin
 * (EBADF on stdin), else strerror(err) ("Is a directory", ...). */
const char *input_errstr(FILE *in, int err);

/* A usage error: "CMD: MSG" or "CMD: MSG: ARG" (arg not NULL) on stderr. Returns 2. */
int usage_msg(const char *cmd, const char *msg, const char *arg);

/* Strict numbers for options: decimal digits only (no sign, no spaces, no trailing junk), within
 * [lo, hi]. 0, or -1 after "CMD: OPT: 'TEXT' is not a whole number in LO..HI". */
int parse_count(const char *cmd, const char *opt, const char *text, unsigned long lo, unsigned long hi,
                unsigned long *out);
/* The same for a decimal ("1.5"; digits, one optional point) within [lo, hi]. */
int parse_seconds(const char *cmd, const char *opt, const char *text, double lo, double hi, double *out);

#endif /* PEPFAP_OUTFILE_H */
