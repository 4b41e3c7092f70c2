/*
 * strength.c -- the c-phi strength shared by the Mohr-Coulomb and the
 * Drucker-Prager models: its case keys (read here, checked for
 * psi <= phi, c_r <= c and some strength), its preparation, and the
 * softening law.
 *
 * Softening (docs/design.md section 2): c(kappa) = c_r + (c - c_r) max(0, 1 - kappa / kappa_r).
 * kappa is the accumulated plastic shear strain gamma_p,
 *   dkappa = deps_p1 - deps_p3 (largest minus smallest principal value of
 *   the plastic strain increment, zz included),
 * the engineering shear strain on the plane of largest shear: gamma_p of a
 * simple shear and 2 dlambda of a Mohr-Coulomb return for any dilatancy,
 * the measure of a direct or simple shear test (docs/design.md section 2
 * says why it replaced the von Mises measure).  It counts every plastic
 * strain, including the opening of a tension crack: a cracked point loses
 * its cohesion.
 * kappa_r = 0 is the paper's sudden drop: the cohesion is the peak value
 * until the point has failed (MAT_FLAG_FAILED, set by the model on the
 * first plastic increment) and c_r after.  With softening_reference_dx,
 * kappa_r = softening_strain * softening_reference_dx / dx, so that the
 * energy a shear band (about 2 h wide) dissipates does not depend on dx.
 */
#include "strength.h"

#include <math.h>
#include <stdio.h>

void strength_parse(strength_params *s, const mat_input *in)
{
  s->c_peak = mat_input_number(in, "cohesion", 0.0);
  s->friction_angle = mat_input_number(in, "friction_angle", 0.0);
  s->dilatancy_angle = mat_input_number(in, "dilatancy_angle", 0.0);
  s->c_res = mat_input_number(in, "residual_cohesion", s->c_peak);
  s->softening_strain = mat_input_number(in, "softening_strain", 0.0);
  s->reference_dx = mat_input_number(in, "softening_reference_dx", 0.0);
  s->tensile_strength = mat_input_number(in, "tensile_strength", -1.0);

  if (mat_input_has(in, "dilatancy_angle") && mat_input_has(in, "friction_angle") &&
      s->dilatancy_angle > s->friction_angle)
    mat_input_error(in, "dilatancy_angle",
                    "must be <= friction_angle (psi > phi: %.10g > %.10g deg)", s->dilatancy_angle,
                    s->friction_angle);
  if (mat_input_has(in, "residual_cohesion") && mat_input_has(in, "cohesion") &&
      s->c_res > s->c_peak)
    mat_input_error(in, "residual_cohesion", "must be <= cohesion (%.10g Pa), got %.10g", s->c_peak,
                    s->c_res);
  if (mat_input_has(in, "cohesion") && mat_input_has(in, "friction_angle") && s->c_peak == 0.0 &&
      s->friction_angle == 0.0)
    mat_input_error(in, "cohesion",
                    "cohesion and friction_angle are both 0: the material has no strength");
}

void strength_prepare(strength_params *s, double dx)
{
  const double deg = MAT_PI / 180.0;
  s->kappa_r = s->softening_strain > 0.0 ? s->softening_strain : 0.0;
  if (s->reference_dx > 0.0 && dx > 0.0)
    s->kappa_r *= s->reference_dx / dx;
  s->phi = s->friction_angle * deg;
  s->psi = s->dilatancy_angle * deg;
  s->sin_phi = sin(s->phi);
  s->cos_phi = cos(s->phi);
  s->sin_psi = sin(s->psi);
  s->cos_psi = cos(s->psi);
  /* sin(0) is exactly 0 in IEEE arithmetic; keep it so for phi = 0. */
  if (s->friction_angle == 0.0)
    s->sin_phi = 0.0, s->cos_phi = 1.0;
  if (s->dilatancy_angle == 0.0)
    s->sin_psi = 0.0, s->cos_psi = 1.0;
}

void strength_summary(const strength_params *s, char *buf, size_t len)
{
  snprintf(buf, len, ", c = %.6g Pa, phi = %.6g deg, psi = %.6g deg", s->c_peak, s->friction_angle,
           s->dilatancy_angle);
}

int strength_has_linear_softening(const strength_params *s)
{
  return s->kappa_r > 0.0 && s->c_res != s->c_peak;
}

double strength_cohesion_linear(const strength_params *s, double kappa)
{
  double x = 1.0 - kappa / s->kappa_r;
  if (x < 0.0)
    x = 0.0;
  if (x > 1.0)
    x = 1.0;
  return s->c_res + (s->c_peak - s->c_res) * x;
}

/* The softening law: c(kappa) = c_r + (c - c_r) max(0, 1 - kappa / kappa_r),
 * kappa = sum (deps_p1 - deps_p3); kappa_r = 0 means c until
 * the point has failed (MAT_FLAG_FAILED) and c_r after. */
double strength_cohesion(const strength_params *s, double kappa, unsigned flags)
{
  if (s->c_res == s->c_peak)
    return s->c_peak;
  if (s->kappa_r <= 0.0)
    return (flags & MAT_FLAG_FAILED) ? s->c_res : s->c_peak;
  return strength_cohesion_linear(s, kappa);
}

double strength_softening_cohesion(const strength_params *s, double kappa, double c0,
                                   strength_dkappa_fn dkappa, void *ctx)
{
  double a, fa, b, fb, x, fx, tol;
  int it;

  if (!strength_has_linear_softening(s))
    return c0;
  tol = 1e-13 * fmax(fabs(s->c_peak), fabs(s->c_res)) + 1e-300;
  a = c0;
  fa = strength_cohesion_linear(s, kappa + dkappa(ctx, a)) - a;
  if (fabs(fa) <= tol)
    return a;
  b = s->c_res;
  fb = strength_cohesion_linear(s, kappa + dkappa(ctx, b)) - b;
  if (fabs(fb) <= tol || (fa > 0.0) == (fb > 0.0))
    return b; /* c0 == c_r, or the bracket degenerated: the residual surface */
  for (it = 0; it < 200; it++) {
    x = (a * fb - b * fa) / (fb - fa);
    fx = strength_cohesion_linear(s, kappa + dkappa(ctx, x)) - x;
    if (fabs(fx) <= tol)
      return x;
    if ((fx > 0.0) == (fb > 0.0))
      fa *= 0.5; /* Illinois: halve the stale end so that it moves */
    else {
      a = b;
      fa = fb;
    }
    b = x;
    fb = fx;
    if (fabs(b - a) <= 1e-15 * fabs(s->c_peak))
      break;
  }
  return b;
}
