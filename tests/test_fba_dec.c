/* SPDX-License-Identifier: Zlib */
/*
 * Streaming FBA decoder: bit reader, stuffing filter, arithmetic decoder, every syntax element
 * and every error on hand-made streams (tests/fba_testenc.h writes them from the spec alone),
 * streaming in pieces of any size, resynchronisation, the halving path.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <cmocka.h>

#include "pepfap.h"
#include "../src/fba_dec_internal.h"
#include "fba_testenc.h"

static uint16_t model_mem[PEPFAP_FBADEC_MODEL_WORDS_MAX];

/* ---- a decoder run: every poll() result and frame, for a given way of cutting the input ---- */
#define MAX_EVENTS 20000

typedef struct {
    int result[MAX_EVENTS];     /* poll() results other than NEED_INPUT */
    pepfap_fap_frame_t frame[MAX_EVENTS];
    pepfap_fba_dec_info_t info[MAX_EVENTS];
    size_t n;                   /* events */
    size_t frames;
    pepfap_fba_dec_stats_t stats;
} run_t;

static run_t run_a, run_b;

/* piece == 0: all at once; piece > 0: pieces of that size; piece < 0: random sizes 1..-piece. */
static void run_decoder(const uint8_t *data, size_t len, long piece, uint8_t flags, uint16_t buf_size,
                        run_t *out)
{
    static uint8_t buf[4096];
    static pepfap_fba_dec_t dec;
    pepfap_fba_dec_config_t cfg;
    pepfap_fap_frame_t f;
    pepfap_fba_dec_info_t info;
    size_t off = 0;
    unsigned seed = 12345u;
    int finished = 0, stalls = 0;
    memset(out, 0, sizeof *out);
    cfg.buf = buf;
    cfg.buf_size = buf_size;
    cfg.flags = flags;
    cfg.model_mem = model_mem;
    cfg.model_words = PEPFAP_FBADEC_MODEL_WORDS_MAX;
    assert_int_equal(pepfap_fba_dec_init(&dec, &cfg), PEPFAP_OK);
    for (;;) {
        pepfap_err_t r;
        if (off < len) {
            size_t want = len - off, used;
            if (piece > 0 && (size_t)piece < want)
                want = (size_t)piece;
            if (piece < 0) {
                seed = seed * 1103515245u + 12345u;
                size_t k = 1u + (seed >> 16) % (size_t)(-piece);
                if (k < want)
                    want = k;
            }
            assert_int_equal(pepfap_fba_dec_feed(&dec, data + off, want, &used), PEPFAP_OK);
            off += used;
            /* A full buffer that poll() cannot empty would deadlock the caller's loop. */
            if (used == 0u)
                stalls++;
            else
                stalls = 0;
            assert_true(stalls < 3);
        } else if (!finished) {
            assert_int_equal(pepfap_fba_dec_finish(&dec), PEPFAP_OK);
            finished = 1;
        }
        for (;;) {
            r = pepfap_fba_dec_poll(&dec, &f, &info);
            if (r == PEPFAP_NEED_INPUT)
                break;
            if (r == PEPFAP_END && out->n && out->result[out->n - 1] == PEPFAP_END) {
                if (finished && off == len)
                    goto done; /* the end code, then the end of the input: one event */
                continue;
            }
            assert_true(out->n < MAX_EVENTS);
            out->result[out->n] = r;
            if (r == PEPFAP_FRAME) {
                out->frame[out->n] = f;
                out->info[out->n] = info;
                out->frames++;
            }
            out->n++;
            if (r == PEPFAP_END && finished && off == len)
                goto done;
        }
        assert_false(finished && off == len); /* after finish() poll never says NEED_INPUT */
    }
done:
    out->stats = *pepfap_fba_dec_stats(&dec);
}

static void assert_runs_equal(const run_t *a, const run_t *b)
{
    size_t i;
    assert_int_equal(a->n, b->n);
    for (i = 0; i < a->n; i++) {
        assert_int_equal(a->result[i], b->result[i]);
        if (a->result[i] == PEPFAP_FRAME) {
            assert_memory_equal(&a->frame[i], &b->frame[i], sizeof a->frame[i]);
            assert_memory_equal(&a->info[i], &b->info[i], sizeof a->info[i]);
        }
    }
}

/* Whole, 1-byte pieces, 2-byte, 7-byte and random pieces must all decode alike. */
static void run_all_ways(const uint8_t *data, size_t len, uint8_t flags)
{
    static const long pieces[] = {1, 2, 7, -13, -300};
    size_t k;
    run_decoder(data, len, 0, flags, 4096, &run_a);
    for (k = 0; k < sizeof pieces / sizeof pieces[0]; k++) {
        run_decoder(data, len, pieces[k], flags, 4096, &run_b);
        assert_runs_equal(&run_a, &run_b);
    }
}

static size_t bits_to_bytes(const char *bits, uint8_t *out)
{
    size_t n = 0;
    memset(out, 0, 64);
    for (; *bits; bits++) {
        if (*bits != '0' && *bits != '1')
            continue;
        if (*bits == '1')
            out[n >> 3] = (uint8_t)(out[n >> 3] | (0x80u >> (n & 7u)));
        n++;
    }
    return (n + 7u) / 8u;
}

/* ---- bit reader, stuffing filter, rewind ---- */
static void bit_reader_fields_and_short_reads(void **state)
{
    static const uint8_t d[] = {0xA5, 0x0F};
    fba_bitr_t r;
    int ok;
    (void)state;
    fba_bitr_init(&r, d, 2, 0);
    assert_int_equal(fba_bitr_bit(&r), 1);
    assert_int_equal(fba_bitr_bits(&r, 3), 2);     /* 010 */
    assert_int_equal(fba_bitr_bits(&r, 8), 0x50);  /* 0101 0000 */
    assert_int_equal(r.short_read, 0);
    assert_int_equal(fba_bitr_bits(&r, 6), 0x3C);  /* 1111 then 2 missing bits read as 0 */
    assert_int_equal(r.short_read, 1);
    assert_int_equal(fba_bitr_next_aligned(0), 8);  /* aligned: a whole stuffing byte */
    assert_int_equal(fba_bitr_next_aligned(3), 8);
    assert_int_equal(fba_bitr_next_aligned(15), 16);
    (void)fba_bitr_peek32_at(&r, 0, &ok);
    assert_int_equal(ok, 0);
}

static void stuffing_bit_is_swallowed_or_rejected(void **state)
{
    /* 22 zeros, the stuffing '1', then a coded '1': 0000 0000 0000 0000 0000 0011 */
    static const uint8_t good[] = {0x00, 0x00, 0x03};
    /* 22 zeros, then '0' where the stuffing '1' must be */
    static const uint8_t bad[] = {0x00, 0x00, 0x01};
    fba_bitr_t r;
    unsigned b, i;
    (void)state;
    fba_bitr_init(&r, good, 3, 0);
    for (i = 0; i < 22; i++) {
        assert_int_equal(fba_bitr_coded_bit(&r, &b), PEPFAP_OK);
        assert_int_equal(b, 0);
    }
    assert_int_equal(fba_bitr_coded_bit(&r, &b), PEPFAP_OK);
    assert_int_equal(b, 1);
    assert_int_equal(r.pos, 24); /* the stuffing bit was read and dropped */
    fba_bitr_init(&r, bad, 3, 0);
    for (i = 0; i < 22; i++)
        assert_int_equal(fba_bitr_coded_bit(&r, &b), PEPFAP_OK);
    assert_int_equal(fba_bitr_coded_bit(&r, &b), PEPFAP_ERR_STUFFING);
}

/* Random symbols through the spec's encoder, back through the decoder with uniform and adaptive
 * models, many long zero runs (symbols at the bottom of a wide table emit ~12 zeros each), then
 * the 14-bit rewind must land exactly on the raw field written after the flush. */
