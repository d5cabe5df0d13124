/* SPDX-License-Identifier: Zlib */
/* ptylink: two pseudo-terminals joined by a one-way relay, A -> B, at a real baud rate, with
 * optional fault injection. The sender opens A (a tty: termios works on it), the listener opens
 * B. The relay paces the bytes at baud / 10 bytes per second (8N1: 10 bits per byte) and can
 * drop, flip, duplicate or cut bytes at set rates with a seeded PRNG, so runs repeat.
 *
 *   ptylink A_PATH B_PATH [--baud B] [--flip P] [--drop P] [--dup P] [--cut P:LEN] [--seed N]
 *                         [--clean BYTES]
 *
 * --flip P: each bit flips with probability P; --drop/--dup P: each byte is lost / sent twice
 * with probability P; --cut P:LEN: with probability P per byte the line goes dead for LEN
 * bytes; --clean BYTES: no faults in the first BYTES bytes. A_PATH and B_PATH become symlinks to
 * the pty slaves. It prints "ready" on stdout when both exist, runs until SIGTERM/SIGINT (stop
 * at once) or SIGUSR1 (drain, then stop), then prints its counts on stderr. Draining: what the
 * sender already wrote is still relayed (paced), and the link stays up until the listener has
 * read it all (a pty hang-up discards unread input), for at most STOP_DRAIN_S seconds; so a test
 * can cut the link right after the sender exits without a guessed sleep. */
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "tty.h"

#define STOP_DRAIN_S 10.0 /* bound on the drain at stop (a listener that reads nothing) */
#define DRAIN_QUIET 4      /* empty queues seen this many times in a row (50 ms apart) */

static volatile sig_atomic_t stop_now, drain_first;
static void on_signal(int sig)
{
    if (sig == SIGUSR1)
        drain_first = 1;
    stop_now = 1;
}

static uint64_t rng_state = 0x9E3779B97F4A7C15ull;
static double rnd(void) /* xorshift64*: uniform in [0, 1) */
{
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return (double)((rng_state * 0x2545F4914F6CDD1Dull) >> 11) / 9007199254740992.0;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec / 1e9;
}

/* Bytes waiting in fd's input queue (0 if the ioctl fails). */
static int queued(int fd)
{
    int n = 0;
    return ioctl(fd, FIONREAD, &n) == 0 ? n : 0;
}

static int make_pty(const char *link_path, unsigned long baud, int *master, int *slave)
{
    char name[256];
    if (openpty(master, slave, name, NULL, NULL) != 0) {
        perror("ptylink: openpty");
        return -1;
    }
    if (tty_set_raw(*slave, baud) != 0) {
        perror("ptylink: termios");
        return -1;
    }
    unlink(link_path);
    if (symlink(name, link_path) != 0) {
        fprintf(stderr, "ptylink: symlink %s -> %s: %s\n", link_path, name, strerror(errno));
        return -1;
    }
    return 0;
}

