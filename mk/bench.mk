# SPDX-License-Identifier: Zlib
# Benchmarks (issue 6): `make bench` measures the frame path on the ATmega328P (simavr),
# Cortex-M0+/M4 (qemu-system-arm) and the host (callgrind), sizes and bit rates, then writes
# BENCHMARKS.md. Nothing here is part of `make test`; a part that cannot run reports "n/a".

BENCH_DIR   := $(BUILD)/bench
BENCH_RES   := $(BENCH_DIR)/results
BENCH_EMOT  := $(SHARED)/data/fap/crystal-ttvs/interpolation_emot.fap
BENCH_COMMON_SRCS := bench/bench_run.c bench/bench_codec.c
BENCH_HDRS  := $(wildcard bench/*.h) $(wildcard bench/avr/*.h) $(wildcard include/*.h) $(wildcard src/*.h)

# ---- host side: the sequence generator and the feature probe -------------------------------
# Links only the .fap reader, not the whole tool library.
$(BENCH_DIR)/gen_seq: bench/gen_seq.c $(TOOLLIB) $(LIB)
	@mkdir -p $(dir $@)
	$(CC) $(HOST_CFLAGS) -o $@ $< $(TOOLLIB) $(LIB) -lm

# Which library parts exist, from the host library's symbols (the harness builds without them).
$(BENCH_DIR)/bench_features.h: $(LIB) mk/bench.mk $(wildcard include/*.h)
	@mkdir -p $(dir $@)
	@{ syms=$$(nm -g --defined-only $(LIB) 2>/dev/null | awk '{print $$3}'); \
	   has() { printf '#ifndef %s\n#define %s %s\n#endif\n' $$1 $$1 \
	     $$(echo "$$syms" | grep -qx "$$2" && echo 1 || echo 0); }; \
	   has BENCH_HAVE_PEP_TO_FAP pep_to_fap; \
	   has BENCH_HAVE_ENCODER pepfap_fba_enc_frame; \
	   hastype() { printf '#ifndef %s\n#define %s %s\n#endif\n' $$1 $$1 \
	     $$(cat include/*.h | grep -q "} $$2;" && echo 1 || echo 0); }; \
	   hastype BENCH_HAVE_DECODER pepfap_fba_dec_t; \
	   hastype BENCH_HAVE_SERVO pepfap_servo_t; \
	 } > $@.tmp && mv $@.tmp $@

$(BENCH_DIR)/seq_emot.c: $(BENCH_EMOT) $(BENCH_DIR)/gen_seq
	$(BENCH_DIR)/gen_seq --name emot --fap $< -o $@
$(BENCH_DIR)/seq_emot_pep.c: $(BENCH_EMOT) $(BENCH_DIR)/gen_seq
	$(BENCH_DIR)/gen_seq --name emot --only pep --fap $< -o $@
$(BENCH_DIR)/seq_emot_fap.c: $(BENCH_EMOT) $(BENCH_DIR)/gen_seq
	$(BENCH_DIR)/gen_seq --name emot --only fap --stride 2 --fap $< -o $@

# The serial demo's default script, played on the host into a PEP table.
BENCH_DEMO_SRCS := $(wildcard examples/serial_demo/script.c)
$(BENCH_DIR)/demo_peps: bench/demo_peps.c $(BENCH_DEMO_SRCS) $(wildcard examples/serial_demo/*.h) $(LIB)
	@mkdir -p $(dir $@)
	$(CC) $(HOST_CFLAGS) -Iexamples/serial_demo -o $@ $< $(BENCH_DEMO_SRCS) $(LIB)
$(BENCH_DIR)/demo_peps.txt: $(BENCH_DIR)/demo_peps
	$< > $@.tmp && mv $@.tmp $@
$(BENCH_DIR)/seq_demo.c: $(BENCH_DIR)/demo_peps.txt $(BENCH_DIR)/gen_seq
	$(BENCH_DIR)/gen_seq --name demo --pep-table $< -o $@

# Slow inputs for the worst-case rows (issue 11 item 2): generated on the target (bench/slow.h),
# so the sources are copied into place, not generated. Own programs (avr328p_slow, ...), so that the table
# sequences' programs and their numbers stay as they are.
BENCH_SLOW := slowpep slowfap
$(BENCH_DIR)/seq_slow%.c: bench/seq_slow%.c bench/slow.h
	@mkdir -p $(dir $@)
	cp $< $@

# Sequence lists: one C file per program, naming the bench_seq_* it links. $(1) are seq_*.c
# stems; emot_pep / emot_fap are halves of emot (symbol bench_seq_emot).
define bench_seqlist
	@mkdir -p $(dir $@)
	@{ echo '#include "bench.h"'; for s in $(1); do echo "extern const bench_seq_t bench_seq_$${s%_*p};"; done; \
	   printf 'const bench_seq_t *const bench_sequences[] = {'; \
	   for s in $(1); do printf '&bench_seq_%s, ' $${s%_*p}; done; echo 'NULL};'; } > $@
endef

# ---- AVR under simavr ------------------------------------------------------------------------
AVR_CC     ?= $(TARGET_CC_avr328p)
AVR_SIZE   ?= $(TARGET_SIZE_avr328p)
AVR_FLAGS   = -std=c99 $(WARN) -Os -DF_CPU=$(AVR_F_CPU) -ffunction-sections -fdata-sections
AVR_LDFLAGS = -Wl,--gc-sections -Wl,--undefined=_mmcu,--section-start=.mmcu=0x910000
BENCH_AVR_SRCS = $(BENCH_COMMON_SRCS) bench/avr/target.c $(LIB_SRCS)

# $(1) name, $(2) -mmcu, $(3) sequences, $(4) extra flags
define bench_avr
$(BENCH_DIR)/$(1)/seqlist.c: mk/bench.mk
	$$(call bench_seqlist,$(3))
$(BENCH_DIR)/$(1)/bench.elf: $(BENCH_AVR_SRCS) $(BENCH_HDRS) $(BENCH_DIR)/bench_features.h \
		$(BENCH_DIR)/$(1)/seqlist.c $(foreach s,$(3),$(BENCH_DIR)/seq_$(s).c)
	$(AVR_CC) -mmcu=$(2) $(AVR_FLAGS) $(4) -Iinclude -Ibench $(SIMAVR_INC) \
	  -include $(BENCH_DIR)/bench_features.h $(AVR_LDFLAGS) -o $$@ \
	  $(BENCH_AVR_SRCS) $(BENCH_DIR)/$(1)/seqlist.c $(foreach s,$(3),$(BENCH_DIR)/seq_$(s).c)
$(BENCH_RES)/$(1).txt: $(BENCH_DIR)/$(1)/bench.elf bench/run_avr.sh
	@mkdir -p $$(dir $$@)
	sh bench/run_avr.sh $(1) $$< > $$@.tmp && mv $$@.tmp $$@
endef
# The 328P's 32 KB flash holds one sequence at a time: one program per sequence. Its 2 KB of RAM
# cannot hold the INTER workspace (about 10 KB for the 40 PEP FAPs, SPEC.md section 5), so the
# INTER profile runs on the ATmega1284P: the same AVR core and instruction timings (2-byte PC,
# unlike the 2560), 16 KB RAM.
BENCH_SEQS := emot $(if $(BENCH_DEMO_SRCS),demo)
# interpolation_emot.fap's tables (about 25 KB) are split over two programs: PEP frames for
# pep_to_fap(), FAP frames for the encoder; even these (20 KB) and the codec do not fit 32 KB, so
# the 328P encodes every second frame (112 of 224). An INTRA_ONLY frame does not depend on the
# frames before it; the 1284P program encodes all 224 with the same core timing.
BENCH_328P := emot_pep emot_fap $(if $(BENCH_DEMO_SRCS),demo)
# The 328P programs encode INTRA_ONLY frames only (no INTER workspace), so they are built as a 328P
# firmware is (-DPEPFAP_FBA_ENC_INTRA_ONLY=1, as the serial demo): with the INTER code linked in,
# interpolation_emot.fap's FAP program no longer fits 32 KB.
BENCH_328P_ENC := -DBENCH_WORK_WORDS=0 -DPEPFAP_FBA_ENC_INTRA_ONLY=1
$(eval $(call bench_avr,avr328p_emot_pep,atmega328p,emot_pep,-DBENCH_WORK_WORDS=0 -DBENCH_HAVE_ENCODER=0))
$(eval $(call bench_avr,avr328p_emot_fap,atmega328p,emot_fap,$(BENCH_328P_ENC)))
$(eval $(call bench_avr,avr328p_demo,atmega328p,demo,$(BENCH_328P_ENC)))
$(eval $(call bench_avr,avr1284p,atmega1284p,$(BENCH_SEQS),-DBENCH_WORK_WORDS=6000))
$(eval $(call bench_avr,avr328p_slow,atmega328p,$(BENCH_SLOW),$(BENCH_328P_ENC)))
$(eval $(call bench_avr,avr1284p_slow,atmega1284p,$(BENCH_SLOW),-DBENCH_WORK_WORDS=6000))
bench-avr: $(foreach s,$(BENCH_328P),$(BENCH_RES)/avr328p_$(s).txt) $(BENCH_RES)/avr1284p.txt \
	$(BENCH_RES)/avr328p_slow.txt $(BENCH_RES)/avr1284p_slow.txt
.PHONY: bench-avr

# ---- Cortex-M0+ / M4 under qemu-system-arm ---------------------------------------------------
ARM_CC     ?= $(TARGET_CC_m4)
ARM_SIZE   ?= $(TARGET_SIZE_m4)
ARM_FLAGS   = -std=c99 $(WARN) -Os -mthumb -ffunction-sections -fdata-sections
ARM_M0_CPU := $(TARGET_ARCH_m0plus)
ARM_M4_CPU := $(TARGET_ARCH_m4) -mfloat-abi=soft
# System clock periods of the qemu boards (SysTick runs on them): microbit 16 MHz, mps2 25 MHz.
ARM_M0_TICK := -DBENCH_TICK_PS=62500u
ARM_M4_TICK := -DBENCH_TICK_PS=40000u
ARM_LDFLAGS = -nostartfiles --specs=nano.specs -Wl,--gc-sections -Lbench/arm
BENCH_ARM_SRCS = $(BENCH_COMMON_SRCS) bench/arm/target.c bench/arm/startup.c $(LIB_SRCS)

# $(1) name, $(2) cpu flags + workspace words, $(3) linker script, $(4) qemu machine, $(5) sequences
define bench_arm
$(BENCH_DIR)/$(1)/seqlist.c: mk/bench.mk
	$$(call bench_seqlist,$(5))
$(BENCH_DIR)/$(1)/bench.elf: $(BENCH_ARM_SRCS) $(BENCH_HDRS) $(BENCH_DIR)/bench_features.h \
		bench/arm/$(3) bench/arm/sections.ld \
		$(BENCH_DIR)/$(1)/seqlist.c $(foreach s,$(5),$(BENCH_DIR)/seq_$(s).c)
	$(ARM_CC) $(2) $(ARM_FLAGS) -Iinclude -Ibench -include $(BENCH_DIR)/bench_features.h \
	  $(ARM_LDFLAGS) -T bench/arm/$(3) -o $$@ \
	  $(BENCH_ARM_SRCS) $(BENCH_DIR)/$(1)/seqlist.c $(foreach s,$(5),$(BENCH_DIR)/seq_$(s).c)
$(BENCH_RES)/$(1).txt: $(BENCH_DIR)/$(1)/bench.elf bench/run_arm.sh bench/arm/count.awk
	@mkdir -p $$(dir $$@)
	sh bench/run_arm.sh $(1) $(4) $$< > $$@.tmp && mv $$@.tmp $$@
# The slow cross-check of the icount numbers: the same ELF counted from qemu's block trace.
$(BENCH_RES)/trace/$(1).txt: $(BENCH_DIR)/$(1)/bench.elf bench/run_arm.sh bench/arm/count.awk
	@mkdir -p $$(dir $$@)
	sh bench/run_arm.sh $(1) $(4) $$< trace > $$@.tmp && mv $$@.tmp $$@
endef
$(eval $(call bench_arm,m0plus,$(ARM_M0_CPU) $(ARM_M0_TICK) -DBENCH_WORK_WORDS=5200,microbit.ld,microbit,$(BENCH_SEQS)))
$(eval $(call bench_arm,m4,$(ARM_M4_CPU) $(ARM_M4_TICK) -DBENCH_WORK_WORDS=9000,mps2.ld,mps2-an386,$(BENCH_SEQS)))

$(eval $(call bench_arm,m0plus_slow,$(ARM_M0_CPU) $(ARM_M0_TICK) -DBENCH_WORK_WORDS=5200,microbit.ld,microbit,$(BENCH_SLOW)))
$(eval $(call bench_arm,m4_slow,$(ARM_M4_CPU) $(ARM_M4_TICK) -DBENCH_WORK_WORDS=9000,mps2.ld,mps2-an386,$(BENCH_SLOW)))

bench-arm: $(BENCH_RES)/m0plus.txt $(BENCH_RES)/m4.txt $(BENCH_RES)/m0plus_slow.txt $(BENCH_RES)/m4_slow.txt
# Not part of `make bench` (tens of minutes): compares with the icount results.
bench-arm-trace: $(BENCH_RES)/trace/m0plus.txt $(BENCH_RES)/trace/m4.txt
	sh bench/compare_trace.sh $(BENCH_RES) m0plus m4
.PHONY: bench-arm bench-arm-trace

# ---- host under callgrind --------------------------------------------------------------------
BENCH_HOST_SRCS = $(BENCH_COMMON_SRCS) bench/host/target.c
$(BENCH_DIR)/host/seqlist.c: mk/bench.mk
	$(call bench_seqlist,$(BENCH_SEQS))
$(BENCH_DIR)/host/bench: $(BENCH_HOST_SRCS) $(BENCH_HDRS) $(BENCH_DIR)/bench_features.h \
		$(BENCH_DIR)/host/seqlist.c $(foreach s,$(BENCH_SEQS),$(BENCH_DIR)/seq_$(s).c) $(LIB)
	$(CC) $(HOST_CFLAGS) -DBENCH_WORK_WORDS=9000 -Ibench -include $(BENCH_DIR)/bench_features.h -o $@ \
	  $(BENCH_HOST_SRCS) $(BENCH_DIR)/host/seqlist.c $(foreach s,$(BENCH_SEQS),$(BENCH_DIR)/seq_$(s).c) $(LIB)
$(BENCH_RES)/host.txt: $(BENCH_DIR)/host/bench bench/run_host.sh
	@mkdir -p $(dir $@)
	sh bench/run_host.sh host $< > $@.tmp && mv $@.tmp $@
bench-host: $(BENCH_RES)/host.txt
.PHONY: bench-host

# ---- sizes -----------------------------------------------------------------------------------
$(BENCH_RES)/sizes.txt: $(LIB_SRCS) $(BENCH_HDRS) $(BENCH_DIR)/bench_features.h bench/sizes.sh bench/sizeof_probe.c
	@mkdir -p $(dir $@)
	{ sh bench/sizes.sh avr328p $(BENCH_DIR)/bench_features.h $(AVR_SIZE) $(TARGET_NM_avr328p) $(AVR_CC) $(TARGET_ARCH_avr328p) $(AVR_FLAGS); \
	  sh bench/sizes.sh m0plus $(BENCH_DIR)/bench_features.h $(ARM_SIZE) $(TARGET_NM_m0plus) $(ARM_CC) $(ARM_M0_CPU) $(ARM_FLAGS); \
	  sh bench/sizes.sh m4 $(BENCH_DIR)/bench_features.h $(ARM_SIZE) $(TARGET_NM_m4) $(ARM_CC) $(ARM_M4_CPU) $(ARM_FLAGS); \
	  sh bench/sizes.sh host $(BENCH_DIR)/bench_features.h size nm $(CC) $(LIB_CFLAGS); } > $@.tmp && mv $@.tmp $@

# The frame path as a firmware, per target and profile; and the serial demo's firmware (SERIAL
# part, mk/demo.mk) where it is built. "SIZE ... what=elf:NAME config=..." lines.
# The INTRA_ONLY firmware is built as one would build it: the library without the INTER profile
# (PEPFAP_FBA_ENC_INTRA_ONLY, include/pepfap_fba_enc.h).
BENCH_SIZE_INTRA_FW = $(if $(filter inter,$*),,-DPEPFAP_FBA_ENC_INTRA_ONLY=1)
BENCH_SIZE_ELFS := avr328p_intra avr328p_inter m0plus_intra m0plus_inter m4_intra m4_inter \
                   avr328p_link avr328p_linkdemo m0plus_link m0plus_linkdemo
# bench/size_frame.c's BENCH_PROFILE: intra 0, inter 1, link 2 (the link encoder, q1 40 FAPs), linkdemo 3
# (the link encoder, the demo's link: q8 fitted CRC symmetric)
BENCH_SIZE_PROFILE = $(if $(filter inter,$*),1,$(if $(filter link,$*),2,$(if $(filter linkdemo,$*),3,0)))
$(BENCH_DIR)/size/avr328p_%.elf: bench/size_frame.c $(LIB_SRCS) $(BENCH_HDRS)
	@mkdir -p $(dir $@)
	$(AVR_CC) $(TARGET_ARCH_avr328p) $(AVR_FLAGS) -DBENCH_PROFILE=$(BENCH_SIZE_PROFILE) $(BENCH_SIZE_INTRA_FW) -Iinclude \
	  -Wl,--gc-sections -o $@ $< $(LIB_SRCS)
$(BENCH_DIR)/size/m0plus_%.elf: bench/size_frame.c bench/arm/startup.c $(LIB_SRCS) $(BENCH_HDRS)
	@mkdir -p $(dir $@)
	$(ARM_CC) $(ARM_M0_CPU) $(ARM_FLAGS) -DBENCH_PROFILE=$(BENCH_SIZE_PROFILE) $(BENCH_SIZE_INTRA_FW) -Iinclude \
	  $(ARM_LDFLAGS) -T bench/arm/microbit.ld -o $@ $< bench/arm/startup.c $(LIB_SRCS)
$(BENCH_DIR)/size/m4_%.elf: bench/size_frame.c bench/arm/startup.c $(LIB_SRCS) $(BENCH_HDRS)
	@mkdir -p $(dir $@)
	$(ARM_CC) $(ARM_M4_CPU) $(ARM_FLAGS) -DBENCH_PROFILE=$(BENCH_SIZE_PROFILE) $(BENCH_SIZE_INTRA_FW) -Iinclude \
	  $(ARM_LDFLAGS) -T bench/arm/mps2.ld -o $@ $< bench/arm/startup.c $(LIB_SRCS)
BENCH_DEMO_ELFS := $(if $(wildcard mk/demo.mk),$(BUILD)/demo/avr/serial_demo.elf $(BUILD)/demo/cm4/serial_demo.elf $(BUILD)/demo/cm4/serial_demo_inter.elf)
$(BENCH_RES)/elf_sizes.txt: $(foreach e,$(BENCH_SIZE_ELFS),$(BENCH_DIR)/size/$(e).elf) $(BENCH_DEMO_ELFS)
	@mkdir -p $(dir $@)
	@{ for e in $(BENCH_SIZE_ELFS); do \
	     t=$${e%_*}; p=$${e#*_}; case $$t in avr*) sz=$(AVR_SIZE);; *) sz=$(ARM_SIZE);; esac; \
	     $$sz $(BENCH_DIR)/size/$$e.elf | awk -v t=$$t -v p=$$p 'NR == 2 { printf "SIZE target=%s what=elf:frame_path config=%s text=%d data=%d bss=%d flash=%d ram=%d\n", t, p == "inter" ? "INTER,workspace-not-included" : p == "link" ? "link-encoder,q1,40-FAPs,start-codes" : p == "linkdemo" ? "link-encoder,demo-link:q8,fitted,CRC,symmetric" : "general-encoder,INTRA_ONLY,PEPFAP_FBA_ENC_INTRA_ONLY", $$1, $$2, $$3, $$1 + $$2, $$2 + $$3 }'; \
	   done; \
	   for e in $(BENCH_DEMO_ELFS); do \
	     case $$e in */avr/*) t=avr328p sz=$(AVR_SIZE);; *) t=m4 sz=$(ARM_SIZE);; esac; \
	     case $$e in *inter*) p='INTER,10KB-workspace';; *) p=INTRA_ONLY;; esac; \
	     $$sz $$e | awk -v t=$$t -v p=$$p 'NR == 2 { printf "SIZE target=%s what=elf:serial_demo config=%s text=%d data=%d bss=%d flash=%d ram=%d\n", t, p, $$1, $$2, $$3, $$1 + $$2, $$2 + $$3 }'; \
	   done; } > $@.tmp && mv $@.tmp $@
bench-sizes: $(BENCH_RES)/sizes.txt $(BENCH_RES)/elf_sizes.txt
.PHONY: bench-sizes

# ---- bits per frame: the encoder's table (bench/fba_bits.c, ENC) and the text/raw rows ------
BENCH_FAP_FILES = $(sort $(wildcard $(SHARED)/data/fap/*/*.fap))
$(BENCH_DIR)/text_bits: bench/text_bits.c bench/pep_table.h $(TOOLLIB) $(LIB) $(BENCH_DIR)/bench_features.h
	$(CC) $(HOST_CFLAGS) -include $(BENCH_DIR)/bench_features.h -o $@ $< $(TOOLLIB) $(LIB) -lm
