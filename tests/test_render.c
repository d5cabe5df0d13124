/* SPDX-License-Identifier: Zlib */
/*
 * The preview face (tools/pepfap/face.c): FAPU, the direction of every PEP-driven FAP, isolation
 * of unrelated features, and well-formed SVG.
 *
 * Expected directions come from the FAP table (ref/spec/mpeg4-fap-coding.md, section 2),
 * written here by hand in SVG axes: "up" = y decreases, "down" = y increases, the face's own
 * "left" = x increases (the viewer's right in a front view), "right" = x decreases, "forward" = z
 * increases (toward the viewer).
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "face.h"
#include "fapfile.h"
#include "pepfap.h"

enum { X, Y, Z };
#define UP Y, -1
#define DOWN Y, +1
#define LEFT X, +1  /* the face's own left */
#define RIGHT X, -1 /* the face's own right */
#define FORWARD Z, +1

#define END_SET 255
#define MAX_SET 20

/* Each FAP: the feature point it is defined on, the direction of its positive value, and every
 * point it may move (its region); all other points must stay where they are. */
typedef struct {
    unsigned fap;
    int point;
    int axis, sign;
    int may_move[MAX_SET];
} fap_case_t;

/* regions */
#define LOWER_LIP FACE_P_2_3, FACE_P_2_8, FACE_P_2_9, FACE_P_8_2, FACE_P_8_7, FACE_P_8_8
#define UPPER_LIP FACE_P_2_2, FACE_P_2_6, FACE_P_2_7, FACE_P_8_1, FACE_P_8_5, FACE_P_8_6
#define CORNERS FACE_P_2_4, FACE_P_2_5, FACE_P_8_3, FACE_P_8_4
#define CHIN FACE_P_2_1, FACE_P_2_10, FACE_P_2_11, FACE_P_2_12, FACE_P_2_13, FACE_P_2_14
#define BROW_L FACE_P_4_1, FACE_P_4_3, FACE_P_4_5
#define BROW_R FACE_P_4_2, FACE_P_4_4, FACE_P_4_6

static const fap_case_t pep_faps[] = {
    /* the jaw carries the chin and the lower lip (and half of the corners) */
    {3, FACE_P_2_1, DOWN, {CHIN, LOWER_LIP, CORNERS, END_SET}},         /* open_jaw */
    {4, FACE_P_2_2, DOWN, {FACE_P_2_2, END_SET}},                        /* lower_t_midlip */
    {5, FACE_P_2_3, UP, {FACE_P_2_3, END_SET}},                          /* raise_b_midlip */
    {6, FACE_P_2_4, LEFT, {FACE_P_2_4, END_SET}},                        /* stretch_l_cornerlip */
    {7, FACE_P_2_5, RIGHT, {FACE_P_2_5, END_SET}},                       /* stretch_r_cornerlip */
    {8, FACE_P_2_6, DOWN, {FACE_P_2_6, END_SET}},                        /* lower_t_lip_lm */
    {9, FACE_P_2_7, DOWN, {FACE_P_2_7, END_SET}},                        /* lower_t_lip_rm */
    {10, FACE_P_2_8, UP, {FACE_P_2_8, END_SET}},                         /* raise_b_lip_lm */
    {11, FACE_P_2_9, UP, {FACE_P_2_9, END_SET}},                         /* raise_b_lip_rm */
    {12, FACE_P_2_4, UP, {FACE_P_2_4, END_SET}},                         /* raise_l_cornerlip */
    {13, FACE_P_2_5, UP, {FACE_P_2_5, END_SET}},                         /* raise_r_cornerlip */
    {15, FACE_P_2_1, RIGHT, {CHIN, LOWER_LIP, CORNERS, END_SET}},        /* shift_jaw */
    {16, FACE_P_2_3, FORWARD, {LOWER_LIP, END_SET}},                     /* push_b_lip */
    {17, FACE_P_2_2, FORWARD, {UPPER_LIP, END_SET}},                     /* push_t_lip */
    {19, FACE_P_3_1, DOWN, {FACE_P_3_1, END_SET}},                       /* close_t_l_eyelid */
    {20, FACE_P_3_2, DOWN, {FACE_P_3_2, END_SET}},                       /* close_t_r_eyelid */
    {21, FACE_P_3_3, UP, {FACE_P_3_3, END_SET}},                         /* close_b_l_eyelid */
    {22, FACE_P_3_4, UP, {FACE_P_3_4, END_SET}},                         /* close_b_r_eyelid */
    {23, FACE_P_3_5, LEFT, {FACE_P_3_5, END_SET}},                       /* yaw_l_eyeball */
    {24, FACE_P_3_6, LEFT, {FACE_P_3_6, END_SET}},                       /* yaw_r_eyeball */
    {25, FACE_P_3_5, DOWN, {FACE_P_3_5, END_SET}},                       /* pitch_l_eyeball */
    {26, FACE_P_3_6, DOWN, {FACE_P_3_6, END_SET}},                       /* pitch_r_eyeball */
    {31, FACE_P_4_1, UP, {FACE_P_4_1, END_SET}},                         /* raise_l_i_eyebrow */
    {32, FACE_P_4_2, UP, {FACE_P_4_2, END_SET}},                         /* raise_r_i_eyebrow */
    {33, FACE_P_4_3, UP, {FACE_P_4_3, END_SET}},                         /* raise_l_m_eyebrow */
    {34, FACE_P_4_4, UP, {FACE_P_4_4, END_SET}},                         /* raise_r_m_eyebrow */
    {35, FACE_P_4_5, UP, {FACE_P_4_5, END_SET}},                         /* raise_l_o_eyebrow */
    {36, FACE_P_4_6, UP, {FACE_P_4_6, END_SET}},                         /* raise_r_o_eyebrow */
    {37, FACE_P_4_3, RIGHT, {BROW_L, END_SET}},                          /* squeeze_l_eyebrow */
    {38, FACE_P_4_4, LEFT, {BROW_R, END_SET}},                           /* squeeze_r_eyebrow */
    {51, FACE_P_8_1, DOWN, {FACE_P_8_1, END_SET}},                       /* lower_t_midlip_o */
    {52, FACE_P_8_2, UP, {FACE_P_8_2, END_SET}},                         /* raise_b_midlip_o */
    {53, FACE_P_8_3, LEFT, {FACE_P_8_3, END_SET}},                       /* stretch_l_cornerlip_o */
    {54, FACE_P_8_4, RIGHT, {FACE_P_8_4, END_SET}},                      /* stretch_r_cornerlip_o */
    {55, FACE_P_8_5, DOWN, {FACE_P_8_5, END_SET}},                       /* lower_t_lip_lm_o */
    {56, FACE_P_8_6, DOWN, {FACE_P_8_6, END_SET}},                       /* lower_t_lip_rm_o */
    {57, FACE_P_8_7, UP, {FACE_P_8_7, END_SET}},                         /* raise_b_lip_lm_o */
    {58, FACE_P_8_8, UP, {FACE_P_8_8, END_SET}},                         /* raise_b_lip_rm_o */
    {59, FACE_P_8_3, UP, {FACE_P_8_3, END_SET}},                         /* raise_l_cornerlip_o */
    {60, FACE_P_8_4, UP, {FACE_P_8_4, END_SET}},                         /* raise_r_cornerlip_o */
};

