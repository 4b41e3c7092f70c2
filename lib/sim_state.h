/*
 * sim_state.h -- the state behind the simulation handle (internal): the
 * particles, the neighbour list, time, stages, energies, output and the
 * threads' split.  The modules that the handle drives (integrator,
 * mechanics, loads, monitors) read and write it; lib/sim.c owns it.
 */
#ifndef SPHSOIL_SIM_STATE_H
#define SPHSOIL_SIM_STATE_H

#include <signal.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "calibrate.h"
#include "config.h"
#include "h5out.h"
#include "kernel.h"
#include "material.h"
#include "neighbours.h"
#include "parallel.h"
#include "particles.h"
#include "sphsoil.h"
#include "timers.h"

#define SIM_ERRMSG_MAX 1024

/* Largest Verlet skin of the neighbour list, in lattice spacings: 0.15 dx
 * keeps the lattice shell at sqrt(10) dx out of the list and rebuilds
 * rarely (measurements: docs/performance_notes.md). */
#ifndef SIM_NBR_SKIN_OVER_DX
#define SIM_NBR_SKIN_OVER_DX 0.15
#endif
/* A new list takes a smaller skin when the present top speed shows that
 * it would outlive the next locality reordering anyway (which renumbers
 * the particles and so rebuilds it): skin = 4 vmax dt reorder_every (twice
 * what it needs to last that long), at least SIM_NBR_SKIN_MIN_OVER_DX dx.
 * Skin entries add exact zeros, so the skin changes no bit of a result
 * (test_threads); fewer of them are less work. */
#ifndef SIM_NBR_SKIN_MIN_OVER_DX
#define SIM_NBR_SKIN_MIN_OVER_DX 0.02
#endif

/* Loops over fewer particles than this run on one thread: "heavy" loops
 * (pair passes, stress update: ~100 ns or more per particle) and "light"
 * ones (kicks, checks, binning: ~10 ns per particle), against about 1 us
 * for a fork and join. */
#ifndef SIM_OMP_MIN_HEAVY
#define SIM_OMP_MIN_HEAVY 32
#endif
#ifndef SIM_OMP_MIN_LIGHT
#define SIM_OMP_MIN_LIGHT 128
#endif

/* Particles from which the heavy loops take dynamic chunks rather than
 * the static split (par_chunk; s->dynamic_min, tests vary it). */
#ifndef SIM_DYNAMIC_MIN
#define SIM_DYNAMIC_MIN 50000
#endif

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
  double contact;     /* stored and dissipated by interface contact forces (lib/contact.h) */
} energy_book;

/* What happened to each stage. */
typedef struct stage_log {
  double t_start, t_end; /* s; t_end NaN while not ended */
  long step_start, step_end;
  double ke_end;    /* kinetic energy at the end, J/m */
  int settled;      /* 1 when it ended by its kinetic-energy criterion */
  char reason[160]; /* why it ended */
} stage_log;
struct loads_vel;

