/*
 * config.h -- the compiled form of a case (internal).
 *
 * lib/case_compile.c turns a validated JSON case into a cfg_case; the solver only
 * ever reads this struct, never JSON.  Every field has a schema entry in
 * lib/schema.c (path, type, default, range, units, help).  Angles are
 * stored in degrees as the user wrote them; the solver converts.
 */
#ifndef SPHSOIL_CONFIG_H
#define SPHSOIL_CONFIG_H

#include <stddef.h>

#define CFG_NAME_MAX 64

typedef enum { KERNEL_CUBIC_SPLINE = 0, KERNEL_WENDLAND_C2 = 1 } cfg_kernel;
typedef enum { DENSITY_SUMMATION = 0, DENSITY_CONTINUITY = 1 } cfg_density;
/* The SPH operators (docs/design.md section 2.10): the variational pair of the corrected
 * gradient with reference volumes, or the paper's eq. (25) and (26) as they were. */
typedef enum { FORMULATION_CONSISTENT = 0, FORMULATION_PAPER = 1 } cfg_formulation;
typedef enum { KIND_SOIL = 0, KIND_FIXED = 1, KIND_PRESCRIBED = 2 } cfg_kind;
typedef enum { CONSTRAINT_NONE = 0, CONSTRAINT_FIX_X = 1, CONSTRAINT_FIX_Y = 2 } cfg_constraint;
/* The boundary condition of an imposed body (lib/walls.h): WALL_MATERIAL,
 * the paper's (its particles integrate the material law); the others are
 * walls whose stress and velocity are extrapolated from the soil. */
typedef enum {
  WALL_MATERIAL = 0,
  WALL_NO_SLIP = 1,
  WALL_FREE_SLIP = 2,
  WALL_FRICTION = 3
} cfg_wall;
typedef enum { SHAPE_RECTANGLE = 0, SHAPE_POLYGON = 1, SHAPE_POINTS = 2 } cfg_shape_type;
typedef enum {
  MOTION_CONSTANT = 0, /* v = velocity */
  MOTION_SINUSOID = 1, /* v = velocity + amplitude sin(2 pi f t + phase) */
  MOTION_ROTATION = 2  /* v = velocity + omega e_z x (x - center) */
} cfg_motion_type;
typedef enum {
  ACCEL_NONE = 0,
  ACCEL_CONSTANT = 1, /* a = value */
  ACCEL_SINUSOID = 2, /* a = amplitude sin(2 pi f (t - start) + phase) */
  ACCEL_RECORD = 3    /* a = scale * record(t - start), linear interpolation, 0 outside */
} cfg_accel_type;
typedef enum { DAMPING_NONE = 0, DAMPING_VISCOUS = 1, DAMPING_KINETIC = 2 } cfg_damping;
typedef enum { INITIAL_STRESS_NONE = 0, INITIAL_STRESS_K0 = 1 } cfg_initial_stress;
typedef enum {
  MONITOR_DISPLACEMENT = 0,       /* mean displacement of a body, one component */
  MONITOR_POINT_DISPLACEMENT = 1, /* displacement of the particle nearest a point */
  MONITOR_REACTION = 2,           /* force of the rest of the material on a body / width */
  MONITOR_VOLUME_CHANGE = 3,      /* V0 - V of a body, V = sum V0 det F (m^3 per m) */
  MONITOR_FAILED_COUNT = 4,       /* particles of a body (or all) that have yielded */
  MONITOR_MAX_DISPLACEMENT = 5,   /* largest displacement magnitude in a body */
  MONITOR_COM_DISPLACEMENT = 6,   /* displacement of a body's centre of mass, one component */
  MONITOR_COM_VELOCITY = 7,       /* velocity of a body's centre of mass, one component */
  MONITOR_FRONT = 8,              /* position enclosing a fraction of a body's mass */
  MONITOR_SURFACE_HEIGHT = 9,     /* top of a body's column at a station x, above base */
  MONITOR_BASE_INPUT = 10,        /* compliant base: outcropping input velocity (not a case type) */
  MONITOR_BASE_FORCE = 11         /* compliant base: its force on the soil / m (not a case type) */
} cfg_monitor_type;

