/* SPDX-License-Identifier: Zlib */
/* The output rule and strict option numbers: see outfile.h. */
#include "outfile.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* The temporary file being written, for the signal handler: a run stopped by Ctrl-C or
 * SIGTERM must not leave it behind either. */
static char pending_tmp[4096];

static void on_signal(int sig)
{
    if (pending_tmp[0])
        unlink(pending_tmp); /* async-signal-safe */
    signal(sig, SIG_DFL);
    raise(sig);
}

static void watch_signals(const char *tmp)
{
    static int installed;
    snprintf(pending_tmp, sizeof pending_tmp, "%s", tmp);
    if (!installed) {
        /* A file size limit (ulimit -f, RLIMIT_FSIZE) must fail the write (EFBIG) rather than
         * kill the program with the temporary file half written. */
        signal(SIGXFSZ, SIG_IGN);
        if (signal(SIGINT, on_signal) == SIG_IGN)
            signal(SIGINT, SIG_IGN);
        if (signal(SIGTERM, on_signal) == SIG_IGN)
            signal(SIGTERM, SIG_IGN);
        if (signal(SIGHUP, on_signal) == SIG_IGN)
            signal(SIGHUP, SIG_IGN);
        installed = 1;
    }
}

int outfile_is_input(const char *out, const char *const *inputs, int ninputs)
{
    struct stat so, si;
    int i, have_out;
    if (!out || strcmp(out, "-") == 0)
        return 0;
    have_out = stat(out, &so) == 0;
    for (i = 0; i < ninputs; i++) {
        if (!inputs[i] || strcmp(inputs[i], "-") == 0)
            continue;
        if (strcmp(inputs[i], out) == 0)
            return 1;
        if (have_out && stat(inputs[i], &si) == 0 && si.st_dev == so.st_dev && si.st_ino == so.st_ino)
            return 1;
    }
    return 0;
}

int outfile_open(outfile_t *o, const char *cmd, const char *path, const char *const *inputs, int ninputs)
{
    struct stat st;
    const char *slash = strrchr(path, '/');
    int fd, n;
    mode_t mask;
    memset(o, 0, sizeof *o);
    o->cmd = cmd;
    o->path = path;
    if (strcmp(path, "-") == 0) {
        o->fp = stdout;
        o->in_place = 1;
        return 0;
    }
    if (outfile_is_input(path, inputs, ninputs)) {
        fprintf(stderr, "%s: %s: the output is an input of this run (refused; nothing was changed)\n", cmd, path);
        return -1;
    }
    if (stat(path, &st) == 0) {
        if (S_ISDIR(st.st_mode)) {
            fprintf(stderr, "%s: %s: is a directory\n", cmd, path);
            return -1;
        }
        if (!S_ISREG(st.st_mode)) { /* a device or a FIFO: write in place */
            o->fp = fopen(path, "wb");
            if (!o->fp) {
                fprintf(stderr, "%s: %s: cannot write: %s\n", cmd, path, strerror(errno));
                return -1;
            }
            o->in_place = 1;
            return 0;
        }
    }
    /* ".NAME.XXXXXX" in the target's folder: the same file system, so rename() is atomic */
    {
        char dir[4096];
        size_t dl = slash ? (size_t)(slash - path + 1) : 0;
        memcpy(dir, path, dl);
        dir[dl] = '\0';
        n = snprintf(o->tmp, sizeof o->tmp, "%s.%s.XXXXXX", dir, slash ? slash + 1 : path);
        if (n < 0 || (size_t)n >= sizeof o->tmp) {
            fprintf(stderr, "%s: %s: path too long\n", cmd, path);
            return -1;
        }
    }
    signal(SIGXFSZ, SIG_IGN);
    fd = mkstemp(o->tmp);
    if (fd < 0) {
        fprintf(stderr, "%s: %s: cannot write: %s\n", cmd, path, strerror(errno));
        o->tmp[0] = '\0';
        return -1;
    }
    /* mkstemp makes 0600: give the file the mode a plain fopen() would (0666 & ~umask), or
     * the mode of the file it replaces */
    mask = umask(0);
    umask(mask);
    if (fchmod(fd, stat(path, &st) == 0 ? (st.st_mode & 07777) : (0666 & ~mask)) != 0) {
        /* not fatal: the content is what matters */
    }
    watch_signals(o->tmp);
    o->fp = fdopen(fd, "wb");
    if (!o->fp) {
        fprintf(stderr, "%s: %s: cannot write: %s\n", cmd, path, strerror(errno));
        close(fd);
        unlink(o->tmp);
        o->tmp[0] = '\0';
        return -1;
    }
    return 0;
}

