/* SPDX-License-Identifier: Zlib */
/*
 * pepfap — MPEG-4 FBA FAP bitstream encoder (predictive mode, arithmetic coded) and the
 * configuration shared with the streaming decoder (pepfap_fba_dec.h). Allocation-free: every
 * context is a caller-owned struct. Include pepfap.h, not this.
 *
 * The bytes on the wire, and every choice on the spec's open questions, are in SPEC.md.
 *
 * Use:
 *     pepfap_fba_config_t cfg;  pepfap_fba_enc_t enc;  uint8_t buf[PEPFAP_FBA_FRAME_BYTES_MAX];
 *     pepfap_fba_config_default(&cfg);  cfg.profile = PEPFAP_FBA_INTRA_ONLY;
 *     pepfap_fba_enc_init(&enc, &cfg, NULL, 0);
 *     for each frame: pepfap_fba_enc_frame(&enc, &frame, buf, sizeof buf, &len); send(buf, len);
 *     at the end:     pepfap_fba_enc_end(&enc, buf, sizeof buf, &len);   send(buf, len);
 *
 * Output: each call returns the complete bytes it produced. Without start codes frames are not
 * byte-aligned; the last, partial byte of a frame stays in the context and goes out with the
 * next call (pepfap_fba_enc_end() emits it). The object start code goes out with the first frame.
 *
 * Memory: the INTRA_ONLY profile needs nothing beyond the context (sizeof (pepfap_fba_enc_t)). The
 * INTER profile needs a caller-provided workspace of uint16_t words for the previous
 * reconstruction and the adaptive inter models: pepfap_fba_enc_work_words() says how many for a
 * mask. Each masked low-level FAP costs 2 * (inter range in levels) + 1 words (SPEC.md, "RAM").
 */
#ifndef PEPFAP_FBA_ENC_H
#define PEPFAP_FBA_ENC_H

#include "pepfap.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Encoder profiles. */
typedef enum {
    PEPFAP_FBA_INTRA_ONLY = 0, /* every frame intra: no model tables, no workspace (ATmega328P) */
    PEPFAP_FBA_INTER = 1       /* intra every intra_period frames, adaptive inter models between */
} pepfap_fba_profile_t;

/* Flags (encoder, and the decoder's expectations). */
#define PEPFAP_FBA_START_CODES 0x1u /* byte-aligned plane start code before every frame (default) */
#define PEPFAP_FBA_INTEGRITY 0x2u   /* CRC-16 per frame (SPEC.md); needs START_CODES; off for files */
#define PEPFAP_FBA_SC_INTRA 0x4u    /* with START_CODES: the plane start code only before intra frames
                                       (the only frames a receiver can resync at, SPEC.md 2.2); not
                                       with INTEGRITY */
#define PEPFAP_FBA_FREE_INTER 0x8u  /* INTER: inter values are bounded by the widest range (code 31)
                                       only, not by the intra range: intra tables may span the
                                       intra frame's values alone (host encoders, SPEC.md 4.3;
                                       decoders do not clamp inter reconstructions, SPEC.md 11.1) */

/* Range codes per FAP, as sent in the range tables of intra frames (spec 5.5): magnitude in units
 * of 60 quantised levels, 0..31. Index = FAP number - 1; entries 0 and 1 (FAP 1, 2) are unused. */
typedef struct {
    uint8_t intra_max[PEPFAP_NUM_FAPS];
    uint8_t intra_min[PEPFAP_NUM_FAPS]; /* magnitude of the (negative) minimum */
    uint8_t inter_max[PEPFAP_NUM_FAPS];
    uint8_t inter_min[PEPFAP_NUM_FAPS];
} pepfap_fba_ranges_t;

/* Intra range codes fitted to what pep_to_fap() can produce at this fap_quant (SPEC.md "Firmware
 * ranges"; src/fap_ranges.c, from the extremes tables/gen_tables.c derives from tables/): for each
 * FAP the smallest codes that hold every value pep_to_fap() can give it (0 / 0 for FAPs it never
 * sets, so only pep_to_fap() frames fit them); inter codes all inter_range (0 means 1). For
 * cfg.ranges. PEPFAP_CLAMPED: fap_quant 0, where the eyeball rotations exceed the widest code
 * (they get 31); PEPFAP_ERR_ARG: fap_quant > 31 or inter_range > 31; PEPFAP_ERR_NULL. */
