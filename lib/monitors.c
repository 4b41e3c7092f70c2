/*
 * monitors.c -- the recorded series: built-in energies and the case's
 * monitors (docs/design.md section 5); their names, units and meaning are
 * the table in series.c.  Sums run in a fixed order (sim_sum), so the
 * series do not depend on the number of threads.
 */
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "series.h"
#include "sim.h"

/* Blocked sum with a fixed block size: deterministic and accurate. */
double sim_sum(const double *v, size_t n)
{
  double total = 0.0;
  for (size_t i0 = 0; i0 < n; i0 += SIM_SUM_BLOCK) {
    const size_t i1 = i0 + SIM_SUM_BLOCK < n ? i0 + SIM_SUM_BLOCK : n;
    double part = 0.0;
    for (size_t i = i0; i < i1; i++)
      part += v[i];
    total += part;
  }
  return total;
}

/* The sums of blocks k0 .. k1 - 1 (at most 4) of x into out[k0 ..]: each
 * block's sum in index order, as sim_sum forms it, but the blocks' chains
 * interleaved, so that the adds are not one long dependency chain (4
 * cycles an add on the machines measured; interleaved, about 1). */
static void block_sums_4(const double *restrict x, size_t n, size_t k0, size_t k1,
                         double *restrict out)
{
  const size_t B = SIM_SUM_BLOCK;
  size_t len[4] = {0, 0, 0, 0};
  const double *xb[4] = {x, x, x, x};
  for (size_t k = k0; k < k1; k++) {
    const size_t i0 = k * B, i1 = i0 + B < n ? i0 + B : n;
    xb[k - k0] = x + i0;
    len[k - k0] = i1 - i0;
  }
  /* only the last block can be short: all four run to its length together */
  const size_t common = len[k1 - k0 - 1];
  double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
  const double *restrict x0 = xb[0], *restrict x1 = xb[1], *restrict x2 = xb[2],
                         *restrict x3 = xb[3];
  const int m = (int)(k1 - k0);
  if (m == 4) {
    for (size_t i = 0; i < common; i++) {
      s0 += x0[i];
      s1 += x1[i];
      s2 += x2[i];
      s3 += x3[i];
    }
  } else if (m == 3) {
    for (size_t i = 0; i < common; i++) {
      s0 += x0[i];
      s1 += x1[i];
      s2 += x2[i];
    }
  } else if (m == 2) {
    for (size_t i = 0; i < common; i++) {
      s0 += x0[i];
      s1 += x1[i];
    }
  } else {
    for (size_t i = 0; i < common; i++)
      s0 += x0[i];
  }
  const double head[4] = {s0, s1, s2, s3};
  for (int b = 0; b < m; b++) {
    double sum = head[b]; /* the rest of a full block before a short last one */
    for (size_t i = common; i < len[b]; i++)
      sum += xb[b][i];
    out[k0 + (size_t)b] = sum;
  }
}

void sim_block_sums(const double *const *v, int nv, size_t n, size_t a0, size_t a1, double *part)
{
  const size_t nb = sim_nblocks(n);
  if (a0 >= a1)
    return;
  const size_t kb0 = a0 / SIM_SUM_BLOCK, kb1 = sim_nblocks(a1);
  for (size_t k0 = kb0; k0 < kb1; k0 += 4) {
    const size_t k1 = k0 + 4 < kb1 ? k0 + 4 : kb1;
    for (int j = 0; j < nv; j++)
      block_sums_4(v[j], n, k0, k1, part + (size_t)j * nb);
  }
}

void sim_split_cuts(sim_split *sp, size_t n, int nt)
{
  const size_t B = SIM_SUM_BLOCK, nb = sim_nblocks(n);
  double cum = 0.0;
  sp->cut[0] = 0;
  for (int t = 1; t < nt; t++) {
    cum += sp->share[t - 1];
    size_t k = (size_t)(cum * (double)nb + 0.5);
    k = k > nb ? nb : k;
    size_t c = k * B < n ? k * B : n;
    sp->cut[t] = c < sp->cut[t - 1] ? sp->cut[t - 1] : c;
  }
  sp->cut[nt] = n;
}

void sim_split_update(sim_split *sp, size_t n, int nt)
{
  if (nt < 2 || nt > SIM_SPLIT_MAX) {
    sp->nt = 0;
    return;
  }
  if (sp->nt != nt || sp->n != n) {
    sp->nt = nt;
    sp->n = n;
    for (int t = 0; t < nt; t++) {
      sp->share[t] = 1.0 / nt;
      sp->sec[t] = 0.0;
    }
    sp->steps = 0;
    for (int t = 0; t < nt; t++) /* sim_span's even split */
      sim_span(n, (size_t)nt, (size_t)t, &sp->cut[t], &sp->cut[t + 1]);
    return;
  }
  if (++sp->steps < SIM_SPLIT_EVERY)
    return;
  sp->steps = 0;
  double speed[SIM_SPLIT_MAX], total = 0.0;
  int ok = 1;
  for (int t = 0; t < nt; t++) {
    const size_t items = sp->cut[t + 1] - sp->cut[t];
    ok &= items > 0 && sp->sec[t] > 0.0;
    speed[t] = ok ? (double)items / sp->sec[t] : 0.0;
    total += speed[t];
  }
  for (int t = 0; t < nt; t++)
    sp->sec[t] = 0.0;
  if (!ok || !(total > 0.0))
    return; /* a thread measured nothing: keep the split */
  double sum = 0.0;
  for (int t = 0; t < nt; t++) {
    /* half-way to the measured share, and no thread below a quarter of
     * the even share (a thread held up for a whole period comes back) */
    double sh = 0.5 * sp->share[t] + 0.5 * speed[t] / total;
    const double lo = 0.25 / nt;
    sp->share[t] = sh < lo ? lo : sh;
    sum += sp->share[t];
  }
  for (int t = 0; t < nt; t++)
    sp->share[t] /= sum;
  sim_split_cuts(sp, n, nt);
}

double sim_sum_parts(const double *part, size_t nblocks)
{
  double total = 0.0;
  for (size_t k = 0; k < nblocks; k++)
    total += part[k];
  return total;
}

double sim_kinetic_energy(const sphsoil_sim *s)
{
  const particles *p = &s->p;
  double *w = s->work;
  for (size_t a = 0; a < p->n; a++) {
    const double vx = p->vel[2 * a], vy = p->vel[2 * a + 1];
    w[a] = p->kind[a] == KIND_SOIL ? 0.5 * p->mass[a] * (vx * vx + vy * vy) : 0.0;
  }
  return sim_sum(w, p->n);
}

double sim_strain_energy(const sphsoil_sim *s)
{
  const particles *p = &s->p;
  double *w = s->work;
  for (size_t a = 0; a < p->n; a++)
    w[a] = mat_strain_energy_density(&s->mats[p->mat[a]], p->sig + 4 * a) * p->mass[a] / p->rho[a];
  return sim_sum(w, p->n);
}

static double body_volume(const sphsoil_sim *s, int body)
{
  const particles *p = &s->p;
  double *w = s->work;
  for (size_t a = 0; a < p->n; a++)
    w[a] = (body < 0 || p->body[a] == body) ? p->mass[a] / p->rho[a] : 0.0;
  return sim_sum(w, p->n);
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
    return cnt ? mo->scale * sim_sum(w, p->n) / (double)cnt : 0.0;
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
    return mo->scale * sim_sum(w, p->n) / mo->width;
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
