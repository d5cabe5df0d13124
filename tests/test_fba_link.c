/* SPDX-License-Identifier: Zlib */
/* The firmware link encoder (include/pepfap_fba_link.h) against the general encoder: the same
 * bytes, frame for frame and at the end, for every profile (fap_quant 1, 2, 4, 8; built-in and
 * fitted ranges), with and without start codes and the integrity field, over the paper's
 * expressions, every PEP sign corner, random PEP frames (10^5 and more in all), both sides and
 * the symmetric mode, and FAP frames at and beyond their range limits (clamped). The rare cases
 * (start code left out, start-code emulation with its alternative group masks, nudges) are
 * counted from the general encoder's events and the frame headers, and must occur. The
 * generated profiles are checked against the library's own derivation (fba_uniform_prepare(),
 * pepfap_fba_pep_ranges(), fba_range_levels()); our decoder reads the link's stream back to
 * the spec's quantiser (re-implemented here) applied to the input. */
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

static const pepfap_fba_link_profile_t *const profiles[8] = {
    &pepfap_fba_link_q1, &pepfap_fba_link_q1_fitted, &pepfap_fba_link_q2, &pepfap_fba_link_q2_fitted,
    &pepfap_fba_link_q4, &pepfap_fba_link_q4_fitted, &pepfap_fba_link_q8, &pepfap_fba_link_q8_fitted};
static const unsigned profile_q[8] = {1, 1, 2, 2, 4, 4, 8, 8};

static uint32_t rng = 1u;
static uint32_t next_rand(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 17;
    rng ^= rng << 5;
    return rng;
}

/* ---- the profiles ------------------------------------------------------------------------ */
static void profiles_match_the_library(void **state)
{
    unsigned p, s, i, n = 0;
    (void)state;
    for (i = 2; i < PEPFAP_NUM_FAPS; i++) /* the slots: pep_to_fap()'s low-level FAPs, ascending */
        if (pepfap_tab_pep_mask[i >> 3] & (1u << (i & 7u)))
            assert_int_equal(pepfap_tab_link_index[n++], i);
    assert_int_equal(n, PEPFAP_TAB_LINK_FAPS);
    assert_int_equal(n, 40);
    for (p = 0; p < 8; p++) {
        const struct pepfap_fba_link_profile *pr = profiles[p];
        pepfap_fba_ranges_t want, got;
        pepfap_fba_config_t ec;
        pepfap_fba_link_config_t lc = {profiles[p], 25, PEPFAP_FBA_START_CODES, 0};
        assert_int_equal(pr->fap_quant, profile_q[p]);
        assert_int_equal(pepfap_fba_link_enc_config(&lc, &ec, &got), PEPFAP_OK);
        assert_int_equal(ec.fap_quant, profile_q[p]);
        if (pr->fitted) {
            assert_int_equal(pepfap_fba_pep_ranges(profile_q[p], 0, &want), PEPFAP_OK);
            assert_ptr_equal(ec.ranges, &got);
            assert_memory_equal(&want, &got, sizeof want);
        } else {
            assert_null(ec.ranges);
        }
        for (s = 0; s < n; s++) {
            const pepfap_link_fap_t *t = &pr->fap[s];
            unsigned idx = pepfap_tab_link_index[s];
            unsigned vmax = pr->fitted ? want.intra_max[idx] : fba_default_range_v(idx, 0);
            unsigned vmin = pr->fitted ? want.intra_min[idx] : vmax;
            int16_t max = fba_range_levels(vmax, profile_q[p]), min = (int16_t)-fba_range_levels(vmin, profile_q[p]);
            uint16_t nsh, inv;
            assert_int_equal(t->vmax, vmax);
            assert_int_equal(t->vmin, vmin);
            assert_int_equal(t->min, min);
            fba_uniform_prepare((uint16_t)(max - min + 1), &nsh, &inv);
            assert_int_equal(t->nsh, nsh);
            assert_int_equal(t->inv, inv);
            assert_int_equal(1u << t->shift, fba_step_ll(idx, profile_q[p]));
        }
    }
}

/* ---- the frames -------------------------------------------------------------------------- */
enum { SRC_EXPR, SRC_CORNER, SRC_RANDOM, SRC_SLOWFAP, SRC_SPARSE, SRC_RUNS };

