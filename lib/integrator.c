/*
 * integrator.c -- one time step: kick-drift-kick leapfrog (velocity
 * Verlet), second order and symplectic for the conservative part
 * (Monaghan 2005, "Smoothed particle hydrodynamics", section 8):
 *
 *   v^{n+1/2} = v^n + dt/2 a^n
 *   x^{n+1}   = x^n + dt v^{n+1/2}
 *   neighbours, density, L(v^{n+1/2}, x^{n+1}), sigma^{n+1}, a^{n+1}
 *   v^{n+1}   = v^{n+1/2} + dt/2 a^{n+1}
 *
 * Imposed particles (fixed, prescribed, moving base) take their velocity
 * from the loads at the kick times.  Viscous stage damping (dynamic
 * relaxation) is -alpha v, explicit in the first kick and implicit in the
 * second, which keeps it stable for any alpha dt.  Kinetic damping (Cundall
 * 1987) zeroes all velocities when the kinetic energy passes a peak.
 *
 * Energy bookkeeping: each kick changes the kinetic energy of particle a by
 * exactly m (dv . v_mean); the part due to each acceleration term is booked
 * to external work, damping or internal work accordingly.  Viscous
 * dissipation is -dt sum m v^{n+1/2} . a_visc, which is >= 0 pair by pair.
 */
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <string.h>

#include "absorbing.h"
#include "integrator.h"
#include "loads.h"
#include "mechanics.h"
#include "parallel.h"
#include "sim_state.h"
#include "contact.h"
#include "front.h"
#include "walls.h"

/* External (body) acceleration of soil particles at stage-local time. */
static void ext_accel(const sphsoil_sim *s, double t_stage, double g[2])
{
  const cfg_stage *st = &s->cfg->stages[s->stage];
  const double r = st->ramp > 0.0 && t_stage < st->ramp ? t_stage / st->ramp : 1.0;
  g[0] = r * (st->gravity[0] + loads_accel(&st->body_accel, t_stage));
  g[1] = r * st->gravity[1];
}

void integ_total_accel(sphsoil_sim *s, double t_stage)
{
  particles *p = &s->p;
  double g[2];
  ext_accel(s, t_stage, g);
  for (size_t a = 0; a < p->n; a++) {
    if (p->kind[a] == KIND_SOIL) {
      p->acc[2 * a] = p->acc_int[2 * a] + g[0];
      p->acc[2 * a + 1] = p->acc_int[2 * a + 1] + g[1];
    } else {
      p->acc[2 * a] = p->acc_int[2 * a];
      p->acc[2 * a + 1] = p->acc_int[2 * a + 1];
    }
  }
}

/* The skin of a list built now (sim_state.h, SIM_NBR_SKIN_MIN_OVER_DX). */
static double list_skin(const sphsoil_sim *s, double dt)
{
  const double top = s->nbr_skin;
  if (!(dt > 0.0) || s->reorder_every <= 0 || s->check_step != s->step - 1)
    return top; /* no recent top speed (start-up), or no reordering to outlive */
  const double need = 4.0 * s->check_vmax * dt * (double)s->reorder_every;
  const double lo = SIM_NBR_SKIN_MIN_OVER_DX * s->cfg->dx;
  const double skin = need > lo ? need : lo;
  return skin < top ? skin : top;
}

/* Neighbours, density, velocity gradient, stress, forces at the current
 * positions and velocities.  dt = 0 at start-up (no stress increment).
 * The neighbour list is rebuilt only when it is stale (Verlet skin); its
 * rows are summed in the order of a fresh cell search (neighbours.h), so
 * the result does not depend on when the list was built.  Leaves the viscous power m v . a_visc of each
 * particle in s->work[n .. 2n). */
static int rates(sphsoil_sim *s, double dt, double *stress_work, long *bad, mech_then *then);

int integ_rates(sphsoil_sim *s, double dt, double *stress_work, long *bad)
{
  return rates(s, dt, stress_work, bad, NULL);
}

/* integ_rates; with then (not NULL), then->fn (kick 2) runs in the forces'
 * region when it can (mech_forces_then: the static split, no walls, a
 * finite stress): then->fn is NULL on return when it ran. */
