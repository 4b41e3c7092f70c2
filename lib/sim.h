/*
 * sim.h -- the simulation state (internal).
 *
 * Particle data are kept as separate arrays (struct of arrays); small
 * vectors and tensors are interleaved per particle (pos[2a], sig[4a]).
 * Arrays are in "solver order", which may be a permutation of case order
 * for memory locality; id[a] is the case-order index of particle a.
 */
#ifndef SPHSOIL_SIM_H
#define SPHSOIL_SIM_H

#include <stddef.h>
#include <stdint.h>

#include "config.h"
#include "h5out.h"
#include "kernel.h"
#include "material.h"
#include "neighbours.h"
#include "parallel.h"
#include "sphsoil.h"
#include "timers.h"

#define SIM_ERRMSG_MAX 1024

/* Verlet skin of the neighbour list in lattice spacings.  Measured with
 * bench/bench.c (1e4 particles sliding at 1 m/s, instructions per run):
 * 0.05: 22.1e9, 0.1: 20.6e9, 0.15: 20.1e9, 0.2: 21.9e9, 0.3: 21.6e9,
 * 0.5: 21.4e9.  0.15 dx keeps the lattice shell at sqrt(10) dx out of the
 * list (28 entries per row instead of 36) and rebuilds rarely. */
#ifndef SIM_NBR_SKIN_OVER_DX
#define SIM_NBR_SKIN_OVER_DX 0.15
#endif
/* That is the largest skin.  A new list takes a smaller one when the
 * present top speed shows that the list would outlive the next locality
 * reordering anyway (which renumbers the particles and so rebuilds it):
 * skin = 4 vmax dt reorder_every (twice what it needs to last that long),
 * at least SIM_NBR_SKIN_MIN_OVER_DX dx.  Skin entries only add exact
 * zeros, so the skin changes no bit of a result (test_threads); fewer of
 * them are less work: compression case 2 (slow loading, 27.1 -> 25.5
 * entries per row at 0.03 dx) ran 6.8 % faster in alternating runs, while
 * fast flows (the bench, the embankments) keep 0.15 dx. */
#ifndef SIM_NBR_SKIN_MIN_OVER_DX
#define SIM_NBR_SKIN_MIN_OVER_DX 0.02
#endif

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
  /* per-step results */
  double *acc;     /* 2n, total acceleration, m/s^2 */
  double *acc_int; /* 2n, internal (stress + viscosity) acceleration */
  double *L;       /* 4n velocity gradient dv_i/dx_j (xx xy yx yy), 1/s */
  double *hd;      /* 3n, (Lxx / 2, (Lxy + Lyx) / 2, Lyy / 2): what the hourglass
                      damping needs of L (x . L x), formed with L in the gradient pass */
  double *drho;    /* n, continuity rate, kg/m^3/s */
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
} particles;

typedef struct series_store {
  size_t ncols, nrows, cap_rows;
  char **names;
  double *data; /* row-major nrows x ncols */
} series_store;

/* Accumulated energies, J per m thickness. */
typedef struct energy_book {
  double ke0, se0;    /* at the start of the run */
  double external;    /* work of gravity and body accelerations on soil */
  double boundary;    /* work done on the material by imposed particles */
  double viscous;     /* dissipated by artificial viscosity */
  double stress_work; /* integral of sigma : D dV; plastic = this - (SE - SE0) */
  double damping;     /* removed by stage damping */
} energy_book;

/* What happened to each stage. */
typedef struct stage_log {
  double t_start, t_end; /* s; t_end NaN while not ended */
  long step_start, step_end;
  double ke_end;    /* kinetic energy at the end, J/m */
  char reason[160]; /* why it ended */
} stage_log;
/* Loops over fewer particles than this run on one thread: "heavy" loops
 * (pair passes, stress update: ~100 ns or more per particle) and "light"
 * ones (kicks, checks, binning: ~10 ns per particle).  A fork/join costs
 * about 1 us on the 2-core machine measured, so even small cases gain:
 * compression_case1 (297 particles, 2 threads, min of 2 runs) took 3.60 s
 * with every loop on one thread, 2.72 s with only the heavy loops
 * parallel, 2.42 s with all of them (bench/bench.c --case --omp-min). */
#ifndef SIM_OMP_MIN_HEAVY
#define SIM_OMP_MIN_HEAVY 32
#endif
#ifndef SIM_OMP_MIN_LIGHT
#define SIM_OMP_MIN_LIGHT 128
#endif

/* An imposed velocity (loads.c), returned by value. */
typedef struct loads_vel {
  double x, y;
} loads_vel;

struct sphsoil_sim {
  cfg_case *cfg;
  char errmsg[SIM_ERRMSG_MAX];
  char stop_reason[SIM_ERRMSG_MAX];
  int nthreads;
  size_t omp_min_heavy, omp_min_light; /* SIM_OMP_MIN_* (the bench varies them) */
  size_t dynamic_min;                  /* SIM_DYNAMIC_MIN (par_chunk) */
  int lanes;                           /* SIMD level of the pair passes (pairs.h); 0: one lane */
  int cs_uniform;                /* every particle has the same wave speed p.cs (one material, or
                       several with the same E, nu, rho0): the forces need not gather it */
  int any_constraint;            /* some particle has a velocity constraint (p.constraint) */
  long state_serial;             /* bumped when fields are set from outside the step */
  long check_step, check_serial; /* state of the last passed blow-up check ... */
  double check_vmax;             /* ... and its largest speed (integ_check) */

