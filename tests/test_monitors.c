/*
 * test_monitors.c -- the monitors that show a moving mass, on hand-built
 * states whose answer is known exactly: the centre of mass's displacement
 * and velocity, the point followed by its identity across a reordering,
 * the mass-fraction front in each direction, the surface height of a
 * column; and the case errors that name the JSON path.
 */
#define _GNU_SOURCE
#include <check.h>
#include <fenv.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "case.h"
#include "sim.h"
#include "testutil.h"

/* A 10 x 5 block (dx 0.1, nodes at x = 0 .. 0.9, y = 0 .. 0.4) on a fixed
 * bed; %s: the monitors. */
static const char block_case[] =
    "{\"schema_version\": 1, \"name\": \"block\", \"lattice\": {\"dx\": 0.1},"
    " \"materials\": [{\"name\": \"m\", \"model\": \"elastic\", \"density\": 1800,"
    "   \"young\": 1.0e7, \"poisson\": 0.3}],"
    " \"bodies\": [{\"name\": \"soil\", \"material\": \"m\","
    "    \"shape\": {\"type\": \"rectangle\", \"min\": [0, 0], \"max\": [1, 0.5]}},"
    "   {\"name\": \"bed\", \"material\": \"m\", \"kind\": \"fixed\","
    "    \"shape\": {\"type\": \"rectangle\", \"min\": [0, -0.3], \"max\": [1, 0]}}],"
    " \"monitors\": [%s],"
    " \"stages\": [{\"name\": \"s\", \"duration\": 0.01}]}";

static sphsoil_sim *block(const char *monitors)
{
  char json[4096];
  snprintf(json, sizeof json, block_case, monitors);
  sphsoil_case *c = tu_case_json(json);
  sphsoil_sim *s = tu_sim(c);
  sphsoil_case_destroy(c);
  return s;
}

/* Column of series name in the recorder. */
static size_t column_of(const sphsoil_sim *s, const char *name)
{
  for (size_t i = 0; i < s->series.ncols; i++)
    if (strcmp(s->series.names[i], name) == 0)
      return i;
  ck_abort_msg("no series %s", name);
  return 0;
}

/* Record a row now and return series name's value in it. */
static double record(sphsoil_sim *s, const char *name)
{
  ck_assert_int_eq(monitors_record(s), 0);
  return s->series.data[(s->series.nrows - 1) * s->series.ncols + column_of(s, name)];
}

/* Renumber the particles in reverse, as a locality reordering would. */
static void reverse_order(sphsoil_sim *s)
{
  particles *p = &s->p;
  uint32_t *perm = malloc(p->n * sizeof *perm);
  ck_assert_ptr_nonnull(perm);
  for (size_t a = 0; a < p->n; a++)
    perm[a] = (uint32_t)(p->n - 1 - a);
  ck_assert_int_eq(particles_permute(p, perm), 0);
  for (size_t a = 0; a < p->n; a++)
    s->inv_id[p->id[a]] = (uint32_t)a;
  free(perm);
}

/* Centre of mass: two groups of particles with masses m1, m2 and
 * displacements / velocities d1, d2: (n1 m1 d1 + n2 m2 d2) / (n1 m1 + n2
 * m2); the bed's particles, moved far, do not count. */
