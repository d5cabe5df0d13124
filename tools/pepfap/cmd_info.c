/* SPDX-License-Identifier: Zlib */
/* pepfap info: per-frame statistics of an FBA stream, decoded with pepfap_fba_dec. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cmds.h"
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

int cmd_info(int argc, char **argv)
{
    const char *in = NULL;
    int integrity = 0, totals_only = 0, i;
    FILE *fp;
    static uint8_t dec_buf[8192];
    static uint16_t models[PEPFAP_FBADEC_MODEL_WORDS_MAX];
    static pepfap_fba_dec_t dec;
    pepfap_fba_dec_config_t cfg;
    pepfap_fba_dec_info_t info;
    pepfap_fap_frame_t frame;
    uint8_t chunk[4096];
    size_t got = 0, off = 0, used;
    unsigned long frames = 0, intra = 0, bits = 0, fps_milli = 0, errors = 0;
    int finished = 0, eof = 0;
    pepfap_err_t r;

    for (i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            info_usage(stdout);
            return 0;
        } else if (strcmp(argv[i], "--integrity") == 0) {
            integrity = 1;
        } else if (strcmp(argv[i], "--totals") == 0) {
            totals_only = 1;
        } else if (argv[i][0] == '-' && argv[i][1] != '\0') {
            fprintf(stderr, "pepfap info: unknown option '%s'\n", argv[i]);
            return 2;
        } else if (!in) {
            in = argv[i];
        } else {
            fprintf(stderr, "pepfap info: more than one input file\n");
            return 2;
        }
    }
    if (!in) {
        fprintf(stderr, "pepfap info: needs IN.fba (try --help)\n");
        return 2;
    }
    fp = strcmp(in, "-") == 0 ? stdin : fopen(in, "rb");
    if (!fp) {
        fprintf(stderr, "pepfap info: %s: cannot open: %s\n", in, strerror(errno));
        return 1;
    }
    cfg.buf = dec_buf;
    cfg.buf_size = (uint16_t)sizeof dec_buf;
    cfg.flags = integrity ? PEPFAP_FBADEC_INTEGRITY : 0u;
    cfg.model_mem = models;
    cfg.model_words = PEPFAP_FBADEC_MODEL_WORDS_MAX;
    if (pepfap_fba_dec_init(&dec, &cfg) != PEPFAP_OK) {
        fprintf(stderr, "pepfap info: decoder init failed\n");
        if (fp != stdin)
            fclose(fp);
        return 1;
    }
    if (!totals_only)
        printf("%6s %4s %6s %7s %5s\n", "frame", "type", "bytes", "bits", "faps");
    /* Feed what was read, poll until the decoder needs more. After finish(), PEPFAP_END comes
     * once per end code still in the buffer (concatenated streams go on after it) and then, with
     * every byte used, again and again: two in a row mean done. */
    for (;;) {
        int last_end = 0;
        if (off == got && !eof) {
            errno = 0;
            got = fread(chunk, 1, sizeof chunk, fp);
            off = 0;
            if (got == 0) {
                eof = 1;
                if (ferror(fp)) { /* a directory, a closed stdin: say what went wrong, and stop */
                    fprintf(stderr, "pepfap info: %s: read error: %s\n", fp == stdin ? "<stdin>" : in,
                            input_errstr(fp, errno));
                    if (fp != stdin)
                        fclose(fp);
                    return 1;
                }
            }
        }
        if (off < got) {
            if (pepfap_fba_dec_feed(&dec, chunk + off, got - off, &used) != PEPFAP_OK)
                break; /* cannot happen: feed fails only on NULL or after finish() */
            off += used;
        } else if (eof && !finished) {
            (void)pepfap_fba_dec_finish(&dec);
            finished = 1;
        }
        for (;;) {
            r = pepfap_fba_dec_poll(&dec, &frame, &info);
            if (r == PEPFAP_NEED_INPUT || (r == PEPFAP_END && finished && last_end))
                break;
            last_end = r == PEPFAP_END;
            if (r == PEPFAP_FRAME) {
                if (!totals_only)
                    printf("%6lu %4s %6lu %7lu %5u\n", (unsigned long)info.number, info.is_intra ? "I" : "P",
                           (unsigned long)((info.bits + 7u) / 8u), (unsigned long)info.bits,
                           count_mask(frame.mask));
                frames++;
                intra += info.is_intra;
                bits += info.bits;
                fps_milli = info.fps_milli;
            } else if (r < 0) {
                errors++;
                fprintf(stderr, "pepfap info: %s: frame dropped: %s\n", in, pepfap_strerror(r));
            }
        }
        if (finished)
            break;
    }
    if (fp != stdin)
        fclose(fp);
    if (frames == 0) {
        printf("no frames\n");
    } else {
        double mean = (double)bits / (double)frames;
        double fps = fps_milli ? (double)fps_milli / 1000.0 : 30.0;
        printf("total: %lu frames (%lu intra, %lu inter), %lu bits; mean %.1f bits/frame; "
               "%.3f kbit/s at %.3g fps\n",
               frames, intra, frames - intra, bits, mean, mean * fps / 1000.0, fps);
    }
    if (errors)
        printf("errors: %lu frames dropped\n", errors);
    if (frames == 0 && errors == 0 && pepfap_fba_dec_stats(&dec)->end_codes == 0) {
        /* not even an empty stream (object start code, end code): nothing we recognise */
        fprintf(stderr, "pepfap info: %s: no FBA stream found\n", in);
        return 1;
    }
    if (fflush(stdout) != 0 || ferror(stdout)) { /* EPIPE with SIGPIPE ignored: quietly */
        if (errno != EPIPE)
            fprintf(stderr, "pepfap info: <stdout>: write error: %s\n", strerror(errno ? errno : EIO));
        return 1;
    }
    return errors ? 1 : 0;
}
