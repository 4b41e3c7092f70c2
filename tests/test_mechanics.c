/*
 * test_mechanics.c -- validation of the elastic SPH core against closed
 * forms: energy (viscosity only dissipates), objectivity (rigid rotation),
 * gradient consistency, the laterally confined gravity column, the
 * oscillating plate of Gray, Monaghan & Swift (2001).
 */
#define _GNU_SOURCE
#include <check.h>
#include <fenv.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

/* A free elastic block, no gravity; %s: numerics object. */
static const char block_case[] =
    "{\"schema_version\": 1, \"name\": \"free_block\", \"lattice\": {\"dx\": 0.01},"
    " \"numerics\": %s,"
    " \"materials\": [{\"name\": \"m\", \"model\": \"elastic\", \"density\": 1000,"
    "   \"young\": 1.0e6, \"poisson\": 0.3}],"
    " \"bodies\": [{\"name\": \"block\", \"material\": \"m\","
    "   \"shape\": {\"type\": \"rectangle\", \"min\": [0, 0], \"max\": [0.16, 0.12]}}],"
    " \"stages\": [{\"name\": \"free\", \"duration\": %g,"
    "   \"output\": {\"frame_interval\": %g, \"series_interval\": 1e-9}}]}";

static sphsoil_sim *random_block(const char *numerics, double duration, double vamp)
{
  char json[4096];
  snprintf(json, sizeof json, block_case, numerics, duration, duration);
  sphsoil_case *c = tu_case_json(json);
  sphsoil_sim *s = tu_sim(c);
  sphsoil_case_destroy(c);
  const size_t n = sphsoil_sim_particle_count(s);
  double *v = malloc(2 * n * sizeof *v);
  unsigned long long st = 2024;
  for (size_t i = 0; i < 2 * n; i++)
    v[i] = vamp * (2.0 * tu_rand(&st) - 1.0);
  ck_assert_int_eq(sphsoil_sim_set_field(s, "velocity", v, 2 * n), SPHSOIL_OK);
  free(v);
  return s;
}

/* Artificial viscosity never adds energy: with it on, KE + SE of a free
 * block with random velocities falls at every step, and the viscous
 * dissipation never decreases.  For the paper's scheme (its viscosity
 * defaults and its velocity gradient, hourglass damping off), for the
 * hourglass damping alone, for both as shipped, and for the common
 * theta = 0.01, and for the paper's weak viscosity (theta = 10) alone with
 * the corrected gradient: in the paper formulation that one is not
 * monotone (KE + SE rose in 13 of 245 steps when measured), as eq. (25) is
 * not the energy dual of the corrected gradient; the consistent
 * formulation's momentum equation is (docs/design.md section 2.10). */
START_TEST(viscosity_only_dissipates)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  static const char *const num[] = {
      "{\"hourglass\": 0, \"gradient_correction\": false}",
      "{\"viscosity\": {\"zeta\": 0, \"eta\": 0}, \"hourglass\": 1}",
      "{}",
      "{\"viscosity\": {\"zeta\": 1.0, \"eta\": 1.0, \"theta\": 0.01}}",
      "{\"hourglass\": 0}",
  };
  for (int k = 0; k < 5; k++) {
    sphsoil_sim *s = random_block(num[k], 0.02, 0.05);
    ck_assert_int_eq(sphsoil_sim_run(s), SPHSOIL_OK);
    size_t n;
    double *ke = tu_series(s, "kinetic_energy", &n);
    double *se = tu_series(s, "strain_energy", &n);
    double *dv = tu_series(s, "viscous_dissipation", &n);
    ck_assert_uint_gt(n, 100);
    const double e0 = ke[0] + se[0];
    int rises = 0;
    for (size_t i = 1; i < n; i++) {
      ck_assert_msg(dv[i] >= dv[i - 1], "%s: viscous dissipation decreased at row %zu", num[k], i);
      if (ke[i] + se[i] > ke[i - 1] + se[i - 1] + 1e-12 * e0)
        rises++;
    }
    printf("viscosity %s: KE + SE %.4g -> %.4g J/m, dissipated %.4g J/m\n", num[k], e0,
           ke[n - 1] + se[n - 1], dv[n - 1]);
    ck_assert_msg(rises == 0, "%s: KE + SE rose in %d of %zu steps", num[k], rises, n - 1);
    ck_assert_double_gt(dv[n - 1], 0.0);
    ck_assert_double_lt(ke[n - 1] + se[n - 1], e0);
    free(ke);
    free(se);
    free(dv);
    sphsoil_sim_destroy(s);
  }
}
END_TEST