/* FAPs outside the 40 that the model also shows. */
static const fap_case_t extra_faps[] = {
    {14, FACE_P_2_1, FORWARD, {CHIN, LOWER_LIP, CORNERS, END_SET}},      /* thrust_jaw */
    {18, FACE_P_2_10, UP, {FACE_P_2_10, END_SET}},                       /* depress_chin */
    {39, FACE_P_5_1, LEFT, {FACE_P_5_1, FACE_P_5_3, END_SET}},           /* puff_l_cheek */
    {40, FACE_P_5_2, RIGHT, {FACE_P_5_2, FACE_P_5_4, END_SET}},          /* puff_r_cheek */
    {41, FACE_P_5_3, UP, {FACE_P_5_3, END_SET}},                         /* lift_l_cheek */
    {42, FACE_P_5_4, UP, {FACE_P_5_4, END_SET}},                         /* lift_r_cheek */
    {61, FACE_P_9_1, LEFT, {FACE_P_9_1, END_SET}},                       /* stretch_l_nose */
    {62, FACE_P_9_2, RIGHT, {FACE_P_9_2, END_SET}},                      /* stretch_r_nose */
    {63, FACE_P_9_3, UP, {FACE_P_9_1, FACE_P_9_2, FACE_P_9_3, FACE_P_9_15, END_SET}}, /* raise_nose */
    {64, FACE_P_9_3, RIGHT, {FACE_P_9_3, FACE_P_9_15, END_SET}},         /* bend_nose */
    {65, FACE_P_EAR_L, UP, {FACE_P_EAR_L, END_SET}},                     /* raise_l_ear */
    {66, FACE_P_EAR_R, UP, {FACE_P_EAR_R, END_SET}},                     /* raise_r_ear */
    {67, FACE_P_EAR_L, LEFT, {FACE_P_EAR_L, END_SET}},                   /* pull_l_ear */
    {68, FACE_P_EAR_R, RIGHT, {FACE_P_EAR_R, END_SET}},                  /* pull_r_ear */
};

static float coord(const face_point_t *p, int axis)
{
    return axis == X ? p->x : axis == Y ? p->y : p->z;
}

static int in_set(const int *set, int point)
{
    int i;
    for (i = 0; i < MAX_SET && set[i] != END_SET; i++)
        if (set[i] == point)
            return 1;
    return 0;
}

/* A FAP value that moves a point by several face units: rotations 0.3 rad, distances 300 units. */
static int32_t test_value(unsigned fap)
{
    return (fap >= 23 && fap <= 26) ? 30000 : 300;
}

static char *render(const pepfap_fap_frame_t *frame)
{
    long n = face_svg(frame, NULL, NULL, 0);
    char *buf;
    assert_true(n > 0);
    buf = malloc((size_t)n + 1u);
    assert_non_null(buf);
    assert_int_equal(face_svg(frame, NULL, buf, (size_t)n + 1u), n);
    return buf;
}

static void check_cases(const fap_case_t *cases, size_t count)
{
    face_points_t neutral, moved;
    char *neutral_svg;
    size_t c;
    int i;

    assert_int_equal(face_points(NULL, &neutral), PEPFAP_OK);
    neutral_svg = render(NULL);
    for (c = 0; c < count; c++) {
        const fap_case_t *k = &cases[c];
        int s;
        for (s = -1; s <= 1; s += 2) {
            pepfap_fap_frame_t frame;
            float delta;
            char *svg;
            pepfap_fap_clear(&frame);
            pepfap_fap_set(&frame, k->fap, s * test_value(k->fap));
            assert_int_equal(face_points(&frame, &moved), PEPFAP_OK);
            delta = coord(&moved.p[k->point], k->axis) - coord(&neutral.p[k->point], k->axis);
            if (!(delta * (float)(s * k->sign) >= 0.5f))
                fail_msg("FAP %u = %d: point %d moved %.3f along axis %d, expected sign %d",
                         k->fap, s * test_value(k->fap), k->point, delta, k->axis, s * k->sign);
            for (i = 0; i < FACE_NUM_POINTS; i++) {
                if (in_set(k->may_move, i))
                    continue;
                if (moved.p[i].x != neutral.p[i].x || moved.p[i].y != neutral.p[i].y ||
                    moved.p[i].z != neutral.p[i].z)
                    fail_msg("FAP %u moved unrelated point %d", k->fap, i);
            }
            /* something visible changed (forward motions show in the profile inset) */
            svg = render(&frame);
            if (strcmp(svg, neutral_svg) == 0)
                fail_msg("FAP %u = %d does not change the SVG", k->fap, s * test_value(k->fap));
            free(svg);
        }
    }
    free(neutral_svg);
}

