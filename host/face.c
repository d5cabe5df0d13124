/* SPDX-License-Identifier: Zlib */
/*
 * The preview face (see face.h): neutral feature points, FAPU, FAP -> displacement, SVG text.
 * No libc, no <math.h>: this file is also built freestanding for WebAssembly.
 */
#include "face.h"

/* ---- the neutral face ------------------------------------------------------------------------ */
/* x, y in face units (y down; the face's left at x > 100) and the depth used by head yaw/pitch:
 * how far the point sits in front of the head's rotation axis, relative to the silhouette. */
typedef struct {
    float x, y, depth;
} neutral_point_t;

static const neutral_point_t neutral[FACE_NUM_POINTS] = {
    [FACE_P_2_1] = {100.0f, 200.0f, 25.0f},
    [FACE_P_2_2] = {100.0f, 158.0f, 32.0f},
    [FACE_P_2_3] = {100.0f, 158.0f, 32.0f},
    [FACE_P_2_4] = {119.0f, 158.5f, 28.0f},
    [FACE_P_2_5] = {81.0f, 158.5f, 28.0f},
    [FACE_P_2_6] = {110.0f, 158.2f, 31.0f},
    [FACE_P_2_7] = {90.0f, 158.2f, 31.0f},
    [FACE_P_2_8] = {110.0f, 158.3f, 31.0f},
    [FACE_P_2_9] = {90.0f, 158.3f, 31.0f},
    [FACE_P_2_10] = {100.0f, 181.0f, 30.0f},
    [FACE_P_2_11] = {118.0f, 195.0f, 15.0f},
    [FACE_P_2_12] = {82.0f, 195.0f, 15.0f},
    [FACE_P_2_13] = {146.0f, 170.0f, 0.0f},
    [FACE_P_2_14] = {54.0f, 170.0f, 0.0f},
    [FACE_P_3_1] = {126.0f, 92.5f, 28.0f},
    [FACE_P_3_2] = {74.0f, 92.5f, 28.0f},
    [FACE_P_3_3] = {126.0f, 102.5f, 28.0f},
    [FACE_P_3_4] = {74.0f, 102.5f, 28.0f},
    [FACE_P_3_5] = {126.0f, 97.5f, 28.0f},
    [FACE_P_3_6] = {74.0f, 97.5f, 28.0f},
    [FACE_P_3_7] = {139.0f, 96.5f, 24.0f},
    [FACE_P_3_8] = {61.0f, 96.5f, 24.0f},
    [FACE_P_3_11] = {113.0f, 97.5f, 28.0f},
    [FACE_P_3_12] = {87.0f, 97.5f, 28.0f},
    [FACE_P_4_1] = {110.0f, 81.0f, 32.0f},
    [FACE_P_4_2] = {90.0f, 81.0f, 32.0f},
    [FACE_P_4_3] = {124.0f, 76.5f, 30.0f},
    [FACE_P_4_4] = {76.0f, 76.5f, 30.0f},
    [FACE_P_4_5] = {139.0f, 79.5f, 26.0f},
    [FACE_P_4_6] = {61.0f, 79.5f, 26.0f},
    [FACE_P_5_1] = {157.0f, 140.0f, 0.0f},
    [FACE_P_5_2] = {43.0f, 140.0f, 0.0f},
    [FACE_P_5_3] = {133.0f, 121.0f, 22.0f},
    [FACE_P_5_4] = {67.0f, 121.0f, 22.0f},
    [FACE_P_8_1] = {100.0f, 152.5f, 32.0f},
    [FACE_P_8_2] = {100.0f, 166.0f, 32.0f},
    [FACE_P_8_3] = {121.0f, 158.5f, 28.0f},
    [FACE_P_8_4] = {79.0f, 158.5f, 28.0f},
    [FACE_P_8_5] = {106.5f, 151.2f, 31.0f},
    [FACE_P_8_6] = {93.5f, 151.2f, 31.0f},
    [FACE_P_8_7] = {111.0f, 164.5f, 31.0f},
    [FACE_P_8_8] = {89.0f, 164.5f, 31.0f},
    [FACE_P_9_1] = {109.0f, 134.0f, 36.0f},
    [FACE_P_9_2] = {91.0f, 134.0f, 36.0f},
    [FACE_P_9_3] = {100.0f, 131.0f, 45.0f},
    [FACE_P_9_15] = {100.0f, 138.0f, 38.0f},
    [FACE_P_EAR_L] = {163.0f, 112.0f, -10.0f},
    [FACE_P_EAR_R] = {37.0f, 112.0f, -10.0f},
    [FACE_P_HEAD_TOP] = {100.0f, 24.0f, 0.0f},
    [FACE_P_TEMPLE_L] = {155.0f, 62.0f, 0.0f},
    [FACE_P_TEMPLE_R] = {45.0f, 62.0f, 0.0f},
    [FACE_P_ZYGO_L] = {161.0f, 105.0f, 0.0f},
    [FACE_P_ZYGO_R] = {39.0f, 105.0f, 0.0f},
};

/* Eye geometry relative to IRISD0 (the lid distance, 10 units here). */
#define EYEBALL_RADIUS_PER_IRISD0 1.1f /* rotation radius of the iris centre */
#define IRIS_RADIUS_PER_IRISD0 0.6f    /* the iris is a little taller than the open eye */
#define PUPIL_RADIUS_PER_IRISD0 0.22f
#define MAX_EYE_ANGLE_RAD 1.0f         /* real files carry absurd angles; keep the iris in the eye */
#define MAX_HEAD_ANGLE_RAD 1.0f

void face_fapu(face_fapu_t *out)
{
    if (!out)
        return;
    /* mpeg4-fap-coding.md section 3; neutral y grows downward, so "a.y - b.y" (y up) is b - a. */
    out->irisd = (neutral[FACE_P_3_3].y - neutral[FACE_P_3_1].y) / 1024.0f;
    out->es = (neutral[FACE_P_3_5].x - neutral[FACE_P_3_6].x) / 1024.0f;
    out->ens = (neutral[FACE_P_9_15].y - neutral[FACE_P_3_5].y) / 1024.0f;
    out->mns = (neutral[FACE_P_2_2].y - neutral[FACE_P_9_15].y) / 1024.0f;
    out->mw = (neutral[FACE_P_8_3].x - neutral[FACE_P_8_4].x) / 1024.0f;
}

