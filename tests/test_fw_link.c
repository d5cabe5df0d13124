/* SPDX-License-Identifier: Zlib */
/* The firmware link (SPEC.md "Firmware ranges", "Symmetric mode"): fitted intra ranges sent as
 * range tables every cfg.table_period frames, one side of each equal left/right pair, read back
 * by our decoder with its left/right interpolation. Expected values: the spec's quantiser
 * (mpeg4-fap-coding.md 8.3) applied to pep_to_fap()'s output, re-implemented here. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "dec_loop.h"
#include "pepfap.h"

#define NFRAMES 300
#define PEP_FAPS 40

static uint32_t rng = 99u;
static uint32_t next_rand(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 17;
    rng ^= rng << 5;
    return rng;
}

/* Frame k of the test sequence: the paper's expressions at rising intensity, then random PEPs
 * (the ends often). */
static void pep_frame(unsigned k, pepfap_fap_frame_t *f)
{
    pepfap_pep_frame_t pep;
    unsigned i;
    if (k < 100) {
        assert_true(pepfap_expression_pep((pepfap_expression_id_t)(k % PEPFAP_NUM_EXPRESSIONS),
                                          (pepfap_q14_t)(k * 163u), &pep) >= 0);
    } else {
        memset(&pep, 0, sizeof pep);
        for (i = 0; i < PEPFAP_NUM_PEPS; i++) {
            uint32_t r = next_rand();
            pep.value[i] = (r & 3u) == 0 ? 16384 : (r & 3u) == 1 ? -16384
                                                                 : (pepfap_q14_t)((int32_t)((r >> 2) % 32769u) - 16384);
        }
    }
    assert_true(pep_to_fap(&pep, PEPFAP_DEFAULT_OPTIONS, f) >= 0);
}

static uint8_t stream[NFRAMES * 120];
static size_t frame_end[NFRAMES], stream_len;
static pepfap_fba_ranges_t ranges;

static void encode(const pepfap_fba_config_t *cfg, uint16_t *work, size_t words)
{
    pepfap_fba_enc_t enc;
    pepfap_fap_frame_t f;
    size_t len;
    unsigned k;
    stream_len = 0;
    assert_int_equal(pepfap_fba_enc_init(&enc, cfg, work, words), PEPFAP_OK);
    rng = 99u;
    for (k = 0; k < NFRAMES; k++) {
        pep_frame(k, &f);
        assert_int_equal(pepfap_fap_lr_drop_right(&f), 16);
        assert_true(stream_len + PEPFAP_FBA_FRAME_BYTES_MAX <= sizeof stream);
        /* PEPFAP_OK, not PEPFAP_CLAMPED: every pep_to_fap() value fits the fitted ranges */
        assert_int_equal(pepfap_fba_enc_frame(&enc, &f, stream + stream_len, sizeof stream - stream_len, &len),
                         PEPFAP_OK);
        stream_len += len;
        frame_end[k] = stream_len;
    }
    assert_int_equal(pepfap_fba_enc_end(&enc, stream + stream_len, sizeof stream - stream_len, &len), PEPFAP_OK);
    stream_len += len;
}

/* Decodes stream[from..] and checks every frame against the source from frame `first` on. */
static unsigned decode_and_check(size_t from, unsigned first, uint8_t flags, unsigned q)
{
    static uint8_t buf[1024];
    static uint16_t models[8000];
    dec_loop_t dl;
    pepfap_fba_dec_info_t info;
    pepfap_fap_frame_t got, want;
    unsigned k = first, n;
    int r;
    dec_loop_init(&dl, buf, sizeof buf, models, sizeof models / sizeof models[0], flags, stream + from,
                  stream_len - from);
    rng = 99u;
    for (n = 0; n < first; n++)
        pep_frame(n, &want); /* the random sequence up to the first frame */
    while ((r = dec_loop_next(&dl, &got, &info)) != PEPFAP_NEED_INPUT) {
        if (r == PEPFAP_END) {
            if (dl.finished)
                return k - first;
            continue;
        }
        if (r < 0 && from > 0 && k == first)
            continue; /* a late receiver: frames dropped before the first one it can read */
        assert_int_equal(r, PEPFAP_FRAME);
        assert_true(k < NFRAMES);
        pep_frame(k, &want);
        /* the 40 PEP FAPs, the right sides filled in by the interpolation */
        assert_memory_equal(got.mask, want.mask, PEPFAP_MASK_BYTES);
        dec_loop_check_values(&got, &want, q, info.is_intra, k);
        k++;
    }
    fail_msg("the stream ended without an end code after the last byte");
    return 0;
}

static void link_config(pepfap_fba_config_t *cfg, unsigned q)
{
    pepfap_fba_config_default(cfg);
    cfg->profile = PEPFAP_FBA_INTRA_ONLY;
    cfg->flags = PEPFAP_FBA_START_CODES | PEPFAP_FBA_INTEGRITY;
    cfg->fap_quant = (uint8_t)q;
    cfg->table_period = 50;
    assert_int_equal(pepfap_fba_pep_ranges(q, 1, &ranges), PEPFAP_OK);
    cfg->ranges = &ranges;
}

static void intra_only_link_reads_back(void **state)
{
    pepfap_fba_config_t cfg;
    unsigned q;
    (void)state;
    for (q = 1; q <= 31; q += 7) {
        link_config(&cfg, q);
        encode(&cfg, NULL, 0);
        assert_int_equal(decode_and_check(0, 0, PEPFAP_FBADEC_INTEGRITY, q), NFRAMES);
    }
}

/* A receiver that starts at a frame with the tables reads the stream from there (frame 100: an
 * integrity stream has a plane start code at every frame boundary). */
