/* SPDX-License-Identifier: Zlib */
/* The host library's stream input (host/fbaio.h): the decoder loop written once. Streams come
 * from the library's encoder with a known number of frames; the frames fbaio gives are checked
 * against that count, against the decoder fed by hand in one piece, and across piece sizes. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "fbaio.h"
#include "pepfap.h"

#define NFRAMES 40

static uint8_t stream[1u << 16];
static uint16_t work[120000];
static fbaio_t io;

/* Two streams of NFRAMES inter frames each (intra every 10), one after the other. */
static size_t make_streams(uint8_t flags)
{
    size_t pos = 0, len;
    unsigned s, k;
    for (s = 0; s < 2; s++) {
        pepfap_fba_config_t cfg;
        pepfap_fba_enc_t enc;
        pepfap_fba_config_default(&cfg);
        cfg.intra_period = 10;
        cfg.flags = flags;
        assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, work, sizeof work / sizeof work[0]), PEPFAP_OK);
        for (k = 0; k < NFRAMES; k++) {
            pepfap_fap_frame_t f;
            pepfap_fap_clear(&f);
            pepfap_fap_set(&f, 3, (int32_t)(k * 40u));
            pepfap_fap_set(&f, 12, (int32_t)(s * 100u + k * 7u));
            assert_int_equal(pepfap_fba_enc_frame(&enc, &f, stream + pos, sizeof stream - pos, &len), PEPFAP_OK);
            pos += len;
        }
        assert_int_equal(pepfap_fba_enc_end(&enc, stream + pos, sizeof stream - pos, &len), PEPFAP_OK);
        pos += len;
    }
    return pos;
}

typedef struct {
    pepfap_fap_frame_t *frames;
    size_t count, cap;
    unsigned ends, drops;
} got_t;

static int collect(void *ctx, pepfap_err_t r, const pepfap_fap_frame_t *f, const pepfap_fba_dec_info_t *info)
{
    got_t *g = ctx;
    if (r == PEPFAP_FRAME) {
        assert_non_null(f);
        assert_non_null(info);
        return fbaio_push_frame(&g->frames, &g->count, &g->cap, f);
    }
    assert_null(f);
    if (r == PEPFAP_END)
        g->ends++;
    else if (r < 0)
        g->drops++;
    return 0;
}

/* The reference: pepfap_fba_dec fed the whole stream by hand, polled to the end. */
static size_t reference(const uint8_t *data, size_t len, uint8_t flags, pepfap_fap_frame_t *out, size_t max)
{
    static uint8_t buf[1u << 16];
    static pepfap_fba_dec_t dec;
    static uint16_t models[PEPFAP_FBADEC_MODEL_WORDS_MAX];
    pepfap_fba_dec_config_t cfg = {buf, sizeof buf - 1u, 0, models, PEPFAP_FBADEC_MODEL_WORDS_MAX};
    pepfap_fap_frame_t f;
    size_t used, n = 0;
    unsigned guard, ends = 0;
    pepfap_err_t r;
    cfg.flags = flags;
    assert_true(len < sizeof buf);
    assert_int_equal(pepfap_fba_dec_init(&dec, &cfg), PEPFAP_OK);
    assert_int_equal(pepfap_fba_dec_feed(&dec, data, len, &used), PEPFAP_OK);
    assert_int_equal(used, len);
    assert_int_equal(pepfap_fba_dec_finish(&dec), PEPFAP_OK);
    for (guard = 0; guard < 100000u && ends < 3u; guard++) {
        r = pepfap_fba_dec_poll(&dec, &f, NULL);
        if (r == PEPFAP_FRAME && n < max)
            out[n++] = f;
        ends = r == PEPFAP_END ? ends + 1u : 0u;
    }
    return n;
}

