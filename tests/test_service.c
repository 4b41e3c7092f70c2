/*
 * test_service.c -- `sphsoil serve` over real HTTP on loopback.
 *
 * Every test starts the program under test ($SPHSOIL_BIN, set by `make
 * check`) as a child with posix_spawn (never fork without exec: GNU OpenMP
 * is not fork-safe), on --port 0 with its own temporary --data folder, reads
 * the "listening on http://127.0.0.1:PORT" line from its stdout and talks
 * to it with tests/http_client.c.  The service's stderr (access log, job
 * events) goes to <tmp>/service.log and is printed when a check fails.
 * Services are stopped with SIGTERM and must exit 0 (under ASan that also
 * means no leaks), except in the crash test, which uses SIGKILL.
 *
 * The cases are cases/compression_case1.json (297 particles, dt 1.7e-4 s)
 * with stages[0].duration shortened: 0.05 s is 289 steps (~0.1 s of wall
 * time); "long" jobs of 20 s are cancelled or stopped long before the end.
 */
#define _GNU_SOURCE
#include <check.h>
#include <errno.h>
#include <fcntl.h>
#include <dirent.h>
#include <ftw.h>
#include <hdf5.h>
#include <math.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <spawn.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "http_client.h"
#include "sphsoil.h"
#include "testutil.h"

extern char **environ;

#define HOST "127.0.0.1"
#define SHORT_S 0.05 /* simulated seconds of a short job */
#define LONG_S 20.0  /* of a job that is stopped long before its end */

/* ---- the service under test -------------------------------------------------- */

typedef struct svc {
  pid_t pid;
  int port;
  char root[128]; /* temporary folder of the test */
  char data[192]; /* --data */
  char log[192];
} svc;

static double now_s(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void sleep_ms(int ms)
{
  struct timespec ts = {ms / 1000, (long)(ms % 1000) * 1000000L};
  nanosleep(&ts, NULL);
}

static const char *service_bin(void)
{
  const char *b = getenv("SPHSOIL_BIN");
  return b && b[0] ? b : "build/sphsoil";
}

static void dump_log(const svc *s)
{
  FILE *f = fopen(s->log, "r");
  if (!f)
    return;
  fseek(f, 0, SEEK_END);
  long n = ftell(f);
  fseek(f, n > 6000 ? n - 6000 : 0, SEEK_SET);
  fprintf(stderr, "---- %s (end) ----\n", s->log);
  char buf[4096];
  size_t k;
  while ((k = fread(buf, 1, sizeof buf, f)) > 0)
    fwrite(buf, 1, k, stderr);
  fprintf(stderr, "---- end of log ----\n");
  fclose(f);
}

static const svc *g_svc; /* for CHECK's log dump */

#define CHECK(cond, ...)                                                                           \
  do {                                                                                             \
    if (!(cond)) {                                                                                 \
      if (g_svc)                                                                                   \
        dump_log(g_svc);                                                                           \
      ck_abort_msg(__VA_ARGS__);                                                                   \
    }                                                                                              \
  } while (0)

static void make_root(svc *s)
{
  memset(s, 0, sizeof *s);
  snprintf(s->root, sizeof s->root, "/tmp/sphsoil-svc-XXXXXX");
  ck_assert_ptr_nonnull(mkdtemp(s->root));
  snprintf(s->data, sizeof s->data, "%s/data", s->root);
  snprintf(s->log, sizeof s->log, "%s/service.log", s->root);
  g_svc = s;
}

static int rm_entry(const char *path, const struct stat *st, int flag, struct FTW *ftw)
{
  (void)st;
  (void)flag;
  (void)ftw;
  return remove(path);
}

static void remove_root(svc *s)
{
  nftw(s->root, rm_entry, 16, FTW_DEPTH | FTW_PHYS);
  g_svc = NULL;
}

/* Start `sphsoil serve --port 0 --data s->data extra...`; token: the
 * SPHSOIL_TOKEN to give it (NULL: none, whatever our environment says). */
static void start_service(svc *s, const char *const *extra, const char *token)
{
  const char *argv[32];
  int a = 0;
  argv[a++] = service_bin();
  argv[a++] = "serve";
  argv[a++] = "--port";
  argv[a++] = "0";
  argv[a++] = "--data";
  argv[a++] = s->data;
  for (const char *const *e = extra; e && *e && a < 30; e++)
    argv[a++] = *e;
  argv[a] = NULL;

  size_t ne = 0;
  while (environ[ne])
    ne++;
  char **envp = calloc(ne + 2, sizeof *envp);
  ck_assert_ptr_nonnull(envp);
  size_t k = 0;
  for (size_t i = 0; i < ne; i++)
    if (strncmp(environ[i], "SPHSOIL_TOKEN=", 14))
      envp[k++] = environ[i];
  char tokvar[256];
  if (token) {
    snprintf(tokvar, sizeof tokvar, "SPHSOIL_TOKEN=%s", token);
    envp[k++] = tokvar;
  }
  envp[k] = NULL;

  int pfd[2];
  ck_assert_int_eq(pipe(pfd), 0);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, pfd[1], 1);
  posix_spawn_file_actions_addclose(&fa, pfd[0]);
  posix_spawn_file_actions_addclose(&fa, pfd[1]);
  posix_spawn_file_actions_addopen(&fa, 2, s->log, O_WRONLY | O_CREAT | O_APPEND, 0644);
  int rc = posix_spawn(&s->pid, argv[0], &fa, NULL, (char *const *)argv, envp);
  posix_spawn_file_actions_destroy(&fa);
  free(envp);
  close(pfd[1]);
  CHECK(rc == 0, "posix_spawn %s: %s", argv[0], strerror(rc));

  /* the one line on stdout */
  char line[256];
  size_t n = 0;
  const double t_end = now_s() + 20.0;
  while (n + 1 < sizeof line && now_s() < t_end) {
    struct pollfd p = {pfd[0], POLLIN, 0};
    if (poll(&p, 1, 100) <= 0)
      continue;
    ssize_t r = read(pfd[0], line + n, 1);
    if (r <= 0)
      break;
    if (line[n] == '\n')
      break;
    n++;
  }
  line[n] = '\0';
  close(pfd[0]);
  const char *colon = strrchr(line, ':');
  CHECK(!strncmp(line, "listening on http://127.0.0.1:", 30) && colon,
        "no 'listening on' line from the service, got '%s'", line);
  s->port = atoi(colon + 1);
  CHECK(s->port > 0, "bad port in '%s'", line);
}

/* Send sig and wait for the exit; returns the wait status. */
static int stop_service(svc *s, int sig)
{
  if (s->pid <= 0)
    return -1;
  kill(s->pid, sig);
  int st = 0;
  const double t_end = now_s() + 30.0;
  pid_t w;
  while ((w = waitpid(s->pid, &st, WNOHANG)) == 0 && now_s() < t_end)
    sleep_ms(5);
  if (w == 0) {
    kill(s->pid, SIGKILL);
    waitpid(s->pid, &st, 0);
    s->pid = 0;
    CHECK(0, "the service did not exit within 30 s of signal %d", sig);
  }
  s->pid = 0;
  return st;
}

static void stop_clean(svc *s)
{
  int st = stop_service(s, SIGTERM);
  CHECK(WIFEXITED(st) && WEXITSTATUS(st) == 0,
        "the service did not exit 0 after SIGTERM (status %d%s)", st,
        WIFEXITED(st) ? "" : ", killed by a signal");
}

/* ---- requests ------------------------------------------------------------------- */

static const char *g_auth; /* "Authorization: Bearer ..." added by req() */

static http_response req(const svc *s, const char *method, const char *path, const char *body)
{
  http_response r;
  char err[256];
  const char *hdrs[3] = {"Content-Type: application/json", g_auth, NULL};
  int rc = http_request(HOST, s->port, method, path, hdrs, body, body ? strlen(body) : 0, &r, err,
                        sizeof err);
  CHECK(rc == 0, "%s %s: %s", method, path, err);
  return r;
}

static cJSON *json_of(const http_response *r)
{
  cJSON *j = cJSON_ParseWithLength(r->body, r->body_len);
  CHECK(j != NULL, "answer %d is not JSON: %.300s", r->status, r->body);
  return j;
}

static const char *jstr(const cJSON *o, const char *key)
{
  const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
  return cJSON_IsString(v) ? v->valuestring : NULL;
}

static double jnum(const cJSON *o, const char *key)
{
  const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
  return cJSON_IsNumber(v) ? v->valuedouble : NAN;
}

/* An error answer: the status, application/problem+json, RFC 9457 members;
 * returns the parsed body. */
static cJSON *expect_problem(const http_response *r, int status, const char *type)
{
  CHECK(r->status == status, "expected %d %s, got %d: %.400s", status, type, r->status, r->body);
  const char *ct = http_header_get(r, "Content-Type");
  CHECK(ct && !strcmp(ct, "application/problem+json"), "Content-Type %s", ct ? ct : "(none)");
  cJSON *j = json_of(r);
  char want[96];
  snprintf(want, sizeof want, "/problems/%s", type);
  CHECK(jstr(j, "type") && !strcmp(jstr(j, "type"), want), "type %s, expected %s",
        jstr(j, "type") ? jstr(j, "type") : "(none)", want);
  CHECK(jstr(j, "title") && jstr(j, "title")[0], "no title");
  CHECK(jnum(j, "status") == status, "status member %g", jnum(j, "status"));
  CHECK(jstr(j, "detail") && jstr(j, "detail")[0], "no detail");
  return j;
}

/* ---- cases ---------------------------------------------------------------------- */

/* Inline copy of cases/compression_case1.json, used when run from elsewhere. */
static const char fallback_case[] =
    "{\"schema_version\": 1, \"name\": \"compression_case1\","
    " \"lattice\": {\"dx\": 0.05, \"offset\": [0, 0], \"h_over_dx\": 1.5},"
    " \"materials\": [{\"name\": \"soil\", \"model\": \"mohr_coulomb\", \"density\": 1800,"
    "   \"young\": 1.0e7, \"poisson\": 0.3, \"cohesion\": 10000, \"friction_angle\": 30,"
    "   \"dilatancy_angle\": 15}],"
    " \"bodies\": ["
    "  {\"name\": \"specimen\", \"material\": \"soil\", \"kind\": \"soil\", \"shape\":"
    "   {\"type\": \"rectangle\", \"min\": [-0.275, -0.025], \"max\": [0.275, 1.025]}},"
    "  {\"name\": \"base\", \"material\": \"soil\", \"kind\": \"fixed\", \"shape\":"
    "   {\"type\": \"rectangle\", \"min\": [-0.275, -0.175], \"max\": [0.275, -0.025]}},"
    "  {\"name\": \"platen\", \"material\": \"soil\", \"kind\": \"prescribed\", \"shape\":"
    "   {\"type\": \"rectangle\", \"min\": [-0.275, 1.025], \"max\": [0.275, 1.175]},"
    "   \"motion\": {\"type\": \"constant\", \"velocity\": [0, -0.01]}}],"
    " \"stages\": [{\"name\": \"compression\", \"duration\": 5.0, \"output\": {\"frame_interval\": "
    "0.1}}],"
    " \"monitors\": ["
    "  {\"name\": \"axial_displacement\", \"type\": \"displacement\", \"body\": \"platen\","
    "   \"component\": \"y\", \"scale\": -1},"
    "  {\"name\": \"volume_change\", \"type\": \"volume_change\", \"body\": \"specimen\"},"
    "  {\"name\": \"axial_stress\", \"type\": \"reaction\", \"body\": \"platen\","
    "   \"component\": \"y\", \"width\": 0.55}]}";

static cJSON *base_case(void)
{
  FILE *f = fopen("cases/compression_case1.json", "rb");
  cJSON *c = NULL;
  if (f) {
    char *buf = malloc(1 << 20);
    size_t n = buf ? fread(buf, 1, (1 << 20) - 1, f) : 0;
    fclose(f);
    if (buf) {
      buf[n] = '\0';
      c = cJSON_Parse(buf);
    }
    free(buf);
  }
  if (!c)
    c = cJSON_Parse(fallback_case);
  ck_assert_ptr_nonnull(c);
  return c;
}

