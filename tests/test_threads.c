/*
 * test_threads.c -- results do not depend on the thread count, on the
 * neighbour-list skin or on the SIMD path: the same case on 1 and 2
 * threads (static and dynamic schedules), with the list rebuilt every step, and with the one-lane
 * pair sweeps (the portable C instance of lib/pair_sweep.h, all that a SIMD=0 build has) gives the
 * same bits in every field and every series; slow
 * loading takes a small skin and keeps the bits of a list without one.  The cases have more than 5000 particles, so that every parallel
 * loop of the solver runs on both threads, yield (Mohr-Coulomb with K0
 * stresses below the active limit), move across cells (neighbour-list
 * rebuilds) and run past a locality reordering (100 steps).
 */
#include <check.h>
#include <math.h>
#include <omp.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sim.h"
#include "testutil.h"

/* A 75 x 70 Mohr-Coulomb block on a 3-row base (5475 particles), the
 * block sliding at 1.7 m/s, K0 = 0.23.  The second variant is periodic in
 * x, with continuity density, the Wendland kernel, artificial stress and
 * the plain gradient: the sweeps' copy with the flags as variables (W kept
 * per entry, in the lane layout too) instead of a constant-folded one. */
static const char block_case[] =
    "{\"schema_version\": 1, \"name\": \"threads\","
    " \"lattice\": {\"dx\": 0.02}, \"kernel\": \"%s\","
    " \"numerics\": {\"density\": \"%s\", \"gradient_correction\": %s,"
    "   \"artificial_stress\": {\"epsilon\": %g}},"
    " %s"
    " \"initial_stress\": {\"type\": \"k0\"},"
    " \"materials\": [{\"name\": \"m\", \"model\": \"mohr_coulomb\", \"density\": 1900,"
    "   \"young\": 2.1e7, \"poisson\": 0.3, \"cohesion\": 350, \"friction_angle\": 31,"
    "   \"dilatancy_angle\": 7, \"k0\": 0.23}],"
    " \"bodies\": [{\"name\": \"block\", \"material\": \"m\", \"initial_velocity\": [1.7, 0],"
    "    \"shape\": {\"type\": \"rectangle\", \"min\": [-0.01, -0.01], \"max\": [1.49, 1.39]}},"
    "   {\"name\": \"base\", \"material\": \"m\", \"kind\": \"fixed\","
    "    \"shape\": {\"type\": \"rectangle\", \"min\": [-0.01, -0.07], \"max\": [1.49, -0.01]}}],"
    " \"monitors\": [{\"name\": \"settlement\", \"type\": \"displacement\", \"body\": \"block\","
    "    \"component\": \"y\", \"scale\": -1},"
    "   {\"name\": \"volume\", \"type\": \"volume_change\", \"body\": \"block\"},"
    "   {\"name\": \"base_force\", \"type\": \"reaction\", \"body\": \"base\", \"component\": "
    "\"x\","
    "    \"width\": 1.5},"
    "   {\"name\": \"failed\", \"type\": \"failed_count\", \"body\": \"block\"}],"
    " \"stages\": [{\"name\": \"slide\", \"duration\": 0.0058, \"gravity\": [0, -9.81],"
    "   \"output\": {\"frame_interval\": 0.0058, \"series_interval\": 0.0002}}]}";

typedef struct run {
  size_t n, nrows;
  long steps, rebuilds;
  double *series; /* all series, row by row */
  double *fields; /* all fields, one after the other */
  size_t nfields;
  char names[4096];
} run;

static const char *const field_names[] = {
    "position", "velocity", "displacement",   "stress",       "strain",
    "density",  "mass",     "plastic_strain", "shear_strain", "material",
    "kind",     "body",     "failed",         "acceleration", "velocity_gradient"};

/* lanes: -1 the widest SIMD level the CPU runs, -2 the level the library
 * measures at the start (calibrate.h), else at most this level (pairs.h:
 * 0 scalar, 1 and 2 AVX2, 3 and 4 AVX-512) */