START_TEST(center_of_mass)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  sphsoil_sim *s =
      block("{\"name\": \"cx\", \"type\": \"center_of_mass_displacement\", \"body\": \"soil\","
            " \"component\": \"x\"},"
            "{\"name\": \"cy\", \"type\": \"center_of_mass_displacement\", \"body\": \"soil\","
            " \"component\": \"y\", \"scale\": -1},"
            "{\"name\": \"vx\", \"type\": \"center_of_mass_velocity\", \"body\": \"soil\","
            " \"component\": \"x\"},"
            "{\"name\": \"vy\", \"type\": \"center_of_mass_velocity\", \"body\": \"soil\","
            " \"component\": \"y\"},"
            "{\"name\": \"mean\", \"type\": \"displacement\", \"body\": \"soil\","
            " \"component\": \"x\"}");
  particles *p = &s->p;
  const double m1 = 2.5, m2 = 7.25, d1[2] = {-1.75, 0.5}, d2[2] = {0.25, -2.0};
  const double v1[2] = {3.5, -0.125}, v2[2] = {-0.5, 1.0};
  double n1 = 0, n2 = 0;
  for (size_t a = 0; a < p->n; a++) {
    if (p->body[a] != 0) {
      p->disp[2 * a] = p->disp[2 * a + 1] = 1e3;
      p->vel[2 * a] = p->vel[2 * a + 1] = 1e3;
      p->mass[a] = 1e6;
      continue;
    }
    const int g = p->id[a] % 3 == 0; /* a third of the particles in group 1 */
    p->mass[a] = g ? m1 : m2;
    for (int k = 0; k < 2; k++) {
      p->disp[2 * a + k] = g ? d1[k] : d2[k];
      p->vel[2 * a + k] = g ? v1[k] : v2[k];
    }
    n1 += g;
    n2 += !g;
  }
  ck_assert_double_eq(n1 + n2, 50);
  const double M = n1 * m1 + n2 * m2;
  const double want[4] = {
      (n1 * m1 * d1[0] + n2 * m2 * d2[0]) / M, -(n1 * m1 * d1[1] + n2 * m2 * d2[1]) / M,
      (n1 * m1 * v1[0] + n2 * m2 * v2[0]) / M, (n1 * m1 * v1[1] + n2 * m2 * v2[1]) / M};
  const char *names[4] = {"cx", "cy", "vx", "vy"};
  for (int i = 0; i < 4; i++)
    ck_assert_double_eq_tol(record(s, names[i]), want[i], 1e-14);
  /* the mean displacement is not mass-weighted: it differs here */
  ck_assert_double_eq_tol(record(s, "mean"), (n1 * d1[0] + n2 * d2[0]) / 50, 1e-14);
  ck_assert(fabs(record(s, "mean") - want[0]) > 0.1);
  sphsoil_sim_destroy(s);
}
END_TEST

/* The point monitor follows the particle nearest its point by identity:
 * after the particles are renumbered it reads the same particle. */
START_TEST(point_follows_identity)
{
  sphsoil_sim *s =
      block("{\"name\": \"crest_x\", \"type\": \"point_displacement\", \"point\": [0.31, 0.38],"
            " \"component\": \"x\"},"
            "{\"name\": \"crest_y\", \"type\": \"point_displacement\", \"point\": [0.31, 0.38],"
            " \"component\": \"y\", \"body\": \"soil\"}");
  particles *p = &s->p;
  size_t target = SIZE_MAX;
  for (size_t a = 0; a < p->n; a++) {
    p->disp[2 * a] = 0.01 * (double)p->id[a];
    p->disp[2 * a + 1] = -0.02 * (double)p->id[a];
    if (fabs(p->pos[2 * a] - 0.3) < 1e-9 && fabs(p->pos[2 * a + 1] - 0.4) < 1e-9)
      target = p->id[a]; /* the node nearest (0.31, 0.38) */
  }
  ck_assert_uint_ne(target, SIZE_MAX);
  ck_assert_double_eq(record(s, "crest_x"), 0.01 * (double)target);
  ck_assert_double_eq(record(s, "crest_y"), -0.02 * (double)target);
  const uint32_t before = s->inv_id[target];
  reverse_order(s);
  ck_assert_uint_ne(s->inv_id[target], before); /* it did move in the arrays */
  ck_assert_double_eq(record(s, "crest_x"), 0.01 * (double)target);
  ck_assert_double_eq(record(s, "crest_y"), -0.02 * (double)target);
  sphsoil_sim_destroy(s);
}
END_TEST

/* The front of hand-made (coordinate, mass) pairs: total mass 4. */
START_TEST(front_of_pairs)
{
  double cm[8];
  const double in[8] = {3.0, 1.0, 1.0, 2.0, 2.0, 0.5, 2.5, 0.5};
  const struct {
    double fraction, want;
  } cases[] = {{0.5, 1.0},  {0.51, 2.0}, {0.625, 2.0}, {0.7, 2.5},
               {0.75, 2.5}, {0.76, 3.0}, {1.0, 3.0},   {1e-9, 1.0}};
  for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
    memcpy(cm, in, sizeof cm);
    ck_assert_double_eq(monitors_front(cm, 4, cases[i].fraction), cases[i].want);
  }
  ck_assert(isnan(monitors_front(cm, 0, 0.5)));
}
END_TEST

/* The front on a block: 49 of the 50 particles on their lattice, one
 * runaway at x = 7.25 (2 % of the mass): the 99 % front is the runaway,
 * and the lattice's last column x = 0.9 once it is back; -x, +y, -y the
 * same counted from the other side.  The same after a renumbering.  The
 * fractions avoid exact ties (a running sum equal to fraction x total). */
