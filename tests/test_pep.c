/* SPDX-License-Identifier: Zlib */
/* PEP -> FAP converter (src/pep.c): key FAPs, Table 2 membership, symmetry, coupling,
 * superposition, saturation, input validation, and an independent double-precision reference
 * computed straight from the tables/ CSV files. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "pepfap.h"

#define ONE PEPFAP_Q14_ONE
#define HALF 8192
#define SYM PEPFAP_SYMMETRY
#define CPL PEPFAP_COUPLING

static void pep_zero(pepfap_pep_frame_t *p)
{
    memset(p, 0, sizeof *p);
}

/* pep_to_fap with one PEP set (both sides), asserting success */
static void run1(pepfap_pep_id_t id, int v, unsigned options, pepfap_fap_frame_t *f)
{
    pepfap_pep_frame_t p;
    pep_zero(&p);
    p.value[id] = (pepfap_q14_t)v;
    assert_int_equal(pep_to_fap(&p, options, f), PEPFAP_OK);
}

/* ---- 1. key FAP at -1, -0.5, 0, 0.5, 1 --------------------------------------------------------
 * Expected = the signed extremes of tables/pep_keys.csv, by hand: F = P * t_plus (P >= 0),
 * |P| * t_minus (P < 0); halves rounded to nearest, ties away from zero. */
typedef struct {
    pepfap_pep_id_t id;
    unsigned key, right_key; /* right_key 0: single PEP */
    int32_t at[5];           /* P = -1, -0.5, 0, +0.5, +1 */
} key_case_t;

static const key_case_t key_cases[] = {
    {PEPFAP_PEP_1_1, 33, 34, {-220, -110, 0, 135, 270}},       /* t+ 270, t- -220 */
    {PEPFAP_PEP_1_2, 37, 38, {-100, -50, 0, 110, 220}},        /* t+ 220, t- -100 */
    {PEPFAP_PEP_1_3, 31, 32, {-240, -120, 0, 88, 175}},        /* 175/2 = 87.5 -> 88 */
    {PEPFAP_PEP_2_1, 19, 20, {1050, 525, 0, -225, -450}},      /* open = F19 negative */
    {PEPFAP_PEP_2_2, 23, 24, {-60000, -30000, 0, 30000, 60000}},
    {PEPFAP_PEP_2_3, 25, 26, {-40000, -20000, 0, 20000, 40000}},
    {PEPFAP_PEP_3_1, 5, 0, {150, 75, 0, -160, -320}},          /* lips part = F5 negative */
    {PEPFAP_PEP_3_2, 12, 0, {-270, -135, 0, 240, 480}},
    {PEPFAP_PEP_3_3, 16, 0, {-190, -95, 0, 95, 190}},
    {PEPFAP_PEP_3_4, 6, 0, {-100, -50, 0, 115, 230}},
    {PEPFAP_PEP_4_1, 3, 0, {0, 0, 0, 225, 450}},               /* F3 unidirectional */
    {PEPFAP_PEP_4_2, 15, 0, {300, 150, 0, -150, -300}},        /* chin left = F15 negative */
};

static void key_fap_is_piecewise_linear(void **state)
{
    static const int pv[5] = {-ONE, -HALF, 0, HALF, ONE};
    size_t c;
    int k;
    (void)state;
    for (c = 0; c < sizeof key_cases / sizeof key_cases[0]; c++)
        for (k = 0; k < 5; k++) {
            pepfap_fap_frame_t f;
            run1(key_cases[c].id, pv[k], SYM, &f);
            assert_true(pepfap_fap_is_set(&f, key_cases[c].key));
            assert_int_equal(f.value[key_cases[c].key - 1], key_cases[c].at[k]);
            if (key_cases[c].right_key)
                assert_int_equal(f.value[key_cases[c].right_key - 1], key_cases[c].at[k]);
        }
}

/* ---- 2. Table 2: only the listed FAPs move; the mask is the 40-FAP set -------------------------
 * Lists typed from the paper's Table 2 (section 4.2 of the team's English rendering of the paper), both sides. */
static const unsigned table2[12][13] = {
    {33, 31, 35, 34, 32, 36},
    {37, 38},
    {31, 35, 33, 32, 36, 34},
    {19, 21, 20, 22},
    {23, 24},
    {25, 26},
    {5, 10, 11, 52, 57, 58, 4, 8, 9, 51, 55, 56},
    {12, 13, 59, 60},
    {16, 17},
    {6, 7, 53, 54},
    {3},
    {15},
};

