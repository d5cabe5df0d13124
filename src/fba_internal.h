/* SPDX-License-Identifier: Zlib */
/*
 * Internals of the MPEG-4 FBA FAP codec shared by the encoder (fba_enc.c, fba_bitw.c,
 * fba_arith_enc.c) and the decoder (fba_dec.c, fba_bitr.c, fba_arith_dec.c). Not public.
 *
 * Everything here follows ref/spec/mpeg4-fap-coding.md (the "spec"); section numbers in
 * the comments are the spec's. The bytes on the wire, and our choices, are in SPEC.md.
 *
 * Implemented in fba_syntax.c (group boundaries, range codes), fba_quant.c (quantiser, clamp),
 * fba_model.c (frequency models) and fba_crc.c (the integrity field's CRC).
 */
#ifndef PEPFAP_FBA_INTERNAL_H
#define PEPFAP_FBA_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "pepfap.h"
#include "pepfap_q14.h" /* pepfap_mul_u16() */

/* Forced inlining for the helpers below that the hot loops call (AVR: a call and its register
 * pushes cost as much as their work). */
#if defined(__GNUC__)
#define FBA_ALWAYS_INLINE static inline __attribute__((always_inline))
#else
#define FBA_ALWAYS_INLINE static inline
#endif

/* ---- start codes (5.1), 32 bits, byte-aligned ------------------------------------------------ */
#define FBA_OBJECT_START_CODE ((uint32_t)0x000001BAu)
#define FBA_PLANE_START_CODE ((uint32_t)0x000001BBu)
#define FBA_END_CODE ((uint32_t)0x000001B1u)
#define FBA_OLD_OBJECT_START_CODE ((uint32_t)0x00000101u) /* pre-standard values [DEC] still accepts */
#define FBA_OLD_PLANE_START_CODE ((uint32_t)0x00000103u)
#define FBA_STUFFING_BYTE 0x7Fu /* next_start_code when already aligned (5.2) */

/* ---- arithmetic coder (6.1) ------------------------------------------------------------------ */
#define FBA_TOP ((uint32_t)65535u)
#define FBA_Q1 ((uint32_t)16384u)
#define FBA_Q2 ((uint32_t)32768u)
#define FBA_Q3 ((uint32_t)49152u)
#define FBA_MAX_FREQ 16383u  /* a table whose total reaches this is halved before the next update */
#define FBA_STUFF_RUN 22u    /* after 22 coded zeros a '1' is stuffed (6.4) */
#define FBA_REWIND_BITS 14u  /* the decoder reads 14 bits past every segment and moves back (6.6) */
/* The look-ahead of those 14 bits runs through the decoder's stuffing filter (spec 14.6): a
 * segment that ends in z >= FBA_HAZARD_MIN_ZEROS coded zeros, followed by 22 - z raw zeros,
 * makes the decoder misread. The encoder avoids it (SPEC.md, "false stuffing"). */
#define FBA_HAZARD_MIN_ZEROS 9u

/* ---- syntax constants ------------------------------------------------------------------------ */
#define FBA_PARAMSET_FAP 1u      /* fba_object_mask: FAPs only */
#define FBA_RANGE_DELTA 60u      /* ranges travel in units of 60 quantised levels (5.5) */
#define FBA_RANGE_V_MAX 31u      /* 5-bit range code: at most 31 * 60 = 1860 */
#define FBA_FIRST_LL 2u          /* array index of FAP 3, the first low-level FAP */
#define FBA_NUM_LL 66u           /* low-level FAPs 3..68 */
#define FBA_NUM_VISEMES 15u      /* viseme selects 0..14 */
#define FBA_NUM_EXPR_SELECTS 7u  /* expression selects 0..6 */
#define FBA_SUB_VALUE_MAX 63u    /* viseme blend, expression intensities 0..63 */
#define FBA_SKIP_CHUNK_MAX 15u   /* number_of_frames_to_skip chunks (5.3) */

