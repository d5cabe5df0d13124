/* SPDX-License-Identifier: Zlib */
/* Expression script parser and player (examples/serial_demo/script.c). Expected values are
 * worked out by hand from the grammar in examples/serial_demo/README.md (shown next to each). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <cmocka.h>

#include "pepfap.h"
#include "script.h"

static script_step_t parse_ok(const char *line)
{
    script_step_t st;
    assert_int_equal(script_parse_line(line, &st), PEPFAP_OK);
    return st;
}

static void blank_and_comment_lines_are_nothing(void **state)
{
    (void)state;
    assert_int_equal(parse_ok("").kind, SCRIPT_NONE);
    assert_int_equal(parse_ok("   \t\r").kind, SCRIPT_NONE);
    assert_int_equal(parse_ok("# neutral in 1").kind, SCRIPT_NONE);
    assert_int_equal(parse_ok("  # indented comment").kind, SCRIPT_NONE);
}

static void pep_assignments_and_options(void **state)
{
    script_step_t st;
    (void)state;
    st = parse_ok("pep 2.2=0.6 3.2=-0.3 in 0.4 hold 1 ease linear");
    assert_int_equal(st.kind, SCRIPT_MOVE);
    assert_int_equal(st.target.value[PEPFAP_PEP_2_2], 9830);  /* 0.6 * 16384 = 9830.4 */
    assert_int_equal(st.target.right[PEPFAP_PEP_2_2], 9830);  /* no suffix: both sides */
    assert_int_equal(st.target.value[PEPFAP_PEP_3_2], -4915); /* 0.3 * 16384 = 4915.2 */
    assert_int_equal(st.target.value[PEPFAP_PEP_1_1], 0);
    assert_int_equal(st.in_ms, 400);
    assert_int_equal(st.hold_ms, 1000);
    assert_int_equal(st.ease, SCRIPT_EASE_LINEAR);
    assert_int_equal(st.sided, 0);
    /* Defaults: in 0.5 s, hold 0, ease inout. */
    st = parse_ok("neutral");
    assert_int_equal(st.in_ms, 500);
    assert_int_equal(st.hold_ms, 0);
    assert_int_equal(st.ease, SCRIPT_EASE_INOUT);
    /* Values: 0.78 -> 12779.52 -> 12780; 1 -> 16384; 5 decimals: 0.33333 -> 0.3333 -> 5460.8 -> 5461;
     * +.5 -> 8192; the last assignment of a PEP wins. */
    st = parse_ok("pep 3.4=0.25 2.3=-0.25 1.3=1");
    assert_int_equal(st.target.value[PEPFAP_PEP_3_4], 4096);
    assert_int_equal(st.target.value[PEPFAP_PEP_2_3], -4096);
    assert_int_equal(st.target.value[PEPFAP_PEP_1_3], 16384);
    st = parse_ok("pep 1.1=0.78 4.1=1 1.2=0.33333 3.1=+.5 4.2=1 4.2=-1  # trailing comment");
    assert_int_equal(st.target.value[PEPFAP_PEP_1_1], 12780);
    assert_int_equal(st.target.value[PEPFAP_PEP_4_1], 16384);
    assert_int_equal(st.target.value[PEPFAP_PEP_1_2], 5461);
    assert_int_equal(st.target.value[PEPFAP_PEP_3_1], 8192);
    assert_int_equal(st.target.value[PEPFAP_PEP_4_2], -16384);
    /* Times: 1.2345 s -> 1234.5 ms -> 1235 (half up); 600 s is the largest. */
    st = parse_ok("neutral in 1.2345 hold 600 ease out");
    assert_int_equal(st.in_ms, 1235);
    assert_int_equal(st.hold_ms, 600000);
    assert_int_equal(st.ease, SCRIPT_EASE_OUT);
    assert_int_equal(parse_ok("neutral ease in").ease, SCRIPT_EASE_IN);
}