PEPFAP_CHECK pepfap_err_t pepfap_fba_pep_ranges(unsigned fap_quant, unsigned inter_range,
                                                   pepfap_fba_ranges_t *out);

typedef struct {
    uint8_t profile;       /* pepfap_fba_profile_t */
    uint8_t fap_quant;     /* 0..31; 0 = lossless */
    uint8_t frame_rate;    /* frames per second, 1..255, sent in every intra frame */
    uint8_t flags;         /* PEPFAP_FBA_* */
    uint16_t intra_period; /* INTER profile: an intra frame every N frames; 0 = only when needed */
    /* INTER profile with built-in ranges: the inter range code v (1..31; 0 means 1) of every FAP,
     * +-60 v / s levels per frame. RAM grows with it (SPEC.md 5); a bigger v means fewer escapes
     * to intra on jumpy data. */
    uint8_t inter_range;
    /* 0: the range tables (cfg.ranges, or the INTER profile's inter tables) go in every intra
     * frame. N (1..255): in the first intra frame, then in the first intra frame once N frames have
     * passed since the last one that carried them (and after pepfap_fba_enc_request_intra());
     * other intra frames send none and decoders keep the last tables (SPEC.md 4.1). The
     * INTRA_ONLY profile never sends inter tables. */
    uint8_t table_period;
    /* (Before `ranges` to keep the struct small.) With `ranges`: the tables intra frames do NOT send (PEPFAP_FBA_KEEP_*), because the decoder
     * already holds exactly those codes for every masked FAP (from an earlier intra frame, or its
     * defaults for the intra tables). 0 (the default): all four are sent. Ignored without ranges.
     * The encoder codes with `ranges` either way: the caller keeps them equal to what is held. */
    uint8_t keep_tables;
    /* NULL: built-in ranges (SPEC.md 4.1): the decoder's default intra ranges, not sent; in the
     * INTER profile inter ranges of code inter_range, sent with the tables. Otherwise these
     * ranges, sent as tables (intra max/min; inter max/min in the INTER profile) in the intra
     * frames table_period says. pepfap_fba_pep_ranges() gives ranges fitted to pep_to_fap().
     * The table must outlive the encoder. */
    const pepfap_fba_ranges_t *ranges;
} pepfap_fba_config_t;

#define PEPFAP_FBA_KEEP_INTRA_MAX 0x1u
#define PEPFAP_FBA_KEEP_INTRA_MIN 0x2u
#define PEPFAP_FBA_KEEP_INTER_MAX 0x4u
#define PEPFAP_FBA_KEEP_INTER_MIN 0x8u
/* With ranges: the decoder holds the frame rate (an earlier intra frame sent it; streams read from
 * their start): intra frames send is_frame_rate 0 (13 bits less, SPEC.md 4.3). */
#define PEPFAP_FBA_KEEP_RATE 0x10u

/* profile INTER, fap_quant 1, 25 fps, start codes on, integrity off, intra every 25 frames,
 * built-in ranges with inter range code 1, range tables in every intra frame (table_period 0). */
void pepfap_fba_config_default(pepfap_fba_config_t *cfg);

/* The largest output of one pepfap_fba_enc_frame() call (all 68 FAPs, all four range tables,
 * start code, integrity field, the carried partial byte) and of pepfap_fba_enc_end() (which may
 * append one frame, see SPEC.md "false stuffing"). A buffer this large never gets
 * PEPFAP_ERR_BUF_SMALL; smaller ones work when the frame fits. */
#define PEPFAP_FBA_FRAME_BYTES_MAX 360u
#define PEPFAP_FBA_END_BYTES_MAX (PEPFAP_FBA_FRAME_BYTES_MAX + 6u)

