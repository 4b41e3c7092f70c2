/*
 * test_mohr_coulomb.c -- the Mohr-Coulomb model (lib/mohr_coulomb.c), both
 * integrations.  Random inputs use fixed seeds; floating-point traps are on
 * (FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW).
 *
 * References for the closed-form values:
 *  - unconfined plane-strain compression, docs/design.md section 4: the limit of the
 *    axial stress with s1 = sigma_xx = 0 and s3 = sigma_yy is
 *    2 c cos(phi) / (1 - sin(phi)) (f = 0 with s1 = 0), and once the stress
 *    is stationary all strain is plastic, on the plane (s1, s3) with flow
 *    (n1, 0, -n3), n = (1 +- sin psi) / 2, so d eps_vol / d eps_axial
 *    = sin(psi) / n3 = 2 sin(psi) / (1 - sin(psi)) with eps_axial = -eps_yy.
 *  - associated flow: the implicit return is the closest point in the
 *    energy norm (e.g. Simo & Hughes 1998, section 3.3); checked against
 *    Dykstra's projection algorithm (Boyle & Dykstra 1986) in that norm.
 */
#define _GNU_SOURCE
#include <check.h>
#include <math.h>
#include <stdlib.h>

#include "mat_testutil.h"
#include "mohr_coulomb.h"
#include "testutil.h"

#define PI 3.14159265358979323846

/* Prepared Mohr-Coulomb parameters (free() them). */
static mat_params *mcp(double c, double phi, double psi, double t, mc_integration integ)
{
  cfg_material m = tu_material("mohr_coulomb", c, phi, psi);
  mat_params *p;
  tu_strength(&m)->tensile_strength = t;
  tu_mc(&m)->integration = integ;
  p = tu_prepare_clear(&m);
  ck_assert_ptr_nonnull(p);
  return p;
}

/* ------------------------------------------------------------------ */

START_TEST(test_invariant_form)
{
  /* 10,000 states, a fifth each on the edge zz = in-plane major (s1 = s2 or
   * s2 = s3), on the edge zz = in-plane minor, with repeated in-plane
   * eigenvalues, and some hydrostatic. */
  tu_rng r = {0x2545f4914f6cdd1dull};
  double worst = 0.0, worst_gsl = 0.0;
  int i, n_edge = 0;
  tu_traps();
  for (i = 0; i < 10000; i++) {
    double c = tu_uniform(&r, 1.1e3, 4.7e4), phi = (i % 7 == 0) ? 0.0 : tu_uniform(&r, 0.0, 0.87);
    double s[4], m, h, rr, fp, fi, ev[3], V[9], fg, scale;
    tu_random_stress(&r, -23.0 * c, 6.0 * c, s);
    m = 0.5 * (s[0] + s[1]);
    h = 0.5 * (s[0] - s[1]);
    rr = hypot(h, s[3]);
    switch (i % 5) {
    case 1: s[2] = m + rr, n_edge++; break;
    case 2: s[2] = m - rr, n_edge++; break;
    case 3: s[0] = s[1] = m, s[3] = 0.0, n_edge++; break;
    case 4:
      if (i % 50 == 4)
        s[0] = s[1] = s[2] = m, s[3] = 0.0;
      break;
    default: break;
    }
    fp = mc_yield_principal(s, sin(phi), cos(phi), c);
    fi = mc_yield_invariant(s, sin(phi), cos(phi), c);
    tu_eigen(s, ev, V);
    fg = 0.5 * (ev[0] - ev[2]) + 0.5 * (ev[0] + ev[2]) * sin(phi) - c * cos(phi);
    scale = c + tu_absmax(s, 4);
    worst = fmax(worst, fabs(fi - fp) / scale);
    worst_gsl = fmax(worst_gsl, fabs(fg - fp) / scale);
    ck_assert_msg(isfinite(fi) && fabs(fi - fp) <= 1e-10 * scale,
                  "state %d: invariant f %.17g, principal f %.17g", i, fi, fp);
    ck_assert_msg(fabs(fg - fp) <= 1e-12 * scale, "state %d: principal f differs from GSL", i);
    ck_assert(fabs(mc_lode_angle(s)) <= PI / 6.0 + 1e-15);
  }
  ck_assert_int_eq(n_edge, 6000);
  /* measured: worst relative difference about 1e-15 */
  ck_assert(worst < 1e-13);
  (void)worst_gsl;
}
END_TEST

START_TEST(test_lode_angle_edges)
{
  /* sigma = (1, 1, -2) is t = +30 deg, (2, -1, -1) is t = -30 deg. */
  const double a[4] = {1.0, -2.0, 1.0, 0.0}, b[4] = {-1.0, 2.0, -1.0, 0.0};
  tu_traps();
  ck_assert_double_eq_tol(mc_lode_angle(a), PI / 6.0, 1e-15);
  ck_assert_double_eq_tol(mc_lode_angle(b), -PI / 6.0, 1e-15);
}
END_TEST

/* ------------------------------------------------------------------ */

/* Parameter sets for the random return tests: phi, psi (deg), sigma_t,
 * c_r / c, kappa_r (0 = sudden drop when c_r != c). */