static int rates(sphsoil_sim *s, double dt, double *stress_work, long *bad, mech_then *then)
{
  sim_timers *tm = &s->timers;
  double t0 = timers_now();
  walls_list(s);
  contact_list(s);
  int rc = nbr_prepare(&s->nbr, s->p.pos, s->p.n, s->k.support, &s->per, s->max_cells, s->nthreads);
  if (rc == 1) {
    tm->rebuilds++;
    rc = nbr_build(&s->nbr, s->p.pos, s->p.n, s->k.support, list_skin(s, dt), &s->per, s->max_cells,
                   s->nthreads);
  }
  if (rc == -1) {
    sim_set_error(s, "out of memory building the neighbour list of %zu particles", s->p.n);
    return SPHSOIL_ERR_NOMEM;
  }
  if (rc == -2) {
    /* find a particle far outside the initial box to name it */
    const double *bb = s->bbox0;
    const double wx = bb[2] - bb[0] + s->k.support, wy = bb[3] - bb[1] + s->k.support;
    size_t worst = 0;
    double wd = -1.0;
    for (size_t a = 0; a < s->p.n; a++) {
      const double x = s->p.pos[2 * a], y = s->p.pos[2 * a + 1];
      double d = 0.0;
      if (!isfinite(x) || !isfinite(y)) {
        worst = a;
        break;
      }
      d = fmax(fmax(bb[0] - x, x - bb[2]) / wx, fmax(bb[1] - y, y - bb[3]) / wy);
      if (d > wd) {
        wd = d;
        worst = a;
      }
    }
    snprintf(s->stop_reason, sizeof s->stop_reason,
             "unstable: particle %u flew off to (%.6g, %.6g) m at t = %.6g s (step %ld)",
             s->p.id[worst], s->p.pos[2 * worst], s->p.pos[2 * worst + 1], s->t, s->step);
    sim_set_error(s, "%s", s->stop_reason);
    return SPHSOIL_ERR_UNSTABLE;
  }
  if (rc == -3) {
    sim_set_error(s,
                  "domain.periodic_x: the period holds fewer than 3 cells of the support radius");
    return SPHSOIL_ERR_CASE;
  }
  timers_lap(tm, PH_SEARCH, &t0);
  walls_velocity(s, dt);
  uint64_t pairs = 0;
  mech_fused_stress fs = {dt, 0, 0.0, -1, 0.0, 0.0};
  if (mech_gradient(s, &pairs, dt > 0.0 ? &fs : NULL)) {
    sim_set_error(s, "out of memory laying out the neighbour list of %zu particles", s->p.n);
    return SPHSOIL_ERR_NOMEM;
  }
  tm->pairs += pairs;
  tm->list_pairs += s->nbr.start[s->p.n];
  *stress_work = 0.0;
  *bad = -1;
  if (fs.done) {
    /* one region did both: its wall time split as thread 0's */
    const double t = timers_now(), wall = t - t0, both = fs.t_grad + fs.t_stress;
    const double tg = both > 0.0 ? wall * (fs.t_grad / both) : wall;
    tm->sec[PH_GRADIENT] += tg;
    tm->sec[PH_STRESS] += wall - tg;
    t0 = t;
    *stress_work = fs.stress_work;
    *bad = fs.bad;
  } else {
    timers_lap(tm, PH_GRADIENT, &t0);
    if (dt > 0.0) {
      if (mech_stress_update(s, dt, stress_work, bad))
        return SPHSOIL_ERR_NOMEM;
    } else if (s->cfg->art_stress > 0.0) {
      mech_stress_update(s, 0.0, stress_work, bad);
    } else {
      mech_stress_ratio(s);
    }
    timers_lap(tm, PH_STRESS, &t0);
  }
  if (s->nwall) {
    double g[2];
    ext_accel(s, s->t - s->stage_t0, g);
    walls_stress(s, g);
  }
  /* kick 2 in the forces' region: not where walls (walls_restore),
   * interfaces (contact_forces) or the front's friction (front_forces) act
   * on the forces between the two */
  if (then && !s->nwall && !s->ncontact && !s->cfg->front_friction && *bad < 0 &&
      mech_forces_then(s, s->work + s->p.n, then)) {
    /* one region did both: its wall time split as thread 0's */
    const double t = timers_now(), wall = t - t0;
    const double tf = then->t_forces < wall ? then->t_forces : wall;
    tm->sec[PH_FORCES] += tf;
    tm->sec[PH_INTEGRATE] += wall - tf;
    then->fn = NULL;
    return SPHSOIL_OK;
  }
  mech_forces(s, s->work + s->p.n);
  contact_forces(s, dt);
  walls_restore(s, dt);
  if (s->cfg->front_friction) {
    double g[2];
    ext_accel(s, s->t - s->stage_t0, g);
    front_forces(s, dt, g);
  }
  timers_lap(tm, PH_FORCES, &t0);
  return SPHSOIL_OK;
}

