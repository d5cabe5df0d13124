/* SPDX-License-Identifier: Zlib */
/* Slow FAP frames for the encoder (bench/slow.h): the 40 FAPs pep_to_fap() sets, at and around
 * the limits of their range. In blocks of 25 frames (the INTER profile's intra period, so each
 * block starts with an intra frame), block b % 4 chooses:
 *   0  every FAP at its upper or lower limit (by a pseudo-random bit per FAP and frame): the
 *      largest magnitudes; in the INTER profile every difference escapes to intra
 *   1  a ramp from the lower limit up by 60 quantised levels a frame (the largest difference the
 *      default inter range codes): the INTER profile's slowest inter frames (the adaptive model
 *      update walks the cumulative table up to the top symbol), until the upper limit is reached
 *   2  pseudo-random values in the range
 *   3  pseudo-random values up to twice the range (clamped by the encoder)
 * 40 blocks, 1000 frames. */
#include "slow.h"

#define BLOCK 25u
#define BLOCKS 40u

static void slow_fap(unsigned i, pepfap_fap_frame_t *out)
{
    pepfap_pep_frame_t zero;
    unsigned b = i / BLOCK, j = i % BLOCK, n;
    uint32_t x = 0x2545F491u ^ (uint32_t)i;
    unsigned k;
    for (k = 0; k < PEPFAP_NUM_PEPS; k++)
        zero.value[k] = 0;
    for (k = 0; k < PEPFAP_NUM_SIDED_PEPS; k++)
        zero.right[k] = 0;
    /* the mask of the FAPs pep_to_fap() sets, values 0 */
    if (pep_to_fap(&zero, PEPFAP_DEFAULT_OPTIONS, out) < 0)
        return;
    (void)bench_slow_next(&x);
    for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
        int32_t lo, hi, v;
        pepfap_fap_info_t info;
        if (!pepfap_fap_is_set(out, n) || pepfap_fap_limits(n, &lo, &hi) != PEPFAP_OK ||
            pepfap_fap_info(n, &info) != PEPFAP_OK)
            continue;
        switch (b % 4u) {
        case 0: v = (bench_slow_next(&x) & 1u) ? hi : lo; break;
        case 1: v = lo + (int32_t)j * 60 * (int32_t)info.qp; if (v > hi) v = hi; break;
        case 2: v = bench_slow_range(&x, lo, hi); break;
        default: v = bench_slow_range(&x, 2 * lo, 2 * hi); break;
        }
        out->value[n - 1u] = v;
    }
}

const bench_seq_t bench_seq_slowfap = {"slowfap", BLOCK * BLOCKS, NULL, NULL, NULL, NULL, slow_fap};
