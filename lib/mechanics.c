/*
 * mechanics.c -- the SPH passes of one step, each a gather over a
 * particle's neighbour row (writes only to particle a: no atomics).
 *
 * Ono, Nishida & Kiyono (2006), 2D plane strain:
 *  - density by summation, eq. (26): rho_a = sum_b m_b W_ab (self included);
 *    or the continuity equation drho_a/dt = sum_b m_b (v_a - v_b).grad_a W_ab
 *    (Monaghan 1992, eq. 3.5).
 *  - velocity gradient, eq. (22): L_a = (1/rho_a) sum_b m_b (v_b - v_a) (x) grad_a W_ab;
 *    optionally corrected, L_a <- L_a M_a^-1 with
 *    M_a = (1/rho_a) sum_b m_b (x_b - x_a) (x) grad_a W_ab (Bonet & Lok 1999),
 *    which makes the gradient of a linear field exact, also at free surfaces.
 *  - strain rate eq. (20) D = (L + L^T)/2, spin W = (L - L^T)/2; the
 *    Jaumann stress rate is integrated with the Hughes & Winget (1980)
 *    rotation Q = (I - dt W/2)^-1 (I + dt W/2), sigma <- Q sigma Q^T,
 *    followed by the constitutive update with deps = D dt.
 *  - momentum, eq. (25) with (28): a_a = sum_b m_b (sigma_a/rho_a^2 +
 *    sigma_b/rho_b^2 - Pi_ab I).grad_a W_ab, Monaghan's viscosity
 *    (Monaghan 1992, eq. 4.2; the paper's eq. (29) lacks sign and switch):
 *    Pi_ab = (-zeta c_ab mu_ab + eta mu_ab^2)/rho_ab when v_ab.x_ab < 0,
 *    mu_ab = h v_ab.x_ab / (r_ab^2 + theta h^2), eq. (30)-(32).
 *  - damping of particle-scale (zero-energy, "hourglass") modes: the
 *    linear part of the same viscosity, with theta = 0.01, applied to
 *    e_ab = v_ab - (L_a + L_b)/2 x_ab, the part of the relative velocity
 *    that the velocity gradient does not explain (after the idea of
 *    Ganzenmueller 2015, CMAME 286, hourglass control for SPH).  It is zero
 *    for uniform deformation and rigid motion, so the paper's weak viscosity
 *    (theta = 10) still sets the physical damping, while the 2 dx modes
 *    that the cubic spline at h = 1.5 dx lets grow near the platens of the
 *    compression test are damped.  Momentum is conserved (Pi symmetric).
 *  - artificial stress (Gray, Monaghan & Swift 2001, eq. 23-26):
 *    + (R_a + R_b) f_ab^n with f_ab = W_ab / W(dx), R from the tensile
 *    principal stresses, R_i = -epsilon sigma_i / rho^2.
 */
#include <math.h>
#include <omp.h>
#include <emmintrin.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "mech_lanes.h"
#include "sim.h"

/*
 * Pair pass 1: select the interacting pairs of the Verlet rows with their
 * kernel values (once per pair and step; the forces pass reuses F), and in
 * the same sweep the summation density, the velocity gradient, the
 * continuity rate and the correction matrix.  Only rho[a] enters the
 * gradient of particle a, so density and gradient share the sweep.
 *
 * The sweep is branch-free over the entries of a row (measured: the
 * in/out-of-support and q <= 1 tests mispredict; see README "Performance"):
 * kernel values are formed for every entry and set to zero outside the
 * support, where they add exact zeros (x + 0 = x for the nonzero partial
 * sums, and a sum that starts at +0 never becomes -0), so the sums are
 * bitwise those over the interacting pairs alone.
 */

/* The fused multiply-adds of the pair rows, a b + c with one rounding:
 * the SIMD lanes (mech_lanes_body.h) fuse the same operations, so rows and
 * lanes keep the same bits.  The rows run in target clones (grad_rows,
 * force_rows): hardware FMA where the CPU has it, else the C library's
 * fma, correctly rounded, so every CPU gets the same bits. */
static inline double fma1(double a, double b, double c)
{
  return __builtin_fma(a, b, c);
}

/* Cubic spline or Wendland C2 W and F of kernel.h for r < support, as
 * selects rather than branches; the same expressions, so the same bits.
 * Outside the support the values are finite and meaningless. */
static inline void kernel_wf_select(const kernel *restrict k, int cubic, double r, double *w,
                                    double *f)
{
  const double q = r * k->inv_h;
  if (cubic) {
    const double w1 = fma1(q * q, fma1(k->cw2, q, k->cw1), k->alpha);
    const double f1 = fma1(k->cf2, q, k->cf1);
    const double t = 2.0 - q, t2 = t * t;
    const double rs = r > 0.0 ? r : 1.0; /* q <= 1 there: the select drops f2 */
    const double w2 = k->cw3 * t2 * t;
    const double f2 = k->cf3 * t2 / rs;
    const int inner = q <= 1.0;
    *w = inner ? w1 : w2;
    *f = inner ? f1 : f2;
  } else {
    const double t = 1.0 - 0.5 * q;
    const double t3 = t * t * t;
    *w = k->alpha * t3 * t * (2.0 * q + 1.0);
    *f = -5.0 * k->alpha * t3 * k->inv_h * k->inv_h;
  }
}

