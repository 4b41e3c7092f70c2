/*
 * loads.h -- body accelerations, base motion and imposed velocities
 * (internal; lib/loads.c).
 */
#ifndef SPHSOIL_LOADS_H
#define SPHSOIL_LOADS_H

#include <stddef.h>

#include "config.h"
#include "sphsoil.h"

/* An imposed velocity, returned by value. */
typedef struct loads_vel {
  double x, y;
} loads_vel;

double loads_accel(const cfg_accel *a, double t_stage);
int loads_base_prepare(sphsoil_sim *s);
double loads_base_velocity(const sphsoil_sim *s, double t_stage);
/* The imposed velocity of particle a (fixed, prescribed) at t. */
loads_vel loads_imposed_velocity(const sphsoil_sim *s, double t, double t_stage, size_t a);
/* The velocity that carries imposed particle a from t to t + dt by x += dt v
 * (exact for rotations, midpoint velocity otherwise). */
loads_vel loads_imposed_drift(const sphsoil_sim *s, double t, double t_stage, size_t a, double dt);
/* The kick's imposed velocity of each body whose particles all get the
 * same one (fixed bodies, prescribed constant or sinusoidal motion; not a
 * rotation): into s->body_vel, flagged in s->body_uniform; what
 * loads_imposed_velocity at t (drift 0) or loads_imposed_drift over dt
 * (drift 1) gives each particle, formed once per body. */
void loads_kick_table(sphsoil_sim *s, double t, double t_stage, double dt, int drift);

#endif
