/* SPDX-License-Identifier: Zlib */
/* ASCII .fap reader and writer (tools/pepfap/fapfile.c), against
 * ref/spec/fap-files-and-data.md Part A and the real files in ref/data/fap/. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fapfile.h"
#include "pepfap.h"
#include "shared_data.h"

/* ---- helpers ---------------------------------------------------------------------------------- */

/* A memory stream for the writer; the text is read back with capture_text(). */
typedef struct {
    FILE *f;
    char *buf;
    size_t len;
} capture_t;

static void capture_open(capture_t *c)
{
    c->buf = NULL;
    c->len = 0;
    c->f = open_memstream(&c->buf, &c->len);
    assert_non_null(c->f);
}

static const char *capture_text(capture_t *c)
{
    assert_int_equal(fflush(c->f), 0);
    return c->buf;
}

static void capture_close(capture_t *c)
{
    fclose(c->f);
    free(c->buf);
}

/* ---- writer ----------------------------------------------------------------------------------- */

/* The A.4 example of the spec, copied verbatim: 25 fps, 3 frames, FAPs 3, 12, 13, 19, 20, 31..34. */
static const char a4_example[] =
    "2.1 pepfap_demo 25 3\n"
    "0 0 1 0 0 0 0 0 0 0 0 1 1 0 0 0 0 0 1 1 0 0 0 0 0 0 0 0 0 0 1 1 1 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n"
    "0 0 0 0 0 0 0 0 0 0\n"
    "0 0 1 0 0 0 0 0 0 0 0 1 1 0 0 0 0 0 1 1 0 0 0 0 0 0 0 0 0 0 1 1 1 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n"
    "1 40 150 150 -60 -60 75 75 100 100\n"
    "0 0 1 0 0 0 0 0 0 0 0 1 1 0 0 0 0 0 1 1 0 0 0 0 0 0 0 0 0 0 1 1 1 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n"
    "2 80 300 300 -120 -120 150 150 200 200\n";

/* Frame k of the A.4 example: k = 0, 1, 2 scales the frame-2 values by k/2. */
static void a4_frame(pepfap_fap_frame_t *f, int k)
{
    pepfap_fap_clear(f);
    pepfap_fap_set(f, 3, 40 * k);
    pepfap_fap_set(f, 12, 150 * k);
    pepfap_fap_set(f, 13, 150 * k);
    pepfap_fap_set(f, 19, -60 * k);
    pepfap_fap_set(f, 20, -60 * k);
    pepfap_fap_set(f, 31, 75 * k);
    pepfap_fap_set(f, 32, 75 * k);
    pepfap_fap_set(f, 33, 100 * k);
    pepfap_fap_set(f, 34, 100 * k);
}

static void writer_matches_spec_example_frame_by_frame(void **state)
{
    capture_t c;
    pepfap_fap_frame_t f;
    int k;
    (void)state;
    capture_open(&c);
    assert_int_equal(fapfile_write_header(c.f, "pepfap_demo", 25, 3), 0);
    for (k = 0; k < 3; k++) {
        a4_frame(&f, k);
        assert_int_equal(fapfile_write_frame(c.f, (size_t)k, &f), 0);
    }
    assert_string_equal(capture_text(&c), a4_example);
    assert_int_equal(c.len, sizeof a4_example - 1);
    capture_close(&c);
}

static void writer_matches_spec_example_whole_file(void **state)
{
    capture_t c;
    pepfap_fap_frame_t frames[3];
    fapfile_t file;
    int k;
    (void)state;
    memset(&file, 0, sizeof file);
    strcpy(file.name, "pepfap_demo");
    file.frame_rate = 25.0;
    file.count = 3;
    file.frames = frames;
    for (k = 0; k < 3; k++)
        a4_frame(&frames[k], k);
    capture_open(&c);
    assert_int_equal(fapfile_write(c.f, &file), 0);
    assert_string_equal(capture_text(&c), a4_example);
    capture_close(&c);
}

static void header_name_becomes_one_printable_token(void **state)
{
    capture_t c;
    char longname[300];
    char expect[128];
    (void)state;
    capture_open(&c);
    /* spaces, '#', a tab and a non-ASCII byte each become '_'; a Windows path is already one token */
    assert_int_equal(fapfile_write_header(c.f, "my face #2\t\xe9", 25, 1), 0);
    assert_int_equal(fapfile_write_header(c.f, "C:\\Users\\x\\TempFile", 30, 0), 0);
    assert_int_equal(fapfile_write_header(c.f, NULL, 25, 2), 0);
    assert_int_equal(fapfile_write_header(c.f, "", 25, 2), 0);
    assert_string_equal(capture_text(&c), "2.1 my_face__2__ 25 1\n"
                                          "2.1 C:\\Users\\x\\TempFile 30 0\n"
                                          "2.1 pepfap 25 2\n"
                                          "2.1 pepfap 25 2\n");
    capture_close(&c);

    /* a 299-byte name is cut to 64 bytes */
    memset(longname, 'a', sizeof longname - 1);
    longname[sizeof longname - 1] = '\0';
    snprintf(expect, sizeof expect, "2.1 %.64s 25 1\n", longname);
    capture_open(&c);
    assert_int_equal(fapfile_write_header(c.f, longname, 25, 1), 0);
    assert_string_equal(capture_text(&c), expect);
    capture_close(&c);
}

static void header_rejects_zero_fps_and_writes_nothing(void **state)
{
    capture_t c;
    (void)state;
    capture_open(&c);
    assert_int_equal(fapfile_write_header(c.f, "x", 0, 1), -1);
    capture_text(&c);
    assert_int_equal(c.len, 0);
    capture_close(&c);
}

/* Builds the expected record of one frame: a 68-token mask with ones at flags[], then values[]. */
static void expected_record(char *buf, size_t size, unsigned frame, const unsigned *flags,
                            const long *values, size_t nflags)
{
    size_t used = 0, i;
    unsigned n;
    for (n = 1; n <= 68; n++) {
        int on = 0;
        for (i = 0; i < nflags; i++)
            on |= flags[i] == n;
        used += (size_t)snprintf(buf + used, size - used, "%d%c", on, n < 68 ? ' ' : '\n');
    }
    used += (size_t)snprintf(buf + used, size - used, "%u", frame);
    for (i = 0; i < nflags; i++)
        used += (size_t)snprintf(buf + used, size - used, " %ld", values[i]);
    snprintf(buf + used, size - used, "\n");
}

static void writer_writes_values_as_they_are(void **state)
{
    /* Issue 10: no clamping on the way out. Values beyond the default ranges of
     * mpeg4-fap-coding.md section 2 (F3 open_jaw U 0..4320, F19 +-1080, F23 +-153600, F47
     * tongue_roll U 0..552960, F63 +-720) and negative values of unidirectional FAPs (F3, F41:
     * a stream with range tables carries them legally) are written unchanged. */
    static const unsigned flags[] = {3, 5, 19, 23, 41, 47, 63};
    static const long want[] = {-50, 3720, -2000, 600000, -161, 2000000000, 721};
    capture_t c;
    pepfap_fap_frame_t f;
    char expect[512];
    (void)state;
    pepfap_fap_clear(&f);
    pepfap_fap_set(&f, 3, -50);
    pepfap_fap_set(&f, 5, 3720);
    pepfap_fap_set(&f, 19, -2000);
    pepfap_fap_set(&f, 23, 600000);
    pepfap_fap_set(&f, 41, -161);
    pepfap_fap_set(&f, 47, 2000000000);
    pepfap_fap_set(&f, 63, 721);
    expected_record(expect, sizeof expect, 7, flags, want, 7);
    capture_open(&c);
    assert_int_equal(fapfile_write_frame(c.f, 7, &f), 0);
    assert_string_equal(capture_text(&c), expect);
    capture_close(&c);
}

/* Xface's lip fill (spec A.6): a 0 whose partner is not 0 becomes +-1 (the partner's sign),
 * flagged; pairs F4-F51 .. F11-F58 both ways, F12 -> F59 and F13 -> F60 one way only. */
