/* SPDX-License-Identifier: Zlib */
/* Expressions (src/expression.c): Table 4 exactly as printed, intensity, blend, names, the count of
 * rows (paper rows + user presets of tables/expressions.csv). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <cmocka.h>

#include "pepfap.h"

#define ONE PEPFAP_Q14_ONE

/* Typed from the paper's Table 4 (section 6 of the team's English rendering of the paper), columns in Table 1
 * order 1.1 .. 4.2; neutral = all zero (row a missing; PEP definition). */
static const double table4[PEPFAP_NUM_EXPRESSIONS][12] = {
    {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0},
    {0.78, 0, 0, 0, 0, 0, -0.02, 0.74, -0.34, 0.34, 0, 0},      /* b joy */
    {-0.74, 0.9, 0, 0, 0, 0.74, 0.08, -0.34, 0, 0, -0.04, 0},   /* c disgust */
    {0, 1.0, -0.76, 0, 0, 0, 0.36, -0.34, 0, 0, -0.44, 0},      /* d anger */
    {0, 0.28, 0.88, 0, 0, 0, 0.14, -0.82, 0, 0, -0.06, 0},      /* e sadness */
    {0, 1.0, 0.8, 0.8, 0, 0, 0.28, -0.88, 0, 0, 0.34, 0},       /* f fear */
    {0.74, 0, 0, 0, 0, 0, 0.88, 0.62, 0, 0.18, -0.04, 0},       /* g surprise */
    {0, 0.92, 0.28, -0.1, 0, 0.28, -0.74, -0.14, 0, -0.74, 0, 0} /* h anxiety */
};
static const char *const names[PEPFAP_NUM_EXPRESSIONS] = {
    "neutral", "joy", "disgust", "anger", "sadness", "fear", "surprise", "anxiety"};

static void rows_are_table4_exactly(void **state)
{
    int e, k;
    (void)state;
    for (e = 0; e < PEPFAP_NUM_EXPRESSIONS; e++) {
        pepfap_pep_frame_t p;
        assert_int_equal(pepfap_expression_pep((pepfap_expression_id_t)e, ONE, &p), PEPFAP_OK);
        for (k = 0; k < 12; k++)
            assert_int_equal(p.value[k], PEPFAP_Q14(table4[e][k]));
        for (k = 0; k < PEPFAP_NUM_SIDED_PEPS; k++)
            assert_int_equal(p.right[k], p.value[k]); /* both sides equal */
    }
}

static void intensity_scales_with_rounding(void **state)
{
    pepfap_pep_frame_t p;
    (void)state;
    assert_int_equal(pepfap_expression_pep(PEPFAP_EXPR_JOY, 8192, &p), PEPFAP_OK);
    /* 0.78 -> 12780 (12779.52 rounded); half: 6390 */
    assert_int_equal(p.value[PEPFAP_PEP_1_1], 6390);
    /* -0.02 -> -328 (-327.68); half: -164 */
    assert_int_equal(p.value[PEPFAP_PEP_3_1], -164);
    /* 0.34 -> 5571 (5570.56); half 2785.5 -> 2786 (ties away from zero) */
    assert_int_equal(p.value[PEPFAP_PEP_3_4], 2786);
    assert_int_equal(p.value[PEPFAP_PEP_3_3], -2786);
    assert_int_equal(pepfap_expression_pep(PEPFAP_EXPR_ANGER, 0, &p), PEPFAP_OK);
    assert_memory_equal(p.value, "\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0\0", 24);
}

static void intensity_outside_unit_is_clamped(void **state)
{
    pepfap_pep_frame_t p, q;
    (void)state;
    assert_int_equal(pepfap_expression_pep(PEPFAP_EXPR_FEAR, 20000, &p), PEPFAP_CLAMPED);
    assert_int_equal(pepfap_expression_pep(PEPFAP_EXPR_FEAR, ONE, &q), PEPFAP_OK);
    assert_memory_equal(&p, &q, sizeof p);
    assert_int_equal(pepfap_expression_pep(PEPFAP_EXPR_FEAR, -1, &p), PEPFAP_CLAMPED);
    assert_int_equal(p.value[PEPFAP_PEP_1_2], 0);
}

