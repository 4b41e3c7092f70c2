/*
 * http.c -- the HTTP front of `sphsoil serve` on libmicrohttpd.
 *
 * Threading: MHD's internal polling thread accepts, and every connection
 * gets its own thread (MHD_USE_THREAD_PER_CONNECTION, at most
 * --max-connections of them).  A handler may therefore block briefly
 * (DELETE of a running job waits up to two seconds for it to stop, reading
 * a result file for the series) without holding up other clients.
 *
 * Requests are answered once complete (so connections stay alive), in this
 * order: token (all paths but /health and the page's own files /, /app.js
 * and /app.css; 401), path (404), method (405 with Allow), job id and
 * example name syntax (404, before either is ever used in a path), body
 * size (413), then the endpoint.  The page, the examples and the pictures
 * of results come from web.c.  A body announced over --max-body, or from
 * a client without the token, is refused before it is read; a chunked body
 * is counted as it arrives and dropped once over the limit.  Every error is an RFC 9457
 * application/problem+json body whose "type" is /problems/<name>, served
 * by GET /problems/<name>.
 */
#include <errno.h>
#include <limits.h>
#include <netdb.h>
#include <netinet/in.h>
#include <arpa/inet.h>
#include <semaphore.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/socket.h>
#include <unistd.h>

#include <microhttpd.h>

#include "sphsoil.h"
#include "svc.h"

/* DELETE of a running job waits this long for it to stop (it stops after
 * the current time step, far sooner for the cases the service takes). */
#define CANCEL_WAIT_S 1.0
/* Case validations at the same time: each may generate every particle. */
#define MAX_VALIDATIONS 2
/* Pictures drawn at the same time: each holds a surface of up to 64 MiB
 * and a frame of the result. */
#define MAX_RENDERS 2

struct svc_http {
  struct MHD_Daemon *d;
  const svc_config *cfg;
  jobs *J;
  sem_t validations;
  sem_t renders;
};

typedef enum route_kind {
  RT_UNKNOWN = 0,
  RT_HEALTH,
  RT_VERSION,
  RT_JOBS,
  RT_JOB,
  RT_RESULT,
  RT_SERIES,
  RT_SERIES_LIST, /* /jobs/ID/series/list */
  RT_CASE,
  RT_PLOT,       /* /jobs/ID/plot.png */
  RT_SERIES_PNG, /* /jobs/ID/series.png */
  RT_PROBLEM,
  RT_STATIC, /* the web page: /, /app.js, /app.css */
  RT_FIELDS,
  RT_EXAMPLES,
  RT_EXAMPLE
} route_kind;

/* Routes with a job id in the path. */
static int job_route(route_kind k)
{
  return k >= RT_JOB && k <= RT_SERIES_PNG;
}

/* One request, from its first call to the completion callback. */
typedef struct req {
  double t0;
  char method[16];
  char path[208]; /* sanitised for the log and "instance" */
  char client[64];
  route_kind route;
  char id[33];      /* a valid job id, or "" */
  char example[72]; /* a valid example name, or "" */
  const svc_web_file *web;
  const char *problem_name;
  unsigned status;
  uint64_t bytes;
  char *body;
  size_t body_len, body_cap;
  int keep_body; /* POST /jobs: the case */
  int too_large;
} req;

typedef struct hdr {
  const char *name, *value;
} hdr;

/* ---- problems (RFC 9457) --------------------------------------------------- */

typedef struct problem_def {
  const char *name;
  unsigned status;
  const char *title;
  const char *about;
} problem_def;

static const problem_def problems[] = {
    {"invalid-parameter", 400, "Invalid query parameter",
     "A query parameter of a picture (plot.png, series.png) is unknown, repeated, or not "
     "one of its valid values. \"parameter\" names it; \"choices\" lists the valid "
     "values, or \"minimum\" and \"maximum\" give the range."},
    {"malformed-json", 400, "Malformed JSON",
     "The request body is not valid JSON. \"detail\" is the case parser's message and "
     "\"position\" the byte offset, line and column where parsing stopped."},
    {"invalid-case", 400, "Invalid case",
     "The case failed validation (the same as `sphsoil check`). \"errors\" lists every "
     "broken rule with the JSON path of the value."},
    {"unauthorized", 401, "Unauthorized",
     "The service requires a token: send \"Authorization: Bearer <token>\"."},
    {"not-found", 404, "Not found", "There is no resource at this path."},
    {"job-not-found", 404, "Job not found",
     "There is no job with this id (ids are 32 lowercase hex characters)."},
    {"example-not-found", 404, "Example not found",
     "There is no example case of this name (GET /examples lists them; names are 1 to 64 "
     "letters, digits, '_' and '-')."},
    {"no-result", 404, "No result",
     "The job ended without writing a result file (it failed before its first step or "
     "was cancelled while queued)."},
    {"method-not-allowed", 405, "Method not allowed",
     "The resource does not support this method; the Allow header lists those it does."},
    {"job-not-finished", 409, "Job not finished",
     "The result of a job can be downloaded, and its pictures drawn, once it has "
     "succeeded, failed or been cancelled; the series once it has started."},
    {"body-too-large", 413, "Request body too large",
     "The case is larger than the service accepts (--max-body)."},
    {"files-not-allowed", 422, "File reference refused",
     "The case names a file on the server. Without --allow-files the service refuses every "
     "file reference; with it a name must be relative, without \"..\", inside that folder."},
    {"too-many-particles", 422, "Too many particles",
     "The case generates more particles than the service runs per job (--max-particles)."},
    {"cannot-draw", 422, "Cannot draw",
     "The result cannot be drawn as asked: it has no frames, or the renderer refused the "
     "options (\"detail\" says why)."},
    {"too-much-work", 422, "Too many particle-steps",
     "Particles times estimated time steps exceed what the service runs per job "
     "(--max-particle-steps)."},
    {"queue-full", 503, "Queue full",
     "As many jobs are waiting as the service queues (--max-queue). Retry after the "
     "number of seconds in Retry-After."},
    {"storage-error", 500, "Storage error", "The service could not write the job to disk."},
    {"internal-error", 500, "Internal error", "Out of memory or a bug in the service."},
};