/* The compression case with stages[0].duration = duration (malloc'd text). */
static char *case_text(double duration)
{
  cJSON *c = base_case();
  cJSON *st0 = cJSON_GetArrayItem(cJSON_GetObjectItemCaseSensitive(c, "stages"), 0);
  cJSON_ReplaceItemInObjectCaseSensitive(st0, "duration", cJSON_CreateNumber(duration));
  char *t = cJSON_Print(c);
  cJSON_Delete(c);
  return t;
}

/* POST a case; expects 201 and returns the job id (malloc'd). */
static char *submit(const svc *s, const char *text)
{
  http_response r = req(s, "POST", "/jobs", text);
  CHECK(r.status == 201, "POST /jobs: %d %.500s", r.status, r.body);
  cJSON *j = json_of(&r);
  const char *id = jstr(j, "id");
  CHECK(id && strlen(id) == 32 && strspn(id, "0123456789abcdef") == 32, "bad id");
  char loc[64];
  snprintf(loc, sizeof loc, "/jobs/%s", id);
  const char *l = http_header_get(&r, "Location");
  CHECK(l && !strcmp(l, loc), "Location %s, expected %s", l ? l : "(none)", loc);
  CHECK(!strcmp(jstr(j, "status"), "queued"), "status %s after POST", jstr(j, "status"));
  const cJSON *links = cJSON_GetObjectItemCaseSensitive(j, "links");
  CHECK(links && jstr(links, "self") && !strcmp(jstr(links, "self"), loc), "links.self");
  char *out = strdup(id);
  cJSON_Delete(j);
  http_response_free(&r);
  return out;
}

static cJSON *job_get(const svc *s, const char *id)
{
  char path[96];
  snprintf(path, sizeof path, "/jobs/%s", id);
  http_response r = req(s, "GET", path, NULL);
  CHECK(r.status == 200, "GET %s: %d %.300s", path, r.status, r.body);
  cJSON *j = json_of(&r);
  http_response_free(&r);
  return j;
}

/* Poll until the job's status is want (or, with want "running", it has
 * taken a step); returns the description. */
static cJSON *wait_status(const svc *s, const char *id, const char *want, double timeout_s)
{
  const double t_end = now_s() + timeout_s;
  for (;;) {
    cJSON *j = job_get(s, id);
    const char *st = jstr(j, "status");
    int ok = st && !strcmp(st, want);
    if (ok && !strcmp(want, "running"))
      ok = jnum(j, "step") > 0;
    if (ok)
      return j;
    CHECK(now_s() < t_end, "job %s is %s after %.0f s, waiting for %s (error: %s)", id, st,
          timeout_s, want, jstr(j, "error") ? jstr(j, "error") : "none");
    if (strcmp(want, st) &&
        (!strcmp(st, "failed") || !strcmp(st, "succeeded") || !strcmp(st, "cancelled")))
      CHECK(0, "job %s ended %s while waiting for %s (error: %s)", id, st, want,
            jstr(j, "error") ? jstr(j, "error") : "none");
    cJSON_Delete(j);
    sleep_ms(10);
  }
}

static void write_file(const char *path, const void *data, size_t n)
{
  FILE *f = fopen(path, "wb");
  ck_assert_ptr_nonnull(f);
  ck_assert_uint_eq(fwrite(data, 1, n, f), n);
  ck_assert_int_eq(fclose(f), 0);
}

/* A whole file as a string (caller frees), NULL if unreadable. */
static char *file_text(const char *path)
{
  FILE *f = fopen(path, "rb");
  if (!f)
    return NULL;
  fseek(f, 0, SEEK_END);
  long n = ftell(f);
  fseek(f, 0, SEEK_SET);
  char *buf = malloc((size_t)n + 1);
  size_t k = buf ? fread(buf, 1, (size_t)n, f) : 0;
  fclose(f);
  if (buf)
    buf[k] = '\0';
  return buf;
}

static int is_rfc3339(const char *s)
{
  /* 2025-01-31T12:00:00.000Z */
  static const char pat[] = "dddd-dd-ddTdd:dd:dd.dddZ";
  if (!s || strlen(s) != sizeof pat - 1)
    return 0;
  for (size_t i = 0; pat[i]; i++)
    if (pat[i] == 'd' ? (s[i] < '0' || s[i] > '9') : s[i] != pat[i])
      return 0;
  return 1;
}

/* Download a job's result into root/name; returns the path (malloc'd). */
static char *download(const svc *s, const char *id, const char *name)
{
  char path[96];
  snprintf(path, sizeof path, "/jobs/%s/result", id);
  http_response r = req(s, "GET", path, NULL);
  CHECK(r.status == 200, "GET %s: %d %.300s", path, r.status, r.body);
  const char *ct = http_header_get(&r, "Content-Type");
  CHECK(ct && !strcmp(ct, "application/x-hdf5"), "Content-Type %s", ct ? ct : "(none)");
  const char *cl = http_header_get(&r, "Content-Length");
  CHECK(cl && strtoull(cl, NULL, 10) == r.body_len, "Content-Length %s for %zu bytes",
        cl ? cl : "(none)", r.body_len);
  CHECK(r.body_len > 8 && !memcmp(r.body, "\211HDF\r\n\032\n", 8), "not an HDF5 file");
  char *file = malloc(strlen(s->root) + strlen(name) + 2);
  sprintf(file, "%s/%s", s->root, name);
  write_file(file, r.body, r.body_len);
  http_response_free(&r);
  return file;
}

static sphsoil_result *open_result(const char *path)
{
  sphsoil_result *res = NULL;
  char err[512];
  sphsoil_status st = sphsoil_result_open(path, &res, err, sizeof err);
  CHECK(st == SPHSOIL_OK, "sphsoil_result_open %s: %s", path, err);
  return res;
}

static int same_double(double a, double b)
{
  return (isnan(a) && isnan(b)) || a == b;
}

/* Every series of a and b has the same name, length and values, exactly. */
static void compare_results(const char *pa, const char *pb)
{
  sphsoil_result *a = open_result(pa), *b = open_result(pb);
  const size_t n = sphsoil_result_series_count(a), len = sphsoil_result_series_length(a);
  CHECK(n == sphsoil_result_series_count(b), "series count %zu vs %zu", n,
        sphsoil_result_series_count(b));
  CHECK(len == sphsoil_result_series_length(b), "series length %zu vs %zu", len,
        sphsoil_result_series_length(b));
  CHECK(n > 3 && len > 2, "too little to compare (%zu series of %zu)", n, len);
  double *va = malloc(len * sizeof *va), *vb = malloc(len * sizeof *vb);
  for (size_t i = 0; i < n; i++) {
    const char *nm = sphsoil_result_series_name(a, i);
    CHECK(!strcmp(nm, sphsoil_result_series_name(b, i)), "series %zu: %s vs %s", i, nm,
          sphsoil_result_series_name(b, i));
    ck_assert_int_eq(sphsoil_result_read_series(a, nm, va, len), SPHSOIL_OK);
    ck_assert_int_eq(sphsoil_result_read_series(b, nm, vb, len), SPHSOIL_OK);
    for (size_t k = 0; k < len; k++)
      CHECK(same_double(va[k], vb[k]), "series %s[%zu]: %.17g vs %.17g", nm, k, va[k], vb[k]);
  }
  free(va);
  free(vb);
  /* and every field of every frame */
  static const char *const fields[] = {"position",     "velocity", "displacement",
                                       "stress",       "density",  "plastic_strain",
                                       "shear_strain", "material", "kind"};
  static const size_t comps[] = {2, 2, 2, 4, 1, 1, 1, 1, 1};
  const size_t nf = sphsoil_result_frame_count(a), np = sphsoil_result_particle_count(a);
  CHECK(nf == sphsoil_result_frame_count(b), "frame count %zu vs %zu", nf,
        sphsoil_result_frame_count(b));
  CHECK(np == sphsoil_result_particle_count(b), "particles %zu vs %zu", np,
        sphsoil_result_particle_count(b));
  CHECK(nf >= 2 && np > 0, "too little to compare (%zu frames of %zu particles)", nf, np);
  va = malloc(4 * np * sizeof *va);
  vb = malloc(4 * np * sizeof *vb);
  for (size_t fr = 0; fr < nf; fr++)
    for (size_t q = 0; q < sizeof fields / sizeof fields[0]; q++) {
      const size_t m = comps[q] * np;
      ck_assert_int_eq(sphsoil_result_read_field(a, fr, fields[q], va, m), SPHSOIL_OK);
      ck_assert_int_eq(sphsoil_result_read_field(b, fr, fields[q], vb, m), SPHSOIL_OK);
      for (size_t k = 0; k < m; k++)
        CHECK(same_double(va[k], vb[k]), "frame %zu %s[%zu]: %.17g vs %.17g", fr, fields[q], k,
              va[k], vb[k]);
    }
  free(va);
  free(vb);
  sphsoil_result_close(a);
  sphsoil_result_close(b);
}

/* ---- tests: the normal path ------------------------------------------------------ */

