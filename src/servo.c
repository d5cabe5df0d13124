/* SPDX-License-Identifier: Zlib */
/* FAP frames to servo pulse widths: weighted sums, gain, clamping, slew limits, relax; PCA9685
 * register bytes. The formulas are in pepfap_servo.h. */
#include <string.h>

#include "pepfap.h"
#include "pepfap_port.h" /* PEPFAP_FLASH, PEPFAP_RD_U8, PEPFAP_RD_OBJ */
#include "mul16.h"

/* A channel from the map's storage (PEPFAP_SERVO_FLASH) into RAM.
 * AVR with the default port (PROGMEM, LPM): the C it replaces is PEPFAP_RD_OBJ(dst, src), i.e.
 * memcpy_P(dst, src, sizeof *dst). Why: the receiver's servo update reads its 9 channels every
 * frame, and memcpy_P's byte loop plus the call cost about 270 cycles per channel (issue 11,
 * the 328P receiver's worst frame); unrolled, LPM Z+ / ST X+ is 5 cycles per byte. Reads
 * sizeof *dst bytes of flash at src (LPM: the low 64 KB, as memcpy_P), writes them to dst. */
#if defined(__AVR__) && defined(__GNUC__) && !defined(PEPFAP_PORT_CONFIG)
#define SERVO_COPY_ASM 1
#else
#define SERVO_COPY_ASM 0
#endif
#if SERVO_COPY_ASM
/* Out of line: GCC counts the .rept block as a few instructions, so inlined it would pick short
 * branches that the 48 real instructions put out of reach. */
__attribute__((noinline))
#endif
static void read_channel(pepfap_servo_channel_t *dst, const pepfap_servo_channel_t *src)
{
#if SERVO_COPY_ASM
    __asm__ volatile(".rept %[n]\n\t"
                     "lpm __tmp_reg__, Z+\n\t"
                     "st X+, __tmp_reg__\n\t"
                     ".endr"
                     : "+z"(src), "+x"(dst)
                     : [n] "n"(sizeof *dst)
                     : "memory");
#else
    PEPFAP_RD_OBJ(dst, src);
#endif
}

#define FAP_SATURATION 1048576L /* 2^20: above every FAP's coding range (largest 552960) */

static uint32_t magnitude(int32_t v) { return v < 0 ? 0u - (uint32_t)v : (uint32_t)v; }

/* round(v * w / 16384), ties away from zero, with |v| first saturated at 2^20. The product is
 * split so that no intermediate exceeds 2^28: v = hi * 2^14 + lo.
 * Cost (issue 11, the receiver's servo update on AVR): both products have 16-bit operands (hi
 * <= 64, lo < 2^14, |w| <= 2^15), so they are 16 x 16 -> 32-bit multiplies (avr-gcc's
 * __umulhisi3) instead of 32 x 32; the shifts by 14 are a byte move (>> 16) after two single
 * shifts left, since avr-gcc -Os shifts a 32-bit value by 14 in a 14-step loop. */
/* 16 x 16 -> 32 bits. Out of line on avr-gcc: inlined, it widens the operands early and calls
 * the 32 x 32 __mulsi3 instead of __umulhisi3 (about twice the cycles). */
#if defined(__GNUC__) && defined(__AVR__)
__attribute__((noinline))
#endif
static uint32_t mul16(uint16_t a, uint16_t b)
{
    return (uint32_t)a * b;
}

/* round(a * b / 65536) = (a * b + 32768) >> 16, which fits in 16 bits (a * b + 2^15 < 2^32).
 * AVR: the C below, which avr-gcc -Os compiles to a __umulhisi3 call and a 32-bit add and
 * shift (about 60 cycles), as the four 8 x 8 MULs of mul16.h's asm (about 22 cycles with the
 * rounding). Checked bit for bit by the AVR golden vectors (vec_servo) and the receiver's
 * PCA9685 writes (test-receiver). */
#if defined(__GNUC__)
__attribute__((always_inline))
#endif
static inline uint16_t mulhi16_round(uint16_t a, uint16_t b)
{
#if defined(__AVR__) && defined(__GNUC__) && defined(__AVR_HAVE_MUL__)
    return pepfap_mul16_hi_round_avr(a, b);
#else
    return (uint16_t)(((uint32_t)a * b + 32768u) >> 16);
#endif
}

