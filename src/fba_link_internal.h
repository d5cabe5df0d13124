/* SPDX-License-Identifier: Zlib */
/*
 * The symbol step of the firmware link encoder (fba_link_enc.c, issue 11): the renormalisation
 * of spec 6.2 after an interval update, the settled bits and the owed (pending) opposite bits
 * going out as coded bits (spec 6.4: a stuffing '1' before any bit that follows 22 coded zeros),
 * a byte at a time into the output with the start-code emulation count (SPEC.md 7.1). Not public:
 * here so that tests/vec_asm.c can hold the AVR assembly against the plain C.
 *
 * link_settle_c() is the reference, one bit at a time as the spec writes it; link_settle() is
 * the same on AVR as one inline-asm block (PEPFAP_NO_AVR_ASM or PEPFAP_FBA_LINK_NO_ASM: the C),
 * with the coder and the writer in registers for the whole step.
 */
#ifndef PEPFAP_FBA_LINK_INTERNAL_H
#define PEPFAP_FBA_LINK_INTERNAL_H

#include "fba_internal.h"

#if defined(__AVR__) && !defined(PEPFAP_FBA_LINK_NO_ASM) && !defined(PEPFAP_NO_AVR_ASM)
#define LINK_ASM 1
#else
#define LINK_ASM 0
#endif

/* The coder (low, high, pending: spec 6.2) and the writer of a segment. Bytes go to p[0], p[1],
 * ..: byte k is stored only if k < room (else only counted: n); cnt is the number of bits the
 * partial byte acc still takes (1..8; its bits are acc's low 8 - cnt, the first one highest),
 * run the coded zeros in a row (spec 6.4), zb the zero bytes in a row before the next byte and
 * em 1 once a byte 01 followed two or more zero bytes (lw_byte() of fba_link_enc.c). */
typedef struct {
    uint16_t low, high, pending;
    uint8_t *p;
    uint8_t n, room, acc, cnt, run, zb, em;
} link_seg_t;

/* One complete byte out (the C helpers are left to the compiler to inline: one copy each at -Os) */
static inline void link_byte_c(link_seg_t *s)
{
    if (s->n < s->room)
        s->p[s->n] = s->acc;
    s->n++;
    s->cnt = 8;
    if (s->acc == 0u) {
        s->zb++;
        return;
    }
    if (s->acc == 1u && s->zb >= 2u)
        s->em = 1;
    s->zb = 0;
}

/* One bit into the partial byte */
static inline void link_push_c(link_seg_t *s, uint8_t bit)
{
    s->acc = (uint8_t)((unsigned)(s->acc << 1) | bit);
    if (--s->cnt == 0u)
        link_byte_c(s);
}

/* One coded bit, after a stuffing '1' if 22 coded zeros went before it */
static inline void link_bit_c(link_seg_t *s, uint8_t bit)
{
    if (s->run == FBA_STUFF_RUN) {
        link_push_c(s, 1u);
        s->run = 0;
    }
    link_push_c(s, bit);
    s->run = (uint8_t)(bit ? 0u : s->run + 1u);
}

/* spec 6.2, after low and high have been set: while their top bits agree, that bit goes out
 * (after the first, the owed opposite bits) and both double (high with a 1 in); then, low < Q2
 * <= high, while Q1 <= low and high < Q3 (bit 14 of low set, of high clear) one more opposite
 * bit is owed and both double around Q2. */
static inline void link_settle_c(link_seg_t *s)
{
    while (((s->low ^ s->high) & 0x8000u) == 0u) {
        uint8_t bit = (uint8_t)(s->low >> 15), b = bit;
        uint16_t k = s->pending;
        s->pending = 0;
        for (;; k--, b = (uint8_t)(bit ^ 1u)) { /* the bit, then k owed opposite bits */
            link_bit_c(s, b);
            if (k == 0u)
                break;
        }
        s->low = (uint16_t)(s->low << 1);
        s->high = (uint16_t)((unsigned)(s->high << 1) | 1u);
    }
    while ((s->low & 0x4000u) && !(s->high & 0x4000u)) {
        s->pending++;
        s->low = (uint16_t)((s->low & 0x3FFFu) << 1);                /* (low - Q1) << 1 */
        s->high = (uint16_t)((uint16_t)((s->high | 0x4000u) << 1) | 1u); /* (high - Q1) << 1 | 1 */
    }
}

