/*
 * loads.c -- body accelerations, base motion and imposed velocities.
 *
 * Horizontal accelerations (docs/design.md section 2): constant (the paper's 1 G to
 * the left, Ono et al. 2006 section 4.2), sinusoid, or a ground-motion
 * record interpolated linearly.  As a moving base, the acceleration is
 * integrated to a velocity (trapezoid rule on a fine uniform table) and,
 * when asked, baseline-corrected: a least-squares fit of the displacement
 * by c2 t^2 + c3 t^3, constrained to the record's end velocity (2 c2 T +
 * 3 c3 T^2 = v(T)), is removed, which keeps v(0) = 0 and d(0) = 0, ends
 * the base at rest and removes the drift of the base (after Boore 2001,
 * "Effect of baseline corrections on displacements and response
 * spectra").
 */
#include <math.h>
#include <stdlib.h>

#include "loads.h"
#include "sim_state.h"

static double record_interp(const cfg_record *r, double t)
{
  if (r->n == 0 || t < r->t[0] || t > r->t[r->n - 1])
    return 0.0;
  /* bisection: records may hold 1e5 samples */
  size_t lo = 0, hi = r->n - 1;
  while (hi - lo > 1) {
    const size_t mid = lo + (hi - lo) / 2;
    if (r->t[mid] <= t)
      lo = mid;
    else
      hi = mid;
  }
  if (hi == lo)
    return r->v[lo];
  const double span = r->t[hi] - r->t[lo];
  const double u = span > 0 ? (t - r->t[lo]) / span : 0.0;
  return r->v[lo] + u * (r->v[hi] - r->v[lo]);
}

double loads_accel(const cfg_accel *a, double t_stage)
{
  const double t = t_stage - a->start;
  if (a->type == ACCEL_NONE || t < 0.0)
    return 0.0;
  switch (a->type) {
  case ACCEL_CONSTANT: return a->scale * a->value;
  case ACCEL_SINUSOID:
    return a->scale * a->amplitude * sin(2.0 * M_PI * a->frequency * t + a->phase);
  case ACCEL_RECORD: return a->scale * record_interp(&a->record, t);
  default: return 0.0;
  }
}

int loads_base_prepare(sphsoil_sim *s)
{
  free(s->base_vel_table);
  s->base_vel_table = NULL;
  s->base_n = 0;
  const cfg_stage *st = &s->cfg->stages[s->stage];
  const cfg_accel *a = &st->base_accel;
  if (a->type == ACCEL_NONE)
    return 0;
  /* A table fine enough for the record and for sinusoids. */
  double step = st->duration / 20000.0;
  if (a->type == ACCEL_RECORD && a->record.n > 1) {
    double dmin = HUGE_VAL;
    for (size_t i = 1; i < a->record.n; i++) {
      const double d = a->record.t[i] - a->record.t[i - 1];
      if (d > 0 && d < dmin)
        dmin = d;
    }
    if (dmin / 4.0 < step)
      step = dmin / 4.0;
  }
  if (a->type == ACCEL_SINUSOID && a->frequency > 0 && 1.0 / (a->frequency * 64.0) < step)
    step = 1.0 / (a->frequency * 64.0);
  size_t nt = (size_t)ceil(st->duration / step) + 1;
  if (nt > 50000000)
    nt = 50000000;
  step = st->duration / (double)(nt - 1);
  double *v = malloc(nt * sizeof *v);
  if (!v)
    return -1;
  v[0] = 0.0;
  double aprev = loads_accel(a, 0.0);
  for (size_t i = 1; i < nt; i++) {
    const double acur = loads_accel(a, (double)i * step);
    v[i] = v[i - 1] + 0.5 * step * (aprev + acur);
    aprev = acur;
  }
  if (a->baseline_correct && nt > 3) {
    /* displacement by trapezoid, then the least squares d ~ c2 t^2 + c3
     * t^3 under 2 c2 T + 3 c3 T^2 = v(T), so the corrected base ends at
     * rest: with c2 = (v(T) - 3 c3 T^2) / (2 T) the residual is e - c3 q,
     * e = d - v(T) t^2 / (2 T), q = t^3 - 1.5 T t^2, and c3 = (e.q) / (q.q) */
    const double T = (double)(nt - 1) * step, vT = v[nt - 1];
    double d = 0.0, eq = 0.0, qq = 0.0;
    for (size_t i = 0; i < nt; i++) {
      if (i > 0)
        d += 0.5 * step * (v[i - 1] + v[i]);
      const double t = (double)i * step;
      const double e = d - vT * t * t / (2.0 * T), q = t * t * t - 1.5 * T * t * t;
      eq += e * q;
      qq += q * q;
    }
    if (qq > 0) {
      const double c3 = eq / qq, c2 = (vT - 3.0 * c3 * T * T) / (2.0 * T);
      for (size_t i = 0; i < nt; i++) {
        const double t = (double)i * step;
        v[i] -= 2.0 * c2 * t + 3.0 * c3 * t * t;
      }
      v[nt - 1] = 0.0; /* 0 up to round-off by the constraint: exactly */
    }
  }
  s->base_vel_table = v;
  s->base_n = nt;
  s->base_step = step;
  return 0;
}