/* Two doubles in one SSE2 register (GCC vector extension; x86-64-v2 has
 * no wider vectors).  Used to pack independent accumulators, (lxx, lxy) or
 * (ax, ay): each lane still sums its own terms in row order, with the
 * scalar IEEE operations, so the packing changes no bit. */
typedef double v2d __attribute__((vector_size(16)));
typedef double v2d_u __attribute__((vector_size(16), aligned(8)));

static inline v2d v2_load(const double *p)
{
  return *(const v2d_u *)p;
}

static inline v2d v2_set1(double x)
{
  return (v2d){x, x};
}

/* m ? a : b for an all-ones / all-zeros mask m (SSE2: no blendv in the
 * x86-64 baseline) */
static inline v2d v2_sel(v2d m, v2d a, v2d b)
{
  return _mm_or_pd(_mm_and_pd(m, a), _mm_andnot_pd(m, b));
}

/* fma1 of each lane */
static inline v2d v2_fma(v2d a, v2d b, v2d c)
{
  return (v2d){fma1(a[0], b[0], c[0]), fma1(a[1], b[1], c[1])};
}

/* kernel_wf_select for two distances at once (sqrt and division, the
 * divider-bound part, take the same time for two as for one). */
static inline void kernel_wf_select2(const kernel *restrict k, int cubic, v2d r, v2d *w, v2d *f)
{
  const v2d alpha = v2_set1(k->alpha), ih = v2_set1(k->inv_h);
  const v2d one = v2_set1(1.0);
  const v2d q = r * ih;
  if (cubic) {
    const v2d w1 = v2_fma(q * q, v2_fma(v2_set1(k->cw2), q, v2_set1(k->cw1)), alpha);
    const v2d f1 = v2_fma(v2_set1(k->cf2), q, v2_set1(k->cf1));
    const v2d t = v2_set1(2.0) - q, t2 = t * t;
    const v2d rs = v2_sel(_mm_cmpgt_pd(r, _mm_setzero_pd()), r, one);
    const v2d w2 = v2_set1(k->cw3) * t2 * t;
    const v2d f2 = v2_set1(k->cf3) * t2 / rs;
    const v2d inner = _mm_cmple_pd(q, one);
    *w = v2_sel(inner, w1, w2);
    *f = v2_sel(inner, f1, f2);
  } else {
    const v2d t = one - v2_set1(0.5) * q;
    const v2d t3 = t * t * t;
    *w = alpha * t3 * t * (v2_set1(2.0) * q + one);
    *f = v2_set1(-5.0) * alpha * t3 * ih * ih;
  }
}

/* The sums of one entry (its kernel values w, f: zero outside the support). */
#define GRAD_TERM(B, R, W, F)                                                                      \
  do {                                                                                             \
    if (summation) /* rho = sum m W, else the continuity rate (only one is used) */                \
      rs = fma1(mass[B], (W), rs);                                                                 \
    const double mf_ = mass[B] * (F);                                                              \
    const v2d g_ = v2_set1(mf_) * (R); /* m_b grad_a W_ab */                                       \
    const v2d dv_ = v2_load(vel + 2 * (size_t)(B)) - va;                                           \
    lx = v2_fma(v2_set1(dv_[0]), g_, lx);                                                          \
    ly = v2_fma(v2_set1(dv_[1]), g_, ly);                                                          \
    const v2d dg_ = dv_ * g_;                                                                      \
    if (!summation)                                                                                \
      dr -= dg_[0] + dg_[1]; /* sum m_b (v_a - v_b).grad W */                                      \
    if (correct) {                                                                                 \
      mx = v2_fma(-v2_set1((R)[0]), g_, mx); /* (x_b - x_a) = -r */                                \
      my = v2_fma(-v2_set1((R)[1]), g_, my);                                                       \
    }                                                                                              \
  } while (0)

/* One row, in the order of the list row; entries two at a time for the
 * kernel, one at a time (in order) for the sums. */
