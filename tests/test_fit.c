/* SPDX-License-Identifier: Zlib */
/* pepfap fit (issue 17): FAPs back to PEPs, PEP tracks, the script's "frame" step.
 * The references are independent of the fitter: the paper's Table 4 rows (pepfap_expression_pep,
 * itself checked against the paper in test_expression.c), PEP frames drawn at random whose FAPs the
 * converter makes, and the track format's own definition (5 decimals, one frame per line). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "fapfile.h"
#include "fit.h"
#include "pepfap.h"
#include "peptrack.h"
#include "script.h"

static uint32_t rng = 12345u;
static uint32_t next_rand(void)
{
    rng = rng * 1103515245u + 12345u;
    return rng >> 8;
}

static int max_fap_error(const fit_model_t *m, const pepfap_fap_frame_t *t, const pepfap_fap_frame_t *r)
{
    int worst = 0;
    unsigned n;
    for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
        int d;
        if (!m->driven[n - 1])
            continue;
        d = abs((int)(r->value[n - 1] - (int32_t)fit_target(t, n)));
        if (d > worst)
            worst = d;
    }
    return worst;
}

/* Every expression compiled in (Table 4 and the user presets) comes back: its FAPs within one
 * unit, its PEPs within 1/256 on both sides. The one exception is a value the FAPs cannot see:
 * Table 2 gives PEP 4.1 only open_jaw, which is unidirectional, so every 4.1 at or below the point
 * where the coupled jaw reaches 0 gives the same face; there the fit must give the value nearest
 * 0 with that face (anger: 4.1 = -0.44 in Table 4, 3.1 = 0.36 couples +0.18, so -0.18). */
static void presets_round_trip(void **state)
{
    fit_model_t m;
    fit_opts_t o;
    unsigned e, j;
    (void)state;
    fit_model_init(&m);
    fit_opts_default(&o);
    assert_int_equal(m.num_driven, 40);
    for (e = 0; e < pepfap_expression_count(); e++) {
        pepfap_pep_frame_t pep, got;
        pepfap_fap_frame_t target, recon;
        assert_int_equal(pepfap_expression_pep((pepfap_expression_id_t)e, PEPFAP_Q14_ONE, &pep), PEPFAP_OK);
        for (j = 0; j < PEPFAP_NUM_SIDED_PEPS; j++)
            pep.right[j] = pep.value[j];
        assert_true(pep_to_fap(&pep, PEPFAP_DEFAULT_OPTIONS, &target) >= 0);
        assert_true(fit_frame(&m, &o, &target, NULL, NULL, &got, &recon) >= 0);
        assert_true(max_fap_error(&m, &target, &recon) <= 1);
        for (j = 0; j < FIT_NUM_VALUES; j++) {
            int want = fit_get(&pep, j), have = fit_get(&got, j);
            if (j == FIT_NUM_VALUES - 2 && target.value[2] == 0 && want < 0) {
                /* 4.1 where open_jaw is 0: the nearest-0 value with the same face */
                int couple = (pep.value[PEPFAP_PEP_3_1] + 1) / 2; /* + 0.5 * 3.1, coupling.csv */
                assert_true(have <= 0);
                assert_true(abs(have + couple) <= 64);
                continue;
            }
            if (abs(want - have) > 64)
                fail_msg("%s: PEP %s: %d (%.4f) fitted as %d (%.4f)", pepfap_expression_name((pepfap_expression_id_t)e),
                         fit_value_name(j), want, want / 16384.0, have, have / 16384.0);
        }
    }
}

/* Frames the converter can make (random PEPs, each side its own value) are fitted exactly: every
 * PEP-driven FAP within one unit. */
static void random_reachable_frames(void **state)
{
    fit_model_t m;
    fit_opts_t o;
    unsigned k, j, bad = 0;
    (void)state;
    fit_model_init(&m);
    fit_opts_default(&o);
    for (k = 0; k < 300; k++) {
        pepfap_pep_frame_t pep, got;
        pepfap_fap_frame_t target, recon;
        for (j = 0; j < FIT_NUM_VALUES; j++) {
            uint32_t r = next_rand();
            /* a third of the values exactly 0, some at the ends */
            pepfap_q14_t v = (r % 3u == 0) ? 0 : (pepfap_q14_t)((int32_t)((r >> 4) % 32769u) - 16384);
            if (r % 17u == 0)
                v = (r & 64u) ? PEPFAP_Q14_ONE : (pepfap_q14_t)-PEPFAP_Q14_ONE;
            fit_set(&pep, j, v);
        }
        assert_true(pep_to_fap(&pep, FIT_OPTIONS, &target) >= 0);
        assert_true(fit_frame(&m, &o, &target, NULL, NULL, &got, &recon) >= 0);
        if (max_fap_error(&m, &target, &recon) > 1) {
            bad++;
            print_message("frame %u: max error %d\n", k, max_fap_error(&m, &target, &recon));
        }
    }
    assert_int_equal(bad, 0);
}

/* What the fit minimises: the weights are the reference face's FAP units, angles as the arc of an
 * eyeball whose radius is the iris diameter; FAPs no PEP drives carry no weight. */