static const double mc_sets[][5] = {
    {30.0, 15.0, -1.0, 1.0, 0.0},      {35.7, 35.7, -1.0, 1.0, 0.0},
    {23.4, 0.0, -1.0, 1.0, 0.0},       {0.0, 0.0, -1.0, 1.0, 0.0},
    {41.3, 8.2, -1.0, 1.0, 0.0},       {30.0, 15.0, 2.2e3, 1.0, 0.0},
    {27.1, 27.1, 0.0, 1.0, 0.0},       {0.0, 0.0, 4.1e3, 1.0, 0.0},
    {33.3, 11.1, -1.0, 0.147, 0.0137}, {28.6, 9.9, 1.3e3, 0.21, 0.0},
    {31.7, 21.3, 2.9e3, 0.33, 0.0061}, {30.0, 10.0, -1.0, 0.0, 0.0},
    {34.2, 17.1, -1.0, 0.0, 0.0091},
};
#define MC_NSETS ((int)(sizeof mc_sets / sizeof mc_sets[0]))

/* Check the plastic strain increment x (principal, in the trial basis)
 * against the cone of the potential gradients of the surfaces active at
 * the returned stress s (principal, same basis). */
static int mc_flow_ok(const mat_params *p, double c, const double s[3], const double x[3],
                      double trial_scale, int *on_plane, int *at_apex)
{
  double gens[12][3], m1 = 0.5 * (1.0 + tu_pst(p)->sin_phi), m3 = 0.5 * (1.0 - tu_pst(p)->sin_phi);
  double n1 = 0.5 * (1.0 + tu_pst(p)->sin_psi), n3 = 0.5 * (1.0 - tu_pst(p)->sin_psi);
  /* activity within rounding of the trial's size (for c = 0 the apex is 0) */
  double tol = 1e-9 * (c + tu_absmax(s, 3) + 1e-3 * trial_scale);
  int ng = 0, nmc = 0, i, j;
  for (i = 0; i < 3; i++)
    for (j = 0; j < 3; j++)
      if (i != j && fabs(m1 * s[i] - m3 * s[j] - c * tu_pst(p)->cos_phi) <= tol) {
        memset(gens[ng], 0, sizeof gens[ng]);
        gens[ng][i] = n1;
        gens[ng][j] = -n3;
        ng++, nmc++;
      }
  if (tu_pst(p)->tensile_strength >= 0.0)
    for (i = 0; i < 3; i++)
      if (fabs(s[i] - tu_pst(p)->tensile_strength) <= tol) {
        memset(gens[ng], 0, sizeof gens[ng]);
        gens[ng][i] = 1.0;
        ng++;
      }
  *on_plane = (nmc == 1 && ng == 1);
  *at_apex = (nmc == 6);
  return ng > 0 && tu_in_cone(x, gens, ng, 1e-7);
}