static void arith_round_trip_with_stuffing_and_rewind(void **state)
{
    static tm_t me, md;
    tw_t w;
    te_t e;
    fba_bitr_t r;
    fba_arith_dec_t ad;
    uint32_t syms[400], i, seed = 7u, seg;
    (void)state;
    tw_init(&w, 1 << 16);
    for (seg = 0; seg < 3; seg++) {
        tm_reset(&me, 41);
        te_start(&e, &w);
        for (i = 0; i < 400; i++) {
            seed = seed * 1664525u + 1013904223u;
            syms[i] = (i % 3 != 2) ? 3720u : (seed >> 8) % 3721u; /* 3720: the bottom interval */
            if (i % 5 == 4)
                te_model(&e, &w, &me, (seed >> 4) % 41u);
            else
                te_uniform(&e, &w, syms[i], 3721);
        }
        te_flush(&e, &w);
        tw_putn(&w, 0xBEEFu, 16);
    }
    assert_true(w.last_stuff != 0); /* the stream really contains stuffing */
    fba_bitr_init(&r, w.buf, tw_bytes(&w), 0);
    seed = 7u;
    for (seg = 0; seg < 3; seg++) {
        tm_reset(&md, 41);
        assert_int_equal(fba_arith_dec_reset(&ad, &r), PEPFAP_OK);
        for (i = 0; i < 400; i++) {
            int32_t cum;
            seed = seed * 1664525u + 1013904223u;
            if (i % 5 == 4) {
                uint32_t want = (seed >> 4) % 41u, total = tm_cumul(&md, 0), s = 0;
                cum = fba_arith_dec_target(&ad, total);
                assert_true(cum >= 0);
                while (tm_cumul(&md, s + 1) > (uint32_t)cum)
                    s++;
                assert_int_equal(s, want);
                assert_int_equal(fba_arith_dec_consume(&ad, &r, tm_cumul(&md, s), tm_cumul(&md, s + 1), total),
                                 PEPFAP_OK);
                tm_update(&md, s);
            } else {
                uint32_t want = (i % 3 != 2) ? 3720u : (seed >> 8) % 3721u;
                cum = fba_arith_dec_target(&ad, 3721);
                assert_true(cum >= 0);
                assert_int_equal(3721u - (uint32_t)cum - 1u, want);
                assert_int_equal(fba_arith_dec_consume(&ad, &r, 3721u - want, 3720u - want, 3721), PEPFAP_OK);
            }
        }
        fba_bitr_rewind_segment(&r);
        assert_int_equal(fba_bitr_bits(&r, 16), 0xBEEFu);
    }
    assert_int_equal(r.short_read, 0);
    (void)syms;
    tw_free(&w);
}

static void arith_rejects_a_code_outside_the_interval(void **state)
{
    fba_arith_dec_t ad = {100u, 200u, 300u};
    (void)state;
    assert_int_equal(fba_arith_dec_target(&ad, 10), PEPFAP_ERR_SYMBOL);
    ad.code = 50u;
    assert_int_equal(fba_arith_dec_target(&ad, 10), PEPFAP_ERR_SYMBOL);
    ad.code = 150u;
    assert_true(fba_arith_dec_target(&ad, 10) >= 0);
    assert_int_equal(fba_arith_dec_consume(&ad, NULL, 3, 3, 10), PEPFAP_ERR_SYMBOL); /* empty */
}

/* ---- the smallest stream, bit by bit ---- */
/* Object start code, then one intra frame that codes nothing, then the end code:
 *   1 01 0 0 0      is_intra, fba_object_mask = 1 (FAP), no frame rate, no time code, no skip
 *   00001           fap_quant 1
 *   100 x 10        per group: marker '1', fap_mask_type 0
 *   0 0 0000        suggested_gender, coding_type 0, four range flags 0
 *   01              the empty low-level segment: the flush of 5.7 [derived]
 *   0 111111        next_start_code stuffing to the byte boundary (49 bits so far, +7)
 *   0x000001B1      end code */
static void smallest_stream_by_hand(void **state)
{
    uint8_t s[64];
    size_t n = 0;
    static const uint8_t head[] = {0x00, 0x00, 0x01, 0xBA};
    uint8_t body[64];
    size_t nb = bits_to_bytes("101000 00001 100100100100100100100100100100 0 0 0000 01 0111111"
                              "00000000 00000000 00000001 10110001", body);
    (void)state;
    memcpy(s, head, 4);
    memcpy(s + 4, body, nb);
    n = 4 + nb;
    assert_int_equal(n, 15);
    run_all_ways(s, n, 0);
    assert_int_equal(run_a.n, 2);
    assert_int_equal(run_a.result[0], PEPFAP_FRAME);
    assert_int_equal(run_a.result[1], PEPFAP_END);
    assert_int_equal(run_a.info[0].is_intra, 1);
    assert_int_equal(run_a.info[0].bits, 49);
    assert_int_equal(run_a.info[0].fps_milli, 30000); /* DEF_FRAME_RATE until a rate is sent */
    assert_memory_equal(run_a.frame[0].mask, "\0\0\0\0\0\0\0\0\0", 9);
    assert_int_equal(run_a.stats.frames, 1);
    assert_int_equal(run_a.stats.errors, 0);
    assert_int_equal(run_a.stats.end_codes, 1);
}

/* ---- streams from the test writer ---- */
static tw_t W;
static tst_t ST;
static tfr_t F;

static void begin(uint32_t object_code)
{
    tw_init(&W, 1u << 20);
    tst_init(&ST);
    tfr_clear(&F);
    tw_putn(&W, object_code, 32);
}

static void finish_stream(void)
{
    tw_start_code(&W, 0x000001B1u);
}

static void end_test(void)
{
    tw_free(&W);
    tst_free(&ST);
}

static void set_bit(uint8_t *mask, unsigned i)
{
    mask[i >> 3] = (uint8_t)(mask[i >> 3] | (1u << (i & 7u)));
}

/* Spec 8.5 worked example: open_jaw (FAP 3), fap_quant 1, QP 4: intra 250 -> level 63 (symbol
 * 1143 of 2161) -> 252; inter diff level 3 (symbol 363 of 721) -> 264. */
static void worked_example_intra_then_inter(void **state)
{
    (void)state;
    begin(0x000001BAu);
    set_bit(F.mask, 2);
    F.has_rate = 1;
    F.rate = 25;
    F.level[2] = 63;
    tw_frame(&W, &ST, &F, 1);
    F.level[2] = 3;
    tw_frame(&W, &ST, &F, 0);
    F.level[2] = -360; /* the inter range's bottom: symbol 0 */
    tw_frame(&W, &ST, &F, 0);
    finish_stream();
    run_all_ways(W.buf, tw_bytes(&W), 0);
    assert_int_equal(run_a.n, 4);
    assert_int_equal(run_a.frame[0].value[2], 252);
    assert_int_equal(run_a.frame[1].value[2], 264);
    assert_int_equal(run_a.frame[2].value[2], 264 - 1440);
    assert_int_equal(run_a.frame[0].mask[0], 0x04);
    assert_int_equal(run_a.frame[1].mask[0], 0x04);
    assert_int_equal(run_a.info[0].is_intra, 1);
    assert_int_equal(run_a.info[1].is_intra, 0);
    assert_int_equal(run_a.info[0].fps_milli, 25000);
    assert_int_equal(run_a.info[1].time_ms, 40);
    assert_int_equal(run_a.info[2].time_ms, 80);
    assert_int_equal(run_a.result[3], PEPFAP_END);
    end_test();
}

