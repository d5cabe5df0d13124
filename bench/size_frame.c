/* SPDX-License-Identifier: Zlib */
/*
 * The smallest firmware that runs the frame path (PEPs -> pep_to_fap() -> one encoded frame),
 * linked per target and profile so that its flash and static RAM can be read with size(1).
 * BENCH_PROFILE: 0 INTRA_ONLY, 1 INTER (the INTER workspace is not included: it is the caller's
 * and its size depends on the mask; bench/report.sh lists it separately).
 * Nothing here is run.
 */
#include "pepfap.h"

#ifndef BENCH_PROFILE
#define BENCH_PROFILE 0
#endif

static pepfap_pep_frame_t pep;
static pepfap_fap_frame_t fap;
static pepfap_fba_enc_t enc;
static pepfap_fba_enc_fap_t table[PEPFAP_FBA_ENC_TABLE_ENTRIES]; /* the speed table (issue 11) */
static uint8_t out[PEPFAP_FBA_FRAME_BYTES_MAX];
volatile size_t bench_sink; /* keeps the results alive */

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