static const problem_def *find_problem(const char *name)
{
  for (size_t i = 0; i < sizeof problems / sizeof problems[0]; i++)
    if (!strcmp(problems[i].name, name))
      return &problems[i];
  return NULL;
}

/* ---- responses ----------------------------------------------------------------- */

static enum MHD_Result queue(req *r, struct MHD_Connection *c, unsigned status,
                             struct MHD_Response *resp, uint64_t bytes, const char *ctype,
                             const hdr *extra)
{
  if (!resp)
    return MHD_NO;
  if (ctype)
    MHD_add_response_header(resp, MHD_HTTP_HEADER_CONTENT_TYPE, ctype);
  MHD_add_response_header(resp, MHD_HTTP_HEADER_CACHE_CONTROL, "no-store");
  for (; extra && extra->name; extra++)
    MHD_add_response_header(resp, extra->name, extra->value);
  r->status = status;
  r->bytes = strcmp(r->method, "HEAD") ? bytes : 0;
  enum MHD_Result ret = MHD_queue_response(c, status, resp);
  MHD_destroy_response(resp);
  return ret;
}

/* text: malloc'd, owned by the response. */
static enum MHD_Result send_text(req *r, struct MHD_Connection *c, unsigned status, char *text,
                                 size_t len, const char *ctype, const hdr *extra)
{
  struct MHD_Response *resp = MHD_create_response_from_buffer(len, text, MHD_RESPMEM_MUST_FREE);
  if (!resp)
    free(text);
  return queue(r, c, status, resp, len, ctype, extra);
}

static enum MHD_Result send_oom(req *r, struct MHD_Connection *c)
{
  static const char body[] =
      "{\"type\":\"/problems/internal-error\",\"title\":\"Internal error\",\"status\":500,"
      "\"detail\":\"out of memory\"}\n";
  struct MHD_Response *resp =
      MHD_create_response_from_buffer(sizeof body - 1, (void *)body, MHD_RESPMEM_PERSISTENT);
  return queue(r, c, 500, resp, sizeof body - 1, "application/problem+json", NULL);
}

/* j is consumed.  One line of JSON and a newline. */
static enum MHD_Result send_json(req *r, struct MHD_Connection *c, unsigned status, cJSON *j,
                                 const char *ctype, const hdr *extra)
{
  char *text = j ? cJSON_PrintUnformatted(j) : NULL;
  cJSON_Delete(j);
  if (!text)
    return send_oom(r, c);
  size_t n = strlen(text);
  char *t2 = realloc(text, n + 2);
  if (!t2) {
    free(text);
    return send_oom(r, c);
  }
  t2[n] = '\n';
  t2[n + 1] = '\0';
  return send_text(r, c, status, t2, n + 1, ctype ? ctype : "application/json", extra);
}

/* extra_fields (consumed, may be NULL): members added to the problem. */
static enum MHD_Result send_problem(req *r, struct MHD_Connection *c, const char *name,
                                    const char *detail, cJSON *extra_fields, const hdr *extra)
{
  const problem_def *p = find_problem(name);
  cJSON *o = cJSON_CreateObject();
  if (!p || !o) {
    cJSON_Delete(o);
    cJSON_Delete(extra_fields);
    return send_oom(r, c);
  }
  char type[64];
  snprintf(type, sizeof type, "/problems/%s", p->name);
  cJSON_AddStringToObject(o, "type", type);
  cJSON_AddStringToObject(o, "title", p->title);
  cJSON_AddNumberToObject(o, "status", p->status);
  cJSON_AddStringToObject(o, "detail", detail ? detail : p->about);
  cJSON_AddStringToObject(o, "instance", r->path);
  if (extra_fields) {
    while (extra_fields->child) {
      cJSON *it = extra_fields->child;
      cJSON_DetachItemViaPointer(extra_fields, it);
      cJSON_AddItemToObject(o, it->string, it);
    }
    cJSON_Delete(extra_fields);
  }
  return send_json(r, c, p->status, o, "application/problem+json", extra);
}

static enum MHD_Result send_file(req *r, struct MHD_Connection *c, jobs_file *f, const char *ctype,
                                 const hdr *more)
{
  struct MHD_Response *resp = MHD_create_response_from_fd((size_t)f->size, f->fd);
  if (!resp) {
    close(f->fd);
    return send_oom(r, c);
  }
  char disp[160];
  snprintf(disp, sizeof disp, "attachment; filename=\"%s\"", f->filename);
  hdr h[4] = {{"Content-Disposition", disp}, {NULL, NULL}, {NULL, NULL}, {NULL, NULL}};
  for (int i = 1; more && more->name && i < 3; i++, more++)
    h[i] = *more;
  return queue(r, c, MHD_HTTP_OK, resp, f->size, ctype, h);
}

