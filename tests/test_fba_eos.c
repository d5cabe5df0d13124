/* SPDX-License-Identifier: Zlib */
/*
 * End of stream (issue 18): a stream of any number of frames 1..64, short frames (one or two
 * FAPs, a few bits: they can lie inside one byte) and long ones, every profile, fap_quant 0..31,
 * without start codes, with them and with the integrity field, decodes to exactly the frames
 * encoded: as many, no error, every coded value within half a quantiser step of its source (the
 * bound of the quantiser, spec 8; exact at fap_quant 0). And a decoder counts the bits of a frame
 * hidden by an end code as a dropped frame (the stream of issue 18 as an old encoder wrote it).
 *
 * The streams are encoded once per configuration: after each frame the encoder context is
 * copied and the copy ends the stream (pepfap_fba_enc_end() only reads the context and the
 * copy's own state), so a stream of k frames is the first k frames plus that tail.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <stdlib.h>
#include <string.h>

#include "pepfap.h"

#define MAX_FRAMES 64
#define NUM_LONG 40 /* FAPs 3..42 in a long frame */

static uint8_t stream[MAX_FRAMES * PEPFAP_FBA_FRAME_BYTES_MAX + PEPFAP_FBA_END_BYTES_MAX];
static uint16_t enc_work[1 << 16];
static uint16_t dec_models[PEPFAP_FBADEC_MODEL_WORDS_MAX];
static uint8_t dec_buf[2048];
static pepfap_fba_dec_t dec;
static pepfap_fap_frame_t src[MAX_FRAMES];
static uint32_t seed;

static uint32_t rnd(void)
{
    seed = seed * 1103515245u + 12345u;
    return seed >> 8;
}

/* Frame i of pattern `pat`: 0 FAP 3 at 0 (the file), 1 FAP 3 and 19 changing by a
 * level now and then, 2 forty FAPs held still, 3 forty FAPs at random values, 4 short and long
 * frames in random order (the mask changes with them). Values stay well inside the default
 * intra ranges (nothing is clamped). */
static void make_frame(unsigned pat, unsigned i, unsigned q, pepfap_fap_frame_t *f)
{
    unsigned n;
    int longf = pat == 2 || pat == 3 || (pat == 4 && (rnd() & 1u));
    pepfap_fap_clear(f);
    if (!longf) {
        pepfap_fap_set(f, 3, pat == 1 ? (int32_t)(i / 5u % 3u) * 4 * (int32_t)(q ? q : 1) : 0);
        if (pat >= 1)
            pepfap_fap_set(f, 19, pat == 1 ? (int32_t)(i / 7u % 2u) * (int32_t)(q ? q : 1) : 0);
        return;
    }
    for (n = 3; n < 3 + NUM_LONG; n++) {
        pepfap_fap_info_t info;
        int32_t lim;
        assert_int_equal(pepfap_fap_info(n, &info), PEPFAP_OK);
        /* a quarter of the range: R levels of QP x q each, or R units at fap_quant 0 */
        lim = (int32_t)(info.intra_range / 4u) * (q ? (int32_t)info.qp : 1);
        pepfap_fap_set(f, n, pat == 2 ? lim / 2 : (int32_t)(rnd() % (uint32_t)(2 * lim + 1)) - lim);
        if (info.unidirectional && f->value[n - 1] < 0)
            f->value[n - 1] = -f->value[n - 1];
    }
}

/* Decodes stream[0..len) whole; checks the frames against src[0..k) (and an empty frame the
 * encoder may have added at the end); returns the number of frames. */
