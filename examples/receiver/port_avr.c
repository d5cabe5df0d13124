/* SPDX-License-Identifier: Zlib */
/* ATmega328P (and 1284P) port of the receiver: USART0 receives at RX_BAUD (8N1) into a ring
 * buffer from its interrupt, Timer1 (CTC) ticks every half frame period, the PCA9685 sits on TWI
 * (SDA = PC4/A4, SCL = PC5/A5 on the 328P, 400 kHz). F_CPU 16 MHz (Arduino Uno / Nano). The
 * main loop sleeps (idle) until a byte or a tick arrives.
 *
 * Build flags: -DRX_SIMAVR tags the ELF for simavr and, once the face has relaxed to OFF after
 * the frames stopped, prints "STACK n" (bytes of stack used, painted at start-up) and the
 * counters on the UART and sleeps with interrupts off (simavr stops there). -DRX_BUF_BYTES=N
 * is the decoder's input buffer, -DRX_RING_BYTES=N (a power of 2, <= 128) the receive ring. */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>

#include "receiver.h"
#include "twi_avr.h"

#ifndef F_CPU
#define F_CPU 16000000UL
#endif
#ifndef RX_BAUD
#define RX_BAUD 115200UL
#endif
#ifndef RX_FPS
#define RX_FPS 25u /* the hobby face's relax timing counts frame periods at 25 fps */
#endif
#ifndef RX_BUF_BYTES
#define RX_BUF_BYTES 72u /* the largest frame of the link + 1: the demo's range-table frames are
                            71 bytes with start code and CRC (joy.fap's frames at most 52). With
                            the CRC (integrity mode) a frame is decoded as soon as its own bytes
                            are in: the 14 bits of arithmetic look-ahead lie in its stuffing and
                            CRC, and compaction drops everything before its start code. A longer
                            frame is dropped (PEPFAP_ERR_OVERFLOW). */
#endif
#ifndef RX_RING_BYTES
#define RX_RING_BYTES 64u /* 5.6 ms of bytes at 115200 baud: longer than any decode + TWI write */
#endif
#ifndef RX_POLL_BYTES
#define RX_POLL_BYTES 48u /* decode at the latest after this many bytes without a pause */
#endif
#if (RX_RING_BYTES & (RX_RING_BYTES - 1u)) != 0 || RX_RING_BYTES > 128u
#error "RX_RING_BYTES must be a power of 2, at most 128"
#endif

/* USART0 set-up, and for simavr the ELF tag and the stack paint: ../serial_demo/avr_start.h */
#ifdef RX_SIMAVR
#define AVR_START_SIMAVR
#endif
#define AVR_START_BAUD RX_BAUD
#include "avr_start.h"

static receiver_t rx;
static uint8_t dec_buf[RX_BUF_BYTES];

/* The ring: the interrupt writes at head, the main loop reads at tail. A byte that finds the
 * ring full is dropped and counted; the decoder then sees a damaged frame (CRC) and drops it. */
static uint8_t ring[RX_RING_BYTES];
static volatile uint8_t ring_head;
static volatile uint8_t ring_tail;
static volatile uint8_t ring_lost; /* bytes lost to a full ring (wraps) */
static volatile uint8_t tick;
#ifdef RX_SIMAVR
static volatile uint32_t rx_bytes; /* received by the interrupt */
static uint32_t fed_total;         /* handed to the receiver */
#endif

/* The 328P calls it USART_RX, the 1284P USART0_RX. */
#if defined(USART0_RX_vect)
#define RX_VECT USART0_RX_vect
#else
#define RX_VECT USART_RX_vect
#endif
ISR(RX_VECT)
{
    uint8_t h = ring_head, b = UDR0;
#ifdef RX_SIMAVR
    rx_bytes++;
#endif
    if ((uint8_t)(h - ring_tail) >= RX_RING_BYTES) {
        ring_lost++;
        return;
    }
    ring[h & (RX_RING_BYTES - 1u)] = b;
    ring_head = (uint8_t)(h + 1u);
    TCNT2 = 0;
    TIFR2 = _BV(OCF2A);
    TIMSK2 = _BV(OCIE2A);
}

ISR(TIMER1_COMPA_vect) { tick = 1; }

/* Line idle: Timer2 (CTC, prescaler 64: 4 us) restarts at every received byte; its compare
 * interrupt, RX_IDLE_US after the last byte, says the sender's burst (a frame) is over. */
#ifndef RX_IDLE_US
#define RX_IDLE_US 200u /* 2.3 byte times at 115200 baud */
#endif
static volatile uint8_t line_idle;
ISR(TIMER2_COMPA_vect)
{
    line_idle = 1;
    TIMSK2 = 0; /* once per gap */
}

static void uart_init(void)
{
    avr_uart_init(_BV(RXEN0) | _BV(RXCIE0)
#ifdef RX_SIMAVR
                  | _BV(TXEN0)
#endif
    );
}

/* Timer1, prescaler 256 (62500 ticks per second), CTC every half frame period. */
static void timer_init(void)
{
    TCCR1A = 0;
    TCCR1B = 0;
    TCNT1 = 0;
    OCR1A = (uint16_t)(62500u / (2u * RX_FPS) - 1u);
    TIFR1 = _BV(OCF1A);
    TIMSK1 = _BV(OCIE1A);
    TCCR1B = _BV(WGM12) | _BV(CS12);
    TCCR2A = _BV(WGM21); /* CTC */
    OCR2A = (uint8_t)(RX_IDLE_US / 4u - 1u);
    TCCR2B = _BV(CS22); /* prescaler 64 */
}

#ifdef RX_SIMAVR
static void put(const char *s)
{
    while (*s) {
        loop_until_bit_is_set(UCSR0A, UDRE0);
        UCSR0A |= _BV(TXC0);
        UDR0 = (uint8_t)*s++;
    }
}

static void put_num(const char *label, uint32_t v)
{
    char text[12];
    uint8_t i = sizeof text - 1u;
    text[i] = '\0';
    do {
        text[--i] = (char)('0' + (uint8_t)(v % 10u));
        v /= 10u;
    } while (v && i);
    put(label);
    put(text + i);
}

static void report_and_stop(void)
{
    put_num("\nSTACK ", avr_stack_used());
    put_num("\nFRAMES ", pepfap_fba_rx_stats(&rx.dec)->frames);
    put_num(" DROPS ", pepfap_fba_rx_stats(&rx.dec)->errors);
    put_num(" IDLES ", rx.idles);
    put_num(" I2C_ERRORS ", rx.i2c_errors);
    put_num(" RING_LOST ", ring_lost);
    put_num(" RX ", rx_bytes);
    put_num(" FED ", fed_total);
    put_num(" BYTES ", pepfap_fba_rx_stats(&rx.dec)->bytes_in);
    put_num(" LAST_ERROR -", (uint32_t)-pepfap_fba_rx_stats(&rx.dec)->last_error);
    put("\n");
    loop_until_bit_is_set(UCSR0A, TXC0);
    cli();
    sleep_enable();
    sleep_cpu();
}
#endif

/* Out of main() so that its locals do not stay on the stack for good. */
static __attribute__((noinline)) void start(void)
{
    pca9685_t pca;
#ifdef RX_PROBE_HEADER
    DDRB |= _BV(PB0) | _BV(PB1) | _BV(PB2);
#endif
    uart_init();
    twi_init(400000UL);
    pca.ctx = NULL;
    pca.i2c_write = twi_write;
    pca.delay_us = twi_delay_us;
    pca.addr7 = PEPFAP_PCA9685_ADDR;
    if (receiver_init(&rx, dec_buf, sizeof dec_buf, NULL, 0, &pca) != PEPFAP_OK)
        for (;;)
            ; /* a build error (buffer size): nothing is driven */
    timer_init();
}

int main(void)
{
    uint8_t pending = 0; /* bytes fed since the last poll */
    start();
    SMCR = (uint8_t)(SMCR & (uint8_t)~(_BV(SM2) | _BV(SM1) | _BV(SM0))); /* idle (set_sleep_mode trips -Wconversion) */
    sei();
    for (;;) {
        uint8_t head = ring_head, n;
        if (head != ring_tail) {
            /* the contiguous part of the ring from tail */
            uint8_t t = (uint8_t)(ring_tail & (RX_RING_BYTES - 1u));
            n = (uint8_t)(head - ring_tail);
            if (n > RX_RING_BYTES - t)
                n = (uint8_t)(RX_RING_BYTES - t);
            receiver_feed(&rx, &ring[t], n);
#ifdef RX_SIMAVR
            fed_total += n;
#endif
            ring_tail = (uint8_t)(ring_tail + n);
            pending = (uint8_t)(pending + n);
        }
        /* Decode when the burst is over, or every RX_POLL_BYTES bytes of a long one. */
        if (line_idle || pending >= RX_POLL_BYTES) {
            line_idle = 0;
            pending = 0;
            receiver_poll(&rx);
        }
        if (tick) {
            tick = 0;
            receiver_half_tick(&rx);
#ifdef RX_SIMAVR
            if (rx.went_off)
                report_and_stop();
#endif
        }
        cli();
        if (ring_head == ring_tail && !tick && !line_idle) {
            sleep_enable();
            sei();
            sleep_cpu(); /* the instruction after sei runs first: no wake-up is missed */
            sleep_disable();
        }
        sei();
    }
}
