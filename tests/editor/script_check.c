/* SPDX-License-Identifier: Zlib */
/* test-editor helper: parses one line of the serial demo's expression script with the demo's own
 * parser (examples/serial_demo/script.c) and prints the PEP target it moves to, one line per PEP
 * instance: "LABEL SIDE Q14" (SIDE L/R for 1.1-2.3, - for the others). Exit 1 on a parse error. */
#include <stdio.h>
#include <string.h>

#include "script.h"

int main(int argc, char **argv)
{
    script_step_t step;
    pepfap_err_t err;
    int id;
    if (argc != 2) {
        fputs("usage: script_check 'SCRIPT LINE'\n", stderr);
        return 2;
    }
    err = script_parse_line(argv[1], &step);
    if (err != PEPFAP_OK || step.kind != SCRIPT_MOVE) {
        fprintf(stderr, "script_check: '%s': %s\n", argv[1], err ? pepfap_strerror(err) : "not a move");
        return 1;
    }
    for (id = 0; id < PEPFAP_NUM_PEPS; id++) {
        const char *label = pepfap_pep_label((pepfap_pep_id_t)id);
        if (id < PEPFAP_NUM_SIDED_PEPS) {
            printf("%s L %d\n", label, step.target.value[id]);
            printf("%s R %d\n", label, step.target.right[id]);
        } else {
            printf("%s - %d\n", label, step.target.value[id]);
        }
    }
    printf("in_ms %lu hold_ms %lu sided %d\n", (unsigned long)step.in_ms, (unsigned long)step.hold_ms, step.sided);
    return 0;
}
