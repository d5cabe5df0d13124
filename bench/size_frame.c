/* SPDX-License-Identifier: Zlib */
/*
 * The smallest firmware that runs the frame path (PEPs -> pep_to_fap() -> one encoded frame),
 * linked per target and profile so that its flash and static RAM can be read with size(1).
 * BENCH_PROFILE:
 *   0  the general encoder, INTRA_ONLY (with its speed table)
 *   1  the general encoder, INTER (the INTER workspace is not included: it is the caller's
 *      and its size depends on the mask; bench/report.sh lists it separately)
 *   2  the firmware link encoder (pepfap_fba_link.h), the 40-FAP configuration of issue 11:
 *      fap_quant 1, built-in ranges, start codes
 *   3  the firmware link encoder, the serial demo's link: fap_quant 8, fitted ranges (tables
 *      every 50 frames), start codes and CRC; symmetric mode (pepfap_fap_lr_drop_right())
 * Nothing here is run.
 */
#include "pepfap.h"

#ifndef BENCH_PROFILE
#define BENCH_PROFILE 0
#endif

static pepfap_pep_frame_t pep;
static pepfap_fap_frame_t fap;
volatile size_t bench_sink; /* keeps the results alive */

#if BENCH_PROFILE >= 2
#include "pepfap_fba_link.h"

static pepfap_fba_link_t link;
static uint8_t out[PEPFAP_FBA_LINK_FRAME_BYTES_MAX];

int main(void);
int main(void)
{
#if BENCH_PROFILE == 2
    static const pepfap_fba_link_config_t cfg = {&pepfap_fba_link_q1, 25, PEPFAP_FBA_START_CODES, 0};
#else
    static const pepfap_fba_link_config_t cfg = {&pepfap_fba_link_q8_fitted, 25,
                                                 PEPFAP_FBA_START_CODES | PEPFAP_FBA_INTEGRITY, 50};
#endif
    size_t len = 0;
    if (pepfap_fba_link_init(&link, &cfg) < 0)
        return 1;
    for (;;) {
        if (pep_to_fap(&pep, PEPFAP_DEFAULT_OPTIONS, &fap) >= 0) {
#if BENCH_PROFILE == 3
            (void)pepfap_fap_lr_drop_right(&fap);
#endif
            if (pepfap_fba_link_frame(&link, &fap, out, sizeof out, &len) >= 0)
                bench_sink = len;
        }
        pep.value[0] = (pepfap_q14_t)(pep.value[0] + 1);
    }
}
#else
static pepfap_fba_enc_t enc;
static pepfap_fba_enc_fap_t table[PEPFAP_FBA_ENC_TABLE_ENTRIES]; /* the speed table (issue 11) */
static uint8_t out[PEPFAP_FBA_FRAME_BYTES_MAX];

int main(void);
int main(void)
{
    pepfap_fba_config_t cfg;
    size_t len = 0;
    pepfap_fba_config_default(&cfg);
    cfg.profile = BENCH_PROFILE ? PEPFAP_FBA_INTER : PEPFAP_FBA_INTRA_ONLY;
    if (pepfap_fba_enc_init(&enc, &cfg, NULL, 0) < 0 ||
        pepfap_fba_enc_set_table(&enc, table, PEPFAP_FBA_ENC_TABLE_ENTRIES) < 0)
        return 1;
    for (;;) {
        if (pep_to_fap(&pep, PEPFAP_DEFAULT_OPTIONS, &fap) >= 0 &&
            pepfap_fba_enc_frame(&enc, &fap, out, sizeof out, &len) >= 0)
            bench_sink = len;
        pep.value[0] = (pepfap_q14_t)(pep.value[0] + 1);
    }
}
#endif