static void whole_stream_gives_every_frame_and_end_code(void **state)
{
    static pepfap_fap_frame_t ref[4 * NFRAMES];
    got_t g = {NULL, 0, 0, 0, 0};
    size_t len = make_streams(0), nref, k;
    (void)state;
    assert_int_equal(fbaio_init(&io, 0, 0), 0);
    assert_int_equal(fbaio_run_mem(&io, stream, len, collect, &g), 0);
    assert_true(io.done);
    assert_int_equal(g.count, 2 * NFRAMES); /* what was encoded */
    assert_int_equal(g.ends, 2);            /* one per stream */
    assert_int_equal(g.drops, 0);
    assert_int_equal(fbaio_stats(&io)->bytes_in, len);
    /* after the end: nothing more, however often asked */
    assert_int_equal(fbaio_next(&io, NULL, NULL), PEPFAP_NEED_INPUT);
    assert_int_equal(fbaio_next(&io, NULL, NULL), PEPFAP_NEED_INPUT);
    fbaio_free(&io);
    nref = reference(stream, len, 0, ref, sizeof ref / sizeof ref[0]);
    assert_int_equal(nref, g.count);
    for (k = 0; k < nref; k++)
        assert_memory_equal(&ref[k], &g.frames[k], sizeof ref[k]);
    /* the values the encoder was given (intra frames of the first stream: FAP 3 = 40 k) */
    assert_int_equal(g.frames[0].value[2], 0);
    assert_int_equal(g.frames[10].value[2], 400);
    free(g.frames);
}

/* Pushed a byte at a time, in 7-byte pieces, or whole: the same frames. */
static void pieces_of_any_size_give_the_same_frames(void **state)
{
    static const size_t piece[] = {1, 7, 64, 1u << 16};
    got_t first = {NULL, 0, 0, 0, 0};
    size_t len = make_streams(PEPFAP_FBA_START_CODES | PEPFAP_FBA_INTEGRITY), p;
    (void)state;
    for (p = 0; p < sizeof piece / sizeof piece[0]; p++) {
        got_t g = {NULL, 0, 0, 0, 0};
        size_t off = 0;
        pepfap_fap_frame_t f;
        pepfap_fba_dec_info_t info;
        pepfap_err_t r;
        assert_int_equal(fbaio_init(&io, PEPFAP_FBADEC_INTEGRITY, 512), 0);
        while (!io.done) {
            size_t n = len - off < piece[p] ? len - off : piece[p];
            if (n == 0)
                fbaio_finish(&io);
            fbaio_push(&io, stream + off, n);
            off += n;
            while ((r = fbaio_next(&io, &f, &info)) != PEPFAP_NEED_INPUT)
                assert_int_equal(collect(&g, r, r == PEPFAP_FRAME ? &f : NULL, r == PEPFAP_FRAME ? &info : NULL), 0);
        }
        fbaio_free(&io);
        assert_int_equal(g.count, 2 * NFRAMES);
        assert_int_equal(g.ends, 2);
        if (p == 0) {
            first = g;
            continue;
        }
        assert_memory_equal(first.frames, g.frames, g.count * sizeof *g.frames);
        free(g.frames);
    }
    free(first.frames);
}

/* push, finish, then next: finish waits for the pushed bytes. */
static void finish_before_the_bytes_are_in(void **state)
{
    got_t g = {NULL, 0, 0, 0, 0};
    size_t len = make_streams(0);
    pepfap_fap_frame_t f;
    pepfap_err_t r;
    (void)state;
    assert_int_equal(fbaio_init(&io, 0, 0), 0);
    fbaio_push(&io, stream, len);
    fbaio_finish(&io);
    while ((r = fbaio_next(&io, &f, NULL)) != PEPFAP_NEED_INPUT)
        if (r == PEPFAP_FRAME)
            g.count++;
    assert_int_equal(g.count, 2 * NFRAMES);
    fbaio_free(&io);
}

/* fbaio_run from a FILE; a directory is a read error. A damaged stream's drops reach the sink. */
static void run_reads_a_file_and_reports_read_errors(void **state)
{
    got_t g = {NULL, 0, 0, 0, 0};
    size_t len = make_streams(PEPFAP_FBA_START_CODES | PEPFAP_FBA_INTEGRITY);
    FILE *f = tmpfile(), *dir;
    (void)state;
    assert_non_null(f);
    stream[len / 3] ^= 0x10u; /* one bit: the CRC drops that frame (and waits for an intra frame) */
    assert_int_equal(fwrite(stream, 1, len, f), len);
    rewind(f);
    assert_int_equal(fbaio_init(&io, PEPFAP_FBADEC_INTEGRITY, 0), 0);
    assert_int_equal(fbaio_run(&io, f, "test", "tmp", collect, &g), 0);
    fclose(f);
    assert_true(g.drops >= 1);
    assert_true(g.count < 2 * NFRAMES && g.count >= NFRAMES);
    assert_int_equal(fbaio_stats(&io)->errors, g.drops);
    fbaio_free(&io);
    free(g.frames);
    dir = fbaio_open("test", "/", NULL);
    assert_non_null(dir);
    assert_int_equal(fbaio_init(&io, 0, 0), 0);
    assert_int_equal(fbaio_run(&io, dir, "test", "/", collect, &g), -1);
    fbaio_free(&io);
    fbaio_close(dir);
    assert_null(fbaio_open("test", "/nonexistent/x.fba", NULL));
}

