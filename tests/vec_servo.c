/* SPDX-License-Identifier: Zlib */
/* Servo mapping on every target, above all on AVR (make test-avr): there the hobby face's
 * channels live in flash (PEPFAP_SERVO_FLASH) and are read with memcpy_P, and int is 16 bits.
 * Expected values are worked out by hand from the formulas in pepfap_servo.h and the channel
 * table of src/servo.c (shown next to each). */
#include "pepfap.h"
#include "vec.h"

static pepfap_fap_frame_t frame;

static void clear_frame(void) { pepfap_fap_clear(&frame); }
static void set(unsigned n, int32_t v) { (void)pepfap_fap_set(&frame, n, v); }

int main(void)
{
    pepfap_servo_t s;
    uint8_t buf[1 + 4 * PEPFAP_SERVO_FACE_CHANNELS];
    unsigned c, k;

    VEC_EQ(pepfap_servo_init(&s, &pepfap_servo_hobby_face), PEPFAP_OK, "init the face");
    VEC_EQ(s.state, PEPFAP_SERVO_OFF, "starts off");
    /* Neutrals as read from flash: jaw 1000, brows 1500, lids 1400 / 1600, the rest 1500. */
    VEC_EQ(s.pulse_us[0], 1000, "jaw neutral");
    VEC_EQ(s.pulse_us[3], 1400, "lid_l neutral");
    VEC_EQ(s.pulse_us[4], 1600, "lid_r neutral");
    VEC_EQ(s.pulse_us[8], 1500, "corner_r neutral");
    VEC_EQ(pepfap_servo_pulse(&s, 0), 0, "off: no pulse");

    /* open_jaw 600: GAIN(700, 600) = round(700 * 65536 / 600) = 76459; round(600 * 76459 /
     * 65536) = 700 -> 1000 + 700 = 1700 in [1000, 1800]. close_t_l/r_eyelid 1050: GAIN(600,
     * 1050) = 37449; round(1050 * 37449 / 65536) = 600 -> lid_l 1400 + 600 = 2000 (its max),
     * lid_r (mirrored) 1600 - 600 = 1000 (its min). Brows: F31, F33, F35 = 300, each term
     * round(300 * 5461 / 16384) = 100, drive 300, GAIN(400, 300) = 87381 -> 400 us: brow_l
     * 1900 (its max); F32/34/36 unset: brow_r stays 1500. */
    clear_frame();
    set(3, 600);
    set(19, 1050);
    set(20, 1050);
    set(31, 300);
    set(33, 300);
    set(35, 300);
    VEC_EQ(pepfap_servo_target(&pepfap_servo_hobby_face.channel[0], &frame, NULL), 1700, "jaw target");
    VEC_EQ(pepfap_servo_target(&pepfap_servo_hobby_face.channel[3], &frame, NULL), 2000, "lid_l target");
    VEC_EQ(pepfap_servo_target(&pepfap_servo_hobby_face.channel[4], &frame, NULL), 1000, "lid_r target");
    VEC_EQ(pepfap_servo_target(&pepfap_servo_hobby_face.channel[1], &frame, NULL), 1900, "brow_l target");
    VEC_EQ(pepfap_servo_target(&pepfap_servo_hobby_face.channel[2], &frame, NULL), 1500, "brow_r target");

    /* First frame after power-up: from neutral, at most slew per frame (jaw 40, lids 150,
     * brows 30). */
    VEC_EQ(pepfap_servo_update(&s, &frame), PEPFAP_OK, "first frame");
    VEC_EQ(s.state, PEPFAP_SERVO_ACTIVE, "active");
    VEC_EQ(pepfap_servo_pulse(&s, 0), 1040, "jaw +40");
    VEC_EQ(pepfap_servo_pulse(&s, 1), 1530, "brow_l +30");
    VEC_EQ(pepfap_servo_pulse(&s, 3), 1550, "lid_l +150");
    VEC_EQ(pepfap_servo_pulse(&s, 4), 1450, "lid_r -150");
    for (k = 1; k < 20; k++)
        VEC_EQ(pepfap_servo_update(&s, &frame), PEPFAP_OK, "frame %u", k);
    /* 20 frames: jaw 1000 + min(20 * 40, 700) = 1700; lids after 4 frames at 2000 / 1000;
     * brow_l 1500 + min(20 * 30, 400) = 1900. */
    VEC_EQ(pepfap_servo_pulse(&s, 0), 1700, "jaw at target");
    VEC_EQ(pepfap_servo_pulse(&s, 1), 1900, "brow_l at target");
    VEC_EQ(pepfap_servo_pulse(&s, 3), 2000, "lid_l at target");
    VEC_EQ(pepfap_servo_pulse(&s, 4), 1000, "lid_r at target");

    /* Saturation with 16-bit int: open_jaw at the edge of int32 saturates at 2^20, then at the
     * span (4000 us): 1000 + 4000 clamps to 1800; -2^31 + 1 clamps to 1000. */
    clear_frame();
    set(3, 2147483647L);
    VEC_EQ(pepfap_servo_target(&pepfap_servo_hobby_face.channel[0], &frame, NULL), 1800, "jaw +sat");
    clear_frame();
    set(3, -2147483647L);
    VEC_EQ(pepfap_servo_target(&pepfap_servo_hobby_face.channel[0], &frame, NULL), 1000, "jaw -sat");

    /* relax_after = 25: the first 24 missing frames hold; the 25th is the first step toward
     * neutral, at min(10, slew) per frame: jaw 1700 -> 1690. */
    for (k = 0; k < 24; k++)
        VEC_EQ(pepfap_servo_update(&s, NULL), PEPFAP_OK, "gap %u", k);
    VEC_EQ(pepfap_servo_pulse(&s, 0), 1700, "held through the gap");
    VEC_EQ(pepfap_servo_update(&s, NULL), PEPFAP_OK, "relax");
    VEC_EQ(s.state, PEPFAP_SERVO_RELAXING, "relaxing");
    VEC_EQ(pepfap_servo_pulse(&s, 0), 1690, "jaw -10");
    VEC_EQ(pepfap_servo_pulse(&s, 3), 1990, "lid_l -10");
    /* The farthest channel is 70 steps of 10 away (jaw 700): then one period at neutral, off. */
    for (k = 0; k < 70; k++)
        VEC_EQ(pepfap_servo_update(&s, NULL), PEPFAP_OK, "relax %u", k);
    VEC_EQ(s.state, PEPFAP_SERVO_OFF, "off after the relax");
    for (c = 0; c < PEPFAP_SERVO_FACE_CHANNELS; c++)
        VEC_EQ(pepfap_servo_pulse(&s, c), 0, "channel %u off", c);

    /* PCA9685 from flash: PRESCALE write, then a frame write with every channel full off. */
    VEC_EQ(pepfap_pca9685_init_write(1, buf, sizeof buf), 2, "init write 1");
    VEC_EQ(buf[0], 0xFE, "PRESCALE register");
    VEC_EQ(buf[1], 121, "round(25e6 / (4096 * 50)) - 1");
    VEC_EQ(pepfap_pca9685_init_write(0, buf, sizeof buf), 2, "init write 0");
    VEC_EQ(buf[1], 0x10, "MODE1 = SLEEP");
    VEC_EQ(pepfap_pca9685_frame_write(&s, buf, sizeof buf), 37, "1 + 4 * 9 bytes");
    VEC_EQ(buf[4], 0x10, "channel 0 full off");
    VEC_EQ(pepfap_pca9685_ticks(1500), 307, "round(1500 * 4096 / 20000) = round(307.2)");
    return vec_report();
}