START_TEST(submit_poll_download)
{
  svc s;
  make_root(&s);
  start_service(&s, NULL, NULL);

  http_response r = req(&s, "GET", "/health", NULL);
  cJSON *j = json_of(&r);
  CHECK(r.status == 200 && !strcmp(jstr(j, "status"), "ok"), "health");
  cJSON_Delete(j);
  http_response_free(&r);
  r = req(&s, "GET", "/version", NULL);
  j = json_of(&r);
  CHECK(r.status == 200 && !strcmp(jstr(j, "version"), sphsoil_version_string()) &&
            jnum(j, "schema_version") == SPHSOIL_SCHEMA_VERSION,
        "version: %s", r.body);
  cJSON_Delete(j);
  http_response_free(&r);

  char *text = case_text(SHORT_S);
  char *id = submit(&s, text);
  j = wait_status(&s, id, "succeeded", 60);
  CHECK(jnum(j, "progress") == 1.0, "progress %g", jnum(j, "progress"));
  CHECK(fabs(jnum(j, "time") - SHORT_S) < 1e-12, "time %g", jnum(j, "time"));
  CHECK(jnum(j, "step") > 100 && jnum(j, "particles") == 297, "step %g particles %g",
        jnum(j, "step"), jnum(j, "particles"));
  CHECK(is_rfc3339(jstr(j, "submitted")) && is_rfc3339(jstr(j, "started")) &&
            is_rfc3339(jstr(j, "finished")),
        "time stamps %s %s %s", jstr(j, "submitted"), jstr(j, "started"), jstr(j, "finished"));
  CHECK(strcmp(jstr(j, "submitted"), jstr(j, "started")) <= 0 &&
            strcmp(jstr(j, "started"), jstr(j, "finished")) <= 0,
        "time stamps out of order");
  CHECK(cJSON_IsNull(cJSON_GetObjectItemCaseSensitive(j, "error")), "error member");
  cJSON_Delete(j);

  /* the case as submitted, byte for byte */
  char path[96];
  snprintf(path, sizeof path, "/jobs/%s/case", id);
  r = req(&s, "GET", path, NULL);
  CHECK(r.status == 200 && r.body_len == strlen(text) && !memcmp(r.body, text, r.body_len),
        "GET case differs from the submitted text");
  http_response_free(&r);

  /* the result file and the series endpoint agree */
  char *file = download(&s, id, "result.h5");
  sphsoil_result *res = open_result(file);
  CHECK(!strcmp(sphsoil_result_stop_reason(res), "finished"), "stop reason %s",
        sphsoil_result_stop_reason(res));
  snprintf(path, sizeof path, "/jobs/%s/series", id);
  r = req(&s, "GET", path, NULL);
  CHECK(r.status == 200, "GET series: %d", r.status);
  const char *sh = http_header_get(&r, "Sphsoil-Series");
  CHECK(sh && !strcmp(sh, "complete"), "Sphsoil-Series %s", sh ? sh : "(none)");
  cJSON *ser = json_of(&r);
  const size_t ns = sphsoil_result_series_count(res), len = sphsoil_result_series_length(res);
  CHECK((size_t)cJSON_GetArraySize(ser) == ns, "%d series in JSON, %zu in the file",
        cJSON_GetArraySize(ser), ns);
  CHECK(len > 2, "series length %zu", len);
  double *v = malloc(len * sizeof *v);
  size_t i = 0;
  for (const cJSON *col = ser->child; col; col = col->next, i++) {
    const char *nm = sphsoil_result_series_name(res, i);
    CHECK(!strcmp(col->string, nm), "series %zu is %s in JSON, %s in the file", i, col->string, nm);
    CHECK((size_t)cJSON_GetArraySize(col) == len, "%s: %d values, %zu in the file", nm,
          cJSON_GetArraySize(col), len);
    ck_assert_int_eq(sphsoil_result_read_series(res, nm, v, len), SPHSOIL_OK);
    size_t k = 0;
    for (const cJSON *x = col->child; x; x = x->next, k++) {
      const double jv = cJSON_IsNull(x) ? NAN : x->valuedouble;
      CHECK(cJSON_IsNumber(x) || cJSON_IsNull(x), "%s[%zu] is not a number", nm, k);
      CHECK(same_double(jv, v[k]), "%s[%zu]: %.17g in JSON, %.17g in the file", nm, k, jv, v[k]);
    }
  }
  free(v);
  cJSON_Delete(ser);
  http_response_free(&r);
  /* the series list: names, units and descriptions of the file */
  snprintf(path, sizeof path, "/jobs/%s/series/list", id);
  r = req(&s, "GET", path, NULL);
  CHECK(r.status == 200, "GET series/list: %d", r.status);
  sh = http_header_get(&r, "Sphsoil-Series");
  CHECK(sh && !strcmp(sh, "complete"), "Sphsoil-Series %s", sh ? sh : "(none)");
  ser = json_of(&r);
  const cJSON *list = cJSON_GetObjectItemCaseSensitive(ser, "series");
  CHECK((size_t)cJSON_GetArraySize(list) == ns && jnum(ser, "count") == (double)ns,
        "%d series listed, %zu in the file", cJSON_GetArraySize(list), ns);
  i = 0;
  int saw_volume = 0;
  for (const cJSON *e = list ? list->child : NULL; e; e = e->next, i++) {
    CHECK(!strcmp(jstr(e, "name"), sphsoil_result_series_name(res, i)) &&
              !strcmp(jstr(e, "units"), sphsoil_result_series_units(res, i)) &&
              !strcmp(jstr(e, "description"), sphsoil_result_series_description(res, i)),
          "series %zu: %s (%s) listed", i, jstr(e, "name"), jstr(e, "units"));
    CHECK(jstr(e, "units")[0], "series %s has no units", jstr(e, "name"));
    saw_volume |= !strcmp(jstr(e, "name"), "volume_change") && !strcmp(jstr(e, "units"), "m^3/m");
  }
  CHECK(saw_volume, "volume_change in m^3/m not listed: %s", r.body);
  cJSON_Delete(ser);
  http_response_free(&r);
  sphsoil_result_close(res);

  /* listed; deleted: 204, then 404 and no folder */
  r = req(&s, "GET", "/jobs", NULL);
  j = json_of(&r);
  const cJSON *jobs = cJSON_GetObjectItemCaseSensitive(j, "jobs");
  CHECK(cJSON_GetArraySize(jobs) == 1 && !strcmp(jstr(cJSON_GetArrayItem(jobs, 0), "id"), id),
        "GET /jobs: %s", r.body);
  cJSON_Delete(j);
  http_response_free(&r);
  snprintf(path, sizeof path, "/jobs/%s", id);
  r = req(&s, "DELETE", path, NULL);
  CHECK(r.status == 204 && r.body_len == 0, "DELETE finished job: %d", r.status);
  http_response_free(&r);
  r = req(&s, "GET", path, NULL);
  cJSON_Delete(expect_problem(&r, 404, "job-not-found"));
  http_response_free(&r);
  char dir[300];
  snprintf(dir, sizeof dir, "%s/jobs/%s", s.data, id);
  struct stat st;
  CHECK(stat(dir, &st) != 0 && errno == ENOENT, "%s still exists", dir);

  /* access log: time client method path status bytes duration */
  char want[160];
  snprintf(want, sizeof want, " 127.0.0.1 GET /jobs/%s/result 200 ", id);
  /* the server writes a request's line when the request completes, which
   * can be after the client has its response: wait for the lines (5 s) */
  char *log = NULL;
  for (int tries = 0; tries < 500; tries++) {
    free(log);
    log = file_text(s.log);
    if (log && strstr(log, want) && strstr(log, " POST /jobs 201 ") &&
        strstr(log, " DELETE /jobs/") && strstr(log, "ms\n"))
      break;
    sleep_ms(10);
  }
  CHECK(log && strstr(log, want) && strstr(log, " POST /jobs 201 ") &&
            strstr(log, " DELETE /jobs/") && strstr(log, "ms\n"),
        "access log lines missing (%s)", want);
  free(log);

  stop_clean(&s);
  free(file);
  free(id);
  free(text);
  remove_root(&s);
}
END_TEST

/* A case whose stage is a factor-of-safety search (type strength_reduction,
 * docs/design.md section 2.20): the job runs the search and reports the
 * factor in its description, and its result file carries it too. */
static const char search_case[] =
    "{\"schema_version\": 1, \"name\": \"cut_search\","
    " \"lattice\": {\"dx\": 0.1, \"offset\": [0.05, 0.05], \"h_over_dx\": 1.5},"
    " \"numerics\": {\"formulation\": \"paper\", \"density\": \"continuity\", \"hourglass\": 3},"
    " \"materials\": [{\"name\": \"clay\", \"model\": \"mohr_coulomb\", \"density\": 2000,"
    "   \"young\": 5.0e6, \"poisson\": 0.3, \"cohesion\": 6800, \"friction_angle\": 0,"
    "   \"dilatancy_angle\": 0}],"
    " \"bodies\": ["
    "  {\"name\": \"soil\", \"material\": \"clay\", \"kind\": \"soil\","
    "   \"shape\": {\"type\": \"rectangle\", \"min\": [0, 0], \"max\": [2.5, 1.0]}},"
    "  {\"name\": \"base\", \"material\": \"clay\", \"kind\": \"fixed\","
    "   \"shape\": {\"type\": \"rectangle\", \"min\": [-1.0, -0.3], \"max\": [2.8, 0]}},"
    "  {\"name\": \"wall\", \"material\": \"clay\", \"kind\": \"fixed\","
    "   \"shape\": {\"type\": \"rectangle\", \"min\": [2.5, 0], \"max\": [2.8, 1.0]}}],"
    " \"stages\": [{\"name\": \"gravity\", \"type\": \"strength_reduction\","
    "   \"search\": {\"range\": [1.0, 1.8], \"tolerance\": 0.2}, \"duration\": 3.0,"
    "   \"gravity\": [0, -9.81], \"ramp\": 0.3, \"damping\": {\"type\": \"viscous\","
    "   \"coefficient\": 50}, \"until\": {\"kinetic_energy_ratio\": 1e-4, \"min_duration\": 0.5},"
    "   \"output\": {\"frame_interval\": 0.5}}]}";

START_TEST(search_job_reports_factor_of_safety)
{
  svc s;
  make_root(&s);
  start_service(&s, NULL, NULL);
  char *id = submit(&s, search_case);
  cJSON *j = wait_status(&s, id, "succeeded", 300);
  const double F = jnum(j, "factor_of_safety");
  const cJSON *br = cJSON_GetObjectItemCaseSensitive(j, "factor_of_safety_bracket");
  CHECK(cJSON_GetArraySize(br) == 2, "no factor_of_safety_bracket: %s", cJSON_PrintUnformatted(j));
  const double lo = cJSON_GetArrayItem(br, 0)->valuedouble;
  const double hi = cJSON_GetArrayItem(br, 1)->valuedouble;
  /* the stage's range and tolerance: trials 1.0, 1.8, 1.4, 1.2 */
  CHECK(fabs(lo - 1.2) < 1e-9 && fabs(hi - 1.4) < 1e-9 && fabs(F - 1.3) < 1e-9 &&
            jnum(j, "trials") == 4,
        "factor %g in [%g, %g] after %g trials", F, lo, hi, jnum(j, "trials"));
  CHECK(strstr(jstr(j, "stop_reason"), "factor of safety 1.3"), "stop_reason %s",
        jstr(j, "stop_reason"));
  cJSON_Delete(j);
  /* the result file: the lowest failing trial, with the attribute */
  char *file = download(&s, id, "result.h5");
  hid_t h = H5Fopen(file, H5F_ACC_RDONLY, H5P_DEFAULT);
  CHECK(h >= 0, "cannot open %s", file);
  double fa = 0.0;
  hid_t a = H5Aopen(h, "factor_of_safety", H5P_DEFAULT);
  CHECK(a >= 0 && H5Aread(a, H5T_NATIVE_DOUBLE, &fa) >= 0 && fabs(fa - F) < 1e-9,
        "attribute %g, job %g", fa, F);
  H5Aclose(a);
  H5Fclose(h);
  /* the record on disk keeps it across a restart */
  stop_clean(&s);
  start_service(&s, NULL, NULL);
  j = job_get(&s, id);
  CHECK(fabs(jnum(j, "factor_of_safety") - F) < 1e-9, "after a restart: %g",
        jnum(j, "factor_of_safety"));
  cJSON_Delete(j);
  stop_clean(&s);
  free(file);
  free(id);
  remove_root(&s);
}
END_TEST

/* ---- tests: every error answer ----------------------------------------------------- */

START_TEST(error_body_too_large)
{
  svc s;
  make_root(&s);
  const char *const opts[] = {"--max-body", "4096", NULL};
  start_service(&s, opts, NULL);
  const size_t n = 5000;
  char *big = malloc(n);
  memset(big, ' ', n);
  big[0] = '{';
  big[n - 1] = '}';
  static const int modes[3] = {HTTP_BODY_LENGTH, HTTP_BODY_CHUNKED, HTTP_BODY_EXPECT};
  for (int m = 0; m < 3; m++) {
    http_conn *c = http_connect(HOST, s.port, 10000, NULL, 0);
    CHECK(c != NULL, "connect");
    http_response r;
    char err[256];
    int rc = http_send(c, "POST", "/jobs", NULL, big, n, modes[m], &r, err, sizeof err);
    http_close(c);
    CHECK(rc == 0, "mode %d: %s", m, err);
    cJSON *j = expect_problem(&r, 413, "body-too-large");
    CHECK(jnum(j, "limit") == 4096, "limit %g", jnum(j, "limit"));
    CHECK(strstr(jstr(j, "detail"), "4096") != NULL, "detail: %s", jstr(j, "detail"));
    cJSON_Delete(j);
    http_response_free(&r);
  }
  /* a body just under the limit is read (and is not a case) */
  big[4000] = '\0';
  big[3999] = '}';
  http_response r = req(&s, "POST", "/jobs", big);
  cJSON_Delete(expect_problem(&r, 400, "invalid-case"));
  http_response_free(&r);
  free(big);
  stop_clean(&s);
  remove_root(&s);
}
END_TEST

START_TEST(error_too_many_particles)
{
  svc s;
  make_root(&s);
  const char *const opts[] = {"--max-particles", "200", NULL};
  start_service(&s, opts, NULL);
  char *text = case_text(SHORT_S);
  http_response r = req(&s, "POST", "/jobs", text);
  cJSON *j = expect_problem(&r, 422, "too-many-particles");
  CHECK(jnum(j, "particles") == 297 && jnum(j, "limit") == 200, "particles %g limit %g",
        jnum(j, "particles"), jnum(j, "limit"));
  CHECK(strstr(jstr(j, "detail"), "297") != NULL, "detail: %s", jstr(j, "detail"));
  cJSON_Delete(j);
  http_response_free(&r);
  free(text);
  stop_clean(&s);
  remove_root(&s);
}
END_TEST

START_TEST(error_too_much_work)
{
  svc s;
  make_root(&s);
  start_service(&s, NULL, NULL); /* default --max-particle-steps 1e12 */
  char *text = case_text(1.0e6); /* ~5.8e9 steps x 297 particles = 1.7e12 */
  http_response r = req(&s, "POST", "/jobs", text);
  cJSON *j = expect_problem(&r, 422, "too-much-work");
  CHECK(jnum(j, "limit") == 1e12, "limit %g", jnum(j, "limit"));
  CHECK(jnum(j, "particles") * jnum(j, "estimated_steps") > 1e12, "particle-steps %g",
        jnum(j, "particles") * jnum(j, "estimated_steps"));
  cJSON_Delete(j);
  http_response_free(&r);
  free(text);
  r = req(&s, "GET", "/jobs", NULL);
  j = json_of(&r);
  CHECK(jnum(j, "count") == 0, "a refused job was stored");
  cJSON_Delete(j);
  http_response_free(&r);
  stop_clean(&s);
  remove_root(&s);
}
END_TEST

