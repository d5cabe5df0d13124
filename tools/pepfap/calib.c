/* SPDX-License-Identifier: Zlib */
/* The converter's coefficients as data: see calib.h. */
#include "calib.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fit.h"

/* "R.K" (1.1 .. 4.2) -> PEP id 0..11, or -1. */
static int pep_id(const char *s)
{
    static const unsigned first[4] = {0, 3, 6, 10}, count[4] = {3, 3, 4, 2};
    unsigned r, k;
    if (strlen(s) != 3 || s[1] != '.' || s[0] < '1' || s[0] > '4' || s[2] < '1')
        return -1;
    r = (unsigned)(s[0] - '1');
    k = (unsigned)(s[2] - '0');
    return k <= count[r] ? (int)(first[r] + k - 1) : -1;
}

/* PEP id and side field -> instance (0..11 left/single, 12..17 right), or -1. */
static int instance(const char *pep, const char *side)
{
    int id = pep_id(pep);
    if (id < 0)
        return -1;
    if (id < PEPFAP_NUM_SIDED_PEPS && strcmp(side, "R") == 0)
        return PEPFAP_NUM_PEPS + id;
    if ((id < PEPFAP_NUM_SIDED_PEPS && strcmp(side, "L") == 0) || (id >= PEPFAP_NUM_SIDED_PEPS && strcmp(side, "-") == 0))
        return id;
    return -1;
}

/* Splits a CSV row into its first n fields (in place) and the rest (the source column). */
static int split(char *line, char **f, unsigned n, char **rest)
{
    unsigned i;
    char *p = line;
    for (i = 0; i < n; i++) {
        char *c = strchr(p, ',');
        if (!c)
            return -1;
        *c = '\0';
        f[i] = p;
        p = c + 1;
    }
    *rest = p;
    return 0;
}

typedef int (*row_fn)(calib_tables_t *t, char **f, const char *file, unsigned line, FILE *diag);

static int read_csv(const char *dir, const char *name, unsigned nfields, row_fn fn, calib_tables_t *t, FILE *diag)
{
    char path[1024], line[CALIB_LINE];
    FILE *in;
    unsigned ln = 0;
    int header = 1, rc = 0;
    snprintf(path, sizeof path, "%s/%s", dir, name);
    in = fopen(path, "r");
    if (!in) {
        if (diag)
            fprintf(diag, "%s: cannot open: %s\n", path, strerror(errno));
        return -1;
    }
    while (rc == 0 && fgets(line, sizeof line, in)) {
        char *f[8], *rest;
        size_t n = strlen(line);
        ln++;
        while (n && (line[n - 1] == '\n' || line[n - 1] == '\r'))
            line[--n] = '\0';
        if (n == 0 || line[0] == '#')
            continue;
        if (header) {
            header = 0;
            continue;
        }
        if (split(line, f, nfields, &rest) != 0) {
            if (diag)
                fprintf(diag, "%s:%u: expected %u fields and a source\n", path, ln, nfields);
            rc = -1;
            break;
        }
        rc = fn(t, f, path, ln, diag);
    }
    fclose(in);
    return rc;
}

static int key_row(calib_tables_t *t, char **f, const char *file, unsigned line, FILE *diag)
{
    int i = instance(f[0], f[1]);
    if (i < 0) {
        if (diag)
            fprintf(diag, "%s:%u: unknown PEP instance %s %s\n", file, line, f[0], f[1]);
        return -1;
    }
    t->key_fap[i] = (unsigned)atoi(f[2]);
    t->t_plus[i] = atof(f[3]);
    t->t_minus[i] = atof(f[4]);
    t->mirror_of[i] = i >= PEPFAP_NUM_PEPS ? i - PEPFAP_NUM_PEPS : -1;
    return 0;
}

