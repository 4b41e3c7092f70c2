/*
 * mech_lanes_body.h -- the body of lib/mech_lanes.c for one lane width;
 * included once per width with LW (lanes), vd / vl (vector types of LW
 * doubles and LW int64: indices and masks), GATHER(base, idx) (doubles at
 * base[idx]), LOAD_J(p) (LW uint32 at p, widened), LOAD_D(p) / STORE_D(p,
 * v) (LW doubles at p), VSQRT(x) and FN(name) defined; it undefines them
 * at its end.  Not a header to include
 * anywhere else.
 *
 * Every expression is written exactly as in lib/mechanics.c (same
 * operations in the same order, the fused multiply-adds FMADD / FNMADD
 * where the scalar rows call fma, no other contraction: -std=c99 implies
 * -ffp-contract=off), so each lane produces the scalar bits.
 */

#define SEL(m, a, b) ((vd)(((vl)(a) & (m)) | ((vl)(b) & ~(m))))
#define AND(a, m) ((vd)((vl)(a) & (m)))
#define SPLAT(x) ((vd){0} + (x))

/*
 * Entry q of a lane group's rows as the gradient sweep needs it: the
 * neighbour's velocity and mass, the separation, its square and length.
 * The sweeps fetch entry q + 1 before they sum entry q (software
 * pipelining): the gathers and the square root, the long-latency part,
 * then overlap the kernel and the sums of the entry before.  Measured on
 * compression case 2, one thread, AVX-512: gradient 125 -> 74 ns per
 * particle-step, forces 109 -> 102; the same operations on the same
 * operands, so the same bits.
 */
typedef struct {
  vd rx, ry, vxb, vyb, mb, r2, r;
} FN(grad_entry);

static inline __attribute__((always_inline)) FN(grad_entry)
    FN(grad_fetch)(const double *restrict pos, const double *restrict vel,
                   const double *restrict mass, const uint32_t *restrict jq, vd xa, vd ya)
{
  FN(grad_entry) e;
  const vl b = LOAD_J(jq); /* rows shorter than the group's are padded with b = a: r = 0 */
  const vl b2 = b + b;
  e.rx = xa - GATHER(pos, b2);
  e.ry = ya - GATHER(pos + 1, b2);
  e.vxb = GATHER(vel, b2);
  e.vyb = GATHER(vel + 1, b2);
  e.mb = GATHER(mass, b);
  e.r2 = FMADD(e.rx, e.rx, e.ry * e.ry);
  e.r = VSQRT(e.r2);
  return e;
}

/* The gradient sweep of lane group a0 .. a0 + LW - 1; inlined into
 * FN(grad) once per combination of the flags, so that each copy has its
 * tests folded away and its registers for the terms it keeps. */