/* The squared speed of particle a, and whether it fails the blow-up checks
 * of integ_check: faster than vlim, a position not finite, outside the
 * case's bounds b (when has_bounds). */
static inline double check_v2(const particles *p, size_t a)
{
  const double vx = p->vel[2 * a], vy = p->vel[2 * a + 1];
  return vx * vx + vy * vy;
}

static inline int check_bad(const particles *p, size_t a, double vlim, int has_bounds,
                            const double *b)
{
  const double x = p->pos[2 * a], y = p->pos[2 * a + 1];
  int bad = !(check_v2(p, a) <= vlim * vlim) || !isfinite(x) || !isfinite(y);
  if (has_bounds)
    bad |= x < b[0] || y < b[1] || x > b[2] || y > b[3];
  return bad;
}

static void apply_constraint(const particles *p, size_t a, double *vx, double *vy)
{
  if (p->constraint[a] == CONSTRAINT_FIX_X)
    *vx = 0.0;
  else if (p->constraint[a] == CONSTRAINT_FIX_Y)
    *vy = 0.0;
}

/* The energy booked for the kick of particle a from v0 to v over hdt (the
 * head comment): a soil particle, the work of the body acceleration g and
 * what the kick changed beyond its acceleration (ax, ay) explains (the
 * damping); an imposed one, the work of its internal force at the mean
 * velocity (boundary work): into w[0][a] (external), w[1][a] (boundary)
 * and w[2][a] (damping).  w[0] only when ext (g is not zero: else every
 * particle's external work is exactly 0), w[2] only when dmp (the stage
 * damps or some particle is constrained); without damping an
 * unconstrained particle's kick is v0 + hdt a and its damping work is
 * exactly 0 (not the rounding left between the two forms of its change
 * of kinetic energy). */
static inline void kick_work(const particles *p, size_t a, double hdt, const double g[2], double ax,
                             double ay, double vx0, double vy0, double vx, double vy, int ext,
                             int dmp, int damped, double *const w[3])
{
  const double m = p->mass[a];
  if (p->kind[a] == KIND_SOIL) {
    const double mx = 0.5 * (vx0 + vx), my = 0.5 * (vy0 + vy);
    if (ext)
      w[0][a] = m * hdt * (g[0] * mx + g[1] * my);
    if (dmp) {
      if (damped || p->constraint[a] != CONSTRAINT_NONE) {
        const double dke = m * ((vx - vx0) * mx + (vy - vy0) * my);
        w[2][a] = -(dke - m * hdt * (ax * mx + ay * my));
      } else {
        w[2][a] = 0.0;
      }
    }
    w[1][a] = 0.0;
  } else {
    w[1][a] = -m * hdt *
              (p->acc_int[2 * a] * 0.5 * (vx0 + vx) + p->acc_int[2 * a + 1] * 0.5 * (vy0 + vy));
    if (ext)
      w[0][a] = 0.0;
    if (dmp)
      w[2][a] = 0.0;
  }
}

/* The per-particle arrays a kick sums (par_block_sums): those kick_work
 * forms, and after kick 2 the kinetic energy; slot -1: not formed. */
typedef struct {
  const double *v[4];
  int n, ext, bnd, dmp, ke;
} kick_sums;

