/* SPDX-License-Identifier: Zlib */
/*
 * The editor page's WebAssembly module: the pepfap library itself (the src/ files and the face
 * renderer, compiled freestanding for wasm32) plus this thin glue that the page's JavaScript
 * calls. Every number the page shows comes from here; the JavaScript only moves values in and
 * text out.
 *
 * Unlike the library, the glue keeps its state in static storage: a wasm module is a single
 * instance owned by one page, and static buffers are the simplest way to share memory with JS.
 * Text crosses the boundary through two buffers: JS writes into ed_in (ed_in_buf) and reads
 * what a call wrote into ed_out (ed_out_buf, length returned by the call).
 */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "pepfap.h"
#ifdef EDITOR_HAVE_FACE
#include "face.h"
#endif

#define ED_EXPORT(name) __attribute__((export_name(#name)))

/* ---- the freestanding C runtime the library needs ------------------------------------------ */
/* The volatile pointers keep clang from turning these loops back into calls to themselves. */
void *memset(void *dst, int c, size_t n)
{
    volatile unsigned char *d = dst;
    while (n--)
        *d++ = (unsigned char)c;
    return dst;
}

void *memcpy(void *dst, const void *src, size_t n)
{
    volatile unsigned char *d = dst;
    const unsigned char *s = src;
    while (n--)
        *d++ = *s++;
    return dst;
}

void *memmove(void *dst, const void *src, size_t n)
{
    volatile unsigned char *d = dst;
    const unsigned char *s = src;
    if (d < s) {
        while (n--)
            *d++ = *s++;
    } else {
        while (n--)
            d[n] = s[n];
    }
    return dst;
}

int memcmp(const void *a, const void *b, size_t n)
{
    const unsigned char *x = a, *y = b;
    for (; n; n--, x++, y++)
        if (*x != *y)
            return *x < *y ? -1 : 1;
    return 0;
}

size_t strlen(const char *s)
{
    size_t n = 0;
    while (s[n])
        n++;
    return n;
}

int strncmp(const char *a, const char *b, size_t n)
{
    for (; n; n--, a++, b++) {
        if (*a != *b)
            return (unsigned char)*a < (unsigned char)*b ? -1 : 1;
        if (!*a)
            return 0;
    }
    return 0;
}

int strcmp(const char *a, const char *b)
{
    return strncmp(a, b, (size_t)-1);
}

/* ---- state shared with the page ------------------------------------------------------------ */
#define ED_IN_SIZE 4096u
#define ED_OUT_SIZE 65536u

static char ed_in[ED_IN_SIZE];
static char ed_out[ED_OUT_SIZE];
static pepfap_pep_frame_t ed_pep;     /* what the sliders say */
static pepfap_pep_frame_t ed_coupled; /* after symmetry / coupling */
static pepfap_fap_frame_t ed_fap;     /* what the face shows (pep_to_fap, or an imported frame) */
static int32_t ed_parsed;             /* last value of ed_parse_q14 */

ED_EXPORT(ed_in_buf) char *ed_in_buf(void) { return ed_in; }
ED_EXPORT(ed_in_size) unsigned ed_in_size(void) { return ED_IN_SIZE; }
ED_EXPORT(ed_out_buf) char *ed_out_buf(void) { return ed_out; }

/* A text writer on ed_out that never writes past it (a full buffer truncates the text and
 * sets .full, which callers report as PEPFAP_ERR_BUF_SMALL). */
typedef struct {
    size_t len;
    int full;
} ed_text_t;

static void put_str(ed_text_t *t, const char *s)
{
    while (*s) {
        if (t->len + 1u >= ED_OUT_SIZE) {
            t->full = 1;
            break;
        }
        ed_out[t->len++] = *s++;
    }
    ed_out[t->len] = '\0';
}

static void put_long(ed_text_t *t, long v)
{
    char digits[24];
    unsigned long m = v < 0 ? 0ul - (unsigned long)v : (unsigned long)v;
    int i = (int)sizeof digits - 1;
    digits[i] = '\0';
    do {
        digits[--i] = (char)('0' + (int)(m % 10u));
        m /= 10u;
    } while (m);
    if (v < 0)
        digits[--i] = '-';
    put_str(t, digits + i);
}

