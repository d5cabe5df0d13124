/* SPDX-License-Identifier: Zlib */
/*
 * make bench-face3d: host time of the 3-D head (face3d/): building the mesh, posing it for a
 * frame (face3d_deform + normals) and drawing it in software (face3d_raster, 600 x 660, the
 * size render --3d renders one 300 x 330 cell at). The frames are the eight Table 4 expressions
 * (pep_to_fap) in turn. Wall clock (CLOCK_MONOTONIC), best of 5 runs of N frames each.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "face3d.h"
#include "pepfap.h"
#include "raster.h"

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}

int main(void)
{
    static face3d_t m;
    pepfap_fap_frame_t frames[PEPFAP_NUM_EXPRESSIONS];
    const int w = 600, h = 660, n = 200, nr = 20;
    uint8_t *rgb = malloc((size_t)(w * h * 3));
    float *z = malloc((size_t)(w * h) * sizeof *z);
    face3d_view_t v;
    double best_build = 1e9, best_deform = 1e9, best_raster = 1e9;
    int e, run, k;
    if (!rgb || !z)
        return 1;
    for (e = 0; e < PEPFAP_NUM_EXPRESSIONS; e++) {
        pepfap_pep_frame_t pep;
        if (pepfap_expression_pep((pepfap_expression_id_t)e, PEPFAP_Q14_ONE, &pep) < 0 ||
            pep_to_fap(&pep, PEPFAP_SYMMETRY | PEPFAP_COUPLING, &frames[e]) < 0)
            return 1;
    }
    face3d_view_default(&v);
    for (run = 0; run < 5; run++) {
        double t0 = now(), t1, t2, t3;
        if (face3d_build(&m) != 0)
            return 1;
        t1 = now();
        for (k = 0; k < n; k++)
            face3d_deform(&m, frames[k % PEPFAP_NUM_EXPRESSIONS].value, frames[k % PEPFAP_NUM_EXPRESSIONS].mask);
        t2 = now();
        for (k = 0; k < nr; k++) {
            memset(rgb, 246, (size_t)(w * h * 3));
            face3d_raster(&m, &v, rgb, z, w, h);
        }
        t3 = now();
        if (t1 - t0 < best_build) best_build = t1 - t0;
        if ((t2 - t1) / n < best_deform) best_deform = (t2 - t1) / n;
        if ((t3 - t2) / nr < best_raster) best_raster = (t3 - t2) / nr;
    }
    printf("face3d (host): %u vertices, %u triangles\n", m.nverts, m.ntris);
    printf("face3d (host): build %.2f ms, deform + normals %.3f ms/frame, raster %dx%d %.2f ms/frame\n",
           best_build * 1e3, best_deform * 1e3, w, h, best_raster * 1e3);
    free(rgb);
    free(z);
    return 0;
}
