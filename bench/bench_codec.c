/* bench_codec.h on top of the library's encoder (include/pepfap_fba.h).
 * BENCH_HAVE_ENCODER is set by mk/bench.mk when the library defines the encoder. */
#include "bench_codec.h"

#ifndef BENCH_HAVE_ENCODER
#define BENCH_HAVE_ENCODER 0
#endif

#if BENCH_HAVE_ENCODER
#error "encoder wrapper not written yet"
#else
int bench_enc_available(void) { return 0; }
void bench_enc_begin(bench_enc_id_t id) { (void)id; }
int bench_enc_next_is_intra(bench_enc_id_t id) { (void)id; return 1; }
int bench_enc_frame(bench_enc_id_t id, const pepfap_fap_frame_t *frame, uint8_t *buf, size_t cap,
                    size_t *len)
{
    (void)id; (void)frame; (void)buf; (void)cap;
    *len = 0;
    return -1;
}
#endif
