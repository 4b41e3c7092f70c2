/*
 * test_fos.c -- the failure searches (lib/fos.c, sphsoil_fos_*): the
 * factor of safety by strength reduction against the critical height of a
 * vertical cut, and Bishop's simplified method (lib/bishop.c) against
 * Taylor's slip circle and the infinite slope.  docs/design.md
 * section 2.20.
 */
#define _GNU_SOURCE /* feenableexcept */
#include <check.h>
#include <cjson/cJSON.h>
#include <fenv.h>
#include <hdf5.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "bishop.h"
#include "fos.h"
#include "h5util.h"
#include "sphsoil.h"
#include "testutil.h"

/* cases/vertical_cut.json at dx = 0.1 m (10 particles over the height):
 * c = 6800 Pa, phi = 0, rho = 2000 kg/m^3, H = 1 m; the paper formulation,
 * whose coarse search settles in few trials: the search's mechanics.  The
 * critical height itself is tested on the case file (dx 0.05 m, the
 * default formulation: at dx 0.1 m it reads gamma H / c = 4.00, +5.9 %, at
 * 0.05 m 3.90, +3.3 %). */
static const char cut_json[] =
    "{\"schema_version\": 1, \"name\": \"cut_coarse\", \"description\": \"coarse vertical cut\","
    " \"lattice\": {\"dx\": 0.1, \"offset\": [0.05, 0.05], \"h_over_dx\": 1.5},"
    " \"numerics\": {\"formulation\": \"paper\", \"density\": \"continuity\", \"hourglass\": 3},"
    " \"materials\": [{\"name\": \"clay\", \"model\": \"mohr_coulomb\", \"density\": 2000,"
    "   \"young\": 5.0e6, \"poisson\": 0.3, \"cohesion\": 6800, \"friction_angle\": 0,"
    "   \"dilatancy_angle\": 0}],"
    " \"bodies\": ["
    "  {\"name\": \"soil\", \"material\": \"clay\", \"kind\": \"soil\","
    "   \"shape\": {\"type\": \"rectangle\", \"min\": [0, 0], \"max\": [2.5, 1.0]}},"
    "  {\"name\": \"base\", \"material\": \"clay\", \"kind\": \"fixed\","
    "   \"shape\": {\"type\": \"rectangle\", \"min\": [-1.0, -0.3], \"max\": [2.8, 0]}},"
    "  {\"name\": \"wall\", \"material\": \"clay\", \"kind\": \"fixed\","
    "   \"shape\": {\"type\": \"rectangle\", \"min\": [2.5, 0], \"max\": [2.8, 1.0]}}],"
    " \"stages\": [{\"name\": \"gravity\", \"duration\": 3.0, \"gravity\": [0, -9.81],"
    "   \"ramp\": 0.3, \"damping\": {\"type\": \"viscous\", \"coefficient\": 50},"
    "   \"until\": {\"kinetic_energy_ratio\": 1e-4, \"min_duration\": 0.5},"
    "   \"output\": {\"frame_interval\": 0.5}}]}";

/* cases/slope_cphi.json at dx = 0.1 m: a 1 m high 1:1 slope, c = 1500 Pa,
 * phi = 30 deg, psi = 0. */
static const char slope_json[] =
    "{\"schema_version\": 1, \"name\": \"slope_coarse\", \"description\": \"coarse slope\","
    " \"lattice\": {\"dx\": 0.1, \"offset\": [0.05, 0.05], \"h_over_dx\": 1.5},"
    " \"numerics\": {\"density\": \"continuity\", \"hourglass\": 3},"
    " \"materials\": [{\"name\": \"soil\", \"model\": \"mohr_coulomb\", \"density\": 2000,"
    "   \"young\": 5.0e6, \"poisson\": 0.3, \"cohesion\": 1500, \"friction_angle\": 30,"
    "   \"dilatancy_angle\": 0}],"
    " \"bodies\": ["
    "  {\"name\": \"slope\", \"material\": \"soil\", \"kind\": \"soil\", \"shape\":"
    "   {\"type\": \"polygon\", \"vertices\": [[0, 0], [3, 0], [3, 1], [1, 1]]}},"
    "  {\"name\": \"base\", \"material\": \"soil\", \"kind\": \"fixed\","
    "   \"shape\": {\"type\": \"rectangle\", \"min\": [-1.0, -0.3], \"max\": [3.3, 0]}},"
    "  {\"name\": \"wall\", \"material\": \"soil\", \"kind\": \"fixed\","
    "   \"shape\": {\"type\": \"rectangle\", \"min\": [3.0, 0], \"max\": [3.3, 1.0]}}],"
    " \"stages\": [{\"name\": \"gravity\", \"duration\": 3.0, \"gravity\": [0, -9.81],"
    "   \"ramp\": 0.3, \"damping\": {\"type\": \"viscous\", \"coefficient\": 50},"
    "   \"until\": {\"kinetic_energy_ratio\": 1e-4, \"min_duration\": 0.5}}]}";