/* The seven viseme/expression sub-values, in bitstream order (5.6; the decoder's order, 14.1). */
enum {
    FBA_SUB_VIS_SEL1 = 0,
    FBA_SUB_VIS_SEL2,
    FBA_SUB_VIS_BLEND,
    FBA_SUB_EXP_SEL1,
    FBA_SUB_EXP_INT1,
    FBA_SUB_EXP_SEL2,
    FBA_SUB_EXP_INT2,
    FBA_NUM_SUB
};

/* Group g (1..10) holds array indices fba_group_first(g-1) .. fba_group_first(g)-1 (section 4:
 * mask_index = {0, 2, 18, 30, 38, 42, 47, 50, 60, 64, 68}). g in 0..10 (more: 10). */
unsigned fba_group_first(unsigned g);
/* The same numbers, g = 0..10, and entry 11 = entry 10 (68), PEPFAP_FLASH (read with
 * PEPFAP_RD_U8(&fba_group_first_tab[g])): the link encoder reads it in its loops, without a call
 * per group (src/fba_link_enc.c). The one copy, in src/fba_syntax.c. */
extern const uint8_t fba_group_first_tab[PEPFAP_NUM_FAP_GROUPS + 2u];

/* Mask bit of array index i (FAP i+1) in a pepfap_fap_frame_t-style 9-byte mask. */
static inline unsigned fba_mask_bit(const uint8_t *mask, unsigned i)
{
    return (unsigned)(mask[i >> 3] >> (i & 7u)) & 1u;
}

/* fap_mask_type of group g (1..10) for `mask`: 0 none, 3 all, 1 some (then a group mask follows). */
unsigned fba_group_mask_type(const uint8_t *mask, unsigned g);

/* ---- quantiser (8.2 - 8.4) ------------------------------------------------------------------- */
/* quant(x, step): round half up on the magnitude, exactly half a step to 0; step 0: x. Saturates
 * instead of overflowing (only reachable with |x| near 2^31). */
int32_t fba_quant(int32_t x, uint32_t step);
/* level * step (level itself for step 0), saturating at the int32_t limits. */
int32_t fba_dequant(int32_t level, uint32_t step);
/* v limited to [lo, hi]; sets *clamped when it had to move it. */
int32_t fba_clamp32(int32_t v, int32_t lo, int32_t hi, uint8_t *clamped);
/* Step of low-level FAP at array index i (2..67): QP[i] * fap_quant (0 for fap_quant 0). */
uint32_t fba_step_ll(unsigned i, unsigned fap_quant);
/* Step of a viseme/expression sub-value: fap_quant (selects: 0, they are never quantised). */
uint32_t fba_step_sub(unsigned sub, unsigned fap_quant);

/* ---- ranges (5.5, 5.6, 8.5), in quantised levels --------------------------------------------- */
/* The division the decoder applies to ranges: fap_quant, or 1 for fap_quant 0. */
static inline unsigned fba_range_divisor(unsigned fap_quant)
{
    return fap_quant == 0u ? 1u : fap_quant;
}
/* Magnitude in levels of a transmitted range code v (0..31): v * 60 / s, C truncation. */
int16_t fba_range_levels(unsigned v, unsigned fap_quant);
/* Default range code (magnitude / 60, rounded up) of low-level FAP at array index i (2..67), for
 * intra (inter = 0) or inter (inter = 1); spec section 2, from pepfap_fap_info(). */
unsigned fba_default_range_v(unsigned i, int inter);
/* Range code of a magnitude in levels: ceil(m / 60), at most 31. */
unsigned fba_range_v_ceil(uint32_t magnitude);
/* Symbol range [*min, *max] of sub-value `sub` (FBA_SUB_*), intra or inter (5.6, decoder's B
 * of 14.3: B = (63 + q/2) / q, or 63 for q = 0). */
