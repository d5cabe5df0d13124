/* SPDX-License-Identifier: Zlib */
/* Servo calibration: the record's layout and CRC, damaged records falling back to the defaults,
 * records and commands outside the compiled-in hard limits refused, the command frames (parser,
 * replies, try motion, store, defaults, timeout). Expected bytes and CRCs are worked out by hand
 * from the layout in pepfap_servo.h; the CRC values come from Python's binascii.crc_hqx(data,
 * 0xFFFF) (CRC-16/CCITT-FALSE), an independent implementation. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "pepfap.h"

/* One channel on F3, 1 us per unit, neutral 1500 in the hard limits [1000, 2000], slew 40. */
static const pepfap_servo_channel_t hard_ch[2] = {
    {"a", {{3, PEPFAP_Q14_ONE}, {0, 0}, {0, 0}}, 1500, 1000, 2000, 1, 65536u, 40},
    {"b", {{4, PEPFAP_Q14_ONE}, {0, 0}, {0, 0}}, 1400, 1200, 1600, -1, 65536u, 0},
};
static const pepfap_servo_map_t hard1 = {hard_ch, 1, 3, 10};
static const pepfap_servo_map_t hard2 = {hard_ch, 2, 3, 10};

static void crc_check_value(void **state)
{
    (void)state;
    assert_int_equal(pepfap_servo_cal_crc16(0xFFFFu, (const uint8_t *)"123456789", 9), 0x29B1);
}

/* neutral 1500, min 1100, max 1900, trim -20, direction -1: the bytes by hand. */
static const uint8_t rec1[15] = {0x50, 0x43, 0x01, 0x01, 0xDC, 0x05, 0x4C, 0x04, 0x6C, 0x07,
                                 0xEC, 0xFF, 0xFF, 0xC7, 0x23};

static pepfap_servo_cal_t cal1(void)
{
    pepfap_servo_cal_t c;
    memset(&c, 0, sizeof c);
    c.count = 1;
    c.ch[0].neutral_us = 1500;
    c.ch[0].min_us = 1100;
    c.ch[0].max_us = 1900;
    c.ch[0].trim_us = -20;
    c.ch[0].direction = -1;
    return c;
}

static void layout_by_hand(void **state)
{
    pepfap_servo_cal_t c = cal1(), back;
    uint8_t buf[PEPFAP_SERVO_CAL_BYTES_MAX];
    (void)state;
    assert_int_equal(PEPFAP_SERVO_CAL_BYTES(1), 15);
    assert_int_equal(PEPFAP_SERVO_CAL_BYTES(16), 150);
    assert_int_equal(pepfap_servo_cal_write(&c, buf, sizeof buf), 15);
    assert_memory_equal(buf, rec1, 15);
    assert_int_equal(pepfap_servo_cal_write(&c, buf, 14), 0); /* too small */
    assert_int_equal(pepfap_servo_cal_read(&back, rec1, sizeof rec1, &hard1), PEPFAP_OK);
    assert_int_equal(back.count, 1);
    assert_int_equal(back.ch[0].neutral_us, 1500);
    assert_int_equal(back.ch[0].min_us, 1100);
    assert_int_equal(back.ch[0].max_us, 1900);
    assert_int_equal(back.ch[0].trim_us, -20);
    assert_int_equal(back.ch[0].direction, -1);
    assert_int_equal(pepfap_servo_cal_read(&back, rec1, 14, &hard1), PEPFAP_ERR_SYNTAX); /* short */
}