/* The slope of slope_json in Bishop's terms. */
static const double slope_surface[6] = {0.0, 0.0, 1.0, 1.0, 3.0, 1.0};

START_TEST(strength_reduction_of_the_document)
{
  cJSON *doc = cJSON_Parse(
      "{\"materials\": [{\"name\": \"a\", \"model\": \"elastic\", \"young\": 1e7},"
      " {\"name\": \"b\", \"model\": \"mohr_coulomb\", \"cohesion\": 6800, \"residual_cohesion\":"
      " 2000, \"tensile_strength\": 1200, \"friction_angle\": 30, \"dilatancy_angle\": 10,"
      " \"young\": 1e7}]}");
  ck_assert_ptr_nonnull(doc);
  const double F = 1.37;
  ck_assert_int_eq(fos_reduce_strength(doc, F), 1);
  cJSON *m = cJSON_GetArrayItem(cJSON_GetObjectItem(doc, "materials"), 1);
  const double d2r = M_PI / 180.0;
  ck_assert_double_eq_tol(cJSON_GetObjectItem(m, "cohesion")->valuedouble, 6800 / F, 1e-9);
  ck_assert_double_eq_tol(cJSON_GetObjectItem(m, "residual_cohesion")->valuedouble, 2000 / F, 1e-9);
  ck_assert_double_eq_tol(cJSON_GetObjectItem(m, "tensile_strength")->valuedouble, 1200 / F, 1e-9);
  ck_assert_double_eq_tol(tan(cJSON_GetObjectItem(m, "friction_angle")->valuedouble * d2r),
                          tan(30 * d2r) / F, 1e-12);
  ck_assert_double_eq_tol(tan(cJSON_GetObjectItem(m, "dilatancy_angle")->valuedouble * d2r),
                          tan(10 * d2r) / F, 1e-12);
  ck_assert_double_eq(cJSON_GetObjectItem(m, "young")->valuedouble, 1e7);
  cJSON *e = cJSON_GetArrayItem(cJSON_GetObjectItem(doc, "materials"), 0);
  ck_assert_ptr_null(cJSON_GetObjectItem(e, "cohesion"));
  cJSON_Delete(doc);
}
END_TEST

/* The vertical cut of cut_json in Bishop's terms. */
static const double cut_surface[4] = {0.0, 1.0, 2.5, 1.0};

START_TEST(bishop_vertical_cut_is_taylors_circle)
{
  feenableexcept(FE_DIVBYZERO | FE_INVALID | FE_OVERFLOW);
  /* phi = 0: Taylor's (1937) toe circle, stability number c / (gamma H) =
   * 0.261, gamma H_c / c = 3.83 */
  const double gamma = 2000 * 9.81, c = 6800;
  bishop_slope s = {cut_surface, 2, 0.0, 0.0, gamma, c, 0.0, 0.0};
  double circ[3];
  const double F = bishop_search(&s, -2.0, 2.0, 0.1, 4.0, 30, circ);
  const double n_crit = gamma * 1.0 / (c / F);
  ck_assert_msg(fabs(n_crit - 3.83) <= 0.01 * 3.83, "gamma H / c = %.4f (circle %g %g %g)", n_crit,
                circ[0], circ[1], circ[2]);
  /* the critical circle passes through the toe */
  ck_assert_double_eq_tol(circ[1] - sqrt(circ[2] * circ[2] - circ[0] * circ[0]), 0.0, 0.02);
  fedisableexcept(FE_ALL_EXCEPT);
}
END_TEST

