/*
 * test_sim.c -- the simulation API: status codes and messages, stop from
 * another thread, progress, two simulations at once, thread-count
 * independence, results written and read back with the library's reader.
 */
#define _DEFAULT_SOURCE
#include <check.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "mohr_coulomb.h"
#include "sim.h"
#include "testutil.h"

/* A small elastic column on a fixed base under gravity. */
static const char column_case[] =
    "{\"schema_version\": 1, \"name\": \"column\", \"lattice\": {\"dx\": 0.05},"
    " \"materials\": [{\"name\": \"m\", \"model\": \"elastic\", \"density\": 1800,"
    "   \"young\": 1.0e7, \"poisson\": 0.3}],"
    " \"bodies\": [{\"name\": \"soil\", \"material\": \"m\","
    "    \"shape\": {\"type\": \"rectangle\", \"min\": [-0.025, -0.025], \"max\": [0.475, 0.975]}},"
    "   {\"name\": \"base\", \"material\": \"m\", \"kind\": \"fixed\","
    "    \"shape\": {\"type\": \"rectangle\", \"min\": [-0.025, -0.175], \"max\": [0.475, "
    "-0.025]}}],"
    " \"monitors\": [{\"name\": \"top\", \"type\": \"point_displacement\", \"point\": [0.2, 0.95],"
    "   \"component\": \"y\"}],"
    " \"stages\": [{\"name\": \"settle\", \"duration\": %g, \"gravity\": [0, -9.81],"
    "   \"output\": {\"frame_interval\": %g}}]}";

/* Remove a result file and its XDMF sidecar; frees path. */
static void remove_result(char *path)
{
  char xmf[4096];
  snprintf(xmf, sizeof xmf, "%s", path);
  strcpy(xmf + strlen(xmf) - 3, ".xmf");
  unlink(xmf);
  unlink(path);
  free(path);
}

/* Run s to its end writing a result file (*path, malloc'd), and open it. */
static sphsoil_result *run_to_result(sphsoil_sim *s, char **path)
{
  sphsoil_result *r = NULL;
  char err[512];
  *path = tu_tmpname(".h5");
  ck_assert_int_eq(sphsoil_sim_open_output(s, *path), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_sim_run(s), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_sim_close_output(s), SPHSOIL_OK);
  ck_assert_msg(sphsoil_result_open(*path, &r, err, sizeof err) == SPHSOIL_OK, "%s", err);
  return r;
}

static sphsoil_sim *column(double duration)
{
  char json[4096];
  snprintf(json, sizeof json, column_case, duration, duration / 4);
  sphsoil_case *c = tu_case_json(json);
  sphsoil_sim *s = tu_sim(c);
  sphsoil_case_destroy(c);
  return s;
}

START_TEST(status_codes)
{
  ck_assert_int_eq(SPHSOIL_OK, 0);
  ck_assert_str_eq(sphsoil_status_string(SPHSOIL_OK), "ok");
  ck_assert_int_eq(sphsoil_version_number(), SPHSOIL_VERSION_NUMBER);
  ck_assert_str_eq(sphsoil_version_string(), SPHSOIL_VERSION_STRING);
  for (int st = 0; st <= SPHSOIL_ERR_CUT_SHORT; st++)
    ck_assert_str_ne(sphsoil_status_string((sphsoil_status)st), "unknown status");
  sphsoil_sim *out = (sphsoil_sim *)&out;
  char err[256];
  ck_assert_int_eq(sphsoil_sim_create(NULL, &out, err, sizeof err), SPHSOIL_ERR_ARG);
  ck_assert_ptr_null(out);
  ck_assert_int_eq(sphsoil_sim_advance(NULL, 1.0, 0), SPHSOIL_ERR_ARG);
  sphsoil_sim_destroy(NULL); /* no-op */
  /* an invalid case cannot make a simulation, and says why */
  sphsoil_case *c = NULL;
  ck_assert_int_eq(sphsoil_case_from_json("{}", 2, NULL, &c), SPHSOIL_ERR_CASE);
  ck_assert_int_eq(sphsoil_sim_create(c, &out, err, sizeof err), SPHSOIL_ERR_CASE);
  ck_assert_ptr_null(out);
  ck_assert_ptr_nonnull(strstr(err, "schema_version"));
  sphsoil_case_destroy(c);
  /* a file that does not exist */
  ck_assert_int_eq(sphsoil_case_from_file("/nonexistent/case.json", &c), SPHSOIL_ERR_IO);
  sphsoil_case_destroy(c);

  sphsoil_sim *s = column(0.01);
  ck_assert_int_eq(sphsoil_sim_set_threads(s, -1), SPHSOIL_ERR_ARG);
  ck_assert_ptr_nonnull(strstr(sphsoil_sim_errmsg(s), "threads"));
  /* 0: by the particle count (parallel.h), one thread for this small column */
  ck_assert_int_eq(sphsoil_sim_set_threads(s, 0), SPHSOIL_OK);
  ck_assert_int_eq(s->nthreads, par_threads_for(sphsoil_sim_particle_count(s)));
  ck_assert_int_eq(par_threads_for(PAR_PARTICLES_PER_THREAD - 1), 1);
  ck_assert_int_eq(par_threads_for(0), 1);
  ck_assert_int_eq(par_threads_for(1000000), (int)sysconf(_SC_NPROCESSORS_ONLN));
  double buf[4];
  ck_assert_int_eq(sphsoil_sim_get_field(s, "velocity", buf, 4), SPHSOIL_ERR_RANGE);
  ck_assert_int_eq(sphsoil_sim_get_field(s, "nonsense", buf, 4), SPHSOIL_ERR_NOTFOUND);
  ck_assert_int_eq(sphsoil_sim_get_series(s, "nonsense", buf, 4), SPHSOIL_ERR_NOTFOUND);
  ck_assert_int_eq(sphsoil_sim_set_field(s, "density", buf, 4), SPHSOIL_ERR_ARG);
  ck_assert_int_eq(sphsoil_sim_set_field(s, "stress", buf, 4), SPHSOIL_ERR_RANGE);
  ck_assert_int_eq(sphsoil_sim_open_output(s, "/nonexistent-dir/x.h5"), SPHSOIL_ERR_HDF5);
  ck_assert_ptr_nonnull(strstr(sphsoil_sim_errmsg(s), "/nonexistent-dir/x.h5"));
  ck_assert_int_eq(sphsoil_field_components("stress"), 4);
  ck_assert_int_eq(sphsoil_field_components("bogus"), 0);
  sphsoil_sim_destroy(s);
}
END_TEST

