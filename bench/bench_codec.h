/* The encoder as the benchmark drives it: two streams (INTRA_ONLY and INTER profile), one frame
 * per call. A thin layer so that the loop does not change when the encoder API does. */
#ifndef PEPFAP_BENCH_CODEC_H
#define PEPFAP_BENCH_CODEC_H

#include <stddef.h>
#include <stdint.h>

#include "pepfap.h"

/* Bytes for one coded frame: an intra frame with all four range tables is about 1394 bits
 * (spec section 11) plus start code and stuffing; 256 leaves room. */
#define BENCH_STREAM_BUF 256

typedef enum { BENCH_ENC_INTRA_ONLY = 0, BENCH_ENC_INTER = 1, BENCH_NUM_ENC } bench_enc_id_t;

int bench_enc_available(void);                 /* 0: this build has no encoder */
void bench_enc_begin(bench_enc_id_t id);       /* default config of that profile, 25 fps */
int bench_enc_next_is_intra(bench_enc_id_t id);
/* Encodes one frame into buf; *len gets the bytes written. Returns < 0 on error. */
int bench_enc_frame(bench_enc_id_t id, const pepfap_fap_frame_t *frame, uint8_t *buf, size_t cap,
                    size_t *len);

#endif
