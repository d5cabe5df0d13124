# SPDX-License-Identifier: Zlib
# pepfap.mk: the library's source lists, for Makefile users (and for pepfap's own Makefile).
#
#   PEPFAP_DIR := path/to/pepfap          # set before including; defaults to this file's folder
#   include $(PEPFAP_DIR)/pepfap.mk
#   SRCS     += $(PEPFAP_CORE_SRCS) $(PEPFAP_ENC_SRCS)   # pick the features you use
#   CFLAGS   += $(PEPFAP_CFLAGS)
#
# Features (each list needs PEPFAP_CORE_SRCS beside it; the codec lists need PEPFAP_FBA_SRCS):
#   PEPFAP_CORE_SRCS   pep_to_fap(), expressions, FAP table, names, error strings
#   PEPFAP_FBA_SRCS    the arithmetic-coding model shared by the FBA encoder and decoder
#   PEPFAP_ENC_SRCS    the MPEG-4 FBA encoder (include/pepfap_fba_enc.h)
#   PEPFAP_DEC_SRCS    the streaming FBA decoder (include/pepfap_fba_dec.h)
#   PEPFAP_SERVO_SRCS  FAP frames to servo pulse widths (include/pepfap_servo.h)
#   PEPFAP_ANIM_SRCS   a living face: easing, idle behaviour, speech (include/pepfap_anim.h)
#   PEPFAP_SRCS        all of them
# C99, no heap, no floating point, no stdio: the sources build freestanding (AVR, Cortex-M, wasm).

PEPFAP_DIR ?= $(patsubst %/,%,$(dir $(lastword $(MAKEFILE_LIST))))

PEPFAP_CORE_SRCS  := $(addprefix $(PEPFAP_DIR)/src/,pep.c expression.c fap_frame.c fap_info.c fap_lr.c fap_names.c \
                       pepfap_tables.c strerror.c)
PEPFAP_FBA_SRCS   := $(addprefix $(PEPFAP_DIR)/src/,fba_syntax.c fba_quant.c fba_model.c fba_crc.c)
PEPFAP_ENC_SRCS   := $(addprefix $(PEPFAP_DIR)/src/,fba_enc.c fba_arith_enc.c fba_bitw.c fba_fit.c fap_ranges.c)
# the firmware link encoder alone (include/pepfap_fba_link.h): instead of PEPFAP_ENC_SRCS in a firmware
PEPFAP_LINK_SRCS  := $(addprefix $(PEPFAP_DIR)/src/,fba_link_enc.c fba_arith_enc.c fba_bitw.c)
PEPFAP_DEC_SRCS   := $(addprefix $(PEPFAP_DIR)/src/,fba_dec.c fba_arith_dec.c fba_bitr.c)
PEPFAP_SERVO_SRCS := $(addprefix $(PEPFAP_DIR)/src/,servo.c servo_cal.c servo_cmd.c)
PEPFAP_ANIM_SRCS  := $(addprefix $(PEPFAP_DIR)/src/,anim.c)
PEPFAP_SRCS       := $(PEPFAP_CORE_SRCS) $(PEPFAP_FBA_SRCS) $(PEPFAP_ENC_SRCS) $(PEPFAP_DEC_SRCS) $(PEPFAP_DIR)/src/fba_link_enc.c \
                     $(PEPFAP_SERVO_SRCS) $(PEPFAP_ANIM_SRCS)
PEPFAP_INC        := $(PEPFAP_DIR)/include
PEPFAP_CFLAGS     := -std=c99 -I$(PEPFAP_INC)
