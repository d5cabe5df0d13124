/* SPDX-License-Identifier: Zlib */
/*
 * pepfap_port.h: everything a target changes, in one place (hand-written; the table generator
 * emits data only and includes this file). The rest of the library is portable C99.
 *
 * Public (include/, not src/) because user code needs it too: a servo map's channel table is
 * declared by the application PEPFAP_SERVO_FLASH (= PEPFAP_FLASH, pepfap_servo.h) and read by the
 * library with PEPFAP_RD_OBJ, so both sides must see the same port; likewise the demo's script
 * in flash. The library's own code includes it through src/pepfap_tables.h.
 *
 * What a target provides:
 *   PEPFAP_FLASH           placement of const tables (and of a servo map's channels, see
 *                          PEPFAP_SERVO_FLASH in pepfap_servo.h) in flash
 *   PEPFAP_RD_U8/U16/U32   read an object placed PEPFAP_FLASH (argument: its address)
 *   PEPFAP_RD_OBJ(d, s)    copy the object *s placed PEPFAP_FLASH to *d in RAM (a struct)
 *   PEPFAP_FLASH_STR(s)    a string literal in flash, read with PEPFAP_RD_U8
 *   PEPFAP_CONST_IN_RAM    1 where const data outside PEPFAP_FLASH is copied to RAM at start-up
 *                          (AVR): the library then leaves out pointers to string literals
 *   PEPFAP_NOINLINE, PEPFAP_ALWAYS_INLINE   function attributes (empty / plain inline elsewhere)
 *
 * Built in: AVR (avr-gcc: PROGMEM, pgm_read_*, memcpy_P) and everything with one address space
 * (Cortex-M, RISC-V, x86, s390x, wasm: const data is in flash or memory already, read directly).
 *
 * A new MCU family with a separate flash address space: write a header that defines PEPFAP_FLASH,
 * the PEPFAP_RD_* readers (and whatever else differs), and compile the library
 * AND the code that declares servo maps with -DPEPFAP_PORT_CONFIG='"my_port.h"' (littlefs's
 * LFS_CONFIG model). What it leaves undefined gets the defaults below; a PEPFAP_FLASH without its
 * readers is an error (tables in a special section read as plain memory would be garbage).
 */
#ifndef PEPFAP_PORT_H
#define PEPFAP_PORT_H

#include <stdint.h>

#ifdef PEPFAP_PORT_CONFIG
#include PEPFAP_PORT_CONFIG
#endif

#if defined(PEPFAP_FLASH) && !(defined(PEPFAP_RD_U8) && defined(PEPFAP_RD_U16) && defined(PEPFAP_RD_U32) && \
                               defined(PEPFAP_RD_OBJ))
#error "PEPFAP_PORT_CONFIG defines PEPFAP_FLASH: it must define PEPFAP_RD_U8/U16/U32 and PEPFAP_RD_OBJ too"
#endif

#if !defined(PEPFAP_FLASH) && defined(__AVR__)
/* AVR: const data is copied to RAM at start-up unless it is PROGMEM; PROGMEM is read with
 * pgm_read_* (LPM) and memcpy_P. */
#include <avr/pgmspace.h>
#define PEPFAP_FLASH PROGMEM
#define PEPFAP_RD_U8(p) ((uint8_t)pgm_read_byte(p))
#define PEPFAP_RD_U16(p) ((uint16_t)pgm_read_word(p))
#define PEPFAP_RD_U32(p) ((uint32_t)pgm_read_dword(p))
#define PEPFAP_RD_OBJ(dst, src) memcpy_P((dst), (src), sizeof *(dst))
#ifndef PEPFAP_FLASH_STR
#define PEPFAP_FLASH_STR(s) PSTR(s)
#endif
#ifndef PEPFAP_CONST_IN_RAM
#define PEPFAP_CONST_IN_RAM 1
#endif
#endif

#if !defined(PEPFAP_FLASH)
/* One address space: const data is in flash (or memory) already and is read directly. */
#define PEPFAP_FLASH
#define PEPFAP_RD_U8(p) (*(const uint8_t *)(p))
#define PEPFAP_RD_U16(p) (*(const uint16_t *)(p))
#define PEPFAP_RD_U32(p) (*(const uint32_t *)(p))
#define PEPFAP_RD_OBJ(dst, src) (*(dst) = *(src))
#endif

#ifndef PEPFAP_FLASH_STR
#define PEPFAP_FLASH_STR(s) (s)
#endif
#ifndef PEPFAP_CONST_IN_RAM
#define PEPFAP_CONST_IN_RAM 0
#endif

#ifndef PEPFAP_NOINLINE
#if defined(__GNUC__)
#define PEPFAP_NOINLINE __attribute__((noinline))
#else
#define PEPFAP_NOINLINE
#endif
#endif
#ifndef PEPFAP_ALWAYS_INLINE
#if defined(__GNUC__)
#define PEPFAP_ALWAYS_INLINE static inline __attribute__((always_inline))
#else
#define PEPFAP_ALWAYS_INLINE static inline
#endif
#endif

/* A two's-complement bit pattern back to its value without an implementation-defined
 * conversion (the library's one spelling of it). */
static inline int16_t pepfap_i16_from_u16(uint16_t u)
{
    return u < 0x8000u ? (int16_t)u : (int16_t)(-(int16_t)(0xFFFFu - u) - 1);
}
static inline int32_t pepfap_i32_from_u32(uint32_t u)
{
    return u < 0x80000000u ? (int32_t)u : -(int32_t)(0xFFFFFFFFu - u) - 1;
}

/* Signed reads of PEPFAP_FLASH objects. */
static inline int16_t pepfap_rd_i16(const int16_t *p) { return pepfap_i16_from_u16(PEPFAP_RD_U16(p)); }
static inline int32_t pepfap_rd_i32(const int32_t *p) { return pepfap_i32_from_u32(PEPFAP_RD_U32(p)); }

#endif /* PEPFAP_PORT_H */
