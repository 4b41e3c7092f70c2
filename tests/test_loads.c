/*
 * test_loads.c -- loads and stages: the energy bookkeeping balances in an
 * elastic case; shaking a moving base is equivalent to the opposite body
 * force in the base frame; baseline correction removes the drift of a
 * biased record; K0 initial stresses; stages run in order with their own
 * loads; the gravity ramp.
 */
#define _GNU_SOURCE
#include <check.h>
#include <fenv.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

/* A periodic elastic layer (a shear beam) on a fixed base. %s: stage. */
static const char layer_case[] =
    "{\"schema_version\": 1, \"name\": \"layer\", \"lattice\": {\"dx\": 0.05, \"offset\": [0.025, "
    "0.025]},"
    " \"domain\": {\"periodic_x\": [0, 0.5]},"
    " \"materials\": [{\"name\": \"m\", \"model\": \"elastic\", \"density\": 1800,"
    "   \"young\": 1.0e7, \"poisson\": 0.3}],"
    " \"bodies\": [{\"name\": \"soil\", \"material\": \"m\","
    "    \"shape\": {\"type\": \"rectangle\", \"min\": [0, 0], \"max\": [0.5, 1.0]}},"
    "   {\"name\": \"base\", \"material\": \"m\", \"kind\": \"fixed\","
    "    \"shape\": {\"type\": \"rectangle\", \"min\": [0, -0.15], \"max\": [0.5, 0]}}],"
    " \"monitors\": [{\"name\": \"top_x\", \"type\": \"point_displacement\", \"point\": [0.225, "
    "0.975], \"component\": \"x\"},"
    "   {\"name\": \"base_x\", \"type\": \"displacement\", \"body\": \"base\", \"component\": "
    "\"x\"}],"
    " \"stages\": [%s]}";

static sphsoil_sim *layer(const char *stages)
{
  const size_t cap = strlen(layer_case) + strlen(stages) + 1;
  char *json = malloc(cap);
  snprintf(json, cap, layer_case, stages);
  sphsoil_case *c = tu_case_json(json);
  free(json);
  sphsoil_sim *s = tu_sim(c);
  sphsoil_case_destroy(c);
  return s;
}

/* Energy balance: gravity plus a sinusoidal horizontal acceleration on an
 * elastic layer; kinetic + strain energy equals the work of the loads minus
 * the dissipation at every record, within a few percent. */
START_TEST(energy_balances)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  sphsoil_sim *s = layer("{\"name\": \"shake\", \"duration\": 0.3, \"gravity\": [0, -9.81],"
                         " \"acceleration\": {\"type\": \"sinusoid\", \"amplitude\": 3.1,"
                         " \"frequency\": 7.3}, \"output\": {\"series_interval\": 0.001}}");
  ck_assert_int_eq(sphsoil_sim_run(s), SPHSOIL_OK);
  size_t n;
  double *ke = tu_series(s, "kinetic_energy", &n), *se = tu_series(s, "strain_energy", &n);
  double *we = tu_series(s, "external_work", &n), *err = tu_series(s, "energy_error", &n);
  double *dv = tu_series(s, "viscous_dissipation", &n);
  double scale = 0, worst = 0;
  for (size_t i = 0; i < n; i++)
    scale = fmax(scale, fmax(fabs(we[i]), ke[i] + se[i]));
  for (size_t i = 0; i < n; i++)
    worst = fmax(worst, fabs(err[i]));
  printf("energy balance: max |error| %.3g J/m of %.3g J/m (%.3f %%), viscous %.3g J/m\n", worst,
         scale, 100 * worst / scale, dv[n - 1]);
  ck_assert_double_gt(scale, 1.0);
  ck_assert_msg(worst < 0.02 * scale, "energy error %.3g of %.3g", worst, scale);
  free(ke);
  free(se);
  free(we);
  free(err);
  free(dv);
  sphsoil_sim_destroy(s);
}
END_TEST

