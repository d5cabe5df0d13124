/* SPDX-License-Identifier: Zlib */
/* pepfap calibrate: fits the converter's open coefficients to reference frames of named
 * expressions, Table 4's PEPs held as printed (calib.h says what may move);
 * pepfap fidelity: how well the presets agree with the reference frames. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <stdint.h>
#include <string.h>
#include <sys/stat.h>

#include "calib.h"
#include "cmds.h"
#include "fapfile.h"
#include "fit.h"
#include "outfile.h"

#define MAX_REFS 64

typedef struct {
    pepfap_fap_frame_t frame;
    pepfap_expression_id_t expr;
    char name[32];
} ref_t;

static int g_verbose; /* list the FAPs whose signs disagree */
/* FAPs some reference frame flags. One no frame flags was not recorded (the lab targets have no
 * eyeball FAPs at all): a mismatch there says nothing about the coefficients, so it is left out
 * of the fit and of the second r (the first r counts it as 0, as the measure does). */
static uint8_t g_recorded[PEPFAP_NUM_FAPS];

static void mark_recorded(const ref_t *refs, unsigned nrefs)
{
    unsigned k, n;
    memset(g_recorded, 0, sizeof g_recorded);
    for (k = 0; k < nrefs; k++)
        for (n = 3; n <= PEPFAP_NUM_FAPS; n++)
            if (pepfap_fap_is_set(&refs[k].frame, n))
                g_recorded[n - 1] = 1;
}


/* The expression names of a reference file: the '# NAME' comment lines (the lab file's
 * layout), in order, or the --names list. */
static int ref_names(const char *path, const char *list, char names[][32], unsigned max, unsigned *n)
{
    *n = 0;
    if (list) {
        const char *p = list;
        while (*p && *n < max) {
            size_t k = strcspn(p, ",");
            if (k == 0 || k >= 32)
                return -1;
            memcpy(names[*n], p, k);
            names[(*n)++][k] = '\0';
            p += k;
            if (*p == ',')
                p++;
        }
        return 0;
    } else {
        char line[4096];
        FILE *in = fopen(path, "r");
        if (!in)
            return -1;
        while (fgets(line, sizeof line, in) && *n < max) {
            char word[32];
            pepfap_expression_id_t id;
            if (line[0] == '#' && sscanf(line + 1, " %31[a-z_0-9]", word) == 1 && pepfap_expression_find(word, &id) == PEPFAP_OK)
                strcpy(names[(*n)++], word);
        }
        fclose(in);
    }
    return 0;
}

static int load_refs(int nfiles, char **files, const char *names_opt, ref_t *refs, unsigned *nrefs, const char *cmd)
{
    int i;
    *nrefs = 0;
    for (i = 0; i < nfiles; i++) {
        fapfile_read_opts_t ro;
        fapfile_t f;
        char names[MAX_REFS][32];
        unsigned nn, k;
        fapfile_read_opts_default(&ro);
        ro.clamp = 0;
        if (fapfile_load(files[i], &ro, &f) != 0)
            return -1;
        if (ref_names(files[i], names_opt, names, MAX_REFS, &nn) != 0 || nn != f.count) {
            fprintf(stderr, "%s: %s: %zu frames but %u expression names (name them with --names a,b,... or '# name' lines)\n",
                    cmd, files[i], f.count, nn);
            fapfile_free(&f);
            return -1;
        }
        for (k = 0; k < nn && *nrefs < MAX_REFS; k++) {
            ref_t *r = &refs[*nrefs];
            if (pepfap_expression_find(names[k], &r->expr) != PEPFAP_OK) {
                fprintf(stderr, "%s: %s: '%s' is not an expression compiled in\n", cmd, files[i], names[k]);
                fapfile_free(&f);
                return -1;
            }
            r->frame = f.frames[k];
            memcpy(r->name, names[k], sizeof r->name - 1);
            r->name[sizeof r->name - 1] = '\0';
            (*nrefs)++;
        }
        fapfile_free(&f);
    }
    return 0;
}

static void preset_faps(const calib_tables_t *t, pepfap_expression_id_t e, double fap[PEPFAP_NUM_FAPS])
{
    pepfap_pep_frame_t pep;
    if (pepfap_expression_pep(e, PEPFAP_Q14_ONE, &pep) < 0)
        memset(&pep, 0, sizeof pep);
    if (t) {
        calib_eval(t, &pep, PEPFAP_DEFAULT_OPTIONS, fap);
    } else {
        pepfap_fap_frame_t f;
        unsigned n;
        if (pep_to_fap(&pep, PEPFAP_DEFAULT_OPTIONS, &f) < 0)
            pepfap_fap_clear(&f);
        for (n = 0; n < PEPFAP_NUM_FAPS; n++)
            fap[n] = f.value[n];
    }
}

/* --faces FILE: frame k of FILE stands for our face of reference k (e.g. presets re-fitted by
 * pepfap fit and played by pepfap fap --track), instead of the compiled-in preset. */
static const fapfile_t *g_faces;

static void our_face(const calib_tables_t *t, const ref_t *refs, unsigned k, double fap[PEPFAP_NUM_FAPS])
{
    unsigned n;
    if (g_faces && k < g_faces->count) {
        for (n = 0; n < PEPFAP_NUM_FAPS; n++)
            fap[n] = pepfap_fap_is_set(&g_faces->frames[k], n + 1) ? g_faces->frames[k].value[n] : 0.0;
        return;
    }
    preset_faps(t, refs[k].expr, fap);
}

/* The agreement table: per reference, r and signs; totals. Returns the mean r (40 FAPs). */
static double g_last_rec; /* the mean r over the recorded FAPs of the last report() */