static void test_every_pep_fap_moves_its_feature_the_right_way(void **state)
{
    size_t i, j;
    (void)state;
    /* the 40 FAPs of the paper's Table 2, each exactly once */
    assert_int_equal(sizeof pep_faps / sizeof pep_faps[0], 40);
    for (i = 0; i < 40; i++)
        for (j = i + 1; j < 40; j++)
            assert_int_not_equal(pep_faps[i].fap, pep_faps[j].fap);
    check_cases(pep_faps, sizeof pep_faps / sizeof pep_faps[0]);
}

static void test_extra_faps_move_their_features(void **state)
{
    (void)state;
    check_cases(extra_faps, sizeof extra_faps / sizeof extra_faps[0]);
}

/* The face's own left is the viewer's right: every left point lies at x > the midline. */
static void test_left_is_the_viewers_right(void **state)
{
    static const int left[] = {FACE_P_2_4, FACE_P_2_6, FACE_P_2_8, FACE_P_3_1, FACE_P_3_5,
                               FACE_P_4_1, FACE_P_4_3, FACE_P_4_5, FACE_P_8_3, FACE_P_8_5,
                               FACE_P_8_7, FACE_P_9_1, FACE_P_EAR_L};
    static const int right[] = {FACE_P_2_5, FACE_P_2_7, FACE_P_2_9, FACE_P_3_2, FACE_P_3_6,
                                FACE_P_4_2, FACE_P_4_4, FACE_P_4_6, FACE_P_8_4, FACE_P_8_6,
                                FACE_P_8_8, FACE_P_9_2, FACE_P_EAR_R};
    face_points_t f;
    size_t i;
    (void)state;
    assert_int_equal(face_points(NULL, &f), PEPFAP_OK);
    for (i = 0; i < sizeof left / sizeof left[0]; i++) {
        assert_true(f.p[left[i]].x > FACE_CENTER_X);
        assert_true(f.p[right[i]].x < FACE_CENTER_X);
        /* and the neutral face is symmetric */
        assert_float_equal(f.p[left[i]].x - FACE_CENTER_X, FACE_CENTER_X - f.p[right[i]].x, 1e-4);
        assert_float_equal(f.p[left[i]].y, f.p[right[i]].y, 1e-4);
    }
}

/* FAPU: section 3 of the spec, measured on the neutral points (y grows downward here). */
static void test_fapu_follow_the_definition(void **state)
{
    face_points_t f;
    face_fapu_t u;
    (void)state;
    assert_int_equal(face_points(NULL, &f), PEPFAP_OK);
    face_fapu(&u);
    assert_float_equal(u.irisd * 1024.0f, f.p[FACE_P_3_3].y - f.p[FACE_P_3_1].y, 1e-3); /* 3.1.y - 3.3.y */
    assert_float_equal(u.irisd * 1024.0f, f.p[FACE_P_3_4].y - f.p[FACE_P_3_2].y, 1e-3); /* = 3.2.y - 3.4.y */
    assert_float_equal(u.es * 1024.0f, f.p[FACE_P_3_5].x - f.p[FACE_P_3_6].x, 1e-3);    /* 3.5.x - 3.6.x */
    assert_float_equal(u.ens * 1024.0f, f.p[FACE_P_9_15].y - f.p[FACE_P_3_5].y, 1e-3);  /* 3.5.y - 9.15.y */
    assert_float_equal(u.mns * 1024.0f, f.p[FACE_P_2_2].y - f.p[FACE_P_9_15].y, 1e-3);  /* 9.15.y - 2.2.y */
    assert_float_equal(u.mw * 1024.0f, f.p[FACE_P_8_3].x - f.p[FACE_P_8_4].x, 1e-3);    /* 8.3.x - 8.4.x */
    /* plausible proportions of a human face: eyes further apart than the mouth is wide, the nose
     * longer than the upper lip, the iris smaller than all */
    assert_true(u.es > u.mw && u.ens > u.mns && u.mns > u.irisd);
}

