/* SPDX-License-Identifier: Zlib */
/* Cortex-M4 port of the receiver for the Arm MPS2+ AN386 board (and qemu-system-arm -M
 * mps2-an386): CMSDK APB UART0 receives at RX_BAUD from its RX interrupt (IRQ 0) into a ring,
 * SysTick at 1 kHz times the half frame periods, the main loop sleeps (WFI) in between. This
 * build also takes INTER profile streams: the inter models live in a static RX_MODEL_WORDS
 * array (32 KB: every FAP at inter range code 1, or the 40 PEP FAPs at code 3).
 * The board has no PCA9685; i2c_write() here prints each write transaction on UART0's TX in
 * the format of `pepfap servo --pca9685` ("init RR VV", "frame N RR B0 B1 ..."), which is what
 * the CI test compares. A real board puts its I2C driver there. Start-up code and the core's
 * vectors: ../serial_demo/startup_cortexm.c (with the serial demo's cortexm.ld); the UART0 RX
 * entry (IRQ 0) is at the end of this file.
 *
 * -DRX_QEMU: once the face has relaxed to OFF after the frames stopped, print the counters
 * ("# FRAMES ...") and stop through semihosting (qemu -semihosting exits). */
#include <stdint.h>
#include <string.h>

#include "mps2_an386.h"
#include "receiver.h"

#ifndef RX_BAUD
#define RX_BAUD 115200u
#endif
#ifndef RX_FPS
#define RX_FPS 25u
#endif
#ifndef RX_MODEL_WORDS
#define RX_MODEL_WORDS 16384u
#endif
#ifndef RX_RING_BYTES
#define RX_RING_BYTES 256u /* a power of 2 */
#endif
static receiver_t rx;
static uint8_t dec_buf[PEPFAP_FBA_FRAME_BYTES_MAX + 8u];
static uint16_t model_mem[RX_MODEL_WORDS];

/* The ring: the interrupt writes at head, the main loop reads at tail. When it is full the
 * interrupt switches itself off and leaves the byte in the UART (the main loop switches it on
 * again once it made room): on the board the next byte then overruns, under qemu the sender
 * simply waits. */
static uint8_t ring[RX_RING_BYTES];
static volatile uint32_t ring_head, ring_tail;
static volatile uint32_t ms;

void UART0RX_Handler(void);
void UART0RX_Handler(void)
{
    UART0->intstatus = UART_INT_RX;
    while (UART0->state & UART_STATE_RXFULL) {
        uint32_t h = ring_head;
        if (h - ring_tail >= RX_RING_BYTES) {
            UART0->ctrl &= ~UART_CTRL_RXINT;
            return;
        }
        ring[h & (RX_RING_BYTES - 1u)] = (uint8_t)UART0->data;
        ring_head = h + 1u;
    }
}

/* Room in the ring again: the RX interrupt back on. A byte the handler left in the UART when
 * the ring was full raises no interrupt when it is switched on again: the UART latches its RX
 * interrupt only when a byte arrives with the interrupt enabled (qemu's cmsdk-apb-uart does the
 * same). So that byte would sit there for good and, as the sender waits for it to be read (under
 * qemu) or the next bytes overrun it (on the board), nothing more would arrive: the receiver
 * stopped reading the INTER demo after 598 bytes whenever its ring had filled up during a
 * decode (a known failure of issue 11). The interrupt is set pending by hand instead. */
static void uart_rx_resume(void)
{
    UART0->ctrl |= UART_CTRL_RXINT;
    if (UART0->state & UART_STATE_RXFULL)
        NVIC_ISPR0 = 1u << 0;
}

void SysTick_Handler(void);
void SysTick_Handler(void) { ms++; }

static void uart_put(const char *s, size_t n)
{
    while (n--) {
        while (UART0->state & UART_STATE_TXFULL)
            ;
        UART0->data = (uint8_t)*s++;
    }
}

static size_t put_hex(char *p, uint8_t v)
{
    static const char hex[] = "0123456789ABCDEF";
    p[0] = ' ';
    p[1] = hex[v >> 4];
    p[2] = hex[v & 15u];
    return 3;
}