void fba_sub_range(unsigned sub, unsigned fap_quant, int inter, int16_t *min, int16_t *max);

/* ---- frequency models (7) -------------------------------------------------------------------- */
/* A downward cumulative table of n symbols: cumul[0] = total, cumul[n] = 0, symbol s owns
 * [cumul[s+1], cumul[s]). Dense models keep it in n words of caller memory, as a Fenwick tree of
 * the frequencies (fba_model.c): read it through fba_model_cumul() / fba_model_find() only. A
 * model with cumul == NULL is uniform in closed form, cumul[k] = n - k, and needs no storage:
 * every intra table. */
#define FBA_MODEL_MAX_SYMBOLS 3721u /* 2 * 1860 + 1: the widest range a stream can declare */

typedef struct {
    uint16_t *cumul; /* NULL: uniform closed form */
    uint16_t n;      /* number of symbols, 1 .. FBA_MODEL_MAX_SYMBOLS */
} fba_model_t;

/* Uniform model of n symbols, no storage (intra tables). */
void fba_model_uniform(fba_model_t *m, uint16_t n);
/* Dense adaptive model of n symbols in mem[0..n-1], initialised uniform (the state of every inter
 * table after an intra frame). mem == NULL gives a uniform model. */
void fba_model_bind(fba_model_t *m, uint16_t *mem, uint16_t n);
/* Back to uniform (freq 1 each), keeping the storage. */
void fba_model_reset(fba_model_t *m);
/* cumul[k], k in 0..n (cumul[n] = 0; k > n reads as 0). */
uint16_t fba_model_cumul(const fba_model_t *m, uint16_t k);
/* cumul[0]: a dense model keeps it in its last word (fba_model.c), so no call */
static inline uint16_t fba_model_total(const fba_model_t *m)
{
    if (m->n == 0u)
        return 0u;
    return m->cumul == NULL ? m->n : m->cumul[m->n - 1u];
}
/* The total cumul[0], with *hi = cumul[s] and *lo = cumul[s + 1] (s >= n: both 0): what the
 * encoder needs of a symbol, in one walk (fba_model.c). */
uint16_t fba_model_interval(const fba_model_t *m, uint16_t s, uint16_t *lo, uint16_t *hi);
/* fba_model_interval() of a dense model (t = m->cumul != NULL, s < n): inlined into the
 * encoder's adaptive fast path (fba_arith_enc.c), where a call would cost more than the walk
 * (AVR). cumul[s] = prefix(i), cumul[s + 1] = prefix(i - 1) for i = n - s (fba_model.c's
 * tree). The walk from i - 1 passes a = i - lowbit(i), where the walk from i goes in one step
 * (node i): so one walk, from i - 1, gives prefix(i - 1) and, on the way, prefix(a) =
 * prefix(i - 1) - (the nodes above a); cumul[s] = prefix(a) + node i. For i = n (symbol 0)
 * cumul[s] is the total word. Returns the total. */
FBA_ALWAYS_INLINE uint16_t fba_fen_interval(const uint16_t *t, uint16_t n, uint16_t s, uint16_t *lo,
                                        uint16_t *hi)
{
    uint16_t i = (uint16_t)(n - s), a, j, sum = 0, above;
    a = (uint16_t)(i & (uint16_t)(i - 1u));
    for (j = (uint16_t)(i - 1u); j > a; j = (uint16_t)(j & (uint16_t)(j - 1u)))
        sum = (uint16_t)(sum + t[j - 1u]);
    above = sum;
    for (; j > 0u; j = (uint16_t)(j & (uint16_t)(j - 1u)))
        sum = (uint16_t)(sum + t[j - 1u]);
    *lo = sum;
    *hi = i == n ? t[n - 1u] : (uint16_t)(sum - above + t[i - 1u]);
    return t[n - 1u];
}
/* Decoder side: the symbol s with cumul[s+1] <= cum < cumul[s], for cum < total (cum >= total,
 * which a valid stream never produces, gives 0). */
