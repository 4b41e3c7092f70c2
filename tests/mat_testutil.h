/*
 * mat_testutil.h -- helpers for the constitutive model tests
 * (test_material.c, test_mohr_coulomb.c, test_drucker_prager.c,
 * test_point.c).  Everything is static inline so that the header links into
 * no other suite.  Principal stresses are computed here with GSL
 * (gsl_eigen_symm), independently of mat_principal_decompose.
 */
#ifndef SPHSOIL_MAT_TESTUTIL_H
#define SPHSOIL_MAT_TESTUTIL_H

#include <fenv.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_eigen.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_matrix.h>
#include <gsl/gsl_vector.h>

#include "config.h"
#include "drucker_prager.h"
#include "material.h"
#include "models.h"
#include "mohr_coulomb.h"
#include "point.h"

static inline void tu_traps(void)
{
  gsl_set_error_handler_off();
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
}

/* xorshift64* with a fixed seed per test */
typedef struct tu_rng {
  uint64_t s;
} tu_rng;

static inline double tu_uniform(tu_rng *r, double a, double b)
{
  uint64_t x = r->s;
  x ^= x >> 12;
  x ^= x << 25;
  x ^= x >> 27;
  r->s = x;
  return a + (b - a) * ((double)((x * 2685821657736338717ull) >> 11) / 9007199254740992.0);
}

/* A material of the registered model named model: E = 1e7 Pa, nu = 0.3,
 * rho = 1800 kg/m^3, K0 from nu, and for Mohr-Coulomb and Drucker-Prager
 * c (Pa), phi and psi (deg), c_r = c, no softening, no tension cut-off,
 * the return mapping.  Its parameter block is allocated: release it with
 * cfg_material_clear (mat_prepare and point_create_from_cfg copy it). */
static inline cfg_material tu_material(const char *model, double c, double phi, double psi)
{
  cfg_material m;
  memset(&m, 0, sizeof m);
  strcpy(m.name, "test");
  m.model = models_find(model);
  m.density = 1800.0;
  m.young = 1.0e7;
  m.poisson = 0.3;
  m.k0 = -1.0;
  if (m.model && m.model->params_size) {
    m.params = calloc(1, m.model->params_size);
    m.params_size = m.params ? m.model->params_size : 0;
  }
  if (m.params && (m.model == &mc_model || m.model == &dp_model)) {
    /* the strength is the first member of both blocks */
    strength_params *st = m.params;
    st->c_peak = c;
    st->c_res = c;
    st->softening_strain = 0.0;
    st->friction_angle = phi;
    st->dilatancy_angle = psi;
    st->tensile_strength = -1.0;
  }
  return m;
}

/* The strength of a Mohr-Coulomb or Drucker-Prager material, as given and
 * as prepared. */
static inline strength_params *tu_strength(cfg_material *m)
{
  return m->params;
}
static inline const strength_params *tu_pst(const mat_params *p)
{
  return p->block;
}

/* The block of a Mohr-Coulomb material. */
static inline mc_params *tu_mc(cfg_material *m)
{
  return m->params;
}

/* The prepared parameters of m alone (no lattice), m released: one
 * allocation, free() it.  NULL when out of memory. */
static inline mat_params *tu_prepare_clear(cfg_material *m)
{
  mat_params *p = mat_prepare(m, 1, 0.0);
  cfg_material_clear(m);
  return p;
}

/* Principal stresses of (xx yy zz xy), descending, and the eigenvectors
 * (columns of V, 3x3, row-major) by GSL. */
static inline void tu_eigen(const double sig[4], double ev[3], double V[9])
{
  double a[9] = {sig[0], sig[3], 0.0, sig[3], sig[1], 0.0, 0.0, 0.0, sig[2]};
  gsl_matrix_view A = gsl_matrix_view_array(a, 3, 3);
  gsl_vector *e = gsl_vector_alloc(3);
  gsl_matrix *v = gsl_matrix_alloc(3, 3);
  gsl_eigen_symmv_workspace *w = gsl_eigen_symmv_alloc(3);
  int i, j;
  gsl_eigen_symmv(&A.matrix, e, v, w);
  gsl_eigen_symmv_sort(e, v, GSL_EIGEN_SORT_VAL_DESC);
  for (i = 0; i < 3; i++) {
    ev[i] = gsl_vector_get(e, i);
    for (j = 0; j < 3; j++)
      V[3 * i + j] = gsl_matrix_get(v, i, j);
  }
  gsl_eigen_symmv_free(w);
  gsl_matrix_free(v);
  gsl_vector_free(e);
}