START_TEST(error_queue_full)
{
  svc s;
  make_root(&s);
  const char *const opts[] = {"--workers", "1", "--max-queue", "1", NULL};
  start_service(&s, opts, NULL);
  char *text = case_text(LONG_S);
  char *a = submit(&s, text);
  cJSON_Delete(wait_status(&s, a, "running", 30));
  char *b = submit(&s, text); /* waits: the queue holds one */
  http_response r = req(&s, "POST", "/jobs", text);
  cJSON *j = expect_problem(&r, 503, "queue-full");
  const char *ra = http_header_get(&r, "Retry-After");
  CHECK(ra && strspn(ra, "0123456789") == strlen(ra) && atoi(ra) >= 1, "Retry-After %s",
        ra ? ra : "(none)");
  CHECK(jnum(j, "max_queue") == 1 && jnum(j, "retry_after") == atoi(ra), "members");
  cJSON_Delete(j);
  http_response_free(&r);
  /* cancel the waiting one: its slot is free again */
  char path[96];
  snprintf(path, sizeof path, "/jobs/%s", b);
  r = req(&s, "DELETE", path, NULL);
  j = json_of(&r);
  CHECK(r.status == 200 && !strcmp(jstr(j, "status"), "cancelled"), "cancel queued: %d %s",
        r.status, r.body);
  cJSON_Delete(j);
  http_response_free(&r);
  char *c = submit(&s, text);
  snprintf(path, sizeof path, "/jobs/%s/result", b);
  r = req(&s, "GET", path, NULL);
  cJSON_Delete(expect_problem(&r, 404, "no-result"));
  http_response_free(&r);
  snprintf(path, sizeof path, "/jobs/%s/result", c);
  r = req(&s, "GET", path, NULL);
  j = expect_problem(&r, 409, "job-not-finished");
  CHECK(!strcmp(jstr(j, "job_status"), "queued"), "job_status %s", jstr(j, "job_status"));
  cJSON_Delete(j);
  http_response_free(&r);
  snprintf(path, sizeof path, "/jobs/%s/series", c);
  r = req(&s, "GET", path, NULL);
  cJSON_Delete(expect_problem(&r, 409, "job-not-finished"));
  http_response_free(&r);
  snprintf(path, sizeof path, "/jobs/%s/series/list", c);
  r = req(&s, "GET", path, NULL);
  cJSON_Delete(expect_problem(&r, 409, "job-not-finished"));
  http_response_free(&r);
  stop_clean(&s);
  free(a);
  free(b);
  free(c);
  free(text);
  remove_root(&s);
}
END_TEST

START_TEST(error_not_found)
{
  svc s;
  make_root(&s);
  start_service(&s, NULL, NULL);
  static const char *const job_paths[] = {"/jobs/0123456789abcdef0123456789abcdef",
                                          "/jobs/0123456789abcdef0123456789abcdef/result",
                                          "/jobs/0123456789abcdef0123456789abcdef/series/list",
                                          "/jobs/0123456789ABCDEF0123456789ABCDEF",
                                          "/jobs/xyz",
                                          "/jobs/0123456789abcdef0123456789abcde",
                                          "/jobs/0123456789abcdef0123456789abcdef0/series",
                                          "/jobs/................................/result"};
  for (size_t i = 0; i < sizeof job_paths / sizeof job_paths[0]; i++) {
    http_response r = req(&s, "GET", job_paths[i], NULL);
    cJSON *j = expect_problem(&r, 404, "job-not-found");
    CHECK(!strcmp(jstr(j, "instance"), job_paths[i]), "instance %s", jstr(j, "instance"));
    cJSON_Delete(j);
    http_response_free(&r);
  }
  /* traversal attempts never reach the file system */
  static const char *const traversal[] = {"/jobs/..%2F..%2F..%2Fetc%2Fpasswd/result",
                                          "/jobs/../../../etc/passwd", "/jobs/%2e%2e/case",
                                          "/jobs/....................../../../../result"};
  for (size_t i = 0; i < sizeof traversal / sizeof traversal[0]; i++) {
    http_response r = req(&s, "GET", traversal[i], NULL);
    CHECK(r.status == 404, "%s: %d", traversal[i], r.status);
    cJSON_Delete(json_of(&r));
    http_response_free(&r);
  }
  static const char *const other[] = {
      "/index.html",   "/nope", "/jobs/", "/jobsx", "/jobs/0123456789abcdef0123456789abcdef/nope",
      "/problems/nope"};
  for (size_t i = 0; i < sizeof other / sizeof other[0]; i++) {
    http_response r = req(&s, "GET", other[i], NULL);
    cJSON_Delete(expect_problem(&r, 404, "not-found"));
    http_response_free(&r);
  }
  /* every problem type is documented at its URI */
  http_response r = req(&s, "GET", "/problems/queue-full", NULL);
  cJSON *j = json_of(&r);
  CHECK(r.status == 200 && jnum(j, "status") == 503 && jstr(j, "description"), "%s", r.body);
  cJSON_Delete(j);
  http_response_free(&r);
  stop_clean(&s);
  remove_root(&s);
}
END_TEST

START_TEST(error_method_not_allowed)
{
  svc s;
  make_root(&s);
  start_service(&s, NULL, NULL);
  static const struct {
    const char *method, *path, *allow;
  } cases[] = {{"PUT", "/jobs", "GET, HEAD, POST"},
               {"DELETE", "/jobs", "GET, HEAD, POST"},
               {"POST", "/jobs/0123456789abcdef0123456789abcdef", "GET, HEAD, DELETE"},
               {"PATCH", "/jobs/0123456789abcdef0123456789abcdef", "GET, HEAD, DELETE"},
               {"DELETE", "/health", "GET, HEAD"},
               {"POST", "/version", "GET, HEAD"},
               {"DELETE", "/jobs/0123456789abcdef0123456789abcdef/result", "GET, HEAD"}};
  for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
    http_response r = req(&s, cases[i].method, cases[i].path, NULL);
    cJSON *j = expect_problem(&r, 405, "method-not-allowed");
    const char *allow = http_header_get(&r, "Allow");
    CHECK(allow && !strcmp(allow, cases[i].allow), "%s %s: Allow %s, expected %s", cases[i].method,
          cases[i].path, allow ? allow : "(none)", cases[i].allow);
    CHECK(strstr(jstr(j, "detail"), cases[i].method) != NULL, "detail %s", jstr(j, "detail"));
    cJSON_Delete(j);
    http_response_free(&r);
  }
  stop_clean(&s);
  remove_root(&s);
}
END_TEST

START_TEST(error_malformed_json)
{
  svc s;
  make_root(&s);
  start_service(&s, NULL, NULL);
  /* the parse stops at the '}' on line 3, column 11 (byte 35) */
  const char *body = "{\n  \"schema_version\": 1,\n  \"name\": }\n";
  http_response r = req(&s, "POST", "/jobs", body);
  cJSON *j = expect_problem(&r, 400, "malformed-json");
  const cJSON *pos = cJSON_GetObjectItemCaseSensitive(j, "position");
  CHECK(pos && jnum(pos, "line") == 3 && jnum(pos, "column") == 11 && jnum(pos, "offset") == 35,
        "position %s", r.body);
  CHECK(strstr(jstr(j, "detail"), "line 3") != NULL, "the detail does not name the line: %s",
        jstr(j, "detail"));
  cJSON_Delete(j);
  http_response_free(&r);
  r = req(&s, "POST", "/jobs", "");
  cJSON_Delete(expect_problem(&r, 400, "malformed-json"));
  http_response_free(&r);
  stop_clean(&s);
  remove_root(&s);
}
END_TEST

static int has_error_path(const cJSON *errors, const char *path)
{
  for (const cJSON *e = errors ? errors->child : NULL; e; e = e->next)
    if (jstr(e, "path") && !strcmp(jstr(e, "path"), path) && jstr(e, "message") &&
        jstr(e, "message")[0])
      return 1;
  return 0;
}

START_TEST(error_invalid_case)
{
  svc s;
  make_root(&s);
  start_service(&s, NULL, NULL);
  cJSON *c = base_case();
  cJSON *m0 = cJSON_GetArrayItem(cJSON_GetObjectItemCaseSensitive(c, "materials"), 0);
  cJSON_ReplaceItemInObjectCaseSensitive(m0, "poisson", cJSON_CreateNumber(0.7));
  cJSON_ReplaceItemInObjectCaseSensitive(m0, "young", cJSON_CreateNumber(-1.0e7));
  cJSON_AddNumberToObject(c, "unknown_key", 1);
  cJSON_ReplaceItemInObjectCaseSensitive(cJSON_GetObjectItemCaseSensitive(c, "lattice"), "dx",
                                         cJSON_CreateNumber(0));
  char *text = cJSON_Print(c);
  cJSON_Delete(c);
  http_response r = req(&s, "POST", "/jobs", text);
  cJSON *j = expect_problem(&r, 400, "invalid-case");
  const cJSON *errors = cJSON_GetObjectItemCaseSensitive(j, "errors");
  CHECK(cJSON_GetArraySize(errors) >= 4, "%d errors: %s", cJSON_GetArraySize(errors), r.body);
  CHECK(has_error_path(errors, "materials[0].poisson") &&
            has_error_path(errors, "materials[0].young") && has_error_path(errors, "lattice.dx") &&
            has_error_path(errors, "unknown_key"),
        "errors: %s", r.body);
  cJSON_Delete(j);
  http_response_free(&r);
  free(text);
  stop_clean(&s);
  remove_root(&s);
}
END_TEST

/* The compression case with a base-motion record read from a file. */
static char *case_with_record_file(const char *file)
{
  cJSON *c = base_case();
  cJSON *st0 = cJSON_GetArrayItem(cJSON_GetObjectItemCaseSensitive(c, "stages"), 0);
  cJSON_ReplaceItemInObjectCaseSensitive(st0, "duration", cJSON_CreateNumber(SHORT_S));
  cJSON *ba = cJSON_AddObjectToObject(st0, "base_acceleration");
  cJSON_AddStringToObject(ba, "type", "record");
  cJSON *rec = cJSON_AddObjectToObject(ba, "record");
  cJSON_AddStringToObject(rec, "file", file);
  char *t = cJSON_Print(c);
  cJSON_Delete(c);
  return t;
}

START_TEST(error_file_references)
{
  svc s;
  make_root(&s);
  start_service(&s, NULL, NULL);
  const char *path = "stages[0].base_acceleration.record.file";
  char *text = case_with_record_file("motion.txt");
  http_response r = req(&s, "POST", "/jobs", text);
  cJSON *j = expect_problem(&r, 422, "files-not-allowed");
  CHECK(has_error_path(cJSON_GetObjectItemCaseSensitive(j, "errors"), path), "%s", r.body);
  CHECK(strstr(jstr(j, "detail"), path) != NULL, "detail %s", jstr(j, "detail"));
  cJSON_Delete(j);
  http_response_free(&r);
  free(text);
  stop_clean(&s);

  /* with --allow-files: inside the folder only */
  char allow[256], rec[300], outside[300];
  snprintf(allow, sizeof allow, "%s/records", s.root);
  ck_assert_int_eq(mkdir(allow, 0755), 0);
  snprintf(rec, sizeof rec, "%s/motion.txt", allow);
  write_file(rec, "0 0\n0.02 0.5\n0.04 -0.5\n0.06 0\n", 30);
  snprintf(outside, sizeof outside, "%s/secret.txt", s.root);
  write_file(outside, "0 0\n1 1\n", 8);
  const char *const opts[] = {"--allow-files", allow, NULL};
  start_service(&s, opts, NULL);
  static const char *const refused[] = {"../secret.txt", "/etc/passwd", "sub/../../secret.txt",
                                        "missing.txt"};
  static const char *const why[] = {"..", "absolute", "..", "not found"};
  for (size_t i = 0; i < 4; i++) {
    text = case_with_record_file(refused[i]);
    r = req(&s, "POST", "/jobs", text);
    j = expect_problem(&r, 422, "files-not-allowed");
    CHECK(strstr(jstr(j, "detail"), why[i]) && strstr(jstr(j, "detail"), path), "%s: %s",
          refused[i], jstr(j, "detail"));
    cJSON_Delete(j);
    http_response_free(&r);
    free(text);
  }
  text = case_with_record_file("motion.txt");
  char *id = submit(&s, text);
  cJSON_Delete(wait_status(&s, id, "succeeded", 60));
  free(id);
  free(text);
  stop_clean(&s);
  remove_root(&s);
}
END_TEST

