/* SPDX-License-Identifier: Zlib */
/* The host speech code without espeak-ng (tools/pepfap/speech.c): espeak-ng phoneme mnemonics to
 * MPEG-4 visemes as the standard's table says (ISO/IEC 14496-2 Annex C: 1 p b m, 2 f v, 3 T D,
 * 4 t d, 5 k g, 6 tS dZ S, 7 s z, 8 n l, 9 r, 10 A:, 11 e, 12 I, 13 Q, 14 U), and the viseme
 * track placed on frames: a bilabial shorter than a frame keeps a frame of its own, two sounds in
 * one frame give it to the later one, the track ends at rest at the pause. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>

#include "speech.h"

static void visemes_of_the_standard(void **state)
{
    static const struct {
        const char *ph;
        unsigned v;
    } t[] = {{"p", 1},  {"b", 1},  {"m", 1},  {"f", 2},  {"v", 2},  {"T", 3},  {"D", 3},  {"t", 4},
             {"d", 4},  {"k", 5},  {"g", 5},  {"tS", 6}, {"dZ", 6}, {"S", 6},  {"s", 7},  {"z", 7},
             {"n", 8},  {"l", 8},  {"r", 9},  {"A:", 10}, {"a", 10}, {"e", 11}, {"I", 12}, {"0", 13},
             {"U", 14}, {"u:", 14}, {"i:", 12}, {"_", 0},  {"_:", 0}, {"", 0}};
    size_t k;
    (void)state;
    for (k = 0; k < sizeof t / sizeof t[0]; k++)
        if (speech_viseme(t[k].ph) != t[k].v)
            fail_msg("%s: viseme %u, want %u", t[k].ph, speech_viseme(t[k].ph), t[k].v);
}

static void track_on_frames(void **state)
{
    /* 25 fps (40 ms frames): "a p a" with a p of 15 ms (inside frame 3), then "s t" in one frame */
    speech_phoneme_t ph[] = {{"a", 40}, {"p", 110}, {"a", 125}, {"s", 300}, {"t", 310}, {"_:", 400}, {"_", 600}};
    speech_t s;
    pepfap_viseme_key_t k[10];
    size_t n;
    (void)state;
    memset(&s, 0, sizeof s);
    s.ph = ph;
    s.count = sizeof ph / sizeof ph[0];
    s.rate = 1000;
    s.nsamples = 700;
    n = speech_track(&s, 25, k, 10);
    /* rest at 0, a at frame 1 (40 ms), p at frame 3 (round(110 / 40) = 3: 120 ms), a pushed to
     * frame 4 (its own round(125 / 40) = 3 is the p's), t (the later of s and t, both frame 8),
     * rest at frame 10 */
    assert_int_equal(n, 6);
    assert_int_equal(k[0].viseme, 0);
    assert_int_equal(k[0].start_ms, 0);
    assert_int_equal(k[1].viseme, 10);
    assert_int_equal(k[1].start_ms, 40);
    assert_int_equal(k[2].viseme, 1);
    assert_int_equal(k[2].start_ms, 120);
    assert_int_equal(k[3].viseme, 10);
    assert_int_equal(k[3].start_ms, 160);
    assert_int_equal(k[4].viseme, 4);
    assert_int_equal(k[4].start_ms, 320);
    assert_int_equal(k[5].viseme, 0);
    assert_int_equal(k[5].start_ms, 400);
    /* no pause at the end: rest at the end of the audio (700 ms: frame 18 rounded up) */
    s.count = 5;
    n = speech_track(&s, 25, k, 10);
    assert_int_equal(n, 6);
    assert_int_equal(k[5].viseme, 0);
    assert_int_equal(k[5].start_ms, 720);
    /* at 30 fps the keys sit on frame times floor(f * 1000 / 30) */
    s.count = 7;
    n = speech_track(&s, 30, k, 10);
    assert_int_equal(k[1].start_ms, 33); /* frame 1 */
    assert_int_equal(k[2].start_ms, 100); /* p: round(110 * 30 / 1000) = 3 */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(visemes_of_the_standard),
        cmocka_unit_test(track_on_frames),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
