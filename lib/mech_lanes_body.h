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
 * operations in the same order, no contraction: -std=c99 implies
 * -ffp-contract=off), so each lane produces the scalar bits.
 */

#define SEL(m, a, b) ((vd)(((vl)(a) & (m)) | ((vl)(b) & ~(m))))
#define AND(a, m) ((vd)((vl)(a) & (m)))
#define SPLAT(x) ((vd){0} + (x))

static void FN(grad)(const sphsoil_sim *restrict s, size_t a0, int correct, int summation,
                     double w0, grad_out *restrict o, size_t *restrict cnt)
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
  vd lxx = zero, lxy = zero, lyx = zero, lyy = zero, dr = zero;
  vd mxx = zero, mxy = zero, myx = zero, myy = zero;
  for (size_t q = 0; q < glen; q++) {
    const vl qv = (vl){0} + (long long)q;
    const vl act = qv < lenv;      /* lanes whose row has an entry q ... */
    const vl b = LOAD_J(gj + q * LW); /* ... the others are padded with b = a: r = 0 */
    const vl b2 = b + b;
    const vd xb = GATHER(pos, b2), yb = GATHER(pos + 1, b2);
    const vd vxb = GATHER(vel, b2), vyb = GATHER(vel + 1, b2), mb = GATHER(mass, b);
    const vd rx = xa - xb, ry = ya - yb;
    const vd r2 = rx * rx + ry * ry;
    const vl in = (r2 < s2v) & act;
    const vd r = VSQRT(r2);
    /* kernel_wf_select, cubic spline */
    const vd qh = r * ih;
    const vd w1 = alpha * (one - SPLAT(1.5) * qh * qh + SPLAT(0.75) * qh * qh * qh);
    const vd f1 = alpha * (SPLAT(-3.0) + SPLAT(2.25) * qh) * ih * ih;
    const vd t = SPLAT(2.0) - qh;
    const vd rsafe = SEL(r > zero, r, one);
    const vd w2 = SPLAT(0.25) * alpha * t * t * t;
    const vd f2 = SPLAT(-0.75) * alpha * t * t * ih / rsafe;
    const vl inner = qh <= one;
    const vd w = AND(SEL(inner, w1, w2), in);
    const vd f = AND(SEL(inner, f1, f2), in);
    cv -= in; /* in is -1 where the pair interacts */
    if (summation) /* rho = sum m W, else the continuity rate (only one is used) */
      rs += mb * w;
    const vd mf = mb * f;
    STORE_D(gf + q * LW, mf); /* m_b F for the forces; 0 in the padding */
    const vd gx = mf * rx, gy = mf * ry; /* m_b grad_a W_ab */
    const vd dvx = vxb - vxa, dvy = vyb - vya;
    lxx += dvx * gx;
    lxy += dvx * gy;
    lyx += dvy * gx;
    lyy += dvy * gy;
    if (!summation)
      dr -= dvx * gx + dvy * gy;
    if (correct) {
      mxx -= rx * gx;
      mxy -= rx * gy;
      myx -= ry * gx;
      myy -= ry * gy;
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

static void FN(forces)(sphsoil_sim *restrict s, size_t a0, double *restrict visc_power)
{
  particles *restrict p = &s->p;
  const nbr_list *restrict nb = &s->nbr;
  const double h = s->k.h;
  const double zeta = s->cfg->visc_zeta, eta = s->cfg->visc_eta;
  const int visc = zeta > 0.0 || eta > 0.0;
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
  const double *restrict Lg = p->L;
  vd xa, ya, vxa, vya, axx, ayy, axy, csa, rhoa, la0, la1, la2, la3;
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
    la0[i] = Lg[4 * a];
    la1[i] = Lg[4 * a + 1];
    la2[i] = Lg[4 * a + 2];
    la3[i] = Lg[4 * a + 3];
  }
  vd ax = zero, ay = zero, vx = zero, vy = zero;
  for (size_t q = 0; q < glen; q++) {
    const vl b = LOAD_J(gj + q * LW);  /* the padding: b = a ... */
    const vd mf = LOAD_D(gf + q * LW); /* ... and m_b F = 0 */
    const vl b2 = b + b, b3 = b2 + b;
    const vd xb = GATHER(pos, b2), yb = GATHER(pos + 1, b2);
    const vd rx = xa - xb, ry = ya - yb;
    const vd txx = axx + GATHER(sr, b3);
    const vd tyy = ayy + GATHER(sr + 1, b3);
    const vd txy = axy + GATHER(sr + 2, b3);
    const vd gx = mf * rx, gy = mf * ry;
    ax += txx * gx + txy * gy;
    ay += txy * gx + tyy * gy;
    if (visc || hg > 0.0) { /* as force_row in mechanics.c */
      const vd vxab = vxa - GATHER(vel, b2), vyab = vya - GATHER(vel + 1, b2);
      const vd r2 = rx * rx + ry * ry;
      const vd rab = half * (rhoa + GATHER(rho, b)), cab = csa + GATHER(cs, b);
      vd vdotr = zero, edotr = zero, dv = one, dh = one;
      vl apv = (vl){0}, aph = (vl){0};
      if (visc) {
        vdotr = vxab * rx + vyab * ry;
        apv = vdotr < zero;
        dv = SEL(apv, r2 + th2, one);
      }
      if (hg > 0.0) {
        const vl b4 = b2 + b2;
        const vd ex = vxab - half * ((la0 + GATHER(Lg, b4)) * rx + (la1 + GATHER(Lg + 1, b4)) * ry);
        const vd ey =
            vyab - half * ((la2 + GATHER(Lg + 2, b4)) * rx + (la3 + GATHER(Lg + 3, b4)) * ry);
        edotr = ex * rx + ey * ry;
        aph = edotr < zero;
        dh = SEL(aph, r2 + hth2, one);
      }
      const vd qd = one / (rab * dv * dh);
      const vd irab = qd * dv * dh;
      vd pi = zero;
      if (visc) {
        const vd mu = hv * vdotr * (qd * rab * dh);
        pi = AND((mz * cab * mu + etav * mu * mu) * irab, apv);
      }
      if (hg > 0.0) {
        const vd mu = hv * edotr * (qd * rab * dv);
        pi += AND((mhg * cab * mu) * irab, aph);
      }
      vx -= pi * gx;
      vy -= pi * gy;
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
#undef VSQRT
#undef FN