static enum MHD_Result send_jobs_error(req *r, struct MHD_Connection *c, jobs_rc rc, svc_http *h)
{
  switch (rc) {
  case JOBS_NOTFOUND: return send_problem(r, c, "job-not-found", NULL, NULL, NULL);
  case JOBS_NORESULT: return send_problem(r, c, "no-result", NULL, NULL, NULL);
  case JOBS_CONFLICT: {
    cJSON *d = NULL, *extra = cJSON_CreateObject();
    const char *st = "unknown";
    if (jobs_describe(h->J, r->id, &d) == JOBS_OK) {
      const cJSON *s = cJSON_GetObjectItemCaseSensitive(d, "status");
      if (cJSON_IsString(s))
        st = s->valuestring;
    }
    char detail[192];
    snprintf(detail, sizeof detail, "the job is %s: %s", st,
             r->route == RT_RESULT
                 ? "its result can be downloaded once it has succeeded, failed or been "
                   "cancelled"
             : r->route == RT_SERIES || r->route == RT_SERIES_LIST
                 ? "its series are available once it has started computing"
                 : "its pictures can be drawn once it has succeeded, failed or been "
                   "cancelled");
    if (extra)
      cJSON_AddStringToObject(extra, "job_status", st);
    cJSON_Delete(d);
    return send_problem(r, c, "job-not-finished", detail, extra, NULL);
  }
  case JOBS_IO:
    return send_problem(r, c, "storage-error", "cannot read the job's files", NULL, NULL);
  default: return send_oom(r, c);
  }
}

/* ---- POST /jobs -------------------------------------------------------------------- */

static cJSON *case_errors(const sphsoil_case *cs)
{
  cJSON *a = cJSON_CreateArray();
  const size_t n = sphsoil_case_error_count(cs);
  for (size_t i = 0; a && i < n; i++) {
    const char *p = NULL, *m = NULL;
    sphsoil_case_error(cs, i, &p, &m);
    cJSON *e = cJSON_CreateObject();
    if (!e)
      break;
    cJSON_AddStringToObject(e, "path", p ? p : "");
    cJSON_AddStringToObject(e, "message", m ? m : "");
    cJSON_AddItemToArray(a, e);
  }
  return a;
}

static enum MHD_Result malformed(svc_http *h, req *r, struct MHD_Connection *c, size_t offset)
{
  /* the case parser's message names the position; ours adds it as data */
  size_t line = 1, col = 1;
  for (size_t i = 0; i < offset && i < r->body_len; i++) {
    if (r->body[i] == '\n') {
      line++;
      col = 1;
    } else {
      col++;
    }
  }
  sphsoil_case *cs = NULL;
  sphsoil_case_from_json(r->body, r->body_len, h->cfg->allow_files, &cs);
  const char *pm = cs ? sphsoil_case_errmsg(cs) : "";
  char detail[1024];
  if (r->body_len == 0)
    snprintf(detail, sizeof detail, "the request body is empty: send the case as JSON");
  else if (pm && pm[0])
    snprintf(detail, sizeof detail, "%s", pm);
  else
    snprintf(detail, sizeof detail, "invalid JSON at line %zu, column %zu (byte %zu)", line, col,
             offset);
  size_t dl = strlen(detail);
  while (dl && detail[dl - 1] == '\n')
    detail[--dl] = '\0';
  cJSON *extra = cJSON_CreateObject();
  cJSON *pos = extra ? cJSON_AddObjectToObject(extra, "position") : NULL;
  if (pos) {
    cJSON_AddNumberToObject(pos, "offset", (double)offset);
    cJSON_AddNumberToObject(pos, "line", (double)line);
    cJSON_AddNumberToObject(pos, "column", (double)col);
  }
  if (extra && cs)
    cJSON_AddItemToObject(extra, "errors", case_errors(cs));
  sphsoil_case_destroy(cs);
  return send_problem(r, c, "malformed-json", detail, extra, NULL);
}

/* The phases of POST /jobs.  Each returns 1 when it has answered the
 * request (a refusal; *res is MHD's result), 0 to go on. */

static int refuse_large_body(req *r, struct MHD_Connection *c, const svc_config *cfg,
                             enum MHD_Result *res)
{
  if (!r->too_large)
    return 0;
  char detail[160];
  snprintf(detail, sizeof detail,
           "the request body is larger than %zu bytes, the most this service accepts "
           "(--max-body)",
           cfg->max_body);
  cJSON *extra = cJSON_CreateObject();
  if (extra)
    cJSON_AddNumberToObject(extra, "limit", (double)cfg->max_body);
  *res = send_problem(r, c, "body-too-large", detail, extra, NULL);
  return 1;
}

/* The body parses as JSON and names no file the service does not allow. */
static int refuse_json_or_files(svc_http *h, req *r, struct MHD_Connection *c, enum MHD_Result *res)
{
  const char *body = r->body ? r->body : "";
  const char *end = NULL;
  cJSON *doc = cJSON_ParseWithLengthOpts(body, r->body_len, &end, 0);
  if (!doc) {
    *res = malformed(h, r, c, end && end >= body ? (size_t)(end - body) : 0);
    return 1;
  }
  cJSON *errors = cJSON_CreateArray();
  int nbad = errors ? svc_case_file_policy(doc, h->cfg->allow_files, errors) : -1;
  cJSON_Delete(doc);
  if (nbad == 0) {
    cJSON_Delete(errors);
    return 0;
  }
  cJSON *extra = nbad > 0 ? cJSON_CreateObject() : NULL;
  if (!extra) {
    cJSON_Delete(errors);
    *res = send_oom(r, c);
    return 1;
  }
  const cJSON *e0 = cJSON_GetArrayItem(errors, 0);
  const cJSON *p0 = cJSON_GetObjectItemCaseSensitive(e0, "path");
  const cJSON *m0 = cJSON_GetObjectItemCaseSensitive(e0, "message");
  char detail[1024];
  snprintf(detail, sizeof detail, "%s: %s", cJSON_IsString(p0) ? p0->valuestring : "",
           cJSON_IsString(m0) ? m0->valuestring : "");
  cJSON_AddItemToObject(extra, "errors", errors);
  *res = send_problem(r, c, "files-not-allowed", detail, extra, NULL);
  return 1;
}

