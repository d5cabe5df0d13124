/* SPDX-License-Identifier: Zlib */
/* Speech from espeak-ng (loaded at run time) and phonemes -> MPEG-4 visemes (speech.h). */
#include "speech.h"

#include <dlfcn.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* ---- the part of espeak-ng's speak_lib.h used here (a stable C API since eSpeak 1.x) ---------- */
typedef struct {
    int type; /* espeak_EVENT_TYPE */
    unsigned int unique_identifier;
    int text_position;
    int length;
    int audio_position; /* ms */
    int sample;         /* sample number */
    void *user_data;
    union {
        int number;
        const char *name;
        char string[8]; /* PHONEME: the mnemonic, not NUL-terminated when 8 long */
    } id;
} es_event_t;
typedef int es_callback_t(short *wav, int numsamples, es_event_t *events);

#define ES_AUDIO_OUTPUT_SYNCHRONOUS 2
#define ES_INITIALIZE_PHONEME_EVENTS 0x0001
#define ES_INITIALIZE_DONT_EXIT 0x8000
#define ES_POS_CHARACTER 1
#define ES_CHARS_UTF8 1
#define ES_ENDPAUSE 0x1000
#define ES_EVENT_LIST_TERMINATED 0
#define ES_EVENT_PHONEME 7

/* The synthesis in progress (espeak-ng's callback has no context pointer of ours in
 * synchronous mode other than the per-event user_data; one synthesis at a time). */
static speech_t *cur;
static unsigned cur_rate;
static int cur_failed;

static int on_synth(short *wav, int n, es_event_t *ev)
{
    speech_t *s = cur;
    if (!s || cur_failed)
        return 1;
    if (wav && n > 0) {
        int16_t *p = realloc(s->samples, (s->nsamples + (size_t)n) * sizeof *p);
        if (!p) {
            cur_failed = 1;
            return 1;
        }
        memcpy(p + s->nsamples, wav, (size_t)n * sizeof *p);
        s->samples = p;
        s->nsamples += (size_t)n;
    }
    for (; ev && ev->type != ES_EVENT_LIST_TERMINATED; ev++) {
        speech_phoneme_t *q;
        if (ev->type != ES_EVENT_PHONEME)
            continue;
        q = realloc(s->ph, (s->count + 1) * sizeof *q);
        if (!q) {
            cur_failed = 1;
            return 1;
        }
        s->ph = q;
        memset(&q[s->count], 0, sizeof q[s->count]);
        memcpy(q[s->count].name, ev->id.string, sizeof ev->id.string);
        /* the sample number is exact; audio_position is the same in whole ms */
        q[s->count].start_ms = ev->sample >= 0 ? (uint32_t)(((uint64_t)(unsigned)ev->sample * 1000u) / cur_rate)
                                               : (uint32_t)(ev->audio_position > 0 ? ev->audio_position : 0);
        s->count++;
    }
    return 0;
}

/* 1 if an executable named name is in a directory of $PATH. */
static int on_path(const char *name)
{
    const char *path = getenv("PATH"), *p;
    char buf[4096];
    if (!path)
        return 0;
    for (p = path; *p;) {
        const char *e = strchr(p, ':');
        size_t n = e ? (size_t)(e - p) : strlen(p);
        if (n > 0 && n + strlen(name) + 2 < sizeof buf) {
            memcpy(buf, p, n);
            buf[n] = '/';
            strcpy(buf + n + 1, name);
            if (access(buf, X_OK) == 0)
                return 1;
        }
        p += n;
        if (*p == ':')
            p++;
    }
    return 0;
}

