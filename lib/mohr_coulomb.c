/*
 * mohr_coulomb.c -- Mohr-Coulomb elasto-plasticity with non-associated flow,
 * softening and a tension cut-off, for 2D plane strain (3D stress state).
 *
 * Yield function, Ono, Nishida & Kiyono (2006) eq. (33)-(34) in the form of
 * docs/design.md section 2 (tension positive, s1 >= s2 >= s3):
 *   f = (s1 - s3)/2 + (s1 + s3)/2 sin(phi) - c cos(phi)
 *     = (I1/3) sin(phi) + sqrt(J2) (cos t - sin t sin(phi)/sqrt 3) - c cos(phi),
 *   sin 3t = -(3 sqrt 3 / 2) J3 / J2^(3/2), t in [-pi/6, pi/6]
 * (the paper's angle is t + pi/6).  Plastic potential g: the same with the
 * dilatancy angle psi (paper section 3).  Cohesion c(kappa): lib/strength.c.
 * Tension cut-off (docs/design.md section 2): the Rankine plane s1 = sigma_t.
 *
 * Two integrations, materials[].integration (mc_params.integration):
 *
 * MC_RETURN_MAPPING (default): elastic predictor and an exact
 *   return in principal stress space after Clausen, Damkilde & Andersen,
 *   "Efficient return algorithms for associated plasticity with multiple
 *   yield planes", IJNME 66 (2006) 1036-1059, and "An efficient return
 *   algorithm for non-associated plasticity with linear yield criteria in
 *   principal stress space", Comput. Struct. 85 (2007) 1795-1807.  In the
 *   sorted principal space of the trial stress sigma_B every surface is a
 *   plane a_i . s = k_i with a constant flow vector b_i:
 *     F1 (s1, s3) the Mohr-Coulomb plane, F2 (s2, s3) and F3 (s1, s2) its
 *     neighbours across the edges s1 = s2 and s2 = s3, and with the cut-off
 *     R1..R3 (s_i = sigma_t).
 *   A return onto the active set A is s_C = s_B - sum_{j in A} dl_j D b_j
 *   with a_i . s_C = k_i for i in A (Koiter's rule: on an edge or at the
 *   apex the plastic strain lies in the cone of the adjacent potential
 *   gradients, which is Clausen et al.'s non-associated line and point
 *   return).  Candidate sets, in order: the plane F1, the Rankine plane R1,
 *   the edges F1F3 (s2 = s3) and F1F2 (s1 = s2), the Mohr-Coulomb/Rankine
 *   corner line F1R1, the Rankine edge R1R2, the corner points, the Rankine
 *   apex, and the Mohr-Coulomb apex F1F2F3 (c cot(phi); a candidate only
 *   when sigma_t >= c cot(phi) or without a cut-off; singular, hence never
 *   chosen, for phi = 0 and for psi = 0).
 *   The first set with dl >= 0 whose s_C satisfies every surface (which
 *   also keeps s_C sorted) is the return; this is the region test of
 *   Clausen et al. written as a complementarity check.  At a point where
 *   four planes meet (s1 = s2 = sigma_t on the Mohr-Coulomb plane) the cone
 *   of four flow vectors is the union of the cones of its triples
 *   (Caratheodory), so the triples are candidates.  The eigenvectors are
 *   kept (isotropy) and the tensor rebuilt from them.  Linear softening:
 *   the cohesion of the return solves c = c(kappa + dkappa(c)) (bracketed,
 *   strength_softening_cohesion), which is the consistency condition including
 *   the change of cohesion.  A trial state outside every region (only for
 *   psi = 0 beyond the apex, where flow without volume change cannot reach
 *   the surface) goes to the closest admissible candidate in the energy
 *   norm, which is the apex.
 *
 * MC_TANGENT: the paper's elasto-plastic matrix method (section 3,
 *   after Sakai et al.): D_ep = D - (D b)(a^T D) / (a^T D b + H), a = df/dsigma,
 *   b = dg/dsigma, H = -(df/dc)(dc/dkappa)(dkappa/dlambda) (negative for
 *   softening), forward Euler in substeps.  The elastic part of the
 *   increment up to f = 0 (the yield-crossing fraction) is found by the
 *   Illinois secant method on the true f; the plastic rest is split into
 *   n = ceil(f_trial / (0.05 (c cos phi + |sigma| sin phi))) substeps
 *   (at most 100); after each substep the drift is corrected (Potts & Gens,
 *   IJNAMG 9 (1985) 149-159) by a 1D root search along -D b for the TRUE
 *   (unsmoothed) f = 0, with kappa following, to |f| <= 1e-13 (c + |sigma|)
 *   (measured over 10,000 random trial states: |f| <= 1.7e-12 c; the exact
 *   return reaches 8e-14 c).  Because of that correction, H only sets how
 *   the plastic multiplier is split between the D_ep step and the
 *   correction; the end state depends on it to second order.
 *   The gradients a and b come from the Abbo & Sloan (1995) rounding,
 *   "A smooth hyperbolic approximation to the Mohr-Coulomb yield criterion",
 *   Comput. Struct. 54, 427-441: K(t) = cos t - sin t sin(phi)/sqrt 3 for
 *   |t| <= t_T = 25 deg, K = A - B sin 3t beyond (A, B matching K and dK/dt at
 *   t_T; their eq. for A and B), and sqrt(J2 K^2 + a^2 sin^2 phi) with
 *   a sin(phi) = 0.05 c cos(phi) (a = 0.05 c cot(phi), finite for phi = 0).
 *   The smoothed surface is used only for a and b, so the final stress is
 *   on the true surface; the plastic strain follows the rounded potential
 *   (near the edges, and 0.03 % less deviatoric flow than g at the
 *   compression test's stress, from the apex term).  If a correction ray misses the surface (the apex
 *   with psi ~ 0, or the jump of a sudden drop beyond the apex cone) the
 *   step falls back to the exact return; the tension cut-off, whose planes
 *   are linear, is always enforced by the exact return.
 */
