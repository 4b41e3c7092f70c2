/*
 * mechanics.c -- the mechanics of one step: the two SPH pair passes over
 * the whole system (lib/pairs.h; the pair laws, their equations and
 * papers are in lib/pair_laws.h) and the stress update between them.
 *
 * Ono, Nishida & Kiyono (2006), 2D plane strain: the strain rate eq. (20)
 * D = (L + L^T)/2 and the spin W = (L - L^T)/2 of the velocity gradient of
 * pass 1; the Jaumann stress rate integrated with the Hughes & Winget
 * (1980) rotation Q = (I - dt W/2)^-1 (I + dt W/2), sigma <- Q sigma Q^T,
 * followed by the constitutive update with deps = D dt; sigma / rho^2 and
 * the artificial stress R (Gray, Monaghan & Swift 2001, eq. 23-26: R from
 * the tensile principal stresses, R_i = -epsilon sigma_i / rho^2) for
 * pass 2.
 *
 * The passes read the particle arrays through a narrow input (pair_in);
 * each parallel region runs the lane groups of a thread's span (or
 * dynamic chunks of them), and a particle's values do not depend on the
 * thread that forms them (lib/parallel.h).
 */
#include <math.h>
#include <omp.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "mechanics.h"
#include "pairs.h"
#include "parallel.h"
#include "sim_state.h"

/* The pair passes' input: the particle arrays they read and the case's
 * numerics. */
static pair_in pair_input(const sphsoil_sim *s)
{
  const particles *p = &s->p;
  const cfg_case *c = s->cfg;
  pair_in in;
  in.n = p->n;
  in.pos = p->pos;
  in.vel = p->vel;
  in.mass = p->mass;
  in.rho = p->rho;
  in.cs = p->cs;
  in.sr = p->sr;
  in.st = p->st;
  in.sq = p->sq;
  in.hd = p->hd;
  in.artR = p->artR;
  in.k = &s->k;
  in.per = s->per;
  pair_numerics *nm = &in.num;
  nm->cubic = s->k.type == KERNEL_CUBIC_SPLINE;
  nm->consistent = c->formulation == FORMULATION_CONSISTENT;
  /* (the consistent formulation's density is m / V, stress_span; its
   * summation only judges the correction, grad_finish) */
  nm->summation = c->density == DENSITY_SUMMATION;
  nm->correct = c->gradient_correction;
  nm->quad = c->correction_quadratic;
  nm->w0 = kernel_w(&s->k, 0.0);
  nm->support2 = s->nbr.support * s->nbr.support;
  nm->h = s->k.h;
  nm->zeta = c->visc_zeta;
  nm->eta = c->visc_eta;
  nm->visc_th2 = c->visc_theta * s->k.h * s->k.h;
  nm->hourglass = c->hourglass;
  nm->art_eps = c->art_stress;
  nm->art_n = c->art_stress_n;
  nm->art_inv_wdx = c->art_stress > 0.0 ? 1.0 / kernel_w(&s->k, c->dx) : 0.0;
  nm->cs_uniform = s->cs_uniform;
  return in;
}

static size_t stress_span(sphsoil_sim *s, size_t a0, size_t a1, double dt);

/* Particles of the stress update fused into pass 1 that follow each
 * stretch of its gradient (mech_gradient). */
#define MECH_STRESS_CHUNK 128

