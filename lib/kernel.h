/*
 * kernel.h -- SPH smoothing kernels in 2D (internal).
 *
 * Cubic spline, Ono, Nishida & Kiyono (2006) eq. (14)-(16) (Monaghan &
 * Lattanzio 1985): alpha = 10 / (7 pi h^2), q = r / h,
 *   W = alpha (1 - 1.5 q^2 + 0.75 q^3)   0 <= q <= 1
 *   W = alpha / 4 (2 - q)^3              1 <  q <= 2
 * Wendland C2 (Wendland 1995; Dehnen & Aly 2012), support 2h:
 *   W = 7 / (4 pi h^2) (1 - q/2)^4 (2 q + 1)   0 <= q <= 2
 * Both have support radius 2h.  kernel_wf returns W and F = (dW/dr) / r,
 * so that grad_a W_ab = F * (x_a - x_b).
 */
#ifndef SPHSOIL_KERNEL_H
#define SPHSOIL_KERNEL_H

#include "config.h"

typedef struct kernel {
  cfg_kernel type;
  double h; /* smoothing length, m */
  double inv_h;
  double support; /* 2h, m */
  double alpha;   /* normalisation, 1/m^2 */
  /* cubic spline in Horner form (kernel_wf): W = alpha + q^2 (cw1 + cw2 q)
   * and F = cf1 + cf2 q for q <= 1, W = cw3 t^3 and F = cf3 t^2 / r with
   * t = 2 - q beyond; 8 fewer operations per pair than the textbook form */
  double cw1, cw2, cw3, cf1, cf2, cf3;
} kernel;

void kernel_init(kernel *k, cfg_kernel type, double h);

/* W(r), 1/m^2. */
double kernel_w(const kernel *k, double r);
/* dW/dr, 1/m^3. */
double kernel_dwdr(const kernel *k, double r);

/* W and F = (dW/dr)/r for r < support (F finite at r = 0). */
static inline void kernel_wf(const kernel *restrict k, double r, double *restrict w,
                             double *restrict f)
{
  const double q = r * k->inv_h;
  if (q >= 2.0) {
    *w = 0.0;
    *f = 0.0;
    return;
  }
  if (k->type == KERNEL_CUBIC_SPLINE) {
    if (q <= 1.0) {
      *w = k->alpha + q * q * (k->cw1 + k->cw2 * q);
      /* dW/dr = alpha (-3 q + 2.25 q^2) / h; divided by r = q h */
      *f = k->cf1 + k->cf2 * q;
    } else {
      const double t = 2.0 - q, t2 = t * t;
      *w = k->cw3 * t2 * t;
      *f = q > 0.0 ? k->cf3 * t2 / r : 0.0;
    }
  } else {
    const double t = 1.0 - 0.5 * q;
    const double t3 = t * t * t;
    *w = k->alpha * t3 * t * (2.0 * q + 1.0);
    /* dW/dr = alpha (-5 q t^3) / h */
    *f = -5.0 * k->alpha * t3 * k->inv_h * k->inv_h;
  }
}

#endif
