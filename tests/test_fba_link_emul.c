/* SPDX-License-Identifier: Zlib */
/* The link encoder's retries (src/fba_link_enc.c run_plan(), SPEC.md 4.7, 7.1) on frames built to
 * need them, byte for byte against the general encoder (fba_enc.c, the reference the link must
 * equal) and decoded back:
 *   - start-code emulations answered by an alternative group mask: FAP frames whose first coded
 *     values lie at the top of their range (the arithmetic coder's output then starts with a run
 *     of zeros) after a header ending in raw zeros, with masks, configurations and the carried
 *     partial byte (no start codes) varied so that the boundary between the header and the
 *     segment falls at every bit alignment; the frames of bench/seq_slowfap.c's ramp;
 *   - the nudge against false stuffing after the segment: frames found by a search (with the
 *     general encoder alone) that need one;
 *   - both at once (an emulation and false stuffing): the last FAP nudged against the stuffing
 *     and, with that nudge, an alternative group mask against the emulation (SPEC.md 7.1); the
 *     link, which stops its first pass at the emulation, must go back from the group mask it
 *     tried to the general encoder's answer. Frames of a search that main's encoders could not
 *     code (PEPFAP_ERR_VALUE), and variations of them.
 * Which retry a frame took is read from the general encoder's output and events, not from the
 * link: the header is parsed (an alternative mask is a type-1 group mask of all 0s or 1s), the
 * first pass's bits are rebuilt from it (the same header without that alternative, then the same
 * segment bits) and the start-code emulation that pass wrote is located: in the header, or where
 * the segment's first zeros meet the header's last ones (never inside the segment: at most 22
 * coded zeros in a row; that is why the link can stop a pass at it, run_plan()).
 * Every frame also goes through a second link into a buffer of exactly its size, and a sizing
 * call (out NULL). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "dec_loop.h"
#include "pepfap.h"
#include "pepfap_fba_link.h"
#include "../src/fba_internal.h"
#include "../src/pepfap_tables.h"

static uint32_t rng = 3u;
static uint32_t next_rand(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 17;
    rng ^= rng << 5;
    return rng;
}

typedef struct {
    unsigned frames, alt, nudged, both, sc, in_header, across, elsewhere, align[8], failed;
} tally_t;

static unsigned bit_at(const uint8_t *b, size_t pos)
{
    return (b[pos >> 3] >> (7u - (pos & 7u))) & 1u;
}

/* The intra header from bit pos (is_intra on, SPEC.md 4, spec 5.2): where the segment starts
 * (no range tables in the configurations here: checked), and the group written in its
 * alternative form (0: none) with where its mask bits start. */
static size_t parse_header(const uint8_t *b, size_t pos, unsigned *alt, size_t *alt_at)
{
    unsigned g, k, ones;
    *alt = 0;
    assert_int_equal(bit_at(b, pos), 1u); /* is_intra */
    pos += 3;
    pos += bit_at(b, pos) ? 14u : 1u;
    pos += 7;
    for (g = 1; g <= PEPFAP_NUM_FAP_GROUPS; g++) {
        unsigned len = fba_group_first(g) - fba_group_first(g - 1u);
        unsigned type = bit_at(b, pos + 1) << 1 | bit_at(b, pos + 2);
        pos += 3;
        if (type != 1u)
            continue;
        for (k = 0, ones = 0; k < len; k++)
            ones += bit_at(b, pos + k);
        if (ones == 0u || ones == len) {
            assert_int_equal(*alt, 0u); /* one at a time */
            *alt = g;
            *alt_at = pos;
        }
        pos += len;
    }
    for (k = 0; k < 6u; k++) /* gender, coding_type, the four range-table flags: all 0 here */
        assert_int_equal(bit_at(b, pos + k), 0u);
    return pos + 6u;
}

/* The first pass of a frame whose final form has group alt's mask (len bits at alt_at) in its
 * alternative form: the same bits without that mask, its fap_mask_type 0 or 3 again. Locates the
 * byte-aligned 00 00 01 of that pass between the header's start h and a little past the
 * segment's start (bits of the frame from a[0]'s MSB; the real start codes lie before h). */
