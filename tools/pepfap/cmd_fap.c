/* SPDX-License-Identifier: Zlib */
/* pepfap fap: PEPs (a preset, a blend, single values) -> one FAP frame, as a one-frame ASCII
 * .fap file (ref/spec/fap-files-and-data.md A.3) or, with --table, as a readable table. */
#include <errno.h>
#include <stdio.h>
#include <string.h>

#include "cmds.h"
#include "fapfile.h"
#include "pepargs.h"
#include "outfile.h"
#include "peptrack.h"

/* --track: the frames of a PEP track as a .fap file. */
static int write_track_fap(const char *track, const char *out_path)
{
    fapfile_read_opts_t ro;
    fapfile_t file;
    FILE *out;
    outfile_t of;
    size_t k;
    int r;
    if (outfile_is_input(out_path, &track, 1)) { /* before the track is read */
        fprintf(stderr, "pepfap fap: the output '%s' is the track (refused; nothing was changed)\n", out_path);
        return 2;
    }
    fapfile_read_opts_default(&ro);
    ro.clamp = 0;
    if (fapfile_load(track, &ro, &file) != 0)
        return 1;
    if (strcmp(file.name, "pep_track") != 0 || file.count == 0) {
        fprintf(stderr, "pepfap fap: %s is not a PEP track (its first line is '" PEPTRACK_MAGIC ": fps N')\n",
                track);
        fapfile_free(&file);
        return 1;
    }
    if (outfile_open(&of, "pepfap fap", out_path, &track, 1) != 0) {
        fapfile_free(&file);
        return 1;
    }
    out = of.fp;
    r = fapfile_write_header(out, "pepfap_track", (unsigned)(file.frame_rate + 0.5), file.count);
    for (k = 0; k < file.count && r == 0; k++)
        r = fapfile_write_frame(out, k, &file.frames[k]);
    fapfile_free(&file);
    if (r != 0) {
        outfile_fail(&of, errno); /* no word for EPIPE */
        return 1;
    }
    return outfile_commit(&of) == 0 ? 0 : 1;
}

static void usage(FILE *out)
{
    fputs("usage: pepfap fap [--preset NAME[@I] | --blend A:B:W[@I]] [--pep ID=VALUE]...\n"
          "                  [--no-symmetry] [--no-coupling] [--table] [-o FILE]\n"
          "       pepfap fap --track TRACK.pep [-o FILE]\n\n"
          "Prints the FAP frame of the given PEPs as a one-frame .fap file (25 fps) on stdout;\n"
          "with --track, every frame of a PEP track (pepfap fit writes them) as a .fap file.\n\n"
          "options:\n",
          out);
    pepargs_usage(out);
    fputs("  --track FILE          a PEP track ('-' = stdin): all its frames\n"
          "  --table               a readable table instead: PEP inputs, coupled PEPs, FAPs\n"
          "  -o FILE               write to FILE ('-' = stdout)\n"
          "  -h, --help            this help\n\n"
          "examples:\n"
          "  pepfap fap --preset joy --table\n"
          "  pepfap fap --preset surprise@0.5 -o surprise.fap\n"
          "  pepfap fap --pep 2.1R=-1 --table          (a wink of the right eye)\n",
          out);
}

static double q(pepfap_q14_t v)
{
    return v / 16384.0;
}

