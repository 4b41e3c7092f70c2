/*
 * pair_avx512.h -- the lane operations of the two 8-lane AVX-512 instances
 * of lib/pair_sweep.h but the gather (lib/pair_simd.c includes it before
 * each; lib/pair_sweep.h undefines them).  Inside the avx512f target
 * pragma, after vd8 and vl8.
 */
#define LW 8
#define vd vd8
#define vm vl8
#define vi vl8
#include "pair_vector.h"
#define SPLAT(x) ((vd8)_mm512_set1_pd(x))
#define LOAD_J(p)                                                                                  \
  ((vl8)_mm512_cvtepu32_epi64(_mm256_loadu_si256((const __m256i *)(const void *)(p))))
#define LOAD_D(p) ((vd8)_mm512_loadu_pd(p))
#define STORE_D(p, v) _mm512_storeu_pd((p), (__m512d)(v))
#define VSQRT(x) ((vd8)_mm512_sqrt_pd((__m512d)(x)))
#define FMADD(a, b, c) ((vd8)_mm512_fmadd_pd((__m512d)(a), (__m512d)(b), (__m512d)(c)))
#define FNMADD(a, b, c) ((vd8)_mm512_fnmadd_pd((__m512d)(a), (__m512d)(b), (__m512d)(c)))
