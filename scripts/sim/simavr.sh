#!/bin/sh
# SPDX-License-Identifier: Zlib
# The one simavr runner (mk/targets.mk: SIMAVR). Runs an AVR ELF under simavr at 16 MHz, bounded
# by a timeout, and prints its output with simavr's ANSI colour codes stripped.
#   simavr.sh [-t SECONDS] MCU ELF      MCU: atmega328p, atmega1284p, ...; "-": the ELF's own
#                                       .mmcu section says (built with avr/avr_mcu_section.h)
# The caller judges the output (simavr's own status says little: a program that sleeps with
# interrupts off ends the run "normally"); the status is 127 if simavr is missing.
t=600
if [ "$1" = -t ]; then t=$2; shift 2; fi
[ $# -eq 2 ] || { echo "usage: simavr.sh [-t SECONDS] MCU|- ELF" >&2; exit 2; }
mcu=$1 elf=$2
command -v simavr >/dev/null 2>&1 || { echo "simavr.sh: simavr is not installed (Debian package simavr)" >&2; exit 127; }
if [ "$mcu" = - ]; then set -- "$elf"; else set -- -m "$mcu" -f 16000000 "$elf"; fi
timeout "$t" simavr "$@" 2>&1 | sed 's/\x1b\[[0-9;]*m//g'
