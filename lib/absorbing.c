/*
 * absorbing.c -- the compliant base (absorbing.h; docs/design.md section
 * 2.21): which particles carry it, and its context at a stage time.
 */
#include "absorbing.h"

#include <stdlib.h>

#include "loads.h"
#include "parallel.h"
#include "sim_state.h"

void absorb_init(sphsoil_sim *s)
{
  particles *p = &s->p;
  const cfg_case *c = s->cfg;
  const cfg_absorbing *ab = &c->absorb;
  for (size_t a = 0; a < p->n; a++)
    p->absorb[2 * a] = p->absorb[2 * a + 1] = 0.0;
  if (!ab->on)
    return;
  for (size_t a = 0; a < p->n; a++) {
    if (p->kind[a] != KIND_SOIL)
      continue;
    const double vol = p->mass[a] / p->rho[a];
    if (!absorb_in_base_row(ab, p->pos[2 * a + 1], vol))
      continue;
    /* the column of a: the soil particles with |x_b - x_a| < L_a / 2, at
     * or above it; their mass summed in case order (deterministic) */
    const double L = sqrt(vol), xa = p->pos[2 * a], ya = p->pos[2 * a + 1];
    double *w = s->work;
    for (size_t b = 0; b < p->n; b++) {
      const double d = nbr_dx(&s->per, p->pos[2 * b], xa);
      const int in = p->kind[b] == KIND_SOIL && fabs(d) < 0.5 * L && p->pos[2 * b + 1] >= ya;
      w[p->id[b]] = in ? p->mass[b] : 0.0;
    }
    const double W = par_sum(w, p->n);
    p->absorb[2 * a] = L / p->mass[a];
    p->absorb[2 * a + 1] = W / p->mass[a];
  }
}

absorb_kick_ctx absorb_at(const sphsoil_sim *s, double t_stage)
{
  absorb_kick_ctx c;
  const cfg_absorbing *ab = &s->cfg->absorb;
  const cfg_stage *st = &s->cfg->stages[s->stage];
  c.on = ab->on;
  c.zs = ab->density * ab->vs;
  c.zp = ab->density * ab->vp;
  c.vout = ab->on ? loads_base_velocity(s, t_stage) : 0.0;
  const double r = st->ramp > 0.0 && t_stage < st->ramp ? t_stage / st->ramp : 1.0;
  c.g[0] = r * st->gravity[0];
  c.g[1] = r * st->gravity[1];
  return c;
}

void absorb_force(const sphsoil_sim *s, double t_stage, double f[2])
{
  const particles *p = &s->p;
  const absorb_kick_ctx c = absorb_at(s, t_stage);
  double *w = s->work;
  for (int k = 0; k < 2; k++) {
    for (size_t a = 0; a < p->n; a++) {
      const double *q = p->absorb + 2 * a;
      double da[2] = {0.0, 0.0};
      if (c.on && q[0] > 0.0)
        absorb_accel_explicit(&c, q, p->vel[2 * a], p->vel[2 * a + 1], da);
      w[a] = p->mass[a] * da[k];
    }
    f[k] = par_sum(w, p->n);
  }
}
