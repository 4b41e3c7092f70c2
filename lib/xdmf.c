/*
 * xdmf.c -- the XDMF sidecar of a result file, generated from the field
 * table (fields.h).
 *
 * XDMF 2 (Version="2.0"): one temporal collection, one Uniform grid per
 * frame with <Time>, a Polyvertex topology over the N particles and XY
 * geometry.  The heavy data stays in the HDF5 file, referenced by its base
 * name so that the pair can be moved together.  How each stored field is
 * described, and what ParaView 5.11 makes of it (checked with
 * scripts/check_xdmf.py):
 *
 *  - Topology: the connectivity 0..N-1 is the dataset /xdmf_connectivity.
 *    The Xdmf2 reader ("XDMF Reader") makes the N vertex cells without it,
 *    the Xdmf3 readers make none, and ParaView then draws nothing.
 *  - position is the Geometry.
 *  - Two components (velocity, displacement): AttributeType "Vector".  The
 *    Xdmf2 reader pads 2-component vectors to 3 with z = 0
 *    (vtkXdmfHeavyData::ReadAttribute), so glyphs work; the Xdmf3 readers
 *    keep 2 components (colouring by magnitude or component works).
 *  - More components (stress: xx yy zz xy): AttributeType "Matrix" on the
 *    whole dataset, which gives a 4-component array "stress" in every
 *    reader, and one Scalar per component (stress_xx ... stress_xy), each a
 *    HyperSlab DataItem (start, stride, count) of the same dataset.  The
 *    Xdmf3 readers of ParaView 5.11 cannot read HyperSlab (or Function)
 *    items: they ask for the array type before reading, and a reference
 *    item has none until read, so they skip these with the message
 *    "Skipping unrecognized array type [None]"; "stress" has the values.
 *    pvpython's OpenDataFile picks Xdmf3ReaderS for .xmf: choose "XDMF
 *    Reader" to get the named components.
 *  - One component (density, plastic_strain, ...): Scalars.
 *
 * The frame list, times and dataset shapes and types are read from the
 * HDF5 file itself.  The sidecar is written to OUT.xmf.tmp and renamed, so
 * readers never see half a file.
 */
#include "xdmf.h"

#include "fields.h"
#include "h5util.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <hdf5.h>

/* The stored field that places the particles. */
#define GEOMETRY_FIELD "position"

char *xdmf_path(const char *h5path)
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
    const char *rep = NULL;
    switch (*p) {
    case '&': rep = "&amp;"; break;
    case '<': rep = "&lt;"; break;
    case '>': rep = "&gt;"; break;
    case '"': rep = "&quot;"; break;
    case '\'': rep = "&apos;"; break;
    default: *q++ = *p;
    }
    if (rep) {
      memcpy(q, rep, strlen(rep));
      q += strlen(rep);
    }
  }
  *q = '\0';
  return out;
}

/* ---- probing the datasets ------------------------------------------------ */

typedef struct xdmf_item {
  int present;
  int rank;
  unsigned long long dims[2];
  const char *number_type; /* "Float", "Int" or "UInt" */
  int precision;
} xdmf_item;

/* Shape and type of dataset grp/name: 1 usable, 0 missing, -1 otherwise. */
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

/* ---- writing one grid ------------------------------------------------------ */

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

/* The attribute(s) of one stored field: Scalar, Vector, or Matrix and a
 * Scalar per component (see the top of the file). */
static void xdmf_field(FILE *fp, const field_def *f, const xdmf_item *it, const char *file,
                       const char *frame)
{
  const char *type = f->components == 2 ? "Vector" : "Matrix";
  char aname[96];
  if (f->components == 1) {
    xdmf_scalar(fp, f->name, it, -1, file, frame, f->name);
    return;
  }
  fprintf(fp, "      <Attribute Name=\"%s\" AttributeType=\"%s\" Center=\"Node\">\n", f->name,
          type);
  xdmf_heavy(fp, "        ", it, file, frame, f->name);
  fprintf(fp, "      </Attribute>\n");
  if (f->components == 2)
    return;
  for (int c = 0; c < f->components; c++) {
    snprintf(aname, sizeof aname, "%s_%s", f->name, f->component[c]);
    xdmf_scalar(fp, aname, it, c, file, frame, f->name);
  }
}

static void xdmf_topology(FILE *fp, unsigned long long n, const xdmf_item *conn, const char *file)
{
  if (conn && conn->present) {
    fprintf(fp,
            "      <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"%llu\" "
            "NodesPerElement=\"1\">\n",
            n);
    fprintf(fp,
            "        <DataItem Dimensions=\"%llu\" NumberType=\"%s\" Precision=\"%d\" "
            "Format=\"HDF\">%s:%s</DataItem>\n",
            conn->dims[0], conn->number_type, conn->precision, file, H5UTIL_CONNECTIVITY);
    fprintf(fp, "      </Topology>\n");
  } else {
    fprintf(fp,
            "      <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"%llu\" "
            "NodesPerElement=\"1\"/>\n",
            n);
  }
}

