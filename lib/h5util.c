/*
 * h5util.c -- HDF5 helpers shared by the result writer and reader; see
 * h5util.h for why HDF5's error printing is switched off per call.
 */
#include "h5util.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void h5util_set_err(char *err, size_t errlen, const char *fmt, ...)
{
  va_list ap;
  if (!err || errlen == 0)
    return;
  va_start(ap, fmt);
  vsnprintf(err, errlen, fmt, ap);
  va_end(ap);
}

void h5util_set_h5err(char *err, size_t errlen, const char *what, const char *path,
                      const char *object)
{
  char detail[512];
  h5util_error_detail(detail, sizeof detail);
  h5util_set_err(err, errlen, "%s: %s%s%s%s%s", path, what, object ? " " : "", object ? object : "",
                 detail[0] ? ": " : "", detail);
}

void h5util_strlcpy(char *dst, const char *src, size_t len)
{
  size_t n;
  if (!dst || len == 0)
    return;
  if (!src)
    src = "";
  n = strlen(src);
  if (n >= len)
    n = len - 1;
  memcpy(dst, src, n);
  dst[n] = '\0';
}

typedef struct walk_data {
  char *buf;
  size_t len;
  int found;
} walk_data;

/* Keep the innermost description; for errno failures only the system's
 * words ("Permission denied"), which is what a user can act on. */
static herr_t walk_cb(unsigned n, const H5E_error2_t *e, void *client)
{
  walk_data *w = client;
  (void)n;
  if (!w->found && e && e->desc && e->desc[0]) {
    const char *m = strstr(e->desc, "error message = '");
    if (m) {
      const char *end;
      m += strlen("error message = '");
      end = strchr(m, '\'');
      if (end && (size_t)(end - m) < w->len) {
        memcpy(w->buf, m, (size_t)(end - m));
        w->buf[end - m] = '\0';
        w->found = 1;
        return 0;
      }
    }
    h5util_strlcpy(w->buf, e->desc, w->len);
    w->found = 1;
  }
  return 0;
}

static void walk_stack(hid_t estack, char *buf, size_t len)
{
  walk_data w;
  w.buf = buf;
  w.len = len;
  w.found = 0;
  buf[0] = '\0';
  H5Ewalk2(estack, H5E_WALK_UPWARD, walk_cb, &w);
}

/* Installed as the automatic error handler: called by HDF5 when an API
 * call fails, with the stack still intact. */
static herr_t capture(hid_t estack, void *client)
{
  h5util_quiet *q = client;
  if (q && !q->detail[0])
    walk_stack(estack, q->detail, sizeof q->detail);
  return 0;
}

void h5util_quiet_begin(h5util_quiet *q)
{
  q->func = NULL;
  q->data = NULL;
  q->detail[0] = '\0';
  if (H5Eget_auto2(H5E_DEFAULT, &q->func, &q->data) < 0) {
    q->func = NULL;
    q->data = NULL;
  }
  H5Eset_auto2(H5E_DEFAULT, capture, q);
}

void h5util_quiet_end(const h5util_quiet *q)
{
  H5Eset_auto2(H5E_DEFAULT, q->func, q->data);
}

void h5util_error_detail(char *buf, size_t len)
{
  H5E_auto2_t func = NULL;
  void *data = NULL;
  if (!buf || len == 0)
    return;
  buf[0] = '\0';
  if (H5Eget_auto2(H5E_DEFAULT, &func, &data) >= 0 && func == capture && data) {
    h5util_quiet *q = data;
    h5util_strlcpy(buf, q->detail, len);
    q->detail[0] = '\0';
  }
  if (!buf[0])
    walk_stack(H5E_DEFAULT, buf, len);
  H5Eclear2(H5E_DEFAULT);
}

hid_t h5util_open_read(const char *path, int *unlocked, char *detail, size_t len)
{
  hid_t f, fapl;
  if (unlocked)
    *unlocked = 0;
  if (detail && len)
    detail[0] = '\0';
  f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f >= 0)
    return f;
  h5util_error_detail(detail, len);
  /* Locked by a writer?  Read what it has flushed, without the lock. */
  fapl = H5Pcreate(H5P_FILE_ACCESS);
  if (fapl < 0)
    return H5I_INVALID_HID;
  if (H5Pset_file_locking(fapl, 0, 1) >= 0) {
    f = H5Fopen(path, H5F_ACC_RDONLY, fapl);
    if (f >= 0) {
      if (unlocked)
        *unlocked = 1;
      if (detail && len)
        detail[0] = '\0';
    }
  }
  H5Pclose(fapl);
  {
    char scratch[8];
    h5util_error_detail(scratch, sizeof scratch); /* forget the retry's failure */
  }
  return f;
}

