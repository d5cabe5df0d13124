/* SPDX-License-Identifier: Zlib */
/*
 * Issue 10, decoder side: every legal stream is read as the reference decoder reads it, and
 * nothing else is emitted (SPEC.md 11.1, 11.6).
 *   - inter reconstruction = previous + dequant(q), never clamped to the intra range;
 *   - negative values of unidirectional FAPs pass through;
 *   - a frame with a value no legal stream carries (|v| > 1860 x QP) is dropped, never emitted
 *     clamped, and the held values stay those of the last accepted frame;
 *   - a misread frame (one flipped bit, no CRC) never leaves its values held in later frames;
 *   - `pepfap decode` flags every held FAP in every record and guards Xface's lip fill.
 * Streams come from the independent test writer (fba_testenc.h) or the library encoder; the
 * expected values are derived by hand: level x QP x fap_quant (QP from spec section 2).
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

#include "fba_testenc.h"
#include "pepfap.h"

static uint16_t models[PEPFAP_FBADEC_MODEL_WORDS_MAX];
static uint8_t dbuf[4096];
static pepfap_fba_dec_t dec;
static char tool_path[1024];

#define MAXF 64
typedef struct {
    int n, results[MAXF * 2], nres;
    pepfap_fap_frame_t f[MAXF];
} run_t;
static run_t run;

static void decode_all(const uint8_t *data, size_t len, uint8_t flags)
{
    pepfap_fba_dec_config_t cfg = {dbuf, sizeof dbuf, (uint8_t)(flags | PEPFAP_FBADEC_NO_LR), models,
                                   PEPFAP_FBADEC_MODEL_WORDS_MAX};
    size_t used;
    int i, ends = 0;
    memset(&run, 0, sizeof run);
    assert_int_equal(pepfap_fba_dec_init(&dec, &cfg), PEPFAP_OK);
    assert_int_equal(pepfap_fba_dec_feed(&dec, data, len, &used), PEPFAP_OK);
    assert_int_equal(used, len);
    assert_int_equal(pepfap_fba_dec_finish(&dec), PEPFAP_OK);
    for (i = 0; i < 4 * MAXF; i++) {
        pepfap_fap_frame_t f;
        pepfap_err_t r = pepfap_fba_dec_poll(&dec, &f, NULL);
        if (r == PEPFAP_END) {
            if (++ends == 2)
                return;
            continue;
        }
        ends = 0;
        if (run.nres < MAXF * 2)
            run.results[run.nres++] = r;
        if (r == PEPFAP_FRAME && run.n < MAXF)
            run.f[run.n++] = f;
    }
    fail_msg("no end");
}

static tw_t W;
static tst_t ST;
static tfr_t F;

static void begin(void)
{
    tw_init(&W, 8192);
    tst_init(&ST);
    tfr_clear(&F);
    tw_putn(&W, 0x1BA, 32);
}

/* A frame behind next_start_code stuffing and a plane start code (tw_start_code writes both),
 * so that the decoder can resync after a dropped one. */
static void frame_sc(int intra)
{
    tw_start_code(&W, 0x1BB);
    tw_frame(&W, &ST, &F, intra);
}

static void end(void)
{
    tw_start_code(&W, 0x1B1);
}

static void done(void)
{
    tst_free(&ST);
    tw_free(&W);
}

/* FAP 3 (QP 4) with an intra table of +-60 levels (code 1) that spans only its intra value;
 * inter differences of +60 levels (default inter range 360) climb to 6 x 240 = 1440: the
 * reference decoder's values, not clamped to the intra 240. */