/* Where the sidecar is written, and what it reads. */
typedef struct xdmf_job {
  const char *h5path;
  hid_t file;
  unsigned long long n; /* particles */
  char **frames;        /* frame group names */
  size_t nframes;
  xdmf_item conn;
  char *fname; /* the HDF5 file's base name, XML-escaped */
  char *err;
  size_t errlen;
} xdmf_job;

/* One frame's grid.  Datasets that are missing or of the wrong shape are
 * left out (a frame without a usable position or time altogether), so that
 * a sidecar can be made for any result, even a damaged one.  Returns 1 when
 * the grid was written, 0 when the frame was left out, -1 on failure. */
static int xdmf_frame(FILE *fp, const xdmf_job *j, const char *frame)
{
  char gpath[64];
  xdmf_item *items;
  const field_def *geom = field_find(GEOMETRY_FIELD);
  double time = 0.0;
  hid_t g;
  size_t i, ig = (size_t)(geom - field_table);

  snprintf(gpath, sizeof gpath, "/frames/%s", frame);
  g = H5Gopen2(j->file, gpath, H5P_DEFAULT);
  if (g < 0) {
    h5util_set_h5err(j->err, j->errlen, "cannot open group", j->h5path, gpath);
    return -1;
  }
  if (h5util_read_double_attr(g, "time", &time) < 0) {
    H5Eclear2(H5E_DEFAULT);
    H5Gclose(g);
    return 0;
  }
  items = calloc(field_count, sizeof *items);
  if (!items) {
    H5Gclose(g);
    h5util_set_err(j->err, j->errlen, "%s: out of memory", j->h5path);
    return -1;
  }
  for (i = 0; i < field_count; i++) {
    const field_def *f = &field_table[i];
    if (!(f->flags & FIELD_STORED) || probe_dataset(g, f->name, &items[i]) <= 0 ||
        items[i].dims[0] != j->n || items[i].dims[1] != (unsigned long long)f->components)
      items[i].present = 0;
  }
  H5Eclear2(H5E_DEFAULT);
  H5Gclose(g);
  if (!items[ig].present || strcmp(items[ig].number_type, "Float") != 0) {
    free(items);
    return 0;
  }

  fprintf(fp, "    <Grid Name=\"frame_%s\" GridType=\"Uniform\">\n", frame);
  fprintf(fp, "      <Time Value=\"%.17g\"/>\n", time);
  xdmf_topology(fp, j->n, &j->conn, j->fname);
  fprintf(fp, "      <Geometry GeometryType=\"XY\">\n");
  xdmf_heavy(fp, "        ", &items[ig], j->fname, frame, geom->name);
  fprintf(fp, "      </Geometry>\n");
  for (i = 0; i < field_count; i++)
    if (i != ig && items[i].present)
      xdmf_field(fp, &field_table[i], &items[i], j->fname, frame);
  fprintf(fp, "    </Grid>\n");
  free(items);
  return 1;
}

/* Comment text: "--" may not appear inside an XML comment. */
static void comment_text(FILE *fp, const char *s)
{
  for (; *s; s++) {
    fputc(*s, fp);
    if (s[0] == '-' && s[1] == '-')
      fputc(' ', fp);
  }
}

/* The XML declaration, a comment listing the fields, and the collection's
 * opening tags. */
static void xdmf_header(FILE *fp, const char *fname)
{
  fprintf(fp, "<?xml version=\"1.0\" ?>\n"
              "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
              "<!-- libsphsoil result ");
  comment_text(fp, fname);
  fprintf(fp, ": particles with fields, one grid per frame.\n");
  for (size_t i = 0; i < field_count; i++) {
    const field_def *f = &field_table[i];
    if (!(f->flags & FIELD_STORED))
      continue;
    fprintf(fp, "     %s (%s): ", f->name, f->units);
    comment_text(fp, f->description);
    if (!strcmp(f->name, GEOMETRY_FIELD))
      fprintf(fp, "; the geometry");
    else if (f->components == 2)
      fprintf(fp, "; a vector");
    else if (f->components > 2)
      fprintf(fp, "; a %d-component matrix, and the scalars %s_%s ... %s_%s", f->components,
              f->name, f->component[0], f->name, f->component[f->components - 1]);
    fprintf(fp, "\n");
  }
  fprintf(fp, "     ParaView's \"XDMF Reader\" reads the one-component scalars of a matrix\n"
              "     (the Xdmf3 readers skip them). -->\n"
              "<Xdmf Version=\"2.0\">\n"
              "  <Domain>\n"
              "  <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n");
}

/* ---- the file as a whole ------------------------------------------------------ */