/* Symmetric mode of the frames: 0 at random per frame, 1 always, 2 never. A stream with range
 * tables every table_period frames needs one mask (the tables hold the masked FAPs' codes only,
 * SPEC.md 4.1): the decoder tests use 1 or 2. */
static unsigned sym_mode;

/* Frame k of a source. */
static void make_frame(unsigned src, unsigned k, pepfap_fap_frame_t *f)
{
    pepfap_pep_frame_t pep;
    unsigned i, opts = PEPFAP_DEFAULT_OPTIONS;
    memset(&pep, 0, sizeof pep);
    if (src == SRC_EXPR) {
        assert_true(pepfap_expression_pep((pepfap_expression_id_t)(k % PEPFAP_NUM_EXPRESSIONS),
                                          (pepfap_q14_t)((k * 331u) % 16385u), &pep) >= 0);
    } else if (src == SRC_CORNER) { /* bit j of k: the sign of PEP j; k >> 12 the options */
        for (i = 0; i < PEPFAP_NUM_PEPS; i++)
            pep.value[i] = (pepfap_q14_t)(((k >> i) & 1u) ? -PEPFAP_Q14_ONE : PEPFAP_Q14_ONE);
        opts = (k >> 12) & 1u ? PEPFAP_COUPLING : PEPFAP_DEFAULT_OPTIONS;
    } else if (src == SRC_RANDOM) {
        for (i = 0; i < PEPFAP_NUM_PEPS; i++) {
            uint32_t r = next_rand();
            pep.value[i] = (r & 7u) == 0 ? 0 : (r & 7u) == 1 ? 16384 : (r & 7u) == 2 ? -16384
                          : (pepfap_q14_t)((int32_t)((r >> 3) % 40961u) - 20480);
        }
        for (i = 0; i < PEPFAP_NUM_SIDED_PEPS; i++)
            pep.right[i] = (pepfap_q14_t)((int32_t)(next_rand() % 32769u) - 16384);
        opts = (next_rand() & 1u) ? PEPFAP_COUPLING : PEPFAP_DEFAULT_OPTIONS;
    }
    assert_true(pep_to_fap(&pep, opts, f) >= 0);
    if (src == SRC_SPARSE) { /* a few of the 40 FAPs, at their limits, beyond (clamped) or inside */
        unsigned s, density = (next_rand() & 1u) ? next_rand() % 3u + 1u : next_rand() % 40u + 1u;
        int32_t lo, hi;
        for (s = 0; s < PEPFAP_TAB_LINK_FAPS; s++) {
            unsigned n = pepfap_tab_link_index[s] + 1u;
            uint32_t r = next_rand();
            if (r % 40u >= density) {
                f->mask[(n - 1u) >> 3] = (uint8_t)(f->mask[(n - 1u) >> 3] & ~(1u << ((n - 1u) & 7u)));
                continue;
            }
            assert_int_equal(pepfap_fap_limits(n, &lo, &hi), PEPFAP_OK);
            r >>= 8;
            switch (r & 7u) {
            case 0: f->value[n - 1u] = hi; break;
            case 1: f->value[n - 1u] = lo; break;
            case 2: f->value[n - 1u] = 3 * hi; break;
            case 3: f->value[n - 1u] = hi / 2; break;
            case 4: f->value[n - 1u] = lo / 3; break;
            case 5: f->value[n - 1u] = lo + (int32_t)(next_rand() % (uint32_t)(hi - lo + 1)); break;
            default: f->value[n - 1u] = 0; break;
            }
        }
        return;
    }
    if (src == SRC_RUNS) { /* every FAP at its lowest / highest / middle level, or a mix: long
                              * runs of coded zeros (stuffing), ones, and owed (underflow) bits */
        unsigned n;
        for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
            int32_t lo, hi;
            unsigned mode = k % 4u == 3u ? next_rand() % 3u : k % 4u;
            if (!pepfap_fap_is_set(f, n) || pepfap_fap_limits(n, &lo, &hi) != PEPFAP_OK)
                continue;
            f->value[n - 1] = mode == 0u ? lo : mode == 1u ? hi : lo + (hi - lo) / 2;
        }
    }
    if (src == SRC_SLOWFAP) { /* at the limits, random in them, random in twice them (clamped) */
        unsigned n;
        for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
            int32_t lo, hi;
            if (!pepfap_fap_is_set(f, n) || pepfap_fap_limits(n, &lo, &hi) != PEPFAP_OK)
                continue;
            switch ((k / 25u) % 3u) {
            case 0: f->value[n - 1] = (next_rand() & 1u) ? hi : lo; break;
            case 1: f->value[n - 1] = lo + (int32_t)(next_rand() % (uint32_t)(hi - lo + 1)); break;
            default: f->value[n - 1] = 2 * lo + (int32_t)(next_rand() % (uint32_t)(2 * (hi - lo) + 1)); break;
            }
        }
    }
    if (sym_mode ? sym_mode == 1u : src != SRC_CORNER ? (next_rand() & 1u) : ((k >> 13) & 1u))
        (void)pepfap_fap_lr_drop_right(f); /* symmetric mode: 24 of the 40 where the sides agree */
}

