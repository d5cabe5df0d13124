/*
 * Minimal harness for the vector programs tests/vec_*.c (make test-cross): each is one
 * self-contained C99 program (own main, no CMocka, only stdio) built with the library for the
 * host, i686 (32-bit) and s390x (big-endian) and run under qemu-user. Convention:
 *   - compare with VEC_EQ(got, want, "printf format", ...) (integers, compared as long long);
 *   - end main with `return vec_report();`: it prints "N passed, N failed" as the last line and
 *     returns non-zero if anything failed;
 *   - golden data lives in the program (no files), so it runs the same on every target.
 */
#ifndef PEPFAP_TESTS_VEC_H
#define PEPFAP_TESTS_VEC_H

#include <stdio.h>

static unsigned long vec_passed, vec_failed;

#define VEC_EQ(got, want, ...)                                                                    \
    do {                                                                                          \
        long long vec_g_ = (long long)(got), vec_w_ = (long long)(want);                          \
        if (vec_g_ == vec_w_) {                                                                   \
            vec_passed++;                                                                         \
        } else {                                                                                  \
            vec_failed++;                                                                         \
            printf("FAIL %s:%d: got %lld, want %lld: ", __FILE__, __LINE__, vec_g_, vec_w_);      \
            printf(__VA_ARGS__);                                                                  \
            printf("\n");                                                                         \
        }                                                                                         \
    } while (0)

static int vec_report(void)
{
    printf("%lu passed, %lu failed\n", vec_passed, vec_failed);
    return vec_failed ? 1 : 0;
}

#endif /* PEPFAP_TESTS_VEC_H */
