/* SPDX-License-Identifier: Zlib */
/*
 * simavr harness for the AVR receiver (examples/receiver/port_avr.c built with -DRX_SIMAVR):
 * plays an FBA stream into USART0 as a paced sender does (each piece that starts at a
 * byte-aligned start code 00 00 01 xx goes out PERIOD_MS after the previous one, at the
 * firmware's baud rate), acts as a PCA9685 at I2C address 0x40 on the TWI bus and prints every
 * write transaction it acknowledges, in the format of `pepfap servo --pca9685`:
 *     init RR VV            the first 5 transactions (the power-up sequence)
 *     frame N RR B0 B1 ...  every later one, N counted from 0
 * The firmware's UART output (its STACK / counter report) goes to stderr, and so do the cycle
 * figures from the probe pins (examples/receiver/probe_avr.h):
 *     CYCLES updates=U max=M sum=S max_span=X events=E event_max=M2 event_sum=S2
 *         PB0-high cycles per servo update (the decode work since the previous update + the
 *         update itself); events: only the updates after a decoder result (PB2), not the relax
 *         periods; max_span: the longest single busy stretch
 * Exit status 0 when the firmware stopped by itself (sleep with interrupts off), 1 on a time-out
 * (MAX_S simulated seconds), a crash or a bad argument.
 *
 *   simavr_rx FIRMWARE.elf STREAM.fba [PERIOD_MS [MAX_S]]
 *
 * Diagnostics (environment): RXTRACE=1 logs pieces, busy spans and updates; RXPROF=FILE writes
 * a PC sample every 101 busy cycles (a profile: map the addresses with avr-nm); RXSTACK=1
 * prints the lowest SP, the PC there and the stack bytes (return addresses) at that moment;
 * RXCYC_UPD=N RXCYC_OUT=FILE charges every instruction's cycles to its address in the busy time
 * of update N after a decoder result (-1: all of them) and writes the profile to FILE for
 * `python3 bench/avr/avrprof.py ELF FILE [LINES]` (the ELF built with -g for source lines).
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "avr_ioport.h"
#include "avr_twi.h"
#include "avr_uart.h"
#include "sim_avr.h"
#include "sim_elf.h"

#define PCA_ADDR 0x40u
#define INIT_WRITES 5u

static struct {
    int selected;     /* the current transaction addresses us (write) */
    uint8_t buf[256];
    unsigned len;
    unsigned long transactions;
} pca;

static avr_irq_t *twi_in;

static void print_transaction(void)
{
    unsigned i;
    if (pca.len == 0)
        return;
    if (pca.transactions < INIT_WRITES)
        printf("init");
    else
        printf("frame %lu", pca.transactions - INIT_WRITES);
    for (i = 0; i < pca.len; i++)
        printf(" %02X", pca.buf[i]);
    putchar('\n');
    pca.transactions++;
}

static void twi_hook(struct avr_irq_t *irq, uint32_t value, void *param)
{
    avr_twi_msg_irq_t v;
    (void)irq;
    (void)param;
    v.u.v = value;
    if (getenv("RXTRACE"))
        fprintf(stderr, "twi msg %02x addr %02x data %02x\n", v.u.twi.msg, v.u.twi.addr, v.u.twi.data);
    if (v.u.twi.msg & TWI_COND_STOP) {
        if (pca.selected)
            print_transaction();
        pca.selected = 0;
        pca.len = 0;
    }
    if (v.u.twi.msg & TWI_COND_START) {
        if (pca.selected) /* repeated start: the write so far is one transaction */
            print_transaction();
        pca.selected = 0;
        pca.len = 0;
        if ((v.u.twi.addr >> 1) == PCA_ADDR && !(v.u.twi.addr & 1u)) {
            pca.selected = 1;
            avr_raise_irq(twi_in, avr_twi_irq_msg(TWI_COND_ACK, v.u.twi.addr, 1));
        }
    }
    if (pca.selected && (v.u.twi.msg & TWI_COND_WRITE)) {
        avr_raise_irq(twi_in, avr_twi_irq_msg(TWI_COND_ACK, v.u.twi.addr, 1));
        if (pca.len < sizeof pca.buf)
            pca.buf[pca.len++] = v.u.twi.data;
    }
}

/* UART */
static int uart_xoff;
static void uart_out_hook(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    (void)param;
    fputc((int)(value & 0xFFu), stderr);
}
static void xon_hook(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq, (void)value, (void)param;
    uart_xoff = 0;
}
static void xoff_hook(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq, (void)value, (void)param;
    uart_xoff = 1;
}

