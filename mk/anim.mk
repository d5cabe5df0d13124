# SPDX-License-Identifier: Zlib
# The animation layer (issue 15, include/pepfap_anim.h): tests are tests/test_anim.c (unit) and
# tests/vec_anim.c (every ISA, listed in mk/cross.mk); here its AVR cost.
#
#   make bench-anim-avr   pepfap_anim_tick() cycles on the ATmega328P (simavr, avr-gcc -Os, Timer1
#                         at prescaler 1), 10,000 ticks at 25 fps in three loads: the idle face
#                         (blinks, glances, drift, breath), idle + speech 3 s of every 8, and all of
#                         that + a transition of all four regions every 2 s, and "forced": all
#                         of that with a blink and a saccade made to start in one tick, mid-
#                         transition, every 2 s, and "regions": forced with the four regions
#                         started apart (bench/avr/anim_cycles.c); RESULT lines into
#                         build/bench/results/anim.txt (BENCHMARKS.md)
ANIM_BENCH_DIR := $(BUILD)/bench/anim
ANIM_LOADS     := idle:-DNO_TRANS=1+-DNO_SPEECH=1 idle_speech:-DNO_TRANS=1 all: forced:-DFORCE_EVENTS=1 regions:-DFORCE_EVENTS=1+-DSEPARATE=1
define anim_elf
$(ANIM_BENCH_DIR)/$(1).elf: bench/avr/anim_cycles.c $$(LIB_SRCS) $$(wildcard include/*.h) $$(wildcard src/*.h)
	@mkdir -p $$(dir $$@)
	$(call target_cc,avr328p) -DF_CPU=$(AVR_F_CPU) -std=c99 -Os -Wall -Wextra -Werror -Iinclude $(SIMAVR_INC) \
	  $(subst +, ,$(2)) -ffunction-sections -fdata-sections -Wl,--gc-sections -o $$@ $$< $$(LIB_SRCS)
endef
$(foreach l,$(ANIM_LOADS),$(eval $(call anim_elf,$(word 1,$(subst :, ,$(l))),$(word 2,$(subst :, ,$(l))))))
ANIM_ELFS := $(foreach l,$(ANIM_LOADS),$(ANIM_BENCH_DIR)/$(word 1,$(subst :, ,$(l))).elf)

.PHONY: bench-anim-avr
bench-anim-avr: $(ANIM_ELFS)
	@mkdir -p $(BUILD)/bench/results
	@for e in $(ANIM_ELFS); do n=$$(basename $$e .elf); \
	  $(SIMAVR) -t 600 atmega328p $$e | grep '^ANIM' \
	  | awk -v n=$$n '{ for (i = 2; i < NF; i += 2) F[$$i] = $$(i + 1); \
	      if (F["overflow"] + 0 != 0) { print "FAIL anim " n ": a tick overflowed Timer1"; exit 1 } \
	      printf "RESULT target=avr328p_anim seq=%s probe=pepfap_anim_tick n=%d sum=%d max=%d unit=cycles\n", n, F["ticks"], F["sum"], F["max"] }'; \
	done > $(BUILD)/bench/results/anim.txt.tmp && mv $(BUILD)/bench/results/anim.txt.tmp $(BUILD)/bench/results/anim.txt
	@cat $(BUILD)/bench/results/anim.txt
BENCH_TARGETS += bench-anim-avr
bench-report: bench-anim-avr