/* Displacement = value x FAPU: 1024 units move a point by exactly its base distance. */
static void test_displacement_is_value_times_fapu(void **state)
{
    face_points_t n, f;
    pepfap_fap_frame_t frame;
    (void)state;
    assert_int_equal(face_points(NULL, &n), PEPFAP_OK);

    /* raise_l_cornerlip = 1024 MNS lifts the corner by MNS0 = 9.15.y - 2.2.y */
    pepfap_fap_clear(&frame);
    pepfap_fap_set(&frame, 12, 1024);
    assert_int_equal(face_points(&frame, &f), PEPFAP_OK);
    assert_float_equal(n.p[FACE_P_2_4].y - f.p[FACE_P_2_4].y, n.p[FACE_P_2_2].y - n.p[FACE_P_9_15].y, 1e-3);

    /* close_t_l_eyelid = 1024 IRISD brings the upper lid down onto the lower lid (a closed eye) */
    pepfap_fap_clear(&frame);
    pepfap_fap_set(&frame, 19, 1024);
    assert_int_equal(face_points(&frame, &f), PEPFAP_OK);
    assert_float_equal(f.p[FACE_P_3_1].y, n.p[FACE_P_3_3].y, 1e-3);

    /* stretch_r_cornerlip_o = -512 MW moves the right corner inward by MW0 / 2 */
    pepfap_fap_clear(&frame);
    pepfap_fap_set(&frame, 54, -512);
    assert_int_equal(face_points(&frame, &f), PEPFAP_OK);
    assert_float_equal(f.p[FACE_P_8_4].x - n.p[FACE_P_8_4].x, (n.p[FACE_P_8_3].x - n.p[FACE_P_8_4].x) / 2.0f, 1e-3);

    /* squeeze_l_eyebrow = 1024 ES moves the brow middle (FDP 4.3) by ES0 toward the midline */
    pepfap_fap_clear(&frame);
    pepfap_fap_set(&frame, 37, 1024);
    assert_int_equal(face_points(&frame, &f), PEPFAP_OK);
    assert_float_equal(n.p[FACE_P_4_3].x - f.p[FACE_P_4_3].x, n.p[FACE_P_3_5].x - n.p[FACE_P_3_6].x, 1e-3);

    /* raise_r_o_eyebrow = -256 ENS lowers the outer end of the right brow by ENS0 / 4 */
    pepfap_fap_clear(&frame);
    pepfap_fap_set(&frame, 36, -256);
    assert_int_equal(face_points(&frame, &f), PEPFAP_OK);
    assert_float_equal(f.p[FACE_P_4_6].y - n.p[FACE_P_4_6].y, (n.p[FACE_P_9_15].y - n.p[FACE_P_3_5].y) / 4.0f, 1e-3);
}

/* Every displacement FAP of both lists moves its own feature point by exactly value x the FAPU
 * that the library's FAP table (tables/fap_table.csv, checked against the spec by
 * test_fap_info) names for it: face.c keeps its own unit per FAP, and this catches a wrong one. */
static float fapu_of(const face_fapu_t *u, unsigned unit)
{
    switch (unit) {
    case PEPFAP_UNIT_IRISD: return u->irisd;
    case PEPFAP_UNIT_ES: return u->es;
    case PEPFAP_UNIT_ENS: return u->ens;
    case PEPFAP_UNIT_MNS: return u->mns;
    case PEPFAP_UNIT_MW: return u->mw;
    default: return 0.0f;
    }
}

static void check_units(const fap_case_t *cases, size_t count)
{
    face_points_t n, f;
    face_fapu_t u;
    size_t c;
    face_fapu(&u);
    assert_int_equal(face_points(NULL, &n), PEPFAP_OK);
    for (c = 0; c < count; c++) {
        const fap_case_t *k = &cases[c];
        pepfap_fap_info_t info;
        pepfap_fap_frame_t frame;
        float delta, want;
        assert_int_equal(pepfap_fap_info(k->fap, &info), PEPFAP_OK);
        if (info.unit == PEPFAP_UNIT_AU)
            continue; /* eyeball rotations: test_eyeball_rotation_follows_sine */
        pepfap_fap_clear(&frame);
        pepfap_fap_set(&frame, k->fap, 256);
        assert_int_equal(face_points(&frame, &f), PEPFAP_OK);
        delta = coord(&f.p[k->point], k->axis) - coord(&n.p[k->point], k->axis);
        want = (float)k->sign * 256.0f * fapu_of(&u, info.unit);
        if (!(want != 0.0f && fabsf(delta - want) < 1e-3f))
            fail_msg("FAP %u = 256 %s: point %d moved %.4f, want %.4f", k->fap,
                     pepfap_unit_name((pepfap_unit_t)info.unit), k->point, delta, want);
    }
}

static void test_each_fap_moves_by_its_table_unit(void **state)
{
    (void)state;
    check_units(pep_faps, sizeof pep_faps / sizeof pep_faps[0]);
    check_units(extra_faps, sizeof extra_faps / sizeof extra_faps[0]);
}

/* An unmasked value does not count: a .fap frame only says what its mask says. */
static void test_unmasked_values_are_ignored(void **state)
{
    face_points_t n, f;
    pepfap_fap_frame_t frame;
    (void)state;
    pepfap_fap_clear(&frame);
    frame.value[12 - 1] = 500; /* no mask bit */
    assert_int_equal(face_points(NULL, &n), PEPFAP_OK);
    assert_int_equal(face_points(&frame, &f), PEPFAP_OK);
    assert_memory_equal(&n, &f, sizeof n);
    assert_int_equal(face_points(&frame, NULL), PEPFAP_ERR_NULL);
}

/* The iris moves on a sphere: its offset scales with sin(angle) (checked against libm), and
 * stays inside the eye even for the absurd angles of real files (F23 = 600000 in
 * interpolation_emot.fap). */
static void test_eyeball_rotation_follows_sine(void **state)
{
    face_points_t n, a, b, big;
    pepfap_fap_frame_t frame;
    float da, db;
    (void)state;
    assert_int_equal(face_points(NULL, &n), PEPFAP_OK);
    pepfap_fap_clear(&frame);
    pepfap_fap_set(&frame, 24, 30000); /* 0.3 rad */
    assert_int_equal(face_points(&frame, &a), PEPFAP_OK);
    pepfap_fap_set(&frame, 24, 90000); /* 0.9 rad */
    assert_int_equal(face_points(&frame, &b), PEPFAP_OK);
    da = a.p[FACE_P_3_6].x - n.p[FACE_P_3_6].x;
    db = b.p[FACE_P_3_6].x - n.p[FACE_P_3_6].x;
    assert_float_equal(da / db, sin(0.3) / sin(0.9), 1e-3);
    assert_true(b.iris_rx[1] < a.iris_rx[1] && a.iris_rx[1] < n.iris_rx[1]); /* foreshortened */
    assert_float_equal(b.iris_rx[1] / n.iris_rx[1], cos(0.9), 1e-3);
    assert_float_equal(a.iris_ry[1], n.iris_ry[1], 1e-6); /* yaw alone keeps the height */

    pepfap_fap_set(&frame, 24, 600000);
    pepfap_fap_set(&frame, 26, -600000);
    assert_int_equal(face_points(&frame, &big), PEPFAP_OK);
    assert_true(big.p[FACE_P_3_6].x < n.p[FACE_P_3_12].x); /* between the eye corners */
    assert_true(big.p[FACE_P_3_6].x > n.p[FACE_P_3_8].x - 1.0f);
    assert_true(big.p[FACE_P_3_6].y > n.p[FACE_P_4_4].y);   /* below the brow */
}