static void run_case(int variant, int threads, double skin_over_dx, int lanes, run *r)
{
  char json[8192];
  if (variant == 0)
    snprintf(json, sizeof json, block_case, "cubic_spline", "summation", "true", 0.0, "");
  else if (variant == 2) /* the SIMD lanes with the continuity rate, no correction */
    snprintf(json, sizeof json, block_case, "cubic_spline", "continuity", "false", 0.0, "");
  else
    snprintf(json, sizeof json, block_case, "wendland_c2", "continuity", "false", 0.2,
             "\"domain\": {\"periodic_x\": [-0.01, 1.49]},");
  sphsoil_case *c = tu_case_json(json);
  sphsoil_sim *s = tu_sim(c);
  sphsoil_case_destroy(c);
  /* threads 3: 2 threads with the heavy loops scheduled dynamically */
  ck_assert_int_eq(sphsoil_sim_set_threads(s, threads == 3 || threads == 4 ? 2 : threads),
                   SPHSOIL_OK);
  s->threads_fixed = 1; /* that many threads every step (not the measured team) */
  if (skin_over_dx >= 0.0) {
    s->nbr_skin = skin_over_dx * s->cfg->dx;
    s->nbr.valid = 0; /* drop the list built at creation */
  }
  if (lanes >= 0 && lanes < s->lanes)
    s->lanes = lanes; /* narrower lanes, or the scalar pair passes */
  if (lanes != -2)
    calib_force(&s->calib, s->lanes);
  if (threads == 3)
    s->dynamic_min = 0;
  if (threads == 4) {
    /* threads 4: the team changes during the run, 2 threads for 3 steps,
     * then 1 for 2 steps, ... (what the measured team does, parallel.h) */
    for (long k = 0; !sphsoil_sim_finished(s); k++) {
      ck_assert_int_eq(sphsoil_sim_set_threads(s, k % 5 < 3 ? 2 : 1), SPHSOIL_OK);
      const sphsoil_status st = sphsoil_sim_advance(s, HUGE_VAL, 1);
      ck_assert_msg(st == SPHSOIL_OK, "step: %s", sphsoil_sim_errmsg(s));
    }
  } else {
    ck_assert_msg(sphsoil_sim_run(s) == SPHSOIL_OK, "run: %s", sphsoil_sim_errmsg(s));
  }
  /* every variant of the case ran on the lanes asked for (the list laid out for them) */
  ck_assert_int_eq(s->nbr.lw, s->lanes > 0 ? pair_lanes_width(s->lanes) : 0);
  if (lanes == -2 && pair_lanes_level() >= 2) /* two SIMD variants or more: chosen by timing */
    ck_assert_msg(!s->calib.on && !strncmp(s->calib.why, "measured", 8), "calibration: %s",
                  s->calib.why);
  r->n = sphsoil_sim_particle_count(s);
  ck_assert_uint_gt(r->n, 5000);
  r->steps = sphsoil_sim_step(s);
  r->rebuilds = s->timers.rebuilds;
  r->nrows = sphsoil_sim_series_length(s);
  const size_t ncols = sphsoil_sim_series_count(s);
  r->series = malloc((ncols * r->nrows + 1) * sizeof *r->series);
  ck_assert_ptr_nonnull(r->series);
  r->names[0] = '\0';
  for (size_t i = 0; i < ncols; i++) {
    const char *nm = sphsoil_sim_series_name(s, i);
    strncat(r->names, nm, sizeof r->names - strlen(r->names) - 2);
    strcat(r->names, " ");
    ck_assert_int_eq(sphsoil_sim_get_series(s, nm, r->series + i * r->nrows, r->nrows), SPHSOIL_OK);
  }
  size_t total = 0;
  for (size_t f = 0; f < sizeof field_names / sizeof *field_names; f++)
    total += (size_t)sphsoil_field_components(field_names[f]) * r->n;
  r->fields = malloc(total * sizeof *r->fields);
  ck_assert_ptr_nonnull(r->fields);
  r->nfields = total;
  size_t off = 0;
  for (size_t f = 0; f < sizeof field_names / sizeof *field_names; f++) {
    const size_t k = (size_t)sphsoil_field_components(field_names[f]) * r->n;
    ck_assert_int_eq(sphsoil_sim_get_field(s, field_names[f], r->fields + off, k), SPHSOIL_OK);
    off += k;
  }
  /* the case does what it is meant to: yield, move, reorder */
  double failed;
  ck_assert_int_eq(sphsoil_sim_series_last(s, "failed", &failed), SPHSOIL_OK);
  ck_assert_msg(failed > 0.5 * (double)r->n, "only %g particles failed", failed);
  ck_assert_int_gt(s->timers.reorders, 0);
  sphsoil_sim_destroy(s);
}

