/*
 * test_point.c -- the single material point driver (lib/point.c):
 * mixed control against closed-form elasticity, bookkeeping, and every
 * error code it can return.  (sphsoil_point_create, which parses JSON with
 * lib/case_parse.c, is exercised once the case parser is on this branch; these
 * tests use point_create_from_cfg.)
 */
#define _GNU_SOURCE
#include <check.h>
#include <math.h>
#include <stdlib.h>

#include "mat_testutil.h"
#include "testutil.h"

START_TEST(test_create_errors)
{
  cfg_material m = tu_material("mohr_coulomb", 1e4, 30.0, 15.0);
  sphsoil_point *pt = (sphsoil_point *)&m; /* must be reset to NULL */
  tu_traps();
  ck_assert_int_eq(point_create_from_cfg(&m, NULL), SPHSOIL_ERR_ARG);
  ck_assert_int_eq(point_create_from_cfg(NULL, &pt), SPHSOIL_ERR_ARG);
  ck_assert_ptr_null(pt);
  m.poisson = 0.5;
  ck_assert_int_eq(point_create_from_cfg(&m, &pt), SPHSOIL_ERR_ARG);
  ck_assert_ptr_null(pt);
  m.poisson = 0.3, m.young = -1.0;
  ck_assert_int_eq(point_create_from_cfg(&m, &pt), SPHSOIL_ERR_ARG);
  m.young = 1e7, m.model = NULL;
  ck_assert_int_eq(point_create_from_cfg(&m, &pt), SPHSOIL_ERR_ARG);
  m.model = models_find("elastic"); /* a block that is not the model's */
  ck_assert_int_eq(point_create_from_cfg(&m, &pt), SPHSOIL_ERR_ARG);
  ck_assert_ptr_null(pt);
  cfg_material_clear(&m);
  sphsoil_point_destroy(NULL);
  ck_assert_ptr_nonnull(sphsoil_point_errmsg(NULL));
  ck_assert(isnan(sphsoil_point_yield(NULL)));
}
END_TEST

START_TEST(test_elastic_mixed_control)
{
  /* plane-strain uniaxial stress (sigma_xx = sigma_xy = 0, eps_zz = 0):
   * sigma_yy = E / (1 - nu^2) eps_yy, sigma_zz = nu sigma_yy,
   * eps_xx = -nu (1 + nu) / E sigma_yy */
  cfg_material m = tu_material("elastic", 0.0, 0.0, 0.0);
  sphsoil_point *pt;
  const int ctl[4] = {1, 0, 0, 1};
  const double tg[4] = {0.0, 0.0, 0.0, 0.0}, d[4] = {0.3, -1.234e-4, 0.0, 0.7};
  double s[4], e[4], ep[4], k, E = 1.7e7, nu = 0.2345;
  tu_traps();
  m.young = E, m.poisson = nu;
  ck_assert_int_eq(point_create_from_cfg(&m, &pt), SPHSOIL_OK);
  cfg_material_clear(&m); /* the point has its copy */
  ck_assert_int_eq(sphsoil_point_step(pt, d, ctl, tg, s), SPHSOIL_OK);
  ck_assert_double_eq_tol(s[1], -E / (1 - nu * nu) * 1.234e-4, 1e-9);
  ck_assert_double_eq_tol(s[2], nu * s[1], 1e-9);
  ck_assert(fabs(s[0]) <= 1e-10 && fabs(s[3]) <= 1e-10);
  ck_assert_int_eq(pt->last_iterations, 0); /* the elastic predictor is exact */
  ck_assert_int_eq(sphsoil_point_get_strain(pt, e, ep, &k), SPHSOIL_OK);
  ck_assert_double_eq_tol(e[0], -nu * (1 + nu) / E * s[1], 1e-15);
  ck_assert_double_eq_tol(e[1], -1.234e-4, 1e-18);
  ck_assert(e[2] == 0.0 && ep[0] == 0.0 && k == 0.0);
  ck_assert(sphsoil_point_yield(pt) == 0.0);
  sphsoil_point_destroy(pt);
}
END_TEST

