/* SPDX-License-Identifier: Zlib */
/*
 * face3d: the head mesh generated from the feature points of face.c, and its FAP deformation.
 * See face3d.h. No libc, no <math.h>: also built freestanding for WebAssembly.
 */
#include "face3d.h"

/* ---- small maths ------------------------------------------------------------------------------ */
#define PI_F 3.14159265f

static float sqrt_f(float v) { return v > 0.0f ? __builtin_sqrtf(v) : 0.0f; }
static float abs_f(float v) { return v < 0.0f ? -v : v; }
static float clamp_f(float v, float lo, float hi) { return v < lo ? lo : v > hi ? hi : v; }
static float smooth01(float t)
{
    t = clamp_f(t, 0.0f, 1.0f);
    return t * t * (3.0f - 2.0f * t);
}
/* (1 - t^2)^2 for |t| < 1, else 0: the falloff of every FAP and of the shape bumps */
static float bell(float t)
{
    float u = 1.0f - t * t;
    return u > 0.0f ? u * u : 0.0f;
}
static float bell2(float tx, float ty) { return bell(sqrt_f(tx * tx + ty * ty)); }

/* sin/cos for any angle: reduce to [-pi, pi], then to [-pi/2, pi/2], then a Taylor series. */
static float reduce_angle(float a)
{
    int k;
    for (k = 0; k < 64 && a > PI_F; k++)
        a -= 2.0f * PI_F;
    for (k = 0; k < 64 && a < -PI_F; k++)
        a += 2.0f * PI_F;
    return a;
}
static float sin_series(float a)
{
    float a2 = a * a;
    return a * (1.0f - a2 / 6.0f * (1.0f - a2 / 20.0f * (1.0f - a2 / 42.0f * (1.0f - a2 / 72.0f))));
}
static float sin_f(float a)
{
    a = reduce_angle(a);
    if (a > PI_F / 2.0f)
        a = PI_F - a;
    else if (a < -PI_F / 2.0f)
        a = -PI_F - a;
    return sin_series(a);
}
static float cos_f(float a)
{
    float a2, sign = 1.0f;
    a = reduce_angle(a);
    if (a < 0.0f)
        a = -a;
    if (a > PI_F / 2.0f) {
        a = PI_F - a;
        sign = -1.0f;
    }
    a2 = a * a; /* cos(0) is exactly 1: the neutral pose is exact */
    return sign * (1.0f - a2 / 2.0f * (1.0f - a2 / 12.0f * (1.0f - a2 / 30.0f * (1.0f - a2 / 56.0f * (1.0f - a2 / 90.0f)))));
}

/* Catmull-Rom through (x[i], y[i]) (x increasing), clamped at both ends. */
static float curve(const float *xs, const float *ys, int n, float x)
{
    int i;
    float t, p0, p1, p2, p3, t2, t3;
    if (x <= xs[0])
        return ys[0];
    if (x >= xs[n - 1])
        return ys[n - 1];
    for (i = 0; i + 2 < n && x > xs[i + 1]; i++)
        ;
    t = (x - xs[i]) / (xs[i + 1] - xs[i]);
    p1 = ys[i];
    p2 = ys[i + 1];
    p0 = i > 0 ? ys[i - 1] : 2.0f * p1 - p2;
    p3 = i + 2 < n ? ys[i + 2] : 2.0f * p2 - p1;
    /* uniform Catmull-Rom on values; the knots are close enough to even for a smooth profile */
    t2 = t * t;
    t3 = t2 * t;
    return 0.5f * (2.0f * p1 + (p2 - p0) * t + (2.0f * p0 - 5.0f * p1 + 4.0f * p2 - p3) * t2 +
                   (3.0f * p1 - p0 - 3.0f * p2 + p3) * t3);
}

/* ---- the head's shape ----------------------------------------------------------------------- */
#define CROWN_Y 14.0f
#define BOTTOM_Y 206.0f
#define DOME_Y 62.0f

/* Half width, front depth (z of the midline) and back depth of the head's cross-section at y. */
static const float prof_y[] = {62, 80, 100, 118, 135, 150, 160, 170, 180, 190, 196, 201, 206};
static const float prof_w[] = {55, 58.5f, 60.5f, 60.5f, 58, 54, 50, 46.8f, 40, 31, 24, 15, 0};
static const float prof_f[] = {70, 73, 74, 74, 73.5f, 72, 70, 66, 61, 54, 48, 38, 0};
static const float prof_b[] = {90, 96, 97, 92, 80, 66, 56, 44, 34, 26, 21, 14, 0};
#define PROF_N ((int)(sizeof prof_y / sizeof prof_y[0]))

static float dome(float y)
{
    float t = (DOME_Y - y) / (DOME_Y - CROWN_Y);
    return sqrt_f(1.0f - t * t);
}
static float head_w(float y) { return y < DOME_Y ? 55.0f * dome(y) : curve(prof_y, prof_w, PROF_N, y); }
static float head_f(float y) { return y < DOME_Y ? 70.0f * dome(y) : curve(prof_y, prof_f, PROF_N, y); }
static float head_b(float y) { return y < DOME_Y ? 90.0f * dome(y) : curve(prof_y, prof_b, PROF_N, y); }

/* Depth of the front surface (a superellipse-like section) at x, y before the features. */
static float front_base(float x, float y)
{
    float w = head_w(y), u, u2;
    if (w < 0.01f)
        return 0.0f;
    u = clamp_f((x - 100.0f) / w, -1.0f, 1.0f);
    u2 = u * u;
    return head_f(y) * (0.5f * sqrt_f(1.0f - u2) + 0.5f * sqrt_f(sqrt_f(1.0f - u2 * u2)));
}

/* The mouth line and the lips' outer contours (face.c points), y as a function of x. */
static float mouth_line(const face_points_t *f, float x)
{
    float dx = x - 100.0f, hw = f->p[FACE_P_2_4].x - 100.0f;
    float t = clamp_f(dx / hw, -1.0f, 1.0f), corner = f->p[FACE_P_2_4].y - f->p[FACE_P_2_2].y;
    /* beyond the corners the line returns to the middle's height (the grid row's) */
    return f->p[FACE_P_2_2].y + corner * t * t * (1.0f - smooth01((abs_f(dx) - hw) / 10.0f));
}
static float lip_outer(const face_points_t *f, int lower, float x)
{
    float xs[5], ys[5];
    static const uint8_t up[5] = {FACE_P_8_4, FACE_P_8_6, FACE_P_8_1, FACE_P_8_5, FACE_P_8_3};
    static const uint8_t lo[5] = {FACE_P_8_4, FACE_P_8_8, FACE_P_8_2, FACE_P_8_7, FACE_P_8_3};
    int i;
    for (i = 0; i < 5; i++) {
        const face_point_t *p = &f->p[lower ? lo[i] : up[i]];
        xs[i] = p->x;
        ys[i] = p->y;
    }
    return curve(xs, ys, 5, x);
}

/* Eye e (0 left, 1 right): corners, centre and lid amplitudes from the feature points. */
typedef struct {
    float x_in, y_in, x_out, y_out, xc, up_amp, lo_amp, hw;
} eye_geo_t;

static void eye_geo(const face_points_t *f, int e, eye_geo_t *g)
{
    const face_point_t *in = &f->p[e ? FACE_P_3_12 : FACE_P_3_11];
    const face_point_t *out = &f->p[e ? FACE_P_3_8 : FACE_P_3_7];
    const face_point_t *c = &f->p[e ? FACE_P_3_6 : FACE_P_3_5];
    float yl;
    g->x_in = in->x;
    g->y_in = in->y;
    g->x_out = out->x;
    g->y_out = out->y;
    g->xc = c->x;
    g->hw = abs_f(out->x - in->x) / 2.0f;
    yl = in->y + (out->y - in->y) * (c->x - in->x) / (out->x - in->x);
    g->up_amp = yl - f->p[e ? FACE_P_3_2 : FACE_P_3_1].y;
    g->lo_amp = f->p[e ? FACE_P_3_4 : FACE_P_3_3].y - yl;
}
static float eye_line(const eye_geo_t *g, float x)
{
    float t = clamp_f((x - g->x_in) / (g->x_out - g->x_in), 0.0f, 1.0f);
    return g->y_in + (g->y_out - g->y_in) * t;
}
/* 1 at the eye's middle, 0 at and beyond the corners (the lids' shape) */
static float eye_span(const eye_geo_t *g, float x)
{
    float t = (x - g->xc) / g->hw;
    return t * t < 1.0f ? 1.0f - t * t : 0.0f;
}

/* Features on the front surface: brow ridge, nose, lips, chin, cheekbones. */
static float features(float x, float y)
{
    float dx = x - 100.0f, ax = abs_f(dx), z = 0.0f;
    float t, h, w;
    z += 3.0f * bell((y - 83.0f) / 9.0f) * bell(ax / 48.0f);
    /* nose: a ridge from the bridge to the tip 9.3, then back to the base 9.15 */
    if (y > 88.0f && y < 140.0f) {
        if (y <= 131.0f) {
            t = (y - 88.0f) / 43.0f;
            h = 4.0f + 18.0f * t * t * (0.5f + 0.5f * t);
            w = 6.0f + 6.0f * t;
        } else {
            t = (y - 131.0f) / 9.0f;
            h = 22.0f * (1.0f - t * t);
            w = 12.0f;
        }
        z += h * bell(ax / w);
    }
    z += 4.5f * bell2((ax - 9.0f) / 5.5f, (y - 133.5f) / 5.0f); /* nose wings */
    /* lips: upper and lower bulge with a groove along the mouth line */
    z += bell(ax / 23.0f) * (4.0f * bell((y - 154.8f) / 5.5f) + 3.6f * bell((y - 162.3f) / 6.0f) -
                             1.0f * bell((y - 158.0f) / 2.2f));
    z -= 2.0f * bell2((ax - 23.0f) / 5.0f, (y - 158.5f) / 5.0f); /* mouth corners */
    z += 4.0f * bell2(dx / 16.0f, (y - 183.0f) / 12.0f);       /* chin */
    z += 3.0f * bell2((ax - 33.0f) / 16.0f, (y - 120.0f) / 12.0f); /* cheekbones */
    return z;
}

