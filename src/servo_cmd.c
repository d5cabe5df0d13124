/* SPDX-License-Identifier: Zlib */
/* The calibration command protocol on the stream's UART: frame parser, command handler, reply
 * frames, the try motion. Frame format and commands in pepfap_servo.h. */
#include <string.h>

#include "pepfap.h"
#include "pepfap_port.h" /* PEPFAP_RD_OBJ */

#define PREFIX_LEN 6u /* 00 00 01 B2 'p' 'c' */
static const uint8_t prefix[PREFIX_LEN] = {0x00u, 0x00u, 0x01u, 0xB2u, 'p', 'c'};
/* parser states: 0..PREFIX_LEN-1 matching the prefix, then: */
#define ST_TYPE PREFIX_LEN
#define ST_BODY (PREFIX_LEN + 1u)
#define ST_DONE 0xFEu /* a complete frame in buf */

static uint8_t hex_digit(unsigned v) { return (uint8_t)(v < 10u ? '0' + v : 'A' + (v - 10u)); }

static int hex_value(uint8_t c)
{
    if (c >= '0' && c <= '9')
        return c - '0';
    if (c >= 'A' && c <= 'F')
        return c - 'A' + 10;
    return -1;
}

static int is_type(uint8_t c) { return c >= 'A' && c <= 'z' && (c <= 'Z' || c >= 'a'); }

size_t pepfap_servo_cmd_frame(uint8_t type, const uint8_t *payload, size_t len, uint8_t *buf, size_t size)
{
    size_t k = 0, i;
    uint16_t crc;
    if (!buf || (len && !payload) || !is_type(type) || size < PREFIX_LEN + 2u * len + 6u)
        return 0;
    for (i = 0; i < PREFIX_LEN; i++)
        buf[k++] = prefix[i];
    buf[k++] = type;
    crc = pepfap_servo_cal_crc16(0xFFFFu, &type, 1);
    crc = pepfap_servo_cal_crc16(crc, payload, len);
    for (i = 0; i < len; i++) {
        buf[k++] = hex_digit(payload[i] >> 4);
        buf[k++] = hex_digit(payload[i] & 0xFu);
    }
    buf[k++] = hex_digit((unsigned)(crc >> 12) & 0xFu);
    buf[k++] = hex_digit((unsigned)(crc >> 8) & 0xFu);
    buf[k++] = hex_digit((unsigned)(crc >> 4) & 0xFu);
    buf[k++] = hex_digit((unsigned)crc & 0xFu);
    buf[k++] = '\n';
    return k;
}

/* A reply sent piece by piece (no frame buffer: the board has little RAM). */
typedef struct {
    pepfap_servo_cmd_t *cmd;
    uint16_t crc;
} reply_t;

static void out_bytes(reply_t *r, const uint8_t *d, size_t n)
{
    if (r->cmd->write)
        (void)r->cmd->write(r->cmd->ctx, d, n);
}

static void reply_begin(reply_t *r, pepfap_servo_cmd_t *cmd, uint8_t type, pepfap_err_t status)
{
    uint8_t t = (uint8_t)(type | 0x20u), s = (uint8_t)(int8_t)status;
    r->cmd = cmd;
    out_bytes(r, prefix, PREFIX_LEN);
    out_bytes(r, &t, 1);
    r->crc = pepfap_servo_cal_crc16(0xFFFFu, &t, 1);
    {
        uint8_t h[2];
        h[0] = hex_digit(s >> 4);
        h[1] = hex_digit(s & 0xFu);
        r->crc = pepfap_servo_cal_crc16(r->crc, &s, 1);
        out_bytes(r, h, 2);
    }
}

static void reply_put(reply_t *r, const uint8_t *d, size_t n)
{
    size_t i;
    r->crc = pepfap_servo_cal_crc16(r->crc, d, n);
    for (i = 0; i < n; i++) {
        uint8_t h[2];
        h[0] = hex_digit(d[i] >> 4);
        h[1] = hex_digit(d[i] & 0xFu);
        out_bytes(r, h, 2);
    }
}

static void reply_end(reply_t *r)
{
    uint8_t h[5];
    h[0] = hex_digit((unsigned)(r->crc >> 12) & 0xFu);
    h[1] = hex_digit((unsigned)(r->crc >> 8) & 0xFu);
    h[2] = hex_digit((unsigned)(r->crc >> 4) & 0xFu);
    h[3] = hex_digit((unsigned)r->crc & 0xFu);
    h[4] = '\n';
    out_bytes(r, h, 5);
}

static void reply_status(pepfap_servo_cmd_t *cmd, uint8_t type, pepfap_err_t status)
{
    reply_t r;
    reply_begin(&r, cmd, type, status);
    reply_end(&r);
}

/* The hard channel c (PEPFAP_SERVO_FLASH) into RAM. */
static void hard_channel(pepfap_servo_channel_t *dst, const pepfap_servo_map_t *hard, unsigned c)
{
    PEPFAP_RD_OBJ(dst, &hard->channel[c]);
}

