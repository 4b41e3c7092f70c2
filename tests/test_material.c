/*
 * test_material.c -- lib/material.c (parameters, softening law, shared
 * elasticity helpers, model table) and lib/elastic.c.
 */
#define _GNU_SOURCE
#include <check.h>
#include <math.h>
#include <stdlib.h>

#include "elastic.h"
#include "mat_testutil.h"
#include "testutil.h"

START_TEST(test_params)
{
  cfg_material m = tu_material(MODEL_MOHR_COULOMB, 1.234e4, 31.7, 12.3);
  mat_params p;
  double E = 2.345e7, nu = 0.2875, rho = 1733.0;
  tu_traps();
  m.young = E, m.poisson = nu, m.density = rho;
  m.residual_cohesion = 987.0, m.softening_strain = 0.0123, m.tensile_strength = 456.0;
  mat_params_init(&p, &m);
  ck_assert_double_eq_tol(p.lambda, E * nu / ((1 + nu) * (1 - 2 * nu)), 1e-6);
  ck_assert_double_eq_tol(p.mu, E / (2 * (1 + nu)), 1e-6);
  ck_assert_double_eq_tol(p.bulk, p.lambda + 2.0 * p.mu / 3.0, 1e-6);
  /* P-wave speed sqrt((lambda + 2 mu) / rho) */
  ck_assert_double_eq_tol(p.wave_speed, sqrt((p.lambda + 2.0 * p.mu) / rho), 1e-9);
  ck_assert_double_eq_tol(p.wave_speed, sqrt(E * (1 - nu) / ((1 + nu) * (1 - 2 * nu) * rho)), 1e-9);
  ck_assert_double_eq_tol(p.phi, 31.7 * 3.14159265358979323846 / 180.0, 1e-15);
  ck_assert_double_eq_tol(p.sin_psi, sin(12.3 * 3.14159265358979323846 / 180.0), 1e-15);
  ck_assert_double_eq_tol(p.c_peak, 1.234e4, 1e-12);
  ck_assert_double_eq_tol(p.c_res, 987.0, 1e-12);
  ck_assert_double_eq_tol(p.kappa_r, 0.0123, 1e-15);
  ck_assert_double_eq_tol(p.tensile_strength, 456.0, 1e-12);
  ck_assert_double_eq_tol(p.k0, nu / (1 - nu), 1e-15);
  m.k0 = 0.61;
  m.friction_angle = 0.0;
  mat_params_init(&p, &m);
  ck_assert_double_eq_tol(p.k0, 0.61, 1e-15);
  ck_assert(p.sin_phi == 0.0 && p.cos_phi == 1.0);
}
END_TEST

START_TEST(test_cohesion_law)
{
  cfg_material m = tu_material(MODEL_MOHR_COULOMB, 2.0e4, 30.0, 10.0);
  mat_params p;
  tu_traps();
  mat_params_init(&p, &m);
  ck_assert_double_eq_tol(mat_cohesion(&p, 0.7, MAT_FLAG_FAILED), 2.0e4, 1e-12);
  /* the paper's sudden drop 20000 -> 1470 Pa */
  m.residual_cohesion = 1470.0;
  mat_params_init(&p, &m);
  ck_assert_double_eq_tol(mat_cohesion(&p, 0.0, 0), 2.0e4, 1e-12);
  ck_assert_double_eq_tol(mat_cohesion(&p, 0.0, MAT_FLAG_FAILED), 1470.0, 1e-12);
  /* linear */
  m.softening_strain = 0.04;
  mat_params_init(&p, &m);
  ck_assert_double_eq_tol(mat_cohesion(&p, 0.0, 0), 2.0e4, 1e-12);
  ck_assert_double_eq_tol(mat_cohesion(&p, 0.01, MAT_FLAG_FAILED), 1470.0 + 18530.0 * 0.75, 1e-9);
  ck_assert_double_eq_tol(mat_cohesion(&p, 0.04, 0), 1470.0, 1e-9);
  ck_assert_double_eq_tol(mat_cohesion(&p, 0.3, 0), 1470.0, 1e-9);
  ck_assert(mat_has_linear_softening(&p));
}
END_TEST

/* dkappa(c) of a fake return: the plastic strain grows as the cohesion
 * falls below the trial's "strength" 1.8e4. */
static double fake_dkappa(void *ctx, double c)
{
  double g = *(const double *)ctx;
  return c < 1.8e4 ? g * (1.8e4 - c) : 0.0;
}

START_TEST(test_softening_root)
{
  cfg_material m = tu_material(MODEL_MOHR_COULOMB, 2.0e4, 30.0, 10.0);
  mat_params p;
  double g = 3.1e-7, c;
  tu_traps();
  m.residual_cohesion = 1470.0, m.softening_strain = 0.04;
  mat_params_init(&p, &m);
  c = mat_softening_cohesion(&p, 0.01, mat_cohesion(&p, 0.01, 0), fake_dkappa, &g);
  ck_assert_double_eq_tol(c, mat_cohesion_linear(&p, 0.01 + fake_dkappa(&g, c)), 1e-13 * 2.0e4);
  ck_assert(c < mat_cohesion(&p, 0.01, 0) && c > 1470.0);
  /* a steep dkappa drives the cohesion to the residual value */
  g = 1.0;
  c = mat_softening_cohesion(&p, 0.01, mat_cohesion(&p, 0.01, 0), fake_dkappa, &g);
  ck_assert_double_eq_tol(c, 1470.0, 1e-9);
}
END_TEST

