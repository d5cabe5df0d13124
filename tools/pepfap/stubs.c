/* SPDX-License-Identifier: Zlib */
/* Weak placeholders: a subcommand whose cmd_*.c is not written yet reports so instead of
 * breaking the link. A real definition in cmd_*.c replaces its stub. */
#include <stdio.h>

#include "cmds.h"

#define PEPFAP_STUB(fn, name)                                                          \
    __attribute__((weak)) int fn(int argc, char **argv)                                \
    {                                                                                  \
        (void)argc;                                                                    \
        (void)argv;                                                                    \
        fprintf(stderr, "pepfap %s: not available in this build\n", name);            \
        return 2;                                                                      \
    }

PEPFAP_STUB(cmd_fap, "fap")
PEPFAP_STUB(cmd_encode, "encode")
PEPFAP_STUB(cmd_decode, "decode")
PEPFAP_STUB(cmd_info, "info")
PEPFAP_STUB(cmd_listen, "listen")
PEPFAP_STUB(cmd_servo, "servo")
PEPFAP_STUB(cmd_render, "render")
PEPFAP_STUB(cmd_editor, "editor")
PEPFAP_STUB(cmd_view, "view")
