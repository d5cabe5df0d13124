/* SPDX-License-Identifier: Zlib */
/*
 * Golden FBA streams: inputs and the exact bytes, each derived by hand from
 * ref/spec/mpeg4-fap-coding.md, bit by bit, in tests/golden/NAME.md (with the independent
 * model tests/golden/fba_ref.py, written from the spec, as the pencil). Used by
 * tests/test_fba_enc.c (CMocka) and tests/vec_fba.c (cross-target run). Plain C99, no heap.
 */
#ifndef PEPFAP_GOLDEN_FBA_H
#define PEPFAP_GOLDEN_FBA_H

#include <stddef.h>
#include <stdint.h>

#include "pepfap.h"

#define GOLDEN_MAX_FRAMES 3

typedef struct {
    const char *name;
    uint8_t profile, fap_quant, flags;
    unsigned nframes;
    /* per frame: up to 3 low-level FAPs (number, value), 0-terminated */
    struct {
        uint8_t fap[3];
        int32_t value[3];
        uint8_t has_expression;
        pepfap_expression_t expression;
    } frame[GOLDEN_MAX_FRAMES];
    const uint8_t *bytes; /* the whole stream: object start code .. end code */
    size_t nbytes;
    uint8_t pep_ranges;   /* 1: cfg.ranges = pepfap_fba_pep_ranges(fap_quant, 1) */
    uint8_t table_period; /* cfg.table_period */
} golden_fba_t;

/* golden/intra2.md: one intra frame, FAP 3 = 250 (level 63, spec 8.5) and FAP 19 = -37, q 1. */
static const uint8_t golden_intra2_bytes[] = {
    0x00, 0x00, 0x01, 0xBA, 0xB1, 0x90, 0x01, 0x96, 0x00, 0x02, 0xC0,
    0x04, 0x92, 0x49, 0x00, 0x78, 0x89, 0x82, 0x00, 0x00, 0x01, 0xB1};
/* golden/inter2.md: intra + 2 inter frames of FAP 3 (250, 262, 262), INTER profile, q 1. */
static const uint8_t golden_inter2_bytes[] = {
    0x00, 0x00, 0x01, 0xBA, 0xB1, 0x90, 0x01, 0x96, 0x00, 0x02, 0x49, 0x24, 0x90, 0x38,
    0x7F, 0xFF, 0xF0, 0xFF, 0xFF, 0xDE, 0x20, 0x9E, 0x4A, 0x05, 0x00, 0x00, 0x01, 0xB1};
/* golden/expr.md: FAP 2 segment (joy 40, surprise 21, init_face) + FAP 3 = 100, q 2. */
static const uint8_t golden_expr_bytes[] = {
    0x00, 0x00, 0x01, 0xBA, 0xB1, 0x90, 0x02, 0xAD, 0x80, 0x00, 0x92,
    0x49, 0x24, 0x03, 0x11, 0x07, 0x3E, 0x77, 0x00, 0x00, 0x01, 0xB1};
/* golden/stuff.md: FAPs 3, 4, 5 at the top of their ranges: 22 coded zeros, a stuffed '1'. */
static const uint8_t golden_stuff_bytes[] = {
    0x00, 0x00, 0x01, 0xBA, 0xB1, 0x90, 0x01, 0x97, 0x80, 0x02, 0x49, 0x24,
    0x90, 0x00, 0x00, 0x00, 0x20, 0x01, 0x7F, 0x00, 0x00, 0x01, 0xB1};
/* golden/sc.md: the intra2 frame behind a plane start code (0x7F stuffing, 00 00 01 BB). */
/* golden/fwlink.md: the firmware link's syntax (SPEC.md 4.5, 4.6): intra-only, q 8, PEP-fitted
 * intra tables and frame rate in frames 0 and 2 (table_period 2), left sides only (F19, F23;
 * F20, F24 dropped). */
static const uint8_t golden_fwlink_bytes[] = {
    0x00, 0x00, 0x01, 0xBA, 0xB1, 0x90, 0x08, 0x96, 0x00, 0x02, 0xC4, 0x04, 0x92, 0x49, 0x0C, 0x8B, 0xE5,
    0x47, 0xFF, 0xC1, 0xE8, 0xA3, 0xFF, 0xC5, 0xFF, 0xEE, 0x84, 0x4B, 0x00, 0x01, 0x62, 0x02, 0x49, 0x24,
    0x80, 0x48, 0x2C, 0x7D, 0x8C, 0x80, 0x44, 0xB0, 0x00, 0x16, 0x20, 0x24, 0x92, 0x48, 0x64, 0x5F, 0x2A,
    0x3F, 0xFE, 0x0F, 0x45, 0x1F, 0xFF, 0xFF, 0x2F, 0x6F, 0x00, 0x00, 0x01, 0xB1};
