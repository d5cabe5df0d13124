#!/bin/sh
# SPDX-License-Identifier: Zlib
# Runs one AVR bench ELF under simavr and prints its RESULT/CHECK lines, tagged with the target.
# simavr colours UART lines with ANSI escapes; they are stripped. A run that does not finish
# (no "BENCH end") prints a FAIL line instead of numbers.
name=$1 elf=$2
out=$(timeout 600 simavr "$elf" 2>&1 | sed 's/\x1b\[[0-9;]*m//g')
echo "$out" | grep -q 'BENCH end' || { echo "FAIL target=$name simavr did not finish"; echo "$out" | tail -5 >&2; exit 0; }
echo "$out" | sed -n "s/^.*\(RESULT\|CHECK\|NOTE\|ENCBITS\) /\1 target=$name /p" | sed "s/\.$//"