static unsigned decode_and_check(size_t len, unsigned k, unsigned q, uint8_t dflags, unsigned extra)
{
    pepfap_fba_dec_config_t cfg = {dec_buf, sizeof dec_buf, dflags, dec_models, PEPFAP_FBADEC_MODEL_WORDS_MAX};
    size_t used;
    unsigned frames = 0, ends = 0, polls = 0;
    assert_int_equal(pepfap_fba_dec_init(&dec, &cfg), PEPFAP_OK);
    {
        size_t off = 0;
        int finished = 0;
        for (;;) {
            pepfap_err_t r;
            pepfap_fap_frame_t f;
            if (off < len) {
                assert_int_equal(pepfap_fba_dec_feed(&dec, stream + off, len - off, &used), PEPFAP_OK);
                off += used;
            } else if (!finished) {
                assert_int_equal(pepfap_fba_dec_finish(&dec), PEPFAP_OK);
                finished = 1;
            }
            while ((r = pepfap_fba_dec_poll(&dec, &f, NULL)) != PEPFAP_NEED_INPUT) {
                assert_true(++polls < 10000u);
                assert_true(r == PEPFAP_FRAME || r == PEPFAP_END); /* no frame dropped */
                if (r == PEPFAP_END) {
                    if (finished && ++ends == 2)
                        goto done;
                    continue;
                }
                if (frames < k) {
                    unsigned n;
                    for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
                        pepfap_fap_info_t info;
                        int32_t step, d;
                        if (!pepfap_fap_is_set(&src[frames], n))
                            continue;
                        assert_int_equal(pepfap_fap_info(n, &info), PEPFAP_OK);
                        step = (int32_t)info.qp * (int32_t)q;
                        d = f.value[n - 1] - src[frames].value[n - 1];
                        if (d < 0)
                            d = -d;
                        assert_true(2 * d <= step); /* within half a step, exact at q 0 */
                    }
                } else {
                    assert_true(frames < k + extra); /* the encoder's empty frame */
                }
                frames++;
            }
        }
    }
done:
    return frames;
}

static void every_length_profile_quant_and_framing(void **state)
{
    static const uint8_t flags[3] = {0, PEPFAP_FBA_START_CODES, PEPFAP_FBA_START_CODES | PEPFAP_FBA_INTEGRITY};
    unsigned prof, fl, q, pat;
    unsigned long streams = 0, moved = 0, empty = 0;
    (void)state;
    for (prof = 0; prof < 2; prof++)
        for (fl = 0; fl < 3; fl++)
            for (q = 0; q <= 31; q++)
                for (pat = 0; pat < 5; pat++) {
                    pepfap_fba_config_t cfg;
                    pepfap_fba_enc_t enc;
                    size_t len = 0, words;
                    unsigned k;
                    uint8_t dflags = (flags[fl] & PEPFAP_FBA_INTEGRITY) ? PEPFAP_FBADEC_INTEGRITY : 0;
                    seed = 1u + q * 7u + pat * 131u + prof * 1031u + fl * 7919u;
                    pepfap_fba_config_default(&cfg);
                    cfg.profile = prof ? PEPFAP_FBA_INTER : PEPFAP_FBA_INTRA_ONLY;
                    cfg.fap_quant = (uint8_t)q;
                    cfg.flags = flags[fl];
                    cfg.intra_period = (uint16_t)(q % 2u ? 0u : 25u);
                    words = pepfap_fba_enc_work_words(&cfg, NULL);
                    assert_true(words <= sizeof enc_work / sizeof enc_work[0]);
                    assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, prof ? enc_work : NULL, prof ? words : 0),
                                     PEPFAP_OK);
                    for (k = 1; k <= MAX_FRAMES; k++) {
                        pepfap_fba_enc_t tail = enc;
                        size_t n, tlen;
                        unsigned got;
                        pepfap_err_t e;
                        make_frame(pat, k - 1, q, &src[k - 1]);
                        e = pepfap_fba_enc_frame(&enc, &src[k - 1], stream + len, sizeof stream - len, &n);
                        if (e != PEPFAP_OK)
                            print_message("e=%d prof %u fl %u q %u pat %u k %u\n", (int)e, prof, fl, q, pat, k);
                        assert_true(e == PEPFAP_OK);
                        len += n;
                        tail = enc;
                        assert_int_equal(pepfap_fba_enc_end(&tail, stream + len, sizeof stream - len, &tlen),
                                         PEPFAP_OK);
                        assert_true(tail.frames == k || tail.frames == k + 1u);
                        if (tail.frames == k + 1u)
                            empty++;
                        if (!(enc.last_events & PEPFAP_FBA_EV_START_CODE) && enc.last_bits <= enc.nacc &&
                            !(cfg.flags & PEPFAP_FBA_INTEGRITY))
                            moved++; /* the tail moved the last frame behind a start code */
                        got = decode_and_check(len + tlen, k, q, dflags, tail.frames - k);
                        assert_int_equal(got, tail.frames);
                        streams++;
                    }
                }
    assert_int_equal(streams, 2ul * 3ul * 32ul * 5ul * MAX_FRAMES);
    /* the case of the issue happens, and often: the test exercises the fix */
    assert_true(moved > 100ul);
    print_message("%lu streams, %lu with the last frame moved behind a start code, %lu with an empty end frame\n",
                  streams, moved, empty);
}

