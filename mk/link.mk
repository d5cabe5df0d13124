# SPDX-License-Identifier: Zlib
# The firmware link encoder (src/fba_link_enc.c, include/pepfap_fba_link.h; issue 11).
#   tests/test_fba_link.c   unit test (make unit-tests): the general encoder's bytes, decoded back
#   tests/vec_link.c        make test-cross (host, i686, s390x) and make test-avr (simavr, 16-bit
#                           int): the same bytes and the pinned stream hashes on every target
#   make bench-link-avr     cycles on the ATmega328P (mk/bench.mk, bench/avr/link_cycles.c)
# mk/cross.mk has expanded VEC_AVR into AVR_VEC_BINS already (:=), so both are extended here.
VEC_AVR += tests/vec_link.c
AVR_VEC_BINS += $(BUILD)/cross/avr-sim/vec_link.elf
test-avr: $(BUILD)/cross/avr-sim/vec_link.elf

# The link encoder built with PEPFAP_FBA_LINK_REPACK=1 (a start-code emulation repacked, not coded
# again): tests/test_fba_link.c and tests/test_fba_link_emul.c (the retries) against it (the
# object given first, so the library's is not linked), with the sanitizers.
LINK_SAN := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
LINK_REPACK_BINS := $(BUILD)/link/test_fba_link_repack $(BUILD)/link/test_fba_link_emul_repack
$(LINK_REPACK_BINS): $(BUILD)/link/%_repack: tests/%.c src/fba_link_enc.c $(LIB) $(wildcard include/*.h) $(wildcard src/*.h)
	@mkdir -p $(dir $@)
	$(CC) $(HOST_CFLAGS) -Wno-conversion -O1 -g $(LINK_SAN) -DPEPFAP_FBA_LINK_REPACK=1 -Itests -o $@ \
	  $< src/fba_link_enc.c $(LIB) $(TEST_LIBS)
.PHONY: test-link-repack
test-link-repack: $(LINK_REPACK_BINS)
	@for t in $^; do echo "== $$t (PEPFAP_FBA_LINK_REPACK=1, ASan + UBSan)"; ./$$t || exit 1; done
TEST_TARGETS += test-link-repack