$(BENCH_RES)/text_bits.txt: $(BENCH_DIR)/text_bits $(BENCH_FAP_FILES) $(if $(BENCH_DEMO_SRCS),$(BENCH_DIR)/demo_peps.txt)
	@mkdir -p $(dir $@)
	{ $(BENCH_DIR)/text_bits $(BENCH_FAP_FILES); \
	  if [ -n "$(BENCH_DEMO_SRCS)" ]; then $(BENCH_DIR)/text_bits --pep-table $(BENCH_DIR)/demo_peps.txt demo; fi; \
	} > $@.tmp && mv $@.tmp $@
$(BENCH_DIR)/link_bits: bench/link_bits.c bench/pep_table.h $(TOOLLIB) $(LIB)
	$(CC) $(HOST_CFLAGS) -o $@ $< $(TOOLLIB) $(LIB) -lm
$(BENCH_RES)/link_bits.txt: $(BENCH_DIR)/link_bits $(BENCH_FAP_FILES) $(if $(BENCH_DEMO_SRCS),$(BENCH_DIR)/demo_peps.txt)
	@mkdir -p $(dir $@)
	{ $(BENCH_DIR)/link_bits $(BENCH_EMOT); \
	  if [ -n "$(BENCH_DEMO_SRCS)" ]; then $(BENCH_DIR)/link_bits --pep-table $(BENCH_DIR)/demo_peps.txt demo; fi; \
	} > $@.tmp && mv $@.tmp $@