/* What the last successful pepfap_fba_enc_frame() did (stats, tests, `pepfap info`-like tools). */
#define PEPFAP_FBA_EV_INTRA 0x01u       /* the frame was coded intra */
#define PEPFAP_FBA_EV_START_CODE 0x02u  /* preceded by a plane start code */
#define PEPFAP_FBA_EV_SC_OMITTED 0x04u  /* start code left out to avoid false stuffing (SPEC.md) */
#define PEPFAP_FBA_EV_FORCED_INTRA 0x08u /* intra because an inter difference left the inter range
                                            or to avoid false stuffing */
#define PEPFAP_FBA_EV_NUDGED 0x10u      /* one level moved by a step to avoid false stuffing */

/* Compile time: with PEPFAP_FBA_ENC_INTRA_ONLY defined to 1 the library is built for firmware
 * that only uses the INTRA_ONLY profile: the INTER profile's code (adaptive models, workspace,
 * inter symbols and their escapes) is left out and pepfap_fba_enc_init() refuses
 * PEPFAP_FBA_INTER with PEPFAP_ERR_ARG. The streams of the INTRA_ONLY profile are the same. */

/* One entry of the optional speed table (pepfap_fba_enc_set_table()); its contents are internal
 * to the encoder. */
typedef struct {
    uint16_t nsh; /* symbols of the intra range (bits 0..11), their normalising shift (12..15) */
    uint16_t inv; /* the arithmetic coder's reciprocal for that symbol count */
} pepfap_fba_enc_fap_t;

typedef struct {
    pepfap_fba_config_t cfg;
    uint16_t *work;        /* INTER: caller's workspace (reconstruction + models) */
    size_t work_words;
    uint32_t frames;       /* frames encoded so far */
    uint16_t since_intra;  /* frames since the last intra frame */
    uint8_t since_tables;  /* frames since the last frame with range tables (saturates) */
    uint16_t last_bits;    /* bits of the last frame, from its first preamble bit to its last bit */
    uint8_t last_events;   /* PEPFAP_FBA_EV_* of the last frame */
    uint8_t last_clamped;  /* values clamped in the last frame */
    uint8_t intra_mask[PEPFAP_MASK_BYTES]; /* mask of the current intra period */
    uint8_t tables_mask[PEPFAP_MASK_BYTES]; /* mask of the last frame with the range tables */
    uint8_t acc, nacc;     /* the partial byte not yet emitted */
    uint8_t watch;         /* false-stuffing look-ahead still open after the last frame */
    uint8_t state;         /* internal flags */
    pepfap_fba_enc_fap_t *table; /* pepfap_fba_enc_set_table(), NULL: none */
} pepfap_fba_enc_t;

/* Entries of the optional speed table: the 66 low-level FAPs, then the 7 viseme / expression
 * sub-values (4 bytes each, 292 bytes). */
#define PEPFAP_FBA_ENC_TABLE_ENTRIES 73u

/* Workspace (uint16_t words) the INTER profile needs for frames with this mask (NULL: every FAP
 * masked, the worst case). 0 for INTRA_ONLY. */
size_t pepfap_fba_enc_work_words(const pepfap_fba_config_t *cfg, const uint8_t *mask);

/* Checks cfg (PEPFAP_ERR_ARG: profile, fap_quant > 31, frame_rate 0, INTEGRITY without
 * START_CODES, unknown flags, a range code > 31) and starts a stream. work may be NULL for
 * INTRA_ONLY. */
PEPFAP_CHECK pepfap_err_t pepfap_fba_enc_init(pepfap_fba_enc_t *enc, const pepfap_fba_config_t *cfg,
                                              uint16_t *work, size_t work_words);