START_TEST(test_full_stress_and_strain_control)
{
  cfg_material m = tu_material("mohr_coulomb", 1.11e4, 28.0, 9.0);
  sphsoil_point *pt;
  const int all[4] = {1, 1, 1, 1};
  const double tg[4] = {-2.1e4, -3.3e4, -2.6e4, 1.7e3}, z[4] = {0, 0, 0, 0};
  double s[4], e[4], ce[4];
  int i;
  tu_traps();
  ck_assert_int_eq(point_create_from_cfg(&m, &pt), SPHSOIL_OK);
  cfg_material_clear(&m); /* the point has its copy */
  /* all stress-controlled, elastic: eps = C^-1 sigma */
  ck_assert_int_eq(sphsoil_point_step(pt, z, all, tg, s), SPHSOIL_OK);
  sphsoil_point_get_strain(pt, e, NULL, NULL);
  mat_elastic_strain(pt->par, tg, ce);
  for (i = 0; i < 4; i++) {
    ck_assert_double_eq_tol(s[i], tg[i], 1e-10 * 3.3e4);
    ck_assert_double_eq_tol(e[i], ce[i], 1e-15);
  }
  /* all strain-controlled (NULL control) */
  ck_assert_int_eq(sphsoil_point_step(pt, ce, NULL, NULL, s), SPHSOIL_OK);
  for (i = 0; i < 4; i++)
    ck_assert_double_eq_tol(s[i], 2.0 * tg[i], 1e-9 * 3.3e4);
  sphsoil_point_destroy(pt);
}
END_TEST

START_TEST(test_plastic_bookkeeping)
{
  /* after a plastic compression path from zero stress:
   * eps = C^-1 sigma + eps_p and kappa grows */
  enum { N = 400 };
  static double q[N], ea[N], ev[N];
  int integ;
  tu_traps();
  for (integ = 0; integ < 2; integ++) {
    cfg_material m = tu_material("mohr_coulomb", 1e4, 30.0, 15.0);
    sphsoil_point *pt;
    double s[4], e[4], ep[4], ee[4], k;
    int i;
    tu_mc(&m)->integration = (mc_integration)integ;
    ck_assert_int_eq(point_create_from_cfg(&m, &pt), SPHSOIL_OK);
    cfg_material_clear(&m); /* the point has its copy */
    ck_assert_int_eq(tu_compression(pt, 2.3e-5, N, q, ea, ev), SPHSOIL_OK);
    sphsoil_point_get_stress(pt, s);
    sphsoil_point_get_strain(pt, e, ep, &k);
    mat_elastic_strain(pt->par, s, ee);
    for (i = 0; i < 4; i++)
      ck_assert_double_eq_tol(e[i], ee[i] + ep[i], 1e-12);
    ck_assert(k > 0.0 && (pt->flags & MAT_FLAG_FAILED) && (pt->flags & MAT_FLAG_PLASTIC));
    ck_assert(fabs(sphsoil_point_yield(pt)) <= 1e-9 * 1e4);
    ck_assert_int_le(pt->last_iterations, 5);
    sphsoil_point_destroy(pt);
  }
}
END_TEST

/* Softening completes at the documented plastic shear strain: a simple
 * shear (only eps_xy imposed) from an isotropic -50 kPa keeps the normal
 * stresses and makes every plastic increment a pure shear, so gamma_p =
 * 2 eps_p,xy exactly; the shear stress on the Mohr-Coulomb surface (psi =
 * 0) is tau = c(gamma_p) cos phi + 50 kPa sin phi, and c reaches c_r when
 * gamma_p reaches softening_strain = 0.0173, for both integrations. */