static void locate_emulation(const uint8_t *a, size_t la, size_t h, size_t seg, unsigned alt, size_t alt_at,
                             tally_t *t)
{
    static uint8_t bits[8u * PEPFAP_FBA_FRAME_BYTES_MAX];
    unsigned len = fba_group_first(alt) - fba_group_first(alt - 1u), type = bit_at(a, alt_at) ? 3u : 0u, z = 0;
    size_t n = 0, k, seg0 = seg - len;
    int found = 0;
    for (k = 0; k < 8u * la; k++) {
        if (k >= alt_at && k < alt_at + len)
            continue;
        bits[n++] = (uint8_t)bit_at(a, k);
    }
    bits[alt_at - 2u] = (uint8_t)(type >> 1); /* fap_mask_type of the group, before its mask */
    bits[alt_at - 1u] = (uint8_t)(type & 1u);
    for (k = h & ~(size_t)7u; k + 8u <= n; k += 8u) { /* to the frame's end (any integrity field too) */
        unsigned byte = 0, j;
        for (j = 0; j < 8u; j++)
            byte = byte << 1 | bits[k + j];
        if (byte == 1u && z >= 2u) {
            if (k + 8u <= seg0) {
                t->in_header++;
            } else if (k + 8u <= seg0 + 23u) { /* the 1 is the segment's first (at most 22 zeros before) */
                t->across++;
            } else {
                t->elsewhere++;
                continue;
            }
            found = 1;
            t->align[seg0 & 7u]++;
        }
        z = byte == 0u ? z + 1u : 0u;
    }
    assert_true(found);
}

static uint8_t stream[1u << 20];
static size_t stream_len;
static pepfap_fap_frame_t inputs[4096];
static uint8_t nudged_frame[4096];

/* One frame through both encoders (and a second link into a buffer of exactly the frame's size) */
static void one_frame(pepfap_fba_link_t *lk, pepfap_fba_link_t *lk2, pepfap_fba_enc_t *enc, const pepfap_fap_frame_t *f,
                      tally_t *t)
{
    uint8_t a[PEPFAP_FBA_FRAME_BYTES_MAX], b[PEPFAP_FBA_FRAME_BYTES_MAX], c[PEPFAP_FBA_FRAME_BYTES_MAX];
    size_t la, lb, lc, ls, h = lk->nacc + (t->frames ? 0u : 32u), seg, alt_at = 0; /* (the object start code) */
    unsigned alt;
    pepfap_err_t ra, rb;
    pepfap_err_t rs = pepfap_fba_link_frame(lk, f, NULL, 0, &ls);
    ra = pepfap_fba_link_frame(lk, f, a, sizeof a, &la);
    rb = pepfap_fba_enc_frame(enc, f, b, sizeof b, &lb);
    assert_int_equal(ra, rb);
    assert_int_equal(rs, ra);
    if (ra < 0) { /* no attempt works (SPEC.md 7.1): both say so, and both keep their state */
        assert_int_equal(ra, PEPFAP_ERR_VALUE);
        assert_int_equal(pepfap_fba_link_frame(lk2, f, c, sizeof c, &lc), ra);
        t->failed++;
        return;
    }
    assert_int_equal(ls, la);
    assert_int_equal(la, lb);
    assert_memory_equal(a, b, la);
    assert_true(pepfap_fba_link_frame(lk2, f, c, la, &lc) >= 0);
    assert_int_equal(lc, la);
    assert_memory_equal(c, a, la);
    if ((lk->cfg.flags & PEPFAP_FBA_START_CODES) && !(enc->last_events & PEPFAP_FBA_EV_SC_OMITTED)) {
        size_t at = 0;
        while (at + 4u <= la && !(a[at] == 0 && a[at + 1] == 0 && a[at + 2] == 1 && a[at + 3] == 0xBB))
            at++;
        assert_true(at + 4u <= la);
        h = (at + 4u) * 8u;
    }
    seg = parse_header(a, h, &alt, &alt_at);
    if (alt) {
        t->alt++;
        locate_emulation(a, la, h, seg, alt, alt_at, t);
    }
    if (t->frames < sizeof nudged_frame) {
        inputs[t->frames] = *f;
        nudged_frame[t->frames] = (enc->last_events & PEPFAP_FBA_EV_NUDGED) != 0u;
    }
    t->nudged += (enc->last_events & PEPFAP_FBA_EV_NUDGED) != 0u;
    t->both += alt && (enc->last_events & PEPFAP_FBA_EV_NUDGED) != 0u;
    t->sc += (enc->last_events & PEPFAP_FBA_EV_START_CODE) != 0u;
    t->frames++;
    assert_true(stream_len + la <= sizeof stream);
    memcpy(stream + stream_len, a, la);
    stream_len += la;
}