static void check_svg(const char *svg);

/* Head rotation (F48-F50, 1e-5 rad): yaw to the face's left carries the nose to the viewer's
 * right; pitch down lowers it; roll to the face's right tilts the top of the head to the viewer's
 * left, i.e. counter-clockwise on screen: a negative SVG angle. */
static void test_head_rotation_directions(void **state)
{
    face_points_t n, f;
    pepfap_fap_frame_t frame;
    char *svg;
    (void)state;
    assert_int_equal(face_points(NULL, &n), PEPFAP_OK);
    pepfap_fap_clear(&frame);
    pepfap_fap_set(&frame, 49, 10000);
    pepfap_fap_set(&frame, 48, 10000);
    assert_int_equal(face_points(&frame, &f), PEPFAP_OK);
    assert_true(f.p[FACE_P_9_3].x > n.p[FACE_P_9_3].x + 1.0f);
    assert_true(f.p[FACE_P_9_3].y > n.p[FACE_P_9_3].y + 1.0f);
    assert_true(f.p[FACE_P_HEAD_TOP].x == n.p[FACE_P_HEAD_TOP].x); /* the silhouette stays */
    pepfap_fap_clear(&frame);
    pepfap_fap_set(&frame, 50, 10000); /* 0.1 rad = 5.73 degrees */
    assert_int_equal(face_points(&frame, &f), PEPFAP_OK);
    assert_float_equal(f.head_roll_deg, -5.7296, 1e-3);
    svg = render(&frame);
    assert_non_null(strstr(svg, "rotate(-5.73 "));
    free(svg);
}

/* ---- expressions read as their names ------------------------------------------------------- */

/* What a person looks at, as numbers (face units, positive = the named direction). */
typedef struct {
    float corners_up;    /* mean rise of the four lip corners */
    float mouth_open;    /* gap between the inner lips at the middle */
    float chin_down;
    float inner_brows_up, middle_brows_up;
    float inner_brows_in; /* toward the midline */
    float eyes_open;     /* lid distance minus the neutral one */
    float gaze_down;     /* mean drop of the two iris centres */
    float mouth_wider;   /* outer corner-to-corner width minus the neutral one */
} looks_t;

static looks_t look_at(const pepfap_fap_frame_t *frame)
{
    face_points_t n, f;
    looks_t l;
    assert_int_equal(face_points(NULL, &n), PEPFAP_OK);
    assert_int_equal(face_points(frame, &f), PEPFAP_OK);
#define UP_BY(id) (n.p[id].y - f.p[id].y)
    l.corners_up = (UP_BY(FACE_P_2_4) + UP_BY(FACE_P_2_5) + UP_BY(FACE_P_8_3) + UP_BY(FACE_P_8_4)) / 4.0f;
    l.mouth_open = f.p[FACE_P_2_3].y - f.p[FACE_P_2_2].y;
    l.chin_down = -UP_BY(FACE_P_2_1);
    l.inner_brows_up = (UP_BY(FACE_P_4_1) + UP_BY(FACE_P_4_2)) / 2.0f;
    l.middle_brows_up = (UP_BY(FACE_P_4_3) + UP_BY(FACE_P_4_4)) / 2.0f;
    l.inner_brows_in = ((n.p[FACE_P_4_1].x - f.p[FACE_P_4_1].x) + (f.p[FACE_P_4_2].x - n.p[FACE_P_4_2].x)) / 2.0f;
    l.eyes_open = ((f.p[FACE_P_3_3].y - f.p[FACE_P_3_1].y) + (f.p[FACE_P_3_4].y - f.p[FACE_P_3_2].y)) / 2.0f -
                  (n.p[FACE_P_3_3].y - n.p[FACE_P_3_1].y);
    l.gaze_down = -(UP_BY(FACE_P_3_5) + UP_BY(FACE_P_3_6)) / 2.0f;
    l.mouth_wider = (f.p[FACE_P_8_3].x - f.p[FACE_P_8_4].x) - (n.p[FACE_P_8_3].x - n.p[FACE_P_8_4].x);
#undef UP_BY
    return l;
}

/* The paper authors' own targets (spec B.1), drawn: the signs of their FAPs, seen on the face.
 * Records in the file: anger, disgust, fear, sadness, surprise, joy, neutral. */
