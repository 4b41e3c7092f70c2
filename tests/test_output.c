/*
 * test_output.c -- the HDF5 result writer (lib/h5out.c), the XDMF sidecar
 * and the result reader (lib/result.c, sphsoil_result_*).
 *
 * Synthetic results are written with h5out and read back both with the
 * public reader and with the raw HDF5 API, checking the docs/design.md section 5
 * layout: every dataset, its shape, type, values and units attribute, the
 * root and frame attributes.  The XDMF sidecar is checked structurally:
 * well-formed tags, one grid per frame with the frame's time, and every
 * HDF DataItem names a dataset of this file with the stated dimensions,
 * number type and precision (HyperSlabs inside their dataset).
 *
 * Files go to a fresh directory under $TMPDIR (removed at the end);
 * SPHSOIL_TEST_KEEP=DIR writes them to DIR and keeps them (the ParaView
 * check, scripts/check_xdmf.py, opens DIR/roundtrip.xmf).
 * SPHSOIL_BENCH_OUTPUT=1 adds a frame-write bandwidth measurement at
 * N = 1e5 (not part of CI).
 */
#include "h5out.h"
#include "xdmf.h"
#include "sphsoil.h"

#include <check.h>
#include <hdf5.h>

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>
#include "testutil.h"

/* Directory for this run's files (set in main, before the forks). */
static char g_dir[512];

static void path_in_dir(char *buf, size_t len, const char *name)
{
  snprintf(buf, len, "%s/%s", g_dir, name);
}

/* ------------------------------------------------------------------ */
/* Synthetic data: non-round values that differ per frame, field,
 * particle and component. */

#define NP 7
#define NF 3
#define NS 5

static const char *const series_names[NS] = {"time", "step", "dt", "kinetic_energy",
                                             "axial_stress"};
static const char *const series_units[NS] = {"s", "1", "s", "J/m", "Pa"};
static const char *const series_descr[NS] = {"simulated time", "time steps taken", NULL, "",
                                             "platen reaction / width, \u00e9"};

static double field_value(int frame, int field, size_t i, int c)
{
  return 2.385 * (frame + 1) + 10.0 * field + 0.731 * (double)i - 0.0173 * c;
}

typedef struct frame_data {
  double pos[2 * NP], vel[2 * NP], disp[2 * NP], stress[4 * NP];
  double rho[NP], kappa[NP], gamma[NP];
  int mat[NP], kind[NP];
  double values[17 * NP]; /* what h5out_write_frame takes: the above, field after field */
  h5out_frame f;
} frame_data;

/* Frame values as the writer takes them: the stored fields in the order of
 * the field table (sphsoil_field_name), each n x components. */
static void pack_values(double *values, size_t n, const double *pos, const double *vel,
                        const double *disp, const double *stress, const double *rho,
                        const double *kappa, const double *gamma, const int *mat, const int *kind)
{
  const char *nm;
  for (size_t f = 0; (nm = sphsoil_field_name(f)) != NULL; f++) {
    const double *src = NULL;
    const int *isrc = NULL;
    const size_t k = (size_t)sphsoil_field_components(nm);
    if (!sphsoil_field_stored(nm))
      continue;
    if (!strcmp(nm, "position"))
      src = pos;
    else if (!strcmp(nm, "velocity"))
      src = vel;
    else if (!strcmp(nm, "displacement"))
      src = disp;
    else if (!strcmp(nm, "stress"))
      src = stress;
    else if (!strcmp(nm, "density"))
      src = rho;
    else if (!strcmp(nm, "plastic_strain"))
      src = kappa;
    else if (!strcmp(nm, "shear_strain"))
      src = gamma;
    else if (!strcmp(nm, "material"))
      isrc = mat;
    else if (!strcmp(nm, "kind"))
      isrc = kind;
    ck_assert_msg(src || isrc, "the test has no values for stored field %s", nm);
    for (size_t i = 0; i < k * n; i++)
      values[i] = src ? src[i] : (double)isrc[i];
    values += k * n;
  }
}

static void make_frame(frame_data *d, int frame, size_t n, double *pos, double *vel, double *disp,
                       double *stress, double *rho, double *kappa, double *gamma, int *mat,
                       int *kind, double *values)
{
  size_t i;
  int c;
  for (i = 0; i < n; i++) {
    for (c = 0; c < 2; c++) {
      pos[2 * i + c] = field_value(frame, 0, i, c);
      vel[2 * i + c] = field_value(frame, 1, i, c);
      disp[2 * i + c] = field_value(frame, 2, i, c);
    }
    for (c = 0; c < 4; c++)
      stress[4 * i + c] = -1.0e4 * field_value(frame, 3, i, c);
    rho[i] = 1800.0 + field_value(frame, 4, i, 0);
    kappa[i] = 1e-3 * field_value(frame, 5, i, 0);
    gamma[i] = 1e-2 * field_value(frame, 6, i, 0);
    mat[i] = (int)(i % 3);
    kind[i] = (int)((i + (size_t)frame) % 3);
  }
  memset(&d->f, 0, sizeof d->f);
  d->f.time = 0.0125 * frame + 0.003;
  d->f.step = 17L * frame + 3;
  d->f.stage = frame > 1 ? 1 : 0;
  d->f.n = n;
  pack_values(values, n, pos, vel, disp, stress, rho, kappa, gamma, mat, kind);
  d->f.values = values;
}

static void make_small_frame(frame_data *d, int frame)
{
  make_frame(d, frame, NP, d->pos, d->vel, d->disp, d->stress, d->rho, d->kappa, d->gamma, d->mat,
             d->kind, d->values);
}

static double series_value(size_t row, int s)
{
  return 0.5 * (double)row + 1.25 * s + 0.0625;
}

static const char *small_case_json =
    "{\"name\": \"synthetic\", \"materials\": [{\"name\": \"sand\", \"young\": 1e7}],"
    " \"note\": \"unicode \\u00e9 = \xc3\xa9 ok\"}";

/* Writes NP particles, NF frames and NS series: rows appended across
 * flushes and frames.  Returns the number of series rows. */
static size_t write_small(const char *path, int float32, const char *stop_reason)
{
  h5out *h = NULL;
  char err[512];
  frame_data d;
  double row[NS];
  size_t r = 0, k;
  int frame, s;

  ck_assert_msg(h5out_open(&h, path, SPHSOIL_VERSION_STRING, small_case_json, NP, NS, series_names,
                           series_units, series_descr, float32, err, sizeof err) == 0,
                "open: %s", err);
  ck_assert_ptr_nonnull(h);
  for (frame = 0; frame < NF; frame++) {
    for (k = 0; k < (size_t)(2 + frame); k++, r++) {
      for (s = 0; s < NS; s++)
        row[s] = series_value(r, s);
      ck_assert_msg(h5out_append_series(h, row, err, sizeof err) == 0, "append: %s", err);
    }
    make_small_frame(&d, frame);
    ck_assert_msg(h5out_write_frame(h, &d.f, err, sizeof err) == 0, "frame: %s", err);
    ck_assert_msg(h5out_flush(h, err, sizeof err) == 0, "flush: %s", err);
  }
  /* Rows after the last flush must reach the file at close. */
  for (k = 0; k < 2; k++, r++) {
    for (s = 0; s < NS; s++)
      row[s] = series_value(r, s);
    ck_assert_msg(h5out_append_series(h, row, err, sizeof err) == 0, "append: %s", err);
  }
  ck_assert_msg(h5out_close(h, stop_reason, err, sizeof err) == 0, "close: %s", err);
  return r;
}

/* ------------------------------------------------------------------ */
/* Raw HDF5 checks. */