static void assert_same_bits(const run *a, const run *b, const char *what)
{
  ck_assert_uint_eq(a->n, b->n);
  ck_assert_int_eq(a->steps, b->steps);
  ck_assert_uint_eq(a->nrows, b->nrows);
  ck_assert_str_eq(a->names, b->names);
  for (size_t i = 0; i < a->nfields; i++)
    if (memcmp(&a->fields[i], &b->fields[i], sizeof(double)) != 0)
      ck_abort_msg("%s: field value %zu differs: %.17g vs %.17g", what, i, a->fields[i],
                   b->fields[i]);
  /* the series: count the columns from the names */
  size_t cols = 0;
  for (const char *p = a->names; *p; p++)
    cols += *p == ' ';
  for (size_t i = 0; i < cols * a->nrows; i++)
    if (memcmp(&a->series[i], &b->series[i], sizeof(double)) != 0)
      ck_abort_msg("%s: series value %zu (column %zu) differs: %.17g vs %.17g", what, i,
                   i / a->nrows, a->series[i], b->series[i]);
}

static void free_run(run *r)
{
  free(r->series);
  free(r->fields);
}

static void threads_variant(int variant)
{
  run one, two, fresh, scalar, avx2, calibrated;
  run_case(variant, 1, -1.0, -1, &one);
  run_case(variant, 2, -1.0, -1, &two);
  assert_same_bits(&one, &two, "1 vs 2 threads");
  run dyn;
  run_case(variant, 3, -1.0, -1, &dyn);
  assert_same_bits(&one, &dyn, "1 thread vs 2 with dynamic scheduling");
  free_run(&dyn);
  run alt;
  run_case(variant, 4, -1.0, -1, &alt);
  assert_same_bits(&one, &alt, "1 thread vs a team changing between 2 and 1 threads");
  free_run(&alt);
  /* the Verlet list was rebuilt only now and then ... */
  ck_assert_int_lt(one.rebuilds, one.steps);
  ck_assert_int_gt(one.rebuilds, 1);
  /* ... and a list rebuilt every step gives the same bits */
  run_case(variant, 2, 0.0, -1, &fresh);
  ck_assert_int_ge(fresh.rebuilds, fresh.steps);
  assert_same_bits(&one, &fresh, "skin vs no skin");
  /* the SIMD lanes (when this CPU has them) give the one-lane bits */
  run_case(variant, 2, -1.0, 0, &scalar);
  assert_same_bits(&one, &scalar, "SIMD lanes vs one lane");
  /* the 4-lane AVX2 version too (the widest lanes ran above); the case
   * leaves a partial group at the end for both widths (n % 8 = 4 or more
   * odd: the scalar rows of the last group read the lane layout) */
  ck_assert_uint_ne(one.n % 4, 0);
  run_case(variant, 2, -1.0, 1, &avx2);
  assert_same_bits(&one, &avx2, "AVX2 lanes vs scalar");
  if (pair_lanes_level() >= 2) { /* AVX2 with paired loads and transposes */
    run paired;
    run_case(variant, 2, -1.0, 2, &paired);
    assert_same_bits(&one, &paired, "AVX2 paired loads vs scalar");
    free_run(&paired);
  }
  if (pair_lanes_level() >= 4) { /* AVX-512 with gathers (the widest ran with element loads) */
    run gathers;
    run_case(variant, 2, -1.0, 3, &gathers);
    assert_same_bits(&one, &gathers, "AVX-512 gathers vs scalar");
    free_run(&gathers);
  }
  /* the library's own choice: the variants timed in turn over the first
   * steps, then the fastest (calibrate.h) */
  run_case(variant, 2, -1.0, -2, &calibrated);
  assert_same_bits(&one, &calibrated, "calibrated lanes vs one lane");
  free_run(&calibrated);
  free_run(&one);
  free_run(&two);
  free_run(&fresh);
  free_run(&scalar);
  free_run(&avx2);
}

