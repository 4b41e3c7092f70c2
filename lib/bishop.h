/*
 * bishop.h -- Bishop's simplified method of slices for circular slip
 * surfaces in a homogeneous c-phi slope (internal), the limit-equilibrium
 * reference for the strength-reduction factor of safety
 * (docs/design.md section 2.20).
 *
 * Bishop (1955), "The use of the slip circle in the stability analysis of
 * slopes", Geotechnique 5(1), 7-17: for a circle of centre (xc, yc) and
 * radius R, slices of width b, weight W and base inclination alpha,
 *     F = sum [c b + W tan(phi)] / m_alpha  /  sum W sin(alpha),
 *     m_alpha = cos(alpha) + sin(alpha) tan(phi) / F,
 * solved by fixed-point iteration (no pore pressure, no tension crack;
 * with phi = 0 it is the exact moment equilibrium of the circle, Fellenius
 * and Taylor).  A pseudo-static horizontal force k_h W toward -x at each
 * slice's mid-height adds k_h W (yc - y_mid) / R to the driving sum
 * (vertical equilibrium, and so m_alpha, are unchanged).  The slope faces -x: the soil lies above y_base between
 * x_toe and the right end of the surface, its top is the polyline surface
 * (x increasing), and the sliding mass moves toward -x, so
 * sin(alpha) = (x - xc) / R.  The sliding mass lies between the lower arc
 * and the surface; circles whose upper arc is buried (the circle does not
 * leave the ground above its slip mass), or
 * whose arc under the soil dips below y_base (a rigid base), are not
 * admissible, and so are circles with a slice base steeper than 80 deg
 * (where any F solves the equation for a thin sliver) or with
 * m_alpha < 0.2 in some slice, where
 * the method is unreliable (Whitman & Bailey 1967, J. Soil Mech. Found.
 * Div. ASCE 93(SM4), 475-498).
 */
#ifndef SPHSOIL_BISHOP_H
#define SPHSOIL_BISHOP_H

#include <stddef.h>

typedef struct bishop_slope {
  const double *surface; /* x0 y0 x1 y1 ...: the ground surface, x increasing */
  size_t npoints;
  double x_toe;       /* the soil starts here (m) */
  double y_base;      /* rigid base (m) */
  double unit_weight; /* gamma = rho g, N/m^3 */
  double cohesion;    /* Pa */
  double friction;    /* deg */
  double k_h;         /* pseudo-static horizontal force k_h W toward -x (k_h = a / g) */
} bishop_slope;

/* Factor of safety of one circle (NAN when the circle cuts no soil, is not
 * admissible or drives no sliding toward -x). */
double bishop_circle(const bishop_slope *s, double xc, double yc, double R);

/* The least factor of safety over circles with centres on an n x n grid of
 * [cx0, cx1] x [cy0, cy1] and n radii each (up to the base), refined
 * three times around the best circle.  circle (may be NULL) gets xc, yc,
 * R.  NAN when no circle is admissible. */
double bishop_search(const bishop_slope *s, double cx0, double cx1, double cy0, double cy1, int n,
                     double circle[3]);

#endif