/* The case validates (as `sphsoil check`); *cs gets it. */
static int refuse_invalid_case(svc_http *h, req *r, struct MHD_Connection *c, sphsoil_case **cs,
                               enum MHD_Result *res)
{
  sem_wait(&h->validations);
  sphsoil_status st =
      sphsoil_case_from_json(r->body ? r->body : "", r->body_len, h->cfg->allow_files, cs);
  sem_post(&h->validations);
  if (!*cs) {
    *res = send_oom(r, c);
    return 1;
  }
  if (st == SPHSOIL_OK)
    return 0;
  const size_t n = sphsoil_case_error_count(*cs);
  const char *p0 = "", *m0 = "";
  if (n)
    sphsoil_case_error(*cs, 0, &p0, &m0);
  char detail[1024];
  snprintf(detail, sizeof detail, "the case has %zu error%s; the first: %s%s%s", n,
           n == 1 ? "" : "s", p0 && p0[0] ? p0 : "", p0 && p0[0] ? ": " : "", m0 ? m0 : "");
  cJSON *extra = cJSON_CreateObject();
  if (extra)
    cJSON_AddItemToObject(extra, "errors", case_errors(*cs));
  sphsoil_case_destroy(*cs);
  *cs = NULL;
  *res = send_problem(r, c, "invalid-case", detail, extra, NULL);
  return 1;
}

/* The job is within --max-particles and --max-particle-steps. */
static int refuse_too_big(req *r, struct MHD_Connection *c, const svc_config *cfg,
                          const jobs_case_info *info, enum MHD_Result *res)
{
  const double work = (double)info->particles * info->estimated_steps;
  const int too_many = (double)info->particles > cfg->max_particles;
  if (!too_many && work <= cfg->max_particle_steps)
    return 0;
  char detail[512];
  if (too_many)
    snprintf(detail, sizeof detail,
             "the case generates %zu particles; this service runs at most %.0f per job "
             "(--max-particles)",
             info->particles, cfg->max_particles);
  else
    snprintf(detail, sizeof detail,
             "the case needs about %.3g particle-steps (%zu particles x %.3g steps); this "
             "service runs at most %.3g per job (--max-particle-steps)",
             work, info->particles, info->estimated_steps, cfg->max_particle_steps);
  cJSON *extra = cJSON_CreateObject();
  if (extra) {
    cJSON_AddNumberToObject(extra, "particles", (double)info->particles);
    cJSON_AddNumberToObject(extra, "estimated_steps", info->estimated_steps);
    cJSON_AddNumberToObject(extra, "limit",
                            too_many ? cfg->max_particles : cfg->max_particle_steps);
  }
  *res = send_problem(r, c, too_many ? "too-many-particles" : "too-much-work", detail, extra, NULL);
  return 1;
}

/* Queue the job: 201 with its description, or why not. */
static enum MHD_Result submit_job(svc_http *h, req *r, struct MHD_Connection *c,
                                  const jobs_case_info *info)
{
  cJSON *desc = NULL;
  int retry = 0;
  char err[512];
  jobs_rc rc =
      jobs_submit(h->J, r->body ? r->body : "", r->body_len, info, &desc, &retry, err, sizeof err);
  if (rc == JOBS_FULL) {
    char ra[24];
    snprintf(ra, sizeof ra, "%d", retry);
    const hdr hh[] = {{MHD_HTTP_HEADER_RETRY_AFTER, ra}, {NULL, NULL}};
    cJSON *extra = cJSON_CreateObject();
    if (extra) {
      cJSON_AddNumberToObject(extra, "retry_after", retry);
      cJSON_AddNumberToObject(extra, "max_queue", h->cfg->max_queue);
    }
    return send_problem(r, c, "queue-full", err, extra, hh);
  }
  if (rc == JOBS_IO)
    return send_problem(r, c, "storage-error", err, NULL, NULL);
  if (rc != JOBS_OK)
    return send_oom(r, c);
  const cJSON *id = cJSON_GetObjectItemCaseSensitive(desc, "id");
  char loc[64];
  snprintf(loc, sizeof loc, "/jobs/%s", cJSON_IsString(id) ? id->valuestring : "");
  const hdr hh[] = {{MHD_HTTP_HEADER_LOCATION, loc}, {NULL, NULL}};
  return send_json(r, c, MHD_HTTP_CREATED, desc, NULL, hh);
}

static enum MHD_Result post_job(svc_http *h, req *r, struct MHD_Connection *c)
{
  enum MHD_Result res = MHD_NO;
  sphsoil_case *cs = NULL;
  if (refuse_large_body(r, c, h->cfg, &res) || refuse_json_or_files(h, r, c, &res) ||
      refuse_invalid_case(h, r, c, &cs, &res))
    return res;
  jobs_case_info info = {sphsoil_case_name(cs), sphsoil_case_particle_count(cs),
                         sphsoil_case_estimated_steps(cs), sphsoil_case_end_time(cs)};
  if (!refuse_too_big(r, c, h->cfg, &info, &res))
    res = submit_job(h, r, c, &info);
  sphsoil_case_destroy(cs); /* after the submission: info.name points into it */
  return res;
}

/* ---- the other endpoints -------------------------------------------------------- */