static inline __attribute__((always_inline)) void
grad_row(const sphsoil_sim *restrict s, size_t a, int periodic, int cubic, int correct,
         int summation, double w0, double *restrict afr, size_t st, size_t *cnt_out, grad_out *o)
{
  const particles *restrict p = &s->p;
  const nbr_list *restrict nb = &s->nbr;
  const kernel *restrict k = &s->k;
  const nbr_periodic per = {periodic, s->per.xmin, s->per.xmax};
  const double s2 = nb->support * nb->support;
  const v2d s2v = v2_set1(s2);
  const double *restrict pos = p->pos, *restrict vel = p->vel, *restrict mass = p->mass;
  const uint32_t *restrict jl = nb->j;
  double *restrict aw = nb->aw;
  const v2d xa = v2_load(pos + 2 * a), va = v2_load(vel + 2 * a);
  double rs = mass[a] * w0; /* self first, then the row: rho_a = sum_b m_b W_ab */
  double dr = 0;
  v2d lx = {0, 0}, ly = {0, 0}, mx = {0, 0}, my = {0, 0}; /* (lxx lxy) (lyx lyy) ... */
  const size_t c0 = (size_t)nb->start[a], c1 = (size_t)nb->start[a + 1];
  size_t c = 0, q = c0;
  for (; q + 1 < c1; q += 2) {
    const uint32_t b0 = jl[q], b1 = jl[q + 1];
    v2d r0 = xa - v2_load(pos + 2 * (size_t)b0), r1 = xa - v2_load(pos + 2 * (size_t)b1);
    if (periodic) {
      r0[0] = nbr_dx(&per, xa[0], pos[2 * (size_t)b0]);
      r1[0] = nbr_dx(&per, xa[0], pos[2 * (size_t)b1]);
    }
    const v2d r2 = {fma1(r0[0], r0[0], r0[1] * r0[1]), fma1(r1[0], r1[0], r1[1] * r1[1])};
    const v2d in = _mm_cmplt_pd(r2, s2v);
    v2d w, f;
    kernel_wf_select2(k, cubic, _mm_sqrt_pd(r2), &w, &f);
    w = _mm_and_pd(w, in);
    f = _mm_and_pd(f, in);
    afr[(q - c0) * st] = mass[b0] * f[0]; /* m_b F for the forces, as GRAD_TERM forms it */
    afr[(q + 1 - c0) * st] = mass[b1] * f[1];
    if (aw) {
      aw[q] = w[0];
      aw[q + 1] = w[1];
    }
    c += (size_t)(r2[0] < s2) + (size_t)(r2[1] < s2);
    GRAD_TERM(b0, r0, w[0], f[0]);
    GRAD_TERM(b1, r1, w[1], f[1]);
  }
  if (q < c1) {
    const uint32_t b = jl[q];
    v2d r = xa - v2_load(pos + 2 * (size_t)b);
    if (periodic)
      r[0] = nbr_dx(&per, xa[0], pos[2 * (size_t)b]);
    const double r2 = fma1(r[0], r[0], r[1] * r[1]);
    const int in = r2 < s2;
    double w, f;
    kernel_wf_select(k, cubic, sqrt(r2), &w, &f);
    w = in ? w : 0.0;
    f = in ? f : 0.0;
    afr[(q - c0) * st] = mass[b] * f;
    if (aw)
      aw[q] = w;
    c += (size_t)in;
    GRAD_TERM(b, r, w, f);
  }
  *cnt_out = c;
  o->rs = rs;
  o->lxx = lx[0];
  o->lxy = lx[1];
  o->lyx = ly[0];
  o->lyy = ly[1];
  o->dr = dr;
  o->mxx = mx[0];
  o->mxy = mx[1];
  o->myx = my[0];
  o->myy = my[1];
}
#undef GRAD_TERM

/* Density, gradient and correction of particle a from its row sums. */
static inline void grad_finish(sphsoil_sim *restrict s, size_t a, int correct, int summation,
                               const grad_out *restrict o)
{
  particles *restrict p = &s->p;
  if (summation)
    p->rho[a] = o->rs;
  double lxx = o->lxx, lxy = o->lxy, lyx = o->lyx, lyy = o->lyy;
  const double ir = 1.0 / p->rho[a];
  lxx *= ir;
  lxy *= ir;
  lyx *= ir;
  lyy *= ir;
  if (correct) {
    const double mxx = o->mxx * ir, mxy = o->mxy * ir, myx = o->myx * ir, myy = o->myy * ir;
    const double det = mxx * myy - mxy * myx;
    /* A particle with too few neighbours (det small) keeps the plain
     * gradient: inverting a near-singular M amplifies noise. */
    if (det > 0.25) {
      const double ixx = myy / det, ixy = -mxy / det, iyx = -myx / det, iyy = mxx / det;
      const double nxx = lxx * ixx + lxy * iyx, nxy = lxx * ixy + lxy * iyy;
      const double nyx = lyx * ixx + lyy * iyx, nyy = lyx * ixy + lyy * iyy;
      lxx = nxx;
      lxy = nxy;
      lyx = nyx;
      lyy = nyy;
    }
  }
  double *L = p->L + 4 * a, *hd = p->hd + 3 * a;
  L[0] = lxx;
  L[1] = lxy;
  L[2] = lyx;
  L[3] = lyy;
  hd[0] = 0.5 * lxx;
  hd[1] = 0.5 * (lxy + lyx);
  hd[2] = 0.5 * lyy;
  p->drho[a] = o->dr;
}

/* The lane versions (mech_lanes.h) serve this configuration; int32 lane
 * indices bound n. */
static int lanes_usable(const sphsoil_sim *s)
{
  return s->lanes > 0 && !s->per.on && s->k.type == KERNEL_CUBIC_SPLINE &&
         s->cfg->art_stress <= 0.0 && s->p.n < ((size_t)1 << 28);
}

/* Where F of entry q (0-based) of row a lives: afr[q * st]. */
static inline double *row_f(const nbr_list *nb, size_t a, size_t *st)
{
  if (nb->lw == 0) {
    *st = 1;
    return nb->af + nb->start[a];
  }
  const size_t w = (size_t)nb->lw, g = a / w;
  *st = w;
  return nb->gf + nb->goff[g] + (a - g * w);
}

