/*
 * mohr_coulomb.h -- the Mohr-Coulomb model (internal); see lib/mohr_coulomb.c
 * for the algorithms and the papers.  The model is its table mc_model
 * (registered in lib/models.c); this header exposes its parameter block
 * and the functions its tests check.
 */
#ifndef SPHSOIL_MOHR_COULOMB_H
#define SPHSOIL_MOHR_COULOMB_H

#include "material.h"
#include "strength.h"

/* Abbo & Sloan (1995) rounding used by the tangent integration only:
 * Lode-angle transition angle (deg) and the hyperbolic apex parameter
 * a = MC_APEX_SMOOTHING c cot(phi), i.e. a sin(phi) = MC_APEX_SMOOTHING c cos(phi). */
#define MC_LODE_TRANSITION_DEG 25.0
#define MC_APEX_SMOOTHING 0.05

/* materials[].integration */
typedef enum { MC_RETURN_MAPPING = 0, MC_TANGENT = 1 } mc_integration;

/* The parts of the return in principal stress space that do not depend on
 * the cohesion, formed once per material (mc_model.prepare) instead of at
 * every plastic point: the surface normals a_i, D b_i of the plastic
 * potentials, and for every candidate active set its matrix a_i . D b_j,
 * the cofactors of its first row and its determinant. */
typedef struct mc_system {
  double M[3][3];
  double cof[3]; /* three surfaces: cofactors of row 0 */
  double det;
  int ok; /* 0: singular (the set is skipped) */
} mc_system;

typedef struct mc_cache {
  double a[6][3], db[6][3];         /* F1..F3, then the cut-offs R1..R3 */
  double lam, mu2, lam_c;           /* D = lam 11^T + mu2 I; D^-1 = (I - lam_c 11^T) / mu2 */
  mc_system sys_mc[4], sys_cut[12]; /* as mc_cand_mc, mc_cand_cut */
} mc_cache;

/* The parameter block (mat_params.block of a Mohr-Coulomb material) is
 * two of these: [0] the material as given, [1] its non-dilatant twin (psi
 * = 0, prepared from [0]), which the update uses once the dilatancy
 * cut-off is reached. */
typedef struct mc_params {
  strength_params st;
  mc_integration integration;
  double critical_dilation; /* plastic volumetric strain sin(psi) kappa at which psi -> 0;
                               <= 0: no cut-off */
  double kappa_cut;         /* prepared: kappa at the cut-off, critical_dilation / sin psi
                               (HUGE_VAL without one) */
  mc_cache mc;              /* prepared */
} mc_params;

extern const mat_model mc_model;

/* mc_model.update: the return mapping or the tangent integration. */
int mc_update(const mat_params *p, double sig[4], const double deps[4], double *kappa,
              unsigned *flags, mat_result *res);

/* max(f_MC, s1 - sigma_t) (the second only with a tension cut-off), with
 * c = strength_cohesion(kappa, flags); Pa.  (mc_model.yield) */
double mc_yield(const mat_params *p, const double sig[4], double kappa, unsigned flags);

/* f = (s1 - s3)/2 + (s1 + s3)/2 sin(phi) - c cos(phi) from the principal stresses. */
double mc_yield_principal(const double sig[4], double sin_phi, double cos_phi, double c);
/* The same f from the invariants: (I1/3) sin(phi) + sqrt(J2) (cos t - sin t sin(phi)/sqrt 3)
 * - c cos(phi), Lode angle t = mc_lode_angle(sig). */
double mc_yield_invariant(const double sig[4], double sin_phi, double cos_phi, double c);
/* Lode angle t in [-pi/6, pi/6], sin 3t = -(3 sqrt 3 / 2) J3 / J2^(3/2); 0 for a
 * hydrostatic state. */
double mc_lode_angle(const double sig[4]);

/* The rounded surface of Abbo & Sloan (1995), angle a (phi for f, psi for g):
 * p sin(a) + sqrt(J2 K(t)^2 + (MC_APEX_SMOOTHING c cos a)^2) - c cos(a), and its
 * gradient with respect to sigma as a tensor (xx yy zz xy: df = g : dsigma with
 * the xy term counted twice). */
double mc_smooth_value(const double sig[4], double sin_a, double cos_a, double c);
void mc_smooth_gradient(const double sig[4], double sin_a, double cos_a, double c, double grad[4]);

#endif
