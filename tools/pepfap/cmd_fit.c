/* SPDX-License-Identifier: Zlib */
/* pepfap fit: any FAP animation (.fap, FBA stream, PEP track) -> a PEP track, with the
 * reconstruction error per frame and per FAP (fit.h says what "closest" means). */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "cmds.h"
#include "fit.h"
#include "frames_in.h"
#include "outfile.h"
#include "peptrack.h"

#define CMD "pepfap fit"

static void usage(FILE *out)
{
    fputs("usage: pepfap fit IN.fap|IN.fba|IN.pep|- [-o OUT.pep|-] [--smooth S] [--hold] [--quiet]\n"
          "\n"
          "Fits every frame of IN with the PEPs (both sides, in [-1, 1], before coupling) whose\n"
          "pep_to_fap() output is closest to it: least squares over the 40 PEP-driven FAPs, each\n"
          "FAP weighted by the length its unit moves a point of the reference face, so that eyes\n"
          "and lips count alike (tools/pepfap/fit.h). Writes a PEP track (one 'frame' line per\n"
          "frame; encode, render, servo and the serial demo play it) and reports the error per\n"
          "frame and per FAP, in FAP units and in % of the FAP's range; FAPs no PEP drives are\n"
          "reported as residual.\n"
          "\n"
          "  -o FILE     the track (default: stdout; the report then goes to stderr)\n"
          "  --smooth S  temporal smoothing: adds S * (p - p_previous)^2 per PEP value to the cost,\n"
          "              in face units^2 (0 = off, the default; 1e4 is gentle, 1e6 strong)\n"
          "  --hold      .fap input: an unflagged FAP keeps its previous value (default: it is 0,\n"
          "              as Xface plays it)\n"
          "  --quiet     no per-frame lines\n"
          "\n"
          "Exit status: 0 done, 1 failed (input, output), 2 usage.\n",
          out);
}

typedef struct {
    double sum_abs, max_abs, sum_val, max_val;
    unsigned long n;
} fap_stat_t;

static int write_track(const char *path, const char *in, const char *source, unsigned fps,
                       const pepfap_pep_frame_t *peps, size_t count)
{
    outfile_t of;
    size_t k;
    int bad = 0;
    if (outfile_open(&of, CMD, path, &in, 1) != 0)
        return -1;
    bad |= peptrack_write_header(of.fp, fps, source);
    for (k = 0; k < count && !bad; k++)
        bad |= peptrack_write_frame(of.fp, &peps[k]);
    if (bad) {
        outfile_fail(&of, errno); /* no word for EPIPE */
        return -1;
    }
    return outfile_commit(&of);
}

typedef struct {
    const char *in, *outpath;
    fit_opts_t fo;
    int quiet, hold;
} fit_cli_t;

/* The options; -1 to go on, else the exit status. */
static int fit_parse(int argc, char **argv, fit_cli_t *o)
{
    int i;
    memset(o, 0, sizeof *o);
    o->outpath = "-";
    fit_opts_default(&o->fo);
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage(stdout);
            return 0;
        } else if (strcmp(a, "-o") == 0 && i + 1 < argc) {
            o->outpath = argv[++i];
        } else if (strcmp(a, "--smooth") == 0 && i + 1 < argc) {
            char *end;
            errno = 0;
            o->fo.smooth = strtod(argv[++i], &end);
            if (errno || *end || end == argv[i] || !(o->fo.smooth >= 0.0) || o->fo.smooth > 1e12) {
                fprintf(stderr, CMD ": --smooth wants a number in [0, 1e12], not '%s'\n", argv[i]);
                return 2;
            }
        } else if (strcmp(a, "--hold") == 0) {
            o->hold = 1;
        } else if (strcmp(a, "--quiet") == 0) {
            o->quiet = 1;
        } else if (a[0] == '-' && a[1] != '\0') {
            fprintf(stderr, CMD ": unknown option '%s' (try --help)\n", a);
            return 2;
        } else if (!o->in) {
            o->in = a;
        } else {
            fprintf(stderr, CMD ": one input only ('%s' and '%s')\n", o->in, a);
            return 2;
        }
    }
    if (!o->in) {
        usage(stderr);
        return 2;
    }
    if (outfile_is_input(o->outpath, (const char *const *)&o->in, 1)) {
        fprintf(stderr, CMD ": the output '%s' is the input\n", o->outpath);
        return 2;
    }
    return -1;
}

/* The errors of one fitted frame into st; the worst FAP (0: none) and its error. */
static unsigned fit_errors(const fit_model_t *model, const pepfap_fap_frame_t *t, const pepfap_fap_frame_t *recon,
                           fap_stat_t *st, double *worst)
{
    unsigned n, worst_n = 0;
    *worst = 0.0;
    for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
        double tv = fit_target(t, n), d;
        fap_stat_t *s = &st[n - 1];
        if (!model->driven[n - 1]) {
            if (tv != 0.0) {
                s->sum_val += fabs(tv);
                if (fabs(tv) > s->max_val)
                    s->max_val = fabs(tv);
                s->n++;
            }
            continue;
        }
        d = fabs((double)recon->value[n - 1] - tv);
        s->sum_abs += d;
        s->n++;
        if (d > s->max_abs)
            s->max_abs = d;
        if (d > *worst) {
            *worst = d;
            worst_n = n;
        }
    }
    return worst_n;
}

