/* SPDX-License-Identifier: Zlib */
/* The adaptive frequency models of spec 7, shared by encoder and decoder. */
#include "fba_internal.h"
#include "pepfap_tables.h"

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
 * holds the sum of the frequencies of indices i - lowbit(i) + 1 .. i, for i < n.
 * The last word (i = n) holds the total, prefix(n), instead of its tree node: a prefix sum
 * below n never reads that word (the walk from i < n only goes down), so nothing else changes,
 * and the total that every coded symbol needs (and every update tests against 16383) is one
 * read instead of popcount(n) (issue 11: up to 6 of them, per symbol and per update).
 * The values the API returns are exactly those of the plain table (tests/test_fba_perf.c
 * checks it against the plain code). */
#define LOWBIT(i) ((uint16_t)((i) & (uint16_t)(0u - (i))))

/* sum of the frequencies of tree indices 1..i (i < n). i & (i - 1) is i - lowbit(i): one AND
 * instead of a negation and an AND (AVR: 16-bit ops are two instructions each) */
static uint16_t fen_prefix(const uint16_t *t, uint16_t i)
{
    uint16_t sum = 0;
    while (i > 0u) {
        sum = (uint16_t)(sum + t[i - 1u]);
        i = (uint16_t)(i & (uint16_t)(i - 1u));
    }
    return sum;
}

void fba_model_reset(fba_model_t *m)
{
    /* every frequency 1: word i - 1 covers lowbit(i) indices; the last word the total n.
     * lowbit(i) repeats 1 2 1 4 1 2 1 with period 8 below every multiple of 8: stored as
     * constants, eight words a pass, with one lowbit() per pass (an intra frame of the INTER
     * profile resets every model, thousands of words: issue 11) */
    uint16_t *p = m->cumul;
    uint16_t i = 1, n = m->n;
    if (p == NULL || n == 0u)
        return;
    for (; (uint16_t)(i + 7u) < n; i = (uint16_t)(i + 8u)) {
        p[0] = 1u;
        p[1] = 2u;
        p[2] = 1u;
        p[3] = 4u;
        p[4] = 1u;
        p[5] = 2u;
        p[6] = 1u;
        p[7] = LOWBIT((uint16_t)(i + 7u));
        p += 8;
    }
    for (; i < n; i++)
        *p++ = LOWBIT(i);
    *p = n;
}

uint16_t fba_model_cumul(const fba_model_t *m, uint16_t k)
{
    if (k >= m->n)
        return 0u;
    if (m->cumul == NULL)
        return (uint16_t)(m->n - k);
    if (k == 0u)
        return m->cumul[m->n - 1u];
    return fen_prefix(m->cumul, (uint16_t)(m->n - k));
}

uint16_t fba_model_interval(const fba_model_t *m, uint16_t s, uint16_t *lo, uint16_t *hi)
{
    const uint16_t *t = m->cumul;
    uint16_t n = m->n;
    if (s >= n) {
        *lo = *hi = 0u;
        return (uint16_t)(n == 0u ? 0u : t == NULL ? n : t[n - 1u]); /* fba_model_total() */
    }
    if (t == NULL) {
        *hi = (uint16_t)(n - s);
        *lo = (uint16_t)(n - s - 1u);
        return n;
    }
    return fba_fen_interval(t, n, s, lo, hi);
}

/* The largest tree index pos < n with prefix(pos) <= cum, and prefix(pos) itself (*below):
 * binary descent over the tree (frequencies are >= 1, so prefixes rise strictly). Index n (the
 * total word) is never taken: prefix(n) = total > cum. */
static uint16_t fen_descend(const uint16_t *t, uint16_t n, uint16_t cum, uint16_t *below)
{
    uint16_t pos = 0, step = 1, sum = 0;
    while ((uint16_t)(step << 1) < n && (uint16_t)(step << 1) != 0u)
        step = (uint16_t)(step << 1);
    for (; step > 0u; step = (uint16_t)(step >> 1)) {
        uint16_t next = (uint16_t)(pos + step);
        if (next < n && (uint16_t)(sum + t[next - 1u]) <= cum) {
            pos = next;
            sum = (uint16_t)(sum + t[next - 1u]);
        }
    }
    *below = sum;
    return pos;
}