uint16_t fba_model_find(const fba_model_t *m, uint16_t cum);
/* fba_model_find(m, cum), with *lo = cumul[s + 1] and *hi = cumul[s] from the same descent. */
uint16_t fba_model_find_interval(const fba_model_t *m, uint16_t cum, uint16_t *lo, uint16_t *hi);
/* The adaptive update after symbol s was coded (7): halve first if the total is 16383, then
 * freq[s] += 1. No effect on a uniform model (intra tables are never adapted: both sides treat
 * them as uniform, see SPEC.md). s >= n: no effect. */
void fba_model_update(fba_model_t *m, uint16_t s);

/* fba_model_update() of a dense model (t != NULL, s < n) whose total is below 16383 (no
 * halving due): freq[s] += 1, every node below n that covers index n - s (i + lowbit(i) is
 * (i | (i - 1)) + 1), then the total word. Inlined into the encoder's commit loop (fba_enc.c),
 * where the call cost more than the walk (AVR). */
FBA_ALWAYS_INLINE void fba_fen_add(uint16_t *t, uint16_t n, uint16_t s)
{
    uint16_t i;
    for (i = (uint16_t)(n - s); i < n; i = (uint16_t)((i | (uint16_t)(i - 1u)) + 1u))
        t[i - 1u]++;
    t[n - 1u]++;
}

/* ---- integrity field (SPEC.md): CRC-16/CCITT-FALSE --------------------------------------------- */
#define FBA_CRC_INIT 0xFFFFu
/* poly 0x1021, no reflection, no final xor: "123456789" gives 0x29B1. */
uint16_t fba_crc16_byte(uint16_t crc, uint8_t byte);
uint16_t fba_crc16(uint16_t crc, const uint8_t *data, size_t n);

/* ---- encoder side: bit writer (fba_bitw.c) ------------------------------------------------------ */
/* Writes MSB first into out[0..cap-1]; out == NULL counts only. Complete bytes go out; the partial
 * byte stays in acc. A byte that does not fit sets `overflow` and is dropped: nothing is ever
 * written at or past out + cap. */
typedef struct {
    uint8_t *out;
    size_t cap;
    size_t len;        /* complete bytes produced (written, or counted) */
    uint16_t crc;      /* CRC-16 of the complete bytes since fba_bitw_crc_start() */
    uint8_t crc_on;
    uint8_t acc;       /* partial byte: the nacc high bits are valid */
    uint8_t nacc;      /* 0..7 */
    uint8_t next_bit;  /* 0x80 >> nacc: where the next bit goes in acc */
    uint8_t nacc0;     /* nacc at init, for fba_bitw_bits() */
    uint8_t overflow;
    uint8_t zero_run;  /* zero run of coded bits in the current segment (6.4) */
    uint8_t watch;     /* false-stuffing look-ahead: raw bits still to check, 0 = none */
    uint8_t hazard;    /* 1: the decoder's look-ahead would misread (spec 14.6) */
    uint8_t tag;       /* caller's label for the segment that armed `watch` */
    uint8_t hazard_tag; /* `tag` of the segment whose look-ahead tripped */
    uint8_t zbytes;    /* complete zero bytes just written, 0..2 (start-code emulation check) */
    uint8_t emul;      /* 1: a byte-aligned 00 00 01 was written (SPEC.md 7.1); the caller
                        * clears it after writing a real start code */
} fba_bitw_t;

#define FBA_TAG_PREVIOUS 0xFFu /* a window left open by the previous call */

void fba_bitw_init(fba_bitw_t *w, uint8_t *out, size_t cap, uint8_t acc, uint8_t nacc,
                   uint8_t watch);
