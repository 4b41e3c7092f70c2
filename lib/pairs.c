/*
 * pairs.c -- the two SPH pair passes over lane groups: the one-lane
 * instance of lib/pair_sweep.h (portable C), the choice among the
 * variants, the rows of a group and the finish of pass 1 (density,
 * corrected gradient) per particle.  See pairs.h; the physics and its
 * equations are in lib/pair_laws.h.
 */
#include "pairs.h"

#include "pair_simd.h"

#include <stdlib.h>
#include <string.h>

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

int pair_isa_cap(void)
{
  const char *e = getenv("SPHSOIL_MAX_ISA");
  if (!e || !*e || !strcmp(e, "avx512"))
    return -1;
  if (!strcmp(e, "avx2"))
    return 2;
  if (!strcmp(e, "scalar"))
    return 0;
  return -2;
}

int pair_lanes_level(void)
{
#if PAIR_SIMD
  const int level = pair_simd_level(), cap = pair_isa_cap();
  return cap >= 0 && cap < level ? cap : level;
#else
  return 0;
#endif
}

static const pair_variant *variant_of(int level)
{
#if PAIR_SIMD
  if (level == 4)
    return &pair_simd_avx512l;
  if (level == 3)
    return &pair_simd_avx512;
  if (level == 2)
    return &pair_simd_avx2t;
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

/* The quadratic correction of particle a (docs/design.md section 2.5): the
 * gradient G of the least-squares fit v_b - v_a = G d + (1/2) d . H d over
 * the neighbours (d = x_b - x_a), weights -m_b F, i.e. the first two rows
 * A = (A1 A2) of C^-1, C = sum (-m_b F) P P^T, P = (d, q), q = (dx^2 / 2,
 * dx dy, dy^2 / 2): L = sum_b (-m_b F) (v_b - v_a) (x) A P, exact for
 * quadratic velocity fields.  C is blocked as (M B; B^T Q), M = Mh the
 * linear correction's matrix; with S = Q - B^T M^-1 B (the Schur
 * complement), A2 = -M^-1 B S^-1 and A1 = M^-1 - A2 B^T M^-1.  The blocks
 * are scaled to O(1) (by im = 1 / sum m W, and h for q), and S must have
 * Cholesky pivots above `quad_pivot` (0.156 inside a lattice at h = 1.5 dx,
 * 0.0175 on its free surface and its corners, 0 for a particle on a line):
 * else 0, and the caller keeps the linear correction (also where det M <=
 * 0.25, which keeps the plain gradient).  On success L, mi =
 * A1^T (L = Lraw mi + Dq A2^T) and mq = A2 (xu xv xw yu yv yw). */
static const double quad_pivot = 1e-3;

static int quad_finish(const pair_sums *o, double im, double h, double L[4], double mi[4],
                       double mq[6])
{
  const double mxx = o->mxx * im, mxy = o->mxy * im, myx = o->myx * im, myy = o->myy * im;
  const double det = mxx * myy - mxy * myx;
  if (!(det > 0.25)) /* where the linear correction is not applied either */
    return 0;
  const double Mi[2][2] = {{myy / det, -mxy / det}, {-myx / det, mxx / det}};
  const double sb = im / h, sq = im / (h * h);
  /* B = sum g (x) q (g = m_b F (x_a - x_b) = -m_b F d), Q = sum (-m_b F) q (x) q */
  const double B[2][3] = {{0.5 * o->t[0] * sb, o->t[1] * sb, 0.5 * o->t[2] * sb},
                          {0.5 * o->t[1] * sb, o->t[2] * sb, 0.5 * o->t[3] * sb}};
  const double Q[3][3] = {{0.25 * o->f[0] * sq, 0.5 * o->f[1] * sq, 0.25 * o->f[2] * sq},
                          {0.5 * o->f[1] * sq, o->f[2] * sq, 0.5 * o->f[3] * sq},
                          {0.25 * o->f[2] * sq, 0.5 * o->f[3] * sq, 0.25 * o->f[4] * sq}};
  double MB[2][3], S[3][3]; /* M^-1 B, S = Q - B^T M^-1 B */
  for (int i = 0; i < 2; i++)
    for (int k = 0; k < 3; k++)
      MB[i][k] = Mi[i][0] * B[0][k] + Mi[i][1] * B[1][k];
  for (int k = 0; k < 3; k++)
    for (int l = 0; l < 3; l++)
      S[k][l] = Q[k][l] - (B[0][k] * MB[0][l] + B[1][k] * MB[1][l]);
  /* S = R^T R (Cholesky, symmetrised), then S^-1 = R^-1 R^-T */
  double R[3][3] = {{0}};
  for (int k = 0; k < 3; k++) {
    double d = S[k][k];
    for (int j = 0; j < k; j++)
      d -= R[j][k] * R[j][k];
    if (!(d > quad_pivot))
      return 0;
    R[k][k] = sqrt(d);
    for (int l = k + 1; l < 3; l++) {
      double e = 0.5 * (S[k][l] + S[l][k]);
      for (int j = 0; j < k; j++)
        e -= R[j][k] * R[j][l];
      R[k][l] = e / R[k][k];
    }
  }
  double Ri[3][3] = {{0}}; /* R^-1, upper triangular */
  for (int k = 0; k < 3; k++) {
    Ri[k][k] = 1.0 / R[k][k];
    for (int l = k + 1; l < 3; l++) {
      double e = 0.0;
      for (int j = k; j < l; j++)
        e += Ri[k][j] * R[j][l];
      Ri[k][l] = -e / R[l][l];
    }
  }
  double Si[3][3];
  for (int k = 0; k < 3; k++)
    for (int l = 0; l < 3; l++) {
      double e = 0.0;
      for (int j = (k > l ? k : l); j < 3; j++)
        e += Ri[k][j] * Ri[l][j];
      Si[k][l] = e;
    }
  double A1[2][2], A2[2][3];
  for (int i = 0; i < 2; i++)
    for (int k = 0; k < 3; k++)
      A2[i][k] = -(MB[i][0] * Si[0][k] + MB[i][1] * Si[1][k] + MB[i][2] * Si[2][k]);
  for (int i = 0; i < 2; i++)
    for (int j = 0; j < 2; j++) /* (A2 B^T M^-1)_ij = sum_k A2_ik (M^-1 B)_jk (M symmetric) */
      A1[i][j] = Mi[i][j] - (A2[i][0] * MB[j][0] + A2[i][1] * MB[j][1] + A2[i][2] * MB[j][2]);
  /* back to physical units: A1 = im A1^, A2 = (im / h) A2^ */
  const double Dq[2][3] = {{0.5 * o->dq[0], o->dq[1], 0.5 * o->dq[2]},
                           {0.5 * o->dq[3], o->dq[4], 0.5 * o->dq[5]}};
  const double Dl[2][2] = {{o->lxx, o->lxy}, {o->lyx, o->lyy}};
  for (int i = 0; i < 2; i++)
    for (int j = 0; j < 2; j++)
      L[2 * i + j] = im * (Dl[i][0] * A1[j][0] + Dl[i][1] * A1[j][1]) +
                     sb * (Dq[i][0] * A2[j][0] + Dq[i][1] * A2[j][1] + Dq[i][2] * A2[j][2]);
  for (int i = 0; i < 2; i++)
    for (int j = 0; j < 2; j++)
      mi[2 * i + j] = im * A1[j][i];
  for (int j = 0; j < 2; j++)
    for (int k = 0; k < 3; k++)
      mq[3 * j + k] = sb * A2[j][k];
  return 1;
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
static void grad_finish(const pair_numerics *nm, const pair_grad_out *out, size_t a, double mass,
                        const pair_sums *o)
{
  if (nm->summation && !nm->consistent)
    out->rho[a] = o->rs;
  /* M normalised by the summation (consistent formulation with summation
   * density) or by the density; a particle with too few neighbours (det
   * small) keeps the plain gradient: inverting a near-singular M amplifies
   * noise. */
  const double im = nm->summation && nm->consistent ? 1.0 / o->rs : 1.0 / out->rho[a];
  const double mxx = o->mxx * im, mxy = o->mxy * im, myx = o->myx * im, myy = o->myy * im;
  const double det = mxx * myy - mxy * myx;
  const int corrected = nm->correct && det > 0.25;
  if (out->vol && nm->correct && !corrected) {
    /* Such a particle has lost most of its neighbours (a fragment flying
     * off the mass, the tip of a front): its tracked volume V0 det F has
     * no continuum left to follow, and the plain gradient below, divided by
     * its own density m / V, would feed back on V (V grows, 1 / rho grows,
     * L grows, V grows faster) until rho turns negative.  It takes the
     * summation density instead, as the paper formulation does, which the
     * particle arrangement bounds (at least m W(0)); docs/design.md
     * section 2.4. */
    out->rho[a] = o->rs;
    out->vol[a] = mass / o->rs;
  }
  double lxx = o->lxx, lxy = o->lxy, lyx = o->lyx, lyy = o->lyy;
  const double ir = 1.0 / out->rho[a]; /* = im but where the consistent density is m / V */
  lxx *= ir;
  lxy *= ir;
  lyx *= ir;
  lyy *= ir;
  double mi[4] = {ir, 0.0, 0.0, ir};
  if (corrected) {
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
  double mq[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  if (nm->quad) { /* in place of the linear correction where it applies */
    double Lq[4];
    if (quad_finish(o, im, nm->h, Lq, mi, mq)) {
      lxx = Lq[0];
      lxy = Lq[1];
      lyx = Lq[2];
      lyy = Lq[3];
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
  if (out->mq)
    for (int k = 0; k < 6; k++)
      out->mq[6 * a + (size_t)k] = mq[k];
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
      grad_finish(&in->num, out, a, in->mass[a], &o[a - a0]);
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
