/*
 * test_absorbing.c -- the compliant base (lib/absorbing.c, docs/design.md
 * section 2.21) against closed forms:
 *   - a vertically propagating S-wave pulse through an elastic column on a
 *     base of the column's own impedance: the energy reflected at the base
 *     is under 5 % of the incident energy;
 *   - an elastic layer of height H on a stiffer half-space under a
 *     broadband pulse: the transfer function from the outcropping motion to
 *     the surface, |F| = 1 / sqrt(cos^2 kH + alpha^2 sin^2 kH) (Kramer 1996,
 *     "Geotechnical Earthquake Engineering", section 7.2.1, the undamped
 *     uniform layer on elastic rock; k = omega / V_s, alpha = rho V_s /
 *     (rho_r V_r)), peaks within 3 % of V_s / 4H with 1 / alpha within 10 %;
 *   - a column under gravity stays put on the base (its static reaction);
 *   - free-field sides (periodic in x): a wide layer's surface moves as the
 *     1-D column's, where the same layer with free ends does not;
 *   - the case keys' rules, each error naming its JSON path.
 */
#define _GNU_SOURCE
#include <check.h>
#include <complex.h>
#include <fenv.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

/* Soil: rho 2000 kg/m^3, E 5e7 Pa, nu 0.25: V_s = 100 m/s, V_p = 173.2 m/s. */
#define RHO 2000.0
#define VS 100.0

/* The input pulse: one cycle of a sine of acceleration over T = 0.05 s, so
 * that the outcropping velocity is the bump (A T / 2 pi)(1 - cos 2 pi t / T)
 * of peak 0.01 m/s and length V_s T = 5 m in the soil. */
static void pulse_points(char *buf, size_t cap)
{
  const double T = 0.05, A = 0.2 * M_PI;
  size_t l = (size_t)snprintf(buf, cap, "[");
  for (int i = 0; i <= 40; i++)
    l += (size_t)snprintf(buf + l, cap - l, "%s[%.17g, %.17g]", i ? ", " : "", T * i / 40.0,
                          A * sin(2.0 * M_PI * i / 40.0));
  snprintf(buf + l, cap - l, "]");
}

/* layer with, when v0 is not 0, no input but an initial velocity v0 in x
 * of the soil below the top row (the dashpots still work); gravity
 * (gx, gy). */
static sphsoil_sim *layer_v(double dx, double w, double h, double vr, double duration, int periodic,
                            double gy, int k0, double v0, double gx)
{
  char pts[4096], dom[128], ist[128], json[16384];
  pulse_points(pts, sizeof pts);
  if (k0)
    snprintf(ist, sizeof ist, "\"initial_stress\": {\"type\": \"k0\", \"gravity\": [0, %.17g]},",
             gy);
  else
    ist[0] = 0;
  char stage_load[4200];
  if (v0 != 0.0)
    snprintf(stage_load, sizeof stage_load, "\"damping\": {\"type\": \"none\"}");
  else
    snprintf(stage_load, sizeof stage_load,
             "\"base_acceleration\": {\"type\": \"record\", \"baseline_correction\": false,"
             " \"record\": {\"points\": %s}}",
             pts);
  if (periodic)
    snprintf(dom, sizeof dom, "\"domain\": {\"periodic_x\": [0, %.17g]},", w);
  else
    dom[0] = 0;
  snprintf(
      json, sizeof json,
      "{\"schema_version\": 1, \"name\": \"layer\","
      " \"lattice\": {\"dx\": %.17g, \"offset\": [%.17g, %.17g]}, %s"
      " \"absorbing_base\": {\"y\": 0, \"density\": %.17g, \"vs\": %.17g, \"vp\": %.17g},"
      " %s"
      " \"materials\": [{\"name\": \"m\", \"model\": \"elastic\", \"density\": %.17g,"
      "   \"young\": 5e7, \"poisson\": 0.25}],"
      " \"bodies\": [{\"name\": \"soil\", \"material\": \"m\", \"shape\": {\"type\": "
      "\"rectangle\", \"min\": [0, 0], \"max\": [%.17g, %.17g]},"
      "   \"initial_velocity\": [%.17g, 0]},"
      "   {\"name\": \"top\", \"material\": \"m\", \"shape\": {\"type\": \"rectangle\","
      "    \"min\": [%.17g, %.17g], \"max\": [%.17g, %.17g]}},"
      "   {\"name\": \"corner\", \"material\": \"m\", \"shape\": {\"type\": \"rectangle\","
      "    \"min\": [0, %.17g], \"max\": [%.17g, %.17g]}}],"
      " \"stages\": [{\"name\": \"shake\", \"duration\": %.17g, \"gravity\": [%.17g, %.17g],"
      "   %s,"
      "   \"output\": {\"frame_interval\": %.17g, \"series_interval\": 0.002}}],"
      " \"monitors\": [{\"name\": \"top_v\", \"type\": \"center_of_mass_velocity\", \"body\": "
      "\"top\", \"component\": \"x\"},"
      "   {\"name\": \"corner_v\", \"type\": \"center_of_mass_velocity\", \"body\": \"corner\","
      "    \"component\": \"x\"},"
      "   {\"name\": \"top_y\", \"type\": \"displacement\", \"body\": \"top\", \"component\": "
      "\"y\"}]}",
      dx, 0.5 * dx, 0.5 * dx, dom, RHO, vr, vr * sqrt(3.0), ist, RHO, w, h - dx, v0, dx, h - dx, w,
      h, h - dx, dx, h, duration, gx, gy, stage_load, duration);
  sphsoil_case *c = tu_case_json(json);
  sphsoil_sim *s = tu_sim(c);
  sphsoil_case_destroy(c);
  return s;
}

