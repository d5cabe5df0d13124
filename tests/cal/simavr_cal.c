/* SPDX-License-Identifier: Zlib */
/* simavr_cal: the ATmega328P serial demo (examples/serial_demo, built with cal_avr.c) under
 * libsimavr, calibrated over its UART. The harness plays the host: it sends command frames into
 * USART0's receiver at the line rate and reads the replies out of the FBA stream on TX.
 *
 *   1. boot with an erased EEPROM: R returns the compiled-in defaults
 *   2. T outside the hard limits: refused, P shows nothing moved; T inside: the servo moves
 *   3. W a narrowed record, S: the EEPROM holds exactly those bytes
 *   4. simulated reset (avr_reset: the core restarts, the EEPROM keeps its bytes): R returns the
 *      record loaded at boot
 *   5. power cycle: a NEW simulator instance whose EEPROM is loaded from the saved bytes (as
 *      `simavr -ee` would): R returns the record, P shows the calibrated neutrals
 *   6. one EEPROM byte damaged, reset: R returns the defaults (CRC fallback)
 *   7. D: defaults, the stored record erased; after a reset R returns the defaults
 * It also reads the stack high-water mark from the painted RAM (the firmware paints it at
 * start-up) after the commands. Prints "simavr_cal: N checks passed" or the first failure.
 *
 *   simavr_cal FIRMWARE.elf
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <simavr/avr_eeprom.h>
#include <simavr/avr_uart.h>
#include <simavr/sim_avr.h>
#include <simavr/sim_elf.h>

#include "pepfap.h"

#define F_CPU 16000000u
/* simavr 1.6's EEPROM ioctls return -1 on success too (the module's result is never set to 0;
 * seen in its disassembly); -2 is their error. */
#define EE_IOCTL_ERR (-2)
#define BYTE_CYCLES 1400u /* one byte at 115200 baud 8N1: 16e6 * 10 / 115200 = 1389 cycles */

static avr_t *avr;
static elf_firmware_t fw;
static uint8_t tx[1 << 20];
static size_t tx_n, tx_total;
static int checks;

static void fail(const char *what)
{
    fprintf(stderr, "simavr_cal: FAIL after %d checks: %s\n", checks, what);
    exit(1);
}
#define CHECK(c, what)                                                                             \
    do {                                                                                           \
        if (!(c))                                                                                  \
            fail(what);                                                                            \
        checks++;                                                                                  \
    } while (0)

static unsigned stack_used(void);

/* simavr's UART input FIFO (64 bytes) raises XOFF when full and XON while it has room; its
 * receiver paces bytes at its own idea of the line rate, so the harness waits on XOFF instead of
 * losing bytes. */
static volatile int rx_full;
static void on_xoff(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    (void)value;
    (void)param;
    rx_full = 1;
}
static void on_xon(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    (void)value;
    (void)param;
    rx_full = 0;
}

static void on_tx(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    (void)param;
    tx_total++;
    if (tx_n < sizeof tx)
        tx[tx_n++] = (uint8_t)value;
}

static void run_cycles(uint64_t n)
{
    uint64_t end = avr->cycle + n;
    while (avr->cycle < end) {
        int st = avr_run(avr);
        if (st == cpu_Done || st == cpu_Crashed)
            fail("the firmware stopped");
    }
}

static void start(const uint8_t *eeprom, size_t ee_len)
{
    uint32_t flags = 0;
    avr = avr_make_mcu_by_name("atmega328p");
    if (!avr)
        fail("no atmega328p in simavr");
    avr_init(avr);
    avr->frequency = F_CPU;
    avr_load_firmware(avr, &fw);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT), on_tx, NULL);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XOFF), on_xoff, NULL);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XON), on_xon, NULL);
    rx_full = 0;
    /* no console echo, no host sleeps when the firmware polls the UART */
    avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
    flags &= ~(uint32_t)(AVR_UART_FLAG_STDIO | AVR_UART_FLAG_POLL_SLEEP);
    avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
    if (eeprom) {
        avr_eeprom_desc_t d;
        d.ee = (uint8_t *)eeprom;
        d.offset = 0;
        d.size = (uint32_t)ee_len;
        if (avr_ioctl(avr, AVR_IOCTL_EEPROM_SET, &d) == EE_IOCTL_ERR)
            fail("EEPROM_SET");
    }
}