/* ---- the comparison ------------------------------------------------------------------------ */
typedef struct {
    unsigned frames, clamped, sc_omitted, nudged, alt_mask, end_frames, forced_tables;
} counts_t;

static uint8_t link_stream[1u << 20];
static size_t link_len;
/* per frame of the last run_compare(): does it carry the range tables, where does it start */
#define FRAMES_MAX 256u
static uint8_t frame_tables[FRAMES_MAX];
static size_t frame_off[FRAMES_MAX];

/* A type-1 group mask of all 0s or all 1s in an intra header (after the plane start code or at
 * the frame's first bit): the alternative form of SPEC.md 7.1. Parses the header from bit pos. */
static unsigned bit_at(const uint8_t *b, size_t pos)
{
    return (b[pos >> 3] >> (7u - (pos & 7u))) & 1u;
}
static int has_alt_mask(const uint8_t *b, size_t pos)
{
    unsigned g, k, type, ones;
    pos += 3; /* is_intra, fba_object_mask */
    pos += bit_at(b, pos) ? 14u : 1u;
    pos += 7;
    for (g = 1; g <= PEPFAP_NUM_FAP_GROUPS; g++) {
        unsigned len = fba_group_first(g) - fba_group_first(g - 1u);
        type = bit_at(b, pos + 1) << 1 | bit_at(b, pos + 2);
        pos += 3;
        if (type != 1u)
            continue;
        for (k = 0, ones = 0; k < len; k++)
            ones += bit_at(b, pos + k);
        if (ones == 0u || ones == len)
            return 1;
        pos += len;
    }
    return 0;
}