static void sided_assignments(void **state)
{
    script_step_t st;
    (void)state;
    st = parse_ok("pep 2.1l=0.5 1.1r=-1");
    assert_int_equal(st.target.value[PEPFAP_PEP_2_1], 8192);
    assert_int_equal(st.target.right[PEPFAP_PEP_2_1], 0);
    assert_int_equal(st.target.value[PEPFAP_PEP_1_1], 0);
    assert_int_equal(st.target.right[PEPFAP_PEP_1_1], -16384);
    assert_int_equal(st.sided, 1);
    /* Lip and jaw PEPs have one instance: no side suffix. */
    assert_int_equal(script_parse_line("pep 3.1l=0.5", &st), PEPFAP_ERR_SYNTAX);
}

static void expressions_call_the_presets(void **state)
{
    script_step_t st;
    pepfap_pep_frame_t want;
    unsigned i;
    (void)state;
    st = parse_ok("expr joy 0.5 in 0.2");
    assert_int_equal(pepfap_expression_pep(PEPFAP_EXPR_JOY, 8192, &want), PEPFAP_OK);
    assert_memory_equal(st.target.value, want.value, sizeof want.value);
    for (i = 0; i < PEPFAP_NUM_SIDED_PEPS; i++)
        assert_int_equal(st.target.right[i], want.value[i]);
    assert_int_equal(st.in_ms, 200);
    st = parse_ok("expr Surprise"); /* names are case-insensitive; intensity 1 */
    assert_int_equal(pepfap_expression_pep(PEPFAP_EXPR_SURPRISE, 16384, &want), PEPFAP_OK);
    assert_memory_equal(st.target.value, want.value, sizeof want.value);
    /* An assignment after a preset overrides one PEP of it. */
    st = parse_ok("expr sadness 2.2=0.25");
    assert_int_equal(pepfap_expression_pep(PEPFAP_EXPR_SADNESS, 16384, &want), PEPFAP_OK);
    want.value[PEPFAP_PEP_2_2] = 4096;
    assert_memory_equal(st.target.value, want.value, sizeof want.value);
    st = parse_ok("blend joy surprise 0.25 0.5 hold 1");
    assert_int_equal(pepfap_expression_blend(PEPFAP_EXPR_JOY, PEPFAP_EXPR_SURPRISE, 4096, 8192, &want),
                     PEPFAP_OK);
    assert_memory_equal(st.target.value, want.value, sizeof want.value);
    assert_int_equal(st.hold_ms, 1000);
    st = parse_ok("blend anger fear 0.5"); /* intensity 1 */
    assert_int_equal(pepfap_expression_blend(PEPFAP_EXPR_ANGER, PEPFAP_EXPR_FEAR, 8192, 16384, &want),
                     PEPFAP_OK);
    assert_memory_equal(st.target.value, want.value, sizeof want.value);
}

/* script.c keeps its own flash copy of the names (every one compiled in, user presets too): it
 * must agree with the library's. */
static void expression_names_agree_with_the_library(void **state)
{
    unsigned id;
    (void)state;
    assert_true(pepfap_expression_count() >= PEPFAP_NUM_EXPRESSIONS);
    for (id = 0; id < pepfap_expression_count(); id++) {
        char line[64];
        script_step_t st;
        pepfap_pep_frame_t want;
        snprintf(line, sizeof line, "expr %s 0.5", pepfap_expression_name((pepfap_expression_id_t)id));
        st = parse_ok(line);
        assert_int_equal(pepfap_expression_pep((pepfap_expression_id_t)id, 8192, &want), PEPFAP_OK);
        assert_memory_equal(st.target.value, want.value, sizeof want.value);
    }
    assert_int_equal(script_parse_line("expr jo", &(script_step_t){0}), PEPFAP_ERR_NOT_FOUND);
    assert_int_equal(script_parse_line("expr joyful", &(script_step_t){0}), PEPFAP_ERR_NOT_FOUND);
    assert_int_equal(parse_ok("expr ANXIETY").kind, SCRIPT_MOVE);
}

static void other_commands(void **state)
{
    script_step_t st;
    (void)state;
    st = parse_ok("blink");
    assert_int_equal(st.kind, SCRIPT_BLINK);
    assert_int_equal(st.in_ms, 200);
    assert_int_equal(parse_ok("blink 0.3").in_ms, 300);
    st = parse_ok("hold 2.5");
    assert_int_equal(st.kind, SCRIPT_HOLD);
    assert_int_equal(st.hold_ms, 2500);
    assert_int_equal(parse_ok("loop # again").kind, SCRIPT_LOOP);
}