START_TEST(threads_mohr_coulomb_block)
{
  threads_variant(0);
}
END_TEST

START_TEST(threads_periodic_continuity_wendland)
{
  threads_variant(1);
}
END_TEST

START_TEST(threads_continuity_uncorrected_block)
{
  threads_variant(2);
}
END_TEST

/* Slow loading (compression case 1, the platen at 0.01 m/s): the lists
 * take a skin of a fraction of the largest (they outlive the next
 * reordering anyway), are still rebuilt only at the reorderings, and the
 * bits are those of a list rebuilt every step without a skin. */
static double *compression_fields(double skin_scale, sphsoil_sim **keep)
{
  sphsoil_case *c = tu_case_file("cases/compression_case1.json");
  sphsoil_sim *s = tu_sim(c);
  sphsoil_case_destroy(c);
  ck_assert_int_eq(sphsoil_sim_set_threads(s, 2), SPHSOIL_OK);
  s->nbr_skin *= skin_scale;
  s->nbr.valid = 0;
  ck_assert_int_eq(sphsoil_sim_advance(s, HUGE_VAL, 1000), SPHSOIL_OK);
  const size_t n = sphsoil_sim_particle_count(s);
  size_t total = 0;
  for (size_t f = 0; f < sizeof field_names / sizeof *field_names; f++)
    total += (size_t)sphsoil_field_components(field_names[f]) * n;
  double *v = malloc(total * sizeof *v);
  ck_assert_ptr_nonnull(v);
  size_t off = 0;
  for (size_t f = 0; f < sizeof field_names / sizeof *field_names; f++) {
    const size_t k = (size_t)sphsoil_field_components(field_names[f]) * n;
    ck_assert_int_eq(sphsoil_sim_get_field(s, field_names[f], v + off, k), SPHSOIL_OK);
    off += k;
  }
  if (keep)
    *keep = s;
  else
    sphsoil_sim_destroy(s);
  return v;
}

START_TEST(slow_loading_small_skin)
{
  sphsoil_sim *s = NULL;
  double *adaptive = compression_fields(1.0, &s);
  const double skin = s->nbr.radius - s->k.support;
  printf("slow loading: list skin %.3g dx (largest %.3g dx), %ld rebuilds, %ld reorders in %ld "
         "steps\n",
         skin / s->cfg->dx, s->nbr_skin / s->cfg->dx, s->timers.rebuilds, s->timers.reorders,
         sphsoil_sim_step(s));
  ck_assert_double_lt(skin, 0.5 * s->nbr_skin);
  ck_assert_double_ge(skin, 0.99 * SIM_NBR_SKIN_MIN_OVER_DX * s->cfg->dx);
  ck_assert_int_le(s->timers.rebuilds, s->timers.reorders + 2);
  const size_t n = sphsoil_sim_particle_count(s);
  sphsoil_sim_destroy(s);
  double *fresh = compression_fields(0.0, NULL); /* every step, no skin */
  size_t nv = 0;
  for (size_t f = 0; f < sizeof field_names / sizeof *field_names; f++)
    nv += (size_t)sphsoil_field_components(field_names[f]) * n;
  ck_assert_int_eq(memcmp(adaptive, fresh, nv * sizeof *adaptive), 0);
  free(adaptive);
  free(fresh);
}
END_TEST

/* Every particle in exactly one span of cut, spans of whole blocks. */
static void check_cuts(const size_t *cut, size_t n, size_t nt)
{
  ck_assert_uint_eq(cut[0], 0);
  ck_assert_uint_eq(cut[nt], n);
  for (size_t t = 0; t < nt; t++) {
    ck_assert(cut[t + 1] >= cut[t]);
    ck_assert(cut[t] == n || cut[t] % PAR_SUM_BLOCK == 0);
  }
}

/* The static split of the particle loops (even, and measured with uneven
 * shares) and the block sums that follow them: the partial sums of 1 to
 * 3 threads over their spans give par_sum's bits. */