/* ---- FAP -> point displacement ---------------------------------------------------------------- */
enum { AX_X, AX_Y, AX_Z };
enum { U_IRISD, U_ES, U_ENS, U_MNS, U_MW };

/* One FAP moves one point along one axis by weight x value x FAPU. The weight carries the sign of
 * the FAP table's positive direction in SVG axes: up = -y, down = +y, the face's left = +x, the
 * face's right = -x, forward = +z. Weights below 1 spread a motion over neighbouring points (the
 * jaw carries the lower lip, a squeezed brow moves most at its middle). */
typedef struct {
    uint8_t fap, point, axis, unit;
    float weight;
} fap_motion_t;

/* The jaw (F3 open, F14 thrust, F15 shift) carries the chin and the lower lip; the corners half. */
#define JAW(fap, axis, unit, s)                                                                  \
    {fap, FACE_P_2_1, axis, unit, (s)}, {fap, FACE_P_2_10, axis, unit, (s)},                     \
    {fap, FACE_P_2_11, axis, unit, 0.9f * (s)}, {fap, FACE_P_2_12, axis, unit, 0.9f * (s)},      \
    {fap, FACE_P_2_13, axis, unit, 0.35f * (s)}, {fap, FACE_P_2_14, axis, unit, 0.35f * (s)},    \
    {fap, FACE_P_2_3, axis, unit, (s)}, {fap, FACE_P_2_8, axis, unit, (s)},                      \
    {fap, FACE_P_2_9, axis, unit, (s)}, {fap, FACE_P_8_2, axis, unit, (s)},                      \
    {fap, FACE_P_8_7, axis, unit, (s)}, {fap, FACE_P_8_8, axis, unit, (s)},                      \
    {fap, FACE_P_2_4, axis, unit, 0.5f * (s)}, {fap, FACE_P_2_5, axis, unit, 0.5f * (s)},        \
    {fap, FACE_P_8_3, axis, unit, 0.5f * (s)}, {fap, FACE_P_8_4, axis, unit, 0.5f * (s)}

static const fap_motion_t motions[] = {
    JAW(3, AX_Y, U_MNS, 1.0f),                /* open_jaw, down */
    {4, FACE_P_2_2, AX_Y, U_MNS, 1.0f},       /* lower_t_midlip, down */
    {5, FACE_P_2_3, AX_Y, U_MNS, -1.0f},      /* raise_b_midlip, up */
    {6, FACE_P_2_4, AX_X, U_MW, 1.0f},        /* stretch_l_cornerlip, left */
    {7, FACE_P_2_5, AX_X, U_MW, -1.0f},       /* stretch_r_cornerlip, right */
    {8, FACE_P_2_6, AX_Y, U_MNS, 1.0f},       /* lower_t_lip_lm, down */
    {9, FACE_P_2_7, AX_Y, U_MNS, 1.0f},       /* lower_t_lip_rm, down */
    {10, FACE_P_2_8, AX_Y, U_MNS, -1.0f},     /* raise_b_lip_lm, up */
    {11, FACE_P_2_9, AX_Y, U_MNS, -1.0f},     /* raise_b_lip_rm, up */
    {12, FACE_P_2_4, AX_Y, U_MNS, -1.0f},     /* raise_l_cornerlip, up */
    {13, FACE_P_2_5, AX_Y, U_MNS, -1.0f},     /* raise_r_cornerlip, up */
    JAW(14, AX_Z, U_MNS, 1.0f),               /* thrust_jaw, forward */
    JAW(15, AX_X, U_MW, -1.0f),               /* shift_jaw, right */
    {16, FACE_P_2_3, AX_Z, U_MNS, 1.0f},      /* push_b_lip, forward: the whole lower lip */
    {16, FACE_P_2_8, AX_Z, U_MNS, 1.0f},
    {16, FACE_P_2_9, AX_Z, U_MNS, 1.0f},
    {16, FACE_P_8_2, AX_Z, U_MNS, 1.0f},
    {16, FACE_P_8_7, AX_Z, U_MNS, 1.0f},
    {16, FACE_P_8_8, AX_Z, U_MNS, 1.0f},
    {17, FACE_P_2_2, AX_Z, U_MNS, 1.0f},      /* push_t_lip, forward: the whole upper lip */
    {17, FACE_P_2_6, AX_Z, U_MNS, 1.0f},
    {17, FACE_P_2_7, AX_Z, U_MNS, 1.0f},
    {17, FACE_P_8_1, AX_Z, U_MNS, 1.0f},
    {17, FACE_P_8_5, AX_Z, U_MNS, 1.0f},
    {17, FACE_P_8_6, AX_Z, U_MNS, 1.0f},
    {18, FACE_P_2_10, AX_Y, U_MNS, -1.0f},    /* depress_chin, up */
    {19, FACE_P_3_1, AX_Y, U_IRISD, 1.0f},    /* close_t_l_eyelid, down */
    {20, FACE_P_3_2, AX_Y, U_IRISD, 1.0f},    /* close_t_r_eyelid, down */
    {21, FACE_P_3_3, AX_Y, U_IRISD, -1.0f},   /* close_b_l_eyelid, up */
    {22, FACE_P_3_4, AX_Y, U_IRISD, -1.0f},   /* close_b_r_eyelid, up */
    /* 23-26 (eyeball yaw/pitch) and 29/30 (pupils) are rotations/sizes: see face_points() */
    {31, FACE_P_4_1, AX_Y, U_ENS, -1.0f},     /* raise_l_i_eyebrow, up */
    {32, FACE_P_4_2, AX_Y, U_ENS, -1.0f},     /* raise_r_i_eyebrow, up */
    {33, FACE_P_4_3, AX_Y, U_ENS, -1.0f},     /* raise_l_m_eyebrow, up */
    {34, FACE_P_4_4, AX_Y, U_ENS, -1.0f},     /* raise_r_m_eyebrow, up */
    {35, FACE_P_4_5, AX_Y, U_ENS, -1.0f},     /* raise_l_o_eyebrow, up */
    {36, FACE_P_4_6, AX_Y, U_ENS, -1.0f},     /* raise_r_o_eyebrow, up */
    {37, FACE_P_4_3, AX_X, U_ES, -1.0f},      /* squeeze_l_eyebrow, right (to the midline) */
    {37, FACE_P_4_1, AX_X, U_ES, -0.6f},
    {37, FACE_P_4_5, AX_X, U_ES, -0.5f},
    {38, FACE_P_4_4, AX_X, U_ES, 1.0f},       /* squeeze_r_eyebrow, left (to the midline) */
    {38, FACE_P_4_2, AX_X, U_ES, 0.6f},
    {38, FACE_P_4_6, AX_X, U_ES, 0.5f},
    {39, FACE_P_5_1, AX_X, U_ES, 1.0f},       /* puff_l_cheek, left */
    {39, FACE_P_5_3, AX_X, U_ES, 0.3f},
    {40, FACE_P_5_2, AX_X, U_ES, -1.0f},      /* puff_r_cheek, right */
    {40, FACE_P_5_4, AX_X, U_ES, -0.3f},
    {41, FACE_P_5_3, AX_Y, U_ENS, -1.0f},     /* lift_l_cheek, up */
    {42, FACE_P_5_4, AX_Y, U_ENS, -1.0f},     /* lift_r_cheek, up */
    {51, FACE_P_8_1, AX_Y, U_MNS, 1.0f},      /* lower_t_midlip_o, down */
    {52, FACE_P_8_2, AX_Y, U_MNS, -1.0f},     /* raise_b_midlip_o, up */
    {53, FACE_P_8_3, AX_X, U_MW, 1.0f},       /* stretch_l_cornerlip_o, left */
    {54, FACE_P_8_4, AX_X, U_MW, -1.0f},      /* stretch_r_cornerlip_o, right */
    {55, FACE_P_8_5, AX_Y, U_MNS, 1.0f},      /* lower_t_lip_lm_o, down */
    {56, FACE_P_8_6, AX_Y, U_MNS, 1.0f},      /* lower_t_lip_rm_o, down */
    {57, FACE_P_8_7, AX_Y, U_MNS, -1.0f},     /* raise_b_lip_lm_o, up */
    {58, FACE_P_8_8, AX_Y, U_MNS, -1.0f},     /* raise_b_lip_rm_o, up */
    {59, FACE_P_8_3, AX_Y, U_MNS, -1.0f},     /* raise_l_cornerlip_o, up */
    {60, FACE_P_8_4, AX_Y, U_MNS, -1.0f},     /* raise_r_cornerlip_o, up */
    {61, FACE_P_9_1, AX_X, U_ENS, 1.0f},      /* stretch_l_nose, left */
    {62, FACE_P_9_2, AX_X, U_ENS, -1.0f},     /* stretch_r_nose, right */
    {63, FACE_P_9_3, AX_Y, U_ENS, -1.0f},     /* raise_nose, up: the tip, the base half */
    {63, FACE_P_9_15, AX_Y, U_ENS, -0.5f},
    {63, FACE_P_9_1, AX_Y, U_ENS, -0.5f},
    {63, FACE_P_9_2, AX_Y, U_ENS, -0.5f},
    {64, FACE_P_9_3, AX_X, U_ENS, -1.0f},     /* bend_nose, right */
    {64, FACE_P_9_15, AX_X, U_ENS, -0.5f},
    {65, FACE_P_EAR_L, AX_Y, U_ENS, -1.0f},   /* raise_l_ear, up */
    {66, FACE_P_EAR_R, AX_Y, U_ENS, -1.0f},   /* raise_r_ear, up */
    {67, FACE_P_EAR_L, AX_X, U_ENS, 1.0f},    /* pull_l_ear, left */
    {68, FACE_P_EAR_R, AX_X, U_ENS, -1.0f},   /* pull_r_ear, right */
};