static void lip_guard_keeps_xface_from_filling_zeros(void **state)
{
    pepfap_fap_frame_t f;
    (void)state;
    pepfap_fap_clear(&f);
    pepfap_fap_set(&f, 4, 0);    /* flagged 0, partner F51 = -30: -> -1 */
    pepfap_fap_set(&f, 51, -30);
    pepfap_fap_set(&f, 52, 25);  /* F5 unflagged 0, partner 25: -> 1, flagged */
    pepfap_fap_set(&f, 6, 10);   /* both non-zero: unchanged */
    pepfap_fap_set(&f, 53, 7);
    pepfap_fap_set(&f, 12, 40);  /* F59 = 0 is filled by Xface: -> 1 */
    pepfap_fap_set(&f, 60, 40);  /* F13 = 0 is NOT filled from F60 (one way): unchanged */
    assert_int_equal(fapfile_guard_lip_pairs(&f), 3);
    assert_int_equal(f.value[3], -1);
    assert_true(pepfap_fap_is_set(&f, 4));
    assert_int_equal(f.value[4], 1);
    assert_true(pepfap_fap_is_set(&f, 5));
    assert_int_equal(f.value[5], 10);
    assert_int_equal(f.value[52], 7);
    assert_int_equal(f.value[58], 1);
    assert_int_equal(f.value[12], 0);
    assert_false(pepfap_fap_is_set(&f, 13));
    assert_int_equal(f.value[50], -30); /* partners untouched */
    assert_int_equal(fapfile_guard_lip_pairs(&f), 0); /* nothing left to guard */
    assert_int_equal(fapfile_guard_lip_pairs(NULL), 0);
    { /* the pairs' members, as spec A.6 lists them: F4..F13 and F51..F60, nothing else */
        unsigned n;
        for (n = 1; n <= 68u; n++)
            assert_int_equal(fapfile_xface_lip_fap(n), (n >= 4u && n <= 13u) || (n >= 51u && n <= 60u));
    }
}

static void writer_flags_nonzero_values_and_never_fap1_fap2(void **state)
{
    static const unsigned flags[] = {4, 68};
    static const long want[] = {0, -9};
    capture_t c;
    pepfap_fap_frame_t f;
    char expect[512];
    (void)state;
    pepfap_fap_clear(&f);
    pepfap_fap_set(&f, 1, 0);  /* viseme flagged in the frame: never written (A.3 rule 6) */
    pepfap_fap_set(&f, 2, 0);  /* expression likewise */
    f.viseme.select1 = 3;
    f.expression.select1 = 1;
    f.expression.intensity1 = 63;
    pepfap_fap_set(&f, 4, 0);  /* masked at 0: written as 0 */
    f.value[67] = -9;          /* F68 not masked but non-zero: flagged (rule 8) */
    expected_record(expect, sizeof expect, 0, flags, want, 2);
    capture_open(&c);
    assert_int_equal(fapfile_write_frame(c.f, 0, &f), 0);
    assert_string_equal(capture_text(&c), expect);
    capture_close(&c);
}

static void write_rounds_the_frame_rate_and_numbers_frames_from_zero(void **state)
{
    capture_t c;
    pepfap_fap_frame_t frames[2];
    fapfile_t file;
    const char *text;
    (void)state;
    memset(&file, 0, sizeof file);
    strcpy(file.name, "Greta request 7.fap");
    file.frame_rate = 29.97; /* -> 30 */
    file.count = 2;
    file.frames = frames;
    pepfap_fap_clear(&frames[0]);
    pepfap_fap_clear(&frames[1]);
    capture_open(&c);
    assert_int_equal(fapfile_write(c.f, &file), 0);
    text = capture_text(&c);
    assert_memory_equal(text, "2.1 Greta_request_7.fap 30 2\n", 29);
    /* two records with empty masks: "0 0 ... 0\n<k>\n" */
    assert_non_null(strstr(text, " 0\n0\n"));
    assert_non_null(strstr(text, " 0\n1\n"));
    assert_int_equal(text[strlen(text) - 1], '\n');
    assert_int_equal(text[strlen(text) - 2], '1');
    capture_close(&c);

    file.frame_rate = 0.2; /* below 1: written as 1 */
    capture_open(&c);
    assert_int_equal(fapfile_write(c.f, &file), 0);
    assert_memory_equal(capture_text(&c), "2.1 Greta_request_7.fap 1 2\n", 28);
    capture_close(&c);
}

static void writer_reports_io_errors(void **state)
{
    pepfap_fap_frame_t f;
    FILE *full = fopen("/dev/full", "w");
    (void)state;
    if (!full)
        skip();
    setvbuf(full, NULL, _IONBF, 0);
    pepfap_fap_clear(&f);
    assert_int_equal(fapfile_write_header(full, "x", 25, 1), -1);
    assert_int_equal(fapfile_write_frame(full, 0, &f), -1);
    fclose(full);
    assert_int_equal(fapfile_write_frame(stdout, 0, NULL), -1);
    assert_int_equal(fapfile_write_header(NULL, "x", 25, 1), -1);
}

/* ---- reader: helpers ---------------------------------------------------------------------- */

/* Diagnostics of the last read, kept for assertions. */
static char diag_text[1 << 16];

static void opts_capture(fapfile_read_opts_t *o, FILE **diag)
{
    fapfile_read_opts_default(o);
    *diag = fmemopen(diag_text, sizeof diag_text, "w");
    assert_non_null(*diag);
    setvbuf(*diag, NULL, _IONBF, 0);
    memset(diag_text, 0, sizeof diag_text);
    o->diag = *diag;
    o->name = "t.fap";
}

/* Reads `len` bytes of text (NUL bytes allowed) with the given options (diag into diag_text). */
static int read_bytes(const char *text, size_t len, fapfile_read_opts_t *o, fapfile_t *f)
{
    FILE *in = fmemopen((void *)text, len ? len : 1, "r");
    int rc;
    assert_non_null(in);
    if (len == 0) { /* fmemopen needs a size >= 1: read past the one byte first */
        fgetc(in);
    }
    rc = fapfile_read(in, o, f);
    fclose(in);
    return rc;
}

static int read_text(const char *text, fapfile_read_opts_t *o, fapfile_t *f)
{
    return read_bytes(text, strlen(text), o, f);
}

static int32_t fapv(const fapfile_t *f, size_t k, unsigned n)
{
    assert_true(k < f->count);
    return f->frames[k].value[n - 1];
}

/* A 68-token mask line with ones at the FAPs of flags[] (0-terminated), plus '\n'. */
static const char *mask_line(const unsigned *flags)
{
    static char buf[4][200];
    static int which;
    char *b = buf[which++ & 3];
    unsigned n;
    size_t used = 0;
    for (n = 1; n <= 68; n++) {
        const unsigned *p;
        int on = 0;
        for (p = flags; *p; p++)
            on |= *p == n;
        used += (size_t)snprintf(b + used, 200 - used, "%d%s", on, n < 68 ? " " : "\n");
    }
    return b;
}

static const unsigned only_f3[] = {3, 0};
static const unsigned f3_f23[] = {3, 23, 0};

/* ---- reader: the shared data files ----------------------------------------------------------- */

static void reads_lab_targets_with_comments_and_floats(void **state)
{
    /* 7_basic_emotion.fap: '#' line before each record, floats. Expected values: spec B.1 table
     * (frames 0..6 = anger, disgust, fear, sadness, surprise, joy, neutral), rounded. */
    char path[512];
    fapfile_read_opts_t o;
    fapfile_t f;
    FILE *diag;
    (void)state;
    shared_fap_path(path, sizeof path, "crystal-ttvs/7_basic_emotion.fap");
    opts_capture(&o, &diag);
    assert_int_equal(fapfile_load(path, &o, &f), 0);
    assert_string_equal(f.name, "Xface::FapFile");
    assert_true(f.frame_rate == 25.0);
    assert_int_equal(f.header_count, 7);
    assert_int_equal(f.count, 7);
    assert_int_equal(f.records, 7);
    assert_int_equal(fapv(&f, 0, 31), -180);  /* anger F31 */
    assert_int_equal(fapv(&f, 0, 4), -155);   /* anger F4 -154.8 */
    assert_int_equal(fapv(&f, 0, 37), 220);   /* anger F37 */
    assert_int_equal(fapv(&f, 1, 21), 380);   /* disgust F21 380.13 */
    assert_int_equal(fapv(&f, 1, 39), -29);   /* disgust F39 -29.1255 */
    assert_int_equal(fapv(&f, 1, 12), 83);    /* disgust F12 83.2 */
    assert_false(pepfap_fap_is_set(&f.frames[1], 7)); /* disgust is one-sided: F7 unflagged */
    assert_int_equal(fapv(&f, 1, 7), 0);
    assert_int_equal(fapv(&f, 2, 5), -72);    /* fear F5 -71.601 */
    assert_int_equal(fapv(&f, 2, 12), -72);   /* fear F12 -71.6014 */
    assert_int_equal(fapv(&f, 2, 41), 0);     /* fear F41 -160.755: unidirectional, clamped */
    assert_int_equal(fapv(&f, 3, 12), -223);  /* sadness F12 -223.2 */
    assert_int_equal(fapv(&f, 3, 31), 150);   /* sadness F31 */
    assert_int_equal(fapv(&f, 3, 33), -130);  /* sadness F33 */
    assert_int_equal(fapv(&f, 4, 3), 200);    /* surprise F3 */
    assert_int_equal(fapv(&f, 4, 57), -320);  /* surprise F57 */
    assert_int_equal(fapv(&f, 5, 12), 353);   /* joy F12 353.2 */
    assert_int_equal(fapv(&f, 5, 59), 353);   /* joy F59 353.2 */
    assert_false(pepfap_fap_is_set(&f.frames[5], 31));
    assert_int_equal(fapv(&f, 6, 4), 10);     /* neutral offset F4 */
    assert_int_equal(fapv(&f, 6, 58), 10);    /* neutral offset F58 */
    assert_false(pepfap_fap_is_set(&f.frames[6], 12));
    /* the only problems: F41/F42 negative (unidirectional) in fear and sadness */
    assert_int_equal(f.warnings, 2);
    assert_non_null(strstr(diag_text, "FAP 41: 2 values outside 0..1200 clamped"));
    assert_null(strstr(diag_text, "error"));
    fapfile_free(&f);

    /* without clamping, the negative lift-cheek values stay (sadness F41 -241.132) */
    o.clamp = 0;
    assert_int_equal(fapfile_load(path, &o, &f), 0);
    assert_int_equal(fapv(&f, 3, 41), -241);
    assert_int_equal(fapv(&f, 2, 42), -161);
    assert_int_equal(f.warnings, 0);
    fapfile_free(&f);
    fclose(diag);
}

