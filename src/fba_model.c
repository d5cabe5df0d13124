/* SPDX-License-Identifier: Zlib */
/* The FBA codec core shared by encoder and decoder: group boundaries, quantiser, ranges,
 * frequency models (spec 7) and the CRC of the integrity field (SPEC.md). */
#include "fba_internal.h"
#include "pepfap_tables.h"

/* mask_index of spec section 4, in flash (AVR keeps nothing in RAM). */
static const uint8_t group_first_tab[PEPFAP_NUM_FAP_GROUPS + 1u] PEPFAP_FLASH = {
    0, 2, 18, 30, 38, 42, 47, 50, 60, 64, 68};

unsigned fba_group_first(unsigned g)
{
    if (g > PEPFAP_NUM_FAP_GROUPS)
        g = PEPFAP_NUM_FAP_GROUPS;
    return PEPFAP_RD_U8(&group_first_tab[g]);
}

unsigned fba_group_mask_type(const uint8_t *mask, unsigned g)
{
    unsigned first = fba_group_first(g - 1u), end = fba_group_first(g);
    /* walks the mask byte by byte with a one-bit mask and 8-bit counters: no variable shift and
     * no index arithmetic per bit (AVR) */
    const uint8_t *p = &mask[first >> 3];
    uint8_t bit = (uint8_t)(1u << (first & 7u)), set = 0, k = (uint8_t)(end - first), left = k;
    for (; left > 0u; left--) {
        if (*p & bit)
            set++;
        bit = (uint8_t)(bit << 1);
        if (bit == 0u) {
            bit = 1u;
            p++;
        }
    }
    if (set == 0u)
        return 0u;
    return set == k ? 3u : 1u;
}

/* ---- quantiser ----------------------------------------------------------------------------- */
/* num / d for num < d * 2^16 and d < 2^15: 16 quotient bits by shift and subtract, the
 * remainder in the top half (AVR has no divider; __udivmodsi4 takes some 600 cycles) */
static uint16_t div_q16(uint32_t num, uint16_t d)
{
    uint32_t acc = num;
    uint8_t k;
    for (k = 0; k < 16u; k++) {
        acc <<= 1;
        if ((uint16_t)(acc >> 16) >= d) {
            acc -= (uint32_t)d << 16;
            acc |= 1u;
        }
    }
    return (uint16_t)acc;
}

/* fba_quant() for steps > 2. Out of line, so that the usual steps pay no prologue for its
 * registers (AVR). */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static int32_t quant_general(int32_t x, uint32_t step)
{
    /* Magnitude in unsigned arithmetic: -INT32_MIN does not exist in int32_t. */
    uint32_t mag = x < 0 ? 0u - (uint32_t)x : (uint32_t)x, half = step / 2u, level, num;
    if (mag <= half)
        return 0;
    /* (mag + half) / step; mag <= 2^31 and half < 2^31, so mag + half never wraps. AVR: a
     * 16-bit division when it fits, a 16-bit quotient by shift and subtract when that fits
     * (every level of a range: |level| <= 1860), the 32-bit library division otherwise. */
    num = mag + half;
    if (num <= 0xFFFFu && step <= 0xFFFFu)
        level = (uint16_t)num / (uint16_t)step;
    else if (step < 0x8000u && (num >> 16) < step)
        level = div_q16(num, (uint16_t)step);
    else
        level = num / step;
    if (level > 0x7FFFFFFFul)
        level = 0x7FFFFFFFul;
    return x < 0 ? -(int32_t)level : (int32_t)level;
}

int32_t fba_quant(int32_t x, uint32_t step)
{
    uint32_t mag, level;
    if (step == 0u)
        return x;
    if (step == 1u && x != INT32_MIN) /* the usual steps (qp 1 and 2, fap_quant 1) first */
        return x;
    if (step == 2u) { /* round half up on the magnitude: (mag + 1) / 2, exactly 1 to 0 */
        mag = x < 0 ? 0u - (uint32_t)x : (uint32_t)x;
        level = mag <= 1u ? 0u : (mag + 1u) >> 1;
        return x < 0 ? -(int32_t)level : (int32_t)level;
    }
    return quant_general(x, step);
}

