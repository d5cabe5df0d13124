/* SPDX-License-Identifier: Zlib */
/* FAP frame mask helpers. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "pepfap.h"

static void set_marks_only_that_fap(void **state)
{
    pepfap_fap_frame_t f;
    unsigned n;
    (void)state;
    pepfap_fap_clear(&f);
    pepfap_fap_set(&f, 68, -5);
    pepfap_fap_set(&f, 3, 250);
    for (n = 1; n <= 68; n++)
        assert_int_equal(pepfap_fap_is_set(&f, n), n == 3 || n == 68);
    assert_int_equal(f.value[2], 250);
    assert_int_equal(f.value[67], -5);
    assert_int_equal(f.mask[0], 0x04);
    assert_int_equal(f.mask[8], 0x08);
}

static void out_of_range_numbers_are_ignored(void **state)
{
    pepfap_fap_frame_t f;
    (void)state;
    pepfap_fap_clear(&f);
    pepfap_fap_set(&f, 0, 1);
    pepfap_fap_set(&f, 69, 1);
    assert_int_equal(pepfap_fap_is_set(&f, 0), 0);
    assert_int_equal(pepfap_fap_is_set(&f, 69), 0);
    assert_memory_equal(f.mask, "\0\0\0\0\0\0\0\0\0", 9);
}

static void every_error_has_a_text(void **state)
{
    int e;
    (void)state;
    for (e = -15; e <= 4; e++)
        assert_string_not_equal(pepfap_strerror((pepfap_err_t)e), "unknown error");
    assert_string_equal(pepfap_strerror((pepfap_err_t)-99), "unknown error");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(set_marks_only_that_fap),
        cmocka_unit_test(out_of_range_numbers_are_ignored),
        cmocka_unit_test(every_error_has_a_text),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