static void mc_random_returns(mc_integration integ, unsigned long long seed, int check_flow)
{
  tu_rng r = {seed};
  int i, nplastic = 0, nplane = 0, napex_psi0 = 0;
  double worst = 0.0;
  mat_params *p = NULL;
  tu_traps();
  for (i = 0; i < 10000; i++) {
    const double *ps = mc_sets[i % MC_NSETS];
    double c = tu_uniform(&r, 2.1e3, 3.3e4);
    cfg_material m = tu_material("mohr_coulomb", c, ps[0], ps[1]);
    double s0[4] = {0, 0, 0, 0}, sb[4], s[4], deps[4], k, k0, f, cnew;
    unsigned fl, fl0;
    mat_result res;

    tu_strength(&m)->tensile_strength = ps[2];
    tu_strength(&m)->c_res = ps[3] * c;
    tu_strength(&m)->softening_strain = ps[4];
    tu_mc(&m)->integration = integ;
    free(p); /* the previous state's */
    p = tu_prepare_clear(&m);
    ck_assert_ptr_nonnull(p);
    k0 = ps[4] > 0.0 ? tu_uniform(&r, 0.0, 1.5 * ps[4]) : 0.0;
    fl0 = (ps[3] != 1.0 && i % 3 == 0) ? MAT_FLAG_FAILED : 0u;
    tu_random_stress(&r, -17.0 * c, 4.5 * c, sb);
    if (i % 2) { /* a start state inside the surface (matters for the tangent method) */
      tu_random_stress(&r, -4.0 * c, 0.2 * c, s0);
      if (mc_yield(p, s0, k0, fl0) > 0.0)
        s0[0] = s0[1] = s0[2] = s0[3] = 0.0;
    }
    tu_deps_for(p, s0, sb, deps);
    memcpy(s, s0, sizeof s);
    k = k0;
    fl = fl0;
    ck_assert_int_eq(mc_update(p, s, deps, &k, &fl, &res), 0);
    ck_assert_msg(isfinite(s[0]) && isfinite(s[1]) && isfinite(s[2]) && isfinite(s[3]) &&
                      isfinite(k),
                  "state %d not finite", i);
    f = mc_yield(p, s, k, fl);
    cnew = strength_cohesion(tu_pst(p), k, fl);
    ck_assert(k >= k0);
    if (res.plastic) {
      nplastic++;
      /* failure (the cohesion drop) is reaching the Mohr-Coulomb criterion
       * with the cohesion of the start state; a return for tension alone
       * cracks the point and leaves the failure flag as it was */
      const double fmc =
          mc_yield_principal(sb, tu_pst(p)->sin_phi, tu_pst(p)->cos_phi, /* sb: the trial */
                             strength_cohesion(tu_pst(p), k0, fl0));
      if (fmc > 1e-9 * c)
        ck_assert_msg(fl & MAT_FLAG_FAILED, "state %d: shear failure not flagged", i);
      else if (!(fl0 & MAT_FLAG_FAILED) && fmc < -1e-9 * c)
        ck_assert_msg(!(fl & MAT_FLAG_FAILED) && (fl & MAT_FLAG_TENSION),
                      "state %d: a tension-only return must crack, not fail", i);
      ck_assert_msg(fabs(f) <= 1e-9 * c, "state %d (set %d): |f| = %.3e c after the return", i,
                    i % MC_NSETS, fabs(f) / c);
      worst = fmax(worst, fabs(f) / c);
    } else {
      ck_assert_msg(f <= 1e-9 * c, "state %d: elastic state outside (f = %g)", i, f);
    }
    if (check_flow && res.plastic) {
      /* the plastic strain: deps - C^-1 dsigma, coaxial with the trial
       * stress, in the cone of the active potential gradients */
      double dsig[4], ee[4], dp[4], V[9], ev[3], sc[3], x[3];
      int j, on_plane, at_apex, ok;
      for (j = 0; j < 4; j++)
        dsig[j] = s[j] - s0[j];
      mat_elastic_strain(p, dsig, ee);
      for (j = 0; j < 4; j++) {
        dp[j] = deps[j] - ee[j];
        ck_assert(fabs(dp[j] - res.deps_p[j]) <= 1e-9 * tu_absmax(deps, 4) + 1e-300);
      }
      tu_eigen(sb, ev, V);
      tu_in_basis(s, V, sc);
      tu_in_basis(dp, V, x);
      ck_assert(tu_offdiag(s, V) <= 1e-9 * tu_absmax(sc, 3));
      ck_assert(tu_offdiag(dp, V) <= 1e-9 * tu_absmax(x, 3));
      ck_assert_double_eq_tol(k - k0, mat_plastic_shear_strain(dp), 1e-9 * (k - k0) + 1e-300);
      ok = mc_flow_ok(p, cnew, sc, x, tu_absmax(ev, 3), &on_plane, &at_apex);
      if (at_apex && tu_pst(p)->sin_psi == 0.0) {
        /* psi = 0 beyond the apex: no volume-preserving flow reaches the
         * surface; the documented answer is the apex itself */
        napex_psi0++;
        ck_assert(fabs(sc[0] - cnew * tu_pst(p)->cos_phi / tu_pst(p)->sin_phi) <=
                  1e-9 * (c + tu_absmax(ev, 3)));
        continue;
      }
      ck_assert_msg(ok,
                    "state %d (set %d): plastic strain (%g %g %g) outside the cone, s = (%.17g "
                    "%.17g %.17g), c %g trial (%g %g %g)",
                    i, i % MC_NSETS, x[0], x[1], x[2], sc[0], sc[1], sc[2], cnew, ev[0], ev[1],
                    ev[2]);
      if (on_plane) {
        /* on the plane: volumetric / shear = sin(psi) */
        double e1 = fmax(fmax(x[0], x[1]), x[2]), e3 = fmin(fmin(x[0], x[1]), x[2]);
        ck_assert_double_eq_tol((x[0] + x[1] + x[2]) / (e1 - e3), tu_pst(p)->sin_psi, 1e-8);
        nplane++;
      }
    }
  }
  free(p);
  ck_assert_int_gt(nplastic, 6000);
  if (check_flow) {
    ck_assert_int_gt(nplane, 1000);
    ck_assert_int_gt(napex_psi0, 0);
  }
  /* measured: return mapping 8e-14 c, tangent 1.7e-12 c (the tangent's
   * drift correction stops at |f| <= 1e-13 (c + |sigma|)) */
  ck_assert(worst <= (integ == MC_TANGENT ? 1e-11 : 1e-12));
}

START_TEST(test_return_mapping_random)
{
  mc_random_returns(MC_RETURN_MAPPING, 0x853c49e6748fea9bull, 1);
}
END_TEST

START_TEST(test_tangent_random)
{
  mc_random_returns(MC_TANGENT, 0xda3e39cb94b95bdbull, 0);
}
END_TEST

/* ------------------------------------------------------------------ */

/* Dykstra's algorithm: the projection of y onto the intersection of the
 * half-spaces a_i . x <= k_i in the energy norm x . D^-1 x (the projection
 * onto one half-space moves along D a_i). */
static void mc_dykstra(const mat_params *p, double (*a)[3], const double *kk, int n,
                       const double y[3], double x[3])
{
  double inc[9][3], da[9][3], ada[9];
  int it, i, j;
  memcpy(x, y, 3 * sizeof *x);
  memset(inc, 0, sizeof inc);
  for (i = 0; i < n; i++) {
    double tr = a[i][0] + a[i][1] + a[i][2];
    for (j = 0; j < 3; j++)
      da[i][j] = p->lambda * tr + 2.0 * p->mu * a[i][j];
    ada[i] = a[i][0] * da[i][0] + a[i][1] * da[i][1] + a[i][2] * da[i][2];
  }
  for (it = 0; it < 40000; it++)
    for (i = 0; i < n; i++) {
      double z[3], v;
      for (j = 0; j < 3; j++)
        z[j] = x[j] + inc[i][j];
      v = a[i][0] * z[0] + a[i][1] * z[1] + a[i][2] * z[2] - kk[i];
      for (j = 0; j < 3; j++) {
        double xn = v > 0.0 ? z[j] - v / ada[i] * da[i][j] : z[j];
        inc[i][j] = z[j] - xn;
        x[j] = xn;
      }
    }
}

