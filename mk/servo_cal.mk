# SPDX-License-Identifier: Zlib
# Servo calibration (issue 15 item 3): the ATmega328P demo calibrated over its UART under
# libsimavr (the EEPROM record survives a reset and a power cycle, a damaged one falls back to
# the defaults), and `pepfap servo --calibrate` driven through tmux against a simulated board.
#
#   make test-cal        both (the AVR part needs libsimavr-dev, tmux the tool part)

CAL_DIR := $(BUILD)/cal

# The demo firmware, unpaced, looping (it never stops by itself: the harness bounds the run),
# RAM painted for the stack high-water mark.
$(BUILD)/demo/avr/serial_demo_cal_sim.elf: $(AVR_DEMO_SRCS) $(DEMO_HDRS) $(LIB_SRCS) $(wildcard src/*.h)
	@mkdir -p $(dir $@)
	$(AVR_DEMO_CC) $(AVR_DEMO_FLAGS) -DDEMO_SIMAVR -DDEMO_FAST -DDEMO_LOOP=1 \
	  $(SIMAVR_INC) -Wl,--undefined=_mmcu,--section-start=.mmcu=0x910000 \
	  -o $@ $(AVR_DEMO_SRCS) $(DEMO_LIB_SRCS)

$(CAL_DIR)/simavr_cal: tests/cal/simavr_cal.c $(LIB) $(wildcard include/*.h)
	@mkdir -p $(dir $@)
	$(CC) $(HOST_CFLAGS) -Wno-conversion -o $@ $< $(LIB) -lsimavr $(LDSAN)

.PHONY: test-cal test-cal-avr
test-cal: test-cal-avr

test-cal-avr: $(CAL_DIR)/simavr_cal $(BUILD)/demo/avr/serial_demo_cal_sim.elf
	@echo "== servo calibration on the ATmega328P demo under libsimavr (EEPROM, reset, power cycle)"
	@timeout 300 ./$(CAL_DIR)/simavr_cal $(BUILD)/demo/avr/serial_demo_cal_sim.elf

TEST_TARGETS += test-cal

# `pepfap servo --calibrate` in a tmux session against calboard (the library's command handler
# on a pty, with an FBA stream on the same line).
$(CAL_DIR)/calboard: tests/cal/calboard.c $(TOOLLIB) $(LIB) $(wildcard include/*.h)
	@mkdir -p $(dir $@)
	$(CC) $(HOST_CFLAGS) -o $@ $< $(TOOLLIB) $(LIB) $(LDSAN) -lutil

HAVE_TMUX := $(shell command -v tmux 2> /dev/null)
.PHONY: test-cal-tool
# (Once a known failure, "jaw max 1520 instead of 1800": the tool answers a key as soon as the
# board accepted the try, but the board slews there at 40 us a frame; on a loaded machine the
# script could quit before the servo arrived. The script now waits for the board's own log to
# show the jaw at 1800 before it goes on; every wait is bounded.)
TEST_TARGETS += test-cal-tool
ifneq ($(HAVE_TMUX),)
test-cal-tool: $(CAL_DIR)/calboard $(TOOL)
	@echo "== pepfap servo --calibrate driven through tmux against a simulated board"
	@timeout 120 sh tests/cal/tool_tmux.sh $(BUILD)
else
test-cal-tool:
	@echo "== pepfap servo --calibrate through tmux: SKIPPED, tmux is not installed"
endif

# The Cortex-M4 demo under qemu (mps2-an386): commands on UART0's input, the record in the page
# at 0x3FFC00 preloaded with -device loader (the page's content surviving a power cycle).
$(CAL_DIR)/calframes: tests/cal/calframes.c $(LIB) $(wildcard include/*.h)
	@mkdir -p $(dir $@)
	$(CC) $(HOST_CFLAGS) -o $@ $< $(LIB) $(LDSAN)

.PHONY: test-cal-cortexm
test-cal: test-cal-cortexm
ifneq ($(HAVE_QEMU_ARM),)
test-cal-cortexm: $(CAL_DIR)/calframes $(BUILD)/demo/cm4/serial_demo_qemu.elf $(SERIAL_DEMO)
	@echo "== servo calibration on the Cortex-M4 demo under qemu-system-arm -M mps2-an386 (flash page)"
	@timeout 300 sh tests/cal/cm4_cal.sh $(BUILD)
else
test-cal-cortexm:
	@echo "== servo calibration on the Cortex-M4 demo under qemu: SKIPPED, qemu-system-arm is not installed"
endif

# The record and frames byte for byte on AVR too (tests/vec_servo_cal.c also runs in test-cross).
# This file is read after mk/cross.mk (it expanded VEC_AVR into AVR_VEC_BINS already) and after
# mk/demo.mk (the firmware sources, SERIAL_DEMO, HAVE_QEMU_ARM), so both lists are extended here.
VEC_AVR += tests/vec_servo_cal.c
AVR_VEC_BINS += $(BUILD)/cross/avr-sim/vec_servo_cal.elf
test-avr: $(BUILD)/cross/avr-sim/vec_servo_cal.elf
