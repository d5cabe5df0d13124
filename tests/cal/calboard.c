/* SPDX-License-Identifier: Zlib */
/* calboard: a simulated board for `pepfap servo --calibrate`: the library's command handler
 * (pepfap_servo_cmd_*) on the hobby face, on a pseudo-terminal, with an FBA stream going out on
 * the same line (the golden 'sc' intra frame of SPEC.md 9, every frame period) and the record
 * "EEPROM" in a file.
 *
 *   calboard LINK_PATH --eeprom FILE [--log FILE] [--seconds N]
 *   calboard --print FILE
 *
 * LINK_PATH becomes a symlink to the pty slave; "ready" and then "boot: stored record" or
 * "boot: defaults" go to stdout. Every 40 ms: one frame period (pepfap_servo_cmd_tick(), else the
 * stream's neutral frame through pepfap_servo_update()); the positions go to the log whenever
 * they change ("TICK p0 p1 ... p8"). Stops on SIGTERM/SIGINT or after N seconds (default 60).
 * --print: the stored record as text, one channel per line, or "no valid record". */
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "pepfap.h"
#include "tty.h"

static volatile sig_atomic_t stop;
static void on_signal(int sig)
{
    (void)sig;
    stop = 1;
}

typedef struct {
    int master;
    const char *ee_path;
} board_t;

/* The master is non-blocking (nobody may read the line for a while): wait for room, bounded. */
static int write_nb(int fd, const uint8_t *d, size_t n, int wait_ms)
{
    while (n) {
        ssize_t w = write(fd, d, n);
        if (w > 0) {
            d += w;
            n -= (size_t)w;
            continue;
        }
        if (w < 0 && (errno == EAGAIN || errno == EINTR)) {
            struct pollfd o;
            o.fd = fd;
            o.events = POLLOUT;
            if (poll(&o, 1, wait_ms) <= 0)
                return -1;
            continue;
        }
        return -1;
    }
    return 0;
}

static int b_write(void *ctx, const uint8_t *d, size_t n)
{
    board_t *b = ctx;
    return write_nb(b->master, d, n, 1000);
}

static int b_store(void *ctx, const uint8_t *d, size_t n)
{
    board_t *b = ctx;
    uint8_t erased[PEPFAP_SERVO_CAL_BYTES_MAX];
    char tmp[4096];
    FILE *f;
    if (!d) {
        memset(erased, 0xFF, sizeof erased);
        d = erased;
        n = sizeof erased;
    }
    snprintf(tmp, sizeof tmp, "%s.tmp", b->ee_path);
    f = fopen(tmp, "wb");
    if (!f || fwrite(d, 1, n, f) != n || fclose(f) != 0)
        return -1;
    return rename(tmp, b->ee_path) == 0 ? 0 : -1;
}

static size_t load(const char *path, uint8_t *buf, size_t size)
{
    FILE *f = fopen(path, "rb");
    size_t n;
    if (!f)
        return 0;
    n = fread(buf, 1, size, f);
    fclose(f);
    return n;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec / 1e9;
}

