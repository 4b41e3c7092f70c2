/*
 * pair_laws.h -- the SPH pair laws of Ono, Nishida & Kiyono (2006), each
 * written once, over a lane vector: one lane per particle, the operations
 * of IEEE doubles applied lane by lane.  A template: included once per
 * instance after its lane operations (lib/pair_lane1.h for one lane in
 * portable C; AVX2 and AVX-512 in lib/pair_simd.c), with FN(name) naming
 * the instance's copies.  lib/pair_sweep.h builds the two pair passes
 * from these laws; lib/kernel.c evaluates its kernel with them.
 *
 * The lane operations an instance defines: the types vd (LW doubles), vm
 * (LW masks, what a comparison of two vd gives) and vi (LW indices);
 * SPLAT(x) (x in every lane), LANE(v, i) (lane i, an lvalue), SEL(m, a, b)
 * (a where m, else b), AND(a, m) (a where m, else +0), COUNT(c, m) (c + 1
 * where m), ACTIVE(q, len) (the lanes with an entry q), GATHER(base, idx, k)
 * (base[idx + k], k a small constant),
 * LOAD_J(p) (LW uint32 at p as indices), LOAD_D(p) / STORE_D(p, v) (LW
 * doubles at p), VSQRT(x), FMADD(a, b, c) = a b + c and FNMADD(a, b, c) =
 * -a b + c, fused (one rounding) in the pair instances.  No other
 * contraction (-ffp-contract=off): every lane of every instance forms the
 * same bits.
 */

#ifndef PAIR_INLINE
#if defined(__GNUC__)
#define PAIR_INLINE static inline __attribute__((always_inline))
#else
#define PAIR_INLINE static inline
#endif
#endif

/* The instance's names of the laws' types. */
#define kcoef_t FN(kcoef)
#define sums_t FN(sums)

/* ---- the kernel (lib/kernel.h) -------------------------------------- */

/* The kernel's constants in every lane. */
typedef struct {
  vd alpha, ih, cw1, cw2, cw3, cf1, cf2, cf3;
} kcoef_t;

PAIR_INLINE kcoef_t FN(kcoef_of)(const kernel *k)
{
  kcoef_t c;
  c.alpha = SPLAT(k->alpha);
  c.ih = SPLAT(k->inv_h);
  c.cw1 = SPLAT(k->cw1);
  c.cw2 = SPLAT(k->cw2);
  c.cw3 = SPLAT(k->cw3);
  c.cf1 = SPLAT(k->cf1);
  c.cf2 = SPLAT(k->cf2);
  c.cf3 = SPLAT(k->cf3);
  return c;
}

/* W and F = (dW/dr) / r at r < support: the cubic spline (eq. 14-16, in
 * the Horner form of kernel.h) or Wendland C2.  Selects rather than
 * branches; at r >= support the values are finite and meaningless (the
 * callers mask them). */
PAIR_INLINE void FN(law_kernel)(const kcoef_t *c, int cubic, vd r, vd *w, vd *f)
{
  const vd one = SPLAT(1.0);
  const vd q = r * c->ih;
  if (cubic) {
    const vd w1 = FMADD(q * q, FMADD(c->cw2, q, c->cw1), c->alpha);
    const vd f1 = FMADD(c->cf2, q, c->cf1);
    const vd t = SPLAT(2.0) - q, t2 = t * t;
    const vd rs = SEL(r > SPLAT(0.0), r, one); /* q <= 1 there: the select drops f2 */
    const vd w2 = c->cw3 * t2 * t;
    const vd f2 = c->cf3 * t2 / rs;
    const vm inner = q <= one;
    *w = SEL(inner, w1, w2);
    *f = SEL(inner, f1, f2);
  } else {
    /* W = alpha (1 - q/2)^4 (2q + 1), dW/dr = alpha (-5 q (1 - q/2)^3) / h */
    const vd t = one - SPLAT(0.5) * q;
    const vd t3 = t * t * t;
    *w = c->alpha * t3 * t * (SPLAT(2.0) * q + one);
    *f = SPLAT(-5.0) * c->alpha * t3 * c->ih * c->ih;
  }
}

