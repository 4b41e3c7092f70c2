/*
 * monitors.c -- the recorded series: built-in energies and the case's
 * monitors (docs/design.md section 5); their names, units and meaning are
 * the table in series.c.  Sums run in a fixed order (par_sum), so the
 * series do not depend on the number of threads.
 */
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "monitors.h"
#include "parallel.h"
#include "series.h"
#include "sim_state.h"

double sim_kinetic_energy(const sphsoil_sim *s)
{
  const particles *p = &s->p;
  double *w = s->work;
  for (size_t a = 0; a < p->n; a++) {
    const double vx = p->vel[2 * a], vy = p->vel[2 * a + 1];
    w[a] = p->kind[a] == KIND_SOIL ? 0.5 * p->mass[a] * (vx * vx + vy * vy) : 0.0;
  }
  return par_sum(w, p->n);
}

double sim_strain_energy(const sphsoil_sim *s)
{
  const particles *p = &s->p;
  double *w = s->work;
  for (size_t a = 0; a < p->n; a++)
    w[a] = mat_strain_energy_density(&s->mats[p->mat[a]], p->sig + 4 * a) * p->mass[a] / p->rho[a];
  return par_sum(w, p->n);
}

/* The volume of a body: sum V0 det F (consistent formulation, exact for
 * homogeneous deformation), or sum m / rho (paper formulation, biased at
 * O(dx) at free surfaces with the summation density). */
static double body_volume(const sphsoil_sim *s, int body)
{
  const particles *p = &s->p;
  double *w = s->work;
  const int cons = s->cfg->formulation == FORMULATION_CONSISTENT;
  for (size_t a = 0; a < p->n; a++)
    w[a] = (body < 0 || p->body[a] == body) ? (cons ? p->vol[a] : p->mass[a] / p->rho[a]) : 0.0;
  return par_sum(w, p->n);
}

int monitors_init(sphsoil_sim *s)
{
  const cfg_case *c = s->cfg;
  series_store *ss = &s->series;
  ss->ncols = SER_NBUILTIN + c->nmonitors;
  ss->names = calloc(ss->ncols, sizeof *ss->names);
  s->monitor_point = calloc(c->nmonitors ? c->nmonitors : 1, sizeof *s->monitor_point);
  s->monitor_v0 = calloc(c->nmonitors ? c->nmonitors : 1, sizeof *s->monitor_v0);
  if (!ss->names || !s->monitor_point || !s->monitor_v0)
    return -1;
  for (size_t i = 0; i < ss->ncols; i++) {
    const char *nm = i < SER_NBUILTIN ? series_builtin[i].name : c->monitors[i - SER_NBUILTIN].name;
    ss->names[i] = malloc(strlen(nm) + 1);
    if (!ss->names[i])
      return -1;
    strcpy(ss->names[i], nm);
  }
  const particles *p = &s->p;
  for (size_t m = 0; m < c->nmonitors; m++) {
    const cfg_monitor *mo = &c->monitors[m];
    s->monitor_point[m] = SIZE_MAX;
    if (mo->type == MONITOR_POINT_DISPLACEMENT) {
      double best = DBL_MAX;
      for (size_t a = 0; a < p->n; a++) {
        if (mo->body >= 0 && p->body[a] != mo->body)
          continue;
        const double dx = nbr_dx(&s->per, p->pos[2 * a], mo->point[0]);
        const double dy = p->pos[2 * a + 1] - mo->point[1];
        const double d2 = dx * dx + dy * dy;
        /* ties go to the lowest case-order index: deterministic */
        if (d2 < best || (d2 == best && p->id[a] < s->monitor_point[m])) {
          best = d2;
          s->monitor_point[m] = p->id[a];
        }
      }
    } else if (mo->type == MONITOR_VOLUME_CHANGE) {
      s->monitor_v0[m] = body_volume(s, mo->body);
    }
  }
  return 0;
}

