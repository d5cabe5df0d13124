/* SPDX-License-Identifier: Zlib */
/* Servo mapping: targets, weighted sums, clamping, slew, invalid frames, relax, PCA9685 bytes.
 * Expected values are worked out by hand from the formulas in pepfap_servo.h (shown next to each). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "pepfap.h"

#define ONE_US_PER_UNIT 65536u /* gain_q16 of 1 us per FAP unit */

/* One channel on F3, 1 us per unit, neutral 1500 in [1000, 2000]. */
static pepfap_servo_channel_t simple_channel(int8_t direction, uint16_t slew)
{
    pepfap_servo_channel_t ch = {"test", {{3, PEPFAP_Q14_ONE}, {0, 0}, {0, 0}}, 1500, 1000, 2000,
                                 0, ONE_US_PER_UNIT, 0};
    ch.direction = direction;
    ch.slew_us = slew;
    return ch;
}

static pepfap_fap_frame_t frame_with(unsigned n, int32_t v)
{
    pepfap_fap_frame_t f;
    pepfap_fap_clear(&f);
    pepfap_fap_set(&f, n, v);
    return f;
}

static void init_rejects_bad_maps(void **state)
{
    pepfap_servo_t s;
    pepfap_servo_channel_t ch = simple_channel(1, 0);
    pepfap_servo_map_t map = {&ch, 1, 3, 50};
    (void)state;
    assert_int_equal(pepfap_servo_init(&s, &map), PEPFAP_OK);
    assert_int_equal(pepfap_servo_init(NULL, &map), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_servo_init(&s, NULL), PEPFAP_ERR_NULL);
    ch.neutral_us = 999; /* below min */
    assert_int_equal(pepfap_servo_init(&s, &map), PEPFAP_ERR_ARG);
    ch = simple_channel(0, 0); /* no direction */
    assert_int_equal(pepfap_servo_init(&s, &map), PEPFAP_ERR_ARG);
    ch = simple_channel(1, 0);
    ch.term[0].fap = 2; /* expression is not a low-level FAP */
    assert_int_equal(pepfap_servo_init(&s, &map), PEPFAP_ERR_ARG);
    ch = simple_channel(1, 0);
    ch.max_us = 3001;
    assert_int_equal(pepfap_servo_init(&s, &map), PEPFAP_ERR_ARG);
    ch = simple_channel(1, 0);
    map.count = 0;
    assert_int_equal(pepfap_servo_init(&s, &map), PEPFAP_ERR_ARG);
    map.count = PEPFAP_SERVO_MAX_CHANNELS + 1;
    assert_int_equal(pepfap_servo_init(&s, &map), PEPFAP_ERR_ARG);
    map.count = 1;
    map.relax_after = 0;
    assert_int_equal(pepfap_servo_init(&s, &map), PEPFAP_ERR_ARG);
    map.relax_after = 3;
    map.relax_slew_us = 0; /* a relax that never moves */
    assert_int_equal(pepfap_servo_init(&s, &map), PEPFAP_ERR_ARG);
    map.relax_slew_us = 50;
    ch.term[0].weight = PEPFAP_Q14_ONE + 1; /* weights lie in [-1, +1] */
    assert_int_equal(pepfap_servo_init(&s, &map), PEPFAP_ERR_ARG);
    ch.term[0].weight = -PEPFAP_Q14_ONE - 1;
    assert_int_equal(pepfap_servo_init(&s, &map), PEPFAP_ERR_ARG);
    ch.term[0].weight = -PEPFAP_Q14_ONE;
    ch.gain_q16 = (1uL << 24) + 1u; /* above 256 us per unit */
    assert_int_equal(pepfap_servo_init(&s, &map), PEPFAP_ERR_ARG);
    ch.gain_q16 = 1uL << 24;
    ch.term[1].fap = PEPFAP_NUM_FAPS + 1; /* no FAP 69 */
    ch.term[1].weight = PEPFAP_Q14_ONE;
    assert_int_equal(pepfap_servo_init(&s, &map), PEPFAP_ERR_ARG);
    ch.term[1].fap = 0; /* ends the list: the bad third term is never looked at */
    ch.term[2].fap = 99;
    assert_int_equal(pepfap_servo_init(&s, &map), PEPFAP_OK);
}

/* Clamp first, then slew: a target beyond max_us is walked toward max_us at the slew limit and
 * never beyond it; a valid frame in the middle of a relax moves on from where the relax got. */
