/*
 * serve.c -- `sphsoil serve`: options, start-up and shutdown of the HTTP
 * job service (see svc.h for how it is put together, docs/service.md for
 * how to use it).
 *
 * Signals: SIGTERM and SIGINT are blocked in every thread and taken by the
 * main thread with sigwait, so no handler runs inside the library or
 * libmicrohttpd.  A clean stop closes the listening socket, stops the
 * running jobs and queues them again, and exits 0.
 */
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <pthread.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cli.h"
#include "render.h"
#include "sphsoil.h"
#include "svc.h"

enum { SERVE_EXIT_USAGE = 1, SERVE_EXIT_IO = 4, SERVE_EXIT_INTERNAL = 6 };

static const char help_text[] =
    "usage: sphsoil serve [options]\n"
    "\n"
    "The HTTP job service: POST a JSON case, poll its progress, download the HDF5\n"
    "result.  Jobs persist in --data and survive a restart.  A browser on\n"
    "http://ADDR:PORT/ shows the web page: jobs, a form to submit a case, pictures.\n"
    "\n"
    "options:\n"
    "  --listen ADDR             numeric IPv4/IPv6 address to listen on (127.0.0.1)\n"
    "  --port N                  TCP port (8080); 0 picks a free port.  At start the\n"
    "                            service prints \"listening on http://ADDR:PORT\" to stdout\n"
    "  --data DIR                job folders live in DIR/jobs (./sphsoil-data)\n"
    "  --workers N               jobs that run at the same time (1)\n"
    "  --threads N               OpenMP threads per job (cores / workers, at least 1)\n"
    "  --checkpoint-every S      checkpoint running jobs every S s of wall time (60;\n"
    "                            0: never); after a stop or a crash a job resumes\n"
    "                            exactly from its last checkpoint\n"
    "  --max-body BYTES          largest POST body, suffix K, M or G allowed (8M)\n"
    "  --max-particles N         particles per job (2e6)\n"
    "  --max-particle-steps N    particles x estimated time steps per job (1e12)\n"
    "  --max-queue N             jobs waiting to run, not counting running ones (100)\n"
    "  --max-connections N       concurrent HTTP connections (256)\n"
    "  --allow-files DIR         accept cases whose ground-motion records name a\n"
    "                            \"file\": names resolve inside DIR only (relative, no\n"
    "                            \"..\"); without it every file reference is refused\n"
    "  --cases DIR               example cases for the web page: DIR/<name>.json\n"
    "                            (default ./cases when that folder exists)\n"
    "  -h, --help                this text\n"
    "\n"
    "environment:\n"
    "  SPHSOIL_TOKEN             when set, every request but GET /health and the web\n"
    "                            page's files (/, /app.js, /app.css) needs\n"
    "                            \"Authorization: Bearer $SPHSOIL_TOKEN\" (else 401)\n"
    "\n";

/* Two strings: C99 compilers need only take 4095 characters in one. */
static const char help_endpoints[] =
    "endpoints (JSON unless stated; errors are application/problem+json, RFC 9457):\n"
    "  POST   /jobs              submit a case (body: the case JSON): 201 + Location;\n"
    "                            400 malformed JSON or invalid case (every error with\n"
    "                            its JSON path), 413 body too large, 422 too many\n"
    "                            particles / particle-steps or a refused file, 503 +\n"
    "                            Retry-After when the queue is full\n"
    "  GET    /jobs              all jobs, newest first\n"
    "  GET    /jobs/ID           status (queued running succeeded failed cancelled),\n"
    "                            progress 0..1, simulated time, step, particles,\n"
    "                            submitted/started/finished (RFC 3339 UTC), error\n"
    "  DELETE /jobs/ID           cancel a queued or running job (200; 202 if it has not\n"
    "                            stopped within 1 s); delete a finished one (204)\n"
    "  GET    /jobs/ID/result    the HDF5 result (application/x-hdf5); 409 while the\n"
    "                            job is queued or running\n"
    "  GET    /jobs/ID/series    the series as JSON columns {\"time\": [...], ...}; while\n"
    "                            the job runs, those recorded so far (header\n"
    "                            Sphsoil-Series: partial); 409 while queued\n"
    "  GET    /jobs/ID/series/list  the series' names, units and descriptions\n"
    "                            {\"series\": [{\"name\", \"units\", \"description\"}]}\n"
    "  GET    /jobs/ID/case      the case as submitted\n"
    "  GET    /jobs/ID/plot.png  a field map of the result (image/png); query: field,\n"
    "                            frame (-1: last), magnify, width, height, kind\n"
    "                            (all|soil); 400 for a bad parameter, 409 while the\n"
    "                            job is queued or running\n"
    "  GET    /jobs/ID/series.png  series y (comma list) against series x; query: x, y,\n"
    "                            width, height\n"
    "  GET    /                  the web page (HTML; its script /app.js, style /app.css)\n"
    "  GET    /examples          the example cases of --cases; /examples/NAME one of them\n"
    "  GET    /fields            the fields a field map can show, with units\n"
    "  GET    /health            {\"status\":\"ok\"} (no token needed)\n"
    "  GET    /version           library and case schema version\n"
    "  GET    /problems/NAME     what an error type means\n"
    "\n"
    "On SIGTERM or SIGINT the service stops: running jobs are stopped and queued\n"
    "again.  After a restart (also after a crash) jobs that were queued or running\n"
    "run again from the start, in submission order; finished jobs stay available.\n"
    "Access log lines go to stderr: time client method path status bytes duration.\n"
    "\n"
    "exit codes: 0 stopped by SIGTERM/SIGINT, 1 usage, 4 data folder or port not\n"
    "            usable, 6 out of memory or internal error\n";

