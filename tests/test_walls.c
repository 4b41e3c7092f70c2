/*
 * test_walls.c -- walls whose stress and velocity are extrapolated from
 * the soil (docs/design.md section 2.11, lib/walls.c):
 *  - cases/gravity_column_wall.json, a laterally confined elastic column
 *    on a no-slip wall base: every row's mean sigma_yy within 1 % of
 *    rho g H of rho g depth, the base reaction the column's weight;
 *  - cases/compression_free_slip.json, unconfined plane-strain
 *    compression between free-slip walls: a uniform state whose sigma_yy
 *    peaks at the plane-strain limit 2 c cos(phi) / (1 - sin(phi)) within
 *    1 %, no shear on the platen, and the volume growing after failure;
 *    the same at dx = 0.025 m (cases/compression_free_slip_case2.json);
 *  - cases/friction_block.json, an elastic block on a friction wall under
 *    a slowly ramped horizontal acceleration: it starts to slide at k_h =
 *    tan(delta) + adhesion / sigma_n within 3 %, the wall's traction never
 *    above tan(delta) |R_y| + adhesion B before;
 *  - cases/friction_block_pulse.json, a stiff block on a friction wall
 *    under one rectangular pulse: it slides Newmark's rigid-block
 *    displacement within 10 %, the wall's mean R_x / R_y while it slides
 *    tan(delta) within 3 %;
 *  - cases/compression_symmetry_half.json against _full: a half model
 *    with a free-slip symmetry wall has the full model's limit load
 *    within 1 %; where walls meet the particles of two wall bodies do
 *    not interact;
 *  - the case's old behaviour ("wall": "material") is the default, and the
 *    rules of the wall keys name their JSON path.
 */
#define _GNU_SOURCE
#include <check.h>
#include <fenv.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

/* Index of series name, or SIZE_MAX. */
static size_t series_index(const sphsoil_sim *s, const char *name)
{
  for (size_t i = 0; i < sphsoil_sim_series_count(s); i++)
    if (strcmp(sphsoil_sim_series_name(s, i), name) == 0)
      return i;
  return SIZE_MAX;
}

START_TEST(gravity_column_rows)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  sphsoil_case *c = tu_case_file("cases/gravity_column_wall.json");
  sphsoil_sim *s = tu_sim(c);
  sphsoil_case_destroy(c);
  sphsoil_sim_set_threads(s, 2);
  ck_assert_int_eq(sphsoil_sim_run(s), SPHSOIL_OK);
  const double rho = 1800, g = 9.81, H = 2.0, dx = 0.05, B = 0.5;
  const size_t np = sphsoil_sim_particle_count(s);
  double *x = tu_field(s, "position"), *u = tu_field(s, "displacement");
  double *sg = tu_field(s, "stress"), *kind = tu_field(s, "kind");
  double worst = 0.0;
  int worst_row = -1;
  for (int row = 0; row < 40; row++) {
    const double y0 = (row + 0.5) * dx;
    double sum = 0.0;
    int cnt = 0;
    for (size_t a = 0; a < np; a++)
      if (kind[a] == 0 && fabs(x[2 * a + 1] - u[2 * a + 1] - y0) < 1e-6) {
        sum += sg[4 * a + 1];
        cnt++;
      }
    ck_assert_int_eq(cnt, 10);
    const double dev = (sum / cnt + rho * g * (H - y0)) / (rho * g * H);
    if (fabs(dev) > fabs(worst)) {
      worst = dev;
      worst_row = row;
    }
  }
  size_t n;
  double *ry = tu_series(s, "base_reaction_y", &n), *rx = tu_series(s, "base_reaction_x", &n);
  const size_t iy = series_index(s, "base_reaction_y");
  ck_assert_uint_ne(iy, SIZE_MAX);
  ck_assert_str_eq(sphsoil_sim_series_units(s, iy), "N/m");
  printf("gravity column on a no-slip wall: worst row mean sigma_yy %+.3f %% of rho g H (row %d "
         "from the base); base reaction %.1f N/m, %.1f N/m in x (weight %.1f N/m)\n",
         100 * worst, worst_row, ry[n - 1], rx[n - 1], rho * g * H * B);
  ck_assert_msg(fabs(worst) < 0.01, "row %d: %g of rho g H", worst_row, worst);
  /* the base carries the column's weight, and no horizontal force */
  ck_assert_double_eq_tol(ry[n - 1], -rho * g * H * B, 0.005 * rho * g * H * B);
  ck_assert_double_lt(fabs(rx[n - 1]), 1e-6 * rho * g * H * B);
  free(ry);
  free(rx);
  free(x);
  free(u);
  free(sg);
  free(kind);
  sphsoil_sim_destroy(s);
}
END_TEST

