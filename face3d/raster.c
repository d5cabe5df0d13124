/* SPDX-License-Identifier: Zlib */
/* The software renderer, the PNG encoder and the label font of face3d (see raster.h). No libc. */
#include "raster.h"

static float sqrt_r(float v) { return v > 0.0f ? __builtin_sqrtf(v) : 0.0f; }
static float clamp_r(float v, float lo, float hi) { return v < lo ? lo : v > hi ? hi : v; }

/* sin/cos of a view angle in degrees (|a| <= 180), Taylor series after reduction */
static float sin_deg(float d)
{
    float a, a2;
    while (d > 180.0f)
        d -= 360.0f;
    while (d < -180.0f)
        d += 360.0f;
    if (d > 90.0f)
        d = 180.0f - d;
    else if (d < -90.0f)
        d = -180.0f - d;
    a = d * 3.14159265f / 180.0f;
    a2 = a * a;
    return a * (1.0f - a2 / 6.0f * (1.0f - a2 / 20.0f * (1.0f - a2 / 42.0f * (1.0f - a2 / 72.0f))));
}
static float cos_deg(float d) { return sin_deg(d + 90.0f); }

static float pow_int(float b, int e)
{
    float r = 1.0f;
    while (e-- > 0)
        r *= b;
    return r;
}

void face3d_view_default(face3d_view_t *v)
{
    v->yaw_deg = 32.0f;
    v->pitch_deg = 6.0f;
    v->zoom = 1.2f;
}

/* The lights, in view space (x right, y down, z toward the viewer): a key light from the upper
 * left, a weaker fill from the right; the same numbers are in face3d.js. */
#define KEY_X -0.45f
#define KEY_Y -0.55f
#define KEY_Z 0.70f
#define FILL_X 0.65f
#define FILL_Y 0.05f
#define FILL_Z 0.55f
#define AMBIENT 0.34f
#define KEY_I 0.72f
#define FILL_I 0.34f
#define SPEC_I 0.35f
#define VIEW_DIST 700.0f
#define VIEW_CX 100.0f
#define VIEW_CY 112.0f
#define VIEW_CZ 0.0f
#define VIEW_H 235.0f

typedef struct {
    float x, y, z;       /* screen x, y (pixels), view depth (larger = nearer) */
    float r, g, b;       /* lit colour 0..255 */
} sv_t;

static void shade(const face3d_t *m, uint32_t i, const float n[3], float out[3])
{
    static float lk[3], lf[3], hk[3];
    static int init;
    float dk, df, sp, shine = (float)m->col[i][3] / 255.0f;
    int k;
    if (!init) {
        float l = sqrt_r(KEY_X * KEY_X + KEY_Y * KEY_Y + KEY_Z * KEY_Z);
        lk[0] = KEY_X / l, lk[1] = KEY_Y / l, lk[2] = KEY_Z / l;
        l = sqrt_r(FILL_X * FILL_X + FILL_Y * FILL_Y + FILL_Z * FILL_Z);
        lf[0] = FILL_X / l, lf[1] = FILL_Y / l, lf[2] = FILL_Z / l;
        hk[0] = lk[0], hk[1] = lk[1], hk[2] = lk[2] + 1.0f;
        l = sqrt_r(hk[0] * hk[0] + hk[1] * hk[1] + hk[2] * hk[2]);
        hk[0] /= l, hk[1] /= l, hk[2] /= l;
        init = 1;
    }
    dk = clamp_r(n[0] * lk[0] + n[1] * lk[1] + n[2] * lk[2], 0.0f, 1.0f);
    df = clamp_r(n[0] * lf[0] + n[1] * lf[1] + n[2] * lf[2], 0.0f, 1.0f);
    sp = pow_int(clamp_r(n[0] * hk[0] + n[1] * hk[1] + n[2] * hk[2], 0.0f, 1.0f), 32) * SPEC_I * shine;
    for (k = 0; k < 3; k++)
        out[k] = clamp_r((float)m->col[i][k] * (AMBIENT + KEY_I * dk + FILL_I * df) + 255.0f * sp, 0.0f, 255.0f);
}

