/* SPDX-License-Identifier: Zlib */
/* pepfap editor: writes the expression editor page, one self-contained HTML file (the library
 * compiled to WebAssembly is inside it as base64), built by mk/editor.mk from editor/. */
#include <errno.h>
#include <stdio.h>
#include <string.h>

#include "cmds.h"
#include "outfile.h"
#include "editor_page.h" /* generated: editor_page[], editor_page_len, editor_page_has_wasm */

static const char editor_usage[] =
    "usage: pepfap editor [-o FILE]\n"
    "Writes the interactive expression editor: one HTML file that opens in any browser, with no\n"
    "network. It holds this library compiled to WebAssembly, so the FAPs it shows are exactly the\n"
    "ones pep_to_fap() computes.\n\n"
    "  -o FILE   write the page to FILE ('-' or no -o: standard output)\n"
    "  --help    show this help\n";

int cmd_editor(int argc, char **argv)
{
    const char *path = "-";
    FILE *out;
    outfile_t of;
    int i, failed;
    for (i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            fputs(editor_usage, stdout);
            return 0;
        } else if (strcmp(argv[i], "-o") == 0) {
            if (++i == argc) {
                fputs("pepfap editor: -o needs a file name\n", stderr);
                return 2;
            }
            path = argv[i];
        } else {
            fprintf(stderr, "pepfap editor: unknown argument '%s' (try 'pepfap editor --help')\n", argv[i]);
            return 2;
        }
    }
    if (!editor_page_has_wasm)
        fputs("pepfap editor: warning: this build has no WebAssembly module (clang failed at build "
              "time); the page will not compute anything\n",
              stderr);
    if (outfile_open(&of, "pepfap editor", path, NULL, 0) != 0)
        return 1;
    out = of.fp;
    failed = fwrite(editor_page, 1, editor_page_len, out) != editor_page_len;
    if (failed) {
        outfile_fail(&of, errno); /* no word for EPIPE */
        return 1;
    }
    return outfile_commit(&of) == 0 ? 0 : 1;
}