/* One raw bit / n raw bits (n <= 32) MSB first: fixed-length fields, no stuffing filter. */
void fba_bitw_raw(fba_bitw_t *w, unsigned bit);
void fba_bitw_raw_bits(fba_bitw_t *w, uint32_t value, unsigned n);
/* One arithmetic-coded bit through the zero-run filter (6.4). */
void fba_bitw_coded(fba_bitw_t *w, unsigned bit);
/* fba_bitw_coded(bit), then `follow` times fba_bitw_coded(!bit): the arithmetic coder's emit. */
void fba_bitw_coded_follow(fba_bitw_t *w, unsigned bit, uint32_t follow);
/* The n (1..16) high bits of `bits` MSB first as coded bits, the first one followed by `follow`
 * copies of its opposite: the arithmetic coder's run of shifted-out bits. */
void fba_bitw_coded_bits(fba_bitw_t *w, uint16_t bits, unsigned n, uint32_t follow);
/* fba_bitw_coded_bits() of k (1..16) bits with no owed opposites, for a call that cannot stuff
 * (zero_run + k <= 22) with no look-ahead window open: the piece writer itself. */
void fba_bitw_coded_piece(fba_bitw_t *w, uint16_t bits, uint8_t k);
/* fba_bitw_coded_bits(w, bits, n, follow), n >= 1, with its usual case decided inline (the
 * adaptive coder's loop, fba_arith_enc.c: AVR, the general function's register pushes and its
 * 32-bit tests of follow cost more than the piece): when the first bit, its follow opposites and
 * the other n - 1 bits fit one piece that cannot stuff and no window is open, they are lined up
 * here and go to fba_bitw_coded_piece(); anything else to fba_bitw_coded_bits(). */
FBA_ALWAYS_INLINE void fba_bitw_coded_bits_inline(fba_bitw_t *w, uint16_t bits, uint8_t n,
                                                  uint32_t follow)
{
    uint8_t f8 = (uint8_t)follow, k;
    if ((follow >> 4) == 0u && w->watch == 0u) {
        k = (uint8_t)(n + f8); /* n + follow <= 31 */
        if (k <= 16u && (uint8_t)(w->zero_run + k) <= FBA_STUFF_RUN) {
            if (f8 > 0u) { /* b1, then follow times !b1, then bits 2..n: the rest moved right */
                uint16_t first = (uint16_t)(bits & 0x8000u), opp = (uint16_t)(first ^ 0x8000u);
                uint16_t v = (uint16_t)(bits << 1);
                for (; f8 > 0u; f8--)
                    v = (uint16_t)((v >> 1) | opp);
                bits = (uint16_t)((v >> 1) | first);
            }
            fba_bitw_coded_piece(w, bits, k);
            return;
        }
    }
    fba_bitw_coded_bits(w, bits, n, follow);
}
/* Start of a segment: the filter's zero run restarts at 0. */
void fba_bitw_segment_start(fba_bitw_t *w);
/* End of a segment (after the flush): arms the look-ahead check for the bits that follow; `tag`
 * names the segment in hazard_tag if it trips. */
void fba_bitw_segment_end(fba_bitw_t *w, uint8_t tag);
/* Would the next bits (the nbits high bits of `bits`, MSB first) trip the armed look-ahead
 * check? Pessimistic when nbits is shorter than the window and all zero. */
int fba_bitw_would_trip(const fba_bitw_t *w, uint32_t bits, unsigned nbits);
/* n raw bits copied from src, MSB first from bit `pos` (bit 0 = the MSB of src[0]): bits an earlier
 * writer produced, moved to another alignment (the encoder's repack of a frame, fba_enc.c). Every
 * byte that completes goes through the same checks as any other (CRC, start-code emulation). */