void face3d_raster(const face3d_t *m, const face3d_view_t *v, uint8_t *rgb, float *zbuf, int w, int h)
{
    float cy = cos_deg(v->yaw_deg), sy = sin_deg(v->yaw_deg), cp = cos_deg(v->pitch_deg), sp = sin_deg(v->pitch_deg);
    float focal = 0.9f * (float)h / VIEW_H * VIEW_DIST * (v->zoom > 0.05f ? v->zoom : 0.05f);
    uint32_t t;
    int i;
    for (i = 0; i < w * h; i++)
        zbuf[i] = -1e30f;
    for (t = 0; t < m->ntris; t++) {
        sv_t s[3];
        float vp[3][3], e1[3], e2[3], fn[3], facing;
        int k, x0, x1, y0, y1, x, y, back;
        float area;
        for (k = 0; k < 3; k++) {
            const float *p = m->pos[m->tri[t][k]];
            float px = p[0] - VIEW_CX, py = p[1] - VIEW_CY, pz = p[2] - VIEW_CZ;
            float x1v = px * cy - pz * sy, z1v = px * sy + pz * cy;
            float y2v = py * cp + z1v * sp, z2v = -py * sp + z1v * cp;
            vp[k][0] = x1v, vp[k][1] = y2v, vp[k][2] = z2v;
        }
        if (!(vp[0][2] < VIEW_DIST - 1.0f && vp[1][2] < VIEW_DIST - 1.0f && vp[2][2] < VIEW_DIST - 1.0f))
            continue; /* at or behind the eye (or not a number): not drawn */
        for (k = 0; k < 3; k++) {
            e1[k] = vp[1][k] - vp[0][k];
            e2[k] = vp[2][k] - vp[0][k];
        }
        fn[0] = e1[1] * e2[2] - e1[2] * e2[1];
        fn[1] = e1[2] * e2[0] - e1[0] * e2[2];
        fn[2] = e1[0] * e2[1] - e1[1] * e2[0];
        facing = -fn[0] * vp[0][0] - fn[1] * vp[0][1] + fn[2] * (VIEW_DIST - vp[0][2]);
        back = facing < 0.0f;
        for (k = 0; k < 3; k++) {
            uint32_t vi = m->tri[t][k];
            const float *n = m->nrm[vi];
            float nv[3], c[3], sc = focal / (VIEW_DIST - vp[k][2]);
            float n1x = n[0] * cy - n[2] * sy, n1z = n[0] * sy + n[2] * cy;
            nv[0] = n1x;
            nv[1] = n[1] * cp + n1z * sp;
            nv[2] = -n[1] * sp + n1z * cp;
            s[k].x = (float)w / 2.0f + vp[k][0] * sc;
            s[k].y = (float)h / 2.0f + vp[k][1] * sc;
            s[k].z = vp[k][2];
            if (back) {
                c[0] = 52.0f, c[1] = 16.0f, c[2] = 18.0f; /* the inside of the head: the mouth's dark */
            } else {
                shade(m, vi, nv, c);
            }
            s[k].r = c[0], s[k].g = c[1], s[k].b = c[2];
        }
        area = (s[1].x - s[0].x) * (s[2].y - s[0].y) - (s[2].x - s[0].x) * (s[1].y - s[0].y);
        if (area == 0.0f)
            continue;
        x0 = (int)clamp_r(s[0].x < s[1].x ? (s[0].x < s[2].x ? s[0].x : s[2].x) : (s[1].x < s[2].x ? s[1].x : s[2].x), 0.0f, (float)(w - 1));
        x1 = (int)clamp_r(s[0].x > s[1].x ? (s[0].x > s[2].x ? s[0].x : s[2].x) : (s[1].x > s[2].x ? s[1].x : s[2].x), 0.0f, (float)(w - 1)) + 1;
        y0 = (int)clamp_r(s[0].y < s[1].y ? (s[0].y < s[2].y ? s[0].y : s[2].y) : (s[1].y < s[2].y ? s[1].y : s[2].y), 0.0f, (float)(h - 1));
        y1 = (int)clamp_r(s[0].y > s[1].y ? (s[0].y > s[2].y ? s[0].y : s[2].y) : (s[1].y > s[2].y ? s[1].y : s[2].y), 0.0f, (float)(h - 1)) + 1;
        if (x1 > w) x1 = w;
        if (y1 > h) y1 = h;
        for (y = y0; y < y1; y++) {
            float py = (float)y + 0.5f;
            for (x = x0; x < x1; x++) {
                float px = (float)x + 0.5f;
                float w0 = ((s[1].x - px) * (s[2].y - py) - (s[2].x - px) * (s[1].y - py)) / area;
                float w1 = ((s[2].x - px) * (s[0].y - py) - (s[0].x - px) * (s[2].y - py)) / area;
                float w2 = 1.0f - w0 - w1, z;
                int o = y * w + x;
                if (w0 < 0.0f || w1 < 0.0f || w2 < 0.0f)
                    continue;
                z = w0 * s[0].z + w1 * s[1].z + w2 * s[2].z;
                if (z <= zbuf[o])
                    continue;
                zbuf[o] = z;
                rgb[3 * o] = (uint8_t)(w0 * s[0].r + w1 * s[1].r + w2 * s[2].r + 0.5f);
                rgb[3 * o + 1] = (uint8_t)(w0 * s[0].g + w1 * s[1].g + w2 * s[2].g + 0.5f);
                rgb[3 * o + 2] = (uint8_t)(w0 * s[0].b + w1 * s[1].b + w2 * s[2].b + 0.5f);
            }
        }
    }
}

