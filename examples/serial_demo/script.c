/* SPDX-License-Identifier: Zlib */
/* Expression script: parser and player (format in README.md). Fixed point, no heap, no stdio. */
#include <string.h>

#include "script.h"
#include "pepfap_expression_names.h" /* PEPFAP_EXPRESSION_NAMES_PACKED */

const char script_default[] PEPFAP_FLASH =
    "# pepfap serial demo: the built-in script (13.4 s): idle blinks and glances, one line said\n"
    "idle on\n"
    "neutral in 0 hold 0.5\n"
    "expr joy 0.9 in 0.6 hold 0.8\n"
    "blink 0.2\n"
    "blend joy surprise 0.5 in 0.4\n"
    "expr surprise in 0.4 hold 0.8\n"
    "expr sadness 0.8 in 0.8 hold 0.6\n"
    "blink 0.24\n"
    "expr anger in 0.6 hold 0.8\n"
    "pep 2.2=0.6 3.2=0.3 in 0.5 hold 0.5  # a glance to the left with a small smile\n"
    "expr fear 0.8 in 0.5 hold 0.6\n"
    "expr disgust 0.7 in 0.5 hold 0.5 ease out\n"
    "expr joy 0.5 in 0.4\n"
    /* say "Hello, I am a talking face." expanded on the host, at 25 fps, by
     * `build/serial_demo --script F --expand` (espeak-ng 1.51, its default voice) */
    "visemes 5:0 11:80 8:120 13:240 0:400 10:560 1:720 10:760 4:840 13:880 5:1040 12:1120 5:1160 2:1280 "
    "11:1320 7:1520 0:1640\n"
    "hold 0.32\n"
    "neutral in 0.8 hold 0.4\n";

/* ---- small fixed-point helpers ---------------------------------------------------------------- */

/* round(a * b / 16384) for |a| <= 2^16, 0 <= b <= 16384, ties away from zero. */
static int32_t mul_q14(int32_t a, int32_t b)
{
    uint32_t m = (uint32_t)(a < 0 ? -a : a) * (uint32_t)b;
    int32_t r = (int32_t)((m + 8192u) >> 14);
    return a < 0 ? -r : r;
}

pepfap_q14_t script_ease(script_ease_t ease, pepfap_q14_t t)
{
    int32_t x = t < 0 ? 0 : (t > PEPFAP_Q14_ONE ? PEPFAP_Q14_ONE : t), r;
    switch (ease) {
    case SCRIPT_EASE_IN: /* t^2 */
        r = mul_q14(x, x);
        break;
    case SCRIPT_EASE_OUT: /* 1 - (1 - t)^2 */
        r = PEPFAP_Q14_ONE - mul_q14(PEPFAP_Q14_ONE - x, PEPFAP_Q14_ONE - x);
        break;
    case SCRIPT_EASE_INOUT:
        /* smoothstep t^2 (3 - 2t) = x^2 (3 * 2^14 - 2x) / 2^28, rounded exactly (so it stays
         * monotonic): the animation layer's, the same formula (one copy in flash) */
        r = pepfap_ease(PEPFAP_EASE_INOUT, (pepfap_q14_t)x);
        break;
    case SCRIPT_EASE_DAMPED:
        r = pepfap_ease(PEPFAP_EASE_DAMPED, (pepfap_q14_t)x);
        break;
    default:
        r = x;
        break;
    }
    return (pepfap_q14_t)r;
}

/* ---- tokens ------------------------------------------------------------------------------------ */
typedef struct {
    const char *s; /* token start */
    size_t n;      /* token length */
} token_t;

static int is_space(char c) { return c == ' ' || c == '\t' || c == '\r'; }
static int is_digit(char c) { return c >= '0' && c <= '9'; }

/* Next whitespace-separated token from *p; n == 0 at the end of the line or at a comment. */
static token_t next_token(const char **p)
{
    token_t t;
    const char *s = *p;
    while (is_space(*s))
        s++;
    t.s = s;
    if (*s == '#' || *s == '\0') {
        t.n = 0;
        *p = s;
        return t;
    }
    while (*s != '\0' && !is_space(*s) && *s != '#')
        s++;
    t.n = (size_t)(s - t.s);
    *p = s;
    return t;
}

