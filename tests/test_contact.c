/*
 * test_contact.c -- friction interfaces between two soil bodies
 * (lib/contact.c, docs/design.md section 2.11):
 *  - cases/block_on_layer.json, an elastic block on a stiff elastic layer
 *    under a ramped horizontal acceleration: it starts to slide at k_h =
 *    tan(delta) + adhesion / sigma_n within 3 %, slides as far as a rigid
 *    block on a Coulomb interface would (Newmark's sliding block) within
 *    5 %, and the layer's shear stress stays within 1.5 x what the
 *    interface can transmit (plus the layer's own inertia) all the while,
 *    sliding included; the energy books balance;
 *  - a free pair of bodies in contact, no gravity, no imposed particle:
 *    the total momentum stays at its start to round-off while one slides
 *    over the other, and the energy books balance;
 *  - a bonded interface changes no bit; the rules of the case keys.
 */
#define _GNU_SOURCE
#include <check.h>
#include <fenv.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sim_state.h"
#include "testutil.h"

/* stage 'settle' lasts 1 s; k_h = 0.1 t in the ramp */
static double ramp_kh(double t)
{
  return t > 1.0 ? 0.1 * (t - 1.0) : 0.0;
}

/* The layer's (material 1, soil) largest |sigma_xy|, over all of it and
 * over its top row (the interface, y > -dx). */
static void layer_shear(const sphsoil_sim *s, double *all, double *top)
{
  const size_t n = sphsoil_sim_particle_count(s);
  double *sg = tu_field(s, "stress"), *x = tu_field(s, "position");
  double *mat = tu_field(s, "material"), *kind = tu_field(s, "kind");
  *all = *top = 0.0;
  for (size_t a = 0; a < n; a++) {
    if (mat[a] != 1.0 || kind[a] != 0.0)
      continue;
    const double t = fabs(sg[4 * a + 3]);
    *all = fmax(*all, t);
    if (x[2 * a + 1] > -0.05)
      *top = fmax(*top, t);
  }
  free(sg);
  free(x);
  free(mat);
  free(kind);
}

START_TEST(block_on_layer_slides)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  sphsoil_case *c = tu_case_file("cases/block_on_layer.json");
  sphsoil_sim *s = tu_sim(c);
  sphsoil_case_destroy(c);
  sphsoil_sim_set_threads(s, 2);
  const double tand = tan(20.0 * M_PI / 180), ca = 1000.0, g = 9.81;
  const double sn = 2000 * g * 0.5, k_ref = tand + ca / sn, tau_max = tand * sn + ca;
  /* every 0.01 s to 6.5 s (k_h 0.55; the block has not reached the
   * layer's end): the hops of a block on an unregularised interface last
   * 0.04 s */
  double top_max = 0.0, bound_before = 0.0, bound_after = 0.0, k_on = NAN, slip = 0.0;
  for (int i = 1; i <= 650; i++) {
    const double t = 0.01 * i;
    ck_assert_int_eq(sphsoil_sim_advance(s, t, -1), SPHSOIL_OK);
    if (isnan(k_on)) {
      size_t n;
      double *d = tu_series(s, "block_displacement", &n),
             *dl = tu_series(s, "layer_displacement", &n);
      double *ts = tu_series(s, "time", &n);
      /* onset: the block's mean velocity relative to the layer first above
       * 2 mm/s (series rows 0.01 s apart) */
      for (size_t j = 1; j < n && isnan(k_on); j++) {
        const double v = ((d[j] - dl[j]) - (d[j - 1] - dl[j - 1])) / (ts[j] - ts[j - 1]);
        if (ts[j] > 1.0 && v > 2e-3)
          k_on = ramp_kh(ts[j]);
      }
      free(d);
      free(dl);
      free(ts);
    }
    double all, top;
    layer_shear(s, &all, &top);
    top_max = fmax(top_max, top);
    /* what the interface transmits plus the layer's own inertia */
    const double b = all / (tau_max + ramp_kh(t) * 1000 * g * 0.15);
    if (isnan(k_on))
      bound_before = fmax(bound_before, b);
    else
      bound_after = fmax(bound_after, b);
  }
  size_t n;
  double *d = tu_series(s, "block_displacement", &n), *dl = tu_series(s, "layer_displacement", &n);
  double *err = tu_series(s, "energy_error", &n), *ext = tu_series(s, "external_work", &n);
  slip = d[n - 1] - dl[n - 1];
  /* a rigid block on the interface from k_h = k_ref (t0 = 1 + 10 k_ref):
   * relative acceleration g (k_h - k_ref) = 0.1 g (t - t0), so the slip
   * at t is 0.1 g (t - t0)^3 / 6 */
  const double tau = 6.5 - (1.0 + 10.0 * k_ref), slip_ref = 0.1 * g * tau * tau * tau / 6.0;
  double err_max = 0.0, ext_max = 0.0;
  for (size_t j = 0; j < n; j++) {
    err_max = fmax(err_max, fabs(err[j]));
    ext_max = fmax(ext_max, fabs(ext[j]));
  }
  printf("block on layer: starts to slide at k_h = %.4f (%.4f of tan(delta) + adhesion / sigma_n = "
         "%.4f); slip %.4f m at 6.5 s (%.4f of Newmark's rigid block, %.4f m); the layer's largest "
         "|sigma_xy| / (tau_max + its own inertia), tau_max = %.1f Pa: %.3f before the onset, "
         "%.3f while sliding; the interface row's %.0f Pa (%.3f tau_max); |energy_error| at most "
         "%.3g J/m (%.2g of the external work, %.4g J/m; the contact's booking %.4g J/m)\n",
         k_on, k_on / k_ref, k_ref, slip, slip / slip_ref, slip_ref, tau_max, bound_before,
         bound_after, top_max, top_max / tau_max, err_max, err_max / ext_max, ext_max,
         s->energy.contact);
  free(d);
  free(dl);
  free(err);
  free(ext);
  ck_assert_msg(fabs(k_on / k_ref - 1) < 0.03, "onset k_h %g vs %g", k_on, k_ref);
  ck_assert_msg(bound_before < 1.5, "layer |sigma_xy| before the onset %g", bound_before);
  /* without the normal lag the block hops while it slides: 2.9 tau_max
   * at 0.1 s samples, the slip 1.7 x Newmark's */
  ck_assert_msg(bound_after < 1.5, "layer |sigma_xy| while sliding %g", bound_after);
  ck_assert_msg(top_max < 1.5 * tau_max, "interface row |sigma_xy| %g", top_max);
  ck_assert_msg(fabs(slip / slip_ref - 1) < 0.05, "slip %g m vs %g m", slip, slip_ref);
  /* unbooked, the error would be the contact's 448 J/m */
  ck_assert_msg(err_max < 1e-4 * ext_max, "energy error %g of %g", err_max, ext_max);
  sphsoil_sim_destroy(s);
}
END_TEST

