/* SPDX-License-Identifier: Zlib */
/*
 * The converter's open coefficients as data (host code), for `pepfap calibrate` and
 * `pepfap fidelity`: the rows of tables/pep_keys.csv (F(+1), F(-1) per PEP instance),
 * tables/pep_alphas.csv (alpha per non-key FAP, for key >= 0 and key < 0) and tables/coupling.csv
 * (the five coupling strengths), read from the CSV files, evaluated by a double-precision model
 * of pep_to_fap() (the same equations: couplings summed then clamped, key FAP by the signed
 * extremes, alphas by the key's sign, sums saturated at the FAP limits), and written back.
 *
 * What calibration may change (issue 17): every F(+1)/F(-1) except the zeros (a unidirectional
 * key's empty side) and every alpha except PEP 1.3's two, which the paper gives (0.9008, 0.7584);
 * every coupling strength in [0, 1]. What it keeps: Table 2's membership (which FAPs each PEP
 * moves), the signs of Table 1 (each extreme keeps its sign, each alpha its sign, each coupling
 * its sign), the rows of Table 4, and the left/right mirror (a right row equals its left row).
 */
#ifndef PEPFAP_CALIB_H
#define PEPFAP_CALIB_H

#include <stdio.h>

#include "pepfap.h"

#define CALIB_NUM_INST (PEPFAP_NUM_PEPS + PEPFAP_NUM_SIDED_PEPS) /* 18: ids 0..11, right 12..17 */
#define CALIB_MAX_DEPS 64
#define CALIB_MAX_CPL 8
#define CALIB_LINE 512

typedef struct {
    unsigned key_fap[CALIB_NUM_INST];
    double t_plus[CALIB_NUM_INST], t_minus[CALIB_NUM_INST];
    int mirror_of[CALIB_NUM_INST];   /* right instance: its left one; else -1 */
    unsigned ndep;
    unsigned dep_inst[CALIB_MAX_DEPS], dep_fap[CALIB_MAX_DEPS];
    double alpha_pos[CALIB_MAX_DEPS], alpha_neg[CALIB_MAX_DEPS];
    int dep_fixed[CALIB_MAX_DEPS];   /* the paper's own values */
    int dep_mirror_of[CALIB_MAX_DEPS];
    unsigned ncpl;
    unsigned cpl_pri[CALIB_MAX_CPL], cpl_sec[CALIB_MAX_CPL];
    double cpl_coef[CALIB_MAX_CPL];
    int cpl_sign[CALIB_MAX_CPL];
} calib_tables_t;

/* Reads DIR/pep_keys.csv, pep_alphas.csv, coupling.csv. 0, or -1 after "FILE:LINE: what". */
int calib_read(const char *dir, calib_tables_t *t, FILE *diag);

/* pep_to_fap() in double: pep (values before coupling), options as pep_to_fap(). */
void calib_eval(const calib_tables_t *t, const pepfap_pep_frame_t *pep, unsigned options, double fap[PEPFAP_NUM_FAPS]);

/* Writes the three CSV files of `in_dir` into `out_dir` with t's numbers; each changed row's
 * source column becomes "note; was OLD" followed by its old source. 0, or -1 after a message. */
int calib_write(const char *in_dir, const char *out_dir, const calib_tables_t *t, const calib_tables_t *old,
                const char *note, FILE *diag);

/* Agreement of a face with a reference frame over the 40 PEP-driven FAPs (the measure):
 * Pearson r of the raw FAP values; sign agreement counted over the FAPs both move by >= 5 units. */
typedef struct {
    double r;          /* over the 40 PEP-driven FAPs, an unflagged reference FAP as 0 */
    double r_recorded; /* over those of them `recorded` marks (NULL: all 40) */
    unsigned both, agree;
} calib_fidelity_t;
void calib_fidelity(const double ours[PEPFAP_NUM_FAPS], const pepfap_fap_frame_t *ref, const uint8_t *recorded,
                    calib_fidelity_t *out);

/* The fidelity bound: the best r (and sign agreement) ONE preset can reach against its reference
 * over every coefficient set the constraints allow, each preset on its own (coefficients shared
 * between presets make the joint optimum lower: this is an upper bound on any calibration).
 * r is scale-free, so r_max is the cosine between the centred reference and the centred cone of
 * FAP vectors the model reaches: per PEP, key FAP = k (sign from Table 1 and the PEP's sign,
 * magnitude free), each non-key FAP = alpha * k with |alpha| <= 1 free, PEP 1.3's two alphas as
 * the tables fix them, left = right; r_max^2 = 1 - min |x - c 1 - v|^2 / |v|^2, minimised over the
 * cone and c. Given c the PEPs sharing no FAP separate; each is a convex problem in |k| (golden
 * section), 1.1 and 1.3 (F31..F36) by coordinate descent; c by a grid and golden refinement.
 * Signs: the most FAPs (both move >= 5) that can agree when every PEP the row sets keeps its key
 * FAP moving: a FAP counts as a forced disagreement when every part of it has a sign fixed by
 * the PEP signs chosen, and they are all wrong. */
enum {
    CALIB_FREE_CPL_SIGNS = 1u, /* eq. 4 gives magnitudes only: each coupling may have either sign */
    CALIB_FREE_KEY_SIGNS = 2u, /* Table 1's signs relaxed: F(+1), F(-1) of any sign */
    CALIB_FREE_FIXED = 4u,     /* PEP 1.3's 0.9008 / 0.7584 relaxed to free alphas */
    CALIB_FREE_PEPS = 8u       /* Table 4's row fitted too (any PEP value in [-1, 1]) */
};
typedef struct {
    double r;                /* the bound on r over the 40 PEP-driven FAPs */
    double r_witness;        /* Pearson r of the face that reaches it (checks the solve) */
    unsigned agree, both;    /* the sign bound: at most agree of both */
    unsigned w_agree, w_both; /* the witness face at the reference's scale */
    double face[PEPFAP_NUM_FAPS]; /* the witness */
} calib_bound_t;
void calib_bound(const calib_tables_t *t, const pepfap_pep_frame_t *row, const pepfap_fap_frame_t *ref,
                 unsigned flags, calib_bound_t *out);

#endif /* PEPFAP_CALIB_H */
