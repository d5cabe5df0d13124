/* SPDX-License-Identifier: Zlib */
/* The encoder as the benchmark drives it: two streams (INTRA_ONLY and INTER profile, default
 * configuration otherwise: fap_quant 1, 25 fps, start codes, intra every 25 frames), one frame
 * per call. A thin layer so that the loop does not change when the encoder API does. */
#ifndef PEPFAP_BENCH_CODEC_H
#define PEPFAP_BENCH_CODEC_H

#include <stddef.h>
#include <stdint.h>

#include "pepfap.h"

/* Bytes for one coded frame (PEPFAP_FBA_FRAME_BYTES_MAX when the encoder exists). */
#define BENCH_STREAM_BUF 360

/* uint16_t words of INTER workspace this program has (per target, from mk/bench.mk); 0: the
 * program runs no INTER stream (the ATmega328P: the 40 PEP FAPs need about 10 KB). */
#ifndef BENCH_WORK_WORDS
#define BENCH_WORK_WORDS 0
#endif

typedef enum { BENCH_ENC_INTRA_ONLY = 0, BENCH_ENC_INTER = 1, BENCH_NUM_ENC } bench_enc_id_t;

/* Starts stream id for frames within mask. 0 when it runs; -1 when this build has no encoder,
 * no room for the workspace (a NOTE line says how much it needs) or the encoder refuses. */
int bench_enc_begin(bench_enc_id_t id, const uint8_t mask[PEPFAP_MASK_BYTES]);
/* Encodes one frame into buf; *len gets the bytes written. Returns < 0 on error. */
int bench_enc_frame(bench_enc_id_t id, const pepfap_fap_frame_t *frame, uint8_t *buf, size_t cap,
                    size_t *len);
/* 1 if the last bench_enc_frame() of stream id coded an intra frame. */
int bench_enc_last_was_intra(bench_enc_id_t id);
/* Bits of the last frame of stream id (the encoder's own count, start code excluded). */
uint32_t bench_enc_last_bits(bench_enc_id_t id);

#endif
