/*
 * front.h -- a frictional contact for soil particles that have lost their
 * support (internal; numerics.front "friction", docs/design.md section
 * 2.10, "Particles without support").  The hook (lib/integrator.c):
 * front_forces after the pair forces; a no-op when the case does not ask
 * for it.
 */
#ifndef SPHSOIL_FRONT_H
#define SPHSOIL_FRONT_H

#include "sphsoil.h"

/* Below this det of the correction matrix normalised by the summation
 * (M / sum_b m_b W_ab, 1 on a full lattice) a particle has lost its
 * support: the bound under which the velocity gradient stays uncorrected
 * (lib/pairs.c, grad_finish). */
#define FRONT_DET_MIN 0.25

/* The Coulomb contact of the unsupported soil particles, and its
 * reaction on their supported neighbours, into p->acc_int (after the pair
 * forces, g the body acceleration of the soil now); its power over the
 * step dt (0: the start-up evaluation, where the last step's dt sets the
 * stick) booked as damping dissipation.  Uses s->work[0 .. 3n). */
void front_forces(sphsoil_sim *s, double dt, const double g[2]);

/* 1 when particle a (soil) has lost its support by the criterion above
 * (the neighbour list current); tests use it. */
int front_unsupported(const sphsoil_sim *s, size_t a);

#endif
