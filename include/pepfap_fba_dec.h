/* SPDX-License-Identifier: Zlib */
/*
 * pepfap — streaming MPEG-4 FBA FAP decoder, allocation-free. Include pepfap.h, not this.
 *
 * Decodes the FAP predictive syntax of ref/spec/mpeg4-fap-coding.md section 5 (and SPEC.md):
 * object start codes (0x1BA and the old 0x101), optional plane start codes (0x1BB, old 0x103),
 * intra and inter frames, range tables, FAP 1 / FAP 2 segments, the low-level segment, the end
 * code 0x1B1. Where implementations disagree it follows the reference decoder (spec section 14).
 *
 * Use (heatshrink style): feed bytes as they arrive, in pieces of any size; poll for frames.
 *
 *     pepfap_fba_dec_init(&dec, &cfg);
 *     for each piece of input:
 *         size_t off = 0;
 *         while (off < len) {
 *             size_t used;
 *             pepfap_fba_dec_feed(&dec, data + off, len - off, &used);
 *             off += used;
 *             while ((r = pepfap_fba_dec_poll(&dec, &frame, &info)) != PEPFAP_NEED_INPUT)
 *                 if (r == PEPFAP_FRAME) use(&frame); else if (r < 0) count_error(r);
 *         }
 *     pepfap_fba_dec_finish(&dec);   then poll until PEPFAP_END comes twice in a row (one END
 *                                     per end code still buffered, e.g. of concatenated streams,
 *                                     then END again and again once every byte is used)
 *
 * poll() results:
 *   PEPFAP_FRAME       a complete frame was written to *frame (and *info).
 *   PEPFAP_NEED_INPUT  nothing more can be decoded from the bytes fed so far.
 *   PEPFAP_END         the end code 0x1B1 was read (once per end code; the decoder then looks for
 *                      a new object or plane start code, so a restarted sender is picked up), or,
 *                      after finish(), every byte has been used.
 *   < 0                a frame was dropped for that reason (never emitted); the decoder has already
 *                      moved on: it skips to the next plane (or object) start code followed by an
 *                      intra frame. Call poll() again.
 *
 * A frame is emitted once every bit the reference decoder reads for it has arrived: the frame and
 * the 14 bits of arithmetic look-ahead after its last segment (part of the next frame, a start
 * code or the end code), or at finish().
 *
 * Output frames: masked FAPs hold the decoded values; unmasked FAPs hold their previous values
 * (as the reference decoder: "not coded, keep the previous reconstruction"; 0 before any frame
 * masked them). The mask says which FAPs this frame coded. FAP 1 / FAP 2 likewise.
 *
 * Values (issue 10): as the reference decoder, intra value = dequant(level), inter value =
 * previous + dequant(level), never clamped (a stream may send intra tables that span only its
 * intra frame's values, and negative values of unidirectional FAPs). A frame whose values no
 * legal stream can carry (|value| > 1860 x QP of the FAP: the widest range the syntax declares;
 * a spliced or damaged stream) is dropped with PEPFAP_ERR_VALUE, never emitted clamped; so is a
 * frame that does not end where the framing says (non-stuffing bits before the next start code,
 * or a start code inside it: PEPFAP_ERR_TRUNCATED), so a misread frame's values are not held.
 * Viseme blend and expression intensities are clamped to 0..63 in the output, selects to
 * 0..14 / 0..6 (stats.clamped counts frames where a sub-value was clamped).
 *
 * Errors: PEPFAP_ERR_MARKER / _SYNTAX / _STUFFING / _SYMBOL / _UNSUPPORTED (coding_type 1 = DCT,
 * or BAP data) / _NO_INTRA / _INTEGRITY / _OVERFLOW / _BUF_SMALL (model memory) as documented in
 * pepfap.h. PEPFAP_ERR_TRUNCATED: the input ended inside the frame (after finish()), or a fixed
 * field of the frame ran into the next start code (the frame was cut short by it), or the bits
 * before a start code or end code are not next_start_code stuffing: a frame there that no
 * decoder of the standard sees (SPEC.md 2.4), counted as dropped, never discarded silently. A stuffing
 * error keeps its name even there: the reference decoder's false stuffing in the look-ahead
 * (spec 14.6), which this decoder reproduces, is the same bit pattern. The arithmetic decoder of
 * spec 6.5 maps every code value to a symbol of the model, so PEPFAP_ERR_SYMBOL is a guard that a
 * valid model never trips. To give the same results however the input is cut, an error may be
 * reported only once the 4 bytes after the failing bit have arrived.
 *
 * Memory: everything lives in the caller's pepfap_fba_dec_t (929 bytes on AVR, 948 on Cortex-M0+,
 * 976 on x86-64: `make size-fbadec`; the receiver configuration below: 554 / 572 / 600) plus the input buffer the caller hands to init() (cfg.buf) and, for
 * inter streams, the model memory (cfg.model_mem). The buffer must hold one whole frame plus 8
 * bytes (the previous frame's last byte, stuffing, start code, look-ahead); a longer frame is
 * dropped with PEPFAP_ERR_OVERFLOW. With PEPFAP_FBADEC_INTEGRITY the frame's own bytes (its start
 * code through its CRC) are enough: its look-ahead lies in its stuffing and CRC, and nothing
 * after it is needed (the 328P receiver, examples/receiver, runs on that). Frames of the 40 PEP-driven FAPs take about 70 bytes intra,
 * 10-40 bytes inter; PEPFAP_FBA_FRAME_BYTES_MAX + 8 bytes hold anything pepfap's encoder writes.
 * The input is decoded in one pass: a frame that is not complete yet is continued where it
 * stopped inside its low-level segment (the header, at most a few hundred bits, is re-read).
 */