/* Plane start codes before frames, old start-code values, and no start codes at all. */
static void start_code_variants(void **state)
{
    int variant;
    (void)state;
    for (variant = 0; variant < 3; variant++) {
        uint32_t plane = variant == 1 ? 0x00000103u : 0x000001BBu;
        int k;
        begin(variant == 1 ? 0x00000101u : 0x000001BAu);
        set_bit(F.mask, 2);
        set_bit(F.mask, 47); /* head_pitch, QP 170 */
        for (k = 0; k < 6; k++) {
            if (variant != 2)
                tw_start_code(&W, plane);
            F.level[2] = k * 10 - 20;
            F.level[47] = -k;
            tw_frame(&W, &ST, &F, k % 3 == 0);
        }
        finish_stream();
        run_all_ways(W.buf, tw_bytes(&W), 0);
        assert_int_equal(run_a.n, 7);
        {
            int32_t v3 = 0, v48 = 0;
            for (k = 0; k < 6; k++) {
                assert_int_equal(run_a.result[k], PEPFAP_FRAME);
                v3 = (k % 3 == 0) ? (k * 10 - 20) * 4 : v3 + (k * 10 - 20) * 4;
                v48 = (k % 3 == 0) ? -k * 170 : v48 - k * 170;
                assert_int_equal(run_a.frame[k].value[2], v3);
                assert_int_equal(run_a.frame[k].value[47], v48);
                assert_int_equal(run_a.info[k].start_code, variant != 2);
            }
        }
        assert_int_equal(run_a.result[6], PEPFAP_END);
        end_test();
    }
}

/* FAP 1 and FAP 2 segments with their raw bits; intra and inter; fap_quant 2 (B = 32). */
static void viseme_and_expression(void **state)
{
    (void)state;
    begin(0x000001BAu);
    set_bit(F.mask, 0);
    set_bit(F.mask, 1);
    set_bit(F.mask, 5);
    F.fq = 2;
    F.sub[0] = 14;  /* viseme select1 */
    F.sub[1] = 3;
    F.sub[2] = 32;  /* blend level 32 = B: value 64, output clamped to 63 */
    F.sub[3] = 6;   /* expression select1: surprise */
    F.sub[4] = 20;  /* intensity1 -> 40 */
    F.sub[5] = 1;
    F.sub[6] = 0;
    F.vdef = 1;
    F.init_face = 1;
    F.edef = 0;
    F.level[5] = -7;
    tw_frame(&W, &ST, &F, 1);
    F.sub[0] = -14; /* inter: differences */
    F.sub[1] = 2;
    F.sub[2] = -10;
    F.sub[3] = -6;
    F.sub[4] = 11;
    F.sub[5] = 5;
    F.sub[6] = 3;
    F.vdef = 0;
    F.init_face = 0;
    F.edef = 1;
    F.level[5] = 1;
    tw_frame(&W, &ST, &F, 0);
    finish_stream();
    run_all_ways(W.buf, tw_bytes(&W), 0);
    assert_int_equal(run_a.n, 3);
    assert_int_equal(run_a.frame[0].viseme.select1, 14);
    assert_int_equal(run_a.frame[0].viseme.select2, 3);
    assert_int_equal(run_a.frame[0].viseme.blend, 63);
    assert_int_equal(run_a.frame[0].viseme.def, 1);
    assert_int_equal(run_a.frame[0].expression.select1, 6);
    assert_int_equal(run_a.frame[0].expression.intensity1, 40);
    assert_int_equal(run_a.frame[0].expression.select2, 1);
    assert_int_equal(run_a.frame[0].expression.intensity2, 0);
    assert_int_equal(run_a.frame[0].expression.init_face, 1);
    assert_int_equal(run_a.frame[0].expression.def, 0);
    assert_int_equal(run_a.frame[0].value[5], -7 * 4); /* QP 2 x fap_quant 2 */
    assert_int_equal(run_a.frame[1].viseme.select1, 0);
    assert_int_equal(run_a.frame[1].viseme.select2, 5);
    assert_int_equal(run_a.frame[1].viseme.blend, 64 - 20); /* internal 64, not the clamped 63 */
    assert_int_equal(run_a.frame[1].viseme.def, 0);
    assert_int_equal(run_a.frame[1].expression.select1, 0);
    assert_int_equal(run_a.frame[1].expression.intensity1, 62);
    assert_int_equal(run_a.frame[1].expression.select2, 6);
    assert_int_equal(run_a.frame[1].expression.intensity2, 6);
    assert_int_equal(run_a.frame[1].expression.def, 1);
    assert_int_equal(run_a.frame[1].value[5], -6 * 4);
    /* FAP 6 coded, FAP 7 filled from it by the left/right interpolation (on by default) */
    assert_int_equal(run_a.frame[1].mask[0], 0x63);
    assert_int_equal(run_a.frame[1].value[6], -6 * 4);
    end_test();
}

/* Frame rate with fraction and NTSC offset, time code, skip chunks 15 + 5. */
static void time_fields(void **state)
{
    (void)state;
    begin(0x000001BAu);
    set_bit(F.mask, 2);
    F.has_rate = 1;
    F.rate = 30;
    F.offs = 1; /* 30 x 1000/1001 = 29.97 fps */
    tw_frame(&W, &ST, &F, 1);
    tw_frame(&W, &ST, &F, 0);
    tw_frame(&W, &ST, &F, 0);
    tw_frame(&W, &ST, &F, 0);
    F.skip_chunks = 2;
    F.chunk[0] = 15;
    F.chunk[1] = 5;
    tw_frame(&W, &ST, &F, 0);
    F.skip_chunks = 0;
    F.has_rate = 1;
    F.rate = 12;
    F.frac = 8; /* 12.5 fps */
    F.offs = 0;
    F.has_tc = 1;
    F.hh = 1;
    F.mm = 2;
    F.ss = 3;
    F.tc_marker = 1;
    tw_frame(&W, &ST, &F, 1);
    F.has_tc = 0;
    tw_frame(&W, &ST, &F, 0);
    finish_stream();
    run_all_ways(W.buf, tw_bytes(&W), 0);
    assert_int_equal(run_a.n, 8);
    assert_int_equal(run_a.info[0].fps_milli, 29970); /* 30000000 / 1001, truncated */
    /* period 1001/30 ms: 33.37, 66.73, 100.1 -> 33, 66, 100 */
    assert_int_equal(run_a.info[0].time_ms, 0);
    assert_int_equal(run_a.info[1].time_ms, 33);
    assert_int_equal(run_a.info[2].time_ms, 66);
    assert_int_equal(run_a.info[3].time_ms, 100);
    /* skip 20: 21 periods later, frame 24: 24 * 1001 / 30 = 800.8 */
    assert_int_equal(run_a.info[4].skipped, 20);
    assert_int_equal(run_a.info[4].number, 24);
    assert_int_equal(run_a.info[4].time_ms, 800);
    assert_int_equal(run_a.info[5].time_ms, 3723000); /* 1 h 2 min 3 s */
    assert_int_equal(run_a.info[5].fps_milli, 12500);
    assert_int_equal(run_a.info[6].time_ms, 3723080);
    end_test();
}

/* Range tables: sent ranges limit the symbols, the defaults are computed once (5.5, 14.4). */
static void range_tables_and_defaults_once(void **state)
{
    (void)state;
    begin(0x000001BAu);
    set_bit(F.mask, 2);
    set_bit(F.mask, 3);
    set_bit(F.mask, 30); /* FAP 31: group 4, the marker layout differs per group */
    F.tflags[0] = 1;
    F.tv[0][2] = 2;  /* FAP 3 intra max 120 levels; min stays at the default -1080 */
    F.tv[0][3] = 31; /* FAP 4: 1860 */
    F.tv[0][30] = 1;
    F.tflags[3] = 1;
    F.tv[3][2] = 1;  /* FAP 3 inter min -60 */
    F.tv[3][3] = 1;
    F.tv[3][30] = 31;
    F.level[2] = 120;
    F.level[3] = -600; /* the default min of FAP 4 at fap_quant 1 */
    F.level[30] = 60;
    tw_frame(&W, &ST, &F, 1);
    F.level[2] = -60;
    F.level[3] = 180;
    F.level[30] = -1860;
    tw_frame(&W, &ST, &F, 0);
    /* fap_quant 2 without tables: the ranges keep their levels (computed once): FAP 3 and 31
     * at levels that recomputed ranges (-540, -450) would not allow, inside what a legal stream
     * carries (1860 x QP: FAP 3 -930 levels of 8, FAP 31 -930 of 4; issue 10) */
    memset(F.tflags, 0, sizeof F.tflags);
    F.fq = 2;
    F.level[2] = -900;
    F.level[3] = 900;
    F.level[30] = -900;
    tw_frame(&W, &ST, &F, 1);
    finish_stream();
    run_all_ways(W.buf, tw_bytes(&W), 0);
    assert_int_equal(run_a.n, 4);
    assert_int_equal(run_a.frame[0].value[2], 480);
    assert_int_equal(run_a.frame[0].value[3], -1200);
    assert_int_equal(run_a.frame[0].value[30], 120);
    assert_int_equal(run_a.frame[1].value[2], 480 - 240);
    assert_int_equal(run_a.frame[1].value[3], -1200 + 360);
    /* 120 - 3720: beyond the intra range (-900 x 2) but not clamped (issue 10: recon = prev +
     * dequant(q), as the reference decoder; legal up to 1860 x QP = 3720) */
    assert_int_equal(run_a.frame[1].value[30], -3600);
    assert_int_equal(run_a.stats.clamped, 0);
    assert_int_equal(run_a.frame[2].value[2], -7200);  /* step 8 */
    assert_int_equal(run_a.frame[2].value[3], 900 * 4);
    assert_int_equal(run_a.frame[2].value[30], -900 * 4);
    end_test();
}