/* The stream decoded back: every frame, each value its quantised input (the inputs lie in their
 * ranges); a nudged frame: all but its last value so, that one a step or two off (SPEC.md 7: up
 * to 2.5 steps from the input). */
static void decode_back(const pepfap_fba_link_config_t *lc, const tally_t *t)
{
    static uint8_t buf[1024];
    static uint16_t models[64];
    dec_loop_t dl;
    pepfap_fba_dec_info_t info;
    pepfap_fap_frame_t got;
    unsigned k = 0, q = PEPFAP_RD_U8(&lc->profile->fap_quant);
    int r, ends = 0;
    dec_loop_init(&dl, buf, sizeof buf, models, sizeof models / sizeof models[0],
                  (uint8_t)(lc->flags & PEPFAP_FBA_INTEGRITY ? PEPFAP_FBADEC_INTEGRITY : 0u), stream, stream_len);
    while (ends < 2 && (r = dec_loop_next(&dl, &got, &info)) != PEPFAP_NEED_INPUT) {
        if (r == PEPFAP_END) {
            ends += dl.finished;
            continue;
        }
        if (r != PEPFAP_FRAME)
            fail_msg("frame %u dropped (%d)", k, r);
        assert_true(k < t->frames);
        if (!nudged_frame[k]) {
            dec_loop_check_values(&got, &inputs[k], q, 1, k);
        } else {
            unsigned n, off = 0, which = 0, last = 0;
            for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
                pepfap_fap_info_t fi;
                int32_t step, v;
                if (!pepfap_fap_is_set(&inputs[k], n))
                    continue;
                assert_int_equal(pepfap_fap_info(n, &fi), PEPFAP_OK);
                step = (int32_t)fi.qp * (int32_t)q;
                v = dec_loop_quant(inputs[k].value[n - 1], step) * step;
                last = n;
                if (got.value[n - 1] != v) {
                    off++;
                    which = n;
                    assert_true(labs((long)(got.value[n - 1] - v)) <= 2L * step);
                    assert_true(2L * labs((long)(got.value[n - 1] - inputs[k].value[n - 1])) <= 5L * step);
                }
            }
            assert_int_equal(off, 1u);
            assert_int_equal(which, last); /* false stuffing: the last FAP (none of the first here) */
        }
        k++;
    }
    assert_int_equal(k, t->frames);
}

/* Both encoders (and the second link) at the start of a stream */
typedef struct {
    pepfap_fba_link_t lk, lk2;
    pepfap_fba_enc_t enc;
    tally_t t;
} encoders_t;

static void stream_begin(const pepfap_fba_link_config_t *lc, encoders_t *e)
{
    pepfap_fba_config_t ec;
    pepfap_fba_ranges_t ranges;
    assert_int_equal(pepfap_fba_link_enc_config(lc, &ec, &ranges), PEPFAP_OK);
    assert_int_equal(pepfap_fba_link_init(&e->lk, lc), PEPFAP_OK);
    assert_int_equal(pepfap_fba_link_init(&e->lk2, lc), PEPFAP_OK);
    assert_int_equal(pepfap_fba_enc_init(&e->enc, &ec, NULL, 0), PEPFAP_OK);
    memset(&e->t, 0, sizeof e->t);
    stream_len = 0;
}

/* The end of the stream, equal from both, then the whole stream decoded */
static void stream_end(const pepfap_fba_link_config_t *lc, encoders_t *e)
{
    uint8_t a[PEPFAP_FBA_FRAME_BYTES_MAX], b[PEPFAP_FBA_FRAME_BYTES_MAX];
    size_t la, lb;
    assert_int_equal(pepfap_fba_link_end(&e->lk, a, sizeof a, &la), PEPFAP_OK);
    assert_int_equal(pepfap_fba_enc_end(&e->enc, b, sizeof b, &lb), PEPFAP_OK);
    assert_int_equal(la, lb);
    assert_memory_equal(a, b, la);
    memcpy(stream + stream_len, a, la);
    stream_len += la;
    decode_back(lc, &e->t);
}

static encoders_t encs;