/* Mean of sigma_yy over the soil particles, and its standard deviation
 * about the least-squares line in the particles' initial y: the loading
 * wave that the platen's sudden start sends through the specimen (its
 * first longitudinal mode, a linear profile across the height, weakly
 * damped by the paper's viscosity) is taken out, its amplitude (the
 * line's standard deviation) into *wave; all relative to |mean|. */
static void soil_syy(const sphsoil_sim *s, double *mean, double *sd, double *wave)
{
  const size_t np = sphsoil_sim_particle_count(s);
  double *sg = tu_field(s, "stress"), *kind = tu_field(s, "kind");
  double *x = tu_field(s, "position"), *u = tu_field(s, "displacement");
  double s1 = 0, sy = 0, syy = 0, sys = 0;
  size_t cnt = 0;
  for (size_t a = 0; a < np; a++)
    if (kind[a] == 0) {
      const double y = x[2 * a + 1] - u[2 * a + 1];
      s1 += sg[4 * a + 1];
      sy += y;
      cnt++;
    }
  const double m = s1 / (double)cnt, ym = sy / (double)cnt;
  for (size_t a = 0; a < np; a++)
    if (kind[a] == 0) {
      const double y = x[2 * a + 1] - u[2 * a + 1] - ym;
      syy += y * y;
      sys += y * (sg[4 * a + 1] - m);
    }
  const double slope = sys / syy;
  double r2 = 0;
  for (size_t a = 0; a < np; a++)
    if (kind[a] == 0) {
      const double y = x[2 * a + 1] - u[2 * a + 1] - ym, r = sg[4 * a + 1] - m - slope * y;
      r2 += r * r;
    }
  *mean = m;
  *sd = sqrt(r2 / (double)cnt) / fabs(m);
  *wave = fabs(slope) * sqrt(syy / (double)cnt) / fabs(m);
  free(sg);
  free(kind);
  free(x);
  free(u);
}