static kick_sums kick_sums_of(double *const wk[3], int ext, int dmp, const double *ke)
{
  kick_sums k;
  k.n = 0;
  k.ext = k.dmp = k.ke = -1;
  if (ext) {
    k.ext = k.n;
    k.v[k.n++] = wk[0];
  }
  k.bnd = k.n;
  k.v[k.n++] = wk[1];
  if (dmp) {
    k.dmp = k.n;
    k.v[k.n++] = wk[2];
  }
  if (ke) {
    k.ke = k.n;
    k.v[k.n++] = ke;
  }
  return k;
}

/* Book the kick's sums (parts of nb blocks per array) to the energies. */
static void kick_book(sphsoil_sim *s, const kick_sums *k, const double *parts, size_t nb)
{
  if (k->ext >= 0)
    s->energy.external += par_sum_parts(parts + (size_t)k->ext * nb, nb);
  s->energy.boundary += par_sum_parts(parts + (size_t)k->bnd * nb, nb);
  if (k->dmp >= 0)
    s->energy.damping += par_sum_parts(parts + (size_t)k->dmp * nb, nb);
}

/* What both kicks of a step share. */
typedef struct kick_ctx {
  double dt, hdt;  /* the step and half of it, s */
  double alpha;    /* the stage's viscous damping coefficient, 1/s (0: none) */
  int damped, dmp; /* stage damping; some kick may damp (damping or constraints) */
  double *wk[3];   /* per-particle energies of a kick (kick_work) */
} kick_ctx;

/* Kick 1 and drift of every particle (the imposed ones from the loads at
 * stage time ts0), the kick's energy sums booked, and the bounding box of
 * the new positions handed to the neighbour search (nbr_prepare; the same
 * min / max as its own scan). */
static void kick_drift(sphsoil_sim *s, const kick_ctx *kc, double ts0, const double g0[2])
{
  particles *p = &s->p;
  const size_t n = p->n;
  const double dt = kc->dt, hdt = kc->hdt, alpha = kc->alpha;
  const int damped = kc->damped, dmp = kc->dmp;
  double *const *wk = kc->wk;
  const nbr_periodic per = s->per;
  const int ext = g0[0] != 0.0 || g0[1] != 0.0;
  const kick_sums ks = kick_sums_of(wk, ext, dmp, NULL);
  double *parts = s->parts;
  loads_kick_table(s, s->t, ts0, dt, 1);
  const absorb_kick_ctx abc = absorb_at(s, ts0); /* the compliant base (absorbing.h) */
  double bx0 = HUGE_VAL, by0 = HUGE_VAL, bx1 = -HUGE_VAL, by1 = -HUGE_VAL;
  int bbad = 0;
#pragma omp parallel num_threads(s->nthreads) if (n > s->omp_min_light) reduction(min              \
                                                                                  : bx0, by0)      \
    reduction(max                                                                                  \
              : bx1, by1) reduction(|                                                              \
                                    : bbad)
  {
    size_t a0, a1; /* the split of the sums that follow */
    par_split_span(&s->split, n, (size_t)omp_get_num_threads(), (size_t)omp_get_thread_num(), &a0,
                   &a1);
    for (size_t a = a0; a < a1; a++) {
      double *v = p->vel + 2 * a;
      const double vx0 = v[0], vy0 = v[1];
      const double ax = p->acc[2 * a], ay = p->acc[2 * a + 1];
      double vx, vy, da[2] = {0.0, 0.0};
      const int base = abc.on && p->absorb[2 * a] > 0.0;
      if (p->kind[a] == KIND_SOIL) {
        if (base)
          absorb_accel_explicit(&abc, p->absorb + 2 * a, vx0, vy0, da);
        vx = vx0 + hdt * (ax + da[0] - alpha * vx0);
        vy = vy0 + hdt * (ay + da[1] - alpha * vy0);
        apply_constraint(p, a, &vx, &vy);
      } else {
        const int j = p->body[a];
        const loads_vel vi =
            s->body_uniform[j] ? s->body_vel[j] : loads_imposed_drift(s, s->t, ts0, a, dt);
        vx = vi.x;
        vy = vi.y;
      }
      kick_work(p, a, hdt, g0, ax + da[0], ay + da[1], vx0, vy0, vx, vy, ext, dmp, damped, wk);
      if (base) /* the base's work is boundary work */
        wk[1][a] = p->mass[a] * hdt * (da[0] * 0.5 * (vx0 + vx) + da[1] * 0.5 * (vy0 + vy));
      v[0] = vx;
      v[1] = vy;
      double *x = p->pos + 2 * a;
      x[0] += dt * vx;
      x[1] += dt * vy;
      if (per.on) {
        const double L = per.xmax - per.xmin;
        if (x[0] >= per.xmax)
          x[0] -= L;
        else if (x[0] < per.xmin)
          x[0] += L;
      }
      p->disp[2 * a] += dt * vx;
      p->disp[2 * a + 1] += dt * vy;
      const double xn = x[0], yn = x[1];
      bbad |= !isfinite(xn) || !isfinite(yn);
      bx0 = xn < bx0 ? xn : bx0;
      bx1 = xn > bx1 ? xn : bx1;
      by0 = yn < by0 ? yn : by0;
      by1 = yn > by1 ? yn : by1;
    }
    par_block_sums(ks.v, ks.n, n, a0, a1, parts); /* the threads share the sums too */
  }
  if (n > 0) {
    const int ok = !bbad && isfinite(bx0) && isfinite(bx1) && isfinite(by0) && isfinite(by1);
    s->nbr.bb[0] = bx0;
    s->nbr.bb[1] = by0;
    s->nbr.bb[2] = bx1;
    s->nbr.bb[3] = by1;
    s->nbr.bb_given = ok ? 1 : -1;
  }
  kick_book(s, &ks, parts, par_nblocks(n));
}