static void inter_values_are_not_clamped(void **state)
{
    int k;
    (void)state;
    begin();
    F.mask[0] = 0x04;
    F.tflags[0] = F.tflags[1] = 1;
    F.tv[0][2] = 1;
    F.tv[1][2] = 1;
    F.level[2] = 60;
    frame_sc(1);
    for (k = 0; k < 5; k++) {
        F.level[2] = 60;
        frame_sc(0);
    }
    end();
    decode_all(W.buf, tw_bytes(&W), 0);
    assert_int_equal(run.n, 6);
    for (k = 0; k < 6; k++)
        assert_int_equal(run.f[k].value[2], 240 * (k + 1));
    assert_int_equal(pepfap_fba_dec_stats(&dec)->clamped, 0);
    assert_int_equal(pepfap_fba_dec_stats(&dec)->errors, 0);
    done();
}

/* FAP 3 open_jaw is unidirectional; an intra min table of code 1 lets a stream code -10 levels:
 * -40 comes out as it is (the reference decoder does not clamp it to 0). */
static void negative_unidirectional_values_pass_through(void **state)
{
    (void)state;
    begin();
    F.mask[0] = 0x04;
    F.tflags[1] = 1;
    F.tv[1][2] = 1;
    F.level[2] = -10;
    frame_sc(1);
    end();
    decode_all(W.buf, tw_bytes(&W), 0);
    assert_int_equal(run.n, 1);
    assert_int_equal(run.f[0].value[2], -40);
    done();
}

/* (a) A splice: frame 1 at fap_quant 1 (default ranges: FAP 19 1080 levels), frame 2 intra at
 * fap_quant 31 without tables keeps those levels, so level 100 means 3100 > 1860 x QP(19) = 1860:
 * dropped (PEPFAP_ERR_VALUE), not emitted; frame 3 (fap_quant 1, FAP 3 only) shows FAP 19 still
 * at frame 1's -500. (b) Inter differences of +305 levels from 1000 reach 1915 > 1860: that
 * frame is dropped, the decoder resyncs at the next intra frame. (The test writer does not
 * avoid the false stuffing of spec 14.6; +300 happens to trip it in the look-ahead.) */
static void impossible_values_are_dropped_never_clamped(void **state)
{
    (void)state;
    begin();
    F.mask[0] = 0x04;
    F.mask[2] = 0x04; /* FAP 3, 19 */
    F.level[2] = 100;
    F.level[18] = -500;
    frame_sc(1);
    F.fq = 31;
    F.level[18] = 100;
    frame_sc(1);
    tfr_clear(&F);
    F.mask[0] = 0x04; /* FAP 3 only */
    F.level[2] = 50;
    frame_sc(1);
    end();
    decode_all(W.buf, tw_bytes(&W), 0);
    assert_int_equal(run.n, 2);
    assert_int_equal(run.nres, 3);
    assert_int_equal(run.results[1], PEPFAP_ERR_VALUE);
    assert_int_equal(run.f[0].value[18], -500);
    assert_int_equal(run.f[1].value[2], 200);
    assert_int_equal(run.f[1].value[18], -500); /* held from frame 1, not 3100, not 1860 */
    assert_false(pepfap_fap_is_set(&run.f[1], 19));
    done();

    begin();
    F.mask[2] = 0x04; /* FAP 19, QP 1: legal +-1860 */
    F.level[18] = 1000;
    frame_sc(1);
    F.level[18] = 305;
    frame_sc(0); /* 1305 */
    frame_sc(0); /* 1610 */
    frame_sc(0); /* 1915: impossible */
    frame_sc(0); /* an inter frame after the drop: skipped by the resync */
    F.level[18] = 7;
    frame_sc(1);
    end();
    decode_all(W.buf, tw_bytes(&W), 0);
    assert_int_equal(run.n, 4);
    assert_int_equal(run.results[3], PEPFAP_ERR_VALUE);
    assert_int_equal(run.f[2].value[18], 1610);
    assert_int_equal(run.f[3].value[18], 7);
    done();
}

