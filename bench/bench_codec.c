/* SPDX-License-Identifier: Zlib */
/* bench_codec.h on top of the library's encoder (include/pepfap_fba_enc.h).
 * BENCH_HAVE_ENCODER is set by mk/bench.mk when the library defines pepfap_fba_enc_frame. */
#include "bench.h"
#include "bench_codec.h"

#ifndef BENCH_HAVE_ENCODER
#define BENCH_HAVE_ENCODER 0
#endif

#if BENCH_HAVE_ENCODER

/* Without a workspace (the 328P programs) the INTER encoder never starts: one context less of
 * the 2 KB of RAM (bench_enc_begin() refuses it before touching encoders[]). */
#if BENCH_WORK_WORDS > 0
static pepfap_fba_enc_t encoders[BENCH_NUM_ENC];
static pepfap_fba_enc_fap_t tables[BENCH_NUM_ENC][PEPFAP_FBA_ENC_TABLE_ENTRIES];
#else
static pepfap_fba_enc_t encoders[1];
static pepfap_fba_enc_fap_t tables[1][PEPFAP_FBA_ENC_TABLE_ENTRIES];
#endif
#if BENCH_WORK_WORDS > 0
static uint16_t work[BENCH_WORK_WORDS];
#endif

int bench_enc_begin(bench_enc_id_t id, const uint8_t mask[PEPFAP_MASK_BYTES])
{
    pepfap_fba_config_t cfg;
    uint16_t *ws = NULL;
    size_t words = 0;
    pepfap_fba_config_default(&cfg);
    cfg.profile = id == BENCH_ENC_INTER ? PEPFAP_FBA_INTER : PEPFAP_FBA_INTRA_ONLY;
    if (id == BENCH_ENC_INTER) {
        size_t need = pepfap_fba_enc_work_words(&cfg, mask);
        if (need > BENCH_WORK_WORDS) {
            bench_print("NOTE inter_workspace_words");
            bench_print_u32("need", (uint32_t)need);
            bench_print_u32("have", (uint32_t)BENCH_WORK_WORDS);
            bench_print("\n");
            return -1;
        }
#if BENCH_WORK_WORDS == 0
        return -1;
#endif
#if BENCH_WORK_WORDS > 0
        ws = work;
        words = BENCH_WORK_WORDS;
#endif
    }
    if (pepfap_fba_enc_init(&encoders[id], &cfg, ws, words) < 0)
        return -1;
    /* the optional speed table (issue 11): 292 bytes per encoder; -DBENCH_ENC_TABLE=0 measures
     * the encoder without it (what the 328P serial demo runs) */
#if !defined(BENCH_ENC_TABLE) || BENCH_ENC_TABLE
    return pepfap_fba_enc_set_table(&encoders[id], tables[id], PEPFAP_FBA_ENC_TABLE_ENTRIES) < 0 ? -1 : 0;
#else
    (void)tables;
    return 0;
#endif
}

int bench_enc_frame(bench_enc_id_t id, const pepfap_fap_frame_t *frame, uint8_t *buf, size_t cap,
                    size_t *len)
{
    return pepfap_fba_enc_frame(&encoders[id], frame, buf, cap, len);
}

int bench_enc_last_was_intra(bench_enc_id_t id)
{
    return (encoders[id].last_events & PEPFAP_FBA_EV_INTRA) != 0;
}

uint32_t bench_enc_last_bits(bench_enc_id_t id) { return encoders[id].last_bits; }

#else /* no encoder in this library yet */

int bench_enc_begin(bench_enc_id_t id, const uint8_t mask[PEPFAP_MASK_BYTES])
{
    (void)id;
    (void)mask;
    return -1;
}

int bench_enc_frame(bench_enc_id_t id, const pepfap_fap_frame_t *frame, uint8_t *buf, size_t cap,
                    size_t *len)
{
    (void)id;
    (void)frame;
    (void)buf;
    (void)cap;
    *len = 0;
    return -1;
}

int bench_enc_last_was_intra(bench_enc_id_t id)
{
    (void)id;
    return 0;
}

uint32_t bench_enc_last_bits(bench_enc_id_t id)
{
    (void)id;
    return 0;
}

#endif
