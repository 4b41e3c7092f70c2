/*
 * test_records.c -- ground-motion records: the two-column text format and
 * the PEER NGA .AT2 format (lib/records.c), and records named by a case.
 * The AT2 fixtures in tests/data/ follow the layout of the PEER NGA
 * database files (4 header lines, the 4th with NPTS and DT, then values in
 * g, five per line; CRLF line ends in sample.at2 as in many PEER files).
 */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "case.h"
#include "records.h"
#include "sphsoil.h"
#include "testutil.h"

START_TEST(two_column_text)
{
  const char *text = "# t a\n\n0, 0.5\n0.1\t-1.25 # comment\n  0.25 , 2e-1\r\n0.4 3\n";
  cfg_record r;
  char err[256];
  ck_assert_int_eq(rec_parse_two_column(text, 1.0, &r, err, sizeof err), 0);
  ck_assert_uint_eq(r.n, 4);
  ck_assert_double_eq(r.t[1], 0.1);
  ck_assert_double_eq(r.v[1], -1.25);
  ck_assert_double_eq(r.t[2], 0.25);
  ck_assert_double_eq(r.v[2], 0.2);
  ck_assert_double_eq(r.v[3], 3.0);
  rec_free(&r);
  /* in g */
  ck_assert_int_eq(rec_parse_two_column("0 0.5\n1 -0.25\n", REC_G, &r, err, sizeof err), 0);
  ck_assert_double_eq_tol(r.v[0], 0.5 * 9.80665, 1e-12);
  ck_assert_double_eq_tol(r.v[1], -0.25 * 9.80665, 1e-12);
  rec_free(&r);
}
END_TEST

START_TEST(two_column_errors)
{
  cfg_record r;
  char err[256];
  ck_assert_int_eq(rec_parse_two_column("0 1\n0.1\n", 1.0, &r, err, sizeof err), -1);
  ck_assert_ptr_nonnull(strstr(err, "line 2"));
  ck_assert_ptr_null(r.t);
  ck_assert_int_eq(rec_parse_two_column("0 1\n0.1 2 3\n", 1.0, &r, err, sizeof err), -1);
  ck_assert_ptr_nonnull(strstr(err, "line 2: more than 2 numbers"));
  ck_assert_int_eq(rec_parse_two_column("0 1\n0.1 abc\n", 1.0, &r, err, sizeof err), -1);
  ck_assert_ptr_nonnull(strstr(err, "'abc'"));
  ck_assert_int_eq(rec_parse_two_column("0 1\n0.1 nan\n", 1.0, &r, err, sizeof err), -1);
  ck_assert_ptr_nonnull(strstr(err, "finite"));
  ck_assert_int_eq(rec_parse_two_column("0 1\n0.2 2\n# x\n0.2 3\n", 1.0, &r, err, sizeof err), -1);
  ck_assert_msg(strstr(err, "line 4: time 0.2 does not increase") != NULL, "%s", err);
  ck_assert_int_eq(rec_parse_two_column("# nothing\n0 1\n", 1.0, &r, err, sizeof err), -1);
  ck_assert_ptr_nonnull(strstr(err, "at least 2 points"));
}
END_TEST

START_TEST(at2_file)
{
  cfg_record r;
  char err[256];
  static const double g[12] = {.2441737E-03, .2441737E-03, .3120000E-02, -.1250000E-01,
                               0.0,          .1,           -.2,          .03,
                               .04,          -.05,         .006,         -.0007};
  size_t i;
  ck_assert_msg(rec_read_file("tests/data/sample.at2", REC_AT2, REC_G, &r, err, sizeof err) == 0,
                "%s", err);
  ck_assert_uint_eq(r.n, 12);
  for (i = 0; i < 12; i++) {
    ck_assert_double_eq_tol(r.t[i], 0.01 * (double)i, 1e-15);
    ck_assert_double_eq_tol(r.v[i], g[i] * 9.80665, 1e-15);
  }
  rec_free(&r);
  /* the older header "n dt NPTS, DT" */
  ck_assert_msg(rec_read_file("tests/data/sample_old.at2", REC_AT2, 1.0, &r, err, sizeof err) == 0,
                "%s", err);
  ck_assert_uint_eq(r.n, 5);
  ck_assert_double_eq_tol(r.t[4], 0.02, 1e-15);
  ck_assert_double_eq_tol(r.v[3], -0.004, 1e-15);
  rec_free(&r);
}
END_TEST

