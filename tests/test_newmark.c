/*
 * test_newmark.c -- Newmark's rigid-block sliding displacement
 * (lib/newmark.c, sphsoil_newmark) against closed forms and an independent
 * fine-step integration.
 *
 * Closed form for one rectangular pulse of amplitude A and duration t0 on a
 * block of yield acceleration N < A (Newmark 1965, eq. for a single pulse):
 * the block gains the relative velocity (A - N) t0 during the pulse and
 * loses it at the rate N afterwards, so it slides
 *     d = V^2 / (2 N) (1 - N / A),   V = A t0.
 */
#define _GNU_SOURCE /* feenableexcept */
#include <check.h>
#include <fenv.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "newmark.h"
#include "sphsoil.h"
#include "testutil.h"

static double pulse_closed_form(double A, double t0, double N)
{
  const double V = A * t0;
  return V * V / (2.0 * N) * (1.0 - N / A);
}

START_TEST(rectangular_pulse)
{
  feenableexcept(FE_DIVBYZERO | FE_INVALID | FE_OVERFLOW);
  const double A = 3.217, t0 = 0.173, N = 1.19;
  /* the pulse, then 0 (a jump at t0), long enough for the block to stop:
   * it stops at t0 + (A - N) t0 / N = 0.468 s */
  const double t[4] = {0.0, t0, t0, 2.385};
  const double a[4] = {A, A, 0.0, 0.0};
  double d[4], dfin;
  char err[256];
  ck_assert_int_eq(sphsoil_newmark(t, a, 4, N, d, &dfin, err, sizeof err), SPHSOIL_OK);
  const double ref = pulse_closed_form(A, t0, N);
  ck_assert_msg(fabs(d[3] - ref) <= 0.01 * ref, "d %.9g, closed form %.9g", d[3], ref);
  /* the integration is exact for a piecewise-linear record */
  ck_assert_double_eq_tol(d[3], ref, 1e-12 * ref);
  ck_assert_double_eq_tol(dfin, ref, 1e-12 * ref);
  /* during the pulse: d = (A - N) t0^2 / 2 */
  ck_assert_double_eq_tol(d[1], 0.5 * (A - N) * t0 * t0, 1e-12);
  /* a record that ends with the pulse: the rest of the slide comes from
   * the deceleration by N after the record */
  double d2[2], dfin2;
  ck_assert_int_eq(sphsoil_newmark(t, a, 2, N, d2, &dfin2, err, sizeof err), SPHSOIL_OK);
  ck_assert_double_eq_tol(dfin2, ref, 1e-12 * ref);
  ck_assert_double_eq_tol(d2[1], d[1], 1e-15);
  fedisableexcept(FE_ALL_EXCEPT);
}
END_TEST

START_TEST(no_sliding_below_yield)
{
  /* A <= N: the block never moves, to the last bit */
  const double t[4] = {0.0, 0.25, 0.25, 1.0};
  const double a[4] = {1.19, 1.19, 0.0, 0.0};
  double d[4], dfin = -1.0;
  ck_assert_int_eq(sphsoil_newmark(t, a, 4, 1.19, d, &dfin, NULL, 0), SPHSOIL_OK);
  for (int i = 0; i < 4; i++)
    ck_assert_double_eq(d[i], 0.0);
  ck_assert_double_eq(dfin, 0.0);
  ck_assert_int_eq(sphsoil_newmark(t, a, 4, 1.5, d, &dfin, NULL, 0), SPHSOIL_OK);
  ck_assert_double_eq(dfin, 0.0);
  /* a negative pulse (up the slope) does not move the block either */
  const double an[4] = {-4.0, -4.0, 0.0, 0.0};
  ck_assert_int_eq(sphsoil_newmark(t, an, 4, 1.19, d, &dfin, NULL, 0), SPHSOIL_OK);
  ck_assert_double_eq(dfin, 0.0);
}
END_TEST

/* Independent reference: explicit first-order steps of dt on the exact
 * sinusoid (not on the sampled record). */
static double sine_reference(double A, double f, double T, double N, double dt)
{
  double v = 0.0, d = 0.0;
  const long steps = (long)(T / dt + 0.5);
  for (long k = 0; k < steps; k++) {
    double tk = (k + 0.5) * dt;
    double acc = A * sin(2.0 * M_PI * f * tk);
    if (v > 0.0 || acc > N) {
      v += (acc - N) * dt;
      if (v < 0.0)
        v = 0.0;
    }
    d += v * dt;
  }
  while (v > 0.0) { /* after the record: a = 0 */
    double v1 = fmax(0.0, v - N * dt);
    d += 0.5 * (v + v1) * dt;
    v = v1;
  }
  return d;
}