/* ---- geometry of a pair --------------------------------------------- */

/* x_a - x_b, with the minimum image in x when periodic (period len, half
 * = len / 2), as nbr_dx. */
PAIR_INLINE vd FN(law_dx)(vd xa, vd xb, int periodic, vd len, vd half)
{
  const vd d = xa - xb;
  if (!periodic)
    return d;
  return SEL(d > half, d - len, SEL(d < -half, d + len, d));
}

/* r_ab^2 */
PAIR_INLINE vd FN(law_r2)(vd rx, vd ry)
{
  return FMADD(rx, rx, ry * ry);
}

/* ---- pass 1: density, velocity gradient, correction ------------------ */

/* The row sums of pass 1 for LW particles. */
typedef struct {
  vd rs, lxx, lxy, lyx, lyy, dr, mxx, mxy, myx, myy;
  vd t0, t1, t2, t3, f0, f1, f2, f3, f4, q0, q1, q2, q3, q4, q5; /* quadratic correction */
} sums_t;

/* Summation density, eq. (26): rho_a = sum_b m_b W_ab. */
PAIR_INLINE vd FN(law_density)(vd rho, vd mb, vd w)
{
  return FMADD(mb, w, rho);
}

/* Velocity gradient, eq. (22): rho_a L_a = sum_b m_b (v_b - v_a) (x)
 * grad_a W_ab, with dv = v_b - v_a and g = m_b grad_a W_ab = m_b F_ab x_ab. */
PAIR_INLINE void FN(law_gradient)(sums_t *s, vd dvx, vd dvy, vd gx, vd gy)
{
  s->lxx = FMADD(dvx, gx, s->lxx);
  s->lxy = FMADD(dvx, gy, s->lxy);
  s->lyx = FMADD(dvy, gx, s->lyx);
  s->lyy = FMADD(dvy, gy, s->lyy);
}

/* Continuity rate (Monaghan 1992, eq. 3.5): drho_a/dt = sum_b m_b (v_a -
 * v_b) . grad_a W_ab. */
PAIR_INLINE vd FN(law_continuity)(vd dr, vd dvx, vd dvy, vd gx, vd gy)
{
  return dr - (dvx * gx + dvy * gy);
}

/* Correction matrix (Bonet & Lok 1999): rho_a M_a = sum_b m_b (x_b - x_a)
 * (x) grad_a W_ab, x_b - x_a = -(rx, ry). */
PAIR_INLINE void FN(law_correction)(sums_t *s, vd rx, vd ry, vd gx, vd gy)
{
  s->mxx = FNMADD(rx, gx, s->mxx);
  s->mxy = FNMADD(rx, gy, s->mxy);
  s->myx = FNMADD(ry, gx, s->myx);
  s->myy = FNMADD(ry, gy, s->myy);
}

/* The moments of the quadratic correction (docs/design.md section 2.5): a
 * least-squares fit of v_b - v_a by G d + (1/2) d . H d over the
 * neighbours, d = x_b - x_a = -r, with the weights -m_b F >= 0 of the
 * linear correction (whose moments are rho M above), needs the third and
 * fourth moments of d and the velocity differences against the quadratic
 * monomials u = rx^2, v = rx ry, w = ry^2 (even in r).  With g = m_b F r
 * and nmf = -m_b F: t = sum g (x) (u, v, w) (xxx xxy xyy, and yyy from
 * gy), f = sum nmf (u u, u v, u w, v w, w w), q = sum nmf (v_b - v_a) (x)
 * (u, v, w). */