START_TEST(test_softening_completes_at_gamma_p)
{
  const double c = 1.13e4, cr = 2.1e3, gr = 0.0173, p0 = -5.0e4, phi = 30.0 * M_PI / 180.0;
  const double dg = 1.1e-5; /* engineering shear strain per step */
  int integ;
  tu_traps();
  for (integ = 0; integ < 2; integ++) {
    cfg_material m = tu_material("mohr_coulomb", c, 30.0, 0.0);
    sphsoil_point *pt;
    double s0[4] = {p0, p0, p0, 0.0}, de[4] = {0.0, 0.0, 0.0, 0.5 * dg}, s[4], e[4], ep[4], k;
    double half = NAN, done = NAN;
    int i, plastic = 0;
    tu_mc(&m)->integration = (mc_integration)integ;
    tu_strength(&m)->c_res = cr, tu_strength(&m)->softening_strain = gr;
    ck_assert_int_eq(point_create_from_cfg(&m, &pt), SPHSOIL_OK);
    cfg_material_clear(&m);
    ck_assert_int_eq(sphsoil_point_set_stress(pt, s0), SPHSOIL_OK);
    for (i = 0; i < 4000; i++) {
      ck_assert_int_eq(sphsoil_point_step(pt, de, NULL, NULL, s), SPHSOIL_OK);
      sphsoil_point_get_strain(pt, e, ep, &k);
      /* normal stresses untouched, the plastic strain a pure shear */
      ck_assert_double_eq_tol(s[0], p0, 1e-6);
      ck_assert_double_eq_tol(s[1], p0, 1e-6);
      ck_assert_double_eq_tol(s[2], p0, 1e-6);
      ck_assert_double_eq_tol(ep[0], 0.0, 1e-12);
      ck_assert_double_eq_tol(ep[1], 0.0, 1e-12);
      /* kappa is gamma_p (the tangent integration's kappa follows its
       * multiplier: within 1e-4 of the plastic strain) */
      ck_assert_msg(fabs(k - 2.0 * ep[3]) <= (integ ? 1e-4 * k : 1e-12),
                    "integration %d, step %d: kappa %.12g, 2 eps_p,xy %.12g", integ, i, k,
                    2 * ep[3]);
      if (k > 0.0) {
        const double cg = k >= gr ? cr : cr + (c - cr) * (1.0 - k / gr);
        ck_assert_msg(fabs(s[3] - (cg * cos(phi) - p0 * sin(phi))) < 1e-7 * c,
                      "integration %d, step %d: kappa %.9g, tau %.9g Pa, c(kappa) gives %.9g",
                      integ, i, k, s[3], cg * cos(phi) - p0 * sin(phi));
        plastic++;
        if (isnan(half) && k >= 0.5 * gr)
          half = s[3];
        if (isnan(done) && k >= gr)
          done = s[3];
      }
    }
    ck_assert_int_gt(plastic, 1000);
    ck_assert(k > 1.5 * gr);
    /* half way the cohesion is (c + c_r) / 2 (within a step), at gamma_p =
     * softening_strain and after it c_r */
    ck_assert_double_eq_tol(half, 0.5 * (c + cr) * cos(phi) - p0 * sin(phi),
                            (c - cr) * dg / gr * 2);
    ck_assert_double_eq_tol(done, cr * cos(phi) - p0 * sin(phi), 1e-7 * c);
    ck_assert_double_eq_tol(s[3], cr * cos(phi) - p0 * sin(phi), 1e-7 * c);
    sphsoil_point_destroy(pt);
  }
}
END_TEST

/* The dilatancy cut-off: simple shear under constant normal stresses
 * (sigma_xx = sigma_yy = -50 kPa controlled, eps_zz = 0, eps_xy imposed)
 * with psi = 12 deg dilates at deps_v = sin psi dgamma_p (plane returns)
 * until the plastic volumetric strain reaches critical_dilation = 0.0041,
 * then shears at constant volume; without the key it dilates on. */
