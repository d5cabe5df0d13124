/* SPDX-License-Identifier: Zlib */
/* FAP frame helpers: mask bits and clearing. */
#include <string.h>

#include "pepfap.h"

void pepfap_fap_clear(pepfap_fap_frame_t *frame)
{
    if (frame)
        memset(frame, 0, sizeof *frame);
}

void pepfap_fap_set(pepfap_fap_frame_t *frame, unsigned n, int32_t value)
{
    if (!frame || n < 1u || n > PEPFAP_NUM_FAPS)
        return;
    frame->value[n - 1u] = value;
    frame->mask[(n - 1u) >> 3] = (uint8_t)(frame->mask[(n - 1u) >> 3] | (1u << ((n - 1u) & 7u)));
}

int pepfap_fap_is_set(const pepfap_fap_frame_t *frame, unsigned n)
{
    if (!frame || n < 1u || n > PEPFAP_NUM_FAPS)
        return 0;
    return (int)((unsigned)(frame->mask[(n - 1u) >> 3] >> ((n - 1u) & 7u)) & 1u);
}