pepfap_err_t pepfap_servo_cmd_init(pepfap_servo_cmd_t *cmd, pepfap_servo_t *servo, const pepfap_servo_map_t *hard,
                                   pepfap_servo_channel_t *ram, const uint8_t *stored, size_t len)
{
    pepfap_err_t e, b;
    if (!cmd || !servo || !hard || !ram)
        return PEPFAP_ERR_NULL;
    cmd->servo = servo;
    cmd->hard = hard;
    cmd->ram = ram;
    cmd->try_ch = PEPFAP_SERVO_CMD_NONE;
    cmd->try_us = 0;
    cmd->idle = 0;
    cmd->st = 0;
    cmd->n = 0;
    b = pepfap_servo_cal_boot(&cmd->cal, stored, len, hard, ram, &cmd->map);
    if (b < 0)
        return b;
    e = pepfap_servo_init_cal(servo, &cmd->map, hard);
    return e != PEPFAP_OK ? e : b;
}

/* One command per function, so that only the running one's locals are on the stack. */
static void cmd_read(pepfap_servo_cmd_t *cmd, uint8_t type)
{
    reply_t r;
    uint8_t b[PEPFAP_SERVO_CAL_BYTES_MAX];
    size_t len = pepfap_servo_cal_write(&cmd->cal, b, sizeof b);
    reply_begin(&r, cmd, type, len ? PEPFAP_OK : PEPFAP_ERR_STATE);
    reply_put(&r, b, len);
    reply_end(&r);
}

static void cmd_positions(pepfap_servo_cmd_t *cmd, uint8_t type)
{
    reply_t r;
    uint8_t b[2];
    unsigned c;
    reply_begin(&r, cmd, type, PEPFAP_OK);
    b[0] = cmd->hard->count;
    reply_put(&r, b, 1);
    for (c = 0; c < cmd->hard->count; c++) {
        uint16_t us = cmd->servo->pulse_us[c];
        b[0] = (uint8_t)(us & 0xFFu);
        b[1] = (uint8_t)(us >> 8);
        reply_put(&r, b, 2);
    }
    reply_end(&r);
}

static void cmd_try(pepfap_servo_cmd_t *cmd, uint8_t type, const uint8_t *p)
{
    reply_t r;
    pepfap_servo_channel_t h;
    uint16_t us = (uint16_t)(p[1] | ((uint16_t)p[2] << 8));
    pepfap_err_t e = PEPFAP_OK;
    if (p[0] >= cmd->hard->count)
        e = PEPFAP_ERR_ARG;
    else {
        hard_channel(&h, cmd->hard, p[0]);
        if (us < h.min_us || us > h.max_us)
            e = PEPFAP_ERR_ARG; /* outside the compiled-in limits: refused, nothing moves */
    }
    if (e == PEPFAP_OK) {
        cmd->try_ch = p[0];
        cmd->try_us = us;
    }
    reply_begin(&r, cmd, type, e);
    reply_put(&r, p, 3);
    reply_end(&r);
}

static void cmd_write(pepfap_servo_cmd_t *cmd, uint8_t type, const uint8_t *p, size_t n)
{
    pepfap_servo_cal_t cal;
    pepfap_err_t e = pepfap_servo_cal_read(&cal, p, n, cmd->hard);
    if (e == PEPFAP_OK && n != PEPFAP_SERVO_CAL_BYTES(cal.count))
        e = PEPFAP_ERR_SYNTAX;
    if (e == PEPFAP_OK)
        e = pepfap_servo_cal_apply(&cal, cmd->hard, cmd->ram, &cmd->map);
    if (e == PEPFAP_OK)
        cmd->cal = cal;
    reply_status(cmd, type, e);
}

static void cmd_store(pepfap_servo_cmd_t *cmd, uint8_t type)
{
    uint8_t b[PEPFAP_SERVO_CAL_BYTES_MAX];
    size_t len = pepfap_servo_cal_write(&cmd->cal, b, sizeof b);
    pepfap_err_t e = !cmd->store ? PEPFAP_ERR_STATE
                                 : (len && cmd->store(cmd->ctx, b, len) == 0 ? PEPFAP_OK : PEPFAP_ERR_STATE);
    reply_status(cmd, type, e);
}

static void cmd_defaults(pepfap_servo_cmd_t *cmd, uint8_t type)
{
    pepfap_err_t e = pepfap_servo_cal_defaults(&cmd->cal, cmd->hard);
    if (e == PEPFAP_OK)
        e = pepfap_servo_cal_apply(&cmd->cal, cmd->hard, cmd->ram, &cmd->map);
    if (e == PEPFAP_OK && cmd->store && cmd->store(cmd->ctx, NULL, 0) != 0)
        e = PEPFAP_ERR_STATE;
    reply_status(cmd, type, e);
}

