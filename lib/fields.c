/*
 * fields.c -- the table of particle fields and its accessors (see
 * fields.h), and the public sphsoil_field_* functions that list it.
 */
#include "fields.h"

#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "sim.h"

/* ---- accessors of the derived fields ------------------------------------ */

/* Max shear strain of the accumulated strain (tensor components):
 * sqrt((exx - eyy)^2 + 4 exy^2), the diameter of Mohr's circle of strain. */
static void fill_shear_strain(const particles *p, double *out)
{
  for (size_t a = 0; a < p->n; a++) {
    const double *e = p->eps + 3 * a;
    out[p->id[a]] = sqrt((e[0] - e[1]) * (e[0] - e[1]) + 4.0 * e[2] * e[2]);
  }
}

static void fill_material(const particles *p, double *out)
{
  for (size_t a = 0; a < p->n; a++)
    out[p->id[a]] = p->mat[a];
}

static void fill_kind(const particles *p, double *out)
{
  for (size_t a = 0; a < p->n; a++)
    out[p->id[a]] = p->kind[a];
}

static void fill_body(const particles *p, double *out)
{
  for (size_t a = 0; a < p->n; a++)
    out[p->id[a]] = p->body[a];
}

static void fill_failed(const particles *p, double *out)
{
  for (size_t a = 0; a < p->n; a++)
    out[p->id[a]] = (p->flags[a] & MAT_FLAG_FAILED) ? 1.0 : 0.0;
}

static void fill_cracked(const particles *p, double *out)
{
  for (size_t a = 0; a < p->n; a++)
    out[p->id[a]] = (p->flags[a] & MAT_FLAG_CRACKED) ? 1.0 : 0.0;
}

/* ---- the table ------------------------------------------------------------ */

#define ARRAY(member) offsetof(particles, member), NULL
#define DERIVED(fn) 0, fn

/* The stored fields first, in the order of docs/design.md section 5; the
 * units and descriptions of these are the frame datasets' attributes. */
/* clang-format off */
const field_def field_table[] = {
  {"position", 2, FIELD_STORED, "m", "x y",
   {"x", "y"}, ARRAY(pos)},
  {"velocity", 2, FIELD_STORED | FIELD_SETTABLE | FIELD_SOIL_ONLY, "m/s", "x y",
   {"x", "y"}, ARRAY(vel)},
  {"displacement", 2, FIELD_STORED, "m",
   "x y, from the start of the run or of the last stage that reset it",
   {"x", "y"}, ARRAY(disp)},
  {"stress", 4, FIELD_STORED | FIELD_SETTABLE, "Pa", "xx yy zz xy, tension positive",
   {"xx", "yy", "zz", "xy"}, ARRAY(sig)},
  {"density", 1, FIELD_STORED, "kg/m^3", "mass density",
   {NULL}, ARRAY(rho)},
  {"plastic_strain", 1, FIELD_STORED | FIELD_SETTABLE, "1", "accumulated plastic shear strain kappa = sum (deps_p1 - deps_p3)",
   {NULL}, ARRAY(kappa)},
  {"shear_strain", 1, FIELD_STORED, "1", "max shear strain of the accumulated strain",
   {NULL}, DERIVED(fill_shear_strain)},
  {"material", 1, FIELD_STORED | FIELD_INT32, "1", "index into the case's materials",
   {NULL}, DERIVED(fill_material)},
  {"kind", 1, FIELD_STORED | FIELD_INT32, "1", "0 soil, 1 fixed, 2 prescribed",
   {NULL}, DERIVED(fill_kind)},
  {"strain", 3, 0, "1", "accumulated strain xx yy xy (tensor components), since the last reset",
   {"xx", "yy", "xy"}, ARRAY(eps)},
  {"mass", 1, 0, "kg/m", "mass per m of thickness",
   {NULL}, ARRAY(mass)},
  {"volume", 1, 0, "m^3/m", "V0 det F, the particle's volume (consistent formulation)",
   {NULL}, ARRAY(vol)},
  {"body", 1, 0, "1", "index into the case's bodies",
   {NULL}, DERIVED(fill_body)},
  {"failed", 1, 0, "1", "1 once the particle has reached the failure criterion, else 0",
   {NULL}, DERIVED(fill_failed)},
  {"acceleration", 2, 0, "m/s^2", "x y, total",
   {"x", "y"}, ARRAY(acc)},
  {"velocity_gradient", 4, 0, "1/s", "dv_i/dx_j: xx xy yx yy",
   {"xx", "xy", "yx", "yy"}, ARRAY(L)},
  {"cracked", 1, 0, "1", "1 once the particle has been on the tension cut-off, else 0",
   {NULL}, DERIVED(fill_cracked)},
};
/* clang-format on */
const size_t field_count = sizeof field_table / sizeof field_table[0];

