/* SPDX-License-Identifier: Zlib */
/* pepfap_anim (issue 15): easing curves, per-region transitions, blink and saccade statistics over
 * 10 simulated minutes against the figures pepfap_anim.h cites, the lids given back after each
 * blink, speech ("papa mama": lips closed on p and m, jaw open on the vowels, the mouth back at
 * the end), replay by seed. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "pepfap.h"
#include "pepfap_anim.h"

#define ONE 16384

static void easing_curves(void **state)
{
    int e, t;
    (void)state;
    for (e = 0; e <= 2; e++) {
        int prev = -1;
        assert_int_equal(pepfap_ease((pepfap_ease_t)e, 0), 0);
        assert_int_equal(pepfap_ease((pepfap_ease_t)e, ONE), ONE);
        assert_int_equal(pepfap_ease((pepfap_ease_t)e, -5), 0);
        assert_int_equal(pepfap_ease((pepfap_ease_t)e, ONE + 5), ONE);
        for (t = 0; t <= ONE; t++) {
            int v = pepfap_ease((pepfap_ease_t)e, (pepfap_q14_t)t);
            double x = t / 16384.0, want;
            assert_true(v >= prev); /* monotone */
            prev = v;
            want = e == 0 ? x : e == 1 ? x * x * (3 - 2 * x) : (1 - (1 + 6 * x) * exp(-6 * x)) / (1 - 7 * exp(-6.0));
            /* smoothstep: exact rounding; the damped table: 33 points, linear between */
            if (fabs(v - want * 16384.0) > (e == 2 ? 20.0 : 1.0))
                fail_msg("ease %d at %d: %d, formula %.1f", e, t, v, want * 16384.0);
        }
    }
}

/* The tick's integer shortcuts (src/anim.c, issue 15) against the plain forms they replaced, over
 * their whole input ranges: smoothstep in one rounding against the earlier x^2 split in 14-bit
 * halves, rounded twice (through the public pepfap_ease, every t); the exact divisions by
 * constants (m * 52429 >> 19 == m / 10, >> 18 == m / 5 for every 16-bit m; the coarticulation
 * weight in C's truncating division, every input); the blink wait scaled by 1 / rate in 16-bit
 * halves against the 32-bit product it replaced (every wait, rates 0.1 to 2). */
static void integer_shortcuts(void **state)
{
    uint32_t x, m, rate;
    (void)state;
    for (x = 0; x <= ONE; x++) {
        uint32_t sq = x * x, b = 3u * ONE - 2u * x, hi = sq >> 14, lo = sq & 0x3FFFu;
        uint32_t plain = (hi * b + 8192u + ((lo * b) >> 14)) >> 14;
        assert_int_equal(pepfap_ease(PEPFAP_EASE_INOUT, (pepfap_q14_t)x), (int)plain);
    }
    for (m = 0; m < 65536u; m++) {
        assert_int_equal((m * 52429u) >> 19, m / 10u);
        assert_int_equal((m * 52429u) >> 18, m / 5u);
    }
    for (m = 0; m <= 80u; m++) /* speech: (80 - left) * 8192 / 80 */
        assert_int_equal(((m * 512u) * 52429u) >> 18, m * 8192u / 80u);
    for (rate = 1638; rate <= 32767; rate += 97) { /* blink: (ms * (2^30 / rate) mod 2^32) >> 16 */
        uint32_t per = (1ul << 30) / rate, ph = per >> 16, pl = per & 0xFFFFu;
        for (m = 1000; m <= 7000u; m++)
            assert_int_equal((uint16_t)(m * ph + ((m * pl) >> 16)), (uint32_t)(m * per) >> 16);
    }
}

static pepfap_anim_t anim;

static void quiet_config(pepfap_anim_config_t *cfg, unsigned idle)
{
    pepfap_anim_config_default(cfg);
    cfg->idle = (uint8_t)idle;
    cfg->seed = 2026;
}

