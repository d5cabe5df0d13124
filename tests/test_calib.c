/* SPDX-License-Identifier: Zlib */
/* pepfap calibrate / fidelity (issue 17): the double model of the converter equals pep_to_fap(),
 * the agreement measure gives the figures the issue measured independently (mean r +0.58,
 * disgust -0.02, anger +0.41, 79 % of the signs), and a calibration keeps every constraint
 * (Table 2 membership, the signs, PEP 1.3's two alphas, the mirror) and does not do worse. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <cmocka.h>

#include "calib.h"
#include "cmds.h"
#include "fapfile.h"
#include "fit.h"
#include "pepfap.h"
#include "shared_data.h"

static void model_equals_converter(void **state)
{
    calib_tables_t t;
    unsigned e, k, n, j;
    uint32_t rng = 7u;
    (void)state;
    assert_int_equal(calib_read("tables", &t, stderr), 0);
    assert_int_equal(t.ncpl, 5);
    assert_int_equal(t.ndep, 28);
    for (e = 0; e < pepfap_expression_count(); e++) {
        pepfap_pep_frame_t p;
        pepfap_fap_frame_t f;
        double d[PEPFAP_NUM_FAPS];
        assert_int_equal(pepfap_expression_pep((pepfap_expression_id_t)e, PEPFAP_Q14_ONE, &p), PEPFAP_OK);
        assert_true(pep_to_fap(&p, PEPFAP_DEFAULT_OPTIONS, &f) >= 0);
        calib_eval(&t, &p, PEPFAP_DEFAULT_OPTIONS, d);
        for (n = 3; n <= PEPFAP_NUM_FAPS; n++)
            assert_true(d[n - 1] - f.value[n - 1] <= 1.5 && f.value[n - 1] - d[n - 1] <= 1.5);
    }
    for (k = 0; k < 500; k++) {
        pepfap_pep_frame_t p;
        pepfap_fap_frame_t f;
        double d[PEPFAP_NUM_FAPS];
        unsigned opt = k & 3u;
        for (j = 0; j < FIT_NUM_VALUES; j++) {
            rng = rng * 1103515245u + 12345u;
            fit_set(&p, j, (pepfap_q14_t)((int32_t)((rng >> 8) % 32769u) - 16384));
        }
        assert_true(pep_to_fap(&p, opt, &f) >= 0);
        calib_eval(&t, &p, opt, d);
        for (n = 3; n <= PEPFAP_NUM_FAPS; n++)
            if (d[n - 1] - f.value[n - 1] > 2.5 || f.value[n - 1] - d[n - 1] > 2.5)
                fail_msg("frame %u options %u F%u: model %.2f, pep_to_fap %d", k, opt, n, d[n - 1], f.value[n - 1]);
    }
}

static void load_lab(fapfile_t *f)
{
    char path[1024];
    fapfile_read_opts_t ro;
    shared_fap_path(path, sizeof path, "crystal-ttvs/7_basic_emotion.fap");
    fapfile_read_opts_default(&ro);
    ro.clamp = 0;
    assert_int_equal(fapfile_load(path, &ro, f), 0);
    assert_int_equal(f->count, 7);
}

/* The lab file's frames: anger, disgust, fear, sadness, surprise, joy, neutral. */
static const pepfap_expression_id_t lab_order[6] = {PEPFAP_EXPR_ANGER, PEPFAP_EXPR_DISGUST, PEPFAP_EXPR_FEAR,
                                               PEPFAP_EXPR_SADNESS, PEPFAP_EXPR_SURPRISE, PEPFAP_EXPR_JOY};

static void fidelity_matches_the_issue(void **state)
{
    fapfile_t lab;
    unsigned k, n, both = 0, agree = 0;
    double sum = 0.0, r[6];
    (void)state;
    load_lab(&lab);
    for (k = 0; k < 6; k++) {
        pepfap_pep_frame_t p;
        pepfap_fap_frame_t f;
        double d[PEPFAP_NUM_FAPS];
        calib_fidelity_t fi;
        assert_int_equal(pepfap_expression_pep(lab_order[k], PEPFAP_Q14_ONE, &p), PEPFAP_OK);
        assert_true(pep_to_fap(&p, PEPFAP_DEFAULT_OPTIONS, &f) >= 0);
        for (n = 0; n < PEPFAP_NUM_FAPS; n++)
            d[n] = f.value[n];
        calib_fidelity(d, &lab.frames[k], NULL, &fi);
        r[k] = fi.r;
        sum += fi.r;
        both += fi.both;
        agree += fi.agree;
    }
    assert_true(r[0] > 0.405 && r[0] < 0.415);   /* anger +0.41 */
    assert_true(r[1] > -0.025 && r[1] < -0.015); /* disgust -0.02 */
    assert_true(sum / 6 > 0.575 && sum / 6 < 0.585);
    assert_true(100.0 * agree / both > 79.0 && 100.0 * agree / both < 80.0);
    fapfile_free(&lab);
}

