# SPDX-License-Identifier: Zlib
# FBA encoder (issue 3, encoder half): bench, AVR vector run, context sizes.
#
#   make bench-fba      build/bench_fba over every shared .fap file: bits per frame, kbit/s,
#                       reconstruction error, context RAM, per profile and fap_quant (Markdown)
#   make test-avr-fba   tests/vec_fba.c (golden streams) on an ATmega1284P under simavr: 16-bit int
#   make size-fba       sizeof of every encoder context, host and cross (AVR, Cortex-M0+)
#   make test-fba-ref   pepfap decode and the Python spec model agree on encoded shared data

BENCH_FBA := $(BUILD)/bench_fba

$(BENCH_FBA): bench/fba_bits.c $(TOOLLIB) $(LIB) $(wildcard include/*.h) host/fapfile.h
	@mkdir -p $(dir $@)
	$(CC) $(HOST_CFLAGS) -o $@ $< $(TOOLLIB) $(LIB) $(LDSAN) -lm

.PHONY: bench-fba test-avr-fba size-fba
bench-fba: $(BENCH_FBA)
	$(BENCH_FBA) $(sort $(wildcard $(SHARED)/data/fap/*/*.fap))

BENCH_TARGETS += bench-fba

# The golden streams on AVR (the same ELF rule and runner as cross.mk's test-avr).
test-avr-fba: $(BUILD)/cross/avr-sim/vec_fba.elf
	@$(SIMAVR_VEC) $(AVR_VEC_MCU) $<

$(BUILD)/cross/avr-sim/vec_fba.elf: tests/golden/golden_fba.h

TEST_TARGETS += test-avr-fba

# sizeof on the targets themselves: a const array of that many bytes, read back with nm -S.
FBA_SIZEOF_SRC := $(BUILD)/fba_sizeof.c
$(FBA_SIZEOF_SRC): include/pepfap_fba_enc.h include/pepfap.h
	@mkdir -p $(dir $@)
	@printf '#include "pepfap.h"\nconst char sizeof_pepfap_fba_enc_t[sizeof(pepfap_fba_enc_t)];\nconst char sizeof_pepfap_fba_config_t[sizeof(pepfap_fba_config_t)];\nconst char sizeof_pepfap_fba_ranges_t[sizeof(pepfap_fba_ranges_t)];\n' > $@

size-fba: $(FBA_SIZEOF_SRC)
	@echo "== FBA encoder contexts (bytes): host, avr (atmega328p), cortex-m0+"
	@for t in host avr m0; do \
	  case $$t in host) cc="$(call target_cc,host)"; nm=$(TARGET_NM_host);; \
	    avr) cc="$(call target_cc,avr328p)"; nm=$(TARGET_NM_avr328p);; \
	    m0) cc="$(call target_cc,m0plus)"; nm=$(TARGET_NM_m0plus);; esac; \
	  $$cc -std=c99 -Iinclude -fcommon -c $(FBA_SIZEOF_SRC) -o $(BUILD)/fba_sizeof_$$t.o && \
	  $$nm -S $(BUILD)/fba_sizeof_$$t.o | grep ' sizeof_' | while read a s k n; do \
	    printf "  %-5s %-28s %d\n" $$t $${n#sizeof_} $$((0x$$s)); done; \
	done
	@echo "  (INTRA_ONLY needs nothing else; INTER adds pepfap_fba_enc_work_words() x 2 bytes, SPEC.md 5)"

SIZE_TARGETS += size-fba

# Two decoders written independently must agree on the encoder's bytes: pepfap decode (C) and
# tests/golden/fba_ref.py (Python, from the spec alone, with the reference decoder's look-ahead),
# over every shared .fap file in three configurations.
FBA_REF_DIR := $(BUILD)/fba-ref
.PHONY: test-fba-ref
test-fba-ref: $(TOOL)
	@sh tests/cli/fba_ref.sh $(TOOL) $(BUILD)

TEST_TARGETS += test-fba-ref

# pepfap encode / decode / info at the command line: exit codes, stdin/stdout, the totals line,
# concatenated streams.
.PHONY: test-fba-cli
test-fba-cli: $(TOOL)
	@sh tests/cli/fba.sh $(TOOL) $(BUILD)

TEST_TARGETS += test-fba-cli
