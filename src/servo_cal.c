/* SPDX-License-Identifier: Zlib */
/* Servo calibration records: the byte layout, the CRC, the check against the compiled-in hard
 * limits, and the calibrated RAM copy of a channel table. Layout and rules in pepfap_servo.h. */
#include <string.h>

#include "pepfap.h"
#include "pepfap_port.h" /* PEPFAP_RD_OBJ */

/* A channel from the map's storage (PEPFAP_SERVO_FLASH) into RAM. */
static void read_hard(pepfap_servo_channel_t *dst, const pepfap_servo_map_t *hard, unsigned c)
{
    PEPFAP_RD_OBJ(dst, &hard->channel[c]);
}

uint16_t pepfap_servo_cal_crc16(uint16_t crc, const uint8_t *data, size_t n)
{
    size_t i;
    unsigned b;
    for (i = 0; i < n; i++) {
        crc = (uint16_t)(crc ^ ((uint16_t)data[i] << 8));
        for (b = 0; b < 8u; b++)
            crc = (uint16_t)((crc & 0x8000u) ? (uint16_t)(crc << 1) ^ 0x1021u : (uint16_t)(crc << 1));
    }
    return crc;
}

static int hard_ok(const pepfap_servo_map_t *hard)
{
    return hard && hard->channel && hard->count >= 1u && hard->count <= PEPFAP_SERVO_CAL_CHANNELS;
}

pepfap_err_t pepfap_servo_cal_defaults(pepfap_servo_cal_t *cal, const pepfap_servo_map_t *hard)
{
    unsigned c;
    if (!cal || !hard || !hard->channel)
        return PEPFAP_ERR_NULL;
    if (!hard_ok(hard))
        return PEPFAP_ERR_ARG;
    memset(cal, 0, sizeof *cal);
    cal->count = hard->count;
    for (c = 0; c < hard->count; c++) {
        pepfap_servo_channel_t h;
        read_hard(&h, hard, c);
        cal->ch[c].neutral_us = h.neutral_us;
        cal->ch[c].min_us = h.min_us;
        cal->ch[c].max_us = h.max_us;
        cal->ch[c].trim_us = 0;
        cal->ch[c].direction = h.direction;
    }
    return PEPFAP_OK;
}

pepfap_err_t pepfap_servo_cal_check(const pepfap_servo_cal_t *cal, const pepfap_servo_map_t *hard)
{
    unsigned c;
    if (!cal || !hard || !hard->channel)
        return PEPFAP_ERR_NULL;
    if (!hard_ok(hard) || cal->count != hard->count)
        return PEPFAP_ERR_ARG;
    for (c = 0; c < cal->count; c++) {
        const pepfap_servo_cal_channel_t *k = &cal->ch[c];
        pepfap_servo_channel_t h;
        int32_t n = (int32_t)k->neutral_us + k->trim_us;
        read_hard(&h, hard, c);
        if (k->trim_us > PEPFAP_SERVO_TRIM_MAX || k->trim_us < -PEPFAP_SERVO_TRIM_MAX)
            return PEPFAP_ERR_ARG;
        if (k->direction != 1 && k->direction != -1)
            return PEPFAP_ERR_ARG;
        if (k->min_us < h.min_us || k->max_us > h.max_us || k->min_us > k->max_us)
            return PEPFAP_ERR_ARG;
        if (n < (int32_t)k->min_us || n > (int32_t)k->max_us)
            return PEPFAP_ERR_ARG;
    }
    return PEPFAP_OK;
}

static void put16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)(v & 0xFFu);
    p[1] = (uint8_t)(v >> 8);
}

static uint16_t get16(const uint8_t *p) { return (uint16_t)(p[0] | ((uint16_t)p[1] << 8)); }

size_t pepfap_servo_cal_write(const pepfap_servo_cal_t *cal, uint8_t *buf, size_t size)
{
    size_t need, k = 4;
    unsigned c;
    uint16_t crc;
    if (!cal || !buf || cal->count < 1u || cal->count > PEPFAP_SERVO_CAL_CHANNELS)
        return 0;
    need = PEPFAP_SERVO_CAL_BYTES(cal->count);
    if (size < need)
        return 0;
    buf[0] = 'P';
    buf[1] = 'C';
    buf[2] = PEPFAP_SERVO_CAL_VERSION;
    buf[3] = cal->count;
    for (c = 0; c < cal->count; c++) {
        const pepfap_servo_cal_channel_t *ch = &cal->ch[c];
        put16(buf + k, ch->neutral_us);
        put16(buf + k + 2, ch->min_us);
        put16(buf + k + 4, ch->max_us);
        put16(buf + k + 6, (uint16_t)ch->trim_us); /* two's complement, defined for int16 -> uint16 */
        buf[k + 8] = (uint8_t)ch->direction;
        k += 9;
    }
    crc = pepfap_servo_cal_crc16(0xFFFFu, buf, k);
    buf[k] = (uint8_t)(crc >> 8);
    buf[k + 1] = (uint8_t)(crc & 0xFFu);
    return need;
}

