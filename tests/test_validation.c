/*
 * test_validation.c -- the shipped elastic validation cases against their
 * closed-form references:
 *  - cases/gravity_column.json: a laterally confined (periodic) column
 *    settled under gravity: sigma_yy = -rho g depth and
 *    sigma_xx / sigma_yy = nu / (1 - nu) (one-dimensional compression of
 *    a linear elastic layer);
 *  - cases/oscillating_plate.json: Gray, Monaghan & Swift (2001) section 5.2,
 *    first bending mode of a clamped plate, kL = 1.875: thin-plate period
 *    T = 2 pi / omega, omega^2 = E H^2 k^4 / (12 rho (1 - nu^2)) = 0.254 s.
 */
#define _GNU_SOURCE
#include <check.h>
#include <fenv.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

START_TEST(gravity_column)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  /* material of cases/gravity_column.json (docs/design.md section 4) */
  const double rho = 1800.0, g = 9.81, nu = 0.3, top = 2.0, k0 = nu / (1.0 - nu);
  sphsoil_case *c = tu_case_file("cases/gravity_column.json");
  sphsoil_sim *s = tu_sim(c);
  sphsoil_case_destroy(c);
  sphsoil_sim_set_threads(s, 2);
  ck_assert_int_eq(sphsoil_sim_run(s), SPHSOIL_OK);
  const size_t n = sphsoil_sim_particle_count(s);
  double *x = tu_field(s, "position"), *sg = tu_field(s, "stress"), *kind = tu_field(s, "kind");
  double *x0 = malloc(2 * n * sizeof *x0);
  double *u = tu_field(s, "displacement");
  for (size_t i = 0; i < 2 * n; i++)
    x0[i] = x[i] - u[i];
  double worst_v = 0, worst_k = 0;
  size_t cnt = 0;
  for (size_t a = 0; a < n; a++) {
    if (kind[a] != 0.0)
      continue;
    const double depth = top - x0[2 * a + 1]; /* depth in the initial configuration */
    if (depth < 0.4 || depth > 1.6)           /* away from the top and bottom */
      continue;
    const double sv = -rho * g * depth;
    const double ev = fabs(sg[4 * a + 1] - sv) / fabs(sv);
    const double ek = fabs(sg[4 * a] / sg[4 * a + 1] - k0) / k0;
    worst_v = fmax(worst_v, ev);
    worst_k = fmax(worst_k, ek);
    cnt++;
  }
  printf("gravity column: %zu particles checked, max |sigma_yy error| %.3f %%, max |K0 error| "
         "%.3f %%, t = %.3f s, %ld steps\n",
         cnt, 100 * worst_v, 100 * worst_k, sphsoil_sim_time(s), sphsoil_sim_step(s));
  ck_assert_uint_gt(cnt, 100);
  ck_assert_msg(worst_v < 0.03, "sigma_yy error %.4f", worst_v);
  ck_assert_msg(worst_k < 0.03, "K0 error %.4f", worst_k);
  free(x);
  free(x0);
  free(u);
  free(sg);
  free(kind);
  sphsoil_sim_destroy(s);
}
END_TEST

/* Times of the zero crossings of v (linear interpolation). */
static size_t crossings(const double *t, const double *v, size_t n, double *out, size_t max)
{
  size_t k = 0;
  for (size_t i = 1; i < n && k < max; i++)
    if ((v[i - 1] > 0) != (v[i] > 0) && v[i - 1] != v[i])
      out[k++] = t[i - 1] + (t[i] - t[i - 1]) * v[i - 1] / (v[i - 1] - v[i]);
  return k;
}

START_TEST(oscillating_plate)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  const double L = 0.2, H = 0.02, rho = 1000.0, E = 2.0e6, nu = 0.3975;
  const double k = 1.875 / L;
  const double T = 2 * M_PI / sqrt(E * H * H * pow(k, 4) / (12 * rho * (1 - nu * nu)));
  ck_assert_double_eq_tol(T, 0.254, 0.001); /* the value Gray et al. quote */
  sphsoil_case *c = tu_case_file("cases/oscillating_plate.json");
  ck_assert_int_eq(sphsoil_case_set_number(c, "stages[0].duration", 0.56), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_string(c, "numerics.correction_order", "quadratic"),
                   SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_validate(c), SPHSOIL_OK);
  sphsoil_sim *s = tu_sim(c);
  sphsoil_case_destroy(c);
  sphsoil_sim_set_threads(s, 2);
  ck_assert_int_eq(sphsoil_sim_run(s), SPHSOIL_OK);
  size_t n;
  double *t = tu_series(s, "time", &n), *d = tu_series(s, "tip_deflection", &n);
  double cr[8];
  /* deflection starts at 0 moving up: crossings at T/2, T, 3T/2, ... */
  const size_t nc = crossings(t + 1, d + 1, n - 1, cr, 8);
  ck_assert_uint_ge(nc, 3);
  const double Tm = cr[2] - cr[0];
  double amp = 0;
  for (size_t i = 0; i < n; i++)
    amp = fmax(amp, fabs(d[i]));
  printf("oscillating plate: period %.4f s (theory %.4f s, error %+.2f %%), amplitude %.3g m, "
         "%ld steps\n",
         Tm, T, 100 * (Tm - T) / T, amp, sphsoil_sim_step(s));
  /* 10 particles across the plate.  The quadratic correction
   * (docs/design.md section 2.5) gives +3.7 %; the linear one (the
   * default) +8.5 %, outside this bound: its
   * gradient at the one-sided neighbourhoods of the two free surfaces
   * sees the strain of a point inside the plate, so the outer layers,
   * which carry most of the bending stiffness, read 9 % less strain.  The
   * rest shrinks as (h / H)^2 towards about +1 %, the thick-plate
   * (Timoshenko) lengthening the thin-plate reference leaves out. */
  ck_assert_msg(fabs(Tm - T) < 0.05 * T, "period %.4f s vs %.4f s", Tm, T);
  free(t);
  free(d);
  sphsoil_sim_destroy(s);
}
END_TEST

