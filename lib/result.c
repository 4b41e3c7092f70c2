/*
 * result.c -- reading result files (the "Results" part of sphsoil.h).
 *
 * The layout is docs/design.md section 5, written by lib/h5out.c.  The file stays
 * open for the life of the handle; the root attributes, the frame list and
 * the series names are read at open, frame and series data on demand.
 *
 * A file that another process still has open for writing is exclusively
 * locked by HDF5 1.10; h5util_open_read then retries without the lock
 * (H5Pset_file_locking, available since HDF5 1.10.7; we do not touch the
 * process-wide HDF5_USE_FILE_LOCKING variable).  Such a file says
 * stop_reason "running", and holds what the writer had flushed when it was
 * opened: the frame list and series length are those of that moment.
 *
 * Messages are kept on the handle in a buffer the handle points to, so
 * functions taking a const handle can still report what went wrong.
 * HDF5 itself is not re-entrant per file: a handle is used by one thread at
 * a time (Debian's HDF5 is built thread-safe, so distinct handles may be
 * used from distinct threads, serialised by HDF5's global lock).
 */
#include "sphsoil.h"

#include "fields.h"
#include "h5util.h"

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <hdf5.h>

#define MSG_SIZE 1024

struct sphsoil_result {
  hid_t file;
  char *path;
  char *msg; /* MSG_SIZE bytes, written through const handles */
  char *case_json;
  char *version;
  char *stop_reason;
  size_t nparticles;
  size_t nframes;
  char **frames; /* group names under /frames, in order */
  size_t nseries;
  char **series;
  char **series_units; /* per series: its "units" attribute, "" when it has none */
  char **series_descr; /* and its "description" */
  size_t series_len;   /* the shortest series (they are equal unless cut short) */
  int unlocked;        /* opened without the file lock (being written) */
  int cut_short;       /* stop_reason "running" and no writer: the run died */
};

static void set_msg(const sphsoil_result *r, const char *fmt, ...)
{
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(r->msg, MSG_SIZE, fmt, ap);
  va_end(ap);
}

static void clear_msg(const sphsoil_result *r)
{
  r->msg[0] = '\0';
}

static void put_err(char *errbuf, size_t size, const char *msg)
{
  if (errbuf && size)
    h5util_strlcpy(errbuf, msg, size);
}

void sphsoil_result_close(sphsoil_result *r)
{
  if (!r)
    return;
  if (r->file >= 0) {
    h5util_quiet q;
    h5util_quiet_begin(&q);
    H5Fclose(r->file);
    H5Eclear2(H5E_DEFAULT);
    h5util_quiet_end(&q);
  }
  h5util_free_names(r->frames, r->nframes);
  h5util_free_names(r->series_units, r->nseries);
  h5util_free_names(r->series_descr, r->nseries);
  h5util_free_names(r->series, r->nseries);
  free(r->case_json);
  free(r->version);
  free(r->stop_reason);
  free(r->path);
  free(r->msg);
  free(r);
}

/* Length of the 1-D dataset /series/name, or -1. */
static long long series_dataset_length(hid_t file, const char *name)
{
  char path[300];
  hid_t d, s;
  hsize_t dims[1];
  long long len = -1;
  snprintf(path, sizeof path, "/series/%s", name);
  d = H5Dopen2(file, path, H5P_DEFAULT);
  if (d < 0)
    return -1;
  s = H5Dget_space(d);
  if (s >= 0 && H5Sget_simple_extent_ndims(s) == 1 && H5Sget_simple_extent_dims(s, dims, NULL) >= 0)
    len = (long long)dims[0];
  if (s >= 0)
    H5Sclose(s);
  H5Dclose(d);
  return len;
}

/* A string attribute of /series/name into *out ("" when missing).  0, or
 * -2 out of memory. */