/* The stream as the encoder used to write it (pepfap 8870ed0, `pepfap encode l.fap
 * --quant 31 --profile inter --intra-period 0 --no-start-codes`): the fourth frame (bits 001001,
 * stuffing 01) lies in the byte before the end code. A decoder of the standard finds the end code
 * first; ours reports the hidden frame as dropped (PEPFAP_ERR_TRUNCATED) instead of discarding
 * it silently. The same stream as the encoder writes it now carries it behind a plane start code
 * (00 00 01 BB 25) and decodes to 4 frames. */
static void hidden_last_frame_is_counted_as_dropped(void **state)
{
    static const uint8_t old[] = {0x00, 0x00, 0x01, 0xBA, 0xB1, 0x90, 0x1F, 0x96, 0x00, 0x02, 0x49, 0x24, 0x90, 0x38,
                                  0x7F, 0xFF, 0xF0, 0xFF, 0xFF, 0xDF, 0xC9, 0x93, 0x25, 0x00, 0x00, 0x01, 0xB1};
    static const uint8_t moved[] = {0x7F, 0x00, 0x00, 0x01, 0xBB, 0x25, 0x00, 0x00, 0x01, 0xB1};
    pepfap_fba_config_t cfg;
    pepfap_fba_enc_t enc;
    size_t len = 0, n;
    unsigned i, k;
    int frames = 0, errors = 0;
    pepfap_err_t r;
    pepfap_fap_frame_t f;
    pepfap_fba_dec_config_t dc = {dec_buf, sizeof dec_buf, 0, dec_models, PEPFAP_FBADEC_MODEL_WORDS_MAX};
    (void)state;
    assert_int_equal(pepfap_fba_dec_init(&dec, &dc), PEPFAP_OK);
    assert_int_equal(pepfap_fba_dec_feed(&dec, old, sizeof old, &n), PEPFAP_OK);
    assert_int_equal(pepfap_fba_dec_finish(&dec), PEPFAP_OK);
    for (i = 0; i < 20 && (r = pepfap_fba_dec_poll(&dec, &f, NULL)) != PEPFAP_END; i++) {
        if (r == PEPFAP_FRAME)
            frames++;
        else if (r == PEPFAP_ERR_TRUNCATED)
            errors++;
        else
            fail();
    }
    assert_int_equal(frames, 3);
    assert_int_equal(errors, 1);
    assert_int_equal(pepfap_fba_dec_stats(&dec)->errors, 1);

    /* the encoder now: the same four frames */
    pepfap_fba_config_default(&cfg);
    cfg.fap_quant = 31;
    cfg.flags = 0;
    cfg.intra_period = 0;
    assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, enc_work, pepfap_fba_enc_work_words(&cfg, NULL)), PEPFAP_OK);
    for (k = 0; k < 4; k++) {
        pepfap_fap_clear(&f);
        pepfap_fap_set(&f, 3, 0);
        assert_int_equal(pepfap_fba_enc_frame(&enc, &f, stream + len, sizeof stream - len, &n), PEPFAP_OK);
        len += n;
    }
    assert_int_equal(pepfap_fba_enc_end(&enc, stream + len, sizeof stream - len, &n), PEPFAP_OK);
    len += n;
    assert_int_equal(len, 22 + sizeof moved);
    assert_memory_equal(stream, old, 22); /* the same first three frames */
    assert_memory_equal(stream + 22, moved, sizeof moved);
    for (k = 0; k < 4; k++)
        pepfap_fap_clear(&src[k]), pepfap_fap_set(&src[k], 3, 0);
    assert_int_equal(decode_and_check(len, 4, 31, 0, 0), 4);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(hidden_last_frame_is_counted_as_dropped),
        cmocka_unit_test(every_length_profile_quant_and_framing),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