/* Spec B.1's table, copied verbatim (columns: anger, disgust, fear, sadness, surprise, joy,
 * neutral = records 0..6 of the file; "" = not flagged). It lists every FAP present. */
static void reads_lab_targets_exactly_as_the_spec_table(void **state)
{
    static const struct {
        unsigned fap;
        const char *value[7];
    } table[] = {
        {3, {"", "", "", "", "200", "", ""}}, /* open_jaw */
        {4, {"-154.8", "-40", "-100", "-30", "-143.2", "-203.2", "10"}}, /* lower_t_midlip */
        {5, {"-44.8", "-20", "-71.601", "143.2", "-280", "-10", "10"}}, /* raise_b_midlip */
        {6, {"80", "-70", "-71.601", "", "-80", "100", ""}}, /* stretch_l_cornerlip */
        {7, {"80", "", "-71.601", "", "-80", "100", ""}}, /* stretch_r_cornerlip */
        {8, {"-114.8", "-184.8", "-100", "10", "-143.2", "-203.2", "10"}}, /* lower_t_lip_lm */
        {9, {"-114.8", "", "-100", "10", "-143.2", "-203.2", "10"}}, /* lower_t_lip_rm */
        {10, {"-44.8", "-73.2", "-100", "10", "-320", "-10", "10"}}, /* raise_b_lip_lm */
        {11, {"-44.8", "", "-100", "10", "-320", "-10", "10"}}, /* raise_b_lip_rm */
        {12, {"-114.8", "83.2", "-71.6014", "-223.2", "", "353.2", ""}}, /* raise_l_cornerlip */
        {13, {"-114.8", "83.2", "-71.6014", "-223.2", "", "353.2", ""}}, /* raise_r_cornerlip */
        {19, {"240", "240", "-170", "300", "-300", "100", ""}}, /* close_t_l_eyelid */
        {20, {"240", "240", "-170", "300", "-300", "100", ""}}, /* close_t_r_eyelid */
        {21, {"300", "380.13", "-130", "240", "-170", "120", ""}}, /* close_b_l_eyelid */
        {22, {"300", "380.13", "-130", "240", "-170", "120", ""}}, /* close_b_r_eyelid */
        {31, {"-180", "", "150", "150", "10", "", ""}}, /* raise_l_i_eyebrow */
        {32, {"-180", "", "150", "150", "10", "", ""}}, /* raise_r_i_eyebrow */
        {33, {"-150", "-160", "-130", "-130", "200", "", ""}}, /* raise_l_m_eyebrow */
        {34, {"-150", "-160", "-130", "-130", "200", "", ""}}, /* raise_r_m_eyebrow */
        {35, {"-50", "-50", "-37", "-37", "10", "", ""}}, /* raise_l_o_eyebrow */
        {36, {"-50", "-50", "-37", "-37", "10", "", ""}}, /* raise_r_o_eyebrow */
        {37, {"220", "120", "50", "50", "50", "", ""}}, /* squeeze_l_eyebrow */
        {38, {"220", "120", "50", "50", "50", "", ""}}, /* squeeze_r_eyebrow */
        {39, {"", "-29.1255", "", "", "", "", ""}}, /* puff_l_cheek */
        {41, {"", "", "-160.755", "-241.132", "", "", ""}}, /* lift_l_cheek */
        {42, {"", "", "-160.755", "-241.132", "", "", ""}}, /* lift_r_cheek */
        {51, {"-114.8", "-40", "-71.601", "10", "-143.2", "-203.2", "10"}}, /* lower_t_midlip_o */
        {52, {"-44.8", "-20", "-143.2", "10", "-280", "-10", "10"}}, /* raise_b_midlip_o */
        {53, {"80", "-70", "-71.601", "", "-80", "100", ""}}, /* stretch_l_cornerlip_o */
        {54, {"80", "", "-71.601", "", "-80", "100", ""}}, /* stretch_r_cornerlip_o */
        {55, {"-114.8", "-244.8", "-71.601", "50", "-100", "-203.2", "10"}}, /* lower_t_lip_lm_o */
        {56, {"-114.8", "", "-71.601", "50", "-100", "-203.2", "10"}}, /* lower_t_lip_rm_o */
        {57, {"-44.8", "", "-143.2", "100", "-320", "-10", "10"}}, /* raise_b_lip_lm_o */
        {58, {"-44.8", "", "-143.2", "100", "-320", "-10", "10"}}, /* raise_b_lip_rm_o */
        {59, {"-114.8", "83.2", "-71.6014", "-223.2", "", "353.2", ""}}, /* raise_l_cornerlip_o */
        {60, {"-114.8", "83.2", "-71.6014", "-223.2", "", "353.2", ""}}, /* raise_r_cornerlip_o */
    };
    char path[512];
    fapfile_read_opts_t o;
    fapfile_t f;
    FILE *diag;
    size_t i, k;
    unsigned flagged[7] = {0};
    (void)state;
    shared_fap_path(path, sizeof path, "crystal-ttvs/7_basic_emotion.fap");
    opts_capture(&o, &diag);
    o.clamp = 0; /* compare as written (F41/F42 are negative there) */
    assert_int_equal(fapfile_load(path, &o, &f), 0);
    assert_int_equal(f.count, 7);
    for (i = 0; i < sizeof table / sizeof table[0]; i++)
        for (k = 0; k < 7; k++) {
            const char *text = table[i].value[k];
            unsigned n = table[i].fap;
            if (!*text) {
                assert_false(pepfap_fap_is_set(&f.frames[k], n));
                assert_int_equal(fapv(&f, k, n), 0);
            } else {
                /* nearest, ties away from zero: sign(x) * floor(|x| + 0.5) */
                double x = strtod(text, NULL);
                long want = x < 0 ? -(long)floor(-x + 0.5) : (long)floor(x + 0.5);
                assert_true(pepfap_fap_is_set(&f.frames[k], n));
                if (fapv(&f, k, n) != want)
                    fail_msg("record %zu F%u: got %ld, table says %s", k, n,
                             (long)fapv(&f, k, n), text);
                flagged[k]++;
            }
        }
    for (k = 0; k < 7; k++) { /* nothing flagged beyond the table */
        unsigned n, count = 0;
        for (n = 1; n <= 68; n++)
            count += (unsigned)pepfap_fap_is_set(&f.frames[k], n);
        assert_int_equal(count, flagged[k]);
    }
    fapfile_free(&f);
    fclose(diag);
}

/* Largest value of FAP n over the frames where it is flagged. */
static int32_t flagged_max(const fapfile_t *f, unsigned n)
{
    int32_t m = INT32_MIN;
    size_t k;
    for (k = 0; k < f->count; k++)
        if (pepfap_fap_is_set(&f->frames[k], n) && f->frames[k].value[n - 1] > m)
            m = f->frames[k].value[n - 1];
    return m;
}

static int32_t flagged_min(const fapfile_t *f, unsigned n)
{
    int32_t m = INT32_MAX;
    size_t k;
    for (k = 0; k < f->count; k++)
        if (pepfap_fap_is_set(&f->frames[k], n) && f->frames[k].value[n - 1] < m)
            m = f->frames[k].value[n - 1];
    return m;
}

