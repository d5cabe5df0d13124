#!/usr/bin/env bash
# SPDX-License-Identifier: Zlib
# Extracts the firmware frame loop from README.md and compiles it against include/ for the host
# and, when avr-gcc is present, for the ATmega328P (and checks it pulls in no float routines),
# so the README's example cannot drift from the API.
set -euo pipefail
out=${1:-build/readme}
mkdir -p "$out"
{
  printf '#include <stddef.h>\n#include <stdint.h>\n'
  printf 'void uart_write(const uint8_t *b, size_t n);\nvoid wait_next_frame(void);\nvoid face_task(void);\n'
  awk '/^```c$/{f=1;next} /^```$/{f=0} f' README.md
} > "$out/example.c"
grep -q pep_to_fap "$out/example.c" || { echo "readme-example: no C example found in README.md" >&2; exit 1; }
cc -std=c99 -Wall -Wextra -Wpedantic -Werror -Wconversion -Iinclude -c "$out/example.c" -o "$out/example.o"
if command -v avr-gcc >/dev/null; then
  avr-gcc -mmcu=atmega328p -Os -std=c99 -Wall -Wextra -Werror -Iinclude -c "$out/example.c" -o "$out/example_avr.o"
  if avr-nm -u "$out/example_avr.o" | grep -E '__(add|sub|mul|div|fix|float)[sd]f'; then
    echo "readme-example: the example needs floating point on AVR" >&2; exit 1
  fi
fi
echo "readme-example: README.md frame loop compiles (host$(command -v avr-gcc >/dev/null && echo ', ATmega328P'))"
