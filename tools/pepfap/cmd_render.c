/* SPDX-License-Identifier: Zlib */
/*
 * pepfap render: the preview face (face.c) as one SVG frame, a labelled contact sheet, or a
 * self-contained HTML page that plays a whole .fap file at its frame rate.
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cmds.h"
#include "face.h"
#include "face3d.h"
#include "raster.h"
#include "fapfile.h"
#include "frames_in.h"
#include "outfile.h"
#include "pepargs.h"
#include "pepfap.h"

#define CMD "pepfap render"

static const char usage_text[] =
    "usage: pepfap render [OPTIONS] [FILE] [-o OUT]\n"
    "\n"
    "Draws a front view of the face moved by FAPs (with a side-profile inset for the forward\n"
    "motions of the lips and jaw).\n"
    "\n"
    "input (one of):\n"
    "  FILE                  a .fap file or an MPEG-4 FBA stream (.fba, told apart by its\n"
    "                        start code), '-' = stdin\n"
    "  PEP options           the face of pep_to_fap() for the PEPs below\n"
    "  (neither)             --sheet: the eight expressions of the paper's Table 4;\n"
    "                        --html: a tour of them; otherwise the neutral face\n"
    "\n"
    "output (SVG of one frame unless one of these is given):\n"
    "  -o, --output OUT      where to write ('-' = stdout, the default)\n"
    "  --frame N             the frame of FILE to draw (default 0)\n"
    "  --sheet               a labelled contact sheet: every Nth frame of FILE\n"
    "  --pep-sheet           a contact sheet of each PEP alone at +1 and -1 (both sides;\n"
    "                        --no-coupling shows the PEP without its secondaries)\n"
    "  --every N             frame step of the sheet (default 1)\n"
    "  --columns N           faces per row of the sheet (default 4)\n"
    "  --html                a self-contained HTML page that plays every frame of FILE at its\n"
    "                        frame rate, with play/pause and a scrubber\n"
    "\n"
    "more:\n"
    "  --fps R               frame rate of the animation (default: the file's or stream's)\n"
    "  --hold                a FAP not flagged in a frame keeps its previous value (as a stream\n"
    "                        decoder does); default: it is 0 in that frame (as Xface plays it)\n"
    "  --label TEXT          label of a single frame\n"
    "  --scale S             size factor of the picture (default 1; 1 = 232 x 244, --3d: 300 x 330)\n"
    "  --no-profile          leave out the side-profile inset\n"
    "  --3d                  the 3-D head (face3d/) instead, software-rendered to a PNG: one\n"
    "                        frame, or with --sheet the sheet (labels, title); not with --html\n"
    "  --yaw DEG, --pitch DEG, --zoom Z\n"
    "                        the 3-D view (default 32, 6, 1.2: a 3/4 view from a little above;\n"
    "                        yaw > 0 shows the face's left side)\n"
    "  -h, --help            this text\n"
    "\n"
    "PEP options (as for pepfap fap):\n";

typedef struct {
    const char *out_path;
    const char *file;
    const char *label;
    long frame;
    long every;
    long columns;
    double fps;
    float scale;
    int sheet, html, hold, profile, pep_sheet;
    int threed;
    face3d_view_t view;
    int peps_given; /* a PEP option was given: draw pep_to_fap() of peps */
    pepargs_t peps;
} render_opts_t;

/* The frames to draw, whatever the input was. */
typedef struct {
    pepfap_fap_frame_t *frames;
    char (*labels)[100];
    size_t count;
    double fps;
    char name[256];
    int labels_in_animation; /* the labels say more than the frame number (the preset tour) */
} frames_t;

static void frames_free(frames_t *f)
{
    free(f->frames);
    free(f->labels);
    f->frames = NULL;
    f->labels = NULL;
    f->count = 0;
}

static int usage_error(const char *fmt, const char *arg)
{
    fputs(CMD ": ", stderr);
    fprintf(stderr, fmt, arg);
    fputs(" (try '" CMD " --help')\n", stderr);
    return 2;
}

/* Option numbers: the strict parsers of outfile.h (digits and one point only: no sign, no
 * spaces, no hex, no exponent, no nan/inf, no trailing junk), a message from them on failure. */
static int parse_long(const char *opt, const char *s, long lo, long hi, long *out)
{
    unsigned long v;
    if (parse_count(CMD, opt, s, (unsigned long)lo, (unsigned long)hi, &v) != 0)
        return -1;
    *out = (long)v;
    return 0;
}