int16_t fba_quant_small(int32_t x, uint16_t step)
{
    uint32_t mag, num, acc;
    uint16_t half;
    uint8_t k;
    if (step <= 1u) /* |x| <= 4095: the level is the value */
        return (int16_t)x;
    mag = x < 0 ? 0u - (uint32_t)x : (uint32_t)x;
    half = (uint16_t)(step >> 1);
    if (mag <= half)
        return 0;
    num = mag + half; /* < 4096 * step: 12 quotient bits */
    if (step == 2u) {
        acc = num >> 1;
    } else {
        /* shift and subtract as div_q16() above, started 12 bits from the end: num >> 12 <
         * step is the remainder before the first step, the low 12 bits of num enter below */
        acc = ((uint32_t)(uint16_t)(num >> 12) << 16) | (uint16_t)((uint16_t)num << 4);
        for (k = 0; k < 12u; k++) {
            acc <<= 1;
            if ((uint16_t)(acc >> 16) >= step) {
                acc -= (uint32_t)step << 16;
                acc |= 1u;
            }
        }
        acc &= 0xFFFu;
    }
    return x < 0 ? (int16_t)-(int16_t)acc : (int16_t)acc;
}

/* fba_dequant() beyond the usual steps; out of line as quant_general() */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static int32_t dequant_general(int32_t level, uint32_t step)
{
    uint32_t mag = level < 0 ? 0u - (uint32_t)level : (uint32_t)level, limit;
    if (mag <= 0xFFFFu && step <= 0x7FFFu) { /* < 2^31, no division for the limit (AVR) */
        uint32_t prod = (uint32_t)(uint16_t)mag * (uint16_t)step;
        return level < 0 ? -(int32_t)prod : (int32_t)prod;
    }
    limit = 0x7FFFFFFFul / step;
    if (mag > limit)
        return level < 0 ? -0x7FFFFFFFl - 1 : 0x7FFFFFFFl;
    return level < 0 ? -(int32_t)(mag * step) : (int32_t)(mag * step);
}

int32_t fba_dequant(int32_t level, uint32_t step)
{
    uint32_t mag;
    if (step <= 1u) /* 0: levels are values; 1: level * 1 never saturates */
        return level;
    if (step == 2u) { /* the usual step (qp 2): a shift */
        mag = level < 0 ? 0u - (uint32_t)level : (uint32_t)level;
        if (mag <= 0x3FFFFFFFul)
            return level < 0 ? -(int32_t)(mag << 1) : (int32_t)(mag << 1);
    }
    return dequant_general(level, step);
}

uint32_t fba_step_ll(unsigned i, unsigned fap_quant)
{
    /* straight from the table (pepfap_fap_info() would read every column) */
    if (i >= PEPFAP_NUM_FAPS)
        return (uint32_t)fap_quant;
    if (fap_quant <= 0xFFFFu) /* always (<= 31): a 16 x 16 bit product (AVR) */
        return (uint32_t)PEPFAP_RD_U16(&pepfap_tab_fap_qp[i]) * (uint16_t)fap_quant;
    return (uint32_t)PEPFAP_RD_U16(&pepfap_tab_fap_qp[i]) * (uint32_t)fap_quant;
}

uint32_t fba_step_sub(unsigned sub, unsigned fap_quant)
{
    /* Selects are sent as they are (5.6); blend and intensities with step fap_quant (8.2). */
    if (sub == FBA_SUB_VIS_BLEND || sub == FBA_SUB_EXP_INT1 || sub == FBA_SUB_EXP_INT2)
        return (uint32_t)fap_quant;
    return 0u;
}

/* ---- ranges -------------------------------------------------------------------------------- */
int16_t fba_range_levels(unsigned v, unsigned fap_quant)
{
    if (v > FBA_RANGE_V_MAX)
        v = FBA_RANGE_V_MAX;
    if (fap_quant <= 1u) /* the usual case, no division */
        return (int16_t)((uint16_t)v * FBA_RANGE_DELTA);
    return (int16_t)(((uint16_t)v * FBA_RANGE_DELTA) / fba_range_divisor(fap_quant));
}

