# SPDX-License-Identifier: Zlib
# Fitting (issue 17): pepfap fit, PEP tracks, calibration of the open coefficients, the fidelity
# report.
#
# The host tool plays PEP tracks (and any serial-demo script) with the demo's own script player,
# so the tool links examples/serial_demo/script.c.
HOST_CFLAGS += -Iexamples/serial_demo
SCRIPT_OBJ  := $(BUILD)/obj/examples/serial_demo/script.o
TOOL_OBJS   += $(SCRIPT_OBJ)

$(SCRIPT_OBJ): examples/serial_demo/script.c examples/serial_demo/script.h $(wildcard include/*.h) src/pepfap_tables.h
	@mkdir -p $(dir $@)
	$(CC) $(HOST_CFLAGS) -c $< -o $@

.PHONY: test-fit
test-fit: $(TOOL) $(BUILD)/serial_demo
	@bash tests/fit/run.sh $(BUILD) $(SHARED)
TEST_TARGETS += test-fit
