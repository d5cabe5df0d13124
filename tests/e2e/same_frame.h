/* SPDX-License-Identifier: Zlib */
/* The e2e checkers' frame comparison: same mask, same value for every masked low-level FAP. */
#ifndef PEPFAP_E2E_SAME_FRAME_H
#define PEPFAP_E2E_SAME_FRAME_H

#include <string.h>

#include "pepfap.h"

static int same_frame(const pepfap_fap_frame_t *a, const pepfap_fap_frame_t *b)
{
    unsigned n;
    if (memcmp(a->mask, b->mask, sizeof a->mask) != 0)
        return 0;
    for (n = 3; n <= PEPFAP_NUM_FAPS; n++)
        if (pepfap_fap_is_set(a, n) && a->value[n - 1] != b->value[n - 1])
            return 0;
    return 1;
}

#endif