static int usage_error(const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 1, 2)))
#endif
    ;

static int usage_error(const char *fmt, ...)
{
  va_list ap;
  va_start(ap, fmt);
  fputs("sphsoil serve: ", stderr);
  vfprintf(stderr, fmt, ap);
  fputs("\n(sphsoil serve --help lists the options)\n", stderr);
  va_end(ap);
  return SERVE_EXIT_USAGE;
}

static int parse_long(const char *s, long lo, long hi, long *out)
{
  char *end;
  errno = 0;
  long v = strtol(s, &end, 10);
  if (errno || end == s || *end || v < lo || v > hi)
    return -1;
  *out = v;
  return 0;
}

/* A positive count written as an integer or in exponent form (2e6). */
static int parse_count(const char *s, double *out)
{
  char *end;
  errno = 0;
  double v = strtod(s, &end);
  if (errno || end == s || *end || !(v >= 1) || !isfinite(v))
    return -1;
  *out = v;
  return 0;
}

static int parse_size(const char *s, size_t *out)
{
  char *end;
  errno = 0;
  unsigned long long v = strtoull(s, &end, 10);
  if (errno || end == s || s[0] == '-')
    return -1;
  unsigned long long mul = 1;
  if (*end == 'K' || *end == 'k')
    mul = 1ull << 10;
  else if (*end == 'M' || *end == 'm')
    mul = 1ull << 20;
  else if (*end == 'G' || *end == 'g')
    mul = 1ull << 30;
  if (mul > 1) {
    end++;
    if (!strcmp(end, "iB") || !strcmp(end, "B"))
      end += strlen(end);
  }
  if (*end || v == 0 || v > SIZE_MAX / mul)
    return -1;
  *out = (size_t)(v * mul);
  return 0;
}

/* One option and its value into cfg (--allow-files and --cases into
 * *allow_arg, *cases_arg).  -1 when taken, else the exit code. */