static void eeprom_get(uint8_t *buf, size_t len)
{
    avr_eeprom_desc_t d;
    d.ee = buf;
    d.offset = 0;
    d.size = (uint32_t)len;
    if (avr_ioctl(avr, AVR_IOCTL_EEPROM_GET, &d) == EE_IOCTL_ERR)
        fail("EEPROM_GET");
}

/* Finds a reply frame of type t in tx[from..]: payload (status first) into p; returns its
 * length or -1. */
static int find_reply(size_t from, uint8_t t, uint8_t *p)
{
    size_t i;
    for (i = from; i + 12 <= tx_n; i++) {
        size_t k, n = 0;
        uint16_t crc;
        if (memcmp(tx + i, "\0\0\1\xB2pc", 6) != 0 || tx[i + 6] != t)
            continue;
        for (k = i + 7; k < tx_n && tx[k] != '\n'; k += 2) {
            char h[3] = {(char)tx[k], (char)(k + 1 < tx_n ? tx[k + 1] : 0), 0};
            p[n++] = (uint8_t)strtoul(h, NULL, 16);
        }
        if (k >= tx_n || n < 3)
            return -1;
        crc = pepfap_servo_cal_crc16(0xFFFFu, &t, 1);
        crc = pepfap_servo_cal_crc16(crc, p, n - 2);
        if (crc != ((p[n - 2] << 8) | p[n - 1]))
            fail("reply CRC");
        return (int)n - 2;
    }
    return -1;
}

/* Sends a command at the line rate, then runs until its reply came (at most 2 s simulated). */
static int command(uint8_t type, const uint8_t *payload, size_t len, uint8_t *p)
{
    uint8_t f[512];
    size_t n = pepfap_servo_cmd_frame(type, payload, len, f, sizeof f), i, from = tx_n;
    avr_irq_t *in = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
    int r = -1, k;
    for (i = 0; i < n; i++) {
        int w;
        for (w = 0; w < 10000 && rx_full; w++)
            run_cycles(BYTE_CYCLES);
        if (rx_full)
            fail("the UART receiver stays full");
        avr_raise_irq(in, f[i]);
        run_cycles(BYTE_CYCLES);
    }
    for (k = 0; k < 400 && r < 0; k++) {
        run_cycles(80000); /* 5 ms */
        r = find_reply(from, (uint8_t)(type | 0x20), p);
    }
    if (r < 0) {
        size_t j, shown = 0;
        fprintf(stderr, "simavr_cal: no reply to '%c' (%zu bytes sent); frames seen since:", type, n);
        for (j = from; j + 6 < tx_n && shown < 8; j++)
            if (memcmp(tx + j, "\0\0\1\xB2pc", 6) == 0) {
                fprintf(stderr, " %c", tx[j + 6]);
                shown++;
            }
        fprintf(stderr, "\nsimavr_cal: stack high-water mark %u bytes, %zu bytes out\n", stack_used(), tx_n - from);
        fail("no reply");
    }
    return r;
}

/* Waits until the firmware has booted and sent its first stream bytes. */
static void boot(void)
{
    size_t before = tx_total;
    int k;
    tx_n = 0;
    for (k = 0; k < 400 && tx_total < before + 16; k++)
        run_cycles(80000);
    CHECK(tx_total >= before + 16, "the stream started");
}

