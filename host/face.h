/* SPDX-License-Identifier: Zlib */
/*
 * The preview face: a 2-D front view of an MPEG-4 face, moved by FAPs, drawn as SVG text.
 *
 * The model is a neutral face given by MPEG-4 feature points (FDP numbers such as 2.1 chin, 3.5
 * left pupil, 8.3 left outer lip corner) in face units (about 1 mm; SVG user units, x to the
 * viewer's right, y DOWN). The face's own left is the viewer's right, so every "left" point has
 * x > FACE_CENTER_X. The FAPU are measured on this neutral face exactly as section 3 of
 * mpeg4-fap-coding.md defines them (e.g. MNS0 = 9.15.y - 2.2.y), and each FAP moves its point(s)
 * by value x FAPU in the direction of the FAP table. Depth (z, toward the viewer) carries the
 * forward motions (push_b_lip, push_t_lip, thrust_jaw); the SVG shows it in a side-profile inset.
 *
 * This file and face.c use no libc and no <math.h> (only <stddef.h>/<stdint.h> types), so the
 * same code builds freestanding for WebAssembly (the expression editor shows the same face).
 */
#ifndef PEPFAP_FACE_H
#define PEPFAP_FACE_H

#include <stddef.h>
#include <stdint.h>

#include "pepfap.h"

#define FACE_CENTER_X 100.0f /* the face's midline */
#define FACE_WIDTH 232       /* SVG size of one face with its profile inset and label */
#define FACE_WIDTH_NO_PROFILE 200
#define FACE_HEIGHT 244

/* Feature points. FACE_P_a_b is MPEG-4 FDP a.b; the rest are drawing points of this model. */
typedef enum {
    FACE_P_2_1 = 0, /* chin bottom (gnathion) */
    FACE_P_2_2,     /* inner upper lip, middle */
    FACE_P_2_3,     /* inner lower lip, middle */
    FACE_P_2_4,     /* inner lip corner, face's left */
    FACE_P_2_5,     /* inner lip corner, face's right */
    FACE_P_2_6,     /* inner upper lip, left middle */
    FACE_P_2_7,     /* inner upper lip, right middle */
    FACE_P_2_8,     /* inner lower lip, left middle */
    FACE_P_2_9,     /* inner lower lip, right middle */
    FACE_P_2_10,    /* chin boss (drawn as the chin crease) */
    FACE_P_2_11,    /* chin, left corner */
    FACE_P_2_12,    /* chin, right corner */
    FACE_P_2_13,    /* jaw angle, left */
    FACE_P_2_14,    /* jaw angle, right */
    FACE_P_3_1,     /* upper eyelid middle, left eye */
    FACE_P_3_2,     /* upper eyelid middle, right eye */
    FACE_P_3_3,     /* lower eyelid middle, left eye */
    FACE_P_3_4,     /* lower eyelid middle, right eye */
    FACE_P_3_5,     /* centre of the left iris/pupil (moves with the eyeball's yaw and pitch) */
    FACE_P_3_6,     /* centre of the right iris/pupil */
    FACE_P_3_7,     /* left eye, outer corner */
    FACE_P_3_8,     /* right eye, outer corner */
    FACE_P_3_11,    /* left eye, inner corner */
    FACE_P_3_12,    /* right eye, inner corner */
    FACE_P_4_1,     /* left eyebrow, inner end */
    FACE_P_4_2,     /* right eyebrow, inner end */
    FACE_P_4_3,     /* left eyebrow, middle */
    FACE_P_4_4,     /* right eyebrow, middle */
    FACE_P_4_5,     /* left eyebrow, outer end */
    FACE_P_4_6,     /* right eyebrow, outer end */
    FACE_P_5_1,     /* left cheek contour (on the head outline) */
    FACE_P_5_2,     /* right cheek contour */
    FACE_P_5_3,     /* left cheekbone (drawn as the cheek's blush) */
    FACE_P_5_4,     /* right cheekbone */
    FACE_P_8_1,     /* outer upper lip, middle */
    FACE_P_8_2,     /* outer lower lip, middle */
    FACE_P_8_3,     /* outer lip corner, face's left */
    FACE_P_8_4,     /* outer lip corner, face's right */
    FACE_P_8_5,     /* outer upper lip, left middle (peak of the upper lip) */
    FACE_P_8_6,     /* outer upper lip, right middle */
    FACE_P_8_7,     /* outer lower lip, left middle */
    FACE_P_8_8,     /* outer lower lip, right middle */
    FACE_P_9_1,     /* left nostril wing */
    FACE_P_9_2,     /* right nostril wing */
    FACE_P_9_3,     /* nose tip */
    FACE_P_9_15,    /* nose base, middle (subnasale) */
    FACE_P_EAR_L,   /* centre of the left ear */
    FACE_P_EAR_R,   /* centre of the right ear */
    FACE_P_HEAD_TOP,  /* top of the head outline (fixed to the skull) */
    FACE_P_TEMPLE_L,  /* head outline at the temples */
    FACE_P_TEMPLE_R,
    FACE_P_ZYGO_L,    /* head outline at the cheekbones */
    FACE_P_ZYGO_R,
    FACE_NUM_POINTS
} face_point_id_t;

