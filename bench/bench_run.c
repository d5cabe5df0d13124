/* SPDX-License-Identifier: Zlib */
/* The measured frame path, shared by every target (see bench.h). */
#include <string.h>

#include "bench.h"
#include "bench_codec.h"

/* Which library parts exist is decided by the build (mk/bench.mk looks at the host library's
 * symbols), so that the harness builds while the library grows. */
#ifndef BENCH_HAVE_PEP_TO_FAP
#define BENCH_HAVE_PEP_TO_FAP 0
#endif

const char *bench_probe_name(bench_probe_t probe)
{
    static const char *const names[BENCH_NUM_PROBES] = {
        "empty", "pep_to_fap", "enc_intra_only", "enc_inter_intra", "enc_inter_inter"};
    return (unsigned)probe < BENCH_NUM_PROBES ? names[probe] : "?";
}

void bench_seq_pep(const bench_seq_t *seq, unsigned i, pepfap_pep_frame_t *out)
{
    /* Sequences store one value per PEP (12 x 2 bytes per frame keeps a 224-frame sequence in
     * the ATmega328P's flash); both sides are equal, as PEPFAP_SYMMETRY makes them anyway. */
    if (seq->gen_pep != NULL)
        seq->gen_pep(i, out->value);
    else
        bench_flash_read(out->value, seq->pep[i], sizeof out->value);
    memcpy(out->right, out->value, sizeof out->right);
}

void bench_seq_fap(const bench_seq_t *seq, unsigned i, pepfap_fap_frame_t *out)
{
    bench_fap_rec_t rec;
    unsigned n, k;
    if (seq->gen_fap != NULL) {
        memset(out, 0, sizeof *out);
        seq->gen_fap(i, out);
        return;
    }
    bench_flash_read(&rec, &seq->fap[i], sizeof rec);
    memset(out, 0, sizeof *out);
    memcpy(out->mask, rec.mask, sizeof out->mask);
    out->viseme.select1 = rec.viseme[0];
    out->viseme.select2 = rec.viseme[1];
    out->viseme.blend = rec.viseme[2];
    out->viseme.def = rec.viseme[3];
    out->expression.select1 = rec.expression[0];
    out->expression.intensity1 = rec.expression[1];
    out->expression.select2 = rec.expression[2];
    out->expression.intensity2 = rec.expression[3];
    out->expression.init_face = rec.expression[4];
    out->expression.def = rec.expression[5];
    k = rec.first;
    for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
        if (rec.mask[(n - 1u) >> 3] & (1u << ((n - 1u) & 7u))) {
            int16_t v, hi, lo;
            bench_flash_read(&v, &seq->values[k++], sizeof v);
            if (v != INT16_MIN) {
                out->value[n - 1u] = v;
                continue;
            }
            /* escape (gen_seq.c): the high and the low 16 bits of a wider value follow */
            bench_flash_read(&hi, &seq->values[k++], sizeof hi);
            bench_flash_read(&lo, &seq->values[k++], sizeof lo);
            out->value[n - 1u] = (int32_t)(((uint32_t)(uint16_t)hi << 16) | (uint16_t)lo);
        }
    }
}

/* FNV-1a over the outputs: equal on every target when the library computes the same thing. */
static uint32_t fold(uint32_t h, const void *data, size_t n)
{
    const uint8_t *p = (const uint8_t *)data;
    while (n--) {
        h ^= *p++;
        h *= 16777619u;
    }
    return h;
}

static uint32_t fold_fap(uint32_t h, const pepfap_fap_frame_t *f)
{
    unsigned n;
    for (n = 0; n < PEPFAP_NUM_FAPS; n++) { /* value by value: independent of endianness */
        uint8_t b[4];
        uint32_t v = (uint32_t)f->value[n];
        b[0] = (uint8_t)v;
        b[1] = (uint8_t)(v >> 8);
        b[2] = (uint8_t)(v >> 16);
        b[3] = (uint8_t)(v >> 24);
        h = fold(h, b, 4);
    }
    return fold(h, f->mask, sizeof f->mask);
}

/* Static: the AVR stack is small and the probes paint it. */
static pepfap_pep_frame_t pep_in;
/* One frame for both: a sequence's FAP frame replaces the pep_to_fap() result only after that
 * was hashed (the 328P's 2 KB hold the encoder context beside it) */
static pepfap_fap_frame_t fap_from_pep;
#define fap_from_file fap_from_pep
static uint8_t stream_buf[BENCH_STREAM_BUF];


static void count_bits(bench_enc_id_t id, uint32_t *sum, uint32_t *max)
{
    uint32_t b = bench_enc_last_bits(id);
    sum[id] += b;
    if (b > max[id]) max[id] = b;
}

