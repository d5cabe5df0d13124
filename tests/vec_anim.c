/* SPDX-License-Identifier: Zlib */
/* pepfap_anim on every target (make test-cross, make test-avr): the same seed gives the same
 * frames, bit for bit, on the host, i686, big-endian s390x and AVR (16-bit int). The checksums
 * are the host's (the first run of this program); what this proves is that every ISA agrees
 * with them. The behaviour itself is checked in tests/test_anim.c. */
#include "pepfap_anim.h"
#include "vec.h"

#ifndef VEC_ANIM_CRC
#define VEC_ANIM_CRC 2847159320ul /* x86-64 gcc 12; i686, s390x and AVR must match */
#endif

static uint32_t crc_add(uint32_t crc, const pepfap_pep_frame_t *p)
{
    const pepfap_q14_t *v = p->value;
    unsigned i, b;
    for (i = 0; i < PEPFAP_NUM_PEPS + PEPFAP_NUM_SIDED_PEPS; i++) {
        uint16_t x = (uint16_t)(i < PEPFAP_NUM_PEPS ? v[i] : p->right[i - PEPFAP_NUM_PEPS]);
        for (b = 0; b < 16u; b++) {
            uint32_t bit = ((crc >> 31) ^ (uint32_t)(x >> (15u - b))) & 1u;
            crc = (crc << 1) ^ (bit ? 0x04C11DB7ul : 0ul);
        }
    }
    return crc;
}

static const pepfap_viseme_key_t phrase[] = {{1, 0}, {10, 120}, {1, 280}, {10, 400}, {1, 600}, {10, 720},
                                              {1, 880}, {10, 1000}, {12, 1100}, {13, 1250}, {0, 1400}};

int main(void)
{
    static pepfap_anim_t a;
    pepfap_anim_config_t cfg;
    pepfap_pep_frame_t out;
    uint32_t crc = 0xFFFFFFFFul;
    unsigned k;
    int lid_min = 0;
    pepfap_anim_config_default(&cfg);
    cfg.seed = 424242ul;
    VEC_EQ(pepfap_anim_init(&a, &cfg), PEPFAP_OK, "init");
    VEC_EQ(pepfap_anim_expression(&a, PEPFAP_EXPR_JOY, 12000, PEPFAP_REGION_ALL, 800, PEPFAP_EASE_DAMPED), PEPFAP_OK,
           "joy");
    for (k = 0; k < 3000u; k++) {
        if (k == 500u)
            VEC_EQ(pepfap_anim_say(&a, phrase, 11), PEPFAP_OK, "say");
        if (k == 1500u)
            VEC_EQ(pepfap_anim_expression(&a, PEPFAP_EXPR_SURPRISE, 16384, PEPFAP_REGION_BROWS | PEPFAP_REGION_EYES, 300,
                                          PEPFAP_EASE_INOUT),
                   PEPFAP_OK, "surprise");
        if (pepfap_anim_tick(&a, &out) != PEPFAP_OK)
            break;
        if (out.value[PEPFAP_PEP_2_1] < lid_min)
            lid_min = out.value[PEPFAP_PEP_2_1];
        crc = crc_add(crc, &out);
    }
    VEC_EQ(k, 3000, "ticks");
    VEC_EQ(lid_min, -16384, "a blink closed the lids");
    VEC_EQ(crc, VEC_ANIM_CRC, "3000 frames of joy, speech, surprise and idle: checksum %s", "(the host's)");
    return vec_report();
}
