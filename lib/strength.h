/*
 * strength.h -- the c-phi strength that the Mohr-Coulomb and the
 * Drucker-Prager models share (internal): cohesion with softening,
 * friction and dilatancy angles, tension cut-off.  Its keys, their
 * reading and rules, its preparation and summary, and the softening law;
 * a model embeds a strength_params in its parameter block and uses
 * STRENGTH_KEYS in its key table.  See lib/strength.c.
 */
#ifndef SPHSOIL_STRENGTH_H
#define SPHSOIL_STRENGTH_H

#include <stddef.h>

#include "material.h"

typedef struct strength_params {
  /* as given (strength_parse) */
  double c_peak, c_res;    /* cohesion and residual cohesion, Pa */
  double softening_strain; /* kappa at which c_res is reached; 0 = sudden drop */
  double reference_dx;     /* m; > 0: softening_strain holds for this spacing */
  double friction_angle;   /* deg */
  double dilatancy_angle;  /* deg */
  double tensile_strength; /* Pa, < 0 = no cut-off */
  /* prepared (strength_prepare) */
  double kappa_r;  /* softening strain for the lattice in use; 0 = sudden drop */
  double phi, psi; /* rad */
  double sin_phi, cos_phi, sin_psi, cos_psi;
} strength_params;

/* The schema entries of the strength (in a model's key table, written with
 * lib/schema_table.h), and the rules between them for the reference. */
/* clang-format off */
#define STRENGTH_KEYS                                                                          \
  {"cohesion", T(NUMBER), REQ, GE(0), .units = "Pa", .help = "Peak cohesion c."},           \
  {"friction_angle", T(NUMBER), REQ, GE(0), LT(90), .units = "deg",                          \
   .help = "Friction angle phi.  c = 0 together with phi = 0 is refused (no strength)."},    \
  {"dilatancy_angle", T(NUMBER), DEF("0"), GE(0), LT(90), .units = "deg",                    \
   .help = "Dilatancy angle psi, at most friction_angle (psi = phi: associated flow)."},     \
  {"residual_cohesion", T(NUMBER), FROM("cohesion", SCHEMA_OP_MUL, 1.0), GE(0),              \
   .units = "Pa", .help = "Residual cohesion c_r, at most cohesion."},                       \
  {"softening_strain", T(NUMBER), DEF("0"), GE(0),                                           \
   .help = "Plastic shear strain kappa_r at which c_r is reached: c = c_r + (c - c_r) "      \
           "max(0, 1 - kappa / kappa_r), kappa = sum (deps_p1 - deps_p3), gamma_p of a "      \
           "simple shear; 0 with c_r < c is a sudden drop on first failure."},               \
  {"softening_reference_dx", T(NUMBER), OPT, GT(0), .units = "m",                            \
   .help = "Regularisation of softening: softening_strain holds for this particle "          \
           "spacing and is scaled by softening_reference_dx / dx, so that the energy a "     \
           "shear band (about 2 h wide) dissipates does not depend on dx.  Absent: no "      \
           "scaling."},                                                                      \
  {"tensile_strength", T(NUMBER), OPT, GE(0), .units = "Pa",                                 \
   .help = "Tension cut-off sigma_t (Rankine); absent: none."}
/* clang-format on */
#define STRENGTH_RULES "dilatancy_angle <= friction_angle; residual_cohesion <= cohesion"

/* Read the STRENGTH_KEYS and check psi <= phi, c_r <= c and that c and phi
 * are not both 0. */
void strength_parse(strength_params *s, const mat_input *in);
/* Angles in radians with their sines and cosines, and kappa_r for the
 * lattice spacing dx (scaled by reference_dx / dx when both are > 0). */
void strength_prepare(strength_params *s, double dx);
/* ", c = .. Pa, phi = .. deg, psi = .. deg" */
void strength_summary(const strength_params *s, char *buf, size_t len);

/* Cohesion at plastic strain kappa with the failure flag (docs/design.md section 2):
 * c_r + (c - c_r) max(0, 1 - kappa / kappa_r), kappa the accumulated
 * plastic shear strain sum (deps_p1 - deps_p3) (mat_plastic_shear_strain; all
 * plastic strain, tension cracking included); kappa_r = 0: c until the
 * point has failed (MAT_FLAG_FAILED), c_r after.  MAT_FLAG_FAILED is set by
 * the first plastic increment of any model, MAT_FLAG_PLASTIC and
 * MAT_FLAG_TENSION describe the latest increment only. */
double strength_cohesion(const strength_params *s, double kappa, unsigned flags);

/* Cohesion of linear softening without the failure flag:
 * c_r + (c - c_r) max(0, 1 - kappa / kappa_r) (kappa_r > 0). */
double strength_cohesion_linear(const strength_params *s, double kappa);

/* 1 when s has linear softening (kappa_r > 0 and c_r != c). */
int strength_has_linear_softening(const strength_params *s);

/* The cohesion at the end of a return with linear softening: the root of
 * c = c_lin(kappa + dkappa(c)) in [c_r, c0] (c0 = the cohesion at kappa),
 * where dkappa(c) is the plastic shear strain of the return onto the
 * surface of cohesion c, supplied by the model.  The root is bracketed
 * (c(kappa + dkappa) <= c0 at c0, >= c_r at c_r) and found by the Illinois
 * method to 1e-13 c.  Without linear softening, returns c0. */
typedef double (*strength_dkappa_fn)(void *ctx, double c);
double strength_softening_cohesion(const strength_params *s, double kappa, double c0,
                                   strength_dkappa_fn dkappa, void *ctx);

#endif