static void blend_of_two_rows(void **state)
{
    pepfap_pep_frame_t p, a;
    (void)state;
    /* joy/surprise half and half: 1.1 = (12780 + 12124) / 2 = 12452;
     * 3.1 = (-328 + 14418) / 2 = 7045; 3.3 = (-5571 + 0) / 2 = -2785.5 -> -2786 */
    assert_int_equal(pepfap_expression_blend(PEPFAP_EXPR_JOY, PEPFAP_EXPR_SURPRISE, 8192, ONE, &p),
                     PEPFAP_OK);
    assert_int_equal(p.value[PEPFAP_PEP_1_1], 12452);
    assert_int_equal(p.value[PEPFAP_PEP_3_1], 7045);
    assert_int_equal(p.value[PEPFAP_PEP_3_3], -2786);
    assert_int_equal(p.right[PEPFAP_PEP_1_1], 12452);
    /* weight 0 = a, weight 1 = b */
    assert_int_equal(pepfap_expression_blend(PEPFAP_EXPR_JOY, PEPFAP_EXPR_SADNESS, 0, ONE, &p), PEPFAP_OK);
    assert_int_equal(pepfap_expression_pep(PEPFAP_EXPR_JOY, ONE, &a), PEPFAP_OK);
    assert_memory_equal(&p, &a, sizeof p);
    assert_int_equal(pepfap_expression_blend(PEPFAP_EXPR_JOY, PEPFAP_EXPR_SADNESS, ONE, ONE, &p), PEPFAP_OK);
    assert_int_equal(pepfap_expression_pep(PEPFAP_EXPR_SADNESS, ONE, &a), PEPFAP_OK);
    assert_memory_equal(&p, &a, sizeof p);
    /* blend then intensity: anger/fear 1.3 at w 0.25, intensity 0.5:
     * mix = (-12452 * 12288 + 13107 * 4096) / 16384 = -6062.25 -> -6062; * 0.5 = -3031 */
    assert_int_equal(pepfap_expression_blend(PEPFAP_EXPR_ANGER, PEPFAP_EXPR_FEAR, 4096, 8192, &p), PEPFAP_OK);
    assert_int_equal(p.value[PEPFAP_PEP_1_3], -3031);
    assert_int_equal(pepfap_expression_blend(PEPFAP_EXPR_ANGER, PEPFAP_EXPR_FEAR, 17000, ONE, &p),
                     PEPFAP_CLAMPED);
    assert_int_equal(p.value[PEPFAP_PEP_1_3], PEPFAP_Q14(0.8));
}

static void bad_ids_and_nulls(void **state)
{
    pepfap_pep_frame_t p;
    pepfap_expression_id_t id = PEPFAP_EXPR_JOY;
    unsigned n = pepfap_expression_count(); /* the first id past the table */
    (void)state;
    memset(&p, 0x11, sizeof p);
    assert_int_equal(pepfap_expression_pep((pepfap_expression_id_t)n, ONE, &p), PEPFAP_ERR_ARG);
    assert_int_equal(pepfap_expression_pep((pepfap_expression_id_t)-1, ONE, &p), PEPFAP_ERR_ARG);
    assert_int_equal(pepfap_expression_blend(PEPFAP_EXPR_JOY, (pepfap_expression_id_t)(n + 1u), 0, ONE, &p),
                     PEPFAP_ERR_ARG);
    assert_int_equal(pepfap_expression_blend((pepfap_expression_id_t)n, PEPFAP_EXPR_JOY, 0, ONE, &p), PEPFAP_ERR_ARG);
    assert_int_equal(p.value[0], 0x1111); /* untouched */
    assert_int_equal(pepfap_expression_pep(PEPFAP_EXPR_JOY, ONE, NULL), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_expression_find(NULL, &id), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_expression_find("joy", NULL), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_expression_find("happiness", &id), PEPFAP_ERR_NOT_FOUND);
    assert_int_equal(id, PEPFAP_EXPR_JOY);
    assert_null(pepfap_expression_name((pepfap_expression_id_t)n));
}

