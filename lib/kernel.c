/*
 * kernel.c -- 2D smoothing kernels; see kernel.h for the formulas and the
 * papers they come from.
 */
#include "kernel.h"

#include <math.h>

/* The kernel law of lib/pair_laws.h at one lane, its multiply-adds
 * rounded twice: the values kernel_w has always given (W(dx) of the
 * artificial stress depends on them; the pair passes fuse them). */
#define PAIR_UNFUSED
#include "pair_lane1.h"
#define FN(name) kernel1_##name
#include "pair_laws.h"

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

void kernel_wf(const kernel *k, double r, double *w, double *f)
{
  const kcoef_t c = kernel1_kcoef_of(k);
  double wv, fv;
  kernel1_law_kernel(&c, k->type == KERNEL_CUBIC_SPLINE, r, &wv, &fv);
  const int in = !(r * k->inv_h >= 2.0);
  *w = in ? wv : 0.0;
  *f = in ? fv : 0.0;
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