static int series_attr(hid_t file, const char *name, const char *attr, char **out)
{
  char path[300];
  hid_t d;
  int rc = -1;
  *out = NULL;
  snprintf(path, sizeof path, "/series/%s", name);
  d = H5Dopen2(file, path, H5P_DEFAULT);
  if (d >= 0) {
    rc = h5util_read_string_attr(d, attr, out);
    H5Dclose(d);
  }
  if (rc == -2)
    return -2;
  if (rc < 0) { /* results written before the series carried units */
    H5Eclear2(H5E_DEFAULT);
    *out = calloc(1, 1);
  }
  return *out ? 0 : -2;
}

/* Frame names, series names, their lengths, units and descriptions. */
static sphsoil_status load_lists(sphsoil_result *r)
{
  size_t i;
  int rc = h5util_list_group(r->file, "/frames", 0, &r->frames, &r->nframes);
  if (rc == -2)
    goto nomem;
  if (rc != 0) {
    set_msg(r, "%s: group /frames is missing or unreadable", r->path);
    return SPHSOIL_ERR_NOTFOUND;
  }
  r->nframes = h5util_keep_frame_names(r->frames, r->nframes);

  rc = h5util_list_group(r->file, "/series", 1, &r->series, &r->nseries);
  if (rc == -2)
    goto nomem;
  if (rc != 0) {
    set_msg(r, "%s: group /series is missing or unreadable", r->path);
    return SPHSOIL_ERR_NOTFOUND;
  }
  r->series_units = calloc(r->nseries ? r->nseries : 1, sizeof *r->series_units);
  r->series_descr = calloc(r->nseries ? r->nseries : 1, sizeof *r->series_descr);
  if (!r->series_units || !r->series_descr)
    goto nomem;
  for (i = 0; i < r->nseries; i++) {
    long long len = series_dataset_length(r->file, r->series[i]);
    if (len < 0) {
      set_msg(r, "%s: /series/%s is not a 1-D dataset", r->path, r->series[i]);
      return SPHSOIL_ERR_NOTFOUND;
    }
    if (i == 0 || (size_t)len < r->series_len)
      r->series_len = (size_t)len;
    if (series_attr(r->file, r->series[i], "units", &r->series_units[i]) < 0 ||
        series_attr(r->file, r->series[i], "description", &r->series_descr[i]) < 0)
      goto nomem;
  }
  return SPHSOIL_OK;
nomem:
  set_msg(r, "%s: out of memory", r->path);
  return SPHSOIL_ERR_NOMEM;
}

/* The case: an attribute, or a dataset when it was too long for one. */
static sphsoil_status load_case(sphsoil_result *r)
{
  char *case_ds = NULL;
  int rc = h5util_read_string_attr(r->file, "case_dataset", &case_ds);
  if (rc == -2)
    goto nomem;
  if (rc == 0) {
    rc = h5util_read_string_dataset(r->file, case_ds, &r->case_json);
    if (rc == -2) {
      free(case_ds);
      goto nomem;
    }
    if (rc < 0) {
      set_msg(r, "%s: the case is said to be in dataset %s, which is missing or not a string",
              r->path, case_ds);
      free(case_ds);
      return SPHSOIL_ERR_NOTFOUND;
    }
    free(case_ds);
    return SPHSOIL_OK;
  }
  rc = h5util_read_string_attr(r->file, "case", &r->case_json);
  if (rc == -2)
    goto nomem;
  if (rc < 0) {
    set_msg(r, "%s: root attribute case is missing or not a string", r->path);
    return SPHSOIL_ERR_NOTFOUND;
  }
  return SPHSOIL_OK;
nomem:
  set_msg(r, "%s: out of memory", r->path);
  return SPHSOIL_ERR_NOMEM;
}