static int in_list(const unsigned *list, unsigned n)
{
    int i;
    for (i = 0; i < 13 && list[i]; i++)
        if (list[i] == n)
            return 1;
    return 0;
}

static void only_table2_faps_move(void **state)
{
    static const int pv[4] = {-ONE, -HALF, HALF, ONE};
    int id, k;
    unsigned n, moved_union[69] = {0};
    (void)state;
    for (id = 0; id < PEPFAP_NUM_PEPS; id++)
        for (k = 0; k < 4; k++) {
            pepfap_fap_frame_t f;
            run1((pepfap_pep_id_t)id, pv[k], SYM, &f); /* no coupling: the PEP alone */
            for (n = 3; n <= 68; n++) {
                if (!in_list(table2[id], n))
                    assert_int_equal(f.value[n - 1], 0);
                else if (f.value[n - 1] != 0)
                    moved_union[n] = 1;
            }
        }
    /* every listed FAP moves for some value, except F3 and the brow/eye FAPs cover both */
    for (id = 0; id < PEPFAP_NUM_PEPS; id++)
        for (k = 0; k < 13 && table2[id][k]; k++)
            assert_true(moved_union[table2[id][k]]);
}

static void mask_is_the_forty_faps(void **state)
{
    pepfap_pep_frame_t p;
    pepfap_fap_frame_t f;
    unsigned n, count = 0;
    int id;
    (void)state;
    pep_zero(&p);
    assert_int_equal(pep_to_fap(&p, PEPFAP_DEFAULT_OPTIONS, &f), PEPFAP_OK);
    for (n = 1; n <= 68; n++) {
        int listed = 0;
        for (id = 0; id < PEPFAP_NUM_PEPS; id++)
            listed |= in_list(table2[id], n);
        assert_int_equal(pepfap_fap_is_set(&f, n), listed);
        assert_int_equal(f.value[n - 1], 0); /* neutral PEPs: neutral face */
        count += (unsigned)listed;
    }
    assert_int_equal(count, 40); /* the paper's "40 FAPs" */
    assert_memory_equal(&f.viseme, "\0\0\0\0", sizeof f.viseme);
}

/* ---- 3. the paper's PEP 1.3 example (4.5): F35 = -0.7584 F31; F33 = -0.9008 |F31| ---------------- */
static void pep13_example_signs(void **state)
{
    pepfap_fap_frame_t f;
    (void)state;
    run1(PEPFAP_PEP_1_3, ONE, SYM, &f); /* F31 = +175 */
    assert_int_equal(f.value[30], 175);
    assert_int_equal(f.value[34], -133); /* -0.7584 * 175 = -132.72 (alpha Q14 -12426) */
    assert_int_equal(f.value[32], -158); /* -0.9008 * 175 = -157.64 */
    run1(PEPFAP_PEP_1_3, -ONE, SYM, &f); /* F31 = -240 */
    assert_int_equal(f.value[30], -240);
    assert_int_equal(f.value[34], 182);  /* -0.7584 * -240 = +182.0 */
    assert_int_equal(f.value[32], -216); /* +0.9008 * -240 = -216.2: F33 never positive */
    /* right brow mirrors it */
    assert_int_equal(f.value[31], -240);
    assert_int_equal(f.value[35], 182);
    assert_int_equal(f.value[33], -216);
}

/* ---- 4. symmetry ----------------------------------------------------------------------------- */
static void symmetry_on_copies_left_to_right(void **state)
{
    pepfap_pep_frame_t p, c;
    pepfap_fap_frame_t f;
    (void)state;
    pep_zero(&p);
    p.value[PEPFAP_PEP_1_1] = HALF;
    p.right[PEPFAP_PEP_1_1] = -ONE; /* ignored with symmetry */
    assert_int_equal(pepfap_pep_couple(&p, SYM, &c), PEPFAP_OK);
    assert_int_equal(c.right[PEPFAP_PEP_1_1], HALF);
    assert_int_equal(pep_to_fap(&p, SYM, &f), PEPFAP_OK);
    assert_int_equal(f.value[32], 135); /* F33 */
    assert_int_equal(f.value[33], 135); /* F34 */
    assert_int_equal(f.value[30], f.value[31]);
    assert_int_equal(f.value[34], f.value[35]);
}

