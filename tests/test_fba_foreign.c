/* SPDX-License-Identifier: Zlib */
/*
 * Foreign streams (issue 10): streams as another MPEG-4 encoder writes them, from
 * tests/fba_foreign.h (an encoder written from the spec alone on the independent bit writer of
 * tests/fba_testenc.h), decoded by pepfap's decoder, which must output what the reference
 * decoder outputs: recon = prev + dequant(q) (spec 8.4), FAPs outside the mask held.
 *
 * Here: the cases today's decoder reads right. Range tables fitted to each intra period's data
 * (every shared file, fap_quant 0..31 over the set, intra every 25 / 10 frames or only the
 * first); a mask per intra period with unflagged FAPs sent as 0; negative values of the
 * unidirectional FAPs 41 / 42 (7_basic_emotion.fap: F41 = -160.755 -> -161), random data with
 * random tables. The cases that need issue 10's decoder fix (I-frame-only tables, `pepfap
 * decode` of negative unidirectional values) wait in tests/pending/ until branch dec has it.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fapfile.h"
#include "fba_foreign.h"
#include "pepfap.h"
#include "shared_data.h"

static unsigned hazard_skips; /* cases moved to the next fap_quant (spec 14.6) */

static shared_files_t shared; /* every shared .fap file (the group fixture) */

static int load_files(void **state)
{
    fapfile_read_opts_t o;
    (void)state;
    fapfile_read_opts_default(&o);
    o.clamp = 0;
    o.diag = NULL;
    o.unflagged = FAPFILE_UNFLAGGED_ZERO;
    return shared_files_load(&shared, &o);
}

static int free_files(void **state)
{
    (void)state;
    return shared_files_free(&shared);
}

static size_t find_file(const char *name)
{
    size_t i;
    for (i = 0; i < shared.n; i++)
        if (strstr(shared.name[i], name))
            return i;
    fail_msg("no %s in the shared data", name);
    return 0;
}

/* Encode with the foreign encoder, decode with pepfap, compare with the reference output. */
static void foreign_round(const pepfap_fap_frame_t *frames, size_t n, const fe_opts_t *o, size_t piece,
                          const char *what, pepfap_fap_frame_t *expect_out)
{
    tw_t w;
    fd_result_t res;
    pepfap_fap_frame_t *expect = (pepfap_fap_frame_t *)calloc(n, sizeof *expect);
    char label[1400];
    fe_opts_t oq = fe_encode_readable(frames, n, o, &w, expect, what, &hazard_skips);
    o = &oq;
    fd_decode(w.buf, tw_bytes(&w), 0, piece, &res);
    snprintf(label, sizeof label, "%s (q %u, intra every %u, %s, %s start codes, pieces of %zu)", what, o->q,
             o->period, o->fit == FE_FIT_PERIOD ? "tables fitted to the period" : "tables of the intra frame",
             o->start_codes ? "with" : "no", piece);
    fd_expect_exact(&res, expect, n, label);
    if (expect_out)
        memcpy(expect_out, expect, n * sizeof *expect);
    fd_free(&res);
    tw_free(&w);
    free(expect);
}

/* Every shared file, tables fitted to each intra period, fap_quant 0..31 over the set. */
static void fitted_tables_every_file(void **state)
{
    size_t fi;
    unsigned j;
    static const unsigned periods[] = {25, 10, 0, 1};
    (void)state;
    for (fi = 0; fi < shared.n; fi++)
        for (j = 0; j < 4; j++) {
            fe_opts_t o;
            o.q = (unsigned)((4 * fi + j) * 3 % 32); /* 40 (file, period) pairs: every q */
            o.period = periods[j];
            o.fit = FE_FIT_PERIOD;
            o.start_codes = (int)(j % 2);
            foreign_round(shared.file[fi].frames, shared.file[fi].count, &o, j == 1 ? 1 : 0, shared.name[fi], NULL);
        }
    assert_true(hazard_skips <= 4); /* 40 cases */
}

/* The quant levels the spec's quantiser gives: spot checks by hand on joy.fap frame 0 / 1 (FAP 4
 * = 10 at q 1, QP 2: (10 + 1) / 2 = 5 -> 10; FAP 12: 0, then 3: inter difference 3 - 0,
 * (3 + 1) / 2 = 2 levels -> 4, the value issue 10 quotes). */