START_TEST(sinusoid_against_fine_steps)
{
  feenableexcept(FE_DIVBYZERO | FE_INVALID | FE_OVERFLOW);
  const double A = 2.943, f = 1.37, N = 1.234, T = 3.0 / f; /* three cycles */
  const size_t n = 3001;
  double *t = malloc(n * sizeof *t), *a = malloc(n * sizeof *a), *d = malloc(n * sizeof *d);
  ck_assert_ptr_nonnull(t);
  for (size_t i = 0; i < n; i++) {
    t[i] = T * (double)i / (double)(n - 1);
    a[i] = A * sin(2.0 * M_PI * f * t[i]);
  }
  double dfin;
  ck_assert_int_eq(sphsoil_newmark(t, a, n, N, d, &dfin, NULL, 0), SPHSOIL_OK);
  const double ref = sine_reference(A, f, T, N, 1e-6);
  ck_assert_msg(ref > 0.05, "reference %g", ref);
  ck_assert_msg(fabs(dfin - ref) <= 1e-3 * ref, "newmark %.9g, fine steps %.9g", dfin, ref);
  /* one-directional: the displacement never decreases, and it grows in
   * each of the three cycles */
  for (size_t i = 1; i < n; i++)
    ck_assert(d[i] >= d[i - 1]);
  ck_assert(d[n / 3] > 0.0 && d[2 * n / 3] > d[n / 3] && d[n - 1] > d[2 * n / 3]);
  /* a stronger block slides less */
  double dfin2;
  ck_assert_int_eq(sphsoil_newmark(t, a, n, 1.5 * N, NULL, &dfin2, NULL, 0), SPHSOIL_OK);
  ck_assert(dfin2 < dfin);
  free(t);
  free(a);
  free(d);
  fedisableexcept(FE_ALL_EXCEPT);
}
END_TEST

START_TEST(bad_input)
{
  const double t[3] = {0.0, 0.2, 0.1}, a[3] = {1.0, 2.0, 0.0};
  char err[256];
  double dfin;
  ck_assert_int_eq(sphsoil_newmark(t, a, 3, 0.5, NULL, &dfin, err, sizeof err), SPHSOIL_ERR_ARG);
  ck_assert_msg(strstr(err, "point 2: time 0.1 is before the previous one") != NULL, "%s", err);
  const double tn[2] = {0.0, NAN}, an[2] = {1.0, 1.0};
  ck_assert_int_eq(sphsoil_newmark(tn, an, 2, 0.5, NULL, &dfin, err, sizeof err), SPHSOIL_ERR_ARG);
  ck_assert_msg(strstr(err, "point 1") && strstr(err, "finite"), "%s", err);
  ck_assert_int_eq(sphsoil_newmark(t, a, 2, -0.1, NULL, &dfin, err, sizeof err), SPHSOIL_ERR_ARG);
  ck_assert_msg(strstr(err, "yield acceleration: must be a finite number >= 0") != NULL, "%s", err);
  ck_assert_int_eq(sphsoil_newmark(NULL, a, 2, 0.5, NULL, &dfin, err, sizeof err), SPHSOIL_ERR_ARG);
  ck_assert_int_eq(sphsoil_newmark(t, a, 0, 0.5, NULL, &dfin, err, sizeof err), SPHSOIL_ERR_ARG);
  /* k_y = 0 and still sliding when the record ends: it never stops */
  ck_assert_int_eq(sphsoil_newmark(t, a, 2, 0.0, NULL, &dfin, err, sizeof err), SPHSOIL_ERR_ARG);
  ck_assert_msg(strstr(err, "never stops") != NULL, "%s", err);
  /* ... which is fine when only the displacement at the points is asked */
  double d[2];
  ck_assert_int_eq(sphsoil_newmark(t, a, 2, 0.0, d, NULL, err, sizeof err), SPHSOIL_OK);
  ck_assert_double_eq_tol(d[1], 0.2 * 0.2 * (1.0 / 2.0 + 1.0 / 6.0), 1e-15);
}
END_TEST

/* A small elastic block shaken by one rectangular pulse of body
 * acceleration (inline record, its edges 1e-6 s long); the Newmark series
 * added to its result against the closed form. */
