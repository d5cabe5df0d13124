/* SPDX-License-Identifier: Zlib */
/* pepfap speak: text -> lip-synced animation (.fap, .fba or a PEP track .pep) through espeak-ng's
 * phoneme times and the library's animation layer (pepfap_anim), and the audio with --wav. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cmds.h"
#include "fapfile.h"
#include "pepfap.h"
#include "pepfap_anim.h"
#include "pepfap_fba_enc.h"
#include "peptrack.h"
#include "speech.h"

#define PROG "pepfap speak"

static void speak_usage(FILE *out)
{
    fputs("usage: pepfap speak TEXT -o OUT.fap|OUT.fba|OUT.pep [--expression NAME] [--voice V]\n"
          "                    [--wav OUT.wav] [--fps N] [--seed N] [--no-idle] [--format fap|fba|pep]\n\n"
          "Speaks TEXT with espeak-ng (Debian package espeak-ng) and writes the lip-synced face:\n"
          "espeak-ng's phonemes and their times become MPEG-4 visemes, a viseme track that the\n"
          "library's animation layer (pepfap_anim_say) turns into lip and jaw PEPs, the upper face\n"
          "holding --expression (default neutral), idle blinks and glances on (--no-idle: off), the\n"
          "mouth at rest at the end. The output's kind comes from its extension (or --format):\n"
          "  .fap  ASCII FAP file (Xface, Greta)     .fba  MPEG-4 FBA stream (intra-only)\n"
          "  .pep  PEP track (a serial-demo script of 'frame' lines)\n"
          "-o - writes to stdout (a PEP track unless --format says otherwise).\n"
          "--wav writes espeak-ng's audio of the same length (16-bit mono PCM), the animation\n"
          "starting with its first sample. --voice: an espeak-ng voice (espeak-ng --voices).\n"
          "--fps: 1..255 (default 25). --seed: the idle layers' random seed (default 1).\n"
          "Exit status: 0 done, 1 failed (espeak-ng missing, unknown voice, write error), 2 usage.\n",
          out);
}

static int usage_error(const char *msg, const char *arg)
{
    fprintf(stderr, "%s: %s%s%s (try '%s --help')\n", PROG, msg, arg ? ": " : "", arg ? arg : "", PROG);
    return 2;
}

typedef enum { OUT_NONE, OUT_FAP, OUT_FBA, OUT_PEP } out_kind_t;

static out_kind_t kind_of(const char *s)
{
    if (strcmp(s, "fap") == 0)
        return OUT_FAP;
    if (strcmp(s, "fba") == 0)
        return OUT_FBA;
    if (strcmp(s, "pep") == 0)
        return OUT_PEP;
    return OUT_NONE;
}

static int parse_uint(const char *s, unsigned long lo, unsigned long hi, unsigned long *v)
{
    char *end;
    if (!s || !*s || *s == '-')
        return -1;
    errno = 0;
    *v = strtoul(s, &end, 10);
    return errno || *end || *v < lo || *v > hi ? -1 : 0;
}

static int write_output(FILE *out, out_kind_t kind, const pepfap_pep_frame_t *peps, size_t n, unsigned fps,
                        const char *text)
{
    size_t k, len;
    pepfap_fap_frame_t fap;
    if (kind == OUT_PEP) {
        char src[200];
        snprintf(src, sizeof src, "pepfap speak \"%.150s\"", text);
        for (k = 0; src[k]; k++)
            if (src[k] == '\n' || src[k] == '\r')
                src[k] = ' ';
        if (peptrack_write_header(out, fps, src))
            return -1;
        for (k = 0; k < n; k++)
            if (peptrack_write_frame(out, &peps[k]))
                return -1;
        return 0;
    }
    if (kind == OUT_FAP) {
        if (fapfile_write_header(out, "pepfap_speak", fps, n))
            return -1;
        for (k = 0; k < n; k++) {
            if (pep_to_fap(&peps[k], PEPFAP_COUPLING, &fap) < 0)
                return -1;
            if (fapfile_write_frame(out, k, &fap))
                return -1;
        }
        return 0;
    }
    {
        pepfap_fba_config_t cfg;
        pepfap_fba_enc_t enc;
        uint8_t buf[PEPFAP_FBA_END_BYTES_MAX > 1024 ? PEPFAP_FBA_END_BYTES_MAX : 1024];
        pepfap_fba_config_default(&cfg);
        cfg.profile = PEPFAP_FBA_INTRA_ONLY;
        cfg.frame_rate = (uint8_t)fps;
        if (pepfap_fba_enc_init(&enc, &cfg, NULL, 0) != PEPFAP_OK)
            return -1;
        for (k = 0; k < n; k++) {
            if (pep_to_fap(&peps[k], PEPFAP_COUPLING, &fap) < 0 ||
                pepfap_fba_enc_frame(&enc, &fap, buf, sizeof buf, &len) < 0)
                return -1;
            if (len && fwrite(buf, 1, len, out) != len)
                return -1;
        }
        if (pepfap_fba_enc_end(&enc, buf, sizeof buf, &len) < 0)
            return -1;
        if (len && fwrite(buf, 1, len, out) != len)
            return -1;
        return 0;
    }
}

/* Opens path for writing ("-": stdout). */
static FILE *open_out(const char *path)
{
    return strcmp(path, "-") == 0 ? stdout : fopen(path, "wb");
}

