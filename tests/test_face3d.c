/* SPDX-License-Identifier: Zlib */
/*
 * The 3-D head (face3d/face3d.c): the neutral face is the undeformed mesh; each FAP alone moves
 * the vertex of its feature point by value x FAPU along the FAP table's direction and leaves the
 * other regions still (the mouth line and the eye lines keep the lips and lids apart); eyelid
 * FAPs do not move the eyeballs; the jaw, eyeballs and head turn rigidly; the FAPU measured on
 * the mesh follow their definition; normals are unit length after a deformation.
 *
 * Expected feature points and directions come from the FAP table
 * (ref/spec/mpeg4-fap-coding.md, section 2) and are written here by hand in face.h axes:
 * "up" = y decreases, "down" = y increases, the face's own "left" = x increases, "right" = x
 * decreases, "forward" = z increases (toward the viewer).
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "face.h"
#include "face3d.h"
#include "pepfap.h"
#include "raster.h"

enum { X, Y, Z };
#define UP Y, -1
#define DOWN Y, +1
#define LEFT X, +1
#define RIGHT X, -1
#define FORWARD Z, +1

enum { IRISD, ES, ENS, MNS, MW };
enum { ANY, UPPER_LIP, LOWER_LIP, UPPER_LID_L, UPPER_LID_R, LOWER_LID_L, LOWER_LID_R, EAR };

typedef struct {
    unsigned fap;
    int point;
    int axis, sign;
    int unit;
    int region;
} fap_case_t;

/* Every FAP that translates a feature point (the table's FDP, direction and unit). */
static const fap_case_t cases[] = {
    {4, FACE_P_2_2, DOWN, MNS, UPPER_LIP},    {5, FACE_P_2_3, UP, MNS, LOWER_LIP},
    {6, FACE_P_2_4, LEFT, MW, ANY},           {7, FACE_P_2_5, RIGHT, MW, ANY},
    {8, FACE_P_2_6, DOWN, MNS, UPPER_LIP},    {9, FACE_P_2_7, DOWN, MNS, UPPER_LIP},
    {10, FACE_P_2_8, UP, MNS, LOWER_LIP},     {11, FACE_P_2_9, UP, MNS, LOWER_LIP},
    {12, FACE_P_2_4, UP, MNS, ANY},           {13, FACE_P_2_5, UP, MNS, ANY},
    {16, FACE_P_2_3, FORWARD, MNS, LOWER_LIP}, {17, FACE_P_2_2, FORWARD, MNS, UPPER_LIP},
    {18, FACE_P_2_10, UP, MNS, LOWER_LIP},
    {19, FACE_P_3_1, DOWN, IRISD, UPPER_LID_L}, {20, FACE_P_3_2, DOWN, IRISD, UPPER_LID_R},
    {21, FACE_P_3_3, UP, IRISD, LOWER_LID_L},   {22, FACE_P_3_4, UP, IRISD, LOWER_LID_R},
    {31, FACE_P_4_1, UP, ENS, ANY}, {32, FACE_P_4_2, UP, ENS, ANY}, {33, FACE_P_4_3, UP, ENS, ANY},
    {34, FACE_P_4_4, UP, ENS, ANY}, {35, FACE_P_4_5, UP, ENS, ANY}, {36, FACE_P_4_6, UP, ENS, ANY},
    {37, FACE_P_4_3, RIGHT, ES, ANY}, {38, FACE_P_4_4, LEFT, ES, ANY},
    {39, FACE_P_5_1, LEFT, ES, ANY}, {40, FACE_P_5_2, RIGHT, ES, ANY},
    {41, FACE_P_5_3, UP, ENS, ANY}, {42, FACE_P_5_4, UP, ENS, ANY},
    {51, FACE_P_8_1, DOWN, MNS, UPPER_LIP}, {52, FACE_P_8_2, UP, MNS, LOWER_LIP},
    {53, FACE_P_8_3, LEFT, MW, ANY},          {54, FACE_P_8_4, RIGHT, MW, ANY},
    {55, FACE_P_8_5, DOWN, MNS, UPPER_LIP},   {56, FACE_P_8_6, DOWN, MNS, UPPER_LIP},
    {57, FACE_P_8_7, UP, MNS, LOWER_LIP},     {58, FACE_P_8_8, UP, MNS, LOWER_LIP},
    {59, FACE_P_8_3, UP, MNS, ANY},           {60, FACE_P_8_4, UP, MNS, ANY},
    {61, FACE_P_9_1, LEFT, ENS, ANY},         {62, FACE_P_9_2, RIGHT, ENS, ANY},
    {63, FACE_P_9_3, UP, ENS, ANY},           {64, FACE_P_9_3, RIGHT, ENS, ANY},
    {65, FACE_P_EAR_L, UP, ENS, EAR},         {66, FACE_P_EAR_R, UP, ENS, EAR},
    {67, FACE_P_EAR_L, LEFT, ENS, EAR},       {68, FACE_P_EAR_R, RIGHT, ENS, EAR},
};