static enum MHD_Result get_version(req *r, struct MHD_Connection *c)
{
  cJSON *o = cJSON_CreateObject();
  if (o) {
    cJSON_AddStringToObject(o, "version", sphsoil_version_string());
    cJSON_AddNumberToObject(o, "version_number", sphsoil_version_number());
    cJSON_AddNumberToObject(o, "schema_version", SPHSOIL_SCHEMA_VERSION);
    cJSON_AddStringToObject(o, "hdf5_layout", "docs/design.md section 5");
  }
  return send_json(r, c, MHD_HTTP_OK, o, NULL, NULL);
}

static enum MHD_Result get_problem(req *r, struct MHD_Connection *c)
{
  const problem_def *p = r->problem_name ? find_problem(r->problem_name) : NULL;
  if (!p)
    return send_problem(r, c, "not-found", NULL, NULL, NULL);
  cJSON *o = cJSON_CreateObject();
  if (o) {
    char type[64];
    snprintf(type, sizeof type, "/problems/%s", p->name);
    cJSON_AddStringToObject(o, "type", type);
    cJSON_AddStringToObject(o, "title", p->title);
    cJSON_AddNumberToObject(o, "status", p->status);
    cJSON_AddStringToObject(o, "description", p->about);
  }
  return send_json(r, c, MHD_HTTP_OK, o, NULL, NULL);
}

/* ---- the web page, the examples, pictures (web.c) ------------------------------ */

static enum MHD_Result send_static(req *r, struct MHD_Connection *c)
{
  const svc_web_file *f = r->web;
  struct MHD_Response *resp =
      MHD_create_response_from_buffer(f->len, (void *)f->data, MHD_RESPMEM_PERSISTENT);
  const hdr hh[] = {{"Content-Security-Policy", svc_web_csp},
                    {"X-Content-Type-Options", "nosniff"},
                    {"Referrer-Policy", "no-referrer"},
                    {NULL, NULL}};
  return queue(r, c, MHD_HTTP_OK, resp, f->len, f->ctype, hh);
}

/* pb->extra is consumed. */
static enum MHD_Result send_svc_problem(req *r, struct MHD_Connection *c, svc_problem *pb)
{
  if (!pb->name) {
    cJSON_Delete(pb->extra);
    return send_oom(r, c);
  }
  return send_problem(r, c, pb->name, pb->detail, pb->extra, NULL);
}

typedef struct param_list {
  svc_param p[SVC_MAX_PARAMS];
  size_t n;
  int overflow;
} param_list;

static enum MHD_Result collect_param(void *cls, enum MHD_ValueKind kind, const char *key,
                                     const char *value)
{
  param_list *l = cls;
  (void)kind;
  if (l->n == SVC_MAX_PARAMS) {
    l->overflow = 1;
    return MHD_NO;
  }
  l->p[l->n].key = key;
  l->p[l->n].value = value;
  l->n++;
  return MHD_YES;
}

/* GET /jobs/ID/plot.png and /jobs/ID/series.png: the query is checked
 * before the job, so a bad parameter is 400 whatever the job's state. */
static enum MHD_Result get_picture(svc_http *h, req *r, struct MHD_Connection *c)
{
  param_list pl;
  memset(&pl, 0, sizeof pl);
  MHD_get_connection_values(c, MHD_GET_ARGUMENT_KIND, collect_param, &pl);
  if (pl.overflow) {
    char detail[96];
    snprintf(detail, sizeof detail, "more than %d query parameters", SVC_MAX_PARAMS);
    return send_problem(r, c, "invalid-parameter", detail, NULL, NULL);
  }
  svc_problem pb;
  svc_plot *q =
      svc_plot_parse(r->route == RT_PLOT ? SVC_PLOT_MAP : SVC_PLOT_SERIES, pl.p, pl.n, &pb);
  if (!q)
    return send_svc_problem(r, c, &pb);
  sphsoil_result *res = NULL;
  char err[1024] = "";
  jobs_rc rc = jobs_open_result_handle(h->J, r->id, &res, err, sizeof err);
  if (rc != JOBS_OK) {
    svc_plot_free(q);
    if (rc == JOBS_IO)
      svc_log("job %s: %s", r->id, err);
    return send_jobs_error(r, c, rc, h);
  }
  unsigned char *png = NULL;
  size_t len = 0;
  sem_wait(&h->renders);
  const int drawn = svc_plot_draw(q, res, &png, &len, &pb) == 0;
  sem_post(&h->renders);
  sphsoil_result_close(res);
  svc_plot_free(q);
  if (!drawn)
    return send_svc_problem(r, c, &pb);
  return send_text(r, c, MHD_HTTP_OK, (char *)png, len, "image/png", NULL);
}

static enum MHD_Result get_example(svc_http *h, req *r, struct MHD_Connection *c)
{
  jobs_file f;
  jobs_rc rc = svc_example_open(h->cfg->cases_dir, r->example, &f);
  if (rc == JOBS_OK)
    return send_file(r, c, &f, "application/json", NULL);
  if (rc == JOBS_NOTFOUND) {
    char detail[160];
    snprintf(detail, sizeof detail, "there is no example \"%s\" (GET /examples lists them)",
             r->example);
    return send_problem(r, c, "example-not-found", detail, NULL, NULL);
  }
  return send_problem(r, c, "storage-error", "cannot read the example", NULL, NULL);
}