static double mc_energy3(const mat_params *p, const double a[3], const double b[3])
{
  double d[3] = {a[0] - b[0], a[1] - b[1], a[2] - b[2]}, tr = d[0] + d[1] + d[2];
  double lc = p->lambda / (3.0 * p->lambda + 2.0 * p->mu);
  return (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] - lc * tr * tr) / (2.0 * p->mu);
}

static double mc_fmax3(double (*a)[3], const double *kk, int n, const double x[3])
{
  double f = -HUGE_VAL;
  int i;
  for (i = 0; i < n; i++)
    f = fmax(f, a[i][0] * x[0] + a[i][1] * x[1] + a[i][2] * x[2] - kk[i]);
  return f;
}

START_TEST(test_associated_closest_point)
{
  tu_rng r = {0x6a09e667f3bcc909ull};
  int i, nret = 0;
  double worst_d = 0.0;
  tu_traps();
  for (i = 0; i < 240; i++) {
    double c = 1.234e4, t = (i % 2) ? 3.21e3 : -1.0;
    mat_params *p = mcp(c, 32.5, 32.5, t, MC_RETURN_MAPPING);
    double a[9][3], kk[9], m1 = 0.5 * (1 + tu_pst(p)->sin_phi), m3 = 0.5 * (1 - tu_pst(p)->sin_phi);
    double s0[4] = {0, 0, 0, 0}, sb[4], s[4], deps[4], k = 0.0, V[9], yb[3], xc[3], xd[3];
    double inner[3], dc, dd;
    unsigned fl = 0;
    int n = 0, ii, jj, smp;
    mat_result res;

    for (ii = 0; ii < 3; ii++)
      for (jj = 0; jj < 3; jj++)
        if (ii != jj) {
          memset(a[n], 0, sizeof a[n]);
          a[n][ii] = m1;
          a[n][jj] = -m3;
          kk[n++] = c * tu_pst(p)->cos_phi;
        }
    if (t >= 0.0)
      for (ii = 0; ii < 3; ii++) {
        memset(a[n], 0, sizeof a[n]);
        a[n][ii] = 1.0;
        kk[n++] = t;
      }
    tu_random_stress(&r, -9.0 * c, 5.0 * c, sb);
    tu_deps_for(p, s0, sb, deps);
    memcpy(s, s0, sizeof s);
    mc_update(p, s, deps, &k, &fl, &res);
    if (!res.plastic) {
      free(p);
      continue;
    }
    nret++;
    tu_eigen(sb, yb, V);
    tu_in_basis(s, V, xc);
    mc_dykstra(p, a, kk, n, yb, xd);
    dc = mc_energy3(p, yb, xc);
    dd = mc_energy3(p, yb, xd);
    /* the same point as the constrained minimisation, and not farther */
    ck_assert_msg(fabs(xc[0] - xd[0]) + fabs(xc[1] - xd[1]) + fabs(xc[2] - xd[2]) <= 1e-6 * c,
                  "state %d: return (%g %g %g), Dykstra (%g %g %g)", i, xc[0], xc[1], xc[2], xd[0],
                  xd[1], xd[2]);
    ck_assert(dc <= dd * (1.0 + 1e-9) + 1e-300);
    worst_d = fmax(worst_d, fabs(xc[0] - xd[0]) + fabs(xc[1] - xd[1]) + fabs(xc[2] - xd[2]));
    /* sampling: points of the surface near the return are not closer */
    inner[0] = inner[1] = inner[2] =
        fmin(c * tu_pst(p)->cos_phi / tu_pst(p)->sin_phi, t >= 0.0 ? t : HUGE_VAL) - c;
    for (smp = 0; smp < 300; smp++) {
      double z[3], lo = 0.0, hi = 1.0, w = 0.05 * (sqrt(2.0 * p->mu * dc) + c), q[3];
      int b;
      for (jj = 0; jj < 3; jj++)
        z[jj] = xc[jj] + tu_uniform(&r, -w, w);
      /* radial projection from the inner point onto f = 0 */
      for (b = 0; b < 60; b++) {
        for (jj = 0; jj < 3; jj++)
          q[jj] = inner[jj] + hi * (z[jj] - inner[jj]);
        if (mc_fmax3(a, kk, n, q) > 0.0)
          break;
        hi *= 2.0;
      }
      if (b == 60)
        continue;
      for (b = 0; b < 200; b++) {
        double mid = 0.5 * (lo + hi);
        for (jj = 0; jj < 3; jj++)
          q[jj] = inner[jj] + mid * (z[jj] - inner[jj]);
        if (mc_fmax3(a, kk, n, q) > 0.0)
          hi = mid;
        else
          lo = mid;
      }
      for (jj = 0; jj < 3; jj++)
        q[jj] = inner[jj] + lo * (z[jj] - inner[jj]);
      ck_assert_msg(mc_energy3(p, yb, q) >= dc * (1.0 - 1e-9),
                    "state %d: a surface point closer than the return", i);
    }
    free(p);
  }
  ck_assert_int_gt(nret, 150);
  (void)worst_d;
}
END_TEST

/* ------------------------------------------------------------------ */