/* A layer of width w and height h at spacing dx on a compliant base of
 * S-wave speed vr (same density), periodic in x when periodic; the top row
 * is the body "top", the left column's top particle the body "corner";
 * the input pulse for duration s, with gravity gy and K0 stresses when
 * k0. */
static sphsoil_sim *layer(double dx, double w, double h, double vr, double duration, int periodic,
                          double gy, int k0)
{
  return layer_v(dx, w, h, vr, duration, periodic, gy, k0, 0.0, 0.0);
}

/* The value of series x nearest time tt. */
static double at(const double *t, const double *x, size_t n, double tt)
{
  size_t best = 0;
  for (size_t i = 1; i < n; i++)
    if (fabs(t[i] - tt) < fabs(t[best] - tt))
      best = i;
  return x[best];
}

/* Matched impedance: the pulse enters (t < 0.05 s), reaches the free
 * surface at 0.2 s, comes back doubled in displacement and reaches the base
 * at 0.4 s (its tail at 0.45 s); what is left in the column after that was
 * reflected by the base. */
START_TEST(swave_pulse_absorbed)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  sphsoil_sim *s = layer(0.25, 2.5, 20.0, VS, 0.7, 1, 0.0, 0);
  ck_assert_int_eq(sphsoil_sim_run(s), SPHSOIL_OK);
  size_t n;
  double *t = tu_series(s, "time", &n), *ke = tu_series(s, "kinetic_energy", &n);
  double *se = tu_series(s, "strain_energy", &n), *err = tu_series(s, "energy_error", &n);
  double *vis = tu_series(s, "viscous_dissipation", &n), *bw = tu_series(s, "boundary_work", &n);
  double *e = calloc(n ? n : 1, sizeof *e);
  double worst = 0.0;
  for (size_t i = 0; i < n; i++) {
    e[i] = ke[i] + se[i];
    worst = fmax(worst, fabs(err[i]));
  }
  const double inc = at(t, e, n, 0.38), ref = at(t, e, n, 0.65);
  const double lost = at(t, vis, n, 0.65) - at(t, vis, n, 0.38);
  printf("S-wave pulse on the matched compliant base: incident %.5g J/m (input work %.5g J/m), "
         "left after the base %.4g J/m = %.3f %% (viscosity took %.3g J/m meanwhile); energy "
         "error at most %.2g J/m\n",
         inc, at(t, bw, n, 0.1), ref, 100.0 * ref / inc, lost, worst);
  ck_assert_double_gt(inc, 0.1);
  ck_assert_msg(ref < 0.05 * inc, "reflected %.4g of %.4g J/m", ref, inc);
  ck_assert_msg(lost < 0.05 * inc, "viscosity took %.4g of %.4g J/m: not a reflection test", lost,
                inc);
  ck_assert_msg(worst < 1e-3 * inc, "energy error %.3g", worst);
  free(t);
  free(ke);
  free(se);
  free(err);
  free(vis);
  free(bw);
  free(e);
  sphsoil_sim_destroy(s);
}
END_TEST