START_TEST(bishop_cohesionless_slope_is_the_infinite_slope)
{
  feenableexcept(FE_DIVBYZERO | FE_INVALID | FE_OVERFLOW);
  /* c = 0: the critical circle is a shallow slide parallel to the slope,
   * F -> tan(phi) / tan(beta) (the infinite slope); slope 1:2, phi = 30,
   * 4 m high on a 2 m deep foundation */
  const double surf[8] = {-6.0, 0.0, 0.0, 0.0, 8.0, 4.0, 14.0, 4.0};
  bishop_slope s = {surf, 4, -6.0, -2.0, 19000.0, 0.0, 30.0, 0.0};
  const double F = bishop_search(&s, -4.0, 12.0, 0.5, 16.0, 30, NULL);
  const double inf = tan(30.0 * M_PI / 180.0) / 0.5;
  ck_assert_msg(fabs(F - inf) <= 0.02 * inf, "F %.5f, infinite slope %.5f", F, inf);
  /* a horizontal pseudo-static force toward the toe lowers it; the
   * infinite slope with k_h: F = (1 - k tan b) tan(phi) / (tan b + k) */
  s.k_h = 0.1;
  const double Fk = bishop_search(&s, -4.0, 12.0, 0.5, 16.0, 30, NULL);
  const double infk = (1.0 - 0.1 * 0.5) * tan(30.0 * M_PI / 180.0) / (0.5 + 0.1);
  ck_assert_msg(fabs(Fk - infk) <= 0.02 * infk, "F %.5f, infinite slope %.5f", Fk, infk);
  fedisableexcept(FE_ALL_EXCEPT);
}
END_TEST

/* The factor_of_safety attribute of a kept result file. */
static double fos_attr(const char *path)
{
  hid_t file = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
  ck_assert(file >= 0);
  double fa = 0;
  hid_t a = H5Aopen(file, "factor_of_safety", H5P_DEFAULT);
  ck_assert(a >= 0);
  ck_assert(H5Aread(a, H5T_NATIVE_DOUBLE, &fa) >= 0);
  H5Aclose(a);
  H5Fclose(file);
  return fa;
}

/* The search attribute of a kept result file, parsed (caller deletes). */
static cJSON *search_attr(const char *path)
{
  hid_t file = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
  ck_assert(file >= 0);
  char *js = NULL;
  ck_assert_int_eq(h5util_read_string_attr(file, "search", &js), 0);
  H5Fclose(file);
  cJSON *doc = cJSON_Parse(js);
  ck_assert_msg(doc != NULL, "the search attribute is not JSON: %s", js);
  free(js);
  return doc;
}

/* The duration check (sphsoil_fos_check_duration): the yield acceleration
 * of the coarse slope within 0.05 m/s^2 with 3 s settling stages is 2.24
 * m/s^2, but its lowest failing trial settles when the stage runs 6 s (the
 * slope creeps for longer the nearer k is to the limit), which the check
 * reports; a coarse search whose failing trial is far above the limit
 * still fails.  The result file's search attribute records the check. */