static void free_slip_run(const char *file, double width, double height)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  sphsoil_case *c = tu_case_file(file);
  sphsoil_sim *s = tu_sim(c);
  sphsoil_case_destroy(c);
  sphsoil_sim_set_threads(s, 2);
  const double cc = 1.0e4, phi = 30.0 * M_PI / 180, psi = 15.0 * M_PI / 180;
  const double limit = 2 * cc * cos(phi) / (1 - sin(phi));
  const double rate_ref = 2 * sin(psi) / (1 - sin(psi));
  /* the specimen's own stress, every 0.05 s through the peak */
  double peak = 0.0, peak_sd = 0.0, elastic_sd = 0.0, t_peak = 0.0, wave_max = 0.0;
  for (int k = 1; k <= 12; k++) {
    const double t = 0.05 * k;
    ck_assert_int_eq(sphsoil_sim_advance(s, t, -1), SPHSOIL_OK);
    double m, sd, wave;
    soil_syy(s, &m, &sd, &wave);
    if (k == 6) /* 0.3 s: elastic */
      elastic_sd = sd;
    if (k >= 6)
      wave_max = fmax(wave_max, wave);
    if (-m > peak) {
      peak = -m;
      peak_sd = sd;
      t_peak = t;
    }
  }
  ck_assert_int_eq(sphsoil_sim_run(s), SPHSOIL_OK);
  size_t n;
  double *ad = tu_series(s, "axial_displacement", &n), *vc = tu_series(s, "volume_change", &n);
  double *st = tu_series(s, "axial_stress", &n), *rx = tu_series(s, "platen_reaction_x", &n);
  double *ry = tu_series(s, "platen_reaction_y", &n);
  /* axial_stress averaged over 0.05 s (10 rows, two periods of the
   * loading wave's first mode) */
  double st_peak = 0.0, rx_max = 0.0;
  for (size_t i = 0; i < n; i++) {
    if (i >= 9) {
      double m10 = 0.0;
      for (size_t j = i - 9; j <= i; j++)
        m10 += st[j];
      st_peak = fmax(st_peak, m10 / 10);
    }
    if (ad[i] < 0.01) /* before the specimen localises */
      rx_max = fmax(rx_max, fabs(rx[i]) / fmax(fabs(ry[i]), 1.0));
  }
  /* volume growth per unit axial strain after failure, a least-squares
   * slope over axial strains 1 % to 3 % */
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  size_t m = 0;
  for (size_t i = 0; i < n; i++) {
    const double ea = ad[i] / height, ev = -vc[i] / (width * height);
    if (ea < 0.01 || ea > 0.03)
      continue;
    sx += ea;
    sy += ev;
    sxx += ea * ea;
    sxy += ea * ev;
    m++;
  }
  ck_assert_uint_gt(m, 10);
  const double rate = (m * sxy - sx * sy) / (m * sxx - sx * sx);
  double *ee = tu_series(s, "energy_error", &n), *bw = tu_series(s, "boundary_work", &n);
  const double eerr = ee[n - 1] / bw[n - 1];
  printf("%s: specimen sigma_yy peak %.0f Pa (%.4f of the limit "
         "%.0f) at %.2f s, spread %.4f there and %.4f at 0.3 s (loading wave up to %.4f from "
         "0.3 s); axial_stress peak (0.05 s means) %.0f Pa (%.4f); platen shear / normal before 1 "
         "%% strain "
         "%.2e; volume growth %.4f per unit axial strain (%.4f of %.4f); energy_error %.3g of "
         "boundary_work %.4g J/m\n",
         file, peak, peak / limit, limit, t_peak, peak_sd, elastic_sd, wave_max, st_peak,
         st_peak / limit, rx_max, rate, rate / rate_ref, rate_ref, eerr, bw[n - 1]);
  free(ee);
  free(bw);
  ck_assert_msg(fabs(peak / limit - 1) < 0.01, "peak %g vs %g", peak, limit);
  ck_assert_msg(elastic_sd < 0.01 && peak_sd < 0.01, "spread %g, %g", elastic_sd, peak_sd);
  ck_assert_msg(rx_max < 1e-3, "platen shear %g of its normal force", rx_max);
  /* the reaction over the material width: the consistent formulation
   * carries the specimen's stress to the wall (docs/design.md section
   * 2.10) */
  ck_assert_msg(fabs(st_peak / limit - 1) < 0.01, "axial_stress peak %g", st_peak);
  ck_assert_msg(rate > 0.5 * rate_ref, "dilation %g", rate);
  /* the books close: the walls' share of the stress power is booked to
   * the boundary work (docs/design.md section 2.16) */
  ck_assert_msg(fabs(eerr) < 0.002, "energy_error %g of the boundary work", eerr);
  free(ad);
  free(vc);
  free(st);
  free(rx);
  free(ry);
  sphsoil_sim_destroy(s);
}

START_TEST(compression_free_slip)
{
  free_slip_run("cases/compression_free_slip.json", 0.55, 1.05);
}
END_TEST

START_TEST(compression_free_slip_case2)
{
  free_slip_run("cases/compression_free_slip_case2.json", 0.525, 1.025);
}
END_TEST

/* The ramp's k_h at series row i (stage 'settle' lasts 1 s; k_h = 0.05 t
 * in the ramp). */
static double ramp_kh(double t)
{
  return t > 1.0 ? 0.05 * (t - 1.0) : 0.0;
}

