/*
 * mech_lanes.c -- the pair passes one particle per SIMD lane: AVX2 (4
 * lanes) and AVX-512 (8 lanes) instances of lib/mech_lanes_body.h, chosen
 * at run time.  See mech_lanes.h.
 *
 * Why (measured with bench/bench.c, see README "Performance"): the scalar
 * passes run at about 4 instructions per cycle, so only fewer instructions
 * make them faster; lanes over neighbours would need horizontal sums (a
 * different summation order), lanes over particles keep every particle's
 * sums in row order.
 */
#include "mech_lanes.h"

#include <immintrin.h>

#include "sim.h"

#if defined(__GNUC__) && defined(__x86_64__)

#pragma GCC push_options
#pragma GCC target("avx2,fma")
typedef double vd4 __attribute__((vector_size(32)));
typedef long long vl4 __attribute__((vector_size(32)));
#define LW 4
#define vd vd4
#define vl vl4
/* element loads: AVX2 gathers are slower than four loads on the CPUs measured */
static inline vd4 gather4(const double *b, vl4 i)
{
  return (vd4){b[i[0]], b[i[1]], b[i[2]], b[i[3]]};
}
#define GATHER(base, idx) gather4((base), (idx))
#define LOAD_J(p) ((vl4)_mm256_cvtepu32_epi64(_mm_loadu_si128((const __m128i *)(const void *)(p))))
#define LOAD_D(p) ((vd4)_mm256_loadu_pd(p))
#define STORE_D(p, v) _mm256_storeu_pd((p), (__m256d)(v))
#define VSQRT(x) ((vd4)_mm256_sqrt_pd((__m256d)(x)))
#define FMADD(a, b, c) ((vd4)_mm256_fmadd_pd((__m256d)(a), (__m256d)(b), (__m256d)(c)))
#define FNMADD(a, b, c) ((vd4)_mm256_fnmadd_pd((__m256d)(a), (__m256d)(b), (__m256d)(c)))
#define FN(name) lanes4_##name
#include "mech_lanes_body.h"
#pragma GCC pop_options

#pragma GCC push_options
#pragma GCC target("avx512f")
typedef double vd8 __attribute__((vector_size(64)));
typedef long long vl8 __attribute__((vector_size(64)));
#define LW 8
#define vd vd8
#define vl vl8
#define GATHER(base, idx) ((vd8)_mm512_i64gather_pd((__m512i)(idx), (base), 8))
#define LOAD_J(p)                                                                                  \
  ((vl8)_mm512_cvtepu32_epi64(_mm256_loadu_si256((const __m256i *)(const void *)(p))))
#define LOAD_D(p) ((vd8)_mm512_loadu_pd(p))
#define STORE_D(p, v) _mm512_storeu_pd((p), (__m512d)(v))
#define VSQRT(x) ((vd8)_mm512_sqrt_pd((__m512d)(x)))
#define FMADD(a, b, c) ((vd8)_mm512_fmadd_pd((__m512d)(a), (__m512d)(b), (__m512d)(c)))
#define FNMADD(a, b, c) ((vd8)_mm512_fnmadd_pd((__m512d)(a), (__m512d)(b), (__m512d)(c)))
#define FN(name) lanes8_##name
#include "mech_lanes_body.h"
#pragma GCC pop_options

int mech_lanes_level(void)
{
  __builtin_cpu_init();
  if (!__builtin_cpu_supports("fma")) /* the lanes use fused multiply-adds */
    return 0;
  if (__builtin_cpu_supports("avx512f"))
    return 2;
  if (__builtin_cpu_supports("avx2"))
    return 1;
  return 0;
}

void mech_lanes_grad(int level, const sphsoil_sim *s, size_t a0, int correct, int summation,
                     double w0, grad_out *o, size_t *cnt)
{
  if (level == 2)
    lanes8_grad(s, a0, correct, summation, w0, o, cnt);
  else
    lanes4_grad(s, a0, correct, summation, w0, o, cnt);
}

void mech_lanes_forces(int level, sphsoil_sim *s, size_t a0, double *visc_power)
{
  if (level == 2)
    lanes8_forces(s, a0, visc_power);
  else
    lanes4_forces(s, a0, visc_power);
}

#else /* not GCC on x86-64: scalar only */

int mech_lanes_level(void)
{
  return 0;
}

void mech_lanes_grad(int level, const sphsoil_sim *s, size_t a0, int correct, int summation,
                     double w0, grad_out *o, size_t *cnt)
{
  (void)level, (void)s, (void)a0, (void)correct, (void)summation, (void)w0, (void)o, (void)cnt;
}

void mech_lanes_forces(int level, sphsoil_sim *s, size_t a0, double *visc_power)
{
  (void)level, (void)s, (void)a0, (void)visc_power;
}

#endif

int mech_lanes_width(int level)
{
  return level == 2 ? 8 : level == 1 ? 4 : 1;
}
