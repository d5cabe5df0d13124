/* SPDX-License-Identifier: Zlib */
/* The servo target's fast arithmetic (src/servo.c, issue 11: no 32-bit division, 16-bit
 * multiplies) against the formulas of pepfap_servo.h evaluated here independently in 64 bits:
 *   drive d = sum of round(sat(v) * w / 16384) over the masked terms (ties away from zero,
 *             |v| saturated at 2^20 first)
 *   offset o = round(d * gain / 65536), |o| saturated at PEPFAP_SERVO_SPAN_US
 *   target = neutral +- o, clamped into [min, max].
 * The channel is wide open (neutral 30000 in [0, 65535]) so that the offset shows unclamped.
 * Edge cases: gains 0, 1, 2^16 - 1, 2^16, 2^24 and far beyond (pepfap_servo_target() takes any
 * channel), products right at the saturation threshold, drives above 2^16 with gains above
 * 2^16, weights of -2^15. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "pepfap.h"

#define NEUTRAL 30000

static int64_t ref_term(int64_t v, int64_t w)
{
    int64_t mv = v < 0 ? -v : v, mw = w < 0 ? -w : w, r;
    if (mv > 1048576)
        mv = 1048576;
    r = (mv * mw + 8192) / 16384;
    return ((v < 0) != (w < 0)) ? -r : r;
}

static int64_t ref_offset(int64_t d, uint32_t gain)
{
    int64_t md = d < 0 ? -d : d, r;
    /* |d| <= 3 * 2^21 and gain < 2^32: the product fits in 63 bits */
    r = (md * (int64_t)gain + 32768) / 65536;
    if (r > PEPFAP_SERVO_SPAN_US)
        r = PEPFAP_SERVO_SPAN_US;
    return d < 0 ? -r : r;
}

static uint16_t ref_target(const pepfap_servo_channel_t *ch, const pepfap_fap_frame_t *f)
{
    int64_t d = 0, t;
    unsigned i;
    for (i = 0; i < PEPFAP_SERVO_MAX_TERMS && ch->term[i].fap; i++)
        if (pepfap_fap_is_set(f, ch->term[i].fap))
            d += ref_term(f->value[ch->term[i].fap - 1u], ch->term[i].weight);
    t = ref_offset(d, ch->gain_q16);
    t = ch->neutral_us + (ch->direction < 0 ? -t : t);
    if (t < ch->min_us)
        t = ch->min_us;
    if (t > ch->max_us)
        t = ch->max_us;
    return (uint16_t)t;
}

static uint32_t rng = 12345u;
static uint32_t next(void)
{
    rng = rng * 1103515245u + 12345u;
    return (rng >> 8) ^ (rng << 20);
}

static pepfap_servo_channel_t open_channel(uint32_t gain, int16_t w0, int16_t w1, int16_t w2, int8_t dir)
{
    pepfap_servo_channel_t ch = {"t", {{3, 0}, {4, 0}, {5, 0}}, NEUTRAL, 0, 65535, 1, 0, 0};
    ch.term[0].weight = w0;
    ch.term[1].weight = w1;
    ch.term[2].weight = w2;
    ch.gain_q16 = gain;
    ch.direction = dir;
    return ch;
}

static void check(const pepfap_servo_channel_t *ch, const pepfap_fap_frame_t *f)
{
    uint16_t want = ref_target(ch, f), got = pepfap_servo_target(ch, f, NULL);
    if (want != got)
        fail_msg("gain %lu w %d %d %d v %ld %ld %ld: %u, formula %u", (unsigned long)ch->gain_q16,
                 ch->term[0].weight, ch->term[1].weight, ch->term[2].weight, (long)f->value[2],
                 (long)f->value[3], (long)f->value[4], got, want);
}

/* One term at weight 1: the offset is round(v * gain / 65536) exactly, so drives at and around
 * the saturation threshold SPAN * 65536 / gain are hit on purpose. */