/* The scalar rows run in target clones: with hardware FMA where the CPU
 * has it (fma1 then is one instruction), else with the library's fma. */
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define ROWS_CLONES __attribute__((target_clones("fma", "default"), noinline))
#else
#define ROWS_CLONES __attribute__((noinline))
#endif

/* Pass 1 for the rows of particles a0 .. a1 - 1 one by one (the last
 * partial lane group, or every particle without lanes). */
ROWS_CLONES static void grad_rows(const sphsoil_sim *s, size_t a0, size_t a1, int mode, int correct,
                                  int summation, double w0, size_t *m, grad_out *o)
{
  const int periodic = s->per.on, cubic = s->k.type == KERNEL_CUBIC_SPLINE;
  const nbr_list *nb = &s->nbr;
  for (size_t a = a0; a < a1; a++) {
    size_t st;
    double *afr = row_f(nb, a, &st);
    if (mode == 1)
      grad_row(s, a, 0, 1, 1, summation, w0, afr, st, &m[a - a0], &o[a - a0]);
    else if (mode == 2)
      grad_row(s, a, 0, 1, 0, summation, w0, afr, st, &m[a - a0], &o[a - a0]);
    else
      grad_row(s, a, periodic, cubic, correct, summation, w0, afr, st, &m[a - a0], &o[a - a0]);
  }
}

/* Pass 1 for lane group g (particles g W .. g W + W - 1): rows in order,
 * the lane copy current, sums, density and gradient.  Returns the
 * interacting pairs. */
static inline uint64_t grad_group(sphsoil_sim *s, size_t g, size_t W, int lv, int mode, int correct,
                                  int summation, double w0)
{
  const size_t n = s->p.n;
  nbr_list *nb = &s->nbr;
  const size_t a0 = g * W, a1 = a0 + W < n ? a0 + W : n;
  int moved = 0;
  for (size_t a = a0; a < a1; a++)
    moved |= nbr_fix_row(nb, a); /* a particle crossed an order-cell boundary */
  if (lv && (moved || nb->gstale[g]))
    nbr_lanes_copy(nb, g);
  grad_out o[8];
  size_t m[8];
  if (lv && a1 - a0 == W)
    mech_lanes_grad(lv, s, a0, correct, summation, w0, o, m);
  else
    grad_rows(s, a0, a1, mode, correct, summation, w0, m, o);
  uint64_t total = 0;
  for (size_t a = a0; a < a1; a++) {
    nb->cnt[a] = (uint32_t)m[a - a0];
    total += m[a - a0];
    grad_finish(s, a, correct, summation, &o[a - a0]);
  }
  return total;
}

/* Thread t's seconds in its span of a heavy loop since t0, for the
 * measured split (par_split_update). */
static inline void split_time(sphsoil_sim *s, size_t nt, size_t t, double t0)
{
  if ((size_t)s->split.nt == nt)
    s->split.sec[t] += timers_now() - t0;
}

static size_t stress_span(sphsoil_sim *s, size_t a0, size_t a1, double dt);

int mech_gradient(sphsoil_sim *s, uint64_t *pairs, mech_fused_stress *fs)
{
  const size_t n = s->p.n;
  const int periodic = s->per.on, cubic = s->k.type == KERNEL_CUBIC_SPLINE;
  const int correct = s->cfg->gradient_correction;
  const int summation = s->cfg->density == DENSITY_SUMMATION;
  /* specialised copies of the row for the common cases (constant flags) */
  const int mode = (!periodic && cubic) ? (correct ? 1 : 2) : 0;
  const double w0 = kernel_w(&s->k, 0.0);
  const int lv = lanes_usable(s) ? s->lanes : 0;
  const size_t W = (size_t)mech_lanes_width(lv);
  if (nbr_lanes_layout(&s->nbr, lv ? (int)W : 0))
    return -1;
  const size_t ngroups = (n + W - 1) / W;
  const size_t chunk = par_chunk(s->p.n, s->dynamic_min, ngroups, 4);
  if (fs)
    fs->done = 0;
  uint64_t total = 0;
  size_t first_bad = SIZE_MAX; /* the fused stress update's, as mech_stress_update's */
  double tg = 0.0, ts = 0.0;   /* thread 0's seconds in the two parts */
#pragma omp parallel num_threads(s->nthreads) if (n > s->omp_min_heavy) reduction(+ : total) \
    reduction(min : first_bad)
  {
    if (chunk) {
#pragma omp for schedule(dynamic, chunk)
      for (size_t g = 0; g < ngroups; g++)
        total += grad_group(s, g, W, lv, mode, correct, summation, w0);
    } else {
      const size_t nt = (size_t)omp_get_num_threads(), t = (size_t)omp_get_thread_num();
      size_t a0, a1; /* the particles' static split: whole groups */
      par_split_span(&s->split, n, nt, t, &a0, &a1);
      const double t0 = timers_now();
      const size_t g1 = a0 < a1 ? (a1 + W - 1) / W : 0;
      for (size_t g = a0 / W; g < g1; g++)
        total += grad_group(s, g, W, lv, mode, correct, summation, w0);
      if (fs) {
        /* the stress update of the same span, no barrier: it reads only
         * the particle's own L, rho and stress, which no other thread's
         * gradient reads (they read positions, velocities, masses) */
        const double t1 = timers_now();
        const size_t b = stress_span(s, a0, a1, fs->dt);
        first_bad = b < first_bad ? b : first_bad;
        const double *const wsum[1] = {s->work};
        par_block_sums(wsum, 1, n, a0, a1, s->parts);
        par_split_time(&s->split, nt, t, t0);
        if (t == 0) {
          tg = t1 - t0;
          ts = timers_now() - t1;
        }
      } else {
        par_split_time(&s->split, nt, t, t0);
      }
    }
  }
  *pairs = total;
  if (fs && !chunk) {
    fs->done = 1;
    fs->stress_work = par_sum_parts(s->parts, par_nblocks(n));
    fs->bad = first_bad == SIZE_MAX ? -1 : (long)first_bad;
    fs->t_grad = tg;
    fs->t_stress = ts;
  }
  return 0;
}