static enum MHD_Result dispatch(svc_http *h, req *r, struct MHD_Connection *c)
{
  cJSON *desc = NULL;
  jobs_file f;
  jobs_rc rc;
  switch (r->route) {
  case RT_HEALTH: {
    cJSON *o = cJSON_CreateObject();
    if (o)
      cJSON_AddStringToObject(o, "status", "ok");
    return send_json(r, c, MHD_HTTP_OK, o, NULL, NULL);
  }
  case RT_VERSION: return get_version(r, c);
  case RT_STATIC: return send_static(r, c);
  case RT_FIELDS: return send_json(r, c, MHD_HTTP_OK, svc_fields_list(), NULL, NULL);
  case RT_EXAMPLES:
    return send_json(r, c, MHD_HTTP_OK, svc_examples_list(h->cfg->cases_dir), NULL, NULL);
  case RT_EXAMPLE: return get_example(h, r, c);
  case RT_PLOT:
  case RT_SERIES_PNG: return get_picture(h, r, c);
  case RT_PROBLEM: return get_problem(r, c);
  case RT_JOBS: return send_json(r, c, MHD_HTTP_OK, jobs_list(h->J), NULL, NULL);
  case RT_JOB:
    if (!strcmp(r->method, "DELETE")) {
      int deleted = 0;
      rc = jobs_delete(h->J, r->id, CANCEL_WAIT_S, &desc, &deleted);
      if (rc == JOBS_OK && deleted) {
        struct MHD_Response *resp =
            MHD_create_response_from_buffer(0, (void *)"", MHD_RESPMEM_PERSISTENT);
        return queue(r, c, MHD_HTTP_NO_CONTENT, resp, 0, NULL, NULL);
      }
      if (rc == JOBS_OK || rc == JOBS_PENDING)
        return send_json(r, c, rc == JOBS_OK ? MHD_HTTP_OK : MHD_HTTP_ACCEPTED, desc, NULL, NULL);
      return send_jobs_error(r, c, rc, h);
    }
    rc = jobs_describe(h->J, r->id, &desc);
    return rc == JOBS_OK ? send_json(r, c, MHD_HTTP_OK, desc, NULL, NULL)
                         : send_jobs_error(r, c, rc, h);
  case RT_RESULT:
    rc = jobs_open_result(h->J, r->id, &f);
    return rc == JOBS_OK ? send_file(r, c, &f, "application/x-hdf5", NULL)
                         : send_jobs_error(r, c, rc, h);
  case RT_CASE:
    rc = jobs_open_case(h->J, r->id, &f);
    return rc == JOBS_OK ? send_file(r, c, &f, "application/json", NULL)
                         : send_jobs_error(r, c, rc, h);
  case RT_SERIES: {
    char *json = NULL;
    size_t len = 0;
    int partial = 0;
    rc = jobs_series(h->J, r->id, &f, &json, &len, &partial);
    if (rc != JOBS_OK)
      return send_jobs_error(r, c, rc, h);
    const hdr hh[] = {{"Sphsoil-Series", partial ? "partial" : "complete"}, {NULL, NULL}};
    if (json)
      return send_text(r, c, MHD_HTTP_OK, json, len, "application/json", hh);
    snprintf(f.filename, sizeof f.filename, "series-%.8s.json", r->id);
    return send_file(r, c, &f, "application/json", hh);
  }
  case RT_SERIES_LIST: {
    cJSON *list = NULL;
    char err[512] = "";
    int partial = 0;
    rc = jobs_series_list(h->J, r->id, &list, &partial, err, sizeof err);
    if (rc != JOBS_OK)
      return send_jobs_error(r, c, rc, h);
    const hdr hh[] = {{"Sphsoil-Series", partial ? "partial" : "complete"}, {NULL, NULL}};
    return send_json(r, c, MHD_HTTP_OK, list, NULL, hh);
  }
  default: return send_problem(r, c, "not-found", NULL, NULL, NULL);
  }
}

/* ---- routing, auth, the MHD callbacks ------------------------------------------- */

static route_kind route(const char *url, req *r)
{
  r->id[0] = '\0';
  r->example[0] = '\0';
  if ((r->web = svc_web_find(url)))
    return RT_STATIC;
  if (!strcmp(url, "/health"))
    return RT_HEALTH;
  if (!strcmp(url, "/fields"))
    return RT_FIELDS;
  if (!strcmp(url, "/examples"))
    return RT_EXAMPLES;
  if (!strncmp(url, "/examples/", 10)) {
    if (svc_example_name_valid(url + 10))
      snprintf(r->example, sizeof r->example, "%s", url + 10);
    return RT_EXAMPLE;
  }
  if (!strcmp(url, "/version"))
    return RT_VERSION;
  if (!strcmp(url, "/jobs"))
    return RT_JOBS;
  if (!strncmp(url, "/problems/", 10)) {
    r->problem_name = url + 10;
    return RT_PROBLEM;
  }
  if (strncmp(url, "/jobs/", 6))
    return RT_UNKNOWN;
  const char *seg = url + 6, *slash = strchr(seg, '/');
  const size_t n = slash ? (size_t)(slash - seg) : strlen(seg);
  if (n == 0)
    return RT_UNKNOWN;
  if (n == 32) {
    memcpy(r->id, seg, 32);
    r->id[32] = '\0';
    if (!svc_id_valid(r->id))
      r->id[0] = '\0';
  }
  if (!slash)
    return RT_JOB;
  if (!strcmp(slash, "/result"))
    return RT_RESULT;
  if (!strcmp(slash, "/series"))
    return RT_SERIES;
  if (!strcmp(slash, "/series/list"))
    return RT_SERIES_LIST;
  if (!strcmp(slash, "/case"))
    return RT_CASE;
  if (!strcmp(slash, "/plot.png"))
    return RT_PLOT;
  if (!strcmp(slash, "/series.png"))
    return RT_SERIES_PNG;
  return RT_UNKNOWN;
}

