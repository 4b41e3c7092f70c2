/*
 * pair_lane1.h -- the lane operations of lib/pair_laws.h and
 * lib/pair_sweep.h for one lane, in portable C (no intrinsics): the lane
 * vector is a double, a mask an int (0 or 1), an index a size_t.  Not a
 * header to include twice in a translation unit.
 *
 * The multiply-adds are fused (C99 fma: one instruction where the CPU has
 * FMA, else the C library's, which is correctly rounded, so every CPU
 * gets the same bits), as in the SIMD instances; with PAIR_UNFUSED
 * defined they are rounded twice (a b + c), as kernel_w has always
 * evaluated the kernel (lib/kernel.c).
 */
#include <math.h>
#include <stddef.h>

#define LW 1
#define vd double
#define vm int
#define vi size_t
#define SPLAT(x) ((double)(x))
#define LANE(v, i) (v)
#define SEL(m, a, b) ((m) ? (a) : (b))
#define AND(a, m) ((m) ? (a) : 0.0)
#define COUNT(c, m) ((c) += (size_t)(m))
#define ACTIVE(q, len) ((void)(len), 1)
#define GATHER(base, idx, k) ((base)[(idx) + (k)])
#define LOAD_J(p) ((size_t)(p)[0])
#define LOAD_D(p) ((p)[0])
#define STORE_D(p, v) ((p)[0] = (v))
#define VSQRT(x) sqrt(x)
#ifdef PAIR_UNFUSED
#define FMADD(a, b, c) ((a) * (b) + (c))
#define FNMADD(a, b, c) ((-(a)) * (b) + (c))
#else
#define FMADD(a, b, c) fma((a), (b), (c))
#define FNMADD(a, b, c) fma(-(a), (b), (c))
#endif
