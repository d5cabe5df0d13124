# SPDX-License-Identifier: Zlib
# The animation layer (issue 15, include/pepfap_anim.h): tests are tests/test_anim.c (unit) and
# tests/vec_anim.c (every ISA, listed in mk/cross.mk); here its AVR cost.
#
#   make bench-anim-avr   pepfap_anim_tick() cycles on the ATmega328P (simavr, avr-gcc -Os), into
#                         build/bench/anim_avr.txt
ANIM_AVR_ELF := $(BUILD)/bench/anim_cycles.elf
$(ANIM_AVR_ELF): bench/avr/anim_cycles.c $(LIB_SRCS) $(wildcard include/*.h) $(wildcard src/*.h)
	@mkdir -p $(dir $@)
	avr-gcc -mmcu=atmega328p -DF_CPU=16000000UL -std=c99 -Os -Wall -Wextra -Werror -Iinclude -I/usr/include/simavr \
	  -ffunction-sections -fdata-sections -Wl,--gc-sections -o $@ $< $(LIB_SRCS)

.PHONY: bench-anim-avr
bench-anim-avr: $(ANIM_AVR_ELF)
	@timeout 600 simavr -m atmega328p -f 16000000 $< 2>&1 | sed 's/\x1b\[[0-9;]*m//g' | grep '^ANIM' \
	  | tee $(BUILD)/bench/anim_avr.txt
	@grep -q 'overflow 0' $(BUILD)/bench/anim_avr.txt
BENCH_TARGETS += bench-anim-avr
