/*
 * walls.c -- walls whose stress and velocity are extrapolated from the
 * adjacent soil (see walls.h; the equations are docs/design.md section
 * 2.11).
 *
 * For a wall particle w and the soil particles f in its support, with
 * W_wf the kernel, S = sum_f W_wf and r_wf = x_w - x_f:
 *
 *   n        = the unit normal from the wall into the soil: one per wall
 *              body, the case's "normal" or the direction of sum_w -sum_f
 *              r_wf W_wf over its particles (a wall is a plane: a wall of
 *              several faces is several bodies)
 *   v~       = sum_f v_f W_wf / S
 *   sigma~   = sum_f sigma_f W_wf / S
 *   d        = sum_f rho_f (r_wf . n) W_wf / S       (<= 0: mass-weighted depth)
 *   b        = a_w - g
 *   sigma_w  = sigma~ + d (b (x) n + n (x) b - (b . n) n (x) n)
 *
 * The last term is Adami, Hu & Adams (2012, eq. 23) for a stress tensor:
 * it puts the traction sigma_w n = sigma~ n + d b that the equilibrium
 * div sigma = rho (a - g) gives across the layer between the soil and
 * the wall (for a pressure, sigma = -p I, eq. 23 itself).  Then the
 * condition, on the tangential traction tau = t . sigma_w n (t = e_z x n):
 *   no_slip    as is; v_w = 2 v_imposed - v~ (eq. 22: the mirror)
 *   free_slip  tau_w = -tau (the mirror image: the traction on the wall
 *              plane is zero); the normal part of v mirrored, the
 *              tangential part v~'s
 *   friction   as no_slip while |tau| <= tau_max = max(0, -sigma_n tan
 *              delta + adhesion); beyond, the particle slides: tau_w =
 *              2 s tau_max - tau (the mean over the plane is s tau_max, s
 *              the sign of tau when it started) and v_t free as in
 *              free_slip, until the soil's slip along t stops or turns
 *              against s.
 * A wall particle with no soil in its support carries no stress and its
 * imposed velocity.
 *
 * Consistent formulation (docs/design.md sections 2.10, 2.11): the wall
 * particle's volume is the lattice's, m / rho0, and its stress term S_w =
 * sigma_w Mh_w^-T / rho_w with Mh_w^-1 = R (sum_f rho_f Mh_f^-1 W_wf / S) R
 * / rho_w, R = I - 2 n (x) n: the mirror image of the soil's correction
 * (I / rho_w^2 where the soil's support is full, so a uniform stress
 * leaves the soil next to the wall in equilibrium).  The power the walls
 * exchange with the soil through the pair sums is booked to the boundary
 * work (section 2.16, walls_restore).
 */
#include <math.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>

#include "walls.h"

#include "sim_state.h"

/* Per particle in s->wall_buf: the normal, the imposed acceleration and
 * v~ of this step (then 2 per body: the body's normal). */
#define WALL_BUF 6

int walls_init(sphsoil_sim *s)
{
  particles *p = &s->p;
  s->nwall = 0;
  for (size_t a = 0; a < p->n; a++) {
    s->nwall += p->wall[a] != WALL_MATERIAL;
    p->wvel[2 * a] = p->vel[2 * a];
    p->wvel[2 * a + 1] = p->vel[2 * a + 1];
  }
  s->wall_primed = 1; /* p->wvel: the imposed velocities at the start */
  if (!s->nwall)
    return 0;
  s->wall_buf = calloc(WALL_BUF * p->n + 2 * s->cfg->nbodies, sizeof *s->wall_buf);
  return s->wall_buf ? 0 : -1;
}

void walls_list(sphsoil_sim *s)
{
  /* the consistent formulation's walls of two bodies do not interact
   * (docs/design.md section 2.11); the paper formulation's keep the
   * results before */
  const int sep = s->nwall && s->cfg->formulation == FORMULATION_CONSISTENT;
  s->nbr.sep_tag = sep ? s->p.wall : NULL;
  s->nbr.sep_group = sep ? s->p.body : NULL;
}

/* The sums of wall particle a over the soil of its row: S, sum v W,
 * sum r W and (when sig) sum sigma W, sum rho r W and, in the consistent
 * formulation, sum rho Mh^-1 W. */
typedef struct {
  double S, v[2], r[2], sg[4], rr[2], mi[4];
} wall_sums;