/* Principal decomposition of the in-plane part of a stress for the
 * artificial stress: R = Q diag(R1, R2) Q^T. */
static void art_stress_R(double eps_art, const double sig[4], double rho, double R[3])
{
  const double sxx = sig[0], syy = sig[1], sxy = sig[3];
  const double m = 0.5 * (sxx + syy);
  const double d = 0.5 * (sxx - syy);
  const double rad = sqrt(d * d + sxy * sxy);
  const double s1 = m + rad, s2 = m - rad;
  const double ir2 = 1.0 / (rho * rho);
  const double r1 = s1 > 0 ? -eps_art * s1 * ir2 : 0.0;
  const double r2 = s2 > 0 ? -eps_art * s2 * ir2 : 0.0;
  double c2, s2t; /* cos(2 theta), sin(2 theta) of the s1 direction */
  if (rad > 0) {
    c2 = d / rad;
    s2t = sxy / rad;
  } else {
    c2 = 1.0;
    s2t = 0.0;
  }
  const double rm = 0.5 * (r1 + r2), rd = 0.5 * (r1 - r2);
  R[0] = rm + rd * c2;
  R[1] = rm - rd * c2;
  R[2] = rd * s2t;
}

/* The stress update of particle a over dt (its own data only), in two
 * halves: the kinematics (midpoint gradient, Jaumann rotation, strain
 * increment) and the constitutive update, so that stress_range can form
 * the kinematics of the next particle before it updates this one. */
typedef struct {
  double rot[4], deps[4]; /* the rotated stress; the strain increment (xx yy zz xy) */
} stress_kin;

/* The kinematic half of the stress update of particle a over dt (its own
 * data only): the Jaumann-rotated stress and the strain increment; the
 * accumulated strain advanced. */
static inline stress_kin stress_kinematics(sphsoil_sim *restrict s, size_t a, double dt)
{
  particles *restrict p = &s->p;
  stress_kin k;
  /* L was taken at x^{n+1} with v^{n+1/2}; the strain increment of the
   * midpoint rule needs the gradient on the midpoint configuration,
   * G = L (I - dt/2 L)^-1 (Hughes & Winget 1980), exact for linear
   * velocity fields (e.g. rigid rotation stays strain-free). */
  const double *L0 = p->L + 4 * a;
  double La[4] = {L0[0], L0[1], L0[2], L0[3]};
  {
    const double axx = 1.0 - 0.5 * dt * L0[0], axy = -0.5 * dt * L0[1];
    const double ayx = -0.5 * dt * L0[2], ayy = 1.0 - 0.5 * dt * L0[3];
    const double det = axx * ayy - axy * ayx;
    if (det > 0.5) {
      const double ixx = ayy / det, ixy = -axy / det, iyx = -ayx / det, iyy = axx / det;
      La[0] = L0[0] * ixx + L0[1] * iyx;
      La[1] = L0[0] * ixy + L0[1] * iyy;
      La[2] = L0[2] * ixx + L0[3] * iyx;
      La[3] = L0[2] * ixy + L0[3] * iyy;
    }
  }
  const double dxx = La[0], dyy = La[3], dxy = 0.5 * (La[1] + La[2]);
  const double w = 0.5 * (La[1] - La[2]); /* W_xy */
  const double *sg = p->sig + 4 * a;
  /* Hughes-Winget rotation by the spin over dt. */
  const double h = 0.5 * dt * w;
  const double den = 1.0 / (1.0 + h * h);
  const double c = (1.0 - h * h) * den, sn = 2.0 * h * den;
  const double c2 = c * c, s2 = sn * sn, cs = c * sn;
  const double sxx = sg[0], syy = sg[1], sxy = sg[3];
  k.rot[0] = c2 * sxx + 2.0 * cs * sxy + s2 * syy;
  k.rot[1] = s2 * sxx - 2.0 * cs * sxy + c2 * syy;
  k.rot[2] = sg[2];
  k.rot[3] = cs * (syy - sxx) + (c2 - s2) * sxy;
  double *ep = p->eps + 3 * a;
  const double exx = ep[0], eyy = ep[1], exy = ep[2];
  ep[0] = c2 * exx + 2.0 * cs * exy + s2 * eyy + dxx * dt;
  ep[1] = s2 * exx - 2.0 * cs * exy + c2 * eyy + dyy * dt;
  ep[2] = cs * (eyy - exx) + (c2 - s2) * exy + dxy * dt;
  k.deps[0] = dxx * dt;
  k.deps[1] = dyy * dt;
  k.deps[2] = 0.0;
  k.deps[3] = dxy * dt;
  return k;
}

