# SPDX-License-Identifier: Zlib
# Cross builds of the library (issue 2, item 7), the flash/RAM report, the symbol check, and the
# cross-target vector runs.
#
#   make size               library for AVR (ATmega328P) and Cortex-M0+/M4, -Os, the host -Werror
#                           warning set; prints flash (text+rodata+data) and RAM (data+bss, plus
#                           rodata on AVR, where const data not in PROGMEM is copied to RAM) per
#                           object and in total
#   make check-lib-symbols  fails if a library object (host or cross) references the heap, stdio,
#                           libm or soft-float helpers; the host library is also compiled once with
#                           -mgeneral-regs-only (x86), which rejects any floating-point operation
#   make test-avr           the programs listed in VEC_AVR (tests/vec_core.c) on AVR under simavr
#   make test-cross         every tests/vec_*.c (a self-contained program: own main, no CMocka,
#                           prints "N passed, N failed", exit status != 0 on failure) built with
#                           the library for the host, i686 (32-bit, qemu-i386) and s390x
#                           (big-endian, qemu-s390x) and run
#
# Objects: $(BUILD)/cross/TARGET/obj/*.o; vector programs: $(BUILD)/cross/TARGET/vec_*.

CROSS_CFLAGS = -std=c99 $(WARN) -Iinclude -ffunction-sections -fdata-sections -Os

# The library's cross builds, by short name, from the toolchain table (mk/targets.mk).
# i686: no SSE/x87 registers at all, so a float operation in the library is a compile error
CROSS_CC_avr    := $(call target_cc,avr328p)
CROSS_CC_m0plus := $(call target_cc,m0plus)
CROSS_CC_m4     := $(call target_cc,m4)
CROSS_CC_i686   := $(call target_cc,i686) -mgeneral-regs-only
CROSS_CC_s390x  := $(call target_cc,s390x)
CROSS_NM_avr    := $(TARGET_NM_avr328p)
CROSS_NM_m0plus := $(TARGET_NM_m0plus)
CROSS_NM_m4     := $(TARGET_NM_m4)
CROSS_NM_i686   := $(TARGET_NM_i686)
CROSS_NM_s390x  := $(TARGET_NM_s390x)
CROSS_SIZE_avr    := $(TARGET_SIZE_avr328p)
CROSS_SIZE_m0plus := $(TARGET_SIZE_m0plus)
CROSS_SIZE_m4     := $(TARGET_SIZE_m4)

FIRMWARE_TARGETS := avr m0plus m4
LINUX_TARGETS    := i686 s390x

# How to run a Linux vector program per target (native: directly).
VEC_RUN_native := $(TARGET_RUN_host)
VEC_RUN_i686   := $(TARGET_RUN_i686)
VEC_RUN_s390x  := $(TARGET_RUN_s390x)
VEC_CC_native   = $(call target_cc,host)
VEC_CC_i686    := $(call target_cc,i686)
VEC_CC_s390x   := $(call target_cc,s390x)
VEC_CFLAGS      = -std=c99 -D_DEFAULT_SOURCE -Wall -Wextra -Wpedantic -Werror -Wshadow -Iinclude -Itests -O2

VEC_SRCS := $(sort $(wildcard tests/vec_*.c))