/* The default ranges the decoder derives (its table of codes, divided by s = fap_quant with the
 * reciprocal, fba_dec.c) against spec 5.5's formula on the spec's own table (fba_testenc.h:
 * the ranges rounded up to multiples of 60), every FAP 3..68 and every s 0..31. */
static void default_ranges_equal_the_spec_formula(void **state)
{
    unsigned idx, s;
    (void)state;
    for (s = 0; s < 32u; s++)
        for (idx = 2; idx < 68u; idx++) {
            unsigned d = s ? s : 1u;
            assert_int_equal(fba_dec_levels(fba_dec_default_v(idx, 0), fba_dec_range_recip(s)), te_spec_intra[idx + 1u] / d);
            assert_int_equal(fba_dec_levels(fba_dec_default_v(idx, 1), fba_dec_range_recip(s)), te_spec_inter[idx + 1u] / d);
        }
}

/* The inter defaults of a first frame without inter tables are written only when something
 * reads or overwrites them (fba_dec.c, rg_unpend()), and then at that frame's fap_quant: here
 * fap_quant 1, read after an intra frame at fap_quant 2 that sends one inter table (FAP 3 inter
 * min -360 levels, as at fap_quant 1, not -180; FAP 31 likewise). Levels at the range bottoms
 * and tops, values by hand: QP 4 (FAP 3) and 2 (FAP 31) x fap_quant 2. */
static void inter_defaults_of_the_first_frame_when_read(void **state)
{
    (void)state;
    begin(0x000001BAu);
    set_bit(F.mask, 2);
    F.level[2] = 100;
    tw_frame(&W, &ST, &F, 1); /* no tables: all defaults, at fap_quant 1 */
    set_bit(F.mask, 30);
    F.fq = 2;
    F.tflags[2] = 1;
    F.tv[2][2] = 1;  /* FAP 3 inter max 30 levels at fap_quant 2 */
    F.tv[2][30] = 2; /* FAP 31: 60 */
    F.level[2] = 10;
    F.level[30] = -5;
    tw_frame(&W, &ST, &F, 1);
    memset(F.tflags, 0, sizeof F.tflags);
    F.level[2] = -360; /* the default inter min of fap_quant 1 */
    F.level[30] = 60;
    tw_frame(&W, &ST, &F, 0);
    F.level[2] = 30;
    F.level[30] = -360;
    tw_frame(&W, &ST, &F, 0);
    finish_stream();
    run_all_ways(W.buf, tw_bytes(&W), 0);
    assert_int_equal(run_a.n, 5);
    assert_int_equal(run_a.stats.errors, 0);
    assert_int_equal(run_a.frame[0].value[2], 400);
    assert_int_equal(run_a.frame[1].value[2], 80);
    assert_int_equal(run_a.frame[1].value[30], -20);
    assert_int_equal(run_a.frame[2].value[2], 80 - 360 * 8);
    assert_int_equal(run_a.frame[2].value[30], -20 + 60 * 4);
    assert_int_equal(run_a.frame[3].value[2], 80 - 360 * 8 + 30 * 8);
    assert_int_equal(run_a.frame[3].value[30], -20 + 60 * 4 - 360 * 4);
    end_test();
}

/* A first frame with all four tables: its tables for the FAPs it codes and the defaults for the
 * others, in one pass per table pair (fba_dec.c, commit_defaults(..., uncoded)): FAP 4, not coded
 * there, has its default ranges (at fap_quant 3: 200 intra, 60 inter levels) in the frames after
 * it, and keeps their levels at fap_quant 1. QP 4 (FAP 3), 2 (FAP 4). */
static void first_frame_tables_and_defaults(void **state)
{
    unsigned t;
    static const uint8_t code3[4] = {2, 3, 1, 2}; /* FAP 3: 40, 60, 20, 40 levels at fap_quant 3 */
    (void)state;
    begin(0x000001BAu);
    set_bit(F.mask, 2);
    F.fq = 3;
    for (t = 0; t < 4u; t++) {
        F.tflags[t] = 1;
        F.tv[t][2] = code3[t];
    }
    F.level[2] = 40;
    tw_frame(&W, &ST, &F, 1);
    memset(F.tflags, 0, sizeof F.tflags);
    set_bit(F.mask, 3);
    F.level[2] = -60;
    F.level[3] = -200; /* FAP 4's default intra min at fap_quant 3 */
    tw_frame(&W, &ST, &F, 1);
    F.level[2] = -40;
    F.level[3] = 60; /* its default inter max */
    tw_frame(&W, &ST, &F, 0);
    F.fq = 1;
    F.level[2] = 40;
    F.level[3] = 200; /* the range's levels kept at fap_quant 1 */
    tw_frame(&W, &ST, &F, 1);
    finish_stream();
    run_all_ways(W.buf, tw_bytes(&W), 0);
    assert_int_equal(run_a.n, 5);
    assert_int_equal(run_a.stats.errors, 0);
    assert_int_equal(run_a.frame[0].value[2], 480);
    assert_int_equal(run_a.frame[1].value[2], -720);
    assert_int_equal(run_a.frame[1].value[3], -1200);
    assert_int_equal(run_a.frame[2].value[2], -1200);
    assert_int_equal(run_a.frame[2].value[3], -840);
    assert_int_equal(run_a.frame[3].value[2], 160);
    assert_int_equal(run_a.frame[3].value[3], 400);
    end_test();
}

/* Range tables are checked at once when all their bits are there (walk_tables(): every marker
 * of every table in one walk) and table by table, bit by bit, while they arrive: every single
 * bit flipped in an intra frame with 4 tables (and one with the two intra tables), in 16 of the
 * 68 FAPs over every group, must decode the same whole and in 1-byte and random pieces (a wrong
 * marker: PEPFAP_ERR_MARKER either way; the frame after it must decode). */
static void table_markers_same_whole_and_in_pieces(void **state)
{
    static uint8_t copy[4096];
    unsigned ntab, i, markers = 0;
    (void)state;
    for (ntab = 2; ntab <= 4; ntab += 2) {
        uint32_t len, at, first, last;
        begin(0x000001BAu);
        for (i = 2; i < 68; i += 4)
            set_bit(F.mask, i + (i / 4) % 3u);
        F.tflags[0] = F.tflags[1] = 1;
        F.tflags[2] = F.tflags[3] = ntab == 4 ? 1u : 0u;
        memset(F.tv, 9, sizeof F.tv);
        for (i = 0; i < 68; i++)
            F.level[i] = (int32_t)(i % 7u) * 20 - 60;
        tw_start_code(&W, 0x000001BBu);
        first = (uint32_t)tw_bytes(&W);
        tw_frame(&W, &ST, &F, 1);
        last = (uint32_t)tw_bytes(&W);
        tw_start_code(&W, 0x000001BBu);
        tw_frame(&W, &ST, &F, 1);
        finish_stream();
        len = (uint32_t)tw_bytes(&W);
        assert_true(len <= sizeof copy);
        for (at = first * 8u; at < last * 8u; at++) {
            memcpy(copy, W.buf, len);
            copy[at >> 3] = (uint8_t)(copy[at >> 3] ^ (0x80u >> (at & 7u)));
            run_decoder(copy, len, 0, 0, 4096, &run_a);
            run_decoder(copy, len, 1, 0, 4096, &run_b);
            assert_runs_equal(&run_a, &run_b);
            run_decoder(copy, len, -9, 0, 4096, &run_b);
            assert_runs_equal(&run_a, &run_b);
            if (run_a.n && run_a.result[0] == PEPFAP_ERR_MARKER)
                markers++;
        }
        end_test();
    }
    assert_true(markers >= 18u * 2u + 18u * 4u + 2u * 10u); /* at least every marker of the tables and groups */
}

