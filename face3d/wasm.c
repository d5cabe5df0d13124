/* SPDX-License-Identifier: Zlib */
/*
 * The WebAssembly face of face3d (mk/face3d.mk builds build/face3d/face3d.wasm from face.c,
 * face3d.c and this file; face3d.js drives it). One head per module instance, in static memory:
 *
 *   f3_init()                       builds the neutral head; 0 = ok
 *   f3_values() / f3_mask()         where JS writes a frame: int32 values[68], uint8 mask[9]
 *   f3_update()                     poses the head for that frame (face3d_deform) and its normals
 *   f3_nverts() / f3_ntris()        sizes
 *   f3_pos() / f3_nrm()             float32 [nverts][3] posed positions and normals
 *   f3_col()                        uint8 [nverts][4] RGB albedo + shininess
 *   f3_tri()                        uint32 [ntris][3] indices, counter-clockwise seen from outside
 *   f3_fp(fdp)                      the vertex of feature point fdp (face.h id), for tests
 */
#include "face3d.h"

#define F3_EXPORT(name) __attribute__((export_name(#name)))

static face3d_t head;
static int32_t frame_values[FACE3D_NUM_FAPS];
static uint8_t frame_mask[(FACE3D_NUM_FAPS + 7) / 8];

/* clang may call these for struct copies and array initialisers; there is no libc here */
void *memcpy(void *dst, const void *src, size_t n);
void *memset(void *dst, int c, size_t n);
void *memmove(void *dst, const void *src, size_t n);
void *memcpy(void *dst, const void *src, size_t n)
{
    unsigned char *d = dst;
    const unsigned char *s = src;
    while (n--)
        *d++ = *s++;
    return dst;
}
void *memmove(void *dst, const void *src, size_t n)
{
    unsigned char *d = dst;
    const unsigned char *s = src;
    if (d < s)
        while (n--)
            *d++ = *s++;
    else
        while (n--)
            d[n] = s[n];
    return dst;
}
void *memset(void *dst, int c, size_t n)
{
    unsigned char *d = dst;
    while (n--)
        *d++ = (unsigned char)c;
    return dst;
}

F3_EXPORT(f3_init) int f3_init(void) { return face3d_build(&head); }
F3_EXPORT(f3_values) int32_t *f3_values(void) { return frame_values; }
F3_EXPORT(f3_mask) uint8_t *f3_mask(void) { return frame_mask; }
F3_EXPORT(f3_update) void f3_update(void) { face3d_deform(&head, frame_values, frame_mask); }
F3_EXPORT(f3_nverts) uint32_t f3_nverts(void) { return head.nverts; }
F3_EXPORT(f3_ntris) uint32_t f3_ntris(void) { return head.ntris; }
F3_EXPORT(f3_pos) float *f3_pos(void) { return &head.pos[0][0]; }
F3_EXPORT(f3_nrm) float *f3_nrm(void) { return &head.nrm[0][0]; }
F3_EXPORT(f3_col) uint8_t *f3_col(void) { return &head.col[0][0]; }
F3_EXPORT(f3_tri) uint32_t *f3_tri(void) { return &head.tri[0][0]; }
F3_EXPORT(f3_fp) uint32_t f3_fp(uint32_t fdp) { return fdp < FACE_NUM_POINTS ? head.fp[fdp] : 0u; }