/* probe pins */
static avr_t *avr;
static struct {
    int busy;
    avr_cycle_count_t since, acc, max_span, max, sum, ev_max, ev_sum;
    unsigned long updates, events;
    int event_pin;
} probe;
static void event_hook(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq, (void)param;
    probe.event_pin = value != 0;
}
static void busy_hook(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq, (void)param;
    if (value && !probe.busy)
        probe.since = avr->cycle;
    else if (!value && probe.busy) {
        avr_cycle_count_t d = avr->cycle - probe.since;
        probe.acc += d;
        if (getenv("RXTRACE"))
            fprintf(stderr, "  busy %.3f..%.3f ms (%llu)\n", probe.since / 16000.0, avr->cycle / 16000.0, (unsigned long long)d);
        if (d > probe.max_span)
            probe.max_span = d;
    }
    probe.busy = value != 0;
}
static int upd_level = -1;
/* RXCYC_UPD: cycles charged to each instruction's address while busy, for one update after a
 * decoder result (N counted from 0) or all of them (-1) */
static unsigned long long cyc_win[65536], cyc_tot[65536];
static long cyc_upd = -2; /* -2: off */
static unsigned long cyc_calls;

static void update_hook(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq, (void)param;
    if ((int)(value != 0) == upd_level)
        return;
    if (upd_level >= 0) {
        if (getenv("RXTRACE"))
            fprintf(stderr, "update %lu at %.3f ms (%s): %llu cycles\n", probe.updates, avr->cycle / 16000.0, probe.event_pin ? "event" : "idle",
                    (unsigned long long)probe.acc);
        probe.updates++;
        probe.sum += probe.acc;
        if (probe.acc > probe.max)
            probe.max = probe.acc;
        if (cyc_upd != -2) {
            int take = probe.event_pin && (cyc_upd == -1 || (long)probe.events == cyc_upd);
            unsigned k;
            for (k = 0; k < 65536u; k++) {
                if (take)
                    cyc_tot[k] += cyc_win[k];
                cyc_win[k] = 0;
            }
            cyc_calls += (unsigned long)take;
        }
        if (probe.event_pin) { /* after a decoder result, not a relax period */
            probe.events++;
            probe.ev_sum += probe.acc;
            if (probe.acc > probe.ev_max)
                probe.ev_max = probe.acc;
        }
        probe.acc = 0;
    }
    upd_level = value != 0;
}

static void no_sleep(avr_t *a, avr_cycle_count_t how_long)
{
    (void)a, (void)how_long;
}

static unsigned char *slurp(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    unsigned char *d;
    long n;
    if (!f || fseek(f, 0, SEEK_END) != 0 || (n = ftell(f)) < 0 || fseek(f, 0, SEEK_SET) != 0) {
        if (f)
            fclose(f);
        return NULL;
    }
    d = malloc((size_t)n + 1);
    if (d && fread(d, 1, (size_t)n, f) != (size_t)n) {
        free(d);
        d = NULL;
    }
    fclose(f);
    *len = (size_t)n;
    return d;
}

