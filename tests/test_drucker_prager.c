/*
 * test_drucker_prager.c -- the plane-strain matched Drucker-Prager model
 * (lib/drucker_prager.c).  Fixed seeds, floating-point traps on.
 *
 * Closed forms (derived in the header of lib/drucker_prager.c): in
 * unconfined plane-strain compression the cone collapses at
 *   q = 2 k F / (1 - 3 alpha F),  F = sqrt(1 - 3 alpha_psi^2) / (1 - 3 alpha alpha_psi),
 * which for psi = phi is Mohr-Coulomb's 2 c cos(phi) / (1 - sin(phi)), and
 * the dilation rate at collapse is 2 sin(psi) / (1 - sin(psi)) for any psi.
 */
#define _GNU_SOURCE
#include <check.h>
#include <math.h>
#include <stdlib.h>

#include "drucker_prager.h"
#include "mat_testutil.h"
#include "mohr_coulomb.h"
#include "testutil.h"

#define PI 3.14159265358979323846

static double dp_collapse(double c, double phi_deg, double psi_deg)
{
  double phi = phi_deg * PI / 180.0, psi = psi_deg * PI / 180.0;
  double al = dp_alpha(phi), ap = dp_alpha(psi), k = dp_k(phi, c);
  double F = sqrt(1.0 - 3.0 * ap * ap) / (1.0 - 3.0 * al * ap);
  return 2.0 * k * F / (1.0 - 3.0 * al * F);
}

START_TEST(test_constants)
{
  /* alpha = tan / sqrt(9 + 12 tan^2) equals sin / sqrt(9 + 3 sin^2) (the
   * same match written with sines), k = 3 c cos / sqrt(9 + 3 sin^2) */
  double phi = 0.6123, c = 1.357e4, s = sin(phi);
  tu_traps();
  ck_assert_double_eq_tol(dp_alpha(phi), s / sqrt(9.0 + 3.0 * s * s), 1e-15);
  ck_assert_double_eq_tol(dp_k(phi, c), 3.0 * c * cos(phi) / sqrt(9.0 + 3.0 * s * s), 1e-10);
  ck_assert(dp_alpha(0.0) == 0.0);
  ck_assert_double_eq_tol(dp_k(0.0, c), c, 1e-11);
  /* the apex is at c cot(phi), like Mohr-Coulomb's */
  ck_assert_double_eq_tol(dp_k(phi, c) / (3.0 * dp_alpha(phi)), c / tan(phi), 1e-9);
}
END_TEST

static const double dp_sets[][5] = {
    {30.0, 15.0, -1.0, 1.0, 0.0},  {35.7, 35.7, -1.0, 1.0, 0.0},
    {23.4, 0.0, -1.0, 1.0, 0.0},   {0.0, 0.0, -1.0, 1.0, 0.0},
    {30.0, 15.0, 2.2e3, 1.0, 0.0}, {27.1, 27.1, 0.0, 1.0, 0.0},
    {0.0, 0.0, 4.1e3, 1.0, 0.0},   {33.3, 11.1, -1.0, 0.147, 0.0137},
    {28.6, 9.9, 1.3e3, 0.21, 0.0}, {31.7, 21.3, 2.9e3, 0.33, 0.0061},
    {30.0, 10.0, -1.0, 0.0, 0.0},  {34.2, 17.1, -1.0, 0.0, 0.0091},
};
#define DP_NSETS ((int)(sizeof dp_sets / sizeof dp_sets[0]))

