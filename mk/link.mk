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
