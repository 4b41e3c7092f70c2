/*
 * material.c -- material parameters, the model table and the pieces of
 * elasticity and softening that every constitutive model shares.
 *
 * Elasticity: isotropic Hooke, Ono, Nishida & Kiyono (2006) eq. (18)-(19),
 * Lame constants lambda = E nu / ((1 + nu)(1 - 2 nu)), mu = E / (2 (1 + nu)),
 * P-wave speed sqrt(E (1 - nu) / ((1 + nu)(1 - 2 nu) rho)) (docs/design.md section 2,
 * used by the artificial viscosity, eq. (29)-(32), and the CFL condition).
 *
 * Softening (docs/design.md section 2): c(kappa) = c_r + (c - c_r) max(0, 1 - kappa / kappa_r).
 * kappa is the accumulated equivalent plastic strain,
 *   dkappa = sqrt(2/3 dev(deps_p) : dev(deps_p)),
 * the von Mises measure of the plastic strain increment (for the plane
 * strain simple shear of a Mohr-Coulomb plane with psi = 0 it is
 * gamma_p / sqrt(3)).  It counts every plastic strain, including the
 * opening of a tension crack: a cracked point loses its cohesion.
 * kappa_r = 0 is the paper's sudden drop: the cohesion is the peak value
 * until the point has failed (MAT_FLAG_FAILED, set by the model on the
 * first plastic increment) and c_r after.
 */
#include "material.h"

#include <math.h>
#include <stddef.h>

#include "drucker_prager.h"
#include "elastic.h"
#include "mohr_coulomb.h"

/* Indexed by cfg_model. */
static const mat_model mat_models[MODEL_COUNT] = {
    [MODEL_ELASTIC] = {"elastic", elastic_update, elastic_yield},
    [MODEL_MOHR_COULOMB] = {"mohr_coulomb", mc_update, mc_yield},
    [MODEL_DRUCKER_PRAGER] = {"drucker_prager", dp_update, dp_yield},
};

const mat_model *mat_model_get(cfg_model model)
{
  if ((int)model < 0 || (int)model >= MODEL_COUNT)
    return NULL;
  return &mat_models[model];
}

void mat_params_init(mat_params *p, const cfg_material *m)
{
  const double deg = MAT_PI / 180.0;
  double E = m->young, nu = m->poisson;

  p->model = m->model;
  p->integration = m->integration;
  p->rho0 = m->density;
  p->young = E;
  p->poisson = nu;
  p->lambda = E * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
  p->mu = E / (2.0 * (1.0 + nu));
  p->bulk = E / (3.0 * (1.0 - 2.0 * nu));
  p->inv2mu = 0.5 / p->mu;
  p->lam_vol = p->lambda / (2.0 * p->mu * (3.0 * p->lambda + 2.0 * p->mu));
  p->wave_speed = sqrt(E * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu) * m->density));
  p->c_peak = m->cohesion;
  p->c_res = m->residual_cohesion;
  p->kappa_r = m->softening_strain > 0.0 ? m->softening_strain : 0.0;
  p->phi = m->friction_angle * deg;
  p->psi = m->dilatancy_angle * deg;
  p->sin_phi = sin(p->phi);
  p->cos_phi = cos(p->phi);
  p->sin_psi = sin(p->psi);
  p->cos_psi = cos(p->psi);
  /* sin(0) is exactly 0 in IEEE arithmetic; keep it so for phi = 0. */
  if (m->friction_angle == 0.0)
    p->sin_phi = 0.0, p->cos_phi = 1.0;
  if (m->dilatancy_angle == 0.0)
    p->sin_psi = 0.0, p->cos_psi = 1.0;
  p->tensile_strength = m->tensile_strength;
  p->k0 = m->k0 >= 0.0 ? m->k0 : nu / (1.0 - nu);
  mc_prepare(p);
}

int mat_has_linear_softening(const mat_params *p)
{
  return p->kappa_r > 0.0 && p->c_res != p->c_peak;
}

double mat_cohesion_linear(const mat_params *p, double kappa)
{
  double x = 1.0 - kappa / p->kappa_r;
  if (x < 0.0)
    x = 0.0;
  if (x > 1.0)
    x = 1.0;
  return p->c_res + (p->c_peak - p->c_res) * x;
}

/* The softening law: c(kappa) = c_r + (c - c_r) max(0, 1 - kappa / kappa_r),
 * kappa = sum sqrt(2/3 dev(deps_p):dev(deps_p)); kappa_r = 0 means c until
 * the point has failed (MAT_FLAG_FAILED) and c_r after. */
double mat_cohesion(const mat_params *p, double kappa, unsigned flags)
{
  if (p->c_res == p->c_peak)
    return p->c_peak;
  if (p->kappa_r <= 0.0)
    return (flags & MAT_FLAG_FAILED) ? p->c_res : p->c_peak;
  return mat_cohesion_linear(p, kappa);
}