static void run_compare(const pepfap_fba_link_config_t *lc, unsigned src, unsigned first, unsigned count,
                        counts_t *cnt)
{
    pepfap_fba_link_t link;
    pepfap_fba_enc_t enc;
    pepfap_fba_config_t ec;
    pepfap_fba_ranges_t ranges;
    pepfap_fap_frame_t f;
    uint8_t a[PEPFAP_FBA_FRAME_BYTES_MAX], b[PEPFAP_FBA_FRAME_BYTES_MAX];
    size_t la, lb, lsize;
    unsigned k, j, since = 0, have = 0, fitted;
    uint8_t covered[PEPFAP_MASK_BYTES] = {0}; /* the mask of the last frame that sent the tables */
    pepfap_err_t ra, rb;
    assert_int_equal(pepfap_fba_link_enc_config(lc, &ec, &ranges), PEPFAP_OK);
    assert_int_equal(pepfap_fba_link_init(&link, lc), PEPFAP_OK);
    assert_int_equal(pepfap_fba_enc_init(&enc, &ec, NULL, 0), PEPFAP_OK);
    link_len = 0;
    fitted = ec.ranges != NULL;
    for (k = first; k < first + count; k++) {
        unsigned due, new_fap = 0;
        make_frame(src, k, &f);
        /* SPEC.md 4.1, 4.7: a fitted stream sends the tables in a frame that masks a FAP the last
         * tables did not cover; both encoders must find that themselves (this is the rule's model) */
        for (j = 0; j < PEPFAP_MASK_BYTES; j++)
            new_fap |= (unsigned)(f.mask[j] & ~covered[j]);
        due = lc->table_period == 0u || !have || since + 1u >= lc->table_period;
        if (fitted && new_fap && !due)
            cnt->forced_tables++;
        due = due || (fitted && new_fap);
        if (k - first < FRAMES_MAX) {
            frame_tables[k - first] = (uint8_t)due;
            frame_off[k - first] = link_len;
        }
        if (due) {
            for (j = 0; j < PEPFAP_MASK_BYTES; j++)
                covered[j] = f.mask[j];
            since = 0;
            have = 1;
        } else if (since < 255u) {
            since++;
        }
        assert_int_equal(pepfap_fba_link_frame(&link, &f, NULL, 0, &lsize), PEPFAP_OK); /* sizing */
        ra = pepfap_fba_link_frame(&link, &f, a, sizeof a, &la);
        rb = pepfap_fba_enc_frame(&enc, &f, b, sizeof b, &lb);
        assert_int_equal(ra, rb);
        assert_true(ra >= 0);
        assert_int_equal(lsize, la);
        assert_true(la <= PEPFAP_FBA_LINK_FRAME_BYTES_MAX);
        if (la != lb || memcmp(a, b, la) != 0)
            fail_msg("frame %u (source %u, q %u, flags %u): %zu bytes, the general encoder %zu", k, src,
                     ec.fap_quant, lc->flags, la, lb);
        assert_int_equal(link.last_clamped, enc.last_clamped);
        cnt->frames++;
        cnt->clamped += ra == PEPFAP_CLAMPED;
        cnt->sc_omitted += (enc.last_events & PEPFAP_FBA_EV_SC_OMITTED) != 0u;
        cnt->nudged += (enc.last_events & PEPFAP_FBA_EV_NUDGED) != 0u;
        /* the header's first bit: after the start code, or where the last frame ended */
        if (lc->flags & PEPFAP_FBA_START_CODES && !(enc.last_events & PEPFAP_FBA_EV_SC_OMITTED)) {
            size_t at = 0;
            while (at + 4 <= la && !(a[at] == 0 && a[at + 1] == 0 && a[at + 2] == 1 && a[at + 3] == 0xBB))
                at++;
            assert_true(at + 4 <= la);
            cnt->alt_mask += (unsigned)has_alt_mask(a, (at + 4) * 8u);
        }
        if (link_len + la <= sizeof link_stream) {
            memcpy(link_stream + link_len, a, la);
            link_len += la;
        }
    }
    assert_int_equal(pepfap_fba_link_end(&link, a, sizeof a, &la), PEPFAP_OK);
    assert_int_equal(pepfap_fba_enc_end(&enc, b, sizeof b, &lb), PEPFAP_OK);
    assert_int_equal(la, lb);
    assert_memory_equal(a, b, la);
    assert_true(la <= PEPFAP_FBA_LINK_END_BYTES_MAX);
    cnt->end_frames += (enc.last_events & PEPFAP_FBA_EV_FORCED_INTRA) != 0u;
    if (link_len + la <= sizeof link_stream) {
        memcpy(link_stream + link_len, a, la);
        link_len += la;
    }
    assert_int_equal(pepfap_fba_link_frame(&link, &f, a, sizeof a, &la), PEPFAP_ERR_STATE);
}

static const uint8_t flag_sets[3] = {PEPFAP_FBA_START_CODES, PEPFAP_FBA_START_CODES | PEPFAP_FBA_INTEGRITY, 0};

/* Every profile and flag set, table_period 0 and 50, over every source. */
static void same_bytes_every_profile(void **state)
{
    counts_t c;
    unsigned p, fl, tp;
    (void)state;
    memset(&c, 0, sizeof c);
    for (p = 0; p < 8; p++)
        for (fl = 0; fl < 3; fl++)
            for (tp = 0; tp < 2; tp++) {
                pepfap_fba_link_config_t lc = {profiles[p], 25, flag_sets[fl], (uint8_t)(tp ? 50u : 0u)};
                rng = 7u + p * 6u + fl * 2u + tp;
                run_compare(&lc, SRC_EXPR, 0, 120, &c);
                run_compare(&lc, SRC_RANDOM, 0, 1000, &c);
                run_compare(&lc, SRC_SLOWFAP, 0, 300, &c);
            }
    print_message("profiles x flags x table periods: %u frames, %u clamped, %u start codes left out, "
                  "%u nudged, %u alternative masks, %u empty end frames, %u tables for a new FAP\n",
                  c.frames, c.clamped, c.sc_omitted, c.nudged, c.alt_mask, c.end_frames, c.forced_tables);
    assert_true(c.clamped > 0 && c.forced_tables > 0);
}