START_TEST(error_unauthorized)
{
  svc s;
  make_root(&s);
  const char *token = "t0k3n-7f1c9e2a";
  start_service(&s, NULL, token);
  static const char *const paths[] = {"/jobs", "/version", "/nope",
                                      "/jobs/0123456789abcdef0123456789abcdef"};
  static const char *const bad[] = {NULL, "Authorization: Bearer wrong",
                                    "Authorization: Bearer t0k3n-7f1c9e2", /* a prefix */
                                    "Authorization: Basic dDBrM24tN2YxYzllMmE="};
  for (size_t i = 0; i < 4; i++)
    for (size_t k = 0; k < 4; k++) {
      g_auth = bad[k];
      http_response r = req(&s, "GET", paths[i], NULL);
      cJSON *j = expect_problem(&r, 401, "unauthorized");
      const char *wa = http_header_get(&r, "WWW-Authenticate");
      CHECK(wa && !strncmp(wa, "Bearer", 6), "WWW-Authenticate %s", wa ? wa : "(none)");
      cJSON_Delete(j);
      http_response_free(&r);
    }
  /* a POST without the token is refused before its body is read */
  g_auth = NULL;
  char *text = case_text(SHORT_S);
  http_response r = req(&s, "POST", "/jobs", text);
  cJSON_Delete(expect_problem(&r, 401, "unauthorized"));
  http_response_free(&r);
  /* /health needs none */
  r = req(&s, "GET", "/health", NULL);
  CHECK(r.status == 200, "/health without token: %d", r.status);
  http_response_free(&r);
  /* with the token everything passes */
  char auth[128];
  snprintf(auth, sizeof auth, "Authorization: Bearer %s", token);
  g_auth = auth;
  r = req(&s, "GET", "/jobs", NULL);
  CHECK(r.status == 200, "/jobs with token: %d", r.status);
  http_response_free(&r);
  char *id = submit(&s, text);
  cJSON_Delete(wait_status(&s, id, "succeeded", 60));
  char *file = download(&s, id, "auth.h5");
  g_auth = NULL;
  stop_clean(&s);
  free(file);
  free(id);
  free(text);
  remove_root(&s);
}
END_TEST

/* ---- tests: cancel, crash and restart ------------------------------------------------ */

START_TEST(cancel_running_job)
{
  svc s;
  make_root(&s);
  start_service(&s, NULL, NULL);
  char *text = case_text(LONG_S);
  char *id = submit(&s, text);
  cJSON_Delete(wait_status(&s, id, "running", 30));
  sleep_ms(300);
  char path[96];
  /* running: the partial series, no result yet */
  snprintf(path, sizeof path, "/jobs/%s/series", id);
  http_response r = req(&s, "GET", path, NULL);
  CHECK(r.status == 200, "series of a running job: %d", r.status);
  const char *sh = http_header_get(&r, "Sphsoil-Series");
  CHECK(sh && !strcmp(sh, "partial"), "Sphsoil-Series %s", sh ? sh : "(none)");
  cJSON *ser = json_of(&r);
  CHECK(cJSON_GetArraySize(cJSON_GetObjectItemCaseSensitive(ser, "time")) >= 1, "partial series");
  cJSON_Delete(ser);
  http_response_free(&r);
  snprintf(path, sizeof path, "/jobs/%s/series/list", id);
  r = req(&s, "GET", path, NULL);
  sh = http_header_get(&r, "Sphsoil-Series");
  CHECK(r.status == 200 && sh && !strcmp(sh, "partial"), "series/list of a running job: %d %s",
        r.status, sh ? sh : "(none)");
  ser = json_of(&r);
  const cJSON *first = cJSON_GetArrayItem(cJSON_GetObjectItemCaseSensitive(ser, "series"), 0);
  CHECK(!strcmp(jstr(first, "name"), "time") && !strcmp(jstr(first, "units"), "s"),
        "first listed series: %s", r.body);
  cJSON_Delete(ser);
  http_response_free(&r);
  snprintf(path, sizeof path, "/jobs/%s/result", id);
  r = req(&s, "GET", path, NULL);
  cJSON *j = expect_problem(&r, 409, "job-not-finished");
  CHECK(!strcmp(jstr(j, "job_status"), "running"), "job_status %s", jstr(j, "job_status"));
  cJSON_Delete(j);
  http_response_free(&r);

  snprintf(path, sizeof path, "/jobs/%s", id);
  const double t0 = now_s();
  r = req(&s, "DELETE", path, NULL);
  const double dt = now_s() - t0;
  j = json_of(&r);
  CHECK(r.status == 200 && !strcmp(jstr(j, "status"), "cancelled"),
        "DELETE of a running job: %d %s", r.status, r.body);
  CHECK(dt < 1.0, "the running job took %.3f s to stop", dt);
  fprintf(stderr, "cancel_running_job: stopped %.1f ms after DELETE, at step %.0f\n", 1e3 * dt,
          jnum(j, "step"));
  CHECK(jnum(j, "step") > 0 && jnum(j, "progress") < 1, "step %g progress %g", jnum(j, "step"),
        jnum(j, "progress"));
  CHECK(is_rfc3339(jstr(j, "finished")), "finished %s", jstr(j, "finished"));
  const double steps = jnum(j, "step");
  cJSON_Delete(j);
  http_response_free(&r);

  char *file = download(&s, id, "cancelled.h5");
  sphsoil_result *res = open_result(file);
  CHECK(!strcmp(sphsoil_result_stop_reason(res), "stopped"), "stop reason %s",
        sphsoil_result_stop_reason(res));
  const size_t len = sphsoil_result_series_length(res);
  CHECK(len > 1, "series length %zu", len);
  double *st = malloc(len * sizeof *st);
  ck_assert_int_eq(sphsoil_result_read_series(res, "step", st, len), SPHSOIL_OK);
  CHECK(st[len - 1] == steps, "last recorded step %g, job says %g", st[len - 1], steps);
  free(st);
  sphsoil_result_close(res);
  /* the series endpoint of the cancelled job is the file's */
  snprintf(path, sizeof path, "/jobs/%s/series", id);
  r = req(&s, "GET", path, NULL);
  sh = http_header_get(&r, "Sphsoil-Series");
  CHECK(r.status == 200 && sh && !strcmp(sh, "complete"), "series after cancel: %d", r.status);
  http_response_free(&r);
  /* a second DELETE removes it */
  snprintf(path, sizeof path, "/jobs/%s", id);
  r = req(&s, "DELETE", path, NULL);
  CHECK(r.status == 204, "DELETE of a cancelled job: %d", r.status);
  http_response_free(&r);
  stop_clean(&s);
  free(file);
  free(id);
  free(text);
  remove_root(&s);
}
END_TEST

START_TEST(unstable_job_fails)
{
  svc s;
  make_root(&s);
  start_service(&s, NULL, NULL);
  /* a blow-up criterion the moving platen itself exceeds at once */
  cJSON *c = base_case();
  cJSON *st0 = cJSON_GetArrayItem(cJSON_GetObjectItemCaseSensitive(c, "stages"), 0);
  cJSON_ReplaceItemInObjectCaseSensitive(st0, "duration", cJSON_CreateNumber(SHORT_S));
  cJSON *num = cJSON_GetObjectItemCaseSensitive(c, "numerics");
  if (!num)
    num = cJSON_AddObjectToObject(c, "numerics");
  cJSON_AddNumberToObject(num, "max_speed_factor", 1e-5);
  char *text = cJSON_Print(c);
  cJSON_Delete(c);
  char *id = submit(&s, text);
  cJSON *j = wait_status(&s, id, "failed", 60);
  const char *e = jstr(j, "error");
  CHECK(e && strstr(e, "unstable") && strstr(e, "max_speed_factor"), "error: %s", e ? e : "(none)");
  CHECK(is_rfc3339(jstr(j, "finished")), "finished %s", jstr(j, "finished"));
  cJSON_Delete(j);
  char *file = download(&s, id, "unstable.h5");
  sphsoil_result *res = open_result(file);
  CHECK(!strncmp(sphsoil_result_stop_reason(res), "unstable", 8), "stop reason %s",
        sphsoil_result_stop_reason(res));
  CHECK(sphsoil_result_frame_count(res) >= 1, "no frame in the partial result");
  sphsoil_result_close(res);
  stop_clean(&s);
  free(file);
  free(id);
  free(text);
  remove_root(&s);
}
END_TEST

static void read_job_json(const svc *s, const char *id, char *status, size_t n)
{
  char path[300];
  snprintf(path, sizeof path, "%s/jobs/%s/job.json", s->data, id);
  FILE *f = fopen(path, "rb");
  CHECK(f != NULL, "%s: %s", path, strerror(errno));
  char buf[8192];
  size_t k = fread(buf, 1, sizeof buf - 1, f);
  fclose(f);
  buf[k] = '\0';
  cJSON *j = cJSON_Parse(buf);
  CHECK(j && jstr(j, "status"), "%s is not a job record", path);
  snprintf(status, n, "%s", jstr(j, "status"));
  cJSON_Delete(j);
}

START_TEST(sigterm_requeues)
{
  svc s;
  make_root(&s);
  start_service(&s, NULL, NULL);
  char *text = case_text(LONG_S);
  char *a = submit(&s, text);
  char *b = submit(&s, text);
  cJSON_Delete(wait_status(&s, a, "running", 30));
  stop_clean(&s); /* a clean stop: the running job is queued again, not cancelled */
  char st[32];
  read_job_json(&s, a, st, sizeof st);
  CHECK(!strcmp(st, "queued"), "job.json of the stopped job says %s", st);
  read_job_json(&s, b, st, sizeof st);
  CHECK(!strcmp(st, "queued"), "job.json of the waiting job says %s", st);
  start_service(&s, NULL, NULL);
  /* submission order: a runs first again, b waits */
  cJSON *j = wait_status(&s, a, "running", 30);
  CHECK(jnum(j, "runs") == 2, "runs %g", jnum(j, "runs"));
  cJSON_Delete(j);
  j = job_get(&s, b);
  CHECK(!strcmp(jstr(j, "status"), "queued") && jnum(j, "queue_position") == 1, "b: %s %g",
        jstr(j, "status"), jnum(j, "queue_position"));
  cJSON_Delete(j);
  stop_clean(&s);
  free(a);
  free(b);
  free(text);
  remove_root(&s);
}
END_TEST

START_TEST(sigkill_restart)
{
  svc s;
  make_root(&s);
  start_service(&s, NULL, NULL);
  char *short_case = case_text(SHORT_S);
  char *a = submit(&s, short_case);
  cJSON_Delete(wait_status(&s, a, "succeeded", 60));
  char *fa = download(&s, a, "a-before.h5");
  char *long_case = case_text(0.6); /* ~3500 steps, about a second */
  char *b = submit(&s, long_case);
  char *c = submit(&s, short_case); /* queued behind b */
  cJSON_Delete(wait_status(&s, b, "running", 30));

  int st = stop_service(&s, SIGKILL);
  const double t_kill = now_s();
  CHECK(WIFSIGNALED(st) && WTERMSIG(st) == SIGKILL, "status %d", st);
  start_service(&s, NULL, NULL);
  const double t_up = now_s();
  cJSON *j = wait_status(&s, b, "running", 30);
  const double t_run = now_s();
  fprintf(stderr,
          "sigkill_restart: SIGKILL to job running again %.1f ms (restart until listening "
          "%.1f ms)\n",
          1e3 * (t_run - t_kill), 1e3 * (t_up - t_kill));
  CHECK(jnum(j, "runs") == 2, "runs %g", jnum(j, "runs"));
  cJSON_Delete(j);
  j = job_get(&s, c);
  CHECK(!strcmp(jstr(j, "status"), "queued"), "c is %s while b runs", jstr(j, "status"));
  cJSON_Delete(j);
  cJSON_Delete(wait_status(&s, b, "succeeded", 120));
  cJSON_Delete(wait_status(&s, c, "succeeded", 60));

  /* the earlier result is still served, unchanged */
  char *fa2 = download(&s, a, "a-after.h5");
  compare_results(fa, fa2);
  http_response r = req(&s, "GET", "/jobs", NULL);
  j = json_of(&r);
  const cJSON *jobs = cJSON_GetObjectItemCaseSensitive(j, "jobs");
  CHECK(cJSON_GetArraySize(jobs) == 3 && !strcmp(jstr(cJSON_GetArrayItem(jobs, 0), "id"), c) &&
            !strcmp(jstr(cJSON_GetArrayItem(jobs, 1), "id"), b) &&
            !strcmp(jstr(cJSON_GetArrayItem(jobs, 2), "id"), a),
        "GET /jobs is not newest first: %s", r.body);
  cJSON_Delete(j);
  http_response_free(&r);
  char *fb = download(&s, b, "b.h5");
  sphsoil_result *res = open_result(fb);
  CHECK(!strcmp(sphsoil_result_stop_reason(res), "finished"), "b: %s",
        sphsoil_result_stop_reason(res));
  sphsoil_result_close(res);
  stop_clean(&s);
  free(fa);
  free(fa2);
  free(fb);
  free(a);
  free(b);
  free(c);
  free(short_case);
  free(long_case);
  remove_root(&s);
}
END_TEST

