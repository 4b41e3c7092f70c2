/*
 * bench.c -- sphsoil-bench: times the full elasto-plastic step (neighbour
 * search, density and velocity gradient, Mohr-Coulomb return, momentum with
 * viscosity, leapfrog integration) on a lattice block at N = 1e3 .. 1e6
 * particles, on 1 and 2 threads.  Not part of `make check`.
 *
 * The case (built with the public API from a JSON string): a square
 * Mohr-Coulomb block (cubic spline, h = 1.5 dx, the default viscosity) on a
 * 3-row base, under gravity, with K0 initial stresses at K0 = 0.25, below
 * the active limit (1 - sin 30)/(1 + sin 30) = 1/3 of its c = 200 Pa,
 * phi = 30 deg, so that almost every particle is on the yield surface and
 * the return mapping runs every step while the free sides slump.  Block and
 * base translate at `--speed` m/s (default 1 m/s, the order of an
 * embankment's velocities under shaking), so that particles cross cells
 * and the neighbour list is rebuilt at a realistic cadence; the counts of
 * rebuilds and reorders are printed.
 *
 * Each row runs in a fresh process (the bench re-executes itself with
 * --row), so that the peak resident memory (getrusage ru_maxrss) of one N
 * does not carry over to the next.  Phase times come from the solver's
 * internal timers (lib/timers.h, read through lib/sim.h).
 *
 * usage: sphsoil-bench [--sizes 1e3,1e4,1e5,1e6] [--threads 1,2] [--steps S]
 *                      [--budget PS] [--speed V] [--reorder K] [--skin S]
 *   steps per row: S, or clamp(PS / N, 100, 20000) with PS = 5e7;
 *   --reorder K: reorder every K steps (0 never); --skin S: Verlet skin in dx
 *   --omp-min H,L: the sizes below which heavy / light loops run on one
 *   thread; --lanes: SIMD level of the pair passes, 0 scalar, 1 AVX2 element
 *   loads, 2 AVX2 paired loads (avx2t), 3 AVX-512 gathers, 4 AVX-512 element
 *   loads (default: the library's; SPHSOIL_MAX_ISA=avx2 or scalar in the
 *   environment caps it as a CPU without AVX-512 would); --fixed-threads: every step on the
 *   row's threads (default: at most that many, 1 when measured faster,
 *   lib/parallel.h par_team); --formulation paper|consistent (default
 *   consistent, the library's).
 *        sphsoil-bench --case FILE [--out OUT.h5] [--threads T] [--max-steps S]
 *                      [--omp-min H,L] [--lanes L] [--checkpoint-wall W]
 *                      [--fixed-threads 0|1]
 *   runs a case file and prints its phase times and output share;
 *   --checkpoint-wall W (with --out): checkpoints every W s of wall time
 *   (60, the service's default), and their share of the run.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <unistd.h>

#include "sim.h"
#include "sphsoil.h"

static const char *const phase_names[PH_COUNT] = {"search",    "gradient", "stress", "forces",
                                                  "integrate", "output",   "reorder"};

static const char *formulation = "consistent"; /* --formulation */

static char *block_case(long n_target, double speed)
{
  const double dx = 0.01;
  long nx = lround(sqrt((double)n_target));
  if (nx < 4)
    nx = 4;
  long ny = lround((double)n_target / (double)nx) - 3;
  if (ny < 3)
    ny = 3;
  const double xl = -0.5 * dx, xr = ((double)nx - 0.5) * dx, yt = ((double)ny - 0.5) * dx;
  /* one series record about every 100 steps (dt ~ 3.5e-5 s) */
  const char *fmt =
      "{\"schema_version\": 1, \"name\": \"bench_block\","
      " \"lattice\": {\"dx\": %g, \"h_over_dx\": 1.5}, \"kernel\": \"cubic_spline\","
      " \"numerics\": {\"density\": \"summation\", \"formulation\": \"%s\"},"
      " \"initial_stress\": {\"type\": \"k0\"},"
      " \"materials\": [{\"name\": \"soil\", \"model\": \"mohr_coulomb\", \"density\": 1800,"
      "   \"young\": 1.0e7, \"poisson\": 0.3, \"cohesion\": 200, \"friction_angle\": 30,"
      "   \"dilatancy_angle\": 5, \"k0\": 0.25}],"
      " \"bodies\": [{\"name\": \"block\", \"material\": \"soil\", \"initial_velocity\": [%g, 0],"
      "    \"shape\": {\"type\": \"rectangle\", \"min\": [%.10g, %.10g], \"max\": [%.10g, %.10g]}},"
      "   {\"name\": \"base\", \"material\": \"soil\", \"kind\": \"prescribed\","
      "    \"motion\": {\"type\": \"constant\", \"velocity\": [%g, 0]},"
      "    \"shape\": {\"type\": \"rectangle\", \"min\": [%.10g, %.10g], \"max\": [%.10g, "
      "%.10g]}}],"
      " \"stages\": [{\"name\": \"slump\", \"duration\": 1000, \"gravity\": [0, -9.81],"
      "   \"output\": {\"frame_interval\": 1000, \"series_interval\": 0.0035}}],"
      " \"monitors\": [{\"name\": \"volume_change\", \"type\": \"volume_change\", \"body\": "
      "\"block\"},"
      "   {\"name\": \"settlement\", \"type\": \"displacement\", \"body\": \"block\","
      "    \"component\": \"y\", \"scale\": -1}]}";
  char *buf = malloc(4096);
  if (!buf)
    return NULL;
  snprintf(buf, 4096, fmt, dx, formulation, speed, xl, xl, xr, yt, speed, xl, -3.5 * dx, xr, xl);
  return buf;
}