/* A run of exactly 22 zero bits followed by a 1 somewhere in the frame: a stuffing bit (start
 * codes have 23 zeros) */
static int has_stuffing(const uint8_t *b, size_t len)
{
    size_t pos, run = 0;
    for (pos = 0; pos < len * 8u; pos++) {
        if (!bit_at(b, pos)) {
            run++;
            continue;
        }
        if (run == 22u)
            return 1;
        run = 0;
    }
    return 0;
}

/* The writer's rare paths (bit-serial writer, AVR asm in bench/avr and tests/vec_link.c): long
 * runs of coded zeros with their stuffing bits, runs of ones, long owed-bit runs, every profile
 * and flag set; the same bytes as the general encoder, and stuffing must occur. */
static void same_bytes_long_runs(void **state)
{
    counts_t c;
    unsigned p, fl, k, stuffed = 0;
    (void)state;
    memset(&c, 0, sizeof c);
    for (p = 0; p < 8; p++)
        for (fl = 0; fl < 3; fl++) {
            pepfap_fba_link_config_t lc = {profiles[p], 25, flag_sets[fl], 50};
            rng = 91u + p * 3u + fl;
            run_compare(&lc, SRC_RUNS, 0, 200, &c);
            for (k = 0; k < 200u; k++)
                stuffed += (unsigned)has_stuffing(link_stream + frame_off[k],
                                                  (k + 1u < 200u ? frame_off[k + 1u] : link_len) - frame_off[k]);
        }
    print_message("long runs: %u frames, %u with a stuffing bit, %u nudged\n", c.frames, stuffed, c.nudged);
    assert_true(stuffed > 0);
}

/* Short streams (1 to 3 frames) of sparse masks, every profile and flag set: where the rare
 * cases live (the start code left out, an alternative group mask against a start-code
 * emulation, the empty intra frame pepfap_fba_enc_end() adds when the end code would trip the
 * last frame's look-ahead). */
static void same_bytes_sparse_masks_and_stream_ends(void **state)
{
    counts_t c;
    unsigned run;
    (void)state;
    memset(&c, 0, sizeof c);
    rng = 2024u;
    for (run = 0; run < 30000u; run++) {
        pepfap_fba_link_config_t lc = {profiles[next_rand() % 8u], 25, flag_sets[next_rand() % 3u],
                                       (uint8_t)(next_rand() % 3u)};
        run_compare(&lc, SRC_SPARSE, 0, 1u + next_rand() % 3u, &c);
    }
    print_message("sparse: %u frames, %u clamped, %u start codes left out, %u nudged, %u alternative "
                  "masks, %u empty end frames\n", c.frames, c.clamped, c.sc_omitted, c.nudged, c.alt_mask,
                  c.end_frames);
    assert_true(c.sc_omitted > 0 && c.alt_mask > 0 && c.end_frames > 0 && c.clamped > 0);
}

/* The two configurations of issue 11: the bench's (fap_quant 1, built-in ranges, start codes, all
 * 40 FAPs or the symmetric 24) and the serial demo's link (fap_quant 8, fitted, tables every 50
 * frames, CRC): every sign corner with and without coupling and symmetry, 10^5 random PEP frames
 * and 10^4 slow FAP frames each. */
static void same_bytes_issue_configurations(void **state)
{
    static const pepfap_fba_link_config_t cfgs[2] = {
        {&pepfap_fba_link_q1, 25, PEPFAP_FBA_START_CODES, 0},
        {&pepfap_fba_link_q8_fitted, 25, PEPFAP_FBA_START_CODES | PEPFAP_FBA_INTEGRITY, 50}};
    counts_t c;
    unsigned i, part;
    (void)state;
    for (i = 0; i < 2; i++) {
        memset(&c, 0, sizeof c);
        rng = 12345u + i;
        run_compare(&cfgs[i], SRC_CORNER, 0, 1u << 14, &c);
        for (part = 0; part < 10; part++)
            run_compare(&cfgs[i], SRC_RANDOM, part * 10000u, 10000, &c);
        run_compare(&cfgs[i], SRC_SLOWFAP, 0, 10000, &c);
        print_message("config %u: %u frames, %u clamped, %u start codes left out, %u nudged, "
                      "%u alternative masks\n", i, c.frames, c.clamped, c.sc_omitted, c.nudged, c.alt_mask);
        assert_true(c.frames >= 100000u);
        assert_true(c.clamped > 0);
    }
}

