/* SPDX-License-Identifier: Zlib */
/* Fitting FAPs back to PEPs: see fit.h for the cost and the method. */
#include "fit.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "face.h"

static const char *const value_names[FIT_NUM_VALUES] = {
    "1.1l", "1.1r", "1.2l", "1.2r", "1.3l", "1.3r", "2.1l", "2.1r", "2.2l",
    "2.2r", "2.3l", "2.3r", "3.1",  "3.2",  "3.3",  "3.4",  "4.1",  "4.2"};

const char *fit_value_name(unsigned j) { return j < FIT_NUM_VALUES ? value_names[j] : "?"; }

pepfap_q14_t fit_get(const pepfap_pep_frame_t *p, unsigned j)
{
    if (j < 2u * PEPFAP_NUM_SIDED_PEPS)
        return (j & 1u) ? p->right[j / 2u] : p->value[j / 2u];
    return p->value[j - PEPFAP_NUM_SIDED_PEPS];
}

void fit_set(pepfap_pep_frame_t *p, unsigned j, pepfap_q14_t v)
{
    if (j < 2u * PEPFAP_NUM_SIDED_PEPS) {
        if (j & 1u)
            p->right[j / 2u] = v;
        else
            p->value[j / 2u] = v;
    } else {
        p->value[j - PEPFAP_NUM_SIDED_PEPS] = v;
    }
}

void fit_model_init(fit_model_t *m)
{
    face_fapu_t u;
    pepfap_pep_frame_t zero;
    pepfap_fap_frame_t f;
    unsigned n;
    memset(m, 0, sizeof *m);
    face_fapu(&u);
    memset(&zero, 0, sizeof zero);
    /* The converter writes the same mask whatever the PEPs: its 40 FAPs. */
    if (pep_to_fap(&zero, FIT_OPTIONS, &f) < 0)
        return;
    for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
        pepfap_fap_info_t info;
        double w = 0.0;
        if (!pepfap_fap_is_set(&f, n) || pepfap_fap_info(n, &info) < 0)
            continue;
        switch (info.unit) {
        case PEPFAP_UNIT_IRISD: w = u.irisd; break;
        case PEPFAP_UNIT_ES: w = u.es; break;
        case PEPFAP_UNIT_ENS: w = u.ens; break;
        case PEPFAP_UNIT_MNS: w = u.mns; break;
        case PEPFAP_UNIT_MW: w = u.mw; break;
        case PEPFAP_UNIT_AU: w = 1024.0 * u.irisd * 1e-5; break;
        default: break;
        }
        if (w > 0.0) {
            m->weight[n - 1] = w;
            m->driven[n - 1] = 1;
            m->num_driven++;
        }
    }
    {
        unsigned j;
        for (j = 0; j < FIT_NUM_VALUES; j++) {
            pepfap_pep_frame_t one = zero;
            pepfap_fap_frame_t fp, fm;
            double most = -1.0;
            fit_set(&one, j, PEPFAP_Q14_ONE);
            if (pep_to_fap(&one, 0, &fp) < 0)
                return;
            fit_set(&one, j, (pepfap_q14_t)-PEPFAP_Q14_ONE);
            if (pep_to_fap(&one, 0, &fm) < 0)
                return;
            for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
                double r = m->weight[n - 1] * (fabs((double)fp.value[n - 1]) + fabs((double)fm.value[n - 1]));
                if (m->driven[n - 1] && r > most) {
                    most = r;
                    m->key[j] = (uint8_t)n;
                    m->key_plus[j] = fp.value[n - 1];
                    m->key_minus[j] = fm.value[n - 1];
                }
            }
        }
    }
}

/* Each value from its own key FAP alone: the side whose extreme has the target's sign. */
static void key_start(const fit_model_t *m, const pepfap_fap_frame_t *target, pepfap_pep_frame_t *p)
{
    unsigned j;
    memset(p, 0, sizeof *p);
    for (j = 0; j < FIT_NUM_VALUES; j++) {
        double t = fit_target(target, m->key[j]), v = 0.0;
        if (m->key_plus[j] != 0 && t * (double)m->key_plus[j] > 0.0)
            v = t / (double)m->key_plus[j];
        else if (m->key_minus[j] != 0 && t * (double)m->key_minus[j] > 0.0)
            v = -t / (double)m->key_minus[j];
        v = v > 1.0 ? 1.0 : v < -1.0 ? -1.0 : v;
        fit_set(p, j, (pepfap_q14_t)lround(v * 16384.0));
    }
}