static int text_result(const ed_text_t *t)
{
    return t->full ? (int)PEPFAP_ERR_BUF_SMALL : (int)t->len;
}

/* ---- decimal <-> Q14 ------------------------------------------------------------------------ */
/*
 * The rule (the same as `pepfap fap --pep ID=VALUE`, which rounds strtod(VALUE) * 16384 to
 * nearest, ties away from zero, i.e. PEPFAP_Q14()): q = round_half_away(d * 16384) for the
 * exact decimal d, then clamped to [-1, +1]. Done here in integers, exactly: every rounding
 * threshold (2k+1)/32768 has at most 15 fractional digits (2^-15 = 5^15 / 10^15), so digits past
 * the 15th can never change the result and are ignored. With n = d * 10^15 (an integer),
 * d * 16384 = n / (2 * 5^15), hence q = floor((n + 5^15) / (2 * 5^15)).
 * Accepted syntax: optional sign, digits, optional '.' and digits (at least one digit), optional
 * surrounding blanks. Returns PEPFAP_OK, PEPFAP_CLAMPED (|d| > 1), or PEPFAP_ERR_ARG (syntax).
 */
#define FIVE_POW_15 30517578125ull

static pepfap_err_t q14_parse(const char *s, size_t len, int32_t *out)
{
    size_t i = 0;
    int negative = 0, digits = 0, frac_digits = 0, too_big = 0;
    uint64_t int_part = 0, frac = 0, n, q;
    while (i < len && (s[i] == ' ' || s[i] == '\t'))
        i++;
    if (i < len && (s[i] == '+' || s[i] == '-'))
        negative = s[i++] == '-';
    for (; i < len && s[i] >= '0' && s[i] <= '9'; i++, digits++) {
        int_part = int_part * 10u + (uint64_t)(s[i] - '0');
        if (int_part > 1u)
            too_big = 1, int_part = 2u; /* anything above 1 clamps: keep it small */
    }
    if (i < len && s[i] == '.') {
        for (i++; i < len && s[i] >= '0' && s[i] <= '9'; i++, digits++) {
            if (frac_digits < 15) {
                frac = frac * 10u + (uint64_t)(s[i] - '0');
                frac_digits++;
            } else if (s[i] != '0' && int_part >= 1u) {
                too_big = 1; /* 1.000...0001 */
            }
        }
    }
    while (i < len && (s[i] == ' ' || s[i] == '\t'))
        i++;
    if (digits == 0 || i != len)
        return PEPFAP_ERR_ARG;
    for (; frac_digits < 15; frac_digits++)
        frac *= 10u;
    if (int_part >= 1u && frac != 0u)
        too_big = 1;
    if (too_big) {
        *out = negative ? -PEPFAP_Q14_ONE : PEPFAP_Q14_ONE;
        return PEPFAP_CLAMPED;
    }
    n = int_part * 1000000000000000ull + frac;
    q = (n + FIVE_POW_15) / (2u * FIVE_POW_15);
    *out = negative ? -(int32_t)q : (int32_t)q;
    return PEPFAP_OK;
}

/* c / 10^k as a decimal with exactly k fractional digits (pow10 = 10^k), '-' if negative and c != 0. */
static void put_fixed(ed_text_t *t, int negative, uint32_t c, uint32_t pow10, int k)
{
    char buf[8];
    if (negative && c != 0)
        put_str(t, "-");
    put_long(t, (long)(c / pow10));
    if (k > 0) {
        int j;
        uint32_t f = c % pow10;
        buf[k] = '\0';
        for (j = k - 1; j >= 0; j--, f /= 10u)
            buf[j] = (char)('0' + (int)(f % 10u));
        put_str(t, ".");
        put_str(t, buf);
    }
}

/* The shortest decimal (0 to 5 fractional digits) that q14_parse() turns back into q. */
static void put_q14(ed_text_t *t, int32_t q)
{
    uint32_t m = (uint32_t)(q < 0 ? -q : q), pow10 = 1, c = 0;
    int k;
    for (k = 0; k <= 5; k++, pow10 *= 10u) {
        c = (m * pow10 + 8192u) / 16384u; /* nearest k-digit decimal, in units of 10^-k */
        if (((uint64_t)c * 16384u * 2u + pow10) / (2u * (uint64_t)pow10) == m)
            break; /* round_half_away(c / 10^k * 16384) == m */
    }
    put_fixed(t, q < 0, c, pow10, k);
}