static double report(FILE *out, const calib_tables_t *t, const ref_t *refs, unsigned nrefs, double *min_r,
                     double *sign_pct)
{
    unsigned k, both = 0, agree = 0, nr = 0, recorded = 0, n;
    double sum = 0.0, sum_rec = 0.0, min_rec = 2.0;
    for (n = 0; n < PEPFAP_NUM_FAPS; n++)
        recorded += g_recorded[n];
    *min_r = 2.0;
    fprintf(out, "| expression | r, 40 PEP-driven FAPs | r, the %u of them the references record | signs agree (both FAPs move >= 5) |\n"
                 "|---|---|---|---|\n", recorded);
    for (k = 0; k < nrefs; k++) {
        double f[PEPFAP_NUM_FAPS];
        calib_fidelity_t fi;
        if (refs[k].expr == PEPFAP_EXPR_NEUTRAL)
            continue; /* all zero on both sides: no r */
        our_face(t, refs, k, f);
        calib_fidelity(f, &refs[k].frame, g_recorded, &fi);
        fprintf(out, "| %s | %+.2f | %+.2f | %u of %u |", refs[k].name, fi.r, fi.r_recorded, fi.agree, fi.both);
        if (g_verbose) {
            fputs(" opposite:", out);
            for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
                double y = fit_target(&refs[k].frame, n);
                if (fabs(f[n - 1]) >= 5.0 && fabs(y) >= 5.0 && (f[n - 1] > 0.0) != (y > 0.0))
                    fprintf(out, " F%u %.0f/%.0f", n, f[n - 1], y);
            }
        }
        fputc('\n', out);
        sum += fi.r;
        sum_rec += fi.r_recorded;
        nr++;
        both += fi.both;
        agree += fi.agree;
        if (fi.r < *min_r)
            *min_r = fi.r;
        if (fi.r_recorded < min_rec)
            min_rec = fi.r_recorded;
    }
    *sign_pct = both ? 100.0 * agree / both : 0.0;
    g_last_rec = nr ? sum_rec / nr : 0.0;
    fprintf(out, "| **mean** (lowest) | **%+.2f** (%+.2f) | **%+.2f** (%+.2f) | **%u of %u, %.1f %%** |\n",
            nr ? sum / nr : 0.0, *min_r, nr ? sum_rec / nr : 0.0, min_rec, agree, both, *sign_pct);
    return nr ? sum / nr : 0.0;
}

/* ---- the fit --------------------------------------------------------------------------------- */

typedef struct {
    double *v;    /* the parameter */
    double lo, hi;
    double start; /* its value before calibration (the regulariser's anchor) */
    double scale;
    int whole;    /* 1: whole FAP units (an extreme); 0: 4 decimals (an alpha, a coupling) */
} param_t;

static const ref_t *g_refs;
static unsigned g_nrefs;

static double g_reg = 1e-2; /* weight of ((v - start) / scale)^2 per parameter */
static int g_obj_r;        /* --objective r: maximise the mean r (40 FAPs), no preset below +0.6 */
static int g_cpl_free;     /* --free-coupling-signs: eq. 4 gives magnitudes only */
static unsigned g_rounds = 20; /* perturb-and-descend rounds */
static uint32_t g_seed = 2026u; /* --seed: the perturbation generator's start */

/* Mirrors copy left rows to right rows. */
static void sync_mirrors(calib_tables_t *t)
{
    unsigned i, d;
    for (i = 0; i < CALIB_NUM_INST; i++)
        if (t->mirror_of[i] >= 0) {
            t->t_plus[i] = t->t_plus[t->mirror_of[i]];
            t->t_minus[i] = t->t_minus[t->mirror_of[i]];
        }
    for (d = 0; d < t->ndep; d++)
        if (t->dep_mirror_of[d] >= 0) {
            t->alpha_pos[d] = t->alpha_pos[t->dep_mirror_of[d]];
            t->alpha_neg[d] = t->alpha_neg[t->dep_mirror_of[d]];
        }
}

/* Least squares on the raw FAP values over the 40 PEP-driven FAPs, each expression divided by
 * its own reference energy (every expression counts alike, as r does), plus the pull toward the
 * hand-set values that keeps the coefficients no reference constrains where they were. */
static double objective(calib_tables_t *t, const param_t *ps, unsigned np)
{
    static fit_model_t m; /* which FAPs the converter drives: the same for every call */
    static int have_m;
    double c = 0.0;
    unsigned k, n, p;
    if (!have_m) {
        fit_model_init(&m);
        have_m = 1;
    }
    sync_mirrors(t);
    if (g_obj_r) {
        double sum = 0.0, pen = 0.0;
        unsigned nr = 0;
        for (k = 0; k < g_nrefs; k++) {
            double f[PEPFAP_NUM_FAPS];
            calib_fidelity_t fi;
            if (g_refs[k].expr == PEPFAP_EXPR_NEUTRAL)
                continue;
            preset_faps(t, g_refs[k].expr, f);
            calib_fidelity(f, &g_refs[k].frame, NULL, &fi);
            sum += fi.r;
            if (fi.r < 0.6)
                pen += (0.6 - fi.r);
            nr++;
        }
        c = -(nr ? sum / nr : 0.0) + pen;
        for (p = 0; p < np; p++) {
            double d = (*ps[p].v - ps[p].start) / ps[p].scale;
            c += g_reg * d * d;
        }
        return c;
    }
    for (k = 0; k < g_nrefs; k++) {
        double f[PEPFAP_NUM_FAPS], e = 0.0, norm = 1.0;
        if (g_refs[k].expr == PEPFAP_EXPR_NEUTRAL)
            continue;
        preset_faps(t, g_refs[k].expr, f);
        for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
            double y, d;
            if (!m.driven[n - 1] || !g_recorded[n - 1])
                continue;
            y = fit_target(&g_refs[k].frame, n);
            d = f[n - 1] - y;
            e += d * d;
            norm += y * y;
        }
        c += e / norm;
    }
    for (p = 0; p < np; p++) {
        double d = (*ps[p].v - ps[p].start) / ps[p].scale;
        c += g_reg * d * d;
    }
    return c;
}

static void golden(calib_tables_t *t, const param_t *ps, unsigned np, unsigned i)
{
    static const double g = 0.6180339887498949;
    double a = ps[i].lo, b = ps[i].hi, x1, x2, c1, c2, best, keep = *ps[i].v, bc;
    unsigned it;
    bc = objective(t, ps, np);
    best = keep;
    x1 = b - g * (b - a);
    x2 = a + g * (b - a);
    *ps[i].v = x1;
    c1 = objective(t, ps, np);
    *ps[i].v = x2;
    c2 = objective(t, ps, np);
    for (it = 0; it < 28; it++) { /* 0.618^28: 1.5e-6 of the box */
        if (c1 <= c2) {
            b = x2;
            x2 = x1;
            c2 = c1;
            x1 = b - g * (b - a);
            *ps[i].v = x1;
            c1 = objective(t, ps, np);
        } else {
            a = x1;
            x1 = x2;
            c1 = c2;
            x2 = a + g * (b - a);
            *ps[i].v = x2;
            c2 = objective(t, ps, np);
        }
    }
    *ps[i].v = c1 <= c2 ? x1 : x2;
    if (fmin(c1, c2) >= bc)
        *ps[i].v = best;
}

/* Coordinate descent until a sweep gains nothing; returns the sweeps. */
static unsigned descend(calib_tables_t *t, const param_t *ps, unsigned np, unsigned max_sweeps)
{
    double prev = objective(t, ps, np), now;
    unsigned sweep, p;
    for (sweep = 1; sweep <= max_sweeps; sweep++) {
        for (p = 0; p < np; p++)
            golden(t, ps, np, p);
        now = objective(t, ps, np);
        if (prev - now < 1e-9 * (1.0 + prev))
            break;
        prev = now;
    }
    return sweep;
}