static void offset_saturates_exactly_at_the_threshold(void **state)
{
    static const uint32_t gains[] = {1u, 2u, 3u, 437u, 655u, 37449u, 65535u, 65536u, 65537u,
                                     74898u, 87381u, 131071u, 1u << 20, 1u << 24, (1u << 24) + 1u,
                                     0x7FFFFFFFu, 0xFFFFFFFFu};
    unsigned g, k;
    (void)state;
    for (g = 0; g < sizeof gains / sizeof gains[0]; g++) {
        pepfap_servo_channel_t ch = open_channel(gains[g], PEPFAP_Q14_ONE, 0, 0, 1);
        uint64_t x = ((uint64_t)PEPFAP_SERVO_SPAN_US << 16) / gains[g];
        pepfap_fap_frame_t f;
        pepfap_fap_clear(&f);
        for (k = 0; k < 9u; k++) {
            int64_t v = (int64_t)x - 4 + (int64_t)k;
            if (v > 1048576)
                v = 1048576 - (int64_t)k;
            pepfap_fap_set(&f, 3, (int32_t)v);
            check(&ch, &f);
            pepfap_fap_set(&f, 3, (int32_t)-v);
            check(&ch, &f);
        }
        /* and its rounding boundary: v * gain = 65536 * j + 32768 +- 1 */
        for (k = 0; k < 3u; k++) {
            int64_t v = (int64_t)((32768u + k) / gains[g]);
            pepfap_fap_set(&f, 3, (int32_t)v);
            check(&ch, &f);
        }
    }
    /* a few by hand: 1 us per unit, 1000 units -> +1000 us; 4000.5 -> saturated 4000 */
    {
        pepfap_servo_channel_t ch = open_channel(65536u, PEPFAP_Q14_ONE, 0, 0, 1);
        pepfap_fap_frame_t f;
        pepfap_fap_clear(&f);
        pepfap_fap_set(&f, 3, 1000);
        assert_int_equal(pepfap_servo_target(&ch, &f, NULL), NEUTRAL + 1000);
        pepfap_fap_set(&f, 3, 4001);
        assert_int_equal(pepfap_servo_target(&ch, &f, NULL), NEUTRAL + 4000);
        ch.gain_q16 = 32768u; /* 0.5 us per unit: 8001 -> 4000.5 -> 4001 -> 4000 */
        pepfap_fap_set(&f, 3, 7999);
        assert_int_equal(pepfap_servo_target(&ch, &f, NULL), NEUTRAL + 4000); /* 3999.5 -> 4000 */
        pepfap_fap_set(&f, 3, 7997);
        assert_int_equal(pepfap_servo_target(&ch, &f, NULL), NEUTRAL + 3999); /* 3998.5 -> 3999 */
        pepfap_fap_set(&f, 3, -7997);
        assert_int_equal(pepfap_servo_target(&ch, &f, NULL), NEUTRAL - 3999);
    }
}

/* Random channels and frames: values over the whole int32 range (saturation), weights of any
 * sign up to +-2^15, gains of any width, both directions, some terms unmasked. */
static void random_targets_match_the_formula(void **state)
{
    unsigned i, k;
    (void)state;
    for (i = 0; i < 200000u; i++) {
        static const uint32_t gain_bits[] = {8u, 16u, 17u, 20u, 24u, 32u};
        uint32_t gb = gain_bits[next() % 6u];
        uint32_t gain = gb == 32u ? next() ^ (next() << 16) : (next() ^ (next() << 12)) & ((1u << gb) - 1u);
        int16_t w[3];
        pepfap_servo_channel_t ch;
        pepfap_fap_frame_t f;
        for (k = 0; k < 3u; k++) {
            static const int16_t exact[] = {16384, -16384, 8192, -8192, 16383, 8193}; /* servo.c's product-free weights and neighbours */
            uint32_t m = next() % 5u;
            w[k] = (int16_t)(m == 0u ? (int32_t)(next() % 65536u) - 32768 : m == 1u ? exact[next() % 6u] : (int32_t)(next() % 32769u) - 16384);
        }
        ch = open_channel(gain, w[0], w[1], w[2], (next() & 1u) ? 1 : -1);
        pepfap_fap_clear(&f);
        for (k = 0; k < 3u; k++) {
            uint32_t m = next() % 5u, r = next() ^ (next() << 16);
            int32_t v = m == 0u ? (int32_t)r : m == 1u ? (int32_t)(r % 4194304u) - 2097152 : (int32_t)(r % 140001u) - 70000;
            if (m != 4u || (next() & 1u))
                pepfap_fap_set(&f, 3u + k, v);
            else
                f.value[2u + k] = v; /* unmasked: counts as 0 */
        }
        check(&ch, &f);
    }
}