static void check_dataset(hid_t file, const char *path, int rank, hsize_t d0, hsize_t d1,
                          H5T_class_t cls, size_t size, const char *units)
{
  hid_t d, s, t;
  hsize_t dims[2] = {0, 0};
  ck_assert_msg(H5Lexists(file, path, H5P_DEFAULT) > 0, "missing %s", path);
  d = H5Dopen2(file, path, H5P_DEFAULT);
  ck_assert_int_ge(d, 0);
  s = H5Dget_space(d);
  t = H5Dget_type(d);
  ck_assert_int_eq(H5Sget_simple_extent_ndims(s), rank);
  H5Sget_simple_extent_dims(s, dims, NULL);
  ck_assert_msg(dims[0] == d0, "%s: dims[0] = %llu, expected %llu", path,
                (unsigned long long)dims[0], (unsigned long long)d0);
  if (rank == 2)
    ck_assert_msg(dims[1] == d1, "%s: dims[1] = %llu", path, (unsigned long long)dims[1]);
  ck_assert_msg(H5Tget_class(t) == cls, "%s: wrong type class", path);
  ck_assert_msg(H5Tget_size(t) == size, "%s: size %zu, expected %zu", path, H5Tget_size(t), size);
  if (units) {
    hid_t a, at;
    char *v = NULL;
    ck_assert_msg(H5Aexists(d, "units") > 0, "%s: no units attribute", path);
    a = H5Aopen(d, "units", H5P_DEFAULT);
    at = H5Aget_type(a);
    ck_assert(H5Tis_variable_str(at) > 0);
    ck_assert_int_ge(H5Aread(a, at, &v), 0);
    ck_assert_str_eq(v, units);
    H5free_memory(v);
    H5Tclose(at);
    H5Aclose(a);
  }
  H5Tclose(t);
  H5Sclose(s);
  H5Dclose(d);
}

static void check_raw_layout(const char *path, int float32, size_t nrows)
{
  static const char *const f2[3] = {"position", "velocity", "displacement"};
  static const char *const units2[3] = {"m", "m/s", "m"};
  static const char *const f1[3] = {"density", "plastic_strain", "shear_strain"};
  static const char *const units1[3] = {"kg/m^3", "1", "1"};
  size_t fsize = float32 ? 4 : 8;
  hid_t file = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
  char p[128];
  int frame, k;
  ck_assert_int_ge(file, 0);
  ck_assert(H5Aexists(file, "sphsoil_version") > 0);
  ck_assert(H5Aexists(file, "case") > 0);
  ck_assert(H5Aexists(file, "stop_reason") > 0);
  ck_assert(H5Aexists(file, "particles") > 0);
  ck_assert(H5Aexists(file, "schema_version") > 0);
  ck_assert(H5Aexists(file, "units") > 0);
  for (k = 0; k < NS; k++) {
    snprintf(p, sizeof p, "/series/%s", series_names[k]);
    check_dataset(file, p, 1, nrows, 0, H5T_FLOAT, 8, series_units[k]);
  }
  check_dataset(file, "/xdmf_connectivity", 1, NP, 0, H5T_INTEGER, 4, NULL);
  {
    int ids[NP];
    hid_t d = H5Dopen2(file, "/xdmf_connectivity", H5P_DEFAULT);
    ck_assert_int_ge(H5Dread(d, H5T_NATIVE_INT, H5S_ALL, H5S_ALL, H5P_DEFAULT, ids), 0);
    H5Dclose(d);
    for (k = 0; k < NP; k++)
      ck_assert_int_eq(ids[k], k);
  }
  for (frame = 0; frame < NF; frame++) {
    hid_t g;
    double t;
    long long step;
    int stage;
    snprintf(p, sizeof p, "/frames/%06d", frame);
    g = H5Gopen2(file, p, H5P_DEFAULT);
    ck_assert_int_ge(g, 0);
    ck_assert(H5Aexists(g, "time") > 0 && H5Aexists(g, "step") > 0 && H5Aexists(g, "stage") > 0);
    {
      hid_t a = H5Aopen(g, "time", H5P_DEFAULT);
      H5Aread(a, H5T_NATIVE_DOUBLE, &t);
      H5Aclose(a);
      a = H5Aopen(g, "step", H5P_DEFAULT);
      H5Aread(a, H5T_NATIVE_LLONG, &step);
      H5Aclose(a);
      a = H5Aopen(g, "stage", H5P_DEFAULT);
      H5Aread(a, H5T_NATIVE_INT, &stage);
      H5Aclose(a);
    }
    ck_assert_double_eq(t, 0.0125 * frame + 0.003);
    ck_assert_int_eq(step, 17 * frame + 3);
    ck_assert_int_eq(stage, frame > 1 ? 1 : 0);
    H5Gclose(g);
    for (k = 0; k < 3; k++) {
      snprintf(p, sizeof p, "/frames/%06d/%s", frame, f2[k]);
      check_dataset(file, p, 2, NP, 2, H5T_FLOAT, fsize, units2[k]);
      snprintf(p, sizeof p, "/frames/%06d/%s", frame, f1[k]);
      check_dataset(file, p, 1, NP, 0, H5T_FLOAT, fsize, units1[k]);
    }
    snprintf(p, sizeof p, "/frames/%06d/stress", frame);
    check_dataset(file, p, 2, NP, 4, H5T_FLOAT, fsize, "Pa");
    snprintf(p, sizeof p, "/frames/%06d/material", frame);
    check_dataset(file, p, 1, NP, 0, H5T_INTEGER, 4, "1");
    snprintf(p, sizeof p, "/frames/%06d/kind", frame);
    check_dataset(file, p, 1, NP, 0, H5T_INTEGER, 4, "1");
  }
  H5Fclose(file);
}

/* ------------------------------------------------------------------ */
/* A small XML walker for the XDMF sidecar. */

#define XML_DEPTH 16
#define XML_ATTRS 8

typedef struct xml_elem {
  char name[32];
  int nattr;
  char key[XML_ATTRS][32];
  char val[XML_ATTRS][128];
  char text[256];
  size_t textlen;
  /* HyperSlab bookkeeping */
  int have_slab;
  long long slab[6];
  int have_heavy;
  unsigned long long heavy_dims[2];
  int heavy_rank;
} xml_elem;

typedef struct xdmf_stats {
  int grids;       /* uniform grids */
  int collections; /* temporal collections */
  double times[64];
  int attributes[64]; /* per grid */
  int heavy_items;
  int slabs;
  int vectors;
  int matrices;
  int connectivity; /* topologies with their DataItem */
  int geometry_xy;
  int polyvertex;
  int version_ok;
} xdmf_stats;

static const char *xml_attr(const xml_elem *e, const char *key)
{
  int i;
  for (i = 0; i < e->nattr; i++)
    if (strcmp(e->key[i], key) == 0)
      return e->val[i];
  return NULL;
}

static char *slurp(const char *path, size_t *len)
{
  FILE *fp = fopen(path, "rb");
  char *buf;
  long n;
  ck_assert_msg(fp != NULL, "cannot open %s", path);
  fseek(fp, 0, SEEK_END);
  n = ftell(fp);
  fseek(fp, 0, SEEK_SET);
  buf = malloc((size_t)n + 1);
  ck_assert_ptr_nonnull(buf);
  ck_assert_int_eq(fread(buf, 1, (size_t)n, fp), (size_t)n);
  buf[n] = '\0';
  fclose(fp);
  if (len)
    *len = (size_t)n;
  return buf;
}

static int parse_dims(const char *s, unsigned long long *dims)
{
  int n = 0;
  char *end;
  while (s && *s && n < 3) {
    unsigned long long v = strtoull(s, &end, 10);
    if (end == s)
      break;
    dims[n++] = v;
    s = end;
  }
  return n;
}

static void trim(char *s)
{
  size_t n = strlen(s), i = 0;
  while (n > 0 && (s[n - 1] == ' ' || s[n - 1] == '\n' || s[n - 1] == '\t' || s[n - 1] == '\r'))
    s[--n] = '\0';
  while (s[i] == ' ' || s[i] == '\n' || s[i] == '\t' || s[i] == '\r')
    i++;
  memmove(s, s + i, n - i + 1);
}

