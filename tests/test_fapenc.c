/* SPDX-License-Identifier: Zlib */
/* Host encoding of .fap files (tools/pepfap/fapenc.c, src/fba_fit.c; SPEC.md 4.3, 12.1): the
 * decoded stream shows, in every frame, the face the source file means (Xface: a FAP unflagged in
 * a frame is 0 there; --hold: the previous value), within half a quantiser step, for every value
 * the syntax can code; fitted ranges are exactly the hand-derived ones; no mask change forces an
 * intra frame. Decoded by pepfap_fba_dec (the C decoder); tests/golden/fba_ref.py checks the same
 * streams from the spec alone (make test-fba-ref). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "fapenc.h"
#include "fapfile.h"
#include "fbaio.h"
#include "pepfap.h"
#include "shared_data.h"

static uint8_t stream[1u << 20];
static size_t stream_len;
static pepfap_fap_frame_t decoded[4096];
static size_t ndecoded;
static uint8_t decoded_intra[4096];

static int to_mem(void *ctx, const uint8_t *data, size_t len)
{
    (void)ctx;
    if (stream_len + len > sizeof stream)
        return -1;
    memcpy(stream + stream_len, data, len);
    stream_len += len;
    return 0;
}

static uint8_t decode_flags; /* PEPFAP_FBADEC_NO_LR: the coded FAPs only, no left/right copy */

static void decode_stream(void)
{
    static fbaio_t io; /* the host library's decoder loop (host/fbaio.h) */
    pepfap_fap_frame_t f;
    pepfap_fba_dec_info_t info;
    pepfap_err_t r;
    ndecoded = 0;
    assert_int_equal(fbaio_init(&io, decode_flags, 8192), 0);
    fbaio_push(&io, stream, stream_len);
    fbaio_finish(&io);
    while ((r = fbaio_next(&io, &f, &info)) != PEPFAP_NEED_INPUT) {
        if (r < 0)
            print_message("decoder: %d after %lu frames\n", (int)r, (unsigned long)ndecoded);
        assert_true(r >= 0); /* no frame is dropped */
        if (r == PEPFAP_FRAME && ndecoded < sizeof decoded / sizeof decoded[0]) {
            decoded_intra[ndecoded] = info.is_intra;
            decoded[ndecoded++] = f;
        }
    }
    fbaio_free(&io);
}

/* MPEG-4 left/right interpolation ([DEC]'s interpolateLR) on decoded frames: where exactly one
 * side of a pair is masked, the other side shows its value. persist 1: the copy stays in the
 * decoder's state (a later frame that masks neither side shows it); 0: output post-processing
 * only (a later frame shows the decoder's own held value). The encoder must be right for both. */
static const unsigned lr_pairs_left[23] = {6, 8, 10, 12, 19, 21, 23, 25, 27, 29, 31, 33, 35, 37, 39, 41,
                                           53, 55, 57, 59, 61, 65, 67};
static void lr_show(pepfap_fap_frame_t *fr, size_t n, int persist)
{
    size_t k;
    unsigned p;
    for (k = 0; k < n; k++)
        for (p = 0; p < 23; p++) {
            unsigned l = lr_pairs_left[p], r = l + 1;
            int hl = pepfap_fap_is_set(&fr[k], l) != 0, hr = pepfap_fap_is_set(&fr[k], r) != 0;
            if (hl && !hr)
                fr[k].value[r - 1] = fr[k].value[l - 1];
            else if (hr && !hl)
                fr[k].value[l - 1] = fr[k].value[r - 1];
            else if (!hl && !hr && persist && k > 0) {
                fr[k].value[l - 1] = fr[k - 1].value[l - 1];
                fr[k].value[r - 1] = fr[k - 1].value[r - 1];
            }
        }
}

static int32_t step_of(unsigned n, unsigned q)
{
    pepfap_fap_info_t info;
    assert_int_equal(pepfap_fap_info(n, &info), PEPFAP_OK);
    return (int32_t)info.qp * (int32_t)q;
}

/* |decoded - meant| <= step / 2 (0 for fap_quant 0) for every FAP 3..68 of every frame, except
 * values the syntax cannot code (beyond 1860 / s levels), which are counted. */
static pepfap_fap_frame_t shown[4096];

