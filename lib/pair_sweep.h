/*
 * pair_sweep.h -- the two SPH pair passes as sweeps over the rows of LW
 * particles at once, one particle per lane, built from the laws of
 * lib/pair_laws.h.  A template: an instance defines the lane operations
 * (lib/pair_laws.h lists them) and FN(name), includes this file, and gets
 * FN(grad) and FN(forces), the two sweeps of its row of the variant table
 * (pair_variant, lib/pair_pass.h); the lane operations are undefined at
 * the end, ready for the next instance.
 * Instances: one lane in portable C (lib/pairs.c: the scalar rows and
 * the last, partial lane group), 4 lanes with AVX2 + FMA and 8 with
 * AVX-512 (lib/pair_simd.c).  A further variant (other loads, another
 * width) is one more instance.
 *
 * Each lane walks its own particle's row in row order with the same IEEE
 * operations, so every instance gives every particle the same bits; only
 * the particles are processed side by side (lanes over neighbours would
 * need horizontal sums, a different summation order).
 *
 * The sweeps are branch-free over the entries of a row: kernel values are
 * formed for every entry and set to zero outside the support, where they
 * add exact zeros (x + 0 = x for the nonzero partial sums, and a sum that
 * starts at +0 never becomes -0), so the sums are bitwise those over the
 * interacting pairs alone.  Each sweep fetches entry q + 1 before it sums
 * entry q (software pipelining): the gathers, the square root and the
 * division, the long-latency part, then overlap the sums of the entry
 * before.  The sweeps are inlined once per combination of their flags for
 * the common cases (the tests folded away, registers for the terms they
 * keep) and once with the flags as variables for the rest.
 */

#include "pair_laws.h"

/* What the instance's two entries (FN(grad), FN(forces)) carry besides
 * static, e.g. target clones. */
#ifndef PAIR_ENTRY
#define PAIR_ENTRY
#endif

/* GATHER2(base, idx, k, o0, o1): components k and k + 1 of the records at
 * idx, o0 = GATHER(base, idx, k) and o1 = GATHER(base, idx, k + 1).  An
 * instance may define it to load each record's pair at once and transpose
 * (lib/pair_simd.c, avx2t); the values are the same loads. */
#ifndef GATHER2
#define GATHER2(base, idx, k, o0, o1)                                                              \
  ((o0) = GATHER(base, idx, k), (o1) = GATHER(base, idx, (k) + 1))
#endif

#define grad_entry_t FN(grad_entry)
#define force_entry_t FN(force_entry)
#define force_a_t FN(force_a)
#define force_c_t FN(force_c)

/* ---- pass 1 ----------------------------------------------------------- */

/* Entry q of the rows as pass 1 needs it. */
typedef struct {
  vd rx, ry, vxb, vyb, mb, r2, r;
} grad_entry_t;

PAIR_INLINE grad_entry_t FN(grad_fetch)(const double *restrict pos, const double *restrict vel,
                                        const double *restrict mass, const uint32_t *restrict jq,
                                        vd xa, vd ya, int periodic, vd plen, vd phalf)
{
  grad_entry_t e;
  const vi b = LOAD_J(jq); /* the padding of a short row: b = a, r = 0 */
  const vi b2 = b + b;
  vd xb, yb;
  GATHER2(pos, b2, 0, xb, yb);
  e.rx = FN(law_dx)(xa, xb, periodic, plen, phalf);
  e.ry = ya - yb;
  GATHER2(vel, b2, 0, e.vxb, e.vyb);
  e.mb = GATHER(mass, b, 0);
  e.r2 = FN(law_r2)(e.rx, e.ry);
  e.r = VSQRT(e.r2);
  return e;
}

/* Pass 1 over the rows rw: the kernel values of every entry (m_b F into
 * rw->f, W into rw->w when kept), the row sums into o[i] and the
 * interacting pairs into cnt[i]. */