/* |DFT| of x at frequency f (the series are sampled uniformly from 0). */
static double dft_abs(const double *t, const double *x, size_t n, double f)
{
  double complex z = 0.0;
  for (size_t i = 0; i < n; i++)
    z += x[i] * cexp(-2.0 * M_PI * I * f * t[i]);
  return cabs(z);
}

/* The layer's transfer function from the outcropping velocity to the mean
 * velocity of its top row, on a 1 mHz grid; its first peak. */
static void first_peak(const sphsoil_sim *s, double flo, double fhi, double *fpk, double *apk)
{
  size_t n;
  double *t = tu_series(s, "time", &n), *vt = tu_series(s, "top_v", &n);
  double *vi = tu_series(s, "base_input_velocity", &n);
  *apk = -1.0;
  for (double f = flo; f <= fhi; f += 0.001) {
    const double a = dft_abs(t, vt, n, f) / dft_abs(t, vi, n, f);
    if (a > *apk) {
      *apk = a;
      *fpk = f;
    }
  }
  free(t);
  free(vt);
  free(vi);
}

/* H = 10 m at dx = H / 80 on rock of 4 V_s (alpha = 0.25): f1 = 2.5 Hz,
 * peak amplification 4.  The dashpots act on the lowest row, whose centres
 * are dx / 2 above the base line: the layer behaves as about 0.9 dx
 * thinner (f1 2.2 % high at dx = H / 40, 1.1 % at H / 80). */
START_TEST(layer_resonance)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  const double H = 10.0, vr = 4.0 * VS, alpha = VS / vr;
  sphsoil_sim *s = layer(0.125, 1.25, H, vr, 4.0, 1, 0.0, 0);
  ck_assert_int_eq(sphsoil_sim_run(s), SPHSOIL_OK);
  double fpk, apk;
  first_peak(s, 1.0, 4.0, &fpk, &apk);
  const double f1 = VS / (4.0 * H);
  printf("layer on the compliant base (alpha %.3g): first resonance %.4g Hz against V_s / 4H = "
         "%.4g Hz (%+.2f %%), amplification %.4g against 1 / alpha = %.4g (%+.2f %%)\n",
         alpha, fpk, f1, 100.0 * (fpk / f1 - 1.0), apk, 1.0 / alpha, 100.0 * (apk * alpha - 1.0));
  ck_assert_double_eq_tol(fpk, f1, 0.03 * f1);
  ck_assert_double_eq_tol(apk, 1.0 / alpha, 0.1 / alpha);
  /* and the closed form's shape: at f1 / 2 and at 2 f1 (a trough, |F| = 1) */
  size_t n;
  double *t = tu_series(s, "time", &n), *vt = tu_series(s, "top_v", &n);
  double *vi = tu_series(s, "base_input_velocity", &n);
  const double fs[2] = {0.5 * f1, 2.0 * f1};
  for (int j = 0; j < 2; j++) {
    const double kh = 2.0 * M_PI * fs[j] / VS * H;
    const double ref = 1.0 / sqrt(cos(kh) * cos(kh) + alpha * alpha * sin(kh) * sin(kh));
    const double a = dft_abs(t, vt, n, fs[j]) / dft_abs(t, vi, n, fs[j]);
    printf("  |F(%.3g Hz)| = %.4g, closed form %.4g\n", fs[j], a, ref);
    ck_assert_double_eq_tol(a, ref, 0.05 * ref);
  }
  free(t);
  free(vt);
  free(vi);
  sphsoil_sim_destroy(s);
}
END_TEST

