/*
 * main.c -- the sphsoil program: run, resume, check, serve, plot, reference.
 *
 * Exit codes (also in `sphsoil --help` and the README):
 *   0 success, 1 usage error, 2 invalid case, 3 the run became unstable,
 *   4 input/output or HDF5 error, 5 stopped by a signal, 6 out of memory /
 *   internal error.
 */
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "sphsoil.h"
#include "cli.h"

enum {
  EXIT_USAGE = 1,
  EXIT_CASE = 2,
  EXIT_UNSTABLE = 3,
  EXIT_IO = 4,
  EXIT_STOPPED = 5,
  EXIT_INTERNAL = 6
};

static const char usage_text[] =
    "usage: sphsoil <command> [options]\n"
    "\n"
    "commands:\n"
    "  run CASE.json [-o OUT.h5] [--threads N] [--quiet] [--checkpoint-every T]\n"
    "      [--checkpoint-wall W]\n"
    "        run a case; writes OUT.h5 (default: <case name>.h5) and OUT.xmf,\n"
    "        shows progress and prints a summary; checkpoints to OUT.ckpt every\n"
    "        T s of simulated time or W s of wall time; --threads N: at most N\n"
    "        threads (1 when measured faster), default one per 500 particles\n"
    "        up to the cores\n"
    "  resume OUT.h5 [-o NEW.h5] [options of run]\n"
    "        continue an interrupted run exactly from its checkpoint OUT.ckpt\n"
    "  check CASE.json     validate a case and print what would run\n"
    "  serve [options]     the HTTP job service (sphsoil serve --help)\n"
    "  plot OUT.h5 -o FILE.png [options]   draw a result (sphsoil plot --help)\n"
    "  fos CASE.json [-o OUT.h5] [--threads N] [--range LO HI] [--tolerance T]\n"
    "        factor of safety by strength reduction (bisection over runs), then\n"
    "        [--duration-check K | --no-duration-check]: the lowest failing trial\n"
    "        again with the settling stages K (2) x as long; a warning if it settles\n"
    "  ky CASE.json [...] [--direction +x|-x]   yield acceleration, the same way\n"
    "  newmark OUT.h5 --ky K [--direction +x|-x]\n"
    "        add the Newmark sliding displacement series to a result\n"
    "  reference           print the case reference (Markdown)\n"
    "  version             print the version\n"
    "\n"
    "exit codes: 0 ok, 1 usage, 2 invalid case, 3 unstable run, 4 I/O or HDF5 error,\n"
    "            5 stopped by a signal, 6 out of memory or internal error,\n"
    "            7 (fos, ky) the value lies outside the searched range\n";

static sphsoil_sim *volatile g_running_sim;

void cli_catch_stop_signals(void (*handler)(int))
{
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = handler;
  sigaction(SIGINT, &sa, NULL);
  sigaction(SIGTERM, &sa, NULL);
}

static void on_signal(int sig)
{
  (void)sig;
  if (g_running_sim)
    sphsoil_sim_request_stop(g_running_sim);
}