static void transitions_per_region(void **state)
{
    pepfap_anim_config_t cfg;
    pepfap_pep_frame_t joy, out, mid = {{0}, {0}};
    int k, prev = -1;
    (void)state;
    quiet_config(&cfg, 0);
    assert_int_equal(pepfap_anim_init(&anim, &cfg), PEPFAP_OK);
    assert_int_equal(pepfap_expression_pep(PEPFAP_EXPR_JOY, ONE, &joy), PEPFAP_OK);
    memcpy(joy.right, joy.value, sizeof joy.right);
    /* 600 ms at 25 fps: 15 frames, the 15th exactly joy, monotone on the way */
    assert_int_equal(pepfap_anim_target(&anim, &joy, PEPFAP_REGION_ALL, 600, PEPFAP_EASE_INOUT), PEPFAP_OK);
    for (k = 1; k <= 15; k++) {
        assert_int_equal(pepfap_anim_tick(&anim, &out), PEPFAP_OK);
        assert_true(out.value[PEPFAP_PEP_3_2] >= prev);
        prev = out.value[PEPFAP_PEP_3_2];
        if (k == 7)
            mid = out;
    }
    assert_memory_equal(&out, &joy, sizeof joy);
    assert_true(mid.value[PEPFAP_PEP_3_2] > 0 && mid.value[PEPFAP_PEP_3_2] < joy.value[PEPFAP_PEP_3_2]);
    /* the eyes move while the mouth eases: a gaze over 200 ms, then sadness on the lips over 1 s */
    {
        pepfap_pep_frame_t look, sad;
        memset(&look, 0, sizeof look);
        look.value[PEPFAP_PEP_2_2] = look.right[PEPFAP_PEP_2_2] = ONE / 2;
        assert_int_equal(pepfap_expression_pep(PEPFAP_EXPR_SADNESS, ONE, &sad), PEPFAP_OK);
        assert_int_equal(pepfap_anim_target(&anim, &sad, PEPFAP_REGION_LIPS | PEPFAP_REGION_JAW, 1000, PEPFAP_EASE_DAMPED),
                         PEPFAP_OK);
        assert_int_equal(pepfap_anim_target(&anim, &look, PEPFAP_REGION_EYES, 200, PEPFAP_EASE_LINEAR), PEPFAP_OK);
        for (k = 1; k <= 5; k++)
            assert_int_equal(pepfap_anim_tick(&anim, &out), PEPFAP_OK);
        assert_int_equal(out.value[PEPFAP_PEP_2_2], ONE / 2);              /* the eyes are there */
        assert_int_equal(out.value[PEPFAP_PEP_1_1], joy.value[PEPFAP_PEP_1_1]); /* brows untouched */
        assert_true(out.value[PEPFAP_PEP_3_2] < joy.value[PEPFAP_PEP_3_2] &&
                    out.value[PEPFAP_PEP_3_2] > sad.value[PEPFAP_PEP_3_2]); /* the mouth on its way */
        for (k = 6; k <= 25; k++) {
            assert_int_equal(pepfap_anim_tick(&anim, &out), PEPFAP_OK);
        }
        assert_int_equal(out.value[PEPFAP_PEP_3_2], sad.value[PEPFAP_PEP_3_2]);
    }
    /* errors */
    assert_int_equal(pepfap_anim_target(&anim, &joy, 0, 100, PEPFAP_EASE_LINEAR), PEPFAP_ERR_ARG);
    assert_int_equal(pepfap_anim_target(&anim, &joy, 1, 100, (pepfap_ease_t)7), PEPFAP_ERR_ARG);
    assert_int_equal(pepfap_anim_target(&anim, &joy, 1, 60001, PEPFAP_EASE_LINEAR), PEPFAP_ERR_ARG);
    assert_int_equal(pepfap_anim_target(NULL, &joy, 1, 100, PEPFAP_EASE_LINEAR), PEPFAP_ERR_NULL);
    cfg.fps = 0;
    assert_int_equal(pepfap_anim_init(&anim, &cfg), PEPFAP_ERR_ARG);
}

