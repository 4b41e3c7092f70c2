/*
 * point.h -- the single material point driver (internal part).
 *
 * The public functions are sphsoil_point_* in include/sphsoil.h; this
 * header defines the handle and a constructor from a compiled material,
 * used by sphsoil_point_create (lib/point_json.c) and by the tests.
 */
#ifndef SPHSOIL_POINT_H
#define SPHSOIL_POINT_H

#include "config.h"
#include "material.h"
#include "sphsoil.h"

#define POINT_ERRMSG_MAX 512
#define POINT_MAX_ITER 50

struct sphsoil_point {
  mat_params *par;     /* the prepared material (mat_prepare; owned) */
  double sig[4];       /* Pa, xx yy zz xy */
  double eps[4];       /* accumulated strain, tensor */
  double eps_p[4];     /* accumulated plastic strain, tensor */
  double kappa;        /* accumulated plastic shear strain */
  unsigned flags;      /* MAT_FLAG_* */
  int last_iterations; /* Newton iterations of the last mixed-control step */
  char msg[POINT_ERRMSG_MAX];
};

/* A point at zero stress from a compiled material (not re-validated beyond
 * what would make the update meaningless: E > 0, 0 < nu < 0.5, rho > 0, a
 * model with its parameter block; m is copied, the caller keeps it).  Returns SPHSOIL_OK, SPHSOIL_ERR_ARG or SPHSOIL_ERR_NOMEM;
 * *out is NULL on failure. */
int point_create_from_cfg(const cfg_material *m, sphsoil_point **out);

#endif