START_TEST(duration_check)
{
  for (int coarse = 0; coarse < 2; coarse++) {
    sphsoil_case *c = tu_case_json(slope_json);
    sphsoil_fos *f = NULL;
    ck_assert_int_eq(sphsoil_fos_create(c, SPHSOIL_SEARCH_ACCELERATION, &f, NULL, 0), SPHSOIL_OK);
    sphsoil_case_destroy(c);
    char *out = tu_tmpname(".h5");
    ck_assert_int_eq(sphsoil_fos_set_output(f, out), SPHSOIL_OK);
    ck_assert_int_eq(sphsoil_fos_set_tolerance(f, coarse ? 5.0 : 0.05), SPHSOIL_OK);
    int fails = -1;
    ck_assert_int_eq(sphsoil_fos_check_duration(f, 2.0, &fails), SPHSOIL_ERR_STATE);
    ck_assert_int_eq(sphsoil_fos_run(f), SPHSOIL_OK);
    double k, lo, hi;
    ck_assert_int_eq(sphsoil_fos_result(f, &k, &lo, &hi), SPHSOIL_OK);
    ck_assert_int_eq(sphsoil_fos_check_duration(f, 1.0, &fails), SPHSOIL_ERR_ARG);
    ck_assert_int_eq(sphsoil_fos_duration_check(f, NULL, NULL, NULL, NULL, NULL),
                     SPHSOIL_ERR_STATE);
    ck_assert_int_eq(sphsoil_fos_check_duration(f, 2.0, &fails), SPHSOIL_OK);
    double cv, cf;
    int cfailed;
    const char *why;
    ck_assert_int_eq(sphsoil_fos_duration_check(f, &cv, &cf, &cfailed, NULL, &why), SPHSOIL_OK);
    printf("duration check: k_y in [%g, %g] with 3 s stages; k = %g with 6 s stages: %s (%s)\n", lo,
           hi, cv, cfailed ? "fails" : "settles", why);
    ck_assert_double_eq(cv, hi);
    ck_assert_double_eq(cf, 2.0);
    ck_assert_int_eq(cfailed, fails);
    ck_assert_int_eq(fails, coarse ? 1 : 0);
    if (!coarse)
      ck_assert_msg(hi < 2.3, "k_y bracket [%g, %g]", lo, hi);
    cJSON *doc = search_attr(out);
    cJSON *dc = cJSON_GetObjectItem(doc, "duration_check");
    ck_assert_ptr_nonnull(dc);
    ck_assert_double_eq(cJSON_GetObjectItem(dc, "value")->valuedouble, hi);
    ck_assert(cJSON_IsBool(cJSON_GetObjectItem(dc, "failed")) &&
              cJSON_IsTrue(cJSON_GetObjectItem(dc, "failed")) == coarse);
    ck_assert(cJSON_GetArraySize(cJSON_GetObjectItem(doc, "trials")) ==
              (int)sphsoil_fos_trial_count(f));
    cJSON_Delete(doc);
    sphsoil_fos_destroy(f);
    remove(out);
    free(out);
  }
}
END_TEST

START_TEST(vertical_cut_critical_height)
{
  sphsoil_case *c = tu_case_file("cases/vertical_cut.json");
  sphsoil_fos *f = NULL;
  char err[512];
  ck_assert_int_eq(sphsoil_fos_create(c, SPHSOIL_SEARCH_STRENGTH, &f, err, sizeof err), SPHSOIL_OK);
  sphsoil_case_destroy(c); /* the search keeps its own copy */
  char *out = tu_tmpname(".h5");
  ck_assert_int_eq(sphsoil_fos_set_range(f, 1.0, 1.8), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_fos_set_tolerance(f, 0.02), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_fos_set_output(f, out), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_fos_set_threads(f, 1), SPHSOIL_OK);
  double v;
  ck_assert_int_eq(sphsoil_fos_result(f, &v, NULL, NULL), SPHSOIL_ERR_STATE);
  ck_assert_int_eq(sphsoil_fos_step(f), SPHSOIL_OK); /* F = 1.0 */
  ck_assert_int_eq(sphsoil_fos_set_range(f, 1.0, 2.0), SPHSOIL_ERR_STATE);
  ck_assert_int_eq(sphsoil_fos_run(f), SPHSOIL_OK);
  ck_assert(sphsoil_fos_done(f));
  double lo, hi;
  ck_assert_int_eq(sphsoil_fos_result(f, &v, &lo, &hi), SPHSOIL_OK);
  ck_assert(hi - lo <= 0.02 && lo < hi);
  printf("vertical cut, dx 0.05 m: F in [%g, %g], gamma H / (c / F) = %.4f\n", lo, hi,
         2000 * 9.81 * 1.0 / (6800 / v));
  /* gamma H / (c / F) within 5 % of 3.78 (limit-analysis bounds of about
   * 3.77-3.79, e.g. Pastor, Thai & Francescato 2000) */
  const double n_crit = 2000 * 9.81 * 1.0 / (6800 / v);
  ck_assert_msg(fabs(n_crit - 3.78) <= 0.05 * 3.78, "gamma H / c = %.4f (F in [%g, %g])", n_crit,
                lo, hi);
  /* the trials: 1.0 settles, 1.8 fails, then midpoints */
  ck_assert_uint_ge(sphsoil_fos_trial_count(f), 4);
  double p0, p1;
  int f0, f1;
  const char *why;
  ck_assert_int_eq(sphsoil_fos_trial(f, 0, &p0, &f0, NULL, &why), SPHSOIL_OK);
  ck_assert(p0 == 1.0 && !f0 && strstr(why, "gravity settled"));
  ck_assert_int_eq(sphsoil_fos_trial(f, 1, &p1, &f1, NULL, &why), SPHSOIL_OK);
  ck_assert(p1 == 1.8 && f1 && strstr(why, "did not settle"));
  ck_assert_int_eq(sphsoil_fos_trial(f, 99, NULL, NULL, NULL, NULL), SPHSOIL_ERR_RANGE);
  sphsoil_fos_destroy(f);

  /* the kept file is the lowest failing trial: its case has c / hi, its
   * last frame a plastic zone (the mechanism), and it carries the search */
  sphsoil_result *r = NULL;
  ck_assert_int_eq(sphsoil_result_open(out, &r, err, sizeof err), SPHSOIL_OK);
  cJSON *cj = cJSON_Parse(sphsoil_result_case_json(r));
  double coh =
      cJSON_GetObjectItem(cJSON_GetArrayItem(cJSON_GetObjectItem(cj, "materials"), 0), "cohesion")
          ->valuedouble;
  cJSON_Delete(cj);
  ck_assert_double_eq_tol(coh, 6800 / hi, 1e-9 * coh);
  const size_t n = sphsoil_result_particle_count(r), nf = sphsoil_result_frame_count(r);
  double *k = malloc(n * sizeof *k);
  ck_assert_int_eq(sphsoil_result_read_field(r, nf - 1, "plastic_strain", k, n), SPHSOIL_OK);
  double kmax = 0;
  for (size_t i = 0; i < n; i++)
    kmax = fmax(kmax, k[i]);
  ck_assert_msg(kmax > 0.01, "largest plastic strain %g", kmax);
  free(k);
  sphsoil_result_close(r);
  ck_assert_double_eq(fos_attr(out), v);
  cJSON_Delete(search_attr(out)); /* it carries the search, as JSON */
  remove(out);
  char trial[600];
  snprintf(trial, sizeof trial, "%s.trial.h5", out);
  ck_assert_int_ne(access(trial, 0), 0); /* no trial file left behind */
  free(out);
}
END_TEST

