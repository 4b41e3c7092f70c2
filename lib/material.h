/*
 * material.h -- constitutive models as method tables (internal).
 *
 * A model advances the stress of one material point by a strain increment.
 * The solver has already applied the objective (Jaumann, Hughes-Winget)
 * rotation to the stress, so models are written in a fixed frame.
 * Stress and strain are 3D tensors in plane strain, stored (xx, yy, zz, xy),
 * tension positive, tensor shear strain.
 *
 * Each model is one file that ends with its table (a mat_model: its name,
 * the size of its parameter block, its case keys, and its functions), and
 * one line of the registry (lib/models.c, which says how to add one):
 * lib/elastic.c, lib/mohr_coulomb.c, lib/drucker_prager.c.  The core
 * knows a model only through the table: the case compiler reads the
 * model's keys into a block of params_size bytes with parse, the solver
 * completes a copy with prepare and calls update per particle.
 *
 * The elastic constants and the density are common to every model
 * (materials[].young, poisson, density, k0) and live in mat_params; the
 * helpers below (elasticity, principal stresses, plastic shear strain) are
 * shared by the model files and call no model.  The c-phi strength with
 * softening and tension cut-off that Mohr-Coulomb and Drucker-Prager share
 * is lib/strength.c.
 */
#ifndef SPHSOIL_MATERIAL_H
#define SPHSOIL_MATERIAL_H

#include <stddef.h>

#include "config.h"
#include "schema_key.h"

/* pi (M_PI is not in strict C99). */
#define MAT_PI 3.14159265358979323846

/* Per-point state flags. */
#define MAT_FLAG_FAILED 0x01u  /* has reached the (shear) failure criterion once */
#define MAT_FLAG_TENSION 0x02u /* last return touched the tension cut-off */
#define MAT_FLAG_PLASTIC 0x04u /* the last increment was plastic */
#define MAT_FLAG_CRACKED 0x08u /* has been on the tension cut-off at least once */

typedef struct mat_model mat_model;

/* The prepared parameters of one material: the common elastic constants
 * and the model's prepared block. */
typedef struct mat_params {
  const mat_model *model;
  const void *block; /* model->params_size bytes (NULL when 0), see mat_model.prepare */
  double rho0;       /* kg/m^3 */
  double young, poisson;
  double lambda, mu;      /* Lame constants, Pa */
  double bulk;            /* Pa */
  double inv2mu, lam_vol; /* 1 / (2 mu), lambda / (2 mu (3 lambda + 2 mu)): the
                             compliance of mat_elastic_strain, formed once */
  double wave_speed;      /* P-wave speed, m/s */
  double k0;              /* K0 of the initial stresses (nu / (1 - nu) when not given) */
} mat_params;

/* Result of one update, for energy bookkeeping and tests. */
typedef struct mat_result {
  double deps_p[4]; /* plastic strain increment (xx yy zz xy, tensor) */
  double dkappa;    /* increase of kappa */
  int plastic;      /* 1 when a return was made */
} mat_result;

/* What a model's parse reads its keys through (the case compiler provides
 * it): the material's effective values, already checked key by key
 * against the model's schema entries, and the error list, where an error
 * at key k is reported at the material's path ("materials[1].k"). */
typedef struct mat_input {
  void *ctx;
  /* 1 and *x when key holds a number; 0 when it is absent (or invalid,
   * which has been reported) */
  int (*number)(void *ctx, const char *key, double *x);
  /* the position of key's value in its entry's values ("a|b|c"), or -1 */
  int (*choice)(void *ctx, const char *key);
  void (*error)(void *ctx, const char *key, const char *msg);
} mat_input;

/* key's number, or absent. */
double mat_input_number(const mat_input *in, const char *key, double absent);
/* 1 when key holds a number. */
int mat_input_has(const mat_input *in, const char *key);
/* key's choice, or absent. */
int mat_input_choice(const mat_input *in, const char *key, int absent);
/* An error (a rule, printf-style) at key. */
#ifdef __GNUC__
__attribute__((format(printf, 3, 4)))
#endif
void mat_input_error(const mat_input *in, const char *key, const char *fmt, ...);

struct mat_model {
  const char *name; /* the value of materials[].model */
  /* Bytes of the parameter block: what parse reads from the case and
   * prepare completes.  Plain data (copied with memcpy); 0: no block. */
  size_t params_size;
  /* The model's case keys, paths relative to the material ("cohesion"),
   * without conditions: lib/schema.c adds them under materials[] allowed
   * "when model=" the models that have the same entry.  NULL when none. */
  const schema_key *keys;
  size_t nkeys;
  /* Rules between the keys, for the case reference ("a <= b; ..."); "" when
   * none. */
  const char *rules;
  /* Read the keys into params (zeroed) and check the rules between them,
   * reporting through in. */
  void (*parse)(void *params, const mat_input *in);
  /* Complete a copy of the parsed block for the elastic constants of el,
   * for a lattice of spacing dx (m; 0 for the material point driver). */
  void (*prepare)(void *params, const mat_params *el, double dx);
  /* Advance sig (in/out) by the total strain increment deps.  kappa and
   * flags are the point's state (in/out): kappa the model's scalar internal
   * variable (the plastic shear strain of the plastic models), flags
   * the MAT_FLAG_* bits.  res may be NULL.  Returns 0, or -1 when the
   * update failed (never for finite input). */
  int (*update)(const mat_params *p, double sig[4], const double deps[4], double *kappa,
                unsigned *flags, mat_result *res);
  /* Yield function f at stress sig and state (Pa); <= 0 is admissible. */
  double (*yield)(const mat_params *p, const double sig[4], double kappa, unsigned flags);
  /* The model's parameters for the case summary (", c = 1e4 Pa"), or "". */
  void (*summary)(const void *params, char *buf, size_t len);
};

/* The prepared parameters of the n materials m[0 .. n-1] for a lattice of
 * spacing dx (0: none): one allocation, blocks included, released by
 * free().  NULL when out of memory or a material has no model. */
mat_params *mat_prepare(const cfg_material *m, size_t n, double dx);

/* Isotropic elastic increment: sig += lambda tr(deps) I + 2 mu deps. */
void mat_elastic_increment(const mat_params *p, double sig[4], const double deps[4]);

/* Elastic strain energy density 1/2 sig : C^-1 : sig, J/m^3. */
double mat_strain_energy_density(const mat_params *p, const double sig[4]);

/* ---- helpers shared by the model files; not used by the solver ---- */

/* Elastic strain of a stress: eps = C^-1 : sig (tensor shear). */
void mat_elastic_strain(const mat_params *p, const double sig[4], double eps[4]);

/* Plastic shear strain of a plastic strain increment (xx yy zz xy, tensor
 * shear): de_1 - de_3, its largest minus its smallest principal value, the
 * engineering shear strain on the plane of largest shear.  It is gamma_p
 * of a simple shear (de_xy = gamma / 2) and 2 dlambda of a Mohr-Coulomb
 * return whatever the dilatancy angle; an opening de_xx = e counts e. */
double mat_plastic_shear_strain(const double de[4]);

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

#endif
