/* SPDX-License-Identifier: Zlib */
/*
 * The serial side that pepfap listen and pepfap view share: their common options, the decoder
 * (host/fbaio.h) and the device or stdin, the checks every received frame passes, the -o file.
 */
#ifndef PEPFAP_LINK_H
#define PEPFAP_LINK_H

#include <stddef.h>

#include "fbaio.h"
#include "outfile.h"
#include "pepfap.h"

#define LINK_BUF 2048 /* decoder input buffer: several frames with all range tables */
#define LINK_KINDS 32 /* dropped frames are counted by -error, the last slot for any other */

typedef struct {
    const char *device, *out_path;
    unsigned long baud, max_frames, max_ends;
    double timeout; /* idle seconds; 0: none */
    int print, quiet, integrity;
} link_opts_t;

/* 115200 baud, integrity on, the rest 0. */
void link_opts_default(link_opts_t *o);
/* argv[*i] when it is one of the shared options (--baud, -o, --frames, --ends, --timeout,
 * --print, --quiet, --no-integrity): 1 (*i moved past its value), 0 not one of them, 2 usage
 * error after "CMD: ..." on stderr. cmd: "pepfap listen" ... */
int link_option(link_opts_t *o, const char *cmd, int argc, char **argv, int *i);
/* After parsing, before anything is opened: --print with -o -, OUT the input. -1 to go on, 2. */
int link_check(const link_opts_t *o, const char *cmd);
/* The decoder; then a closed stdin is refused. 0, or 1 after a message. */
int link_start(fbaio_t *io, const link_opts_t *o, const char *cmd);
/* The device (raw 8N1 at o->baud) or stdin: its descriptor, or -1 after "CMD: ..." */
int link_open(const link_opts_t *o, const char *cmd);

double link_now(void); /* monotonic seconds */
/* 1 if every masked value lies within its limits (the decoder promises it; this is the last
 * line of defence before anything is passed on). */
int link_frame_ok(const pepfap_fap_frame_t *f);
/* --print: "frame N t=MS intra|inter FAP=VALUE ..." on stdout. */
void link_print_frame(const pepfap_fap_frame_t *f, const pepfap_fba_dec_info_t *info);
void link_count_drop(unsigned long by_kind[LINK_KINDS], pepfap_err_t r);
/* The frames as an ASCII .fap file into of (opened before listening: a bad path fails at once,
 * not after a long capture), committed when all is written. 0, or 1. */
int link_write_fap(outfile_t *of, const char *name, unsigned fps, const pepfap_fap_frame_t *frames, size_t count);

#endif /* PEPFAP_LINK_H */
