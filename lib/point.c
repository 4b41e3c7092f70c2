/*
 * point.c -- the single material point driver: the constitutive models of
 * lib/material.h without particles, with mixed strain/stress control.
 *
 * A mixed step imposes the strain increment on the components with
 * stress_controlled[k] == 0 and solves the others so that the stress
 * reaches target_sigma.  Every trial calls the model's update from the
 * state at the start of the increment (so the result is the model's own
 * response to one increment, not a sum of partial steps).  Newton's method
 * on the controlled stresses with the Jacobian by forward differences (the
 * consistent tangent of the algorithm, which the model interface does not
 * expose; for the piecewise-linear Mohr-Coulomb return it is exact within
 * one return region), started from the elastic predictor, with step
 * halving when the residual grows, converged when
 * |sigma_k - target_k| <= 1e-10 max(|target|, |sigma|) on every controlled k,
 * at most POINT_MAX_ITER iterations.
 */
#include "point.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const point_comp[4] = {"xx", "yy", "zz", "xy"};

int point_create_from_cfg(const cfg_material *m, sphsoil_point **out)
{
  sphsoil_point *pt;
  if (!out)
    return SPHSOIL_ERR_ARG;
  *out = NULL;
  if (!m || !(m->young > 0.0) || !(m->poisson > 0.0 && m->poisson < 0.5) || !(m->density > 0.0) ||
      !m->model || m->params_size != m->model->params_size || (m->params_size && !m->params))
    return SPHSOIL_ERR_ARG;
  pt = calloc(1, sizeof *pt);
  if (!pt)
    return SPHSOIL_ERR_NOMEM;
  pt->par = mat_prepare(m, 1, 0.0); /* no lattice: no regularisation of softening */
  if (!pt->par) {
    free(pt);
    return SPHSOIL_ERR_NOMEM;
  }
  *out = pt;
  return SPHSOIL_OK;
}

void sphsoil_point_destroy(sphsoil_point *p)
{
  if (p)
    free(p->par);
  free(p);
}

const char *sphsoil_point_errmsg(const sphsoil_point *p)
{
  return p ? p->msg : "NULL material point";
}

static int point_finite4(const double v[4])
{
  return isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]) && isfinite(v[3]);
}

sphsoil_status sphsoil_point_set_stress(sphsoil_point *p, const double sigma[4])
{
  if (!p)
    return SPHSOIL_ERR_ARG;
  if (!sigma || !point_finite4(sigma)) {
    snprintf(p->msg, sizeof p->msg, "sphsoil_point_set_stress: %s",
             sigma ? "stress is not finite" : "sigma is NULL");
    return SPHSOIL_ERR_ARG;
  }
  memcpy(p->sig, sigma, sizeof p->sig);
  p->msg[0] = '\0';
  return SPHSOIL_OK;
}

sphsoil_status sphsoil_point_get_stress(const sphsoil_point *p, double sigma[4])
{
  if (!p || !sigma)
    return SPHSOIL_ERR_ARG;
  memcpy(sigma, p->sig, sizeof p->sig);
  return SPHSOIL_OK;
}

sphsoil_status sphsoil_point_get_strain(const sphsoil_point *p, double eps[4],
                                        double eps_plastic[4], double *kappa)
{
  if (!p)
    return SPHSOIL_ERR_ARG;
  if (eps)
    memcpy(eps, p->eps, sizeof p->eps);
  if (eps_plastic)
    memcpy(eps_plastic, p->eps_p, sizeof p->eps_p);
  if (kappa)
    *kappa = p->kappa;
  return SPHSOIL_OK;
}

double sphsoil_point_yield(const sphsoil_point *p)
{
  if (!p)
    return NAN;
  return p->par->model->yield(p->par, p->sig, p->kappa, p->flags);
}

/* One update from the state at the start of the increment. */
static int point_eval(const sphsoil_point *pt, const double d[4], double s[4], double *k,
                      unsigned *fl, mat_result *res)
{
  memcpy(s, pt->sig, sizeof pt->sig);
  *k = pt->kappa;
  *fl = pt->flags;
  return pt->par->model->update(pt->par, s, d, k, fl, res);
}

/* Solve A x = b (n <= 4) by Gaussian elimination with partial pivoting;
 * -1 if singular. A and b are overwritten. */