int h5util_exists(hid_t loc, const char *name)
{
  /* H5Lexists fails (rather than answering 0) when an intermediate group is
   * missing: check each prefix in turn. */
  char buf[512];
  size_t n, i;
  if (!name)
    return 0;
  n = strlen(name);
  if (n == 0 || n >= sizeof buf)
    return 0;
  memcpy(buf, name, n + 1);
  for (i = 1; i <= n; i++) {
    if (buf[i] == '/' || buf[i] == '\0') {
      char c = buf[i];
      htri_t e;
      buf[i] = '\0';
      e = H5Lexists(loc, buf, H5P_DEFAULT);
      buf[i] = c;
      if (e <= 0) {
        H5Eclear2(H5E_DEFAULT);
        return 0;
      }
    }
  }
  return 1;
}

/* Read a string of type t from an attribute (is_attr) or dataset. */
static int read_string(hid_t obj, int is_attr, char **out)
{
  hid_t t = H5I_INVALID_HID, space = H5I_INVALID_HID, mt = H5I_INVALID_HID;
  int rc = -1;
  htri_t vl;
  hssize_t npoints;
  *out = NULL;
  t = is_attr ? H5Aget_type(obj) : H5Dget_type(obj);
  if (t < 0)
    goto done;
  space = is_attr ? H5Aget_space(obj) : H5Dget_space(obj);
  if (space < 0)
    goto done;
  npoints = H5Sget_simple_extent_npoints(space);
  if (H5Tget_class(t) != H5T_STRING) {
    /* Accept a 1-D array of 8-bit integers (bytes) as text, too. */
    if (H5Tget_class(t) == H5T_INTEGER && H5Tget_size(t) == 1 && npoints >= 0) {
      char *s = malloc((size_t)npoints + 1);
      if (!s) {
        rc = -2;
        goto done;
      }
      if ((is_attr ? H5Aread(obj, H5T_NATIVE_CHAR, s)
                   : H5Dread(obj, H5T_NATIVE_CHAR, H5S_ALL, H5S_ALL, H5P_DEFAULT, s)) < 0) {
        free(s);
        goto done;
      }
      s[npoints] = '\0';
      *out = s;
      rc = 0;
    }
    goto done;
  }
  if (npoints != 1)
    goto done;
  vl = H5Tis_variable_str(t);
  if (vl < 0)
    goto done;
  if (vl) {
    char *p = NULL;
    mt = H5Tcopy(H5T_C_S1);
    if (mt < 0 || H5Tset_size(mt, H5T_VARIABLE) < 0 || H5Tset_cset(mt, H5Tget_cset(t)) < 0)
      goto done;
    if ((is_attr ? H5Aread(obj, mt, &p) : H5Dread(obj, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, &p)) < 0)
      goto done;
    if (!p) {
      *out = calloc(1, 1);
    } else {
      size_t n = strlen(p);
      *out = malloc(n + 1);
      if (*out)
        memcpy(*out, p, n + 1);
      H5free_memory(p);
    }
    rc = *out ? 0 : -2;
  } else {
    size_t n = H5Tget_size(t);
    char *s;
    if (n == 0)
      goto done;
    s = malloc(n + 1);
    if (!s) {
      rc = -2;
      goto done;
    }
    mt = H5Tcopy(t);
    if (mt < 0 || H5Tset_strpad(mt, H5T_STR_NULLPAD) < 0 ||
        (is_attr ? H5Aread(obj, mt, s) : H5Dread(obj, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, s)) < 0) {
      free(s);
      goto done;
    }
    s[n] = '\0';
    *out = s;
    rc = 0;
  }
done:
  if (mt >= 0)
    H5Tclose(mt);
  if (space >= 0)
    H5Sclose(space);
  if (t >= 0)
    H5Tclose(t);
  return rc;
}

int h5util_read_string_attr(hid_t obj, const char *name, char **out)
{
  hid_t a;
  int rc;
  *out = NULL;
  if (H5Aexists(obj, name) <= 0)
    return -1;
  a = H5Aopen(obj, name, H5P_DEFAULT);
  if (a < 0)
    return -1;
  rc = read_string(a, 1, out);
  H5Aclose(a);
  return rc;
}

int h5util_read_string_dataset(hid_t loc, const char *name, char **out)
{
  hid_t d;
  int rc;
  *out = NULL;
  if (!h5util_exists(loc, name))
    return -1;
  d = H5Dopen2(loc, name, H5P_DEFAULT);
  if (d < 0)
    return -1;
  rc = read_string(d, 0, out);
  H5Dclose(d);
  return rc;
}