static void bad_lines_are_rejected(void **state)
{
    script_step_t st;
    char longline[200];
    (void)state;
    assert_int_equal(script_parse_line("frobnicate", &st), PEPFAP_ERR_SYNTAX);
    assert_int_equal(script_parse_line("expr nosuch", &st), PEPFAP_ERR_NOT_FOUND);
    assert_int_equal(script_parse_line("expr", &st), PEPFAP_ERR_SYNTAX);
    assert_int_equal(script_parse_line("expr joy 1.5", &st), PEPFAP_ERR_ARG);
    assert_int_equal(script_parse_line("expr joy -0.5", &st), PEPFAP_ERR_ARG);
    assert_int_equal(script_parse_line("pep 1.1=1.0001", &st), PEPFAP_ERR_ARG);
    assert_int_equal(script_parse_line("pep 1.1=abc", &st), PEPFAP_ERR_SYNTAX);
    assert_int_equal(script_parse_line("pep 5.1=0.5", &st), PEPFAP_ERR_SYNTAX);
    assert_int_equal(script_parse_line("pep 4.3=0.5", &st), PEPFAP_ERR_SYNTAX);
    assert_int_equal(script_parse_line("pep 3.5=0.5", &st), PEPFAP_ERR_SYNTAX);
    assert_int_equal(script_parse_line("pep 1.0=0.5", &st), PEPFAP_ERR_SYNTAX);
    assert_int_equal(script_parse_line("pep 1,1=0.5", &st), PEPFAP_ERR_SYNTAX);
    assert_int_equal(script_parse_line("pep 1.1=", &st), PEPFAP_ERR_SYNTAX);
    assert_int_equal(script_parse_line("pep 1.1=0.", &st), PEPFAP_ERR_SYNTAX);
    assert_int_equal(script_parse_line("neutral in", &st), PEPFAP_ERR_SYNTAX);
    assert_int_equal(script_parse_line("neutral in 601", &st), PEPFAP_ERR_ARG);
    assert_int_equal(script_parse_line("neutral in -1", &st), PEPFAP_ERR_SYNTAX);
    assert_int_equal(script_parse_line("neutral ease sideways", &st), PEPFAP_ERR_SYNTAX);
    assert_int_equal(script_parse_line("neutral bogus", &st), PEPFAP_ERR_SYNTAX);
    assert_int_equal(script_parse_line("blink soon", &st), PEPFAP_ERR_SYNTAX);
    assert_int_equal(script_parse_line("hold", &st), PEPFAP_ERR_SYNTAX);
    assert_int_equal(script_parse_line("loop 3", &st), PEPFAP_ERR_SYNTAX);
    assert_int_equal(script_parse_line("blend joy 0.5", &st), PEPFAP_ERR_NOT_FOUND);
    memset(longline, ' ', sizeof longline);
    memcpy(longline, "neutral", 7);
    longline[SCRIPT_LINE_MAX + 1] = '\0'; /* one character too many */
    assert_int_equal(script_parse_line(longline, &st), PEPFAP_ERR_SYNTAX);
    longline[SCRIPT_LINE_MAX] = '\0'; /* the longest allowed */
    assert_int_equal(script_parse_line(longline, &st), PEPFAP_OK);
}

static void ease_curves(void **state)
{
    int t, prev[4] = {-1, -1, -1, -1};
    unsigned e;
    (void)state;
    for (e = 0; e < 4; e++) {
        assert_int_equal(script_ease((script_ease_t)e, 0), 0);
        assert_int_equal(script_ease((script_ease_t)e, 16384), 16384);
    }
    /* At t = 1/2: linear 1/2, in 1/4, out 3/4, smoothstep 1/2. */
    assert_int_equal(script_ease(SCRIPT_EASE_LINEAR, 8192), 8192);
    assert_int_equal(script_ease(SCRIPT_EASE_IN, 8192), 4096);
    assert_int_equal(script_ease(SCRIPT_EASE_OUT, 8192), 12288);
    assert_int_equal(script_ease(SCRIPT_EASE_INOUT, 8192), 8192);
    /* t = 1/4: smoothstep = 1/16 * 2.5 = 0.15625 -> 2560. */
    assert_int_equal(script_ease(SCRIPT_EASE_INOUT, 4096), 2560);
    for (t = 0; t <= 16384; t++)
        for (e = 0; e < 4; e++) {
            int v = script_ease((script_ease_t)e, (pepfap_q14_t)t);
            assert_true(v >= prev[e] && v <= 16384);
            prev[e] = v;
        }
}

