/* SPDX-License-Identifier: Zlib */
/*
 * Decoder vectors for every target (make test-cross: native, i686, big-endian s390x under
 * qemu-user; make test-avr-fbadec: ATmega1284P under simavr, 16-bit int): the golden streams
 * of tests/golden/ decoded whole and byte by byte to the reconstructions derived by hand, and a
 * library encoder -> decoder round trip with inter frames, integrity field and damage.
 */
#include <stdint.h>
#include <string.h>

#include "golden/golden_fba.h"
#include "pepfap.h"
#include "vec.h"

static uint8_t dec_buf[320];
static uint16_t dec_models[512]; /* the inter models of the streams below: 121 words per FAP */
static pepfap_fba_dec_t dec;
/* What the checks need of each decoded frame (the whole frames would not fit the AVR's RAM). */
typedef struct {
    int32_t v[5]; /* FAP 3, 4, 5, 19, 48 */
    pepfap_expression_t expression;
} small_frame_t;
#define V3 v[0]
#define V4 v[1]
#define V5 v[2]
#define V19 v[3]
#define V48 v[4]
typedef struct {
    uint32_t time_ms;
    uint8_t start_code, is_intra;
} small_info_t;
#define MAX_FRAMES 40
static small_frame_t frames[MAX_FRAMES];
static small_info_t infos[MAX_FRAMES];

/* Decodes data (feeding `piece` bytes at a time, 0: all) into frames[]; returns the frame count
 * (or -1 on a frame error) and leaves the stats in dec. */
static int decode(const uint8_t *data, size_t len, size_t piece, uint8_t flags)
{
    pepfap_fba_dec_config_t cfg;
    size_t off = 0;
    int n = 0, finished = 0, errors = 0;
    cfg.buf = dec_buf;
    cfg.buf_size = sizeof dec_buf;
    cfg.flags = flags;
    cfg.model_mem = dec_models;
    cfg.model_words = sizeof dec_models / sizeof dec_models[0];
    if (pepfap_fba_dec_init(&dec, &cfg) != PEPFAP_OK)
        return -1;
    for (;;) {
        pepfap_err_t r;
        if (off < len) {
            size_t want = piece && piece < len - off ? piece : len - off, used = 0;
            if (pepfap_fba_dec_feed(&dec, data + off, want, &used) != PEPFAP_OK)
                return -1;
            off += used;
        } else if (!finished) {
            (void)pepfap_fba_dec_finish(&dec);
            finished = 1;
        }
        pepfap_fap_frame_t f;
        pepfap_fba_dec_info_t info;
        while ((r = pepfap_fba_dec_poll(&dec, &f, &info)) != PEPFAP_NEED_INPUT) {
            if (r == PEPFAP_FRAME) {
                if (n < MAX_FRAMES) {
                    frames[n].V3 = f.value[2];
                    frames[n].V4 = f.value[3];
                    frames[n].V5 = f.value[4];
                    frames[n].V19 = f.value[18];
                    frames[n].V48 = f.value[47];
                    frames[n].expression = f.expression;
                    infos[n].time_ms = info.time_ms;
                    infos[n].start_code = info.start_code;
                    infos[n].is_intra = info.is_intra;
                }
                n++;
            }
            else if (r < 0)
                errors++;
            else if (r == PEPFAP_END && finished)
                return errors ? -1 : n;
        }
    }
}

/* Hand-derived (see test_fba_roundtrip.c): intra2 252 / -37; inter2 252, 264, 264; expr 104
 * with joy 40, surprise 22, init_face; stuff 4320, 1200, 3720; sc as intra2. */
static void golden_streams(void)
{
    size_t g, piece;
    for (g = 0; g < GOLDEN_FBA_COUNT; g++) {
        const golden_fba_t *s = &golden_fba[g];
        for (piece = 0; piece <= 1; piece++) {
            int n = decode(s->bytes, s->nbytes, piece, 0);
            VEC_EQ(n, s->nframes, "%s: frames", s->name);
            if (n < 1)
                continue;
            if (strcmp(s->name, "intra2") == 0 || strcmp(s->name, "sc") == 0) {
                VEC_EQ(frames[0].V3, 252, "%s FAP 3", s->name);
                VEC_EQ(frames[0].V19, -37, "%s FAP 19", s->name);
                VEC_EQ(infos[0].start_code, strcmp(s->name, "sc") == 0, "%s start code", s->name);
            } else if (strcmp(s->name, "inter2") == 0 && n == 3) {
                VEC_EQ(frames[0].V3, 252, "inter2 frame 0");
                VEC_EQ(frames[1].V3, 264, "inter2 frame 1");
                VEC_EQ(frames[2].V3, 264, "inter2 frame 2");
                VEC_EQ(infos[1].is_intra, 0, "inter2 frame 1 is inter");
                VEC_EQ(infos[2].time_ms, 80, "inter2 frame 2 at 25 fps");
            } else if (strcmp(s->name, "expr") == 0) {
                VEC_EQ(frames[0].V3, 104, "expr FAP 3");
                VEC_EQ(frames[0].expression.select1, 1, "expr select1");
                VEC_EQ(frames[0].expression.intensity1, 40, "expr intensity1");
                VEC_EQ(frames[0].expression.select2, 6, "expr select2");
                VEC_EQ(frames[0].expression.intensity2, 22, "expr intensity2");
                VEC_EQ(frames[0].expression.init_face, 1, "expr init_face");
            } else if (strcmp(s->name, "stuff") == 0) {
                VEC_EQ(frames[0].V3, 4320, "stuff FAP 3");
                VEC_EQ(frames[0].V4, 1200, "stuff FAP 4");
                VEC_EQ(frames[0].V5, 3720, "stuff FAP 5");
            }
        }
    }
}