/* A particle moving faster than the P-wave speed is a blow-up: the run
 * stops with SPHSOIL_ERR_UNSTABLE, names the particle, and refuses to go on. */
START_TEST(blow_up_is_reported)
{
  sphsoil_sim *s = column(0.01);
  const size_t n = sphsoil_sim_particle_count(s);
  double *v = calloc(2 * n, sizeof *v);
  v[2 * 7] = 500.0; /* particle 7, far above c = 86.5 m/s */
  ck_assert_int_eq(sphsoil_sim_set_field(s, "velocity", v, 2 * n), SPHSOIL_OK);
  char *path = tu_tmpname(".h5");
  ck_assert_int_eq(sphsoil_sim_open_output(s, path), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_sim_run(s), SPHSOIL_ERR_UNSTABLE);
  ck_assert_ptr_nonnull(strstr(sphsoil_sim_errmsg(s), "particle 7 "));
  ck_assert_ptr_nonnull(strstr(sphsoil_sim_stop_reason(s), "unstable"));
  ck_assert_int_eq(sphsoil_sim_run(s), SPHSOIL_ERR_STATE);
  ck_assert_int_eq(sphsoil_sim_close_output(s), SPHSOIL_OK);
  /* the file is readable and says why the run stopped */
  sphsoil_result *r = NULL;
  char err[512];
  ck_assert_msg(sphsoil_result_open(path, &r, err, sizeof err) == SPHSOIL_OK, "%s", err);
  ck_assert_ptr_nonnull(strstr(sphsoil_result_stop_reason(r), "unstable: particle 7 "));
  ck_assert_uint_ge(sphsoil_result_frame_count(r), 1);
  sphsoil_result_close(r);
  unlink(path);
  strcpy(path + strlen(path) - 3, ".xmf");
  unlink(path);
  free(path);
  free(v);
  sphsoil_sim_destroy(s);
}
END_TEST

static void *stopper(void *arg)
{
  usleep(100000);
  sphsoil_sim_request_stop(arg);
  return NULL;
}

START_TEST(stop_from_another_thread)
{
  sphsoil_sim *s = column(1000.0);
  pthread_t th;
  pthread_create(&th, NULL, stopper, s);
  ck_assert_int_eq(sphsoil_sim_run(s), SPHSOIL_STOPPED);
  pthread_join(th, NULL);
  ck_assert_int_gt(sphsoil_sim_step(s), 0);
  ck_assert(!sphsoil_sim_finished(s));
  sphsoil_progress p;
  ck_assert_int_eq(sphsoil_sim_progress(s, &p), SPHSOIL_OK);
  ck_assert_int_eq(p.step, sphsoil_sim_step(s));
  ck_assert(p.fraction > 0 && p.fraction < 1);
  /* it can go on after a stop */
  const long before = sphsoil_sim_step(s);
  ck_assert_int_eq(sphsoil_sim_advance(s, HUGE_VAL, 10), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_sim_step(s), before + 10);
  sphsoil_sim_destroy(s);
}
END_TEST

