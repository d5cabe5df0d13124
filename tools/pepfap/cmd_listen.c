/* SPDX-License-Identifier: Zlib */
/* pepfap listen: receive a live FBA FAP stream from a serial device or stdin, decode it frame by
 * frame with the streaming decoder, show a one-line status, write an ASCII .fap at the end.
 * Bad frames (integrity check, syntax, lost sync) are dropped by the decoder and counted here;
 * a restarted sender is picked up at its next start code. */
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "cmds.h"
#include "fapfile.h"
#include "outfile.h"
#include "pepfap.h"
#include "tty.h"
#include "view.h"

#define LISTEN_BUF 2048 /* decoder input buffer: several frames with all range tables */

static volatile sig_atomic_t listen_stop;

static void on_signal(int sig)
{
    (void)sig;
    listen_stop = 1;
}

typedef struct {
    const char *device, *out_path;
    unsigned long baud, max_frames, max_ends;
    double timeout; /* idle seconds; 0: none */
    int print, quiet, integrity;
} listen_opts_t;

typedef struct {
    pepfap_fap_frame_t *frames;
    size_t count, cap;
    unsigned long errors_by_kind[32]; /* index -err */
    unsigned long rejected;           /* frames with a value outside its limits (never expected) */
    unsigned long disconnects;        /* the device went away (hang-up, EIO) */
    unsigned fps;                     /* from the stream, for the .fap header */
    double t_first_byte, t_last_byte;
    int have_bytes;
} listen_state_t;

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec / 1e9;
}

static void usage(FILE *out)
{
    fputs("usage: pepfap listen DEVICE|- [--baud B] [-o OUT.fap] [--print] [--frames N]\n"
          "                     [--ends N] [--timeout S] [--no-integrity] [--quiet]\n"
          "       pepfap listen DEVICE|- --view [--port P] ...   (also live in the browser: pepfap view --help)\n"
          "Receives an MPEG-4 FBA FAP stream from a serial device (raw 8N1, default 115200 baud)\n"
          "or stdin ('-'), decodes it live and writes the frames as an ASCII .fap file (-o).\n"
          "  --print         print each frame's FAPs on stdout\n"
          "  --frames N      stop after N frames\n"
          "  --ends N        stop after N end codes (the end of N sender runs)\n"
          "  --timeout S     stop when no byte arrived for S seconds\n"
          "  --no-integrity  the stream has no CRC-16 per frame (files, foreign senders)\n"
          "  --quiet         no status line and no summary\n"
          "It stops at end of input, after --frames, --ends or --timeout, or on Ctrl-C, then writes\n"
          "the file and prints a summary on stderr (a live status line while stderr is a terminal).\n"
          "A serial device that goes away (unplugged adapter) is opened again until it is back; a\n"
          "regular file, pipe or FIFO given as DEVICE ends at its end, like stdin.\n"
          "Exit status: 0 (also after Ctrl-C or --timeout), 1 on a read or write failure, 2 on\n"
          "a usage error.\n",
          out);
}

static int usage_error(const char *msg, const char *arg)
{
    fprintf(stderr, "pepfap listen: %s%s%s\n", msg, arg ? ": " : "", arg ? arg : "");
    return 2;
}

