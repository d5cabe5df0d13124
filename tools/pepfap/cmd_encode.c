/* SPDX-License-Identifier: Zlib */
/* pepfap encode: .fap file -> MPEG-4 FBA stream (SPEC.md). */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cmds.h"
#include "fapfile.h"
#include "pepfap.h"

static void encode_usage(FILE *out)
{
    fputs("usage: pepfap encode IN.fap -o OUT.fba [--quant Q] [--intra-period N]\n"
          "                     [--profile intra|inter] [--no-start-codes] [--integrity]\n"
          "                     [--inter-range V] [--fps N]\n"
          "Encodes a .fap file (read leniently: CRLF, comments, floats, 69 mask flags) to an\n"
          "MPEG-4 FBA FAP stream, predictive mode (SPEC.md). '-' is stdin / stdout.\n"
          "  --quant Q          fap_quant 0..31 (default 1; 0 = lossless)\n"
          "  --intra-period N   inter profile: an intra frame every N frames (default 25; 0 =\n"
          "                     only when needed)\n"
          "  --profile P        intra: every frame intra, no model memory; inter (default)\n"
          "  --inter-range V    inter profile: inter range code 1..31, +-60 V / Q levels per frame\n"
          "                     (default 1; bigger: fewer escapes to intra, more model RAM)\n"
          "  --no-start-codes   no plane start codes: frames back to back, unaligned, as the\n"
          "                     reference encoder writes them\n"
          "  --integrity        CRC-16 per frame (pepfap receivers only, see SPEC.md)\n"
          "  --fps N            frame rate to send (default: the file's, rounded)\n"
          "Values outside the coded ranges are clamped; their count is reported on stderr.\n",
          out);
}

static int parse_uint(const char *s, unsigned long max, unsigned long *out)
{
    char *end;
    unsigned long v;
    if (!s || !*s || *s == '-' || *s == '+')
        return -1;
    v = strtoul(s, &end, 10);
    if (*end || v > max)
        return -1;
    *out = v;
    return 0;
}

