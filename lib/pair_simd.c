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
#define LW 4
#define vd vd4
#define vm vl4
#define vi vl4
#include "pair_vector.h"
#define SPLAT(x) ((vd4)_mm256_set1_pd(x))
/* element loads: AVX2 gathers are slower than four loads on the CPUs measured */
static inline vd4 gather4(const double *b, vl4 i)
{
  return (vd4){b[i[0]], b[i[1]], b[i[2]], b[i[3]]};
}
#define GATHER(base, idx, k) gather4((base) + (k), (idx))
#define LOAD_J(p) ((vl4)_mm256_cvtepu32_epi64(_mm_loadu_si128((const __m128i *)(const void *)(p))))
#define LOAD_D(p) ((vd4)_mm256_loadu_pd(p))
#define STORE_D(p, v) _mm256_storeu_pd((p), (__m256d)(v))
#define VSQRT(x) ((vd4)_mm256_sqrt_pd((__m256d)(x)))
#define FMADD(a, b, c) ((vd4)_mm256_fmadd_pd((__m256d)(a), (__m256d)(b), (__m256d)(c)))
#define FNMADD(a, b, c) ((vd4)_mm256_fnmadd_pd((__m256d)(a), (__m256d)(b), (__m256d)(c)))
#define FN(name) lanes4_##name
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
const pair_variant pair_simd_avx512 = {"avx512", 8, lanes8_grad, lanes8_forces};
const pair_variant pair_simd_avx512l = {"avx512l", 8, loads8_grad, loads8_forces};

int pair_simd_level(void)
{
  __builtin_cpu_init();
  if (!__builtin_cpu_supports("fma")) /* the lanes use fused multiply-adds */
    return 0;
  if (__builtin_cpu_supports("avx512f"))
    return 3;
  if (__builtin_cpu_supports("avx2"))
    return 1;
  return 0;
}

#endif
