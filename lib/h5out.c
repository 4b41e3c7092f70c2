/*
 * h5out.c -- streaming HDF5 result writer (docs/design.md section 5); the layout is
 * described in h5out.h; the XDMF sidecar writer is at the end of this file.
 *
 * Choices, and why:
 *  - Default (earliest) file format: readable by every HDF5 >= 1.8, h5py,
 *    ParaView and MATLAB, and no superblock "open for write" flag, so that a
 *    crashed run's file opens without h5clear.
 *  - Series: one chunked, extendible 1-D float64 dataset per series.  Rows
 *    are buffered in memory (SERIES_BLOCK rows) and written as one
 *    extend + hyperslab write per series when the block fills, at
 *    h5out_flush and at h5out_close, so an append costs a memcpy.
 *  - Frames: contiguous, uncompressed datasets with fill values never
 *    written, so a frame write is one H5Dwrite per field at close to disk
 *    bandwidth.  float32 frames let HDF5 convert from double.
 *  - The effective case JSON is a variable-length UTF-8 string attribute
 *    "case".  A variable-length attribute keeps its text in the global heap,
 *    so HDF5 1.10 takes any length (a fixed-length one fails beyond the
 *    64 KiB object header: measured, a 100 KiB one is refused).  Still,
 *    longer than CASE_ATTR_MAX (60000 bytes) the JSON goes to the scalar
 *    string dataset /case_json, "case" says so and "case_dataset" names the
 *    dataset: so that a fixed-length copy of the attribute (as some tools
 *    write strings) still fits, and `h5dump -A` stays readable.  The reader
 *    (lib/result.c) handles both.
 *  - stop_reason is "running" from the open, so an interrupted run is
 *    recognisable; h5out_close replaces it.
 */
#include "h5out.h"

#include "h5util.h"

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <hdf5.h>

#define SERIES_BLOCK 1024   /* rows buffered before an extend + write */
#define SERIES_CHUNK 4096   /* chunk size of series datasets, elements */
#define CASE_ATTR_MAX 60000 /* longer case JSON goes to /case_json */
#define MAX_FRAMES 1000000  /* six-digit frame names */
#define SPHSOIL_UNITS                                                                              \
  "SI: m, s, kg, Pa (N/m^2); plane strain, per metre thickness; tension positive"

struct h5out {
  hid_t file;
  hid_t frames; /* /frames group */
  char *path;
  size_t n; /* particles */
  size_t nseries;
  char **names;
  hid_t *dsets;
  double *buf;        /* nseries x SERIES_BLOCK, series-major */
  size_t buf_rows;    /* rows buffered */
  hsize_t series_len; /* rows in the file */
  size_t nframes;
  int float32;
};

static void set_err(char *err, size_t errlen, const char *fmt, ...)
{
  va_list ap;
  if (!err || errlen == 0)
    return;
  va_start(ap, fmt);
  vsnprintf(err, errlen, fmt, ap);
  va_end(ap);
}

/* Message for a failed HDF5 call: what, the file, the object, the detail. */
static void set_h5err(char *err, size_t errlen, const char *what, const char *path,
                      const char *object)
{
  char detail[512];
  h5util_error_detail(detail, sizeof detail);
  set_err(err, errlen, "%s: %s%s%s%s%s", path, what, object ? " " : "", object ? object : "",
          detail[0] ? ": " : "", detail);
}

static char *dup_str(const char *s)
{
  size_t n = strlen(s);
  char *d = malloc(n + 1);
  if (d)
    memcpy(d, s, n + 1);
  return d;
}

static int write_scalar_attr(hid_t obj, const char *name, hid_t ftype, hid_t mtype, const void *v)
{
  hid_t space = H5Screate(H5S_SCALAR), a;
  int rc = -1;
  if (space < 0)
    return -1;
  a = H5Acreate2(obj, name, ftype, space, H5P_DEFAULT, H5P_DEFAULT);
  if (a >= 0) {
    if (H5Awrite(a, mtype, v) >= 0)
      rc = 0;
    if (H5Aclose(a) < 0)
      rc = -1;
  }
  H5Sclose(space);
  return rc;
}