/* Value of FAP n in the frame, 0 when the FAP is not masked. */
static float fap_value(const pepfap_fap_frame_t *frame, unsigned n)
{
    unsigned i = n - 1u;
    if (!frame || n < 1u || n > PEPFAP_NUM_FAPS)
        return 0.0f;
    if (!((unsigned)(frame->mask[i >> 3] >> (i & 7u)) & 1u))
        return 0.0f;
    return (float)frame->value[i];
}

static float unit_size(const face_fapu_t *fapu, unsigned unit)
{
    switch (unit) {
    case U_IRISD: return fapu->irisd;
    case U_ES: return fapu->es;
    case U_ENS: return fapu->ens;
    case U_MNS: return fapu->mns;
    default: return fapu->mw;
    }
}

static float clampf(float v, float lo, float hi)
{
    return v < lo ? lo : v > hi ? hi : v;
}

/* sin and cos on [-pi/2, pi/2] by their Taylor series (error below 2e-4 there). */
static float sin_small(float a)
{
    float a2 = a * a;
    return a * (1.0f - a2 / 6.0f * (1.0f - a2 / 20.0f * (1.0f - a2 / 42.0f)));
}

static float cos_small(float a)
{
    float a2 = a * a;
    return 1.0f - a2 / 2.0f * (1.0f - a2 / 12.0f * (1.0f - a2 / 30.0f * (1.0f - a2 / 56.0f)));
}

/* An angle FAP (1e-5 rad) in radians, kept within +-limit. */
static float angle_rad(const pepfap_fap_frame_t *frame, unsigned n, float limit)
{
    return clampf(fap_value(frame, n) * 1e-5f, -limit, limit);
}

