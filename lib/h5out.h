/*
 * h5out.h -- streaming HDF5 result writer (internal).
 *
 * Layout (docs/design.md section 5):
 *   /                 attributes sphsoil_version, case (effective JSON),
 *                     stop_reason ("running" until closed), particles,
 *                     schema_version, units
 *   /series/<name>    1-D float64, extendible, one entry per record
 *   /frames/<000000>  attributes time, step, stage; one dataset per stored
 *                     field of fields.h (N x components, N when 1), with
 *                     attributes units and description
 * The writer knows nothing of the solver: it is handed arrays in case order.
 */
#ifndef SPHSOIL_H5OUT_H
#define SPHSOIL_H5OUT_H

#include <stddef.h>

typedef struct h5out h5out;

/* One frame: the fields flagged FIELD_STORED in fields.h, in table order,
 * one after the other in values, each n x components doubles in case
 * order (n x field_frame_width() in all).  Integer fields (FIELD_INT32)
 * hold whole numbers and are stored as int32. */
typedef struct h5out_frame {
  double time;
  long step;
  int stage;
  size_t n;
  const double *values;
} h5out_frame;

/* Create the file (truncating), write the root attributes and create the
 * series datasets: series_names[i] with the attributes units and
 * description from series_units[i] and series_descriptions[i] (either
 * array, or an entry, may be NULL: no attribute).  float32_frames: store
 * frame fields as float32.  Returns 0, or -1 with a message in err. */
int h5out_open(h5out **out, const char *path, const char *version, const char *case_json,
               size_t nparticles, size_t nseries, const char *const *series_names,
               const char *const *series_units, const char *const *series_descriptions,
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
 * sidecar (xdmf.h: path with .h5 replaced by .xmf, or .xmf appended).  h is freed
 * even on failure.  0 or -1. */
int h5out_close(h5out *h, const char *stop_reason, char *err, size_t errlen);

/* ---- checkpoints and resume (lib/checkpoint.c) ---- */

/* Frames written so far; the file's path. */
size_t h5out_frame_count(const h5out *h);
const char *h5out_path(const h5out *h);
/* h5out_flush, then fsync the file: what was written survives a crash of
 * the machine, not only of the process.  0 or -1. */
int h5out_sync(h5out *h, char *err, size_t errlen);
/* Copy frames 000000 .. nframes-1 of the result file `from` into h (just
 * opened, no frame written yet), checking that none is later than step
 * max_step.  0, or -1 naming the file and the frame. */
int h5out_copy_frames(h5out *h, const char *from, size_t nframes, long max_step, char *err,
                      size_t errlen);
/* Sync h and give its file the name path (rename(2), then fsync of the
 * directory), removing the sidecar of that name.  0 or -1. */
int h5out_rename(h5out *h, const char *path, char *err, size_t errlen);
/* fsync the directory of path.  0 or -1. */
int h5out_sync_dir(const char *path);

#endif