/* What kick 2 found of the new state for the blow-up checks of
 * integ_check: the largest squared speed of the particles that pass and
 * the lowest index that fails (the same reductions). */
typedef struct kick_check {
  double v2max;
  size_t first_bad;
} kick_check;

/* Kick 2 at stage time ts1: what every span of it shares. */
typedef struct kick2 {
  const kick_ctx *kc;
  double ts1, g1[2], ga[2]; /* ga: the total acceleration's body part at ts1 */
  double *ke;               /* per-particle kinetic energy of the new velocities */
  int ext;
  kick_sums ks;
  double vlim;
  int cbounds;
  const double *cb;
  absorb_kick_ctx abc;         /* the compliant base at ts1 (absorbing.h) */
  double cvmax[PAR_SPLIT_MAX]; /* per thread: the checks (kick_check) */
  size_t cfirst[PAR_SPLIT_MAX];
} kick2;

static void kick2_prepare(sphsoil_sim *s, const kick_ctx *kc, double ts1, const double g1[2],
                          kick2 *k)
{
  const size_t n = s->p.n;
  k->kc = kc;
  k->ts1 = ts1;
  k->g1[0] = g1[0];
  k->g1[1] = g1[1];
  ext_accel(s, ts1, k->ga);
  k->ke = s->work + 3 * n;
  k->ext = g1[0] != 0.0 || g1[1] != 0.0;
  k->ks = kick_sums_of(kc->wk, k->ext, kc->dmp, k->ke);
  k->vlim = s->cfg->max_speed_factor * s->c_max;
  k->cbounds = s->cfg->has_bounds;
  k->cb = s->cfg->bounds;
  k->abc = absorb_at(s, ts1);
  for (int t = 0; t < PAR_SPLIT_MAX; t++) {
    k->cvmax[t] = 0.0;
    k->cfirst[t] = SIZE_MAX;
  }
}

/* What kick 2 needs formed once, just before it runs: the imposed
 * velocities of the bodies at ts1. */
static void kick2_table(sphsoil_sim *s, void *ctx)
{
  const kick2 *k = ctx;
  loads_kick_table(s, s->t, k->ts1, k->kc->dt, 0);
}

/* Kick 2 of particles a0 .. a1 - 1 (the total accelerations of
 * integ_total_accel formed on the way) and their block sums (a0 .. a1 a
 * span of whole blocks); the checks into *cvmax and *cfirst. */