static wall_sums wall_row(const sphsoil_sim *s, size_t a, int sig)
{
  const particles *p = &s->p;
  const nbr_list *nb = &s->nbr;
  wall_sums w;
  memset(&w, 0, sizeof w);
  const double xa = p->pos[2 * a], ya = p->pos[2 * a + 1];
  /* the soil's correction, for the consistent formulation's walls */
  const int mi = sig && s->cfg->formulation == FORMULATION_CONSISTENT;
  for (uint64_t q = nb->start[a]; q < nb->start[a + 1]; q++) {
    const size_t b = nb->j[q];
    if (p->kind[b] != KIND_SOIL)
      continue;
    const double rx = nbr_dx(&s->per, xa, p->pos[2 * b]), ry = ya - p->pos[2 * b + 1];
    const double wk = kernel_w(&s->k, sqrt(rx * rx + ry * ry));
    if (!(wk > 0.0))
      continue;
    w.S += wk;
    w.r[0] += rx * wk;
    w.r[1] += ry * wk;
    if (sig) {
      const double *sb = p->sig + 4 * b;
      for (int i = 0; i < 4; i++)
        w.sg[i] += sb[i] * wk;
      w.rr[0] += p->rho[b] * rx * wk;
      w.rr[1] += p->rho[b] * ry * wk;
      if (mi)
        for (int i = 0; i < 4; i++)
          w.mi[i] += p->rho[b] * p->mi[4 * b + i] * wk;
    } else {
      w.v[0] += p->vel[2 * b] * wk;
      w.v[1] += p->vel[2 * b + 1] * wk;
    }
  }
  return w;
}

/* The consistent formulation's Mh_w^-1 of a wall particle (its sums w,
 * S > 0; the wall's normal n, its density rho): R (sum_f rho_f Mh_f^-1
 * W_wf / S) R / rho, R = I - 2 n (x) n, the mirror image across the wall
 * of the soil's correction: rho Mh^-1 = I where the soil's support is
 * full, and at a free edge the ghost carries the edge's truncation
 * (docs/design.md section 2.11). */
static void wall_mirror_mi(const wall_sums *w, double nx, double ny, double rho, double mw[4])
{
  const double R[4] = {1.0 - 2.0 * nx * nx, -2.0 * nx * ny, -2.0 * nx * ny, 1.0 - 2.0 * ny * ny};
  const double q = 1.0 / (w->S * rho);
  const double A[4] = {w->mi[0] * q, w->mi[1] * q, w->mi[2] * q, w->mi[3] * q};
  const double T[4] = {R[0] * A[0] + R[1] * A[2], R[0] * A[1] + R[1] * A[3],
                       R[2] * A[0] + R[3] * A[2], R[2] * A[1] + R[3] * A[3]};
  mw[0] = T[0] * R[0] + T[1] * R[2];
  mw[1] = T[0] * R[1] + T[1] * R[3];
  mw[2] = T[2] * R[0] + T[3] * R[2];
  mw[3] = T[2] * R[1] + T[3] * R[3];
}