/* A heavy (Format="HDF") DataItem: the dataset must exist in h5 with these
 * dimensions and this number type. */
static void check_heavy(hid_t h5, const char *h5base, xml_elem *e, xml_elem *parent, xdmf_stats *st)
{
  const char *dims_s = xml_attr(e, "Dimensions");
  const char *nt = xml_attr(e, "NumberType");
  const char *prec = xml_attr(e, "Precision");
  unsigned long long dims[3] = {0, 0, 0};
  hsize_t fd[2] = {0, 0};
  char *colon;
  hid_t d, s, t;
  int rank;
  trim(e->text);
  colon = strchr(e->text, ':');
  ck_assert_msg(colon != NULL, "HDF DataItem without file:path: \"%s\"", e->text);
  *colon = '\0';
  ck_assert_str_eq(e->text, h5base); /* relative: the base name only */
  ck_assert_ptr_nonnull(dims_s);
  ck_assert_ptr_nonnull(nt);
  ck_assert_ptr_nonnull(prec);
  rank = parse_dims(dims_s, dims);
  ck_assert_msg(H5Lexists(h5, "/frames", H5P_DEFAULT) > 0, "no /frames");
  d = H5Dopen2(h5, colon + 1, H5P_DEFAULT);
  ck_assert_msg(d >= 0, "DataItem names %s, which is not a dataset of the file", colon + 1);
  s = H5Dget_space(d);
  t = H5Dget_type(d);
  ck_assert_int_eq(H5Sget_simple_extent_ndims(s), rank);
  H5Sget_simple_extent_dims(s, fd, NULL);
  ck_assert_msg(fd[0] == dims[0] && (rank == 1 || fd[1] == dims[1]),
                "%s: Dimensions=\"%s\" but the dataset is %llu x %llu", colon + 1, dims_s,
                (unsigned long long)fd[0], (unsigned long long)fd[1]);
  if (H5Tget_class(t) == H5T_FLOAT)
    ck_assert_str_eq(nt, "Float");
  else
    ck_assert_str_eq(nt, "Int");
  ck_assert_int_eq(atoi(prec), (int)H5Tget_size(t));
  H5Tclose(t);
  H5Sclose(s);
  H5Dclose(d);
  st->heavy_items++;
  if (parent) {
    parent->have_heavy = 1;
    parent->heavy_rank = rank;
    parent->heavy_dims[0] = dims[0];
    parent->heavy_dims[1] = rank == 2 ? dims[1] : 1;
  }
}

static void close_elem(hid_t h5, const char *h5base, xml_elem *stack, int depth, xdmf_stats *st)
{
  xml_elem *e = &stack[depth];
  xml_elem *parent = depth > 0 ? &stack[depth - 1] : NULL;
  if (strcmp(e->name, "DataItem") == 0) {
    const char *fmt = xml_attr(e, "Format");
    const char *item = xml_attr(e, "ItemType");
    if (item && strcmp(item, "HyperSlab") == 0) {
      unsigned long long dims[3] = {0, 0, 0};
      int k;
      ck_assert_msg(e->have_slab && e->have_heavy, "HyperSlab without its two DataItems");
      ck_assert_int_eq(parse_dims(xml_attr(e, "Dimensions"), dims), 2);
      /* start (2), stride (2), count (2) */
      for (k = 0; k < 2; k++) {
        long long last = e->slab[k] + (e->slab[4 + k] - 1) * e->slab[2 + k];
        ck_assert(e->slab[k] >= 0 && e->slab[2 + k] >= 1 && e->slab[4 + k] >= 1);
        ck_assert_msg((unsigned long long)last < e->heavy_dims[k], "HyperSlab outside dataset");
        ck_assert_int_eq((long long)dims[k], e->slab[4 + k]);
      }
      st->slabs++;
    } else if (fmt && strcmp(fmt, "HDF") == 0) {
      check_heavy(h5, h5base, e, parent, st);
    } else if (fmt && strcmp(fmt, "XML") == 0) {
      char *p = e->text, *end;
      int k;
      ck_assert_ptr_nonnull(parent);
      for (k = 0; k < 6; k++) {
        parent->slab[k] = strtoll(p, &end, 10);
        ck_assert_msg(end != p, "short HyperSlab selection \"%s\"", e->text);
        p = end;
      }
      parent->have_slab = 1;
    } else {
      ck_abort_msg("DataItem with Format %s", fmt ? fmt : "(none)");
    }
  } else if (strcmp(e->name, "Attribute") == 0) {
    const char *type = xml_attr(e, "AttributeType");
    ck_assert_ptr_nonnull(xml_attr(e, "Name"));
    ck_assert_ptr_nonnull(type);
    ck_assert_str_eq(xml_attr(e, "Center"), "Node");
    if (strcmp(type, "Vector") == 0)
      st->vectors++;
    if (strcmp(type, "Matrix") == 0)
      st->matrices++;
    ck_assert_int_lt(st->grids, 64);
    st->attributes[st->grids]++;
  } else if (strcmp(e->name, "Time") == 0) {
    ck_assert_ptr_nonnull(xml_attr(e, "Value"));
    ck_assert_int_lt(st->grids, 64);
    st->times[st->grids] = strtod(xml_attr(e, "Value"), NULL);
  } else if (strcmp(e->name, "Topology") == 0) {
    ck_assert_str_eq(xml_attr(e, "TopologyType"), "Polyvertex");
    st->polyvertex++;
    if (e->have_heavy) {
      ck_assert_int_eq(e->heavy_rank, 1);
      st->connectivity++;
    }
  } else if (strcmp(e->name, "Geometry") == 0) {
    ck_assert_str_eq(xml_attr(e, "GeometryType"), "XY");
    st->geometry_xy++;
  } else if (strcmp(e->name, "Grid") == 0) {
    const char *gt = xml_attr(e, "GridType");
    ck_assert_ptr_nonnull(gt);
    if (strcmp(gt, "Collection") == 0) {
      ck_assert_str_eq(xml_attr(e, "CollectionType"), "Temporal");
      st->collections++;
    } else {
      ck_assert_str_eq(gt, "Uniform");
      st->grids++;
    }
  } else if (strcmp(e->name, "Xdmf") == 0) {
    const char *v = xml_attr(e, "Version");
    st->version_ok = v && (strcmp(v, "2.0") == 0 || strcmp(v, "3.0") == 0);
  }
}

/* Walk the XDMF file: well-formed nesting, attributes quoted, every heavy
 * DataItem checked against the HDF5 file. */
