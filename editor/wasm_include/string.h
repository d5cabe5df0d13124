/* SPDX-License-Identifier: Zlib */
/* The few <string.h> functions the library and the editor glue use, for the freestanding
 * WebAssembly build (clang ships no string.h for wasm32 without a libc). Defined in
 * editor/wasm_glue.c. */
#ifndef PEPFAP_EDITOR_WASM_STRING_H
#define PEPFAP_EDITOR_WASM_STRING_H

#include <stddef.h>

void *memset(void *dst, int c, size_t n);
void *memcpy(void *dst, const void *src, size_t n);
void *memmove(void *dst, const void *src, size_t n);
int memcmp(const void *a, const void *b, size_t n);
size_t strlen(const char *s);
int strcmp(const char *a, const char *b);
int strncmp(const char *a, const char *b, size_t n);

#endif