/* Read the root metadata.  SPHSOIL_OK or a status with r->msg set. */
static sphsoil_status load(sphsoil_result *r)
{
  long long np;
  sphsoil_status st;
  int rc;

  rc = h5util_read_string_attr(r->file, "sphsoil_version", &r->version);
  if (rc == -2)
    goto nomem;
  if (rc < 0) {
    set_msg(r, "%s is not a libsphsoil result: no root attribute sphsoil_version", r->path);
    return SPHSOIL_ERR_NOTFOUND;
  }
  if (h5util_read_llong_attr(r->file, "particles", &np) < 0 || np < 0) {
    set_msg(r, "%s: root attribute particles is missing or not a count", r->path);
    return SPHSOIL_ERR_NOTFOUND;
  }
  r->nparticles = (size_t)np;

  rc = h5util_read_string_attr(r->file, "stop_reason", &r->stop_reason);
  if (rc == -2)
    goto nomem;
  if (rc < 0) {
    set_msg(r, "%s: root attribute stop_reason is missing", r->path);
    return SPHSOIL_ERR_NOTFOUND;
  }
  if ((st = load_case(r)) != SPHSOIL_OK)
    return st;
  return load_lists(r);
nomem:
  set_msg(r, "%s: out of memory", r->path);
  return SPHSOIL_ERR_NOMEM;
}

sphsoil_status sphsoil_result_open(const char *path, sphsoil_result **out, char *errbuf,
                                   size_t errbuf_size)
{
  sphsoil_result *r;
  sphsoil_status st;
  h5util_quiet q;
  char detail[512];
  FILE *fp;
  htri_t is_h5;

  if (errbuf && errbuf_size)
    errbuf[0] = '\0';
  if (!out) {
    put_err(errbuf, errbuf_size, "sphsoil_result_open: out is NULL");
    return SPHSOIL_ERR_ARG;
  }
  *out = NULL;
  if (!path || !path[0]) {
    put_err(errbuf, errbuf_size, "sphsoil_result_open: empty path");
    return SPHSOIL_ERR_ARG;
  }
  r = calloc(1, sizeof *r);
  if (r) {
    r->file = H5I_INVALID_HID;
    r->msg = calloc(1, MSG_SIZE);
    r->path = malloc(strlen(path) + 1);
    if (r->path)
      memcpy(r->path, path, strlen(path) + 1);
  }
  if (!r || !r->msg || !r->path) {
    sphsoil_result_close(r);
    put_err(errbuf, errbuf_size, "sphsoil_result_open: out of memory");
    return SPHSOIL_ERR_NOMEM;
  }

  /* Plain I/O errors first, in the words of errno. */
  fp = fopen(path, "rb");
  if (!fp) {
    set_msg(r, "cannot open result %s: %s", path, strerror(errno));
    put_err(errbuf, errbuf_size, r->msg);
    sphsoil_result_close(r);
    return SPHSOIL_ERR_IO;
  }
  fclose(fp);

  h5util_quiet_begin(&q);
  is_h5 = H5Fis_hdf5(path);
  if (is_h5 <= 0) {
    H5Eclear2(H5E_DEFAULT);
    h5util_quiet_end(&q);
    set_msg(r, "cannot open result %s: not an HDF5 file", path);
    put_err(errbuf, errbuf_size, r->msg);
    sphsoil_result_close(r);
    return SPHSOIL_ERR_IO;
  }
  r->file = h5util_open_read(path, &r->unlocked, detail, sizeof detail);
  if (r->file < 0) {
    h5util_quiet_end(&q);
    if (strstr(detail, "truncated file")) {
      /* shorter than its own metadata says: cut off by a crash, a full
       * disk or an incomplete copy */
      set_msg(r, "result %s is cut short (%s): the run that wrote it died or the disk was full",
              path, detail);
      put_err(errbuf, errbuf_size, r->msg);
      sphsoil_result_close(r);
      return SPHSOIL_ERR_CUT_SHORT;
    }
    set_msg(r, "cannot open result %s%s%s", path, detail[0] ? ": " : "", detail);
    put_err(errbuf, errbuf_size, r->msg);
    sphsoil_result_close(r);
    return SPHSOIL_ERR_HDF5;
  }
  st = load(r);
  if (st == SPHSOIL_OK && strcmp(r->stop_reason, "running") == 0 && !r->unlocked) {
    /* "running" until the writer closes the file.  A writer in another
     * process holds HDF5's file lock (unlocked = 1); one in this process
     * shares the file, opened for writing.  With neither, the writer
     * ended without closing it. */
    unsigned intent = 0;
    if (H5Fget_intent(r->file, &intent) < 0 || !(intent & H5F_ACC_RDWR))
      r->cut_short = 1;
  }
  H5Eclear2(H5E_DEFAULT);
  h5util_quiet_end(&q);
  if (st != SPHSOIL_OK) {
    put_err(errbuf, errbuf_size, r->msg);
    sphsoil_result_close(r);
    return st;
  }
  *out = r;
  if (r->cut_short) {
    set_msg(r,
            "result %s is cut short: the run that wrote it ended without closing it (killed, "
            "crashed or out of disk space); its %zu frames and %zu series rows up to then are "
            "readable, a checkpoint may continue it (sphsoil resume)",
            path, r->nframes, r->series_len);
    put_err(errbuf, errbuf_size, r->msg);
    return SPHSOIL_ERR_CUT_SHORT;
  }
  return SPHSOIL_OK;
}