static inline uint32_t shr14(uint32_t x) /* x >> 14 for x < 2^30 */
{
    return (uint32_t)(x << 2) >> 16;
}

#if defined(__GNUC__)
__attribute__((always_inline))
#endif
static inline int32_t fap_times_q14(int32_t v, pepfap_q14_t w)
{
    uint32_t mv = magnitude(v), r;
    uint16_t mw = (uint16_t)(w < 0 ? 0u - (uint16_t)w : (uint16_t)w), hi, lo;
    if (mv > (uint32_t)FAP_SATURATION)
        mv = (uint32_t)FAP_SATURATION;
    /* the weights of whole and half FAPs (most terms of a face map) without a product:
     * (mv * 2^14 + 2^13) >> 14 = mv and (mv * 2^13 + 2^13) >> 14 = (mv + 1) >> 1 */
    if (mw == (uint16_t)PEPFAP_Q14_ONE)
        r = mv;
    else if (mw == (uint16_t)(PEPFAP_Q14_ONE / 2))
        r = (mv + 1u) >> 1;
    else if (mv < 0x10000u && mw < 0x4000u) { /* the usual values: one product; 4 * mw < 2^16
                                                 and (mv * mw + 2^13) >> 14 is
                                                 (mv * 4mw + 2^15) >> 16 exactly */
        r = mulhi16_round((uint16_t)mv, (uint16_t)(mw << 2));
    } else {
        hi = (uint16_t)shr14(mv);
        lo = (uint16_t)(mv & 0x3FFFu);
        r = mul16(hi, mw) + shr14(mul16(lo, mw) + 8192u);
    }
    return ((v < 0) != (w < 0)) ? -(int32_t)r : (int32_t)r;
}

/* fap_times_q14(v, w) with the weights of whole and half FAPs (most terms of a face map) on the
 * signed value, without taking the magnitude and negating it again (issue 11: the 328P
 * receiver runs this for 17 terms a frame). The same results: after the saturation of v to
 * +-2^20, round(v * 2^14 / 2^14) = v, and round(v / 2), ties away from zero, is
 * (v + 1) >> 1 for v >= 0 and -((-v + 1) >> 1) for v < 0, as fap_times_q14's HALF case. */
#if defined(__GNUC__)
__attribute__((always_inline))
#endif
static inline int32_t term_q14(int32_t v, pepfap_q14_t w)
{
    if (v > FAP_SATURATION)
        v = FAP_SATURATION;
    else if (v < -FAP_SATURATION)
        v = -FAP_SATURATION;
    if (w == PEPFAP_Q14_ONE)
        return v;
    if (w == PEPFAP_Q14_ONE / 2)
        return v >= 0 ? (int32_t)(((uint32_t)v + 1u) >> 1) : -(int32_t)((0u - (uint32_t)v + 1u) >> 1);
    return fap_times_q14(v, w);
}

/* round(d * gain / 65536) microseconds, saturated at +-PEPFAP_SERVO_SPAN_US.
 * The saturation test |d| > (SPAN << 16) / gain is the same as |d| * gain > SPAN << 16, and
 * then round(|d| * gain / 65536) >= SPAN: so the offset is min(round(|d| * gain / 65536), SPAN)
 * for every d and gain (no 32-bit division: about 600 cycles per channel on AVR). The product,
 * up to 2^55, is formed from 16-bit halves, |d| = mh * 2^16 + ml and gain = gh * 2^16 + gl:
 * (|d| * gain + 32768) >> 16 = mh * gh * 2^16 + mh * gl + ml * gh + ((ml * gl + 32768) >> 16);
 * mh * gh > 0 already saturates, else one of the two middle terms is 0 and nothing overflows
 * (below 2^32). tests/test_servo.c checks it against the division for edge and random cases. */