static face3d_t *mesh;

static int setup(void **state)
{
    (void)state;
    mesh = malloc(sizeof *mesh);
    return mesh && face3d_build(mesh) == 0 ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    free(mesh);
    return 0;
}

typedef struct {
    int32_t value[FACE3D_NUM_FAPS];
    uint8_t mask[9];
} frame_t;

static void frame_one(frame_t *f, unsigned n, int32_t v)
{
    memset(f, 0, sizeof *f);
    f->value[n - 1] = v;
    f->mask[(n - 1) >> 3] = (uint8_t)(1u << ((n - 1) & 7u));
}

static float moved(uint32_t i, int axis) { return mesh->pos[i][axis] - mesh->pos0[i][axis]; }
static float moved_len(uint32_t i)
{
    float dx = moved(i, X), dy = moved(i, Y), dz = moved(i, Z);
    return sqrtf(dx * dx + dy * dy + dz * dz);
}
static float dist0(uint32_t a, uint32_t b)
{
    float d = 0;
    int k;
    for (k = 0; k < 3; k++)
        d += (mesh->pos0[a][k] - mesh->pos0[b][k]) * (mesh->pos0[a][k] - mesh->pos0[b][k]);
    return sqrtf(d);
}
static float dist(uint32_t a, uint32_t b)
{
    float d = 0;
    int k;
    for (k = 0; k < 3; k++)
        d += (mesh->pos[a][k] - mesh->pos[b][k]) * (mesh->pos[a][k] - mesh->pos[b][k]);
    return sqrtf(d);
}

/* FAPU by their definition (section 3), measured on the mesh's own feature point vertices; y
 * grows downward here, so "a.y - b.y" of the spec (y up) is b - a. */
static float fapu_of(int unit)
{
    const face3d_t *m = mesh;
    const uint32_t *fp = m->fp;
    switch (unit) {
    case IRISD: return (m->pos0[fp[FACE_P_3_3]][Y] - m->pos0[fp[FACE_P_3_1]][Y]) / 1024.0f;
    case ES: return (m->pos0[fp[FACE_P_3_5]][X] - m->pos0[fp[FACE_P_3_6]][X]) / 1024.0f;
    case ENS: return (m->pos0[fp[FACE_P_9_15]][Y] - m->pos0[fp[FACE_P_3_5]][Y]) / 1024.0f;
    case MNS: return (m->pos0[fp[FACE_P_2_2]][Y] - m->pos0[fp[FACE_P_9_15]][Y]) / 1024.0f;
    default: return (m->pos0[fp[FACE_P_8_3]][X] - m->pos0[fp[FACE_P_8_4]][X]) / 1024.0f;
    }
}

static void test_neutral_is_the_undeformed_mesh(void **state)
{
    frame_t f;
    uint32_t i;
    (void)state;
    assert_true(mesh->nverts > 5000 && mesh->ntris > 10000);
    face3d_deform(mesh, NULL, NULL);
    for (i = 0; i < mesh->nverts; i++)
        assert_true(memcmp(mesh->pos[i], mesh->pos0[i], sizeof mesh->pos[i]) == 0);
    /* all FAPs present at 0 */
    memset(&f, 0, sizeof f);
    memset(f.mask, 0xFF, sizeof f.mask);
    face3d_deform(mesh, f.value, f.mask);
    for (i = 0; i < mesh->nverts; i++)
        assert_true(memcmp(mesh->pos[i], mesh->pos0[i], sizeof mesh->pos[i]) == 0);
    /* values without their mask bits count as 0 */
    for (i = 0; i < FACE3D_NUM_FAPS; i++)
        f.value[i] = 500;
    memset(f.mask, 0, sizeof f.mask);
    face3d_deform(mesh, f.value, f.mask);
    for (i = 0; i < mesh->nverts; i++)
        assert_true(memcmp(mesh->pos[i], mesh->pos0[i], sizeof mesh->pos[i]) == 0);
}