  particles p;
  mat_params *mats; /* cfg->nmaterials */
  kernel k;
  nbr_list nbr;
  double nbr_skin; /* m, largest Verlet skin of the neighbour list (0: rebuild every step) */
  nbr_periodic per;
  size_t max_cells;

  /* time */
  double t;  /* s */
  double dt; /* s, of the last / next step */
  long step;
  int stage;       /* current stage index */
  double stage_t0; /* start time of the current stage */
  double end_time; /* sum of stage durations (upper bound) */
  double stage_ke_peak;
  int finished;
  stage_log *stages; /* cfg->nstages */
  double prev_ke;    /* kinetic damping: KE of the previous step */

  /* output */
  series_store series;
  double next_series_t, next_frame_t;
  long last_frame_step, last_series_step;
  h5out *out;
  char *out_path;

  energy_book energy;
  sim_timers timers;      /* phase times and counters (bench/bench.c reads them) */
  double *work;           /* 4n doubles of scratch for fixed-order sums */
  double *parts;          /* 4 x sim_nblocks(n) block partials of those sums */
  double visc_sum;        /* sum of the viscous power of the last mech_forces */
  par_split split;        /* the particle loops' static split (par_split_span) */
  uint32_t *inv_id;       /* case-order index -> solver index */
  long reorder_every;     /* steps between locality reorderings (0 = never) */
  double c_max;           /* largest P-wave speed, m/s */
  double bbox0[4];        /* initial bounding box, for blow-up detection */
  double *frame_buf;      /* case-order scratch for frames (17 n) */
  int *frame_ibuf;        /* 2 n */
  double *base_vel_table; /* base motion of the current stage: velocity table */
  loads_vel *body_vel;    /* nbodies: loads_kick_table */
  uint8_t *body_uniform;  /* nbodies: 1, body_vel holds the body's imposed velocity */
  size_t base_n;          /* entries, uniformly spaced by base_step from the stage start */
  double base_step;       /* s */

  /* monitors */
  size_t *monitor_point; /* per monitor: case-order particle index or SIZE_MAX */
  double *monitor_v0;    /* per monitor: initial value (volume) */

  /* control */
  volatile int stop_requested;
  sphsoil_progress_fn progress_fn;
  void *progress_user;
  double progress_interval;
  double progress_last_wall;
  double wall_in_advance;
  volatile double prog_time, prog_dt, prog_ke;
  volatile long prog_step;
  volatile int prog_stage;
};

/* particles.c */
int particles_alloc(particles *p, size_t n, int art_stress);
void particles_free(particles *p);
/* Reorder every array by perm (perm[new] = old); tmp work space. */
int particles_permute(particles *p, const uint32_t *perm);

/* mechanics.c -- the physics passes, each a gather over neighbour rows. */
/* The stress update over dt > 0 fused into pass 1 (mech_gradient): with
 * the static split (par_chunk 0) each thread updates the stress of its own
 * particles right after their gradient, one parallel region instead of
 * two (as mech_stress_update, the continuity density first); done 0 when
 * the split was dynamic: the caller then runs mech_stress_update.
 * t_grad / t_stress: thread 0's seconds in each part, for the phase
 * timers. */
typedef struct mech_fused_stress {
  double dt;
  int done;
  double stress_work;
  long bad;
  double t_grad, t_stress;
} mech_fused_stress;
/* Pass 1; fs NULL: no stress update.  0, or -1 out of memory. */
int mech_gradient(sphsoil_sim *s, uint64_t *pairs, mech_fused_stress *fs);
/* The stress update over dt (with the continuity density advanced first
 * when dt > 0), the stress power summed into stress_work; bad: the lowest
 * index whose stress is not finite, or -1. */
int mech_stress_update(sphsoil_sim *s, double dt, double *stress_work, long *bad);
void mech_stress_ratio(sphsoil_sim *s);
/* Accelerations; visc_power (may be NULL) gets m v . a_visc per particle
 * and s->visc_sum its fixed-order sum. */
void mech_forces(sphsoil_sim *s, double *visc_power);

/* loads.c */
double loads_accel(const cfg_accel *a, double t_stage);
int loads_base_prepare(sphsoil_sim *s);
double loads_base_velocity(const sphsoil_sim *s, double t_stage);
/* The imposed velocity of particle a (fixed, prescribed) at t. */
loads_vel loads_imposed_velocity(const sphsoil_sim *s, double t, double t_stage, size_t a);
/* The velocity that carries imposed particle a from t to t + dt by x += dt v
 * (exact for rotations, midpoint velocity otherwise). */
loads_vel loads_imposed_drift(const sphsoil_sim *s, double t, double t_stage, size_t a, double dt);
/* The kick's imposed velocity of each body whose particles all get the
 * same one (fixed bodies, prescribed constant or sinusoidal motion; not a
 * rotation): into s->body_vel, flagged in s->body_uniform; what
 * loads_imposed_velocity at t (drift 0) or loads_imposed_drift over dt
 * (drift 1) gives each particle, formed once per body. */
void loads_kick_table(sphsoil_sim *s, double t, double t_stage, double dt, int drift);

/* monitors.c */
int monitors_init(sphsoil_sim *s);
int monitors_record(sphsoil_sim *s);
void monitors_reset(sphsoil_sim *s);
double sim_kinetic_energy(const sphsoil_sim *s);
double sim_strain_energy(const sphsoil_sim *s);

/* sim.c */
void sim_set_error(sphsoil_sim *s, const char *fmt, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* Particles from which the heavy loops take dynamic chunks rather than
 * the static split (par_chunk; s->dynamic_min, tests vary it). */
#ifndef SIM_DYNAMIC_MIN
#define SIM_DYNAMIC_MIN 50000
#endif

#endif