#include "mohr_coulomb.h"

#include <math.h>
#include <string.h>

#include "schema_table.h"

#define MC_SQRT3 1.7320508075688772
#define MC_FTOL_REL 1e-13 /* drift/crossing tolerance on f, relative to c + |sigma| */
#define MC_TAN_DF 0.05 /* substep size: trial overshoot per substep / (c cos phi + |s| sin phi) */
#define MC_TAN_MAXSUB 100
#define MC_MASK_TENSION 0x38u /* R1..R3 */
#define MC_MASK_FALLBACK 0x40u
#define MC_MASK_PLASTIC 0x80u

/* ---------------------------------------------------------------------
 * Invariants and the yield function in both forms
 * --------------------------------------------------------------------- */

typedef struct mc_inv {
  double p;          /* I1 / 3 */
  double s[4];       /* deviator */
  double j2, j3, sq; /* sq = sqrt(J2) */
  double sin3t, cos3t, t;
} mc_inv;

/*
 * For a plane-strain tensor the eigenvalues are m + r, m - r (in plane) and
 * sigma_zz = m + q, so J2 = r^2 + q^2 / 3, J3 = (2q/3)(q/3 - r)(q/3 + r) and
 * the discriminant 4 J2^3 - 27 J3^2 = 4 r^2 (r^2 - q^2)^2, which gives
 * cos 3t = r |r^2 - q^2| / J2^(3/2) without cancellation.  t = atan2(sin 3t,
 * cos 3t) / 3 is then accurate at the edges t = +-30 deg, where asin(sin 3t)
 * would lose half the digits.  sin 3t and cos 3t are formed from r and q
 * scaled to O(1), so nothing overflows or underflows.
 */
static void mc_invariants(const double sig[4], mc_inv *v)
{
  double m = 0.5 * (sig[0] + sig[1]), hd = 0.5 * (sig[0] - sig[1]);
  double r = hypot(hd, sig[3]), q = sig[2] - m;
  double sc = fmax(r, fabs(q));

  v->p = (sig[0] + sig[1] + sig[2]) / 3.0;
  v->s[0] = hd - q / 3.0;
  v->s[1] = -hd - q / 3.0;
  v->s[2] = 2.0 * q / 3.0;
  v->s[3] = sig[3];
  v->j2 = r * r + q * q / 3.0;
  v->j3 = (2.0 * q / 3.0) * (q / 3.0 - r) * (q / 3.0 + r);
  v->sq = sqrt(v->j2);
  if (sc > 0.0) {
    double rn = r / sc, qn = q / sc;
    double j2n = rn * rn + qn * qn / 3.0, j2n32 = j2n * sqrt(j2n);
    double j3n = (2.0 * qn / 3.0) * (qn / 3.0 - rn) * (qn / 3.0 + rn);
    v->sin3t = -1.5 * MC_SQRT3 * j3n / j2n32;
    v->cos3t = rn * fabs((rn - qn) * (rn + qn)) / j2n32;
    v->t = atan2(v->sin3t, v->cos3t) / 3.0;
  } else {
    v->sin3t = 0.0;
    v->cos3t = 1.0;
    v->t = 0.0;
  }
}

double mc_lode_angle(const double sig[4])
{
  mc_inv v;
  mc_invariants(sig, &v);
  return v.t;
}

double mc_yield_principal(const double sig[4], double sin_phi, double cos_phi, double c)
{
  mat_principal pr;
  mat_principal_decompose(sig, &pr);
  return 0.5 * (pr.s[0] - pr.s[2]) + 0.5 * (pr.s[0] + pr.s[2]) * sin_phi - c * cos_phi;
}

double mc_yield_invariant(const double sig[4], double sin_phi, double cos_phi, double c)
{
  mc_inv v;
  mc_invariants(sig, &v);
  return v.p * sin_phi + v.sq * (cos(v.t) - sin(v.t) * sin_phi / MC_SQRT3) - c * cos_phi;
}

double mc_yield(const mat_params *p, const double sig[4], double kappa, unsigned flags)
{
  const mc_params *q = p->block;
  double c = strength_cohesion(&q->st, kappa, flags);
  double f = mc_yield_principal(sig, q->st.sin_phi, q->st.cos_phi, c);
  if (q->st.tensile_strength >= 0.0) {
    mat_principal pr;
    mat_principal_decompose(sig, &pr);
    f = fmax(f, pr.s[0] - q->st.tensile_strength);
  }
  return f;
}

/* ---------------------------------------------------------------------
 * Abbo & Sloan (1995) rounding, for the tangent method's gradients
 * --------------------------------------------------------------------- */