static void test_fapu_follow_the_definition(void **state)
{
    (void)state;
    /* face.c's neutral face: lids 92.5 / 102.5, pupils 74 / 126, 3.5.y 97.5, 9.15.y 138,
     * 2.2.y 158, corners 79 / 121 (hand-read from its table) */
    assert_float_equal(fapu_of(IRISD) * 1024.0f, 10.0f, 1e-4);
    assert_float_equal(fapu_of(ES) * 1024.0f, 52.0f, 1e-4);
    assert_float_equal(fapu_of(ENS) * 1024.0f, 40.5f, 1e-4);
    assert_float_equal(fapu_of(MNS) * 1024.0f, 20.0f, 1e-4);
    assert_float_equal(fapu_of(MW) * 1024.0f, 42.0f, 1e-4);
    assert_float_equal(mesh->fapu.irisd, fapu_of(IRISD), 1e-7);
    assert_float_equal(mesh->fapu.es, fapu_of(ES), 1e-7);
    assert_float_equal(mesh->fapu.ens, fapu_of(ENS), 1e-7);
    assert_float_equal(mesh->fapu.mns, fapu_of(MNS), 1e-7);
    assert_float_equal(mesh->fapu.mw, fapu_of(MW), 1e-7);
    /* the lips touch and the lids are apart in the neutral face */
    assert_true(memcmp(mesh->pos0[mesh->fp[FACE_P_2_2]], mesh->pos0[mesh->fp[FACE_P_2_3]], 12) == 0);
    assert_true(mesh->fp[FACE_P_2_2] != mesh->fp[FACE_P_2_3]);
}

/* Vertices a FAP of this region must never move. */
static int must_stay(const fap_case_t *c, uint32_t i)
{
    const face3d_t *m = mesh;
    const float *p = m->pos0[i];
    const float *fp = m->pos0[m->fp[c->point]];
    float dx = p[X] - fp[X], dy = p[Y] - fp[Y], dz = p[Z] - fp[Z];
    uint8_t part = m->part[i];
    if (c->region == EAR)
        return part != (c->point == FACE_P_EAR_L ? FACE3D_EAR_L : FACE3D_EAR_R);
    if (part != FACE3D_SKIN && part != FACE3D_BROW_PART)
        return 1; /* eyeballs, teeth, tongue, ears, neck */
    if (dx * dx + dy * dy + dz * dz > 45.0f * 45.0f)
        return 1; /* far away */
    switch (c->region) {
    case UPPER_LIP: /* nothing below the mouth line, and not the lower lip's points on it */
        return p[Y] > 158.6f || i == m->fp[FACE_P_2_3] || i == m->fp[FACE_P_2_8] || i == m->fp[FACE_P_2_9];
    case LOWER_LIP:
        return (p[Y] < 157.9f && fabsf(p[X] - 100.0f) < 30.0f) || i == m->fp[FACE_P_2_2] ||
               i == m->fp[FACE_P_2_6] || i == m->fp[FACE_P_2_7];
    case UPPER_LID_L: case UPPER_LID_R: /* nothing below the eye line; not the lower lid */
        return p[Y] > 97.6f || i == m->fp[FACE_P_3_3] || i == m->fp[FACE_P_3_4];
    case LOWER_LID_L: case LOWER_LID_R:
        return p[Y] < 96.4f || i == m->fp[FACE_P_3_1] || i == m->fp[FACE_P_3_2];
    default:
        return 0;
    }
}