START_TEST(test_tresca_and_psi_zero)
{
  /* phi = 0, psi = 0 (Tresca: no apex) and phi > 0, psi = 0 (no dilation),
   * both integrations, with traps on: no NaN, no division by zero. */
  tu_rng r = {0xbb67ae8584caa73bull};
  int integ, i;
  tu_traps();
  for (integ = 0; integ < 2; integ++)
    for (i = 0; i < 3000; i++) {
      double c = 8.765e3;
      mat_params *p =
          mcp(c, (i % 2) ? 0.0 : 26.6, 0.0, (i % 3 == 0) ? 1.9e3 : -1.0, (mc_integration)integ);
      double s0[4] = {0, 0, 0, 0}, sb[4], s[4], deps[4], k = 0.0;
      unsigned fl = 0;
      mat_result res;
      tu_random_stress(&r, -12.0 * c, 6.0 * c, sb);
      if (i % 5 == 0) /* hydrostatic, beyond the apex for phi > 0 */
        sb[0] = sb[1] = sb[2] = fabs(sb[0]), sb[3] = 0.0;
      tu_deps_for(p, s0, sb, deps);
      memcpy(s, s0, sizeof s);
      ck_assert_int_eq(mc_update(p, s, deps, &k, &fl, &res), 0);
      ck_assert(isfinite(s[0]) && isfinite(s[1]) && isfinite(s[2]) && isfinite(s[3]));
      ck_assert(isfinite(k) && isfinite(res.deps_p[0]));
      ck_assert(fabs(mc_yield(p, s, k, fl)) <= 1e-9 * c || !res.plastic);
      if (tu_pst(p)->sin_phi > 0.0 && tu_pst(p)->tensile_strength < 0.0 && i % 5 == 0) {
        /* hydrostatic trial beyond c cot(phi), psi = 0: the apex */
        double apex = c * tu_pst(p)->cos_phi / tu_pst(p)->sin_phi;
        if (sb[0] > apex) {
          ck_assert_double_eq_tol(s[0], apex, 1e-9 * c);
          ck_assert_double_eq_tol(s[1], apex, 1e-9 * c);
          ck_assert_double_eq_tol(s[2], apex, 1e-9 * c);
          ck_assert_double_eq_tol(s[3], 0.0, 1e-9 * c);
        }
      }
      free(p);
    }
}
END_TEST

START_TEST(test_apex_and_edges_exact)
{
  int integ;
  tu_traps();
  for (integ = 0; integ < 2; integ++) {
    double c = 1.234e4;
    mat_params *p = mcp(c, 31.2, 12.4, -1.0, (mc_integration)integ);
    double apex = c * tu_pst(p)->cos_phi / tu_pst(p)->sin_phi, s[4], deps[4], k, ev[3], V[9], sb[4];
    const double zero[4] = {0, 0, 0, 0};
    unsigned fl;
    mat_result res;
    int j;

    /* 1. exactly at the apex, no increment and an extension increment */
    for (j = 0; j < 2; j++) {
      s[0] = s[1] = s[2] = apex, s[3] = 0.0;
      k = 0.0, fl = 0;
      deps[0] = deps[1] = deps[2] = j ? 3.3e-4 : 0.0;
      deps[3] = 0.0;
      ck_assert_int_eq(mc_update(p, s, j ? deps : zero, &k, &fl, &res), 0);
      ck_assert(isfinite(s[0]) && isfinite(s[3]));
      ck_assert_double_eq_tol(s[0], apex, 1e-9 * c);
      ck_assert_double_eq_tol(s[1], apex, 1e-9 * c);
      ck_assert_double_eq_tol(s[2], apex, 1e-9 * c);
      ck_assert(fabs(mc_yield(p, s, k, fl)) <= 1e-9 * c);
    }

    /* 2. trial exactly on the edge s1 = s2 (zz equal to the in-plane major) */
    {
      double m = -3.1e4, h = 3.3e4, th = 0.37;
      sb[0] = m + h * cos(2 * th), sb[1] = m - h * cos(2 * th), sb[3] = h * sin(2 * th);
      sb[2] = 0.5 * (sb[0] + sb[1]) + hypot(0.5 * (sb[0] - sb[1]), sb[3]);
      s[0] = s[1] = s[2] = s[3] = 0.0;
      k = 0.0, fl = 0;
      tu_deps_for(p, s, sb, deps);
      ck_assert(mc_yield(p, sb, 0.0, 0) > 0.0);
      mc_update(p, s, deps, &k, &fl, &res);
      tu_eigen(s, ev, V);
      ck_assert(res.plastic);
      ck_assert(fabs(mc_yield(p, s, k, fl)) <= 1e-9 * c);
      ck_assert_msg(fabs(ev[0] - ev[1]) <= 1e-9 * c, "edge s1 = s2 lost: %g %g %g", ev[0], ev[1],
                    ev[2]);
    }
    /* 3. trial exactly on the edge s2 = s3 with the in-plane pair repeated */
    {
      sb[0] = sb[1] = -4.4e4, sb[3] = 0.0, sb[2] = 1.1e3;
      s[0] = s[1] = s[2] = s[3] = 0.0;
      k = 0.0, fl = 0;
      tu_deps_for(p, s, sb, deps);
      mc_update(p, s, deps, &k, &fl, &res);
      ck_assert(res.plastic);
      ck_assert(fabs(mc_yield(p, s, k, fl)) <= 1e-9 * c);
      ck_assert_double_eq_tol(s[0], s[1], 1e-9 * c);
      ck_assert_double_eq_tol(s[3], 0.0, 1e-9 * c);
      ck_assert(s[2] > s[0]);
    }
    /* 4. starting on an edge of the surface and loading along it */
    {
      double s3 = -2.9e4, s1 = (c * tu_pst(p)->cos_phi + 0.5 * (1 - tu_pst(p)->sin_phi) * s3) /
                               (0.5 * (1 + tu_pst(p)->sin_phi));
      double d[4] = {1.5e-4, -2.3e-4, 1.5e-4, 0.0};
      s[0] = s1, s[1] = s3, s[2] = s1, s[3] = 0.0; /* s1 = s2 = xx = zz */
      ck_assert(fabs(mc_yield(p, s, 0.0, 0)) <= 1e-9 * c);
      k = 0.0, fl = 0;
      for (j = 0; j < 20; j++) {
        mc_update(p, s, d, &k, &fl, &res);
        ck_assert(isfinite(s[0]) && isfinite(s[1]) && isfinite(s[2]));
        ck_assert(fabs(mc_yield(p, s, k, fl)) <= 1e-9 * c);
      }
      ck_assert(res.plastic);
      ck_assert_double_eq_tol(s[0], s[2], 1e-6 * c); /* still on the edge */
    }
    free(p);
  }
}
END_TEST

