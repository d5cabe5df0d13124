/* SPDX-License-Identifier: Zlib */
/*
 * pepfap — FAP frames to servo pulse widths, with limits, slew-rate limits and a relax state.
 * Allocation-free, no floating point. Include pepfap.h, not this.
 *
 * A servo map is const data (it can live in flash): one pepfap_servo_channel_t per actuator and a
 * pepfap_servo_map_t that lists them. The caller owns a pepfap_servo_t with the moving state and
 * calls pepfap_servo_update() once per frame period:
 *
 *   drive   d = sum over the terms of round(FAP value * weight / 16384)   (FAP units; an unmasked
 *               FAP counts as 0, as Xface plays a .fap file; values are saturated at +-2^20 first)
 *   offset  o = round(d * gain_q16 / 65536) microseconds, saturated at +-PEPFAP_SERVO_SPAN_US
 *   target  t = neutral_us + o            (direction -1: neutral_us - o)
 *   clamp   t into [min_us, max_us]       (PEPFAP_CLAMPED is returned; the clamped value is used)
 *   slew    pulse moves toward t by at most slew_us per frame (slew_us == 0: no limit)
 *
 * Relax: every call with frame == NULL is a frame period without a valid frame (lost, corrupted,
 * not arrived). Such a call never moves toward a new target: the first relax_after - 1 of them
 * in a row hold the position, and from the relax_after-th on the servos ease to neutral (at
 * most relax_slew_us per frame, and never faster than a channel's own slew_us); one period after
 * every channel reached neutral the outputs are switched off (pulse 0 = no pulses, the servo
 * goes limp). The next valid frame starts from neutral, where the relax left
 * the horns, with the slew limits applying from there. Before the first valid frame the state is
 * OFF with every channel at neutral.
 *
 * PCA9685 (16-channel 12-bit PWM, I2C): helpers that produce the register bytes a firmware sends
 * as I2C write transactions (address, then the bytes; the first byte is the register). 50 Hz with
 * the 25 MHz internal oscillator: PRESCALE = round(25e6 / (4096 * 50)) - 1 = 121; one tick is
 * 20000 us / 4096 = 4.8828 us.
 */
#ifndef PEPFAP_SERVO_H
#define PEPFAP_SERVO_H

#include "pepfap.h"
#include "pepfap_port.h" /* PEPFAP_FLASH */