void fit_opts_default(fit_opts_t *o)
{
    o->smooth = 0.0;
    o->sweeps = 400;
}

double fit_target(const pepfap_fap_frame_t *frame, unsigned n)
{
    return pepfap_fap_is_set(frame, n) ? (double)frame->value[n - 1] : 0.0;
}

double fit_error2(const fit_model_t *m, const pepfap_fap_frame_t *target, const pepfap_fap_frame_t *recon)
{
    double e2 = 0.0;
    unsigned n;
    for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
        double d;
        if (!m->driven[n - 1])
            continue;
        d = m->weight[n - 1] * ((double)recon->value[n - 1] - fit_target(target, n));
        e2 += d * d;
    }
    return e2;
}

typedef struct {
    const fit_model_t *m;
    const fit_opts_t *o;
    const pepfap_fap_frame_t *target;
    const pepfap_pep_frame_t *prev;
    double t[PEPFAP_NUM_FAPS]; /* targets, 0 where not driven */
} problem_t;

static int eval(const problem_t *pb, const pepfap_pep_frame_t *p, pepfap_fap_frame_t *f, double *cost)
{
    double c;
    unsigned n, j;
    if (pep_to_fap(p, FIT_OPTIONS, f) < 0)
        return -1;
    c = 0.0;
    for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
        double d;
        if (!pb->m->driven[n - 1])
            continue;
        d = pb->m->weight[n - 1] * ((double)f->value[n - 1] - pb->t[n - 1]);
        c += d * d;
    }
    if (pb->prev && pb->o->smooth > 0.0)
        for (j = 0; j < FIT_NUM_VALUES; j++) {
            double d = ((double)fit_get(p, j) - (double)fit_get(pb->prev, j)) / 16384.0;
            c += pb->o->smooth * d * d;
        }
    *cost = c;
    return 0;
}

/* Minimiser over t in [ta, tb] of the linear model through (ta, fa) and (tb, fb). */
static double segment_minimiser(const problem_t *pb, double ta, const pepfap_fap_frame_t *fa, double tb,
                                const pepfap_fap_frame_t *fb)
{
    double num = 0.0, den = 0.0, t;
    unsigned n;
    for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
        double w2, d;
        if (!pb->m->driven[n - 1])
            continue;
        w2 = pb->m->weight[n - 1] * pb->m->weight[n - 1];
        d = ((double)fb->value[n - 1] - (double)fa->value[n - 1]) / (tb - ta);
        num += w2 * (pb->t[n - 1] - (double)fa->value[n - 1]) * d;
        den += w2 * d * d;
    }
    t = den > 0.0 ? ta + num / den : ta;
    return t < ta ? ta : t > tb ? tb : t;
}

/* The best value of coordinate j on one side of zero (sign = +1: [0, 1], -1: [-1, 0]) on the
 * exact converter. Along one value every FAP is piecewise linear (a slope per side; couplings
 * that clamp or change sign and saturated sums add kinks and flat stretches), so: the side in 16
 * segments, the minimiser of the linear model of each segment, then a golden-section search down
 * to single Q14 steps around the best of those. Returns the best q; *cost and *f are its cost
 * and frame (they hold q = 0, cost c0, frame f0 on entry). */
#define SIDE_SEGMENTS 16
/* One side of value j: the problem, the frame being changed, the best value so far. */
typedef struct {
    const problem_t *pb;
    pepfap_pep_frame_t *p;
    unsigned j;
    int sign;
    double *cost;         /* the best cost */
    pepfap_fap_frame_t *f; /* its frame */
    long best_q;          /* its value (magnitude, 0..16384) */
} side_t;

/* The cost of magnitude x into *cc (frame *ff), kept if it is the best. -1: eval failed. */
static int side_eval(side_t *s, long x, double *cc, pepfap_fap_frame_t *ff)
{
    fit_set(s->p, s->j, (pepfap_q14_t)((long)s->sign * x));
    if (eval(s->pb, s->p, ff, cc) != 0)
        return -1;
    if (*cc < *s->cost) {
        *s->cost = *cc;
        *s->f = *ff;
        s->best_q = x;
    }
    return 0;
}