static int same_sign(double a, double b) { return (a > 0 && b > 0) || (a < 0 && b < 0) || (a == 0 && b == 0); }

static void calibration_keeps_the_constraints(void **state)
{
    char dir[] = "/tmp/pepfap_calib_XXXXXX", path[1024];
    char *argv[6];
    calib_tables_t before, after;
    unsigned i, d;
    int rc;
    (void)state;
    assert_non_null(mkdtemp(dir));
    shared_fap_path(path, sizeof path, "crystal-ttvs/7_basic_emotion.fap");
    argv[0] = (char *)"calibrate";
    argv[1] = path;
    argv[2] = (char *)"-o";
    argv[3] = dir;
    argv[4] = (char *)"--rounds";
    argv[5] = (char *)"2";
    rc = cmd_calibrate(6, argv); /* prints its before/after tables */
    assert_int_equal(rc, 0);
    assert_int_equal(calib_read("tables", &before, stderr), 0);
    assert_int_equal(calib_read(dir, &after, stderr), 0);
    for (i = 0; i < CALIB_NUM_INST; i++) {
        assert_int_equal(after.key_fap[i], before.key_fap[i]); /* Table 2 */
        assert_true(same_sign(after.t_plus[i], before.t_plus[i]));  /* Table 1 */
        assert_true(same_sign(after.t_minus[i], before.t_minus[i]));
        if (after.mirror_of[i] >= 0) {
            assert_true(after.t_plus[i] == after.t_plus[after.mirror_of[i]]);
            assert_true(after.t_minus[i] == after.t_minus[after.mirror_of[i]]);
        }
    }
    assert_int_equal(after.ndep, before.ndep);
    for (d = 0; d < after.ndep; d++) {
        assert_int_equal(after.dep_fap[d], before.dep_fap[d]);
        assert_true(after.alpha_pos[d] >= -1.0 && after.alpha_pos[d] <= 1.0);
        assert_true(after.alpha_neg[d] >= -1.0 && after.alpha_neg[d] <= 1.0);
        if (before.dep_fixed[d]) { /* the paper's 0.9008 and 0.7584 */
            assert_true(after.alpha_pos[d] == before.alpha_pos[d]);
            assert_true(after.alpha_neg[d] == before.alpha_neg[d]);
        }
    }
    for (d = 0; d < after.ncpl; d++) {
        assert_int_equal(after.cpl_sign[d], before.cpl_sign[d]);
        assert_true(after.cpl_coef[d] >= 0.0 && after.cpl_coef[d] <= 1.0);
    }
    /* ... and agrees with the lab at least as well on the FAPs the lab records */
    {
        fapfile_t lab;
        uint8_t rec[PEPFAP_NUM_FAPS] = {0};
        double rb = 0.0, ra = 0.0;
        unsigned k, n;
        load_lab(&lab);
        for (k = 0; k < 7; k++)
            for (n = 3; n <= PEPFAP_NUM_FAPS; n++)
                if (pepfap_fap_is_set(&lab.frames[k], n))
                    rec[n - 1] = 1;
        for (k = 0; k < 6; k++) {
            pepfap_pep_frame_t p;
            double fb[PEPFAP_NUM_FAPS], fa[PEPFAP_NUM_FAPS];
            calib_fidelity_t b, a;
            assert_int_equal(pepfap_expression_pep(lab_order[k], PEPFAP_Q14_ONE, &p), PEPFAP_OK);
            calib_eval(&before, &p, PEPFAP_DEFAULT_OPTIONS, fb);
            calib_eval(&after, &p, PEPFAP_DEFAULT_OPTIONS, fa);
            calib_fidelity(fb, &lab.frames[k], rec, &b);
            calib_fidelity(fa, &lab.frames[k], rec, &a);
            rb += b.r_recorded;
            ra += a.r_recorded;
        }
        assert_true(ra > rb + 0.03);
        fapfile_free(&lab);
    }
    snprintf(path, sizeof path, "rm -rf %s", dir);
    assert_int_equal(system(path), 0);
}

