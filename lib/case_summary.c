/*
 * case_summary.c -- the text `sphsoil check` prints for a valid case
 * (sphsoil_case_summary): bodies, materials, kernel, time step, stages.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "case_int.h"
#include "geometry.h"
#include "material.h"
#include "schema.h"

static const char *enum_name(const char *pattern, int idx, char *buf, size_t len)
{
  int k = schema_find(pattern), i = 0;
  const char *p;
  buf[0] = '\0';
  if (k < 0)
    return buf;
  p = schema_keys(NULL)[k].values;
  while (p && i < idx) {
    p = strchr(p, '|');
    if (p)
      p++;
    i++;
  }
  if (p) {
    const char *bar = strchr(p, '|');
    snprintf(buf, len, "%.*s", (int)(bar ? (size_t)(bar - p) : strlen(p)), p);
  }
  return buf;
}

static void accel_text(case_buf *b, const cfg_accel *a)
{
  switch (a->type) {
  case ACCEL_NONE: case_bprintf(b, "none"); break;
  case ACCEL_CONSTANT: case_bprintf(b, "constant %.6g m/s^2", a->value); break;
  case ACCEL_SINUSOID:
    case_bprintf(b, "sinusoid %.6g m/s^2 at %.6g Hz", a->amplitude, a->frequency);
    break;
  case ACCEL_RECORD:
    case_bprintf(b, "record of %zu points (%.6g s), scale %.6g", a->record.n,
                 a->record.n ? a->record.t[a->record.n - 1] - a->record.t[0] : 0.0, a->scale);
    break;
  }
  if (a->type != ACCEL_NONE && a->start > 0.0)
    case_bprintf(b, " from %.6g s", a->start);
}

char *case_summary_text(const cfg_case *cfg, size_t nparticles, double est_steps)
{
  case_buf b = {0};
  size_t i;
  char e1[32], e2[32];
  double cmax = 0.0;
  case_bprintf(&b, "case %s: %zu particles in %zu bodies\n", cfg->name, nparticles, cfg->nbodies);
  for (i = 0; i < cfg->nbodies; i++) {
    const cfg_body *bd = &cfg->bodies[i];
    case_bprintf(&b, "  body %s: %s, material %s, %zu particles", bd->name,
                 enum_name("bodies[].kind", bd->kind, e1, sizeof e1),
                 bd->material >= 0 ? cfg->materials[bd->material].name : "?",
                 geom_count_body(cfg, i));
    if (bd->wall != WALL_MATERIAL)
      case_bprintf(&b, ", wall %s", enum_name("bodies[].wall", (int)bd->wall, e2, sizeof e2));
    if (bd->wall == WALL_FRICTION)
      case_bprintf(&b, " (tan delta = %.6g, adhesion %.6g Pa)", bd->wall_tan_delta,
                   bd->wall_adhesion);
    case_bprintf(&b, "\n");
  }
  for (i = 0; i < cfg->ninterfaces; i++) {
    const cfg_interface *it = &cfg->interfaces[i];
    if (it->body < 0 || it->on < 0)
      continue;
    case_bprintf(&b, "  interface %s on %s: ", cfg->bodies[it->body].name,
                 cfg->bodies[it->on].name);
    if (it->friction)
      case_bprintf(&b, "friction (tan delta = %.6g, adhesion %.6g Pa, normal lag %.6g s)\n",
                   it->tan_delta, it->adhesion, it->normal_lag);
    else
      case_bprintf(&b, "bonded\n");
  }
  for (i = 0; i < cfg->nmaterials; i++) {
    const cfg_material *m = &cfg->materials[i];
    char mtext[256];
    cmax = fmax(cmax, cfg_wave_speed(m));
    m->model->summary(m->params, mtext, sizeof mtext);
    case_bprintf(&b, "  material %s: %s, E = %.6g Pa, nu = %.6g, rho = %.6g kg/m^3%s", m->name,
                 m->model->name, m->young, m->poisson, m->density, mtext);
    case_bprintf(&b, ", P-wave speed %.6g m/s\n", cfg_wave_speed(m));
  }
  char e3[32];
  case_bprintf(&b, "  h = %.6g m (%.6g dx, dx = %.6g m), kernel %s, density %s, formulation %s\n",
               cfg_smoothing_length(cfg), cfg->h_over_dx, cfg->dx,
               enum_name("kernel", cfg->kernel, e1, sizeof e1),
               enum_name("numerics.density", cfg->density, e2, sizeof e2),
               enum_name("numerics.formulation", cfg->formulation, e3, sizeof e3));
  if (cfg->dt > 0.0)
    case_bprintf(&b, "  dt = %.6g s (fixed; stable limit %.6g s)\n", cfg->dt, cfg_stable_dt(cfg));
  else
    case_bprintf(&b, "  dt = %.6g s (CFL estimate %.6g h / c_max, c_max = %.6g m/s)\n",
                 case_estimate_dt(cfg), cfg->cfl, cmax);
  if (cfg->periodic_x)
    case_bprintf(&b, "  periodic in x over [%.6g, %.6g] m\n", cfg->period[0], cfg->period[1]);
  if (cfg->absorb.on)
    case_bprintf(&b,
                 "  compliant base at y = %.6g m: half-space rho = %.6g kg/m^3, V_s = %.6g m/s, "
                 "V_p = %.6g m/s (base motion = outcropping input)\n",
                 cfg->absorb.y, cfg->absorb.density, cfg->absorb.vs, cfg->absorb.vp);
  for (i = 0; i < cfg->nstages; i++) {
    const cfg_stage *s = &cfg->stages[i];
    case_bprintf(&b, "  stage %s: %.6g s, gravity [%.6g, %.6g], acceleration ", s->name,
                 s->duration, s->gravity[0], s->gravity[1]);
    accel_text(&b, &s->body_accel);
    case_bprintf(&b, ", base ");
    accel_text(&b, &s->base_accel);
    case_bprintf(&b, ", damping %s", enum_name("stages[].damping.type", s->damping, e1, sizeof e1));
    if (s->ke_tolerance > 0.0)
      case_bprintf(&b, ", until KE < %.3g peak", s->ke_tolerance);
    if (s->search)
      case_bprintf(&b, ", strength reduction: F in [%.6g, %.6g] to %.3g", s->search_range[0],
                   s->search_range[1], s->search_tol);
    case_bprintf(&b, "\n");
  }
  case_bprintf(&b, "  end time %.6g s, estimated steps %.0f\n", cfg_end_time(cfg), est_steps);
  if (b.nomem) {
    free(b.s);
    return NULL;
  }
  return b.s;
}