/* ---- building ------------------------------------------------------------------------------- */
#define N_FRONT 96
#define N_BACK 48
#define NCOL (N_FRONT + N_BACK)
#define MAX_ROWS 100

typedef struct {
    face3d_t *m;
    face_points_t f;
    eye_geo_t eg[2];
    int overflow;
} builder_t;

static uint32_t add_vert(builder_t *b, float x, float y, float z, uint8_t part)
{
    face3d_t *m = b->m;
    uint32_t i = m->nverts;
    if (i >= FACE3D_MAX_VERTS) {
        b->overflow = 1;
        return 0;
    }
    m->pos0[i][0] = x;
    m->pos0[i][1] = y;
    m->pos0[i][2] = z;
    m->part[i] = part;
    m->side[i] = 0xFFu;
    m->jaw_w[i] = 0.0f;
    m->lid_w[i] = 0.0f;
    m->weld[i] = i;
    m->col[i][0] = m->col[i][1] = m->col[i][2] = 200;
    m->col[i][3] = 40;
    m->nverts = i + 1u;
    return i;
}

static void set_col(face3d_t *m, uint32_t i, int r, int g, int bl, int shine)
{
    m->col[i][0] = (uint8_t)clamp_f((float)r, 0.0f, 255.0f);
    m->col[i][1] = (uint8_t)clamp_f((float)g, 0.0f, 255.0f);
    m->col[i][2] = (uint8_t)clamp_f((float)bl, 0.0f, 255.0f);
    m->col[i][3] = (uint8_t)shine;
}

static void add_tri(builder_t *b, uint32_t a, uint32_t c, uint32_t d)
{
    face3d_t *m = b->m;
    if (m->ntris >= FACE3D_MAX_TRIS) {
        b->overflow = 1;
        return;
    }
    m->tri[m->ntris][0] = a;
    m->tri[m->ntris][1] = c;
    m->tri[m->ntris][2] = d;
    m->ntris++;
}

/* Turns triangles [from, to) so that they face away from centre (the part is star-shaped around
 * it); centre_y < 0: the neck, whose centre is on its axis at the triangle's own height. Drops
 * degenerate triangles (the poles of the grid). */
static void orient_all(builder_t *b, uint32_t from, const float centre[3], int as_one);
static void orient(builder_t *b, uint32_t from, const float centre[3]) { orient_all(b, from, centre, 0); }

/* as_one: the triangles form one consistently wound grid; turn them all by the majority (a steep
 * or overhanging bit, such as the side of the nose, may face away from the centre). */
static void orient_all(builder_t *b, uint32_t from, const float centre[3], int as_one)
{
    face3d_t *m = b->m;
    uint32_t t, out = from;
    float total = 0.0f;
    if (as_one)
        for (t = from; t < m->ntris; t++) {
            const uint32_t *v = m->tri[t];
            const float *p0 = m->pos0[v[0]], *p1 = m->pos0[v[1]], *p2 = m->pos0[v[2]];
            float e1[3], e2[3], n[3], c[3];
            int k;
            for (k = 0; k < 3; k++) {
                e1[k] = p1[k] - p0[k];
                e2[k] = p2[k] - p0[k];
                c[k] = (p0[k] + p1[k] + p2[k]) / 3.0f;
            }
            n[0] = e1[1] * e2[2] - e1[2] * e2[1];
            n[1] = e1[2] * e2[0] - e1[0] * e2[2];
            n[2] = e1[0] * e2[1] - e1[1] * e2[0];
            total += n[0] * (c[0] - centre[0]) + n[1] * (c[1] - centre[1]) + n[2] * (c[2] - centre[2]);
        }
    for (t = from; t < m->ntris; t++) {
        uint32_t *v = m->tri[t];
        const float *p0 = m->pos0[v[0]], *p1 = m->pos0[v[1]], *p2 = m->pos0[v[2]];
        float e1[3], e2[3], n[3], c[3], d;
        int k;
        for (k = 0; k < 3; k++) {
            e1[k] = p1[k] - p0[k];
            e2[k] = p2[k] - p0[k];
            c[k] = (p0[k] + p1[k] + p2[k]) / 3.0f;
        }
        n[0] = e1[1] * e2[2] - e1[2] * e2[1];
        n[1] = e1[2] * e2[0] - e1[0] * e2[2];
        n[2] = e1[0] * e2[1] - e1[1] * e2[0];
        if (n[0] * n[0] + n[1] * n[1] + n[2] * n[2] < 1e-8f)
            continue;
        d = as_one ? total
                   : n[0] * (c[0] - centre[0]) + (centre[1] < 0.0f ? 0.0f : n[1] * (c[1] - centre[1])) +
                         n[2] * (c[2] - centre[2]);
        m->tri[out][0] = v[0];
        if (d < 0.0f) {
            m->tri[out][1] = v[2];
            m->tri[out][2] = v[1];
        } else {
            m->tri[out][1] = v[1];
            m->tri[out][2] = v[2];
        }
        out++;
    }
    m->ntris = out;
}

/* An ellipsoid around c with semi-axes s, poles along z; returns its first vertex. */
static uint32_t add_ellipsoid(builder_t *b, const float c[3], const float s[3], int rings, int segs,
                              uint8_t part, const uint8_t rgb[4])
{
    uint32_t first = b->m->nverts, t0 = b->m->ntris;
    int i, j;
    for (i = 0; i <= rings; i++) {
        float th = PI_F * (float)i / (float)rings;
        for (j = 0; j < segs; j++) {
            float ph = 2.0f * PI_F * (float)j / (float)segs;
            uint32_t v = add_vert(b, c[0] + s[0] * sin_f(th) * cos_f(ph), c[1] + s[1] * sin_f(th) * sin_f(ph),
                                  c[2] + s[2] * cos_f(th), part);
            set_col(b->m, v, rgb[0], rgb[1], rgb[2], rgb[3]);
        }
    }
    for (i = 0; i < rings; i++)
        for (j = 0; j < segs; j++) {
            uint32_t a = first + (uint32_t)(i * segs + j), a2 = first + (uint32_t)(i * segs + (j + 1) % segs);
            add_tri(b, a, a2, a + (uint32_t)segs);
            add_tri(b, a2, a2 + (uint32_t)segs, a + (uint32_t)segs);
        }
    orient(b, t0, c);
    return first;
}

/* The brow e's centre line y and half thickness at x (0 outside it). */
static int brow_at(const face_points_t *f, int e, float x, float *y, float *hw)
{
    static const uint8_t pts[2][3] = {{FACE_P_4_1, FACE_P_4_3, FACE_P_4_5}, {FACE_P_4_6, FACE_P_4_4, FACE_P_4_2}};
    float xs[3], ys[3], t, inner;
    int k;
    for (k = 0; k < 3; k++) {
        xs[k] = f->p[pts[e][k]].x;
        ys[k] = f->p[pts[e][k]].y;
    }
    if (xs[0] > xs[2]) { /* x increasing */
        float tx = xs[0], ty = ys[0];
        xs[0] = xs[2], ys[0] = ys[2], xs[2] = tx, ys[2] = ty;
    }
    if (x < xs[0] || x > xs[2])
        return 0;
    t = (x - xs[0]) / (xs[2] - xs[0]);
    inner = e ? t : 1.0f - t;
    *y = curve(xs, ys, 3, x);
    *hw = (1.3f + 1.2f * inner) * (t < 0.06f || t > 0.94f ? 0.6f : 1.0f);
    return 1;
}

/* Skin colour at a neutral point: skin, lips, hair, blush, nostrils. */
static void skin_colour(builder_t *b, uint32_t v, int upper_side, int lash)
{
    const face_points_t *f = &b->f;
    const float *p = b->m->pos0[v];
    float x = p[0], y = p[1], z = p[2], dx = x - 100.0f, ax = abs_f(dx);
    float r = 226.0f, g = 172.0f, bl = 142.0f, a, hair, hl;
    int shine = 40;
    /* lips: between the outer contour and the mouth line */
    if (z > 30.0f && ax < 23.0f && y > 145.0f && y < 172.0f) {
        float edge = upper_side ? (y - lip_outer(f, 0, x)) : (lip_outer(f, 1, x) - y);
        a = clamp_f(edge / 1.4f + 0.5f, 0.0f, 1.0f) * clamp_f((22.0f - ax) / 1.5f, 0.0f, 1.0f);
        r += a * (180.0f - r);
        g += a * (78.0f - g);
        bl += a * (84.0f - bl);
        shine += (int)(a * 80.0f);
    }
    /* blush on the cheekbones */
    a = 0.22f * bell2((ax - 32.0f) / 13.0f, (y - 126.0f) / 10.0f);
    r += a * (236.0f - r);
    g += a * (130.0f - g);
    bl += a * (124.0f - bl);
    /* nostrils */
    a = 0.8f * bell2((ax - 4.8f) / 2.8f, (y - 137.0f) / 1.6f);
    r += a * (92.0f - r);
    g += a * (48.0f - g);
    bl += a * (44.0f - bl);
    /* hair: above the hairline on the front, above the ears at the sides, most of the back */
    if (z >= 0.0f) {
        float frac = clamp_f(ax / 58.0f, 0.0f, 1.0f);
        hl = 46.0f + 36.0f * frac * frac;
        if (z < 25.0f)
            hl = hl > 84.0f ? hl : 84.0f - (z / 25.0f) * (84.0f - hl);
    } else {
        hl = 84.0f + 62.0f * clamp_f(-z / 60.0f, 0.0f, 1.0f);
    }
    hair = clamp_f((hl - y) / 3.5f + 0.5f, 0.0f, 1.0f);
    r += hair * (74.0f - r);
    g += hair * (52.0f - g);
    bl += hair * (40.0f - bl);
    if (hair > 0.5f)
        shine = 25;
    /* under the brow ribbons: the brows' colour, so that a stretched brow still shows */
    if (z > 20.0f) {
        int e;
        for (e = 0; e < 2; e++) {
            float yb, hw;
            if (brow_at(f, e, x, &yb, &hw)) {
                a = clamp_f((hw - abs_f(y - yb)) / 1.2f + 0.5f, 0.0f, 1.0f) * 0.85f;
                r += a * (62.0f - r);
                g += a * (43.0f - g);
                bl += a * (33.0f - bl);
            }
        }
    }
    if (lash == 1) { /* upper lid edge: the lash line */
        r = 58.0f, g = 40.0f, bl = 34.0f;
    } else if (lash == 2) {
        r *= 0.86f, g *= 0.8f, bl *= 0.8f;
    }
    set_col(b->m, v, (int)r, (int)g, (int)bl, shine);
}