static void kick2_span(sphsoil_sim *s, const kick2 *k, size_t a0, size_t a1, double *cvmax_out,
                       size_t *cfirst_out)
{
  particles *p = &s->p;
  const size_t n = p->n;
  const kick_ctx *kc = k->kc;
  const double hdt = kc->hdt, alpha = kc->alpha;
  const int damped = kc->damped, dmp = kc->dmp, ext = k->ext;
  double *const *wk = kc->wk;
  const double *ga = k->ga, *g1 = k->g1;
  double *ke = k->ke;
  const double ts1 = k->ts1, vlim = k->vlim;
  const int cbounds = k->cbounds;
  const double *cb = k->cb;
  const absorb_kick_ctx *abc = &k->abc;
  double cvmax = 0.0;
  size_t cfirst = SIZE_MAX;
  for (size_t a = a0; a < a1; a++) {
    double *v = p->vel + 2 * a;
    const double vx0 = v[0], vy0 = v[1];
    const double m = p->mass[a];
    const int soil = p->kind[a] == KIND_SOIL;
    /* integ_total_accel(s, ts1), fused */
    const double ax = p->acc[2 * a] = soil ? p->acc_int[2 * a] + ga[0] : p->acc_int[2 * a];
    const double ay = p->acc[2 * a + 1] =
        soil ? p->acc_int[2 * a + 1] + ga[1] : p->acc_int[2 * a + 1];
    double vx, vy, da[2] = {0.0, 0.0};
    const int base = abc->on && p->absorb[2 * a] > 0.0;
    if (soil && base) {
      absorb_kick_implicit(abc, p->absorb + 2 * a, hdt, alpha, vx0, vy0, ax, ay, &vx, &vy, da);
      apply_constraint(p, a, &vx, &vy);
      ke[a] = 0.5 * m * (vx * vx + vy * vy);
    } else if (soil) {
      const double id = 1.0 / (1.0 + alpha * hdt);
      vx = (vx0 + hdt * ax) * id;
      vy = (vy0 + hdt * ay) * id;
      apply_constraint(p, a, &vx, &vy);
      ke[a] = 0.5 * m * (vx * vx + vy * vy);
    } else {
      const int j = p->body[a];
      const loads_vel vi =
          s->body_uniform[j] ? s->body_vel[j] : loads_imposed_velocity(s, s->t, ts1, a);
      vx = vi.x;
      vy = vi.y;
      ke[a] = 0.0;
    }
    kick_work(p, a, hdt, g1, ax + da[0], ay + da[1], vx0, vy0, vx, vy, ext, dmp, damped, wk);
    if (base)
      wk[1][a] = m * hdt * (da[0] * 0.5 * (vx0 + vx) + da[1] * 0.5 * (vy0 + vy));
    v[0] = vx;
    v[1] = vy;
    if (check_bad(p, a, vlim, cbounds, cb))
      cfirst = a < cfirst ? a : cfirst;
    else
      cvmax = check_v2(p, a) > cvmax ? check_v2(p, a) : cvmax;
  }
  par_block_sums(k->ks.v, k->ks.n, n, a0, a1, s->parts);
  *cvmax_out = cvmax;
  *cfirst_out = cfirst;
}

/* mech_then's function: kick 2 of thread t's span. */
static void kick2_then(sphsoil_sim *s, size_t a0, size_t a1, int t, void *ctx)
{
  kick2 *k = ctx;
  kick2_span(s, k, a0, a1, &k->cvmax[t], &k->cfirst[t]);
}

/* Kick 2's energy sums booked; returns the kinetic energy of the new
 * velocities. */
static double kick2_finish(sphsoil_sim *s, const kick2 *k)
{
  const size_t nb = par_nblocks(s->p.n);
  kick_book(s, &k->ks, s->parts, nb);
  return par_sum_parts(s->parts + (size_t)k->ks.ke * nb, nb);
}

/* Kick 2 in a region of its own (when it did not run in the forces'). */
static void kick2_run(sphsoil_sim *s, kick2 *k, kick_check *chk)
{
  const size_t n = s->p.n;
  kick2_table(s, k);
  double cvmax = 0.0;
  size_t cfirst = SIZE_MAX;
#pragma omp parallel num_threads(s->nthreads) if (n > s->omp_min_light) reduction(max              \
                                                                                  : cvmax)         \
    reduction(min                                                                                  \
              : cfirst)
  {
    size_t a0, a1;
    par_split_span(&s->split, n, (size_t)omp_get_num_threads(), (size_t)omp_get_thread_num(), &a0,
                   &a1);
    double v2 = 0.0;
    size_t first = SIZE_MAX;
    kick2_span(s, k, a0, a1, &v2, &first);
    cvmax = v2 > cvmax ? v2 : cvmax;
    cfirst = first < cfirst ? first : cfirst;
  }
  chk->v2max = cvmax;
  chk->first_bad = cfirst;
}

