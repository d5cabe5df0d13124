/* SPDX-License-Identifier: Zlib */
/* pepfap encode: .fap file -> MPEG-4 FBA stream (SPEC.md). */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cmds.h"
#include "fapenc.h"
#include "fapfile.h"
#include "outfile.h"
#include "pepfap.h"

static void encode_usage(FILE *out)
{
    fputs("usage: pepfap encode IN.fap -o OUT.fba [--quant Q] [--intra-period N]\n"
          "                     [--profile intra|inter] [--no-start-codes] [--integrity]\n"
          "                     [--hold] [--builtin-ranges] [--inter-range V] [--all-tables]\n"
          "                     [--no-lr] [--lr-state] [--fixed-intra] [--intra-start-codes]\n"
          "                     [--fps N]\n"
          "Encodes a .fap file (read leniently: CRLF, comments, floats, 69 mask flags) to an\n"
          "MPEG-4 FBA FAP stream, predictive mode (SPEC.md). '-' is stdin / stdout.\n"
          "An unflagged FAP means 0 in that frame (as Xface plays it); the decoded stream shows\n"
          "the same face (SPEC.md 12). Each intra period codes the union of what its frames flag,\n"
          "with range tables fitted to its data (SPEC.md 4.3).\n"
          "  --quant Q          fap_quant 0..31 (default 1; 0 = lossless for values the syntax\n"
          "                     can code: |value| <= 1860 per FAP, see SPEC.md 4.3)\n"
          "  --intra-period N   inter profile: an intra frame every N frames (default 25; 0 =\n"
          "                     one intra frame for the whole file)\n"
          "  --profile P        intra: every frame intra, no model memory; inter (default)\n"
          "  --hold             an unflagged FAP keeps its previous value (a decoder's meaning)\n"
          "  --builtin-ranges   the decoder's default intra ranges and one inter range code for\n"
          "                     every FAP, as a firmware encoder sends them (values beyond the\n"
          "                     default ranges are clamped)\n"
          "  --inter-range V    with --builtin-ranges (implied): inter range code 1..31\n"
          "  --no-lr            code both sides of a left/right pair (by default a pair equal in a\n"
          "                     whole intra period is coded by its left side: MPEG-4 decoders copy\n"
          "                     it to the right; use this for a decoder without that copy)\n"
          "  --lr-state         for receivers that keep that copy in their state (pepfap's\n"
          "                     decoder): a copied side is not coded again while it stays (by\n"
          "                     default it is, for decoders that copy on output only)\n"
          "  --fixed-intra      intra frames exactly every N frames (by default they are placed\n"
          "                     where they cost least, at most N frames apart)\n"
          "  --all-tables       send all four range tables in every intra frame (without start\n"
          "                     codes a table the decoder already holds is otherwise left out;\n"
          "                     with start codes they are always sent)\n"
          "  --no-start-codes   no plane start codes: frames back to back, unaligned, as the\n"
          "                     reference encoder writes them\n"
          "  --intra-start-codes  plane start codes before intra frames only (a receiver can\n"
          "                     resync only there anyway)\n"
          "  --integrity        CRC-16 per frame (pepfap receivers only, see SPEC.md)\n"
          "  --fps N            frame rate to send (default: the file's, rounded)\n"
          "Values the syntax cannot code are clamped; their count is reported on stderr, as are\n"
          "frames with a value moved by a step to avoid false stuffing or a start-code emulation.\n",
          out);
}

static int write_out(void *ctx, const uint8_t *data, size_t len)
{
    return fwrite(data, 1, len, (FILE *)ctx) == len ? 0 : -1;
}

typedef struct {
    const char *in, *outpath;
    fapenc_opts_t eo;
    pepfap_fba_config_t cfg;
    unsigned long fps; /* 0: the file's */
    int hold;
} encode_opts_t;

/* An option with a number; 1 taken, 0 not one of them, 2 usage error. */
static int encode_number(encode_opts_t *o, const char *a, const char *val)
{
    unsigned long v;
    if (strcmp(a, "--quant") == 0) {
        if (parse_count("pepfap encode", a, val, 0, 31, &v) != 0)
            return 2;
        o->cfg.fap_quant = (uint8_t)v;
    } else if (strcmp(a, "--intra-period") == 0) {
        if (parse_count("pepfap encode", a, val, 0, 65535, &v) != 0)
            return 2;
        o->cfg.intra_period = (uint16_t)v;
    } else if (strcmp(a, "--inter-range") == 0) {
        if (parse_count("pepfap encode", a, val, 1, 31, &v) != 0)
            return 2;
        o->cfg.inter_range = (uint8_t)v;
        o->eo.fitted = 0;
    } else if (strcmp(a, "--fps") == 0) {
        if (parse_count("pepfap encode", a, val, 1, 255, &o->fps) != 0)
            return 2;
    } else if (strcmp(a, "--profile") == 0) {
        if (val && strcmp(val, "intra") == 0)
            o->cfg.profile = PEPFAP_FBA_INTRA_ONLY;
        else if (val && strcmp(val, "inter") == 0)
            o->cfg.profile = PEPFAP_FBA_INTER;
        else {
            fprintf(stderr, "pepfap encode: --profile needs intra or inter\n");
            return 2;
        }
    } else
        return 0;
    return 1;
}

