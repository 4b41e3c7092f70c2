/*
 * front.c -- numerics.front "friction": a soil particle that has lost its
 * support slides on what is left of it with Coulomb friction
 * (docs/design.md section 2.10, "Particles without support").
 *
 * A soil particle whose correction matrix M = sum_b m_b (x_b - x_a) (x)
 * grad_a W_ab, normalised by the summation sum_b m_b W_ab, has det <=
 * FRONT_DET_MIN is unsupported: too few neighbours, or neighbours on a
 * line only (the tip of a run-out front, a fragment), whose stress is that
 * of a deposit one particle thick.  Its contact with its supported
 * neighbours b (imposed particles, and soil particles that are not
 * unsupported) becomes a Coulomb contact.  With the weights w_b = V_b
 * W_ab (V_b = m_b / rho_b):
 *
 *   n    the unit vector along sum_b w_b (x_a - x_b) (the support's side),
 *   v_s  = sum_b w_b v_b / sum_b w_b, u_t the tangential part of v_a - v_s,
 *   N    = a_int . n, the normal push of all its pair forces (only N > 0
 *          makes a contact),
 *   f    = sum_u m_u (S_a + S_u) . grad_a W_au over its unsupported
 *          neighbours u, the stress part of their pair forces (section
 *          2.10),
 *   T    the tangential part of a_int - f, what the support gives it,
 *   o    the tangential part of f + g (g the body acceleration),
 *
 * the contact's tangential acceleration is the one that would stop the
 * slip within the step, T* = -(u_t / dt + o), kept where |T*| <= tan(phi)
 * N (stick) and scaled to tan(phi) N otherwise (slip), phi the friction
 * angle of a's material; a gets T* in place of T, and the support the
 * reaction -m_a (T* - T), shared by w_b / sum w_b, so momentum is kept.
 * The power of these forces, sum m dv . v (the pair's m_a (T* - T) . (v_a
 * - v_s)), is booked as damping dissipation; it is not of one sign (where
 * the SPH forces resisted the slip more than tan(phi) N it gives energy
 * back).  Serial loops in solver order (results do not depend on threads).
 */
#include <math.h>
#include <string.h>

#include "front.h"
#include "sim_state.h"

/* det of the correction matrix of particle a, normalised by the
 * summation (1 on a full lattice). */
static double support_det(const sphsoil_sim *s, size_t a)
{
  const particles *p = &s->p;
  const nbr_list *l = &s->nbr;
  const double sup2 = s->k.support * s->k.support;
  const double xa = p->pos[2 * a], ya = p->pos[2 * a + 1];
  double w0, f0;
  kernel_wf(&s->k, 0.0, &w0, &f0);
  double rs = p->mass[a] * w0, mxx = 0.0, mxy = 0.0, myy = 0.0;
  for (uint64_t q = l->start[a]; q < l->start[a + 1]; q++) {
    const uint32_t b = l->j[q];
    const double rx = nbr_dx(&s->per, xa, p->pos[2 * b]), ry = ya - p->pos[2 * b + 1];
    const double r2 = rx * rx + ry * ry;
    if (!(r2 < sup2))
      continue;
    double w, f;
    kernel_wf(&s->k, sqrt(r2), &w, &f);
    const double mb = p->mass[b];
    rs += mb * w;
    /* (x_b - x_a) (x) grad_a W_ab = -F r (x) r, F <= 0 */
    mxx -= mb * f * rx * rx;
    mxy -= mb * f * rx * ry;
    myy -= mb * f * ry * ry;
  }
  return (mxx * myy - mxy * mxy) / (rs * rs);
}

int front_unsupported(const sphsoil_sim *s, size_t a)
{
  return s->p.kind[a] == KIND_SOIL && support_det(s, a) <= FRONT_DET_MIN;
}

/* The stress term S of particle a as (xx xy yx yy): the consistent
 * formulation's sigma Mh^-T / rho, the paper's sigma / rho^2. */
static inline void stress_term(const sphsoil_sim *s, size_t a, double S[4])
{
  const particles *p = &s->p;
  if (s->cfg->formulation == FORMULATION_CONSISTENT) {
    for (int k = 0; k < 4; k++)
      S[k] = p->st[4 * a + (size_t)k];
  } else {
    S[0] = p->sr[3 * a];
    S[1] = S[2] = p->sr[3 * a + 2];
    S[3] = p->sr[3 * a + 1];
  }
}

/* What the neighbours of a give it (the head comment): the support's
 * weights, weighted velocity and offset sums, and the stress part f of
 * the unsupported neighbours' pair forces. */
typedef struct front_contact {
  double sw, sv[2], sn[2], f[2];
} front_contact;