/* K0 stresses and gravity on the compliant base: the static reaction
 * carries the weight, the column stays put (without it the column would
 * fall 0.5 g t^2 = 4.9 m in 1 s, slowed only by the dashpot). */
START_TEST(column_carried_under_gravity)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  sphsoil_sim *s = layer(0.25, 2.5, 10.0, 2.0 * VS, 1.0, 1, -9.81, 1);
  ck_assert_int_eq(sphsoil_sim_run(s), SPHSOIL_OK);
  size_t n;
  double *fy = tu_series(s, "base_force_y", &n), *uy = tu_series(s, "top_y", &n);
  const double weight = RHO * 9.81 * 10.0 * 2.5;
  double umax = 0.0;
  for (size_t i = 0; i < n; i++)
    umax = fmax(umax, fabs(uy[i]));
  printf("column under gravity on the compliant base: base force %.6g N/m (weight %.6g), top "
         "settles at most %.3g m\n",
         fy[n - 1], weight, umax);
  ck_assert_double_eq_tol(fy[n - 1], weight, 1e-3 * weight);
  /* the elastic settlement the pulse adds is under a millimetre */
  ck_assert_double_lt(umax, 1e-3);
  free(fy);
  free(uy);
  sphsoil_sim_destroy(s);
}
END_TEST

/* Free-field sides: a 10 m wide layer, periodic in x, on the compliant
 * base moves at its corner as the 1-D column (10 dx wide) does at its top;
 * with free ends the corner does not (waves reflect off the free sides). */
START_TEST(periodic_sides_are_free_field)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  const double dx = 0.25, H = 5.0, vr = 2.0 * VS, T = 1.0;
  sphsoil_sim *col = layer(dx, 10 * dx, H, vr, T, 1, 0.0, 0);
  sphsoil_sim *wide = layer(dx, 40 * dx, H, vr, T, 1, 0.0, 0);
  sphsoil_sim *open = layer(dx, 40 * dx, H, vr, T, 0, 0.0, 0);
  ck_assert_int_eq(sphsoil_sim_run(col), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_sim_run(wide), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_sim_run(open), SPHSOIL_OK);
  size_t n1, n2, n3;
  double *vc = tu_series(col, "corner_v", &n1), *vw = tu_series(wide, "corner_v", &n2);
  double *vo = tu_series(open, "corner_v", &n3);
  ck_assert_uint_eq(n1, n2);
  ck_assert_uint_eq(n1, n3);
  double peak = 0.0, dw = 0.0, dopen = 0.0;
  for (size_t i = 0; i < n1; i++) {
    peak = fmax(peak, fabs(vc[i]));
    dw = fmax(dw, fabs(vw[i] - vc[i]));
    dopen = fmax(dopen, fabs(vo[i] - vc[i]));
  }
  printf("free-field sides: corner velocity of a 10 m wide layer against the 1-D column: "
         "periodic sides differ by %.3g %% of the peak %.4g m/s, free ends by %.3g %%\n",
         100.0 * dw / peak, peak, 100.0 * dopen / peak);
  ck_assert_double_gt(peak, 0.01);
  ck_assert_msg(dw < 0.02 * peak, "periodic sides: %.3g of %.3g", dw, peak);
  ck_assert_msg(dopen > 0.1 * peak, "free ends should differ: %.3g of %.3g", dopen, peak);
  free(vc);
  free(vw);
  free(vo);
  sphsoil_sim_destroy(col);
  sphsoil_sim_destroy(wide);
  sphsoil_sim_destroy(open);
}
END_TEST

/* A constant horizontal body acceleration given as gravity's x component
 * (as the yield-acceleration search gives it) is carried by the base's
 * static reaction: the column comes to rest under it, the base's force is
 * minus its weight times g_x / g.  (As `acceleration` it would only meet
 * the dashpots, and the whole model would drift away.) */