#if defined(__GNUC__)
__attribute__((always_inline))
#endif
static inline int32_t drive_to_us(int32_t d, uint32_t gain_q16)
{
    uint32_t md = magnitude(d), r;
    uint16_t mh = (uint16_t)(md >> 16), ml = (uint16_t)md;
    uint16_t gh = (uint16_t)(gain_q16 >> 16), gl = (uint16_t)gain_q16;
    if (mh && gh)
        return d < 0 ? -(int32_t)PEPFAP_SERVO_SPAN_US : (int32_t)PEPFAP_SERVO_SPAN_US;
    r = mulhi16_round(ml, gl);
    if (!mh && gh <= 1u) /* the usual drives and gains (< 2 us per unit): one product */
        r += (uint32_t)(gh ? ml : 0u);
    else
        r += mul16(mh, gl) + mul16(ml, gh);
    if (r > PEPFAP_SERVO_SPAN_US)
        r = PEPFAP_SERVO_SPAN_US;
    return d < 0 ? -(int32_t)r : (int32_t)r;
}

/* Channel c of the servo's map: from flash for a const map, from RAM for a calibrated one. */
static void map_channel(pepfap_servo_channel_t *dst, const pepfap_servo_t *servo, unsigned c)
{
    const pepfap_servo_map_t *map = servo->map;
    if (servo->hard)
        *dst = map->channel[c];
    else
        read_channel(dst, &map->channel[c]);
}

/* A calibrated map's target clamped again into the compiled-in hard limits. Out of line: its
 * channel copy would else take 24 bytes more of pepfap_servo_update's frame, whose locals then
 * lie beyond avr-gcc's Y+63 reach (slower loads on AVR, issue 11). */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static uint16_t hard_clamp(const pepfap_servo_t *servo, unsigned c, uint16_t t, int *clamped)
{
    pepfap_servo_channel_t h;
    if (!servo->hard)
        return t;
    read_channel(&h, &servo->hard[c]);
    if (t < h.min_us || t > h.max_us) {
        *clamped = 1;
        t = t < h.min_us ? h.min_us : h.max_us;
    }
    return t;
}

static const uint8_t bit_of[8] PEPFAP_FLASH = {0x01, 0x02, 0x04, 0x08, 0x10, 0x20, 0x40, 0x80};

/* The target of a channel already in RAM; frame is not NULL. */
#if defined(__GNUC__)
__attribute__((always_inline))
#endif
static inline uint16_t channel_target(const pepfap_servo_channel_t *ch, const pepfap_fap_frame_t *frame,
                               int *clamped)
{
    int32_t drive = 0, t;
    unsigned i;
    *clamped = 0;
    for (i = 0; i < PEPFAP_SERVO_MAX_TERMS && ch->term[i].fap != 0u; i++) {
        uint8_t k = (uint8_t)(ch->term[i].fap - 1u); /* pepfap_fap_is_set(frame, k + 1), inline:
                                                       the mask bit from a table, no shift loop */
        if (k < PEPFAP_NUM_FAPS && (frame->mask[k >> 3] & PEPFAP_RD_U8(&bit_of[k & 7u])))
            drive += term_q14(frame->value[k], ch->term[i].weight);
    }
    t = drive_to_us(drive, ch->gain_q16);
    t = (int32_t)ch->neutral_us + (ch->direction < 0 ? -t : t);
    if (t < (int32_t)ch->min_us || t > (int32_t)ch->max_us) {
        *clamped = 1;
        t = t < (int32_t)ch->min_us ? (int32_t)ch->min_us : (int32_t)ch->max_us;
    }
    return (uint16_t)t;
}

uint16_t pepfap_servo_target(const pepfap_servo_channel_t *channel, const pepfap_fap_frame_t *frame,
                             int *clamped)
{
    pepfap_servo_channel_t ch;
    int c = 0;
    uint16_t t;
    if (clamped)
        *clamped = 0;
    if (!channel)
        return 0;
    read_channel(&ch, channel);
    if (!frame)
        return ch.neutral_us;
    t = channel_target(&ch, frame, &c);
    if (clamped)
        *clamped = c;
    return t;
}