static void clamp_then_slew_and_relax_interrupted(void **state)
{
    pepfap_servo_t s;
    pepfap_servo_channel_t ch = simple_channel(1, 100);
    pepfap_servo_map_t map = {&ch, 1, 2, 50};
    pepfap_fap_frame_t far = frame_with(3, 1000); /* 1500 + 1000 = 2500 -> clamped to 2000 */
    pepfap_fap_frame_t zero = frame_with(3, 0);
    unsigned k;
    (void)state;
    assert_int_equal(pepfap_servo_init(&s, &map), PEPFAP_OK);
    for (k = 1; k <= 5; k++) {
        assert_int_equal(pepfap_servo_update(&s, &far), PEPFAP_CLAMPED);
        assert_int_equal(pepfap_servo_pulse(&s, 0), 1500 + 100 * k); /* 1600 .. 2000 */
    }
    assert_int_equal(pepfap_servo_update(&s, &far), PEPFAP_CLAMPED);
    assert_int_equal(pepfap_servo_pulse(&s, 0), 2000);
    /* relax_after 2: one missing period holds, the second eases by min(50, 100) = 50. */
    assert_int_equal(pepfap_servo_update(&s, NULL), PEPFAP_OK);
    assert_int_equal(pepfap_servo_pulse(&s, 0), 2000);
    assert_int_equal(pepfap_servo_update(&s, NULL), PEPFAP_OK);
    assert_int_equal(s.state, PEPFAP_SERVO_RELAXING);
    assert_int_equal(pepfap_servo_pulse(&s, 0), 1950);
    /* A frame at neutral arrives: from 1950 at the slew limit 100, not a jump. */
    assert_int_equal(pepfap_servo_update(&s, &zero), PEPFAP_OK);
    assert_int_equal(s.state, PEPFAP_SERVO_ACTIVE);
    assert_int_equal(pepfap_servo_pulse(&s, 0), 1850);
    /* And a frame far the other way (1500 - 1000 = 500 -> 1000) is slewed too. */
    far = frame_with(3, -1000);
    assert_int_equal(pepfap_servo_update(&s, &far), PEPFAP_CLAMPED);
    assert_int_equal(pepfap_servo_pulse(&s, 0), 1750);
}

static void starts_off_at_neutral(void **state)
{
    pepfap_servo_t s;
    pepfap_servo_channel_t ch = simple_channel(1, 0);
    pepfap_servo_map_t map = {&ch, 1, 3, 50};
    (void)state;
    assert_int_equal(pepfap_servo_init(&s, &map), PEPFAP_OK);
    assert_int_equal(s.state, PEPFAP_SERVO_OFF);
    assert_int_equal(s.pulse_us[0], 1500);
    assert_int_equal(pepfap_servo_pulse(&s, 0), 0); /* off: no pulses */
    assert_int_equal(pepfap_servo_pulse(&s, 1), 0); /* no such channel */
    /* Missing frames while off keep it off. */
    assert_int_equal(pepfap_servo_update(&s, NULL), PEPFAP_OK);
    assert_int_equal(pepfap_servo_pulse(&s, 0), 0);
}

static void target_follows_gain_and_direction(void **state)
{
    pepfap_servo_channel_t up = simple_channel(1, 0), down = simple_channel(-1, 0);
    pepfap_fap_frame_t f = frame_with(3, 300);
    int clamped = 7;
    (void)state;
    assert_int_equal(pepfap_servo_target(&up, &f, &clamped), 1800); /* 1500 + 300 */
    assert_int_equal(clamped, 0);
    assert_int_equal(pepfap_servo_target(&down, &f, &clamped), 1200); /* 1500 - 300 */
    /* Half a microsecond per unit: 301 * 0.5 = 150.5 -> 151 (ties away from zero). */
    up.gain_q16 = 32768;
    f = frame_with(3, 301);
    assert_int_equal(pepfap_servo_target(&up, &f, NULL), 1651);
    f = frame_with(3, -301);
    assert_int_equal(pepfap_servo_target(&up, &f, NULL), 1349);
}

static void out_of_range_targets_are_clamped(void **state)
{
    pepfap_servo_t s;
    pepfap_servo_channel_t ch = simple_channel(1, 0);
    pepfap_servo_map_t map = {&ch, 1, 3, 50};
    pepfap_fap_frame_t f = frame_with(3, 900); /* 1500 + 900 = 2400 > 2000 */
    int clamped = 0;
    (void)state;
    assert_int_equal(pepfap_servo_target(&ch, &f, &clamped), 2000);
    assert_int_equal(clamped, 1);
    assert_int_equal(pepfap_servo_init(&s, &map), PEPFAP_OK);
    assert_int_equal(pepfap_servo_update(&s, &f), PEPFAP_CLAMPED);
    assert_int_equal(pepfap_servo_pulse(&s, 0), 2000);
    f = frame_with(3, -900);
    assert_int_equal(pepfap_servo_update(&s, &f), PEPFAP_CLAMPED);
    assert_int_equal(pepfap_servo_pulse(&s, 0), 1000);
}

