/*
 * pairs.c -- the two SPH pair passes over lane groups: the one-lane
 * instance of lib/pair_sweep.h (portable C), the choice among the
 * variants, the rows of a group and the finish of pass 1 (density,
 * corrected gradient) per particle.  See pairs.h; the physics and its
 * equations are in lib/pair_laws.h.
 */
#include "pairs.h"

#include "pair_simd.h"

/* The one-lane entries run in target clones on x86-64: with hardware FMA
 * where the CPU has it (fma is then one instruction), else the C
 * library's fma, correctly rounded: every CPU gets the same bits. */
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define PAIR_ENTRY __attribute__((target_clones("fma", "default"), noinline))
#endif
#include "pair_lane1.h"
#define FN(name) lane1_##name
#include "pair_sweep.h"
#undef FN

static const pair_variant pair_lane1 = {"scalar", 1, lane1_grad, lane1_forces};

int pair_lanes_level(void)
{
#if PAIR_SIMD
  return pair_simd_level();
#else
  return 0;
#endif
}

static const pair_variant *variant_of(int level)
{
#if PAIR_SIMD
  if (level == 3)
    return &pair_simd_avx512l;
  if (level == 2)
    return &pair_simd_avx512;
  if (level == 1)
    return &pair_simd_avx2;
#endif
  (void)level;
  return &pair_lane1;
}

int pair_lanes_width(int level)
{
  return variant_of(level)->width;
}

const char *pair_lanes_name(int level)
{
  return variant_of(level)->name;
}

int pair_level_for(size_t n, int level)
{
  return level > 0 && n < ((size_t)1 << 28) ? level : 0;
}

/* The rows of lane group g (full, width W > 1) in the lane layout. */
static pair_rows group_rows(const nbr_list *nb, size_t g, size_t W)
{
  const uint64_t go = nb->goff[g];
  pair_rows rw;
  rw.a0 = g * W;
  rw.start = nb->start;
  rw.j = nb->gj + go;
  rw.f = nb->gf + go;
  rw.w = nb->gw ? nb->gw + go : NULL;
  rw.fs = W;
  rw.len = (size_t)(nb->goff[g + 1] - go) / W;
  return rw;
}

/* The row of particle a alone: its list row, and its F (and W) per entry
 * where the layout keeps them (per entry, or in the lane layout at stride
 * lw when the list has one). */
static pair_rows one_row(const nbr_list *nb, size_t a)
{
  pair_rows rw;
  rw.a0 = a;
  rw.start = nb->start;
  rw.j = nb->j + nb->start[a];
  rw.len = (size_t)(nb->start[a + 1] - nb->start[a]);
  if (nb->lw == 0) {
    rw.f = nb->af + nb->start[a];
    rw.w = nb->aw ? nb->aw + nb->start[a] : NULL;
    rw.fs = 1;
  } else {
    const size_t w = (size_t)nb->lw, g = a / w, off = (size_t)nb->goff[g] + (a - g * w);
    rw.f = nb->gf + off;
    rw.w = nb->gw ? nb->gw + off : NULL;
    rw.fs = w;
  }
  return rw;
}

/* Density, gradient and correction of particle a from its row sums: L =
 * (1/rho) sum ..., corrected L M^-1 (Bonet & Lok 1999) where M is well
 * conditioned.  With out->mi, also Mh^-1 = M^-1 / rho (Mh the row sum
 * itself), or I / rho where the plain gradient is kept: L = sum_b m_b (v_b
 * - v_a) (x) Mh^-T grad_a W_ab either way, the form whose dual is the
 * consistent momentum equation (lib/pair_laws.h).  The consistent
 * formulation keeps its density (m / V) and judges M normalised by the
 * summation sum_b m_b W_ab where it has one (summation density), as the
 * paper formulation does: the same particles are corrected. */