/* Golden-section search in [*a, *b] around the best value; *a and *b end within a few steps. */
static int side_golden(side_t *s, long *pa, long *pb)
{
    static const double g = 0.6180339887498949;
    pepfap_fap_frame_t f1, f2;
    long a = *pa, b = *pb, x1 = b - lround(g * (double)(b - a)), x2 = a + lround(g * (double)(b - a));
    double c1, c2;
    if (side_eval(s, x1, &c1, &f1) != 0 || side_eval(s, x2, &c2, &f2) != 0)
        return -1;
    while (b - a > 3) {
        if (c1 <= c2) {
            b = x2;
            x2 = x1;
            c2 = c1;
            x1 = b - lround(g * (double)(b - a));
            if (x1 >= x2)
                x1 = x2 - 1;
            if (x1 <= a)
                break;
            if (side_eval(s, x1, &c1, &f1) != 0)
                return -1;
        } else {
            a = x1;
            x1 = x2;
            c1 = c2;
            x2 = a + lround(g * (double)(b - a));
            if (x2 <= x1)
                x2 = x1 + 1;
            if (x2 >= b)
                break;
            if (side_eval(s, x2, &c2, &f2) != 0)
                return -1;
        }
    }
    *pa = a;
    *pb = b;
    return 0;
}

/* The last value in direction dir (-1, +1) from the best that has the same cost: exponential
 * search for one with another cost, then bisection. -1: eval failed. */
static int tie_edge(side_t *s, int dir, long *out)
{
    pepfap_fap_frame_t ft;
    long edge = s->best_q, far, step;
    double c;
    for (step = 1;; step *= 2) {
        far = s->best_q + dir * step;
        if (far < 0 || far > 16384) {
            far = dir < 0 ? -1 : 16385;
            break;
        }
        fit_set(s->p, s->j, (pepfap_q14_t)((long)s->sign * far));
        if (eval(s->pb, s->p, &ft, &c) != 0)
            return -1;
        if (c != *s->cost)
            break;
        edge = far;
    }
    while (labs(far - edge) > 1) { /* bisection between edge (same) and far (not) */
        long mid = (edge + far) / 2;
        fit_set(s->p, s->j, (pepfap_q14_t)((long)s->sign * mid));
        if (eval(s->pb, s->p, &ft, &c) != 0)
            return -1;
        if (c == *s->cost)
            edge = mid;
        else
            far = mid;
    }
    *out = edge;
    return 0;
}

/* Ties: the FAPs are whole units, so a run of values has the same cost. Take the middle of the
 * run (where the exact mapping is nearest the target) unless the run is long (a value the FAPs
 * stop seeing: 4.1 below 0, a clamped coupling), where the end nearest 0 wins. */
static void side_ties(side_t *s)
{
    pepfap_fap_frame_t ft;
    long lo, hi, q;
    double c;
    if (tie_edge(s, -1, &lo) != 0 || tie_edge(s, 1, &hi) != 0)
        return;
    q = hi - lo > 2048 ? lo : (lo + hi) / 2;
    if (q != s->best_q) {
        fit_set(s->p, s->j, (pepfap_q14_t)((long)s->sign * q));
        if (eval(s->pb, s->p, &ft, &c) == 0 && c <= *s->cost) {
            *s->cost = c;
            *s->f = ft;
            s->best_q = q;
        }
    }
}

static pepfap_q14_t side_search(const problem_t *pb, pepfap_pep_frame_t *p, unsigned j, int sign,
                                const pepfap_fap_frame_t *f0, double c0, double *cost, pepfap_fap_frame_t *f)
{
    pepfap_fap_frame_t fs[SIDE_SEGMENTS + 1], ft;
    long a, b, q, seg = 16384 / SIDE_SEGMENTS;
    double c;
    int i;
    side_t s;
    s.pb = pb;
    s.p = p;
    s.j = j;
    s.sign = sign;
    s.cost = cost;
    s.f = f;
    s.best_q = 0;
    *cost = c0;
    *f = *f0;
    fs[0] = *f0;
    for (i = 1; i <= SIDE_SEGMENTS; i++)
        if (side_eval(&s, i * seg, &c, &fs[i]) != 0)
            return (pepfap_q14_t)((long)sign * s.best_q);
    for (i = 0; i < SIDE_SEGMENTS; i++) {
        double t = segment_minimiser(pb, (double)(i * seg), &fs[i], (double)((i + 1) * seg), &fs[i + 1]);
        q = lround(t);
        if (q > i * seg && q < (i + 1) * seg && side_eval(&s, q, &c, &ft) != 0)
            return (pepfap_q14_t)((long)sign * s.best_q);
    }
    a = s.best_q - seg < 0 ? 0 : s.best_q - seg;
    b = s.best_q + seg > 16384 ? 16384 : s.best_q + seg;
    if (side_golden(&s, &a, &b) != 0)
        return (pepfap_q14_t)((long)sign * s.best_q);
    for (q = a; q <= b; q++) /* the last few steps one by one */
        if (side_eval(&s, q, &c, &ft) != 0)
            return (pepfap_q14_t)((long)sign * s.best_q);
    side_ties(&s);
    return (pepfap_q14_t)((long)sign * s.best_q);
}