PAIR_INLINE void FN(law_quad_moments)(sums_t *s, vd rx, vd ry, vd gx, vd gy, vd nmf, vd dvx, vd dvy)
{
  const vd u = rx * rx, v = rx * ry, w = ry * ry;
  s->t0 = FMADD(gx, u, s->t0);
  s->t1 = FMADD(gx, v, s->t1);
  s->t2 = FMADD(gx, w, s->t2);
  s->t3 = FMADD(gy, w, s->t3);
  const vd nu = nmf * u, nw = nmf * w;
  s->f0 = FMADD(nu, u, s->f0);
  s->f1 = FMADD(nu, v, s->f1);
  s->f2 = FMADD(nu, w, s->f2);
  s->f3 = FMADD(nw, v, s->f3);
  s->f4 = FMADD(nw, w, s->f4);
  const vd ex = nmf * dvx, ey = nmf * dvy;
  s->q0 = FMADD(ex, u, s->q0);
  s->q1 = FMADD(ex, v, s->q1);
  s->q2 = FMADD(ex, w, s->q2);
  s->q3 = FMADD(ey, u, s->q3);
  s->q4 = FMADD(ey, v, s->q4);
  s->q5 = FMADD(ey, w, s->q5);
}

/* ---- pass 2: momentum, viscosity, hourglass, artificial stress ------- */

/* Momentum: a_a = sum_b T_ab . m_b grad_a W_ab, t the pair's tensor T_ab
 * (xx xy yx yy).  The paper's eq. (25): T_ab = sigma_a / rho_a^2 +
 * sigma_b / rho_b^2 (+ ...), symmetric (txy = tyx).  The consistent form
 * (Bonet & Lok 1999, the variational dual of the corrected gradient L_a =
 * sum_b m_b (v_b - v_a) (x) Mh_a^-T grad_a W_ab): the stress power
 * sum_a V_a sigma_a : L_a is -sum_a m_a v_a . a_a for every velocity field
 * when T_ab = S_a + S_b, S = sigma Mh^-T / rho = sigma Mh^-T V / m, so a
 * uniform stress is carried across any section as sigma n exactly
 * wherever the gradient is exact, free surfaces included; without the
 * correction (Mh^-1 = I / rho) it is eq. (25). */
PAIR_INLINE void FN(law_momentum)(vd *ax, vd *ay, vd txx, vd txy, vd tyx, vd tyy, vd gx, vd gy)
{
  *ax = FMADD(txx, gx, FMADD(txy, gy, *ax));
  *ay = FMADD(tyx, gx, FMADD(tyy, gy, *ay));
}

/* The quadratic correction's part of the momentum equation, the dual of
 * its gradient's part L_a += sum_b (-m_b F) (v_b - v_a) (x) A2_a q_ab
 * (q = (rx^2 / 2, rx ry, ry^2 / 2)): a_a += sum_b (-m_b F) (T_a - T_b)
 * q_ab with T = sigma A2 / rho, written with the monomials (u v w) and
 * d = the pair's T_a - T_b scaled by (1/2, 1, 1/2) (lib/mechanics.c). */
PAIR_INLINE void FN(law_quad_momentum)(vd *ax, vd *ay, vd nmf, vd rx, vd ry, vd d0, vd d1, vd d2,
                                       vd d3, vd d4, vd d5)
{
  const vd u = rx * rx, v = rx * ry, w = ry * ry;
  *ax = FMADD(nmf, FMADD(d0, u, FMADD(d1, v, d2 * w)), *ax);
  *ay = FMADD(nmf, FMADD(d3, u, FMADD(d4, v, d5 * w)), *ay);
}

/* f_ab^n = (W_ab / W(dx))^n of the artificial stress, lane by lane. */
PAIR_INLINE vd FN(law_art_fn)(vd w, double inv_wdx, double n)
{
  vd fn = w;
  for (int i = 0; i < LW; i++)
    LANE(fn, i) = pow(LANE(w, i) * inv_wdx, n);
  return fn;
}

/* Artificial stress (Gray, Monaghan & Swift 2001, eq. 23-26): the pair's
 * tensor gains (R_a + R_b) f_ab^n, in both off-diagonal places when they
 * differ (the consistent form, `full`). */
PAIR_INLINE void FN(law_art_stress)(vd *txx, vd *tyy, vd *txy, vd *tyx, int full, vd ra0, vd ra1,
                                    vd ra2, vd rb0, vd rb1, vd rb2, vd fn)
{
  const vd rxy = (ra2 + rb2) * fn;
  *txx += (ra0 + rb0) * fn;
  *tyy += (ra1 + rb1) * fn;
  *tyx = full ? *tyx + rxy : *txy + rxy;
  *txy += rxy;
}