/* Run the program with args, stdout and stderr to out_path; exit status. */
static int run_program(const char *const *args, const char *out_path)
{
  const char *argv[16];
  int a = 0;
  argv[a++] = service_bin();
  for (; *args && a < 15; args++)
    argv[a++] = *args;
  argv[a] = NULL;
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, out_path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  pid_t pid;
  int rc = posix_spawn(&pid, argv[0], &fa, NULL, (char *const *)argv, environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc)
    return -1;
  int st;
  waitpid(pid, &st, 0);
  return st;
}

/* A job killed with the service five times, each time while running, and
 * resumed by the next service from its last checkpoint, ends with the
 * result of `sphsoil run` of its case, bit for bit (docs/restart.md). */
START_TEST(killed_job_resumes_exactly)
{
  svc s;
  make_root(&s);
  const char *const opts[] = {"--checkpoint-every", "0.3", NULL};
  start_service(&s, opts, NULL);
  char *text = case_text(6.0); /* ~35000 steps: it outlasts five kills on a fast machine */
  char *id = submit(&s, text);
  cJSON_Delete(wait_status(&s, id, "running", 30));
  const double t0 = now_s();
  unsigned long long rng = 7;
  int kills = 0;
  for (int k = 0; k < 5; k++) {
    sleep_ms(300 + (int)(400 * tu_rand(&rng)));
    cJSON *j = job_get(&s, id);
    const int running = !strcmp(jstr(j, "status"), "running");
    cJSON_Delete(j);
    if (!running)
      break;
    const int st = stop_service(&s, SIGKILL);
    CHECK(WIFSIGNALED(st) && WTERMSIG(st) == SIGKILL, "status %d", st);
    kills++;
    start_service(&s, opts, NULL);
  }
  cJSON *j = wait_status(&s, id, "succeeded", 300);
  const double wall = now_s() - t0;
  const cJSON *from = cJSON_GetObjectItemCaseSensitive(j, "resumed_from");
  CHECK(kills >= 3, "only %d kills while the job ran", kills);
  CHECK(jnum(j, "runs") == kills + 1, "runs %g after %d kills", jnum(j, "runs"), kills);
  CHECK(jnum(j, "resumes") >= 1 && from && jnum(from, "time") > 0.0 && is_rfc3339(jstr(from, "at")),
        "resumes %g, resumed_from %s", jnum(j, "resumes"), from ? "given" : "missing");
  fprintf(stderr,
          "killed_job_resumes_exactly: %d kills, %g resumes (the last from t = %g s), %.2f s "
          "from the first start to the end\n",
          kills, jnum(j, "resumes"), jnum(from, "time"), wall);
  cJSON_Delete(j);
  char *got = download(&s, id, "resumed.h5");
  stop_clean(&s);
  /* the same case with `sphsoil run` */
  char cpath[300], out[300], log[300];
  snprintf(cpath, sizeof cpath, "%s/case.json", s.root);
  snprintf(out, sizeof out, "%s/run.h5", s.root);
  snprintf(log, sizeof log, "%s/run.log", s.root);
  write_file(cpath, text, strlen(text));
  const char *const args[] = {"run", cpath, "-o", out, "--threads", "1", "--quiet", NULL};
  const double r0 = now_s();
  const int st = run_program(args, log);
  CHECK(WIFEXITED(st) && WEXITSTATUS(st) == 0, "sphsoil run: status %d", st);
  fprintf(stderr, "killed_job_resumes_exactly: sphsoil run %.2f s\n", now_s() - r0);
  compare_results(out, got);
  free(got);
  free(id);
  free(text);
  remove_root(&s);
}
END_TEST

START_TEST(one_service_per_data_folder)
{
  svc s;
  make_root(&s);
  start_service(&s, NULL, NULL);
  char out[300];
  snprintf(out, sizeof out, "%s/second.txt", s.root);
  const char *const args[] = {"serve", "--port", "0", "--data", s.data, NULL};
  int st = run_program(args, out);
  char *text = file_text(out);
  CHECK(WIFEXITED(st) && WEXITSTATUS(st) == 4 && text && strstr(text, "in use"),
        "a second service on the same --data: status %d, said: %s", st, text ? text : "");
  free(text);
  struct stat sb;
  CHECK(stat(s.data, &sb) == 0 && (sb.st_mode & 077) == 0, "--data is not private: %o",
        (unsigned)(sb.st_mode & 0777));
  /* the first one is unharmed */
  http_response r = req(&s, "GET", "/health", NULL);
  CHECK(r.status == 200, "health: %d", r.status);
  http_response_free(&r);
  stop_clean(&s);

  const char *const help[] = {"serve", "--help", NULL};
  st = run_program(help, out);
  text = file_text(out);
  CHECK(WIFEXITED(st) && WEXITSTATUS(st) == 0 && text && strstr(text, "--max-particle-steps") &&
            strstr(text, "SPHSOIL_TOKEN") && strstr(text, "DELETE /jobs/ID") &&
            strstr(text, "exit codes"),
        "serve --help: status %d", st);
  free(text);
  const char *const bad[] = {"serve", "--workers", "0", NULL};
  st = run_program(bad, out);
  CHECK(WIFEXITED(st) && WEXITSTATUS(st) == 1, "serve --workers 0: status %d", st);
  remove_root(&s);
}
END_TEST

/* ---- test: many clients while jobs run ------------------------------------------------ */

#define NCLIENTS 50

typedef struct client_ctx {
  const svc *s;
  const char *ids[3]; /* two running jobs, one finished */
  const char *done_result;
  size_t done_len;
  volatile int *stop;
  long requests, failures;
  char first_failure[256];
} client_ctx;

static void client_fail(client_ctx *c, const char *path, const char *what)
{
  if (!c->failures++)
    snprintf(c->first_failure, sizeof c->first_failure, "%.100s: %.140s", path, what);
}

static void *client_main(void *arg)
{
  client_ctx *c = arg;
  http_conn *conn = NULL;
  char path[96], err[256];
  for (int k = 0; !*c->stop; k++) {
    if (!conn && !(conn = http_connect(HOST, c->s->port, 30000, err, sizeof err))) {
      client_fail(c, "connect", err);
      break;
    }
    const int what = k % 4;
    if (what < 2)
      snprintf(path, sizeof path, "/jobs/%s", c->ids[what]);
    else if (what == 2)
      snprintf(path, sizeof path, "/jobs/%s/result", c->ids[2]);
    else
      snprintf(path, sizeof path, "/jobs/%s/series", c->ids[k % 8 < 4 ? 0 : 1]);
    http_response r;
    c->requests++;
    if (http_send(conn, "GET", path, NULL, NULL, 0, HTTP_BODY_LENGTH, &r, err, sizeof err)) {
      client_fail(c, path, err);
      http_close(conn);
      conn = NULL;
      continue;
    }
    if (r.status != 200) {
      snprintf(err, sizeof err, "status %d", r.status);
      client_fail(c, path, err);
    } else if (what == 2) {
      if (r.body_len != c->done_len || memcmp(r.body, c->done_result, r.body_len))
        client_fail(c, path, "a different file");
    } else {
      cJSON *j = cJSON_ParseWithLength(r.body, r.body_len);
      if (!j)
        client_fail(c, path, "not JSON");
      else if (what < 2 && !jstr(j, "status"))
        client_fail(c, path, "no status");
      cJSON_Delete(j);
    }
    if (r.closed) {
      http_close(conn);
      conn = NULL;
    }
    http_response_free(&r);
    sleep_ms(5);
  }
  http_close(conn);
  return NULL;
}

START_TEST(concurrent_clients)
{
  svc s;
  make_root(&s);
  const char *const opts[] = {"--workers", "2", "--threads", "1", NULL};
  start_service(&s, opts, NULL);
  char *short_case = case_text(SHORT_S);
  char *done = submit(&s, short_case);
  cJSON_Delete(wait_status(&s, done, "succeeded", 60));
  char path[96];
  snprintf(path, sizeof path, "/jobs/%s/result", done);
  http_response dr = req(&s, "GET", path, NULL);
  CHECK(dr.status == 200, "result of the finished job: %d", dr.status);

  char *case1 = case_text(0.4), *case2 = case_text(0.3);
  char *j1 = submit(&s, case1), *j2 = submit(&s, case2);
  cJSON_Delete(wait_status(&s, j1, "running", 30));
  cJSON_Delete(wait_status(&s, j2, "running", 30));

  volatile int stop = 0;
  client_ctx ctx[NCLIENTS];
  pthread_t th[NCLIENTS];
  const double t0 = now_s();
  for (int i = 0; i < NCLIENTS; i++) {
    memset(&ctx[i], 0, sizeof ctx[i]);
    ctx[i].s = &s;
    ctx[i].ids[0] = j1;
    ctx[i].ids[1] = j2;
    ctx[i].ids[2] = done;
    ctx[i].done_result = dr.body;
    ctx[i].done_len = dr.body_len;
    ctx[i].stop = &stop;
    ck_assert_int_eq(pthread_create(&th[i], NULL, client_main, &ctx[i]), 0);
  }
  /* until both jobs have ended, and a little after */
  const double t_end = now_s() + 120;
  int ended = 0;
  while (!ended && now_s() < t_end) {
    cJSON *a = job_get(&s, j1), *b = job_get(&s, j2);
    ended = strcmp(jstr(a, "status"), "running") && strcmp(jstr(a, "status"), "queued") &&
            strcmp(jstr(b, "status"), "running") && strcmp(jstr(b, "status"), "queued");
    cJSON_Delete(a);
    cJSON_Delete(b);
    sleep_ms(20);
  }
  sleep_ms(200);
  stop = 1;
  long requests = 0, failures = 0;
  for (int i = 0; i < NCLIENTS; i++) {
    pthread_join(th[i], NULL);
    requests += ctx[i].requests;
    failures += ctx[i].failures;
    if (ctx[i].failures)
      fprintf(stderr, "client %d: %ld failures, first: %s\n", i, ctx[i].failures,
              ctx[i].first_failure);
  }
  const double wall = now_s() - t0;
  fprintf(stderr, "concurrent_clients: %d clients, %ld requests in %.2f s (%.0f/s), %ld failed\n",
          NCLIENTS, requests, wall, (double)requests / wall, failures);
  CHECK(ended, "the jobs did not end");
  CHECK(failures == 0, "%ld of %ld requests failed", failures, requests);
  CHECK(requests > 10 * NCLIENTS, "only %ld requests", requests);
  http_response_free(&dr);

  /* the service's results equal `sphsoil run` of the same cases */
  const char *ids[2] = {j1, j2};
  const char *texts[2] = {case1, case2};
  for (int k = 0; k < 2; k++) {
    cJSON *j = job_get(&s, ids[k]);
    CHECK(!strcmp(jstr(j, "status"), "succeeded"), "job %d: %s", k, jstr(j, "status"));
    cJSON_Delete(j);
    char name[32], cpath[300], cli_out[300];
    snprintf(name, sizeof name, "svc%d.h5", k);
    char *mine = download(&s, ids[k], name);
    snprintf(cpath, sizeof cpath, "%s/case%d.json", s.root, k);
    write_file(cpath, texts[k], strlen(texts[k]));
    snprintf(cli_out, sizeof cli_out, "%s/cli%d.h5", s.root, k);
    const char *const args[] = {"run", cpath, "-o", cli_out, "--threads", "1", "--quiet", NULL};
    int st = run_program(args, "/dev/null");
    CHECK(WIFEXITED(st) && WEXITSTATUS(st) == 0, "sphsoil run: status %d", st);
    compare_results(mine, cli_out);
    free(mine);
  }
  stop_clean(&s);
  free(short_case);
  free(case1);
  free(case2);
  free(done);
  free(j1);
  free(j2);
  remove_root(&s);
}
END_TEST