/* The bound (calib_bound): a preset's own face is reachable, so against it the bound is 1 and
 * every sign can agree; against the lab, anger's sign bound is the hand count (paper 4.5 and
 * Table 3): with the tables' constraints (A0) its 1.3 = -0.76 forces F35/F36 = -0.7584 x F31 > 0
 * against the lab's -50 (2 of the 24 FAPs both move; the eyelids and 3.4 may stay still), with
 * the coupling signs free (A) the lids may close (+4, 26 of 28), and without 1.3's numbers (A13)
 * nothing is forced (28 of 28). Each relaxation can only raise the bound, and no table set
 * reaches above it. */
static void bound_is_an_upper_bound(void **state)
{
    static const unsigned scen[5] = {0u, CALIB_FREE_CPL_SIGNS, CALIB_FREE_CPL_SIGNS | CALIB_FREE_FIXED,
                                     CALIB_FREE_CPL_SIGNS | CALIB_FREE_KEY_SIGNS,
                                     CALIB_FREE_CPL_SIGNS | CALIB_FREE_KEY_SIGNS | CALIB_FREE_PEPS};
    calib_tables_t t, cal;
    fapfile_t lab;
    unsigned k, s;
    (void)state;
    assert_int_equal(calib_read("tables", &t, stderr), 0);
    assert_int_equal(calib_read("tables/calibrated", &cal, stderr), 0);
    load_lab(&lab);
    for (k = 1; k < PEPFAP_NUM_EXPRESSIONS; k++) { /* against its own face */
        pepfap_pep_frame_t p;
        pepfap_fap_frame_t own;
        calib_bound_t b;
        assert_int_equal(pepfap_expression_pep((pepfap_expression_id_t)k, PEPFAP_Q14_ONE, &p), PEPFAP_OK);
        assert_true(pep_to_fap(&p, PEPFAP_DEFAULT_OPTIONS, &own) >= 0);
        calib_bound(&t, &p, &own, 0u, &b);
        if (b.r < 0.9995 || b.agree != b.both)
            fail_msg("expression %u: bound against its own face r %.5f, signs %u of %u", k, b.r, b.agree, b.both);
    }
    for (k = 0; k < 6; k++) {
        pepfap_pep_frame_t p;
        double f[PEPFAP_NUM_FAPS], prev = -2.0;
        calib_fidelity_t now, ncal;
        calib_bound_t b[5];
        assert_int_equal(pepfap_expression_pep(lab_order[k], PEPFAP_Q14_ONE, &p), PEPFAP_OK);
        calib_eval(&t, &p, PEPFAP_DEFAULT_OPTIONS, f);
        calib_fidelity(f, &lab.frames[k], NULL, &now);
        calib_eval(&cal, &p, PEPFAP_DEFAULT_OPTIONS, f);
        calib_fidelity(f, &lab.frames[k], NULL, &ncal);
        for (s = 0; s < 5; s++) {
            calib_bound(&t, &p, &lab.frames[k], scen[s], &b[s]);
            assert_true(b[s].r >= now.r - 1e-9 && b[s].r >= ncal.r - 1e-9);
            assert_true(b[s].r - b[s].r_witness < 1e-6 && b[s].r_witness - b[s].r < 1e-6);
            assert_true(b[s].agree <= b[s].both && b[s].w_agree <= b[s].w_both);
            if (s != 2 && s != 3)
                assert_true(b[s].r >= prev - 1e-4); /* A0 <= A <= ... (A13 and B both above A) */
            if (s != 2)
                prev = b[s].r;
        }
        assert_true(b[2].r >= b[1].r - 1e-4 && b[4].r >= b[3].r - 1e-4);
        if (lab_order[k] == PEPFAP_EXPR_ANGER) {
            assert_int_equal(b[0].agree, 22);
            assert_int_equal(b[0].both, 24);
            assert_int_equal(b[1].agree, 26);
            assert_int_equal(b[1].both, 28);
            assert_int_equal(b[2].agree, 28);
            assert_int_equal(b[2].both, 28);
        }
    }
    fapfile_free(&lab);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(model_equals_converter),
        cmocka_unit_test(fidelity_matches_the_issue),
        cmocka_unit_test(calibration_keeps_the_constraints),
        cmocka_unit_test(bound_is_an_upper_bound),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