#if LINK_ASM
/* link_settle_c() in AVR assembly: 14 (a 1) or 16 (a 0) cycles a settled bit where avr-gcc's
 * code of the general renormalisation (a shift loop and a call per run of bits) took some 40
 * (issue 11). During the settled bits high holds x = low ^ high: its top bit 0 while low's and
 * high's agree, and with x = x << 1 | 1, low = low << 1 per bit, low ^ x is high << 1 | 1 (the
 * 1 shifted in): one shift pair less per bit; high = low ^ x again before the underflow steps.
 * The bit, low's top bit, goes via C into acc; a 1 clears run, a 0 counts it, and a stuffing '1'
 * goes out when 22 zeros are followed by another bit (here, or at the next entry); cnt counts the
 * bits of the byte down; the owed bits after the first settled bit, !T each, in a loop of their
 * own. The rare parts (a stuffing bit, the first settled bit, a complete byte) go through local
 * subroutines (8: push C into acc; 9: the byte out, 13: without resetting cnt), rcall / ret
 * inside the block (2 bytes of stack). Eight settled bits with run < 14 (no stuffing
 * can fall in them) go out as low's top byte, acc completed by a shift of cnt bits. Underflow
 * steps: doublings while bit 14 of low is 1 and of high 0; bit 15 set right once after them
 * (low's 0, high's 1: (low - Q1) << 1 and (high - Q1) << 1 | 1 for low, high in their
 * quarters). __zero_reg__ is only read. */