/* The same for a decimal; a leading '-' only where lo < 0 (degrees). */
static int parse_double(const char *opt, const char *s, double lo, double hi, double *out)
{
    double v;
    if (s && s[0] == '-' && lo < 0.0) {
        if (parse_seconds(CMD, opt, s + 1, 0.0, -lo, &v) != 0)
            return -1;
        *out = -v;
        return 0;
    }
    if (parse_seconds(CMD, opt, s, lo < 0.0 ? 0.0 : lo, hi, &v) != 0)
        return -1;
    *out = v;
    return 0;
}

/* ---- input ----------------------------------------------------------------------------------- */

/* Every FAP coded so far stays masked, so that a held value (decoder, --hold) is drawn. */
static void accumulate_masks(frames_t *f)
{
    size_t k, b;
    for (k = 1; k < f->count; k++)
        for (b = 0; b < PEPFAP_MASK_BYTES; b++)
            f->frames[k].mask[b] = (uint8_t)(f->frames[k].mask[b] | f->frames[k - 1].mask[b]);
}

static int label_frames(frames_t *f)
{
    size_t k;
    f->labels = calloc(f->count ? f->count : 1, sizeof *f->labels);
    if (!f->labels) {
        fputs(CMD ": out of memory\n", stderr);
        return -1;
    }
    for (k = 0; k < f->count; k++)
        snprintf(f->labels[k], sizeof f->labels[k], "frame %zu  %.2f s", k, (double)k / f->fps);
    return 0;
}

static int frames_alloc(frames_t *out, size_t count, double fps)
{
    out->frames = calloc(count, sizeof *out->frames);
    out->count = count;
    out->fps = fps;
    if (!out->frames || label_frames(out) != 0) {
        fputs(CMD ": out of memory\n", stderr);
        return -1;
    }
    return 0;
}

static int pep_frame(const pepfap_pep_frame_t *pep, unsigned options, pepfap_fap_frame_t *out)
{
    pepfap_err_t r = pep_to_fap(pep, options, out);
    if (r < 0) {
        fprintf(stderr, CMD ": pep_to_fap: %s\n", pepfap_strerror(r));
        return -1;
    }
    return 0;
}

/* Expression e of Table 4 at an intensity in [0, 1]. */
static int expression_frame(pepfap_expression_id_t e, double intensity, unsigned options, pepfap_fap_frame_t *out)
{
    pepfap_pep_frame_t pep;
    pepfap_q14_t q = (pepfap_q14_t)(intensity * 16384.0 + 0.5);
    if (pepfap_expression_pep(e, q, &pep) < 0) {
        fputs(CMD ": pepfap_expression_pep failed\n", stderr);
        return -1;
    }
    return pep_frame(&pep, options, out);
}

/* The eight expressions of Table 4 at full intensity, one frame each. */
static int load_presets(unsigned options, frames_t *out)
{
    int e;
    if (frames_alloc(out, PEPFAP_NUM_EXPRESSIONS, 1.0) != 0)
        return -1;
    snprintf(out->name, sizeof out->name, "the eight expressions of the paper's Table 4 (pep_to_fap)");
    for (e = 0; e < PEPFAP_NUM_EXPRESSIONS; e++) {
        if (expression_frame((pepfap_expression_id_t)e, 1.0, options, &out->frames[e]) != 0)
            return -1;
        snprintf(out->labels[e], sizeof out->labels[e], "%s", pepfap_expression_name((pepfap_expression_id_t)e));
    }
    return 0;
}

/* Each PEP alone at +1 and at -1 (both sides). */
static int load_pep_sheet(unsigned options, frames_t *out)
{
    int id, s;
    size_t k = 0;
    if (frames_alloc(out, 2 * PEPFAP_NUM_PEPS, 1.0) != 0)
        return -1;
    snprintf(out->name, sizeof out->name, "each PEP alone at +1 and -1 (pep_to_fap)");
    for (id = 0; id < PEPFAP_NUM_PEPS; id++) {
        for (s = 1; s >= -1; s -= 2, k++) {
            pepfap_pep_frame_t pep;
            memset(&pep, 0, sizeof pep);
            pep.value[id] = (pepfap_q14_t)(s * PEPFAP_Q14_ONE);
            if (id < PEPFAP_NUM_SIDED_PEPS)
                pep.right[id] = pep.value[id];
            if (pep_frame(&pep, options, &out->frames[k]) != 0)
                return -1;
            snprintf(out->labels[k], sizeof out->labels[k], "PEP %s = %+d",
                     pepfap_pep_label((pepfap_pep_id_t)id), s);
        }
    }
    return 0;
}

