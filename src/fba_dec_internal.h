/* SPDX-License-Identifier: Zlib */
/*
 * Decoder internals shared by fba_bitr.c, fba_arith_dec.c and fba_dec.c (not public).
 *
 * The bit reader works on a contiguous byte buffer that may end before the frame does: a read at
 * or past `end` returns 0 and sets `short_read`, so the frame parser can give up and retry the
 * same frame later, when more bytes have arrived (from its first bit, or from the resume point
 * inside its low-level segment that fba_dec.c keeps).
 */
#ifndef PEPFAP_FBA_DEC_INTERNAL_H
#define PEPFAP_FBA_DEC_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "mul16.h"        /* pepfap_mul16_hi_avr */
#include "fba_internal.h" /* the codec constants: FBA_STUFF_RUN, FBA_REWIND_BITS, FBA_Q1.. */
#include "pepfap.h"

/* GCC inline AVR assembly in the decoder's hottest loops (issue 11, COMMON.md session 6): on by
 * default for AVR, -DPEPFAP_DEC_ASM=0 (or the library-wide -DPEPFAP_NO_AVR_ASM) builds the plain
 * C there too (the C is the reference and the only path elsewhere; the AVR golden vectors and the
 * receiver's pulse widths prove the asm). */
#ifndef PEPFAP_DEC_ASM
#if defined(__AVR__) && defined(__GNUC__) && !defined(PEPFAP_NO_AVR_ASM)
#define PEPFAP_DEC_ASM 1
#else
#define PEPFAP_DEC_ASM 0
#endif
#endif

/* (a * b) >> 16, the top half of a 16 x 16-bit product (the decoder's reciprocal divisions:
 * range levels, divmod_small()). AVR: the four 8 x 8 products in line (about 20 cycles; avr-gcc
 * calls libgcc's __umulhisi3 for the whole 32-bit product and shifts). */
#if defined(__GNUC__)
__attribute__((always_inline))
#endif
static inline uint16_t fba_mulhi16(uint16_t a, uint16_t b)
{
#if PEPFAP_DEC_ASM
    return pepfap_mul16_hi_avr(a, b); /* the C below, mul16.h's asm (shared with servo.c) */
#else
    return (uint16_t)(((uint32_t)a * b) >> 16);
#endif
}

typedef struct {
    const uint8_t *data;
    uint32_t end;       /* number of bits present in data */
    uint32_t pos;       /* next raw bit to read */
    uint8_t short_read; /* 1: some read wanted a bit at or past `end` (it read as 0) */
    uint8_t zero_run;   /* coded-bit zero run of the stuffing filter */
} fba_bitr_t;

void fba_bitr_init(fba_bitr_t *r, const uint8_t *data, uint32_t nbytes, uint32_t pos);
/* One raw bit (fixed-length fields, no stuffing filter). */
unsigned fba_bitr_bit(fba_bitr_t *r);
/* n raw bits, MSB first, n in 0..32. */
uint32_t fba_bitr_bits(fba_bitr_t *r, unsigned n);
/* One arithmetic-coded bit through the stuffing filter of spec 6.4. A bit that is not there yet
 * reads as 0 and is not counted in the zero run. Returns PEPFAP_OK or PEPFAP_ERR_STUFFING. */
pepfap_err_t fba_bitr_coded_bit(fba_bitr_t *r, unsigned *bit);
/* The 14-bit raw rewind after an arithmetic segment (spec 6.6). */
void fba_bitr_rewind_segment(fba_bitr_t *r);
/* Position of the first bit after next_start_code stuffing: the rest of the current byte, or a
 * whole byte when already aligned (spec 5.2, nextbits_bytealigned). */
uint32_t fba_bitr_next_aligned(uint32_t pos);
/* 32 raw bits at bit position pos without moving; *ok = 0 if they are not all present. */
uint32_t fba_bitr_peek32_at(const fba_bitr_t *r, uint32_t pos, int *ok);

/* 16-bit arithmetic decoder (spec 6.5). A frequency model is a downward cumulative table:
 * cumul[0] = total, cumul[n] = 0; symbol k owns [cumul[k+1], cumul[k]). Decoding one symbol is
 * two calls, so that any model representation can be used in between:
 *   cum = fba_arith_dec_target(ad, total)       -> the model finds the symbol s with
 *                                                  cumul[s+1] <= cum < cumul[s]
 *   fba_arith_dec_consume(ad, r, cumul[s], cumul[s+1], total)
 */
typedef struct {
    uint32_t low, high, code;
} fba_arith_dec_t;