/* z of the face at (x, y) for a front vertex: base + features, sunk into the eye sockets. */
static float front_z(builder_t *b, float x, float y, float *lid_w, int *eye)
{
    face3d_t *m = b->m;
    float z = front_base(x, y) + features(x, y);
    int e;
    *lid_w = 0.0f;
    *eye = -1;
    for (e = 0; e < 2; e++) {
        float ex = x - m->eye_c[e][0], ey = y - m->eye_c[e][1], d = sqrt_f(ex * ex + ey * ey);
        if (d < 18.0f) {
            float w = 1.0f - smooth01((d - 10.0f) / 8.0f);
            float zs = m->eye_c[e][2] + sqrt_f(m->lid_r * m->lid_r - d * d);
            z += w * (zs - z);
            *lid_w = w;
            *eye = e;
        }
    }
    return z;
}

/* Jaw weight of a skin vertex at a neutral point. */
static float jaw_weight(float x, float y, float z, int upper_side)
{
    float ax = abs_f(x - 100.0f);
    float tx = smooth01((ax - 8.0f) / 30.0f);
    float w = smooth01((y - (150.0f + 8.0f * tx)) / (8.0f + 12.0f * tx));
    if (upper_side)
        w *= smooth01((ax - 9.0f) / 12.0f);
    return w * smooth01((z + 15.0f) / 30.0f);
}

static const uint8_t eye_rgb[4] = {244, 242, 236, 220};

static void build_eyeball(builder_t *b, int e)
{
    face3d_t *m = b->m;
    /* rings: pole, half pupil, pupil edge (x2: pupil / iris colour), iris, iris edge (x2), sclera */
    float th_iris = 0.0f, th_pupil;
    const int segs = 24;
    static const float fixed_deg[] = {45, 62, 80, 100, 125, 150, 180};
    float ring_th[16];
    uint8_t ring_k[16], ring_c[16]; /* colour: 0 pupil, 1 iris, 2 limbus, 3 sclera */
    int nr = 0, i, j;
    uint32_t first = m->nverts, t0 = m->ntris;
    th_pupil = 2.0f * (m->pupil_r0 / m->eye_r) / (1.0f + sqrt_f(1.0f - (m->pupil_r0 / m->eye_r) * (m->pupil_r0 / m->eye_r)));
    th_iris = 2.0f * (m->iris_r / m->eye_r) / (1.0f + sqrt_f(1.0f - (m->iris_r / m->eye_r) * (m->iris_r / m->eye_r)));
    /* (2 sin / (1 + cos) = 2 tan(th/2) ~ th for small angles: close enough, and no asin needed) */
    ring_th[nr] = 0.0f, ring_k[nr] = 1, ring_c[nr++] = 0;
    ring_th[nr] = 0.5f * th_pupil, ring_k[nr] = 2, ring_c[nr++] = 0;
    ring_th[nr] = th_pupil, ring_k[nr] = 3, ring_c[nr++] = 0;
    ring_th[nr] = th_pupil, ring_k[nr] = 3, ring_c[nr++] = 1;
    ring_th[nr] = 0.6f * th_iris + 0.4f * th_pupil, ring_k[nr] = 0, ring_c[nr++] = 1;
    ring_th[nr] = th_iris, ring_k[nr] = 0, ring_c[nr++] = 2;
    ring_th[nr] = th_iris, ring_k[nr] = 0, ring_c[nr++] = 3;
    for (i = 0; i < (int)(sizeof fixed_deg / sizeof fixed_deg[0]); i++)
        ring_th[nr] = fixed_deg[i] * PI_F / 180.0f, ring_k[nr] = 0, ring_c[nr++] = 3;
    m->eye_first[e] = first;
    for (i = 0; i < nr; i++) {
        for (j = 0; j < segs; j++) {
            float ph = 2.0f * PI_F * (float)j / (float)segs, th = ring_th[i];
            uint32_t v = add_vert(b, m->eye_c[e][0] + m->eye_r * sin_f(th) * cos_f(ph),
                                  m->eye_c[e][1] + m->eye_r * sin_f(th) * sin_f(ph),
                                  m->eye_c[e][2] + m->eye_r * cos_f(th), (uint8_t)(FACE3D_EYE_L + e));
            uint32_t k = v - first;
            if (k < 512) {
                m->eye_theta[e][k] = th;
                m->eye_phi[e][k] = ph;
                m->eye_pupil[e][k] = ring_k[i];
            }
            if (ring_c[i] == 0)
                set_col(m, v, 16, 14, 14, 240);
            else if (ring_c[i] == 1)
                set_col(m, v, 84, 118, 160, 230);
            else if (ring_c[i] == 2)
                set_col(m, v, 44, 66, 96, 230);
            else
                set_col(m, v, eye_rgb[0], eye_rgb[1], eye_rgb[2], eye_rgb[3]);
            /* the second copy of a ring shares the first copy's normal */
            if (i > 0 && ring_th[i] == ring_th[i - 1])
                m->weld[v] = v - (uint32_t)segs;
        }
    }
    m->eye_count[e] = m->nverts - first;
    for (i = 0; i + 1 < nr; i++) {
        if (ring_th[i + 1] == ring_th[i])
            continue; /* a colour seam: no triangles between the two copies */
        for (j = 0; j < segs; j++) {
            uint32_t a = first + (uint32_t)(i * segs + j), a2 = first + (uint32_t)(i * segs + (j + 1) % segs);
            uint32_t c = first + (uint32_t)((i + 1) * segs + j), c2 = first + (uint32_t)((i + 1) * segs + (j + 1) % segs);
            add_tri(b, a, a2, c);
            add_tri(b, a2, c2, c);
        }
    }
    orient(b, t0, m->eye_c[e]);
    m->fp[e ? FACE_P_3_6 : FACE_P_3_5] = first; /* the front pole: the pupil's centre */
}

/* A band of teeth along the dental arch: front face from y0 to y1 and the biting edge (depth dd
 * back) at y_edge. */
static void build_teeth(builder_t *b, float zt, float y0, float y1, int lower)
{
    const int segs = 14;
    uint32_t first = b->m->nverts, t0 = b->m->ntris;
    float centre[3];
    int j;
    uint8_t part = lower ? FACE3D_TEETH_L : FACE3D_TEETH_U;
    for (j = 0; j <= segs; j++) {
        float ph = (-75.0f + 150.0f * (float)j / (float)segs) * PI_F / 180.0f;
        float x = 100.0f + 17.0f * sin_f(ph), z = zt - 13.0f * (1.0f - cos_f(ph));
        float bx = 100.0f + 14.5f * sin_f(ph), bz = zt - 2.5f - 11.0f * (1.0f - cos_f(ph));
        float edge = lower ? y0 : y1;
        uint32_t v;
        v = add_vert(b, x, y0, z, part);
        set_col(b->m, v, 240, 236, 224, 150);
        v = add_vert(b, x, y1, z, part);
        set_col(b->m, v, 240, 236, 224, 150);
        v = add_vert(b, bx, edge, bz, part);
        set_col(b->m, v, 226, 222, 208, 120);
        /* a slight gap between teeth: darken every other column's front a little */
        if (j % 2) {
            b->m->col[v - 1][0] = 228, b->m->col[v - 2][0] = 228;
        }
    }
    for (j = 0; j < segs; j++) {
        uint32_t a = first + (uint32_t)(3 * j), n = a + 3u;
        add_tri(b, a, n, a + 1u);
        add_tri(b, n, n + 1u, a + 1u);
        if (lower) {
            add_tri(b, a, n, a + 2u);
            add_tri(b, n, n + 2u, a + 2u);
        } else {
            add_tri(b, a + 1u, n + 1u, a + 2u);
            add_tri(b, n + 1u, n + 2u, a + 2u);
        }
    }
    centre[0] = 100.0f;
    centre[1] = (y0 + y1) / 2.0f;
    centre[2] = zt - 13.0f;
    orient(b, t0, centre);
}

static void build_brow(builder_t *b, int e)
{
    static const uint8_t pts[2][3] = {{FACE_P_4_1, FACE_P_4_3, FACE_P_4_5}, {FACE_P_4_2, FACE_P_4_4, FACE_P_4_6}};
    const face_points_t *f = &b->f;
    const int segs = 14;
    float xs[3], ys[3], head_c[3] = {100.0f, 110.0f, -5.0f};
    uint32_t first = b->m->nverts, t0 = b->m->ntris;
    int j, k;
    for (k = 0; k < 3; k++) {
        /* x increasing for the curve */
        const face_point_t *p = &f->p[pts[e][e ? 2 - k : k]];
        xs[k] = p->x;
        ys[k] = p->y;
    }
    for (j = 0; j <= segs; j++) {
        float t = (float)j / (float)segs, x = xs[0] + (xs[2] - xs[0]) * t, y = curve(xs, ys, 3, x);
        /* thick at the inner end, thin at the outer one */
        float inner = e ? t : 1.0f - t;
        float hwid = 1.0f + 1.2f * inner * (1.0f - 0.0f) + 0.3f;
        float lw, z;
        int eye, s;
        if (j == 0 || j == segs)
            hwid *= 0.5f;
        for (s = -1; s <= 1; s += 2) {
            float yy = y + (float)s * hwid;
            uint32_t v;
            z = front_z(b, x, yy, &lw, &eye) + 0.7f;
            v = add_vert(b, x, yy, z, FACE3D_BROW_PART);
            set_col(b->m, v, 62, 43, 33, 20);
            b->m->side[v] = FACE3D_MOUTH_UP | FACE3D_EYEL_UP | FACE3D_EYER_UP;
        }
    }
    for (j = 0; j < segs; j++) {
        uint32_t a = first + (uint32_t)(2 * j);
        add_tri(b, a, a + 2u, a + 1u);
        add_tri(b, a + 2u, a + 3u, a + 1u);
    }
    orient(b, t0, head_c);
}

