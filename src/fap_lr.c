/* SPDX-License-Identifier: Zlib */
/* Left/right FAP pairs: the symmetric mode's mask filter (sender) and MPEG-4's left-right
 * interpolation (receiver), SPEC.md "Symmetric mode". */
#include "pepfap.h"
#include "pepfap_tables.h"

/* The left member of every pair; the right member is the next FAP. Every FAP whose name
 * (spec section 2) says "l" / "lm" has its "r" / "rm" twin right after it: stretch, lip, corner,
 * eyelid, eyeball, pupil, eyebrow, cheek, nose and ear FAPs (tests/test_fap_lr.c checks the list
 * against the names). */
static const uint8_t lr_left[PEPFAP_NUM_LR_PAIRS] PEPFAP_FLASH = {
    6, 8, 10, 12, 19, 21, 23, 25, 27, 29, 31, 33, 35, 37, 39, 41, 53, 55, 57, 59, 61, 65, 67};

pepfap_err_t pepfap_fap_lr_pair(unsigned k, unsigned *left, unsigned *right)
{
    unsigned l;
    if (!left || !right)
        return PEPFAP_ERR_NULL;
    if (k >= PEPFAP_NUM_LR_PAIRS)
        return PEPFAP_ERR_ARG;
    l = PEPFAP_RD_U8(&lr_left[k]);
    *left = l;
    *right = l + 1u;
    return PEPFAP_OK;
}

/* Mask bit of FAP number n (1..68) as byte index and bit; the bit from a table (avr-gcc shifts by
 * a variable count in a loop: that was most of the receiver's left/right fill, issue 11). */
static const uint8_t lr_bit_of[8] PEPFAP_FLASH = {0x01, 0x02, 0x04, 0x08, 0x10, 0x20, 0x40, 0x80};
#define LR_BYTE(n) (((n) - 1u) >> 3)
#define LR_BIT(n) PEPFAP_RD_U8(&lr_bit_of[((n) - 1u) & 7u])

unsigned pepfap_fap_lr_drop_right(pepfap_fap_frame_t *frame)
{
    unsigned k, l, r, dropped = 0;
    if (!frame)
        return 0;
    for (k = 0; k < PEPFAP_NUM_LR_PAIRS; k++) {
        l = PEPFAP_RD_U8(&lr_left[k]);
        r = l + 1u;
        if ((frame->mask[LR_BYTE(l)] & LR_BIT(l)) && (frame->mask[LR_BYTE(r)] & LR_BIT(r)) &&
            frame->value[l - 1u] == frame->value[r - 1u]) {
            frame->mask[LR_BYTE(r)] = (uint8_t)(frame->mask[LR_BYTE(r)] & ~LR_BIT(r));
            dropped++;
        }
    }
    return dropped;
}

/* The left members as a mask in the frame's layout (bit i of byte b: FAP 8b + i + 1): lr_left[]
 * minus one, bit by bit (tests/test_fap_lr.c checks the fill against the pair-by-pair rule). */
static const uint8_t lr_left_mask[PEPFAP_MASK_BYTES] PEPFAP_FLASH = {0xA0, 0x0A, 0x54, 0x55, 0x55,
                                                                      0x01, 0x50, 0x15, 0x05};

/* The pairs with exactly one side masked, a mask byte at a time: bit i of byte b of
 * d = (mask ^ mask >> 1) & left is set when left member 8b + i and its right member 8b + i + 1
 * differ; most bytes have none (issue 11: the per-pair lookups were 2,600 cycles of every frame
 * of the receiver). The pairs are disjoint, so filling one changes no other pair's test. */
unsigned pepfap_fap_interpolate_lr(pepfap_fap_frame_t *frame)
{
    unsigned filled = 0;
    uint8_t b;
    if (!frame)
        return 0;
    for (b = 0; b < PEPFAP_MASK_BYTES; b++) {
        uint8_t m = frame->mask[b], next = b + 1u < PEPFAP_MASK_BYTES ? frame->mask[b + 1u] : 0u, bit = 1u;
        uint8_t d = (uint8_t)((m ^ (uint8_t)((m >> 1) | (uint8_t)(next << 7))) & PEPFAP_RD_U8(&lr_left_mask[b]));
        int32_t *v = &frame->value[8u * b];
        for (; d; bit = (uint8_t)(bit << 1), v++) {
            if (!(d & bit))
                continue;
            d = (uint8_t)(d & (uint8_t)~bit);
            if (m & bit) { /* the unmasked side takes its partner's value, and is masked */
                v[1] = v[0];
                if (bit == 0x80u)
                    frame->mask[b + 1u] = (uint8_t)(frame->mask[b + 1u] | 1u);
                else
                    frame->mask[b] = (uint8_t)(frame->mask[b] | (uint8_t)(bit << 1));
            } else {
                v[0] = v[1];
                frame->mask[b] = (uint8_t)(frame->mask[b] | bit);
            }
            filled++;
        }
    }
    return filled;
}
