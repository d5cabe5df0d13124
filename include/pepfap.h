/* SPDX-License-Identifier: Zlib */
/*
 * pepfap — Partial Expression Parameters (PEP) to MPEG-4 Facial Animation Parameters (FAP),
 * for firmware. C99, no heap, no floating point, no stdio, no global mutable data.
 *
 * One header for users: it includes the codec (pepfap_fba_enc.h) and servo (pepfap_servo.h) parts.
 *
 * ---------------------------------------------------------------------------------------------
 * Fixed-point formats (one per quantity)
 * ---------------------------------------------------------------------------------------------
 *  pepfap_q14_t  int16_t, Q1.14: 1.0 == PEPFAP_Q14_ONE == 16384, exact; range [-16384, +16384].
 *                Used for PEP values, alpha coefficients, coupling coefficients, expression
 *                intensities and blend weights. Values outside [-1, +1] are clamped (see below).
 *  FAP value     int32_t, integer FAP units (FAPU, or 1e-5 rad for rotations). The tables of
 *                key-FAP extremes (int32_t, |value| <= 131071 so that value * 16384 fits
 *                int32_t) are in FAP units too.
 *  Products      q14 x q14 and q14 x FAP are formed in int32_t and rounded to nearest, ties away
 *                from zero: round(a*b / 16384). Shifts are never applied to negative numbers
 *                (implementation-defined in C99); magnitudes are shifted and the sign restored.
 *  Saturation    every FAP sum saturates at the FAP's limits (pepfap_fap_limits()); every coupled
 *                PEP saturates at [-1, +1].
 *
 * Everything is correct with a 16-bit `int` (AVR): all intermediate products are int32_t.
 *
 * ---------------------------------------------------------------------------------------------
 * Return values
 * ---------------------------------------------------------------------------------------------
 *  ret <  0  error: nothing was written to the outputs (unless the function says otherwise).
 *  ret == 0  PEPFAP_OK.
 *  ret >  0  a result that is not an error: the outputs are valid (e.g. PEPFAP_CLAMPED: an input
 *            was outside its range and was clamped; PEPFAP_FRAME: the decoder produced a frame).
 */
#ifndef PEPFAP_H
#define PEPFAP_H

#include <stddef.h>
#include <stdint.h>

/* Library version (semantic versioning: MAJOR changes break the API or the stream format,
 * MINOR adds, PATCH fixes). PEPFAP_VERSION is MAJOR * 10000 + MINOR * 100 + PATCH for #if tests.
 * The stream format has its own version, PEPFAP_STREAM_FORMAT (SPEC.md, "Stream format version"). */
#define PEPFAP_VERSION_MAJOR 0
#define PEPFAP_VERSION_MINOR 2
#define PEPFAP_VERSION_PATCH 0
#define PEPFAP_VERSION (PEPFAP_VERSION_MAJOR * 10000L + PEPFAP_VERSION_MINOR * 100L + PEPFAP_VERSION_PATCH)
#define PEPFAP_VERSION_STRING "0.2.0"
#define PEPFAP_STREAM_FORMAT 1