/* Components of a symmetric tensor (xx yy zz xy) in the basis V (columns). */
static inline void tu_in_basis(const double t[4], const double V[9], double out[3])
{
  double T[9] = {t[0], t[3], 0.0, t[3], t[1], 0.0, 0.0, 0.0, t[2]};
  int k, i, j;
  for (k = 0; k < 3; k++) {
    double s = 0.0;
    for (i = 0; i < 3; i++)
      for (j = 0; j < 3; j++)
        s += V[3 * i + k] * T[3 * i + j] * V[3 * j + k];
    out[k] = s;
  }
}

/* Off-diagonal size of t in the basis V (0 when coaxial). */
static inline double tu_offdiag(const double t[4], const double V[9])
{
  double T[9] = {t[0], t[3], 0.0, t[3], t[1], 0.0, 0.0, 0.0, t[2]};
  double m = 0.0;
  int k, l, i, j;
  for (k = 0; k < 3; k++)
    for (l = k + 1; l < 3; l++) {
      double s = 0.0;
      for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
          s += V[3 * i + k] * T[3 * i + j] * V[3 * j + l];
      m = fmax(m, fabs(s));
    }
  return m;
}

static inline double tu_absmax(const double *v, int n)
{
  double m = 0.0;
  int i;
  for (i = 0; i < n; i++)
    m = fmax(m, fabs(v[i]));
  return m;
}

/* Solve the 3x3 system G x = y (columns g0 g1 g2); 0 if singular. */
static inline int tu_solve3(const double g0[3], const double g1[3], const double g2[3],
                            const double y[3], double x[3])
{
  double det = g0[0] * (g1[1] * g2[2] - g1[2] * g2[1]) - g1[0] * (g0[1] * g2[2] - g0[2] * g2[1]) +
               g2[0] * (g0[1] * g1[2] - g0[2] * g1[1]);
  double sc = (fabs(g0[0]) + fabs(g0[1]) + fabs(g0[2])) *
              (fabs(g1[0]) + fabs(g1[1]) + fabs(g1[2])) * (fabs(g2[0]) + fabs(g2[1]) + fabs(g2[2]));
  if (!(fabs(det) > 1e-12 * sc))
    return 0;
  x[0] = (y[0] * (g1[1] * g2[2] - g1[2] * g2[1]) - g1[0] * (y[1] * g2[2] - y[2] * g2[1]) +
          g2[0] * (y[1] * g1[2] - y[2] * g1[1])) /
         det;
  x[1] = (g0[0] * (y[1] * g2[2] - y[2] * g2[1]) - y[0] * (g0[1] * g2[2] - g0[2] * g2[1]) +
          g2[0] * (g0[1] * y[2] - g0[2] * y[1])) /
         det;
  x[2] = (g0[0] * (g1[1] * y[2] - g1[2] * y[1]) - g1[0] * (g0[1] * y[2] - g0[2] * y[1]) +
          y[0] * (g0[1] * g1[2] - g0[2] * g1[1])) /
         det;
  return 1;
}

/*
 * Is x in the cone of the n generators g (3-vectors)?  By Caratheodory's
 * theorem it is iff it is a non-negative combination of at most three of
 * them; singles and pairs are tried by least squares, triples by solving.
 * rtol: residual relative to |x|.
 */
