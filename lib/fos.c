/*
 * fos.c -- the failure searches: the factor of safety by strength
 * reduction and the yield acceleration k_y, docs/design.md section 2.20.
 *
 * Both search a parameter p over runs ("trials") of the same case, which is
 * stable for small p and fails for large p:
 *  - strength reduction (Zienkiewicz, Humpheson & Lewis 1975, Geotechnique
 *    25(4), 671-689; Griffiths & Lane 1999, Geotechnique 49(3), 387-403):
 *    p = F, every c-phi strength divided by F (c, c_r and sigma_t by F,
 *    tan(phi) and tan(psi) by F, so that psi_F <= phi_F and associated flow
 *    stays associated);
 *  - yield acceleration: p = k, a constant horizontal body acceleration
 *    k * direction (m/s^2) on every soil particle in every stage.
 * A trial fails when a stage that ends by its kinetic-energy criterion
 * (until.kinetic_energy_ratio) reaches its duration without meeting it:
 * the body has not come to rest within the stated time.  The search runs p
 * = lo (which must settle), p = hi (which must fail), then bisects until
 * the bracket is at most the tolerance wide.  A blow-up of a trial is an
 * error, not a failure.
 *
 * A failing trial near the limit may only be slow to settle: the closer p
 * is to the limit, the longer the body creeps before it comes to rest, so
 * the value found grows with the stated time.  sphsoil_fos_check_duration
 * runs the lowest failing trial again with every settling stage's duration
 * multiplied by a factor: when it then settles, the result is a lower bound
 * for that case and time, and the check says so.
 *
 * With an output path, each trial is written to "<path>.trial.h5"; the
 * lowest failing trial so far is kept as <path> (its frames hold the
 * mechanism: plastic_strain, displacement), and when the search ends the
 * root attributes of section 5 "search" (JSON) and the factor are added.
 */
#include "fos.h"

#include <hdf5.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "case.h"
#include "config.h"
#include "h5util.h"
#include "sim_state.h"
#include "sphsoil.h"
#include "xdmf.h"

#define FOS_ERR_MAX 1024
#define FOS_MAX_TRIALS 64

typedef struct fos_trial {
  double p;      /* F or k */
  int failed;    /* 1 when it did not settle */
  double wall;   /* s */
  long steps;    /* time steps */
  double t_end;  /* simulated time, s */
  char why[200]; /* how the settling stages ended */
} fos_trial;

struct sphsoil_fos {
  sphsoil_search_kind kind;
  cJSON *doc; /* the effective case */
  char *base_dir;
  double lo, hi, tol;
  double direction; /* acceleration search: +1 toward +x, -1 toward -x */
  int threads;
  char *out_path;
  char errmsg[FOS_ERR_MAX];
  /* the search */
  double p_stable, p_failed; /* largest settled and smallest failed p */
  int have_stable, have_failed;
  int outcome; /* 0 searching, 1 bracketed, 2 fails at lo, 3 stable at hi */
  size_t ntrials;
  fos_trial trials[FOS_MAX_TRIALS];
  int search_stage;  /* the case's strength_reduction stage, -1: none (sphsoil fos) */
  size_t nstages;    /* the case's stages; those after search_stage are the run-out */
  int ran_out;       /* the run-out continuation has been written */
  fos_trial run_out; /* and how it went */
  int checked;       /* the duration check has run */
  double check_factor;
  fos_trial check; /* the lowest failing trial with longer settling stages */
  volatile int stop;
  sphsoil_sim *volatile running;
};