double loads_base_velocity(const sphsoil_sim *s, double t_stage)
{
  if (!s->base_vel_table || s->base_n == 0)
    return 0.0;
  if (t_stage <= 0.0)
    return s->base_vel_table[0];
  const double u = t_stage / s->base_step;
  size_t i = (size_t)u;
  if (i >= s->base_n - 1)
    return s->base_vel_table[s->base_n - 1];
  const double f = u - (double)i;
  return s->base_vel_table[i] + f * (s->base_vel_table[i + 1] - s->base_vel_table[i]);
}

/* The velocity of a fixed or prescribed body at t, but for the rotation
 * term (which depends on the particle). */
static loads_vel body_velocity(const sphsoil_sim *s, const cfg_body *b, double t, double t_stage)
{
  loads_vel v = {0.0, 0.0};
  if (b->kind == KIND_FIXED) {
    /* with a compliant base the base motion enters through it (absorbing.h) */
    v.x = s->cfg->absorb.on ? 0.0 : loads_base_velocity(s, t_stage);
    return v;
  }
  v.x = b->velocity[0];
  v.y = b->velocity[1];
  if (b->motion == MOTION_SINUSOID) {
    const double sn = sin(2.0 * M_PI * b->frequency * t + b->phase);
    v.x += b->amplitude[0] * sn;
    v.y += b->amplitude[1] * sn;
  }
  return v;
}

loads_vel loads_imposed_velocity(const sphsoil_sim *s, double t, double t_stage, size_t a)
{
  const particles *p = &s->p;
  if (p->kind[a] != KIND_FIXED && p->kind[a] != KIND_PRESCRIBED) {
    const loads_vel z = {0.0, 0.0};
    return z;
  }
  const cfg_body *b = &s->cfg->bodies[p->body[a]];
  loads_vel v = body_velocity(s, b, t, t_stage);
  if (b->kind == KIND_PRESCRIBED && b->motion == MOTION_ROTATION) {
    const double rx = nbr_dx(&s->per, p->pos[2 * a], b->center[0]);
    const double ry = p->pos[2 * a + 1] - b->center[1];
    v.x += -b->omega * ry;
    v.y += b->omega * rx;
  }
  return v;
}

void loads_kick_table(sphsoil_sim *s, double t, double t_stage, double dt, int drift)
{
  for (size_t j = 0; j < s->cfg->nbodies; j++) {
    const cfg_body *b = &s->cfg->bodies[j];
    const int imposed = b->kind == KIND_FIXED || b->kind == KIND_PRESCRIBED;
    const int rotation = b->kind == KIND_PRESCRIBED && b->motion == MOTION_ROTATION;
    s->body_uniform[j] = (uint8_t)(imposed && !rotation);
    if (s->body_uniform[j])
      s->body_vel[j] = drift ? body_velocity(s, b, t + 0.5 * dt, t_stage + 0.5 * dt)
                             : body_velocity(s, b, t, t_stage);
  }
}

loads_vel loads_imposed_drift(const sphsoil_sim *s, double t, double t_stage, size_t a, double dt)
{
  const particles *p = &s->p;
  if (p->kind[a] == KIND_PRESCRIBED && s->cfg->bodies[p->body[a]].motion == MOTION_ROTATION) {
    /* Rotate exactly about the centre, so that a rigid rotation stays
     * rigid (the positions of an explicit step would spiral outwards). */
    const cfg_body *b = &s->cfg->bodies[p->body[a]];
    const double rx = nbr_dx(&s->per, p->pos[2 * a], b->center[0]);
    const double ry = p->pos[2 * a + 1] - b->center[1];
    const double c = cos(b->omega * dt), sn = sin(b->omega * dt);
    const loads_vel v = {b->velocity[0] + ((c - 1.0) * rx - sn * ry) / dt,
                         b->velocity[1] + (sn * rx + (c - 1.0) * ry) / dt};
    return v;
  }
  return loads_imposed_velocity(s, t + 0.5 * dt, t_stage + 0.5 * dt, a);
}
