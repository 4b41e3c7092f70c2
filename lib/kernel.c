/*
 * kernel.c -- 2D smoothing kernels; see kernel.h for the formulas and the
 * papers they come from.
 */
#include "kernel.h"

#include <math.h>

void kernel_init(kernel *k, cfg_kernel type, double h)
{
  k->type = type;
  k->h = h;
  k->inv_h = 1.0 / h;
  k->support = 2.0 * h;
  if (type == KERNEL_CUBIC_SPLINE)
    k->alpha = 10.0 / (7.0 * M_PI * h * h); /* eq. (14) */
  else
    k->alpha = 7.0 / (4.0 * M_PI * h * h);
  const double a = k->alpha, ih2 = k->inv_h * k->inv_h;
  k->cw1 = -1.5 * a;
  k->cw2 = 0.75 * a;
  k->cw3 = 0.25 * a;
  k->cf1 = -3.0 * a * ih2;
  k->cf2 = 2.25 * a * ih2;
  k->cf3 = -0.75 * a * k->inv_h;
}

double kernel_w(const kernel *k, double r)
{
  double w, f;
  kernel_wf(k, r, &w, &f);
  return w;
}

double kernel_dwdr(const kernel *k, double r)
{
  double w, f;
  kernel_wf(k, r, &w, &f);
  if (r > 0.0)
    return f * r;
  return 0.0;
}
