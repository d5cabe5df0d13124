/* SPDX-License-Identifier: Zlib */
/* Host port of the serial demo: a tty (termios raw 8N1 at --baud) or stdout, paced with
 * clock_nanosleep at the frame rate (--fast: no pacing, for tests). --dump writes the frames a
 * receiver must reconstruct (the sender decodes its own bytes) as an ASCII .fap file. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "fapfile.h"
#include "fbaio.h"
#include "outfile.h"
#include "port.h"
#include "sayscript.h"
#include "script.h"
#include "tty.h"

typedef struct {
    int fd;
    int fast;
    struct timespec next; /* start of the next frame period */
    long period_ns;
    int started;
    /* --dump */
    fbaio_t io; /* the host library's decoder loop (host/fbaio.h) */
    pepfap_fap_frame_t *frames;
    size_t count, cap;
    unsigned dec_errors;
} host_port_t;

static int host_write(void *ctx, const uint8_t *data, size_t len)
{
    host_port_t *hp = ctx;
    if (tty_write_all(hp->fd, data, len) != 0) {
        fprintf(stderr, "serial_demo: write failed: %s\n", strerror(errno));
        return -1;
    }
    return 0;
}

static void host_wait_frame(void *ctx)
{
    host_port_t *hp = ctx;
    if (hp->fast)
        return;
    if (!hp->started) {
        clock_gettime(CLOCK_MONOTONIC, &hp->next);
        hp->started = 1;
    } else {
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &hp->next, NULL) == EINTR)
            ;
    }
    hp->next.tv_nsec += hp->period_ns;
    while (hp->next.tv_nsec >= 1000000000L) {
        hp->next.tv_nsec -= 1000000000L;
        hp->next.tv_sec++;
    }
}

static void dump_collect(host_port_t *hp)
{
    pepfap_fap_frame_t f;
    pepfap_err_t r;
    while ((r = fbaio_next(&hp->io, &f, NULL)) != PEPFAP_NEED_INPUT) {
        if (r == PEPFAP_FRAME) {
            if (fbaio_push_frame(&hp->frames, &hp->count, &hp->cap, &f) != 0) {
                fprintf(stderr, "serial_demo: out of memory\n");
                exit(1);
            }
        } else if (r < 0)
            hp->dec_errors++;
    }
}

static void dump_feed(host_port_t *hp, const uint8_t *data, size_t len)
{
    fbaio_push(&hp->io, data, len);
    dump_collect(hp);
}

static void host_sent(void *ctx, const pepfap_fap_frame_t *frame, const uint8_t *data, size_t len)
{
    (void)frame;
    dump_feed(ctx, data, len);
}

static void usage(FILE *out)
{
    fputs("usage: serial_demo [DEVICE|-] [--baud B] [--script FILE] [--fps N] [--frames N] [--loop]\n"
          "                   [--fast] [--inter] [--intra-period N] [--quant Q] [--no-integrity]\n"
          "                   [--no-start-codes] [--default-ranges] [--table-period N]\n"
          "                   [--both-sides] [--dump FILE.fap] [--expand]\n"
          "Plays an expression script (built-in default: about 13 s) as an MPEG-4 FBA FAP stream\n"
          "on a serial device (raw 8N1, default 115200 baud) or stdout ('-', the default).\n"
          "Default link: intra-only, fap_quant 8, CRC-16, intra ranges fitted to pep_to_fap() (range\n"
          "tables every 50 frames; --default-ranges: the decoder's defaults, --table-period N: every N),\n"
          "symmetric mode (one side of equal left/right pairs; --both-sides: both).\n"
          "'say \"TEXT\"' lines of the script are expanded here (espeak-ng) into the 'visemes' lines\n"
          "a board plays; --expand prints the expanded script and stops.\n",
          out);
}

static int usage_error(const char *msg, const char *arg)
{
    return usage_msg("serial_demo", msg, arg);
}

static int parse_uint(const char *s, unsigned long lo, unsigned long hi, unsigned long *v)
{
    char *end;
    if (!s || !*s)
        return 0;
    errno = 0;
    *v = strtoul(s, &end, 10);
    return !errno && !*end && *v >= lo && *v <= hi;
}

typedef struct {
    demo_config_t cfg;
    const char *device, *script_path, *dump_path;
    unsigned long baud;
    int have_device, expand_only, fast;
} demo_opts_t;