/* A tour for --html: each expression ramps in over 0.5 s, holds 1 s and ramps out (25 fps). */
#define TOUR_RAMP 12
#define TOUR_HOLD 25
static int load_tour(unsigned options, frames_t *out)
{
    const size_t per = 2 * TOUR_RAMP + TOUR_HOLD;
    size_t k = 0;
    int e, j;
    if (frames_alloc(out, (PEPFAP_NUM_EXPRESSIONS - 1) * per, 25.0) != 0)
        return -1;
    snprintf(out->name, sizeof out->name, "a tour of the paper's Table 4 expressions (pep_to_fap)");
    out->labels_in_animation = 1;
    for (e = 1; e < PEPFAP_NUM_EXPRESSIONS; e++) {
        for (j = 0; j < (int)per; j++, k++) {
            double t = j < TOUR_RAMP ? (double)j / TOUR_RAMP
                       : j < TOUR_RAMP + TOUR_HOLD ? 1.0 : (double)(per - 1 - (size_t)j) / TOUR_RAMP;
            if (expression_frame((pepfap_expression_id_t)e, t, options, &out->frames[k]) != 0)
                return -1;
            snprintf(out->labels[k], sizeof out->labels[k], "%s %.2f",
                     pepfap_expression_name((pepfap_expression_id_t)e), t);
        }
    }
    return 0;
}

/* A .fap file, PEP track or FBA stream (frames_in.h: a stream is decoded as a receiver would,
 * dropped frames are reported and skipped). */
static int load_file(const char *path, int hold, frames_t *out)
{
    frames_in_opts_t fo;
    fapfile_t file;
    memset(&fo, 0, sizeof fo);
    fo.hold = hold;
    fo.diag = stderr;
    fo.cmd = CMD;
    fo.warn_drops = 10;
    fo.empty_what = "neither a .fap file nor an FBA stream";
    fo.no_frames = "no frames decoded";
    if (frames_in_load(path, &fo, &file) != 0)
        return -1;
    out->frames = file.frames; /* ownership moves to out */
    out->count = file.count;
    out->fps = file.frame_rate > 0.0 ? file.frame_rate : 25.0;
    snprintf(out->name, sizeof out->name, "%s", fo.is_stream ? "FBA stream" : file.name);
    if (hold)
        accumulate_masks(out); /* a stream's frames hold their values already (frames_in.h) */
    return label_frames(out);
}

static int load_input(const render_opts_t *o, frames_t *out)
{
    memset(out, 0, sizeof *out);
    if (o->peps_given) {
        if (frames_alloc(out, 1, 25.0) != 0)
            return -1;
        snprintf(out->name, sizeof out->name, "%s", o->peps.source);
        snprintf(out->labels[0], sizeof out->labels[0], "%s", o->peps.source);
        return pep_frame(&o->peps.pep, o->peps.options, &out->frames[0]);
    }
    if (!o->file) {
        if (o->pep_sheet)
            return load_pep_sheet(o->peps.options, out);
        if (o->sheet)
            return load_presets(o->peps.options, out);
        if (o->html)
            return load_tour(o->peps.options, out);
        if (frames_alloc(out, 1, 25.0) != 0)
            return -1;
        pepfap_fap_clear(&out->frames[0]);
        snprintf(out->name, sizeof out->name, "neutral");
        snprintf(out->labels[0], sizeof out->labels[0], "neutral");
        return 0;
    }
    return load_file(o->file, o->hold, out);
}

/* ---- output ---------------------------------------------------------------------------------- */

/* One face as text (heap); NULL on failure. */
static char *face_text(const pepfap_fap_frame_t *frame, const face_style_t *style)
{
    long n = face_svg(frame, style, NULL, 0);
    char *buf;
    if (n < 0 || !(buf = malloc((size_t)n + 1u)))
        return NULL;
    if (face_svg(frame, style, buf, (size_t)n + 1u) != n) {
        free(buf);
        return NULL;
    }
    return buf;
}

static float face_width(const render_opts_t *o)
{
    return (float)(o->profile ? FACE_WIDTH : FACE_WIDTH_NO_PROFILE);
}