static int read_scalar_attr(hid_t obj, const char *name, hid_t memtype, void *out)
{
  hid_t a, space, t;
  int rc = -1;
  H5T_class_t cls;
  if (H5Aexists(obj, name) <= 0)
    return -1;
  a = H5Aopen(obj, name, H5P_DEFAULT);
  if (a < 0)
    return -1;
  space = H5Aget_space(a);
  t = H5Aget_type(a);
  cls = t >= 0 ? H5Tget_class(t) : H5T_NO_CLASS;
  if (space >= 0 && H5Sget_simple_extent_npoints(space) == 1 &&
      (cls == H5T_INTEGER || cls == H5T_FLOAT) && H5Aread(a, memtype, out) >= 0)
    rc = 0;
  if (t >= 0)
    H5Tclose(t);
  if (space >= 0)
    H5Sclose(space);
  H5Aclose(a);
  return rc;
}

int h5util_read_double_attr(hid_t obj, const char *name, double *out)
{
  return read_scalar_attr(obj, name, H5T_NATIVE_DOUBLE, out);
}

int h5util_read_llong_attr(hid_t obj, const char *name, long long *out)
{
  return read_scalar_attr(obj, name, H5T_NATIVE_LLONG, out);
}

int h5util_write_string_attr(hid_t obj, const char *name, const char *value)
{
  hid_t t, space, a;
  int rc = -1;
  htri_t ex = H5Aexists(obj, name);
  if (ex < 0)
    return -1;
  if (ex > 0 && H5Adelete(obj, name) < 0)
    return -1;
  t = H5Tcopy(H5T_C_S1);
  if (t < 0)
    return -1;
  space = H5Screate(H5S_SCALAR);
  if (space >= 0 && H5Tset_size(t, H5T_VARIABLE) >= 0 && H5Tset_cset(t, H5T_CSET_UTF8) >= 0) {
    a = H5Acreate2(obj, name, t, space, H5P_DEFAULT, H5P_DEFAULT);
    if (a >= 0) {
      const char *v = value ? value : "";
      if (H5Awrite(a, t, &v) >= 0)
        rc = 0;
      if (H5Aclose(a) < 0)
        rc = -1;
    }
  }
  if (space >= 0)
    H5Sclose(space);
  H5Tclose(t);
  return rc;
}

typedef struct list_data {
  char **names;
  size_t n, cap;
  int nomem;
} list_data;

static herr_t list_cb(hid_t g, const char *name, const H5L_info_t *info, void *client)
{
  list_data *d = client;
  char *s;
  size_t len;
  (void)g;
  (void)info;
  if (d->n == d->cap) {
    size_t cap = d->cap ? 2 * d->cap : 16;
    char **nn = realloc(d->names, cap * sizeof *nn);
    if (!nn) {
      d->nomem = 1;
      return -1;
    }
    d->names = nn;
    d->cap = cap;
  }
  len = strlen(name);
  s = malloc(len + 1);
  if (!s) {
    d->nomem = 1;
    return -1;
  }
  memcpy(s, name, len + 1);
  d->names[d->n++] = s;
  return 0;
}

void h5util_free_names(char **names, size_t n)
{
  size_t i;
  if (!names)
    return;
  for (i = 0; i < n; i++)
    free(names[i]);
  free(names);
}

size_t h5util_keep_frame_names(char **names, size_t n)
{
  size_t i, k = 0;
  for (i = 0; i < n; i++) {
    const char *p = names[i];
    size_t len = strlen(p);
    int ok = len >= 6;
    for (; *p && ok; p++)
      if (*p < '0' || *p > '9')
        ok = 0;
    if (ok)
      names[k++] = names[i];
    else
      free(names[i]);
  }
  return k;
}

int h5util_list_group(hid_t loc, const char *name, int creation_order, char ***names, size_t *n)
{
  hid_t g;
  list_data d;
  herr_t st;
  hsize_t idx = 0;
  *names = NULL;
  *n = 0;
  if (!h5util_exists(loc, name))
    return 1;
  g = H5Gopen2(loc, name, H5P_DEFAULT);
  if (g < 0)
    return -1;
  memset(&d, 0, sizeof d);
  st = -1;
  if (creation_order) {
    /* Only groups created with creation-order tracking have the index. */
    hid_t gcpl = H5Gget_create_plist(g);
    unsigned flags = 0;
    if (gcpl >= 0 && H5Pget_link_creation_order(gcpl, &flags) >= 0 &&
        (flags & H5P_CRT_ORDER_INDEXED))
      st = H5Literate(g, H5_INDEX_CRT_ORDER, H5_ITER_INC, &idx, list_cb, &d);
    if (gcpl >= 0)
      H5Pclose(gcpl);
    if (st < 0 && !d.nomem) {
      h5util_free_names(d.names, d.n);
      memset(&d, 0, sizeof d);
      idx = 0;
    }
  }
  if (st < 0 && !d.nomem)
    st = H5Literate(g, H5_INDEX_NAME, H5_ITER_INC, &idx, list_cb, &d);
  H5Gclose(g);
  if (st < 0 || d.nomem) {
    h5util_free_names(d.names, d.n);
    return d.nomem ? -2 : -1;
  }
  *names = d.names;
  *n = d.n;
  return 0;
}