/* The sink's non-zero value stops the run and comes back. */
static int stop_at_third(void *ctx, pepfap_err_t r, const pepfap_fap_frame_t *f, const pepfap_fba_dec_info_t *info)
{
    unsigned *n = ctx;
    (void)f;
    (void)info;
    return r == PEPFAP_FRAME && ++*n == 3 ? 42 : 0;
}

static void sink_stops_the_run(void **state)
{
    unsigned n = 0;
    size_t len = make_streams(0);
    (void)state;
    assert_int_equal(fbaio_init(&io, 0, 0), 0);
    assert_int_equal(fbaio_run_mem(&io, stream, len, stop_at_third, &n), 42);
    assert_int_equal(n, 3);
    fbaio_free(&io);
}

/* Object start codes of the standard (0x000001BA, the old 0x00000101) and nothing else. */
static void stream_sniffing(void **state)
{
    static const unsigned char obj[] = {0, 0, 1, 0xBA, 0x80}, old[] = {0, 0, 1, 0x01}, plane[] = {0, 0, 1, 0xBB},
                               fap[] = "2.1 x 25 3\n", track[] = "# pepfap PEP track 1: fps 25\n";
    (void)state;
    assert_true(fbaio_is_stream(obj, sizeof obj));
    assert_true(fbaio_is_stream(old, sizeof old));
    assert_false(fbaio_is_stream(obj, 3));
    assert_false(fbaio_is_stream(plane, sizeof plane));
    assert_false(fbaio_is_stream(fap, sizeof fap - 1));
    assert_false(fbaio_is_stream(track, sizeof track - 1));
}

/* A whole file, NUL-terminated; the growable array keeps every frame. */
static void read_all_and_push_frame(void **state)
{
    char path[] = "/tmp/test_fbaio_XXXXXX";
    int fd = mkstemp(path);
    FILE *f;
    unsigned char *data;
    size_t len = 0, i, count = 0, cap = 0;
    pepfap_fap_frame_t *frames = NULL, fr;
    (void)state;
    assert_true(fd >= 0);
    f = fdopen(fd, "wb");
    assert_non_null(f);
    for (i = 0; i < 200000; i++)
        fputc((int)(i * 7u & 0xFFu), f);
    fclose(f);
    data = fbaio_read_all("test", path, NULL, &len);
    remove(path);
    assert_non_null(data);
    assert_int_equal(len, 200000);
    for (i = 0; i < len; i++)
        if (data[i] != (unsigned char)(i * 7u & 0xFFu))
            fail_msg("byte %zu", i);
    assert_int_equal(data[len], 0);
    free(data);
    assert_null(fbaio_read_all("test", "/nonexistent/x", NULL, &len));
    for (i = 0; i < 1000; i++) {
        pepfap_fap_clear(&fr);
        pepfap_fap_set(&fr, 3, (int32_t)i);
        assert_int_equal(fbaio_push_frame(&frames, &count, &cap, &fr), 0);
    }
    assert_int_equal(count, 1000);
    assert_true(cap >= count);
    for (i = 0; i < count; i++)
        assert_int_equal(frames[i].value[2], (int32_t)i);
    free(frames);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(whole_stream_gives_every_frame_and_end_code),
        cmocka_unit_test(pieces_of_any_size_give_the_same_frames),
        cmocka_unit_test(finish_before_the_bytes_are_in),
        cmocka_unit_test(run_reads_a_file_and_reports_read_errors),
        cmocka_unit_test(sink_stops_the_run),
        cmocka_unit_test(stream_sniffing),
        cmocka_unit_test(read_all_and_push_frame),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