static void damaged_record_falls_back(void **state)
{
    pepfap_servo_cal_t c;
    pepfap_servo_channel_t ram[1];
    pepfap_servo_map_t m;
    uint8_t bad[sizeof rec1];
    unsigned i, b;
    (void)state;
    assert_int_equal(pepfap_servo_cal_boot(&c, rec1, sizeof rec1, &hard1, ram, &m), PEPFAP_OK);
    assert_int_equal(ram[0].neutral_us, 1480); /* 1500 - 20 */
    assert_int_equal(ram[0].min_us, 1100);
    assert_int_equal(ram[0].direction, -1);
    for (i = 0; i < sizeof rec1; i++)
        for (b = 0; b < 8; b++) { /* every single-bit error is caught (CRC-16 detects them all) */
            pepfap_err_t r;
            memcpy(bad, rec1, sizeof bad);
            bad[i] ^= (uint8_t)(1u << b);
            r = pepfap_servo_cal_read(&c, bad, sizeof bad, &hard1);
            assert_true(r == PEPFAP_ERR_INTEGRITY || r == PEPFAP_ERR_SYNTAX);
            assert_int_equal(pepfap_servo_cal_boot(&c, bad, sizeof bad, &hard1, ram, &m), PEPFAP_CLAMPED);
            /* the compiled-in defaults */
            assert_int_equal(ram[0].neutral_us, 1500);
            assert_int_equal(ram[0].min_us, 1000);
            assert_int_equal(ram[0].max_us, 2000);
            assert_int_equal(ram[0].direction, 1);
            assert_int_equal(c.ch[0].trim_us, 0);
        }
    /* erased EEPROM / flash (all 0xFF), nothing stored, all zeros: defaults */
    memset(bad, 0xFF, sizeof bad);
    assert_int_equal(pepfap_servo_cal_boot(&c, bad, sizeof bad, &hard1, ram, &m), PEPFAP_CLAMPED);
    assert_int_equal(pepfap_servo_cal_boot(&c, NULL, 0, &hard1, ram, &m), PEPFAP_CLAMPED);
    memset(bad, 0, sizeof bad);
    assert_int_equal(pepfap_servo_cal_boot(&c, bad, sizeof bad, &hard1, ram, &m), PEPFAP_CLAMPED);
    assert_int_equal(ram[0].neutral_us, 1500);
}

static void records_never_widen(void **state)
{
    pepfap_servo_cal_t c;
    pepfap_servo_channel_t ram[1];
    pepfap_servo_map_t m;
    uint8_t buf[32];
    (void)state;
    c = cal1();
    assert_int_equal(pepfap_servo_cal_check(&c, &hard1), PEPFAP_OK);
    c.ch[0].min_us = 999; /* below the hard min 1000 */
    assert_int_equal(pepfap_servo_cal_check(&c, &hard1), PEPFAP_ERR_ARG);
    assert_int_equal(pepfap_servo_cal_apply(&c, &hard1, ram, &m), PEPFAP_ERR_ARG);
    /* a correct CRC does not make it acceptable */
    assert_int_equal(pepfap_servo_cal_write(&c, buf, sizeof buf), 15);
    assert_int_equal(pepfap_servo_cal_read(&c, buf, 15, &hard1), PEPFAP_ERR_ARG);
    assert_int_equal(pepfap_servo_cal_boot(&c, buf, 15, &hard1, ram, &m), PEPFAP_CLAMPED);
    assert_int_equal(ram[0].min_us, 1000);
    c = cal1();
    c.ch[0].max_us = 2001;
    assert_int_equal(pepfap_servo_cal_check(&c, &hard1), PEPFAP_ERR_ARG);
    c = cal1();
    c.ch[0].trim_us = 420; /* 1920 > max 1900 */
    assert_int_equal(pepfap_servo_cal_check(&c, &hard1), PEPFAP_ERR_ARG);
    c = cal1();
    c.ch[0].min_us = 1600; /* neutral + trim 1480 < min */
    assert_int_equal(pepfap_servo_cal_check(&c, &hard1), PEPFAP_ERR_ARG);
    c = cal1();
    c.ch[0].direction = 0;
    assert_int_equal(pepfap_servo_cal_check(&c, &hard1), PEPFAP_ERR_ARG);
    c = cal1();
    c.ch[0].trim_us = -501;
    c.ch[0].neutral_us = 1700;
    assert_int_equal(pepfap_servo_cal_check(&c, &hard1), PEPFAP_ERR_ARG);
    c = cal1();
    c.count = 2; /* the board has 1 channel */
    assert_int_equal(pepfap_servo_cal_check(&c, &hard1), PEPFAP_ERR_ARG);
}

