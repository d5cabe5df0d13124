/* SPDX-License-Identifier: Zlib */
/* The serial side of pepfap listen and pepfap view: see link.h. */
#include "link.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "fapfile.h"
#include "tty.h"

void link_opts_default(link_opts_t *o)
{
    memset(o, 0, sizeof *o);
    o->baud = 115200;
    o->integrity = 1;
}

int link_option(link_opts_t *o, const char *cmd, int argc, char **argv, int *i)
{
    const char *a = argv[*i], *next = *i + 1 < argc ? argv[*i + 1] : NULL;
    if (strcmp(a, "--baud") == 0) {
        if (!(o->baud = tty_parse_baud(next)))
            return usage_msg(cmd, "--baud needs a supported rate", next);
    } else if (strcmp(a, "-o") == 0) {
        if (!next)
            return usage_msg(cmd, "-o needs a file", NULL);
        o->out_path = next;
    } else if (strcmp(a, "--frames") == 0 || strcmp(a, "--ends") == 0) {
        /* strict: digits only (strtoul took "-1" as ULONG_MAX), 1 or more */
        if (parse_count(cmd, a, next, 1, 4000000000ul, a[2] == 'f' ? &o->max_frames : &o->max_ends) != 0)
            return 2;
    } else if (strcmp(a, "--timeout") == 0) {
        if (parse_seconds(cmd, a, next, 0.001, 1e6, &o->timeout) != 0)
            return 2;
    } else {
        if (strcmp(a, "--print") == 0)
            o->print = 1;
        else if (strcmp(a, "--quiet") == 0)
            o->quiet = 1;
        else if (strcmp(a, "--no-integrity") == 0)
            o->integrity = 0;
        else
            return 0;
        return 1;
    }
    ++*i; /* the option's value */
    return 1;
}

int link_check(const link_opts_t *o, const char *cmd)
{
    if (o->print && o->out_path && strcmp(o->out_path, "-") == 0)
        return usage_msg(cmd, "--print and -o - both write to stdout", NULL);
    /* `listen capture.fba -o capture.fba` would replace the capture: refused before anything
     * is opened */
    if (o->out_path && outfile_is_input(o->out_path, &o->device, 1)) {
        fprintf(stderr, "%s: the output '%s' is the input (refused; nothing was changed)\n", cmd, o->out_path);
        return 2;
    }
    return -1;
}

int link_start(fbaio_t *io, const link_opts_t *o, const char *cmd)
{
    if (fbaio_init(io, o->integrity ? PEPFAP_FBADEC_INTEGRITY : 0u, LINK_BUF) != 0) {
        fprintf(stderr, "%s: cannot start the decoder\n", cmd);
        return 1;
    }
    if (strcmp(o->device, "-") == 0 && fcntl(STDIN_FILENO, F_GETFD) == -1) {
        fprintf(stderr, "%s: <stdin>: cannot read: stdin is closed\n", cmd);
        fbaio_free(io);
        return 1;
    }
    return 0;
}

int link_open(const link_opts_t *o, const char *cmd)
{
    char err[256];
    int fd;
    if (strcmp(o->device, "-") == 0)
        return STDIN_FILENO;
    if ((fd = tty_open(o->device, o->baud, 1, err, sizeof err)) < 0)
        fprintf(stderr, "%s: %s\n", cmd, err);
    return fd;
}

double link_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec / 1e9;
}

int link_frame_ok(const pepfap_fap_frame_t *f)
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

void link_print_frame(const pepfap_fap_frame_t *f, const pepfap_fba_dec_info_t *info)
{
    unsigned n;
    printf("frame %lu t=%lu %s", (unsigned long)info->number, (unsigned long)info->time_ms,
           info->is_intra ? "intra" : "inter");
    for (n = 3; n <= PEPFAP_NUM_FAPS; n++)
        if (pepfap_fap_is_set(f, n))
            printf(" %u=%ld", n, (long)f->value[n - 1]);
    putchar('\n');
}

void link_count_drop(unsigned long by_kind[LINK_KINDS], pepfap_err_t r)
{
    unsigned k = (unsigned)(-(int)r);
    by_kind[k < LINK_KINDS ? k : LINK_KINDS - 1]++;
}

int link_write_fap(outfile_t *of, const char *name, unsigned fps, const pepfap_fap_frame_t *frames, size_t count)
{
    size_t i;
    int bad = 0;
    errno = 0;
    bad |= fapfile_write_header(of->fp, name, fps, count);
    for (i = 0; i < count && !bad; i++)
        bad |= fapfile_write_frame(of->fp, i, &frames[i]);
    if (bad) {
        outfile_fail(of, errno);
        return 1;
    }
    return outfile_commit(of) == 0 ? 0 : 1;
}