double mat_softening_cohesion(const mat_params *p, double kappa, double c0, mat_dkappa_fn dkappa,
                              void *ctx)
{
  double a, fa, b, fb, x, fx, tol;
  int it;

  if (!mat_has_linear_softening(p))
    return c0;
  tol = 1e-13 * fmax(fabs(p->c_peak), fabs(p->c_res)) + 1e-300;
  a = c0;
  fa = mat_cohesion_linear(p, kappa + dkappa(ctx, a)) - a;
  if (fabs(fa) <= tol)
    return a;
  b = p->c_res;
  fb = mat_cohesion_linear(p, kappa + dkappa(ctx, b)) - b;
  if (fabs(fb) <= tol || (fa > 0.0) == (fb > 0.0))
    return b; /* c0 == c_r, or the bracket degenerated: the residual surface */
  for (it = 0; it < 200; it++) {
    x = (a * fb - b * fa) / (fb - fa);
    fx = mat_cohesion_linear(p, kappa + dkappa(ctx, x)) - x;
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
    if (fabs(b - a) <= 1e-15 * fabs(p->c_peak))
      break;
  }
  return b;
}

void mat_elastic_increment(const mat_params *p, double sig[4], const double deps[4])
{
  double ltr = p->lambda * (deps[0] + deps[1] + deps[2]);
  double m2 = 2.0 * p->mu;
  sig[0] += ltr + m2 * deps[0];
  sig[1] += ltr + m2 * deps[1];
  sig[2] += ltr + m2 * deps[2];
  sig[3] += m2 * deps[3];
}

void mat_elastic_strain(const mat_params *p, const double sig[4], double eps[4])
{
  const double inv2mu = p->inv2mu;
  const double vol = p->lam_vol * (sig[0] + sig[1] + sig[2]);
  eps[0] = inv2mu * sig[0] - vol;
  eps[1] = inv2mu * sig[1] - vol;
  eps[2] = inv2mu * sig[2] - vol;
  eps[3] = inv2mu * sig[3];
}

double mat_strain_energy_density(const mat_params *p, const double sig[4])
{
  double tr = sig[0] + sig[1] + sig[2], m = tr / 3.0;
  double sx = sig[0] - m, sy = sig[1] - m, sz = sig[2] - m;
  double ss = sx * sx + sy * sy + sz * sz + 2.0 * sig[3] * sig[3];
  return tr * tr / (18.0 * p->bulk) + ss / (4.0 * p->mu);
}

double mat_equivalent_strain(const double de[4])
{
  double m = (de[0] + de[1] + de[2]) / 3.0;
  double ex = de[0] - m, ey = de[1] - m, ez = de[2] - m;
  return sqrt(2.0 / 3.0 * (ex * ex + ey * ey + ez * ez + 2.0 * de[3] * de[3]));
}

void mat_principal_values(const double sig[4], mat_principal *pr)
{
  double m = 0.5 * (sig[0] + sig[1]), hd = 0.5 * (sig[0] - sig[1]);
  /* sqrt of the sum, not hypot: stresses are far from overflow, and hypot
   * cost 3 % of an elasto-plastic step */
  double r = sqrt(hd * hd + sig[3] * sig[3]);
  double la = m + r, lb = m - r, zz = sig[2];

  pr->hd = hd;
  pr->sxy = sig[3];
  pr->r = r;
  if (zz >= la) {
    pr->izz = 0;
    pr->s[0] = zz, pr->s[1] = la, pr->s[2] = lb;
  } else if (zz >= lb) {
    pr->izz = 1;
    pr->s[0] = la, pr->s[1] = zz, pr->s[2] = lb;
  } else {
    pr->izz = 2;
    pr->s[0] = la, pr->s[1] = lb, pr->s[2] = zz;
  }
}

void mat_principal_directions(mat_principal *pr)
{
  const double r = pr->r;

  if (r > 0.0) {
    pr->c2 = pr->hd / r;
    pr->s2 = pr->sxy / r;
  } else {
    pr->c2 = 1.0;
    pr->s2 = 0.0;
  }
}

void mat_principal_decompose(const double sig[4], mat_principal *pr)
{
  mat_principal_values(sig, pr);
  mat_principal_directions(pr);
}

void mat_principal_compose(const mat_principal *pr, const double s[3], double sig[4])
{
  /* the in-plane pair are the two slots other than izz, in order */
  int ia = pr->izz == 0 ? 1 : 0;
  int ib = pr->izz == 2 ? 1 : 2;
  double m = 0.5 * (s[ia] + s[ib]), r = 0.5 * (s[ia] - s[ib]);
  sig[0] = m + r * pr->c2;
  sig[1] = m - r * pr->c2;
  sig[2] = s[pr->izz];
  sig[3] = r * pr->s2;
}
