/* SPDX-License-Identifier: Zlib */
/*
 * Speech for the host tool (issue 15): text -> phonemes with their times and the audio, from
 * espeak-ng, and phonemes -> MPEG-4 visemes -> a pepfap_viseme_key_t track for pepfap_anim_say().
 *
 * espeak-ng's command line prints phoneme durations only for mbrola voices (--pho), which Debian
 * main does not ship; its library reports every phoneme with its audio position while it
 * synthesises (espeakEVENT_PHONEME, espeakINITIALIZE_PHONEME_EVENTS). So the tool loads the
 * library of the Debian package espeak-ng (libespeak-ng.so.1, a dependency of the package) at
 * run time with dlopen(): pepfap builds without espeak-ng and says so clearly when it is missing.
 * The phoneme times and the audio come from the same synthesis, so a .wav and its animation have
 * the same length. The synthesis is the one `espeak-ng -w OUT.wav "TEXT"` makes (the same
 * defaults: 175 words per minute, the end-of-sentence pause).
 *
 * Finding espeak-ng: the library named by $PEPFAP_ESPEAK_LIB, else libespeak-ng.so.1; and the
 * command espeak-ng must be on $PATH (the package is installed as a whole; this is also how a
 * test simulates a machine without it).
 */
#ifndef PEPFAP_SPEECH_H
#define PEPFAP_SPEECH_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "pepfap_anim.h"

typedef struct {
    char name[9];      /* espeak-ng phoneme mnemonic, e.g. "p", "a#", "A:", "_:" (pause) */
    uint32_t start_ms; /* from the start of the audio */
} speech_phoneme_t;

typedef struct {
    speech_phoneme_t *ph; /* heap */
    size_t count;
    int16_t *samples; /* heap, mono 16-bit, the whole utterance */
    size_t nsamples;
    unsigned rate; /* samples per second */
} speech_t;

/* Synthesises text with voice (NULL: espeak-ng's default). 0, or -1 after a message
 * "PROG: ..." on diag (espeak-ng missing, voice unknown, synthesis failed). */
int speech_synth(const char *text, const char *voice, const char *prog, FILE *diag, speech_t *out);
void speech_free(speech_t *s);

/* Length of the audio in ms (rounded up). */
uint32_t speech_ms(const speech_t *s);

/* MPEG-4 viseme (0..14) of an espeak-ng phoneme mnemonic (table and source in speech.c). */
unsigned speech_viseme(const char *phoneme);

/* The viseme track of the phonemes, for an animation at fps: one key per change of viseme,
 * placed on frame times so that every viseme gets at least one frame (a p shorter than a frame
 * still closes the lips), ending with viseme 0 at the first pause after the last sound (or the end
 * of the audio). keys: room for max entries (count + 1 is always enough). Returns the count. */
size_t speech_track(const speech_t *s, unsigned fps, pepfap_viseme_key_t *keys, size_t max);

/* Writes the audio as a 16-bit mono PCM .wav. 0, or -1 on a write error. */
int speech_write_wav(FILE *out, const speech_t *s);

#endif /* PEPFAP_SPEECH_H */