static int point_solve(int n, double A[4][4], double b[4], double x[4])
{
  int i, j, k, piv;
  double amax = 0.0;
  for (i = 0; i < n; i++)
    for (j = 0; j < n; j++)
      amax = fmax(amax, fabs(A[i][j]));
  if (!(amax > 0.0))
    return -1;
  for (k = 0; k < n; k++) {
    piv = k;
    for (i = k + 1; i < n; i++)
      if (fabs(A[i][k]) > fabs(A[piv][k]))
        piv = i;
    if (!(fabs(A[piv][k]) > 1e-13 * amax))
      return -1;
    if (piv != k) {
      for (j = 0; j < n; j++) {
        double t = A[k][j];
        A[k][j] = A[piv][j];
        A[piv][j] = t;
      }
      {
        double t = b[k];
        b[k] = b[piv];
        b[piv] = t;
      }
    }
    for (i = k + 1; i < n; i++) {
      double f = A[i][k] / A[k][k];
      for (j = k; j < n; j++)
        A[i][j] -= f * A[k][j];
      b[i] -= f * b[k];
    }
  }
  for (i = n - 1; i >= 0; i--) {
    double s = b[i];
    for (j = i + 1; j < n; j++)
      s -= A[i][j] * x[j];
    x[i] = s / A[i][i];
  }
  return 0;
}

/* Elastic stiffness as a 4x4 matrix on (xx yy zz xy) with tensor shear. */
static double point_delastic(const mat_params *p, int i, int j)
{
  if (i == 3 || j == 3)
    return (i == j) ? 2.0 * p->mu : 0.0;
  return p->lambda + (i == j ? 2.0 * p->mu : 0.0);
}

static double point_resnorm(int ns, const int *idx, const double s[4], const double target[4],
                            double *scale)
{
  double r = 0.0, sc = 0.0;
  int i;
  for (i = 0; i < ns; i++) {
    r = fmax(r, fabs(s[idx[i]] - target[idx[i]]));
    sc = fmax(sc, fabs(target[idx[i]]));
  }
  for (i = 0; i < 4; i++)
    sc = fmax(sc, fabs(s[i]));
  *scale = sc;
  return r;
}

static void point_commit(sphsoil_point *pt, const double d[4], const double s[4], double k,
                         unsigned fl, const mat_result *res, double sigma_out[4])
{
  int i;
  for (i = 0; i < 4; i++) {
    pt->eps[i] += d[i];
    pt->eps_p[i] += res->deps_p[i];
  }
  memcpy(pt->sig, s, sizeof pt->sig);
  pt->kappa = k;
  pt->flags = fl;
  pt->msg[0] = '\0';
  if (sigma_out)
    memcpy(sigma_out, s, sizeof pt->sig);
}