/* Parses ed_in[0 .. len-1]; the value is then read with ed_parsed_q14(). */
ED_EXPORT(ed_parse_q14) int ed_parse_q14(unsigned len)
{
    int32_t v = 0;
    pepfap_err_t err;
    if (len > ED_IN_SIZE)
        return PEPFAP_ERR_ARG;
    err = q14_parse(ed_in, len, &v);
    if (err >= 0)
        ed_parsed = v;
    return err;
}

ED_EXPORT(ed_parsed_q14) int ed_parsed_q14(void) { return (int)ed_parsed; }

ED_EXPORT(ed_format_q14) int ed_format_q14(int q)
{
    ed_text_t t = {0, 0};
    if (q < -PEPFAP_Q14_ONE || q > PEPFAP_Q14_ONE)
        return PEPFAP_ERR_ARG;
    put_q14(&t, (int32_t)q);
    return text_result(&t);
}

/* ---- PEPs ----------------------------------------------------------------------------------- */
/* side 0: value[id] (the left side of a sided PEP), side 1: right[id]. */
static pepfap_q14_t *pep_slot(pepfap_pep_frame_t *f, int id, int side)
{
    if (id < 0 || id >= PEPFAP_NUM_PEPS)
        return NULL;
    if (side == 0)
        return &f->value[id];
    if (side == 1 && id < PEPFAP_NUM_SIDED_PEPS)
        return &f->right[id];
    return NULL;
}

ED_EXPORT(ed_num_peps) int ed_num_peps(void) { return PEPFAP_NUM_PEPS; }
ED_EXPORT(ed_num_sided_peps) int ed_num_sided_peps(void) { return PEPFAP_NUM_SIDED_PEPS; }
ED_EXPORT(ed_pep_label) const char *ed_pep_label(int id) { return pepfap_pep_label((pepfap_pep_id_t)id); }
ED_EXPORT(ed_pep_meaning) const char *ed_pep_meaning(int id) { return pepfap_pep_meaning((pepfap_pep_id_t)id); }

ED_EXPORT(ed_pep_set) int ed_pep_set(int id, int side, int q)
{
    pepfap_q14_t *slot = pep_slot(&ed_pep, id, side);
    if (!slot || q < -PEPFAP_Q14_ONE || q > PEPFAP_Q14_ONE)
        return PEPFAP_ERR_ARG;
    *slot = (pepfap_q14_t)q;
    return PEPFAP_OK;
}

ED_EXPORT(ed_pep_get) int ed_pep_get(int id, int side)
{
    pepfap_q14_t *slot = pep_slot(&ed_pep, id, side);
    return slot ? *slot : 0;
}

ED_EXPORT(ed_coupled_get) int ed_coupled_get(int id, int side)
{
    pepfap_q14_t *slot = pep_slot(&ed_coupled, id, side);
    return slot ? *slot : 0;
}

ED_EXPORT(ed_pep_reset) void ed_pep_reset(void) { memset(&ed_pep, 0, sizeof ed_pep); }

/* Coupling then mapping, exactly as firmware calls it. options: PEPFAP_SYMMETRY | PEPFAP_COUPLING. */
ED_EXPORT(ed_update) int ed_update(unsigned options)
{
    pepfap_err_t err = pepfap_pep_couple(&ed_pep, options, &ed_coupled);
    if (err < 0)
        return err;
    return pep_to_fap(&ed_pep, options, &ed_fap);
}

/* ---- expressions ---------------------------------------------------------------------------- */
/* Every expression compiled in: the paper's 8 (ids 0..7), then the user presets of
 * tables/expressions.csv. The count is also the id of the next new preset. */
ED_EXPORT(ed_num_expressions) int ed_num_expressions(void) { return (int)pepfap_expression_count(); }
/* Ids below this are the paper's rows, which the table generator does not let a row replace. */
ED_EXPORT(ed_num_paper_expressions) int ed_num_paper_expressions(void) { return PEPFAP_NUM_EXPRESSIONS; }
ED_EXPORT(ed_expression_name) const char *ed_expression_name(int id) { return pepfap_expression_name((pepfap_expression_id_t)id); }

