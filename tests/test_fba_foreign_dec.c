/* SPDX-License-Identifier: Zlib */
/*
 * Foreign streams that the decoder before issue 10 misread (main 8870ed0 failed all four; issue
 * 10, "Legal streams misread", "Values lost"; fixed on branch dec 3bcf8c0).
 *
 * I-frame-only tables: another encoder may send an intra range table that spans only its intra
 * frame's values (tests/fba_foreign.h, FE_FIT_IFRAME); the following inter reconstructions then
 * leave the intra range, and the reference decoder outputs them as they are: recon = prev +
 * dequant(q), spec 8.4, no clamp. The expected values are the foreign encoder's own closed loop
 * (checked against tests/golden/fba_ref.py, the spec model, when this file was written).
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

#include "fapfile.h"
#include "fba_foreign.h"
#include "pepfap.h"
#include "shared_data.h"

static unsigned hazard_skips; /* cases moved to the next fap_quant (spec 14.6) */

static char tool_path[1024];

static void load(const char *rel, fapfile_t *f)
{
    char path[1200];
    fapfile_read_opts_t o;
    shared_fap_path(path, sizeof path, rel);
    fapfile_read_opts_default(&o);
    o.clamp = 0;
    o.diag = NULL;
    o.unflagged = FAPFILE_UNFLAGGED_ZERO;
    assert_int_equal(fapfile_load(path, &o, f), 0);
}

static void round_trip(const pepfap_fap_frame_t *frames, size_t n, const fe_opts_t *o, size_t piece,
                       const char *what, pepfap_fap_frame_t *expect)
{
    tw_t w;
    fd_result_t res;
    char label[400];
    fe_opts_t oq = fe_encode_readable(frames, n, o, &w, expect, what, &hazard_skips);
    o = &oq;
    fd_decode(w.buf, tw_bytes(&w), 0, piece, &res);
    snprintf(label, sizeof label, "%s (q %u, intra every %u, %s)", what, o->q, o->period,
             o->fit == FE_FIT_PERIOD ? "fitted tables" : "I-frame-only tables");
    fd_expect_exact(&res, expect, n, label);
    fd_free(&res);
    tw_free(&w);
}

/* By hand: FAP 3 (QP 4) at q 1: intra 40 -> level 10 -> table code 1 (+-60 levels, +-240 FAP
 * units); then +200 a frame: differences of 50 levels (inter code 1): 240, 440, ..., 2040, far
 * beyond the intra range. FAP 48 (QP 170): intra 0 (code 0: the intra range is [0, 0]), then
 * -170 a frame: -170, -340, ... */
static void iframe_only_tables_by_hand(void **state)
{
    pepfap_fap_frame_t frames[11], expect[11];
    fe_opts_t o = {1, 0, FE_FIT_IFRAME, 1};
    size_t k;
    (void)state;
    for (k = 0; k < 11; k++) {
        pepfap_fap_clear(&frames[k]);
        pepfap_fap_set(&frames[k], 3, 40 + 200 * (int32_t)k);
        pepfap_fap_set(&frames[k], 48, -170 * (int32_t)k);
    }
    round_trip(frames, 11, &o, 0, "synthetic", expect);
    for (k = 0; k < 11; k++) {
        assert_int_equal(expect[k].value[2], 40 + 200 * (int32_t)k);
        assert_int_equal(expect[k].value[47], -170 * (int32_t)k);
    }
    round_trip(frames, 11, &o, 1, "synthetic, byte by byte", expect);
}

/* Issue 10: first P frame of xface/joy.fap at fap_quant 1 with I-frame-only tables: F12 must be
 * 4 (frame 0: 0, so its intra range is [0, 0]; frame 1: 3 -> (3 + 1) / 2 = 2 levels of QP 2). */
static void joy_f12_is_4(void **state)
{
    fapfile_t f;
    pepfap_fap_frame_t *expect;
    fe_opts_t o = {1, 25, FE_FIT_IFRAME, 1};
    (void)state;
    load("xface/joy.fap", &f);
    expect = (pepfap_fap_frame_t *)calloc(f.count, sizeof *expect);
    assert_int_equal(f.frames[0].value[11], 0);
    assert_int_equal(f.frames[1].value[11], 3);
    round_trip(f.frames, f.count, &o, 0, "joy.fap", expect);
    assert_int_equal(expect[1].value[11], 4);
    free(expect);
    fapfile_free(&f);
}

