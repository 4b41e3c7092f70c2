/*
 * test_consistent.c -- the consistent formulation (docs/design.md section
 * 2.10): on a lattice with free surfaces under a homogeneous deformation a
 * uniform stress is carried across a section as sigma n exactly and the
 * volume monitor (sum V0 det F) is exact; the viscous and hourglass power
 * of a pair is never positive; a free elastic block without viscosity
 * conserves energy to second order in dt with the corrected gradient.
 * The paper formulation's figures are printed beside them.
 */
#define _GNU_SOURCE
#include <check.h>
#include <fenv.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "integrator.h"
#include "kernel.h"
#include "mechanics.h"
#include "monitors.h"
#include "sim_state.h"
#include "testutil.h"

/* A free elastic lattice of nc x nr particles at dx = 0.05 m, no gravity,
 * a volume_change monitor "vol"; %s: the formulation. */
static const char lattice_case[] =
    "{\"schema_version\": 1, \"name\": \"lattice\","
    " \"lattice\": {\"dx\": 0.05, \"offset\": [0.025, 0.025]},"
    " \"numerics\": {\"formulation\": \"%s\"},"
    " \"materials\": [{\"name\": \"m\", \"model\": \"elastic\", \"density\": 1800,"
    "   \"young\": 1.0e7, \"poisson\": 0.3}],"
    " \"bodies\": [{\"name\": \"b\", \"material\": \"m\","
    "   \"shape\": {\"type\": \"rectangle\", \"min\": [0, 0], \"max\": [%.17g, %.17g]}}],"
    " \"monitors\": [{\"name\": \"vol\", \"type\": \"volume_change\", \"body\": \"b\"}],"
    " \"stages\": [{\"name\": \"s\", \"duration\": 1.0}]}";

static sphsoil_sim *lattice(const char *form, int nc, int nr)
{
  char json[2048];
  snprintf(json, sizeof json, lattice_case, form, nc * 0.05, nr * 0.05);
  sphsoil_case *c = tu_case_json(json);
  sphsoil_sim *s = tu_sim(c);
  sphsoil_case_destroy(c);
  ck_assert_uint_eq(s->p.n, (size_t)(nc * nr));
  return s;
}

/* The homogeneous deformation of the tests: a stretch, a compression and a
 * shear. */
static const double Fh[4] = {1.02, 0.01, 0.005, 0.97};

/* The force across the section half-way up an nc-column lattice deformed
 * by Fh, under a uniform sigma_yy = -1 Pa (the upper half's sum of m
 * a_internal: its own pairs cancel), over its exact value sigma n, n the
 * deformed section's area vector J F^-T (0, -W) of the upper half. */
static double transmitted(const char *form, int nc)
{
  const int nr = 20;
  sphsoil_sim *s = lattice(form, nc, nr);
  particles *p = &s->p;
  const double J = Fh[0] * Fh[3] - Fh[1] * Fh[2];
  char *upper = calloc(p->n, 1);
  for (size_t a = 0; a < p->n; a++) {
    const double x = p->pos[2 * a], y = p->pos[2 * a + 1];
    upper[a] = y > 0.5 * nr * 0.05;
    p->pos[2 * a] = Fh[0] * x + Fh[1] * y;
    p->pos[2 * a + 1] = Fh[2] * x + Fh[3] * y;
    p->vol[a] *= J;
    p->rho[a] = p->mass[a] / p->vol[a];
    p->sig[4 * a] = p->sig[4 * a + 2] = p->sig[4 * a + 3] = 0.0;
    p->sig[4 * a + 1] = -1.0;
  }
  double work;
  long bad;
  ck_assert_int_eq(integ_rates(s, 0.0, &work, &bad), SPHSOIL_OK);
  double fy = 0.0, fx = 0.0;
  for (size_t a = 0; a < p->n; a++)
    if (upper[a]) {
      fx += p->mass[a] * p->acc_int[2 * a];
      fy += p->mass[a] * p->acc_int[2 * a + 1];
    }
  /* n = J F^-T (0, -W): (J F^-T)_{xy} = -F_yx, (J F^-T)_{yy} = F_xx */
  const double W = nc * 0.05, ny = -W * Fh[0], nx = W * Fh[2];
  const double ex = 0.0 * nx, ey = -1.0 * ny; /* sigma n, sigma = diag(0, -1) */
  const double err = hypot(fx - ex, fy - ey) / fabs(ey);
  printf("%s, %d columns: section force (%.12g, %.12g) N/m, exact (%.12g, %.12g), ratio %.6f, "
         "error %.3g\n",
         form, nc, fx, fy, ex, ey, fy / ey, err);
  free(upper);
  sphsoil_sim_destroy(s);
  return err;
}