int speech_synth(const char *text, const char *voice, const char *prog, FILE *diag, speech_t *out)
{
    const char *libname = getenv("PEPFAP_ESPEAK_LIB");
    void *h;
    int (*init)(int, int, const char *, int);
    void (*set_callback)(es_callback_t *);
    int (*set_voice)(const char *);
    int (*synth)(const void *, size_t, unsigned int, int, unsigned int, unsigned int, unsigned int *, void *);
    int (*sync)(void);
    int (*terminate)(void);
    int rate, r;
    memset(out, 0, sizeof *out);
    if (!libname || !*libname)
        libname = "libespeak-ng.so.1";
    if (!on_path("espeak-ng") || !(h = dlopen(libname, RTLD_NOW | RTLD_LOCAL))) {
        if (diag)
            fprintf(diag,
                    "%s: espeak-ng is not installed (no espeak-ng on PATH or no %s); install the Debian "
                    "package espeak-ng\n",
                    prog, libname);
        return -1;
    }
    /* POSIX: a void * from dlsym converts to a function pointer (through memcpy for C99) */
#define SYM(var, name)                                                                             \
    do {                                                                                           \
        void *f_ = dlsym(h, name);                                                                 \
        if (!f_) {                                                                                 \
            if (diag)                                                                              \
                fprintf(diag, "%s: %s has no %s: not an espeak-ng library\n", prog, libname, name); \
            dlclose(h);                                                                            \
            return -1;                                                                             \
        }                                                                                          \
        memcpy(&var, &f_, sizeof var);                                                             \
    } while (0)
    SYM(init, "espeak_Initialize");
    SYM(set_callback, "espeak_SetSynthCallback");
    SYM(set_voice, "espeak_SetVoiceByName");
    SYM(synth, "espeak_Synth");
    SYM(sync, "espeak_Synchronize");
    SYM(terminate, "espeak_Terminate");
#undef SYM
    rate = init(ES_AUDIO_OUTPUT_SYNCHRONOUS, 0, NULL, ES_INITIALIZE_PHONEME_EVENTS | ES_INITIALIZE_DONT_EXIT);
    if (rate <= 0) {
        if (diag)
            fprintf(diag, "%s: espeak-ng did not start (its data missing?)\n", prog);
        dlclose(h);
        return -1;
    }
    if (voice && set_voice(voice) != 0) {
        if (diag)
            fprintf(diag, "%s: espeak-ng has no voice '%s' (espeak-ng --voices lists them)\n", prog, voice);
        terminate();
        dlclose(h);
        return -1;
    }
    out->rate = (unsigned)rate;
    cur = out;
    cur_rate = (unsigned)rate;
    cur_failed = 0;
    set_callback(on_synth);
    r = synth(text, strlen(text) + 1, 0, ES_POS_CHARACTER, 0, ES_CHARS_UTF8 | ES_ENDPAUSE, NULL, NULL);
    if (r == 0)
        r = sync();
    terminate();
    dlclose(h);
    cur = NULL;
    if (r != 0 || cur_failed || out->nsamples == 0) {
        if (diag)
            fprintf(diag, "%s: espeak-ng could not synthesise the text%s\n", prog, cur_failed ? " (out of memory)" : "");
        speech_free(out);
        return -1;
    }
    return 0;
}

void speech_free(speech_t *s)
{
    free(s->ph);
    free(s->samples);
    memset(s, 0, sizeof *s);
}

uint32_t speech_ms(const speech_t *s)
{
    return s->rate ? (uint32_t)(((uint64_t)s->nsamples * 1000u + s->rate - 1u) / s->rate) : 0u;
}

/* ---- phonemes -> visemes -------------------------------------------------------------------- */

/* MPEG-4 visemes, ISO/IEC 14496-2 (Visual), Annex C, table "Visemes and related phonemes"
 * (as reproduced in Pandzic & Forchheimer, "MPEG-4 Facial Animation", Wiley 2002, ch. 2):
 *   0 none   1 p b m   2 f v   3 T D (think, that)   4 t d   5 k g   6 tS dZ S (chair, join,
 *   she)   7 s z   8 n l   9 r   10 A: (car)   11 e (bed)   12 I (tip)   13 Q (top)   14 U (book).
 * espeak-ng's English mnemonics (espeak-ng docs/phonemes.md, phsource/ph_english) are matched by
 * prefix, first match wins. The table's own phonemes map as it says; the others are our choice
 * by place of articulation and lip shape: Z (measure) with S; N (sing), x, h with k g; the glottal
 * stop ? with t d; w (rounded) with U; j (yes) with I; the open vowels a, a#, aI, aU, V (strut),
 * A@ with A:; E, e@, eI, @ (schwa), 3: with e; i, i:, I@ with I; 0 (lot), O:, oU, OI with Q;
 * u:, U@ with U. Pauses (_ _: _!) and anything unknown: 0. */
static const struct {
    const char *prefix;
    unsigned char viseme;
} viseme_of[] = {
    {"tS", 6}, {"dZ", 6}, {"p", 1}, {"b", 1}, {"m", 1}, {"f", 2}, {"v", 2}, {"T", 3}, {"D", 3},
    {"t", 4},  {"d", 4},  {"?", 4}, {"k", 5}, {"g", 5}, {"N", 5}, {"x", 5}, {"h", 5}, {"S", 6},
    {"Z", 6},  {"s", 7},  {"z", 7}, {"n", 8}, {"l", 8}, {"L", 8}, {"r", 9}, {"R", 9}, {"w", 14},
    {"j", 12}, {"a", 10}, {"A", 10}, {"V", 10}, {"e", 11}, {"E", 11}, {"@", 11}, {"3", 11},
    {"i", 12}, {"I", 12}, {"y", 12}, {"0", 13}, {"o", 13}, {"O", 13}, {"u", 14}, {"U", 14},
};