/* The edges of servo.c's fast term paths (issue 11, round 2): weights 1 and 1/2 summed on the
 * signed value (ties of odd values at 1/2, the saturation at exactly +-2^20 and one beyond, the
 * int32 ends), and the one-product path for |v| < 2^16 with |w| < 2^14 (4 |w| up to 65532,
 * |v| = 65535 / 65536 on both sides of it). Gain 1 us per unit shows each drive below the span
 * as it is; the others show the drive's rounding and saturation. Every term alone and the
 * pairs, against the 64-bit formula. */
static void fast_term_edges_match_the_formula(void **state)
{
    static const int32_t values[] = {0, 1, -1, 2, -2, 3, -3, 1999, -1999, 7999, -7999, 32767, -32768,
                                     65535, -65535, 65536, -65536, 65537, -65537, 1048575, -1048575,
                                     1048576, -1048576, 1048577, -1048577, INT32_MAX, INT32_MIN};
    static const int16_t weights[] = {16384, -16384, 8192, -8192, 16383, -16383, 8191, 8193, 5461, -5461,
                                      1, -1, 0, 16385, -16385, 32767, -32768};
    static const uint32_t gains[] = {65536u, 1u << 12, 437u, 87381u};
    const unsigned nv = sizeof values / sizeof values[0], nw = sizeof weights / sizeof weights[0];
    unsigned g, a, b, x, y;
    (void)state;
    for (g = 0; g < sizeof gains / sizeof gains[0]; g++)
        for (a = 0; a < nw; a++)
            for (x = 0; x < nv; x++) {
                for (b = 0; b < nw; b += 3u)
                    for (y = 0; y < nv; y += 2u) {
                        pepfap_servo_channel_t ch = open_channel(gains[g], weights[a], weights[b], 0,
                                                                 (x & 1u) ? -1 : 1);
                        pepfap_fap_frame_t f;
                        pepfap_fap_clear(&f);
                        pepfap_fap_set(&f, 3, values[x]);
                        pepfap_fap_set(&f, 4, values[y]);
                        check(&ch, &f);
                    }
                {
                    pepfap_servo_channel_t ch = open_channel(gains[g], weights[a], 0, 0, 1);
                    pepfap_fap_frame_t f;
                    pepfap_fap_clear(&f);
                    pepfap_fap_set(&f, 3, values[x]);
                    check(&ch, &f);
                }
            }
    /* by hand: weight 1/2 rounds ties away from zero; weight 1 saturates at 2^20 (then the span) */
    {
        pepfap_servo_channel_t ch = open_channel(65536u, 8192, 0, 0, 1);
        pepfap_fap_frame_t f;
        pepfap_fap_clear(&f);
        pepfap_fap_set(&f, 3, 3);
        assert_int_equal(pepfap_servo_target(&ch, &f, NULL), NEUTRAL + 2);
        pepfap_fap_set(&f, 3, -3);
        assert_int_equal(pepfap_servo_target(&ch, &f, NULL), NEUTRAL - 2);
        pepfap_fap_set(&f, 3, -1);
        assert_int_equal(pepfap_servo_target(&ch, &f, NULL), NEUTRAL - 1);
        ch.term[0].weight = -8192;
        pepfap_fap_set(&f, 3, 5);
        assert_int_equal(pepfap_servo_target(&ch, &f, NULL), NEUTRAL - 3);
        ch.term[0].weight = PEPFAP_Q14_ONE;
        ch.gain_q16 = 256u; /* 1/256 us per unit: 2^20 -> 4096 -> span 4000; 2^20 - 256 * 100 -> 3996 */
        pepfap_fap_set(&f, 3, INT32_MIN);
        assert_int_equal(pepfap_servo_target(&ch, &f, NULL), NEUTRAL - 4000);
        pepfap_fap_set(&f, 3, 1048576 - 25600);
        assert_int_equal(pepfap_servo_target(&ch, &f, NULL), NEUTRAL + 3996);
        ch.term[0].weight = 5461; /* one product: round(65535 * 5461 / 16384) = 21844 */
        ch.gain_q16 = 65536u / 8u; /* 21844 / 8 = 2730.5 -> 2731 */
        pepfap_fap_set(&f, 3, 65535);
        assert_int_equal(pepfap_servo_target(&ch, &f, NULL), NEUTRAL + 2731);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(offset_saturates_exactly_at_the_threshold),
        cmocka_unit_test(random_targets_match_the_formula),
        cmocka_unit_test(fast_term_edges_match_the_formula),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