void walls_velocity(sphsoil_sim *s, double dt)
{
  if (!s->nwall)
    return;
  particles *p = &s->p;
  nbr_list *nb = &s->nbr;
  const size_t n = p->n, nbod = s->cfg->nbodies;
  double *bn = s->wall_buf + WALL_BUF * n; /* 2 per body: the normal */
  /* the acceleration from the imposed velocities of two evaluations */
  const int primed = dt > 0.0 && s->wall_primed;
  s->wall_primed = 1;
  /* the walls' rows in summation order (as pass 1 would put them; a
   * re-sorted row marks its lane group for copying) */
  for (size_t a = 0; a < n; a++)
    if (p->wall[a] && nbr_fix_row(nb, a) && nb->lw > 0 && nb->gstale)
      nb->gstale[a / (size_t)nb->lw] = 1;
#pragma omp parallel for num_threads(s->nthreads) schedule(static) if (n > s->omp_min_light)
  for (size_t a = 0; a < n; a++) {
    if (!p->wall[a])
      continue;
    double *v = p->vel + 2 * a, *wv = p->wvel + 2 * a, *buf = s->wall_buf + WALL_BUF * a;
    buf[2] = primed ? (v[0] - wv[0]) / dt : 0.0;
    buf[3] = primed ? (v[1] - wv[1]) / dt : 0.0;
    wv[0] = v[0]; /* imposed at this time */
    wv[1] = v[1];
    const wall_sums w = wall_row(s, a, 0);
    buf[0] = -w.r[0]; /* towards the soil */
    buf[1] = -w.r[1];
    buf[4] = w.S > 0.0 ? w.v[0] / w.S : NAN; /* v~ */
    buf[5] = w.S > 0.0 ? w.v[1] / w.S : NAN;
  }
  /* one normal per wall body (a wall is a plane, docs/design.md section
   * 2.11), summed in solver order */
  for (size_t k = 0; k < 2 * nbod; k++)
    bn[k] = 0.0;
  for (size_t a = 0; a < n; a++)
    if (p->wall[a]) {
      bn[2 * (size_t)p->body[a]] += s->wall_buf[WALL_BUF * a];
      bn[2 * (size_t)p->body[a] + 1] += s->wall_buf[WALL_BUF * a + 1];
    }
  for (size_t k = 0; k < nbod; k++) {
    const double *cn = s->cfg->bodies[k].wall_normal;
    if (cn[0] != 0.0 || cn[1] != 0.0) { /* the case's */
      bn[2 * k] = cn[0];
      bn[2 * k + 1] = cn[1];
      continue;
    }
    const double m = hypot(bn[2 * k], bn[2 * k + 1]);
    bn[2 * k] = m > 0.0 ? bn[2 * k] / m : 0.0;
    bn[2 * k + 1] = m > 0.0 ? bn[2 * k + 1] / m : 0.0;
  }
  for (size_t a = 0; a < n; a++) {
    if (!p->wall[a])
      continue;
    double *v = p->vel + 2 * a, *buf = s->wall_buf + WALL_BUF * a;
    const double nr[2] = {bn[2 * (size_t)p->body[a]], bn[2 * (size_t)p->body[a] + 1]};
    buf[0] = nr[0];
    buf[1] = nr[1];
    if (isnan(buf[4]))
      continue; /* no soil near: the imposed velocity */
    const double vi[2] = {v[0], v[1]}, vt[2] = {buf[4], buf[5]};
    if (p->flags[a] & WALL_FLAG_SLIDING) {
      /* the soil's slip along t = e_z x n, against the wall; sliding
       * ends when it stops or turns against the traction's sign */
      const double slip = -(vt[0] - vi[0]) * nr[1] + (vt[1] - vi[1]) * nr[0];
      if ((p->flags[a] & WALL_FLAG_SLIDE_NEG) ? slip >= 0.0 : slip <= 0.0)
        p->flags[a] &= ~(WALL_FLAG_SLIDING | WALL_FLAG_SLIDE_NEG);
    }
    const int slip = p->wall[a] == WALL_FREE_SLIP ||
                     (p->wall[a] == WALL_FRICTION && (p->flags[a] & WALL_FLAG_SLIDING));
    if (!slip) {
      v[0] = 2.0 * vi[0] - vt[0];
      v[1] = 2.0 * vi[1] - vt[1];
    } else {
      /* v_n mirrored about the imposed one, v_t = v~_t */
      const double un = 2.0 * (vi[0] * nr[0] + vi[1] * nr[1]) - (vt[0] * nr[0] + vt[1] * nr[1]);
      const double ut = -vt[0] * nr[1] + vt[1] * nr[0];
      v[0] = un * nr[0] - ut * nr[1];
      v[1] = un * nr[1] + ut * nr[0];
    }
  }
}

