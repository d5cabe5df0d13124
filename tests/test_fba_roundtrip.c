/* SPDX-License-Identifier: Zlib */
/*
 * Encoder -> decoder round trips on every shared .fap file, fap_quant 0..31, intra-only and
 * inter profiles, with and without plane start codes and with the integrity field; the golden
 * streams of tests/golden/ decoded to reconstructions derived by hand.
 *
 * The bound (issue 3): every coded value comes back within half a quantiser step of the value
 * the encoder was given after its documented clamp to the intra range (SPEC.md 4), and exactly
 * at fap_quant 0. One exception is documented in SPEC.md 7: a frame whose value was "nudged" by
 * the encoder to avoid false stuffing may be off by 2.5 steps; such frames are counted and must
 * not happen on the shared data.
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
#include "golden/golden_fba.h"
#include "pepfap.h"
#include "shared_data.h"

static uint16_t model_mem[PEPFAP_FBADEC_MODEL_WORDS_MAX];
static uint8_t dec_buf[4096];
static pepfap_fba_dec_t dec;

/* ---- the shared files ---- */
static shared_files_t shared;

static int load_files(void **state)
{
    fapfile_read_opts_t o;
    (void)state;
    fapfile_read_opts_default(&o);
    o.clamp = 0; /* the encoder's own clamp is under test */
    o.diag = NULL;
    return shared_files_load(&shared, &o);
}

static int free_files(void **state)
{
    (void)state;
    return shared_files_free(&shared);
}

/* ---- encode a file into one buffer ---- */
typedef struct {
    uint8_t *bytes;
    size_t len, cap;
    unsigned nudged;      /* frames with PEPFAP_FBA_EV_NUDGED */
    uint8_t *frame_nudged; /* per frame */
} stream_t;

static void stream_free(stream_t *s)
{
    free(s->bytes);
    free(s->frame_nudged);
    memset(s, 0, sizeof *s);
}

static void encode_file(const fapfile_t *f, const pepfap_fba_config_t *cfg, stream_t *s)
{
    static uint16_t work[1 << 18];
    pepfap_fba_enc_t enc;
    size_t k, len;
    size_t words = pepfap_fba_enc_work_words(cfg, NULL);
    memset(s, 0, sizeof *s);
    assert_true(words <= sizeof work / sizeof work[0]);
    s->cap = f->count * PEPFAP_FBA_FRAME_BYTES_MAX + PEPFAP_FBA_END_BYTES_MAX;
    s->bytes = malloc(s->cap);
    s->frame_nudged = calloc(f->count + 1, 1);
    assert_non_null(s->bytes);
    assert_int_equal(pepfap_fba_enc_init(&enc, cfg, work, words), PEPFAP_OK);
    for (k = 0; k < f->count; k++) {
        pepfap_err_t e = pepfap_fba_enc_frame(&enc, &f->frames[k], s->bytes + s->len, s->cap - s->len, &len);
        assert_true(e == PEPFAP_OK || e == PEPFAP_CLAMPED);
        s->len += len;
        if (enc.last_events & PEPFAP_FBA_EV_NUDGED) {
            s->frame_nudged[k] = 1;
            s->nudged++;
        }
    }
    assert_true(pepfap_fba_enc_end(&enc, s->bytes + s->len, s->cap - s->len, &len) >= 0);
    s->len += len;
}

/* ---- decode it back, in pieces of `piece` bytes (0: all at once) ---- */
static uint16_t dec_buf_size = sizeof dec_buf;

