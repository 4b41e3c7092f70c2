/*
 * integrator.h -- one time step and the rates it needs (internal;
 * lib/integrator.c).
 */
#ifndef SPHSOIL_INTEGRATOR_H
#define SPHSOIL_INTEGRATOR_H

#include "sphsoil.h"

/* Neighbours, density, velocity gradient, stress and forces at the
 * current positions and velocities; dt = 0 at start-up (no stress
 * increment).  stress_work: the step's stress power integral; bad: the
 * lowest index whose stress is not finite, or -1. */
int integ_rates(sphsoil_sim *s, double dt, double *stress_work, long *bad);
/* One kick-drift-kick step of dt. */
int integ_step(sphsoil_sim *s, double dt);
/* The blow-up checks of the present state; vmax: the largest speed. */
int integ_check(sphsoil_sim *s, double *vmax);
/* The total accelerations (internal plus the body accelerations of the
 * stage at stage time t_stage). */
void integ_total_accel(sphsoil_sim *s, double t_stage);

#endif