static void test_each_fap_moves_its_point_and_only_its_region(void **state)
{
    size_t k;
    (void)state;
    for (k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        const fap_case_t *c = &cases[k];
        int32_t values[2] = {300, -200};
        int s;
        for (s = 0; s < 2; s++) {
            frame_t f;
            uint32_t fv = mesh->fp[c->point], i, bad = 0, stayed = 0;
            float want = (float)values[s] * fapu_of(c->unit) * (float)c->sign;
            int other;
            unsigned fdp;
            float unit, dir[3];
            char what[80];
            snprintf(what, sizeof what, "FAP %u = %d", c->fap, values[s]);
            frame_one(&f, c->fap, values[s]);
            face3d_deform(mesh, f.value, f.mask);
            if (fabsf(moved(fv, c->axis) - want) > 1e-3f * fabsf(want) + 1e-4f)
                fail_msg("%s: its point moved %g along its axis, expected %g", what,
                         (double)moved(fv, c->axis), (double)want);
            for (other = 0; other < 3; other++) {
                /* a lid slides over the eyeball: it may also move in depth */
                if (other == c->axis || (other == Z && c->region >= UPPER_LID_L && c->region <= LOWER_LID_R))
                    continue;
                if (fabsf(moved(fv, other)) > 1e-4f)
                    fail_msg("%s: its point moved %g on axis %d", what, (double)moved(fv, other), other);
            }
            for (i = 0; i < mesh->nverts; i++) {
                if (!must_stay(c, i))
                    continue;
                stayed++;
                if (moved_len(i) > 1e-5f && bad++ < 3)
                    print_message("%s: vertex %u (part %u at %.1f %.1f %.1f) moved %g\n", what, i,
                                  mesh->part[i], (double)mesh->pos0[i][0], (double)mesh->pos0[i][1],
                                  (double)mesh->pos0[i][2], (double)moved_len(i));
            }
            if (bad)
                fail_msg("%s: %u vertices outside its region moved", what, bad);
            assert_true(stayed > 1000);
            /* the model says the same about itself */
            assert_int_equal(face3d_fap_point(mesh, c->fap, &fdp, &unit, dir), 0);
            assert_int_equal(fdp, (unsigned)c->point);
            assert_float_equal(unit, fapu_of(c->unit), 1e-7);
            assert_float_equal(dir[c->axis], (float)c->sign, 0);
        }
    }
}

static void test_lips_are_apart_across_the_mouth_line(void **state)
{
    /* every upper-lip FAP at once: no vertex below the mouth line moves, and the other way round */
    static const unsigned upper[] = {4, 8, 9, 17, 51, 55, 56}, lower[] = {5, 10, 11, 16, 18, 52, 57, 58};
    frame_t f;
    size_t k;
    uint32_t i, below = 0, above = 0;
    (void)state;
    memset(&f, 0, sizeof f);
    for (k = 0; k < sizeof upper / sizeof upper[0]; k++) {
        f.value[upper[k] - 1] = 400;
        f.mask[(upper[k] - 1) >> 3] |= (uint8_t)(1u << ((upper[k] - 1) & 7u));
    }
    face3d_deform(mesh, f.value, f.mask);
    assert_true(moved_len(mesh->fp[FACE_P_2_2]) > 1.0f);
    assert_true(moved_len(mesh->fp[FACE_P_2_3]) == 0.0f); /* the same place, the other lip */
    for (i = 0; i < mesh->nverts; i++)
        if (mesh->pos0[i][Y] > 158.6f) {
            below++;
            assert_true(moved_len(i) == 0.0f);
        }
    memset(&f, 0, sizeof f);
    for (k = 0; k < sizeof lower / sizeof lower[0]; k++) {
        f.value[lower[k] - 1] = 400;
        f.mask[(lower[k] - 1) >> 3] |= (uint8_t)(1u << ((lower[k] - 1) & 7u));
    }
    face3d_deform(mesh, f.value, f.mask);
    assert_true(moved_len(mesh->fp[FACE_P_2_3]) > 1.0f);
    assert_true(moved_len(mesh->fp[FACE_P_2_2]) == 0.0f);
    for (i = 0; i < mesh->nverts; i++)
        if (mesh->pos0[i][Y] < 157.9f && mesh->part[i] != FACE3D_NECK) {
            above++;
            assert_true(moved_len(i) == 0.0f);
        }
    assert_true(below > 500 && above > 5000);
}