START_TEST(front_of_block)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  sphsoil_sim *s = block("{\"name\": \"f99\", \"type\": \"front\", \"body\": \"soil\"},"
                         "{\"name\": \"f100\", \"type\": \"front\", \"body\": \"soil\","
                         " \"fraction\": 1},"
                         "{\"name\": \"f49\", \"type\": \"front\", \"body\": \"soil\","
                         " \"fraction\": 0.49},"
                         "{\"name\": \"b99\", \"type\": \"front\", \"body\": \"soil\","
                         " \"direction\": \"-x\"},"
                         "{\"name\": \"b85\", \"type\": \"front\", \"body\": \"soil\","
                         " \"direction\": \"-x\", \"fraction\": 0.85},"
                         "{\"name\": \"top\", \"type\": \"front\", \"body\": \"soil\","
                         " \"direction\": \"+y\", \"fraction\": 0.95},"
                         "{\"name\": \"bot\", \"type\": \"front\", \"body\": \"soil\","
                         " \"direction\": \"-y\", \"fraction\": 0.95}");
  particles *p = &s->p;
  size_t nsoil = 0;
  for (size_t a = 0; a < p->n; a++) {
    if (p->body[a] != 0)
      continue;
    nsoil++;
    ck_assert_uint_lt(p->id[a], 50); /* the first body: case order 0 .. 49 */
    p->pos[2 * a] = 0.1 * (double)(p->id[a] % 10);
    p->pos[2 * a + 1] = 0.1 * (double)(p->id[a] / 10);
    if (p->id[a] == 47) /* x = 0.7, y = 0.4 */
      p->pos[2 * a] = 7.25;
  }
  ck_assert_uint_eq(nsoil, 50);
  for (int pass = 0; pass < 2; pass++) {
    /* 49 lattice particles: up to x = 0.8 there are 45 of 50 (90 %), up to
     * 0.9 49 (98 %): 99 % takes the runaway */
    ck_assert_double_eq(record(s, "f99"), 7.25);
    ck_assert_double_eq(record(s, "f100"), 7.25);
    /* 49 %: 20 particles up to x = 0.3, 25 up to 0.4 */
    ck_assert_double_eq(record(s, "f49"), 0.1 * 4);
    ck_assert_double_eq(record(s, "b99"), 0.0);
    /* x >= 0.2: 40 particles, 80 %; x >= 0.1: 45, 90 % */
    ck_assert_double_eq(record(s, "b85"), 0.1 * 1);
    /* 95 % of 50 = 47.5: rows y = 0 .. 0.4 hold 10 each: the top row */
    ck_assert_double_eq(record(s, "top"), 0.1 * 4);
    ck_assert_double_eq(record(s, "bot"), 0.0);
    reverse_order(s);
  }
  /* 99 % without the runaway: moved back to the lattice, x = 0.9 */
  for (size_t a = 0; a < p->n; a++)
    if (p->body[a] == 0 && p->id[a] == 47)
      p->pos[2 * a] = 0.1 * 7;
  ck_assert_double_eq(record(s, "f99"), 0.1 * 9);
  sphsoil_sim_destroy(s);
}
END_TEST

/* Surface height: the block's top row y = 0.4 plus dx / 2 at every
 * station inside it, above base; one particle lifted to y = 1.3 raises its
 * column only; a station off the block reads 0. */
START_TEST(surface_height)
{
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
  sphsoil_sim *s = block("{\"name\": \"h3\", \"type\": \"surface_height\", \"body\": \"soil\","
                         " \"x\": 0.32},"
                         "{\"name\": \"h4\", \"type\": \"surface_height\", \"body\": \"soil\","
                         " \"x\": 0.38, \"base\": 0.125},"
                         "{\"name\": \"h6\", \"type\": \"surface_height\", \"body\": \"soil\","
                         " \"x\": 0.61},"
                         "{\"name\": \"off\", \"type\": \"surface_height\", \"body\": \"soil\","
                         " \"x\": 2.5},"
                         "{\"name\": \"bed\", \"type\": \"surface_height\", \"body\": \"bed\","
                         " \"x\": 0.61}");
  particles *p = &s->p;
  ck_assert_double_eq_tol(record(s, "h3"), 0.45, 1e-15);
  ck_assert_double_eq_tol(record(s, "h4"), 0.45 - 0.125, 1e-15);
  ck_assert_double_eq_tol(record(s, "h6"), 0.45, 1e-15);
  ck_assert_double_eq(record(s, "off"), 0.0);
  ck_assert_double_eq_tol(record(s, "bed"), -0.1 + 0.05, 1e-15); /* the bed's top row */
  for (size_t a = 0; a < p->n; a++)
    if (p->body[a] == 0 && fabs(p->pos[2 * a] - 0.4) < 1e-9 && p->pos[2 * a + 1] < 1e-9)
      p->pos[2 * a + 1] = 1.3; /* the bottom particle of column x = 0.4 */
  ck_assert_double_eq_tol(record(s, "h3"), 0.45, 1e-15);
  ck_assert_double_eq_tol(record(s, "h4"), 1.35 - 0.125, 1e-15);
  ck_assert_double_eq_tol(record(s, "h6"), 0.45, 1e-15);
  sphsoil_sim_destroy(s);
}
END_TEST