static void reads_demo_sequence_with_huge_eyeball_values(void **state)
{
    /* interpolation_emot.fap, spec B.1: 224 frames; F33 reaches 643, F37 408; eyelids F19 -358,
     * F20 -884 and +707; eyeballs F23 600000 and F25 400000 (beyond +-153600 / +-115200).
     * Cross-checked with an awk scan of the file (max 643.019, 407.757, 706.844; min -358.007,
     * -883.555). */
    char path[512];
    fapfile_read_opts_t o;
    fapfile_t f;
    FILE *diag;
    (void)state;
    shared_fap_path(path, sizeof path, "crystal-ttvs/interpolation_emot.fap");
    opts_capture(&o, &diag);
    o.clamp = 0;
    assert_int_equal(fapfile_load(path, &o, &f), 0);
    assert_int_equal(f.count, 224);
    assert_int_equal(f.records, 224);
    assert_int_equal(f.warnings, 0);
    assert_int_equal(flagged_max(&f, 33), 643);
    assert_int_equal(flagged_max(&f, 37), 408);
    assert_int_equal(flagged_min(&f, 19), -358);
    assert_int_equal(flagged_min(&f, 20), -884);
    assert_int_equal(flagged_max(&f, 20), 707);
    assert_int_equal(flagged_max(&f, 23), 600000);
    assert_int_equal(flagged_max(&f, 25), 400000);
    /* frame 0 is a record with an empty mask and a lone frame number */
    assert_memory_equal(f.frames[0].mask, "\0\0\0\0\0\0\0\0\0", 9);
    fapfile_free(&f);

    o.clamp = 1;
    assert_int_equal(fapfile_load(path, &o, &f), 0);
    assert_int_equal(flagged_max(&f, 23), 153600);
    assert_int_equal(flagged_max(&f, 25), 115200);
    assert_int_equal(flagged_max(&f, 33), 643);
    assert_non_null(strstr(diag_text, "FAP 23: 80 values outside -153600..153600 clamped"));
    fapfile_free(&f);
    fclose(diag);
}

static void reads_every_xface_sample(void **state)
{
    /* CRLF, Windows-path name, trailing spaces. Per-file values from an awk scan of each file:
     * record count, largest F19 (a blink reaches 1024, spec B.2), smallest F23. */
    static const struct {
        const char *file;
        size_t frames;
        int32_t f19_max, f23_min;
    } want[] = {
        {"anger.fap", 108, 0, -2686},   {"beg.fap", 107, 1024, -451},
        {"disgust.fap", 107, 1024, -2200}, {"fear.fap", 107, 0, -1927},
        {"happy-for.fap", 107, 1024, -2040}, {"hate.fap", 107, 1024, -2426},
        {"joy.fap", 108, 128, -1085},   {"pride.fap", 107, 1024, -2422},
    };
    size_t i;
    (void)state;
    for (i = 0; i < sizeof want / sizeof want[0]; i++) {
        char path[512], rel[64];
        fapfile_read_opts_t o;
        fapfile_t f;
        FILE *diag;
        snprintf(rel, sizeof rel, "xface/%s", want[i].file);
        shared_fap_path(path, sizeof path, rel);
        opts_capture(&o, &diag);
        assert_int_equal(fapfile_load(path, &o, &f), 0);
        assert_string_equal(f.name, "C:\\Users\\balci\\Work\\FACE\\exml2fap\\files\\TempFile");
        assert_int_equal(f.count, want[i].frames);
        assert_int_equal(f.records, want[i].frames);
        assert_int_equal(f.header_count, (long)want[i].frames);
        assert_int_equal(flagged_max(&f, 19), want[i].f19_max);
        assert_int_equal(flagged_min(&f, 23), want[i].f23_min);
        assert_null(strstr(diag_text, "error"));
        fapfile_free(&f);
        fclose(diag);
    }
}

static void xface_first_record_values(void **state)
{
    /* disgust.fap record 0 (read by eye): mask F3..F18, F23..F26, F31..F42, F48..F63 flagged;
     * values "0 10 10 0 0 10 10 10 10 0 ..." for F3..F12. */
    char path[512];
    fapfile_read_opts_t o;
    fapfile_t f;
    FILE *diag;
    unsigned n;
    (void)state;
    shared_fap_path(path, sizeof path, "xface/disgust.fap");
    opts_capture(&o, &diag);
    assert_int_equal(fapfile_load(path, &o, &f), 0);
    for (n = 1; n <= 68; n++) {
        int on = (n >= 3 && n <= 18) || (n >= 23 && n <= 26) || (n >= 31 && n <= 42) ||
                 (n >= 48 && n <= 63);
        assert_int_equal(pepfap_fap_is_set(&f.frames[0], n), on);
    }
    assert_int_equal(fapv(&f, 0, 3), 0);
    assert_int_equal(fapv(&f, 0, 4), 10);
    assert_int_equal(fapv(&f, 0, 5), 10);
    assert_int_equal(fapv(&f, 0, 6), 0);
    assert_int_equal(fapv(&f, 0, 8), 10);
    assert_int_equal(fapv(&f, 0, 11), 10);
    assert_int_equal(fapv(&f, 0, 12), 0);
    fapfile_free(&f);
    fclose(diag);
}

/* ---- reader: hand-made files ----------------------------------------------------------------- */

static void reads_greta_style_file(void **state)
{
    /* tests/data/greta_single.fap: 69 mask tokens, FAP 1 and FAP 2 as one integer each, a name
     * with spaces (Greta's request id), trailing spaces. */
    fapfile_read_opts_t o;
    fapfile_t f;
    FILE *diag;
    (void)state;
    opts_capture(&o, &diag);
    assert_int_equal(fapfile_load("tests/data/greta_single.fap", &o, &f), 0);
    assert_string_equal(f.name, "C:/greta/output/request 12.fap");
    assert_int_equal(f.count, 2);
    assert_int_equal(f.warnings, 0);
    assert_true(pepfap_fap_is_set(&f.frames[0], 1));
    assert_true(pepfap_fap_is_set(&f.frames[0], 2));
    assert_int_equal(f.frames[0].viseme.select1, 3);
    assert_int_equal(f.frames[0].expression.select1, 1);
    assert_int_equal(fapv(&f, 0, 3), 120);
    assert_int_equal(fapv(&f, 0, 19), -40);
    assert_int_equal(f.frames[1].viseme.select1, 4);
    assert_int_equal(f.frames[1].expression.select1, 2);
    assert_int_equal(fapv(&f, 1, 3), 240);
    assert_int_equal(fapv(&f, 1, 19), -80);
    fapfile_free(&f);
    fclose(diag);
}

static void reads_standard_fap1_fap2_layout(void **state)
{
    /* tests/data/standard_fap12.fap: "0 | 5 9 32 1 | 1 40 3 20 1 0 | 150", version 2.2, 30 fps */
    fapfile_read_opts_t o;
    fapfile_t f;
    FILE *diag;
    (void)state;
    opts_capture(&o, &diag);
    assert_int_equal(fapfile_load("tests/data/standard_fap12.fap", &o, &f), 0);
    assert_true(f.frame_rate == 30.0);
    assert_int_equal(f.count, 1);
    assert_int_equal(f.frames[0].viseme.select1, 5);
    assert_int_equal(f.frames[0].viseme.select2, 9);
    assert_int_equal(f.frames[0].viseme.blend, 32);
    assert_int_equal(f.frames[0].viseme.def, 1);
    assert_int_equal(f.frames[0].expression.select1, 1);
    assert_int_equal(f.frames[0].expression.intensity1, 40);
    assert_int_equal(f.frames[0].expression.select2, 3);
    assert_int_equal(f.frames[0].expression.intensity2, 20);
    assert_int_equal(f.frames[0].expression.init_face, 1);
    assert_int_equal(f.frames[0].expression.def, 0);
    assert_int_equal(fapv(&f, 0, 3), 150);
    assert_int_equal(f.warnings, 0);
    fapfile_free(&f);
    fclose(diag);
}