static void walk_xdmf(const char *xmf, const char *h5path, xdmf_stats *st)
{
  size_t len;
  char *buf = slurp(xmf, &len), *p = buf;
  xml_elem stack[XML_DEPTH];
  int depth = -1;
  const char *h5base = strrchr(h5path, '/') ? strrchr(h5path, '/') + 1 : h5path;
  hid_t h5 = H5Fopen(h5path, H5F_ACC_RDONLY, H5P_DEFAULT);
  ck_assert_int_ge(h5, 0);
  memset(st, 0, sizeof *st);
  while (*p) {
    if (*p != '<') {
      if (depth >= 0) {
        xml_elem *e = &stack[depth];
        if (e->textlen + 1 < sizeof e->text) {
          e->text[e->textlen++] = *p;
          e->text[e->textlen] = '\0';
        }
      } else {
        ck_assert_msg(*p == ' ' || *p == '\n' || *p == '\t' || *p == '\r',
                      "text outside the root element");
      }
      p++;
      continue;
    }
    if (strncmp(p, "<?", 2) == 0) {
      p = strstr(p, "?>");
      ck_assert_ptr_nonnull(p);
      p += 2;
    } else if (strncmp(p, "<!--", 4) == 0) {
      p = strstr(p, "-->");
      ck_assert_ptr_nonnull(p);
      p += 3;
    } else if (strncmp(p, "<!DOCTYPE", 9) == 0) {
      p = strchr(p, '>');
      ck_assert_ptr_nonnull(p);
      p++;
    } else if (p[1] == '/') {
      char name[32];
      size_t n = 0;
      p += 2;
      while (*p && *p != '>' && n + 1 < sizeof name)
        name[n++] = *p++;
      name[n] = '\0';
      ck_assert_int_eq(*p, '>');
      p++;
      ck_assert_msg(depth >= 0, "closing tag %s without an opening tag", name);
      ck_assert_msg(strcmp(name, stack[depth].name) == 0, "</%s> closes <%s>", name,
                    stack[depth].name);
      close_elem(h5, h5base, stack, depth, st);
      depth--;
    } else {
      xml_elem *e;
      size_t n = 0;
      int self_close = 0;
      depth++;
      ck_assert_int_lt(depth, XML_DEPTH);
      e = &stack[depth];
      memset(e, 0, sizeof *e);
      p++;
      while (*p && *p != ' ' && *p != '>' && *p != '/' && n + 1 < sizeof e->name)
        e->name[n++] = *p++;
      for (;;) {
        while (*p == ' ' || *p == '\n' || *p == '\t')
          p++;
        if (*p == '/' && p[1] == '>') {
          self_close = 1;
          p += 2;
          break;
        }
        if (*p == '>') {
          p++;
          break;
        }
        ck_assert_int_lt(e->nattr, XML_ATTRS);
        n = 0;
        while (*p && *p != '=' && n + 1 < 32)
          e->key[e->nattr][n++] = *p++;
        ck_assert_msg(p[0] == '=' && p[1] == '"', "attribute of <%s> not quoted", e->name);
        p += 2;
        n = 0;
        while (*p && *p != '"' && n + 1 < 128)
          e->val[e->nattr][n++] = *p++;
        ck_assert_int_eq(*p, '"');
        p++;
        e->nattr++;
      }
      if (self_close) {
        close_elem(h5, h5base, stack, depth, st);
        depth--;
      }
    }
  }
  ck_assert_msg(depth == -1, "unclosed <%s>", depth >= 0 ? stack[depth].name : "");
  H5Fclose(h5);
  free(buf);
}

/* ------------------------------------------------------------------ */
/* Reader checks. */

static void check_frames_via_reader(sphsoil_result *r, int float32)
{
  static const char *const names[] = {"position",     "velocity", "displacement",
                                      "stress",       "density",  "plastic_strain",
                                      "shear_strain", "material", "kind"};
  static const int comps[] = {2, 2, 2, 4, 1, 1, 1, 1, 1};
  double buf[4 * NP], t;
  long step;
  frame_data d;
  int frame, k;
  size_t i;
  for (frame = 0; frame < NF; frame++) {
    ck_assert_int_eq(sphsoil_result_frame_time(r, (size_t)frame, &t, &step), SPHSOIL_OK);
    ck_assert_double_eq(t, 0.0125 * frame + 0.003);
    ck_assert_int_eq(step, 17 * frame + 3);
    make_small_frame(&d, frame);
    for (k = 0; k < 9; k++) {
      const double *ref = NULL;
      const int *iref = NULL;
      size_t n = (size_t)comps[k] * NP;
      switch (k) {
      case 0: ref = d.pos; break;
      case 1: ref = d.vel; break;
      case 2: ref = d.disp; break;
      case 3: ref = d.stress; break;
      case 4: ref = d.rho; break;
      case 5: ref = d.kappa; break;
      case 6: ref = d.gamma; break;
      case 7: iref = d.mat; break;
      default: iref = d.kind; break;
      }
      memset(buf, 0, sizeof buf);
      ck_assert_msg(sphsoil_result_read_field(r, (size_t)frame, names[k], buf, n) == SPHSOIL_OK,
                    "%s: %s", names[k], sphsoil_result_errmsg(r));
      for (i = 0; i < n; i++) {
        double want = ref ? ref[i] : (double)iref[i];
        if (float32 && ref)
          want = (double)(float)want;
        ck_assert_msg(buf[i] == want, "frame %d %s[%zu] = %.17g, want %.17g", frame, names[k], i,
                      buf[i], want);
      }
    }
  }
}

static void check_series_via_reader(sphsoil_result *r, size_t nrows)
{
  double *buf = malloc((nrows + 1) * sizeof *buf);
  size_t i;
  int s;
  ck_assert_ptr_nonnull(buf);
  ck_assert_int_eq(sphsoil_result_series_count(r), NS);
  ck_assert_int_eq(sphsoil_result_series_length(r), nrows);
  for (s = 0; s < NS; s++) {
    /* Creation order, not alphabetical. */
    ck_assert_str_eq(sphsoil_result_series_name(r, (size_t)s), series_names[s]);
    ck_assert_str_eq(sphsoil_result_series_units(r, (size_t)s), series_units[s]);
    ck_assert_str_eq(sphsoil_result_series_description(r, (size_t)s),
                     series_descr[s] ? series_descr[s] : "");
    ck_assert_msg(sphsoil_result_read_series(r, series_names[s], buf, nrows) == SPHSOIL_OK, "%s",
                  sphsoil_result_errmsg(r));
    for (i = 0; i < nrows; i++)
      ck_assert_double_eq(buf[i], series_value(i, s));
  }
  ck_assert_ptr_null(sphsoil_result_series_name(r, NS));
  free(buf);
}

static void check_xdmf_small(const char *h5, int nframes)
{
  char *xmf = xdmf_path(h5);
  xdmf_stats st;
  int g;
  ck_assert_ptr_nonnull(xmf);
  walk_xdmf(xmf, h5, &st);
  ck_assert(st.version_ok);
  ck_assert_int_eq(st.collections, 1);
  ck_assert_int_eq(st.grids, nframes);
  ck_assert_int_eq(st.polyvertex, nframes);
  ck_assert_int_eq(st.geometry_xy, nframes);
  /* per frame: velocity, displacement (vectors), stress (matrix) and its
   * four components, density, plastic_strain, shear_strain, material, kind */
  for (g = 0; g < nframes; g++) {
    ck_assert_int_eq(st.attributes[g], 12);
    ck_assert_double_eq(st.times[g], 0.0125 * g + 0.003);
  }
  ck_assert_int_eq(st.vectors, 2 * nframes);
  ck_assert_int_eq(st.matrices, nframes);
  ck_assert_int_eq(st.slabs, 4 * nframes);
  ck_assert_int_eq(st.connectivity, nframes);
  /* connectivity, position, velocity, displacement, stress, 4 slabs of
   * stress, 5 scalars */
  ck_assert_int_eq(st.heavy_items, nframes * (1 + 4 + 4 + 5));
  free(xmf);
}

/* ------------------------------------------------------------------ */

START_TEST(test_roundtrip)
{
  char path[600];
  sphsoil_result *r = NULL;
  char err[512];
  size_t nrows;
  path_in_dir(path, sizeof path, "roundtrip.h5");
  nrows = write_small(path, 0, "finished");
  check_raw_layout(path, 0, nrows);

  ck_assert_msg(sphsoil_result_open(path, &r, err, sizeof err) == SPHSOIL_OK, "%s", err);
  ck_assert_str_eq(sphsoil_result_version(r), SPHSOIL_VERSION_STRING);
  ck_assert_str_eq(sphsoil_result_case_json(r), small_case_json);
  ck_assert_str_eq(sphsoil_result_stop_reason(r), "finished");
  ck_assert_int_eq(sphsoil_result_particle_count(r), NP);
  ck_assert_int_eq(sphsoil_result_frame_count(r), NF);
  ck_assert_str_eq(sphsoil_result_errmsg(r), "");
  check_frames_via_reader(r, 0);
  check_series_via_reader(r, nrows);
  sphsoil_result_close(r);
  check_xdmf_small(path, NF);
}
END_TEST

