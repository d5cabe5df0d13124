# Fuzzing the streaming FBA decoder with libFuzzer (clang, ASan + UBSan): fuzz/fuzz_fba_dec.c.
#
#   make fuzz-ci   bounded run (FUZZ_CI_TIME seconds, default 45), part of `make test`
#   make fuzz      longer run (FUZZ_TIME seconds, default 600) on the same corpus
#
# The seed corpus is generated at build time: every shared .fap file through `pepfap encode`
# (fuzz/seeds.sh). Crashes land in build/fuzz/ as crash-* / timeout-* files.

FUZZ_CC      ?= clang
FUZZ_DIR     := $(BUILD)/fuzz
FUZZ_BIN     := $(FUZZ_DIR)/fuzz_fba_dec
FUZZ_CORPUS  := $(FUZZ_DIR)/corpus
FUZZ_STAMP   := $(FUZZ_DIR)/seeds.stamp
FUZZ_CI_TIME ?= 45
FUZZ_TIME    ?= 600
FUZZ_CFLAGS  := -std=c99 -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -Iinclude
FUZZ_RUN     = $(FUZZ_BIN) -timeout=10 -rss_limit_mb=2048 -max_len=4096 -print_final_stats=1 \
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