START_TEST(frictional_slope_against_bishop)
{
  /* the reference of cases/slope_cphi.json: Bishop's simplified method */
  bishop_slope b = {slope_surface, 3, 0.0, 0.0, 2000 * 9.81, 1500.0, 30.0, 0.0};
  const double Fb = bishop_search(&b, -2.0, 2.5, 0.5, 4.0, 30, NULL);
  ck_assert_msg(fabs(Fb - 1.418) <= 0.002, "Bishop F %.5f", Fb);
  /* the strength-reduction factor of safety of the same slope within 5 % */
  sphsoil_case *c = tu_case_json(slope_json);
  sphsoil_fos *f = NULL;
  ck_assert_int_eq(sphsoil_fos_create(c, SPHSOIL_SEARCH_STRENGTH, &f, NULL, 0), SPHSOIL_OK);
  sphsoil_case_destroy(c);
  ck_assert_int_eq(sphsoil_fos_set_range(f, 1.0, 2.0), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_fos_set_tolerance(f, 0.04), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_fos_run(f), SPHSOIL_OK);
  double F, lo, hi;
  ck_assert_int_eq(sphsoil_fos_result(f, &F, &lo, &hi), SPHSOIL_OK);
  ck_assert_msg(fabs(F - Fb) <= 0.05 * Fb, "SPH F %.4f in [%g, %g], Bishop %.4f", F, lo, hi, Fb);
  sphsoil_fos_destroy(f);
}
END_TEST

START_TEST(out_of_range)
{
  sphsoil_case *c = tu_case_json(cut_json);
  sphsoil_fos *f = NULL;
  ck_assert_int_eq(sphsoil_fos_create(c, SPHSOIL_SEARCH_STRENGTH, &f, NULL, 0), SPHSOIL_OK);
  sphsoil_case_destroy(c);
  ck_assert_int_eq(sphsoil_fos_set_range(f, 0.6, 0.9), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_fos_run(f), SPHSOIL_OK);
  ck_assert_uint_eq(sphsoil_fos_trial_count(f), 2);
  double v, lo, hi;
  ck_assert_int_eq(sphsoil_fos_result(f, &v, &lo, &hi), SPHSOIL_ERR_RANGE);
  ck_assert(isnan(v) && lo == 0.9 && isnan(hi));
  ck_assert_msg(strstr(sphsoil_fos_errmsg(f), "upper end of the range (0.9) settles"), "%s",
                sphsoil_fos_errmsg(f));
  sphsoil_fos_destroy(f);
}
END_TEST