START_TEST(test_float32_frames)
{
  char path[600], *xmf;
  sphsoil_result *r = NULL;
  char err[512];
  size_t nrows;
  char *text;
  path_in_dir(path, sizeof path, "float32.h5");
  nrows = write_small(path, 1, "stopped");
  check_raw_layout(path, 1, nrows);
  ck_assert_msg(sphsoil_result_open(path, &r, err, sizeof err) == SPHSOIL_OK, "%s", err);
  ck_assert_str_eq(sphsoil_result_stop_reason(r), "stopped");
  check_frames_via_reader(r, 1);
  check_series_via_reader(r, nrows); /* series stay float64 */
  sphsoil_result_close(r);
  check_xdmf_small(path, NF);
  xmf = xdmf_path(path);
  text = slurp(xmf, NULL);
  ck_assert_ptr_nonnull(strstr(text, "NumberType=\"Float\" Precision=\"4\""));
  ck_assert_ptr_null(strstr(text, "NumberType=\"Float\" Precision=\"8\""));
  free(text);
  free(xmf);
}
END_TEST

static char *make_json(size_t len)
{
  /* A valid JSON document of exactly len bytes. */
  char *s = malloc(len + 1);
  size_t i;
  ck_assert_ptr_nonnull(s);
  ck_assert_int_gt(len, 20);
  memcpy(s, "{\"pad\": \"", 9);
  for (i = 9; i < len - 2; i++)
    s[i] = (char)('a' + (i * 7) % 26);
  s[len - 2] = '"';
  s[len - 1] = '}';
  s[len] = '\0';
  return s;
}

static void case_roundtrip(size_t len, int expect_dataset)
{
  char path[600], err[512];
  char *json = make_json(len);
  h5out *h = NULL;
  sphsoil_result *r = NULL;
  hid_t f;
  snprintf(path, sizeof path, "%s/case_%zu.h5", g_dir, len);
  ck_assert_msg(h5out_open(&h, path, "0.1.0", json, 3, 0, NULL, NULL, NULL, 0, err, sizeof err) ==
                    0,
                "%s", err);
  ck_assert_int_eq(h5out_close(h, "finished", err, sizeof err), 0);
  f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
  ck_assert_int_ge(f, 0);
  ck_assert_int_eq(H5Lexists(f, "/case_json", H5P_DEFAULT) > 0, expect_dataset);
  ck_assert_int_eq(H5Aexists(f, "case_dataset") > 0, expect_dataset);
  ck_assert(H5Aexists(f, "case") > 0);
  H5Fclose(f);
  ck_assert_msg(sphsoil_result_open(path, &r, err, sizeof err) == SPHSOIL_OK, "%s", err);
  ck_assert_int_eq(strlen(sphsoil_result_case_json(r)), len);
  ck_assert_str_eq(sphsoil_result_case_json(r), json);
  ck_assert_int_eq(sphsoil_result_series_count(r), 0);
  ck_assert_int_eq(sphsoil_result_series_length(r), 0);
  sphsoil_result_close(r);
  free(json);
}

START_TEST(test_large_case_json)
{
  case_roundtrip(12 * 1024, 0);  /* a typical large case: an attribute */
  case_roundtrip(100 * 1024, 1); /* too large: the /case_json dataset */
}
END_TEST

START_TEST(test_no_frames)
{
  char path[600], err[512];
  h5out *h = NULL;
  sphsoil_result *r = NULL;
  double row[NS] = {0.1, 1, 0.1, 0.0, 0.0}, v[4], t;
  long step;
  struct stat sb;
  char *xmf;
  int k;
  path_in_dir(path, sizeof path, "noframes.h5");
  ck_assert_int_eq(
      h5out_open(&h, path, "0.1.0", "{}", 4, NS, series_names, NULL, NULL, 0, err, sizeof err), 0);
  for (k = 0; k < 3; k++)
    ck_assert_int_eq(h5out_append_series(h, row, err, sizeof err), 0);
  ck_assert_int_eq(h5out_close(h, "unstable: NaN in the velocity of particle 3", err, sizeof err),
                   0);
  ck_assert_msg(sphsoil_result_open(path, &r, err, sizeof err) == SPHSOIL_OK, "%s", err);
  ck_assert_str_eq(sphsoil_result_stop_reason(r), "unstable: NaN in the velocity of particle 3");
  ck_assert_int_eq(sphsoil_result_frame_count(r), 0);
  ck_assert_int_eq(sphsoil_result_particle_count(r), 4);
  ck_assert_int_eq(sphsoil_result_series_length(r), 3);
  ck_assert_int_eq(sphsoil_result_frame_time(r, 0, &t, &step), SPHSOIL_ERR_RANGE);
  ck_assert_int_eq(sphsoil_result_read_field(r, 0, "density", v, 4), SPHSOIL_ERR_RANGE);
  ck_assert_ptr_nonnull(strstr(sphsoil_result_errmsg(r), "out of range"));
  sphsoil_result_close(r);
  /* No frames: no sidecar (ParaView 5.11 crashes on an empty collection),
   * and the stale one made below is gone. */
  xmf = xdmf_path(path);
  ck_assert_int_ne(stat(xmf, &sb), 0);
  {
    FILE *fp = fopen(xmf, "w");
    fputs("<Xdmf/>\n", fp);
    fclose(fp);
  }
  ck_assert_int_eq(xdmf_write(path, err, sizeof err), 0);
  ck_assert_int_ne(stat(xmf, &sb), 0);
  free(xmf);
}
END_TEST

START_TEST(test_series_blocks)
{
  /* More rows than one in-memory block, across flushes. */
  char path[600], err[512];
  const char *names[2] = {"time", "kinetic_energy"};
  h5out *h = NULL;
  sphsoil_result *r = NULL;
  double row[2], *buf;
  size_t i, n = 2600;
  path_in_dir(path, sizeof path, "blocks.h5");
  ck_assert_int_eq(h5out_open(&h, path, "0.1.0", "{}", 1, 2, names, NULL, NULL, 0, err, sizeof err),
                   0);
  for (i = 0; i < n; i++) {
    row[0] = 1e-4 * (double)i;
    row[1] = 3.75 * (double)i + 0.5;
    ck_assert_int_eq(h5out_append_series(h, row, err, sizeof err), 0);
    if (i == 1500)
      ck_assert_int_eq(h5out_flush(h, err, sizeof err), 0);
  }
  ck_assert_int_eq(h5out_close(h, NULL, err, sizeof err), 0);
  ck_assert_int_eq(sphsoil_result_open(path, &r, err, sizeof err), SPHSOIL_OK);
  ck_assert_str_eq(sphsoil_result_stop_reason(r), "finished");
  ck_assert_int_eq(sphsoil_result_series_length(r), n);
  /* written without units or descriptions: "" (as files from before them) */
  ck_assert_str_eq(sphsoil_result_series_units(r, 1), "");
  ck_assert_str_eq(sphsoil_result_series_description(r, 0), "");
  ck_assert_ptr_null(sphsoil_result_series_units(r, 2));
  ck_assert_ptr_null(sphsoil_result_series_units(NULL, 0));
  buf = malloc(n * sizeof *buf);
  ck_assert_int_eq(sphsoil_result_read_series(r, "kinetic_energy", buf, n), SPHSOIL_OK);
  for (i = 0; i < n; i++)
    ck_assert_double_eq(buf[i], 3.75 * (double)i + 0.5);
  ck_assert_int_eq(sphsoil_result_read_series(r, "kinetic_energy", buf, n - 1), SPHSOIL_ERR_RANGE);
  ck_assert_ptr_nonnull(strstr(sphsoil_result_errmsg(r), "kinetic_energy"));
  free(buf);
  sphsoil_result_close(r);
}
END_TEST