#ifndef PEPFAP_FBA_DEC_H
#define PEPFAP_FBA_DEC_H

#include "pepfap.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Decoder flags (pepfap_fba_dec_config_t.flags). */
/* Every frame carries the integrity field of SPEC.md section 6 (the encoder's
 * PEPFAP_FBA_INTEGRITY, same value): a missing start code, bad stuffing or a CRC mismatch drops
 * the frame (PEPFAP_ERR_INTEGRITY) and the decoder waits for the next intra frame. */
#define PEPFAP_FBADEC_INTEGRITY PEPFAP_FBA_INTEGRITY
/* Switches off the MPEG-4 left-right interpolation, which is on by default: after every frame, a
 * left/right FAP pair with only one side masked gets the other side at the same value, masked
 * (pepfap_fap_interpolate_lr(), as the reference decoder's interpolateLR; SPEC.md 11.1). The
 * filled values are held like decoded ones. */
#define PEPFAP_FBADEC_NO_LR 0x04u

#define PEPFAP_FBADEC_MIN_BUF 16u /* smallest accepted input buffer */

/* Words of model memory that hold the inter models of every FAP at the widest ranges a stream
 * can declare (66 x 3721 + 7 viseme/expression tables): enough for any foreign stream. */
#define PEPFAP_FBADEC_MODEL_WORDS_MAX (66ul * 3721ul + 29ul + 29ul + 127ul + 13ul + 127ul + 13ul + 127ul)

typedef struct {
    uint8_t *buf;         /* input buffer, owned by the caller, alive as long as the decoder */
    uint16_t buf_size;    /* >= PEPFAP_FBADEC_MIN_BUF */
    uint8_t flags;        /* PEPFAP_FBADEC_* */
    /* Memory of the adaptive inter models (spec 7), owned by the caller; NULL/0 for an
     * intra-only receiver. At each intra frame one table of n words is laid out per coded
     * parameter, n = the number of inter symbols (2 * inter range + 1, in levels). When the
     * tables of an intra frame do not fit, its inter frames are dropped with
     * PEPFAP_ERR_BUF_SMALL until the next intra frame. */
    uint16_t *model_mem;
    uint32_t model_words;
} pepfap_fba_dec_config_t;