static pepfap_fap_frame_t *decode_stream(const stream_t *s, uint8_t flags, size_t piece, int allow_errors,
                                         size_t *count, pepfap_fba_dec_stats_t *stats)
{
    pepfap_fba_dec_config_t cfg = {dec_buf, dec_buf_size, flags, model_mem, PEPFAP_FBADEC_MODEL_WORDS_MAX};
    pepfap_fap_frame_t *out = NULL, f;
    size_t n = 0, cap = 0, off = 0;
    int finished = 0;
    assert_int_equal(pepfap_fba_dec_init(&dec, &cfg), PEPFAP_OK);
    for (;;) {
        pepfap_err_t r;
        if (off < s->len) {
            size_t want = piece && piece < s->len - off ? piece : s->len - off, used;
            assert_int_equal(pepfap_fba_dec_feed(&dec, s->bytes + off, want, &used), PEPFAP_OK);
            off += used;
        } else if (!finished) {
            assert_int_equal(pepfap_fba_dec_finish(&dec), PEPFAP_OK);
            finished = 1;
        }
        while ((r = pepfap_fba_dec_poll(&dec, &f, NULL)) != PEPFAP_NEED_INPUT) {
            if (r == PEPFAP_END && finished)
                goto done;
            if (r == PEPFAP_END)
                continue; /* the end code; the end of the input follows */
            if (r < 0 && allow_errors)
                continue; /* counted in the stats */
            assert_int_equal(r, PEPFAP_FRAME);
            if (n == cap) {
                cap = cap ? 2 * cap : 256;
                out = realloc(out, cap * sizeof *out);
                assert_non_null(out);
            }
            out[n++] = f;
        }
    }
done:
    *count = n;
    *stats = *pepfap_fba_dec_stats(&dec);
    return out;
}

/* The value the encoder codes for FAP index i: clamped to the intra range (default ranges,
 * computed by hand from the spec: R60 / s levels of step QP * q, or R60 units at q = 0). */
static int32_t expected_target(unsigned i, int32_t v, unsigned q, int32_t *step)
{
    pepfap_fap_info_t info;
    int32_t s = q ? (int32_t)q : 1, levels, lim;
    assert_int_equal(pepfap_fap_info(i + 1, &info), PEPFAP_OK);
    *step = (int32_t)info.qp * (int32_t)q;
    levels = (int32_t)((info.intra_range + 59) / 60 * 60) / s;
    lim = levels * (*step ? *step : 1);
    return v < -lim ? -lim : v > lim ? lim : v;
}

static unsigned long values_checked;

static void check_round_trip(size_t fi, const pepfap_fba_config_t *cfg, size_t piece)
{
    const fapfile_t *f = &shared.file[fi];
    stream_t s;
    pepfap_fba_dec_stats_t st;
    size_t n, k, i;
    pepfap_fap_frame_t *got;
    unsigned q = cfg->fap_quant;
    encode_file(f, cfg, &s);
    got = decode_stream(&s, cfg->flags & PEPFAP_FBA_INTEGRITY, piece, 0, &n, &st);
    if (n != f->count || st.errors)
        fprintf(stderr, "%s: q %u profile %u flags %u: %zu of %zu frames, %u errors (last %d)\n",
                shared.name[fi], q, cfg->profile, cfg->flags, n, f->count, (unsigned)st.errors, st.last_error);
    assert_int_equal(n, f->count);
    assert_int_equal(st.errors, 0);
    assert_int_equal(st.frames, f->count);
    for (k = 0; k < n; k++) {
        /* what the decoder emits: the frame, plus its left/right interpolation (on by default) */
        pepfap_fap_frame_t sent = f->frames[k];
        const pepfap_fap_frame_t *o = &sent, *d = &got[k];
        (void)pepfap_fap_interpolate_lr(&sent);
        assert_memory_equal(d->mask + 0, o->mask + 0, 1); /* FAP 1..8 incl. viseme/expression */
        assert_memory_equal(d->mask, o->mask, PEPFAP_MASK_BYTES);
        for (i = 2; i < PEPFAP_NUM_FAPS; i++) {
            int32_t step, want, err;
            if (!pepfap_fap_is_set(o, (unsigned)i + 1))
                continue;
            want = expected_target((unsigned)i, o->value[i], q, &step);
            values_checked++;
            err = d->value[i] - want;
            if (err < 0)
                err = -err;
            if (s.frame_nudged[k] ? 2 * err > 5 * step : 2 * err > step) {
                fprintf(stderr, "%s frame %zu FAP %zu: q %u profile %u: got %d want %d (from %d) step %d\n",
                        shared.name[fi], k, i + 1, q, cfg->profile, d->value[i], want, o->value[i], step);
                fail();
            }
        }
    }
    assert_int_equal(s.nudged, 0);
    free(got);
    stream_free(&s);
}

