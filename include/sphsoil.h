/*
 * sphsoil.h -- the public API of libsphsoil.
 *
 * libsphsoil is a 2D plane-strain SPH solver for soil structures with
 * Mohr-Coulomb elasto-plasticity (Ono, Nishida & Kiyono 2006).  This header
 * is the whole API: anything not declared here is internal and may change.
 *
 * Conventions
 *  - SI units, tension positive.  Stress and strain tensors are passed as
 *    four numbers (xx, yy, zz, xy); strains are tensor components
 *    (eps_xy = gamma_xy / 2).
 *  - Every call that can fail returns sphsoil_status; SPHSOIL_OK is 0 and
 *    new codes are only ever appended.  A human-readable message naming the
 *    particle, field or value is kept on the handle (sphsoil_sim_errmsg,
 *    sphsoil_case_errmsg) or written to a caller buffer for constructors.
 *  - Ownership: a function that returns a new handle through an out
 *    argument gives the caller ownership; free it with the matching
 *    *_destroy / *_close, which accept NULL.  A constructor that fails
 *    frees what it built and sets *out to NULL.  Strings returned as
 *    const char * are owned by the handle and live until it is destroyed
 *    or the next call that changes it.
 *  - Thread safety: handles are not shared between threads, except that
 *    sphsoil_sim_request_stop and sphsoil_sim_progress may be called from
 *    any thread while another thread is inside sphsoil_sim_advance.
 *    Distinct handles are fully independent (there is no global state).
 *  - The library never prints, exits or aborts.
 */
#ifndef SPHSOIL_H
#define SPHSOIL_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#if defined(SPHSOIL_BUILDING) && defined(__GNUC__)
#define SPHSOIL_API __attribute__((visibility("default")))
#else
#define SPHSOIL_API
#endif

#define SPHSOIL_VERSION_MAJOR 0
#define SPHSOIL_VERSION_MINOR 1
#define SPHSOIL_VERSION_PATCH 0
/** MAJOR * 10000 + MINOR * 100 + PATCH */
#define SPHSOIL_VERSION_NUMBER                                                                     \
  (SPHSOIL_VERSION_MAJOR * 10000 + SPHSOIL_VERSION_MINOR * 100 + SPHSOIL_VERSION_PATCH)
#define SPHSOIL_VERSION_STRING "0.1.0"

/** The case schema version this library reads. */
#define SPHSOIL_SCHEMA_VERSION 1

typedef enum sphsoil_status {
  SPHSOIL_OK = 0,
  SPHSOIL_ERR_NOMEM = 1,     /**< out of memory */
  SPHSOIL_ERR_ARG = 2,       /**< invalid argument (NULL handle, bad name) */
  SPHSOIL_ERR_CASE = 3,      /**< the case failed validation */
  SPHSOIL_ERR_IO = 4,        /**< file could not be read or written */
  SPHSOIL_ERR_HDF5 = 5,      /**< the HDF5 library reported an error */
  SPHSOIL_ERR_UNSTABLE = 6,  /**< NaN, blow-up, particles leaving the domain */
  SPHSOIL_STOPPED = 7,       /**< sphsoil_sim_request_stop was honoured */
  SPHSOIL_ERR_STATE = 8,     /**< the call is not valid in this state */
  SPHSOIL_ERR_RANGE = 9,     /**< index or buffer size out of range */
  SPHSOIL_ERR_NOTFOUND = 10, /**< no field, series or frame of that name */
  SPHSOIL_ERR_MATERIAL = 11, /**< the constitutive update failed */
  SPHSOIL_ERR_INTERNAL = 12, /**< a bug: please report it */
  SPHSOIL_ERR_CUT_SHORT = 13 /**< a result file whose writer died before closing it */
} sphsoil_status;

/** Static text for a status code ("ok", "out of memory", ...). */
SPHSOIL_API const char *sphsoil_status_string(sphsoil_status status);
/** Run-time SPHSOIL_VERSION_NUMBER of the linked library. */
SPHSOIL_API int sphsoil_version_number(void);
/** Run-time SPHSOIL_VERSION_STRING of the linked library. */
SPHSOIL_API const char *sphsoil_version_string(void);
/** 1 when other work wants this machine's cores (the last minute's load
 *  average is half the online cores or more and another task is runnable
 *  now, in up to 5 readings 1 ms apart; or they cannot be read), else 0:
 *  the rule by which the sphsoil program and the bench choose passive OpenMP
 *  waits (docs/performance.md, "Loaded machines"). */
SPHSOIL_API int sphsoil_machine_busy(void);

/* ------------------------------------------------------------------------
 * Cases
 *
 * A case is a JSON document (docs/cases.md is its reference).  A case handle
 * holds the document, the list of validation errors, and, when valid, the
 * compiled configuration.  It can be built from JSON text, from a file, or
 * in code: start from sphsoil_case_new (an empty document) or from any JSON
 * text and set values by path with sphsoil_case_set_*, then validate.
 * ------------------------------------------------------------------------ */