/* Without viscosity the leapfrog conserves energy to second order: the
 * bookkeeping closes (energy_error small) and halving dt quarters it.  This
 * holds for the paper's velocity gradient, eq. (22), which is the exact
 * energy dual of the momentum equation (25); the corrected gradient is not
 * (README, "Known limits"). */
START_TEST(energy_conserved_without_viscosity)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  double err[2];
  for (int r = 0; r < 2; r++) {
    const char *num =
        r == 0 ? "{\"viscosity\": {\"zeta\": 0, \"eta\": 0}, \"hourglass\": 0, \"cfl\": 0.2, "
                 "\"gradient_correction\": false}"
               : "{\"viscosity\": {\"zeta\": 0, \"eta\": 0}, \"hourglass\": 0, \"cfl\": 0.1, "
                 "\"gradient_correction\": false}";
    sphsoil_sim *s = random_block(num, 0.01, 0.02);
    ck_assert_int_eq(sphsoil_sim_run(s), SPHSOIL_OK);
    size_t n;
    double *ke = tu_series(s, "kinetic_energy", &n);
    double *ee = tu_series(s, "energy_error", &n);
    /* no stage damping and no constraint: no damping work at all, not the
     * rounding left between the two forms of a kick's energy change */
    double *dd = tu_series(s, "damping_dissipation", &n);
    double mx = 0;
    for (size_t i = 0; i < n; i++) {
      mx = fmax(mx, fabs(ee[i]));
      ck_assert_msg(dd[i] == 0.0, "damping work %g at row %zu without damping", dd[i], i);
    }
    err[r] = mx / ke[0];
    free(ke);
    free(ee);
    free(dd);
    sphsoil_sim_destroy(s);
  }
  ck_assert_msg(err[0] < 1e-2, "relative energy error %g at cfl 0.2", err[0]);
  ck_assert_msg(err[1] < 0.4 * err[0], "error %g -> %g on halving dt: not second order", err[0],
                err[1]);
}
END_TEST

/* The paper's plain gradient, eq. (22), in its own formulation (summation
 * density as the 1 / rho of eq. (22)): with the consistent formulation's
 * m / V (= rho0 on the lattice) the plain gradient is 0.67 % too large in
 * the interior instead of 0.33 %, and the midpoint rule's dt/2 L^2 term of a
 * rotation then leaves a volumetric strain beyond this test's 1e-3 (I1
 * -0.13 % after a quarter turn, measured). */
#define PLAIN "false, \"formulation\": \"paper\""

static const char rotation_case[] =
    "{\"schema_version\": 1, \"name\": \"rotation\", \"lattice\": {\"dx\": 0.01, \"offset\": "
    "[0.005, 0.005]},"
    " \"numerics\": {\"gradient_correction\": %s},"
    " \"materials\": [{\"name\": \"m\", \"model\": \"elastic\", \"density\": 1800,"
    "   \"young\": 1.0e7, \"poisson\": 0.3}],"
    " \"bodies\": [{\"name\": \"block\", \"material\": \"m\", \"kind\": \"prescribed\","
    "   \"motion\": {\"type\": \"rotation\", \"center\": [0.06, 0.05], \"omega\": %.17g},"
    "   \"shape\": {\"type\": \"rectangle\", \"min\": [0, 0], \"max\": [0.12, 0.1]}}],"
    " \"stages\": [{\"name\": \"turn\", \"duration\": 0.25}]}";

/* Objectivity: a pre-stressed block in rigid rotation keeps its stress
 * invariants; with the corrected gradient the tensor itself turns with the
 * body (sigma = R sigma0 R^T), everywhere. */