PAIR_INLINE void FN(grad_sweep)(const pair_in *restrict in, const pair_rows *restrict rw,
                                int periodic, int cubic, int correct, int summation, int keep_w,
                                int quad, pair_sums *restrict o, size_t *restrict cnt)
{
  const double *restrict pos = in->pos, *restrict vel = in->vel, *restrict mass = in->mass;
  const size_t a0 = rw->a0, glen = rw->len;
  const size_t fs = LW > 1 ? (size_t)LW : rw->fs;
  const uint32_t *restrict gj = rw->j;
  double *restrict gf = rw->f, *restrict gw = rw->w;
  const kcoef_t kc = FN(kcoef_of)(in->k);
  const vd s2v = SPLAT(in->num.support2), zero = SPLAT(0.0);
  const double plen_s = in->per.xmax - in->per.xmin;
  const vd plen = SPLAT(plen_s), phalf = SPLAT(0.5 * plen_s);
  /* the lanes' own values, in one loop over the lanes (which the
   * compiler turns into whole-vector loads and shuffles) */
  vd xa = zero, ya = zero, vxa = zero, vya = zero, rs0 = zero;
  vi lenv = {0}, cv = {0};
  for (int i = 0; i < LW; i++) {
    const size_t a = a0 + (size_t)i;
    LANE(lenv, i) = (long long)(rw->start[a + 1] - rw->start[a]);
    LANE(xa, i) = pos[2 * a];
    LANE(ya, i) = pos[2 * a + 1];
    LANE(vxa, i) = vel[2 * a];
    LANE(vya, i) = vel[2 * a + 1];
    LANE(rs0, i) = mass[a] * in->num.w0; /* self first, then the row */
  }
  sums_t s;
  s.rs = rs0;
  s.lxx = s.lxy = s.lyx = s.lyy = s.dr = zero;
  s.mxx = s.mxy = s.myx = s.myy = zero;
  s.t0 = s.t1 = s.t2 = s.t3 = s.f0 = s.f1 = s.f2 = s.f3 = s.f4 = zero;
  s.q0 = s.q1 = s.q2 = s.q3 = s.q4 = s.q5 = zero;
  grad_entry_t nx = {zero, zero, zero, zero, zero, zero, zero};
  if (glen > 0)
    nx = FN(grad_fetch)(pos, vel, mass, gj, xa, ya, periodic, plen, phalf);
  for (size_t q = 0; q < glen; q++) {
    const grad_entry_t e = nx;
    if (q + 1 < glen)
      nx = FN(grad_fetch)(pos, vel, mass, gj + (q + 1) * LW, xa, ya, periodic, plen, phalf);
    const vm act = ACTIVE(q, lenv); /* the lanes whose row has an entry q */
    const vm in_s = (e.r2 < s2v) & act;
    vd w, f;
    FN(law_kernel)(&kc, cubic, e.r, &w, &f);
    w = AND(w, in_s);
    f = AND(f, in_s);
    COUNT(cv, in_s);
    if (summation) /* rho = sum m W, else the continuity rate (only one is used) */
      s.rs = FN(law_density)(s.rs, e.mb, w);
    const vd mf = e.mb * f;
    STORE_D(gf + q * fs, mf); /* m_b F for pass 2; 0 in the padding */
    if (keep_w)
      STORE_D(gw + q * fs, w);
    const vd gx = mf * e.rx, gy = mf * e.ry; /* m_b grad_a W_ab */
    const vd dvx = e.vxb - vxa, dvy = e.vyb - vya;
    FN(law_gradient)(&s, dvx, dvy, gx, gy);
    if (!summation)
      s.dr = FN(law_continuity)(s.dr, dvx, dvy, gx, gy);
    if (correct)
      FN(law_correction)(&s, e.rx, e.ry, gx, gy);
    if (quad)
      FN(law_quad_moments)(&s, e.rx, e.ry, gx, gy, zero - mf, dvx, dvy);
  }
  /* out of the struct before lanes are taken one by one (a struct with a
   * lane taken by index would stay in memory through the sweep) */
  const vd rs = s.rs, lxx = s.lxx, lxy = s.lxy, lyx = s.lyx, lyy = s.lyy, dr = s.dr;
  const vd mxx = s.mxx, mxy = s.mxy, myx = s.myx, myy = s.myy;
  for (int i = 0; i < LW; i++) {
    cnt[i] = (size_t)LANE(cv, i);
    o[i].rs = LANE(rs, i);
    o[i].lxx = LANE(lxx, i);
    o[i].lxy = LANE(lxy, i);
    o[i].lyx = LANE(lyx, i);
    o[i].lyy = LANE(lyy, i);
    o[i].dr = LANE(dr, i);
    o[i].mxx = LANE(mxx, i);
    o[i].mxy = LANE(mxy, i);
    o[i].myx = LANE(myx, i);
    o[i].myy = LANE(myy, i);
  }
  if (quad) {
    const vd t[4] = {s.t0, s.t1, s.t2, s.t3}, f5[5] = {s.f0, s.f1, s.f2, s.f3, s.f4};
    const vd dq[6] = {s.q0, s.q1, s.q2, s.q3, s.q4, s.q5};
    for (int i = 0; i < LW; i++) {
      for (int k = 0; k < 4; k++)
        o[i].t[k] = LANE(t[k], i);
      for (int k = 0; k < 5; k++)
        o[i].f[k] = LANE(f5[k], i);
      for (int k = 0; k < 6; k++)
        o[i].dq[k] = LANE(dq[k], i);
    }
  }
}