/* The parameters calibration may move, with their boxes (signs kept, |alpha| <= 1, |t| within
 * the key FAP's limits, coupling in [0, 1]). */
static unsigned collect(calib_tables_t *t, param_t *ps)
{
    unsigned np = 0, i, d, c;
    for (i = 0; i < PEPFAP_NUM_PEPS; i++) { /* left and single instances; right ones mirror */
        double *v[2] = {&t->t_plus[i], &t->t_minus[i]};
        int32_t lo, hi;
        unsigned s;
        if (!t->key_fap[i] || pepfap_fap_limits(t->key_fap[i], &lo, &hi) != PEPFAP_OK)
            continue;
        for (s = 0; s < 2; s++) {
            double x = *v[s], lim = x > 0 ? (double)hi : -(double)lo;
            if (x == 0.0)
                continue;
            if (lim > 131071.0)
                lim = 131071.0;
            ps[np].v = v[s];
            ps[np].lo = x > 0 ? 0.0 : -lim;
            ps[np].hi = x > 0 ? lim : 0.0;
            ps[np].start = x;
            ps[np].scale = fabs(x);
            ps[np].whole = 1;
            np++;
        }
    }
    for (d = 0; d < t->ndep; d++) {
        double *v[2] = {&t->alpha_pos[d], &t->alpha_neg[d]};
        unsigned s;
        if (t->dep_fixed[d] || t->dep_mirror_of[d] >= 0)
            continue;
        for (s = 0; s < 2; s++) {
            double x = *v[s];
            ps[np].v = v[s];
            ps[np].lo = -1.0; /* an alpha's sign is not Table 1's: it may turn */
            ps[np].hi = 1.0;
            ps[np].start = x;
            ps[np].scale = 0.5;
            ps[np].whole = 0;
            np++;
        }
    }
    for (c = 0; c < t->ncpl; c++) {
        ps[np].v = &t->cpl_coef[c];
        ps[np].lo = g_cpl_free ? -1.0 : 0.0; /* negative: the sign turned */
        ps[np].hi = 1.0;
        ps[np].start = t->cpl_coef[c];
        ps[np].scale = 0.5;
        ps[np].whole = 0;
        np++;
    }
    return np;
}


/* ---- --method shape: the joint fit in the space where the model is linear ------------------------
 * With the couplings fixed, a preset's face is linear in S = (per side of each PEP: the key's
 * extreme K = F(+1) or F(-1), and per free non-key FAP Y = alpha K): face_e = M_e S. The sign
 * of K is Table 1's (or free, --free-key-signs) and |Y| <= |K| (eq. 2): a convex cone. So
 *   min_S sum_e |C M_e S - l_e v_e|^2 / |v_e|^2      (C: centring over the 40 FAPs, v_e: centred lab)
 * is a convex problem (projected gradient, FISTA); l_e (each preset's scale, r is scale-free)
 * alternates with it; the five couplings are searched outside (golden section, coordinate-wise).
 * Every figure reported afterwards comes from the model itself (calib_eval). */
#define SH_MAXV 160
typedef struct {
    unsigned nv;
    int vu[SH_MAXV], vside[SH_MAXV], vdep[SH_MAXV]; /* unit, side (0 +, 1 -), left dep row or -1 (key) */
    int kvar[PEPFAP_NUM_PEPS][2];                           /* the key variable of (unit, side), or -1 */
    int sgn[SH_MAXV];                                 /* a key's sign (0: free) */
} sh_vars_t;

static int g_method_shape, g_free_keys;

static unsigned sh_unit(unsigned inst) { return inst < PEPFAP_NUM_PEPS ? inst : inst - PEPFAP_NUM_PEPS; }

static void sh_setup(const calib_tables_t *t, sh_vars_t *v)
{
    unsigned u, sd, d;
    memset(v, 0, sizeof *v);
    for (u = 0; u < PEPFAP_NUM_PEPS; u++)
        for (sd = 0; sd < 2; sd++) {
            double ext = sd ? t->t_minus[u] : t->t_plus[u];
            v->kvar[u][sd] = -1;
            if (!t->key_fap[u] || ext == 0.0 || v->nv >= SH_MAXV)
                continue;
            v->kvar[u][sd] = (int)v->nv;
            v->vu[v->nv] = (int)u;
            v->vside[v->nv] = (int)sd;
            v->vdep[v->nv] = -1;
            v->sgn[v->nv] = g_free_keys && t->key_fap[u] != 3 ? 0 : (ext > 0.0 ? 1 : -1);
            v->nv++;
            for (d = 0; d < t->ndep && v->nv < SH_MAXV; d++)
                if (t->dep_inst[d] == u && !t->dep_fixed[d]) {
                    v->vu[v->nv] = (int)u;
                    v->vside[v->nv] = (int)sd;
                    v->vdep[v->nv] = (int)d;
                    v->nv++;
                }
        }
}

/* p_eff of every unit for a row (couplings as in t), clamped as the converter does. */
static void sh_peff(const calib_tables_t *t, pepfap_expression_id_t e, double *p)
{
    pepfap_pep_frame_t row;
    double user[PEPFAP_NUM_PEPS];
    unsigned u, c;
    if (pepfap_expression_pep(e, PEPFAP_Q14_ONE, &row) < 0)
        memset(&row, 0, sizeof row);
    for (u = 0; u < PEPFAP_NUM_PEPS; u++)
        p[u] = user[u] = fmax(-1.0, fmin(1.0, row.value[u] / 16384.0));
    for (c = 0; c < t->ncpl; c++)
        p[t->cpl_sec[c]] += t->cpl_sign[c] * t->cpl_coef[c] * user[t->cpl_pri[c]];
    for (u = 0; u < PEPFAP_NUM_PEPS; u++)
        p[u] = fmax(-1.0, fmin(1.0, p[u]));
}

