/*
 * pairs.h -- the two SPH pair passes over lane groups of particles
 * (internal); the laws are lib/pair_laws.h, the sweeps lib/pair_sweep.h,
 * the data they read and write lib/pair_pass.h.
 *
 * A lane group of width W is the particles g W .. g W + W - 1; the widths
 * are those of the compiled variants (pair_lanes_width).  Each group
 * writes only its own particles' values, so the groups may be taken by
 * any thread in any order without changing a bit.
 */
#ifndef SPHSOIL_PAIRS_H
#define SPHSOIL_PAIRS_H

#include <stddef.h>
#include <stdint.h>

#include "neighbours.h"
#include "pair_pass.h"

/* The highest variant level this CPU runs: 0 one lane (portable C), 2
 * AVX2 and FMA (4 lanes; level 1 with element loads, 2 with paired loads
 * and transposes), 4 AVX-512 (8 lanes; level 3 with hardware gathers, 4
 * with element loads); 0 in a build without SIMD.  SPHSOIL_MAX_ISA in the
 * environment caps it (pair_simd.h). */
int pair_lanes_level(void);
/* SPHSOIL_MAX_ISA's cap on that level, so that one machine can run what a
 * CPU without AVX-512 (or without SIMD) would: -1 unset or "avx512" (no
 * cap), 2 "avx2", 0 "scalar"; -2 another value (not a cap: the programs
 * report it). */
int pair_isa_cap(void);

/* Lanes of the variant of a level (1 for level 0). */
int pair_lanes_width(int level);
/* The name of the variant run at a level ("scalar", "avx2", "avx2t",
 * "avx512", "avx512l"). */
const char *pair_lanes_name(int level);

/* The level the passes take for n particles at most `level` (the lane
 * variants index with int32 offsets: up to 2^28 particles). */
int pair_level_for(size_t n, int level);

/* Pass 1 for the lane groups g0 .. g1 - 1 of width pair_lanes_width(level)
 * (the list laid out for it: nbr_lanes_layout): the rows restored to their
 * summation order (nbr_fix_row) and the group's lane copy made current,
 * then m_b F (and W) per entry, nb->cnt, and out's density, gradient and
 * continuity rate.  Returns the interacting pairs. */
uint64_t pair_grad_groups(const pair_in *in, nbr_list *nb, int level, size_t g0, size_t g1,
                          const pair_grad_out *out);

/* Pass 2 for the lane groups g0 .. g1 - 1 (level as pass 1 took it): the
 * internal accelerations and the viscous power into out.  Needs in->sr,
 * in->hd and the F of pass 1 at these positions. */
void pair_force_groups(const pair_in *in, const nbr_list *nb, int level, size_t g0, size_t g1,
                       const pair_force_out *out);

#endif