/* 40 frames of three FAPs moving, INTER profile, q 2, an intra frame every 10, integrity field;
 * every value back within half a step (step QP x 2: 8, 2, 340). */
static uint8_t stream[2048];
static uint16_t enc_work[640];

static int32_t wave(int k, int32_t amp, int period)
{
    int ph = k % period, half = period / 2;
    return (int32_t)((ph < half ? ph : period - ph) * 2 - half) * amp / half;
}

static void round_trip(void)
{
    pepfap_fba_config_t cfg;
    pepfap_fba_enc_t enc;
    pepfap_fap_frame_t f;
    size_t len = 0, got, k;
    int n, i;
    static const uint8_t faps[3] = {3, 19, 48};
    static const int32_t step[3] = {8, 2, 340};
    pepfap_fba_config_default(&cfg);
    cfg.fap_quant = 2;
    cfg.intra_period = 10;
    cfg.flags = PEPFAP_FBA_START_CODES | PEPFAP_FBA_INTEGRITY;
    VEC_EQ(pepfap_fba_enc_init(&enc, &cfg, enc_work, sizeof enc_work / sizeof enc_work[0]), PEPFAP_OK, "enc init");
    for (k = 0; k < 40; k++) {
        pepfap_fap_clear(&f);
        pepfap_fap_set(&f, 3, 200 + wave((int)k, 180, 12));
        pepfap_fap_set(&f, 19, wave((int)k, 500, 8));
        pepfap_fap_set(&f, 48, wave((int)k, 20000, 16));
        if (pepfap_fba_enc_frame(&enc, &f, stream + len, sizeof stream - len, &got) < 0) {
            VEC_EQ(1, 0, "enc frame %u", (unsigned)k);
            return;
        }
        len += got;
    }
    VEC_EQ(pepfap_fba_enc_end(&enc, stream + len, sizeof stream - len, &got) >= 0, 1, "enc end");
    len += got;
    for (k = 0; k < 2; k++) {
        n = decode(stream, len, k ? 3 : 0, PEPFAP_FBADEC_INTEGRITY);
        VEC_EQ(n, 40, "round trip frames (pieces %u)", (unsigned)(k ? 3 : 0));
        for (i = 0; i < n && i < MAX_FRAMES; i++) {
            int j;
            for (j = 0; j < 3; j++) {
                int32_t want = faps[j] == 3 ? 200 + wave(i, 180, 12)
                             : faps[j] == 19 ? wave(i, 500, 8) : wave(i, 20000, 16);
                int32_t v = faps[j] == 3 ? frames[i].V3 : faps[j] == 19 ? frames[i].V19 : frames[i].V48;
                int32_t err = v - want;
                VEC_EQ(2 * (err < 0 ? -err : err) <= step[j], 1, "frame %d FAP %u: %ld vs %ld", i,
                       (unsigned)faps[j], (long)v, (long)want);
            }
        }
    }
    /* one flipped bit: that frame (and its inter followers) dropped, the rest exact */
    stream[len / 2] ^= 0x08;
    n = decode(stream, len, 0, PEPFAP_FBADEC_INTEGRITY);
    VEC_EQ(n, -1, "damaged stream reports an error");
    VEC_EQ(pepfap_fba_dec_stats(&dec)->errors >= 1, 1, "errors counted");
    VEC_EQ(pepfap_fba_dec_stats(&dec)->resyncs, 1, "one resync");
    VEC_EQ(pepfap_fba_dec_stats(&dec)->frames < 40 && pepfap_fba_dec_stats(&dec)->frames >= 25, 1,
           "at most one intra period lost (%lu frames)", (unsigned long)pepfap_fba_dec_stats(&dec)->frames);
}

int main(void)
{
    (void)golden_encode; /* the header's encoder helper serves vec_fba.c */
    golden_streams();
    round_trip();
    return vec_report();
}