typedef struct {
    float x, y, z; /* face units; y down; z toward the viewer (0 = neutral depth) */
} face_point_t;

/* A posed face: every point after the FAPs, plus the quantities that are not positions. */
typedef struct {
    face_point_t p[FACE_NUM_POINTS];
    float iris_rx[2], iris_ry[2]; /* iris ellipse radii [left, right]: foreshortened by rotation */
    float pupil_r[2];             /* pupil radius [left, right] (dilate_*_pupil) */
    float head_roll_deg;          /* head_roll as an SVG rotation (positive = clockwise on screen) */
} face_points_t;

/* FAP units of this face: face units per FAP unit (base distance / 1024), from its neutral points. */
typedef struct {
    float irisd, es, ens, mns, mw;
} face_fapu_t;

void face_fapu(face_fapu_t *out);

/* The neutral face (frame NULL) or the face posed by `frame`. Only masked FAPs count (an unmasked
 * value is 0). FAPs the model does not show (tongue 43-47, eyeball thrust 27/28) are ignored. */
pepfap_err_t face_points(const pepfap_fap_frame_t *frame, face_points_t *out);

typedef struct {
    const char *id;    /* prefix of the ids (clip paths) in the output; must be unique per face in
                          one document, letters/digits/-/_ only; NULL: "face" */
    const char *label; /* text under the face (XML-escaped on output); NULL: none */
    int standalone;    /* 1: a complete SVG document; 0: one <g> element to embed */
    float x, y;        /* placement of the <g> (contact sheets); ignored when standalone */
    float scale;       /* 1: FACE_WIDTH x FACE_HEIGHT units */
    int profile;       /* 1: draw the side-profile inset (forward motions of lips and jaw) */
} face_style_t;

void face_style_default(face_style_t *style); /* standalone, scale 1, profile on, no label */

/*
 * Writes the SVG of the face posed by `frame` (NULL: neutral) into buf and NUL-terminates it.
 * Returns the length written (without the NUL), or a negative pepfap_err_t:
 * PEPFAP_ERR_BUF_SMALL if buf cannot hold it all (buf then holds an empty string when cap > 0).
 * Sizing mode: with buf == NULL (cap ignored) it returns the length that would be written.
 * A face needs about 8 KB; FACE_SVG_MAX is a safe capacity.
 */
/* Length (1..4) of the well-formed UTF-8 character at text, 0 at the NUL or where the bytes are
 * not UTF-8 (overlongs, surrogates, > U+10FFFF, U+FFFE/FFFF). Text written into SVG or HTML goes
 * through it: a byte that is not UTF-8 becomes '?', so the document stays well-formed. */
size_t face_utf8_len(const char *text);

#define FACE_SVG_MAX 16384
long face_svg(const pepfap_fap_frame_t *frame, const face_style_t *style, char *buf, size_t cap);

#endif /* PEPFAP_FACE_H */
