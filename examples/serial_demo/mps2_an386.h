/* SPDX-License-Identifier: Zlib */
/* The registers of the Arm MPS2+ AN386 board (Cortex-M4; qemu-system-arm -M mps2-an386) that the
 * Cortex-M examples use: CMSDK APB UART0, SysTick, the NVIC's IRQ 0 bits, and semihosting's exit.
 * Shared by the serial demo (port_cortexm.c, cal_cortexm.c) and ../receiver/port_cortexm.c. */
#ifndef EXAMPLES_MPS2_AN386_H
#define EXAMPLES_MPS2_AN386_H

#include <stdint.h>

#define SYSCLK_HZ 25000000u

/* CMSDK APB UART (Arm DDI 0479): DATA; STATE bit 0 TX full, bit 1 RX full; CTRL bit 0 TX
 * enable, bit 1 RX enable, bit 3 RX interrupt enable; INTSTATUS bit 1 RX (write 1 clears);
 * BAUDDIV (>= 16). */
typedef struct {
    volatile uint32_t data, state, ctrl, intstatus, bauddiv;
} cmsdk_uart_t;
#define UART0 ((cmsdk_uart_t *)0x40004000u)
#define UART_CTRL_TX 0x1u
#define UART_CTRL_RX 0x2u
#define UART_CTRL_RXINT 0x8u
#define UART_STATE_TXFULL 0x1u
#define UART_STATE_RXFULL 0x2u
#define UART_INT_RX 0x2u

/* NVIC set-enable / set-pending (bit n: IRQ n; UART0 RX is IRQ 0). */
#define NVIC_ISER0 (*(volatile uint32_t *)0xE000E100u)
#define NVIC_ISPR0 (*(volatile uint32_t *)0xE000E200u)

/* SysTick (Armv7-M ARM B3.3). */
#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
#define SYST_CSR_ENABLE 0x1u
#define SYST_CSR_CLKSOURCE 0x4u
#define SYST_CSR_COUNTFLAG 0x10000u

/* Semihosting SYS_EXIT (ADP_Stopped_ApplicationExit): qemu -semihosting ends the run. */
static inline void semihosting_exit(void)
{
    register uint32_t op __asm__("r0") = 0x18u;
    register uint32_t arg __asm__("r1") = 0x20026u;
    __asm__ volatile("bkpt 0xab" : : "r"(op), "r"(arg) : "memory");
}

#endif