void walls_stress(sphsoil_sim *s, const double g[2])
{
  if (!s->nwall)
    return;
  particles *p = &s->p;
  const size_t n = p->n;
  const int consistent = s->cfg->formulation == FORMULATION_CONSISTENT;
#pragma omp parallel for num_threads(s->nthreads) schedule(static) if (n > s->omp_min_light)
  for (size_t a = 0; a < n; a++) {
    if (!p->wall[a])
      continue;
    const cfg_body *bd = &s->cfg->bodies[p->body[a]];
    const double *buf = s->wall_buf + WALL_BUF * a;
    double *sg = p->sig + 4 * a;
    const double rho = s->mats[p->mat[a]].rho0;
    p->rho[a] = rho;
    const wall_sums w = wall_row(s, a, 1);
    if (!(w.S > 0.0)) {
      sg[0] = sg[1] = sg[2] = sg[3] = 0.0;
    } else {
      const double iS = 1.0 / w.S, nx = buf[0], ny = buf[1];
      const double bx = buf[2] - g[0], by = buf[3] - g[1];
      const double d = (w.rr[0] * nx + w.rr[1] * ny) * iS;
      const double bn = bx * nx + by * ny;
      double sxx = w.sg[0] * iS + d * (2.0 * bx * nx - bn * nx * nx);
      double syy = w.sg[1] * iS + d * (2.0 * by * ny - bn * ny * ny);
      double sxy = w.sg[3] * iS + d * (bx * ny + by * nx - bn * nx * ny);
      const double tx = -ny, ty = nx;
      const double tau = tx * (sxx * nx + sxy * ny) + ty * (sxy * nx + syy * ny);
      double tau_w = tau;
      if (p->wall[a] == WALL_FREE_SLIP) {
        tau_w = -tau;
      } else if (p->wall[a] == WALL_FRICTION) {
        const double sn = nx * (sxx * nx + sxy * ny) + ny * (sxy * nx + syy * ny);
        const double lim = fmax(0.0, -sn * bd->wall_tan_delta + bd->wall_adhesion);
        if (!(p->flags[a] & WALL_FLAG_SLIDING) && fabs(tau) > lim)
          p->flags[a] |= WALL_FLAG_SLIDING | (tau < 0.0 ? WALL_FLAG_SLIDE_NEG : 0u);
        if (p->flags[a] & WALL_FLAG_SLIDING)
          tau_w = 2.0 * ((p->flags[a] & WALL_FLAG_SLIDE_NEG) ? -lim : lim) - tau;
      }
      /* tau replaced: sigma += (tau_w - tau) (n (x) t + t (x) n) */
      const double dt = tau_w - tau;
      sxx += dt * 2.0 * nx * tx;
      syy += dt * 2.0 * ny * ty;
      sxy += dt * (nx * ty + ny * tx);
      sg[0] = sxx;
      sg[1] = syy;
      sg[2] = w.sg[2] * iS;
      sg[3] = sxy;
    }
    const double ir2 = 1.0 / (rho * rho);
    p->sr[3 * a] = sg[0] * ir2;
    p->sr[3 * a + 1] = sg[1] * ir2;
    p->sr[3 * a + 2] = sg[3] * ir2;
    if (consistent) {
      /* S_w = sigma_w Mh_w^-T / rho_w with Mh_w^-1 the mirror image of the
       * soil's (docs/design.md section 2.11) */
      p->vol[a] = p->mass[a] / rho;
      double mw[4] = {1.0 / rho, 0.0, 0.0, 1.0 / rho};
      if (w.S > 0.0)
        wall_mirror_mi(&w, buf[0], buf[1], rho, mw);
      const double ir = 1.0 / rho;
      const double sxx = sg[0] * ir, syy = sg[1] * ir, sxy = sg[3] * ir;
      double *t = p->st + 4 * a;
      t[0] = sxx * mw[0] + sxy * mw[1];
      t[1] = sxx * mw[2] + sxy * mw[3];
      t[2] = sxy * mw[0] + syy * mw[1];
      t[3] = sxy * mw[2] + syy * mw[3];
    }
    if (p->artR)
      p->artR[3 * a] = p->artR[3 * a + 1] = p->artR[3 * a + 2] = 0.0;
  }
}

void walls_restore(sphsoil_sim *s, double dt)
{
  if (!s->nwall)
    return;
  particles *p = &s->p;
  const size_t n = p->n;
  if (dt > 0.0 && s->cfg->formulation == FORMULATION_CONSISTENT) {
    /* The power the walls put into the soil through the pair sums
     * (docs/design.md section 2.16): per wall particle, with the ghost
     * velocity v_w still in p->vel,
     *   P_w = -m_w (sum_b m_b (v_b - v_w) . S_w grad_w W_wb + v_w . a_w),
     * less what the kicks book, -m_w v_imposed . a_w: into wall_buf[4]. */
    const nbr_list *nb = &s->nbr;
#pragma omp parallel for num_threads(s->nthreads) schedule(static) if (n > s->omp_min_light)
    for (size_t a = 0; a < n; a++) {
      if (!p->wall[a])
        continue;
      const double xa = p->pos[2 * a], ya = p->pos[2 * a + 1];
      const double vx = p->vel[2 * a], vy = p->vel[2 * a + 1], *t = p->st + 4 * a;
      double sum = 0.0;
      for (uint64_t q = nb->start[a]; q < nb->start[a + 1]; q++) {
        const size_t b = nb->j[q];
        const double rx = nbr_dx(&s->per, xa, p->pos[2 * b]), ry = ya - p->pos[2 * b + 1];
        double wk, fk;
        kernel_wf(&s->k, sqrt(rx * rx + ry * ry), &wk, &fk);
        if (!(wk > 0.0))
          continue;
        const double gx = fk * rx, gy = fk * ry; /* grad_w W_wb */
        const double dvx = p->vel[2 * b] - vx, dvy = p->vel[2 * b + 1] - vy;
        sum += p->mass[b] * (dvx * (t[0] * gx + t[1] * gy) + dvy * (t[2] * gx + t[3] * gy));
      }
      const double *ac = p->acc_int + 2 * a, *wv = p->wvel + 2 * a;
      s->wall_buf[WALL_BUF * a + 4] =
          -p->mass[a] * (sum + (vx - wv[0]) * ac[0] + (vy - wv[1]) * ac[1]);
    }
    double pw = 0.0;
    for (size_t a = 0; a < n; a++)
      if (p->wall[a])
        pw += s->wall_buf[WALL_BUF * a + 4];
    s->energy.boundary += dt * pw;
  }
  for (size_t a = 0; a < n; a++)
    if (p->wall[a]) {
      p->vel[2 * a] = p->wvel[2 * a];
      p->vel[2 * a + 1] = p->wvel[2 * a + 1];
    }
}