START_TEST(test_dilatancy_cutoff)
{
  const double p0 = -5.0e4, psi = 12.0, ecr = 0.0041, dg = 1.1e-5;
  const double sp = sin(psi * M_PI / 180.0);
  const int ctl[4] = {1, 1, 0, 0};
  const double target[4] = {p0, p0, 0.0, 0.0}, de[4] = {0.0, 0.0, 0.0, 0.5 * dg};
  int cut, integ;
  tu_traps();
  for (integ = 0; integ < 2; integ++)
    for (cut = 0; cut < 2; cut++) {
      cfg_material m = tu_material("mohr_coulomb", 5.3e3, 30.0, psi);
      sphsoil_point *pt;
      double s0[4] = {p0, p0, p0, 0.0}, s[4], e[4], ep[4], k = 0.0, ev = 0.0, kcut = NAN;
      int i;
      tu_mc(&m)->integration = (mc_integration)integ;
      tu_mc(&m)->critical_dilation = cut ? ecr : 0.0;
      ck_assert_int_eq(point_create_from_cfg(&m, &pt), SPHSOIL_OK);
      cfg_material_clear(&m);
      ck_assert_int_eq(sphsoil_point_set_stress(pt, s0), SPHSOIL_OK);
      for (i = 0; i < 4000; i++) {
        const double kprev = k;
        ck_assert_int_eq(sphsoil_point_step(pt, de, ctl, target, s), SPHSOIL_OK);
        sphsoil_point_get_strain(pt, e, ep, &k);
        ev = ep[0] + ep[1] + ep[2];
        if (!cut || kprev * sp < ecr)
          ck_assert_msg(fabs(ev - sp * k) <= (integ ? 1e-4 : 1e-9) * sp * k + 1e-15,
                        "integration %d, step %d: eps_v,p %.9g, sin psi kappa %.9g", integ, i, ev,
                        sp * k);
        else {
          if (isnan(kcut))
            kcut = kprev;
          /* past the cut-off: no more dilation, by more than one step's */
          ck_assert_msg(ev >= ecr - 1e-12 && ev <= ecr + 1.01 * sp * dg,
                        "integration %d, step %d: eps_v,p %.9g past the cut-off %.9g", integ, i, ev,
                        ecr);
        }
      }
      ck_assert(k > 1.5 * ecr / sp);
      if (cut) {
        ck_assert_double_eq_tol(kcut * sp, ecr, 1.01 * sp * dg);
        ck_assert_double_eq_tol(ev, ecr, 1.01 * sp * dg);
      } else
        ck_assert_double_eq_tol(ev, sp * k, (integ ? 1e-4 : 1e-9) * ev); /* dilating on */
      sphsoil_point_destroy(pt);
    }
}
END_TEST

