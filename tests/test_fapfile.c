/* ASCII .fap reader and writer (tools/pepfap/fapfile.c), against
 * ../shared/spec/fap-files-and-data.md Part A and the real files in ../shared/data/fap/. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fapfile.h"
#include "pepfap.h"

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

static void writer_clamps_to_the_fap_limits(void **state)
{
    /* Limits from mpeg4-fap-coding.md section 2 (intra span at fap_quant 1, min 0 if U):
     * F3 open_jaw U 0..4320; F19 +-1080; F23 +-153600 (1200 x QP 128); F47 tongue_roll U
     * 0..552960 (1080 x 512); F63 +-720 (680 rounded up to 720 by the decoder); F5 +-3720. */
    static const unsigned flags[] = {3, 5, 19, 23, 47, 63};
    static const long want[] = {0, 3720, -1080, 153600, 552960, 720};
    capture_t c;
    pepfap_fap_frame_t f;
    char expect[512];
    (void)state;
    pepfap_fap_clear(&f);
    pepfap_fap_set(&f, 3, -50);
    pepfap_fap_set(&f, 5, 3720);
    pepfap_fap_set(&f, 19, -2000);
    pepfap_fap_set(&f, 23, 600000);
    pepfap_fap_set(&f, 47, 2000000000);
    pepfap_fap_set(&f, 63, 721);
    expected_record(expect, sizeof expect, 7, flags, want, 6);
    capture_open(&c);
    assert_int_equal(fapfile_write_frame(c.f, 7, &f), 0);
    assert_string_equal(capture_text(&c), expect);
    capture_close(&c);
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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(writer_matches_spec_example_frame_by_frame),
        cmocka_unit_test(writer_matches_spec_example_whole_file),
        cmocka_unit_test(header_name_becomes_one_printable_token),
        cmocka_unit_test(header_rejects_zero_fps_and_writes_nothing),
        cmocka_unit_test(writer_clamps_to_the_fap_limits),
        cmocka_unit_test(writer_flags_nonzero_values_and_never_fap1_fap2),
        cmocka_unit_test(write_rounds_the_frame_rate_and_numbers_frames_from_zero),
        cmocka_unit_test(writer_reports_io_errors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
