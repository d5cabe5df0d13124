/* SPDX-License-Identifier: Zlib */
/* PEP -> FAP (paper eq. 1-4, Tables 2-3): validation, left/right symmetry, primary-secondary
 * coupling, the piecewise-linear key FAP, the alpha-proportional non-key FAPs, the sum and its
 * saturation. Numbers: the generated tables (tables/ CSV files -> pepfap_tables.c). */
#include "pepfap.h"
#include "pepfap_tables.h"

#define Q14_HALF 8192u
#define Q14_MAG_MAX 16384     /* |a| bound of pepfap_q14_mul */
#define FAP_MAG_MAX 131071L   /* |b| bound: 16384 * 131071 < 2^31 */

int32_t pepfap_q14_mul(int32_t a, int32_t b)
{
    uint32_t ma, mb, m;
    int neg = (a < 0) != (b < 0);
    if (a > Q14_MAG_MAX)
        a = Q14_MAG_MAX;
    else if (a < -Q14_MAG_MAX)
        a = -Q14_MAG_MAX;
    if (b > FAP_MAG_MAX)
        b = FAP_MAG_MAX;
    else if (b < -FAP_MAG_MAX)
        b = -FAP_MAG_MAX;
    /* magnitudes, so that no negative number is shifted; the product fits 31 bits */
    ma = a < 0 ? (uint32_t)-a : (uint32_t)a;
    mb = b < 0 ? (uint32_t)-b : (uint32_t)b;
    m = (ma * mb + Q14_HALF) >> 14; /* round to nearest, ties away from zero */
    return neg ? -(int32_t)m : (int32_t)m;
}

static pepfap_q14_t clamp_pep(int32_t v)
{
    if (v > PEPFAP_Q14_ONE)
        return PEPFAP_Q14_ONE;
    if (v < -PEPFAP_Q14_ONE)
        return (pepfap_q14_t)-PEPFAP_Q14_ONE;
    return (pepfap_q14_t)v;
}

/* PEP value of instance i: ids 0..11 (left side or single), 12..17 (right side of ids 0..5) */
static pepfap_q14_t *inst_value(pepfap_pep_frame_t *f, unsigned i)
{
    return i < PEPFAP_NUM_PEPS ? &f->value[i] : &f->right[i - PEPFAP_NUM_PEPS];
}

pepfap_err_t pepfap_pep_couple(const pepfap_pep_frame_t *in, unsigned options, pepfap_pep_frame_t *out)
{
    pepfap_pep_frame_t user; /* the clamped inputs: every coupling reads its primary from here */
    pepfap_err_t ret = PEPFAP_OK;
    unsigned i, c;

    if (!in || !out)
        return PEPFAP_ERR_NULL;
    if (options & ~(unsigned)PEPFAP_DEFAULT_OPTIONS)
        return PEPFAP_ERR_ARG;

    for (i = 0; i < PEPFAP_NUM_PEPS; i++) {
        user.value[i] = clamp_pep(in->value[i]);
        if (user.value[i] != in->value[i])
            ret = PEPFAP_CLAMPED;
    }
    for (i = 0; i < PEPFAP_NUM_SIDED_PEPS; i++) {
        if (options & PEPFAP_SYMMETRY) {
            user.right[i] = user.value[i]; /* eq. 3: one value drives both sides */
        } else {
            user.right[i] = clamp_pep(in->right[i]);
            if (user.right[i] != in->right[i])
                ret = PEPFAP_CLAMPED;
        }
    }
    /* no error from here on: out may be written (in and out may alias; user is a copy) */
    *out = user;
    if (options & PEPFAP_COUPLING) {
        /* eq. 4 with the neutral face as reference state: secondary += sign * alpha * primary.
         * The generator rejects chains, so every primary is a user value. All contributions to
         * one secondary are summed first and clamped once, so that the result does not depend
         * on the order of the rows in coupling.csv (2.1 has three primaries). */
        int32_t sum[PEPFAP_TAB_NUM_INST];
        for (i = 0; i < PEPFAP_TAB_NUM_INST; i++)
            sum[i] = *inst_value(&user, i);
        for (c = 0; c < PEPFAP_TAB_NUM_COUPLINGS; c++) {
            unsigned pri = PEPFAP_RD_U8(&pepfap_tab_couple_primary[c]);
            unsigned sec = PEPFAP_RD_U8(&pepfap_tab_couple_secondary[c]);
            int32_t coef = pepfap_rd_i16(&pepfap_tab_couple_coef[c]);
            unsigned sides = pri < PEPFAP_NUM_SIDED_PEPS ? 2u : 1u, s;
            for (s = 0; s < sides; s++) {
                unsigned off = s ? (unsigned)PEPFAP_NUM_PEPS : 0u;
                /* |each term| <= 2^14 and there are at most PEPFAP_TAB_NUM_COUPLINGS: no overflow */
                sum[sec + off] += pepfap_q14_mul(coef, *inst_value(&user, pri + off));
            }
        }
        for (i = 0; i < PEPFAP_TAB_NUM_INST; i++)
            *inst_value(out, i) = clamp_pep(sum[i]);
    }
    return ret;
}

pepfap_err_t pep_to_fap(const pepfap_pep_frame_t *pep, unsigned options, pepfap_fap_frame_t *out)
{
    pepfap_pep_frame_t c;
    pepfap_err_t ret;
    unsigned i, d;

    if (!pep || !out)
        return PEPFAP_ERR_NULL;
    ret = pepfap_pep_couple(pep, options, &c);
    if (ret < 0)
        return ret;

    pepfap_fap_clear(out);
    for (i = 0; i < PEPFAP_TAB_NUM_INST; i++) {
        int32_t p = *inst_value(&c, i);
        unsigned key_fap = PEPFAP_RD_U8(&pepfap_tab_key_fap[i]);
        unsigned end = PEPFAP_RD_U8(&pepfap_tab_dep_first[i + 1u]);
        int32_t key;
        /* eq. 1 with signed extremes: F = P * T+ (P >= 0), F = |P| * T- (P < 0) */
        if (p >= 0)
            key = pepfap_q14_mul(p, pepfap_rd_i32(&pepfap_tab_key_plus[i]));
        else
            key = pepfap_q14_mul(-p, pepfap_rd_i32(&pepfap_tab_key_minus[i]));
        pepfap_fap_set(out, key_fap, out->value[key_fap - 1u] + key);
        /* eq. 2, k = 1: F_j = alpha_j * key, alpha chosen by the key FAP's sign */
        for (d = PEPFAP_RD_U8(&pepfap_tab_dep_first[i]); d < end; d++) {
            unsigned f = PEPFAP_RD_U8(&pepfap_tab_dep_fap[d]);
            int32_t alpha = key >= 0 ? pepfap_rd_i16(&pepfap_tab_dep_alpha_pos[d])
                                     : pepfap_rd_i16(&pepfap_tab_dep_alpha_neg[d]);
            pepfap_fap_set(out, f, out->value[f - 1u] + pepfap_q14_mul(alpha, key));
        }
    }
    /* contributions add; the sum saturates at the FAP's range (unidirectional: at 0) */
    (void)pepfap_fap_saturate(out);
    return ret;
}