const char *sphsoil_result_errmsg(const sphsoil_result *r)
{
  return r ? r->msg : "no result handle";
}

const char *sphsoil_result_case_json(const sphsoil_result *r)
{
  return r ? r->case_json : "";
}

const char *sphsoil_result_version(const sphsoil_result *r)
{
  return r ? r->version : "";
}

const char *sphsoil_result_stop_reason(const sphsoil_result *r)
{
  return r ? r->stop_reason : "";
}

int sphsoil_result_cut_short(const sphsoil_result *r)
{
  return r ? r->cut_short : 0;
}

size_t sphsoil_result_particle_count(const sphsoil_result *r)
{
  return r ? r->nparticles : 0;
}

size_t sphsoil_result_frame_count(const sphsoil_result *r)
{
  return r ? r->nframes : 0;
}

sphsoil_status sphsoil_result_frame_time(const sphsoil_result *r, size_t frame, double *time,
                                         long *step)
{
  char path[64];
  h5util_quiet q;
  hid_t g;
  double t = 0.0;
  long long s = 0;
  sphsoil_status st = SPHSOIL_OK;
  if (!r)
    return SPHSOIL_ERR_ARG;
  clear_msg(r);
  if (frame >= r->nframes) {
    set_msg(r, "%s: frame %zu out of range (the file has %zu frames)", r->path, frame, r->nframes);
    return SPHSOIL_ERR_RANGE;
  }
  snprintf(path, sizeof path, "/frames/%s", r->frames[frame]);
  h5util_quiet_begin(&q);
  g = H5Gopen2(r->file, path, H5P_DEFAULT);
  if (g < 0) {
    char detail[512];
    h5util_error_detail(detail, sizeof detail);
    set_msg(r, "%s: cannot open group %s%s%s", r->path, path, detail[0] ? ": " : "", detail);
    st = SPHSOIL_ERR_HDF5;
  } else {
    if (h5util_read_double_attr(g, "time", &t) < 0) {
      set_msg(r, "%s: %s has no numeric attribute time", r->path, path);
      st = SPHSOIL_ERR_NOTFOUND;
    } else if (h5util_read_llong_attr(g, "step", &s) < 0) {
      set_msg(r, "%s: %s has no numeric attribute step", r->path, path);
      st = SPHSOIL_ERR_NOTFOUND;
    }
    H5Gclose(g);
  }
  H5Eclear2(H5E_DEFAULT);
  h5util_quiet_end(&q);
  if (st == SPHSOIL_OK) {
    if (time)
      *time = t;
    if (step)
      *step = (long)s;
  }
  return st;
}

/* Read dataset path, which must hold exactly nvalues numbers (after
 * selecting the first `first` rows of a 1-D dataset when first > 0), into
 * out as double.  HDF5 converts int32 and float32 on the way. */