PAIR_ENTRY static void FN(grad)(const pair_in *in, const pair_rows *rw, pair_sums *o, size_t *cnt)
{
  const pair_numerics *nm = &in->num;
  const int keep_w = rw->w != NULL;
  if (!in->per.on && nm->cubic && !keep_w) {
    if (nm->quad && nm->summation)
      FN(grad_sweep)(in, rw, 0, 1, 1, 1, 0, 1, o, cnt);
    else if (nm->quad)
      FN(grad_sweep)(in, rw, 0, 1, 1, 0, 0, 1, o, cnt);
    else if (nm->correct && nm->summation)
      FN(grad_sweep)(in, rw, 0, 1, 1, 1, 0, 0, o, cnt);
    else if (nm->correct)
      FN(grad_sweep)(in, rw, 0, 1, 1, 0, 0, 0, o, cnt);
    else if (nm->summation)
      FN(grad_sweep)(in, rw, 0, 1, 0, 1, 0, 0, o, cnt);
    else
      FN(grad_sweep)(in, rw, 0, 1, 0, 0, 0, 0, o, cnt);
  } else {
    FN(grad_sweep)
    (in, rw, in->per.on, nm->cubic, nm->correct, nm->summation, keep_w, nm->quad, o, cnt);
  }
}

/* ---- pass 2 ----------------------------------------------------------- */

/* Entry q of the rows as pass 2 needs it, up to the pair's division. */
typedef struct {
  vd mf, rx, ry, sxx, sxy, syx, syy; /* m_b F, x_ab, the stress term of b (sr or st) */
  vd w, rb0, rb1, rb2;               /* W_ab and R_b (artificial stress) */
  vd rab, cab, vdotr, edotr, dv, dh; /* viscosity and hourglass terms */
  vd qb0, qb1, qb2, qb3, qb4, qb5;   /* the quadratic correction's term of b (sq) */
  vd qd;                             /* 1 / (rho_ab dv dh) */
  vm apv, aph;                       /* viscosity, hourglass damping act */
} force_entry_t;

/* The per-lane values of particle a that pass 2 holds. */
typedef struct {
  vd xa, ya, vxa, vya, axx, axy, ayx, ayy, csa, rhoa, ha0, ha1, ha2, ra0, ra1, ra2;
  vd qa0, qa1, qa2, qa3, qa4, qa5;
} force_a_t;

/* The pass's constants in every lane. */
typedef struct {
  vd zero, one, half, th2, h, eta, mz, mhg, hth2, plen, phalf;
} force_c_t;

/* An entry with every term off. */
PAIR_INLINE force_entry_t FN(force_none)(const force_c_t *c)
{
  const vm none = {0};
  force_entry_t e;
  e.mf = e.rx = e.ry = e.sxx = e.sxy = e.syx = e.syy = c->zero;
  e.w = e.rb0 = e.rb1 = e.rb2 = c->zero;
  e.rab = e.cab = e.vdotr = e.edotr = e.qd = c->zero;
  e.qb0 = e.qb1 = e.qb2 = e.qb3 = e.qb4 = e.qb5 = c->zero;
  e.dv = e.dh = c->one;
  e.apv = e.aph = none;
  return e;
}

