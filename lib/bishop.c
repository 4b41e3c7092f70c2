/*
 * bishop.c -- Bishop's simplified method of slices (Bishop 1955), see
 * lib/bishop.h and docs/design.md section 2.20.
 */
#include "bishop.h"

#include <math.h>

#define BISHOP_SLICES 400
#define BISHOP_ITER 100
/* Bases steeper than 80 deg are refused: there m_alpha's sin(alpha)
 * tan(phi) / F term makes every F a solution for a thin sliver. */
#define BISHOP_COS_MIN 0.17364817766693041

/* The surface height at x (linear between points, flat beyond the ends). */
static double surface_y(const bishop_slope *s, double x)
{
  const double *p = s->surface;
  if (x <= p[0])
    return p[1];
  for (size_t i = 1; i < s->npoints; i++)
    if (x <= p[2 * i]) {
      double x0 = p[2 * i - 2], x1 = p[2 * i];
      double w = x1 > x0 ? (x - x0) / (x1 - x0) : 1.0;
      return p[2 * i - 1] + w * (p[2 * i + 1] - p[2 * i - 1]);
    }
  return p[2 * s->npoints - 1];
}

double bishop_circle(const bishop_slope *s, double xc, double yc, double R)
{
  const double x_end = s->surface[2 * s->npoints - 2];
  double xa = fmax(xc - R, s->x_toe), xb = fmin(xc + R, x_end);
  if (!(xb > xa) || !(R > 0.0))
    return NAN;
  const double b = (xb - xa) / BISHOP_SLICES;
  const double tphi = tan(s->friction * 3.14159265358979323846 / 180.0);
  double W[BISHOP_SLICES], sa[BISHOP_SLICES], ca[BISHOP_SLICES];
  double drive = 0.0;
  int any = 0;
  for (int k = 0; k < BISHOP_SLICES; k++) {
    double x = xa + (k + 0.5) * b, dxr = x - xc;
    double yarc = yc - sqrt(fmax(0.0, R * R - dxr * dxr));
    double h = surface_y(s, x) - yarc;
    W[k] = 0.0;
    sa[k] = dxr / R;
    ca[k] = sqrt(fmax(0.0, 1.0 - sa[k] * sa[k]));
    if (h <= 0.0)
      continue;
    if (yarc < s->y_base - 1e-12)
      return NAN; /* the arc would pass through the rigid base */
    if (ca[k] < BISHOP_COS_MIN)
      return NAN; /* a base steeper than 80 deg */
    if (yc + (yc - yarc) < surface_y(s, x))
      return NAN; /* the upper arc is buried: the circle must leave the ground */
    W[k] = s->unit_weight * b * h;
    /* gravity, and the pseudo-static force k_h W toward -x at the slice's
     * mid-height, both as moments about the centre over R */
    drive += W[k] * sa[k] + s->k_h * W[k] * (yc - 0.5 * (yarc + surface_y(s, x))) / R;
    any = 1;
  }
  if (!any || !(drive > 0.0))
    return NAN;
  double F = 1.0;
  for (int it = 0; it < BISHOP_ITER; it++) {
    double resist = 0.0;
    for (int k = 0; k < BISHOP_SLICES; k++) {
      if (W[k] <= 0.0)
        continue;
      double m = ca[k] + sa[k] * tphi / F;
      if (m < 0.2)
        return NAN; /* m_alpha < 0.2: the method is unreliable (Whitman & Bailey 1967) */
      resist += (s->cohesion * b + W[k] * tphi) / m;
    }
    double Fn = resist / drive;
    if (fabs(Fn - F) <= 1e-12 * Fn) {
      F = Fn;
      break;
    }
    F = Fn;
  }
  return F;
}

double bishop_search(const bishop_slope *s, double cx0, double cx1, double cy0, double cy1, int n,
                     double circle[3])
{
  double best = NAN, bx = 0.5 * (cx0 + cx1), by = 0.5 * (cy0 + cy1), br = 0.0;
  double hx = cx1 - cx0, hy = cy1 - cy0;
  double x_lo = cx0, y_lo = cy0;
  double r_lo = 0.0, r_hi = 0.0;
  for (int pass = 0; pass < 4; pass++) {
    for (int i = 0; i < n; i++)
      for (int j = 0; j < n; j++) {
        double xc = x_lo + hx * (n > 1 ? (double)i / (n - 1) : 0.5);
        double yc = y_lo + hy * (n > 1 ? (double)j / (n - 1) : 0.5);
        /* radii up to the circle through the toe and 1.5 times beyond */
        double rmax = 1.5 * hypot(xc - s->x_toe, yc - s->y_base), rmin = 0.0;
        if (pass > 0) {
          rmin = fmax(0.0, r_lo);
          rmax = fmin(rmax, r_hi);
        }
        for (int k = 1; k <= n; k++) {
          double R = rmin + (rmax - rmin) * (double)k / n;
          double F = bishop_circle(s, xc, yc, R);
          if (isfinite(F) && (!isfinite(best) || F < best)) {
            best = F;
            bx = xc;
            by = yc;
            br = R;
          }
        }
      }
    if (!isfinite(best))
      break;
    /* refine around the best circle */
    double dr = (pass == 0 ? 1.5 * hypot(bx - s->x_toe, by - s->y_base) : r_hi - r_lo) * 2.0 / n;
    hx *= 4.0 / n;
    hy *= 4.0 / n;
    x_lo = bx - 0.5 * hx;
    y_lo = by - 0.5 * hy;
    r_lo = br - dr;
    r_hi = br + dr;
  }
  if (circle) {
    circle[0] = bx;
    circle[1] = by;
    circle[2] = br;
  }
  return best;
}