/* Encodes one frame into out[0..cap-1], *len = bytes produced.
 *  out == NULL: sizing mode, *len = the bytes this frame would produce; nothing changes.
 *  PEPFAP_OK / PEPFAP_CLAMPED (a value lay outside its coded range and was clamped; the output
 *  is valid). PEPFAP_ERR_BUF_SMALL: cap too small; nothing was written, nothing changed.
 *  Viseme/expression selects, blends and intensities outside their ranges are clamped as well.
 *  PEPFAP_ERR_BUF_SMALL: the INTER workspace is too small for this frame's mask (nothing written).
 *  PEPFAP_ERR_STATE: after pepfap_fba_enc_end(), or enc never initialised (zeroed memory).
 *  PEPFAP_ERR_VALUE: false stuffing or a start-code emulation could not be avoided (SPEC.md
 *  7, 7.1; not seen);
 *  the state is unchanged, but a buffer of PEPFAP_FBA_FRAME_BYTES_MAX or more may hold scratch,
 *  and so may the scratch half of the INTER workspace (rewritten before it is next read). */
PEPFAP_CHECK pepfap_err_t pepfap_fba_enc_frame(pepfap_fba_enc_t *enc, const pepfap_fap_frame_t *frame,
                                               uint8_t *out, size_t cap, size_t *len);

/* Optional, for speed (issue 11): a caller-owned table of PEPFAP_FBA_ENC_TABLE_ENTRIES entries
 * in which the encoder keeps what the configuration fixes for each FAP (its intra symbol range
 * and the arithmetic coder's reciprocal for it), derived here and by pepfap_fba_enc_set_ranges()
 * instead of in every frame; intra symbols then cost no division. The same bytes either way.
 * Call after pepfap_fba_enc_init() (which detaches any table); table NULL detaches it. The table
 * must outlive its use. PEPFAP_ERR_NULL: enc NULL; PEPFAP_ERR_ARG: entries too few. */
PEPFAP_CHECK pepfap_err_t pepfap_fba_enc_set_table(pepfap_fba_enc_t *enc, pepfap_fba_enc_fap_t *table,
                                                   size_t entries);

/* Makes the next frame intra (e.g. when a receiver asks to resync). */
void pepfap_fba_enc_request_intra(pepfap_fba_enc_t *enc);

/* New range tables from the next frame on, which is coded intra (host encoders that fit the
 * ranges to each intra period, SPEC.md 4.3). keep_tables as in pepfap_fba_config_t. The table
 * must outlive its use (until the next call or the end). PEPFAP_ERR_ARG: a code > 31 or unknown
 * keep bits; PEPFAP_ERR_NULL: enc or ranges NULL. The INTER workspace must be large enough for
 * the new inter ranges (pepfap_fba_enc_work_words() with a config holding them). */
PEPFAP_CHECK pepfap_err_t pepfap_fba_enc_set_ranges(pepfap_fba_enc_t *enc, const pepfap_fba_ranges_t *ranges,
                                                    uint8_t keep_tables);

/* Range fitting for one intra period (host encoders, two passes; SPEC.md 4.3): frames[0] coded
 * intra, frames[1..count-1] inter, every frame with the low-level FAPs of `mask` (the frames' own
 * masks are not read), fap_quant q. For each masked FAP 3..68, *out gets the smallest codes whose
 * intra range holds every reconstruction of the period and whose inter range holds every
 * difference between successive reconstructions (closed loop, exactly as the encoder codes them).
 * Entries of unmasked FAPs are 0. A value beyond the widest intra range (code 31: 1860 / s levels)
 * cannot be coded at this fap_quant; *clamped (may be NULL) counts them (the encoder clamps them).
 * last (may be NULL): the reconstruction of each masked FAP after the last frame, FAP units
 * (index = FAP number - 1; unmasked: untouched). */
PEPFAP_CHECK pepfap_err_t pepfap_fba_fit_ranges(const pepfap_fap_frame_t *frames, size_t count,
                                                const uint8_t *mask, unsigned fap_quant,
                                                pepfap_fba_ranges_t *out, uint32_t *clamped,
                                                int32_t *last);

/* Ends the stream: the pending bits, next_start_code stuffing and the end code (and the object
 * start code if no frame was sent). Same buffer rules as pepfap_fba_enc_frame(). */
PEPFAP_CHECK pepfap_err_t pepfap_fba_enc_end(pepfap_fba_enc_t *enc, uint8_t *out, size_t cap,
                                             size_t *len);

#ifdef __cplusplus
}
#endif

#endif /* PEPFAP_FBA_ENC_H */