/* Keywords live in flash (PSTR on AVR), like the script itself; read a character with SCRIPT_CHAR. */
#define KW(s) PEPFAP_FLASH_STR(s)
#define SCRIPT_CHAR(p) ((char)PEPFAP_RD_U8(p))

static int token_is(token_t t, const char *word)
{
    size_t i;
    for (i = 0; i < t.n; i++)
        if (SCRIPT_CHAR(word + i) != t.s[i])
            return 0;
    return SCRIPT_CHAR(word + i) == '\0';
}

/* Unsigned decimal "digits[.digits]" of s[0..n) into an integer scaled by 10^decimals, rounded
 * half up on the first dropped digit. -1 on a syntax error or when the integer part exceeds max. */
static int32_t parse_decimal(const char *s, size_t n, unsigned decimals, int32_t max_int)
{
    size_t i = 0;
    int32_t ip = 0, frac = 0;
    unsigned k;
    if (n == 0 || !(is_digit(s[0]) || (s[0] == '.' && n > 1 && is_digit(s[1]))))
        return -1;
    while (i < n && is_digit(s[i])) {
        ip = ip * 10 + (s[i] - '0');
        if (ip > max_int)
            return -1;
        i++;
    }
    if (i < n && s[i] == '.') {
        i++;
        if (i == n)
            return -1;
    }
    for (k = 0; k < decimals; k++) {
        frac *= 10;
        if (i < n && is_digit(s[i]))
            frac += s[i++] - '0';
    }
    if (i < n && is_digit(s[i]) && s[i] >= '5')
        frac++;
    while (i < n && is_digit(s[i]))
        i++;
    if (i != n)
        return -1;
    for (k = 0; k < decimals; k++)
        ip *= 10;
    return ip + frac;
}

/* Seconds with up to 3 decimals -> milliseconds. */
static pepfap_err_t parse_seconds(token_t t, uint32_t *ms)
{
    int32_t v;
    if (t.n == 0)
        return PEPFAP_ERR_SYNTAX;
    v = parse_decimal(t.s, t.n, 3, 100000);
    if (v < 0)
        return PEPFAP_ERR_SYNTAX;
    if (v > (int32_t)SCRIPT_MAX_SECONDS * 1000)
        return PEPFAP_ERR_ARG;
    *ms = (uint32_t)v;
    return PEPFAP_OK;
}

/* [+-]digits[.digits] in [-1, 1] -> Q14: the decimal is read exactly to 10^-decimals (rounded),
 * then scaled: round(v * 16384 / 10^decimals). Script values use 4 decimals; PEP track ("frame")
 * values 5, which is finer than a Q14 step (6.1e-5), so a Q14 value written with 5 decimals
 * reads back exactly. v * 16384 <= 1.64e9 fits int32. */
static pepfap_err_t parse_value_d(const char *s, size_t n, unsigned decimals, pepfap_q14_t *out)
{
    int neg = 0;
    int32_t v, one = decimals == 5u ? 100000 : 10000;
    if (n > 0 && (s[0] == '-' || s[0] == '+')) {
        neg = s[0] == '-';
        s++;
        n--;
    }
    v = parse_decimal(s, n, decimals, 1000);
    if (v < 0)
        return PEPFAP_ERR_SYNTAX;
    if (v > one)
        return PEPFAP_ERR_ARG;
    v = (v * 16384 + one / 2) / one;
    *out = (pepfap_q14_t)(neg ? -v : v);
    return PEPFAP_OK;
}

static pepfap_err_t parse_value(const char *s, size_t n, pepfap_q14_t *out)
{
    return parse_value_d(s, n, 4u, out);
}

static pepfap_err_t parse_value_token(token_t t, pepfap_q14_t *out)
{
    return t.n == 0 ? PEPFAP_ERR_SYNTAX : parse_value(t.s, t.n, out);
}