/* The material's update of the rotated stress, the stress power into
 * work[a], sigma / rho^2 for the forces.  Returns 1 if the stress is not
 * finite.  (Element-wise copies: a block copy of an array just written
 * element by element stalls on store forwarding.) */
static inline int stress_constitutive(sphsoil_sim *restrict s, size_t a, const stress_kin k,
                                      double *restrict work)
{
  particles *restrict p = &s->p;
  const double art = s->cfg->art_stress;
  double *sg = p->sig + 4 * a;
  double nsg[4];
  nsg[0] = k.rot[0];
  nsg[1] = k.rot[1];
  nsg[2] = k.rot[2];
  nsg[3] = k.rot[3];
  const mat_params *mp = &s->mats[p->mat[a]];
  unsigned fl = p->flags[a];
  double kap = p->kappa[a];
  int rc = mat_model_get(mp->model)->update(mp, nsg, k.deps, &kap, &fl, NULL);
  const double vol = p->mass[a] / p->rho[a];
  /* Midpoint stress power over the step. */
  work[a] = vol * (0.5 * (k.rot[0] + nsg[0]) * k.deps[0] + 0.5 * (k.rot[1] + nsg[1]) * k.deps[1] +
                   2.0 * 0.5 * (k.rot[3] + nsg[3]) * k.deps[3]);
  sg[0] = nsg[0];
  sg[1] = nsg[1];
  sg[2] = nsg[2];
  sg[3] = nsg[3];
  p->kappa[a] = kap;
  p->flags[a] = (fl & MAT_FLAG_TENSION) ? fl | MAT_FLAG_CRACKED : fl;
  if (art > 0.0)
    art_stress_R(art, sg, p->rho[a], p->artR + 3 * a);
  {
    /* sigma / rho^2 for the forces (mech_stress_ratio) */
    const double ir2 = 1.0 / (p->rho[a] * p->rho[a]);
    p->sr[3 * a] = sg[0] * ir2;
    p->sr[3 * a + 1] = sg[1] * ir2;
    p->sr[3 * a + 2] = sg[3] * ir2;
  }
  return rc != 0 || !isfinite(sg[0]) || !isfinite(sg[1]) || !isfinite(sg[2]) || !isfinite(sg[3]);
}

/* The stress update of particles a0 .. a1 - 1, software pipelined: the
 * kinematics of particle a + 1 (short, independent, division-latency
 * bound) go before the constitutive update of a, so the two overlap
 * instead of each particle waiting on its own chain; the same operations
 * on the same operands (compression case 2 short run, one thread: stress
 * 52 -> 42 ns per particle-step).  Returns the lowest index whose stress
 * is not finite, or SIZE_MAX. */
static size_t stress_range(sphsoil_sim *restrict s, size_t a0, size_t a1, double dt,
                           double *restrict work)
{
  size_t bad = SIZE_MAX;
  if (a0 >= a1)
    return bad;
  stress_kin nk = stress_kinematics(s, a0, dt);
  for (size_t a = a0; a < a1; a++) {
    const stress_kin k = nk;
    if (a + 1 < a1)
      nk = stress_kinematics(s, a + 1, dt);
    if (stress_constitutive(s, a, k, work) && bad == SIZE_MAX)
      bad = a;
  }
  return bad;
}

/* The stress update of particles a0 .. a1 - 1 over dt, the continuity
 * density advanced first (its rate from pass 1; dt > 0), the stress power
 * into s->work: what every span or chunk of mech_stress_update and of the
 * update fused into pass 1 runs.  Returns stress_range's index. */
static size_t stress_span(sphsoil_sim *s, size_t a0, size_t a1, double dt)
{
  if (dt > 0.0 && s->cfg->density == DENSITY_CONTINUITY) {
    particles *p = &s->p;
    for (size_t a = a0; a < a1; a++)
      p->rho[a] += dt * p->drho[a];
  }
  return stress_range(s, a0, a1, dt, s->work);
}

