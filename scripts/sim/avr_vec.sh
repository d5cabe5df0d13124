#!/bin/sh
# SPDX-License-Identifier: Zlib
# Vector programs (tests/vec_*.c built for AVR) under simavr: each must end with the line
# "N passed, 0 failed" (vec_report() prints it, then sleeps with interrupts off, which ends the
# simulation). Used by test-avr, test-avr-fba and test-avr-fbadec.
#   avr_vec.sh MCU ELF...
# Prints "== NAME on AVR (MCU, simavr): N passed, 0 failed." per program; on a failure the last
# 20 lines of its output, exit status 1.
[ $# -ge 2 ] || { echo "usage: avr_vec.sh MCU ELF..." >&2; exit 2; }
here=$(dirname "$0") mcu=$1; shift
for e in "$@"; do
    printf "== %s on AVR (%s, simavr): " "$(basename "$e" .elf)" "$mcu"
    out=$(sh "$here/simavr.sh" "$mcu" "$e")
    line=$(echo "$out" | grep -E '^[0-9]+ passed, [0-9]+ failed' | tail -1)
    case "$line" in
    *", 0 failed"*) echo "$line" ;;
    *) echo "FAILED"; echo "$out" | grep -v '^Loaded' | tail -20; exit 1 ;;
    esac
done