/* One row in this process: prints one line "ROW <json>". */
static double cpu_now(void)
{
  struct rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  return (double)ru.ru_utime.tv_sec + 1e-6 * (double)ru.ru_utime.tv_usec +
         (double)ru.ru_stime.tv_sec + 1e-6 * (double)ru.ru_stime.tv_usec;
}

static long omp_heavy = -1, omp_light = -1; /* thresholds; -1: the library's */
static long lanes = -1;                     /* SIMD level; -1: the library's */
static int fixed_threads;                   /* --fixed-threads: not the measured team */

static void set_omp(sphsoil_sim *s)
{
  if (omp_heavy >= 0)
    s->omp_min_heavy = (size_t)omp_heavy;
  if (omp_light >= 0)
    s->omp_min_light = s->nbr.omp_min = (size_t)omp_light;
  if (lanes >= 0 && lanes <= s->lanes) {
    s->lanes = (int)lanes;
    calib_force(&s->calib, s->lanes);
  }
  s->threads_fixed = fixed_threads;
}

/* The share of the steps since steps0 (par_team.steps) that ran on one
 * thread, when more were allowed. */
static double one_thread_share(const sphsoil_sim *s, const long steps0[2])
{
  const long one = s->team.steps[0] - steps0[0], more = s->team.steps[1] - steps0[1];
  return one + more > 0 ? (double)one / (double)(one + more) : 0.0;
}

/* The machine and the pair passes' variant, printed before the rows: the
 * figures of one CPU say little about another (docs/performance.md). */
static void print_machine(void)
{
  char model[256] = "unknown";
  long family = -1, mod = -1;
  FILE *f = fopen("/proc/cpuinfo", "r");
  if (f) {
    char line[512];
    while (fgets(line, sizeof line, f)) {
      const char *colon = strchr(line, ':');
      if (!colon)
        continue;
      if (!strncmp(line, "model name", 10)) {
        snprintf(model, sizeof model, "%s", colon + 2);
        model[strcspn(model, "\n")] = '\0';
      } else if (!strncmp(line, "cpu family", 10)) {
        family = atol(colon + 1);
      } else if (!strncmp(line, "model\t", 6)) {
        mod = atol(colon + 1);
      } else if (line[0] == '\n') {
        break; /* the first processor's block */
      }
    }
    fclose(f);
  }
  printf("cpu: %s (family %ld, model %ld), %ld online\n", model, family, mod,
         sysconf(_SC_NPROCESSORS_ONLN));
  const int best = pair_lanes_level();
#if defined(__x86_64__) && defined(__GNUC__)
  __builtin_cpu_init();
  printf("cpu flags: fma %s, avx2 %s, avx512f %s\n", __builtin_cpu_supports("fma") ? "yes" : "no",
         __builtin_cpu_supports("avx2") ? "yes" : "no",
         __builtin_cpu_supports("avx512f") ? "yes" : "no");
#endif
  if (pair_isa_cap() >= 0)
    printf("SPHSOIL_MAX_ISA=%s: the variants of a CPU without %s (level %d at most)\n",
           getenv("SPHSOIL_MAX_ISA"), pair_isa_cap() ? "AVX-512" : "SIMD", best);
  if (lanes < 0 && best >= 2)
    printf("pair passes: timed at the start of each row, the fastest of avx2 .. %s runs "
           "(columns variant, calib_ns_*); --lanes forces one\n",
           pair_lanes_name(best));
  else if (lanes < 0)
    printf("pair passes: %s (level %d), the only SIMD variant this build has and the CPU runs\n",
           pair_lanes_name(best), best);
  else if (lanes <= best)
    printf("pair passes: %s (level %ld), forced by --lanes\n", pair_lanes_name((int)lanes), lanes);
  else
    printf("pair passes: --lanes %ld is not supported here; %s (level %d) runs\n", lanes,
           pair_lanes_name(best), best);
}