/* A number token (an optional intensity), as opposed to an option word or an assignment. */
static int looks_like_value(token_t t)
{
    size_t i;
    if (t.n == 0 || !(is_digit(t.s[0]) || t.s[0] == '.' || t.s[0] == '+' || t.s[0] == '-'))
        return 0;
    for (i = 0; i < t.n; i++)
        if (t.s[i] == '=')
            return 0;
    return 1;
}

/* Every expression compiled in (the paper's 8, then the user presets of tables/expressions.csv),
 * in id order, as the table generator writes them into include/pepfap_expression_names.h: one string of
 * "name\0" entries ended by an empty name, kept here in flash. The library's
 * pepfap_expression_find() would link its table of name pointers, which avr-gcc puts in RAM;
 * tests/e2e/test_script.c checks that both agree. */
static const char expr_names[] PEPFAP_FLASH = PEPFAP_EXPRESSION_NAMES_PACKED;

static char lower(char c) { return c >= 'A' && c <= 'Z' ? (char)(c - 'A' + 'a') : c; }

/* Case-insensitive lookup of an expression name. */
static pepfap_err_t parse_expression(token_t t, pepfap_expression_id_t *id)
{
    const char *name = expr_names;
    unsigned k;
    if (t.n == 0)
        return PEPFAP_ERR_SYNTAX;
    for (k = 0; SCRIPT_CHAR(name) != '\0'; k++) {
        size_t i = 0;
        while (i < t.n && SCRIPT_CHAR(name + i) != '\0' && SCRIPT_CHAR(name + i) == lower(t.s[i]))
            i++;
        if (i == t.n && SCRIPT_CHAR(name + i) == '\0') {
            *id = (pepfap_expression_id_t)k;
            return PEPFAP_OK;
        }
        while (SCRIPT_CHAR(name) != '\0')
            name++;
        name++;
    }
    return PEPFAP_ERR_NOT_FOUND;
}

/* "X.Y[l|r]=value": sets the PEP in the target. Returns PEPFAP_ERR_NOT_FOUND if the token is not
 * an assignment at all (so the caller reports a syntax error). */
static pepfap_err_t parse_assignment(token_t t, script_step_t *step)
{
    size_t eq = 0, id;
    char side = 0;
    pepfap_q14_t v;
    pepfap_err_t r;
    while (eq < t.n && t.s[eq] != '=')
        eq++;
    if (eq == t.n)
        return PEPFAP_ERR_NOT_FOUND;
    if (eq == 4 && (t.s[3] == 'l' || t.s[3] == 'r'))
        side = t.s[3];
    else if (eq != 3)
        return PEPFAP_ERR_SYNTAX;
    /* "R.K": region R 1..4 with 3, 3, 4, 2 PEPs; ids count on in pepfap_pep_id_t order. */
    {
        unsigned region = (unsigned)(t.s[0] - '0'), k = (unsigned)(t.s[2] - '0');
        unsigned first = region == 1 ? 0u : region == 2 ? 3u : region == 3 ? 6u : 10u;
        unsigned count = region == 3 ? 4u : region == 4 ? 2u : 3u;
        if (t.s[0] < '1' || t.s[0] > '4' || t.s[1] != '.' || t.s[2] < '1' || k > count)
            return PEPFAP_ERR_SYNTAX;
        id = first + k - 1u;
    }
    if (side && id >= PEPFAP_NUM_SIDED_PEPS)
        return PEPFAP_ERR_SYNTAX;
    r = parse_value(t.s + eq + 1, t.n - eq - 1, &v);
    if (r != PEPFAP_OK)
        return r;
    if (side != 'r')
        step->target.value[id] = v;
    if (id < PEPFAP_NUM_SIDED_PEPS && side != 'l')
        step->target.right[id] = v;
    if (side)
        step->sided = 1;
    return PEPFAP_OK;
}

/* An optional intensity after an expression: taken if the next token is a number, otherwise the
 * token is left for the options. */
static pepfap_err_t parse_optional_intensity(const char **p, pepfap_q14_t *intensity)
{
    const char *save = *p;
    token_t t = next_token(p);
    if (looks_like_value(t))
        return parse_value_token(t, intensity);
    *p = save;
    return PEPFAP_OK;
}