/* Each brow vertex: the front skin triangle under it (in x, y) and its barycentric coordinates. */
static void attach_brows(builder_t *b)
{
    face3d_t *m = b->m;
    uint32_t k, t;
    for (k = 0; k < m->brow_count && k < 64; k++) {
        const float *p = m->pos0[m->brow_first + k];
        m->brow_tri[k] = 0xFFFFFFFFu;
        for (t = 0; t < m->ntris; t++) {
            const uint32_t *v = m->tri[t];
            const float *a = m->pos0[v[0]], *c = m->pos0[v[1]], *d = m->pos0[v[2]];
            float det, l0, l1, l2;
            if (m->part[v[0]] != FACE3D_SKIN || a[2] < 20.0f)
                continue;
            det = (c[1] - d[1]) * (a[0] - d[0]) + (d[0] - c[0]) * (a[1] - d[1]);
            if (abs_f(det) < 1e-9f)
                continue;
            l0 = ((c[1] - d[1]) * (p[0] - d[0]) + (d[0] - c[0]) * (p[1] - d[1])) / det;
            l1 = ((d[1] - a[1]) * (p[0] - d[0]) + (a[0] - d[0]) * (p[1] - d[1])) / det;
            l2 = 1.0f - l0 - l1;
            if (l0 >= -1e-4f && l1 >= -1e-4f && l2 >= -1e-4f) {
                m->brow_tri[k] = t;
                m->brow_bary[k][0] = l0, m->brow_bary[k][1] = l1, m->brow_bary[k][2] = l2;
                break;
            }
        }
    }
}

/* Every vertex back at its neutral place. */
static void reset_pose(face3d_t *m)
{
    uint32_t k;
    for (k = 0; k < m->nverts; k++) {
        m->pos[k][0] = m->pos0[k][0];
        m->pos[k][1] = m->pos0[k][1];
        m->pos[k][2] = m->pos0[k][2];
    }
}

