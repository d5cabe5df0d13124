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

unsigned pepfap_fap_interpolate_lr(pepfap_fap_frame_t *frame)
{
    unsigned k, l, r, filled = 0;
    int has_l, has_r;
    if (!frame)
        return 0;
    for (k = 0; k < PEPFAP_NUM_LR_PAIRS; k++) {
        l = PEPFAP_RD_U8(&lr_left[k]);
        r = l + 1u;
        has_l = (frame->mask[LR_BYTE(l)] & LR_BIT(l)) != 0;
        has_r = (frame->mask[LR_BYTE(r)] & LR_BIT(r)) != 0;
        if (has_l == has_r)
            continue;
        if (has_l) { /* the unmasked side takes its partner's value, and is masked */
            frame->value[r - 1u] = frame->value[l - 1u];
            frame->mask[LR_BYTE(r)] = (uint8_t)(frame->mask[LR_BYTE(r)] | LR_BIT(r));
        } else {
            frame->value[l - 1u] = frame->value[r - 1u];
            frame->mask[LR_BYTE(l)] = (uint8_t)(frame->mask[LR_BYTE(l)] | LR_BIT(l));
        }
        filled++;
    }
    return filled;
}