static void late_receiver_from_a_table_frame(void **state)
{
    pepfap_fba_config_t cfg;
    (void)state;
    link_config(&cfg, 8);
    encode(&cfg, NULL, 0);
    assert_int_equal(decode_and_check(frame_end[99], 100, PEPFAP_FBADEC_INTEGRITY, 8), NFRAMES - 100);
}

/* A receiver that starts between two table frames decodes with its default ranges: on this
 * sequence, as on the demo's, every such frame is dropped (decoded with other symbol counts, the
 * frame ends at another bit: with the CRC its '1' stuffing and CRC do not line up, without it
 * the parse runs into the next start code) and nothing is emitted before the next table frame
 * (50 or 100); from there on every frame is right. The syntax does not guarantee it; this checks
 * it stays so for the link's configuration, with and without the CRC (SPEC.md 4.1). */
static void late_receiver_between_table_frames_emits_nothing_wrong(void **state)
{
    pepfap_fba_config_t cfg;
    unsigned k, crc, t;
    (void)state;
    for (crc = 0; crc < 2; crc++) {
        link_config(&cfg, 8);
        if (!crc)
            cfg.flags = PEPFAP_FBA_START_CODES; /* the plane start codes still mark every frame */
        encode(&cfg, NULL, 0);
        for (k = 1; k < 100; k++) {
            if (k == 50)
                continue; /* a table frame */
            t = k < 50 ? 50 : 100;
            assert_int_equal(decode_and_check(frame_end[k - 1], t, crc ? PEPFAP_FBADEC_INTEGRITY : 0u, 8), NFRAMES - t);
        }
    }
}

static void inter_link_reads_back(void **state)
{
    static uint16_t work[6000];
    pepfap_fba_config_t cfg;
    (void)state;
    link_config(&cfg, 8);
    cfg.profile = PEPFAP_FBA_INTER;
    cfg.intra_period = 25;
    assert_true(pepfap_fba_enc_work_words(&cfg, NULL) <= sizeof work / sizeof work[0]);
    encode(&cfg, work, sizeof work / sizeof work[0]);
    assert_int_equal(decode_and_check(0, 0, PEPFAP_FBADEC_INTEGRITY, 8), NFRAMES);
}

/* Which frames carry the tables: the bits of identical frames differ by exactly the tables,
 * 2 x (18 markers + 5 bits x 24 FAPs) = 276 (intra-only: no inter tables), and the frame rate
 * fields that go with them (13 bits). */
static void tables_every_table_period_frames(void **state)
{
    pepfap_fba_config_t cfg;
    pepfap_fba_enc_t enc;
    pepfap_fap_frame_t f;
    uint16_t bits[13];
    size_t len;
    unsigned k, period;
    (void)state;
    for (period = 0; period <= 5; period += 5) {
        link_config(&cfg, 8);
        cfg.flags = 0; /* plain: no stuffing to a byte boundary, exact bit counts */
        cfg.table_period = (uint8_t)period;
        assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, NULL, 0), PEPFAP_OK);
        pep_frame(1, &f); /* joy */
        pepfap_fap_lr_drop_right(&f);
        for (k = 0; k < 13; k++) {
            if (k == 7)
                pepfap_fba_enc_request_intra(&enc); /* a receiver asked: tables at once */
            assert_int_equal(pepfap_fba_enc_frame(&enc, &f, stream, sizeof stream, &len), PEPFAP_OK);
            bits[k] = enc.last_bits;
        }
        for (k = 1; k < 13; k++) {
            int tables = period == 0 || k == 5 || k == 7 || k == 12;
            /* + the frame rate fields (8 + 4 + 1 bits), which go with the tables */
            assert_int_equal(bits[k], bits[2] + (tables && period ? 276 + 13 : 0));
        }
    }
}

/* New ranges in the middle of a table period (pepfap_fba_enc_set_ranges) go out at once: frame 3
 * carries the tables although table_period 50 has not passed, and decodes right. */
static void set_ranges_sends_the_new_tables_at_once(void **state)
{
    static pepfap_fba_ranges_t wider;
    pepfap_fba_config_t cfg;
    pepfap_fba_enc_t enc;
    pepfap_fap_frame_t f;
    uint16_t bits[6];
    size_t len;
    unsigned k;
    (void)state;
    link_config(&cfg, 8);
    cfg.flags = 0;
    assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, NULL, 0), PEPFAP_OK);
    wider = ranges;
    wider.intra_max[2] = 20; /* F3 */
    pep_frame(1, &f);
    pepfap_fap_lr_drop_right(&f);
    for (k = 0; k < 6; k++) {
        if (k == 3)
            assert_int_equal(pepfap_fba_enc_set_ranges(&enc, &wider, 0), PEPFAP_OK);
        assert_int_equal(pepfap_fba_enc_frame(&enc, &f, stream, sizeof stream, &len), PEPFAP_OK);
        bits[k] = enc.last_bits;
    }
    /* frame 3: tables and rate again (+ 289 bits, and F3's symbol now one of 151 instead of 16) */
    assert_int_equal(bits[2], bits[1]);
    assert_true(bits[3] >= bits[2] + 289);
    assert_true(bits[4] <= bits[2] + 5); /* then no tables again, F3 a little dearer */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(intra_only_link_reads_back),
        cmocka_unit_test(late_receiver_from_a_table_frame),
        cmocka_unit_test(late_receiver_between_table_frames_emits_nothing_wrong),
        cmocka_unit_test(inter_link_reads_back),
        cmocka_unit_test(tables_every_table_period_frames),
        cmocka_unit_test(set_ranges_sends_the_new_tables_at_once),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