typedef struct sphsoil_case sphsoil_case;

/**
 * Parse and validate JSON text (len bytes, need not be NUL-terminated).
 * Returns SPHSOIL_OK for a valid case; SPHSOIL_ERR_CASE for malformed JSON or
 * a case with validation errors, in which case *out is still a handle whose
 * error list says what is wrong (the caller destroys it).  Only on
 * SPHSOIL_ERR_NOMEM / SPHSOIL_ERR_ARG is *out NULL.
 * base_dir: directory that relative file names in the case (ground-motion
 * records) are resolved against; NULL means the current directory.
 */
SPHSOIL_API sphsoil_status sphsoil_case_from_json(const char *json, size_t len,
                                                  const char *base_dir, sphsoil_case **out);
/** Like sphsoil_case_from_json, reading the file at path (base_dir = its
 *  directory).  An unreadable file gives SPHSOIL_ERR_IO with a handle. */
SPHSOIL_API sphsoil_status sphsoil_case_from_file(const char *path, sphsoil_case **out);
/** An empty, not yet valid case document to fill in with the setters. */
SPHSOIL_API sphsoil_status sphsoil_case_new(sphsoil_case **out);
SPHSOIL_API void sphsoil_case_destroy(sphsoil_case *c);

/**
 * Set a value by JSON path, e.g. "materials[0].young" or "time.t_end";
 * objects and array elements on the way are created (an index may be at
 * most the current length).  Setting invalidates the case until the next
 * sphsoil_case_validate.  Returns SPHSOIL_ERR_ARG for a malformed path.
 */
SPHSOIL_API sphsoil_status sphsoil_case_set_number(sphsoil_case *c, const char *path, double value);
SPHSOIL_API sphsoil_status sphsoil_case_set_string(sphsoil_case *c, const char *path,
                                                   const char *value);
SPHSOIL_API sphsoil_status sphsoil_case_set_bool(sphsoil_case *c, const char *path, int value);
/** Set an array of n numbers (e.g. a point [x, y] or a flattened polygon
 *  is not allowed: use n = 2 per point with ".../points[i]"). */
SPHSOIL_API sphsoil_status sphsoil_case_set_array(sphsoil_case *c, const char *path,
                                                  const double *values, size_t n);
/** Re-validate after setters.  SPHSOIL_OK or SPHSOIL_ERR_CASE. */
SPHSOIL_API sphsoil_status sphsoil_case_validate(sphsoil_case *c);

/** 1 when the last parse/validate succeeded. */
SPHSOIL_API int sphsoil_case_is_valid(const sphsoil_case *c);
/** Number of validation errors (0 for a valid case). */
SPHSOIL_API size_t sphsoil_case_error_count(const sphsoil_case *c);
/**
 * Error i: *path gets the JSON path ("materials[1].poisson", "" for the
 * document) and *message the rule that was broken.  Either may be NULL.
 */
SPHSOIL_API sphsoil_status sphsoil_case_error(const sphsoil_case *c, size_t i, const char **path,
                                              const char **message);
/** All errors as "path: message" lines, or "" when valid. */
SPHSOIL_API const char *sphsoil_case_errmsg(const sphsoil_case *c);
/** The case as it will run, every default filled in, as JSON text. */
SPHSOIL_API const char *sphsoil_case_effective_json(const sphsoil_case *c);
/** A few lines saying what would run (bodies, particles, materials, stages,
 *  time step, steps), as printed by `sphsoil check`. */
SPHSOIL_API const char *sphsoil_case_summary(const sphsoil_case *c);
/** Case name ("" when unnamed). */
SPHSOIL_API const char *sphsoil_case_name(const sphsoil_case *c);
/** Particles the case generates (0 when invalid). */
SPHSOIL_API size_t sphsoil_case_particle_count(const sphsoil_case *c);
/** Estimated number of time steps at the initial time step (0 when invalid). */
SPHSOIL_API double sphsoil_case_estimated_steps(const sphsoil_case *c);
/** Total simulated time of all stages, s (0 when invalid). */
SPHSOIL_API double sphsoil_case_end_time(const sphsoil_case *c);
/** The case reference (every parameter, type, default, range, units, help)
 *  as Markdown; static text, the source of the README's reference. */
SPHSOIL_API const char *sphsoil_case_reference_markdown(void);

/* ------------------------------------------------------------------------
 * Simulations
 * ------------------------------------------------------------------------ */

typedef struct sphsoil_sim sphsoil_sim;

/**
 * Create a simulation from a valid case.  The case is copied: the caller may
 * destroy it at once.  Particles are generated, initial stresses set and the
 * first accelerations computed.  On failure *out is NULL and, when errbuf is
 * not NULL, a message is written there (at most errbuf_size bytes).
 */
SPHSOIL_API sphsoil_status sphsoil_sim_create(const sphsoil_case *c, sphsoil_sim **out,
                                              char *errbuf, size_t errbuf_size);
