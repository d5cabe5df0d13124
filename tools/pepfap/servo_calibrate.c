/* SPDX-License-Identifier: Zlib */
/* pepfap servo --calibrate DEVICE: an interactive terminal tool that calibrates a board's servos
 * over the stream's UART with the command frames of pepfap_servo.h (read the record, try a
 * position, write, store, defaults). The board refuses every position outside its compiled-in
 * hard limits and every record that would widen them; the tool shows what it refused.
 *
 * Keys (raw terminal): up/down or k/j select a channel; left/right or h/l move it 10 us, ','
 * and '.' 1 us; '[' marks min, ']' max, 'n' neutral (trim 0) at the position; '+'/'-' trim
 * +-1 us; 'r' reverses the direction; 'w' writes and stores the record; 'd' restores the
 * compiled-in defaults (and erases the stored record); 'q' quits (the stream drives again). */
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "pepfap.h"
#include "servo_calibrate.h"
#include "tty.h"

#define REPLY_MS 1500 /* per attempt */
#define ATTEMPTS 3

static struct termios saved_tio;
static int tio_saved;

static void restore_tty(void)
{
    if (tio_saved)
        tcsetattr(STDIN_FILENO, TCSANOW, &saved_tio);
    tio_saved = 0;
}

static void on_signal(int sig)
{
    restore_tty();
    signal(sig, SIG_DFL);
    raise(sig);
}

typedef struct {
    int fd;
    /* reply parser */
    uint8_t st, type, hexhi, buf[PEPFAP_SERVO_CMD_PAYLOAD_MAX + 8];
    size_t n;
} link_t;

static const uint8_t prefix[6] = {0x00, 0x00, 0x01, 0xB2, 'p', 'c'};

static int hexv(uint8_t c)
{
    return c >= '0' && c <= '9' ? c - '0' : (c >= 'A' && c <= 'F' ? c - 'A' + 10 : -1);
}

/* One byte from the board; 1 when a reply frame with a good CRC is complete in l->buf. */
static int parse(link_t *l, uint8_t c)
{
    if (l->st < 6) {
        l->st = c == prefix[l->st] ? (uint8_t)(l->st + 1) : (c == 0 ? (l->st == 2 ? 2 : 1) : 0);
        return 0;
    }
    if (l->st == 6) {
        l->type = c;
        l->n = 0;
        l->hexhi = 0xFF;
        l->st = 7;
        return 0;
    }
    if (c == '\n') {
        uint16_t crc;
        l->st = 0;
        if (l->hexhi != 0xFF || l->n < 3)
            return 0;
        crc = pepfap_servo_cal_crc16(0xFFFF, &l->type, 1);
        crc = pepfap_servo_cal_crc16(crc, l->buf, l->n - 2);
        return crc == (uint16_t)((l->buf[l->n - 2] << 8) | l->buf[l->n - 1]);
    }
    if (hexv(c) < 0 || l->n >= sizeof l->buf) {
        l->st = c == 0 ? 1 : 0;
        return 0;
    }
    if (l->hexhi == 0xFF)
        l->hexhi = (uint8_t)hexv(c);
    else {
        l->buf[l->n++] = (uint8_t)((l->hexhi << 4) | hexv(c));
        l->hexhi = 0xFF;
    }
    return 0;
}

static long now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (long)ts.tv_sec * 1000L + ts.tv_nsec / 1000000L;
}

/* Sends a command and waits for its reply (stream bytes in between are skipped). Returns the
 * payload length (status first, in *p), or -1 when the board did not answer. */
static int command(link_t *l, uint8_t type, const uint8_t *payload, size_t len, uint8_t *p)
{
    uint8_t f[2 * PEPFAP_SERVO_CMD_PAYLOAD_MAX + 16];
    size_t n = pepfap_servo_cmd_frame(type, payload, len, f, sizeof f);
    int a;
    if (!n)
        return -1;
    for (a = 0; a < ATTEMPTS; a++) {
        long end = now_ms() + REPLY_MS;
        if (tty_write_all(l->fd, f, n) != 0)
            return -1;
        while (now_ms() < end) {
            struct pollfd pf;
            uint8_t b[256];
            ssize_t got, i;
            pf.fd = l->fd;
            pf.events = POLLIN;
            if (poll(&pf, 1, (int)(end - now_ms())) <= 0)
                continue;
            got = read(l->fd, b, sizeof b);
            if (got <= 0) {
                if (got < 0 && errno == EINTR)
                    continue;
                return -1;
            }
            for (i = 0; i < got; i++)
                if (parse(l, b[i]) && l->type == (uint8_t)(type | 0x20)) {
                    memcpy(p, l->buf, l->n - 2);
                    return (int)(l->n - 2);
                }
        }
    }
    return -1;
}

