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
#include "pepfap_fba.h"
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

int cmd_speak(int argc, char **argv)
{
    const char *text = NULL, *outpath = NULL, *wavpath = NULL, *voice = NULL, *exprname = NULL;
    out_kind_t kind = OUT_NONE;
    unsigned long fps = 25, seed = 1;
    int idle = 1, i, status = 0;
    pepfap_expr_id_t expr = PEPFAP_EXPR_NEUTRAL;
    speech_t sp;
    pepfap_viseme_key_t *keys = NULL;
    pepfap_pep_frame_t *peps = NULL;
    pepfap_anim_config_t cfg;
    pepfap_anim_t anim;
    size_t nkeys, nframes, k, want;
    uint32_t last_f;
    FILE *out;

    for (i = 1; i < argc; i++) {
        const char *a = argv[i], *val = i + 1 < argc ? argv[i + 1] : NULL;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            speak_usage(stdout);
            return 0;
        } else if (strcmp(a, "-o") == 0 || strcmp(a, "--wav") == 0 || strcmp(a, "--voice") == 0 ||
                   strcmp(a, "--expression") == 0 || strcmp(a, "--fps") == 0 || strcmp(a, "--seed") == 0 ||
                   strcmp(a, "--format") == 0) {
            if (!val)
                return usage_error("option needs a value", a);
            i++;
            if (strcmp(a, "-o") == 0)
                outpath = val;
            else if (strcmp(a, "--wav") == 0)
                wavpath = val;
            else if (strcmp(a, "--voice") == 0)
                voice = val;
            else if (strcmp(a, "--expression") == 0)
                exprname = val;
            else if (strcmp(a, "--fps") == 0) {
                if (parse_uint(val, 1, 255, &fps))
                    return usage_error("--fps must be 1..255", val);
            } else if (strcmp(a, "--seed") == 0) {
                if (parse_uint(val, 0, 0xFFFFFFFFul, &seed))
                    return usage_error("--seed must be 0..4294967295", val);
            } else if ((kind = kind_of(val)) == OUT_NONE)
                return usage_error("--format must be fap, fba or pep", val);
        } else if (strcmp(a, "--no-idle") == 0) {
            idle = 0;
        } else if (a[0] == '-' && a[1] != '\0') {
            return usage_error("unknown option", a);
        } else if (!text) {
            text = a;
        } else {
            return usage_error("more than one TEXT (quote the text)", a);
        }
    }
    if (!text || !*text)
        return usage_error("no TEXT", NULL);
    if (!outpath)
        return usage_error("no output (-o OUT.fap|OUT.fba|OUT.pep)", NULL);
    if (kind == OUT_NONE) {
        const char *dot = strrchr(outpath, '.');
        kind = strcmp(outpath, "-") == 0 ? OUT_PEP : dot ? kind_of(dot + 1) : OUT_NONE;
        if (kind == OUT_NONE)
            return usage_error("cannot tell the output's kind from its name (.fap, .fba, .pep or --format)", outpath);
    }
    if (exprname && pepfap_expression_find(exprname, &expr) != PEPFAP_OK)
        return usage_error("unknown expression", exprname);
    if (wavpath && strcmp(wavpath, "-") == 0 && strcmp(outpath, "-") == 0)
        return usage_error("the animation and the audio cannot both go to stdout", NULL);

    if (speech_synth(text, voice, PROG, stderr, &sp) != 0)
        return 1;
    keys = calloc(sp.count + 2u, sizeof *keys);
    if (!keys) {
        fprintf(stderr, "%s: out of memory\n", PROG);
        speech_free(&sp);
        return 1;
    }
    nkeys = speech_track(&sp, (unsigned)fps, keys, sp.count + 2u);
    /* frames: the audio's length, and at least until the mouth has settled after the last key
     * (the animation layer holds it 200 ms); the audio is padded with silence to the same length */
    last_f = (uint32_t)(((uint64_t)keys[nkeys - 1u].start_ms * fps + 999u) / 1000u);
    nframes = (size_t)(((uint64_t)speech_ms(&sp) * fps + 999u) / 1000u);
    {
        /* 300 ms and at least 6 frames: the smoothing takes 2/3 of the way a frame, (1/3)^6 of
         * a wide-open jaw is 0.001 */
        uint32_t settle = (uint32_t)((fps * 300u + 999u) / 1000u);
        if (settle < 6u)
            settle = 6u;
        if (nframes < last_f + settle)
            nframes = last_f + settle;
    }
    want = (size_t)(((uint64_t)nframes * sp.rate + fps / 2u) / fps);
    if (want > sp.nsamples) {
        int16_t *p = realloc(sp.samples, want * sizeof *p);
        if (!p) {
            fprintf(stderr, "%s: out of memory\n", PROG);
            status = 1;
            goto done;
        }
        memset(p + sp.nsamples, 0, (want - sp.nsamples) * sizeof *p);
        sp.samples = p;
        sp.nsamples = want;
    }

    pepfap_anim_config_default(&cfg);
    cfg.fps = (uint8_t)fps;
    cfg.seed = (uint32_t)seed;
    /* breathing would move the mouth: speech owns it here */
    cfg.idle = idle ? (uint8_t)(PEPFAP_IDLE_BLINK | PEPFAP_IDLE_SACCADE | PEPFAP_IDLE_DRIFT) : 0u;
    peps = calloc(nframes, sizeof *peps);
    if (!peps || pepfap_anim_init(&anim, &cfg) != PEPFAP_OK ||
        pepfap_anim_expression(&anim, expr, PEPFAP_Q14_ONE, PEPFAP_REGION_BROWS | PEPFAP_REGION_EYES, 0,
                               PEPFAP_EASE_LINEAR) < 0 ||
        pepfap_anim_say(&anim, keys, (uint16_t)(nkeys > 65535u ? 65535u : nkeys)) != PEPFAP_OK) {
        fprintf(stderr, "%s: %s\n", PROG, peps ? "the animation layer refused the track" : "out of memory");
        status = 1;
        goto done;
    }
    for (k = 0; k < nframes; k++)
        if (pepfap_anim_tick(&anim, &peps[k]) != PEPFAP_OK) {
            fprintf(stderr, "%s: frame %lu failed\n", PROG, (unsigned long)k);
            status = 1;
            goto done;
        }

    out = open_out(outpath);
    if (!out) {
        fprintf(stderr, "%s: %s: %s\n", PROG, outpath, strerror(errno));
        status = 1;
        goto done;
    }
    if (close_out(out, outpath, write_output(out, kind, peps, nframes, (unsigned)fps, text) != 0) != 0) {
        fprintf(stderr, "%s: %s: write failed\n", PROG, outpath);
        status = 1;
        goto done;
    }
    if (wavpath) {
        FILE *w = open_out(wavpath);
        if (!w) {
            fprintf(stderr, "%s: %s: %s\n", PROG, wavpath, strerror(errno));
            status = 1;
            goto done;
        }
        if (close_out(w, wavpath, speech_write_wav(w, &sp) != 0) != 0) {
            fprintf(stderr, "%s: %s: write failed\n", PROG, wavpath);
            status = 1;
        }
    }
done:
    free(peps);
    free(keys);
    speech_free(&sp);
    return status;
}