/* What the decoder knows about one emitted frame. */
typedef struct {
    uint32_t time_ms;     /* presentation time: from the time code, else advanced by
                             (skip + 1) frame periods per frame; 0 at the first frame */
    uint32_t fps_milli;   /* frame rate in 1/1000 frames per second (frame_rate + seconds/16,
                             x 1000/1001 with frequency_offset); 30000 until a rate was sent */
    uint32_t bits;        /* bits of the frame, its plane start code and stuffing included */
    uint32_t number;      /* frame index counted from the stream start, skipped frames included */
    uint16_t skipped;     /* number_of_frames_to_skip of this frame (saturates at 65535) */
    uint8_t is_intra;
    uint8_t fap_quant;    /* 0..31, of the last intra frame */
    uint8_t start_code;   /* 1: a plane start code preceded the frame */
    uint8_t gender;       /* suggested_gender of the last intra frame */
} pepfap_fba_dec_info_t;

typedef struct {
    uint32_t bytes_in;      /* bytes fed */
    uint32_t frames;        /* frames emitted */
    uint32_t intra_frames;  /* of which intra */
    uint32_t errors;        /* frames dropped (each one poll() result < 0) */
    uint32_t resyncs;       /* times decoding resumed at an intra frame after an error */
    uint32_t bytes_skipped; /* bytes thrown away while looking for a start code */
    uint32_t clamped;       /* reconstructed values clamped into their range */
    uint32_t end_codes;     /* end codes seen */
    int16_t last_error;     /* the last error (pepfap_err_t), 0 if none */
} pepfap_fba_dec_stats_t;

/* Internal sizes (exposed only so that the context can be a plain struct). */
#define PEPFAP_FBADEC_NUM_LL 66 /* low-level FAPs 3..68 */
#define PEPFAP_FBADEC_NUM_HL 7  /* viseme/expression sub-values */
#define PEPFAP_FBADEC_RANGE_BYTES 5 /* per low-level FAP: 4 range entries of 10 bits */

/* The frame being decoded: its header fields, where its range tables lie, the symbols of FAP 1
 * / FAP 2 (their models are updated when the frame is accepted; those of FAPs 3..68 as each
 * symbol completes, since a resumed attempt never decodes a completed symbol again) and the
 * point inside the low-level segment where the last attempt ran out of input, so that the next
 * attempt continues there instead of starting over. */
typedef struct {
    uint32_t time_code_ms;
    uint16_t skip;        /* saturates at 65535 */
    uint16_t rate16;
    uint8_t is_intra, start_code, has_time_code, has_rate, rate_offset, clamped;
    uint8_t sym[PEPFAP_FBADEC_NUM_HL]; /* symbols of the sub-values (at most 126) */
    uint16_t table_at[4]; /* intra frames: bit offset from frame_start of the range tables
                             (intra max, intra min, inter max, inter min), 0 = not sent */
    uint8_t resumable;    /* 1: the fields below hold a resume point */
    uint8_t next_idx;     /* array index of the next low-level FAP to decode */
    uint8_t next_coded;   /* coded low-level FAPs before next_idx */
    uint8_t next_kept;    /* kept coded low-level FAPs before next_idx */
    uint8_t zero_run;
    uint32_t frame_start; /* bit position (in the input buffer) of the frame's first bit */
    uint32_t pos;         /* bit position of the reader at the resume point */
    uint32_t low, high, code; /* arithmetic decoder registers there */
    uint32_t model_off;   /* inter frames: offset in model_mem of the next coded parameter's table
                             (the tables lie in parameter order, see bind_models()) */
} pepfap_fba_dec_partial_t;