/* An option with a number; 1 taken, 0 not one of them, 2 usage error. */
static int demo_number(demo_opts_t *o, const char *a, const char *next)
{
    static const struct {
        const char *name, *msg;
        unsigned long lo, hi;
    } opts[] = {
        {"--fps", "--fps needs 1..255", 1, 255},
        {"--frames", "--frames needs a positive count", 1, 100000000},
        {"--intra-period", "--intra-period needs 0..65535", 0, 65535},
        {"--quant", "--quant needs 0..31", 0, 31},
        {"--table-period", "--table-period needs 0..255", 0, 255},
    };
    unsigned long v;
    unsigned k;
    for (k = 0; k < sizeof opts / sizeof opts[0] && strcmp(a, opts[k].name) != 0; k++)
        ;
    if (k == sizeof opts / sizeof opts[0])
        return 0;
    if (!parse_uint(next, opts[k].lo, opts[k].hi, &v))
        return usage_error(opts[k].msg, next);
    if (k == 0)
        o->cfg.enc.frame_rate = (uint8_t)v;
    else if (k == 1)
        o->cfg.max_frames = (uint32_t)v;
    else if (k == 2)
        o->cfg.enc.intra_period = (uint16_t)v;
    else if (k == 3)
        o->cfg.enc.fap_quant = (uint8_t)v;
    else
        o->cfg.enc.table_period = (uint8_t)v;
    return 1;
}

/* A switch; 1 taken, 0 not one of them. */
static int demo_switch(demo_opts_t *o, const char *a)
{
    demo_config_t *cfg = &o->cfg;
    if (strcmp(a, "--expand") == 0)
        o->expand_only = 1;
    else if (strcmp(a, "--loop") == 0)
        cfg->loop = 1;
    else if (strcmp(a, "--fast") == 0)
        o->fast = 1;
    else if (strcmp(a, "--default-ranges") == 0)
        cfg->fitted = 0;
    else if (strcmp(a, "--both-sides") == 0)
        cfg->symmetric = 0;
    else if (strcmp(a, "--inter") == 0)
        cfg->enc.profile = PEPFAP_FBA_INTER;
    else if (strcmp(a, "--no-integrity") == 0)
        cfg->enc.flags &= (uint8_t)~PEPFAP_FBA_INTEGRITY;
    else if (strcmp(a, "--no-start-codes") == 0)
        cfg->enc.flags &= (uint8_t) ~(PEPFAP_FBA_START_CODES | PEPFAP_FBA_INTEGRITY);
    else
        return 0;
    return 1;
}

/* The options; -1 to go on, else the exit status. */
static int parse_args(int argc, char **argv, demo_opts_t *o)
{
    int i, r;
    memset(o, 0, sizeof *o);
    demo_config_default(&o->cfg);
    o->device = "-";
    o->baud = 115200;
    for (i = 1; i < argc; i++) {
        const char *a = argv[i], *next = i + 1 < argc ? argv[i + 1] : NULL;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage(stdout);
            return 0;
        } else if (strcmp(a, "--baud") == 0) {
            if (!(o->baud = tty_parse_baud(next)))
                return usage_error("--baud needs a supported rate", next);
            i++;
        } else if (strcmp(a, "--script") == 0 || strcmp(a, "--dump") == 0) {
            if (!next)
                return usage_error(a[2] == 's' ? "--script needs a file" : "--dump needs a file", NULL);
            *(a[2] == 's' ? &o->script_path : &o->dump_path) = argv[++i];
        } else if ((r = demo_number(o, a, next)) != 0) {
            if (r == 2)
                return 2;
            i++;
        } else if (demo_switch(o, a))
            continue;
        else if (a[0] == '-' && a[1] != '\0')
            return usage_error("unknown option", a);
        else if (o->have_device)
            return usage_error("more than one device", a);
        else {
            o->device = a;
            o->have_device = 1;
        }
    }
    return -1;
}

/* --script (its 'say' lines expanded). NULL: the built-in script, or *failed after a message. */
static char *load_script(const demo_opts_t *o, int *failed)
{
    char *script, *x;
    size_t len;
    *failed = 0;
    if (!o->script_path)
        return NULL;
    if (!(script = (char *)fbaio_read_all("serial_demo", o->script_path, NULL, &len))) {
        fprintf(stderr, "serial_demo: cannot read %s: %s\n", o->script_path, strerror(errno));
        *failed = 1;
        return NULL;
    }
    if (!sayscript_has_say(script)) /* the board cannot speak: the host makes the tracks */
        return script;
    x = sayscript_expand(script, o->cfg.enc.frame_rate, "serial_demo", o->script_path, stderr);
    free(script);
    *failed = x == NULL;
    return x;
}

/* The device (or stdout) and, with --dump, the decoder that reads what is sent. -1, 0, or the
 * exit status after a message. */