static int cal_equal(const pepfap_servo_cal_t *a, const pepfap_servo_cal_t *b)
{
    unsigned c;
    if (a->count != b->count)
        return 0;
    for (c = 0; c < a->count; c++)
        if (a->ch[c].neutral_us != b->ch[c].neutral_us || a->ch[c].min_us != b->ch[c].min_us ||
            a->ch[c].max_us != b->ch[c].max_us || a->ch[c].trim_us != b->ch[c].trim_us ||
            a->ch[c].direction != b->ch[c].direction)
            return 0;
    return 1;
}

static unsigned stack_used(void)
{
    /* __heap_start..RAMEND painted 0xA5 by the firmware (DEMO_SIMAVR): count the untouched part */
    unsigned ramend = 0x8FF, i, lo = 0x100;
    for (i = lo; i <= ramend && avr->data[i] != 0xA5; i++)
        ; /* .data/.bss */
    while (i <= ramend && avr->data[i] == 0xA5)
        i++;
    return ramend - i + 1;
}

int main(int argc, char **argv)
{
    static const pepfap_servo_map_t *hard = &pepfap_servo_hobby_face;
    pepfap_servo_cal_t def, cal;
    uint8_t p[512], rec[PEPFAP_SERVO_CAL_BYTES_MAX], ee[1024], t[3];
    size_t rec_len;
    int n;
    if (argc != 2) {
        fprintf(stderr, "usage: simavr_cal FIRMWARE.elf\n");
        return 2;
    }
    if (elf_read_firmware(argv[1], &fw) != 0)
        fail("cannot read the ELF");
    if (pepfap_servo_cal_defaults(&def, hard) != PEPFAP_OK)
        fail("defaults");

    /* 1. erased EEPROM (all 0xFF, as a new chip): the defaults */
    memset(ee, 0xFF, sizeof ee);
    start(ee, sizeof ee);
    boot();
    n = command('R', NULL, 0, p);
    CHECK(n == 1 + (int)PEPFAP_SERVO_CAL_BYTES(9) && p[0] == 0, "R after an erased EEPROM");
    CHECK(pepfap_servo_cal_read(&cal, p + 1, (size_t)n - 1, hard) == PEPFAP_OK, "R record reads");
    CHECK(cal_equal(&cal, &def), "R: the compiled-in defaults");

    /* 2. try: the jaw (hard 1000..1800, slew 40) to 1400, then 1801: refused, nothing moves */
    t[0] = 0; t[1] = 0x78; t[2] = 0x05; /* 1400 */
    n = command('T', t, 3, p);
    CHECK(n == 4 && p[0] == 0, "T 1400 on the jaw accepted");
    run_cycles(16000000u / 2u); /* 0.5 s: the unpaced demo sends many frames, each a slew step */
    n = command('P', NULL, 0, p);
    CHECK(n == 2 + 18 && p[1] == 9 && (p[2] | (p[3] << 8)) == 1400, "P: the jaw reached 1400");
    t[1] = 0x09; t[2] = 0x07; /* 1801 */
    n = command('T', t, 3, p);
    CHECK(n == 4 && (int8_t)p[0] == PEPFAP_ERR_ARG, "T 1801 on the jaw refused");
    t[1] = 0xE7; t[2] = 0x03; /* 999 */
    n = command('T', t, 3, p);
    CHECK(n == 4 && (int8_t)p[0] == PEPFAP_ERR_ARG, "T 999 on the jaw refused");
    run_cycles(16000000u / 4u);
    n = command('P', NULL, 0, p);
    CHECK((p[2] | (p[3] << 8)) == 1400, "P: the jaw still at 1400");
    n = command('X', NULL, 0, p);
    CHECK(n == 1 && p[0] == 0, "X");

    /* 3. a narrowed record: jaw neutral 1050 in [1020, 1700], trim +10; brow_r reversed */
    cal = def;
    cal.ch[0].neutral_us = 1050;
    cal.ch[0].min_us = 1020;
    cal.ch[0].max_us = 1700;
    cal.ch[0].trim_us = 10;
    cal.ch[2].direction = 1;
    rec_len = pepfap_servo_cal_write(&cal, rec, sizeof rec);
    CHECK(rec_len == PEPFAP_SERVO_CAL_BYTES(9), "record written");
    {
        pepfap_servo_cal_t wide = cal;
        uint8_t wrec[PEPFAP_SERVO_CAL_BYTES_MAX];
        wide.ch[0].max_us = 1850; /* past the hard 1800 */
        (void)pepfap_servo_cal_write(&wide, wrec, sizeof wrec);
        n = command('W', wrec, rec_len, p);
        CHECK(n == 1 && (int8_t)p[0] == PEPFAP_ERR_ARG, "W of a widening record refused");
    }
    n = command('W', rec, rec_len, p);
    CHECK(n == 1 && p[0] == 0, "W accepted");
    n = command('S', NULL, 0, p);
    CHECK(n == 1 && p[0] == 0, "S accepted");
    eeprom_get(ee, sizeof ee);
    CHECK(memcmp(ee, rec, rec_len) == 0, "the EEPROM holds the record");
    printf("simavr_cal: stack high-water mark after the commands: %u bytes\n", stack_used());

    /* 4. simulated reset */
    avr_reset(avr);
    boot();
    n = command('R', NULL, 0, p);
    CHECK(n == 1 + (int)rec_len && memcmp(p + 1, rec, rec_len) == 0, "R after avr_reset: the stored record");
    run_cycles(16000000u / 4u);
    n = command('P', NULL, 0, p);
    CHECK((p[2] | (p[3] << 8)) >= 1020 && (p[2] | (p[3] << 8)) <= 1700,
          "P after reset: the stream drives the jaw within the stored limits");

    /* 5. power cycle: a new simulator, EEPROM from the saved bytes */
    eeprom_get(ee, sizeof ee);
    avr_terminate(avr);
    start(ee, sizeof ee);
    boot();
    n = command('R', NULL, 0, p);
    CHECK(n == 1 + (int)rec_len && memcmp(p + 1, rec, rec_len) == 0, "R after a power cycle: the stored record");

    /* 6. one byte damaged: the defaults */
    eeprom_get(ee, sizeof ee);
    ee[7] ^= 0x04; /* channel 0's min */
    {
        avr_eeprom_desc_t d = {ee, 0, sizeof ee};
        if (avr_ioctl(avr, AVR_IOCTL_EEPROM_SET, &d) == EE_IOCTL_ERR)
            fail("EEPROM_SET");
    }
    avr_reset(avr);
    boot();
    n = command('R', NULL, 0, p);
    CHECK(pepfap_servo_cal_read(&cal, p + 1, (size_t)n - 1, hard) == PEPFAP_OK &&
              cal_equal(&cal, &def), "damaged EEPROM record: the defaults");

    /* 7. D erases the stored record */
    {
        avr_eeprom_desc_t d = {rec, 0, (uint32_t)rec_len};
        if (avr_ioctl(avr, AVR_IOCTL_EEPROM_SET, &d) == EE_IOCTL_ERR)
            fail("EEPROM_SET");
    }
    avr_reset(avr);
    boot();
    n = command('R', NULL, 0, p);
    CHECK(memcmp(p + 1, rec, rec_len) == 0, "the record again");
    n = command('D', NULL, 0, p);
    CHECK(n == 1 && p[0] == 0, "D accepted");
    avr_reset(avr);
    boot();
    n = command('R', NULL, 0, p);
    CHECK(pepfap_servo_cal_read(&cal, p + 1, (size_t)n - 1, hard) == PEPFAP_OK &&
              cal_equal(&cal, &def), "after D and a reset: the defaults");
    avr_terminate(avr);
    printf("simavr_cal: %d checks passed\n", checks);
    return 0;
}