static int run_row(long n_target, int threads, long steps, long warmup, double speed, long reorder,
                   double skin)
{
  char *json = block_case(n_target, speed);
  if (!json)
    return 1;
  sphsoil_case *c = NULL;
  if (sphsoil_case_from_json(json, strlen(json), NULL, &c) != SPHSOIL_OK) {
    fprintf(stderr, "bench: case invalid: %s\n", c ? sphsoil_case_errmsg(c) : "?");
    return 1;
  }
  free(json);
  char err[1024];
  sphsoil_sim *s = NULL;
  const double tc0 = timers_now();
  if (sphsoil_sim_create(c, &s, err, sizeof err) != SPHSOIL_OK) {
    fprintf(stderr, "bench: %s\n", err);
    return 1;
  }
  const double create_s = timers_now() - tc0;
  sphsoil_case_destroy(c);
  sphsoil_sim_set_threads(s, threads);
  set_omp(s);
  if (reorder >= 0)
    s->reorder_every = reorder;
  if (skin >= 0.0)
    s->nbr_skin = skin * s->cfg->dx;
  if (sphsoil_sim_advance(s, HUGE_VAL, warmup) != SPHSOIL_OK) {
    fprintf(stderr, "bench: warm-up: %s\n", sphsoil_sim_errmsg(s));
    return 1;
  }
  memset(&s->timers, 0, sizeof s->timers);
  const long team0[2] = {s->team.steps[0], s->team.steps[1]};
  const double t0 = timers_now(), c0 = cpu_now();
  sphsoil_status st = sphsoil_sim_advance(s, HUGE_VAL, steps);
  const double wall = timers_now() - t0, cpu = cpu_now() - c0;
  if (st != SPHSOIL_OK) {
    fprintf(stderr, "bench: %s\n", sphsoil_sim_errmsg(s));
    return 1;
  }
  const size_t n = sphsoil_sim_particle_count(s);
  const sim_timers *tm = &s->timers;
  size_t plastic = 0;
  for (size_t a = 0; a < n; a++)
    plastic += (s->p.flags[a] & MAT_FLAG_PLASTIC) != 0;
  struct rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  const double bytes = (double)ru.ru_maxrss * 1024.0 / (double)n;
  const double ps = (double)n * (double)tm->steps;
  printf("ROW {\"particles\": %zu, \"threads\": %d, \"steps\": %ld, \"wall_s\": %.6g, "
         "\"cpu_s\": %.6g, "
         "\"particle_steps_per_s\": %.6g, \"interactions_per_s\": %.6g, "
         "\"mean_neighbours\": %.4g, \"list_entries\": %.4g, \"bytes_per_particle\": %.1f, "
         "\"rebuilds\": %ld, \"reorders\": %ld, \"plastic_fraction\": %.4f, \"create_s\": %.4g",
         n, threads, tm->steps, wall, cpu, ps / wall, (double)tm->pairs / wall,
         (double)tm->pairs / ps, (double)tm->list_pairs / ps, bytes, tm->rebuilds, tm->reorders,
         (double)plastic / (double)n, create_s);
  printf(", \"formulation\": \"%s\", \"one_thread_share\": %.3f, \"team_switches\": %ld",
         formulation, one_thread_share(s, team0), s->team.switches);
  printf(", \"variant\": \"%s\", \"variant_why\": \"%s\"", pair_lanes_name(s->lanes), s->calib.why);
  for (int lv = 1; lv < CALIB_LEVELS; lv++)
    if (s->calib.best[lv] > 0.0 && s->calib.best[lv] < HUGE_VAL)
      printf(", \"calib_ns_%s\": %.4g", pair_lanes_name(lv), 1e9 * s->calib.best[lv] / (double)n);
  double sum = 0.0;
  for (int i = 0; i < PH_COUNT; i++) {
    printf(", \"ns_%s\": %.4g", phase_names[i], 1e9 * tm->sec[i] / ps);
    sum += tm->sec[i];
  }
  printf(", \"ns_other\": %.4g}\n", 1e9 * (wall - sum) / ps);
  fflush(stdout);
  sphsoil_sim_destroy(s);
  return 0;
}

