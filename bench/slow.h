/* SPDX-License-Identifier: Zlib */
/* Inputs chosen to be slow, for the worst-case bench rows (issue 11 item 2): generated on the
 * target from the frame index, so that thousands of frames need no flash (the ATmega328P could
 * not hold 4096 PEP frames as a table). bench/seq_slowpep.c and seq_slowfap.c use it. */
#ifndef PEPFAP_BENCH_SLOW_H
#define PEPFAP_BENCH_SLOW_H

#include "bench.h"

/* A fixed pseudo-random stream (LCG, Numerical Recipes constants), the same on every target. */
static inline uint32_t bench_slow_next(uint32_t *x)
{
    *x = *x * 1664525u + 1013904223u;
    return *x >> 8;
}

/* A value in [lo, hi] (hi - lo < 2^24) from the stream. */
static inline int32_t bench_slow_range(uint32_t *x, int32_t lo, int32_t hi)
{
    return lo + (int32_t)(bench_slow_next(x) % (uint32_t)(hi - lo + 1));
}

#endif
