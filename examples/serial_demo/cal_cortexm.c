/* SPDX-License-Identifier: Zlib */
/* Servo calibration on the Cortex-M4 demo: the record's page and UART0's receiver. */
#include <string.h>

#include "cal_cortexm.h"
#include "mps2_an386.h"

#define PAGE ((volatile uint8_t *)CAL_CM_PAGE_ADDR)

/* ---- the page port: erase (all 0xFF) and program ----------------------------------------------- */
static void cal_page_erase(void)
{
    unsigned i;
    for (i = 0; i < CAL_CM_PAGE_BYTES; i++)
        PAGE[i] = 0xFFu;
}

static void cal_page_program(const uint8_t *data, size_t len)
{
    size_t i;
    for (i = 0; i < len; i++)
        PAGE[i] = data[i];
}

static int page_store(void *ctx, const uint8_t *data, size_t len)
{
    (void)ctx;
    if (len > CAL_CM_PAGE_BYTES)
        return -1;
    cal_page_erase(); /* flash: erase the page before programming it */
    if (data)
        cal_page_program(data, len);
    return 0;
}

int cal_cm_begin(cal_cm_t *cal, pepfap_servo_t *servo, const pepfap_servo_map_t *hard,
                 int (*write)(void *ctx, const uint8_t *data, size_t len))
{
    uint8_t buf[PEPFAP_SERVO_CAL_BYTES_MAX];
    pepfap_err_t e;
    size_t i;
    for (i = 0; i < sizeof buf; i++)
        buf[i] = PAGE[i];
    e = pepfap_servo_cmd_init(&cal->cmd, servo, hard, cal->ram, buf, sizeof buf);
    if (e < 0)
        return -1;
    cal->loaded = e == PEPFAP_OK;
    cal->cmd.ctx = NULL;
    cal->cmd.write = write;
    cal->cmd.store = page_store;
    UART0->ctrl |= UART_CTRL_RX;
    return 0;
}

void cal_cm_poll(cal_cm_t *cal)
{
    unsigned n;
    /* bounded: at most one frame's worth of bytes per call */
    for (n = 0; n < 2u * PEPFAP_SERVO_CMD_PAYLOAD_MAX + 16u && (UART0->state & UART_STATE_RXFULL); n++)
        (void)pepfap_servo_cmd_feed(&cal->cmd, (uint8_t)(UART0->data & 0xFFu));
}
