/*
 * test_kernel.c -- the smoothing kernels: normalisation (continuous and on
 * lattices), derivative against finite differences, continuity at the
 * spline joints, compact support.
 */
#define _GNU_SOURCE
#include <check.h>
#include <fenv.h>
#include <math.h>
#include <stdlib.h>

#include "kernel.h"
#include "testutil.h"

static const cfg_kernel kinds[2] = {KERNEL_CUBIC_SPLINE, KERNEL_WENDLAND_C2};

/* integral of W over the plane by the midpoint rule in r: 2 pi int W r dr */
START_TEST(continuous_normalisation)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  for (int i = 0; i < 2; i++) {
    kernel k;
    kernel_init(&k, kinds[i], 0.0371);
    const int nr = 200000;
    const double dr = k.support / nr;
    double s = 0.0;
    for (int j = 0; j < nr; j++) {
      const double r = (j + 0.5) * dr;
      s += 2.0 * M_PI * r * kernel_w(&k, r) * dr;
    }
    ck_assert_double_eq_tol(s, 1.0, 1e-9);
  }
}
END_TEST

/* sum_b W(x_a - x_b) dx^2 over a lattice, for an interior node */
static double lattice_sum(const kernel *k, double dx, double ox, double oy)
{
  double s = 0.0;
  const int R = (int)ceil(k->support / dx) + 1;
  for (int i = -R; i <= R; i++)
    for (int j = -R; j <= R; j++)
      s += kernel_w(k, hypot(i * dx + ox, j * dx + oy)) * dx * dx;
  return s;
}

START_TEST(lattice_normalisation)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  const double dx = 0.0173;
  /* Interior sum within 1e-3 of 1 once the lattice resolves the kernel
   * (h >= 2 dx for the cubic spline, 2.5 dx for Wendland C2), also for a point off the nodes. */
  const double hs[2][3] = {{2.0, 3.0, 4.0}, {2.5, 3.0, 4.0}}; /* Wendland C2 at 2 dx: 1.0012 */
  for (int i = 0; i < 2; i++)
    for (int j = 0; j < 3; j++) {
      kernel k;
      kernel_init(&k, kinds[i], hs[i][j] * dx);
      ck_assert_double_eq_tol(lattice_sum(&k, dx, 0.0, 0.0), 1.0, 1e-3);
      ck_assert_double_eq_tol(lattice_sum(&k, dx, 0.31 * dx, 0.17 * dx), 1.0, 1e-3);
    }
  /* At the paper's h = 1.5 dx the cubic spline sum is 1.00344 (computed
   * independently in Python): summation density reads 0.34 % high in the
   * interior.  This pins the value the README quotes. */
  kernel k;
  kernel_init(&k, KERNEL_CUBIC_SPLINE, 1.5 * dx);
  ck_assert_double_eq_tol(lattice_sum(&k, dx, 0.0, 0.0), 1.0034404, 2e-7);
}
END_TEST

START_TEST(derivative_matches_finite_difference)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  for (int i = 0; i < 2; i++) {
    kernel k;
    kernel_init(&k, kinds[i], 0.0529);
    for (int j = 1; j < 400; j++) {
      const double r = k.support * j / 400.0;
      const double e = 1e-7 * k.h;
      const double fd = (kernel_w(&k, r + e) - kernel_w(&k, r - e)) / (2 * e);
      const double an = kernel_dwdr(&k, r);
      ck_assert_double_eq_tol(an, fd, 1e-6 * fabs(k.alpha / k.h) + 1e-7 * fabs(an));
      ck_assert_double_le(an, 0.0); /* monotone decreasing */
    }
  }
}
END_TEST

START_TEST(joints_and_support)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  for (int i = 0; i < 2; i++) {
    kernel k;
    kernel_init(&k, kinds[i], 0.1);
    ck_assert_double_eq(kernel_w(&k, k.support), 0.0);
    ck_assert_double_eq(kernel_w(&k, 1.01 * k.support), 0.0);
    ck_assert_double_eq(kernel_dwdr(&k, 1.5 * k.support), 0.0);
    /* continuity of W and dW/dr at q = 1 */
    const double a = kernel_w(&k, k.h * (1 - 1e-12)), b = kernel_w(&k, k.h * (1 + 1e-12));
    ck_assert_double_eq_tol(a, b, 1e-9 * a);
    const double da = kernel_dwdr(&k, k.h * (1 - 1e-12)), db = kernel_dwdr(&k, k.h * (1 + 1e-12));
    ck_assert_double_eq_tol(da, db, 1e-9 * fabs(da));
    /* F = (dW/dr)/r is finite at r = 0 */
    double w, f;
    kernel_wf(&k, 0.0, &w, &f);
    ck_assert(isfinite(f));
    ck_assert_double_eq_tol(w, k.type == KERNEL_CUBIC_SPLINE ? k.alpha : k.alpha, 1e-15);
  }
  /* eq. (14): W(0) = 10 / (7 pi h^2) */
  kernel k;
  kernel_init(&k, KERNEL_CUBIC_SPLINE, 0.075);
  ck_assert_double_eq_tol(kernel_w(&k, 0.0), 10.0 / (7.0 * M_PI * 0.075 * 0.075), 1e-12);
}
END_TEST

int main(void)
{
  Suite *s = suite_create("kernel");
  TCase *tc = tcase_create("kernel");
  tcase_add_test(tc, continuous_normalisation);
  tcase_add_test(tc, lattice_normalisation);
  tcase_add_test(tc, derivative_matches_finite_difference);
  tcase_add_test(tc, joints_and_support);
  suite_add_tcase(s, tc);
  return tu_run_suite(s) ? EXIT_FAILURE : EXIT_SUCCESS;
}