/* Reading a result that is still being written: returns 0 when it opens
 * with stop_reason "running", one frame, one series row and the right
 * densities.  Run in this process and, through --read-running, in another
 * one (a forked child would share this process's HDF5 state). */
static int read_running(const char *path, double rho3, char *msg, size_t msglen)
{
  sphsoil_result *r = NULL;
  double v[NP];
  char err[512] = "";
  int ok = sphsoil_result_open(path, &r, err, sizeof err) == SPHSOIL_OK &&
           strcmp(sphsoil_result_stop_reason(r), "running") == 0 &&
           sphsoil_result_frame_count(r) == 1 && sphsoil_result_series_length(r) == 1 &&
           sphsoil_result_read_field(r, 0, "density", v, NP) == SPHSOIL_OK && v[3] == rho3;
  snprintf(msg, msglen, "%s", r ? sphsoil_result_errmsg(r) : err);
  sphsoil_result_close(r);
  return ok ? 0 : 1;
}

START_TEST(test_read_while_writing)
{
  /* HDF5 1.10 holds an exclusive lock on a file open for writing; the
   * reader must still open it and see what was flushed. */
  char path[600], err[512], msg[600], rho[64];
  h5out *h = NULL;
  frame_data d;
  double row[NS] = {0.001, 1, 0.001, 2.5, 0};
  pid_t pid;
  int status;
  path_in_dir(path, sizeof path, "running.h5");
  ck_assert_int_eq(h5out_open(&h, path, "0.1.0", "{\"a\": 1}", NP, NS, series_names, NULL, NULL, 0,
                              err, sizeof err),
                   0);
  ck_assert_int_eq(h5out_append_series(h, row, err, sizeof err), 0);
  make_small_frame(&d, 0);
  ck_assert_int_eq(h5out_write_frame(h, &d.f, err, sizeof err), 0);
  ck_assert_int_eq(h5out_flush(h, err, sizeof err), 0);
  ck_assert_msg(read_running(path, d.rho[3], msg, sizeof msg) == 0, "same process: %s", msg);
  snprintf(rho, sizeof rho, "%.17g", d.rho[3]);
  pid = fork();
  ck_assert_int_ge(pid, 0);
  if (pid == 0) {
    execl("/proc/self/exe", "test_output", "--read-running", path, rho, (char *)NULL);
    _exit(127);
  }
  ck_assert_int_eq(waitpid(pid, &status, 0), pid);
  ck_assert_msg(WIFEXITED(status) && WEXITSTATUS(status) == 0,
                "another process could not read the file being written (status %d)", status);
  ck_assert_int_eq(h5out_close(h, "finished", err, sizeof err), 0);
}
END_TEST

START_TEST(test_regenerate_xdmf)
{
  char path[600], *xmf;
  struct stat sb;
  char err[512];
  path_in_dir(path, sizeof path, "regen.h5");
  write_small(path, 0, "finished");
  xmf = xdmf_path(path);
  {
    /* Reopening the name for writing removes the old sidecar. */
    h5out *h = NULL;
    ck_assert_int_eq(stat(xmf, &sb), 0);
    ck_assert_int_eq(
        h5out_open(&h, path, "0.1.0", "{}", NP, 0, NULL, NULL, NULL, 0, err, sizeof err), 0);
    ck_assert_int_ne(stat(xmf, &sb), 0);
    ck_assert_int_eq(h5out_close(h, "stopped", err, sizeof err), 0);
  }
  write_small(path, 0, "finished");
  ck_assert_int_eq(unlink(xmf), 0);
  ck_assert_int_eq(xdmf_write(path, err, sizeof err), 0);
  ck_assert_int_eq(stat(xmf, &sb), 0);
  check_xdmf_small(path, NF);
  free(xmf);
  /* Sidecar names. */
  xmf = xdmf_path("dir.v2/out.h5");
  ck_assert_str_eq(xmf, "dir.v2/out.xmf");
  free(xmf);
  xmf = xdmf_path("out.hdf");
  ck_assert_str_eq(xmf, "out.hdf.xmf");
  free(xmf);
  /* Not a result. */
  ck_assert_int_eq(xdmf_write("/nonexistent-dir/x.h5", err, sizeof err), -1);
  ck_assert_ptr_nonnull(strstr(err, "/nonexistent-dir/x.h5"));
}
END_TEST

START_TEST(test_writer_errors)
{
  char path[600], err[512];
  const char *dup[2] = {"time", "time"};
  const char *bad[1] = {"a/b"};
  h5out *h = (h5out *)&path; /* must be reset to NULL */
  frame_data d;
  struct stat sb;

  /* A directory that does not exist, and one that is a file. */
  ck_assert_int_eq(h5out_open(&h, "/nonexistent-dir/sub/out.h5", "0.1.0", "{}", 1, 0, NULL, NULL,
                              NULL, 0, err, sizeof err),
                   -1);
  ck_assert_ptr_null(h);
  ck_assert_msg(strstr(err, "/nonexistent-dir/sub/out.h5") != NULL, "%s", err);
  ck_assert_int_ne(stat("/nonexistent-dir/sub/out.h5", &sb), 0);
  /* An unwritable directory: a mode 0500 one, unless we are root, who may
   * write there anyway; sysfs refuses new files even to root. */
  if (geteuid() != 0) {
    path_in_dir(path, sizeof path, "readonly");
    ck_assert_int_eq(mkdir(path, 0500), 0);
    strcat(path, "/out.h5");
  } else {
    snprintf(path, sizeof path, "/sys/sphsoil-test-out.h5");
  }
  ck_assert_int_eq(h5out_open(&h, path, "0.1.0", "{}", 1, 0, NULL, NULL, NULL, 0, err, sizeof err),
                   -1);
  ck_assert_ptr_null(h);
  ck_assert_msg(strstr(err, path) != NULL && (strstr(err, "Permission denied") != NULL ||
                                              strstr(err, "Read-only file system") != NULL),
                "%s", err);
  path_in_dir(path, sizeof path, "plainfile");
  {
    FILE *fp = fopen(path, "w");
    fputs("x", fp);
    fclose(fp);
  }
  strcat(path, "/out.h5");
  ck_assert_int_eq(h5out_open(&h, path, "0.1.0", "{}", 1, 0, NULL, NULL, NULL, 0, err, sizeof err),
                   -1);
  ck_assert_msg(strstr(err, path) != NULL, "%s", err);
  ck_assert_msg(strstr(err, "Not a directory") != NULL, "%s", err);

  path_in_dir(path, sizeof path, "errors.h5");
  ck_assert_int_eq(h5out_open(&h, path, "0.1.0", "{}", 3, 2, dup, NULL, NULL, 0, err, sizeof err),
                   -1);
  ck_assert_ptr_nonnull(strstr(err, "twice"));
  ck_assert_int_ne(stat(path, &sb), 0); /* nothing created */
  ck_assert_int_eq(h5out_open(&h, path, "0.1.0", "{}", 3, 1, bad, NULL, NULL, 0, err, sizeof err),
                   -1);
  ck_assert_ptr_nonnull(strstr(err, "a/b"));
  ck_assert_int_eq(
      h5out_open(NULL, path, "0.1.0", "{}", 3, 0, NULL, NULL, NULL, 0, err, sizeof err), -1);

  /* Frames of the wrong size or with missing fields are refused, and the
   * file stays usable. */
  ck_assert_int_eq(
      h5out_open(&h, path, "0.1.0", "{}", NP + 1, 0, NULL, NULL, NULL, 0, err, sizeof err), 0);
  make_small_frame(&d, 0);
  ck_assert_int_eq(h5out_write_frame(h, &d.f, err, sizeof err), -1);
  ck_assert_msg(strstr(err, "7 particles") && strstr(err, "8"), "%s", err);
  ck_assert_int_eq(h5out_write_frame(h, NULL, err, sizeof err), -1);
  ck_assert_int_eq(h5out_append_series(h, NULL, err, sizeof err), 0); /* no series: no-op */
  ck_assert_int_eq(h5out_close(h, "stopped", err, sizeof err), 0);
  ck_assert_int_eq(h5out_close(NULL, "stopped", err, sizeof err), 0);

  path_in_dir(path, sizeof path, "errors2.h5");
  ck_assert_int_eq(h5out_open(&h, path, "0.1.0", "{}", NP, 0, NULL, NULL, NULL, 0, err, sizeof err),
                   0);
  d.f.values = NULL;
  ck_assert_int_eq(h5out_write_frame(h, &d.f, err, sizeof err), -1);
  ck_assert_msg(strstr(err, "values") != NULL, "%s", err);
  make_small_frame(&d, 0);
  ck_assert_int_eq(h5out_write_frame(h, &d.f, err, sizeof err), 0);
  ck_assert_int_eq(h5out_close(h, "finished", err, sizeof err), 0);
  {
    sphsoil_result *r = NULL;
    ck_assert_int_eq(sphsoil_result_open(path, &r, err, sizeof err), SPHSOIL_OK);
    ck_assert_int_eq(sphsoil_result_frame_count(r), 1);
    sphsoil_result_close(r);
  }
}
END_TEST