void face3d_downsample(const uint8_t *src, int w, int h, uint8_t *dst)
{
    int x, y, c;
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++)
            for (c = 0; c < 3; c++) {
                const uint8_t *p = src + 3 * ((2 * y) * (2 * w) + 2 * x) + c;
                unsigned s = (unsigned)p[0] + p[3] + p[3 * 2 * w] + p[3 * 2 * w + 3];
                dst[3 * (y * w + x) + c] = (uint8_t)((s + 2u) / 4u);
            }
}

/* ---- font ------------------------------------------------------------------------------------ */
static const char glyph_chars[] = "abcdefghijklmnopqrstuvwxyz0123456789-.:/,=+()'_";
static const uint8_t glyphs[][7] = {
    {0x00, 0x00, 0x0E, 0x01, 0x0F, 0x11, 0x0F}, {0x10, 0x10, 0x16, 0x19, 0x11, 0x11, 0x1E},
    {0x00, 0x00, 0x0E, 0x10, 0x10, 0x11, 0x0E}, {0x01, 0x01, 0x0D, 0x13, 0x11, 0x11, 0x0F},
    {0x00, 0x00, 0x0E, 0x11, 0x1F, 0x10, 0x0E}, {0x06, 0x09, 0x08, 0x1C, 0x08, 0x08, 0x08},
    {0x00, 0x0F, 0x11, 0x11, 0x0F, 0x01, 0x0E}, {0x10, 0x10, 0x16, 0x19, 0x11, 0x11, 0x11},
    {0x04, 0x00, 0x0C, 0x04, 0x04, 0x04, 0x0E}, {0x02, 0x00, 0x06, 0x02, 0x02, 0x12, 0x0C},
    {0x10, 0x10, 0x12, 0x14, 0x18, 0x14, 0x12}, {0x0C, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E},
    {0x00, 0x00, 0x1A, 0x15, 0x15, 0x11, 0x11}, {0x00, 0x00, 0x16, 0x19, 0x11, 0x11, 0x11},
    {0x00, 0x00, 0x0E, 0x11, 0x11, 0x11, 0x0E}, {0x00, 0x00, 0x1E, 0x11, 0x1E, 0x10, 0x10},
    {0x00, 0x00, 0x0D, 0x13, 0x0F, 0x01, 0x01}, {0x00, 0x00, 0x16, 0x19, 0x10, 0x10, 0x10},
    {0x00, 0x00, 0x0E, 0x10, 0x0E, 0x01, 0x1E}, {0x08, 0x08, 0x1C, 0x08, 0x08, 0x09, 0x06},
    {0x00, 0x00, 0x11, 0x11, 0x11, 0x13, 0x0D}, {0x00, 0x00, 0x11, 0x11, 0x11, 0x0A, 0x04},
    {0x00, 0x00, 0x11, 0x11, 0x15, 0x15, 0x0A}, {0x00, 0x00, 0x11, 0x0A, 0x04, 0x0A, 0x11},
    {0x00, 0x00, 0x11, 0x11, 0x0F, 0x01, 0x0E}, {0x00, 0x00, 0x1F, 0x02, 0x04, 0x08, 0x1F},
    {0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E}, {0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E},
    {0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F}, {0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E},
    {0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02}, {0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E},
    {0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E}, {0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08},
    {0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E}, {0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C},
    {0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00}, {0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C},
    {0x00, 0x0C, 0x0C, 0x00, 0x0C, 0x0C, 0x00}, {0x01, 0x01, 0x02, 0x04, 0x08, 0x10, 0x10},
    {0x00, 0x00, 0x00, 0x00, 0x0C, 0x04, 0x08}, {0x00, 0x00, 0x1F, 0x00, 0x1F, 0x00, 0x00},
    {0x00, 0x04, 0x04, 0x1F, 0x04, 0x04, 0x00}, {0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02},
    {0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08}, {0x04, 0x04, 0x08, 0x00, 0x00, 0x00, 0x00},
    {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x1F},
};

int face3d_text_width(const char *text, int s)
{
    int n = 0;
    while (text[n])
        n++;
    return n * 6 * s;
}