static void every_file_every_quant_intra_only(void **state)
{
    pepfap_fba_config_t cfg;
    size_t fi;
    unsigned q;
    (void)state;
    values_checked = 0;
    for (fi = 0; fi < shared.n; fi++)
        for (q = 0; q <= 31; q++) {
            pepfap_fba_config_default(&cfg);
            cfg.profile = PEPFAP_FBA_INTRA_ONLY;
            cfg.fap_quant = (uint8_t)q;
            cfg.flags = q % 3 == 1 ? 0 : PEPFAP_FBA_START_CODES; /* some plain streams too */
            check_round_trip(fi, &cfg, 0);
        }
    /* 10 files, about 1100 frames of 40-odd coded FAPs each, 32 quant levels */
    assert_true(values_checked > 1000000ul);
}

static void every_file_every_quant_inter(void **state)
{
    pepfap_fba_config_t cfg;
    size_t fi;
    unsigned q;
    (void)state;
    for (fi = 0; fi < shared.n; fi++)
        for (q = 0; q <= 31; q++) {
            pepfap_fba_config_default(&cfg);
            cfg.profile = PEPFAP_FBA_INTER;
            cfg.fap_quant = (uint8_t)q;
            cfg.intra_period = (uint16_t)(q % 4 == 0 ? 0 : 25);
            cfg.flags = q % 3 == 1 ? 0 : PEPFAP_FBA_START_CODES;
            check_round_trip(fi, &cfg, 0);
        }
}

/* The integrity field, and byte-by-byte / odd-piece feeding, on a few quant levels. */
static void integrity_and_small_pieces(void **state)
{
    pepfap_fba_config_t cfg;
    size_t fi;
    static const unsigned qs[] = {0, 1, 5, 31};
    size_t qi;
    (void)state;
    for (fi = 0; fi < shared.n; fi++)
        for (qi = 0; qi < 4; qi++) {
            pepfap_fba_config_default(&cfg);
            cfg.fap_quant = (uint8_t)qs[qi];
            cfg.flags = PEPFAP_FBA_START_CODES | PEPFAP_FBA_INTEGRITY;
            check_round_trip(fi, &cfg, qi == 0 ? 1 : 7 * qi);
            cfg.flags = PEPFAP_FBA_START_CODES;
            check_round_trip(fi, &cfg, 1);
            cfg.flags = 0;
            check_round_trip(fi, &cfg, 3);
            /* a buffer a few frames long: compaction happens in the middle of frames that are
             * being resumed */
            dec_buf_size = 300;
            check_round_trip(fi, &cfg, 1);
            cfg.flags = PEPFAP_FBA_START_CODES | PEPFAP_FBA_INTEGRITY;
            check_round_trip(fi, &cfg, 5);
            dec_buf_size = sizeof dec_buf;
        }
}

static int same_coded(const pepfap_fap_frame_t *a, const pepfap_fap_frame_t *b)
{
    unsigned i;
    if (memcmp(a->mask, b->mask, sizeof a->mask) != 0)
        return 0;
    for (i = 3; i <= PEPFAP_NUM_FAPS; i++)
        if (pepfap_fap_is_set(a, i) && a->value[i - 1] != b->value[i - 1])
            return 0;
    if (pepfap_fap_is_set(a, 1) && memcmp(&a->viseme, &b->viseme, sizeof a->viseme) != 0)
        return 0;
    if (pepfap_fap_is_set(a, 2) && memcmp(&a->expression, &b->expression, sizeof a->expression) != 0)
        return 0;
    return 1;
}

