/* SPDX-License-Identifier: Zlib */
/*
 * Expression script: a small line-oriented text format that drives the PEPs of the serial demo
 * (grammar in README.md, "Script format"). Fixed point, no heap, no stdio: it runs on the
 * firmware, reading the script straight from flash on AVR.
 *
 *   script_player_t p;
 *   script_begin(&p, NULL, 25);             NULL: the built-in default script
 *   while ((r = script_next(&p, &pep)) == PEPFAP_OK) { ... one frame ... }
 *   r == PEPFAP_END: the script is over; r < 0: an error on line p.line
 */
#ifndef SERIAL_DEMO_SCRIPT_H
#define SERIAL_DEMO_SCRIPT_H

#include <stddef.h>
#include <stdint.h>

#include "pepfap.h"
#include "pepfap_anim.h"
#include "pepfap_port.h" /* PEPFAP_FLASH, PEPFAP_RD_U8, PEPFAP_FLASH_STR: the script sits in flash */

#define SCRIPT_LINE_MAX 160       /* characters per line, without the line end (a "frame" line
                                     with 18 values of 4 decimals fits) */
#define SCRIPT_MAX_SECONDS 600u   /* largest time field */
#define SCRIPT_DEFAULT_IN_MS 500u /* transition time when a target has no "in" */
#define SCRIPT_DEFAULT_BLINK_MS 200u
#define SCRIPT_VISEMES_MAX 24u     /* keys of one "visemes" line */

typedef enum {
    SCRIPT_NONE = 0, /* blank or comment line */
    SCRIPT_MOVE,     /* go to a target, then hold it */
    SCRIPT_BLINK,    /* close and reopen the eyelids over the current face */
    SCRIPT_HOLD,     /* keep the current face */
    SCRIPT_LOOP,     /* start again from the first line */
    SCRIPT_FRAME,    /* one frame of 18 PEP values, no transition (a PEP track line) */
    SCRIPT_IDLE,     /* idle behaviour (pepfap_anim: blinks, glances, breath) on or off; no frame */
    SCRIPT_EASE,     /* the easing of the targets that follow without an "ease"; no frame */
    SCRIPT_VISEMES   /* a viseme track for pepfap_anim_say(), the face held meanwhile (what the
                        host makes of a "say" line) */
} script_kind_t;

typedef enum {
    SCRIPT_EASE_LINEAR = 0,
    SCRIPT_EASE_IN,
    SCRIPT_EASE_OUT,
    SCRIPT_EASE_INOUT,
    SCRIPT_EASE_DAMPED /* the animation layer's critically damped curve (pepfap_ease) */
} script_ease_t;

typedef struct {
    uint8_t kind;   /* script_kind_t */
    uint8_t ease;   /* script_ease_t, for MOVE */
    uint8_t sided;  /* 1: the line set a left or right PEP on its own ("2.1l=...") */
    uint8_t ease_set; /* MOVE: the line had an "ease" (otherwise the player's default) */
    uint8_t on;       /* IDLE: 1 on, 0 off */
    uint8_t nkeys;    /* VISEMES: keys[0 .. nkeys-1]; hold_ms = the last key's time */
    pepfap_viseme_key_t keys[SCRIPT_VISEMES_MAX];
    uint32_t in_ms; /* MOVE: transition time; BLINK: blink time */
    uint32_t hold_ms;
    pepfap_pep_frame_t target; /* MOVE, FRAME: right[] always filled (equal to value[] unless sided) */
} script_step_t;

/* Parses one line (without its line end). PEPFAP_OK with step->kind (SCRIPT_NONE for a blank or
 * comment line); PEPFAP_ERR_SYNTAX (bad token, line too long), PEPFAP_ERR_NOT_FOUND (unknown
 * expression), PEPFAP_ERR_ARG (value outside [-1, 1] or time outside [0, 600] s). */
PEPFAP_CHECK pepfap_err_t script_parse_line(const char *line, script_step_t *step);

/* What a script_parse_line() error means for a script line (host messages). */
const char *script_strerror(pepfap_err_t err);

/* Smoothing curves on t in Q14 [0, 16384]; result in the same range. */
pepfap_q14_t script_ease(script_ease_t ease, pepfap_q14_t t);

typedef struct {
    const char *text; /* NUL-terminated script (in flash on AVR) */
    size_t pos;       /* offset of the next line */
    uint16_t line;    /* number of the line of the current step (1-based) */
    uint16_t next_line;
    uint8_t fps;
    uint8_t sided;    /* a sided assignment has been seen: drive the PEPs without PEPFAP_SYMMETRY */
    uint8_t produced; /* a frame came out since the start (guards "loop" on an empty script) */
    uint8_t ease_default; /* "ease CURVE": for targets without their own (start: inout) */
    uint8_t idle;         /* "idle on|off": the state the frame loop gives pepfap_anim (start: off) */
    uint8_t idle_changed; /* set by an "idle" line; the frame loop clears it */
    uint8_t say;          /* set by a "visemes" line: track[0 .. ntrack-1] to pepfap_anim_say(); the
                             frame loop clears it. The track stays until the next "visemes" line. */
    uint8_t ntrack;
    pepfap_viseme_key_t track[SCRIPT_VISEMES_MAX];
    script_step_t step;
    uint32_t start_ms; /* script clock at the start of the step, modulo 1000 ms */
    uint32_t frame, in_frames, total_frames;
    pepfap_pep_frame_t from, now;
} script_player_t;

/* text == NULL: the built-in default script. fps: 1..255 (0 is taken as 25). */
void script_begin(script_player_t *p, const char *text, uint8_t fps);
/* The PEPs of the next frame: PEPFAP_OK, PEPFAP_END after the last line, or an error of
 * script_parse_line() for line p->line. */
PEPFAP_CHECK pepfap_err_t script_next(script_player_t *p, pepfap_pep_frame_t *out);

/* The built-in default: idle on, neutral -> joy -> blink -> surprise -> sadness -> anger -> ...
 * -> joy, says a line (a pre-expanded viseme track) -> neutral, 13.4 s (335 frames at 25 fps). */
extern const char script_default[] PEPFAP_FLASH;

#endif /* SERIAL_DEMO_SCRIPT_H */