pepfap_err_t face_points(const pepfap_fap_frame_t *frame, face_points_t *out)
{
    face_fapu_t fapu;
    float irisd0, eye_r, iris_r, head_yaw, head_pitch;
    size_t i;
    int side;

    if (!out)
        return PEPFAP_ERR_NULL;
    face_fapu(&fapu);
    irisd0 = fapu.irisd * 1024.0f;
    for (i = 0; i < FACE_NUM_POINTS; i++) {
        out->p[i].x = neutral[i].x;
        out->p[i].y = neutral[i].y;
        out->p[i].z = 0.0f;
    }
    for (i = 0; i < sizeof motions / sizeof motions[0]; i++) {
        const fap_motion_t *m = &motions[i];
        float d = m->weight * fap_value(frame, m->fap) * unit_size(&fapu, m->unit);
        face_point_t *pt = &out->p[m->point];
        if (m->axis == AX_X)
            pt->x += d;
        else if (m->axis == AX_Y)
            pt->y += d;
        else
            pt->z += d;
    }

    /* Eyeballs: yaw (F23/F24) is positive to the face's left (+x), pitch (F25/F26) positive down
     * (+y); the iris centre moves on a sphere and the iris ellipse narrows along the motion. */
    eye_r = EYEBALL_RADIUS_PER_IRISD0 * irisd0;
    iris_r = IRIS_RADIUS_PER_IRISD0 * irisd0;
    for (side = 0; side < 2; side++) {
        float yaw = angle_rad(frame, 23u + (unsigned)side, MAX_EYE_ANGLE_RAD);
        float pitch = angle_rad(frame, 25u + (unsigned)side, MAX_EYE_ANGLE_RAD);
        face_point_t *c = &out->p[side == 0 ? FACE_P_3_5 : FACE_P_3_6];
        float pupil = PUPIL_RADIUS_PER_IRISD0 * irisd0 + fap_value(frame, 29u + (unsigned)side) * fapu.irisd;
        c->x += eye_r * sin_small(yaw);
        c->y += eye_r * sin_small(pitch);
        out->iris_rx[side] = iris_r * cos_small(yaw);
        out->iris_ry[side] = iris_r * cos_small(pitch);
        out->pupil_r[side] = clampf(pupil, 0.3f, 0.9f * iris_r);
    }

    /* Head: pitch (F48, down) and yaw (F49, the face's left) shift each point by its depth; roll
     * (F50, toward the face's right = counter-clockwise on screen) is an SVG rotation. */
    head_pitch = sin_small(angle_rad(frame, 48u, MAX_HEAD_ANGLE_RAD));
    head_yaw = sin_small(angle_rad(frame, 49u, MAX_HEAD_ANGLE_RAD));
    for (i = 0; i < FACE_NUM_POINTS; i++) {
        out->p[i].x += head_yaw * neutral[i].depth;
        out->p[i].y += head_pitch * neutral[i].depth;
    }
    out->head_roll_deg = -angle_rad(frame, 50u, MAX_HEAD_ANGLE_RAD) * 57.29578f;
    return PEPFAP_OK;
}

void face_style_default(face_style_t *style)
{
    if (!style)
        return;
    style->id = 0;
    style->label = 0;
    style->standalone = 1;
    style->x = 0.0f;
    style->y = 0.0f;
    style->scale = 1.0f;
    style->profile = 1;
}

/* ---- SVG text writer ------------------------------------------------------------------------- */
typedef struct {
    char *buf;  /* NULL: sizing mode */
    size_t cap; /* bytes in buf, including the final NUL */
    size_t len; /* bytes produced so far (also counted past cap) */
} writer_t;

static void put_c(writer_t *w, char c)
{
    if (w->buf && w->len + 1u < w->cap)
        w->buf[w->len] = c;
    w->len++;
}

static void put_s(writer_t *w, const char *s)
{
    while (*s)
        put_c(w, *s++);
}

static void put_uint(writer_t *w, unsigned long v)
{
    char digits[24];
    int n = 0;
    do {
        digits[n++] = (char)('0' + (int)(v % 10u));
        v /= 10u;
    } while (v && n < (int)sizeof digits);
    while (n > 0)
        put_c(w, digits[--n]);
}

/* A number with at most two decimals, rounded, trailing zeros dropped ("12.5", "-3", "0.25"). */
static void put_num(writer_t *w, float v)
{
    unsigned long hundredths;
    if (!(v == v))
        v = 0.0f; /* NaN */
    v = clampf(v, -1e6f, 1e6f);
    if (v < 0.0f) {
        hundredths = (unsigned long)(-v * 100.0f + 0.5f);
        if (hundredths)
            put_c(w, '-');
    } else {
        hundredths = (unsigned long)(v * 100.0f + 0.5f);
    }
    put_uint(w, hundredths / 100u);
    if (hundredths % 100u) {
        put_c(w, '.');
        put_c(w, (char)('0' + (int)(hundredths % 100u / 10u)));
        if (hundredths % 10u)
            put_c(w, (char)('0' + (int)(hundredths % 10u)));
    }
}

static void put_xy(writer_t *w, float x, float y)
{
    put_num(w, x);
    put_c(w, ',');
    put_num(w, y);
}

size_t face_utf8_len(const char *text)
{
    const unsigned char *s = (const unsigned char *)text;
    size_t n, i;
    unsigned long cp;
    if (s[0] < 0x80u)
        return s[0] ? 1u : 0u;
    if (s[0] >= 0xC2u && s[0] <= 0xDFu)
        n = 2, cp = s[0] & 0x1Fu;
    else if (s[0] >= 0xE0u && s[0] <= 0xEFu)
        n = 3, cp = s[0] & 0x0Fu;
    else if (s[0] >= 0xF0u && s[0] <= 0xF4u)
        n = 4, cp = s[0] & 0x07u;
    else
        return 0; /* a continuation byte, an overlong lead (C0, C1) or F5..FF */
    for (i = 1; i < n; i++) {
        if ((s[i] & 0xC0u) != 0x80u)
            return 0; /* also stops at the NUL */
        cp = (cp << 6) | (s[i] & 0x3Fu);
    }
    if ((n == 3 && cp < 0x800u) || (n == 4 && (cp < 0x10000u || cp > 0x10FFFFu)) ||
        (cp >= 0xD800u && cp <= 0xDFFFu) || cp == 0xFFFEu || cp == 0xFFFFu)
        return 0; /* overlong, beyond Unicode, a surrogate, or not an XML character */
    return n;
}

/* Text content or attribute value, XML-escaped. */
static void put_escaped(writer_t *w, const char *s)
{
    for (; *s; s++) {
        if ((unsigned char)*s >= 0x80u) {
            size_t n = face_utf8_len(s);
            if (n == 0) {
                put_c(w, '?'); /* not UTF-8 (e.g. a Latin-1 file name): the SVG must stay well-formed */
                continue;
            }
            for (; n > 1; n--)
                put_c(w, *s++);
            put_c(w, *s);
            continue;
        }
        switch (*s) {
        case '&': put_s(w, "&amp;"); break;
        case '<': put_s(w, "&lt;"); break;
        case '>': put_s(w, "&gt;"); break;
        case '"': put_s(w, "&quot;"); break;
        case '\'': put_s(w, "&#39;"); break;
        default:
            if ((unsigned char)*s >= 0x20u || *s == '\t')
                put_c(w, *s); /* control characters are not allowed in XML 1.0 */
        }
    }
}

/* The id prefix: only characters that are safe in an id and in url(#...). */
static void put_id(writer_t *w, const char *prefix, const char *suffix)
{
    const char *s = prefix ? prefix : "face";
    for (; *s; s++) {
        char c = *s;
        int ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                 c == '-' || c == '_';
        put_c(w, ok ? c : '_');
    }
    put_s(w, suffix);
}

typedef struct {
    float x, y;
} xy_t;

