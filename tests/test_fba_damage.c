/* SPDX-License-Identifier: Zlib */
/*
 * Damage that spreads (issue 10), the decoder items "a frame whose values cannot be legal is
 * dropped as damaged, never emitted clamped" and "an uncoded FAP never carries a damaged frame's
 * value into later frames" (branch dec 3bcf8c0; both failed on main 8870ed0).
 *
 * 1. Splice: two valid streams with different fap_quant joined at a plane start code. The
 *    decoder keeps the first stream's default ranges (computed once, spec 5.5), so the second
 *    stream's intra frames decode to values no legal stream can carry (issue: FAP 48 =
 *    9,723,150, legal +-316,200). No emitted value may exceed what the syntax can code:
 *    |value| <= 1860 x QP (range code 31 = 1860 / s levels of step QP x s, spec 5.5 / 8.5).
 * 2. One flipped bit in an intra-only stream without CRC (start codes on), every bit of one
 *    frame in turn: every emitted value stays legal, and every emitted frame after the damaged
 *    one equals the undamaged decode, coded and uncoded FAPs alike, except FAPs whose value in
 *    the undamaged decode came from the damaged frame itself (those are the damaged frame's to
 *    lose). Before the fix an uncoded FAP keeps the damaged frame's value in every later frame.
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
#include "fba_foreign.h" /* fd_decode(), te_spec_qp[] */
#include "pepfap.h"
#include "shared_data.h"

static void load(const char *rel, fapfile_t *f)
{
    char path[1200];
    fapfile_read_opts_t o;
    shared_fap_path(path, sizeof path, rel);
    fapfile_read_opts_default(&o);
    o.diag = NULL;
    assert_int_equal(fapfile_load(path, &o, f), 0);
}

typedef struct {
    uint8_t *bytes;
    size_t len;
    size_t *frame_end; /* byte offset after frame k's last complete byte */
} enc_t;

static void encode(const fapfile_t *f, unsigned q, unsigned profile, enc_t *e)
{
    static uint16_t work[1 << 18];
    pepfap_fba_config_t cfg;
    pepfap_fba_enc_t enc;
    size_t k, len, cap = f->count * PEPFAP_FBA_FRAME_BYTES_MAX + PEPFAP_FBA_END_BYTES_MAX;
    pepfap_fba_config_default(&cfg);
    cfg.fap_quant = (uint8_t)q;
    cfg.profile = (uint8_t)profile;
    cfg.flags = PEPFAP_FBA_START_CODES;
    e->bytes = (uint8_t *)malloc(cap);
    e->frame_end = (size_t *)calloc(f->count + 1, sizeof(size_t));
    e->len = 0;
    assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, work, pepfap_fba_enc_work_words(&cfg, NULL)), PEPFAP_OK);
    for (k = 0; k < f->count; k++) {
        assert_true(pepfap_fba_enc_frame(&enc, &f->frames[k], e->bytes + e->len, cap - e->len, &len) >= 0);
        e->len += len;
        e->frame_end[k] = e->len;
    }
    assert_true(pepfap_fba_enc_end(&enc, e->bytes + e->len, cap - e->len, &len) >= 0);
    e->len += len;
}

static void enc_free(enc_t *e)
{
    free(e->bytes);
    free(e->frame_end);
}

/* No emitted value beyond what any legal stream can carry. */
static void all_legal(const fd_result_t *r, const char *what)
{
    size_t k;
    unsigned n;
    for (k = 0; k < r->count; k++)
        for (n = 3; n <= 68; n++) {
            int32_t lim = 1860 * (int32_t)te_spec_qp[n], v = r->frames[k].value[n - 1];
            if (v > lim || v < -lim)
                fail_msg("%s: emitted frame %zu FAP %u = %d, beyond +-%d (nothing a legal stream carries)", what,
                         k, n, v, lim);
        }
}

static int same_coded(const pepfap_fap_frame_t *a, const pepfap_fap_frame_t *b)
{
    unsigned n;
    if (memcmp(a->mask, b->mask, sizeof a->mask) != 0)
        return 0;
    for (n = 3; n <= 68; n++)
        if (pepfap_fap_is_set(a, n) && a->value[n - 1] != b->value[n - 1])
            return 0;
    return 1;
}

/* Before the fix (main 8870ed0) joy.fap q 1 + 7_basic_emotion.fap q 2 emitted F10 = 7172 (legal
 * +-3720). */