/* --case FILE [--out OUT.h5] [--threads T] [--max-steps S]: run a case file
 * (to its end, or S steps) and print the phase times, the output share
 * among them. */
static double ckpt_wall; /* --checkpoint-wall */

static int run_case_file(const char *path, const char *out, int threads, long max_steps)
{
  sphsoil_case *c = NULL;
  if (sphsoil_case_from_file(path, &c) != SPHSOIL_OK) {
    fprintf(stderr, "bench: %s: %s\n", path, c ? sphsoil_case_errmsg(c) : "cannot read");
    return 1;
  }
  char err[1024];
  sphsoil_sim *s = NULL;
  const double t_create = timers_now();
  if (sphsoil_sim_create(c, &s, err, sizeof err) != SPHSOIL_OK) {
    fprintf(stderr, "bench: %s\n", err);
    return 1;
  }
  sphsoil_case_destroy(c);
  sphsoil_sim_set_threads(s, threads);
  set_omp(s);
  const double create_s = timers_now() - t_create;
  /* the run includes opening the file (it writes the first frame) */
  const double t0 = timers_now(), c0 = cpu_now();
  if (out &&
      (sphsoil_sim_open_output(s, out) != SPHSOIL_OK ||
       (ckpt_wall > 0 && sphsoil_sim_set_checkpoint(s, NULL, 0.0, ckpt_wall) != SPHSOIL_OK))) {
    fprintf(stderr, "bench: %s\n", sphsoil_sim_errmsg(s));
    return 1;
  }
  const long team0[2] = {s->team.steps[0], s->team.steps[1]};
  sphsoil_status st = sphsoil_sim_advance(s, HUGE_VAL, max_steps);
  if (st == SPHSOIL_OK && out)
    st = sphsoil_sim_close_output(s);
  const double wall = timers_now() - t0, cpu = cpu_now() - c0;
  if (st != SPHSOIL_OK) {
    fprintf(stderr, "bench: %s\n", sphsoil_sim_errmsg(s));
    return 1;
  }
  const size_t n = sphsoil_sim_particle_count(s);
  const sim_timers *tm = &s->timers;
  const double ps = (double)n * (double)tm->steps;
  printf("case %s: %zu particles, %ld steps, %d threads: create %.3f s, run %.3f s wall "
         "(%.3f s cpu), %.4g particle-steps/s, %ld rebuilds, %ld reorders, %.2f neighbours, "
         "%.2f list entries\n",
         path, n, tm->steps, threads, create_s, wall, cpu, ps / wall, tm->rebuilds, tm->reorders,
         (double)tm->pairs / ps, (double)tm->list_pairs / ps);
  double sum = 0.0;
  for (int i = 0; i < PH_COUNT; i++) {
    printf("  %-10s %9.3f s  %5.1f %%  %7.1f ns/particle-step\n", phase_names[i], tm->sec[i],
           100.0 * tm->sec[i] / wall, 1e9 * tm->sec[i] / ps);
    sum += tm->sec[i];
  }
  printf("  %-10s %9.3f s  %5.1f %%\n", "other", wall - sum, 100.0 * (wall - sum) / wall);
  printf("  threads: at most %d%s, %.1f %% of the steps on 1 (%ld switches of the measured team)\n",
         s->team.max, s->threads_fixed ? " (fixed)" : "", 100.0 * one_thread_share(s, team0),
         s->team.switches);
  if (s->split.nt > 1) {
    printf("  measured split (lib/parallel.h): particles per thread");
    for (int t = 0; t < s->split.nt; t++)
      printf(" %zu", s->split.cut[t + 1] - s->split.cut[t]);
    printf(" (shares");
    for (int t = 0; t < s->split.nt; t++)
      printf(" %.3f", s->split.share[t]);
    printf(")\n");
  }
  printf("  output share (write_frame + record_series): %.2f %% of the run\n",
         100.0 * tm->sec[PH_OUTPUT] / wall);
  if (ckpt_wall > 0)
    printf("  checkpoints every %g s of wall time: %ld written, %.3f s in all (%.3f s each), "
           "%.2f %% of the run\n",
           ckpt_wall, s->ckpt_count, s->ckpt_seconds,
           s->ckpt_count ? s->ckpt_seconds / (double)s->ckpt_count : 0.0,
           100.0 * s->ckpt_seconds / wall);
  sphsoil_sim_destroy(s);
  return 0;
}