int mech_stress_update(sphsoil_sim *s, double dt, double *stress_work, long *bad)
{
  const size_t n = s->p.n;
  /* Per-particle work, summed in a fixed order so results do not depend
   * on the thread count. */
  double *work = s->work;
  size_t first_bad = SIZE_MAX; /* the lowest index, whatever the threads */
  const double *const wsum[1] = {work};
  const size_t chunk = par_chunk(s->p.n, s->dynamic_min, n, 32);
#pragma omp parallel num_threads(s->nthreads) if (n > s->omp_min_heavy) reduction(min : first_bad)
  {
    const size_t nt = (size_t)omp_get_num_threads(), t = (size_t)omp_get_thread_num();
    size_t a0, a1;
    par_split_span(&s->split, n, nt, t, &a0, &a1);
    if (chunk) {
      const size_t nchunks = (n + chunk - 1) / chunk;
#pragma omp for schedule(dynamic, 1)
      for (size_t c = 0; c < nchunks; c++) {
        const size_t c0 = c * chunk, c1 = c0 + chunk < n ? c0 + chunk : n;
        const size_t b = stress_span(s, c0, c1, dt);
        first_bad = b < first_bad ? b : first_bad;
      }
    } else {
      const double t0 = timers_now(); /* no barrier after: the sums take this span */
      const size_t b = stress_span(s, a0, a1, dt);
      first_bad = b < first_bad ? b : first_bad;
      par_split_time(&s->split, nt, t, t0);
    }
    par_block_sums(wsum, 1, n, a0, a1, s->parts);
  }
  *stress_work = par_sum_parts(s->parts, par_nblocks(n));
  *bad = first_bad == SIZE_MAX ? -1 : (long)first_bad;
  return 0;
}

/* sigma / rho^2 of every particle (p->sr), for the forces; the stress
 * update forms it as it goes, this is for the rates without one. */
void mech_stress_ratio(sphsoil_sim *s)
{
  particles *restrict p = &s->p;
  const size_t n = p->n;
  const double *restrict rho = p->rho, *restrict sig = p->sig;
  double *restrict sr = p->sr;
#pragma omp parallel for num_threads(s->nthreads) schedule(static) if (n > s->omp_min_light)
  for (size_t a = 0; a < n; a++) {
    const double ir2 = 1.0 / (rho[a] * rho[a]);
    sr[3 * a] = sig[4 * a] * ir2;
    sr[3 * a + 1] = sig[4 * a + 1] * ir2;
    sr[3 * a + 2] = sig[4 * a + 3] * ir2;
  }
}

/* Pair pass 2 for particle a: momentum with viscosity over the list row,
 * with the F of pass 1 (0 beyond the support, where the terms are exact
 * zeros: cheaper than keeping a compacted copy of the rows), and
 * sigma/rho^2 formed once per particle and step (p->sr) rather than once
 * per pair.  visc_power[a] (may be NULL) gets m_a v_a . a_visc,a, the
 * viscous power with the velocities the viscosity saw. */
static inline void force_row(sphsoil_sim *restrict s, size_t a, double *restrict visc_power)
{
  particles *restrict p = &s->p;
  const nbr_list *restrict nb = &s->nbr;
  const nbr_periodic per = s->per;
  const double h = s->k.h;
  const double zeta = s->cfg->visc_zeta, eta = s->cfg->visc_eta;
  const double th2 = s->cfg->visc_theta * h * h;
  const int visc = zeta > 0.0 || eta > 0.0;
  const double hg = s->cfg->hourglass, mhg = -hg * 0.5, hth2 = 0.01 * h * h;
  const double mz = -zeta * 0.5;
  const double art = s->cfg->art_stress;
  const double art_n = s->cfg->art_stress_n;
  const double inv_wdx = art > 0.0 ? 1.0 / kernel_w(&s->k, s->cfg->dx) : 0.0;
  const double *restrict pos = p->pos, *restrict vel = p->vel, *restrict mass = p->mass;
  const double *restrict rho = p->rho, *restrict cs = p->cs, *restrict sr = p->sr;
  const double *restrict artR = p->artR;
  const uint32_t *restrict jl = nb->j;
  const double *restrict aw = nb->aw;
  size_t st;
  const double *restrict afr = row_f(nb, a, &st);
  const double xa = pos[2 * a], ya = pos[2 * a + 1];
  const double vxa = vel[2 * a], vya = vel[2 * a + 1];
  const double axx = sr[3 * a], ayy = sr[3 * a + 1], axy = sr[3 * a + 2];
  double ax = 0, ay = 0, vx = 0, vy = 0;
  const size_t c0 = (size_t)nb->start[a], c1 = (size_t)nb->start[a + 1];
  for (size_t q = c0; q < c1; q++) {
    const uint32_t b = jl[q];
    const double rx = nbr_dx(&per, xa, pos[2 * b]);
    const double ry = ya - pos[2 * b + 1];
    double txx = axx + sr[3 * b];
    double tyy = ayy + sr[3 * b + 1];
    double txy = axy + sr[3 * b + 2];
    if (art > 0.0) {
      const double fn = pow(aw[q] * inv_wdx, art_n);
      txx += (artR[3 * a] + artR[3 * b]) * fn;
      tyy += (artR[3 * a + 1] + artR[3 * b + 1]) * fn;
      txy += (artR[3 * a + 2] + artR[3 * b + 2]) * fn;
    }
    const double mf = afr[(q - c0) * st]; /* m_b F (grad_row) */
    const double gx = mf * rx, gy = mf * ry;
    ax = fma1(txx, gx, fma1(txy, gy, ax));
    ay = fma1(txy, gx, fma1(tyy, gy, ay));
    if (visc || hg > 0.0) {
      /* Monaghan's viscosity on the pair's relative velocity and the
       * hourglass damping on the part of it that the mean velocity gradient
       * does not predict (zero for linear fields).  Approaching or not is a
       * select, not a branch (a coin toss for the predictor); a receding
       * pair adds an exact zero.  The three quotients (by the two
       * denominators and by the mean density) come from one division. */
      const double vxab = vxa - vel[2 * b], vyab = vya - vel[2 * b + 1];
      const double r2 = fma1(rx, rx, ry * ry);
      const double rab = 0.5 * (rho[a] + rho[b]), cab = cs[a] + cs[b];
      const double vr = fma1(vxab, rx, vyab * ry);
      double vdotr = 0.0, edotr = 0.0, dv = 1.0, dh = 1.0;
      int apv = 0, aph = 0;
      if (visc) {
        vdotr = vr;
        apv = vdotr < 0.0;
        dv = apv ? r2 + th2 : 1.0;
      }
      if (hg > 0.0) {
        /* e_ab . x_ab = v_ab . x_ab - x_ab . (L_a + L_b) x_ab / 2 */
        const double *ha = p->hd + 3 * a, *hb = p->hd + 3 * b;
        edotr = vr - fma1(ha[0] + hb[0], rx * rx,
                          fma1(ha[1] + hb[1], rx * ry, (ha[2] + hb[2]) * (ry * ry)));
        aph = edotr < 0.0;
        dh = aph ? r2 + hth2 : 1.0;
      }
      const double qd = 1.0 / (rab * dv * dh);
      const double irab = qd * dv * dh;
      double pi = 0.0;
      if (visc) {
        const double mu = h * vdotr * (qd * rab * dh);
        const double pv = fma1(eta * mu, mu, mz * cab * mu) * irab;
        pi = apv ? pv : 0.0;
      }
      if (hg > 0.0) {
        const double mu = h * edotr * (qd * rab * dv);
        const double ph = (mhg * cab * mu) * irab;
        pi += aph ? ph : 0.0;
      }
      vx = fma1(-pi, gx, vx);
      vy = fma1(-pi, gy, vy);
    }
  }
  p->acc_int[2 * a] = ax + vx;
  p->acc_int[2 * a + 1] = ay + vy;
  if (visc_power)
    visc_power[a] = mass[a] * (vxa * vx + vya * vy);
}