/* A smooth curve through pts[0..n-1] (Catmull-Rom as cubic Beziers). The curve starts with M
 * (move) or L (line from the current point); closed curves end with Z. */
static void put_curve(writer_t *w, const xy_t *pts, size_t n, int move, int closed)
{
    size_t i;
    if (n == 0)
        return;
    put_c(w, move ? 'M' : 'L');
    put_xy(w, pts[0].x, pts[0].y);
    for (i = 0; i + 1 < n || (closed && i < n); i++) {
        const xy_t *p0 = &pts[i == 0 ? (closed ? n - 1 : 0) : i - 1];
        const xy_t *p1 = &pts[i];
        const xy_t *p2 = &pts[(i + 1) % n];
        const xy_t *p3 = &pts[closed ? (i + 2) % n : (i + 2 < n ? i + 2 : n - 1)];
        put_c(w, 'C');
        put_xy(w, p1->x + (p2->x - p0->x) / 6.0f, p1->y + (p2->y - p0->y) / 6.0f);
        put_c(w, ' ');
        put_xy(w, p2->x - (p3->x - p1->x) / 6.0f, p2->y - (p3->y - p1->y) / 6.0f);
        put_c(w, ' ');
        put_xy(w, p2->x, p2->y);
    }
    if (closed)
        put_c(w, 'Z');
}

static xy_t at(const face_points_t *f, face_point_id_t id)
{
    xy_t r;
    r.x = f->p[id].x;
    r.y = f->p[id].y;
    return r;
}

static xy_t xy(float x, float y)
{
    xy_t r;
    r.x = x;
    r.y = y;
    return r;
}

/* ---- drawing --------------------------------------------------------------------------------- */
#define C_SKIN "#f2d0b1"
#define C_LINE "#6b4a3a"
#define C_HAIR "#4a3426"
#define C_LIP "#c4505e"
#define C_MOUTH "#4a1620"

/* The lip contours as drawn: the lower inner lip never above the upper inner lip (pressed lips),
 * the outer contours never inside the inner ones. face_points() keeps the raw positions. */
typedef struct {
    xy_t upper_outer[5]; /* 8.4 8.6 8.1 8.5 8.3 (viewer's left to right) */
    xy_t upper_inner[5]; /* 2.5 2.7 2.2 2.6 2.4 */
    xy_t lower_inner[5]; /* 2.5 2.9 2.3 2.8 2.4 */
    xy_t lower_outer[5]; /* 8.4 8.8 8.2 8.7 8.3 */
} lips_t;

static void lips_shape(const face_points_t *f, lips_t *l)
{
    static const uint8_t uo[5] = {FACE_P_8_4, FACE_P_8_6, FACE_P_8_1, FACE_P_8_5, FACE_P_8_3};
    static const uint8_t ui[5] = {FACE_P_2_5, FACE_P_2_7, FACE_P_2_2, FACE_P_2_6, FACE_P_2_4};
    static const uint8_t li[5] = {FACE_P_2_5, FACE_P_2_9, FACE_P_2_3, FACE_P_2_8, FACE_P_2_4};
    static const uint8_t lo[5] = {FACE_P_8_4, FACE_P_8_8, FACE_P_8_2, FACE_P_8_7, FACE_P_8_3};
    size_t i;
    for (i = 0; i < 5; i++) {
        l->upper_outer[i] = at(f, (face_point_id_t)uo[i]);
        l->upper_inner[i] = at(f, (face_point_id_t)ui[i]);
        l->lower_inner[i] = at(f, (face_point_id_t)li[i]);
        l->lower_outer[i] = at(f, (face_point_id_t)lo[i]);
    }
    for (i = 1; i < 4; i++) {
        if (l->lower_inner[i].y < l->upper_inner[i].y)
            l->lower_inner[i].y = l->upper_inner[i].y;
        if (l->upper_outer[i].y > l->upper_inner[i].y - 1.0f)
            l->upper_outer[i].y = l->upper_inner[i].y - 1.0f;
        if (l->lower_outer[i].y < l->lower_inner[i].y + 1.0f)
            l->lower_outer[i].y = l->lower_inner[i].y + 1.0f;
    }
}

static void reverse5(const xy_t *in, xy_t *out)
{
    size_t i;
    for (i = 0; i < 5; i++)
        out[i] = in[4 - i];
}

/* The open mouth: upper inner lip left to right, lower inner lip back. */
static void put_mouth_path(writer_t *w, const lips_t *l)
{
    xy_t back[5];
    reverse5(l->lower_inner, back);
    put_curve(w, l->upper_inner, 5, 1, 0);
    put_curve(w, back, 5, 0, 0);
    put_c(w, 'Z');
}

/* An eye opening: inner corner, upper lid through its middle point, outer corner, lower lid back.
 * Each lid is a quadratic Bezier through its FDP point at t = 1/2. The upper lid never goes below
 * the lower one (a closed eye). */
typedef struct {
    xy_t inner, outer, upper_mid, lower_mid;
    int closed;
} eye_t;

static void eye_shape(const face_points_t *f, int side, eye_t *e)
{
    e->inner = at(f, side == 0 ? FACE_P_3_11 : FACE_P_3_12);
    e->outer = at(f, side == 0 ? FACE_P_3_7 : FACE_P_3_8);
    e->upper_mid = at(f, side == 0 ? FACE_P_3_1 : FACE_P_3_2);
    e->lower_mid = at(f, side == 0 ? FACE_P_3_3 : FACE_P_3_4);
    e->closed = e->upper_mid.y >= e->lower_mid.y - 0.3f;
    if (e->closed)
        e->upper_mid.y = e->lower_mid.y = (e->upper_mid.y + e->lower_mid.y) / 2.0f;
}

static void put_quad_through(writer_t *w, xy_t a, xy_t mid, xy_t b)
{
    put_c(w, 'Q');
    put_xy(w, 2.0f * mid.x - (a.x + b.x) / 2.0f, 2.0f * mid.y - (a.y + b.y) / 2.0f);
    put_c(w, ' ');
    put_xy(w, b.x, b.y);
}

static void put_eye_path(writer_t *w, const eye_t *e)
{
    put_c(w, 'M');
    put_xy(w, e->inner.x, e->inner.y);
    put_quad_through(w, e->inner, e->upper_mid, e->outer);
    put_quad_through(w, e->outer, e->lower_mid, e->inner);
    put_c(w, 'Z');
}