START_TEST(uniform_stress_is_transmitted)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  ck_assert_double_lt(transmitted("consistent", 11), 1e-6);
  ck_assert_double_lt(transmitted("consistent", 21), 1e-6);
  /* the paper's eq. (25) with the summation density: the free sides'
   * inflated volumes carry several per cent more (issue figures 1.0697,
   * 1.0349 on the undeformed lattices) */
  ck_assert_double_gt(transmitted("paper", 11), 0.03);
  ck_assert_double_gt(transmitted("paper", 21), 0.01);
}
END_TEST

/* The volume monitor after k steps of the velocity field v = B x (set
 * at every step, so that x^{n+1} = (I + dt B) x^n: a homogeneous
 * deformation F = (I + dt B)^k), over the exact volume change. */
static double volume_error(const char *form, int nc)
{
  const int nr = 20, k = 40;
  const double B[4] = {0.3, 0.1, -0.05, -0.45}, dt = 0.01;
  sphsoil_sim *s = lattice(form, nc, nr);
  particles *p = &s->p;
  double work;
  long bad;
  ck_assert_int_eq(integ_rates(s, 0.0, &work, &bad), SPHSOIL_OK);
  monitors_reset(s); /* V0 of this state */
  const double v0 = nc * nr * 0.05 * 0.05;
  double F[4] = {1, 0, 0, 1};
  for (int i = 0; i < k; i++) {
    for (size_t a = 0; a < p->n; a++) {
      const double x = p->pos[2 * a], y = p->pos[2 * a + 1];
      p->vel[2 * a] = B[0] * x + B[1] * y;
      p->vel[2 * a + 1] = B[2] * x + B[3] * y;
      p->pos[2 * a] += dt * p->vel[2 * a];
      p->pos[2 * a + 1] += dt * p->vel[2 * a + 1];
    }
    ck_assert_int_eq(integ_rates(s, dt, &work, &bad), SPHSOIL_OK);
    ck_assert_int_eq((int)bad, -1);
    const double g[4] = {1 + dt * B[0], dt * B[1], dt * B[2], 1 + dt * B[3]};
    const double f[4] = {g[0] * F[0] + g[1] * F[2], g[0] * F[1] + g[1] * F[3],
                         g[2] * F[0] + g[3] * F[2], g[2] * F[1] + g[3] * F[3]};
    memcpy(F, f, sizeof F);
  }
  ck_assert_int_eq(monitors_record(s), 0);
  size_t n;
  double *vc = tu_series(s, "vol", &n);
  ck_assert_uint_ge(n, 1);
  const double exact = v0 - v0 * (F[0] * F[3] - F[1] * F[2]);
  const double err = fabs(vc[n - 1] - exact) / fabs(exact);
  double sv = 0.0;
  for (size_t a = 0; a < p->n; a++)
    sv += p->vol[a];
  printf("sum vol %.12g v0 %.12g exact V %.12g rows %zu\n", sv, v0,
         v0 * (F[0] * F[3] - F[1] * F[2]), n);
  printf("%s, %d columns: volume change %.12g m^3/m, exact %.12g (J = %.6f), error %.3g\n", form,
         nc, vc[n - 1], exact, F[0] * F[3] - F[1] * F[2], err);
  free(vc);
  sphsoil_sim_destroy(s);
  return err;
}

START_TEST(volume_monitor_is_exact)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  ck_assert_double_lt(volume_error("consistent", 11), 1e-6);
  ck_assert_double_lt(volume_error("consistent", 21), 1e-6);
  /* sum m / rho with the summation density is biased at O(dx) */
  ck_assert_double_gt(volume_error("paper", 11), 0.05);
}
END_TEST

/* Two particles with random velocities and random velocity gradients
 * (hd, standing in for their other neighbours): the power of the pair's
 * viscosity and hourglass damping, m_a v_a . a_visc,a + m_b v_b .
 * a_visc,b.  Returns the trials in which it was positive. */
