/*
 * pair_pass.h -- what the two SPH pair passes read and write (internal):
 * their narrow input, the rows they sweep, the row sums of pass 1, and the
 * table entry of one compiled variant of the sweeps (lib/pair_sweep.h).
 *
 * Pass 1 (gradient) sweeps each particle's neighbour row for the kernel
 * values, the summation density, the velocity gradient, the continuity
 * rate and the correction matrix, and keeps m_b F_ab (and W_ab for the
 * artificial stress) per row entry for pass 2.  Pass 2 (forces) sweeps the
 * same rows for the momentum with viscosity, hourglass damping and
 * artificial stress.  Both are gathers: particle a writes only its own
 * values.
 */
#ifndef SPHSOIL_PAIR_PASS_H
#define SPHSOIL_PAIR_PASS_H

#include <stddef.h>
#include <stdint.h>

#include "kernel.h"
#include "neighbours.h"

/* The constants of the pair laws for one pass (lib/pair_laws.h). */
typedef struct pair_numerics {
  int cubic;             /* cubic spline, else Wendland C2 */
  int summation;         /* density by summation, else the continuity rate */
  int correct;           /* the corrected velocity gradient (Bonet & Lok 1999) */
  double w0;             /* W(0), the self term of the summation density, 1/m^2 */
  double support2;       /* (2h)^2, m^2: entries at or beyond it add exact zeros */
  double h;              /* smoothing length, m */
  double zeta, eta;      /* Monaghan's viscosity coefficients (0, 0: off) */
  double visc_th2;       /* theta h^2 of the viscosity's denominator, m^2 */
  double hourglass;      /* coefficient of the hourglass damping (0: off) */
  double art_eps, art_n; /* artificial stress epsilon (0: off) and exponent n */
  double art_inv_wdx;    /* 1 / W(dx) of the artificial stress, m^2 */
  int cs_uniform;        /* every particle has the wave speed cs[0] */
  int consistent;        /* the consistent formulation: momentum from st (4 components), the
                            hourglass damping only where the pair approaches */
  int quad;              /* the quadratic correction (consistent formulation): the moments of
                            pass 1 to third and fourth order, the sq term of pass 2 */
} pair_numerics;

/* The arrays and constants the passes read (solver order, interleaved
 * per particle as in lib/particles.h). */
typedef struct pair_in {
  size_t n;
  const double *pos;  /* 2n, m */
  const double *vel;  /* 2n, m/s */
  const double *mass; /* n, kg per m */
  const double *rho;  /* n, kg/m^3 (pass 2) */
  const double *cs;   /* n, P-wave speed, m/s (pass 2) */
  const double *sr;   /* 3n, sigma / rho^2 (xx yy xy) (pass 2, paper formulation) */
  const double *st;   /* 4n, sigma Mh^-T / rho (xx xy yx yy) (pass 2, consistent) */
  const double *sq;   /* 6n, the quadratic correction's stress term (pass 2, quad):
                         sigma A2 / rho scaled by (1/2, 1, 1/2) (xu xv xw yu yv yw) */
  const double *hd;   /* 3n, symmetric part of L / 2 (pass 2, hourglass damping) */
  const double *artR; /* 3n, artificial stress R (pass 2; NULL when off) */
  const kernel *k;
  nbr_periodic per;
  pair_numerics num;
} pair_in;

/* What pass 1 writes per particle (and reads: rho with the continuity
 * rate, for 1 / rho_a). */
typedef struct pair_grad_out {
  double *rho;  /* n: the summation density */
  double *L;    /* 4n: velocity gradient (xx xy yx yy), 1/s */
  double *hd;   /* 3n: (Lxx, (Lxy + Lyx), Lyy) / 2 */
  double *drho; /* n: continuity rate, kg/m^3/s */
  double *mi;   /* 4n: Mh^-1, or A1 of the quadratic correction (consistent formulation;
                   NULL otherwise) */
  double *vol;  /* n: the volume, reset to m / rho where the plain gradient is kept
                   (consistent formulation with summation density; NULL otherwise) */
  double *mq;   /* 6n: A2 of the quadratic correction (xu xv xw yu yv yw, u v w the
                   monomials rx^2 / 2, rx ry, ry^2 / 2; 0 where it is not applied; NULL
                   without it) */
} pair_grad_out;

/* What pass 2 writes per particle. */
typedef struct pair_force_out {
  double *acc;        /* 2n: internal acceleration, m/s^2 */
  double *visc_power; /* n: m_a v_a . a_visc,a (may be NULL) */
} pair_force_out;

/* The rows of LW consecutive particles a0 .. a0 + LW - 1 that one sweep
 * takes: entry q of lane i is j[q LW + i], its m_b F at f[q fs] (+ i) and
 * its W at w[q fs] (+ i; w NULL: not kept).  len entries; a lane whose row
 * is shorter (start[a + 1] - start[a]) is padded with its own index. */
typedef struct pair_rows {
  size_t a0;
  const uint64_t *start;
  const uint32_t *j;
  double *f, *w;
  size_t fs, len;
} pair_rows;

/* The row sums of pass 1 for one particle. */
typedef struct pair_sums {
  double rs, lxx, lxy, lyx, lyy, dr, mxx, mxy, myx, myy;
  /* the quadratic correction's (quad): t = sum m_b F r (x) r (x) r (xxx xxy xyy yyy),
   * f = -sum m_b F r^4 (xxxx xxxy xxyy xyyy yyyy), dq = -sum m_b F (v_b - v_a) (x)
   * (rx^2, rx ry, ry^2) (xu xv xw yu yv yw), r = x_a - x_b */
  double t[4], f[5], dq[6];
} pair_sums;

/* One compiled variant of the sweeps: its lanes and its two sweeps over
 * the rows of `width` particles (pass 1: o[i] and cnt[i], the interacting
 * pairs of lane i; o[i].rs only with summation, o[i].dr only without). */
typedef struct pair_variant {
  const char *name;
  int width;
  void (*grad)(const pair_in *in, const pair_rows *rw, pair_sums *o, size_t *cnt);
  void (*forces)(const pair_in *in, const pair_rows *rw, const pair_force_out *out);
} pair_variant;

#endif