/* cases/embankment_staged.json at dx = 0.2 m, gravity stage only: the
 * embankment stands.  No particle reaches the failure criterion and the
 * crest settles elastically: the one-dimensional estimate rho g H^2 / (2 M)
 * with M = E (1 - nu) / ((1 + nu)(1 - 2 nu)) for the 5 m embankment, plus
 * the 2 m foundation under the embankment's weight. */
START_TEST(embankment_stands_under_gravity)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  sphsoil_case *c = tu_case_file("cases/embankment_staged.json");
  const double off[2] = {0.1, 0.1}, bmax[2] = {30, 0.6}, fmin[2] = {0, 0.6};
  ck_assert_int_eq(sphsoil_case_set_number(c, "lattice.dx", 0.2), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_array(c, "lattice.offset", off, 2), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_array(c, "bodies[0].shape.max", bmax, 2), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_array(c, "bodies[1].shape.min", fmin, 2), SPHSOIL_OK);
  ck_assert_msg(sphsoil_case_validate(c) == SPHSOIL_OK, "%s", sphsoil_case_errmsg(c));
  sphsoil_sim *s = tu_sim(c);
  sphsoil_case_destroy(c);
  sphsoil_sim_set_threads(s, 2);
  double t0, t1 = NAN;
  const char *why = "";
  while (isnan(t1)) {
    ck_assert_int_eq(sphsoil_sim_advance(s, HUGE_VAL, 200), SPHSOIL_OK);
    sphsoil_sim_stage_info(s, 0, &t0, &t1, &why);
  }
  double failed, crest, ke;
  size_t n;
  double *stage = tu_series(s, "stage", &n), *cs = tu_series(s, "crest_settlement", &n);
  double *fp = tu_series(s, "failed_particles", &n), *kin = tu_series(s, "kinetic_energy", &n);
  size_t last0 = 0; /* the last record of the gravity stage */
  for (size_t i = 0; i < n; i++)
    if (stage[i] == 0)
      last0 = i;
  failed = fp[last0];
  crest = cs[last0];
  ke = kin[last0];
  const double E = 1.44e7, nu = 0.3, rho = 1400, g = 9.81, H = 5.0;
  const double M = E * (1 - nu) / ((1 + nu) * (1 - 2 * nu));
  const double Mf = 5.0e8 * (1 - nu) / ((1 + nu) * (1 - 2 * nu));
  const double est = rho * g * H * H / (2 * M) + rho * g * H * 2.0 / Mf;
  printf("embankment gravity stage (dx 0.2 m): ended at %.3f s (%s); failed %.0f, crest "
         "settlement %.2f mm (1-D elastic estimate %.2f mm), KE %.3g J/m\n",
         t1, why, failed, 1e3 * crest, 1e3 * est, ke);
  ck_assert_double_eq(failed, 0.0);
  ck_assert_msg(fabs(crest - est) < 0.15 * est, "crest settlement %.4f m vs %.4f m", crest, est);
  ck_assert_ptr_nonnull(strstr(why, "kinetic energy"));
  free(stage);
  free(cs);
  free(fp);
  free(kin);
  sphsoil_sim_destroy(s);
}
END_TEST

int main(void)
{
  Suite *s = suite_create("validation");
  TCase *tc = tcase_create("elastic");
  tcase_set_timeout(tc, 900);
  tcase_add_test(tc, gravity_column);
  tcase_add_test(tc, oscillating_plate);
  tcase_add_test(tc, embankment_stands_under_gravity);
  suite_add_tcase(s, tc);
  return tu_run_suite(s) ? EXIT_FAILURE : EXIT_SUCCESS;
}