START_TEST(bad_input)
{
  char err[512];
  sphsoil_fos *f = (sphsoil_fos *)&err; /* must be reset to NULL */
  ck_assert_int_eq(sphsoil_fos_create(NULL, SPHSOIL_SEARCH_STRENGTH, &f, err, sizeof err),
                   SPHSOIL_ERR_ARG);
  ck_assert_ptr_null(f);
  /* no settling stage */
  sphsoil_case *c = tu_case_file("cases/compression_case1.json");
  ck_assert_int_eq(sphsoil_fos_create(c, SPHSOIL_SEARCH_STRENGTH, &f, err, sizeof err),
                   SPHSOIL_ERR_CASE);
  ck_assert_msg(strncmp(err, "stages: ", 8) == 0 && strstr(err, "until.kinetic_energy_ratio"), "%s",
                err);
  sphsoil_case_destroy(c);
  /* nothing to reduce: the elastic gravity column */
  c = tu_case_file("cases/gravity_column.json");
  ck_assert_int_eq(sphsoil_fos_create(c, SPHSOIL_SEARCH_STRENGTH, &f, err, sizeof err),
                   SPHSOIL_ERR_CASE);
  ck_assert_msg(strncmp(err, "materials: no material has a strength", 37) == 0, "%s", err);
  sphsoil_case_destroy(c);
  /* the yield acceleration sets the stages' accelerations itself */
  c = tu_case_file("cases/embankment_staged.json");
  ck_assert_int_eq(sphsoil_fos_create(c, SPHSOIL_SEARCH_ACCELERATION, &f, err, sizeof err),
                   SPHSOIL_ERR_CASE);
  ck_assert_msg(strstr(err, "stages[1]: the yield-acceleration search") != NULL, "%s", err);
  sphsoil_case_destroy(c);
  /* setters */
  c = tu_case_json(cut_json);
  ck_assert_int_eq(sphsoil_fos_create(c, SPHSOIL_SEARCH_STRENGTH, &f, err, sizeof err), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_fos_set_range(f, 0.0, 2.0), SPHSOIL_ERR_ARG);
  ck_assert_msg(strstr(sphsoil_fos_errmsg(f), "range: must be finite with lo > 0"), "%s",
                sphsoil_fos_errmsg(f));
  ck_assert_int_eq(sphsoil_fos_set_range(f, 1.5, 1.2), SPHSOIL_ERR_ARG);
  ck_assert_int_eq(sphsoil_fos_set_range(f, 1.0, INFINITY), SPHSOIL_ERR_ARG);
  ck_assert_int_eq(sphsoil_fos_set_tolerance(f, 0.0), SPHSOIL_ERR_ARG);
  ck_assert_msg(strstr(sphsoil_fos_errmsg(f), "tolerance: must be a finite number > 0"), "%s",
                sphsoil_fos_errmsg(f));
  ck_assert_int_eq(sphsoil_fos_set_direction(f, 0), SPHSOIL_ERR_ARG);
  ck_assert_int_eq(sphsoil_fos_set_threads(f, 0), SPHSOIL_ERR_ARG);
  sphsoil_fos_destroy(f);
  ck_assert_int_eq(sphsoil_fos_create(c, SPHSOIL_SEARCH_ACCELERATION, &f, err, sizeof err),
                   SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_fos_set_range(f, 0.0, 2.0), SPHSOIL_OK); /* k = 0 is allowed */
  ck_assert_int_eq(sphsoil_fos_set_range(f, -0.5, 2.0), SPHSOIL_ERR_ARG);
  sphsoil_fos_destroy(f);
  sphsoil_case_destroy(c);
  sphsoil_fos_destroy(NULL);
  ck_assert_int_eq(sphsoil_fos_step(NULL), SPHSOIL_ERR_ARG);
}
END_TEST

/* cut_json with its stages replaced by stages (a JSON array's inside) and
 * a max_displacement monitor; caller frees. */
static char *cut_with_stages(const char *stages)
{
  const char *at = strstr(cut_json, " \"stages\": [");
  ck_assert_ptr_nonnull(at);
  const size_t head = (size_t)(at - cut_json), cap = head + strlen(stages) + 256;
  char *j = malloc(cap);
  snprintf(j, cap,
           "%.*s \"stages\": [%s], \"monitors\": [{\"name\": \"max_displacement\", \"type\": "
           "\"max_displacement\", \"body\": \"soil\"}]}",
           (int)head, cut_json, stages);
  return j;
}

