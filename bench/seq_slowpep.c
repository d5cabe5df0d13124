/* SPDX-License-Identifier: Zlib */
/* Slow PEP frames (bench/slow.h): pep_to_fap() and the encoder on its output.
 *   frames 0 .. 4095     every PEP at +1 or -1, bit k of the frame number the sign of PEP k: every
 *                        combination of key extremes, alpha signs (chosen by the key's sign) and
 *                        coupling sums (the secondaries 2.1, 3.4, 4.1 saturate or not); no PEP
 *                        is 0, so no instance is skipped, and every product is at its largest.
 *   frames 4096 .. 5119  pseudo-random PEPs in [-1.25, +1.25] (a fifth of them clamped).
 * The frames are symmetric (right = left), as the bench's PEPFAP_DEFAULT_OPTIONS make them. */
#include "slow.h"

#define SIGN_FRAMES 4096u
#define RANDOM_FRAMES 1024u

static void slow_pep(unsigned i, pepfap_q14_t out[PEPFAP_NUM_PEPS])
{
    unsigned k;
    if (i < SIGN_FRAMES) {
        for (k = 0; k < PEPFAP_NUM_PEPS; k++)
            out[k] = (pepfap_q14_t)(((i >> k) & 1u) ? -PEPFAP_Q14_ONE : PEPFAP_Q14_ONE);
    } else {
        uint32_t x = 0x9E3779B9u ^ (uint32_t)i;
        (void)bench_slow_next(&x);
        for (k = 0; k < PEPFAP_NUM_PEPS; k++)
            out[k] = (pepfap_q14_t)bench_slow_range(&x, -20480, 20480);
    }
}

const bench_seq_t bench_seq_slowpep = {"slowpep", SIGN_FRAMES + RANDOM_FRAMES, NULL, NULL, NULL, slow_pep, NULL};