START_TEST(span_block_sums)
{
  const size_t sizes[] = {0, 1, 15, 16, 17, 64, 1113, 5003};
  double *v = malloc(2 * 5003 * sizeof *v);
  double *part = malloc(2 * par_nblocks(5003) * sizeof *part);
  ck_assert_ptr_nonnull(v);
  ck_assert_ptr_nonnull(part);
  uint64_t x = 88172645463325252ull; /* xorshift: values of mixed sign and size */
  for (size_t i = 0; i < 2 * 5003; i++) {
    x ^= x << 13, x ^= x >> 7, x ^= x << 17;
    v[i] = ((double)(x >> 11) / 9007199254740992.0 - 0.3) * (double)(1u << (x % 20));
  }
  for (size_t k = 0; k < sizeof sizes / sizeof *sizes; k++) {
    const size_t n = sizes[k], nb = par_nblocks(n);
    for (size_t nt = 1; nt <= 3; nt++) {
      for (int uneven = 0; uneven < 2; uneven++) {
        par_split sp;
        memset(&sp, 0, sizeof sp);
        par_split_update(&sp, n, (int)nt); /* the even split (none for one thread) */
        size_t cut[4];
        cut[0] = 0;
        for (size_t t = 0; t < nt; t++) {
          size_t a0, a1;
          par_span(n, nt, t, &a0, &a1);
          ck_assert_uint_eq(a0, cut[t]);
          cut[t + 1] = a1;
          if (nt > 1) {
            ck_assert_uint_eq(sp.cut[t], a0);
            ck_assert_uint_eq(sp.cut[t + 1], a1);
          }
        }
        check_cuts(cut, n, nt);
        if (uneven && nt > 1) {
          const double sh[3] = {0.61, 0.1, 0.29};
          double sum = 0.0;
          for (size_t t = 0; t < nt; t++)
            sum += sh[t];
          for (size_t t = 0; t < nt; t++)
            sp.share[t] = sh[t] / sum;
          par_split_cuts(&sp, n, (int)nt);
          check_cuts(sp.cut, n, nt);
        }
        const double *const arr[2] = {v, v + n};
        for (size_t i = 0; i < 2 * nb; i++)
          part[i] = NAN;
#pragma omp parallel num_threads((int)nt)
        {
          size_t a0, a1;
          par_split_span(&sp, n, (size_t)omp_get_num_threads(), (size_t)omp_get_thread_num(), &a0,
                         &a1);
          par_block_sums(arr, 2, n, a0, a1, part);
        }
        for (int j = 0; j < 2; j++) {
          const double want = par_sum(arr[j], n);
          const double got = par_sum_parts(part + (size_t)j * nb, nb);
          ck_assert_int_eq(memcmp(&want, &got, sizeof want), 0);
        }
      }
    }
  }
  free(v);
  free(part);
}
END_TEST

/* The measured split follows the threads' speeds: thread 0 twice as fast
 * as thread 1 ends with about two thirds of the particles; a period
 * without measurements keeps the split. */
START_TEST(split_follows_speed)
{
  par_split sp;
  memset(&sp, 0, sizeof sp);
  const size_t n = 1113;
  par_split_update(&sp, n, 2);
  ck_assert_uint_eq(sp.cut[1], 560);
  for (int period = 0; period < 12; period++) {
    for (int k = 0; k < PAR_SPLIT_EVERY; k++) {
      /* seconds per particle: 1 ns on thread 0, 2 ns on thread 1 */
      sp.sec[0] += 1e-9 * (double)(sp.cut[1] - sp.cut[0]);
      sp.sec[1] += 2e-9 * (double)(sp.cut[2] - sp.cut[1]);
      par_split_update(&sp, n, 2);
    }
    check_cuts(sp.cut, n, 2);
  }
  printf("measured split: thread 0 twice as fast takes %zu of %zu particles (share %.4f)\n",
         sp.cut[1], n, sp.share[0]);
  ck_assert_double_eq_tol(sp.share[0], 2.0 / 3.0, 0.01);
  ck_assert(sp.cut[1] >= 720 && sp.cut[1] <= 768);
  const size_t kept = sp.cut[1];
  for (int k = 0; k < PAR_SPLIT_EVERY; k++)
    par_split_update(&sp, n, 2); /* no seconds measured */
  ck_assert_uint_eq(sp.cut[1], kept);
  par_split_update(&sp, 997, 2); /* a new n: the even split again (63 blocks: 32 + 31) */
  ck_assert_uint_eq(sp.cut[1], 512);
  ck_assert_uint_eq(sp.cut[2], 997);
}
END_TEST

