/* SPDX-License-Identifier: Zlib */
/* Servo calibration records and command frames byte for byte on every target (make test-cross:
 * host, i686, s390x big-endian; make test-avr: AVR, 16-bit int, the hobby face in flash). The
 * bytes are worked out by hand from the layout in pepfap_servo.h; the CRCs come from Python's
 * binascii.crc_hqx(data, 0xFFFF) (CRC-16/CCITT-FALSE). */
#include <string.h>

#include "pepfap.h"
#include "vec.h"

/* neutral 1500, min 1100, max 1900, trim -20, direction -1 */
static const uint8_t rec1[15] = {0x50, 0x43, 0x01, 0x01, 0xDC, 0x05, 0x4C, 0x04, 0x6C, 0x07,
                                 0xEC, 0xFF, 0xFF, 0xC7, 0x23};
/* 'T', channel 0, 1800 us */
static const uint8_t frame_t[18] = {0, 0, 1, 0xB2, 'p', 'c', 'T', '0', '0', '0', '8', '0', '7',
                                    'C', '2', '4', '4', '\n'};

static uint8_t out[256];
static size_t out_n;
static int cap(void *ctx, const uint8_t *d, size_t n)
{
    (void)ctx;
    if (out_n + n <= sizeof out) {
        memcpy(out + out_n, d, n);
        out_n += n;
    }
    return 0;
}

int main(void)
{
    pepfap_servo_cal_t c;
    uint8_t buf[PEPFAP_SERVO_CAL_BYTES_MAX + 8];
    size_t n, i;
    pepfap_servo_cmd_t cmd;
    pepfap_servo_t s;
    pepfap_servo_channel_t ram[PEPFAP_SERVO_FACE_CHANNELS];
    static const uint8_t tp[3] = {0, 0x08, 0x07};

    VEC_EQ(pepfap_servo_cal_crc16(0xFFFFu, (const uint8_t *)"123456789", 9), 0x29B1, "CRC check value");
    memset(&c, 0, sizeof c);
    c.count = 1;
    c.ch[0].neutral_us = 1500;
    c.ch[0].min_us = 1100;
    c.ch[0].max_us = 1900;
    c.ch[0].trim_us = -20;
    c.ch[0].direction = -1;
    n = pepfap_servo_cal_write(&c, buf, sizeof buf);
    VEC_EQ(n, 15, "record length");
    for (i = 0; i < 15; i++)
        VEC_EQ(buf[i], rec1[i], "record byte %u", (unsigned)i);
    memset(&c, 0, sizeof c);
    VEC_EQ(pepfap_servo_cal_read(&c, rec1, sizeof rec1, NULL), PEPFAP_OK, "read");
    VEC_EQ(c.ch[0].trim_us, -20, "trim read back (two's complement)");
    VEC_EQ(c.ch[0].direction, -1, "direction read back");
    VEC_EQ(c.ch[0].max_us, 1900, "max read back");

    n = pepfap_servo_cmd_frame('T', tp, 3, buf, sizeof buf);
    VEC_EQ(n, sizeof frame_t, "T frame length");
    for (i = 0; i < sizeof frame_t; i++)
        VEC_EQ(buf[i], frame_t[i], "T frame byte %u", (unsigned)i);

    /* The hobby face (channels in flash on AVR): defaults, a try refused past the jaw's hard
     * 1800, a try at 1800 accepted and slewed 40 us per period. */
    VEC_EQ(pepfap_servo_cmd_init(&cmd, &s, &pepfap_servo_hobby_face, ram, NULL, 0), PEPFAP_CLAMPED, "boot: defaults");
    cmd.write = cap;
    cmd.ctx = NULL;
    cmd.store = NULL;
    VEC_EQ(ram[0].max_us, 1800, "jaw hard max");
    VEC_EQ(ram[4].neutral_us, 1600, "lid_r neutral");
    VEC_EQ(ram[4].direction, -1, "lid_r direction");
    {
        static const uint8_t t1801[3] = {0, 0x09, 0x07};
        int done = 0;
        n = pepfap_servo_cmd_frame('T', t1801, 3, buf, sizeof buf);
        for (i = 0; i < n; i++)
            done += pepfap_servo_cmd_feed(&cmd, buf[i]);
        VEC_EQ(done, 1, "T 1801 handled");
        VEC_EQ(out[7], 'F', "status 0xFE (PEPFAP_ERR_ARG) high digit");
        VEC_EQ(out[8], 'E', "status low digit");
        VEC_EQ(pepfap_servo_cmd_tick(&cmd), 0, "refused: nothing tried");
    }
    out_n = 0;
    n = pepfap_servo_cmd_frame('T', tp, 3, buf, sizeof buf);
    for (i = 0; i < n; i++)
        (void)pepfap_servo_cmd_feed(&cmd, buf[i]);
    VEC_EQ(out[7], '0', "T 1800 accepted");
    VEC_EQ(out[8], '0', "T 1800 accepted");
    for (i = 1; i <= 20; i++) {
        VEC_EQ(pepfap_servo_cmd_tick(&cmd), 1, "trying");
        VEC_EQ(s.pulse_us[0], 1000 + 40 * i, "jaw slews 40 us per period");
    }
    VEC_EQ(pepfap_servo_cmd_tick(&cmd), 1, "trying");
    VEC_EQ(s.pulse_us[0], 1800, "jaw at its hard max");
    return vec_report();
}
