/*
 * fos.h -- the failure searches (internal): the factor of safety by
 * strength reduction and the yield acceleration, each a bisection over
 * runs of a case (docs/design.md section 2.20).  The handle is
 * sphsoil_fos of include/sphsoil.h; this header names what lib/fos.c
 * exports to the rest of the library.
 */
#ifndef SPHSOIL_FOS_H
#define SPHSOIL_FOS_H

#include <cjson/cJSON.h>

/* Divide the strength of every material of the effective case document
 * root that has one (cohesion, friction_angle) by F > 0:
 * c, c_r and sigma_t by F, tan(phi) and tan(psi) by F.  Returns the
 * number of materials reduced, or -1 when out of memory. */
int fos_reduce_strength(cJSON *root, double F);

/* Add the constant horizontal body acceleration a (m/s^2) to every stage
 * of root, as the x component of its gravity.  Returns 0, or -1 when out
 * of memory. */
int fos_set_acceleration(cJSON *root, double a);

#endif