sphsoil_status sphsoil_point_step(sphsoil_point *p, const double deps[4],
                                  const int stress_controlled[4], const double target_sigma[4],
                                  double sigma_out[4])
{
  int idx[4], ns = 0, i, j, it;
  double d[4], s[4], k, r, scale, strain_scale;
  unsigned fl;
  mat_result res;

  if (!p)
    return SPHSOIL_ERR_ARG;
  if (!deps || !point_finite4(deps)) {
    snprintf(p->msg, sizeof p->msg, "sphsoil_point_step: %s",
             deps ? "strain increment is not finite" : "deps is NULL");
    return SPHSOIL_ERR_ARG;
  }
  for (i = 0; i < 4; i++)
    if (stress_controlled && stress_controlled[i])
      idx[ns++] = i;
  if (ns > 0 && !target_sigma) {
    snprintf(p->msg, sizeof p->msg, "sphsoil_point_step: target_sigma is NULL");
    return SPHSOIL_ERR_ARG;
  }
  for (i = 0; i < ns; i++)
    if (!isfinite(target_sigma[idx[i]])) {
      snprintf(p->msg, sizeof p->msg, "sphsoil_point_step: target sigma_%s is not finite",
               point_comp[idx[i]]);
      return SPHSOIL_ERR_ARG;
    }
  memcpy(d, deps, sizeof d);
  p->last_iterations = 0;

  if (ns > 0) {
    /* elastic predictor for the controlled components */
    double A[4][4], b[4], x[4];
    for (i = 0; i < ns; i++) {
      b[i] = target_sigma[idx[i]] - p->sig[idx[i]];
      for (j = 0; j < 4; j++)
        if (!(stress_controlled[j]))
          b[i] -= point_delastic(p->par, idx[i], j) * deps[j];
      for (j = 0; j < ns; j++)
        A[i][j] = point_delastic(p->par, idx[i], idx[j]);
    }
    if (point_solve(ns, A, b, x) == 0)
      for (i = 0; i < ns; i++)
        d[idx[i]] = x[i];
  }
  if (point_eval(p, d, s, &k, &fl, &res) != 0 || !point_finite4(s)) {
    snprintf(p->msg, sizeof p->msg, "material point: the %s update failed", p->par->model->name);
    return SPHSOIL_ERR_MATERIAL;
  }
  if (ns == 0) {
    point_commit(p, d, s, k, fl, &res, sigma_out);
    return SPHSOIL_OK;
  }

  r = point_resnorm(ns, idx, s, target_sigma, &scale);
  for (it = 0; it < POINT_MAX_ITER; it++) {
    double J[4][4], rhs[4], dx[4], lam, best_r, best_d[4];
    p->last_iterations = it;
    if (r <= 1e-10 * scale) {
      point_commit(p, d, s, k, fl, &res, sigma_out);
      return SPHSOIL_OK;
    }
    /* forward-difference Jacobian of the controlled stresses */
    strain_scale = 0.0;
    for (i = 0; i < 4; i++)
      strain_scale = fmax(strain_scale, fabs(d[i]));
    strain_scale = fmax(strain_scale, scale / p->par->young);
    strain_scale = fmax(strain_scale, 1e-12);
    for (j = 0; j < ns; j++) {
      double dj[4], sj[4], kj, h = 1e-7 * strain_scale;
      unsigned flj;
      mat_result rj;
      memcpy(dj, d, sizeof dj);
      dj[idx[j]] += h;
      if (point_eval(p, dj, sj, &kj, &flj, &rj) != 0 || !point_finite4(sj)) {
        snprintf(p->msg, sizeof p->msg, "material point: the %s update failed",
                 p->par->model->name);
        return SPHSOIL_ERR_MATERIAL;
      }
      for (i = 0; i < ns; i++)
        J[i][j] = (sj[idx[i]] - s[idx[i]]) / h;
    }
    for (i = 0; i < ns; i++)
      rhs[i] = target_sigma[idx[i]] - s[idx[i]];
    if (point_solve(ns, J, rhs, dx) != 0) {
      /* singular tangent (e.g. a perfectly plastic direction): elastic step */
      double A[4][4];
      for (i = 0; i < ns; i++) {
        rhs[i] = target_sigma[idx[i]] - s[idx[i]];
        for (j = 0; j < ns; j++)
          A[i][j] = point_delastic(p->par, idx[i], idx[j]);
      }
      if (point_solve(ns, A, rhs, dx) != 0)
        break;
    }
    /* step halving on the residual */
    best_r = HUGE_VAL;
    memcpy(best_d, d, sizeof d);
    for (lam = 1.0; lam > 1.0 / 300.0; lam *= 0.5) {
      double dt[4], st[4], kt, rt, sct;
      unsigned flt;
      mat_result rest;
      memcpy(dt, d, sizeof dt);
      for (i = 0; i < ns; i++)
        dt[idx[i]] += lam * dx[i];
      if (point_eval(p, dt, st, &kt, &flt, &rest) != 0 || !point_finite4(st))
        continue;
      rt = point_resnorm(ns, idx, st, target_sigma, &sct);
      if (rt < best_r) {
        best_r = rt;
        memcpy(best_d, dt, sizeof dt);
      }
      if (rt < r)
        break;
    }
    if (!(best_r < HUGE_VAL))
      break;
    memcpy(d, best_d, sizeof d);
    if (point_eval(p, d, s, &k, &fl, &res) != 0 || !point_finite4(s))
      break;
    r = point_resnorm(ns, idx, s, target_sigma, &scale);
  }
  if (r <= 1e-10 * scale) {
    p->last_iterations = POINT_MAX_ITER;
    point_commit(p, d, s, k, fl, &res, sigma_out);
    return SPHSOIL_OK;
  }
  {
    int worst = idx[0];
    for (i = 0; i < ns; i++)
      if (fabs(s[idx[i]] - target_sigma[idx[i]]) > fabs(s[worst] - target_sigma[worst]))
        worst = idx[i];
    snprintf(p->msg, sizeof p->msg,
             "material point: mixed control did not converge in %d iterations: sigma_%s = %.9g Pa, "
             "target %.9g Pa (residual %.3g Pa, tolerance %.3g Pa)",
             POINT_MAX_ITER, point_comp[worst], s[worst], target_sigma[worst], r, 1e-10 * scale);
  }
  return SPHSOIL_ERR_MATERIAL;
}