/* A clean stream with plane start codes: frame k codes FAP 3 = 4 * (k - 50) and FAP 19 = k;
 * an intra frame every 5 frames. */
#define SEQ_FRAMES 40
static uint32_t seq_frame_start[SEQ_FRAMES];

static void build_sequence(void)
{
    int k;
    begin(0x000001BAu);
    set_bit(F.mask, 2);
    set_bit(F.mask, 18);
    for (k = 0; k < SEQ_FRAMES; k++) {
        int intra = k % 5 == 0;
        tw_start_code(&W, 0x000001BBu);
        seq_frame_start[k] = W.nbits;
        F.level[2] = intra ? (k - 50) : 1;
        F.level[18] = intra ? k : 1;
        tw_frame(&W, &ST, &F, intra);
    }
    finish_stream();
}

/* Without an integrity field a damaged frame can decode to wrong values unnoticed, until the
 * next intra frame. So: the frames that lie wholly before the damage come out first, exactly;
 * the frames from the first intra frame whose stuffing and start code lie wholly after it (or
 * after the bytes cut out) come out last,
 * exactly. */
static void check_sequence_output(const run_t *r, uint32_t damage_byte, uint32_t damage_end)
{
    size_t i, got = 0, prefix = 0, first_after = SEQ_FRAMES, k;
    static size_t idx[MAX_EVENTS];
    for (i = 0; i < r->n; i++)
        if (r->result[i] == PEPFAP_FRAME)
            idx[got++] = i;
    for (k = 0; k < SEQ_FRAMES; k++) {
        uint32_t next = k + 1 < SEQ_FRAMES ? seq_frame_start[k + 1] / 8 : (uint32_t)-1;
        if (next != (uint32_t)-1 && next + 2 < damage_byte)
            prefix = k + 1;
    }
    for (k = 0; k < SEQ_FRAMES; k++)
        if (k % 5 == 0 && seq_frame_start[k] / 8 >= damage_end + 6) { /* its stuffing + code intact */
            first_after = k;
            break;
        }
    if (getenv("DECDBG")) {
        fprintf(stderr, "damage %u prefix %zu first_after %zu got %zu\n", damage_byte, prefix, first_after, got);
        for (i = 0; i < r->n; i++)
            fprintf(stderr, " [%d %d %d]", r->result[i], r->result[i] == PEPFAP_FRAME ? r->frame[i].value[18] : 0,
                    r->result[i] == PEPFAP_FRAME ? r->frame[i].value[2] : 0);
        fprintf(stderr, "\n");
    }
    assert_true(got >= prefix + (SEQ_FRAMES - first_after));
    for (k = 0; k < prefix; k++) {
        assert_int_equal(r->frame[idx[k]].value[18], (int32_t)k);
        assert_int_equal(r->frame[idx[k]].value[2], ((int32_t)k - 50) * 4);
    }
    for (k = first_after; k < SEQ_FRAMES; k++) {
        size_t e = idx[got - (SEQ_FRAMES - k)];
        assert_int_equal(r->frame[e].value[18], (int32_t)k);
        assert_int_equal(r->frame[e].value[2], ((int32_t)k - 50) * 4);
    }
}

static void resync_after_damage(void **state)
{
    static uint8_t copy[1 << 16];
    uint32_t len, at;
    int kind;
    (void)state;
    build_sequence();
    len = tw_bytes(&W);
    run_all_ways(W.buf, len, 0);
    assert_int_equal(run_a.frames, SEQ_FRAMES);
    assert_int_equal(run_a.stats.errors, 0);
    check_sequence_output(&run_a, len, len);
    for (kind = 0; kind < 4; kind++) {
        for (at = 5; at < len - 8; at += 3) {
            uint32_t n = len;
            memcpy(copy, W.buf, len);
            if (kind == 0) { /* flipped byte */
                copy[at] ^= 0x5A;
            } else if (kind == 1) { /* dropped byte */
                memmove(copy + at, copy + at + 1, len - at - 1);
                n = len - 1;
            } else if (kind == 2) { /* duplicated byte */
                memmove(copy + at + 1, copy + at, len - at);
                n = len + 1;
            } else { /* cut: 6 bytes missing */
                memmove(copy + at, copy + at + 6, len - at - 6);
                n = len - 6;
            }
            run_decoder(copy, n, 0, 0, 4096, &run_a);
            check_sequence_output(&run_a, at, at + (kind == 3 ? 6u : 1u));
            if (at % 7 == 0) { /* and the same in pieces */
                run_decoder(copy, n, -5, 0, 4096, &run_b);
                assert_runs_equal(&run_a, &run_b);
            }
        }
    }
    end_test();
}

static void stats_count_errors_resyncs_and_skipped_bytes(void **state)
{
    static uint8_t copy[1 << 16];
    uint32_t len;
    (void)state;
    build_sequence();
    len = tw_bytes(&W);
    memcpy(copy, "junk", 4);            /* 4 bytes of junk before the object start code */
    memcpy(copy + 4, W.buf, len);
    copy[4 + seq_frame_start[10] / 8 + 1] = 0; /* frame 10 (intra): group markers 0 */
    run_decoder(copy, len + 4, 0, 0, 4096, &run_a);
    assert_int_equal(run_a.stats.bytes_in, len + 4);
    assert_true(run_a.stats.errors >= 1);
    assert_int_equal(run_a.stats.resyncs, 1);
    assert_true(run_a.stats.bytes_skipped >= 4);
    assert_int_equal(run_a.stats.errors, 1);
    assert_int_equal(run_a.stats.last_error, PEPFAP_ERR_MARKER);
    assert_int_equal(run_a.stats.frames, SEQ_FRAMES - 5); /* frames 10 to 14 are lost */
    assert_int_equal(run_a.stats.intra_frames, SEQ_FRAMES / 5 - 1);
    assert_true(run_a.stats.last_error < 0);
    end_test();
}

/* ---- each error on a hand-made frame ---- */
static pepfap_err_t first_error(const uint8_t *d, size_t n)
{
    size_t i;
    run_decoder(d, n, 0, 0, 4096, &run_a);
    for (i = 0; i < run_a.n; i++)
        if (run_a.result[i] < 0)
            return (pepfap_err_t)run_a.result[i];
    return PEPFAP_OK;
}

/* Intra headers long enough for the decoder's cursor path (every FAP 3..68 coded, a frame of
 * several hundred bits) with the marker of each group broken, and coding_type 1: the error, and
 * the frames after it, are the same however the bytes arrive (whole: the cursor path; in small
 * pieces the bit reader sees the header before it has all arrived). */
static void long_intra_headers_fail_alike_every_way(void **state)
{
    int g;
    unsigned i;
    (void)state;
    for (g = 0; g <= 11; g++) {
        begin(0x000001BAu);
        for (i = 2; i < 68u; i++) {
            set_bit(F.mask, i);
            F.level[i] = (int32_t)(i % 7u) - 3;
        }
        F.bad_marker_group = g <= 10 ? g : 0;
        F.coding_type = g == 11 ? 1u : 0u;
        tw_frame(&W, &ST, &F, 1);
        F.bad_marker_group = 0;
        F.coding_type = 0;
        tw_start_code(&W, 0x000001BBu);
        tw_frame(&W, &ST, &F, 1);
        finish_stream();
        run_all_ways(W.buf, tw_bytes(&W), 0);
        assert_int_equal(run_a.result[0], g == 0 ? PEPFAP_FRAME : g <= 10 ? PEPFAP_ERR_MARKER : PEPFAP_ERR_UNSUPPORTED);
        assert_int_equal(run_a.stats.frames, g == 0 ? 2 : 1);
        end_test();
    }
}