bench-bits: $(BENCH_RES)/text_bits.txt $(BENCH_RES)/link_bits.txt
.PHONY: bench-bits

# ---- the report ------------------------------------------------------------------------------
# Results are deterministic: they are re-measured when a program or a script changes.
BENCH_RESULTS = $(foreach s,$(BENCH_328P),$(BENCH_RES)/avr328p_$(s).txt) $(BENCH_RES)/avr1284p.txt $(BENCH_RES)/m0plus.txt \
	$(BENCH_RES)/avr328p_slow.txt $(BENCH_RES)/avr1284p_slow.txt $(BENCH_RES)/m0plus_slow.txt $(BENCH_RES)/m4_slow.txt \
	$(BENCH_RES)/m4.txt $(BENCH_RES)/host.txt $(BENCH_RES)/sizes.txt $(BENCH_RES)/elf_sizes.txt \
	$(BENCH_RES)/text_bits.txt $(BENCH_RES)/link_bits.txt
# The encoder's own table (bench/fba_bits.c and its rule in mk/fba.mk, the ENC part), when present.
ifneq ($(and $(wildcard bench/fba_bits.c),$(wildcard mk/fba.mk)),)
$(BENCH_RES)/fba_bits.md: $(BUILD)/bench_fba $(BENCH_FAP_FILES)
	@mkdir -p $(dir $@)
	$(BUILD)/bench_fba $(BENCH_FAP_FILES) > $@.tmp && mv $@.tmp $@