int mech_gradient(sphsoil_sim *s, uint64_t *pairs, mech_fused_stress *fs)
{
  const size_t n = s->p.n;
  const pair_in in = pair_input(s);
  const int consistent = s->cfg->formulation == FORMULATION_CONSISTENT;
  const pair_grad_out out = {s->p.rho,
                             s->p.L,
                             s->p.hd,
                             s->p.drho,
                             consistent ? s->p.mi : NULL,
                             consistent && s->cfg->density == DENSITY_SUMMATION ? s->p.vol : NULL,
                             s->cfg->correction_quadratic ? s->p.mq : NULL};
  const int lv = pair_level_for(n, s->lanes);
  const size_t W = (size_t)pair_lanes_width(lv);
  nbr_list *nb = &s->nbr;
  if (nbr_lanes_layout(nb, lv ? (int)W : 0))
    return -1;
  const size_t ngroups = (n + W - 1) / W;
  const size_t chunk = par_chunk(n, s->dynamic_min, ngroups, 4);
  if (fs)
    fs->done = 0;
  uint64_t total = 0;
  size_t first_bad = SIZE_MAX; /* the fused stress update's, as mech_stress_update's */
  double tg = 0.0, ts = 0.0;   /* thread 0's seconds in the two parts */
#pragma omp parallel num_threads(s->nthreads) if (n > s->omp_min_heavy) reduction(+ : total) \
    reduction(min : first_bad)
  {
    if (chunk) {
#pragma omp for schedule(dynamic, chunk)
      for (size_t g = 0; g < ngroups; g++)
        total += pair_grad_groups(&in, nb, lv, g, g + 1, &out);
    } else {
      const size_t nt = (size_t)omp_get_num_threads(), t = (size_t)omp_get_thread_num();
      size_t a0, a1; /* the particles' static split: whole groups */
      par_split_span(&s->split, n, nt, t, &a0, &a1);
      const double t0 = timers_now();
      const size_t g0 = a0 / W, g1 = a0 < a1 ? (a1 + W - 1) / W : 0;
      if (fs) {
        /* the stress update of the same span, no barrier: it reads only
         * the particle's own L, rho and stress, which no other thread's
         * gradient reads (they read positions, velocities, masses), nor
         * this thread's gradient of the next groups; so it follows the
         * gradient group by group, MECH_STRESS_CHUNK particles at a time,
         * while what the gradient wrote (L, Mh^-1, rho) is in cache */
        const size_t cg = MECH_STRESS_CHUNK / W > 0 ? MECH_STRESS_CHUNK / W : 1;
        double sg = 0.0, ss = 0.0;
        for (size_t c0 = g0; c0 < g1; c0 += cg) {
          const size_t c1 = c0 + cg < g1 ? c0 + cg : g1;
          const double u0 = timers_now();
          total += pair_grad_groups(&in, nb, lv, c0, c1, &out);
          const double u1 = timers_now();
          const size_t p1 = c1 * W < a1 ? c1 * W : a1;
          const size_t b = stress_span(s, c0 * W, p1, fs->dt);
          first_bad = b < first_bad ? b : first_bad;
          sg += u1 - u0;
          ss += timers_now() - u1;
        }
        const double *const wsum[1] = {s->work};
        par_block_sums(wsum, 1, n, a0, a1, s->parts);
        par_split_time(&s->split, nt, t, t0);
        if (t == 0) {
          tg = sg;
          ts = ss;
        }
      } else {
        total += pair_grad_groups(&in, nb, lv, g0, g1, &out);
        par_split_time(&s->split, nt, t, t0);
      }
    }
  }
  *pairs = total;
  if (fs && !chunk) {
    fs->done = 1;
    fs->stress_work = par_sum_parts(s->parts, par_nblocks(n));
    fs->bad = first_bad == SIZE_MAX ? -1 : (long)first_bad;
    fs->t_grad = tg;
    fs->t_stress = ts;
  }
  return 0;
}

/* Principal decomposition of the in-plane part of a stress for the
 * artificial stress: R = Q diag(R1, R2) Q^T. */
static void art_stress_R(double eps_art, const double sig[4], double rho, double R[3])
{
  const double sxx = sig[0], syy = sig[1], sxy = sig[3];
  const double m = 0.5 * (sxx + syy);
  const double d = 0.5 * (sxx - syy);
  const double rad = sqrt(d * d + sxy * sxy);
  const double s1 = m + rad, s2 = m - rad;
  const double ir2 = 1.0 / (rho * rho);
  const double r1 = s1 > 0 ? -eps_art * s1 * ir2 : 0.0;
  const double r2 = s2 > 0 ? -eps_art * s2 * ir2 : 0.0;
  double c2, s2t; /* cos(2 theta), sin(2 theta) of the s1 direction */
  if (rad > 0) {
    c2 = d / rad;
    s2t = sxy / rad;
  } else {
    c2 = 1.0;
    s2t = 0.0;
  }
  const double rm = 0.5 * (r1 + r2), rd = 0.5 * (r1 - r2);
  R[0] = rm + rd * c2;
  R[1] = rm - rd * c2;
  R[2] = rd * s2t;
}

/* The stress term of particle a for the forces: sigma / rho^2 (paper
 * formulation), or S = sigma Mh^-T / rho (consistent, lib/pair_laws.h). */