static void places_records_by_number_zero_or_hold(void **state)
{
    /* tests/data/sparse.fap, lines: 4/5 frame 3 F3=5; 6/7 frame 0 F3=100 F4=7; 9/10 frame 1
     * F3=50; 11/13 frame 1 again F3=60 (wins). Frame 2 has no record. */
    fapfile_read_opts_t o;
    fapfile_t f;
    FILE *diag;
    (void)state;
    opts_capture(&o, &diag);
    o.name = NULL; /* messages name the path */
    assert_int_equal(fapfile_load("tests/data/sparse.fap", &o, &f), 0);
    assert_int_equal(f.count, 4);
    assert_int_equal(f.records, 4);
    assert_int_equal(fapv(&f, 0, 3), 100);
    assert_int_equal(fapv(&f, 0, 4), 7);
    assert_int_equal(fapv(&f, 1, 3), 60);
    assert_int_equal(fapv(&f, 1, 4), 0); /* Xface: unflagged = 0 */
    assert_int_equal(fapv(&f, 2, 3), 0);
    assert_int_equal(fapv(&f, 3, 3), 5);
    assert_memory_equal(f.frames[2].mask, "\0\0\0\0\0\0\0\0\0", 9);
    assert_false(pepfap_fap_is_set(&f.frames[1], 4));
    assert_int_equal(f.warnings, 2);
    assert_non_null(strstr(diag_text, "tests/data/sparse.fap:13: warning: frame 1 was already "
                                      "given at line 10"));
    assert_non_null(strstr(diag_text, "tests/data/sparse.fap:5: warning: frame 2 has no record"));
    fapfile_free(&f);

    o.unflagged = FAPFILE_UNFLAGGED_HOLD;
    assert_int_equal(fapfile_load("tests/data/sparse.fap", &o, &f), 0);
    assert_int_equal(fapv(&f, 0, 3), 100);
    assert_int_equal(fapv(&f, 1, 3), 60);
    assert_int_equal(fapv(&f, 2, 3), 60);
    assert_int_equal(fapv(&f, 3, 3), 5);
    assert_int_equal(fapv(&f, 1, 4), 7);
    assert_int_equal(fapv(&f, 3, 4), 7);
    assert_int_equal(fapv(&f, 3, 5), 0); /* never flagged: 0 */
    assert_false(pepfap_fap_is_set(&f.frames[3], 4)); /* the mask stays what the record said */
    fapfile_free(&f);
    fclose(diag);
}

static void line_ends_lf_crlf_cr_read_alike(void **state)
{
    static const char *const ends[] = {"\n", "\r\n", "\r"};
    size_t i;
    (void)state;
    for (i = 0; i < 3; i++) {
        char text[1024];
        fapfile_read_opts_t o;
        fapfile_t f;
        FILE *diag;
        const char *e = ends[i];
        snprintf(text, sizeof text, "# top%s2.1 x 25 2%s%s%.*s%s0 1%s%s#mid%s%.*s%s1 -2%s", e, e, e,
                 (int)strlen(mask_line(only_f3)) - 1, mask_line(only_f3), e, e, e, e,
                 (int)strlen(mask_line(only_f3)) - 1, mask_line(only_f3), e, e);
        opts_capture(&o, &diag);
        assert_int_equal(read_text(text, &o, &f), 0);
        assert_int_equal(f.count, 2);
        assert_int_equal(fapv(&f, 0, 3), 1);
        assert_int_equal(fapv(&f, 1, 3), 0); /* -2 on a unidirectional FAP: clamped */
        assert_int_equal(f.warnings, 1);
        /* line numbers count LF, CRLF and CR alike: frame 1's value line is line 9 */
        assert_non_null(strstr(diag_text, "t.fap:9: warning: FAP 3: 1 value outside 0..4320"));
        fapfile_free(&f);
        fclose(diag);
    }
}

static void rounds_to_nearest_ties_away_from_zero(void **state)
{
    /* F4 is bidirectional (+-1200): 2.5 -> 3, -2.5 -> -3, 0.4999 -> 0, -0.5 -> -1, 1e2 -> 100,
     * -71.601 -> -72, 353.2 -> 353, 1.5e0 -> 2, +7 -> 7 */
    static const unsigned flags[] = {4, 5, 6, 7, 8, 9, 10, 11, 12, 0};
    static const int32_t want[] = {3, -3, 0, -1, 100, -72, 353, 2, 7};
    char text[512];
    fapfile_read_opts_t o;
    fapfile_t f;
    FILE *diag;
    unsigned i;
    (void)state;
    snprintf(text, sizeof text, "2.1 r 25 1\n%s0 2.5 -2.5 0.4999 -0.5 1e2 -71.601 353.2 1.5e0 +7\n",
             mask_line(flags));
    opts_capture(&o, &diag);
    assert_int_equal(read_text(text, &o, &f), 0);
    for (i = 0; i < 9; i++)
        assert_int_equal(fapv(&f, 0, flags[i]), want[i]);
    assert_int_equal(f.warnings, 0);
    fapfile_free(&f);
    fclose(diag);
}

static void clamp_option_keeps_or_clamps_out_of_range_values(void **state)
{
    char text[512];
    fapfile_read_opts_t o;
    fapfile_t f;
    FILE *diag;
    (void)state;
    snprintf(text, sizeof text, "2.1 r 25 1\n%s0 -1 600000\n", mask_line(f3_f23));
    opts_capture(&o, &diag);
    assert_int_equal(read_text(text, &o, &f), 0);
    assert_int_equal(fapv(&f, 0, 3), 0);
    assert_int_equal(fapv(&f, 0, 23), 153600); /* 1200 x QP 128 */
    assert_int_equal(f.warnings, 2);
    assert_non_null(strstr(diag_text, "t.fap:3: warning: FAP 23: 1 value outside "
                                      "-153600..153600 clamped (first: 600000)"));
    fapfile_free(&f);
    o.clamp = 0;
    assert_int_equal(read_text(text, &o, &f), 0);
    assert_int_equal(fapv(&f, 0, 3), -1);
    assert_int_equal(fapv(&f, 0, 23), 600000);
    assert_int_equal(f.warnings, 0);
    fapfile_free(&f);
    /* without clamping a value must still fit 32 bits */
    snprintf(text, sizeof text, "2.1 r 25 1\n%s0 1 3e9\n", mask_line(f3_f23));
    assert_int_equal(read_text(text, &o, &f), -1);
    assert_non_null(strstr(diag_text, "t.fap:3: error: FAP 23 value '3e9' does not fit 32 bits"));
    fclose(diag);
}

static void header_variants(void **state)
{
    char text[512];
    fapfile_read_opts_t o;
    fapfile_t f;
    FILE *diag;
    (void)state;
    opts_capture(&o, &diag);
    /* fractional frame rate kept as read, spaces in the name kept, unknown version warned,
     * header count differing from the records warned, BOM skipped */
    snprintf(text, sizeof text, "\xEF\xBB\xBF" "3.0   my  face  12.5 5\n%s0 1\n",
             mask_line(only_f3));
    assert_int_equal(read_text(text, &o, &f), 0);
    assert_string_equal(f.name, "my  face");
    assert_true(f.frame_rate == 12.5);
    assert_int_equal(f.header_count, 5);
    assert_int_equal(f.count, 1);
    assert_int_equal(f.warnings, 3);
    assert_non_null(strstr(diag_text, "t.fap:1: warning: UTF-8 byte-order mark skipped"));
    assert_non_null(strstr(diag_text, "t.fap:1: warning: unknown .fap version '3.0'"));
    assert_non_null(strstr(diag_text, "t.fap:1: warning: header says 5 frames; the file has 1 "
                                      "records for frames 0..0"));
    fapfile_free(&f);
    /* a header with no records is a valid empty file */
    assert_int_equal(read_text("2.0 empty 25 0\n", &o, &f), 0);
    assert_int_equal(f.count, 0);
    assert_null(f.frames);
    assert_int_equal(f.warnings, 0);
    fapfile_free(&f);
    fapfile_free(&f); /* twice is harmless */
    assert_int_equal(read_text("2.1 empty 25 3\n# nothing follows\n", &o, &f), 0);
    assert_int_equal(f.warnings, 1);
    assert_non_null(strstr(diag_text, "t.fap:1: warning: header says 3 frames; the file has no "
                                      "records"));
    fapfile_free(&f);
    /* version 2.0: values are taken as they are (no VREng divide-by-20, spec A.5 rule 7) */
    snprintf(text, sizeof text, "2.0 old 25 1\n%s0 200\n", mask_line(only_f3));
    assert_int_equal(read_text(text, &o, &f), 0);
    assert_int_equal(fapv(&f, 0, 3), 200);
    assert_int_equal(f.warnings, 0);
    fapfile_free(&f);
    /* a name longer than the 255-byte field is cut, with a warning */
    {
        char big[700];
        memset(big, 'n', 300);
        snprintf(big + 300, sizeof big - 300, " 25 1\n%s0 1\n", mask_line(only_f3));
        memcpy(big, "2.1 ", 4);
        assert_int_equal(read_text(big, &o, &f), 0);
        assert_int_equal(strlen(f.name), 255);
        assert_non_null(strstr(diag_text, "t.fap:1: warning: name of 296 bytes cut to 255"));
        fapfile_free(&f);
    }
    fclose(diag);
}

