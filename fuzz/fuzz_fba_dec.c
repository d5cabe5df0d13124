/* SPDX-License-Identifier: Zlib */
/*
 * libFuzzer target for the streaming FBA decoder (src/fba_dec.c).
 *
 * Input: one configuration byte, then the stream.
 *   bit 0      the decoder expects the integrity field (PEPFAP_FBADEC_INTEGRITY)
 *   bit 1      small input buffer (64 bytes, exercises PEPFAP_ERR_OVERFLOW) instead of 1024
 *   bits 2..7  piece size for the second decoding run (1 + value)
 *
 * Checked for every input (any failure aborts, so libFuzzer reports it):
 *   - no crash, no out-of-bounds access, no UB (ASan + UBSan);
 *   - poll() terminates: after finish() the decoder reaches PEPFAP_END within a bounded number
 *     of calls, and it never returns anything outside the documented results;
 *   - every emitted value is one a legal stream can carry (|value| <= 1860 x QP for FAP 3..68,
 *     coded or held; 0..14 / 0..6 / 0..63 for the viseme and expression fields);
 *   - the same bytes fed all at once and in pieces give the same results and frames;
 *   - the receiver configuration (pepfap_fba_rx_t, the hobby face's 17 FAPs + FAP 1 / 2), run in
 *     step with the piecewise run, gives the same results, and the full decoder's values and
 *     mask bits for the FAPs it keeps (0 and unmasked for the others).
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pepfap.h"

#define MAX_RESULTS 4096

typedef struct {
    int result[MAX_RESULTS];
    uint32_t frame_hash[MAX_RESULTS];
    size_t n;
} trace_t;

static uint16_t model_mem[PEPFAP_FBADEC_MODEL_WORDS_MAX];
static uint16_t rx_model_mem[PEPFAP_FBADEC_MODEL_WORDS_MAX];
/* FAPs 1, 2, 3, 6, 7, 12, 13, 19, 20, 23, 24, 25, 26, 31..36 */
static const uint8_t rx_keep[PEPFAP_MASK_BYTES] = {0x67, 0x18, 0xCC, 0xC3, 0x0F, 0, 0, 0, 0};

static void check_at(int ok, int line)
{
    if (!ok) {
        fprintf(stderr, "fuzz_fba_dec.c:%d: check failed\n", line);
        abort();
    }
}
#define check(ok) check_at((ok), __LINE__)

static uint32_t hash_frame(const pepfap_fap_frame_t *f)
{
    const uint8_t *p = (const uint8_t *)f;
    uint32_t h = 2166136261u;
    size_t i;
    for (i = 0; i < sizeof *f; i++)
        h = (h ^ p[i]) * 16777619u;
    return h;
}

static void check_frame_in_range(const pepfap_fba_dec_t *dec, const pepfap_fap_frame_t *f)
{
    unsigned n;
    (void)dec;
    for (n = 3; n <= PEPFAP_NUM_FAPS; n++) { /* coded or held: what a legal stream can carry */
        pepfap_fap_info_t info;
        int32_t lim;
        check(pepfap_fap_info(n, &info) == PEPFAP_OK);
        lim = 1860 * (int32_t)info.qp;
        check(f->value[n - 1] >= -lim && f->value[n - 1] <= lim);
    }
    check(f->viseme.select1 <= 14 && f->viseme.select2 <= 14 && f->viseme.blend <= 63);
    check(f->expression.select1 <= 6 && f->expression.select2 <= 6);
    check(f->expression.intensity1 <= 63 && f->expression.intensity2 <= 63);
    check(f->viseme.def <= 1 && f->expression.init_face <= 1 && f->expression.def <= 1);
}

/* The receiver's poll beside the decoder's result r (frame f, info): the same result and, for the
 * FAPs it keeps, the same frame. Returns 1 where the two part for good: an illegal value in a FAP
 * the receiver does not keep (it cannot see it). */
static int rx_matches(pepfap_fba_rx_t *rx, const pepfap_fap_frame_t *rx_out, pepfap_err_t r,
                      const pepfap_fap_frame_t *f, const pepfap_fba_dec_info_t *info)
{
    pepfap_fba_dec_info_t rinfo;
    pepfap_err_t rr;
    unsigned n;
    memset(&rinfo, 0, sizeof rinfo);
    rr = pepfap_fba_rx_poll(rx, &rinfo);
    if (r == PEPFAP_ERR_VALUE && rr != r) /* FRAME, or NEED_INPUT for its framing */
        return 1;
    check(rr == r);
    if (r != PEPFAP_FRAME)
        return 0;
    check(memcmp(&rinfo, info, sizeof *info) == 0);
    for (n = 1; n <= PEPFAP_NUM_FAPS; n++) {
        int k = (rx_keep[(n - 1) >> 3] >> ((n - 1) & 7)) & 1;
        check(pepfap_fap_is_set(rx_out, n) == (k && pepfap_fap_is_set(f, n)));
        check(rx_out->value[n - 1] == (k ? f->value[n - 1] : 0));
    }
    check(memcmp(&rx_out->viseme, &f->viseme, sizeof f->viseme) == 0);
    check(memcmp(&rx_out->expression, &f->expression, sizeof f->expression) == 0);
    return 0;
}

