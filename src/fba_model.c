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