/* A (time, value) table, e.g. a ground-motion record, times increasing. */
typedef struct cfg_record {
  size_t n;
  double *t; /* s */
  double *v; /* m/s^2 (after the record's own unit conversion) */
} cfg_record;

/* Horizontal (x) acceleration history, used both as a body force on every
 * particle and as a base motion. */
typedef struct cfg_accel {
  cfg_accel_type type;
  double value;     /* m/s^2, constant */
  double amplitude; /* m/s^2, sinusoid */
  double frequency; /* Hz */
  double phase;     /* rad */
  double start;     /* s, stage-local time the history starts */
  double scale;     /* multiplies the record */
  cfg_record record;
  int baseline_correct; /* base motion: remove the velocity drift */
} cfg_accel;

struct mat_model;

/* A material: the constants every model uses, and the model's own
 * parameters as its parse read them (lib/material.h, lib/models.c). */
typedef struct cfg_material {
  char name[CFG_NAME_MAX];
  const struct mat_model *model; /* the registry entry */
  double density;                /* kg/m^3 */
  double young;                  /* Pa */
  double poisson;                /* - */
  double k0;                     /* K0 for initial stress; < 0 means nu / (1 - nu) */
  double tan_phi;                /* tan of its friction_angle (0 without one): the contact
                                    friction of numerics.front (lib/front.c) */
  void *params;                  /* the model's parameter block (owned; NULL when none) */
  size_t params_size;            /* its bytes: the model's params_size */
} cfg_material;

typedef struct cfg_body {
  char name[CFG_NAME_MAX];
  int material; /* index into cfg_case.materials */
  cfg_kind kind;
  cfg_constraint constraint; /* soil particles only */
  cfg_wall wall;             /* imposed bodies only */
  double wall_tan_delta;     /* friction walls: tan of the wall friction angle */
  double wall_adhesion;      /* friction walls: adhesion, Pa */
  double wall_normal[2];     /* the case's unit normal into the soil; (0, 0): from the soil */
  cfg_shape_type shape;
  double rect[4];         /* xmin, ymin, xmax, ymax (rectangle) */
  size_t nvert;           /* polygon vertices */
  double *vert;           /* 2 * nvert */
  size_t npoints;         /* explicit particles */
  double *points;         /* 2 * npoints */
  double particle_volume; /* m^2 per particle (points); lattice bodies use dx^2 */
  double initial_velocity[2];
  /* kind == KIND_PRESCRIBED */
  cfg_motion_type motion;
  double velocity[2];
  double amplitude[2];
  double frequency;
  double phase;
  double center[2];
  double omega;
  /* initial velocity profile (soil): 0 none, 1 plate_mode (Gray et al. 2001) */
  int profile;
  double profile_length, profile_k, profile_amplitude, profile_x0;
} cfg_body;

/* A contact between two soil bodies (docs/design.md section 2.11). */
#define CFG_MAX_INTERFACES 8
typedef struct cfg_interface {
  int body, on;      /* indices into cfg_case.bodies: the sliding body, the one below */
  int friction;      /* 0: bonded (as without the entry), 1: Coulomb friction */
  double tan_delta;  /* tan of the interface friction angle */
  double adhesion;   /* Pa */
  double normal_lag; /* s: the time over which the strength follows the normal force */
} cfg_interface;

typedef struct cfg_stage {
  char name[CFG_NAME_MAX];
  double duration;      /* s, maximum duration */
  double gravity[2];    /* m/s^2 */
  cfg_accel body_accel; /* horizontal acceleration on every particle */
  cfg_accel base_accel; /* horizontal base motion of the fixed particles */
  cfg_damping damping;
  double damping_coefficient; /* 1/s, viscous damping */
  double ke_tolerance;        /* > 0: the stage ends when KE < tol * peak KE */
  double min_duration;        /* s, the KE criterion is not tested before this */
  int reset_displacement;     /* zero displacements and strains at stage start */
  double output_interval;     /* s between frames */
  double series_interval;     /* s between series records */
  double ramp;                /* s over which gravity and body_accel grow from 0 */
  int search;                 /* 1: a strength_reduction stage (lib/fos.c) */
  double search_range[2];     /* F searched in [lo, hi] */
  double search_tol;          /* to this bracket width */
} cfg_stage;