static int open_port(demo_opts_t *o, host_port_t *hp, demo_port_t *port)
{
    char err[256];
    if (strcmp(o->device, "-") == 0) {
        if (isatty(STDOUT_FILENO))
            return usage_error("stdout is a terminal: give a serial device or redirect the output", NULL);
        hp->fd = STDOUT_FILENO;
    } else if ((hp->fd = tty_open(o->device, o->baud, 0, err, sizeof err)) < 0) {
        fprintf(stderr, "serial_demo: %s\n", err);
        return 1;
    }
    hp->fast = o->fast;
    hp->period_ns = 1000000000L / o->cfg.enc.frame_rate;
    port->ctx = hp;
    port->write = host_write;
    port->wait_frame = host_wait_frame;
    port->sent = NULL;
    if (o->dump_path) {
        if (fbaio_init(&hp->io, (o->cfg.enc.flags & PEPFAP_FBA_INTEGRITY) ? PEPFAP_FBADEC_INTEGRITY : 0u, 1024) != 0) {
            fprintf(stderr, "serial_demo: cannot start the --dump decoder\n");
            return 1;
        }
        port->sent = host_sent;
    }
    return -1;
}

/* --dump: what the decoder read from the sent bytes, as a .fap file. 0, or 1. */
static int write_dump(host_port_t *hp, const demo_opts_t *o, const demo_result_t *res)
{
    const char *path = o->dump_path;
    FILE *out;
    size_t v;
    fbaio_finish(&hp->io);
    dump_collect(hp);
    out = strcmp(path, "-") == 0 ? stdout : fopen(path, "w");
    if (!out || fapfile_write_header(out, "serial_demo", o->cfg.enc.frame_rate, hp->count) != 0) {
        fprintf(stderr, "serial_demo: cannot write %s\n", path);
        return 1;
    }
    for (v = 0; v < hp->count; v++)
        if (fapfile_write_frame(out, v, &hp->frames[v]) != 0) {
            fprintf(stderr, "serial_demo: cannot write %s\n", path);
            return 1;
        }
    if (out != stdout && fclose(out) != 0) {
        fprintf(stderr, "serial_demo: cannot write %s\n", path);
        return 1;
    }
    if (hp->count != res->frames || hp->dec_errors)
        fprintf(stderr, "serial_demo: warning: the dump decoder got %zu of %lu frames (%u errors)\n", hp->count,
                (unsigned long)res->frames, hp->dec_errors);
    return 0;
}

/* Sends the script; the summary on stderr. The exit status. */
static int run(demo_opts_t *o, host_port_t *hp, demo_port_t *port)
{
    const demo_config_t *cfg = &o->cfg;
    demo_result_t res;
    pepfap_err_t r = demo_run(cfg, port, &res);
    if (r < 0) {
        if (res.where == DEMO_AT_SCRIPT)
            fprintf(stderr, "serial_demo: %s:%u: %s\n", o->script_path ? o->script_path : "<built-in>",
                    (unsigned)res.line, script_strerror(r));
        else if (res.where != DEMO_AT_PORT)
            fprintf(stderr, "serial_demo: frame %lu: %s\n", (unsigned long)res.frames, pepfap_strerror(r));
        return 1;
    }
    if (o->dump_path && write_dump(hp, o, &res) != 0)
        return 1;
    fprintf(stderr, "serial_demo: sent %lu frames, %lu bytes (%s, %u fps, %s)\n", (unsigned long)res.frames,
            (unsigned long)res.bytes, cfg->enc.profile == PEPFAP_FBA_INTER ? "inter" : "intra-only",
            (unsigned)cfg->enc.frame_rate, cfg->enc.flags & PEPFAP_FBA_INTEGRITY ? "CRC-16" : "no integrity field");
    if (hp->fd != STDOUT_FILENO) {
        tcdrain(hp->fd);
        close(hp->fd);
    }
    return 0;
}

int main(int argc, char **argv)
{
    static host_port_t hp;
    static demo_opts_t o;
    demo_port_t port;
    char *script;
    int rc, failed;

    if ((rc = parse_args(argc, argv, &o)) >= 0)
        return rc;
    if ((script = load_script(&o, &failed)) == NULL && failed)
        return 1;
    o.cfg.script = script;
    if (o.expand_only) {
        int bad = fputs(script ? script : script_default, stdout) == EOF || fflush(stdout) != 0;
        free(script);
        return bad ? 1 : 0;
    }
    if (o.cfg.enc.profile == PEPFAP_FBA_INTER) {
        o.cfg.enc_work_words = pepfap_fba_enc_work_words(&o.cfg.enc, NULL);
        o.cfg.enc_work = calloc(o.cfg.enc_work_words ? o.cfg.enc_work_words : 1, sizeof *o.cfg.enc_work);
        if (!o.cfg.enc_work) {
            fprintf(stderr, "serial_demo: out of memory\n");
            return 1;
        }
    }
    if ((rc = open_port(&o, &hp, &port)) < 0)
        rc = run(&o, &hp, &port);
    free(script);
    free(o.cfg.enc_work);
    fbaio_free(&hp.io);
    free(hp.frames);
    return rc;
}