SPHSOIL_API void sphsoil_sim_destroy(sphsoil_sim *sim);
/** The message of the last failed call on this handle ("" if none). */
SPHSOIL_API const char *sphsoil_sim_errmsg(const sphsoil_sim *sim);

/**
 * OpenMP threads of this simulation: at most n (n >= 1), or n = 0 (the
 * default) one per 500 particles up to the online cores.  During a run the
 * simulation times 1 thread against n now and then and runs the faster, so
 * that threads on cores other processes hold do not slow it (results do not
 * depend on the threads; docs/performance.md "Threads").
 */
SPHSOIL_API sphsoil_status sphsoil_sim_set_threads(sphsoil_sim *sim, int n);

/**
 * Write results to an HDF5 file at path while running (frames at the case's
 * output interval, the series, the effective case) plus the XDMF sidecar
 * (path with ".h5" replaced by ".xmf").  Call before the first advance.  The
 * file stays valid if the run stops early: it records why it stopped.
 */
SPHSOIL_API sphsoil_status sphsoil_sim_open_output(sphsoil_sim *sim, const char *path);
/** Write the final frame (if not already written), the stop reason and the
 *  XDMF sidecar, and close the file.  Also done by sphsoil_sim_destroy. */
SPHSOIL_API sphsoil_status sphsoil_sim_close_output(sphsoil_sim *sim);

/**
 * Advance until the simulated time reaches t_target (s), max_steps steps
 * have been taken (max_steps <= 0: no limit), the case ends, or a stop is
 * requested.  Returns SPHSOIL_OK when it returned for one of the first three
 * reasons (see sphsoil_sim_finished), SPHSOIL_STOPPED after a stop request,
 * SPHSOIL_ERR_UNSTABLE when the run blew up (the state at detection is kept
 * and written as the last frame, so the file shows where it went wrong).  t_target beyond the end of the case is
 * clamped to the end of the case.
 */
SPHSOIL_API sphsoil_status sphsoil_sim_advance(sphsoil_sim *sim, double t_target, long max_steps);
/** Advance to the end of the case. */
SPHSOIL_API sphsoil_status sphsoil_sim_run(sphsoil_sim *sim);
/** 1 when the last stage has ended. */
SPHSOIL_API int sphsoil_sim_finished(const sphsoil_sim *sim);

/** Ask a running advance to return SPHSOIL_STOPPED after the current step.
 *  Safe to call from any thread or a signal handler. */
SPHSOIL_API void sphsoil_sim_request_stop(sphsoil_sim *sim);

typedef struct sphsoil_progress {
  double time;     /**< simulated time, s */
  double end_time; /**< end of the last stage, s */
  double fraction; /**< 0..1, by simulated time (stages ending early count as done) */
  double dt;       /**< current time step, s */
  long step;       /**< steps taken */
  int stage;       /**< current stage index */
  int nstages;
  double kinetic_energy; /**< J per m, soil particles */
  double wall_seconds;   /**< wall time spent in advance */
} sphsoil_progress;

/** Snapshot of the progress; safe from another thread during advance. */
SPHSOIL_API sphsoil_status sphsoil_sim_progress(const sphsoil_sim *sim, sphsoil_progress *p);

/**
 * Optional progress callback, called from inside advance at most every
 * interval_s wall seconds (and at stage ends).  A non-zero return requests
 * a stop.  NULL removes it.
 */
typedef int (*sphsoil_progress_fn)(const sphsoil_progress *p, void *user);
SPHSOIL_API sphsoil_status sphsoil_sim_set_progress_callback(sphsoil_sim *sim,
                                                             sphsoil_progress_fn fn, void *user,
                                                             double interval_s);

SPHSOIL_API double sphsoil_sim_time(const sphsoil_sim *sim);
SPHSOIL_API long sphsoil_sim_step(const sphsoil_sim *sim);
SPHSOIL_API double sphsoil_sim_dt(const sphsoil_sim *sim);
SPHSOIL_API size_t sphsoil_sim_particle_count(const sphsoil_sim *sim);

/**
 * Particle fields, in case order (the order particles were generated: bodies
 * in case order, each filled row by row from the bottom).  Names and
 * components: "position" 2, "velocity" 2, "displacement" 2, "stress" 4
 * (xx yy zz xy), "strain" 3 (accumulated xx yy xy), "density" 1, "mass" 1,
 * "plastic_strain" 1 (kappa), "shear_strain" 1 (max shear strain of the
 * accumulated strain), "material" 1, "kind" 1 (0 soil, 1 fixed,
 * 2 prescribed), "body" 1, "failed" 1 (1 once yielded).
 * Returns the component count, or 0 for an unknown name.
 */
SPHSOIL_API int sphsoil_field_components(const char *name);
/** Copy a field into out (n_values >= particles * components). */
SPHSOIL_API sphsoil_status sphsoil_sim_get_field(const sphsoil_sim *sim, const char *name,
                                                 double *out, size_t n_values);

