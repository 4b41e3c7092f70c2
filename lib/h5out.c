/*
 * h5out.c -- streaming HDF5 result writer (docs/design.md section 5); the layout is
 * described in h5out.h; h5out_close writes the XDMF sidecar (xdmf.c).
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

#include "fields.h"
#include "h5util.h"
#include "xdmf.h"

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <fcntl.h>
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

/* Series dataset i, with its units and description attributes when
 * given. */
static int create_series(h5out *h, hid_t grp, size_t i, const char *const *units,
                         const char *const *descriptions, char *err, size_t errlen)
{
  hsize_t dims[1] = {0}, maxdims[1] = {H5S_UNLIMITED}, chunk[1] = {SERIES_CHUNK};
  hid_t space = H5Screate_simple(1, dims, maxdims);
  hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  int rc = -1;
  if (space >= 0 && dcpl >= 0 && H5Pset_chunk(dcpl, 1, chunk) >= 0) {
    h->dsets[i] =
        H5Dcreate2(grp, h->names[i], H5T_IEEE_F64LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    if (h->dsets[i] >= 0 &&
        (!units || !units[i] || h5util_write_string_attr(h->dsets[i], "units", units[i]) >= 0) &&
        (!descriptions || !descriptions[i] ||
         h5util_write_string_attr(h->dsets[i], "description", descriptions[i]) >= 0))
      rc = 0;
  }
  if (rc < 0) {
    char obj[300];
    snprintf(obj, sizeof obj, "/series/%s", h->names[i]);
    h5util_set_h5err(err, errlen, "cannot create dataset", h->path, obj);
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
    h5util_set_h5err(err, errlen, "cannot write root attribute", h->path, what);
    return -1;
  }
  if (strlen(case_json) <= CASE_ATTR_MAX) {
    if (h5util_write_string_attr(h->file, "case", case_json) < 0) {
      h5util_set_h5err(err, errlen, "cannot write root attribute", h->path, "case");
      return -1;
    }
  } else {
    if (write_string_dataset(h->file, "/case_json", case_json) < 0) {
      h5util_set_h5err(err, errlen, "cannot write dataset", h->path, "/case_json");
      return -1;
    }
    if (h5util_write_string_attr(h->file, "case",
                                 "(too long for an attribute: see dataset /case_json)") < 0 ||
        h5util_write_string_attr(h->file, "case_dataset", "/case_json") < 0) {
      h5util_set_h5err(err, errlen, "cannot write root attribute", h->path, "case");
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

/* Names must be valid HDF5 link names and distinct.  0 or -1. */
static int check_series_names(const char *path, size_t nseries, const char *const *names, char *err,
                              size_t errlen)
{
  if (nseries > 0 && !names) {
    h5util_set_err(err, errlen, "%s: series names missing", path);
    return -1;
  }
  for (size_t i = 0; i < nseries; i++) {
    if (!valid_series_name(names[i])) {
      h5util_set_err(err, errlen,
                     "%s: invalid series name \"%s\" (series %zu): names are 1 to 255 "
                     "characters without '/'",
                     path, names[i] ? names[i] : "(null)", i);
      return -1;
    }
    for (size_t j = 0; j < i; j++)
      if (strcmp(names[i], names[j]) == 0) {
        h5util_set_err(err, errlen, "%s: series name \"%s\" given twice", path, names[i]);
        return -1;
      }
  }
  return 0;
}

/* The handle with its buffers and copies of the names, no file yet. */
static h5out *new_writer(const char *path, size_t nparticles, size_t nseries,
                         const char *const *names, int float32_frames)
{
  h5out *h = calloc(1, sizeof *h);
  if (!h)
    return NULL;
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
    return NULL;
  }
  for (size_t i = 0; i < nseries; i++)
    h->dsets[i] = H5I_INVALID_HID;
  for (size_t i = 0; i < nseries; i++)
    if (!(h->names[i] = dup_str(names[i]))) {
      destroy(h);
      return NULL;
    }
  return h;
}

/* /series with its datasets, in the order given. */
static int create_series_group(h5out *h, const char *const *units, const char *const *descriptions,
                               char *err, size_t errlen)
{
  /* Track creation order so that readers list the series in the order the
   * solver gave them (time, step, dt, ...), not alphabetically. */
  hid_t gcpl = H5Pcreate(H5P_GROUP_CREATE), grp;
  int rc = 0;
  if (gcpl >= 0)
    H5Pset_link_creation_order(gcpl, H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED);
  grp = H5Gcreate2(h->file, "/series", H5P_DEFAULT, gcpl >= 0 ? gcpl : H5P_DEFAULT, H5P_DEFAULT);
  if (gcpl >= 0)
    H5Pclose(gcpl);
  if (grp < 0) {
    h5util_set_h5err(err, errlen, "cannot create group", h->path, "/series");
    return -1;
  }
  for (size_t i = 0; i < h->nseries && rc == 0; i++)
    rc = create_series(h, grp, i, units, descriptions, err, errlen);
  H5Gclose(grp);
  return rc;
}

/* The file and everything it has before the first record.  0 or -1;
 * *created says whether the file exists (to be removed on failure). */
static int create_file(h5out *h, const char *version, const char *case_json,
                       const char *const *units, const char *const *descriptions, int *created,
                       char *err, size_t errlen)
{
  /* The default file access properties (weak close degree), so that the
   * same process can open the result read-only while it is being written
   * (HDF5 shares the open file; differing close degrees would refuse). */
  h->file = H5Fcreate(h->path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (h->file < 0) {
    char detail[512];
    h5util_error_detail(detail, sizeof detail);
    /* errno from the failed open(2) names the usual causes plainly. */
    h5util_set_err(err, errlen, "cannot create result file %s%s%s", h->path, detail[0] ? ": " : "",
                   detail);
    return -1;
  }
  *created = 1;
  if (write_root(h, version ? version : "", case_json ? case_json : "{}", err, errlen) < 0 ||
      create_series_group(h, units, descriptions, err, errlen) < 0)
    return -1;
  h->frames = H5Gcreate2(h->file, "/frames", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (h->frames < 0) {
    h5util_set_h5err(err, errlen, "cannot create group", h->path, "/frames");
    return -1;
  }
  if (write_connectivity(h) < 0) {
    h5util_set_h5err(err, errlen, "cannot write dataset", h->path, H5UTIL_CONNECTIVITY);
    return -1;
  }
  if (H5Fflush(h->file, H5F_SCOPE_GLOBAL) < 0) {
    h5util_set_h5err(err, errlen, "cannot flush", h->path, NULL);
    return -1;
  }
  return 0;
}

int h5out_open(h5out **out, const char *path, const char *version, const char *case_json,
               size_t nparticles, size_t nseries, const char *const *series_names,
               const char *const *series_units, const char *const *series_descriptions,
               int float32_frames, char *err, size_t errlen)
{
  h5out *h;
  h5util_quiet q;
  int created = 0;

  if (err && errlen)
    err[0] = '\0';
  if (!out) {
    h5util_set_err(err, errlen, "h5out_open: out is NULL");
    return -1;
  }
  *out = NULL;
  if (!path || !path[0]) {
    h5util_set_err(err, errlen, "h5out_open: empty output path");
    return -1;
  }
  if (check_series_names(path, nseries, series_names, err, errlen) < 0)
    return -1;
  h = new_writer(path, nparticles, nseries, series_names, float32_frames);
  if (!h) {
    h5util_set_err(err, errlen, "%s: out of memory", path);
    return -1;
  }
  h5util_quiet_begin(&q);
  if (create_file(h, version, case_json, series_units, series_descriptions, &created, err, errlen) <
      0) {
    destroy(h);
    H5Eclear2(H5E_DEFAULT);
    h5util_quiet_end(&q);
    /* Leave no half-written result behind for someone to open later. */
    if (created)
      unlink(path);
    return -1;
  }
  h5util_quiet_end(&q);
  {
    /* The sidecar of an earlier run of this name describes frames that the
     * truncated file no longer has. */
    char *xmf = xdmf_path(path);
    if (xmf)
      remove(xmf);
    free(xmf);
  }
  *out = h;
  return 0;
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
      h5util_set_h5err(err, errlen, "cannot append to dataset", h->path, obj);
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
    h5util_set_err(err, errlen, "h5out_append_series: no writer");
    return -1;
  }
  if (h->nseries == 0)
    return 0;
  if (!row) {
    h5util_set_err(err, errlen, "%s: h5out_append_series: row is NULL", h->path);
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
static int write_field(h5out *h, hid_t grp, const field_def *f, const double *data)
{
  hsize_t dims[2];
  int rank = f->components > 1 ? 2 : 1;
  hid_t space, dcpl, d, ftype;
  int rc = -1;
  dims[0] = (hsize_t)h->n;
  dims[1] = (hsize_t)f->components;
  if (f->flags & FIELD_INT32)
    ftype = H5T_STD_I32LE; /* whole numbers: HDF5's conversion is exact */
  else
    ftype = h->float32 ? H5T_IEEE_F32LE : H5T_IEEE_F64LE;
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
    if ((h->n == 0 || H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) >= 0) &&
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

/* The frame group's attributes and one dataset per stored field.  0, or
 * -1 with the message in err. */
static int write_frame_group(h5out *h, hid_t grp, const char *gname, const h5out_frame *f,
                             char *err, size_t errlen)
{
  char obj[300];
  long long step = (long long)f->step;
  int stage = f->stage;
  const double *v = f->values;
  if (write_scalar_attr(grp, "time", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &f->time) < 0 ||
      write_scalar_attr(grp, "step", H5T_STD_I64LE, H5T_NATIVE_LLONG, &step) < 0 ||
      write_scalar_attr(grp, "stage", H5T_STD_I32LE, H5T_NATIVE_INT, &stage) < 0) {
    snprintf(obj, sizeof obj, "/frames/%s", gname);
    h5util_set_h5err(err, errlen, "cannot write attributes of", h->path, obj);
    return -1;
  }
  for (size_t i = 0; i < field_count; i++) {
    const field_def *fd = &field_table[i];
    if (!(fd->flags & FIELD_STORED))
      continue;
    if (write_field(h, grp, fd, v) < 0) {
      snprintf(obj, sizeof obj, "/frames/%s/%s", gname, fd->name);
      h5util_set_h5err(err, errlen, "cannot write dataset", h->path, obj);
      return -1;
    }
    v += h->n * (size_t)fd->components;
  }
  return 0;
}

int h5out_write_frame(h5out *h, const h5out_frame *f, char *err, size_t errlen)
{
  char gname[32], obj[64];
  h5util_quiet q;
  hid_t grp;
  int rc = -1;

  if (!h || !f) {
    h5util_set_err(err, errlen, "h5out_write_frame: %s is NULL", h ? "frame" : "writer");
    return -1;
  }
  if (f->n != h->n) {
    h5util_set_err(err, errlen, "%s: frame %zu has %zu particles, the file was opened for %zu",
                   h->path, h->nframes, f->n, h->n);
    return -1;
  }
  if (!f->values && h->n > 0) {
    h5util_set_err(err, errlen, "%s: frame %zu: the field values are NULL", h->path, h->nframes);
    return -1;
  }
  if (h->nframes >= MAX_FRAMES) {
    h5util_set_err(err, errlen, "%s: too many frames (at most %d)", h->path, MAX_FRAMES);
    return -1;
  }
  snprintf(gname, sizeof gname, "%06zu", h->nframes);
  h5util_quiet_begin(&q);
  grp = H5Gcreate2(h->frames, gname, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (grp < 0) {
    snprintf(obj, sizeof obj, "/frames/%s", gname);
    h5util_set_h5err(err, errlen, "cannot create group", h->path, obj);
    goto done;
  }
  if (write_frame_group(h, grp, gname, f, err, errlen) < 0) {
    H5Gclose(grp);
    goto done;
  }
  if (H5Gclose(grp) < 0) {
    snprintf(obj, sizeof obj, "/frames/%s", gname);
    h5util_set_h5err(err, errlen, "cannot close group", h->path, obj);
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
    h5util_set_err(err, errlen, "h5out_flush: no writer");
    return -1;
  }
  h5util_quiet_begin(&q);
  rc = flush_series(h, err, errlen);
  if (rc == 0 && H5Fflush(h->file, H5F_SCOPE_GLOBAL) < 0) {
    h5util_set_h5err(err, errlen, "cannot flush", h->path, NULL);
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
    h5util_set_h5err(err, errlen, "cannot write root attribute", h->path, name);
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
    h5util_set_h5err(err, errlen, "cannot write root attribute", h->path, "stop_reason");
    rc = -1;
  }
  for (i = 0; i < h->nseries; i++) {
    if (H5Dclose(h->dsets[i]) < 0 && rc == 0) {
      char obj[300];
      snprintf(obj, sizeof obj, "/series/%s", h->names[i]);
      h5util_set_h5err(err, errlen, "cannot close dataset", h->path, obj);
      rc = -1;
    }
    h->dsets[i] = H5I_INVALID_HID;
  }
  if (H5Gclose(h->frames) < 0 && rc == 0) {
    h5util_set_h5err(err, errlen, "cannot close group", h->path, "/frames");
    rc = -1;
  }
  h->frames = H5I_INVALID_HID;
  if (H5Fclose(h->file) < 0 && rc == 0) {
    h5util_set_h5err(err, errlen, "cannot close file", h->path, NULL);
    rc = -1;
  }
  h->file = H5I_INVALID_HID;
  h5util_quiet_end(&q);
  path = h->path;
  h->path = NULL;
  destroy(h);
  if (rc == 0)
    rc = xdmf_write(path, err, errlen);
  free(path);
  return rc;
}

/* ---- checkpoints and resume (lib/checkpoint.c, docs/restart.md) ---- */

size_t h5out_frame_count(const h5out *h)
{
  return h ? h->nframes : 0;
}

const char *h5out_path(const h5out *h)
{
  return h ? h->path : "";
}

int h5out_sync(h5out *h, char *err, size_t errlen)
{
  void *handle = NULL;
  h5util_quiet q;
  int rc;
  if (h5out_flush(h, err, errlen) < 0)
    return -1;
  h5util_quiet_begin(&q);
  rc = H5Fget_vfd_handle(h->file, H5P_DEFAULT, &handle) < 0 || !handle ? -1 : 0;
  H5Eclear2(H5E_DEFAULT);
  h5util_quiet_end(&q);
  /* the sec2 driver's handle is the file descriptor */
  if (rc == 0 && fsync(*(int *)handle) != 0) {
    h5util_set_err(err, errlen, "cannot write result file %s: %s", h->path, strerror(errno));
    return -1;
  }
  return 0;
}

int h5out_copy_frames(h5out *h, const char *from, size_t nframes, long max_step, char *err,
                      size_t errlen)
{
  h5util_quiet q;
  char detail[512], gname[32];
  int unlocked = 0, rc = 0;
  hid_t src, sframes = H5I_INVALID_HID;
  if (nframes == 0)
    return 0;
  h5util_quiet_begin(&q);
  src = h5util_open_read(from, &unlocked, detail, sizeof detail);
  if (src < 0) {
    h5util_set_err(err, errlen, "cannot read the result file %s to continue it: %s", from, detail);
    h5util_quiet_end(&q);
    return -1;
  }
  sframes = H5Gopen2(src, "/frames", H5P_DEFAULT);
  if (sframes < 0) {
    h5util_set_err(err, errlen, "%s: no group /frames: it is not a result file", from);
    rc = -1;
  }
  for (size_t i = 0; i < nframes && rc == 0; i++) {
    long long step = 0;
    hid_t g;
    snprintf(gname, sizeof gname, "%06zu", i);
    if (!h5util_exists(sframes, gname)) {
      h5util_set_err(err, errlen,
                     "%s has %zu frames, the checkpoint was taken after frame %zu: the file is "
                     "not the one the checkpoint belongs to",
                     from, i, nframes);
      rc = -1;
      break;
    }
    g = H5Gopen2(sframes, gname, H5P_DEFAULT);
    if (g < 0 || h5util_read_llong_attr(g, "step", &step) < 0 || step > max_step) {
      if (g >= 0)
        H5Gclose(g);
      h5util_set_err(err, errlen,
                     "%s: frame %s is damaged or later than the checkpoint (step %ld): the file "
                     "is not the one the checkpoint belongs to",
                     from, gname, max_step);
      rc = -1;
      break;
    }
    H5Gclose(g);
    if (H5Ocopy(sframes, gname, h->frames, gname, H5P_DEFAULT, H5P_DEFAULT) < 0) {
      char obj[64];
      snprintf(obj, sizeof obj, "/frames/%s", gname);
      h5util_set_h5err(err, errlen, "cannot copy frame to", h->path, obj);
      rc = -1;
      break;
    }
    h->nframes++;
  }
  if (sframes >= 0)
    H5Gclose(sframes);
  H5Fclose(src);
  H5Eclear2(H5E_DEFAULT);
  h5util_quiet_end(&q);
  return rc;
}

/* fsync the directory holding path, so that a rename in it is durable. */
int h5out_sync_dir(const char *path)
{
  const char *slash = strrchr(path, '/');
  char dir[4096];
  if (!slash)
    snprintf(dir, sizeof dir, ".");
  else if (slash == path)
    snprintf(dir, sizeof dir, "/");
  else
    snprintf(dir, sizeof dir, "%.*s", (int)(slash - path), path);
  const int fd = open(dir, O_RDONLY);
  if (fd < 0)
    return -1;
  const int rc = fsync(fd);
  close(fd);
  return rc;
}

int h5out_rename(h5out *h, const char *path, char *err, size_t errlen)
{
  char *p = dup_str(path);
  if (!p) {
    h5util_set_err(err, errlen, "%s: out of memory", path);
    return -1;
  }
  if (h5out_sync(h, err, errlen) < 0) {
    free(p);
    return -1;
  }
  if (rename(h->path, path) != 0) {
    h5util_set_err(err, errlen, "cannot rename %s to %s: %s", h->path, path, strerror(errno));
    free(p);
    return -1;
  }
  h5out_sync_dir(path);
  free(h->path);
  h->path = p;
  {
    char *xmf = xdmf_path(path);
    if (xmf)
      remove(xmf);
    free(xmf);
  }
  return 0;
}