static void run(const uint8_t *data, size_t size, uint8_t flags, uint16_t buf_size, size_t piece, trace_t *t)
{
    static uint8_t buf[1024];
    static pepfap_fba_dec_t dec;
    static pepfap_fba_rx_t rx;
    static uint8_t rx_buf[1024];
    static pepfap_fap_frame_t rx_out;
    pepfap_fba_dec_config_t cfg, rcfg;
    size_t off = 0, polls = 0;
    int finished = 0, rx_apart = 0;
    cfg.buf = buf;
    cfg.buf_size = buf_size;
    cfg.flags = flags;
    cfg.model_mem = model_mem;
    cfg.model_words = PEPFAP_FBADEC_MODEL_WORDS_MAX;
    t->n = 0;
    check(pepfap_fba_dec_init(&dec, &cfg) == PEPFAP_OK);
    rcfg = cfg;
    rcfg.buf = rx_buf;
    rcfg.model_mem = rx_model_mem;
    check(pepfap_fba_rx_init(&rx, &rcfg, rx_keep, &rx_out) == PEPFAP_OK);
    for (;;) {
        pepfap_err_t r;
        if (off < size) {
            size_t want = piece && piece < size - off ? piece : size - off, used = 0;
            check(pepfap_fba_dec_feed(&dec, data + off, want, &used) == PEPFAP_OK);
            if (piece && !rx_apart) {
                size_t rused = 0;
                check(pepfap_fba_rx_feed(&rx, data + off, want, &rused) == PEPFAP_OK && rused == used);
            }
            check(used <= want);
            off += used;
        } else if (!finished) {
            check(pepfap_fba_dec_finish(&dec) == PEPFAP_OK);
            check(pepfap_fba_rx_finish(&rx) == PEPFAP_OK); /* (also when apart: harmless) */
            finished = 1;
        }
        for (;;) {
            pepfap_fap_frame_t f;
            pepfap_fba_dec_info_t info;
            memset(&info, 0, sizeof info); /* padding: compared with memcmp below */
            r = pepfap_fba_dec_poll(&dec, &f, &info);
            if (piece && !rx_apart)
                rx_apart = rx_matches(&rx, &rx_out, r, &f, &info);
            /* every call makes progress or asks for input: bounded by the bits available */
            check(++polls <= 8u * size + 64u + size / (piece ? piece : size ? size : 1));
            if (r == PEPFAP_NEED_INPUT) {
                check(!(finished && off == size));
                break;
            }
            check(r == PEPFAP_FRAME || r == PEPFAP_END || (r < 0 && r >= PEPFAP_ERR_VALUE));
            if (r == PEPFAP_FRAME) {
                check_frame_in_range(&dec, &f);
                check(info.bits > 0 && info.is_intra <= 1 && info.fap_quant <= 31);
            }
            if (t->n < MAX_RESULTS) {
                t->result[t->n] = r;
                t->frame_hash[t->n] = r == PEPFAP_FRAME ? hash_frame(&f) : 0u;
                t->n++;
            }
            if (r == PEPFAP_END && finished && off == size)
                goto done;
        }
    }
done:
    check(pepfap_fba_dec_stats(&dec)->bytes_in == size);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static trace_t whole, pieces;
    uint8_t flags, cfgb;
    uint16_t buf_size;
    size_t piece;
    if (size < 1)
        return 0;
    cfgb = data[0];
    data++;
    size--;
    flags = (cfgb & 1u) ? PEPFAP_FBADEC_INTEGRITY : 0u;
    buf_size = (cfgb & 2u) ? 64u : 1024u;
    piece = 1u + (size_t)(cfgb >> 2);
    run(data, size, flags, buf_size, 0, &whole);
    run(data, size, flags, buf_size, piece, &pieces);
    check(whole.n == pieces.n);
    check(memcmp(whole.result, pieces.result, whole.n * sizeof whole.result[0]) == 0);
    check(memcmp(whole.frame_hash, pieces.frame_hash, whole.n * sizeof whole.frame_hash[0]) == 0);
    return 0;
}