static sphsoil_status read_doubles(const sphsoil_result *r, const char *path, int rank,
                                   const hsize_t *dims, hsize_t first, double *out)
{
  hid_t d, fs = H5I_INVALID_HID, ms = H5I_INVALID_HID, t = H5I_INVALID_HID;
  hsize_t fdims[2] = {0, 0};
  sphsoil_status st = SPHSOIL_ERR_HDF5;
  int frank = 0;
  H5T_class_t cls;
  char detail[512];

  if (!h5util_exists(r->file, path)) {
    set_msg(r, "%s: dataset %s is missing", r->path, path);
    return SPHSOIL_ERR_NOTFOUND;
  }
  d = H5Dopen2(r->file, path, H5P_DEFAULT);
  if (d < 0)
    goto hdf5_error;
  fs = H5Dget_space(d);
  t = H5Dget_type(d);
  if (fs < 0 || t < 0)
    goto hdf5_error;
  cls = H5Tget_class(t);
  if (cls != H5T_FLOAT && cls != H5T_INTEGER) {
    set_msg(r, "%s: dataset %s does not hold numbers", r->path, path);
    st = SPHSOIL_ERR_NOTFOUND;
    goto done;
  }
  frank = H5Sget_simple_extent_ndims(fs);
  if (frank < 1 || frank > 2 || H5Sget_simple_extent_dims(fs, fdims, NULL) < 0)
    goto shape_error;
  if (frank == 1)
    fdims[1] = 1;
  if (first > 0) {
    hsize_t start[1] = {0}, count[1];
    count[0] = first;
    if (frank != 1 || fdims[0] < first)
      goto shape_error;
    if (H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, NULL, count, NULL) < 0)
      goto hdf5_error;
    ms = H5Screate_simple(1, count, NULL);
  } else {
    /* N x 1 and N are the same thing to the caller. */
    if (fdims[0] != dims[0] || fdims[1] != (rank == 2 ? dims[1] : 1))
      goto shape_error;
    ms = H5Screate_simple(frank, fdims, NULL);
  }
  if (ms < 0)
    goto hdf5_error;
  if (H5Dread(d, H5T_NATIVE_DOUBLE, ms, fs, H5P_DEFAULT, out) < 0)
    goto hdf5_error;
  st = SPHSOIL_OK;
  goto done;

shape_error : {
  char have[64], want[64];
  if (frank == 1)
    snprintf(have, sizeof have, "%llu values", (unsigned long long)fdims[0]);
  else if (frank == 2)
    snprintf(have, sizeof have, "%llu x %llu values", (unsigned long long)fdims[0],
             (unsigned long long)fdims[1]);
  else
    snprintf(have, sizeof have, "rank %d", frank);
  if (rank == 2)
    snprintf(want, sizeof want, "%llu x %llu", (unsigned long long)dims[0],
             (unsigned long long)dims[1]);
  else
    snprintf(want, sizeof want, "%llu", (unsigned long long)(first ? first : dims[0]));
  set_msg(r, "%s: dataset %s holds %s, expected %s", r->path, path, have, want);
}
  st = SPHSOIL_ERR_HDF5;
  goto done;
hdf5_error:
  h5util_error_detail(detail, sizeof detail);
  set_msg(r, "%s: cannot read dataset %s%s%s", r->path, path, detail[0] ? ": " : "", detail);
  st = SPHSOIL_ERR_HDF5;
done:
  if (ms >= 0)
    H5Sclose(ms);
  if (t >= 0)
    H5Tclose(t);
  if (fs >= 0)
    H5Sclose(fs);
  if (d >= 0)
    H5Dclose(d);
  return st;
}