static int parse_args(int argc, char **argv, listen_opts_t *o)
{
    int i;
    memset(o, 0, sizeof *o);
    o->baud = 115200;
    o->integrity = 1;
    for (i = 1; i < argc; i++) {
        const char *a = argv[i], *next = i + 1 < argc ? argv[i + 1] : NULL;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage(stdout);
            return 0;
        } else if (strcmp(a, "--baud") == 0) {
            if (!(o->baud = tty_parse_baud(next)))
                return usage_error("--baud needs a supported rate", next);
            i++;
        } else if (strcmp(a, "-o") == 0) {
            if (!next)
                return usage_error("-o needs a file", NULL);
            o->out_path = argv[++i];
        } else if (strcmp(a, "--frames") == 0 || strcmp(a, "--ends") == 0) {
            /* strict: digits only (strtoul took "-1" as ULONG_MAX), 1 or more */
            if (parse_count("pepfap listen", a, next, 1, 4000000000ul,
                            a[2] == 'f' ? &o->max_frames : &o->max_ends) != 0)
                return 2;
            i++;
        } else if (strcmp(a, "--timeout") == 0) {
            if (parse_seconds("pepfap listen", a, next, 0.001, 1e6, &o->timeout) != 0)
                return 2;
            i++;
        } else if (strcmp(a, "--print") == 0)
            o->print = 1;
        else if (strcmp(a, "--quiet") == 0)
            o->quiet = 1;
        else if (strcmp(a, "--no-integrity") == 0)
            o->integrity = 0;
        else if (a[0] == '-' && a[1] != '\0')
            return usage_error("unknown option", a);
        else if (o->device)
            return usage_error("more than one device", a);
        else
            o->device = a;
    }
    if (!o->device)
        return usage_error("missing DEVICE (or - for stdin)", NULL);
    if (o->print && o->out_path && strcmp(o->out_path, "-") == 0)
        return usage_error("--print and -o - both write to stdout", NULL);
    /* `listen capture.fba -o capture.fba` would replace the capture: refused before anything
     * is opened */
    if (o->out_path && outfile_is_input(o->out_path, &o->device, 1)) {
        fprintf(stderr, "pepfap listen: the output '%s' is the input (refused; nothing was changed)\n",
                o->out_path);
        return 2;
    }
    return -1; /* go on */
}

static void print_frame(const pepfap_fap_frame_t *f, const pepfap_fba_dec_info_t *info)
{
    unsigned n;
    printf("frame %lu t=%lu %s", (unsigned long)info->number, (unsigned long)info->time_ms,
           info->is_intra ? "intra" : "inter");
    for (n = 3; n <= PEPFAP_NUM_FAPS; n++)
        if (pepfap_fap_is_set(f, n))
            printf(" %u=%ld", n, (long)f->value[n - 1]);
    putchar('\n');
}

/* A decoded frame whose masked values all lie within their limits (the decoder promises it;
 * this is the last line of defence before anything is passed on). */
static int frame_in_limits(const pepfap_fap_frame_t *f)
{
    unsigned n;
    for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
        int32_t lo, hi;
        if (pepfap_fap_is_set(f, n) && pepfap_fap_limits(n, &lo, &hi) == PEPFAP_OK &&
            (f->value[n - 1] < lo || f->value[n - 1] > hi))
            return 0;
    }
    return 1;
}

/* --frames or --ends reached. */
static int enough(const pepfap_fba_dec_t *dec, const listen_state_t *st, const listen_opts_t *o)
{
    return (o->max_frames && st->count >= o->max_frames) ||
           (o->max_ends && pepfap_fba_dec_stats(dec)->end_codes >= o->max_ends);
}

static int keep_frame(listen_state_t *st, const pepfap_fap_frame_t *f)
{
    if (st->count == st->cap) {
        size_t cap = st->cap ? 2 * st->cap : 1024;
        pepfap_fap_frame_t *p = realloc(st->frames, cap * sizeof *p);
        if (!p)
            return -1;
        st->frames = p;
        st->cap = cap;
    }
    st->frames[st->count++] = *f;
    return 0;
}

/* Polls every frame the bytes fed so far allow. Returns -1 on out of memory. */
static int drain(pepfap_fba_dec_t *dec, listen_state_t *st, const listen_opts_t *o)
{
    pepfap_fap_frame_t f;
    pepfap_fba_dec_info_t info;
    pepfap_err_t r;
    while ((r = pepfap_fba_dec_poll(dec, &f, &info)) != PEPFAP_NEED_INPUT) {
        if (r == PEPFAP_FRAME) {
            if (!frame_in_limits(&f)) {
                st->rejected++;
                continue;
            }
            if (info.fps_milli)
                st->fps = (unsigned)((info.fps_milli + 500u) / 1000u);
            if (keep_frame(st, &f) != 0)
                return -1;
            if (o->print)
                print_frame(&f, &info);
            if (enough(dec, st, o))
                return 0;
        } else if (r < 0) {
            unsigned k = (unsigned)(-(int)r);
            st->errors_by_kind[k < 32 ? k : 31]++;
        } else if (r == PEPFAP_END && (dec->core.finished || enough(dec, st, o)))
            break;
    }
    if (o->print)
        fflush(stdout);
    return 0;
}