/* spec 8.3: round half up on the magnitude, exactly half a step to 0 */
/* Our decoder reads link_stream back: every frame, each value the quantiser's reconstruction of
 * the input (the expression frames lie inside every range: nothing clamped). */
static void decode_expr_stream(const pepfap_fba_link_config_t *lc, unsigned start, unsigned count)
{
    static uint8_t buf[1024];
    static uint16_t models[64];
    dec_loop_t dl;
    pepfap_fba_dec_info_t info;
    pepfap_fap_frame_t got, want;
    unsigned k = start, n, q = PEPFAP_RD_U8(&lc->profile->fap_quant);
    int r, ends = 0;
    dec_loop_init(&dl, buf, sizeof buf, models, sizeof models / sizeof models[0],
                  (uint8_t)(lc->flags & PEPFAP_FBA_INTEGRITY ? PEPFAP_FBADEC_INTEGRITY : 0u),
                  link_stream + frame_off[start], link_len - frame_off[start]);
    rng = 5u;
    for (n = 0; n < start; n++) /* the frames before it: the same random sides as run_compare() */
        make_frame(SRC_EXPR, n, &want);
    /* a receiver that joins at a later frame (start > 0) ends with the one end code it sees */
    while (ends < (start ? 1 : 2) && (r = dec_loop_next(&dl, &got, &info)) != PEPFAP_NEED_INPUT) {
        if (r == PEPFAP_END) {
            ends += dl.finished || start;
            continue;
        }
        if (r != PEPFAP_FRAME)
            fail_msg("q %u flags %u table period %u: frame %u dropped (%d)", q, lc->flags, lc->table_period, k, r);
        assert_true(info.is_intra);
        make_frame(SRC_EXPR, k, &want);
        dec_loop_check_values(&got, &want, q, 1, k);
        k++;
    }
    assert_int_equal(ends, start ? 1 : 2);
    assert_int_equal(k, count);
}

static void decoder_reads_the_link(void **state)
{
    counts_t c;
    unsigned p, fl;
    (void)state;
    memset(&c, 0, sizeof c);
    for (p = 0; p < 8; p++)
        for (fl = 0; fl < 2; fl++) {
            pepfap_fba_link_config_t lc = {profiles[p], 25, flag_sets[fl], (uint8_t)(p & 1u ? 50u : 0u)};
            /* (the tables every 50 frames with a changing mask: SPEC.md 4.7's rule, decoded) */
            unsigned sm;
            for (sm = 0; sm < 3u; sm++) { /* the mask changing at random (sm 0), or not */
                rng = 5u;
                sym_mode = sm;
                unsigned t;
                run_compare(&lc, SRC_EXPR, 0, 200, &c);
                decode_expr_stream(&lc, 0, 200);
                /* a receiver that joins at a later frame with the tables reads every frame from
                 * there: each one's mask lies inside the last tables sent (SPEC.md 4.1) */
                for (t = 1; t < 200u && lc.table_period > 1u && (flag_sets[fl] & PEPFAP_FBA_START_CODES); t++)
                    if (frame_tables[t])
                        decode_expr_stream(&lc, t, 200);
            }
            sym_mode = 0;
        }
}