BENCH_RESULTS += $(BENCH_RES)/fba_bits.md
endif
bench-report: $(BENCH_RESULTS)
	AVR_CC='$(AVR_CC)' AVR_FLAGS='$(AVR_FLAGS)' ARM_CC='$(ARM_CC)' ARM_FLAGS='$(ARM_FLAGS)' \
	CC='$(CC)' LIB_CFLAGS='$(LIB_CFLAGS)' HOST_ARCH=$$(uname -m) BENCH_REV='$(BENCH_REV)' \
	  sh bench/report.sh $(BENCH_RES) BENCHMARKS.md
.PHONY: bench-report
BENCH_TARGETS += bench-report
CLEAN_FILES +=

# ---- the firmware link encoder on the ATmega328P (fw, issue 11) -------------------------------
# bench/avr/link_cycles.c: one link frame and the frame path pep_to_fap() + one link frame, over
# the demo script, the slow PEPs and the slow FAP frames, in the 40-FAP fap_quant-1 configuration
# and the serial demo's link (q8, fitted, CRC, symmetric); each frame's bytes compared with the
# general encoder's on the target (CHECK ... equal=). make bench-link-avr.
BENCH_LINK_SEQS := $(BENCH_DIR)/seq_slowpep.c $(BENCH_DIR)/seq_slowfap.c $(if $(BENCH_DEMO_SRCS),$(BENCH_DIR)/seq_demo.c)
$(BENCH_DIR)/link/link_cycles.elf: bench/avr/link_cycles.c $(BENCH_LINK_SEQS) $(LIB_SRCS) $(BENCH_HDRS)
	@mkdir -p $(dir $@)
	$(AVR_CC) -mmcu=atmega328p $(AVR_FLAGS) -DPEPFAP_FBA_ENC_INTRA_ONLY=1 $(if $(BENCH_DEMO_SRCS),-DLINK_HAVE_DEMO) \
	  -Iinclude -Ibench -Ibench/avr $(SIMAVR_INC) $(AVR_LDFLAGS) -o $@ $< $(BENCH_LINK_SEQS) $(LIB_SRCS)