static int16_t as_s16(uint16_t u) { return u >= 0x8000u ? (int16_t)((int32_t)u - 65536L) : (int16_t)u; }

pepfap_err_t pepfap_servo_cal_read(pepfap_servo_cal_t *cal, const uint8_t *buf, size_t len,
                                   const pepfap_servo_map_t *hard)
{
    pepfap_servo_cal_t tmp;
    size_t k = 4;
    unsigned c;
    uint16_t crc;
    if (!cal || !buf)
        return PEPFAP_ERR_NULL;
    if (len < PEPFAP_SERVO_CAL_BYTES(1) || buf[0] != 'P' || buf[1] != 'C' ||
        buf[2] != PEPFAP_SERVO_CAL_VERSION || buf[3] < 1u || buf[3] > PEPFAP_SERVO_CAL_CHANNELS ||
        len < PEPFAP_SERVO_CAL_BYTES(buf[3]))
        return PEPFAP_ERR_SYNTAX;
    memset(&tmp, 0, sizeof tmp);
    tmp.count = buf[3];
    crc = pepfap_servo_cal_crc16(0xFFFFu, buf, 4u + 9u * (size_t)tmp.count);
    if (buf[4u + 9u * (size_t)tmp.count] != (uint8_t)(crc >> 8) ||
        buf[5u + 9u * (size_t)tmp.count] != (uint8_t)(crc & 0xFFu))
        return PEPFAP_ERR_INTEGRITY;
    for (c = 0; c < tmp.count; c++) {
        pepfap_servo_cal_channel_t *ch = &tmp.ch[c];
        ch->neutral_us = get16(buf + k);
        ch->min_us = get16(buf + k + 2);
        ch->max_us = get16(buf + k + 4);
        ch->trim_us = as_s16(get16(buf + k + 6));
        ch->direction = (int8_t)(buf[k + 8] == 0xFFu ? -1 : (buf[k + 8] == 1u ? 1 : 0));
        k += 9;
    }
    if (hard && pepfap_servo_cal_check(&tmp, hard) != PEPFAP_OK)
        return PEPFAP_ERR_ARG;
    *cal = tmp;
    return PEPFAP_OK;
}

/* The record applied; cal already checked. */
static void apply_checked(const pepfap_servo_cal_t *cal, const pepfap_servo_map_t *hard,
                          pepfap_servo_channel_t *ram, pepfap_servo_map_t *out)
{
    unsigned c;
    for (c = 0; c < hard->count; c++) {
        pepfap_servo_channel_t ch;
        const pepfap_servo_cal_channel_t *k = &cal->ch[c];
        read_hard(&ch, hard, c);
        ch.neutral_us = (uint16_t)((int32_t)k->neutral_us + k->trim_us);
        ch.min_us = k->min_us;
        ch.max_us = k->max_us;
        ch.direction = k->direction;
        ram[c] = ch;
    }
    out->channel = ram;
    out->count = hard->count;
    out->relax_after = hard->relax_after;
    out->relax_slew_us = hard->relax_slew_us;
}

/* The defaults applied (a record on the stack only on this path: small boards). */
static pepfap_err_t apply_defaults(const pepfap_servo_map_t *hard, pepfap_servo_channel_t *ram,
                                   pepfap_servo_map_t *out)
{
    pepfap_servo_cal_t def;
    pepfap_err_t e = pepfap_servo_cal_defaults(&def, hard);
    if (e != PEPFAP_OK)
        return e;
    if (pepfap_servo_cal_check(&def, hard) != PEPFAP_OK)
        return PEPFAP_ERR_ARG;
    apply_checked(&def, hard, ram, out);
    return PEPFAP_OK;
}

pepfap_err_t pepfap_servo_cal_apply(const pepfap_servo_cal_t *cal, const pepfap_servo_map_t *hard,
                                    pepfap_servo_channel_t *ram, pepfap_servo_map_t *out)
{
    if (!hard || !hard->channel || !ram || !out)
        return PEPFAP_ERR_NULL;
    if (!cal)
        return apply_defaults(hard, ram, out);
    if (pepfap_servo_cal_check(cal, hard) != PEPFAP_OK)
        return PEPFAP_ERR_ARG;
    apply_checked(cal, hard, ram, out);
    return PEPFAP_OK;
}

pepfap_err_t pepfap_servo_cal_boot(pepfap_servo_cal_t *cal, const uint8_t *stored, size_t len,
                                   const pepfap_servo_map_t *hard, pepfap_servo_channel_t *ram,
                                   pepfap_servo_map_t *out)
{
    pepfap_err_t e;
    if (!cal || !hard || !hard->channel || !ram || !out)
        return PEPFAP_ERR_NULL;
    if (stored && pepfap_servo_cal_read(cal, stored, len, hard) == PEPFAP_OK &&
        pepfap_servo_cal_apply(cal, hard, ram, out) == PEPFAP_OK)
        return PEPFAP_OK;
    e = pepfap_servo_cal_defaults(cal, hard);
    if (e != PEPFAP_OK)
        return e;
    e = pepfap_servo_cal_apply(cal, hard, ram, out);
    return e != PEPFAP_OK ? e : PEPFAP_CLAMPED;
}