static void huge_values_saturate_without_overflow(void **state)
{
    pepfap_servo_channel_t ch = simple_channel(1, 0);
    pepfap_fap_frame_t f;
    int clamped = 0;
    (void)state;
    ch.gain_q16 = 1uL << 24; /* 256 us per unit: the largest gain */
    f = frame_with(3, INT32_MAX);
    assert_int_equal(pepfap_servo_target(&ch, &f, &clamped), 2000);
    assert_int_equal(clamped, 1);
    f = frame_with(3, INT32_MIN);
    assert_int_equal(pepfap_servo_target(&ch, &f, &clamped), 1000);
    /* Three full-scale terms at weight -1 still only saturate. */
    ch.term[1].fap = 4;
    ch.term[2].fap = 5;
    ch.term[0].weight = ch.term[1].weight = ch.term[2].weight = -PEPFAP_Q14_ONE;
    pepfap_fap_set(&f, 4, INT32_MIN);
    pepfap_fap_set(&f, 5, INT32_MIN);
    assert_int_equal(pepfap_servo_target(&ch, &f, &clamped), 2000);
}

static void weighted_sums_round_each_term(void **state)
{
    pepfap_servo_channel_t ch = {"brow", {{31, 8192}, {33, -4096}, {0, 0}}, 1500, 1000, 2000, 1,
                                 ONE_US_PER_UNIT, 0};
    pepfap_fap_frame_t f;
    (void)state;
    pepfap_fap_clear(&f);
    pepfap_fap_set(&f, 31, 100); /* 0.5 * 100 = 50 */
    pepfap_fap_set(&f, 33, 200); /* -0.25 * 200 = -50 */
    assert_int_equal(pepfap_servo_target(&ch, &f, NULL), 1500);
    pepfap_fap_set(&f, 31, 101); /* 50.5 -> 51 */
    pepfap_fap_set(&f, 33, -3);  /* 0.75 -> 1 */
    assert_int_equal(pepfap_servo_target(&ch, &f, NULL), 1552);
    /* An unmasked FAP counts as 0, whatever its stale value. */
    pepfap_fap_clear(&f);
    pepfap_fap_set(&f, 31, 100);
    f.value[32] = 5000; /* FAP 33, not masked */
    assert_int_equal(pepfap_servo_target(&ch, &f, NULL), 1550);
    /* A zero FAP number ends the list: the third term is ignored. */
    ch.term[1].fap = 0;
    ch.term[2].fap = 33;
    ch.term[2].weight = PEPFAP_Q14_ONE;
    pepfap_fap_set(&f, 33, 400);
    assert_int_equal(pepfap_servo_target(&ch, &f, NULL), 1550);
}

static void slew_limits_every_step(void **state)
{
    pepfap_servo_t s;
    pepfap_servo_channel_t ch = simple_channel(1, 25);
    pepfap_servo_map_t map = {&ch, 1, 3, 50};
    pepfap_fap_frame_t f = frame_with(3, 300); /* target 1800, 300 us away: 12 steps of 25 */
    unsigned k;
    (void)state;
    assert_int_equal(pepfap_servo_init(&s, &map), PEPFAP_OK);
    for (k = 1; k <= 12; k++) {
        assert_int_equal(pepfap_servo_update(&s, &f), PEPFAP_OK);
        assert_int_equal(pepfap_servo_pulse(&s, 0), 1500 + 25 * k);
    }
    assert_int_equal(pepfap_servo_update(&s, &f), PEPFAP_OK);
    assert_int_equal(pepfap_servo_pulse(&s, 0), 1800);
    /* A last step shorter than the limit lands exactly: 1800 -> 1790. */
    f = frame_with(3, 290);
    assert_int_equal(pepfap_servo_update(&s, &f), PEPFAP_OK);
    assert_int_equal(pepfap_servo_pulse(&s, 0), 1790);
}