static int write_single(FILE *out, const render_opts_t *o, const frames_t *f)
{
    face_style_t style;
    char *svg;
    int r;
    if ((size_t)o->frame >= f->count) {
        fprintf(stderr, CMD ": --frame %ld: the input has %zu frame%s\n", o->frame, f->count,
                f->count == 1 ? "" : "s");
        return -1;
    }
    face_style_default(&style);
    style.scale = o->scale;
    style.profile = o->profile;
    style.label = o->label;
    svg = face_text(&f->frames[o->frame], &style);
    if (!svg)
        return -1;
    r = fputs(svg, out) < 0 ? -1 : 0;
    free(svg);
    return r;
}

/* A character that is not UTF-8 is written as '?'; else its bytes; returns how many it used. */
static size_t put_utf8_char(FILE *out, const char *s)
{
    size_t n = face_utf8_len(s);
    if (n == 0) {
        fputc('?', out);
        return 1;
    }
    fwrite(s, 1, n, out);
    return n;
}

static void put_xml_escaped(FILE *out, const char *s)
{
    for (; *s; s++) {
        if ((unsigned char)*s >= 0x80u)
            s += put_utf8_char(out, s) - 1u;
        else if (*s == '&')
            fputs("&amp;", out);
        else if (*s == '<')
            fputs("&lt;", out);
        else if (*s == '>')
            fputs("&gt;", out);
        else if (*s == '"')
            fputs("&quot;", out);
        else if ((unsigned char)*s >= 0x20u)
            fputc(*s, out);
    }
}

/* A grid of faces (every o->every-th frame), each with its label, under a title. */
static int write_sheet(FILE *out, const render_opts_t *o, const frames_t *f, const char *title)
{
    const float title_h = 28.0f * o->scale;
    float cell_w = face_width(o) * o->scale, cell_h = (float)FACE_HEIGHT * o->scale;
    size_t n = (f->count + (size_t)o->every - 1u) / (size_t)o->every;
    size_t cols = n < (size_t)o->columns ? n : (size_t)o->columns;
    size_t rows = (n + cols - 1u) / cols;
    size_t i;
    fprintf(out, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
                 "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%g\" height=\"%g\" viewBox=\"0 0 %g %g\">\n"
                 "<rect width=\"100%%\" height=\"100%%\" fill=\"#fff\"/>\n"
                 "<text x=\"%g\" y=\"%g\" font-family=\"sans-serif\" font-size=\"%g\" text-anchor=\"middle\" fill=\"#222\">",
            (double)(cell_w * (float)cols), (double)(cell_h * (float)rows + title_h),
            (double)(cell_w * (float)cols), (double)(cell_h * (float)rows + title_h),
            (double)(cell_w * (float)cols / 2.0f), (double)(19.0f * o->scale), (double)(15.0f * o->scale));
    put_xml_escaped(out, title);
    fputs("</text>\n", out);
    for (i = 0; i < n; i++) {
        size_t k = i * (size_t)o->every;
        face_style_t style;
        char id[24];
        char *g;
        face_style_default(&style);
        snprintf(id, sizeof id, "c%zu", i);
        style.id = id;
        style.standalone = 0;
        style.scale = o->scale;
        style.profile = o->profile;
        style.label = f->labels[k];
        style.x = cell_w * (float)(i % cols);
        style.y = title_h + cell_h * (float)(i / cols);
        g = face_text(&f->frames[k], &style);
        if (!g)
            return -1;
        fputs(g, out);
        fputc('\n', out);
        free(g);
    }
    fputs("</svg>\n", out);
    return 0;
}

/* A JavaScript string literal: safe inside <script> (no "</"), one line. */
static void put_js_string(FILE *out, const char *s)
{
    fputc('"', out);
    for (; *s; s++) {
        if (*s == '"' || *s == '\\')
            fprintf(out, "\\%c", *s);
        else if (*s == '\n')
            fputs("\\n", out);
        else if (*s == '<' && s[1] == '/')
            fputs("<\\/", out), s++;
        else if ((unsigned char)*s >= 0x80u)
            s += put_utf8_char(out, s) - 1u;
        else if ((unsigned char)*s >= 0x20u)
            fputc(*s, out);
    }
    fputc('"', out);
}

static const char html_head[] =
    "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>";
static const char html_style[] =
    "</title>\n<style>\n"
    "body{font-family:sans-serif;margin:16px;color:#222;background:#fafafa}\n"
    "#face svg{display:block;background:#fff;border:1px solid #ddd;border-radius:4px}\n"
    "#bar{display:flex;align-items:center;gap:10px;margin-top:8px}\n"
    "#scrub{flex:1}\n#info{font-variant-numeric:tabular-nums;min-width:12em}\n"
    "button{min-width:5em}\n"
    "</style>\n</head>\n<body>\n<h1 style=\"font-size:16px\">";