START_TEST(friction_block_slides)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  sphsoil_case *c = tu_case_file("cases/friction_block.json");
  sphsoil_sim *s = tu_sim(c);
  sphsoil_case_destroy(c);
  sphsoil_sim_set_threads(s, 2);
  ck_assert_int_eq(sphsoil_sim_advance(s, 10.8, -1), SPHSOIL_OK); /* k_h 0.49 */
  const double tand = tan(20.0 * M_PI / 180), ca = 1000.0, B = 1.0;
  const double sn = 2000 * 9.81 * 0.5, k_ref = tand + ca / sn;
  size_t n;
  double *t = tu_series(s, "time", &n), *d = tu_series(s, "block_displacement", &n);
  double *rx = tu_series(s, "base_reaction_x", &n), *ry = tu_series(s, "base_reaction_y", &n);
  /* onset: the block's mean velocity first above 2 mm/s (the elastic
   * block deforms at about 1e-5 m/s before) */
  double k_on = NAN, over = 0.0, ratio_max = 0.0;
  for (size_t i = 1; i < n; i++) {
    const double v = (d[i] - d[i - 1]) / (t[i] - t[i - 1]);
    if (t[i] > 1.0 && isnan(k_on) && v > 2e-3)
      k_on = ramp_kh(t[i]);
    if (isnan(k_on)) {
      /* the traction stays within the interface's strength */
      over = fmax(over, fabs(rx[i]) - (tand * fabs(ry[i]) + ca * B));
      ratio_max = fmax(ratio_max, fabs(rx[i] / ry[i]));
    }
  }
  printf("friction block: starts to slide at k_h = %.4f (%.4f of tan(delta) + adhesion / sigma_n "
         "= %.4f); largest |R_x / R_y| before %.4f; largest |R_x| - (tan(delta) |R_y| + c B) "
         "before %.1f N/m\n",
         k_on, k_on / k_ref, k_ref, ratio_max, over);
  ck_assert_msg(fabs(k_on / k_ref - 1) < 0.03, "onset k_h %g vs %g", k_on, k_ref);
  ck_assert_msg(over < 0.01 * ca * B, "traction above the bound by %g N/m", over);
  ck_assert_msg(d[n - 1] > 0.01, "the block has not slid: %g m", d[n - 1]);
  free(t);
  free(d);
  free(rx);
  free(ry);
  sphsoil_sim_destroy(s);
}
END_TEST

START_TEST(friction_block_pulse)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  sphsoil_case *c = tu_case_file("cases/friction_block_pulse.json");
  sphsoil_sim *s = tu_sim(c);
  sphsoil_case_destroy(c);
  sphsoil_sim_set_threads(s, 2);
  ck_assert_int_eq(sphsoil_sim_run(s), SPHSOIL_OK);
  /* Newmark (1965): a rigid block with yield acceleration N = g tan(delta)
   * under a pulse A for t0 slides V^2 / (2 N) (1 - N / A), V = A t0 */
  const double tand = tan(6.916459769579077 * M_PI / 180), N = 9.81 * tand;
  const double A = 3.217, t0 = 0.173, V = A * t0, d_ref = V * V / (2 * N) * (1 - N / A);
  size_t n;
  double *t = tu_series(s, "time", &n), *d = tu_series(s, "block_displacement", &n);
  double *rx = tu_series(s, "base_reaction_x", &n), *ry = tu_series(s, "base_reaction_y", &n);
  /* the wall's traction while the block slides (its mean velocity above
   * 1 cm/s) */
  double sx = 0.0, sy = 0.0;
  for (size_t i = 1; i < n; i++)
    if (t[i] > t[i - 1] && (d[i] - d[i - 1]) / (t[i] - t[i - 1]) > 0.01) {
      sx += rx[i];
      sy += ry[i];
    }
  const double ratio = -sx / sy;
  printf("friction block pulse: slides %.5f m (%.4f of Newmark's %.5f m); mean R_x / R_y while it "
         "slides %.4f (%.4f of tan(delta) = %.4f)\n",
         d[n - 1], d[n - 1] / d_ref, d_ref, ratio, ratio / tand, tand);
  ck_assert_msg(fabs(d[n - 1] / d_ref - 1) < 0.10, "slid %g m vs %g m", d[n - 1], d_ref);
  ck_assert_msg(fabs(ratio / tand - 1) < 0.03, "R_x / R_y %g vs tan(delta) %g", ratio, tand);
  free(t);
  free(d);
  free(rx);
  free(ry);
  sphsoil_sim_destroy(s);
}
END_TEST

/* The series name at its last row and its largest value up to there. */
static double series_last(const sphsoil_sim *s, const char *name, double *max)
{
  size_t n;
  double *v = tu_series(s, name, &n);
  double last = v[n - 1], m = v[0];
  for (size_t i = 0; i < n; i++)
    m = fmax(m, v[i]);
  free(v);
  if (max)
    *max = m;
  return last;
}