/* decoder_reset: registers to their initial state, zero run 0, 16 coded bits into code. */
pepfap_err_t fba_arith_dec_reset(fba_arith_dec_t *ad, fba_bitr_t *r);
/* The cumulative count the code value points at, in [0, total); PEPFAP_ERR_SYMBOL (as a
 * negative value) if the code value lies outside the current interval (not a valid stream). */
int32_t fba_arith_dec_target(const fba_arith_dec_t *ad, uint32_t total);
/* Narrows the interval to [c_lo, c_hi) of total and renormalises. */
pepfap_err_t fba_arith_dec_consume(fba_arith_dec_t *ad, fba_bitr_t *r, uint32_t c_hi, uint32_t c_lo,
                                   uint32_t total);

/* One symbol of the uniform model of n symbols (cumul[k] = n - k: every intra symbol): the cum
 * that target() returns (the symbol is n - 1 - cum) and the consume() of that symbol, with the
 * same results, registers and bit positions for every state and input, errors included. */
pepfap_err_t fba_arith_dec_uniform(fba_arith_dec_t *ad, fba_bitr_t *r, uint16_t n, uint16_t *cum);
/* A run of uniform symbols of n = 2..4095 (every intra symbol of a range of 2 levels or more:
 * intra ranges have at most 2 x 1860 + 1 levels) on a 16-bit copy of
 * the decoder state (the low-level segment's loop, fba_dec.c): fba_fast_start() takes the state
 * over if its registers are 16-bit with low <= code <= high, the data is whole bytes and there is
 * some left (else 0: the per-symbol functions go on), fba_fast_end() writes it back.
 * fba_fast_uniform() decodes one symbol, with the same results as fba_arith_dec_uniform(), and
 * returns its cum, if f->zero_run <= FBA_STUFF_RUN - 16 (no stuffing bit can come: the caller
 * checks fba_fast_ready() before each symbol); 0xFFFF with nothing changed if the symbol needs
 * bits past the data (a short read: the general path decodes it). tests/test_fba_arith_dec.c
 * checks runs against the plain formulas. */
typedef struct {
    const uint8_t *p, *end;  /* the byte of the next raw bit; the end of the data */
    uint16_t low, high, code;
    uint8_t off, zero_run;   /* the bit in *p (0: its MSB); the stuffing filter's zero run */
} fba_fast_ad_t;
int fba_fast_start(fba_fast_ad_t *f, const fba_arith_dec_t *ad, const fba_bitr_t *r);
void fba_fast_end(const fba_fast_ad_t *f, fba_arith_dec_t *ad, fba_bitr_t *r);
uint16_t fba_fast_uniform(fba_fast_ad_t *f, uint16_t n);
static inline int fba_fast_ready(const fba_fast_ad_t *f)
{
    return f->zero_run <= FBA_STUFF_RUN - 16u;
}

/* x / n (and x % n in *rem) for n in 2..255 by a reciprocal from a table (uniform()'s small
 * ranges); tests/test_fba_arith_dec.c checks every x and n. */
uint16_t fba_arith_dec_divmod_small(uint16_t x, uint8_t n, uint16_t *rem);

/* Fast paths of fba_dec.c, exposed for tests/test_fba_dec_fast.c (which checks them against the
 * plain formulas for every argument they take):
 * fba_dec_levels(v, fba_dec_range_recip(q)) == fba_range_levels(v, q) for v, q in 0..31, and
 * fba_dec_intra_legal(idx, q, fq) == (|fba_dequant(q, fba_step_ll(idx, fq))| <= 1860 x QP)
 * for every FAP 3..68, level and fap_quant. */
uint16_t fba_dec_range_recip(unsigned quant);
/* Does one of the start codes the decoder acts on (00 00 01 BA/BB/B1/01/03) begin at a byte
 * i..last of b (and end within fill bytes)? Skips ahead where b[i + 2] > 1 (no code begins at
 * i, i + 1, i + 2 then). tests/test_fba_dec_fast.c checks it against a plain scan. */
int fba_dec_has_start_code(const uint8_t *b, uint32_t fill, uint32_t i, uint32_t last);
/* Does a marker precede FAP idx's entry in a range table (the first of every four FAPs of each
 * group 2..10, spec 5.5)? From the decoder's marker mask. */
int fba_dec_marker_before(unsigned idx);
/* fba_default_range_v(idx, inter) from a table, idx 2..67. */
unsigned fba_dec_default_v(unsigned idx, unsigned inter);
/* fba_crc16() with a byte table (the decoder's integrity check): the same CRC for every input. */
uint16_t fba_dec_crc16(uint16_t crc, const uint8_t *data, size_t n);
int16_t fba_dec_levels(unsigned v, uint16_t recip);
int fba_dec_intra_legal(unsigned idx, int32_t q, unsigned fq);

#endif /* PEPFAP_FBA_DEC_INTERNAL_H */