unsigned fba_default_range_v(unsigned i, int inter)
{
    if (i >= PEPFAP_NUM_FAPS)
        return 0u;
    return fba_range_v_ceil(inter ? PEPFAP_RD_U16(&pepfap_tab_fap_inter[i])
                                  : PEPFAP_RD_U16(&pepfap_tab_fap_intra[i]));
}

unsigned fba_range_v_ceil(uint32_t magnitude)
{
    if (magnitude > FBA_RANGE_V_MAX * FBA_RANGE_DELTA)
        return FBA_RANGE_V_MAX;
    /* x = magnitude + 59 <= 1919 here, and x / 60 == (x * 2185) >> 17 for every x <= 1919
     * (2185 = ceil(2^17 / 60); checked exhaustively in tests/test_fba_perf.c): a multiply
     * instead of a division (AVR) */
    return (unsigned)((uint16_t)(((uint32_t)(uint16_t)(magnitude + (FBA_RANGE_DELTA - 1u)) * 2185u) >> 16) >> 1);
}

void fba_sub_range(unsigned sub, unsigned fap_quant, int inter, int16_t *min, int16_t *max)
{
    int16_t top;
    if (sub == FBA_SUB_VIS_SEL1 || sub == FBA_SUB_VIS_SEL2)
        top = (int16_t)(FBA_NUM_VISEMES - 1u);
    else if (sub == FBA_SUB_EXP_SEL1 || sub == FBA_SUB_EXP_SEL2)
        top = (int16_t)(FBA_NUM_EXPR_SELECTS - 1u);
    else if (fap_quant == 0u)
        top = (int16_t)FBA_SUB_VALUE_MAX;
    else /* the decoder's B (spec 14.3), not the reference encoder's 63 / fap_quant */
        top = (int16_t)((FBA_SUB_VALUE_MAX + fap_quant / 2u) / fap_quant);
    *max = top;
    *min = inter ? (int16_t)-top : 0;
}

/* ---- frequency models ---------------------------------------------------------------------- */
void fba_model_uniform(fba_model_t *m, uint16_t n)
{
    m->cumul = NULL;
    m->n = n;
}

void fba_model_bind(fba_model_t *m, uint16_t *mem, uint16_t n)
{
    m->cumul = mem;
    m->n = n;
    fba_model_reset(m);
}

/* Dense models keep a Fenwick (binary indexed) tree of the frequencies in their n words, not
 * the cumulative table itself: the adaptive update (spec 7: cumul[0..s] += 1) then costs
 * log2(n) steps instead of s + 1 (up to 3721), and every cumul[k] is a prefix sum of log2(n)
 * steps. Tree index i = n - s holds symbol s (so that cumul[k] = prefix(n - k)); word i - 1
 * holds the sum of the frequencies of indices i - lowbit(i) + 1 .. i. The values the API
 * returns are exactly those of the plain table (tests/test_fba_perf.c checks it against the
 * plain code). */
#define LOWBIT(i) ((uint16_t)((i) & (uint16_t)(0u - (i))))

/* sum of the frequencies of tree indices 1..i (i <= n) */
static uint16_t fen_prefix(const uint16_t *t, uint16_t i)
{
    uint16_t sum = 0;
    while (i > 0u) {
        sum = (uint16_t)(sum + t[i - 1u]);
        i = (uint16_t)(i - LOWBIT(i));
    }
    return sum;
}

void fba_model_reset(fba_model_t *m)
{
    /* every frequency 1: word i - 1 covers lowbit(i) indices */
    uint16_t *p = m->cumul;
    uint16_t i, n = m->n;
    if (p == NULL)
        return;
    for (i = 1; i <= n; i++)
        *p++ = LOWBIT(i);
}

uint16_t fba_model_cumul(const fba_model_t *m, uint16_t k)
{
    if (k >= m->n)
        return 0u;
    if (m->cumul == NULL)
        return (uint16_t)(m->n - k);
    return fen_prefix(m->cumul, (uint16_t)(m->n - k));
}