static double json_num(const char *line, const char *key)
{
  char pat[64];
  snprintf(pat, sizeof pat, "\"%s\": ", key);
  const char *p = strstr(line, pat);
  return p ? strtod(p + strlen(pat), NULL) : NAN;
}

static int parse_list(const char *s, double *out, int max)
{
  int k = 0;
  char *dup = strdup(s), *save = NULL;
  for (char *t = strtok_r(dup, ",", &save); t && k < max; t = strtok_r(NULL, ",", &save))
    out[k++] = strtod(t, NULL);
  free(dup);
  return k;
}

int main(int argc, char **argv)
{
  if (pair_isa_cap() == -2) {
    fprintf(stderr, "%s: SPHSOIL_MAX_ISA is \"%s\"; it must be avx512, avx2 or scalar\n", argv[0],
            getenv("SPHSOIL_MAX_ISA"));
    return 1;
  }
  if (argc >= 14 && !strcmp(argv[1], "--row")) {
    omp_heavy = atol(argv[9]);
    omp_light = atol(argv[10]);
    lanes = atol(argv[11]);
    fixed_threads = atoi(argv[12]);
    formulation = argv[13];
    return run_row(atol(argv[2]), atoi(argv[3]), atol(argv[4]), atol(argv[5]), atof(argv[6]),
                   atol(argv[7]), atof(argv[8]));
  }
  if (argc >= 3 && !strcmp(argv[1], "--case")) {
    const char *out = NULL;
    int th = 2;
    long ms = 0;
    for (int i = 3; i + 1 < argc; i += 2) {
      if (!strcmp(argv[i], "--out"))
        out = argv[i + 1];
      else if (!strcmp(argv[i], "--threads"))
        th = atoi(argv[i + 1]);
      else if (!strcmp(argv[i], "--max-steps"))
        ms = atol(argv[i + 1]);
      else if (!strcmp(argv[i], "--omp-min"))
        sscanf(argv[i + 1], "%ld,%ld", &omp_heavy, &omp_light);
      else if (!strcmp(argv[i], "--lanes"))
        lanes = atol(argv[i + 1]);
      else if (!strcmp(argv[i], "--checkpoint-wall"))
        ckpt_wall = atof(argv[i + 1]);
      else if (!strcmp(argv[i], "--fixed-threads"))
        fixed_threads = atoi(argv[i + 1]);
    }
    return run_case_file(argv[2], out, th, ms);
  }
  double sizes[16] = {1e3, 1e4, 1e5, 1e6}, threads[8] = {1, 2};
  int nsizes = 4, nthreads = 2;
  long steps_fixed = 0, reorder = -1;
  double budget = 5e7, speed = 1.0, skin = -1.0;
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--sizes") && i + 1 < argc)
      nsizes = parse_list(argv[++i], sizes, 16);
    else if (!strcmp(argv[i], "--threads") && i + 1 < argc)
      nthreads = parse_list(argv[++i], threads, 8);
    else if (!strcmp(argv[i], "--steps") && i + 1 < argc)
      steps_fixed = atol(argv[++i]);
    else if (!strcmp(argv[i], "--budget") && i + 1 < argc)
      budget = atof(argv[++i]);
    else if (!strcmp(argv[i], "--speed") && i + 1 < argc)
      speed = atof(argv[++i]);
    else if (!strcmp(argv[i], "--reorder") && i + 1 < argc)
      reorder = atol(argv[++i]);
    else if (!strcmp(argv[i], "--skin") && i + 1 < argc)
      skin = atof(argv[++i]);
    else if (!strcmp(argv[i], "--omp-min") && i + 1 < argc)
      sscanf(argv[++i], "%ld,%ld", &omp_heavy, &omp_light);
    else if (!strcmp(argv[i], "--lanes") && i + 1 < argc)
      lanes = atol(argv[++i]);
    else if (!strcmp(argv[i], "--fixed-threads"))
      fixed_threads = 1;
    else if (!strcmp(argv[i], "--formulation") && i + 1 < argc &&
             (!strcmp(argv[i + 1], "paper") || !strcmp(argv[i + 1], "consistent")))
      formulation = argv[++i];
    else {
      fprintf(stderr,
              "usage: %s [--sizes 1e3,1e4,1e5,1e6] [--threads 1,2] [--steps S] "
              "[--budget PS] [--speed V] [--reorder K] [--skin S] [--omp-min H,L] "
              "[--lanes 0|1|2|3|4] [--fixed-threads] [--formulation paper|consistent]\n",
              argv[0]);
      return 1;
    }
  }
  char exe[4096];
  const ssize_t len = readlink("/proc/self/exe", exe, sizeof exe - 1);
  if (len <= 0) {
    fprintf(stderr, "bench: cannot find my own executable\n");
    return 1;
  }
  exe[len] = '\0';
  char *rows[128];
  int nrows = 0;
  /* the rows (child processes) wait as the sphsoil program's runs do:
   * passively when the load average is half the cores or more */
  if (!getenv("OMP_WAIT_POLICY") && !getenv("GOMP_SPINCOUNT") && sphsoil_machine_busy())
    setenv("OMP_WAIT_POLICY", "passive", 1);
  print_machine();
  printf("formulation: %s; threads: %s\n", formulation,
         fixed_threads ? "fixed (--fixed-threads)"
                       : "at most the row's, 1 thread when measured faster (parallel.h)");
  printf("openmp waits: OMP_WAIT_POLICY=%s%s\n",
         getenv("OMP_WAIT_POLICY") ? getenv("OMP_WAIT_POLICY") : "(unset)",
         getenv("GOMP_SPINCOUNT") ? ", GOMP_SPINCOUNT set" : "");
  printf("%9s %7s %6s %9s %12s %14s %7s %9s %7s   ns per particle-step: %s %s %s %s %s %s "
         "%s other\n",
         "particles", "threads", "steps", "wall s", "p-steps/s", "interactions/s", "nbrs", "B/part",
         "rebuild", phase_names[0], phase_names[1], phase_names[2], phase_names[3], phase_names[4],
         phase_names[5], phase_names[6]);
  for (int i = 0; i < nsizes; i++) {
    for (int k = 0; k < nthreads; k++) {
      long steps = steps_fixed;
      if (steps <= 0) {
        steps = lround(budget / sizes[i]);
        steps = steps < 100 ? 100 : steps > 20000 ? 20000 : steps;
      }
      long warmup = steps / 10 < 5 ? 5 : steps / 10;
      char cmd[8192];
      snprintf(cmd, sizeof cmd, "'%s' --row %ld %d %ld %ld %g %ld %g %ld %ld %ld %d %s", exe,
               lround(sizes[i]), (int)threads[k], steps, warmup, speed, reorder, skin, omp_heavy,
               omp_light, lanes, fixed_threads, formulation);
      FILE *f = popen(cmd, "r");
      if (!f)
        return 1;
      char line[4096];
      int got = 0;
      while (fgets(line, sizeof line, f)) {
        if (strncmp(line, "ROW ", 4) || nrows >= 128)
          continue;
        rows[nrows++] = strdup(line + 4);
        got = 1;
        printf("%9.0f %7.0f %6.0f %9.3f %12.4g %14.4g %7.2f %9.0f %7.0f  ",
               json_num(line, "particles"), json_num(line, "threads"), json_num(line, "steps"),
               json_num(line, "wall_s"), json_num(line, "particle_steps_per_s"),
               json_num(line, "interactions_per_s"), json_num(line, "mean_neighbours"),
               json_num(line, "bytes_per_particle"), json_num(line, "rebuilds"));
        for (int ph = 0; ph < PH_COUNT; ph++) {
          char key[32];
          snprintf(key, sizeof key, "ns_%s", phase_names[ph]);
          printf(" %7.1f", json_num(line, key));
        }
        char variant[64] = "?";
        const char *v = strstr(line, "\"variant\": \"");
        if (v)
          sscanf(v + 12, "%63[^\"]", variant);
        printf(" %7.1f  %s", json_num(line, "ns_other"), variant);
        const double one = json_num(line, "one_thread_share");
        if (json_num(line, "threads") > 1.0 && one > 0.0)
          printf(" (%.0f %% of the steps on 1 thread)", 100.0 * one);
        printf("\n");
        fflush(stdout);
      }
      if (pclose(f) != 0 || !got) {
        fprintf(stderr, "bench: row N = %g, %g threads failed\n", sizes[i], threads[k]);
        return 1;
      }
    }
  }
  for (int r = 0; r < nrows; r++) {
    fputs(rows[r], stdout);
    free(rows[r]);
  }
  return 0;
}