/* Every shared file, I-frame-only tables, fap_quant 0..31 over the set. */
static void iframe_only_tables_every_file(void **state)
{
    static const char *names[] = {"xface/anger.fap", "xface/beg.fap", "xface/disgust.fap", "xface/fear.fap",
                                  "xface/happy-for.fap", "xface/hate.fap", "xface/joy.fap", "xface/pride.fap",
                                  "crystal-ttvs/7_basic_emotion.fap", "crystal-ttvs/interpolation_emot.fap"};
    static const unsigned periods[] = {25, 10, 0, 50};
    size_t fi, j;
    (void)state;
    for (fi = 0; fi < 10; fi++) {
        fapfile_t f;
        pepfap_fap_frame_t *expect;
        load(names[fi], &f);
        expect = (pepfap_fap_frame_t *)calloc(f.count, sizeof *expect);
        for (j = 0; j < 4; j++) {
            fe_opts_t o;
            o.q = (unsigned)((4 * fi + j) * 3 % 32);
            o.period = periods[j];
            o.fit = FE_FIT_IFRAME;
            o.start_codes = (int)(j % 2);
            round_trip(f.frames, f.count, &o, j == 3 ? 1 : 0, names[fi], expect);
        }
        free(expect);
        fapfile_free(&f);
    }
    assert_true(hazard_skips <= 4); /* 40 cases */
}

/* Issue 10: "decode sets negative values of the unidirectional FAPs to 0 although the stream
 * carries them legally". 7_basic_emotion.fap from a foreign encoder (q 0, tables fitted to the
 * data): `pepfap decode` must write F41 = F42 = -161 in frame 2 and -241 in frame 3. */
static void decode_tool_writes_negative_unidirectional(void **state)
{
    fapfile_t f, got;
    fapfile_read_opts_t ro;
    pepfap_fap_frame_t *expect;
    fe_opts_t o = {0, 0, FE_FIT_PERIOD, 1};
    tw_t w;
    FILE *fo;
    char cmd[3000];
    const char *fba = "build/test_fba_foreign_dec_7.fba", *fap = "build/test_fba_foreign_dec_7.fap";
    int st;
    (void)state;
    load("crystal-ttvs/7_basic_emotion.fap", &f);
    expect = (pepfap_fap_frame_t *)calloc(f.count, sizeof *expect);
    tw_init(&w, 10000);
    (void)fe_encode(f.frames, f.count, &o, &w, expect);
    assert_int_equal(expect[2].value[40], -161);
    fo = fopen(fba, "wb");
    assert_non_null(fo);
    assert_int_equal(fwrite(w.buf, 1, tw_bytes(&w), fo), tw_bytes(&w));
    fclose(fo);
    snprintf(cmd, sizeof cmd, "%s decode %s -o %s 2>/dev/null", tool_path, fba, fap);
    st = system(cmd);
    assert_true(WIFEXITED(st) && WEXITSTATUS(st) == 0);
    fapfile_read_opts_default(&ro);
    ro.clamp = 0;
    ro.diag = NULL;
    assert_int_equal(fapfile_load(fap, &ro, &got), 0);
    assert_int_equal(got.count, 7);
    assert_true(pepfap_fap_is_set(&got.frames[2], 41));
    assert_int_equal(got.frames[2].value[40], -161);
    assert_int_equal(got.frames[2].value[41], -161);
    assert_int_equal(got.frames[3].value[40], -241);
    fapfile_free(&got);
    remove(fba);
    remove(fap);
    tw_free(&w);
    free(expect);
    fapfile_free(&f);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(iframe_only_tables_by_hand),
        cmocka_unit_test(joy_f12_is_4),
        cmocka_unit_test(iframe_only_tables_every_file),
        cmocka_unit_test(decode_tool_writes_negative_unidirectional),
    };
    const char *slash = strstr(argv[0], "/tests/");
    size_t len = slash ? (size_t)(slash - argv[0]) : 0;
    (void)argc;
    snprintf(tool_path, sizeof tool_path, "%.*s/pepfap", (int)len, len ? argv[0] : "build");
    return cmocka_run_group_tests(tests, NULL, NULL);
}
