/* SPDX-License-Identifier: Zlib */
/*
 * pepfap — the firmware link encoder (issue 11): pep_to_fap() frames -> complete intra-only FBA
 * frames, for a firmware that sends its faces over a UART (examples/serial_demo). The bytes are
 * exactly those of the general encoder (pepfap_fba_enc.h) in the INTRA_ONLY profile with the
 * same configuration (pepfap_fba_link_enc_config() gives it), frame for frame: same plane start
 * codes, header, masks, range tables, uniform-coded values, flush, integrity field, and the same
 * answers to the rare cases (false stuffing, start-code emulation, clamped values: SPEC.md 7,
 * 7.1). What the general encoder derives per configuration or per frame (symbol counts, the
 * arithmetic coder's reciprocals, steps, range codes) is compile-time data here
 * (tables/gen_tables.c, src/pepfap_tables.c), and its bit writer and coder loop are its own
 * (src/fba_link_enc.c says why). A firmware's frame path (pep_to_fap() + this, bench/size_frame.c)
 * takes 7,840 B of ATmega328P flash against 14,742 B with the general encoder (INTRA_ONLY;
 * make bench-sizes at session 6's trial); a 40-FAP frame (fap_quant 1, built-in ranges) 48,300
 * cycles mean, 52,779 worst on the demo script (session 6; BENCHMARKS.md, make bench-link-avr).
 * The context is a few bytes (no tables in RAM).
 *
 * Include this after pepfap.h (or instead of it). C99, no allocation, caller-owned context.
 *
 * Which frames: a mask with low-level FAPs of the 40 that pep_to_fap() sets only (all of them, or
 * what pepfap_fap_lr_drop_right() leaves); no viseme / expression (FAP 1, 2). Others:
 * PEPFAP_ERR_ARG (use the general encoder for them).
 *
 * Which fap_quant: 1, 2, 4 or 8, chosen by the profile object passed in the configuration (a
 * compile-time choice for a firmware: only the profile it names is linked). A power of two makes
 * every step a power of two for these FAPs (their qp is 1, 2, 4 or 128), so the quantiser is a
 * shift. Each fap_quant comes with built-in ranges (pepfap_fba_link_qN: SPEC.md 4.1, no range
 * tables) or with the ranges fitted to pep_to_fap() (pepfap_fba_link_qN_fitted: the codes of
 * pepfap_fba_pep_ranges(N, ...), sent as range tables every table_period frames, and in any
 * frame that masks a FAP no table sent so far covered: SPEC.md 4.7).
 *
 * Use:
 *     pepfap_fba_link_config_t cfg = {&pepfap_fba_link_q8_fitted, 25,
 *                                     PEPFAP_FBA_START_CODES | PEPFAP_FBA_INTEGRITY, 50};
 *     pepfap_fba_link_t link;  uint8_t buf[PEPFAP_FBA_LINK_FRAME_BYTES_MAX];
 *     pepfap_fba_link_init(&link, &cfg);
 *     each frame: pepfap_fba_link_frame(&link, &fap, buf, sizeof buf, &len); send(buf, len);
 *     at the end: pepfap_fba_link_end(&link, buf, sizeof buf, &len); send(buf, len);
 */
#ifndef PEPFAP_FBA_LINK_H
#define PEPFAP_FBA_LINK_H

#include "pepfap.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Compile time: a start-code emulation (SPEC.md 7.1, rare: a few frames in 10,000) makes a frame
 * try an alternative group mask. By default the frame is then coded again, but the pass that
 * found the emulation stops there (it can only lie in the header or where the segment's first
 * zeros meet it: found within the segment's first bytes), so such a frame costs about 1.25
 * frames' time (the worst case of bench/avr/link_cycles.c: 39,396 cycles on the 328P, 91,020
 * when the whole frame was coded twice), for about 94 bytes of AVR flash. PEPFAP_FBA_LINK_REPACK 1
 * instead moves the frame's coded segment behind its new header (about 1.4 frames' time here,
 * 65,000 cycles; about 470 bytes more AVR flash: off by default). The bytes are the same either
 * way. */