/* Feed the team one block of steps of sec1 s per step on 1 thread or
 * secn on 2 (the team it asks for), the third step of each block a rebuild
 * of twice the time (untimed); returns the threads asked for.  A block
 * ends after PAR_TEAM_BLOCK steps and PAR_TEAM_BLOCK_SEC: with 1 ms steps
 * about 50; a probe that lost clearly after a quarter of that.  The steps
 * of the block into team_steps. */
static int team_steps;
static int team_block(par_team *tm, double sec1, double secn)
{
  const int nt = par_team_threads(tm), probe = tm->probing;
  int k = 0;
  do {
    ck_assert_int_eq(par_team_threads(tm), nt); /* one team through a block */
    const double sec = nt == 1 ? sec1 : secn;
    par_team_after(tm, k == 2 ? 2.0 * sec : sec, k == 2);
    k++;
  } while (tm->step > 0 && k < 10000);
  if (tm->max > 1 && !tm->fixed) {
    ck_assert_int_ge(k, PAR_TEAM_BLOCK);
    ck_assert_double_ge((k + 1) * (nt == 1 ? sec1 : secn),
                        probe ? 0.25 * PAR_TEAM_BLOCK_SEC : PAR_TEAM_BLOCK_SEC);
  }
  team_steps = k;
  return nt;
}

/* The measured team: 2 threads slower than 1 (a busy core) -> 1 thread
 * after the first probe; the core free again -> 2 threads after the next
 * probe; a clear win of 2 threads makes the probes rarer (the period
 * quadruples); fixed or 1 thread at most: no probes. */
START_TEST(team_follows_speed)
{
  par_team tm;
  par_team_init(&tm, 2, 0);
  ck_assert_int_eq(par_team_threads(&tm), 2);
  int ran1 = 0, blocks = 0;
  while (tm.cur == 2 && blocks < 10) {
    ran1 += team_block(&tm, 1.0e-3, 1.6e-3) == 1;
    blocks++;
  }
  ck_assert_int_eq(tm.cur, 1);
  ck_assert_int_eq(ran1, 1); /* one probe block, then the switch */
  ck_assert_int_le(blocks, PAR_TEAM_PERIOD_MIN);
  ck_assert_int_eq(par_team_threads(&tm), 1);
  /* the core comes free: 2 threads at 0.55 of the time */
  blocks = 0;
  while (tm.cur == 1 && blocks < 2 * PAR_TEAM_PERIOD_MIN + 2) {
    team_block(&tm, 1.0e-3, 0.55e-3);
    blocks++;
  }
  ck_assert_int_eq(tm.cur, 2);
  ck_assert_int_eq(tm.switches, 2);
  /* clear wins of 2 threads: the probes thin out to one per PAR_TEAM_PERIOD_MAX blocks */
  long probes = 0;
  for (int b = 0; b < 4 * PAR_TEAM_PERIOD_MAX; b++)
    probes += team_block(&tm, 1.0e-3, 0.55e-3) == 1;
  ck_assert_int_eq(tm.cur, 2);
  ck_assert_int_eq(tm.period, PAR_TEAM_PERIOD_MAX);
  ck_assert_int_le(probes, 4 + 3);
  ck_assert_int_gt(tm.steps[0], 0);
  /* a tie keeps 2 threads */
  par_team_init(&tm, 2, 0);
  for (int b = 0; b < 3 * PAR_TEAM_PERIOD_MIN; b++)
    team_block(&tm, 1.0e-3, 1.01e-3);
  ck_assert_int_eq(tm.cur, 2);
  /* fixed, or one thread at most: never another team */
  par_team_init(&tm, 2, 1);
  for (int b = 0; b < 3 * PAR_TEAM_PERIOD_MIN; b++)
    ck_assert_int_eq(team_block(&tm, 1.0e-3, 9.0e-3), 2);
  par_team_init(&tm, 1, 0);
  for (int b = 0; b < 3 * PAR_TEAM_PERIOD_MIN; b++)
    ck_assert_int_eq(team_block(&tm, 9.0e-3, 1.0e-3), 1);
}
END_TEST

