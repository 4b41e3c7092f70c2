/*
 * material.c -- the prepared parameters of the materials and the pieces of
 * elasticity that every constitutive model shares.
 *
 * Elasticity: isotropic Hooke, Ono, Nishida & Kiyono (2006) eq. (18)-(19),
 * Lame constants lambda = E nu / ((1 + nu)(1 - 2 nu)), mu = E / (2 (1 + nu)),
 * P-wave speed sqrt(E (1 - nu) / ((1 + nu)(1 - 2 nu) rho)) (docs/design.md section 2,
 * used by the artificial viscosity, eq. (29)-(32), and the CFL condition).
 * The models' own parameters are completed by their prepare (the tables
 * of lib/models.c), through the table only.
 */
#include "material.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Blocks of the models start at multiples of this within the allocation. */
#define MAT_BLOCK_ALIGN 16

static size_t mat_round_up(size_t n)
{
  return (n + MAT_BLOCK_ALIGN - 1) / MAT_BLOCK_ALIGN * MAT_BLOCK_ALIGN;
}

static void mat_elastic_init(mat_params *p, const cfg_material *m)
{
  double E = m->young, nu = m->poisson;

  p->model = m->model;
  p->rho0 = m->density;
  p->young = E;
  p->poisson = nu;
  p->lambda = E * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
  p->mu = E / (2.0 * (1.0 + nu));
  p->bulk = E / (3.0 * (1.0 - 2.0 * nu));
  p->inv2mu = 0.5 / p->mu;
  p->lam_vol = p->lambda / (2.0 * p->mu * (3.0 * p->lambda + 2.0 * p->mu));
  p->wave_speed = sqrt(E * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu) * m->density));
  p->k0 = m->k0 >= 0.0 ? m->k0 : nu / (1.0 - nu);
}

mat_params *mat_prepare(const cfg_material *m, size_t n, double dx)
{
  size_t i, size = mat_round_up(n * sizeof(mat_params)), at;
  unsigned char *mem;
  mat_params *p;

  for (i = 0; i < n; i++) {
    if (!m[i].model || m[i].params_size != m[i].model->params_size ||
        (m[i].params_size && !m[i].params))
      return NULL;
    size += mat_round_up(m[i].params_size);
  }
  mem = calloc(1, size ? size : 1);
  if (!mem)
    return NULL;
  p = (mat_params *)mem;
  at = mat_round_up(n * sizeof(mat_params));
  for (i = 0; i < n; i++) {
    void *block = m[i].params_size ? mem + at : NULL;
    mat_elastic_init(&p[i], &m[i]);
    if (block)
      memcpy(block, m[i].params, m[i].params_size);
    m[i].model->prepare(block, &p[i], dx);
    p[i].block = block;
    at += mat_round_up(m[i].params_size);
  }
  return p;
}

double mat_input_number(const mat_input *in, const char *key, double absent)
{
  double x;
  return in->number(in->ctx, key, &x) ? x : absent;
}

int mat_input_has(const mat_input *in, const char *key)
{
  double x;
  return in->number(in->ctx, key, &x);
}

int mat_input_choice(const mat_input *in, const char *key, int absent)
{
  int r = in->choice(in->ctx, key);
  return r >= 0 ? r : absent;
}

void mat_input_error(const mat_input *in, const char *key, const char *fmt, ...)
{
  char msg[512];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  in->error(in->ctx, key, msg);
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

double mat_plastic_shear_strain(const double de[4])
{
  /* in-plane eigenvalues m +- r of (xx, yy, xy), and zz */
  const double m = 0.5 * (de[0] + de[1]), hd = 0.5 * (de[0] - de[1]);
  const double r = sqrt(hd * hd + de[3] * de[3]);
  const double hi = fmax(m + r, de[2]), lo = fmin(m - r, de[2]);
  return hi - lo;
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