/* Broken inputs: each must fail with "t.fap:LINE: error: <text>" and leave *out empty. */
static void expect_error(const char *text, size_t len, const char *message)
{
    fapfile_read_opts_t o;
    fapfile_t f;
    FILE *diag;
    opts_capture(&o, &diag);
    memset(&f, 0x5a, sizeof f);
    if (read_bytes(text, len, &o, &f) != -1)
        fail_msg("no error for '%s'; expected '%s'", text, message);
    if (!strstr(diag_text, message))
        fail_msg("expected '%s' in '%s'", message, diag_text);
    assert_null(f.frames);
    assert_int_equal(f.count, 0);
    fclose(diag);
}

static void broken_files_give_errors_with_line_numbers(void **state)
{
    char text[2048];
    const char *m3 = mask_line(only_f3);
    const char *m323 = mask_line(f3_f23);
    (void)state;
    expect_error("", 0, "t.fap: error: no header line (empty file)");
    expect_error("# only a comment\n\n", 18, "t.fap:2: error: no header line");
    expect_error("2.1 x 25\n", 9, "t.fap:1: error: header has 3 fields");
    expect_error("v2.1 x 25 1\n", 12, "t.fap:1: error: header version 'v2.1' is not a number");
    expect_error("2.1 x fast 1\n", 13, "t.fap:1: error: header frame rate 'fast' is not a positive");
    expect_error("2.1 x 0 1\n", 10, "t.fap:1: error: header frame rate '0' is not a positive");
    expect_error("2.1 x nan 1\n", 12, "t.fap:1: error: header frame rate 'nan'");
    expect_error("2.1 x 25 -1\n", 12, "t.fap:1: error: header frame count '-1'");
    expect_error("2.1 x 25 7.5\n", 13, "t.fap:1: error: header frame count '7.5'");

    snprintf(text, sizeof text, "2.1 x 25 1\n%s0\n", m3);
    expect_error(text, strlen(text), "t.fap:3: error: value line has 0 values after the frame "
                                     "number; its mask flags 1 FAPs");
    snprintf(text, sizeof text, "2.1 x 25 1\n%s0 1 2\n", m3);
    expect_error(text, strlen(text), "t.fap:3: error: value line has 2 values");
    snprintf(text, sizeof text, "2.1 x 25 1\n%s0 1 nan\n", m323);
    expect_error(text, strlen(text), "t.fap:3: error: FAP 23 value 'nan' is not finite");
    snprintf(text, sizeof text, "2.1 x 25 1\n%s0 -inf 1\n", m323);
    expect_error(text, strlen(text), "t.fap:3: error: FAP 3 value '-inf' is not finite");
    snprintf(text, sizeof text, "2.1 x 25 1\n%s0 1 12abc\n", m323);
    expect_error(text, strlen(text), "t.fap:3: error: FAP 23 value '12abc' is not a number");
    snprintf(text, sizeof text, "2.1 x 25 1\n%s0 1 1,5\n", m323);
    expect_error(text, strlen(text), "t.fap:3: error: FAP 23 value '1,5' is not a number");
    snprintf(text, sizeof text, "2.1 x 25 1\n%s-1 1\n", m3);
    expect_error(text, strlen(text), "t.fap:3: error: frame number '-1' is not a non-negative");
    snprintf(text, sizeof text, "2.1 x 25 1\n%s0.5 1\n", m3);
    expect_error(text, strlen(text), "t.fap:3: error: frame number '0.5'");
    snprintf(text, sizeof text, "2.1 x 25 1\n%s100000 1\n", m3);
    expect_error(text, strlen(text), "t.fap:3: error: frame number 100000 is above the limit");
    snprintf(text, sizeof text, "2.1 x 25 1\n%s", m3);
    expect_error(text, strlen(text), "t.fap:2: error: mask line without a value line");

    /* mask token 2, 67 and 70 tokens */
    snprintf(text, sizeof text, "2.1 x 25 1\n0 0 2%s0 1\n", m3 + 5);
    expect_error(text, strlen(text), "t.fap:2: error: mask token 3 (FAP 3) is '2', not 0 or 1");
    snprintf(text, sizeof text, "2.1 x 25 1\n%s0\n", m3 + 2);
    expect_error(text, strlen(text), "t.fap:2: error: mask line has 67 tokens; expected 68");
    snprintf(text, sizeof text, "2.1 x 25 1\n0 0 %s0 1\n", m3);
    expect_error(text, strlen(text), "t.fap:2: error: mask line has 70 tokens");

    /* FAP 1, 2 and 3 flagged: 11 values (4 + 6 + 1) or 3 (Greta: 1 + 1 + 1); 5 fits neither */
    snprintf(text, sizeof text, "2.1 x 25 1\n1 1%s0 1 2 3 4 5\n", m3 + 3);
    expect_error(text, strlen(text), "t.fap:3: error: value line has 5 values after the frame "
                                     "number; its mask expects 11 (FAP 1 as 4 and FAP 2 as 6 "
                                     "values) or 3 (one value each)");
    /* a NUL byte inside a value token */
    snprintf(text, sizeof text, "2.1 x 25 1\n%s0 1x\n", m3);
    text[strlen(text) - 2] = '\0';
    expect_error(text, strlen(text) + 2, "t.fap:3: error: FAP 3 value '1?' is not a number");
}

static void fap1_fap2_fields_are_clamped_to_their_ranges(void **state)
{
    static const unsigned f12[] = {1, 2, 0};
    char text[512];
    fapfile_read_opts_t o;
    fapfile_t f;
    FILE *diag;
    (void)state;
    /* viseme select1 20 > 14; expression intensity1 99 > 63 */
    snprintf(text, sizeof text, "2.1 x 25 1\n%s0 20 1 2 0 1 99 0 0 0 0\n", mask_line(f12));
    opts_capture(&o, &diag);
    assert_int_equal(read_text(text, &o, &f), 0);
    assert_int_equal(f.frames[0].viseme.select1, 14);
    assert_int_equal(f.frames[0].expression.intensity1, 63);
    assert_int_equal(f.warnings, 2);
    assert_non_null(strstr(diag_text, "t.fap:3: warning: viseme_select1 20 outside 0..14"));
    fapfile_free(&f);
    fclose(diag);
}

static void load_reports_a_missing_file(void **state)
{
    fapfile_read_opts_t o;
    fapfile_t f;
    FILE *diag;
    (void)state;
    opts_capture(&o, &diag);
    o.name = NULL;
    assert_int_equal(fapfile_load("tests/data/no-such-file.fap", &o, &f), -1);
    assert_non_null(strstr(diag_text, "tests/data/no-such-file.fap: error: cannot open"));
    assert_null(f.frames);
    fclose(diag);
}

static void load_dash_reads_stdin(void **state)
{
    fapfile_read_opts_t o;
    fapfile_t f;
    FILE *diag;
    (void)state;
    assert_non_null(freopen("tests/data/sparse.fap", "r", stdin));
    opts_capture(&o, &diag);
    o.name = NULL;
    assert_int_equal(fapfile_load("-", &o, &f), 0);
    assert_int_equal(f.count, 4);
    assert_non_null(strstr(diag_text, "<stdin>:13: warning: frame 1 was already given"));
    fapfile_free(&f);
    fclose(diag);
}

static char *load_lines(const char *path, size_t max, unsigned lines, size_t *len);

/* ---- models of the two players' readers (spec A.2), to check what the writer writes --------- */

/* Java's Integer.parseInt on a token: optional '-' (we also allow '+', as Java does), digits. */
static int java_int(const char *t, size_t n)
{
    size_t i = (n > 0 && (t[0] == '-' || t[0] == '+')) ? 1 : 0;
    if (i == n)
        return 0;
    for (; i < n; i++)
        if (t[i] < '0' || t[i] > '9')
            return 0;
    return 1;
}

/* Greta (AnimationParametersFrameParser.readFromFile): line 1 is skipped unread, then strict
 * mask/value line pairs; a blank line ends the read with an error; mask tokens fill slots 1..69;
 * every value is Integer.parseInt, FAP 1 and 2 one token each. Returns the records read, or -1
 * where Greta would log an exception. */