/* What both configurations share (SPEC.md section 5). Treat the members as private. */
typedef struct {
    pepfap_fba_dec_config_t cfg;
    pepfap_fap_frame_t *recon; /* the reconstruction: the full decoder's own, or the receiver's
                                  output frame; values of kept FAPs only */
    int16_t *level;       /* levels of the frame being decoded, one per kept FAP 3..68 */
    uint16_t fill;        /* bytes in cfg.buf */
    uint32_t pos;         /* bit position in cfg.buf of the next unparsed bit */
    uint8_t state;        /* internal: hunting, synced, ... */
    uint8_t finished;     /* finish() was called */
    uint8_t have_intra;   /* intra state valid: inter frames can be decoded */
    uint8_t fap_quant;
    uint8_t gender;
    uint8_t group_mask[PEPFAP_MASK_BYTES]; /* FAPs coded since the last intra frame */
    uint8_t keep[PEPFAP_MASK_BYTES];       /* FAPs whose values are kept and output */
    uint8_t pending_resync; /* an error happened: the next intra frame counts as a resync */
    uint8_t have_rate;
    uint8_t rate_offset;  /* frequency_offset */
    uint16_t rate16;      /* frame rate in 1/16 fps */
    uint16_t time_rem;    /* remainder of the presentation time, units of 1/(rate16) ms */
    uint32_t time_ms;     /* presentation time */
    uint32_t number;
    uint8_t after_plane_code; /* the hunt stopped right after a plane start code */
    uint8_t emitted_any;
    uint8_t models_bound; /* the inter models of this intra period are laid out */
    uint8_t models_ok;    /* they fit in cfg.model_mem */
    uint8_t rg_pend1;     /* 0x80 | fap_quant: the inter entries are the defaults at that
                             fap_quant, not written yet (fba_dec.c, rg_unpend()) */
    /* Range entries of FAPs 3..68 as the last accepted intra frame left them (intra max, intra
     * min, inter max, inter min): 5-bit code and the 5-bit fap_quant it was read with, packed.
     * An intra frame reads its own tables from its header in the input buffer and commits them
     * when it is accepted, so a dropped frame leaves nothing behind. */
    uint8_t range[PEPFAP_FBADEC_NUM_LL][PEPFAP_FBADEC_RANGE_BYTES];
    pepfap_viseme_t vis, wvis;         /* FAP 1 held / being decoded (blend up to 75) */
    pepfap_expression_t expr, wexpr;   /* FAP 2 likewise (intensities up to 75) */
    pepfap_fba_dec_partial_t part;
    pepfap_fba_dec_stats_t stats;
} pepfap_fba_dec_core_t;

/* The full decoder context: every FAP kept. */
typedef struct {
    pepfap_fba_dec_core_t core;
    int16_t level[PEPFAP_FBADEC_NUM_LL];
    pepfap_fap_frame_t recon; /* last accepted reconstruction */
} pepfap_fba_dec_t;

/* ---- receiver configuration (issue 11: an ATmega328P servo puppet) --------------------------
 * A decoder that keeps the values of chosen FAPs only (the ones a servo map reads) and writes
 * them into one output frame of the caller's, which is at the same time the reconstruction it
 * holds: no second frame, no copy. Every coded FAP is still decoded (its symbol must be read),
 * and its range is kept (every coded FAP needs one), but the values of FAPs outside `keep` are
 * thrown away: in the output they are 0 and unmasked. For the kept FAPs every emitted frame is
 * the full decoder's frame, value for value and mask bit for mask bit (FAP 1 / FAP 2 are kept
 * if their bits are set in `keep`). Same stream syntax, buffer rules, results and statistics,
 * with one difference: an inter value no legal stream carries (PEPFAP_ERR_VALUE) is seen only in
 * a kept FAP (the others have no value), so on a spliced or damaged inter stream the receiver may
 * emit a frame the full decoder drops.
 * Context: sizeof(pepfap_fba_rx_t) = 554 bytes on AVR (`make size-fbadec`), plus cfg.buf and
 * the output frame (291 bytes on AVR) that the caller needs anyway; see SPEC.md section 5.
 *
 *     static pepfap_fba_rx_t rx;  static pepfap_fap_frame_t face;  static uint8_t buf[96];
 *     pepfap_fba_dec_config_t cfg = {buf, sizeof buf, PEPFAP_FBADEC_INTEGRITY, NULL, 0};
 *     pepfap_fba_rx_init(&rx, &cfg, keep, &face);
 *     ... pepfap_fba_rx_feed(&rx, bytes, n, &used);
 *     while ((r = pepfap_fba_rx_poll(&rx, NULL)) != PEPFAP_NEED_INPUT)
 *         if (r == PEPFAP_FRAME) pepfap_servo_update(&servo, &face);
 */
