/* SPDX-License-Identifier: Zlib */
/* ATmega328P port of the serial demo: USART0 at DEMO_BAUD (8N1, polled), Timer1 in CTC mode
 * paces the frames. F_CPU 16 MHz (Arduino Uno / Nano). The stream is intra-only: no inter model
 * tables fit in 2 KB of RAM. The board also drives the hobby face itself: each frame goes
 * through the servo mapper to a PCA9685 on the TWI bus (SDA = PC4/A4, SCL = PC5/A5, 400 kHz);
 * without a PCA9685 on the bus the servo part switches itself off (-DDEMO_SERVOS=0 leaves it
 * out). Servo calibration (cal_avr.c): the record in EEPROM, commands on the RX line, replies
 * between frames on TX.
 *
 * Build flags: -DDEMO_LOOP=0 plays the script once and then sleeps (simavr stops there);
 * -DDEMO_FAST skips the pacing; -DDEMO_FRAMES=N stops after N frames; -DDEMO_SIMAVR tags the ELF for simavr and prints the stack
 * high-water mark after the stream ("\nSTACK n\n"). */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>

#include "pca9685.h"
#include "port.h"
#include "twi_avr.h"

#ifndef F_CPU
#define F_CPU 16000000UL
#endif
#ifndef DEMO_BAUD
#define DEMO_BAUD 115200UL
#endif
#ifndef DEMO_LOOP
#define DEMO_LOOP 1
#endif
#ifndef DEMO_FRAMES
#define DEMO_FRAMES 0 /* 0: the whole script */
#endif
#ifndef DEMO_SERVOS
#define DEMO_SERVOS 1
#endif
#if DEMO_SERVOS
#include "cal_avr.h"
#endif

typedef struct {
    uint8_t started; /* the first frame went out: pace from now on */
#if DEMO_SERVOS
    uint8_t servos_ok;
    uint8_t cal_ok;
    pepfap_servo_t servo;
    pca9685_t pca;
    cal_avr_t cal;
#endif
} avr_port_t;

/* USART0 set-up, and for simavr the ELF tag and the stack paint: avr_start.h */
#ifdef DEMO_SIMAVR
#define AVR_START_SIMAVR
#endif
#define AVR_START_BAUD DEMO_BAUD
#include "avr_start.h"

static void uart_init(void)
{
    avr_uart_init(_BV(TXEN0)); /* TX only: cal_avr.c switches RX on */
}

static int uart_write(void *ctx, const uint8_t *data, size_t len)
{
    (void)ctx;
    while (len--) {
        loop_until_bit_is_set(UCSR0A, UDRE0);
        UCSR0A |= _BV(TXC0); /* writing 1 clears it: set again once this byte has left */
        UDR0 = *data++;
    }
    return 0;
}

/* Timer1, prescaler 256: 62500 ticks per second; CTC at OCR1A = 62500 / fps - 1. */
static void timer_init(uint8_t fps)
{
    TCCR1A = 0;
    TCCR1B = 0;
    TCNT1 = 0;
    OCR1A = (uint16_t)(62500u / fps - 1u);
    TIFR1 = _BV(OCF1A);
    TCCR1B = _BV(WGM12) | _BV(CS12);
}

/* Between frames: a received calibration command is handled (its reply goes out here, never
 * inside a stream frame). */
static void poll_commands(avr_port_t *p)
{
#if DEMO_SERVOS
    if (p->cal_ok)
        cal_avr_poll(&p->cal);
#else
    (void)p;
#endif
    __asm__ __volatile__("" ::: "memory"); /* the RX interrupt changes the parser's state */
}

/* The first frame goes out at once. */
static void timer_wait_frame(void *ctx)
{
    avr_port_t *p = ctx;
#ifndef DEMO_FAST
    if (!p->started) {
        p->started = 1;
        TCNT1 = 0;
        TIFR1 = _BV(OCF1A);
        return;
    }
    while (bit_is_clear(TIFR1, OCF1A))
        poll_commands(p);
    TIFR1 = _BV(OCF1A);
#else
    poll_commands(p);
#endif
}

#if DEMO_SERVOS
/* After each frame went out: the same FAPs move the local face. */
static void servo_frame(void *ctx, const pepfap_fap_frame_t *frame, const uint8_t *data, size_t len)
{
    avr_port_t *p = ctx;
    (void)data;
    (void)len;
    if (!p->cal_ok || !frame)
        return;
    /* While a channel is being calibrated the stream does not drive the servos. */
    if (!pepfap_servo_cmd_tick(&p->cal.cmd) && pepfap_servo_update(&p->servo, frame) < 0)
        p->servos_ok = 0;
    if (p->servos_ok && pca9685_update(&p->pca, &p->servo) != 0)
        p->servos_ok = 0;
}

static void servos_init(avr_port_t *p)
{
    twi_init(400000UL); /* 400 kHz: TWBR 12 at 16 MHz */
    p->pca.ctx = NULL;
    p->pca.i2c_write = twi_write;
    p->pca.delay_us = twi_delay_us;
    p->pca.addr7 = PEPFAP_PCA9685_ADDR;
    /* The calibration (EEPROM record, commands) runs with or without a PCA9685 on the bus. */
    p->cal_ok = cal_avr_begin(&p->cal, &p->servo, &pepfap_servo_hobby_face, uart_write) == 0;
    p->servos_ok = p->cal_ok && pca9685_begin(&p->pca) == 0;
}
#endif

#ifdef DEMO_SIMAVR
static void report_stack(void)
{
    uint16_t used = avr_stack_used(), v;
    char text[16];
    uint8_t i = 0, k;
    text[i++] = '\n';
    text[i++] = 'S'; text[i++] = 'T'; text[i++] = 'A'; text[i++] = 'C'; text[i++] = 'K'; text[i++] = ' ';
    for (v = 10000; v > 0; v /= 10)
        if (used >= v || v == 1) {
            k = (uint8_t)((used / v) % 10u);
            text[i++] = (char)('0' + k);
        }
    text[i++] = '\n';
    uart_write(NULL, (const uint8_t *)text, i);
}
#endif

int main(void)
{
    demo_config_t cfg;
    demo_port_t port;
    demo_result_t res;
    avr_port_t ap;

    demo_config_default(&cfg); /* intra-only, start codes + CRC-16, 25 fps */
    cfg.loop = DEMO_LOOP;
    cfg.max_frames = DEMO_FRAMES;
    uart_init();
    timer_init(cfg.enc.frame_rate);
    ap.started = 0;
    port.ctx = &ap;
    port.write = uart_write;
    port.wait_frame = timer_wait_frame;
    port.sent = NULL;
#if DEMO_SERVOS
    servos_init(&ap);
    port.sent = servo_frame;
#endif
    (void)demo_run(&cfg, &port, &res);
#ifdef DEMO_SIMAVR
    report_stack();
#endif
    loop_until_bit_is_set(UCSR0A, TXC0); /* the last stop bit is out */
    cli();
    sleep_enable();
    sleep_cpu();
    for (;;)
        ;
}