/* What the team's measurement costs beside a busy core (2 threads at 2.2
 * times the time of 1): the first probe follows the first block; a probe
 * of 2 threads that loses ends after a quarter of a block; and a run on 2
 * threads whose core becomes busy after the probes have thinned out
 * probes at once, not PAR_TEAM_PERIOD_MAX blocks later. */
START_TEST(team_costs_bounded)
{
  par_team tm;
  par_team_init(&tm, 2, 0);
  ck_assert_int_eq(team_block(&tm, 1.0e-3, 2.2e-3), 2);
  const int full = team_steps;                /* a whole block on 2 threads */
  ck_assert_int_eq(par_team_threads(&tm), 1); /* the first probe, at once */
  ck_assert_int_eq(team_block(&tm, 1.0e-3, 2.2e-3), 1);
  ck_assert_int_eq(tm.cur, 1);
  int blocks = 0;
  while (!tm.probing && blocks < 2 * PAR_TEAM_PERIOD_MIN) {
    team_block(&tm, 1.0e-3, 2.2e-3);
    blocks++;
  }
  ck_assert_int_eq(blocks, PAR_TEAM_PERIOD_MIN);
  ck_assert_int_eq(team_block(&tm, 1.0e-3, 2.2e-3), 2); /* the probe of 2 threads ... */
  ck_assert_int_lt(2 * team_steps, full);               /* ... cut short: it lost */
  ck_assert_int_eq(tm.cur, 1);
  ck_assert_int_eq(tm.period, 4 * PAR_TEAM_PERIOD_MIN);
  /* 2 threads clearly faster until the probes are rare, then the core busy */
  par_team_init(&tm, 2, 0);
  for (int b = 0; b < 8 * PAR_TEAM_PERIOD_MAX; b++)
    team_block(&tm, 1.0e-3, 0.55e-3);
  ck_assert_int_eq(tm.cur, 2);
  ck_assert_int_eq(tm.period, PAR_TEAM_PERIOD_MAX);
  blocks = 0;
  while (tm.cur == 2 && blocks < PAR_TEAM_PERIOD_MAX) {
    team_block(&tm, 1.0e-3, 2.2e-3);
    blocks++;
  }
  ck_assert_int_eq(tm.cur, 1);
  ck_assert_int_le(blocks, 2); /* the slow block, then the probe that wins */
  /* steady 1-thread blocks with noise under PAR_TEAM_CLEAR: no extra probes */
  par_team_init(&tm, 2, 0);
  long probes = 0;
  for (int b = 0; b < 4 * PAR_TEAM_PERIOD_MAX; b++)
    probes += team_block(&tm, b % 2 ? 1.0e-3 : 1.2e-3, 2.2e-3) == 2;
  ck_assert_int_eq(tm.cur, 1);
  ck_assert_int_le(probes, 1 + 4 + 3);
}
END_TEST

/* The calibration with made-up pair-pass times per step (ms) of levels 1
 * .. 4: each round times the variants widest first; after the first round
 * the one slower than the best by more than CALIB_KEEP (level 1 here) is
 * not timed again; the fastest is the choice.  A size class no other test
 * calibrates (the choices are cached per process). */
