/*
 * fos.c -- `sphsoil fos CASE` and `sphsoil ky CASE`: the factor of safety
 * by strength reduction and the yield acceleration, searched by the
 * library (sphsoil_fos_*, docs/design.md section 2.20).  Prints one line per
 * trial and the bracket; exit codes as `run` (docs/design.md section 8),
 * plus 7 when the value lies outside the searched range.
 */
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "sphsoil.h"

/* The default duration check: the lowest failing trial again with the
 * settling stages twice as long (sphsoil_fos_check_duration). */
#define FOS_DURATION_CHECK 2.0

enum { EXIT_USAGE = 1, EXIT_CASE = 2, EXIT_UNSTABLE = 3, EXIT_IO = 4, EXIT_STOPPED = 5 };
enum { EXIT_INTERNAL = 6, EXIT_OUT_OF_RANGE = 7 };

static sphsoil_fos *volatile g_search;

static void on_signal(int sig)
{
  (void)sig;
  if (g_search)
    sphsoil_fos_request_stop(g_search);
}

static int parse_double(const char *s, double *out)
{
  char *end;
  *out = strtod(s, &end);
  return end != s && *end == '\0';
}

static int exit_for(sphsoil_status st)
{
  switch (st) {
  case SPHSOIL_OK: return 0;
  case SPHSOIL_ERR_CASE: return EXIT_CASE;
  case SPHSOIL_ERR_UNSTABLE: return EXIT_UNSTABLE;
  case SPHSOIL_ERR_IO:
  case SPHSOIL_ERR_HDF5: return EXIT_IO;
  case SPHSOIL_STOPPED: return EXIT_STOPPED;
  case SPHSOIL_ERR_RANGE: return EXIT_OUT_OF_RANGE;
  default: return EXIT_INTERNAL;
  }
}

static int search_loop(sphsoil_fos *f, const char *cmd, const char *out, int quiet,
                       int yield_acceleration, double check);

int fos_run_case(const sphsoil_case *c, const char *case_path, const char *out, int threads,
                 int quiet)
{
  char err[1024];
  sphsoil_fos *f = NULL;
  sphsoil_status st = sphsoil_fos_create(c, SPHSOIL_SEARCH_STRENGTH, &f, err, sizeof err);
  if (st != SPHSOIL_OK) {
    fprintf(stderr, "sphsoil run: %s: %s\n", case_path, err);
    return exit_for(st);
  }
  if ((st = sphsoil_fos_set_output(f, out)) != SPHSOIL_OK) {
    fprintf(stderr, "sphsoil run: %s\n", sphsoil_fos_errmsg(f));
    sphsoil_fos_destroy(f);
    return exit_for(st);
  }
  sphsoil_fos_set_threads(f, threads);
  if (!quiet)
    printf("%s: stage %d is a strength_reduction stage: searching the factor of safety\n",
           case_path, sphsoil_case_search_stage(c));
  return search_loop(f, "run", out, quiet, 0, FOS_DURATION_CHECK);
}

