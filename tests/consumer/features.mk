# SPDX-License-Identifier: Zlib
# Links one small program per pepfap.mk feature set, from the lists alone, as a Makefile user
# would: a missing file in a list is an undefined reference here. Run by check-pepfap-mk.
include $(PEPFAP_DIR)/pepfap.mk
CC  ?= cc
OUT ?= build/pkg/features
FLAGS := $(PEPFAP_CFLAGS) -Wall -Wextra -Werror -O1

all: $(OUT)/core $(OUT)/enc $(OUT)/dec $(OUT)/servo $(OUT)/all
$(OUT)/core: $(PEPFAP_CORE_SRCS)
	@mkdir -p $(OUT); $(CC) $(FLAGS) -DUSE_CORE -o $@ $(PEPFAP_DIR)/tests/consumer/feature.c $^ && $@
$(OUT)/enc: $(PEPFAP_CORE_SRCS) $(PEPFAP_FBA_SRCS) $(PEPFAP_ENC_SRCS)
	@mkdir -p $(OUT); $(CC) $(FLAGS) -DUSE_CORE -DUSE_ENC -o $@ $(PEPFAP_DIR)/tests/consumer/feature.c $^ && $@
$(OUT)/dec: $(PEPFAP_CORE_SRCS) $(PEPFAP_FBA_SRCS) $(PEPFAP_DEC_SRCS)
	@mkdir -p $(OUT); $(CC) $(FLAGS) -DUSE_DEC -o $@ $(PEPFAP_DIR)/tests/consumer/feature.c $^ && $@
$(OUT)/servo: $(PEPFAP_CORE_SRCS) $(PEPFAP_SERVO_SRCS)
	@mkdir -p $(OUT); $(CC) $(FLAGS) -DUSE_SERVO -o $@ $(PEPFAP_DIR)/tests/consumer/feature.c $^ && $@
$(OUT)/all: $(PEPFAP_SRCS)
	@mkdir -p $(OUT); $(CC) $(FLAGS) -o $@ $(PEPFAP_DIR)/tests/consumer/consumer.c $^ && $@