static int positive_pair_power(const char *form, int trials)
{
  char json[2048];
  snprintf(json, sizeof json, lattice_case, form, 2 * 0.05, 0.05);
  sphsoil_case *c = tu_case_json(json);
  sphsoil_sim *s = tu_sim(c);
  sphsoil_case_destroy(c);
  particles *p = &s->p;
  ck_assert_uint_eq(p->n, 2);
  double work;
  long bad;
  ck_assert_int_eq(integ_rates(s, 0.0, &work, &bad), SPHSOIL_OK);
  unsigned long long st = 16;
  int pos = 0, acting = 0;
  double *vp = s->work + p->n;
  for (int t = 0; t < trials; t++) {
    for (size_t i = 0; i < 4; i++)
      p->vel[i] = 2.0 * tu_rand(&st) - 1.0;
    for (size_t i = 0; i < 6; i++)
      p->hd[i] = 40.0 * (2.0 * tu_rand(&st) - 1.0);
    mech_forces(s, vp);
    const double pw = vp[0] + vp[1];
    const double scale = fabs(vp[0]) + fabs(vp[1]);
    acting += scale > 0.0;
    if (pw > 1e-13 * scale)
      pos++;
  }
  printf("%s: pair power of viscosity + hourglass damping positive in %d of %d trials (%d "
         "acting)\n",
         form, pos, trials, acting);
  ck_assert_int_gt(acting, trials / 4);
  sphsoil_sim_destroy(s);
  return pos;
}

START_TEST(damping_only_dissipates)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  ck_assert_int_eq(positive_pair_power("consistent", 20000), 0);
  ck_assert_int_gt(positive_pair_power("paper", 20000), 0); /* what the gate removes */
}
END_TEST

/* A free elastic block with random velocities, no viscosity, no
 * hourglass damping, the corrected gradient: the largest |energy_error|
 * over 0.01 s relative to the initial kinetic energy, at cfl c. */
static double block_energy_error(const char *form, double cfl)
{
  static const char block[] =
      "{\"schema_version\": 1, \"name\": \"free_block\", \"lattice\": {\"dx\": 0.01},"
      " \"numerics\": {\"formulation\": \"%s\", \"viscosity\": {\"zeta\": 0, \"eta\": 0},"
      "   \"hourglass\": 0, \"cfl\": %g},"
      " \"materials\": [{\"name\": \"m\", \"model\": \"elastic\", \"density\": 1000,"
      "   \"young\": 1.0e6, \"poisson\": 0.3}],"
      " \"bodies\": [{\"name\": \"block\", \"material\": \"m\","
      "   \"shape\": {\"type\": \"rectangle\", \"min\": [0, 0], \"max\": [0.16, 0.12]}}],"
      " \"stages\": [{\"name\": \"free\", \"duration\": 0.01,"
      "   \"output\": {\"frame_interval\": 0.01, \"series_interval\": 1e-9}}]}";
  char json[4096];
  snprintf(json, sizeof json, block, form, cfl);
  sphsoil_case *c = tu_case_json(json);
  sphsoil_sim *s = tu_sim(c);
  sphsoil_case_destroy(c);
  const size_t n = sphsoil_sim_particle_count(s);
  double *v = malloc(2 * n * sizeof *v);
  unsigned long long st = 2024;
  for (size_t i = 0; i < 2 * n; i++)
    v[i] = 0.02 * (2.0 * tu_rand(&st) - 1.0);
  ck_assert_int_eq(sphsoil_sim_set_field(s, "velocity", v, 2 * n), SPHSOIL_OK);
  free(v);
  ck_assert_int_eq(sphsoil_sim_run(s), SPHSOIL_OK);
  size_t m;
  double *ke = tu_series(s, "kinetic_energy", &m);
  double *ee = tu_series(s, "energy_error", &m);
  double mx = 0.0;
  for (size_t i = 0; i < m; i++)
    mx = fmax(mx, fabs(ee[i]));
  const double err = mx / ke[0];
  printf("%s, cfl %g: max |energy_error| / KE0 = %.4g\n", form, cfl, err);
  free(ke);
  free(ee);
  sphsoil_sim_destroy(s);
  return err;
}

START_TEST(energy_second_order_with_correction)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  const double e0 = block_energy_error("consistent", 0.2);
  const double e1 = block_energy_error("consistent", 0.1);
  printf("consistent: error ratio %.3f on halving dt\n", e0 / e1);
  ck_assert_double_lt(e0, 1e-2);
  ck_assert_msg(e0 / e1 > 3.0 && e0 / e1 < 5.5, "error %g -> %g on halving dt: not second order",
                e0, e1);
  const double p0 = block_energy_error("paper", 0.2), p1 = block_energy_error("paper", 0.1);
  printf("paper: error ratio %.3f on halving dt\n", p0 / p1);
}
END_TEST

