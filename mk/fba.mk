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
	@printf "== vec_fba on AVR (atmega1284p, simavr): "; \
	out=$$(timeout 600 simavr -m atmega1284p -f 16000000 $< 2>&1 | sed 's/\x1b\[[0-9;]*m//g'); \
	line=$$(echo "$$out" | grep -E '^[0-9]+ passed, [0-9]+ failed' | tail -1); \
	case "$$line" in *", 0 failed"*) echo "$$line";; \
	  *) echo "FAILED"; echo "$$out" | grep -v '^Loaded' | tail -20; exit 1;; esac

$(BUILD)/cross/avr-sim/vec_fba.elf: tests/golden/golden_fba.h

TEST_TARGETS += test-avr-fba

# sizeof on the targets themselves: a const array of that many bytes, read back with nm -S.
FBA_SIZEOF_SRC := $(BUILD)/fba_sizeof.c
$(FBA_SIZEOF_SRC): include/pepfap_fba.h include/pepfap.h
	@mkdir -p $(dir $@)
	@printf '#include "pepfap.h"\nconst char sizeof_pepfap_fba_enc_t[sizeof(pepfap_fba_enc_t)];\nconst char sizeof_pepfap_fba_config_t[sizeof(pepfap_fba_config_t)];\nconst char sizeof_pepfap_fba_ranges_t[sizeof(pepfap_fba_ranges_t)];\n' > $@

size-fba: $(FBA_SIZEOF_SRC)
	@echo "== FBA encoder contexts (bytes): host, avr (atmega328p), cortex-m0+"
	@for t in host avr m0; do \
	  case $$t in host) cc="$(CC)"; nm=nm;; avr) cc="avr-gcc -mmcu=atmega328p"; nm=avr-nm;; \
	    m0) cc="arm-none-eabi-gcc -mcpu=cortex-m0plus -mthumb"; nm=arm-none-eabi-nm;; esac; \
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
	@mkdir -p $(FBA_REF_DIR); set -e; n=0; \
	for f in $(sort $(wildcard $(SHARED)/data/fap/*/*.fap)); do \
	  for opts in "--profile intra --quant 1" "--profile inter --quant 4 --no-start-codes" \
	              "--profile inter --quant 2 --inter-range 3 --intra-period 10"; do \
	    $(TOOL) encode "$$f" -o $(FBA_REF_DIR)/s.fba $$opts 2>/dev/null; \
	    $(TOOL) decode $(FBA_REF_DIR)/s.fba -o $(FBA_REF_DIR)/s.fap --no-lip-guard 2>/dev/null; \
	    PEPFAP_SHARED=$(SHARED) python3 tests/golden/fba_ref.py compare $(FBA_REF_DIR)/s.fba $(FBA_REF_DIR)/s.fap >$(FBA_REF_DIR)/log \
	      || { echo "test-fba-ref: $$f ($$opts):"; cat $(FBA_REF_DIR)/log; exit 1; }; \
	    n=$$((n + 1)); done; done; \
	echo "test-fba-ref: $$n streams, the C decoder and the spec model agree"

TEST_TARGETS += test-fba-ref

# pepfap encode / decode / info at the command line: exit codes, stdin/stdout, the totals line,
# concatenated streams.
.PHONY: test-fba-cli
test-fba-cli: $(TOOL)
	@mkdir -p $(FBA_REF_DIR); set -e; joy=$(SHARED)/data/fap/xface/joy.fap; \
	fail() { echo "test-fba-cli: $$1"; exit 1; }; \
	$(TOOL) encode --help >/dev/null || fail "encode --help"; \
	$(TOOL) info --help >/dev/null || fail "info --help"; \
	st=0; $(TOOL) encode 2>/dev/null || st=$$?; [ $$st -eq 2 ] || fail "encode without args: $$st"; \
	st=0; $(TOOL) encode $$joy -o - --quant 32 2>/dev/null || st=$$?; [ $$st -eq 2 ] || fail "--quant 32: $$st"; \
	st=0; $(TOOL) encode $$joy -o - --no-start-codes --integrity 2>/dev/null || st=$$?; [ $$st -eq 2 ] || fail "--integrity without start codes: $$st"; \
	st=0; $(TOOL) encode /nonexistent.fap -o $(FBA_REF_DIR)/x.fba 2>/dev/null || st=$$?; [ $$st -eq 1 ] || fail "missing input: $$st"; \
	cat $$joy | $(TOOL) encode - -o - --profile intra 2>/dev/null > $(FBA_REF_DIR)/joy.fba; \
	$(TOOL) info $(FBA_REF_DIR)/joy.fba --totals | grep -q "^total: 108 frames (108 intra, 0 inter)" || fail "info totals"; \
	[ $$($(TOOL) info $(FBA_REF_DIR)/joy.fba | wc -l) -eq 110 ] || fail "info: one line per frame"; \
	$(TOOL) encode $$joy -o - --integrity 2>/dev/null | $(TOOL) info - --integrity --totals | grep -q "^total: 108 frames" || fail "integrity stream"; \
	st=0; $(TOOL) info $(FBA_REF_DIR)/joy.fba --integrity >/dev/null 2>&1 || st=$$?; [ $$st -eq 1 ] || fail "CRC errors must exit 1: $$st"; \
	cat $(FBA_REF_DIR)/joy.fba $(FBA_REF_DIR)/joy.fba | $(TOOL) info - --totals | grep -q "^total: 216 frames (216 intra, 0 inter)" || fail "info: concatenated streams"; \
	st=0; $(TOOL) info /dev/null >/dev/null 2>&1 || st=$$?; [ $$st -eq 1 ] || fail "info of an empty file must exit 1: $$st"; \
	st=0; $(TOOL) info $(FBA_REF_DIR)/nonexistent.fba >/dev/null 2>&1 || st=$$?; [ $$st -eq 1 ] || fail "info of a missing file: $$st"; \
	st=0; $(TOOL) decode /dev/null -o $(FBA_REF_DIR)/x.fap 2>/dev/null || st=$$?; [ $$st -eq 1 ] || fail "decode of an empty file must exit 1: $$st"; \
	st=0; $(TOOL) decode $(FBA_REF_DIR)/joy.fba -o /nonexistent/x.fap 2>/dev/null || st=$$?; [ $$st -eq 1 ] || fail "decode to an unwritable file: $$st"; \
	st=0; $(TOOL) decode 2>/dev/null || st=$$?; [ $$st -eq 2 ] || fail "decode without args: $$st"; \
	if [ -c /dev/full ]; then st=0; $(TOOL) encode $$joy -o /dev/full 2>/dev/null || st=$$?; \
	  [ $$st -eq 1 ] || fail "encode to a full device must exit 1: $$st"; [ -c /dev/full ] || fail "encode removed /dev/full"; fi; \
	$(TOOL) decode $(FBA_REF_DIR)/joy.fba 2>/dev/null | head -1 | grep -q "^2.1 joy.fba 25 108$$" || fail "decode to stdout"; \
	echo "test-fba-cli: encode and info behave"

TEST_TARGETS += test-fba-cli