int fos_main(int argc, char **argv, int yield_acceleration)
{
  const char *cmd = yield_acceleration ? "ky" : "fos";
  const char *case_path = NULL, *out = NULL;
  double lo = 0, hi = 0, tol = 0;
  int have_range = 0, have_tol = 0, quiet = 0, direction = 0;
  double check = FOS_DURATION_CHECK;
  long threads = sysconf(_SC_NPROCESSORS_ONLN);
  if (threads < 1)
    threads = 1;
  for (int i = 0; i < argc; i++) {
    if (!strcmp(argv[i], "-o") && i + 1 < argc) {
      out = argv[++i];
    } else if (!strcmp(argv[i], "--threads") && i + 1 < argc) {
      char *end;
      threads = strtol(argv[++i], &end, 10);
      if (*end || threads < 1 || threads > 1024) {
        fprintf(stderr, "sphsoil %s: --threads must be an integer >= 1, got '%s'\n", cmd, argv[i]);
        return EXIT_USAGE;
      }
    } else if (!strcmp(argv[i], "--range") && i + 2 < argc) {
      if (!parse_double(argv[i + 1], &lo) || !parse_double(argv[i + 2], &hi)) {
        fprintf(stderr, "sphsoil %s: --range needs two numbers, got '%s' '%s'\n", cmd, argv[i + 1],
                argv[i + 2]);
        return EXIT_USAGE;
      }
      have_range = 1;
      i += 2;
    } else if (!strcmp(argv[i], "--tolerance") && i + 1 < argc) {
      if (!parse_double(argv[++i], &tol)) {
        fprintf(stderr, "sphsoil %s: --tolerance needs a number, got '%s'\n", cmd, argv[i]);
        return EXIT_USAGE;
      }
      have_tol = 1;
    } else if (yield_acceleration && !strcmp(argv[i], "--direction") && i + 1 < argc) {
      i++;
      direction = !strcmp(argv[i], "+x") ? 1 : !strcmp(argv[i], "-x") ? -1 : 0;
      if (!direction) {
        fprintf(stderr, "sphsoil ky: --direction must be +x or -x, got '%s'\n", argv[i]);
        return EXIT_USAGE;
      }
    } else if (!strcmp(argv[i], "--duration-check") && i + 1 < argc) {
      if (!parse_double(argv[++i], &check) || !(check > 1.0)) {
        fprintf(stderr, "sphsoil %s: --duration-check needs a factor > 1, got '%s'\n", cmd,
                argv[i]);
        return EXIT_USAGE;
      }
    } else if (!strcmp(argv[i], "--no-duration-check")) {
      check = 0.0;
    } else if (!strcmp(argv[i], "--quiet") || !strcmp(argv[i], "-q")) {
      quiet = 1;
    } else if (argv[i][0] == '-' || case_path) {
      fprintf(stderr, "sphsoil %s: unexpected argument '%s'\n", cmd, argv[i]);
      return EXIT_USAGE;
    } else {
      case_path = argv[i];
    }
  }
  if (!case_path) {
    fprintf(stderr,
            "usage: sphsoil %s CASE.json [-o OUT.h5] [--threads N] [--range LO HI] "
            "[--tolerance T]%s [--duration-check K | --no-duration-check] [--quiet]\n",
            cmd, yield_acceleration ? " [--direction +x|-x]" : "");
    return EXIT_USAGE;
  }
  sphsoil_case *c = NULL;
  sphsoil_status st = sphsoil_case_from_file(case_path, &c);
  if (st != SPHSOIL_OK) {
    fprintf(stderr, "sphsoil %s: %s: %s\n", cmd, case_path,
            c ? sphsoil_case_errmsg(c) : sphsoil_status_string(st));
    sphsoil_case_destroy(c);
    return st == SPHSOIL_ERR_IO ? EXIT_IO : st == SPHSOIL_ERR_NOMEM ? EXIT_INTERNAL : EXIT_CASE;
  }
  char err[1024];
  sphsoil_fos *f = NULL;
  st = sphsoil_fos_create(
      c, yield_acceleration ? SPHSOIL_SEARCH_ACCELERATION : SPHSOIL_SEARCH_STRENGTH, &f, err,
      sizeof err);
  sphsoil_case_destroy(c);
  if (st != SPHSOIL_OK) {
    fprintf(stderr, "sphsoil %s: %s: %s\n", cmd, case_path, err);
    return exit_for(st);
  }
  if ((have_range && (st = sphsoil_fos_set_range(f, lo, hi)) != SPHSOIL_OK) ||
      (have_tol && (st = sphsoil_fos_set_tolerance(f, tol)) != SPHSOIL_OK) ||
      (direction && (st = sphsoil_fos_set_direction(f, direction)) != SPHSOIL_OK) ||
      (out && (st = sphsoil_fos_set_output(f, out)) != SPHSOIL_OK)) {
    fprintf(stderr, "sphsoil %s: %s\n", cmd, sphsoil_fos_errmsg(f));
    sphsoil_fos_destroy(f);
    return EXIT_USAGE;
  }
  sphsoil_fos_set_threads(f, (int)threads);
  return search_loop(f, cmd, out, quiet, yield_acceleration, check);
}

/* Run the search f to its end (and its run-out), one line per trial; the
 * exit code.  Destroys f. */
