/* SPDX-License-Identifier: Zlib */
/* A plain bit-by-bit model of the decoder's bit input, shared by the bit-reader and arithmetic-decoder
 * tests: bit k is (data[k / 8] >> (7 - k % 8)) & 1; a missing bit reads as 0 and sets short_read; for
 * coded bits the stuffing filter of spec 6.4. Written from the spec, not from src/fba_bitr.c. */
#ifndef PEPFAP_TESTS_REF_BITR_H
#define PEPFAP_TESTS_REF_BITR_H

#include <stdint.h>

typedef struct {
    const uint8_t *data;
    uint32_t end, pos;
    unsigned short_read, zero_run;
} ref_bitr_t;

static inline unsigned ref_raw(ref_bitr_t *r)
{
    unsigned b = 0;
    if (r->pos < r->end)
        b = (r->data[r->pos / 8u] >> (7u - r->pos % 8u)) & 1u;
    else
        r->short_read = 1;
    r->pos++;
    return b;
}

/* spec 6.4: after 22 coded zeros a '1' is stuffed (a '0' there is an error); a missing bit
 * reads as 0 and does not count */
static inline int ref_coded(ref_bitr_t *r, unsigned *bit)
{
    unsigned b;
    *bit = 0;
    if (r->pos >= r->end) {
        r->short_read = 1;
        r->pos++;
        return 0;
    }
    b = ref_raw(r);
    if (r->zero_run == 22u) {
        if (b == 0u)
            return -1;
        if (r->pos >= r->end) {
            r->short_read = 1;
            r->pos++;
            return 0;
        }
        b = ref_raw(r);
        r->zero_run = b == 0u ? 1u : 0u;
    } else {
        r->zero_run = b == 0u ? r->zero_run + 1u : 0u;
    }
    *bit = b;
    return 0;
}

#endif