/* Puts the brow vertices back on their skin triangles (after the skin moved). */
static void place_brows(face3d_t *m)
{
    uint32_t k;
    int c;
    for (k = 0; k < m->brow_count && k < 64; k++) {
        uint32_t t = m->brow_tri[k], vi = m->brow_first + k;
        const float *a, *bb, *d;
        float e1[3], e2[3], n[3], l;
        if (t == 0xFFFFFFFFu)
            continue;
        a = m->pos[m->tri[t][0]], bb = m->pos[m->tri[t][1]], d = m->pos[m->tri[t][2]];
        for (c = 0; c < 3; c++) {
            e1[c] = bb[c] - a[c];
            e2[c] = d[c] - a[c];
        }
        n[0] = e1[1] * e2[2] - e1[2] * e2[1];
        n[1] = e1[2] * e2[0] - e1[0] * e2[2];
        n[2] = e1[0] * e2[1] - e1[1] * e2[0];
        l = sqrt_f(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        for (c = 0; c < 3; c++)
            m->pos[vi][c] = m->brow_bary[k][0] * a[c] + m->brow_bary[k][1] * bb[c] + m->brow_bary[k][2] * d[c] +
                            (l > 0.0f ? 0.6f * n[c] / l : 0.0f);
    }
}

/* The skin grid: rows from the crown to the chin (one of them on the eye line, one on the mouth
 * line), columns around the head (N_FRONT on the face, N_BACK behind). Node (i, j) sits at
 * (nx, ny); cut nodes get a second vertex (dup) for the lower side of the cut; taken marks a
 * node that holds a feature point (1 + its index in on_cut[], or 100 + its index in others[]). */
typedef struct {
    float row_y[MAX_ROWS], col_th[NCOL];
    float nx[MAX_ROWS][NCOL], ny[MAX_ROWS][NCOL];
    uint32_t vid[MAX_ROWS][NCOL], dup[MAX_ROWS][NCOL];
    uint8_t taken[MAX_ROWS][NCOL];
    int nrows, row_eye, row_mouth;
} skin_grid_t;

/* Feature points on the cut rows: the node nearest to point `snap` (its x) gets the vertex ids
 * of points `upper` and `lower` (the cut's upper and lower copy; 0xFF: none). */
static const struct {
    uint8_t snap, upper, lower, row_is_mouth;
} on_cut[] = {
    {FACE_P_2_2, FACE_P_2_2, FACE_P_2_3, 1}, {FACE_P_2_6, FACE_P_2_6, FACE_P_2_8, 1},
    {FACE_P_2_7, FACE_P_2_7, FACE_P_2_9, 1}, {FACE_P_2_4, FACE_P_2_4, 0xFF, 1},
    {FACE_P_2_5, FACE_P_2_5, 0xFF, 1}, {FACE_P_8_3, FACE_P_8_3, 0xFF, 1},
    {FACE_P_8_4, FACE_P_8_4, 0xFF, 1}, {FACE_P_3_11, FACE_P_3_11, 0xFF, 0},
    {FACE_P_3_7, FACE_P_3_7, 0xFF, 0}, {FACE_P_3_12, FACE_P_3_12, 0xFF, 0},
    {FACE_P_3_8, FACE_P_3_8, 0xFF, 0}, {FACE_P_3_5, FACE_P_3_1, FACE_P_3_3, 0},
    {FACE_P_3_6, FACE_P_3_2, FACE_P_3_4, 0},
};

/* The other skin feature points: on the nearest free front node off the cut rows. */
static const uint8_t others[] = {
    FACE_P_2_1, FACE_P_2_10, FACE_P_2_11, FACE_P_2_12, FACE_P_2_13, FACE_P_2_14,
    FACE_P_4_1, FACE_P_4_2, FACE_P_4_3, FACE_P_4_4, FACE_P_4_5, FACE_P_4_6,
    FACE_P_5_1, FACE_P_5_2, FACE_P_5_3, FACE_P_5_4,
    FACE_P_8_1, FACE_P_8_2, FACE_P_8_5, FACE_P_8_6, FACE_P_8_7, FACE_P_8_8,
    FACE_P_9_1, FACE_P_9_2, FACE_P_9_3, FACE_P_9_15,
};

/* The eye opening's x span of eye geometry g. */
static void eye_x_span(const eye_geo_t *g, float *lo, float *hi)
{
    *lo = g->x_in < g->x_out ? g->x_in : g->x_out;
    *hi = g->x_in < g->x_out ? g->x_out : g->x_in;
}

/* Rows, columns and the nodes' first places. */
static void skin_layout(skin_grid_t *s, const face_points_t *f)
{
    const float keys[4] = {CROWN_Y, 97.5f, 158.0f, BOTTOM_Y};
    const float steps[3] = {2.4f, 2.0f, 2.2f};
    int i, j, k;
    s->nrows = 0;
    s->row_eye = -1;
    s->row_mouth = -1;
    for (k = 0; k < 3; k++) {
        int n = (int)((keys[k + 1] - keys[k]) / steps[k] + 0.999f);
        if (k == 1)
            s->row_eye = s->nrows;
        if (k == 2)
            s->row_mouth = s->nrows;
        for (i = 0; i < n && s->nrows < MAX_ROWS - 1; i++)
            s->row_y[s->nrows++] = keys[k] + (keys[k + 1] - keys[k]) * (float)i / (float)n;
    }
    s->row_y[s->nrows++] = BOTTOM_Y;
    s->row_y[s->row_eye] = keys[1];
    s->row_y[s->row_mouth] = f->p[FACE_P_2_2].y;
    for (j = 0; j < NCOL; j++)
        s->col_th[j] = j <= N_FRONT ? -PI_F / 2.0f + PI_F * (float)j / (float)N_FRONT
                                    : PI_F / 2.0f + PI_F * (float)(j - N_FRONT) / (float)N_BACK;
    for (i = 0; i < s->nrows; i++)
        for (j = 0; j < NCOL; j++) {
            s->nx[i][j] = 100.0f + head_w(s->row_y[i]) * sin_f(s->col_th[j]);
            s->ny[i][j] = s->row_y[i];
            s->taken[i][j] = 0;
            s->dup[i][j] = 0xFFFFFFFFu;
        }
}

/* Feature points on the cut rows: snap x; then the cut rows follow the mouth and eye lines. */
static void skin_cut_rows(skin_grid_t *s, const builder_t *b)
{
    const face_points_t *f = &b->f;
    size_t q;
    int j, k;
    for (q = 0; q < sizeof on_cut / sizeof on_cut[0]; q++) {
        int r = on_cut[q].row_is_mouth ? s->row_mouth : s->row_eye, best = -1;
        float bd = 1e9f, fx = f->p[on_cut[q].snap].x;
        for (j = 1; j < N_FRONT; j++) {
            float d = abs_f(s->nx[r][j] - fx);
            if (!s->taken[r][j] && d < bd)
                bd = d, best = j;
        }
        s->nx[r][best] = fx;
        s->taken[r][best] = (uint8_t)(1 + q);
    }
    for (j = 0; j <= N_FRONT; j++) {
        float x = s->nx[s->row_mouth][j];
        s->ny[s->row_mouth][j] = mouth_line(f, x);
        for (k = 0; k < 2; k++) {
            float lo, hi, ex = s->nx[s->row_eye][j];
            eye_x_span(&b->eg[k], &lo, &hi);
            if (ex >= lo - 0.01f && ex <= hi + 0.01f)
                s->ny[s->row_eye][j] = eye_line(&b->eg[k], ex);
        }
    }
}

/* The other skin feature points: the nearest free front node off the cut rows. */
static void skin_other_points(skin_grid_t *s, const face_points_t *f)
{
    size_t q;
    int i, j;
    for (q = 0; q < sizeof others / sizeof others[0]; q++) {
        const face_point_t *p = &f->p[others[q]];
        int bi = -1, bj = -1;
        float bd = 1e9f;
        for (i = 1; i + 1 < s->nrows; i++) {
            if (i == s->row_eye || i == s->row_mouth)
                continue;
            for (j = 1; j < N_FRONT; j++) {
                float ddx = s->nx[i][j] - p->x, ddy = s->ny[i][j] - p->y, d = ddx * ddx + ddy * ddy;
                if (!s->taken[i][j] && d < bd)
                    bd = d, bi = i, bj = j;
            }
        }
        /* the node moves onto the point where the grid is even (the face's middle); near the
         * silhouette the columns crowd in x, and moving a node there would fold the grid */
        if (abs_f(p->x - 100.0f) < 40.0f) {
            s->nx[bi][bj] = p->x;
            s->ny[bi][bj] = p->y;
        }
        s->taken[bi][bj] = (uint8_t)(100 + q);
    }
}

/* Whether node (i, j) lies on a cut (the mouth's or an eye's opening). */
static int skin_node_is_cut(const skin_grid_t *s, const builder_t *b, int i, int j)
{
    int k, cut = 0;
    float x = s->nx[i][j];
    if (!(j > 0 && j < N_FRONT))
        return 0;
    if (i == s->row_mouth)
        cut = x > b->f.p[FACE_P_2_5].x + 0.01f && x < b->f.p[FACE_P_2_4].x - 0.01f;
    if (i == s->row_eye)
        for (k = 0; k < 2; k++) {
            float lo, hi;
            eye_x_span(&b->eg[k], &lo, &hi);
            if (x > lo + 0.01f && x < hi - 0.01f)
                cut = 1;
        }
    return cut;
}

/* The side bits of copy c of node (i, j) (which lip and lid region it belongs to), and its y
 * moved so the lids stand apart in the neutral face. */
static uint8_t skin_node_side(const skin_grid_t *s, const builder_t *b, int i, int j, int c, int cut, float *y)
{
    int front = j > 0 && j < N_FRONT, e;
    int upper_eye = i < s->row_eye || (i == s->row_eye && c == 0);
    float x = s->nx[i][j];
    uint8_t side = 0;
    if (i < s->row_mouth || (i == s->row_mouth && (c == 0 || !cut)))
        side |= FACE3D_MOUTH_UP;
    if (i > s->row_mouth || (i == s->row_mouth && (c == 1 || !cut)))
        side |= FACE3D_MOUTH_LO;
    for (e = 0; e < 2; e++) {
        const eye_geo_t *g = &b->eg[e];
        float lo, hi;
        int in_span;
        uint8_t up = e ? FACE3D_EYER_UP : FACE3D_EYEL_UP, dn = e ? FACE3D_EYER_LO : FACE3D_EYEL_LO;
        eye_x_span(g, &lo, &hi);
        in_span = i == s->row_eye && x > lo + 0.01f && x < hi - 0.01f;
        if (i < s->row_eye || (i == s->row_eye && (!in_span || c == 0)))
            side |= up;
        if (i > s->row_eye || (i == s->row_eye && (!in_span || c == 1)))
            side |= dn;
        /* the eye opening: lids apart in the neutral face */
        if (front) {
            float sp = eye_span(g, x), dist = abs_f(*y - eye_line(g, x));
            float gfall = 1.0f - smooth01(dist / 14.0f);
            if (upper_eye)
                *y -= g->up_amp * sp * gfall;
            else
                *y += g->lo_amp * sp * gfall;
        }
    }
    return side;
}

/* The vertex of copy c of node (i, j). */
static uint32_t skin_vertex(skin_grid_t *s, builder_t *b, int i, int j, int c, int cut)
{
    face3d_t *m = b->m;
    int front = j > 0 && j < N_FRONT, eye = -1, lash = 0;
    int upper_mouth = i < s->row_mouth || (i == s->row_mouth && c == 0);
    float x = s->nx[i][j], y = s->ny[i][j], z, lw = 0.0f;
    uint8_t side = skin_node_side(s, b, i, j, c, cut, &y);
    uint32_t v;
    if (front)
        z = front_z(b, x, y, &lw, &eye);
    else if (j == 0 || j == N_FRONT)
        z = 0.0f;
    else
        z = head_b(y) * cos_f(s->col_th[j]);
    v = add_vert(b, x, y, z, FACE3D_SKIN);
    m->side[v] = side;
    m->lid_w[v] = lw;
    if (eye >= 0 && lw > 0.0f)
        m->side[v] |= (uint8_t)(eye ? 0x80u : 0x40u); /* which eye's sphere */
    m->jaw_w[v] = jaw_weight(x, s->ny[i][j], z, upper_mouth);
    if (i == s->row_eye && cut)
        lash = c == 0 ? 1 : 2;
    skin_colour(b, v, upper_mouth, lash);
    return v;
}

/* The grid's vertices (cut nodes get a second, lower copy), the feature points' ids, the quads. */
static void skin_mesh(skin_grid_t *s, builder_t *b)
{
    face3d_t *m = b->m;
    int i, j;
    for (i = 0; i < s->nrows; i++)
        for (j = 0; j < NCOL; j++) {
            int cut = skin_node_is_cut(s, b, i, j);
            s->vid[i][j] = skin_vertex(s, b, i, j, 0, cut);
            if (cut)
                s->dup[i][j] = skin_vertex(s, b, i, j, 1, cut);
        }
    for (i = 0; i < s->nrows; i++)
        for (j = 0; j < NCOL; j++) {
            int q = s->taken[i][j];
            if (!q)
                continue;
            if (q >= 100) {
                m->fp[others[q - 100]] = s->vid[i][j];
            } else {
                m->fp[on_cut[q - 1].upper] = s->vid[i][j];
                if (on_cut[q - 1].lower != 0xFF)
                    m->fp[on_cut[q - 1].lower] = s->dup[i][j];
            }
        }
    for (i = 0; i + 1 < s->nrows; i++)
        for (j = 0; j < NCOL; j++) {
            int j2 = (j + 1) % NCOL;
            uint32_t a = s->dup[i][j] != 0xFFFFFFFFu ? s->dup[i][j] : s->vid[i][j];
            uint32_t a2 = s->dup[i][j2] != 0xFFFFFFFFu ? s->dup[i][j2] : s->vid[i][j2];
            uint32_t c = s->vid[i + 1][j], c2 = s->vid[i + 1][j2];
            add_tri(b, a, a2, c);
            add_tri(b, a2, c2, c);
        }
}

/* The skin grid with its cuts; fills fp[] for the skin feature points. */
static void build_skin(builder_t *b)
{
    static skin_grid_t s; /* 240 KB: static like the builder (face3d has no heap) */
    uint32_t t0 = b->m->ntris;
    float head_c[3] = {100.0f, 110.0f, -5.0f};
    skin_layout(&s, &b->f);
    skin_cut_rows(&s, b);
    skin_other_points(&s, &b->f);
    skin_mesh(&s, b);
    orient_all(b, t0, head_c, 1);
}

/* Eye, jaw and head geometry from the neutral feature points. */
static void set_pivots(builder_t *b)
{
    face3d_t *m = b->m;
    float irisd0 = m->fapu.irisd * 1024.0f;
    int e;
    m->eye_r = 1.5f * irisd0;
    m->lid_r = m->eye_r + 0.8f;
    m->iris_r = 0.6f * irisd0;
    m->pupil_r0 = 0.22f * irisd0;
    for (e = 0; e < 2; e++) {
        const face_point_t *c = &b->f.p[e ? FACE_P_3_6 : FACE_P_3_5];
        m->eye_c[e][0] = c->x;
        m->eye_c[e][1] = c->y;
        m->eye_c[e][2] = front_base(c->x, c->y) + features(c->x, c->y) - m->eye_r - 0.3f;
    }
    m->jaw_pivot[0] = 100.0f;
    m->jaw_pivot[1] = 110.0f;
    m->jaw_pivot[2] = -15.0f;
    m->head_pivot[0] = 100.0f;
    m->head_pivot[1] = 185.0f;
    m->head_pivot[2] = -8.0f;
}

/* Teeth just behind the lips, the tongue inside the lower arch, and the ears. */
static void build_mouth_and_ears(builder_t *b)
{
    face3d_t *m = b->m;
    float lw;
    int eye, e;
    float zl = front_z(b, 100.0f, b->f.p[FACE_P_2_2].y, &lw, &eye), zt = zl - 5.0f;
    float y_line = b->f.p[FACE_P_2_2].y;
    static const uint8_t tongue_rgb[4] = {190, 88, 96, 120};
    static const uint8_t ear_rgb[4] = {220, 164, 136, 40};
    float tc[3], ts[3] = {12.0f, 3.2f, 9.0f};
    build_teeth(b, zt, y_line - 8.0f, y_line + 1.4f, 0);
    build_teeth(b, zt - 1.5f, y_line + 0.8f, y_line + 10.0f, 1);
    tc[0] = 100.0f, tc[1] = y_line + 8.5f, tc[2] = zt - 10.0f;
    (void)add_ellipsoid(b, tc, ts, 8, 16, FACE3D_TONGUE, tongue_rgb);
    for (e = 0; e < 2; e++) {
        const face_point_t *ep = &b->f.p[e ? FACE_P_EAR_R : FACE_P_EAR_L];
        float ec[3], es[3] = {4.0f, 13.0f, 8.0f};
        ec[0] = ep->x + (e ? 1.0f : -1.0f);
        ec[1] = ep->y;
        ec[2] = -6.0f;
        m->fp[e ? FACE_P_EAR_R : FACE_P_EAR_L] = add_ellipsoid(b, ec, es, 8, 14, (uint8_t)(FACE3D_EAR_L + e), ear_rgb);
    }
}

/* The neck: an open cylinder under the head. */
static void build_neck(builder_t *b)
{
    face3d_t *m = b->m;
    static const uint8_t neck_rgb[4] = {214, 160, 130, 30};
    const int segs = 28, rings = 10;
    uint32_t t0 = m->ntris, first = m->nverts;
    float axis[3] = {100.0f, -1.0f, -6.0f};
    int i, j;
    for (i = 0; i <= rings; i++)
        for (j = 0; j < segs; j++) {
            float ph = 2.0f * PI_F * (float)j / (float)segs;
            uint32_t v = add_vert(b, 100.0f + 29.0f * sin_f(ph), 165.0f + 7.0f * (float)i,
                                  -10.0f + 31.0f * cos_f(ph), FACE3D_NECK);
            set_col(m, v, neck_rgb[0], neck_rgb[1], neck_rgb[2], neck_rgb[3]);
        }
    for (i = 0; i < rings; i++)
        for (j = 0; j < segs; j++) {
            uint32_t a = first + (uint32_t)(i * segs + j), a2 = first + (uint32_t)(i * segs + (j + 1) % segs);
            add_tri(b, a, a2, a + (uint32_t)segs);
            add_tri(b, a2, a2 + (uint32_t)segs, a + (uint32_t)segs);
        }
    orient(b, t0, axis);
}

int face3d_build(face3d_t *m)
{
    static builder_t b;
    uint32_t k;
    if (!m)
        return -1;
    b.m = m;
    b.overflow = 0;
    m->nverts = m->ntris = 0;
    (void)face_points(0, &b.f);
    face_fapu(&m->fapu);
    eye_geo(&b.f, 0, &b.eg[0]);
    eye_geo(&b.f, 1, &b.eg[1]);
    set_pivots(&b);
    build_skin(&b);
    build_eyeball(&b, 0);
    build_eyeball(&b, 1);
    m->brow_first = m->nverts;
    build_brow(&b, 0);
    build_brow(&b, 1);
    m->brow_count = m->nverts - m->brow_first;
    attach_brows(&b);
    build_mouth_and_ears(&b);
    build_neck(&b);
    for (k = 0; k < m->nverts; k++) /* the parts on the jaw */
        if (m->part[k] == FACE3D_TEETH_L || m->part[k] == FACE3D_TONGUE)
            m->jaw_w[k] = 1.0f;
    if (b.overflow)
        return -1;
    /* the brows' neutral places are where place_brows() puts them on the neutral skin */
    reset_pose(m);
    place_brows(m);
    for (k = m->brow_first; k < m->brow_first + m->brow_count; k++) {
        m->pos0[k][0] = m->pos[k][0];
        m->pos0[k][1] = m->pos[k][1];
        m->pos0[k][2] = m->pos[k][2];
    }
    reset_pose(m);
    face3d_normals(m);
    return 0;
}

/* ---- normals -------------------------------------------------------------------------------- */
void face3d_normals(face3d_t *m)
{
    uint32_t t, i;
    for (i = 0; i < m->nverts; i++)
        m->nrm[i][0] = m->nrm[i][1] = m->nrm[i][2] = 0.0f;
    for (t = 0; t < m->ntris; t++) {
        const uint32_t *v = m->tri[t];
        const float *p0 = m->pos[v[0]], *p1 = m->pos[v[1]], *p2 = m->pos[v[2]];
        float e1[3], e2[3], n[3];
        int k, c;
        for (k = 0; k < 3; k++) {
            e1[k] = p1[k] - p0[k];
            e2[k] = p2[k] - p0[k];
        }
        n[0] = e1[1] * e2[2] - e1[2] * e2[1];
        n[1] = e1[2] * e2[0] - e1[0] * e2[2];
        n[2] = e1[0] * e2[1] - e1[1] * e2[0];
        for (c = 0; c < 3; c++)
            for (k = 0; k < 3; k++)
                m->nrm[m->weld[v[c]]][k] += n[k];
    }
    for (i = 0; i < m->nverts; i++) {
        float *n = m->nrm[m->weld[i]];
        float l = sqrt_f(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        if (m->weld[i] != i) {
            m->nrm[i][0] = n[0], m->nrm[i][1] = n[1], m->nrm[i][2] = n[2];
            continue; /* already normalised: welds point to a lower index */
        }
        if (l > 0.0f)
            n[0] /= l, n[1] /= l, n[2] /= l;
    }
}

/* ---- FAPs ------------------------------------------------------------------------------------ */
enum { U_IRISD, U_ES, U_ENS, U_MNS, U_MW };
#define P_SKIN ((1u << FACE3D_SKIN) | (1u << FACE3D_BROW_PART))
#define S_ANY 0xFFu

/* A translation FAP: the vertex of `point` moves by value x unit along dir; vertices of the parts
 * and sides given follow with the falloff over the radii (rx, ry, rz) around the point. */
typedef struct {
    uint8_t fap, point, unit;
    int8_t dx, dy, dz;
    uint16_t parts;
    uint8_t sides;
    uint8_t lid; /* 1: an eyelid (the falloff follows the lid's shape) */
    float rx, ry, rz;
    float cap; /* > 0: the widest falloff ahead of the moving point (a squeezed brow: not past the
                * midline; a lifted cheek: not into the brow); < 0: the same, only below a point
                * moving down (a lowered brow: not into the lid; a raised one lifts the forehead) */
} fap_def_t;

#define UP 0, -1, 0
#define DOWN 0, 1, 0
#define LEFT 1, 0, 0
#define RIGHT -1, 0, 0
#define FWD 0, 0, 1
#define MU FACE3D_MOUTH_UP
#define ML FACE3D_MOUTH_LO

static const fap_def_t fap_defs[] = {
    {4, FACE_P_2_2, U_MNS, DOWN, P_SKIN, MU, 0, 15, 9, 12, 0},     /* lower_t_midlip */
    {5, FACE_P_2_3, U_MNS, UP, P_SKIN, ML, 0, 15, 10, 12, 0},      /* raise_b_midlip */
    {6, FACE_P_2_4, U_MW, LEFT, P_SKIN, S_ANY, 0, 13, 12, 12, 0},  /* stretch_l_cornerlip */
    {7, FACE_P_2_5, U_MW, RIGHT, P_SKIN, S_ANY, 0, 13, 12, 12, 0}, /* stretch_r_cornerlip */
    {8, FACE_P_2_6, U_MNS, DOWN, P_SKIN, MU, 0, 11, 9, 12, 0},     /* lower_t_lip_lm */
    {9, FACE_P_2_7, U_MNS, DOWN, P_SKIN, MU, 0, 11, 9, 12, 0},     /* lower_t_lip_rm */
    {10, FACE_P_2_8, U_MNS, UP, P_SKIN, ML, 0, 11, 10, 12, 0},     /* raise_b_lip_lm */
    {11, FACE_P_2_9, U_MNS, UP, P_SKIN, ML, 0, 11, 10, 12, 0},     /* raise_b_lip_rm */
    {12, FACE_P_2_4, U_MNS, UP, P_SKIN, S_ANY, 0, 13, 13, 12, 0},  /* raise_l_cornerlip */
    {13, FACE_P_2_5, U_MNS, UP, P_SKIN, S_ANY, 0, 13, 13, 12, 0},  /* raise_r_cornerlip */
    {16, FACE_P_2_3, U_MNS, FWD, P_SKIN, ML, 0, 20, 10, 14, 0},    /* push_b_lip */
    {17, FACE_P_2_2, U_MNS, FWD, P_SKIN, MU, 0, 20, 10, 14, 0},    /* push_t_lip */
    {18, FACE_P_2_10, U_MNS, UP, P_SKIN, ML, 0, 15, 12, 14, 0},    /* depress_chin */
    {19, FACE_P_3_1, U_IRISD, DOWN, P_SKIN, FACE3D_EYEL_UP, 1, 14, 11, 14, 0}, /* close_t_l_eyelid */
    {20, FACE_P_3_2, U_IRISD, DOWN, P_SKIN, FACE3D_EYER_UP, 1, 14, 11, 14, 0}, /* close_t_r_eyelid */
    {21, FACE_P_3_3, U_IRISD, UP, P_SKIN, FACE3D_EYEL_LO, 1, 14, 8, 14, 0},    /* close_b_l_eyelid */
    {22, FACE_P_3_4, U_IRISD, UP, P_SKIN, FACE3D_EYER_LO, 1, 14, 8, 14, 0},    /* close_b_r_eyelid */
    {31, FACE_P_4_1, U_ENS, UP, P_SKIN, FACE3D_EYEL_UP, 0, 15, 12, 14, -15},     /* raise_l_i_eyebrow */
    {32, FACE_P_4_2, U_ENS, UP, P_SKIN, FACE3D_EYER_UP, 0, 15, 12, 14, -15},     /* raise_r_i_eyebrow */
    {33, FACE_P_4_3, U_ENS, UP, P_SKIN, FACE3D_EYEL_UP, 0, 15, 12, 14, -15},     /* raise_l_m_eyebrow */
    {34, FACE_P_4_4, U_ENS, UP, P_SKIN, FACE3D_EYER_UP, 0, 15, 12, 14, -15},     /* raise_r_m_eyebrow */
    {35, FACE_P_4_5, U_ENS, UP, P_SKIN, FACE3D_EYEL_UP, 0, 15, 12, 14, -15},     /* raise_l_o_eyebrow */
    {36, FACE_P_4_6, U_ENS, UP, P_SKIN, FACE3D_EYER_UP, 0, 15, 12, 14, -15},     /* raise_r_o_eyebrow */
    {37, FACE_P_4_3, U_ES, RIGHT, P_SKIN, FACE3D_EYEL_UP, 0, 24, 12, 14, 24},   /* squeeze_l_eyebrow */
    {38, FACE_P_4_4, U_ES, LEFT, P_SKIN, FACE3D_EYER_UP, 0, 24, 12, 14, 24},    /* squeeze_r_eyebrow */
    {39, FACE_P_5_1, U_ES, LEFT, P_SKIN, S_ANY, 0, 16, 20, 30, 0},             /* puff_l_cheek */
    {40, FACE_P_5_2, U_ES, RIGHT, P_SKIN, S_ANY, 0, 16, 20, 30, 0},            /* puff_r_cheek */
    {41, FACE_P_5_3, U_ENS, UP, P_SKIN, S_ANY, 0, 15, 13, 14, 20},              /* lift_l_cheek */
    {42, FACE_P_5_4, U_ENS, UP, P_SKIN, S_ANY, 0, 15, 13, 14, 20},              /* lift_r_cheek */
    {51, FACE_P_8_1, U_MNS, DOWN, P_SKIN, MU, 0, 15, 9, 12, 0},    /* lower_t_midlip_o */
    {52, FACE_P_8_2, U_MNS, UP, P_SKIN, ML, 0, 15, 10, 12, 0},     /* raise_b_midlip_o */
    {53, FACE_P_8_3, U_MW, LEFT, P_SKIN, S_ANY, 0, 13, 12, 12, 0}, /* stretch_l_cornerlip_o */
    {54, FACE_P_8_4, U_MW, RIGHT, P_SKIN, S_ANY, 0, 13, 12, 12, 0}, /* stretch_r_cornerlip_o */
    {55, FACE_P_8_5, U_MNS, DOWN, P_SKIN, MU, 0, 11, 9, 12, 0},    /* lower_t_lip_lm_o */
    {56, FACE_P_8_6, U_MNS, DOWN, P_SKIN, MU, 0, 11, 9, 12, 0},    /* lower_t_lip_rm_o */
    {57, FACE_P_8_7, U_MNS, UP, P_SKIN, ML, 0, 11, 10, 12, 0},     /* raise_b_lip_lm_o */
    {58, FACE_P_8_8, U_MNS, UP, P_SKIN, ML, 0, 11, 10, 12, 0},     /* raise_b_lip_rm_o */
    {59, FACE_P_8_3, U_MNS, UP, P_SKIN, S_ANY, 0, 13, 13, 12, 0},  /* raise_l_cornerlip_o */
    {60, FACE_P_8_4, U_MNS, UP, P_SKIN, S_ANY, 0, 13, 13, 12, 0},  /* raise_r_cornerlip_o */
    {61, FACE_P_9_1, U_ENS, LEFT, P_SKIN, S_ANY, 0, 7, 7, 10, 0},  /* stretch_l_nose */
    {62, FACE_P_9_2, U_ENS, RIGHT, P_SKIN, S_ANY, 0, 7, 7, 10, 0}, /* stretch_r_nose */
    {63, FACE_P_9_3, U_ENS, UP, P_SKIN, S_ANY, 0, 11, 14, 16, 0},  /* raise_nose */
    {64, FACE_P_9_3, U_ENS, RIGHT, P_SKIN, S_ANY, 0, 11, 16, 16, 0}, /* bend_nose */
    {65, FACE_P_EAR_L, U_ENS, UP, 1u << FACE3D_EAR_L, S_ANY, 2, 0, 0, 0, 0},   /* raise_l_ear */
    {66, FACE_P_EAR_R, U_ENS, UP, 1u << FACE3D_EAR_R, S_ANY, 2, 0, 0, 0, 0},   /* raise_r_ear */
    {67, FACE_P_EAR_L, U_ENS, LEFT, 1u << FACE3D_EAR_L, S_ANY, 2, 0, 0, 0, 0}, /* pull_l_ear */
    {68, FACE_P_EAR_R, U_ENS, RIGHT, 1u << FACE3D_EAR_R, S_ANY, 2, 0, 0, 0, 0}, /* pull_r_ear */
};
#define NUM_FAP_DEFS (sizeof fap_defs / sizeof fap_defs[0])

static float unit_of(const face_fapu_t *u, unsigned unit)
{
    switch (unit) {
    case U_IRISD: return u->irisd;
    case U_ES: return u->es;
    case U_ENS: return u->ens;
    case U_MNS: return u->mns;
    default: return u->mw;
    }
}

int face3d_fap_point(const face3d_t *m, unsigned n, unsigned *fdp, float *unit, float dir[3])
{
    size_t i;
    if (n == 3u || n == 14u || n == 15u) { /* the jaw: the chin 2.1 */
        *fdp = FACE_P_2_1;
        *unit = n == 15u ? m->fapu.mw : m->fapu.mns;
        dir[0] = n == 15u ? -1.0f : 0.0f;
        dir[1] = n == 3u ? 1.0f : 0.0f;
        dir[2] = n == 14u ? 1.0f : 0.0f;
        return 0;
    }
    for (i = 0; i < NUM_FAP_DEFS; i++)
        if (fap_defs[i].fap == n) {
            *fdp = fap_defs[i].point;
            *unit = unit_of(&m->fapu, fap_defs[i].unit);
            dir[0] = (float)fap_defs[i].dx;
            dir[1] = (float)fap_defs[i].dy;
            dir[2] = (float)fap_defs[i].dz;
            return 0;
        }
    return -1;
}

static float fap_val(const int32_t *values, const uint8_t *mask, unsigned n)
{
    unsigned i = n - 1u;
    if (!values || !mask || n < 1u || n > FACE3D_NUM_FAPS)
        return 0.0f;
    if (!(((unsigned)mask[i >> 3] >> (i & 7u)) & 1u))
        return 0.0f;
    return (float)values[i];
}

/* p' = R p about pivot c: pitch (about x; + turns the front down), then yaw (about y; + turns
 * the front to the face's left), then roll (about z; + tilts the top to the face's right). */
typedef struct {
    float r[3][3];
} rot_t;

static void rot_make(rot_t *r, float pitch, float yaw, float roll)
{
    float cp = cos_f(pitch), sp = sin_f(pitch), cy = cos_f(yaw), sy = sin_f(yaw), cr = cos_f(roll), sr = sin_f(roll);
    /* P: y' = y cp + z sp, z' = -y sp + z cp;  Y: x' = x cy + z sy, z' = -x sy + z cy;
     * R: x' = x cr + y sr, y' = -x sr + y cr. Combined R * Y * P. */
    float P[3][3] = {{1, 0, 0}, {0, 0, 0}, {0, 0, 0}}, Y[3][3], Rm[3][3], YP[3][3];
    int i, j, k;
    P[1][1] = cp, P[1][2] = sp, P[2][1] = -sp, P[2][2] = cp;
    Y[0][0] = cy, Y[0][1] = 0, Y[0][2] = sy;
    Y[1][0] = 0, Y[1][1] = 1, Y[1][2] = 0;
    Y[2][0] = -sy, Y[2][1] = 0, Y[2][2] = cy;
    Rm[0][0] = cr, Rm[0][1] = sr, Rm[0][2] = 0;
    Rm[1][0] = -sr, Rm[1][1] = cr, Rm[1][2] = 0;
    Rm[2][0] = 0, Rm[2][1] = 0, Rm[2][2] = 1;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            YP[i][j] = 0.0f;
            for (k = 0; k < 3; k++)
                YP[i][j] += Y[i][k] * P[k][j];
        }
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            r->r[i][j] = 0.0f;
            for (k = 0; k < 3; k++)
                r->r[i][j] += Rm[i][k] * YP[k][j];
        }
}

