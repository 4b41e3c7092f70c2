/*
 * test_front.c -- numerics.front "friction" (lib/front.c; docs/design.md
 * section 2.10, "Particles without support"): a grain that has lost its
 * support slides on the floor as a Coulomb block.
 *
 * One soil particle over a fixed floor of the same material (phi = 25
 * deg), at the height where the run-out fronts of the column collapses
 * ride (2 dx above the soil's bottom row), under gravity tilted by theta
 * (the floor then is a slope of angle theta).  A Coulomb block slides
 * when theta > phi with a = g (sin theta - cos theta tan phi) and stays
 * at rest below.  The SPH pair forces alone hold such a grain by the tail
 * of the kernel and give it a friction of about 21 deg, whatever its
 * material (a = 1.61, 2.73, 4.76 m/s^2 for 0.94, 1.88, 3.70 at 30, 35,
 * 45 deg), so the assertions on the sliding fail without the treatment.
 */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "front.h"
#include "sim_state.h"
#include "testutil.h"

static const double G = 9.81, PHI = 25.0;

/* The grain's case: theta the slope, front the numerics.front value. */
static sphsoil_sim *grain(double theta, const char *front)
{
  const double t = theta * 3.14159265358979323846 / 180.0;
  char js[2048];
  snprintf(js, sizeof js,
           "{\"schema_version\": 1, \"name\": \"grain\","
           " \"lattice\": {\"dx\": 0.01, \"offset\": [0.005, 0.005]},"
           " \"numerics\": {\"front\": \"%s\"},"
           " \"materials\": [{\"name\": \"sand\", \"model\": \"mohr_coulomb\", \"density\": 1600,"
           "   \"young\": 5e5, \"poisson\": 0.3, \"cohesion\": 0, \"friction_angle\": %.17g,"
           "   \"dilatancy_angle\": 0, \"tensile_strength\": 0}],"
           " \"bodies\": [{\"name\": \"grain\", \"material\": \"sand\","
           "   \"shape\": {\"type\": \"points\", \"points\": [[0.105, 0.02]]}},"
           "  {\"name\": \"floor\", \"material\": \"sand\", \"kind\": \"fixed\","
           "   \"shape\": {\"type\": \"rectangle\", \"min\": [0, -0.03], \"max\": [1.2, 0]}}],"
           " \"stages\": [{\"name\": \"slide\", \"duration\": 0.6,"
           "   \"gravity\": [%.17g, %.17g]}]}",
           front, PHI, G * sin(t), -G * cos(t));
  sphsoil_case *c = tu_case_json(js);
  sphsoil_sim *s = tu_sim(c);
  sphsoil_case_destroy(c);
  return s;
}

/* The grain's x. */
static double grain_x(const sphsoil_sim *s)
{
  double *x = tu_field(s, "position");
  const double v = x[0]; /* case order: the grain is the first body */
  free(x);
  return v;
}

/* The acceleration along the slope from x at t = 0.2, 0.4 and 0.6 s (a
 * least-squares parabola through three equally spaced points: exact). */
static double slide_accel(double theta, const char *front, double *travel)
{
  sphsoil_sim *s = grain(theta, front);
  double x[3];
  const double x0 = grain_x(s);
  for (int k = 0; k < 3; k++) {
    ck_assert_int_eq(sphsoil_sim_advance(s, 0.2 * (k + 1), -1), SPHSOIL_OK);
    x[k] = grain_x(s);
  }
  sphsoil_sim_destroy(s);
  *travel = x[2] - x0;
  return (x[2] - 2.0 * x[1] + x[0]) / (0.2 * 0.2);
}

static double coulomb(double theta)
{
  const double d = 3.14159265358979323846 / 180.0;
  return G * (sin(theta * d) - cos(theta * d) * tan(PHI * d));
}

START_TEST(grain_slides_as_a_coulomb_block)
{
  const double th[3] = {30.0, 35.0, 45.0};
  for (int k = 0; k < 3; k++) {
    double travel, t0;
    const double a = slide_accel(th[k], "friction", &travel);
    const double a0 = slide_accel(th[k], "none", &t0);
    printf("grain on %.0f deg: a = %.4f m/s^2 (Coulomb %.4f; SPH alone %.4f), travel %.4f m\n",
           th[k], a, coulomb(th[k]), a0, travel);
    ck_assert_double_le(fabs(a / coulomb(th[k]) - 1.0), 0.02);
  }
}
END_TEST

START_TEST(grain_stays_below_phi)
{
  double travel;
  slide_accel(20.0, "friction", &travel);
  printf("grain on 20 deg: travel %.3g m in 0.6 s\n", travel);
  ck_assert_double_le(fabs(travel), 1e-3);
}
END_TEST

START_TEST(grain_is_unsupported)
{
  sphsoil_sim *s = grain(0.0, "friction");
  ck_assert_int_eq(sphsoil_sim_advance(s, 0.05, -1), SPHSOIL_OK);
  size_t a = s->inv_id[0];
  ck_assert(front_unsupported(s, a));
  /* a floor particle is not soil, a lattice particle has det 1 */
  ck_assert(!front_unsupported(s, s->inv_id[1]));
  sphsoil_sim_destroy(s);
}
END_TEST

int main(void)
{
  Suite *s = suite_create("front");
  TCase *tc = tcase_create("grain");
  tcase_set_timeout(tc, 300);
  tcase_add_test(tc, grain_is_unsupported);
  tcase_add_test(tc, grain_slides_as_a_coulomb_block);
  tcase_add_test(tc, grain_stays_below_phi);
  suite_add_tcase(s, tc);
  return tu_run_suite(s) ? EXIT_FAILURE : EXIT_SUCCESS;
}