/* Open the result and list its frames and connectivity.  0 or -1. */
static int xdmf_read_source(xdmf_job *j)
{
  int unlocked = 0;
  long long np = 0;
  char detail[512];
  j->file = h5util_open_read(j->h5path, &unlocked, detail, sizeof detail);
  if (j->file < 0) {
    h5util_set_err(j->err, j->errlen, "cannot open %s for the XDMF sidecar%s%s", j->h5path,
                   detail[0] ? ": " : "", detail);
    return -1;
  }
  if (h5util_read_llong_attr(j->file, "particles", &np) < 0 || np < 0) {
    H5Eclear2(H5E_DEFAULT);
    h5util_set_err(j->err, j->errlen, "%s: not a libsphsoil result (no root attribute particles)",
                   j->h5path);
    return -1;
  }
  j->n = (unsigned long long)np;
  switch (h5util_list_group(j->file, "/frames", 0, &j->frames, &j->nframes)) {
  case 0: break;
  case 1:
    h5util_set_err(j->err, j->errlen, "%s: not a libsphsoil result (no group /frames)", j->h5path);
    return -1;
  case -2: h5util_set_err(j->err, j->errlen, "%s: out of memory", j->h5path); return -1;
  default:
    h5util_set_h5err(j->err, j->errlen, "cannot list group", j->h5path, "/frames");
    return -1;
  }
  j->nframes = h5util_keep_frame_names(j->frames, j->nframes);
  /* Results written before the connectivity existed get none (Xdmf2 copes). */
  if (probe_dataset(j->file, H5UTIL_CONNECTIVITY, &j->conn) <= 0 || j->conn.rank != 1 ||
      j->conn.dims[0] != j->n || strcmp(j->conn.number_type, "Float") == 0)
    j->conn.present = 0;
  H5Eclear2(H5E_DEFAULT);
  return 0;
}

/* Write the whole sidecar to tmp.  Returns the number of grids written, or
 * -1 with the message set. */
static long xdmf_write_tmp(const xdmf_job *j, const char *tmp)
{
  long written = 0;
  FILE *fp = fopen(tmp, "w");
  if (!fp) {
    h5util_set_err(j->err, j->errlen, "cannot write XDMF sidecar %s: %s", tmp, strerror(errno));
    return -1;
  }
  xdmf_header(fp, j->fname);
  for (size_t i = 0; i < j->nframes; i++) {
    int w = xdmf_frame(fp, j, j->frames[i]);
    if (w < 0) {
      fclose(fp);
      return -1;
    }
    written += w;
  }
  fprintf(fp, "  </Grid>\n  </Domain>\n</Xdmf>\n");
  if (ferror(fp)) {
    h5util_set_err(j->err, j->errlen, "cannot write XDMF sidecar %s: %s", tmp, strerror(errno));
    fclose(fp);
    return -1;
  }
  if (fclose(fp) != 0) {
    h5util_set_err(j->err, j->errlen, "cannot write XDMF sidecar %s: %s", tmp, strerror(errno));
    return -1;
  }
  return written;
}

/* Nothing to show, and ParaView 5.11's readers crash on an empty collection
 * or domain (and on a grid of zero points): no sidecar.  One left from an
 * earlier run of the same name would describe frames this file does not
 * have, so it goes.  0 or -1. */
static int remove_stale(const char *xmf, char *err, size_t errlen)
{
  if (remove(xmf) != 0 && errno != ENOENT) {
    h5util_set_err(err, errlen, "cannot remove the stale XDMF sidecar %s: %s", xmf,
                   strerror(errno));
    return -1;
  }
  return 0;
}

int xdmf_write(const char *h5path, char *err, size_t errlen)
{
  h5util_quiet q;
  xdmf_job j;
  int rc = -1;
  char *xmf = NULL, *tmp = NULL;
  const char *base;

  if (err && errlen)
    err[0] = '\0';
  if (!h5path || !h5path[0]) {
    h5util_set_err(err, errlen, "xdmf_write: empty path");
    return -1;
  }
  memset(&j, 0, sizeof j);
  j.file = H5I_INVALID_HID;
  j.h5path = h5path;
  j.err = err;
  j.errlen = errlen;
  h5util_quiet_begin(&q);
  if (xdmf_read_source(&j) < 0)
    goto done;
  xmf = xdmf_path(h5path);
  base = strrchr(h5path, '/');
  j.fname = xml_escape(base ? base + 1 : h5path);
  tmp = xmf ? malloc(strlen(xmf) + 5) : NULL;
  if (!xmf || !tmp || !j.fname) {
    h5util_set_err(err, errlen, "%s: out of memory", h5path);
    goto done;
  }
  if (j.nframes == 0) {
    rc = remove_stale(xmf, err, errlen);
    goto done;
  }
  sprintf(tmp, "%s.tmp", xmf);
  const long written = xdmf_write_tmp(&j, tmp);
  if (written < 0) {
    remove(tmp);
  } else if (written == 0) { /* every frame was unusable: as for no frames */
    remove(tmp);
    rc = remove_stale(xmf, err, errlen);
  } else if (rename(tmp, xmf) != 0) {
    h5util_set_err(err, errlen, "cannot rename %s to %s: %s", tmp, xmf, strerror(errno));
    remove(tmp);
  } else {
    rc = 0;
  }
done:
  if (j.file >= 0)
    H5Fclose(j.file);
  H5Eclear2(H5E_DEFAULT);
  h5util_quiet_end(&q);
  h5util_free_names(j.frames, j.nframes);
  free(j.fname);
  free(tmp);
  free(xmf);
  return rc;
}