/* ---- tests: the web page, examples and pictures (web.c) -------------------------- */

static uint32_t be32(const unsigned char *p)
{
  return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}

/* A 200 image/png answer of w x h pixels: the PNG signature, IHDR first
 * (its size), IEND last. */
static void expect_png(const http_response *r, const char *what, uint32_t w, uint32_t h)
{
  CHECK(r->status == 200, "%s: %d %.400s", what, r->status, r->body);
  const char *ct = http_header_get(r, "Content-Type");
  CHECK(ct && !strcmp(ct, "image/png"), "%s: Content-Type %s", what, ct ? ct : "(none)");
  const unsigned char *b = (const unsigned char *)r->body;
  CHECK(r->body_len > 57 && !memcmp(b, "\211PNG\r\n\032\n", 8), "%s: not a PNG", what);
  CHECK(be32(b + 8) == 13 && !memcmp(b + 12, "IHDR", 4), "%s: no IHDR first", what);
  CHECK(be32(b + 16) == w && be32(b + 20) == h, "%s: %ux%u, expected %ux%u", what,
        (unsigned)be32(b + 16), (unsigned)be32(b + 20), (unsigned)w, (unsigned)h);
  CHECK(!memcmp(b + r->body_len - 8, "IEND", 4), "%s: no IEND last", what);
}

/* GET path must be 400 invalid-parameter naming param; if choice is not
 * NULL it is among the "choices".  Returns the problem. */
static cJSON *expect_bad_param(const svc *s, const char *path, const char *param,
                               const char *choice)
{
  http_response r = req(s, "GET", path, NULL);
  cJSON *j = expect_problem(&r, 400, "invalid-parameter");
  CHECK(jstr(j, "parameter") && !strcmp(jstr(j, "parameter"), param), "%s: parameter %s", path,
        jstr(j, "parameter") ? jstr(j, "parameter") : "(none)");
  CHECK(strstr(jstr(j, "detail"), param), "%s: the detail does not name %s: %s", path, param,
        jstr(j, "detail"));
  if (choice) {
    const cJSON *ch = cJSON_GetObjectItemCaseSensitive(j, "choices");
    int found = 0;
    for (const cJSON *c = ch ? ch->child : NULL; c; c = c->next)
      found |= cJSON_IsString(c) && !strcmp(c->valuestring, choice);
    CHECK(found, "%s: %s is not among the choices: %s", path, choice, r.body);
  }
  http_response_free(&r);
  return j;
}

START_TEST(web_page)
{
  svc s;
  make_root(&s);
  const char *token = "w3b-t0k3n-5c2d";
  start_service(&s, NULL, token);
  g_auth = NULL;
  /* the page and its two files need no token */
  static const struct {
    const char *path, *ctype, *marker;
  } files[] = {{"/", "text/html; charset=utf-8", "<title>sphsoil jobs</title>"},
               {"/app.js", "text/javascript; charset=utf-8", "Authorization"},
               {"/app.css", "text/css; charset=utf-8", "font"}};
  for (size_t i = 0; i < 3; i++) {
    http_response r = req(&s, "GET", files[i].path, NULL);
    CHECK(r.status == 200, "GET %s: %d", files[i].path, r.status);
    const char *ct = http_header_get(&r, "Content-Type");
    CHECK(ct && !strcmp(ct, files[i].ctype), "%s: Content-Type %s", files[i].path,
          ct ? ct : "(none)");
    CHECK(strstr(r.body, files[i].marker), "%s lacks %s", files[i].path, files[i].marker);
    CHECK(strlen(r.body) == r.body_len, "%s has a NUL inside", files[i].path);
    const char *csp = http_header_get(&r, "Content-Security-Policy");
    CHECK(csp && strstr(csp, "default-src 'none'") && strstr(csp, "script-src 'self'") &&
              strstr(csp, "connect-src 'self'") && !strstr(csp, "unsafe"),
          "%s: Content-Security-Policy %s", files[i].path, csp ? csp : "(none)");
    const char *nosniff = http_header_get(&r, "X-Content-Type-Options");
    CHECK(nosniff && !strcmp(nosniff, "nosniff"), "%s: no nosniff", files[i].path);
    http_response_free(&r);
  }
  /* the page refers to its files only, with no inline script or style */
  http_response r = req(&s, "GET", "/", NULL);
  CHECK(strstr(r.body, "<script src=\"/app.js\"") && strstr(r.body, "href=\"/app.css\""),
        "the page does not load /app.js and /app.css");
  CHECK(!strstr(r.body, "<script>") && !strstr(r.body, "<style") && !strstr(r.body, "style=") &&
            !strstr(r.body, "http://") && !strstr(r.body, "https://"),
        "the page has inline code or an external reference");
  http_response_free(&r);
  /* every API call needs the token, also those of the page */
  static const char *const api[] = {"/examples",
                                    "/examples/compression_case1",
                                    "/fields",
                                    "/jobs",
                                    "/jobs/0123456789abcdef0123456789abcdef/plot.png",
                                    "/jobs/0123456789abcdef0123456789abcdef/series.png",
                                    "/index.html",
                                    "/app.js/x"};
  for (size_t i = 0; i < sizeof api / sizeof api[0]; i++) {
    r = req(&s, "GET", api[i], NULL);
    cJSON_Delete(expect_problem(&r, 401, "unauthorized"));
    http_response_free(&r);
  }
  char auth[128];
  snprintf(auth, sizeof auth, "Authorization: Bearer %s", token);
  g_auth = auth;
  r = req(&s, "GET", "/fields", NULL);
  cJSON *j = json_of(&r);
  const cJSON *fields = cJSON_GetObjectItemCaseSensitive(j, "fields");
  int shear = 0, stress = 0;
  for (const cJSON *f = fields ? fields->child : NULL; f; f = f->next) {
    shear |= !strcmp(jstr(f, "name"), "shear_strain") && !strcmp(jstr(f, "units"), "");
    stress |= !strcmp(jstr(f, "name"), "stress_xx") && !strcmp(jstr(f, "units"), "Pa");
  }
  CHECK(r.status == 200 && shear && stress, "/fields: %d %s", r.status, r.body);
  cJSON_Delete(j);
  http_response_free(&r);
  r = req(&s, "POST", "/", "x");
  cJSON_Delete(expect_problem(&r, 405, "method-not-allowed"));
  http_response_free(&r);
  g_auth = NULL;
  stop_clean(&s);
  remove_root(&s);
}
END_TEST

/* How many cases/<name>.json the repository ships. */
static int count_shipped_cases(void)
{
  int n = 0;
  DIR *d = opendir("cases");
  struct dirent *de;
  while (d && (de = readdir(d))) {
    const size_t len = strlen(de->d_name);
    n += len > 5 && !strcmp(de->d_name + len - 5, ".json");
  }
  if (d)
    closedir(d);
  return n;
}

START_TEST(web_examples)
{
  svc s;
  make_root(&s);
  /* a folder of examples with things that must not be served */
  char dir[256], path[512];
  snprintf(dir, sizeof dir, "%s/ex", s.root);
  ck_assert_int_eq(mkdir(dir, 0755), 0);
  static const char a_text[] = "{\"schema_version\": 1, \"description\": \"first one\"}\n";
  snprintf(path, sizeof path, "%s/alpha_1.json", dir);
  write_file(path, a_text, strlen(a_text));
  snprintf(path, sizeof path, "%s/Beta-2.json", dir);
  write_file(path, "not json", 8);
  snprintf(path, sizeof path, "%s/bad name.json", dir);
  write_file(path, "{}", 2);
  snprintf(path, sizeof path, "%s/notes.txt", dir);
  write_file(path, "{}", 2);
  snprintf(path, sizeof path, "%s/secret.json", s.root); /* outside the folder */
  write_file(path, "{\"secret\": 1}", 13);
  snprintf(path, sizeof path, "%s/link.json", dir);
  ck_assert_int_eq(symlink("../secret.json", path), 0);
  snprintf(path, sizeof path, "%s/sub.json", dir);
  ck_assert_int_eq(mkdir(path, 0755), 0);

  const char *const opts[] = {"--cases", dir, NULL};
  start_service(&s, opts, NULL);
  http_response r = req(&s, "GET", "/examples", NULL);
  cJSON *j = json_of(&r);
  const cJSON *ex = cJSON_GetObjectItemCaseSensitive(j, "examples");
  CHECK(r.status == 200 && jnum(j, "count") == 2 && cJSON_GetArraySize(ex) == 2, "/examples: %d %s",
        r.status, r.body);
  const cJSON *e0 = cJSON_GetArrayItem(ex, 0), *e1 = cJSON_GetArrayItem(ex, 1);
  CHECK(!strcmp(jstr(e0, "name"), "Beta-2") && !strcmp(jstr(e1, "name"), "alpha_1"),
        "not sorted by name: %s", r.body);
  CHECK(
      cJSON_IsNull(cJSON_GetObjectItemCaseSensitive(e0, "description")) &&
          !strcmp(jstr(e1, "description"), "first one") &&
          jnum(e1, "bytes") == (double)strlen(a_text) &&
          !strcmp(jstr(cJSON_GetObjectItemCaseSensitive(e1, "links"), "self"), "/examples/alpha_1"),
      "entries: %s", r.body);
  cJSON_Delete(j);
  http_response_free(&r);

  r = req(&s, "GET", "/examples/alpha_1", NULL);
  CHECK(r.status == 200 && r.body_len == strlen(a_text) && !memcmp(r.body, a_text, r.body_len),
        "/examples/alpha_1: %d %s", r.status, r.body);
  const char *ct = http_header_get(&r, "Content-Type");
  CHECK(ct && !strcmp(ct, "application/json"), "Content-Type %s", ct ? ct : "(none)");
  http_response_free(&r);
  static const char *const missing[] = {
      "/examples/../x",
      "/examples/../secret",
      "/examples/..%2Fsecret",
      "/examples/%2e%2e",
      "/examples/alpha_1.json",
      "/examples/link",
      "/examples/sub",
      "/examples/bad%20name",
      "/examples/notes",
      "/examples/",
      "/examples/nope",
      "/examples/alpha_1/x",
      "/examples/.alpha_1",
      "/examples//etc/passwd",
      "/examples/aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa"};
  for (size_t i = 0; i < sizeof missing / sizeof missing[0]; i++) {
    r = req(&s, "GET", missing[i], NULL);
    cJSON_Delete(expect_problem(&r, 404, "example-not-found"));
    CHECK(!strstr(r.body, "secret\": 1"), "%s served the file outside", missing[i]);
    http_response_free(&r);
  }
  stop_clean(&s);

  /* without --cases: ./cases of the working directory (the repository) */
  start_service(&s, NULL, NULL);
  r = req(&s, "GET", "/examples", NULL);
  j = json_of(&r);
  const int shipped = count_shipped_cases();
  CHECK(shipped > 0 && jnum(j, "count") == shipped, "/examples lists %g of the %d shipped",
        jnum(j, "count"), shipped);
  int found = 0;
  for (const cJSON *e = cJSON_GetObjectItemCaseSensitive(j, "examples")->child; e; e = e->next)
    found |= !strcmp(jstr(e, "name"), "compression_case1") && jstr(e, "description");
  CHECK(found, "compression_case1 is not listed with its description");
  cJSON_Delete(j);
  http_response_free(&r);
  r = req(&s, "GET", "/examples/compression_case1", NULL);
  char *want = file_text("cases/compression_case1.json");
  CHECK(want && r.status == 200 && r.body_len == strlen(want) && !strcmp(r.body, want),
        "/examples/compression_case1 differs from the file");
  free(want);
  http_response_free(&r);
  stop_clean(&s);

  /* --cases must be a folder */
  char out[300];
  snprintf(out, sizeof out, "%s/usage.txt", s.root);
  const char *const args[] = {
      "serve", "--port", "0", "--data", s.data, "--cases", "/nonexistent/cases", NULL};
  int st = run_program(args, out);
  char *msg = file_text(out);
  CHECK(WIFEXITED(st) && WEXITSTATUS(st) == 1 && msg && strstr(msg, "--cases"),
        "serve --cases /nonexistent: status %d, %s", st, msg ? msg : "");
  free(msg);
  remove_root(&s);
}
END_TEST