static unsigned long check_frames(const pepfap_fap_frame_t *meant, size_t count, unsigned q);
/* check_frames() for a stream that starts later in the file: its frame 0 is meant[0]. */
static unsigned long check_frames_from(const pepfap_fap_frame_t *meant, size_t count, unsigned q)
{
    return check_frames(meant, count, q);
}

static unsigned long check_frames(const pepfap_fap_frame_t *meant, size_t count, unsigned q)
{
    size_t k;
    unsigned n;
    unsigned long beyond = 0;
    int persist;
    assert_true(ndecoded >= count);
    for (persist = 0; persist < 2; persist++) {
    memcpy(shown, decoded, ndecoded * sizeof shown[0]);
    lr_show(shown, ndecoded, persist);
    beyond = 0;
    for (k = 0; k < count; k++)
        for (n = 3; n <= 68; n++) {
            int32_t step = step_of(n, q), unit = step ? step : 1;
            int64_t v = meant[k].value[n - 1], e = (int64_t)shown[k].value[n - 1] - v;
            int64_t lim = (int64_t)(1860 / (q ? q : 1)) * unit;
            if (v > lim || v < -lim) {
                beyond++;
                continue;
            }
            if (e < 0)
                e = -e;
            if (2 * e > step) {
                print_message("frame %lu FAP %u: meant %ld, shown %ld (step %ld, persist %d)\n",
                              (unsigned long)k, n, (long)v, (long)shown[k].value[n - 1], (long)step, persist);
                fail();
            }
        }
    }
    return beyond;
}

/* One of the shared .fap files (data/fap/), read as the tests below need it: values as written
 * (no clamping), no diagnostics. */
static void load_shared(const char *rel, fapfile_t *file)
{
    fapfile_read_opts_t ro;
    char path[512];
    shared_fap_path(path, sizeof path, rel);
    fapfile_read_opts_default(&ro);
    ro.diag = NULL;
    ro.clamp = 0;
    assert_int_equal(fapfile_load(path, &ro, file), 0);
}

static void encode_text(const char *text, int hold, const fapenc_opts_t *o, fapfile_t *file,
                        fapenc_stats_t *st)
{
    fapfile_read_opts_t ro;
    char err[128];
    FILE *in = fmemopen((void *)text, strlen(text), "r");
    assert_non_null(in);
    fapfile_read_opts_default(&ro);
    ro.diag = NULL;
    ro.clamp = 0;
    ro.unflagged = hold ? FAPFILE_UNFLAGGED_HOLD : FAPFILE_UNFLAGGED_ZERO;
    assert_int_equal(fapfile_read(in, &ro, file), 0);
    fclose(in);
    stream_len = 0;
    assert_int_equal(fapenc_encode(file->frames, file->count, o, to_mem, NULL, st, err, sizeof err), 0);
    decode_stream();
}

/* A receiver that joins at a plane start code before an intra frame (the object start code, then
 * the stream from there) must show the file's meaning from that frame on, as one that saw it all:
 * every such join point of the stream in stream[] is tried. */
static void late_joiners_see_the_same(const pepfap_fap_frame_t *meant, size_t count, unsigned q)
{
    static uint8_t whole[sizeof stream];
    size_t whole_len = stream_len, i, joins = 0;
    memcpy(whole, stream, whole_len);
    for (i = 4; i + 4 < whole_len; i++) {
        size_t skip;
        if (!(whole[i] == 0 && whole[i + 1] == 0 && whole[i + 2] == 1 && whole[i + 3] == 0xBB &&
              (whole[i + 4] & 0x80u)))
            continue;
        stream[0] = 0;
        stream[1] = 0;
        stream[2] = 1;
        stream[3] = 0xBA;
        stream[4] = 0x7F; /* next_start_code, as after every object start code (SPEC.md 2) */
        memcpy(stream + 5, whole + i, whole_len - i);
        stream_len = 5 + whole_len - i;
        decode_stream();
        assert_true(ndecoded <= count);
        skip = count - ndecoded; /* the frames before the join point */
        (void)check_frames_from(meant + skip, ndecoded, q);
        joins++;
    }
    assert_true(joins >= 1);
    memcpy(stream, whole, whole_len);
    stream_len = whole_len;
}

