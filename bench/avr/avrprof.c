/* SPDX-License-Identifier: Zlib */
/*
 * A flat cycle profile of one bench probe kind on the AVR (a development tool, not part of
 * `make bench`): runs a bench ELF (bench/avr/target.c) in libsimavr one instruction at a time,
 * charges each instruction's cycles to its program address, and keeps only the windows between
 * START (e.g. pepfap_fba_enc_frame: after the probe's stack painting) and bench_probe_end() (before
 * its stack scan), counted when the bench_probe_commit() that follows has the probe argument
 * (r22) asked for. Prints "pc_byte_address cycles" lines, the probe's call count and total cycles;
 * bench/avr/avrprof.py maps them to functions and source lines.
 *
 *   avrprof MCU ELF START_ADDR END_ADDR COMMIT_ADDR PROBE [MAX_CYCLES]
 * (byte addresses, from avr-nm: the start function, bench_probe_end, bench_probe_commit)
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <simavr/sim_avr.h>
#include <simavr/sim_elf.h>

#define WORDS 65536u /* 128 KB of flash, in words */

static uint64_t win[WORDS], total[WORDS];
static uint32_t touched[WORDS];
static uint8_t is_touched[WORDS];

int main(int argc, char **argv)
{
    elf_firmware_t fw;
    avr_t *avr;
    uint32_t begin, end, commit, ntouched = 0, k;
    unsigned probe;
    uint64_t max_cycles, calls = 0, sum = 0;
    int in_window = 0, have_window = 0;
    if (argc < 7) {
        fprintf(stderr, "usage: avrprof MCU ELF START_ADDR END_ADDR COMMIT_ADDR PROBE [MAX_CYCLES]\n");
        return 2;
    }
    begin = (uint32_t)strtoul(argv[3], NULL, 0);
    end = (uint32_t)strtoul(argv[4], NULL, 0);
    commit = (uint32_t)strtoul(argv[5], NULL, 0);
    probe = (unsigned)strtoul(argv[6], NULL, 0);
    max_cycles = argc > 7 ? strtoull(argv[7], NULL, 0) : 20000000000ull;
    memset(&fw, 0, sizeof fw);
    if (elf_read_firmware(argv[2], &fw) != 0) {
        fprintf(stderr, "avrprof: cannot read %s\n", argv[2]);
        return 1;
    }
    avr = avr_make_mcu_by_name(argv[1]);
    if (!avr) {
        fprintf(stderr, "avrprof: unknown MCU %s\n", argv[1]);
        return 1;
    }
    avr_init(avr);
    avr->frequency = 16000000;
    avr->log = 0;
    avr_load_firmware(avr, &fw);
    while (avr->cycle < max_cycles) {
        avr_flashaddr_t pc = avr->pc;
        avr_cycle_count_t c0 = avr->cycle;
        int state;
        if (pc == begin) {
            for (k = 0; k < ntouched; k++) {
                win[touched[k]] = 0;
                is_touched[touched[k]] = 0;
            }
            ntouched = 0;
            in_window = 1;
            have_window = 1;
        } else if (pc == end) {
            in_window = 0;
        } else if (pc == commit && have_window) {
            if (avr->data[22] == probe) {
                calls++;
                for (k = 0; k < ntouched; k++) {
                    total[touched[k]] += win[touched[k]];
                    sum += win[touched[k]];
                }
            }
            have_window = 0;
        }
        state = avr_run(avr);
        if (in_window) {
            uint32_t w = (uint32_t)(pc >> 1) & (WORDS - 1u);
            if (!is_touched[w]) {
                is_touched[w] = 1;
                touched[ntouched++] = w;
            }
            win[w] += avr->cycle - c0;
        }
        if (state == cpu_Done || state == cpu_Crashed)
            break;
    }
    for (k = 0; k < WORDS; k++)
        if (total[k])
            printf("%#x %llu\n", (unsigned)k * 2u, (unsigned long long)total[k]);
    fflush(stdout); /* before the summary: callers merge the two streams */
    fprintf(stderr, "avrprof: probe %u: %llu calls, %llu cycles, %.0f per call\n", probe,
            (unsigned long long)calls, (unsigned long long)sum, calls ? (double)sum / (double)calls : 0.0);
    return 0;
}