START_TEST(test_random_returns)
{
  tu_rng r = {0x510e527fade682d1ull};
  int i, nplastic = 0, ncone = 0, napex = 0, ntension = 0;
  mat_params *p = NULL;
  tu_traps();
  for (i = 0; i < 10000; i++) {
    const double *ps = dp_sets[i % DP_NSETS];
    double c = tu_uniform(&r, 2.1e3, 3.3e4);
    cfg_material m = tu_material("drucker_prager", c, ps[0], ps[1]);
    double s0[4] = {0, 0, 0, 0}, sb[4], s[4], deps[4], k, k0, f;
    unsigned fl, fl0;
    mat_result res;

    tu_strength(&m)->tensile_strength = ps[2];
    tu_strength(&m)->c_res = ps[3] * c;
    tu_strength(&m)->softening_strain = ps[4];
    free(p); /* the previous state's */
    p = tu_prepare_clear(&m);
    k0 = ps[4] > 0.0 ? tu_uniform(&r, 0.0, 1.5 * ps[4]) : 0.0;
    fl0 = (ps[3] != 1.0 && i % 3 == 0) ? MAT_FLAG_FAILED : 0u;
    tu_random_stress(&r, -17.0 * c, 4.5 * c, sb);
    tu_deps_for(p, s0, sb, deps);
    memcpy(s, s0, sizeof s);
    k = k0;
    fl = fl0;
    ck_assert_int_eq(dp_update(p, s, deps, &k, &fl, &res), 0);
    ck_assert(isfinite(s[0]) && isfinite(s[1]) && isfinite(s[2]) && isfinite(s[3]));
    f = dp_yield(p, s, k, fl);
    if (!res.plastic) {
      ck_assert(f <= 1e-9 * c);
      continue;
    }
    nplastic++;
    ck_assert_msg(fabs(f) <= 1e-9 * c, "state %d (set %d): |f| = %.3e c", i, i % DP_NSETS,
                  fabs(f) / c);
    if (fl & MAT_FLAG_TENSION) {
      ntension++;
      continue; /* the cut-off's alternating return is not a Koiter corner */
    }
    {
      /* flow: deps_p = dl (alpha_psi I + s / (2 sqrt J2)) on the cone, in
       * the cone of the potential's subgradients at the apex */
      double ap = dp_alpha(tu_pst(p)->psi), pm, dev[4], sdev[4], tr, ndev, sq,
             cc = strength_cohesion(tu_pst(p), k, fl);
      int j;
      tr = res.deps_p[0] + res.deps_p[1] + res.deps_p[2];
      for (j = 0; j < 3; j++)
        dev[j] = res.deps_p[j] - tr / 3.0;
      dev[3] = res.deps_p[3];
      ndev = sqrt(dev[0] * dev[0] + dev[1] * dev[1] + dev[2] * dev[2] + 2.0 * dev[3] * dev[3]);
      pm = (s[0] + s[1] + s[2]) / 3.0;
      for (j = 0; j < 3; j++)
        sdev[j] = s[j] - pm;
      sdev[3] = s[3];
      sq = sqrt(0.5 * (sdev[0] * sdev[0] + sdev[1] * sdev[1] + sdev[2] * sdev[2]) +
                sdev[3] * sdev[3]);
      if (sq > 1e-9 * c) {
        double dl = ndev * sqrt(2.0);
        ncone++;
        ck_assert_double_eq_tol(tr, 3.0 * ap * dl, 1e-9 * dl + 1e-300);
        for (j = 0; j < 4; j++)
          ck_assert(fabs(dev[j] - dl * sdev[j] / (2.0 * sq)) <= 1e-8 * dl);
      } else if (ap > 0.0) {
        napex++;
        ck_assert_double_eq_tol(pm, cc / tan(tu_pst(p)->phi), 1e-9 * c);
        ck_assert(ndev * sqrt(2.0) <= tr / (3.0 * ap) * (1.0 + 1e-9));
      }
      ck_assert_double_eq_tol(k - k0, mat_plastic_shear_strain(res.deps_p), 1e-9 * (k - k0));
    }
  }
  free(p);
  ck_assert_int_gt(nplastic, 6000);
  ck_assert_int_gt(ncone, 3000);
  ck_assert_int_gt(napex, 10);
  ck_assert_int_gt(ntension, 100);
}
END_TEST