static const char pulse_case[] =
    "{\"schema_version\": 1, \"name\": \"pulse\", \"description\": \"pulse\","
    " \"lattice\": {\"dx\": 0.1, \"offset\": [0.05, 0.05]},"
    " \"materials\": [{\"name\": \"m\", \"model\": \"elastic\", \"density\": 1000,"
    "   \"young\": 1e5, \"poisson\": 0.3}],"
    " \"bodies\": [{\"name\": \"block\", \"material\": \"m\", \"kind\": \"soil\","
    "   \"shape\": {\"type\": \"rectangle\", \"min\": [0, 0], \"max\": [0.4, 0.3]}}],"
    " \"stages\": [{\"name\": \"rest\", \"duration\": 0.1},"
    "  {\"name\": \"shake\", \"duration\": 0.8, \"acceleration\": {\"type\": \"record\","
    "   \"start\": 0.05, \"record\": {\"points\": [[0, 0], [1e-6, -3.217], [0.173, -3.217],"
    "   [0.173001, 0], [0.5, 0]]}}, \"output\": {\"series_interval\": 0.01}}],"
    " \"monitors\": [{\"name\": \"block_x\", \"type\": \"displacement\","
    "   \"body\": \"block\", \"component\": \"x\"}]}";

START_TEST(newmark_series_in_a_result)
{
  sphsoil_case *c = tu_case_json(pulse_case);
  sphsoil_sim *sim = tu_sim(c);
  sphsoil_case_destroy(c);
  char *out = tu_tmpname(".h5");
  ck_assert_int_eq(sphsoil_sim_open_output(sim, out), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_sim_run(sim), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_sim_close_output(sim), SPHSOIL_OK);
  sphsoil_sim_destroy(sim);
  char err[512];
  /* the pulse pushes toward -x: the block slides toward -x */
  const double A = 3.217, t0 = 0.173 - 1e-6, N = 1.19;
  ck_assert_int_eq(sphsoil_result_add_newmark(out, N, -1, NULL, err, sizeof err), SPHSOIL_OK);
  sphsoil_result *r = NULL;
  ck_assert_int_eq(sphsoil_result_open(out, &r, err, sizeof err), SPHSOIL_OK);
  size_t n = sphsoil_result_series_length(r), ns = sphsoil_result_series_count(r);
  ck_assert_str_eq(sphsoil_result_series_name(r, ns - 1), "newmark_displacement");
  ck_assert_str_eq(sphsoil_result_series_units(r, ns - 1), "m");
  double *d = malloc(n * sizeof *d), *t = malloc(n * sizeof *t), *bx = malloc(n * sizeof *bx);
  ck_assert_int_eq(sphsoil_result_read_series(r, "newmark_displacement", d, n), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_result_read_series(r, "time", t, n), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_result_read_series(r, "block_x", bx, n), SPHSOIL_OK);
  /* the block stops at 0.15 + 0.173 A / N = 0.62 s, before the end (0.9 s) */
  const double ref = pulse_closed_form(A, t0, N);
  ck_assert_msg(fabs(d[n - 1] - ref) <= 0.01 * ref, "newmark %.6g, closed form %.6g", d[n - 1],
                ref);
  for (size_t i = 0; i < n; i++) {
    if (t[i] <= 0.15)
      ck_assert_double_eq(d[i], 0.0); /* nothing before the pulse */
    /* the free block itself moves with the full pulse: more than the
     * sliding block, toward -x */
    if (t[i] > 0.2)
      ck_assert(bx[i] < -d[i]);
  }
  sphsoil_result_close(r);
  /* a stronger block replaces the series and slides less */
  ck_assert_int_eq(sphsoil_result_add_newmark(out, 2.5, -1, NULL, err, sizeof err), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_result_open(out, &r, err, sizeof err), SPHSOIL_OK);
  ck_assert_uint_eq(sphsoil_result_series_count(r), ns);
  double *d2 = malloc(n * sizeof *d2);
  ck_assert_int_eq(sphsoil_result_read_series(r, "newmark_displacement", d2, n), SPHSOIL_OK);
  ck_assert_double_eq_tol(d2[n - 1], pulse_closed_form(A, t0, 2.5), 0.01 * d2[n - 1]);
  sphsoil_result_close(r);
  /* pushed the other way: nothing */
  ck_assert_int_eq(sphsoil_result_add_newmark(out, N, 1, NULL, err, sizeof err), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_result_open(out, &r, err, sizeof err), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_result_read_series(r, "newmark_displacement", d2, n), SPHSOIL_OK);
  ck_assert_double_eq(d2[n - 1], 0.0);
  sphsoil_result_close(r);
  /* bad input */
  ck_assert_int_eq(sphsoil_result_add_newmark(out, 0.0, -1, NULL, err, sizeof err),
                   SPHSOIL_ERR_ARG);
  ck_assert_msg(strstr(err, "yield acceleration: must be a finite number > 0"), "%s", err);
  ck_assert_int_eq(sphsoil_result_add_newmark(out, N, 0, NULL, err, sizeof err), SPHSOIL_ERR_ARG);
  ck_assert_msg(strstr(err, "direction: must be +1"), "%s", err);
  ck_assert_int_ne(sphsoil_result_add_newmark("/nonexistent/x.h5", N, -1, NULL, err, sizeof err),
                   SPHSOIL_OK);
  remove(out);
  char *x = malloc(strlen(out) + 8);
  sprintf(x, "%.*s.xmf", (int)(strlen(out) - 3), out);
  remove(x);
  free(x);
  free(out);
  free(d);
  free(d2);
  free(t);
  free(bx);
}
END_TEST

