/* SPDX-License-Identifier: Zlib */
/* pepfap host tool: dispatches `pepfap COMMAND [ARGS]` to cmd_COMMAND(). */
#include <signal.h>
#include <stdio.h>
#include <string.h>

#include "cmds.h"
#include "pepfap.h"

typedef struct {
    const char *name;
    int (*run)(int argc, char **argv);
    const char *summary;
} command_t;

static const command_t commands[] = {
    {"fap", cmd_fap, "print the FAP frame for PEPs or a preset (.fap or --table)"},
    {"encode", cmd_encode, "encode a .fap file to an MPEG-4 FBA stream"},
    {"decode", cmd_decode, "decode an FBA stream to a .fap file"},
    {"info", cmd_info, "print per-frame statistics of an FBA stream"},
    {"listen", cmd_listen, "receive a live stream from a serial device or stdin"},
    {"servo", cmd_servo, "turn a stream or .fap file into servo pulse widths"},
    {"render", cmd_render, "draw the face as SVG, a contact sheet or an HTML animation"},
    {"fit", cmd_fit, "fit PEPs to a FAP animation: a PEP track and its error"},
    {"calibrate", cmd_calibrate, "fit the open coefficients to reference expressions"},
    {"fidelity", cmd_fidelity, "how well the presets agree with reference expressions"},
    {"speak", cmd_speak, "speak a text: lip-synced animation (and audio) via espeak-ng"},
    {"editor", cmd_editor, "write the interactive expression editor page"},
    {"view", cmd_view, "show a live stream or a file in the browser (local web page)"},
};

static void usage(FILE *out)
{
    size_t i;
    fputs("usage: pepfap COMMAND [OPTIONS]\n"
          "       pepfap COMMAND --help\n"
          "       pepfap --version\n\n"
          "Partial Expression Parameters to MPEG-4 facial animation.\n\ncommands:\n",
          out);
    for (i = 0; i < sizeof commands / sizeof commands[0]; i++)
        fprintf(out, "  %-8s %s\n", commands[i].name, commands[i].summary);
}

int main(int argc, char **argv)
{
    size_t i;
    /* A file size limit (ulimit -f, RLIMIT_FSIZE) makes a write fail with EFBIG, reported like a
     * full disk, instead of killing the run halfway (outfile.h: nothing lost). */
    signal(SIGXFSZ, SIG_IGN);
    if (argc < 2) {
        usage(stderr);
        return 2;
    }
    if (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0 || strcmp(argv[1], "help") == 0) {
        usage(stdout);
        return 0;
    }
    if (strcmp(argv[1], "--version") == 0) {
        printf("pepfap %s (stream format %d)\n", PEPFAP_VERSION_STRING, PEPFAP_STREAM_FORMAT);
        return 0;
    }
    for (i = 0; i < sizeof commands / sizeof commands[0]; i++)
        if (strcmp(argv[1], commands[i].name) == 0)
            return commands[i].run(argc - 1, argv + 1);
    fprintf(stderr, "pepfap: unknown command '%s' (try 'pepfap --help')\n", argv[1]);
    return 2;
}