/* With the integrity field every damaged frame is dropped: no emitted frame is wrong. */
static void integrity_drops_every_damaged_frame(void **state)
{
    pepfap_fba_config_t cfg;
    stream_t s, ref;
    pepfap_fba_dec_stats_t st;
    pepfap_fap_frame_t *good, *got;
    size_t ngood, n, at, k, j;
    (void)state;
    pepfap_fba_config_default(&cfg);
    cfg.flags = PEPFAP_FBA_START_CODES | PEPFAP_FBA_INTEGRITY;
    cfg.intra_period = 10;
    encode_file(&shared.file[0], &cfg, &ref);
    good = decode_stream(&ref, PEPFAP_FBA_INTEGRITY, 0, 0, &ngood, &st);
    assert_int_equal(ngood, shared.file[0].count);
    for (at = 4; at < ref.len; at += 37) {
        s = ref;
        s.bytes = malloc(ref.len);
        memcpy(s.bytes, ref.bytes, ref.len);
        s.bytes[at] ^= (uint8_t)(1u << (at % 8));
        got = decode_stream(&s, PEPFAP_FBA_INTEGRITY, 0, 1, &n, &st);
        assert_true(n < ngood);  /* the damaged frame (and its inter followers) are gone */
        assert_true(st.errors >= 1);
        /* every emitted frame is one of the good frames, in order (the coded part; unmasked
         * FAPs hold whatever came before, which differs when frames were lost) */
        for (k = 0, j = 0; k < n; k++) {
            while (j < ngood && !same_coded(&good[j], &got[k]))
                j++;
            assert_true(j < ngood);
            j++;
        }
        free(got);
        free(s.bytes);
    }
    free(good);
    stream_free(&ref);
}

/* ---- golden streams: reconstructions derived by hand ---- */
static void golden_header_is_used(void)
{
    (void)golden_encode; /* the header's encoder helper serves test_fba_enc.c */
}

static void golden_streams_decode(void **state)
{
    /* intra2: FAP 3 = 250 -> level (250 + 2) / 4 = 63 -> 252 (spec 8.5); FAP 19 = -37 at QP 1,
     * q 1 -> exact. inter2: 252; 262 - 252 = 10 -> level 3 -> 264; 262 - 264 = -2, |-2| <= 2
     * -> level 0 -> 264. expr (q 2): FAP 3 = 100, step 8 -> (100 + 4) / 8 = 13 -> 104; joy 40 ->
     * (40 + 1) / 2 = 20 -> 40; surprise 21 -> 11 -> 22; init_face 1. stuff: the range tops,
     * 1080 x 4, 600 x 2, 1860 x 2, exact. sc: as intra2. */
    static const struct {
        const char *name;
        unsigned frames;
        int32_t fap3[3], fap4, fap5, fap19;
    } want[] = {
        {"intra2", 1, {252}, 0, 0, -37},
        {"inter2", 3, {252, 264, 264}, 0, 0, 0},
        {"expr", 1, {104}, 0, 0, 0},
        {"stuff", 1, {4320}, 1200, 3720, 0},
        {"sc", 1, {252}, 0, 0, -37},
        /* fwlink (q 8): F3 450 / 32 -> 14 -> 448, 200 -> 6 -> 192, 0; F19 300 / 8 = 37.5 -> 38 ->
         * 304; frames 1-2 decoded with the tables of frame 0 held (frame 1 sends none) */
        {"fwlink", 3, {448, 192, 0}, 0, 0, 304},
    };
    size_t g, k, n, w;
    pepfap_fba_dec_stats_t st;
    (void)state;
    golden_header_is_used();
    assert_int_equal(GOLDEN_FBA_COUNT, 6);
    for (g = 0; g < GOLDEN_FBA_COUNT; g++) {
        stream_t s;
        pepfap_fap_frame_t *got;
        for (w = 0; strcmp(want[w].name, golden_fba[g].name) != 0; w++)
            ;
        memset(&s, 0, sizeof s);
        s.bytes = (uint8_t *)golden_fba[g].bytes;
        s.len = golden_fba[g].nbytes;
        for (k = 0; k <= 1; k++) { /* whole, and byte by byte */
            size_t f;
            got = decode_stream(&s, 0, k, 0, &n, &st);
            assert_int_equal(n, want[w].frames);
            assert_int_equal(st.errors, 0);
            assert_int_equal(st.end_codes, 1);
            for (f = 0; f < n; f++)
                assert_int_equal(got[f].value[2], want[w].fap3[f]);
            if (want[w].fap4) {
                assert_int_equal(got[0].value[3], want[w].fap4);
                assert_int_equal(got[0].value[4], want[w].fap5);
            }
            assert_int_equal(got[0].value[18], want[w].fap19);
            if (strcmp(want[w].name, "fwlink") == 0) {
                /* F19 1050 / 8 -> 131 -> 1048, -450 -> -56 -> -448; F23 -60000 / 1024 -> -59 ->
                 * -60416, 30000 -> 29 -> 29696; F20 / F24 filled by the L/R interpolation */
                assert_int_equal(got[1].value[18], 1048);
                assert_int_equal(got[2].value[18], -448);
                assert_int_equal(got[0].value[22], -60416);
                assert_int_equal(got[1].value[22], 29696);
                for (f = 0; f < n; f++) {
                    assert_int_equal(got[f].value[19], got[f].value[18]);
                    assert_int_equal(got[f].value[23], got[f].value[22]);
                }
            }
            if (strcmp(want[w].name, "expr") == 0) {
                assert_int_equal(got[0].expression.select1, 1);
                assert_int_equal(got[0].expression.intensity1, 40);
                assert_int_equal(got[0].expression.select2, 6);
                assert_int_equal(got[0].expression.intensity2, 22);
                assert_int_equal(got[0].expression.init_face, 1);
                assert_int_equal(got[0].expression.def, 0);
            }
            free(got);
        }
    }
}