static inline void stress_term(sphsoil_sim *restrict s, size_t a)
{
  particles *restrict p = &s->p;
  const double *sg = p->sig + 4 * a;
  if (s->cfg->formulation == FORMULATION_CONSISTENT) {
    const double *mi = p->mi + 4 * a;
    const double ir = 1.0 / p->rho[a];
    const double sxx = sg[0] * ir, syy = sg[1] * ir, sxy = sg[3] * ir;
    double *t = p->st + 4 * a;
    t[0] = sxx * mi[0] + sxy * mi[1]; /* S_ij = sigma_ik Mh^-1_jk / rho */
    t[1] = sxx * mi[2] + sxy * mi[3];
    t[2] = sxy * mi[0] + syy * mi[1];
    t[3] = sxy * mi[2] + syy * mi[3];
    if (s->cfg->correction_quadratic) { /* T = sigma A2 / rho (lib/pair_laws.h) */
      const double *mq = p->mq + 6 * a;
      double *u = p->sq + 6 * a;
      for (int k = 0; k < 3; k++) {
        const double c = k == 1 ? 1.0 : 0.5; /* the monomials u v w of q */
        u[k] = c * (sxx * mq[k] + sxy * mq[3 + k]);
        u[3 + k] = c * (sxy * mq[k] + syy * mq[3 + k]);
      }
    }
  } else {
    const double ir2 = 1.0 / (p->rho[a] * p->rho[a]);
    p->sr[3 * a] = sg[0] * ir2;
    p->sr[3 * a + 1] = sg[1] * ir2;
    p->sr[3 * a + 2] = sg[3] * ir2;
  }
}

/* The stress update of particle a over dt (its own data only), in two
 * halves: the kinematics (midpoint gradient, Jaumann rotation, strain
 * increment) and the constitutive update, so that stress_range can form
 * the kinematics of the next particle before it updates this one. */
typedef struct {
  double rot[4], deps[4]; /* the rotated stress; the strain increment (xx yy zz xy) */
} stress_kin;

/* The kinematic half of the stress update of particle a over dt (its own
 * data only): the Jaumann-rotated stress and the strain increment; the
 * accumulated strain advanced. */
static inline stress_kin stress_kinematics(sphsoil_sim *restrict s, size_t a, double dt)
{
  particles *restrict p = &s->p;
  stress_kin k;
  /* L was taken at x^{n+1} with v^{n+1/2}; the strain increment of the
   * midpoint rule needs the gradient on the midpoint configuration,
   * G = L (I - dt/2 L)^-1 (Hughes & Winget 1980), exact for linear
   * velocity fields (e.g. rigid rotation stays strain-free). */
  const double *L0 = p->L + 4 * a;
  double La[4] = {L0[0], L0[1], L0[2], L0[3]};
  {
    const double axx = 1.0 - 0.5 * dt * L0[0], axy = -0.5 * dt * L0[1];
    const double ayx = -0.5 * dt * L0[2], ayy = 1.0 - 0.5 * dt * L0[3];
    const double det = axx * ayy - axy * ayx;
    if (det > 0.5) {
      const double ixx = ayy / det, ixy = -axy / det, iyx = -ayx / det, iyy = axx / det;
      La[0] = L0[0] * ixx + L0[1] * iyx;
      La[1] = L0[0] * ixy + L0[1] * iyy;
      La[2] = L0[2] * ixx + L0[3] * iyx;
      La[3] = L0[2] * ixy + L0[3] * iyy;
    }
  }
  const double dxx = La[0], dyy = La[3], dxy = 0.5 * (La[1] + La[2]);
  const double w = 0.5 * (La[1] - La[2]); /* W_xy */
  const double *sg = p->sig + 4 * a;
  /* Hughes-Winget rotation by the spin over dt. */
  const double h = 0.5 * dt * w;
  const double den = 1.0 / (1.0 + h * h);
  const double c = (1.0 - h * h) * den, sn = 2.0 * h * den;
  const double c2 = c * c, s2 = sn * sn, cs = c * sn;
  const double sxx = sg[0], syy = sg[1], sxy = sg[3];
  k.rot[0] = c2 * sxx + 2.0 * cs * sxy + s2 * syy;
  k.rot[1] = s2 * sxx - 2.0 * cs * sxy + c2 * syy;
  k.rot[2] = sg[2];
  k.rot[3] = cs * (syy - sxx) + (c2 - s2) * sxy;
  double *ep = p->eps + 3 * a;
  const double exx = ep[0], eyy = ep[1], exy = ep[2];
  ep[0] = c2 * exx + 2.0 * cs * exy + s2 * eyy + dxx * dt;
  ep[1] = s2 * exx - 2.0 * cs * exy + c2 * eyy + dyy * dt;
  ep[2] = cs * (eyy - exx) + (c2 - s2) * exy + dxy * dt;
  k.deps[0] = dxx * dt;
  k.deps[1] = dyy * dt;
  k.deps[2] = 0.0;
  k.deps[3] = dxy * dt;
  return k;
}

/* The material's update of the rotated stress, the stress power into
 * work[a], sigma / rho^2 for the forces.  Returns 1 if the stress is not
 * finite.  (Element-wise copies: a block copy of an array just written
 * element by element stalls on store forwarding.) */
