/*
 * newmark.c -- Newmark's rigid-block sliding displacement (Newmark 1965),
 * integrated exactly for a piecewise-linear driving acceleration.
 * docs/design.md section 2.19; conventions in lib/newmark.h.
 *
 * In a piece of the record of length h, with u the time since the piece
 * (or the current phase) began, the excess acceleration is linear,
 * e(u) = e0 + s u with e = a - k_y.  While the block slides its relative
 * velocity and displacement are
 *     v(u) = v0 + e0 u + s u^2 / 2,
 *     d(u) = d0 + v0 u + e0 u^2 / 2 + s u^3 / 6,
 * and it stops at the first u > 0 where v(u) = 0.  At rest it starts to
 * slide where e(u) becomes positive.  A linear e changes sign at most once
 * in a piece, so a piece holds at most four phases (slide, stop, rest,
 * slide again).
 */
#include "newmark.h"

#include <math.h>
#include <stdio.h>

#include "sphsoil.h"

/* Smallest root u in (0, umax] of v0 + b u + c u^2 at which the velocity,
 * positive just after u = 0, returns to zero; umax + 1 when there is none. */
static double first_stop(double v0, double b, double c, double umax)
{
  double best = umax + 1.0;
  if (c == 0.0) {
    if (b < 0.0) {
      double u = -v0 / b;
      if (u > 0.0 && u <= umax)
        best = u;
    }
    return best;
  }
  double disc = b * b - 4.0 * c * v0;
  if (disc < 0.0)
    return best;
  /* the two roots without cancellation (Press et al., Numerical Recipes,
   * section 5.6) */
  double q = -0.5 * (b + copysign(sqrt(disc), b));
  double r[2] = {q / c, q != 0.0 ? v0 / q : 0.0};
  for (int k = 0; k < 2; k++)
    if (r[k] > 0.0 && r[k] <= umax && r[k] < best)
      best = r[k];
  return best;
}

int newmark_integrate(const double *t, const double *a, size_t n, double k_y, double *d,
                      double *d_final, double *v_end, char *err, size_t errlen)
{
  if (err && errlen)
    err[0] = '\0';
  if (!t || !a || n < 1) {
    snprintf(err, errlen, "a record needs at least 1 point (times and accelerations not NULL)");
    return -1;
  }
  if (!isfinite(k_y) || k_y < 0.0) {
    snprintf(err, errlen, "yield acceleration: must be a finite number >= 0, got %g", k_y);
    return -1;
  }
  for (size_t i = 0; i < n; i++) {
    if (!isfinite(t[i]) || !isfinite(a[i])) {
      snprintf(err, errlen, "point %zu: time and acceleration must be finite, got (%g, %g)", i,
               t[i], a[i]);
      return -1;
    }
    if (i > 0 && t[i] < t[i - 1]) {
      snprintf(err, errlen, "point %zu: time %g is before the previous one (%g)", i, t[i],
               t[i - 1]);
      return -1;
    }
  }
  double v = 0.0, disp = 0.0;
  /* before t[0] the drive is 0: the block is at rest at t[0] */
  if (d)
    d[0] = 0.0;
  for (size_t i = 0; i + 1 < n; i++) {
    const double h = t[i + 1] - t[i];
    if (h > 0.0) {
      const double s = (a[i + 1] - a[i]) / h;
      double u0 = 0.0; /* start of the current phase within the piece */
      int starts = 0;  /* sliding starts at u0, where e = 0 exactly */
      for (int phase = 0; phase < 6 && u0 < h; phase++) {
        const double e0 = starts ? 0.0 : a[i] - k_y + s * u0; /* excess acceleration at u0 */
        const double rest = h - u0;
        starts = 0;
        if (v > 0.0 || e0 > 0.0 || (e0 == 0.0 && s > 0.0)) {
          double u = first_stop(v, e0, 0.5 * s, rest);
          if (u > rest) {
            disp += rest * (v + rest * (0.5 * e0 + rest * s / 6.0));
            v += rest * (e0 + 0.5 * s * rest);
            if (v < 0.0)
              v = 0.0; /* rounding at a stop at the piece's end */
            u0 = h;
          } else {
            disp += u * (v + u * (0.5 * e0 + u * s / 6.0));
            v = 0.0;
            u0 += u;
          }
        } else if (s > 0.0) {
          /* at rest with e0 < 0 and rising: sliding starts where e = 0 */
          u0 += -e0 / s;
          starts = 1;
        } else {
          u0 = h;
        }
      }
    }
    if (d)
      d[i + 1] = disp;
  }
  /* after the record the drive is 0: a sliding block decelerates by k_y */
  if (v_end)
    *v_end = v;
  if (d_final) {
    if (v > 0.0 && k_y == 0.0) {
      snprintf(err, errlen,
               "yield acceleration 0 and the block still slides at the end of the record "
               "(%g m/s): it never stops",
               v);
      return -1;
    }
    *d_final = v > 0.0 ? disp + v * v / (2.0 * k_y) : disp;
  }
  return 0;
}

sphsoil_status sphsoil_newmark(const double *t, const double *a, size_t n,
                               double yield_acceleration, double *displacement,
                               double *final_displacement, char *errbuf, size_t errbuf_size)
{
  char err[256];
  if (newmark_integrate(t, a, n, yield_acceleration, displacement, final_displacement, NULL, err,
                        sizeof err) != 0) {
    if (errbuf && errbuf_size)
      snprintf(errbuf, errbuf_size, "%s", err);
    return SPHSOIL_ERR_ARG;
  }
  if (errbuf && errbuf_size)
    errbuf[0] = '\0';
  return SPHSOIL_OK;
}