/* On a compliant base the block rides on the rock outcrop: the input
 * acceleration a_g drives it as -a_g (a pulse of +A toward +x pushes the
 * block toward -x relative to the ground), the record as given. */
static const char pulse_base_case[] =
    "{\"schema_version\": 1, \"name\": \"pulse_base\","
    " \"lattice\": {\"dx\": 0.1, \"offset\": [0.05, 0.05]},"
    " \"absorbing_base\": {\"y\": 0, \"density\": 1000, \"vs\": 6.2, \"vp\": 11.6},"
    " \"materials\": [{\"name\": \"m\", \"model\": \"elastic\", \"density\": 1000,"
    "   \"young\": 1e5, \"poisson\": 0.3}],"
    " \"bodies\": [{\"name\": \"block\", \"material\": \"m\", \"kind\": \"soil\","
    "   \"shape\": {\"type\": \"rectangle\", \"min\": [0, 0], \"max\": [0.4, 0.3]}}],"
    " \"stages\": [{\"name\": \"rest\", \"duration\": 0.1},"
    "  {\"name\": \"shake\", \"duration\": 0.8, \"base_acceleration\": {\"type\": \"record\","
    "   \"start\": 0.05, \"baseline_correction\": false, \"record\": {\"points\": [[0, 0],"
    "   [1e-6, 3.217], [0.173, 3.217], [0.173001, 0], [0.5, 0]]}},"
    "   \"output\": {\"series_interval\": 0.01}}]}";

START_TEST(newmark_on_the_compliant_base)
{
  sphsoil_case *c = tu_case_json(pulse_base_case);
  sphsoil_sim *sim = tu_sim(c);
  sphsoil_case_destroy(c);
  char *out = tu_tmpname(".h5");
  ck_assert_int_eq(sphsoil_sim_open_output(sim, out), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_sim_run(sim), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_sim_close_output(sim), SPHSOIL_OK);
  sphsoil_sim_destroy(sim);
  char err[512];
  const double A = 3.217, t0 = 0.173 - 1e-6, N = 1.19;
  ck_assert_msg(sphsoil_result_add_newmark(out, N, -1, NULL, err, sizeof err) == SPHSOIL_OK, "%s",
                err);
  sphsoil_result *r = NULL;
  ck_assert_int_eq(sphsoil_result_open(out, &r, err, sizeof err), SPHSOIL_OK);
  const size_t n = sphsoil_result_series_length(r);
  double *d = malloc(n * sizeof *d);
  ck_assert_int_eq(sphsoil_result_read_series(r, "newmark_displacement", d, n), SPHSOIL_OK);
  const double ref = pulse_closed_form(A, t0, N);
  printf("Newmark on the compliant base's outcrop pulse: %.6g m, closed form %.6g m\n", d[n - 1],
         ref);
  ck_assert_msg(fabs(d[n - 1] - ref) <= 0.01 * ref, "newmark %.6g, closed form %.6g", d[n - 1],
                ref);
  sphsoil_result_close(r);
  free(d);
  remove(out);
  char *x = malloc(strlen(out) + 8);
  sprintf(x, "%.*s.xmf", (int)(strlen(out) - 3), out);
  remove(x);
  free(x);
  free(out);
}
END_TEST

int main(void)
{
  Suite *s = suite_create("newmark");
  TCase *tc = tcase_create("newmark");
  tcase_add_test(tc, rectangular_pulse);
  tcase_add_test(tc, no_sliding_below_yield);
  tcase_add_test(tc, sinusoid_against_fine_steps);
  tcase_add_test(tc, bad_input);
  tcase_add_test(tc, newmark_series_in_a_result);
  tcase_add_test(tc, newmark_on_the_compliant_base);
  suite_add_tcase(s, tc);
  return tu_run_suite(s) ? EXIT_FAILURE : EXIT_SUCCESS;
}
