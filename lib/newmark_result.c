/*
 * newmark_result.c -- the Newmark displacement of a run, written into its
 * result file beside the SPH series (sphsoil_result_add_newmark,
 * docs/design.md section 2.19, docs/results.md).
 *
 * The driving acceleration is the one the run's soil felt in x, with the
 * stage's ramp: r(t) (gravity_x + a_body(t)) per stage (lib/integrator.c),
 * times the direction (+1: toward +x).  It is sampled at the record's
 * points, at every series time and on a grid of at most 1 ms (and 1/40 of
 * a sinusoid's period), so that between samples it is linear to within
 * the ramp's curvature; the block starts each run at rest.  A rigid moving
 * base (stages[].base_acceleration without absorbing_base) is refused: its
 * baseline correction changes the acceleration the soil feels, which this
 * does not model.  With a compliant base the block rides on the rock
 * outcrop: the input acceleration a_g as given (the record, uncorrected)
 * drives it as -a_g.
 */
#include <hdf5.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "case.h"
#include "config.h"
#include "h5util.h"
#include "loads.h"
#include "newmark.h"
#include "sphsoil.h"

typedef struct nm_buf {
  double *t, *a;
  size_t n, cap;
} nm_buf;

static int nm_push(nm_buf *b, double t, double a)
{
  if (b->n == b->cap) {
    size_t cap = b->cap ? 2 * b->cap : 4096;
    double *nt = realloc(b->t, cap * sizeof *nt);
    if (!nt)
      return -1;
    b->t = nt;
    double *na = realloc(b->a, cap * sizeof *na);
    if (!na)
      return -1;
    b->a = na;
    b->cap = cap;
  }
  b->t[b->n] = t;
  b->a[b->n] = a;
  b->n++;
  return 0;
}

static int cmp_double(const void *x, const void *y)
{
  double a = *(const double *)x, b = *(const double *)y;
  return (a > b) - (a < b);
}

/* The x acceleration on soil in stage st at stage-local time ts; with a
 * compliant base (absorbing), the outcropping input acceleration a_g as the
 * block on the rock outcrop feels it in its frame, -a_g. */
static double stage_drive(const cfg_stage *st, double ts, int absorbing)
{
  const double r = st->ramp > 0.0 && ts < st->ramp ? ts / st->ramp : 1.0;
  const double ag = absorbing ? loads_accel(&st->base_accel, ts) : 0.0;
  return r * (st->gravity[0] + loads_accel(&st->body_accel, ts)) - ag;
}

static sphsoil_status nm_err(char *errbuf, size_t len, sphsoil_status st, const char *fmt,
                             const char *a, const char *b)
{
  if (errbuf && len)
    snprintf(errbuf, len, fmt, a, b);
  return st;
}

/* Write a float64 series dataset with units and description (replacing
 * one of that name).  0 or -1. */
static int write_series(hid_t file, const char *name, const double *v, size_t n, const char *units,
                        const char *descr)
{
  char path[128];
  snprintf(path, sizeof path, "/series/%s", name);
  if (h5util_exists(file, path) && H5Ldelete(file, path, H5P_DEFAULT) < 0)
    return -1;
  hsize_t dim = n;
  hid_t space = H5Screate_simple(1, &dim, NULL);
  if (space < 0)
    return -1;
  hid_t ds = H5Dcreate2(file, path, H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  int rc = -1;
  if (ds >= 0) {
    if (H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v) >= 0 &&
        h5util_write_string_attr(ds, "units", units) == 0 &&
        h5util_write_string_attr(ds, "description", descr) == 0)
      rc = 0;
    if (H5Dclose(ds) < 0)
      rc = -1;
  }
  H5Sclose(space);
  return rc;
}