/* The player: the frames are lists of lines of SVG text (each distinct line stored once: hair,
 * neck and most features do not change from frame to frame). The frame shown follows the clock
 * at the file's frame rate, and loops. */
static const char html_player[] =
    "function svg(k){var f=F[k],s=[];for(var j=0;j<f.length;j++)s.push(L[f[j]]);return s.join('\\n');}\n"
    "function show(k){cur=k;box.innerHTML=SVG0+svg(k)+'</svg>';scrub.value=k;"
    "info.textContent='frame '+k+' / '+(F.length-1)+'   '+(k/FPS).toFixed(2)+' s';}\n"
    "function tick(){if(!playing)return;var now=performance.now();if(t0===null)t0=now-cur*1000/FPS;"
    "var k=Math.floor((now-t0)*FPS/1000);if(k>=F.length){t0=now;k=0;}"
    "if(k!==cur)show(k);timer=setTimeout(tick,Math.max(4,500/FPS));}\n"
    "function play(on){playing=on;btn.textContent=on?'Pause':'Play';t0=null;clearTimeout(timer);"
    "if(on)tick();}\n"
    "var box=document.getElementById('face'),scrub=document.getElementById('scrub'),"
    "info=document.getElementById('info'),btn=document.getElementById('play'),"
    "cur=0,t0=null,playing=false,timer=0;\n"
    "scrub.max=F.length-1;scrub.addEventListener('input',function(){play(false);show(+scrub.value);});\n"
    "btn.addEventListener('click',function(){play(!playing);});\n"
    "document.addEventListener('keydown',function(e){if(e.key===' '){e.preventDefault();play(!playing);}"
    "else if(e.key==='ArrowRight'){play(false);show(Math.min(cur+1,F.length-1));}"
    "else if(e.key==='ArrowLeft'){play(false);show(Math.max(cur-1,0));}});\n"
    "show(0);play(F.length>1);\n";

/* Distinct lines of all frames (a small open-addressing hash set). */
typedef struct {
    char **line;    /* distinct lines, in order of first use */
    size_t count, cap;
    size_t *slot;   /* hash table of indexes + 1 (0 = empty), size 2 * cap */
} line_set_t;

static size_t hash_line(const char *s, size_t n)
{
    size_t h = 2166136261u;
    while (n--)
        h = (h ^ (unsigned char)*s++) * 16777619u;
    return h;
}

/* Index of line s[0..n) in the set, adding it if new; (size_t)-1 when out of memory. */
static size_t line_index(line_set_t *set, const char *s, size_t n)
{
    size_t h, i;
    if (set->count * 2 >= set->cap) {
        size_t new_cap = set->cap ? 2 * set->cap : 1024, k;
        char **lines = realloc(set->line, new_cap * sizeof *lines);
        size_t *slots = calloc(2 * new_cap, sizeof *slots);
        if (!lines || !slots) {
            free(slots);
            if (lines)
                set->line = lines;
            return (size_t)-1;
        }
        set->line = lines;
        free(set->slot);
        set->slot = slots;
        set->cap = new_cap;
        for (k = 0; k < set->count; k++) {
            i = hash_line(lines[k], strlen(lines[k])) % (2 * new_cap);
            while (slots[i])
                i = (i + 1) % (2 * new_cap);
            slots[i] = k + 1;
        }
    }
    i = (h = hash_line(s, n)) % (2 * set->cap);
    (void)h;
    while (set->slot[i]) {
        const char *l = set->line[set->slot[i] - 1];
        if (strncmp(l, s, n) == 0 && l[n] == '\0')
            return set->slot[i] - 1;
        i = (i + 1) % (2 * set->cap);
    }
    set->line[set->count] = malloc(n + 1);
    if (!set->line[set->count])
        return (size_t)-1;
    memcpy(set->line[set->count], s, n);
    set->line[set->count][n] = '\0';
    set->slot[i] = set->count + 1;
    return set->count++;
}