/* Shaking the base with a_g is the body force -a_g seen from the base. */
START_TEST(base_motion_equals_body_force)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  sphsoil_sim *sb = layer("{\"name\": \"shake\", \"duration\": 0.25,"
                          " \"base_acceleration\": {\"type\": \"sinusoid\", \"amplitude\": 2.3,"
                          " \"frequency\": 9.1},"
                          " \"output\": {\"series_interval\": 0.001}}");
  sphsoil_sim *sf = layer("{\"name\": \"shake\", \"duration\": 0.25,"
                          " \"acceleration\": {\"type\": \"sinusoid\", \"amplitude\": -2.3,"
                          " \"frequency\": 9.1}, \"output\": {\"series_interval\": 0.001}}");
  ck_assert_int_eq(sphsoil_sim_run(sb), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_sim_run(sf), SPHSOIL_OK);
  size_t n1, n2;
  double *tb = tu_series(sb, "top_x", &n1), *bb = tu_series(sb, "base_x", &n1);
  double *tf = tu_series(sf, "top_x", &n2), *bf = tu_series(sf, "base_x", &n2);
  ck_assert_uint_eq(n1, n2);
  double amp = 0, worst = 0, base = 0;
  for (size_t i = 0; i < n1; i++) {
    amp = fmax(amp, fabs(tf[i]));
    base = fmax(base, fabs(bb[i]));
    worst = fmax(worst, fabs((tb[i] - bb[i]) - tf[i]));
    ck_assert_double_eq(bf[i], 0.0); /* the fixed base stays put */
  }
  /* the base really moved: v = A/w (1 - cos wt), d = A/w t - A/w^2 sin wt
   * (baseline correction is off by default for a sinusoid) */
  const double w = 2 * M_PI * 9.1, T = 0.25;
  const double dref = 2.3 / w * T - 2.3 / (w * w) * sin(w * T);
  ck_assert_double_eq_tol(bb[n1 - 1], dref, 1e-3 * fabs(dref));
  printf("base motion vs body force: relative top displacement differs by %.3g m of %.3g m; "
         "base moved %.4g m (exact %.4g m)\n",
         worst, amp, bb[n1 - 1], dref);
  ck_assert_double_gt(amp, 1e-4);
  ck_assert_msg(worst < 0.01 * amp, "difference %.3g of %.3g", worst, amp);
  (void)base;
  free(tb);
  free(bb);
  free(tf);
  free(bf);
  sphsoil_sim_destroy(sb);
  sphsoil_sim_destroy(sf);
}
END_TEST

/* A record with a constant bias (a digitisation error) drifts when
 * integrated; the baseline correction removes the drift and ends the
 * base at rest. */
START_TEST(baseline_correction_removes_drift)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  /* a tapered sine burst plus a bias of 2 % of its amplitude */
  char pts[65536];
  size_t len = (size_t)snprintf(pts, sizeof pts, "[");
  const double T = 0.4, A = 3.0, bias = 0.06;
  for (int i = 0; i <= 400; i++) {
    const double t = T * i / 400.0;
    const double a = A * sin(2 * M_PI * 10 * t) * pow(sin(M_PI * t / T), 2) + bias;
    len += (size_t)snprintf(pts + len, sizeof pts - len, "%s[%.6f, %.9f]", i ? ", " : "", t, a);
  }
  snprintf(pts + len, sizeof pts - len, "]");
  double final_d[2];
  for (int corr = 0; corr < 2; corr++) {
    char stage[70000];
    snprintf(stage, sizeof stage,
             "{\"name\": \"shake\", \"duration\": %g, \"base_acceleration\": {\"type\": "
             "\"record\", \"record\": {\"points\": %s}, \"baseline_correction\": %s}}",
             T, pts, corr ? "true" : "false");
    sphsoil_sim *s = layer(stage);
    ck_assert_int_eq(sphsoil_sim_run(s), SPHSOIL_OK);
    ck_assert_int_eq(sphsoil_sim_series_last(s, "base_x", &final_d[corr]), SPHSOIL_OK);
    if (corr) { /* the corrected base ends at rest */
      double *v = tu_field(s, "velocity"), *kind = tu_field(s, "kind");
      for (size_t p = 0; p < sphsoil_sim_particle_count(s); p++)
        if (kind[p] == 1)
          ck_assert_msg(fabs(v[2 * p]) < 1e-12, "corrected base ends at %.3g m/s", v[2 * p]);
      free(v);
      free(kind);
    }
    sphsoil_sim_destroy(s);
  }
  /* the burst alone ends displaced by -0.000636620 m (integrated in Python
   * to 1e-9), and the bias integrated twice adds 0.0048 m */
  const double drift = 0.5 * bias * T * T, exact = -0.000636620 + drift;
  printf("baseline: final base displacement %.3g m uncorrected (bias drift %.3g m), %.3g m "
         "corrected\n",
         final_d[0], drift, final_d[1]);
  ck_assert_double_eq_tol(final_d[0], exact, 0.01 * drift);
  ck_assert_msg(fabs(final_d[1]) < 0.1 * drift, "corrected drift %.3g", final_d[1]);
}
END_TEST