/* The per-FAP constants of one fap_quant and range choice (generated, in flash). */
typedef struct pepfap_fba_link_profile pepfap_fba_link_profile_t;
extern const pepfap_fba_link_profile_t pepfap_fba_link_q1, pepfap_fba_link_q1_fitted;
extern const pepfap_fba_link_profile_t pepfap_fba_link_q2, pepfap_fba_link_q2_fitted;
extern const pepfap_fba_link_profile_t pepfap_fba_link_q4, pepfap_fba_link_q4_fitted;
extern const pepfap_fba_link_profile_t pepfap_fba_link_q8, pepfap_fba_link_q8_fitted;

typedef struct {
    const pepfap_fba_link_profile_t *profile;
    uint8_t frame_rate;   /* 1..255, as pepfap_fba_config_t */
    uint8_t flags;        /* PEPFAP_FBA_START_CODES, PEPFAP_FBA_INTEGRITY (needs START_CODES) */
    uint8_t table_period; /* as pepfap_fba_config_t.table_period */
} pepfap_fba_link_config_t;

typedef struct {
    pepfap_fba_link_config_t cfg;
    uint8_t state;        /* internal flags */
    uint8_t since_tables; /* frames since the last frame with range tables (saturates) */
    uint8_t acc, nacc;    /* the partial byte not yet emitted (no start codes only) */
    uint8_t watch;        /* false-stuffing look-ahead still open after the last frame */
    uint8_t last_clamped; /* values clamped in the last frame */
    uint8_t tables_mask[PEPFAP_MASK_BYTES]; /* mask of the last frame with the range tables */
} pepfap_fba_link_t;

/* The largest output of one pepfap_fba_link_frame() (40 FAPs, both intra range tables, start
 * code, integrity field) and of pepfap_fba_link_end(). */
#define PEPFAP_FBA_LINK_FRAME_BYTES_MAX 176u
#define PEPFAP_FBA_LINK_END_BYTES_MAX 48u

/* Checks cfg (PEPFAP_ERR_NULL: a NULL pointer or profile; PEPFAP_ERR_ARG: frame_rate 0,
 * unknown flags, INTEGRITY without START_CODES) and starts a stream. */
PEPFAP_CHECK pepfap_err_t pepfap_fba_link_init(pepfap_fba_link_t *link, const pepfap_fba_link_config_t *cfg);

/* One frame into out[0..cap-1], *len = bytes produced. PEPFAP_OK, or PEPFAP_CLAMPED (a value lay
 * outside its range and was clamped, as the general encoder does). PEPFAP_ERR_BUF_SMALL: cap too
 * small; nothing was written at or past out + cap and the state is unchanged (out[0..cap-1] may
 * hold a partial frame). PEPFAP_ERR_ARG: a FAP outside the link's set (see above);
 * PEPFAP_ERR_STATE: after pepfap_fba_link_end() or never initialised; PEPFAP_ERR_VALUE: false
 * stuffing or a start-code emulation could not be avoided (as the general encoder; SPEC.md 7.1:
 * not seen), nothing changed. */
PEPFAP_CHECK pepfap_err_t pepfap_fba_link_frame(pepfap_fba_link_t *link, const pepfap_fap_frame_t *frame,
                                                uint8_t *out, size_t cap, size_t *len);

/* Ends the stream as pepfap_fba_enc_end() does. Same buffer rules. */
PEPFAP_CHECK pepfap_err_t pepfap_fba_link_end(pepfap_fba_link_t *link, uint8_t *out, size_t cap, size_t *len);

/* The general encoder's configuration that writes the same bytes: INTRA_ONLY, the profile's
 * fap_quant, and, for a fitted profile, ranges = *ranges_out (filled here: the fitted codes;
 * keep it alive as long as that encoder). For tests and for hosts that mix both. */
PEPFAP_CHECK pepfap_err_t pepfap_fba_link_enc_config(const pepfap_fba_link_config_t *cfg, pepfap_fba_config_t *out,
                                                     pepfap_fba_ranges_t *ranges_out);

#ifdef __cplusplus
}
#endif

#endif /* PEPFAP_FBA_LINK_H */