static int search_loop(sphsoil_fos *f, const char *cmd, const char *out, int quiet,
                       int yield_acceleration, double check)
{
  sphsoil_status st = SPHSOIL_OK;
  g_search = f;
  cli_catch_stop_signals(on_signal);
  const char *pname = yield_acceleration ? "k" : "F";
  double total = 0.0;
  while (!sphsoil_fos_done(f)) {
    st = sphsoil_fos_step(f);
    if (st != SPHSOIL_OK)
      break;
    size_t i = sphsoil_fos_trial_count(f) - 1;
    double p, wall;
    int failed;
    const char *why;
    sphsoil_fos_trial(f, i, &p, &failed, &wall, &why);
    total += wall;
    if (!quiet)
      printf("trial %2zu  %s = %-10.6g %-7s  %6.1f s  (%s)\n", i + 1, pname, p,
             failed ? "fails" : "stable", wall, why);
    fflush(stdout);
  }
  int checked = 0, still_fails = 1;
  double check_wall = 0.0;
  if (st == SPHSOIL_OK && check > 1.0 && sphsoil_fos_result(f, NULL, NULL, NULL) == SPHSOIL_OK) {
    double p;
    sphsoil_fos_result(f, NULL, NULL, &p);
    if (!quiet)
      printf("duration check: %s = %.6g again with the settling stages %g x as long ...\n", pname,
             p, check);
    fflush(stdout);
    st = sphsoil_fos_check_duration(f, check, &still_fails);
    if (st == SPHSOIL_OK) {
      const char *why;
      sphsoil_fos_duration_check(f, NULL, NULL, NULL, &check_wall, &why);
      total += check_wall;
      checked = 1;
      if (!quiet)
        printf("duration check: %s  %6.1f s  (%s)\n", still_fails ? "fails" : "stable", check_wall,
               why);
    }
  }
  if (st == SPHSOIL_OK && out && sphsoil_fos_has_run_out(f) &&
      sphsoil_fos_result(f, NULL, NULL, NULL) == SPHSOIL_OK) {
    double F;
    sphsoil_fos_result(f, NULL, NULL, &F);
    if (!quiet)
      printf("run-out: the lowest failing trial (F = %.6g) on through the stages after the "
             "search stage -> %s\n",
             F, out);
    fflush(stdout);
    st = sphsoil_fos_run_out(f);
  }
  g_search = NULL;
  if (st != SPHSOIL_OK) {
    fprintf(stderr, "sphsoil %s: %s\n", cmd, sphsoil_fos_errmsg(f));
    sphsoil_fos_destroy(f);
    return exit_for(st);
  }
  double v, s_lo, s_hi;
  st = sphsoil_fos_result(f, &v, &s_lo, &s_hi);
  if (st != SPHSOIL_OK) {
    fprintf(stderr, "sphsoil %s: %s\n", cmd, sphsoil_fos_errmsg(f));
  } else if (yield_acceleration) {
    printf("yield acceleration k_y = %.6g m/s^2 = %.4g g (stable at %.6g, fails at %.6g)\n", v,
           v / 9.80665, s_lo, s_hi);
  } else {
    printf("factor of safety F = %.6g (stable at %.6g, fails at %.6g)\n", v, s_lo, s_hi);
  }
  if (st == SPHSOIL_OK && checked && !still_fails)
    fprintf(stderr,
            "sphsoil %s: warning: the lowest failing trial settles when its settling stages run "
            "%g x as long: the value is a lower bound for the stated time; lengthen the "
            "settling stages' duration (docs/design.md section 2.20)\n",
            cmd, check);
  else if (st == SPHSOIL_OK && checked && !quiet)
    printf("duration check: the lowest failing trial fails also with the settling stages %g x as "
           "long\n",
           check);
  printf("trials %zu%s, wall time %.1f s%s%s\n", sphsoil_fos_trial_count(f),
         checked ? " and the duration check" : "", total,
         out && st == SPHSOIL_OK ? ", mechanism (lowest failing trial) in " : "",
         out && st == SPHSOIL_OK ? out : "");
  sphsoil_fos_destroy(f);
  return exit_for(st);
}

int newmark_main(int argc, char **argv)
{
  const char *path = NULL, *base_dir = NULL;
  double ky = 0.0;
  int have_ky = 0, direction = -1;
  for (int i = 0; i < argc; i++) {
    if (!strcmp(argv[i], "--ky") && i + 1 < argc) {
      if (!parse_double(argv[++i], &ky)) {
        fprintf(stderr, "sphsoil newmark: --ky needs a number (m/s^2), got '%s'\n", argv[i]);
        return EXIT_USAGE;
      }
      have_ky = 1;
    } else if (!strcmp(argv[i], "--base-dir") && i + 1 < argc) {
      base_dir = argv[++i];
    } else if (!strcmp(argv[i], "--direction") && i + 1 < argc) {
      i++;
      direction = !strcmp(argv[i], "+x") ? 1 : !strcmp(argv[i], "-x") ? -1 : 0;
      if (!direction) {
        fprintf(stderr, "sphsoil newmark: --direction must be +x or -x, got '%s'\n", argv[i]);
        return EXIT_USAGE;
      }
    } else if (argv[i][0] == '-' || path) {
      fprintf(stderr, "sphsoil newmark: unexpected argument '%s'\n", argv[i]);
      return EXIT_USAGE;
    } else {
      path = argv[i];
    }
  }
  if (!path || !have_ky) {
    fputs("usage: sphsoil newmark RESULT.h5 --ky K [--direction +x|-x] [--base-dir DIR]\n", stderr);
    return EXIT_USAGE;
  }
  /* record files named by the stored case resolve against DIR (the case
   * file's directory when it was run; default: the current directory) */
  char err[1024];
  sphsoil_status st = sphsoil_result_add_newmark(path, ky, direction, base_dir, err, sizeof err);
  if (st != SPHSOIL_OK) {
    fprintf(stderr, "sphsoil newmark: %s\n", err);
    return st == SPHSOIL_ERR_ARG ? EXIT_USAGE : exit_for(st);
  }
  sphsoil_result *r = NULL;
  if (sphsoil_result_open(path, &r, err, sizeof err) == SPHSOIL_OK) {
    size_t n = sphsoil_result_series_length(r);
    double *v = malloc((n ? n : 1) * sizeof *v);
    if (v && n && sphsoil_result_read_series(r, "newmark_displacement", v, n) == SPHSOIL_OK)
      printf("%s: newmark_displacement written (k_y = %g m/s^2 toward %s): %.6g m at the end\n",
             path, ky, direction < 0 ? "-x" : "+x", v[n - 1]);
    free(v);
    sphsoil_result_close(r);
  }
  return 0;
}
