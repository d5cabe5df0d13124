/* SPDX-License-Identifier: Zlib */
/*
 * Golden PEP -> FAP vectors (make test-cross: host, i686, s390x). Every preset of Table 4 with
 * the default options (symmetry + coupling) and with coupling off, two asymmetric / blended
 * frames, the key FAP of every PEP at -1, -0.5, 0, 0.5, 1, and the coupled PEPs: bit for bit.
 *
 * Where the numbers come from: the shipped tables (the tables/ CSV files) through eq. 1-4. They were
 * produced once by the library and checked (1) against an independent double-precision
 * evaluation of the CSV files (tests/test_pep.c, library_agrees_with_csv_reference: within one
 * FAP unit for every value) and (2) by hand for these entries (Q14: x * 16384, rounded; products
 * rounded to nearest, ties away from zero):
 *   joy, default options
 *     F12 = 0.74 -> 12124; 12124 * 480 / 16384 = 355.2 -> 355
 *     F6  : 3.4' = 5571 + (-0.3 * -0.34) = 5571 + round(4915 * 5571 / 16384 = 1671.2) = 7242;
 *           7242 * 230 / 16384 = 101.7 -> 102 (F7, F53, F54 alpha 1: 102)
 *     F19 : 2.1' = round(4915 * 12780 / 16384 = 3833.9) = 3834; 3834 * -450 / 16384 = -105.3 -> -105;
 *           F21 = 0.57 (9339) * -105 / 16384 = -59.9 -> -60
 *     F33 = 12780 * 270 / 16384 = 210.6 -> 211; F31 = 9830 * 211 / 16384 = 126.6 -> 127;
 *           F35 = 6554 * 211 / 16384 = 84.4 -> 84
 *     F16 = 3.3 -0.34: 5571 * -190 / 16384 = -64.6 -> -65
 *     F5  = 3.1 -0.02: 328 * 150 / 16384 = 3.0 -> 3; F4 = 8356 * 3 / 16384 = 1.5 -> 2; F55 -> 1
 *     F3  : 4.1' = round(8192 * -328 / 16384) = -164 < 0 -> t_minus 0 -> 0
 *   disgust, default options
 *     F25 = 12124 * 40000 / 16384 = 29599.6 -> 29600
 *     F19 : 2.1' = round(4915 * -12124 / 16384 = -3637.1) + round(-1638 * 12124 / 16384 = -1212.1)
 *           = -4849; 4849 * 1050 / 16384 = 310.8 -> 311
 *   sadness, default options
 *     F3  : 4.1' = -983 + round(8192 * 2294 / 16384 = 1147) = 164; 164 * 450 / 16384 = 4.5 -> 5
 *     F19 : 2.1' = round(-5407 * 14418 / 16384 = -4758.2) = -4758; 4758 * 1050 / 16384 = 304.9
 *           -> 305; F21 = 0.5 (key >= 0) * 305 = 152.5 -> 153
 *     F12 = 13435 * -270 / 16384 = -221.4 -> -221 (F13, F59, F60 alpha 1)
 *   anger, default options
 *     F31 = 12452 * -240 / 16384 = -182.4 -> -182; F35 = -12426 * -182 / 16384 = 138.0 -> 138;
 *     F33 = +14759 * -182 / 16384 = -163.9 -> -164 (paper 4.5 literal rule: F33 < 0 either way)
 */
#include <string.h>

#include "pepfap.h"
#include "vec.h"

#define ONE PEPFAP_Q14_ONE

/* the 40 FAPs of Table 2, in FAP order: the column order of the vectors below */
static const unsigned faps[40] = {3,  4,  5,  6,  7,  8,  9,  10, 11, 12, 13, 15, 16, 17,
                                  19, 20, 21, 22, 23, 24, 25, 26, 31, 32, 33, 34, 35, 36,
                                  37, 38, 51, 52, 53, 54, 55, 56, 57, 58, 59, 60};

