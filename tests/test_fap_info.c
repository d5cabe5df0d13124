/* SPDX-License-Identifier: Zlib */
/* FAP table: every row of the library against the spec's own table (read from
 * $PEPFAP_SHARED/spec/mpeg4-fap-coding.md section 2, independent of tables/fap_table.csv), plus
 * limits, names and lookups. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "pepfap.h"
#include "shared_data.h"

static void trim(char *s)
{
    size_t n;
    char *p = s;
    while (*p == ' ')
        p++;
    memmove(s, p, strlen(p) + 1);
    n = strlen(s);
    while (n && s[n - 1] == ' ')
        s[--n] = '\0';
}

static int unit_of(const char *s)
{
    static const char *const u[] = {"-", "IRISD", "ES", "ENS", "MNS", "MW", "AU"};
    int i;
    for (i = 0; i < 7; i++)
        if (strcmp(s, u[i]) == 0)
            return i;
    return -1;
}

static void every_row_matches_the_spec_table(void **state)
{
    char path[1024], line[512];
    FILE *f;
    int rows = 0;
    (void)state;
    snprintf(path, sizeof path, "%s/spec/mpeg4-fap-coding.md", shared_dir());
    f = fopen(path, "r");
    assert_non_null(f);
    while (fgets(line, sizeof line, f)) {
        char *cell[12];
        int nc = 0;
        char *p = line;
        unsigned n;
        pepfap_fap_info_t info;
        long intra;
        if (line[0] != '|')
            continue;
        /* split "| a | b | ... |" */
        p++;
        while (nc < 12 && *p) {
            char *bar = strchr(p, '|');
            if (!bar)
                break;
            *bar = '\0';
            cell[nc++] = p;
            p = bar + 1;
        }
        if (nc != 11)
            continue;
        trim(cell[0]);
        n = (unsigned)strtoul(cell[0], &p, 10);
        if (*p != '\0' || n < 3 || n > 68)
            continue; /* header, separator, FAP 1/2 (no ranges), other tables */
        if (strcmp(cell[1], " open_jaw ") != 0 && rows == 0)
            continue; /* not the FAP table */
        rows++;
        trim(cell[1]);
        trim(cell[2]);
        trim(cell[3]);
        trim(cell[4]);
        assert_int_equal(pepfap_fap_info(n, &info), PEPFAP_OK);
        assert_string_equal(pepfap_fap_name(n), cell[1]);
        assert_int_equal(info.unit, unit_of(cell[2]));
        assert_int_equal(info.unidirectional, strcmp(cell[3], "U") == 0);
        assert_string_equal(pepfap_fap_direction(n), cell[4]);
        assert_int_equal(info.group, atoi(cell[5]));
        assert_int_equal(info.qp, atoi(cell[6]));
        /* "680 (decoder uses 720)": the decoder rounds up to a multiple of 60 (spec 2 notes) */
        intra = atol(cell[7]);
        intra = (intra + 59) / 60 * 60;
        assert_int_equal(info.intra_range, intra);
        assert_int_equal(info.inter_range, atoi(cell[8]));
        assert_int_equal(pepfap_fap_by_name(cell[1]), n);
    }
    fclose(f);
    assert_int_equal(rows, 66);
}

static void limits_are_range_times_qp(void **state)
{
    int32_t lo, hi;
    (void)state;
    /* spec 2, "intra span" column */
    assert_int_equal(pepfap_fap_limits(3, &lo, &hi), PEPFAP_OK); /* open_jaw: U, 1080 x 4 */
    assert_int_equal(lo, 0);
    assert_int_equal(hi, 4320);
    assert_int_equal(pepfap_fap_limits(23, &lo, &hi), PEPFAP_OK); /* yaw: 1200 x 128 */
    assert_int_equal(lo, -153600);
    assert_int_equal(hi, 153600);
    assert_int_equal(pepfap_fap_limits(47, &lo, &hi), PEPFAP_OK); /* tongue_roll U, 1080 x 512 */
    assert_int_equal(lo, 0);
    assert_int_equal(hi, 552960);
    assert_int_equal(pepfap_fap_limits(63, &lo, &hi), PEPFAP_OK); /* raise_nose: 720 x 1 */
    assert_int_equal(hi, 720);
    assert_int_equal(pepfap_fap_limits(41, &lo, &hi), PEPFAP_OK); /* lift_l_cheek U, 600 x 2 */
    assert_int_equal(lo, 0);
    assert_int_equal(hi, 1200);
    assert_int_equal(pepfap_fap_limits(68, &lo, &hi), PEPFAP_OK);
    assert_int_equal(lo, -900);
}