static const char *channel_name(unsigned c)
{
    const pepfap_servo_map_t *m = &pepfap_servo_hobby_face;
    return c < m->count && m->channel[c].name ? m->channel[c].name : "servo";
}

typedef struct {
    link_t link;
    pepfap_servo_cal_t cal;
    uint16_t pos[PEPFAP_SERVO_CAL_CHANNELS];
    unsigned sel;
    char msg[160];
} ui_t;

static int read_record(ui_t *u)
{
    uint8_t p[PEPFAP_SERVO_CMD_PAYLOAD_MAX];
    int n = command(&u->link, 'R', NULL, 0, p);
    unsigned c;
    if (n < 1 || p[0] != 0 || pepfap_servo_cal_read(&u->cal, p + 1, (size_t)n - 1, NULL) != PEPFAP_OK)
        return -1;
    for (c = 0; c < u->cal.count; c++)
        u->pos[c] = (uint16_t)(u->cal.ch[c].neutral_us + u->cal.ch[c].trim_us);
    return 0;
}

static void draw(const ui_t *u, FILE *out)
{
    unsigned c;
    fputs("\033[H\033[J", out);
    fputs("pepfap servo --calibrate: up/down select, left/right +-10 us, , . +-1 us, [ min, n neutral,\r\n"
          "] max, + - trim, r reverse, w write+store, d defaults, q quit\r\n\r\n", out);
    fputs("  ch name         pos    min neutral    max  trim dir\r\n", out);
    for (c = 0; c < u->cal.count; c++) {
        const pepfap_servo_cal_channel_t *k = &u->cal.ch[c];
        fprintf(out, "%c %2u %-10s %5u  %5u  %5u  %5u  %+4d  %+d\r\n", c == u->sel ? '>' : ' ', c,
                channel_name(c), (unsigned)u->pos[c], (unsigned)k->min_us, (unsigned)k->neutral_us,
                (unsigned)k->max_us, (int)k->trim_us, (int)k->direction);
    }
    fprintf(out, "\r\n%s\r\n", u->msg);
    fflush(out);
}

static void try_pos(ui_t *u, int delta)
{
    uint8_t t[3], p[16];
    long v = (long)u->pos[u->sel] + delta;
    int n;
    if (v < 1 || v > (long)PEPFAP_SERVO_MAX_PULSE_US) {
        snprintf(u->msg, sizeof u->msg, "%ld us: not a pulse width", v);
        return;
    }
    t[0] = (uint8_t)u->sel;
    t[1] = (uint8_t)(v & 0xFF);
    t[2] = (uint8_t)(v >> 8);
    n = command(&u->link, 'T', t, 3, p);
    if (n < 1)
        snprintf(u->msg, sizeof u->msg, "no answer from the board");
    else if (p[0] != 0)
        snprintf(u->msg, sizeof u->msg, "refused: %ld us is outside %s's hard limits", v, channel_name(u->sel));
    else {
        u->pos[u->sel] = (uint16_t)v;
        snprintf(u->msg, sizeof u->msg, "%s at %ld us", channel_name(u->sel), v);
    }
}

static void status_msg(ui_t *u, const char *what, int n, const uint8_t *p)
{
    if (n < 1)
        snprintf(u->msg, sizeof u->msg, "%s: no answer from the board", what);
    else if (p[0] != 0)
        snprintf(u->msg, sizeof u->msg, "%s: refused by the board (%s)", what,
                 pepfap_strerror((pepfap_err_t)(int8_t)p[0]));
    else
        snprintf(u->msg, sizeof u->msg, "%s: done", what);
}

static void write_store(ui_t *u)
{
    uint8_t rec[PEPFAP_SERVO_CAL_BYTES_MAX], p[16];
    size_t len = pepfap_servo_cal_write(&u->cal, rec, sizeof rec);
    int n = command(&u->link, 'W', rec, len, p);
    if (n < 1 || p[0] != 0) {
        status_msg(u, "write", n, p);
        return;
    }
    n = command(&u->link, 'S', NULL, 0, p);
    status_msg(u, "stored", n, p);
}

