/* SPDX-License-Identifier: Zlib */
/*
 * The serial demo's port interface: what one target (POSIX host, ATmega328P, Cortex-M) provides
 * to the frame loop in demo.c, and the loop's entry point. Each port_*.c has main(), sets up its
 * UART and timer, fills a demo_port_t and calls demo_run().
 */
#ifndef SERIAL_DEMO_PORT_H
#define SERIAL_DEMO_PORT_H

#include <stddef.h>
#include <stdint.h>

#include "pepfap.h"

/* Bytes of the encoder output buffer: one frame. A target with little RAM can lower it (the
 * ATmega328P build uses 128: an intra frame of the 40 PEP-driven FAPs takes about 75 bytes with
 * its start code and integrity field). */
#ifndef DEMO_OUT_BYTES
#define DEMO_OUT_BYTES PEPFAP_FBA_END_BYTES_MAX
#endif

typedef struct {
    void *ctx;
    /* Sends len bytes (blocking until they are queued or sent). 0, or -1 to stop the demo. */
    int (*write)(void *ctx, const uint8_t *data, size_t len);
    /* Returns at the start of the next frame period (1 / fps after the previous one). */
    void (*wait_frame)(void *ctx);
    /* Optional (NULL): called after each write, with the FAP frame given to the encoder (NULL
     * for the end of the stream) and the bytes sent (the host uses it for --dump). */
    void (*sent)(void *ctx, const pepfap_fap_frame_t *frame, const uint8_t *data, size_t len);
} demo_port_t;

typedef struct {
    const char *script;           /* NULL: the built-in script (script.c) */
    uint32_t max_frames;          /* 0: until the script ends */
    uint8_t loop;                 /* 1: start the script again at its end (firmware forever) */
    pepfap_fba_config_t enc;      /* frame_rate paces the loop; enc.ranges is set by demo_run()
                                     when `fitted` is on */
    /* 1: intra ranges fitted to pep_to_fap() (pepfap_fba_pep_ranges() at enc.fap_quant, sent
     * as range tables every enc.table_period frames); 0: the encoder's built-in ranges. */
    uint8_t fitted;
    /* 1: symmetric mode: of a left/right FAP pair with equal sides only the left one is sent
     * (pepfap_fap_lr_drop_right()); the receiver's decoder fills in the right one (MPEG-4
     * left-right interpolation, SPEC.md "Symmetric mode"). Off for scripts that set the sides
     * separately, where it is of little use. */
    uint8_t symmetric;
    uint16_t *enc_work;           /* INTER profile workspace, NULL for INTRA_ONLY */
    size_t enc_work_words;
} demo_config_t;

/* Intra-only, start codes and integrity on, 25 fps, fap_quant 8, fitted ranges (tables every 50
 * frames, 2 s), symmetric mode, the built-in script once: about 287 bits per frame (SPEC.md
 * "Firmware ranges"). */
void demo_config_default(demo_config_t *cfg);

/* What went wrong, for a port to report. */
typedef struct {
    pepfap_err_t err;  /* PEPFAP_OK, or the error that stopped the loop */
    uint8_t where;     /* DEMO_AT_* */
    uint16_t line;     /* script line, for DEMO_AT_SCRIPT */
    uint32_t frames;   /* frames sent */
    uint32_t bytes;    /* bytes sent */
} demo_result_t;

#define DEMO_AT_NONE 0
#define DEMO_AT_SCRIPT 1
#define DEMO_AT_PEP 2
#define DEMO_AT_ENCODER 3
#define DEMO_AT_PORT 4

/* The frame loop: script -> PEP frame -> pep_to_fap() -> encoder -> port. Ends the stream with
 * the end code. Returns PEPFAP_OK or the error that stopped it (details in *result). */
pepfap_err_t demo_run(const demo_config_t *cfg, const demo_port_t *port, demo_result_t *result);

#endif /* SERIAL_DEMO_PORT_H */