static int dep_row(calib_tables_t *t, char **f, const char *file, unsigned line, FILE *diag)
{
    int i = instance(f[0], f[1]);
    unsigned d = t->ndep, k, nth = 0;
    if (i < 0 || d >= CALIB_MAX_DEPS) {
        if (diag)
            fprintf(diag, "%s:%u: unknown PEP instance %s %s (or too many rows)\n", file, line, f[0], f[1]);
        return -1;
    }
    t->dep_inst[d] = (unsigned)i;
    t->dep_fap[d] = (unsigned)atoi(f[2]);
    t->alpha_pos[d] = atof(f[3]);
    t->alpha_neg[d] = atof(f[4]);
    t->dep_fixed[d] = strcmp(f[0], "1.3") == 0; /* paper 4.5: 0.9008 and 0.7584 */
    t->dep_mirror_of[d] = -1;
    if (i >= PEPFAP_NUM_PEPS) { /* the nth right row of a PEP mirrors its nth left row */
        for (k = 0; k < d; k++)
            if (t->dep_inst[k] == (unsigned)i)
                nth++;
        for (k = 0; k < d; k++)
            if (t->dep_inst[k] == (unsigned)(i - PEPFAP_NUM_PEPS) && nth-- == 0) {
                t->dep_mirror_of[d] = (int)k;
                break;
            }
    }
    t->ndep++;
    return 0;
}

static int cpl_row(calib_tables_t *t, char **f, const char *file, unsigned line, FILE *diag)
{
    int p = pep_id(f[0]), s = pep_id(f[1]);
    unsigned c = t->ncpl;
    if (p < 0 || s < 0 || c >= CALIB_MAX_CPL || (strcmp(f[3], "+") != 0 && strcmp(f[3], "-") != 0)) {
        if (diag)
            fprintf(diag, "%s:%u: bad coupling row\n", file, line);
        return -1;
    }
    t->cpl_pri[c] = (unsigned)p;
    t->cpl_sec[c] = (unsigned)s;
    t->cpl_coef[c] = atof(f[2]);
    t->cpl_sign[c] = f[3][0] == '-' ? -1 : 1;
    t->ncpl++;
    return 0;
}

int calib_read(const char *dir, calib_tables_t *t, FILE *diag)
{
    memset(t, 0, sizeof *t);
    if (read_csv(dir, "pep_keys.csv", 5, key_row, t, diag) != 0 ||
        read_csv(dir, "pep_alphas.csv", 5, dep_row, t, diag) != 0 ||
        read_csv(dir, "coupling.csv", 4, cpl_row, t, diag) != 0)
        return -1;
    return 0;
}

static double clamp1(double v) { return v > 1.0 ? 1.0 : v < -1.0 ? -1.0 : v; }

void calib_eval(const calib_tables_t *t, const pepfap_pep_frame_t *pep, unsigned options, double fap[PEPFAP_NUM_FAPS])
{
    double user[CALIB_NUM_INST], p[CALIB_NUM_INST];
    unsigned i, c, d, n;
    for (i = 0; i < PEPFAP_NUM_PEPS; i++)
        user[i] = clamp1(pep->value[i] / 16384.0);
    for (i = 0; i < PEPFAP_NUM_SIDED_PEPS; i++)
        user[PEPFAP_NUM_PEPS + i] = (options & PEPFAP_SYMMETRY) ? user[i] : clamp1(pep->right[i] / 16384.0);
    memcpy(p, user, sizeof p);
    if (options & PEPFAP_COUPLING) {
        for (c = 0; c < t->ncpl; c++) {
            unsigned sides = t->cpl_pri[c] < PEPFAP_NUM_SIDED_PEPS ? 2u : 1u, s;
            for (s = 0; s < sides; s++) {
                unsigned off = s ? PEPFAP_NUM_PEPS : 0u;
                p[t->cpl_sec[c] + off] += t->cpl_sign[c] * t->cpl_coef[c] * user[t->cpl_pri[c] + off];
            }
        }
        for (i = 0; i < CALIB_NUM_INST; i++)
            p[i] = clamp1(p[i]);
    }
    for (n = 0; n < PEPFAP_NUM_FAPS; n++)
        fap[n] = 0.0;
    for (i = 0; i < CALIB_NUM_INST; i++) {
        double key = p[i] >= 0.0 ? p[i] * t->t_plus[i] : -p[i] * t->t_minus[i];
        if (!t->key_fap[i])
            continue;
        fap[t->key_fap[i] - 1] += key;
        for (d = 0; d < t->ndep; d++)
            if (t->dep_inst[d] == i)
                fap[t->dep_fap[d] - 1] += (key >= 0.0 ? t->alpha_pos[d] : t->alpha_neg[d]) * key;
    }
    {
        static int32_t lo[PEPFAP_NUM_FAPS], hi[PEPFAP_NUM_FAPS];
        static int have_limits;
        if (!have_limits) { /* the FAP table is const: read its limits once */
            for (n = 3; n <= PEPFAP_NUM_FAPS; n++)
                if (pepfap_fap_limits(n, &lo[n - 1], &hi[n - 1]) != PEPFAP_OK)
                    lo[n - 1] = hi[n - 1] = 0;
            have_limits = 1;
        }
        for (n = 3; n <= PEPFAP_NUM_FAPS; n++)
            fap[n - 1] = fap[n - 1] < lo[n - 1] ? lo[n - 1] : fap[n - 1] > hi[n - 1] ? hi[n - 1] : fap[n - 1];
    }
}