/* M_e: column j = the face (68 FAPs) of a unit of variable j. */
static void sh_matrix(const calib_tables_t *t, const sh_vars_t *v, const double *p, double m[][SH_MAXV])
{
    unsigned j, n, d;
    for (n = 0; n < PEPFAP_NUM_FAPS; n++)
        for (j = 0; j < v->nv; j++)
            m[n][j] = 0.0;
    for (j = 0; j < v->nv; j++) {
        unsigned u = (unsigned)v->vu[j];
        int sd = v->vside[j];
        double a = p[u] >= 0.0 ? (sd == 0 ? p[u] : 0.0) : (sd == 1 ? -p[u] : 0.0);
        if (a == 0.0)
            continue;
        if (v->vdep[j] < 0) { /* the key FAP(s) and the fixed non-key FAPs of both sides */
            m[t->key_fap[u] - 1][j] += a;
            if (u < PEPFAP_NUM_SIDED_PEPS && t->key_fap[PEPFAP_NUM_PEPS + u])
                m[t->key_fap[PEPFAP_NUM_PEPS + u] - 1][j] += a;
            for (d = 0; d < t->ndep; d++)
                if (sh_unit(t->dep_inst[d]) == u && t->dep_fixed[d]) /* by the key's sign, as pep_to_fap */
                    m[t->dep_fap[d] - 1][j] += a * ((sd ? t->t_minus[u] : t->t_plus[u]) >= 0.0 ? t->alpha_pos[d] : t->alpha_neg[d]);
        } else {
            unsigned dd = (unsigned)v->vdep[j];
            m[t->dep_fap[dd] - 1][j] += a;
            for (d = 0; d < t->ndep; d++)
                if (t->dep_mirror_of[d] == (int)dd)
                    m[t->dep_fap[d] - 1][j] += a;
        }
    }
}

/* Projection onto the cone of one (unit, side): sign of K, |Y| <= |K|. */
static void sh_project(const sh_vars_t *v, double *x)
{
    unsigned j, k;
    for (j = 0; j < v->nv; j++) {
        double y[16], tt, best_t = 0.0, best = -1.0;
        unsigned ny = 0, idx[16];
        int s, sbest = 1, so;
        if (v->vdep[j] >= 0)
            continue;
        for (k = j + 1; k < v->nv && v->vdep[k] >= 0 && ny < 16; k++) {
            idx[ny] = k;
            y[ny++] = fabs(x[k]);
        }
        for (so = 0; so < 2; so++) { /* the sign(s) K may take */
            double tgt, cand, f;
            unsigned it, q;
            s = v->sgn[j] ? v->sgn[j] : (so ? -1 : 1);
            if (so && v->sgn[j])
                break;
            tgt = s * x[j];
            /* t' minimises (t' - tgt)^2 + sum max(0, y - t')^2, t' >= 0: fixed point on the active set */
            cand = fmax(0.0, tgt);
            for (it = 0; it < 40; it++) {
                double num = tgt, den = 1.0, nc;
                for (q = 0; q < ny; q++)
                    if (y[q] > cand) {
                        num += y[q];
                        den += 1.0;
                    }
                nc = fmax(0.0, num / den);
                if (fabs(nc - cand) < 1e-12)
                    break;
                cand = nc;
            }
            f = (cand - tgt) * (cand - tgt);
            for (q = 0; q < ny; q++)
                if (y[q] > cand)
                    f += (y[q] - cand) * (y[q] - cand);
            if (best < 0.0 || f < best) {
                best = f;
                best_t = cand;
                sbest = s;
            }
        }
        tt = best_t;
        x[j] = sbest * tt;
        for (k = 0; k < ny; k++)
            x[idx[k]] = fmax(-tt, fmin(tt, x[idx[k]]));
    }
}

typedef struct {
    unsigned ne;
    pepfap_expression_id_t e[MAX_REFS];
    double v[MAX_REFS][PEPFAP_NUM_FAPS]; /* centred lab, driven FAPs; 0 elsewhere */
    double w[MAX_REFS];                  /* 1 / |v|^2 */
    uint8_t driven[PEPFAP_NUM_FAPS];
    unsigned ndriven;
} sh_data_t;

static double sh_face(double m[][SH_MAXV], unsigned n, const double *x, unsigned nv)
{
    double f = 0.0;
    unsigned j;
    for (j = 0; j < nv; j++)
        f += m[n][j] * x[j];
    return f;
}

/* The largest eigenvalue of H (power iteration), a little above: the gradient step is 1/it. */
static double sh_step(double h[][SH_MAXV], unsigned nv)
{
    double q[SH_MAXV], r2[SH_MAXV], nrm, lip = 1.0;
    unsigned i, j, it;
    for (i = 0; i < nv; i++)
        q[i] = 1.0 + 0.01 * i;
    for (it = 0; it < 60; it++) {
        nrm = 0.0;
        for (i = 0; i < nv; i++) {
            r2[i] = 0.0;
            for (j = 0; j < nv; j++)
                r2[i] += h[i][j] * q[j];
            nrm += r2[i] * r2[i];
        }
        nrm = sqrt(nrm);
        if (nrm <= 0.0)
            break;
        for (i = 0; i < nv; i++)
            q[i] = r2[i] / nrm;
        lip = nrm;
    }
    return lip * 1.05 + 1e-12;
}

/* Each preset's best scale for the faces of x; their mean kept at 1 (the lab's size). */
static void sh_rescale(const sh_data_t *dd, double m[][PEPFAP_NUM_FAPS][SH_MAXV], const double *x, unsigned nv,
                       double *lam)
{
    double ls = 0.0;
    unsigned e, n;
    for (e = 0; e < dd->ne; e++) {
        double fv = 0.0;
        for (n = 0; n < PEPFAP_NUM_FAPS; n++)
            fv += sh_face(m[e], n, x, nv) * dd->v[e][n];
        lam[e] = fv > 0.0 ? fv * dd->w[e] : 0.05;
        ls += lam[e];
    }
    for (e = 0; e < dd->ne; e++)
        lam[e] *= dd->ne / ls;
}

/* The sum of the presets' r for the faces of x (the columns of m are centred). */
static double sh_rsum(const sh_data_t *dd, double m[][PEPFAP_NUM_FAPS][SH_MAXV], const double *x, unsigned nv)
{
    double sum = 0.0;
    unsigned e, n;
    for (e = 0; e < dd->ne; e++) {
        double fv = 0.0, ff = 0.0, vv = 0.0;
        for (n = 0; n < PEPFAP_NUM_FAPS; n++) {
            double f = sh_face(m[e], n, x, nv);
            fv += f * dd->v[e][n];
            ff += f * f;
            vv += dd->v[e][n] * dd->v[e][n];
        }
        sum += ff > 0.0 && vv > 0.0 ? fv / sqrt(ff * vv) : 0.0;
    }
    return sum;
}