/* Ten simulated minutes at 25 fps with the blinks alone, on a face whose lids are half open. */
static void blink_statistics(void **state)
{
    pepfap_anim_config_t cfg;
    pepfap_pep_frame_t face, out;
    unsigned k, blinks = 0, doubles = 0, in_blink = 0, len = 0, close_len = 0, min_len = 999, max_len = 0;
    unsigned last_end = 0, short_gaps = 0;
    int prev = 0, peak = 0;
    (void)state;
    quiet_config(&cfg, PEPFAP_IDLE_BLINK);
    assert_int_equal(pepfap_anim_init(&anim, &cfg), PEPFAP_OK);
    memset(&face, 0, sizeof face);
    face.value[PEPFAP_PEP_2_1] = face.right[PEPFAP_PEP_2_1] = 3000; /* lids a little wide */
    assert_int_equal(pepfap_anim_target(&anim, &face, PEPFAP_REGION_ALL, 0, PEPFAP_EASE_LINEAR), PEPFAP_OK);
    for (k = 0; k < 25u * 600u; k++) {
        int lid;
        assert_int_equal(pepfap_anim_tick(&anim, &out), PEPFAP_OK);
        lid = out.value[PEPFAP_PEP_2_1];
        assert_int_equal(out.right[PEPFAP_PEP_2_1], lid); /* both eyes */
        assert_true(lid >= -ONE && lid <= 3000);           /* never past closed, never wider */
        if (lid != 3000) {
            if (!in_blink) {
                in_blink = 1;
                len = 0;
                close_len = 0;
                peak = 0;
                if (blinks && k - last_end <= 4u)
                    short_gaps++;
            }
            len++;
            if (lid < prev || lid == -ONE)
                close_len = len; /* still closing */
            if (lid < peak)
                peak = lid;
        } else if (in_blink) {
            in_blink = 0;
            blinks++;
            last_end = k;
            assert_true(peak <= -ONE + 200); /* it closed */
            assert_true(close_len < len - close_len); /* closing faster than opening */
            if (len < min_len)
                min_len = len;
            if (len > max_len)
                max_len = len;
            /* the expression's own lid value is back in the frame after the blink */
            assert_int_equal(lid, 3000);
        }
        prev = lid;
    }
    doubles = short_gaps;
    print_message("blinks: %u in 10 min (%.1f per min), %u double, length %u..%u frames\n", blinks, blinks / 10.0, doubles,
                  min_len, max_len);
    assert_true(blinks >= 10u * 12u && blinks <= 10u * 30u); /* 12 to 30 per minute */
    assert_true(min_len * 40u >= 200u && max_len * 40u <= 400u); /* 200 to 400 ms at 40 ms a frame */
    assert_true(doubles * 100u >= blinks * 3u && doubles * 100u <= blinks * 16u); /* about 1 in 12 */
}

static void saccade_statistics(void **state)
{
    pepfap_anim_config_t cfg;
    pepfap_pep_frame_t out;
    unsigned k, moves = 0, still = 0, min_still = 99999, max_still = 0;
    int prev = 0;
    (void)state;
    quiet_config(&cfg, PEPFAP_IDLE_SACCADE);
    assert_int_equal(pepfap_anim_init(&anim, &cfg), PEPFAP_OK);
    for (k = 0; k < 25u * 600u; k++) {
        int yaw;
        assert_int_equal(pepfap_anim_tick(&anim, &out), PEPFAP_OK);
        yaw = out.value[PEPFAP_PEP_2_2];
        assert_int_equal(out.right[PEPFAP_PEP_2_2], yaw);
        assert_true(yaw >= -ONE * 35 / 100 - 2 && yaw <= ONE * 35 / 100 + 2);
        assert_true(out.value[PEPFAP_PEP_2_3] >= -ONE / 5 - 2 && out.value[PEPFAP_PEP_2_3] <= ONE / 5 + 2);
        if (yaw != prev) {
            if (still) {
                moves++;
                if (still < min_still)
                    min_still = still;
                if (still > max_still)
                    max_still = still;
            }
            still = 0;
        } else {
            still++;
        }
        prev = yaw;
    }
    print_message("saccades: %u in 10 min, fixations %u..%u frames\n", moves, min_still, max_still);
    /* every 0.8 to 3 s: 200 to 750 in ten minutes; fixations within 0.7..3 s (less the move) */
    assert_true(moves >= 200u && moves <= 750u);
    assert_true(min_still >= 17u && max_still <= 75u);
    /* off: no gaze at all */
    quiet_config(&cfg, 0);
    assert_int_equal(pepfap_anim_init(&anim, &cfg), PEPFAP_OK);
    for (k = 0; k < 500u; k++) {
        assert_int_equal(pepfap_anim_tick(&anim, &out), PEPFAP_OK);
        assert_int_equal(out.value[PEPFAP_PEP_2_2], 0);
        assert_int_equal(out.value[PEPFAP_PEP_4_1], 0);
    }
}