static void run_stream(const pepfap_fba_link_config_t *lc, void (*make)(unsigned, pepfap_fap_frame_t *), unsigned n,
                       tally_t *t)
{
    pepfap_fap_frame_t f;
    unsigned k;
    stream_begin(lc, &encs);
    for (k = 0; k < n; k++) {
        make(k, &f);
        one_frame(&encs.lk, &encs.lk2, &encs.enc, &f, &encs.t);
    }
    stream_end(lc, &encs);
    *t = encs.t;
}

/* pep_to_fap()'s mask, values 0 */
static void base_frame(pepfap_fap_frame_t *f)
{
    pepfap_pep_frame_t zero;
    memset(&zero, 0, sizeof zero);
    assert_true(pep_to_fap(&zero, PEPFAP_DEFAULT_OPTIONS, f) >= 0);
}

static void limits(unsigned n, int32_t *lo, int32_t *hi, int32_t *qp)
{
    pepfap_fap_info_t fi;
    assert_int_equal(pepfap_fap_limits(n, lo, hi), PEPFAP_OK);
    assert_int_equal(pepfap_fap_info(n, &fi), PEPFAP_OK);
    *qp = (int32_t)fi.qp;
}

/* bench/seq_slowfap.c's ramp (its frame 19 is the bench's only retry): frame k of a ramp of 25 */
static void make_ramp(unsigned k, pepfap_fap_frame_t *f)
{
    unsigned n;
    base_frame(f);
    for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
        int32_t lo, hi, qp;
        if (!pepfap_fap_is_set(f, n))
            continue;
        limits(n, &lo, &hi, &qp);
        f->value[n - 1] = lo + (int32_t)(k % 25u) * 60 * qp;
        if (f->value[n - 1] > hi)
            f->value[n - 1] = hi;
    }
}

/* The first masked FAPs at (or a level or two under) the top of their range, the others at
 * random in it; FAPs dropped from the mask at random (the header's length and its last groups'
 * types vary, so does the boundary's alignment); half the frames in symmetric mode. */
static unsigned cur_q = 1; /* the fap_quant of the stream */
static void make_top_first(unsigned k, pepfap_fap_frame_t *f)
{
    unsigned n, top = 1u + next_rand() % 4u, drop = next_rand() % 4u;
    (void)k;
    base_frame(f);
    for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
        int32_t lo, hi, qp;
        if (!pepfap_fap_is_set(f, n))
            continue;
        if (drop && next_rand() % 16u < drop && top == 0u) {
            f->mask[(n - 1u) >> 3] = (uint8_t)(f->mask[(n - 1u) >> 3] & ~(1u << ((n - 1u) & 7u)));
            continue;
        }
        limits(n, &lo, &hi, &qp);
        qp *= (int32_t)cur_q; /* the step: levels lo / step .. hi / step (rounded in), nothing clamped */
        lo = (lo + qp - 1) / qp;
        hi /= qp;
        if (top) {
            top--;
            f->value[n - 1] = (hi - (int32_t)(next_rand() % 3u)) * qp;
        } else {
            f->value[n - 1] = (lo + (int32_t)(next_rand() % (uint32_t)(hi - lo + 1))) * qp;
        }
    }
    if (next_rand() & 1u)
        (void)pepfap_fap_lr_drop_right(f);
}

static const pepfap_fba_link_config_t configs[] = {
    {&pepfap_fba_link_q1, 25, PEPFAP_FBA_START_CODES, 0},
    {&pepfap_fba_link_q1, 25, PEPFAP_FBA_START_CODES | PEPFAP_FBA_INTEGRITY, 0},
    {&pepfap_fba_link_q1, 25, 0, 0},
    {&pepfap_fba_link_q2, 25, 0, 0},
    {&pepfap_fba_link_q8, 25, PEPFAP_FBA_START_CODES, 0},
};

static void ramp_takes_an_alternative_mask(void **state)
{
    tally_t t;
    (void)state;
    run_stream(&configs[0], make_ramp, 100, &t);
    print_message("ramp: %u frames, %u alternative masks (across the boundary %u, in the header %u)\n", t.frames,
                  t.alt, t.across, t.in_header);
    assert_int_equal(t.alt, 4u); /* frames 19, 44, 69, 94: the bench's */
    assert_int_equal(t.across, 4u);
    assert_int_equal(t.nudged, 0u);
}