static void bad_numbers_and_nulls(void **state)
{
    pepfap_fap_info_t info;
    int32_t lo = 7, hi = 7;
    (void)state;
    assert_int_equal(pepfap_fap_info(0, &info), PEPFAP_ERR_ARG);
    assert_int_equal(pepfap_fap_info(69, &info), PEPFAP_ERR_ARG);
    assert_int_equal(pepfap_fap_info(3, NULL), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_fap_info(1, &info), PEPFAP_OK); /* viseme: group 1, no unit */
    assert_int_equal(info.group, 1);
    assert_int_equal(info.unit, PEPFAP_UNIT_NONE);
    assert_int_equal(pepfap_fap_limits(1, &lo, &hi), PEPFAP_ERR_ARG); /* sub-values, no range */
    assert_int_equal(pepfap_fap_limits(2, &lo, &hi), PEPFAP_ERR_ARG);
    assert_int_equal(pepfap_fap_limits(69, &lo, &hi), PEPFAP_ERR_ARG);
    assert_int_equal(lo, 7); /* untouched on error */
    assert_int_equal(hi, 7);
    assert_int_equal(pepfap_fap_limits(3, NULL, &hi), PEPFAP_ERR_NULL);
    assert_null(pepfap_fap_name(0));
    assert_null(pepfap_fap_name(69));
    assert_null(pepfap_fap_direction(69));
    assert_string_equal(pepfap_fap_name(1), "viseme");
    assert_string_equal(pepfap_fap_name(2), "expression");
    assert_int_equal(pepfap_fap_by_name("no_such_fap"), 0);
    assert_int_equal(pepfap_fap_by_name(NULL), 0);
    assert_int_equal(pepfap_fap_by_name("OPEN_JAW"), 3); /* case-insensitive */
    assert_int_equal(pepfap_fap_by_name("open_ja"), 0);
}

static void group_boundaries_match_mask_index(void **state)
{
    /* spec 4: mask_index = {0, 2, 18, 30, 38, 42, 47, 50, 60, 64, 68} (0-based) */
    static const unsigned first[11] = {0, 2, 18, 30, 38, 42, 47, 50, 60, 64, 68};
    unsigned g, i;
    pepfap_fap_info_t info;
    (void)state;
    for (g = 1; g <= 10; g++)
        for (i = first[g - 1]; i < first[g]; i++) {
            assert_int_equal(pepfap_fap_info(i + 1, &info), PEPFAP_OK);
            assert_int_equal(info.group, g);
        }
}

static void unit_names(void **state)
{
    (void)state;
    assert_string_equal(pepfap_unit_name(PEPFAP_UNIT_MNS), "MNS");
    assert_string_equal(pepfap_unit_name(PEPFAP_UNIT_AU), "AU");
    assert_string_equal(pepfap_unit_name(PEPFAP_UNIT_IRISD), "IRISD");
    assert_string_equal(pepfap_unit_name((pepfap_unit_t)99), "?");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(every_row_matches_the_spec_table),
        cmocka_unit_test(limits_are_range_times_qp),
        cmocka_unit_test(bad_numbers_and_nulls),
        cmocka_unit_test(group_boundaries_match_mask_index),
        cmocka_unit_test(unit_names),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
