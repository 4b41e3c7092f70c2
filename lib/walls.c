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
 *   friction   as no_slip while the traction it transmits, T (the
 *              tangential force of its pairs with the soil in the momentum
 *              sums over the force a uniform shear of 1 Pa would give), is
 *              within tau_max = max(0, -sigma* tan delta + adhesion);
 *              beyond, the particle slides: tau_w is set so that T = s
 *              tau_max (s the sign of T when it started), v_t is free as
 *              in free_slip and the hourglass damping sees the soil's
 *              mirrored strain rate, until the soil's slip along t stops or
 *              turns against s.  sigma* is the normal traction it
 *              transmits likewise, sigma_n, while it sticks; while it
 *              slides it follows sigma_n over a slip of a quarter spacing
 *              (Prakash & Clifton 1993): see wall_friction.
 * A wall particle with no soil in its support carries no stress and its
 * imposed velocity.
 *
 * Consistent formulation (docs/design.md sections 2.10, 2.11): the wall
 * particle's volume is the lattice's, m / rho0, and its stress term S_w =
 * sigma_w Mh_w^-T / rho_w with Mh_w^-1 = R (sum_f rho_f Mh_f^-1 W_wf / S) R
 * / rho_w, R = I - 2 n (x) n: the mirror image of the soil's correction
 * (I / rho_w^2 where the soil's support is full, so a uniform stress
 * leaves the soil next to the wall in equilibrium).  A free-slip wall
 * particle there is a mirror ghost instead: it takes the values of its
 * partner, the soil particle nearest to its mirror image x_m across the
 * wall plane, mirrored by R (sigma_w = R sigma_m R + d (b (x) n + n (x) b
 * - (b . n) n (x) n), d = rho_m (x_w - x_m) . n; v_w = R v_m with the
 * normal part about the imposed; Mh_w^-1 from rho_m Mh_m^-1), the kernel
 * averages where it has none.  The power the walls exchange with the soil
 * through the pair sums is booked to the boundary work (section 2.16,
 * walls_restore).
 */
#include <math.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>

#include "walls.h"

#include "sim_state.h"

/* Per particle in s->wall_buf: the normal, the imposed acceleration, v~
 * of this step, the mirror partner, (x_w - x_m) . n and the partner's id
 * (the next search's start) (then 2 per body:
 * the body's normal, 1 per body: the largest n . x of its
 * particles, and last the step of this evaluation, s). */
#define WALL_BUF 9

/* The slip over which a sliding friction wall particle's strength follows
 * its normal stress, in lattice spacings (wall_friction). */
