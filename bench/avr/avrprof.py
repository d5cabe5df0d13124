#!/usr/bin/env python3
# SPDX-License-Identifier: Zlib
"""Flat cycle profile of one bench probe on the AVR (bench/avr/avrprof.c): per source function
(avr-addr2line: inlined code counts to the function it came from) and optionally per line.
  avrprof.py ELF PROFILE_OUT [LINES]
PROFILE_OUT: avrprof's stdout ("pc cycles" lines); its stderr line gives the calls."""
import collections
import subprocess
import sys


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    elf, prof = sys.argv[1], sys.argv[2]
    nlines = int(sys.argv[3]) if len(sys.argv) > 3 else 0
    data = []
    calls = 1
    for line in open(prof):
        if line.startswith('avrprof:'):
            calls = max(1, int(line.split(':')[2].split()[0]))
        elif line.startswith('0x'):
            a, c = line.split()
            data.append((int(a, 16), int(c)))
    total = sum(c for _, c in data) or 1
    out = subprocess.run(['avr-addr2line', '-f', '-e', elf], input='\n'.join(hex(a) for a, _ in data),
                         capture_output=True, text=True, check=True).stdout.splitlines()
    funcs, lines = collections.Counter(), collections.Counter()
    for k, (_, c) in enumerate(data):
        funcs[out[2 * k]] += c
        lines[out[2 * k + 1].split('/')[-1].split(' ')[0]] += c
    print(f'{total / calls:10.0f} cycles per call, {calls} calls')
    for name, c in funcs.most_common(40):
        print(f'{c / calls:10.0f} {100 * c / total:5.1f}% {name}')
    for name, c in lines.most_common(nlines):
        print(f'{c / calls:10.0f} {100 * c / total:5.1f}% {name}')


if __name__ == '__main__':
    main()
