# SPDX-License-Identifier: Zlib
# The serial demo (issue 4): examples/serial_demo on the host, its cross builds, `make demo`,
# and the end-to-end tests (test-e2e: script parser, pty link, fault injection).
#
#   make demo                          sender -> pty pair at 115200 baud -> pepfap listen -> build/demo.fap
#   make demo DEVICE=/dev/ttyUSB0      the sender on a real serial device (listen elsewhere)
#   make demo DEMO_FAST=1              no pacing (seconds instead of the script's 11 s)
#   make demo LISTEN_DEVICE=/dev/ttyUSB1   ... and the listener on another one
#   make demo VIEW=1                   ... and watch it live: http://127.0.0.1:8765/ (VIEW_PORT=)
#   make demo-size                     flash/RAM of the ATmega328P and Cortex-M4 firmware
#   make demo-avr-stack                stack high-water mark of the AVR build under simavr (slow)

DEMO_DIR    := examples/serial_demo
DEMO_HDRS   := $(wildcard $(DEMO_DIR)/*.h) $(wildcard include/*.h) host/tty.h host/fapfile.h
DEMO_CORE   := $(DEMO_DIR)/demo.c $(DEMO_DIR)/script.c
E2E         := $(BUILD)/e2e
DEMO_BAUD   ?= 115200
DEMO_FAST   ?=
DEVICE      ?=

# ---- host build ---------------------------------------------------------------------------------
SERIAL_DEMO := $(BUILD)/serial_demo
all: $(SERIAL_DEMO)
$(SERIAL_DEMO): $(DEMO_CORE) $(DEMO_DIR)/port_posix.c $(DEMO_HDRS) $(TOOLLIB) $(LIB)
	@mkdir -p $(dir $@)
	$(CC) $(HOST_CFLAGS) -I$(DEMO_DIR) -o $@ $(DEMO_CORE) $(DEMO_DIR)/port_posix.c $(TOOLLIB) $(LIB) $(LDSAN) -lm

# ---- tests --------------------------------------------------------------------------------------
E2E_SAN := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer

# Script parser and player, with the sanitizers (the library objects come from the plain build).
$(E2E)/test_script: tests/e2e/test_script.c $(DEMO_DIR)/script.c $(DEMO_HDRS) $(LIB)
	@mkdir -p $(dir $@)
	$(CC) $(HOST_CFLAGS) -Wno-conversion -I$(DEMO_DIR) -O1 -g $(E2E_SAN) -o $@ \
	  tests/e2e/test_script.c $(DEMO_DIR)/script.c $(LIB) $(TEST_LIBS)

# Pty pair with a paced, fault-injecting relay; received-vs-sent checker; offline fault measurement.
$(E2E)/ptylink: tests/e2e/ptylink.c host/tty.c host/tty.h
	@mkdir -p $(dir $@)
	$(CC) $(HOST_CFLAGS) -o $@ tests/e2e/ptylink.c host/tty.c -lutil
$(E2E)/fapcheck: tests/e2e/fapcheck.c tests/e2e/same_frame.h $(TOOLLIB) $(LIB) host/fapfile.h
	@mkdir -p $(dir $@)
	$(CC) $(HOST_CFLAGS) -o $@ tests/e2e/fapcheck.c $(TOOLLIB) $(LIB) -lm
$(E2E)/faultsim: tests/e2e/faultsim.c tests/e2e/same_frame.h $(DEMO_DIR)/script.c host/fbaio.c host/fbaio.h $(DEMO_HDRS) $(LIB)
	@mkdir -p $(dir $@)
	$(CC) $(HOST_CFLAGS) -I$(DEMO_DIR) -O1 -g $(E2E_SAN) -o $@ tests/e2e/faultsim.c $(DEMO_DIR)/script.c host/fbaio.c host/outfile.c $(LIB)

E2E_BINS := $(E2E)/test_script $(E2E)/ptylink $(E2E)/fapcheck $(E2E)/faultsim $(SERIAL_DEMO) $(TOOL)

.PHONY: test-e2e test-e2e-cortexm
test-e2e: $(E2E_BINS) test-e2e-cortexm
	@echo "== $(E2E)/test_script"
	@./$(E2E)/test_script
	@sh tests/e2e/run.sh $(BUILD)

# The Cortex-M4 firmware under qemu (mps2-an386, UART0 to a file) must send the very bytes the
# host build sends.
define cm4_vs_host # $(1) ELF, $(2) name, $(3) host flags
	@rm -f $(E2E)/cm4_$(2).fba
	@$(QEMU_M4) -t 60 $(1) -serial file:$(E2E)/cm4_$(2).fba > $(E2E)/qemu_$(2).log 2>&1
	@$(SERIAL_DEMO) --fast $(3) > $(E2E)/host_$(2).fba 2> /dev/null
	@cmp $(E2E)/host_$(2).fba $(E2E)/cm4_$(2).fba && echo "  $(2): $$(wc -c < $(E2E)/cm4_$(2).fba) bytes, identical"
endef
# Without qemu-system-arm (HAVE_QEMU_ARM, mk/targets.mk) the check says so and is skipped.
ifneq ($(HAVE_QEMU_ARM),)
test-e2e-cortexm: $(BUILD)/demo/cm4/serial_demo_qemu.elf $(BUILD)/demo/cm4/serial_demo_qemu_inter.elf $(SERIAL_DEMO)
	@echo "== Cortex-M4 firmware under qemu-system-arm -M mps2-an386: output equals the host's"
	@mkdir -p $(E2E)
	$(call cm4_vs_host,$(BUILD)/demo/cm4/serial_demo_qemu.elf,intra,)
	$(call cm4_vs_host,$(BUILD)/demo/cm4/serial_demo_qemu_inter.elf,inter,--inter)
else
test-e2e-cortexm:
	@echo "== Cortex-M4 firmware under qemu: SKIPPED, qemu-system-arm is not installed"
endif

# ---- make demo ----------------------------------------------------------------------------------
LISTEN_DEVICE ?=
VIEW ?=
VIEW_PORT ?= 8765
.PHONY: demo
demo: $(SERIAL_DEMO) $(TOOL) $(E2E)/ptylink
	@sh $(DEMO_DIR)/run_demo.sh $(BUILD) $(DEMO_BAUD) "$(DEMO_FAST)" "$(DEVICE)" "$(LISTEN_DEVICE)" "$(VIEW)" "$(VIEW_PORT)"

# ---- cross builds ---------------------------------------------------------------------------------
# The library sources go in whole; --gc-sections keeps what the demo uses.
DEMO_LIB_SRCS = $(LIB_SRCS)

AVR_DEMO_CC    ?= $(TARGET_CC_avr328p)
# The link encoder (pepfap_fba_link.h) with the demo link's one profile (q8, fitted), no general encoder.
AVR_DEMO_ANIM  ?= 0
AVR_DEMO_LINK   = -DDEMO_LINK_PROFILE=pepfap_fba_link_q8_fitted -DDEMO_LINK_QUANT=8 -DDEMO_LINK_FITTED=1
AVR_DEMO_FLAGS  = $(TARGET_ARCH_avr328p) -std=c99 $(WARN) -Os -mcall-prologues -DF_CPU=$(AVR_F_CPU) -DPEPFAP_FBA_ENC_INTRA_ONLY=1 -DDEMO_OUT_BYTES=128 -DPEPFAP_SERVO_CAL_CHANNELS=9 -DDEMO_ANIM=$(AVR_DEMO_ANIM) $(AVR_DEMO_LINK) \
                  -ffunction-sections -fdata-sections -Iinclude -I$(DEMO_DIR) -Wl,--gc-sections
AVR_DEMO_SRCS  = $(DEMO_CORE) $(DEMO_DIR)/port_avr.c $(DEMO_DIR)/pca9685.c $(DEMO_DIR)/twi_avr.c $(DEMO_DIR)/cal_avr.c
$(BUILD)/demo/avr/serial_demo.elf: $(AVR_DEMO_SRCS) $(DEMO_HDRS) $(LIB_SRCS) $(wildcard src/*.h)
	@mkdir -p $(dir $@)
	$(AVR_DEMO_CC) $(AVR_DEMO_FLAGS) -o $@ $(AVR_DEMO_SRCS) $(DEMO_LIB_SRCS)
$(BUILD)/demo/avr/serial_demo_noservo.elf: $(AVR_DEMO_SRCS) $(DEMO_HDRS) $(LIB_SRCS) $(wildcard src/*.h)
	@mkdir -p $(dir $@)
	$(AVR_DEMO_CC) $(AVR_DEMO_FLAGS) -DDEMO_SERVOS=0 -o $@ $(AVR_DEMO_SRCS) $(DEMO_LIB_SRCS)
# For simavr: tagged ELF, 10 frames unpaced, then the stack high-water mark on the UART.
$(BUILD)/demo/avr/serial_demo_sim.elf: $(AVR_DEMO_SRCS) $(DEMO_HDRS) $(LIB_SRCS) $(wildcard src/*.h)
	@mkdir -p $(dir $@)
	$(AVR_DEMO_CC) $(AVR_DEMO_FLAGS) -DDEMO_SIMAVR -DDEMO_FAST -DDEMO_LOOP=0 -DDEMO_FRAMES=10 \
	  $(SIMAVR_INC) -Wl,--undefined=_mmcu,--section-start=.mmcu=0x910000 \
	  -o $@ $(AVR_DEMO_SRCS) $(DEMO_LIB_SRCS)

CM_DEMO_CC    ?= $(TARGET_CC_m4)
CM_DEMO_FLAGS  = $(TARGET_ARCH_m4) -std=c99 $(WARN) -Os -ffunction-sections -fdata-sections \
                 -Iinclude -I$(DEMO_DIR) -nostartfiles --specs=nano.specs -Wl,--gc-sections \
                 -T $(DEMO_DIR)/cortexm.ld
CM_DEMO_DEPS   = $(DEMO_CORE) $(DEMO_DIR)/port_cortexm.c $(DEMO_DIR)/cal_cortexm.c $(DEMO_DIR)/startup_cortexm.c $(DEMO_DIR)/cortexm.ld $(DEMO_HDRS) $(LIB_SRCS) $(wildcard src/*.h)
$(BUILD)/demo/cm4/serial_demo.elf: $(CM_DEMO_DEPS)
	@mkdir -p $(dir $@)
	$(CM_DEMO_CC) $(CM_DEMO_FLAGS) -o $@ $(DEMO_CORE) $(DEMO_DIR)/port_cortexm.c $(DEMO_DIR)/cal_cortexm.c $(DEMO_DIR)/startup_cortexm.c $(DEMO_LIB_SRCS)
$(BUILD)/demo/cm4/serial_demo_inter.elf: $(CM_DEMO_DEPS)
	@mkdir -p $(dir $@)
	$(CM_DEMO_CC) $(CM_DEMO_FLAGS) -DDEMO_INTER -o $@ $(DEMO_CORE) $(DEMO_DIR)/port_cortexm.c $(DEMO_DIR)/cal_cortexm.c $(DEMO_DIR)/startup_cortexm.c $(DEMO_LIB_SRCS)
# For qemu: the script once, unpaced, then a semihosting exit.
$(BUILD)/demo/cm4/serial_demo_qemu.elf: $(CM_DEMO_DEPS)
	@mkdir -p $(dir $@)
	$(CM_DEMO_CC) $(CM_DEMO_FLAGS) -DDEMO_FAST -DDEMO_LOOP=0 -o $@ $(DEMO_CORE) $(DEMO_DIR)/port_cortexm.c $(DEMO_DIR)/cal_cortexm.c $(DEMO_DIR)/startup_cortexm.c $(DEMO_LIB_SRCS)
$(BUILD)/demo/cm4/serial_demo_qemu_inter.elf: $(CM_DEMO_DEPS)
	@mkdir -p $(dir $@)
	$(CM_DEMO_CC) $(CM_DEMO_FLAGS) -DDEMO_FAST -DDEMO_LOOP=0 -DDEMO_INTER -o $@ $(DEMO_CORE) $(DEMO_DIR)/port_cortexm.c $(DEMO_DIR)/cal_cortexm.c $(DEMO_DIR)/startup_cortexm.c $(DEMO_LIB_SRCS)

DEMO_CROSS := $(BUILD)/demo/avr/serial_demo.elf $(BUILD)/demo/avr/serial_demo_noservo.elf \
              $(BUILD)/demo/cm4/serial_demo.elf $(BUILD)/demo/cm4/serial_demo_inter.elf

# Flash = .text + .data (initial values), RAM = .data + .bss (+ the stack: AVR measured under
# simavr by `make demo-avr-stack`; Cortex-M: the linker script reserves 4 KB, included in .bss).
.PHONY: demo-size demo-avr-stack
demo-size: $(DEMO_CROSS)
	@echo "serial_demo firmware sizes (bytes):"
	@$(TARGET_SIZE_avr328p) $(BUILD)/demo/avr/serial_demo.elf | awk 'NR==2 {printf "  ATmega328P (avr-gcc -Os, intra-only, + 9 servos on a PCA9685): flash %d of 32768, RAM static %d of 2048 (+ stack, see demo-avr-stack)\n", $$1+$$2, $$2+$$3}'
	@$(TARGET_SIZE_avr328p) $(BUILD)/demo/avr/serial_demo_noservo.elf | awk 'NR==2 {printf "  ATmega328P (avr-gcc -Os, intra-only, stream only): flash %d of 32768, RAM static %d of 2048\n", $$1+$$2, $$2+$$3}'
	@$(TARGET_SIZE_m4) $(BUILD)/demo/cm4/serial_demo.elf | awk 'NR==2 {printf "  Cortex-M4 MPS2-AN386 (-Os, intra-only): flash %d, RAM static %d (incl. 4096 stack reserve)\n", $$1+$$2, $$2+$$3}'
	@$(TARGET_SIZE_m4) $(BUILD)/demo/cm4/serial_demo_inter.elf | awk 'NR==2 {printf "  Cortex-M4 MPS2-AN386 (-Os, inter, 10 KB workspace): flash %d, RAM static %d (incl. 4096 stack reserve)\n", $$1+$$2, $$2+$$3}'
	@$(TARGET_SIZE_avr328p) $(BUILD)/demo/avr/serial_demo.elf | awk 'NR==2 { if ($$1+$$2 > 32768 || $$2+$$3 > 2048) { print "demo-size: the ATmega328P build does not fit"; exit 1 } }'

demo-avr-stack: $(BUILD)/demo/avr/serial_demo_sim.elf
	@$(SIMAVR) -t 300 - $< | grep -a -o 'STACK [0-9]*' | sed 's/^/ATmega328P serial_demo: bytes of stack used (simavr, 10 frames): /'

SIZE_TARGETS += demo-size

TEST_TARGETS += test-e2e

# The servo mapping on AVR under simavr (make test-avr): the face's channels read from flash.
# mk/cross.mk has expanded VEC_AVR into AVR_VEC_BINS already (:=), so both are extended here;
# its recipe loops over AVR_VEC_BINS when it runs.
VEC_AVR += tests/vec_servo.c
AVR_VEC_BINS += $(BUILD)/cross/avr-sim/vec_servo.elf
test-avr: $(BUILD)/cross/avr-sim/vec_servo.elf