define cross_objs
$(BUILD)/cross/$(1)/obj/%.o: src/%.c $$(wildcard include/*.h) $$(wildcard src/*.h)
	@mkdir -p $$(dir $$@)
	$$(CROSS_CC_$(1)) $$(CROSS_CFLAGS) -c $$< -o $$@
CROSS_OBJS_$(1) := $$(LIB_SRCS:src/%.c=$(BUILD)/cross/$(1)/obj/%.o)
$(BUILD)/cross/$(1)/libpepfap.a: $$(CROSS_OBJS_$(1))
	rm -f $$@
	$$(AR) rcs $$@ $$^
endef
$(foreach t,$(FIRMWARE_TARGETS) $(LINUX_TARGETS),$(eval $(call cross_objs,$(t))))

# native vector programs link the host library
VEC_LIB_native := $(LIB)
VEC_LIB_i686   := $(BUILD)/cross/i686/libpepfap.a
VEC_LIB_s390x  := $(BUILD)/cross/s390x/libpepfap.a

define vec_prog
$(BUILD)/cross/$(1)/$(2): tests/$(2).c $$(VEC_LIB_$(1)) $$(wildcard tests/*.h)
	@mkdir -p $$(dir $$@)
	$$(VEC_CC_$(1)) $$(VEC_CFLAGS) -o $$@ $$< $$(VEC_LIB_$(1)) -lm
VEC_BINS += $(BUILD)/cross/$(1)/$(2)
endef
VEC_BINS :=
$(foreach t,native $(LINUX_TARGETS),$(foreach v,$(VEC_SRCS:tests/%.c=%),$(eval $(call vec_prog,$(t),$(v)))))

.PHONY: size-lib check-lib-symbols test-cross

# Per object: flash and RAM from the section table (size -A). $(1) = target, $(2) = 1 on AVR.
SIZE_AWK = 'function flush() { if (obj != "") { printf "  %-28s %7d %6d\n", obj, fl, ram; tf += fl; tr += ram; \
    if (obj ~ /^(pep|expr|fap_info|fap_frame|pepfap_tables)\.o$$/) { cf += fl; cr += ram } } } \
  /:$$/ { flush(); obj = $$1; sub(/^.*\//, "", obj); sub(/:$$/, "", obj); fl = 0; ram = 0; next } \
  $$1 ~ /^\.(comment|note|debug|ARM|stab|gnu)/ { next } \
  $$1 ~ /^\.bss/ { ram += $$2; next } \
  $$1 ~ /^\.data/ { fl += $$2; ram += $$2; next } \
  $$1 ~ /^\.rodata/ { fl += $$2; if (avr) ram += $$2; next } \
  $$1 ~ /^\.(text|progmem)/ { fl += $$2; next } \
  END { flush(); printf "  %-28s %7d %6d\n", "TOTAL", tf, tr; \
    printf "  %-28s %7d %6d\n", "core: pep_to_fap+expressions", cf, cr }'

size-lib: $(foreach t,$(FIRMWARE_TARGETS),$(CROSS_OBJS_$(t)))
	@for t in $(FIRMWARE_TARGETS); do \
	  case $$t in avr) sz="$(CROSS_SIZE_avr)"; avr=1; what="$(CROSS_CC_avr) -Os";; \
	    m0plus) sz="$(CROSS_SIZE_m0plus)"; avr=0; what="$(CROSS_CC_m0plus) -Os";; \
	    m4) sz="$(CROSS_SIZE_m4)"; avr=0; what="$(CROSS_CC_m4) -Os";; esac; \
	  echo "== libpepfap for $$t ($$what)"; \
	  printf "  %-28s %7s %6s\n" object flash RAM; \
	  $$sz -A $(BUILD)/cross/$$t/obj/*.o | awk -v avr=$$avr $(SIZE_AWK); \
	done
	@echo "(flash = text + rodata + data; RAM = data + bss, + rodata on AVR, where const data outside"
	@echo " PROGMEM is copied to RAM at start-up. Static data only; the core is pep, expr, fap_info,"
	@echo " fap_frame and pepfap_tables: what a firmware frame loop of pep_to_fap() links)"

SIZE_TARGETS += size-lib

# Forbidden undefined symbols: heap, stdio, libm, soft-float (libgcc, AEABI, avr-libc).
FORBIDDEN_SYMS = '^(malloc|calloc|realloc|free|aligned_alloc|posix_memalign|memalign|strdup|strndup)$$|printf|scanf|^(f?puts|putc|fputc|putchar|getc|fgetc|getchar|fgets|gets|fopen|fdopen|fclose|fread|fwrite|fflush|fseek|ftell|perror|setvbuf|stdin|stdout|stderr|_IO_.*)$$|^(sqrt|sin|cos|tan|pow|exp|log|floor|ceil|fabs|round|lround|llround|fmod|ldexp|frexp)[fl]?$$|^__aeabi_(f|d|cf|cd|cdr)|^__aeabi_[ilu]+2[fd]$$|^__(add|sub|mul|div|neg|cmp|eq|ne|lt|le|gt|ge|unord)[sdtx]f[0-9]$$|^__float|^__fix|^__extend|^__trunc[sdtx]f|^__fp_|^__pow[a-z]*[sd]f'

GENREG_OBJS := $(LIB_SRCS:src/%.c=$(BUILD)/genreg/%.o)
$(BUILD)/genreg/%.o: src/%.c $(wildcard include/*.h) $(wildcard src/*.h)
	@mkdir -p $(dir $@)
	$(CC) -std=c99 $(WARN) -Iinclude -O2 -mgeneral-regs-only -c $< -o $@

check-lib-symbols: $(LIB) $(foreach t,$(FIRMWARE_TARGETS) $(LINUX_TARGETS),$(CROSS_OBJS_$(t))) \
                   $(if $(filter x86_64 i%86,$(shell uname -m)),$(GENREG_OBJS))
	@bad=0; \
	check() { out=$$($$1 -u $$2 | awk '{print $$NF}' | grep -E $(FORBIDDEN_SYMS) | sort -u | tr '\n' ' '); \
	  if [ -n "$$out" ]; then echo "check-lib-symbols: $$2 references: $$out"; bad=1; fi; }; \
	for o in $(LIB_OBJS); do check nm $$o; done; \
	for t in $(FIRMWARE_TARGETS) $(LINUX_TARGETS); do \
	  case $$t in avr) n=$(CROSS_NM_avr);; m0plus) n=$(CROSS_NM_m0plus);; m4) n=$(CROSS_NM_m4);; \
	    i686) n=$(CROSS_NM_i686);; s390x) n=$(CROSS_NM_s390x);; esac; \
	  for o in $(BUILD)/cross/$$t/obj/*.o; do check $$n $$o; done; done; \
	[ $$bad -eq 0 ] && echo "check-lib-symbols: no heap, stdio, libm or float symbols in $(words $(LIB_OBJS)) objects x 6 builds (host, avr, m0plus, m4, i686, s390x); host also builds with -mgeneral-regs-only"; \
	exit $$bad

test-cross: $(VEC_BINS)
	@set -e; if [ -z "$(VEC_BINS)" ]; then echo "test-cross: no tests/vec_*.c"; exit 0; fi; \
	for t in native $(LINUX_TARGETS); do \
	  case $$t in native) run="";; i686) run="$(VEC_RUN_i686)";; s390x) run="$(VEC_RUN_s390x)";; esac; \
	  for v in $(VEC_SRCS:tests/%.c=%); do \
	    printf "== %s on %s: " $$v $$t; \
	    out=$$($$run $(BUILD)/cross/$$t/$$v 2>&1) || { echo "FAILED"; echo "$$out" | tail -20; exit 1; }; \
	    echo "$$out" | tail -1; done; done; \
	echo "test-cross: all vector programs passed on native, i686 and s390x"

# AVR vector runs (16-bit int, 8-bit core) under simavr. Opt-in per program: append to VEC_AVR
# (a program must fit the ATmega1284P: 128 KB flash, 16 KB RAM; golden data is in RAM on AVR).
# The simulation ends when vec_report() sleeps with interrupts off; its last line is checked
# (scripts/sim/avr_vec.sh, the runner of every AVR vector stage).
VEC_AVR += tests/vec_core.c tests/vec_anim.c
AVR_VEC_MCU := $(patsubst -mmcu=%,%,$(TARGET_ARCH_avr1284p))
AVR_VEC_BINS := $(patsubst tests/%.c,$(BUILD)/cross/avr-sim/%.elf,$(VEC_AVR))
$(BUILD)/cross/avr-sim/%.elf: tests/%.c $(LIB_SRCS) $(wildcard include/*.h) $(wildcard src/*.h) $(wildcard tests/*.h)
	@mkdir -p $(dir $@)
	$(call target_cc,avr1284p) -std=c99 -Wall -Wextra -Wpedantic -Werror -Wshadow -Iinclude -Itests -Os \
	  -ffunction-sections -fdata-sections -Wl,--gc-sections -o $@ $< $(LIB_SRCS)

.PHONY: test-avr
test-avr: $(AVR_VEC_BINS)
	@$(SIMAVR_VEC) $(AVR_VEC_MCU) $(AVR_VEC_BINS)

TEST_TARGETS += check-lib-symbols test-cross test-avr
CLEAN_FILES +=

# The port hook (include/pepfap_port.h): the library and two vector programs built with
# -DPEPFAP_PORT_CONFIG='"port_config.h"' (tests/port/: tables in a section of their own, every
# flash read through a counting reader). Checks: the generated tables, the servo channels and
# the library's own const tables are in that section; the vectors pass through the readers, and
# reads were counted; a configuration with PEPFAP_FLASH but no readers does not compile.
PORT_DIR    := $(BUILD)/port
PORT_DEFS   := -Itests/port -DPEPFAP_PORT_CONFIG='"port_config.h"'
PORT_OBJS   := $(LIB_SRCS:src/%.c=$(PORT_DIR)/obj/%.o)
$(PORT_DIR)/obj/%.o: src/%.c $(wildcard include/*.h) $(wildcard src/*.h) tests/port/port_config.h
	@mkdir -p $(dir $@)
	$(CC) -std=c99 $(WARN) -Iinclude $(PORT_DEFS) -O2 -c $< -o $@
$(PORT_DIR)/vec_%: tests/vec_%.c $(PORT_OBJS) tests/port/port_reads.c $(wildcard tests/*.h)
	$(CC) $(VEC_CFLAGS) $(PORT_DEFS) -o $@ $< tests/port/port_reads.c $(PORT_OBJS) -lm

.PHONY: test-port
test-port: $(PORT_DIR)/vec_core $(PORT_DIR)/vec_servo $(PORT_OBJS)
	@set -e; for o in pepfap_tables servo fba_syntax fap_lr anim; do \
	  h=$$(objdump -h $(PORT_DIR)/obj/$$o.o | awk '$$2 == ".pepfap_flash" { print $$3 }'); n=$$((0x$${h:-0})); \
	  [ "$$n" -gt 0 ] || { echo "test-port: $$o.o has no .pepfap_flash section: PEPFAP_FLASH ignored"; exit 1; }; \
	  echo "test-port: $$o.o: $$n bytes in .pepfap_flash"; done
	@set -e; for v in vec_core vec_servo; do \
	  out=$$($(PORT_DIR)/$$v 2>&1) || { echo "test-port: $$v FAILED"; echo "$$out" | tail -20; exit 1; }; \
	  echo "$$out" | grep -Eq '^[0-9]+ passed, 0 failed' || { echo "test-port: $$v: no '0 failed' line"; exit 1; }; \
	  reads=$$(echo "$$out" | sed -n 's/^port reads: //p'); \
	  [ -n "$$reads" ] && [ "$$reads" -gt 0 ] || { echo "test-port: $$v: no read went through the port's readers"; exit 1; }; \
	  echo "test-port: $$v: $$(echo "$$out" | grep -E '^[0-9]+ passed' | tail -1) through the port readers ($$reads reads)"; done
	@if $(CC) -std=c99 -Iinclude -Itests/port -DPEPFAP_PORT_CONFIG='"port_incomplete.h"' -fsyntax-only src/pep.c 2>$(PORT_DIR)/incomplete.log; then \
	  echo "test-port: a port with PEPFAP_FLASH and no readers compiled"; exit 1; fi; \
	grep -q 'must define PEPFAP_RD_U8/U16/U32 and PEPFAP_RD_OBJ' $(PORT_DIR)/incomplete.log || \
	  { echo "test-port: the incomplete port failed for another reason:"; cat $(PORT_DIR)/incomplete.log; exit 1; }; \
	echo "test-port: a port with PEPFAP_FLASH but no readers is refused (#error)"

TEST_TARGETS += test-port