/* Loads (1 - weight_b) * a + weight_b * b at intensity into the sliders' PEPs. */
ED_EXPORT(ed_load_blend) int ed_load_blend(int a, int b, int weight_b, int intensity)
{
    pepfap_pep_frame_t f;
    pepfap_err_t err;
    if (weight_b < 0 || weight_b > PEPFAP_Q14_ONE || intensity < 0 || intensity > PEPFAP_Q14_ONE)
        return PEPFAP_ERR_ARG;
    err = pepfap_expression_blend((pepfap_expression_id_t)a, (pepfap_expression_id_t)b, (pepfap_q14_t)weight_b,
                                  (pepfap_q14_t)intensity, &f);
    if (err >= 0)
        ed_pep = f;
    return err;
}

/* ---- FAPs ----------------------------------------------------------------------------------- */
ED_EXPORT(ed_num_faps) int ed_num_faps(void) { return PEPFAP_NUM_FAPS; }
ED_EXPORT(ed_fap_value) int ed_fap_value(unsigned n) { return n >= 1u && n <= PEPFAP_NUM_FAPS ? (int)ed_fap.value[n - 1u] : 0; }
ED_EXPORT(ed_fap_masked) int ed_fap_masked(unsigned n) { return pepfap_fap_is_set(&ed_fap, n); }
ED_EXPORT(ed_fap_name) const char *ed_fap_name(unsigned n) { return pepfap_fap_name(n); }
ED_EXPORT(ed_fap_direction) const char *ed_fap_direction(unsigned n) { return pepfap_fap_direction(n); }

ED_EXPORT(ed_fap_unit) const char *ed_fap_unit(unsigned n)
{
    pepfap_fap_info_t info;
    if (pepfap_fap_info(n, &info) != PEPFAP_OK)
        return NULL;
    return pepfap_unit_name((pepfap_unit_t)info.unit);
}

/* Import: the page replaces the shown frame by one read from a .fap file. */
ED_EXPORT(ed_fap_clear) void ed_fap_clear(void) { pepfap_fap_clear(&ed_fap); }

ED_EXPORT(ed_fap_set) int ed_fap_set(unsigned n, int value)
{
    int32_t lo, hi, v = value;
    if (n < 3u || pepfap_fap_limits(n, &lo, &hi) != PEPFAP_OK)
        return PEPFAP_ERR_ARG;
    if (v < lo || v > hi) {
        pepfap_fap_set(&ed_fap, n, v < lo ? lo : hi);
        return PEPFAP_CLAMPED;
    }
    pepfap_fap_set(&ed_fap, n, v);
    return PEPFAP_OK;
}

ED_EXPORT(ed_strerror) const char *ed_strerror(int err) { return pepfap_strerror((pepfap_err_t)err); }

/* ---- exports -------------------------------------------------------------------------------- */
/* The shown frame as a one-frame .fap file, written as tools/pepfap/fapfile.c writes it (A.3 of
 * the .fap notes): "2.1 NAME 25 1", the 68-token mask (FAP 1/2 never flagged), then frame number 0
 * and the flagged values. NAME is ed_in[0 .. name_len-1]. */
ED_EXPORT(ed_fap_text) int ed_fap_text(unsigned name_len)
{
    ed_text_t t = {0, 0};
    char name[64];
    unsigned n, i, k = 0;
    for (i = 0; i < name_len && i < ED_IN_SIZE && k + 1u < sizeof name; i++) {
        char c = ed_in[i];
        if (c > ' ' && c < 127 && c != '#') /* one printable token */
            name[k++] = c;
    }
    name[k] = '\0';
    put_str(&t, "2.1 ");
    put_str(&t, k ? name : "pepfap");
    put_str(&t, " 25 1\n");
    for (n = 1; n <= PEPFAP_NUM_FAPS; n++) {
        put_str(&t, n >= 3u && pepfap_fap_is_set(&ed_fap, n) ? "1" : "0");
        put_str(&t, n < PEPFAP_NUM_FAPS ? " " : "\n");
    }
    put_str(&t, "0");
    for (n = 3; n <= PEPFAP_NUM_FAPS; n++) {
        if (pepfap_fap_is_set(&ed_fap, n)) {
            put_str(&t, " ");
            put_long(&t, (long)ed_fap.value[n - 1u]);
        }
    }
    put_str(&t, "\n");
    return text_result(&t);
}