sphsoil_status sphsoil_result_read_field(const sphsoil_result *r, size_t frame, const char *name,
                                         double *out, size_t n_values)
{
  char path[96];
  h5util_quiet q;
  hsize_t dims[2];
  sphsoil_status st;
  const field_def *f;
  size_t need;
  if (!r)
    return SPHSOIL_ERR_ARG;
  clear_msg(r);
  if (!name || !out) {
    set_msg(r, "sphsoil_result_read_field: %s is NULL", name ? "out" : "name");
    return SPHSOIL_ERR_ARG;
  }
  f = field_find(name);
  if (!f || !(f->flags & FIELD_STORED)) {
    char list[512];
    field_list(FIELD_STORED, list, sizeof list);
    set_msg(r, "%s: no frame field \"%s\" (fields: %s)", r->path, name, list);
    return SPHSOIL_ERR_NOTFOUND;
  }
  if (frame >= r->nframes) {
    set_msg(r, "%s: frame %zu out of range (the file has %zu frames)", r->path, frame, r->nframes);
    return SPHSOIL_ERR_RANGE;
  }
  need = r->nparticles * (size_t)f->components;
  if (n_values < need) {
    set_msg(r,
            "%s: field %s of frame %zu needs %zu values (%zu particles x %d), the buffer "
            "holds %zu",
            r->path, name, frame, need, r->nparticles, f->components, n_values);
    return SPHSOIL_ERR_RANGE;
  }
  if (need == 0)
    return SPHSOIL_OK;
  snprintf(path, sizeof path, "/frames/%s/%s", r->frames[frame], name);
  dims[0] = r->nparticles;
  dims[1] = (hsize_t)f->components;
  h5util_quiet_begin(&q);
  st = read_doubles(r, path, f->components > 1 ? 2 : 1, dims, 0, out);
  H5Eclear2(H5E_DEFAULT);
  h5util_quiet_end(&q);
  return st;
}

size_t sphsoil_result_series_count(const sphsoil_result *r)
{
  return r ? r->nseries : 0;
}

const char *sphsoil_result_series_name(const sphsoil_result *r, size_t i)
{
  if (!r || i >= r->nseries)
    return NULL;
  return r->series[i];
}

const char *sphsoil_result_series_units(const sphsoil_result *r, size_t i)
{
  if (!r || i >= r->nseries)
    return NULL;
  return r->series_units[i];
}

const char *sphsoil_result_series_description(const sphsoil_result *r, size_t i)
{
  if (!r || i >= r->nseries)
    return NULL;
  return r->series_descr[i];
}

size_t sphsoil_result_series_length(const sphsoil_result *r)
{
  return r ? r->series_len : 0;
}

sphsoil_status sphsoil_result_read_series(const sphsoil_result *r, const char *name, double *out,
                                          size_t n_values)
{
  char path[300];
  h5util_quiet q;
  hsize_t dims[1];
  sphsoil_status st;
  size_t i;
  if (!r)
    return SPHSOIL_ERR_ARG;
  clear_msg(r);
  if (!name || (!out && r->series_len > 0)) {
    set_msg(r, "sphsoil_result_read_series: %s is NULL", name ? "out" : "name");
    return SPHSOIL_ERR_ARG;
  }
  for (i = 0; i < r->nseries; i++)
    if (strcmp(r->series[i], name) == 0)
      break;
  if (i == r->nseries) {
    set_msg(r, "%s: no series \"%s\"", r->path, name);
    return SPHSOIL_ERR_NOTFOUND;
  }
  if (n_values < r->series_len) {
    set_msg(r, "%s: series %s has %zu values, the buffer holds %zu", r->path, name, r->series_len,
            n_values);
    return SPHSOIL_ERR_RANGE;
  }
  if (r->series_len == 0)
    return SPHSOIL_OK;
  snprintf(path, sizeof path, "/series/%s", name);
  dims[0] = r->series_len;
  h5util_quiet_begin(&q);
  st = read_doubles(r, path, 1, dims, dims[0], out);
  H5Eclear2(H5E_DEFAULT);
  h5util_quiet_end(&q);
  return st;
}