#undef ARRAY
#undef DERIVED

const field_def *field_find(const char *name)
{
  if (!name)
    return NULL;
  for (size_t i = 0; i < field_count; i++)
    if (strcmp(field_table[i].name, name) == 0)
      return &field_table[i];
  return NULL;
}

size_t field_frame_width(void)
{
  size_t w = 0;
  for (size_t i = 0; i < field_count; i++)
    if (field_table[i].flags & FIELD_STORED)
      w += (size_t)field_table[i].components;
  return w;
}

static double *array_of(const field_def *f, const particles *p)
{
  double *a;
  memcpy(&a, (const char *)p + f->array, sizeof a);
  return a;
}

void field_get(const field_def *f, const particles *p, double *out)
{
  if (f->fill) {
    f->fill(p, out);
    return;
  }
  const size_t k = (size_t)f->components;
  const double *src = array_of(f, p);
  for (size_t a = 0; a < p->n; a++)
    memcpy(out + k * p->id[a], src + k * a, k * sizeof *out);
}

void field_set(const field_def *f, particles *p, const double *in)
{
  const size_t k = (size_t)f->components;
  double *dst = array_of(f, p);
  for (size_t a = 0; a < p->n; a++) {
    if ((f->flags & FIELD_SOIL_ONLY) && p->kind[a] != KIND_SOIL)
      continue;
    memcpy(dst + k * a, in + k * p->id[a], k * sizeof *dst);
  }
}

void field_list(unsigned mask, char *buf, size_t len)
{
  size_t used = 0;
  if (!buf || len == 0)
    return;
  buf[0] = '\0';
  for (size_t i = 0; i < field_count && used + 1 < len; i++)
    if ((field_table[i].flags & mask) == mask)
      used +=
          (size_t)snprintf(buf + used, len - used, "%s%s", used ? ", " : "", field_table[i].name);
}

/* ---- public --------------------------------------------------------------- */

size_t sphsoil_field_count(void)
{
  return field_count;
}

const char *sphsoil_field_name(size_t i)
{
  return i < field_count ? field_table[i].name : NULL;
}

int sphsoil_field_components(const char *name)
{
  const field_def *f = field_find(name);
  return f ? f->components : 0;
}

const char *sphsoil_field_units(const char *name)
{
  const field_def *f = field_find(name);
  return f ? f->units : NULL;
}

const char *sphsoil_field_description(const char *name)
{
  const field_def *f = field_find(name);
  return f ? f->description : NULL;
}

const char *sphsoil_field_component_name(const char *name, int k)
{
  const field_def *f = field_find(name);
  if (!f || f->components < 2 || k < 0 || k >= f->components)
    return NULL;
  return f->component[k];
}

int sphsoil_field_stored(const char *name)
{
  const field_def *f = field_find(name);
  return f && (f->flags & FIELD_STORED) ? 1 : 0;
}

int sphsoil_field_settable(const char *name)
{
  const field_def *f = field_find(name);
  return f && (f->flags & FIELD_SETTABLE) ? 1 : 0;
}
