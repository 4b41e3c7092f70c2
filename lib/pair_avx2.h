/*
 * pair_avx2.h -- the lane operations of the two 4-lane AVX2 + FMA instances
 * of lib/pair_sweep.h but the gather (lib/pair_simd.c includes it before
 * each; lib/pair_sweep.h undefines them).  Inside the avx2,fma target
 * pragma, after vd4 and vl4.
 */
#define LW 4
#define vd vd4
#define vm vl4
#define vi vl4
#include "pair_vector.h"
#define SPLAT(x) ((vd4)_mm256_set1_pd(x))
#define LOAD_J(p) ((vl4)_mm256_cvtepu32_epi64(_mm_loadu_si128((const __m128i *)(const void *)(p))))
#define LOAD_D(p) ((vd4)_mm256_loadu_pd(p))
#define STORE_D(p, v) _mm256_storeu_pd((p), (__m256d)(v))
#define VSQRT(x) ((vd4)_mm256_sqrt_pd((__m256d)(x)))
#define FMADD(a, b, c) ((vd4)_mm256_fmadd_pd((__m256d)(a), (__m256d)(b), (__m256d)(c)))
#define FNMADD(a, b, c) ((vd4)_mm256_fnmadd_pd((__m256d)(a), (__m256d)(b), (__m256d)(c)))