int main(int argc, char **argv)
{
    elf_firmware_t fw;
    unsigned char *data;
    size_t len, sent = 0, piece_end = 0;
    double period_ms = argc > 3 ? atof(argv[3]) : 40.0, max_s = argc > 4 ? atof(argv[4]) : 60.0;
    avr_cycle_count_t next_due, period, limit, byte_due = 0, byte_cycles, prof_next = 0;
    FILE *prof;
    int stack_watch = getenv("RXSTACK") != NULL;
    unsigned min_sp = 0xFFFFu, min_sp_pc = 0;
    static uint8_t stack_copy[512];
    avr_irq_t *uart_in;
    uint32_t flags = 0;
    int state;

    if (argc < 3 || period_ms <= 0 || max_s <= 0) {
        fprintf(stderr, "usage: simavr_rx FIRMWARE.elf STREAM.fba [PERIOD_MS [MAX_S]]\n");
        return 1;
    }
    memset(&fw, 0, sizeof fw);
    if (elf_read_firmware(argv[1], &fw) != 0 || !fw.mmcu[0]) {
        fprintf(stderr, "simavr_rx: %s: not an ELF tagged with AVR_MCU\n", argv[1]);
        return 1;
    }
    data = slurp(argv[2], &len);
    if (!data) {
        fprintf(stderr, "simavr_rx: cannot read %s\n", argv[2]);
        return 1;
    }
    avr = avr_make_mcu_by_name(fw.mmcu);
    if (!avr) {
        fprintf(stderr, "simavr_rx: unknown part %s\n", fw.mmcu);
        return 1;
    }
    avr_init(avr);
    avr_load_firmware(avr, &fw);
    if (!avr->frequency)
        avr->frequency = 16000000;
    avr->log = 0;
    avr->sleep = no_sleep; /* simavr would sleep in real time otherwise */

    /* UART: no console printing, no polling sleep; bytes in, text out */
    avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
    flags &= ~(uint32_t)(AVR_UART_FLAG_STDIO | AVR_UART_FLAG_POLL_SLEEP);
    avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
    uart_in = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT), uart_out_hook, NULL);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XON), xon_hook, NULL);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XOFF), xoff_hook, NULL);

    /* TWI: we are the PCA9685 */
    twi_in = avr_io_getirq(avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_INPUT);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_OUTPUT), twi_hook, NULL);

    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), IOPORT_IRQ_PIN0), busy_hook, NULL);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), IOPORT_IRQ_PIN1), update_hook, NULL);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), IOPORT_IRQ_PIN2), event_hook, NULL);

    period = (avr_cycle_count_t)(period_ms * 1e-3 * avr->frequency);
    limit = (avr_cycle_count_t)(max_s * avr->frequency);
    /* 10 bits per byte at the firmware's rate: 115200 baud from 16 MHz is 117647 (U2X, UBRR 16) */
    byte_cycles = (avr_cycle_count_t)(10.0 * avr->frequency / 117647.0) + 1;
    next_due = (avr_cycle_count_t)(0.05 * avr->frequency); /* 50 ms: the firmware is up */
    if (getenv("RXCYC_UPD") && getenv("RXCYC_OUT"))
        cyc_upd = atol(getenv("RXCYC_UPD"));
    prof = getenv("RXPROF") ? fopen(getenv("RXPROF"), "w") : NULL;
    for (;;) {
        {
            avr_flashaddr_t pc0 = avr->pc;
            avr_cycle_count_t c0 = avr->cycle;
            int busy0 = probe.busy;
            state = avr_run(avr);
            if (cyc_upd != -2 && (busy0 || probe.busy))
                cyc_win[(pc0 >> 1) & 65535u] += avr->cycle - c0;
        }
        if (stack_watch) { /* the deepest stack and where it happened */
            unsigned sp = (unsigned)avr->data[0x5D] | ((unsigned)avr->data[0x5E] << 8);
            if (sp < min_sp) {
                min_sp = sp;
                min_sp_pc = (unsigned)avr->pc;
                memcpy(stack_copy, avr->data + sp, 0x900u - sp < sizeof stack_copy ? 0x900u - sp : sizeof stack_copy);
            }
        }
        if (prof && probe.busy && avr->cycle >= prof_next) { /* PC samples while busy */
            fprintf(prof, "%x\n", (unsigned)avr->pc);
            prof_next = avr->cycle + 101;
        }
        if (state == cpu_Done || state == cpu_Crashed || avr->cycle > limit)
            break;
        if (sent == piece_end && sent < len && avr->cycle >= next_due) {
            /* the next piece: up to the byte-aligned start code after the one it begins with */
            size_t i = sent + 1;
            while (i + 2 < len && !(data[i] == 0 && data[i + 1] == 0 && data[i + 2] == 1))
                i++;
            piece_end = i + 2 < len ? i : len;
            if (getenv("RXTRACE"))
                fprintf(stderr, "piece %zu..%zu at %.3f ms\n", sent, piece_end, avr->cycle / 16000.0);
            next_due += period;
        }
        /* one byte per byte time of the line (simavr's own fifo then never fills: its XOFF
         * notification is not reliable enough to count on) */
        if (sent < piece_end && !uart_xoff && avr->cycle >= byte_due) {
            avr_raise_irq(uart_in, data[sent++]);
            byte_due = avr->cycle + byte_cycles;
        }
    }
    if (prof)
        fclose(prof);
    if (stack_watch)
    {
        unsigned k;
        fprintf(stderr, "MINSP 0x%x at pc 0x%x\n", min_sp, min_sp_pc);
        for (k = 0; k + 1 < 0x900u - min_sp && k < sizeof stack_copy - 1; k++)
            fprintf(stderr, "STK %u %02x%02x\n", min_sp + k, stack_copy[k], stack_copy[k + 1]);
    }
    if (cyc_upd != -2) { /* bench/avr/avrprof.py reads this: "pc cycles" lines, then the calls */
        FILE *o = fopen(getenv("RXCYC_OUT"), "w");
        unsigned k;
        if (o) {
            for (k = 0; k < 65536u; k++)
                if (cyc_tot[k])
                    fprintf(o, "%#x %llu\n", k * 2u, cyc_tot[k]);
            fprintf(o, "avrprof: probe 0: %lu calls, 0 cycles\n", cyc_calls);
            fclose(o);
        }
    }
    fflush(stdout);
    fprintf(stderr, "\nCYCLES updates=%lu max=%llu sum=%llu max_span=%llu events=%lu event_max=%llu event_sum=%llu\n",
            probe.updates, (unsigned long long)probe.max, (unsigned long long)probe.sum,
            (unsigned long long)probe.max_span, probe.events, (unsigned long long)probe.ev_max,
            (unsigned long long)probe.ev_sum);
    fprintf(stderr, "SIM cycles=%llu bytes_sent=%zu of %zu transactions=%lu\n",
            (unsigned long long)avr->cycle, sent, len, pca.transactions);
    free(data);
    if (state != cpu_Done) {
        fprintf(stderr, "simavr_rx: the firmware did not stop by itself (%s)\n",
                state == cpu_Crashed ? "crashed" : "time-out");
        return 1;
    }
    return 0;
}