static void put_clip(writer_t *w, const char *prefix, const char *suffix)
{
    put_s(w, " clip-path=\"url(#");
    put_id(w, prefix, suffix);
    put_s(w, ")\"");
}

static void put_attr_num(writer_t *w, const char *name, float v)
{
    put_c(w, ' ');
    put_s(w, name);
    put_s(w, "=\"");
    put_num(w, v);
    put_c(w, '"');
}

static void put_circle(writer_t *w, float cx, float cy, float rx, float ry, const char *attrs)
{
    put_s(w, "<ellipse");
    put_attr_num(w, "cx", cx);
    put_attr_num(w, "cy", cy);
    put_attr_num(w, "rx", rx);
    put_attr_num(w, "ry", ry);
    put_c(w, ' ');
    put_s(w, attrs);
    put_s(w, "/>");
}

static void draw_head(writer_t *w, const face_points_t *f)
{
    static const uint8_t outline[] = {
        FACE_P_HEAD_TOP, FACE_P_TEMPLE_L, FACE_P_ZYGO_L, FACE_P_5_1, FACE_P_2_13, FACE_P_2_11,
        FACE_P_2_1, FACE_P_2_12, FACE_P_2_14, FACE_P_5_2, FACE_P_ZYGO_R, FACE_P_TEMPLE_R};
    xy_t pts[sizeof outline];
    size_t i;
    /* neck, then the ears behind the head */
    put_s(w, "<path d=\"M80,180L79,226H121L120,180Z\" fill=\"" C_SKIN "\" stroke=\"" C_LINE "\" stroke-width=\"1\"/>");
    for (i = 0; i < 2; i++) {
        xy_t e = at(f, i == 0 ? FACE_P_EAR_L : FACE_P_EAR_R);
        put_circle(w, e.x, e.y, 7.0f, 15.0f, "fill=\"" C_SKIN "\" stroke=\"" C_LINE "\" stroke-width=\"1\"");
        put_circle(w, e.x + (i == 0 ? 0.8f : -0.8f), e.y, 3.5f, 9.0f,
                   "fill=\"none\" stroke=\"" C_LINE "\" stroke-width=\"0.6\" opacity=\"0.6\"");
    }
    for (i = 0; i < sizeof outline; i++)
        pts[i] = at(f, (face_point_id_t)outline[i]);
    put_s(w, "\n<path d=\"");
    put_curve(w, pts, sizeof outline, 1, 1);
    put_s(w, "\" fill=\"" C_SKIN "\" stroke=\"" C_LINE "\" stroke-width=\"1.4\"/>");
    /* hair: fixed to the skull */
    put_s(w, "\n<path d=\"M41,80C36,40 62,17 100,17C138,17 164,40 159,80C154,60 146,50 132,46"
             "C112,52 84,40 62,50C52,56 46,66 41,80Z\" fill=\"" C_HAIR "\"/>");
}

static void draw_cheeks(writer_t *w, const face_points_t *f)
{
    put_circle(w, f->p[FACE_P_5_3].x, f->p[FACE_P_5_3].y, 9.0f, 5.0f, "fill=\"#e8897f\" opacity=\"0.35\"");
    put_circle(w, f->p[FACE_P_5_4].x, f->p[FACE_P_5_4].y, 9.0f, 5.0f, "fill=\"#e8897f\" opacity=\"0.35\"");
}

static void draw_brows(writer_t *w, const face_points_t *f)
{
    xy_t l[3], r[3];
    float squeeze;
    l[0] = at(f, FACE_P_4_1); l[1] = at(f, FACE_P_4_3); l[2] = at(f, FACE_P_4_5);
    r[0] = at(f, FACE_P_4_2); r[1] = at(f, FACE_P_4_4); r[2] = at(f, FACE_P_4_6);
    put_s(w, "<path d=\"");
    put_curve(w, l, 3, 1, 0);
    put_curve(w, r, 3, 1, 0);
    put_s(w, "\" fill=\"none\" stroke=\"" C_HAIR "\" stroke-width=\"3.6\" stroke-linecap=\"round\"/>");
    /* knitted brows fold the skin between them: two short vertical lines */
    squeeze = (neutral[FACE_P_4_1].x - l[0].x) + (r[0].x - neutral[FACE_P_4_2].x);
    if (squeeze > 1.0f) {
        float my = (l[0].y + r[0].y) / 2.0f;
        put_s(w, "<path d=\"M97,");
        put_num(w, my + 2.0f);
        put_s(w, "v7M103,");
        put_num(w, my + 2.0f);
        put_s(w, "v7\" stroke=\"" C_LINE "\" stroke-width=\"0.7\" stroke-linecap=\"round\" opacity=\"");
        put_num(w, clampf(squeeze / 10.0f, 0.0f, 0.8f));
        put_s(w, "\"/>");
    }
}

static void draw_eyes(writer_t *w, const face_points_t *f, const char *prefix)
{
    int side;
    for (side = 0; side < 2; side++) {
        eye_t e;
        xy_t c = at(f, side == 0 ? FACE_P_3_5 : FACE_P_3_6);
        if (side)
            put_c(w, '\n');
        eye_shape(f, side, &e);
        if (!e.closed) {
            put_s(w, "<path d=\"");
            put_eye_path(w, &e);
            put_s(w, "\" fill=\"#fff\"/><g");
            put_clip(w, prefix, side == 0 ? "-el" : "-er");
            put_c(w, '>');
            put_circle(w, c.x, c.y, f->iris_rx[side], f->iris_ry[side], "fill=\"#5b7fa6\" stroke=\"#2f4a66\" stroke-width=\"0.5\"");
            put_circle(w, c.x, c.y, f->pupil_r[side] * f->iris_rx[side] / f->iris_ry[side],
                       f->pupil_r[side], "fill=\"#151515\"");
            put_circle(w, c.x + 1.3f, c.y - 1.5f, 0.9f, 0.9f, "fill=\"#fff\"");
            put_s(w, "</g>");
        }
        /* lids: the upper one drawn heavier (lashes); a closed eye is the lid line alone */
        put_s(w, "<path d=\"M");
        put_xy(w, e.inner.x, e.inner.y);
        put_quad_through(w, e.inner, e.upper_mid, e.outer);
        put_s(w, "\" fill=\"none\" stroke=\"#2a1c14\" stroke-width=\"1.6\" stroke-linecap=\"round\"/>");
        if (!e.closed) {
            put_s(w, "<path d=\"M");
            put_xy(w, e.inner.x, e.inner.y);
            put_quad_through(w, e.inner, e.lower_mid, e.outer);
            put_s(w, "\" fill=\"none\" stroke=\"" C_LINE "\" stroke-width=\"0.7\"/>");
        }
    }
}