static void print_table(FILE *out, const pepargs_t *a, const pepfap_pep_frame_t *coupled,
                        const pepfap_fap_frame_t *f)
{
    unsigned i, n;
    fprintf(out, "# pepfap fap: %s; symmetry %s, coupling %s\n", a->source,
            (a->options & PEPFAP_SYMMETRY) ? "on" : "off", (a->options & PEPFAP_COUPLING) ? "on" : "off");
    fputs("\nPEP   input(L)  input(R)  coupled(L) coupled(R)  meaning\n", out);
    for (i = 0; i < PEPFAP_NUM_PEPS; i++) {
        int sided = i < PEPFAP_NUM_SIDED_PEPS;
        pepfap_q14_t in_r = sided ? ((a->options & PEPFAP_SYMMETRY) ? a->pep.value[i] : a->pep.right[i]) : 0;
        fprintf(out, "%-4s  %8.4f  ", pepfap_pep_label((pepfap_pep_id_t)i), q(a->pep.value[i]));
        if (sided)
            fprintf(out, "%8.4f  ", q(in_r));
        else
            fputs("       -  ", out);
        fprintf(out, "%9.4f  ", q(coupled->value[i]));
        if (sided)
            fprintf(out, "%9.4f  ", q(coupled->right[i]));
        else
            fputs("        -  ", out);
        fprintf(out, "%s%s\n", pepfap_pep_meaning((pepfap_pep_id_t)i),
                coupled->value[i] != a->pep.value[i] || (sided && coupled->right[i] != in_r) ? "  [coupled]" : "");
    }
    fputs("\nFAP  name                     value  unit   positive direction\n", out);
    for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
        pepfap_fap_info_t info;
        if (!pepfap_fap_is_set(f, n) || pepfap_fap_info(n, &info) != PEPFAP_OK)
            continue;
        fprintf(out, "F%-3u %-22s %7ld  %-5s  %s\n", n, pepfap_fap_name(n), (long)f->value[n - 1],
                pepfap_unit_name((pepfap_unit_t)info.unit), pepfap_fap_direction(n));
    }
}

int cmd_fap(int argc, char **argv)
{
    pepargs_t a;
    pepfap_pep_frame_t coupled;
    pepfap_fap_frame_t frame;
    const char *out_path = "-", *track = NULL;
    int table = 0, i, r;
    FILE *out;
    outfile_t of;

    pepargs_init(&a);
    for (i = 1; i < argc; i++) {
        if (strcmp(argv[i], "-h") == 0 || strcmp(argv[i], "--help") == 0) {
            usage(stdout);
            return 0;
        }
        r = pepargs_parse(&a, argc, argv, &i, "fap");
        if (r < 0)
            return 2;
        if (r > 0)
            continue;
        if (strcmp(argv[i], "--table") == 0) {
            table = 1;
        } else if (strcmp(argv[i], "--track") == 0) {
            if (i + 1 >= argc) {
                fprintf(stderr, "pepfap fap: --track needs a file name\n");
                return 2;
            }
            track = argv[++i];
        } else if (strcmp(argv[i], "-o") == 0) {
            if (i + 1 >= argc) {
                fprintf(stderr, "pepfap fap: -o needs a file name\n");
                return 2;
            }
            out_path = argv[++i];
        } else {
            fprintf(stderr, "pepfap fap: unknown argument '%s' (try 'pepfap fap --help')\n", argv[i]);
            return 2;
        }
    }
    if (track) {
        if (table || a.nset || a.have_base) {
            fprintf(stderr, "pepfap fap: --track takes no PEP options and no --table\n");
            return 2;
        }
        return write_track_fap(track, out_path);
    }
    if (pepargs_finish(&a, "fap") != 0)
        return 2;
    if (pepfap_pep_couple(&a.pep, a.options, &coupled) < 0 || pep_to_fap(&a.pep, a.options, &frame) < 0) {
        fprintf(stderr, "pepfap fap: conversion failed\n");
        return 1;
    }

    if (outfile_open(&of, "pepfap fap", out_path, NULL, 0) != 0)
        return 1;
    out = of.fp;
    if (table) {
        print_table(out, &a, &coupled, &frame);
        r = 0;
    } else {
        r = fapfile_write_header(out, "pepfap", 25, 1);
        if (r == 0)
            r = fapfile_write_frame(out, 0, &frame);
    }
    if (r != 0) {
        outfile_fail(&of, errno); /* no word for EPIPE */
        return 1;
    }
    return outfile_commit(&of) == 0 ? 0 : 1;
}