static long greta_model_records(const char *buf, size_t len)
{
    const char *p = memchr(buf, '\n', len), *end = buf + len;
    long records = 0;
    if (!p)
        return -1;
    p++;
    while (p < end) {
        const char *mask_end = memchr(p, '\n', (size_t)(end - p)), *val, *val_end, *t;
        int flags[70] = {0};
        unsigned slots = 0, needed = 0, got = 0;
        if (!mask_end)
            return -1;
        val = mask_end + 1;
        val_end = val < end ? memchr(val, '\n', (size_t)(end - val)) : NULL;
        if (!val_end || mask_end == p || val_end == val)
            return -1; /* missing or blank line */
        for (t = p; t < mask_end;) {
            const char *e = t;
            while (e < mask_end && *e != ' ')
                e++;
            if (e > t) {
                if (!java_int(t, (size_t)(e - t)) || ++slots > 69)
                    return -1;
                flags[slots] = (e - t == 1 && *t == '1');
            }
            t = e + 1;
        }
        for (slots = 1; slots <= 68; slots++)
            needed += (unsigned)flags[slots];
        for (t = val; t < val_end;) {
            const char *e = t;
            while (e < val_end && *e != ' ')
                e++;
            if (e > t) {
                if (!java_int(t, (size_t)(e - t)))
                    return -1;
                got++;
            }
            t = e + 1;
        }
        if (got != 1 + needed)
            return -1;
        records++;
        p = val_end + 1;
    }
    return records;
}

/* Xface (FAPFile::open): token-based (>>), header "version name fps count", then per record 68
 * mask integers (non-zero = present), the frame number used unchecked as an index into `count`
 * pre-allocated frames, 4 tokens for FAP 1, 6 for FAP 2, one atof token per other FAP. Returns
 * the records read, or -1 where Xface would fail or index out of bounds. */
static long xface_model_records(const char *buf, size_t len)
{
    char *text = malloc(len + 1), *tok, *save = NULL;
    long count, records = 0;
    unsigned n;
    assert_non_null(text);
    memcpy(text, buf, len);
    text[len] = '\0';
#define NEXT() (tok = strtok_r(save ? NULL : text, " \t\r\n", &save))
    if (!NEXT() || !NEXT() || !NEXT() || !NEXT()) /* version, name, fps, count */
        goto bad;
    count = strtol(tok, NULL, 10);
    while (NEXT()) {
        int flags[69];
        long frame;
        char *e;
        for (n = 1; n <= 68; n++) {
            if (n > 1 && !NEXT())
                goto bad;
            flags[n] = (int)strtol(tok, &e, 10) != 0;
            if (*e)
                goto bad; /* e.g. a '#' or a float: the stream read fails */
        }
        if (!NEXT())
            goto bad;
        frame = strtol(tok, &e, 10);
        if (*e || frame < 0 || frame >= count)
            goto bad;
        for (n = 1; n <= 68; n++) {
            unsigned k, tokens = n == 1 ? 4u : n == 2 ? 6u : 1u;
            if (!flags[n])
                continue;
            for (k = 0; k < tokens; k++)
                if (!NEXT() || !isfinite(atof(tok)))
                    goto bad;
        }
        records++;
    }
#undef NEXT
    free(text);
    return records;
bad:
    free(text);
    return -1;
}

static void models_accept_the_spec_example_and_reject_real_world_quirks(void **state)
{
    /* the models themselves: the A.4 example plays in both; 7_basic_emotion.fap (floats,
     * comments between records) in neither, as spec B.1 says; a Greta file not in Xface */
    char path[512];
    size_t len;
    char *text;
    (void)state;
    assert_int_equal(greta_model_records(a4_example, sizeof a4_example - 1), 3);
    assert_int_equal(xface_model_records(a4_example, sizeof a4_example - 1), 3);
    shared_fap_path(path, sizeof path, "crystal-ttvs/7_basic_emotion.fap");
    text = load_lines(path, 8192, 1000, &len);
    assert_int_equal(greta_model_records(text, len), -1);
    assert_int_equal(xface_model_records(text, len), -1);
    free(text);
    text = load_lines("tests/data/greta_single.fap", 8192, 1000, &len);
    assert_int_equal(greta_model_records(text, len), 2);
    assert_int_equal(xface_model_records(text, len), -1);
    free(text);
}

/* ---- round trip ----------------------------------------------------------------------------- */

static void round_trip_every_shared_file(void **state)
{
    static const char *const files[] = {
        "crystal-ttvs/7_basic_emotion.fap", "crystal-ttvs/interpolation_emot.fap",
        "xface/anger.fap", "xface/beg.fap", "xface/disgust.fap", "xface/fear.fap",
        "xface/happy-for.fap", "xface/hate.fap", "xface/joy.fap", "xface/pride.fap",
    };
    size_t i;
    (void)state;
    for (i = 0; i < sizeof files / sizeof files[0]; i++) {
        char path[512];
        fapfile_read_opts_t o;
        fapfile_t a, b;
        capture_t c;
        FILE *diag, *in;
        size_t k;
        unsigned n;
        shared_fap_path(path, sizeof path, files[i]);
        opts_capture(&o, &diag);
        assert_int_equal(fapfile_load(path, &o, &a), 0);
        capture_open(&c);
        assert_int_equal(fapfile_write(c.f, &a), 0);
        capture_text(&c);
        /* the written file follows A.3: no '#', no CR, no '.', ends in one LF */
        assert_null(memchr(c.buf, '#', c.len));
        assert_null(memchr(c.buf, '\r', c.len));
        assert_null(strchr(strchr(c.buf, '\n'), '.'));
        assert_int_equal(c.buf[c.len - 1], '\n');
        assert_int_not_equal(c.buf[c.len - 2], '\n');
        /* ... and both players' readers take every record */
        assert_int_equal(greta_model_records(c.buf, c.len), (long)a.count);
        assert_int_equal(xface_model_records(c.buf, c.len), (long)a.count);
        in = fmemopen(c.buf, c.len, "r");
        assert_non_null(in);
        assert_int_equal(fapfile_read(in, &o, &b), 0);
        fclose(in);
        assert_int_equal(b.warnings, 0); /* clamped already, complete, counted */
        assert_int_equal(b.count, a.count);
        assert_int_equal(b.header_count, (long)a.count);
        assert_true(b.frame_rate == 25.0);
        assert_string_equal(b.name, a.name);
        for (k = 0; k < a.count; k++)
            for (n = 3; n <= 68; n++) {
                assert_int_equal(b.frames[k].value[n - 1], a.frames[k].value[n - 1]);
                assert_int_equal(pepfap_fap_is_set(&b.frames[k], n),
                                 pepfap_fap_is_set(&a.frames[k], n));
            }
        fapfile_free(&a);
        fapfile_free(&b);
        capture_close(&c);
        fclose(diag);
    }
}

/* ---- bounded fuzzing ------------------------------------------------------------------------ */

/* Deterministic generator (a 32-bit LCG, Numerical Recipes constants): same inputs every run. */
static uint32_t fuzz_state = 12345u;

static uint32_t fuzz_next(void)
{
    fuzz_state = fuzz_state * 1664525u + 1013904223u;
    return fuzz_state >> 8;
}

static size_t fuzz_below(size_t n)
{
    return n ? (size_t)fuzz_next() % n : 0;
}

/* The first `lines` LF-ended lines of a file (at most `max` bytes). */
static char *load_lines(const char *path, size_t max, unsigned lines, size_t *len)
{
    FILE *in = fopen(path, "rb");
    char *buf = malloc(max);
    int c;
    assert_non_null(in);
    assert_non_null(buf);
    *len = 0;
    while (lines > 0 && *len < max && (c = fgetc(in)) != EOF) {
        buf[(*len)++] = (char)c;
        lines -= c == '\n';
    }
    fclose(in);
    return buf;
}

/* Inserts src[0..n) at buf[at] if it fits (src may point into buf: it is copied first). */
static void insert_bytes(char *buf, size_t *len, size_t cap, size_t at, const char *src, size_t n)
{
    char tmp[512];
    if (at > *len || n > sizeof tmp || n > cap - *len)
        return;
    memcpy(tmp, src, n);
    memmove(buf + at + n, buf + at, *len - at);
    memcpy(buf + at, tmp, n);
    *len += n;
}