static int channel_ok(const pepfap_servo_channel_t *ch)
{
    unsigned i;
    if (ch->min_us < 1u || ch->max_us > PEPFAP_SERVO_MAX_PULSE_US || ch->min_us > ch->neutral_us ||
        ch->neutral_us > ch->max_us)
        return 0;
    if (ch->direction != 1 && ch->direction != -1)
        return 0;
    if (ch->gain_q16 > (1uL << 24))
        return 0;
    for (i = 0; i < PEPFAP_SERVO_MAX_TERMS && ch->term[i].fap != 0u; i++) {
        if (ch->term[i].fap < 3u || ch->term[i].fap > PEPFAP_NUM_FAPS)
            return 0;
        if (ch->term[i].weight > PEPFAP_Q14_ONE || ch->term[i].weight < -PEPFAP_Q14_ONE)
            return 0;
    }
    return 1;
}

/* A calibrated map's channel c may only narrow the compiled-in limits of hard's. Out of line, so
 * that only one channel copy at a time is on the stack (init is the deepest point of the
 * receiver's stack, which is measured: issue 11). */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static int narrows_hard(const pepfap_servo_map_t *hard, unsigned c, uint16_t min_us, uint16_t max_us)
{
    pepfap_servo_channel_t h;
    read_channel(&h, &hard->channel[c]);
    return channel_ok(&h) && min_us >= h.min_us && max_us <= h.max_us;
}

/* Channel c of a map being checked: in RAM for a calibrated map (hard given), else as stored. */
static void check_channel(pepfap_servo_channel_t *ch, const pepfap_servo_map_t *map,
                          const pepfap_servo_map_t *hard, unsigned c)
{
    if (hard)
        *ch = map->channel[c];
    else
        read_channel(ch, &map->channel[c]);
}

/* Every channel is checked before *servo is written (a refused map leaves it as it was); no
 * second servo state on the stack. */
static pepfap_err_t init_common(pepfap_servo_t *servo, const pepfap_servo_map_t *map,
                                const pepfap_servo_map_t *hard)
{
    unsigned c;
    if (!servo || !map || !map->channel || (hard && !hard->channel))
        return PEPFAP_ERR_NULL;
    if (map->count < 1u || map->count > PEPFAP_SERVO_MAX_CHANNELS || map->relax_after < 1u ||
        map->relax_slew_us < 1u || (hard && hard->count != map->count))
        return PEPFAP_ERR_ARG;
    for (c = 0; c < map->count; c++) {
        pepfap_servo_channel_t ch;
        check_channel(&ch, map, hard, c);
        if (!channel_ok(&ch))
            return PEPFAP_ERR_ARG;
        if (hard && !narrows_hard(hard, c, ch.min_us, ch.max_us))
            return PEPFAP_ERR_ARG;
    }
    memset(servo, 0, sizeof *servo);
    servo->map = map;
    servo->hard = hard ? hard->channel : NULL;
    for (c = 0; c < map->count; c++) {
        pepfap_servo_channel_t ch;
        check_channel(&ch, map, hard, c);
        servo->pulse_us[c] = ch.neutral_us;
    }
    servo->state = PEPFAP_SERVO_OFF;
    return PEPFAP_OK;
}

pepfap_err_t pepfap_servo_init(pepfap_servo_t *servo, const pepfap_servo_map_t *map)
{
    return init_common(servo, map, NULL);
}

pepfap_err_t pepfap_servo_init_cal(pepfap_servo_t *servo, const pepfap_servo_map_t *map,
                                   const pepfap_servo_map_t *hard)
{
    if (!hard)
        return PEPFAP_ERR_NULL;
    return init_common(servo, map, hard);
}

/* Moves *pos toward target by at most step (step 0: all the way). */
static void step_toward(uint16_t *pos, uint16_t target, uint16_t step)
{
    if (step == 0u || (*pos < target ? target - *pos : *pos - target) <= step)
        *pos = target;
    else if (*pos < target)
        *pos = (uint16_t)(*pos + step);
    else
        *pos = (uint16_t)(*pos - step);
}

