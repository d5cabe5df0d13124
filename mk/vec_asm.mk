# SPDX-License-Identifier: Zlib
# tests/vec_asm.c: the codec's inline-asm arithmetic primitives (fba_mulhi16, divmod_small,
# fba_scale_preinv) against the plain product / division: make test-avr (simavr, the AVR asm)
# and make test-cross (host, i686, s390x: the C). mk/cross.mk has expanded VEC_AVR into
# AVR_VEC_BINS already (:=), so both are extended here (as mk/link.mk does).
VEC_AVR += tests/vec_asm.c
AVR_VEC_BINS += $(BUILD)/cross/avr-sim/vec_asm.elf
test-avr: $(BUILD)/cross/avr-sim/vec_asm.elf

# The AVR vector programs of the asm code with -DPEPFAP_NO_AVR_ASM: the plain C of the inline asm
# (anim.c, pepfap_q14.h, the encoders, the decoder; not pep.c and servo.c: no switch there),
# compiled by avr-gcc (16-bit int), against the same pinned hashes and golden data as the asm.
AVR_C_VECS := vec_core vec_anim vec_asm vec_fba vec_fbadec vec_link
AVR_C_BINS := $(AVR_C_VECS:%=$(BUILD)/cross/avr-sim-c/%.elf)
$(BUILD)/cross/avr-sim-c/%.elf: tests/%.c $(LIB_SRCS) $(wildcard include/*.h) $(wildcard src/*.h) $(wildcard tests/*.h)
	@mkdir -p $(dir $@)
	$(call target_cc,avr1284p) -std=c99 -Wall -Wextra -Wpedantic -Werror -Wshadow -Iinclude -Itests -Os \
	  -DPEPFAP_NO_AVR_ASM -ffunction-sections -fdata-sections -Wl,--gc-sections -o $@ $< $(LIB_SRCS)
$(BUILD)/cross/avr-sim-c/vec_fba.elf: tests/golden/golden_fba.h

.PHONY: test-avr-c
test-avr-c: $(AVR_C_BINS)
	@$(SIMAVR_VEC) $(AVR_VEC_MCU) $(AVR_C_BINS)
TEST_TARGETS += test-avr-c
