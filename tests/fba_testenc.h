/* SPDX-License-Identifier: Zlib */
/*
 * A tiny FBA bitstream writer for the decoder tests, written from
 * ref/spec/mpeg4-fap-coding.md alone (sections 5, 6, 7), independently of src/fba_enc.c:
 * hand-made streams, every syntax element under the test's control, including wrong ones.
 * Test-only (heap and asserts are fine here). Used by test_fba_dec.c and fuzz/.
 */
#ifndef FBA_TESTENC_H
#define FBA_TESTENC_H

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* Spec section 2: QP, default intra range, default inter range (decoder's, multiples of 60), by
 * FAP number; rows 1 and 2 unused. */
static const uint16_t te_spec_qp[69] = {0, 1, 1, 4, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 1, 1, 1, 1, 1,
    1, 1, 1, 1, 128, 128, 128, 128, 1, 1, 1, 1, 2, 2, 2, 2, 2, 2, 1, 1, 2, 2, 2, 2, 1, 1, 1, 1,
    512, 170, 170, 170, 2, 2, 2, 2, 2, 2, 2, 2, 2, 2, 1, 1, 1, 1, 1, 1, 1, 1};
static const uint16_t te_spec_intra[69] = {0, 0, 0, 1080, 600, 1860, 600, 600, 600, 600, 1860, 1860,
    600, 600, 600, 1080, 1080, 1080, 420, 1080, 1080, 600, 600, 1200, 1200, 900, 900, 600, 600, 420,
    420, 900, 900, 900, 900, 900, 900, 900, 900, 900, 900, 600, 600, 1080, 1080, 1080, 1080, 1080,
    1860, 1860, 1860, 600, 1860, 600, 600, 600, 600, 1860, 1860, 600, 600, 540, 540, 720, 900, 900,
    900, 900, 900};
static const uint16_t te_spec_inter[69] = {0, 0, 0, 360, 180, 600, 180, 180, 180, 180, 600, 600, 180,
    180, 180, 360, 360, 360, 180, 600, 600, 240, 240, 420, 420, 300, 300, 180, 180, 120, 120, 360,
    360, 360, 360, 360, 360, 300, 300, 300, 300, 180, 180, 420, 420, 420, 420, 420, 600, 600, 600,
    180, 600, 180, 180, 180, 180, 600, 600, 180, 180, 120, 120, 180, 180, 240, 240, 300, 300};
/* mask_index of spec section 4 */
static const unsigned te_group_first[11] = {0, 2, 18, 30, 38, 42, 47, 50, 60, 64, 68};

/* ---- bits ---- */
typedef struct {
    uint8_t *buf;
    uint32_t cap_bytes;
    uint32_t nbits;
    unsigned zrun;       /* coded-bit zero run (6.4) */
    uint32_t last_stuff; /* bit position of the last stuffing '1' written, 0 if none */
} tw_t;

static void tw_init(tw_t *w, uint32_t cap_bytes)
{
    w->buf = (uint8_t *)calloc(cap_bytes, 1);
    w->cap_bytes = cap_bytes;
    w->nbits = 0;
    w->zrun = 0;
    w->last_stuff = 0;
}

static void tw_free(tw_t *w)
{
    free(w->buf);
    w->buf = NULL;
}

static uint32_t tw_bytes(const tw_t *w)
{
    return (w->nbits + 7u) / 8u;
}

static void tw_put(tw_t *w, unsigned b)
{
    if (w->nbits / 8u >= w->cap_bytes)
        abort();
    if (b)
        w->buf[w->nbits >> 3] = (uint8_t)(w->buf[w->nbits >> 3] | (0x80u >> (w->nbits & 7u)));
    w->nbits++;
}

static void tw_putn(tw_t *w, uint32_t v, unsigned n)
{
    while (n-- > 0u)
        tw_put(w, (unsigned)(v >> n) & 1u);
}

static void tw_coded(tw_t *w, unsigned b)
{
    if (w->zrun == 22u) {
        w->last_stuff = w->nbits;
        tw_put(w, 1);
        w->zrun = 0;
    }
    tw_put(w, b);
    w->zrun = b ? 0u : w->zrun + 1u;
}

/* next_start_code (5.2): '0', then '1's to the byte boundary (0x7F when aligned), then the code. */
static void tw_start_code(tw_t *w, uint32_t code)
{
    tw_put(w, 0);
    while (w->nbits & 7u)
        tw_put(w, 1);
    tw_putn(w, code, 32);
}

/* ---- arithmetic encoder (6.2, 6.3) ---- */
typedef struct {
    uint32_t low, high, pending;
} te_t;

static void te_start(te_t *e, tw_t *w)
{
    e->low = 0;
    e->high = 65535u;
    e->pending = 0;
    w->zrun = 0;
}

static void te_emit(te_t *e, tw_t *w, unsigned b)
{
    tw_coded(w, b);
    for (; e->pending; e->pending--)
        tw_coded(w, !b);
}

/* Symbol owning [c_lo, c_hi) of total. */
static void te_encode(te_t *e, tw_t *w, uint32_t c_hi, uint32_t c_lo, uint32_t total)
{
    uint32_t length = e->high - e->low + 1u;
    e->high = e->low - 1u + (length * c_hi) / total;
    e->low = e->low + (length * c_lo) / total;
    for (;;) {
        if (e->high < 32768u) {
            te_emit(e, w, 0);
        } else if (e->low >= 32768u) {
            te_emit(e, w, 1);
            e->low -= 32768u;
            e->high -= 32768u;
        } else if (e->low >= 16384u && e->high < 49152u) {
            e->pending++;
            e->low -= 16384u;
            e->high -= 16384u;
        } else {
            break;
        }
        e->low = 2u * e->low;
        e->high = 2u * e->high + 1u;
    }
}

static void te_uniform(te_t *e, tw_t *w, uint32_t s, uint32_t n)
{
    te_encode(e, w, n - s, n - s - 1u, n);
}

static void te_flush(te_t *e, tw_t *w)
{
    e->pending++;
    te_emit(e, w, e->low < 16384u ? 0u : 1u);
}

/* ---- adaptive model (7), dense frequencies, written plainly ---- */
typedef struct {
    uint32_t n;
    uint16_t freq[3721];
} tm_t;

static void tm_reset(tm_t *m, uint32_t n)
{
    uint32_t j;
    m->n = n;
    for (j = 0; j < n; j++)
        m->freq[j] = 1;
}

/* cumul[k] = freq[k] + ... + freq[n-1] */
static uint32_t tm_cumul(const tm_t *m, uint32_t k)
{
    uint32_t c = 0;
    for (; k < m->n; k++)
        c += m->freq[k];
    return c;
}

static void tm_update(tm_t *m, uint32_t s)
{
    uint32_t j;
    if (tm_cumul(m, 0) == 16383u)
        for (j = 0; j < m->n; j++)
            m->freq[j] = (uint16_t)((m->freq[j] + 1u) / 2u);
    m->freq[s]++;
}

static void te_model(te_t *e, tw_t *w, tm_t *m, uint32_t s)
{
    te_encode(e, w, tm_cumul(m, s), tm_cumul(m, s + 1u), tm_cumul(m, 0));
    tm_update(m, s);
}

/* ---- frames ---- */
/* Everything one frame says. Levels are quantised values (intra) or quantised differences
 * (inter); the writer maps them to symbols with the ranges it tracks like a decoder. */
typedef struct {
    uint8_t mask[9];          /* array index i = FAP i+1 (intra: the mask; inter: ignored) */
    unsigned fq;
    int has_rate;
    unsigned rate, frac, offs;
    int has_tc;
    unsigned hh, mm, ss, tc_marker;
    int skip_chunks;          /* number of chunks in chunk[] (0: skip_frames = 0) */
    unsigned chunk[8];
    unsigned gender, coding_type, paramset;
    int bad_marker_group;     /* 1..10: that group's marker is 0; 0: none */
    unsigned tflags[4];       /* is_i_new_max, is_i_new_min, is_p_new_max, is_p_new_min */
    uint8_t tv[4][68];        /* range codes per array index */
    int32_t level[68];
    int32_t sub[7];           /* viseme sel1, sel2, blend, expr sel1, int1, sel2, int2 levels */
    unsigned vdef, init_face, edef;
} tfr_t;

/* The writer's copy of the decoder state it must agree with. */
typedef struct {
    int ranges_set;
    int16_t imax[68], imin[68], pmax[68], pmin[68];
    uint8_t mask[9];
    unsigned fq;
    tm_t *models; /* 73: sub-values 0..6, then index 2..67 at 7 + i - 2 */
} tst_t;

static void tst_init(tst_t *s)
{
    memset(s, 0, sizeof *s);
    s->models = (tm_t *)calloc(73, sizeof(tm_t));
}

static void tst_free(tst_t *s)
{
    free(s->models);
}

static unsigned te_bit(const uint8_t *mask, unsigned i)
{
    return (mask[i >> 3] >> (i & 7u)) & 1u;
}

static int32_t te_sub_max(unsigned sub, unsigned fq)
{
    if (sub == 0 || sub == 1)
        return 14;
    if (sub == 3 || sub == 5)
        return 6;
    return fq ? (int32_t)((63u + fq / 2u) / fq) : 63;
}

static void tfr_clear(tfr_t *f)
{
    memset(f, 0, sizeof *f);
    f->fq = 1;
    f->paramset = 1;
}

/* One intra (is_intra = 1) or inter frame, without a plane start code. */
static void tw_frame(tw_t *w, tst_t *st, const tfr_t *f, int is_intra)
{
    te_t e;
    unsigned g, i, k, t;
    unsigned s = f->fq ? f->fq : 1u;
    tw_put(w, (unsigned)is_intra);
    tw_putn(w, f->paramset, 2);
    if (is_intra) {
        tw_put(w, (unsigned)f->has_rate);
        if (f->has_rate) {
            tw_putn(w, f->rate, 8);
            tw_putn(w, f->frac, 4);
            tw_put(w, f->offs);
        }
        tw_put(w, (unsigned)f->has_tc);
        if (f->has_tc) {
            tw_putn(w, f->hh, 5);
            tw_putn(w, f->mm, 6);
            tw_put(w, f->tc_marker);
            tw_putn(w, f->ss, 6);
        }
    }
    tw_put(w, f->skip_chunks > 0);
    for (k = 0; k < (unsigned)f->skip_chunks; k++)
        tw_putn(w, f->chunk[k], 4);
    if (is_intra) {
        tw_putn(w, f->fq, 5);
        for (g = 1; g <= 10; g++) {
            unsigned n = 0, cnt = te_group_first[g] - te_group_first[g - 1];
            for (i = te_group_first[g - 1]; i < te_group_first[g]; i++)
                n += te_bit(f->mask, i);
            tw_put(w, (int)g == f->bad_marker_group ? 0u : 1u);
            tw_putn(w, n == 0 ? 0u : n == cnt ? 3u : 1u, 2);
            if (n != 0 && n != cnt)
                for (i = te_group_first[g - 1]; i < te_group_first[g]; i++)
                    tw_put(w, te_bit(f->mask, i));
        }
        tw_put(w, f->gender);
        tw_put(w, f->coding_type);
        if (f->coding_type)
            return;
        for (t = 0; t < 4; t++)
            tw_put(w, f->tflags[t]);
        memcpy(st->mask, f->mask, 9);
        st->fq = f->fq;
        if (!st->ranges_set) { /* defaults, once (5.5) */
            st->ranges_set = 1;
            for (i = 2; i < 68; i++) {
                st->imax[i] = (int16_t)(te_spec_intra[i + 1] / s);
                st->imin[i] = (int16_t)-st->imax[i];
                st->pmax[i] = (int16_t)(te_spec_inter[i + 1] / s);
                st->pmin[i] = (int16_t)-st->pmax[i];
            }
        }
        for (t = 0; t < 4; t++) {
            unsigned j = 0;
            if (!f->tflags[t])
                continue;
            g = 1;
            for (i = 2; i < 68; i++) {
                int16_t v = (int16_t)(f->tv[t][i] * 60u / s);
                if (i == te_group_first[g]) {
                    j = 0;
                    g++;
                }
                if (j % 4 == 0)
                    tw_put(w, 1);
                if (te_bit(f->mask, i)) {
                    tw_putn(w, f->tv[t][i], 5);
                    if (t == 0)
                        st->imax[i] = v;
                    else if (t == 1)
                        st->imin[i] = (int16_t)-v;
                    else if (t == 2)
                        st->pmax[i] = v;
                    else
                        st->pmin[i] = (int16_t)-v;
                }
                j++;
            }
        }
        for (k = 0; k < 7; k++) {
            int32_t b = te_sub_max(k, st->fq);
            tm_reset(&st->models[k], (uint32_t)(2 * b + 1));
        }
        for (i = 2; i < 68; i++)
            tm_reset(&st->models[7 + i - 2], (uint32_t)(st->pmax[i] - st->pmin[i] + 1));
    }
    for (k = 0; k < 2; k++) { /* FAP 1 segment, FAP 2 segment */
        unsigned first = k ? 3u : 0u, count = k ? 4u : 3u, j;
        if (!te_bit(st->mask, k))
            continue;
        te_start(&e, w);
        for (j = first; j < first + count; j++) {
            int32_t b = te_sub_max(j, st->fq);
            if (is_intra)
                te_uniform(&e, w, (uint32_t)f->sub[j], (uint32_t)(b + 1));
            else
                te_model(&e, w, &st->models[j], (uint32_t)(f->sub[j] + b));
        }
        te_flush(&e, w);
        if (k == 0) {
            tw_put(w, f->vdef);
        } else {
            tw_put(w, f->init_face);
            tw_put(w, f->edef);
        }
    }
    te_start(&e, w);
    for (i = 2; i < 68; i++) {
        if (!te_bit(st->mask, i))
            continue;
        if (is_intra)
            te_uniform(&e, w, (uint32_t)(f->level[i] - st->imin[i]), (uint32_t)(st->imax[i] - st->imin[i] + 1));
        else
            te_model(&e, w, &st->models[7 + i - 2], (uint32_t)(f->level[i] - st->pmin[i]));
    }
    te_flush(&e, w);
}

#endif /* FBA_TESTENC_H */
