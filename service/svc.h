/*
 * svc.h -- internals of `sphsoil serve`, the HTTP job service.
 *
 * The service is three layers, one file each:
 *   service/serve.c   options, --help, start-up and shutdown (serve_main)
 *   service/http.c    the libmicrohttpd handler: routing, auth, limits,
 *                     problem+json answers, access log (svc_http_*)
 *   service/jobs.c    the job store: persistence under --data, the queue
 *                     and the worker threads that run the library (jobs_*)
 * with small helpers in service/svc_util.c (time stamps, ids, files),
 * service/series.c (series as JSON) and service/case_policy.c (file
 * references in cases), and service/web.c: the web page (compiled in from
 * service/web/), the example cases of --cases and PNG pictures of results.
 */
#ifndef SPHSOIL_SVC_H
#define SPHSOIL_SVC_H

#include <stddef.h>
#include <stdint.h>

#include <cjson/cJSON.h>

#include "sphsoil.h"

/* ---- configuration (filled by serve.c, read-only afterwards) ---------- */

typedef struct svc_config {
  const char *listen_addr;   /* numeric IPv4 or IPv6 address */
  int port;                  /* 0: any free port */
  const char *data_dir;      /* job folders live in data_dir/jobs */
  int workers;               /* jobs run at the same time */
  int threads;               /* OpenMP threads per job */
  double checkpoint_wall;    /* s of wall time between a running job's checkpoints (0: none) */
  size_t max_body;           /* bytes of a POST body */
  double max_particles;      /* per job */
  double max_particle_steps; /* particles x estimated steps, per job */
  int max_queue;             /* jobs waiting (not running) */
  unsigned max_connections;  /* concurrent HTTP connections */
  const char *allow_files;   /* realpath of --allow-files, or NULL */
  const char *cases_dir;     /* realpath of --cases (the examples), or NULL */
  const char *token;         /* SPHSOIL_TOKEN, or NULL */
} svc_config;

/* ---- helpers (svc_util.c) --------------------------------------------- */

/* Wall clock, seconds since the epoch; monotonic clock, seconds. */
double svc_wall_now(void);
double svc_mono_now(void);
/* RFC 3339 UTC with milliseconds, "2025-01-31T12:00:00.000Z" (out >= 32). */
void svc_format_time(double epoch_s, char *out, size_t outlen);

/* One line on stderr: time stamp, "sphsoil serve: ", the message. */
void svc_log(const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 1, 2)))
#endif
    ;

/* 128 random bits from /dev/urandom as 32 lowercase hex characters + NUL.
 * 0 or -1. */
int svc_random_id(char out[33]);
/* 1 when s is exactly 32 lowercase hex characters (a job id). */
int svc_id_valid(const char *s);
/* Compare a secret in time that depends only on the lengths. 1 if equal. */
int svc_secret_equal(const char *given, size_t given_len, const char *expected,
                     size_t expected_len);

/* Write data to dir/name atomically: dir/name.tmp, fsync, rename, fsync
 * of dir.  0, or -1 with errno set. */
int svc_write_atomic(const char *dir, const char *name, const void *data, size_t len);
/* fsync a directory.  0 or -1. */
int svc_fsync_dir(const char *dir);
/* Remove a directory tree (files and sub-directories).  0 or -1. */
int svc_remove_tree(const char *path);
/* Read a whole file (NUL-terminated; *len without the NUL) of at most max
 * bytes.  NULL with errno set on failure (EFBIG when larger). */
char *svc_read_file(const char *path, size_t max, size_t *len);
/* snprintf into a fresh malloc'd string. */
char *svc_strfmt(const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 1, 2)))
#endif
    ;

/* ---- case policy (case_policy.c) -------------------------------------- */

/* Check every "file" key of a case document against the service's policy:
 * refused when allow_dir is NULL, else it must name a regular file inside
 * allow_dir (a realpath).  Appends {"path", "message"} objects to errors;
 * returns how many, or -1 when out of memory. */
int svc_case_file_policy(const cJSON *doc, const char *allow_dir, cJSON *errors);

/* ---- series (series.c) ----------------------------------------------- */

/* Series in memory, column-major: data[c * len + r]; with each column's
 * units and description as the library gives them
 * (sphsoil_sim_series_units, sphsoil_result_series_units). */
