/* SPDX-License-Identifier: Zlib */
/*
 * sizeof of each context, per target, without running anything: each object below is an array
 * as large as the type, and bench/sizes.sh reads the symbol sizes with nm -S.
 * BENCH_HAVE_* (build/bench/bench_features.h) says which types exist yet.
 */
#include "pepfap.h"

char bench_sizeof_pepfap_pep_frame_t[sizeof(pepfap_pep_frame_t)];
char bench_sizeof_pepfap_fap_frame_t[sizeof(pepfap_fap_frame_t)];
#if BENCH_HAVE_ENCODER
char bench_sizeof_pepfap_fba_enc_t[sizeof(pepfap_fba_enc_t)];
#endif
#if BENCH_HAVE_DECODER
char bench_sizeof_pepfap_fba_dec_t[sizeof(pepfap_fba_dec_t)];
#endif
#if BENCH_HAVE_SERVO
char bench_sizeof_pepfap_servo_t[sizeof(pepfap_servo_t)];
#endif
