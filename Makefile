# SPDX-License-Identifier: Zlib
# pepfap — top-level build. See README.md.
#
#   make          build/libpepfap.a and the host tool build/pepfap
#   make test     unit tests (plain, then ASan+UBSan), table check, cross-target vectors, ...
#   make demo     the serial demo end to end (examples/serial_demo)
#   make size     flash/RAM of the library for AVR and Cortex-M
#   make bench    benchmarks -> BENCHMARKS.md
#
# Each part of the project adds its own rules in mk/*.mk and hooks them into the aggregate
# targets through TEST_TARGETS, SIZE_TARGETS, BENCH_TARGETS and CLEAN_FILES.

CC      ?= cc
AR      ?= ar
BUILD   ?= build
# Reference data (FAP files, the spec notes): in the repository, see ref/README.md.
SHARED  ?= $(abspath ref)
export PEPFAP_SHARED := $(SHARED)

# Host flags. The library must also build warning-free with these for every cross target.
WARN       := -Wall -Wextra -Wpedantic -Werror -Wconversion -Wshadow -Wstrict-prototypes
OPT        ?= -O2 -g
SAN_FLAGS  := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
ifeq ($(SAN),1)
OPT        := -O1 -g $(SAN_FLAGS)
LDSAN      := $(SAN_FLAGS)
endif
LIB_CFLAGS  = -std=c99 $(WARN) -Iinclude -ffunction-sections -fdata-sections $(OPT)
# Host tools and tests: POSIX, stdio allowed.
HOST_CFLAGS = -std=c99 -D_DEFAULT_SOURCE -D_POSIX_C_SOURCE=200809L $(WARN) -Iinclude -Ihost -Itools/pepfap $(OPT)

# The library's sources come from pepfap.mk (the lists Makefile users include); check-pepfap-mk
# fails if a src/*.c is missing from them.
PEPFAP_DIR := .
include pepfap.mk
LIB_SRCS   := $(sort $(patsubst ./%,%,$(PEPFAP_SRCS)))
LIB_OBJS   := $(LIB_SRCS:%.c=$(BUILD)/obj/%.o)
LIB        := $(BUILD)/libpepfap.a

TOOL_MAIN  := tools/pepfap/main.c
TOOL_SRCS  := $(filter-out $(TOOL_MAIN),$(sort $(wildcard tools/pepfap/*.c)))
TOOL_OBJS  := $(TOOL_SRCS:%.c=$(BUILD)/obj/%.o)
TOOLARCH   := $(BUILD)/libpepfap_tool.a   # the subcommands' code (no main)
# The host library (host/): .fap files, PEP tracks, stream input (fbaio), tty, the face drawing.
# Used by the tool, the tests, the bench programs and the POSIX demo; it never uses tools/.
HOST_SRCS  := $(sort $(wildcard host/*.c))
HOST_OBJS  := $(HOST_SRCS:%.c=$(BUILD)/obj/%.o)
HOSTLIB    := $(BUILD)/libpepfap_host.a
TOOLLIB    := $(TOOLARCH) $(HOSTLIB)      # link both, in this order, for tests and bench
TOOL       := $(BUILD)/pepfap

TEST_SRCS  := $(sort $(wildcard tests/test_*.c))
TEST_BINS  := $(TEST_SRCS:tests/%.c=$(BUILD)/tests/%)
TEST_LIBS  := -lcmocka -lm

TEST_TARGETS  :=
SIZE_TARGETS  :=
BENCH_TARGETS :=
CLEAN_FILES   :=

.PHONY: all test unit-tests unit-tests-san size bench clean
all: $(LIB) $(TOOL)

# mk/targets.mk first: the toolchain table and simulator runners the other fragments use.
include mk/targets.mk
-include $(sort $(filter-out mk/targets.mk,$(wildcard mk/*.mk)))

$(BUILD)/obj/src/%.o: src/%.c $(wildcard include/*.h) $(wildcard src/*.h)
	@mkdir -p $(dir $@)
	$(CC) $(LIB_CFLAGS) -c $< -o $@

$(BUILD)/obj/tools/%.o: tools/%.c $(wildcard include/*.h) $(wildcard host/*.h) $(wildcard tools/pepfap/*.h)
	@mkdir -p $(dir $@)
	$(CC) $(HOST_CFLAGS) -c $< -o $@

$(BUILD)/obj/host/%.o: host/%.c $(wildcard include/*.h) $(wildcard host/*.h)
	@mkdir -p $(dir $@)
	$(CC) $(HOST_CFLAGS) -c $< -o $@

# The demo's script player (mk/fit.mk) plays PEP tracks: host code (host/peptrack.c).
HOST_OBJS  += $(SCRIPT_OBJ)
TOOL_OBJS  := $(filter-out $(HOST_OBJS),$(TOOL_OBJS))

$(LIB): $(LIB_OBJS)
	@mkdir -p $(dir $@)
	rm -f $@
	$(AR) rcs $@ $^

$(TOOLARCH): $(TOOL_OBJS)
	@mkdir -p $(dir $@)
	rm -f $@
	$(AR) rcs $@ $^

$(HOSTLIB): $(HOST_OBJS)
	@mkdir -p $(dir $@)
	rm -f $@
	$(AR) rcs $@ $^

$(TOOL): $(BUILD)/obj/$(TOOL_MAIN:.c=.o) $(TOOL_OBJS) $(HOSTLIB) $(LIB)
	$(CC) $(LDSAN) -o $@ $^ -lm

$(BUILD)/tests/%: tests/%.c $(TOOLLIB) $(LIB) $(wildcard tests/*.h)
	@mkdir -p $(dir $@)
	$(CC) $(HOST_CFLAGS) -Wno-conversion -Itests -o $@ $< $(TOOLLIB) $(LIB) $(LDSAN) $(TEST_LIBS)

# Runs every unit test; the first failure stops make with a non-zero status.
unit-tests: $(TEST_BINS) $(TOOL)
	@set -e; for t in $(TEST_BINS); do echo "== $$t"; ./$$t; done

unit-tests-san:
	$(MAKE) --no-print-directory BUILD=$(BUILD)/san SAN=1 unit-tests

# make stops at the first failing stage, so reaching the last line means every stage passed.
test: unit-tests unit-tests-san $(TEST_TARGETS)
	@echo "make test: all test stages passed ($(strip unit-tests unit-tests-san $(TEST_TARGETS)))"
	@echo "stages: $(words unit-tests unit-tests-san $(TEST_TARGETS)) passed, 0 failed"

size: $(SIZE_TARGETS)
bench: $(BENCH_TARGETS)

clean:
	rm -rf $(BUILD) $(CLEAN_FILES)