static const uint8_t golden_sc_bytes[] = {
    0x00, 0x00, 0x01, 0xBA, 0x7F, 0x00, 0x00, 0x01, 0xBB, 0xB1, 0x90, 0x01, 0x96, 0x00,
    0x02, 0xC0, 0x04, 0x92, 0x49, 0x00, 0x78, 0x89, 0x82, 0x00, 0x00, 0x01, 0xB1};

#define GOLDEN_NO_EXPR 0, {0, 0, 0, 0, 0, 0}
static const golden_fba_t golden_fba[] = {
    {"intra2", PEPFAP_FBA_INTRA_ONLY, 1, 0, 1,
     {{{3, 19, 0}, {250, -37, 0}, GOLDEN_NO_EXPR}},
     golden_intra2_bytes, sizeof golden_intra2_bytes, 0, 0},
    {"inter2", PEPFAP_FBA_INTER, 1, 0, 3,
     {{{3, 0, 0}, {250, 0, 0}, GOLDEN_NO_EXPR},
      {{3, 0, 0}, {262, 0, 0}, GOLDEN_NO_EXPR},
      {{3, 0, 0}, {262, 0, 0}, GOLDEN_NO_EXPR}},
     golden_inter2_bytes, sizeof golden_inter2_bytes, 0, 0},
    {"expr", PEPFAP_FBA_INTRA_ONLY, 2, 0, 1,
     {{{3, 0, 0}, {100, 0, 0}, 1, {1, 40, 6, 21, 1, 0}}},
     golden_expr_bytes, sizeof golden_expr_bytes, 0, 0},
    {"stuff", PEPFAP_FBA_INTRA_ONLY, 1, 0, 1,
     {{{3, 4, 5}, {4320, 1200, 3720}, GOLDEN_NO_EXPR}},
     golden_stuff_bytes, sizeof golden_stuff_bytes, 0, 0},
    {"sc", PEPFAP_FBA_INTRA_ONLY, 1, PEPFAP_FBA_START_CODES, 1,
     {{{3, 19, 0}, {250, -37, 0}, GOLDEN_NO_EXPR}},
     golden_sc_bytes, sizeof golden_sc_bytes, 0, 0},
    {"fwlink", PEPFAP_FBA_INTRA_ONLY, 8, 0, 3,
     {{{3, 19, 23}, {450, 300, -60000}, GOLDEN_NO_EXPR},
      {{3, 19, 23}, {200, 1050, 30000}, GOLDEN_NO_EXPR},
      {{3, 19, 23}, {0, -450, 60000}, GOLDEN_NO_EXPR}},
     golden_fwlink_bytes, sizeof golden_fwlink_bytes, 1, 2},
};
#define GOLDEN_FBA_COUNT (sizeof golden_fba / sizeof golden_fba[0])

static void golden_frame(const golden_fba_t *g, unsigned k, pepfap_fap_frame_t *f)
{
    unsigned j;
    pepfap_fap_clear(f);
    for (j = 0; j < 3u && g->frame[k].fap[j]; j++)
        pepfap_fap_set(f, g->frame[k].fap[j], g->frame[k].value[j]);
    if (g->frame[k].has_expression) {
        f->mask[0] = (uint8_t)(f->mask[0] | 0x02u); /* FAP 2 */
        f->expression = g->frame[k].expression;
    }
}

static void golden_config(const golden_fba_t *g, pepfap_fba_config_t *cfg)
{
    static pepfap_fba_ranges_t ranges;
    pepfap_fba_config_default(cfg);
    cfg->profile = g->profile;
    cfg->fap_quant = g->fap_quant;
    cfg->flags = g->flags;
    cfg->table_period = g->table_period;
    if (g->pep_ranges && pepfap_fba_pep_ranges(g->fap_quant, 1, &ranges) >= 0)
        cfg->ranges = &ranges;
}

/* Encodes golden stream g into out (cap bytes) with the library; returns the length or -1. */
static long golden_encode(const golden_fba_t *g, uint16_t *work, size_t work_words, uint8_t *out,
                          size_t cap)
{
    pepfap_fba_config_t cfg;
    pepfap_fba_enc_t enc;
    pepfap_fap_frame_t f;
    size_t pos = 0, len;
    unsigned k;
    golden_config(g, &cfg);
    if (pepfap_fba_enc_init(&enc, &cfg, work, work_words) != PEPFAP_OK)
        return -1;
    for (k = 0; k < g->nframes; k++) {
        golden_frame(g, k, &f);
        if (pepfap_fba_enc_frame(&enc, &f, out + pos, cap - pos, &len) < 0)
            return -1;
        pos += len;
    }
    if (pepfap_fba_enc_end(&enc, out + pos, cap - pos, &len) < 0)
        return -1;
    return (long)(pos + len);
}

#endif /* PEPFAP_GOLDEN_FBA_H */