/* Scalar variable-length UTF-8 string dataset. */
static int write_string_dataset(hid_t loc, const char *name, const char *value)
{
  hid_t t = H5Tcopy(H5T_C_S1), space = H5I_INVALID_HID, d;
  int rc = -1;
  if (t < 0)
    return -1;
  if (H5Tset_size(t, H5T_VARIABLE) >= 0 && H5Tset_cset(t, H5T_CSET_UTF8) >= 0 &&
      (space = H5Screate(H5S_SCALAR)) >= 0) {
    d = H5Dcreate2(loc, name, t, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    if (d >= 0) {
      if (H5Dwrite(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, &value) >= 0)
        rc = 0;
      if (H5Dclose(d) < 0)
        rc = -1;
    }
  }
  if (space >= 0)
    H5Sclose(space);
  H5Tclose(t);
  return rc;
}

static int valid_series_name(const char *s)
{
  if (!s || !s[0] || strchr(s, '/') || strcmp(s, ".") == 0 || strlen(s) > 255)
    return 0;
  return 1;
}

/* Free everything; ids are closed without error checks (used on failure). */
static void destroy(h5out *h)
{
  size_t i;
  if (!h)
    return;
  if (h->dsets)
    for (i = 0; i < h->nseries; i++)
      if (h->dsets[i] >= 0)
        H5Dclose(h->dsets[i]);
  if (h->frames >= 0)
    H5Gclose(h->frames);
  if (h->file >= 0)
    H5Fclose(h->file);
  if (h->names)
    for (i = 0; i < h->nseries; i++)
      free(h->names[i]);
  free(h->names);
  free(h->dsets);
  free(h->buf);
  free(h->path);
  free(h);
}

/* Units of the series every run records (docs/design.md section 5); the case's
 * monitors carry theirs in the case JSON. */
static const char *series_units(const char *name)
{
  static const char *const known[][2] = {
      {"time", "s"}, {"step", "1"}, {"dt", "s"}, {"kinetic_energy", "J/m"}};
  size_t i;
  for (i = 0; i < sizeof known / sizeof known[0]; i++)
    if (strcmp(name, known[i][0]) == 0)
      return known[i][1];
  return NULL;
}

static int create_series(h5out *h, hid_t grp, size_t i, char *err, size_t errlen)
{
  hsize_t dims[1] = {0}, maxdims[1] = {H5S_UNLIMITED}, chunk[1] = {SERIES_CHUNK};
  hid_t space = H5Screate_simple(1, dims, maxdims);
  hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  int rc = -1;
  if (space >= 0 && dcpl >= 0 && H5Pset_chunk(dcpl, 1, chunk) >= 0) {
    h->dsets[i] =
        H5Dcreate2(grp, h->names[i], H5T_IEEE_F64LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    if (h->dsets[i] >= 0) {
      const char *u = series_units(h->names[i]);
      rc = u ? h5util_write_string_attr(h->dsets[i], "units", u) : 0;
    }
  }
  if (rc < 0) {
    char obj[300];
    snprintf(obj, sizeof obj, "/series/%s", h->names[i]);
    set_h5err(err, errlen, "cannot create dataset", h->path, obj);
  }
  if (dcpl >= 0)
    H5Pclose(dcpl);
  if (space >= 0)
    H5Sclose(space);
  return rc;
}

static int write_root(h5out *h, const char *version, const char *case_json, char *err,
                      size_t errlen)
{
  unsigned long long np = (unsigned long long)h->n;
  int schema = H5UTIL_RESULT_SCHEMA;
  const char *what = NULL;
  if (h5util_write_string_attr(h->file, "sphsoil_version", version) < 0)
    what = "sphsoil_version";
  else if (h5util_write_string_attr(h->file, "stop_reason", "running") < 0)
    what = "stop_reason";
  else if (write_scalar_attr(h->file, "schema_version", H5T_STD_I32LE, H5T_NATIVE_INT, &schema) < 0)
    what = "schema_version";
  else if (write_scalar_attr(h->file, "particles", H5T_STD_U64LE, H5T_NATIVE_ULLONG, &np) < 0)
    what = "particles";
  else if (h5util_write_string_attr(h->file, "units", SPHSOIL_UNITS) < 0)
    what = "units";
  if (what) {
    set_h5err(err, errlen, "cannot write root attribute", h->path, what);
    return -1;
  }
  if (strlen(case_json) <= CASE_ATTR_MAX) {
    if (h5util_write_string_attr(h->file, "case", case_json) < 0) {
      set_h5err(err, errlen, "cannot write root attribute", h->path, "case");
      return -1;
    }
  } else {
    if (write_string_dataset(h->file, "/case_json", case_json) < 0) {
      set_h5err(err, errlen, "cannot write dataset", h->path, "/case_json");
      return -1;
    }
    if (h5util_write_string_attr(h->file, "case",
                                 "(too long for an attribute: see dataset /case_json)") < 0 ||
        h5util_write_string_attr(h->file, "case_dataset", "/case_json") < 0) {
      set_h5err(err, errlen, "cannot write root attribute", h->path, "case");
      return -1;
    }
  }
  return 0;
}

/* 0 .. N-1 as the XDMF Polyvertex connectivity: the Xdmf3 readers make no
 * cells (so ParaView draws nothing) for a Polyvertex topology without one.
 * Written once, in blocks, as int32 (int64 beyond 2^31 particles). */
static int write_connectivity(h5out *h)
{
  enum { BLOCK = 65536 };
  hsize_t dims[1], start[1], count[1];
  hid_t space, d, ms;
  long long *buf;
  size_t i, k;
  int rc = 0;
  if (h->n == 0)
    return 0;
  dims[0] = (hsize_t)h->n;
  buf = malloc(BLOCK * sizeof *buf);
  if (!buf)
    return -1;
  space = H5Screate_simple(1, dims, NULL);
  if (space < 0) {
    free(buf);
    return -1;
  }
  d = H5Dcreate2(h->file, H5UTIL_CONNECTIVITY, h->n <= 2147483647u ? H5T_STD_I32LE : H5T_STD_I64LE,
                 space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (d < 0)
    rc = -1;
  for (i = 0; rc == 0 && i < h->n; i += BLOCK) {
    count[0] = h->n - i < BLOCK ? h->n - i : BLOCK;
    start[0] = i;
    for (k = 0; k < count[0]; k++)
      buf[k] = (long long)(i + k);
    ms = H5Screate_simple(1, count, NULL);
    if (ms < 0 || H5Sselect_hyperslab(space, H5S_SELECT_SET, start, NULL, count, NULL) < 0 ||
        H5Dwrite(d, H5T_NATIVE_LLONG, ms, space, H5P_DEFAULT, buf) < 0)
      rc = -1;
    if (ms >= 0)
      H5Sclose(ms);
  }
  if (rc == 0 &&
      h5util_write_string_attr(d, "description", "0 .. N-1, the XDMF Polyvertex connectivity") < 0)
    rc = -1;
  if (d >= 0 && H5Dclose(d) < 0)
    rc = -1;
  H5Sclose(space);
  free(buf);
  return rc;
}

int h5out_open(h5out **out, const char *path, const char *version, const char *case_json,
               size_t nparticles, size_t nseries, const char *const *series_names,
               int float32_frames, char *err, size_t errlen)
{
  h5out *h;
  h5util_quiet q;
  hid_t gcpl, grp;
  size_t i, j;
  int created = 0;

  if (err && errlen)
    err[0] = '\0';
  if (!out) {
    set_err(err, errlen, "h5out_open: out is NULL");
    return -1;
  }
  *out = NULL;
  if (!path || !path[0]) {
    set_err(err, errlen, "h5out_open: empty output path");
    return -1;
  }
  if (nseries > 0 && !series_names) {
    set_err(err, errlen, "%s: series names missing", path);
    return -1;
  }
  for (i = 0; i < nseries; i++) {
    if (!valid_series_name(series_names[i])) {
      set_err(err, errlen,
              "%s: invalid series name \"%s\" (series %zu): names are 1 to 255 "
              "characters without '/'",
              path, series_names[i] ? series_names[i] : "(null)", i);
      return -1;
    }
    for (j = 0; j < i; j++)
      if (strcmp(series_names[i], series_names[j]) == 0) {
        set_err(err, errlen, "%s: series name \"%s\" given twice", path, series_names[i]);
        return -1;
      }
  }

  h = calloc(1, sizeof *h);
  if (!h) {
    set_err(err, errlen, "%s: out of memory", path);
    return -1;
  }
  h->file = h->frames = H5I_INVALID_HID;
  h->n = nparticles;
  h->nseries = nseries;
  h->float32 = float32_frames ? 1 : 0;
  h->path = dup_str(path);
  h->names = calloc(nseries ? nseries : 1, sizeof *h->names);
  h->dsets = malloc((nseries ? nseries : 1) * sizeof *h->dsets);
  h->buf = malloc((nseries ? nseries : 1) * SERIES_BLOCK * sizeof *h->buf);
  if (!h->path || !h->names || !h->dsets || !h->buf) {
    destroy(h);
    set_err(err, errlen, "%s: out of memory", path);
    return -1;
  }
  for (i = 0; i < nseries; i++)
    h->dsets[i] = H5I_INVALID_HID;
  for (i = 0; i < nseries; i++) {
    h->names[i] = dup_str(series_names[i]);
    if (!h->names[i]) {
      destroy(h);
      set_err(err, errlen, "%s: out of memory", path);
      return -1;
    }
  }

  h5util_quiet_begin(&q);
  /* The default file access properties (weak close degree), so that the
   * same process can open the result read-only while it is being written
   * (HDF5 shares the open file; differing close degrees would refuse). */
  h->file = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (h->file < 0) {
    char detail[512];
    h5util_error_detail(detail, sizeof detail);
    /* errno from the failed open(2) names the usual causes plainly. */
    set_err(err, errlen, "cannot create result file %s%s%s", path, detail[0] ? ": " : "", detail);
    goto fail;
  }
  created = 1;
  if (write_root(h, version ? version : "", case_json ? case_json : "{}", err, errlen) < 0)
    goto fail;

  /* Track creation order so that readers list the series in the order the
   * solver gave them (time, step, dt, ...), not alphabetically. */
  gcpl = H5Pcreate(H5P_GROUP_CREATE);
  if (gcpl >= 0)
    H5Pset_link_creation_order(gcpl, H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED);
  grp = H5Gcreate2(h->file, "/series", H5P_DEFAULT, gcpl >= 0 ? gcpl : H5P_DEFAULT, H5P_DEFAULT);
  if (gcpl >= 0)
    H5Pclose(gcpl);
  if (grp < 0) {
    set_h5err(err, errlen, "cannot create group", path, "/series");
    goto fail;
  }
  for (i = 0; i < nseries; i++)
    if (create_series(h, grp, i, err, errlen) < 0) {
      H5Gclose(grp);
      goto fail;
    }
  H5Gclose(grp);
  h->frames = H5Gcreate2(h->file, "/frames", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (h->frames < 0) {
    set_h5err(err, errlen, "cannot create group", path, "/frames");
    goto fail;
  }
  if (write_connectivity(h) < 0) {
    set_h5err(err, errlen, "cannot write dataset", path, H5UTIL_CONNECTIVITY);
    goto fail;
  }
  if (H5Fflush(h->file, H5F_SCOPE_GLOBAL) < 0) {
    set_h5err(err, errlen, "cannot flush", path, NULL);
    goto fail;
  }
  h5util_quiet_end(&q);
  {
    /* The sidecar of an earlier run of this name describes frames that the
     * truncated file no longer has. */
    char *xmf = h5out_xdmf_path(path);
    if (xmf)
      remove(xmf);
    free(xmf);
  }
  *out = h;
  return 0;

fail:
  destroy(h);
  H5Eclear2(H5E_DEFAULT);
  h5util_quiet_end(&q);
  /* Leave no half-written result behind for someone to open later. */
  if (created)
    unlink(path);
  return -1;
}

/* Write the buffered series rows: one extend and one write per series. */
static int flush_series(h5out *h, char *err, size_t errlen)
{
  size_t i;
  hsize_t start[1], count[1], newlen[1];
  if (h->buf_rows == 0)
    return 0;
  start[0] = h->series_len;
  count[0] = h->buf_rows;
  newlen[0] = h->series_len + h->buf_rows;
  for (i = 0; i < h->nseries; i++) {
    hid_t fs = H5I_INVALID_HID, ms = H5I_INVALID_HID;
    int ok = 0;
    if (H5Dset_extent(h->dsets[i], newlen) >= 0 && (fs = H5Dget_space(h->dsets[i])) >= 0 &&
        H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, NULL, count, NULL) >= 0 &&
        (ms = H5Screate_simple(1, count, NULL)) >= 0 &&
        H5Dwrite(h->dsets[i], H5T_NATIVE_DOUBLE, ms, fs, H5P_DEFAULT, h->buf + i * SERIES_BLOCK) >=
            0)
      ok = 1;
    if (ms >= 0)
      H5Sclose(ms);
    if (fs >= 0)
      H5Sclose(fs);
    if (!ok) {
      char obj[300];
      snprintf(obj, sizeof obj, "/series/%s", h->names[i]);
      set_h5err(err, errlen, "cannot append to dataset", h->path, obj);
      return -1;
    }
  }
  h->series_len += h->buf_rows;
  h->buf_rows = 0;
  return 0;
}

int h5out_append_series(h5out *h, const double *row, char *err, size_t errlen)
{
  size_t i;
  if (!h) {
    set_err(err, errlen, "h5out_append_series: no writer");
    return -1;
  }
  if (h->nseries == 0)
    return 0;
  if (!row) {
    set_err(err, errlen, "%s: h5out_append_series: row is NULL", h->path);
    return -1;
  }
  if (h->buf_rows == SERIES_BLOCK) {
    h5util_quiet q;
    int rc;
    h5util_quiet_begin(&q);
    rc = flush_series(h, err, errlen);
    h5util_quiet_end(&q);
    if (rc < 0)
      return -1;
  }
  for (i = 0; i < h->nseries; i++)
    h->buf[i * SERIES_BLOCK + h->buf_rows] = row[i];
  h->buf_rows++;
  return 0;
}

/* One frame dataset: n rows of `components` columns. */
static int write_field(h5out *h, hid_t grp, int fi, const void *data)
{
  const h5util_field *f = &h5util_fields[fi];
  hsize_t dims[2];
  int rank = f->components > 1 ? 2 : 1;
  hid_t space, dcpl, d, ftype, mtype;
  int rc = -1;
  dims[0] = (hsize_t)h->n;
  dims[1] = (hsize_t)f->components;
  if (f->is_int) {
    ftype = H5T_STD_I32LE;
    mtype = H5T_NATIVE_INT;
  } else {
    ftype = h->float32 ? H5T_IEEE_F32LE : H5T_IEEE_F64LE;
    mtype = H5T_NATIVE_DOUBLE;
  }
  space = H5Screate_simple(rank, dims, NULL);
  if (space < 0)
    return -1;
  dcpl = H5Pcreate(H5P_DATASET_CREATE);
  if (dcpl < 0 || H5Pset_layout(dcpl, H5D_CONTIGUOUS) < 0 ||
      H5Pset_fill_time(dcpl, H5D_FILL_TIME_NEVER) < 0) {
    if (dcpl >= 0)
      H5Pclose(dcpl);
    H5Sclose(space);
    return -1;
  }
  d = H5Dcreate2(grp, f->name, ftype, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  if (d >= 0) {
    if ((h->n == 0 || H5Dwrite(d, mtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) >= 0) &&
        h5util_write_string_attr(d, "units", f->units) >= 0 &&
        h5util_write_string_attr(d, "description", f->description) >= 0)
      rc = 0;
    if (H5Dclose(d) < 0)
      rc = -1;
  }
  H5Pclose(dcpl);
  H5Sclose(space);
  return rc;
}

int h5out_write_frame(h5out *h, const h5out_frame *f, char *err, size_t errlen)
{
  const void *data[H5UTIL_NFIELDS];
  char gname[32], obj[64];
  h5util_quiet q;
  hid_t grp;
  long long step;
  int i, stage, rc = -1;

  if (!h || !f) {
    set_err(err, errlen, "h5out_write_frame: %s is NULL", h ? "frame" : "writer");
    return -1;
  }
  if (f->n != h->n) {
    set_err(err, errlen, "%s: frame %zu has %zu particles, the file was opened for %zu", h->path,
            h->nframes, f->n, h->n);
    return -1;
  }
  data[0] = f->position;
  data[1] = f->velocity;
  data[2] = f->displacement;
  data[3] = f->stress;
  data[4] = f->density;
  data[5] = f->plastic_strain;
  data[6] = f->shear_strain;
  data[7] = f->material;
  data[8] = f->kind;
  for (i = 0; i < H5UTIL_NFIELDS; i++)
    if (!data[i] && h->n > 0) {
      set_err(err, errlen, "%s: frame %zu: field %s is NULL", h->path, h->nframes,
              h5util_fields[i].name);
      return -1;
    }
  if (h->nframes >= MAX_FRAMES) {
    set_err(err, errlen, "%s: too many frames (at most %d)", h->path, MAX_FRAMES);
    return -1;
  }
  snprintf(gname, sizeof gname, "%06zu", h->nframes);
  h5util_quiet_begin(&q);
  grp = H5Gcreate2(h->frames, gname, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (grp < 0) {
    snprintf(obj, sizeof obj, "/frames/%s", gname);
    set_h5err(err, errlen, "cannot create group", h->path, obj);
    goto done;
  }
  step = (long long)f->step;
  stage = f->stage;
  if (write_scalar_attr(grp, "time", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &f->time) < 0 ||
      write_scalar_attr(grp, "step", H5T_STD_I64LE, H5T_NATIVE_LLONG, &step) < 0 ||
      write_scalar_attr(grp, "stage", H5T_STD_I32LE, H5T_NATIVE_INT, &stage) < 0) {
    snprintf(obj, sizeof obj, "/frames/%s", gname);
    set_h5err(err, errlen, "cannot write attributes of", h->path, obj);
    H5Gclose(grp);
    goto done;
  }
  for (i = 0; i < H5UTIL_NFIELDS; i++)
    if (write_field(h, grp, i, data[i]) < 0) {
      snprintf(obj, sizeof obj, "/frames/%s/%s", gname, h5util_fields[i].name);
      set_h5err(err, errlen, "cannot write dataset", h->path, obj);
      H5Gclose(grp);
      goto done;
    }
  if (H5Gclose(grp) < 0) {
    snprintf(obj, sizeof obj, "/frames/%s", gname);
    set_h5err(err, errlen, "cannot close group", h->path, obj);
    goto done;
  }
  h->nframes++;
  rc = 0;
done:
  if (rc < 0 && grp >= 0) {
    /* Drop the half-written group: readers and the sidecar never see it,
     * and the next frame can take its name. */
    H5Ldelete(h->frames, gname, H5P_DEFAULT);
    H5Eclear2(H5E_DEFAULT);
  }
  h5util_quiet_end(&q);
  return rc;
}

int h5out_flush(h5out *h, char *err, size_t errlen)
{
  h5util_quiet q;
  int rc;
  if (!h) {
    set_err(err, errlen, "h5out_flush: no writer");
    return -1;
  }
  h5util_quiet_begin(&q);
  rc = flush_series(h, err, errlen);
  if (rc == 0 && H5Fflush(h->file, H5F_SCOPE_GLOBAL) < 0) {
    set_h5err(err, errlen, "cannot flush", h->path, NULL);
    rc = -1;
  }
  h5util_quiet_end(&q);
  return rc;
}

int h5out_set_root_attr(h5out *h, const char *name, const char *value, char *err, size_t errlen)
{
  h5util_quiet q;
  int rc = 0;
  if (!h || !name || !value)
    return -1;
  h5util_quiet_begin(&q);
  if (h5util_write_string_attr(h->file, name, value) < 0) {
    set_h5err(err, errlen, "cannot write root attribute", h->path, name);
    rc = -1;
  }
  h5util_quiet_end(&q);
  return rc;
}

int h5out_close(h5out *h, const char *stop_reason, char *err, size_t errlen)
{
  h5util_quiet q;
  char *path;
  int rc = 0;
  size_t i;
  if (!h)
    return 0;
  h5util_quiet_begin(&q);
  if (flush_series(h, err, errlen) < 0)
    rc = -1;
  if (h5util_write_string_attr(h->file, "stop_reason",
                               stop_reason && stop_reason[0] ? stop_reason : "finished") < 0 &&
      rc == 0) {
    set_h5err(err, errlen, "cannot write root attribute", h->path, "stop_reason");
    rc = -1;
  }
  for (i = 0; i < h->nseries; i++) {
    if (H5Dclose(h->dsets[i]) < 0 && rc == 0) {
      char obj[300];
      snprintf(obj, sizeof obj, "/series/%s", h->names[i]);
      set_h5err(err, errlen, "cannot close dataset", h->path, obj);
      rc = -1;
    }
    h->dsets[i] = H5I_INVALID_HID;
  }
  if (H5Gclose(h->frames) < 0 && rc == 0) {
    set_h5err(err, errlen, "cannot close group", h->path, "/frames");
    rc = -1;
  }
  h->frames = H5I_INVALID_HID;
  if (H5Fclose(h->file) < 0 && rc == 0) {
    set_h5err(err, errlen, "cannot close file", h->path, NULL);
    rc = -1;
  }
  h->file = H5I_INVALID_HID;
  h5util_quiet_end(&q);
  path = h->path;
  h->path = NULL;
  destroy(h);
  if (rc == 0)
    rc = h5out_write_xdmf(path, err, errlen);
  free(path);
  return rc;
}

/* ------------------------------------------------------------------------
 * XDMF sidecar
 *
 * XDMF 2 (Version="2.0"): one temporal collection, one Uniform grid per
 * frame with <Time>, a Polyvertex topology over the N particles and XY
 * geometry.  The heavy data stays in the HDF5 file, referenced by its base
 * name so that the pair can be moved together.  What ParaView 5.11 makes of
 * it (checked with scripts/check_xdmf.py):
 *
 *  - Topology: the connectivity 0..N-1 is the dataset /xdmf_connectivity.
 *    The Xdmf2 reader ("XDMF Reader") makes the N vertex cells without it,
 *    the Xdmf3 readers make none, and ParaView then draws nothing.
 *  - velocity, displacement: AttributeType "Vector" on the N x 2 datasets.
 *    The Xdmf2 reader pads 2-component vectors to 3 with z = 0
 *    (vtkXdmfHeavyData::ReadAttribute), so glyphs work; the Xdmf3 readers
 *    keep 2 components (colouring by magnitude or component works).
 *  - stress: AttributeType "Matrix" on the N x 4 dataset gives a
 *    4-component array "stress" (xx yy zz xy) in every reader, and
 *    stress_xx, stress_yy, stress_zz, stress_xy are Scalars, each a
 *    HyperSlab DataItem (start, stride, count) of the same dataset.  The
 *    Xdmf3 readers of ParaView 5.11 cannot read HyperSlab (or Function)
 *    items: they ask for the array type before reading, and a reference
 *    item has none until read, so they skip these four with the message
 *    "Skipping unrecognized array type [None]"; "stress" has the values.
 *    pvpython's OpenDataFile picks Xdmf3ReaderS for .xmf: choose "XDMF
 *    Reader" to get the named components.
 *  - density, plastic_strain, shear_strain, material, kind: Scalars.
 *
 * The frame list, times and dataset shapes and types are read from the
 * HDF5 file itself, so the sidecar can be regenerated for any result.  It
 * is written to OUT.xmf.tmp and renamed, so readers never see half a file.
 * ------------------------------------------------------------------------ */

char *h5out_xdmf_path(const char *h5path)
{
  size_t n;
  char *s;
  if (!h5path)
    return NULL;
  n = strlen(h5path);
  s = malloc(n + 5);
  if (!s)
    return NULL;
  memcpy(s, h5path, n + 1);
  if (n > 3 && strcmp(h5path + n - 3, ".h5") == 0)
    memcpy(s + n - 3, ".xmf", 5);
  else
    memcpy(s + n, ".xmf", 5);
  return s;
}

/* XML-escape s into a new string. */
static char *xml_escape(const char *s)
{
  size_t n = 0;
  const char *p;
  char *out, *q;
  for (p = s; *p; p++)
    n += (*p == '&') ? 5 : (*p == '<' || *p == '>') ? 4 : (*p == '"' || *p == '\'') ? 6 : 1;
  out = malloc(n + 1);
  if (!out)
    return NULL;
  for (p = s, q = out; *p; p++) {
    switch (*p) {
    case '&':
      memcpy(q, "&amp;", 5);
      q += 5;
      break;
    case '<':
      memcpy(q, "&lt;", 4);
      q += 4;
      break;
    case '>':
      memcpy(q, "&gt;", 4);
      q += 4;
      break;
    case '"':
      memcpy(q, "&quot;", 6);
      q += 6;
      break;
    case '\'':
      memcpy(q, "&apos;", 6);
      q += 6;
      break;
    default: *q++ = *p;
    }
  }
  *q = '\0';
  return out;
}

typedef struct xdmf_item {
  int present;
  int rank;
  unsigned long long dims[2];
  const char *number_type; /* "Float" or "Int" */
  int precision;
} xdmf_item;

/* Shape and type of dataset loc/name. */
static int probe_dataset(hid_t grp, const char *name, xdmf_item *it)
{
  hid_t d, s, t;
  hsize_t dims[2] = {0, 0};
  int rank, ok = 0;
  memset(it, 0, sizeof *it);
  if (H5Lexists(grp, name, H5P_DEFAULT) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    return 0;
  }
  d = H5Dopen2(grp, name, H5P_DEFAULT);
  if (d < 0)
    return -1;
  s = H5Dget_space(d);
  t = H5Dget_type(d);
  rank = s >= 0 ? H5Sget_simple_extent_ndims(s) : -1;
  if (rank >= 1 && rank <= 2 && H5Sget_simple_extent_dims(s, dims, NULL) >= 0 && t >= 0) {
    H5T_class_t c = H5Tget_class(t);
    size_t sz = H5Tget_size(t);
    it->rank = rank;
    it->dims[0] = dims[0];
    it->dims[1] = rank == 2 ? dims[1] : 1;
    it->precision = (int)sz;
    if (c == H5T_FLOAT && (sz == 4 || sz == 8)) {
      it->number_type = "Float";
      ok = 1;
    } else if (c == H5T_INTEGER && (sz == 1 || sz == 4 || sz == 8)) {
      it->number_type = H5Tget_sign(t) == H5T_SGN_NONE ? "UInt" : "Int";
      ok = 1;
    }
  }
  if (t >= 0)
    H5Tclose(t);
  if (s >= 0)
    H5Sclose(s);
  H5Dclose(d);
  it->present = ok;
  return ok ? 1 : -1;
}

static void xdmf_dims(FILE *fp, const xdmf_item *it)
{
  if (it->rank == 2)
    fprintf(fp, "%llu %llu", it->dims[0], it->dims[1]);
  else
    fprintf(fp, "%llu", it->dims[0]);
}

static void xdmf_heavy(FILE *fp, const char *indent, const xdmf_item *it, const char *file,
                       const char *frame, const char *name)
{
  fprintf(fp, "%s<DataItem Dimensions=\"", indent);
  xdmf_dims(fp, it);
  fprintf(fp, "\" NumberType=\"%s\" Precision=\"%d\" Format=\"HDF\">%s:/frames/%s/%s</DataItem>\n",
          it->number_type, it->precision, file, frame, name);
}

/* A scalar attribute: column col of an N x ncol dataset (a HyperSlab), or
 * the whole 1-D dataset when col < 0. */
static void xdmf_scalar(FILE *fp, const char *aname, const xdmf_item *it, int col, const char *file,
                        const char *frame, const char *dname)
{
  fprintf(fp, "      <Attribute Name=\"%s\" AttributeType=\"Scalar\" Center=\"Node\">\n", aname);
  if (col < 0) {
    xdmf_heavy(fp, "        ", it, file, frame, dname);
  } else {
    fprintf(fp,
            "        <DataItem ItemType=\"HyperSlab\" Dimensions=\"%llu 1\" Type=\"HyperSlab\">\n"
            "          <DataItem Dimensions=\"3 2\" Format=\"XML\">0 %d 1 1 %llu 1</DataItem>\n",
            it->dims[0], col, it->dims[0]);
    xdmf_heavy(fp, "          ", it, file, frame, dname);
    fprintf(fp, "        </DataItem>\n");
  }
  fprintf(fp, "      </Attribute>\n");
}

/* One frame's grid.  Datasets that are missing or of the wrong shape are
 * left out (a frame without a usable position or time altogether), so that
 * a sidecar can be made for any result, even a damaged one.  Returns 1 when
 * the grid was written, 0 when the frame was left out, -1 on failure. */
static int xdmf_frame(FILE *fp, hid_t file, const char *fname, const char *frame,
                      unsigned long long n, const xdmf_item *conn, char *err, size_t errlen,
                      const char *h5path)
{
  static const char *const stress_comp[4] = {"xx", "yy", "zz", "xy"};
  char gpath[64], aname[64];
  xdmf_item items[H5UTIL_NFIELDS];
  double time = 0.0;
  hid_t g;
  int i, c;

  snprintf(gpath, sizeof gpath, "/frames/%s", frame);
  g = H5Gopen2(file, gpath, H5P_DEFAULT);
  if (g < 0) {
    set_h5err(err, errlen, "cannot open group", h5path, gpath);
    return -1;
  }
  if (h5util_read_double_attr(g, "time", &time) < 0) {
    H5Eclear2(H5E_DEFAULT);
    H5Gclose(g);
    return 0;
  }
  for (i = 0; i < H5UTIL_NFIELDS; i++) {
    const h5util_field *f = &h5util_fields[i];
    if (probe_dataset(g, f->name, &items[i]) <= 0 || items[i].dims[0] != n ||
        items[i].dims[1] != (unsigned long long)f->components)
      items[i].present = 0;
  }
  H5Eclear2(H5E_DEFAULT);
  H5Gclose(g);
  if (!items[0].present || strcmp(items[0].number_type, "Float") != 0)
    return 0;

  fprintf(fp, "    <Grid Name=\"frame_%s\" GridType=\"Uniform\">\n", frame);
  fprintf(fp, "      <Time Value=\"%.17g\"/>\n", time);
  if (conn && conn->present) {
    fprintf(fp,
            "      <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"%llu\" "
            "NodesPerElement=\"1\">\n",
            n);
    fprintf(fp,
            "        <DataItem Dimensions=\"%llu\" NumberType=\"%s\" Precision=\"%d\" "
            "Format=\"HDF\">%s:%s</DataItem>\n",
            conn->dims[0], conn->number_type, conn->precision, fname, H5UTIL_CONNECTIVITY);
    fprintf(fp, "      </Topology>\n");
  } else {
    fprintf(fp,
            "      <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"%llu\" "
            "NodesPerElement=\"1\"/>\n",
            n);
  }
  fprintf(fp, "      <Geometry GeometryType=\"XY\">\n");
  xdmf_heavy(fp, "        ", &items[0], fname, frame, "position");
  fprintf(fp, "      </Geometry>\n");
  for (i = 1; i < H5UTIL_NFIELDS; i++) {
    const h5util_field *f = &h5util_fields[i];
    if (!items[i].present)
      continue;
    if (f->components == 2) {
      fprintf(fp, "      <Attribute Name=\"%s\" AttributeType=\"Vector\" Center=\"Node\">\n",
              f->name);
      xdmf_heavy(fp, "        ", &items[i], fname, frame, f->name);
      fprintf(fp, "      </Attribute>\n");
    } else if (f->components == 4) {
      fprintf(fp, "      <Attribute Name=\"%s\" AttributeType=\"Matrix\" Center=\"Node\">\n",
              f->name);
      xdmf_heavy(fp, "        ", &items[i], fname, frame, f->name);
      fprintf(fp, "      </Attribute>\n");
      for (c = 0; c < 4; c++) {
        snprintf(aname, sizeof aname, "%s_%s", f->name, stress_comp[c]);
        xdmf_scalar(fp, aname, &items[i], c, fname, frame, f->name);
      }
    } else {
      xdmf_scalar(fp, f->name, &items[i], -1, fname, frame, f->name);
    }
  }
  fprintf(fp, "    </Grid>\n");
  return 1;
}

int h5out_write_xdmf(const char *h5path, char *err, size_t errlen)
{
  h5util_quiet q;
  hid_t file;
  int unlocked = 0, rc = -1;
  long long np = 0;
  char detail[512];
  char **frames = NULL;
  xdmf_item conn;
  size_t nframes = 0, written = 0, i, len;
  char *xmf = NULL, *tmp = NULL, *fname = NULL;
  const char *base;
  FILE *fp = NULL;

  if (err && errlen)
    err[0] = '\0';
  if (!h5path || !h5path[0]) {
    set_err(err, errlen, "h5out_write_xdmf: empty path");
    return -1;
  }
  h5util_quiet_begin(&q);
  file = h5util_open_read(h5path, &unlocked, detail, sizeof detail);
  if (file < 0) {
    set_err(err, errlen, "cannot open %s for the XDMF sidecar%s%s", h5path, detail[0] ? ": " : "",
            detail);
    goto done;
  }
  if (h5util_read_llong_attr(file, "particles", &np) < 0 || np < 0) {
    H5Eclear2(H5E_DEFAULT);
    set_err(err, errlen, "%s: not a libsphsoil result (no root attribute particles)", h5path);
    goto done;
  }
  switch (h5util_list_group(file, "/frames", 0, &frames, &nframes)) {
  case 0: break;
  case 1: set_err(err, errlen, "%s: not a libsphsoil result (no group /frames)", h5path); goto done;
  case -2: set_err(err, errlen, "%s: out of memory", h5path); goto done;
  default: set_h5err(err, errlen, "cannot list group", h5path, "/frames"); goto done;
  }
  nframes = h5util_keep_frame_names(frames, nframes);
  /* Results written before the connectivity existed get none (Xdmf2 copes). */
  if (probe_dataset(file, H5UTIL_CONNECTIVITY, &conn) <= 0 || conn.rank != 1 ||
      conn.dims[0] != (unsigned long long)np || strcmp(conn.number_type, "Float") == 0)
    conn.present = 0;
  H5Eclear2(H5E_DEFAULT);

  xmf = h5out_xdmf_path(h5path);
  if (xmf && nframes == 0) {
    /* Nothing to show, and ParaView 5.11's readers crash on an empty
     * collection or domain (and on a grid of zero points): no sidecar.  One
     * left from an earlier run of the same name would describe frames this
     * file does not have, so it goes. */
    if (remove(xmf) != 0 && errno != ENOENT) {
      set_err(err, errlen, "cannot remove the stale XDMF sidecar %s: %s", xmf, strerror(errno));
      goto done;
    }
    rc = 0;
    goto done;
  }
  len = xmf ? strlen(xmf) : 0;
  tmp = xmf ? malloc(len + 5) : NULL;
  base = strrchr(h5path, '/');
  fname = xml_escape(base ? base + 1 : h5path);
  if (!xmf || !tmp || !fname) {
    set_err(err, errlen, "%s: out of memory", h5path);
    goto done;
  }
  memcpy(tmp, xmf, len);
  memcpy(tmp + len, ".tmp", 5);
  fp = fopen(tmp, "w");
  if (!fp) {
    set_err(err, errlen, "cannot write XDMF sidecar %s: %s", tmp, strerror(errno));
    goto done;
  }
  fprintf(fp,
          "<?xml version=\"1.0\" ?>\n"
          "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
          "<!-- libsphsoil result %s: particles with fields, one grid per frame.\n"
          "     velocity and displacement: 2-component vectors; stress: 4 components\n"
          "     (xx yy zz xy, Pa), and as the scalars stress_xx ... stress_xy, which\n"
          "     ParaView's \"XDMF Reader\" reads (the Xdmf3 readers skip them). -->\n"
          "<Xdmf Version=\"2.0\">\n"
          "  <Domain>\n"
          "  <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n",
          fname);
  for (i = 0; i < nframes; i++) {
    int w =
        xdmf_frame(fp, file, fname, frames[i], (unsigned long long)np, &conn, err, errlen, h5path);
    if (w < 0)
      goto done;
    written += (size_t)w;
  }
  fprintf(fp, "  </Grid>\n  </Domain>\n</Xdmf>\n");
  if (ferror(fp)) {
    set_err(err, errlen, "cannot write XDMF sidecar %s: %s", tmp, strerror(errno));
    goto done;
  }
  if (fclose(fp) != 0) {
    fp = NULL;
    set_err(err, errlen, "cannot write XDMF sidecar %s: %s", tmp, strerror(errno));
    goto done;
  }
  fp = NULL;
  if (written == 0) { /* every frame was unusable: as for no frames */
    remove(tmp);
    if (remove(xmf) != 0 && errno != ENOENT) {
      set_err(err, errlen, "cannot remove the stale XDMF sidecar %s: %s", xmf, strerror(errno));
      goto done;
    }
    rc = 0;
    goto done;
  }
  if (rename(tmp, xmf) != 0) {
    set_err(err, errlen, "cannot rename %s to %s: %s", tmp, xmf, strerror(errno));
    goto done;
  }
  rc = 0;
done:
  if (fp) {
    fclose(fp);
    remove(tmp);
  } else if (rc < 0 && tmp) {
    remove(tmp);
  }
  if (file >= 0)
    H5Fclose(file);
  H5Eclear2(H5E_DEFAULT);
  h5util_quiet_end(&q);
  h5util_free_names(frames, nframes);
  free(fname);
  free(tmp);
  free(xmf);
  return rc;
}
