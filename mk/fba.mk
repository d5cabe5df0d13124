# FBA encoder (issue 3, encoder half): bench, AVR vector run, context sizes.
#
#   make bench-fba      build/bench_fba over every shared .fap file: bits per frame, kbit/s,
#                       reconstruction error, context RAM, per profile and fap_quant (Markdown)
#   make test-avr-fba   tests/vec_fba.c (golden streams) on an ATmega1284P under simavr: 16-bit int
#   make size-fba       sizeof of every encoder context, host and cross (AVR, Cortex-M0+)

BENCH_FBA := $(BUILD)/bench_fba

$(BENCH_FBA): bench/fba_bits.c $(TOOLLIB) $(LIB) $(wildcard include/*.h) tools/pepfap/fapfile.h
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
