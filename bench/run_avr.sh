#!/bin/sh
# SPDX-License-Identifier: Zlib
# Runs one AVR bench ELF under simavr and prints its RESULT/CHECK lines, tagged with the target.
# scripts/sim/simavr.sh strips simavr's ANSI colours. A run that does not finish
# (no "BENCH end") prints a FAIL line instead of numbers.
name=$1 elf=$2
out=$(sh scripts/sim/simavr.sh -t 600 - "$elf")
echo "$out" | grep -q 'BENCH end' || { echo "FAIL target=$name simavr did not finish"; echo "$out" | tail -5 >&2; exit 0; }
echo "$out" | sed -n "s/^.*\(RESULT\|CHECK\|NOTE\|ENCBITS\) /\1 target=$name /p" | sed "s/\.$//"
