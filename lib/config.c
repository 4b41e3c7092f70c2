/*
 * config.c -- ownership and derived quantities of a compiled case.
 */
#include "config.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static int dup_doubles(double **dst, const double *src, size_t n)
{
  *dst = NULL;
  if (!src || n == 0)
    return 0;
  *dst = malloc(n * sizeof(double));
  if (!*dst)
    return -1;
  memcpy(*dst, src, n * sizeof(double));
  return 0;
}

static int dup_string(char **dst, const char *src)
{
  *dst = NULL;
  if (!src)
    return 0;
  *dst = malloc(strlen(src) + 1);
  if (!*dst)
    return -1;
  strcpy(*dst, src);
  return 0;
}

static int dup_array(void **dst, const void *src, size_t n, size_t size)
{
  *dst = NULL;
  if (!src || n == 0)
    return 0;
  *dst = malloc(n * size);
  if (!*dst)
    return -1;
  memcpy(*dst, src, n * size);
  return 0;
}

static int copy_record(cfg_record *r)
{
  const double *t = r->t, *v = r->v;
  r->t = r->v = NULL;
  if (dup_doubles(&r->t, t, r->n) || dup_doubles(&r->v, v, r->n))
    return -1;
  return 0;
}

cfg_case *cfg_copy(const cfg_case *c)
{
  cfg_case *d;
  size_t i;
  void *tmp;
  if (!c)
    return NULL;
  d = malloc(sizeof *d);
  if (!d)
    return NULL;
  *d = *c;
  /* Owned pointers are cleared first so that cfg_free can undo a partial copy. */
  d->description = d->effective_json = d->base_dir = NULL;
  d->materials = NULL;
  d->bodies = NULL;
  d->stages = NULL;
  d->monitors = NULL;
  d->nmaterials = d->nbodies = d->nstages = d->nmonitors = 0;

  if (dup_string(&d->description, c->description) ||
      dup_string(&d->effective_json, c->effective_json) || dup_string(&d->base_dir, c->base_dir))
    goto fail;
  if (dup_array(&tmp, c->materials, c->nmaterials, sizeof *c->materials))
    goto fail;
  d->materials = tmp;
  d->nmaterials = d->materials ? c->nmaterials : 0;
  for (i = 0; i < d->nmaterials; i++)
    d->materials[i].params = NULL;
  for (i = 0; i < d->nmaterials; i++)
    if (dup_array(&d->materials[i].params, c->materials[i].params, 1, c->materials[i].params_size))
      goto fail;
  if (dup_array(&tmp, c->monitors, c->nmonitors, sizeof *c->monitors))
    goto fail;
  d->monitors = tmp;
  d->nmonitors = d->monitors ? c->nmonitors : 0;

  if (c->nbodies) {
    d->bodies = calloc(c->nbodies, sizeof *d->bodies);
    if (!d->bodies)
      goto fail;
    d->nbodies = c->nbodies;
    for (i = 0; i < c->nbodies; i++) {
      d->bodies[i] = c->bodies[i];
      d->bodies[i].vert = d->bodies[i].points = NULL;
    }
    for (i = 0; i < c->nbodies; i++)
      if (dup_doubles(&d->bodies[i].vert, c->bodies[i].vert, 2 * c->bodies[i].nvert) ||
          dup_doubles(&d->bodies[i].points, c->bodies[i].points, 2 * c->bodies[i].npoints))
        goto fail;
  }
  if (c->nstages) {
    d->stages = calloc(c->nstages, sizeof *d->stages);
    if (!d->stages)
      goto fail;
    d->nstages = c->nstages;
    for (i = 0; i < c->nstages; i++) {
      d->stages[i] = c->stages[i];
      d->stages[i].body_accel.record.t = d->stages[i].body_accel.record.v = NULL;
      d->stages[i].base_accel.record.t = d->stages[i].base_accel.record.v = NULL;
    }
    for (i = 0; i < c->nstages; i++) {
      d->stages[i].body_accel.record = c->stages[i].body_accel.record;
      d->stages[i].base_accel.record = c->stages[i].base_accel.record;
      if (copy_record(&d->stages[i].body_accel.record) ||
          copy_record(&d->stages[i].base_accel.record))
        goto fail;
    }
  }
  return d;
fail:
  cfg_free(d);
  return NULL;
}

void cfg_free(cfg_case *c)
{
  size_t i;
  if (!c)
    return;
  free(c->description);
  free(c->effective_json);
  free(c->base_dir);
  if (c->materials)
    for (i = 0; i < c->nmaterials; i++)
      cfg_material_clear(&c->materials[i]);
  free(c->materials);
  free(c->monitors);
  if (c->bodies)
    for (i = 0; i < c->nbodies; i++) {
      free(c->bodies[i].vert);
      free(c->bodies[i].points);
    }
  free(c->bodies);
  if (c->stages)
    for (i = 0; i < c->nstages; i++) {
      free(c->stages[i].body_accel.record.t);
      free(c->stages[i].body_accel.record.v);
      free(c->stages[i].base_accel.record.t);
      free(c->stages[i].base_accel.record.v);
    }
  free(c->stages);
  free(c);
}

void cfg_material_clear(cfg_material *m)
{
  free(m->params);
  m->params = NULL;
}

double cfg_end_time(const cfg_case *c)
{
  double t = 0.0;
  size_t i;
  if (!c)
    return 0.0;
  for (i = 0; i < c->nstages; i++)
    t += c->stages[i].duration;
  return t;
}

double cfg_wave_speed(const cfg_material *m)
{
  const double nu = m->poisson;
  return sqrt(m->young * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu) * m->density));
}

double cfg_smoothing_length(const cfg_case *c)
{
  return c->h_over_dx * c->dx;
}

double cfg_stable_dt(const cfg_case *c)
{
  double cmax = 0.0;
  size_t i;
  for (i = 0; i < c->nmaterials; i++) {
    double cs = cfg_wave_speed(&c->materials[i]);
    if (cs > cmax)
      cmax = cs;
  }
  if (!(cmax > 0.0) || !isfinite(cmax))
    return 0.0;
  return CFG_CFL_MAX * cfg_smoothing_length(c) / cmax;
}