/* Marks: keep min <= neutral + trim <= max where the board would refuse otherwise. */
static void mark(ui_t *u, int which)
{
    pepfap_servo_cal_channel_t *k = &u->cal.ch[u->sel];
    uint16_t v = u->pos[u->sel];
    long n = (long)k->neutral_us + k->trim_us;
    if (which == '[') {
        if (v > n) {
            snprintf(u->msg, sizeof u->msg, "min %u would lie above the neutral %ld", (unsigned)v, n);
            return;
        }
        k->min_us = v;
    } else if (which == ']') {
        if (v < n) {
            snprintf(u->msg, sizeof u->msg, "max %u would lie below the neutral %ld", (unsigned)v, n);
            return;
        }
        k->max_us = v;
    } else {
        if (v < k->min_us || v > k->max_us) {
            snprintf(u->msg, sizeof u->msg, "neutral %u lies outside [min, max]: mark those first", (unsigned)v);
            return;
        }
        k->neutral_us = v;
        k->trim_us = 0;
    }
    snprintf(u->msg, sizeof u->msg, "%s %s = %u us (press w to store)", channel_name(u->sel),
             which == '[' ? "min" : which == ']' ? "max" : "neutral", (unsigned)v);
}

static void usage(FILE *out)
{
    fputs("usage: pepfap servo --calibrate DEVICE [--baud B]\n"
          "Calibrates the servos of a board on DEVICE (the stream's UART): keys move the selected\n"
          "servo, mark min/neutral/max, reverse, trim; w writes the record and stores it on the\n"
          "board (EEPROM / flash); d restores the compiled-in defaults; q quits.\n",
          out);
}

/* The command line: 0 with *dev and *baud set, or the exit status to return at once (0 after
 * --help, 2 on a usage error). --help is looked for first so it wins over any bad argument. */
static int parse_args(int argc, char **argv, const char **dev, unsigned long *baud)
{
    int i;
    for (i = 1; i < argc; i++)
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            usage(stdout);
            return -1;
        }
    for (i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--calibrate") == 0) {
            if (i + 1 >= argc || *dev) {
                fprintf(stderr, "pepfap servo: --calibrate needs one DEVICE\n");
                return 2;
            }
            *dev = argv[++i];
        }
        else if (strcmp(argv[i], "--baud") == 0 && i + 1 < argc) {
            if (!(*baud = tty_parse_baud(argv[++i]))) {
                fprintf(stderr, "pepfap servo: bad baud rate %s\n", argv[i]);
                return 2;
            }
        } else {
            fprintf(stderr, "pepfap servo: --calibrate: unexpected argument %s\n", argv[i]);
            return 2;
        }
    }
    if (!*dev) {
        fprintf(stderr, "pepfap servo: --calibrate needs a DEVICE\n");
        return 2;
    }
    return 0;
}

/* Opens DEVICE raw at the baud rate and reads the board's record into u, so the screen starts
 * from what the board holds. 0, or 1 with the device closed again. */
static int open_board(ui_t *u, const char *dev, unsigned long baud)
{
    u->link.fd = open(dev, O_RDWR | O_NOCTTY);
    if (u->link.fd < 0) {
        fprintf(stderr, "pepfap servo: cannot open %s: %s\n", dev, strerror(errno));
        return 1;
    }
    if (isatty(u->link.fd) && tty_set_raw(u->link.fd, baud) != 0) {
        fprintf(stderr, "pepfap servo: %s: cannot set %lu baud raw: %s\n", dev, baud, strerror(errno));
        close(u->link.fd);
        return 1;
    }
    if (read_record(u) != 0) {
        fprintf(stderr, "pepfap servo: %s: the board did not send its calibration record\n", dev);
        close(u->link.fd);
        return 1;
    }
    return 0;
}

/* Keys arrive one at a time without echo. The saved settings come back at exit and on a fatal
 * signal too, so an interrupted session never leaves the user's terminal raw. */
static void keyboard_raw(void)
{
    struct termios t;
    if (!isatty(STDIN_FILENO) || tcgetattr(STDIN_FILENO, &saved_tio) != 0)
        return;
    tio_saved = 1;
    atexit(restore_tty);
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    signal(SIGHUP, on_signal);
    t = saved_tio;
    t.c_lflag &= (tcflag_t) ~(ICANON | ECHO);
    t.c_cc[VMIN] = 1;
    t.c_cc[VTIME] = 0;
    tcsetattr(STDIN_FILENO, TCSANOW, &t);
}