START_TEST(test_associated_closest_point)
{
  /* psi = phi: the return is the closest point of the cone in the energy
   * norm; brute force over the meridian of the trial's deviatoric
   * direction (golden section) and over random other directions. */
  tu_rng r = {0x9b05688c2b3e6c1full};
  int i, nret = 0;
  mat_params *p = NULL;
  tu_traps();
  for (i = 0; i < 400; i++) {
    double c = 1.234e4;
    cfg_material m = tu_material("drucker_prager", c, 32.5, 32.5);
    double s0[4] = {0, 0, 0, 0}, sb[4], s[4], deps[4], k = 0.0, al, kk, pb, sbd[4], sqb;
    double lo, hi, dmin, dret;
    unsigned fl = 0;
    mat_result res;
    int j, it;
    free(p); /* the previous state's */
    p = tu_prepare_clear(&m);
    al = dp_alpha(tu_pst(p)->phi);
    kk = dp_k(tu_pst(p)->phi, c);
    tu_random_stress(&r, -9.0 * c, 5.0 * c, sb);
    tu_deps_for(p, s0, sb, deps);
    memcpy(s, s0, sizeof s);
    dp_update(p, s, deps, &k, &fl, &res);
    if (!res.plastic)
      continue;
    nret++;
    pb = (sb[0] + sb[1] + sb[2]) / 3.0;
    for (j = 0; j < 3; j++)
      sbd[j] = sb[j] - pb;
    sbd[3] = sb[3];
    sqb = sqrt(0.5 * (sbd[0] * sbd[0] + sbd[1] * sbd[1] + sbd[2] * sbd[2]) + sbd[3] * sbd[3]);
    dret = 0.0;
    {
      double d[4], e[4];
      for (j = 0; j < 4; j++)
        d[j] = sb[j] - s[j];
      mat_elastic_strain(p, d, e);
      dret = d[0] * e[0] + d[1] * e[1] + d[2] * e[2] + 2.0 * d[3] * e[3];
    }
    /* energy distance from the trial to the surface point at mean stress x
     * along the trial's deviatoric direction: volumetric + deviatoric parts */
#define DP_DIST(x, out)                                                                            \
  do {                                                                                             \
    double rad_ = fmax(kk - 3.0 * al * (x), 0.0);                                                  \
    (out) = 9.0 * (pb - (x)) * (pb - (x)) / (9.0 * p->bulk) + (sqb - rad_) * (sqb - rad_) / p->mu; \
  } while (0)
    lo = pb - 20.0 * c;
    hi = kk / (3.0 * al);
    for (it = 0; it < 200; it++) {
      double x1 = hi - 0.618033988749895 * (hi - lo), x2 = lo + 0.618033988749895 * (hi - lo), d1,
             d2;
      DP_DIST(x1, d1);
      DP_DIST(x2, d2);
      if (d1 < d2)
        hi = x2;
      else
        lo = x1;
    }
    DP_DIST(0.5 * (lo + hi), dmin);
#undef DP_DIST
    ck_assert_msg(fabs(dret - dmin) <= 1e-7 * dmin + 1e-300, "state %d: return %.12g, brute %.12g",
                  i, dret, dmin);
    ck_assert_double_eq_tol((s[0] + s[1] + s[2]) / 3.0, 0.5 * (lo + hi), 1e-5 * c);
    /* other deviatoric directions are farther */
    for (it = 0; it < 200; it++) {
      double dirs[4], q[4], x = tu_uniform(&r, pb - 5.0 * c, kk / (3.0 * al)), nd, rad, d[4], e[4],
                            dq;
      dirs[0] = tu_uniform(&r, -1, 1), dirs[1] = tu_uniform(&r, -1, 1),
      dirs[3] = tu_uniform(&r, -1, 1);
      dirs[2] = -dirs[0] - dirs[1];
      nd = sqrt(0.5 * (dirs[0] * dirs[0] + dirs[1] * dirs[1] + dirs[2] * dirs[2]) +
                dirs[3] * dirs[3]);
      rad = kk - 3.0 * al * x;
      for (j = 0; j < 4; j++)
        q[j] = (j < 3 ? x : 0.0) + rad * dirs[j] / nd;
      for (j = 0; j < 4; j++)
        d[j] = sb[j] - q[j];
      mat_elastic_strain(p, d, e);
      dq = d[0] * e[0] + d[1] * e[1] + d[2] * e[2] + 2.0 * d[3] * e[3];
      ck_assert(dq >= dret * (1.0 - 1e-9));
    }
  }
  free(p);
  ck_assert_int_gt(nret, 200);
}
END_TEST