/* The case: frame 0 flags F3 = 400 and F4 = 10, frames 1-2 flag only F4 = 10. Xface plays
 * the jaw closed in frames 1-2 (F3 = 0 there); the stream must say so, not hold 400. With --hold
 * the file means F3 = 400 in frames 1-2. Checked by hand: step of F3 at fap_quant 1 is 4, of F4 2;
 * 400 and 10 are multiples, so they decode exactly. */
static void unflagged_means_zero_and_hold_means_hold(void **state)
{
    static const char text[] =
        "2.1 jaw 25 3\n"
        "0 0 1 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n"
        "0 400 10\n"
        "0 0 0 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n"
        "1 10\n"
        "0 0 0 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n"
        "2 10\n";
    fapenc_opts_t o;
    fapenc_stats_t st;
    fapfile_t file;
    unsigned sc, k;
    (void)state;
    for (sc = 0; sc < 2; sc++) {
        fapenc_opts_default(&o);
        o.cfg.flags = sc ? PEPFAP_FBA_START_CODES : 0u;
        encode_text(text, 0, &o, &file, &st);
        assert_int_equal(ndecoded, 3);
        assert_int_equal(st.intra, 1); /* one intra period: the mask did not change it */
        for (k = 0; k < 3; k++) {
            assert_int_equal(decoded[k].value[2], k == 0 ? 400 : 0);
            assert_int_equal(decoded[k].value[3], 10);
        }
        fapfile_free(&file);
        o.unflagged_zero = 0;
        encode_text(text, 1, &o, &file, &st);
        assert_int_equal(ndecoded, 3);
        for (k = 0; k < 3; k++) {
            assert_int_equal(decoded[k].value[2], 400);
            assert_int_equal(decoded[k].value[3], 10);
        }
        fapfile_free(&file);
    }
}

/* A FAP flagged in the first intra period only: in the next period Xface shows it as 0, so the
 * stream codes an explicit 0 there (the decoder would hold 300 otherwise). Intra period 2. */
static void a_value_left_behind_is_coded_as_zero(void **state)
{
    static const char text[] =
        "2.1 left 25 4\n"
        "0 0 1 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n"
        "0 300 10\n"
        "0 0 1 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n"
        "1 300 12\n"
        "0 0 0 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n"
        "2 14\n"
        "0 0 0 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n"
        "3 16\n";
    fapenc_opts_t o;
    fapenc_stats_t st;
    fapfile_t file;
    (void)state;
    fapenc_opts_default(&o);
    o.cfg.intra_period = 2;
    o.cfg.flags = 0;
    encode_text(text, 0, &o, &file, &st);
    assert_int_equal(ndecoded, 4);
    assert_int_equal(decoded[1].value[2], 300);
    assert_int_equal(decoded[2].value[2], 0);
    assert_int_equal(decoded[3].value[2], 0);
    assert_int_equal(decoded[3].value[3], 16);
    assert_true(pepfap_fap_is_set(&decoded[2], 3)); /* coded, not held */
    assert_int_equal(st.explicit_zero_faps, 1);
    assert_int_equal(st.intra, 2);
    fapfile_free(&file);
}

/* The quantiser's ties (fapenc.c choose_ties(), SPEC.md 4.3): F3 (step 4 at fap_quant 1) means 8,
 * 14, 8, 14, ...: 14 lies exactly half-way between 12 and 16, and either decodes within half a
 * step. The library's quantiser alone (spec 8.3: 1.5 steps round to 2) codes 8, 16, 8, 16; the
 * planner takes the multiple nearer the previous value: 8, 12, 8, 12, smaller differences. F4 (a
 * lip FAP, step 2) means 1, half-way between 0 and 2: the quantiser gives 0 (exactly half a step
 * rounds to 0), the planner never 0 there, which Xface would fill from its partner F51 (spec A.6). */
static void a_value_half_way_is_decoded_near_the_previous_one(void **state)
{
    static const char text[] =
        "2.1 ties 25 6\n"
        "0 0 1 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n"
        "0 8 1\n"
        "0 0 1 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n"
        "1 14 1\n"
        "0 0 1 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n"
        "2 8 1\n"
        "0 0 1 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n"
        "3 14 1\n"
        "0 0 1 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n"
        "4 8 1\n"
        "0 0 1 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n"
        "5 14 1\n";
    fapenc_opts_t o;
    fapenc_stats_t st;
    fapfile_t file;
    size_t k;
    (void)state;
    fapenc_opts_default(&o);
    o.cfg.flags = 0;
    encode_text(text, 0, &o, &file, &st);
    assert_int_equal(ndecoded, 6);
    for (k = 0; k < 6; k++) {
        assert_int_equal(decoded[k].value[2], k % 2 ? 12 : 8);
        assert_int_equal(decoded[k].value[3], 2);
    }
    assert_int_equal(check_frames(file.frames, file.count, 1), 0);
    assert_int_equal(st.ties, 3); /* F3's three 14s; F4's 1 has one candidate only */
    fapfile_free(&file);
}