/**
 * Overwrite a field from values in case order (n_values >= particles *
 * components), e.g. initial velocities or stresses computed elsewhere.
 * Settable: "velocity" (soil particles only; imposed particles keep their
 * prescribed motion), "stress", "plastic_strain".  The accelerations are
 * recomputed, so the next advance starts from the new state; the energy
 * bookkeeping restarts from it when no step has been taken yet.
 */
SPHSOIL_API sphsoil_status sphsoil_sim_set_field(sphsoil_sim *sim, const char *name,
                                                 const double *values, size_t n_values);

/** Recorded series (time, step, dt, energies, the case's monitors). */
SPHSOIL_API size_t sphsoil_sim_series_count(const sphsoil_sim *sim);
SPHSOIL_API const char *sphsoil_sim_series_name(const sphsoil_sim *sim, size_t i);
SPHSOIL_API size_t sphsoil_sim_series_length(const sphsoil_sim *sim);
/** Copy series name into out (n_values >= sphsoil_sim_series_length). */
SPHSOIL_API sphsoil_status sphsoil_sim_get_series(const sphsoil_sim *sim, const char *name,
                                                  double *out, size_t n_values);
/** Latest value of a series (NaN if none recorded yet). */
SPHSOIL_API sphsoil_status sphsoil_sim_series_last(const sphsoil_sim *sim, const char *name,
                                                   double *value);
/** Stages of the case (as many as in the case). */
SPHSOIL_API size_t sphsoil_sim_stage_count(const sphsoil_sim *sim);
/**
 * When stage i started and ended (s; NaN while it has not) and why it ended
 * ("reached its duration 5 s", "kinetic energy ... below ... x its peak ...
 * after 1.23 s"; "" while running).  Any pointer may be NULL.  The result
 * file holds the same as the JSON attribute "stages".
 */
SPHSOIL_API sphsoil_status sphsoil_sim_stage_info(const sphsoil_sim *sim, size_t i, double *t_start,
                                                  double *t_end, const char **end_reason);
/** Why the run stopped ("finished", "stopped", "unstable: ..."), "" while
 *  it can still go on. */
SPHSOIL_API const char *sphsoil_sim_stop_reason(const sphsoil_sim *sim);

/* ------------------------------------------------------------------------
 * Checkpoints and exact restart (docs/restart.md)
 *
 * A checkpoint holds the whole state the next step needs and the case; a
 * simulation created from it takes every later step bit for bit as the
 * run that wrote it (on any thread count), and can go on writing the same
 * result file.  Checkpoints are written atomically (a temporary file,
 * fsync, rename, fsync of the directory): a crash at any moment leaves the
 * previous one or the new one.  The case keys output.checkpoint_interval
 * (simulated s) and output.checkpoint_wall_interval (wall s) ask for them
 * next to the result file (sphsoil_checkpoint_default_path) when the
 * output is opened; a finished run removes its checkpoint when it closes
 * its output.
 * ------------------------------------------------------------------------ */

/** The checkpoint path that goes with a result file: ".h5" replaced by
 *  ".ckpt" (or ".ckpt" appended).  SPHSOIL_ERR_RANGE when size is too small. */
SPHSOIL_API sphsoil_status sphsoil_checkpoint_default_path(const char *result_path, char *buf,
                                                           size_t size);

/**
 * Write checkpoints to path (NULL: the default path of the open result
 * file) during advance, every interval s of simulated time and/or every
 * wall_interval s of wall time (0: not by that measure; both 0: none).  A
 * checkpoint is taken at the end of the first step, at or after the
 * interval, that ends with a locality reordering (every 100 steps), which
 * makes the restart exact by construction.  Replaces the case's settings.
 * A checkpoint that cannot be written stops the run: advance returns
 * SPHSOIL_ERR_IO, the stop reason says "error: ..." naming the file, and
 * the previous checkpoint is intact.
 */
SPHSOIL_API sphsoil_status sphsoil_sim_set_checkpoint(sphsoil_sim *sim, const char *path,
                                                      double interval, double wall_interval);
/** Write a checkpoint now (path NULL: the one set).  SPHSOIL_ERR_IO, with
 *  the message naming the file, when it cannot be written (the run can go
 *  on). */
SPHSOIL_API sphsoil_status sphsoil_sim_write_checkpoint(sphsoil_sim *sim, const char *path);

/**
 * Create a simulation from a checkpoint.  c: the case it was made from
 * (SPHSOIL_ERR_CASE when its effective JSON differs), or NULL to use the
 * case stored in the checkpoint.  A checkpoint cut short or damaged is
 * refused with SPHSOIL_ERR_IO and a message saying so.  The simulation
 * goes on checkpointing to path at the intervals it had.  Then call
 * sphsoil_sim_resume_output (not sphsoil_sim_open_output) to go on writing
 * results.
 */