static inline __attribute__((always_inline)) void FN(grad_k)(const sphsoil_sim *restrict s,
                                                             size_t a0, int correct, int summation,
                                                             double w0, grad_out *restrict o,
                                                             size_t *restrict cnt)
{
  const particles *restrict p = &s->p;
  const nbr_list *restrict nb = &s->nbr;
  const kernel *restrict k = &s->k;
  const double *restrict pos = p->pos, *restrict vel = p->vel, *restrict mass = p->mass;
  const uint64_t go = nb->goff[a0 / LW]; /* the group's lane-major rows (neighbours.h) */
  const size_t glen = (size_t)(nb->goff[a0 / LW + 1] - go) / LW;
  const uint32_t *restrict gj = nb->gj + go;
  double *restrict gf = nb->gf + go;
  const vd s2v = SPLAT(nb->support * nb->support);
  const vd alpha = SPLAT(k->alpha), ih = SPLAT(k->inv_h), one = SPLAT(1.0), zero = SPLAT(0.0);
  vd xa, ya, vxa, vya, rs;
  vl lenv, cv = {0};
  for (int i = 0; i < LW; i++) {
    const size_t a = a0 + (size_t)i;
    lenv[i] = (long long)(nb->start[a + 1] - nb->start[a]);
    xa[i] = pos[2 * a];
    ya[i] = pos[2 * a + 1];
    vxa[i] = vel[2 * a];
    vya[i] = vel[2 * a + 1];
    rs[i] = mass[a] * w0; /* self first, then the row */
  }
  const vd cw1 = SPLAT(k->cw1), cw2 = SPLAT(k->cw2), cw3 = SPLAT(k->cw3);
  const vd cf1 = SPLAT(k->cf1), cf2 = SPLAT(k->cf2), cf3 = SPLAT(k->cf3);
  vd lxx = zero, lxy = zero, lyx = zero, lyy = zero, dr = zero;
  vd mxx = zero, mxy = zero, myx = zero, myy = zero;
  /* software pipelined: entry q + 1 is fetched before entry q is summed
   * (see FN(grad_fetch)) */
  FN(grad_entry) nx = {zero, zero, zero, zero, zero, zero, zero};
  if (glen > 0)
    nx = FN(grad_fetch)(pos, vel, mass, gj, xa, ya);
  for (size_t q = 0; q < glen; q++) {
    const vl qv = (vl){0} + (long long)q;
    const vl act = qv < lenv; /* lanes whose row has an entry q */
    const vd rx = nx.rx, ry = nx.ry, vxb = nx.vxb, vyb = nx.vyb, mb = nx.mb, r2 = nx.r2;
    const vd r = nx.r;
    if (q + 1 < glen)
      nx = FN(grad_fetch)(pos, vel, mass, gj + (q + 1) * LW, xa, ya);
    const vl in = (r2 < s2v) & act;
    /* kernel_wf_select, cubic spline */
    const vd qh = r * ih;
    const vd w1 = FMADD(qh * qh, FMADD(cw2, qh, cw1), alpha);
    const vd f1 = FMADD(cf2, qh, cf1);
    const vd t = SPLAT(2.0) - qh, t2 = t * t;
    const vd rsafe = SEL(r > zero, r, one);
    const vd w2 = cw3 * t2 * t;
    const vd f2 = cf3 * t2 / rsafe;
    const vl inner = qh <= one;
    const vd w = AND(SEL(inner, w1, w2), in);
    const vd f = AND(SEL(inner, f1, f2), in);
    cv -= in;      /* in is -1 where the pair interacts */
    if (summation) /* rho = sum m W, else the continuity rate (only one is used) */
      rs = FMADD(mb, w, rs);
    const vd mf = mb * f;
    STORE_D(gf + q * LW, mf);            /* m_b F for the forces; 0 in the padding */
    const vd gx = mf * rx, gy = mf * ry; /* m_b grad_a W_ab */
    const vd dvx = vxb - vxa, dvy = vyb - vya;
    lxx = FMADD(dvx, gx, lxx);
    lxy = FMADD(dvx, gy, lxy);
    lyx = FMADD(dvy, gx, lyx);
    lyy = FMADD(dvy, gy, lyy);
    if (!summation)
      dr -= dvx * gx + dvy * gy;
    if (correct) {
      mxx = FNMADD(rx, gx, mxx);
      mxy = FNMADD(rx, gy, mxy);
      myx = FNMADD(ry, gx, myx);
      myy = FNMADD(ry, gy, myy);
    }
  }
  for (int i = 0; i < LW; i++) {
    cnt[i] = (size_t)cv[i];
    o[i].rs = rs[i];
    o[i].lxx = lxx[i];
    o[i].lxy = lxy[i];
    o[i].lyx = lyx[i];
    o[i].lyy = lyy[i];
    o[i].dr = dr[i];
    o[i].mxx = mxx[i];
    o[i].mxy = mxy[i];
    o[i].myx = myx[i];
    o[i].myy = myy[i];
  }
}

static void FN(grad)(const sphsoil_sim *restrict s, size_t a0, int correct, int summation,
                     double w0, grad_out *restrict o, size_t *restrict cnt)
{
  if (correct && summation)
    FN(grad_k)(s, a0, 1, 1, w0, o, cnt);
  else if (correct)
    FN(grad_k)(s, a0, 1, 0, w0, o, cnt);
  else if (summation)
    FN(grad_k)(s, a0, 0, 1, w0, o, cnt);
  else
    FN(grad_k)(s, a0, 0, 0, w0, o, cnt);
}

/* The momentum sweep of lane group a0 .. a0 + LW - 1, inlined into
 * FN(forces) with constant flags for the usual cases (viscosity on,
 * hourglass damping on, one wave speed or not): the same operations, and
 * in the copy for the compression cases 8 % fewer nanoseconds (alternating
 * runs of compression case 2, one thread: forces 92.5 -> 85.2 ns per
 * particle-step), the tests and the unused terms folded away. */