/* Shortest decimal text of v with at most `dec` decimals. */
static void num(char *buf, size_t cap, double v, int dec)
{
    size_t n;
    if (dec == 0) {
        snprintf(buf, cap, "%ld", lround(v));
        return;
    }
    snprintf(buf, cap, "%.*f", dec, v);
    if (strchr(buf, '.')) {
        n = strlen(buf);
        while (n && buf[n - 1] == '0')
            buf[--n] = '\0';
        if (n && buf[n - 1] == '.')
            buf[--n] = '\0';
    }
    if (strcmp(buf, "-0") == 0)
        strcpy(buf, "0");
}

static int rewrite(const char *in_dir, const char *out_dir, const char *name, unsigned nfields, const calib_tables_t *t,
                   const calib_tables_t *old, const char *note, FILE *diag)
{
    char ipath[1024], opath[1024], tpath[1100], line[CALIB_LINE];
    FILE *in, *out;
    int header = 1, rc = 0;
    unsigned row = 0;
    snprintf(ipath, sizeof ipath, "%s/%s", in_dir, name);
    snprintf(opath, sizeof opath, "%s/%s", out_dir, name);
    snprintf(tpath, sizeof tpath, "%s.tmp", opath);
    in = fopen(ipath, "r");
    if (!in) {
        if (diag)
            fprintf(diag, "%s: cannot open: %s\n", ipath, strerror(errno));
        return -1;
    }
    out = fopen(tpath, "w");
    if (!out) {
        if (diag)
            fprintf(diag, "%s: cannot write: %s\n", opath, strerror(errno));
        fclose(in);
        return -1;
    }
    while (fgets(line, sizeof line, in)) {
        char copy[CALIB_LINE], *f[8], *rest, a[32], b[32], oa[32], ob[32];
        size_t n = strlen(line);
        while (n && (line[n - 1] == '\n' || line[n - 1] == '\r'))
            line[--n] = '\0';
        if (n == 0 || line[0] == '#' || header) {
            if (n && line[0] != '#')
                header = 0;
            fprintf(out, "%s\n", line);
            continue;
        }
        strcpy(copy, line);
        if (split(copy, f, nfields, &rest) != 0) {
            rc = -1;
            break;
        }
        if (nfields == 5 && strcmp(name, "pep_keys.csv") == 0) {
            int i = instance(f[0], f[1]);
            num(a, sizeof a, t->t_plus[i], 0);
            num(b, sizeof b, t->t_minus[i], 0);
            num(oa, sizeof oa, old->t_plus[i], 0);
            num(ob, sizeof ob, old->t_minus[i], 0);
        } else if (nfields == 5) {
            num(a, sizeof a, t->alpha_pos[row], 4);
            num(b, sizeof b, t->alpha_neg[row], 4);
            num(oa, sizeof oa, old->alpha_pos[row], 4);
            num(ob, sizeof ob, old->alpha_neg[row], 4);
        } else {
            num(a, sizeof a, t->cpl_coef[row], 4);
            num(oa, sizeof oa, old->cpl_coef[row], 4);
            b[0] = ob[0] = '\0';
        }
        if (nfields == 5) {
            if (strcmp(a, oa) == 0 && strcmp(b, ob) == 0)
                fprintf(out, "%s,%s,%s,%s,%s,%s\n", f[0], f[1], f[2], a, b, rest);
            else
                fprintf(out, "%s,%s,%s,%s,%s,%s; was %s %s; %s\n", f[0], f[1], f[2], a, b, note, oa, ob, rest);
        } else {
            if (strcmp(a, oa) == 0)
                fprintf(out, "%s,%s,%s,%s,%s\n", f[0], f[1], a, f[3], rest);
            else
                fprintf(out, "%s,%s,%s,%s,%s; was %s; %s\n", f[0], f[1], a, f[3], note, oa, rest);
        }
        row++;
    }
    fclose(in);
    /* the output rule (outfile.h): flushed and fsync'ed before the rename, errors named */
    errno = 0;
    if (fflush(out) != 0 || ferror(out) || fsync(fileno(out)) != 0)
        rc = rc ? rc : -2;
    if (fclose(out) != 0 || rc != 0 || rename(tpath, opath) != 0) {
        if (diag)
            fprintf(diag, "%s: write error%s%s\n", opath, errno ? ": " : "", errno ? strerror(errno) : "");
        remove(tpath);
        return -1;
    }
    return 0;
}

