# SPDX-License-Identifier: Zlib
# Fuzzing the streaming FBA decoder with libFuzzer (clang, ASan + UBSan): fuzz/fuzz_fba_dec.c.
#
#   make fuzz-ci   bounded run (FUZZ_CI_TIME seconds, default 45), part of `make test`
#   make fuzz      longer run (FUZZ_TIME seconds, default 600) on the same corpus
#
# The seed corpus is generated at build time: every shared .fap file through `pepfap encode`
# (fuzz/seeds.sh). Crashes land in build/fuzz/ as crash-* / timeout-* files. The per-input
# timeout is generous (60 s; an input takes well under 0.1 s of CPU) because a loaded CI machine
# stretched one to 14 s of wall time once.

FUZZ_CC      ?= clang
FUZZ_DIR     := $(BUILD)/fuzz
FUZZ_BIN     := $(FUZZ_DIR)/fuzz_fba_dec
FUZZ_CORPUS  := $(FUZZ_DIR)/corpus
FUZZ_STAMP   := $(FUZZ_DIR)/seeds.stamp
FUZZ_CI_TIME ?= 45
FUZZ_TIME    ?= 600
FUZZ_CFLAGS  := -std=c99 -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -Iinclude
FUZZ_RUN     = $(FUZZ_BIN) -timeout=60 -rss_limit_mb=2048 -max_len=4096 -print_final_stats=1 \
               -artifact_prefix=$(FUZZ_DIR)/ $(FUZZ_CORPUS)

.PHONY: fuzz fuzz-ci fuzz-build

$(FUZZ_BIN): fuzz/fuzz_fba_dec.c $(LIB_SRCS) $(wildcard include/*.h) $(wildcard src/*.h)
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_CFLAGS) -o $@ fuzz/fuzz_fba_dec.c $(LIB_SRCS)

$(FUZZ_STAMP): $(TOOL) fuzz/seeds.sh $(wildcard $(SHARED)/data/fap/*/*.fap)
	@rm -rf $(FUZZ_CORPUS)
	sh fuzz/seeds.sh $(TOOL) $(SHARED) $(FUZZ_CORPUS)
	@touch $@

fuzz-build: $(FUZZ_BIN) $(FUZZ_STAMP)

fuzz-ci: fuzz-build
	$(FUZZ_RUN) -max_total_time=$(FUZZ_CI_TIME)
	@echo "fuzz-ci: no crash in $(FUZZ_CI_TIME) s"

fuzz: fuzz-build
	$(FUZZ_RUN) -max_total_time=$(FUZZ_TIME)

TEST_TARGETS += fuzz-ci

# ---- decoder sizes (the decoder's make file; the encoder's are in fba.mk) --------------------
#   make size-fbadec   sizeof of the decoder context and its structs, host and cross (AVR,
#                      Cortex-M0+), and the flash of the decoder objects (-Os)
FBADEC_SIZEOF_SRC := $(BUILD)/fbadec_sizeof.c
FBADEC_OBJS := src/fba_dec.c src/fba_bitr.c src/fba_arith_dec.c
$(FBADEC_SIZEOF_SRC): include/pepfap_fba_dec.h include/pepfap.h
	@mkdir -p $(dir $@)
	@printf '#include "pepfap.h"\nconst char sizeof_pepfap_fba_dec_t[sizeof(pepfap_fba_dec_t)];\nconst char sizeof_pepfap_fba_rx_t[sizeof(pepfap_fba_rx_t)];\nconst char sizeof_pepfap_fba_dec_core_t[sizeof(pepfap_fba_dec_core_t)];\nconst char sizeof_pepfap_fba_dec_info_t[sizeof(pepfap_fba_dec_info_t)];\nconst char sizeof_pepfap_fba_dec_stats_t[sizeof(pepfap_fba_dec_stats_t)];\n' > $@