static pepfap_err_t parse_target(const char **p, token_t word, script_step_t *step)
{
    pepfap_expression_id_t a, b;
    pepfap_q14_t weight, intensity = PEPFAP_Q14_ONE;
    pepfap_err_t r;
    if (token_is(word, KW("neutral")) || token_is(word, KW("pep")))
        return PEPFAP_OK; /* the target is already all zero: the neutral face */
    if (token_is(word, KW("expr"))) {
        r = parse_expression(next_token(p), &a);
        if (r != PEPFAP_OK)
            return r;
        r = parse_optional_intensity(p, &intensity);
        if (r != PEPFAP_OK)
            return r;
        if (intensity < 0)
            return PEPFAP_ERR_ARG;
        return pepfap_expression_pep(a, intensity, &step->target) < 0 ? PEPFAP_ERR_ARG : PEPFAP_OK;
    }
    if (token_is(word, KW("blend"))) {
        r = parse_expression(next_token(p), &a);
        if (r == PEPFAP_OK)
            r = parse_expression(next_token(p), &b);
        if (r == PEPFAP_OK)
            r = parse_value_token(next_token(p), &weight);
        if (r != PEPFAP_OK)
            return r;
        r = parse_optional_intensity(p, &intensity);
        if (r != PEPFAP_OK)
            return r;
        if (weight < 0 || intensity < 0)
            return PEPFAP_ERR_ARG;
        return pepfap_expression_blend(a, b, weight, intensity, &step->target) < 0 ? PEPFAP_ERR_ARG
                                                                                 : PEPFAP_OK;
    }
    return PEPFAP_ERR_SYNTAX;
}

/* "linear" | "in" | "out" | "inout" | "damped" */
static pepfap_err_t parse_ease(token_t e, uint8_t *ease)
{
    if (token_is(e, KW("linear")))
        *ease = SCRIPT_EASE_LINEAR;
    else if (token_is(e, KW("in")))
        *ease = SCRIPT_EASE_IN;
    else if (token_is(e, KW("out")))
        *ease = SCRIPT_EASE_OUT;
    else if (token_is(e, KW("inout")))
        *ease = SCRIPT_EASE_INOUT;
    else if (token_is(e, KW("damped")))
        *ease = SCRIPT_EASE_DAMPED;
    else
        return PEPFAP_ERR_SYNTAX;
    return PEPFAP_OK;
}

/* "V:MS": viseme 0..14, its start in ms from the step's start (0 .. 600000). */
static pepfap_err_t parse_key(token_t t, pepfap_viseme_key_t *key)
{
    size_t i = 0;
    uint32_t v = 0, ms = 0;
    while (i < t.n && is_digit(t.s[i]) && i < 2u)
        v = v * 10u + (uint32_t)(t.s[i++] - '0');
    if (i == 0 || i >= t.n || t.s[i] != ':' || i + 1u == t.n)
        return PEPFAP_ERR_SYNTAX;
    for (i++; i < t.n; i++) {
        if (!is_digit(t.s[i]) || ms > SCRIPT_MAX_SECONDS * 1000u)
            return PEPFAP_ERR_SYNTAX;
        ms = ms * 10u + (uint32_t)(t.s[i] - '0');
    }
    if (v > 14u || ms > SCRIPT_MAX_SECONDS * 1000u)
        return PEPFAP_ERR_ARG;
    key->viseme = (uint8_t)v;
    key->start_ms = ms;
    return PEPFAP_OK;
}

/* "frame V x 18": a PEP track line, the values in the order 1.1l 1.1r 1.2l 1.2r 1.3l 1.3r 2.1l
 * 2.1r 2.2l 2.2r 2.3l 2.3r 3.1 3.2 3.3 3.4 4.1 4.2 (left then right of each sided PEP). */