int calib_write(const char *in_dir, const char *out_dir, const calib_tables_t *t, const calib_tables_t *old,
                const char *note, FILE *diag)
{
    if (rewrite(in_dir, out_dir, "pep_keys.csv", 5, t, old, note, diag) != 0 ||
        rewrite(in_dir, out_dir, "pep_alphas.csv", 5, t, old, note, diag) != 0 ||
        rewrite(in_dir, out_dir, "coupling.csv", 4, t, old, note, diag) != 0)
        return -1;
    return 0;
}

static double pearson(double n, double sx, double sy, double sxx, double syy, double sxy)
{
    double den = sqrt((n * sxx - sx * sx) * (n * syy - sy * sy));
    return den > 0.0 ? (n * sxy - sx * sy) / den : 0.0;
}

void calib_fidelity(const double ours[PEPFAP_NUM_FAPS], const pepfap_fap_frame_t *ref, const uint8_t *recorded,
                    calib_fidelity_t *out)
{
    static fit_model_t m;
    static int have_m;
    double s[2][5] = {{0}};
    unsigned q, n[2] = {0, 0}, k;
    if (!have_m) {
        fit_model_init(&m);
        have_m = 1;
    }
    memset(out, 0, sizeof *out);
    for (q = 3; q <= PEPFAP_NUM_FAPS; q++) {
        double x, y;
        if (!m.driven[q - 1])
            continue;
        x = ours[q - 1];
        y = fit_target(ref, q);
        for (k = 0; k < 2; k++) {
            if (k == 1 && recorded && !recorded[q - 1])
                continue;
            s[k][0] += x;
            s[k][1] += y;
            s[k][2] += x * x;
            s[k][3] += y * y;
            s[k][4] += x * y;
            n[k]++;
        }
        if (fabs(x) >= 5.0 && fabs(y) >= 5.0) {
            out->both++;
            if ((x > 0.0) == (y > 0.0))
                out->agree++;
        }
    }
    out->r = pearson(n[0], s[0][0], s[0][1], s[0][2], s[0][3], s[0][4]);
    out->r_recorded = pearson(n[1], s[1][0], s[1][1], s[1][2], s[1][3], s[1][4]);
}