static void symmetry_off_sides_are_free(void **state)
{
    pepfap_pep_frame_t p;
    pepfap_fap_frame_t f;
    (void)state;
    /* one raised brow: left 1.1 = 0.5, right 0 */
    pep_zero(&p);
    p.value[PEPFAP_PEP_1_1] = HALF;
    assert_int_equal(pep_to_fap(&p, 0, &f), PEPFAP_OK);
    assert_int_equal(f.value[32], 135); /* F33 left middle */
    assert_int_equal(f.value[30], 81);  /* F31 = 0.6 * 135 = 81.0 */
    assert_int_equal(f.value[34], 54);  /* F35 = 0.4 * 135 = 54.0 */
    assert_int_equal(f.value[33], 0);   /* right untouched */
    assert_int_equal(f.value[31], 0);
    assert_int_equal(f.value[35], 0);
    /* a wink of the right eye: right 2.1 = -1 */
    pep_zero(&p);
    p.right[PEPFAP_PEP_2_1] = -ONE;
    assert_int_equal(pep_to_fap(&p, PEPFAP_COUPLING, &f), PEPFAP_OK);
    assert_int_equal(f.value[19], 1050); /* F20 closed */
    assert_int_equal(f.value[21], 525);  /* F22 = 0.5 * 1050 */
    assert_int_equal(f.value[18], 0);    /* left eye open as it was */
    assert_int_equal(f.value[20], 0);
    /* look left with each eye separately, opposite values: each side drives its own FAP */
    pep_zero(&p);
    p.value[PEPFAP_PEP_2_2] = ONE;
    p.right[PEPFAP_PEP_2_2] = -HALF;
    assert_int_equal(pep_to_fap(&p, 0, &f), PEPFAP_OK);
    assert_int_equal(f.value[22], 60000);
    assert_int_equal(f.value[23], -30000);
}

/* ---- 5. coupling: direction (paper 8.6 reading) and size (tables/coupling.csv) --------------- */
typedef struct {
    pepfap_pep_id_t pri, sec;
    int32_t change; /* secondary change for primary = +1 (Q14): sign * coef */
} pair_t;

static const pair_t pairs[] = {
    {PEPFAP_PEP_1_1, PEPFAP_PEP_2_1, 4915},  /* + 0.3: brows up, eyes open */
    {PEPFAP_PEP_1_3, PEPFAP_PEP_2_1, -5407}, /* - 0.33: drooping brows narrow the eyes */
    {PEPFAP_PEP_2_3, PEPFAP_PEP_2_1, -1638}, /* - 0.1: looking down lowers the lids */
    {PEPFAP_PEP_3_3, PEPFAP_PEP_3_4, -4915}, /* - 0.3: a pout narrows the mouth */
    {PEPFAP_PEP_3_1, PEPFAP_PEP_4_1, 8192},  /* + 0.5: lips open, jaw down */
};

static void coupling_pairs_direction_and_size(void **state)
{
    size_t i;
    (void)state;
    for (i = 0; i < sizeof pairs / sizeof pairs[0]; i++) {
        pepfap_pep_frame_t p, c;
        int id;
        pep_zero(&p);
        p.value[pairs[i].pri] = ONE;
        assert_int_equal(pepfap_pep_couple(&p, PEPFAP_DEFAULT_OPTIONS, &c), PEPFAP_OK);
        assert_int_equal(c.value[pairs[i].sec], pairs[i].change);
        assert_int_equal(c.value[pairs[i].pri], ONE); /* the primary itself is not changed */
        for (id = 0; id < PEPFAP_NUM_PEPS; id++)
            if (id != (int)pairs[i].sec && id != (int)pairs[i].pri)
                assert_int_equal(c.value[id], 0);
        /* the opposite primary gives the opposite change */
        p.value[pairs[i].pri] = -ONE;
        assert_int_equal(pepfap_pep_couple(&p, PEPFAP_DEFAULT_OPTIONS, &c), PEPFAP_OK);
        assert_int_equal(c.value[pairs[i].sec], -pairs[i].change);
        /* switched off: nothing moves */
        assert_int_equal(pepfap_pep_couple(&p, PEPFAP_SYMMETRY, &c), PEPFAP_OK);
        assert_int_equal(c.value[pairs[i].sec], 0);
    }
}

