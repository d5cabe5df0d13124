/* SPDX-License-Identifier: Zlib */
/*
 * Command-line PEP options shared by subcommands that turn PEPs into a face (fap, render, ...):
 *
 *   --preset NAME[@INTENSITY]   an expression compiled in (neutral joy disgust anger sadness fear
 *                               surprise anxiety, then the user presets of tables/expressions.csv;
 *                               case-insensitive), INTENSITY in [0, 1], default 1
 *   --blend A:B:W[@INTENSITY]   (1 - W) * A + W * B, W in [0, 1], then times INTENSITY
 *   --pep ID=VALUE              one PEP, VALUE in [-1, 1]; repeatable, applied after the preset.
 *                               ID 1.1 .. 4.2 sets both sides; 1.1L / 1.1R (sided PEPs 1.1 .. 2.3)
 *                               one side, and switches the left-right symmetry off
 *   --no-symmetry               each side free (Table 3 / eq. 3 off)
 *   --no-coupling               no primary-secondary coupling (Table 3 / eq. 4 off)
 *
 * Every value option also takes the --opt=VALUE form. Decimals are rounded to the nearest Q14.
 */
#ifndef PEPFAP_PEPARGS_H
#define PEPFAP_PEPARGS_H

#include <stdio.h>

#include "pepfap.h"

typedef struct {
    pepfap_pep_frame_t pep; /* the PEPs as the user set them (before coupling) */
    unsigned options;       /* pep_to_fap() options: PEPFAP_DEFAULT_OPTIONS minus the --no-* */
    char source[96];        /* "joy@0.5", "blend joy:fear:0.3", "custom" ... for titles */
    /* internal */
    int have_base, sided_pep_used;
    struct { int id, side; pepfap_q14_t v; } set[64]; /* side: 0 both, 1 left, 2 right */
    int nset;
} pepargs_t;

void pepargs_init(pepargs_t *a);

/* Looks at argv[*i]. If it is one of the options above, consumes it (and its value: *i moves to
 * the last argument used) and returns 1. Returns 0 if it is not a PEP option, and -1 after
 * printing "pepfap CMD: ..." to stderr if it is one but malformed (a usage error: exit 2). */
int pepargs_parse(pepargs_t *a, int argc, char **argv, int *i, const char *cmd);

/* After all arguments: builds a->pep (preset or blend, then the --pep values). 0, or -1 after a
 * message (usage error). */
int pepargs_finish(pepargs_t *a, const char *cmd);

/* The option lines for a subcommand's --help. */
void pepargs_usage(FILE *out);

#endif /* PEPFAP_PEPARGS_H */