static front_contact contact_of(const sphsoil_sim *s, size_t a, const double *unsup)
{
  const particles *p = &s->p;
  const nbr_list *l = &s->nbr;
  const double sup2 = s->k.support * s->k.support;
  const double xa = p->pos[2 * a], ya = p->pos[2 * a + 1];
  double Sa[4];
  stress_term(s, a, Sa);
  front_contact o = {0.0, {0.0, 0.0}, {0.0, 0.0}, {0.0, 0.0}};
  for (uint64_t q = l->start[a]; q < l->start[a + 1]; q++) {
    const uint32_t b = l->j[q];
    const double rx = nbr_dx(&s->per, xa, p->pos[2 * b]), ry = ya - p->pos[2 * b + 1];
    const double r2 = rx * rx + ry * ry;
    if (!(r2 < sup2))
      continue;
    double w, f, Sb[4];
    kernel_wf(&s->k, sqrt(r2), &w, &f);
    if (unsup[b] != 0.0) { /* the stress part of an unsupported neighbour's pair force */
      stress_term(s, b, Sb);
      const double gx = p->mass[b] * f * rx, gy = p->mass[b] * f * ry; /* m_b grad_a W_ab */
      o.f[0] += (Sa[0] + Sb[0]) * gx + (Sa[1] + Sb[1]) * gy;
      o.f[1] += (Sa[2] + Sb[2]) * gx + (Sa[3] + Sb[3]) * gy;
      continue;
    }
    const double wb = p->mass[b] / p->rho[b] * w;
    o.sw += wb;
    o.sv[0] += wb * p->vel[2 * b];
    o.sv[1] += wb * p->vel[2 * b + 1];
    o.sn[0] += wb * rx;
    o.sn[1] += wb * ry;
  }
  return o;
}

void front_forces(sphsoil_sim *s, double dt, const double g[2])
{
  if (!s->cfg->front_friction)
    return;
  const double dtc = dt > 0.0 ? dt : s->dt;
  if (!(dtc > 0.0))
    return;
  particles *p = &s->p;
  const nbr_list *l = &s->nbr;
  const size_t n = p->n;
  const double sup2 = s->k.support * s->k.support;
  double *df = s->work;            /* 2n: the contact's change and its reactions */
  double *unsup = s->work + 2 * n; /* n: 1 for an unsupported particle */
  size_t nun = 0;
  for (size_t a = 0; a < n; a++) {
    unsup[a] = p->kind[a] == KIND_SOIL && support_det(s, a) <= FRONT_DET_MIN ? 1.0 : 0.0;
    nun += unsup[a] != 0.0;
  }
  if (!nun)
    return;
  memset(df, 0, 2 * n * sizeof *df);
  for (size_t a = 0; a < n; a++) {
    if (unsup[a] == 0.0)
      continue;
    const double mu = s->cfg->materials[p->mat[a]].tan_phi;
    const front_contact o = contact_of(s, a, unsup);
    const double nl = hypot(o.sn[0], o.sn[1]);
    if (!(o.sw > 0.0) || !(nl > 0.0))
      continue; /* no supported neighbour: free flight */
    const double nx = o.sn[0] / nl, ny = o.sn[1] / nl;
    const double ax = p->acc_int[2 * a], ay = p->acc_int[2 * a + 1];
    const double N = ax * nx + ay * ny;
    if (!(N > 0.0))
      continue; /* not pressed onto its support */
    /* the support's share of the internal acceleration, tangential */
    const double sx = ax - o.f[0], sy = ay - o.f[1], sn = sx * nx + sy * ny;
    const double Tx = sx - sn * nx, Ty = sy - sn * ny;
    /* the rest on a, tangential: the unsupported neighbours' and g */
    const double ox0 = o.f[0] + g[0], oy0 = o.f[1] + g[1];
    const double on = ox0 * nx + oy0 * ny, ox = ox0 - on * nx, oy = oy0 - on * ny;
    const double ux0 = p->vel[2 * a] - o.sv[0] / o.sw, uy0 = p->vel[2 * a + 1] - o.sv[1] / o.sw;
    const double un = ux0 * nx + uy0 * ny, ux = ux0 - un * nx, uy = uy0 - un * ny;
    double cx = -(ux / dtc + ox), cy = -(uy / dtc + oy);
    const double cl = hypot(cx, cy), cap = mu * N;
    if (cl > cap) {
      cx *= cap / cl;
      cy *= cap / cl;
    }
    const double fx = cx - Tx, fy = cy - Ty; /* the change of a's acceleration */
    df[2 * a] += fx;
    df[2 * a + 1] += fy;
    /* the reaction -m_a (T_c - T), shared by w_b / sw */
    const double xa = p->pos[2 * a], ya = p->pos[2 * a + 1], ma = p->mass[a];
    for (uint64_t q = l->start[a]; q < l->start[a + 1]; q++) {
      const uint32_t b = l->j[q];
      if (unsup[b] != 0.0)
        continue;
      const double rx = nbr_dx(&s->per, xa, p->pos[2 * b]), ry = ya - p->pos[2 * b + 1];
      const double r2 = rx * rx + ry * ry;
      if (!(r2 < sup2))
        continue;
      double w, f;
      kernel_wf(&s->k, sqrt(r2), &w, &f);
      const double share = w / p->rho[b] / o.sw * ma; /* (m_b / rho_b) w / sw m_a / m_b */
      df[2 * b] -= share * fx;
      df[2 * b + 1] -= share * fy;
    }
  }
  double power = 0.0; /* sum m dv . v over the particles */
  for (size_t a = 0; a < n; a++) {
    const double dx = df[2 * a], dy = df[2 * a + 1];
    if (dx == 0.0 && dy == 0.0)
      continue;
    p->acc_int[2 * a] += dx;
    p->acc_int[2 * a + 1] += dy;
    power += p->mass[a] * (dx * p->vel[2 * a] + dy * p->vel[2 * a + 1]);
  }
  s->energy.damping -= dt * power;
}
