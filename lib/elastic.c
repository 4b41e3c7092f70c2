/*
 * elastic.c -- isotropic linear elasticity, Ono, Nishida & Kiyono (2006)
 * eq. (18)-(19): dsigma = lambda tr(deps) I + 2 mu deps, with the common
 * constants of every material (young, poisson; lib/material.c) and no
 * parameters of its own.  Used for the stiff foundation of the embankment
 * case and for the elastic validation cases (confined column, oscillating
 * plate).
 */
#include <string.h>

#include "material.h"

/* No keys: nothing to read or prepare, nothing to add to the summary. */
static void elastic_parse(void *params, const mat_input *in)
{
  (void)params, (void)in;
}

static void elastic_prepare(void *params, const mat_params *el, double dx)
{
  (void)params, (void)el, (void)dx;
}

static void elastic_summary(const void *params, char *buf, size_t len)
{
  (void)params;
  if (len)
    buf[0] = '\0';
}

static int elastic_update(const mat_params *p, double sig[4], const double deps[4], double *kappa,
                          unsigned *flags, mat_result *res)
{
  (void)kappa;
  mat_elastic_increment(p, sig, deps);
  *flags &= ~(MAT_FLAG_PLASTIC | MAT_FLAG_TENSION);
  if (res)
    memset(res, 0, sizeof *res);
  return 0;
}

/* Never yields: 0 everywhere (admissible, f <= 0; the value
 * sphsoil_point_yield documents for an elastic material). */
static double elastic_yield(const mat_params *p, const double sig[4], double kappa, unsigned flags)
{
  (void)p, (void)sig, (void)kappa, (void)flags;
  return 0.0;
}

const mat_model elastic_model = {
    .name = "elastic",
    .params_size = 0,
    .keys = NULL,
    .nkeys = 0,
    .rules = "",
    .parse = elastic_parse,
    .prepare = elastic_prepare,
    .update = elastic_update,
    .yield = elastic_yield,
    .summary = elastic_summary,
};