/* pepfap_fba_fit_ranges() against a hand derivation: FAP 3 (step 4 at fap_quant 1) = 250, 262, 262.
 * Intra: every value within 66 levels (262 / 4 = 65.5, up): code 2 (120 levels), min code 0.
 * Closed loop: 250 -> level 63 (252); 262 - 252 = 10 -> 3 (264); 262 - 264 = -2 -> 0 (half a step
 * goes to 0). Inter differences 3 and 0: max code 1, min code 0. Last reconstruction 264 (the
 * golden stream inter2 decodes to 252, 264, 264). FAP 19 unmasked: all codes 0. */
static void fitted_ranges_match_a_hand_derivation(void **state)
{
    pepfap_fap_frame_t f[3];
    pepfap_fba_ranges_t r;
    uint32_t clamped = 99;
    int32_t last[PEPFAP_NUM_FAPS] = {0};
    unsigned k;
    (void)state;
    for (k = 0; k < 3; k++) {
        pepfap_fap_clear(&f[k]);
        pepfap_fap_set(&f[k], 3, k == 0 ? 250 : 262);
        f[k].value[18] = 5000; /* FAP 19, not in the mask below: ignored */
    }
    assert_int_equal(pepfap_fba_fit_ranges(f, 3, f[0].mask, 1, &r, &clamped, last), PEPFAP_OK);
    assert_int_equal(r.intra_max[2], 2);
    assert_int_equal(r.intra_min[2], 0);
    assert_int_equal(r.inter_max[2], 1);
    assert_int_equal(r.inter_min[2], 0);
    assert_int_equal(r.intra_max[18], 0);
    assert_int_equal(clamped, 0);
    assert_int_equal(last[2], 264);
    /* beyond the syntax: 1860 levels x 4 = 7440 is the most FAP 3 can carry at fap_quant 1 */
    f[1].value[2] = 7440;
    f[2].value[2] = 7443;
    assert_int_equal(pepfap_fba_fit_ranges(f, 3, f[0].mask, 1, &r, &clamped, NULL), PEPFAP_OK);
    assert_int_equal(r.intra_max[2], 31);
    assert_int_equal(clamped, 1);
    assert_int_equal(pepfap_fba_fit_ranges(f, 0, f[0].mask, 1, &r, NULL, NULL), PEPFAP_ERR_ARG);
}

/* Left/right pairs: F6 = F7 in every frame (stretch_l / r_cornerlip): coded by F6 alone, the
 * decoder's left/right copy shows F7. F8 moves while F9 stays 0: a decoder that copies a pair
 * with only one side masked would show F9 = F8, so F9 is coded too (as 0). Without lr both F6
 * and F7 are coded. Hand-made values, multiples of the steps (QP 2 x fap_quant 1). */
static void left_right_pairs(void **state)
{
    static const char text[] =
        "2.1 lr 25 3\n"
        "0 0 0 0 0 1 1 1 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n"
        "0 40 40 10 0\n"
        "0 0 0 0 0 1 1 1 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n"
        "1 60 60 20 0\n"
        "0 0 0 0 0 1 1 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n"
        "2 80 80 30\n";
    fapenc_opts_t o;
    fapenc_stats_t st;
    fapfile_t file;
    unsigned lr, k;
    (void)state;
    for (lr = 0; lr < 2; lr++) {
        fapenc_opts_default(&o);
        o.cfg.flags = 0;
        o.lr = (int)lr;
        encode_text(text, 0, &o, &file, &st);
        assert_int_equal(ndecoded, 3);
        assert_int_equal(st.lr_filled, lr);
        for (k = 0; k < 3; k++) {
            assert_true(pepfap_fap_is_set(&decoded[k], 6));
            /* F7: coded (lr off), or filled from F6 by the decoder's left/right interpolation */
            assert_true(pepfap_fap_is_set(&decoded[k], 7));
            assert_int_equal(decoded[k].value[6], decoded[k].value[5]);
            assert_true(pepfap_fap_is_set(&decoded[k], 8));
            assert_true(pepfap_fap_is_set(&decoded[k], 9));
            assert_int_equal(decoded[k].value[5], 40 + 20 * (int)k);
            assert_int_equal(decoded[k].value[8], 0);
        }
        assert_int_equal(check_frames(file.frames, file.count, 1), 0);
        fapfile_free(&file);
    }
}

