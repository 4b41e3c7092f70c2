/*
 * fields.h -- the table of particle fields (internal).
 *
 * One row per field: name, components, units, description, whether the
 * frames of a result store it, and where its values come from.  Everything
 * that names a field reads this table: the frame writer (h5out.c), the
 * XDMF sidecar (xdmf.c), sphsoil_sim_get_field / set_field (sim.c), the
 * result reader (result.c) and, through the public sphsoil_field_*
 * functions, the plot program and the service.  Adding a field is one row
 * here (plus an accessor when it is not a copy of a particle array).
 *
 * Values are handed out in case order (particle id order), n x components
 * doubles, components interleaved per particle.  Frames store the fields
 * flagged FIELD_STORED, in table order (docs/design.md section 5).
 */
#ifndef SPHSOIL_FIELDS_H
#define SPHSOIL_FIELDS_H

#include <stddef.h>

struct particles; /* sim.h */

#define FIELD_MAX_COMPONENTS 4

enum {
  FIELD_STORED = 1u << 0,   /* in every frame of a result */
  FIELD_INT32 = 1u << 1,    /* stored as int32 (an index or a flag) */
  FIELD_SETTABLE = 1u << 2, /* sphsoil_sim_set_field may overwrite it */
  FIELD_SOIL_ONLY = 1u << 3 /* set on soil particles only: imposed ones keep their motion */
};

/* Derived values into out (case order, n x components). */
typedef void (*field_fill_fn)(const struct particles *p, double *out);

typedef struct field_def {
  const char *name;
  int components;
  unsigned flags; /* FIELD_* */
  const char *units;
  const char *description;
  const char *component[FIELD_MAX_COMPONENTS]; /* "x", "xx", ...; NULL for a scalar */
  /* Source: a double array of struct particles (its offsetof), copied as
   * is, when fill is NULL; otherwise fill computes the values. */
  size_t array;
  field_fill_fn fill;
} field_def;

extern const field_def field_table[];
extern const size_t field_count;

/* The row of a field by name, NULL if unknown. */
const field_def *field_find(const char *name);

/* Values per particle of one frame: the components of the stored fields
 * summed (a frame is n x this many doubles, field after field). */
size_t field_frame_width(void);

/* Fill out (n x f->components, case order) from the particles. */
void field_get(const field_def *f, const struct particles *p, double *out);

/* Overwrite a settable field from in (case order).  Only for rows flagged
 * FIELD_SETTABLE (their values come from a particle array). */
void field_set(const field_def *f, struct particles *p, const double *in);

/* "velocity, stress, plastic_strain": the names of the fields with all of
 * the flags in mask, comma separated, into buf. */
void field_list(unsigned mask, char *buf, size_t len);

#endif