static void write_error(const outfile_t *o, int err)
{
    if (err == EPIPE)
        return; /* a closed pipe: the reader is gone, which is no news to the user */
    fprintf(stderr, "%s: %s: write error: %s\n", o->cmd, strcmp(o->path, "-") == 0 ? "<stdout>" : o->path,
            strerror(err ? err : EIO));
}

int outfile_commit(outfile_t *o)
{
    int err = 0;
    if (!o->fp)
        return -1;
    errno = 0;
    if (fflush(o->fp) != 0 || ferror(o->fp))
        err = errno ? errno : EIO;
    if (o->fp == stdout) {
        o->fp = NULL;
        if (err) {
            write_error(o, err);
            return -1;
        }
        return 0;
    }
    if (!err && !o->in_place && fsync(fileno(o->fp)) != 0)
        err = errno;
    if (fclose(o->fp) != 0 && !err)
        err = errno ? errno : EIO;
    o->fp = NULL;
    if (!err && !o->in_place && rename(o->tmp, o->path) != 0)
        err = errno;
    pending_tmp[0] = '\0';
    if (err) {
        write_error(o, err);
        if (!o->in_place)
            unlink(o->tmp);
        o->tmp[0] = '\0';
        return -1;
    }
    o->tmp[0] = '\0';
    return 0;
}

void outfile_abort(outfile_t *o)
{
    if (o->fp && o->fp != stdout)
        fclose(o->fp);
    else if (o->fp == stdout)
        fflush(stdout);
    o->fp = NULL;
    if (!o->in_place && o->tmp[0])
        unlink(o->tmp);
    o->tmp[0] = '\0';
    pending_tmp[0] = '\0';
}

int outfile_fail(outfile_t *o, int err)
{
    write_error(o, err);
    outfile_abort(o);
    return -1;
}

int usage_msg(const char *cmd, const char *msg, const char *arg)
{
    fprintf(stderr, "%s: %s%s%s\n", cmd, msg, arg ? ": " : "", arg ? arg : "");
    return 2;
}

const char *input_errstr(FILE *in, int err)
{
    if (err == EBADF && in == stdin)
        return "stdin is closed";
    return strerror(err ? err : EIO);
}

int parse_count(const char *cmd, const char *opt, const char *text, unsigned long lo, unsigned long hi,
                unsigned long *out)
{
    unsigned long v = 0;
    const char *p = text;
    if (!text || !*text)
        goto bad;
    for (; *p; p++) {
        if (*p < '0' || *p > '9' || v > (ULONG_MAX - (unsigned long)(*p - '0')) / 10u)
            goto bad;
        v = v * 10u + (unsigned long)(*p - '0');
    }
    if (v < lo || v > hi)
        goto bad;
    *out = v;
    return 0;
bad:
    fprintf(stderr, "%s: %s: '%s' is not a whole number in %lu..%lu\n", cmd, opt, text ? text : "", lo, hi);
    return -1;
}

int parse_seconds(const char *cmd, const char *opt, const char *text, double lo, double hi, double *out)
{
    const char *p = text;
    double v = 0.0, scale = 0.0;
    int digits = 0;
    if (!text || !*text)
        goto bad;
    for (; *p; p++) {
        if (*p == '.' && scale == 0.0) {
            scale = 0.1;
        } else if (*p >= '0' && *p <= '9') {
            digits++;
            if (scale == 0.0) {
                v = v * 10.0 + (*p - '0');
                if (v > 1e9)
                    goto bad;
            } else {
                v += scale * (*p - '0');
                scale /= 10.0;
            }
        } else {
            goto bad;
        }
    }
    if (!digits || v < lo || v > hi)
        goto bad;
    *out = v;
    return 0;
bad:
    fprintf(stderr, "%s: %s: '%s' is not a number in %g..%g\n", cmd, opt, text ? text : "", lo, hi);
    return -1;
}
