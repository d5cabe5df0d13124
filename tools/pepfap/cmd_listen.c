/* SPDX-License-Identifier: Zlib */
/* pepfap listen: receive a live FBA FAP stream from a serial device or stdin, decode it frame by
 * frame with the streaming decoder, show a one-line status, write an ASCII .fap at the end.
 * Bad frames (integrity check, syntax, lost sync) are dropped by the decoder and counted here;
 * a restarted sender is picked up at its next start code. */
#include <errno.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "cmds.h"
#include "fbaio.h"
#include "link.h"
#include "outfile.h"
#include "pepfap.h"
#include "tty.h"
#include "view.h"

#define CMD "pepfap listen"

static volatile sig_atomic_t listen_stop;

static void on_signal(int sig)
{
    (void)sig;
    listen_stop = 1;
}

typedef struct {
    const link_opts_t *o;
    fbaio_t io;
    int fd, reopen, live, eof;
    pepfap_fap_frame_t *frames;
    size_t count, cap;
    unsigned long errors_by_kind[LINK_KINDS]; /* index -err */
    unsigned long rejected;           /* frames with a value outside its limits (never expected) */
    unsigned long disconnects;        /* the device went away (hang-up, EIO) */
    unsigned fps;                     /* from the stream, for the .fap header */
    double t_first_byte, t_last_byte;
    int have_bytes;
} listen_state_t;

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

/* The options; -1 to go on, else the exit status. */
static int parse_args(int argc, char **argv, link_opts_t *o)
{
    int i, r;
    link_opts_default(o);
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage(stdout);
            return 0;
        } else if ((r = link_option(o, CMD, argc, argv, &i)) != 0) {
            if (r == 2)
                return 2;
        } else if (a[0] == '-' && a[1] != '\0') {
            fprintf(stderr, CMD ": unknown option: %s\n", a);
            return 2;
        } else if (o->device) {
            fprintf(stderr, CMD ": more than one device: %s\n", a);
            return 2;
        } else
            o->device = a;
    }
    if (!o->device) {
        fprintf(stderr, CMD ": missing DEVICE (or - for stdin)\n");
        return 2;
    }
    return link_check(o, CMD);
}

/* --frames or --ends reached. */
static int enough(const listen_state_t *st)
{
    return (st->o->max_frames && st->count >= st->o->max_frames) ||
           (st->o->max_ends && fbaio_stats(&st->io)->end_codes >= st->o->max_ends);
}

/* Takes every frame the bytes pushed so far allow. Returns -1 on out of memory. */
static int drain(listen_state_t *st)
{
    pepfap_fap_frame_t f;
    pepfap_fba_dec_info_t info;
    pepfap_err_t r;
    while ((r = fbaio_next(&st->io, &f, &info)) != PEPFAP_NEED_INPUT) {
        if (r == PEPFAP_FRAME) {
            if (!link_frame_ok(&f)) {
                st->rejected++;
                continue;
            }
            if (info.fps_milli)
                st->fps = (unsigned)((info.fps_milli + 500u) / 1000u);
            if (fbaio_push_frame(&st->frames, &st->count, &st->cap, &f) != 0)
                return -1;
            if (st->o->print)
                link_print_frame(&f, &info);
            if (enough(st))
                return 0;
        } else if (r < 0) {
            link_count_drop(st->errors_by_kind, r);
        } else if (r == PEPFAP_END && enough(st))
            break;
    }
    if (st->o->print)
        fflush(stdout);
    return 0;
}

