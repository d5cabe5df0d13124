/* SPDX-License-Identifier: Zlib */
/* Start-up code and vector table of the Cortex-M4 examples on the Arm MPS2+ AN386 board (and
 * qemu-system-arm -M mps2-an386), linked with cortexm.ld: the serial demo (port_cortexm.c here)
 * and the receiver (../receiver/port_cortexm.c) share it. Reset_Handler copies .data, clears .bss,
 * switches the FPU on and calls the port's main(). No vendor files.
 *
 * The table here holds the 16 entries of the core (Armv7-M ARM B1.5.3). A port that defines
 * SysTick_Handler gets it there (a weak alias of Default_Handler otherwise). A port that uses
 * device interrupts adds their entries, IRQ 0 first, as an array in the section
 * ".isr_vector.irq": cortexm.ld places it right after this table (the receiver's UART0 RX). */
#include <stdint.h>

extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;

int main(void);
void Reset_Handler(void);
void Default_Handler(void);
void SysTick_Handler(void) __attribute__((weak, alias("Default_Handler")));

void Reset_Handler(void)
{
    uint32_t *src = &_sidata, *dst = &_sdata;
    while (dst < &_edata)
        *dst++ = *src++;
    for (dst = &_sbss; dst < &_ebss;)
        *dst++ = 0;
#if defined(__ARM_FP)
    /* Enable the FPU (CPACR CP10/CP11): the compiler may use it for memcpy and friends. */
    *(volatile uint32_t *)0xE000ED88u |= 0xFu << 20;
#endif
    (void)main();
    for (;;)
        ;
}

void Default_Handler(void)
{
    for (;;)
        ;
}

typedef void (*vector_t)(void);
__attribute__((section(".isr_vector"), used)) static const vector_t vectors[16] = {
    (vector_t)(uintptr_t)&_estack, Reset_Handler, Default_Handler, Default_Handler,
    Default_Handler, Default_Handler, Default_Handler, 0, 0, 0, 0, Default_Handler,
    Default_Handler, 0, Default_Handler, SysTick_Handler,
};