static inline __attribute__((always_inline)) void FN(forces_k)(sphsoil_sim *restrict s, size_t a0,
                                                               double *restrict visc_power,
                                                               int visc, int hgon, int csu)
{
  particles *restrict p = &s->p;
  const nbr_list *restrict nb = &s->nbr;
  const double h = s->k.h;
  const double zeta = s->cfg->visc_zeta, eta = s->cfg->visc_eta;
  const double *restrict pos = p->pos, *restrict vel = p->vel, *restrict mass = p->mass;
  const double *restrict rho = p->rho, *restrict cs = p->cs, *restrict sr = p->sr;
  const uint64_t go = nb->goff[a0 / LW];
  const size_t glen = (size_t)(nb->goff[a0 / LW + 1] - go) / LW;
  const uint32_t *restrict gj = nb->gj + go;
  const double *restrict gf = nb->gf + go;
  const vd zero = SPLAT(0.0), one = SPLAT(1.0), half = SPLAT(0.5);
  const vd th2 = SPLAT(s->cfg->visc_theta * h * h), hv = SPLAT(h), etav = SPLAT(eta);
  const vd mz = SPLAT(-zeta * 0.5); /* the first product of -zeta * 0.5 * (...) */
  const double hg = s->cfg->hourglass;
  const vd mhg = SPLAT(-hg * 0.5), hth2 = SPLAT(0.01 * h * h);
  const double *restrict hdg = p->hd;
  vd xa, ya, vxa, vya, axx, ayy, axy, csa, rhoa, ha0, ha1, ha2;
  for (int i = 0; i < LW; i++) {
    const size_t a = a0 + (size_t)i;
    xa[i] = pos[2 * a];
    ya[i] = pos[2 * a + 1];
    vxa[i] = vel[2 * a];
    vya[i] = vel[2 * a + 1];
    axx[i] = sr[3 * a];
    ayy[i] = sr[3 * a + 1];
    axy[i] = sr[3 * a + 2];
    csa[i] = cs[a];
    rhoa[i] = rho[a];
    ha0[i] = hdg[3 * a];
    ha1[i] = hdg[3 * a + 1];
    ha2[i] = hdg[3 * a + 2];
  }
  vd ax = zero, ay = zero, vx = zero, vy = zero;
  const int vh = visc || hgon;
  /* with one wave speed the products of the constants and c_a + c_b hoist */
  const vd mzc = mz * (csa + csa), mhgc = mhg * (csa + csa);
  vd nmf = zero, nrx = zero, nry = zero, nsxx = zero, nsyy = zero, nsxy = zero;
  vd nrab = zero, ncab = zero, nvdotr = zero, nedotr = zero, ndv = one, ndh = one, nqd = zero;
  vl napv = (vl){0}, naph = (vl){0};
#define FORCE_FETCH(Q)                                                                             \
  do {                                                                                             \
    const vl b_ = LOAD_J(gj + (Q)*LW); /* the padding: b = a ... */                                \
    nmf = LOAD_D(gf + (Q)*LW);         /* ... and m_b F = 0 */                                     \
    const vl b2_ = b_ + b_, b3_ = b2_ + b_;                                                        \
    const vd rx_ = xa - GATHER(pos, b2_), ry_ = ya - GATHER(pos + 1, b2_);                         \
    nrx = rx_;                                                                                     \
    nry = ry_;                                                                                     \
    nsxx = GATHER(sr, b3_);                                                                        \
    nsyy = GATHER(sr + 1, b3_);                                                                    \
    nsxy = GATHER(sr + 2, b3_);                                                                    \
    if (vh) { /* as force_row in mechanics.c */                                                    \
      const vd vxab_ = vxa - GATHER(vel, b2_), vyab_ = vya - GATHER(vel + 1, b2_);                 \
      const vd r2_ = FMADD(rx_, rx_, ry_ * ry_);                                                   \
      const vd rab_ = half * (rhoa + GATHER(rho, b_));                                             \
      ncab = csa + (csu ? csa : GATHER(cs, b_)); /* the same sum when c_b = c_a */                 \
      const vd vr_ = FMADD(vxab_, rx_, vyab_ * ry_);                                               \
      vd vdotr_ = zero, edotr_ = zero, dv_ = one, dh_ = one;                                       \
      vl apv_ = (vl){0}, aph_ = (vl){0};                                                           \
      if (visc) {                                                                                  \
        vdotr_ = vr_;                                                                              \
        apv_ = vdotr_ < zero;                                                                      \
        dv_ = SEL(apv_, r2_ + th2, one);                                                           \
      }                                                                                            \
      if (hgon) {                                                                                  \
        edotr_ = vr_ - FMADD(ha0 + GATHER(hdg, b3_), rx_ * rx_,                                    \
                             FMADD(ha1 + GATHER(hdg + 1, b3_), rx_ * ry_,                          \
                                   (ha2 + GATHER(hdg + 2, b3_)) * (ry_ * ry_)));                   \
        aph_ = edotr_ < zero;                                                                      \
        dh_ = SEL(aph_, r2_ + hth2, one);                                                          \
      }                                                                                            \
      nrab = rab_;                                                                                 \
      nvdotr = vdotr_;                                                                             \
      nedotr = edotr_;                                                                             \
      ndv = dv_;                                                                                   \
      ndh = dh_;                                                                                   \
      napv = apv_;                                                                                 \
      naph = aph_;                                                                                 \
      nqd = one / (rab_ * dv_ * dh_);                                                              \
    }                                                                                              \
  } while (0)
  if (glen > 0)
    FORCE_FETCH(0);
  for (size_t q = 0; q < glen; q++) {
    const vd mf = nmf, rx = nrx, ry = nry, sxx = nsxx, syy = nsyy, sxy = nsxy;
    const vd rab = nrab, cab = ncab, vdotr = nvdotr, edotr = nedotr, dv = ndv, dh = ndh;
    const vd qd = nqd;
    const vl apv = napv, aph = naph;
    if (q + 1 < glen)
      FORCE_FETCH(q + 1);
    const vd txx = axx + sxx;
    const vd tyy = ayy + syy;
    const vd txy = axy + sxy;
    const vd gx = mf * rx, gy = mf * ry;
    ax = FMADD(txx, gx, FMADD(txy, gy, ax));
    ay = FMADD(txy, gx, FMADD(tyy, gy, ay));
    if (vh) {
      const vd irab = qd * dv * dh;
      vd pi = zero;
      if (visc) {
        const vd mu = hv * vdotr * (qd * rab * dh);
        pi = AND(FMADD(etav * mu, mu, (csu ? mzc : mz * cab) * mu) * irab, apv);
      }
      if (hgon) {
        const vd mu = hv * edotr * (qd * rab * dv);
        pi += AND(((csu ? mhgc : mhg * cab) * mu) * irab, aph);
      }
      vx = FNMADD(pi, gx, vx);
      vy = FNMADD(pi, gy, vy);
    }
  }
  for (int i = 0; i < LW; i++) {
    const size_t a = a0 + (size_t)i;
    p->acc_int[2 * a] = ax[i] + vx[i];
    p->acc_int[2 * a + 1] = ay[i] + vy[i];
    if (visc_power)
      visc_power[a] = mass[a] * (vxa[i] * vx[i] + vya[i] * vy[i]);
  }
}

static void FN(forces)(sphsoil_sim *restrict s, size_t a0, double *restrict visc_power)
{
  const int visc = s->cfg->visc_zeta > 0.0 || s->cfg->visc_eta > 0.0;
  const int hgon = s->cfg->hourglass > 0.0, csu = s->cs_uniform;
  if (visc && hgon && csu)
    FN(forces_k)(s, a0, visc_power, 1, 1, 1);
  else if (visc && hgon)
    FN(forces_k)(s, a0, visc_power, 1, 1, 0);
  else
    FN(forces_k)(s, a0, visc_power, visc, hgon, csu);
}

#undef FORCE_FETCH
#undef SEL
#undef AND
#undef SPLAT
/* and the caller's definitions, ready for the next width */
#undef LW
#undef vd
#undef vl
#undef GATHER
#undef LOAD_J
#undef LOAD_D
#undef STORE_D
#undef FMADD
#undef FNMADD
#undef VSQRT
#undef FN
