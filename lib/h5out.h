/*
 * h5out.h -- streaming HDF5 result writer and XDMF sidecar (internal).
 *
 * Layout (docs/design.md section 5):
 *   /                 attributes sphsoil_version, case (effective JSON),
 *                     stop_reason ("running" until closed), particles,
 *                     schema_version, units
 *   /series/<name>    1-D float64, extendible, one entry per record
 *   /frames/<000000>  attributes time, step, stage; datasets
 *                     position (N x 2), velocity (N x 2), displacement (N x 2),
 *                     stress (N x 4: xx yy zz xy), density (N),
 *                     plastic_strain (N), shear_strain (N), material (N),
 *                     kind (N)
 * The writer knows nothing of the solver: it is handed arrays in case order.
 */
#ifndef SPHSOIL_H5OUT_H
#define SPHSOIL_H5OUT_H

#include <stddef.h>

typedef struct h5out h5out;

/* One frame, every array in case order, n particles. */
typedef struct h5out_frame {
  double time;
  long step;
  int stage;
  size_t n;
  const double *position;       /* 2n */
  const double *velocity;       /* 2n */
  const double *displacement;   /* 2n */
  const double *stress;         /* 4n */
  const double *density;        /* n */
  const double *plastic_strain; /* n */
  const double *shear_strain;   /* n */
  const int *material;          /* n */
  const int *kind;              /* n */
} h5out_frame;

/* Create the file (truncating), write the root attributes and create the
 * series datasets.  float32_frames: store frame fields as float32.
 * Returns 0, or -1 with a message in err. */
int h5out_open(h5out **out, const char *path, const char *version, const char *case_json,
               size_t nparticles, size_t nseries, const char *const *series_names,
               int float32_frames, char *err, size_t errlen);

/* Append one row (nseries values) to the series.  0 or -1. */
int h5out_append_series(h5out *h, const double *row, char *err, size_t errlen);

/* Write a frame group.  0 or -1. */
int h5out_write_frame(h5out *h, const h5out_frame *f, char *err, size_t errlen);

/* Flush to disk (so that a crash later leaves what was written).  0 or -1. */
int h5out_flush(h5out *h, char *err, size_t errlen);

/* Write (or overwrite) a string attribute on the root group.  0 or -1. */
int h5out_set_root_attr(h5out *h, const char *name, const char *value, char *err, size_t errlen);

/* Set the stop_reason attribute, close the file and write the XDMF
 * sidecar (path with .h5 replaced by .xmf, or .xmf appended).  h is freed
 * even on failure.  0 or -1. */
int h5out_close(h5out *h, const char *stop_reason, char *err, size_t errlen);

/* The sidecar path for an HDF5 path (caller frees). */
char *h5out_xdmf_path(const char *h5path);

/* Write the XDMF sidecar for an existing result file (also done by
 * h5out_close), from the frames the file holds.  A file without frames
 * gets no sidecar (ParaView cannot open an empty one) and a stale one is
 * removed; h5out_open removes the sidecar of an earlier run too.  0 or -1. */
int h5out_write_xdmf(const char *h5path, char *err, size_t errlen);

#endif