typedef struct svc_series {
  size_t ncols, len;
  char **names;
  char **units;
  char **descriptions;
  double *data;
} svc_series;

/* Allocate ncols x len (names, units, descriptions NULL), free (also of a
 * zeroed struct), copy:
 * 0 or -1 when out of memory (then *s is zeroed). */
int svc_series_alloc(svc_series *s, size_t ncols, size_t len);
void svc_series_free(svc_series *s);
int svc_series_copy(svc_series *dst, const svc_series *src);
/* The series a simulation has recorded so far (not while another thread
 * is inside sphsoil_sim_advance on it).  0 or -1. */
int svc_series_from_sim(const sphsoil_sim *sim, svc_series *s);
/* The series of a result file.  0, or -1 with a message in err. */
int svc_series_from_result(const char *path, svc_series *s, char *err, size_t errlen);
/* {"name": [values...], ...} in column order, numbers in the shortest
 * form that reads back exactly, NaN and infinities as null, and a
 * newline; malloc'd, NULL when out of memory. */
char *svc_series_to_json(const svc_series *s, size_t *len);
/* {"series": [{"name", "units", "description"}, ...], "count"}: what the
 * series are, without their values, from a snapshot or a result file.
 * NULL when out of memory. */
cJSON *svc_series_list(const svc_series *s);
cJSON *svc_series_list_result(const sphsoil_result *r);

/* ---- the job store (jobs.c) ------------------------------------------- */

typedef struct jobs jobs;

typedef enum jobs_rc {
  JOBS_OK = 0,
  JOBS_NOTFOUND, /* no such job */
  JOBS_FULL,     /* the queue is full */
  JOBS_CONFLICT, /* not possible in the job's state (e.g. result of a running job) */
  JOBS_NORESULT, /* the job ended without writing a result */
  JOBS_IO,       /* disk error */
  JOBS_NOMEM,
  JOBS_PENDING /* cancel requested, the job has not stopped yet */
} jobs_rc;

/* Open the store in cfg->data_dir: create the folders, take the lock
 * file, load every job and queue again those that were queued or running.
 * 0, or -1 with a message in err. */
int jobs_open(jobs **out, const svc_config *cfg, char *err, size_t errlen);
/* Start the worker threads.  0 or -1. */
int jobs_start(jobs *J, char *err, size_t errlen);
/* Stop: running jobs are stopped and queued again (not cancelled), the
 * workers joined.  Safe to call once, before jobs_close. */
void jobs_shutdown(jobs *J);
void jobs_close(jobs *J);
/* Jobs loaded at start, and how many of them were queued again. */
void jobs_counts(const jobs *J, size_t *loaded, size_t *requeued);

/* What the HTTP layer knows about a validated case. */
typedef struct jobs_case_info {
  const char *name;
  size_t particles;
  double estimated_steps;
  double end_time;
} jobs_case_info;

/* Accept a job: the case text (as submitted) and job.json are on disk and
 * fsync'd when this returns JOBS_OK; *desc gets the job description.
 * JOBS_FULL sets *retry_after_s. */
jobs_rc jobs_submit(jobs *J, const char *case_json, size_t len, const jobs_case_info *info,
                    cJSON **desc, int *retry_after_s, char *err, size_t errlen);
/* The description of one job (JOBS_NOTFOUND) or of all, newest first. */
jobs_rc jobs_describe(jobs *J, const char *id, cJSON **desc);
cJSON *jobs_list(jobs *J);
/* Cancel a queued or running job (waiting up to wait_s for a running one
 * to stop; JOBS_PENDING if it has not), or delete a finished one
 * (*deleted = 1, *desc NULL). */
jobs_rc jobs_delete(jobs *J, const char *id, double wait_s, cJSON **desc, int *deleted);

/* A file to send: an open descriptor the caller owns, its size, and the
 * name to offer the client. */
typedef struct jobs_file {
  int fd;
  uint64_t size;
  char filename[96];
} jobs_file;
/* The HDF5 result of a finished job (JOBS_CONFLICT while queued or
 * running, JOBS_NORESULT if there is none). */
jobs_rc jobs_open_result(jobs *J, const char *id, jobs_file *f);
/* The case as submitted. */
jobs_rc jobs_open_case(jobs *J, const char *id, jobs_file *f);
/* The result of a finished job opened for reading (the caller closes it
 * with sphsoil_result_close; the handle stays valid if the job is deleted
 * meanwhile).  JOBS_CONFLICT while queued or running, JOBS_NORESULT if
 * there is none, JOBS_IO with a message in err if it cannot be read. */