static void missing_frames_never_move_then_relax(void **state)
{
    pepfap_servo_t s;
    pepfap_servo_channel_t ch = simple_channel(1, 30);
    pepfap_servo_map_t map = {&ch, 1, 3, 50}; /* relax after 3, 50 us/frame (slew 30 wins) */
    pepfap_fap_frame_t f = frame_with(3, 90);
    unsigned k;
    (void)state;
    assert_int_equal(pepfap_servo_init(&s, &map), PEPFAP_OK);
    for (k = 0; k < 4; k++)
        assert_int_equal(pepfap_servo_update(&s, &f), PEPFAP_OK);
    assert_int_equal(pepfap_servo_pulse(&s, 0), 1590); /* 1530, 1560, 1590, 1590 */
    /* Two missing periods: hold. */
    assert_int_equal(pepfap_servo_update(&s, NULL), PEPFAP_OK);
    assert_int_equal(pepfap_servo_update(&s, NULL), PEPFAP_OK);
    assert_int_equal(pepfap_servo_pulse(&s, 0), 1590);
    assert_int_equal(s.state, PEPFAP_SERVO_ACTIVE);
    /* Third: relaxing starts, 30 us per frame toward 1500: 1560, 1530, 1500, then off. */
    assert_int_equal(pepfap_servo_update(&s, NULL), PEPFAP_OK);
    assert_int_equal(s.state, PEPFAP_SERVO_RELAXING);
    assert_int_equal(pepfap_servo_pulse(&s, 0), 1560);
    assert_int_equal(pepfap_servo_update(&s, NULL), PEPFAP_OK);
    assert_int_equal(pepfap_servo_pulse(&s, 0), 1530);
    assert_int_equal(pepfap_servo_update(&s, NULL), PEPFAP_OK);
    assert_int_equal(pepfap_servo_pulse(&s, 0), 1500);
    assert_int_equal(s.state, PEPFAP_SERVO_RELAXING); /* shown at neutral for one period */
    assert_int_equal(pepfap_servo_update(&s, NULL), PEPFAP_OK);
    assert_int_equal(s.state, PEPFAP_SERVO_OFF);
    assert_int_equal(pepfap_servo_pulse(&s, 0), 0);
    /* The next valid frame starts from neutral under the slew limit. */
    assert_int_equal(pepfap_servo_update(&s, &f), PEPFAP_OK);
    assert_int_equal(pepfap_servo_pulse(&s, 0), 1530);
    /* A valid frame during a short gap resets the count. */
    assert_int_equal(pepfap_servo_update(&s, NULL), PEPFAP_OK);
    assert_int_equal(pepfap_servo_update(&s, NULL), PEPFAP_OK);
    assert_int_equal(pepfap_servo_update(&s, &f), PEPFAP_OK);
    assert_int_equal(pepfap_servo_update(&s, NULL), PEPFAP_OK);
    assert_int_equal(pepfap_servo_update(&s, NULL), PEPFAP_OK);
    assert_int_equal(s.state, PEPFAP_SERVO_ACTIVE);
    assert_int_equal(pepfap_servo_pulse(&s, 0), 1560);
}

static void relax_uses_relax_slew_when_slower(void **state)
{
    pepfap_servo_t s;
    pepfap_servo_channel_t ch = simple_channel(-1, 0); /* no own limit */
    pepfap_servo_map_t map = {&ch, 1, 1, 200};
    pepfap_fap_frame_t f = frame_with(3, 450); /* 1500 - 450 = 1050 */
    (void)state;
    assert_int_equal(pepfap_servo_init(&s, &map), PEPFAP_OK);
    assert_int_equal(pepfap_servo_update(&s, &f), PEPFAP_OK);
    assert_int_equal(pepfap_servo_pulse(&s, 0), 1050);
    assert_int_equal(pepfap_servo_update(&s, NULL), PEPFAP_OK);
    assert_int_equal(pepfap_servo_pulse(&s, 0), 1250);
    assert_int_equal(pepfap_servo_update(&s, NULL), PEPFAP_OK);
    assert_int_equal(pepfap_servo_pulse(&s, 0), 1450);
    assert_int_equal(pepfap_servo_update(&s, NULL), PEPFAP_OK);
    assert_int_equal(pepfap_servo_pulse(&s, 0), 1500);
}