/* Solves for S given the couplings in t; returns the mean r of the faces M_e S (and S in x). */
static double sh_solve(const calib_tables_t *t, const sh_vars_t *v, const sh_data_t *dd, double *x)
{
    static double m[MAX_REFS][PEPFAP_NUM_FAPS][SH_MAXV], h[SH_MAXV][SH_MAXV];
    double bvec[SH_MAXV], lam[MAX_REFS], yk[SH_MAXV], xo[SH_MAXV], g[SH_MAXV], lip, sum = 0.0, tk;
    unsigned e, n, i, j, it, outer;
    const unsigned nv = v->nv;
    for (e = 0; e < dd->ne; e++) {
        double p[PEPFAP_NUM_PEPS];
        sh_peff(t, dd->e[e], p);
        sh_matrix(t, v, p, m[e]);
        for (j = 0; j < nv; j++) { /* centre each column over the driven FAPs */
            double mean = 0.0;
            for (n = 0; n < PEPFAP_NUM_FAPS; n++)
                if (dd->driven[n])
                    mean += m[e][n][j];
            mean /= dd->ndriven;
            for (n = 0; n < PEPFAP_NUM_FAPS; n++)
                m[e][n][j] = dd->driven[n] ? m[e][n][j] - mean : 0.0;
        }
        lam[e] = 1.0;
    }
    for (i = 0; i < nv; i++)
        for (j = 0; j < nv; j++) {
            double a = 0.0;
            for (e = 0; e < dd->ne; e++)
                for (n = 0; n < PEPFAP_NUM_FAPS; n++)
                    a += dd->w[e] * m[e][n][i] * m[e][n][j];
            h[i][j] = a;
        }
    lip = sh_step(h, nv);
    for (outer = 0; outer < 8; outer++) {
        for (i = 0; i < nv; i++) {
            double a = 0.0;
            for (e = 0; e < dd->ne; e++)
                for (n = 0; n < PEPFAP_NUM_FAPS; n++)
                    a += dd->w[e] * lam[e] * m[e][n][i] * dd->v[e][n];
            bvec[i] = a;
        }
        memcpy(yk, x, nv * sizeof *x);
        memcpy(xo, x, nv * sizeof *x);
        tk = 1.0;
        for (it = 0; it < 1500; it++) { /* FISTA on S'HS - 2b'S */
            double tn;
            for (i = 0; i < nv; i++) {
                double a = -bvec[i];
                for (j = 0; j < nv; j++)
                    a += h[i][j] * yk[j];
                g[i] = yk[i] - a / lip;
            }
            sh_project(v, g);
            tn = 0.5 * (1.0 + sqrt(1.0 + 4.0 * tk * tk));
            for (i = 0; i < nv; i++) {
                yk[i] = g[i] + (tk - 1.0) / tn * (g[i] - xo[i]);
                xo[i] = g[i];
            }
            tk = tn;
        }
        memcpy(x, xo, nv * sizeof *x);
        sh_rescale(dd, m, x, nv, lam);
    }
    sum = sh_rsum(dd, m, x, nv);
    return sum / dd->ne;
}

/* S -> the tables: K = F(+1)/F(-1) (mirrored), alpha = Y / K (mirrored). */
static void sh_store(calib_tables_t *t, const sh_vars_t *v, const double *x)
{
    unsigned j, d;
    for (j = 0; j < v->nv; j++) {
        unsigned u = (unsigned)v->vu[j];
        int sd = v->vside[j];
        if (v->vdep[j] < 0) {
            double *ext = sd ? &t->t_minus[u] : &t->t_plus[u];
            *ext = x[j];
        }
    }
    for (j = 0; j < v->nv; j++) {
        unsigned u = (unsigned)v->vu[j];
        int sd = v->vside[j], kv = v->kvar[u][sd];
        double k = kv >= 0 ? x[kv] : 0.0, a;
        if (v->vdep[j] < 0)
            continue;
        d = (unsigned)v->vdep[j];
        a = fabs(k) > 1e-9 ? x[j] / k : 0.0;
        a = fmax(-1.0, fmin(1.0, a));
        if (k >= 0.0) /* the converter picks an alpha by the key's sign, not the PEP's */
            t->alpha_pos[d] = a;
        else
            t->alpha_neg[d] = a;
    }
    sync_mirrors(t);
}

static double sh_eval(calib_tables_t *t, const sh_vars_t *v, const sh_data_t *dd, double *x)
{
    double r = sh_solve(t, v, dd, x);
    return r;
}

/* The joint fit: couplings by coordinate golden section around the convex solve. */
static void shape_fit(calib_tables_t *t, const ref_t *refs, unsigned nrefs)
{
    static sh_vars_t v;
    static sh_data_t dd;
    static double x[SH_MAXV];
    fit_model_t fm;
    unsigned k, n, c, sweep, j;
    double best;
    fit_model_init(&fm);
    sh_setup(t, &v);
    memset(&dd, 0, sizeof dd);
    for (n = 0; n < PEPFAP_NUM_FAPS; n++)
        if (fm.driven[n]) {
            dd.driven[n] = 1;
            dd.ndriven++;
        }
    for (k = 0; k < nrefs; k++) {
        double mean = 0.0, v2 = 0.0;
        if (refs[k].expr == PEPFAP_EXPR_NEUTRAL || dd.ne >= MAX_REFS)
            continue;
        dd.e[dd.ne] = refs[k].expr;
        for (n = 0; n < PEPFAP_NUM_FAPS; n++)
            if (dd.driven[n])
                mean += fit_target(&refs[k].frame, n + 1);
        mean /= dd.ndriven;
        for (n = 0; n < PEPFAP_NUM_FAPS; n++) {
            dd.v[dd.ne][n] = dd.driven[n] ? fit_target(&refs[k].frame, n + 1) - mean : 0.0;
            v2 += dd.v[dd.ne][n] * dd.v[dd.ne][n];
        }
        dd.w[dd.ne] = v2 > 0.0 ? 1.0 / v2 : 0.0;
        dd.ne++;
    }
    for (j = 0; j < v.nv; j++) { /* start: the tables' own numbers */
        unsigned u = (unsigned)v.vu[j];
        int sd = v.vside[j];
        double kk = sd ? t->t_minus[u] : t->t_plus[u];
        x[j] = v.vdep[j] < 0 ? kk : kk * (sd ? t->alpha_neg[v.vdep[j]] : t->alpha_pos[v.vdep[j]]);
    }
    best = sh_eval(t, &v, &dd, x);
    for (sweep = 0; sweep < 3; sweep++)
        for (c = 0; c < t->ncpl; c++) { /* golden section on this coupling, signed if free */
            static const double gr = 0.6180339887498949;
            double lo = g_cpl_free ? -1.0 : 0.0, hi = 1.0, x1, x2, f1, f2, keep = t->cpl_coef[c];
            unsigned it;
            x1 = hi - gr * (hi - lo);
            x2 = lo + gr * (hi - lo);
            t->cpl_coef[c] = x1;
            f1 = sh_eval(t, &v, &dd, x);
            t->cpl_coef[c] = x2;
            f2 = sh_eval(t, &v, &dd, x);
            for (it = 0; it < 14; it++) {
                if (f1 >= f2) {
                    hi = x2;
                    x2 = x1;
                    f2 = f1;
                    x1 = hi - gr * (hi - lo);
                    t->cpl_coef[c] = x1;
                    f1 = sh_eval(t, &v, &dd, x);
                } else {
                    lo = x1;
                    x1 = x2;
                    f1 = f2;
                    x2 = lo + gr * (hi - lo);
                    t->cpl_coef[c] = x2;
                    f2 = sh_eval(t, &v, &dd, x);
                }
            }
            if (fmax(f1, f2) > best) {
                best = fmax(f1, f2);
                t->cpl_coef[c] = f1 >= f2 ? x1 : x2;
            } else {
                t->cpl_coef[c] = keep;
            }
        }
    (void)sh_eval(t, &v, &dd, x);
    sh_store(t, &v, x);
}