START_TEST(test_zero_angles_and_apex)
{
  tu_rng r = {0x1f83d9abfb41bd6bull};
  int i;
  tu_traps();
  for (i = 0; i < 3000; i++) {
    double c = 8.765e3;
    cfg_material m = tu_material("drucker_prager", c, (i % 2) ? 0.0 : 26.6, 0.0);
    mat_params *p;
    double s0[4] = {0, 0, 0, 0}, sb[4], s[4], deps[4], k = 0.0;
    unsigned fl = 0;
    mat_result res;
    p = tu_prepare_clear(&m);
    tu_random_stress(&r, -12.0 * c, 6.0 * c, sb);
    if (i % 5 == 0)
      sb[0] = sb[1] = sb[2] = fabs(sb[0]), sb[3] = 0.0;
    tu_deps_for(p, s0, sb, deps);
    memcpy(s, s0, sizeof s);
    dp_update(p, s, deps, &k, &fl, &res);
    ck_assert(isfinite(s[0]) && isfinite(s[1]) && isfinite(s[2]) && isfinite(s[3]) && isfinite(k));
    ck_assert(!res.plastic || fabs(dp_yield(p, s, k, fl)) <= 1e-9 * c);
    if (tu_pst(p)->sin_phi > 0.0 && i % 5 == 0 && sb[0] > c / tan(tu_pst(p)->phi)) {
      ck_assert_double_eq_tol(s[0], c / tan(tu_pst(p)->phi), 1e-9 * c);
      ck_assert_double_eq_tol(s[3], 0.0, 1e-9 * c);
    }
    free(p);
  }
  {
    /* exactly at the apex */
    cfg_material m = tu_material("drucker_prager", 1.1e4, 28.0, 7.0);
    mat_params *p;
    double a, s[4], d[4] = {2e-4, 2e-4, 2e-4, 0.0}, k = 0.0;
    unsigned fl = 0;
    p = tu_prepare_clear(&m);
    a = 1.1e4 / tan(tu_pst(p)->phi);
    s[0] = s[1] = s[2] = a, s[3] = 0.0;
    ck_assert(fabs(dp_yield(p, s, 0.0, 0)) <= 1e-9 * 1.1e4);
    dp_update(p, s, d, &k, &fl, NULL);
    ck_assert_double_eq_tol(s[0], a, 1e-9 * a);
    ck_assert_double_eq_tol(s[2], a, 1e-9 * a);
    free(p);
  }
}
END_TEST

START_TEST(test_compression_matches_mohr_coulomb)
{
  /* The plane-strain match: with psi = phi the DP limit equals MC's
   * 2 c cos(phi) / (1 - sin(phi)) = 34.64 kPa; with psi = 15 it is lower,
   * 34.01 kPa (formula above).  The DP stress approaches its limit as
   * sigma_zz settles, so the limit is read at the end of the path. */
  enum { N = 3000 };
  static double q[N], ea[N], ev[N];
  const double qmc = 2.0 * 1e4 * cos(PI / 6.0) / (1.0 - 0.5);
  int k;
  tu_traps();
  for (k = 0; k < 2; k++) {
    double psi = k ? 30.0 : 15.0, qlim = dp_collapse(1e4, 30.0, psi), rate, rate_th;
    cfg_material m = tu_material("drucker_prager", 1e4, 30.0, psi);
    sphsoil_point *pt;
    int i;
    ck_assert_int_eq(point_create_from_cfg(&m, &pt), SPHSOIL_OK);
    cfg_material_clear(&m); /* the point has its copy */
    ck_assert_int_eq(tu_compression(pt, 1.37e-5, N, q, ea, ev), SPHSOIL_OK);
    rate = (ev[N - 1] - ev[N - 301]) / (ea[N - 1] - ea[N - 301]);
    rate_th = 2.0 * sin(psi * PI / 180.0) / (1.0 - sin(psi * PI / 180.0));
    ck_assert_msg(fabs(q[N - 1] / qlim - 1.0) <= 0.005, "psi %g: q %.9g, collapse %.9g", psi,
                  q[N - 1], qlim);
    ck_assert(fabs(rate / rate_th - 1.0) <= 0.01);
    for (i = 0; i < N; i++)
      ck_assert(q[i] <= qlim * (1.0 + 1e-9)); /* the limit is approached from below */
    if (k)
      ck_assert_msg(fabs(q[N - 1] / qmc - 1.0) <= 0.005, "associated DP %.9g vs MC %.9g", q[N - 1],
                    qmc);
    else
      ck_assert(q[N - 1] < qmc * 0.99); /* non-associated DP is weaker in plane strain */
    /* measured: the limits to 1e-9, the rates to 1e-8 */
    ck_assert(fabs(q[N - 1] / qlim - 1.0) <= 1e-6);
    sphsoil_point_destroy(pt);
  }
  ck_assert_double_eq_tol(dp_collapse(1e4, 30.0, 30.0), qmc, 1e-9 * qmc);
}
END_TEST

