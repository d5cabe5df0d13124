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

/* The new and old numbers of one CSV row as text (32 bytes each). */
static void row_values(const char *name, unsigned nfields, char **f, const calib_tables_t *t, const calib_tables_t *old,
                       unsigned row, char *a, char *b, char *oa, char *ob)
{
    if (nfields == 5 && strcmp(name, "pep_keys.csv") == 0) {
        int i = instance(f[0], f[1]);
        num(a, 32, t->t_plus[i], 0);
        num(b, 32, t->t_minus[i], 0);
        num(oa, 32, old->t_plus[i], 0);
        num(ob, 32, old->t_minus[i], 0);
    } else if (nfields == 5) {
        num(a, 32, t->alpha_pos[row], 4);
        num(b, 32, t->alpha_neg[row], 4);
        num(oa, 32, old->alpha_pos[row], 4);
        num(ob, 32, old->alpha_neg[row], 4);
    } else { /* the sign column too: a fit with free coupling signs may turn one */
        num(a, 32, t->cpl_coef[row], 4);
        num(oa, 32, old->cpl_coef[row], 4);
        strcpy(b, t->cpl_sign[row] < 0 ? "-" : "+");
        strcpy(ob, old->cpl_sign[row] < 0 ? "-" : "+");
    }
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
        row_values(name, nfields, f, t, old, row, a, b, oa, ob);
        if (nfields == 5) {
            if (strcmp(a, oa) == 0 && strcmp(b, ob) == 0)
                fprintf(out, "%s,%s,%s,%s,%s,%s\n", f[0], f[1], f[2], a, b, rest);
            else
                fprintf(out, "%s,%s,%s,%s,%s,%s; was %s %s; %s\n", f[0], f[1], f[2], a, b, note, oa, ob, rest);
        } else {
            if (strcmp(a, oa) == 0 && strcmp(b, ob) == 0)
                fprintf(out, "%s,%s,%s,%s,%s\n", f[0], f[1], a, b, rest);
            else
                fprintf(out, "%s,%s,%s,%s,%s; was %s %s; %s\n", f[0], f[1], a, b, note, oa, ob, rest);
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

/* ---- the fidelity bound (calib.h) ----------------------------------------------------------------- */

#define BD_UNITS PEPFAP_NUM_PEPS
#define BD_MAXP 96 /* parts: keys, fixed and free non-key FAPs */

typedef struct {
    unsigned nf;                       /* the PEP-driven FAPs */
    unsigned fap[PEPFAP_NUM_FAPS];
    int idx[PEPFAP_NUM_FAPS + 1];      /* FAP -> index, or -1 */
    double y[PEPFAP_NUM_FAPS], v[PEPFAP_NUM_FAPS]; /* reference; centred */
    int set_of[PEPFAP_NUM_FAPS];       /* index -> the free set holding it, or -1 */
    unsigned np;
    unsigned pu[BD_MAXP], pf[BD_MAXP]; /* part: unit, FAP index */
    int pkind[BD_MAXP];                /* 0 key, 1 fixed alpha, 2 free (capacity |k| in set pset) */
    double pap[BD_MAXP], pan[BD_MAXP]; /* fixed: alpha for k >= 0, k < 0 */
    int pset[BD_MAXP];
    unsigned nset;
    int group[BD_UNITS];               /* units sharing a FAP share a group */
    int opt[BD_UNITS][2];              /* key signs the unit may take */
    unsigned nopt[BD_UNITS];
    int zero_ok[BD_UNITS];
    uint8_t ingroup[BD_UNITS][PEPFAP_NUM_FAPS]; /* group g touches FAP index */
} bd_t;

static unsigned bd_unit(unsigned inst) { return inst < PEPFAP_NUM_PEPS ? inst : inst - PEPFAP_NUM_PEPS; }

static int bd_find(int *g, int u) { return g[u] == u ? u : (g[u] = bd_find(g, g[u])); }

/* The parts of every FAP (keys, fixed and free non-key FAPs), the reference, the groups. */
static void bd_parts(bd_t *b, const calib_tables_t *t, const pepfap_fap_frame_t *ref, unsigned flags)
{
    unsigned i, d, n, k, u;
    double mean = 0.0;
    int set_fap[PEPFAP_NUM_FAPS + 1];
    memset(b, 0, sizeof *b);
    for (n = 0; n <= PEPFAP_NUM_FAPS; n++) {
        b->idx[n] = -1;
        set_fap[n] = -1;
    }
#define BD_ADD_FAP(N)                                                                              \
    do {                                                                                           \
        if (b->idx[N] < 0) {                                                                       \
            b->idx[N] = (int)b->nf;                                                                \
            b->fap[b->nf++] = (N);                                                                 \
        }                                                                                          \
    } while (0)
    for (i = 0; i < CALIB_NUM_INST; i++)
        if (t->key_fap[i]) {
            BD_ADD_FAP(t->key_fap[i]);
            b->pu[b->np] = bd_unit(i);
            b->pf[b->np] = (unsigned)b->idx[t->key_fap[i]];
            b->pkind[b->np++] = 0;
        }
    for (d = 0; d < t->ndep && b->np < BD_MAXP; d++) {
        unsigned f = t->dep_fap[d];
        BD_ADD_FAP(f);
        b->pu[b->np] = bd_unit(t->dep_inst[d]);
        b->pf[b->np] = (unsigned)b->idx[f];
        if (t->dep_fixed[d] && !(flags & CALIB_FREE_FIXED)) {
            b->pkind[b->np] = 1;
            b->pap[b->np] = t->alpha_pos[d];
            b->pan[b->np] = t->alpha_neg[d];
        } else { /* one free alpha per left row and its mirror: one set per left FAP */
            unsigned left = t->dep_mirror_of[d] >= 0 ? t->dep_fap[t->dep_mirror_of[d]] : f;
            if (set_fap[left] < 0)
                set_fap[left] = (int)b->nset++;
            b->pkind[b->np] = 2;
            b->pset[b->np] = set_fap[left];
        }
        b->np++;
    }
#undef BD_ADD_FAP
    for (n = 0; n < b->nf; n++)
        b->set_of[n] = -1;
    for (k = 0; k < b->np; k++)
        if (b->pkind[k] == 2)
            b->set_of[b->pf[k]] = b->pset[k];
    for (n = 0; n < b->nf; n++) {
        b->y[n] = fit_target(ref, b->fap[n]);
        mean += b->y[n];
    }
    mean /= b->nf ? b->nf : 1u;
    for (n = 0; n < b->nf; n++)
        b->v[n] = b->y[n] - mean;
    /* groups: units that share a FAP */
    for (u = 0; u < BD_UNITS; u++)
        b->group[u] = (int)u;
    for (n = 0; n < b->nf; n++) {
        int first = -1;
        for (k = 0; k < b->np; k++)
            if (b->pf[k] == n) {
                if (first < 0)
                    first = (int)b->pu[k];
                else
                    b->group[bd_find(b->group, (int)b->pu[k])] = bd_find(b->group, first);
            }
    }
    for (u = 0; u < BD_UNITS; u++)
        b->group[u] = bd_find(b->group, (int)u);
    for (k = 0; k < b->np; k++)
        b->ingroup[b->group[b->pu[k]]][b->pf[k]] = 1;
}

/* The range of each PEP's value in this row (couplings at any strength in [0, 1]). */
static void bd_range(const calib_tables_t *t, const pepfap_pep_frame_t *row, unsigned flags, double *lo, double *hi)
{
    double user[BD_UNITS];
    unsigned u, k;
    for (u = 0; u < BD_UNITS; u++)
        user[u] = clamp1(row->value[u] / 16384.0);
    for (u = 0; u < BD_UNITS; u++) {
        lo[u] = hi[u] = user[u];
        if (flags & CALIB_FREE_PEPS) {
            lo[u] = -1.0;
            hi[u] = 1.0;
            continue;
        }
        for (k = 0; k < t->ncpl; k++)
            if (t->cpl_sec[k] == u && user[t->cpl_pri[k]] != 0.0) {
                double a = fabs(user[t->cpl_pri[k]]);
                if (flags & CALIB_FREE_CPL_SIGNS) {
                    lo[u] -= a;
                    hi[u] += a;
                } else if (t->cpl_sign[k] * user[t->cpl_pri[k]] > 0.0) {
                    hi[u] += a;
                } else {
                    lo[u] -= a;
                }
            }
    }
}

/* The signs each PEP's key FAP may take in this row, and whether it may stay still. */
static void bd_setup(bd_t *b, const calib_tables_t *t, const pepfap_pep_frame_t *row, const pepfap_fap_frame_t *ref,
                     unsigned flags)
{
    double lo[BD_UNITS], hi[BD_UNITS];
    unsigned u;
    bd_parts(b, t, ref, flags);
    bd_range(t, row, flags, lo, hi);
    for (u = 0; u < BD_UNITS; u++) {
        int32_t flo = -1, fhi = 1;
        unsigned s;
        if (t->key_fap[u])
            (void)pepfap_fap_limits(t->key_fap[u], &flo, &fhi);
        for (s = 0; s < 2; s++) {
            double ext = s == 0 ? t->t_plus[u] : t->t_minus[u];
            int sg, cand[2], nc = 0, j, m;
            if ((s == 0 && !(hi[u] > 0.0)) || (s == 1 && !(lo[u] < 0.0)) || ext == 0.0 || !t->key_fap[u])
                continue;
            sg = ext > 0.0 ? 1 : -1;
            if (flags & CALIB_FREE_KEY_SIGNS) {
                cand[nc++] = 1;
                if (flo < 0)
                    cand[nc++] = -1;
            } else {
                cand[nc++] = sg;
            }
            for (j = 0; j < nc; j++) {
                for (m = 0; m < (int)b->nopt[u]; m++)
                    if (b->opt[u][m] == cand[j])
                        break;
                if (m == (int)b->nopt[u])
                    b->opt[u][b->nopt[u]++] = cand[j];
            }
        }
        b->zero_ok[u] = (flags & CALIB_FREE_PEPS) || (lo[u] <= 0.0 && hi[u] >= 0.0) || b->nopt[u] == 0;
    }
}

/* The cost of the FAPs of group g (all FAPs: g < 0) with the keys k[], free alphas at their
 * best; x (optional) receives the face. */
static double bd_cost(const bd_t *b, int g, double c, const double *k, double *x)
{
    double a[PEPFAP_NUM_FAPS], cap[PEPFAP_NUM_FAPS], sum[PEPFAP_NUM_FAPS], cost = 0.0;
    unsigned cnt[PEPFAP_NUM_FAPS], p, n;
    for (n = 0; n < b->nf; n++) {
        a[n] = cap[n] = sum[n] = 0.0;
        cnt[n] = 0;
    }
    for (p = 0; p < b->np; p++) {
        double kk = k[b->pu[p]];
        if (g >= 0 && b->group[b->pu[p]] != g)
            continue;
        if (b->pkind[p] == 0)
            a[b->pf[p]] += kk;
        else if (b->pkind[p] == 1)
            a[b->pf[p]] += (kk >= 0.0 ? b->pap[p] : b->pan[p]) * kk;
        else
            cap[b->pset[p]] += fabs(kk); /* one row per FAP of the set: divided by their count below */
    }
    for (n = 0; n < b->nf; n++)
        if ((g < 0 || b->ingroup[g][n]) && b->set_of[n] >= 0) {
            sum[b->set_of[n]] += c + b->v[n] - a[n];
            cnt[b->set_of[n]]++;
        }
    for (n = 0; n < b->nf; n++) {
        double xv, w;
        if (g >= 0 && !b->ingroup[g][n])
            continue;
        w = c + b->v[n];
        xv = a[n];
        if (b->set_of[n] >= 0) {
            unsigned s = (unsigned)b->set_of[n];
            double lim = cap[s] / cnt[s], yv = sum[s] / cnt[s];
            xv += yv > lim ? lim : yv < -lim ? -lim : yv;
        }
        cost += (xv - w) * (xv - w);
        if (x)
            x[n] = xv;
    }
    return cost;
}

/* min over m in [0, hi] of bd_cost with k[u] = s m (convex in m: golden section). */
static double bd_line(const bd_t *b, int g, double c, double *k, unsigned u, int s, double hi)
{
    static const double gr = 0.6180339887498949;
    double lo = 0.0, x1, x2, f1, f2, f0, m;
    unsigned it;
    x1 = hi - gr * hi;
    x2 = gr * hi;
    k[u] = s * x1;
    f1 = bd_cost(b, g, c, k, NULL);
    k[u] = s * x2;
    f2 = bd_cost(b, g, c, k, NULL);
    for (it = 0; it < 60; it++) {
        if (f1 <= f2) {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - gr * (hi - lo);
            k[u] = s * x1;
            f1 = bd_cost(b, g, c, k, NULL);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + gr * (hi - lo);
            k[u] = s * x2;
            f2 = bd_cost(b, g, c, k, NULL);
        }
    }
    m = f1 <= f2 ? x1 : x2;
    k[u] = 0.0;
    f0 = bd_cost(b, g, c, k, NULL);
    if (f0 <= fmin(f1, f2))
        return f0;
    k[u] = s * m;
    return fmin(f1, f2);
}

/* min over the keys of group g's PEPs (each sign they may take; coordinate descent when two PEPs
 * share FAPs). k receives the best keys of the group. */
static double bd_group(const bd_t *b, int g, double c, double hi, double *k)
{
    unsigned us[BD_UNITS], nu = 0, u, combo, ncombo = 1, j, it;
    double best = -1.0, kb[BD_UNITS];
    for (u = 0; u < BD_UNITS; u++)
        if (b->group[u] == g) {
            us[nu++] = u;
            ncombo *= b->nopt[u] + 1u;
            k[u] = 0.0;
        }
    memcpy(kb, k, sizeof kb);
    for (combo = 0; combo < ncombo; combo++) {
        unsigned q = combo;
        int s[BD_UNITS];
        double f = 0.0, prev = -1.0;
        for (j = 0; j < nu; j++) {
            unsigned o = q % (b->nopt[us[j]] + 1u);
            q /= b->nopt[us[j]] + 1u;
            s[j] = o == 0 ? 0 : b->opt[us[j]][o - 1];
            k[us[j]] = 0.0;
        }
        if (nu == 2 && s[0] && s[1]) {
            /* two PEPs on shared FAPs: convex in both magnitudes jointly, so a golden section
             * over the first of the best along the second is exact (coordinate descent zigzags) */
            static const double gr = 0.6180339887498949;
            double lo = 0.0, up = hi, x1 = hi - gr * hi, x2 = gr * hi, f1, f2;
            k[us[0]] = s[0] * x1;
            f1 = bd_line(b, g, c, k, us[1], s[1], hi);
            k[us[0]] = s[0] * x2;
            f2 = bd_line(b, g, c, k, us[1], s[1], hi);
            for (it = 0; it < 60; it++) {
                if (f1 <= f2) {
                    up = x2;
                    x2 = x1;
                    f2 = f1;
                    x1 = up - gr * (up - lo);
                    k[us[0]] = s[0] * x1;
                    f1 = bd_line(b, g, c, k, us[1], s[1], hi);
                } else {
                    lo = x1;
                    x1 = x2;
                    f1 = f2;
                    x2 = lo + gr * (up - lo);
                    k[us[0]] = s[0] * x2;
                    f2 = bd_line(b, g, c, k, us[1], s[1], hi);
                }
            }
            k[us[0]] = s[0] * (f1 <= f2 ? x1 : x2);
            f = bd_line(b, g, c, k, us[1], s[1], hi);
            if (bd_line(b, g, c, (k[us[0]] = 0.0, k), us[1], s[1], hi) > f) { /* the edge m1 = 0 */
                k[us[0]] = s[0] * (f1 <= f2 ? x1 : x2);
                f = bd_line(b, g, c, k, us[1], s[1], hi);
            }
        } else {
            for (it = 0; it < 40; it++) {
                for (j = 0; j < nu; j++)
                    if (s[j])
                        f = bd_line(b, g, c, k, us[j], s[j], hi);
                if (it == 0 && nu == 1)
                    break;
                if (prev >= 0.0 && prev - f <= 1e-12 * (1.0 + prev))
                    break;
                prev = f;
            }
        }
        f = bd_cost(b, g, c, k, NULL);
        if (best < 0.0 || f < best) {
            best = f;
            for (j = 0; j < nu; j++)
                kb[us[j]] = k[us[j]];
        }
    }
    for (j = 0; j < nu; j++)
        k[us[j]] = kb[us[j]];
    return best;
}

static double bd_total(const bd_t *b, double c, double *k)
{
    double hi = 1.0, cost = 0.0;
    unsigned n, u;
    for (n = 0; n < b->nf; n++)
        hi = fmax(hi, 4.0 * fabs(c + b->v[n]) + 1.0);
    for (u = 0; u < BD_UNITS; u++)
        if (b->group[u] == (int)u)
            cost += bd_group(b, (int)u, c, hi, k);
    return cost;
}

/* The sign bound: per group, the (agree, disagree) pairs of each sign choice; combined. */
static void bd_signs(const bd_t *b, unsigned *agree, unsigned *both)
{
    static uint8_t reach[PEPFAP_NUM_FAPS + 1][PEPFAP_NUM_FAPS + 1], nxt[PEPFAP_NUM_FAPS + 1][PEPFAP_NUM_FAPS + 1];
    unsigned g, a, d;
    double bestr = -1.0;
    memset(reach, 0, sizeof reach);
    reach[0][0] = 1;
    for (g = 0; g < BD_UNITS; g++) {
        unsigned us[BD_UNITS], nu = 0, u, combo, ncombo = 1, j, n, p;
        if (b->group[g] != (int)g)
            continue;
        for (u = 0; u < BD_UNITS; u++)
            if (b->group[u] == (int)g) {
                us[nu++] = u;
                ncombo *= b->nopt[u] + 1u;
            }
        memset(nxt, 0, sizeof nxt);
        for (combo = 0; combo < ncombo; combo++) {
            unsigned q = combo, ag = 0, di = 0;
            int s[BD_UNITS] = {0}, ok = 1;
            for (j = 0; j < nu; j++) {
                unsigned o = q % (b->nopt[us[j]] + 1u);
                q /= b->nopt[us[j]] + 1u;
                s[us[j]] = o == 0 ? 0 : b->opt[us[j]][o - 1];
                if (o == 0 && !b->zero_ok[us[j]])
                    ok = 0; /* a PEP the row sets keeps moving */
            }
            if (!ok)
                continue;
            for (n = 0; n < b->nf; n++) {
                int fixed = 0, free_part = 0, mixed = 0;
                if (!b->ingroup[g][n] || fabs(b->y[n]) < 5.0)
                    continue;
                for (p = 0; p < b->np; p++) {
                    int sg = s[b->pu[p]], ps;
                    if (b->pf[p] != n || !sg || b->group[b->pu[p]] != (int)g)
                        continue;
                    if (b->pkind[p] == 2) {
                        free_part = 1;
                        continue;
                    }
                    ps = b->pkind[p] == 0 ? sg : ((sg > 0 ? b->pap[p] : -b->pan[p]) > 0.0 ? 1 : -1);
                    if (b->pkind[p] == 1 && (sg > 0 ? b->pap[p] : b->pan[p]) == 0.0)
                        continue;
                    if (fixed && fixed != ps)
                        mixed = 1;
                    fixed = ps;
                }
                if (free_part || mixed)
                    ag++; /* can be matched (optimistic where two PEPs share the FAP) */
                else if (fixed)
                    (fixed > 0) == (b->y[n] > 0.0) ? ag++ : di++;
            }
            for (a = 0; a + ag <= PEPFAP_NUM_FAPS; a++)
                for (d = 0; d + di <= PEPFAP_NUM_FAPS; d++)
                    if (reach[a][d])
                        nxt[a + ag][d + di] = 1;
        }
        memcpy(reach, nxt, sizeof reach);
    }
    *agree = *both = 0;
    for (a = 0; a <= PEPFAP_NUM_FAPS; a++)
        for (d = 0; d <= PEPFAP_NUM_FAPS; d++)
            if (reach[a][d] && a + d) {
                double r = (double)a / (a + d);
                if (r > bestr || (r == bestr && a > *agree)) {
                    bestr = r;
                    *agree = a;
                    *both = a + d;
                }
            }
}

void calib_bound(const calib_tables_t *t, const pepfap_pep_frame_t *row, const pepfap_fap_frame_t *ref,
                 unsigned flags, calib_bound_t *out)
{
    static bd_t b;
    double k[BD_UNITS], v2 = 0.0, span = 0.0, bestc = 0.0, best = -1.0, x[PEPFAP_NUM_FAPS];
    double a, c, x1, x2, f1, f2, sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
    static const double gr = 0.6180339887498949;
    unsigned i, n, ib = 0;
    enum { GRID = 80 };
    memset(out, 0, sizeof *out);
    bd_setup(&b, t, row, ref, flags);
    for (n = 0; n < b.nf; n++) {
        v2 += b.v[n] * b.v[n];
        span = fmax(span, fabs(b.v[n]));
    }
    if (v2 <= 0.0)
        return;
    for (i = 0; i <= GRID; i++) {
        double f;
        c = -span + 2.0 * span * i / GRID;
        f = bd_total(&b, c, k);
        if (best < 0.0 || f < best) {
            best = f;
            bestc = c;
            ib = i;
        }
    }
    a = -span + 2.0 * span * (ib ? ib - 1 : 0) / GRID;
    c = -span + 2.0 * span * (ib < GRID ? ib + 1 : GRID) / GRID;
    x1 = c - gr * (c - a);
    x2 = a + gr * (c - a);
    f1 = bd_total(&b, x1, k);
    f2 = bd_total(&b, x2, k);
    for (i = 0; i < 40; i++) {
        if (f1 <= f2) {
            c = x2;
            x2 = x1;
            f2 = f1;
            x1 = c - gr * (c - a);
            f1 = bd_total(&b, x1, k);
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + gr * (c - a);
            f2 = bd_total(&b, x2, k);
        }
    }
    if (fmin(f1, f2) < best) {
        best = fmin(f1, f2);
        bestc = f1 <= f2 ? x1 : x2;
    }
    best = bd_total(&b, bestc, k);
    out->r = sqrt(fmax(0.0, 1.0 - best / v2));
    (void)bd_cost(&b, -1, bestc, k, x);
    for (n = 0; n < b.nf; n++) {
        double xv = x[n], yv = b.y[n];
        out->face[b.fap[n] - 1] = xv;
        sx += xv;
        sy += yv;
        sxx += xv * xv;
        syy += yv * yv;
        sxy += xv * yv;
        if (fabs(xv) >= 5.0 && fabs(yv) >= 5.0) {
            out->w_both++;
            if ((xv > 0.0) == (yv > 0.0))
                out->w_agree++;
        }
    }
    out->r_witness = pearson(b.nf, sx, sy, sxx, syy, sxy);
    bd_signs(&b, &out->agree, &out->both);
}
