/* SPDX-License-Identifier: Zlib */
/*
 * Servo calibration on the Cortex-M4 demo (MPS2+ AN386 / qemu mps2-an386): the record in a
 * "flash page" (the last 1 KB of the code memory, CAL_CM_PAGE_ADDR), loaded at boot (the
 * compiled-in defaults when it is missing or damaged); the command frames of pepfap_servo.h
 * read from UART0's receiver between stream frames, replies on the same TX line.
 */
#ifndef SERIAL_DEMO_CAL_CORTEXM_H
#define SERIAL_DEMO_CAL_CORTEXM_H

#include "pepfap.h"

/* The AN386's code memory is SSRAM (qemu loads it like flash), so the page is written with plain
 * stores here; on a part with real flash, cal_page_erase() / cal_page_program() are the vendor
 * flash controller's erase and program of one page. */
#define CAL_CM_PAGE_ADDR 0x003FFC00u
#define CAL_CM_PAGE_BYTES 1024u

typedef struct {
    pepfap_servo_cmd_t cmd;
    pepfap_servo_channel_t ram[PEPFAP_SERVO_FACE_CHANNELS];
    uint8_t loaded; /* 1: the stored record was used at boot */
} cal_cm_t;

int cal_cm_begin(cal_cm_t *cal, pepfap_servo_t *servo, const pepfap_servo_map_t *hard,
                 int (*write)(void *ctx, const uint8_t *data, size_t len));

/* Reads what UART0 received and handles complete commands. */
void cal_cm_poll(cal_cm_t *cal);

#endif