static pepfap_err_t parse_frame(const char **p, script_step_t *step)
{
    unsigned i;
    step->kind = SCRIPT_FRAME;
    step->sided = 1;
    for (i = 0; i < PEPFAP_NUM_PEPS + PEPFAP_NUM_SIDED_PEPS; i++) {
        pepfap_q14_t v;
        token_t tv = next_token(p);
        pepfap_err_t r = tv.n == 0 ? PEPFAP_ERR_SYNTAX : parse_value_d(tv.s, tv.n, 5u, &v);
        if (r != PEPFAP_OK)
            return r;
        if (i < 2u * PEPFAP_NUM_SIDED_PEPS) {
            if (i & 1u)
                step->target.right[i / 2u] = v;
            else
                step->target.value[i / 2u] = v;
        } else {
            step->target.value[i - PEPFAP_NUM_SIDED_PEPS] = v;
        }
    }
    return PEPFAP_OK;
}

/* "visemes V@T ...": the track a host made of a "say" line: keys in time order, the step lasting
 * until the last one starts. The whole rest of the line is keys. */
static pepfap_err_t parse_visemes(const char **p, script_step_t *step)
{
    token_t t;
    step->kind = SCRIPT_VISEMES;
    for (t = next_token(p); t.n > 0; t = next_token(p)) {
        pepfap_err_t r;
        if (step->nkeys >= SCRIPT_VISEMES_MAX)
            return PEPFAP_ERR_ARG;
        r = parse_key(t, &step->keys[step->nkeys]);
        if (r != PEPFAP_OK)
            return r;
        if (step->nkeys && step->keys[step->nkeys].start_ms < step->keys[step->nkeys - 1u].start_ms)
            return PEPFAP_ERR_ARG;
        step->nkeys++;
    }
    if (step->nkeys == 0u)
        return PEPFAP_ERR_SYNTAX;
    step->hold_ms = step->keys[step->nkeys - 1u].start_ms;
    return PEPFAP_OK;
}

/* "blink [SECONDS]" */
static pepfap_err_t parse_blink(const char **p, script_step_t *step)
{
    const char *save = *p;
    token_t t;
    step->kind = SCRIPT_BLINK;
    step->in_ms = SCRIPT_DEFAULT_BLINK_MS;
    t = next_token(p);
    if (t.n > 0)
        return parse_seconds(t, &step->in_ms);
    *p = save;
    return PEPFAP_OK;
}

/* "TARGET [in S] [hold S] [ease E] [X.Y[l|r]=V ...]": a move; the whole rest of the line is
 * options and assignments. */
static pepfap_err_t parse_move(const char **p, token_t word, script_step_t *step)
{
    token_t t;
    unsigned i;
    pepfap_err_t r;
    step->kind = SCRIPT_MOVE;
    step->ease = SCRIPT_EASE_INOUT;
    step->in_ms = SCRIPT_DEFAULT_IN_MS;
    r = parse_target(p, word, step);
    if (r != PEPFAP_OK)
        return r;
    /* Presets give both sides equal; keep right[] explicit so sided lines can change one. */
    for (i = 0; i < PEPFAP_NUM_SIDED_PEPS; i++)
        step->target.right[i] = step->target.value[i];
    for (t = next_token(p); t.n > 0; t = next_token(p)) {
        if (token_is(t, KW("in")))
            r = parse_seconds(next_token(p), &step->in_ms);
        else if (token_is(t, KW("hold")))
            r = parse_seconds(next_token(p), &step->hold_ms);
        else if (token_is(t, KW("ease"))) {
            r = parse_ease(next_token(p), &step->ease);
            step->ease_set = 1;
        } else {
            r = parse_assignment(t, step);
            if (r == PEPFAP_ERR_NOT_FOUND)
                r = PEPFAP_ERR_SYNTAX;
        }
        if (r != PEPFAP_OK)
            return r;
    }
    return PEPFAP_OK;
}

