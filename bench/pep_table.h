/* SPDX-License-Identifier: Zlib */
/* Host bench tools: one line of a PEP table (bench/demo_peps.c writes them: 12 decimals per line,
 * '#' lines are comments) into a PEP frame, rounded to Q14 with ties away from zero. Returns 0 for a
 * comment line, 1 for a frame. */
#ifndef PEPFAP_BENCH_PEP_TABLE_H
#define PEPFAP_BENCH_PEP_TABLE_H

#include <stdlib.h>
#include <string.h>

#include "pepfap.h"

static int bench_pep_line(const char *line, pepfap_pep_frame_t *pep)
{
    const char *p = line;
    char *end;
    unsigned k;
    if (line[0] == '#')
        return 0;
    memset(pep, 0, sizeof *pep);
    for (k = 0; k < PEPFAP_NUM_PEPS; k++, p = end) {
        double v = strtod(p, &end) * 16384.0;
        pep->value[k] = (pepfap_q14_t)(v < 0 ? v - 0.5 : v + 0.5);
    }
    return 1;
}

#endif
