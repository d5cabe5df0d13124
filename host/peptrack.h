/* SPDX-License-Identifier: Zlib */
/*
 * PEP tracks (.pep): an animation as PEPs, one frame per line. A track is a serial-demo script
 * (examples/serial_demo/README.md, "Script format") that starts with the line
 *
 *     # pepfap PEP track 1: fps 25
 *
 * and whose frames are "frame" steps: 18 values in [-1, 1], the PEPs before coupling in the order
 * 1.1l 1.1r 1.2l 1.2r 1.3l 1.3r 2.1l 2.1r 2.2l 2.2r 2.3l 2.3r 3.1 3.2 3.3 3.4 4.1 4.2, written with
 * up to 5 decimals (so a Q14 value reads back exactly), each line exactly one frame. They are
 * converted with PEPFAP_COUPLING (each side its own value, the paper's couplings on), as the
 * serial demo plays them. Any other script step may appear too (the file is played as a script).
 * Because it is a script, the serial demo plays a track as it is (`serial_demo --script T.pep`),
 * and on a board it is compiled in like the built-in script.
 *
 * The host tool reads a track wherever it reads a .fap file (fapfile_read() recognises the first
 * line), so `pepfap encode`, `render`, `servo` and `fap --track` take tracks.
 */
#ifndef PEPFAP_PEPTRACK_H
#define PEPFAP_PEPTRACK_H

#include <stddef.h>
#include <stdio.h>

#include "fapfile.h"
#include "pepfap.h"

#define PEPTRACK_MAGIC "# pepfap PEP track 1"

/* 1 if text (len bytes) starts with PEPTRACK_MAGIC. */
int peptrack_is(const char *text, size_t len);

/* Plays the track text (len bytes, need not be NUL-terminated) into FAP frames. 0, or -1 after
 * a message "NAME:LINE: what" on diag. On success out->frames is the caller's (fapfile_free()).
 * peps (may be NULL): receives a heap array of the PEP frames (free()). */
int peptrack_read(const char *text, size_t len, const char *name, FILE *diag, fapfile_t *out,
                  pepfap_pep_frame_t **peps);

/* Writing: the magic line with the rate, a comment naming the source (may be NULL), the column
 * line; then one "frame" line per frame. 0, or -1 on a write error. */
int peptrack_write_header(FILE *out, unsigned fps, const char *source);
int peptrack_write_frame(FILE *out, const pepfap_pep_frame_t *pep);

#endif /* PEPFAP_PEPTRACK_H */