/* K(t) of the rounded surface and kap = dK / d(sin 3t). */
static double mc_lode_k(const mc_inv *v, double sin_a, double *kap)
{
  const double tt = MC_LODE_TRANSITION_DEG * MAT_PI / 180.0;
  double t = v->t;
  if (fabs(t) <= tt) {
    double dk = -sin(t) - cos(t) * sin_a / MC_SQRT3;
    *kap = dk / (3.0 * v->cos3t); /* cos 3t >= cos 75 deg here */
    return cos(t) - sin(t) * sin_a / MC_SQRT3;
  } else {
    /* Abbo & Sloan (1995): K = A - B sin 3t with K, dK/dt continuous at
     * t = sgn(t) t_T:  B = (sgn sin t_T + cos t_T sin a / sqrt 3) / (3 cos 3t_T),
     * A = K(sgn t_T) + B sgn sin 3t_T. */
    double sg = t > 0.0 ? 1.0 : -1.0;
    double b = (sg * sin(tt) + cos(tt) * sin_a / MC_SQRT3) / (3.0 * cos(3.0 * tt));
    double a = cos(tt) - sg * sin(tt) * sin_a / MC_SQRT3 + b * sg * sin(3.0 * tt);
    *kap = -b;
    return a - b * v->sin3t;
  }
}

double mc_smooth_value(const double sig[4], double sin_a, double cos_a, double c)
{
  mc_inv v;
  double kap, k, e = MC_APEX_SMOOTHING * c * cos_a;
  mc_invariants(sig, &v);
  k = mc_lode_k(&v, sin_a, &kap);
  return v.p * sin_a + sqrt(v.j2 * k * k + e * e) - c * cos_a;
}

void mc_smooth_gradient(const double sig[4], double sin_a, double cos_a, double c, double g[4])
{
  mc_inv v;
  double kap, k, e = MC_APEX_SMOOTHING * c * cos_a, rr, w, dj3[4], ratio;
  int i;

  mc_invariants(sig, &v);
  g[0] = g[1] = g[2] = sin_a / 3.0;
  g[3] = 0.0;
  /* at the apex the deviatoric part is zero (any subgradient would do;
   * with the hyperbolic rounding this is the exact gradient) */
  if (!(v.sq > 1e-14 * (fabs(v.p) + fabs(c)) && v.j2 > 0.0))
    return;
  k = mc_lode_k(&v, sin_a, &kap);
  rr = sqrt(v.j2 * k * k + e * e);
  /* d sqrt(J2 K^2 + e^2) = (K^2/2 s + J2 K kap dsin3t) / R,
   * J2 dsin3t = -(3 sqrt3 / 2) / sqrt(J2) (dJ3 - 1.5 (J3 / J2) s),
   * dJ3 = s.s - (2/3) J2 I */
  dj3[0] = v.s[0] * v.s[0] + v.s[3] * v.s[3] - 2.0 / 3.0 * v.j2;
  dj3[1] = v.s[1] * v.s[1] + v.s[3] * v.s[3] - 2.0 / 3.0 * v.j2;
  dj3[2] = v.s[2] * v.s[2] - 2.0 / 3.0 * v.j2;
  dj3[3] = v.s[3] * (v.s[0] + v.s[1]);
  w = -1.5 * MC_SQRT3 * k * kap / v.sq;
  ratio = 1.5 * v.j3 / v.j2;
  for (i = 0; i < 4; i++)
    g[i] += (0.5 * k * k * v.s[i] + w * (dj3[i] - ratio * v.s[i])) / rr;
}

/* ---------------------------------------------------------------------
 * Exact return in principal stress space
 * --------------------------------------------------------------------- */

typedef struct mc_surfaces {
  int n; /* 3 without, 6 with the tension cut-off */
  const mc_cache *C;
  double k[6];
} mc_surfaces;

static void mc_surfaces_init(const mat_params *p, double c, mc_surfaces *S)
{
  const mc_params *q = p->block;
  double kmc = c * q->st.cos_phi, t = q->st.tensile_strength;
  int i;

  S->C = &q->mc;
  S->k[0] = S->k[1] = S->k[2] = kmc;
  S->n = 3;
  /* the cut-off matters only below the apex c cot(phi) */
  if (t >= 0.0 && (q->st.sin_phi <= 0.0 || t * q->st.sin_phi < kmc)) {
    S->n = 6;
    for (i = 0; i < 3; i++)
      S->k[3 + i] = t;
  }
}