static void test_lids_close_and_do_not_move_the_eyeballs(void **state)
{
    frame_t f;
    uint32_t i;
    (void)state;
    /* a full close (1024 IRISD = the lid distance) brings the upper lid onto the lower one */
    memset(&f, 0, sizeof f);
    f.value[18] = 1024;
    f.value[19] = 1024;
    f.mask[2] = 0x0C; /* FAPs 19, 20 */
    face3d_deform(mesh, f.value, f.mask);
    assert_float_equal(mesh->pos[mesh->fp[FACE_P_3_1]][Y], mesh->pos0[mesh->fp[FACE_P_3_3]][Y], 1e-3);
    assert_float_equal(mesh->pos[mesh->fp[FACE_P_3_2]][Y], mesh->pos0[mesh->fp[FACE_P_3_4]][Y], 1e-3);
    for (i = 0; i < mesh->nverts; i++)
        if (mesh->part[i] == FACE3D_EYE_L || mesh->part[i] == FACE3D_EYE_R)
            assert_true(moved_len(i) == 0.0f);
    /* all four lids at once */
    f.value[20] = 600;
    f.value[21] = 600;
    f.mask[2] = 0x3C;
    face3d_deform(mesh, f.value, f.mask);
    for (i = 0; i < mesh->nverts; i++)
        if (mesh->part[i] == FACE3D_EYE_L || mesh->part[i] == FACE3D_EYE_R)
            assert_true(moved_len(i) == 0.0f);
}

/* The vertices of a part keep their distances (sampled pairs). */
static void assert_rigid(uint8_t part, uint32_t extra)
{
    uint32_t idx[64], n = 0, i, j;
    for (i = 0; i < mesh->nverts && n < 63; i += 7)
        if (mesh->part[i] == part)
            idx[n++] = i;
    if (extra != 0xFFFFFFFFu)
        idx[n++] = extra;
    assert_true(n > 4);
    for (i = 0; i < n; i++)
        for (j = i + 1; j < n; j++)
            assert_float_equal(dist(idx[i], idx[j]), dist0(idx[i], idx[j]), 2e-3);
}

static void test_jaw_rotates_rigidly(void **state)
{
    frame_t f;
    uint32_t chin = mesh->fp[FACE_P_2_1], i;
    float d = 500.0f * fapu_of(MNS);
    (void)state;
    frame_one(&f, 3, 500);
    face3d_deform(mesh, f.value, f.mask);
    assert_float_equal(moved(chin, Y), d, 1e-3);         /* down by value x MNS */
    assert_true(moved(chin, Z) < -0.5f);                  /* a rotation: it also goes back */
    assert_float_equal(moved(chin, X), 0.0f, 1e-5);
    assert_rigid(FACE3D_TEETH_L, chin);                   /* lower teeth + chin: one rigid body */
    assert_rigid(FACE3D_TONGUE, 0xFFFFFFFFu);
    assert_true(moved(mesh->fp[FACE_P_2_3], Y) > 0.8f * d); /* the lower lip goes with the jaw */
    assert_true(moved_len(mesh->fp[FACE_P_2_2]) == 0.0f);  /* the upper lip does not */
    for (i = 0; i < mesh->nverts; i++) {
        uint8_t p = mesh->part[i];
        if (p == FACE3D_TEETH_U || p == FACE3D_EYE_L || p == FACE3D_EYE_R || p == FACE3D_NECK ||
            p == FACE3D_EAR_L || p == FACE3D_EAR_R || (p == FACE3D_SKIN && mesh->pos0[i][Y] < 135.0f))
            assert_true(moved_len(i) == 0.0f);
    }
    /* negative values (open_jaw is unidirectional) do not close past neutral */
    frame_one(&f, 3, -300);
    face3d_deform(mesh, f.value, f.mask);
    assert_true(moved_len(chin) == 0.0f);
    /* thrust_jaw: forward; shift_jaw: to the face's right */
    frame_one(&f, 14, 200);
    face3d_deform(mesh, f.value, f.mask);
    assert_float_equal(moved(chin, Z), 200.0f * fapu_of(MNS), 1e-4);
    assert_rigid(FACE3D_TEETH_L, chin);
    frame_one(&f, 15, 300);
    face3d_deform(mesh, f.value, f.mask);
    assert_float_equal(moved(chin, X), -300.0f * fapu_of(MW), 1e-4);
    assert_float_equal(moved(chin, Y), 0.0f, 1e-5);
}