static inline int tu_in_cone(const double x[3], double (*g)[3], int n, double rtol)
{
  double nx = sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
  int i, j, k, l;
  if (nx == 0.0)
    return 1;
  for (i = 0; i < n; i++) {
    double gg = g[i][0] * g[i][0] + g[i][1] * g[i][1] + g[i][2] * g[i][2];
    double t = (x[0] * g[i][0] + x[1] * g[i][1] + x[2] * g[i][2]) / gg, r = 0.0;
    if (t < 0.0)
      continue;
    for (l = 0; l < 3; l++)
      r += (x[l] - t * g[i][l]) * (x[l] - t * g[i][l]);
    if (sqrt(r) <= rtol * nx)
      return 1;
  }
  for (i = 0; i < n; i++)
    for (j = i + 1; j < n; j++) {
      double a11 = 0, a12 = 0, a22 = 0, b1 = 0, b2 = 0, det, t1, t2, r = 0.0;
      for (l = 0; l < 3; l++) {
        a11 += g[i][l] * g[i][l];
        a12 += g[i][l] * g[j][l];
        a22 += g[j][l] * g[j][l];
        b1 += g[i][l] * x[l];
        b2 += g[j][l] * x[l];
      }
      det = a11 * a22 - a12 * a12;
      if (!(det > 1e-12 * a11 * a22))
        continue;
      t1 = (b1 * a22 - a12 * b2) / det;
      t2 = (a11 * b2 - a12 * b1) / det;
      if (t1 < -rtol * nx || t2 < -rtol * nx)
        continue;
      for (l = 0; l < 3; l++)
        r += (x[l] - t1 * g[i][l] - t2 * g[j][l]) * (x[l] - t1 * g[i][l] - t2 * g[j][l]);
      if (sqrt(r) <= rtol * nx)
        return 1;
    }
  for (i = 0; i < n; i++)
    for (j = i + 1; j < n; j++)
      for (k = j + 1; k < n; k++) {
        double t[3];
        if (!tu_solve3(g[i], g[j], g[k], x, t))
          continue;
        if (t[0] >= -rtol && t[1] >= -rtol && t[2] >= -rtol)
          return 1;
      }
  return 0;
}

/* Elastic strain increment that takes sig0 to sigB. */
static inline void tu_deps_for(const mat_params *p, const double sig0[4], const double sigB[4],
                               double deps[4])
{
  double d[4];
  int i;
  for (i = 0; i < 4; i++)
    d[i] = sigB[i] - sig0[i];
  mat_elastic_strain(p, d, deps);
}

/* A random plane-strain stress: in-plane eigenvalues and angle, zz. */
static inline void tu_random_stress(tu_rng *r, double lo, double hi, double sig[4])
{
  double e1 = tu_uniform(r, lo, hi), e2 = tu_uniform(r, lo, hi), zz = tu_uniform(r, lo, hi);
  double th = tu_uniform(r, 0.0, 3.14159265358979), m = 0.5 * (e1 + e2), h = 0.5 * (e1 - e2);
  sig[0] = m + h * cos(2.0 * th);
  sig[1] = m - h * cos(2.0 * th);
  sig[2] = zz;
  sig[3] = h * sin(2.0 * th);
}

/*
 * Unconfined plane-strain compression (docs/design.md section 4): eps_zz = 0,
 * sigma_xx = sigma_xy = 0 by stress control, eps_yy driven by -de per
 * step.  Records the axial stress -sigma_yy, axial strain -eps_yy and
 * volumetric strain eps_xx + eps_yy + eps_zz after each step.  Returns the
 * first failing status.
 */
static inline sphsoil_status tu_compression(sphsoil_point *pt, double de, int nsteps, double *q,
                                            double *ea, double *ev)
{
  const int ctl[4] = {1, 0, 0, 1};
  const double target[4] = {0.0, 0.0, 0.0, 0.0};
  const double deps[4] = {0.0, -de, 0.0, 0.0};
  int i;
  for (i = 0; i < nsteps; i++) {
    double s[4], e[4];
    sphsoil_status st = sphsoil_point_step(pt, deps, ctl, target, s);
    if (st != SPHSOIL_OK)
      return st;
    sphsoil_point_get_strain(pt, e, NULL, NULL);
    q[i] = -s[1];
    ea[i] = -e[1];
    ev[i] = e[0] + e[1] + e[2];
  }
  return SPHSOIL_OK;
}

#endif