#define PEPFAP_FBADEC_RX_KEEP_MAX 24 /* kept low-level FAPs (3..68) at most */

typedef struct {
    pepfap_fba_dec_core_t core;
    int16_t level[PEPFAP_FBADEC_RX_KEEP_MAX];
} pepfap_fba_rx_t;

/* cfg as for pepfap_fba_dec_init(); keep: 9-byte FAP mask (bit ((n-1) & 7) of keep[(n-1) >> 3]
 * = FAP n), at most PEPFAP_FBADEC_RX_KEEP_MAX of FAPs 3..68; out: the caller's frame, cleared
 * here, owned by the decoder from now on: read it after PEPFAP_FRAME, never write it.
 * PEPFAP_ERR_NULL, PEPFAP_ERR_BUF_SMALL (buf_size < PEPFAP_FBADEC_MIN_BUF), PEPFAP_ERR_ARG
 * (unknown flags, too many FAPs kept). */
PEPFAP_CHECK pepfap_err_t pepfap_fba_rx_init(pepfap_fba_rx_t *rx, const pepfap_fba_dec_config_t *cfg,
                                             const uint8_t keep[PEPFAP_MASK_BYTES], pepfap_fap_frame_t *out);
PEPFAP_CHECK pepfap_err_t pepfap_fba_rx_feed(pepfap_fba_rx_t *rx, const uint8_t *data, size_t len,
                                             size_t *consumed);
/* As pepfap_fba_dec_poll(); PEPFAP_FRAME: the frame is in *out (of init). info may be NULL. */
PEPFAP_CHECK pepfap_err_t pepfap_fba_rx_poll(pepfap_fba_rx_t *rx, pepfap_fba_dec_info_t *info);
pepfap_err_t pepfap_fba_rx_finish(pepfap_fba_rx_t *rx);
const pepfap_fba_dec_stats_t *pepfap_fba_rx_stats(const pepfap_fba_rx_t *rx);

/* Resets the decoder; it first looks for an object start code (or a plane start code followed
 * by an intra frame). PEPFAP_ERR_NULL, PEPFAP_ERR_BUF_SMALL (buf_size < PEPFAP_FBADEC_MIN_BUF),
 * PEPFAP_ERR_ARG (unknown flags). */
PEPFAP_CHECK pepfap_err_t pepfap_fba_dec_init(pepfap_fba_dec_t *dec, const pepfap_fba_dec_config_t *cfg);

/* Copies up to len bytes into the input buffer; *consumed says how many (0 when the buffer is
 * full: poll first). PEPFAP_OK, PEPFAP_ERR_NULL, PEPFAP_ERR_STATE (after finish(), or dec never
 * initialised: zeroed memory; poll returns it too). */
PEPFAP_CHECK pepfap_err_t pepfap_fba_dec_feed(pepfap_fba_dec_t *dec, const uint8_t *data, size_t len,
                                              size_t *consumed);

/* Decodes the next frame (see the results above). info may be NULL. */
PEPFAP_CHECK pepfap_err_t pepfap_fba_dec_poll(pepfap_fba_dec_t *dec, pepfap_fap_frame_t *frame,
                                              pepfap_fba_dec_info_t *info);

/* No more input will come: the last frame may use the end of the data as its end. */
pepfap_err_t pepfap_fba_dec_finish(pepfap_fba_dec_t *dec);

/* Counters since init(). */
const pepfap_fba_dec_stats_t *pepfap_fba_dec_stats(const pepfap_fba_dec_t *dec);

#ifdef __cplusplus
}
#endif

#endif /* PEPFAP_FBA_DEC_H */