static int take_option(svc_config *cfg, const char *name, const char *val, const char **allow_arg,
                       const char **cases_arg)
{
  long l;
  if (!strcmp(name, "--listen")) {
    cfg->listen_addr = val;
  } else if (!strcmp(name, "--port")) {
    if (parse_long(val, 0, 65535, &l))
      return usage_error("--port: '%s' is not a port number (0..65535)", val);
    cfg->port = (int)l;
  } else if (!strcmp(name, "--data")) {
    if (!val[0])
      return usage_error("--data: empty folder name");
    cfg->data_dir = val;
  } else if (!strcmp(name, "--workers")) {
    if (parse_long(val, 1, 256, &l))
      return usage_error("--workers: '%s' is not an integer in 1..256", val);
    cfg->workers = (int)l;
  } else if (!strcmp(name, "--threads")) {
    if (parse_long(val, 1, 1024, &l))
      return usage_error("--threads: '%s' is not an integer in 1..1024", val);
    cfg->threads = (int)l;
  } else if (!strcmp(name, "--checkpoint-every")) {
    char *end;
    const double v = strtod(val, &end);
    if (*end || !(v >= 0.0) || !isfinite(v))
      return usage_error("--checkpoint-every: '%s' is not a number of seconds >= 0", val);
    cfg->checkpoint_wall = v;
  } else if (!strcmp(name, "--max-body")) {
    if (parse_size(val, &cfg->max_body))
      return usage_error("--max-body: '%s' is not a size (bytes, or with K, M, G)", val);
  } else if (!strcmp(name, "--max-particles")) {
    if (parse_count(val, &cfg->max_particles))
      return usage_error("--max-particles: '%s' is not a number >= 1", val);
  } else if (!strcmp(name, "--max-particle-steps")) {
    if (parse_count(val, &cfg->max_particle_steps))
      return usage_error("--max-particle-steps: '%s' is not a number >= 1", val);
  } else if (!strcmp(name, "--max-queue")) {
    if (parse_long(val, 1, 1000000, &l))
      return usage_error("--max-queue: '%s' is not an integer in 1..1000000", val);
    cfg->max_queue = (int)l;
  } else if (!strcmp(name, "--max-connections")) {
    if (parse_long(val, 1, 10000, &l))
      return usage_error("--max-connections: '%s' is not an integer in 1..10000", val);
    cfg->max_connections = (unsigned)l;
  } else if (!strcmp(name, "--allow-files")) {
    *allow_arg = val;
  } else if (!strcmp(name, "--cases")) {
    *cases_arg = val;
  } else {
    return usage_error("unknown option '%s'", name);
  }
  return -1;
}

/* The command line (--opt VALUE or --opt=VALUE).  -1 to go on, else the
 * exit code (0 after --help). */
static int parse_options(int argc, char **argv, svc_config *cfg, const char **allow_arg,
                         const char **cases_arg)
{
  for (int i = 0; i < argc; i++) {
    const char *opt = argv[i];
    if (!strcmp(opt, "-h") || !strcmp(opt, "--help")) {
      fputs(help_text, stdout);
      fputs(help_endpoints, stdout);
      return 0;
    }
    char name[32];
    const char *val = NULL, *eq = strchr(opt, '=');
    if (strncmp(opt, "--", 2) || (eq && (size_t)(eq - opt) >= sizeof name))
      return usage_error("unexpected argument '%s'", opt);
    if (eq) {
      memcpy(name, opt, (size_t)(eq - opt));
      name[eq - opt] = '\0';
      val = eq + 1;
    } else {
      snprintf(name, sizeof name, "%s", opt);
      if (i + 1 >= argc)
        return usage_error("%s needs a value", opt);
      val = argv[++i];
    }
    const int rc = take_option(cfg, name, val, allow_arg, cases_arg);
    if (rc >= 0)
      return rc;
  }
  return -1;
}

/* The token from the environment, the folders of --allow-files and
 * --cases (resolved into allow_real and cases_real, PATH_MAX each).  -1
 * when fine, else the exit code. */
static int resolve_config(svc_config *cfg, const char *allow_arg, const char *cases_arg,
                          char *allow_real, char *cases_real)
{
  const char *tok = getenv("SPHSOIL_TOKEN");
  if (tok && !tok[0]) {
    fputs("sphsoil serve: SPHSOIL_TOKEN is set but empty; unset it or give a token\n", stderr);
    return SERVE_EXIT_USAGE;
  }
  cfg->token = tok;
  if (allow_arg) {
    struct stat st;
    if (!realpath(allow_arg, allow_real) || stat(allow_real, &st) || !S_ISDIR(st.st_mode))
      return usage_error("--allow-files: '%s' is not a folder", allow_arg);
    cfg->allow_files = allow_real;
  }
  /* The examples: --cases DIR must be a folder; without it ./cases is used
   * when it is one, else there are none. */
  struct stat st;
  const char *dir = cases_arg ? cases_arg : "./cases";
  const int ok = realpath(dir, cases_real) && !stat(cases_real, &st) && S_ISDIR(st.st_mode);
  if (!ok && cases_arg)
    return usage_error("--cases: '%s' is not a folder", cases_arg);
  cfg->cases_dir = ok ? cases_real : NULL;
  return -1;
}

/* Start the store, the HTTP server and the workers; wait for SIGTERM or
 * SIGINT (blocked in stop_set); stop.  Returns the exit code. */