static void errors_are_typed(void **state)
{
    (void)state;
    /* marker bit 0 in the group headers */
    begin(0x000001BAu);
    set_bit(F.mask, 2);
    F.bad_marker_group = 4;
    tw_frame(&W, &ST, &F, 1);
    finish_stream();
    assert_int_equal(first_error(W.buf, tw_bytes(&W)), PEPFAP_ERR_MARKER);
    end_test();
    /* marker bit 0 in the time code */
    begin(0x000001BAu);
    set_bit(F.mask, 2);
    F.has_tc = 1;
    tw_frame(&W, &ST, &F, 1);
    finish_stream();
    assert_int_equal(first_error(W.buf, tw_bytes(&W)), PEPFAP_ERR_MARKER);
    end_test();
    /* coding_type 1 (DCT) */
    begin(0x000001BAu);
    F.coding_type = 1;
    tw_frame(&W, &ST, &F, 1);
    finish_stream();
    assert_int_equal(first_error(W.buf, tw_bytes(&W)), PEPFAP_ERR_UNSUPPORTED);
    end_test();
    /* BAP data (fba_object_mask 2, 3) and the empty mask 0 */
    begin(0x000001BAu);
    F.paramset = 2;
    tw_frame(&W, &ST, &F, 1);
    finish_stream();
    assert_int_equal(first_error(W.buf, tw_bytes(&W)), PEPFAP_ERR_UNSUPPORTED);
    end_test();
    begin(0x000001BAu);
    F.paramset = 0;
    tw_frame(&W, &ST, &F, 1);
    finish_stream();
    assert_int_equal(first_error(W.buf, tw_bytes(&W)), PEPFAP_ERR_SYNTAX);
    end_test();
    /* inter frame before any intra frame */
    begin(0x000001BAu);
    set_bit(ST.mask, 2);
    tm_reset(&ST.models[7], 721);
    ST.pmin[2] = -360;
    tw_frame(&W, &ST, &F, 0);
    finish_stream();
    assert_int_equal(first_error(W.buf, tw_bytes(&W)), PEPFAP_ERR_NO_INTRA);
    end_test();
}

/* Bottom-of-table symbols give long zero runs: the writer stuffs a '1'; clearing it must give
 * PEPFAP_ERR_STUFFING, keeping it must decode. */
static void stuffing_inside_a_segment(void **state)
{
    unsigned i;
    (void)state;
    begin(0x000001BAu);
    for (i = 47; i < 50; i++) { /* head rotation, range +-1860: level max = symbol n-1 owns [0, 1) */
        set_bit(F.mask, i);
        F.level[i] = 1860;
    }
    tw_frame(&W, &ST, &F, 1);
    finish_stream();
    assert_true(W.last_stuff != 0);
    run_all_ways(W.buf, tw_bytes(&W), 0);
    assert_int_equal(run_a.result[0], PEPFAP_FRAME);
    assert_int_equal(run_a.frame[0].value[48], 1860 * 170);
    W.buf[W.last_stuff >> 3] = (uint8_t)(W.buf[W.last_stuff >> 3] & ~(0x80u >> (W.last_stuff & 7u)));
    assert_int_equal(first_error(W.buf, tw_bytes(&W)), PEPFAP_ERR_STUFFING);
    end_test();
}

static void truncated_frames(void **state)
{
    uint32_t cut_bits, n;
    static uint8_t copy[4096];
    (void)state;
    begin(0x000001BAu);
    set_bit(F.mask, 2);
    set_bit(F.mask, 4);
    F.level[2] = 100;
    F.level[4] = -100;
    tw_frame(&W, &ST, &F, 1);
    cut_bits = W.nbits;
    tw_frame(&W, &ST, &F, 1);
    /* stream ends in the middle of the second frame (no end code) */
    n = (cut_bits + 20) / 8;
    run_decoder(W.buf, n, 0, 0, 4096, &run_a);
    assert_int_equal(run_a.result[0], PEPFAP_FRAME);
    assert_int_equal(run_a.result[1], PEPFAP_ERR_TRUNCATED);
    assert_int_equal(run_a.result[2], PEPFAP_END);
    /* ... or a start code comes too early: the second frame is dropped, the third decodes */
    memcpy(copy, W.buf, n);
    tw_free(&W);
    tw_init(&W, 4096);
    memcpy(W.buf, copy, n);
    W.buf[n - 1] &= 0xF8;
    W.nbits = n * 8 - 3;
    tw_start_code(&W, 0x000001BBu);
    F.level[2] = 7;
    tw_frame(&W, &ST, &F, 1);
    finish_stream();
    run_all_ways(W.buf, tw_bytes(&W), 0);
    assert_int_equal(run_a.result[0], PEPFAP_FRAME);
    assert_int_equal(run_a.result[1], PEPFAP_ERR_TRUNCATED);
    assert_int_equal(run_a.result[2], PEPFAP_FRAME);
    assert_int_equal(run_a.frame[2].value[2], 28);
    assert_int_equal(run_a.result[3], PEPFAP_END);
    end_test();
}

/* Spec 14.6 / 14.10: the reference decoder runs its 14 look-ahead bits through the stuffing
 * filter with the segment's zero count. A last segment that ends in z >= 9 coded zeros one bit
 * before a byte boundary is followed by the one-bit stuffing '0' and the end code's zeros: the
 * filter sees 22 zeros and then a '0' where a stuffing '1' must be. We follow the decoder: the
 * frame fails with PEPFAP_ERR_STUFFING. (pepfap's encoder never writes this; SPEC.md 7.) */
static unsigned trailing_zeros(const tw_t *w)
{
    unsigned z = 0;
    while (z < w->nbits && !((w->buf[(w->nbits - 1 - z) >> 3] >> (7u - ((w->nbits - 1 - z) & 7u))) & 1u))
        z++;
    return z;
}

static void false_stuffing_in_the_look_ahead(void **state)
{
    uint32_t seed = 1;
    int found = 0, tries, variant;
    int32_t l3 = 0, l4 = 0, l5 = 0;
    (void)state;
    /* about 1 segment in 1000 ends in >= 9 zeros; the header fields then move its end to one
     * bit before a byte boundary (frame rate +13 bits, time code +18, a skip chunk +4) */
    for (tries = 0; tries < 100000 && !found; tries++) {
        seed = seed * 1103515245u + 12345u;
        l3 = (int32_t)((seed >> 8) % 2161u) - 1080;
        seed = seed * 1103515245u + 12345u;
        l4 = (int32_t)((seed >> 8) % 1201u) - 600;
        seed = seed * 1103515245u + 12345u;
        l5 = (int32_t)((seed >> 8) % 3721u) - 1860;
        for (variant = 0; variant < 8 && !found; variant++) {
            begin(0x000001BAu);
            set_bit(F.mask, 2);
            set_bit(F.mask, 3);
            set_bit(F.mask, 4);
            F.level[2] = l3;
            F.level[3] = l4;
            F.level[4] = l5;
            F.has_rate = variant & 1;
            F.rate = 25;
            F.has_tc = (variant >> 1) & 1;
            F.tc_marker = 1;
            F.skip_chunks = (variant >> 2) & 1;
            F.chunk[0] = 3;
            tw_frame(&W, &ST, &F, 1);
            if (trailing_zeros(&W) < 9) {
                end_test();
                break; /* the segment does not depend on the header: next values */
            }
            if (W.nbits % 8 == 7)
                found = 1;
            else
                end_test();
        }
    }
    assert_true(found);
    finish_stream(); /* '0' stuffing, then 00 00 01 B1 */
    run_all_ways(W.buf, tw_bytes(&W), 0);
    assert_int_equal(run_a.result[0], PEPFAP_ERR_STUFFING);
    assert_int_equal(run_a.result[1], PEPFAP_END); /* found again by the hunt */
    /* the same frame followed by an intra frame (its header starts with '1') decodes */
    W.nbits -= 33;
    memset(W.buf + (W.nbits >> 3) + 1, 0, 8);
    W.buf[W.nbits >> 3] &= (uint8_t)(0xFF00u >> (W.nbits & 7u));
    memset(F.mask, 0, sizeof F.mask);
    tw_frame(&W, &ST, &F, 1); /* codes nothing: its empty segment "01" ends in z = 0 */
    finish_stream();
    run_all_ways(W.buf, tw_bytes(&W), 0);
    assert_int_equal(run_a.n, 3);
    assert_int_equal(run_a.result[0], PEPFAP_FRAME);
    assert_int_equal(run_a.frame[0].value[2], l3 * 4);
    assert_int_equal(run_a.frame[0].value[3], l4 * 2);
    assert_int_equal(run_a.frame[0].value[4], l5 * 2);
    assert_int_equal(run_a.result[1], PEPFAP_FRAME);
    assert_int_equal(run_a.frame[1].value[2], l3 * 4); /* unmasked: held */
    assert_int_equal(run_a.result[2], PEPFAP_END);
    end_test();
}