START_TEST(horizontal_gravity_carried)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  const double gx = -0.981;
  sphsoil_sim *s = layer_v(0.25, 2.5, 10.0, 2.0 * VS, 2.0, 1, -9.81, 1, 1e-12, gx);
  ck_assert_int_eq(sphsoil_sim_run(s), SPHSOIL_OK);
  size_t n;
  double *fx = tu_series(s, "base_force_x", &n), *ke = tu_series(s, "kinetic_energy", &n);
  const double mass = RHO * 10.0 * 2.5, kmax = 0.5 * mass * pow(gx * 1.0, 2);
  printf("horizontal gravity %.3g m/s^2 on the compliant base: base force %.6g N/m (-M g_x = "
         "%.6g), kinetic energy at the end %.3g J/m (a free drift would have %.3g)\n",
         gx, fx[n - 1], -mass * gx, ke[n - 1], kmax);
  ck_assert_double_eq_tol(fx[n - 1], -mass * gx, 1e-3 * mass * fabs(gx));
  ck_assert_double_lt(ke[n - 1], 1e-6 * kmax);
  free(fx);
  free(ke);
  sphsoil_sim_destroy(s);
}
END_TEST

/* A checkpoint of a run on the compliant base resumes it exactly (the base
 * row's coefficients are particle state, the input table is rebuilt). */
START_TEST(resumes_exactly)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  sphsoil_sim *a = layer_v(0.25, 2.5, 10.0, 2.0 * VS, 0.5, 1, -9.81, 1, 0.01, 0.0);
  ck_assert_int_eq(sphsoil_sim_run(a), SPHSOIL_OK);
  char *ck = tu_tmpname(".ckpt");
  sphsoil_sim *b = layer_v(0.25, 2.5, 10.0, 2.0 * VS, 0.5, 1, -9.81, 1, 0.01, 0.0);
  ck_assert_int_eq(sphsoil_sim_set_checkpoint(b, ck, 0.1, 0.0), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_sim_advance(b, HUGE_VAL, 700),
                   SPHSOIL_OK); /* steps: no shortened step */
  sphsoil_sim_destroy(b);
  char err[512];
  b = NULL;
  ck_assert_msg(sphsoil_sim_create_from_checkpoint(ck, NULL, &b, err, sizeof err) == SPHSOIL_OK,
                "%s", err);
  double t;
  long step;
  ck_assert(sphsoil_sim_resumed_from(b, &t, &step));
  ck_assert(t > 0.09 && t < 0.31);
  ck_assert_int_eq(sphsoil_sim_run(b), SPHSOIL_OK);
  const size_t n = sphsoil_sim_particle_count(a);
  double *va = tu_field(a, "velocity"), *vb = tu_field(b, "velocity");
  double *sa = tu_field(a, "stress"), *sb = tu_field(b, "stress");
  ck_assert_int_eq(memcmp(va, vb, 2 * n * sizeof *va), 0);
  ck_assert_int_eq(memcmp(sa, sb, 4 * n * sizeof *sa), 0);
  size_t na, nb;
  double *fa = tu_series(a, "base_force_x", &na), *fb = tu_series(b, "base_force_x", &nb);
  ck_assert_uint_eq(na, nb);
  ck_assert_int_eq(memcmp(fa, fb, na * sizeof *fa), 0);
  printf("compliant base: resumed from t = %.4g s (step %ld), the end state equal bit for bit\n", t,
         step);
  free(va);
  free(vb);
  free(sa);
  free(sb);
  free(fa);
  free(fb);
  remove(ck);
  free(ck);
  sphsoil_sim_destroy(a);
  sphsoil_sim_destroy(b);
}
END_TEST

/* One error for json, at path, whose message contains what. */
static void expect_error(const char *json, const char *path, const char *what)
{
  sphsoil_case *c = NULL;
  sphsoil_case_from_json(json, strlen(json), NULL, &c);
  ck_assert_ptr_nonnull(c);
  ck_assert_msg(sphsoil_case_error_count(c) >= 1, "no error for %s", path);
  ck_assert_msg(tu_has_error(c, path, what), "expected an error at %s about '%s', got:\n%s", path,
                what, sphsoil_case_errmsg(c));
  sphsoil_case_destroy(c);
}