static void player_moves_then_holds(void **state)
{
    script_player_t p;
    pepfap_pep_frame_t f;
    int prev = 0;
    unsigned k;
    (void)state;
    /* 25 fps: in 0.2 s = 5 frames, hold 0.2 s = 5 frames; linear: 1/5 .. 5/5 of 16384
     * = 3276, 6553, 9830, 13107, 16384 (k * 16384 / 5 truncated, then exact Q14 products). */
    script_begin(&p, "pep 4.1=1 in 0.2 hold 0.2 ease linear\n", 25);
    for (k = 1; k <= 5; k++) {
        assert_int_equal(script_next(&p, &f), PEPFAP_OK);
        assert_int_equal(f.value[PEPFAP_PEP_4_1], (int)(k * 16384u / 5u));
    }
    for (k = 0; k < 5; k++) {
        assert_int_equal(script_next(&p, &f), PEPFAP_OK);
        assert_int_equal(f.value[PEPFAP_PEP_4_1], 16384);
    }
    assert_int_equal(script_next(&p, &f), PEPFAP_END);
    /* Smoothstep from there back to neutral over 10 frames: monotonic, ends at 0. */
    script_begin(&p, "pep 3.2=-1 in 0\nneutral in 0.4\n", 25); /* a step of no time: no frame */
    prev = -16384;
    for (k = 0; k < 10; k++) {
        assert_int_equal(script_next(&p, &f), PEPFAP_OK);
        assert_true(f.value[PEPFAP_PEP_3_2] >= prev);
        prev = f.value[PEPFAP_PEP_3_2];
    }
    assert_int_equal(prev, 0);
    assert_int_equal(script_next(&p, &f), PEPFAP_END);
}

static void player_blinks_over_the_current_face(void **state)
{
    script_player_t p;
    pepfap_pep_frame_t f;
    /* 0.2 s at 25 fps = 5 frames; triangle 0, 1/2, 1, 1/2, 0 (smoothstep keeps 1/2): lids
     * 0 -> -8192 -> -16384 -> -8192 -> 0. PEP 3.2 stays at its value. */
    static const int lids[5] = {0, -8192, -16384, -8192, 0};
    unsigned k;
    (void)state;
    script_begin(&p, "pep 3.2=0.5 in 0\nblink\n", 25);
    for (k = 0; k < 5; k++) {
        assert_int_equal(script_next(&p, &f), PEPFAP_OK);
        assert_int_equal(f.value[PEPFAP_PEP_2_1], lids[k]);
        assert_int_equal(f.right[PEPFAP_PEP_2_1], lids[k]);
        assert_int_equal(f.value[PEPFAP_PEP_3_2], 8192);
    }
    assert_int_equal(script_next(&p, &f), PEPFAP_END);
}

static void player_keeps_time_without_drift(void **state)
{
    script_player_t p;
    pepfap_pep_frame_t f;
    unsigned n = 0;
    (void)state;
    /* Three steps of 0.05 s at 25 fps (1.25 frames each): 3.75 frames in total -> round = 4,
     * not 3 x round(1.25) = 3. */
    script_begin(&p, "neutral in 0.05\nneutral in 0.05\nneutral in 0.05\n", 25);
    while (script_next(&p, &f) == PEPFAP_OK)
        n++;
    assert_int_equal(n, 4);
    /* The built-in script: 0.5 + 1.4 + 0.2 + 0.4 + 1.2 + 1.4 + 0.24 + 1.4 + 1.0 + 1.1 + 1.0 + 0.4
     * + 1.64 (the visemes line: its last key) + 0.32 + 1.2 = 13.4 s of steps -> 335 frames at
     * 25 fps, 670 at 50. */
    n = 0;
    script_begin(&p, NULL, 25);
    while (script_next(&p, &f) == PEPFAP_OK)
        n++;
    assert_int_equal(n, 335);
    n = 0;
    script_begin(&p, NULL, 50);
    while (script_next(&p, &f) == PEPFAP_OK)
        n++;
    assert_int_equal(n, 670);
}