START_TEST(at2_errors)
{
  cfg_record r;
  char err[256];
  const char *h = "A\nB\nC\n";
  char text[512];
  snprintf(text, sizeof text, "%sNPTS=  4, DT= .01 SEC\n 1 2 3\n", h);
  ck_assert_int_eq(rec_parse_at2(text, 1.0, &r, err, sizeof err), -1);
  ck_assert_msg(strstr(err, "3 values, but the header says NPTS = 4") != NULL, "%s", err);
  snprintf(text, sizeof text, "%sNPTS=  2, DT= .01 SEC\n 1 2 3\n", h);
  ck_assert_int_eq(rec_parse_at2(text, 1.0, &r, err, sizeof err), -1);
  ck_assert_ptr_nonnull(strstr(err, "more values than NPTS"));
  snprintf(text, sizeof text, "%sNPTS=  2, DT= 0 SEC\n 1 2\n", h);
  ck_assert_int_eq(rec_parse_at2(text, 1.0, &r, err, sizeof err), -1);
  ck_assert_ptr_nonnull(strstr(err, "DT must be > 0"));
  snprintf(text, sizeof text, "%sno header here\n 1 2\n", h);
  ck_assert_int_eq(rec_parse_at2(text, 1.0, &r, err, sizeof err), -1);
  ck_assert_ptr_nonnull(strstr(err, "line 4"));
  ck_assert_int_eq(rec_parse_at2("A\nB\n", 1.0, &r, err, sizeof err), -1);
  ck_assert_ptr_nonnull(strstr(err, "4 lines"));
  snprintf(text, sizeof text, "%sDT= .005 SEC, NPTS= 2\n 1 x\n", h);
  ck_assert_int_eq(rec_parse_at2(text, 1.0, &r, err, sizeof err), -1);
  ck_assert_msg(strstr(err, "line 5: not a finite number: 'x'") != NULL, "%s", err);
}
END_TEST

START_TEST(unreadable_file)
{
  cfg_record r;
  char err[256];
  ck_assert_int_eq(
      rec_read_file("tests/data/no_such_record.at2", REC_AT2, REC_G, &r, err, sizeof err), -1);
  ck_assert_msg(strstr(err, "cannot read 'tests/data/no_such_record.at2'") != NULL, "%s", err);
}
END_TEST

/* Records named by a case: resolved relative to the case file, converted
 * to m/s^2 (AT2 defaults to g), scale kept for records. */
START_TEST(records_in_case)
{
  sphsoil_case *c = NULL;
  const cfg_case *cfg;
  const cfg_accel *base, *body;
  ck_assert_int_eq(sphsoil_case_from_file("tests/data/record_case.json", &c), SPHSOIL_OK);
  cfg = case_config(c);
  ck_assert_ptr_nonnull(cfg);
  base = &cfg->stages[0].base_accel;
  body = &cfg->stages[0].body_accel;
  ck_assert_int_eq(base->type, ACCEL_RECORD);
  ck_assert_uint_eq(base->record.n, 12);
  ck_assert_double_eq_tol(base->record.v[5], 0.1 * 9.80665, 1e-12);
  ck_assert_double_eq(base->scale, 0.5);
  ck_assert_int_eq(base->baseline_correct, 1);
  ck_assert_int_eq(body->type, ACCEL_RECORD);
  ck_assert_uint_eq(body->record.n, 5);
  ck_assert_double_eq(body->record.v[2], -2.5); /* m/s2 by default for two_column */
  ck_assert_double_eq(body->start, 0.01);
  ck_assert_ptr_nonnull(strstr(sphsoil_case_effective_json(c), "\"units\":\t\"g\""));
  sphsoil_case_destroy(c);
}
END_TEST

START_TEST(inline_record_units)
{
  const char *json =
      "{\"schema_version\": 1, \"lattice\": {\"dx\": 0.1},"
      " \"materials\": [{\"name\": \"m\", \"model\": \"elastic\", \"density\": 1800,"
      "   \"young\": 1e7, \"poisson\": 0.3}],"
      " \"bodies\": [{\"name\": \"b\", \"material\": \"m\", \"shape\": {\"type\": \"rectangle\","
      "   \"min\": [0, 0], \"max\": [1, 1]}}],"
      " \"stages\": [{\"duration\": 1, \"acceleration\": {\"type\": \"record\","
      "   \"record\": {\"points\": [[0, 0], [0.5, 0.25], [1, 0]], \"units\": \"g\"}}}]}";
  sphsoil_case *c = NULL;
  const cfg_case *cfg;
  ck_assert_int_eq(sphsoil_case_from_json(json, strlen(json), NULL, &c), SPHSOIL_OK);
  cfg = case_config(c);
  ck_assert_uint_eq(cfg->stages[0].body_accel.record.n, 3);
  ck_assert_double_eq_tol(cfg->stages[0].body_accel.record.v[1], 0.25 * 9.80665, 1e-12);
  sphsoil_case_destroy(c);
}
END_TEST

int main(void)
{
  Suite *s = suite_create("records");
  TCase *tc = tcase_create("records");
  tcase_add_test(tc, two_column_text);
  tcase_add_test(tc, two_column_errors);
  tcase_add_test(tc, at2_file);
  tcase_add_test(tc, at2_errors);
  tcase_add_test(tc, unreadable_file);
  tcase_add_test(tc, records_in_case);
  tcase_add_test(tc, inline_record_units);
  suite_add_tcase(s, tc);
  return tu_run_suite(s) ? EXIT_FAILURE : EXIT_SUCCESS;
}
