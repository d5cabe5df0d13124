# SPDX-License-Identifier: Zlib
# The host tool's reliability suite (issue 14), in make test:
#   tests/reliability/run.sh   every subcommand against bad inputs and bad outputs: exit status,
#                              one clear message, no signal or sanitizer report, no hang, an
#                              existing -o file byte for byte as it was (about 1 minute)
#   tests/reliability/link.sh  the long link run with the CRC through tests/e2e/faultsim: bit
#                              error rates 1e-4 and 1e-3, bursts, dropped and duplicated bytes;
#                              every emitted frame equals a sent frame; frames lost in the log
#                              and in build/reliability/link.txt (about 30 s)
# Within `make test` the matrix runs on the sanitizer build of the tool (build/san/pepfap, which
# unit-tests-san makes anyway); `make test-reliability` alone uses build/pepfap (REL_SAN=1: the
# sanitizer build too).
ifneq ($(SAN),1)
ifneq ($(filter test,$(MAKECMDGOALS)),)
REL_SAN ?= 1
endif
REL_TOOL := $(if $(filter 1,$(REL_SAN)),$(BUILD)/san/pepfap,$(TOOL))

.PHONY: test-reliability
test-reliability: $(TOOL) $(E2E)/faultsim $(if $(filter 1,$(REL_SAN)),unit-tests-san)
	@PEPFAP=$(abspath $(REL_TOOL)) timeout 900 tests/reliability/run.sh $(BUILD)
	@timeout 300 tests/reliability/link.sh $(BUILD)
	@echo "test-reliability: passed (tool: $(REL_TOOL))"

TEST_TARGETS += test-reliability
endif