START_TEST(test_elasticity_helpers)
{
  cfg_material m = tu_material(MODEL_ELASTIC, 0.0, 0.0, 0.0);
  mat_params p;
  double s[4] = {0, 0, 0, 0}, d[4] = {1.3e-4, -2.1e-4, 0.7e-4, 0.9e-4}, e[4], w, de[4];
  const mat_model *mod;
  double k = 0.0;
  unsigned fl = MAT_FLAG_PLASTIC;
  mat_result res;
  int i;
  tu_traps();
  mat_params_init(&p, &m);
  mat_elastic_increment(&p, s, d);
  ck_assert_double_eq_tol(s[3], 2.0 * p.mu * d[3], 1e-9);
  mat_elastic_strain(&p, s, e);
  for (i = 0; i < 4; i++)
    ck_assert_double_eq_tol(e[i], d[i], 1e-18);
  /* W = 1/2 sigma : eps */
  w = 0.5 * (s[0] * e[0] + s[1] * e[1] + s[2] * e[2] + 2.0 * s[3] * e[3]);
  ck_assert_double_eq_tol(mat_strain_energy_density(&p, s), w, 1e-12 * w);
  /* equivalent strain of (1, -1/2, -1/2) is 1; of pure shear eps_xy = g/2: g / sqrt 3 */
  de[0] = 1.0, de[1] = -0.5, de[2] = -0.5, de[3] = 0.0;
  ck_assert_double_eq_tol(mat_equivalent_strain(de), 1.0, 1e-15);
  de[0] = de[1] = de[2] = 0.0, de[3] = 0.5;
  ck_assert_double_eq_tol(mat_equivalent_strain(de), 1.0 / sqrt(3.0), 1e-15);
  /* table */
  ck_assert_str_eq(mat_model_get(MODEL_ELASTIC)->name, "elastic");
  ck_assert_str_eq(mat_model_get(MODEL_MOHR_COULOMB)->name, "mohr_coulomb");
  ck_assert_str_eq(mat_model_get(MODEL_DRUCKER_PRAGER)->name, "drucker_prager");
  ck_assert_ptr_null(mat_model_get(MODEL_COUNT));
  /* the elastic model never yields */
  mod = mat_model_get(MODEL_ELASTIC);
  s[0] = s[1] = s[2] = s[3] = 0.0;
  for (i = 0; i < 4; i++)
    d[i] *= 1e3;
  ck_assert_int_eq(mod->update(&p, s, d, &k, &fl, &res), 0);
  ck_assert(!res.plastic && res.dkappa == 0.0 && !(fl & MAT_FLAG_PLASTIC));
  ck_assert(mod->yield(&p, s, k, fl) == -1.0);
}
END_TEST

START_TEST(test_principal_roundtrip)
{
  tu_rng r = {0xa54ff53a5f1d36f1ull};
  int i, nz[3] = {0, 0, 0};
  tu_traps();
  for (i = 0; i < 5000; i++) {
    double s[4], t[4], ev[3], V[9];
    mat_principal pr;
    int j;
    tu_random_stress(&r, -3e4, 1e4, s);
    if (i % 7 == 0)
      s[0] = s[1], s[3] = 0.0;
    mat_principal_decompose(s, &pr);
    ck_assert(pr.s[0] >= pr.s[1] && pr.s[1] >= pr.s[2]);
    ck_assert(pr.s[pr.izz] == s[2]);
    nz[pr.izz]++;
    tu_eigen(s, ev, V);
    for (j = 0; j < 3; j++)
      ck_assert_double_eq_tol(pr.s[j], ev[j], 1e-11 * 3e4);
    mat_principal_compose(&pr, pr.s, t);
    for (j = 0; j < 4; j++)
      ck_assert_double_eq_tol(t[j], s[j], 1e-11 * 3e4);
  }
  ck_assert(nz[0] > 100 && nz[1] > 100 && nz[2] > 100);
}
END_TEST

static Suite *mat_suite(void)
{
  Suite *s = suite_create("material");
  TCase *tc = tcase_create("core");
  tcase_add_test(tc, test_params);
  tcase_add_test(tc, test_cohesion_law);
  tcase_add_test(tc, test_softening_root);
  tcase_add_test(tc, test_elasticity_helpers);
  tcase_add_test(tc, test_principal_roundtrip);
  suite_add_tcase(s, tc);
  return s;
}

int main(void)
{
  return tu_run_suite(mat_suite()) ? EXIT_FAILURE : EXIT_SUCCESS;
}