PAIR_INLINE force_entry_t FN(force_fetch)(const double *restrict pos, const double *restrict vel,
                                          const double *restrict sr, const double *restrict st,
                                          const double *restrict rho, const double *restrict cs,
                                          const double *restrict hd, const double *restrict artR,
                                          const double *restrict sq, const uint32_t *restrict jq,
                                          const double *restrict fq, const double *restrict wq,
                                          const force_a_t *pa, const force_c_t *c, int visc,
                                          int hgon, int csu, int periodic, int art, int cons,
                                          int quad)
{
  force_entry_t e = FN(force_none)(c);
  const vi b = LOAD_J(jq); /* the padding: b = a ... */
  e.mf = LOAD_D(fq);       /* ... and m_b F = 0 */
  const vi b2 = b + b, b3 = b2 + b;
  vd xb, yb;
  GATHER2(pos, b2, 0, xb, yb);
  e.rx = FN(law_dx)(pa->xa, xb, periodic, c->plen, c->phalf);
  e.ry = pa->ya - yb;
  if (cons) {
    const vi b4 = b2 + b2;
    GATHER2(st, b4, 0, e.sxx, e.sxy);
    GATHER2(st, b4, 2, e.syx, e.syy);
  } else {
    GATHER2(sr, b3, 0, e.sxx, e.syy);
    e.sxy = GATHER(sr, b3, 2);
    e.syx = e.sxy;
  }
  if (quad) {
    const vi b6 = b3 + b3;
    GATHER2(sq, b6, 0, e.qb0, e.qb1);
    GATHER2(sq, b6, 2, e.qb2, e.qb3);
    GATHER2(sq, b6, 4, e.qb4, e.qb5);
  }
  if (art) {
    e.w = LOAD_D(wq);
    GATHER2(artR, b3, 0, e.rb0, e.rb1);
    e.rb2 = GATHER(artR, b3, 2);
  }
  if (visc || hgon) {
    vd vxb, vyb;
    GATHER2(vel, b2, 0, vxb, vyb);
    const vd vxab = pa->vxa - vxb, vyab = pa->vya - vyb;
    const vd r2 = FN(law_r2)(e.rx, e.ry);
    e.rab = c->half * (pa->rhoa + GATHER(rho, b, 0));
    e.cab = pa->csa + (csu ? pa->csa : GATHER(cs, b, 0)); /* the same sum when c_b = c_a */
    const vd vr = FMADD(vxab, e.rx, vyab * e.ry);         /* v_ab . x_ab */
    if (visc) {
      e.vdotr = vr;
      e.apv = FN(law_approach)(vr, r2, c->th2, &e.dv);
    }
    if (hgon) {
      vd hb0, hb1;
      GATHER2(hd, b3, 0, hb0, hb1);
      const vd hs0 = pa->ha0 + hb0, hs1 = pa->ha1 + hb1, hs2 = pa->ha2 + GATHER(hd, b3, 2);
      e.edotr = FN(law_hourglass_edotr)(vr, e.rx, e.ry, hs0, hs1, hs2);
      e.aph = FN(law_hourglass_gate)(e.edotr, vr, r2, c->hth2, cons, &e.dh);
    }
    e.qd = c->one / (e.rab * e.dv * e.dh);
  }
  return e;
}

