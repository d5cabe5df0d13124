/* SPDX-License-Identifier: Zlib */
/* The streaming decoder over one stream held in memory, for tests: its set-up with the test's
 * buffer and model memory, and the feed / finish / poll loop as one call that gives the next poll
 * result. Shared by test_fw_link.c and test_fba_link.c. Include after <cmocka.h>. */
#ifndef PEPFAP_TESTS_DEC_LOOP_H
#define PEPFAP_TESTS_DEC_LOOP_H

#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "pepfap.h"

typedef struct {
    pepfap_fba_dec_t dec;
    const uint8_t *data;
    size_t len, off; /* data[0..len-1], fed up to off */
    int finished;    /* all of it fed and pepfap_fba_dec_finish() called */
} dec_loop_t;

/* A decoder with buf, models (words of them; NULL / 0: intra only) and flags (PEPFAP_FBADEC_*)
 * over data[0..len-1]. */
static inline void dec_loop_init(dec_loop_t *l, uint8_t *buf, uint16_t buf_size, uint16_t *models, uint32_t words,
                                 uint8_t flags, const uint8_t *data, size_t len)
{
    pepfap_fba_dec_config_t dc;
    memset(&dc, 0, sizeof dc);
    dc.buf = buf;
    dc.buf_size = buf_size;
    dc.flags = flags;
    dc.model_mem = models;
    dc.model_words = words;
    assert_int_equal(pepfap_fba_dec_init(&l->dec, &dc), PEPFAP_OK);
    l->data = data;
    l->len = len;
    l->off = 0;
    l->finished = 0;
}

/* The next result of pepfap_fba_dec_poll() (PEPFAP_FRAME, PEPFAP_END, an error): while the
 * decoder needs input it is fed the rest of the stream (as much as it takes each time), then
 * finished once. PEPFAP_NEED_INPUT: the stream is all fed and finished, nothing more comes. */
static inline int dec_loop_next(dec_loop_t *l, pepfap_fap_frame_t *got, pepfap_fba_dec_info_t *info)
{
    for (;;) {
        int r = pepfap_fba_dec_poll(&l->dec, got, info);
        size_t used;
        if (r != PEPFAP_NEED_INPUT)
            return r;
        if (l->off < l->len) {
            assert_int_equal(pepfap_fba_dec_feed(&l->dec, l->data + l->off, l->len - l->off, &used), PEPFAP_OK);
            l->off += used;
        } else if (!l->finished) {
            pepfap_fba_dec_finish(&l->dec);
            l->finished = 1;
        } else {
            return PEPFAP_NEED_INPUT;
        }
    }
}

/* The spec quantiser (spec 8.3): the level of x at step (step <= 1: x itself). */
static inline int32_t dec_loop_quant(int32_t x, int32_t step)
{
    int32_t m = x < 0 ? -x : x, h = step / 2, level;
    if (step <= 1)
        return x;
    level = m <= h ? 0 : (m + h) / step;
    return x < 0 ? -level : level;
}

/* Every FAP set in want is decoded as its quantised value at fap_quant q (step = QP x q); in an inter
 * frame (intra == 0, closed-loop prediction) within half a step of the value instead. */
static inline void dec_loop_check_values(const pepfap_fap_frame_t *got, const pepfap_fap_frame_t *want, uint32_t q,
                                         int intra, unsigned frame)
{
    unsigned n;
    for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
        pepfap_fap_info_t fi;
        int32_t step, v;
        if (!pepfap_fap_is_set(want, n))
            continue;
        assert_int_equal(pepfap_fap_info(n, &fi), PEPFAP_OK);
        step = (int32_t)fi.qp * (int32_t)q;
        if (!intra && labs((long)got->value[n - 1] - want->value[n - 1]) <= step / 2)
            continue;
        v = dec_loop_quant(want->value[n - 1], step) * (step > 1 ? step : 1);
        if (got->value[n - 1] != v)
            fail_msg("frame %u FAP %u: got %d, want %d (value %d, step %d)", frame, n, (int)got->value[n - 1], (int)v,
                     (int)want->value[n - 1], (int)step);
    }
}

#endif