static double wall_now(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

typedef struct progress_state {
  int tty;
  int quiet;
  double last_fraction;
} progress_state;

static int on_progress(const sphsoil_progress *p, void *user)
{
  progress_state *ps = user;
  if (ps->quiet)
    return 0;
  if (ps->tty) {
    const int width = 40;
    int fill = (int)(p->fraction * width + 0.5);
    char bar[64];
    for (int i = 0; i < width; i++)
      bar[i] = i < fill ? '#' : '.';
    bar[width] = '\0';
    double eta = p->fraction > 1e-6 ? p->wall_seconds * (1.0 - p->fraction) / p->fraction : 0.0;
    fprintf(stderr, "\r[%s] %5.1f%%  t = %.4g / %.4g s  step %ld  stage %d/%d  eta %.0f s ", bar,
            100.0 * p->fraction, p->time, p->end_time, p->step, p->stage + 1, p->nstages, eta);
    fflush(stderr);
  } else if (p->fraction >= ps->last_fraction + 0.1 || p->fraction >= 1.0) {
    fprintf(stderr, "progress %3.0f%%  t = %.6g s  step %ld  stage %d/%d  wall %.1f s\n",
            100.0 * p->fraction, p->time, p->end_time > 0 ? p->step : 0, p->stage + 1, p->nstages,
            p->wall_seconds);
    ps->last_fraction = p->fraction;
  }
  return 0;
}

static int load_case(const char *path, sphsoil_case **out)
{
  sphsoil_status st = sphsoil_case_from_file(path, out);
  if (st == SPHSOIL_OK)
    return 0;
  if (!*out) {
    fprintf(stderr, "sphsoil: %s: %s\n", path, sphsoil_status_string(st));
    return st == SPHSOIL_ERR_NOMEM ? EXIT_INTERNAL : EXIT_CASE;
  }
  const size_t ne = sphsoil_case_error_count(*out);
  fprintf(stderr, "sphsoil: %s: %zu error%s\n", path, ne, ne == 1 ? "" : "s");
  for (size_t i = 0; i < ne; i++) {
    const char *ep = NULL, *em = NULL;
    sphsoil_case_error(*out, i, &ep, &em);
    fprintf(stderr, "  %s: %s\n", ep && ep[0] ? ep : "(case)", em ? em : "");
  }
  sphsoil_case_destroy(*out);
  *out = NULL;
  return st == SPHSOIL_ERR_IO ? EXIT_IO : EXIT_CASE;
}

static int cmd_check(int argc, char **argv)
{
  if (argc != 1 || argv[0][0] == '-') {
    fputs("usage: sphsoil check CASE.json\n", stderr);
    return EXIT_USAGE;
  }
  sphsoil_case *c = NULL;
  int rc = load_case(argv[0], &c);
  if (rc)
    return rc;
  printf("%s: valid\n%s", argv[0], sphsoil_case_summary(c));
  sphsoil_case_destroy(c);
  return 0;
}

static char *default_output(const sphsoil_case *c, const char *case_path)
{
  const char *name = sphsoil_case_name(c);
  char stem[256];
  if (name && name[0]) {
    snprintf(stem, sizeof stem, "%s", name);
  } else {
    const char *b = strrchr(case_path, '/');
    snprintf(stem, sizeof stem, "%s", b ? b + 1 : case_path);
    char *dot = strrchr(stem, '.');
    if (dot)
      *dot = '\0';
  }
  char *out = malloc(strlen(stem) + 4);
  if (out)
    sprintf(out, "%s.h5", stem);
  return out;
}

/* What --threads n means, for the start line: at most n threads (1 when
 * measured faster), or 0 (the default) one per 500 particles up to the
 * cores (sphsoil_sim_set_threads). */
static const char *threads_text(int n)
{
  static char buf[64];
  if (n == 0)
    return "threads by the particle count";
  snprintf(buf, sizeof buf, "at most %d thread%s", n, n == 1 ? "" : "s");
  return buf;
}

static void print_summary(const sphsoil_sim *sim, const char *out, double wall, sphsoil_status st)
{
  const size_t n = sphsoil_sim_particle_count(sim);
  const long steps = sphsoil_sim_step(sim);
  printf("case finished: %s\n", sphsoil_sim_stop_reason(sim)[0] ? sphsoil_sim_stop_reason(sim)
                                                                : sphsoil_status_string(st));
  printf("  particles          %zu\n", n);
  printf("  steps              %ld\n", steps);
  printf("  simulated time     %.6g s\n", sphsoil_sim_time(sim));
  printf("  wall time          %.3f s\n", wall);
  printf("  particle-steps/s   %.3g\n", wall > 0 ? (double)n * (double)steps / wall : 0.0);
  if (out)
    printf("  results            %s\n", out);
  for (size_t i = 0; i < sphsoil_sim_stage_count(sim); i++) {
    double t0, t1;
    const char *why;
    sphsoil_sim_stage_info(sim, i, &t0, &t1, &why);
    if (isnan(t0))
      printf("  stage %zu            not started\n", i);
    else if (isnan(t1))
      printf("  stage %zu            %.6g s - (not ended)\n", i, t0);
    else
      printf("  stage %zu            %.6g s - %.6g s: %s\n", i, t0, t1, why);
  }
  const size_t ns = sphsoil_sim_series_count(sim), len = sphsoil_sim_series_length(sim);
  double *v = malloc((len ? len : 1) * sizeof *v);
  if (!v)
    return;
  printf("  %-22s %14s %14s %14s\n", "series", "final", "min", "max");
  for (size_t i = 0; i < ns; i++) {
    const char *nm = sphsoil_sim_series_name(sim, i);
    if (!strcmp(nm, "time") || !strcmp(nm, "step") || !strcmp(nm, "stage"))
      continue;
    if (sphsoil_sim_get_series(sim, nm, v, len) != SPHSOIL_OK || len == 0)
      continue;
    double mn = v[0], mx = v[0];
    for (size_t r = 1; r < len; r++) {
      mn = fmin(mn, v[r]);
      mx = fmax(mx, v[r]);
    }
    printf("  %-22s %14.6g %14.6g %14.6g\n", nm, v[len - 1], mn, mx);
  }
  free(v);
}

/* A positive number of seconds for option opt, or -1 (message printed). */
static double parse_seconds(const char *cmd, const char *opt, const char *arg)
{
  char *end;
  const double v = strtod(arg, &end);
  if (*end || !(v > 0.0) || !isfinite(v)) {
    fprintf(stderr, "sphsoil %s: %s must be a number of seconds > 0, got '%s'\n", cmd, opt, arg);
    return -1.0;
  }
  return v;
}

/* Run an opened simulation to the end, close its output, print the
 * summary; the exit code. */
static int run_to_end(sphsoil_sim *sim, const char *out_path, int quiet)
{
  progress_state ps = {isatty(STDERR_FILENO), quiet, 0.0};
  sphsoil_sim_set_progress_callback(sim, on_progress, &ps, ps.tty ? 0.2 : 2.0);
  g_running_sim = sim;
  cli_catch_stop_signals(on_signal);
  const double w0 = wall_now();
  sphsoil_status st = sphsoil_sim_run(sim);
  const double wall = wall_now() - w0;
  g_running_sim = NULL;
  if (ps.tty && !quiet)
    fputc('\n', stderr);
  if (st != SPHSOIL_OK && st != SPHSOIL_STOPPED)
    fprintf(stderr, "sphsoil: %s\n", sphsoil_sim_errmsg(sim));
  sphsoil_status cst = sphsoil_sim_close_output(sim);
  if (cst != SPHSOIL_OK)
    fprintf(stderr, "sphsoil: %s\n", sphsoil_sim_errmsg(sim));
  print_summary(sim, out_path, wall, st);
  sphsoil_sim_destroy(sim);
  if (cst != SPHSOIL_OK)
    return EXIT_IO;
  switch (st) {
  case SPHSOIL_OK: return 0;
  case SPHSOIL_STOPPED: return EXIT_STOPPED;
  case SPHSOIL_ERR_UNSTABLE: return EXIT_UNSTABLE;
  case SPHSOIL_ERR_HDF5:
  case SPHSOIL_ERR_IO: return EXIT_IO;
  default: return EXIT_INTERNAL;
  }
}

/* OpenMP threads that wait at a barrier spin by default (libgomp: about
 * 3e5 iterations) before they sleep.  On a machine shared with other jobs
 * the spinning thread holds a core the descheduled one needs, and 2 threads
 * ran compression case 2 ten to forty times slower than 1 (docs/performance.md,
 * "Loaded machines").  The wait policy is read once, when libgomp is loaded,
 * before main: so, unless the user chose one, the program runs itself again
 * with OMP_WAIT_POLICY=passive when the machine is busy (a load average of
 * half the cores or more), and always for `serve`.  SPHSOIL_KEEP_OMP_ENV=1 keeps the environment
 * as it is. */
static void passive_waits(int argc, char **argv)
{
  if (getenv("OMP_WAIT_POLICY") || getenv("GOMP_SPINCOUNT") || getenv("SPHSOIL_KEEP_OMP_ENV"))
    return;
  /* on a quiet machine the spin is faster (992 particles on 2 threads:
   * 5.1e6 particle-steps/s spinning, 2.3e6 passive); the service always
   * waits passively: its jobs share the machine with each other by design,
   * and it runs for days through busy and quiet times */
  const int serve = argc >= 2 && !strcmp(argv[1], "serve");
  if (!serve && !sphsoil_machine_busy())
    return;
  if (setenv("OMP_WAIT_POLICY", "passive", 1) != 0)
    return;
  execv("/proc/self/exe", argv);
  unsetenv("OMP_WAIT_POLICY"); /* no /proc: run on as we are */
}

/* The options run and resume share: -o, --threads, --quiet and the
 * checkpoint intervals.  Returns 0, EXIT_USAGE, or -1 for "not one of
 * them" (argv[*i] is then the caller's). */
typedef struct run_opts {
  const char *out;
  int threads, quiet;
  double ckpt_every, ckpt_wall;
} run_opts;

static int run_option(const char *cmd, int argc, char **argv, int *i, run_opts *o)
{
  const char *a = argv[*i];
  if (!strcmp(a, "-o") && *i + 1 < argc) {
    o->out = argv[++*i];
  } else if (!strcmp(a, "--threads") && *i + 1 < argc) {
    char *end;
    long t = strtol(argv[++*i], &end, 10);
    if (*end || t < 0 || t > 1024) {
      fprintf(stderr, "sphsoil %s: --threads must be an integer >= 0, got '%s'\n", cmd, argv[*i]);
      return EXIT_USAGE;
    }
    o->threads = (int)t;
  } else if (!strcmp(a, "--quiet") || !strcmp(a, "-q")) {
    o->quiet = 1;
  } else if (!strcmp(a, "--checkpoint-every") && *i + 1 < argc) {
    if ((o->ckpt_every = parse_seconds(cmd, a, argv[++*i])) < 0)
      return EXIT_USAGE;
  } else if (!strcmp(a, "--checkpoint-wall") && *i + 1 < argc) {
    if ((o->ckpt_wall = parse_seconds(cmd, a, argv[++*i])) < 0)
      return EXIT_USAGE;
  } else {
    return -1;
  }
  return 0;
}

static int cmd_run(int argc, char **argv)
{
  const char *case_path = NULL;
  run_opts o = {NULL, 0, 0, 0.0, 0.0}; /* threads 0: by the particle count */
  for (int i = 0; i < argc; i++) {
    const int r = run_option("run", argc, argv, &i, &o);
    if (r > 0)
      return r;
    if (r == 0)
      continue;
    if (argv[i][0] == '-' || case_path) {
      fprintf(stderr, "sphsoil run: unexpected argument '%s'\n%s", argv[i], usage_text);
      return EXIT_USAGE;
    }
    case_path = argv[i];
  }
  if (!case_path) {
    fputs("usage: sphsoil run CASE.json [-o OUT.h5] [--threads N] [--quiet] "
          "[--checkpoint-every T] [--checkpoint-wall W]\n",
          stderr);
    return EXIT_USAGE;
  }
  sphsoil_case *c = NULL;
  int rc = load_case(case_path, &c);
  if (rc)
    return rc;
  char *def_out = o.out ? NULL : default_output(c, case_path);
  const char *out_path = o.out ? o.out : def_out;
  if (sphsoil_case_search_stage(c) >= 0) {
    /* the case carries a factor-of-safety search (docs/design.md section 2.20) */
    rc = fos_run_case(c, case_path, out_path, o.threads, o.quiet);
    sphsoil_case_destroy(c);
    free(def_out);
    return rc;
  }
  if (!o.quiet)
    fprintf(stderr, "%s: %zu particles, %.4g s simulated, ~%.3g steps, %s -> %s\n", case_path,
            sphsoil_case_particle_count(c), sphsoil_case_end_time(c),
            sphsoil_case_estimated_steps(c), threads_text(o.threads), out_path);
  char err[1024];
  sphsoil_sim *sim = NULL;
  sphsoil_status st = sphsoil_sim_create(c, &sim, err, sizeof err);
  sphsoil_case_destroy(c);
  if (st != SPHSOIL_OK) {
    fprintf(stderr, "sphsoil: %s\n", err);
    free(def_out);
    return st == SPHSOIL_ERR_CASE ? EXIT_CASE : EXIT_INTERNAL;
  }
  sphsoil_sim_set_threads(sim, o.threads);
  if (sphsoil_sim_open_output(sim, out_path) != SPHSOIL_OK ||
      ((o.ckpt_every > 0 || o.ckpt_wall > 0) &&
       sphsoil_sim_set_checkpoint(sim, NULL, o.ckpt_every, o.ckpt_wall) != SPHSOIL_OK)) {
    fprintf(stderr, "sphsoil: %s\n", sphsoil_sim_errmsg(sim));
    sphsoil_sim_destroy(sim);
    free(def_out);
    return EXIT_IO;
  }
  rc = run_to_end(sim, out_path, o.quiet);
  free(def_out);
  return rc;
}

/* sphsoil resume OUT.h5: continue the run that wrote OUT.h5 from its last
 * checkpoint (OUT.ckpt), with the case stored there, into OUT.h5 (or -o). */
static int cmd_resume(int argc, char **argv)
{
  const char *result = NULL;
  run_opts o = {NULL, 0, 0, 0.0, 0.0}; /* threads 0: by the particle count */
  for (int i = 0; i < argc; i++) {
    const int r = run_option("resume", argc, argv, &i, &o);
    if (r > 0)
      return r;
    if (r == 0)
      continue;
    if (argv[i][0] == '-' || result) {
      fprintf(stderr, "sphsoil resume: unexpected argument '%s'\n%s", argv[i], usage_text);
      return EXIT_USAGE;
    }
    result = argv[i];
  }
  if (!result) {
    fputs("usage: sphsoil resume OUT.h5 [-o NEW.h5] [--threads N] [--quiet] "
          "[--checkpoint-every T] [--checkpoint-wall W]\n",
          stderr);
    return EXIT_USAGE;
  }
  char ckpt[4096], err[1024];
  if (sphsoil_checkpoint_default_path(result, ckpt, sizeof ckpt) != SPHSOIL_OK) {
    fprintf(stderr, "sphsoil resume: path too long: %s\n", result);
    return EXIT_USAGE;
  }
  if (access(ckpt, F_OK) != 0) {
    sphsoil_result *r = NULL;
    if (sphsoil_result_open(result, &r, err, sizeof err) == SPHSOIL_OK &&
        strcmp(sphsoil_result_stop_reason(r), "finished") == 0) {
      fprintf(stderr, "sphsoil resume: %s is finished: nothing to resume\n", result);
      sphsoil_result_close(r);
      return 0;
    }
    sphsoil_result_close(r);
    fprintf(stderr,
            "sphsoil resume: no checkpoint %s: the run wrote none (run it with "
            "--checkpoint-every), so it can only be run again\n",
            ckpt);
    return EXIT_IO;
  }
  sphsoil_sim *sim = NULL;
  sphsoil_status st = sphsoil_sim_create_from_checkpoint(ckpt, NULL, &sim, err, sizeof err);
  if (st != SPHSOIL_OK) {
    fprintf(stderr, "sphsoil resume: %s\n", err);
    return st == SPHSOIL_ERR_CASE ? EXIT_CASE : st == SPHSOIL_ERR_NOMEM ? EXIT_INTERNAL : EXIT_IO;
  }
  sphsoil_sim_set_threads(sim, o.threads);
  const char *out_path = o.out ? o.out : result;
  if (sphsoil_sim_resume_output(sim, result, out_path) != SPHSOIL_OK) {
    fprintf(stderr, "sphsoil resume: %s\n", sphsoil_sim_errmsg(sim));
    sphsoil_sim_destroy(sim);
    return EXIT_IO;
  }
  if (o.ckpt_every > 0 || o.ckpt_wall > 0) {
    char np[4096];
    sphsoil_checkpoint_default_path(out_path, np, sizeof np);
    sphsoil_sim_set_checkpoint(sim, np, o.ckpt_every, o.ckpt_wall);
  }
  if (!o.quiet)
    fprintf(stderr, "%s: resumed from %s at t = %.6g s (step %ld), %s -> %s\n", result, ckpt,
            sphsoil_sim_time(sim), sphsoil_sim_step(sim), threads_text(o.threads), out_path);
  return run_to_end(sim, out_path, o.quiet);
}

int main(int argc, char **argv)
{
  passive_waits(argc, argv);
  if (argc < 2) {
    fputs(usage_text, stderr);
    return EXIT_USAGE;
  }
  const char *cmd = argv[1];
  if (!strcmp(cmd, "run"))
    return cmd_run(argc - 2, argv + 2);
  if (!strcmp(cmd, "resume"))
    return cmd_resume(argc - 2, argv + 2);
  if (!strcmp(cmd, "check"))
    return cmd_check(argc - 2, argv + 2);
  if (!strcmp(cmd, "serve"))
    return serve_main(argc - 2, argv + 2);
  if (!strcmp(cmd, "plot"))
    return plot_main(argc - 2, argv + 2);
  if (!strcmp(cmd, "fos"))
    return fos_main(argc - 2, argv + 2, 0);
  if (!strcmp(cmd, "ky"))
    return fos_main(argc - 2, argv + 2, 1);
  if (!strcmp(cmd, "newmark"))
    return newmark_main(argc - 2, argv + 2);
  if (!strcmp(cmd, "reference")) {
    fputs(sphsoil_case_reference_markdown(), stdout);
    return 0;
  }
  if (!strcmp(cmd, "version") || !strcmp(cmd, "--version")) {
    printf("sphsoil %s\n", sphsoil_version_string());
    return 0;
  }
  if (!strcmp(cmd, "help") || !strcmp(cmd, "--help") || !strcmp(cmd, "-h")) {
    fputs(usage_text, stdout);
    return 0;
  }
  fprintf(stderr, "sphsoil: unknown command '%s'\n%s", cmd, usage_text);
  return EXIT_USAGE;
}
