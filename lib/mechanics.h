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
/* What runs after pass 2 in the same parallel region (the kick of
 * lib/integrator.c): fn over thread t's span a0 .. a1 - 1 of the static
 * split, after a barrier (the pass reads the velocities of other threads'
 * particles, which the kick writes).  t_forces: thread 0's seconds in the
 * pass, for the phase timers. */
typedef struct mech_then {
  void (*pre)(sphsoil_sim *s, void *ctx); /* before the region, serially (NULL: none) */
  void (*fn)(sphsoil_sim *s, size_t a0, size_t a1, int t, void *ctx);
  void *ctx;
  double t_forces;
} mech_then;
/* mech_forces, then th->fn, one parallel region: 1 when it ran both, 0
 * when the heavy loops take dynamic chunks (no static split to follow)
 * and nothing ran.  The viscous sum's block partials go to slot 4 of
 * s->parts (the kick's sums take slots 0 .. 3). */
int mech_forces_then(sphsoil_sim *s, double *visc_power, mech_then *th);

#endif