static double mc_dot3(const double a[3], const double b[3])
{
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static int mc_admissible(const mc_surfaces *S, const double s[3], double tol)
{
  int i;
  if (s[0] < s[1] - tol || s[1] < s[2] - tol)
    return 0;
  for (i = 0; i < S->n; i++)
    if (mc_dot3(S->C->a[i], s) - S->k[i] > tol)
      return 0;
  return 1;
}

/* Energy norm (s_B - s_C) . D^-1 (s_B - s_C), principal space. */
static double mc_energy(const mc_surfaces *S, const double sb[3], const double sc[3])
{
  double d0 = sb[0] - sc[0], d1 = sb[1] - sc[1], d2 = sb[2] - sc[2], tr = d0 + d1 + d2;
  return (d0 * d0 + d1 * d1 + d2 * d2 - S->C->lam_c * tr * tr) / S->C->mu2;
}

/* Candidate active sets: count, then surface indices (0 F1, 1 F2, 2 F3, 3..5 R1..R3). */
static const signed char mc_cand_mc[][4] = {{1, 0}, {2, 0, 2}, {2, 0, 1}, {3, 0, 1, 2}};
static const signed char mc_cand_cut[][4] = {
    {1, 0},       {1, 3},       {2, 0, 2},    {2, 0, 1},    {2, 0, 3},    {2, 3, 4},
    {3, 0, 2, 3}, {3, 0, 1, 3}, {3, 0, 1, 4}, {3, 0, 3, 4}, {3, 1, 3, 4}, {3, 3, 4, 5}};

/* The matrix of active set `set` (n surfaces), its first-row cofactors,
 * determinant and whether it can be solved. */
static void mc_form_system(const mc_cache *C, const signed char *set, int n, mc_system *Y)
{
  double(*M)[3] = Y->M, scale;
  int i, j;

  memset(Y, 0, sizeof *Y);
  for (i = 0; i < n; i++)
    for (j = 0; j < n; j++)
      M[i][j] = mc_dot3(C->a[set[i]], C->db[set[j]]);
  if (n == 1) {
    Y->ok = M[0][0] > 0.0;
  } else if (n == 2) {
    Y->det = M[0][0] * M[1][1] - M[0][1] * M[1][0];
    scale = fabs(M[0][0] * M[1][1]) + fabs(M[0][1] * M[1][0]);
    Y->ok = fabs(Y->det) > 1e-12 * scale;
  } else {
    Y->cof[0] = M[1][1] * M[2][2] - M[1][2] * M[2][1];
    Y->cof[1] = M[1][2] * M[2][0] - M[1][0] * M[2][2];
    Y->cof[2] = M[1][0] * M[2][1] - M[1][1] * M[2][0];
    Y->det = M[0][0] * Y->cof[0] + M[0][1] * Y->cof[1] + M[0][2] * Y->cof[2];
    scale = 1.0;
    for (i = 0; i < 3; i++)
      scale *= fabs(M[i][0]) + fabs(M[i][1]) + fabs(M[i][2]);
    Y->ok = fabs(Y->det) > 1e-12 * scale;
  }
}

/* The cache C of the prepared strength st and the elastic constants of p. */
static void mc_prepare_cache(mc_cache *C, const strength_params *st, const mat_params *p)
{
  const double m1 = 0.5 * (1.0 + st->sin_phi), m3 = 0.5 * (1.0 - st->sin_phi);
  const double n1 = 0.5 * (1.0 + st->sin_psi), n3 = 0.5 * (1.0 - st->sin_psi);
  double b[6][3];
  int i, j;

  memset(C, 0, sizeof *C);
  memset(b, 0, sizeof b);
  C->a[0][0] = m1, C->a[0][2] = -m3, b[0][0] = n1, b[0][2] = -n3;
  C->a[1][1] = m1, C->a[1][2] = -m3, b[1][1] = n1, b[1][2] = -n3;
  C->a[2][0] = m1, C->a[2][1] = -m3, b[2][0] = n1, b[2][1] = -n3;
  for (i = 0; i < 3; i++) {
    C->a[3 + i][i] = 1.0;
    b[3 + i][i] = 1.0;
  }
  C->lam = p->lambda;
  C->mu2 = 2.0 * p->mu;
  C->lam_c = p->lambda / (3.0 * p->lambda + 2.0 * p->mu);
  for (i = 0; i < 6; i++) {
    double tr = b[i][0] + b[i][1] + b[i][2];
    for (j = 0; j < 3; j++)
      C->db[i][j] = C->lam * tr + C->mu2 * b[i][j];
  }
  for (i = 0; i < 4; i++)
    mc_form_system(C, mc_cand_mc[i] + 1, mc_cand_mc[i][0], &C->sys_mc[i]);
  for (i = 0; i < 12; i++)
    mc_form_system(C, mc_cand_cut[i] + 1, mc_cand_cut[i][0], &C->sys_cut[i]);
}

/* mc_model.prepare: the strength, then the cache of the return. */
static void mc_prepare(void *params, const mat_params *p, double dx)
{
  mc_params *q = params;
  strength_prepare(&q->st, dx);
  mc_prepare_cache(&q->mc, &q->st, p);
  q->kappa_cut = q->critical_dilation > 0.0 && q->st.sin_psi > 0.0
                     ? q->critical_dilation / q->st.sin_psi
                     : HUGE_VAL;
  /* the twin without dilatancy */
  q[1] = q[0];
  q[1].st.dilatancy_angle = 0.0;
  strength_prepare(&q[1].st, dx);
  mc_prepare_cache(&q[1].mc, &q[1].st, p);
  q[1].kappa_cut = HUGE_VAL;
}

/* Return onto the active set (n <= 3 surfaces, system Y); 0 when the
 * system is singular. */
static int mc_solve(const mc_surfaces *S, const mc_system *Y, const double sb[3],
                    const signed char *set, int n, double dl[3], double sc[3])
{
  const mc_cache *C = S->C;
  const double(*M)[3] = Y->M;
  const double det = Y->det;
  double r[3];
  int i, j;

  for (i = 0; i < n; i++)
    r[i] = mc_dot3(C->a[set[i]], sb) - S->k[set[i]];
  if (!Y->ok)
    return 0;
  if (n == 1) {
    dl[0] = r[0] / M[0][0];
  } else if (n == 2) {
    dl[0] = (r[0] * M[1][1] - M[0][1] * r[1]) / det;
    dl[1] = (M[0][0] * r[1] - r[0] * M[1][0]) / det;
  } else {
    /* Cramer's rule */
    dl[0] = (r[0] * Y->cof[0] + M[0][1] * (M[1][2] * r[2] - r[1] * M[2][2]) +
             M[0][2] * (r[1] * M[2][1] - M[1][1] * r[2])) /
            det;
    dl[1] = (M[0][0] * (r[1] * M[2][2] - M[1][2] * r[2]) + r[0] * Y->cof[1] +
             M[0][2] * (M[1][0] * r[2] - r[1] * M[2][0])) /
            det;
    dl[2] = (M[0][0] * (M[1][1] * r[2] - r[1] * M[2][1]) +
             M[0][1] * (r[1] * M[2][0] - M[1][0] * r[2]) + r[0] * Y->cof[2]) /
            det;
  }
  for (j = 0; j < 3; j++) {
    sc[j] = sb[j];
    for (i = 0; i < n; i++)
      sc[j] -= dl[i] * C->db[set[i]][j];
  }
  return 1;
}

/*
 * Return of the sorted principal trial stress sb onto the surfaces of
 * cohesion c.  Returns the mask of active surfaces (bit i = surface i,
 * MC_MASK_FALLBACK when no region matched), 0 when sb is admissible.
 */
static unsigned mc_return_sorted(const mat_params *p, double c, const double sb[3], double sc[3])
{
  const mc_params *q = p->block;
  mc_surfaces S;
  const signed char(*cand)[4];
  const mc_system *sys;
  int nc, i, j;
  double tol, best = HUGE_VAL, sbest[3] = {0.0, 0.0, 0.0}, dl[3], s[3];
  unsigned mbest = 0;

  mc_surfaces_init(p, c, &S);
  tol = 1e-12 * (fabs(c) + fmax(fabs(sb[0]), fabs(sb[2])) +
                 (S.n == 6 ? fabs(q->st.tensile_strength) : 0.0));
  if (mc_admissible(&S, sb, 0.0)) {
    memcpy(sc, sb, 3 * sizeof *sc);
    return 0;
  }
  if (S.n == 6) {
    cand = mc_cand_cut;
    sys = q->mc.sys_cut;
    nc = (int)(sizeof mc_cand_cut / sizeof mc_cand_cut[0]);
  } else {
    cand = mc_cand_mc;
    sys = q->mc.sys_mc;
    nc = (int)(sizeof mc_cand_mc / sizeof mc_cand_mc[0]);
  }
  for (i = 0; i < nc; i++) {
    int n = cand[i][0], ok = 1;
    double sum = 0.0;
    unsigned mask = 0;
    if (!mc_solve(&S, &sys[i], sb, cand[i] + 1, n, dl, s))
      continue;
    for (j = 0; j < n; j++) {
      sum += fabs(dl[j]);
      mask |= 1u << cand[i][1 + j];
    }
    for (j = 0; j < n; j++)
      if (dl[j] < -1e-12 * sum)
        ok = 0;
    if (!mc_admissible(&S, s, tol))
      continue;
    if (ok) {
      memcpy(sc, s, sizeof s);
      return mask;
    } else {
      double e = mc_energy(&S, sb, s);
      if (e < best)
        best = e, mbest = mask, memcpy(sbest, s, sizeof s);
    }
  }
  /* No region matched: the closest admissible candidate, apexes included. */
  if (S.n == 6) {
    s[0] = s[1] = s[2] = q->st.tensile_strength;
    if (mc_energy(&S, sb, s) < best)
      best = mc_energy(&S, sb, s), mbest = 0x38u, memcpy(sbest, s, sizeof s);
  } else if (q->st.sin_phi > 0.0) {
    s[0] = s[1] = s[2] = c * q->st.cos_phi / q->st.sin_phi;
    if (mc_energy(&S, sb, s) < best)
      best = mc_energy(&S, sb, s), mbest = 0x07u, memcpy(sbest, s, sizeof s);
  }
  if (best < HUGE_VAL) {
    memcpy(sc, sbest, sizeof sbest);
    return mbest | MC_MASK_FALLBACK;
  }
  /* Unreachable for valid parameters; the plane return keeps things finite. */
  mc_solve(&S, &q->mc.sys_mc[0], sb, mc_cand_mc[0] + 1, 1, dl, sc);
  return 1u | MC_MASK_FALLBACK;
}

typedef struct mc_ctx {
  const mat_params *p;
  double sb[3];
} mc_ctx;

/* Plastic shear strain e1 - e3 of the return onto cohesion c (principal
 * space; mat_plastic_shear_strain of the same increment). */
static double mc_dkappa(void *ctx, double c)
{
  const mc_ctx *x = ctx;
  const mat_params *p = x->p;
  double sc[3], d[3], e[3], tr, lam_c = p->lambda / (3.0 * p->lambda + 2.0 * p->mu);
  int i;
  mc_return_sorted(p, c, x->sb, sc);
  for (i = 0; i < 3; i++)
    d[i] = x->sb[i] - sc[i];
  tr = d[0] + d[1] + d[2];
  for (i = 0; i < 3; i++)
    e[i] = (d[i] - lam_c * tr) / (2.0 * p->mu);
  return fmax(e[0], fmax(e[1], e[2])) - fmin(e[0], fmin(e[1], e[2]));
}

/*
 * Exact return of the trial stress sig (in/out) at the state kappa, flags
 * (in/out).  Returns the active mask with MC_MASK_PLASTIC, or 0 when sig is
 * admissible.
 */
static unsigned mc_exact(const mat_params *p, double sig[4], double *kappa, unsigned *flags)
{
  const mc_params *q = p->block;
  mat_principal pr;
  mc_ctx ctx;
  double c, sc[3], snew[4], d[4], dep[4];
  unsigned mask;
  int i;

  mat_principal_values(sig, &pr);
  c = strength_cohesion(&q->st, *kappa, *flags);
  {
    double f =
        0.5 * (pr.s[0] - pr.s[2]) + 0.5 * (pr.s[0] + pr.s[2]) * q->st.sin_phi - c * q->st.cos_phi;
    if (f <= 0.0 && !(q->st.tensile_strength >= 0.0 && pr.s[0] > q->st.tensile_strength))
      return 0;
    /* Failure, which drops the cohesion, is reaching the Mohr-Coulomb
     * criterion (the paper's "破壊規準"); a state that only exceeds the
     * tensile strength cracks (Rankine return) and keeps its cohesion. */
    if (f > 0.0)
      *flags |= MAT_FLAG_FAILED;
  }
  mat_principal_directions(&pr);
  c = strength_cohesion(&q->st, *kappa, *flags); /* the residual after a sudden drop */
  ctx.p = p;
  memcpy(ctx.sb, pr.s, sizeof ctx.sb);
  c = strength_softening_cohesion(&q->st, *kappa, c, mc_dkappa, &ctx);
  mask = mc_return_sorted(p, c, pr.s, sc);
  mat_principal_compose(&pr, sc, snew);
  for (i = 0; i < 4; i++)
    d[i] = sig[i] - snew[i];
  mat_elastic_strain(p, d, dep);
  *kappa += mat_plastic_shear_strain(dep);
  memcpy(sig, snew, sizeof snew);
  return mask | MC_MASK_PLASTIC;
}

static int mc_update_rm(const mat_params *p, double sig[4], const double deps[4], double *kappa,
                        unsigned *flags, mat_result *res)
{
  double sb[4], s[4], d[4];
  double k0 = *kappa;
  unsigned fl = *flags & ~(MAT_FLAG_PLASTIC | MAT_FLAG_TENSION), mask;
  int i;

  /* The trial stress straight into s, element by element: a block copy of
   * an array just written element by element (memcpy(s, sb) after the
   * increment) stalls on store forwarding (perf: half of this function). */
  for (i = 0; i < 4; i++)
    s[i] = sig[i];
  mat_elastic_increment(p, s, deps);
  if (res)
    for (i = 0; i < 4; i++)
      sb[i] = s[i];
  mask = mc_exact(p, s, kappa, &fl);
  if (mask & MC_MASK_PLASTIC)
    fl |= MAT_FLAG_PLASTIC;
  if (mask & MC_MASK_TENSION)
    fl |= MAT_FLAG_TENSION;
  if (res) {
    for (i = 0; i < 4; i++)
      d[i] = sb[i] - s[i];
    mat_elastic_strain(p, d, res->deps_p);
    res->dkappa = *kappa - k0;
    res->plastic = (mask & MC_MASK_PLASTIC) != 0;
  }
  memcpy(sig, s, sizeof s);
  *flags = fl;
  return 0;
}

/* ---------------------------------------------------------------------
 * Tangent (elasto-plastic matrix) integration
 * --------------------------------------------------------------------- */

static double mc_ddot(const double a[4], const double b[4])
{
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + 2.0 * a[3] * b[3];
}

/* out = D : b */
static void mc_dapply(const mat_params *p, const double b[4], double out[4])
{
  out[0] = out[1] = out[2] = out[3] = 0.0;
  mat_elastic_increment(p, out, b);
}

static double mc_f(const mat_params *p, const double sig[4], double c)
{
  const mc_params *q = p->block;
  return mc_yield_invariant(sig, q->st.sin_phi, q->st.cos_phi, c);
}

/* dc/dkappa (<= 0 for softening) at kappa. */
static double mc_dcdkappa(const mat_params *p, double kappa)
{
  const mc_params *q = p->block;
  if (!strength_has_linear_softening(&q->st) || kappa >= q->st.kappa_r)
    return 0.0;
  return -(q->st.c_peak - q->st.c_res) / q->st.kappa_r;
}

/* alpha with f(sig + alpha ds) = 0 given f(sig) = f0 < 0 < f1 = f(sig + ds):
 * Illinois method (f is convex, so the root is unique). */
static double mc_crossing(const mat_params *p, const double sig[4], const double ds[4], double c,
                          double f0, double f1, double tol)
{
  double a = 0.0, fa = f0, b = 1.0, fb = f1, x, fx, s[4];
  int it, i;
  for (it = 0; it < 100; it++) {
    x = (a * fb - b * fa) / (fb - fa);
    for (i = 0; i < 4; i++)
      s[i] = sig[i] + x * ds[i];
    fx = mc_f(p, s, c);
    if (fabs(fx) <= tol)
      return x;
    if ((fx > 0.0) == (fb > 0.0))
      fa *= 0.5;
    else {
      a = b;
      fa = fb;
    }
    b = x;
    fb = fx;
    if (fabs(b - a) <= 1e-16)
      break;
  }
  return b;
}

/* f at sig - d D b, with kappa (hence c) growing for outward corrections d > 0. */
static double mc_ray(const mat_params *p, const double sig[4], const double db[4], double d,
                     double kappa, double beta, unsigned flags)
{
  const mc_params *q = p->block;
  double s[4];
  int i;
  for (i = 0; i < 4; i++)
    s[i] = sig[i] - d * db[i];
  return mc_f(p, s, strength_cohesion(&q->st, kappa + (d > 0.0 ? beta * d : 0.0), flags));
}

/*
 * Drift correction: move sig along -D b (b the smoothed dg/dsigma at sig) to
 * the true surface f = 0, kappa and c following for outward drift.  1D
 * root by bracketing and Illinois.  Returns 0, or -1 when the ray misses
 * the surface (sig is then unchanged).
 */
static int mc_tan_correct(const mat_params *p, double sig[4], double *kappa, unsigned flags,
                          double tol)
{
  const mc_params *q = p->block;
  double c = strength_cohesion(&q->st, *kappa, flags);
  double f0 = mc_f(p, sig, c), a[4], b[4], db[4], beta, den, hi, fhi, lo, flo, x, fx;
  int it, i;

  if (fabs(f0) <= tol)
    return 0;
  mc_smooth_gradient(sig, q->st.sin_phi, q->st.cos_phi, c, a);
  mc_smooth_gradient(sig, q->st.sin_psi, q->st.cos_psi, c, b);
  mc_dapply(p, b, db);
  beta = mat_plastic_shear_strain(b);
  den = mc_ddot(a, db);
  if (f0 > 0.0)
    den += q->st.cos_phi * mc_dcdkappa(p, *kappa) * beta;
  if (!(den > 0.0))
    den = mc_ddot(a, db);
  if (!(den > 0.0))
    return -1;
  /* bracket the root starting from the linearised estimate */
  lo = 0.0;
  flo = f0;
  hi = f0 / den;
  fhi = mc_ray(p, sig, db, hi, *kappa, beta, flags);
  for (it = 0; it < 60 && fabs(fhi) > tol && (fhi > 0.0) == (f0 > 0.0); it++) {
    lo = hi;
    flo = fhi;
    hi *= 2.0;
    fhi = mc_ray(p, sig, db, hi, *kappa, beta, flags);
  }
  if (fabs(fhi) > tol && (fhi > 0.0) == (f0 > 0.0))
    return -1;
  x = hi;
  fx = fhi;
  for (it = 0; it < 100 && fabs(fx) > tol; it++) {
    x = (lo * fhi - hi * flo) / (fhi - flo);
    fx = mc_ray(p, sig, db, x, *kappa, beta, flags);
    if ((fx > 0.0) == (fhi > 0.0))
      flo *= 0.5;
    else {
      lo = hi;
      flo = fhi;
    }
    hi = x;
    fhi = fx;
    if (fabs(hi - lo) <= 1e-16 * fabs(hi))
      break;
  }
  for (i = 0; i < 4; i++)
    sig[i] -= x * db[i];
  if (x > 0.0)
    *kappa += beta * x;
  return 0;
}

/* The tension cut-off in the tangent method: the exact return when s1 > sigma_t. */
static unsigned mc_tan_tension(const mat_params *p, double sig[4], double *kappa, unsigned *flags)
{
  const mc_params *q = p->block;
  mat_principal pr;
  if (q->st.tensile_strength < 0.0)
    return 0;
  mat_principal_decompose(sig, &pr);
  if (pr.s[0] <= q->st.tensile_strength)
    return 0;
  return mc_exact(p, sig, kappa, flags);
}

/* One forward-Euler substep of the strain e from sig (in/out). */
static unsigned mc_tan_substep(const mat_params *p, double sig[4], const double e[4], double *kappa,
                               unsigned *flags, double tol)
{
  const mc_params *q = p->block;
  double c = strength_cohesion(&q->st, *kappa, *flags);
  double de[4], se[4], fe, f0, a[4], b[4], db[4], aDb, aDe, beta, den, dl;
  unsigned mask = 0;
  int i;

  mc_dapply(p, e, de);
  for (i = 0; i < 4; i++)
    se[i] = sig[i] + de[i];
  fe = mc_f(p, se, c);
  if (fe <= 0.0) {
    memcpy(sig, se, sizeof se);
    return mc_tan_tension(p, sig, kappa, flags);
  }
  f0 = mc_f(p, sig, c);
  if (f0 < -tol) {
    double x = mc_crossing(p, sig, de, c, f0, fe, tol);
    for (i = 0; i < 4; i++) {
      sig[i] += x * de[i];
      de[i] *= 1.0 - x;
    }
  }
  mc_smooth_gradient(sig, q->st.sin_phi, q->st.cos_phi, c, a);
  mc_smooth_gradient(sig, q->st.sin_psi, q->st.cos_psi, c, b);
  mc_dapply(p, b, db);
  aDb = mc_ddot(a, db);
  aDe = mc_ddot(a, de);
  beta = mat_plastic_shear_strain(b);
  den = aDb + q->st.cos_phi * mc_dcdkappa(p, *kappa) * beta;
  if (!(den > 1e-6 * aDb) || !(aDb > 0.0)) {
    /* no usable D_ep (apex with psi = 0, or softening steeper than the
     * elastic stiffness): the exact return for this substep */
    for (i = 0; i < 4; i++)
      sig[i] += de[i];
    return mc_exact(p, sig, kappa, flags);
  }
  dl = aDe > 0.0 ? aDe / den : 0.0;
  for (i = 0; i < 4; i++)
    sig[i] += de[i] - dl * db[i];
  *kappa += beta * dl;
  if (mc_tan_correct(p, sig, kappa, *flags, tol) != 0)
    mask |= mc_exact(p, sig, kappa, flags);
  mask |= mc_tan_tension(p, sig, kappa, flags);
  return mask | MC_MASK_PLASTIC;
}

static double mc_absmax4(const double s[4])
{
  return fmax(fmax(fabs(s[0]), fabs(s[1])), fmax(fabs(s[2]), fabs(s[3])));
}

static int mc_update_tangent(const mat_params *p, double sig[4], const double deps[4],
                             double *kappa, unsigned *flags, mat_result *res)
{
  const mc_params *q = p->block;
  double s0[4], sb[4], de[4], s[4], rem[4], d[4];
  double k = *kappa, c, fb, tol, scale;
  unsigned fl = *flags & ~(MAT_FLAG_PLASTIC | MAT_FLAG_TENSION), mask = 0;
  int i, n, j;

  memcpy(s0, sig, sizeof s0);
  mc_dapply(p, deps, de);
  for (i = 0; i < 4; i++)
    sb[i] = s0[i] + de[i];
  c = strength_cohesion(&q->st, k, fl);
  scale = fabs(q->st.c_peak) * q->st.cos_phi + fmax(mc_absmax4(s0), mc_absmax4(sb));
  tol = MC_FTOL_REL * scale;
  fb = mc_f(p, sb, c);
  if (fb <= 0.0) {
    memcpy(s, sb, sizeof s);
    mask = mc_tan_tension(p, s, &k, &fl);
  } else {
    double f0 = mc_f(p, s0, c), alpha = 0.0, fr, sub;
    fl |= MAT_FLAG_FAILED;
    mask = MC_MASK_PLASTIC;
    if (f0 < 0.0)
      alpha = mc_crossing(p, s0, de, c, f0, fb, tol);
    for (i = 0; i < 4; i++) {
      s[i] = s0[i] + alpha * de[i];
      rem[i] = (1.0 - alpha) * deps[i];
    }
    if (strength_cohesion(&q->st, k, fl) != c) {
      /* sudden drop: from the peak surface onto the residual one */
      if (mc_tan_correct(p, s, &k, fl, tol) != 0)
        mask |= mc_exact(p, s, &k, &fl);
      c = strength_cohesion(&q->st, k, fl);
    }
    mc_dapply(p, rem, d);
    for (i = 0; i < 4; i++)
      d[i] += s[i];
    fr = mc_f(p, d, c);
    sub = MC_TAN_DF * (fabs(c) * q->st.cos_phi + mc_absmax4(d) * q->st.sin_phi) + 1e-12 * p->young;
    n = fr > 0.0 ? (int)ceil(fr / sub) : 1;
    if (n < 1)
      n = 1;
    if (n > MC_TAN_MAXSUB)
      n = MC_TAN_MAXSUB;
    for (i = 0; i < 4; i++)
      rem[i] /= n;
    for (j = 0; j < n; j++)
      mask |= mc_tan_substep(p, s, rem, &k, &fl, tol);
  }
  if (mask & MC_MASK_PLASTIC)
    fl |= MAT_FLAG_PLASTIC;
  if (mask & MC_MASK_TENSION)
    fl |= MAT_FLAG_TENSION;
  if (res) {
    for (i = 0; i < 4; i++)
      d[i] = sb[i] - s[i];
    mat_elastic_strain(p, d, res->deps_p);
    res->dkappa = k - *kappa;
    res->plastic = (mask & MC_MASK_PLASTIC) != 0;
  }
  memcpy(sig, s, sizeof s);
  *kappa = k;
  *flags = fl;
  return 0;
}

int mc_update(const mat_params *p, double sig[4], const double deps[4], double *kappa,
              unsigned *flags, mat_result *res)
{
  const mc_params *q = p->block;
  if (!(isfinite(sig[0]) && isfinite(sig[1]) && isfinite(sig[2]) && isfinite(sig[3]) &&
        isfinite(deps[0]) && isfinite(deps[1]) && isfinite(deps[2]) && isfinite(deps[3]) &&
        isfinite(*kappa)))
    return -1;
  if (*kappa >= q->kappa_cut) {
    /* dilatancy cut-off reached: the same material with psi = 0 */
    mat_params p0 = *p;
    p0.block = q + 1;
    return q->integration == MC_TANGENT ? mc_update_tangent(&p0, sig, deps, kappa, flags, res)
                                        : mc_update_rm(&p0, sig, deps, kappa, flags, res);
  }
  if (q->integration == MC_TANGENT)
    return mc_update_tangent(p, sig, deps, kappa, flags, res);
  return mc_update_rm(p, sig, deps, kappa, flags, res);
}

/* ---------------------------------------------------------------------
 * The model's keys and table
 * --------------------------------------------------------------------- */

/* clang-format off */
static const schema_key mc_keys[] = {
    STRENGTH_KEYS,
    {"integration", T(ENUM), DEF("\"return_mapping\""), .values = "return_mapping|tangent",
     .help = "return_mapping: exact return in principal stress space; tangent: the paper's "
             "elasto-plastic matrix with drift correction.  (Drucker-Prager always uses "
             "the return mapping.)"},
    {"critical_dilation", T(NUMBER), OPT, GT(0),
     .help = "Dilatancy cut-off: psi drops to 0 once sin(psi) kappa, the plastic volumetric "
             "strain (dilation positive) of Mohr-Coulomb plane returns (deps_v = sin psi "
             "dkappa), reaches this, so that a failed mass stops dilating at a critical "
             "state.  The cut-off is checked at the start of each increment.  Absent: psi "
             "constant."},
};
/* clang-format on */

static void mc_parse(void *params, const mat_input *in)
{
  mc_params *q = params;
  strength_parse(&q->st, in);
  q->integration = (mc_integration)mat_input_choice(in, "integration", MC_RETURN_MAPPING);
  q->critical_dilation = mat_input_number(in, "critical_dilation", 0.0);
  if (mat_input_has(in, "critical_dilation") && !(q->st.dilatancy_angle > 0.0))
    mat_input_error(in, "critical_dilation", "needs dilatancy_angle > 0 (psi = %.10g deg)",
                    q->st.dilatancy_angle);
}

static void mc_summary(const void *params, char *buf, size_t len)
{
  const mc_params *q = params;
  strength_summary(&q->st, buf, len);
}

const mat_model mc_model = {
    .name = "mohr_coulomb",
    .params_size = 2 * sizeof(mc_params), /* the material and its twin (mohr_coulomb.h) */
    .keys = mc_keys,
    .nkeys = sizeof mc_keys / sizeof mc_keys[0],
    .rules = STRENGTH_RULES,
    .parse = mc_parse,
    .prepare = mc_prepare,
    .update = mc_update,
    .yield = mc_yield,
    .summary = mc_summary,
};