$(BENCH_RES)/link_avr.txt: $(BENCH_DIR)/link/link_cycles.elf bench/run_avr.sh
	@mkdir -p $(dir $@)
	sh bench/run_avr.sh avr328p_link $< > $@.tmp && mv $@.tmp $@
# the same with PEPFAP_FBA_LINK_REPACK=1 (include/pepfap_fba_link.h)
$(BENCH_DIR)/link/link_cycles_repack.elf: bench/avr/link_cycles.c $(BENCH_LINK_SEQS) $(LIB_SRCS) $(BENCH_HDRS)
	@mkdir -p $(dir $@)
	$(AVR_CC) -mmcu=atmega328p $(AVR_FLAGS) -DPEPFAP_FBA_ENC_INTRA_ONLY=1 -DPEPFAP_FBA_LINK_REPACK=1 $(if $(BENCH_DEMO_SRCS),-DLINK_HAVE_DEMO) \
	  -Iinclude -Ibench -Ibench/avr $(SIMAVR_INC) $(AVR_LDFLAGS) -o $@ $< $(BENCH_LINK_SEQS) $(LIB_SRCS)
$(BENCH_RES)/link_avr_repack.txt: $(BENCH_DIR)/link/link_cycles_repack.elf bench/run_avr.sh
	@mkdir -p $(dir $@)
	sh bench/run_avr.sh avr328p_linkrepack $< > $@.tmp && mv $@.tmp $@
bench-link-avr: $(BENCH_RES)/link_avr.txt $(BENCH_RES)/link_avr_repack.txt
	@cat $^
.PHONY: bench-link-avr
# (a prerequisite line of its own: bench-report's list above was expanded when it was read)
bench-report: $(BENCH_RES)/link_avr.txt $(BENCH_RES)/link_avr_repack.txt
