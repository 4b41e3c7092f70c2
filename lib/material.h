/*
 * material.h -- constitutive models as method tables (internal).
 *
 * A model advances the stress of one material point by a strain increment.
 * The solver has already applied the objective (Jaumann, Hughes-Winget)
 * rotation to the stress, so models are written in a fixed frame.
 * Stress and strain are 3D tensors in plane strain, stored (xx, yy, zz, xy),
 * tension positive, tensor shear strain.  Each model lives in one file:
 * lib/elastic.c, lib/mohr_coulomb.c, lib/drucker_prager.c.
 */
#ifndef SPHSOIL_MATERIAL_H
#define SPHSOIL_MATERIAL_H

#include "config.h"

/* pi (M_PI is not in strict C99). */
#define MAT_PI 3.14159265358979323846

/* Per-point state flags. */
#define MAT_FLAG_FAILED 0x01u  /* has reached the (shear) failure criterion once */
#define MAT_FLAG_TENSION 0x02u /* last return touched the tension cut-off */
#define MAT_FLAG_PLASTIC 0x04u /* the last increment was plastic */
#define MAT_FLAG_CRACKED 0x08u /* has been on the tension cut-off at least once */

/* Parameters derived once from a cfg_material. */
/* The parts of the Mohr-Coulomb return in principal stress space that do
 * not depend on the cohesion, formed once per material (mc_prepare in
 * lib/mohr_coulomb.c) instead of at every plastic point: the surface
 * normals a_i, D b_i of the plastic potentials, and for every candidate
 * active set its matrix a_i . D b_j, the cofactors of its first row and
 * its determinant.  Same expressions as before, so the same bits. */
typedef struct mat_mc_system {
  double M[3][3];
  double cof[3]; /* three surfaces: cofactors of row 0 */
  double det;
  int ok; /* 0: singular (the set is skipped) */
} mat_mc_system;

typedef struct mat_mc_cache {
  double a[6][3], db[6][3];             /* F1..F3, then the cut-offs R1..R3 */
  double lam, mu2, lam_c;               /* D = lam 11^T + mu2 I; D^-1 = (I - lam_c 11^T) / mu2 */
  mat_mc_system sys_mc[4], sys_cut[12]; /* as mc_cand_mc, mc_cand_cut */
} mat_mc_cache;

typedef struct mat_params {
  cfg_model model;
  cfg_integration integration;
  double rho0; /* kg/m^3 */
  double young, poisson;
  double lambda, mu;      /* Lame constants, Pa */
  double bulk;            /* Pa */
  double inv2mu, lam_vol; /* 1 / (2 mu), lambda / (2 mu (3 lambda + 2 mu)): the
                             compliance of mat_elastic_strain, formed once */
  double wave_speed;      /* P-wave speed, m/s */
  double c_peak, c_res;   /* cohesion, Pa */
  double kappa_r;         /* softening plastic strain; 0 = sudden drop on failure */
  double phi, psi;        /* friction and dilatancy angles, rad */
  double sin_phi, cos_phi, sin_psi, cos_psi;
  double tensile_strength; /* Pa, < 0 = no cut-off */
  double k0;
  mat_mc_cache mc; /* Mohr-Coulomb only */
} mat_params;

/* Fill p from m (degrees to radians, Lame constants, ...). */
void mat_params_init(mat_params *p, const cfg_material *m);

/* Cohesion at plastic strain kappa with the failure flag (docs/design.md section 2):
 * c_r + (c - c_r) max(0, 1 - kappa / kappa_r), kappa the accumulated
 * equivalent plastic strain sum sqrt(2/3 dev(deps_p) : dev(deps_p)) (all
 * plastic strain, tension cracking included); kappa_r = 0: c until the
 * point has failed (MAT_FLAG_FAILED), c_r after.  MAT_FLAG_FAILED is set by
 * the first plastic increment of any model, MAT_FLAG_PLASTIC and
 * MAT_FLAG_TENSION describe the latest increment only. */
double mat_cohesion(const mat_params *p, double kappa, unsigned flags);