START_TEST(calib_times_the_candidates)
{
  const double ms[CALIB_LEVELS] = {0.0, 3.0, 1.2, 1.1, 1.0};
  pair_calib c;
  calib_init(&c, 4, (size_t)1 << 30, 1);
  ck_assert_int_eq(c.on, 1);
  sim_timers tm = {0};
  int steps = 0, blocks_at[CALIB_LEVELS] = {0};
  while (c.on && steps < 1000) {
    const int lv = calib_level(&c);
    blocks_at[lv] += c.step == 0; /* a new block */
    tm.sec[PH_GRADIENT] += 0.4e-3 * ms[lv];
    tm.sec[PH_FORCES] += 0.6e-3 * ms[lv];
    calib_after_step(&c, &tm);
    steps++;
  }
  ck_assert_int_eq(c.on, 0);
  ck_assert_int_eq(calib_level(&c), 4);
  ck_assert_str_eq(c.why, "measured");
  ck_assert_int_eq(blocks_at[1], 1); /* the clear loser: one block */
  for (int lv = 2; lv <= 4; lv++)
    ck_assert_int_eq(blocks_at[lv], CALIB_ROUNDS);
  ck_assert_int_eq(steps, CALIB_BLOCK * (1 + 3 * CALIB_ROUNDS));
  ck_assert_double_eq_tol(c.best[2], 1.2e-3, 1e-12);
  /* the same size class again: the cached choice, no steps measured */
  pair_calib again;
  calib_init(&again, 4, (size_t)1 << 30, 1);
  ck_assert_int_eq(again.on, 0);
  ck_assert_int_eq(calib_level(&again), 4);
  /* an AVX2-only CPU (level 2 at most): avx2 and avx2t; with avx2 out
   * after the first round one candidate is left, and the choice is made */
  calib_init(&c, 2, (size_t)1 << 31, 1);
  steps = 0;
  while (c.on && steps < 1000) {
    const int lv = calib_level(&c);
    ck_assert_int_ge(lv, 1);
    ck_assert_int_le(lv, 2);
    tm.sec[PH_GRADIENT] += 1e-3 * ms[lv];
    calib_after_step(&c, &tm);
    steps++;
  }
  ck_assert_int_eq(calib_level(&c), 2);
  ck_assert_int_eq(steps, 2 * CALIB_BLOCK); /* avx2 a clear loser: one round only */
  /* a loaded machine: every other step of the fastest variant loses time
   * slices (3 times as long; its blocks' mean 2.0 ms, slower than avx2t's
   * 1.2): its quickest steps still win */
  calib_init(&c, 4, (size_t)1 << 32, 1);
  steps = 0;
  while (c.on && steps < 1000) {
    const int lv = calib_level(&c);
    tm.sec[PH_FORCES] += 1e-3 * ms[lv] * (lv == 4 && steps % 2 ? 3.0 : 1.0);
    calib_after_step(&c, &tm);
    steps++;
  }
  ck_assert_int_eq(calib_level(&c), 4);
  ck_assert_double_eq_tol(c.best[4], 1.0e-3, 1e-12);
}
END_TEST

/* The busy rule with made-up readings: a load average under half the
 * cores is quiet; at or over it, busy while another task is runnable now
 * (or that is unknown), quiet when nothing else runs (work that has just
 * ended); an unread load average is busy. */
START_TEST(machine_busy_rule)
{
  ck_assert_int_eq(par_machine_busy(0.3, 0, 2), 0);
  ck_assert_int_eq(par_machine_busy(0.3, 3, 2), 0);
  ck_assert_int_eq(par_machine_busy(2.5, 1, 2), 1);
  ck_assert_int_eq(par_machine_busy(1.0, 2, 2), 1);
  ck_assert_int_eq(par_machine_busy(2.5, -1, 2), 1);
  ck_assert_int_eq(par_machine_busy(2.5, 0, 2), 0); /* right after a build */
  ck_assert_int_eq(par_machine_busy(-1.0, 0, 2), 1);
  ck_assert_int_eq(par_machine_busy(0.3, 0, 0), 1);
}
END_TEST

int main(void)
{
  Suite *s = suite_create("threads");
  TCase *tc = tcase_create("bits");
  tcase_set_timeout(tc, 600);
  tcase_add_test(tc, threads_mohr_coulomb_block);
  tcase_add_test(tc, threads_periodic_continuity_wendland);
  tcase_add_test(tc, threads_continuity_uncorrected_block);
  tcase_add_test(tc, slow_loading_small_skin);
  tcase_add_test(tc, span_block_sums);
  tcase_add_test(tc, split_follows_speed);
  tcase_add_test(tc, team_follows_speed);
  tcase_add_test(tc, team_costs_bounded);
  tcase_add_test(tc, calib_times_the_candidates);
  tcase_add_test(tc, machine_busy_rule);
  suite_add_tcase(s, tc);
  return tu_run_suite(s) ? EXIT_FAILURE : EXIT_SUCCESS;
}
