/* SPDX-License-Identifier: Zlib */
/*
 * face3d: a low-poly 3-D head of our own, generated from the MPEG-4 feature points of the 2-D
 * preview face (tools/pepfap/face.c), and its deformation by FAPs.
 *
 * Coordinates are face units (about 1 mm), the same frame as face.c: x to the viewer's right
 * (the face's own left, so every "left" point has x > 100), y DOWN, z toward the viewer.
 *
 * The head is one skin surface (a grid over the whole head, cut along the mouth line and the two
 * eye lines so that the lips and the eyelids can part) plus rigid or separate parts: two eyeballs,
 * upper and lower teeth, a tongue, two ears, two eyebrows (ribbons on the skin) and the neck.
 *
 * A FAP moves the mesh the standard way: the vertex of its feature point moves by value x FAPU
 * along the FAP's direction (mpeg4-fap-coding.md section 2), nearby vertices follow with a smooth
 * falloff (1 - t^2)^2, and the falloff never crosses the mouth line (upper lip FAPs move only the
 * upper side, lower lip FAPs only the lower side) nor an eye line (a lid FAP moves only its lid).
 * Where the falloffs of several FAPs moving along one axis overlap, a vertex takes their weighted
 * mean scaled by 1 - prod(1 - w) (so neighbouring feature points, say a brow's inner and middle
 * points, keep about their own displacements, the skin between interpolates, and two FAPs at
 * nearly one point, such as a lip's inner and outer corner, do not move it twice).
 * Rigid parts: the eyeballs rotate about their centres (yaw, pitch), the jaw (lower teeth, tongue,
 * chin, lower lip, with a smooth blend into the cheeks) rotates about the jaw joint for open_jaw
 * so that the chin 2.1 goes down by exactly value x MNS, and the whole head (not the neck) turns
 * for head_pitch/yaw/roll about the top of the neck.
 *
 * No libc and no <math.h> (own sin/cos, __builtin_sqrtf): the same file builds freestanding for
 * WebAssembly (face3d/wasm.c, mk/face3d.mk). All state is in the caller's face3d_t.
 */
#ifndef PEPFAP_FACE3D_H
#define PEPFAP_FACE3D_H

#include <stddef.h>
#include <stdint.h>

#include "face.h"

#define FACE3D_MAX_VERTS 16384
#define FACE3D_MAX_TRIS 32768
#define FACE3D_NUM_FAPS 68

/* What a vertex belongs to. */
typedef enum {
    FACE3D_SKIN = 0,
    FACE3D_BROW_PART,  /* eyebrow ribbon: deforms as the skin under it */
    FACE3D_EYE_L,      /* eyeballs: rigid */
    FACE3D_EYE_R,
    FACE3D_TEETH_U,    /* fixed to the skull */
    FACE3D_TEETH_L,    /* on the jaw */
    FACE3D_TONGUE,     /* on the jaw */
    FACE3D_EAR_L,      /* rigid, moved by FAPs 65-68 */
    FACE3D_EAR_R,
    FACE3D_NECK,       /* does not turn with the head */
    FACE3D_NUM_PARTS
} face3d_part_t;

/* Which side of a cut a skin vertex is on (corners of a cut are on both sides). */
#define FACE3D_MOUTH_UP 0x01u
#define FACE3D_MOUTH_LO 0x02u
#define FACE3D_EYEL_UP 0x04u
#define FACE3D_EYEL_LO 0x08u
#define FACE3D_EYER_UP 0x10u
#define FACE3D_EYER_LO 0x20u

typedef struct {
    uint32_t nverts, ntris;
    float pos0[FACE3D_MAX_VERTS][3]; /* neutral */
    float pos[FACE3D_MAX_VERTS][3];  /* after face3d_deform() */
    float nrm[FACE3D_MAX_VERTS][3];  /* unit normals of pos (face3d_normals()) */
    uint8_t col[FACE3D_MAX_VERTS][4]; /* RGB albedo; [3] = shininess 0..255 */
    uint8_t part[FACE3D_MAX_VERTS];
    uint8_t side[FACE3D_MAX_VERTS];
    float jaw_w[FACE3D_MAX_VERTS];   /* how much the vertex follows the jaw (0..1) */
    float lid_w[FACE3D_MAX_VERTS];   /* how much it lies on the lid sphere of its eye (0..1) */
    uint32_t weld[FACE3D_MAX_VERTS]; /* vertex whose normal it shares (colour seams), itself else */
    uint32_t tri[FACE3D_MAX_TRIS][3]; /* counter-clockwise seen from outside */
    uint32_t fp[FACE_NUM_POINTS];    /* the vertex of each feature point (face.h ids) */
    face_fapu_t fapu;                /* FAP units measured on the neutral feature points */
    float eye_c[2][3];               /* eyeball centres [left, right] */
    float eye_r;                     /* eyeball radius */
    float lid_r;                     /* radius of the lid sphere around each eyeball centre */
    float pupil_r0, iris_r;          /* neutral pupil radius, iris radius (face units) */
    float jaw_pivot[3], head_pivot[3];
    float jaw_angle;                 /* radians, after the last face3d_deform() */
    /* per eyeball vertex: angle from the front pole and whether it is on a pupil ring */
    uint32_t eye_first[2], eye_count[2];
    float eye_theta[2][512], eye_phi[2][512];
    uint8_t eye_pupil[2][512];       /* 0: fixed ring; else ring k of the pupil (theta = k/2 x pupil angle) */
    float acc[FACE3D_MAX_VERTS][9];  /* face3d_deform()'s scratch per axis: sum w d, sum w, prod (1 - w) */
    /* the eyebrow ribbons ride on the skin: each vertex sits at fixed barycentric coordinates of
     * a skin triangle, lifted along its normal */
    uint32_t brow_first, brow_count;
    uint32_t brow_tri[64];
    float brow_bary[64][3];
} face3d_t;

/* Builds the neutral head into m (pos = pos0, normals computed). Returns 0, or -1 if the mesh
 * does not fit (a programming error). */
int face3d_build(face3d_t *m);

/* Poses m->pos from m->pos0 for the FAPs: values[n-1] = FAP n in FAP units, mask bit
 * ((n-1)&7) of mask[(n-1)>>3] = FAP n present (an unmasked FAP counts as 0; values or mask NULL:
 * neutral). FAPs 1, 2 (viseme, expression) and 43-47 (tongue) are not shown. Recomputes normals. */
void face3d_deform(face3d_t *m, const int32_t *values, const uint8_t *mask);

/* Recomputes m->nrm from m->pos (area-weighted, shared across welded colour seams). */
void face3d_normals(face3d_t *m);

/* The feature point and unit of FAP n as this model applies it: the FDP (face.h id) moved, the
 * unit size in face units per FAP unit, and the direction (x, y, z) of a positive value (for
 * open_jaw, 3: the chin 2.1 goes down by exactly value x MNS, and also back, as the jaw turns).
 * Returns 0, or -1 for FAPs 1, 2, 23-30 (eyeball angles, thrust and pupils: about the eyeball's
 * centre), 43-47 (tongue: not shown) and 48-50 (head angles). For tests and documentation. */
int face3d_fap_point(const face3d_t *m, unsigned n, unsigned *fdp, float *unit, float dir[3]);

#endif /* PEPFAP_FACE3D_H */
