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

#include "absorbing.h"
#include "loads.h"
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
  /* wall particles carry the soil's stress extrapolated (lib/walls.c), no
   * strain of their own: no strain energy (nor stress work) */
  for (size_t a = 0; a < p->n; a++)
    w[a] = p->wall[a] ? 0.0
                      : mat_strain_energy_density(&s->mats[p->mat[a]], p->sig + 4 * a) *
                            p->mass[a] / p->rho[a];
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

/* Mass-weighted mean of component k of f (pos, disp or vel: 2 per particle)
 * over a body's particles: the centre of mass's displacement or velocity. */
static double body_mass_mean(const sphsoil_sim *s, int body, const double *f, int k)
{
  const particles *p = &s->p;
  double *w = s->work;
  for (size_t a = 0; a < p->n; a++)
    w[a] = p->body[a] == body ? p->mass[a] : 0.0;
  const double mtot = par_sum(w, p->n);
  for (size_t a = 0; a < p->n; a++)
    w[a] = p->body[a] == body ? p->mass[a] * f[2 * a + k] : 0.0;
  return mtot > 0.0 ? par_sum(w, p->n) / mtot : 0.0;
}

static int cmp_coord_mass(const void *pa, const void *pb)
{
  const double *a = pa, *b = pb;
  if (a[0] != b[0])
    return a[0] < b[0] ? -1 : 1;
  return a[1] < b[1] ? -1 : a[1] > b[1];
}

double monitors_front(double *cm, size_t n, double fraction)
{
  if (n == 0)
    return NAN;
  /* sorted by coordinate, then mass: a total order of the values, so the
   * running sum below does not depend on the particles' order */
  qsort(cm, n, 2 * sizeof *cm, cmp_coord_mass);
  double mtot = 0.0;
  for (size_t i = 0; i < n; i++)
    mtot += cm[2 * i + 1];
  /* fraction 1 stops at the last particle: the running sum there is mtot,
   * summed in the same order */
  const double target = fraction * mtot;
  double run = 0.0;
  for (size_t i = 0; i < n; i++) {
    run += cm[2 * i + 1];
    if (run >= target)
      return cm[2 * i];
  }
  return cm[2 * (n - 1)];
}

/* The front of monitor mo: coordinates along the direction of motion
 * (negated for -x, -y), the mass-fraction position, and back. */
static double front_value(const sphsoil_sim *s, const cfg_monitor *mo)
{
  const particles *p = &s->p;
  double *cm = s->work; /* 2n of the 4n doubles */
  size_t n = 0;
  for (size_t a = 0; a < p->n; a++) {
    if (p->body[a] != mo->body)
      continue;
    cm[2 * n] = mo->sign * p->pos[2 * a + mo->axis];
    cm[2 * n + 1] = p->mass[a];
    n++;
  }
  return mo->sign * monitors_front(cm, n, mo->fraction);
}

/* The top of a body's column at the station: the highest particle with
 * x - dx/2 <= x_b < x + dx/2, plus half a lattice spacing (the top of
 * its dx-square), above base; 0 when the column is empty. */
static double surface_height(const sphsoil_sim *s, const cfg_monitor *mo)
{
  const particles *p = &s->p;
  const double half = 0.5 * s->cfg->dx;
  double top = -HUGE_VAL;
  for (size_t a = 0; a < p->n; a++) {
    if (p->body[a] != mo->body)
      continue;
    const double d = nbr_dx(&s->per, p->pos[2 * a], mo->station);
    if (d >= -half && d < half && p->pos[2 * a + 1] > top)
      top = p->pos[2 * a + 1];
  }
  return top == -HUGE_VAL ? 0.0 : top + half - mo->base;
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
  case MONITOR_COM_DISPLACEMENT: return mo->scale * body_mass_mean(s, mo->body, p->disp, k);
  case MONITOR_COM_VELOCITY: return mo->scale * body_mass_mean(s, mo->body, p->vel, k);
  case MONITOR_FRONT: return mo->scale * front_value(s, mo);
  case MONITOR_SURFACE_HEIGHT: return mo->scale * surface_height(s, mo);
  case MONITOR_BASE_INPUT: return mo->scale * loads_base_velocity(s, s->t - s->stage_t0);
  case MONITOR_BASE_FORCE: {
    double f[2];
    absorb_force(s, s->t - s->stage_t0, f);
    return mo->scale * f[k];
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
  row[SER_ENERGY_ERR] = (ke + se - e->ke0 - e->se0) - (e->external + e->boundary - e->viscous -
                                                       row[SER_PLASTIC] - e->damping - e->contact);
  for (size_t m = 0; m < s->cfg->nmonitors; m++)
    row[SER_NBUILTIN + m] = monitor_value(s, m);
  ss->nrows++;
  s->prog_ke = ke;
  return 0;
}
