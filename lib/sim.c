/*
 * sim.c -- the simulation handle: creation from a case, the run loop with
 * stages, series and frames, and the public accessors.
 */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "absorbing.h"
#include "case.h"
#include "checkpoint.h"
#include "fields.h"
#include "geometry.h"
#include "series.h"
#include "sim.h"
#include "contact.h"
#include "walls.h"
#include "bigmem.h"
#include "xdmf.h"

#define TIME_EPS 1e-9 /* relative to dt: times closer than this coincide */

static double wall_now(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* ---- initial state ---------------------------------------------------- */

typedef struct col_key {
  long col;
  double y;
  size_t a;
} col_key;

static int col_cmp(const void *pa, const void *pb)
{
  const col_key *x = pa, *y = pb;
  if (x->col != y->col)
    return x->col < y->col ? -1 : 1;
  if (x->y != y->y)
    return x->y > y->y ? -1 : 1; /* top first */
  return x->a < y->a ? -1 : (x->a > y->a);
}

/* K0 stresses: sigma_v from the weight of the column above each particle
 * (lattice columns), sigma_h = K0 sigma_v, K0 = nu/(1-nu) by default
 * (Jaky's elastic value for a laterally confined layer). */
static int init_k0(sphsoil_sim *s, const geom_particles *g)
{
  particles *p = &s->p;
  const double dx = s->cfg->dx;
  const double gy = -s->cfg->initial_stress_gravity[1];
  col_key *keys = malloc((p->n ? p->n : 1) * sizeof *keys);
  if (!keys)
    return -1;
  for (size_t a = 0; a < p->n; a++) {
    keys[a].col = lround((p->pos[2 * a] - s->cfg->offset[0]) / dx);
    keys[a].y = p->pos[2 * a + 1];
    keys[a].a = a;
  }
  qsort(keys, p->n, sizeof *keys, col_cmp);
  double load = 0.0;
  for (size_t i = 0; i < p->n; i++) {
    if (i == 0 || keys[i].col != keys[i - 1].col)
      load = 0.0;
    const size_t a = keys[i].a;
    const mat_params *mp = &s->mats[p->mat[a]];
    const double height = g->volume[a] / dx;
    const double w = mp->rho0 * gy * height;
    const double sv = -(load + 0.5 * w);
    load += w;
    const double k0 = mp->k0 >= 0 ? mp->k0 : mp->poisson / (1.0 - mp->poisson);
    p->sig[4 * a + 0] = k0 * sv;
    p->sig[4 * a + 1] = sv;
    p->sig[4 * a + 2] = k0 * sv;
    p->sig[4 * a + 3] = 0.0;
  }
  free(keys);
  return 0;
}

/* Reorder particles by cell for memory locality. */
static int sim_reorder(sphsoil_sim *s)
{
  particles *p = &s->p;
  if (p->n < 2)
    return 0;
  double t0 = timers_now();
  s->timers.reorders++;
  uint32_t *perm = malloc(p->n * sizeof *perm);
  if (!perm)
    return -1;
  if (nbr_cell_order(p->pos, p->n, s->k.support, s->max_cells, perm) == 0) {
    if (particles_permute(p, perm)) {
      free(perm);
      return -1;
    }
    for (size_t a = 0; a < p->n; a++)
      s->inv_id[p->id[a]] = (uint32_t)a;
    s->nbr.valid = 0; /* indices changed: rebuild */
  }
  free(perm);
  timers_lap(&s->timers, PH_REORDER, &t0);
  return 0;
}

static void stage_begin(sphsoil_sim *s)
{
  const cfg_stage *st = &s->cfg->stages[s->stage];
  particles *p = &s->p;
  s->stage_t0 = s->t;
  s->stages[s->stage].t_start = s->t;
  s->stages[s->stage].step_start = s->step;
  s->stage_ke_peak = 0.0;
  s->prev_ke = 0.0;
  if (st->reset_displacement) {
    memset(p->disp, 0, 2 * p->n * sizeof *p->disp);
    memset(p->eps, 0, 3 * p->n * sizeof *p->eps);
    monitors_reset(s);
  }
  s->next_series_t = s->t;
  s->next_frame_t = s->t;
}

static double sim_choose_dt(sphsoil_sim *s, double vmax, int *too_big)
{
  const double lim = s->cfg->cfl * s->k.h / (s->c_max + vmax);
  *too_big = 0;
  if (s->cfg->dt > 0.0) {
    const double hard = CFG_CFL_MAX * s->k.h / (s->c_max + vmax);
    if (s->cfg->dt > hard)
      *too_big = 1;
    return s->cfg->dt;
  }
  return lim;
}

sphsoil_status sphsoil_sim_create(const sphsoil_case *c, sphsoil_sim **out, char *errbuf,
                                  size_t errbuf_size)
{
#define FAIL(code, ...)                                                                            \
  do {                                                                                             \
    if (errbuf && errbuf_size)                                                                     \
      snprintf(errbuf, errbuf_size, __VA_ARGS__);                                                  \
    sphsoil_sim_destroy(s);                                                                        \
    geom_free(&g);                                                                                 \
    return (code);                                                                                 \
  } while (0)
  sphsoil_sim *s = NULL;
  geom_particles g;
  memset(&g, 0, sizeof g);
  if (!out)
    return SPHSOIL_ERR_ARG;
  *out = NULL;
  if (!c)
    FAIL(SPHSOIL_ERR_ARG, "case is NULL");
  const cfg_case *cc = case_config(c);
  if (!cc)
    FAIL(SPHSOIL_ERR_CASE, "the case is not valid: %s", sphsoil_case_errmsg(c));
  for (size_t i = 0; i < cc->nstages; i++)
    if (cc->stages[i].search)
      FAIL(SPHSOIL_ERR_CASE,
           "stages[%zu]: a strength_reduction stage is run by the factor-of-safety search "
           "(sphsoil_fos_*, `sphsoil run`), not as a plain simulation",
           i);
  s = calloc(1, sizeof *s);
  if (!s)
    FAIL(SPHSOIL_ERR_NOMEM, "out of memory");
  nbr_init(&s->nbr);
  s->nthreads = 1; /* par_threads_for the particles, below */
  s->omp_min_heavy = SIM_OMP_MIN_HEAVY;
  s->omp_min_light = SIM_OMP_MIN_LIGHT;
  s->dynamic_min = SIM_DYNAMIC_MIN;
  s->nbr.omp_min = SIM_OMP_MIN_LIGHT;
  s->lanes = pair_lanes_level();
  s->check_step = -1;
  s->reorder_every = 100;
  s->progress_interval = 1.0;
  s->ckpt_from_step = -1;
  s->cfg = cfg_copy(cc);
  if (!s->cfg)
    FAIL(SPHSOIL_ERR_NOMEM, "out of memory copying the case");
  const cfg_case *cf = s->cfg;
  s->stages = calloc(cf->nstages, sizeof *s->stages);
  if (!s->stages)
    FAIL(SPHSOIL_ERR_NOMEM, "out of memory");
  for (size_t i = 0; i < cf->nstages; i++)
    s->stages[i].t_start = s->stages[i].t_end = NAN;
  s->mats = mat_prepare(cf->materials, cf->nmaterials, cf->dx); /* one block, free() */
  if (!s->mats)
    FAIL(SPHSOIL_ERR_NOMEM, "out of memory");
  s->c_max = 0.0;
  for (size_t m = 0; m < cf->nmaterials; m++)
    if (s->mats[m].wave_speed > s->c_max)
      s->c_max = s->mats[m].wave_speed;
  kernel_init(&s->k, cf->kernel, cfg_smoothing_length(cf));
  s->nbr_skin = SIM_NBR_SKIN_OVER_DX * cf->dx;
  s->nbr.keep_w = cf->art_stress > 0.0;
  s->per.on = cf->periodic_x;
  s->per.xmin = cf->period[0];
  s->per.xmax = cf->period[1];
  s->end_time = cfg_end_time(cf);

  char err[512];
  if (geom_fill(cf, 0, &g, err, sizeof err))
    FAIL(SPHSOIL_ERR_NOMEM, "%s", err);
  if (particles_alloc(&s->p, g.n, cf->art_stress > 0.0))
    FAIL(SPHSOIL_ERR_NOMEM, "out of memory for %zu particles", g.n);
  const size_t n = g.n;
  s->work = bigmem_calloc(4 * (n ? n : 1), sizeof *s->work);
  s->parts = calloc(5 * par_nblocks(n) + 1, sizeof *s->parts); /* mech_forces_then: 5 */
  s->inv_id = calloc(n ? n : 1, sizeof *s->inv_id);
  s->body_vel = calloc(cf->nbodies ? cf->nbodies : 1, sizeof *s->body_vel);
  s->body_uniform = calloc(cf->nbodies ? cf->nbodies : 1, sizeof *s->body_uniform);
  if (!s->work || !s->parts || !s->inv_id || !s->body_vel || !s->body_uniform)
    FAIL(SPHSOIL_ERR_NOMEM, "out of memory for %zu particles", n);
  s->max_cells = 16 * n + 4096;
  particles *p = &s->p;
  for (size_t a = 0; a < n; a++) {
    const cfg_body *b = &cf->bodies[g.body[a]];
    const mat_params *mp = &s->mats[b->material];
    p->pos[2 * a] = g.pos[2 * a];
    p->pos[2 * a + 1] = g.pos[2 * a + 1];
    p->mass[a] = mp->rho0 * g.volume[a];
    p->rho[a] = mp->rho0;
    p->vol[a] = g.volume[a];
    p->cs[a] = mp->wave_speed;
    p->mat[a] = b->material;
    p->body[a] = g.body[a];
    p->kind[a] = (uint8_t)b->kind;
    p->constraint[a] = (uint8_t)(b->kind == KIND_SOIL ? b->constraint : CONSTRAINT_NONE);
    p->wall[a] = (uint8_t)(b->kind == KIND_SOIL ? WALL_MATERIAL : b->wall);
    p->id[a] = (uint32_t)a;
    s->inv_id[a] = (uint32_t)a;
    if (b->kind == KIND_SOIL) {
      double vx = b->initial_velocity[0], vy = b->initial_velocity[1];
      if (b->profile == 1) {
        /* first bending mode of a clamped-free plate (Gray et al. 2001) */
        const double k = b->profile_k, L = b->profile_length;
        const double x = p->pos[2 * a] - b->profile_x0;
        const double M = sin(k * L) + sinh(k * L), N = cos(k * L) + cosh(k * L);
        const double Q = 2.0 * (cos(k * L) * sinh(k * L) - sin(k * L) * cosh(k * L));
        vy += b->profile_amplitude *
              (M * (cos(k * x) - cosh(k * x)) - N * (sin(k * x) - sinh(k * x))) / Q;
      }
      p->vel[2 * a] = vx;
      p->vel[2 * a + 1] = vy;
    }
  }
  s->cs_uniform = 1;
  for (size_t a = 1; a < n; a++)
    s->cs_uniform &= p->cs[a] == p->cs[0];
  s->any_constraint = 0;
  for (size_t a = 0; a < n; a++)
    s->any_constraint |= p->constraint[a] != CONSTRAINT_NONE;
  double *bb = s->bbox0;
  bb[0] = bb[1] = HUGE_VAL;
  bb[2] = bb[3] = -HUGE_VAL;
  for (size_t a = 0; a < n; a++) {
    bb[0] = fmin(bb[0], p->pos[2 * a]);
    bb[1] = fmin(bb[1], p->pos[2 * a + 1]);
    bb[2] = fmax(bb[2], p->pos[2 * a]);
    bb[3] = fmax(bb[3], p->pos[2 * a + 1]);
  }
  if (cf->initial_stress == INITIAL_STRESS_K0 && init_k0(s, &g))
    FAIL(SPHSOIL_ERR_NOMEM, "out of memory");
  geom_free(&g);
  if (sim_reorder(s))
    FAIL(SPHSOIL_ERR_NOMEM, "out of memory");
  absorb_init(s);
  s->stage = 0;
  stage_begin(s);
  if (loads_base_prepare(s))
    FAIL(SPHSOIL_ERR_NOMEM, "out of memory for the base motion table");
  for (size_t a = 0; a < n; a++) {
    if (p->kind[a] != KIND_SOIL) {
      const loads_vel v = loads_imposed_velocity(s, 0.0, 0.0, a);
      p->vel[2 * a] = v.x;
      p->vel[2 * a + 1] = v.y;
    }
  }
  if (walls_init(s) || contact_init(s))
    FAIL(SPHSOIL_ERR_NOMEM, "out of memory");
  double sw;
  long bad;
  s->nthreads = par_threads_for(s->p.n);
  int rc = integ_rates(s, 0.0, &sw, &bad);
  if (rc != SPHSOIL_OK)
    FAIL((sphsoil_status)rc, "%s", s->errmsg);
  integ_total_accel(s, 0.0);
  if (monitors_init(s))
    FAIL(SPHSOIL_ERR_NOMEM, "out of memory");
  s->energy.ke0 = sim_kinetic_energy(s);
  s->energy.se0 = sim_strain_energy(s);
  int too_big;
  double v0 = 0.0;
  for (size_t a = 0; a < n; a++)
    v0 = fmax(v0, hypot(p->vel[2 * a], p->vel[2 * a + 1]));
  s->dt = sim_choose_dt(s, v0, &too_big);
  if (too_big)
    FAIL(SPHSOIL_ERR_CASE,
         "numerics.dt: %.6g s is above the stable limit %.6g s (%.2g h / max(c + |v|))", cf->dt,
         CFG_CFL_MAX * s->k.h / (s->c_max + v0), CFG_CFL_MAX);
  if (monitors_record(s))
    FAIL(SPHSOIL_ERR_NOMEM, "out of memory");
  s->last_series_step = 0;
  s->next_series_t = s->stage_t0 + cf->stages[0].series_interval;
  *out = s;
  return SPHSOIL_OK;
#undef FAIL
}

/* ---- output ---------------------------------------------------------- */

static int write_frame_untimed(sphsoil_sim *s);

/* Output is timed (PH_OUTPUT) so that its share of a run can be measured. */
static int write_frame(sphsoil_sim *s)
{
  double t0 = timers_now();
  const int rc = write_frame_untimed(s);
  timers_lap(&s->timers, PH_OUTPUT, &t0);
  return rc;
}

static int write_frame_untimed(sphsoil_sim *s)
{
  if (!s->out)
    return 0;
  const particles *p = &s->p;
  const size_t n = p->n;
  if (!s->frame_buf) {
    s->frame_buf = malloc((field_frame_width() * n + 1) * sizeof *s->frame_buf);
    if (!s->frame_buf) {
      sim_set_error(s, "out of memory for a frame of %zu particles", n);
      return -1;
    }
  }
  double *v = s->frame_buf;
  for (size_t i = 0; i < field_count; i++)
    if (field_table[i].flags & FIELD_STORED) {
      field_get(&field_table[i], p, v);
      v += (size_t)field_table[i].components * n;
    }
  h5out_frame f = {s->t, s->step, s->stage, n, s->frame_buf};
  char err[512];
  if (h5out_write_frame(s->out, &f, err, sizeof err) || h5out_flush(s->out, err, sizeof err)) {
    sim_set_error(s, "%s", err);
    /* the run cannot go on without its output (a full disk, say) */
    snprintf(s->stop_reason, sizeof s->stop_reason, "error: %s", err);
    return -1;
  }
  s->last_frame_step = s->step;
  return 0;
}

static int record_series_untimed(sphsoil_sim *s);

static int record_series(sphsoil_sim *s)
{
  double t0 = timers_now();
  const int rc = record_series_untimed(s);
  timers_lap(&s->timers, PH_OUTPUT, &t0);
  return rc;
}

static int record_series_untimed(sphsoil_sim *s)
{
  if (monitors_record(s)) {
    sim_set_error(s, "out of memory recording series");
    return -1;
  }
  s->last_series_step = s->step;
  if (s->out) {
    char err[512];
    const series_store *ss = &s->series;
    if (h5out_append_series(s->out, ss->data + (ss->nrows - 1) * ss->ncols, err, sizeof err)) {
      sim_set_error(s, "%s", err);
      snprintf(s->stop_reason, sizeof s->stop_reason, "error: %s", err);
      return -1;
    }
  }
  return 0;
}

/* The status of a failed record_series, write_frame or stage_end: the
 * output's (the stop reason says "error: ..."), else out of memory. */
static sphsoil_status output_failure(const sphsoil_sim *s)
{
  return strncmp(s->stop_reason, "error", 5) == 0 ? SPHSOIL_ERR_HDF5 : SPHSOIL_ERR_NOMEM;
}

/* Create the result file at path with the series so far; resumed: no
 * frame yet (the caller copies the earlier ones), else the first frame. */
static sphsoil_status open_output_at(sphsoil_sim *s, const char *path, int resumed)
{
  if (s->out) {
    sim_set_error(s, "output is already open (%s)", s->out_path);
    return SPHSOIL_ERR_STATE;
  }
  char err[1024];
  const series_store *ss = &s->series;
  const char **units = malloc(2 * (ss->ncols + 1) * sizeof *units), **descr = units + ss->ncols + 1;
  if (!units) {
    sim_set_error(s, "out of memory");
    return SPHSOIL_ERR_NOMEM;
  }
  for (size_t i = 0; i < ss->ncols; i++) {
    units[i] = series_units(s->cfg, i);
    descr[i] = series_description(s->cfg, i);
  }
  const int rc = h5out_open(&s->out, path, SPHSOIL_VERSION_STRING, s->cfg->effective_json, s->p.n,
                            ss->ncols, (const char *const *)ss->names, units, descr,
                            s->cfg->frames_float32, err, sizeof err);
  free(units);
  if (rc) {
    s->out = NULL;
    sim_set_error(s, "%s", err);
    return SPHSOIL_ERR_HDF5;
  }
  free(s->out_path);
  s->out_path = malloc(strlen(path) + 1);
  if (s->out_path)
    strcpy(s->out_path, path);
  for (size_t r = 0; r < ss->nrows; r++)
    if (h5out_append_series(s->out, ss->data + r * ss->ncols, err, sizeof err)) {
      sim_set_error(s, "%s", err);
      return SPHSOIL_ERR_HDF5;
    }
  if (resumed)
    return SPHSOIL_OK;
  {
    /* A checkpoint of an earlier run of this name belongs to the frames
     * the truncated file no longer has. */
    char ck[4096];
    if (sphsoil_checkpoint_default_path(path, ck, sizeof ck) == SPHSOIL_OK)
      remove(ck);
  }
  if (write_frame(s))
    return SPHSOIL_ERR_HDF5;
  s->next_frame_t = s->stage_t0 + s->cfg->stages[s->stage].output_interval;
  if (s->t > s->stage_t0)
    s->next_frame_t = s->t + s->cfg->stages[s->stage].output_interval;
  return SPHSOIL_OK;
}

sphsoil_status sphsoil_sim_open_output(sphsoil_sim *s, const char *path)
{
  if (!s || !path)
    return SPHSOIL_ERR_ARG;
  sphsoil_status st = open_output_at(s, path, 0);
  if (st == SPHSOIL_OK && !s->ckpt_path &&
      (s->cfg->checkpoint_interval > 0.0 || s->cfg->checkpoint_wall_interval > 0.0))
    st = sphsoil_sim_set_checkpoint(s, NULL, s->cfg->checkpoint_interval,
                                    s->cfg->checkpoint_wall_interval);
  return st;
}

/* ---- checkpoints (lib/checkpoint.c, docs/restart.md) ------------------- */

sphsoil_status sphsoil_checkpoint_default_path(const char *result_path, char *buf, size_t size)
{
  if (!result_path || !buf || !size)
    return SPHSOIL_ERR_ARG;
  size_t l = strlen(result_path);
  if (l >= 3 && strcmp(result_path + l - 3, ".h5") == 0)
    l -= 3;
  if ((size_t)snprintf(buf, size, "%.*s.ckpt", (int)l, result_path) >= size)
    return SPHSOIL_ERR_RANGE;
  return SPHSOIL_OK;
}

sphsoil_status sphsoil_sim_set_checkpoint(sphsoil_sim *s, const char *path, double interval,
                                          double wall_interval)
{
  if (!s)
    return SPHSOIL_ERR_ARG;
  if (!(interval >= 0.0) || !(wall_interval >= 0.0) || !isfinite(interval) ||
      !isfinite(wall_interval)) {
    sim_set_error(s, "checkpoint intervals must be finite and >= 0, got %g s and %g s", interval,
                  wall_interval);
    return SPHSOIL_ERR_ARG;
  }
  char def[4096];
  if (!path) {
    if (!s->out_path) {
      sim_set_error(s, "no checkpoint path given and no result file open to put it next to");
      return SPHSOIL_ERR_STATE;
    }
    if (sphsoil_checkpoint_default_path(s->out_path, def, sizeof def) != SPHSOIL_OK) {
      sim_set_error(s, "result path too long");
      return SPHSOIL_ERR_RANGE;
    }
    path = def;
  }
  char *p = malloc(strlen(path) + 1);
  if (!p) {
    sim_set_error(s, "out of memory");
    return SPHSOIL_ERR_NOMEM;
  }
  strcpy(p, path);
  free(s->ckpt_path);
  s->ckpt_path = p;
  s->ckpt_every = interval;
  s->ckpt_every_wall = wall_interval;
  s->ckpt_next_t = s->t + interval;
  s->ckpt_last_wall = 0.0;
  return SPHSOIL_OK;
}

/* Write a checkpoint now: the result file synced first, so that it holds
 * every frame the checkpoint counts.  Returns 0, or -1 with the error and
 * the stop reason set. */
static int sim_checkpoint(sphsoil_sim *s, const char *path)
{
  const double w0 = wall_now();
  char err[900];
  int rc = s->out ? h5out_sync(s->out, err, sizeof err) : 0;
  if (rc == 0)
    rc = ckpt_write(s, path, 0, err, sizeof err);
  if (rc) {
    sim_set_error(s, "%s", err);
    snprintf(s->stop_reason, sizeof s->stop_reason, "error: %s", err);
    return -1;
  }
  const double w1 = wall_now();
  s->ckpt_count++;
  s->ckpt_seconds += w1 - w0;
  s->ckpt_last_wall = w1;
  return 0;
}

sphsoil_status sphsoil_sim_write_checkpoint(sphsoil_sim *s, const char *path)
{
  if (!s)
    return SPHSOIL_ERR_ARG;
  if (!path)
    path = s->ckpt_path;
  if (!path) {
    sim_set_error(s, "no checkpoint path (sphsoil_sim_set_checkpoint)");
    return SPHSOIL_ERR_STATE;
  }
  /* The list is dropped as the reordering before a periodic checkpoint
   * drops it, so that this run and one resumed from here build the same. */
  s->nbr.valid = 0;
  const int rc = sim_checkpoint(s, path);
  if (rc == 0)
    return SPHSOIL_OK;
  s->stop_reason[0] = '\0'; /* asked for by the caller: the run itself goes on */
  return SPHSOIL_ERR_IO;
}

/* Due at this step: the end of a step after a locality reordering (the
 * neighbour list is then rebuilt in any case, checkpoint.c), once the
 * simulated or the wall interval has passed. */
static int ckpt_due(sphsoil_sim *s)
{
  if (!s->ckpt_path || s->finished)
    return 0;
  if (s->reorder_every > 0 && s->step % s->reorder_every != 0)
    return 0;
  if (s->ckpt_every > 0.0 && s->t >= s->ckpt_next_t)
    return 1;
  if (s->ckpt_every_wall > 0.0) {
    const double now = wall_now();
    if (s->ckpt_last_wall == 0.0)
      s->ckpt_last_wall = now;
    return now - s->ckpt_last_wall >= s->ckpt_every_wall;
  }
  return 0;
}

sphsoil_status sphsoil_sim_create_from_checkpoint(const char *path, const sphsoil_case *c,
                                                  sphsoil_sim **out, char *errbuf,
                                                  size_t errbuf_size)
{
  char err[1024];
  ckpt_file *f = NULL;
  sphsoil_case *own = NULL;
  sphsoil_sim *s = NULL;
  sphsoil_status st = SPHSOIL_OK;
  if (!out || !path)
    return SPHSOIL_ERR_ARG;
  *out = NULL;
  err[0] = '\0';
  if (ckpt_read(path, &f, err, sizeof err)) {
    st = SPHSOIL_ERR_IO;
    goto done;
  }
  if (!c) {
    const char *bd = ckpt_base_dir(f);
    st = sphsoil_case_from_json(ckpt_case_json(f), strlen(ckpt_case_json(f)), bd[0] ? bd : NULL,
                                &own);
    if (st != SPHSOIL_OK) {
      snprintf(err, sizeof err, "the case stored in checkpoint %s is not valid: %s", path,
               own ? sphsoil_case_errmsg(own) : "out of memory");
      goto done;
    }
    c = own;
  } else if (!case_config(c) || strcmp(case_config(c)->effective_json, ckpt_case_json(f)) != 0) {
    snprintf(err, sizeof err,
             "the case differs from the one checkpoint %s was made from (compare "
             "sphsoil_case_effective_json with the case stored in it)",
             path);
    st = SPHSOIL_ERR_CASE;
    goto done;
  }
  st = sphsoil_sim_create(c, &s, err, sizeof err);
  if (st != SPHSOIL_OK)
    goto done;
  if (ckpt_apply(s, f, err, sizeof err)) {
    st = SPHSOIL_ERR_IO;
    goto done;
  }
  /* go on checkpointing to the same file at the same intervals */
  s->ckpt_path = malloc(strlen(path) + 1);
  if (!s->ckpt_path) {
    snprintf(err, sizeof err, "out of memory");
    st = SPHSOIL_ERR_NOMEM;
    goto done;
  }
  strcpy(s->ckpt_path, path);
  if (!(s->ckpt_every > 0.0) && !(s->ckpt_every_wall > 0.0)) {
    free(s->ckpt_path);
    s->ckpt_path = NULL;
  }
done:
  if (st != SPHSOIL_OK) {
    if (errbuf && errbuf_size)
      snprintf(errbuf, errbuf_size, "%s", err);
    sphsoil_sim_destroy(s);
    s = NULL;
  }
  ckpt_free(f);
  sphsoil_case_destroy(own);
  *out = s;
  return st;
}

sphsoil_status sphsoil_sim_resume_output(sphsoil_sim *s, const char *from, const char *path)
{
  if (!s)
    return SPHSOIL_ERR_ARG;
  if (s->ckpt_from_step < 0) {
    sim_set_error(s, "the simulation was not made from a checkpoint: use sphsoil_sim_open_output");
    return SPHSOIL_ERR_STATE;
  }
  if (!path)
    path = from;
  if (!path)
    return SPHSOIL_ERR_ARG;
  char *tmp = malloc(strlen(path) + 12);
  if (!tmp)
    return SPHSOIL_ERR_NOMEM;
  sprintf(tmp, "%s.resume.tmp", path);
  sphsoil_status st = open_output_at(s, tmp, 1);
  char err[1024];
  if (st == SPHSOIL_OK && from &&
      h5out_copy_frames(s->out, from, s->ckpt_from_frames, s->step, err, sizeof err)) {
    sim_set_error(s, "%s", err);
    st = SPHSOIL_ERR_IO;
  }
  if (st == SPHSOIL_OK && h5out_rename(s->out, path, err, sizeof err)) {
    sim_set_error(s, "%s", err);
    st = SPHSOIL_ERR_IO;
  }
  if (st != SPHSOIL_OK && s->out) {
    h5out_close(s->out, "error", err, sizeof err);
    s->out = NULL;
    remove(tmp);
    char *xmf = xdmf_path(tmp); /* the sidecar h5out_close wrote for it */
    if (xmf)
      remove(xmf);
    free(xmf);
  }
  free(tmp);
  if (st == SPHSOIL_OK) {
    free(s->out_path);
    s->out_path = malloc(strlen(path) + 1);
    if (s->out_path)
      strcpy(s->out_path, path);
  }
  return st;
}

int sphsoil_sim_resumed_from(const sphsoil_sim *s, double *time, long *step)
{
  if (!s || s->ckpt_from_step < 0)
    return 0;
  if (time)
    *time = s->ckpt_from_t;
  if (step)
    *step = s->ckpt_from_step;
  return 1;
}

/* The stage log as JSON (caller frees), for the result file. */
static char *stages_json(const sphsoil_sim *s)
{
  size_t cap = 256 + s->cfg->nstages * 512, len = 0;
  char *b = malloc(cap);
  if (!b)
    return NULL;
  len += (size_t)snprintf(b + len, cap - len, "[");
  for (size_t i = 0; i < s->cfg->nstages; i++) {
    const stage_log *lg = &s->stages[i];
    char st[64], en[64];
    if (isnan(lg->t_start))
      snprintf(st, sizeof st, "null");
    else
      snprintf(st, sizeof st, "%.17g", lg->t_start);
    if (isnan(lg->t_end))
      snprintf(en, sizeof en, "null");
    else
      snprintf(en, sizeof en, "%.17g", lg->t_end);
    len += (size_t)snprintf(b + len, cap - len,
                            "%s{\"name\": \"%s\", \"start\": %s, \"end\": %s, \"steps\": %ld, "
                            "\"end_reason\": \"%s\"}",
                            i ? ", " : "", s->cfg->stages[i].name, st, en,
                            isnan(lg->t_end) ? 0 : lg->step_end - lg->step_start,
                            isnan(lg->t_end) ? "not ended" : lg->reason);
  }
  snprintf(b + len, cap - len, "]");
  return b;
}

size_t sphsoil_sim_stage_count(const sphsoil_sim *s)
{
  return s ? s->cfg->nstages : 0;
}

sphsoil_status sphsoil_sim_stage_info(const sphsoil_sim *s, size_t i, double *t_start,
                                      double *t_end, const char **end_reason)
{
  if (!s)
    return SPHSOIL_ERR_ARG;
  if (i >= s->cfg->nstages)
    return SPHSOIL_ERR_RANGE;
  const stage_log *lg = &s->stages[i];
  if (t_start)
    *t_start = lg->t_start;
  if (t_end)
    *t_end = lg->t_end;
  if (end_reason)
    *end_reason = isnan(lg->t_end) ? "" : lg->reason;
  return SPHSOIL_OK;
}

sphsoil_status sphsoil_sim_close_output(sphsoil_sim *s)
{
  if (!s)
    return SPHSOIL_ERR_ARG;
  if (!s->out)
    return SPHSOIL_OK;
  int rc = 0;
  if (s->last_series_step != s->step)
    rc |= record_series(s);
  if (s->last_frame_step != s->step)
    rc |= write_frame(s);
  char err[512];
  char *stages = stages_json(s);
  if (!stages || h5out_set_root_attr(s->out, "stages", stages, err, sizeof err))
    rc = -1;
  free(stages);
  const char *why = s->stop_reason[0] ? s->stop_reason : (s->finished ? "finished" : "stopped");
  if (h5out_close(s->out, why, err, sizeof err)) {
    sim_set_error(s, "%s", err);
    rc = -1;
  }
  s->out = NULL;
  /* a finished run has nothing to resume: its checkpoint would only be stale */
  if (rc == 0 && s->finished && s->ckpt_path)
    remove(s->ckpt_path);
  return rc ? SPHSOIL_ERR_HDF5 : SPHSOIL_OK;
}

/* ---- running ----------------------------------------------------------- */

static void publish_progress(sphsoil_sim *s)
{
  s->prog_time = s->t;
  s->prog_dt = s->dt;
  s->prog_step = s->step;
  s->prog_stage = s->stage;
}

/* End the current stage: record, write, move on.  Returns 0 or -1. */
static int stage_end(sphsoil_sim *s, int by_energy)
{
  stage_log *lg = &s->stages[s->stage];
  const cfg_stage *cs = &s->cfg->stages[s->stage];
  lg->t_end = s->t;
  lg->step_end = s->step;
  lg->ke_end = s->prog_ke;
  lg->settled = by_energy;
  if (by_energy)
    snprintf(lg->reason, sizeof lg->reason,
             "kinetic energy %.3g J/m below %.3g x its peak %.3g J/m after %.6g s", s->prog_ke,
             cs->ke_tolerance, s->stage_ke_peak, s->t - s->stage_t0);
  else
    snprintf(lg->reason, sizeof lg->reason, "reached its duration %.6g s", cs->duration);
  if (s->last_series_step != s->step && record_series(s))
    return -1;
  if (s->out && s->last_frame_step != s->step && write_frame(s))
    return -1;
  if ((size_t)s->stage + 1 >= s->cfg->nstages) {
    s->finished = 1;
    snprintf(s->stop_reason, sizeof s->stop_reason, "finished");
    return 0;
  }
  s->stage++;
  stage_begin(s);
  if (loads_base_prepare(s)) {
    sim_set_error(s, "out of memory for the base motion table");
    return -1;
  }
  integ_total_accel(s, 0.0);
  /* the stage's first state is recorded under the new stage index */
  const cfg_stage *st = &s->cfg->stages[s->stage];
  if (record_series(s))
    return -1;
  s->next_series_t = s->t + st->series_interval;
  s->next_frame_t = s->t + st->output_interval;
  return 0;
}

sphsoil_status sphsoil_sim_advance(sphsoil_sim *s, double t_target, long max_steps)
{
  if (!s)
    return SPHSOIL_ERR_ARG;
  if (s->stop_reason[0] &&
      (strncmp(s->stop_reason, "unstable", 8) == 0 || strncmp(s->stop_reason, "error", 5) == 0)) {
    sim_set_error(s, "the run has stopped: %s", s->stop_reason);
    return SPHSOIL_ERR_STATE;
  }
  const double w0 = wall_now();
  long taken = 0;
  sphsoil_status st = SPHSOIL_OK;
  s->errmsg[0] = '\0';
  if (s->stop_reason[0] && strcmp(s->stop_reason, "stopped") == 0)
    s->stop_reason[0] = '\0';
  while (!s->finished) {
    if (s->t >= t_target - TIME_EPS * s->dt)
      break;
    if (max_steps > 0 && taken >= max_steps)
      break;
    if (s->stop_requested) {
      s->stop_requested = 0;
      snprintf(s->stop_reason, sizeof s->stop_reason, "stopped");
      st = SPHSOIL_STOPPED;
      break;
    }
    const cfg_stage *sg = &s->cfg->stages[s->stage];
    const double t_end_stage = s->stage_t0 + sg->duration;
    double vmax;
    int rc = integ_check(s, &vmax);
    if (rc != SPHSOIL_OK) {
      st = (sphsoil_status)rc;
      break;
    }
    int too_big;
    double dt = sim_choose_dt(s, vmax, &too_big);
    if (too_big) {
      snprintf(s->stop_reason, sizeof s->stop_reason,
               "unstable: numerics.dt %.6g s is above the stable limit %.6g s at t = %.6g s "
               "(max speed %.6g m/s)",
               s->cfg->dt, CFG_CFL_MAX * s->k.h / (s->c_max + vmax), s->t, vmax);
      sim_set_error(s, "%s", s->stop_reason);
      st = SPHSOIL_ERR_UNSTABLE;
      break;
    }
    /* land exactly on the end of the stage */
    if (s->t + dt > t_end_stage - TIME_EPS * dt)
      dt = t_end_stage - s->t;
    s->dt = dt;
    /* the team: at most the caller's threads, measured (parallel.h) */
    const int tmax = s->threads_max > 0 ? s->threads_max : par_threads_for(s->p.n);
    if (s->team.max != tmax || s->team.fixed != s->threads_fixed) {
      par_team_init(&s->team, tmax, s->threads_fixed);
      /* beside another busy process the team starts on one thread and
       * probes the others, instead of the other way round */
      if (tmax > 1 && !s->threads_fixed && sphsoil_machine_busy())
        s->team.cur = 1;
    }
    s->nthreads = !s->calib.on                      ? par_team_threads(&s->team)
                  : s->p.n < CALIB_ONE_THREAD_BELOW ? 1
                                                    : tmax;
    if (!s->calib.ready) /* the variant measured on this problem (calibrate.h) */
      calib_init(&s->calib, s->lanes, s->p.n, s->p.n < CALIB_ONE_THREAD_BELOW ? 1 : tmax);
    s->lanes = calib_level(&s->calib);
    const double ts0 = wall_now();
    const long rebuilds0 = s->timers.rebuilds;
    rc = integ_step(s, dt);
    if (!s->calib.on) /* the team is measured once the variant is chosen */
      par_team_after(&s->team, wall_now() - ts0, s->timers.rebuilds != rebuilds0);
    calib_after_step(&s->calib, &s->timers);
    taken++;
    if (rc == SPHSOIL_OK)
      rc = integ_check(s, &vmax);
    if (rc != SPHSOIL_OK) {
      st = (sphsoil_status)rc;
      break;
    }
    publish_progress(s);
    const double tol = TIME_EPS * dt;
    int end = s->t >= t_end_stage - tol, by_energy = 0;
    if (!end && sg->ke_tolerance > 0.0 && s->t - s->stage_t0 >= sg->min_duration &&
        s->stage_ke_peak > 0.0 && s->prog_ke < sg->ke_tolerance * s->stage_ke_peak)
      end = by_energy = 1;
    if (s->t >= s->next_series_t - tol) {
      if (record_series(s)) {
        st = output_failure(s);
        break;
      }
      while (s->next_series_t <= s->t + tol)
        s->next_series_t += sg->series_interval;
    }
    if (s->out && s->t >= s->next_frame_t - tol) {
      if (write_frame(s)) {
        st = SPHSOIL_ERR_HDF5;
        break;
      }
      while (s->next_frame_t <= s->t + tol)
        s->next_frame_t += sg->output_interval;
    }
    if (end && stage_end(s, by_energy)) {
      st = output_failure(s);
      break;
    }
    if (s->reorder_every > 0 && s->step % s->reorder_every == 0 && sim_reorder(s)) {
      sim_set_error(s, "out of memory reordering particles");
      st = SPHSOIL_ERR_NOMEM;
      break;
    }
    if (ckpt_due(s)) {
      /* the next one is due from here on: set before writing, so the
       * checkpoint holds it */
      if (s->ckpt_every > 0.0)
        while (s->ckpt_next_t <= s->t)
          s->ckpt_next_t += s->ckpt_every;
      /* the reordering has dropped the list (unless it could not bin the
       * particles): the next step rebuilds it here as in a resumed run */
      s->nbr.valid = 0;
      if (sim_checkpoint(s, s->ckpt_path)) {
        st = SPHSOIL_ERR_IO;
        break;
      }
    }
    if (s->progress_fn) {
      const double now = wall_now();
      if (now - s->progress_last_wall >= s->progress_interval || end) {
        s->progress_last_wall = now;
        s->wall_in_advance += now - w0;
        sphsoil_progress pr;
        sphsoil_sim_progress(s, &pr);
        s->wall_in_advance -= now - w0;
        if (s->progress_fn(&pr, s->progress_user))
          s->stop_requested = 1;
      }
    }
  }
  publish_progress(s);
  s->wall_in_advance += wall_now() - w0;
  if (st == SPHSOIL_ERR_UNSTABLE && s->out) {
    /* keep what was computed: the failing state is the last frame */
    record_series(s);
    write_frame(s);
  }
  return st;
}

sphsoil_status sphsoil_sim_run(sphsoil_sim *s)
{
  if (!s)
    return SPHSOIL_ERR_ARG;
  return sphsoil_sim_advance(s, HUGE_VAL, 0);
}

int sphsoil_sim_finished(const sphsoil_sim *s)
{
  return s ? s->finished : 0;
}

void sphsoil_sim_request_stop(sphsoil_sim *s)
{
  if (s)
    s->stop_requested = 1;
}

sphsoil_status sphsoil_sim_progress(const sphsoil_sim *s, sphsoil_progress *pr)
{
  if (!s || !pr)
    return SPHSOIL_ERR_ARG;
  memset(pr, 0, sizeof *pr);
  pr->time = s->prog_time;
  pr->end_time = s->end_time;
  pr->dt = s->prog_dt;
  pr->step = s->prog_step;
  pr->stage = s->prog_stage;
  pr->nstages = (int)s->cfg->nstages;
  pr->kinetic_energy = s->prog_ke;
  pr->wall_seconds = s->wall_in_advance;
  /* fraction by stage: completed stages count whole */
  double done = 0.0;
  const int stg = pr->stage;
  for (int i = 0; i < stg && (size_t)i < s->cfg->nstages; i++)
    done += s->cfg->stages[i].duration;
  double in_stage = pr->time - s->stage_t0;
  if (in_stage < 0)
    in_stage = 0;
  done += in_stage;
  pr->fraction = s->finished ? 1.0 : (s->end_time > 0 ? done / s->end_time : 0.0);
  if (pr->fraction > 1.0)
    pr->fraction = 1.0;
  return SPHSOIL_OK;
}

sphsoil_status sphsoil_sim_set_progress_callback(sphsoil_sim *s, sphsoil_progress_fn fn, void *user,
                                                 double interval_s)
{
  if (!s || interval_s < 0 || interval_s != interval_s)
    return SPHSOIL_ERR_ARG;
  s->progress_fn = fn;
  s->progress_user = user;
  s->progress_interval = interval_s;
  return SPHSOIL_OK;
}

sphsoil_status sphsoil_sim_set_threads(sphsoil_sim *s, int n)
{
  if (!s)
    return SPHSOIL_ERR_ARG;
  if (n < 0) {
    sim_set_error(s, "threads: must be >= 1 (or 0: by the particle count), got %d", n);
    return SPHSOIL_ERR_ARG;
  }
  s->threads_max = n;
  s->nthreads = n > 0 ? n : par_threads_for(s->p.n);
  return SPHSOIL_OK;
}

void sphsoil_sim_destroy(sphsoil_sim *s)
{
  if (!s)
    return;
  if (s->out)
    sphsoil_sim_close_output(s);
  particles_free(&s->p);
  nbr_free(&s->nbr);
  for (size_t i = 0; i < s->series.ncols; i++)
    free(s->series.names ? s->series.names[i] : NULL);
  free(s->series.names);
  free(s->series.data);
  free(s->mats);
  free(s->work);
  free(s->wall_buf);
  free(s->ct_sep);
  free(s->ct_cell);
  free(s->parts);
  free(s->inv_id);
  free(s->frame_buf);
  free(s->frame_ibuf);
  free(s->base_vel_table);
  free(s->body_vel);
  free(s->body_uniform);
  free(s->monitor_point);
  free(s->monitor_v0);
  free(s->out_path);
  free(s->ckpt_path);
  free(s->stages);
  cfg_free(s->cfg);
  free(s);
}

const char *sphsoil_sim_errmsg(const sphsoil_sim *s)
{
  return s ? s->errmsg : "sim is NULL";
}

double sphsoil_sim_time(const sphsoil_sim *s)
{
  return s ? s->t : 0.0;
}

long sphsoil_sim_step(const sphsoil_sim *s)
{
  return s ? s->step : 0;
}

double sphsoil_sim_dt(const sphsoil_sim *s)
{
  return s ? s->dt : 0.0;
}

size_t sphsoil_sim_particle_count(const sphsoil_sim *s)
{
  return s ? s->p.n : 0;
}

const char *sphsoil_sim_stop_reason(const sphsoil_sim *s)
{
  return s ? s->stop_reason : "";
}

/* ---- fields and series -------------------------------------------------- */

sphsoil_status sphsoil_sim_get_field(const sphsoil_sim *s, const char *name, double *out,
                                     size_t n_values)
{
  if (!s || !name || !out)
    return SPHSOIL_ERR_ARG;
  const field_def *f = field_find(name);
  if (!f)
    return SPHSOIL_ERR_NOTFOUND;
  if (n_values < (size_t)f->components * s->p.n)
    return SPHSOIL_ERR_RANGE;
  field_get(f, &s->p, out);
  return SPHSOIL_OK;
}

size_t sphsoil_sim_series_count(const sphsoil_sim *s)
{
  return s ? s->series.ncols : 0;
}

const char *sphsoil_sim_series_name(const sphsoil_sim *s, size_t i)
{
  if (!s || i >= s->series.ncols)
    return NULL;
  return s->series.names[i];
}

const char *sphsoil_sim_series_units(const sphsoil_sim *s, size_t i)
{
  return s ? series_units(s->cfg, i) : NULL;
}

const char *sphsoil_sim_series_description(const sphsoil_sim *s, size_t i)
{
  return s ? series_description(s->cfg, i) : NULL;
}

size_t sphsoil_sim_series_length(const sphsoil_sim *s)
{
  return s ? s->series.nrows : 0;
}

static long series_col(const sphsoil_sim *s, const char *name)
{
  for (size_t i = 0; i < s->series.ncols; i++)
    if (strcmp(s->series.names[i], name) == 0)
      return (long)i;
  return -1;
}

sphsoil_status sphsoil_sim_get_series(const sphsoil_sim *s, const char *name, double *out,
                                      size_t n_values)
{
  if (!s || !name || !out)
    return SPHSOIL_ERR_ARG;
  const long c = series_col(s, name);
  if (c < 0)
    return SPHSOIL_ERR_NOTFOUND;
  const series_store *ss = &s->series;
  if (n_values < ss->nrows)
    return SPHSOIL_ERR_RANGE;
  for (size_t r = 0; r < ss->nrows; r++)
    out[r] = ss->data[r * ss->ncols + (size_t)c];
  return SPHSOIL_OK;
}

sphsoil_status sphsoil_sim_series_last(const sphsoil_sim *s, const char *name, double *value)
{
  if (!s || !name || !value)
    return SPHSOIL_ERR_ARG;
  const long c = series_col(s, name);
  if (c < 0)
    return SPHSOIL_ERR_NOTFOUND;
  const series_store *ss = &s->series;
  *value = ss->nrows ? ss->data[(ss->nrows - 1) * ss->ncols + (size_t)c] : NAN;
  return SPHSOIL_OK;
}

sphsoil_status sphsoil_sim_set_field(sphsoil_sim *s, const char *name, const double *values,
                                     size_t n_values)
{
  if (!s || !name || !values)
    return SPHSOIL_ERR_ARG;
  if (s->out && s->step == 0) {
    sim_set_error(s, "set initial fields before sphsoil_sim_open_output, so that the first "
                     "frame shows them");
    return SPHSOIL_ERR_STATE;
  }
  particles *p = &s->p;
  const field_def *f = field_find(name);
  if (!f || !(f->flags & FIELD_SETTABLE)) {
    char list[256];
    field_list(FIELD_SETTABLE, list, sizeof list);
    sim_set_error(s, "field '%s' cannot be set (settable: %s)", name, list);
    return f ? SPHSOIL_ERR_ARG : SPHSOIL_ERR_NOTFOUND;
  }
  const size_t k = (size_t)f->components;
  if (n_values < k * p->n) {
    sim_set_error(s, "set_field '%s': %zu values given, %zu needed", name, n_values, k * p->n);
    return SPHSOIL_ERR_RANGE;
  }
  for (size_t i = 0; i < k * p->n; i++)
    if (!isfinite(values[i])) {
      sim_set_error(s, "set_field '%s': value %zu (particle %zu) is not finite", name, i, i / k);
      return SPHSOIL_ERR_ARG;
    }
  field_set(f, p, values);
  s->state_serial++; /* integ_check must look again */
  double sw;
  long bad;
  int rc = integ_rates(s, 0.0, &sw, &bad);
  if (rc != SPHSOIL_OK)
    return (sphsoil_status)rc;
  integ_total_accel(s, s->t - s->stage_t0);
  if (s->step == 0) {
    s->energy.ke0 = sim_kinetic_energy(s);
    s->energy.se0 = sim_strain_energy(s);
    s->series.nrows = 0;
    if (monitors_record(s))
      return SPHSOIL_ERR_NOMEM;
  }
  return SPHSOIL_OK;
}