static inline int stress_constitutive(sphsoil_sim *restrict s, size_t a, const stress_kin k,
                                      double *restrict work)
{
  particles *restrict p = &s->p;
  if (p->wall[a]) { /* a wall: its stress is the soil's, extrapolated (lib/walls.c) */
    work[a] = 0.0;
    return 0;
  }
  const double art = s->cfg->art_stress;
  double *sg = p->sig + 4 * a;
  double nsg[4];
  nsg[0] = k.rot[0];
  nsg[1] = k.rot[1];
  nsg[2] = k.rot[2];
  nsg[3] = k.rot[3];
  const mat_params *mp = &s->mats[p->mat[a]];
  unsigned fl = p->flags[a];
  double kap = p->kappa[a];
  int rc = mp->model->update(mp, nsg, k.deps, &kap, &fl, NULL);
  const double vol = p->mass[a] / p->rho[a];
  /* Midpoint stress power over the step. */
  work[a] = vol * (0.5 * (k.rot[0] + nsg[0]) * k.deps[0] + 0.5 * (k.rot[1] + nsg[1]) * k.deps[1] +
                   2.0 * 0.5 * (k.rot[3] + nsg[3]) * k.deps[3]);
  sg[0] = nsg[0];
  sg[1] = nsg[1];
  sg[2] = nsg[2];
  sg[3] = nsg[3];
  p->kappa[a] = kap;
  p->flags[a] = (fl & MAT_FLAG_TENSION) ? fl | MAT_FLAG_CRACKED : fl;
  if (art > 0.0)
    art_stress_R(art, sg, p->rho[a], p->artR + 3 * a);
  stress_term(s, a);
  return rc != 0 || !isfinite(sg[0]) || !isfinite(sg[1]) || !isfinite(sg[2]) || !isfinite(sg[3]);
}

/* The stress update of particles a0 .. a1 - 1, software pipelined: the
 * kinematics of particle a + 1 (short, independent, division-latency
 * bound) go before the constitutive update of a, so the two overlap
 * instead of each particle waiting on its own chain; the same operations
 * on the same operands.  Returns the lowest index whose stress is not
 * finite, or SIZE_MAX. */
static size_t stress_range(sphsoil_sim *restrict s, size_t a0, size_t a1, double dt,
                           double *restrict work)
{
  size_t bad = SIZE_MAX;
  if (a0 >= a1)
    return bad;
  stress_kin nk = stress_kinematics(s, a0, dt);
  for (size_t a = a0; a < a1; a++) {
    const stress_kin k = nk;
    if (a + 1 < a1)
      nk = stress_kinematics(s, a + 1, dt);
    if (stress_constitutive(s, a, k, work) && bad == SIZE_MAX)
      bad = a;
  }
  return bad;
}

/* The stress update of particles a0 .. a1 - 1 over dt, the continuity
 * density advanced first (its rate from pass 1; dt > 0), the stress power
 * into s->work: what every span or chunk of mech_stress_update and of the
 * update fused into pass 1 runs.  Returns stress_range's index. */
static size_t stress_span(sphsoil_sim *s, size_t a0, size_t a1, double dt)
{
  particles *p = &s->p;
  size_t bad = SIZE_MAX;
  if (dt > 0.0 && s->cfg->formulation == FORMULATION_CONSISTENT) {
    /* V^{n+1} = V^n / det(I - dt L): L, taken at x^{n+1} with v^{n+1/2},
     * is B (I + dt B)^-1 for a linear field v^{n+1/2} = B x^n, whose step
     * x^{n+1} = (I + dt B) x^n has det(I + dt B) = 1 / det(I - dt L).  So
     * V = V0 det F exactly for homogeneous deformation, wherever the
     * corrected gradient is exact; the summation density is m / V then
     * (docs/design.md section 2.4). */
    const int summation = s->cfg->density == DENSITY_SUMMATION;
    for (size_t a = a0; a < a1; a++) {
      const double *L = p->L + 4 * a;
      const double det = (1.0 - dt * L[0]) * (1.0 - dt * L[3]) - dt * dt * (L[1] * L[2]);
      if (!(det > 0.0) && bad == SIZE_MAX)
        bad = a;
      p->vol[a] /= det;
      if (summation)
        p->rho[a] = p->mass[a] / p->vol[a];
    }
  }
  if (dt > 0.0 && s->cfg->density == DENSITY_CONTINUITY) {
    for (size_t a = a0; a < a1; a++)
      p->rho[a] += dt * p->drho[a];
  }
  const size_t b = stress_range(s, a0, a1, dt, s->work);
  return b < bad ? b : bad;
}