struct sphsoil_sim {
  cfg_case *cfg;
  char errmsg[SIM_ERRMSG_MAX];
  char stop_reason[SIM_ERRMSG_MAX];
  int nthreads;      /* threads of the step running now (par_team_threads) */
  int threads_max;   /* the caller's: at most this many (0: par_threads_for the particles) */
  int threads_fixed; /* 1: always threads_max (tests of a thread count, the bench) */
  par_team team;     /* the team measured during the run (parallel.h) */
  size_t omp_min_heavy, omp_min_light; /* SIM_OMP_MIN_* (the bench varies them) */
  size_t dynamic_min;                  /* SIM_DYNAMIC_MIN (par_chunk) */
  int lanes;                           /* SIMD level of the pair passes (pairs.h); 0: one lane */
  pair_calib calib;   /* the level measured at the start of a run (calibrate.h); lanes caps it */
  int cs_uniform;     /* every particle has the same wave speed p.cs (one material, or
                       several with the same E, nu, rho0): the forces need not gather it */
  int any_constraint; /* some particle has a velocity constraint (p.constraint) */
  long state_serial;  /* bumped when fields are set from outside the step */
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
  sim_timers timers;          /* phase times and counters (bench/bench.c reads them) */
  double *work;               /* 4n doubles of scratch for fixed-order sums */
  double *parts;              /* 5 x par_nblocks(n) block partials of those sums */
  double visc_sum;            /* sum of the viscous power of the last mech_forces */
  par_split split;            /* the particle loops' static split (par_split_span) */
  uint32_t *inv_id;           /* case-order index -> solver index */
  long reorder_every;         /* steps between locality reorderings (0 = never) */
  double c_max;               /* largest P-wave speed, m/s */
  double bbox0[4];            /* initial bounding box, for blow-up detection */
  double *frame_buf;          /* case-order scratch for frames (17 n) */
  int *frame_ibuf;            /* 2 n */
  double *base_vel_table;     /* base motion of the current stage: velocity table */
  struct loads_vel *body_vel; /* nbodies: loads_kick_table (loads.h) */
  uint8_t *body_uniform;      /* nbodies: 1, body_vel holds the body's imposed velocity */
  size_t base_n;              /* entries, uniformly spaced by base_step from the stage start */
  double base_step;           /* s */

  /* walls (lib/walls.h) */
  size_t nwall;     /* wall particles */
  double *wall_buf; /* normal, acceleration, mean soil velocity of the walls (lib/walls.c) */
  int wall_primed;  /* p->wvel holds the imposed velocity of the last step */

  /* friction interfaces (lib/contact.h) */
  size_t ncontact; /* friction interfaces */
  uint8_t *ct_sep; /* nbodies^2: the pairs of bodies the neighbour list leaves out */
  /* per interface: the unit normal from the body below into the sliding
   * one (2), the penalty stiffness (N/m per m), the kernel sum of a full
   * contact row (1/m^2), and the reach of the contact rows: the largest
   * n . x0 of a sliding body's particle that takes part, the smallest of
   * the other body's (m) */
  double ct_geo[6 * CFG_MAX_INTERFACES];
  size_t *ct_cell; /* the cell search for the pairs (contact_forces) */
  double ct_power; /* W/m, the contact forces' power of the last contact_forces */

  /* monitors */
  size_t *monitor_point; /* per monitor: case-order particle index or SIZE_MAX */
  double *monitor_v0;    /* per monitor: initial value (volume) */

  /* checkpoints (lib/checkpoint.c; docs/restart.md) */
  char *ckpt_path;         /* where they go; NULL: none */
  double ckpt_every;       /* s of simulated time between them (0: not by simulated time) */
  double ckpt_every_wall;  /* s of wall time between them (0: not by wall time) */
  double ckpt_next_t;      /* simulated time from which the next one is due */
  double ckpt_last_wall;   /* wall clock of the last one, or of the first advance */
  long ckpt_count;         /* checkpoints this handle wrote */
  double ckpt_seconds;     /* wall time spent writing them */
  long ckpt_from_step;     /* step of the checkpoint the handle was made from; -1: none */
  double ckpt_from_t;      /* its simulated time */
  size_t ckpt_from_frames; /* frames its result file held then */

  /* control */
  volatile sig_atomic_t stop_requested; /* set by sphsoil_sim_request_stop, from any thread */
  sphsoil_progress_fn progress_fn;
  void *progress_user;
  double progress_interval;
  double progress_last_wall;
  double wall_in_advance;
  volatile double prog_time, prog_dt, prog_ke;
  volatile long prog_step;
  volatile int prog_stage;
};

/* Set the handle's error message (sphsoil_sim_errmsg). */
#ifdef __GNUC__
__attribute__((format(printf, 2, 3)))
#endif
static inline void
sim_set_error(sphsoil_sim *s, const char *fmt, ...)
{
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(s->errmsg, sizeof s->errmsg, fmt, ap);
  va_end(ap);
}

#endif