/* A tensionless block expanding freely, v = B (x - x_c): no stress, so the
 * motion stays homogeneous and V0 det F exact while the neighbours are
 * there; then the particles separate beyond the kernel's support and each
 * becomes a fragment whose M cannot be inverted.  The fragments' density
 * must stay the summation bound (m W(0) at least, rho0 at most): the
 * tracked volume with the plain gradient fed back on itself there (rho
 * fell through zero, the embankment of docs/cases.md went unstable). */
START_TEST(fragments_keep_a_bounded_density)
{
  static const char blk[] =
      "{\"schema_version\": 1, \"name\": \"burst\", \"lattice\": {\"dx\": 0.01},"
      " \"materials\": [{\"name\": \"m\", \"model\": \"mohr_coulomb\", \"density\": 1000,"
      "   \"young\": 1.0e6, \"poisson\": 0.3, \"cohesion\": 0, \"friction_angle\": 30,"
      "   \"dilatancy_angle\": 0, \"tensile_strength\": 0}],"
      " \"bodies\": [{\"name\": \"b\", \"material\": \"m\","
      "   \"shape\": {\"type\": \"rectangle\", \"min\": [0, 0], \"max\": [0.1, 0.1]}}],"
      " \"stages\": [{\"name\": \"burst\", \"duration\": 0.6}]}";
  sphsoil_case *c = tu_case_json(blk);
  sphsoil_sim *s = tu_sim(c);
  sphsoil_case_destroy(c);
  const size_t n = sphsoil_sim_particle_count(s);
  const double B = 5.0, rho0 = 1000.0;
  double *x = malloc(2 * n * sizeof *x), *v = malloc(2 * n * sizeof *v);
  double *rho = malloc(n * sizeof *rho);
  ck_assert_int_eq(sphsoil_sim_get_field(s, "position", x, 2 * n), SPHSOIL_OK);
  for (size_t i = 0; i < 2 * n; i++)
    v[i] = B * (x[i] - 0.05);
  ck_assert_int_eq(sphsoil_sim_set_field(s, "velocity", v, 2 * n), SPHSOIL_OK);
  /* t = 0.1 s: spacing 1.5 dx, every particle still has its neighbours */
  ck_assert_int_eq(sphsoil_sim_advance(s, 0.1, -1), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_sim_get_field(s, "density", rho, n), SPHSOIL_OK);
  const double t1 = sphsoil_sim_time(s), f1 = (1.0 + B * t1) * (1.0 + B * t1);
  size_t exact = 0;
  for (size_t i = 0; i < n; i++)
    exact += fabs(rho[i] * f1 / rho0 - 1.0) < 1e-9;
  printf("expanding block at t = %.4f s: %zu of %zu densities rho0 / det F to 1e-9\n", t1, exact,
         n);
  ck_assert_uint_eq(exact, n);
  /* t = 0.6 s: spacing 4 dx, beyond the support 3 dx: all fragments */
  ck_assert_int_eq(sphsoil_sim_advance(s, 0.6, -1), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_sim_get_field(s, "density", rho, n), SPHSOIL_OK);
  const double w0 = kernel_w(&s->k, 0.0) * (0.01 * 0.01) * rho0; /* m W(0), m = rho0 dx^2 */
  double lo = HUGE_VAL, hi = -HUGE_VAL;
  for (size_t i = 0; i < n; i++) {
    lo = fmin(lo, rho[i]);
    hi = fmax(hi, rho[i]);
  }
  printf("fragments at t = %.4f s: density %.6g .. %.6g kg/m^3 (m W(0) = %.6g)\n",
         sphsoil_sim_time(s), lo, hi, w0);
  ck_assert(isfinite(lo) && isfinite(hi));
  ck_assert_double_ge(lo, w0 * (1.0 - 1e-12));
  ck_assert_double_le(hi, rho0);
  free(x);
  free(v);
  free(rho);
  sphsoil_sim_destroy(s);
}
END_TEST

int main(void)
{
  Suite *s = suite_create("consistent");
  TCase *tc = tcase_create("operators");
  tcase_set_timeout(tc, 300);
  tcase_add_test(tc, uniform_stress_is_transmitted);
  tcase_add_test(tc, volume_monitor_is_exact);
  tcase_add_test(tc, damping_only_dissipates);
  tcase_add_test(tc, energy_second_order_with_correction);
  tcase_add_test(tc, fragments_keep_a_bounded_density);
  suite_add_tcase(s, tc);
  return tu_run_suite(s) ? EXIT_FAILURE : EXIT_SUCCESS;
}