pepfap_err_t pepfap_servo_update(pepfap_servo_t *servo, const pepfap_fap_frame_t *frame)
{
    const pepfap_servo_map_t *map;
    unsigned c;
    int any_clamped = 0;
    if (!servo || !servo->map)
        return PEPFAP_ERR_NULL;
    map = servo->map;
    if (frame) {
        /* pointers walked, count and map kind in locals (no reload, no c * 24 per channel) */
        const pepfap_servo_channel_t *src = map->channel;
        uint16_t *pos = servo->pulse_us;
        uint8_t n = map->count, cal = servo->hard != NULL;
        for (c = 0; c < n; c++, src++, pos++) {
            pepfap_servo_channel_t ch;
            int clamped;
            uint16_t t;
            if (cal) /* map_channel(), inline here: called per channel every frame */
                ch = *src;
            else
                read_channel(&ch, src);
            t = channel_target(&ch, frame, &clamped);
            if (cal)
                t = hard_clamp(servo, c, t, &clamped);
            any_clamped |= clamped;
            step_toward(pos, t, ch.slew_us);
        }
        servo->missed = 0;
        servo->state = PEPFAP_SERVO_ACTIVE;
        return any_clamped ? PEPFAP_CLAMPED : PEPFAP_OK;
    }
    if (servo->missed < UINT16_MAX)
        servo->missed++;
    if (servo->state == PEPFAP_SERVO_OFF || servo->missed < map->relax_after)
        return PEPFAP_OK; /* hold (short gap) or stay off */
    {
        /* Off only once a whole period has been shown at neutral, so the horns rest there. */
        int was_neutral = 1;
        for (c = 0; c < map->count; c++) {
            pepfap_servo_channel_t ch;
            map_channel(&ch, servo, c);
            if (servo->pulse_us[c] != ch.neutral_us)
                was_neutral = 0;
        }
        if (was_neutral && servo->state == PEPFAP_SERVO_RELAXING) {
            servo->state = PEPFAP_SERVO_OFF;
            return PEPFAP_OK;
        }
        servo->state = PEPFAP_SERVO_RELAXING;
        for (c = 0; c < map->count; c++) {
            pepfap_servo_channel_t ch;
            uint16_t step = map->relax_slew_us;
            map_channel(&ch, servo, c);
            if (ch.slew_us != 0u && ch.slew_us < step)
                step = ch.slew_us;
            step_toward(&servo->pulse_us[c], ch.neutral_us, step);
        }
    }
    return PEPFAP_OK;
}

uint16_t pepfap_servo_pulse(const pepfap_servo_t *servo, unsigned ch)
{
    if (!servo || !servo->map || ch >= servo->map->count || servo->state == PEPFAP_SERVO_OFF)
        return 0;
    return servo->pulse_us[ch];
}

/* ---- the example hobby face ----------------------------------------------------------------
 * Gains: the FAP amplitude of a full expression (spec fap-files-and-data.md B.2/B.3) is mapped
 * to a comfortable horn travel. GAIN(us, units) = us per FAP unit in Q16 = us * 65536 / units. */
#define GAIN(us, units) ((uint32_t)(((us) * 65536uL + (units) / 2u) / (units)))
#define THIRD ((pepfap_q14_t)5461) /* 1/3 in Q14 */
#define HALF ((pepfap_q14_t)8192)
#if PEPFAP_CONST_IN_RAM
#define NAME(s) NULL /* a string literal would sit in RAM */
#else
#define NAME(s) s
#endif

