/*
 * mech_lanes.h -- the pair passes of lib/mechanics.c for W consecutive
 * particles at once, one particle per SIMD lane (internal).
 *
 * Each lane walks its own particle's row in row order with the same IEEE
 * operations as the scalar code, fused multiply-adds where the scalar
 * rows call fma, so the results are bitwise those of lib/mechanics.c
 * (tests/test_threads.c compares the two); only the particles are
 * processed side by side.  Compiled for AVX2 + FMA (W = 4) and AVX-512
 * (W = 8) with GCC target attributes and chosen at run time
 * (mech_lanes_level), so the library still runs on x86-64-v2.  The lane
 * versions cover the common configuration: no periodicity, cubic spline,
 * no artificial stress; the rest takes the scalar path.
 */
#ifndef SPHSOIL_MECH_LANES_H
#define SPHSOIL_MECH_LANES_H

#include <stddef.h>
#include <stdint.h>

struct sphsoil_sim;

/* Row sums of pass 1 for one particle (lib/mechanics.c). */
typedef struct grad_out {
  double rs, lxx, lxy, lyx, lyy, dr, mxx, mxy, myx, myy;
} grad_out;

/* 0: scalar only; 1: AVX2 and FMA (4 lanes); 2: AVX-512 (8 lanes), as
 * this CPU supports (no FMA: 0). */
int mech_lanes_level(void);

/* Lanes of each level (1 for level 0). */
int mech_lanes_width(int level);

/* Pass 1 for particles a0 .. a0 + W - 1 (rows already in summation order,
 * the group's lane-major copy current): fills gf (m_b F), o[i] and cnt[i]
 * as the scalar row does; o[i].rs only with summation, o[i].dr only
 * without (the continuity rate). */
void mech_lanes_grad(int level, const struct sphsoil_sim *s, size_t a0, int correct, int summation,
                     double w0, grad_out *o, size_t *cnt);

/* Pass 2 for particles a0 .. a0 + W - 1: acc_int and visc_power (may be
 * NULL), as the scalar loop does.  Needs sim->p.sr. */
void mech_lanes_forces(int level, struct sphsoil_sim *s, size_t a0, double *visc_power);

#endif
