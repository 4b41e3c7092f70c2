/*
 * monitors.h -- the recorded series (internal; lib/monitors.c): the
 * built-in energies and the case's monitors.
 */
#ifndef SPHSOIL_MONITORS_H
#define SPHSOIL_MONITORS_H

#include "sphsoil.h"

/* Built-in series, always recorded, in this order before the monitors. */
enum {
  SER_TIME = 0,
  SER_STEP,
  SER_DT,
  SER_STAGE,
  SER_KINETIC,    /* J/m, soil particles */
  SER_STRAIN,     /* J/m, elastic strain energy of all particles */
  SER_EXTERNAL,   /* J/m, work of gravity and body accelerations on soil */
  SER_BOUNDARY,   /* J/m, work done on the material by imposed particles */
  SER_VISCOUS,    /* J/m, dissipated by artificial viscosity (>= 0) */
  SER_PLASTIC,    /* J/m, dissipated by plastic flow */
  SER_DAMPING,    /* J/m, removed by stage damping */
  SER_ENERGY_ERR, /* J/m, KE + SE - KE0 - SE0 - (W_ext + W_bnd - D_v - D_p - D_d) */
  SER_NBUILTIN
};

int monitors_init(sphsoil_sim *s);
int monitors_record(sphsoil_sim *s);
void monitors_reset(sphsoil_sim *s);
/* The front of n (coordinate, mass) pairs cm (sorted in place): the
 * smallest coordinate c with the mass at or below c at least fraction of
 * the total (0 < fraction <= 1); NaN when n is 0. */
double monitors_front(double *cm, size_t n, double fraction);
double sim_kinetic_energy(const sphsoil_sim *s);
double sim_strain_energy(const sphsoil_sim *s);

#endif