/* The union of the masks of every frame the encoder will see: it sizes the INTER workspace. */
static void union_mask(const bench_seq_t *seq, uint8_t mask[PEPFAP_MASK_BYTES])
{
    unsigned i, k;
    memset(mask, 0, PEPFAP_MASK_BYTES);
    for (i = 0; i < seq->count; i++) {
        if (BENCH_SEQ_HAS_FAP(seq)) {
            bench_seq_fap(seq, i, &fap_from_file);
        } else {
#if BENCH_HAVE_PEP_TO_FAP
            bench_seq_pep(seq, i, &pep_in);
            if (pep_to_fap(&pep_in, PEPFAP_DEFAULT_OPTIONS, &fap_from_file) < 0)
                continue;
#endif
        }
        for (k = 0; k < PEPFAP_MASK_BYTES; k++)
            mask[k] = (uint8_t)(mask[k] | fap_from_file.mask[k]);
    }
}

/* One ENCBITS line per encoder that ran: the bits per frame of the sequence, summed and at
 * worst, which the bench scripts turn into the bit-rate rows. */
static void print_encbits(const bench_seq_t *seq, int have_intra, int have_inter, const uint32_t *bits_sum,
                          const uint32_t *bits_max)
{
    unsigned i;
    for (i = 0; i < BENCH_NUM_ENC; i++) {
        if (!(i == BENCH_ENC_INTRA_ONLY ? have_intra : have_inter)) continue;
        bench_print("ENCBITS seq=");
        bench_print(seq->name);
        bench_print(i == BENCH_ENC_INTRA_ONLY ? " profile=INTRA_ONLY" : " profile=INTER");
        bench_print_u32("quant", 1);
        bench_print_u32("frames", seq->count);
        bench_print_u32("sum", bits_sum[i]);
        bench_print_u32("max", bits_max[i]);
        bench_print("\n");
    }
}

unsigned bench_run(const bench_seq_t *seq)
{
    unsigned i, failures = 0;
    uint32_t check_pep = 2166136261u, check_intra = 2166136261u, check_inter = 2166136261u;
    uint8_t mask[PEPFAP_MASK_BYTES];
    int have_intra, have_inter;
    uint32_t bits_sum[BENCH_NUM_ENC] = {0, 0}, bits_max[BENCH_NUM_ENC] = {0, 0};

    union_mask(seq, mask);
    have_intra = bench_enc_begin(BENCH_ENC_INTRA_ONLY, mask) == 0;
    have_inter = bench_enc_begin(BENCH_ENC_INTER, mask) == 0;
    for (i = 0; i < seq->count; i++) {
        const pepfap_fap_frame_t *to_encode = &fap_from_pep;
        size_t len = 0;
        int r;

        bench_probe_begin();
        bench_probe_end();
        bench_probe_commit(seq, BENCH_PROBE_EMPTY);

        memset(&fap_from_pep, 0, sizeof fap_from_pep);
        if (BENCH_SEQ_HAS_PEP(seq) && BENCH_HAVE_PEP_TO_FAP) {
            pepfap_err_t e;
            bench_seq_pep(seq, i, &pep_in);
            bench_probe_begin();
#if BENCH_HAVE_PEP_TO_FAP
            e = pep_to_fap(&pep_in, PEPFAP_DEFAULT_OPTIONS, &fap_from_pep);
#else
            e = PEPFAP_ERR_STATE;
#endif
            bench_probe_end();
            bench_probe_commit(seq, BENCH_PROBE_PEP);
            failures += e < 0;
            check_pep = fold_fap(check_pep, &fap_from_pep);
        }
        if (BENCH_SEQ_HAS_FAP(seq)) {
            bench_seq_fap(seq, i, &fap_from_file);
            to_encode = &fap_from_file;
        }

        if (have_intra) {
            bench_probe_begin();
            r = bench_enc_frame(BENCH_ENC_INTRA_ONLY, to_encode, stream_buf, sizeof stream_buf, &len);
            bench_probe_end();
            bench_probe_commit(seq, BENCH_PROBE_ENC_INTRA);
            failures += r < 0;
            count_bits(BENCH_ENC_INTRA_ONLY, bits_sum, bits_max);
            check_intra = fold(check_intra, stream_buf, len);
        }
        if (have_inter) {
            bench_probe_begin();
            r = bench_enc_frame(BENCH_ENC_INTER, to_encode, stream_buf, sizeof stream_buf, &len);
            bench_probe_end();
            bench_probe_commit(seq, bench_enc_last_was_intra(BENCH_ENC_INTER) ? BENCH_PROBE_ENC_INTER_I
                                                                              : BENCH_PROBE_ENC_INTER_P);
            failures += r < 0;
            count_bits(BENCH_ENC_INTER, bits_sum, bits_max);
            check_inter = fold(check_inter, stream_buf, len);
        }
    }
    bench_print("CHECK seq=");
    bench_print(seq->name);
    bench_print_u32("frames", seq->count);
    if (BENCH_SEQ_HAS_PEP(seq) && BENCH_HAVE_PEP_TO_FAP)
        bench_print_u32("pep", check_pep);
    if (have_intra) /* only what ran: the ATmega328P program runs no INTER stream */
        bench_print_u32("enc_intra", check_intra);
    if (have_inter)
        bench_print_u32("enc_inter", check_inter);
    bench_print_u32("failures", failures);
    bench_print("\n");
    print_encbits(seq, have_intra, have_inter, bits_sum, bits_max);
    return failures;
}
