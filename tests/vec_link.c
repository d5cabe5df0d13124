/* SPDX-License-Identifier: Zlib */
/*
 * Cross-target check of the firmware link encoder (make test-cross: host, i686, s390x; make
 * test-avr: ATmega1284P under simavr, the 328P's core and 16-bit int): on every target each
 * frame's bytes equal the general encoder's for the same configuration (the general encoder's
 * streams are checked against the spec model by test-fba-ref), and the FNV-1a hash of the link's
 * whole stream is the one pinned below (computed on the host, where tests/test_fba_link.c
 * compares the same bytes with the general encoder and decodes them). Frames: the paper's
 * expressions at rising intensity, then FAP frames at, inside and beyond their range limits
 * (clamped), all 40 FAPs or the symmetric 24; the q1 configuration and the demo's link.
 * Configurations 1 and 2 turn from 24 back to 40 FAPs after a table frame of 24: those frames
 * send the tables again (SPEC.md 4.7, "Tables for a new mask"; the hashes were re-pinned for it).
 */
#include <stdint.h>
#include <string.h>

#include "pepfap.h"
#include "pepfap_fba_link.h"
#include "vec.h"

#define FRAMES 160u

static uint32_t rng;
static uint32_t next_rand(void)
{
    rng = rng * 1664525u + 1013904223u;
    return rng >> 8;
}

static void make_frame(unsigned k, pepfap_fap_frame_t *f)
{
    pepfap_pep_frame_t pep;
    unsigned n;
    if (pepfap_expression_pep((pepfap_expression_id_t)(k % PEPFAP_NUM_EXPRESSIONS),
                              (pepfap_q14_t)((k * 409u) % 16385u), &pep) < 0 ||
        pep_to_fap(&pep, PEPFAP_DEFAULT_OPTIONS, f) < 0)
        memset(f, 0, sizeof *f);
    if (k >= FRAMES / 2u)
        for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
            int32_t lo, hi;
            uint32_t r = next_rand();
            if (!pepfap_fap_is_set(f, n) || pepfap_fap_limits(n, &lo, &hi) != PEPFAP_OK)
                continue;
            f->value[n - 1u] = (r & 3u) == 0u ? hi : (r & 3u) == 1u ? lo : (r & 3u) == 2u ? 2 * hi
                             : lo + (int32_t)((r >> 2) % (uint32_t)(hi - lo + 1));
        }
    if ((k / 20u) & 1u)
        (void)pepfap_fap_lr_drop_right(f);
}

static pepfap_fba_link_t link;
static pepfap_fba_enc_t enc;
static pepfap_fba_ranges_t ranges;
static pepfap_fap_frame_t frame;
static uint8_t a[PEPFAP_FBA_LINK_FRAME_BYTES_MAX], b[PEPFAP_FBA_FRAME_BYTES_MAX];

static uint32_t run(const pepfap_fba_link_config_t *lc, unsigned *unequal)
{
    pepfap_fba_config_t ec;
    uint32_t h = 2166136261u;
    size_t la, lb, i;
    unsigned k;
    *unequal = 0;
    rng = 7u;
    if (pepfap_fba_link_enc_config(lc, &ec, &ranges) < 0 || pepfap_fba_link_init(&link, lc) < 0 ||
        pepfap_fba_enc_init(&enc, &ec, NULL, 0) < 0)
        return 0;
    for (k = 0; k <= FRAMES; k++) {
        pepfap_err_t ra, rb;
        make_frame(k, &frame);
        if (k < FRAMES) {
            ra = pepfap_fba_link_frame(&link, &frame, a, sizeof a, &la);
            rb = pepfap_fba_enc_frame(&enc, &frame, b, sizeof b, &lb);
        } else {
            ra = pepfap_fba_link_end(&link, a, sizeof a, &la);
            rb = pepfap_fba_enc_end(&enc, b, sizeof b, &lb);
        }
        if (ra != rb || ra < 0 || la != lb || memcmp(a, b, la) != 0)
            (*unequal)++;
        for (i = 0; i < la && ra >= 0; i++)
            h = (h ^ a[i]) * 16777619u;
    }
    return h;
}

int main(void)
{
    static const pepfap_fba_link_config_t cfgs[3] = {
        {&pepfap_fba_link_q1, 25, PEPFAP_FBA_START_CODES, 0},
        {&pepfap_fba_link_q8_fitted, 25, PEPFAP_FBA_START_CODES | PEPFAP_FBA_INTEGRITY, 50},
        {&pepfap_fba_link_q2_fitted, 30, 0, 10}};
    static const uint32_t want[3] = {3776939641u, 2760229809u, 297309579u};
    unsigned c, unequal;
    for (c = 0; c < 3u; c++) {
        uint32_t h = run(&cfgs[c], &unequal);
        VEC_EQ(unequal, 0, "configuration %u: frames unlike the general encoder's", c);
        VEC_EQ(h, want[c], "configuration %u: stream hash", c);
    }
    return vec_report();
}