/* Closes; on failure removes a regular file so no half-written output is left. */
static int close_out(FILE *f, const char *path, int failed)
{
    struct stat sb;
    int regular;
    if (f == stdout)
        return fflush(f) != 0 || failed ? -1 : 0;
    regular = fstat(fileno(f), &sb) == 0 && S_ISREG(sb.st_mode);
    if (fclose(f) != 0)
        failed = 1;
    if (failed && regular)
        remove(path);
    return failed ? -1 : 0;
}

typedef struct {
    const char *text, *outpath, *wavpath, *voice, *exprname;
    out_kind_t kind;
    unsigned long fps, seed;
    int idle;
    pepfap_expression_id_t expr;
} speak_opts_t;

/* An option with a value (argv[*i], val); 1 taken, 0 not one of them, 2 usage error. */
static int speak_value(speak_opts_t *o, const char *a, const char *val, int *i)
{
    if (strcmp(a, "-o") != 0 && strcmp(a, "--wav") != 0 && strcmp(a, "--voice") != 0 &&
        strcmp(a, "--expression") != 0 && strcmp(a, "--fps") != 0 && strcmp(a, "--seed") != 0 &&
        strcmp(a, "--format") != 0)
        return 0;
    if (!val)
        return usage_error("option needs a value", a);
    ++*i;
    if (strcmp(a, "-o") == 0)
        o->outpath = val;
    else if (strcmp(a, "--wav") == 0)
        o->wavpath = val;
    else if (strcmp(a, "--voice") == 0)
        o->voice = val;
    else if (strcmp(a, "--expression") == 0)
        o->exprname = val;
    else if (strcmp(a, "--fps") == 0) {
        if (parse_uint(val, 1, 255, &o->fps))
            return usage_error("--fps must be 1..255", val);
    } else if (strcmp(a, "--seed") == 0) {
        if (parse_uint(val, 0, 0xFFFFFFFFul, &o->seed))
            return usage_error("--seed must be 0..4294967295", val);
    } else if ((o->kind = kind_of(val)) == OUT_NONE)
        return usage_error("--format must be fap, fba or pep", val);
    return 1;
}

/* What the options say together. -1 to go on, else 2. */
static int speak_check(speak_opts_t *o)
{
    if (!o->text || !*o->text)
        return usage_error("no TEXT", NULL);
    if (!o->outpath)
        return usage_error("no output (-o OUT.fap|OUT.fba|OUT.pep)", NULL);
    if (o->kind == OUT_NONE) {
        const char *dot = strrchr(o->outpath, '.');
        o->kind = strcmp(o->outpath, "-") == 0 ? OUT_PEP : dot ? kind_of(dot + 1) : OUT_NONE;
        if (o->kind == OUT_NONE)
            return usage_error("cannot tell the output's kind from its name (.fap, .fba, .pep or --format)",
                               o->outpath);
    }
    if (o->exprname && pepfap_expression_find(o->exprname, &o->expr) != PEPFAP_OK)
        return usage_error("unknown expression", o->exprname);
    if (o->wavpath && strcmp(o->wavpath, "-") == 0 && strcmp(o->outpath, "-") == 0)
        return usage_error("the animation and the audio cannot both go to stdout", NULL);
    return -1;
}

/* The options; -1 to go on, else the exit status. */
static int speak_parse(int argc, char **argv, speak_opts_t *o)
{
    int i, r;
    memset(o, 0, sizeof *o);
    o->fps = 25;
    o->seed = 1;
    o->idle = 1;
    o->expr = PEPFAP_EXPR_NEUTRAL;
    for (i = 1; i < argc; i++) {
        const char *a = argv[i], *val = i + 1 < argc ? argv[i + 1] : NULL;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            speak_usage(stdout);
            return 0;
        } else if ((r = speak_value(o, a, val, &i)) != 0) {
            if (r == 2)
                return 2;
        } else if (strcmp(a, "--no-idle") == 0) {
            o->idle = 0;
        } else if (a[0] == '-' && a[1] != '\0') {
            return usage_error("unknown option", a);
        } else if (!o->text) {
            o->text = a;
        } else {
            return usage_error("more than one TEXT (quote the text)", a);
        }
    }
    return speak_check(o);
}

/* Frames: the audio's length, and at least until the mouth has settled after the last key (the
 * animation layer holds it 200 ms); the audio is padded with silence to the same length. 0 on
 * out of memory. */