#define WALL_SLIP_LENGTH 0.25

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
  s->wall_buf = calloc(WALL_BUF * p->n + 3 * s->cfg->nbodies + 1, sizeof *s->wall_buf);
  if (s->wall_buf)
    for (size_t a = 0; a < p->n; a++)
      s->wall_buf[WALL_BUF * a + 8] = -1.0;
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
 * sum r W and (when sig) sum sigma W, sum rho r W, sum hd W (the
 * hourglass damping's strain rate) and, in the consistent formulation,
 * sum rho Mh^-1 W. */
typedef struct {
  double S, v[2], r[2], sg[4], rr[2], mi[4], hd[3];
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
      for (int i = 0; i < 3; i++)
        w.hd[i] += p->hd[3 * b + i] * wk;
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

/* Whether wall particle a takes a mirror partner: a free-slip wall of the
 * consistent formulation (docs/design.md section 2.11). */
static int wall_mirror_on(const sphsoil_sim *s, size_t a)
{
  return s->p.wall[a] == WALL_FREE_SLIP && s->cfg->formulation == FORMULATION_CONSISTENT;
}

/* squared distance of soil particle b from (x, y) */
static double wall_d2(const sphsoil_sim *s, size_t b, double x, double y)
{
  const double rx = nbr_dx(&s->per, x, s->p.pos[2 * b]), ry = y - s->p.pos[2 * b + 1];
  return rx * rx + ry * ry;
}

/* The mirror partners: for wall particle a of a free-slip wall, the soil
 * particle nearest to its mirror image x_m across the wall plane (half a
 * spacing in front of the body's front row), into buf[6], and (x_a - x_m)
 * . n into buf[7] (NAN: no soil particle within half a spacing of x_m).
 * The search walks from the last partner (buf[8], its id) through the
 * soil's rows to the nearest (the lowest index of equals), from a scan of
 * the whole soil when there is none.  Within half a spacing of x_m the
 * walk's end is the nearest of all (any nearer particle is in its row), so
 * the start is a hint only: a resumed run, which scans, finds the same. */
static void wall_mirror_partners(sphsoil_sim *s, const double *bn)
{
  particles *p = &s->p;
  const nbr_list *nb = &s->nbr;
  const size_t n = p->n, nbod = s->cfg->nbodies;
  double *pl = s->wall_buf + WALL_BUF * n + 2 * nbod; /* per body: max n . x */
  for (size_t k = 0; k < nbod; k++)
    pl[k] = -HUGE_VAL;
  for (size_t a = 0; a < n; a++)
    if (p->wall[a]) {
      const size_t k = (size_t)p->body[a];
      pl[k] = fmax(pl[k], bn[2 * k] * p->pos[2 * a] + bn[2 * k + 1] * p->pos[2 * a + 1]);
    }
  const double dx = s->cfg->dx;
  for (size_t a = 0; a < n; a++) {
    if (!wall_mirror_on(s, a))
      continue;
    double *buf = s->wall_buf + WALL_BUF * a;
    const size_t k = (size_t)p->body[a];
    const double nx = bn[2 * k], ny = bn[2 * k + 1];
    const double d = pl[k] + 0.5 * dx - (nx * p->pos[2 * a] + ny * p->pos[2 * a + 1]);
    const double xm = p->pos[2 * a] + 2.0 * d * nx, ym = p->pos[2 * a + 1] + 2.0 * d * ny;
    /* the last partner, by its id (the particles are reordered) */
    long b = buf[8] >= 0.0 ? (long)s->inv_id[(size_t)buf[8]] : -1;
    if (b < 0 || p->kind[b] != KIND_SOIL) {
      b = -1;
      double best = HUGE_VAL;
      for (size_t c = 0; c < n; c++)
        if (p->kind[c] == KIND_SOIL) {
          const double d2 = wall_d2(s, c, xm, ym);
          if (d2 < best) {
            best = d2;
            b = (long)c;
          }
        }
    }
    /* walk to the nearest through the soil's rows */
    for (int it = 0; b >= 0 && it < 64; it++) {
      double best = wall_d2(s, (size_t)b, xm, ym);
      long nbst = b;
      for (uint64_t q = nb->start[b]; q < nb->start[b + 1]; q++) {
        const size_t c = nb->j[q];
        if (p->kind[c] != KIND_SOIL)
          continue;
        const double d2 = wall_d2(s, c, xm, ym);
        if (d2 < best || (d2 == best && (long)c < nbst)) {
          best = d2;
          nbst = (long)c;
        }
      }
      if (nbst == b)
        break;
      b = nbst;
    }
    buf[6] = (double)b;
    buf[8] = b >= 0 ? (double)p->id[b] : -1.0;
    const int ok = b >= 0 && wall_d2(s, (size_t)b, xm, ym) < 0.25 * dx * dx;
    buf[7] = ok ? -2.0 * d : NAN;
  }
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
  s->wall_buf[WALL_BUF * n + 3 * nbod] = dt; /* for wall_friction */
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
  wall_mirror_partners(s, bn);
  for (size_t a = 0; a < n; a++) {
    if (!p->wall[a])
      continue;
    double *v = p->vel + 2 * a, *buf = s->wall_buf + WALL_BUF * a;
    const double nr[2] = {bn[2 * (size_t)p->body[a]], bn[2 * (size_t)p->body[a] + 1]};
    buf[0] = nr[0];
    buf[1] = nr[1];
    if (wall_mirror_on(s, a) && !isnan(buf[7])) {
      /* the partner's velocity mirrored, its normal part about the imposed */
      const double *vm = p->vel + 2 * (size_t)buf[6];
      const double vmn = vm[0] * nr[0] + vm[1] * nr[1], vin = v[0] * nr[0] + v[1] * nr[1];
      v[0] = vm[0] + 2.0 * (vin - vmn) * nr[0];
      v[1] = vm[1] + 2.0 * (vin - vmn) * nr[1];
      continue;
    }
    if (isnan(buf[4])) { /* no soil near: the imposed velocity */
      if (p->wall[a] == WALL_FRICTION)
        p->flags[a] &= ~(WALL_FLAG_SLIDING | WALL_FLAG_SLIDE_NEG | WALL_FLAG_COVERED);
      continue;
    }
    const double vi[2] = {v[0], v[1]}, vt[2] = {buf[4], buf[5]};
    /* the soil's slip along t = e_z x n, against the wall */
    const double us = -(vt[0] - vi[0]) * nr[1] + (vt[1] - vi[1]) * nr[0];
    if (p->wall[a] == WALL_FRICTION && !(p->flags[a] & WALL_FLAG_COVERED)) {
      /* soil that reaches the particle while it slips goes on sliding
       * (Coulomb: the friction, at most tau_max, has to stop it; as a
       * no-slip ghost the particle would stop it at once, with the
       * viscosity and the hourglass damping beyond the bound) */
      p->flags[a] |= WALL_FLAG_COVERED;
      if (us != 0.0)
        p->flags[a] |= WALL_FLAG_SLIDING | (us < 0.0 ? WALL_FLAG_SLIDE_NEG : 0u);
    } else if (p->flags[a] & WALL_FLAG_SLIDING) {
      /* sliding ends when the slip stops or turns against the traction's
       * sign */
      if ((p->flags[a] & WALL_FLAG_SLIDE_NEG) ? us >= 0.0 : us <= 0.0)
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

/* The stress term S = X M^-T / r of the symmetric stress X (xx yy xy)
 * with the inverse correction M (xx xy yx yy), ir = 1 / r: S as the
 * momentum sums take it (xx xy yx yy; lib/pair_laws.h, law_momentum). */
static void wall_term(double xx, double yy, double xy, const double M[4], double ir, double S[4])
{
  S[0] = (xx * M[0] + xy * M[1]) * ir;
  S[1] = (xx * M[2] + xy * M[3]) * ir;
  S[2] = (xy * M[0] + yy * M[1]) * ir;
  S[3] = (xy * M[2] + yy * M[3]) * ir;
}

/* u . (S g) */
static double wall_dot(const double S[4], double ux, double uy, double gx, double gy)
{
  return ux * (S[0] * gx + S[1] * gy) + uy * (S[2] * gx + S[3] * gy);
}

/* The friction condition of wall particle a (docs/design.md section
 * 2.11): w its sums over the soil (S > 0), sg its stress as a no-slip
 * wall's (xx yy zz xy), replaced by the sliding one; mw its Mh^-1, rho
 * its density, n the wall's normal.
 *
 * The soil feels the wall through the pairs of the momentum sums: on soil
 * particle b, m_b m_a (S_b + S_a) F_ab (x_b - x_a) (lib/pair_laws.h), so
 * the plane's traction is the mean of the two sides' stresses over the
 * pairs, not the wall particle's own.  The particle's pairs give the
 * forces f_t, f_n along t and n; divided by l_t, l_n, the same sums for a
 * uniform shear n (x) t + t (x) n of 1 Pa and a uniform normal stress n
 * (x) n of 1 Pa on both sides, they are the traction it transmits, T =
 * f_t / l_t and sigma_n = f_n / l_n (on the soil's lattice at rest, the
 * uniform stress's own).  It slides when |T| > tau_max(sigma*), and then
 * tau_w changes by (s tau_max - T) l_t / l_tw (l_tw: the wall's share of
 * l_t) so that the pairs carry T = s tau_max exactly (their stress terms:
 * the viscosity, the hourglass damping and the quadratic correction's
 * terms are not in f_t).  Two measures of
 * the wall's stress beyond the plane do not serve: the extrapolated shear
 * tau (its layer term assumes the soil moves with the wall, while a block
 * that slides accelerates past it), and the normal stress sigma_w at the
 * particle's depth behind the plane (rho g depth above the plane's).
 *
 * sigma* is sigma_n while the particle sticks; while it slides, over a
 * slip ds = |t . (v~ - v_imposed)| dt,
 *
 *   sigma* <- sigma_n + (sigma* - sigma_n) exp(-ds / (l dx)),
 *
 * the strength following the normal stress over a slip of l = 0.25
 * spacings (WALL_SLIP_LENGTH; Prakash & Clifton 1993, ASME AMD 165,
 * 33-48; Rice, Lapusta & Ranjith 2001, J. Mech. Phys. Solids 49,
 * 1865-1898, eq. 4): with a strength that follows sigma_n at once, steady
 * sliding of an elastic body on the plane is unstable (Adams 1995, J.
 * Appl. Mech. 62, 867-872), and a block that slides rings in rocking and
 * bouncing at its own periods, growing until the plane goes into tension.
 * The memory costs a bias where sigma_n varies along the slip: the
 * particle's strength is that of the ground it slid over. */
static void wall_friction(sphsoil_sim *s, size_t a, const wall_sums *w, double sg[4],
                          const double mw[4], double rho, double nx, double ny)
{
  particles *p = &s->p;
  const nbr_list *nb = &s->nbr;
  const cfg_body *bd = &s->cfg->bodies[p->body[a]];
  const int cons = s->cfg->formulation == FORMULATION_CONSISTENT;
  const double tx = -ny, ty = nx, ir = 1.0 / rho;
  /* the unit shear and normal stresses on the plane */
  const double et[3] = {2.0 * nx * tx, 2.0 * ny * ty, nx * ty + ny * tx};
  const double en[3] = {nx * nx, ny * ny, nx * ny};
  double Sw[4], Kw[4], Nw[4];
  wall_term(sg[0], sg[1], sg[3], mw, ir, Sw);
  wall_term(et[0], et[1], et[2], mw, ir, Kw);
  wall_term(en[0], en[1], en[2], mw, ir, Nw);
  double ft = 0.0, fn = 0.0, lt = 0.0, ln = 0.0, ltw = 0.0;
  const double xa = p->pos[2 * a], ya = p->pos[2 * a + 1];
  for (uint64_t q = nb->start[a]; q < nb->start[a + 1]; q++) {
    const size_t b = nb->j[q];
    if (p->kind[b] != KIND_SOIL)
      continue;
    const double rx = nbr_dx(&s->per, p->pos[2 * b], xa), ry = p->pos[2 * b + 1] - ya;
    double wk, fk;
    kernel_wf(&s->k, sqrt(rx * rx + ry * ry), &wk, &fk);
    if (!(wk > 0.0))
      continue;
    const double gx = p->mass[b] * fk * rx, gy = p->mass[b] * fk * ry;
    const double irb = 1.0 / p->rho[b];
    double Sb[4], Kb[4], Nb[4];
    if (cons) {
      const double *mb = p->mi + 4 * b;
      for (int i = 0; i < 4; i++)
        Sb[i] = p->st[4 * b + i];
      wall_term(et[0], et[1], et[2], mb, irb, Kb);
      wall_term(en[0], en[1], en[2], mb, irb, Nb);
    } else { /* sigma / rho^2 */
      const double *sr = p->sr + 3 * b, mb[4] = {irb, 0.0, 0.0, irb};
      Sb[0] = sr[0];
      Sb[1] = Sb[2] = sr[2];
      Sb[3] = sr[1];
      wall_term(et[0], et[1], et[2], mb, irb, Kb);
      wall_term(en[0], en[1], en[2], mb, irb, Nb);
    }
    ft += wall_dot(Sb, tx, ty, gx, gy) + wall_dot(Sw, tx, ty, gx, gy);
    fn += wall_dot(Sb, nx, ny, gx, gy) + wall_dot(Sw, nx, ny, gx, gy);
    ltw += wall_dot(Kw, tx, ty, gx, gy);
    lt += wall_dot(Kb, tx, ty, gx, gy) + wall_dot(Kw, tx, ty, gx, gy);
    ln += wall_dot(Nb, nx, ny, gx, gy) + wall_dot(Nw, nx, ny, gx, gy);
  }
  if (lt == 0.0 || ln == 0.0 || ltw == 0.0)
    return; /* no pair that carries a traction: as no_slip */
  const double T = ft / lt, sn = fn / ln;
  unsigned *fl = p->flags + a;
  double *ss = p->wsn + a;
  if (!(*fl & WALL_FLAG_SLIDING)) {
    *ss = sn;
  } else {
    const double *buf = s->wall_buf + WALL_BUF * a, *vi = p->wvel + 2 * a;
    const double dt = s->wall_buf[WALL_BUF * p->n + 3 * s->cfg->nbodies];
    const double ds = fabs(tx * (buf[4] - vi[0]) + ty * (buf[5] - vi[1])) * dt;
    *ss = sn + (*ss - sn) * exp(-ds / (WALL_SLIP_LENGTH * s->cfg->dx));
  }
  const double lim = fmax(0.0, -*ss * bd->wall_tan_delta + bd->wall_adhesion);
  if (!(*fl & WALL_FLAG_SLIDING) && fabs(T) > lim)
    *fl |= WALL_FLAG_SLIDING | (T < 0.0 ? WALL_FLAG_SLIDE_NEG : 0u);
  if (!(*fl & WALL_FLAG_SLIDING))
    return;
  const double dtau = (((*fl & WALL_FLAG_SLIDE_NEG) ? -lim : lim) - T) * lt / ltw;
  sg[0] += dtau * et[0];
  sg[1] += dtau * et[1];
  sg[3] += dtau * et[2];
  /* the hourglass damping (lib/pair_laws.h) sees e_ab = v_ab - (L_a +
   * L_b) / 2 x_ab: with the ghosts' own L, from their rows over the wall's
   * deeper particles at the imposed velocity, it drags the soil along the
   * slip; the soil's strain rate mirrored by R = I - 2 n (x) n is that of
   * the mirrored velocity field the ghosts carry */
  const double iS = 1.0 / w->S;
  const double H[4] = {w->hd[0] * iS, 0.5 * w->hd[1] * iS, 0.5 * w->hd[1] * iS, w->hd[2] * iS};
  const double R[4] = {1.0 - 2.0 * nx * nx, -2.0 * nx * ny, -2.0 * nx * ny, 1.0 - 2.0 * ny * ny};
  const double T2[4] = {R[0] * H[0] + R[1] * H[2], R[0] * H[1] + R[1] * H[3],
                        R[2] * H[0] + R[3] * H[2], R[2] * H[1] + R[3] * H[3]};
  double *hd = p->hd + 3 * a;
  hd[0] = T2[0] * R[0] + T2[1] * R[2];
  hd[1] = 2.0 * (T2[0] * R[1] + T2[1] * R[3]);
  hd[2] = T2[2] * R[1] + T2[3] * R[3];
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
    const double *buf = s->wall_buf + WALL_BUF * a;
    double *sg = p->sig + 4 * a;
    const double rho = s->mats[p->mat[a]].rho0;
    p->rho[a] = rho;
    wall_sums w = wall_row(s, a, 1);
    if (wall_mirror_on(s, a) && !isnan(buf[7])) {
      /* the partner's values, one particle: its stress and rho Mh^-1 as
       * the Shepard sums of weight 1, the mirror and the layer's weight
       * below (R sigma R has no shear on the plane: free slip) */
      const size_t b = (size_t)buf[6];
      const double nx = buf[0], ny = buf[1];
      const double R[4] = {1.0 - 2.0 * nx * nx, -2.0 * nx * ny, -2.0 * nx * ny,
                           1.0 - 2.0 * ny * ny};
      const double *sb = p->sig + 4 * b;
      const double S2[4] = {sb[0], sb[3], sb[3], sb[1]};
      double T[4], M[4];
      T[0] = R[0] * S2[0] + R[1] * S2[2];
      T[1] = R[0] * S2[1] + R[1] * S2[3];
      T[2] = R[2] * S2[0] + R[3] * S2[2];
      T[3] = R[2] * S2[1] + R[3] * S2[3];
      M[0] = T[0] * R[0] + T[1] * R[2];
      M[1] = T[0] * R[1] + T[1] * R[3];
      M[3] = T[2] * R[1] + T[3] * R[3];
      const double bx = buf[2] - g[0], by = buf[3] - g[1];
      const double dd = p->rho[b] * buf[7], bnn = bx * nx + by * ny;
      sg[0] = M[0] + dd * (2.0 * bx * nx - bnn * nx * nx);
      sg[1] = M[3] + dd * (2.0 * by * ny - bnn * ny * ny);
      sg[3] = M[1] + dd * (bx * ny + by * nx - bnn * nx * ny);
      sg[2] = sb[2];
      /* rho Mh^-1 of the partner, mirrored by wall_mirror_mi (its R A R) */
      w.S = 1.0;
      for (int i = 0; i < 4; i++)
        w.mi[i] = p->rho[b] * p->mi[4 * b + i];
    } else if (!(w.S > 0.0)) {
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
      if (p->wall[a] == WALL_FREE_SLIP)
        tau_w = -tau;
      /* tau replaced: sigma += (tau_w - tau) (n (x) t + t (x) n) */
      const double dt = tau_w - tau;
      sxx += dt * 2.0 * nx * tx;
      syy += dt * 2.0 * ny * ty;
      sxy += dt * (nx * ty + ny * tx);
      sg[0] = sxx;
      sg[1] = syy;
      sg[2] = w.sg[2] * iS;
      sg[3] = sxy;
      if (p->wall[a] == WALL_FRICTION) {
        double mw[4] = {1.0 / rho, 0.0, 0.0, 1.0 / rho};
        if (consistent)
          wall_mirror_mi(&w, nx, ny, rho, mw);
        wall_friction(s, a, &w, sg, mw, rho, nx, ny);
      }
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