static const char *allowed_methods(route_kind k)
{
  switch (k) {
  case RT_JOBS: return "GET, HEAD, POST";
  case RT_JOB: return "GET, HEAD, DELETE";
  default: return "GET, HEAD";
  }
}

static int method_allowed(route_kind k, const char *m)
{
  if (!strcmp(m, "GET") || !strcmp(m, "HEAD"))
    return 1;
  return (k == RT_JOBS && !strcmp(m, "POST")) || (k == RT_JOB && !strcmp(m, "DELETE"));
}

/* /health and the page's own files are served without the token (they
 * carry no data); everything else needs it. */
static int needs_token(route_kind k)
{
  return k != RT_HEALTH && k != RT_STATIC;
}

static int authorized(const svc_http *h, struct MHD_Connection *c)
{
  const char *tok = h->cfg->token;
  if (!tok)
    return 1;
  const char *a = MHD_lookup_connection_value(c, MHD_HEADER_KIND, MHD_HTTP_HEADER_AUTHORIZATION);
  if (!a || strncasecmp(a, "Bearer ", 7))
    return 0;
  a += 7;
  while (*a == ' ')
    a++;
  size_t n = strlen(a);
  while (n && a[n - 1] == ' ')
    n--;
  return svc_secret_equal(a, n, tok, strlen(tok));
}

static void sanitise(char *dst, size_t cap, const char *src)
{
  size_t i = 0;
  for (; src[i] && i + 1 < cap; i++) {
    const unsigned char ch = (unsigned char)src[i];
    dst[i] = ch > 0x20 && ch < 0x7f ? (char)ch : '?';
  }
  dst[i] = '\0';
}

static req *req_new(struct MHD_Connection *c, const char *url, const char *method)
{
  req *r = calloc(1, sizeof *r);
  if (!r)
    return NULL;
  r->t0 = svc_mono_now();
  sanitise(r->method, sizeof r->method, method);
  sanitise(r->path, sizeof r->path, url);
  snprintf(r->client, sizeof r->client, "-");
  const union MHD_ConnectionInfo *ci =
      MHD_get_connection_info(c, MHD_CONNECTION_INFO_CLIENT_ADDRESS);
  if (ci && ci->client_addr) {
    const socklen_t sl = ci->client_addr->sa_family == AF_INET6 ? sizeof(struct sockaddr_in6)
                                                                : sizeof(struct sockaddr_in);
    getnameinfo(ci->client_addr, sl, r->client, sizeof r->client, NULL, 0, NI_NUMERICHOST);
  }
  return r;
}

/* The answer, once the whole request is in (or early, see on_request). */
static enum MHD_Result respond(svc_http *h, req *r, struct MHD_Connection *c)
{
  if (needs_token(r->route) && !authorized(h, c)) {
    const hdr hh[] = {{MHD_HTTP_HEADER_WWW_AUTHENTICATE, "Bearer realm=\"sphsoil\""}, {NULL, NULL}};
    return send_problem(
        r, c, "unauthorized",
        MHD_lookup_connection_value(c, MHD_HEADER_KIND, MHD_HTTP_HEADER_AUTHORIZATION)
            ? "the bearer token is not valid"
            : "this service needs \"Authorization: Bearer <token>\"",
        NULL, hh);
  }
  if (r->route == RT_UNKNOWN)
    return send_problem(r, c, "not-found", NULL, NULL, NULL);
  if (!method_allowed(r->route, r->method)) {
    char detail[128];
    const char *allow = allowed_methods(r->route);
    snprintf(detail, sizeof detail, "%s is not allowed here; allowed: %s", r->method, allow);
    const hdr hh[] = {{MHD_HTTP_HEADER_ALLOW, allow}, {NULL, NULL}};
    cJSON *extra = cJSON_CreateObject();
    if (extra)
      cJSON_AddStringToObject(extra, "allow", allow);
    return send_problem(r, c, "method-not-allowed", detail, extra, hh);
  }
  if (job_route(r->route) && !r->id[0])
    return send_problem(r, c, "job-not-found",
                        "there is no job with this id (ids are 32 lowercase hex characters)", NULL,
                        NULL);
  if (r->route == RT_EXAMPLE && !r->example[0])
    return send_problem(r, c, "example-not-found",
                        "there is no example of this name (names are 1 to 64 letters, "
                        "digits, '_' and '-'; GET /examples lists them)",
                        NULL, NULL);
  if (r->keep_body || r->too_large)
    return post_job(h, r, c);
  return dispatch(h, r, c);
}