/* Pass 2 over the rows rw: acc and visc_power of lanes i. */
PAIR_INLINE void FN(force_sweep)(const pair_in *restrict in, const pair_rows *restrict rw,
                                 const pair_force_out *restrict out, int visc, int hgon, int csu,
                                 int periodic, int art, int cons, int quad)
{
  const pair_numerics *nm = &in->num;
  const size_t a0 = rw->a0, glen = rw->len;
  force_c_t c;
  c.zero = SPLAT(0.0);
  c.one = SPLAT(1.0);
  c.half = SPLAT(0.5);
  c.th2 = SPLAT(nm->visc_th2);
  c.h = SPLAT(nm->h);
  c.eta = SPLAT(nm->eta);
  c.mz = SPLAT(-nm->zeta * 0.5); /* the first product of -zeta * 0.5 * (...) */
  c.mhg = SPLAT(-nm->hourglass * 0.5);
  c.hth2 = SPLAT(0.01 * nm->h * nm->h);
  const double plen_s = in->per.xmax - in->per.xmin;
  c.plen = SPLAT(plen_s);
  c.phalf = SPLAT(0.5 * plen_s);
  /* the lanes' own values, in one loop over the lanes (which the
   * compiler turns into whole-vector loads and shuffles) */
  vd xa = c.zero, ya = c.zero, vxa = c.zero, vya = c.zero, axx = c.zero, ayy = c.zero;
  vd axy = c.zero, ayx = c.zero, csa = c.zero, rhoa = c.zero, ha0 = c.zero, ha1 = c.zero,
     ha2 = c.zero;
  vd ra0 = c.zero, ra1 = c.zero, ra2 = c.zero;
  vd qa[6] = {c.zero, c.zero, c.zero, c.zero, c.zero, c.zero};
  for (int i = 0; i < LW; i++) {
    const size_t a = a0 + (size_t)i;
    LANE(xa, i) = in->pos[2 * a];
    LANE(ya, i) = in->pos[2 * a + 1];
    LANE(vxa, i) = in->vel[2 * a];
    LANE(vya, i) = in->vel[2 * a + 1];
    if (cons) {
      LANE(axx, i) = in->st[4 * a];
      LANE(axy, i) = in->st[4 * a + 1];
      LANE(ayx, i) = in->st[4 * a + 2];
      LANE(ayy, i) = in->st[4 * a + 3];
    } else {
      LANE(axx, i) = in->sr[3 * a];
      LANE(ayy, i) = in->sr[3 * a + 1];
      LANE(axy, i) = in->sr[3 * a + 2];
      LANE(ayx, i) = LANE(axy, i);
    }
    LANE(csa, i) = in->cs[a];
    LANE(rhoa, i) = in->rho[a];
    LANE(ha0, i) = in->hd[3 * a];
    LANE(ha1, i) = in->hd[3 * a + 1];
    LANE(ha2, i) = in->hd[3 * a + 2];
    if (art) {
      LANE(ra0, i) = in->artR[3 * a];
      LANE(ra1, i) = in->artR[3 * a + 1];
      LANE(ra2, i) = in->artR[3 * a + 2];
    }
    if (quad)
      for (int k = 0; k < 6; k++)
        LANE(qa[k], i) = in->sq[6 * a + (size_t)k];
  }
  force_a_t pa;
  pa.xa = xa;
  pa.ya = ya;
  pa.vxa = vxa;
  pa.vya = vya;
  pa.axx = axx;
  pa.ayy = ayy;
  pa.axy = axy;
  pa.ayx = ayx;
  pa.csa = csa;
  pa.rhoa = rhoa;
  pa.ha0 = ha0;
  pa.ha1 = ha1;
  pa.ha2 = ha2;
  pa.ra0 = ra0;
  pa.ra1 = ra1;
  pa.ra2 = ra2;
  pa.qa0 = qa[0];
  pa.qa1 = qa[1];
  pa.qa2 = qa[2];
  pa.qa3 = qa[3];
  pa.qa4 = qa[4];
  pa.qa5 = qa[5];
  vd ax = c.zero, ay = c.zero, vx = c.zero, vy = c.zero;
  const int vh = visc || hgon;
  /* with one wave speed the products of the constants and c_a + c_b hoist */
  const vd mzc = c.mz * (pa.csa + pa.csa), mhgc = c.mhg * (pa.csa + pa.csa);
  const double *restrict pos = in->pos, *restrict vel = in->vel, *restrict sr = in->sr;
  const double *restrict st = in->st;
  const double *restrict rho = in->rho, *restrict cs = in->cs, *restrict hd = in->hd;
  const double *restrict artR = in->artR, *restrict sq = in->sq;
  const uint32_t *restrict gj = rw->j;
  const double *restrict gf = rw->f, *restrict gw = rw->w;
  const size_t fs = LW > 1 ? (size_t)LW : rw->fs;
  force_entry_t nx = FN(force_none)(&c);
  if (glen > 0)
    nx = FN(force_fetch)(pos, vel, sr, st, rho, cs, hd, artR, sq, gj, gf, gw, &pa, &c, visc, hgon,
                         csu, periodic, art, cons, quad);
  for (size_t q = 0; q < glen; q++) {
    const force_entry_t e = nx;
    if (q + 1 < glen)
      nx = FN(force_fetch)(pos, vel, sr, st, rho, cs, hd, artR, sq, gj + (q + 1) * LW,
                           gf + (q + 1) * fs, gw ? gw + (q + 1) * fs : NULL, &pa, &c, visc, hgon,
                           csu, periodic, art, cons, quad);
    vd txx = pa.axx + e.sxx;
    vd tyy = pa.ayy + e.syy;
    vd txy = pa.axy + e.sxy;
    vd tyx = cons ? pa.ayx + e.syx : txy;
    if (art) {
      const vd fn = FN(law_art_fn)(e.w, nm->art_inv_wdx, nm->art_n);
      FN(law_art_stress)
      (&txx, &tyy, &txy, &tyx, cons, pa.ra0, pa.ra1, pa.ra2, e.rb0, e.rb1, e.rb2, fn);
    }
    const vd gx = e.mf * e.rx, gy = e.mf * e.ry; /* m_b grad_a W_ab */
    FN(law_momentum)(&ax, &ay, txx, txy, tyx, tyy, gx, gy);
    if (quad)
      FN(law_quad_momentum)
    (&ax, &ay, c.zero - e.mf, e.rx, e.ry, pa.qa0 - e.qb0, pa.qa1 - e.qb1, pa.qa2 - e.qb2,
     pa.qa3 - e.qb3, pa.qa4 - e.qb4, pa.qa5 - e.qb5);
    if (vh) {
      const vd irab = e.qd * e.dv * e.dh;
      vd pi = c.zero;
      if (visc)
        pi = FN(law_visc_pi)(e.vdotr, e.qd, e.rab, e.dh, irab, c.h, c.eta, csu ? mzc : c.mz * e.cab,
                             e.apv);
      if (hgon)
        pi += FN(law_hourglass_pi)(e.edotr, e.qd, e.rab, e.dv, irab, c.h,
                                   csu ? mhgc : c.mhg * e.cab, e.aph);
      FN(law_visc_acc)(&vx, &vy, pi, gx, gy);
    }
  }
  for (int i = 0; i < LW; i++) {
    const size_t a = a0 + (size_t)i;
    out->acc[2 * a] = LANE(ax, i) + LANE(vx, i);
    out->acc[2 * a + 1] = LANE(ay, i) + LANE(vy, i);
    if (out->visc_power)
      out->visc_power[a] = in->mass[a] * (LANE(vxa, i) * LANE(vx, i) + LANE(vya, i) * LANE(vy, i));
  }
}