/* ---- the host tool: pepfap encode | pepfap decode, exit codes ---- */
static char tool_path[1024];

static int sh(const char *fmt, const char *a, const char *b)
{
    char cmd[4096];
    int st;
    /* fmt uses positional conversions: %1$s the tool, %2$s a, %3$s b */
    if (snprintf(cmd, sizeof cmd, fmt, tool_path, a, b) >= (int)sizeof cmd)
        return -1;
    st = system(cmd);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/* MPEG-4 left/right interpolation on decoded frames ([DEC]'s interpolateLR, output
 * post-processing): where exactly one side of a pair is masked, the other shows its value.
 * `pepfap encode` codes a pair that is equal in a whole intra period by its left side only. */
static void lr_show(pepfap_fap_frame_t *fr, size_t n)
{
    static const unsigned left[23] = {6, 8, 10, 12, 19, 21, 23, 25, 27, 29, 31, 33, 35, 37, 39, 41,
                                      53, 55, 57, 59, 61, 65, 67};
    size_t k;
    unsigned p;
    for (k = 0; k < n; k++)
        for (p = 0; p < 23; p++) {
            unsigned l = left[p], r = l + 1;
            int hl = pepfap_fap_is_set(&fr[k], l) != 0, hr = pepfap_fap_is_set(&fr[k], r) != 0;
            if (hl && !hr) {
                fr[k].value[r - 1] = fr[k].value[l - 1];
                pepfap_fap_set(&fr[k], r, fr[k].value[l - 1]);
            } else if (hr && !hl) {
                pepfap_fap_set(&fr[k], l, fr[k].value[r - 1]);
            }
        }
}

static void decode_tool_round_trip_and_exit_codes(void **state)
{
    char out[1100], damaged[1100];
    fapfile_t got;
    fapfile_read_opts_t o;
    size_t fi, k, i;
    FILE *f;
    static uint8_t bytes[1 << 16];
    size_t n;
    (void)state;
    for (fi = 0; fi < shared.n; fi++)
        if (strstr(shared.name[fi], "joy.fap"))
            break;
    assert_true(fi < shared.n);
    snprintf(out, sizeof out, "%s", "build/test_fba_roundtrip_joy.fap");
    /* through pipes, stdin to stdout: q 3, inter profile */
    assert_int_equal(sh("%1$s encode '%2$s' --quant 3 -o - 2>/dev/null | %1$s decode - -o '%3$s' 2>/dev/null",
                        shared.name[fi], out), 0);
    fapfile_read_opts_default(&o);
    o.diag = NULL;
    o.clamp = 0;
    assert_int_equal(fapfile_load(out, &o, &got), 0);
    assert_int_equal(got.warnings, 0); /* the strict writer's output reads back without a remark */
    assert_int_equal(got.count, shared.file[fi].count);
    assert_true(got.frame_rate == 25.0);
    lr_show(got.frames, got.count);
    for (k = 0; k < got.count; k++) {
        /* What Xface shows comes back (an unflagged FAP is 0 in its frame, SPEC.md 12): the
         * encoder codes the FAPs whose shown value changes, so the flags themselves may differ
         * (a flagged 0 may come back unflagged, and the other way round). All of joy's values
         * lie in the syntax's ranges at q 3 (no clamp). */
        for (i = 2; i < PEPFAP_NUM_FAPS; i++) {
            int32_t step, want, err, shown;
            want = pepfap_fap_is_set(&shared.file[fi].frames[k], (unsigned)i + 1) ? shared.file[fi].frames[k].value[i] : 0;
            want = expected_target((unsigned)i, want, 3, &step);
            shown = pepfap_fap_is_set(&got.frames[k], (unsigned)i + 1) ? got.frames[k].value[i] : 0;
            err = shown - want;
            assert_true(2 * (err < 0 ? -err : err) <= step);
        }
    }
    fapfile_free(&got);
    /* usage and help */
    assert_int_equal(sh("%1$s decode --help >/dev/null", "", ""), 0);
    assert_int_equal(sh("%1$s decode 2>/dev/null", "", ""), 2);
    assert_int_equal(sh("%1$s decode --bogus x.fba 2>/dev/null", "", ""), 2);
    assert_int_equal(sh("%1$s decode /nonexistent.fba 2>/dev/null", "", ""), 1);
    /* a damaged stream: frames dropped, still exit 0 with a warning; --strict makes it 1 */
    snprintf(damaged, sizeof damaged, "%s", "build/test_fba_roundtrip_damaged.fba");
    assert_int_equal(sh("%1$s encode '%2$s' -o '%3$s' 2>/dev/null", shared.name[fi], damaged), 0);
    f = fopen(damaged, "r+b");
    assert_non_null(f);
    n = fread(bytes, 1, sizeof bytes, f);
    assert_true(n > 1000);
    for (k = 500; k < 520; k++)
        bytes[k] ^= 0xA5;
    rewind(f);
    assert_int_equal(fwrite(bytes, 1, n, f), n);
    fclose(f);
    assert_int_equal(sh("%1$s decode '%2$s' -o /dev/null 2>/dev/null", damaged, ""), 0);
    assert_int_equal(sh("%1$s decode --strict '%2$s' -o /dev/null 2>/dev/null", damaged, ""), 1);
    assert_int_equal(sh("%1$s decode --quiet '%2$s' -o /dev/null 2>&1 | grep -q 'dropped'", damaged, ""), 0);
    /* no frame at all: exit 1 */
    assert_int_equal(sh("head -c 100 /dev/zero | %1$s decode - -o /dev/null 2>/dev/null", "", ""), 1);
    remove(out);
    remove(damaged);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(golden_streams_decode),
        cmocka_unit_test(every_file_every_quant_intra_only),
        cmocka_unit_test(every_file_every_quant_inter),
        cmocka_unit_test(integrity_and_small_pieces),
        cmocka_unit_test(integrity_drops_every_damaged_frame),
        cmocka_unit_test(decode_tool_round_trip_and_exit_codes),
    };
    /* the tool of this build: argv[0] is BUILD/tests/test_fba_roundtrip */
    {
        const char *slash;
        size_t len;
        (void)argc;
        slash = strstr(argv[0], "/tests/");
        len = slash ? (size_t)(slash - argv[0]) : 0;
        snprintf(tool_path, sizeof tool_path, "%.*s/pepfap", (int)len, len ? argv[0] : "build");
    }
    return cmocka_run_group_tests(tests, load_files, free_files);
}
