/* SPDX-License-Identifier: Zlib */
/* A program that uses pepfap the way a firmware or host user does, built against an installed
 * copy (pkg-config), the CMake target, pepfap.mk's lists, the Arduino library... It encodes joy,
 * decodes it again and checks every FAP came back within half a quantiser step; with
 * CONSUMER_NO_MAIN it only has to compile and link (bare-metal builds). */
#include <pepfap.h>

int consumer_run(void);

int consumer_run(void)
{
    static uint8_t stream[2 * PEPFAP_FBA_FRAME_BYTES_MAX + PEPFAP_FBA_END_BYTES_MAX];
    static uint8_t inbuf[PEPFAP_FBA_FRAME_BYTES_MAX + 8u];
    pepfap_pep_frame_t pep;
    pepfap_fap_frame_t fap, back;
    pepfap_fba_config_t cfg;
    pepfap_fba_enc_t enc;
    pepfap_fba_dec_config_t dcfg;
    pepfap_fba_dec_t dec;
    size_t len, used = 0, consumed;
    unsigned n;
    int frames = 0;
    pepfap_err_t r;

    if (pepfap_expression_pep(PEPFAP_EXPR_JOY, PEPFAP_Q14_ONE, &pep) < 0 ||
        pep_to_fap(&pep, PEPFAP_DEFAULT_OPTIONS, &fap) < 0)
        return 1;
    pepfap_fba_config_default(&cfg);
    cfg.profile = PEPFAP_FBA_INTRA_ONLY;
    if (pepfap_fba_enc_init(&enc, &cfg, NULL, 0) < 0 ||
        pepfap_fba_enc_frame(&enc, &fap, stream, sizeof stream, &len) < 0)
        return 2;
    used = len;
    if (pepfap_fba_enc_end(&enc, stream + used, sizeof stream - used, &len) < 0)
        return 3;
    used += len;

    dcfg.buf = inbuf;
    dcfg.buf_size = (uint16_t)sizeof inbuf;
    dcfg.flags = 0;
    dcfg.model_mem = NULL;
    dcfg.model_words = 0;
    if (pepfap_fba_dec_init(&dec, &dcfg) < 0 || pepfap_fba_dec_feed(&dec, stream, used, &consumed) < 0 ||
        consumed != used || pepfap_fba_dec_finish(&dec) < 0)
        return 4;
    while ((r = pepfap_fba_dec_poll(&dec, &back, NULL)) != PEPFAP_END && r != PEPFAP_NEED_INPUT) {
        if (r < 0)
            return 5;
        if (r == PEPFAP_FRAME)
            frames++;
    }
    if (frames != 1)
        return 6;
    for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
        int32_t d = back.value[n - 1] - fap.value[n - 1];
        if (pepfap_fap_is_set(&fap, n) != pepfap_fap_is_set(&back, n) || d > 1 || d < -1)
            return 7; /* fap_quant 1: every FAP step is 1 or 2, so at most 1 unit off */
    }
    return 0;
}

#ifndef CONSUMER_NO_MAIN
#include <stdio.h>
int main(void)
{
    int r = consumer_run();
    printf("consumer (pepfap %s): %s (%d)\n", PEPFAP_VERSION_STRING, r ? "FAILED" : "ok", r);
    return r;
}
#endif