/* After kick 2: kinetic damping when the stage asks for it and the
 * kinetic energy kin passed a peak, else the state's checks remembered for
 * integ_check; the stage's peak. */
static void step_end(sphsoil_sim *s, double kin, const kick_check *chk)
{
  particles *p = &s->p;
  const cfg_stage *st = &s->cfg->stages[s->stage];
  if (st->damping == DAMPING_KINETIC && kin < s->prev_ke) {
    /* kinetic energy passed a peak: remove it all (Cundall 1987) */
    for (size_t a = 0; a < p->n; a++)
      if (p->kind[a] == KIND_SOIL)
        p->vel[2 * a] = p->vel[2 * a + 1] = 0.0;
    s->energy.damping += kin;
    s->prev_ke = 0.0;
  } else {
    s->prev_ke = kin;
    if (chk->first_bad == SIZE_MAX) {
      /* integ_check of this state will find nothing: tell it so (a failing
       * state, or one whose velocities the damping zeroed, it scans itself) */
      s->check_step = s->step;
      s->check_serial = s->state_serial;
      s->check_vmax = sqrt(chk->v2max);
    }
  }
  s->prog_ke = kin;
  if (kin > s->stage_ke_peak)
    s->stage_ke_peak = kin;
}

int integ_step(sphsoil_sim *s, double dt)
{
  const size_t n = s->p.n;
  const cfg_stage *st = &s->cfg->stages[s->stage];
  kick_ctx kc;
  kc.dt = dt;
  kc.hdt = 0.5 * dt;
  kc.alpha = st->damping == DAMPING_VISCOUS ? st->damping_coefficient : 0.0;
  kc.damped = kc.alpha != 0.0;
  kc.dmp = kc.damped || s->any_constraint;
  kc.wk[0] = s->work;         /* external work */
  kc.wk[1] = s->work + n;     /* boundary work */
  kc.wk[2] = s->work + 2 * n; /* damping work */
  const double ts0 = s->t - s->stage_t0;
  double g0[2], g1[2];
  ext_accel(s, ts0, g0);
  ext_accel(s, ts0 + dt, g1);
  double t0 = timers_now();

  par_split_update(&s->split, n, s->nthreads);
  kick_drift(s, &kc, ts0, g0);
  s->t += dt;
  s->step++;
  s->timers.steps++;
  timers_lap(&s->timers, PH_INTEGRATE, &t0);

  double sw = 0.0;
  long bad = -1;
  /* kick 2 in the forces' region where it can (rates) */
  kick2 k2;
  kick2_prepare(s, &kc, s->t - s->stage_t0, g1, &k2);
  mech_then then = {kick2_table, kick2_then, &k2, 0.0};
  const int nt = s->nthreads;
  const int fuse = nt <= PAR_SPLIT_MAX;
  int rc = rates(s, dt, &sw, &bad, fuse ? &then : NULL);
  t0 = timers_now();
  if (rc != SPHSOIL_OK)
    return rc;
  s->energy.stress_work += sw;
  if (bad >= 0) {
    snprintf(s->stop_reason, sizeof s->stop_reason,
             "unstable: the stress of particle %u became non-finite at t = %.6g s (step %ld)",
             s->p.id[bad], s->t, s->step);
    sim_set_error(s, "%s", s->stop_reason);
    return SPHSOIL_ERR_UNSTABLE;
  }
  /* viscous power with the velocities the viscosity saw (mech_forces) */
  s->energy.viscous -= dt * s->visc_sum;
  /* the same for the contact forces (contact_forces; 0 without interfaces) */
  s->energy.contact -= dt * s->ct_power;

  kick_check chk;
  if (fuse && !then.fn) { /* ran with the forces: the threads' checks */
    chk.v2max = 0.0;
    chk.first_bad = SIZE_MAX;
    for (int t = 0; t < nt; t++) {
      chk.v2max = k2.cvmax[t] > chk.v2max ? k2.cvmax[t] : chk.v2max;
      chk.first_bad = k2.cfirst[t] < chk.first_bad ? k2.cfirst[t] : chk.first_bad;
    }
  } else {
    kick2_run(s, &k2, &chk);
  }
  const double kin = kick2_finish(s, &k2);
  step_end(s, kin, &chk);
  timers_lap(&s->timers, PH_INTEGRATE, &t0);
  return SPHSOIL_OK;
}