static void alternative_masks_at_every_alignment(void **state)
{
    tally_t t, all;
    unsigned c, k;
    (void)state;
    memset(&all, 0, sizeof all);
    for (c = 0; c < sizeof configs / sizeof configs[0]; c++) {
        cur_q = PEPFAP_RD_U8(&configs[c].profile->fap_quant);
        run_stream(&configs[c], make_top_first, 4000, &t);
        print_message("config %u: %u frames, %u alternative masks (across %u, header %u, other %u), %u nudged\n",
                      c, t.frames, t.alt, t.across, t.in_header, t.elsewhere, t.nudged);
        all.alt += t.alt;
        all.across += t.across;
        all.in_header += t.in_header;
        all.elsewhere += t.elsewhere;
        for (k = 0; k < 8u; k++)
            all.align[k] += t.align[k];
    }
    for (k = 0; k < 8u; k++) {
        print_message("  segment starting at bit %u of a byte: %u\n", k, all.align[k]);
        assert_true(all.align[k] > 0u);
    }
    assert_true(all.across > 0u);
    assert_int_equal(all.elsewhere, 0u); /* never where only coded bits are */
}

/* Frames that end their segment in false stuffing (a run of 22 coded zeros, SPEC.md 7): the
 * last FAP moves by a step. Found by a search with the general encoder alone (12 million
 * random frames of 3..5 FAPs near the middle of their range, fap_quant 1: these 4); each is
 * nudged whatever comes before it (the segment's end does not depend on the header). Every
 * FAP number, value; 0 ends a frame. */
static const int16_t stuffing_frames[4][11] = {
    {11, -4, 31, -26, 38, 12, 53, 0, 56, -30, 0},
    {9, -10, 22, 15, 56, 0, 60, -30, 0},
    {7, -4, 10, 40, 12, 0, 19, -20, 0},
    {32, -40, 33, -40, 35, 14, 59, 0, 60, -30, 0}};

/* Frame k: a found frame every other frame, between them ramp frames (the carried partial byte
 * and the last frame's window differ each time). */
static void make_stuffing(unsigned k, pepfap_fap_frame_t *f)
{
    const int16_t *v = stuffing_frames[(k / 2u) % 4u];
    if (k & 1u) {
        make_ramp(k * 7u, f);
        return;
    }
    memset(f, 0, sizeof *f);
    for (; *v != 0; v += 2) {
        unsigned n = (unsigned)v[0];
        f->mask[(n - 1u) >> 3] = (uint8_t)(f->mask[(n - 1u) >> 3] | 1u << ((n - 1u) & 7u));
        f->value[n - 1u] = v[1];
    }
}

static void nudges_against_false_stuffing(void **state)
{
    tally_t t;
    unsigned c;
    (void)state;
    for (c = 0; c < 3u; c++) { /* q1: start codes, start codes + integrity, none */
        run_stream(&configs[c], make_stuffing, 64, &t);
        print_message("config %u: %u frames, %u nudged, %u alternative masks\n", c, t.frames, t.nudged, t.alt);
        assert_int_equal(t.nudged, 32u);
    }
}

/* A start-code emulation where the segment's first zeros meet the header AND false stuffing at
 * the segment's end (found by a search over such frames, fap_quant 1, no start codes), which
 * main's encoders (e0574d0) could not code: fba_enc.c answered the false stuffing (the last FAP
 * nudged), never trying a group mask, and as every nudge of the last FAP keeps the segment's
 * first bits, and so the emulation, it gave up (PEPFAP_ERR_VALUE). Now the group masks are
 * tried with each such nudge (SPEC.md 7.1). The link, which stops the first pass at the
 * emulation, tries a group mask, finds the hazard in that whole pass and must go back
 * (run_plan()) to the same answer. The emulation needs the frame to start at the given bit of
 * a byte (the partial byte the last frame left); the hazard does not: at any other bit the
 * frame is nudged only. */
static const int16_t rollback_frames[4][14] = {
    {1, 3, 4319, 4, 1199, 5, 3720, 10, 2, 12, 0, 19, -20, 0},
    {5, 3, 4320, 4, 1198, 38, -21, 53, 0, 56, -25, 0},
    {7, 3, 4318, 4, 1200, 5, 3718, 22, 4, 56, 0, 60, -30, 0},
    {2, 3, 4320, 4, 1198, 5, 3718, 10, 110, 12, 0, 19, -20, 0}};

/* rollback_frames[j], every value moved by -2..2 steps (within its range) with odds 1 in 3
 * when jitter is set */