static int count_calls(const sphsoil_progress *p, void *user)
{
  int *n = user;
  (*n)++;
  return p->time > 0.02; /* ask to stop */
}

START_TEST(progress_callback_can_stop)
{
  sphsoil_sim *s = column(0.1);
  int calls = 0;
  ck_assert_int_eq(sphsoil_sim_set_progress_callback(s, count_calls, &calls, 0.0), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_sim_run(s), SPHSOIL_STOPPED);
  ck_assert_int_gt(calls, 1);
  ck_assert(sphsoil_sim_time(s) > 0.02 && sphsoil_sim_time(s) < 0.1);
  sphsoil_sim_destroy(s);
}
END_TEST

typedef struct job {
  int threads;
  double *series;
  size_t n;
} job;

static void *run_job(void *arg)
{
  job *j = arg;
  sphsoil_sim *s = column(0.05);
  sphsoil_sim_set_threads(s, j->threads);
  if (sphsoil_sim_run(s) == SPHSOIL_OK) {
    j->n = sphsoil_sim_series_length(s);
    j->series = malloc(j->n * sizeof *j->series);
    sphsoil_sim_get_series(s, "top", j->series, j->n);
  }
  sphsoil_sim_destroy(s);
  return NULL;
}

/* Two simulations in one process at once give what each gives alone, and
 * the thread count does not change a single bit. */
START_TEST(two_simulations_at_once)
{
  job alone = {1, NULL, 0};
  run_job(&alone);
  ck_assert_ptr_nonnull(alone.series);
  job a = {1, NULL, 0}, b = {2, NULL, 0};
  pthread_t ta, tb;
  pthread_create(&ta, NULL, run_job, &a);
  pthread_create(&tb, NULL, run_job, &b);
  pthread_join(ta, NULL);
  pthread_join(tb, NULL);
  ck_assert_ptr_nonnull(a.series);
  ck_assert_ptr_nonnull(b.series);
  ck_assert_uint_eq(a.n, alone.n);
  ck_assert_uint_eq(b.n, alone.n);
  ck_assert_int_eq(memcmp(a.series, alone.series, a.n * sizeof(double)), 0);
  ck_assert_int_eq(memcmp(b.series, alone.series, b.n * sizeof(double)), 0);
  double lowest = 0;
  for (size_t i = 0; i < alone.n; i++)
    lowest = fmin(lowest, alone.series[i]);
  ck_assert(lowest < -1e-3); /* the top went down under gravity */
  free(alone.series);
  free(a.series);
  free(b.series);
}
END_TEST

/* A short run's HDF5 file reopens with the library's reader and holds every
 * dataset of docs/design.md section 5 with the right shapes. */
START_TEST(results_read_back)
{
  sphsoil_sim *s = column(0.02);
  char *path = tu_tmpname(".h5");
  ck_assert_int_eq(sphsoil_sim_open_output(s, path), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_sim_run(s), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_sim_close_output(s), SPHSOIL_OK);
  const size_t n = sphsoil_sim_particle_count(s);
  double *pos = tu_field(s, "position");
  size_t ns;
  double *ts = tu_series(s, "time", &ns);
  sphsoil_result *r = NULL;
  char err[512];
  ck_assert_msg(sphsoil_result_open(path, &r, err, sizeof err) == SPHSOIL_OK, "%s", err);
  ck_assert_str_eq(sphsoil_result_stop_reason(r), "finished");
  ck_assert_str_eq(sphsoil_result_version(r), SPHSOIL_VERSION_STRING);
  ck_assert_ptr_nonnull(strstr(sphsoil_result_case_json(r), "\"column\""));
  ck_assert_uint_eq(sphsoil_result_particle_count(r), n);
  ck_assert_uint_eq(sphsoil_result_frame_count(r), 5); /* t = 0, T/4, ..., T */
  const char *fields[] = {"position",       "velocity",     "displacement", "stress", "density",
                          "plastic_strain", "shear_strain", "material",     "kind"};
  const int comps[] = {2, 2, 2, 4, 1, 1, 1, 1, 1};
  double *buf = malloc(4 * n * sizeof *buf);
  for (size_t f = 0; f < sizeof fields / sizeof fields[0]; f++) {
    ck_assert_msg(sphsoil_result_read_field(r, 4, fields[f], buf, (size_t)comps[f] * n) ==
                      SPHSOIL_OK,
                  "field %s", fields[f]);
    if (comps[f] > 1)
      ck_assert_int_eq(sphsoil_result_read_field(r, 4, fields[f], buf, (size_t)comps[f] * n - 1),
                       SPHSOIL_ERR_RANGE);
  }
  ck_assert_int_eq(sphsoil_result_read_field(r, 4, "position", buf, 2 * n), SPHSOIL_OK);
  ck_assert_int_eq(memcmp(buf, pos, 2 * n * sizeof *buf), 0);
  double t4;
  long st4;
  ck_assert_int_eq(sphsoil_result_frame_time(r, 4, &t4, &st4), SPHSOIL_OK);
  ck_assert_double_eq_tol(t4, 0.02, 1e-12);
  ck_assert_int_eq(st4, sphsoil_sim_step(s));
  ck_assert_uint_eq(sphsoil_result_series_length(r), ns);
  double *rt = malloc(ns * sizeof *rt);
  const char *series[] = {"time", "step", "dt", "kinetic_energy", "top"};
  for (size_t i = 0; i < 5; i++)
    ck_assert_int_eq(sphsoil_result_read_series(r, series[i], rt, ns), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_result_read_series(r, "time", rt, ns), SPHSOIL_OK);
  ck_assert_int_eq(memcmp(rt, ts, ns * sizeof *rt), 0);
  sphsoil_result_close(r);
  /* the XDMF sidecar is there */
  char xmf[4096];
  snprintf(xmf, sizeof xmf, "%s", path);
  strcpy(xmf + strlen(xmf) - 3, ".xmf");
  ck_assert_int_eq(access(xmf, R_OK), 0);
  unlink(xmf);
  unlink(path);
  free(path);
  free(buf);
  free(rt);
  free(ts);
  free(pos);
  sphsoil_sim_destroy(s);
}
END_TEST

