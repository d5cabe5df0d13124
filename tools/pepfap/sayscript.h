/* SPDX-License-Identifier: Zlib */
/*
 * The host's half of the demo script's `say "TEXT"` step (examples/serial_demo/README.md): a
 * board cannot run espeak-ng, so the host expands each say line, before it plays or sends the
 * script, into `visemes V:MS ...` lines (the viseme track of speech.h, cut into lines of at most
 * SCRIPT_LINE_MAX characters and SCRIPT_VISEMES_MAX keys, each line's times from its own start,
 * the last key of a line repeated at 0 on the next). The board plays a visemes line through
 * pepfap_anim_say(); it never sees a say line. Lines without say pass unchanged (and need no
 * espeak-ng).
 */
#ifndef PEPFAP_SAYSCRIPT_H
#define PEPFAP_SAYSCRIPT_H

#include <stdio.h>

/* 1 if the script (NUL-terminated) has a say line. */
int sayscript_has_say(const char *script);

/* The expanded script (heap, NUL-terminated; free()), or NULL after a message "PROG: NAME:LINE:
 * ..." on diag (a say without a quoted text, espeak-ng missing). fps: the rate it will play at. */
char *sayscript_expand(const char *script, unsigned fps, const char *prog, const char *name, FILE *diag);

#endif
