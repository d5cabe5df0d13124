/* SPDX-License-Identifier: Zlib */
/* Minimal Cortex-M start-up for the benchmark: vector table, .data copy, .bss clear, main(),
 * then semihosting SYS_EXIT so that qemu quits. */
#include <stdint.h>
#include <string.h>

extern uint32_t _estack, _sidata, _sdata, _edata, _sbss, _ebss;
int main(void);
void bench_reset(void);

static void bench_fault(void)
{
    for (;;) {
    }
}

__attribute__((section(".vectors"), used)) static void (*const vectors[16])(void) = {
    (void (*)(void))(uintptr_t)&_estack, bench_reset, bench_fault, bench_fault, bench_fault,
    bench_fault, bench_fault, 0, 0, 0, 0, bench_fault, bench_fault, 0, bench_fault, bench_fault};

void bench_reset(void)
{
    static const uint32_t exit_block[2] = {0x20026u /* ADP_Stopped_ApplicationExit */, 0};
    register int r0 __asm__("r0");
    register const void *r1 __asm__("r1");
    memcpy(&_sdata, &_sidata, (size_t)((uintptr_t)&_edata - (uintptr_t)&_sdata));
    memset(&_sbss, 0, (size_t)((uintptr_t)&_ebss - (uintptr_t)&_sbss));
    (void)main();
    r0 = 0x18; /* SYS_EXIT */
    r1 = exit_block;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    for (;;) {
    }
}