/* A pair that settles and stays (F31 = F32, raise_l / r_i_eyebrow, QP 2: 20, 40, 60, then 60):
 * intra frames every 3 frames. Period 0 codes F31 alone (the copy shows F32). A decoder that
 * keeps the copy out of its state still holds F32 = 0 after it, so period 1 must code the pair
 * again, and codes it by F32 (F31 already holds 60 there): after that every decoder holds 60 on
 * both sides, and period 2 codes neither. Decoded without the copy (PEPFAP_FBADEC_NO_LR) to see
 * what is coded, then shown under both readings of the copy by hand (lr_show). Values are
 * multiples of the step: exact. With lr_state (decoders that keep the copy) the pair is coded in
 * period 0 only. */
static void a_settled_pair_is_coded_by_the_side_that_needs_it(void **state)
{
    static const char mask_line[] =
        "0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 1 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 "
        "0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n";
    static const int v[9] = {20, 40, 60, 60, 60, 60, 60, 60, 60};
    char text[2048];
    size_t len;
    fapenc_opts_t o;
    fapenc_stats_t st;
    fapfile_t file;
    unsigned k, persist;
    (void)state;
    len = (size_t)snprintf(text, sizeof text, "2.1 settle 25 9\n");
    for (k = 0; k < 9; k++)
        len += (size_t)snprintf(text + len, sizeof text - len, "%s%u %d %d\n", mask_line, k, v[k], v[k]);
    fapenc_opts_default(&o);
    o.cfg.flags = 0;
    o.cfg.intra_period = 3;
    o.place = 0;
    decode_flags = PEPFAP_FBADEC_NO_LR;
    encode_text(text, 0, &o, &file, &st);
    decode_flags = 0;
    assert_int_equal(ndecoded, 9);
    assert_int_equal(st.intra, 3);
    for (k = 0; k < 9; k++) {
        assert_int_equal(pepfap_fap_is_set(&decoded[k], 31) != 0, k < 3);
        assert_int_equal(pepfap_fap_is_set(&decoded[k], 32) != 0, k >= 3 && k < 6);
    }
    for (persist = 0; persist < 2; persist++) {
        memcpy(shown, decoded, ndecoded * sizeof shown[0]);
        lr_show(shown, ndecoded, (int)persist);
        for (k = 0; k < 9; k++) {
            assert_int_equal(shown[k].value[30], v[k]);
            assert_int_equal(shown[k].value[31], v[k]);
        }
    }
    fapfile_free(&file);
    /* lr_state: for decoders that keep the copy in their state, periods 1 and 2 code nothing: such
     * a decoder shows 60 on both sides; one that copies on output only would show F32 = 0 */
    o.lr_state = 1;
    decode_flags = PEPFAP_FBADEC_NO_LR;
    encode_text(text, 0, &o, &file, &st);
    decode_flags = 0;
    assert_int_equal(ndecoded, 9);
    for (k = 0; k < 9; k++) {
        assert_int_equal(pepfap_fap_is_set(&decoded[k], 31) != 0, k < 3);
        assert_int_equal(pepfap_fap_is_set(&decoded[k], 32) != 0, 0);
    }
    for (persist = 0; persist < 2; persist++) {
        memcpy(shown, decoded, ndecoded * sizeof shown[0]);
        lr_show(shown, ndecoded, (int)persist);
        assert_int_equal(shown[8].value[30], 60);
        assert_int_equal(shown[8].value[31], persist ? 60 : 0);
    }
    fapfile_free(&file);
}