START_TEST(test_reader_errors)
{
  char path[600], err[512];
  sphsoil_result *r = (sphsoil_result *)&path;
  double v[4 * NP + 1];
  hid_t f;

  ck_assert_int_eq(sphsoil_result_open("/nonexistent-dir/r.h5", &r, err, sizeof err),
                   SPHSOIL_ERR_IO);
  ck_assert_ptr_null(r);
  ck_assert_msg(strstr(err, "/nonexistent-dir/r.h5") && strstr(err, "No such file"), "%s", err);
  ck_assert_int_eq(sphsoil_result_open(NULL, &r, err, sizeof err), SPHSOIL_ERR_ARG);
  ck_assert_int_eq(sphsoil_result_open("x", NULL, err, sizeof err), SPHSOIL_ERR_ARG);
  sphsoil_result_close(NULL);

  /* Not HDF5 at all. */
  path_in_dir(path, sizeof path, "text.h5");
  {
    FILE *fp = fopen(path, "w");
    fputs("this is not an HDF5 file\n", fp);
    fclose(fp);
  }
  ck_assert_int_eq(sphsoil_result_open(path, &r, err, sizeof err), SPHSOIL_ERR_IO);
  ck_assert_msg(strstr(err, path) && strstr(err, "not an HDF5 file"), "%s", err);

  /* HDF5, but not a result. */
  path_in_dir(path, sizeof path, "foreign.h5");
  f = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  H5Gclose(H5Gcreate2(f, "/frames", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  H5Fclose(f);
  ck_assert_int_eq(sphsoil_result_open(path, &r, err, sizeof err), SPHSOIL_ERR_NOTFOUND);
  ck_assert_ptr_null(r);
  ck_assert_msg(strstr(err, path) && strstr(err, "sphsoil_version"), "%s", err);
  ck_assert_int_eq(xdmf_write(path, err, sizeof err), -1);
  ck_assert_msg(strstr(err, "particles"), "%s", err);

  /* A result missing a group. */
  path_in_dir(path, sizeof path, "noseries.h5");
  write_small(path, 0, "finished");
  f = H5Fopen(path, H5F_ACC_RDWR, H5P_DEFAULT);
  ck_assert_int_ge(H5Ldelete(f, "/series", H5P_DEFAULT), 0);
  H5Fclose(f);
  ck_assert_int_eq(sphsoil_result_open(path, &r, err, sizeof err), SPHSOIL_ERR_NOTFOUND);
  ck_assert_msg(strstr(err, "/series"), "%s", err);

  /* Wrong names, indices and buffer sizes on a good file. */
  path_in_dir(path, sizeof path, "reader_errors.h5");
  write_small(path, 0, "finished");
  f = H5Fopen(path, H5F_ACC_RDWR, H5P_DEFAULT); /* frame 1 loses a dataset */
  ck_assert_int_ge(H5Ldelete(f, "/frames/000001/shear_strain", H5P_DEFAULT), 0);
  {
    /* and frame 2's density is the wrong length */
    hsize_t three[1] = {3};
    double x[3] = {1, 2, 3};
    hid_t sp = H5Screate_simple(1, three, NULL), d;
    ck_assert_int_ge(H5Ldelete(f, "/frames/000002/density", H5P_DEFAULT), 0);
    d = H5Dcreate2(f, "/frames/000002/density", H5T_IEEE_F64LE, sp, H5P_DEFAULT, H5P_DEFAULT,
                   H5P_DEFAULT);
    H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, x);
    H5Dclose(d);
    H5Sclose(sp);
  }
  H5Fclose(f);
  ck_assert_int_eq(sphsoil_result_open(path, &r, err, sizeof err), SPHSOIL_OK);
  ck_assert_int_eq(sphsoil_result_read_field(r, 0, "stress", v, 4 * NP - 1), SPHSOIL_ERR_RANGE);
  ck_assert_ptr_nonnull(strstr(sphsoil_result_errmsg(r), "28"));
  ck_assert_int_eq(sphsoil_result_read_field(r, 0, "stress", v, 4 * NP + 1), SPHSOIL_OK);
  ck_assert_str_eq(sphsoil_result_errmsg(r), "");
  ck_assert_int_eq(sphsoil_result_read_field(r, 0, "pressure", v, NP), SPHSOIL_ERR_NOTFOUND);
  ck_assert_ptr_nonnull(strstr(sphsoil_result_errmsg(r), "pressure"));
  ck_assert_int_eq(sphsoil_result_read_field(r, 0, "mass", v, NP), SPHSOIL_ERR_NOTFOUND);
  ck_assert_int_eq(sphsoil_result_read_field(r, NF, "density", v, NP), SPHSOIL_ERR_RANGE);
  ck_assert_int_eq(sphsoil_result_read_field(r, 1, "shear_strain", v, NP), SPHSOIL_ERR_NOTFOUND);
  ck_assert_ptr_nonnull(strstr(sphsoil_result_errmsg(r), "/frames/000001/shear_strain"));
  ck_assert_int_eq(sphsoil_result_read_field(r, 2, "density", v, NP), SPHSOIL_ERR_HDF5);
  ck_assert_msg(strstr(sphsoil_result_errmsg(r), "/frames/000002/density holds 3 values, "
                                                 "expected 7") != NULL,
                "%s", sphsoil_result_errmsg(r));
  ck_assert_int_eq(sphsoil_result_read_field(r, 0, NULL, v, NP), SPHSOIL_ERR_ARG);
  ck_assert_int_eq(sphsoil_result_read_field(NULL, 0, "density", v, NP), SPHSOIL_ERR_ARG);
  ck_assert_int_eq(sphsoil_result_read_series(r, "volume", v, NP), SPHSOIL_ERR_NOTFOUND);
  ck_assert_ptr_nonnull(strstr(sphsoil_result_errmsg(r), "volume"));
  ck_assert_int_eq(sphsoil_result_read_series(r, "time", v, 2), SPHSOIL_ERR_RANGE);
  ck_assert_int_eq(sphsoil_result_frame_time(r, 99, NULL, NULL), SPHSOIL_ERR_RANGE);
  ck_assert_int_eq(sphsoil_result_frame_time(r, 1, NULL, NULL), SPHSOIL_OK);
  sphsoil_result_close(r);
  /* The sidecar of the damaged file leaves out what is missing. */
  ck_assert_int_eq(xdmf_write(path, err, sizeof err), 0);
  {
    char *xmf = xdmf_path(path);
    xdmf_stats st;
    walk_xdmf(xmf, path, &st);
    ck_assert_int_eq(st.grids, NF);
    ck_assert_int_eq(st.attributes[0], 12);
    ck_assert_int_eq(st.attributes[1], 11); /* no shear_strain */
    ck_assert_int_eq(st.attributes[2], 11); /* no density */
    free(xmf);
  }
  ck_assert_str_eq(sphsoil_result_errmsg(NULL), "no result handle");
  ck_assert_int_eq(sphsoil_result_frame_count(NULL), 0);
}
END_TEST

START_TEST(test_library_never_prints)
{
  /* Provoke HDF5 failures with stderr redirected: nothing may appear. */
  char path[600], err[512], logp[600];
  sphsoil_result *r = NULL;
  h5out *h = NULL;
  int saved, fd;
  struct stat sb;
  path_in_dir(logp, sizeof logp, "stderr.log");
  fflush(stderr);
  saved = dup(2);
  fd = open(logp, O_WRONLY | O_CREAT | O_TRUNC, 0644);
  ck_assert_int_ge(fd, 0);
  dup2(fd, 2);
  close(fd);
  h5out_open(&h, "/nonexistent-dir/a.h5", "0.1.0", "{}", 1, 0, NULL, NULL, NULL, 0, err,
             sizeof err);
  path_in_dir(path, sizeof path, "foreign2.h5");
  {
    hid_t f = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    H5Fclose(f);
  }
  sphsoil_result_open(path, &r, err, sizeof err);
  xdmf_write(path, err, sizeof err);
  path_in_dir(path, sizeof path, "never_prints.h5");
  write_small(path, 0, "finished");
  sphsoil_result_open(path, &r, err, sizeof err);
  {
    double v[NP];
    sphsoil_result_read_field(r, 0, "density", v, NP);
    sphsoil_result_read_series(r, "nope", v, NP);
  }
  sphsoil_result_close(r);
  fflush(stderr);
  dup2(saved, 2);
  close(saved);
  ck_assert_int_eq(stat(logp, &sb), 0);
  ck_assert_msg(sb.st_size == 0, "the library printed %lld bytes to stderr", (long long)sb.st_size);
  /* The caller's HDF5 error printing is restored afterwards. */
  {
    H5E_auto2_t func = NULL;
    void *data = NULL;
    H5Eget_auto2(H5E_DEFAULT, &func, &data);
    ck_assert(func != NULL);
  }
}
END_TEST

/* ------------------------------------------------------------------ */
/* Frame write bandwidth at N = 1e5 (SPHSOIL_BENCH_OUTPUT=1 only). */

static double now_s(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void bench_frames(int float32)
{
  const size_t n = 100000;
  const int nframes = 20;
  char path[600], err[512];
  double *pos = malloc(2 * n * sizeof *pos), *vel = malloc(2 * n * sizeof *vel);
  double *disp = malloc(2 * n * sizeof *disp), *stress = malloc(4 * n * sizeof *stress);
  double *rho = malloc(n * sizeof *rho), *kappa = malloc(n * sizeof *kappa);
  double *gamma = malloc(n * sizeof *gamma);
  int *mat = malloc(n * sizeof *mat), *kind = malloc(n * sizeof *kind);
  double *values = malloc(17 * n * sizeof *values);
  frame_data d;
  h5out *h = NULL;
  double t0, t1, t2, bytes;
  int k;
  snprintf(path, sizeof path, "%s/bench%s.h5", g_dir, float32 ? "32" : "64");
  make_frame(&d, 0, n, pos, vel, disp, stress, rho, kappa, gamma, mat, kind, values);
  ck_assert_int_eq(
      h5out_open(&h, path, "0.1.0", "{}", n, 0, NULL, NULL, NULL, float32, err, sizeof err), 0);
  t0 = now_s();
  for (k = 0; k < nframes; k++) {
    d.f.time = 0.01 * k;
    ck_assert_int_eq(h5out_write_frame(h, &d.f, err, sizeof err), 0);
  }
  ck_assert_int_eq(h5out_flush(h, err, sizeof err), 0);
  t1 = now_s();
  ck_assert_int_eq(h5out_close(h, "finished", err, sizeof err), 0);
  t2 = now_s();
  bytes = (double)nframes * (double)n * (13.0 * (float32 ? 4 : 8) + 2.0 * 4);
  fprintf(stderr,
          "frame write, N = %zu, %s: %d frames, %.1f MB in %.3f s = %.0f MB/s "
          "(%.1f ms per frame); close + XDMF %.3f s\n",
          n, float32 ? "float32" : "float64", nframes, bytes / 1e6, t1 - t0,
          bytes / 1e6 / (t1 - t0), 1e3 * (t1 - t0) / nframes, t2 - t1);
  {
    /* fsync: what reaching the disk costs (page cache excluded). */
    int fd = open(path, O_RDONLY);
    double t3 = now_s();
    fsync(fd);
    close(fd);
    fprintf(stderr, "  fsync of the %.1f MB file: %.3f s\n", bytes / 1e6, now_s() - t3);
  }
  unlink(path);
  free(pos);
  free(vel);
  free(disp);
  free(stress);
  free(rho);
  free(kappa);
  free(gamma);
  free(mat);
  free(kind);
  free(values);
}

START_TEST(test_bench_frames)
{
  bench_frames(0);
  bench_frames(1);
}
END_TEST

/* ------------------------------------------------------------------ */

static Suite *output_suite(void)
{
  Suite *s = suite_create("output");
  TCase *tc = tcase_create("core");
  tcase_set_timeout(tc, 60);
  tcase_add_test(tc, test_roundtrip);
  tcase_add_test(tc, test_float32_frames);
  tcase_add_test(tc, test_large_case_json);
  tcase_add_test(tc, test_no_frames);
  tcase_add_test(tc, test_series_blocks);
  tcase_add_test(tc, test_read_while_writing);
  tcase_add_test(tc, test_regenerate_xdmf);
  tcase_add_test(tc, test_writer_errors);
  tcase_add_test(tc, test_reader_errors);
  tcase_add_test(tc, test_library_never_prints);
  suite_add_tcase(s, tc);
  if (getenv("SPHSOIL_BENCH_OUTPUT")) {
    TCase *tb = tcase_create("bench");
    tcase_set_timeout(tb, 300);
    tcase_add_test(tb, test_bench_frames);
    suite_add_tcase(s, tb);
  }
  return s;
}

static void remove_dir(const char *dir)
{
  char cmd[700];
  /* Only our own mkdtemp directory. */
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
  if (system(cmd) != 0) {
    /* leave it */
  }
}

int main(int argc, char **argv)
{
  int failed;
  const char *keep = getenv("SPHSOIL_TEST_KEEP");
  if (argc == 4 && strcmp(argv[1], "--read-running") == 0) {
    char msg[600];
    int rc = read_running(argv[2], strtod(argv[3], NULL), msg, sizeof msg);
    if (rc)
      fprintf(stderr, "reader in another process: %s\n", msg);
    return rc;
  }
  if (keep && keep[0]) {
    snprintf(g_dir, sizeof g_dir, "%s", keep);
    if (mkdir(g_dir, 0755) != 0 && errno != EEXIST) {
      fprintf(stderr, "cannot create %s: %s\n", g_dir, strerror(errno));
      return 1;
    }
  } else {
    const char *tmp = getenv("TMPDIR");
    snprintf(g_dir, sizeof g_dir, "%s/test_output.XXXXXX", tmp && tmp[0] ? tmp : "/tmp");
    if (!mkdtemp(g_dir)) {
      fprintf(stderr, "mkdtemp: %s\n", strerror(errno));
      return 1;
    }
  }
  failed = tu_run_suite(output_suite());
  if (!(keep && keep[0]))
    remove_dir(g_dir);
  return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