/* An intra-only stream with plane start codes and no CRC, every bit of its third frame flipped
 * in turn: whatever the decoder makes of the damaged frame, every frame emitted after it shows
 * the FAPs it does not code exactly as the undamaged stream does (the damaged frame's values are
 * never held), and no emitted value is one a legal stream cannot carry. Frames code FAPs 3..12
 * and 19 (values by frame), the fifth frame only FAP 3: its other FAPs are held from the fourth. */
static void a_misread_frame_is_never_held(void **state)
{
    static uint8_t clean[2048], bad[2048];
    pepfap_fba_config_t cfg;
    pepfap_fba_enc_t enc;
    pepfap_fap_frame_t src[5], ref[5];
    size_t len = 0, n, start3 = 0, end3 = 0, bit;
    unsigned k, m;
    unsigned long emitted_after = 0;
    (void)state;
    pepfap_fba_config_default(&cfg);
    cfg.profile = PEPFAP_FBA_INTRA_ONLY;
    cfg.fap_quant = 1;
    assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, NULL, 0), PEPFAP_OK);
    for (k = 0; k < 5; k++) {
        pepfap_fap_clear(&src[k]);
        if (k == 4) {
            pepfap_fap_set(&src[k], 3, 120);
        } else {
            for (m = 3; m <= 12; m++)
                pepfap_fap_set(&src[k], m, (int32_t)(10 * (k + 1) + m) * (m == 3 ? 4 : 2));
            pepfap_fap_set(&src[k], 19, (int32_t)(k * 100) - 150);
        }
        if (k == 2)
            start3 = len;
        assert_int_equal(pepfap_fba_enc_frame(&enc, &src[k], clean + len, sizeof clean - len, &n), PEPFAP_OK);
        len += n;
        if (k == 2)
            end3 = len;
    }
    assert_int_equal(pepfap_fba_enc_end(&enc, clean + len, sizeof clean - len, &n), PEPFAP_OK);
    len += n;
    decode_all(clean, len, 0);
    assert_int_equal(run.n, 5);
    memcpy(ref, run.f, sizeof ref);
    /* frame 3's bytes: from its start code (the encoder's output of that call) on */
    for (bit = (start3 + 4u) * 8u; bit < end3 * 8u; bit++) {
        int i;
        memcpy(bad, clean, len);
        bad[bit / 8u] ^= (uint8_t)(0x80u >> (bit % 8u));
        decode_all(bad, len, 0);
        for (i = 0; i < run.n; i++) {
            for (m = 3; m <= PEPFAP_NUM_FAPS; m++) {
                pepfap_fap_info_t info;
                assert_int_equal(pepfap_fap_info(m, &info), PEPFAP_OK);
                assert_true(run.f[i].value[m - 1] <= 1860 * (int32_t)info.qp &&
                            run.f[i].value[m - 1] >= -1860 * (int32_t)info.qp);
            }
        }
        /* the frame coding only FAP 3 is the undamaged frame 5 whenever it was emitted last */
        if (run.n >= 1 && pepfap_fap_is_set(&run.f[run.n - 1], 3) && !pepfap_fap_is_set(&run.f[run.n - 1], 4) &&
            run.f[run.n - 1].value[2] == 120) {
            const pepfap_fap_frame_t *g = &run.f[run.n - 1];
            emitted_after++;
            for (m = 4; m <= PEPFAP_NUM_FAPS; m++) {
                /* held values: those of the undamaged decode (frame 4's, the intra frame after the
                 * damaged one), never one the damaged frame left behind */
                int32_t v = g->value[m - 1];
                if (v != ref[4].value[m - 1])
                    fail_msg("bit %zu: FAP %u = %ld held, undamaged %ld", bit, m, (long)v, (long)ref[4].value[m - 1]);
            }
        }
    }
    assert_int_equal(emitted_after, (end3 - start3 - 4u) * 8u); /* the last frame always comes through */
}

