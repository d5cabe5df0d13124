/* SPDX-License-Identifier: Zlib */
/*
 * Host encoding of a whole .fap sequence (pepfap encode, bench/fba_bits.c): two passes per intra
 * period. The mask of a period is the union of what its frames flag (plus, with the Xface
 * meaning, every FAP whose held value would otherwise differ from the source, coded as an
 * explicit 0), so a mask change no longer forces an intra frame; the range tables are fitted to
 * the period's data (pepfap_fba_fit_ranges; the intra tables to the intra frame's values alone,
 * with PEPFAP_FBA_FREE_INTER) and, where the decoder already holds codes that do at least as well
 * (its defaults, or tables sent earlier), left out; without start codes only the first intra
 * frame sends the frame rate (PEPFAP_FBA_KEEP_RATE). Every choice is measured by trial encodes
 * (SPEC.md 4.3, 12.1).
 */
#ifndef PEPFAP_FAPENC_H
#define PEPFAP_FAPENC_H

#include <stddef.h>
#include <stdint.h>

#include "pepfap.h"

typedef struct {
    pepfap_fba_config_t cfg; /* profile, fap_quant, frame_rate, flags, intra_period, inter_range;
                              * cfg.ranges must be NULL */
    int fitted;        /* 1 (default): ranges fitted per intra period; 0: cfg's built-in ranges */
    int keep;          /* 1 (default): may leave out tables the decoder holds; only without start
                        * codes (with them a receiver may join at any intra frame) */
    int place;         /* 1 (default): inter profile, intra_period N > 1: intra frames where they
                        * cost least, at most N frames apart (dynamic programming over measured
                        * period costs, then a search on the whole file's bits, SPEC.md 4.3);
                        * 2: the exact-path dynamic programming's plan alone (tests: its bits are
                        * stats.dp_bits); 0: exactly every N frames */
    int lr;            /* 1 (default): a left/right pair whose sides mean the same value in every
                        * frame of a period is coded by its left side alone: MPEG-4 decoders copy
                        * it to the right ([DEC]'s interpolateLR; pepfap's decoder with
                        * left/right interpolation on). 0: both sides coded. Either way never
                        * exactly one side of a pair that differs (SPEC.md 4.3). */
    int lr_state;      /* 0 (default): a side left to the decoder's left/right copy shows the file's
                        * value under both readings of the copy (kept in the decoder's state, or
                        * output post-processing only); 1: only for decoders that keep it in their
                        * state (pepfap's decoder, SPEC.md 4.6), fewer bits (SPEC.md 4.3) */
    int unflagged_zero; /* 1 (default): the frames come from a reader with the Xface meaning
                        * (unflagged = 0); 0: hold meaning (unflagged = previous value) */
} fapenc_opts_t;

typedef struct {
    unsigned long frames, intra, bits; /* bits: every frame's, start codes and stuffing included */
    unsigned long clamped;             /* values the syntax cannot code at this fap_quant */
    unsigned long nudged, forced, omitted, tables_sent, tables_kept, explicit_zero_faps;
    unsigned long tables_unread; /* inter tables of one-frame periods, left out (never read) */
    unsigned long lr_filled; /* right sides left to the decoder's left/right copy, per period */
    unsigned long dp_bits;   /* the exact-path dynamic programming's plan: its frames' bits (0: not
                              * run); with place 2 the stream's frames are that plan */
    unsigned long ties;      /* values exactly half a step between two multiples of it, decoded to
                              * the multiple the planner chose (fitted ranges only, SPEC.md 4.3) */
} fapenc_stats_t;

/* Receives the stream's bytes; returns 0, or -1 to stop (a write error). */
typedef int (*fapenc_write_fn)(void *ctx, const uint8_t *data, size_t len);

void fapenc_opts_default(fapenc_opts_t *o);

/* Encodes frames[0..count-1] (the reader's frames: masks as flagged, values already carrying the
 * meaning of unflagged FAPs) to a whole stream, end code included. 0 on success; -1 on error with
 * a message in err (an encoder error, out of memory, or the writer's -1, then "write"). */
int fapenc_encode(const pepfap_fap_frame_t *frames, size_t count, const fapenc_opts_t *o,
                  fapenc_write_fn wr, void *ctx, fapenc_stats_t *st, char *err, size_t errlen);

#endif /* PEPFAP_FAPENC_H */
