/*
 * mohr_coulomb.h -- the Mohr-Coulomb model (internal); see lib/mohr_coulomb.c
 * for the algorithms and the papers.  The model table entry uses
 * mc_update / mc_yield; the other functions are exposed for the tests and
 * for the tangent integration.
 */
#ifndef SPHSOIL_MOHR_COULOMB_H
#define SPHSOIL_MOHR_COULOMB_H

#include "material.h"

/* Abbo & Sloan (1995) rounding used by the tangent integration only:
 * Lode-angle transition angle (deg) and the hyperbolic apex parameter
 * a = MC_APEX_SMOOTHING c cot(phi), i.e. a sin(phi) = MC_APEX_SMOOTHING c cos(phi). */
#define MC_LODE_TRANSITION_DEG 25.0
#define MC_APEX_SMOOTHING 0.05

/* Fill p->mc from the elastic constants and the angles (mat_params_init). */
void mc_prepare(mat_params *p);

int mc_update(const mat_params *p, double sig[4], const double deps[4], double *kappa,
              unsigned *flags, mat_result *res);
/* max(f_MC, s1 - sigma_t) (the second only with a tension cut-off), with
 * c = mat_cohesion(kappa, flags); Pa. */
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