static void draw_nose(writer_t *w, const face_points_t *f)
{
    xy_t tip = at(f, FACE_P_9_3), base = at(f, FACE_P_9_15);
    xy_t wl = at(f, FACE_P_9_1), wr = at(f, FACE_P_9_2);
    xy_t pts[7];
    pts[0] = xy(wr.x + 2.5f, wr.y - 6.0f);
    pts[1] = wr;
    pts[2] = xy((wr.x + base.x) / 2.0f, base.y - 0.5f);
    pts[3] = base;
    pts[4] = xy((wl.x + base.x) / 2.0f, base.y - 0.5f);
    pts[5] = wl;
    pts[6] = xy(wl.x - 2.5f, wl.y - 6.0f);
    put_s(w, "<path d=\"M95,100C94,110 93,118 93.5,");
    put_num(w, wr.y - 8.0f);
    put_s(w, "M105,100C106,110 107,118 106.5,");
    put_num(w, wl.y - 8.0f);
    put_s(w, "\" fill=\"none\" stroke=\"" C_LINE "\" stroke-width=\"0.7\" opacity=\"0.45\"/><path d=\"");
    put_curve(w, pts, 7, 1, 0);
    put_s(w, "M");
    put_xy(w, tip.x - 3.0f, tip.y);
    put_s(w, "q3,1.6 6,0\" fill=\"none\" stroke=\"" C_LINE "\" stroke-width=\"1\" stroke-linecap=\"round\"/>");
    put_circle(w, (wr.x + base.x) / 2.0f + 0.5f, base.y - 1.8f, 2.0f, 1.0f, "fill=\"#5a3a2e\" opacity=\"0.7\"");
    put_circle(w, (wl.x + base.x) / 2.0f - 0.5f, base.y - 1.8f, 2.0f, 1.0f, "fill=\"#5a3a2e\" opacity=\"0.7\"");
}

static void draw_mouth(writer_t *w, const face_points_t *f, const char *prefix)
{
    lips_t l;
    xy_t back[5];
    int side;
    float jaw_dx = f->p[FACE_P_2_1].x - neutral[FACE_P_2_1].x;
    float jaw_dy = f->p[FACE_P_2_1].y - neutral[FACE_P_2_1].y;
    lips_shape(f, &l);

    /* inside of the mouth, with the upper teeth fixed to the skull and the lower ones on the jaw */
    put_s(w, "<path d=\"");
    put_mouth_path(w, &l);
    put_s(w, "\" fill=\"" C_MOUTH "\"/><g");
    put_clip(w, prefix, "-m");
    put_s(w, " fill=\"#f7f4ec\"><rect x=\"84\" y=\"150\" width=\"32\" height=\"11.5\" rx=\"1.5\"/><rect");
    put_attr_num(w, "x", 86.0f + jaw_dx);
    put_attr_num(w, "y", 160.5f + jaw_dy);
    put_s(w, " width=\"28\" height=\"12\" rx=\"1.5\"/></g>");

    /* upper lip: outer contour left to right, then the inner contour back */
    reverse5(l.upper_inner, back);
    put_s(w, "\n<path d=\"");
    put_curve(w, l.upper_outer, 5, 1, 0);
    put_curve(w, back, 5, 0, 0);
    put_c(w, 'Z');
    reverse5(l.lower_outer, back);
    put_curve(w, l.lower_inner, 5, 1, 0);
    put_curve(w, back, 5, 0, 0);
    put_s(w, "Z\" fill=\"" C_LIP "\" stroke=\"#8e3440\" stroke-width=\"0.6\" stroke-linejoin=\"round\"/>");
    /* the line where the lips meet */
    put_s(w, "<path d=\"");
    put_curve(w, l.upper_inner, 5, 1, 0);
    put_s(w, "\" fill=\"none\" stroke=\"" C_MOUTH "\" stroke-width=\"0.9\" stroke-linecap=\"round\"/>");

    /* smile lines (nasolabial folds): they deepen as the outer corners rise and spread */
    for (side = 0; side < 2; side++) {
        face_point_id_t corner = side == 0 ? FACE_P_8_3 : FACE_P_8_4;
        xy_t c = at(f, corner), wing = at(f, side == 0 ? FACE_P_9_1 : FACE_P_9_2);
        float out = side == 0 ? 1.0f : -1.0f;
        /* the lips' own motion: without the half of the jaw's that the corners ride along */
        float lift = (neutral[corner].y - c.y + 0.5f * jaw_dy) + out * (c.x - neutral[corner].x - 0.5f * jaw_dx);
        if (lift > 1.0f) {
            put_s(w, "\n<path d=\"M");
            put_xy(w, wing.x + out * 3.0f, wing.y + 1.0f);
            put_s(w, "Q");
            put_xy(w, c.x + out * 7.0f, (wing.y + c.y) / 2.0f + 2.0f);
            put_c(w, ' ');
            put_xy(w, c.x + out * 3.5f, c.y + 4.0f);
            put_s(w, "\" fill=\"none\" stroke=\"" C_LINE "\" stroke-width=\"0.8\" stroke-linecap=\"round\" opacity=\"");
            put_num(w, clampf(lift / 12.0f, 0.0f, 0.7f));
            put_s(w, "\"/>");
        }
    }

    /* chin crease at the chin boss 2.10 */
    put_s(w, "\n<path d=\"M");
    put_xy(w, f->p[FACE_P_2_10].x - 6.0f, f->p[FACE_P_2_10].y);
    put_s(w, "q6,2.2 12,0\" fill=\"none\" stroke=\"" C_LINE "\" stroke-width=\"0.8\" opacity=\"0.5\"/>");
}

/* Side profile of the lower face, looking at the face's left side: depth (z) becomes +x. The y of
 * each point is the front view's, so it also shows the jaw and lips opening. Neutral: dashed. */
