/*
 * contact.h -- frictional interfaces between two soil bodies (internal;
 * docs/design.md section 2.11, "Interfaces").  The particles of the two
 * bodies of a friction interface leave each other out of every pair sum
 * (density, velocity gradient, correction, momentum, viscosity), so that
 * neither stores the other's slip as stress, and exchange instead a pair
 * contact force: a normal penalty on the approach of the pair since the
 * start and a tangential elastic-plastic spring whose sum over the sliding
 * body's particle is capped by -sigma_n tan(delta) + adhesion.  The
 * forces of a pair are equal and opposite, so momentum is conserved.
 *
 * The hooks (lib/sim.c, lib/integrator.c): contact_init once the
 * particles exist, contact_list before each neighbour search (after
 * walls_list), contact_forces after the pair forces.  No-ops when the
 * case has no friction interface.
 */
#ifndef SPHSOIL_CONTACT_H
#define SPHSOIL_CONTACT_H

#include "sphsoil.h"

/* The interfaces' normals, stiffnesses and per-particle areas from the
 * initial lattice, the reference positions; 0 or -1 (out of memory). */
int contact_init(sphsoil_sim *s);
/* The neighbour list leaves out the pairs of an interface's bodies (and,
 * as walls_list, those of two consistent-formulation walls). */
void contact_list(sphsoil_sim *s);
/* The contact forces into p->acc_int, their power sum f_ab . (v_a - v_b)
 * into s->ct_power (booked by the step, docs/design.md section 2.16); dt
 * advances the lagged normal forces (0: none). */
void contact_forces(sphsoil_sim *s, double dt);

#endif