void fba_bitw_copy(fba_bitw_t *w, const uint8_t *src, uint16_t pos, uint16_t n);
/* next_start_code stuffing (5.2): '0' then '1's to the byte boundary, 0x7F when aligned. */
void fba_bitw_next_start_code(fba_bitw_t *w);
/* Bits put since init (stats). */
static inline uint32_t fba_bitw_bits(const fba_bitw_t *w)
{
    return (uint32_t)w->len * 8u + w->nacc - w->nacc0;
}
/* Number of stuffing bits next_start_code would write now (1..8). */
static inline unsigned fba_bitw_stuffing_len(const fba_bitw_t *w)
{
    return 8u - w->nacc;
}
/* CRC over the complete bytes produced from now on (call when aligned). */
void fba_bitw_crc_start(fba_bitw_t *w);

/* ---- encoder side: arithmetic encoder (fba_arith_enc.c) ---------------------------------------- */
typedef struct {
    uint16_t low, high; /* 0 .. FBA_TOP: 16-bit loads and stores (AVR) */
    uint32_t pending;
} fba_arith_enc_t;

/* Segment start: low 0, high top, pending 0, zero run 0. */
void fba_arith_enc_start(fba_arith_enc_t *ae, fba_bitw_t *w);
/* One symbol s (< m->n) of model m (6.2). The model is not updated here. */
void fba_arith_enc_symbol(fba_arith_enc_t *ae, fba_bitw_t *w, const fba_model_t *m, uint16_t s);
/* A model total's reciprocal for fba_arith_enc_adaptive(), kept by the caller across the
 * symbols of a segment (total 0: none yet). */
typedef struct {
    uint16_t total, d, inv; /* d = total << shift (bit 15 set), inv as in fba_div_preinv() */
    uint16_t pow;           /* 2^shift */
    uint8_t shift;
} fba_recip_t;
/* fba_arith_enc_symbol() for a dense model (s < m->n), the division by the total through the
 * reciprocal in *rc, computed again only when the total differs from rc->total. */
void fba_arith_enc_adaptive(fba_arith_enc_t *ae, fba_bitw_t *w, const fba_model_t *m, uint16_t s,
                            fba_recip_t *rc);
/* fba_arith_enc_adaptive() of count symbols syms[k] (each < n), symbol k in the model of n words
 * at mem + k * n: the inter models of a segment that all have n symbols, in one call. */
void fba_arith_enc_adaptive_run(fba_arith_enc_t *ae, fba_bitw_t *w, const uint16_t *mem,
                                uint16_t n, const uint16_t *syms, uint8_t count, fba_recip_t *rc);
/* Flush (6.3) and arm the look-ahead check (tag: see fba_bitw_segment_end). */
void fba_arith_enc_flush(fba_arith_enc_t *ae, fba_bitw_t *w, uint8_t tag);

/* Uniform models (every intra table) without a division per symbol: the total n is fixed per
 * FAP for as long as the ranges are, so its reciprocal is computed once (fba_uniform_prepare(),
 * at pepfap_fba_enc_init() / _set_ranges()) and each symbol costs two multiply-and-correct
 * quotients (fba_div_preinv()) instead of two divisions. *nsh = n | shift << 12 (shift = leading
 * zeros of n, n <= 4095), *inv = the reciprocal of d = n << shift. n in 1 .. 4095. */
void fba_uniform_prepare(uint16_t n, uint16_t *nsh, uint16_t *inv);
/* floor(u / d) for a normalised d (bit 15 set), u < d * 2^16 and v = floor((2^32 - 1) / d) -
 * 2^16: Moeller and Granlund's 2-by-1 division by an invariant integer ("Improved division by
 * invariant integers", IEEE Trans. Computers 2011, algorithm 4) with 16-bit words: exact, no
 * loop. */
uint16_t fba_div_preinv(uint32_t u, uint16_t d, uint16_t v);
/* fba_div_preinv() inlined (the arithmetic coders' hot loops: on AVR the call costs as much as
 * the division), on top of fba_mul16(), a * b in 16 x 16 -> 32 bits: on AVR four MUL
 * instructions inline (issue 11). avr-gcc calls __umulhisi3 for it, and once inlining hides the
 * operand widths __muluhisi3 (16 x 32 bits, twice the cycles); either call also pins its
 * operands to fixed registers. */
