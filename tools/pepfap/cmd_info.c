/* SPDX-License-Identifier: Zlib */
/* pepfap info: per-frame statistics of an FBA stream, decoded with pepfap_fba_dec. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cmds.h"
#include "fbaio.h"
#include "outfile.h"
#include "pepfap.h"

static void info_usage(FILE *out)
{
    fputs("usage: pepfap info IN.fba [--integrity] [--totals]\n"
          "Prints one line per decoded frame: index, I (intra) or P (inter), bytes, bits (plane\n"
          "start code and stuffing included), masked FAPs (FAP 1 and 2 count as one each), then\n"
          "totals: frames, mean bits per frame, kbit/s at the stream's frame rate. '-' = stdin.\n"
          "  --integrity   the stream carries the integrity field (pepfap encode --integrity)\n"
          "  --totals      only the totals\n"
          "Exit status 1 if the stream had errors (dropped frames), no FBA stream was found or the\n"
          "input could not be read; 2 on a usage error; 0 otherwise.\n",
          out);
}

static unsigned count_mask(const uint8_t *mask)
{
    unsigned n = 0, i;
    for (i = 0; i < PEPFAP_NUM_FAPS; i++)
        n += (unsigned)(mask[i >> 3] >> (i & 7u)) & 1u;
    return n;
}

typedef struct {
    const char *in;
    int integrity, totals_only;
} info_opts_t;

typedef struct {
    const info_opts_t *o;
    unsigned long frames, intra, bits, fps_milli, errors;
} info_totals_t;

/* The options; -1 to go on, else the exit status. */
static int info_parse(int argc, char **argv, info_opts_t *o)
{
    int i;
    memset(o, 0, sizeof *o);
    for (i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            info_usage(stdout);
            return 0;
        } else if (strcmp(argv[i], "--integrity") == 0) {
            o->integrity = 1;
        } else if (strcmp(argv[i], "--totals") == 0) {
            o->totals_only = 1;
        } else if (argv[i][0] == '-' && argv[i][1] != '\0') {
            fprintf(stderr, "pepfap info: unknown option '%s'\n", argv[i]);
            return 2;
        } else if (!o->in) {
            o->in = argv[i];
        } else {
            fprintf(stderr, "pepfap info: more than one input file\n");
            return 2;
        }
    }
    if (!o->in) {
        fprintf(stderr, "pepfap info: needs IN.fba (try --help)\n");
        return 2;
    }
    return -1;
}

static int info_sink(void *ctx, pepfap_err_t r, const pepfap_fap_frame_t *frame, const pepfap_fba_dec_info_t *info)
{
    info_totals_t *t = ctx;
    if (r == PEPFAP_FRAME) {
        if (!t->o->totals_only)
            printf("%6lu %4s %6lu %7lu %5u\n", (unsigned long)info->number, info->is_intra ? "I" : "P",
                   (unsigned long)((info->bits + 7u) / 8u), (unsigned long)info->bits, count_mask(frame->mask));
        t->frames++;
        t->intra += info->is_intra;
        t->bits += info->bits;
        t->fps_milli = info->fps_milli;
    } else if (r < 0) {
        t->errors++;
        fprintf(stderr, "pepfap info: %s: frame dropped: %s\n", t->o->in, pepfap_strerror(r));
    }
    return 0;
}

/* The totals, then the exit status. */
static int info_report(const info_totals_t *t, const pepfap_fba_dec_stats_t *s)
{
    if (t->frames == 0) {
        printf("no frames\n");
    } else {
        double mean = (double)t->bits / (double)t->frames;
        double fps = t->fps_milli ? (double)t->fps_milli / 1000.0 : 30.0;
        printf("total: %lu frames (%lu intra, %lu inter), %lu bits; mean %.1f bits/frame; "
               "%.3f kbit/s at %.3g fps\n",
               t->frames, t->intra, t->frames - t->intra, t->bits, mean, mean * fps / 1000.0, fps);
    }
    if (t->errors)
        printf("errors: %lu frames dropped\n", t->errors);
    if (t->frames == 0 && t->errors == 0 && s->end_codes == 0) {
        /* not even an empty stream (object start code, end code): nothing we recognise */
        fprintf(stderr, "pepfap info: %s: no FBA stream found\n", t->o->in);
        return 1;
    }
    if (fflush(stdout) != 0 || ferror(stdout)) { /* EPIPE with SIGPIPE ignored: quietly */
        if (errno != EPIPE)
            fprintf(stderr, "pepfap info: <stdout>: write error: %s\n", strerror(errno ? errno : EIO));
        return 1;
    }
    return t->errors ? 1 : 0;
}

static int info_run(const info_opts_t *o)
{
    static fbaio_t io;
    info_totals_t t;
    FILE *fp;
    int r;
    memset(&t, 0, sizeof t);
    t.o = o;
    fp = fbaio_start(&io, "pepfap info", o->in, o->integrity ? PEPFAP_FBADEC_INTEGRITY : 0u, FBAIO_BUF_MAX,
                     "decoder init failed");
    if (!fp)
        return 1;
    if (!o->totals_only)
        printf("%6s %4s %6s %7s %5s\n", "frame", "type", "bytes", "bits", "faps");
    r = fbaio_run(&io, fp, "pepfap info", o->in, info_sink, &t);
    fbaio_close(fp);
    r = r != 0 ? 1 : info_report(&t, fbaio_stats(&io));
    fbaio_free(&io);
    return r;
}

int cmd_info(int argc, char **argv)
{
    info_opts_t o;
    int r = info_parse(argc, argv, &o);
    return r >= 0 ? r : info_run(&o);
}
