# SPDX-License-Identifier: Zlib
# pepfap_servo_update() alone on the ATmega328P (bench/avr/servo_cycles.c, simavr; issue 11, a
# development tool, not in `make bench`): mean / max cycles per update and a hash of the pulses.
#   make bench-servo-avr            prints the SERVO line
#   make bench-servo-avr-profile    + a flat per-function profile (bench/avr/avrprof.c)
SERVO_BENCH_ELF := $(BUILD)/bench-servo/servo_cycles.elf
$(SERVO_BENCH_ELF): bench/avr/servo_cycles.c $(LIB_SRCS) $(wildcard include/*.h src/*.h bench/avr/*.h)
	@mkdir -p $(dir $@)
	$(call target_cc,avr328p) -std=c99 -Os -g -Wall -Wextra -Werror -ffunction-sections -fdata-sections -Wl,--gc-sections \
	  -Iinclude -Ibench/avr $(SIMAVR_INC) -Wl,--undefined=_mmcu,--section-start=.mmcu=0x910000 -o $@ $< $(LIB_SRCS)
.PHONY: bench-servo-avr bench-servo-avr-profile
bench-servo-avr: $(SERVO_BENCH_ELF)
	@$(SIMAVR) -t 60 atmega328p $< | grep '^SERVO'
bench-servo-avr-profile: $(SERVO_BENCH_ELF) $(BUILD)/avrprof
	@a() { $(TARGET_NM_avr328p) $< | awk -v n=$$1 '$$3 == n { print "0x" $$1 }'; }; \
	 $(BUILD)/avrprof atmega328p $< $$(a pepfap_servo_update) $$(a bench_probe_end) $$(a bench_probe_commit) 1 \
	   2>&1 | grep -E '^(0x|avrprof:)' > $(BUILD)/bench-servo/avrprof.out
	python3 bench/avr/avrprof.py $< $(BUILD)/bench-servo/avrprof.out 12