/* Blow-up checks after a step: non-finite state, supersonic particles,
 * particles outside the domain bounds.  Returns SPHSOIL_OK or
 * SPHSOIL_ERR_UNSTABLE with stop_reason set. */
/* Why particle a fails the blow-up checks, or NULL. */
static const char *check_one(const sphsoil_sim *s, size_t a, double vlim)
{
  const particles *p = &s->p;
  const double vx = p->vel[2 * a], vy = p->vel[2 * a + 1];
  const double v2 = vx * vx + vy * vy;
  if (!(v2 <= vlim * vlim) || !isfinite(p->pos[2 * a]) || !isfinite(p->pos[2 * a + 1]))
    return isfinite(v2) && isfinite(p->pos[2 * a]) && isfinite(p->pos[2 * a + 1])
               ? "moves faster than max_speed_factor x the P-wave speed"
               : "has a non-finite position or velocity";
  if (s->cfg->has_bounds) {
    const double *b = s->cfg->bounds;
    const double x = p->pos[2 * a], y = p->pos[2 * a + 1];
    if (x < b[0] || y < b[1] || x > b[2] || y > b[3])
      return "left domain.bounds";
  }
  return NULL;
}

int integ_check(sphsoil_sim *s, double *vmax_out)
{
  /* sphsoil_sim_advance checks after every step and again before the
   * next: the second time the state is the same (unless a field was set) */
  if (s->check_step == s->step && s->check_serial == s->state_serial) {
    *vmax_out = s->check_vmax;
    return SPHSOIL_OK;
  }
  double t0 = timers_now();
  const particles *p = &s->p;
  const size_t n = p->n;
  const double vlim = s->cfg->max_speed_factor * s->c_max;
  const int bounds = s->cfg->has_bounds;
  const double *bb = s->cfg->bounds;
  double vmax = 0.0;
  size_t first = SIZE_MAX;
  /* a reduction: the largest speed, and the lowest index that fails (the
   * one a serial scan would name); kick 2 of integ_step does the same */
#pragma omp parallel for num_threads(s->nthreads) schedule(static) if (n > s->omp_min_light)       \
    reduction(max                                                                                  \
              : vmax) reduction(min                                                                \
                                : first)
  for (size_t a = 0; a < n; a++) {
    if (check_bad(p, a, vlim, bounds, bb))
      first = a < first ? a : first;
    else
      vmax = check_v2(p, a) > vmax ? check_v2(p, a) : vmax;
  }
  long worst = first == SIZE_MAX ? -1 : (long)first;
  const char *why = worst >= 0 ? check_one(s, first, vlim) : NULL;
  *vmax_out = sqrt(vmax);
  timers_lap(&s->timers, PH_INTEGRATE, &t0);
  if (worst < 0) {
    s->check_step = s->step;
    s->check_serial = s->state_serial;
    s->check_vmax = *vmax_out;
  }
  if (worst >= 0) {
    const size_t a = (size_t)worst;
    snprintf(s->stop_reason, sizeof s->stop_reason,
             "unstable: particle %u %s: position (%.6g, %.6g) m, velocity (%.6g, %.6g) m/s "
             "at t = %.6g s (step %ld)",
             p->id[a], why, p->pos[2 * a], p->pos[2 * a + 1], p->vel[2 * a], p->vel[2 * a + 1],
             s->t, s->step);
    sim_set_error(s, "%s", s->stop_reason);
    return SPHSOIL_ERR_UNSTABLE;
  }
  return SPHSOIL_OK;
}