static void rot_apply(const rot_t *r, const float c[3], const float *p, float *out)
{
    float d[3], o[3];
    int i;
    for (i = 0; i < 3; i++)
        d[i] = p[i] - c[i];
    for (i = 0; i < 3; i++)
        o[i] = r->r[i][0] * d[0] + r->r[i][1] * d[1] + r->r[i][2] * d[2];
    for (i = 0; i < 3; i++)
        out[i] = c[i] + o[i];
}

/* The jaw angle that moves the chin (relative to the pivot: dy0 down, dz0 forward) down by d:
 * dy0 cos(a) + dz0 sin(a) = dy0 + d, by Newton from a = d / dz0. */
static float jaw_angle_for(float dy0, float dz0, float d)
{
    float a = d / dz0, r2 = dy0 * dy0 + dz0 * dz0, target = dy0 + d;
    int k;
    if (target * target >= r2) /* beyond reach: the chin straight below the pivot */
        target = sqrt_f(r2) * 0.9999f;
    for (k = 0; k < 12; k++) {
        float fa = dy0 * cos_f(a) + dz0 * sin_f(a) - target;
        float fd = -dy0 * sin_f(a) + dz0 * cos_f(a);
        if (abs_f(fd) < 1e-6f)
            break;
        a -= fa / fd;
    }
    return a;
}