/* ------------------------------------------------------------------ */

START_TEST(test_smooth_gradient)
{
  /* The rounded surface's gradient against central differences, in and
   * beyond the transition zone, and the rounded K continuous at t_T. */
  tu_rng r = {0x3c6ef372fe94f82bull};
  int i, nround = 0;
  tu_traps();
  for (i = 0; i < 2000; i++) {
    double c = 1.5e4, sa = sin(tu_uniform(&r, 0.0, 0.8)), ca = sqrt(1.0 - sa * sa);
    double s[4], g[4], h = 1e-5 * c;
    int j;
    if (i % 11 == 0)
      sa = 0.0, ca = 1.0;
    tu_random_stress(&r, -10.0 * c, 3.0 * c, s);
    if (fabs(mc_lode_angle(s)) > MC_LODE_TRANSITION_DEG * PI / 180.0)
      nround++;
    mc_smooth_gradient(s, sa, ca, c, g);
    for (j = 0; j < 4; j++) {
      double sp[4], sm[4], fd;
      memcpy(sp, s, sizeof sp);
      memcpy(sm, s, sizeof sm);
      sp[j] += h;
      sm[j] -= h;
      fd = (mc_smooth_value(sp, sa, ca, c) - mc_smooth_value(sm, sa, ca, c)) / (2.0 * h);
      if (j == 3)
        fd *= 0.5; /* tensor gradient: df = 2 g_xy dsigma_xy */
      ck_assert_msg(fabs(fd - g[j]) <= 1e-7, "state %d comp %d: fd %.9g, grad %.9g", i, j, fd,
                    g[j]);
    }
    /* the rounding moves the surface inwards only: 0 <= f_s - f <= a sin(phi)
     * + 0.04 sqrt(J2) (K_s - K <= 0.037 for t_T = 25 deg, sin(phi) <= 0.72) */
    {
      double ev[3], V[9], sq, dfs;
      tu_eigen(s, ev, V);
      sq = sqrt(((ev[0] - ev[1]) * (ev[0] - ev[1]) + (ev[1] - ev[2]) * (ev[1] - ev[2]) +
                 (ev[0] - ev[2]) * (ev[0] - ev[2])) /
                6.0);
      dfs = mc_smooth_value(s, sa, ca, c) - mc_yield_invariant(s, sa, ca, c);
      ck_assert(dfs >= -1e-9 * c);
      ck_assert(dfs <= MC_APEX_SMOOTHING * c * ca + 0.04 * sq);
    }
  }
  ck_assert_int_gt(nround, 200);
}
END_TEST

/* ------------------------------------------------------------------ */

static double mc_peak_theory(double c, double phi_deg)
{
  double phi = phi_deg * PI / 180.0;
  return 2.0 * c * cos(phi) / (1.0 - sin(phi));
}