sphsoil_status sphsoil_result_add_newmark(const char *path, double yield_acceleration,
                                          int direction, const char *base_dir, char *errbuf,
                                          size_t errbuf_size)
{
  if (errbuf && errbuf_size)
    errbuf[0] = '\0';
  if (!path)
    return nm_err(errbuf, errbuf_size, SPHSOIL_ERR_ARG, "no result path%s%s", "", "");
  if (direction != 1 && direction != -1)
    return nm_err(errbuf, errbuf_size, SPHSOIL_ERR_ARG,
                  "direction: must be +1 (toward +x) or -1 (toward -x)%s%s", "", "");
  if (!isfinite(yield_acceleration) || yield_acceleration <= 0.0)
    return nm_err(errbuf, errbuf_size, SPHSOIL_ERR_ARG,
                  "yield acceleration: must be a finite number > 0 (m/s^2)%s%s", "", "");
  char err[512];
  sphsoil_result *r = NULL;
  sphsoil_status st = sphsoil_result_open(path, &r, err, sizeof err);
  if (st != SPHSOIL_OK)
    return nm_err(errbuf, errbuf_size, st, "%s%s", err, "");
  const size_t n = sphsoil_result_series_length(r);
  double *ts = n ? malloc(n * sizeof *ts) : NULL;
  double *stage = n ? malloc(n * sizeof *stage) : NULL;
  sphsoil_case *c = NULL;
  nm_buf b = {0};
  double *d = NULL, *dser = NULL;
  if (!n) {
    st = nm_err(errbuf, errbuf_size, SPHSOIL_ERR_STATE, "%s: the result holds no series%s", path,
                "");
    goto done;
  }
  if (!ts || !stage) {
    st = nm_err(errbuf, errbuf_size, SPHSOIL_ERR_NOMEM, "out of memory%s%s", "", "");
    goto done;
  }
  if (sphsoil_result_read_series(r, "time", ts, n) != SPHSOIL_OK ||
      sphsoil_result_read_series(r, "stage", stage, n) != SPHSOIL_OK) {
    st = nm_err(errbuf, errbuf_size, SPHSOIL_ERR_HDF5, "%s: %s", path, sphsoil_result_errmsg(r));
    goto done;
  }
  const char *cj = sphsoil_result_case_json(r);
  st = sphsoil_case_from_json(cj, strlen(cj), base_dir, &c);
  if (st != SPHSOIL_OK) {
    st = nm_err(errbuf, errbuf_size, SPHSOIL_ERR_CASE, "the case stored in the result: %s",
                c ? sphsoil_case_errmsg(c) : "out of memory", "");
    goto done;
  }
  const cfg_case *cfg = case_config(c);
  for (size_t i = 0; i < cfg->nstages; i++)
    if (cfg->stages[i].base_accel.type != ACCEL_NONE && !cfg->absorb.on) {
      char p[64];
      snprintf(p, sizeof p, "stages[%zu].base_acceleration", i);
      st = nm_err(errbuf, errbuf_size, SPHSOIL_ERR_CASE,
                  "%s: a base motion is not supported by the Newmark series (its baseline "
                  "correction changes the acceleration%s); give the record as a body "
                  "acceleration",
                  p, "");
      goto done;
    }
  /* the samples: per stage, from its first to its last series time */
  size_t i0 = 0;
  while (i0 < n) {
    size_t i1 = i0;
    while (i1 + 1 < n && stage[i1 + 1] == stage[i0])
      i1++;
    const long si = (long)stage[i0];
    if (si < 0 || (size_t)si >= cfg->nstages) {
      st = nm_err(errbuf, errbuf_size, SPHSOIL_ERR_STATE, "%s: series stage out of range%s", path,
                  "");
      goto done;
    }
    const cfg_stage *sg = &cfg->stages[si];
    /* the stage began at the end of the one before (or at 0) */
    const double T0 = i0 > 0 ? ts[i0 - 1] : 0.0, T1 = ts[i1];
    size_t first = b.n;
    for (size_t k = i0; k <= i1; k++)
      if (nm_push(&b, ts[k], 0.0))
        goto nomem;
    double h = 1e-3;
    if (sg->body_accel.type == ACCEL_SINUSOID)
      h = fmin(h, 1.0 / (40.0 * sg->body_accel.frequency));
    if (sg->base_accel.type == ACCEL_SINUSOID)
      h = fmin(h, 1.0 / (40.0 * sg->base_accel.frequency));
    for (double t = T0; t < T1; t += h)
      if (nm_push(&b, t, 0.0))
        goto nomem;
    for (int w = 0; w < 2; w++) {
      const cfg_accel *ac = w ? &sg->base_accel : &sg->body_accel;
      if (ac->type == ACCEL_RECORD && (!w || cfg->absorb.on))
        for (size_t k = 0; k < ac->record.n; k++) {
          double t = T0 + ac->start + ac->record.t[k];
          if (t > T0 && t < T1 && nm_push(&b, t, 0.0))
            goto nomem;
        }
    }
    if (sg->ramp > 0.0 && T0 + sg->ramp < T1 && nm_push(&b, T0 + sg->ramp, 0.0))
      goto nomem;
    qsort(b.t + first, b.n - first, sizeof *b.t, cmp_double);
    for (size_t k = first; k < b.n; k++)
      b.a[k] = direction * stage_drive(sg, b.t[k] - T0, cfg->absorb.on);
    i0 = i1 + 1;
  }
  d = malloc(b.n * sizeof *d);
  dser = malloc(n * sizeof *dser);
  if (!d || !dser)
    goto nomem;
  double dfin = 0.0;
  if (newmark_integrate(b.t, b.a, b.n, yield_acceleration, d, &dfin, NULL, err, sizeof err)) {
    st = nm_err(errbuf, errbuf_size, SPHSOIL_ERR_INTERNAL, "Newmark: %s%s", err, "");
    goto done;
  }
  /* every series time is a sample: the last sample at or before it */
  for (size_t k = 0, j = 0; k < n; k++) {
    while (j + 1 < b.n && b.t[j + 1] <= ts[k])
      j++;
    dser[k] = d[j];
  }
  sphsoil_result_close(r);
  r = NULL;
  h5util_quiet q;
  h5util_quiet_begin(&q);
  hid_t file = H5Fopen(path, H5F_ACC_RDWR, H5P_DEFAULT);
  int rc = -1;
  if (file >= 0) {
    char descr[256], js[512];
    snprintf(descr, sizeof descr,
             "Newmark (1965) rigid-block sliding displacement toward %s for k_y = %.6g m/s^2 "
             "under the run's x acceleration (docs/design.md section 2.19)",
             direction < 0 ? "-x" : "+x", yield_acceleration);
    snprintf(js, sizeof js,
             "{\"yield_acceleration\": %.17g, \"direction\": %d, \"displacement_at_end\": "
             "%.17g, \"permanent_displacement\": %.17g}",
             yield_acceleration, direction, dser[n - 1], dfin);
    rc = write_series(file, "newmark_displacement", dser, n, "m", descr);
    if (rc == 0)
      rc = h5util_write_string_attr(file, "newmark", js);
    if (H5Fclose(file) < 0)
      rc = -1;
  }
  char detail[256];
  h5util_error_detail(detail, sizeof detail);
  h5util_quiet_end(&q);
  if (rc != 0)
    st = nm_err(errbuf, errbuf_size, SPHSOIL_ERR_HDF5, "%s: cannot write the Newmark series: %s",
                path, detail);
  else
    st = SPHSOIL_OK;
  goto done;
nomem:
  st = nm_err(errbuf, errbuf_size, SPHSOIL_ERR_NOMEM, "out of memory%s%s", "", "");
done:
  sphsoil_result_close(r);
  sphsoil_case_destroy(c);
  free(ts);
  free(stage);
  free(b.t);
  free(b.a);
  free(d);
  free(dser);
  return st;
}