static void test_eyeballs_rotate_rigidly(void **state)
{
    frame_t f;
    uint32_t pl = mesh->fp[FACE_P_3_5], pr = mesh->fp[FACE_P_3_6], i;
    float r = mesh->pos0[pl][Z] - mesh->eye_c[0][Z];
    (void)state;
    assert_true(r > 5.0f);
    frame_one(&f, 23, 20000); /* yaw_l_eyeball 0.2 rad to the left */
    face3d_deform(mesh, f.value, f.mask);
    assert_float_equal(moved(pl, X), r * sinf(0.2f), 1e-3);
    assert_float_equal(moved(pl, Y), 0.0f, 1e-4);
    assert_rigid(FACE3D_EYE_L, 0xFFFFFFFFu);
    for (i = 0; i < mesh->nverts; i++)
        if (mesh->part[i] != FACE3D_EYE_L)
            assert_true(moved_len(i) == 0.0f);
    frame_one(&f, 26, 15000); /* pitch_r_eyeball 0.15 rad down */
    face3d_deform(mesh, f.value, f.mask);
    assert_float_equal(moved(pr, Y), r * sinf(0.15f), 1e-3);
    assert_float_equal(moved(pl, Y), 0.0f, 0);
    assert_rigid(FACE3D_EYE_R, 0xFFFFFFFFu);
    frame_one(&f, 24, -10000); /* yaw_r_eyeball: positive is left too; -0.1 rad = right */
    face3d_deform(mesh, f.value, f.mask);
    assert_true(moved(pr, X) < -0.5f);
    /* dilate_l_pupil: the pupil's edge ring widens, the eyeball's centre pole stays */
    frame_one(&f, 29, 100);
    face3d_deform(mesh, f.value, f.mask);
    assert_true(moved_len(pl) < 1e-5f);
    for (i = 0; i < mesh->nverts; i++)
        if (mesh->part[i] == FACE3D_EYE_R || mesh->part[i] == FACE3D_SKIN)
            assert_true(moved_len(i) == 0.0f);
}

static void test_head_turns_but_not_the_neck(void **state)
{
    frame_t f;
    uint32_t tip = mesh->fp[FACE_P_9_3], i;
    (void)state;
    frame_one(&f, 49, 30000); /* head_yaw 0.3 rad to the left */
    face3d_deform(mesh, f.value, f.mask);
    assert_true(moved(tip, X) > 10.0f);
    for (i = 0; i < mesh->nverts; i++)
        if (mesh->part[i] == FACE3D_NECK)
            assert_true(moved_len(i) == 0.0f);
    assert_rigid(FACE3D_SKIN, tip);
    frame_one(&f, 48, 20000); /* head_pitch down */
    face3d_deform(mesh, f.value, f.mask);
    assert_true(moved(tip, Y) > 5.0f);
    frame_one(&f, 50, 20000); /* head_roll to the right: the top of the head goes to -x */
    face3d_deform(mesh, f.value, f.mask);
    assert_true(moved(mesh->fp[FACE_P_4_1], X) < -1.0f);
}