START_TEST(test_compression_peak_and_dilation)
{
  /* docs/design.md section 4: E = 1e7, nu = 0.3, c = 1e4, phi = 30, psi = 15. */
  enum { N = 900 };
  static double q[2][N], ea[2][N], ev[2][N];
  const double de = 1.37e-5, qth = mc_peak_theory(1e4, 30.0);
  const double rate_th = 2.0 * sin(15.0 * PI / 180.0) / (1.0 - sin(15.0 * PI / 180.0));
  double peak[2], rate[2], maxdiff = 0.0;
  int integ, i;
  tu_traps();
  for (integ = 0; integ < 2; integ++) {
    cfg_material m = tu_material("mohr_coulomb", 1e4, 30.0, 15.0);
    sphsoil_point *pt;
    tu_mc(&m)->integration = (mc_integration)integ;
    ck_assert_int_eq(point_create_from_cfg(&m, &pt), SPHSOIL_OK);
    cfg_material_clear(&m); /* the point has its copy */
    ck_assert_int_eq(tu_compression(pt, de, N, q[integ], ea[integ], ev[integ]), SPHSOIL_OK);
    peak[integ] = 0.0;
    for (i = 0; i < N; i++)
      peak[integ] = fmax(peak[integ], q[integ][i]);
    /* the slope over the last third (well after failure at ~0.32 %) */
    rate[integ] =
        (ev[integ][N - 1] - ev[integ][2 * N / 3]) / (ea[integ][N - 1] - ea[integ][2 * N / 3]);
    /* volume first decreases (elastic), then increases */
    ck_assert(ev[integ][100] < 0.0);
    ck_assert(ev[integ][N - 1] > ev[integ][300]);
    ck_assert(pt->flags & MAT_FLAG_FAILED);
    sphsoil_point_destroy(pt);
  }
  for (i = 0; i < N; i++)
    maxdiff = fmax(maxdiff, fabs(q[0][i] - q[1][i]));
  for (integ = 0; integ < 2; integ++) {
    ck_assert_msg(fabs(peak[integ] / qth - 1.0) <= 0.005,
                  "integration %d: peak %.6g Pa, theory %.6g", integ, peak[integ], qth);
    ck_assert_msg(fabs(rate[integ] / rate_th - 1.0) <= 0.01,
                  "integration %d: dilation rate %.6g, theory %.6g", integ, rate[integ], rate_th);
  }
  /* measured: peak errors 7e-12 (return mapping) and 1e-10 (tangent);
   * dilation rate errors 2e-13 and 4.9e-4 (the tangent's flow direction
   * comes from the rounded potential: the hyperbolic apex term shortens its
   * deviatoric part by sqrt(J2 K^2 / (J2 K^2 + a^2 sin^2 psi)) ~ 0.9997). */
  ck_assert(fabs(peak[0] / qth - 1.0) <= 1e-9);
  ck_assert(fabs(peak[1] / qth - 1.0) <= 1e-8);
  ck_assert(fabs(rate[0] / rate_th - 1.0) <= 1e-9);
  ck_assert(fabs(rate[1] / rate_th - 1.0) <= 1e-3);
  /* both integrations agree: axial stress within 1e-6 of the peak along the path */
  ck_assert_msg(maxdiff <= 1e-6 * qth, "integrations differ by %g Pa", maxdiff);
}
END_TEST

static void mc_softening_path(int sudden, int integ, double *q)
{
  enum { N = 2600 };
  static double ea[N], ev[N];
  const double c = 1e4, cr = 2.385e3, kr = 0.0173;
  const double qpeak = mc_peak_theory(c, 30.0), qres = mc_peak_theory(cr, 30.0);
  cfg_material m = tu_material("mohr_coulomb", c, 30.0, 15.0);
  sphsoil_point *pt;
  int i, ip = 0, nsoft = 0;

  tu_strength(&m)->c_res = cr;
  tu_strength(&m)->softening_strain = sudden ? 0.0 : kr;
  tu_mc(&m)->integration = (mc_integration)integ;
  ck_assert_int_eq(point_create_from_cfg(&m, &pt), SPHSOIL_OK);
  cfg_material_clear(&m); /* the point has its copy */
  for (i = 0; i < N; i++) {
    double kappa;
    ck_assert_int_eq(tu_compression(pt, 1.37e-5, 1, q + i, ea + i, ev + i), SPHSOIL_OK);
    sphsoil_point_get_strain(pt, NULL, NULL, &kappa);
    if (q[i] > q[ip])
      ip = i;
    if (kappa > 0.0) {
      /* on the surface of the current cohesion */
      double cc = strength_cohesion(tu_pst(pt->par), kappa, pt->flags);
      ck_assert_msg(fabs(q[i] / mc_peak_theory(cc, 30.0) - 1.0) <= 1e-6,
                    "step %d: q = %.9g, 2 c(kappa) cos / (1 - sin) = %.9g", i, q[i],
                    mc_peak_theory(cc, 30.0));
      if (!sudden && kappa < kr && i > 0) {
        ck_assert(q[i] <= q[i - 1] + 1e-9 * qpeak); /* softening branch */
        nsoft++;
      }
    }
  }
  ck_assert(q[ip] <= qpeak * (1.0 + 1e-9));
  ck_assert(q[ip] >= qpeak * 0.99);
  if (sudden)
    ck_assert_double_eq_tol(q[ip + 1], qres, 0.005 * qres); /* one step after the peak */
  else
    ck_assert_int_gt(nsoft, 100);
  ck_assert_msg(fabs(q[N - 1] / qres - 1.0) <= 0.005, "final %.9g Pa, residual %.9g Pa", q[N - 1],
                qres);
  ck_assert(pt->kappa > (sudden ? 0.0 : kr));
  sphsoil_point_destroy(pt);
}

/* Both integrations along the softening path agree to 1e-3 of the peak.
 * Measured: 1.5e-4 for linear softening, where the tangent's kappa comes
 * from the rounded potential (its deviatoric part 0.03 % shorter, so kappa
 * and the softening lag by that much), and less for the sudden drop. */
static void mc_softening_both(int sudden)
{
  static double q[2][2600];
  double d = 0.0;
  int i;
  mc_softening_path(sudden, MC_RETURN_MAPPING, q[0]);
  mc_softening_path(sudden, MC_TANGENT, q[1]);
  for (i = 0; i < 2600; i++)
    d = fmax(d, fabs(q[0][i] - q[1][i]));
  ck_assert_msg(d <= 1e-3 * mc_peak_theory(1e4, 30.0), "integrations differ by %g Pa", d);
  ck_assert_msg(d > 0.0 || sudden, "identical paths: the tangent method was not used");
}

START_TEST(test_softening_sudden_drop)
{
  tu_traps();
  mc_softening_both(1);
}
END_TEST

START_TEST(test_softening_linear)
{
  tu_traps();
  mc_softening_both(0);
}
END_TEST