/* Fits every frame (a line each unless quiet). The sweeps used, or -1 after a message. */
static long fit_all(const fit_cli_t *o, const fit_model_t *model, const fapfile_t *file, pepfap_pep_frame_t *peps,
                    fap_stat_t *st, FILE *rep)
{
    const fit_opts_t *fo = &o->fo;
    long sweeps = 0;
    size_t k;
    for (k = 0; k < file->count; k++) {
        const pepfap_fap_frame_t *t = &file->frames[k];
        pepfap_fap_frame_t recon;
        char name[16];
        double worst;
        unsigned worst_n;
        int s = fit_frame(model, fo, t, k ? &peps[k - 1] : NULL, (k && fo->smooth > 0.0) ? &peps[k - 1] : NULL,
                          &peps[k], &recon);
        if (s < 0) {
            fprintf(stderr, CMD ": frame %zu: pep_to_fap failed\n", k);
            return -1;
        }
        sweeps += s;
        worst_n = fit_errors(model, t, &recon, st, &worst);
        if (!o->quiet)
            fprintf(rep, "%5zu  %19.3f  %7.0f  %6s  %6d\n", k, sqrt(fit_error2(model, t, &recon) / model->num_driven),
                    worst, worst_n ? (snprintf(name, sizeof name, "F%u", worst_n), name) : "-", s);
    }
    return sweeps;
}

/* The table per FAP, the residual of the FAPs no PEP drives, the mean error. */
static void fit_report(const fit_model_t *model, const fap_stat_t *st, FILE *rep)
{
    double total_abs = 0.0, total_pct = 0.0;
    unsigned long total_n = 0;
    unsigned n;
    int any = 0;
    fprintf(rep, "\nper FAP (PEP-driven): mean and max |error| in FAP units and in %% of the FAP's range\n");
    fprintf(rep, "  FAP  name                        unit    mean     max  mean%%   max%%\n");
    for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
        int32_t lo, hi;
        pepfap_fap_info_t info;
        double range, mean;
        if (!model->driven[n - 1] || st[n - 1].n == 0 || pepfap_fap_limits(n, &lo, &hi) < 0 ||
            pepfap_fap_info(n, &info) < 0)
            continue;
        range = (double)hi - (double)lo;
        mean = st[n - 1].sum_abs / (double)st[n - 1].n;
        total_abs += st[n - 1].sum_abs;
        total_pct += st[n - 1].sum_abs * 100.0 / range;
        total_n += st[n - 1].n;
        fprintf(rep, "  %3u  %-26s  %-5s %7.1f %7.0f %6.2f %6.2f\n", n, pepfap_fap_name(n),
                pepfap_unit_name((pepfap_unit_t)info.unit), mean, st[n - 1].max_abs, mean * 100.0 / range,
                st[n - 1].max_abs * 100.0 / range);
    }
    for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
        if (model->driven[n - 1] || st[n - 1].n == 0)
            continue;
        if (!any)
            fprintf(rep, "residual (FAPs no PEP drives, left as they are): mean and max |value| where non-zero\n");
        any = 1;
        fprintf(rep, "  %3u  %-26s  %7.1f %7.0f  (%lu frames)\n", n, pepfap_fap_name(n),
                st[n - 1].sum_val / (double)st[n - 1].n, st[n - 1].max_val, st[n - 1].n);
    }
    fprintf(rep, "mean reconstruction error over the PEP-driven FAPs: %.2f FAP units (%.3f %% of the range)\n",
            total_n ? total_abs / (double)total_n : 0.0, total_n ? total_pct / (double)total_n : 0.0);
}

static int fit_run(const fit_cli_t *o)
{
    static fap_stat_t st[PEPFAP_NUM_FAPS];
    frames_in_opts_t io;
    fit_model_t model;
    fapfile_t file;
    pepfap_pep_frame_t *peps;
    FILE *rep = strcmp(o->outpath, "-") == 0 ? stderr : stdout;
    unsigned fps;
    long sweeps;
    double secs;
    clock_t t0;
    char source[400];
    int rc = 1;
    memset(&io, 0, sizeof io);
    io.hold = o->hold;
    io.diag = stderr;
    io.cmd = CMD;
    if (frames_in_load(o->in, &io, &file) != 0)
        return 1;
    if (!(peps = calloc(file.count, sizeof *peps))) {
        fprintf(stderr, CMD ": out of memory\n");
        fapfile_free(&file);
        return 1;
    }
    fit_model_init(&model);
    memset(st, 0, sizeof st);
    fps = file.frame_rate >= 1.0 && file.frame_rate <= 255.0 ? (unsigned)lround(file.frame_rate) : 25u;
    fprintf(rep, "%s: %zu frames%s, %u PEP-driven FAPs, smoothing %g\n", o->in, file.count,
            io.dropped ? " (frames dropped by the decoder are not in them)" : "", model.num_driven, o->fo.smooth);
    if (!o->quiet)
        fprintf(rep, "frame  rms_err(face units)  max_err  at FAP  sweeps\n");
    t0 = clock();
    if ((sweeps = fit_all(o, &model, &file, peps, st, rep)) >= 0) {
        secs = (double)(clock() - t0) / CLOCKS_PER_SEC;
        fit_report(&model, st, rep);
        fprintf(rep, "fit time: %.3f s, %.2f ms per frame (%.1f coordinate sweeps per frame)\n", secs,
                file.count ? 1000.0 * secs / (double)file.count : 0.0,
                file.count ? (double)sweeps / (double)file.count : 0.0);
        snprintf(source, sizeof source, "fitted by pepfap fit from %s (%zu frames, smoothing %g)",
                 strcmp(o->in, "-") == 0 ? "<stdin>" : o->in, file.count, o->fo.smooth);
        rc = write_track(o->outpath, o->in, source, fps, peps, file.count) != 0;
    }
    free(peps);
    fapfile_free(&file);
    return rc;
}

int cmd_fit(int argc, char **argv)
{
    fit_cli_t o;
    int r = fit_parse(argc, argv, &o);
    return r >= 0 ? r : fit_run(&o);
}