/* The saccades' directions come from bit fields of one random number: over ten minutes they span
 * the cited ranges (yaw +-0.35, pitch +-0.2) on both sides and centre on the expression's gaze. */
static void saccade_range(void **state)
{
    pepfap_anim_config_t cfg;
    pepfap_pep_frame_t out;
    unsigned k, n = 0;
    int yaw_min = 0, yaw_max = 0, pitch_min = 0, pitch_max = 0, prev = 0;
    long sum = 0;
    (void)state;
    pepfap_anim_config_default(&cfg);
    cfg.idle = PEPFAP_IDLE_SACCADE;
    cfg.seed = 31337;
    assert_int_equal(pepfap_anim_init(&anim, &cfg), PEPFAP_OK);
    for (k = 0; k < 25u * 600u; k++) {
        int yaw, pitch;
        assert_int_equal(pepfap_anim_tick(&anim, &out), PEPFAP_OK);
        yaw = out.value[PEPFAP_PEP_2_2];
        pitch = out.value[PEPFAP_PEP_2_3];
        yaw_min = yaw < yaw_min ? yaw : yaw_min;
        yaw_max = yaw > yaw_max ? yaw : yaw_max;
        pitch_min = pitch < pitch_min ? pitch : pitch_min;
        pitch_max = pitch > pitch_max ? pitch : pitch_max;
        if (yaw != prev) {
            sum += yaw;
            n++;
        }
        prev = yaw;
    }
    print_message("saccades: yaw %d..%d, pitch %d..%d, mean yaw %ld over %u\n", yaw_min, yaw_max, pitch_min, pitch_max,
                  sum / (long)n, n);
    assert_true(yaw_min >= -ONE * 35 / 100 - 2 && yaw_min < -ONE * 3 / 10);
    assert_true(yaw_max <= ONE * 35 / 100 + 2 && yaw_max > ONE * 3 / 10);
    assert_true(pitch_min >= -ONE / 5 - 2 && pitch_min < -ONE * 15 / 100);
    assert_true(pitch_max <= ONE / 5 + 2 && pitch_max > ONE * 15 / 100);
    assert_true(n > 200u && sum / (long)n > -ONE / 20 && sum / (long)n < ONE / 20);
}

/* One side on its own (right[] apart from value[]), then both sides alike again: each side moves
 * between its own from and to and lands on its target exactly; once alike, the right values are
 * the left ones in every frame (src/anim.c keeps them implied then, right_lazy). */