/* The field table (sphsoil_field_*): every name has units, a description
 * and component names; sphsoil_sim_get_field reads every name; the stored
 * fields come first, and a result frame holds each of them with exactly
 * the values sphsoil_sim_get_field gives; set_field takes the settable
 * ones only and names them when refusing another. */
START_TEST(field_table)
{
  const size_t nf = sphsoil_field_count();
  ck_assert_uint_ge(nf, 9);
  ck_assert_ptr_null(sphsoil_field_name(nf));
  ck_assert_ptr_null(sphsoil_field_units("bogus"));
  ck_assert_ptr_null(sphsoil_field_description("bogus"));
  ck_assert_int_eq(sphsoil_field_stored("bogus"), 0);
  ck_assert_str_eq(sphsoil_field_units("stress"), "Pa");
  ck_assert_str_eq(sphsoil_field_component_name("stress", 3), "xy");
  ck_assert_ptr_null(sphsoil_field_component_name("stress", 4));
  ck_assert_ptr_null(sphsoil_field_component_name("density", 0));

  sphsoil_sim *s = column(0.01);
  char *path;
  sphsoil_result *r = run_to_result(s, &path);
  const size_t n = sphsoil_sim_particle_count(s), last = sphsoil_result_frame_count(r) - 1;
  double *a = malloc(4 * n * sizeof *a), *b = malloc(4 * n * sizeof *b);
  int seen_unstored = 0;
  for (size_t i = 0; i < nf; i++) {
    const char *nm = sphsoil_field_name(i);
    const int k = sphsoil_field_components(nm);
    ck_assert_msg(k >= 1 && k <= 4, "%s: %d components", nm, k);
    ck_assert_msg(sphsoil_field_units(nm)[0] && sphsoil_field_description(nm)[0], "%s", nm);
    for (int c = 0; c < k; c++)
      ck_assert_msg(k == 1 || sphsoil_field_component_name(nm, c), "%s component %d", nm, c);
    for (size_t j = 0; j < i; j++)
      ck_assert_str_ne(sphsoil_field_name(j), nm);
    ck_assert_int_eq(sphsoil_sim_get_field(s, nm, a, (size_t)k * n - 1), SPHSOIL_ERR_RANGE);
    ck_assert_int_eq(sphsoil_sim_get_field(s, nm, a, (size_t)k * n), SPHSOIL_OK);
    if (sphsoil_field_stored(nm)) {
      ck_assert_msg(!seen_unstored, "stored field %s after an unstored one", nm);
      ck_assert_int_eq(sphsoil_result_read_field(r, last, nm, b, (size_t)k * n), SPHSOIL_OK);
      ck_assert_msg(memcmp(a, b, (size_t)k * n * sizeof *a) == 0, "%s: file and sim differ", nm);
    } else {
      seen_unstored = 1;
      ck_assert_int_eq(sphsoil_result_read_field(r, last, nm, b, (size_t)k * n),
                       SPHSOIL_ERR_NOTFOUND);
      ck_assert_ptr_nonnull(strstr(sphsoil_result_errmsg(r), "shear_strain"));
    }
    sphsoil_status st = sphsoil_sim_set_field(s, nm, a, (size_t)k * n);
    if (sphsoil_field_settable(nm)) {
      ck_assert_msg(st == SPHSOIL_OK, "set %s: %s", nm, sphsoil_sim_errmsg(s));
    } else {
      ck_assert_int_eq(st, SPHSOIL_ERR_ARG);
      ck_assert_ptr_nonnull(strstr(sphsoil_sim_errmsg(s), "velocity, stress, plastic_strain"));
    }
  }
  ck_assert_int_eq(sphsoil_sim_set_field(s, "bogus", a, 4 * n), SPHSOIL_ERR_NOTFOUND);
  sphsoil_result_close(r);
  remove_result(path);
  free(a);
  free(b);
  sphsoil_sim_destroy(s);
}
END_TEST

