/*
 * pepfap — MPEG-4 FBA FAP bitstream (predictive mode, arithmetic coded): encoder and streaming
 * decoder. Allocation-free: every context is a caller-owned struct. Include pepfap.h, not this.
 *
 * The bytes on the wire are specified in SPEC.md.
 *
 * DRAFT CONTRACT: the codec owner may refine these declarations; other modules use only
 * the functions below.
 */
#ifndef PEPFAP_FBA_H
#define PEPFAP_FBA_H

#include "pepfap.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Encoder profiles. */
typedef enum {
    PEPFAP_FBA_INTRA_ONLY = 0, /* every frame intra: no model tables at all (ATmega328P) */
    PEPFAP_FBA_INTER = 1       /* adaptive inter models with ranges fitted to the PEP tables */
} pepfap_fba_profile_t;

/* Encoder flags. */
#define PEPFAP_FBA_START_CODES 0x1u /* byte-aligned plane start code before frames (default on) */
#define PEPFAP_FBA_INTEGRITY 0x2u   /* pepfap integrity field per frame (SPEC.md); off for files */

typedef struct {
    uint8_t profile;       /* pepfap_fba_profile_t */
    uint8_t fap_quant;     /* 0..31; 0 = lossless */
    uint8_t frame_rate;    /* frames per second, 1..255 */
    uint8_t flags;         /* PEPFAP_FBA_* */
    uint16_t intra_period; /* an intra frame every N frames; 0 = only the first */
} pepfap_fba_config_t;

/* profile INTER, fap_quant 1, 25 fps, start codes on, integrity off, intra every 25 frames. */
void pepfap_fba_config_default(pepfap_fba_config_t *cfg);

#ifdef __cplusplus
}
#endif

#endif /* PEPFAP_FBA_H */