SPHSOIL_API sphsoil_status sphsoil_sim_create_from_checkpoint(const char *path,
                                                              const sphsoil_case *c,
                                                              sphsoil_sim **out, char *errbuf,
                                                              size_t errbuf_size);
/**
 * Go on writing results after sphsoil_sim_create_from_checkpoint: the
 * result file `from` that the interrupted run wrote (NULL: none) gives the
 * frames up to the checkpoint, the checkpoint the series; they and the
 * frames to come go to path (NULL or equal to from: the same file, which
 * is replaced atomically once the copy is complete, so a crash during it
 * leaves the old one).  The frames and series of the finished file are
 * then bitwise those of an uninterrupted run.
 */
SPHSOIL_API sphsoil_status sphsoil_sim_resume_output(sphsoil_sim *sim, const char *from,
                                                     const char *path);
/** 1 when sim was created from a checkpoint, with its simulated time and
 *  step (either pointer may be NULL); 0 otherwise. */
SPHSOIL_API int sphsoil_sim_resumed_from(const sphsoil_sim *sim, double *time, long *step);

/* ------------------------------------------------------------------------
 * Results (HDF5 files written by sphsoil_sim_open_output)
 * ------------------------------------------------------------------------ */

typedef struct sphsoil_result sphsoil_result;

/**
 * Open a result file.  A file whose writer ended without closing it (the
 * run was killed, crashed or ran out of disk space: stop_reason still
 * "running" and no process writing it) gives SPHSOIL_ERR_CUT_SHORT with
 * the message saying so, and still a handle in *out that reads what was
 * written up to then (the caller closes it); a file shorter than its own
 * metadata gives SPHSOIL_ERR_CUT_SHORT and no handle.  A file being
 * written (by this process or another that holds HDF5's file lock) opens
 * with SPHSOIL_OK and stop_reason "running".
 */
SPHSOIL_API sphsoil_status sphsoil_result_open(const char *path, sphsoil_result **out, char *errbuf,
                                               size_t errbuf_size);
/** 1 when r was opened with SPHSOIL_ERR_CUT_SHORT. */
SPHSOIL_API int sphsoil_result_cut_short(const sphsoil_result *r);
SPHSOIL_API void sphsoil_result_close(sphsoil_result *r);
SPHSOIL_API const char *sphsoil_result_errmsg(const sphsoil_result *r);
/** The effective case JSON stored in the file. */
SPHSOIL_API const char *sphsoil_result_case_json(const sphsoil_result *r);
SPHSOIL_API const char *sphsoil_result_version(const sphsoil_result *r);
/** The stop reason attribute ("finished", "stopped", "unstable: ...",
 *  "running" for a file still being written). */
SPHSOIL_API const char *sphsoil_result_stop_reason(const sphsoil_result *r);
SPHSOIL_API size_t sphsoil_result_particle_count(const sphsoil_result *r);
SPHSOIL_API size_t sphsoil_result_frame_count(const sphsoil_result *r);
SPHSOIL_API sphsoil_status sphsoil_result_frame_time(const sphsoil_result *r, size_t frame,
                                                     double *time, long *step);
/** Read a frame dataset (the names of sphsoil_sim_get_field that a frame
 *  stores, docs/design.md section 5: position velocity displacement stress
 *  density plastic_strain shear_strain material kind). */
SPHSOIL_API sphsoil_status sphsoil_result_read_field(const sphsoil_result *r, size_t frame,
                                                     const char *name, double *out,
                                                     size_t n_values);
SPHSOIL_API size_t sphsoil_result_series_count(const sphsoil_result *r);
SPHSOIL_API const char *sphsoil_result_series_name(const sphsoil_result *r, size_t i);
SPHSOIL_API size_t sphsoil_result_series_length(const sphsoil_result *r);
SPHSOIL_API sphsoil_status sphsoil_result_read_series(const sphsoil_result *r, const char *name,
                                                      double *out, size_t n_values);

/* ------------------------------------------------------------------------
 * Single material point driver: the constitutive law without particles.
 * ------------------------------------------------------------------------ */

typedef struct sphsoil_point sphsoil_point;

/**
 * Create a material point from a material object in case syntax, e.g.
 * {"model": "mohr_coulomb", "young": 1e7, "poisson": 0.3, "density": 1800,
 *  "cohesion": 1e4, "friction_angle": 30, "dilatancy_angle": 15}.
 * The stress starts at zero.
 */
SPHSOIL_API sphsoil_status sphsoil_point_create(const char *material_json, sphsoil_point **out,
                                                char *errbuf, size_t errbuf_size);
SPHSOIL_API void sphsoil_point_destroy(sphsoil_point *p);
SPHSOIL_API const char *sphsoil_point_errmsg(const sphsoil_point *p);
SPHSOIL_API sphsoil_status sphsoil_point_set_stress(sphsoil_point *p, const double sigma[4]);
SPHSOIL_API sphsoil_status sphsoil_point_get_stress(const sphsoil_point *p, double sigma[4]);
/** Accumulated strain (xx yy zz xy), plastic strain tensor, kappa. */
SPHSOIL_API sphsoil_status sphsoil_point_get_strain(const sphsoil_point *p, double eps[4],
                                                    double eps_plastic[4], double *kappa);