static int write_html(FILE *out, const render_opts_t *o, const frames_t *f, const char *title)
{
    line_set_t set;
    size_t k;
    int r = -1;
    float w = face_width(o), scale = o->scale * 2.0f;
    double fps = o->fps > 0.0 ? o->fps : f->fps;
    char *g = NULL;

    memset(&set, 0, sizeof set);
    fputs(html_head, out);
    put_xml_escaped(out, title);
    fputs(html_style, out);
    put_xml_escaped(out, title);
    fprintf(out, "</h1>\n<div id=\"face\"></div>\n<div id=\"bar\"><button id=\"play\">Play</button>"
                 "<input id=\"scrub\" type=\"range\" min=\"0\" max=\"0\" value=\"0\" step=\"1\">"
                 "<span id=\"info\"></span></div>\n"
                 "<p style=\"color:#777;font-size:12px\">%zu frames at %g fps. Space: play/pause; "
                 "arrows: step. Written by pepfap render.</p>\n<script>\n",
            f->count, fps);
    fprintf(out, "var FPS=%g;\nvar SVG0='<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%g\" "
                 "height=\"%g\" viewBox=\"0 0 %g %d\">';\nvar F=[\n",
            fps, (double)(w * scale), (double)((float)FACE_HEIGHT * scale), (double)w, FACE_HEIGHT);
    for (k = 0; k < f->count; k++) {
        face_style_t style;
        const char *p;
        face_style_default(&style);
        style.id = "f";
        style.standalone = 0;
        style.profile = o->profile;
        if (f->labels_in_animation)
            style.label = f->labels[k];
        g = face_text(&f->frames[k], &style);
        if (!g)
            goto done;
        fputc('[', out);
        for (p = g; *p;) {
            size_t n = strcspn(p, "\n");
            size_t idx = line_index(&set, p, n);
            if (idx == (size_t)-1)
                goto done;
            fprintf(out, p == g ? "%zu" : ",%zu", idx);
            p += n;
            if (*p)
                p++;
        }
        fputs(k + 1 < f->count ? "],\n" : "]\n", out);
        free(g);
        g = NULL;
    }
    fputs("];\nvar L=[\n", out);
    for (k = 0; k < set.count; k++) {
        put_js_string(out, set.line[k]);
        fputs(k + 1 < set.count ? ",\n" : "\n", out);
    }
    fputs("];\n", out);
    fputs(html_player, out);
    fputs("</script>\n</body>\n</html>\n", out);
    r = 0;
done:
    free(g);
    for (k = 0; k < set.count; k++)
        free(set.line[k]);
    free(set.line);
    free(set.slot);
    if (r != 0)
        fputs(CMD ": out of memory\n", stderr);
    return r;
}

/* ---- the 3-D head (face3d/) ------------------------------------------------------------------ */

/* Draws frames (every o->every-th, or only o->frame when not a sheet) as one PNG: a grid of
 * labelled cells under a title (sheet), or a single head. Each cell is rendered at twice its size
 * and halved (anti-aliasing). */