static void coupling_moves_the_secondary_faps(void **state)
{
    pepfap_fap_frame_t f;
    (void)state;
    /* looking down (2.3 = +1) closes the lids: 2.1 = -0.1 -> F19 = 0.1 * 1050 = 105
     * (Q14: -1638 * 1050 / 16384 = -104.97 -> |.| 105) */
    run1(PEPFAP_PEP_2_3, ONE, PEPFAP_DEFAULT_OPTIONS, &f);
    assert_int_equal(f.value[18], 105);
    assert_int_equal(f.value[19], 105);
    /* lips open (3.1 = +1) drop the jaw: 4.1 = 0.5 -> F3 = 225 */
    run1(PEPFAP_PEP_3_1, ONE, PEPFAP_DEFAULT_OPTIONS, &f);
    assert_int_equal(f.value[2], 225);
    run1(PEPFAP_PEP_3_1, ONE, SYM, &f);
    assert_int_equal(f.value[2], 0);
    /* lips closing (3.1 = -1) push 4.1 to -0.5: F3 stays 0 (unidirectional) */
    run1(PEPFAP_PEP_3_1, -ONE, PEPFAP_DEFAULT_OPTIONS, &f);
    assert_int_equal(f.value[2], 0);
}

static void coupling_adds_to_user_value_and_clamps(void **state)
{
    pepfap_pep_frame_t p, c;
    (void)state;
    pep_zero(&p);
    p.value[PEPFAP_PEP_2_1] = PEPFAP_Q14(0.9);  /* 14746 */
    p.value[PEPFAP_PEP_1_1] = ONE;              /* + 4915 */
    assert_int_equal(pepfap_pep_couple(&p, PEPFAP_DEFAULT_OPTIONS, &c), PEPFAP_OK);
    assert_int_equal(c.value[PEPFAP_PEP_2_1], ONE); /* 19661 clamped to 1 */
    p.value[PEPFAP_PEP_2_1] = PEPFAP_Q14(0.2);      /* 3277 + 4915 = 8192 */
    assert_int_equal(pepfap_pep_couple(&p, PEPFAP_DEFAULT_OPTIONS, &c), PEPFAP_OK);
    assert_int_equal(c.value[PEPFAP_PEP_2_1], 8192);
    /* three primaries on one secondary add up: 1.1 = -1, 1.3 = +1, 2.3 = +1:
     * -4915 - 5407 - 1638 = -11960 */
    pep_zero(&p);
    p.value[PEPFAP_PEP_1_1] = -ONE;
    p.value[PEPFAP_PEP_1_3] = ONE;
    p.value[PEPFAP_PEP_2_3] = ONE;
    assert_int_equal(pepfap_pep_couple(&p, PEPFAP_DEFAULT_OPTIONS, &c), PEPFAP_OK);
    assert_int_equal(c.value[PEPFAP_PEP_2_1], -11960);
    p.value[PEPFAP_PEP_2_1] = -PEPFAP_Q14(0.5);
    assert_int_equal(pepfap_pep_couple(&p, PEPFAP_DEFAULT_OPTIONS, &c), PEPFAP_OK);
    assert_int_equal(c.value[PEPFAP_PEP_2_1], -ONE); /* -20152 clamped */
    /* the sum is clamped once, not after each pair: 0.9 + 0.3 - 0.33 =
     * 14746 + 4915 - 5407 = 14254 (clamping after 1.1 -> 2.1 would give 16384 - 5407 = 10977,
     * and a different value again for another row order in coupling.csv) */
    pep_zero(&p);
    p.value[PEPFAP_PEP_2_1] = PEPFAP_Q14(0.9);
    p.value[PEPFAP_PEP_1_1] = ONE;
    p.value[PEPFAP_PEP_1_3] = ONE;
    assert_int_equal(pepfap_pep_couple(&p, PEPFAP_DEFAULT_OPTIONS, &c), PEPFAP_OK);
    assert_int_equal(c.value[PEPFAP_PEP_2_1], 14254);
    assert_int_equal(c.right[PEPFAP_PEP_2_1], 14254);
}