#ifdef __cplusplus
extern "C" {
#endif

/* Where a map's channel array lives. On AVR const data is copied to RAM at start-up unless it is
 * put in flash, so there the channels MUST be declared PEPFAP_SERVO_FLASH (PROGMEM) and the
 * library reads them with memcpy_P: the limits cannot be overwritten by a stray RAM write, and
 * the 9-channel face costs no RAM. Elsewhere it is empty (const data is in flash already). The
 * pepfap_servo_map_t itself (7 bytes) is ordinary const data; channel names are for hosts (the
 * built-in face has none on AVR: a name would be a pointer to RAM). Defined by the port header
 * (pepfap_port.h, PEPFAP_FLASH): a target's PEPFAP_PORT_CONFIG changes both together. */
#define PEPFAP_SERVO_FLASH PEPFAP_FLASH

#define PEPFAP_SERVO_MAX_TERMS 3     /* FAPs per actuator */
#define PEPFAP_SERVO_MAX_CHANNELS 16 /* one PCA9685 */
#define PEPFAP_SERVO_SPAN_US 4000    /* |offset| saturates here; wider than any hobby servo */
#define PEPFAP_SERVO_MAX_PULSE_US 3000u /* min/neutral/max must lie in [1, 3000] */

typedef struct {
    uint8_t fap;         /* FAP number 3..68; 0 ends the list (later terms are ignored) */
    pepfap_q14_t weight; /* Q14 weight of this FAP, [-1, +1] */
} pepfap_servo_term_t;

typedef struct {
    const char *name;                               /* "jaw"; for hosts, may be NULL */
    pepfap_servo_term_t term[PEPFAP_SERVO_MAX_TERMS];
    uint16_t neutral_us, min_us, max_us;            /* min_us <= neutral_us <= max_us */
    int8_t direction;                               /* +1 or -1 (mirrored mounting) */
    uint32_t gain_q16;                              /* microseconds per FAP unit, Q16, <= 2^24 */
    uint16_t slew_us;                               /* largest change per frame; 0 = unlimited */
} pepfap_servo_channel_t;

typedef struct {
    const pepfap_servo_channel_t *channel; /* count entries, PEPFAP_SERVO_FLASH */
    uint8_t count;                         /* 1..PEPFAP_SERVO_MAX_CHANNELS */
    uint16_t relax_after;                  /* the Nth frame period in a row without a valid frame
                                              is the first relaxing one; >= 1 */
    uint16_t relax_slew_us;                /* step toward neutral per frame while relaxing, >= 1 */
} pepfap_servo_map_t;

typedef enum {
    PEPFAP_SERVO_OFF = 0,      /* no pulses; horns rest at neutral */
    PEPFAP_SERVO_ACTIVE = 1,   /* following valid frames (or holding through a short gap) */
    PEPFAP_SERVO_RELAXING = 2  /* easing to neutral after relax_after missing frames */
} pepfap_servo_state_t;

typedef struct {
    const pepfap_servo_map_t *map;
    uint16_t pulse_us[PEPFAP_SERVO_MAX_CHANNELS]; /* position commanded (kept while OFF) */
    uint16_t missed;                              /* frame periods since the last valid frame */
    uint8_t state;                                /* pepfap_servo_state_t */
    /* NULL: map is a const map (channels in PEPFAP_SERVO_FLASH). Else (pepfap_servo_init_cal())
     * map's channels are a calibrated copy in RAM and hard the compiled-in channels (flash, count
     * entries) whose min_us/max_us clamp every target again: the HARD limits. */
    const pepfap_servo_channel_t *hard;
} pepfap_servo_t;

/* Checks the map (PEPFAP_ERR_ARG if a channel breaks the rules above) and starts OFF at neutral. */
PEPFAP_CHECK pepfap_err_t pepfap_servo_init(pepfap_servo_t *servo, const pepfap_servo_map_t *map);

/* As pepfap_servo_init() for a calibrated map (pepfap_servo_cal_apply()): map's channels are in
 * RAM, hard is the const map they came from; a channel wider than hard's limits is
 * PEPFAP_ERR_ARG. */
PEPFAP_CHECK pepfap_err_t pepfap_servo_init_cal(pepfap_servo_t *servo, const pepfap_servo_map_t *map,
                                                const pepfap_servo_map_t *hard);

/* One frame period. frame == NULL: no valid frame in this period. Returns PEPFAP_OK, or
 * PEPFAP_CLAMPED when a channel's target lay outside [min_us, max_us]. */
PEPFAP_CHECK pepfap_err_t pepfap_servo_update(pepfap_servo_t *servo, const pepfap_fap_frame_t *frame);

/* Pulse width to send on channel ch: 0 when the outputs are off or ch is out of range. */
uint16_t pepfap_servo_pulse(const pepfap_servo_t *servo, unsigned ch);

/* The unlimited, unclamped-by-slew target of one channel for a frame (clamped to min/max);
 * *clamped (may be NULL) is set to 1 if the clamp acted. channel is stored like a map's channels
 * (PEPFAP_SERVO_FLASH: in flash on AVR). For tools and tests. */
uint16_t pepfap_servo_target(const pepfap_servo_channel_t *channel, const pepfap_fap_frame_t *frame,
                             int *clamped);

/* The example hobby face: 9 servos on PCA9685 channels 0..8, in this order: jaw, left brow,
 * right brow, left upper lid, right upper lid, eye yaw, eye pitch, left mouth corner, right mouth
 * corner. 25 fps: relax_after 25 (the easing starts 1 s after the last valid frame), at
 * relax_slew_us 10 per frame. */
#define PEPFAP_SERVO_FACE_CHANNELS 9
extern const pepfap_servo_map_t pepfap_servo_hobby_face;

/* ---- calibration record (src/servo_cal.c) -----------------------------------------------------
 * Per channel: neutral, min, max, direction, trim, fixed on the board without reflashing. A record
 * can only NARROW a channel: hard min_us <= min <= neutral + trim <= max <= hard max_us, else it is
 * refused. Applied, a channel keeps its terms, gain and slew from the const map and gets
 * neutral_us = neutral + trim, min_us, max_us and direction from the record.
 *
 * Byte layout (PEPFAP_SERVO_CAL_BYTES(n) bytes, every multi-byte field little-endian, read and
 * written byte by byte, so the same on every ISA):
 *   0  'P' (0x50)   1  'C' (0x43)   2  version 1   3  n (channels, 1..16)
 *   4 + 9k:  neutral u16, min u16, max u16, trim s16 (two's complement), direction s8 (+1 / -1)
 *   4 + 9n:  CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, no final xor) of bytes
 *            0 .. 3 + 9n, high byte first.  CRC of "123456789" = 0x29B1.
 */
#define PEPFAP_SERVO_CAL_VERSION 1u
#define PEPFAP_SERVO_CAL_BYTES(n) (6u + 9u * (unsigned)(n))
/* Channels a record can hold (RAM: 1 + 9 per channel for each record, and the command buffer). A
 * board with fewer servos may build the library and itself with -DPEPFAP_SERVO_CAL_CHANNELS=N
 * (the ATmega328P demo: 9); a map with more channels than this cannot be calibrated. */
#ifndef PEPFAP_SERVO_CAL_CHANNELS
#define PEPFAP_SERVO_CAL_CHANNELS PEPFAP_SERVO_MAX_CHANNELS
#endif
#define PEPFAP_SERVO_CAL_BYTES_MAX PEPFAP_SERVO_CAL_BYTES(PEPFAP_SERVO_CAL_CHANNELS)
#define PEPFAP_SERVO_TRIM_MAX 500 /* |trim_us| */

typedef struct {
    uint16_t neutral_us, min_us, max_us;
    int16_t trim_us;
    int8_t direction;
} pepfap_servo_cal_channel_t;

typedef struct {
    uint8_t count;
    pepfap_servo_cal_channel_t ch[PEPFAP_SERVO_CAL_CHANNELS];
} pepfap_servo_cal_t;

/* CRC-16/CCITT-FALSE of n bytes, continuing from crc (start with 0xFFFF). */
uint16_t pepfap_servo_cal_crc16(uint16_t crc, const uint8_t *data, size_t n);

/* The record of the compiled-in map (trim 0). */
PEPFAP_CHECK pepfap_err_t pepfap_servo_cal_defaults(pepfap_servo_cal_t *cal, const pepfap_servo_map_t *hard);

/* Checks cal against the hard map (channel count equal, every rule above). PEPFAP_OK or
 * PEPFAP_ERR_ARG. hard is a const map (hard->hard == NULL). */
PEPFAP_CHECK pepfap_err_t pepfap_servo_cal_check(const pepfap_servo_cal_t *cal, const pepfap_servo_map_t *hard);

/* Writes the record's bytes; returns PEPFAP_SERVO_CAL_BYTES(cal->count), or 0 if size is too small
 * or count is out of 1..PEPFAP_SERVO_CAL_CHANNELS. */
size_t pepfap_servo_cal_write(const pepfap_servo_cal_t *cal, uint8_t *buf, size_t size);

/* Reads a record: PEPFAP_ERR_SYNTAX (magic, version, count, length), PEPFAP_ERR_INTEGRITY (CRC),
 * PEPFAP_ERR_ARG (a field breaks the rules against hard, which may be NULL to skip that check).
 * *cal is written only on PEPFAP_OK. */
PEPFAP_CHECK pepfap_err_t pepfap_servo_cal_read(pepfap_servo_cal_t *cal, const uint8_t *buf, size_t len,
                                                const pepfap_servo_map_t *hard);

/* Fills ram[0 .. hard->count-1] from the hard map and the record and *out as the map to give
 * pepfap_servo_init_cal() with hard (out->channel = ram). cal NULL: the defaults.
 * The record is checked first (PEPFAP_ERR_ARG: nothing written). An out already used by a
 * running servo may be re-applied in place: the next update moves, slew-limited, from where
 * the horns are. */
PEPFAP_CHECK pepfap_err_t pepfap_servo_cal_apply(const pepfap_servo_cal_t *cal, const pepfap_servo_map_t *hard,
                                                 pepfap_servo_channel_t *ram, pepfap_servo_map_t *out);

/* Boot: reads the stored bytes (NULL / damaged / refused: the compiled-in defaults) into *cal and
 * applies it as pepfap_servo_cal_apply(). Returns PEPFAP_OK when the stored record was used,
 * PEPFAP_CLAMPED when the defaults were (outputs valid either way), an error for bad arguments. */
PEPFAP_CHECK pepfap_err_t pepfap_servo_cal_boot(pepfap_servo_cal_t *cal, const uint8_t *stored, size_t len,
                                                const pepfap_servo_map_t *hard, pepfap_servo_channel_t *ram,
                                                pepfap_servo_map_t *out);

/* ---- calibration commands on the stream's UART (src/servo_cmd.c) -------------------------------
 * A frame, in both directions (host -> board commands, board -> host replies):
 *   00 00 01 B2  'p' 'c'  TYPE  HEX...  CRC  '\n'
 * 00 00 01 B2 is MPEG-4's user_data_start_code, which the FBA encoder never writes (it writes BA,
 * BB, B1); TYPE is one ASCII letter; HEX the payload bytes as upper-case hex pairs; CRC four hex
 * digits: CRC-16/CCITT-FALSE of TYPE and the payload bytes. Nothing after the start code is a 00
 * byte, so a frame cannot contain or cut a start code (see examples/serial_demo/README.md).
 * Commands (replies: the lower-case letter, first payload byte the status, an int8 pepfap_err_t):
 *   'R'                read the working record     -> 'r' status, record bytes
 *   'T' ch, us u16le   try: channel ch moves to us, slew-limited, within the HARD limits only
 *                      (outside them: refused, PEPFAP_ERR_ARG, nothing moves) -> 't' status, ch, us
 *   'P'                positions                   -> 'p' status, count, pulse u16le per channel
 *   'W' record bytes   the working record (checked, applied at once) -> 'w' status
 *   'S'                store the working record (EEPROM / flash page) -> 's' status
 *   'D'                defaults: working record = compiled-in, stored record erased -> 'd' status
 *   'X'                end of trying: the stream drives the servos again -> 'x' status
 * A frame with a bad CRC, an unknown letter or a bad length is dropped without a reply. Trying
 * ends by itself PEPFAP_SERVO_CMD_TIMEOUT frame periods after the last command. */
#define PEPFAP_SERVO_CMD_PAYLOAD_MAX (PEPFAP_SERVO_CAL_BYTES_MAX + 2u) /* + the frame CRC */
#define PEPFAP_SERVO_CMD_TIMEOUT 250u /* 10 s at 25 fps */
#define PEPFAP_SERVO_CMD_NONE 0xFFu

typedef struct {
    pepfap_servo_t *servo;
    const pepfap_servo_map_t *hard;
    pepfap_servo_channel_t *ram;     /* hard->count entries */
    pepfap_servo_map_t map;          /* the applied map; servo->map points here */
    pepfap_servo_cal_t cal;          /* the working record */
    void *ctx;
    int (*write)(void *ctx, const uint8_t *data, size_t len); /* replies; 0 = ok */
    /* Stores len record bytes (data NULL: erase the stored record); 0 = ok. May be NULL. */
    int (*store)(void *ctx, const uint8_t *data, size_t len);
    uint16_t try_us, idle;
    uint8_t try_ch;                  /* PEPFAP_SERVO_CMD_NONE: the stream drives the servos */
    uint8_t st, n, hexhi;            /* parser state */
    uint8_t type;
    uint8_t buf[PEPFAP_SERVO_CMD_PAYLOAD_MAX];
} pepfap_servo_cmd_t;

/* Boot: the stored record (or the defaults, see pepfap_servo_cal_boot()) applied, the servo
 * initialised on it. cmd->write, store, ctx must be set before or after (used by feed only).
 * Returns as pepfap_servo_cal_boot(). */
PEPFAP_CHECK pepfap_err_t pepfap_servo_cmd_init(pepfap_servo_cmd_t *cmd, pepfap_servo_t *servo,
                                                const pepfap_servo_map_t *hard, pepfap_servo_channel_t *ram,
                                                const uint8_t *stored, size_t len);

/* One received byte. Returns 1 if the byte completed a command frame (handled, replied), else 0.
 * Same as pepfap_servo_cmd_parse() then pepfap_servo_cmd_handle(). */
int pepfap_servo_cmd_feed(pepfap_servo_cmd_t *cmd, uint8_t byte);

/* The two halves, for a UART receive interrupt: parse() only collects bytes (cheap, no reply)
 * and returns 1 when a complete frame with a good CRC waits; until handle() has run (in the
 * main loop, between stream frames, where the reply may go out) further bytes are ignored.
 * handle() returns 1 if it handled a waiting frame. */
int pepfap_servo_cmd_parse(pepfap_servo_cmd_t *cmd, uint8_t byte);
int pepfap_servo_cmd_handle(pepfap_servo_cmd_t *cmd);

/* One frame period. While a channel is being tried: moves it toward the try value (at most its
 * slew_us, or relax_slew_us for an unlimited channel, within the hard limits), holds the others,
 * and returns 1: the firmware must not give this period's stream frame to the servo. Else 0. */
int pepfap_servo_cmd_tick(pepfap_servo_cmd_t *cmd);

/* Builds a frame (host side and tests): TYPE and payload -> buf. Returns the length, or 0 if
 * size is too small (needs 4 + 2 + 1 + 2 * len + 4 + 1 bytes). */
size_t pepfap_servo_cmd_frame(uint8_t type, const uint8_t *payload, size_t len, uint8_t *buf, size_t size);

/* ---- PCA9685 ---------------------------------------------------------------------------------- */
#define PEPFAP_PCA9685_ADDR 0x40u     /* 7-bit I2C address with A0..A5 low */
#define PEPFAP_PCA9685_MODE1 0x00u
#define PEPFAP_PCA9685_MODE2 0x01u
#define PEPFAP_PCA9685_LED0_ON_L 0x06u /* LEDn_ON_L = 0x06 + 4n, then ON_H, OFF_L, OFF_H */
#define PEPFAP_PCA9685_PRESCALE 0xFEu
#define PEPFAP_PCA9685_PRESCALE_50HZ 121u
#define PEPFAP_PCA9685_INIT_WRITES 5   /* transactions of pepfap_pca9685_init_write() */

/* Pulse width in microseconds to 12-bit OFF ticks at 50 Hz: round(us * 4096 / 20000), at most
 * 4095. */
uint16_t pepfap_pca9685_ticks(uint16_t us);

/* Transaction i (0 .. PEPFAP_PCA9685_INIT_WRITES-1) of the power-up sequence: MODE1 = SLEEP,
 * PRESCALE = 121, MODE2 = OUTDRV, MODE1 = AI|ALLCALL (wake; wait 500 us after this one),
 * MODE1 = RESTART|AI|ALLCALL. Writes 2 bytes (register, value) to buf; returns the byte count, or
 * 0 if i is out of range or size < 2. */
size_t pepfap_pca9685_init_write(unsigned i, uint8_t *buf, size_t size);

/* One auto-increment write that sets channels 0..count-1 from the servo state: register
 * LED0_ON_L, then per channel ON_L ON_H OFF_L OFF_H with ON = 0 and OFF = ticks, or OFF_H =
 * 0x10 (full off) when the pulse is 0. 1 + 4 * count bytes; returns the byte count, or 0 if the
 * buffer is too small. */
size_t pepfap_pca9685_frame_write(const pepfap_servo_t *servo, uint8_t *buf, size_t size);

#ifdef __cplusplus
}
#endif

#endif /* PEPFAP_SERVO_H */