static size_t speak_length(speech_t *sp, const pepfap_viseme_key_t *keys, size_t nkeys, unsigned long fps)
{
    uint32_t last_f = (uint32_t)(((uint64_t)keys[nkeys - 1u].start_ms * fps + 999u) / 1000u);
    size_t nframes = (size_t)(((uint64_t)speech_ms(sp) * fps + 999u) / 1000u), want;
    /* 300 ms and at least 6 frames: the smoothing takes 2/3 of the way a frame, (1/3)^6 of a
     * wide-open jaw is 0.001 */
    uint32_t settle = (uint32_t)((fps * 300u + 999u) / 1000u);
    if (settle < 6u)
        settle = 6u;
    if (nframes < last_f + settle)
        nframes = last_f + settle;
    want = (size_t)(((uint64_t)nframes * sp->rate + fps / 2u) / fps);
    if (want > sp->nsamples) {
        int16_t *p = realloc(sp->samples, want * sizeof *p);
        if (!p)
            return 0;
        memset(p + sp->nsamples, 0, (want - sp->nsamples) * sizeof *p);
        sp->samples = p;
        sp->nsamples = want;
    }
    return nframes;
}

/* The PEP frames of the animation: speech, idle behaviour, the expression. 0, or 1. */
static int speak_animate(const speak_opts_t *o, const pepfap_viseme_key_t *keys, size_t nkeys,
                         pepfap_pep_frame_t *peps, size_t nframes)
{
    pepfap_anim_config_t cfg;
    pepfap_anim_t anim;
    size_t k;
    pepfap_anim_config_default(&cfg);
    cfg.fps = (uint8_t)o->fps;
    cfg.seed = (uint32_t)o->seed;
    /* breathing would move the mouth: speech owns it here */
    cfg.idle = o->idle ? (uint8_t)(PEPFAP_IDLE_BLINK | PEPFAP_IDLE_SACCADE | PEPFAP_IDLE_DRIFT) : 0u;
    if (pepfap_anim_init(&anim, &cfg) != PEPFAP_OK ||
        pepfap_anim_expression(&anim, o->expr, PEPFAP_Q14_ONE, PEPFAP_REGION_BROWS | PEPFAP_REGION_EYES, 0,
                               PEPFAP_EASE_LINEAR) < 0 ||
        pepfap_anim_say(&anim, keys, (uint16_t)(nkeys > 65535u ? 65535u : nkeys)) != PEPFAP_OK) {
        fprintf(stderr, "%s: the animation layer refused the track\n", PROG);
        return 1;
    }
    for (k = 0; k < nframes; k++)
        if (pepfap_anim_tick(&anim, &peps[k]) != PEPFAP_OK) {
            fprintf(stderr, "%s: frame %lu failed\n", PROG, (unsigned long)k);
            return 1;
        }
    return 0;
}

/* The animation to OUT, the audio to --wav. 0, or 1. */
static int speak_write(const speak_opts_t *o, const pepfap_pep_frame_t *peps, size_t nframes, const speech_t *sp)
{
    FILE *out = open_out(o->outpath), *w;
    if (!out) {
        fprintf(stderr, "%s: %s: %s\n", PROG, o->outpath, strerror(errno));
        return 1;
    }
    if (close_out(out, o->outpath, write_output(out, o->kind, peps, nframes, (unsigned)o->fps, o->text) != 0) != 0) {
        fprintf(stderr, "%s: %s: write failed\n", PROG, o->outpath);
        return 1;
    }
    if (!o->wavpath)
        return 0;
    if (!(w = open_out(o->wavpath))) {
        fprintf(stderr, "%s: %s: %s\n", PROG, o->wavpath, strerror(errno));
        return 1;
    }
    if (close_out(w, o->wavpath, speech_write_wav(w, sp) != 0) != 0) {
        fprintf(stderr, "%s: %s: write failed\n", PROG, o->wavpath);
        return 1;
    }
    return 0;
}

static int speak_run(const speak_opts_t *o)
{
    speech_t sp;
    pepfap_viseme_key_t *keys;
    pepfap_pep_frame_t *peps = NULL;
    size_t nkeys, nframes;
    int status = 1;
    if (speech_synth(o->text, o->voice, PROG, stderr, &sp) != 0)
        return 1;
    if (!(keys = calloc(sp.count + 2u, sizeof *keys))) {
        fprintf(stderr, "%s: out of memory\n", PROG);
        speech_free(&sp);
        return 1;
    }
    nkeys = speech_track(&sp, (unsigned)o->fps, keys, sp.count + 2u);
    if ((nframes = speak_length(&sp, keys, nkeys, o->fps)) == 0 || !(peps = calloc(nframes, sizeof *peps)))
        fprintf(stderr, "%s: out of memory\n", PROG);
    else if (speak_animate(o, keys, nkeys, peps, nframes) == 0)
        status = speak_write(o, peps, nframes, &sp);
    free(peps);
    free(keys);
    speech_free(&sp);
    return status;
}

int cmd_speak(int argc, char **argv)
{
    speak_opts_t o;
    int r = speak_parse(argc, argv, &o);
    return r >= 0 ? r : speak_run(&o);
}