/* `pepfap decode`: frame 0 codes F3 = 400 and F4 = 10, frames 1-2 only F4 = 10 (the jaw
 * case): the decoder holds F3 = 400, so the file flags F3 = 400 in frames 1 and 2 (Xface would
 * show an unflagged F3 as 0). F51 (outer partner of F4) is never coded: Xface would show it as
 * 10, so it is written as 1, flagged. */
static void decode_writes_the_held_face(void **state)
{
    static uint8_t s[2048];
    pepfap_fba_config_t cfg;
    pepfap_fba_enc_t enc;
    pepfap_fap_frame_t f;
    size_t len = 0, n;
    unsigned k;
    FILE *fo;
    char cmd[4096], line[1024];
    int st, lineno = 0, ok_rec = 0;
    const char *fba = "build/test_fba_legal.fba", *fap = "build/test_fba_legal.fap";
    (void)state;
    pepfap_fba_config_default(&cfg);
    cfg.profile = PEPFAP_FBA_INTRA_ONLY;
    assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, NULL, 0), PEPFAP_OK);
    for (k = 0; k < 3; k++) {
        pepfap_fap_clear(&f);
        if (k == 0)
            pepfap_fap_set(&f, 3, 400);
        pepfap_fap_set(&f, 4, 10);
        assert_int_equal(pepfap_fba_enc_frame(&enc, &f, s + len, sizeof s - len, &n), PEPFAP_OK);
        len += n;
    }
    assert_int_equal(pepfap_fba_enc_end(&enc, s + len, sizeof s - len, &n), PEPFAP_OK);
    len += n;
    fo = fopen(fba, "wb");
    assert_non_null(fo);
    assert_int_equal(fwrite(s, 1, len, fo), len);
    fclose(fo);
    snprintf(cmd, sizeof cmd, "%s decode %s -o %s --quiet 2>/dev/null", tool_path, fba, fap);
    st = system(cmd);
    assert_true(WIFEXITED(st) && WEXITSTATUS(st) == 0);
    fo = fopen(fap, "r");
    assert_non_null(fo);
    while (fgets(line, sizeof line, fo)) {
        lineno++;
        if (lineno >= 2 && lineno % 2 == 0) { /* mask line: F3, F4, F51 flagged, nothing else */
            char want[200];
            size_t i;
            for (i = 0; i < 68; i++) {
                want[2 * i] = (i == 2 || i == 3 || i == 50) ? '1' : '0';
                want[2 * i + 1] = i < 67 ? ' ' : '\n';
            }
            want[136] = '\0';
            assert_string_equal(line, want);
        } else if (lineno >= 3) { /* value line: frame, F3, F4, F51 */
            char want[64];
            snprintf(want, sizeof want, "%d 400 10 1\n", lineno / 2 - 1);
            assert_string_equal(line, want);
            ok_rec++;
        }
    }
    fclose(fo);
    assert_int_equal(ok_rec, 3);
    /* --no-lip-guard: F51 stays unflagged 0 */
    snprintf(cmd, sizeof cmd, "%s decode %s --no-lip-guard 2>/dev/null | sed -n 3p", tool_path, fba);
    fo = popen(cmd, "r");
    assert_non_null(fo);
    assert_non_null(fgets(line, sizeof line, fo));
    pclose(fo);
    assert_string_equal(line, "0 400 10\n");
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(inter_values_are_not_clamped),
        cmocka_unit_test(negative_unidirectional_values_pass_through),
        cmocka_unit_test(impossible_values_are_dropped_never_clamped),
        cmocka_unit_test(a_misread_frame_is_never_held),
        cmocka_unit_test(decode_writes_the_held_face),
    };
    const char *slash = strstr(argv[0], "/tests/");
    size_t len = slash ? (size_t)(slash - argv[0]) : 0;
    (void)argc;
    snprintf(tool_path, sizeof tool_path, "%.*s/pepfap", (int)len, len ? argv[0] : "build");
    return cmocka_run_group_tests(tests, NULL, NULL);
}