FBA_ALWAYS_INLINE uint32_t fba_mul16(uint16_t a, uint16_t b)
{
    return pepfap_mul_u16(a, b); /* pepfap_q14.h: the four MULs, or the plain product */
}

FBA_ALWAYS_INLINE uint16_t fba_div_preinv_inline(uint32_t u, uint16_t d, uint16_t v)
{
    uint16_t u1 = (uint16_t)(u >> 16), u0 = (uint16_t)u, q1, q0, r;
    /* <q1, q0> = v * u1 + <u1 + 1, u0> mod 2^32: a quotient estimate one too high or up to a
     * few too low, and r the remainder that goes with it, taken mod 2^16 */
    uint32_t q = fba_mul16(v, u1) + u;
    q1 = (uint16_t)((uint16_t)(q >> 16) + 1u);
    q0 = (uint16_t)q;
    r = (uint16_t)(u0 - (uint16_t)(q1 * d));
    if (r > q0) { /* one too high: r wrapped */
        q1--;
        r = (uint16_t)(r + d);
    }
    if (r >= d) /* one too low (rare) */
        q1++;
    return q1;
}

/* floor(length * c / d) for 1 <= length <= 0xFFFF, c < d, d normalised and v as in
 * fba_div_preinv(): fba_div_preinv_inline(fba_mul16(length, c), d, v), the arithmetic encoders'
 * per-symbol quotient (two a symbol). AVR: one inline asm block of 11 MULs, about 60 cycles
 * where avr-gcc's code for the C below took some 120 (it spills the 32-bit temporaries and
 * re-derives the +1 / -1 corrections in 16-bit pairs); its register use is exact, so the callers
 * keep their values in registers. The C is the reference on every other target (and with
 * PEPFAP_NO_AVR_ASM); tests/test_fba_perf.c checks it against the plain quotient and the AVR
 * bench's CHECK hashes the asm. */
