/* SPDX-License-Identifier: Zlib */
/*
 * Build-time helper: plays the serial demo's script (examples/serial_demo/script.c; the built-in
 * default when no file is given) and prints its PEP frames as a table for gen_seq --pep-table:
 * one line per frame, the 12 PEPs in Table 1 order as exact decimals of their Q14 values.
 * Host tool (stdio).
 */
#include <stdio.h>
#include <stdlib.h>

#include "pepfap.h"
#include "script.h"

int main(int argc, char **argv)
{
    script_player_t player;
    pepfap_pep_frame_t pep;
    pepfap_err_t r;
    char *text = NULL;
    unsigned long frames = 0;
    unsigned p;

    if (argc > 2) {
        fputs("usage: demo_peps [SCRIPT]\n", stderr);
        return 2;
    }
    if (argc == 2) {
        FILE *in = fopen(argv[1], "rb");
        long n;
        if (!in || fseek(in, 0, SEEK_END) != 0 || (n = ftell(in)) < 0 || fseek(in, 0, SEEK_SET) != 0 ||
            !(text = calloc((size_t)n + 1, 1)) || fread(text, 1, (size_t)n, in) != (size_t)n) {
            perror(argv[1]);
            return 1;
        }
        fclose(in);
    }
    script_begin(&player, text, 25);
    printf("# PEP frames of the serial demo script (%s), 25 fps\n", argc == 2 ? argv[1] : "built-in default");
    while ((r = script_next(&player, &pep)) == PEPFAP_OK) {
        for (p = 0; p < PEPFAP_NUM_PEPS; p++)
            printf("%s%.9g", p ? " " : "", pep.value[p] / 16384.0);
        putchar('\n');
        /* A script that loops forever: the first 60 s are enough for a benchmark. */
        if (++frames == 1500)
            break;
    }
    if (r < 0) {
        fprintf(stderr, "demo_peps: script line %u: %s\n", (unsigned)player.line, pepfap_strerror(r));
        return 1;
    }
    if (player.sided)
        fputs("demo_peps: warning: the script sets sides separately; the table keeps the left side\n",
              stderr);
    free(text);
    return 0;
}