static void splice_different_fap_quant(void **state)
{
    static const struct {
        const char *b;
        unsigned qb;
    } cases[] = {{"crystal-ttvs/7_basic_emotion.fap", 2}, {"crystal-ttvs/interpolation_emot.fap", 2},
                 {"xface/anger.fap", 31}, {"xface/anger.fap", 8}};
    static const unsigned profiles[] = {PEPFAP_FBA_INTRA_ONLY, PEPFAP_FBA_INTER};
    fapfile_t fa;
    size_t c, p, k;
    (void)state;
    load("xface/joy.fap", &fa);
    for (c = 0; c < sizeof cases / sizeof cases[0]; c++)
        for (p = 0; p < 2; p++) {
            fapfile_t fb;
            enc_t a, b;
            fd_result_t good, got;
            uint8_t *s;
            size_t len;
            char what[200];
            load(cases[c].b, &fb);
            encode(&fa, 1, profiles[p], &a);
            encode(&fb, cases[c].qb, profiles[p], &b);
            fd_decode(a.bytes, a.len, 0, 0, &good);
            assert_int_equal(good.count, fa.count);
            /* A without its end code (00 00 01 B1; its next_start_code stuffing stays and serves
             * B's first plane start code), then B without its object start code and the 0x7F
             * stuffing byte after it: 00 00 01 BB of B's first frame follows A's stuffing. */
            assert_memory_equal(a.bytes + a.len - 4, "\x00\x00\x01\xB1", 4);
            assert_memory_equal(b.bytes, "\x00\x00\x01\xBA\x7F\x00\x00\x01\xBB", 9);
            len = a.len - 4 + b.len - 5;
            s = (uint8_t *)malloc(len);
            memcpy(s, a.bytes, a.len - 4);
            memcpy(s + a.len - 4, b.bytes + 5, b.len - 5);
            fd_decode(s, len, 0, 0, &got);
            snprintf(what, sizeof what, "joy.fap q 1 + %s q %u spliced, %s", cases[c].b, cases[c].qb,
                     p ? "inter" : "intra-only");
            all_legal(&got, what);
            /* A's frames come out as they did alone */
            assert_true(got.count >= fa.count);
            for (k = 0; k < fa.count; k++)
                assert_memory_equal(got.frames[k].value, good.frames[k].value, sizeof good.frames[k].value);
            fd_free(&good);
            fd_free(&got);
            free(s);
            enc_free(&a);
            enc_free(&b);
            fapfile_free(&fb);
        }
    fapfile_free(&fa);
}

static void one_flipped_bit_intra_only(void **state)
{
    static const char *names[] = {"xface/joy.fap", "xface/hate.fap"};
    size_t fi;
    unsigned flips = 0, spread_checked = 0;
    (void)state;
    for (fi = 0; fi < 2; fi++) {
        fapfile_t f;
        enc_t e;
        fd_result_t good;
        size_t d = 20, bit, k, j;
        uint8_t *s;
        int32_t(*origin)[68];
        load(names[fi], &f);
        encode(&f, 1, PEPFAP_FBA_INTRA_ONLY, &e);
        fd_decode(e.bytes, e.len, 0, 0, &good);
        assert_int_equal(good.count, f.count);
        /* origin[k][i]: the frame whose coded value FAP i+1 shows in frame k (-1: none) */
        origin = (int32_t(*)[68])malloc(f.count * sizeof *origin);
        for (k = 0; k < f.count; k++)
            for (j = 2; j < 68; j++)
                origin[k][j] = pepfap_fap_is_set(&good.frames[k], (unsigned)j + 1) ? (int32_t)k
                               : k ? origin[k - 1][j] : -1;
        s = (uint8_t *)malloc(e.len);
        /* every bit of frame d after its plane start code */
        for (bit = (e.frame_end[d - 1] + 5) * 8; bit < e.frame_end[d] * 8; bit++) {
            fd_result_t got;
            char what[200];
            memcpy(s, e.bytes, e.len);
            s[bit / 8] ^= (uint8_t)(0x80u >> (bit % 8));
            fd_decode(s, e.len, 0, 0, &got);
            snprintf(what, sizeof what, "%s, bit %zu of frame %zu flipped", names[fi],
                     bit - (e.frame_end[d - 1] + 5) * 8, d);
            all_legal(&got, what);
            /* match every emitted frame after the damage to a good frame j > d */
            for (k = 0, j = 0; k < got.count; k++) {
                size_t m = j;
                unsigned n;
                while (m < good.count && !same_coded(&good.frames[m], &got.frames[k]))
                    m++;
                if (m == good.count)
                    continue; /* the damaged frame itself */
                j = m + 1;
                if (m <= d)
                    continue;
                spread_checked++;
                for (n = 3; n <= 68; n++) {
                    if (origin[m][n - 1] == (int32_t)d)
                        continue;
                    if (got.frames[k].value[n - 1] != good.frames[m].value[n - 1])
                        fail_msg("%s: frame %zu, FAP %u (not coded there) = %d, undamaged %d: the damaged "
                                 "frame's value carried on",
                                 what, m, n, got.frames[k].value[n - 1], good.frames[m].value[n - 1]);
                }
            }
            flips++;
            fd_free(&got);
        }
        free(s);
        free(origin);
        fd_free(&good);
        enc_free(&e);
        fapfile_free(&f);
    }
    assert_true(flips > 500);
    assert_true(spread_checked > 10000);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(splice_different_fap_quant),
        cmocka_unit_test(one_flipped_bit_intra_only),
    };
    (void)fe_encode; /* the foreign encoder half of fba_foreign.h serves the other tests */
    (void)fd_expect_exact;
    (void)tw_init;
    (void)tw_free;
    (void)tw_bytes;
    return cmocka_run_group_tests(tests, NULL, NULL);
}