/* A constant base acceleration a moves the base by a t^2 / 2 at velocity
 * a t (the paper's 1 G applied as a moving base): no baseline correction
 * for an analytic history, and a case that asks for one is refused. */
START_TEST(constant_base_acceleration_moves)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  const double a = -2.385, T = 0.15;
  char stage[512];
  snprintf(stage, sizeof stage,
           "{\"name\": \"push\", \"duration\": %g, \"base_acceleration\": {\"type\": "
           "\"constant\", \"value\": %g}}",
           T, a);
  sphsoil_sim *s = layer(stage);
  ck_assert_int_eq(sphsoil_sim_run(s), SPHSOIL_OK);
  size_t n;
  double *t = tu_series(s, "time", &n), *d = tu_series(s, "base_x", &n);
  ck_assert_uint_gt(n, 10);
  double worst = 0;
  for (size_t i = 0; i < n; i++)
    worst = fmax(worst, fabs(d[i] - 0.5 * a * t[i] * t[i]));
  printf("constant base acceleration: base at %.6g m after %.3g s (a t^2 / 2 = %.6g m), largest "
         "difference %.3g m\n",
         d[n - 1], t[n - 1], 0.5 * a * t[n - 1] * t[n - 1], worst);
  ck_assert_double_eq_tol(t[n - 1], T, 1e-12);
  ck_assert_msg(worst < 1e-4 * 0.5 * fabs(a) * T * T, "base off a t^2 / 2 by %.3g m", worst);
  double *v = tu_field(s, "velocity"), *kind = tu_field(s, "kind");
  for (size_t p = 0; p < sphsoil_sim_particle_count(s); p++)
    if (kind[p] == 1) /* fixed: the base */
      ck_assert_double_eq_tol(v[2 * p], a * T, 1e-9);
  free(v);
  free(kind);
  free(t);
  free(d);
  sphsoil_sim_destroy(s);

  /* asked for on an analytic history: refused, naming the key */
  static const char *const analytic[] = {
      "{\"name\": \"push\", \"duration\": 0.1, \"base_acceleration\": {\"type\": \"constant\","
      " \"value\": 1, \"baseline_correction\": true}}",
      "{\"name\": \"push\", \"duration\": 0.1, \"base_acceleration\": {\"type\": \"sinusoid\","
      " \"amplitude\": 1, \"frequency\": 2, \"baseline_correction\": true}}"};
  for (int k = 0; k < 2; k++) {
    char json[8192];
    snprintf(json, sizeof json, layer_case, analytic[k]);
    sphsoil_case *c = NULL;
    sphsoil_case_from_json(json, strlen(json), NULL, &c);
    ck_assert_int_eq(sphsoil_case_validate(c), SPHSOIL_ERR_CASE);
    ck_assert_uint_eq(sphsoil_case_error_count(c), 1);
    const char *path, *msg;
    ck_assert_int_eq(sphsoil_case_error(c, 0, &path, &msg), SPHSOIL_OK);
    ck_assert_str_eq(path, "stages[0].base_acceleration.baseline_correction");
    ck_assert_ptr_nonnull(strstr(msg, "records only"));
    sphsoil_case_destroy(c);
  }
}
END_TEST

/* K0 initial stresses are in equilibrium for a level layer: nothing moves,
 * and sigma_yy = -rho g depth, sigma_xx = K0 sigma_yy from the start. */