int main(int argc, char **argv)
{
    static const uint8_t sc_frame[] = {0x00, 0x00, 0x01, 0xBB, 0xB1, 0x90, 0x01, 0x96, 0x00, 0x02, 0xC0,
                                       0x04, 0x92, 0x49, 0x00, 0x78, 0x89, 0x82};
    const pepfap_servo_map_t *hard = &pepfap_servo_hobby_face;
    const char *link = NULL, *log_path = NULL;
    double seconds = 60, t_end, t_next;
    uint8_t ee[PEPFAP_SERVO_CAL_BYTES_MAX];
    size_t ee_len;
    pepfap_servo_cmd_t cmd;
    pepfap_servo_t servo;
    pepfap_servo_channel_t ram[PEPFAP_SERVO_FACE_CHANNELS];
    uint16_t last[PEPFAP_SERVO_FACE_CHANNELS] = {0};
    pepfap_fap_frame_t neutral;
    board_t b;
    FILE *log = NULL;
    char name[256];
    int slave, i;
    unsigned long tick = 0;
    pepfap_err_t e;
    struct sigaction sa;

    memset(&b, 0, sizeof b);
    if (argc == 3 && strcmp(argv[1], "--print") == 0) {
        pepfap_servo_cal_t cal;
        unsigned c;
        ee_len = load(argv[2], ee, sizeof ee);
        if (pepfap_servo_cal_read(&cal, ee, ee_len, hard) != PEPFAP_OK) {
            printf("no valid record\n");
            return 0;
        }
        for (c = 0; c < cal.count; c++)
            printf("ch %u neutral %u min %u max %u trim %d dir %d\n", c, (unsigned)cal.ch[c].neutral_us,
                   (unsigned)cal.ch[c].min_us, (unsigned)cal.ch[c].max_us, (int)cal.ch[c].trim_us,
                   (int)cal.ch[c].direction);
        return 0;
    }
    for (i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--eeprom") == 0 && i + 1 < argc)
            b.ee_path = argv[++i];
        else if (strcmp(argv[i], "--log") == 0 && i + 1 < argc)
            log_path = argv[++i];
        else if (strcmp(argv[i], "--seconds") == 0 && i + 1 < argc)
            seconds = atof(argv[++i]);
        else if (argv[i][0] != '-' && !link)
            link = argv[i];
        else {
            fprintf(stderr, "usage: calboard LINK_PATH --eeprom FILE [--log FILE] [--seconds N] | --print FILE\n");
            return 2;
        }
    }
    if (!link || !b.ee_path) {
        fprintf(stderr, "calboard: LINK_PATH and --eeprom are needed\n");
        return 2;
    }
    if (openpty(&b.master, &slave, name, NULL, NULL) != 0 || tty_set_raw(slave, 115200) != 0) {
        perror("calboard: openpty");
        return 1;
    }
    fcntl(b.master, F_SETFL, fcntl(b.master, F_GETFL) | O_NONBLOCK);
    unlink(link);
    if (symlink(name, link) != 0) {
        perror("calboard: symlink");
        return 1;
    }
    if (log_path && !(log = fopen(log_path, "w"))) {
        perror("calboard: log");
        return 1;
    }
    ee_len = load(b.ee_path, ee, sizeof ee);
    e = pepfap_servo_cmd_init(&cmd, &servo, hard, ram, ee_len ? ee : NULL, ee_len);
    if (e < 0) {
        fprintf(stderr, "calboard: init: %s\n", pepfap_strerror(e));
        return 1;
    }
    cmd.ctx = &b;
    cmd.write = b_write;
    cmd.store = b_store;
    pepfap_fap_clear(&neutral);
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);
    printf("ready\nboot: %s\n", e == PEPFAP_OK ? "stored record" : "defaults");
    fflush(stdout);

    t_next = now_s();
    t_end = t_next + seconds;
    while (!stop && now_s() < t_end) {
        struct pollfd p;
        double t = now_s();
        int wait_ms = (int)((t_next - t) * 1000.0);
        p.fd = b.master;
        p.events = POLLIN;
        if (poll(&p, 1, wait_ms > 0 ? wait_ms : 0) > 0 && (p.revents & POLLIN)) {
            uint8_t buf[256];
            ssize_t n = read(b.master, buf, sizeof buf), k;
            for (k = 0; k < n; k++)
                (void)pepfap_servo_cmd_feed(&cmd, buf[k]);
        }
        if (now_s() >= t_next) { /* one frame period */
            unsigned c;
            int changed = 0;
            struct pollfd o;
            t_next += 0.04;
            if (!pepfap_servo_cmd_tick(&cmd) && pepfap_servo_update(&servo, &neutral) < 0)
                break;
            for (c = 0; c < hard->count; c++)
                if (servo.pulse_us[c] != last[c])
                    changed = 1;
            if (changed && log) {
                fprintf(log, "%lu", tick);
                for (c = 0; c < hard->count; c++)
                    fprintf(log, " %u", (unsigned)(last[c] = servo.pulse_us[c]));
                fputc('\n', log);
                fflush(log);
            }
            tick++;
            /* the stream on the same line, when there is room (nobody may be reading yet) */
            o.fd = b.master;
            o.events = POLLOUT;
            if (poll(&o, 1, 0) > 0 && (o.revents & POLLOUT))
                (void)write_nb(b.master, sc_frame, sizeof sc_frame, 0);
        }
    }
    if (log)
        fclose(log);
    unlink(link);
    close(slave);
    close(b.master);
    return 0;
}
