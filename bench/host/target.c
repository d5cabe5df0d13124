/* SPDX-License-Identifier: Zlib */
/*
 * bench.h on the host under valgrind --tool=callgrind --collect-atstart=no.
 *
 * A probe zeroes the counters and switches collection on (client requests from
 * <valgrind/callgrind.h>); the end switches it off and dumps the counts with the sequence and
 * probe as the dump's description (bench_probe_commit). bench/run_host.sh reads the "summary:" instruction count of
 * every dump (one per call) and prints mean and worst case. Outside valgrind the requests do
 * nothing, so the program also runs plainly (that is how its CHECK line is compared).
 */
#include <stdio.h>
#include <string.h>
#include <valgrind/callgrind.h>

#include "bench.h"

void bench_flash_read(void *dst, const void *flash_src, size_t n) { memcpy(dst, flash_src, n); }

void bench_print(const char *text) { fputs(text, stdout); }

void bench_print_u32(const char *key, uint32_t value) { printf(" %s=%lu", key, (unsigned long)value); }

__attribute__((noinline)) void bench_probe_begin_at(uintptr_t sp)
{
    (void)sp;
    CALLGRIND_ZERO_STATS;
    CALLGRIND_TOGGLE_COLLECT;
}

__attribute__((noinline)) void bench_probe_end(void) { CALLGRIND_TOGGLE_COLLECT; }

void bench_probe_commit(const bench_seq_t *seq, bench_probe_t probe)
{
    char what[64];
    snprintf(what, sizeof what, "%s/%s", seq->name, bench_probe_name(probe));
    CALLGRIND_DUMP_STATS_AT(what);
}

extern const bench_seq_t *const bench_sequences[];

int main(void)
{
    unsigned s, failures = 0;
    puts("BENCH start");
    for (s = 0; bench_sequences[s] != NULL; s++)
        failures += bench_run(bench_sequences[s]);
    puts("BENCH end");
    return failures != 0;
}
