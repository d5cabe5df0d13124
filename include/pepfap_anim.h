/* SPDX-License-Identifier: Zlib */
/*
 * pepfap_anim: a face that lives (issue 15). One call per frame produces the PEP frame of the
 * tick from the layers a firmware sets:
 *
 *   transitions  an expression or PEP frame reached over a duration with an easing curve, per
 *                region (brows, eyes, lips, jaw), so the eyes can move while the mouth eases;
 *   idle         blinks with human timing, saccades and a slow gaze drift, breathing on the
 *                jaw and lips; each switched and scaled; a blink overrides the lids and then
 *                gives them back to the expression;
 *   speech       a viseme track (MPEG-4's 15 visemes) turned into lip and jaw PEPs with
 *                coarticulation; the upper face keeps its expression; after the track the
 *                mouth goes back to the expression's own.
 *
 *   pepfap_anim_t a;  pepfap_anim_config_t cfg;
 *   pepfap_anim_config_default(&cfg);  cfg.fps = 25;  cfg.seed = 1234;
 *   pepfap_anim_init(&a, &cfg);
 *   pepfap_anim_expression(&a, PEPFAP_EXPR_JOY, PEPFAP_Q14_ONE, PEPFAP_REGION_ALL, 600, PEPFAP_EASE_INOUT);
 *   pepfap_anim_say(&a, track, n);                          optional: lips and jaw from visemes
 *   every frame: pepfap_anim_tick(&a, &pep); pep_to_fap(&pep, pepfap_anim_options(&a), &fap);
 *
 * Fixed point (Q14 PEPs, integer frames), no heap, no float, no global data: the state is the
 * caller's struct (245 bytes on AVR), the same bits on every ISA. The random layers come
 * from a 32-bit LCG seeded by the caller, so a test (or a second board) can replay them.
 *
 * The figures the idle layer follows (defaults, scaled by the config):
 *  - spontaneous blinks: about 17 per minute at rest, more in conversation, fewer when reading,
 *    with wide variation between people (Bentivoglio et al. 1997, "Analysis of blink rate
 *    patterns in normal subjects", Movement Disorders 12): here intervals of 1 to 7 s, skewed
 *    toward the short ones (mean 3 s: 20 per minute, a talking face);
 *  - one blink lasts a few hundred milliseconds, the lid closing faster than it opens
 *    (VanderWerf et al. 2003, "Eyelid movements: behavioral studies of blinking in humans",
 *    J Neurophysiol 89; Caffier et al. 2003, "Experimental evaluation of eye-blink parameters
 *    as a drowsiness measure", Eur J Appl Physiol 89): here closing 70 to 94 ms, opening 160 to
 *    259 ms; our choice, not a cited figure: 1 blink in 12 (21 in 256) is followed by a second
 *    100 ms later, with the same phases;
 *  - gaze shifts (saccades) every 0.8 to 3 s when idle, taking 1 to 2 frames (a saccade of 5 to
 *    15 degrees takes 30 to 60 ms: Carpenter, Movements of the Eyes, 1988), plus a slow drift;
 *  - breathing at 15 breaths per minute (rest: 12 to 20), a small opening of jaw and lips.
 */
#ifndef PEPFAP_ANIM_H
#define PEPFAP_ANIM_H

#include "pepfap.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Regions (bit mask): the PEPs of Table 1 by face region. */
#define PEPFAP_REGION_BROWS 0x1u /* 1.1 1.2 1.3, both sides */
#define PEPFAP_REGION_EYES 0x2u  /* 2.1 2.2 2.3, both sides */
#define PEPFAP_REGION_LIPS 0x4u  /* 3.1 3.2 3.3 3.4 */
#define PEPFAP_REGION_JAW 0x8u   /* 4.1 4.2 */
#define PEPFAP_REGION_ALL 0xFu

typedef enum {
    PEPFAP_EASE_LINEAR = 0, /* t */
    PEPFAP_EASE_INOUT = 1,  /* smoothstep t^2 (3 - 2t) */
    PEPFAP_EASE_DAMPED = 2  /* critically damped spring, 1 - (1 + 6t) e^(-6t), scaled to end at 1 */
} pepfap_ease_t;

/* Easing curve on t in Q14 [0, 16384]: result in the same range, monotone, exactly 0 at 0 and
 * 16384 at 16384. */
pepfap_q14_t pepfap_ease(pepfap_ease_t ease, pepfap_q14_t t);

/* Idle layers (config.idle bits). */
#define PEPFAP_IDLE_BLINK 0x1u
#define PEPFAP_IDLE_SACCADE 0x2u
#define PEPFAP_IDLE_DRIFT 0x4u
#define PEPFAP_IDLE_BREATH 0x8u
#define PEPFAP_IDLE_ALL 0xFu

typedef struct {
    uint8_t fps;                /* frames per second, 1..255 */
    uint8_t idle;               /* PEPFAP_IDLE_* layers on */
    pepfap_q14_t blink_rate;    /* blinks: 1.0 = the natural rate above; 0..2 (Q14, <= 32767) */
    pepfap_q14_t gaze_scale;    /* saccade and drift amplitude, 0..1 */
    pepfap_q14_t breath_scale;  /* breathing amplitude, 0..1 */
    uint32_t seed;              /* the random layers; 0 is taken as 1 */
} pepfap_anim_config_t;