PAIR_ENTRY static void FN(forces)(const pair_in *in, const pair_rows *rw, const pair_force_out *out)
{
  const pair_numerics *nm = &in->num;
  const int visc = nm->zeta > 0.0 || nm->eta > 0.0, hgon = nm->hourglass > 0.0;
  const int csu = nm->cs_uniform, periodic = in->per.on, art = nm->art_eps > 0.0;
  const int cons = nm->consistent, quad = nm->quad;
  if (!periodic && !art && visc && hgon && csu && quad)
    FN(force_sweep)(in, rw, out, 1, 1, 1, 0, 0, 1, 1);
  else if (!periodic && !art && visc && hgon && quad)
    FN(force_sweep)(in, rw, out, 1, 1, 0, 0, 0, 1, 1);
  else if (!periodic && !art && visc && hgon && csu && cons)
    FN(force_sweep)(in, rw, out, 1, 1, 1, 0, 0, 1, 0);
  else if (!periodic && !art && visc && hgon && cons)
    FN(force_sweep)(in, rw, out, 1, 1, 0, 0, 0, 1, 0);
  else if (!periodic && !art && visc && hgon && csu)
    FN(force_sweep)(in, rw, out, 1, 1, 1, 0, 0, 0, 0);
  else if (!periodic && !art && visc && hgon)
    FN(force_sweep)(in, rw, out, 1, 1, 0, 0, 0, 0, 0);
  else
    FN(force_sweep)(in, rw, out, visc, hgon, csu, periodic, art, cons, quad);
}

#undef LW
#undef vd
#undef vm
#undef vi
#undef SPLAT
#undef LANE
#undef SEL
#undef AND
#undef COUNT
#undef ACTIVE
#undef GATHER
#undef GATHER2
#undef LOAD_J
#undef LOAD_D
#undef STORE_D
#undef VSQRT
#undef FMADD
#undef FNMADD
#undef PAIR_ENTRY
#undef kcoef_t
#undef sums_t
#undef grad_entry_t
#undef force_entry_t
#undef force_a_t
#undef force_c_t