/* One step on the linear piece around p: the mapping is F = A p + b there (exactly, up to
 * rounding, as long as no coupled PEP changes sign and no FAP saturates), so the weighted least
 * squares over the non-zero values (each kept on its side of zero) is a small box-constrained
 * quadratic, solved by coordinate descent in double. Coordinate moves alone crawl along the
 * valleys where two PEPs drive the same FAPs (1.1 and 1.3 share the six brow FAPs); this step
 * goes straight to the bottom. Writes the rounded solution to *q. Returns 0, or -1. */
static int piece_step(const problem_t *pb, const pepfap_pep_frame_t *p, pepfap_pep_frame_t *q)
{
    static const double h = 0.0625; /* 1024 Q14 steps: rounding is noise of 0.5 / 1024 */
    double A[FIT_NUM_VALUES][PEPFAP_NUM_FAPS], Q[FIT_NUM_VALUES][FIT_NUM_VALUES], c[FIT_NUM_VALUES];
    double x[FIT_NUM_VALUES], lo[FIT_NUM_VALUES], hi[FIT_NUM_VALUES], r[PEPFAP_NUM_FAPS];
    pepfap_fap_frame_t f, fj;
    pepfap_pep_frame_t t = *p;
    double cost;
    unsigned i, j, n, it, active[FIT_NUM_VALUES], na = 0;
    if (eval(pb, p, &f, &cost) != 0)
        return -1;
    for (j = 0; j < FIT_NUM_VALUES; j++) {
        double v = (double)fit_get(p, j) / 16384.0, step;
        x[j] = v;
        if (v == 0.0)
            continue;
        active[na++] = j;
        lo[j] = v > 0.0 ? 0.0 : -1.0;
        hi[j] = v > 0.0 ? 1.0 : 0.0;
        /* One-sided difference toward zero (the piece is known to extend that way). */
        step = v > 0.0 ? -h : h;
        if (fabs(v) < h)
            step = -v;
        fit_set(&t, j, (pepfap_q14_t)lround((v + step) * 16384.0));
        if (eval(pb, &t, &fj, &cost) != 0)
            return -1;
        fit_set(&t, j, fit_get(p, j));
        for (n = 0; n < PEPFAP_NUM_FAPS; n++)
            A[j][n] = ((double)fj.value[n] - (double)f.value[n]) / step;
    }
    if (na == 0)
        return -1;
    /* Residual at p: r = F(p) - T; minimise sum w^2 (r + A dx)^2 + smooth sum (x - prev)^2. */
    for (n = 0; n < PEPFAP_NUM_FAPS; n++)
        r[n] = pb->m->driven[n] ? (double)f.value[n] - pb->t[n] : 0.0;
    for (i = 0; i < na; i++) {
        unsigned ji = active[i];
        c[i] = 0.0;
        for (n = 0; n < PEPFAP_NUM_FAPS; n++)
            if (pb->m->driven[n])
                c[i] += pb->m->weight[n] * pb->m->weight[n] * A[ji][n] * r[n];
        for (j = 0; j < na; j++) {
            unsigned jj = active[j];
            Q[i][j] = 0.0;
            for (n = 0; n < PEPFAP_NUM_FAPS; n++)
                if (pb->m->driven[n])
                    Q[i][j] += pb->m->weight[n] * pb->m->weight[n] * A[ji][n] * A[jj][n];
        }
        if (pb->prev && pb->o->smooth > 0.0) {
            Q[i][i] += pb->o->smooth;
            c[i] += pb->o->smooth * (x[ji] - (double)fit_get(pb->prev, ji) / 16384.0);
        }
    }
    /* Minimise 0.5 dx' Q dx + c' dx over the box, dx = x - x0. */
    {
        double dx[FIT_NUM_VALUES] = {0};
        for (it = 0; it < 4000; it++) {
            double moved = 0.0;
            for (i = 0; i < na; i++) {
                unsigned ji = active[i];
                double g = c[i], nx;
                if (!(Q[i][i] > 0.0))
                    continue;
                for (j = 0; j < na; j++)
                    g += Q[i][j] * dx[j];
                nx = x[ji] + dx[i] - g / Q[i][i];
                nx = nx < lo[ji] ? lo[ji] : nx > hi[ji] ? hi[ji] : nx;
                moved += fabs(nx - x[ji] - dx[i]);
                dx[i] = nx - x[ji];
            }
            if (moved < 1e-9)
                break;
        }
        *q = *p;
        for (i = 0; i < na; i++)
            fit_set(q, active[i], (pepfap_q14_t)lround((x[active[i]] + dx[i]) * 16384.0));
    }
    return 0;
}

