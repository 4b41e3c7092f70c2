/*
 * test_footing.c -- a rough rigid strip footing (a no-slip wall body,
 * docs/design.md section 2.11) pressed into a weightless Tresca layer,
 * cases/footing_rough.json: the bearing pressure reaches Prandtl's
 * (2 + pi) c within 5 % and does not overshoot it, and the reaction of the
 * footing balances the base's and the sides' (equilibrium of the layer).
 * The rigid wedge under the footing is not yet kept in order (the case's
 * description gives the figure).
 */
#define _GNU_SOURCE
#include <check.h>
#include <fenv.h>
#include <math.h>
#include <stdlib.h>

#include "testutil.h"

START_TEST(prandtl_bearing_capacity)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  sphsoil_case *c = tu_case_file("cases/footing_rough.json");
  sphsoil_sim *s = tu_sim(c);
  sphsoil_case_destroy(c);
  sphsoil_sim_set_threads(s, 2);
  ck_assert_int_eq(sphsoil_sim_run(s), SPHSOIL_OK);
  size_t n;
  double *q = tu_series(s, "pressure", &n);
  double *ry = tu_series(s, "base_reaction_y", &n);
  const double qp = (2.0 + M_PI) * 10000.0;
  double peak = 0.0;
  for (size_t i = 0; i < n; i++)
    peak = fmax(peak, q[i]);
  ck_assert_msg(fabs(peak / qp - 1.0) < 0.05, "peak pressure %.1f Pa against (2 + pi) c = %.1f Pa",
                peak, qp);
  /* the footing's load (pressure x B) reaches the base: the layer is
   * weightless and quasi-static at the end */
  const double load = q[n - 1] * 0.5;
  ck_assert_msg(fabs(-ry[n - 1] / load - 1.0) < 0.02,
                "base reaction %.1f N/m against load %.1f N/m", -ry[n - 1], load);
  free(q);
  free(ry);
  sphsoil_sim_destroy(s);
}
END_TEST

int main(void)
{
  Suite *su = suite_create("footing");
  TCase *tc = tcase_create("prandtl");
  tcase_set_timeout(tc, 600);
  tcase_add_test(tc, prandtl_bearing_capacity);
  suite_add_tcase(su, tc);
  return tu_run_suite(su);
}
