/* SPDX-License-Identifier: Zlib */
/* Cortex-M4 port of the serial demo for the Arm MPS2+ AN386 board (and qemu-system-arm -M
 * mps2-an386): CMSDK APB UART0 at DEMO_BAUD (8N1, polled), SysTick at 1 kHz paces the frames.
 * The system clock is 25 MHz. Start-up code and vector table: startup_cortexm.c (no vendor files).
 *
 * Build flags: -DDEMO_LOOP=0 plays the script once, then stops (under qemu with -semihosting
 * it exits); -DDEMO_FAST skips the pacing; -DDEMO_INTER uses the inter profile (the workspace
 * is a static array). Servo calibration (cal_cortexm.c): the record in a page of the code memory,
 * commands on UART0's RX line, polled between frames (qemu holds the input until it is read; on
 * hardware at 115200 baud use the RX interrupt), replies between frames on TX; the servo state
 * follows the frames (no servo driver on this board). -DDEMO_SERVOS=0 leaves it out. */
#include <stdint.h>
#include <string.h>

#include "mps2_an386.h"
#include "port.h"
#ifndef DEMO_SERVOS
#define DEMO_SERVOS 1
#endif
#if DEMO_SERVOS
#include "cal_cortexm.h"
#endif

#ifndef DEMO_BAUD
#define DEMO_BAUD 115200u
#endif
#ifndef DEMO_LOOP
#define DEMO_LOOP 1
#endif
static int uart_write(void *ctx, const uint8_t *data, size_t len)
{
    (void)ctx;
    while (len--) {
        while (UART0->state & UART_STATE_TXFULL)
            ;
        UART0->data = *data++;
    }
    return 0;
}

typedef struct {
    uint32_t ms_per_frame_x1000; /* frame period in microseconds */
    uint32_t elapsed_us;         /* time since the last frame went out */
    uint8_t started;
#if DEMO_SERVOS
    uint8_t cal_ok;
    pepfap_servo_t servo;
    cal_cm_t cal;
#endif
} pacer_t;

static void poll_commands(pacer_t *p)
{
#if DEMO_SERVOS
    if (p->cal_ok)
        cal_cm_poll(&p->cal);
#else
    (void)p;
#endif
}

#if DEMO_SERVOS
/* After each frame went out: the servo state follows it, unless a channel is being tried. */
static void servo_frame(void *ctx, const pepfap_fap_frame_t *frame, const uint8_t *data, size_t len)
{
    pacer_t *p = ctx;
    (void)data;
    (void)len;
    if (!p->cal_ok || !frame)
        return;
    if (!pepfap_servo_cmd_tick(&p->cal.cmd) && pepfap_servo_update(&p->servo, frame) < 0)
        p->cal_ok = 0;
}
#endif

/* SysTick wraps once per millisecond; a frame period is counted in whole wraps of 1000 us. */
static void systick_wait_frame(void *ctx)
{
    pacer_t *p = ctx;
    poll_commands(p);
#ifndef DEMO_FAST
    if (!p->started) {
        p->started = 1;
        SYST_CVR = 0;
        (void)SYST_CSR; /* reading clears COUNTFLAG */
        return;
    }
    while (p->elapsed_us < p->ms_per_frame_x1000) {
        while (!(SYST_CSR & SYST_CSR_COUNTFLAG))
            poll_commands(p);
        p->elapsed_us += 1000u;
    }
    p->elapsed_us -= p->ms_per_frame_x1000;
#endif
}

#ifdef DEMO_INTER
static uint16_t enc_work[5120]; /* the 40 PEP FAPs need 4983 words (pepfap_fba_enc_work_words) */
#endif

int main(void)
{
    demo_config_t cfg;
    demo_port_t port;
    demo_result_t res;
    pacer_t pacer;

    demo_config_default(&cfg);
    cfg.loop = DEMO_LOOP;
#ifdef DEMO_INTER
    cfg.enc.profile = PEPFAP_FBA_INTER;
    cfg.enc_work = enc_work;
    cfg.enc_work_words = sizeof enc_work / sizeof enc_work[0];
#endif
    UART0->bauddiv = SYSCLK_HZ / DEMO_BAUD;
    UART0->ctrl = UART_CTRL_TX;
    SYST_RVR = SYSCLK_HZ / 1000u - 1u;
    SYST_CVR = 0;
    SYST_CSR = SYST_CSR_ENABLE | SYST_CSR_CLKSOURCE;
    memset(&pacer, 0, sizeof pacer);
    pacer.ms_per_frame_x1000 = 1000000u / cfg.enc.frame_rate;
    port.ctx = &pacer;
    port.write = uart_write;
    port.wait_frame = systick_wait_frame;
    port.sent = NULL;
#if DEMO_SERVOS
    pacer.cal_ok = cal_cm_begin(&pacer.cal, &pacer.servo, &pepfap_servo_hobby_face, uart_write) == 0;
    port.sent = servo_frame;
#endif
    (void)demo_run(&cfg, &port, &res);
    semihosting_exit();
    for (;;)
        ;
}
