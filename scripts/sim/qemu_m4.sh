#!/bin/sh
# SPDX-License-Identifier: Zlib
# The one Cortex-M4 runner (mk/targets.mk: QEMU_M4): qemu-system-arm -M mps2-an386, no display,
# semihosting (the firmware ends the run with SYS_EXIT), bounded by a timeout.
#   qemu_m4.sh [-t SECONDS] ELF [QEMU OPTIONS...]   e.g. -serial file:out.bin, -serial stdio
# Exit status: qemu's (124: the timeout hit).
t=60
if [ "$1" = -t ]; then t=$2; shift 2; fi
[ $# -ge 1 ] || { echo "usage: qemu_m4.sh [-t SECONDS] ELF [QEMU OPTIONS...]" >&2; exit 2; }
elf=$1; shift
exec timeout "$t" qemu-system-arm -M mps2-an386 -display none -semihosting -monitor none "$@" -kernel "$elf"