static void grad_finish(const pair_numerics *nm, const pair_grad_out *out, size_t a,
                        const pair_sums *o)
{
  if (nm->summation && !nm->consistent)
    out->rho[a] = o->rs;
  double lxx = o->lxx, lxy = o->lxy, lyx = o->lyx, lyy = o->lyy;
  const double ir = 1.0 / out->rho[a];
  const double im = nm->summation && nm->consistent ? 1.0 / o->rs : ir; /* M's normalisation */
  lxx *= ir;
  lxy *= ir;
  lyx *= ir;
  lyy *= ir;
  double mi[4] = {ir, 0.0, 0.0, ir};
  if (nm->correct) {
    const double mxx = o->mxx * im, mxy = o->mxy * im, myx = o->myx * im, myy = o->myy * im;
    const double det = mxx * myy - mxy * myx;
    /* A particle with too few neighbours (det small) keeps the plain
     * gradient: inverting a near-singular M amplifies noise. */
    if (det > 0.25) {
      double ixx = myy / det, ixy = -mxy / det, iyx = -myx / det, iyy = mxx / det;
      mi[0] = ixx * im;
      mi[1] = ixy * im;
      mi[2] = iyx * im;
      mi[3] = iyy * im;
      if (nm->consistent) { /* L = (ir Lraw) (M^-1 im / ir) = Lraw Mh^-1 */
        const double q = im / ir;
        ixx *= q;
        ixy *= q;
        iyx *= q;
        iyy *= q;
      }
      const double nxx = lxx * ixx + lxy * iyx, nxy = lxx * ixy + lxy * iyy;
      const double nyx = lyx * ixx + lyy * iyx, nyy = lyx * ixy + lyy * iyy;
      lxx = nxx;
      lxy = nxy;
      lyx = nyx;
      lyy = nyy;
    }
  }
  double *L = out->L + 4 * a, *hd = out->hd + 3 * a;
  L[0] = lxx;
  L[1] = lxy;
  L[2] = lyx;
  L[3] = lyy;
  hd[0] = 0.5 * lxx;
  hd[1] = 0.5 * (lxy + lyx);
  hd[2] = 0.5 * lyy;
  out->drho[a] = o->dr;
  if (out->mi) {
    double *m = out->mi + 4 * a;
    m[0] = mi[0];
    m[1] = mi[1];
    m[2] = mi[2];
    m[3] = mi[3];
  }
}

uint64_t pair_grad_groups(const pair_in *in, nbr_list *nb, int level, size_t g0, size_t g1,
                          const pair_grad_out *out)
{
  const pair_variant *v = variant_of(level);
  const size_t n = in->n, W = (size_t)v->width;
  uint64_t total = 0;
  for (size_t g = g0; g < g1; g++) {
    const size_t a0 = g * W, a1 = a0 + W < n ? a0 + W : n;
    int moved = 0;
    for (size_t a = a0; a < a1; a++)
      moved |= nbr_fix_row(nb, a); /* a particle crossed an order-cell boundary */
    pair_sums o[8];
    size_t m[8];
    if (W > 1 && (moved || nb->gstale[g]))
      nbr_lanes_copy(nb, g);
    if (W > 1 && a1 - a0 == W) {
      const pair_rows rw = group_rows(nb, g, W);
      v->grad(in, &rw, o, m);
    } else {
      for (size_t a = a0; a < a1; a++) {
        const pair_rows rw = one_row(nb, a);
        pair_lane1.grad(in, &rw, &o[a - a0], &m[a - a0]);
      }
    }
    for (size_t a = a0; a < a1; a++) {
      nb->cnt[a] = (uint32_t)m[a - a0];
      total += m[a - a0];
      grad_finish(&in->num, out, a, &o[a - a0]);
    }
  }
  return total;
}

void pair_force_groups(const pair_in *in, const nbr_list *nb, int level, size_t g0, size_t g1,
                       const pair_force_out *out)
{
  const pair_variant *v = variant_of(level);
  const size_t n = in->n, W = (size_t)v->width;
  for (size_t g = g0; g < g1; g++) {
    const size_t a0 = g * W, a1 = a0 + W < n ? a0 + W : n;
    if (W > 1 && a1 - a0 == W) {
      const pair_rows rw = group_rows(nb, g, W);
      v->forces(in, &rw, out);
    } else {
      for (size_t a = a0; a < a1; a++) {
        const pair_rows rw = one_row(nb, a);
        pair_lane1.forces(in, &rw, out);
      }
    }
  }
}