/* The next key, with the arrows turned into k/j/l/h: -1 to quit (end of input, 'q', ^D), 0 for
 * nothing to do (an interrupted read, an unknown escape sequence), which still redraws. */
static int read_key(void)
{
    unsigned char c;
    ssize_t got = read(STDIN_FILENO, &c, 1);
    if (got < 0 && errno == EINTR)
        return 0;
    if (got <= 0 || c == 'q' || c == 4)
        return -1;
    if (c == 27) { /* arrow keys: ESC [ A..D */
        unsigned char s[2];
        if (read(STDIN_FILENO, s, 2) != 2 || s[0] != '[')
            return 0;
        c = s[1] == 'A' ? 'k' : s[1] == 'B' ? 'j' : s[1] == 'C' ? 'l' : s[1] == 'D' ? 'h' : 0;
    }
    return c;
}

/* '+'/'-': the trim moves 1 us only while the trimmed neutral stays in [min, max] and the trim
 * within what the record format allows, since the board would refuse the record otherwise. */
static void trim(ui_t *u, int c)
{
    pepfap_servo_cal_channel_t *k = &u->cal.ch[u->sel];
    long n = (long)k->neutral_us + k->trim_us + (c == '+' ? 1 : -1);
    if (n < k->min_us || n > k->max_us || k->trim_us + (c == '+' ? 1 : -1) > PEPFAP_SERVO_TRIM_MAX ||
        k->trim_us + (c == '+' ? 1 : -1) < -PEPFAP_SERVO_TRIM_MAX)
        snprintf(u->msg, sizeof u->msg, "trim: the neutral would leave [min, max]");
    else {
        k->trim_us = (int16_t)(k->trim_us + (c == '+' ? 1 : -1));
        snprintf(u->msg, sizeof u->msg, "%s trim %+d us", channel_name(u->sel), (int)k->trim_us);
    }
}

/* 'd': the board restores its compiled-in defaults; the record is read back so the screen shows
 * what the board now holds rather than what the tool assumes. */
static void defaults(ui_t *u)
{
    uint8_t p[16];
    int n = command(&u->link, 'D', NULL, 0, p);
    status_msg(u, "defaults", n, p);
    if (n >= 1 && p[0] == 0 && read_record(u) != 0)
        snprintf(u->msg, sizeof u->msg, "defaults: the board did not send its record");
}

/* One key of the table in the header comment. */
static void handle_key(ui_t *u, int c)
{
    switch (c) {
    case 'k':
        u->sel = u->sel ? u->sel - 1 : u->cal.count - 1u;
        u->msg[0] = 0;
        break;
    case 'j':
        u->sel = (u->sel + 1u) % u->cal.count;
        u->msg[0] = 0;
        break;
    case 'h': try_pos(u, -10); break;
    case 'l': try_pos(u, 10); break;
    case ',': try_pos(u, -1); break;
    case '.': try_pos(u, 1); break;
    case '[':
    case ']':
    case 'n': mark(u, c); break;
    case '+':
    case '-': trim(u, c); break;
    case 'r':
        u->cal.ch[u->sel].direction = (int8_t)-u->cal.ch[u->sel].direction;
        snprintf(u->msg, sizeof u->msg, "%s direction %+d", channel_name(u->sel), (int)u->cal.ch[u->sel].direction);
        break;
    case 'w': write_store(u); break;
    case 'd': defaults(u); break;
    default: break;
    }
}

int servo_calibrate(int argc, char **argv)
{
    const char *dev = NULL;
    unsigned long baud = 115200;
    ui_t u;
    int c, rc;
    uint8_t p[16];
    rc = parse_args(argc, argv, &dev, &baud);
    if (rc != 0)
        return rc < 0 ? 0 : rc;
    memset(&u, 0, sizeof u);
    if (open_board(&u, dev, baud) != 0)
        return 1;
    keyboard_raw();
    snprintf(u.msg, sizeof u.msg, "record read from %s: %u channels", dev, (unsigned)u.cal.count);
    for (;;) {
        draw(&u, stdout);
        c = read_key();
        if (c < 0)
            break;
        handle_key(&u, c);
    }
    /* 'X' ends calibration on the board, so the stream drives the servos again. */
    if (command(&u.link, 'X', NULL, 0, p) < 1) {
        fprintf(stderr, "pepfap servo: %s: the board did not confirm the end of calibration\n", dev);
        rc = 1;
    }
    restore_tty();
    fputs("\r\n", stdout);
    close(u.link.fd);
    return rc;
}