/* The exact-path dynamic programming (fapenc_opts_t.place 2: its plan alone): the bits its path
 * claims are the bits of the stream coded from that plan, so the state it carries from period to
 * period (the decoder's tables, values and left/right copies) is exactly the encoder's; the
 * stream shows the file's meaning in both readings of the left/right copy, intra frames at most
 * 25 apart. The full planner (place 1) has it among its candidates, so it is never bigger. */
static void the_dynamic_programming_plan_is_exact(void **state)
{
    static const char *const files[] = {"xface/beg.fap", "xface/hate.fap", "crystal-ttvs/7_basic_emotion.fap"};
    unsigned fi, lr_state;
    (void)state;
    for (fi = 0; fi < sizeof files / sizeof files[0]; fi++)
        for (lr_state = 0; lr_state < 2; lr_state++) {
            fapenc_opts_t o;
            fapenc_stats_t st, full;
            fapfile_t file;
            char err[128];
            size_t k, gap = 0;
            load_shared(files[fi], &file);
            fapenc_opts_default(&o);
            o.cfg.flags = 0;
            o.lr_state = (int)lr_state;
            o.place = 2;
            stream_len = 0;
            assert_int_equal(fapenc_encode(file.frames, file.count, &o, to_mem, NULL, &st, err, sizeof err), 0);
            assert_true(st.dp_bits > 0);
            assert_int_equal(st.bits, st.dp_bits);
            decode_stream();
            if (!lr_state) /* a stream for receivers that keep the copy is checked in that reading */
                assert_int_equal(check_frames(file.frames, file.count, 1), 0);
            for (k = 0; k < file.count; k++) {
                gap = decoded_intra[k] ? 1 : gap + 1;
                assert_true(gap <= 25);
            }
            o.place = 1;
            stream_len = 0;
            assert_int_equal(fapenc_encode(file.frames, file.count, &o, to_mem, NULL, &full, err, sizeof err), 0);
            assert_int_equal(full.dp_bits, st.dp_bits);
            assert_true(full.bits <= st.dp_bits);
            fapfile_free(&file);
        }
}

/* FAP 4's range codes are never 0 / 0 where an intra frame follows ([DEC] would recompute its
 * defaults there, SPEC.md 11.1), but in the file's last period nothing reads them: FAP 4 = 200 and
 * FAP 19 = 50 held in every frame of one period have inter codes 0 / 0 there, a one-symbol
 * alphabet, so each inter frame more costs its header (0 01 0, spec 5.8) and the flush of a
 * segment that carries no information ("01", spec 5.7): 6 bits (main gave FAP 4 the codes 0 / 1,
 * 61 symbols, about 2.5 bits more per frame). Decoded by pepfap's decoder to the values. */
static void fap4_codes_0_0_in_the_last_period(void **state)
{
    static pepfap_fap_frame_t f[13];
    fapenc_opts_t o;
    fapenc_stats_t st10, st13;
    char err[128];
    size_t k;
    (void)state;
    for (k = 0; k < 13; k++) {
        pepfap_fap_clear(&f[k]);
        pepfap_fap_set(&f[k], 4, 200);
        pepfap_fap_set(&f[k], 19, 50);
    }
    fapenc_opts_default(&o);
    o.cfg.flags = 0;
    o.cfg.intra_period = 0; /* one intra frame: the only period is the last */
    stream_len = 0;
    assert_int_equal(fapenc_encode(f, 10, &o, to_mem, NULL, &st10, err, sizeof err), 0);
    decode_stream();
    assert_int_equal(check_frames(f, 10, 1), 0);
    stream_len = 0;
    assert_int_equal(fapenc_encode(f, 13, &o, to_mem, NULL, &st13, err, sizeof err), 0);
    decode_stream();
    assert_int_equal(check_frames(f, 13, 1), 0);
    assert_int_equal(st10.intra, 1);
    assert_int_equal(st13.intra, 1);
    assert_int_equal(st13.bits - st10.bits, 3 * 6);
}

/* A shared file and the frame bits an earlier main's planner gave it (default options, fap_quant 1,
 * no start codes) */
typedef struct {
    const char *name;
    unsigned long main_bits;
} smaller_t;

/* Each file encodes to fewer bits than main_bits and still shows the file's meaning in both
 * readings of the left/right copy, intra frames at most 25 apart. */