static void rollback_frame(unsigned j, int jitter, pepfap_fap_frame_t *f)
{
    const int16_t *v = rollback_frames[j] + 1;
    memset(f, 0, sizeof *f);
    for (; *v != 0; v += 2) {
        unsigned n = (unsigned)v[0];
        int32_t x = v[1], lo, hi, qp;
        limits(n, &lo, &hi, &qp);
        if (jitter && next_rand() % 3u == 0u)
            x += ((int32_t)(next_rand() % 5u) - 2) * qp;
        f->mask[(n - 1u) >> 3] = (uint8_t)(f->mask[(n - 1u) >> 3] | 1u << ((n - 1u) & 7u));
        f->value[n - 1u] = x < lo ? lo : x > hi ? hi : x;
    }
}

/* Byte-aligned 00 00 01 in the stream, counted here (not by the encoders' check) */
static unsigned prefixes(void)
{
    unsigned c = 0;
    size_t i;
    for (i = 0; i + 2u < stream_len; i++)
        c += stream[i] == 0u && stream[i + 1u] == 0u && stream[i + 2u] == 1u;
    return c;
}

static void emulation_and_false_stuffing(void **state)
{
    pepfap_fap_frame_t f;
    unsigned k, r, both;
    (void)state;
    stream_begin(&configs[2], &encs);
    for (k = 0; k < 4u * 8u; k++) { /* each frame after each partial byte length */
        for (r = 0; r < 64u && encs.lk.nacc != k % 8u; r++) { /* a filler frame to reach it */
            unsigned m = r % 12u, s;
            make_ramp(r * 5u + k, &f);
            for (s = 1u + m; s < PEPFAP_TAB_LINK_FAPS; s++) { /* the first m + 1 FAPs of it */
                unsigned n = pepfap_tab_link_index[s];
                f.mask[n >> 3] = (uint8_t)(f.mask[n >> 3] & ~(1u << (n & 7u)));
            }
            one_frame(&encs.lk, &encs.lk2, &encs.enc, &f, &encs.t);
        }
        assert_int_equal(encs.lk.nacc, k % 8u);
        rollback_frame(k / 8u, 0, &f);
        r = encs.t.nudged;
        both = encs.t.both;
        one_frame(&encs.lk, &encs.lk2, &encs.enc, &f, &encs.t);
        assert_int_equal(encs.t.nudged, r + 1u); /* the stuffing, at every alignment */
        /* the emulation: a group mask with the nudge, at the one alignment */
        assert_int_equal(encs.t.both - both, k % 8u == (unsigned)rollback_frames[k / 8u][0]);
    }
    stream_end(&configs[2], &encs);
    print_message("%u frames, %u nudged, %u alternative masks, %u both, %u not codable\n", encs.t.frames,
                  encs.t.nudged, encs.t.alt, encs.t.both, encs.t.failed);
    assert_int_equal(encs.t.failed, 0u);
    assert_int_equal(encs.t.both, 4u);
    assert_int_equal(encs.t.sc, 0u);
    assert_int_equal(prefixes(), 2u); /* the object start code and the end code */
}

/* Variations of those frames, one after the other (the partial byte and the window the last
 * frame left vary): about 4 % of them main could not code (a search over a million: 38,996);
 * now every one is coded, byte for byte the same by both encoders, and decoded back. */
static void variations_of_them(void **state)
{
    pepfap_fap_frame_t f;
    unsigned c, k;
    (void)state;
    for (c = 0; c < 3u; c++) { /* q1: start codes, + integrity, none */
        rng = 7u + c;
        stream_begin(&configs[c], &encs);
        for (k = 0; k < 3000u; k++) {
            rollback_frame(next_rand() % 4u, 1, &f);
            one_frame(&encs.lk, &encs.lk2, &encs.enc, &f, &encs.t);
        }
        stream_end(&configs[c], &encs);
        print_message("config %u: %u frames, %u nudged, %u alternative masks, %u both, %u not codable\n", c,
                      encs.t.frames, encs.t.nudged, encs.t.alt, encs.t.both, encs.t.failed);
        assert_int_equal(encs.t.failed, 0u);
        assert_true(encs.t.both >= 5u);
        assert_int_equal(prefixes(), 2u + encs.t.sc); /* and the plane start codes */
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(ramp_takes_an_alternative_mask),
        cmocka_unit_test(alternative_masks_at_every_alignment),
        cmocka_unit_test(nudges_against_false_stuffing),
        cmocka_unit_test(emulation_and_false_stuffing),
        cmocka_unit_test(variations_of_them),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