static void test_lab_expressions_look_like_their_names(void **state)
{
    const char *shared = getenv("PEPFAP_SHARED");
    char path[512];
    fapfile_read_opts_t opts;
    fapfile_t file;
    looks_t anger, sadness, surprise, joy, neutral;
    (void)state;
    snprintf(path, sizeof path, "%s/data/fap/crystal-ttvs/7_basic_emotion.fap", shared ? shared : "ref");
    fapfile_read_opts_default(&opts);
    opts.clamp = 0;
    opts.diag = NULL;
    assert_int_equal(fapfile_load(path, &opts, &file), 0);
    assert_int_equal(file.count, 7);
    anger = look_at(&file.frames[0]);
    sadness = look_at(&file.frames[3]);
    surprise = look_at(&file.frames[4]);
    joy = look_at(&file.frames[5]);
    neutral = look_at(&file.frames[6]);

    /* joy: F12 = F13 = F59 = F60 = 353.2 MNS lift the corners by 353 x 20/1024 = 6.9 units */
    assert_true(joy.corners_up > 5.0f);
    /* sadness: the corners fall (-223.2), the inner brows rise (F31 = 150), the lids narrow (F19 = 300) */
    assert_true(sadness.corners_up < -3.0f);
    assert_true(sadness.inner_brows_up > 3.0f && sadness.middle_brows_up < 0.0f);
    assert_true(sadness.eyes_open < -2.0f);
    /* surprise: jaw down (F3 = 200), lips apart (F5 = -280 below F4 = -143), brows up (F33 = 200),
     * eyes wide (F19 = -300, F21 = -170) */
    assert_true(surprise.chin_down > 3.0f);
    assert_true(surprise.mouth_open > 5.0f);
    assert_true(surprise.middle_brows_up > 5.0f);
    assert_true(surprise.eyes_open > 3.0f);
    /* anger: brows down (F31 = -180) and knitted (F37 = F38 = 220), eyes narrowed (F19 = 240) */
    assert_true(anger.inner_brows_up < -5.0f && anger.inner_brows_in > 5.0f);
    assert_true(anger.eyes_open < -2.0f);
    /* neutral: only the 10-unit lip offsets, 0.2 units */
    assert_true(fabsf(neutral.corners_up) < 0.5f && fabsf(neutral.mouth_open) < 0.5f);
    fapfile_free(&file);
}

/* The presets of pep_to_fap() (what `pepfap render --sheet` draws) read the same way. */
static void test_presets_look_like_their_names(void **state)
{
    looks_t l[PEPFAP_NUM_EXPRESSIONS];
    char *svg;
    int e;
    (void)state;
    for (e = 0; e < PEPFAP_NUM_EXPRESSIONS; e++) {
        pepfap_pep_frame_t pep;
        pepfap_fap_frame_t frame;
        assert_true(pepfap_expression_pep((pepfap_expression_id_t)e, PEPFAP_Q14_ONE, &pep) >= 0);
        assert_true(pep_to_fap(&pep, PEPFAP_DEFAULT_OPTIONS, &frame) >= 0);
        l[e] = look_at(&frame);
        svg = render(&frame);
        check_svg(svg);
        free(svg);
    }
    /* Table 4: joy 3.2 = +0.74 (corners up), sadness 3.2 = -0.82, surprise 3.1 = +0.88 (lips part)
     * and 1.1 = +0.74 (brows up), anger 1.2 = +1 (knitted) with 1.3 = -0.76 (inner ends down) */
    assert_true(l[PEPFAP_EXPR_JOY].corners_up > 3.0f);
    assert_true(l[PEPFAP_EXPR_SADNESS].corners_up < -3.0f);
    assert_true(l[PEPFAP_EXPR_SADNESS].inner_brows_up > 2.0f);
    assert_true(l[PEPFAP_EXPR_SURPRISE].mouth_open > 5.0f);
    assert_true(l[PEPFAP_EXPR_SURPRISE].middle_brows_up > 3.0f);
    assert_true(l[PEPFAP_EXPR_ANGER].inner_brows_in > 3.0f && l[PEPFAP_EXPR_ANGER].inner_brows_up < -3.0f);
    assert_true(l[PEPFAP_EXPR_NEUTRAL].corners_up == 0.0f && l[PEPFAP_EXPR_NEUTRAL].mouth_open == 0.0f);
    /* the other three rows, by hand with this face's FAPU (ENS0 = 40.5, MNS0 = 20, IRISD0 = 10,
     * ES0 = 52, MW0 = 42 units; a FAPU is 1/1024 of it) and the FAPs of vec_core.c's goldens:
     * fear: 2.1 = +0.8 widens the eyes (F19 -241, F21 -137: 2.4 + 1.3 = 3.7 units), 3.2 = -0.88
     *   drops the corners (F12 -238: 4.6 units, plus half the jaw's 216: 2.1), 1.3 = +0.8 lifts
     *   the inner brows (F31 140: 5.5 units) */
    assert_true(l[PEPFAP_EXPR_FEAR].eyes_open > 2.0f);
    assert_true(l[PEPFAP_EXPR_FEAR].corners_up < -3.0f);
    assert_true(l[PEPFAP_EXPR_FEAR].inner_brows_up > 3.0f);
    /* disgust: 1.1 = -0.74 lowers the brows (F33 -163: 6.4 units), 2.3 = +0.74 looks down
     *   (F25 29600 = 0.296 rad on an 11-unit eyeball radius: 3.2 units) */
    assert_true(l[PEPFAP_EXPR_DISGUST].middle_brows_up < -3.0f);
    assert_true(l[PEPFAP_EXPR_DISGUST].gaze_down > 2.0f);
    /* anxiety: 3.4 = -0.74 draws the corners in (F53 = F54 = -74: 3.0 units each), 1.2 = +0.92
     *   knits the brows (F37 202, 0.6 of it at the inner end: 6.2 units); joy widens (F6 102) */
    assert_true(l[PEPFAP_EXPR_ANXIETY].mouth_wider < -3.0f);
    assert_true(l[PEPFAP_EXPR_ANXIETY].inner_brows_in > 3.0f);
    assert_true(l[PEPFAP_EXPR_JOY].mouth_wider > 3.0f);
    /* eight recognisably different faces: every pair differs by 2 units or more somewhere */
    {
        enum { NUM_LOOKS = sizeof(looks_t) / sizeof(float) };
        int a, b;
        assert_int_equal(sizeof(looks_t), NUM_LOOKS * sizeof(float)); /* floats only, no padding */
        for (a = 0; a < PEPFAP_NUM_EXPRESSIONS; a++)
            for (b = a + 1; b < PEPFAP_NUM_EXPRESSIONS; b++) {
                float x[NUM_LOOKS], y[NUM_LOOKS];
                float most = 0.0f;
                size_t k;
                memcpy(x, &l[a], sizeof x);
                memcpy(y, &l[b], sizeof y);
                for (k = 0; k < NUM_LOOKS; k++)
                    if (fabsf(x[k] - y[k]) > most)
                        most = fabsf(x[k] - y[k]);
                if (most < 2.0f)
                    fail_msg("presets %s and %s look alike (largest difference %.2f units)",
                             pepfap_expression_name((pepfap_expression_id_t)a),
                             pepfap_expression_name((pepfap_expression_id_t)b), most);
            }
    }
}