static void status_line(FILE *out, const pepfap_fba_dec_t *dec, const listen_state_t *st, double t,
                        int final)
{
    const pepfap_fba_dec_stats_t *s = pepfap_fba_dec_stats(dec);
    double secs = st->have_bytes ? (final ? st->t_last_byte : t) - st->t_first_byte : 0.0;
    double fps = secs > 0 ? (double)st->count / secs : 0.0;
    double kbps = secs > 0 ? (double)s->bytes_in * 8.0 / secs / 1000.0 : 0.0;
    fprintf(out,
            "%sframes %zu intra %lu fps %.1f kbit/s %.1f errors %lu resyncs %lu skipped %lu "
            "end_codes %lu rejected %lu disconnects %lu bytes %lu seconds %.2f",
            final ? "pepfap listen: " : "\rlisten: ", st->count, (unsigned long)s->intra_frames, fps,
            kbps, (unsigned long)s->errors, (unsigned long)s->resyncs, (unsigned long)s->bytes_skipped,
            (unsigned long)s->end_codes, st->rejected, st->disconnects, (unsigned long)s->bytes_in, secs);
    if (final) {
        unsigned k;
        int first = 1;
        for (k = 1; k < 32; k++)
            if (st->errors_by_kind[k]) {
                fprintf(out, "%s%s %lu", first ? "\npepfap listen: dropped frames: " : ", ",
                        pepfap_strerror((pepfap_err_t)(-(int)k)), st->errors_by_kind[k]);
                first = 0;
            }
        fputc('\n', out);
    } else
        fputs("\033[K", out);
    fflush(out);
}

/* OUT was opened (as its temporary file, outfile.h) before listening, so a bad path fails at
 * once, not after a long capture; it replaces OUT only now, when all is written. */
static int write_fap(outfile_t *of, const listen_state_t *st)
{
    size_t i;
    int bad = 0;
    errno = 0;
    bad |= fapfile_write_header(of->fp, "pepfap_listen", st->fps ? st->fps : 25u, st->count);
    for (i = 0; i < st->count && !bad; i++)
        bad |= fapfile_write_frame(of->fp, i, &st->frames[i]);
    if (bad) {
        outfile_fail(of, errno);
        return 1;
    }
    return outfile_commit(of) == 0 ? 0 : 1;
}

