/*
 * drucker_prager.h -- the Drucker-Prager model matched to Mohr-Coulomb in
 * plane strain (internal); see lib/drucker_prager.c.  The model is its
 * table dp_model (registered in lib/models.c); this header exposes its
 * parameter block and the functions its tests check.
 */
#ifndef SPHSOIL_DRUCKER_PRAGER_H
#define SPHSOIL_DRUCKER_PRAGER_H

#include "material.h"
#include "strength.h"

/* The parameter block (mat_params.block of a Drucker-Prager material). */
typedef struct dp_params {
  strength_params st;
} dp_params;

extern const mat_model dp_model;

/* dp_model.update */
int dp_update(const mat_params *p, double sig[4], const double deps[4], double *kappa,
              unsigned *flags, mat_result *res);
/* dp_model.yield: max(f_DP, s1 - sigma_t) (the second only with a tension cut-off), Pa. */
double dp_yield(const mat_params *p, const double sig[4], double kappa, unsigned flags);

/* Plane-strain match: alpha = tan(a) / sqrt(9 + 12 tan^2 a). */
double dp_alpha(double angle);
/* k = 3 c / sqrt(9 + 12 tan^2 phi), Pa. */
double dp_k(double phi, double c);
/* f = alpha I1 + sqrt(J2) - k at cohesion c (no cut-off). */
double dp_yield_value(const mat_params *p, const double sig[4], double c);

#endif
