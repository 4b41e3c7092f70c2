/*
 * testutil.c -- helpers shared by the test suites.
 */
#include "testutil.h"

#include <check.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

sphsoil_case *tu_case_json(const char *json)
{
  sphsoil_case *c = NULL;
  sphsoil_status st = sphsoil_case_from_json(json, strlen(json), NULL, &c);
  ck_assert_ptr_nonnull(c);
  ck_assert_msg(st == SPHSOIL_OK, "case invalid: %s", sphsoil_case_errmsg(c));
  return c;
}

sphsoil_case *tu_case_file(const char *path)
{
  sphsoil_case *c = NULL;
  sphsoil_status st = sphsoil_case_from_file(path, &c);
  ck_assert_ptr_nonnull(c);
  ck_assert_msg(st == SPHSOIL_OK, "%s invalid: %s", path, sphsoil_case_errmsg(c));
  return c;
}

sphsoil_sim *tu_sim(const sphsoil_case *c)
{
  char err[1024] = "";
  sphsoil_sim *s = NULL;
  sphsoil_status st = sphsoil_sim_create(c, &s, err, sizeof err);
  ck_assert_msg(st == SPHSOIL_OK && s, "sim_create: %s (%s)", err, sphsoil_status_string(st));
  return s;
}

double *tu_series(const sphsoil_sim *s, const char *name, size_t *n)
{
  *n = sphsoil_sim_series_length(s);
  double *v = malloc((*n + 1) * sizeof *v);
  ck_assert_ptr_nonnull(v);
  ck_assert_msg(sphsoil_sim_get_series(s, name, v, *n) == SPHSOIL_OK, "no series %s", name);
  return v;
}

double *tu_field(const sphsoil_sim *s, const char *name)
{
  const size_t n = sphsoil_sim_particle_count(s) * (size_t)sphsoil_field_components(name);
  double *v = malloc((n + 1) * sizeof *v);
  ck_assert_ptr_nonnull(v);
  ck_assert_msg(sphsoil_sim_get_field(s, name, v, n) == SPHSOIL_OK, "no field %s", name);
  return v;
}

int tu_has_error(const sphsoil_case *c, const char *path, const char *sub)
{
  for (size_t i = 0; i < sphsoil_case_error_count(c); i++) {
    const char *p, *m;
    ck_assert_int_eq(sphsoil_case_error(c, i, &p, &m), SPHSOIL_OK);
    if (strcmp(p, path) == 0 && strstr(m, sub))
      return 1;
  }
  return 0;
}

double tu_rand(unsigned long long *state)
{
  *state = *state * 6364136223846793005ULL + 1442695040888963407ULL;
  return (double)(*state >> 11) / 9007199254740992.0;
}

char *tu_tmpname(const char *suffix)
{
  static int counter;
  const char *dir = getenv("TMPDIR");
  if (!dir)
    dir = "/tmp";
  char *p = malloc(4096);
  ck_assert_ptr_nonnull(p);
  snprintf(p, 4096, "%s/sphsoil-test-%ld-%d%s", dir, (long)getpid(), counter++, suffix);
  return p;
}

int tu_run_suite(Suite *s)
{
  SRunner *sr = srunner_create(s);
  srunner_run_all(sr, CK_NORMAL);
  const int failed = srunner_ntests_failed(sr);
  srunner_free(sr);
  return failed;
}