int mech_stress_update(sphsoil_sim *s, double dt, double *stress_work, long *bad)
{
  const size_t n = s->p.n;
  /* Per-particle work, summed in a fixed order so results do not depend
   * on the thread count. */
  double *work = s->work;
  size_t first_bad = SIZE_MAX; /* the lowest index, whatever the threads */
  const double *const wsum[1] = {work};
  const size_t chunk = par_chunk(s->p.n, s->dynamic_min, n, 32);
#pragma omp parallel num_threads(s->nthreads) if (n > s->omp_min_heavy) reduction(min : first_bad)
  {
    const size_t nt = (size_t)omp_get_num_threads(), t = (size_t)omp_get_thread_num();
    size_t a0, a1;
    par_split_span(&s->split, n, nt, t, &a0, &a1);
    if (chunk) {
      const size_t nchunks = (n + chunk - 1) / chunk;
#pragma omp for schedule(dynamic, 1)
      for (size_t c = 0; c < nchunks; c++) {
        const size_t c0 = c * chunk, c1 = c0 + chunk < n ? c0 + chunk : n;
        const size_t b = stress_span(s, c0, c1, dt);
        first_bad = b < first_bad ? b : first_bad;
      }
    } else {
      const double t0 = timers_now(); /* no barrier after: the sums take this span */
      const size_t b = stress_span(s, a0, a1, dt);
      first_bad = b < first_bad ? b : first_bad;
      par_split_time(&s->split, nt, t, t0);
    }
    par_block_sums(wsum, 1, n, a0, a1, s->parts);
  }
  *stress_work = par_sum_parts(s->parts, par_nblocks(n));
  *bad = first_bad == SIZE_MAX ? -1 : (long)first_bad;
  return 0;
}

/* sigma / rho^2 of every particle (p->sr), for the forces; the stress
 * update forms it as it goes, this is for the rates without one. */
void mech_stress_ratio(sphsoil_sim *s)
{
  const size_t n = s->p.n;
#pragma omp parallel for num_threads(s->nthreads) schedule(static) if (n > s->omp_min_light)
  for (size_t a = 0; a < n; a++)
    stress_term(s, a);
}

/* Pair pass 2 (needs p->sr of this step). */
void mech_forces(sphsoil_sim *s, double *visc_power)
{
  mech_forces_then(s, visc_power, NULL);
}

int mech_forces_then(sphsoil_sim *s, double *visc_power, mech_then *th)
{
  const size_t n = s->p.n;
  const pair_in in = pair_input(s);
  const pair_force_out out = {s->p.acc_int, visc_power};
  const int lv = s->nbr.lw > 0 ? pair_level_for(n, s->lanes) : 0; /* as pass 1 laid out F */
  const size_t W = (size_t)pair_lanes_width(lv);
  const nbr_list *nb = &s->nbr;
  const size_t ngroups = (n + W - 1) / W;
  const double *const wsum[1] = {visc_power};
  const size_t chunk = par_chunk(n, s->dynamic_min, ngroups, 4);
  if (th && chunk)
    return 0;
  if (th && th->pre)
    th->pre(s, th->ctx);
  double *vparts = th ? s->parts + 4 * par_nblocks(n) : s->parts;
  double tf = 0.0;
#pragma omp parallel num_threads(s->nthreads) if (n > s->omp_min_heavy)
  {
    const size_t nt = (size_t)omp_get_num_threads(), t = (size_t)omp_get_thread_num();
    size_t a0, a1;
    par_split_span(&s->split, n, nt, t, &a0, &a1);
    if (chunk) {
#pragma omp for schedule(dynamic, chunk)
      for (size_t g = 0; g < ngroups; g++)
        pair_force_groups(&in, nb, lv, g, g + 1, &out);
    } else {
      const double t0 = timers_now(); /* no barrier after: the sums take this span */
      const size_t g1 = a0 < a1 ? (a1 + W - 1) / W : 0;
      pair_force_groups(&in, nb, lv, a0 / W, g1, &out);
      par_split_time(&s->split, nt, t, t0);
      if (th && t == 0)
        tf = timers_now() - t0;
    }
    if (visc_power)
      par_block_sums(wsum, 1, n, a0, a1, vparts);
    if (th) {
#pragma omp barrier
      th->fn(s, a0, a1, (int)t, th->ctx);
    }
  }
  s->visc_sum = visc_power ? par_sum_parts(vparts, par_nblocks(n)) : 0.0;
  if (th)
    th->t_forces = tf;
  return 1;
}