static void fitted_tables_joy_by_hand(void **state)
{
    size_t fi = find_file("xface/joy.fap");
    pepfap_fap_frame_t *expect = (pepfap_fap_frame_t *)calloc(shared.file[fi].count, sizeof *expect);
    fe_opts_t o = {1, 25, FE_FIT_PERIOD, 1};
    (void)state;
    assert_int_equal(shared.file[fi].frames[0].value[3], 10);
    assert_int_equal(shared.file[fi].frames[0].value[11], 0);
    assert_int_equal(shared.file[fi].frames[1].value[11], 3);
    foreign_round(shared.file[fi].frames, shared.file[fi].count, &o, 0, "joy.fap", expect);
    assert_int_equal(expect[0].value[3], 10);
    assert_int_equal(expect[0].value[11], 0);
    assert_int_equal(expect[1].value[11], 4);
    free(expect);
}

/* Negative values of unidirectional FAPs pass through the decoder: 7_basic_emotion.fap frame 2
 * has F41 = F42 = -160.755 (read as -161), frame 3 -241.132 (-241). Lossless (q 0): -161 and
 * -241 exactly; q 1 (QP 2): (161 + 1) / 2 = 81 -> -162, (241 + 1) / 2 = 121 -> -242. */
static void negative_unidirectional_values(void **state)
{
    size_t fi = find_file("7_basic_emotion.fap"), n = shared.file[fi].count;
    pepfap_fap_frame_t *expect = (pepfap_fap_frame_t *)calloc(n, sizeof *expect);
    static const struct {
        unsigned q, period;
        int32_t f2, f3;
    } cases[] = {{0, 1, -161, -241}, {0, 0, -161, -241}, {1, 1, -162, -242}, {1, 0, -162, -242}};
    size_t c;
    (void)state;
    assert_int_equal(n, 7);
    assert_int_equal(shared.file[fi].frames[2].value[40], -161);
    assert_int_equal(shared.file[fi].frames[3].value[40], -241);
    for (c = 0; c < 4; c++) {
        fe_opts_t o = {cases[c].q, cases[c].period, FE_FIT_PERIOD, 1};
        foreign_round(shared.file[fi].frames, n, &o, 0, "7_basic_emotion.fap", expect);
        assert_int_equal(expect[2].value[40], cases[c].f2);
        assert_int_equal(expect[2].value[41], cases[c].f2);
        assert_int_equal(expect[3].value[40], cases[c].f3);
    }
    free(expect);
}

/* Random data, random fap_quant and intra periods, tables fitted to each period; values up to
 * what the syntax can code. */
static uint32_t rng = 12345u;
static uint32_t rnd(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 17;
    rng ^= rng << 5;
    return rng;
}

static void random_foreign_streams(void **state)
{
    unsigned t;
    static pepfap_fap_frame_t frames[60];
    (void)state;
    for (t = 0; t < 300; t++) {
        fe_opts_t o;
        size_t n = 1 + rnd() % 60, k;
        unsigned i, s;
        int32_t cur[68] = {0};
        uint8_t mask[9] = {0};
        o.q = t % 32;
        o.period = rnd() % 3 == 0 ? 0 : rnd() % 20;
        o.fit = FE_FIT_PERIOD;
        o.start_codes = (int)(rnd() % 2);
        s = o.q ? o.q : 1;
        for (i = 2; i < 68; i++)
            if (rnd() % 3 == 0)
                mask[i >> 3] |= (uint8_t)(1u << (i & 7u));
        for (k = 0; k < n; k++) {
            pepfap_fap_clear(&frames[k]);
            for (i = 2; i < 68; i++) {
                int32_t u = (int32_t)te_spec_qp[i + 1] * (int32_t)(o.q ? o.q : 1);
                int32_t lim = (int32_t)(1860u / s) * u, c = (int32_t)(rnd() % 100);
                if (!((mask[i >> 3] >> (i & 7u)) & 1u) || rnd() % 10 == 0)
                    continue; /* unflagged in this frame: sent as 0 */
                if (c < 70)
                    cur[i] += (int32_t)(rnd() % 201) - 100;
                else if (c < 80)
                    cur[i] = (int32_t)(rnd() % (uint32_t)(2 * lim + 1)) - lim;
                else if (c < 85)
                    cur[i] = rnd() % 2 ? lim : -lim;
                if (cur[i] > lim)
                    cur[i] = lim;
                if (cur[i] < -lim)
                    cur[i] = -lim;
                pepfap_fap_set(&frames[k], i + 1, cur[i]);
            }
        }
        foreign_round(frames, n, &o, t % 5 == 0 ? 1 + t % 7 : 0, "random", NULL);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(fitted_tables_joy_by_hand),
        cmocka_unit_test(fitted_tables_every_file),
        cmocka_unit_test(negative_unidirectional_values),
        cmocka_unit_test(random_foreign_streams),
    };
    return cmocka_run_group_tests(tests, load_files, free_files);
}
