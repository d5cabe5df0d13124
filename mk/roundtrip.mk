# SPDX-License-Identifier: Zlib
# Round trip is a test (issue 10, item 5).
#
#   make test-roundtrip   10^5 random frames (every profile, fap_quant 0..31, start codes on/off,
#                         integrity on/off, built-in and random range tables, random masks,
#                         FAP 1 / FAP 2) through pepfap's encoder and decoder, checked against the
#                         quantiser rules of the spec (tests/roundtrip/rt_random.c); every 7th
#                         stream decoded again by tests/golden/fba_ref.py (the spec model, written
#                         from the spec alone) and checked the same way and against our decoder;
#                         every shared .fap file encoded by `pepfap encode` in 6 configurations
#                         (fap_quant 0..31 over the set) and checked by the spec model against the
#                         file's own values (what a decoder shows = the file's Xface meaning).
#   RT_CLAMP=syntax       the shared files may be clamped only where the syntax cannot code the
#                         value (issue 10: "never clamp a value the syntax can code");
#                         (default); RT_CLAMP=default also to the decoder's default intra ranges
#                         (--builtin-ranges); RT_CLAMP=main as well as unidirectional FAPs at >= 0
#                         (the encoder before issue 10: RT_CLAMP=main RT_MEANING=--flagged).
#   RT_MEANING=           what a decoder shows after every frame is the file's Xface meaning
#                         (unflagged = 0; issue 10 item 2; default); RT_MEANING=--flagged (the encoder before issue 10)
#                         checks only that the flagged FAPs are coded, each as the quantiser says;
#                         --lr: what is shown includes the reference decoder's left/right fill (spec
#                         5.4; enc's encoder codes a pair equal in a whole period by its left side).
#                         auto (default): --lr when `pepfap encode` relies on the fill (it then has
#                         --no-lr), else the Xface meaning without it.

RT_RANDOM := $(BUILD)/tests/rt_random
RT_DIR    := $(BUILD)/roundtrip
RT_CLAMP  ?= syntax
RT_MEANING ?= auto
RT_FILES  := $(sort $(wildcard $(SHARED)/data/fap/*/*.fap))
RT_CONFIGS ?= "--profile intra" "--profile intra --no-start-codes" "--profile inter" \
              "--profile inter --no-start-codes --intra-period 0" \
              "--profile inter --integrity --intra-period 10" "--profile intra --integrity"

$(RT_RANDOM): tests/roundtrip/rt_random.c tests/fba_testenc.h $(LIB) $(wildcard include/*.h)
	@mkdir -p $(dir $@)
	$(CC) $(HOST_CFLAGS) -Wno-conversion -Wno-unused-function -Itests -o $@ $< $(LIB) $(LDSAN)

FE_DUMP := $(BUILD)/tests/fe_dump
$(FE_DUMP): tests/roundtrip/fe_dump.c tests/fba_foreign.h tests/fba_testenc.h $(TOOLLIB) $(LIB) $(wildcard include/*.h)
	@mkdir -p $(dir $@)
	$(CC) $(HOST_CFLAGS) -Wno-conversion -Wno-unused-function -Itests -o $@ $< $(TOOLLIB) $(LIB) $(LDSAN) -lcmocka -lm

.PHONY: test-roundtrip test-roundtrip-files
test-roundtrip: $(RT_RANDOM) $(FE_DUMP) $(TOOL)
	@rm -rf $(RT_DIR)/random $(RT_DIR)/foreign && mkdir -p $(RT_DIR)/random $(RT_DIR)/foreign
	$(RT_RANDOM) -n 100000 -s 20261212 -d $(RT_DIR)/random -k 7
	PEPFAP_SHARED=$(SHARED) python3 tests/golden/fba_ref.py check-rt $(RT_DIR)/random
	@# the foreign encoder of tests/fba_foreign.h against the spec model (its expectations are what
	@# test_fba_foreign and the pending decoder tests assert)
	$(FE_DUMP) $(RT_DIR)/foreign $(RT_FILES)
	PEPFAP_SHARED=$(SHARED) python3 tests/golden/fba_ref.py check-rt $(RT_DIR)/foreign
	@$(MAKE) --no-print-directory test-roundtrip-files

# file i, configuration j: fap_quant (6 i + j) mod 32, so the 10 files x 6 cover 0..31
# (tests/cli/roundtrip_files.sh)
test-roundtrip-files: $(TOOL)
	@sh tests/cli/roundtrip_files.sh $(TOOL) $(BUILD) "$(RT_CLAMP)" "$(RT_MEANING)" $(RT_CONFIGS)

TEST_TARGETS += test-roundtrip

# Tests that wait for another branch's fix (tests/pending/*.c, not part of `make test`): each
# moves to tests/ once the branch it waits for is merged. `make test-pending` shows where they are.
PENDING_BINS := $(patsubst tests/%.c,$(BUILD)/tests/%,$(sort $(wildcard tests/pending/test_*.c)))
# (none at the moment: the dec- and enc-dependent CMocka tests moved to tests/ with the merge of dec).
# The checks below needed enc and dec together; with both merged they pass and run in make test.
.PHONY: test-pending
test-pending: $(PENDING_BINS) $(TOOL) $(RT_RANDOM)
	@mkdir -p $(RT_DIR); st=0; for t in $(PENDING_BINS); do echo "== $$t"; ./$$t || st=1; done; \
	echo "== rt_random with range-end frames (-x 100; PEPFAP_ERR_VALUE on legal frames: fixed on enc 86cd6ad; the lost last frames enc alone shows are fixed by dec 7b2e3e1)"; \
	$(RT_RANDOM) -n 200000 -s 3 -x 100 >$(RT_DIR)/extremes.log 2>&1 || st=1; tail -4 $(RT_DIR)/extremes.log; \
	echo "== test-roundtrip-files with the left/right fill (passes on enc 756bb43: c5abe20 codes pairs the decoder fills)"; \
	$(MAKE) --no-print-directory test-roundtrip-files RT_CLAMP=syntax RT_MEANING=--lr || st=1; \
	echo "== --builtin-ranges keeps the Xface meaning (fixed on enc 5abb8dd, passes there)"; \
	$(MAKE) --no-print-directory test-roundtrip-files RT_CLAMP=default RT_MEANING=--lr \
	  RT_CONFIGS='"--builtin-ranges --inter-range 3" "--builtin-ranges --profile intra"' || st=1; exit $$st
TEST_TARGETS += test-pending