/* Two free elastic bodies in contact, the upper one thrown along and
 * onto the lower; no gravity, nothing imposed. */
static const char *free_case(const char *type)
{
  static char buf[4096];
  snprintf(
      buf, sizeof buf,
      "{\"schema_version\": 1, \"name\": \"free_contact\","
      " \"lattice\": {\"dx\": 0.05, \"offset\": [0.025, 0.025]},"
      " \"materials\": [{\"name\": \"soft\", \"model\": \"elastic\", \"density\": 2000,"
      " \"young\": 1e7, \"poisson\": 0.3}, {\"name\": \"stiff\", \"model\": \"elastic\","
      " \"density\": 1000, \"young\": 5e7, \"poisson\": 0.3}],"
      " \"bodies\": [{\"name\": \"top\", \"material\": \"soft\", \"shape\": {\"type\":"
      " \"rectangle\", \"min\": [0, 0], \"max\": [0.5, 0.3]}, \"initial_velocity\": [2.0, -0.5]},"
      " {\"name\": \"bottom\", \"material\": \"stiff\", \"shape\": {\"type\": \"rectangle\","
      " \"min\": [-0.3, -0.2], \"max\": [1.0, 0]}}],"
      " \"interfaces\": [{\"body\": \"top\", \"on\": \"bottom\", \"type\": \"%s\"%s}],"
      " \"stages\": [{\"name\": \"go\", \"duration\": 0.1, \"gravity\": [0, 0]}]}",
      type, strcmp(type, "friction") == 0 ? ", \"delta\": 10" : "");
  return buf;
}

/* sum m v of every particle */
static void momentum(const sphsoil_sim *s, double P[2], double *scale)
{
  const size_t n = sphsoil_sim_particle_count(s);
  double *v = tu_field(s, "velocity"), *m = tu_field(s, "mass");
  P[0] = P[1] = *scale = 0.0;
  for (size_t a = 0; a < n; a++) {
    P[0] += m[a] * v[2 * a];
    P[1] += m[a] * v[2 * a + 1];
    *scale += m[a] * hypot(v[2 * a], v[2 * a + 1]);
  }
  free(v);
  free(m);
}

