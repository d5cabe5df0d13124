# SPDX-License-Identifier: Zlib
# Every target's toolchain in one table, and the simulators that run them. The Makefile reads this
# file before the other fragments, so they can use it in immediate (:=) assignments too.
#
#   target     compiler               machine flags                      binutils   runs under
#   host       $(CC)                  -                                  (none)     directly
#   avr328p    avr-gcc                -mmcu=atmega328p                   avr-       simavr
#   avr1284p   avr-gcc                -mmcu=atmega1284p                  avr-       simavr
#   m0plus     arm-none-eabi-gcc      -mcpu=cortex-m0plus -mthumb        arm-none-eabi-  qemu-system-arm (bench: microbit)
#   m4         arm-none-eabi-gcc      -mcpu=cortex-m4 -mthumb            arm-none-eabi-  qemu-system-arm -M mps2-an386
#   i686       i686-linux-gnu-gcc     -                                  i686-linux-gnu-   qemu-i386
#   s390x      s390x-linux-gnu-gcc    -                                  s390x-linux-gnu-  qemu-s390x (big-endian)
#   wasm       clang                  --target=wasm32                    llvm-      node / a browser
#
# $(call target_cc,T): compiler + machine flags; TARGET_NM_T, TARGET_SIZE_T: binutils;
# TARGET_RUN_T: how to run a Linux program of T. A new target: one line in each list below
# (and, for a new MCU family, its flash access in include/pepfap_port.h, see DESIGN.md).

TARGET_CC_host      = $(CC)
TARGET_CC_avr328p  := avr-gcc
TARGET_CC_avr1284p := avr-gcc
TARGET_CC_m0plus   := arm-none-eabi-gcc
TARGET_CC_m4       := arm-none-eabi-gcc
TARGET_CC_i686     := i686-linux-gnu-gcc
TARGET_CC_s390x    := s390x-linux-gnu-gcc
TARGET_CC_wasm     := clang

TARGET_ARCH_host     :=
TARGET_ARCH_avr328p  := -mmcu=atmega328p
TARGET_ARCH_avr1284p := -mmcu=atmega1284p
TARGET_ARCH_m0plus   := -mcpu=cortex-m0plus -mthumb
TARGET_ARCH_m4       := -mcpu=cortex-m4 -mthumb
TARGET_ARCH_i686     :=
TARGET_ARCH_s390x    :=
TARGET_ARCH_wasm     := --target=wasm32

TARGET_BIN_host     :=
TARGET_BIN_avr328p  := avr-
TARGET_BIN_avr1284p := avr-
TARGET_BIN_m0plus   := arm-none-eabi-
TARGET_BIN_m4       := arm-none-eabi-
TARGET_BIN_i686     := i686-linux-gnu-
TARGET_BIN_s390x    := s390x-linux-gnu-
TARGET_BIN_wasm     := llvm-

TARGET_RUN_host  := env
TARGET_RUN_i686  := qemu-i386 -L /usr/i686-linux-gnu
TARGET_RUN_s390x := qemu-s390x -L /usr/s390x-linux-gnu

TARGETS := host avr328p avr1284p m0plus m4 i686 s390x wasm
target_cc = $(TARGET_CC_$(1)) $(TARGET_ARCH_$(1))
$(foreach t,$(TARGETS),$(eval TARGET_NM_$(t) := $(TARGET_BIN_$(t))nm)$(eval TARGET_SIZE_$(t) := $(TARGET_BIN_$(t))size))

# AVR programs run at this clock in simavr (and in the benchmarks' cycle counts).
AVR_F_CPU := 16000000UL
# simavr's headers (avr_mcu_section.h: an ELF that names its MCU and its console port)
SIMAVR_INC := -I/usr/include/simavr

# The simulators: one runner each (scripts/sim/).
#   $(SIMAVR) [-t SECONDS] MCU|- ELF             output without colour codes
#   $(SIMAVR_VEC) MCU ELF...                     vector programs: "N passed, 0 failed" each
#   $(QEMU_M4) [-t SECONDS] ELF [QEMU OPTIONS]   Cortex-M4, qemu-system-arm -M mps2-an386
SIMAVR     := sh scripts/sim/simavr.sh
SIMAVR_VEC := sh scripts/sim/avr_vec.sh
QEMU_M4    := sh scripts/sim/qemu_m4.sh
# Debian package qemu-system-arm; the stages that need it say so and are skipped without it.
HAVE_QEMU_ARM := $(shell command -v qemu-system-arm 2> /dev/null)