#define PROFILE_X 182.0f
static void profile_points(const face_points_t *f, xy_t *pts)
{
    const face_point_t *p = f->p;
    pts[0] = xy(PROFILE_X + 4.0f, 112.0f);
    pts[1] = xy(PROFILE_X + 28.0f + p[FACE_P_9_3].z, p[FACE_P_9_3].y);
    pts[2] = xy(PROFILE_X + 16.0f + p[FACE_P_9_15].z, p[FACE_P_9_15].y);
    pts[3] = xy(PROFILE_X + 19.0f + p[FACE_P_8_1].z, (p[FACE_P_8_1].y + p[FACE_P_2_2].y) / 2.0f);
    pts[4] = xy(PROFILE_X + 15.0f + p[FACE_P_2_2].z, p[FACE_P_2_2].y);
    pts[5] = xy(PROFILE_X + 15.0f + p[FACE_P_2_3].z, p[FACE_P_2_3].y > p[FACE_P_2_2].y ? p[FACE_P_2_3].y : p[FACE_P_2_2].y);
    pts[6] = xy(PROFILE_X + 18.0f + p[FACE_P_8_2].z, (p[FACE_P_8_2].y + p[FACE_P_2_3].y) / 2.0f + 1.0f);
    pts[7] = xy(PROFILE_X + 12.0f + p[FACE_P_2_10].z, p[FACE_P_2_10].y - 4.0f);
    pts[8] = xy(PROFILE_X + 16.0f + p[FACE_P_2_10].z, p[FACE_P_2_10].y + 6.0f);
    pts[9] = xy(PROFILE_X + 8.0f + p[FACE_P_2_1].z, p[FACE_P_2_1].y);
    pts[10] = xy(PROFILE_X - 6.0f, p[FACE_P_2_1].y + 8.0f);
}

static void draw_profile(writer_t *w, const face_points_t *f)
{
    face_points_t neutral_face;
    xy_t pts[11];
    (void)face_points(0, &neutral_face);
    put_s(w, "<g><rect x=\"172\" y=\"104\" width=\"56\" height=\"116\" rx=\"4\" fill=\"#f4f4f6\" stroke=\"#ccc\" stroke-width=\"0.6\"/>"
             "<text x=\"200\" y=\"216\" font-family=\"sans-serif\" font-size=\"7\" text-anchor=\"middle\" fill=\"#888\">side</text>");
    profile_points(&neutral_face, pts);
    put_s(w, "\n<path d=\"");
    put_curve(w, pts, 11, 1, 0);
    put_s(w, "\" fill=\"none\" stroke=\"#999\" stroke-width=\"0.7\" stroke-dasharray=\"2,1.5\"/>");
    profile_points(f, pts);
    put_s(w, "\n<path d=\"");
    put_curve(w, pts, 11, 1, 0);
    put_s(w, "\" fill=\"none\" stroke=\"" C_LINE "\" stroke-width=\"1.2\" stroke-linejoin=\"round\"/>\n</g>");
}

/* The opening tags: a whole SVG document, or a group placed at (x, y). */
static void svg_open(writer_t *w, const face_style_t *style)
{
    float width = (float)(style->profile ? FACE_WIDTH : FACE_WIDTH_NO_PROFILE);
    if (style->standalone) {
        put_s(w, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\"");
        put_attr_num(w, "width", width * style->scale);
        put_attr_num(w, "height", (float)FACE_HEIGHT * style->scale);
        put_s(w, " viewBox=\"0 0 ");
        put_num(w, width);
        put_c(w, ' ');
        put_uint(w, FACE_HEIGHT);
        put_s(w, "\"><rect width=\"100%\" height=\"100%\" fill=\"#fff\"/>\n<g");
    } else {
        put_s(w, "<g transform=\"translate(");
        put_xy(w, style->x, style->y);
        put_s(w, ") scale(");
        put_num(w, style->scale);
        put_s(w, ")\"");
    }
    put_s(w, " id=\"");
    put_id(w, style->id, "\"");
    put_s(w, ">\n<defs>");
}

/* The clip paths of the eyes and the mouth. */
static void svg_defs(writer_t *w, const face_points_t *f, const face_style_t *style)
{
    eye_t e;
    lips_t l;
    int side;
    for (side = 0; side < 2; side++) {
        put_s(w, "\n<clipPath id=\"");
        put_id(w, style->id, side == 0 ? "-el\"><path d=\"" : "-er\"><path d=\"");
        eye_shape(f, side, &e);
        put_eye_path(w, &e);
        put_s(w, "\"/></clipPath>");
    }
    put_s(w, "\n<clipPath id=\"");
    put_id(w, style->id, "-m\"><path d=\"");
    lips_shape(f, &l);
    put_mouth_path(w, &l);
    put_s(w, "\"/></clipPath></defs>\n");
}

/* The face (turned by the head roll), the profile, the label, the closing tags. */
static void svg_face(writer_t *w, const face_points_t *f, const face_style_t *style)
{
    put_s(w, "<g transform=\"rotate(");
    put_num(w, f->head_roll_deg);
    put_s(w, " 100 215)\">");
    draw_head(w, f);
    put_c(w, '\n');
    draw_cheeks(w, f);
    put_c(w, '\n');
    draw_brows(w, f);
    put_c(w, '\n');
    draw_eyes(w, f, style->id);
    put_c(w, '\n');
    draw_nose(w, f);
    put_c(w, '\n');
    draw_mouth(w, f, style->id);
    put_s(w, "</g>\n");
    if (style->profile) {
        draw_profile(w, f);
        put_c(w, '\n');
    }
    if (style->label) {
        put_s(w, "<text x=\"100\" y=\"239\" font-family=\"sans-serif\" font-size=\"12\" text-anchor=\"middle\" fill=\"#222\">");
        put_escaped(w, style->label);
        put_s(w, "</text>\n");
    }
    put_s(w, "</g>");
    if (style->standalone)
        put_s(w, "\n</svg>\n");
}

long face_svg(const pepfap_fap_frame_t *frame, const face_style_t *style_in, char *buf, size_t cap)
{
    face_style_t style;
    face_points_t f;
    writer_t w;

    if (style_in)
        style = *style_in;
    else
        face_style_default(&style);
    if (!(style.scale > 0.0f))
        return PEPFAP_ERR_ARG;
    if (face_points(frame, &f) != PEPFAP_OK)
        return PEPFAP_ERR_NULL;
    w.buf = buf;
    w.cap = cap;
    w.len = 0;
    svg_open(&w, &style);
    svg_defs(&w, &f, &style);
    svg_face(&w, &f, &style);
    if (!buf)
        return (long)w.len;
    if (w.len + 1u > cap) {
        if (cap > 0)
            buf[0] = '\0';
        return PEPFAP_ERR_BUF_SMALL;
    }
    buf[w.len] = '\0';
    return (long)w.len;
}