static void coupling_is_per_side(void **state)
{
    pepfap_pep_frame_t p, c;
    (void)state;
    pep_zero(&p);
    p.right[PEPFAP_PEP_1_1] = ONE; /* right brow up only */
    assert_int_equal(pepfap_pep_couple(&p, PEPFAP_COUPLING, &c), PEPFAP_OK);
    assert_int_equal(c.right[PEPFAP_PEP_2_1], 4915);
    assert_int_equal(c.value[PEPFAP_PEP_2_1], 0);
}

static void couple_may_alias(void **state)
{
    pepfap_pep_frame_t p;
    (void)state;
    pep_zero(&p);
    p.value[PEPFAP_PEP_3_3] = ONE;
    p.value[PEPFAP_PEP_3_4] = HALF;
    assert_int_equal(pepfap_pep_couple(&p, PEPFAP_DEFAULT_OPTIONS, &p), PEPFAP_OK);
    assert_int_equal(p.value[PEPFAP_PEP_3_4], 8192 - 4915);
    assert_int_equal(p.value[PEPFAP_PEP_3_3], ONE);
}

/* ---- 6. superposition: PEPs that share FAPs add -------------------------------------------- */
static void contributions_add(void **state)
{
    pepfap_pep_frame_t p;
    pepfap_fap_frame_t a, b, ab;
    unsigned n;
    (void)state;
    run1(PEPFAP_PEP_1_1, HALF, SYM, &a);
    run1(PEPFAP_PEP_1_3, -ONE, SYM, &b);
    pep_zero(&p);
    p.value[PEPFAP_PEP_1_1] = HALF;
    p.value[PEPFAP_PEP_1_3] = -ONE;
    assert_int_equal(pep_to_fap(&p, SYM, &ab), PEPFAP_OK);
    for (n = 3; n <= 68; n++)
        assert_int_equal(ab.value[n - 1], a.value[n - 1] + b.value[n - 1]);
    /* by hand: F31 = 0.6 * 135 + (-240) = 81 - 240 = -159 */
    assert_int_equal(ab.value[30], -159);
    /* F33 = 135 + 0.9008 * -240 = 135 - 216 = -81 */
    assert_int_equal(ab.value[32], -81);
}

/* ---- 7. saturation --------------------------------------------------------------------------- */
static void saturate_clamps_to_limits(void **state)
{
    pepfap_fap_frame_t f;
    (void)state;
    pepfap_fap_clear(&f);
    pepfap_fap_set(&f, 3, -10);       /* unidirectional open_jaw: never negative */
    pepfap_fap_set(&f, 5, 5000);      /* raise_b_midlip: 1860 * 2 = 3720 */
    pepfap_fap_set(&f, 23, -200000);  /* yaw: 1200 * 128 = 153600 */
    pepfap_fap_set(&f, 41, -1);       /* lift_l_cheek U */
    pepfap_fap_set(&f, 31, 1800);     /* exactly the limit: unchanged */
    f.value[36] = 99999;              /* F37 not masked: left alone */
    assert_int_equal(pepfap_fap_saturate(&f), 4);
    assert_int_equal(f.value[2], 0);
    assert_int_equal(f.value[4], 3720);
    assert_int_equal(f.value[22], -153600);
    assert_int_equal(f.value[40], 0);
    assert_int_equal(f.value[30], 1800);
    assert_int_equal(f.value[36], 99999);
    assert_int_equal(pepfap_fap_saturate(NULL), 0);
}

