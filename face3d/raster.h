/* SPDX-License-Identifier: Zlib */
/*
 * A software renderer for the face3d mesh (no GPU): z-buffered triangles with per-vertex
 * (Gouraud) lighting, the same key + fill light and colours as face3d.js, and a PNG encoder
 * (stored zlib blocks, CRC-32, Adler-32) and a 5x7 pixel font for labels. No libc.
 */
#ifndef PEPFAP_FACE3D_RASTER_H
#define PEPFAP_FACE3D_RASTER_H

#include "face3d.h"

typedef struct {
    float yaw_deg;   /* + turns the face's left side (x > 100) toward the viewer */
    float pitch_deg; /* + looks from above */
    float zoom;      /* 1: the head fills about 90 % of the height */
} face3d_view_t;

/* The 3/4 view of docs/faces3d.png. */
void face3d_view_default(face3d_view_t *v);

/* Draws m->pos / m->nrm / m->col into rgb (w x h x 3, already filled with the background) with
 * zbuf (w x h floats, any content: it is cleared). */
void face3d_raster(const face3d_t *m, const face3d_view_t *v, uint8_t *rgb, float *zbuf, int w, int h);

/* Halves an image (2x2 box filter): src is (2w x 2h x 3), dst (w x h x 3). */
void face3d_downsample(const uint8_t *src, int w, int h, uint8_t *dst);

/* Draws text (5x7 glyphs, lower case, digits and - . : / , = + ( ) ' _; upper case is drawn as lower
 * case, anything else as a space) at pixel (x, y) = top left, each font pixel s x s. Returns the
 * width in pixels. text_width() only measures. */
int face3d_text(uint8_t *rgb, int w, int h, int x, int y, int s, const char *text, const uint8_t colour[3]);
int face3d_text_width(const char *text, int s);

/* PNG (8-bit RGB) of rgb (w x h x 3) into out; returns the length. out == NULL: the length only
 * (cap ignored); returns 0 if cap is too small. */
size_t face3d_png(uint8_t *out, size_t cap, const uint8_t *rgb, int w, int h);

#endif