static int run_service(const svc_config *cfg, sigset_t *stop_set)
{
  char err[1024];
  jobs *J = NULL;
  if (jobs_open(&J, cfg, err, sizeof err)) {
    fprintf(stderr, "sphsoil serve: %s\n", err);
    return SERVE_EXIT_IO;
  }
  svc_http *h = NULL;
  int port = 0;
  if (svc_http_start(&h, cfg, J, &port, err, sizeof err)) {
    fprintf(stderr, "sphsoil serve: %s\n", err);
    jobs_close(J);
    return SERVE_EXIT_IO;
  }
  if (jobs_start(J, err, sizeof err)) {
    fprintf(stderr, "sphsoil serve: %s\n", err);
    svc_http_stop(h);
    jobs_shutdown(J);
    jobs_close(J);
    return SERVE_EXIT_INTERNAL;
  }
  const int v6 = strchr(cfg->listen_addr, ':') != NULL;
  printf("listening on http://%s%s%s:%d\n", v6 ? "[" : "", cfg->listen_addr, v6 ? "]" : "", port);
  fflush(stdout);
  size_t loaded, requeued;
  jobs_counts(J, &loaded, &requeued);
  svc_log("version %s, data %s, %zu job%s loaded (%zu to run again), %d worker%s x %d "
          "thread%s, token %s, files %s, examples %s",
          sphsoil_version_string(), cfg->data_dir, loaded, loaded == 1 ? "" : "s", requeued,
          cfg->workers, cfg->workers == 1 ? "" : "s", cfg->threads, cfg->threads == 1 ? "" : "s",
          cfg->token ? "required" : "not required", cfg->allow_files ? cfg->allow_files : "refused",
          cfg->cases_dir ? cfg->cases_dir : "none");

  int sig = 0;
  while (sigwait(stop_set, &sig) != 0)
    ;
  svc_log("%s: stopping; running jobs will run again at the next start",
          sig == SIGTERM ? "SIGTERM" : "SIGINT");
  svc_http_stop(h);
  jobs_shutdown(J);
  jobs_close(J);
  /* The connection threads are joined, so nothing draws any more: drop
   * the font caches of the pictures (leak checkers see a clean exit). */
  render_release_caches();
  svc_log("stopped");
  return 0;
}

int serve_main(int argc, char **argv)
{
  svc_config cfg = {.listen_addr = "127.0.0.1",
                    .port = 8080,
                    .data_dir = "./sphsoil-data",
                    .workers = 1,
                    .threads = 0, /* 0: the cores shared out among the workers */
                    .checkpoint_wall = 60.0,
                    .max_body = (size_t)8 << 20,
                    .max_particles = 2e6,
                    .max_particle_steps = 1e12,
                    .max_queue = 100,
                    .max_connections = 256,
                    .allow_files = NULL,
                    .cases_dir = NULL,
                    .token = NULL};
  const char *allow_arg = NULL, *cases_arg = NULL;
  char allow_real[PATH_MAX], cases_real[PATH_MAX];
  int rc = parse_options(argc, argv, &cfg, &allow_arg, &cases_arg);
  if (rc < 0)
    rc = resolve_config(&cfg, allow_arg, cases_arg, allow_real, cases_real);
  if (rc >= 0)
    return rc;
  /* Workers and their jobs' threads sized together: N jobs at once do not
   * oversubscribe the machine unless the user asks for it. */
  long cores = sysconf(_SC_NPROCESSORS_ONLN);
  cores = cores < 1 ? 1 : cores;
  if (cfg.threads == 0)
    cfg.threads = cores / cfg.workers > 1 ? (int)(cores / cfg.workers) : 1;
  else if ((long)cfg.workers * cfg.threads > cores)
    svc_log("warning: %d workers x %d threads > %ld cores: concurrent jobs will wait for "
            "each other's cores",
            cfg.workers, cfg.threads, cores);

  /* Before any thread exists: every thread inherits the blocked set, and
   * only the sigwait in run_service receives these signals. */
  sigset_t stop_set;
  sigemptyset(&stop_set);
  sigaddset(&stop_set, SIGTERM);
  sigaddset(&stop_set, SIGINT);
  pthread_sigmask(SIG_BLOCK, &stop_set, NULL);
  signal(SIGPIPE, SIG_IGN);
  return run_service(&cfg, &stop_set);
}