int cmd_encode(int argc, char **argv)
{
    const char *in = NULL, *outpath = NULL;
    pepfap_fba_config_t cfg;
    pepfap_fba_enc_t enc;
    fapfile_read_opts_t ro;
    fapfile_t file;
    uint16_t *work = NULL;
    size_t words = 0, k, len;
    unsigned long v, fps = 0, clamped = 0;
    uint8_t buf[PEPFAP_FBA_END_BYTES_MAX];
    FILE *out;
    int i, status = 0, write_error = 0;
    pepfap_err_t e;

    pepfap_fba_config_default(&cfg);
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *val = i + 1 < argc ? argv[i + 1] : NULL;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            encode_usage(stdout);
            return 0;
        } else if (strcmp(a, "-o") == 0) {
            if (!val) {
                fprintf(stderr, "pepfap encode: -o needs a file name\n");
                return 2;
            }
            outpath = val;
            i++;
        } else if (strcmp(a, "--quant") == 0) {
            if (parse_uint(val, 31, &v) != 0) {
                fprintf(stderr, "pepfap encode: --quant needs 0..31\n");
                return 2;
            }
            cfg.fap_quant = (uint8_t)v;
            i++;
        } else if (strcmp(a, "--intra-period") == 0) {
            if (parse_uint(val, 65535, &v) != 0) {
                fprintf(stderr, "pepfap encode: --intra-period needs 0..65535\n");
                return 2;
            }
            cfg.intra_period = (uint16_t)v;
            i++;
        } else if (strcmp(a, "--inter-range") == 0) {
            if (parse_uint(val, 31, &v) != 0 || v == 0) {
                fprintf(stderr, "pepfap encode: --inter-range needs 1..31\n");
                return 2;
            }
            cfg.inter_range = (uint8_t)v;
            i++;
        } else if (strcmp(a, "--profile") == 0) {
            if (val && strcmp(val, "intra") == 0)
                cfg.profile = PEPFAP_FBA_INTRA_ONLY;
            else if (val && strcmp(val, "inter") == 0)
                cfg.profile = PEPFAP_FBA_INTER;
            else {
                fprintf(stderr, "pepfap encode: --profile needs intra or inter\n");
                return 2;
            }
            i++;
        } else if (strcmp(a, "--fps") == 0) {
            if (parse_uint(val, 255, &fps) != 0 || fps == 0) {
                fprintf(stderr, "pepfap encode: --fps needs 1..255\n");
                return 2;
            }
            i++;
        } else if (strcmp(a, "--no-start-codes") == 0) {
            cfg.flags = (uint8_t)(cfg.flags & ~PEPFAP_FBA_START_CODES);
        } else if (strcmp(a, "--integrity") == 0) {
            cfg.flags = (uint8_t)(cfg.flags | PEPFAP_FBA_INTEGRITY);
        } else if (a[0] == '-' && a[1] != '\0') {
            fprintf(stderr, "pepfap encode: unknown option '%s'\n", a);
            return 2;
        } else if (!in) {
            in = a;
        } else {
            fprintf(stderr, "pepfap encode: more than one input file\n");
            return 2;
        }
    }
    if (!in || !outpath) {
        fprintf(stderr, "pepfap encode: needs IN.fap and -o OUT.fba (try --help)\n");
        return 2;
    }
    if ((cfg.flags & PEPFAP_FBA_INTEGRITY) && !(cfg.flags & PEPFAP_FBA_START_CODES)) {
        fprintf(stderr, "pepfap encode: --integrity needs start codes\n");
        return 2;
    }

    fapfile_read_opts_default(&ro);
    ro.diag = stderr;
    ro.name = strcmp(in, "-") == 0 ? "<stdin>" : in;
    if (fapfile_load(in, &ro, &file) != 0)
        return 1;
    if (fps == 0) {
        double r = file.frame_rate + 0.5;
        fps = r < 1.0 ? 1ul : r > 255.0 ? 255ul : (unsigned long)r;
    }
    cfg.frame_rate = (uint8_t)fps;
    if (cfg.profile == PEPFAP_FBA_INTER) {
        words = pepfap_fba_enc_work_words(&cfg, NULL); /* any mask the file may use */
        work = malloc(words * sizeof *work);
        if (!work) {
            fprintf(stderr, "pepfap encode: out of memory\n");
            fapfile_free(&file);
            return 1;
        }
    }
    if (pepfap_fba_enc_init(&enc, &cfg, work, words) != PEPFAP_OK) {
        fprintf(stderr, "pepfap encode: bad configuration\n");
        free(work);
        fapfile_free(&file);
        return 2;
    }
    out = strcmp(outpath, "-") == 0 ? stdout : fopen(outpath, "wb");
    if (!out) {
        fprintf(stderr, "pepfap encode: %s: %s\n", outpath, strerror(errno));
        free(work);
        fapfile_free(&file);
        return 1;
    }
    for (k = 0; k < file.count && status == 0; k++) {
        e = pepfap_fba_enc_frame(&enc, &file.frames[k], buf, sizeof buf, &len);
        if (e < 0) {
            fprintf(stderr, "pepfap encode: frame %lu: %s\n", (unsigned long)k, pepfap_strerror(e));
            status = 1;
        } else {
            clamped += enc.last_clamped;
            if (len && fwrite(buf, 1, len, out) != len)
                status = write_error = 1;
        }
    }
    if (status == 0) {
        e = pepfap_fba_enc_end(&enc, buf, sizeof buf, &len);
        if (e < 0) {
            fprintf(stderr, "pepfap encode: end of stream: %s\n", pepfap_strerror(e));
            status = 1;
        } else if (len && fwrite(buf, 1, len, out) != len) {
            status = write_error = 1;
        }
    }
    if (out != stdout) {
        /* no half-written stream left behind; only a regular file (never /dev/..., a fifo) */
        struct stat sb;
        int regular = fstat(fileno(out), &sb) == 0 && S_ISREG(sb.st_mode);
        if (fclose(out) != 0)
            status = write_error = 1;
        if (status && regular)
            remove(outpath);
    } else if (fflush(out) != 0) {
        status = write_error = 1;
    }
    if (write_error)
        fprintf(stderr, "pepfap encode: failed to write %s\n", outpath);
    if (clamped)
        fprintf(stderr, "pepfap encode: %lu value%s clamped to the coded range\n", clamped,
                clamped == 1 ? "" : "s");
    free(work);
    fapfile_free(&file);
    return status;
}