static void extremes_stay_inside_limits(void **state)
{
    /* every combination of -1/0/+1 over the PEPs that share FAPs (1.1, 1.3, plus the coupling
     * primaries) and every other PEP at a fixed extreme: all FAPs within limits, F3 >= 0 */
    static const int pv[3] = {-ONE, 0, ONE};
    int a, b, c, d, e, o;
    (void)state;
    for (o = 0; o < 4; o++)
        for (a = 0; a < 3; a++)
            for (b = 0; b < 3; b++)
                for (c = 0; c < 3; c++)
                    for (d = 0; d < 3; d++)
                        for (e = 0; e < 3; e++) {
                            pepfap_pep_frame_t p;
                            pepfap_fap_frame_t f;
                            unsigned n;
                            int id;
                            for (id = 0; id < PEPFAP_NUM_PEPS; id++)
                                p.value[id] = (pepfap_q14_t)pv[(id + a + e) % 3];
                            p.value[PEPFAP_PEP_1_1] = (pepfap_q14_t)pv[a];
                            p.value[PEPFAP_PEP_1_3] = (pepfap_q14_t)pv[b];
                            p.value[PEPFAP_PEP_2_3] = (pepfap_q14_t)pv[c];
                            p.value[PEPFAP_PEP_3_1] = (pepfap_q14_t)pv[d];
                            p.value[PEPFAP_PEP_3_3] = (pepfap_q14_t)pv[e];
                            for (id = 0; id < PEPFAP_NUM_SIDED_PEPS; id++)
                                p.right[id] = (pepfap_q14_t)pv[(a + b + id) % 3];
                            assert_int_equal(pep_to_fap(&p, (unsigned)o, &f), PEPFAP_OK);
                            for (n = 3; n <= 68; n++) {
                                int32_t lo, hi;
                                assert_int_equal(pepfap_fap_limits(n, &lo, &hi), PEPFAP_OK);
                                assert_true(f.value[n - 1] >= lo && f.value[n - 1] <= hi);
                            }
                        }
}

/* ---- 8. inputs outside the domain ------------------------------------------------------------ */
static void out_of_range_pep_is_clamped(void **state)
{
    pepfap_pep_frame_t p;
    pepfap_fap_frame_t f, g;
    (void)state;
    pep_zero(&p);
    p.value[PEPFAP_PEP_3_2] = 20000; /* > 1 */
    assert_int_equal(pep_to_fap(&p, SYM, &f), PEPFAP_CLAMPED);
    run1(PEPFAP_PEP_3_2, ONE, SYM, &g);
    assert_memory_equal(&f, &g, sizeof f);
    p.value[PEPFAP_PEP_3_2] = INT16_MIN;
    assert_int_equal(pep_to_fap(&p, SYM, &f), PEPFAP_CLAMPED);
    assert_int_equal(f.value[11], -270);
    /* the right side counts only without symmetry */
    pep_zero(&p);
    p.right[0] = 30000;
    assert_int_equal(pep_to_fap(&p, SYM, &f), PEPFAP_OK);
    assert_int_equal(pep_to_fap(&p, 0, &f), PEPFAP_CLAMPED);
    assert_int_equal(f.value[33], 270);
}

static void bad_arguments_leave_output_alone(void **state)
{
    pepfap_pep_frame_t p, c;
    pepfap_fap_frame_t f, before;
    (void)state;
    pep_zero(&p);
    memset(&f, 0x5a, sizeof f);
    before = f;
    assert_int_equal(pep_to_fap(&p, 0x4, &f), PEPFAP_ERR_ARG);
    assert_int_equal(pep_to_fap(&p, ~0u, &f), PEPFAP_ERR_ARG);
    assert_int_equal(pep_to_fap(NULL, 0, &f), PEPFAP_ERR_NULL);
    assert_memory_equal(&f, &before, sizeof f);
    assert_int_equal(pep_to_fap(&p, 0, NULL), PEPFAP_ERR_NULL);
    memset(&c, 0x5a, sizeof c);
    assert_int_equal(pepfap_pep_couple(&p, 8, &c), PEPFAP_ERR_ARG);
    assert_int_equal(c.value[0], 0x5a5a);
    assert_int_equal(pepfap_pep_couple(NULL, 0, &c), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_pep_couple(&p, 0, NULL), PEPFAP_ERR_NULL);
}

static void q14_mul_rounds_and_never_overflows(void **state)
{
    (void)state;
    assert_int_equal(pepfap_q14_mul(8192, 175), 88);    /* 87.5 -> 88 */
    assert_int_equal(pepfap_q14_mul(-8192, 175), -88);  /* ties away from zero */
    assert_int_equal(pepfap_q14_mul(8192, -175), -88);
    assert_int_equal(pepfap_q14_mul(8191, 1), 0);       /* 0.49994 -> 0 */
    assert_int_equal(pepfap_q14_mul(16384, -131071), -131071);
    assert_int_equal(pepfap_q14_mul(INT32_MAX, INT32_MAX), 131071); /* clamped operands */
    assert_int_equal(pepfap_q14_mul(INT32_MIN, INT32_MAX), -131071);
    assert_int_equal(pepfap_q14_mul(0, INT32_MIN), 0);
}