/* A switch; 1 taken, 0 not one of them. */
static int encode_switch(encode_opts_t *o, const char *a)
{
    uint8_t *flags = &o->cfg.flags;
    if (strcmp(a, "--hold") == 0)
        o->hold = 1;
    else if (strcmp(a, "--builtin-ranges") == 0)
        o->eo.fitted = 0;
    else if (strcmp(a, "--all-tables") == 0)
        o->eo.keep = 0;
    else if (strcmp(a, "--no-lr") == 0)
        o->eo.lr = 0;
    else if (strcmp(a, "--lr-state") == 0)
        o->eo.lr_state = 1;
    else if (strcmp(a, "--fixed-intra") == 0)
        o->eo.place = 0;
    else if (strcmp(a, "--no-start-codes") == 0)
        *flags = (uint8_t)(*flags & ~PEPFAP_FBA_START_CODES);
    else if (strcmp(a, "--intra-start-codes") == 0)
        *flags = (uint8_t)(*flags | PEPFAP_FBA_START_CODES | PEPFAP_FBA_SC_INTRA);
    else if (strcmp(a, "--integrity") == 0)
        *flags = (uint8_t)(*flags | PEPFAP_FBA_INTEGRITY);
    else
        return 0;
    return 1;
}

/* The options that exclude each other, and OUT the input. -1 to go on, else 2. */
static int encode_check(const encode_opts_t *o)
{
    uint8_t flags = o->cfg.flags;
    const char *why = NULL;
    if (!o->in || !o->outpath)
        why = "needs IN.fap and -o OUT.fba (try --help)";
    else if ((flags & PEPFAP_FBA_INTEGRITY) && !(flags & PEPFAP_FBA_START_CODES))
        why = "--integrity needs start codes";
    else if ((flags & PEPFAP_FBA_INTEGRITY) && (flags & PEPFAP_FBA_SC_INTRA))
        why = "--integrity needs a start code before every frame";
    else if ((flags & PEPFAP_FBA_SC_INTRA) && !(flags & PEPFAP_FBA_START_CODES))
        why = "--intra-start-codes and --no-start-codes exclude each other";
    if (why) {
        fprintf(stderr, "pepfap encode: %s\n", why);
        return 2;
    }
    if (outfile_is_input(o->outpath, &o->in, 1)) {
        fprintf(stderr, "pepfap encode: the output '%s' is the input (refused; nothing was changed)\n",
                o->outpath);
        return 2;
    }
    return -1;
}

/* The options; -1 to go on, else the exit status. */
static int encode_parse(int argc, char **argv, encode_opts_t *o)
{
    int i, r;
    memset(o, 0, sizeof *o);
    fapenc_opts_default(&o->eo);
    pepfap_fba_config_default(&o->cfg);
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
            o->outpath = val;
            i++;
        } else if ((r = encode_number(o, a, val)) != 0) {
            if (r == 2)
                return 2;
            i++;
        } else if (encode_switch(o, a)) {
            continue;
        } else if (a[0] == '-' && a[1] != '\0') {
            fprintf(stderr, "pepfap encode: unknown option '%s'\n", a);
            return 2;
        } else if (!o->in) {
            o->in = a;
        } else {
            fprintf(stderr, "pepfap encode: more than one input file\n");
            return 2;
        }
    }
    return encode_check(o);
}

/* The counters of the encoder on stderr. */
static void encode_report(const encode_opts_t *o, const fapenc_stats_t *st)
{
    if (st->clamped)
        fprintf(stderr, "pepfap encode: %lu value%s clamped to the coded range%s\n", st->clamped,
                st->clamped == 1 ? "" : "s",
                o->eo.fitted ? " (beyond what the syntax can code at this fap_quant)" : "");
    if (st->nudged)
        fprintf(stderr, "pepfap encode: %lu frame%s with a value moved by a step (SPEC.md 7)\n",
                st->nudged, st->nudged == 1 ? "" : "s");
}

static int encode_run(encode_opts_t *o)
{
    fapenc_stats_t st;
    fapfile_read_opts_t ro;
    fapfile_t file;
    char err[128];
    outfile_t of;
    int status = 0;
    fapfile_read_opts_default(&ro);
    ro.diag = stderr;
    ro.name = strcmp(o->in, "-") == 0 ? "<stdin>" : o->in;
    ro.unflagged = o->hold ? FAPFILE_UNFLAGGED_HOLD : FAPFILE_UNFLAGGED_ZERO;
    ro.clamp = 0; /* every value the syntax can code goes through as it is */
    if (fapfile_load(o->in, &ro, &file) != 0)
        return 1;
    if (o->fps == 0) {
        double r = file.frame_rate + 0.5;
        o->fps = r < 1.0 ? 1ul : r > 255.0 ? 255ul : (unsigned long)r;
    }
    o->cfg.frame_rate = (uint8_t)o->fps;
    o->eo.cfg = o->cfg;
    o->eo.unflagged_zero = !o->hold;
    if (outfile_open(&of, "pepfap encode", o->outpath, &o->in, 1) != 0) {
        fapfile_free(&file);
        return 1;
    }
    if (fapenc_encode(file.frames, file.count, &o->eo, write_out, of.fp, &st, err, sizeof err) != 0) {
        int e = errno;
        if (strcmp(err, "write") == 0) {
            outfile_fail(&of, e); /* the old OUT stays as it was, no partial file */
        } else {
            fprintf(stderr, "pepfap encode: %s\n", err);
            outfile_abort(&of);
        }
        status = 1;
    } else if (outfile_commit(&of) != 0) {
        status = 1;
    }
    encode_report(o, &st);
    fapfile_free(&file);
    return status;
}

int cmd_encode(int argc, char **argv)
{
    encode_opts_t o;
    int r = encode_parse(argc, argv, &o);
    return r >= 0 ? r : encode_run(&o);
}