#ifdef __cplusplus
extern "C" {
#endif

#if defined(__GNUC__) || defined(__clang__)
#define PEPFAP_CHECK __attribute__((warn_unused_result))
#else
#define PEPFAP_CHECK
#endif

/* ---- the one error / result enum ------------------------------------------------------------ */
/* NULL: every call that returns pepfap_err_t returns PEPFAP_ERR_NULL when a pointer it needs is
 * NULL (pointers documented as "may be NULL" excepted) and changes nothing; calls returning a
 * number (a count, a size, a pulse, a FAP number) or a flag return 0, calls returning a pointer
 * return NULL, void calls do nothing (tests/test_api_null.c). An encoder or decoder context that
 * was never initialised (zeroed memory) is refused with PEPFAP_ERR_STATE (frame/end, feed/poll). */
typedef enum {
    /* results that carry valid output */
    PEPFAP_OK = 0,
    PEPFAP_CLAMPED = 1,         /* an input lay outside its range; it was clamped, output valid */
    PEPFAP_FRAME = 2,           /* decoder: a complete frame was written to the output */
    PEPFAP_NEED_INPUT = 3,      /* decoder: no complete frame yet, feed more bytes */
    PEPFAP_END = 4,             /* decoder: end-of-stream code seen */

    /* errors: outputs untouched */
    PEPFAP_ERR_NULL = -1,       /* a required pointer was NULL */
    PEPFAP_ERR_ARG = -2,        /* argument outside its domain: bad id, bad option, bad config */
    PEPFAP_ERR_NOT_FOUND = -3,  /* no such name (expression, FAP, ...) */
    PEPFAP_ERR_BUF_SMALL = -4,  /* caller memory too small: an output buffer (nothing was written),
                                 * the decoder's input buffer or model memory, the encoder's INTER
                                 * workspace */
    PEPFAP_ERR_STATE = -5,      /* call out of sequence (e.g. frame before begin) */
    PEPFAP_ERR_OVERFLOW = -6,   /* decoder input buffer full: a frame longer than it can hold */
    PEPFAP_ERR_SYNTAX = -7,     /* bitstream: bad start code, reserved value, bad field */
    PEPFAP_ERR_MARKER = -8,     /* bitstream: a marker bit was 0 */
    PEPFAP_ERR_STUFFING = -9,   /* bitstream: 0 where a stuffing 1 must be */
    PEPFAP_ERR_SYMBOL = -10,    /* bitstream: arithmetic-decoded symbol outside the model */
    PEPFAP_ERR_TRUNCATED = -11, /* bitstream: frame cut short (next start code came too early) */
    PEPFAP_ERR_NO_INTRA = -12,  /* bitstream: inter frame without a preceding intra frame */
    PEPFAP_ERR_UNSUPPORTED = -13, /* bitstream: valid syntax we do not decode (DCT, BAP) */
    PEPFAP_ERR_INTEGRITY = -14, /* bitstream: the frame's integrity check failed */
    PEPFAP_ERR_VALUE = -15      /* a value outside the coded range could not be coded; decoder: a
                                   frame holds a value no legal stream can carry */
} pepfap_err_t;

/* A short constant English text for an error code (never NULL). */
const char *pepfap_strerror(pepfap_err_t err);

/* ---- fixed point ---------------------------------------------------------------------------- */
typedef int16_t pepfap_q14_t;
#define PEPFAP_Q14_ONE ((pepfap_q14_t)16384)
/* Compile-time conversion of a decimal constant, e.g. PEPFAP_Q14(0.78). Host/constant use only:
 * the library never evaluates it at run time. Rounds to nearest, ties away from zero. */
#define PEPFAP_Q14(x) ((pepfap_q14_t)((x) >= 0 ? (x) * 16384.0 + 0.5 : (x) * 16384.0 - 0.5))
/* round(a * b / 16384), ties away from zero: a Q14 factor times a Q14 or FAP value. Defined for
 * every input: a is clamped to [-16384, 16384] and b to [-131071, 131071] first, so the product
 * always fits int32_t. */
int32_t pepfap_q14_mul(int32_t a, int32_t b);

/* ---- FAPs ----------------------------------------------------------------------------------- */
#define PEPFAP_NUM_FAPS 68        /* FAP numbers 1..68; arrays are indexed by FAP number - 1 */
#define PEPFAP_NUM_FAP_GROUPS 10
#define PEPFAP_MASK_BYTES 9       /* 68 bits */

/* FAP 1 (viseme), as in the bitstream and the .fap file. */
typedef struct {
    uint8_t select1, select2; /* 0..14 */
    uint8_t blend;            /* 0..63 */
    uint8_t def;              /* viseme_def bit */
} pepfap_viseme_t;

/* FAP 2 (expression), as in the bitstream and the .fap file. MPEG-4 select codes:
 * 0 neutral, 1 joy, 2 sadness, 3 anger, 4 fear, 5 disgust, 6 surprise. */
typedef struct {
    uint8_t select1, intensity1; /* 0..6, 0..63 */
    uint8_t select2, intensity2;
    uint8_t init_face, def;      /* init_face and expression_def bits */
} pepfap_expression_t;

/* One frame of FAPs. value[n-1] is FAP n in FAP units; mask bit n-1 says FAP n is present.
 * value[0] and value[1] are unused: FAP 1 and 2 live in .viseme / .expression. */
typedef struct {
    int32_t value[PEPFAP_NUM_FAPS];
    uint8_t mask[PEPFAP_MASK_BYTES]; /* bit ((n-1) & 7) of mask[(n-1) >> 3] */
    pepfap_viseme_t viseme;
    pepfap_expression_t expression;
} pepfap_fap_frame_t;

/* Mask helpers; n is a FAP number 1..68 (out of range: no effect / returns 0). */
void pepfap_fap_clear(pepfap_fap_frame_t *frame);           /* all zero, nothing masked */
void pepfap_fap_set(pepfap_fap_frame_t *frame, unsigned n, int32_t value); /* value + mask bit */
int pepfap_fap_is_set(const pepfap_fap_frame_t *frame, unsigned n);

typedef enum {
    PEPFAP_UNIT_NONE = 0, /* FAP 1, 2 */
    PEPFAP_UNIT_IRISD,
    PEPFAP_UNIT_ES,
    PEPFAP_UNIT_ENS,
    PEPFAP_UNIT_MNS,
    PEPFAP_UNIT_MW,
    PEPFAP_UNIT_AU        /* 1e-5 rad */
} pepfap_unit_t;

/* Per-FAP data of the MPEG-4 table (tables/fap_table.csv). Copied out so it can live in flash
 * (PROGMEM on AVR). */
typedef struct {
    uint8_t group;           /* 1..10 */
    uint8_t unit;            /* pepfap_unit_t */
    uint8_t unidirectional;  /* 1: the FAP is never negative (open_jaw, thrust_jaw, lift cheek, tongue_roll) */
    uint16_t qp;             /* quantiser scale, intra == inter */
    uint16_t intra_range;    /* default intra symbol range magnitude, quantised units, multiple of 60 */
    uint16_t inter_range;    /* default inter symbol range magnitude, quantised units */
} pepfap_fap_info_t;

pepfap_err_t pepfap_fap_info(unsigned n, pepfap_fap_info_t *out);
/* Saturation limits of FAP n (3..68) in FAP units, used by pep_to_fap(): +-(intra_range * qp),
 * and min = 0 for unidirectional FAPs. FAP 1 and 2 (viseme, expression) have sub-values, not one
 * value with a range: PEPFAP_ERR_ARG, like any n outside 3..68. */
pepfap_err_t pepfap_fap_limits(unsigned n, int32_t *min, int32_t *max);

/* Clamps every masked FAP 3..68 of frame to pepfap_fap_limits() (FAP 1/2 untouched). Returns the
 * number of values it changed (0 for NULL). pep_to_fap() ends with it. */
unsigned pepfap_fap_saturate(pepfap_fap_frame_t *frame);

/* Left/right pairs (src/fap_lr.c, SPEC.md "Symmetric mode"): 23 pairs of a left FAP n and its
 * right twin n + 1 (6/7 stretch_l/r_cornerlip ... 67/68 pull_l/r_ear). The FAP directions make a
 * copied value symmetric (both corners outward, both brows to the midline, both eyes the same way).
 * pepfap_fap_lr_pair(): FAP numbers of pair k < PEPFAP_NUM_LR_PAIRS (PEPFAP_ERR_ARG beyond).
 * pepfap_fap_lr_drop_right(): symmetric mode, sender side: unmasks the right member of every pair
 *   whose two members are masked with equal values (so the receiver's interpolation restores it
 *   exactly); returns how many it unmasked.
 * pepfap_fap_interpolate_lr(): MPEG-4 left-right interpolation, receiver side (the reference
 *   decoder's interpolateLR): every pair with exactly one member masked gets the other member set
 *   to the same value and masked; returns how many it filled. NULL frames: no effect, 0. */
#define PEPFAP_NUM_LR_PAIRS 23
pepfap_err_t pepfap_fap_lr_pair(unsigned k, unsigned *left, unsigned *right);
unsigned pepfap_fap_lr_drop_right(pepfap_fap_frame_t *frame);
unsigned pepfap_fap_interpolate_lr(pepfap_fap_frame_t *frame);

/* Names for hosts (src/fap_names.c; firmware that does not call these does not link them). */
const char *pepfap_fap_name(unsigned n);      /* "open_jaw"; NULL if n is out of range */
const char *pepfap_fap_direction(unsigned n); /* "down", "up", "left", ... ; NULL if out of range */
const char *pepfap_unit_name(pepfap_unit_t unit); /* "MNS", ..., "NONE"; "?" if out of range */
/* FAP number for a name (ASCII case-insensitive, e.g. "open_jaw" -> 3), 0 if none. */
unsigned pepfap_fap_by_name(const char *name);

/* ---- PEPs ----------------------------------------------------------------------------------- */
/* The paper's 12 PEPs (Table 1), in the paper's order. The first six (brows, eyes) exist once per
 * side. */
typedef enum {
    PEPFAP_PEP_1_1 = 0, /* brows raised (+) / lowered (-)                    key F33 */
    PEPFAP_PEP_1_2,     /* brows knitted (+) / spread (-)                    key F37 */
    PEPFAP_PEP_1_3,     /* inner ends up, outer down (+) / the reverse (-)   key F31 */
    PEPFAP_PEP_2_1,     /* eyelids open (+) / closed (-)                     key F19 */
    PEPFAP_PEP_2_2,     /* eyes look left (+) / right (-), face's own left   key F23 */
    PEPFAP_PEP_2_3,     /* eyes look down (+) / up (-)                       key F25 */
    PEPFAP_PEP_3_1,     /* lips part (+) / close (-)                         key F5  */
    PEPFAP_PEP_3_2,     /* mouth corners up (+) / down (-)                   key F12 */
    PEPFAP_PEP_3_3,     /* lips pushed forward (+) / drawn back (-)          key F16 */
    PEPFAP_PEP_3_4,     /* corners pulled apart (+) / drawn in (-)           key F6  */
    PEPFAP_PEP_4_1,     /* jaw down (+) / chin up (-)                        key F3  */
    PEPFAP_PEP_4_2,     /* chin to the left (+) / right (-), face's own left key F15 */
    PEPFAP_NUM_PEPS
} pepfap_pep_id_t;

#define PEPFAP_NUM_SIDED_PEPS 6 /* PEPs 1.1 .. 2.3 have a left and a right instance */

/* One frame of PEPs. value[id] is the PEP; for the sided PEPs (id < 6) it is the left side, and
 * with PEPFAP_SYMMETRY it drives both sides (right[] is then ignored). Without PEPFAP_SYMMETRY,
 * right[id] drives the right side. */
typedef struct {
    pepfap_q14_t value[PEPFAP_NUM_PEPS];
    pepfap_q14_t right[PEPFAP_NUM_SIDED_PEPS];
} pepfap_pep_frame_t;

/* Options of pep_to_fap() / pepfap_pep_couple(). */
#define PEPFAP_SYMMETRY 0x1u         /* Table 3 / eq. 3: left value drives both sides */
#define PEPFAP_COUPLING 0x2u         /* Table 3 / eq. 4: primary-secondary coupling */
#define PEPFAP_DEFAULT_OPTIONS (PEPFAP_SYMMETRY | PEPFAP_COUPLING)

/* Applies symmetry and coupling: out holds the PEPs that drive the FAP mapping (with
 * PEPFAP_SYMMETRY, out->right[] == out->value[] for the sided PEPs). in and out may alias.
 * Coupling (tables/coupling.csv; reference state: neutral): secondary += sign * alpha * primary,
 * per side for the brow/eye pairs, with the primaries read from the (clamped) inputs; all the
 * contributions to a secondary are summed, then the sum is clamped once to [-1, +1] (so the
 * order of the coupling rows does not matter; not reported: that is the rule, not an input error).
 * Inputs outside [-1, +1] are clamped and PEPFAP_CLAMPED is returned. Unknown option bits:
 * PEPFAP_ERR_ARG; NULL: PEPFAP_ERR_NULL (out untouched on errors). */
PEPFAP_CHECK pepfap_err_t pepfap_pep_couple(const pepfap_pep_frame_t *in, unsigned options,
                                            pepfap_pep_frame_t *out);

/* The per-frame entry point: coupling (eq. 3, 4) then mapping (eq. 1, 2; Table 2). out gets the
 * 40 PEP-driven FAPs masked (always the same set) and every other FAP zero and unmasked; viseme
 * and expression zero. Per PEP instance: key = P * t_plus (P >= 0) or |P| * t_minus (P < 0),
 * each non-key FAP = alpha * key with alpha chosen by the key's sign (tables/pep_keys.csv,
 * pep_alphas.csv); contributions to one FAP add, then pepfap_fap_saturate(). Returns PEPFAP_OK,
 * PEPFAP_CLAMPED (an input PEP was outside [-1, +1]; output valid), or an error of
 * pepfap_pep_couple() with out untouched. Stack: about 100 bytes on AVR (avr-gcc -Os,
 * -fstack-usage: pep_to_fap 69 + couple 23 + the product helper 2 + calls; 96 B measured). */
PEPFAP_CHECK pepfap_err_t pep_to_fap(const pepfap_pep_frame_t *pep, unsigned options,
                                     pepfap_fap_frame_t *out);

/* PEP labels for hosts: "1.1" .. "4.2", and a short English meaning. NULL if out of range. */
const char *pepfap_pep_label(pepfap_pep_id_t id);
const char *pepfap_pep_meaning(pepfap_pep_id_t id);

/* ---- expressions (paper Table 4, then user presets) ------------------------------------------ */
/* Expression ids are the rows of tables/expressions.csv. Ids 0..7 are always neutral and the
 * paper's Table 4, named below; PEPFAP_NUM_EXPRESSIONS (8) counts these paper rows only. Rows
 * from 8 on are user presets (e.g. exported by `pepfap editor`) compiled in from the tables:
 * they have no enumerator; use pepfap_expression_find() for their id, and
 * pepfap_expression_count() (8 + the number of presets, at most 127) as the bound of a loop
 * over all of them. Every function below accepts any id < pepfap_expression_count(). */
typedef enum {
    PEPFAP_EXPR_NEUTRAL = 0,
    PEPFAP_EXPR_JOY,
    PEPFAP_EXPR_DISGUST,
    PEPFAP_EXPR_ANGER,
    PEPFAP_EXPR_SADNESS,
    PEPFAP_EXPR_FEAR,
    PEPFAP_EXPR_SURPRISE,
    PEPFAP_EXPR_ANXIETY,
    PEPFAP_NUM_EXPRESSIONS /* the paper's rows only; see pepfap_expression_count() */
} pepfap_expression_id_t;
/* The name before 0.2 (kept until 1.0; CHANGELOG.md). */
typedef pepfap_expression_id_t pepfap_expr_id_t;

/* Number of expressions compiled in: PEPFAP_NUM_EXPRESSIONS + the user presets of the tables. */
unsigned pepfap_expression_count(void);

/* The PEPs of expression id at intensity [0, 1] (both sides equal): round(row * intensity).
 * Table 4 rows are the values before coupling: feed them to pep_to_fap(). intensity outside
 * [0, 1]: clamped, PEPFAP_CLAMPED. Bad id: PEPFAP_ERR_ARG, NULL: PEPFAP_ERR_NULL (out untouched). */
PEPFAP_CHECK pepfap_err_t pepfap_expression_pep(pepfap_expression_id_t id, pepfap_q14_t intensity,
                                                pepfap_pep_frame_t *out);
/* round((1 - weight_b) * a + weight_b * b), then times intensity (rounded again); weight_b and
 * intensity outside [0, 1] are clamped (PEPFAP_CLAMPED). Errors as pepfap_expression_pep(). */
PEPFAP_CHECK pepfap_err_t pepfap_expression_blend(pepfap_expression_id_t a, pepfap_expression_id_t b,
                                                  pepfap_q14_t weight_b, pepfap_q14_t intensity,
                                                  pepfap_pep_frame_t *out);
const char *pepfap_expression_name(pepfap_expression_id_t id); /* "joy"; NULL if out of range */
/* Case-insensitive lookup of a name. */
PEPFAP_CHECK pepfap_err_t pepfap_expression_find(const char *name, pepfap_expression_id_t *id);

#ifdef __cplusplus
}
#endif

#include "pepfap_fba_enc.h"
#include "pepfap_fba_dec.h"
#include "pepfap_servo.h"

#endif /* PEPFAP_H */
