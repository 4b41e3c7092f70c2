/*
 * walls.h -- walls as a boundary condition of their own (internal): the
 * particles of an imposed body with "wall": "no_slip", "free_slip" or
 * "friction" do not integrate a material law; each step their velocity
 * (for the velocity gradient and the viscosity of the soil next to them)
 * and their stress (for the momentum equation) are extrapolated from the
 * adjacent soil, after Adami, Hu & Adams (2012, J. Comput. Phys. 231,
 * 7057-7075, eq. 22-23), written for a stress tensor (docs/design.md
 * section 2.11).  Bodies with "wall": "material" (the default) keep the
 * paper's behaviour and are not touched here.
 *
 * The hooks of one evaluation of the rates (lib/integrator.c,
 * integ_rates): walls_list before the neighbour search, then, once the
 * neighbour list serves the new positions:
 *   walls_velocity  before pass 1: ghost velocities in p->vel (the
 *                   imposed ones kept in p->wvel);
 *   walls_stress    after the stress update: the walls' stress, density
 *                   and sigma / rho^2;
 *   walls_restore   after pass 2: the walls' share of the stress power
 *                   booked, the imposed velocities back in p->vel.
 * Each is a no-op when the case has no wall.
 */
#ifndef SPHSOIL_WALLS_H
#define SPHSOIL_WALLS_H

#include "sphsoil.h"

/* A friction wall particle that slides: its traction reached the limit
 * and the soil has not come to rest on it since (p->flags; the material
 * bits of lib/material.h are not used by wall particles). */
#define WALL_FLAG_SLIDING 0x80000000u
/* ... and the sign of its tangential traction then was negative. */
#define WALL_FLAG_SLIDE_NEG 0x40000000u
/* A friction wall particle with soil in its support at the last rates (a
 * particle that the soil reaches while it slips starts sliding). */
#define WALL_FLAG_COVERED 0x20000000u

/* Once the particles have their imposed velocities at the start: those
 * kept, the walls counted, their scratch (6 n + 2 nbodies doubles); 0 or -1 (out of
 * memory). */
int walls_init(sphsoil_sim *s);
/* Before the neighbour search: in the consistent formulation the list
 * leaves out the pairs of particles of two different wall bodies. */
void walls_list(sphsoil_sim *s);
/* Before pass 1; dt the step (0: the rates at rest, the walls'
 * acceleration taken as zero). */
void walls_velocity(sphsoil_sim *s, double dt);
/* After the stress update; g the soil's body acceleration at this time,
 * m/s^2. */
void walls_stress(sphsoil_sim *s, const double g[2]);
/* After pass 2; dt the step (0: the rates at rest).  In the consistent
 * formulation books the walls' share of the stress power to the boundary
 * work first (docs/design.md section 2.16). */
void walls_restore(sphsoil_sim *s, double dt);

#endif