START_TEST(free_momentum)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  sphsoil_case *c = tu_case_json(free_case("friction"));
  sphsoil_sim *s = tu_sim(c);
  sphsoil_case_destroy(c);
  double P0[2], sc0, worst = 0.0;
  momentum(s, P0, &sc0);
  for (int i = 1; i <= 10; i++) {
    ck_assert_int_eq(sphsoil_sim_advance(s, 0.01 * i, -1), SPHSOIL_OK);
    double P[2], sc;
    momentum(s, P, &sc);
    worst = fmax(worst, hypot(P[0] - P0[0], P[1] - P0[1]) / sc0);
  }
  /* the top body has slid: its mean x velocity differs from the bottom's */
  const size_t n = sphsoil_sim_particle_count(s);
  double *v = tu_field(s, "velocity"), *b = tu_field(s, "body");
  double vt = 0.0, vb = 0.0, nt = 0.0, nb = 0.0;
  for (size_t a = 0; a < n; a++) {
    if (b[a] == 0.0) {
      vt += v[2 * a];
      nt++;
    } else {
      vb += v[2 * a];
      nb++;
    }
  }
  free(v);
  free(b);
  /* the books: the contact forces' work (stored and dissipated) balances
   * the kinetic and strain energy lost */
  size_t ns;
  double *err = tu_series(s, "energy_error", &ns), *ke = tu_series(s, "kinetic_energy", &ns);
  double err_max = 0.0;
  for (size_t j = 0; j < ns; j++)
    err_max = fmax(err_max, fabs(err[j]));
  printf("free contact: |P - P0| / sum m |v| at most %.3g over 0.1 s; mean vx top %.4f, bottom "
         "%.4f m/s; |energy_error| at most %.3g J/m (%.2g of the kinetic energy at the start, "
         "%.4g J/m; the contact's booking %.4g J/m)\n",
         worst, vt / nt, vb / nb, err_max, err_max / ke[0], ke[0], s->energy.contact);
  ck_assert_msg(worst < 1e-13, "momentum drift %g", worst);
  /* the floor is the landing's, the bonded pair's (no contact forces) as
   * large: 0.72 J/m; unbooked, the error would be the contact's 24 J/m */
  ck_assert_msg(err_max < 2e-3 * ke[0] && err_max < 0.05 * fabs(s->energy.contact),
                "energy error %g of %g (contact %g)", err_max, ke[0], s->energy.contact);
  free(err);
  free(ke);
  ck_assert_msg(vt / nt - vb / nb > 0.5, "no slip: %g %g", vt / nt, vb / nb);
  sphsoil_sim_destroy(s);
}
END_TEST

START_TEST(bonded_unchanged)
{
  /* a bonded interface is the case without the entry, bit for bit */
  char plain[4096];
  snprintf(plain, sizeof plain, "%s", free_case("bonded"));
  char *e = strstr(plain, ", \"interfaces\"");
  char *f = strstr(plain, ", \"stages\"");
  memmove(e, f, strlen(f) + 1);
  sphsoil_case *c1 = tu_case_json(free_case("bonded")), *c2 = tu_case_json(plain);
  sphsoil_sim *s1 = tu_sim(c1), *s2 = tu_sim(c2);
  ck_assert_int_eq(sphsoil_sim_advance(s1, 0.02, -1), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_sim_advance(s2, 0.02, -1), SPHSOIL_OK);
  const size_t n = sphsoil_sim_particle_count(s1);
  double *v1 = tu_field(s1, "stress"), *v2 = tu_field(s2, "stress");
  ck_assert_int_eq(memcmp(v1, v2, 4 * n * sizeof *v1), 0);
  free(v1);
  free(v2);
  sphsoil_sim_destroy(s1);
  sphsoil_sim_destroy(s2);
  sphsoil_case_destroy(c1);
  sphsoil_case_destroy(c2);
}
END_TEST

/* The free case with one edit; the error's path and rule. */
static void expect_error(const char *key, const char *value, const char *path, const char *rule)
{
  sphsoil_case *c = tu_case_json(free_case("friction"));
  if (value[0] == '#')
    ck_assert_int_eq(sphsoil_case_set_number(c, key, atof(value + 1)), SPHSOIL_OK);
  else
    ck_assert_int_eq(sphsoil_case_set_string(c, key, value), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_case_validate(c), SPHSOIL_ERR_CASE);
  ck_assert_msg(tu_has_error(c, path, rule), "no '%s' at %s in: %s", rule, path,
                sphsoil_case_errmsg(c));
  sphsoil_case_destroy(c);
}

START_TEST(interface_rules)
{
  expect_error("interfaces[0].on", "top", "interfaces[0].on", "two different bodies");
  expect_error("interfaces[0].on", "nowhere", "interfaces[0].on", "nowhere");
  expect_error("interfaces[0].delta", "#95", "interfaces[0].delta", "");
  expect_error("interfaces[0].type", "bonded", "interfaces[0].delta", "not used by type");
  expect_error("bodies[1].kind", "fixed", "interfaces[0].on", "not a soil body");
  sphsoil_case *c = tu_case_json(free_case("friction"));
  ck_assert_ptr_nonnull(strstr(sphsoil_case_summary(c), "interface"));
  sphsoil_case_destroy(c);
}
END_TEST

int main(void)
{
  Suite *s = suite_create("contact");
  TCase *tr = tcase_create("rules");
  tcase_add_test(tr, interface_rules);
  tcase_add_test(tr, bonded_unchanged);
  suite_add_tcase(s, tr);
  TCase *tc = tcase_create("cases");
  tcase_set_timeout(tc, 600);
  tcase_add_test(tc, free_momentum);
  tcase_add_test(tc, block_on_layer_slides);
  suite_add_tcase(s, tc);
  return tu_run_suite(s) ? EXIT_FAILURE : EXIT_SUCCESS;
}