unsigned speech_viseme(const char *ph)
{
    size_t k;
    for (k = 0; k < sizeof viseme_of / sizeof viseme_of[0]; k++)
        if (strncmp(ph, viseme_of[k].prefix, strlen(viseme_of[k].prefix)) == 0)
            return viseme_of[k].viseme;
    return 0;
}

static uint32_t frame_ms(uint32_t f, unsigned fps) { return (uint32_t)(((uint64_t)f * 1000u) / fps); }

size_t speech_track(const speech_t *s, unsigned fps, pepfap_viseme_key_t *keys, size_t max)
{
    size_t n = 0, k, last_sound = 0;
    int any = 0; /* keys[].start_ms holds frame numbers until the end */
    if (max == 0 || fps == 0)
        return 0;
    for (k = 0; k < s->count; k++)
        if (speech_viseme(s->ph[k].name) != 0 || s->ph[k].name[0] != '_') {
            last_sound = k;
            any = 1;
        }
    /* keys start at rest */
    keys[n].viseme = 0;
    keys[n].start_ms = 0; /* frame 0 */
    n = 1;
    for (k = 0; any && k <= last_sound + 1u && k < s->count; k++) {
        unsigned v = k > last_sound ? 0u : speech_viseme(s->ph[k].name);
        uint32_t f = (uint32_t)(((uint64_t)s->ph[k].start_ms * fps + 500u) / 1000u);
        pepfap_viseme_key_t *prev = &keys[n - 1u];
        if (v == prev->viseme)
            continue;
        if (f <= prev->start_ms) {
            if (prev->viseme == 1u || n == 1u) {
                /* a bilabial keeps its frame (the lips must close), the rest at frame 0 too:
                 * the next sound takes the next frame */
                if (n == 1u && prev->start_ms == f) {
                    prev->viseme = (uint8_t)v; /* the rest at frame 0 gives way */
                    continue;
                }
                f = prev->start_ms + 1u;
            } else {
                prev->viseme = (uint8_t)v; /* one frame, one viseme: the later sound */
                if (n >= 2u && keys[n - 2u].viseme == v)
                    n--; /* merged back into the key before */
                continue;
            }
        }
        if (n >= max)
            break;
        keys[n].viseme = (uint8_t)v;
        keys[n].start_ms = f;
        n++;
    }
    if (keys[n - 1u].viseme != 0u && n < max) { /* no pause after the last sound: rest at the end */
        uint32_t f = (uint32_t)(((uint64_t)speech_ms(s) * fps + 999u) / 1000u);
        keys[n].viseme = 0;
        keys[n].start_ms = f > keys[n - 1u].start_ms ? f : keys[n - 1u].start_ms + 1u;
        n++;
    }
    for (k = 0; k < n; k++) /* frames -> ms on the frame times (see pepfap_anim's clock) */
        keys[k].start_ms = frame_ms(keys[k].start_ms, fps);
    return n;
}

/* ---- .wav ------------------------------------------------------------------------------------ */

static int put_le(FILE *out, uint32_t v, int bytes)
{
    int i;
    for (i = 0; i < bytes; i++)
        if (fputc((int)((v >> (8 * i)) & 0xFFu), out) == EOF)
            return -1;
    return 0;
}

int speech_write_wav(FILE *out, const speech_t *s)
{
    uint32_t data = (uint32_t)(s->nsamples * 2u);
    size_t k;
    if (fputs("RIFF", out) == EOF || put_le(out, 36u + data, 4) || fputs("WAVEfmt ", out) == EOF ||
        put_le(out, 16, 4) || put_le(out, 1, 2) || put_le(out, 1, 2) || put_le(out, s->rate, 4) ||
        put_le(out, s->rate * 2u, 4) || put_le(out, 2, 2) || put_le(out, 16, 2) || fputs("data", out) == EOF ||
        put_le(out, data, 4))
        return -1;
    for (k = 0; k < s->nsamples; k++)
        if (put_le(out, (uint32_t)(uint16_t)s->samples[k], 2))
            return -1;
    return ferror(out) ? -1 : 0;
}
