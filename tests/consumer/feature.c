/* SPDX-License-Identifier: Zlib */
/* One feature of pepfap.mk at a time (USE_CORE, USE_ENC, USE_DEC, USE_SERVO): calls its entry
 * points, so that a source missing from the feature's list fails to link. */
#include <pepfap.h>
#include <stdio.h>

int main(void)
{
    int bad = 0;
#ifdef USE_CORE
    pepfap_pep_frame_t pep;
    pepfap_fap_frame_t fap;
    bad |= pepfap_expression_pep(PEPFAP_EXPR_SURPRISE, PEPFAP_Q14_ONE, &pep) < 0;
    bad |= pep_to_fap(&pep, PEPFAP_DEFAULT_OPTIONS, &fap) < 0;
    bad |= pepfap_strerror(PEPFAP_ERR_ARG) == NULL;
#endif
#ifdef USE_ENC
    {
        pepfap_fba_config_t cfg;
        pepfap_fba_enc_t enc;
        uint8_t buf[PEPFAP_FBA_FRAME_BYTES_MAX];
        size_t len = 0;
        pepfap_fba_config_default(&cfg);
        cfg.profile = PEPFAP_FBA_INTRA_ONLY;
        bad |= pepfap_fba_enc_init(&enc, &cfg, NULL, 0) < 0;
        bad |= pepfap_fba_enc_frame(&enc, &fap, buf, sizeof buf, &len) < 0 || len == 0;
    }
#endif
#ifdef USE_DEC
    {
        static uint8_t in[64];
        pepfap_fba_dec_config_t dcfg = {in, sizeof in, 0, NULL, 0};
        pepfap_fba_dec_t dec;
        size_t used;
        bad |= pepfap_fba_dec_init(&dec, &dcfg) < 0;
        bad |= pepfap_fba_dec_feed(&dec, (const uint8_t *)"\0\0\1", 3, &used) < 0;
    }
#endif
#ifdef USE_SERVO
    {
        pepfap_servo_t servo;
        bad |= pepfap_servo_init(&servo, &pepfap_servo_hobby_face) < 0;
        bad |= pepfap_servo_update(&servo, NULL) < 0;
    }
#endif
    printf("feature program: %s\n", bad ? "FAILED" : "ok");
    return bad;
}