static void weights_are_face_lengths(void **state)
{
    fit_model_t m;
    (void)state;
    fit_model_init(&m);
    /* F3 open_jaw (MNS) and F12 raise_l_cornerlip (MNS): equal weights; F19 (ENS), F23 (AU) */
    assert_true(m.weight[2] > 0.0);
    assert_true(m.weight[2] == m.weight[11]);
    assert_true(m.weight[18] > 0.0 && m.weight[18] != m.weight[2]);
    assert_true(m.weight[22] > 0.0 && m.weight[22] < m.weight[18]); /* 1e-5 rad is tiny */
    assert_true(m.driven[22] && !m.driven[47] && m.weight[47] == 0.0); /* F48 head pitch: not driven */
}

/* A target no PEP reaches (head pitch, a brow far beyond the extremes) is handled: the result is
 * the best in [-1, 1], not outside, and the head FAP does not disturb it. */
static void unreachable_parts(void **state)
{
    fit_model_t m;
    fit_opts_t o;
    pepfap_pep_frame_t got;
    pepfap_fap_frame_t target, recon;
    unsigned j;
    (void)state;
    fit_model_init(&m);
    fit_opts_default(&o);
    pepfap_fap_clear(&target);
    pepfap_fap_set(&target, 33, 5000); /* raise_l_m_eyebrow: far above F(+1) = 270 */
    pepfap_fap_set(&target, 48, 20000); /* head_pitch: no PEP */
    assert_true(fit_frame(&m, &o, &target, NULL, NULL, &got, &recon) >= 0);
    for (j = 0; j < FIT_NUM_VALUES; j++)
        assert_true(fit_get(&got, j) >= -PEPFAP_Q14_ONE && fit_get(&got, j) <= PEPFAP_Q14_ONE);
    assert_true(recon.value[32] > 250); /* the brow goes up as far as it can */
    assert_int_equal(recon.value[47], 0);
}

/* With smoothing, a noisy sequence gives a calmer PEP track (smaller frame-to-frame changes) at
 * the price of a larger reconstruction error. */
static void smoothing_trades_error_for_calm(void **state)
{
    fit_model_t m;
    fit_opts_t plain, smooth;
    pepfap_pep_frame_t a[40], b[40];
    pepfap_fap_frame_t t[40], r;
    double tv_a = 0, tv_b = 0, e_a = 0, e_b = 0;
    unsigned k, j;
    (void)state;
    fit_model_init(&m);
    fit_opts_default(&plain);
    smooth = plain;
    smooth.smooth = 1e6;
    for (k = 0; k < 40; k++) {
        pepfap_pep_frame_t p;
        memset(&p, 0, sizeof p);
        p.value[PEPFAP_PEP_3_2] = (pepfap_q14_t)(8000 + (int)(next_rand() % 4000u)); /* a jittery smile */
        p.right[PEPFAP_PEP_1_1] = p.value[PEPFAP_PEP_1_1] = (pepfap_q14_t)(next_rand() % 3000u);
        assert_true(pep_to_fap(&p, FIT_OPTIONS, &t[k]) >= 0);
        assert_true(fit_frame(&m, &plain, &t[k], k ? &a[k - 1] : NULL, NULL, &a[k], &r) >= 0);
        e_a += fit_error2(&m, &t[k], &r);
        assert_true(fit_frame(&m, &smooth, &t[k], k ? &b[k - 1] : NULL, k ? &b[k - 1] : NULL, &b[k], &r) >= 0);
        e_b += fit_error2(&m, &t[k], &r);
        if (k)
            for (j = 0; j < FIT_NUM_VALUES; j++) {
                tv_a += abs(fit_get(&a[k], j) - fit_get(&a[k - 1], j));
                tv_b += abs(fit_get(&b[k], j) - fit_get(&b[k - 1], j));
            }
    }
    assert_true(tv_b < 0.7 * tv_a);
    assert_true(e_b > e_a);
}

/* The track format: a Q14 value written with 5 decimals reads back exactly (every value), each
 * "frame" line is exactly one frame at any rate, and fapfile_read() plays a track. */
static void track_values_round_trip(void **state)
{
    char *buf = NULL;
    size_t len = 0;
    FILE *mem;
    pepfap_pep_frame_t pep;
    int32_t v;
    (void)state;
    for (v = -16384; v <= 16384; v += 1) {
        fapfile_t f;
        pepfap_pep_frame_t *peps;
        unsigned j;
        mem = open_memstream(&buf, &len);
        assert_non_null(mem);
        memset(&pep, 0, sizeof pep);
        for (j = 0; j < FIT_NUM_VALUES; j++)
            fit_set(&pep, j, (pepfap_q14_t)(j & 1 ? -v : v));
        assert_int_equal(peptrack_write_header(mem, 25, "test"), 0);
        assert_int_equal(peptrack_write_frame(mem, &pep), 0);
        fclose(mem);
        assert_int_equal(peptrack_read(buf, len, "t", stderr, &f, &peps), 0);
        assert_int_equal(f.count, 1);
        for (j = 0; j < FIT_NUM_VALUES; j++)
            if (fit_get(&peps[0], j) != fit_get(&pep, j))
                fail_msg("value %d column %u: read back %d\n%s", (int)v, j, fit_get(&peps[0], j), buf);
        free(peps);
        fapfile_free(&f);
        free(buf);
        buf = NULL;
        if (v > -16000 && v < 16000)
            v += 36; /* every value near the ends, a stride of 37 elsewhere */
    }
}