static void handle(pepfap_servo_cmd_t *cmd, uint8_t type, const uint8_t *p, size_t n)
{
    if (type == 'T') {
        if (n == 3u)
            cmd_try(cmd, type, p);
        return;
    }
    if (type == 'W') {
        cmd_write(cmd, type, p, n);
        return;
    }
    if (n != 0u)
        return; /* the others take no payload */
    switch (type) {
    case 'R':
        cmd_read(cmd, type);
        break;
    case 'P':
        cmd_positions(cmd, type);
        break;
    case 'S':
        cmd_store(cmd, type);
        break;
    case 'D':
        cmd_defaults(cmd, type);
        break;
    case 'X':
        cmd->try_ch = PEPFAP_SERVO_CMD_NONE;
        reply_status(cmd, type, PEPFAP_OK);
        break;
    default:
        break; /* unknown: dropped */
    }
}

int pepfap_servo_cmd_parse(pepfap_servo_cmd_t *cmd, uint8_t byte)
{
    int v;
    if (!cmd || cmd->st == ST_DONE) /* a frame waits for pepfap_servo_cmd_handle() */
        return 0;
    if (cmd->st < PREFIX_LEN) {
        if (byte == prefix[cmd->st])
            cmd->st++;
        else if (byte == 0x00u) /* 00 00 00 01: the prefix may start one byte later */
            cmd->st = cmd->st == 2u ? 2u : 1u;
        else
            cmd->st = 0;
        return 0;
    }
    if (cmd->st == ST_TYPE) {
        if (!is_type(byte)) {
            cmd->st = byte == 0x00u ? 1u : 0u;
            return 0;
        }
        cmd->type = byte;
        cmd->n = 0;
        cmd->hexhi = 0xFFu;
        cmd->st = ST_BODY;
        return 0;
    }
    if (byte == '\n') {
        uint16_t crc, got;
        cmd->st = 0;
        if (cmd->hexhi != 0xFFu || cmd->n < 2u)
            return 0;
        crc = pepfap_servo_cal_crc16(0xFFFFu, &cmd->type, 1);
        crc = pepfap_servo_cal_crc16(crc, cmd->buf, (size_t)cmd->n - 2u);
        got = (uint16_t)(((uint16_t)cmd->buf[cmd->n - 2u] << 8) | cmd->buf[cmd->n - 1u]);
        if (crc != got)
            return 0;
        cmd->st = ST_DONE;
        return 1;
    }
    v = hex_value(byte);
    if (v < 0 || (cmd->hexhi == 0xFFu && cmd->n >= sizeof cmd->buf)) {
        cmd->st = byte == 0x00u ? 1u : 0u; /* not a frame (or too long): look for the next one */
        return 0;
    }
    if (cmd->hexhi == 0xFFu)
        cmd->hexhi = (uint8_t)v;
    else {
        cmd->buf[cmd->n++] = (uint8_t)(((unsigned)cmd->hexhi << 4) | (unsigned)v);
        cmd->hexhi = 0xFFu;
    }
    return 0;
}

int pepfap_servo_cmd_handle(pepfap_servo_cmd_t *cmd)
{
    if (!cmd || !cmd->hard || cmd->st != ST_DONE)
        return 0;
    cmd->idle = 0;
    handle(cmd, cmd->type, cmd->buf, (size_t)cmd->n - 2u);
    cmd->st = 0;
    return 1;
}

int pepfap_servo_cmd_feed(pepfap_servo_cmd_t *cmd, uint8_t byte)
{
    return pepfap_servo_cmd_parse(cmd, byte) ? pepfap_servo_cmd_handle(cmd) : 0;
}

int pepfap_servo_cmd_tick(pepfap_servo_cmd_t *cmd)
{
    pepfap_servo_t *s;
    pepfap_servo_channel_t h;
    uint16_t step, t, *pos;
    unsigned c;
    if (!cmd || !cmd->servo || cmd->try_ch == PEPFAP_SERVO_CMD_NONE)
        return 0;
    if (++cmd->idle >= PEPFAP_SERVO_CMD_TIMEOUT) {
        cmd->try_ch = PEPFAP_SERVO_CMD_NONE; /* the host went away: back to the stream */
        return 0;
    }
    s = cmd->servo;
    c = cmd->try_ch;
    hard_channel(&h, cmd->hard, c);
    t = cmd->try_us;
    if (t < h.min_us) /* checked when the command came; again here: a RAM word could rot */
        t = h.min_us;
    if (t > h.max_us)
        t = h.max_us;
    step = cmd->ram[c].slew_us ? cmd->ram[c].slew_us : cmd->map.relax_slew_us;
    pos = &s->pulse_us[c];
    if ((*pos < t ? t - *pos : *pos - t) <= step)
        *pos = t;
    else if (*pos < t)
        *pos = (uint16_t)(*pos + step);
    else
        *pos = (uint16_t)(*pos - step);
    s->state = PEPFAP_SERVO_ACTIVE;
    s->missed = 0;
    return 1;
}
