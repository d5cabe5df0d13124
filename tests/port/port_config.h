/* SPDX-License-Identifier: Zlib */
/*
 * A port configuration as a new MCU family would write one (make test-port builds the library
 * and tests/vec_core.c, vec_servo.c with -DPEPFAP_PORT_CONFIG='"port_config.h"'): the const
 * tables go to their own section, .pepfap_flash, and every read goes through a counting reader.
 * The stage checks that the tables and the servo channels landed in that section (PEPFAP_FLASH
 * is honoured), that the vectors pass (the readers are used and read the right bytes) and that
 * reads were counted.
 */
#ifndef TEST_PORT_CONFIG_H
#define TEST_PORT_CONFIG_H

#include <stdint.h>

extern unsigned long test_port_reads; /* defined by tests/port/port_reads.c */

static inline uint8_t test_port_rd8(const void *p) { test_port_reads++; return *(const uint8_t *)p; }
static inline uint16_t test_port_rd16(const void *p) { test_port_reads++; return *(const uint16_t *)p; }
static inline uint32_t test_port_rd32(const void *p) { test_port_reads++; return *(const uint32_t *)p; }

#define PEPFAP_FLASH __attribute__((section(".pepfap_flash")))
#define PEPFAP_RD_U8(p) test_port_rd8(p)
#define PEPFAP_RD_U16(p) test_port_rd16(p)
#define PEPFAP_RD_U32(p) test_port_rd32(p)
#define PEPFAP_RD_OBJ(dst, src) (test_port_reads++, *(dst) = *(src))

#endif
