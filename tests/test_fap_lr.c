/* SPDX-License-Identifier: Zlib */
/* Left/right pairs, the symmetric mode's mask filter and MPEG-4's left-right interpolation
 * (src/fap_lr.c, SPEC.md "Symmetric mode"), and the decoder applying it (on by default,
 * PEPFAP_FBADEC_NO_LR switches it off). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <cmocka.h>

#include "pepfap.h"

/* The twin of a FAP name: "_l_" <-> "_r_", "_lm" <-> "_rm" (spec section 2 names). */
static int twin_name(const char *name, char *out, size_t cap, int *is_left)
{
    const char *p;
    snprintf(out, cap, "%s", name);
    if ((p = strstr(name, "_l_")) != NULL || (p = strstr(name, "_lm")) != NULL) {
        out[p - name + 1] = 'r';
        *is_left = 1;
        return 1;
    }
    if ((p = strstr(name, "_r_")) != NULL || (p = strstr(name, "_rm")) != NULL) {
        out[p - name + 1] = 'l';
        *is_left = 0;
        return 1;
    }
    return 0;
}

static void pairs_are_the_sided_names(void **state)
{
    unsigned k, l, r, n, found = 0;
    unsigned partner[PEPFAP_NUM_FAPS + 1] = {0};
    char twin[64];
    int is_left;
    (void)state;
    for (k = 0; k < PEPFAP_NUM_LR_PAIRS; k++) {
        assert_int_equal(pepfap_fap_lr_pair(k, &l, &r), PEPFAP_OK);
        assert_int_equal(partner[l], 0);
        assert_int_equal(partner[r], 0);
        partner[l] = r;
        partner[r] = l;
    }
    assert_int_equal(pepfap_fap_lr_pair(PEPFAP_NUM_LR_PAIRS, &l, &r), PEPFAP_ERR_ARG);
    assert_int_equal(pepfap_fap_lr_pair(0, NULL, &r), PEPFAP_ERR_NULL);
    /* every FAP named for a side has its twin as partner, and no other FAP has a partner */
    for (n = 1; n <= PEPFAP_NUM_FAPS; n++) {
        if (!twin_name(pepfap_fap_name(n), twin, sizeof twin, &is_left)) {
            assert_int_equal(partner[n], 0);
            continue;
        }
        found++;
        assert_int_not_equal(partner[n], 0);
        assert_string_equal(pepfap_fap_name(partner[n]), twin);
        if (is_left)
            assert_true(partner[n] == n + 1);
    }
    assert_int_equal(found, 2 * PEPFAP_NUM_LR_PAIRS);
}

static void interpolation_fills_the_unmasked_side(void **state)
{
    pepfap_fap_frame_t f;
    (void)state;
    pepfap_fap_clear(&f);
    pepfap_fap_set(&f, 19, 300);   /* left eyelid only */
    pepfap_fap_set(&f, 24, -5000); /* right eyeball yaw only */
    pepfap_fap_set(&f, 33, 10);    /* both brows, different: untouched */
    pepfap_fap_set(&f, 34, 20);
    pepfap_fap_set(&f, 3, 200);    /* no pair */
    f.value[6] = 77;               /* F7 unmasked, F6 unmasked: untouched */
    assert_int_equal(pepfap_fap_interpolate_lr(&f), 2);
    assert_true(pepfap_fap_is_set(&f, 20));
    assert_int_equal(f.value[19], 300);
    assert_true(pepfap_fap_is_set(&f, 23));
    assert_int_equal(f.value[22], -5000);
    assert_int_equal(f.value[32], 10);
    assert_int_equal(f.value[33], 20);
    assert_false(pepfap_fap_is_set(&f, 6));
    assert_false(pepfap_fap_is_set(&f, 7));
    assert_int_equal(f.value[6], 77);
    assert_int_equal(pepfap_fap_interpolate_lr(&f), 0); /* idempotent */
    assert_int_equal(pepfap_fap_interpolate_lr(NULL), 0);
    assert_int_equal(pepfap_fap_lr_drop_right(NULL), 0);
}

static void drop_right_only_where_equal(void **state)
{
    pepfap_fap_frame_t f;
    (void)state;
    pepfap_fap_clear(&f);
    pepfap_fap_set(&f, 6, 40);
    pepfap_fap_set(&f, 7, 40);
    pepfap_fap_set(&f, 31, 40);
    pepfap_fap_set(&f, 32, 41);
    pepfap_fap_set(&f, 67, 0);
    assert_int_equal(pepfap_fap_lr_drop_right(&f), 1);
    assert_false(pepfap_fap_is_set(&f, 7));
    assert_true(pepfap_fap_is_set(&f, 6));
    assert_true(pepfap_fap_is_set(&f, 31));
    assert_true(pepfap_fap_is_set(&f, 32));
    assert_true(pepfap_fap_is_set(&f, 67)); /* its partner is not masked */
}

/* With symmetry, pep_to_fap() gives equal sides for every pair, so the symmetric mode drops all
 * 16 right-side PEP FAPs and interpolation restores the very frame (every PEP corner). */
static void symmetric_mode_is_lossless_for_pep_frames(void **state)
{
    static const pepfap_q14_t v3[3] = {-16384, 0, 16384};
    pepfap_pep_frame_t pep;
    pepfap_fap_frame_t f, g;
    unsigned long c, k;
    unsigned i;
    (void)state;
    memset(&pep, 0, sizeof pep);
    for (c = 0; c < 531441ul; c += 7) { /* every 7th of the 3^12 corners */
        for (k = c, i = 0; i < PEPFAP_NUM_PEPS; i++, k /= 3)
            pep.value[i] = v3[k % 3];
        assert_true(pep_to_fap(&pep, PEPFAP_DEFAULT_OPTIONS, &f) >= 0);
        g = f;
        assert_int_equal(pepfap_fap_lr_drop_right(&g), 16);
        assert_int_equal(pepfap_fap_interpolate_lr(&g), 16);
        assert_memory_equal(&f, &g, sizeof f);
    }
}

