/*
 * test_compression.c -- the paper's plane-strain compression test
 * (Ono, Nishida & Kiyono 2006, section 4.1, Fig. 4 and 6):
 *  - through the public material-point driver (JSON material): the
 *    homogeneous unconfined plane-strain limit, peak axial stress
 *    2 c cos(phi) / (1 - sin(phi)) = 34.64 kPa and, after failure, a
 *    volumetric strain rate of 2 sin(psi) / (1 - sin(psi)) = 0.698 per unit
 *    axial strain (docs/design.md section 4), for both stress integrations;
 *  - the SPH case cases/compression_case1.json: the volume first decreases
 *    and then increases after failure, ends dilated, and the plastic strain
 *    localises in two crossing bands.
 */
#define _GNU_SOURCE
#include <check.h>
#include <fenv.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

static const char material_json[] =
    "{\"name\": \"soil\", \"model\": \"mohr_coulomb\", \"density\": 1800, \"young\": 1.0e7,"
    " \"poisson\": 0.3, \"cohesion\": 1.0e4, \"friction_angle\": 30, \"dilatancy_angle\": 15,"
    " \"integration\": \"%s\"}";

/* Drive eps_yy in compression with sigma_xx = sigma_xy = 0 and eps_zz = 0. */
static void point_compression(const char *integration, double *peak, double *rate)
{
  char json[1024], err[512];
  snprintf(json, sizeof json, material_json, integration);
  sphsoil_point *p = NULL;
  ck_assert_msg(sphsoil_point_create(json, &p, err, sizeof err) == SPHSOIL_OK, "%s", err);
  const int ctrl[4] = {1, 0, 0, 1};
  const double target[4] = {0, 0, 0, 0};
  const double de = -2.5e-5;
  double sig[4], eps[4], epsp[4], kappa;
  double e_prev = 0, v_prev = 0, ev_rate = 0;
  *peak = 0;
  for (int i = 0; i < 800; i++) { /* 2 % axial strain */
    const double deps[4] = {0, de, 0, 0};
    ck_assert_int_eq(sphsoil_point_step(p, deps, ctrl, target, sig), SPHSOIL_OK);
    *peak = fmax(*peak, -sig[1]);
    sphsoil_point_get_strain(p, eps, epsp, &kappa);
    const double ev = eps[0] + eps[1] + eps[2];
    if (i == 799)
      ev_rate = (ev - v_prev) / (eps[1] - e_prev);
    e_prev = eps[1];
    v_prev = ev;
  }
  ck_assert_double_gt(kappa, 0.0);
  *rate = -ev_rate; /* dilation per unit axial compression */
  sphsoil_point_destroy(p);
}

START_TEST(point_plane_strain_limit)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  const double c = 1.0e4, phi = 30.0 * M_PI / 180, psi = 15.0 * M_PI / 180;
  const double peak_ref = 2 * c * cos(phi) / (1 - sin(phi));
  const double rate_ref = 2 * sin(psi) / (1 - sin(psi));
  ck_assert_double_eq_tol(peak_ref, 34641.0, 1.0);
  double peak[2], rate[2];
  point_compression("return_mapping", &peak[0], &rate[0]);
  point_compression("tangent", &peak[1], &rate[1]);
  for (int k = 0; k < 2; k++) {
    ck_assert_msg(fabs(peak[k] - peak_ref) < 0.005 * peak_ref, "peak %g", peak[k]);
    ck_assert_msg(fabs(rate[k] - rate_ref) < 0.01 * rate_ref, "dilation rate %g vs %g", rate[k],
                  rate_ref);
  }
  ck_assert_double_eq_tol(peak[0], peak[1], 1e-4 * peak_ref);
  /* a material the driver refuses, with the path and rule */
  sphsoil_point *p = NULL;
  char err[512];
  ck_assert_int_eq(
      sphsoil_point_create("{\"model\": \"mohr_coulomb\", \"poisson\": 0.7}", &p, err, sizeof err),
      SPHSOIL_ERR_CASE);
  ck_assert_ptr_null(p);
  ck_assert_ptr_nonnull(strstr(err, "poisson"));
}
END_TEST

/* Band geometry from the final frame: the lines through the specimen
 * centre y - 0.5 = +-tan(theta) x fitted to the row maxima of kappa. */