static void usage_calibrate(FILE *out)
{
    fputs("usage: pepfap calibrate REF.fap... [--names a,b,...] [--tables DIR] -o OUTDIR [--reg R]\n"
          "                        [--rounds N] [--seed N] [--objective lsq|r] [--method descent|shape]\n"
          "                        [--free-coupling-signs] [--free-key-signs]\n"
          "\n"
          "Fits the coefficients the paper leaves open (F(+1)/F(-1) of every PEP, the alphas\n"
          "except PEP 1.3's 0.9008 and 0.7584, the five coupling strengths) so that Table 4's\n"
          "expressions, held as printed, come as close as they can to reference frames of the same\n"
          "expressions: least squares over the 40 PEP-driven FAPs, each expression weighted by its\n"
          "own size, with a pull of R (default 1e-2) toward the values in DIR. Kept: Table 2's\n"
          "membership, every sign, the left/right mirror. Frames are named by '# NAME' lines\n"
          "before them (the lab file's layout) or by --names. Writes pep_keys.csv,\n"
          "pep_alphas.csv and coupling.csv into OUTDIR (the changed rows say what they were) and\n"
          "prints the agreement before and after.\n"
          "\n"
          "  --tables DIR  the coefficients to start from (default: tables)\n"
          "  --rounds N    perturb-and-descend rounds after the first descent (default 20)\n"
          "  --seed N      the perturbation generator's start (default 2026)\n"
          "  --objective lsq|r  least squares (default) or the mean r over the 40 FAPs (no\n"
          "                preset below +0.6; scale-free, so magnitudes may shrink)\n"
          "  --method descent|shape  coordinate descent in (F, alpha) (default), or the joint\n"
          "                convex fit in (F, alpha F) at the lab's scale, couplings searched outside\n"
          "  --free-coupling-signs   a coupling may turn its sign (eq. 4 gives magnitudes only)\n"
          "  --free-key-signs        (--method shape) F(+1), F(-1) of either sign (Table 1 relaxed)\n"
          "\n"
          "Exit status: 0 done, 1 failed, 2 usage.\n",
          out);
}

typedef struct {
    const char *dir, *out, *names;
    char *files[MAX_REFS];
    int nfiles;
} calib_args_t;

/* The options of pepfap calibrate: -1 go on, else the exit status (0 --help, 2 usage). */
static int calibrate_args(int argc, char **argv, calib_args_t *a)
{
    int i;
    a->dir = "tables";
    a->out = a->names = NULL;
    a->nfiles = 0;
    for (i = 1; i < argc; i++) {
        unsigned long r;
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            usage_calibrate(stdout);
            return 0;
        } else if (strcmp(argv[i], "-o") == 0 && i + 1 < argc) {
            a->out = argv[++i];
        } else if (strcmp(argv[i], "--tables") == 0 && i + 1 < argc) {
            a->dir = argv[++i];
        } else if (strcmp(argv[i], "--names") == 0 && i + 1 < argc) {
            a->names = argv[++i];
        } else if (strcmp(argv[i], "--rounds") == 0 && i + 1 < argc) {
            if (parse_count("pepfap calibrate", "--rounds", argv[++i], 0, 1000000ul, &r) != 0)
                return 2;
            g_rounds = (unsigned)r;
        } else if (strcmp(argv[i], "--seed") == 0 && i + 1 < argc) {
            if (parse_count("pepfap calibrate", "--seed", argv[++i], 0, 4294967295ul, &r) != 0)
                return 2;
            g_seed = (uint32_t)r;
        } else if ((strcmp(argv[i], "--objective") == 0 || strcmp(argv[i], "--method") == 0) && i + 1 < argc) {
            int obj = argv[i][2] == 'o';
            i++;
            if (strcmp(argv[i], obj ? "r" : "shape") == 0) {
                if (obj)
                    g_obj_r = 1;
                else
                    g_method_shape = 1;
            } else if (strcmp(argv[i], obj ? "lsq" : "descent") != 0) {
                fprintf(stderr, "pepfap calibrate: %s wants %s\n", obj ? "--objective" : "--method",
                        obj ? "lsq or r" : "descent or shape");
                return 2;
            }
        } else if (strcmp(argv[i], "--free-key-signs") == 0) {
            g_free_keys = 1;
        } else if (strcmp(argv[i], "--free-coupling-signs") == 0) {
            g_cpl_free = 1;
        } else if (strcmp(argv[i], "--reg") == 0 && i + 1 < argc) {
            char *end;
            g_reg = strtod(argv[++i], &end);
            if (*end || !(g_reg >= 0.0) || g_reg > 1e6) {
                fprintf(stderr, "pepfap calibrate: --reg wants a number in [0, 1e6]\n");
                return 2;
            }
        } else if (argv[i][0] == '-') {
            fprintf(stderr, "pepfap calibrate: unknown option '%s' (try --help)\n", argv[i]);
            return 2;
        } else if (a->nfiles < MAX_REFS) {
            a->files[a->nfiles++] = argv[i];
        }
    }
    if (a->nfiles == 0 || !a->out) {
        usage_calibrate(stderr);
        return 2;
    }
    return -1;
}

/* The objective has many local minima (signs, clamps): perturb a few parameters at a time and
 * descend again, keeping what improves (a seeded generator: the same run every time). */
static unsigned perturb_rounds(calib_tables_t *t, const param_t *ps, unsigned np)
{
    static double keep[256];
    unsigned round, k, p, sweep = 0;
    uint32_t seed = g_seed;
    double best = objective(t, ps, np);
    for (round = 0; round < g_rounds; round++) {
        double now;
        for (p = 0; p < np; p++)
            keep[p] = *ps[p].v;
        for (k = 0; k < 4; k++) {
            double u;
            seed = seed * 1103515245u + 12345u;
            p = (seed >> 8) % np;
            seed = seed * 1103515245u + 12345u;
            u = (double)((seed >> 8) & 0xFFFFu) / 65535.0;
            *ps[p].v = ps[p].lo + u * (ps[p].hi - ps[p].lo);
        }
        sweep += descend(t, ps, np, 4);
        now = objective(t, ps, np);
        if (now < best - 1e-12)
            best = now;
        else
            for (p = 0; p < np; p++)
                *ps[p].v = keep[p];
    }
    sync_mirrors(t);
    return sweep;
}