/* Pass 2 for the rows of particles a0 .. a1 - 1 one by one (as grad_rows). */
ROWS_CLONES static void force_rows(sphsoil_sim *s, size_t a0, size_t a1, double *visc_power)
{
  for (size_t a = a0; a < a1; a++)
    force_row(s, a, visc_power);
}

/* Pass 2 for lane group g. */
static inline void force_group(sphsoil_sim *s, size_t g, size_t W, int lv, double *visc_power)
{
  const size_t n = s->p.n, a0 = g * W, a1 = a0 + W < n ? a0 + W : n;
  if (lv && a1 - a0 == W)
    mech_lanes_forces(lv, s, a0, visc_power);
  else
    force_rows(s, a0, a1, visc_power);
}

/* Pair pass 2 (needs p->sr of this step). */
void mech_forces(sphsoil_sim *s, double *visc_power)
{
  const size_t n = s->p.n;
  const int lv = s->nbr.lw > 0 ? s->lanes : 0; /* as mech_gradient laid out F */
  const size_t W = (size_t)mech_lanes_width(lv);
  const size_t ngroups = (n + W - 1) / W;
  const double *const wsum[1] = {visc_power};
  const size_t chunk = par_chunk(s->p.n, s->dynamic_min, ngroups, 4);
#pragma omp parallel num_threads(s->nthreads) if (n > s->omp_min_heavy)
  {
    const size_t nt = (size_t)omp_get_num_threads(), t = (size_t)omp_get_thread_num();
    size_t a0, a1;
    par_split_span(&s->split, n, nt, t, &a0, &a1);
    if (chunk) {
#pragma omp for schedule(dynamic, chunk)
      for (size_t g = 0; g < ngroups; g++)
        force_group(s, g, W, lv, visc_power);
    } else {
      const double t0 = timers_now(); /* no barrier after: the sums take this span */
      const size_t g1 = a0 < a1 ? (a1 + W - 1) / W : 0;
      for (size_t g = a0 / W; g < g1; g++)
        force_group(s, g, W, lv, visc_power);
      par_split_time(&s->split, nt, t, t0);
    }
    if (visc_power)
      par_block_sums(wsum, 1, n, a0, a1, s->parts);
  }
  s->visc_sum = visc_power ? par_sum_parts(s->parts, par_nblocks(n)) : 0.0;
}

double mech_max_signal_speed(const sphsoil_sim *s)
{
  const particles *p = &s->p;
  double m = 0.0;
  for (size_t a = 0; a < p->n; a++) {
    const double v = sqrt(p->vel[2 * a] * p->vel[2 * a] + p->vel[2 * a + 1] * p->vel[2 * a + 1]);
    const double c = p->cs[a] + v;
    if (c > m || c != c)
      m = c;
  }
  return m;
}