pepfap_err_t script_parse_line(const char *line, script_step_t *step)
{
    const char *p = line;
    token_t word, t;
    pepfap_err_t r = PEPFAP_OK;
    if (!line || !step)
        return PEPFAP_ERR_NULL;
    memset(step, 0, sizeof *step);
    if (strlen(line) > SCRIPT_LINE_MAX)
        return PEPFAP_ERR_SYNTAX;
    word = next_token(&p);
    if (word.n == 0)
        return PEPFAP_OK; /* SCRIPT_NONE */
    if (token_is(word, KW("loop"))) {
        step->kind = SCRIPT_LOOP;
    } else if (token_is(word, KW("hold"))) {
        step->kind = SCRIPT_HOLD;
        r = parse_seconds(next_token(&p), &step->hold_ms);
    } else if (token_is(word, KW("frame"))) {
        r = parse_frame(&p, step);
    } else if (token_is(word, KW("idle"))) {
        t = next_token(&p);
        step->kind = SCRIPT_IDLE;
        if (token_is(t, KW("on")))
            step->on = 1;
        else if (!token_is(t, KW("off")))
            return PEPFAP_ERR_SYNTAX;
    } else if (token_is(word, KW("ease"))) {
        step->kind = SCRIPT_EASE;
        r = parse_ease(next_token(&p), &step->ease);
    } else if (token_is(word, KW("visemes"))) {
        return parse_visemes(&p, step);
    } else if (token_is(word, KW("blink"))) {
        r = parse_blink(&p, step);
    } else {
        return parse_move(&p, word, step);
    }
    if (r != PEPFAP_OK)
        return r;
    /* Commands other than targets and visemes take no further tokens. */
    return next_token(&p).n == 0 ? PEPFAP_OK : PEPFAP_ERR_SYNTAX;
}

const char *script_strerror(pepfap_err_t err)
{
    switch (err) {
    case PEPFAP_ERR_SYNTAX:
        return "not a step of the script format (see examples/serial_demo/README.md)";
    case PEPFAP_ERR_NOT_FOUND:
        return "unknown expression name";
    case PEPFAP_ERR_ARG:
        return "value outside [-1, 1] (intensity, weight: [0, 1]) or time outside 0..600 s";
    default:
        return pepfap_strerror(err);
    }
}

/* ---- player ------------------------------------------------------------------------------------ */
void script_begin(script_player_t *p, const char *text, uint8_t fps)
{
    memset(p, 0, sizeof *p);
    p->text = text ? text : script_default;
    p->fps = fps ? fps : 25u;
    p->next_line = 1;
    p->ease_default = SCRIPT_EASE_INOUT;
    /* Start from the neutral face; pep_frame_t zero == neutral. */
}

/* round(ms * fps / 1000); ms < 2^24 keeps the product below 2^32. */
static uint32_t frames_at(uint32_t ms, uint8_t fps) { return (ms * fps + 500u) / 1000u; }

/* Copies the next line into buf (truncated lines fail the parse: one char more than allowed is
 * kept). Returns 0 at the end of the text. */
static int fetch_line(script_player_t *p, char *buf, size_t size)
{
    size_t n = 0;
    const char *s = p->text + p->pos;
    char c = SCRIPT_CHAR(s);
    if (c == '\0')
        return 0;
    while (c != '\0' && c != '\n') {
        if (n + 1 < size)
            buf[n++] = c;
        s++;
        c = SCRIPT_CHAR(s);
    }
    if (c == '\n')
        s++;
    buf[n] = '\0';
    p->pos = (size_t)(s - p->text);
    p->line = p->next_line++;
    return 1;
}

