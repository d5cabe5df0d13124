/* SPDX-License-Identifier: Zlib */
/*
 * Fitting FAPs back to PEPs (host code): for a FAP frame, the 18 PEP values (both sides of the
 * sided PEPs, each in [-1, 1], values before coupling) whose pep_to_fap(.., PEPFAP_COUPLING, ..)
 * output is closest to it.
 *
 * Closest means the weighted least squares
 *
 *     cost(p) = sum over the PEP-driven FAPs k of (w_k * (F_k(p) - T_k))^2
 *             + smooth * sum over the 18 values j of (p_j - prev_j)^2     (optional)
 *
 * T_k the target value (an unmasked FAP is 0, as Xface plays it), F_k the converter's output and
 * w_k the length one unit of FAP k moves a point of the reference face (tools/pepfap/face.c, in
 * face units): w_k = the FAPU of k's unit (ES, ENS, MNS, MW, IRISD); for the angles (AU, 1e-5 rad)
 * the arc of an eyeball whose radius is the iris diameter, 1024 * IRISD * 1e-5. So a residual is a
 * distance on the face and eyes and lips count alike. FAPs that Table 2 does not drive (head, tongue,
 * ears, ...) cannot be reached by any PEP: they are left out of the cost and reported as residual.
 *
 * The solver is coordinate descent on the exact fixed-point converter: for one value at a time it
 * models each side of zero as linear (exact for the mapping's piecewise-linear form, up to
 * saturation and rounding), takes the minimiser on each side and keeps the best of the candidates
 * by the exact cost, until a sweep changes nothing.
 */
#ifndef PEPFAP_FIT_H
#define PEPFAP_FIT_H

#include "pepfap.h"

#define FIT_NUM_VALUES (PEPFAP_NUM_PEPS + PEPFAP_NUM_SIDED_PEPS) /* 18 */
#define FIT_OPTIONS PEPFAP_COUPLING /* how fitted PEPs are converted (and played) */

typedef struct {
    double weight[PEPFAP_NUM_FAPS];     /* w_k, face units per FAP unit; 0: not PEP-driven */
    uint8_t driven[PEPFAP_NUM_FAPS];    /* 1: pep_to_fap() writes FAP k+1 */
    unsigned num_driven;
    /* Per value j: its key FAP (the one it moves most, coupling off) and that FAP at +1 / -1,
     * for the start of the search (each value from its own key FAP). */
    uint8_t key[FIT_NUM_VALUES];
    int32_t key_plus[FIT_NUM_VALUES], key_minus[FIT_NUM_VALUES];
} fit_model_t;

typedef struct {
    double smooth;   /* weight of (p_j - prev_j)^2 in (face units)^2; 0: no temporal smoothing */
    unsigned sweeps; /* most coordinate sweeps per frame (default 400) */
} fit_opts_t;

void fit_model_init(fit_model_t *m);
void fit_opts_default(fit_opts_t *o);

/* Value j (0..17, in track order 1.1l 1.1r ... 2.3l 2.3r 3.1 ... 4.2) of a PEP frame. */
pepfap_q14_t fit_get(const pepfap_pep_frame_t *p, unsigned j);
void fit_set(pepfap_pep_frame_t *p, unsigned j, pepfap_q14_t v);
const char *fit_value_name(unsigned j); /* "1.1l", ..., "4.2" */

/* The target value of FAP n (1-based) in frame: value if masked, else 0. */
double fit_target(const pepfap_fap_frame_t *frame, unsigned n);

/* Weighted squared error of recon against target over the driven FAPs (face units^2). */
double fit_error2(const fit_model_t *m, const pepfap_fap_frame_t *target, const pepfap_fap_frame_t *recon);

/*
 * Fits one frame. start: where the search starts (NULL: neutral); prev: the anchor of the
 * smoothing term (NULL: none, whatever o->smooth says). Writes the PEPs to *out and their
 * converter output to *recon (both required). Returns the number of sweeps used, or -1 if
 * pep_to_fap() failed (it cannot with values in range).
 */
int fit_frame(const fit_model_t *m, const fit_opts_t *o, const pepfap_fap_frame_t *target,
              const pepfap_pep_frame_t *start, const pepfap_pep_frame_t *prev, pepfap_pep_frame_t *out,
              pepfap_fap_frame_t *recon);

#endif /* PEPFAP_FIT_H */