/* presets at intensity 1, options PEPFAP_SYMMETRY | PEPFAP_COUPLING */
static const long golden_default[PEPFAP_NUM_EXPRESSIONS][40] = {
    {0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
     0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
     0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
     0, 0, 0, 0, 0, 0, 0, 0, 0, 0}, /* neutral */
    {0, 2, 3, 102, 102, 2, 2, 3, 3, 355,
     355, 0, -65, -65, -105, -105, -60, -60, 0, 0,
     0, 0, 127, 127, 211, 211, 84, 84, 0, 0,
     2, 3, 102, 102, 1, 1, 3, 3, 355, 355}, /* joy */
    {0, -13, -26, 0, 0, -13, -13, -26, -26, -92,
     -92, 0, 0, 0, 311, 311, 156, 156, 0, 0,
     29600, 29600, -130, -130, -163, -163, -51, -51, 198, 198,
     -13, -26, 0, 0, -9, -9, -26, -26, -92, -92}, /* disgust */
    {0, -59, -115, 0, 0, -59, -59, -115, -115, -92,
     -92, 0, 0, 0, -113, -113, -64, -64, 0, 0,
     0, 0, -182, -182, -164, -164, 138, 138, 220, 220,
     -59, -115, 0, 0, -41, -41, -115, -115, -92, -92}, /* anger */
    {5, -23, -45, 0, 0, -23, -23, -45, -45, -221,
     -221, 0, 0, 0, 305, 305, 153, 153, 0, 0,
     0, 0, 154, 154, -139, -139, -117, -117, 62, 62,
     -23, -45, 0, 0, -16, -16, -45, -45, -221, -221}, /* sadness */
    {216, -46, -90, 0, 0, -46, -46, -90, -90, -238,
     -238, 0, 0, 0, -241, -241, -137, -137, 0, 0,
     0, 0, 140, 140, -126, -126, -106, -106, 220, 220,
     -46, -90, 0, 0, -32, -32, -90, -90, -238, -238}, /* fear */
    {180, -144, -282, 41, 41, -144, -144, -282, -282, 298,
     298, 0, 0, 0, -100, -100, -57, -57, 0, 0,
     0, 0, 120, 120, 200, 200, 80, 80, 0, 0,
     -144, -282, 41, 41, -102, -102, -282, -282, 298, 298}, /* surprise */
    {0, 57, 111, -74, -74, 57, 57, 111, 111, -38,
     -38, 0, 0, 0, 231, 231, 116, 116, 0, 0,
     11201, 11201, 49, 49, -44, -44, -37, -37, 202, 202,
     57, 111, -74, -74, 40, 40, 111, 111, -38, -38}, /* anxiety */
};

/* presets at intensity 1, options PEPFAP_SYMMETRY (coupling off) */
static const long golden_no_coupling[PEPFAP_NUM_EXPRESSIONS][40] = {
    {0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
     0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
     0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
     0, 0, 0, 0, 0, 0, 0, 0, 0, 0}, /* neutral */
    {0, 2, 3, 78, 78, 2, 2, 3, 3, 355,
     355, 0, -65, -65, 0, 0, 0, 0, 0, 0,
     0, 0, 127, 127, 211, 211, 84, 84, 0, 0,
     2, 3, 78, 78, 1, 1, 3, 3, 355, 355}, /* joy */
    {0, -13, -26, 0, 0, -13, -13, -26, -26, -92,
     -92, 0, 0, 0, 0, 0, 0, 0, 0, 0,
     29600, 29600, -130, -130, -163, -163, -51, -51, 198, 198,
     -13, -26, 0, 0, -9, -9, -26, -26, -92, -92}, /* disgust */
    {0, -59, -115, 0, 0, -59, -59, -115, -115, -92,
     -92, 0, 0, 0, 0, 0, 0, 0, 0, 0,
     0, 0, -182, -182, -164, -164, 138, 138, 220, 220,
     -59, -115, 0, 0, -41, -41, -115, -115, -92, -92}, /* anger */
    {0, -23, -45, 0, 0, -23, -23, -45, -45, -221,
     -221, 0, 0, 0, 0, 0, 0, 0, 0, 0,
     0, 0, 154, 154, -139, -139, -117, -117, 62, 62,
     -23, -45, 0, 0, -16, -16, -45, -45, -221, -221}, /* sadness */
    {153, -46, -90, 0, 0, -46, -46, -90, -90, -238,
     -238, 0, 0, 0, -360, -360, -205, -205, 0, 0,
     0, 0, 140, 140, -126, -126, -106, -106, 220, 220,
     -46, -90, 0, 0, -32, -32, -90, -90, -238, -238}, /* fear */
    {0, -144, -282, 41, 41, -144, -144, -282, -282, 298,
     298, 0, 0, 0, 0, 0, 0, 0, 0, 0,
     0, 0, 120, 120, 200, 200, 80, 80, 0, 0,
     -144, -282, 41, 41, -102, -102, -282, -282, 298, 298}, /* surprise */
    {0, 57, 111, -74, -74, 57, 57, 111, 111, -38,
     -38, 0, 0, 0, 105, 105, 53, 53, 0, 0,
     11201, 11201, 49, 49, -44, -44, -37, -37, 202, 202,
     57, 111, -74, -74, 40, 40, 111, 111, -38, -38}, /* anxiety */
};

/* [0]: disgust@0.8 (13107), right = -left / 2, options PEPFAP_COUPLING (symmetry off);
 * [1]: blend fear:joy weight 0.3 (4915), intensity 0.75 (12288), default options */