int cmd_calibrate(int argc, char **argv)
{
    static ref_t refs[MAX_REFS];
    static param_t ps[256];
    calib_tables_t t, old;
    calib_args_t a;
    unsigned nrefs, np, sweep = 0, p, c;
    double before, after, minr, signs, before_rec;
    char note[256];
    struct stat st;
    int rc = calibrate_args(argc, argv, &a);
    if (rc >= 0)
        return rc;
    if (stat(a.out, &st) != 0 || !S_ISDIR(st.st_mode)) {
        fprintf(stderr, "pepfap calibrate: %s: not a directory\n", a.out);
        return 1;
    }
    if (load_refs(a.nfiles, a.files, a.names, refs, &nrefs, "pepfap calibrate") != 0 ||
        calib_read(a.dir, &t, stderr) != 0)
        return 1;
    old = t;
    g_refs = refs;
    g_nrefs = nrefs;
    mark_recorded(refs, nrefs);
    printf("before (%s):\n\n", a.dir);
    before = report(stdout, &t, refs, nrefs, &minr, &signs);
    before_rec = g_last_rec;
    np = collect(&t, ps);
    if (g_method_shape) {
        shape_fit(&t, refs, nrefs);
    } else {
        sweep = descend(&t, ps, np, 60);
        sweep += perturb_rounds(&t, ps, np);
    }
    for (c = 0; c < t.ncpl; c++) /* a coupling fitted below 0 is that coupling with its sign turned */
        if (t.cpl_coef[c] < 0.0) {
            t.cpl_coef[c] = -t.cpl_coef[c];
            t.cpl_sign[c] = -t.cpl_sign[c];
        }
    /* The tables hold whole FAP units and 4-decimal alphas: round, then report what they give. */
    for (p = 0; p < np; p++)
        *ps[p].v = ps[p].whole ? round(*ps[p].v) : round(*ps[p].v * 1e4) / 1e4;
    sync_mirrors(&t);
    printf("\nafter (%u parameters, %u sweeps, pull %g):\n\n", np, sweep, g_reg);
    after = report(stdout, &t, refs, nrefs, &minr, &signs);
    snprintf(note, sizeof note, "pepfap calibrate against %s (mean r %.2f -> %.2f; over the recorded FAPs %.2f -> %.2f)",
             a.files[0], before, after, before_rec, g_last_rec);
    if (calib_write(a.dir, a.out, &t, &old, note, stderr) != 0)
        return 1;
    printf("wrote %s/pep_keys.csv, pep_alphas.csv, coupling.csv\n", a.out);
    return 0;
}

/* ---- fidelity ---------------------------------------------------------------------------------- */

/* --faces FILE: one frame per reference. 0, or -1 after a message. */
static int load_faces(const char *path, fapfile_t *faces, unsigned nrefs)
{
    fapfile_read_opts_t ro;
    fapfile_read_opts_default(&ro);
    ro.clamp = 0;
    ro.diag = stderr;
    if (fapfile_load(path, &ro, faces) != 0)
        return -1;
    if (faces->count != nrefs) {
        fprintf(stderr, "pepfap fidelity: %s: %zu frames for %u references\n", path, faces->count, nrefs);
        fapfile_free(faces);
        return -1;
    }
    g_faces = faces;
    return 0;
}

static const char *const g_pep_label[PEPFAP_NUM_PEPS] = {"1.1", "1.2", "1.3", "2.1", "2.2", "2.3",
                                                          "3.1", "3.2", "3.3", "3.4", "4.1", "4.2"};

/* The constraint sets of the bound (tables/README.md, "The fidelity bound"). */
static const struct {
    const char *name;
    unsigned flags;
} g_scen[] = {
    {"A0", 0u},
    {"A", CALIB_FREE_CPL_SIGNS},
    {"A13", CALIB_FREE_CPL_SIGNS | CALIB_FREE_FIXED},
    {"B", CALIB_FREE_CPL_SIGNS | CALIB_FREE_KEY_SIGNS},
    {"C", CALIB_FREE_CPL_SIGNS | CALIB_FREE_KEY_SIGNS | CALIB_FREE_PEPS},
};
#define NSCEN (sizeof g_scen / sizeof g_scen[0])

/* A tighter bound for (a) and (b): one coupling coefficient serves every preset, so its sign is
 * shared. The best over the 2^ncpl sign patterns of the per-preset bound with the signs fixed (a
 * coefficient may still be 0) bounds every joint calibration from above. */
static void report_shared_signs(FILE *out, const calib_tables_t *shape, const ref_t *refs, unsigned nrefs)
{
    unsigned pat, sc, c, k, npat = 1u << shape->ncpl;
    for (sc = 0; sc < 2; sc++) {
        double bestm = -2.0, bestmin = -2.0;
        unsigned bestpat = 0;
        for (pat = 0; pat < npat; pat++) {
            calib_tables_t tt = *shape;
            double m = 0.0, mn = 2.0;
            unsigned cnt = 0;
            for (c = 0; c < tt.ncpl; c++)
                tt.cpl_sign[c] = (pat >> c) & 1u ? -1 : 1;
            for (k = 0; k < nrefs; k++) {
                pepfap_pep_frame_t row;
                calib_bound_t bd;
                if (refs[k].expr == PEPFAP_EXPR_NEUTRAL)
                    continue;
                if (pepfap_expression_pep(refs[k].expr, PEPFAP_Q14_ONE, &row) < 0)
                    memset(&row, 0, sizeof row);
                calib_bound(&tt, &row, &refs[k].frame, sc ? CALIB_FREE_KEY_SIGNS : 0u, &bd);
                m += bd.r;
                mn = fmin(mn, bd.r);
                cnt++;
            }
            m /= cnt ? cnt : 1u;
            if (m > bestm) {
                bestm = m;
                bestmin = mn;
                bestpat = pat;
            }
        }
        fprintf(out, "\n%s with one sign per coupling for every preset: mean r at most %+.3f (lowest %+.3f), signs ",
                sc ? "(b) B" : "(a) A", bestm, bestmin);
        for (c = 0; c < shape->ncpl; c++)
            fprintf(out, "%s%s%s", c ? " " : "", g_pep_label[shape->cpl_pri[c]], (bestpat >> c) & 1u ? "-" : "+");
        fputc('\n', out);
    }
}

/* Per reference: the achieved r and signs beside the best any coefficient set could reach for
 * that preset alone under each constraint set. */