static void test_normals_after_deformation(void **state)
{
    frame_t f;
    uint32_t i;
    (void)state;
    memset(&f, 0, sizeof f);
    f.value[2] = 700;
    f.value[11] = 300;
    f.value[12] = 300;
    f.mask[0] = 0x04;
    f.mask[1] = 0x18;
    face3d_deform(mesh, f.value, f.mask);
    for (i = 0; i < mesh->nverts; i++) {
        const float *n = mesh->nrm[i];
        float l = sqrtf(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        if (l != 0.0f) /* a grid pole has only degenerate triangles */
            assert_float_equal(l, 1.0f, 1e-3);
    }
    /* outward: the nose tip looks forward, the crown up, the left cheek to the left */
    assert_true(mesh->nrm[mesh->fp[FACE_P_9_3]][Z] > 0.5f);
    assert_true(mesh->nrm[mesh->fp[FACE_P_5_1]][X] > 0.3f);
    assert_true(mesh->nrm[mesh->fp[FACE_P_3_5]][Z] > 0.9f);
}

/* Skin triangles whose normal turned by more than 90 degrees (the skin folded over itself). */
static unsigned turned_over(void)
{
    uint32_t t;
    unsigned bad = 0;
    for (t = 0; t < mesh->ntris; t++) {
        const uint32_t *v = mesh->tri[t];
        float n0[3], n1[3];
        int k;
        if (mesh->part[v[0]] != FACE3D_SKIN)
            continue;
        for (k = 0; k < 2; k++) {
            float(*p)[3] = k ? mesh->pos : mesh->pos0;
            float e1[3], e2[3], *n = k ? n1 : n0;
            int c;
            for (c = 0; c < 3; c++) {
                e1[c] = p[v[1]][c] - p[v[0]][c];
                e2[c] = p[v[2]][c] - p[v[0]][c];
            }
            n[0] = e1[1] * e2[2] - e1[2] * e2[1];
            n[1] = e1[2] * e2[0] - e1[0] * e2[2];
            n[2] = e1[0] * e2[1] - e1[1] * e2[0];
        }
        bad += n0[0] * n1[0] + n0[1] * n1[1] + n0[2] * n1[2] < 0.0f;
    }
    return bad;
}

static void test_the_skin_does_not_fold(void **state)
{
    int e;
    (void)state;
    for (e = 0; e < PEPFAP_NUM_EXPRESSIONS; e++) {
        pepfap_pep_frame_t pep;
        pepfap_fap_frame_t f;
        unsigned bad;
        const char *name = pepfap_expression_name((pepfap_expression_id_t)e);
        assert_true(pepfap_expression_pep((pepfap_expression_id_t)e, PEPFAP_Q14_ONE, &pep) >= 0);
        assert_true(pep_to_fap(&pep, PEPFAP_SYMMETRY | PEPFAP_COUPLING, &f) >= 0);
        face3d_deform(mesh, f.value, f.mask);
        bad = turned_over();
        print_message("%s: %u skin triangles turned over\n", name, bad);
        /* the smile, sadness and surprise (strong corners, brows, an open mouth): none; the
         * knitted brows of the others may crease a few of the ~24000 (fear: 40 today) */
        if (!strcmp(name, "neutral") || !strcmp(name, "joy") || !strcmp(name, "sadness") || !strcmp(name, "surprise"))
            assert_int_equal(bad, 0);
        else
            assert_true(bad < 60);
    }
}

static void test_png_and_raster(void **state)
{
    const int w = 40, h = 44;
    uint8_t *rgb = calloc((size_t)(w * h * 3), 1), *png;
    float *z = malloc((size_t)(w * h) * sizeof *z);
    face3d_view_t v;
    size_t len;
    int k, lit = 0;
    (void)state;
    assert_non_null(rgb);
    assert_non_null(z);
    face3d_deform(mesh, NULL, NULL);
    face3d_view_default(&v);
    face3d_raster(mesh, &v, rgb, z, w, h);
    for (k = 0; k < w * h; k++)
        lit += rgb[3 * k] > 30;
    assert_true(lit > w * h / 4);  /* the head covers a good part of the picture */
    assert_true(rgb[0] == 0);      /* ... but not the corner */
    len = face3d_png(NULL, 0, rgb, w, h);
    png = malloc(len);
    assert_non_null(png);
    assert_int_equal(face3d_png(png, len, rgb, w, h), len);
    assert_int_equal(face3d_png(png, len - 1, rgb, w, h), 0);
    assert_memory_equal(png, "\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR", 16);
    /* stored deflate: the image bytes appear as they are, scanline after scanline */
    assert_int_equal(len, 8 + 25 + 12 + 2 + 5 + (size_t)h * (1 + 3 * (size_t)w) + 4 + 12);
    free(png);
    free(rgb);
    free(z);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_neutral_is_the_undeformed_mesh),
        cmocka_unit_test(test_fapu_follow_the_definition),
        cmocka_unit_test(test_each_fap_moves_its_point_and_only_its_region),
        cmocka_unit_test(test_lips_are_apart_across_the_mouth_line),
        cmocka_unit_test(test_lids_close_and_do_not_move_the_eyeballs),
        cmocka_unit_test(test_jaw_rotates_rigidly),
        cmocka_unit_test(test_eyeballs_rotate_rigidly),
        cmocka_unit_test(test_head_turns_but_not_the_neck),
        cmocka_unit_test(test_normals_after_deformation),
        cmocka_unit_test(test_the_skin_does_not_fold),
        cmocka_unit_test(test_png_and_raster),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