static const long golden_special[2][40] = {
    {0, -10, -20, 0, 0, -10, -10, -20, -20, -73,
     -73, 0, 0, 0, 249, -53, 125, -30, 0, 0,
     23679, -11838, -104, 48, -130, 80, -40, 32, 158, -36,
     -10, -20, 0, 0, -7, -7, -20, -20, -73, -73}, /* disgust@0.8, right = -left/2, coupling only */
    {112, -23, -46, 23, 23, -23, -23, -46, -46, -80,
     -80, 0, -15, -15, -150, -150, -86, -86, 0, 0,
     0, 0, 101, 101, -19, -19, -36, -36, 116, 116,
     -23, -46, 23, 23, -17, -17, -46, -46, -80, -80}, /* blend fear:joy:0.3@0.75, default options */
};

static void check_frame(const pepfap_fap_frame_t *f, const long *want, const char *what)
{
    unsigned i, n, masked = 0;
    for (i = 0; i < 40; i++)
        VEC_EQ(f->value[faps[i] - 1], want[i], "%s F%u", what, faps[i]);
    for (n = 1; n <= 68; n++)
        masked += (unsigned)pepfap_fap_is_set(f, n);
    VEC_EQ(masked, 40, "%s mask count", what);
}

static void presets(void)
{
    int e, sym;
    for (e = 0; e < PEPFAP_NUM_EXPRESSIONS; e++) {
        pepfap_pep_frame_t p;
        pepfap_fap_frame_t f;
        char what[64];
        VEC_EQ(pepfap_expression_pep((pepfap_expression_id_t)e, ONE, &p), PEPFAP_OK, "preset %d", e);
        for (sym = 0; sym < 2; sym++) {
            /* presets are symmetric: symmetry on or off gives the same face */
            unsigned extra = sym ? 0u : PEPFAP_SYMMETRY;
            sprintf(what, "%s sym%d default", pepfap_expression_name((pepfap_expression_id_t)e), sym);
            VEC_EQ(pep_to_fap(&p, PEPFAP_COUPLING | extra, &f), PEPFAP_OK, "%s", what);
            check_frame(&f, golden_default[e], what);
            sprintf(what, "%s sym%d no-coupling", pepfap_expression_name((pepfap_expression_id_t)e), sym);
            VEC_EQ(pep_to_fap(&p, extra, &f), PEPFAP_OK, "%s", what);
            check_frame(&f, golden_no_coupling[e], what);
        }
    }
}

static void special(void)
{
    pepfap_pep_frame_t p;
    pepfap_fap_frame_t f;
    int i;
    VEC_EQ(pepfap_expression_pep(PEPFAP_EXPR_DISGUST, 13107, &p), PEPFAP_OK, "disgust@0.8");
    for (i = 0; i < PEPFAP_NUM_SIDED_PEPS; i++)
        p.right[i] = (pepfap_q14_t)(-p.value[i] / 2);
    VEC_EQ(pep_to_fap(&p, PEPFAP_COUPLING, &f), PEPFAP_OK, "asym");
    check_frame(&f, golden_special[0], "asymmetric disgust");
    VEC_EQ(pepfap_expression_blend(PEPFAP_EXPR_FEAR, PEPFAP_EXPR_JOY, 4915, 12288, &p), PEPFAP_OK, "blend");
    VEC_EQ(pep_to_fap(&p, PEPFAP_DEFAULT_OPTIONS, &f), PEPFAP_OK, "blend");
    check_frame(&f, golden_special[1], "blend fear:joy");
}

/* key FAP per PEP at -1, -0.5, 0, 0.5, 1 (symmetry, no coupling): t_minus / t_plus of
 * tables/pep_keys.csv times |P|, by hand (175 / 2 = 87.5 -> 88) */
static void keys(void)
{
    static const struct {
        unsigned key;
        long at[5];
    } k[12] = {
        {33, {-220, -110, 0, 135, 270}},     {37, {-100, -50, 0, 110, 220}},
        {31, {-240, -120, 0, 88, 175}},      {19, {1050, 525, 0, -225, -450}},
        {23, {-60000, -30000, 0, 30000, 60000}}, {25, {-40000, -20000, 0, 20000, 40000}},
        {5, {150, 75, 0, -160, -320}},       {12, {-270, -135, 0, 240, 480}},
        {16, {-190, -95, 0, 95, 190}},       {6, {-100, -50, 0, 115, 230}},
        {3, {0, 0, 0, 225, 450}},            {15, {300, 150, 0, -150, -300}},
    };
    static const int pv[5] = {-ONE, -ONE / 2, 0, ONE / 2, ONE};
    int id, j;
    for (id = 0; id < PEPFAP_NUM_PEPS; id++)
        for (j = 0; j < 5; j++) {
            pepfap_pep_frame_t p;
            pepfap_fap_frame_t f;
            memset(&p, 0, sizeof p);
            p.value[id] = (pepfap_q14_t)pv[j];
            VEC_EQ(pep_to_fap(&p, PEPFAP_SYMMETRY, &f), PEPFAP_OK, "key %d", id);
            VEC_EQ(f.value[k[id].key - 1], k[id].at[j], "PEP %s at %d: F%u", pepfap_pep_label((pepfap_pep_id_t)id), pv[j], k[id].key);
        }
}