static enum MHD_Result on_request(void *cls, struct MHD_Connection *c, const char *url,
                                  const char *method, const char *version, const char *upload_data,
                                  size_t *upload_size, void **con_cls)
{
  svc_http *h = cls;
  req *r = *con_cls;
  (void)version;
  if (!r) {
    r = req_new(c, url, method);
    if (!r)
      return MHD_NO;
    *con_cls = r;
    r->route = route(url, r);
    r->keep_body = r->route == RT_JOBS && !strcmp(r->method, "POST");
    /* A body announced too large, or one from a client without the token,
     * is refused before it is read (MHD then closes the connection).
     * Everything else is answered once the request is complete, which
     * keeps the connection alive. */
    const char *cl =
        MHD_lookup_connection_value(c, MHD_HEADER_KIND, MHD_HTTP_HEADER_CONTENT_LENGTH);
    const char *te =
        MHD_lookup_connection_value(c, MHD_HEADER_KIND, MHD_HTTP_HEADER_TRANSFER_ENCODING);
    unsigned long long announced = 0;
    if (cl) {
      errno = 0;
      announced = strtoull(cl, NULL, 10);
      if (errno == ERANGE)
        announced = ULLONG_MAX;
    }
    if (announced > 0 || te) {
      if (needs_token(r->route) && !authorized(h, c))
        return respond(h, r, c);
      if (announced > (unsigned long long)h->cfg->max_body) {
        r->too_large = 1;
        return respond(h, r, c);
      }
    }
    return MHD_YES;
  }
  if (*upload_size) {
    const size_t n = *upload_size;
    *upload_size = 0;
    if (r->too_large)
      return MHD_YES;
    if (r->body_len + n > h->cfg->max_body) {
      r->too_large = 1;
      free(r->body);
      r->body = NULL;
      r->body_len = r->body_cap = 0;
      return MHD_YES;
    }
    if (!r->keep_body) {
      r->body_len += n; /* counted for the limit, then dropped */
      return MHD_YES;
    }
    if (r->body_len + n + 1 > r->body_cap) {
      size_t cap = r->body_cap ? r->body_cap : 4096;
      while (cap < r->body_len + n + 1)
        cap *= 2;
      char *b = realloc(r->body, cap);
      if (!b)
        return MHD_NO;
      r->body = b;
      r->body_cap = cap;
    }
    memcpy(r->body + r->body_len, upload_data, n);
    r->body_len += n;
    r->body[r->body_len] = '\0';
    return MHD_YES;
  }
  return respond(h, r, c);
}

static void on_completed(void *cls, struct MHD_Connection *c, void **con_cls,
                         enum MHD_RequestTerminationCode toe)
{
  (void)cls;
  (void)c;
  req *r = *con_cls;
  if (!r)
    return;
  char stamp[32];
  svc_format_time(svc_wall_now(), stamp, sizeof stamp);
  const double ms = 1e3 * (svc_mono_now() - r->t0);
  fprintf(stderr, "%s %s %s %s %u %llu %.2fms%s\n", stamp, r->client, r->method, r->path, r->status,
          (unsigned long long)r->bytes, ms,
          toe == MHD_REQUEST_TERMINATED_COMPLETED_OK ? "" : " aborted");
  free(r->body);
  free(r);
  *con_cls = NULL;
}

static void mhd_log(void *cls, const char *fmt, va_list ap)
{
  (void)cls;
  char line[512];
  vsnprintf(line, sizeof line, fmt, ap);
  size_t n = strlen(line);
  while (n && line[n - 1] == '\n')
    line[--n] = '\0';
  svc_log("libmicrohttpd: %s", line);
}

int svc_http_start(svc_http **out, const svc_config *cfg, jobs *J, int *port_out, char *err,
                   size_t errlen)
{
  *out = NULL;
  struct sockaddr_in sa4;
  struct sockaddr_in6 sa6;
  struct sockaddr *sa;
  unsigned flags = MHD_USE_INTERNAL_POLLING_THREAD | MHD_USE_THREAD_PER_CONNECTION | MHD_USE_POLL |
                   MHD_USE_ERROR_LOG;
  memset(&sa4, 0, sizeof sa4);
  memset(&sa6, 0, sizeof sa6);
  if (inet_pton(AF_INET, cfg->listen_addr, &sa4.sin_addr) == 1) {
    sa4.sin_family = AF_INET;
    sa4.sin_port = htons((uint16_t)cfg->port);
    sa = (struct sockaddr *)&sa4;
  } else if (inet_pton(AF_INET6, cfg->listen_addr, &sa6.sin6_addr) == 1) {
    sa6.sin6_family = AF_INET6;
    sa6.sin6_port = htons((uint16_t)cfg->port);
    sa = (struct sockaddr *)&sa6;
    flags |= MHD_USE_IPv6;
  } else {
    snprintf(err, errlen, "--listen: '%s' is not a numeric IPv4 or IPv6 address", cfg->listen_addr);
    return -1;
  }
  svc_http *h = calloc(1, sizeof *h);
  if (!h || sem_init(&h->validations, 0, MAX_VALIDATIONS)) {
    free(h);
    snprintf(err, errlen, "out of memory");
    return -1;
  }
  if (sem_init(&h->renders, 0, MAX_RENDERS)) {
    sem_destroy(&h->validations);
    free(h);
    snprintf(err, errlen, "out of memory");
    return -1;
  }
  h->cfg = cfg;
  h->J = J;
  errno = 0;
  h->d = MHD_start_daemon(
      flags, (uint16_t)cfg->port, NULL, NULL, on_request, h, MHD_OPTION_EXTERNAL_LOGGER, mhd_log, h,
      MHD_OPTION_SOCK_ADDR, sa, MHD_OPTION_CONNECTION_LIMIT, cfg->max_connections,
      MHD_OPTION_CONNECTION_TIMEOUT, (unsigned)60, MHD_OPTION_CONNECTION_MEMORY_LIMIT,
      (size_t)64 * 1024, MHD_OPTION_NOTIFY_COMPLETED, on_completed, h, MHD_OPTION_END);
  if (!h->d) {
    snprintf(err, errlen, "cannot listen on %s port %d%s%s", cfg->listen_addr, cfg->port,
             errno ? ": " : "", errno ? strerror(errno) : "");
    sem_destroy(&h->validations);
    sem_destroy(&h->renders);
    free(h);
    return -1;
  }
  const union MHD_DaemonInfo *di = MHD_get_daemon_info(h->d, MHD_DAEMON_INFO_BIND_PORT);
  *port_out = di ? (int)di->port : cfg->port;
  *out = h;
  return 0;
}

void svc_http_stop(svc_http *h)
{
  if (!h)
    return;
  MHD_stop_daemon(h->d);
  sem_destroy(&h->validations);
  sem_destroy(&h->renders);
  free(h);
}