int face3d_text(uint8_t *rgb, int w, int h, int x, int y, int s, const char *text, const uint8_t colour[3])
{
    int start = x;
    for (; *text; text++, x += 6 * s) {
        char ch = *text;
        int gi = -1, k, r, c, dy, dx;
        if (ch >= 'A' && ch <= 'Z')
            ch = (char)(ch - 'A' + 'a');
        for (k = 0; glyph_chars[k]; k++)
            if (glyph_chars[k] == ch)
                gi = k;
        if (gi < 0)
            continue;
        for (r = 0; r < 7; r++)
            for (c = 0; c < 5; c++) {
                if (!((glyphs[gi][r] >> (4 - c)) & 1u))
                    continue;
                for (dy = 0; dy < s; dy++)
                    for (dx = 0; dx < s; dx++) {
                        int px = x + c * s + dx, py = y + r * s + dy;
                        if (px >= 0 && px < w && py >= 0 && py < h) {
                            uint8_t *p = rgb + 3 * (py * w + px);
                            p[0] = colour[0], p[1] = colour[1], p[2] = colour[2];
                        }
                    }
            }
    }
    return x - start;
}

/* ---- PNG ------------------------------------------------------------------------------------- */
typedef struct {
    uint8_t *out;
    size_t cap, len;
    uint32_t crc, adler_a, adler_b;
} png_t;

static uint32_t crc_table_entry(uint32_t n)
{
    int k;
    for (k = 0; k < 8; k++)
        n = (n & 1u) ? 0xEDB88320u ^ (n >> 1) : n >> 1;
    return n;
}

static void put8(png_t *p, uint8_t b)
{
    if (p->out && p->len < p->cap)
        p->out[p->len] = b;
    p->len++;
    p->crc = crc_table_entry((p->crc ^ b) & 0xFFu) ^ (p->crc >> 8);
}
static void put32(png_t *p, uint32_t v)
{
    put8(p, (uint8_t)(v >> 24));
    put8(p, (uint8_t)(v >> 16));
    put8(p, (uint8_t)(v >> 8));
    put8(p, (uint8_t)v);
}
static void chunk_start(png_t *p, uint32_t len, const char *type)
{
    put32(p, len);
    p->crc = 0xFFFFFFFFu;
    put8(p, (uint8_t)type[0]);
    put8(p, (uint8_t)type[1]);
    put8(p, (uint8_t)type[2]);
    put8(p, (uint8_t)type[3]);
}
static void chunk_end(png_t *p) { put32(p, p->crc ^ 0xFFFFFFFFu); }
static void zbyte(png_t *p, uint8_t b)
{
    put8(p, b);
    p->adler_a = (p->adler_a + b) % 65521u;
    p->adler_b = (p->adler_b + p->adler_a) % 65521u;
}

size_t face3d_png(uint8_t *out, size_t cap, const uint8_t *rgb, int w, int h)
{
    static const uint8_t sig[8] = {137, 80, 78, 71, 13, 10, 26, 10};
    png_t p;
    size_t raw = (size_t)h * (1u + 3u * (size_t)w), blocks = (raw + 65534u) / 65535u, done = 0, i;
    size_t zlen = 2u + raw + 5u * blocks + 4u;
    int y = 0, x = 0; /* position in the raw scanline stream: x = -1 is the filter byte */
    p.out = out;
    p.cap = out ? cap : 0;
    p.len = 0;
    p.crc = 0;
    for (i = 0; i < 8; i++)
        put8(&p, sig[i]);
    chunk_start(&p, 13, "IHDR");
    put32(&p, (uint32_t)w);
    put32(&p, (uint32_t)h);
    put8(&p, 8); /* bit depth */
    put8(&p, 2); /* RGB */
    put8(&p, 0);
    put8(&p, 0);
    put8(&p, 0);
    chunk_end(&p);
    chunk_start(&p, (uint32_t)zlen, "IDAT");
    put8(&p, 0x78);
    put8(&p, 0x01);
    p.adler_a = 1;
    p.adler_b = 0;
    x = -1;
    while (done < raw) {
        size_t n = raw - done > 65535u ? 65535u : raw - done, k;
        put8(&p, done + n == raw ? 1u : 0u); /* stored block, final flag */
        put8(&p, (uint8_t)(n & 0xFFu));
        put8(&p, (uint8_t)(n >> 8));
        put8(&p, (uint8_t)(~n & 0xFFu));
        put8(&p, (uint8_t)((~n >> 8) & 0xFFu));
        for (k = 0; k < n; k++) {
            if (x < 0) {
                zbyte(&p, 0); /* filter: none */
            } else {
                zbyte(&p, rgb[3 * ((size_t)y * (size_t)w) + (size_t)x]);
            }
            if (++x == 3 * w)
                x = -1, y++;
        }
        done += n;
    }
    put32(&p, (p.adler_b << 16) | p.adler_a);
    chunk_end(&p);
    chunk_start(&p, 0, "IEND");
    chunk_end(&p);
    if (out && p.len > cap)
        return 0;
    return p.len;
}