static void player_loops_and_reports_lines(void **state)
{
    script_player_t p;
    pepfap_pep_frame_t f;
    unsigned k;
    (void)state;
    script_begin(&p, "pep 1.1=1 in 0 hold 0.04\nloop\n", 25); /* one frame per pass */
    for (k = 0; k < 5; k++) {
        assert_int_equal(script_next(&p, &f), PEPFAP_OK);
        assert_int_equal(f.value[PEPFAP_PEP_1_1], 16384);
    }
    script_begin(&p, "# nothing\nloop\n", 25); /* a loop with no frames ends */
    assert_int_equal(script_next(&p, &f), PEPFAP_END);
    script_begin(&p, "neutral in 0.04\r\n\nbogus\n", 25); /* CRLF is fine; line 3 is bad */
    assert_int_equal(script_next(&p, &f), PEPFAP_OK);
    assert_int_equal(script_next(&p, &f), PEPFAP_ERR_SYNTAX);
    assert_int_equal(p.line, 3);
    script_begin(&p, "pep 2.1r=0.5 in 0 hold 0.04\n", 25);
    assert_int_equal(script_next(&p, &f), PEPFAP_OK);
    assert_int_equal(p.sided, 1);
    assert_int_equal(f.right[PEPFAP_PEP_2_1], 8192);
    assert_int_equal(f.value[PEPFAP_PEP_2_1], 0);
}

/* issue 15: "idle on|off", "ease CURVE" as the default, "visemes V:MS ..." (what the host makes
 * of "say"), and "say" itself refused on the board. */