int cmd_listen(int argc, char **argv)
{
    listen_opts_t o;
    listen_state_t st;
    pepfap_fba_dec_t dec;
    pepfap_fba_dec_config_t dc;
    static uint8_t inbuf[LISTEN_BUF];
    uint8_t chunk[512];
    char err[256];
    int fd, rc = 0, live, eof = 0, reopen;
    outfile_t of;
    int have_out = 0;
    double last_status = 0, t;
    struct sigaction sa;

    for (rc = 1; rc < argc; rc++) /* --view: the same stream, shown live (cmd_view.c) */
        if (strcmp(argv[rc], "--view") == 0)
            return view_main(argc, argv, 1);
    if ((rc = parse_args(argc, argv, &o)) >= 0)
        return rc;
    rc = 0;
    memset(&st, 0, sizeof st);
    memset(&dc, 0, sizeof dc);
    dc.buf = inbuf;
    dc.buf_size = sizeof inbuf;
    dc.flags = o.integrity ? PEPFAP_FBADEC_INTEGRITY : 0u;
    dc.model_words = PEPFAP_FBADEC_MODEL_WORDS_MAX;
    dc.model_mem = calloc(dc.model_words, sizeof *dc.model_mem);
    if (!dc.model_mem || pepfap_fba_dec_init(&dec, &dc) != PEPFAP_OK) {
        fprintf(stderr, "pepfap listen: cannot start the decoder\n");
        free(dc.model_mem);
        return 1;
    }
    if (strcmp(o.device, "-") == 0 && fcntl(STDIN_FILENO, F_GETFD) == -1) {
        fprintf(stderr, "pepfap listen: <stdin>: cannot read: stdin is closed\n");
        free(dc.model_mem);
        return 1;
    }
    if (strcmp(o.device, "-") == 0)
        fd = STDIN_FILENO;
    else if ((fd = tty_open(o.device, o.baud, 1, err, sizeof err)) < 0) {
        fprintf(stderr, "pepfap listen: %s\n", err);
        free(dc.model_mem);
        return 1;
    }
    /* The device first (a missing one leaves an existing OUT alone), then OUT. */
    if (o.out_path) {
        if (outfile_open(&of, "pepfap listen", o.out_path, &o.device, 1) != 0) {
            if (fd != STDIN_FILENO)
                close(fd);
            free(dc.model_mem);
            return 1;
        }
        have_out = 1;
    }
    /* Only a terminal can come back after a hang-up; a file would be read again from the start. */
    reopen = fd != STDIN_FILENO && isatty(fd);
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    listen_stop = 0;
    live = !o.quiet && isatty(STDERR_FILENO);
    st.t_last_byte = now_s();

    while (!listen_stop && !eof && !enough(&dec, &st, &o)) {
        struct pollfd p;
        int pr;
        if (fd < 0) {
            /* The device went away (a USB adapter unplugged, the far end of a pty closed): try
             * to open it again every 250 ms; --timeout still counts from the last byte. */
            struct timespec quarter_second = {0, 250000000L};
            t = now_s();
            if (o.timeout > 0 && t - st.t_last_byte >= o.timeout)
                break;
            nanosleep(&quarter_second, NULL);
            fd = tty_open(o.device, o.baud, 1, err, sizeof err);
            continue;
        }
        p.fd = fd;
        p.events = POLLIN;
        p.revents = 0;
        pr = poll(&p, 1, 100);
        t = now_s();
        if (pr < 0 && errno != EINTR) {
            fprintf(stderr, "pepfap listen: poll: %s\n", strerror(errno));
            rc = 1;
            break;
        }
        if (pr > 0) {
            ssize_t n = read(fd, chunk, sizeof chunk);
            if (n > 0) {
                size_t off = 0;
                if (!st.have_bytes) {
                    st.have_bytes = 1;
                    st.t_first_byte = t;
                }
                st.t_last_byte = t;
                while (off < (size_t)n) {
                    size_t used = 0;
                    if (pepfap_fba_dec_feed(&dec, chunk + off, (size_t)n - off, &used) != PEPFAP_OK)
                        break;
                    off += used;
                    if (drain(&dec, &st, &o) != 0) {
                        fprintf(stderr, "pepfap listen: out of memory\n");
                        listen_stop = 1;
                        rc = 1;
                        break;
                    }
                    if (enough(&dec, &st, &o))
                        break;
                }
            } else if (n == 0 || (errno != EINTR && errno != EAGAIN) ||
                       (p.revents & (POLLHUP | POLLERR))) {
                /* A pty whose master closed can report POLLHUP while read() still says EAGAIN
                 * (the kernel's hang-up work is asynchronous): that is a disconnect too. */
                if (!reopen) {
                    eof = 1; /* end of a file or pipe */
                    if (n < 0 && errno != EINTR && errno != EAGAIN) {
                        fprintf(stderr, "pepfap listen: cannot read %s: %s\n", o.device, strerror(errno));
                        rc = 1;
                    }
                } else {
                    close(fd); /* EIO / hang-up: wait for the device to come back */
                    fd = -1;
                    st.disconnects++;
                }
            }
        }
        if (o.timeout > 0 && t - st.t_last_byte >= o.timeout)
            break;
        if (live && t - last_status >= 0.25) {
            status_line(stderr, &dec, &st, t, 0);
            last_status = t;
        }
    }
    if (!enough(&dec, &st, &o)) { /* else what follows the last frame or end code wanted is left */
        pepfap_fba_dec_finish(&dec);
        if (drain(&dec, &st, &o) != 0)
            rc = 1;
    }
    if (o.max_frames && st.count > o.max_frames)
        st.count = o.max_frames;
    if (live)
        fputs("\r\033[K", stderr);
    if (!o.quiet)
        status_line(stderr, &dec, &st, now_s(), 1);
    if (rc == 0 && st.count == 0) { /* as every subcommand: no frame from the input is a failure */
        fprintf(stderr, "pepfap listen: %s: no frame received%s\n", o.device,
                have_out ? " (nothing written)" : "");
        rc = 1;
    }
    if (o.print && (fflush(stdout) != 0 || ferror(stdout))) {
        if (errno != EPIPE)
            fprintf(stderr, "pepfap listen: <stdout>: write error: %s\n", strerror(errno ? errno : EIO));
        rc = 1;
    }
    if (have_out) {
        if (rc != 0)
            outfile_abort(&of);
        else if (write_fap(&of, &st) != 0)
            rc = 1;
    }
    if (fd >= 0 && fd != STDIN_FILENO)
        close(fd);
    free(dc.model_mem);
    free(st.frames);
    return rc;
}
