# The serial demo (issue 4): examples/serial_demo on the host, its cross builds, `make demo`,
# and the end-to-end tests (test-e2e: script parser, pty link, fault injection).
#
#   make demo                          sender -> pty pair at 115200 baud -> pepfap listen -> build/demo.fap
#   make demo DEVICE=/dev/ttyUSB0      the sender on a real serial device (listen elsewhere)
#   make demo DEMO_FAST=1              no pacing (seconds instead of the script's 11 s)
#   make demo-size                     flash/RAM of the ATmega328P and Cortex-M4 firmware

DEMO_DIR    := examples/serial_demo
DEMO_HDRS   := $(wildcard $(DEMO_DIR)/*.h) $(wildcard include/*.h) tools/pepfap/tty.h tools/pepfap/fapfile.h
DEMO_CORE   := $(DEMO_DIR)/demo.c $(DEMO_DIR)/script.c
E2E         := $(BUILD)/e2e
DEMO_BAUD   ?= 115200
DEMO_FAST   ?=
DEVICE      ?=

# ---- host build ---------------------------------------------------------------------------------
SERIAL_DEMO := $(BUILD)/serial_demo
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

.PHONY: test-e2e
test-e2e: $(E2E)/test_script
	@echo "== $(E2E)/test_script"
	@./$(E2E)/test_script

TEST_TARGETS += test-e2e