/* ---- SVG well-formedness ------------------------------------------------------------------- */

/* A minimal XML checker: balanced tags with matching names, quoted attributes, no raw '<' or
 * '&' in text, exactly one root element. Enough to catch what a text writer gets wrong. */
static int xml_well_formed(const char *s, char *why, size_t why_len)
{
    char stack[64][32];
    int depth = 0, roots = 0;
    const char *p = s;
    if (strncmp(p, "<?xml", 5) == 0) {
        p = strstr(p, "?>");
        if (!p)
            return snprintf(why, why_len, "unterminated XML declaration"), 0;
        p += 2;
    }
    while (*p) {
        if (*p == '&') {
            const char *e = strchr(p, ';');
            if (!e || e - p > 8)
                return snprintf(why, why_len, "bare & at %ld", (long)(p - s)), 0;
            p = e + 1;
        } else if (*p == '<') {
            int closing = p[1] == '/';
            const char *name = p + 1 + closing;
            size_t n = strcspn(name, " \t\n/>");
            const char *q = name + n;
            if (n == 0 || n >= sizeof stack[0])
                return snprintf(why, why_len, "bad tag name at %ld", (long)(p - s)), 0;
            while (*q && *q != '>' && !(q[0] == '/' && q[1] == '>')) {
                if (*q == '"') {
                    const char *e = strchr(q + 1, '"');
                    if (!e)
                        return snprintf(why, why_len, "unterminated attribute"), 0;
                    if (memchr(q + 1, '<', (size_t)(e - q - 1)))
                        return snprintf(why, why_len, "'<' in attribute at %ld", (long)(q - s)), 0;
                    q = e + 1;
                } else if (*q == '=') {
                    if (q[1] != '"')
                        return snprintf(why, why_len, "unquoted attribute at %ld", (long)(q - s)), 0;
                    q++;
                } else {
                    q++;
                }
            }
            if (!*q)
                return snprintf(why, why_len, "unterminated tag"), 0;
            if (closing) {
                if (depth == 0 || strncmp(stack[depth - 1], name, n) != 0 || stack[depth - 1][n])
                    return snprintf(why, why_len, "mismatched </%.*s> at %ld", (int)n, name, (long)(p - s)), 0;
                depth--;
            } else if (q[0] == '/') {
                if (depth == 0)
                    roots++;
            } else {
                if (depth == 64)
                    return snprintf(why, why_len, "too deep"), 0;
                if (depth == 0)
                    roots++;
                memcpy(stack[depth], name, n);
                stack[depth][n] = '\0';
                depth++;
            }
            p = q + (q[0] == '/' ? 2 : 1);
        } else {
            if (depth == 0 && !(*p == ' ' || *p == '\n' || *p == '\t' || *p == '\r'))
                return snprintf(why, why_len, "text outside the root at %ld", (long)(p - s)), 0;
            p++;
        }
    }
    if (depth != 0)
        return snprintf(why, why_len, "%d unclosed elements", depth), 0;
    if (roots != 1)
        return snprintf(why, why_len, "%d root elements", roots), 0;
    return 1;
}

/* xmllint (libxml2-utils, installed by scripts/setup-debian.sh) as a second, real parser. */
static void check_with_xmllint(const char *svg)
{
    char path[] = "/tmp/pepfap-render-XXXXXX";
    char cmd[128];
    int fd;
    FILE *f;
    if (system("command -v xmllint >/dev/null 2>&1") != 0) {
        fprintf(stderr, "test_render: xmllint not installed, only the built-in XML check ran\n");
        return;
    }
    fd = mkstemp(path);
    assert_true(fd >= 0);
    f = fdopen(fd, "w");
    assert_non_null(f);
    assert_true(fputs(svg, f) >= 0);
    assert_int_equal(fclose(f), 0);
    snprintf(cmd, sizeof cmd, "xmllint --noout %s", path);
    assert_int_equal(system(cmd), 0);
    remove(path);
}

static void check_svg(const char *svg)
{
    char why[128] = "";
    if (!xml_well_formed(svg, why, sizeof why))
        fail_msg("SVG not well-formed: %s", why);
    check_with_xmllint(svg);
}

static void test_svg_is_well_formed(void **state)
{
    pepfap_fap_frame_t frame;
    char *svg;
    unsigned n;
    (void)state;
    svg = render(NULL);
    assert_non_null(strstr(svg, "<svg xmlns=\"http://www.w3.org/2000/svg\""));
    check_svg(svg);
    free(svg);

    /* every FAP at once, at the edge of its range, with both signs: nothing breaks the text */
    pepfap_fap_clear(&frame);
    for (n = 3; n <= PEPFAP_NUM_FAPS; n++)
        pepfap_fap_set(&frame, n, (n & 1u) ? 1860 : -1860);
    svg = render(&frame);
    check_svg(svg);
    assert_null(strstr(svg, "nan"));
    assert_null(strstr(svg, "inf"));
    free(svg);

    pepfap_fap_clear(&frame);
    for (n = 3; n <= PEPFAP_NUM_FAPS; n++)
        pepfap_fap_set(&frame, n, (n & 1u) ? -2000000000 : 2000000000);
    svg = render(&frame);
    check_svg(svg);
    free(svg);
}