static void calibrated_servo_follows_record_within_hard(void **state)
{
    pepfap_servo_cal_t c = cal1();
    pepfap_servo_channel_t ram[1];
    pepfap_servo_map_t m;
    pepfap_servo_t s;
    pepfap_fap_frame_t f;
    unsigned k;
    (void)state;
    c.ch[0].direction = 1;
    c.ch[0].trim_us = 0;
    assert_int_equal(pepfap_servo_cal_apply(&c, &hard1, ram, &m), PEPFAP_OK);
    assert_int_equal(pepfap_servo_init_cal(&s, &m, &hard1), PEPFAP_OK);
    pepfap_fap_clear(&f);
    pepfap_fap_set(&f, 3, 1000); /* 1500 + 1000 -> clamped at the record's 1900 */
    for (k = 0; k < 20; k++)
        assert_true(pepfap_servo_update(&s, &f) >= 0);
    assert_int_equal(pepfap_servo_pulse(&s, 0), 1900);
    /* A RAM copy that rotted past the hard limit: the hard clamp still holds at 2000. */
    ram[0].max_us = 2900;
    for (k = 0; k < 40; k++)
        assert_int_equal(pepfap_servo_update(&s, &f), PEPFAP_CLAMPED);
    assert_int_equal(pepfap_servo_pulse(&s, 0), 2000);
    /* init refuses a RAM map wider than the hard one */
    assert_int_equal(pepfap_servo_init_cal(&s, &m, &hard1), PEPFAP_ERR_ARG);
    assert_int_equal(pepfap_servo_init_cal(&s, &m, NULL), PEPFAP_ERR_NULL);
}

/* ---- commands -------------------------------------------------------------------------------- */
typedef struct {
    uint8_t out[4096];
    size_t n;
    uint8_t stored[PEPFAP_SERVO_CAL_BYTES_MAX];
    size_t stored_len;
    int stores, erases;
} board_t;

static int b_write(void *ctx, const uint8_t *d, size_t n)
{
    board_t *b = ctx;
    assert_true(b->n + n <= sizeof b->out);
    memcpy(b->out + b->n, d, n);
    b->n += n;
    return 0;
}

static int b_store(void *ctx, const uint8_t *d, size_t n)
{
    board_t *b = ctx;
    if (!d) {
        b->erases++;
        b->stored_len = 0;
        return 0;
    }
    memcpy(b->stored, d, n);
    b->stored_len = n;
    b->stores++;
    return 0;
}

static int send(pepfap_servo_cmd_t *cmd, uint8_t type, const uint8_t *p, size_t n)
{
    uint8_t f[512];
    size_t len = pepfap_servo_cmd_frame(type, p, n, f, sizeof f), i;
    int done = 0;
    assert_true(len > 0);
    for (i = 0; i < len; i++)
        done += pepfap_servo_cmd_feed(cmd, f[i]);
    return done;
}

/* Decodes the one reply frame in b->out (checked independently of the library's parser): its
 * type letter, payload into p; returns the payload length, clears b->out. */
static size_t reply(board_t *b, uint8_t *type, uint8_t *p)
{
    size_t i, n = 0;
    uint16_t crc;
    assert_true(b->n >= 12);
    assert_int_equal(b->out[0], 0x00);
    assert_int_equal(b->out[1], 0x00);
    assert_int_equal(b->out[2], 0x01);
    assert_int_equal(b->out[3], 0xB2);
    assert_int_equal(b->out[4], 'p');
    assert_int_equal(b->out[5], 'c');
    *type = b->out[6];
    assert_int_equal(b->out[b->n - 1], '\n');
    for (i = 7; i + 1 < b->n - 1; i += 2) {
        unsigned v;
        char h[3] = {(char)b->out[i], (char)b->out[i + 1], 0};
        assert_true(strspn(h, "0123456789ABCDEF") == 2);
        v = (unsigned)strtoul(h, NULL, 16);
        p[n++] = (uint8_t)v;
    }
    assert_true(n >= 3);
    crc = pepfap_servo_cal_crc16(0xFFFFu, type, 1);
    crc = pepfap_servo_cal_crc16(crc, p, n - 2);
    assert_int_equal(crc, (p[n - 2] << 8) | p[n - 1]);
    b->n = 0;
    return n - 2;
}