/* Re-reference the monitors after a displacement reset. */
void monitors_reset(sphsoil_sim *s)
{
  const cfg_case *c = s->cfg;
  for (size_t m = 0; m < c->nmonitors; m++)
    if (c->monitors[m].type == MONITOR_VOLUME_CHANGE)
      s->monitor_v0[m] = body_volume(s, c->monitors[m].body);
}

static double monitor_value(sphsoil_sim *s, size_t m)
{
  const cfg_monitor *mo = &s->cfg->monitors[m];
  const particles *p = &s->p;
  double *w = s->work;
  const int k = mo->component;
  switch (mo->type) {
  case MONITOR_DISPLACEMENT: {
    size_t cnt = 0;
    for (size_t a = 0; a < p->n; a++) {
      const int in = p->body[a] == mo->body;
      w[a] = in ? p->disp[2 * a + k] : 0.0;
      cnt += (size_t)in;
    }
    return cnt ? mo->scale * par_sum(w, p->n) / (double)cnt : 0.0;
  }
  case MONITOR_POINT_DISPLACEMENT: {
    if (s->monitor_point[m] == SIZE_MAX)
      return NAN;
    const size_t a = s->inv_id[s->monitor_point[m]];
    return mo->scale * p->disp[2 * a + k];
  }
  case MONITOR_REACTION:
    for (size_t a = 0; a < p->n; a++)
      w[a] = p->body[a] == mo->body ? p->mass[a] * p->acc_int[2 * a + k] : 0.0;
    return mo->scale * par_sum(w, p->n) / mo->width;
  case MONITOR_VOLUME_CHANGE: return mo->scale * (s->monitor_v0[m] - body_volume(s, mo->body));
  case MONITOR_FAILED_COUNT: {
    size_t cnt = 0;
    for (size_t a = 0; a < p->n; a++)
      if ((mo->body < 0 || p->body[a] == mo->body) && (p->flags[a] & MAT_FLAG_FAILED))
        cnt++;
    return mo->scale * (double)cnt;
  }
  case MONITOR_MAX_DISPLACEMENT: {
    double mx = 0.0;
    for (size_t a = 0; a < p->n; a++) {
      if (mo->body >= 0 && p->body[a] != mo->body)
        continue;
      const double d = hypot(p->disp[2 * a], p->disp[2 * a + 1]);
      if (d > mx)
        mx = d;
    }
    return mo->scale * mx;
  }
  }
  return NAN;
}

int monitors_record(sphsoil_sim *s)
{
  series_store *ss = &s->series;
  if (ss->nrows == ss->cap_rows) {
    const size_t nc = ss->cap_rows ? ss->cap_rows * 2 : 256;
    double *d = realloc(ss->data, nc * ss->ncols * sizeof *d);
    if (!d)
      return -1;
    ss->data = d;
    ss->cap_rows = nc;
  }
  double *row = ss->data + ss->nrows * ss->ncols;
  const energy_book *e = &s->energy;
  const double ke = sim_kinetic_energy(s);
  const double se = sim_strain_energy(s);
  row[SER_TIME] = s->t;
  row[SER_STEP] = (double)s->step;
  row[SER_DT] = s->dt;
  row[SER_STAGE] = (double)s->stage;
  row[SER_KINETIC] = ke;
  row[SER_STRAIN] = se;
  row[SER_EXTERNAL] = e->external;
  row[SER_BOUNDARY] = e->boundary;
  row[SER_VISCOUS] = e->viscous;
  row[SER_PLASTIC] = e->stress_work - (se - e->se0); /* stress work not stored */
  row[SER_DAMPING] = e->damping;
  row[SER_ENERGY_ERR] = (ke + se - e->ke0 - e->se0) -
                        (e->external + e->boundary - e->viscous - row[SER_PLASTIC] - e->damping);
  for (size_t m = 0; m < s->cfg->nmonitors; m++)
    row[SER_NBUILTIN + m] = monitor_value(s, m);
  ss->nrows++;
  s->prog_ke = ke;
  return 0;
}
