/* SPDX-License-Identifier: Zlib */
/*
 * One input, any kind: loads a .fap file, a PEP track (peptrack.h) or an MPEG-4 FBA stream
 * (recognised by its object start code) as FAP frames, for the subcommands that take all three.
 * A stream is decoded with the streaming decoder as a receiver would (dropped frames are counted
 * and skipped); its frames hold each FAP's last value, as the decoder does.
 */
#ifndef PEPFAP_FRAMES_IN_H
#define PEPFAP_FRAMES_IN_H

#include <stdio.h>

#include "fapfile.h"

typedef struct {
    int hold;         /* .fap: an unflagged FAP keeps its previous value (else it is 0) */
    FILE *diag;       /* messages ("CMD: NAME: what"); NULL: silent */
    const char *cmd;  /* "pepfap fit" ... for messages */
    unsigned warn_drops; /* streams: a warning for each of the first N dropped frames, then
                            their number ("CMD: NAME: N frames dropped"); 0: none */
    const char *empty_what; /* "CMD: NAME: empty input (WHAT)"; NULL: "not a .fap file, ..." */
    const char *no_frames;  /* a stream without frames: "CMD: NAME: NO_FRAMES"; NULL: "no frames" */
    size_t dropped;   /* out: frames the decoder dropped (streams) */
    int is_stream;    /* out: 1 if the input was an FBA stream */
} frames_in_opts_t;

/* path "-": stdin. 0, or -1 after a message (no frames is an error). out: fapfile_free(). */
int frames_in_load(const char *path, frames_in_opts_t *o, fapfile_t *out);

#endif /* PEPFAP_FRAMES_IN_H */