static void bad_inputs_give_typed_errors(void **state)
{
    pepfap_fba_link_config_t lc = {&pepfap_fba_link_q8_fitted, 25, PEPFAP_FBA_START_CODES | PEPFAP_FBA_INTEGRITY, 50};
    pepfap_fba_link_t link;
    pepfap_fap_frame_t f;
    pepfap_fba_config_t ec;
    pepfap_fba_ranges_t rg;
    uint8_t buf[PEPFAP_FBA_LINK_FRAME_BYTES_MAX + 16];
    size_t len = 0, full, cap;
    (void)state;
    assert_int_equal(pepfap_fba_link_init(NULL, &lc), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_fba_link_init(&link, NULL), PEPFAP_ERR_NULL);
    lc.profile = NULL;
    assert_int_equal(pepfap_fba_link_init(&link, &lc), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_fba_link_enc_config(&lc, &ec, &rg), PEPFAP_ERR_NULL);
    lc.profile = &pepfap_fba_link_q8_fitted;
    lc.frame_rate = 0;
    assert_int_equal(pepfap_fba_link_init(&link, &lc), PEPFAP_ERR_ARG);
    lc.frame_rate = 25;
    lc.flags = PEPFAP_FBA_INTEGRITY;
    assert_int_equal(pepfap_fba_link_init(&link, &lc), PEPFAP_ERR_ARG);
    lc.flags = PEPFAP_FBA_START_CODES | PEPFAP_FBA_SC_INTRA;
    assert_int_equal(pepfap_fba_link_init(&link, &lc), PEPFAP_ERR_ARG);
    lc.flags = PEPFAP_FBA_START_CODES | PEPFAP_FBA_INTEGRITY;
    memset(&link, 0, sizeof link); /* never initialised */
    make_frame(SRC_EXPR, 3, &f);
    assert_int_equal(pepfap_fba_link_frame(&link, &f, buf, sizeof buf, &len), PEPFAP_ERR_STATE);
    assert_int_equal(pepfap_fba_link_end(&link, buf, sizeof buf, &len), PEPFAP_ERR_STATE);
    assert_int_equal(pepfap_fba_link_init(&link, &lc), PEPFAP_OK);
    assert_int_equal(pepfap_fba_link_frame(NULL, &f, buf, sizeof buf, &len), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_fba_link_frame(&link, NULL, buf, sizeof buf, &len), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_fba_link_frame(&link, &f, buf, sizeof buf, NULL), PEPFAP_ERR_NULL);
    assert_int_equal(pepfap_fba_link_end(&link, buf, sizeof buf, NULL), PEPFAP_ERR_NULL);
    /* FAPs the link does not carry: a viseme, a FAP pep_to_fap() never sets */
    pepfap_fap_set(&f, 1, 0);
    assert_int_equal(pepfap_fba_link_frame(&link, &f, buf, sizeof buf, &len), PEPFAP_ERR_ARG);
    make_frame(SRC_EXPR, 3, &f);
    pepfap_fap_set(&f, 68, 10);
    assert_int_equal(pepfap_fba_link_frame(&link, &f, buf, sizeof buf, &len), PEPFAP_ERR_ARG);
    /* every capacity below the frame: PEPFAP_ERR_BUF_SMALL, nothing past cap, state unchanged */
    make_frame(SRC_EXPR, 3, &f);
    assert_int_equal(pepfap_fba_link_frame(&link, &f, NULL, 0, &full), PEPFAP_OK);
    for (cap = 0; cap < full; cap++) {
        memset(buf, 0xA5, sizeof buf);
        assert_int_equal(pepfap_fba_link_frame(&link, &f, buf, cap, &len), PEPFAP_ERR_BUF_SMALL);
        for (len = cap; len < sizeof buf; len++)
            assert_int_equal(buf[len], 0xA5);
    }
    {
        pepfap_fba_link_t fresh;
        uint8_t want[sizeof buf];
        size_t wl;
        assert_int_equal(pepfap_fba_link_init(&fresh, &lc), PEPFAP_OK);
        assert_int_equal(pepfap_fba_link_frame(&fresh, &f, want, sizeof want, &wl), PEPFAP_OK);
        assert_int_equal(pepfap_fba_link_frame(&link, &f, buf, full, &len), PEPFAP_OK);
        assert_int_equal(len, wl);
        assert_memory_equal(buf, want, wl); /* the failed calls changed nothing */
    }
    assert_int_equal(pepfap_fba_link_end(&link, buf, 3, &len), PEPFAP_ERR_BUF_SMALL);
    assert_int_equal(pepfap_fba_link_end(&link, buf, sizeof buf, &len), PEPFAP_OK);
    assert_int_equal(len, 4u); /* integrity streams: aligned, the end code */
    assert_int_equal(pepfap_fba_link_end(&link, buf, sizeof buf, &len), PEPFAP_ERR_STATE);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(profiles_match_the_library),
        cmocka_unit_test(same_bytes_every_profile),
        cmocka_unit_test(same_bytes_issue_configurations),
        cmocka_unit_test(same_bytes_sparse_masks_and_stream_ends),
        cmocka_unit_test(same_bytes_long_runs),
        cmocka_unit_test(decoder_reads_the_link),
        cmocka_unit_test(bad_inputs_give_typed_errors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