typedef struct draw_ctx {
  const svc *s;
  const char *path;
  const char *want; /* the bytes one request got */
  size_t want_len;
  int failures;
} draw_ctx;

static void *draw_main(void *arg)
{
  draw_ctx *c = arg;
  for (int k = 0; k < 3; k++) {
    http_response r;
    char err[256];
    if (http_request(HOST, c->s->port, "GET", c->path, NULL, NULL, 0, &r, err, sizeof err)) {
      c->failures++;
      continue;
    }
    c->failures +=
        r.status != 200 || r.body_len != c->want_len || memcmp(r.body, c->want, r.body_len) != 0;
    http_response_free(&r);
  }
  return NULL;
}

START_TEST(web_pictures)
{
  svc s;
  make_root(&s);
  const char *const opts[] = {"--workers", "1", NULL};
  start_service(&s, opts, NULL);
  char *short_case = case_text(0.3), *long_case = case_text(LONG_S);
  char *done = submit(&s, short_case);
  cJSON_Delete(wait_status(&s, done, "succeeded", 60));
  char *run = submit(&s, long_case);
  cJSON_Delete(wait_status(&s, run, "running", 30));
  char *queued = submit(&s, long_case);
  char path[512];

  /* not yet: 409 with the job's state, for both pictures */
  const char *const pending[2] = {run, queued};
  const char *const pending_status[2] = {"running", "queued"};
  for (int k = 0; k < 2; k++)
    for (int pic = 0; pic < 2; pic++) {
      snprintf(path, sizeof path, "/jobs/%s/%s", pending[k], pic ? "series.png" : "plot.png");
      http_response r = req(&s, "GET", path, NULL);
      cJSON *j = expect_problem(&r, 409, "job-not-finished");
      CHECK(!strcmp(jstr(j, "job_status"), pending_status[k]), "%s: job_status %s", path,
            jstr(j, "job_status"));
      CHECK(strstr(jstr(j, "detail"), "pictures"), "%s: detail %s", path, jstr(j, "detail"));
      cJSON_Delete(j);
      http_response_free(&r);
    }
  /* a bad parameter is 400 whatever the job's state */
  snprintf(path, sizeof path, "/jobs/%s/plot.png?field=nope", run);
  cJSON_Delete(expect_bad_param(&s, path, "field", "shear_strain"));

  /* a finished job: the defaults, then every parameter */
  snprintf(path, sizeof path, "/jobs/%s/plot.png", done);
  http_response r = req(&s, "GET", path, NULL);
  expect_png(&r, path, 900, 700);
  const char *cl = http_header_get(&r, "Content-Length");
  CHECK(cl && strtoull(cl, NULL, 10) == r.body_len, "Content-Length %s", cl ? cl : "(none)");
  char *map_default = malloc(r.body_len);
  memcpy(map_default, r.body, r.body_len);
  const size_t map_default_len = r.body_len;
  http_response_free(&r);
  static const struct {
    const char *pic, *query;
    uint32_t w, h;
  } good[] = {
      {"plot.png", "field=shear_strain&magnify=30&frame=-1&width=900&height=700", 900, 700},
      {"plot.png", "field=plastic_strain&frame=0&width=640&height=480", 640, 480},
      {"plot.png", "field=material&kind=soil&magnify=0&width=200&height=4096", 200, 4096},
      {"plot.png", "field=mean_stress&magnify=2.385&kind=all", 900, 700},
      {"plot.png", "", 900, 700},
      {"series.png", "x=axial_displacement&y=volume_change", 900, 700},
      {"series.png", "x=time&y=kinetic_energy,strain_energy&width=333&height=222", 333, 222},
      {"series.png", "", 900, 700}};
  for (size_t i = 0; i < sizeof good / sizeof good[0]; i++) {
    snprintf(path, sizeof path, "/jobs/%s/%s%s%s", done, good[i].pic, good[i].query[0] ? "?" : "",
             good[i].query);
    r = req(&s, "GET", path, NULL);
    expect_png(&r, path, good[i].w, good[i].h);
    http_response_free(&r);
  }

  /* frames: the range is the result's */
  snprintf(path, sizeof path, "/jobs/%s/plot.png?frame=100000", done);
  cJSON *j = expect_bad_param(&s, path, "frame", NULL);
  const double last = jnum(j, "maximum"), first = jnum(j, "minimum");
  CHECK(last >= 1 && first == -(last + 1), "frame range %g..%g", first, last);
  cJSON_Delete(j);
  const long edge_ok[2] = {(long)last, (long)first},
             edge_bad[2] = {(long)last + 1, (long)first - 1};
  for (int k = 0; k < 2; k++) {
    snprintf(path, sizeof path, "/jobs/%s/plot.png?frame=%ld&width=300&height=300", done,
             edge_ok[k]);
    r = req(&s, "GET", path, NULL);
    expect_png(&r, path, 300, 300);
    http_response_free(&r);
    snprintf(path, sizeof path, "/jobs/%s/plot.png?frame=%ld", done, edge_bad[k]);
    cJSON_Delete(expect_bad_param(&s, path, "frame", NULL));
  }

  /* every other parameter is checked; the problem names it and its choices */
  static const struct {
    const char *pic, *query, *param, *choice;
  } bad[] = {{"plot.png", "field=nope", "field", "density"},
             {"plot.png", "field=", "field", "shear_strain"},
             {"plot.png", "field", "field", "shear_strain"},
             {"plot.png", "field=Shear_Strain", "field", "shear_strain"},
             {"plot.png", "frame=abc", "frame", NULL},
             {"plot.png", "frame=1.5", "frame", NULL},
             {"plot.png", "frame=", "frame", NULL},
             {"plot.png", "magnify=-1", "magnify", NULL},
             {"plot.png", "magnify=nan", "magnify", NULL},
             {"plot.png", "magnify=inf", "magnify", NULL},
             {"plot.png", "magnify=1e9", "magnify", NULL},
             {"plot.png", "magnify=3x", "magnify", NULL},
             {"plot.png", "width=199", "width", NULL},
             {"plot.png", "width=4097", "width", NULL},
             {"plot.png", "height=abc", "height", NULL},
             {"plot.png", "height=-700", "height", NULL},
             {"plot.png", "kind=fixed", "kind", "soil"},
             {"plot.png", "colour=red", "colour", "field"},
             {"plot.png", "x=time", "x", "magnify"},
             {"plot.png", "field=shear_strain&field=density", "field", NULL},
             {"series.png", "x=nope", "x", "axial_displacement"},
             {"series.png", "x=axial_displacement&y=volume_changes", "y", "volume_change"},
             {"series.png", "y=time,nope", "y", "kinetic_energy"},
             {"series.png", "y=time,,kinetic_energy", "y", NULL},
             {"series.png", "y=", "y", NULL},
             {"series.png", "field=shear_strain", "field", "x"},
             {"series.png", "width=10", "width", NULL},
             {"series.png", "x=time&x=step", "x", NULL}};
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    snprintf(path, sizeof path, "/jobs/%s/%s?%s", done, bad[i].pic, bad[i].query);
    cJSON_Delete(expect_bad_param(&s, path, bad[i].param, bad[i].choice));
  }

  /* the renderer is thread-safe: pictures drawn at once are the same bytes */
  snprintf(path, sizeof path, "/jobs/%s/plot.png", done);
  draw_ctx ctx[4];
  pthread_t th[4];
  for (int i = 0; i < 4; i++) {
    ctx[i] = (draw_ctx){&s, path, map_default, map_default_len, 0};
    ck_assert_int_eq(pthread_create(&th[i], NULL, draw_main, &ctx[i]), 0);
  }
  int failures = 0;
  for (int i = 0; i < 4; i++) {
    pthread_join(th[i], NULL);
    failures += ctx[i].failures;
  }
  CHECK(failures == 0, "%d of 12 pictures drawn at once differ or failed", failures);

  /* unknown jobs; a job cancelled before it ran has nothing to draw; a
   * cancelled running job draws its partial result */
  static const char *const nojob[] = {"/jobs/0123456789abcdef0123456789abcdef/plot.png",
                                      "/jobs/xyz/series.png",
                                      "/jobs/0123456789ABCDEF0123456789ABCDEF/plot.png?frame=0"};
  for (size_t i = 0; i < 3; i++) {
    r = req(&s, "GET", nojob[i], NULL);
    cJSON_Delete(expect_problem(&r, 404, "job-not-found"));
    http_response_free(&r);
  }
  snprintf(path, sizeof path, "/jobs/%s", queued);
  r = req(&s, "DELETE", path, NULL);
  CHECK(r.status == 200, "cancel the queued job: %d", r.status);
  http_response_free(&r);
  snprintf(path, sizeof path, "/jobs/%s/plot.png", queued);
  r = req(&s, "GET", path, NULL);
  cJSON_Delete(expect_problem(&r, 404, "no-result"));
  http_response_free(&r);
  snprintf(path, sizeof path, "/jobs/%s", run);
  r = req(&s, "DELETE", path, NULL);
  CHECK(r.status == 200, "cancel the running job: %d %s", r.status, r.body);
  http_response_free(&r);
  snprintf(path, sizeof path, "/jobs/%s/plot.png?frame=-1&width=400&height=300", run);
  r = req(&s, "GET", path, NULL);
  expect_png(&r, path, 400, 300);
  http_response_free(&r);

  /* a deleted job is gone */
  snprintf(path, sizeof path, "/jobs/%s", done);
  r = req(&s, "DELETE", path, NULL);
  CHECK(r.status == 204, "delete: %d", r.status);
  http_response_free(&r);
  snprintf(path, sizeof path, "/jobs/%s/series.png", done);
  r = req(&s, "GET", path, NULL);
  cJSON_Delete(expect_problem(&r, 404, "job-not-found"));
  http_response_free(&r);

  stop_clean(&s);
  free(map_default);
  free(short_case);
  free(long_case);
  free(done);
  free(run);
  free(queued);
  remove_root(&s);
}
END_TEST

static Suite *service_suite(void)
{
  Suite *s = suite_create("service");
  TCase *tc = tcase_create("http");
  tcase_set_timeout(tc, 120);
  tcase_add_test(tc, submit_poll_download);
  tcase_add_test(tc, search_job_reports_factor_of_safety);
  tcase_add_test(tc, error_body_too_large);
  tcase_add_test(tc, error_too_many_particles);
  tcase_add_test(tc, error_too_much_work);
  tcase_add_test(tc, error_queue_full);
  tcase_add_test(tc, error_not_found);
  tcase_add_test(tc, error_method_not_allowed);
  tcase_add_test(tc, error_malformed_json);
  tcase_add_test(tc, error_invalid_case);
  tcase_add_test(tc, error_file_references);
  tcase_add_test(tc, error_unauthorized);
  tcase_add_test(tc, cancel_running_job);
  tcase_add_test(tc, unstable_job_fails);
  tcase_add_test(tc, sigterm_requeues);
  tcase_add_test(tc, sigkill_restart);
  tcase_add_test(tc, killed_job_resumes_exactly);
  tcase_add_test(tc, one_service_per_data_folder);
  tcase_add_test(tc, concurrent_clients);
  suite_add_tcase(s, tc);
  TCase *web = tcase_create("web");
  tcase_set_timeout(web, 120);
  tcase_add_test(web, web_page);
  tcase_add_test(web, web_examples);
  tcase_add_test(web, web_pictures);
  suite_add_tcase(s, web);
  return s;
}

int main(void)
{
  signal(SIGPIPE, SIG_IGN);
  return tu_run_suite(service_suite()) ? EXIT_FAILURE : EXIT_SUCCESS;
}
