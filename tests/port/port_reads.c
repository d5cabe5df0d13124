/* SPDX-License-Identifier: Zlib */
/* The read counter of tests/port/port_config.h, printed at exit by the vector programs' runner
 * (make test-port). */
#include <stdio.h>
#include <stdlib.h>

unsigned long test_port_reads;

static void report(void) { printf("port reads: %lu\n", test_port_reads); }

__attribute__((constructor)) static void hook(void) { atexit(report); }
