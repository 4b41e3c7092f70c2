/*
 * particles.h -- the particle arrays of a simulation (internal).
 *
 * Particle data are kept as separate arrays (struct of arrays); small
 * vectors and tensors are interleaved per particle (pos[2a], sig[4a]).
 * Arrays are in "solver order", which may be a permutation of case order
 * for memory locality; id[a] is the case-order index of particle a.
 */
#ifndef SPHSOIL_PARTICLES_H
#define SPHSOIL_PARTICLES_H

#include <stddef.h>
#include <stdint.h>

typedef struct particles {
  size_t n;
  /* hot: read in neighbour loops */
  double *pos;  /* 2n, m */
  double *vel;  /* 2n, m/s */
  double *rho;  /* n, kg/m^3 */
  double *mass; /* n, kg per m */
  double *sig;  /* 4n, Pa (xx yy zz xy) */
  double *cs;   /* n, P-wave speed, m/s */
  double *sr;   /* 3n, sigma / rho^2 (xx yy xy) of the step, for the forces */
  double *st;   /* 4n, sigma Mh^-T / rho (xx xy yx yy): the consistent form's stress term */
  /* per-step results */
  double *acc;     /* 2n, total acceleration, m/s^2 */
  double *acc_int; /* 2n, internal (stress + viscosity) acceleration */
  double *L;       /* 4n velocity gradient dv_i/dx_j (xx xy yx yy), 1/s */
  double *hd;      /* 3n, (Lxx / 2, (Lxy + Lyx) / 2, Lyy / 2): what the hourglass
                      damping needs of L (x . L x), formed with L in the gradient pass */
  double *drho;    /* n, continuity rate, kg/m^3/s */
  double *mi;      /* 4n, Mh^-1 (xx xy yx yy) of the gradient pass, Mh = sum_b m_b (x_b - x_a)
                      (x) grad_a W_ab (I / rho where uncorrected), m^2/kg; with the
                      quadratic correction A1 (pairs.c, grad_finish) */
  double *mq;      /* 6n, A2 of the quadratic correction (xu xv xw yu yv yw; pairs.c) */
  double *sq;      /* 6n, sigma A2 / rho scaled by (1/2, 1, 1/2): its stress term */
  double *vol;     /* n, volume V0 det F (consistent formulation), m^3 per m */
  double *artR;    /* 3n, artificial stress R (xx yy xy), Gray et al. 2001; NULL when off */
  /* cold: bookkeeping */
  double *disp;        /* 2n, displacement since the last reset, m */
  double *eps;         /* 3n, accumulated strain xx yy xy (tensor), since reset */
  double *kappa;       /* n, accumulated plastic strain */
  uint32_t *flags;     /* n, MAT_FLAG_* */
  int32_t *mat;        /* n, material index */
  int32_t *body;       /* n, body index */
  uint8_t *kind;       /* n, cfg_kind */
  uint8_t *constraint; /* n, cfg_constraint */
  uint32_t *id;        /* n, case-order index */
  uint8_t *wall;       /* n, cfg_wall of the particle's body (0: not a wall, lib/walls.h) */
  double *wvel;        /* 2n, a wall particle's imposed velocity at the last rates, m/s
                          (its acceleration, lib/walls.c) */
  double *absorb;      /* 2n, compliant base: (L / m, W / m) of a base-row particle, m/kg and
                          1 (lib/absorbing.h); (0, 0) elsewhere */
  double *contact;     /* 5n, friction interfaces (lib/contact.h): the reference position
                          (2), the tangential slip (m), the share of the interface's
                          length (m, 0: not at an interface) and the normal force the
                          strength follows (N/m, < 0 before the first) */
  double *wsn;         /* n, a friction wall particle's normal stress for its strength
                          (Prakash & Clifton's, lib/walls.c), Pa */
} particles;

/* One array of the particle state: its name, element size, elements per
 * particle and place in the struct (a pointer member).  particles_fields
 * lists every array of struct particles, FIELDS of particles.c in order
 * and then artR (NULL when the case has no artificial stress). */
typedef struct particles_field {
  const char *name;
  size_t elem_size, per_particle, offset;
} particles_field;
extern const particles_field particles_fields[];
extern const size_t particles_nfields;

/* The array of field f in p (NULL when it is not allocated). */
static inline void *particles_array(const particles *p, const particles_field *f)
{
  return *(void *const *)((const char *)p + f->offset);
}

int particles_alloc(particles *p, size_t n, int art_stress);
void particles_free(particles *p);
/* Reorder every array by perm (perm[new] = old). */
int particles_permute(particles *p, const uint32_t *perm);

#endif