/* A frame longer than the input buffer is dropped with PEPFAP_ERR_OVERFLOW, the next fits. */
static void overflow_of_the_input_buffer(void **state)
{
    unsigned i;
    (void)state;
    begin(0x000001BAu);
    for (i = 2; i < 68; i++)
        set_bit(F.mask, i);
    F.tflags[0] = F.tflags[1] = F.tflags[2] = F.tflags[3] = 1;
    memset(F.tv, 20, sizeof F.tv);
    tw_start_code(&W, 0x000001BBu);
    tw_frame(&W, &ST, &F, 1); /* about 200 bytes */
    memset(F.mask, 0, sizeof F.mask);
    set_bit(F.mask, 2);
    memset(F.tflags, 0, sizeof F.tflags);
    F.level[2] = 5;
    /* A dropped frame leaves nothing behind, its range tables included: the next frame is coded
     * for a decoder that never saw it. */
    tst_free(&ST);
    tst_init(&ST);
    tw_start_code(&W, 0x000001BBu);
    tw_frame(&W, &ST, &F, 1);
    finish_stream();
    run_decoder(W.buf, tw_bytes(&W), 1, 0, 64, &run_a);
    assert_int_equal(run_a.result[0], PEPFAP_ERR_OVERFLOW);
    assert_int_equal(run_a.result[1], PEPFAP_FRAME);
    assert_int_equal(run_a.frame[1].value[2], 20);
    run_decoder(W.buf, tw_bytes(&W), 1, 0, 4096, &run_b);
    assert_int_equal(run_b.result[0], PEPFAP_FRAME);
    end_test();
}

/* The halving path of spec 7: inter range +-60 levels (n = 121) halves after 16383 - 121 =
 * 16262 updates; 16400 inter frames must still decode exactly. */
static void halving_after_16262_inter_frames(void **state)
{
    int k;
    int32_t v = 0;
    (void)state;
    begin(0x000001BAu);
    set_bit(F.mask, 14); /* shift_jaw, QP 1 */
    F.tflags[2] = F.tflags[3] = 1;
    F.tv[2][14] = 1;
    F.tv[3][14] = 1;
    F.level[14] = 0;
    tw_frame(&W, &ST, &F, 1);
    for (k = 1; k <= 16400; k++) {
        /* mostly small steps, some big: a skewed model, all within +-1080 */
        int32_t d = (k % 97 == 0) ? 60 : (k % 89 == 0) ? -60 : ((k * 7) % 5) - 2;
        if (v + d > 1000 || v + d < -1000)
            d = -d;
        v += d;
        F.level[14] = d;
        tw_frame(&W, &ST, &F, 0);
    }
    finish_stream();
    run_decoder(W.buf, tw_bytes(&W), 0, 0, 4096, &run_a);
    assert_int_equal(run_a.frames, 16401);
    assert_int_equal(run_a.stats.errors, 0);
    assert_int_equal(run_a.frame[16400].value[14], v);
    v = 0;
    for (k = 1; k <= 16400; k++) {
        int32_t d = (k % 97 == 0) ? 60 : (k % 89 == 0) ? -60 : ((k * 7) % 5) - 2;
        if (v + d > 1000 || v + d < -1000)
            d = -d;
        v += d;
        assert_int_equal(run_a.frame[k].value[14], v);
    }
    end_test();
}

/* ---- the integrity field (SPEC.md 6) ---- */
/* CRC-16/CCITT-FALSE written out bit by bit: poly 0x1021, init 0xFFFF, no reflection. */
static uint16_t crc16_plain(const uint8_t *d, size_t n)
{
    uint16_t crc = 0xFFFF;
    size_t i;
    int b;
    for (i = 0; i < n; i++)
        for (b = 7; b >= 0; b--) {
            unsigned in = (d[i] >> b) & 1u, top = (crc >> 15) & 1u;
            crc = (uint16_t)(crc << 1);
            if (in ^ top)
                crc ^= 0x1021;
        }
    return crc;
}

/* 00 00 01 BB, the frame, '1' stuffing to the byte boundary (at least one), the CRC of all of
 * it; no next_start_code stuffing anywhere. */
static void tw_integrity_frame(int is_intra)
{
    uint32_t sc = W.nbits / 8;
    assert_int_equal(W.nbits % 8, 0);
    tw_putn(&W, 0x000001BBu, 32);
    tw_frame(&W, &ST, &F, is_intra);
    do
        tw_put(&W, 1);
    while (W.nbits & 7u);
    tw_putn(&W, crc16_plain(W.buf + sc, W.nbits / 8 - sc), 16);
}

static uint32_t integ_start[4];

static void build_integrity_stream(void)
{
    int k;
    begin(0x000001BAu);
    set_bit(F.mask, 2);
    set_bit(F.mask, 3);
    for (k = 0; k < 4; k++) {
        integ_start[k] = W.nbits / 8;
        F.level[2] = k == 2 ? 30 : 10 + k;
        F.level[3] = -k;
        tw_integrity_frame(k != 1 && k != 3); /* intra, inter, intra, inter */
    }
    tw_putn(&W, 0x000001B1u, 32); /* right after the last CRC */
}

/* The long frame of overflow_of_the_input_buffer when its plane start code was found by hunting
 * (a receiver that joined late: no object start code), and in integrity streams (the CRC covers
 * the start code, so compaction keeps its 4 bytes): the buffer cannot hold the frame, so it must
 * be dropped with PEPFAP_ERR_OVERFLOW, not wait forever for room that never comes. */
static void overflow_after_a_hunted_or_integrity_start_code(void **state)
{
    static const uint32_t first[3] = {0x000001BBu, 0xFFFFFFFFu, 0x000001BAu};
    unsigned i, v;
    (void)state;
    for (v = 0; v < 3u; v++) {
        int integrity = v > 0u;
        begin(first[v]); /* plain: the frame's plane start code; else garbage or the object code */
        for (i = 2; i < 68; i++)
            set_bit(F.mask, i);
        F.tflags[0] = F.tflags[1] = F.tflags[2] = F.tflags[3] = 1;
        memset(F.tv, 20, sizeof F.tv);
        if (integrity)
            tw_integrity_frame(1);
        else
            tw_frame(&W, &ST, &F, 1); /* about 200 bytes */
        memset(F.mask, 0, sizeof F.mask);
        set_bit(F.mask, 2);
        memset(F.tflags, 0, sizeof F.tflags);
        F.level[2] = 5;
        tst_free(&ST);
        tst_init(&ST);
        if (integrity) {
            tw_integrity_frame(1);
            tw_putn(&W, 0x000001B1u, 32);
        } else {
            tw_start_code(&W, 0x000001BBu);
            tw_frame(&W, &ST, &F, 1);
            finish_stream();
        }
        run_decoder(W.buf, tw_bytes(&W), 1, integrity ? (uint8_t)PEPFAP_FBADEC_INTEGRITY : 0u, 64, &run_a);
        assert_int_equal(run_a.result[0], PEPFAP_ERR_OVERFLOW);
        assert_int_equal(run_a.result[1], PEPFAP_FRAME);
        assert_int_equal(run_a.frame[1].value[2], 20);
        end_test();
    }
}

