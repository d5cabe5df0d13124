# SPDX-License-Identifier: Zlib
# tests/vec_asm.c: the codec's inline-asm arithmetic primitives (fba_mulhi16, divmod_small,
# fba_scale_preinv) against the plain product / division: make test-avr (simavr, the AVR asm)
# and make test-cross (host, i686, s390x: the C). mk/cross.mk has expanded VEC_AVR into
# AVR_VEC_BINS already (:=), so both are extended here (as mk/link.mk does).
VEC_AVR += tests/vec_asm.c
AVR_VEC_BINS += $(BUILD)/cross/avr-sim/vec_asm.elf
test-avr: $(BUILD)/cross/avr-sim/vec_asm.elf