static void labels(void **state)
{
    (void)state;
    assert_string_equal(pepfap_pep_label(PEPFAP_PEP_1_1), "1.1");
    assert_string_equal(pepfap_pep_label(PEPFAP_PEP_4_2), "4.2");
    assert_null(pepfap_pep_label(PEPFAP_NUM_PEPS));
    assert_non_null(strstr(pepfap_pep_meaning(PEPFAP_PEP_2_1), "eyelids open"));
    assert_null(pepfap_pep_meaning((pepfap_pep_id_t)-1));
}

/* ---- 9. independent reference from the CSV files (double precision) ---------------------------
 * Reads tables/pep_keys.csv, pep_alphas.csv and coupling.csv itself and evaluates eq. 1-4 in
 * floating point; the library must agree within 1 FAP unit (its Q14 roundings) on every
 * expression, with and without coupling and symmetry. */
typedef struct {
    int pep, side, fap; /* side 0 left/single, 1 right */
    double a, b;        /* key: t_plus, t_minus; alpha: key_pos, key_neg */
} ref_row_t;

static ref_row_t ref_keys[32], ref_alphas[64];
static int nref_keys, nref_alphas;
static int ref_cpl_pri[8], ref_cpl_sec[8], nref_cpl;
static double ref_cpl_coef[8];

static int label_to_id(const char *s)
{
    static const char *const l[12] = {"1.1", "1.2", "1.3", "2.1", "2.2", "2.3",
                                      "3.1", "3.2", "3.3", "3.4", "4.1", "4.2"};
    int i;
    for (i = 0; i < 12; i++)
        if (strncmp(s, l[i], 3) == 0)
            return i;
    return -1;
}

static int read_csv(const char *name, char fields[][8][64], int max)
{
    char path[256], line[1024];
    FILE *f;
    int n = 0, header = 0;
    snprintf(path, sizeof path, "tables/%s", name);
    f = fopen(path, "r");
    assert_non_null(f);
    while (fgets(line, sizeof line, f) && n < max) {
        char *p = line, *q;
        int k = 0;
        if (line[0] == '#' || line[0] == '\n')
            continue;
        if (!header++)
            continue;
        while (k < 8 && (q = strchr(p, ',')) != NULL) {
            *q = '\0';
            snprintf(fields[n][k++], 64, "%.63s", p);
            p = q + 1;
        }
        n++;
    }
    fclose(f);
    return n;
}

static void load_reference(void)
{
    static char fl[64][8][64];
    int n, i;
    n = read_csv("pep_keys.csv", fl, 64);
    for (i = 0; i < n; i++) {
        ref_keys[i].pep = label_to_id(fl[i][0]);
        ref_keys[i].side = fl[i][1][0] == 'R';
        ref_keys[i].fap = atoi(fl[i][2]);
        ref_keys[i].a = atof(fl[i][3]);
        ref_keys[i].b = atof(fl[i][4]);
    }
    nref_keys = n;
    n = read_csv("pep_alphas.csv", fl, 64);
    for (i = 0; i < n; i++) {
        ref_alphas[i].pep = label_to_id(fl[i][0]);
        ref_alphas[i].side = fl[i][1][0] == 'R';
        ref_alphas[i].fap = atoi(fl[i][2]);
        ref_alphas[i].a = atof(fl[i][3]);
        ref_alphas[i].b = atof(fl[i][4]);
    }
    nref_alphas = n;
    n = read_csv("coupling.csv", fl, 8);
    for (i = 0; i < n; i++) {
        ref_cpl_pri[i] = label_to_id(fl[i][0]);
        ref_cpl_sec[i] = label_to_id(fl[i][1]);
        ref_cpl_coef[i] = atof(fl[i][2]) * (fl[i][3][0] == '-' ? -1.0 : 1.0);
    }
    nref_cpl = n;
    assert_int_equal(nref_keys, 18);
    assert_int_equal(nref_cpl, 5);
}

static double clamp1(double v)
{
    return v > 1 ? 1 : (v < -1 ? -1 : v);
}