START_TEST(test_sudden_drop_single_update)
{
  /* The update that first violates f with the peak cohesion sets the flag
   * and ends on the residual surface. */
  int integ;
  tu_traps();
  for (integ = 0; integ < 2; integ++) {
    cfg_material m = tu_material("mohr_coulomb", 2.0e4, 30.0, 10.0);
    mat_params *p;
    double s[4] = {-2.0e3, -3.0e4, -8.0e3, 1.0e3}, d[4] = {2.0e-3, -2.0e-3, 0.0, 0.0}, k = 0.0;
    double sb[4];
    unsigned fl = 0;
    mat_result res;
    tu_strength(&m)->c_res = 1470.0;
    tu_mc(&m)->integration = (mc_integration)integ;
    p = tu_prepare_clear(&m);
    memcpy(sb, s, sizeof sb);
    mat_elastic_increment(p, sb, d);
    ck_assert(mc_yield(p, s, 0.0, 0) < 0.0);
    ck_assert(mc_yield(p, sb, 0.0, 0) > 0.0);
    mc_update(p, s, d, &k, &fl, &res);
    ck_assert(fl & MAT_FLAG_FAILED);
    ck_assert(res.plastic);
    ck_assert_double_eq_tol(strength_cohesion(tu_pst(p), k, fl), 1470.0, 1e-12);
    ck_assert(fabs(mc_yield_principal(s, tu_pst(p)->sin_phi, tu_pst(p)->cos_phi, 1470.0)) <=
              1e-9 * 2.0e4);
    free(p);
  }
}
END_TEST

START_TEST(test_tension_cutoff)
{
  /* Uniaxial plane-strain tension: eps_yy driven, sigma_xx = sigma_xy = 0,
   * eps_zz = 0.  Elastic slope E / (1 - nu^2) until sigma_yy = sigma_t. */
  const int ctl[4] = {1, 0, 0, 1};
  const double tg[4] = {0, 0, 0, 0}, d[4] = {0.0, 1.37e-5, 0.0, 0.0}, t = 3.7e3;
  int integ, i;
  tu_traps();
  for (integ = 0; integ < 2; integ++) {
    cfg_material m = tu_material("mohr_coulomb", 1e4, 30.0, 15.0);
    sphsoil_point *pt;
    double s[4], smax = 0.0;
    int ncut = 0;
    tu_strength(&m)->tensile_strength = t;
    tu_mc(&m)->integration = (mc_integration)integ;
    ck_assert_int_eq(point_create_from_cfg(&m, &pt), SPHSOIL_OK);
    cfg_material_clear(&m); /* the point has its copy */
    ck_assert_int_eq(sphsoil_point_step(pt, d, ctl, tg, s), SPHSOIL_OK);
    ck_assert_double_eq_tol(s[1], 1e7 / (1.0 - 0.09) * 1.37e-5, 1e-6);
    for (i = 1; i < 600; i++) {
      ck_assert_int_eq(sphsoil_point_step(pt, d, ctl, tg, s), SPHSOIL_OK);
      smax = fmax(smax, s[1]);
      if (pt->flags & MAT_FLAG_TENSION) {
        ncut++;
        ck_assert_double_eq_tol(s[1], t, 1e-9 * t);
      }
    }
    ck_assert(smax <= t * (1.0 + 1e-9));
    ck_assert_int_gt(ncut, 300);
    ck_assert(fabs(s[0]) <= 1e-6 && fabs(s[3]) <= 1e-6);
    ck_assert(sphsoil_point_yield(pt) <= 1e-9 * t);
    sphsoil_point_destroy(pt);
  }
}
END_TEST

START_TEST(test_nonfinite_input)
{
  /* the update refuses non-finite input (-1) instead of spreading NaN */
  double s[4] = {0, 0, 0, 0}, d[4] = {0.0, INFINITY, 0.0, 0.0}, k = 0.0;
  unsigned fl = 0;
  int integ;
  tu_traps();
  for (integ = 0; integ < 2; integ++) {
    mat_params *p = mcp(1e4, 30.0, 15.0, -1.0, (mc_integration)integ);
    ck_assert_int_eq(mc_update(p, s, d, &k, &fl, NULL), -1);
    d[1] = 0.0, s[2] = NAN;
    ck_assert_int_eq(mc_update(p, s, d, &k, &fl, NULL), -1);
    s[2] = 0.0, d[1] = INFINITY;
    free(p);
  }
}
END_TEST

static Suite *mc_suite(void)
{
  Suite *s = suite_create("mohr_coulomb");
  TCase *tc = tcase_create("core");
  tcase_set_timeout(tc, 120);
  tcase_add_test(tc, test_invariant_form);
  tcase_add_test(tc, test_lode_angle_edges);
  tcase_add_test(tc, test_return_mapping_random);
  tcase_add_test(tc, test_tangent_random);
  tcase_add_test(tc, test_associated_closest_point);
  tcase_add_test(tc, test_tresca_and_psi_zero);
  tcase_add_test(tc, test_apex_and_edges_exact);
  tcase_add_test(tc, test_smooth_gradient);
  tcase_add_test(tc, test_compression_peak_and_dilation);
  tcase_add_test(tc, test_softening_sudden_drop);
  tcase_add_test(tc, test_softening_linear);
  tcase_add_test(tc, test_sudden_drop_single_update);
  tcase_add_test(tc, test_tension_cutoff);
  tcase_add_test(tc, test_nonfinite_input);
  suite_add_tcase(s, tc);
  return s;
}

int main(void)
{
  return tu_run_suite(mc_suite()) ? EXIT_FAILURE : EXIT_SUCCESS;
}
