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
 * so that grad_a W_ab = F * (x_a - x_b).  The formulas are written once,
 * in lib/pair_laws.h (law_kernel), for these functions and the pair
 * passes alike.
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
  /* cubic spline in Horner form (law_kernel): W = alpha + q^2 (cw1 + cw2 q)
   * and F = cf1 + cf2 q for q <= 1, W = cw3 t^3 and F = cf3 t^2 / r with
   * t = 2 - q beyond: fewer operations per pair than the textbook form */
  double cw1, cw2, cw3, cf1, cf2, cf3;
} kernel;

void kernel_init(kernel *k, cfg_kernel type, double h);

/* W(r), 1/m^2. */
double kernel_w(const kernel *k, double r);
/* dW/dr, 1/m^3. */
double kernel_dwdr(const kernel *k, double r);

/* W and F = (dW/dr)/r; both 0 at r >= support, F finite at r = 0. */
void kernel_wf(const kernel *k, double r, double *w, double *f);

#endif