/* pep[side][id] in [-1, 1] -> fap[1..68] */
static void reference(double pep[2][12], int coupling, double fap[69])
{
    double c[2][12];
    int s, i, k;
    memcpy(c, pep, sizeof c);
    if (coupling)
        for (k = 0; k < nref_cpl; k++)
            for (s = 0; s < 2; s++)
                if (s == 0 || ref_cpl_pri[k] < 6)
                    c[s][ref_cpl_sec[k]] += ref_cpl_coef[k] * pep[s][ref_cpl_pri[k]];
    for (s = 0; s < 2; s++)
        for (i = 0; i < 12; i++)
            c[s][i] = clamp1(c[s][i]);
    memset(fap, 0, 69 * sizeof fap[0]);
    for (k = 0; k < nref_keys; k++) {
        double p = c[ref_keys[k].side][ref_keys[k].pep];
        double key = p >= 0 ? p * ref_keys[k].a : -p * ref_keys[k].b;
        fap[ref_keys[k].fap] += key;
        for (i = 0; i < nref_alphas; i++)
            if (ref_alphas[i].pep == ref_keys[k].pep && ref_alphas[i].side == ref_keys[k].side)
                fap[ref_alphas[i].fap] += (key >= 0 ? ref_alphas[i].a : ref_alphas[i].b) * key;
    }
    for (i = 3; i <= 68; i++) {
        int32_t lo, hi;
        assert_int_equal(pepfap_fap_limits((unsigned)i, &lo, &hi), PEPFAP_OK);
        fap[i] = fap[i] < lo ? lo : (fap[i] > hi ? hi : fap[i]);
    }
}

static void library_agrees_with_csv_reference(void **state)
{
    int e, o, i, w;
    (void)state;
    load_reference();
    for (e = 0; e < PEPFAP_NUM_EXPRESSIONS; e++)
        for (w = 0; w < 3; w++)
            for (o = 0; o < 4; o++) {
                pepfap_pep_frame_t p;
                pepfap_fap_frame_t f;
                double pep[2][12], fap[69];
                assert_int_equal(pepfap_expression_pep((pepfap_expression_id_t)e, ONE, &p), PEPFAP_OK);
                if (w == 1 && e > 0) /* asymmetric variant: right side scaled, 4.x negated */
                    for (i = 0; i < 6; i++)
                        p.right[i] = (pepfap_q14_t)(-p.value[i] / 2);
                if (w == 2) /* scaled */
                    for (i = 0; i < 12; i++)
                        p.value[i] = (pepfap_q14_t)(p.value[i] * 3 / 5);
                for (i = 0; i < 12; i++) {
                    pep[0][i] = p.value[i] / 16384.0;
                    pep[1][i] = i < 6 ? ((o & SYM) ? p.value[i] : p.right[i]) / 16384.0 : 0;
                }
                reference(pep, (o & CPL) != 0, fap);
                assert_true(pep_to_fap(&p, (unsigned)o, &f) >= 0);
                for (i = 3; i <= 68; i++) {
                    double diff = fabs(f.value[i - 1] - fap[i]);
                    if (diff > 1.0)
                        fail_msg("expr %d opt %d var %d F%d: lib %d ref %.2f", e, o, w, i,
                                 (int)f.value[i - 1], fap[i]);
                }
            }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(key_fap_is_piecewise_linear),
        cmocka_unit_test(only_table2_faps_move),
        cmocka_unit_test(mask_is_the_forty_faps),
        cmocka_unit_test(pep13_example_signs),
        cmocka_unit_test(symmetry_on_copies_left_to_right),
        cmocka_unit_test(symmetry_off_sides_are_free),
        cmocka_unit_test(coupling_pairs_direction_and_size),
        cmocka_unit_test(coupling_moves_the_secondary_faps),
        cmocka_unit_test(coupling_adds_to_user_value_and_clamps),
        cmocka_unit_test(coupling_is_per_side),
        cmocka_unit_test(couple_may_alias),
        cmocka_unit_test(contributions_add),
        cmocka_unit_test(saturate_clamps_to_limits),
        cmocka_unit_test(extremes_stay_inside_limits),
        cmocka_unit_test(out_of_range_pep_is_clamped),
        cmocka_unit_test(bad_arguments_leave_output_alone),
        cmocka_unit_test(q14_mul_rounds_and_never_overflows),
        cmocka_unit_test(labels),
        cmocka_unit_test(library_agrees_with_csv_reference),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
