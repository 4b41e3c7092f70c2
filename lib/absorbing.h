/*
 * absorbing.h -- the compliant (absorbing) base (internal; lib/absorbing.c,
 * docs/design.md section 2.21).
 *
 * The soil rests on an elastic half-space (density rho_r, wave speeds
 * V_s, V_p) below the line y = y_b.  The half-space is not modelled: its
 * effect on the lowest row of soil particles is the traction of viscous
 * dashpots (Lysmer & Kuhlemeyer 1969, "Finite dynamic model for infinite
 * media", J. Eng. Mech. Div. ASCE 95, 859-877) with the upgoing wave of an
 * outcropping motion v_out (twice the incident wave, whose traction on the
 * base is 2 rho_r V_s v_inc = rho_r V_s v_out):
 *
 *   t_x = rho_r V_s (v_out - v_x),   t_y = -rho_r V_p v_y,
 *
 * plus the static reaction, the weight of the particle's lattice column,
 * so that the base carries the soil under gravity.  A base particle a
 * (tributary length L_a = sqrt(V0_a), mass m_a, column mass W_a) feels
 *
 *   a_x += (L_a / m_a) rho_r V_s (v_out - v_x) - g_x W_a / m_a
 *   a_y += -(L_a / m_a) rho_r V_p v_y - g_y W_a / m_a
 *
 * p->absorb holds (L_a / m_a, W_a / m_a) per particle, (0, 0) away from the
 * base.  The dashpot is explicit in the first kick and implicit in the
 * second (as the stage's viscous damping), so stable for any rho_r V dt.
 */
#ifndef SPHSOIL_ABSORBING_H
#define SPHSOIL_ABSORBING_H

#include <math.h>

#include "config.h"

struct sphsoil_sim;

/* A particle of the base row: a soil particle whose dx-square (side
 * L = sqrt(volume)) has its lower edge within L / 2 of the base line,
 * i.e. y_b < y <= y_b + L. */
static inline int absorb_in_base_row(const cfg_absorbing *ab, double y, double volume)
{
  const double L = sqrt(volume);
  return ab->on && y > ab->y && y <= ab->y + L;
}

/* What the kicks of one step need of the base at one stage time: the
 * impedances and the outcropping velocity, the gravity of the static
 * reaction (ramped as the stage ramps it). */
typedef struct absorb_kick_ctx {
  int on;
  double zs, zp; /* rho_r V_s, rho_r V_p, kg/(m^2 s) */
  double vout;   /* m/s */
  double g[2];   /* m/s^2 */
} absorb_kick_ctx;

/* Set p->absorb for the case (after the particles are placed). */
void absorb_init(struct sphsoil_sim *s);
/* The context at stage time t_stage (on = 0 without a compliant base). */
absorb_kick_ctx absorb_at(const struct sphsoil_sim *s, double t_stage);
/* The base's force on the soil, N/m, each component, at the present
 * velocities and stage time t_stage (the series base_force_x, _y). */
void absorb_force(const struct sphsoil_sim *s, double t_stage, double f[2]);

/* Kick 1 (explicit) of base particle with q = (L/m, W/m): the base's
 * acceleration at velocity (vx0, vy0) into da. */
static inline void absorb_accel_explicit(const absorb_kick_ctx *c, const double *q, double vx0,
                                         double vy0, double da[2])
{
  da[0] = c->zs * q[0] * (c->vout - vx0) - c->g[0] * q[1];
  da[1] = -c->zp * q[0] * vy0 - c->g[1] * q[1];
}

/* Kick 2 (implicit in the dashpot) from (vx0, vy0) with the other
 * accelerations (ax, ay) and the stage's viscous damping alpha over hdt:
 * the new velocity, and in da the base's acceleration at it. */
static inline void absorb_kick_implicit(const absorb_kick_ctx *c, const double *q, double hdt,
                                        double alpha, double vx0, double vy0, double ax, double ay,
                                        double *vx, double *vy, double da[2])
{
  const double cx = c->zs * q[0], cy = c->zp * q[0];
  const double sx = cx * c->vout - c->g[0] * q[1], sy = -c->g[1] * q[1];
  *vx = (vx0 + hdt * (ax + sx)) / (1.0 + alpha * hdt + cx * hdt);
  *vy = (vy0 + hdt * (ay + sy)) / (1.0 + alpha * hdt + cy * hdt);
  da[0] = sx - cx * *vx;
  da[1] = sy - cy * *vy;
}

#endif