static double wall_now(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static const double deg = 3.14159265358979323846 / 180.0;

static int scale_number(cJSON *obj, const char *key, double factor)
{
  cJSON *it = cJSON_GetObjectItemCaseSensitive(obj, key);
  if (!cJSON_IsNumber(it))
    return 0;
  cJSON_SetNumberValue(it, it->valuedouble * factor);
  return 1;
}

static void reduce_angle(cJSON *obj, const char *key, double F)
{
  cJSON *it = cJSON_GetObjectItemCaseSensitive(obj, key);
  if (cJSON_IsNumber(it))
    cJSON_SetNumberValue(it, atan(tan(it->valuedouble * deg) / F) / deg);
}

int fos_reduce_strength(cJSON *root, double F)
{
  int n = 0;
  cJSON *mats = cJSON_GetObjectItemCaseSensitive(root, "materials"), *m;
  cJSON_ArrayForEach(m, mats)
  {
    if (!cJSON_IsNumber(cJSON_GetObjectItemCaseSensitive(m, "cohesion")) ||
        !cJSON_IsNumber(cJSON_GetObjectItemCaseSensitive(m, "friction_angle")))
      continue;
    scale_number(m, "cohesion", 1.0 / F);
    scale_number(m, "residual_cohesion", 1.0 / F);
    scale_number(m, "tensile_strength", 1.0 / F);
    reduce_angle(m, "friction_angle", F);
    reduce_angle(m, "dilatancy_angle", F);
    n++;
  }
  return n;
}

int fos_set_acceleration(cJSON *root, double a)
{
  /* as gravity's x component: the same body acceleration (docs/design.md
   * section 2.14, bit for bit), and a compliant base carries it statically
   * as it carries gravity (lib/absorbing.h), where a body acceleration would
   * only meet its dashpots */
  cJSON *stages = cJSON_GetObjectItemCaseSensitive(root, "stages"), *st;
  cJSON_ArrayForEach(st, stages)
  {
    cJSON *g = cJSON_GetObjectItemCaseSensitive(st, "gravity");
    const double gy =
        cJSON_IsNumber(cJSON_GetArrayItem(g, 1)) ? cJSON_GetArrayItem(g, 1)->valuedouble : 0.0;
    const double gx =
        cJSON_IsNumber(cJSON_GetArrayItem(g, 0)) ? cJSON_GetArrayItem(g, 0)->valuedouble : 0.0;
    const double v[2] = {gx + a, gy};
    cJSON *ng = cJSON_CreateDoubleArray(v, 2);
    if (!ng)
      return -1;
    if (g)
      cJSON_ReplaceItemInObjectCaseSensitive(st, "gravity", ng);
    else
      cJSON_AddItemToObject(st, "gravity", ng);
  }
  return 0;
}

static void put_err(char *errbuf, size_t len, const char *msg)
{
  if (errbuf && len)
    snprintf(errbuf, len, "%s", msg);
}

sphsoil_status sphsoil_fos_create(const sphsoil_case *c, sphsoil_search_kind kind,
                                  sphsoil_fos **out, char *errbuf, size_t errbuf_size)
{
  if (!out)
    return SPHSOIL_ERR_ARG;
  *out = NULL;
  if (!c || (kind != SPHSOIL_SEARCH_STRENGTH && kind != SPHSOIL_SEARCH_ACCELERATION)) {
    put_err(errbuf, errbuf_size, "sphsoil_fos_create: no case, or an unknown search kind");
    return SPHSOIL_ERR_ARG;
  }
  const cfg_case *cfg = case_config(c);
  if (!cfg) {
    put_err(errbuf, errbuf_size, "sphsoil_fos_create: the case is not valid");
    return SPHSOIL_ERR_CASE;
  }
  char msg[FOS_ERR_MAX];
  int settling = 0;
  for (size_t i = 0; i < cfg->nstages; i++)
    settling += cfg->stages[i].ke_tolerance > 0.0;
  if (!settling) {
    put_err(errbuf, errbuf_size,
            "stages: a failure search needs a stage that ends when the body comes to rest "
            "(until.kinetic_energy_ratio): a trial fails when that stage reaches its duration "
            "first");
    return SPHSOIL_ERR_CASE;
  }
  int search_stage = -1;
  for (size_t i = 0; i < cfg->nstages; i++)
    if (cfg->stages[i].search)
      search_stage = (int)i;
  /* with a strength_reduction stage the yield-acceleration trials run the
   * stages up to it, as plain stages, without the run-out (plain_stages) */
  if (kind == SPHSOIL_SEARCH_ACCELERATION) {
    for (size_t i = 0; i < cfg->nstages; i++)
      if (cfg->stages[i].body_accel.type != ACCEL_NONE ||
          cfg->stages[i].base_accel.type != ACCEL_NONE) {
        snprintf(msg, sizeof msg,
                 "stages[%zu]: the yield-acceleration search sets the body acceleration of "
                 "every stage; this stage already has an acceleration or a base motion",
                 i);
        put_err(errbuf, errbuf_size, msg);
        return SPHSOIL_ERR_CASE;
      }
  }
  sphsoil_fos *f = calloc(1, sizeof *f);
  if (!f)
    return SPHSOIL_ERR_NOMEM;
  f->kind = kind;
  f->doc = cJSON_Parse(sphsoil_case_effective_json(c));
  const char *bd = case_base_dir(c);
  f->base_dir = bd ? malloc(strlen(bd) + 1) : NULL;
  if (!f->doc || (bd && !f->base_dir)) {
    sphsoil_fos_destroy(f);
    put_err(errbuf, errbuf_size, "out of memory");
    return SPHSOIL_ERR_NOMEM;
  }
  if (bd)
    memcpy(f->base_dir, bd, strlen(bd) + 1);
  if (kind == SPHSOIL_SEARCH_STRENGTH) {
    cJSON *probe = cJSON_Duplicate(f->doc, 1);
    int n = probe ? fos_reduce_strength(probe, 1.0) : -1;
    cJSON_Delete(probe);
    if (n <= 0) {
      sphsoil_fos_destroy(f);
      put_err(errbuf, errbuf_size,
              n < 0 ? "out of memory"
                    : "materials: no material has a strength (cohesion, friction_angle) to "
                      "reduce");
      return n < 0 ? SPHSOIL_ERR_NOMEM : SPHSOIL_ERR_CASE;
    }
    f->lo = 0.5;
    f->hi = 4.0;
    f->tol = 0.01;
    if (search_stage >= 0) {
      const cfg_stage *ss = &cfg->stages[search_stage];
      f->lo = ss->search_range[0];
      f->hi = ss->search_range[1];
      f->tol = ss->search_tol;
    }
  } else {
    f->lo = 0.0;
    f->hi = 9.80665;
    f->tol = 0.05;
  }
  f->direction = -1.0;
  f->threads = 1;
  f->search_stage = search_stage;
  f->nstages = cfg->nstages;
  *out = f;
  put_err(errbuf, errbuf_size, "");
  return SPHSOIL_OK;
}

void sphsoil_fos_destroy(sphsoil_fos *f)
{
  if (!f)
    return;
  cJSON_Delete(f->doc);
  free(f->base_dir);
  free(f->out_path);
  free(f);
}

const char *sphsoil_fos_errmsg(const sphsoil_fos *f)
{
  return f ? f->errmsg : "no search";
}

#ifdef __GNUC__
__attribute__((format(printf, 3, 4)))
#endif
static sphsoil_status
fos_fail(sphsoil_fos *f, sphsoil_status st, const char *fmt, ...)
{
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(f->errmsg, sizeof f->errmsg, fmt, ap);
  va_end(ap);
  return st;
}

#define FOS_CHECK_NOT_STARTED(f, what)                                                             \
  do {                                                                                             \
    if (!(f))                                                                                      \
      return SPHSOIL_ERR_ARG;                                                                      \
    if ((f)->ntrials > 0)                                                                          \
      return fos_fail((f), SPHSOIL_ERR_STATE, "%s: the search has already started", (what));       \
  } while (0)

sphsoil_status sphsoil_fos_set_range(sphsoil_fos *f, double lo, double hi)
{
  FOS_CHECK_NOT_STARTED(f, "range");
  const int strength = f->kind == SPHSOIL_SEARCH_STRENGTH;
  if (!isfinite(lo) || !isfinite(hi) || (strength ? !(lo > 0.0) : !(lo >= 0.0)) || !(hi > lo))
    return fos_fail(f, SPHSOIL_ERR_ARG, "range: must be finite with %s and lo < hi, got [%g, %g]",
                    strength ? "lo > 0" : "lo >= 0", lo, hi);
  f->lo = lo;
  f->hi = hi;
  return SPHSOIL_OK;
}

sphsoil_status sphsoil_fos_set_tolerance(sphsoil_fos *f, double tolerance)
{
  FOS_CHECK_NOT_STARTED(f, "tolerance");
  if (!isfinite(tolerance) || !(tolerance > 0.0))
    return fos_fail(f, SPHSOIL_ERR_ARG, "tolerance: must be a finite number > 0, got %g",
                    tolerance);
  f->tol = tolerance;
  return SPHSOIL_OK;
}

sphsoil_status sphsoil_fos_set_direction(sphsoil_fos *f, int direction)
{
  FOS_CHECK_NOT_STARTED(f, "direction");
  if (direction != 1 && direction != -1)
    return fos_fail(f, SPHSOIL_ERR_ARG, "direction: must be +1 (toward +x) or -1, got %d",
                    direction);
  f->direction = direction;
  return SPHSOIL_OK;
}

sphsoil_status sphsoil_fos_set_threads(sphsoil_fos *f, int n)
{
  if (!f)
    return SPHSOIL_ERR_ARG;
  if (n < 1)
    return fos_fail(f, SPHSOIL_ERR_ARG, "threads: must be >= 1, got %d", n);
  f->threads = n;
  return SPHSOIL_OK;
}

sphsoil_status sphsoil_fos_set_output(sphsoil_fos *f, const char *path)
{
  FOS_CHECK_NOT_STARTED(f, "output");
  char *p = NULL;
  if (path) {
    p = malloc(strlen(path) + 1);
    if (!p)
      return fos_fail(f, SPHSOIL_ERR_NOMEM, "out of memory");
    memcpy(p, path, strlen(path) + 1);
  }
  free(f->out_path);
  f->out_path = p;
  return SPHSOIL_OK;
}

void sphsoil_fos_request_stop(sphsoil_fos *f)
{
  if (!f)
    return;
  f->stop = 1;
  sphsoil_sim *s = f->running;
  if (s)
    sphsoil_sim_request_stop(s);
}

int sphsoil_fos_done(const sphsoil_fos *f)
{
  return f && f->outcome != 0;
}

/* The parameter of the next trial. */
static double next_parameter(const sphsoil_fos *f)
{
  if (f->ntrials == 0)
    return f->lo;
  if (f->ntrials == 1)
    return f->hi;
  return 0.5 * (f->p_stable + f->p_failed);
}

/* "<out>.trial.h5" (caller frees; NULL when out of memory). */
static char *trial_path(const char *out)
{
  char *p = malloc(strlen(out) + 10);
  if (p)
    sprintf(p, "%s.trial.h5", out);
  return p;
}

static void remove_with_sidecar(const char *h5)
{
  char *x = xdmf_path(h5);
  remove(h5);
  if (x)
    remove(x);
  free(x);
}

/* The search as JSON: what was reduced, the criterion and every trial. */
static char *search_json(const sphsoil_fos *f)
{
  size_t cap = 1024 + (f->ntrials + 2) * 400, len = 0; /* + the check and the run-out */
  char *b = malloc(cap);
  if (!b)
    return NULL;
  const int strength = f->kind == SPHSOIL_SEARCH_STRENGTH;
  len += (size_t)snprintf(
      b + len, cap - len,
      "{\"kind\": \"%s\", \"parameter\": \"%s\", \"reduction\": \"%s\", \"criterion\": "
      "\"a trial fails when a stage with until.kinetic_energy_ratio reaches its duration "
      "before its kinetic energy falls below that fraction of its peak\", \"range\": [%.17g, "
      "%.17g], \"tolerance\": %.17g, ",
      strength ? "strength_reduction" : "yield_acceleration", strength ? "F" : "k (m/s^2)",
      strength ? "c, c_r, sigma_t divided by F; tan(phi), tan(psi) divided by F"
               : (f->direction < 0 ? "constant body acceleration -k (toward -x) in every stage"
                                   : "constant body acceleration +k (toward +x) in every stage"),
      f->lo, f->hi, f->tol);
  if (f->have_stable)
    len += (size_t)snprintf(b + len, cap - len, "\"stable\": %.17g, ", f->p_stable);
  else
    len += (size_t)snprintf(b + len, cap - len, "\"stable\": null, ");
  if (f->have_failed)
    len += (size_t)snprintf(b + len, cap - len, "\"failed\": %.17g, ", f->p_failed);
  else
    len += (size_t)snprintf(b + len, cap - len, "\"failed\": null, ");
  if (f->checked)
    len += (size_t)snprintf(b + len, cap - len,
                            "\"duration_check\": {\"value\": %.17g, \"duration_factor\": %.17g, "
                            "\"failed\": %s, \"steps\": %ld, \"time\": %.9g, \"wall_seconds\": "
                            "%.4g, \"stages\": \"%s\"}, ",
                            f->check.p, f->check_factor, f->check.failed ? "true" : "false",
                            f->check.steps, f->check.t_end, f->check.wall, f->check.why);
  if (f->ran_out)
    len += (size_t)snprintf(b + len, cap - len,
                            "\"run_out\": {\"F\": %.17g, \"from_stage\": %d, \"steps\": %ld, "
                            "\"time\": %.9g, \"wall_seconds\": %.4g}, ",
                            f->run_out.p, f->search_stage + 1, f->run_out.steps, f->run_out.t_end,
                            f->run_out.wall);
  /* the objects above come before the trials array, which closes the text */
  len += (size_t)snprintf(b + len, cap - len, "\"outcome\": \"%s\", \"trials\": [",
                          f->outcome == 1   ? "bracketed"
                          : f->outcome == 2 ? "fails at the lower end"
                          : f->outcome == 3 ? "settles at the upper end"
                                            : "searching");
  for (size_t i = 0; i < f->ntrials; i++) {
    const fos_trial *t = &f->trials[i];
    len += (size_t)snprintf(b + len, cap - len,
                            "%s{\"value\": %.17g, \"failed\": %s, \"steps\": %ld, \"time\": "
                            "%.9g, \"wall_seconds\": %.4g, \"stages\": \"%s\"}",
                            i ? ", " : "", t->p, t->failed ? "true" : "false", t->steps, t->t_end,
                            t->wall, t->why);
  }
  snprintf(b + len, cap - len, "]}");
  return b;
}

/* Add the search attributes to the kept result file. */
static sphsoil_status write_search_attrs(sphsoil_fos *f)
{
  char *js = search_json(f);
  if (!js)
    return fos_fail(f, SPHSOIL_ERR_NOMEM, "out of memory");
  h5util_quiet q;
  h5util_quiet_begin(&q);
  sphsoil_status st = SPHSOIL_OK;
  hid_t file = H5Fopen(f->out_path, H5F_ACC_RDWR, H5P_DEFAULT);
  if (file < 0) {
    st = SPHSOIL_ERR_HDF5;
  } else if (f->outcome == 1) {
    double val = 0.5 * (f->p_stable + f->p_failed);
    const char *name =
        f->kind == SPHSOIL_SEARCH_STRENGTH ? "factor_of_safety" : "yield_acceleration";
    if (H5Aexists(file, name) > 0 && H5Adelete(file, name) < 0) /* written again */
      st = SPHSOIL_ERR_HDF5;
    hid_t space = H5Screate(H5S_SCALAR);
    hid_t a =
        space >= 0 ? H5Acreate2(file, name, H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT) : -1;
    if (a < 0 || H5Awrite(a, H5T_NATIVE_DOUBLE, &val) < 0)
      st = SPHSOIL_ERR_HDF5;
    if (a >= 0)
      H5Aclose(a);
    if (space >= 0)
      H5Sclose(space);
  }
  if (file >= 0) {
    if ((H5Aexists(file, "search") > 0 && H5Adelete(file, "search") < 0) ||
        h5util_write_string_attr(file, "search", js) != 0)
      st = SPHSOIL_ERR_HDF5;
    if (H5Fclose(file) < 0)
      st = SPHSOIL_ERR_HDF5;
  }
  char detail[256];
  h5util_error_detail(detail, sizeof detail);
  h5util_quiet_end(&q);
  free(js);
  if (st != SPHSOIL_OK)
    return fos_fail(f, st, "cannot add the search attributes to '%s': %s", f->out_path, detail);
  return SPHSOIL_OK;
}

/* The case's strength_reduction stage made a plain stage of doc, and the
 * stages after it dropped unless full (the run-out continuation). */
static int plain_stages(const sphsoil_fos *f, cJSON *doc, int full)
{
  if (f->search_stage < 0)
    return 0;
  cJSON *stages = cJSON_GetObjectItemCaseSensitive(doc, "stages");
  cJSON *st = cJSON_GetArrayItem(stages, f->search_stage);
  if (!st)
    return -1;
  cJSON_DeleteItemFromObjectCaseSensitive(st, "search");
  cJSON *ty = cJSON_CreateString("dynamic");
  if (!ty || !cJSON_ReplaceItemInObjectCaseSensitive(st, "type", ty)) {
    cJSON_Delete(ty);
    return -1;
  }
  if (!full)
    while (cJSON_GetArraySize(stages) > f->search_stage + 1)
      cJSON_DeleteItemFromArray(stages, f->search_stage + 1);
  return 0;
}

/* Multiply the duration of every settling stage of doc (one with
 * until.kinetic_energy_ratio) by factor. */
static int scale_settling(cJSON *doc, double factor)
{
  cJSON *stages = cJSON_GetObjectItemCaseSensitive(doc, "stages"), *st;
  cJSON_ArrayForEach(st, stages)
  {
    cJSON *until = cJSON_GetObjectItemCaseSensitive(st, "until");
    if (!cJSON_GetObjectItemCaseSensitive(until, "kinetic_energy_ratio"))
      continue;
    if (!scale_number(st, "duration", factor))
      return -1; /* the effective case states every duration */
  }
  return 0;
}

/* Build, run and judge the trial at p, with the settling stages' durations
 * times factor; full: the whole case (the run-out continuation, written to
 * the output file whatever it does). */
static sphsoil_status run_trial(sphsoil_fos *f, double p, fos_trial *t, int full, double factor)
{
  memset(t, 0, sizeof *t);
  t->p = p;
  cJSON *doc = cJSON_Duplicate(f->doc, 1);
  if (!doc)
    return fos_fail(f, SPHSOIL_ERR_NOMEM, "out of memory");
  int rc = plain_stages(f, doc, full);
  if (rc == 0 && factor != 1.0)
    rc = scale_settling(doc, factor);
  if (rc == 0)
    rc = f->kind == SPHSOIL_SEARCH_STRENGTH ? (fos_reduce_strength(doc, p) > 0 ? 0 : -1)
                                            : fos_set_acceleration(doc, f->direction * p);
  char *text = rc == 0 ? cJSON_PrintUnformatted(doc) : NULL;
  cJSON_Delete(doc);
  if (!text)
    return fos_fail(f, SPHSOIL_ERR_NOMEM, "out of memory");
  sphsoil_case *c = NULL;
  sphsoil_status st = sphsoil_case_from_json(text, strlen(text), f->base_dir, &c);
  free(text);
  if (st != SPHSOIL_OK) {
    st = fos_fail(f, st == SPHSOIL_ERR_NOMEM ? st : SPHSOIL_ERR_CASE,
                  "the trial case at %g is not valid: %s", p,
                  c ? sphsoil_case_errmsg(c) : sphsoil_status_string(st));
    sphsoil_case_destroy(c);
    return st;
  }
  sphsoil_sim *sim = NULL;
  char err[512];
  st = sphsoil_sim_create(c, &sim, err, sizeof err);
  sphsoil_case_destroy(c);
  if (st != SPHSOIL_OK)
    return fos_fail(f, st, "trial at %g: %s", p, err);
  sphsoil_sim_set_threads(sim, f->threads);
  char *tpath = f->out_path ? trial_path(f->out_path) : NULL;
  if (f->out_path && !tpath) {
    sphsoil_sim_destroy(sim);
    return fos_fail(f, SPHSOIL_ERR_NOMEM, "out of memory");
  }
  if (tpath && (st = sphsoil_sim_open_output(sim, tpath)) != SPHSOIL_OK) {
    fos_fail(f, st, "trial at %g: %s", p, sphsoil_sim_errmsg(sim));
    sphsoil_sim_destroy(sim);
    free(tpath);
    return st;
  }
  f->running = sim;
  if (f->stop)
    sphsoil_sim_request_stop(sim);
  const double w0 = wall_now();
  st = sphsoil_sim_run(sim);
  t->wall = wall_now() - w0;
  f->running = NULL;
  if (st != SPHSOIL_OK) {
    if (st == SPHSOIL_STOPPED)
      fos_fail(f, st, "stopped during the trial at %g", p);
    else
      fos_fail(f, st, "trial at %g: %s", p, sphsoil_sim_errmsg(sim));
  }
  /* the criterion: every settling stage ended by its kinetic energy */
  size_t len = 0;
  for (size_t i = 0; i < sim->cfg->nstages; i++) {
    if (!(sim->cfg->stages[i].ke_tolerance > 0.0))
      continue;
    const stage_log *lg = &sim->stages[i];
    if (!lg->settled)
      t->failed = 1;
    len += (size_t)snprintf(t->why + len, len < sizeof t->why ? sizeof t->why - len : 0,
                            "%s%s %s at %.4g s", len ? "; " : "", sim->cfg->stages[i].name,
                            lg->settled ? "settled" : "did not settle", lg->t_end);
    if (len >= sizeof t->why)
      len = sizeof t->why - 1;
  }
  t->steps = sphsoil_sim_step(sim);
  t->t_end = sphsoil_sim_time(sim);
  sphsoil_status cst = sphsoil_sim_close_output(sim);
  if (st == SPHSOIL_OK && cst != SPHSOIL_OK)
    st = fos_fail(f, cst, "trial at %g: %s", p, sphsoil_sim_errmsg(sim));
  sphsoil_sim_destroy(sim);
  if (tpath) {
    if (st == SPHSOIL_OK && (full || (t->failed && (!f->have_failed || p < f->p_failed)))) {
      if (rename(tpath, f->out_path) != 0) {
        st = fos_fail(f, SPHSOIL_ERR_IO, "cannot rename '%s' to '%s'", tpath, f->out_path);
      } else {
        char xerr[256];
        remove_with_sidecar(tpath); /* the trial's sidecar names the trial file */
        if (xdmf_write(f->out_path, xerr, sizeof xerr) != 0)
          st = fos_fail(f, SPHSOIL_ERR_IO, "%s", xerr);
      }
    } else {
      remove_with_sidecar(tpath);
    }
    free(tpath);
  }
  return st;
}

sphsoil_status sphsoil_fos_step(sphsoil_fos *f)
{
  if (!f)
    return SPHSOIL_ERR_ARG;
  if (f->outcome != 0)
    return SPHSOIL_OK;
  if (f->ntrials >= FOS_MAX_TRIALS)
    return fos_fail(f, SPHSOIL_ERR_ARG,
                    "tolerance: %g needs more than %d trials for the range [%g, %g]", f->tol,
                    FOS_MAX_TRIALS, f->lo, f->hi);
  const double p = next_parameter(f);
  fos_trial *t = &f->trials[f->ntrials];
  sphsoil_status st = run_trial(f, p, t, 0, 1.0);
  if (st != SPHSOIL_OK)
    return st;
  f->ntrials++;
  if (t->failed) {
    f->have_failed = 1;
    f->p_failed = p;
  } else {
    f->have_stable = 1;
    f->p_stable = p;
  }
  if (f->ntrials == 1 && t->failed)
    f->outcome = 2;
  else if (f->ntrials == 2 && !t->failed)
    f->outcome = 3;
  else if (f->ntrials >= 2 && f->p_failed - f->p_stable <= f->tol)
    f->outcome = 1;
  if (f->outcome != 0 && f->out_path && f->have_failed)
    return write_search_attrs(f);
  return SPHSOIL_OK;
}

int sphsoil_fos_has_run_out(const sphsoil_fos *f)
{
  return f && f->search_stage >= 0 && (size_t)f->search_stage + 1 < f->nstages;
}

sphsoil_status sphsoil_fos_run_out(sphsoil_fos *f)
{
  if (!f)
    return SPHSOIL_ERR_ARG;
  if (!sphsoil_fos_has_run_out(f) || f->ran_out)
    return SPHSOIL_OK;
  if (f->outcome != 1)
    return fos_fail(f, SPHSOIL_ERR_STATE,
                    "run-out: the search has not bracketed the factor of safety");
  if (!f->out_path)
    return fos_fail(f, SPHSOIL_ERR_STATE, "run-out: the search has no output file");
  /* the lowest failing trial again (bit for bit: runs are deterministic),
   * on through the stages after the search stage */
  sphsoil_status st = run_trial(f, f->p_failed, &f->run_out, 1, 1.0);
  if (st != SPHSOIL_OK)
    return st;
  f->ran_out = 1;
  return write_search_attrs(f);
}

sphsoil_status sphsoil_fos_run(sphsoil_fos *f)
{
  if (!f)
    return SPHSOIL_ERR_ARG;
  while (f->outcome == 0) {
    sphsoil_status st = sphsoil_fos_step(f);
    if (st != SPHSOIL_OK)
      return st;
  }
  if (f->outcome == 1 && f->out_path)
    return sphsoil_fos_run_out(f);
  return SPHSOIL_OK;
}

sphsoil_status sphsoil_fos_check_duration(sphsoil_fos *f, double factor, int *still_fails)
{
  if (!f)
    return SPHSOIL_ERR_ARG;
  if (!(factor > 1.0) || !isfinite(factor))
    return fos_fail(f, SPHSOIL_ERR_ARG, "duration check: the factor must be > 1, got %g", factor);
  if (f->outcome != 1)
    return fos_fail(f, SPHSOIL_ERR_STATE, "duration check: the search has not bracketed the value");
  if (!f->checked || f->check_factor != factor) {
    fos_trial t;
    sphsoil_status st = run_trial(f, f->p_failed, &t, 0, factor);
    if (st != SPHSOIL_OK)
      return st;
    f->check = t;
    f->check_factor = factor;
    f->checked = 1;
    if (f->out_path && (st = write_search_attrs(f)) != SPHSOIL_OK)
      return st;
  }
  if (still_fails)
    *still_fails = f->check.failed;
  return SPHSOIL_OK;
}

sphsoil_status sphsoil_fos_duration_check(const sphsoil_fos *f, double *value, double *factor,
                                          int *failed, double *wall_seconds, const char **stages)
{
  if (!f)
    return SPHSOIL_ERR_ARG;
  if (!f->checked)
    return SPHSOIL_ERR_STATE;
  if (value)
    *value = f->check.p;
  if (factor)
    *factor = f->check_factor;
  if (failed)
    *failed = f->check.failed;
  if (wall_seconds)
    *wall_seconds = f->check.wall;
  if (stages)
    *stages = f->check.why;
  return SPHSOIL_OK;
}

size_t sphsoil_fos_trial_count(const sphsoil_fos *f)
{
  return f ? f->ntrials : 0;
}

sphsoil_status sphsoil_fos_trial(const sphsoil_fos *f, size_t i, double *value, int *failed,
                                 double *wall_seconds, const char **stages)
{
  if (!f)
    return SPHSOIL_ERR_ARG;
  if (i >= f->ntrials)
    return SPHSOIL_ERR_RANGE;
  const fos_trial *t = &f->trials[i];
  if (value)
    *value = t->p;
  if (failed)
    *failed = t->failed;
  if (wall_seconds)
    *wall_seconds = t->wall;
  if (stages)
    *stages = t->why;
  return SPHSOIL_OK;
}

sphsoil_status sphsoil_fos_result(sphsoil_fos *f, double *value, double *stable, double *failed)
{
  if (!f)
    return SPHSOIL_ERR_ARG;
  if (value)
    *value = NAN;
  if (stable)
    *stable = f->have_stable ? f->p_stable : NAN;
  if (failed)
    *failed = f->have_failed ? f->p_failed : NAN;
  switch (f->outcome) {
  case 0: return fos_fail(f, SPHSOIL_ERR_STATE, "the search has not ended");
  case 2:
    return fos_fail(f, SPHSOIL_ERR_RANGE,
                    "the trial at the lower end of the range (%g) fails already: the value is "
                    "below it",
                    f->lo);
  case 3:
    return fos_fail(f, SPHSOIL_ERR_RANGE,
                    "the trial at the upper end of the range (%g) settles: the value is above "
                    "it",
                    f->hi);
  default: break;
  }
  if (value)
    *value = 0.5 * (f->p_stable + f->p_failed);
  return SPHSOIL_OK;
}