FBA_ALWAYS_INLINE uint16_t fba_scale_preinv(uint16_t length, uint16_t c, uint16_t d, uint16_t v)
{
#if defined(__AVR__) && !defined(PEPFAP_NO_AVR_ASM)
    /* The C of fba_div_preinv_inline(u = length * c, d, v), step by step:
     *   u = length * c                        (u3 u2 u1 u0; four MULs)
     *   q = v * (u >> 16) + u                 (t3 t2 t1 t0; four MULs and a 32-bit add)
     *   q1 = (q >> 16) + 1, q0 = (uint16_t)q  (q1 in t3 t2, q0 in t1 t0)
     *   r = (uint16_t)u - (uint16_t)(q1 * d)  (low 16 bits of the product: three MULs; r in u1 u0,
     *                                          u3 u2 reused for the product)
     *   if (r > q0) { q1--; r += d; }
     *   if (r >= d) q1++;
     * +1 and -1 go through the carry (sec; adc / sbc with the zero register), so any registers do.
     * MUL writes r1:r0; r1 (__zero_reg__) is cleared again before every use as zero and at the
     * end. */
    uint32_t u, t;
    __asm__("mul %A[l], %A[c]\n\t"
            "movw %A[u], r0\n\t"
            "mul %B[l], %B[c]\n\t"
            "movw %C[u], r0\n\t"
            "mul %A[l], %B[c]\n\t"
            "add %B[u], r0\n\t"
            "adc %C[u], r1\n\t"
            "clr __zero_reg__\n\t"
            "adc %D[u], __zero_reg__\n\t"
            "mul %B[l], %A[c]\n\t"
            "add %B[u], r0\n\t"
            "adc %C[u], r1\n\t"
            "clr __zero_reg__\n\t"
            "adc %D[u], __zero_reg__\n\t"
            /* t = v * (u3 u2) */
            "mul %A[v], %C[u]\n\t"
            "movw %A[t], r0\n\t"
            "mul %B[v], %D[u]\n\t"
            "movw %C[t], r0\n\t"
            "mul %A[v], %D[u]\n\t"
            "add %B[t], r0\n\t"
            "adc %C[t], r1\n\t"
            "clr __zero_reg__\n\t"
            "adc %D[t], __zero_reg__\n\t"
            "mul %B[v], %C[u]\n\t"
            "add %B[t], r0\n\t"
            "adc %C[t], r1\n\t"
            "clr __zero_reg__\n\t"
            "adc %D[t], __zero_reg__\n\t"
            /* t += u; q1 = t3 t2 + 1 */
            "add %A[t], %A[u]\n\t"
            "adc %B[t], %B[u]\n\t"
            "adc %C[t], %C[u]\n\t"
            "adc %D[t], %D[u]\n\t"
            "sec\n\t"
            "adc %C[t], __zero_reg__\n\t"
            "adc %D[t], __zero_reg__\n\t"
            /* u3 u2 = (uint16_t)(q1 * d) */
            "mul %C[t], %A[d]\n\t"
            "movw %C[u], r0\n\t"
            "mul %C[t], %B[d]\n\t"
            "add %D[u], r0\n\t"
            "mul %D[t], %A[d]\n\t"
            "add %D[u], r0\n\t"
            "clr __zero_reg__\n\t"
            /* r = u1 u0 - u3 u2 */
            "sub %A[u], %C[u]\n\t"
            "sbc %B[u], %D[u]\n\t"
            /* r > q0 (q0 < r: carry): q1--, r += d */
            "cp %A[t], %A[u]\n\t"
            "cpc %B[t], %B[u]\n\t"
            "brcc 1f\n\t"
            "sec\n\t"
            "sbc %C[t], __zero_reg__\n\t"
            "sbc %D[t], __zero_reg__\n\t"
            "add %A[u], %A[d]\n\t"
            "adc %B[u], %B[d]\n"
            "1:\n\t"
            /* r >= d (no carry): q1++ */
            "cp %A[u], %A[d]\n\t"
            "cpc %B[u], %B[d]\n\t"
            "brcs 2f\n\t"
            "sec\n\t"
            "adc %C[t], __zero_reg__\n\t"
            "adc %D[t], __zero_reg__\n"
            "2:"
            : [u] "=&r"(u), [t] "=&r"(t)
            : [l] "r"(length), [c] "r"(c), [d] "r"(d), [v] "r"(v));
    return (uint16_t)(t >> 16);
#else
    return fba_div_preinv_inline(fba_mul16(length, c), d, v);
#endif
}

/* fba_arith_enc_symbol() of symbol s (< n) of the uniform model of fba_uniform_prepare(n). */
void fba_arith_enc_uniform(fba_arith_enc_t *ae, fba_bitw_t *w, uint16_t nsh, uint16_t inv, uint16_t s);

/* ---- encoder side: quantiser fast path (fba_quant.c) -------------------------------------- */
/* fba_quant(x, step) for |x| <= 4095 * step and step < 2^15 (a value already clamped to its
 * range: |level| <= 1860): the 12 quotient bits by shift and subtract, no library division. */
int16_t fba_quant_small(int32_t x, uint16_t step);

/* ---- range tables: which FAPs the last tables covered (fba_enc.c, fba_link_enc.c) ---------- */
/* 1 when every FAP masked in mask is also masked in within (tables_due(): a frame that masks a FAP
 * the last range tables did not cover needs them again, SPEC.md 4.1). */
static inline int fba_mask_within(const uint8_t *mask, const uint8_t *within)
{
    unsigned k;
    for (k = 0; k < PEPFAP_MASK_BYTES; k++)
        if (mask[k] & (uint8_t)~within[k])
            return 0;
    return 1;
}

#endif /* PEPFAP_FBA_INTERNAL_H */