static void idle_ease_and_visemes_steps(void **state)
{
    script_step_t st;
    script_player_t p;
    pepfap_pep_frame_t f;
    unsigned n;
    (void)state;
    st = parse_ok("idle on");
    assert_int_equal(st.kind, SCRIPT_IDLE);
    assert_int_equal(st.on, 1);
    st = parse_ok("idle off  # quiet");
    assert_int_equal(st.kind, SCRIPT_IDLE);
    assert_int_equal(st.on, 0);
    st = parse_ok("ease linear");
    assert_int_equal(st.kind, SCRIPT_EASE);
    assert_int_equal(st.ease, SCRIPT_EASE_LINEAR);
    assert_int_equal(parse_ok("ease damped").ease, SCRIPT_EASE_DAMPED);
    assert_int_equal(parse_ok("neutral ease damped").ease, SCRIPT_EASE_DAMPED);
    assert_int_equal(parse_ok("neutral ease out").ease_set, 1);
    assert_int_equal(parse_ok("neutral").ease_set, 0);
    st = parse_ok("visemes 0:0 1:40 10:120 0:1640");
    assert_int_equal(st.kind, SCRIPT_VISEMES);
    assert_int_equal(st.nkeys, 4);
    assert_int_equal(st.keys[1].viseme, 1);
    assert_int_equal(st.keys[1].start_ms, 40);
    assert_int_equal(st.keys[2].viseme, 10);
    assert_int_equal(st.keys[3].start_ms, 1640);
    assert_int_equal(st.hold_ms, 1640); /* the step lasts until its last key */
    /* bad lines */
    assert_int_equal(script_parse_line("idle", &st), PEPFAP_ERR_SYNTAX);
    assert_int_equal(script_parse_line("idle maybe", &st), PEPFAP_ERR_SYNTAX);
    assert_int_equal(script_parse_line("idle on off", &st), PEPFAP_ERR_SYNTAX);
    assert_int_equal(script_parse_line("ease", &st), PEPFAP_ERR_SYNTAX);
    assert_int_equal(script_parse_line("ease bouncy", &st), PEPFAP_ERR_SYNTAX);
    assert_int_equal(script_parse_line("visemes", &st), PEPFAP_ERR_SYNTAX);
    assert_int_equal(script_parse_line("visemes 1", &st), PEPFAP_ERR_SYNTAX);
    assert_int_equal(script_parse_line("visemes 1:", &st), PEPFAP_ERR_SYNTAX);
    assert_int_equal(script_parse_line("visemes 1:4x", &st), PEPFAP_ERR_SYNTAX);
    assert_int_equal(script_parse_line("visemes 15:0", &st), PEPFAP_ERR_ARG);      /* visemes 0..14 */
    assert_int_equal(script_parse_line("visemes 1:80 10:40", &st), PEPFAP_ERR_ARG); /* out of order */
    assert_int_equal(script_parse_line("visemes 0:600001", &st), PEPFAP_ERR_ARG);
    assert_int_equal(script_parse_line("visemes 0:0 1:1 0:2 1:3 0:4 1:5 0:6 1:7 0:8 1:9 0:10 1:11 0:12 1:13 0:14 "
                                       "1:15 0:16 1:17 0:18 1:19 0:20 1:21 0:22 1:23 0:24", &st),
                     PEPFAP_ERR_ARG); /* 25 keys: more than SCRIPT_VISEMES_MAX */
    /* the board never sees a say line: the host expands it */
    assert_int_equal(script_parse_line("say \"hello\"", &st), PEPFAP_ERR_SYNTAX);

    /* player: "ease linear" is the default of the targets after it; a target's own ease wins.
     * pep 4.1=1 in 0.2 (5 frames): linear 0.2 0.4 0.6 0.8 1 -> 3277 (16384 / 5 = 3276.8: k * 16384
     * / 5 truncated to 3276, then exact); inout at 1/5: 3276^2 (3 * 16384 - 6552) / 2^28 = 1703.2. */
    script_begin(&p, "ease linear\npep 4.1=1 in 0.2\nneutral in 0.2 ease inout\n", 25);
    assert_int_equal(script_next(&p, &f), PEPFAP_OK);
    assert_int_equal(f.value[PEPFAP_PEP_4_1], 3276);
    for (n = 0; n < 5; n++)
        assert_int_equal(script_next(&p, &f), PEPFAP_OK);
    assert_int_equal(f.value[PEPFAP_PEP_4_1], 16384 - 1703); /* back down, smoothstep */
    /* idle on/off: the state for the frame loop, flagged when it changes; no frames of its own */
    script_begin(&p, "idle on\nhold 0.04\nidle off\nhold 0.04\n", 25);
    assert_int_equal(p.idle, 0);
    assert_int_equal(script_next(&p, &f), PEPFAP_OK);
    assert_int_equal(p.idle, 1);
    assert_int_equal(p.idle_changed, 1);
    p.idle_changed = 0;
    assert_int_equal(script_next(&p, &f), PEPFAP_OK);
    assert_int_equal(p.idle, 0);
    assert_int_equal(p.idle_changed, 1);
    assert_int_equal(script_next(&p, &f), PEPFAP_END);
    /* visemes: the track handed over at its first frame, the face held for 1640 ms = 41 frames */
    script_begin(&p, "pep 3.2=0.5 in 0\nvisemes 0:0 1:40 10:120 0:1640\n", 25);
    assert_int_equal(script_next(&p, &f), PEPFAP_OK);
    assert_int_equal(p.say, 1);
    assert_int_equal(p.ntrack, 4);
    assert_int_equal(p.track[2].viseme, 10);
    assert_int_equal(p.track[2].start_ms, 120);
    assert_int_equal(f.value[PEPFAP_PEP_3_2], 8192);
    for (n = 1; script_next(&p, &f) == PEPFAP_OK; n++)
        assert_int_equal(f.value[PEPFAP_PEP_3_2], 8192);
    assert_int_equal(n, 41);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(blank_and_comment_lines_are_nothing),
        cmocka_unit_test(pep_assignments_and_options),
        cmocka_unit_test(sided_assignments),
        cmocka_unit_test(expressions_call_the_presets),
        cmocka_unit_test(expression_names_agree_with_the_library),
        cmocka_unit_test(other_commands),
        cmocka_unit_test(bad_lines_are_rejected),
        cmocka_unit_test(ease_curves),
        cmocka_unit_test(player_moves_then_holds),
        cmocka_unit_test(player_blinks_over_the_current_face),
        cmocka_unit_test(player_keeps_time_without_drift),
        cmocka_unit_test(player_loops_and_reports_lines),
        cmocka_unit_test(idle_ease_and_visemes_steps),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