/* Notes on the last export (ed_export_notes): what the text could not say exactly. */
#define ED_NOTE_SIDES_DIFFER 1u  /* a tables row has one value per PEP: the right side was dropped */
#define ED_NOTE_APPROX 2u        /* a script value is 1/16384 off: its parser reads 4 decimals */
#define ED_NOTE_TOO_LONG 4u      /* the script line is longer than the demo's 120 characters */
static unsigned ed_notes;

ED_EXPORT(ed_export_notes) unsigned ed_export_notes(void) { return ed_notes; }

/* The Q14 the serial demo's script parser gives for v/10^4 (examples/serial_demo/script.c,
 * parse_value): round(v * 16384 / 10^4), half up on the magnitude. */
static uint32_t script_q14(uint32_t v) { return (v * 16384u + 5000u) / 10000u; }

/* A value for the script: the shortest decimal of at most 4 digits that the script parser reads
 * back as q. Not every Q14 has one (a step of 1e-4 is 1.6384 Q14 units): then the nearest, and
 * ED_NOTE_APPROX is set. */
static void put_script_value(ed_text_t *t, int32_t q)
{
    uint32_t m = (uint32_t)(q < 0 ? -q : q), pow10 = 1, c = 0, v, best = 0;
    int k;
    for (k = 0; k <= 4; k++, pow10 *= 10u) {
        c = (m * pow10 + 8192u) / 16384u;
        if (script_q14(c * (10000u / pow10)) == m)
            break;
    }
    if (k > 4) { /* no exact decimal: nearest 4-digit value */
        k = 4;
        pow10 = 10000u;
        for (v = m * 10000u / 16384u, best = v; v <= m * 10000u / 16384u + 1u; v++)
            if ((script_q14(v) > m ? script_q14(v) - m : m - script_q14(v)) <
                (script_q14(best) > m ? script_q14(best) - m : m - script_q14(best)))
                best = v;
        c = best;
        ed_notes |= ED_NOTE_APPROX;
    }
    put_fixed(t, q < 0, c, pow10, k);
}

/* For tests: a value as the script line writes it. */
ED_EXPORT(ed_format_script_value) int ed_format_script_value(int q)
{
    ed_text_t t = {0, 0};
    if (q < -PEPFAP_Q14_ONE || q > PEPFAP_Q14_ONE)
        return PEPFAP_ERR_ARG;
    ed_notes = 0;
    put_script_value(&t, (int32_t)q);
    return text_result(&t);
}

/* Milliseconds as seconds with up to 3 decimals ("0.5", "1", "0.125"). */
static void put_seconds(ed_text_t *t, uint32_t ms)
{
    char buf[5];
    int k = 3;
    uint32_t f = ms % 1000u;
    put_long(t, (long)(ms / 1000u));
    if (f == 0u)
        return;
    while (f % 10u == 0u)
        f /= 10u, k--;
    buf[k] = '\0';
    for (; k > 0; k--, f /= 10u)
        buf[k - 1] = (char)('0' + (int)(f % 10u));
    put_str(t, ".");
    put_str(t, buf);
}

/* One line of the serial demo's expression script (examples/serial_demo/README.md) that moves to
 * the current state in in_ms and holds it for hold_ms:
 *   kind 1: "expr A K", kind 2: "blend A B W K" (the preset controls, when the sliders still hold
 *   exactly what they loaded: the demo then calls the same pepfap_expression_blend());
 *   kind 0: "pep 1.1=... 3.2=..." with every non-zero PEP ("1.1l=... 1.1r=..." without symmetry
 *   where the sides differ), or "neutral". a, b: expression ids; w, k: Q14 weight and intensity. */