START_TEST(rigid_rotation_is_objective)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  const double s0[4] = {-2.31e4, -1.17e4, -0.93e4, 3.7e3};
  for (int corrected = 0; corrected < 2; corrected++) {
    char json[4096];
    snprintf(json, sizeof json, rotation_case, corrected ? "true" : PLAIN, 2.0 * M_PI);
    sphsoil_case *c = tu_case_json(json);
    sphsoil_sim *s = tu_sim(c);
    sphsoil_case_destroy(c);
    const size_t n = sphsoil_sim_particle_count(s);
    double *sig = malloc(4 * n * sizeof *sig);
    for (size_t a = 0; a < n; a++)
      memcpy(sig + 4 * a, s0, sizeof s0);
    double *x0 = tu_field(s, "position");
    ck_assert_int_eq(sphsoil_sim_set_field(s, "stress", sig, 4 * n), SPHSOIL_OK);
    ck_assert_int_eq(sphsoil_sim_run(s), SPHSOIL_OK);
    double *sg = tu_field(s, "stress");
    const double norm = sqrt(s0[0] * s0[0] + s0[1] * s0[1] + s0[2] * s0[2] + 2 * s0[3] * s0[3]);
    const double i1 = s0[0] + s0[1] + s0[2];
    const double r0 = hypot(0.5 * (s0[0] - s0[1]), s0[3]);
    size_t checked = 0;
    for (size_t a = 0; a < n; a++) {
      /* uncorrected: only particles 2h from the edges, where the
       * lattice sums are isotropic */
      const double x = x0[2 * a], y = x0[2 * a + 1], m = 0.03 + 1e-9;
      if (!corrected && (x < m || x > 0.12 - m || y < m || y > 0.1 - m))
        continue;
      const double *q = sg + 4 * a;
      const double r = hypot(0.5 * (q[0] - q[1]), q[3]);
      ck_assert_msg(fabs(q[0] + q[1] + q[2] - i1) < 1e-3 * norm, "I1 of particle %zu", a);
      ck_assert_msg(fabs(r - r0) < 1e-3 * norm, "in-plane radius of particle %zu", a);
      ck_assert_msg(fabs(q[2] - s0[2]) < 1e-3 * norm, "sigma_zz of particle %zu", a);
      if (corrected) {
        /* a quarter turn: xx <-> yy, xy -> -xy */
        ck_assert_msg(fabs(q[0] - s0[1]) < 1e-3 * norm && fabs(q[1] - s0[0]) < 1e-3 * norm &&
                          fabs(q[3] + s0[3]) < 1e-3 * norm,
                      "particle %zu: (%g %g %g) after a quarter turn", a, q[0], q[1], q[3]);
      }
      checked++;
    }
    ck_assert_uint_gt(checked, corrected ? n - 1 : 20);
    free(sig);
    free(sg);
    free(x0);
    sphsoil_sim_destroy(s);
  }
}
END_TEST

static const char gradient_case[] =
    "{\"schema_version\": 1, \"name\": \"gradient\", \"lattice\": {\"dx\": 0.02},"
    " \"numerics\": {\"gradient_correction\": %s},"
    " \"materials\": [{\"name\": \"m\", \"model\": \"elastic\", \"density\": 1800,"
    "   \"young\": 1.0e7, \"poisson\": 0.3}],"
    " \"bodies\": [{\"name\": \"block\", \"material\": \"m\","
    "   \"shape\": {\"type\": \"%s\", %s}}],"
    " \"stages\": [{\"name\": \"s\", \"duration\": 0.001}]}";

/* Largest relative error of the SPH velocity gradient of v = A x + b over
 * the particles at least margin from the block's edges (interior), or all. */