#define MAX_EYE_ANGLE 1.0f
#define MAX_HEAD_ANGLE 1.0f

/* The weight of FAP definition fd at neutral vertex p, its feature point at c (0: not moved).
 * Ahead of the motion (where the skin is pushed into) a large displacement spreads wider: the
 * falloff's steepest slope (1.54 / radius) times the displacement stays below 0.4 (0.8 where two
 * FAPs overlap), so the skin never folds over. Behind, the skin only stretches: the radius stays. */
static float fap_weight(const fap_def_t *fd, const float *p, const float *c, const float dir[3], float sgn,
                        float ahead, const eye_geo_t *g)
{
    float rx = fd->rx, ry = fd->ry, rz = fd->rz;
    if (sgn * dir[0] * (p[0] - c[0]) > 0.0f && rx < ahead)
        rx = (fd->cap > 0.0f && ahead > fd->cap) ? (rx > fd->cap ? rx : fd->cap) : ahead;
    if (sgn * dir[1] * (p[1] - c[1]) > 0.0f && ry < ahead) {
        float cap = fd->cap > 0.0f || (fd->cap < 0.0f && p[1] > c[1]) ? abs_f(fd->cap) : 0.0f;
        ry = (cap > 0.0f && ahead > cap) ? (ry > cap ? ry : cap) : ahead;
    }
    if (sgn * dir[2] * (p[2] - c[2]) > 0.0f && rz < ahead)
        rz = ahead;
    if (fd->lid == 2)
        return 1.0f; /* a rigid part */
    if (fd->lid == 1) {
        /* along the lid: its own shape (so that a closed lid meets the other one);
         * across: the falloff from the lid's edge; behind: the falloff in depth */
        float up = fd->dy > 0 ? 1.0f : -1.0f; /* the upper lid moves down */
        float edge = eye_line(g, p[0]) - up * (up > 0 ? g->up_amp : g->lo_amp) * eye_span(g, p[0]);
        if (abs_f(p[2] - c[2]) > rz)
            return 0.0f; /* not this face's skin (the back of the head) */
        return eye_span(g, p[0]) * bell((p[1] - edge) / ry);
    }
    {
        float tx = (p[0] - c[0]) / rx, ty = (p[1] - c[1]) / ry, tz = (p[2] - c[2]) / rz;
        return bell(sqrt_f(tx * tx + ty * ty + tz * tz));
    }
}