static void sides_apart_and_together(void **state)
{
    pepfap_anim_config_t cfg;
    pepfap_pep_frame_t wink, joy, out;
    unsigned k, j;
    (void)state;
    quiet_config(&cfg, 0);
    assert_int_equal(pepfap_anim_init(&anim, &cfg), PEPFAP_OK);
    assert_int_equal(pepfap_expression_pep(PEPFAP_EXPR_JOY, ONE, &joy), PEPFAP_OK);
    memcpy(joy.right, joy.value, sizeof joy.right);
    assert_int_equal(pepfap_anim_expression(&anim, PEPFAP_EXPR_SURPRISE, ONE, PEPFAP_REGION_ALL, 400, PEPFAP_EASE_INOUT),
                     PEPFAP_OK);
    for (k = 0; k < 5u; k++) /* half way to surprise, both sides alike */
        assert_int_equal(pepfap_anim_tick(&anim, &out), PEPFAP_OK);
    for (j = 0; j < PEPFAP_NUM_SIDED_PEPS; j++)
        assert_int_equal(out.right[j], out.value[j]);
    assert_true(out.value[PEPFAP_PEP_1_1] > ONE / 8); /* inner brows up */
    wink = joy;
    wink.value[PEPFAP_PEP_2_1] = -ONE; /* the left lid closed, the right one wide */
    wink.right[PEPFAP_PEP_2_1] = ONE / 2;
    wink.right[PEPFAP_PEP_1_1] = -ONE / 4; /* and the right inner brow down */
    {
        pepfap_pep_frame_t start = out;
        assert_int_equal(pepfap_anim_target(&anim, &wink, PEPFAP_REGION_ALL, 400, PEPFAP_EASE_LINEAR), PEPFAP_OK);
        for (k = 1; k <= 10u; k++) {
            assert_int_equal(pepfap_anim_tick(&anim, &out), PEPFAP_OK);
            for (j = 0; j < PEPFAP_NUM_SIDED_PEPS; j++) { /* each side k / 10 of its own way (linear) */
                int want = start.right[j] + (int)((wink.right[j] - start.right[j]) * (long)k / 10);
                assert_true(abs(out.right[j] - want) <= 1);
                want = start.value[j] + (int)((wink.value[j] - start.value[j]) * (long)k / 10);
                assert_true(abs(out.value[j] - want) <= 1);
            }
        }
        assert_memory_equal(&out, &wink, sizeof wink); /* both sides exactly there */
    }
    assert_int_equal(pepfap_anim_target(&anim, &joy, PEPFAP_REGION_EYES, 200, PEPFAP_EASE_DAMPED), PEPFAP_OK);
    for (k = 1; k <= 5u; k++)
        assert_int_equal(pepfap_anim_tick(&anim, &out), PEPFAP_OK);
    assert_int_equal(out.right[PEPFAP_PEP_2_1], joy.value[PEPFAP_PEP_2_1]); /* the eyes alike again */
    assert_int_equal(out.value[PEPFAP_PEP_2_1], joy.value[PEPFAP_PEP_2_1]);
    assert_int_equal(out.right[PEPFAP_PEP_1_1], -ONE / 4); /* the brow kept its own side */
    assert_int_equal(pepfap_anim_target(&anim, &joy, PEPFAP_REGION_ALL, 400, PEPFAP_EASE_INOUT), PEPFAP_OK);
    for (k = 1; k <= 10u; k++) {
        assert_int_equal(pepfap_anim_tick(&anim, &out), PEPFAP_OK);
        if (k >= 2u) /* from the second frame on the brow's sides move toward one value */
            assert_true(out.right[PEPFAP_PEP_1_1] >= -ONE / 4 && out.right[PEPFAP_PEP_1_1] <= joy.value[PEPFAP_PEP_1_1]);
    }
    assert_memory_equal(&out, &joy, sizeof joy);
    /* and alike again: from joy to surprise, both sides equal in every frame, then exactly it */
    assert_int_equal(pepfap_anim_expression(&anim, PEPFAP_EXPR_SURPRISE, ONE, PEPFAP_REGION_ALL, 400, PEPFAP_EASE_DAMPED),
                     PEPFAP_OK);
    for (k = 1; k <= 10u; k++) {
        assert_int_equal(pepfap_anim_tick(&anim, &out), PEPFAP_OK);
        for (j = 0; j < PEPFAP_NUM_SIDED_PEPS; j++)
            assert_int_equal(out.right[j], out.value[j]);
    }
    assert_int_equal(pepfap_expression_pep(PEPFAP_EXPR_SURPRISE, ONE, &wink), PEPFAP_OK);
    assert_memory_equal(out.value, wink.value, sizeof wink.value);
}

/* "papa mama": p a p a m a m a, then rest. */
static const pepfap_viseme_key_t papa_mama[] = {
    {1, 0}, {10, 120}, {1, 280}, {10, 400}, {1, 600}, {10, 720}, {1, 880}, {10, 1000}, {0, 1200},
};