/* 25 fps, every idle layer on at scale 1, seed 1. */
void pepfap_anim_config_default(pepfap_anim_config_t *cfg);

/* One viseme of a speech track: MPEG-4 viseme number 0..14 (0 none: the mouth at rest, 1 p b m,
 * 2 f v, 3 th, 4 t d, 5 k g, 6 ch j sh, 7 s z, 8 n l, 9 r, 10 a, 11 e, 12 i, 13 o, 14 u) from
 * start_ms on, counted from pepfap_anim_say(); keys in time order. The track ends at its last
 * key, which should be viseme 0. */
typedef struct {
    uint8_t viseme;
    uint32_t start_ms;
} pepfap_viseme_key_t;

/* The animation state. Treat the members as private. */
typedef struct {
    pepfap_anim_config_t cfg;
    pepfap_pep_frame_t from, to, base; /* transitions: where each value comes from, goes to, is */
    struct pepfap_anim_region_s {      /* per region */
        uint16_t elapsed, frames;
        uint16_t t, t_rem, t_step, t_step_rem; /* elapsed / frames in Q14, kept exact */
        uint8_t ease;
    } region[4];
    uint8_t moving;                    /* regions on their way */
    uint8_t synced;                    /* all four started together: region[0]'s clock is theirs */
    uint8_t right_same;                /* bit j: right[j] moves as value[j] (same from, same to) */
    uint8_t right_lazy;                /* base.right not kept: it is base.value's first six */
    uint32_t rng;
    uint16_t frames_per_ms16;          /* fps * 2^16 / 1000 */
    uint32_t per_rate16;               /* 2^16 / blink_rate */
    uint16_t ms_per_frame, breath_inc;
    uint8_t ms_rem;
    /* blink: frames to the next one, position in the current one, its phases */
    uint16_t blink_wait;
    uint8_t blink_pos, blink_close, blink_open, blink_again;
    uint16_t blink_rc, blink_ro;       /* 1 / close, 1 / open frames, Q14 */
    /* gaze: frames to the next saccade, its position, start and end offsets, drift */
    uint16_t saccade_wait;
    uint8_t saccade_pos, saccade_len;
    uint16_t saccade_r;
    pepfap_q14_t gaze_from[2], gaze_to[2], gaze_now[2], drift[2];
    uint16_t breath_pos;
    /* speech */
    const pepfap_viseme_key_t *track;
    uint16_t track_len, track_key;
    uint32_t speech_ms;
    uint8_t speech_rem;
    pepfap_q14_t mouth[4]; /* 3.1 3.3 3.4 4.1 as spoken, smoothed */
    uint8_t speaking;
} pepfap_anim_t;

/* PEPFAP_ERR_NULL, PEPFAP_ERR_ARG (fps 0, a scale outside its range, unknown idle bits). */
PEPFAP_CHECK pepfap_err_t pepfap_anim_init(pepfap_anim_t *a, const pepfap_anim_config_t *cfg);

/* Moves the values of `regions` from where they are now to `to` (the PEPs before coupling,
 * right[] used for the sided PEPs) over duration_ms with `ease`; other regions carry on. A
 * duration of 0 jumps at the next tick. PEPFAP_ERR_NULL, PEPFAP_ERR_ARG (no region, an unknown
 * ease, a duration over 60 s), PEPFAP_CLAMPED (a value outside [-1, 1] was clamped). */
PEPFAP_CHECK pepfap_err_t pepfap_anim_target(pepfap_anim_t *a, const pepfap_pep_frame_t *to, unsigned regions,
                                             uint32_t duration_ms, pepfap_ease_t ease);

/* The same with an expression of Table 4 (or a preset) at an intensity in [0, 1]. */
PEPFAP_CHECK pepfap_err_t pepfap_anim_expression(pepfap_anim_t *a, pepfap_expression_id_t id, pepfap_q14_t intensity,
                                                 unsigned regions, uint32_t duration_ms, pepfap_ease_t ease);

/* Starts a speech track (caller-owned, alive until the track ends or another starts; NULL/0
 * stops speaking). PEPFAP_ERR_NULL, PEPFAP_ERR_ARG (a viseme over 14, keys out of order). */
PEPFAP_CHECK pepfap_err_t pepfap_anim_say(pepfap_anim_t *a, const pepfap_viseme_key_t *track, uint16_t n);

/* 1 while a speech track plays. */
int pepfap_anim_speaking(const pepfap_anim_t *a);

/* The PEPs of the next frame. PEPFAP_ERR_NULL. */
PEPFAP_CHECK pepfap_err_t pepfap_anim_tick(pepfap_anim_t *a, pepfap_pep_frame_t *out);

/* The pep_to_fap() options for the frames: the couplings, each side its own value (a blink and
 * a gaze are the same on both sides, but a transition may set one side). */
#define pepfap_anim_options(a) ((void)(a), PEPFAP_COUPLING)

#ifdef __cplusplus
}
#endif

#endif /* PEPFAP_ANIM_H */