START_TEST(k0_initial_stress)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  char json[8192];
  snprintf(json, sizeof json, layer_case,
           "{\"name\": \"hold\", \"duration\": 0.05, \"gravity\": [0, -9.81]}");
  char *k0 = strstr(json, "\"domain\"");
  ck_assert_ptr_nonnull(k0);
  char with[9000];
  snprintf(with, sizeof with, "%.*s\"initial_stress\": {\"type\": \"k0\"}, %s", (int)(k0 - json),
           json, k0);
  sphsoil_case *c = tu_case_json(with);
  sphsoil_sim *s = tu_sim(c);
  sphsoil_case_destroy(c);
  const size_t n = sphsoil_sim_particle_count(s);
  double *x = tu_field(s, "position"), *sg = tu_field(s, "stress"), *kind = tu_field(s, "kind");
  for (size_t a = 0; a < n; a++) {
    if (kind[a] != 0)
      continue;
    const double depth = 1.0 - x[2 * a + 1];
    ck_assert_double_eq_tol(sg[4 * a + 1], -1800 * 9.81 * depth, 1e-9 * 1800 * 9.81);
    ck_assert_double_eq_tol(sg[4 * a], 0.3 / 0.7 * sg[4 * a + 1], 1e-6);
  }
  ck_assert_int_eq(sphsoil_sim_run(s), SPHSOIL_OK);
  double top;
  sphsoil_sim_series_last(s, "top_x", &top);
  ck_assert_double_lt(fabs(top), 1e-9);
  free(x);
  free(sg);
  free(kind);
  sphsoil_sim_destroy(s);
}
END_TEST

/* Stages run in order, each with its loads; a displacement reset starts
 * the next stage from zero; the log says when and why each ended. */
START_TEST(stages_in_order)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  sphsoil_sim *s = layer(
      "{\"name\": \"gravity\", \"duration\": 1.0, \"gravity\": [0, -9.81], \"ramp\": 0.05,"
      " \"damping\": {\"type\": \"viscous\", \"coefficient\": 60},"
      " \"until\": {\"kinetic_energy_ratio\": 1e-5, \"min_duration\": 0.1}},"
      "{\"name\": \"push\", \"duration\": 0.05, \"gravity\": [0, -9.81],"
      " \"acceleration\": {\"type\": \"constant\", \"value\": 1.7}, \"reset_displacement\": true},"
      "{\"name\": \"free\", \"duration\": 0.02, \"gravity\": [0, -9.81]}");
  ck_assert_int_eq(sphsoil_sim_run(s), SPHSOIL_OK);
  ck_assert_uint_eq(sphsoil_sim_stage_count(s), 3);
  double t0, t1, prev_end = 0;
  const char *why;
  for (size_t i = 0; i < 3; i++) {
    ck_assert_int_eq(sphsoil_sim_stage_info(s, i, &t0, &t1, &why), SPHSOIL_OK);
    ck_assert_double_eq_tol(t0, prev_end, 1e-12);
    ck_assert(t1 > t0);
    prev_end = t1;
  }
  sphsoil_sim_stage_info(s, 0, &t0, &t1, &why);
  ck_assert_msg(t1 < 1.0 && strstr(why, "kinetic energy"), "gravity stage: %g s, %s", t1, why);
  sphsoil_sim_stage_info(s, 1, &t0, &t1, &why);
  ck_assert_ptr_nonnull(strstr(why, "duration"));
  ck_assert_double_eq_tol(t1 - t0, 0.05, 1e-12);
  ck_assert_int_eq(sphsoil_sim_stage_info(s, 3, NULL, NULL, NULL), SPHSOIL_ERR_RANGE);
  /* stage column and the displacement reset */
  size_t n;
  double *stg = tu_series(s, "stage", &n), *top = tu_series(s, "top_x", &n);
  double *t = tu_series(s, "time", &n);
  size_t first1 = 0;
  while (first1 < n && stg[first1] < 1)
    first1++;
  ck_assert_uint_lt(first1, n);
  ck_assert_double_eq_tol(top[first1], 0.0, 1e-15); /* reset at the start of "push" */
  ck_assert_double_gt(top[n - 1], 1e-6);            /* and pushed toward +x */
  ck_assert_double_eq_tol(t[n - 1], prev_end, 1e-12);
  free(stg);
  free(top);
  free(t);
  sphsoil_sim_destroy(s);
}
END_TEST

int main(void)
{
  Suite *s = suite_create("loads");
  TCase *tc = tcase_create("loads");
  tcase_set_timeout(tc, 300);
  tcase_add_test(tc, energy_balances);
  tcase_add_test(tc, base_motion_equals_body_force);
  tcase_add_test(tc, baseline_correction_removes_drift);
  tcase_add_test(tc, constant_base_acceleration_moves);
  tcase_add_test(tc, k0_initial_stress);
  tcase_add_test(tc, stages_in_order);
  suite_add_tcase(s, tc);
  return tu_run_suite(s) ? EXIT_FAILURE : EXIT_SUCCESS;
}