static void report_bound(FILE *out, const calib_tables_t *t, const calib_tables_t *shape, const ref_t *refs,
                         unsigned nrefs, int check)
{
    unsigned k, s, nr = 0, both = 0, agree = 0, sa[NSCEN] = {0}, sb[NSCEN] = {0};
    double sum = 0.0, minr = 2.0, rs[NSCEN] = {0}, rmin[NSCEN];
    for (s = 0; s < NSCEN; s++)
        rmin[s] = 2.0;
    fputs("| expression | r now |", out);
    for (s = 0; s < NSCEN; s++)
        fprintf(out, " r bound %s |", g_scen[s].name);
    fputs(" signs now |", out);
    for (s = 0; s < NSCEN; s++)
        fprintf(out, " sign bound %s |", g_scen[s].name);
    fputs("\n|---|---|", out);
    for (s = 0; s < 2 * NSCEN + 1; s++)
        fputs("---|", out);
    fputc('\n', out);
    for (k = 0; k < nrefs; k++) {
        double f[PEPFAP_NUM_FAPS];
        calib_fidelity_t fi;
        pepfap_pep_frame_t row;
        if (refs[k].expr == PEPFAP_EXPR_NEUTRAL)
            continue;
        preset_faps(t, refs[k].expr, f);
        calib_fidelity(f, &refs[k].frame, NULL, &fi);
        if (pepfap_expression_pep(refs[k].expr, PEPFAP_Q14_ONE, &row) < 0)
            memset(&row, 0, sizeof row);
        fprintf(out, "| %s | %+.2f |", refs[k].name, fi.r);
        sum += fi.r;
        minr = fmin(minr, fi.r);
        both += fi.both;
        agree += fi.agree;
        nr++;
        {
            calib_bound_t bd[NSCEN];
            for (s = 0; s < NSCEN; s++) {
                calib_bound(shape, &row, &refs[k].frame, g_scen[s].flags, &bd[s]);
                fprintf(out, " %+.3f |", bd[s].r);
                rs[s] += bd[s].r;
                rmin[s] = fmin(rmin[s], bd[s].r);
                sa[s] += bd[s].agree;
                sb[s] += bd[s].both;
                if (check && fabs(bd[s].r - bd[s].r_witness) > 1e-6)
                    fprintf(stderr, "pepfap fidelity: %s %s: bound %.6f but its face gives %.6f\n", refs[k].name,
                            g_scen[s].name, bd[s].r, bd[s].r_witness);
            }
            fprintf(out, " %u of %u |", fi.agree, fi.both);
            for (s = 0; s < NSCEN; s++)
                fprintf(out, " %u of %u |", bd[s].agree, bd[s].both);
        }
        fputc('\n', out);
    }
    if (!nr)
        return;
    fprintf(out, "| **mean** (lowest) | **%+.2f** (%+.2f) |", sum / nr, minr);
    for (s = 0; s < NSCEN; s++)
        fprintf(out, " **%+.3f** (%+.3f) |", rs[s] / nr, rmin[s]);
    fprintf(out, " **%.1f %%** |", both ? 100.0 * agree / both : 0.0);
    for (s = 0; s < NSCEN; s++)
        fprintf(out, " **%.1f %%** |", sb[s] ? 100.0 * sa[s] / sb[s] : 0.0);
    fputc('\n', out);
    report_shared_signs(out, shape, refs, nrefs);
}

int cmd_fidelity(int argc, char **argv)
{
    static ref_t refs[MAX_REFS];
    calib_tables_t t;
    const char *dir = NULL, *names = NULL;
    char *files[MAX_REFS];
    int nfiles = 0, i;
    unsigned nrefs;
    double minr, signs;
    int bound = 0;
    const char *faces_path = NULL;
    static fapfile_t faces;
    for (i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            fputs("usage: pepfap fidelity REF.fap... [--names a,b,...] [--tables DIR]\n\n"
                  "How well the expressions agree with reference frames of the same expressions:\n"
                  "Pearson r over the 40 PEP-driven FAPs (raw values) and the signs of the FAPs both\n"
                  "move by 5 units or more. The compiled-in tables, or with --tables the CSV files\n"
                  "of DIR (through a double-precision model of pep_to_fap).\n\n"
                  "  --bound    beside each figure, the best any coefficient set could reach for that\n"
                  "             preset alone, under each constraint set (tables/README.md, \"The\n"
                  "             fidelity bound\"): A0 the tables' constraints, A the issue's (coupling\n"
                  "             signs free), A13 A without PEP 1.3's 0.9008/0.7584, B A with Table 1's\n"
                  "             signs free, C B with Table 4's rows fitted too\n"
                  "  --faces F  frame k of the .fap file F is our face for reference k (e.g. the\n"
                  "             presets re-fitted by pepfap fit, played by pepfap fap --track)\n"
                  "  --verbose  list the FAPs whose signs disagree\n",
                  stdout);
            return 0;
        } else if (strcmp(argv[i], "--tables") == 0 && i + 1 < argc) {
            dir = argv[++i];
        } else if (strcmp(argv[i], "--names") == 0 && i + 1 < argc) {
            names = argv[++i];
        } else if (strcmp(argv[i], "--verbose") == 0) {
            g_verbose = 1;
        } else if (strcmp(argv[i], "--bound") == 0) {
            bound = 1;
        } else if (strcmp(argv[i], "--faces") == 0 && i + 1 < argc) {
            faces_path = argv[++i];
        } else if (argv[i][0] == '-') {
            fprintf(stderr, "pepfap fidelity: unknown option '%s' (try --help)\n", argv[i]);
            return 2;
        } else if (nfiles < MAX_REFS) {
            files[nfiles++] = argv[i];
        }
    }
    if (nfiles == 0) {
        fputs("usage: pepfap fidelity REF.fap... [--names a,b,...] [--tables DIR]\n", stderr);
        return 2;
    }
    if (load_refs(nfiles, files, names, refs, &nrefs, "pepfap fidelity") != 0)
        return 1;
    if (dir && calib_read(dir, &t, stderr) != 0)
        return 1;
    if (faces_path && load_faces(faces_path, &faces, nrefs) != 0)
        return 1;
    mark_recorded(refs, nrefs);
    printf("tables: %s\n\n", faces_path ? faces_path : dir ? dir : "compiled in");
    if (bound) {
        calib_tables_t shape; /* the model's structure: Table 2 membership, signs, 1.3's numbers */
        if (calib_read(dir ? dir : "tables", &shape, stderr) != 0)
            return 1;
        report_bound(stdout, dir ? &t : NULL, &shape, refs, nrefs, 1);
        return 0;
    }
    report(stdout, dir ? &t : NULL, refs, nrefs, &minr, &signs);
    if (g_faces) {
        g_faces = NULL;
        fapfile_free(&faces);
    }
    return 0;
}
