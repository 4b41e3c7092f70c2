/*
 * pair_simd.h -- the SIMD variants of the pair sweeps (internal): AVX2 +
 * FMA (4 lanes) and AVX-512 (8 lanes) instances of lib/pair_sweep.h, in
 * lib/pair_simd.c.  Only in builds with SIMD (PAIR_SIMD 1: GCC on x86-64,
 * SPHSOIL_SIMD not 0); the others have the one-lane variant alone.
 */
#ifndef SPHSOIL_PAIR_SIMD_H
#define SPHSOIL_PAIR_SIMD_H

#include "pair_pass.h"

#ifndef SPHSOIL_SIMD
#define SPHSOIL_SIMD 1
#endif
#if SPHSOIL_SIMD && defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define PAIR_SIMD 1
#else
#define PAIR_SIMD 0
#endif

#if PAIR_SIMD
extern const pair_variant pair_simd_avx2;    /* 4 lanes, element loads */
extern const pair_variant pair_simd_avx2t;   /* 4 lanes, paired loads, transposes */
extern const pair_variant pair_simd_avx512;  /* 8 lanes, hardware gathers */
extern const pair_variant pair_simd_avx512l; /* 8 lanes, element loads */

/* 0: neither runs on this CPU; 2: AVX2 and FMA (levels 1, element loads,
 * and 2, paired loads); 4: AVX-512 too (levels 3, the gathers, and 4, the
 * element loads). */
int pair_simd_level(void);
#endif

#endif