/** Yield function value f at the current stress (Pa; 0 for elastic). */
SPHSOIL_API double sphsoil_point_yield(const sphsoil_point *p);

/**
 * One increment with mixed control.  For each component k (xx yy zz xy):
 * stress_controlled[k] == 0: the strain increment deps[k] is imposed;
 * otherwise the stress component is driven to target_sigma[k] and its strain
 * increment solved for.  stress_controlled may be NULL (all strain).
 * sigma_out (may be NULL) gets the new stress.
 */
SPHSOIL_API sphsoil_status sphsoil_point_step(sphsoil_point *p, const double deps[4],
                                              const int stress_controlled[4],
                                              const double target_sigma[4], double sigma_out[4]);

/* ------------------------------------------------------------------------
 * Earthquake engineering: Newmark's rigid-block sliding displacement
 * ------------------------------------------------------------------------ */

/**
 * Newmark (1965) sliding displacement of a rigid block with yield
 * acceleration yield_acceleration (k_y, m/s^2, >= 0) under the driving
 * acceleration record (t[i], a[i]), i < n (s, m/s^2; n >= 1, times
 * non-decreasing, equal consecutive times a jump).  One-directional
 * sliding: a[i] is the acceleration that drives the block in its sliding
 * direction (a body-force record toward the slope's toe as it is; a base
 * acceleration toward the toe with its sign changed); the block slides
 * while its relative velocity is positive or a > k_y, decelerating by
 * k_y - a, and never slides back.  The record is linear between its points
 * and 0 outside its span; the integration is exact for it.
 * displacement (may be NULL) gets the displacement at each t[i] (m);
 * final_displacement (may be NULL) the permanent displacement once the
 * block has stopped after the record.  Bad input gives SPHSOIL_ERR_ARG and
 * a message naming the point and the rule in errbuf (may be NULL).  No
 * handle, no state: thread-safe.  docs/design.md section 2.19.
 */
SPHSOIL_API sphsoil_status sphsoil_newmark(const double *t, const double *a, size_t n,
                                           double yield_acceleration, double *displacement,
                                           double *final_displacement, char *errbuf,
                                           size_t errbuf_size);

/**
 * Add the Newmark displacement of a finished run to its result file: the
 * series "newmark_displacement" (m, beside the run's own series, same
 * times) for a block of yield acceleration yield_acceleration (m/s^2, > 0,
 * e.g. from SPHSOIL_SEARCH_ACCELERATION) sliding toward direction (+1: +x,
 * -1: -x) under the x acceleration the run's soil felt (gravity_x plus the
 * stages' body accelerations, with their ramps), and the root attribute
 * "newmark" (JSON: yield_acceleration, direction, displacement_at_end,
 * permanent_displacement once the block has stopped).  Run again, it
 * replaces both.  base_dir resolves record files named by the stored case
 * (NULL: the current directory).  A case with a base motion gives
 * SPHSOIL_ERR_CASE.  docs/results.md.
 */
SPHSOIL_API sphsoil_status sphsoil_result_add_newmark(const char *path, double yield_acceleration,
                                                      int direction, const char *base_dir,
                                                      char *errbuf, size_t errbuf_size);

/* ------------------------------------------------------------------------
 * Failure searches: the factor of safety by strength reduction and the
 * yield acceleration (docs/design.md section 2.20)
 *
 * A search runs a case again and again ("trials") with one parameter p
 * changed, and bisects for the p at which the body first fails:
 *  - SPHSOIL_SEARCH_STRENGTH: p = F, the factor of safety; every material
 *    with a c-phi strength gets c / F, c_r / F, sigma_t / F,
 *    tan(phi) / F and tan(psi) / F (so psi_F <= phi_F);
 *  - SPHSOIL_SEARCH_ACCELERATION: p = k_y (m/s^2), the yield acceleration;
 *    every stage gets a constant horizontal body acceleration
 *    direction * k, added to its gravity's x component (the case may have
 *    no acceleration of its own).
 * A trial fails when a stage with until.kinetic_energy_ratio reaches its
 * duration before its kinetic energy falls below that fraction of its
 * peak (the body has not come to rest within the stated time); the case
 * must have such a stage.  The trials are p = lo (must settle), p = hi
 * (must fail), then midpoints until the bracket [stable, failed] is at
 * most the tolerance wide.  A trial that blows up is an error.
 * Iterate: sphsoil_fos_step runs one trial; sphsoil_fos_run all of them.
 * With an output path the result file of the lowest failing trial is kept
 * there (its frames show the mechanism: plastic_strain, displacement),
 * with the root attributes "factor_of_safety" or "yield_acceleration"
 * (float64, the bracket's midpoint; only when bracketed) and "search"
 * (JSON: criterion, reduction, range, tolerance, outcome, every trial)
 * added when the search ends.
 * The search copies what it needs of the case: the caller may destroy it.
 * A case with a stage of type "strength_reduction" carries its search: the
 * range and tolerance are that stage's, the trials run the stages up to it
 * (the criterion is its settling), and the stages after it are the run-out:
 * sphsoil_fos_run_out runs the lowest failing trial again (bit for bit)
 * and on through them with its reduced strength into the output file.
 * The yield-acceleration search of such a case runs the same trials
 * (without the run-out), with its own range and tolerance.
 * Such a case is not a plain simulation: sphsoil_sim_create refuses it.
 * ------------------------------------------------------------------------ */