static void speech_papa_mama(void **state)
{
    pepfap_anim_config_t cfg;
    pepfap_pep_frame_t out[60];
    unsigned k, i;
    (void)state;
    quiet_config(&cfg, 0);
    assert_int_equal(pepfap_anim_init(&anim, &cfg), PEPFAP_OK);
    assert_int_equal(pepfap_anim_expression(&anim, PEPFAP_EXPR_SADNESS, ONE, PEPFAP_REGION_BROWS | PEPFAP_REGION_EYES, 0,
                                            PEPFAP_EASE_LINEAR),
                     PEPFAP_OK);
    assert_int_equal(pepfap_anim_say(&anim, papa_mama, 9), PEPFAP_OK);
    assert_true(pepfap_anim_speaking(&anim));
    for (k = 0; k < 60u; k++)
        assert_int_equal(pepfap_anim_tick(&anim, &out[k]), PEPFAP_OK);
    for (i = 0; i < 9u; i++) {
        unsigned f = (papa_mama[i].start_ms * 25u + 500u) / 1000u; /* the frame of the phoneme */
        if (papa_mama[i].viseme == 1) /* lips closed (3.1 <= -0.5) in that frame */
            assert_true(out[f].value[PEPFAP_PEP_3_1] <= -ONE / 2);
        if (papa_mama[i].viseme == 10) /* jaw open within one frame */
            assert_true(out[f + 1u].value[PEPFAP_PEP_4_1] >= ONE * 4 / 10 && out[f + 1u].value[PEPFAP_PEP_3_1] > ONE / 3);
    }
    /* the upper face kept sadness all along; the mouth is back at rest after the track */
    for (k = 0; k < 60u; k++)
        assert_int_equal(out[k].value[PEPFAP_PEP_1_3], 14418); /* 0.88 */
    assert_false(pepfap_anim_speaking(&anim));
    assert_true(out[59].value[PEPFAP_PEP_3_1] == 0 && out[59].value[PEPFAP_PEP_4_1] == 0);
    assert_true(out[59].value[PEPFAP_PEP_3_3] == 0 && out[59].value[PEPFAP_PEP_3_4] == 0);
    /* bad tracks */
    {
        static const pepfap_viseme_key_t bad1[] = {{15, 0}}, bad2[] = {{1, 100}, {2, 50}};
        assert_int_equal(pepfap_anim_say(&anim, bad1, 1), PEPFAP_ERR_ARG);
        assert_int_equal(pepfap_anim_say(&anim, bad2, 2), PEPFAP_ERR_ARG);
    }
}

static void replay_by_seed(void **state)
{
    pepfap_anim_config_t cfg;
    pepfap_pep_frame_t a, b;
    unsigned k, differ = 0;
    static pepfap_anim_t second;
    (void)state;
    pepfap_anim_config_default(&cfg);
    cfg.seed = 99;
    assert_int_equal(pepfap_anim_init(&anim, &cfg), PEPFAP_OK);
    assert_int_equal(pepfap_anim_init(&second, &cfg), PEPFAP_OK);
    for (k = 0; k < 3000u; k++) {
        assert_int_equal(pepfap_anim_tick(&anim, &a), PEPFAP_OK);
        assert_int_equal(pepfap_anim_tick(&second, &b), PEPFAP_OK);
        assert_memory_equal(&a, &b, sizeof a);
    }
    cfg.seed = 100;
    assert_int_equal(pepfap_anim_init(&second, &cfg), PEPFAP_OK);
    cfg.seed = 99;
    assert_int_equal(pepfap_anim_init(&anim, &cfg), PEPFAP_OK);
    for (k = 0; k < 3000u; k++) {
        assert_int_equal(pepfap_anim_tick(&anim, &a), PEPFAP_OK);
        assert_int_equal(pepfap_anim_tick(&second, &b), PEPFAP_OK);
        differ += memcmp(&a, &b, sizeof a) != 0;
    }
    assert_true(differ > 1000u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(easing_curves),      cmocka_unit_test(transitions_per_region),
        cmocka_unit_test(blink_statistics),   cmocka_unit_test(saccade_statistics),
        cmocka_unit_test(speech_papa_mama),   cmocka_unit_test(replay_by_seed),
        cmocka_unit_test(integer_shortcuts),  cmocka_unit_test(saccade_range),
        cmocka_unit_test(sides_apart_and_together),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