static void frame_bytes_by_hand(void **state)
{
    uint8_t f[64];
    static const uint8_t r[] = {0, 0, 1, 0xB2, 'p', 'c', 'R', '9', 'B', '4', '7', '\n'};
    static const uint8_t t[] = {0, 0, 1, 0xB2, 'p', 'c', 'T', '0', '0', '0', '8', '0', '7',
                                'C', '2', '4', '4', '\n'};
    static const uint8_t tp[3] = {0, 0x08, 0x07}; /* channel 0, 1800 us */
    (void)state;
    assert_int_equal(pepfap_servo_cmd_frame('R', NULL, 0, f, sizeof f), sizeof r);
    assert_memory_equal(f, r, sizeof r);
    assert_int_equal(pepfap_servo_cmd_frame('T', tp, 3, f, sizeof f), sizeof t);
    assert_memory_equal(f, t, sizeof t);
    assert_int_equal(pepfap_servo_cmd_frame('T', tp, 3, f, sizeof t - 1), 0);
}

static void setup_board(pepfap_servo_cmd_t *cmd, pepfap_servo_t *s, pepfap_servo_channel_t *ram, board_t *b,
                        const pepfap_servo_map_t *hard)
{
    memset(b, 0, sizeof *b);
    assert_int_equal(pepfap_servo_cmd_init(cmd, s, hard, ram, NULL, 0), PEPFAP_CLAMPED); /* defaults */
    cmd->ctx = b;
    cmd->write = b_write;
    cmd->store = b_store;
}

static void try_within_hard_limits_only(void **state)
{
    pepfap_servo_cmd_t cmd;
    pepfap_servo_t s;
    pepfap_servo_channel_t ram[2];
    board_t b;
    uint8_t type, p[256];
    uint8_t t[3];
    unsigned k;
    (void)state;
    setup_board(&cmd, &s, ram, &b, &hard2);
    /* 2001 us on channel 0 (hard max 2000): refused, nothing moves */
    t[0] = 0; t[1] = 0xD1; t[2] = 0x07;
    assert_int_equal(send(&cmd, 'T', t, 3), 1);
    assert_int_equal(reply(&b, &type, p), 4);
    assert_int_equal(type, 't');
    assert_int_equal((int8_t)p[0], PEPFAP_ERR_ARG);
    assert_int_equal(pepfap_servo_cmd_tick(&cmd), 0);
    assert_int_equal(s.pulse_us[0], 1500);
    /* 999 us: refused too; channel 2 does not exist */
    t[1] = 0xE7; t[2] = 0x03;
    (void)send(&cmd, 'T', t, 3);
    (void)reply(&b, &type, p);
    assert_int_equal((int8_t)p[0], PEPFAP_ERR_ARG);
    t[0] = 2; t[1] = 0xDC; t[2] = 0x05;
    (void)send(&cmd, 'T', t, 3);
    (void)reply(&b, &type, p);
    assert_int_equal((int8_t)p[0], PEPFAP_ERR_ARG);
    /* 2000 us on channel 0: accepted, 40 us per period (its slew), 13 periods: 1540 .. 2000 */
    t[0] = 0; t[1] = 0xD0; t[2] = 0x07;
    (void)send(&cmd, 'T', t, 3);
    (void)reply(&b, &type, p);
    assert_int_equal(p[0], PEPFAP_OK);
    for (k = 1; k <= 11; k++) {
        assert_int_equal(pepfap_servo_cmd_tick(&cmd), 1);
        assert_int_equal(s.pulse_us[0], 1500 + 40 * k);
        assert_int_equal(s.pulse_us[1], 1400); /* the other channel holds */
    }
    assert_int_equal(pepfap_servo_cmd_tick(&cmd), 1);
    assert_int_equal(s.pulse_us[0], 1980);
    assert_int_equal(pepfap_servo_cmd_tick(&cmd), 1);
    assert_int_equal(s.pulse_us[0], 2000);
    /* channel 1 has no slew limit: the map's relax_slew (10) paces it; 1200 is its hard min */
    t[0] = 1; t[1] = 0xB0; t[2] = 0x04;
    (void)send(&cmd, 'T', t, 3);
    (void)reply(&b, &type, p);
    assert_int_equal(p[0], PEPFAP_OK);
    assert_int_equal(pepfap_servo_cmd_tick(&cmd), 1);
    assert_int_equal(s.pulse_us[1], 1390);
    /* positions */
    assert_int_equal(send(&cmd, 'P', NULL, 0), 1);
    assert_int_equal(reply(&b, &type, p), 6);
    assert_int_equal(type, 'p');
    assert_int_equal(p[1], 2);
    assert_int_equal(p[2] | (p[3] << 8), 2000);
    assert_int_equal(p[4] | (p[5] << 8), 1390);
    /* X ends the try: the stream drives again */
    (void)send(&cmd, 'X', NULL, 0);
    (void)reply(&b, &type, p);
    assert_int_equal(type, 'x');
    assert_int_equal(pepfap_servo_cmd_tick(&cmd), 0);
}