static size_t put_dec(char *p, uint32_t v)
{
    char t[10];
    size_t n = 0, i;
    do {
        t[n++] = (char)('0' + v % 10u);
        v /= 10u;
    } while (v);
    for (i = 0; i < n; i++)
        p[i] = t[n - 1u - i];
    return n;
}

/* The PCA9685 stand-in: one text line per write transaction. */
static uint32_t transactions;
static int i2c_write(void *ctx, uint8_t addr7, const uint8_t *data, size_t len)
{
    char line[16 + 3 * (1 + 4 * PEPFAP_SERVO_MAX_CHANNELS)];
    size_t n = 0, i;
    (void)ctx;
    (void)addr7;
    if (len > 1u + 4u * PEPFAP_SERVO_MAX_CHANNELS)
        return -1;
    if (transactions < PEPFAP_PCA9685_INIT_WRITES) {
        memcpy(line, "init", 4);
        n = 4;
    } else {
        memcpy(line, "frame ", 6);
        n = 6 + put_dec(line + 6, transactions - PEPFAP_PCA9685_INIT_WRITES);
    }
    for (i = 0; i < len; i++)
        n += put_hex(line + n, data[i]);
    line[n++] = '\n';
    uart_put(line, n);
    transactions++;
    return 0;
}

#ifdef RX_QEMU
static void put_counter(const char *label, uint32_t v)
{
    char t[12];
    uart_put(label, strlen(label));
    uart_put(t, put_dec(t, v));
}

static void report_and_stop(void)
{
    const pepfap_fba_dec_stats_t *st = pepfap_fba_rx_stats(&rx.dec);
    put_counter("# FRAMES ", st->frames);
    put_counter(" DROPS ", st->errors);
    put_counter(" IDLES ", rx.idles);
    put_counter(" BYTES ", st->bytes_in);
    put_counter(" INTRA ", st->intra_frames);
    uart_put("\n", 1);
    semihosting_exit();
}
#endif

int main(void)
{
    pca9685_t pca;
    uint32_t last_half = 0, seen_head = 0;
    uint32_t half_ms = 1000u / (2u * RX_FPS);

    UART0->bauddiv = SYSCLK_HZ / RX_BAUD;
    UART0->ctrl = UART_CTRL_TX;
    pca.ctx = NULL;
    pca.i2c_write = i2c_write;
    pca.delay_us = NULL;
    pca.addr7 = PEPFAP_PCA9685_ADDR;
    if (receiver_init(&rx, dec_buf, sizeof dec_buf, model_mem, RX_MODEL_WORDS, &pca) != PEPFAP_OK)
        for (;;)
            ;
    SYST_RVR = SYSCLK_HZ / 1000u - 1u;
    SYST_CVR = 0;
    SYST_CSR = 0x7u; /* enable, interrupt, processor clock */
    NVIC_ISER0 = 1u << 0; /* UART0 RX */
    UART0->ctrl = UART_CTRL_TX | UART_CTRL_RX | UART_CTRL_RXINT;
    for (;;) {
        uint32_t head = ring_head;
        if (head != ring_tail) {
            uint32_t t = ring_tail & (RX_RING_BYTES - 1u), n = head - ring_tail;
            if (n > RX_RING_BYTES - t)
                n = RX_RING_BYTES - t;
            receiver_feed(&rx, &ring[t], n);
            ring_tail += n;
            uart_rx_resume();
            continue; /* take what else has arrived before decoding */
        }
        /* The line is quiet (nothing new since the last look): decode. */
        if (seen_head != head) {
            seen_head = head;
            receiver_poll(&rx);
        }
        if (ms - last_half >= half_ms) {
            last_half += half_ms;
            receiver_half_tick(&rx);
#ifdef RX_QEMU
            if (rx.went_off)
                report_and_stop();
#endif
            continue;
        }
        __asm__ volatile("cpsid i" ::: "memory");
        if (ring_head == ring_tail && ms - last_half < half_ms)
            __asm__ volatile("wfi");
        __asm__ volatile("cpsie i" ::: "memory");
    }
}

/* ---- the device interrupts: after the core's vectors (../serial_demo/startup_cortexm.c) ---- */
typedef void (*vector_t)(void);
__attribute__((section(".isr_vector.irq"), used)) static const vector_t irq_vectors[1] = {
    UART0RX_Handler, /* IRQ 0 */
};
