# SPDX-License-Identifier: Zlib
# A flat cycle profile of one probe of the AVR bench (development tool, issue 11; not in `make test`
# or `make bench`): bench/avr/avrprof.c steps the 1284P bench program in libsimavr and charges
# every instruction's cycles to its address, inside pepfap_fba_enc_frame() .. bench_probe_end()
# of the frames whose probe is PROF_PROBE (bench.h: 2 enc_intra_only, 3 enc_inter_intra,
# 4 enc_inter_inter); bench/avr/avrprof.py sums them per function (and PROF_LINES source lines:
# those need an ELF built with -g, e.g. AVR_FLAGS += -g).
#   make bench-avr-profile [PROF_PROBE=4] [PROF_ELF=build/bench/avr1284p/bench.elf] [PROF_LINES=0]
PROF_PROBE ?= 4
PROF_LINES ?= 0
PROF_ELF   ?= $(BUILD)/bench/avr1284p/bench.elf
$(BUILD)/avrprof: bench/avr/avrprof.c
	@mkdir -p $(dir $@)
	$(CC) -O2 -std=c99 -Wall -Wextra -o $@ $< -lsimavr
bench-avr-profile: $(BUILD)/avrprof $(PROF_ELF)
	@a() { $(TARGET_NM_avr328p) $(PROF_ELF) | awk -v n=$$1 '$$3 == n { print "0x" $$1 }'; }; \
	 $(BUILD)/avrprof atmega1284p $(PROF_ELF) $$(a pepfap_fba_enc_frame) $$(a bench_probe_end) \
	   $$(a bench_probe_commit) $(PROF_PROBE) 2>&1 | grep -E '^(0x|avrprof:)' > $(BUILD)/avrprof.out
	python3 bench/avr/avrprof.py $(PROF_ELF) $(BUILD)/avrprof.out $(PROF_LINES)
.PHONY: bench-avr-profile