/* Adds FAP definition fd's displacement (value v) to every vertex it reaches, in m->acc. */
static void accumulate_fap(face3d_t *m, const fap_def_t *fd, float v)
{
    uint32_t i, n = m->nverts;
    int e;
    float amount = v * unit_of(&m->fapu, fd->unit), dir[3], ahead, sgn;
    const float *c = m->pos0[m->fp[fd->point]];
    eye_geo_t g;
    ahead = 4.0f * abs_f(amount);
    if (amount < 0.0f)
        sgn = -1.0f;
    else
        sgn = 1.0f;
    dir[0] = (float)fd->dx, dir[1] = (float)fd->dy, dir[2] = (float)fd->dz;
    if (fd->lid == 1) {
        face_points_t fpts;
        int eye = (fd->sides & (FACE3D_EYER_UP | FACE3D_EYER_LO)) ? 1 : 0;
        (void)face_points(0, &fpts);
        eye_geo(&fpts, eye, &g);
    }
    for (i = 0; i < n; i++) {
        float w;
        if (!((fd->parts >> m->part[i]) & 1u) || !(m->side[i] & fd->sides))
            continue;
        w = fap_weight(fd, m->pos0[i], c, dir, sgn, ahead, &g);
        if (w <= 0.0f)
            continue;
        for (e = 0; e < 3; e++)
            if (dir[e] != 0.0f) {
                m->acc[i][e] += w * amount * dir[e];
                m->acc[i][3 + e] += w;
                m->acc[i][6 + e] *= 1.0f - (w < 1.0f ? w : 1.0f);
            }
    }
}

/* 1. Translations of feature points, spread by the falloff. Where the falloffs of several FAPs
 * moving along the same axis overlap (a brow's inner, middle and outer points, the inner and
 * outer lip contours, the two corners of a lip) the vertex takes their weighted mean, scaled by
 * 1 - prod(1 - w) rather than by the sum of the weights: each point keeps about its own FAP's
 * displacement, the skin between them interpolates, and two FAPs at nearly one point do not move
 * it twice (a FAP alone: exactly w x value x FAPU). */
static void deform_translations(face3d_t *m, const int32_t *values, const uint8_t *mask)
{
    uint32_t i, n = m->nverts;
    size_t d;
    int e;
    for (i = 0; i < n; i++)
        for (e = 0; e < 9; e++)
            m->acc[i][e] = e < 6 ? 0.0f : 1.0f;
    for (d = 0; d < NUM_FAP_DEFS; d++) {
        float v = fap_val(values, mask, fap_defs[d].fap);
        if (v != 0.0f)
            accumulate_fap(m, &fap_defs[d], v);
    }
    for (i = 0; i < n; i++)
        for (e = 0; e < 3; e++)
            if (m->acc[i][3 + e] > 0.0f) {
                float sum = m->acc[i][3 + e], reach = 1.0f - m->acc[i][6 + e];
                /* the weighted mean of the displacements, times 1 - prod(1 - w): w itself for one
                 * FAP, and never more than 1, nor a plateau with a steep edge, for several */
                m->pos[i][e] += sum == reach ? m->acc[i][e] : m->acc[i][e] / sum * reach;
            }
}

/* 2. Lids and the skin around the eyes stay on the lid sphere as they slide. */
static void deform_lid_sphere(face3d_t *m)
{
    uint32_t i, n = m->nverts;
    for (i = 0; i < n; i++) {
        float w = m->lid_w[i];
        if (w > 0.0f && (m->part[i] == FACE3D_SKIN)) {
            const float *ec = m->eye_c[(m->side[i] & 0x80u) ? 1 : 0];
            float r2 = m->lid_r * m->lid_r;
            float ax = m->pos0[i][0] - ec[0], ay = m->pos0[i][1] - ec[1];
            float bx = m->pos[i][0] - ec[0], by = m->pos[i][1] - ec[1];
            float za = sqrt_f(r2 - ax * ax - ay * ay), zb = sqrt_f(r2 - bx * bx - by * by);
            m->pos[i][2] += w * (zb - za);
        }
    }
}

/* 3. Eyeball e: pupil size, then thrust, then rotation about the centre. */
static void deform_eyeball(face3d_t *m, int e, const int32_t *values, const uint8_t *mask)
{
    float pupil = m->pupil_r0 + fap_val(values, mask, 29u + (unsigned)e) * m->fapu.irisd;
    float yaw = clamp_f(fap_val(values, mask, 23u + (unsigned)e) * 1e-5f, -MAX_EYE_ANGLE, MAX_EYE_ANGLE);
    float pitch = clamp_f(fap_val(values, mask, 25u + (unsigned)e) * 1e-5f, -MAX_EYE_ANGLE, MAX_EYE_ANGLE);
    float thrust = fap_val(values, mask, 27u + (unsigned)e) * m->fapu.es;
    float s, th_p, c[3];
    rot_t r;
    uint32_t k;
    if (pupil == m->pupil_r0 && yaw == 0.0f && pitch == 0.0f && thrust == 0.0f)
        return; /* no eyeball FAP: the eyeball stays exactly where it is */
    pupil = clamp_f(pupil, 0.3f, 0.9f * m->iris_r);
    s = pupil / m->eye_r;
    th_p = 2.0f * s / (1.0f + sqrt_f(1.0f - s * s));
    c[0] = m->eye_c[e][0], c[1] = m->eye_c[e][1], c[2] = m->eye_c[e][2] + thrust;
    rot_make(&r, pitch, yaw, 0.0f);
    for (k = 0; k < m->eye_count[e] && k < 512; k++) {
        uint32_t vi = m->eye_first[e] + k;
        float p[3];
        if (m->eye_pupil[e][k]) {
            float th = th_p * (float)(m->eye_pupil[e][k] - 1) / 2.0f, ph = m->eye_phi[e][k];
            p[0] = m->eye_c[e][0] + m->eye_r * sin_f(th) * cos_f(ph);
            p[1] = m->eye_c[e][1] + m->eye_r * sin_f(th) * sin_f(ph);
            p[2] = m->eye_c[e][2] + m->eye_r * cos_f(th);
        } else {
            p[0] = m->pos0[vi][0], p[1] = m->pos0[vi][1], p[2] = m->pos0[vi][2];
        }
        p[2] += thrust;
        rot_apply(&r, c, p, m->pos[vi]);
    }
}

/* 4. The jaw: thrust and shift, then open_jaw as a rotation about the jaw joint. */
static void deform_jaw(face3d_t *m, const int32_t *values, const uint8_t *mask)
{
    uint32_t i, n = m->nverts;
    float thrust = fap_val(values, mask, 14u) * m->fapu.mns;
    float shift = -fap_val(values, mask, 15u) * m->fapu.mw; /* + = to the face's right */
    float open = fap_val(values, mask, 3u) * m->fapu.mns;
    const float *chin = m->pos0[m->fp[FACE_P_2_1]];
    float a = 0.0f;
    float drop = 0.0f; /* the part of the opening that is a glide down, not the rotation */
    rot_t r;
    if (open < 0.0f)
        open = 0.0f; /* open_jaw is unidirectional */
    if (open > 0.0f) {
        float dy0 = chin[1] - m->jaw_pivot[1], dz0 = chin[2] - m->jaw_pivot[2];
        float turn = 0.6f * open, reach = 0.95f * (sqrt_f(dy0 * dy0 + dz0 * dz0) - dy0);
        if (turn > reach)
            turn = reach;
        drop = open - turn;
        a = jaw_angle_for(dy0, dz0, turn);
    }
    m->jaw_angle = a;
    rot_make(&r, a, 0.0f, 0.0f); /* a positive pitch turns the chin down and back */
    if (thrust == 0.0f && shift == 0.0f && open == 0.0f)
        return;
    for (i = 0; i < n; i++) {
        float w = m->jaw_w[i], q[3], pv[3];
        if (w <= 0.0f)
            continue;
        pv[0] = m->jaw_pivot[0] + shift, pv[1] = m->jaw_pivot[1], pv[2] = m->jaw_pivot[2] + thrust;
        q[0] = m->pos[i][0] + shift, q[1] = m->pos[i][1], q[2] = m->pos[i][2] + thrust;
        if (a != 0.0f)
            rot_apply(&r, pv, q, q);
        q[1] += drop;
        m->pos[i][0] += w * (q[0] - m->pos[i][0]);
        m->pos[i][1] += w * (q[1] - m->pos[i][1]);
        m->pos[i][2] += w * (q[2] - m->pos[i][2]);
    }
}

/* 5. The head turns about the top of the neck; the neck stays. */
static void deform_head(face3d_t *m, const int32_t *values, const uint8_t *mask)
{
    uint32_t i, n = m->nverts;
    float pitch = clamp_f(fap_val(values, mask, 48u) * 1e-5f, -MAX_HEAD_ANGLE, MAX_HEAD_ANGLE);
    float yaw = clamp_f(fap_val(values, mask, 49u) * 1e-5f, -MAX_HEAD_ANGLE, MAX_HEAD_ANGLE);
    float roll = clamp_f(fap_val(values, mask, 50u) * 1e-5f, -MAX_HEAD_ANGLE, MAX_HEAD_ANGLE);
    rot_t r;
    if (pitch == 0.0f && yaw == 0.0f && roll == 0.0f)
        return;
    rot_make(&r, pitch, yaw, roll);
    for (i = 0; i < n; i++)
        if (m->part[i] != FACE3D_NECK)
            rot_apply(&r, m->head_pivot, m->pos[i], m->pos[i]);
}

void face3d_deform(face3d_t *m, const int32_t *values, const uint8_t *mask)
{
    int e;
    reset_pose(m);
    deform_translations(m, values, mask);
    deform_lid_sphere(m);
    for (e = 0; e < 2; e++)
        deform_eyeball(m, e, values, mask);
    deform_jaw(m, values, mask);
    place_brows(m); /* the brows stay on the skin, whatever moved it */
    deform_head(m, values, mask);
    face3d_normals(m);
}
