/* SPDX-License-Identifier: Zlib */
/* qemu "mps2-an386" (Cortex-M4): code in the 4 MB SSRAM at 0, data in the SRAM at 0x20000000. */
MEMORY { FLASH (rx) : ORIGIN = 0x00000000, LENGTH = 4M
         RAM (rwx)  : ORIGIN = 0x20000000, LENGTH = 64K }
INCLUDE sections.ld
