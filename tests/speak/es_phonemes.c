/* SPDX-License-Identifier: Zlib */
/* Test helper, independent of tools/pepfap/speech.c: espeak-ng's own phoneme times for a text,
 * read from its library's phoneme events, one line "MS NAME" each, then "samples N rate R". */
#include <dlfcn.h>
#include <stdio.h>
#include <string.h>

typedef struct {
    int type;
    unsigned int uid;
    int text_position, length, audio_position, sample;
    void *user_data;
    union {
        int number;
        const char *name;
        char string[8];
    } id;
} ev_t;
typedef int cb_t(short *, int, ev_t *);

static long nsamples;
static int cb(short *w, int n, ev_t *e)
{
    (void)w;
    nsamples += n;
    for (; e && e->type != 0; e++)
        if (e->type == 7) /* espeakEVENT_PHONEME */
            printf("%d %.8s\n", e->audio_position, e->id.string);
    return 0;
}

int main(int argc, char **argv)
{
    void *h = dlopen("libespeak-ng.so.1", RTLD_NOW), *f[5];
    int (*init)(int, int, const char *, int);
    void (*setcb)(cb_t *);
    int (*synth)(const void *, size_t, unsigned, int, unsigned, unsigned, unsigned *, void *);
    int (*sync)(void);
    int rate;
    if (argc != 2 || !h)
        return 1;
    f[0] = dlsym(h, "espeak_Initialize");
    f[1] = dlsym(h, "espeak_SetSynthCallback");
    f[2] = dlsym(h, "espeak_Synth");
    f[3] = dlsym(h, "espeak_Synchronize");
    memcpy(&init, &f[0], sizeof init);
    memcpy(&setcb, &f[1], sizeof setcb);
    memcpy(&synth, &f[2], sizeof synth);
    memcpy(&sync, &f[3], sizeof sync);
    rate = init(2 /* synchronous */, 0, NULL, 1 /* phoneme events */);
    setcb(cb);
    synth(argv[1], strlen(argv[1]) + 1, 0, 1, 0, 0x1000 /* end pause, as the command line */, NULL, NULL);
    sync();
    printf("samples %ld rate %d\n", nsamples, rate);
    return 0;
}