/* cases/compression_symmetry_{full,half}.json to t: the peak of
 * axial_stress, side_displacement at 0.3 s (elastic) and the sim. */
static sphsoil_sim *symmetry_run(const char *file, double t, double *peak, double *side)
{
  sphsoil_case *c = tu_case_file(file);
  sphsoil_sim *s = tu_sim(c);
  sphsoil_case_destroy(c);
  sphsoil_sim_set_threads(s, 2);
  ck_assert_int_eq(sphsoil_sim_advance(s, 0.3, -1), SPHSOIL_OK);
  *side = series_last(s, "side_displacement", NULL);
  ck_assert_int_eq(sphsoil_sim_advance(s, t, -1), SPHSOIL_OK);
  series_last(s, "axial_stress", peak);
  return s;
}

/* A symmetry plane: the half model with a free-slip symmetry wall and
 * the full model have the same limit load.  Where walls meet (the
 * symmetry wall against the base and the platen) the particles of two
 * wall bodies do not interact: the free-slip symmetry wall takes no
 * vertical load but what the soil's corners put on it, and the base
 * balances the platen. */
START_TEST(symmetry_plane)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  double pf, sf, ph, sh;
  sphsoil_sim *full = symmetry_run("cases/compression_symmetry_full.json", 0.6, &pf, &sf);
  sphsoil_sim *half = symmetry_run("cases/compression_symmetry_half.json", 0.6, &ph, &sh);
  printf("symmetry plane: peak axial_stress half %.0f Pa, full %.0f Pa (%+.3f %%); elastic side "
         "displacement half %.4e m, full %.4e m (%+.3f %%)\n",
         ph, pf, 100 * (ph / pf - 1), sh, sf, 100 * (sh / sf - 1));
  ck_assert_msg(fabs(ph / pf - 1) < 0.01, "peak: half %g, full %g", ph, pf);
  ck_assert_msg(fabs(sh / sf - 1) < 0.01, "side displacement: half %g, full %g", sh, sf);
  const double sy = series_last(half, "symmetry_reaction_y", NULL);
  const double top = series_last(half, "platen_reaction_y", NULL);
  const double bottom = series_last(half, "base_reaction_y", NULL);
  printf("walls meet: symmetry wall's vertical reaction %.1f N/m (%.4f of the platen's %.1f); "
         "base %.1f N/m\n",
         sy, sy / top, top, bottom);
  ck_assert_msg(fabs(sy) < 0.01 * top, "symmetry wall's vertical reaction %g", sy);
  ck_assert_msg(fabs(top + bottom) < 0.01 * top, "platen %g, base %g", top, bottom);
  sphsoil_sim_destroy(full);
  sphsoil_sim_destroy(half);
}
END_TEST

/* A wall case with one edit; the error's path and rule. */
static void expect_error(const char *key, const char *value, const char *path, const char *rule)
{
  sphsoil_case *c = tu_case_file("cases/gravity_column_wall.json");
  if (value[0] == '#')
    ck_assert_int_eq(sphsoil_case_set_number(c, key, atof(value + 1)), SPHSOIL_OK);
  else
    ck_assert_int_eq(sphsoil_case_set_string(c, key, value), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_validate(c), SPHSOIL_ERR_CASE);
  ck_assert_msg(tu_has_error(c, path, rule), "no '%s' at %s in: %s", rule, path,
                sphsoil_case_errmsg(c));
  sphsoil_case_destroy(c);
}