START_TEST(test_step_errors)
{
  cfg_material m = tu_material("mohr_coulomb", 1e4, 30.0, 15.0);
  sphsoil_point *pt;
  const int ctl[4] = {1, 0, 0, 1}, yy[4] = {0, 1, 0, 0};
  const double z[4] = {0, 0, 0, 0}, nan4[4] = {0.0, NAN, 0.0, 0.0};
  double tg[4] = {0, 0, 0, 0}, s[4], s0[4] = {-1e3, -2e3, -1.5e3, 0.0}, s1[4], e1[4];
  tu_traps();
  tu_strength(&m)->tensile_strength = 3.7e3;
  ck_assert_int_eq(point_create_from_cfg(&m, &pt), SPHSOIL_OK);
  cfg_material_clear(&m); /* the point has its copy */
  ck_assert_int_eq(sphsoil_point_step(NULL, z, NULL, NULL, s), SPHSOIL_ERR_ARG);
  ck_assert_int_eq(sphsoil_point_step(pt, NULL, NULL, NULL, s), SPHSOIL_ERR_ARG);
  ck_assert_ptr_nonnull(strstr(sphsoil_point_errmsg(pt), "deps"));
  fedisableexcept(FE_INVALID); /* NaN inputs on purpose */
  ck_assert_int_eq(sphsoil_point_step(pt, nan4, NULL, NULL, s), SPHSOIL_ERR_ARG);
  ck_assert_ptr_nonnull(strstr(sphsoil_point_errmsg(pt), "not finite"));
  ck_assert_int_eq(sphsoil_point_set_stress(pt, nan4), SPHSOIL_ERR_ARG);
  tg[1] = INFINITY;
  ck_assert_int_eq(sphsoil_point_step(pt, z, yy, tg, s), SPHSOIL_ERR_ARG);
  ck_assert_ptr_nonnull(strstr(sphsoil_point_errmsg(pt), "sigma_yy"));
  tg[1] = 0.0;
  feenableexcept(FE_INVALID);
  ck_assert_int_eq(sphsoil_point_step(pt, z, ctl, NULL, s), SPHSOIL_ERR_ARG);
  ck_assert_int_eq(sphsoil_point_set_stress(pt, NULL), SPHSOIL_ERR_ARG);
  ck_assert_int_eq(sphsoil_point_set_stress(NULL, s0), SPHSOIL_ERR_ARG);
  ck_assert_int_eq(sphsoil_point_get_stress(pt, NULL), SPHSOIL_ERR_ARG);
  ck_assert_int_eq(sphsoil_point_get_stress(NULL, s), SPHSOIL_ERR_ARG);
  ck_assert_int_eq(sphsoil_point_get_strain(NULL, NULL, NULL, NULL), SPHSOIL_ERR_ARG);
  /* set/get */
  ck_assert_int_eq(sphsoil_point_set_stress(pt, s0), SPHSOIL_OK);
  ck_assert_str_eq(sphsoil_point_errmsg(pt), "");
  ck_assert_int_eq(sphsoil_point_get_stress(pt, s), SPHSOIL_OK);
  ck_assert(s[0] == s0[0] && s[1] == s0[1] && s[2] == s0[2] && s[3] == s0[3]);
  ck_assert(sphsoil_point_yield(pt) < 0.0);
  /* an unreachable target: sigma_yy = 2 sigma_t under the cut-off */
  sphsoil_point_get_strain(pt, e1, NULL, NULL);
  tg[1] = 7.4e3;
  ck_assert_int_eq(sphsoil_point_step(pt, z, yy, tg, s), SPHSOIL_ERR_MATERIAL);
  ck_assert_ptr_nonnull(strstr(sphsoil_point_errmsg(pt), "did not converge"));
  ck_assert_ptr_nonnull(strstr(sphsoil_point_errmsg(pt), "sigma_yy"));
  /* the state is unchanged after a failed step */
  sphsoil_point_get_stress(pt, s1);
  ck_assert(s1[0] == s0[0] && s1[1] == s0[1] && s1[2] == s0[2] && s1[3] == s0[3]);
  sphsoil_point_get_strain(pt, s1, NULL, NULL);
  ck_assert(s1[1] == e1[1]);
  /* and a reachable one works afterwards */
  tg[1] = 3.0e3;
  ck_assert_int_eq(sphsoil_point_step(pt, z, yy, tg, s), SPHSOIL_OK);
  ck_assert_double_eq_tol(s[1], 3.0e3, 1e-10 * 3.0e3);
  ck_assert_str_eq(sphsoil_point_errmsg(pt), "");
  sphsoil_point_destroy(pt);
}
END_TEST

static Suite *point_suite(void)
{
  Suite *s = suite_create("point");
  TCase *tc = tcase_create("core");
  tcase_add_test(tc, test_create_errors);
  tcase_add_test(tc, test_elastic_mixed_control);
  tcase_add_test(tc, test_full_stress_and_strain_control);
  tcase_add_test(tc, test_plastic_bookkeeping);
  tcase_add_test(tc, test_softening_completes_at_gamma_p);
  tcase_add_test(tc, test_dilatancy_cutoff);
  tcase_add_test(tc, test_step_errors);
  suite_add_tcase(s, tc);
  return s;
}

int main(void)
{
  return tu_run_suite(point_suite()) ? EXIT_FAILURE : EXIT_SUCCESS;
}