jobs_rc jobs_open_result_handle(jobs *J, const char *id, sphsoil_result **res, char *err,
                                size_t errlen);
/* The series as JSON columns.  A finished job's come from its result file
 * (f->fd set, *json NULL); a running job's are the worker's latest
 * snapshot (*json set, malloc'd, *partial = 1).  JOBS_CONFLICT while
 * queued. */
jobs_rc jobs_series(jobs *J, const char *id, jobs_file *f, char **json, size_t *json_len,
                    int *partial);
/* The names, units and descriptions of the series (svc_series_list): a
 * running job's from its latest snapshot (*partial = 1), a finished one's
 * from its result file.  JOBS_CONFLICT while queued or before the first
 * record, JOBS_NORESULT when there is no result, JOBS_IO (message in err)
 * when it cannot be read. */
jobs_rc jobs_series_list(jobs *J, const char *id, cJSON **list, int *partial, char *err,
                         size_t errlen);

/* ---- the web page, examples and pictures (web.c) ---------------------- */

/* An error for http.c to answer with: the name of one of its problems,
 * the detail, and members added to the problem (owned; may be NULL).
 * name NULL: out of memory. */
typedef struct svc_problem {
  const char *name;
  char detail[768];
  cJSON *extra;
} svc_problem;

/* A file of the web page compiled into the program ("/", "/app.js",
 * "/app.css"); NULL for any other path. */
typedef struct svc_web_file {
  const char *path;
  const char *ctype;
  const unsigned char *data;
  size_t len;
} svc_web_file;
const svc_web_file *svc_web_find(const char *path);
/* The Content-Security-Policy of the page. */
extern const char svc_web_csp[];

/* 1 when name can name an example: 1 to 64 of A-Z a-z 0-9 _ - (the file
 * is DIR/<name>.json). */
int svc_example_name_valid(const char *name);
/* {"examples": [{"name", "description", "bytes", "links"}, ...], "count"},
 * sorted by name: the regular files DIR/<name>.json (no symbolic links,
 * no sub-folders).  dir NULL: none.  NULL when out of memory. */
cJSON *svc_examples_list(const char *dir);
/* Open the example name of dir: JOBS_OK (f set), JOBS_NOTFOUND (also for
 * an invalid name or dir NULL), JOBS_IO. */
jobs_rc svc_example_open(const char *dir, const char *name, jobs_file *f);
/* {"fields": [{"name", "units"}, ...]}: what a field map can show, the units
 * as its colour bar writes them ("kg/m³"; "" for a pure number). */
cJSON *svc_fields_list(void);

/* One query parameter (value NULL for "?key" without "="). */
typedef struct svc_param {
  const char *key, *value;
} svc_param;
#define SVC_MAX_PARAMS 16

/* A checked picture request. */
typedef struct svc_plot svc_plot;
typedef enum svc_plot_kind { SVC_PLOT_MAP, SVC_PLOT_SERIES } svc_plot_kind;
/* Check the query of plot.png (SVC_PLOT_MAP) or series.png: unknown or
 * repeated parameters, names and numbers out of range give a problem
 * "invalid-parameter" naming the parameter and its valid choices or range.
 * Checks that need the result (frame, series names) come in svc_plot_draw.
 * NULL with *pb set on failure. */
svc_plot *svc_plot_parse(svc_plot_kind kind, const svc_param *params, size_t n, svc_problem *pb);
/* Draw the picture of result r: 0 with the PNG in *png (malloc'd), or -1
 * with *pb set. */
int svc_plot_draw(const svc_plot *q, const sphsoil_result *r, unsigned char **png, size_t *png_len,
                  svc_problem *pb);
void svc_plot_free(svc_plot *q);

/* ---- the HTTP front (http.c) ------------------------------------------ */

typedef struct svc_http svc_http;

/* Listen on cfg->listen_addr:cfg->port and serve the API on top of J.
 * *port_out gets the port actually bound.  0, or -1 with err. */
int svc_http_start(svc_http **out, const svc_config *cfg, jobs *J, int *port_out, char *err,
                   size_t errlen);
/* Stop listening and wait for the connection threads. */
void svc_http_stop(svc_http *h);

#endif