static double gradient_error(int corrected, int jitter, double margin)
{
  char shape[8192] = "\"min\": [0, 0], \"max\": [0.3, 0.24]";
  const char *type = "rectangle";
  if (jitter) { /* an irregular cloud: lattice points moved by up to 0.2 dx */
    unsigned long long st = 77;
    size_t len = (size_t)snprintf(shape, sizeof shape, "\"points\": [");
    for (int j = 0; j < 12; j++)
      for (int i = 0; i < 15; i++)
        len += (size_t)snprintf(shape + len, sizeof shape - len, "%s[%.9f, %.9f]",
                                i + j ? ", " : "", 0.01 + 0.02 * i + 0.004 * (tu_rand(&st) - 0.5),
                                0.01 + 0.02 * j + 0.004 * (tu_rand(&st) - 0.5));
    snprintf(shape + len, sizeof shape - len, "]");
    type = "points";
  }
  char json[16384];
  snprintf(json, sizeof json, gradient_case, corrected ? "true" : PLAIN, type, shape);
  sphsoil_case *c = tu_case_json(json);
  sphsoil_sim *s = tu_sim(c);
  sphsoil_case_destroy(c);
  const size_t n = sphsoil_sim_particle_count(s);
  double *x = tu_field(s, "position");
  const double A[4] = {0.0137, -0.0291, 0.0073, -0.0212}, b[2] = {0.31, -0.17};
  double *v = malloc(2 * n * sizeof *v);
  for (size_t a = 0; a < n; a++) {
    v[2 * a] = A[0] * x[2 * a] + A[1] * x[2 * a + 1] + b[0];
    v[2 * a + 1] = A[2] * x[2 * a] + A[3] * x[2 * a + 1] + b[1];
  }
  ck_assert_int_eq(sphsoil_sim_set_field(s, "velocity", v, 2 * n), SPHSOIL_OK);
  double *L = tu_field(s, "velocity_gradient");
  const double na = sqrt(A[0] * A[0] + A[1] * A[1] + A[2] * A[2] + A[3] * A[3]);
  double worst = 0;
  size_t cnt = 0;
  for (size_t a = 0; a < n; a++) {
    const double px = x[2 * a], py = x[2 * a + 1];
    if (px < margin || px > 0.3 - margin || py < margin || py > 0.24 - margin)
      continue;
    double e = 0;
    for (int k = 0; k < 4; k++)
      e += (L[4 * a + k] - A[k]) * (L[4 * a + k] - A[k]);
    worst = fmax(worst, sqrt(e) / na);
    cnt++;
  }
  ck_assert_uint_gt(cnt, 10);
  free(x);
  free(v);
  free(L);
  sphsoil_sim_destroy(s);
  return worst;
}

/* The gradient of a linear field: exact (to 1e-6 relative) with the
 * default corrected form, in the interior and at the free surfaces, on a
 * lattice and on an irregular cloud.  The paper's uncorrected eq. (22) is
 * off in the interior by the ratio of two lattice sums computed
 * independently in Python for h = 1.5 dx: sum dx^2 (x_b - x_a) grad W =
 * 1.006725 over sum dx^2 W = 1.003440 (the summation density), i.e. by
 * 0.327 %, and much worse at the surfaces. */
START_TEST(gradient_of_linear_field)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  const double interior = 0.061; /* > 2h = 0.06 from the edges */
  ck_assert_double_lt(gradient_error(1, 0, interior), 1e-6);
  ck_assert_double_lt(gradient_error(1, 0, 0.0), 1e-6);
  ck_assert_double_lt(gradient_error(1, 1, 0.0), 1e-6);
  const double plain = gradient_error(0, 0, interior);
  ck_assert_msg(fabs(plain - (1.006725 / 1.003440 - 1.0)) < 1e-4, "uncorrected interior error %g",
                plain);
  ck_assert_double_gt(gradient_error(0, 0, 0.0), 0.1);
}
END_TEST

int main(void)
{
  Suite *s = suite_create("mechanics");
  TCase *tc = tcase_create("elastic");
  tcase_set_timeout(tc, 300);
  tcase_add_test(tc, viscosity_only_dissipates);
  tcase_add_test(tc, energy_conserved_without_viscosity);
  tcase_add_test(tc, rigid_rotation_is_objective);
  tcase_add_test(tc, gradient_of_linear_field);
  suite_add_tcase(s, tc);
  return tu_run_suite(s) ? EXIT_FAILURE : EXIT_SUCCESS;
}