static void encodes_smaller(const smaller_t *files, size_t n)
{
    size_t fi;
    for (fi = 0; fi < n; fi++) {
        fapenc_opts_t o;
        fapenc_stats_t st;
        fapfile_t file;
        char err[128];
        size_t k, gap = 0;
        load_shared(files[fi].name, &file);
        fapenc_opts_default(&o);
        o.cfg.flags = 0;
        stream_len = 0;
        assert_int_equal(fapenc_encode(file.frames, file.count, &o, to_mem, NULL, &st, err, sizeof err), 0);
        print_message("%s: %lu bits (main %lu)\n", files[fi].name, st.bits, files[fi].main_bits);
        assert_true(st.bits < files[fi].main_bits);
        decode_stream();
        assert_int_equal(check_frames(file.frames, file.count, 1), 0);
        for (k = 0; k < file.count; k++) {
            gap = decoded_intra[k] ? 1 : gap + 1;
            assert_true(gap <= 25);
        }
        fapfile_free(&file);
    }
}

/* The periods that send tables may be any set (fapenc.c search_epochs()), not only every w-th
 * (the windows of session 5): on these files at fap_quant 1, intra at most every 25 frames, no
 * start codes, that is smaller than the best window plan, the figure main cfcc1dc gave (fear.fap
 * 16318 bits, beg.fap 14818, disgust.fap 15231: build/bench_fba, BENCHMARKS.md "Host encode"
 * 152.5, 138.5, 142.3 bits/frame), and the stream still shows the file's meaning in both readings
 * of the left/right copy, intra frames at most 25 apart. */
static void tables_go_out_at_any_set_of_periods(void **state)
{
    static const smaller_t files[] = {{"xface/fear.fap", 16318}, {"xface/beg.fap", 14818}, {"xface/disgust.fap", 15231}};
    (void)state;
    encodes_smaller(files, sizeof files / sizeof files[0]);
}

/* The local search on the whole file's bits ends in a local minimum, so the planner refines from
 * the best three candidate placements, one of them the exact-path dynamic programming's plan for
 * a decoder that keeps the left/right copy (fapenc.c multi_start(), plan_dp_state()), and keeps
 * the smallest result: on these files at fap_quant 1, intra at most every 25 frames, no start
 * codes, that is smaller than what main 3c7c813 gave from its best candidate alone (hate.fap
 * 14605 bits, beg.fap 14758, happy-for.fap 14928: this test built on main's fapenc.c, equal to
 * BENCHMARKS.md "Host encode" 136.5, 137.9, 139.5 bits/frame less the object start code), and
 * the stream still shows the file's meaning in both readings of the left/right copy, intra frames
 * at most 25 apart. */
static void the_search_starts_from_several_plans(void **state)
{
    static const smaller_t files[] = {{"xface/hate.fap", 14605}, {"xface/beg.fap", 14758}, {"xface/happy-for.fap", 14928}};
    (void)state;
    encodes_smaller(files, sizeof files / sizeof files[0]);
}

/* The tie choice (choose_ties(), SPEC.md 4.3) on whole files: at fap_quant 1, intra at most every
 * 25 frames, no start codes, fewer bits than main e0574d0 gave without it (hate.fap 14401 bits,
 * pride.fap 15061: this test's encodes_smaller() on that commit, = BENCHMARKS.md "Host encode"
 * 134.6 and 140.8 bits/frame), every frame still within half a step of the file in both readings
 * of the left/right copy. */
static void ties_make_the_shared_files_smaller(void **state)
{
    static const smaller_t files[] = {{"xface/hate.fap", 14401}, {"xface/pride.fap", 15061}};
    (void)state;
    encodes_smaller(files, sizeof files / sizeof files[0]);
}

/* Every shared file, several configurations: every frame decodes to the file's meaning, intra
 * frames are placed every N frames only (no mask change forces one), and the only values not
 * carried are the ones the syntax cannot code (counted the same by the encoder). */
