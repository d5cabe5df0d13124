/* SPDX-License-Identifier: Zlib */
/*
 * The bit writer's piece paths (issue 11, src/fba_bitw.c): fba_bitw_raw_bits() writes a field of
 * up to 16 bits in one piece, fba_bitw_coded_bits() a run of coded bits and its follow bits in
 * one or two pieces, both with the byte merge of piece_out(). The reference is the writer fed
 * one raw bit at a time (fba_bitw_raw(): put() per bit, no piece code), with the zero-run filter
 * of spec 6.4 modelled here (a '1' stuffed after 22 coded zeros). Random fields, runs and follow counts, at every alignment,
 * with segment ends in between (they open the look-ahead windows that send the writer down its
 * bit-by-bit paths): the bytes, the partial byte and every flag of the writer must agree.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <string.h>

#include "../src/fba_internal.h"

static uint32_t rng = 5u;
static uint32_t rnd(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 17;
    rng ^= rng << 5;
    return rng;
}

/* One coded bit through the reference: the stuffing rule of spec 6.4, then the raw bit. */
static void ref_coded(fba_bitw_t *w, unsigned *run, unsigned bit)
{
    if (*run == 22u) {
        fba_bitw_raw(w, 1u);
        *run = 0;
    }
    fba_bitw_raw(w, bit);
    *run = bit ? 0u : *run + 1u;
}

static int same(const fba_bitw_t *a, const fba_bitw_t *b, const uint8_t *ba, const uint8_t *bb)
{
    return a->len == b->len && memcmp(ba, bb, a->len < a->cap ? a->len : a->cap) == 0 && a->acc == b->acc &&
           a->nacc == b->nacc && a->next_bit == b->next_bit &&
           a->watch == b->watch && a->hazard == b->hazard && a->hazard_tag == b->hazard_tag &&
           a->zbytes == b->zbytes && a->emul == b->emul && a->crc == b->crc && a->overflow == b->overflow;
}

static void pieces_equal_bit_by_bit(void **state)
{
    static uint8_t fast_buf[4096], ref_buf[4096];
    unsigned t, op, k, mismatches = 0, ops = 0;
    (void)state;
    for (t = 0; t < 300u; t++) {
        fba_bitw_t fast, ref;
        unsigned run = 0;
        uint8_t nacc = (uint8_t)(rnd() % 8u), acc = (uint8_t)(rnd() & (0xFF00u >> nacc));
        fba_bitw_init(&fast, fast_buf, sizeof fast_buf, acc, nacc, 0);
        fba_bitw_init(&ref, ref_buf, sizeof ref_buf, acc, nacc, 0);
        if (t % 3u == 0u) {
            fba_bitw_crc_start(&fast);
            fba_bitw_crc_start(&ref);
        }
        for (op = 0; op < 60u && ref.len + 16u < sizeof ref_buf; op++, ops++) {
            uint32_t r = rnd();
            unsigned n = 1u + (unsigned)(r % 16u);
            /* fields rich in zeros too: zero runs, stuffing, 00 00 01 */
            uint16_t v = (uint16_t)(r >> 8 & (r & 0x10000u ? 0xFFFFu : 0x0101u));
            switch (r >> 28) {
            case 0:
            case 1:
            case 2:
            case 3:
            case 4: /* a raw field, low n bits, MSB first */
                fba_bitw_raw_bits(&fast, v, n);
                for (k = n; k-- > 0u;)
                    fba_bitw_raw(&ref, (unsigned)(v >> k) & 1u);
                break;
            case 5:
            case 6:
            case 7:
            case 8:
            case 9:
            case 10:
            case 11: { /* a coded run: the high n bits, the first one followed by opposites */
                uint32_t follow = (r >> 20 & 3u) == 0u ? r % 20u : 0u;
                unsigned first = (unsigned)(v >> 15);
                fba_bitw_coded_bits(&fast, v, n, follow);
                ref_coded(&ref, &run, first);
                for (k = 0; k < follow; k++)
                    ref_coded(&ref, &run, first ^ 1u);
                for (k = 1; k < n; k++)
                    ref_coded(&ref, &run, (unsigned)(v >> (15u - k)) & 1u);
                break;
            }
            case 12: /* a segment ends (arms a look-ahead window after a zero run) */
                ref.zero_run = (uint8_t)run; /* what the reference's segment ended with */
                fba_bitw_segment_end(&fast, (uint8_t)(r & 3u));
                fba_bitw_segment_end(&ref, (uint8_t)(r & 3u));
                run = 0;
                break;
            case 13:
                fba_bitw_segment_start(&fast);
                fba_bitw_segment_start(&ref);
                run = 0;
                break;
            default: /* 32-bit fields (start codes) */
                fba_bitw_raw_bits(&fast, r, 32);
                for (k = 32; k-- > 0u;)
                    fba_bitw_raw(&ref, (unsigned)(r >> k) & 1u);
                break;
            }
            if (!same(&fast, &ref, fast_buf, ref_buf) || fast.zero_run != run) {
                if (mismatches < 5u)
                    print_message("run %u op %u (kind %u): writers differ\n", t, op, (unsigned)(r >> 28));
                mismatches++;
                break;
            }
        }
    }
    assert_true(ops > 10000u);
    assert_int_equal(mismatches, 0);
}

/* A field written into a buffer too small: the piece path drops the bytes past cap and flags
 * the overflow as the bit-by-bit path does, writing nothing at or past out + cap. */
static void pieces_respect_cap(void **state)
{
    uint8_t buf[6];
    fba_bitw_t w;
    unsigned k;
    (void)state;
    memset(buf, 0xEE, sizeof buf);
    fba_bitw_init(&w, buf, 4, 0, 0, 0);
    for (k = 0; k < 4u; k++)
        fba_bitw_raw_bits(&w, 0xA5C3u, 16);
    assert_int_equal(w.len, 8);
    assert_int_equal(w.overflow, 1);
    assert_int_equal(buf[0], 0xA5);
    assert_int_equal(buf[1], 0xC3);
    assert_int_equal(buf[3], 0xC3);
    assert_int_equal(buf[4], 0xEE);
    assert_int_equal(buf[5], 0xEE);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(pieces_equal_bit_by_bit),
        cmocka_unit_test(pieces_respect_cap),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