FBA_ALWAYS_INLINE void link_settle(link_seg_t *s)
{
    uint8_t *p = s->p + 0; /* (the asm stores at p and steps it; p[n] in the C) */
    uint8_t t, c2;
    if (s->n < s->room)
        p += s->n;
    __asm__ volatile(
        "eor %A[hi], %A[lo]\n\t" /* x = low ^ high */
        "eor %B[hi], %B[lo]\n\t"
        "sbrc %B[hi], 7\n\t"
        "rjmp 5f\n\t" /* no settled bit */
        "cpi %[run], 22\n\t"
        "brne 1f\n\t"
        "sec\n\t" /* the stuffing '1' the last call left owed */
        "rcall 8f\n\t"
        "clr %[run]\n"
        "1: cp %A[pend], __zero_reg__\n\t"
        "cpc %B[pend], __zero_reg__\n\t"
        "breq 12f\n\t"
        "sec\n\t" /* the first settled bit, then the owed opposite ones */
        "rol %A[hi]\n\t"
        "rol %B[hi]\n\t"
        "lsl %A[lo]\n\t"
        "rol %B[lo]\n\t"
        "rcall 8f\n\t"
        "inc %[run]\n\t"
        "sbrc %[acc], 0\n\t"
        "clr %[run]\n\t"
        "bst %[acc], 0\n" /* T: that bit */
        "6: cpi %[run], 22\n\t" /* the owed bits, !T each */
        "brne 7f\n\t"
        "sec\n\t"
        "rcall 8f\n\t"
        "clr %[run]\n"
        "7: brts 20f\n\t"
        "sec\n\t" /* a 1 */
        "rol %[acc]\n\t"
        "clr %[run]\n\t"
        "rjmp 18f\n"
        "20: lsl %[acc]\n\t" /* a 0 */
        "inc %[run]\n"
        "18: dec %[cnt]\n\t"
        "brne 19f\n\t"
        "rcall 9f\n"
        "19: subi %A[pend], 1\n\t"
        "sbci %B[pend], 0\n\t"
        "brne 6b\n\t"
        "cpi %[run], 22\n\t"
        "breq 4f\n"
        "12: tst %B[hi]\n\t" /* 8 settled bits: a byte at a time if no stuffing can fall in them */
        "brne 2f\n\t"
        "cpi %[run], 14\n\t"
        "brsh 2f\n\t"
        "mov %[t], %B[lo]\n\t"
        "mov %[c2], %[cnt]\n"
        "14: lsl %[t]\n\t" /* acc: its partial bits and the first cnt of low's top byte */
        "rol %[acc]\n\t"
        "dec %[c2]\n\t"
        "brne 14b\n\t"
        "rcall 13f\n\t"
        "mov %[acc], %B[lo]\n\t" /* the partial byte: the other 8 - cnt, cnt stays */
        "tst %B[lo]\n\t"
        "brne 15f\n\t"
        "subi %[run], 0xF8\n\t" /* run += 8 */
        "rjmp 16f\n"
        "15: clr %[run]\n\t" /* run = the trailing zeros */
        "mov %[t], %B[lo]\n"
        "17: lsr %[t]\n\t"
        "brcs 16f\n\t"
        "inc %[run]\n\t"
        "rjmp 17b\n"
        "16: mov %B[lo], %A[lo]\n\t" /* low << 8, x << 8 | 0xFF */
        "clr %A[lo]\n\t"
        "mov %B[hi], %A[hi]\n\t"
        "clr %A[hi]\n\t"
        "com %A[hi]\n"
        "2: sbrc %B[hi], 7\n\t" /* the settled loop */
        "rjmp 5f\n"
        "3: sec\n\t"
        "rol %A[hi]\n\t"
        "rol %B[hi]\n\t"
        "lsl %A[lo]\n\t"
        "rol %B[lo]\n\t"
        "brcs 1f\n\t"
        "lsl %[acc]\n\t" /* a 0 */
        "dec %[cnt]\n\t"
        "brne 10f\n\t"
        "rcall 9f\n"
        "10: inc %[run]\n"
        "4: cpi %[run], 22\n\t"
        "brne 2b\n\t"
        "sbrc %B[hi], 7\n\t" /* 22 zeros: the stuffing '1' if a bit follows here */
        "rjmp 5f\n\t"
        "sec\n\t"
        "rcall 8f\n\t"
        "clr %[run]\n\t"
        "rjmp 3b\n"
        "1: rol %[acc]\n\t" /* a 1 */
        "clr %[run]\n\t"
        "dec %[cnt]\n\t"
        "brne 2b\n\t"
        "rcall 9f\n\t"
        "rjmp 2b\n"
        "5: eor %A[hi], %A[lo]\n\t" /* high = low ^ x */
        "eor %B[hi], %B[lo]\n"
        "11: sbrs %B[lo], 6\n\t" /* underflow steps: Q1 <= low, high < Q3 (bits 14) */
        "rjmp 21f\n\t"
        "sbrc %B[hi], 6\n\t"
        "rjmp 21f\n\t"
        "subi %A[pend], 0xFF\n\t"
        "sbci %B[pend], 0xFF\n\t"
        "lsl %A[lo]\n\t"
        "rol %B[lo]\n\t"
        "sec\n\t"
        "rol %A[hi]\n\t"
        "rol %B[hi]\n\t"
        "rjmp 11b\n"
        "21: clt\n\t" /* bits 15 once: low's 0, high's 1 (each step's - Q1 of the doubled bit 14) */
        "bld %B[lo], 7\n\t"
        "set\n\t"
        "bld %B[hi], 7\n\t"
        "rjmp 0f\n"
        "8: rol %[acc]\n\t" /* push C into acc; the byte out when complete */
        "dec %[cnt]\n\t"
        "breq 9f\n\t"
        "ret\n"
        "9: ldi %[cnt], 8\n" /* link_byte_c() */
        "13: cp %[n], %[room]\n\t"
        "brsh 1f\n\t"
        "st %a[p]+, %[acc]\n"
        "1: inc %[n]\n\t"
        "tst %[acc]\n\t"
        "brne 1f\n\t"
        "inc %[zb]\n\t"
        "ret\n"
        "1: cpi %[acc], 1\n\t"
        "brne 1f\n\t"
        "cpi %[zb], 2\n\t"
        "brlo 1f\n\t"
        "ldi %[em], 1\n"
        "1: clr %[zb]\n\t"
        "ret\n"
        "0:"
        : [lo] "+r"(s->low), [hi] "+r"(s->high), [pend] "+d"(s->pending), [p] "+e"(p), [n] "+r"(s->n),
          [acc] "+d"(s->acc), [cnt] "+d"(s->cnt), [run] "+d"(s->run), [zb] "+d"(s->zb), [em] "+d"(s->em),
          [t] "=&r"(t), [c2] "=&r"(c2)
        : [room] "r"(s->room)
        : "memory");
}
#else
#define link_settle(s) link_settle_c(s)
#endif

#endif