ED_EXPORT(ed_script_line) int ed_script_line(unsigned options, int kind, int a, int b, int w, int k,
                                             unsigned in_ms, unsigned hold_ms)
{
    ed_text_t t = {0, 0};
    int id, any = 0;
    const char *na = pepfap_expression_name((pepfap_expression_id_t)a);
    const char *nb = pepfap_expression_name((pepfap_expression_id_t)b);
    ed_notes = 0;
    if (kind == 1 && na) {
        put_str(&t, "expr ");
        put_str(&t, na);
        if (k != PEPFAP_Q14_ONE) {
            put_str(&t, " ");
            put_script_value(&t, k);
        }
    } else if (kind == 2 && na && nb) {
        put_str(&t, "blend ");
        put_str(&t, na);
        put_str(&t, " ");
        put_str(&t, nb);
        put_str(&t, " ");
        put_script_value(&t, w);
        if (k != PEPFAP_Q14_ONE) {
            put_str(&t, " ");
            put_script_value(&t, k);
        }
    } else {
        for (id = 0; id < PEPFAP_NUM_PEPS; id++) {
            /* "1.1l=.. 1.1r=.." only where the sides differ: a sided assignment makes the demo
             * play without symmetry, and "1.1=v" sets both sides alike. */
            int sided = id < PEPFAP_NUM_SIDED_PEPS && !(options & PEPFAP_SYMMETRY) &&
                        ed_pep.right[id] != ed_pep.value[id];
            int side;
            for (side = 0; side <= sided; side++) {
                int32_t q = side ? ed_pep.right[id] : ed_pep.value[id];
                if (q == 0)
                    continue;
                put_str(&t, any ? " " : "pep ");
                put_str(&t, pepfap_pep_label((pepfap_pep_id_t)id));
                if (sided)
                    put_str(&t, side ? "r" : "l");
                put_str(&t, "=");
                put_script_value(&t, q);
                any = 1;
            }
        }
        if (!any)
            put_str(&t, "neutral");
    }
    put_str(&t, " in ");
    put_seconds(&t, in_ms);
    put_str(&t, " hold ");
    put_seconds(&t, hold_ms);
    if (t.len > 120u)
        ed_notes |= ED_NOTE_TOO_LONG;
    return text_result(&t);
}

/* The current sliders as a row of tables/expressions.csv ("id,name,p1.1,...,p4.2,source"), values
 * before coupling as in paper Table 4, each the shortest decimal that the table generator reads
 * back as the same Q14 (same rounding rule as q14_parse()). One value per PEP: with symmetry off
 * the left side is written, and ED_NOTE_SIDES_DIFFER says whether that lost anything.
 * ed_in[0 .. name_len-1] is the name. */
ED_EXPORT(ed_table_row) int ed_table_row(int row_id, unsigned name_len, unsigned options)
{
    ed_text_t t = {0, 0};
    unsigned i;
    int id;
    char name[24];
    for (i = 0; i < name_len && i < ED_IN_SIZE && i + 1u < sizeof name; i++)
        name[i] = ed_in[i];
    name[i] = '\0';
    ed_notes = 0;
    if (!(options & PEPFAP_SYMMETRY))
        for (id = 0; id < PEPFAP_NUM_SIDED_PEPS; id++)
            if (ed_pep.right[id] != ed_pep.value[id])
                ed_notes |= ED_NOTE_SIDES_DIFFER;
    put_long(&t, row_id);
    put_str(&t, ",");
    put_str(&t, name);
    for (id = 0; id < PEPFAP_NUM_PEPS; id++) {
        put_str(&t, ",");
        put_q14(&t, ed_pep.value[id]);
    }
    put_str(&t, ",user preset exported by the pepfap expression editor (PEPs before coupling)\n");
    return text_result(&t);
}

/* The face, as SVG text: the same drawing as `pepfap render` (tools/pepfap/face.c). */
ED_EXPORT(ed_render_svg) int ed_render_svg(void)
{
#ifdef EDITOR_HAVE_FACE
    face_style_t style;
    long n;
    face_style_default(&style); /* the style of `pepfap render -o face.svg`: the same bytes */
    n = face_svg(&ed_fap, &style, ed_out, ED_OUT_SIZE);
    return (int)n;
#else
    ed_text_t t = {0, 0};
    put_str(&t, "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 200 240\">"
                "<text x=\"100\" y=\"120\" text-anchor=\"middle\">renderer not built in</text></svg>");
    return text_result(&t);
#endif
}
