/* SPDX-License-Identifier: Zlib */
/* Memory map of the MPS2+ AN386 (Cortex-M4): code in the 4 MB SSRAM1 at 0 (loaded by the board /
 * qemu like flash), data in SSRAM2 at 0x20000000. The size report counts .text + .rodata +
 * .data as flash and .data + .bss + the stack reserve as RAM. */
MEMORY
{
    FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
    RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}
STACK_SIZE = 0x1000;
ENTRY(Reset_Handler)
SECTIONS
{
    /* the core's vectors (startup_cortexm.c), then a port's device interrupts from IRQ 0 on */
    .isr_vector : { KEEP(*(.isr_vector)) KEEP(*(.isr_vector.irq)) } > FLASH
    .text : { *(.text*) *(.rodata*) . = ALIGN(4); } > FLASH
    .ARM.exidx : { *(.ARM.exidx*) } > FLASH
    _sidata = LOADADDR(.data);
    .data : { _sdata = .; *(.data*) . = ALIGN(4); _edata = .; } > RAM AT > FLASH
    .bss (NOLOAD) : { _sbss = .; *(.bss*) *(COMMON) . = ALIGN(4); _ebss = .; } > RAM
    .stack (NOLOAD) : { . = ALIGN(8); . = . + STACK_SIZE; _estack = .; } > RAM
}