/* Applies random edits to buf[0..*len) (capacity cap): mostly one, sometimes two or three. */
static void mutate(char *buf, size_t *len, size_t cap)
{
    static const char *const pieces[] = {
        "nan", "inf", "-inf", "1e999", "-", "+", ".", "99999999999999999999", "#", "\r", "\n",
        "\r\n", " ", "\t", "2", "0", "1", "100000", "99999", "0x10", "1e-400", "-0", "\0",
        "\xff", "2.1 x 25 1\n", "0 0 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 "
        "0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n"};
    size_t edits = fuzz_below(4) ? 1 : 2 + fuzz_below(2), e;
    for (e = 0; e < edits; e++) {
        size_t at = fuzz_below(*len + 1), n;
        switch (fuzz_below(8)) {
        case 0: /* overwrite one byte with any value */
            if (*len)
                buf[fuzz_below(*len)] = (char)fuzz_below(256);
            break;
        case 1: { /* insert a piece */
            size_t k = fuzz_below(sizeof pieces / sizeof pieces[0]);
            n = k == 22 ? 1 : strlen(pieces[k]); /* pieces[22] is one NUL byte */
            insert_bytes(buf, len, cap, at, pieces[k], n);
            break;
        }
        case 2: /* delete up to 40 bytes */
            n = fuzz_below(41);
            if (at + n > *len)
                n = *len - at;
            memmove(buf + at, buf + at + n, *len - at - n);
            *len -= n;
            break;
        case 3: { /* duplicate up to 300 bytes (whole lines, records) */
            size_t from = fuzz_below(*len + 1);
            n = fuzz_below(301);
            if (from + n > *len)
                n = *len - from;
            insert_bytes(buf, len, cap, at, buf + from, n);
            break;
        }
        case 4: /* truncate */
            *len = at;
            break;
        default: /* turn a byte into a digit (keeps the token structure, changes numbers) */
            if (*len)
                buf[fuzz_below(*len)] = (char)('0' + fuzz_below(10));
            break;
        }
    }
}

static void check_read_result(int rc, const fapfile_t *f, int clamp)
{
    size_t k;
    unsigned n;
    if (rc != 0) {
        assert_int_equal(rc, -1);
        assert_null(f->frames);
        assert_int_equal(f->count, 0);
        assert_non_null(strstr(diag_text, "fuzz:"));
        assert_non_null(strstr(diag_text, ": error: "));
        return;
    }
    assert_true((f->count == 0) == (f->frames == NULL));
    assert_true(f->count <= (size_t)FAPFILE_MAX_FRAME_NUMBER + 1u);
    assert_true(f->count == 0 || f->records >= 1);
    assert_true(strlen(f->name) < sizeof f->name);
    assert_true(f->frame_rate > 0.0 && isfinite(f->frame_rate));
    for (k = 0; k < f->count; k++) {
        const pepfap_fap_frame_t *fr = &f->frames[k];
        assert_true(fr->viseme.select1 <= 14 && fr->viseme.select2 <= 14);
        assert_true(fr->viseme.blend <= 63 && fr->viseme.def <= 1);
        assert_true(fr->expression.select1 <= 6 && fr->expression.intensity1 <= 63);
        assert_true(fr->expression.select2 <= 6 && fr->expression.intensity2 <= 63);
        assert_true(fr->expression.init_face <= 1 && fr->expression.def <= 1);
        for (n = 3; clamp && n <= 68; n++) {
            int32_t lo, hi;
            assert_int_equal(pepfap_fap_limits(n, &lo, &hi), PEPFAP_OK);
            if (fr->value[n - 1] < lo || fr->value[n - 1] > hi)
                fail_msg("frame %zu FAP %u = %ld outside %ld..%ld", k, n,
                         (long)fr->value[n - 1], (long)lo, (long)hi);
        }
    }
}

/* Whatever the reader accepted, the writer turns into a file the reader takes back without a
 * single warning, with the same values (the writer does not clamp, issue 10: read back without
 * the reader's clamp). */
static void check_rewrite(const fapfile_t *a)
{
    fapfile_read_opts_t o;
    fapfile_t b;
    capture_t c;
    FILE *diag, *in;
    size_t k;
    unsigned n;
    capture_open(&c);
    assert_int_equal(fapfile_write(c.f, a), 0);
    capture_text(&c);
    assert_int_equal(greta_model_records(c.buf, c.len), (long)a->count);
    assert_int_equal(xface_model_records(c.buf, c.len), (long)a->count);
    opts_capture(&o, &diag);
    o.clamp = 0;
    in = fmemopen(c.buf, c.len, "r");
    assert_non_null(in);
    if (fapfile_read(in, &o, &b) != 0)
        fail_msg("rewritten file rejected: %s", diag_text);
    fclose(in);
    if (b.warnings != 0)
        fail_msg("rewritten file warned: %s", diag_text);
    assert_int_equal(b.count, a->count);
    for (k = 0; k < a->count; k++)
        for (n = 3; n <= 68; n++)
            assert_int_equal(b.frames[k].value[n - 1], a->frames[k].value[n - 1]);
    fapfile_free(&b);
    capture_close(&c);
    fclose(diag);
}

static void fuzzed_inputs_never_crash_and_always_report(void **state)
{
    enum { ITERATIONS = 3000, CAP = 16384 };
    char seeds[4][512];
    char *seed_buf[4];
    size_t seed_len[4], i;
    unsigned accepted = 0, rejected = 0;
    char *buf = malloc(CAP);
    (void)state;
    assert_non_null(buf);
    shared_fap_path(seeds[0], sizeof seeds[0], "crystal-ttvs/7_basic_emotion.fap");
    shared_fap_path(seeds[1], sizeof seeds[1], "xface/anger.fap"); /* header + 6 CRLF records */
    snprintf(seeds[2], sizeof seeds[2], "tests/data/greta_single.fap");
    snprintf(seeds[3], sizeof seeds[3], "tests/data/sparse.fap");
    for (i = 0; i < 4; i++)
        seed_buf[i] = load_lines(seeds[i], 4096, i == 1 ? 13u : 1000u, &seed_len[i]);
    for (i = 0; i < ITERATIONS; i++) {
        size_t s = i % 4, len = seed_len[s];
        fapfile_read_opts_t o;
        fapfile_t f;
        FILE *diag;
        int rc;
        memcpy(buf, seed_buf[s], len);
        mutate(buf, &len, CAP);
        opts_capture(&o, &diag);
        o.name = "fuzz";
        o.clamp = (int)(fuzz_next() & 1u);
        o.unflagged = (fuzz_next() & 1u) ? FAPFILE_UNFLAGGED_HOLD : FAPFILE_UNFLAGGED_ZERO;
        rc = read_bytes(buf, len, &o, &f);
        fclose(diag);
        check_read_result(rc, &f, o.clamp);
        if (rc == 0) {
            accepted++;
            check_rewrite(&f);
        } else {
            rejected++;
        }
        fapfile_free(&f);
    }
    print_message("fuzz: %u accepted, %u rejected\n", accepted, rejected);
    /* both outcomes must be exercised, or the mutations are too mild or too wild */
    assert_true(accepted > ITERATIONS / 20);
    assert_true(rejected > ITERATIONS / 20);
    for (i = 0; i < 4; i++)
        free(seed_buf[i]);
    free(buf);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(writer_matches_spec_example_frame_by_frame),
        cmocka_unit_test(writer_matches_spec_example_whole_file),
        cmocka_unit_test(header_name_becomes_one_printable_token),
        cmocka_unit_test(header_rejects_zero_fps_and_writes_nothing),
        cmocka_unit_test(writer_writes_values_as_they_are),
        cmocka_unit_test(lip_guard_keeps_xface_from_filling_zeros),
        cmocka_unit_test(writer_flags_nonzero_values_and_never_fap1_fap2),
        cmocka_unit_test(write_rounds_the_frame_rate_and_numbers_frames_from_zero),
        cmocka_unit_test(writer_reports_io_errors),
        cmocka_unit_test(reads_lab_targets_with_comments_and_floats),
        cmocka_unit_test(reads_lab_targets_exactly_as_the_spec_table),
        cmocka_unit_test(reads_demo_sequence_with_huge_eyeball_values),
        cmocka_unit_test(reads_every_xface_sample),
        cmocka_unit_test(xface_first_record_values),
        cmocka_unit_test(reads_greta_style_file),
        cmocka_unit_test(reads_standard_fap1_fap2_layout),
        cmocka_unit_test(places_records_by_number_zero_or_hold),
        cmocka_unit_test(line_ends_lf_crlf_cr_read_alike),
        cmocka_unit_test(rounds_to_nearest_ties_away_from_zero),
        cmocka_unit_test(clamp_option_keeps_or_clamps_out_of_range_values),
        cmocka_unit_test(header_variants),
        cmocka_unit_test(broken_files_give_errors_with_line_numbers),
        cmocka_unit_test(fap1_fap2_fields_are_clamped_to_their_ranges),
        cmocka_unit_test(load_reports_a_missing_file),
        cmocka_unit_test(load_dash_reads_stdin),
        cmocka_unit_test(models_accept_the_spec_example_and_reject_real_world_quirks),
        cmocka_unit_test(round_trip_every_shared_file),
        cmocka_unit_test(fuzzed_inputs_never_crash_and_always_report),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
