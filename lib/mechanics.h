/*
 * mechanics.h -- the mechanics of one step (internal): the two pair
 * passes over the whole system and the stress update (lib/mechanics.c).
 */
#ifndef SPHSOIL_MECHANICS_H
#define SPHSOIL_MECHANICS_H

#include <stdint.h>

#include "sphsoil.h"

/* The stress update over dt > 0 fused into pass 1 (mech_gradient): with
 * the static split (par_chunk 0) each thread updates the stress of its own
 * particles right after their gradient, one parallel region instead of
 * two (as mech_stress_update, the continuity density first); done 0 when
 * the split was dynamic: the caller then runs mech_stress_update.
 * t_grad / t_stress: thread 0's seconds in each part, for the phase
 * timers. */
typedef struct mech_fused_stress {
  double dt;
  int done;
  double stress_work;
  long bad;
  double t_grad, t_stress;
} mech_fused_stress;
/* Pass 1; fs NULL: no stress update.  0, or -1 out of memory. */
int mech_gradient(sphsoil_sim *s, uint64_t *pairs, mech_fused_stress *fs);
/* The stress update over dt (with the continuity density advanced first
 * when dt > 0), the stress power summed into stress_work; bad: the lowest
 * index whose stress is not finite, or -1. */
int mech_stress_update(sphsoil_sim *s, double dt, double *stress_work, long *bad);
void mech_stress_ratio(sphsoil_sim *s);
/* Accelerations; visc_power (may be NULL) gets m v . a_visc per particle
 * and s->visc_sum its fixed-order sum. */
void mech_forces(sphsoil_sim *s, double *visc_power);

#endif