typedef struct cfg_monitor {
  char name[CFG_NAME_MAX];
  cfg_monitor_type type;
  int body;      /* index, -1 = all particles */
  int component; /* 0 x, 1 y */
  double point[2];
  double scale;    /* multiplies the value (e.g. -1 for "positive down") */
  double width;    /* m, reaction divided by it (1 = force per m) */
  int axis;        /* front: 0 x, 1 y */
  int sign;        /* front: +1 the front moves to +axis, -1 to -axis */
  double fraction; /* front: of the body's mass, in (0, 1] */
  double station;  /* m, surface_height: x of the column */
  double base;     /* m, surface_height: elevation the height is measured above */
} cfg_monitor;

/* The compliant (absorbing) base (lib/absorbing.h, docs/design.md section 2.21):
 * Lysmer-Kuhlemeyer dashpots of the half-space below the line y = y on the
 * lowest row of soil particles, fed the stages' base_acceleration as the
 * outcropping motion. */
typedef struct cfg_absorbing {
  int on;
  double y;       /* m, elevation of the base line */
  double density; /* kg/m^3 of the half-space */
  double vs, vp;  /* m/s, its S- and P-wave speeds */
} cfg_absorbing;

typedef struct cfg_case {
  int schema_version;
  char name[CFG_NAME_MAX];
  char *description;

  /* lattice and kernel */
  double dx;        /* m */
  double offset[2]; /* a lattice node; particles sit at offset + (i, j) dx */
  double h_over_dx;
  cfg_kernel kernel;

  /* numerics */
  cfg_density density;
  cfg_formulation formulation;
  double visc_zeta, visc_eta, visc_theta; /* Monaghan viscosity, paper eq. (29)-(32) */
  double art_stress;                      /* Gray-Monaghan-Swift epsilon; 0 = off */
  double art_stress_n;                    /* exponent n of f = W(r)/W(dx) */
  int gradient_correction;                /* Bonet-Lok corrected velocity gradient */
  int correction_quadratic;               /* the quadratic correction (consistent formulation) */
  double hourglass;                       /* coefficient of the zero-energy-mode damping; 0 = off */
  int front_friction;                     /* numerics.front "friction" (lib/front.c) */
  double cfl;                             /* dt = cfl h / max(c + |v|) */
  double dt;                              /* s; 0 = from the CFL condition */
  double max_speed_factor;                /* blow-up when |v| > factor * c_max */

  /* domain */
  int periodic_x;
  double period[2]; /* xmin, xmax of the periodic domain */
  int has_bounds;
  double bounds[4]; /* xmin ymin xmax ymax; particles leaving it stop the run */
  cfg_absorbing absorb;

  cfg_initial_stress initial_stress;
  double initial_stress_gravity[2]; /* gravity used for K0 stresses (m/s^2) */

  size_t nmaterials, nbodies, nstages, nmonitors;
  cfg_material *materials;
  cfg_body *bodies;
  cfg_stage *stages;
  cfg_monitor *monitors;
  size_t ninterfaces;
  cfg_interface interfaces[CFG_MAX_INTERFACES];

  int frames_float32;              /* store frames as float32 */
  double checkpoint_interval;      /* s of simulated time between checkpoints (0: none) */
  double checkpoint_wall_interval; /* s of wall time between checkpoints (0: none) */
  char *effective_json;            /* the case with defaults filled in */
  char *base_dir; /* directory of the case's relative file names; NULL: the current one */
} cfg_case;

/* Deep copy (NULL on out-of-memory); free with cfg_free. */
cfg_case *cfg_copy(const cfg_case *c);
void cfg_free(cfg_case *c);

/* Total duration of all stages, s. */
double cfg_end_time(const cfg_case *c);

/* Free the parameter block of m (m itself is not freed). */
void cfg_material_clear(cfg_material *m);

/* P-wave speed of a material, m/s: sqrt(E (1 - nu) / ((1 + nu)(1 - 2 nu) rho)). */
double cfg_wave_speed(const cfg_material *m);

/* Smoothing length h = h_over_dx * dx, m. */
double cfg_smoothing_length(const cfg_case *c);

/* The largest stable time step for a fixed dt (before velocities), s:
 * CFG_CFL_MAX * h / max wave speed. */
#define CFG_CFL_MAX 0.5
double cfg_stable_dt(const cfg_case *c);

#endif