typedef struct sphsoil_fos sphsoil_fos;

typedef enum sphsoil_search_kind {
  SPHSOIL_SEARCH_STRENGTH = 0,    /**< factor of safety F by strength reduction */
  SPHSOIL_SEARCH_ACCELERATION = 1 /**< yield acceleration k_y, m/s^2 */
} sphsoil_search_kind;

/**
 * A search over a valid case.  Defaults: strength range [0.5, 4],
 * tolerance 0.01; acceleration range [0, 9.80665] m/s^2, tolerance
 * 0.05 m/s^2, direction -1 (toward -x); 1 thread; no output.  A case
 * without a settling stage, without a strength to reduce, or (acceleration)
 * with an acceleration of its own gives SPHSOIL_ERR_CASE and a message
 * naming the JSON path in errbuf.
 */
SPHSOIL_API sphsoil_status sphsoil_fos_create(const sphsoil_case *c, sphsoil_search_kind kind,
                                              sphsoil_fos **out, char *errbuf, size_t errbuf_size);
SPHSOIL_API void sphsoil_fos_destroy(sphsoil_fos *f);
SPHSOIL_API const char *sphsoil_fos_errmsg(const sphsoil_fos *f);
/** Search range [lo, hi] (strength: 0 < lo < hi; acceleration: 0 <= lo <
 *  hi).  Before the first trial only (else SPHSOIL_ERR_STATE). */
SPHSOIL_API sphsoil_status sphsoil_fos_set_range(sphsoil_fos *f, double lo, double hi);
/** The search ends when failed - stable <= tolerance (> 0). */
SPHSOIL_API sphsoil_status sphsoil_fos_set_tolerance(sphsoil_fos *f, double tolerance);
/** Acceleration search: +1 pushes toward +x, -1 toward -x. */
SPHSOIL_API sphsoil_status sphsoil_fos_set_direction(sphsoil_fos *f, int direction);
SPHSOIL_API sphsoil_status sphsoil_fos_set_threads(sphsoil_fos *f, int n);
/** Keep the lowest failing trial's result at path (NULL: none); the
 *  trials are written to "<path>.trial.h5" meanwhile. */
SPHSOIL_API sphsoil_status sphsoil_fos_set_output(sphsoil_fos *f, const char *path);
/** Run the next trial (SPHSOIL_OK and nothing to do once done). */
SPHSOIL_API sphsoil_status sphsoil_fos_step(sphsoil_fos *f);
/** Run trials until the search ends, then the run-out when the case has
 *  one and the search has an output file. */
SPHSOIL_API sphsoil_status sphsoil_fos_run(sphsoil_fos *f);
/** 1 when the case's strength_reduction stage has stages after it. */
SPHSOIL_API int sphsoil_fos_has_run_out(const sphsoil_fos *f);
/** After a bracketed search with an output file: the whole case at the
 *  lowest failing F into it (its root attribute "search" then has
 *  "run_out"); SPHSOIL_OK and nothing done without a run-out or when done. */
SPHSOIL_API sphsoil_status sphsoil_fos_run_out(sphsoil_fos *f);
/** The index of the case's strength_reduction stage, -1 when it has none
 *  (or the case is not valid). */
SPHSOIL_API int sphsoil_case_search_stage(const sphsoil_case *c);
/** 1 when the search has ended (bracketed, or out of the range). */
SPHSOIL_API int sphsoil_fos_done(const sphsoil_fos *f);
/** Stop the running trial (SPHSOIL_STOPPED); any thread or a signal handler. */
SPHSOIL_API void sphsoil_fos_request_stop(sphsoil_fos *f);
SPHSOIL_API size_t sphsoil_fos_trial_count(const sphsoil_fos *f);
/** Trial i: its parameter, whether it failed, its wall time and how its
 *  settling stages ended (owned by f).  Any pointer may be NULL. */
SPHSOIL_API sphsoil_status sphsoil_fos_trial(const sphsoil_fos *f, size_t i, double *value,
                                             int *failed, double *wall_seconds,
                                             const char **stages);
/**
 * The result: *value the midpoint of the bracket, *stable the largest
 * settled and *failed the smallest failed parameter (NaN when none).
 * SPHSOIL_ERR_STATE before the end; SPHSOIL_ERR_RANGE when the lower end
 * already fails or the upper end settles (the message says which).
 */