static int write_3d(FILE *out, const render_opts_t *o, const frames_t *f, const char *title)
{
    static const uint8_t bg[3] = {246, 246, 248}, ink[3] = {34, 34, 34};
    const int cw = (int)(300.0f * o->scale + 0.5f), chh = (int)(330.0f * o->scale + 0.5f);
    const int label_h = (int)(24.0f * o->scale + 0.5f), font = o->scale >= 1.4f ? 3 : 2;
    int single = !o->sheet, title_h = single ? 0 : (int)(34.0f * o->scale + 0.5f);
    size_t n = single ? 1u : (f->count + (size_t)o->every - 1u) / (size_t)o->every;
    size_t cols = single ? 1u : (n < (size_t)o->columns ? n : (size_t)o->columns);
    size_t rows = (n + cols - 1u) / cols, i;
    int cell_h = chh + ((single && !o->label) ? 0 : label_h);
    int W = (int)cols * cw, H = title_h + (int)rows * cell_h;
    face3d_t *m = malloc(sizeof *m);
    uint8_t *big = malloc((size_t)(4 * cw * chh * 3)), *small = malloc((size_t)(cw * chh * 3));
    float *zbuf = malloc((size_t)(4 * cw * chh) * sizeof *zbuf);
    uint8_t *img = malloc((size_t)W * (size_t)H * 3u), *png = NULL;
    size_t len, k;
    int r = -1;

    if (!m || !big || !small || !zbuf || !img) {
        fputs(CMD ": out of memory\n", stderr);
        goto done;
    }
    if (single && (size_t)o->frame >= f->count) {
        fprintf(stderr, CMD ": --frame %ld: the input has %zu frame%s\n", o->frame, f->count,
                f->count == 1 ? "" : "s");
        goto done;
    }
    if (face3d_build(m) != 0) {
        fputs(CMD ": the 3-D head does not fit its arrays\n", stderr);
        goto done;
    }
    for (k = 0; k < (size_t)W * (size_t)H; k++)
        memcpy(img + 3 * k, bg, 3);
    if (!single) {
        int tf = font;
        while (tf > 1 && face3d_text_width(title, tf) > W - 8)
            tf--; /* a long title on a narrow sheet: smaller */
        face3d_text(img, W, H, (W - face3d_text_width(title, tf)) / 2, (title_h - 7 * tf) / 2, tf, title, ink);
    }
    for (i = 0; i < n; i++) {
        size_t fi = single ? (size_t)o->frame : i * (size_t)o->every;
        const char *label = single ? o->label : f->labels[fi];
        int x0 = (int)(i % cols) * cw, y0 = title_h + (int)(i / cols) * cell_h, y;
        face3d_deform(m, f->frames[fi].value, f->frames[fi].mask);
        for (k = 0; k < (size_t)(4 * cw * chh); k++)
            memcpy(big + 3 * k, bg, 3);
        face3d_raster(m, &o->view, big, zbuf, 2 * cw, 2 * chh);
        face3d_downsample(big, cw, chh, small);
        for (y = 0; y < chh; y++)
            memcpy(img + 3 * ((size_t)(y0 + y) * (size_t)W + (size_t)x0), small + 3 * (size_t)y * (size_t)cw, 3 * (size_t)cw);
        if (label)
            face3d_text(img, W, H, x0 + (cw - face3d_text_width(label, font)) / 2,
                        y0 + chh + (label_h - 7 * font) / 2 - (int)(4.0f * o->scale), font, label, ink);
    }
    len = face3d_png(NULL, 0, img, W, H);
    png = malloc(len);
    if (!png || face3d_png(png, len, img, W, H) != len) {
        fputs(CMD ": out of memory\n", stderr);
        goto done;
    }
    r = fwrite(png, 1, len, out) == len ? 0 : -1;
done:
    free(m);
    free(big);
    free(small);
    free(zbuf);
    free(img);
    free(png);
    return r;
}

/* ---- main ------------------------------------------------------------------------------------ */

/* An option with a number; 1 taken, 0 not one of them, 2 usage error (after a message). */
static int render_number(render_opts_t *o, const char *a, const char *v)
{
    long n;
    double d;
    int zoom = strcmp(a, "--zoom") == 0;
    if (strcmp(a, "--frame") == 0 || strcmp(a, "--every") == 0 || strcmp(a, "--columns") == 0) {
        long *dst = a[2] == 'f' ? &o->frame : a[2] == 'e' ? &o->every : &o->columns;
        if (parse_long(a, v, a[2] == 'f' ? 0 : 1, a[2] == 'c' ? 64 : 100000000L, &n) != 0)
            return 2;
        *dst = n;
    } else if (strcmp(a, "--fps") == 0) {
        if (parse_double(a, v, 0.01, 1000.0, &d) != 0)
            return 2;
        o->fps = d;
    } else if (strcmp(a, "--scale") == 0) {
        if (parse_double(a, v, 0.05, 20.0, &d) != 0)
            return 2;
        o->scale = (float)d;
    } else if (strcmp(a, "--yaw") == 0 || strcmp(a, "--pitch") == 0 || zoom) {
        if (parse_double(a, v, zoom ? 0.1 : -180.0, zoom ? 10.0 : 180.0, &d) != 0)
            return 2;
        if (zoom)
            o->view.zoom = (float)d;
        else if (a[2] == 'y')
            o->view.yaw_deg = (float)d;
        else
            o->view.pitch_deg = (float)d;
    } else
        return 0;
    return 1;
}

/* A switch; 1 taken, 0 not one of them. */
static int render_switch(render_opts_t *o, const char *a)
{
    if (strcmp(a, "--sheet") == 0)
        o->sheet = 1;
    else if (strcmp(a, "--pep-sheet") == 0)
        o->pep_sheet = o->sheet = 1;
    else if (strcmp(a, "--html") == 0)
        o->html = 1;
    else if (strcmp(a, "--hold") == 0)
        o->hold = 1;
    else if (strcmp(a, "--no-profile") == 0)
        o->profile = 0;
    else if (strcmp(a, "--3d") == 0)
        o->threed = 1;
    else
        return 0;
    return 1;
}