int main(int argc, char **argv)
{
    const char *a_path, *b_path;
    unsigned long baud = 115200, clean = 0, cut_len = 0, cut_left = 0;
    double p_flip = 0, p_drop = 0, p_dup = 0, p_cut = 0, t_next;
    unsigned long long in = 0, out = 0, flips = 0, drops = 0, dups = 0, cuts = 0, cut_bytes = 0;
    int am, as, bm, bs, i, quiet = 0;
    double stop_by = 0;
    struct sigaction sa;

    if (argc < 3) {
        fprintf(stderr, "usage: ptylink A_PATH B_PATH [--baud B] [--flip P] [--drop P] [--dup P] "
                        "[--cut P:LEN] [--seed N] [--clean BYTES]\n");
        return 2;
    }
    a_path = argv[1];
    b_path = argv[2];
    for (i = 3; i < argc; i++) {
        const char *v = i + 1 < argc ? argv[i + 1] : "";
        if (strcmp(argv[i], "--baud") == 0 && (baud = tty_parse_baud(v)))
            i++;
        else if (strcmp(argv[i], "--flip") == 0)
            p_flip = atof(argv[++i]);
        else if (strcmp(argv[i], "--drop") == 0)
            p_drop = atof(argv[++i]);
        else if (strcmp(argv[i], "--dup") == 0)
            p_dup = atof(argv[++i]);
        else if (strcmp(argv[i], "--cut") == 0 && sscanf(v, "%lf:%lu", &p_cut, &cut_len) == 2)
            i++;
        else if (strcmp(argv[i], "--seed") == 0)
            rng_state ^= strtoull(argv[++i], NULL, 10) * 0x9E3779B97F4A7C15ull + 1u;
        else if (strcmp(argv[i], "--clean") == 0)
            clean = strtoul(argv[++i], NULL, 10);
        else {
            fprintf(stderr, "ptylink: bad option %s\n", argv[i]);
            return 2;
        }
    }
    if (make_pty(a_path, baud, &am, &as) != 0 || make_pty(b_path, baud, &bm, &bs) != 0)
        return 1;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGUSR1, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);
    printf("ready\n");
    fflush(stdout);

    t_next = now_s();
    for (;;) {
        struct pollfd p[2];
        unsigned char buf[256], obuf[512];
        ssize_t n;
        size_t k, m = 0;
        if (stop_now) {
            /* Drained: nothing left from the sender, nothing unread by the listener, several
             * times in a row (bytes written to a pty master reach the slave's queue a moment
             * later, from a kernel worker). */
            double t = now_s();
            if (stop_by == 0)
                stop_by = t + STOP_DRAIN_S;
            quiet = queued(am) == 0 && queued(bs) == 0 ? quiet + 1 : 0;
            if (!drain_first || quiet >= DRAIN_QUIET || t > stop_by)
                break;
        }
        p[0].fd = am;
        p[0].events = POLLIN;
        p[1].fd = bm; /* whatever the listener side might echo: discard */
        p[1].events = POLLIN;
        if (poll(p, 2, stop_now ? 50 : 100) <= 0)
            continue;
        if (p[1].revents & POLLIN) {
            n = read(bm, buf, sizeof buf);
            (void)n;
        }
        if (!(p[0].revents & POLLIN))
            continue;
        /* Read at most what the line carries in ~20 ms, so the pacing stays smooth. */
        n = read(am, buf, baud / 500 < sizeof buf ? (size_t)(baud / 500 + 1) : sizeof buf);
        if (n <= 0)
            continue;
        for (k = 0; k < (size_t)n; k++) {
            unsigned char c = buf[k];
            int faults = in >= clean;
            in++;
            if (cut_left) {
                cut_left--;
                cut_bytes++;
                continue;
            }
            if (faults && p_cut > 0 && rnd() < p_cut) {
                cuts++;
                cut_bytes++;
                cut_left = cut_len ? cut_len - 1 : 0;
                continue;
            }
            if (faults && p_drop > 0 && rnd() < p_drop) {
                drops++;
                continue;
            }
            if (faults && p_flip > 0) {
                int b;
                for (b = 0; b < 8; b++)
                    if (rnd() < p_flip) {
                        c ^= (unsigned char)(1u << b);
                        flips++;
                    }
            }
            obuf[m++] = c;
            if (faults && p_dup > 0 && rnd() < p_dup) {
                obuf[m++] = c;
                dups++;
            }
        }
        /* Pace: m bytes take m * 10 / baud seconds on the line. */
        t_next += (double)n * 10.0 / (double)baud;
        {
            double t = now_s();
            if (t_next > t) {
                struct timespec d;
                d.tv_sec = (time_t)(t_next - t);
                d.tv_nsec = (long)((t_next - t - (double)d.tv_sec) * 1e9);
                nanosleep(&d, NULL);
            } else if (t - t_next > 0.05)
                t_next = t; /* the line was idle: no credit */
        }
        if (m && tty_write_all(bm, obuf, m) != 0 && errno != EIO) {
            perror("ptylink: write");
            break;
        }
        out += m;
    }
    fprintf(stderr,
            "ptylink: bytes in %llu out %llu; faults: bit flips %llu, dropped %llu, duplicated %llu, "
            "cuts %llu (%llu bytes)\n",
            in, out, flips, drops, dups, cuts, cut_bytes);
    unlink(a_path);
    unlink(b_path);
    close(as);
    close(bs);
    close(am);
    close(bm);
    return 0;
}