static void load_step(script_player_t *p)
{
    uint32_t start, mid, end;
    unsigned k;
    if (p->step.kind == SCRIPT_IDLE) {
        p->idle = p->step.on;
        p->idle_changed = 1;
    } else if (p->step.kind == SCRIPT_EASE) {
        p->ease_default = p->step.ease;
    } else if (p->step.kind == SCRIPT_VISEMES) {
        for (k = 0; k < p->step.nkeys; k++)
            p->track[k] = p->step.keys[k];
        p->ntrack = p->step.nkeys;
        p->say = 1;
    } else if (p->step.kind == SCRIPT_MOVE && !p->step.ease_set) {
        p->step.ease = p->ease_default;
    }
    p->start_ms %= 1000u; /* rebase by whole seconds: frame counts stay exact */
    start = frames_at(p->start_ms, p->fps);
    if (p->step.kind == SCRIPT_FRAME) {
        /* Exactly one frame at any rate: the clock moves to (the ms nearest) the next frame
         * time, which frames_at() maps back to start + 1 (0.5 ms off at most, far less than
         * half a frame at 255 fps). */
        p->start_ms = ((start + 1u) * 1000u + p->fps / 2u) / p->fps;
        p->in_frames = 0;
        p->total_frames = 1;
        p->frame = 0;
        p->from = p->now = p->step.target;
        return;
    }
    mid = frames_at(p->start_ms + p->step.in_ms, p->fps);
    end = frames_at(p->start_ms + p->step.in_ms + p->step.hold_ms, p->fps);
    p->start_ms += p->step.in_ms + p->step.hold_ms;
    p->in_frames = mid - start;
    p->total_frames = end - start;
    p->frame = 0;
    p->from = p->now;
    if (p->step.kind == SCRIPT_BLINK) /* the whole blink is the "in" part */
        p->in_frames = p->total_frames;
    /* A move that takes no time still sets the face the next step starts from. */
    if (p->step.kind == SCRIPT_MOVE && p->total_frames == 0u)
        p->now = p->step.target;
}

static int16_t lerp(int16_t a, int16_t b, pepfap_q14_t e)
{
    return (int16_t)(a + mul_q14((int32_t)b - a, e));
}

static void frame_of_step(script_player_t *p)
{
    script_step_t *st = &p->step;
    unsigned i;
    uint32_t k = p->frame + 1u; /* 1-based frame within the step */
    if (st->kind == SCRIPT_MOVE) {
        pepfap_q14_t e = PEPFAP_Q14_ONE;
        if (k < p->in_frames)
            e = script_ease((script_ease_t)st->ease,
                            (pepfap_q14_t)((k * (uint32_t)PEPFAP_Q14_ONE) / p->in_frames));
        for (i = 0; i < PEPFAP_NUM_PEPS; i++)
            p->now.value[i] = lerp(p->from.value[i], st->target.value[i], e);
        for (i = 0; i < PEPFAP_NUM_SIDED_PEPS; i++)
            p->now.right[i] = lerp(p->from.right[i], st->target.right[i], e);
    } else if (st->kind == SCRIPT_BLINK) {
        /* Triangle 0 -> 1 -> 0 over the blink (peak in the middle frame), smoothed; the lids
         * (PEP 2.1, both sides) go from the face's value toward -1 (closed) and back. */
        uint32_t n = p->total_frames, x, tri;
        pepfap_q14_t b;
        x = n > 1u ? (p->frame * 32768u) / (n - 1u) : 16384u;
        tri = x <= 16384u ? x : 32768u - x;
        b = script_ease(SCRIPT_EASE_INOUT, (pepfap_q14_t)tri);
        p->now = p->from;
        p->now.value[PEPFAP_PEP_2_1] = lerp(p->from.value[PEPFAP_PEP_2_1], -PEPFAP_Q14_ONE, b);
        p->now.right[PEPFAP_PEP_2_1] = lerp(p->from.right[PEPFAP_PEP_2_1], -PEPFAP_Q14_ONE, b);
    }
    /* SCRIPT_HOLD, SCRIPT_FRAME: now stays. */
    p->frame++;
}

pepfap_err_t script_next(script_player_t *p, pepfap_pep_frame_t *out)
{
    char line[SCRIPT_LINE_MAX + 2];
    if (!p || !out)
        return PEPFAP_ERR_NULL;
    while (p->frame >= p->total_frames) {
        pepfap_err_t r;
        if (!fetch_line(p, line, sizeof line))
            return PEPFAP_END;
        r = script_parse_line(line, &p->step);
        if (r < 0)
            return r;
        if (p->step.kind == SCRIPT_LOOP) {
            if (!p->produced)
                return PEPFAP_END;
            p->pos = 0;
            p->next_line = 1;
            p->produced = 0;
            continue;
        }
        if (p->step.kind == SCRIPT_NONE)
            continue;
        if (p->step.sided)
            p->sided = 1;
        load_step(p);
    }
    frame_of_step(p);
    p->produced = 1;
    *out = p->now;
    return PEPFAP_OK;
}
