# SPDX-License-Identifier: Zlib
# The servo-puppet receiver (issue 11 item 3): examples/receiver, UART bytes -> the streaming
# decoder -> pepfap_servo -> PCA9685, on AVR (simavr) and Cortex-M4 (qemu), checked against
# `pepfap servo --pca9685 --relax` on the same streams.
#
#   make test-receiver       both targets, every test stream (TEST_TARGETS)
#   make receiver-size       flash / static RAM of the firmware builds (SIZE_TARGETS)
#   make receiver-bench      RAM (static + painted stack), decode + servo cycles per frame on AVR
#                            (BENCH_TARGETS; results in build/bench/results/receiver.txt)

RX_DIR   := examples/receiver
RX_OUT   := $(BUILD)/receiver
RX_HDRS  := $(wildcard $(RX_DIR)/*.h) $(wildcard examples/serial_demo/*.h) $(wildcard include/*.h) $(wildcard src/*.h) mk/receiver.mk
RX_CORE  := $(RX_DIR)/receiver.c examples/serial_demo/pca9685.c
RX_INCS  := -Iinclude -I$(RX_DIR) -Iexamples/serial_demo

# ---- AVR ----------------------------------------------------------------------------------------
RX_AVR_CC    ?= $(TARGET_CC_avr328p)
RX_AVR_FLAGS  = -DPCA9685_MAX_CHANNELS=PEPFAP_SERVO_FACE_CHANNELS -std=c99 $(WARN) -Os -DF_CPU=16000000UL -ffunction-sections -fdata-sections $(RX_INCS) -Wl,--gc-sections
RX_AVR_SRCS   = $(RX_DIR)/port_avr.c $(RX_CORE) examples/serial_demo/twi_avr.c $(LIB_SRCS)
# simavr builds: tagged ELF, the stop-and-report at the end, simavr's TWI status quirk, probe pins
RX_SIM_FLAGS  = -DRX_SIMAVR -DTWI_SIMAVR -DRX_PROBE_HEADER='"probe_avr.h"' $(SIMAVR_INC) \
                -Wl,--undefined=_mmcu,--section-start=.mmcu=0x910000
# The 328P has 2 KB of RAM; the 1284P (16 KB, same core timing) holds today's 1.9 KB decoder
# context with a receive ring big enough for a whole frame.
RX_328P_FLAGS  = -mmcu=atmega328p -DRX_RING_BYTES=16 -DRX_POLL_BYTES=255
RX_1284P_FLAGS = -mmcu=atmega1284p -DRX_RING_BYTES=128 -DRX_POLL_BYTES=100

$(RX_OUT)/avr328p/receiver.elf: $(RX_AVR_SRCS) $(RX_HDRS)
	@mkdir -p $(dir $@)
	$(RX_AVR_CC) $(RX_328P_FLAGS) $(RX_AVR_FLAGS) -o $@ $(RX_AVR_SRCS)
$(RX_OUT)/avr1284p/receiver.elf: $(RX_AVR_SRCS) $(RX_HDRS)
	@mkdir -p $(dir $@)
	$(RX_AVR_CC) $(RX_1284P_FLAGS) $(RX_AVR_FLAGS) -o $@ $(RX_AVR_SRCS)
$(RX_OUT)/avr1284p/receiver_sim.elf: $(RX_AVR_SRCS) $(RX_HDRS)
	@mkdir -p $(dir $@)
	$(RX_AVR_CC) $(RX_1284P_FLAGS) $(RX_AVR_FLAGS) $(RX_SIM_FLAGS) -o $@ $(RX_AVR_SRCS)
$(RX_OUT)/avr328p/receiver_sim.elf: $(RX_AVR_SRCS) $(RX_HDRS)
	@mkdir -p $(dir $@)
	$(RX_AVR_CC) $(RX_328P_FLAGS) $(RX_AVR_FLAGS) $(RX_SIM_FLAGS) -o $@ $(RX_AVR_SRCS)

# The AVR build the tests run (the 1284P until the decoder's receiver configuration fits the 328P).
RX_AVR_SIM ?= $(RX_OUT)/avr328p/receiver_sim.elf

# simavr harness (Debian libsimavr-dev), host
$(RX_OUT)/simavr_rx: tests/receiver/simavr_rx.c
	@mkdir -p $(dir $@)
	$(CC) -std=gnu99 -O2 -Wall -Wextra -I/usr/include/simavr -o $@ $< -lsimavr
$(RX_OUT)/streamcut: tests/receiver/streamcut.c
	@mkdir -p $(dir $@)
	$(CC) -std=c99 -O2 -Wall -Wextra -Werror -o $@ $<

# ---- Cortex-M4 (MPS2-AN386) -------------------------------------------------------------------
RX_CM_CC    ?= $(TARGET_CC_m4)
RX_CM_FLAGS  = -mcpu=cortex-m4 -mthumb -std=c99 $(WARN) -Os -ffunction-sections -fdata-sections $(RX_INCS) \
               -nostartfiles --specs=nano.specs -Wl,--gc-sections -T examples/serial_demo/cortexm.ld
RX_CM_SRCS   = $(RX_DIR)/port_cortexm.c examples/serial_demo/startup_cortexm.c $(RX_CORE) $(LIB_SRCS)
$(RX_OUT)/cm4/receiver.elf: $(RX_CM_SRCS) $(RX_HDRS) examples/serial_demo/cortexm.ld
	@mkdir -p $(dir $@)
	$(RX_CM_CC) $(RX_CM_FLAGS) -o $@ $(RX_CM_SRCS)
$(RX_OUT)/cm4/receiver_qemu.elf: $(RX_CM_SRCS) $(RX_HDRS) examples/serial_demo/cortexm.ld
	@mkdir -p $(dir $@)
	$(RX_CM_CC) $(RX_CM_FLAGS) -DRX_QEMU -o $@ $(RX_CM_SRCS)

# ---- test streams -------------------------------------------------------------------------------
# demo: the serial demo's link (intra-only, start codes, CRC-16); joy: a real .fap through
# `pepfap encode` the same way; damaged: every 7th frame of demo with a flipped byte (dropped:
# the servos hold); cut: demo stopped after 120 frames without an end code (the relax runs);
# inter (Cortex-M only): the INTER profile stream of the demo.
RX_STREAMS := $(RX_OUT)/streams
RX_JOY     := $(SHARED)/data/fap/xface/joy.fap
$(RX_STREAMS)/demo.fba: $(SERIAL_DEMO)
	@mkdir -p $(dir $@)
	$(SERIAL_DEMO) --fast > $@ 2> /dev/null
$(RX_STREAMS)/demo_inter.fba: $(SERIAL_DEMO)
	@mkdir -p $(dir $@)
	$(SERIAL_DEMO) --fast --inter > $@ 2> /dev/null
$(RX_STREAMS)/joy.fba: $(RX_JOY) $(TOOL)
	@mkdir -p $(dir $@)
	$(TOOL) encode $< --profile intra --integrity -o $@ 2> /dev/null
$(RX_STREAMS)/damaged.fba: $(RX_STREAMS)/demo.fba $(RX_OUT)/streamcut
	$(RX_OUT)/streamcut $< $@ --damage 7
$(RX_STREAMS)/cut.fba: $(RX_STREAMS)/demo.fba $(RX_OUT)/streamcut
	$(RX_OUT)/streamcut $< $@ --cut 120
RX_TEST_STREAMS := $(RX_STREAMS)/demo.fba $(RX_STREAMS)/joy.fba $(RX_STREAMS)/damaged.fba $(RX_STREAMS)/cut.fba
# (Known failures of issue 11, fixed: on the 328P the damaged demo stream gave one servo update
# more than the host after frame 300 of the 335-frame demo: the receiver counted a missing frame
# period while the bytes of a late-decoded damaged range-table frame were arriving, receiver.c;
# on the Cortex-M4 the INTER stream stopped after 598 bytes whenever the receive ring had filled
# during a decode: a byte left in the UART raised no interrupt again, port_cortexm.c. The 16-byte
# ring build below fills it at every frame: the old port stops there after about 100 bytes.)
RX_AVR_STREAMS  := $(RX_TEST_STREAMS)
$(RX_OUT)/cm4/receiver_qemu_ring16.elf: $(RX_CM_SRCS) $(RX_HDRS) examples/serial_demo/cortexm.ld
	@mkdir -p $(dir $@)
	$(RX_CM_CC) $(RX_CM_FLAGS) -DRX_QEMU -DRX_RING_BYTES=16 -o $@ $(RX_CM_SRCS)

.PHONY: test-receiver test-receiver-avr test-receiver-cm4 test-receiver-cm4-ring16 receiver-size receiver-bench
test-receiver: test-receiver-avr test-receiver-cm4 test-receiver-cm4-ring16
test-receiver-avr: $(RX_AVR_SIM) $(RX_OUT)/simavr_rx $(TOOL) $(RX_TEST_STREAMS)
	@echo "== receiver on AVR ($(notdir $(patsubst %/,%,$(dir $(RX_AVR_SIM))))) under simavr: PCA9685 writes on TWI = pepfap servo --pca9685 --relax"
	@sh tests/receiver/run.sh avr $(RX_AVR_SIM) $(TOOL) $(RX_OUT)/simavr_rx $(RX_OUT)/avr $(RX_AVR_STREAMS)
test-receiver-cm4: $(RX_OUT)/cm4/receiver_qemu.elf $(TOOL) $(RX_TEST_STREAMS) $(RX_STREAMS)/demo_inter.fba
	@echo "== receiver on Cortex-M4 under qemu-system-arm -M mps2-an386: PCA9685 writes = pepfap servo --pca9685 --relax"
	@sh tests/receiver/run.sh cm4 $(RX_OUT)/cm4/receiver_qemu.elf $(TOOL) - $(RX_OUT)/cm4 $(RX_TEST_STREAMS) $(RX_STREAMS)/demo_inter.fba
test-receiver-cm4-ring16: $(RX_OUT)/cm4/receiver_qemu_ring16.elf $(TOOL) $(RX_STREAMS)/demo.fba $(RX_STREAMS)/demo_inter.fba
	@echo "== receiver on Cortex-M4, 16-byte receive ring (full at every frame): same writes"
	@sh tests/receiver/run.sh cm4 $(RX_OUT)/cm4/receiver_qemu_ring16.elf $(TOOL) - $(RX_OUT)/cm4r16 $(RX_STREAMS)/demo.fba $(RX_STREAMS)/demo_inter.fba

RX_SIZE_ELFS := $(RX_OUT)/avr328p/receiver.elf $(RX_OUT)/avr1284p/receiver.elf $(RX_OUT)/cm4/receiver.elf
receiver-size: $(RX_SIZE_ELFS)
	@echo "receiver firmware sizes (bytes; RAM = .data + .bss, stack not included):"
	@for e in $(RX_SIZE_ELFS); do \
	  case $$e in *cm4*) sz=arm-none-eabi-size;; *) sz=avr-size;; esac; \
	  $$sz $$e | awk -v e=$$e 'NR == 2 { printf "  %-40s flash %6d  RAM %6d\n", e, $$1 + $$2, $$2 + $$3 }'; done

TEST_TARGETS += test-receiver
SIZE_TARGETS += receiver-size

# ---- figures (make bench) -----------------------------------------------------------------------
# RAM: static (.data + .bss) + the stack painted at start-up and measured after the run; cycles:
# the probe pin of the simavr build (PB0 high around every decoder poll and servo update): per
# servo update after a decoder result (frame or dropped frame; not the relax periods), the cycles
# of the polls that worked on its frame + the update (interrupts that fall inside count too).
# The TWI write (about 37 bytes at 400 kHz) is outside.
RX_BENCH_STREAMS := $(RX_STREAMS)/demo.fba $(RX_STREAMS)/joy.fba
$(BENCH_RES)/receiver.txt: $(RX_AVR_SIM) $(RX_OUT)/simavr_rx $(RX_BENCH_STREAMS) mk/receiver.mk
	@mkdir -p $(dir $@)
	@t=$$(basename $$(dirname $(RX_AVR_SIM))); \
	 avr-size $(RX_AVR_SIM) | awk -v t=$$t 'NR == 2 { printf "SIZE what=elf:receiver target=%s config=examples/receiver,avr-gcc,-Os,simavr-build flash=%d ram=%d\n", t, $$1 + $$2, $$2 + $$3 }' > $@.tmp; \
	 for s in $(RX_BENCH_STREAMS); do n=$$(basename $$s .fba); \
	   timeout 600 $(RX_OUT)/simavr_rx $(RX_AVR_SIM) $$s 40 120 2>&1 > /dev/null | awk -v t=$$t -v n=$$n ' \
	     /^STACK / { stack = $$2 } \
	     /^CYCLES / { for (i = 2; i <= NF; i++) { split($$i, kv, "="); F[kv[1]] = kv[2] } } \
	     END { printf "RESULT target=%s_receiver seq=%s probe=receiver_decode_frame_and_servo_update n=%d sum=%s max=%s unit=cycles stack=%s\n", t, n, F["events"], F["event_sum"], F["event_max"], stack; \
	           printf "RECEIVER target=%s seq=%s stack=%s max_single_poll=%s\n", t, n, stack, F["max_span"] }' >> $@.tmp; done; \
	 mv $@.tmp $@; cat $@
receiver-bench: $(BENCH_RES)/receiver.txt
BENCH_TARGETS += receiver-bench
# the report collects results/*.txt: make it wait for this one
bench-report: $(BENCH_RES)/receiver.txt

# The decoder's golden vectors on AVR under simavr (make test-avr): the arithmetic decoder's
# 16-bit fast paths run there for real (16-bit int). Appended as mk/demo.mk does for vec_servo.
VEC_AVR += tests/vec_fbadec.c
AVR_VEC_BINS += $(BUILD)/cross/avr-sim/vec_fbadec.elf
test-avr: $(BUILD)/cross/avr-sim/vec_fbadec.elf

# The receiver core on the host (tests/test_receiver.c, part of make unit-tests): it links the
# receiver's own sources, so it needs their include paths (a rule of its own).
$(BUILD)/tests/test_receiver: tests/test_receiver.c $(RX_DIR)/receiver.c examples/serial_demo/pca9685.c $(RX_HDRS) $(TOOLLIB) $(LIB)
	@mkdir -p $(dir $@)
	$(CC) $(HOST_CFLAGS) -Wno-conversion -Itests $(RX_INCS) -o $@ tests/test_receiver.c $(RX_DIR)/receiver.c \
	  examples/serial_demo/pca9685.c $(TOOLLIB) $(LIB) $(LDSAN) $(TEST_LIBS)