/* Result of one update, for energy bookkeeping and tests. */
typedef struct mat_result {
  double deps_p[4]; /* plastic strain increment (xx yy zz xy, tensor) */
  double dkappa;    /* increase of kappa */
  int plastic;      /* 1 when a return was made */
} mat_result;

typedef struct mat_model {
  const char *name;
  /* Advance sig (in/out) by the total strain increment deps.  kappa and
   * flags are the point's state (in/out).  res may be NULL.  Returns 0, or
   * -1 when the update failed (never for finite input). */
  int (*update)(const mat_params *p, double sig[4], const double deps[4], double *kappa,
                unsigned *flags, mat_result *res);
  /* Yield function f at stress sig and state (Pa); <= 0 is admissible. */
  double (*yield)(const mat_params *p, const double sig[4], double kappa, unsigned flags);
} mat_model;

/* The table entry of a model (never NULL for a valid cfg_model). */
const mat_model *mat_model_get(cfg_model model);

/* Isotropic elastic increment: sig += lambda tr(deps) I + 2 mu deps. */
void mat_elastic_increment(const mat_params *p, double sig[4], const double deps[4]);

/* Elastic strain energy density 1/2 sig : C^-1 : sig, J/m^3. */
double mat_strain_energy_density(const mat_params *p, const double sig[4]);

/* ---- helpers shared by the model files (lib/elastic.c, lib/mohr_coulomb.c,
 * lib/drucker_prager.c); not used by the solver. ---- */

/* Elastic strain of a stress: eps = C^-1 : sig (tensor shear). */
void mat_elastic_strain(const mat_params *p, const double sig[4], double eps[4]);

/* Equivalent plastic strain of a plastic strain increment,
 * sqrt(2/3 dev(de):dev(de)) (tensor components, xy counted twice). */
double mat_equivalent_strain(const double de[4]);

/* Principal stresses of a plane-strain tensor: s[0] >= s[1] >= s[2] are
 * sigma_zz and the two in-plane eigenvalues; izz is the slot of sigma_zz,
 * (c2, s2) = (cos 2t, sin 2t) of the in-plane major direction t.  With
 * repeated in-plane eigenvalues the direction is x (c2 = 1, s2 = 0). */
typedef struct mat_principal {
  double s[3];
  int izz;
  double c2, s2;
  double hd, sxy, r; /* (sxx - syy) / 2, sxy and the in-plane radius, for the directions */
} mat_principal;
void mat_principal_decompose(const double sig[4], mat_principal *pr);
/* The principal values alone (pr->s, pr->izz; pr->c2, pr->s2 unset), and
 * then the directions: the two halves of mat_principal_decompose, for a
 * caller that needs the directions only sometimes (the return mappings,
 * after the yield test). */
void mat_principal_values(const double sig[4], mat_principal *pr);
void mat_principal_directions(mat_principal *pr);
/* The tensor with the eigenvectors of pr and principal values s (sorted in
 * the same slots as pr->s). */
void mat_principal_compose(const mat_principal *pr, const double s[3], double sig[4]);

/* Cohesion of linear softening without the failure flag:
 * c_r + (c - c_r) max(0, 1 - kappa / kappa_r) (kappa_r > 0). */
double mat_cohesion_linear(const mat_params *p, double kappa);

/* 1 when p has linear softening (kappa_r > 0 and c_r != c). */
int mat_has_linear_softening(const mat_params *p);

/* The cohesion at the end of a return with linear softening: the root of
 * c = c_lin(kappa + dkappa(c)) in [c_r, c0] (c0 = the cohesion at kappa),
 * where dkappa(c) is the equivalent plastic strain of the return onto the
 * surface of cohesion c, supplied by the model.  The root is bracketed
 * (c(kappa + dkappa) <= c0 at c0, >= c_r at c_r) and found by the Illinois
 * method to 1e-13 c.  Without linear softening, returns c0. */
typedef double (*mat_dkappa_fn)(void *ctx, double c);
double mat_softening_cohesion(const mat_params *p, double kappa, double c0, mat_dkappa_fn dkappa,
                              void *ctx);

#endif
