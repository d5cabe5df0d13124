/* SPDX-License-Identifier: Zlib */
/* One probe's result row of a simulated target (avr/target.c: "RESULT unit=cycles", arm/target.c:
 * "ICOUNT unit=instructions") in the form bench/report.sh reads: HEAD seq=S probe=P n= sum_hi=
 * sum_lo= min= max=. The caller adds its own fields and the newline. Through the target's
 * bench_print() / bench_print_u32() (bench.h). A macro: HEAD is a string literal, and ST is
 * either target's own stat_t (fields n, sum_hi, sum_lo, min, max); it expands to the very calls
 * each target wrote out before (a function took 184 bytes more on the AVR). */
#ifndef BENCH_ROW_H
#define BENCH_ROW_H

#include "bench.h"

#define BENCH_PRINT_ROW(head, seq, probe, st)                                                          \
    do {                                                                                               \
        bench_print(head " seq=");                                                                     \
        bench_print((seq)->name);                                                                      \
        bench_print(" probe=");                                                                        \
        bench_print(bench_probe_name(probe));                                                          \
        bench_print_u32("n", (st)->n);                                                                 \
        bench_print_u32("sum_hi", (st)->sum_hi);                                                       \
        bench_print_u32("sum_lo", (st)->sum_lo);                                                       \
        bench_print_u32("min", (st)->min);                                                             \
        bench_print_u32("max", (st)->max);                                                             \
    } while (0)

#endif