/* One argument (or an option and its value: *i moves on). -1 to go on, else the exit status. */
static int render_arg(render_opts_t *o, int argc, char **argv, int *i)
{
    const char *a = argv[*i];
    const char *v = *i + 1 < argc ? argv[*i + 1] : NULL;
    int r, p = pepargs_parse(&o->peps, argc, argv, i, "render");
    if (p < 0)
        return 2;
    if (p > 0) {
        /* --no-symmetry / --no-coupling alone only change how presets are computed */
        if (strcmp(a, "--no-symmetry") != 0 && strcmp(a, "--no-coupling") != 0)
            o->peps_given = 1;
        return -1;
    }
    if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
        fputs(usage_text, stdout);
        pepargs_usage(stdout);
        return 0;
    } else if (strcmp(a, "-o") == 0 || strcmp(a, "--output") == 0 || strcmp(a, "--label") == 0) {
        if (!v)
            return usage_error(a[2] == 'l' ? "%s needs a text" : "%s needs a file name", a);
        *(a[2] == 'l' ? &o->label : &o->out_path) = v;
        ++*i;
    } else if ((r = render_number(o, a, v)) != 0) {
        if (r == 2)
            return 2;
        ++*i;
    } else if (render_switch(o, a)) {
        return -1;
    } else if (a[0] == '-' && a[1] != '\0') {
        return usage_error("unknown option '%s'", a);
    } else {
        if (o->file)
            return usage_error("more than one input file ('%s')", a);
        o->file = a;
    }
    return -1;
}

/* The options; -1 to go on, else the exit status. */
static int render_parse(int argc, char **argv, render_opts_t *o)
{
    int i, r;
    memset(o, 0, sizeof *o);
    o->every = 1;
    o->columns = 4;
    o->scale = 1.0f;
    o->profile = 1;
    face3d_view_default(&o->view);
    pepargs_init(&o->peps);
    for (i = 1; i < argc; i++)
        if ((r = render_arg(o, argc, argv, &i)) >= 0)
            return r;
    if (o->sheet && o->html)
        return usage_error("%s", "--sheet and --html exclude each other");
    if (o->threed && o->html)
        return usage_error("%s", "--3d draws pictures (PNG), not an --html page: see pepfap editor / view");
    if (o->pep_sheet && (o->file || o->peps_given))
        return usage_error("%s", "--pep-sheet draws the PEPs itself: no FILE or PEP options");
    if (o->file && o->peps_given)
        return usage_error("give PEP options or a FILE ('%s'), not both", o->file);
    if (pepargs_finish(&o->peps, "render") != 0)
        return 2;
    if (o->file && outfile_is_input(o->out_path, &o->file, 1)) {
        fprintf(stderr, CMD ": the output '%s' is the input (refused; nothing was changed)\n", o->out_path);
        return 2;
    }
    return -1;
}

/* The picture, sheet or page of the frames into out. 0, or -1. */
static int render_write(FILE *out, const render_opts_t *o, const frames_t *frames)
{
    char title_buf[320];
    const char *title = frames->name;
    if (o->file) {
        const char *base = strrchr(o->file, '/');
        snprintf(title_buf, sizeof title_buf, "%s (%s)", base ? base + 1 : o->file, frames->name);
        title = title_buf;
    }
    if (o->threed)
        return write_3d(out, o, frames, title);
    if (o->sheet)
        return write_sheet(out, o, frames, title);
    if (o->html)
        return write_html(out, o, frames, title);
    return write_single(out, o, frames);
}

static int render_run(const render_opts_t *o)
{
    frames_t frames;
    outfile_t of;
    int r;
    if (load_input(o, &frames) != 0) {
        frames_free(&frames);
        return 1;
    }
    if (o->fps > 0.0) {
        size_t k;
        frames.fps = o->fps;
        for (k = 0; k < frames.count; k++)
            snprintf(frames.labels[k], sizeof frames.labels[k], "frame %zu  %.2f s", k, (double)k / o->fps);
    }
    /* the output rule (outfile.h): a temporary file renamed over OUT when all is written */
    if (outfile_open(&of, CMD, o->out_path ? o->out_path : "-", &o->file, o->file ? 1 : 0) != 0) {
        frames_free(&frames);
        return 1;
    }
    errno = 0;
    r = render_write(of.fp, o, &frames);
    frames_free(&frames);
    if (ferror(of.fp)) {
        outfile_fail(&of, errno);
        return 1;
    }
    if (r != 0) {
        outfile_abort(&of);
        return 1;
    }
    return outfile_commit(&of) == 0 ? 0 : 1;
}

int cmd_render(int argc, char **argv)
{
    render_opts_t o;
    int r = render_parse(argc, argv, &o);
    return r >= 0 ? r : render_run(&o);
}