static void status_line(FILE *out, const listen_state_t *st, double t,
                        int final)
{
    const pepfap_fba_dec_stats_t *s = fbaio_stats(&st->io);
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
        for (k = 1; k < LINK_KINDS; k++)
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

/* The device went away (a USB adapter unplugged, the far end of a pty closed): tries to open it
 * again every 250 ms; --timeout still counts from the last byte. 1: time is up. */
static int reconnect(listen_state_t *st)
{
    struct timespec quarter_second = {0, 250000000L};
    char err[256];
    if (st->o->timeout > 0 && link_now() - st->t_last_byte >= st->o->timeout)
        return 1;
    nanosleep(&quarter_second, NULL);
    st->fd = tty_open(st->o->device, st->o->baud, 1, err, sizeof err);
    return 0;
}

/* What a read() brought (n bytes at time t, or n <= 0: the end, an error, a hang-up). 0 to go
 * on; 1 to stop with a failure. */
static int take_bytes(listen_state_t *st, const uint8_t *chunk, ssize_t n, double t, short revents)
{
    if (n > 0) {
        if (!st->have_bytes) {
            st->have_bytes = 1;
            st->t_first_byte = t;
        }
        st->t_last_byte = t;
        fbaio_push(&st->io, chunk, (size_t)n);
        if (drain(st) != 0) {
            fprintf(stderr, CMD ": out of memory\n");
            listen_stop = 1;
            return 1;
        }
    } else if (n == 0 || (errno != EINTR && errno != EAGAIN) || (revents & (POLLHUP | POLLERR))) {
        /* A pty whose master closed can report POLLHUP while read() still says EAGAIN (the
         * kernel's hang-up work is asynchronous): that is a disconnect too. */
        if (!st->reopen) {
            st->eof = 1; /* end of a file or pipe */
            if (n < 0 && errno != EINTR && errno != EAGAIN) {
                fprintf(stderr, CMD ": cannot read %s: %s\n", st->o->device, strerror(errno));
                return 1;
            }
        } else {
            close(st->fd); /* EIO / hang-up: wait for the device to come back */
            st->fd = -1;
            st->disconnects++;
        }
    }
    return 0;
}

/* Reads and decodes until the end, --frames, --ends, --timeout or Ctrl-C. 0, or 1. */
static int listen_loop(listen_state_t *st)
{
    uint8_t chunk[512];
    double last_status = 0, t;
    while (!listen_stop && !st->eof && !enough(st)) {
        struct pollfd p;
        int pr;
        if (st->fd < 0) {
            if (reconnect(st))
                break;
            continue;
        }
        p.fd = st->fd;
        p.events = POLLIN;
        p.revents = 0;
        pr = poll(&p, 1, 100);
        t = link_now();
        if (pr < 0 && errno != EINTR) {
            fprintf(stderr, CMD ": poll: %s\n", strerror(errno));
            return 1;
        }
        if (pr > 0 && take_bytes(st, chunk, read(st->fd, chunk, sizeof chunk), t, p.revents) != 0)
            return 1;
        if (st->o->timeout > 0 && t - st->t_last_byte >= st->o->timeout)
            break;
        if (st->live && t - last_status >= 0.25) {
            status_line(stderr, st, t, 0);
            last_status = t;
        }
    }
    return 0;
}

/* After the loop: the rest of the input, the summary, stdout. rc so far in, rc out. */
static int listen_end(listen_state_t *st, int rc, int have_out)
{
    const link_opts_t *o = st->o;
    if (!enough(st)) { /* else what follows the last frame or end code wanted is left */
        fbaio_finish(&st->io);
        if (drain(st) != 0)
            rc = 1;
    }
    if (o->max_frames && st->count > o->max_frames)
        st->count = o->max_frames;
    if (st->live)
        fputs("\r\033[K", stderr);
    if (!o->quiet)
        status_line(stderr, st, link_now(), 1);
    if (rc == 0 && st->count == 0) { /* as every subcommand: no frame from the input is a failure */
        fprintf(stderr, CMD ": %s: no frame received%s\n", o->device, have_out ? " (nothing written)" : "");
        rc = 1;
    }
    if (o->print && (fflush(stdout) != 0 || ferror(stdout))) {
        if (errno != EPIPE)
            fprintf(stderr, CMD ": <stdout>: write error: %s\n", strerror(errno ? errno : EIO));
        rc = 1;
    }
    return rc;
}

static int listen_run(const link_opts_t *o)
{
    static listen_state_t st;
    outfile_t of;
    int rc, have_out = 0;
    struct sigaction sa;

    memset(&st, 0, sizeof st);
    st.o = o;
    if (link_start(&st.io, o, CMD) != 0)
        return 1;
    if ((st.fd = link_open(o, CMD)) < 0) {
        fbaio_free(&st.io);
        return 1;
    }
    /* The device first (a missing one leaves an existing OUT alone), then OUT. */
    if (o->out_path) {
        if (outfile_open(&of, CMD, o->out_path, &o->device, 1) != 0) {
            if (st.fd != STDIN_FILENO)
                close(st.fd);
            fbaio_free(&st.io);
            return 1;
        }
        have_out = 1;
    }
    /* Only a terminal can come back after a hang-up; a file would be read again from the start. */
    st.reopen = st.fd != STDIN_FILENO && isatty(st.fd);
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    listen_stop = 0;
    st.live = !o->quiet && isatty(STDERR_FILENO);
    st.t_last_byte = link_now();
    rc = listen_end(&st, listen_loop(&st), have_out);
    if (have_out) {
        if (rc != 0)
            outfile_abort(&of);
        else if (link_write_fap(&of, "pepfap_listen", st.fps ? st.fps : 25u, st.frames, st.count) != 0)
            rc = 1;
    }
    if (st.fd >= 0 && st.fd != STDIN_FILENO)
        close(st.fd);
    fbaio_free(&st.io);
    free(st.frames);
    return rc;
}

int cmd_listen(int argc, char **argv)
{
    link_opts_t o;
    int i, rc;
    for (i = 1; i < argc; i++) /* --view: the same stream, shown live (cmd_view.c) */
        if (strcmp(argv[i], "--view") == 0)
            return view_main(argc, argv, 1);
    if ((rc = parse_args(argc, argv, &o)) >= 0)
        return rc;
    return listen_run(&o);
}