START_TEST(sph_case1)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  sphsoil_case *c = tu_case_file("cases/compression_case1.json");
  sphsoil_sim *s = tu_sim(c);
  sphsoil_case_destroy(c);
  sphsoil_sim_set_threads(s, 2);
  ck_assert_int_eq(sphsoil_sim_run(s), SPHSOIL_OK);
  size_t n;
  double *ad = tu_series(s, "axial_displacement", &n);
  double *vc = tu_series(s, "volume_change", &n);
  double *st = tu_series(s, "axial_stress", &n);
  /* volume_change is positive in compression (the paper's sign) */
  size_t imax = 0, ipk = 0;
  for (size_t i = 0; i < n; i++) {
    if (vc[i] > vc[imax])
      imax = i;
    if (st[i] > st[ipk])
      ipk = i;
  }
  ck_assert_double_gt(vc[imax], 0.0);     /* first compacts ... */
  ck_assert_double_lt(ad[imax], 0.01);    /* ... early, before failure ends it */
  ck_assert_double_lt(vc[n - 1], -0.005); /* ends clearly dilated */
  ck_assert_double_eq_tol(ad[n - 1], 0.05, 1e-9);
  for (size_t i = imax + 1; i < n; i++) /* and dilates monotonically after */
    ck_assert_msg(vc[i] <= vc[i - 1] + 1e-6, "volume change rose again at %g m", ad[i]);
  /* the peak is the plane-strain limit, within 3 % (the consistent
   * formulation: +0.61 % measured; the paper formulation's summation
   * density at the free sides gave +7.9 %, docs/design.md section 2.4) */
  ck_assert_msg(fabs(st[ipk] / 34641.0 - 1.0) < 0.03, "peak %g Pa", st[ipk]);

  const size_t np = sphsoil_sim_particle_count(s);
  double *x = tu_field(s, "position"), *u = tu_field(s, "displacement");
  double *kap = tu_field(s, "plastic_strain"), *kind = tu_field(s, "kind");
  /* row maxima of kappa in each half */
  double sxy = 0, sxx = 0;
  for (int row = 0; row <= 20; row++) {
    const double y = 0.05 * row;
    if (fabs(y - 0.5) < 0.1 - 1e-9 || fabs(y - 0.5) > 0.35 + 1e-9)
      continue;
    for (int side = -1; side <= 1; side += 2) {
      long best = -1;
      for (size_t a = 0; a < np; a++) {
        const double x0 = x[2 * a] - u[2 * a], y0 = x[2 * a + 1] - u[2 * a + 1];
        if (kind[a] != 0 || fabs(y0 - y) > 1e-6 || side * x0 <= 1e-9)
          continue;
        if (best < 0 || kap[a] > kap[best])
          best = (long)a;
      }
      ck_assert_int_ge(best, 0);
      const double bx = fabs(x[2 * best] - u[2 * best]);
      sxy += bx * fabs(y - 0.5);
      sxx += bx * bx;
    }
  }
  const double t = sxy / sxx, theta = atan(t) * 180 / M_PI;
  /* Each of the four arms of the X (upper right and lower left lie on
   * y - 0.5 = t x, upper left and lower right on y - 0.5 = -t x) must carry
   * the plastic strain on its own: a single diagonal band fails this. */
  double near[4] = {0, 0, 0, 0}, far = 0;
  size_t nn[4] = {0, 0, 0, 0}, nf = 0;
  for (size_t a = 0; a < np; a++) {
    const double x0 = x[2 * a] - u[2 * a], y0 = x[2 * a + 1] - u[2 * a + 1];
    if (kind[a] != 0 || y0 < 0.05 || y0 > 0.95)
      continue;
    const double d1 = fabs(t * x0 - (y0 - 0.5)) / sqrt(1 + t * t);
    const double d2 = fabs(-t * x0 - (y0 - 0.5)) / sqrt(1 + t * t);
    if (fmin(d1, d2) > 0.15) {
      far += kap[a];
      nf++;
      continue;
    }
    if (fabs(y0 - 0.5) < 0.1 || fabs(x0) < 1e-9) /* the crossing and the axis */
      continue;
    const int arm = (x0 > 0) + 2 * (y0 > 0.5);
    const double d = (x0 > 0) == (y0 > 0.5) ? d1 : d2; /* the line of this arm */
    if (d < 0.06) {
      near[arm] += kap[a];
      nn[arm]++;
    }
  }
  ck_assert_uint_gt(nf, 10);
  far /= (double)nf;
  double weakest = HUGE_VAL;
  for (int arm = 0; arm < 4; arm++) {
    ck_assert_uint_gt(nn[arm], 3);
    near[arm] /= (double)nn[arm];
    weakest = fmin(weakest, near[arm]);
  }
  printf("compression case 1: peak %.0f Pa at %.4f m, compaction %.3e m^3/m at %.4f m, volume "
         "change %.4e m^3/m at %.3f m, band angle %.1f deg, kappa near the arms %.4f %.4f %.4f "
         "%.4f vs away %.4f\n",
         st[ipk], ad[ipk], vc[imax], ad[imax], vc[n - 1], ad[n - 1], theta, near[0], near[1],
         near[2], near[3], far);
  /* two crossing bands, between Roscoe's 45 + psi/2 = 52.5 and Coulomb's
   * 45 + phi/2 = 60 degrees, each arm carrying the plastic strain */
  ck_assert_msg(theta > 52.5 && theta < 60.0, "band angle %.1f", theta);
  ck_assert_msg(weakest > 5.0 * far, "kappa near the weakest arm %.4f, away %.4f", weakest, far);
  free(ad);
  free(vc);
  free(st);
  free(x);
  free(u);
  free(kap);
  free(kind);
  sphsoil_sim_destroy(s);
}
END_TEST

int main(void)
{
  Suite *s = suite_create("compression");
  TCase *tc = tcase_create("compression");
  tcase_set_timeout(tc, 600);
  tcase_add_test(tc, point_plane_strain_limit);
  tcase_add_test(tc, sph_case1);
  suite_add_tcase(s, tc);
  return tu_run_suite(s) ? EXIT_FAILURE : EXIT_SUCCESS;
}