static void try_times_out(void **state)
{
    pepfap_servo_cmd_t cmd;
    pepfap_servo_t s;
    pepfap_servo_channel_t ram[1];
    board_t b;
    uint8_t t[3] = {0, 0x40, 0x06}, type, p[64]; /* 1600 */
    unsigned k;
    (void)state;
    setup_board(&cmd, &s, ram, &b, &hard1);
    (void)send(&cmd, 'T', t, 3);
    (void)reply(&b, &type, p);
    for (k = 1; k < PEPFAP_SERVO_CMD_TIMEOUT; k++)
        assert_int_equal(pepfap_servo_cmd_tick(&cmd), 1);
    assert_int_equal(pepfap_servo_cmd_tick(&cmd), 0);
    assert_int_equal(s.pulse_us[0], 1600);
}

static void write_store_read_defaults(void **state)
{
    pepfap_servo_cmd_t cmd, cmd2;
    pepfap_servo_t s, s2;
    pepfap_servo_channel_t ram[1], ram2[1];
    board_t b;
    uint8_t type, p[256], wide[15];
    pepfap_servo_cal_t c = cal1();
    (void)state;
    setup_board(&cmd, &s, ram, &b, &hard1);
    /* read: the defaults */
    assert_int_equal(send(&cmd, 'R', NULL, 0), 1);
    assert_int_equal(reply(&b, &type, p), 16);
    assert_int_equal(type, 'r');
    assert_int_equal(p[0], PEPFAP_OK);
    assert_int_equal(p[5] | (p[6] << 8), 1500); /* neutral */
    assert_int_equal(p[7] | (p[8] << 8), 1000); /* hard min */
    /* a record that widens the channel: refused, the working record unchanged */
    c.ch[0].max_us = 2100;
    assert_int_equal(pepfap_servo_cal_write(&c, wide, sizeof wide), 15);
    (void)send(&cmd, 'W', wide, 15);
    (void)reply(&b, &type, p);
    assert_int_equal(type, 'w');
    assert_int_equal((int8_t)p[0], PEPFAP_ERR_ARG);
    /* a damaged record: refused */
    memcpy(wide, rec1, 15);
    wide[5] ^= 1;
    (void)send(&cmd, 'W', wide, 15);
    (void)reply(&b, &type, p);
    assert_int_equal((int8_t)p[0], PEPFAP_ERR_INTEGRITY);
    assert_int_equal(ram[0].max_us, 2000);
    /* the hand-made record: accepted, applied at once */
    (void)send(&cmd, 'W', rec1, 15);
    (void)reply(&b, &type, p);
    assert_int_equal(p[0], PEPFAP_OK);
    assert_int_equal(ram[0].neutral_us, 1480);
    assert_int_equal(ram[0].max_us, 1900);
    assert_int_equal(send(&cmd, 'R', NULL, 0), 1);
    assert_int_equal(reply(&b, &type, p), 16);
    assert_memory_equal(p + 1, rec1, 15);
    assert_int_equal(b.stores, 0); /* not stored until S */
    (void)send(&cmd, 'S', NULL, 0);
    (void)reply(&b, &type, p);
    assert_int_equal(type, 's');
    assert_int_equal(p[0], PEPFAP_OK);
    assert_int_equal(b.stores, 1);
    assert_int_equal(b.stored_len, 15);
    assert_memory_equal(b.stored, rec1, 15);
    /* "reboot" from the stored bytes */
    assert_int_equal(pepfap_servo_cmd_init(&cmd2, &s2, &hard1, ram2, b.stored, b.stored_len), PEPFAP_OK);
    assert_int_equal(ram2[0].neutral_us, 1480);
    assert_int_equal(s2.pulse_us[0], 1480);
    /* defaults: applied and the stored record erased */
    (void)send(&cmd, 'D', NULL, 0);
    (void)reply(&b, &type, p);
    assert_int_equal(type, 'd');
    assert_int_equal(p[0], PEPFAP_OK);
    assert_int_equal(b.erases, 1);
    assert_int_equal(ram[0].neutral_us, 1500);
    assert_int_equal(ram[0].max_us, 2000);
    /* no store function: S fails */
    cmd.store = NULL;
    (void)send(&cmd, 'S', NULL, 0);
    (void)reply(&b, &type, p);
    assert_int_equal((int8_t)p[0], PEPFAP_ERR_STATE);
}