#define CUT_SEARCH_STAGE                                                                           \
  "{\"name\": \"gravity\", \"type\": \"strength_reduction\", \"search\": {\"range\": [1.0, 1.8],"  \
  " \"tolerance\": 0.2}, \"duration\": 3.0, \"gravity\": [0, -9.81], \"ramp\": 0.3,"               \
  " \"damping\": {\"type\": \"viscous\", \"coefficient\": 50},"                                    \
  " \"until\": {\"kinetic_energy_ratio\": 1e-4, \"min_duration\": 0.5},"                           \
  " \"output\": {\"frame_interval\": 0.5}}"

/* The search as a stage of the case (type strength_reduction) with a
 * run-out stage after it: the range and tolerance are the stage's, the
 * trials stop after it, and the result file is the lowest failing trial
 * continued into run-out with its reduced strength. */
START_TEST(search_stage_with_run_out)
{
  char *json = cut_with_stages(
      CUT_SEARCH_STAGE ", {\"name\": \"run_out\", \"duration\": 0.6, \"gravity\": [0, -9.81],"
                       " \"output\": {\"frame_interval\": 0.2}}");
  sphsoil_case *c = tu_case_json(json);
  free(json);
  ck_assert_int_eq(sphsoil_case_search_stage(c), 0);
  /* not a plain simulation */
  sphsoil_sim *sim = NULL;
  char err[512];
  ck_assert_int_eq(sphsoil_sim_create(c, &sim, err, sizeof err), SPHSOIL_ERR_CASE);
  ck_assert_msg(strstr(err, "stages[0]: a strength_reduction stage"), "%s", err);
  sphsoil_fos *f = NULL;
  ck_assert_int_eq(sphsoil_fos_create(c, SPHSOIL_SEARCH_STRENGTH, &f, err, sizeof err), SPHSOIL_OK);
  sphsoil_case_destroy(c);
  ck_assert(sphsoil_fos_has_run_out(f));
  char *out = tu_tmpname(".h5");
  ck_assert_int_eq(sphsoil_fos_set_output(f, out), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_fos_run(f), SPHSOIL_OK);
  double v, lo, hi;
  ck_assert_int_eq(sphsoil_fos_result(f, &v, &lo, &hi), SPHSOIL_OK);
  /* the stage's range and tolerance: 1.0, 1.8, 1.4, 1.2 */
  ck_assert_uint_eq(sphsoil_fos_trial_count(f), 4);
  ck_assert_double_eq_tol(lo, 1.2, 1e-12);
  ck_assert_double_eq_tol(hi, 1.4, 1e-12);
  double tw = 0.0;
  for (size_t i = 0; i < 4; i++) {
    double w;
    sphsoil_fos_trial(f, i, NULL, NULL, &w, NULL);
    tw += w;
  }
  printf("search stage: F in [%g, %g], 4 trials in %.1f s, then the run-out\n", lo, hi, tw);
  sphsoil_fos_destroy(f);

  sphsoil_result *r = NULL;
  ck_assert_int_eq(sphsoil_result_open(out, &r, err, sizeof err), SPHSOIL_OK);
  /* the run-out's case: both stages, c / F_failed */
  cJSON *cj = cJSON_Parse(sphsoil_result_case_json(r));
  ck_assert_int_eq(cJSON_GetArraySize(cJSON_GetObjectItem(cj, "stages")), 2);
  double coh =
      cJSON_GetObjectItem(cJSON_GetArrayItem(cJSON_GetObjectItem(cj, "materials"), 0), "cohesion")
          ->valuedouble;
  cJSON_Delete(cj);
  ck_assert_double_eq_tol(coh, 6800 / hi, 1e-9 * coh);
  /* it ran into the second stage and the cut kept moving there */
  const size_t n = sphsoil_result_series_length(r);
  double *stg = malloc(n * sizeof *stg), *dm = malloc(n * sizeof *dm);
  ck_assert_int_eq(sphsoil_result_read_series(r, "stage", stg, n), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_result_read_series(r, "max_displacement", dm, n), SPHSOIL_OK);
  size_t first1 = 0;
  while (first1 < n && stg[first1] < 1)
    first1++;
  ck_assert_uint_lt(first1, n);
  printf("run-out: largest displacement %.4g m at the end of the search stage, %.4g m after "
         "0.6 s more\n",
         dm[first1], dm[n - 1]);
  ck_assert_double_gt(dm[n - 1], dm[first1] + 0.002);
  free(stg);
  free(dm);
  sphsoil_result_close(r);
  ck_assert_double_eq(fos_attr(out), v);
  cJSON *sd = search_attr(out); /* valid JSON with the run-out beside the trials */
  ck_assert_ptr_nonnull(cJSON_GetObjectItem(sd, "run_out"));
  ck_assert_int_eq(cJSON_GetArraySize(cJSON_GetObjectItem(sd, "trials")), 4);
  cJSON_Delete(sd);
  remove(out);
  free(out);
}
END_TEST