START_TEST(test_softening_and_tension)
{
  enum { N = 2600 };
  static double q[N], ea[N], ev[N];
  const int ctl[4] = {1, 0, 0, 1};
  const double tg[4] = {0, 0, 0, 0}, d[4] = {0.0, 1.37e-5, 0.0, 0.0}, t = 3.7e3;
  int sudden;
  tu_traps();
  for (sudden = 0; sudden < 2; sudden++) {
    cfg_material m = tu_material("drucker_prager", 1e4, 30.0, 15.0);
    sphsoil_point *pt;
    double qres = dp_collapse(2.385e3, 30.0, 15.0);
    tu_strength(&m)->c_res = 2.385e3;
    tu_strength(&m)->softening_strain = sudden ? 0.0 : 0.0173;
    ck_assert_int_eq(point_create_from_cfg(&m, &pt), SPHSOIL_OK);
    cfg_material_clear(&m); /* the point has its copy */
    ck_assert_int_eq(tu_compression(pt, 1.37e-5, N, q, ea, ev), SPHSOIL_OK);
    ck_assert_msg(fabs(q[N - 1] / qres - 1.0) <= 0.005, "final %.9g, residual %.9g", q[N - 1],
                  qres);
    ck_assert(pt->kappa > (sudden ? 0.0 : 0.0173));
    sphsoil_point_destroy(pt);
  }
  {
    cfg_material m = tu_material("drucker_prager", 1e4, 30.0, 15.0);
    sphsoil_point *pt;
    double s[4], smax = 0.0;
    int i;
    tu_strength(&m)->tensile_strength = t;
    ck_assert_int_eq(point_create_from_cfg(&m, &pt), SPHSOIL_OK);
    cfg_material_clear(&m); /* the point has its copy */
    for (i = 0; i < 600; i++) {
      ck_assert_int_eq(sphsoil_point_step(pt, d, ctl, tg, s), SPHSOIL_OK);
      smax = fmax(smax, s[1]);
    }
    ck_assert(smax <= t * (1.0 + 1e-9));
    ck_assert_double_eq_tol(s[1], t, 1e-9 * t);
    ck_assert(pt->flags & MAT_FLAG_TENSION);
    sphsoil_point_destroy(pt);
  }
}
END_TEST

START_TEST(test_nonfinite_input)
{
  /* the update refuses non-finite input (-1) instead of spreading NaN */
  cfg_material m = tu_material("drucker_prager", 1e4, 30.0, 15.0);
  mat_params *p;
  double s[4] = {0, 0, 0, 0}, d[4] = {0.0, INFINITY, 0.0, 0.0}, k = 0.0;
  unsigned fl = 0;
  tu_traps();
  p = tu_prepare_clear(&m);
  ck_assert_ptr_nonnull(p);
  ck_assert_int_eq(dp_update(p, s, d, &k, &fl, NULL), -1);
  d[1] = 0.0, s[2] = NAN;
  ck_assert_int_eq(dp_update(p, s, d, &k, &fl, NULL), -1);
  free(p);
}
END_TEST

static Suite *dp_suite(void)
{
  Suite *s = suite_create("drucker_prager");
  TCase *tc = tcase_create("core");
  tcase_set_timeout(tc, 120);
  tcase_add_test(tc, test_constants);
  tcase_add_test(tc, test_random_returns);
  tcase_add_test(tc, test_associated_closest_point);
  tcase_add_test(tc, test_zero_angles_and_apex);
  tcase_add_test(tc, test_compression_matches_mohr_coulomb);
  tcase_add_test(tc, test_softening_and_tension);
  tcase_add_test(tc, test_nonfinite_input);
  suite_add_tcase(s, tc);
  return s;
}

int main(void)
{
  return tu_run_suite(dp_suite()) ? EXIT_FAILURE : EXIT_SUCCESS;
}