/* Units and descriptions of the new monitors come from the series table. */
START_TEST(units)
{
  sphsoil_sim *s = block("{\"name\": \"c\", \"type\": \"center_of_mass_displacement\","
                         " \"body\": \"soil\", \"component\": \"x\"},"
                         "{\"name\": \"v\", \"type\": \"center_of_mass_velocity\","
                         " \"body\": \"soil\", \"component\": \"y\"},"
                         "{\"name\": \"f\", \"type\": \"front\", \"body\": \"soil\"},"
                         "{\"name\": \"h\", \"type\": \"surface_height\", \"body\": \"soil\","
                         " \"x\": 0.5}");
  const char *want[4][2] = {{"c", "m"}, {"v", "m/s"}, {"f", "m"}, {"h", "m"}};
  for (int i = 0; i < 4; i++) {
    const size_t col = column_of(s, want[i][0]);
    ck_assert_str_eq(sphsoil_sim_series_units(s, col), want[i][1]);
    ck_assert_ptr_nonnull(strstr(sphsoil_sim_series_description(s, col), i == 2 ? "front"
                                                                         : i == 3
                                                                             ? "top"
                                                                             : "centre of mass"));
  }
  sphsoil_sim_destroy(s);
}
END_TEST

/* Bad input: each error names the JSON path. */
static void expect_error(const char *monitors, const char *path, const char *sub)
{
  char json[4096];
  snprintf(json, sizeof json, block_case, monitors);
  sphsoil_case *c = NULL;
  sphsoil_case_from_json(json, strlen(json), NULL, &c);
  ck_assert_ptr_nonnull(c);
  ck_assert_int_eq(sphsoil_case_validate(c), SPHSOIL_ERR_CASE);
  ck_assert_msg(tu_has_error(c, path, sub), "no error '%s: ...%s...' in:\n%s", path, sub,
                sphsoil_case_errmsg(c));
  sphsoil_case_destroy(c);
}

START_TEST(bad_input)
{
  expect_error("{\"name\": \"f\", \"type\": \"front\", \"body\": \"sol\"}", "monitors[0].body",
               "sol");
  expect_error("{\"name\": \"f\", \"type\": \"front\"}", "monitors[0].body",
               "missing required key 'body'");
  expect_error("{\"name\": \"f\", \"type\": \"front\", \"body\": \"soil\", \"fraction\": 0}",
               "monitors[0].fraction", "");
  expect_error("{\"name\": \"f\", \"type\": \"front\", \"body\": \"soil\", \"fraction\": 1.01}",
               "monitors[0].fraction", "");
  expect_error("{\"name\": \"f\", \"type\": \"front\", \"body\": \"soil\", \"direction\": \"x\"}",
               "monitors[0].direction", "must be one of");
  expect_error("{\"name\": \"f\", \"type\": \"front\", \"body\": \"soil\", \"component\": \"x\"}",
               "monitors[0].component", "not used by type 'front'");
  expect_error("{\"name\": \"h\", \"type\": \"surface_height\", \"body\": \"soil\"}",
               "monitors[0].x", "missing required key 'x'");
  expect_error("{\"name\": \"c\", \"type\": \"center_of_mass_velocity\", \"body\": \"soil\"}",
               "monitors[0].component", "missing required key");
  expect_error("{\"name\": \"c\", \"type\": \"center_of_mass_displacement\", \"body\": \"soil\","
               " \"component\": \"x\", \"fraction\": 0.5}",
               "monitors[0].fraction", "not used by type");
  expect_error("{\"name\": \"p\", \"type\": \"point_displacement\", \"component\": \"x\","
               " \"point\": [0.1, 0.1], \"x\": 0.5}",
               "monitors[0].x", "not used by type");
}
END_TEST

int main(void)
{
  Suite *s = suite_create("monitors");
  TCase *tc = tcase_create("monitors");
  tcase_set_timeout(tc, 60);
  tcase_add_test(tc, center_of_mass);
  tcase_add_test(tc, point_follows_identity);
  tcase_add_test(tc, front_of_pairs);
  tcase_add_test(tc, front_of_block);
  tcase_add_test(tc, surface_height);
  tcase_add_test(tc, units);
  tcase_add_test(tc, bad_input);
  suite_add_tcase(s, tc);
  return tu_run_suite(s) ? EXIT_FAILURE : EXIT_SUCCESS;
}
