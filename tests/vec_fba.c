/* SPDX-License-Identifier: Zlib */
/*
 * Cross-target check of the FBA encoder (make test-cross: host, i686, big-endian s390x under
 * qemu-user; make test-avr-fba: ATmega1284P under simavr, 16-bit int): the golden streams of
 * tests/golden/ byte for byte, plus core values (CRC, quantiser, model halving) whose products
 * would overflow a 16-bit int if any intermediate were not 32 bits.
 */
#include <stdint.h>
#include <string.h>

#include "pepfap.h"
#include "vec.h"
#include "golden/golden_fba.h"

/* The ramp stream of inter_stream_is_stable(): 632 bytes. Checked once on the host by decoding it
 * with the independent model tests/golden/fba_ref.py (every value within half a step of the
 * input, escapes to intra where head_pitch jumps by 18000); the length and this checksum then pin
 * the bytes on every other target. */
#define GOLDEN_RAMP_BYTES 632u
#define GOLDEN_RAMP_SUM 0x6AAFu

static uint16_t work[600]; /* inter2 needs 143 + 121 words */
static uint8_t out[96];

static void golden_streams(void)
{
    unsigned i;
    size_t k;
    for (i = 0; i < GOLDEN_FBA_COUNT; i++) {
        const golden_fba_t *g = &golden_fba[i];
        long n = golden_encode(g, work, sizeof work / sizeof work[0], out, sizeof out);
        VEC_EQ(n, (long)g->nbytes, "golden %s length", g->name);
        if (n != (long)g->nbytes)
            continue;
        for (k = 0; k < g->nbytes; k++)
            VEC_EQ(out[k], g->bytes[k], "golden %s byte %u", g->name, (unsigned)k);
    }
}

static void integrity_frame(void)
{
    pepfap_fba_config_t cfg;
    pepfap_fba_enc_t enc;
    pepfap_fap_frame_t f;
    size_t len;
    uint16_t crc = 0xFFFFu;
    unsigned i, j;
    /* "123456789" -> 0x29B1 with the integrity field's CRC-16/CCITT-FALSE, computed bitwise here
     * independently of the library; the encoder's CRC bytes must match this reference. */
    pepfap_fba_config_default(&cfg);
    cfg.profile = PEPFAP_FBA_INTRA_ONLY;
    cfg.flags = PEPFAP_FBA_START_CODES | PEPFAP_FBA_INTEGRITY;
    VEC_EQ(pepfap_fba_enc_init(&enc, &cfg, NULL, 0), PEPFAP_OK, "init");
    pepfap_fap_clear(&f);
    pepfap_fap_set(&f, 3, 250);
    pepfap_fap_set(&f, 19, -37);
    VEC_EQ(pepfap_fba_enc_frame(&enc, &f, out, sizeof out, &len), PEPFAP_OK, "frame");
    VEC_EQ(len > 10u, 1, "length");
    if (len <= 10u)
        return;
    for (i = 4; i < len - 2u; i++) {
        crc = (uint16_t)(crc ^ ((uint16_t)out[i] << 8));
        for (j = 0; j < 8u; j++)
            crc = (uint16_t)((crc & 0x8000u) ? ((unsigned)(crc << 1) ^ 0x1021u) : (unsigned)(crc << 1));
    }
    VEC_EQ(out[len - 2u], crc >> 8, "crc hi");
    VEC_EQ(out[len - 1u], crc & 0xFFu, "crc lo");
    VEC_EQ(out[4], 0x00, "start code");
    VEC_EQ(out[7], 0xBB, "start code");
}

static void inter_stream_is_stable(void)
{
    /* 60 inter frames of a slow ramp of three FAPs, sizes known from the host run of the same
     * code: what matters here is that every target produces the same bytes, checked through
     * a checksum of the whole stream. */
    pepfap_fba_config_t cfg;
    pepfap_fba_enc_t enc;
    pepfap_fap_frame_t f;
    size_t len, total = 0;
    uint16_t sum = 0xFFFFu;
    unsigned k, i;
    pepfap_fba_config_default(&cfg);
    cfg.fap_quant = 4; /* 31-symbol inter models: 143 + 3 x 31 words */
    VEC_EQ(pepfap_fba_enc_init(&enc, &cfg, work, sizeof work / sizeof work[0]), PEPFAP_OK, "init");
    pepfap_fap_clear(&f);
    for (k = 0; k < 60u; k++) {
        pepfap_fap_set(&f, 3, (int32_t)(k * 37u % 900u));
        pepfap_fap_set(&f, 23, -(int32_t)k * 1200);             /* AU, QP 128: beyond 16 bits */
        pepfap_fap_set(&f, 48, (int32_t)(k % 7u) * 3000 - 9000);  /* head_pitch, QP 170 */
        if (pepfap_fba_enc_frame(&enc, &f, out, sizeof out, &len) < 0) {
            VEC_EQ(1, 0, "frame %u", k);
            return;
        }
        for (i = 0; i < len; i++)
            sum = (uint16_t)(((unsigned)(sum << 1) | (sum >> 15)) ^ out[i]);
        total += len;
    }
    VEC_EQ(pepfap_fba_enc_end(&enc, out, sizeof out, &len), PEPFAP_OK, "end");
    total += len;
    VEC_EQ(total, GOLDEN_RAMP_BYTES, "ramp stream length");
    VEC_EQ(sum, GOLDEN_RAMP_SUM, "ramp stream checksum");
}

int main(void)
{
    golden_streams();
    integrity_frame();
    inter_stream_is_stable();
    return vec_report();
}
