/*
 * pair_simd.c -- the pair sweeps of lib/pair_sweep.h one particle per SIMD
 * lane: AVX2 + FMA (4 lanes) and AVX-512 (8 lanes), compiled with GCC
 * target pragmas and chosen at run time (pair_simd_level), so that the
 * library still runs on x86-64-v2.  Each variant is one instance: its lane
 * operations, the template, its row of the variant table.
 *
 * Lanes over particles rather than over neighbours keep every particle's
 * sums in row order, so the lanes give the bits of the one-lane instance
 * (tests/test_threads.c compares them).  Design measurements:
 * docs/performance_notes.md.
 */
#include "pair_simd.h"

#if PAIR_SIMD

#include <immintrin.h>
#include <math.h>

#pragma GCC push_options
#pragma GCC target("avx2,fma")
typedef double vd4 __attribute__((vector_size(32)));
typedef long long vl4 __attribute__((vector_size(32)));
#include "pair_avx2.h"
/* element loads: AVX2 gathers are slower than four loads on the CPUs measured */
static inline vd4 gather4(const double *b, vl4 i)
{
  return (vd4){b[i[0]], b[i[1]], b[i[2]], b[i[3]]};
}
#define GATHER(base, idx, k) gather4((base) + (k), (idx))
#define FN(name) lanes4_##name
#include "pair_sweep.h"
#undef FN

/* The same 4 lanes with the records' pairs of components (x and y of a
 * position or a velocity, two stress components) loaded 16 bytes at once,
 * two records to a register half, and transposed by two unpacks: 4 loads
 * and 2 shuffles for two components of 4 neighbours instead of 8 element
 * loads and their inserts.  No gathers: for CPUs whose gathers are slow
 * and which have no AVX-512. */
#include "pair_avx2.h"
static inline void pairs4(const double *b, vl4 i, vd4 *o0, vd4 *o1)
{
  const __m256d r02 = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(b + i[0])),
                                           _mm_loadu_pd(b + i[2]), 1); /* x0 y0 x2 y2 */
  const __m256d r13 = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(b + i[1])),
                                           _mm_loadu_pd(b + i[3]), 1); /* x1 y1 x3 y3 */
  *o0 = (vd4)_mm256_unpacklo_pd(r02, r13);
  *o1 = (vd4)_mm256_unpackhi_pd(r02, r13);
}
#define GATHER(base, idx, k) gather4((base) + (k), (idx))
#define GATHER2(base, idx, k, o0, o1) pairs4((base) + (k), (idx), &(o0), &(o1))
#define FN(name) pairs4_##name
#include "pair_sweep.h"
#undef FN
#pragma GCC pop_options

#pragma GCC push_options
#pragma GCC target("avx512f")
typedef double vd8 __attribute__((vector_size(64)));
typedef long long vl8 __attribute__((vector_size(64)));
#include "pair_avx512.h"
/* hardware gathers; the offset k in the indices, not in the base (a base
 * pointer per offset would hold a register each through the sweep) */
#define GATHER(base, idx, k) ((vd8)_mm512_i64gather_pd((__m512i)((idx) + (k)), (base), 8))
#define FN(name) lanes8_##name
#include "pair_sweep.h"
#undef FN

/* The same 8 lanes with element loads instead of the gathers: on the AMD
 * EPYC (family 26) measured, 8 to 11 % less time in a step
 * (docs/performance.md); the calibration (calibrate.h) picks per CPU. */
#include "pair_avx512.h"
static inline vd8 gather8(const double *b, vl8 i)
{
  return (vd8){b[i[0]], b[i[1]], b[i[2]], b[i[3]], b[i[4]], b[i[5]], b[i[6]], b[i[7]]};
}
#define GATHER(base, idx, k) gather8((base) + (k), (idx))
#define FN(name) loads8_##name
#include "pair_sweep.h"
#undef FN
#pragma GCC pop_options

const pair_variant pair_simd_avx2 = {"avx2", 4, lanes4_grad, lanes4_forces};
const pair_variant pair_simd_avx2t = {"avx2t", 4, pairs4_grad, pairs4_forces};
const pair_variant pair_simd_avx512 = {"avx512", 8, lanes8_grad, lanes8_forces};
const pair_variant pair_simd_avx512l = {"avx512l", 8, loads8_grad, loads8_forces};

int pair_simd_level(void)
{
  __builtin_cpu_init();
  int level = 0;
  if (!__builtin_cpu_supports("fma")) /* the lanes use fused multiply-adds */
    level = 0;
  else if (__builtin_cpu_supports("avx512f"))
    level = 4;
  else if (__builtin_cpu_supports("avx2"))
    level = 2;
  return level;
}

#endif