SPHSOIL_API sphsoil_status sphsoil_fos_result(sphsoil_fos *f, double *value, double *stable,
                                              double *failed);
/**
 * The duration check of a bracketed search: the lowest failing trial again
 * with the duration of every settling stage (until.kinetic_energy_ratio)
 * multiplied by factor (> 1).  A trial near the limit creeps before it
 * comes to rest, ever longer the nearer it is, so the value found grows
 * with the stated time: *still_fails 0 says that the lowest failing trial
 * settles when given longer, the value is then a lower bound and the
 * settling stages should be longer.  With an output file its root
 * attribute "search" gets "duration_check".  SPHSOIL_ERR_STATE before the
 * search has bracketed the value.
 */
SPHSOIL_API sphsoil_status sphsoil_fos_check_duration(sphsoil_fos *f, double factor,
                                                      int *still_fails);
/** The duration check's trial: its parameter, factor, whether it failed,
 *  wall time and how its settling stages ended (owned by f); any pointer
 *  may be NULL.  SPHSOIL_ERR_STATE when it has not run. */
SPHSOIL_API sphsoil_status sphsoil_fos_duration_check(const sphsoil_fos *f, double *value,
                                                      double *factor, int *failed,
                                                      double *wall_seconds, const char **stages);

/* ------------------------------------------------------------------------
 * The field table: every name sphsoil_sim_get_field knows, with its units
 * and meaning.  Static data: thread-safe, no handle needed.
 * ------------------------------------------------------------------------ */

/** Number of particle fields (sphsoil_field_name(0 .. count - 1)). */
SPHSOIL_API size_t sphsoil_field_count(void);
/** Name of field i ("position", "stress", ...), NULL when i >= count.
 *  The fields a result frame stores come first, in the file's order. */
SPHSOIL_API const char *sphsoil_field_name(size_t i);
/** SI units of a field ("m", "Pa", "kg/m^3", "1" for a pure number or an
 *  index), NULL for an unknown name.  The frame datasets of a result carry
 *  the same text as their attribute "units". */
SPHSOIL_API const char *sphsoil_field_units(const char *name);
/** One-line description of a field ("xx yy zz xy, tension positive"), NULL
 *  for an unknown name; a frame dataset's attribute "description". */
SPHSOIL_API const char *sphsoil_field_description(const char *name);
/** Name of component k of a field with two or more components ("x", "y";
 *  "xx", "yy", "zz", "xy" for stress); NULL for a scalar field, an unknown
 *  name or k out of range. */
SPHSOIL_API const char *sphsoil_field_component_name(const char *name, int k);
/** 1 when every frame of a result stores the field (so that
 *  sphsoil_result_read_field reads it), 0 otherwise. */
SPHSOIL_API int sphsoil_field_stored(const char *name);
/** 1 when sphsoil_sim_set_field accepts the field, 0 otherwise. */
SPHSOIL_API int sphsoil_field_settable(const char *name);

/* ------------------------------------------------------------------------
 * Units and meaning of the recorded series
 * ------------------------------------------------------------------------ */

/**
 * SI units of series i of a simulation ("s", "J/m", "m", "N/m", "Pa",
 * "m^3/m", "1" for a pure number or a count); NULL when i is out of range.
 * The built-in series have fixed units; a monitor's follow from its type
 * and options (a reaction is a force per m of thickness, "N/m", and a
 * stress, "Pa", when divided by a width other than 1 m); a monitor's
 * scale does not change them.  Static text, valid for the life of sim.
 */
SPHSOIL_API const char *sphsoil_sim_series_units(const sphsoil_sim *sim, size_t i);
/** One-line description of series i ("simulated time", "mean
 *  displacement of a body, one component", ...); NULL out of range. */
SPHSOIL_API const char *sphsoil_sim_series_description(const sphsoil_sim *sim, size_t i);
/**
 * Units of series i of a result file: its dataset's attribute "units", as
 * sphsoil_sim_series_units gave it when the file was written; "" when the
 * dataset has none (files written before libsphsoil recorded them);
 * NULL when i is out of range.  Owned by r.
 */
SPHSOIL_API const char *sphsoil_result_series_units(const sphsoil_result *r, size_t i);
/** The attribute "description" of series i ("" when missing, NULL out of
 *  range).  Owned by r. */
SPHSOIL_API const char *sphsoil_result_series_description(const sphsoil_result *r, size_t i);

/* ------------------------------------------------------------------------
 * Run-time queries for language bindings (the Python package, python/)
 * ------------------------------------------------------------------------ */

/** Run-time SPHSOIL_SCHEMA_VERSION of the linked library: the case schema
 *  version it reads.  A binding checks it on load, as it checks
 *  sphsoil_version_number. */
SPHSOIL_API int sphsoil_schema_version(void);

/* ---- end of the binding queries ---- */

#ifdef __cplusplus
}
#endif
#endif /* SPHSOIL_H */
