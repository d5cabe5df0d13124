/* SPDX-License-Identifier: Zlib */
/*
 * pepfap benchmarks: the frame path measured the same way on every target.
 *
 * One loop (bench_run.c) walks a sequence of frames and, for every frame, brackets each measured
 * call with bench_probe_begin() / bench_probe_end(). What a probe counts belongs to the target:
 *   AVR   Timer1 cycles (prescaler 1) under simavr, plus stack painting  -> bench/avr/target.c
 *   ARM   instructions, counted outside the program from qemu's TB trace -> bench/arm/target.c
 *   host  instructions under callgrind (client requests)                  -> bench/host/target.c
 * The EMPTY probe brackets nothing; its count is the probe overhead that the reports subtract.
 *
 * Bench code is not library code: it may keep static state. It still builds with the library's
 * warning flags on every target.
 */
#ifndef PEPFAP_BENCH_H
#define PEPFAP_BENCH_H

#include <stddef.h>
#include <stdint.h>

#include "pepfap.h"

/* What a probe brackets. Names (bench_probe_name) appear in every result line. */
typedef enum {
    BENCH_PROBE_EMPTY = 0,    /* nothing: the probe overhead */
    BENCH_PROBE_PEP,          /* pep_to_fap() with PEPFAP_DEFAULT_OPTIONS */
    BENCH_PROBE_ENC_INTRA,    /* one frame, profile INTRA_ONLY (every frame intra) */
    BENCH_PROBE_ENC_INTER_I,  /* one intra frame of the INTER profile stream */
    BENCH_PROBE_ENC_INTER_P,  /* one inter frame of the INTER profile stream */
    BENCH_NUM_PROBES
} bench_probe_t;

const char *bench_probe_name(bench_probe_t probe);

/* Tables of frames live in flash: PROGMEM on AVR (read with bench_flash_read). */
#ifdef __AVR__
#include <avr/pgmspace.h>
#define BENCH_FLASH PROGMEM
#else
#define BENCH_FLASH
#endif

/* ---- sequences (generated at build time by bench/gen_seq.c into build/bench/seq_NAME.c) ---- */

/* One FAP frame in flash: the mask, FAP 1/2, and an offset into the sequence's value array that
 * holds the flagged low-level FAPs in FAP order. */
typedef struct {
    uint8_t mask[PEPFAP_MASK_BYTES];
    uint8_t viseme[4];     /* select1, select2, blend, def */
    uint8_t expression[6]; /* select1, intensity1, select2, intensity2, init_face, def */
    uint16_t first;        /* index of this frame's first value in values[] */
} bench_fap_rec_t;

typedef struct {
    const char *name;                 /* "emot", "demo" */
    uint16_t count;                   /* frames */
    const pepfap_q14_t (*pep)[PEPFAP_NUM_PEPS]; /* PEP frames (both sides equal), or NULL */
    const bench_fap_rec_t *fap;       /* FAP frames from a file, or NULL (then pep_to_fap's) */
    const int16_t *values;            /* FAP values of fap[] */
    /* Generated sequences (bench/slow.h): frame i computed on the target instead of read from a
     * table; NULL for table sequences. gen_pep fills the 12 PEPs (both sides equal). */
    void (*gen_pep)(unsigned i, pepfap_q14_t out[PEPFAP_NUM_PEPS]);
    void (*gen_fap)(unsigned i, pepfap_fap_frame_t *out);
} bench_seq_t;

/* Which frames a sequence has. */
#define BENCH_SEQ_HAS_PEP(s) ((s)->pep != NULL || (s)->gen_pep != NULL)
#define BENCH_SEQ_HAS_FAP(s) ((s)->fap != NULL || (s)->gen_fap != NULL)

/* The sequences linked into this program, NULL-terminated (generated). */
extern const bench_seq_t *const bench_sequences[];

/* Copies n bytes from a table in flash (PROGMEM on AVR; plain memory elsewhere). */
void bench_flash_read(void *dst, const void *flash_src, size_t n);
/* Frame i of seq into caller structs (outside any probe). */
void bench_seq_pep(const bench_seq_t *seq, unsigned i, pepfap_pep_frame_t *out);
void bench_seq_fap(const bench_seq_t *seq, unsigned i, pepfap_fap_frame_t *out);

/* The stack pointer of the code that makes the measured call, taken in that code (not inside the
 * probe function, whose own frame lies lower): the painted stack depth is measured from it. */
#if defined(__AVR__)
#include <avr/io.h>
#define BENCH_SP() ((uintptr_t)SP)
#elif defined(__arm__)
static inline uintptr_t bench_sp(void)
{
    uintptr_t sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    return sp;
}
#define BENCH_SP() bench_sp()
#else
#define BENCH_SP() ((uintptr_t)0)
#endif

/* ---- target hooks --------------------------------------------------------------------------- */
/* begin ... end bracket one call; commit then files the count under seq/probe (the probe can be
 * chosen after the call, e.g. by whether the encoder coded the frame intra). */
#define bench_probe_begin() bench_probe_begin_at(BENCH_SP())
void bench_probe_begin_at(uintptr_t caller_sp);
void bench_probe_end(void);
void bench_probe_commit(const bench_seq_t *seq, bench_probe_t probe);
/* A line of text to the target's console (UART0 / semihosting / stdout). */
void bench_print(const char *text);
void bench_print_u32(const char *key, uint32_t value); /* " key=value" without newline */

/* ---- the loop ------------------------------------------------------------------------------- */
/* Runs every probe over every frame of seq; prints a CHECK line (checksum of every output, so
 * that the targets can be compared) and returns the number of failed calls. */
unsigned bench_run(const bench_seq_t *seq);

#endif