/* Whether the viscosity acts (the pair approaches: u = v_ab . x_ab < 0)
 * and its denominator r^2 + eps h^2, else 1 (a receding pair adds an
 * exact zero: a select, not a branch, for the coin toss it is). */
PAIR_INLINE vm FN(law_approach)(vd u, vd r2, vd eps_h2, vd *den)
{
  const vm ap = u < SPLAT(0.0);
  *den = SEL(ap, r2 + eps_h2, SPLAT(1.0));
  return ap;
}

/* Whether the hourglass damping acts and its denominator (as
 * law_approach): where e_ab . x_ab < 0, and with `dissipative` only where
 * the pair also approaches (v_ab . x_ab < 0).  Its pair force is -m_a m_b
 * Pi_h grad_a W_ab with Pi_h > 0, its power -m_a m_b Pi_h F_ab (v_ab .
 * x_ab) (F_ab <= 0): <= 0, pair by pair, only when v_ab . x_ab <= 0; the
 * paper formulation keeps the first condition alone. */
PAIR_INLINE vm FN(law_hourglass_gate)(vd edotr, vd vdotr, vd r2, vd hth2, int dissipative, vd *den)
{
  vm ap = edotr < SPLAT(0.0);
  if (dissipative)
    ap = ap & (vdotr < SPLAT(0.0));
  *den = SEL(ap, r2 + hth2, SPLAT(1.0));
  return ap;
}

/* The hourglass damping acts on e_ab = v_ab - (L_a + L_b)/2 x_ab, the part
 * of the relative velocity that the velocity gradient does not explain;
 * e_ab . x_ab = v_ab . x_ab - x_ab . (L_a + L_b) x_ab / 2 needs only the
 * symmetric parts, hs = hd_a + hd_b. */
PAIR_INLINE vd FN(law_hourglass_edotr)(vd vr, vd rx, vd ry, vd hs0, vd hs1, vd hs2)
{
  return vr - FMADD(hs0, rx * rx, FMADD(hs1, rx * ry, hs2 * (ry * ry)));
}

/* Monaghan's viscosity Pi_ab (Monaghan 1992, eq. 4.2; the paper's eq.
 * (29)-(32) lack the sign and the switch): mu = h v_ab.x_ab / (r^2 +
 * theta h^2), Pi = (-zeta c_ab mu / 2 + eta mu^2) / rho_ab where the pair
 * approaches.  The three quotients come from the pair's one division
 * qd = 1 / (rho_ab dv dh): irab = 1 / rho_ab, qd rho_ab dh = 1 / dv;
 * mzc = -zeta c_ab / 2. */
PAIR_INLINE vd FN(law_visc_pi)(vd vdotr, vd qd, vd rab, vd dh, vd irab, vd h, vd eta, vd mzc, vm ap)
{
  const vd mu = h * vdotr * (qd * rab * dh);
  return AND(FMADD(eta * mu, mu, mzc * mu) * irab, ap);
}

/* The hourglass damping's Pi_ab: the linear part of the viscosity with
 * theta = 0.01 on e_ab (after Ganzenmueller 2015, CMAME 286), mhgc =
 * -hourglass c_ab / 2; qd rho_ab dv = 1 / dh. */
PAIR_INLINE vd FN(law_hourglass_pi)(vd edotr, vd qd, vd rab, vd dv, vd irab, vd h, vd mhgc, vm ap)
{
  const vd mu = h * edotr * (qd * rab * dv);
  return AND((mhgc * mu) * irab, ap);
}

/* The viscous acceleration: a_visc,a = -sum_b m_b Pi_ab grad_a W_ab. */
PAIR_INLINE void FN(law_visc_acc)(vd *vx, vd *vy, vd pi, vd gx, vd gy)
{
  *vx = FNMADD(pi, gx, *vx);
  *vy = FNMADD(pi, gy, *vy);
}