START_TEST(keys_validated)
{
  static const char head[] =
      "{\"schema_version\": 1, \"lattice\": {\"dx\": 0.5, \"offset\": [0.25, 0.25]},"
      " \"materials\": [{\"name\": \"m\", \"model\": \"elastic\", \"density\": 2000, \"young\": "
      "5e7, \"poisson\": 0.25}], \"stages\": [{\"duration\": 0.1}],";
  char json[2048];
  /* vp too small for vs */
  snprintf(json, sizeof json,
           "%s \"absorbing_base\": {\"y\": 0, \"density\": 2000, \"vs\": 100, \"vp\": 110},"
           " \"bodies\": [{\"name\": \"s\", \"material\": \"m\", \"shape\": {\"type\": "
           "\"rectangle\", \"min\": [0, 0], \"max\": [5, 5]}}]}",
           head);
  expect_error(json, "absorbing_base.vp", "sqrt(4/3)");
  /* a missing key */
  snprintf(json, sizeof json,
           "%s \"absorbing_base\": {\"y\": 0, \"density\": 2000, \"vs\": 100},"
           " \"bodies\": [{\"name\": \"s\", \"material\": \"m\", \"shape\": {\"type\": "
           "\"rectangle\", \"min\": [0, 0], \"max\": [5, 5]}}]}",
           head);
  expect_error(json, "absorbing_base.vp", "");
  /* a particle below the base line (a rigid base left in) */
  snprintf(json, sizeof json,
           "%s \"absorbing_base\": {\"y\": 0, \"density\": 2000, \"vs\": 100, \"vp\": 200},"
           " \"bodies\": [{\"name\": \"s\", \"material\": \"m\", \"shape\": {\"type\": "
           "\"rectangle\", \"min\": [0, 0], \"max\": [5, 5]}},"
           " {\"name\": \"rock\", \"material\": \"m\", \"kind\": \"fixed\", \"shape\": {\"type\": "
           "\"rectangle\", \"min\": [0, -1], \"max\": [5, 0]}}]}",
           head);
  expect_error(json, "bodies[1]", "below the compliant base");
  /* no soil in the row above the line */
  snprintf(json, sizeof json,
           "%s \"absorbing_base\": {\"y\": -2, \"density\": 2000, \"vs\": 100, \"vp\": 200},"
           " \"bodies\": [{\"name\": \"s\", \"material\": \"m\", \"shape\": {\"type\": "
           "\"rectangle\", \"min\": [0, 0], \"max\": [5, 5]}}]}",
           head);
  expect_error(json, "absorbing_base.y", "no soil particle");
  /* a monitor may not take the base's series names */
  snprintf(json, sizeof json,
           "%s \"absorbing_base\": {\"y\": 0, \"density\": 2000, \"vs\": 100, \"vp\": 200},"
           " \"bodies\": [{\"name\": \"s\", \"material\": \"m\", \"shape\": {\"type\": "
           "\"rectangle\", \"min\": [0, 0], \"max\": [5, 5]}}],"
           " \"monitors\": [{\"name\": \"base_force_x\", \"type\": \"failed_count\"}]}",
           head);
  expect_error(json, "monitors[0].name", "compliant base");
}
END_TEST

int main(void)
{
  Suite *s = suite_create("absorbing");
  TCase *tc = tcase_create("absorbing");
  tcase_set_timeout(tc, 600);
  tcase_add_test(tc, keys_validated);
  tcase_add_test(tc, swave_pulse_absorbed);
  tcase_add_test(tc, layer_resonance);
  tcase_add_test(tc, column_carried_under_gravity);
  tcase_add_test(tc, periodic_sides_are_free_field);
  tcase_add_test(tc, resumes_exactly);
  tcase_add_test(tc, horizontal_gravity_carried);
  suite_add_tcase(s, tc);
  return tu_run_suite(s) ? EXIT_FAILURE : EXIT_SUCCESS;
}