/* Series units: fixed for the built-ins, from type and options for the
 * monitors; the result file carries the same as attributes. */
START_TEST(series_units)
{
  static const char json[] =
      "{\"schema_version\": 1, \"name\": \"column\", \"lattice\": {\"dx\": 0.05},"
      " \"materials\": [{\"name\": \"m\", \"model\": \"elastic\", \"density\": 1800,"
      "   \"young\": 1.0e7, \"poisson\": 0.3}],"
      " \"bodies\": [{\"name\": \"soil\", \"material\": \"m\","
      "    \"shape\": {\"type\": \"rectangle\", \"min\": [0, 0], \"max\": [0.2, 0.2]}},"
      "   {\"name\": \"base\", \"material\": \"m\", \"kind\": \"fixed\","
      "    \"shape\": {\"type\": \"rectangle\", \"min\": [0, -0.15], \"max\": [0.2, 0]}}],"
      " \"monitors\": ["
      "   {\"name\": \"u\", \"type\": \"displacement\", \"body\": \"soil\", \"component\": \"y\"},"
      "   {\"name\": \"p\", \"type\": \"point_displacement\", \"point\": [0.1, 0.2],"
      "    \"component\": \"y\", \"scale\": -1},"
      "   {\"name\": \"f\", \"type\": \"reaction\", \"body\": \"base\", \"component\": \"y\"},"
      "   {\"name\": \"q\", \"type\": \"reaction\", \"body\": \"base\", \"component\": \"y\","
      "    \"width\": 0.2},"
      "   {\"name\": \"dv\", \"type\": \"volume_change\", \"body\": \"soil\"},"
      "   {\"name\": \"nf\", \"type\": \"failed_count\"},"
      "   {\"name\": \"um\", \"type\": \"max_displacement\"}],"
      " \"stages\": [{\"name\": \"settle\", \"duration\": 0.002, \"gravity\": [0, -9.81]}]}";
  static const char *const want[][2] = {{"time", "s"},
                                        {"step", "1"},
                                        {"dt", "s"},
                                        {"stage", "1"},
                                        {"kinetic_energy", "J/m"},
                                        {"energy_error", "J/m"},
                                        {"u", "m"},
                                        {"p", "m"},
                                        {"f", "N/m"},
                                        {"q", "Pa"},
                                        {"dv", "m^3/m"},
                                        {"nf", "1"},
                                        {"um", "m"}};
  sphsoil_case *c = tu_case_json(json);
  sphsoil_sim *s = tu_sim(c);
  sphsoil_case_destroy(c);
  const size_t ns = sphsoil_sim_series_count(s);
  ck_assert_uint_eq(ns, 12 + 7);
  ck_assert_ptr_null(sphsoil_sim_series_units(s, ns));
  ck_assert_ptr_null(sphsoil_sim_series_description(s, ns));
  ck_assert_ptr_null(sphsoil_sim_series_units(NULL, 0));
  for (size_t w = 0; w < sizeof want / sizeof want[0]; w++) {
    size_t i = 0;
    while (i < ns && strcmp(sphsoil_sim_series_name(s, i), want[w][0]))
      i++;
    ck_assert_msg(i < ns, "no series %s", want[w][0]);
    ck_assert_str_eq(sphsoil_sim_series_units(s, i), want[w][1]);
  }
  char *path;
  sphsoil_result *r = run_to_result(s, &path);
  ck_assert_uint_eq(sphsoil_result_series_count(r), ns);
  for (size_t i = 0; i < ns; i++) {
    ck_assert_str_eq(sphsoil_result_series_name(r, i), sphsoil_sim_series_name(s, i));
    ck_assert_str_eq(sphsoil_result_series_units(r, i), sphsoil_sim_series_units(s, i));
    ck_assert_str_eq(sphsoil_result_series_description(r, i), sphsoil_sim_series_description(s, i));
    ck_assert_msg(sphsoil_sim_series_description(s, i)[0], "series %zu: no description", i);
  }
  sphsoil_result_close(r);
  remove_result(path);
  sphsoil_sim_destroy(s);
}
END_TEST