/* coupled PEPs of the presets (default options): by hand from Table 4 and tables/coupling.csv */
static void coupled(void)
{
    pepfap_pep_frame_t p, c;
    /* fear: 2.1' = 13107 + round(-5407 * 13107 / 16384 = -4325.6) = 13107 - 4326 = 8781;
     *       4.1' = 5571 + round(8192 * 4588 / 16384) = 5571 + 2294 = 7865 */
    VEC_EQ(pepfap_expression_pep(PEPFAP_EXPR_FEAR, ONE, &p), PEPFAP_OK, "fear");
    VEC_EQ(pepfap_pep_couple(&p, PEPFAP_DEFAULT_OPTIONS, &c), PEPFAP_OK, "fear couple");
    VEC_EQ(c.value[PEPFAP_PEP_2_1], 8781, "fear 2.1'");
    VEC_EQ(c.right[PEPFAP_PEP_2_1], 8781, "fear 2.1' right");
    VEC_EQ(c.value[PEPFAP_PEP_4_1], 7865, "fear 4.1'");
    /* anxiety: 3.4' = -12124 + round(-4915 * 0 / 16384) = -12124 (3.3 is 0);
     *          2.1' = -1638 + round(-5407 * 4588 / 16384 = -1514.1) + round(-1638 * 4588 / 16384 = -458.7)
     *               = -1638 - 1514 - 459 = -3611 */
    VEC_EQ(pepfap_expression_pep(PEPFAP_EXPR_ANXIETY, ONE, &p), PEPFAP_OK, "anxiety");
    VEC_EQ(pepfap_pep_couple(&p, PEPFAP_DEFAULT_OPTIONS, &c), PEPFAP_OK, "anxiety couple");
    VEC_EQ(c.value[PEPFAP_PEP_3_4], -12124, "anxiety 3.4'");
    VEC_EQ(c.value[PEPFAP_PEP_2_1], -3611, "anxiety 2.1'");
}

/* pepfap_q14_mul() (the product every term of pep_to_fap() uses; on AVR four inline MULs, src/pep.c)
 * against the plain formula on this target: round(|a| * |b| / 2^14) ties away from zero, sign
 * put back, with 32-bit arithmetic only (on AVR __mulsi3 and a shift loop: a different code
 * path). a over the Q14 range in steps of 127 plus the edges, b over 0..131071 in steps that
 * hit both 16-bit halves; counts only mismatches so the line count stays small. */
static long plain_q14_mul(long a, long b)
{
    unsigned long ma = (unsigned long)(a < 0 ? -a : a), mb = (unsigned long)(b < 0 ? -b : b);
    unsigned long m = (ma * mb + 8192ul) >> 14;
    return ((a < 0) != (b < 0)) ? -(long)m : (long)m;
}

static void products(void)
{
    static const long edge_a[] = {0, 1, -1, 2, 8191, 8192, 16383, -16383, 16384, -16384};
    static const long edge_b[] = {0, 1, 255, 256, 32767, 32768, 65535, 65536, 65537, 131071, -65535, -1};
    long a, b, bad = 0, n = 0;
    unsigned i, j;
    for (a = -16384; a <= 16384; a += 127)
        for (b = 0; b <= 131071; b += 2047) {
            n += 2;
            bad += pepfap_q14_mul((int32_t)a, (int32_t)b) != plain_q14_mul(a, b);
            bad += pepfap_q14_mul((int32_t)a, (int32_t)-b) != plain_q14_mul(a, -b);
        }
    for (i = 0; i < sizeof edge_a / sizeof edge_a[0]; i++)
        for (j = 0; j < sizeof edge_b / sizeof edge_b[0]; j++) {
            n++;
            bad += pepfap_q14_mul((int32_t)edge_a[i], (int32_t)edge_b[j]) != plain_q14_mul(edge_a[i], edge_b[j]);
        }
    VEC_EQ(n, 33790, "products checked");
    VEC_EQ(bad, 0, "pepfap_q14_mul against the plain formula");
}

int main(void)
{
    presets();
    special();
    keys();
    coupled();
    products();
    return vec_report();
}