static void frame_lines_are_one_frame_each(void **state)
{
    static const unsigned rates[] = {1, 7, 24, 25, 29, 30, 60, 255};
    char text[8192];
    unsigned r, k;
    (void)state;
    /* 97 frame lines, with a comment, a blank line and a 'hold' in between */
    strcpy(text, PEPTRACK_MAGIC ": fps 25\n# a comment\n\n");
    for (k = 0; k < 97; k++)
        strcat(text, k == 50 ? "frame 1 -1 .5 -.5 0 0 0 0 0 0 0 0 .25 -.25 0 0 1 -1\n"
                             : "frame 0 0 0 0 0 0 0 0 0 0 0 0 .1 0 0 0 0 0\n");
    for (r = 0; r < sizeof rates / sizeof rates[0]; r++) {
        script_player_t p;
        pepfap_pep_frame_t pep;
        unsigned n = 0;
        pepfap_err_t e;
        script_begin(&p, text, (uint8_t)rates[r]);
        while ((e = script_next(&p, &pep)) == PEPFAP_OK) {
            if (n == 50) {
                assert_int_equal(pep.value[PEPFAP_PEP_1_1], 16384);
                assert_int_equal(pep.right[PEPFAP_PEP_1_1], -16384);
                assert_int_equal(pep.value[PEPFAP_PEP_1_2], 8192);
                assert_int_equal(pep.right[PEPFAP_PEP_1_2], -8192);
                assert_int_equal(pep.value[PEPFAP_PEP_3_1], 4096);
                assert_int_equal(pep.value[PEPFAP_PEP_4_2], -16384);
            }
            n++;
        }
        assert_int_equal(e, PEPFAP_END);
        assert_int_equal(n, 97);
        assert_true(p.sided); /* converted without symmetry: each side its own value */
    }
    /* a bad frame line: too few values, a value out of range */
    {
        script_step_t st;
        assert_int_equal(script_parse_line("frame 0 0 0", &st), PEPFAP_ERR_SYNTAX);
        assert_int_equal(script_parse_line("frame 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 1.1", &st), PEPFAP_ERR_ARG);
        assert_int_equal(script_parse_line("frame 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0", &st), PEPFAP_ERR_SYNTAX);
        assert_int_equal(script_parse_line("frame -.12345 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 # ok", &st), PEPFAP_OK);
        assert_int_equal(st.target.value[0], (pepfap_q14_t)-2023); /* round(0.12345 * 16384) */
    }
}

/* fapfile_read() on a track: the frames are pep_to_fap() of the track's PEPs, coupling on, each
 * side its own; the rate comes from the magic line; a malformed magic line is an error. */
static void fapfile_reads_tracks(void **state)
{
    const char *text = PEPTRACK_MAGIC ": fps 30\nframe .5 .25 0 0 0 0 0 0 0 0 0 0 0 .74 0 0 0 0\n"
                                      "frame 0 0 0 0 0 0 -1 0 0 0 0 0 0 0 0 0 0 0\n";
    fapfile_t f;
    FILE *mem = fmemopen((void *)text, strlen(text), "r");
    pepfap_pep_frame_t p;
    pepfap_fap_frame_t want;
    (void)state;
    assert_int_equal(fapfile_read(mem, NULL, &f), 0);
    fclose(mem);
    assert_int_equal(f.count, 2);
    assert_true(f.frame_rate == 30.0);
    memset(&p, 0, sizeof p);
    p.value[PEPFAP_PEP_1_1] = 8192;
    p.right[PEPFAP_PEP_1_1] = 4096;
    p.value[PEPFAP_PEP_3_2] = 12124; /* round(0.74 * 16384) */
    assert_true(pep_to_fap(&p, PEPFAP_COUPLING, &want) >= 0);
    assert_memory_equal(want.value, f.frames[0].value, sizeof want.value);
    assert_memory_equal(want.mask, f.frames[0].mask, sizeof want.mask);
    assert_true(f.frames[1].value[18] > 1000); /* F19: the left lid closed, */
    assert_int_equal(f.frames[1].value[19], 0);   /* F20: the right one not */
    fapfile_free(&f);
    mem = fmemopen((void *)"# pepfap PEP track 1: fps 0\nframe 0\n", 35, "r");
    assert_int_not_equal(fapfile_read(mem, NULL, &f), 0);
    fclose(mem);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(presets_round_trip),         cmocka_unit_test(random_reachable_frames),
        cmocka_unit_test(weights_are_face_lengths),   cmocka_unit_test(unreachable_parts),
        cmocka_unit_test(smoothing_trades_error_for_calm), cmocka_unit_test(track_values_round_trip),
        cmocka_unit_test(frame_lines_are_one_frame_each), cmocka_unit_test(fapfile_reads_tracks),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