static void shared_files_decode_to_their_meaning(void **state)
{
    static const char *const files[] = {
        "crystal-ttvs/7_basic_emotion.fap", "crystal-ttvs/interpolation_emot.fap", "xface/anger.fap",
        "xface/beg.fap", "xface/disgust.fap", "xface/fear.fap", "xface/happy-for.fap", "xface/hate.fap",
        "xface/joy.fap", "xface/pride.fap"};
    static const struct {
        unsigned profile, q, period, flags, hold;
    } cfgs[] = {{PEPFAP_FBA_INTER, 4, 25, 0, 0},  {PEPFAP_FBA_INTER, 1, 25, PEPFAP_FBA_START_CODES, 0},
                {PEPFAP_FBA_INTER, 0, 10, 0, 1},  {PEPFAP_FBA_INTRA_ONLY, 2, 0, 0, 0},
                {PEPFAP_FBA_INTER, 31, 0, 0, 0}};
    unsigned fi, ci;
    unsigned long kept = 0;
    (void)state;
    {   /* without placement, intra frames come exactly every N frames: no mask change forces one */
        fapenc_opts_t o;
        fapenc_stats_t st;
        fapfile_t file;
        char err[128];
        load_shared(files[1], &file);
        fapenc_opts_default(&o);
        o.place = 0;
        o.cfg.fap_quant = 4;
        o.cfg.flags = 0;
        stream_len = 0;
        assert_int_equal(fapenc_encode(file.frames, file.count, &o, to_mem, NULL, &st, err, sizeof err), 0);
        assert_int_equal(st.intra, (file.count + 24) / 25 + st.forced);
        fapfile_free(&file);
    }
    for (fi = 0; fi < sizeof files / sizeof files[0]; fi++) {
        char path[512];
        for (ci = 0; ci < sizeof cfgs / sizeof cfgs[0]; ci++) {
            fapfile_read_opts_t ro;
            fapenc_opts_t o;
            fapenc_stats_t st;
            fapfile_t file;
            char err[128];
            unsigned long beyond;
            shared_fap_path(path, sizeof path, files[fi]);
            fapfile_read_opts_default(&ro);
            ro.diag = NULL;
            ro.clamp = 0;
            ro.unflagged = cfgs[ci].hold ? FAPFILE_UNFLAGGED_HOLD : FAPFILE_UNFLAGGED_ZERO;
            assert_int_equal(fapfile_load(path, &ro, &file), 0);
            fapenc_opts_default(&o);
            o.cfg.profile = (uint8_t)cfgs[ci].profile;
            o.cfg.fap_quant = (uint8_t)cfgs[ci].q;
            o.cfg.intra_period = (uint16_t)cfgs[ci].period;
            o.cfg.flags = (uint8_t)cfgs[ci].flags;
            o.unflagged_zero = !cfgs[ci].hold;
            stream_len = 0;
            assert_int_equal(fapenc_encode(file.frames, file.count, &o, to_mem, NULL, &st, err, sizeof err), 0);
            decode_stream();
            beyond = check_frames(file.frames, file.count, cfgs[ci].q);
            assert_int_equal(beyond, st.clamped);
            if (cfgs[ci].profile == PEPFAP_FBA_INTER) { /* intra at most N frames apart */
                size_t k, gap = 0;
                for (k = 0; k < file.count; k++) {
                    gap = decoded_intra[k] ? 1 : gap + 1;
                    assert_true(k > 0 || decoded_intra[0]);
                    if (cfgs[ci].period)
                        assert_true(gap <= cfgs[ci].period);
                }
                if (!cfgs[ci].period) /* one intra frame (and the forced ones) */
                    assert_int_equal(st.intra, 1 + st.forced);
            }
            if (cfgs[ci].flags & PEPFAP_FBA_START_CODES)
                late_joiners_see_the_same(file.frames, file.count, cfgs[ci].q);
            kept += st.tables_kept;
            fapfile_free(&file);
        }
    }
    assert_true(kept > 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(unflagged_means_zero_and_hold_means_hold),
        cmocka_unit_test(a_value_left_behind_is_coded_as_zero),
        cmocka_unit_test(a_value_half_way_is_decoded_near_the_previous_one),
        cmocka_unit_test(fitted_ranges_match_a_hand_derivation),
        cmocka_unit_test(left_right_pairs),
        cmocka_unit_test(a_settled_pair_is_coded_by_the_side_that_needs_it),
        cmocka_unit_test(the_dynamic_programming_plan_is_exact),
        cmocka_unit_test(tables_go_out_at_any_set_of_periods),
        cmocka_unit_test(fap4_codes_0_0_in_the_last_period),
        cmocka_unit_test(the_search_starts_from_several_plans),
        cmocka_unit_test(ties_make_the_shared_files_smaller),
        cmocka_unit_test(shared_files_decode_to_their_meaning),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