.PHONY: size-fbadec
size-fbadec: $(FBADEC_SIZEOF_SRC)
	@echo "== FBA decoder (bytes): host, avr (atmega328p), cortex-m0+"
	@for t in host avr m0; do \
	  case $$t in host) cc="$(call target_cc,host)"; nm=$(TARGET_NM_host); sz=$(TARGET_SIZE_host);; \
	    avr) cc="$(call target_cc,avr328p)"; nm=$(TARGET_NM_avr328p); sz=$(TARGET_SIZE_avr328p);; \
	    m0) cc="$(call target_cc,m0plus)"; nm=$(TARGET_NM_m0plus); sz=$(TARGET_SIZE_m0plus);; esac; \
	  $$cc -std=c99 -Iinclude -fcommon -c $(FBADEC_SIZEOF_SRC) -o $(BUILD)/fbadec_sizeof_$$t.o && \
	  $$nm -S $(BUILD)/fbadec_sizeof_$$t.o | grep ' sizeof_' | while read a s k n; do \
	    printf "  %-5s %-28s %d\n" $$t $${n#sizeof_} $$((0x$$s)); done; \
	  flash=0; for f in $(FBADEC_OBJS); do \
	    $$cc -std=c99 -Iinclude -Os -ffunction-sections -c $$f -o $(BUILD)/fbadec_$$t.o && \
	    flash=$$((flash + $$($$sz $(BUILD)/fbadec_$$t.o | awk 'NR==2 {print $$1 + $$2}'))); done; \
	  printf "  %-5s %-28s %d\n" $$t "flash (fba_dec+bitr+arith)" $$flash; \
	done
	@echo "  plus the caller's input buffer (one frame + 8 bytes; PEPFAP_FBA_FRAME_BYTES_MAX + 8 hold any frame of pepfap's encoder) and, for"
	@echo "  inter streams, model memory: 2 bytes x (2 x inter range + 1) per coded FAP (SPEC.md 5)"

SIZE_TARGETS += size-fbadec

# ---- decoder vectors on AVR (tests/vec_fbadec.c; test-cross runs it on native, i686, s390x) ----
#   make test-avr-fbadec   ATmega1284P under simavr: 16-bit int, 8-bit core (cross.mk's ELF rule)
.PHONY: test-avr-fbadec
$(BUILD)/cross/avr-sim/vec_fbadec.elf: tests/golden/golden_fba.h

test-avr-fbadec: $(BUILD)/cross/avr-sim/vec_fbadec.elf
	@$(SIMAVR_VEC) $(AVR_VEC_MCU) $<

TEST_TARGETS += test-avr-fbadec

# ---- receiver configuration cycles on the ATmega328P (bench/avr/rx_cycles.c, simavr) ----------
#   make bench-rx-avr   the 17 FAPs of the hobby face kept, a stream of RX_FAP encoded with
#                       RX_ENC (default: the 328P link, intra-only + CRC), fed in 16-byte pieces:
#                       cycles of every poll() that returns a frame (max, mean); not a test
RX_FAP ?= $(SHARED)/data/fap/xface/joy.fap
RX_ENC ?= --profile intra --integrity --quant 1
RX_PIECE ?= 16
RX_DIR := $(BUILD)/bench-rx
.PHONY: bench-rx-avr
bench-rx-avr: $(TOOL)
	@mkdir -p $(RX_DIR)
	$(TOOL) encode $(RX_FAP) -o $(RX_DIR)/s.fba $(RX_ENC)
	@{ echo '#include <avr/pgmspace.h>'; \
	   case "$(RX_ENC)" in *--integrity*) echo '#define RX_FLAGS PEPFAP_FBADEC_INTEGRITY';; *) echo '#define RX_FLAGS 0';; esac; \
	   echo 'static const uint8_t rx_stream[] PROGMEM = {'; od -An -v -tu1 $(RX_DIR)/s.fba | sed 's/\([0-9][0-9]*\)/\1,/g'; echo '};'; } > $(RX_DIR)/rx_stream.h
	$(call target_cc,avr328p) -std=c99 -Os -ffunction-sections -fdata-sections -Wl,--gc-sections -Iinclude \
	  -DRX_PIECE=$(RX_PIECE) -I$(RX_DIR) $(SIMAVR_INC) -o $(RX_DIR)/rx_cycles.elf bench/avr/rx_cycles.c $(LIB_SRCS)
	@$(TARGET_SIZE_avr328p) $(RX_DIR)/rx_cycles.elf | tail -1
	@$(SIMAVR) -t 300 atmega328p $(RX_DIR)/rx_cycles.elf | grep '^RX'