static const pepfap_servo_channel_t hobby_face_channels[PEPFAP_SERVO_FACE_CHANNELS] PEPFAP_SERVO_FLASH = {
    /* jaw: open_jaw 0..600 (speech up to 450, AU27 800) -> 700 us of travel from closed. */
    {NAME("jaw"), {{3, PEPFAP_Q14_ONE}, {0, 0}, {0, 0}}, 1000, 1000, 1800, 1, GAIN(700u, 600u), 40},
    /* brows: mean of inner, middle, outer raise; +-300 ENS -> +-400 us; mirrored mounting. */
    {NAME("brow_l"), {{31, THIRD}, {33, THIRD}, {35, THIRD}}, 1500, 1100, 1900, 1, GAIN(400u, 300u), 30},
    {NAME("brow_r"), {{32, THIRD}, {34, THIRD}, {36, THIRD}}, 1500, 1100, 1900, -1, GAIN(400u, 300u), 30},
    /* upper lids: close_t 1050 IRISD (blink) -> 600 us closing; widening (-450) opens further. */
    {NAME("lid_l"), {{19, PEPFAP_Q14_ONE}, {0, 0}, {0, 0}}, 1400, 1100, 2000, 1, GAIN(600u, 1050u), 150},
    {NAME("lid_r"), {{20, PEPFAP_Q14_ONE}, {0, 0}, {0, 0}}, 1600, 1000, 1900, -1, GAIN(600u, 1050u), 150},
    /* eyes: mean of both eyeballs; +-60000 AU yaw, +-40000 AU pitch -> +-400 us. */
    {NAME("eye_yaw"), {{23, HALF}, {24, HALF}, {0, 0}}, 1500, 1100, 1900, 1, GAIN(400u, 60000u), 60},
    {NAME("eye_pitch"), {{25, HALF}, {26, HALF}, {0, 0}}, 1500, 1100, 1900, 1, GAIN(400u, 40000u), 60},
    /* mouth corners: raise plus half the stretch; +-350 units -> +-400 us; mirrored. */
    {NAME("corner_l"), {{12, PEPFAP_Q14_ONE}, {6, HALF}, {0, 0}}, 1500, 1050, 1950, -1, GAIN(400u, 350u), 40},
    {NAME("corner_r"), {{13, PEPFAP_Q14_ONE}, {7, HALF}, {0, 0}}, 1500, 1050, 1950, 1, GAIN(400u, 350u), 40},
};

const pepfap_servo_map_t pepfap_servo_hobby_face = {hobby_face_channels, PEPFAP_SERVO_FACE_CHANNELS,
                                                    25, 10};

/* ---- PCA9685 --------------------------------------------------------------------------------- */
uint16_t pepfap_pca9685_ticks(uint16_t us)
{
    /* us * 4096 / 20000 == us * 128 / 625; 3000 * 128 fits easily in 32 bits. */
    uint32_t t = ((uint32_t)us * 128u + 312u) / 625u;
    return (uint16_t)(t > 4095u ? 4095u : t);
}

size_t pepfap_pca9685_init_write(unsigned i, uint8_t *buf, size_t size)
{
    static const uint8_t seq[PEPFAP_PCA9685_INIT_WRITES][2] PEPFAP_FLASH = {
        {PEPFAP_PCA9685_MODE1, 0x10},                        /* SLEEP: PRESCALE is writable only now */
        {PEPFAP_PCA9685_PRESCALE, PEPFAP_PCA9685_PRESCALE_50HZ},
        {PEPFAP_PCA9685_MODE2, 0x04},                        /* OUTDRV: totem-pole outputs */
        {PEPFAP_PCA9685_MODE1, 0x21},                        /* wake, AI (auto-increment), ALLCALL */
        {PEPFAP_PCA9685_MODE1, 0xA1},                        /* RESTART, 500 us after waking */
    };
    if (!buf || i >= PEPFAP_PCA9685_INIT_WRITES || size < 2u)
        return 0;
    buf[0] = PEPFAP_RD_U8(&seq[i][0]);
    buf[1] = PEPFAP_RD_U8(&seq[i][1]);
    return 2;
}

size_t pepfap_pca9685_frame_write(const pepfap_servo_t *servo, uint8_t *buf, size_t size)
{
    size_t need, k = 0;
    unsigned c;
    if (!servo || !servo->map || !buf)
        return 0;
    need = 1u + 4u * (size_t)servo->map->count;
    if (size < need)
        return 0;
    buf[k++] = PEPFAP_PCA9685_LED0_ON_L;
    for (c = 0; c < servo->map->count; c++) {
        uint16_t us = pepfap_servo_pulse(servo, c);
        uint16_t ticks = pepfap_pca9685_ticks(us);
        buf[k++] = 0; /* ON_L */
        buf[k++] = 0; /* ON_H */
        buf[k++] = (uint8_t)(us ? (ticks & 0xFFu) : 0u);
        buf[k++] = (uint8_t)(us ? (unsigned)(ticks >> 8) : 0x10u); /* bit 4 of OFF_H: full off */
    }
    return k;
}