/* Regularised softening: kappa_r is given for softening_reference_dx and
 * scaled by reference / dx, so halving dx doubles it. */
START_TEST(softening_regularisation)
{
  const char *tpl =
      "{\"schema_version\": 1, \"lattice\": {\"dx\": %g},"
      " \"materials\": [{\"name\": \"m\", \"model\": \"mohr_coulomb\", \"density\": 1800,"
      "   \"young\": 1e7, \"poisson\": 0.3, \"cohesion\": 1e4, \"residual_cohesion\": 2e3,"
      "   \"friction_angle\": 30, \"softening_strain\": 0.02 %s}],"
      " \"bodies\": [{\"name\": \"b\", \"material\": \"m\","
      "   \"shape\": {\"type\": \"rectangle\", \"min\": [0, 0], \"max\": [0.4, 0.4]}}],"
      " \"stages\": [{\"duration\": 0.01}]}";
  const double dxs[2] = {0.05, 0.025};
  const char *reg[2] = {"", ", \"softening_reference_dx\": 0.05"};
  for (int r = 0; r < 2; r++)
    for (int i = 0; i < 2; i++) {
      char json[2048];
      snprintf(json, sizeof json, tpl, dxs[i], reg[r]);
      sphsoil_case *c = tu_case_json(json);
      sphsoil_sim *s = tu_sim(c);
      sphsoil_case_destroy(c);
      const double want = r ? 0.02 * 0.05 / dxs[i] : 0.02;
      const mc_params *q = s->mats[0].block;
      ck_assert_double_eq_tol(q->st.kappa_r, want, 1e-15);
      sphsoil_sim_destroy(s);
    }
}
END_TEST

/* Roller constraint: soil particles with fix_x never move in x, so the
 * column is laterally confined: sigma_xx = nu / (1 - nu) sigma_yy, up to
 * the small shear (and Jaumann rotation) that the free sides of the column
 * add: vy still varies across the width (measured: 4.4e-4 at most, at the
 * sides). */
START_TEST(roller_constraint)
{
  char json[4096];
  snprintf(json, sizeof json, column_case, 0.05, 0.05);
  char *p = strstr(json, "\"material\": \"m\",");
  ck_assert_ptr_nonnull(p);
  char with[5000];
  snprintf(with, sizeof with, "%.*s\"constraint\": \"fix_x\", %s", (int)(p - json), json, p);
  sphsoil_case *c = tu_case_json(with);
  sphsoil_sim *s = tu_sim(c);
  sphsoil_case_destroy(c);
  ck_assert_int_eq(sphsoil_sim_run(s), SPHSOIL_OK);
  const size_t n = sphsoil_sim_particle_count(s);
  double *v = tu_field(s, "velocity"), *u = tu_field(s, "displacement");
  double *sg = tu_field(s, "stress"), *kind = tu_field(s, "kind");
  size_t moved = 0;
  double worst = 0;
  for (size_t a = 0; a < n; a++) {
    if (kind[a] != 0)
      continue;
    ck_assert_double_eq(v[2 * a], 0.0);
    ck_assert_double_eq(u[2 * a], 0.0);
    moved += fabs(u[2 * a + 1]) > 1e-6;
    if (fabs(sg[4 * a + 1]) > 10.0)
      worst = fmax(worst, fabs(sg[4 * a] / sg[4 * a + 1] / (0.3 / 0.7) - 1.0));
  }
  ck_assert_uint_gt(moved, 100);
  printf("roller column: worst K0 deviation %.2e\n", worst);
  ck_assert_double_lt(worst, 1e-3);
  free(v);
  free(u);
  free(sg);
  free(kind);
  sphsoil_sim_destroy(s);
}
END_TEST

/* The program: exit codes and what run and check print. */
static const char *cli_bin(void)
{
  const char *bin = getenv("SPHSOIL_BIN");
  return bin ? bin : "build/sphsoil";
}