static void integrity_field(void **state)
{
    static uint8_t copy[4096];
    uint32_t len;
    (void)state;
    assert_int_equal(crc16_plain((const uint8_t *)"123456789", 9), 0x29B1);
    build_integrity_stream();
    len = tw_bytes(&W);
    run_all_ways(W.buf, len, PEPFAP_FBADEC_INTEGRITY);
    assert_int_equal(run_a.n, 5);
    assert_int_equal(run_a.frame[0].value[2], 40);
    assert_int_equal(run_a.frame[1].value[2], 40 + 44);
    assert_int_equal(run_a.frame[1].value[3], -2);
    assert_int_equal(run_a.frame[2].value[2], 120);
    assert_int_equal(run_a.frame[3].value[2], 120 + 52);
    assert_int_equal(run_a.result[4], PEPFAP_END);
    assert_int_equal(run_a.info[0].bits, (integ_start[1] - integ_start[0]) * 8);
    /* a flipped CRC bit drops frame 1; frame 2 (intra) resyncs */
    memcpy(copy, W.buf, len);
    copy[integ_start[2] - 1] ^= 0x10;
    run_decoder(copy, len, 0, PEPFAP_FBADEC_INTEGRITY, 4096, &run_a);
    assert_int_equal(run_a.result[0], PEPFAP_FRAME);
    assert_int_equal(run_a.result[1], PEPFAP_ERR_INTEGRITY);
    assert_int_equal(run_a.result[2], PEPFAP_FRAME);
    assert_int_equal(run_a.frame[2].value[2], 120);
    assert_int_equal(run_a.stats.resyncs, 1);
    /* a '0' in the stuffing before the CRC: frame 2's stuffing byte is xxx..1111 */
    memcpy(copy, W.buf, len);
    copy[integ_start[3] - 3] &= 0xFE;
    run_decoder(copy, len, 0, PEPFAP_FBADEC_INTEGRITY, 4096, &run_a);
    assert_int_equal(run_a.result[2], PEPFAP_ERR_INTEGRITY);
    assert_int_equal(run_a.frames, 2); /* frame 3 (inter) has no intra before it */
    /* frame 1 without its start code */
    memcpy(copy, W.buf, integ_start[1]);
    memcpy(copy + integ_start[1], W.buf + integ_start[1] + 4, len - integ_start[1] - 4);
    run_decoder(copy, len - 4, 0, PEPFAP_FBADEC_INTEGRITY, 4096, &run_a);
    assert_int_equal(run_a.result[1], PEPFAP_ERR_INTEGRITY);
    assert_int_equal(run_a.result[2], PEPFAP_FRAME); /* frame 2 */
    assert_int_equal(run_a.frame[2].value[2], 120);
    /* a decoder that does not expect the field misreads the stuffing and CRC as a frame */
    run_decoder(W.buf, len, 0, 0, 4096, &run_a);
    assert_true(run_a.stats.errors >= 1);
    end_test();
}

/* Inter frames whose model memory is too small are dropped; intra frames still decode. */
static void model_memory_too_small(void **state)
{
    static uint8_t buf[256];
    static uint16_t small[100];
    pepfap_fba_dec_t dec;
    pepfap_fba_dec_config_t cfg = {buf, sizeof buf, 0, small, 100};
    pepfap_fap_frame_t f;
    size_t used;
    (void)state;
    begin(0x000001BAu);
    set_bit(F.mask, 2); /* inter table of 721 words */
    F.level[2] = 1;
    tw_frame(&W, &ST, &F, 1);
    tw_frame(&W, &ST, &F, 0);
    finish_stream();
    assert_int_equal(pepfap_fba_dec_init(&dec, &cfg), PEPFAP_OK);
    assert_int_equal(pepfap_fba_dec_feed(&dec, W.buf, tw_bytes(&W), &used), PEPFAP_OK);
    assert_int_equal(pepfap_fba_dec_finish(&dec), PEPFAP_OK);
    assert_int_equal(pepfap_fba_dec_poll(&dec, &f, NULL), PEPFAP_FRAME);
    assert_int_equal(f.value[2], 4);
    assert_int_equal(pepfap_fba_dec_poll(&dec, &f, NULL), PEPFAP_ERR_BUF_SMALL);
    assert_int_equal(pepfap_fba_dec_poll(&dec, &f, NULL), PEPFAP_END);
    end_test();
}

static void api_guards(void **state)
{
    static uint8_t buf[8];
    pepfap_fba_dec_t dec;
    pepfap_fba_dec_config_t cfg = {buf, sizeof buf, 0, NULL, 0};
    pepfap_fap_frame_t f;
    size_t used;
    (void)state;
    assert_int_equal(pepfap_fba_dec_init(NULL, &cfg), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_fba_dec_init(&dec, &cfg), PEPFAP_ERR_BUF_SMALL); /* buffer too small */
    cfg.buf_size = 16;
    cfg.flags = 0x80;
    assert_int_equal(pepfap_fba_dec_init(&dec, &cfg), PEPFAP_ERR_ARG);
    cfg.flags = 0;
    static uint8_t buf16[16];
    cfg.buf = buf16;
    assert_int_equal(pepfap_fba_dec_init(&dec, &cfg), PEPFAP_OK);
    assert_int_equal(pepfap_fba_dec_poll(&dec, NULL, NULL), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_fba_dec_poll(&dec, &f, NULL), PEPFAP_NEED_INPUT);
    assert_int_equal(pepfap_fba_dec_feed(&dec, (const uint8_t *)"\0\0\1", 3, &used), PEPFAP_OK);
    assert_int_equal(used, 3);
    assert_int_equal(pepfap_fba_dec_finish(&dec), PEPFAP_OK);
    assert_int_equal(pepfap_fba_dec_feed(&dec, (const uint8_t *)"x", 1, &used), PEPFAP_ERR_STATE);
    assert_int_equal(pepfap_fba_dec_poll(&dec, &f, NULL), PEPFAP_END);
    assert_int_equal(pepfap_fba_dec_poll(&dec, &f, NULL), PEPFAP_END);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(bit_reader_fields_and_short_reads),
        cmocka_unit_test(stuffing_bit_is_swallowed_or_rejected),
        cmocka_unit_test(arith_round_trip_with_stuffing_and_rewind),
        cmocka_unit_test(arith_rejects_a_code_outside_the_interval),
        cmocka_unit_test(smallest_stream_by_hand),
        cmocka_unit_test(worked_example_intra_then_inter),
        cmocka_unit_test(start_code_variants),
        cmocka_unit_test(viseme_and_expression),
        cmocka_unit_test(time_fields),
        cmocka_unit_test(range_tables_and_defaults_once),
        cmocka_unit_test(default_ranges_equal_the_spec_formula),
        cmocka_unit_test(inter_defaults_of_the_first_frame_when_read),
        cmocka_unit_test(first_frame_tables_and_defaults),
        cmocka_unit_test(table_markers_same_whole_and_in_pieces),
        cmocka_unit_test(resync_after_damage),
        cmocka_unit_test(stats_count_errors_resyncs_and_skipped_bytes),
        cmocka_unit_test(errors_are_typed),
        cmocka_unit_test(long_intra_headers_fail_alike_every_way),
        cmocka_unit_test(stuffing_inside_a_segment),
        cmocka_unit_test(truncated_frames),
        cmocka_unit_test(false_stuffing_in_the_look_ahead),
        cmocka_unit_test(overflow_of_the_input_buffer),
        cmocka_unit_test(overflow_after_a_hunted_or_integrity_start_code),
        cmocka_unit_test(halving_after_16262_inter_frames),
        cmocka_unit_test(integrity_field),
        cmocka_unit_test(model_memory_too_small),
        cmocka_unit_test(api_guards),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