uint16_t fba_model_find(const fba_model_t *m, uint16_t cum)
{
    uint16_t pos = 0, step = 1, n = m->n;
    if (cum >= fba_model_total(m))
        return 0u;
    if (m->cumul == NULL) /* n - k <= cum  <=>  k >= n - cum; the symbol is that k minus 1 */
        return (uint16_t)(m->n - cum - 1u);
    /* The largest index pos with prefix(pos) <= cum (frequencies are >= 1, so prefixes rise
     * strictly): then cumul[s + 1] = prefix(pos) <= cum < prefix(pos + 1) = cumul[s] for the
     * symbol s = n - 1 - pos. Binary descent over the tree. */
    while ((uint16_t)(step << 1) <= n && (uint16_t)(step << 1) != 0u)
        step = (uint16_t)(step << 1);
    for (; step > 0u; step = (uint16_t)(step >> 1)) {
        uint16_t next = (uint16_t)(pos + step);
        if (next <= n && m->cumul[next - 1u] <= cum) {
            pos = next;
            cum = (uint16_t)(cum - m->cumul[next - 1u]);
        }
    }
    return (uint16_t)(n - 1u - pos);
}

static void model_halve(fba_model_t *m)
{
    /* freq = (freq + 1) / 2 for every symbol: the tree back to plain frequencies (each word
     * minus the words it covers, from the top), halved, and built again (each word added to
     * the one that covers it, from the bottom) */
    uint16_t *t = m->cumul, n = m->n, i, j;
    for (i = n; i > 0u; i--) {
        j = (uint16_t)(i + LOWBIT(i));
        if (j <= n && j > i)
            t[j - 1u] = (uint16_t)(t[j - 1u] - t[i - 1u]);
    }
    for (i = 0; i < n; i++)
        t[i] = (uint16_t)((t[i] + 1u) / 2u);
    for (i = 1; i <= n; i++) {
        j = (uint16_t)(i + LOWBIT(i));
        if (j <= n && j > i)
            t[j - 1u] = (uint16_t)(t[j - 1u] + t[i - 1u]);
    }
}

void fba_model_update(fba_model_t *m, uint16_t s)
{
    uint16_t i, n;
    if (m->cumul == NULL || s >= m->n)
        return;
    n = m->n;
    if (fen_prefix(m->cumul, n) == FBA_MAX_FREQ) /* cumul[0] == 16383, tested before the increment (spec 7) */
        model_halve(m);
    /* frequency of symbol s += 1: every word that covers index n - s */
    for (i = (uint16_t)(n - s); i <= n && i > 0u; i = (uint16_t)(i + LOWBIT(i)))
        m->cumul[i - 1u]++;
}

/* ---- CRC-16/CCITT-FALSE -------------------------------------------------------------------- */
/* crc_nibble_tab[k] = k << 12 shifted through 4 steps of poly 0x1021. */
static const uint16_t crc_nibble_tab[16] PEPFAP_FLASH = {
    0x0000, 0x1021, 0x2042, 0x3063, 0x4084, 0x50A5, 0x60C6, 0x70E7,
    0x8108, 0x9129, 0xA14A, 0xB16B, 0xC18C, 0xD1AD, 0xE1CE, 0xF1EF};

uint16_t fba_crc16_byte(uint16_t crc, uint8_t byte)
{
    /* Two nibble steps: crc = (crc << 4) ^ T[top nibble of crc ^ data nibble], T[k] the CRC of
     * nibble k; the same result as the bitwise loop, for 32 bytes of flash. */
    unsigned k;
    k = ((unsigned)(crc >> 12) ^ ((unsigned)byte >> 4)) & 0xFu;
    crc = (uint16_t)((uint16_t)(crc << 4) ^ PEPFAP_RD_U16(&crc_nibble_tab[k]));
    k = ((unsigned)(crc >> 12) ^ (unsigned)byte) & 0xFu;
    crc = (uint16_t)((uint16_t)(crc << 4) ^ PEPFAP_RD_U16(&crc_nibble_tab[k]));
    return crc;
}

uint16_t fba_crc16(uint16_t crc, const uint8_t *data, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++)
        crc = fba_crc16_byte(crc, data[i]);
    return crc;
}

/* v limited to [lo, hi]; sets *clamped when it had to move it (encoder and decoder). */
int32_t fba_clamp32(int32_t v, int32_t lo, int32_t hi, uint8_t *clamped)
{
    if (v < lo) {
        *clamped = 1;
        return lo;
    }
    if (v > hi) {
        *clamped = 1;
        return hi;
    }
    return v;
}