static int run_cli(const char *args, char *out, size_t outlen)
{
  char cmd[4096];
  snprintf(cmd, sizeof cmd, "%s %s 2>&1", cli_bin(), args);
  FILE *f = popen(cmd, "r");
  ck_assert_ptr_nonnull(f);
  size_t len = fread(out, 1, outlen - 1, f);
  out[len] = '\0';
  const int st = pclose(f);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/* The result file at path opens and its stop reason starts with want. */
static void expect_stop_reason(const char *path, const char *want)
{
  sphsoil_result *r = NULL;
  char err[512];
  ck_assert_msg(sphsoil_result_open(path, &r, err, sizeof err) == SPHSOIL_OK, "%s", err);
  const char *why = sphsoil_result_stop_reason(r);
  ck_assert_msg(!strncmp(why, want, strlen(want)), "stop reason '%s', not '%s'", why, want);
  sphsoil_result_close(r);
}

/* `sphsoil fos`, `ky` and `newmark`: usage, invalid cases, a value outside
 * the range (exit 7), a Newmark series added to a result. */
START_TEST(failure_search_programs)
{
  static char out[65536];
  char *json = tu_tmpname(".json"), *h5 = tu_tmpname(".h5"), args[8192];
  ck_assert_int_eq(run_cli("fos", out, sizeof out), 1);
  ck_assert_ptr_nonnull(strstr(out, "usage: sphsoil fos CASE.json"));
  ck_assert_int_eq(run_cli("fos cases/compression_case1.json", out, sizeof out), 2);
  ck_assert_msg(strstr(out, "stages: a failure search needs a stage") != NULL, "%s", out);
  ck_assert_int_eq(run_cli("fos cases/vertical_cut.json --range 1", out, sizeof out), 1);
  ck_assert_int_eq(run_cli("fos cases/vertical_cut.json --range 2 1", out, sizeof out), 1);
  ck_assert_msg(strstr(out, "range: must be finite") != NULL, "%s", out);
  ck_assert_int_eq(run_cli("ky cases/vertical_cut.json --direction up", out, sizeof out), 1);
  ck_assert_int_eq(run_cli("fos cases/vertical_cut.json --duration-check 1", out, sizeof out), 1);
  ck_assert_msg(strstr(out, "--duration-check needs a factor > 1") != NULL, "%s", out);
  ck_assert_int_eq(run_cli("newmark", out, sizeof out), 1);
  ck_assert_int_eq(run_cli("newmark /nonexistent-dir/x.h5 --ky 1", out, sizeof out), 4);
  /* a coarse, quickly settling cut: stable at both ends of [0.5, 0.8] */
  FILE *f = fopen(json, "w");
  ck_assert_ptr_nonnull(f);
  fputs("{\"schema_version\": 1, \"name\": \"cut\", \"description\": \"coarse cut\","
        " \"lattice\": {\"dx\": 0.1, \"offset\": [0.05, 0.05]},"
        " \"numerics\": {\"hourglass\": 3},"
        " \"materials\": [{\"name\": \"clay\", \"model\": \"mohr_coulomb\", \"density\":"
        " 2000, \"young\": 5e6, \"poisson\": 0.3, \"cohesion\": 6800, \"friction_angle\": 0}],"
        " \"bodies\": [{\"name\": \"soil\", \"material\": \"clay\", \"kind\": \"soil\","
        " \"shape\": {\"type\": \"rectangle\", \"min\": [0, 0], \"max\": [1.5, 0.6]}},"
        " {\"name\": \"base\", \"material\": \"clay\", \"kind\": \"fixed\","
        " \"shape\": {\"type\": \"rectangle\", \"min\": [-0.5, -0.3], \"max\": [1.5, 0]}}],"
        " \"stages\": [{\"name\": \"gravity\", \"duration\": 1.5, \"gravity\": [0, -9.81],"
        " \"ramp\": 0.2, \"damping\": {\"type\": \"viscous\", \"coefficient\": 50},"
        " \"until\": {\"kinetic_energy_ratio\": 1e-3, \"min_duration\": 0.3}}]}",
        f);
  fclose(f);
  snprintf(args, sizeof args, "fos %s --range 0.5 0.8 --threads 1", json);
  ck_assert_int_eq(run_cli(args, out, sizeof out), 7);
  ck_assert_msg(strstr(out, "trial  1  F = 0.5") && strstr(out, "trial  2  F = 0.8") &&
                    strstr(out, "(0.8) settles: the value is above it"),
                "%s", out);
  /* newmark on an ordinary run (no body acceleration: nothing slides) */
  snprintf(args, sizeof args, "run %s -o %s --threads 1 --quiet", json, h5);
  ck_assert_int_eq(run_cli(args, out, sizeof out), 0);
  snprintf(args, sizeof args, "newmark %s --ky 0.5 --base-dir cases", h5);
  ck_assert_int_eq(run_cli(args, out, sizeof out), 0);
  ck_assert_msg(strstr(out, "newmark_displacement written") && strstr(out, ": 0 m at the end"),
                "%s", out);
  remove(json);
  remove(h5);
  char *x = malloc(strlen(h5) + 8);
  sprintf(x, "%.*s.xmf", (int)(strlen(h5) - 3), h5);
  remove(x);
  free(x);
  free(json);
  free(h5);
}
END_TEST

START_TEST(program_exit_codes)
{
  static char out[65536];
  char *h5 = tu_tmpname(".h5"), *bad = tu_tmpname(".json"), args[8192];
  ck_assert_int_eq(run_cli("", out, sizeof out), 1);
  ck_assert_int_eq(run_cli("check cases/compression_case1.json", out, sizeof out), 0);
  ck_assert_ptr_nonnull(strstr(out, "297 particles"));
  FILE *f = fopen(bad, "w");
  fputs("{\"schema_version\": 1, \"lattice\": {\"dx\": -1}, \"materials\": [], \"bodies\": [],"
        " \"stages\": [], \"bogus\": 1}",
        f);
  fclose(f);
  snprintf(args, sizeof args, "check %s", bad);
  ck_assert_int_eq(run_cli(args, out, sizeof out), 2);
  ck_assert_ptr_nonnull(strstr(out, "lattice.dx"));
  ck_assert_ptr_nonnull(strstr(out, "bogus"));
  snprintf(args, sizeof args, "run %s -o %s", bad, h5);
  ck_assert_int_eq(run_cli(args, out, sizeof out), 2);
  ck_assert_int_eq(run_cli("run cases/gravity_column.json --threads -1", out, sizeof out), 1);
  ck_assert_ptr_nonnull(strstr(out, "--threads must be an integer >= 0"));
  snprintf(args, sizeof args, "run cases/gravity_column.json -o %s --threads 2", h5);
  ck_assert_int_eq(run_cli(args, out, sizeof out), 0);
  ck_assert_ptr_nonnull(strstr(out, "particles          430"));
  ck_assert_ptr_nonnull(strstr(out, "particle-steps/s"));
  ck_assert_ptr_nonnull(strstr(out, "top_settlement"));
  ck_assert_int_eq(access(h5, R_OK), 0);
  snprintf(args, sizeof args, "run cases/gravity_column.json -o /nonexistent-dir/x.h5");
  ck_assert_int_eq(run_cli(args, out, sizeof out), 4);
  /* 3: a particle faster than the P-wave speed (c = 86.5 m/s); the file says why */
  f = fopen(bad, "w");
  fputs("{\"schema_version\": 1, \"lattice\": {\"dx\": 0.05},"
        " \"materials\": [{\"name\": \"m\", \"model\": \"elastic\", \"density\": 1800,"
        "   \"young\": 1e7, \"poisson\": 0.3}],"
        " \"bodies\": [{\"name\": \"b\", \"material\": \"m\", \"initial_velocity\": [300, 0],"
        "   \"shape\": {\"type\": \"rectangle\", \"min\": [0, 0], \"max\": [0.5, 0.5]}}],"
        " \"stages\": [{\"duration\": 0.1}]}",
        f);
  fclose(f);
  snprintf(args, sizeof args, "run %s -o %s --quiet", bad, h5);
  ck_assert_int_eq(run_cli(args, out, sizeof out), 3);
  ck_assert_msg(strstr(out, "unstable") != NULL, "%s", out);
  expect_stop_reason(h5, "unstable");
  /* 5: stopped by SIGINT, the file closed with stop_reason "stopped" */
  {
    char cmd[8192];
    snprintf(cmd, sizeof cmd,
             "%s run cases/compression_case2.json -o %s --quiet --threads 1 >/dev/null 2>&1 & "
             "pid=$!; sleep 1; kill -INT $pid; wait $pid; echo $?",
             cli_bin(), h5);
    FILE *sh = popen(cmd, "r");
    ck_assert_ptr_nonnull(sh);
    int rc = -1;
    ck_assert_int_eq(fscanf(sh, "%d", &rc), 1);
    pclose(sh);
    ck_assert_int_eq(rc, 5);
    expect_stop_reason(h5, "stopped");
  }
  unlink(bad);
  unlink(h5);
  strcpy(h5 + strlen(h5) - 3, ".xmf");
  unlink(h5);
  free(h5);
  free(bad);
}
END_TEST

int main(void)
{
  Suite *s = suite_create("sim");
  TCase *tc = tcase_create("api");
  tcase_set_timeout(tc, 120);
  tcase_add_test(tc, status_codes);
  tcase_add_test(tc, blow_up_is_reported);
  tcase_add_test(tc, stop_from_another_thread);
  tcase_add_test(tc, progress_callback_can_stop);
  tcase_add_test(tc, two_simulations_at_once);
  tcase_add_test(tc, results_read_back);
  tcase_add_test(tc, field_table);
  tcase_add_test(tc, series_units);
  tcase_add_test(tc, softening_regularisation);
  tcase_add_test(tc, roller_constraint);
  tcase_add_test(tc, program_exit_codes);
  tcase_add_test(tc, failure_search_programs);
  suite_add_tcase(s, tc);
  return tu_run_suite(s) ? EXIT_FAILURE : EXIT_SUCCESS;
}