/* The data rows of tables/expressions.csv (tests run from the repo root), counted here without
 * the generator: '#' and blank lines are comments, the first other line is the header. */
static unsigned csv_expression_rows(void)
{
    char line[1024];
    unsigned rows = 0;
    int header = 1;
    FILE *f = fopen("tables/expressions.csv", "r");
    assert_non_null(f);
    while (fgets(line, sizeof line, f)) {
        const char *p = line;
        while (*p == ' ' || *p == '\t')
            p++;
        if (*p == '#' || *p == '\n' || *p == '\r' || *p == '\0')
            continue;
        if (header)
            header = 0;
        else
            rows++;
    }
    fclose(f);
    return rows;
}

/* One id per CSV row: the shipped tables hold the paper's 8 (neutral + Table 4 rows b..h), and a
 * preset added as a new row is the next id, found by name, with the same functions. */
static void count_matches_the_tables(void **state)
{
    unsigned n = pepfap_expression_count(), rows = csv_expression_rows(), e;
    (void)state;
    assert_int_equal(n, rows);
    assert_true(n >= 8u && n <= 127u);
    assert_int_equal(PEPFAP_NUM_EXPRESSIONS, 8); /* the paper's rows keep their ids */
    for (e = PEPFAP_NUM_EXPRESSIONS; e < n; e++) { /* user presets, if any were added */
        pepfap_pep_frame_t p;
        pepfap_expression_id_t id;
        const char *name = pepfap_expression_name((pepfap_expression_id_t)e);
        assert_non_null(name);
        assert_int_equal(pepfap_expression_find(name, &id), PEPFAP_OK);
        assert_int_equal(id, e);
        assert_true(pepfap_expression_pep(id, ONE, &p) >= 0);
        assert_int_equal(pepfap_expression_blend(id, PEPFAP_EXPR_JOY, ONE, ONE, &p), PEPFAP_OK);
    }
}

/* The shipped tables: exactly the paper's 8 rows, no presets (a user's added row changes this on
 * purpose; see tables/README.md). Hand count: neutral + Table 4 rows b..h = 1 + 7. */
static void shipped_tables_hold_the_papers_8(void **state)
{
    (void)state;
    if (csv_expression_rows() != 8u)
        skip(); /* a tree with user presets: count_matches_the_tables covers it */
    assert_int_equal(pepfap_expression_count(), 8);
}

static void names_and_lookup(void **state)
{
    int e;
    (void)state;
    for (e = 0; e < PEPFAP_NUM_EXPRESSIONS; e++) {
        pepfap_expression_id_t id;
        assert_string_equal(pepfap_expression_name((pepfap_expression_id_t)e), names[e]);
        assert_int_equal(pepfap_expression_find(names[e], &id), PEPFAP_OK);
        assert_int_equal(id, e);
    }
    {
        pepfap_expression_id_t id;
        assert_int_equal(pepfap_expression_find("SurPrise", &id), PEPFAP_OK);
        assert_int_equal(id, PEPFAP_EXPR_SURPRISE);
        assert_int_equal(pepfap_expression_find("sur", &id), PEPFAP_ERR_NOT_FOUND);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(rows_are_table4_exactly),
        cmocka_unit_test(intensity_scales_with_rounding),
        cmocka_unit_test(intensity_outside_unit_is_clamped),
        cmocka_unit_test(blend_of_two_rows),
        cmocka_unit_test(bad_ids_and_nulls),
        cmocka_unit_test(names_and_lookup),
        cmocka_unit_test(count_matches_the_tables),
        cmocka_unit_test(shipped_tables_hold_the_papers_8),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