/* The search stage's rules, each error at its JSON path. */
START_TEST(search_stage_validated)
{
  static const struct {
    const char *stages, *path, *what;
  } bad[] = {
      {"{\"type\": \"strength_reduction\", \"duration\": 1}",
       "stages[0].until.kinetic_energy_ratio", "needs it"},
      {CUT_SEARCH_STAGE ", {\"type\": \"strength_reduction\", \"duration\": 1, \"until\": "
                        "{\"kinetic_energy_ratio\": 0.01}}",
       "stages[1].type", "only one strength_reduction stage"},
      {"{\"type\": \"strength_reduction\", \"search\": {\"range\": [2, 1]}, \"duration\": 1,"
       " \"until\": {\"kinetic_energy_ratio\": 0.01}}",
       "stages[0].search.range", "0 < lo < hi"},
      {"{\"type\": \"dynamic\", \"search\": {}, \"duration\": 1}", "stages[0].search", ""},
  };
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    char *json = cut_with_stages(bad[i].stages);
    sphsoil_case *c = NULL;
    sphsoil_case_from_json(json, strlen(json), NULL, &c);
    free(json);
    ck_assert_ptr_nonnull(c);
    ck_assert_msg(tu_has_error(c, bad[i].path, bad[i].what),
                  "case %zu: no error at %s about '%s' in:\n%s", i, bad[i].path, bad[i].what,
                  sphsoil_case_errmsg(c));
    sphsoil_case_destroy(c);
  }
  /* nothing to reduce */
  sphsoil_case *c = NULL;
  static const char elastic[] =
      "{\"schema_version\": 1, \"lattice\": {\"dx\": 0.5}, \"materials\": [{\"name\": \"m\","
      " \"model\": \"elastic\", \"density\": 2000, \"young\": 1e7, \"poisson\": 0.3}],"
      " \"bodies\": [{\"name\": \"b\", \"material\": \"m\", \"shape\": {\"type\": \"rectangle\","
      " \"min\": [0, 0], \"max\": [2, 2]}}], \"stages\": [{\"type\": \"strength_reduction\","
      " \"duration\": 1, \"until\": {\"kinetic_energy_ratio\": 0.01}}]}";
  sphsoil_case_from_json(elastic, strlen(elastic), NULL, &c);
  ck_assert_ptr_nonnull(c);
  ck_assert_msg(strstr(sphsoil_case_errmsg(c), "stages[0].type") &&
                    strstr(sphsoil_case_errmsg(c), "no material has a strength"),
                "%s", sphsoil_case_errmsg(c));
  sphsoil_case_destroy(c);
}
END_TEST

int main(void)
{
  Suite *s = suite_create("fos");
  TCase *tc = tcase_create("fos");
  tcase_set_timeout(tc, 600);
  tcase_add_test(tc, strength_reduction_of_the_document);
  tcase_add_test(tc, bishop_vertical_cut_is_taylors_circle);
  tcase_add_test(tc, bishop_cohesionless_slope_is_the_infinite_slope);
  tcase_add_test(tc, vertical_cut_critical_height);
  tcase_add_test(tc, frictional_slope_against_bishop);
  tcase_add_test(tc, out_of_range);
  tcase_add_test(tc, bad_input);
  tcase_add_test(tc, search_stage_validated);
  tcase_add_test(tc, search_stage_with_run_out);
  tcase_add_test(tc, duration_check);
  suite_add_tcase(s, tc);
  return tu_run_suite(s) ? EXIT_FAILURE : EXIT_SUCCESS;
}