START_TEST(wall_rules)
{
  expect_error("bodies[0].wall", "no_slip", "bodies[0].wall", "not used by kind 'soil'");
  expect_error("bodies[1].wall", "slippery", "bodies[1].wall", "must be one of");
  expect_error("bodies[1].wall", "friction", "bodies[1].delta", "missing required key");
  expect_error("bodies[1].delta", "#20", "bodies[1].delta", "not used by wall 'no_slip'");
  expect_error("monitors[1].name", "base_reaction_x", "monitors[1].name",
               "reaction series of wall body 'base'");
  /* walls with either formulation */
  for (int k = 0; k < 2; k++) {
    sphsoil_case *cf = tu_case_file("cases/gravity_column_wall.json");
    ck_assert_int_eq(
        sphsoil_case_set_string(cf, "numerics.formulation", k ? "paper" : "consistent"),
        SPHSOIL_OK);
    ck_assert_int_eq(sphsoil_case_validate(cf), SPHSOIL_OK);
    sphsoil_case_destroy(cf);
  }
  /* ... but not with the quadratic correction, which has no wall term */
  sphsoil_case *cq = tu_case_file("cases/gravity_column_wall.json");
  ck_assert_int_eq(sphsoil_case_set_string(cq, "numerics.correction_order", "quadratic"),
                   SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_validate(cq), SPHSOIL_ERR_CASE);
  ck_assert_ptr_nonnull(strstr(sphsoil_case_errmsg(cq), "bodies[1].wall: a wall"));
  ck_assert_ptr_nonnull(strstr(sphsoil_case_errmsg(cq), "correction_order"));
  sphsoil_case_destroy(cq);
  /* a wall's normal: not [0, 0], and only on a wall */
  sphsoil_case *cn = tu_case_file("cases/gravity_column_wall.json");
  const double zero[2] = {0, 0}, up[2] = {0, 2};
  ck_assert_int_eq(sphsoil_case_set_array(cn, "bodies[1].normal", zero, 2), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_validate(cn), SPHSOIL_ERR_CASE);
  ck_assert_ptr_nonnull(strstr(sphsoil_case_errmsg(cn), "bodies[1].normal: a wall's normal"));
  ck_assert_int_eq(sphsoil_case_set_array(cn, "bodies[1].normal", up, 2), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_validate(cn), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_string(cn, "bodies[1].wall", "material"), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_validate(cn), SPHSOIL_ERR_CASE);
  ck_assert_ptr_nonnull(strstr(sphsoil_case_errmsg(cn), "bodies[1].normal: not used by wall"));
  sphsoil_case_destroy(cn);
  /* a friction wall: delta in [0, 90), adhesion >= 0 */
  sphsoil_case *c = tu_case_file("cases/gravity_column_wall.json");
  ck_assert_int_eq(sphsoil_case_set_string(c, "bodies[1].wall", "friction"), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_number(c, "bodies[1].delta", 90), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_number(c, "bodies[1].adhesion", -1), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_validate(c), SPHSOIL_ERR_CASE);
  ck_assert_ptr_nonnull(strstr(sphsoil_case_errmsg(c), "bodies[1].delta: must be in [0, 90)"));
  ck_assert_ptr_nonnull(strstr(sphsoil_case_errmsg(c), "bodies[1].adhesion: must be >= 0"));
  ck_assert_int_eq(sphsoil_case_set_number(c, "bodies[1].delta", 30), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_set_number(c, "bodies[1].adhesion", 100), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_validate(c), SPHSOIL_OK);
  ck_assert_ptr_nonnull(strstr(sphsoil_case_summary(c), "wall friction (tan delta = 0.57735"));
  sphsoil_case_destroy(c);
  /* the paper's bodies stay "material" and record no wall series */
  c = tu_case_file("cases/gravity_column.json");
  sphsoil_sim *s = tu_sim(c);
  ck_assert_uint_eq(series_index(s, "base_reaction_y"), SIZE_MAX);
  ck_assert_ptr_null(strstr(sphsoil_case_summary(c), "wall"));
  sphsoil_sim_destroy(s);
  sphsoil_case_destroy(c);
}
END_TEST

int main(void)
{
  Suite *s = suite_create("walls");
  TCase *tr = tcase_create("rules");
  tcase_add_test(tr, wall_rules);
  suite_add_tcase(s, tr);
  TCase *tc = tcase_create("cases");
  tcase_set_timeout(tc, 600);
  tcase_add_test(tc, gravity_column_rows);
  tcase_add_test(tc, compression_free_slip);
  tcase_add_test(tc, compression_free_slip_case2);
  tcase_add_test(tc, friction_block_slides);
  tcase_add_test(tc, friction_block_pulse);
  tcase_add_test(tc, symmetry_plane);
  suite_add_tcase(s, tc);
  return tu_run_suite(s) ? EXIT_FAILURE : EXIT_SUCCESS;
}