static void bad_frames_are_dropped(void **state)
{
    pepfap_servo_cmd_t cmd;
    pepfap_servo_t s;
    pepfap_servo_channel_t ram[1];
    board_t b;
    uint8_t f[128], type, p[64];
    static const uint8_t t[3] = {0, 0x40, 0x06};
    size_t len, i;
    uint32_t x = 12345;
    unsigned long k, done = 0;
    (void)state;
    setup_board(&cmd, &s, ram, &b, &hard1);
    len = pepfap_servo_cmd_frame('T', t, 3, f, sizeof f);
    f[9] = f[9] == '0' ? '1' : '0'; /* a payload digit changed: the CRC fails */
    for (i = 0; i < len; i++)
        assert_int_equal(pepfap_servo_cmd_feed(&cmd, f[i]), 0);
    assert_int_equal(b.n, 0);
    assert_int_equal(pepfap_servo_cmd_tick(&cmd), 0);
    /* lower-case hex, a cut frame, an unknown letter: no reply */
    len = pepfap_servo_cmd_frame('Q', NULL, 0, f, sizeof f);
    for (i = 0; i < len; i++)
        (void)pepfap_servo_cmd_feed(&cmd, f[i]);
    assert_int_equal(b.n, 0);
    len = pepfap_servo_cmd_frame('T', t, 3, f, sizeof f);
    for (i = 0; i < len - 3; i++)
        (void)pepfap_servo_cmd_feed(&cmd, f[i]);
    /* ... and a good frame right after the cut one, after 00 00 00 (a longer zero run) */
    (void)pepfap_servo_cmd_feed(&cmd, 0);
    for (i = 0; i < len; i++)
        done += (unsigned long)pepfap_servo_cmd_feed(&cmd, f[i]);
    assert_int_equal(done, 1);
    (void)reply(&b, &type, p);
    assert_int_equal(type, 't');
    /* 1 MB of random bytes and FBA-like data never make a frame */
    done = 0;
    for (k = 0; k < 1000000ul; k++) {
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        done += (unsigned long)pepfap_servo_cmd_feed(&cmd, (uint8_t)(k % 97 < 8 ? 0 : x >> 24));
    }
    assert_int_equal(done, 0);
    assert_int_equal(b.n, 0);
}

/* The golden FBA streams of SPEC.md 9 (start codes, the intra frame of 'sc') fed to the
 * command parser: no frame. */
static void fba_stream_is_not_a_command(void **state)
{
    pepfap_servo_cmd_t cmd;
    pepfap_servo_t s;
    pepfap_servo_channel_t ram[1];
    board_t b;
    static const uint8_t sc[] = {0x00, 0x00, 0x01, 0xBA, 0x7F, 0x00, 0x00, 0x01, 0xBB, 0xB1, 0x90, 0x01,
                                 0x96, 0x00, 0x02, 0xC0, 0x04, 0x92, 0x49, 0x00, 0x78, 0x89, 0x82, 0x00,
                                 0x00, 0x01, 0xB1};
    size_t i;
    int rep;
    (void)state;
    setup_board(&cmd, &s, ram, &b, &hard1);
    for (rep = 0; rep < 100; rep++)
        for (i = 0; i < sizeof sc; i++)
            assert_int_equal(pepfap_servo_cmd_feed(&cmd, sc[i]), 0);
    assert_int_equal(b.n, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(crc_check_value),
        cmocka_unit_test(layout_by_hand),
        cmocka_unit_test(damaged_record_falls_back),
        cmocka_unit_test(records_never_widen),
        cmocka_unit_test(calibrated_servo_follows_record_within_hard),
        cmocka_unit_test(frame_bytes_by_hand),
        cmocka_unit_test(try_within_hard_limits_only),
        cmocka_unit_test(try_times_out),
        cmocka_unit_test(write_store_read_defaults),
        cmocka_unit_test(bad_frames_are_dropped),
        cmocka_unit_test(fba_stream_is_not_a_command),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