static void hobby_face_neutral_and_blink(void **state)
{
    pepfap_servo_t s;
    pepfap_fap_frame_t f;
    unsigned c, k;
    (void)state;
    assert_int_equal(pepfap_servo_init(&s, &pepfap_servo_hobby_face), PEPFAP_OK);
    assert_int_equal(pepfap_servo_hobby_face.count, 9);
    pepfap_fap_clear(&f);
    assert_int_equal(pepfap_servo_update(&s, &f), PEPFAP_OK);
    for (c = 0; c < 9; c++)
        assert_int_equal(pepfap_servo_pulse(&s, c), pepfap_servo_hobby_face.channel[c].neutral_us);
    assert_string_equal(pepfap_servo_hobby_face.channel[0].name, "jaw");
    /* Blink: close_t 1050 on both lids = 600 us of travel, mirrored: 1400 + 600, 1600 - 600,
     * reached within 4 frames at 150 us/frame. */
    pepfap_fap_set(&f, 19, 1050);
    pepfap_fap_set(&f, 20, 1050);
    for (k = 0; k < 4; k++)
        assert_int_equal(pepfap_servo_update(&s, &f), PEPFAP_OK);
    assert_int_equal(pepfap_servo_pulse(&s, 3), 2000);
    assert_int_equal(pepfap_servo_pulse(&s, 4), 1000);
    /* Jaw: open_jaw 600 units = 700 us over neutral 1000 (gain round(700*65536/600) = 76459,
     * 600 * 76459 / 65536 = 700.0). */
    pepfap_fap_clear(&f);
    pepfap_fap_set(&f, 3, 600);
    assert_int_equal(pepfap_servo_target(&pepfap_servo_hobby_face.channel[0], &f, NULL), 1700);
}

static void pca9685_ticks_and_bytes(void **state)
{
    pepfap_servo_t s;
    pepfap_fap_frame_t f;
    uint8_t buf[64];
    static const uint8_t init[5][2] = {{0x00, 0x10}, {0xFE, 121}, {0x01, 0x04}, {0x00, 0x21},
                                       {0x00, 0xA1}};
    unsigned i;
    (void)state;
    /* ticks = round(us * 4096 / 20000) = round(us * 0.2048). */
    assert_int_equal(pepfap_pca9685_ticks(1500), 307); /* 307.2 */
    assert_int_equal(pepfap_pca9685_ticks(1000), 205); /* 204.8 */
    assert_int_equal(pepfap_pca9685_ticks(2000), 410); /* 409.6 */
    assert_int_equal(pepfap_pca9685_ticks(0), 0);
    assert_int_equal(pepfap_pca9685_ticks(20000), 4095); /* 4096 does not fit 12 bits */
    for (i = 0; i < 5; i++) {
        assert_int_equal(pepfap_pca9685_init_write(i, buf, sizeof buf), 2);
        assert_memory_equal(buf, init[i], 2);
    }
    assert_int_equal(pepfap_pca9685_init_write(5, buf, sizeof buf), 0);
    assert_int_equal(pepfap_pca9685_init_write(0, buf, 1), 0);

    assert_int_equal(pepfap_servo_init(&s, &pepfap_servo_hobby_face), PEPFAP_OK);
    assert_int_equal(pepfap_pca9685_frame_write(&s, buf, 36), 0); /* needs 37 */
    assert_int_equal(pepfap_pca9685_frame_write(&s, buf, sizeof buf), 37);
    assert_int_equal(buf[0], 0x06);
    for (i = 0; i < 9; i++) { /* off: full-off bit in OFF_H */
        static const uint8_t off[4] = {0, 0, 0, 0x10};
        assert_memory_equal(buf + 1 + 4 * i, off, 4);
    }
    pepfap_fap_clear(&f);
    assert_int_equal(pepfap_servo_update(&s, &f), PEPFAP_OK);
    assert_int_equal(pepfap_pca9685_frame_write(&s, buf, sizeof buf), 37);
    { /* jaw at 1000 us = 205 ticks = 0x00CD; brow_l at 1500 = 307 = 0x0133 */
        static const uint8_t jaw[4] = {0, 0, 0xCD, 0x00}, brow[4] = {0, 0, 0x33, 0x01};
        assert_memory_equal(buf + 1, jaw, 4);
        assert_memory_equal(buf + 5, brow, 4);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(init_rejects_bad_maps),
        cmocka_unit_test(clamp_then_slew_and_relax_interrupted),
        cmocka_unit_test(starts_off_at_neutral),
        cmocka_unit_test(target_follows_gain_and_direction),
        cmocka_unit_test(out_of_range_targets_are_clamped),
        cmocka_unit_test(huge_values_saturate_without_overflow),
        cmocka_unit_test(weighted_sums_round_each_term),
        cmocka_unit_test(slew_limits_every_step),
        cmocka_unit_test(missing_frames_never_move_then_relax),
        cmocka_unit_test(relax_uses_relax_slew_when_slower),
        cmocka_unit_test(hobby_face_neutral_and_blink),
        cmocka_unit_test(pca9685_ticks_and_bytes),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