uint16_t fba_model_find(const fba_model_t *m, uint16_t cum)
{
    uint16_t below;
    if (cum >= fba_model_total(m))
        return 0u;
    if (m->cumul == NULL) /* n - k <= cum  <=>  k >= n - cum; the symbol is that k minus 1 */
        return (uint16_t)(m->n - cum - 1u);
    /* cumul[s + 1] = prefix(pos) <= cum < prefix(pos + 1) = cumul[s] for s = n - 1 - pos */
    return (uint16_t)(m->n - 1u - fen_descend(m->cumul, m->n, cum, &below));
}

uint16_t fba_model_find_interval(const fba_model_t *m, uint16_t cum, uint16_t *lo, uint16_t *hi)
{
    const uint16_t *t = m->cumul;
    uint16_t n = m->n, pos, i, j, a, below;
    uint16_t total = (uint16_t)(n == 0u ? 0u : t == NULL ? n : t[n - 1u]); /* fba_model_total() */
    if (cum >= total) { /* not a symbol's count: symbol 0, as find() */
        *hi = total;
        *lo = n <= 1u ? 0u : t == NULL ? (uint16_t)(n - 1u) : fen_prefix(t, (uint16_t)(n - 1u));
        return 0u;
    }
    if (t == NULL) { /* uniform: cumul[k] = n - k */
        *hi = (uint16_t)(cum + 1u);
        *lo = cum;
        return (uint16_t)(n - cum - 1u);
    }
    pos = fen_descend(t, n, cum, &below);
    *lo = below; /* cumul[s + 1] = prefix(pos) */
    i = (uint16_t)(pos + 1u);
    if (i == n) {
        *hi = t[n - 1u];
    } else {
        /* cumul[s] = prefix(i) = prefix(i - 1) - (the nodes from i - 1 down to i - lowbit(i))
         * + node i: the walks from i and i - 1 meet at i - lowbit(i) (fba_model_interval()) */
        uint16_t sum = (uint16_t)(below + t[i - 1u]);
        a = (uint16_t)(i & (uint16_t)(i - 1u));
        for (j = pos; j > a; j = (uint16_t)(j & (uint16_t)(j - 1u)))
            sum = (uint16_t)(sum - t[j - 1u]);
        *hi = sum;
    }
    return (uint16_t)(n - 1u - pos);
}

/* Out of line: inlined, its registers made every update save and restore twelve (AVR), for a
 * halving once in thousands of updates */
#if defined(__GNUC__)
__attribute__((noinline))
#endif
static void model_halve(fba_model_t *m)
{
    /* freq = (freq + 1) / 2 for every symbol: the last word back to its tree node (the total
     * minus the prefix below it), the tree back to plain frequencies (each word minus the words
     * it covers, from the top), halved, built again (each word added to the one that covers it,
     * from the bottom), and the last word back to the total */
    uint16_t *t = m->cumul, n = m->n, i, j, below = (uint16_t)(n - LOWBIT(n));
    t[n - 1u] = (uint16_t)(t[n - 1u] - fen_prefix(t, below));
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
    t[n - 1u] = (uint16_t)(t[n - 1u] + fen_prefix(t, below));
}

void fba_model_update(fba_model_t *m, uint16_t s)
{
    uint16_t n;
    uint16_t *t = m->cumul;
    if (t == NULL || s >= m->n)
        return;
    n = m->n;
    if (t[n - 1u] == FBA_MAX_FREQ) /* cumul[0] == 16383, tested before the increment (spec 7) */
        model_halve(m);
    fba_fen_add(t, n, s); /* frequency of symbol s += 1 */
}