static int fit_from(const fit_model_t *m, const fit_opts_t *o, const pepfap_fap_frame_t *target,
                    const pepfap_pep_frame_t *start, const pepfap_pep_frame_t *prev, pepfap_pep_frame_t *out,
                    pepfap_fap_frame_t *recon, double *cost_out)
{
    problem_t pb;
    pepfap_pep_frame_t p;
    pepfap_fap_frame_t f0;
    double best;
    unsigned n, j, sweep;
    int changed = 1;

    pb.m = m;
    pb.o = o;
    pb.target = target;
    pb.prev = prev;
    for (n = 1; n <= PEPFAP_NUM_FAPS; n++)
        pb.t[n - 1] = m->driven[n - 1] ? fit_target(target, n) : 0.0;
    if (start)
        p = *start;
    else
        memset(&p, 0, sizeof p);
    if (eval(&pb, &p, recon, &best) != 0)
        return -1;
    for (sweep = 0; sweep < o->sweeps && changed; sweep++) {
        changed = 0;
        for (j = 0; j < FIT_NUM_VALUES; j++) {
            pepfap_q14_t keep = fit_get(&p, j), qs[2];
            double c0, cs[2];
            pepfap_fap_frame_t fs[2];
            int side;
            fit_set(&p, j, 0);
            if (eval(&pb, &p, &f0, &c0) != 0)
                return -1;
            for (side = 0; side < 2; side++)
                qs[side] = side_search(&pb, &p, j, side ? -1 : 1, &f0, c0, &cs[side], &fs[side]);
            side = cs[1] < cs[0] ? 1 : 0;
            /* Strictly better only (so the search ends); on a tie far away the value nearer 0
             * wins, which decides the PEP values the FAPs cannot see (4.1 < 0 moves nothing). */
            if (cs[side] < best - 1e-12 * (1.0 + best) ||
                (cs[side] <= best && qs[side] != keep && abs(qs[side] - keep) > 2048 &&
                 abs(qs[side]) < abs(keep))) { /* a long run of equal cost: nearer 0 */
                if (qs[side] != keep)
                    changed = 1;
                best = cs[side];
                keep = qs[side];
                *recon = fs[side];
            }
            fit_set(&p, j, keep);
        }
        {
            pepfap_pep_frame_t q;
            pepfap_fap_frame_t fq;
            double cq;
            if (piece_step(&pb, &p, &q) == 0 && eval(&pb, &q, &fq, &cq) == 0 &&
                cq < best - 1e-12 * (1.0 + best)) {
                p = q;
                best = cq;
                *recon = fq;
                changed = 1;
            }
        }
    }
    *out = p;
    if (eval(&pb, &p, recon, &best) != 0)
        return -1;
    *cost_out = best;
    return (int)sweep;
}

/* The mapping is not convex (each value has a slope per side, couplings clamp), so the search
 * runs from two starts and keeps the better end: the given start (the previous frame, for a
 * smooth track) and each value from its own key FAP. */
int fit_frame(const fit_model_t *m, const fit_opts_t *o, const pepfap_fap_frame_t *target,
              const pepfap_pep_frame_t *start, const pepfap_pep_frame_t *prev, pepfap_pep_frame_t *out,
              pepfap_fap_frame_t *recon)
{
    pepfap_pep_frame_t ks, p2;
    pepfap_fap_frame_t r2;
    double c1, c2;
    int s1, s2;
    s1 = fit_from(m, o, target, start, prev, out, recon, &c1);
    if (s1 < 0)
        return -1;
    key_start(m, target, &ks);
    s2 = fit_from(m, o, target, &ks, prev, &p2, &r2, &c2);
    if (s2 < 0)
        return -1;
    if (c2 < c1) {
        *out = p2;
        *recon = r2;
    }
    return s1 + s2;
}