/* The decoder: a stream that codes only the left eyelid gives both eyelids; NO_LR keeps it as
 * coded (held right side). */
static int decode_one(uint8_t flags, pepfap_fap_frame_t *out)
{
    pepfap_fba_config_t cfg;
    pepfap_fba_enc_t enc;
    pepfap_fba_dec_config_t dc;
    pepfap_fba_dec_t dec;
    pepfap_fap_frame_t f;
    static uint8_t buf[PEPFAP_FBA_END_BYTES_MAX * 2], dbuf[1024];
    size_t len, len2, used;
    int r, got = 0;
    pepfap_fba_config_default(&cfg);
    cfg.profile = PEPFAP_FBA_INTRA_ONLY;
    assert_int_equal(pepfap_fba_enc_init(&enc, &cfg, NULL, 0), PEPFAP_OK);
    pepfap_fap_clear(&f);
    pepfap_fap_set(&f, 19, 300);
    pepfap_fap_set(&f, 3, 200);
    assert_int_equal(pepfap_fba_enc_frame(&enc, &f, buf, sizeof buf, &len), PEPFAP_OK);
    assert_int_equal(pepfap_fba_enc_end(&enc, buf + len, sizeof buf - len, &len2), PEPFAP_OK);
    memset(&dc, 0, sizeof dc);
    dc.buf = dbuf;
    dc.buf_size = sizeof dbuf;
    dc.flags = flags;
    assert_int_equal(pepfap_fba_dec_init(&dec, &dc), PEPFAP_OK);
    assert_int_equal(pepfap_fba_dec_feed(&dec, buf, len + len2, &used), PEPFAP_OK);
    assert_int_equal(used, len + len2);
    pepfap_fba_dec_finish(&dec);
    while ((r = pepfap_fba_dec_poll(&dec, out, NULL)) != PEPFAP_END && r != PEPFAP_NEED_INPUT) {
        assert_int_equal(r, PEPFAP_FRAME);
        got++;
    }
    return got;
}

static void decoder_interpolates_by_default(void **state)
{
    pepfap_fap_frame_t out;
    (void)state;
    assert_int_equal(decode_one(0, &out), 1);
    assert_true(pepfap_fap_is_set(&out, 19));
    assert_true(pepfap_fap_is_set(&out, 20));
    assert_int_equal(out.value[19], 300);
    assert_int_equal(out.value[2], 200);
    assert_false(pepfap_fap_is_set(&out, 4));
    assert_int_equal(decode_one(PEPFAP_FBADEC_NO_LR, &out), 1);
    assert_true(pepfap_fap_is_set(&out, 19));
    assert_false(pepfap_fap_is_set(&out, 20));
    assert_int_equal(out.value[19], 0);
}

/* The fill against the pair-by-pair rule written here (spec section 11.1 / SPEC.md: a pair with
 * one side masked copies that side's value to the other and masks it) on random masks and
 * values, every pair's four mask states included: values, mask and the count. */
static void interpolation_equals_the_pair_rule(void **state)
{
    uint32_t rng = 2463534242u;
    unsigned run, k, i, fills = 0;
    (void)state;
    for (run = 0; run < 20000u; run++) {
        pepfap_fap_frame_t f, ref;
        unsigned want = 0;
        pepfap_fap_clear(&f);
        for (i = 0; i < PEPFAP_NUM_FAPS; i++) {
            rng ^= rng << 13, rng ^= rng >> 17, rng ^= rng << 5;
            f.value[i] = (int32_t)(rng % 2001u) - 1000;
            if (rng & (run % 3u == 0u ? 0x100000u : 0x300000u))
                f.mask[i >> 3] = (uint8_t)(f.mask[i >> 3] | (1u << (i & 7u)));
        }
        ref = f;
        for (k = 0; k < PEPFAP_NUM_LR_PAIRS; k++) {
            unsigned l, r, hl, hr;
            assert_int_equal(pepfap_fap_lr_pair(k, &l, &r), PEPFAP_OK);
            hl = (ref.mask[(l - 1u) >> 3] >> ((l - 1u) & 7u)) & 1u;
            hr = (ref.mask[(r - 1u) >> 3] >> ((r - 1u) & 7u)) & 1u;
            if (hl == hr)
                continue;
            if (hl)
                ref.value[r - 1u] = ref.value[l - 1u], ref.mask[(r - 1u) >> 3] |= (uint8_t)(1u << ((r - 1u) & 7u));
            else
                ref.value[l - 1u] = ref.value[r - 1u], ref.mask[(l - 1u) >> 3] |= (uint8_t)(1u << ((l - 1u) & 7u));
            want++;
        }
        assert_int_equal(pepfap_fap_interpolate_lr(&f), want);
        assert_memory_equal(f.mask, ref.mask, sizeof f.mask);
        assert_memory_equal(f.value, ref.value, sizeof f.value);
        fills += want;
    }
    assert_true(fills > 100000u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(pairs_are_the_sided_names),
        cmocka_unit_test(interpolation_fills_the_unmasked_side),
        cmocka_unit_test(interpolation_equals_the_pair_rule),
        cmocka_unit_test(drop_right_only_where_equal),
        cmocka_unit_test(symmetric_mode_is_lossless_for_pep_frames),
        cmocka_unit_test(decoder_interpolates_by_default),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