/* A <g> with a label: the label is escaped and the ids carry the prefix. */
static void test_embedded_group_with_label(void **state)
{
    face_style_t style;
    char buf[FACE_SVG_MAX];
    long n;
    (void)state;
    face_style_default(&style);
    style.standalone = 0;
    style.id = "cell3";
    style.label = "joy <&> \"50%\"";
    style.x = 464;
    style.scale = 0.5f;
    n = face_svg(NULL, &style, buf, sizeof buf);
    assert_true(n > 0 && (size_t)n < sizeof buf);
    assert_int_equal(strlen(buf), (size_t)n);
    assert_int_equal(strncmp(buf, "<g transform=\"translate(464,0) scale(0.5)\" id=\"cell3\"", 52), 0);
    assert_non_null(strstr(buf, "joy &lt;&amp;&gt; &quot;50%&quot;</text>"));
    assert_non_null(strstr(buf, "clip-path=\"url(#cell3-el)\""));
    assert_non_null(strstr(buf, "<clipPath id=\"cell3-el\">"));
    assert_null(strstr(buf, "<?xml"));
    check_svg(buf);
}

/* Too small a buffer: an error, an empty string, and not one byte past the capacity. */
/* Labels come from file names and .fap headers, which need not be UTF-8 (a Latin-1 "caf\xe9"
 * made the SVG unreadable): well-formed UTF-8 passes through, every other byte becomes '?'. */
static void test_label_bytes_that_are_not_utf8(void **state)
{
    face_style_t style;
    char *svg;
    long n;
    (void)state;
    /* by hand from RFC 3629 */
    assert_int_equal(face_utf8_len("a"), 1);
    assert_int_equal(face_utf8_len(""), 0);
    assert_int_equal(face_utf8_len("\xc3\xa9"), 2);         /* U+00E9 */
    assert_int_equal(face_utf8_len("\xe2\x82\xac"), 3);     /* U+20AC */
    assert_int_equal(face_utf8_len("\xf0\x9f\x98\x80"), 4); /* U+1F600 */
    assert_int_equal(face_utf8_len("\xe9t"), 0);             /* Latin-1 e-acute */
    assert_int_equal(face_utf8_len("\xc0\xaf"), 0);         /* overlong '/' */
    assert_int_equal(face_utf8_len("\xe0\x80\xaf"), 0);     /* overlong '/' */
    assert_int_equal(face_utf8_len("\xed\xa0\x80"), 0);     /* surrogate U+D800 */
    assert_int_equal(face_utf8_len("\xef\xbf\xbf"), 0);     /* U+FFFF: not an XML character */
    assert_int_equal(face_utf8_len("\xf4\x90\x80\x80"), 0); /* U+110000 */
    assert_int_equal(face_utf8_len("\xc3"), 0);              /* cut short by the NUL */
    assert_int_equal(face_utf8_len("\xa9"), 0);              /* a lone continuation byte */

    face_style_default(&style);
    style.label = "caf\xe9 \xc3\xa9 \xed\xa0\x80.";
    n = face_svg(NULL, &style, NULL, 0);
    assert_true(n > 0);
    svg = malloc((size_t)n + 1u);
    assert_non_null(svg);
    assert_int_equal(face_svg(NULL, &style, svg, (size_t)n + 1u), n);
    assert_non_null(strstr(svg, ">caf? \xc3\xa9 ???.</text>"));
    check_svg(svg);
    free(svg);
}

static void test_buffer_too_small(void **state)
{
    char buf[600];
    long need;
    (void)state;
    need = face_svg(NULL, NULL, NULL, 0);
    assert_true(need > 1000 && need < FACE_SVG_MAX);
    memset(buf, 'x', sizeof buf);
    assert_int_equal(face_svg(NULL, NULL, buf, 500), PEPFAP_ERR_BUF_SMALL);
    assert_int_equal(buf[0], '\0');
    assert_int_equal(buf[500], 'x'); /* untouched past cap */
    assert_int_equal(buf[599], 'x');
    {
        char *exact = malloc((size_t)need + 1u);
        assert_non_null(exact);
        /* cap == length: no room for the NUL, still an error */
        assert_int_equal(face_svg(NULL, NULL, exact, (size_t)need), PEPFAP_ERR_BUF_SMALL);
        assert_int_equal(face_svg(NULL, NULL, exact, (size_t)need + 1u), need);
        assert_int_equal(exact[need], '\0');
        free(exact);
    }
    {
        face_style_t bad;
        face_style_default(&bad);
        bad.scale = 0.0f;
        assert_int_equal(face_svg(NULL, &bad, NULL, 0), PEPFAP_ERR_ARG);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_every_pep_fap_moves_its_feature_the_right_way),
        cmocka_unit_test(test_extra_faps_move_their_features),
        cmocka_unit_test(test_left_is_the_viewers_right),
        cmocka_unit_test(test_fapu_follow_the_definition),
        cmocka_unit_test(test_displacement_is_value_times_fapu),
        cmocka_unit_test(test_each_fap_moves_by_its_table_unit),
        cmocka_unit_test(test_unmasked_values_are_ignored),
        cmocka_unit_test(test_eyeball_rotation_follows_sine),
        cmocka_unit_test(test_head_rotation_directions),
        cmocka_unit_test(test_lab_expressions_look_like_their_names),
        cmocka_unit_test(test_presets_look_like_their_names),
        cmocka_unit_test(test_svg_is_well_formed),
        cmocka_unit_test(test_embedded_group_with_label),
        cmocka_unit_test(test_label_bytes_that_are_not_utf8),
        cmocka_unit_test(test_buffer_too_small),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
