/*
 * newmark.h -- Newmark's rigid-block sliding displacement (internal).
 *
 * Newmark (1965, "Effects of earthquakes on dams and embankments",
 * Geotechnique 15(2), 139-160): a rigid block on a plane slides relative to
 * its base while the driving acceleration exceeds the yield acceleration
 * k_y, and decelerates by k_y minus the driving acceleration until its
 * relative velocity is zero again.  One-directional sliding: the block
 * never slides back (the usual assumption for a slope, whose resistance up
 * the slope is far larger).  docs/design.md section 2.19.
 *
 * Convention: a(t) is the acceleration that drives the block in its sliding
 * direction, in m/s^2.  For a body-force record (a stage "acceleration")
 * toward the slope's toe it is that record; for a ground acceleration a_g of
 * the base it is -a_g projected on the sliding direction.  The record is
 * linear between its points (equal consecutive times are a jump) and 0
 * outside its span, like the loads of docs/design.md section 2.14.  The
 * integration is exact for such a record: in each piece the relative
 * acceleration is linear in time, and the start and stop times of sliding
 * are the roots of a linear and a quadratic.
 */
#ifndef SPHSOIL_NEWMARK_H
#define SPHSOIL_NEWMARK_H

#include <stddef.h>

/*
 * Sliding displacement of the block for the record (t[i], a[i]), i < n,
 * n >= 1, t non-decreasing, yield acceleration k_y >= 0 (m/s^2).
 * d (may be NULL) gets the displacement at each t[i] (m); *d_final (may be
 * NULL) the permanent displacement, once the block has stopped after the
 * end of the record (a = 0 there); *v_end (may be NULL) the sliding
 * velocity at t[n-1].  Returns 0, or -1 with a message naming the index
 * and the rule in err.
 */
int newmark_integrate(const double *t, const double *a, size_t n, double k_y, double *d,
                      double *d_final, double *v_end, char *err, size_t errlen);

#endif
