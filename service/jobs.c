/*
 * jobs.c -- the job store of `sphsoil serve`: persistence, queue, workers.
 *
 * On disk (DATA = --data):
 *   DATA/lock              fcntl lock: one service per folder
 *   DATA/jobs/<id>/        one folder per job, <id> = 32 lowercase hex
 *       case.json          the case exactly as submitted
 *       job.json           status and time stamps, replaced atomically
 *                          (write job.json.tmp, fsync, rename, fsync folder)
 *       result.h5 (.xmf)   the library's result file and XDMF sidecar
 *       series.json        the series as JSON columns, made from result.h5
 *                          once the job has ended
 *   DATA/tmp/              jobs being created or deleted; emptied at start
 * A job is created in DATA/tmp/<id> (case.json and job.json fsync'd) and
 * renamed into DATA/jobs, so a crash leaves either a whole job or none.
 * At start every job is loaded; those that were queued or running are
 * queued again (their partial results removed) and run from the start,
 * in submission order (job.json keeps a sequence number).
 *
 * Threads: the HTTP threads and --workers worker threads share one mutex
 * (J->mu) that guards every job's state; nothing slow happens under it
 * (disk writes take the job's own file_mu instead).  A worker runs one job
 * with the library: it advances in chunks of steps sized to ~0.2 s of wall
 * time and, between chunks, copies the series into a snapshot that the
 * HTTP threads serve as the partial series.  Progress is read live with
 * sphsoil_sim_progress and cancellation is sphsoil_sim_request_stop, both
 * safe from another thread.  Jobs are reference counted: the store holds
 * one reference, a worker or a request that uses a job outside the lock
 * another.
 */
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "sphsoil.h"
#include "svc.h"

typedef enum job_status {
  ST_QUEUED = 0,
  ST_RUNNING,
  ST_SUCCEEDED,
  ST_FAILED,
  ST_CANCELLED,
  ST_COUNT
} job_status;

static const char *const status_names[ST_COUNT] = {"queued", "running", "succeeded", "failed",
                                                   "cancelled"};

typedef struct job {
  char id[33];
  unsigned long long seq; /* submission order */
  char name[64];
  job_status status;
  char submitted[32], started[32], finished[32]; /* RFC 3339, "" if not yet */
  char *error;                                   /* message of a failed job */
  char *stop_reason;                             /* the library's stop reason */
  size_t particles;
  double estimated_steps, end_time;
  double progress, sim_time; /* last known: final, or 0 while queued */
  long step;
  int runs;            /* times a worker started it */
  int resumes;         /* times it continued from a checkpoint */
  double resumed_t;    /* simulated time of the last of them, s */
  long resumed_step;   /* its step */
  char resumed_at[32]; /* RFC 3339 */
  int cancel_requested;
  int creating; /* files not yet on disk: invisible */
  int deleted;  /* folder removed: never write it again */
  int refs;
  double started_mono;
  sphsoil_sim *sim;           /* while running */
  sphsoil_fos *search;        /* while a factor-of-safety search runs (case with a
                                  strength_reduction stage) */
  double fos, fos_lo, fos_hi; /* its factor and bracket; NaN: none */
  int trials;                 /* its trials */
  svc_series snap;            /* partial series while running */
  char *snap_json;            /* snap formatted, made by the first request that wants it */
  size_t snap_json_len;
  unsigned long snap_gen;  /* counts snapshots */
  pthread_mutex_t file_mu; /* serialises writes into the job's folder */
} job;

struct jobs {
  const svc_config *cfg;
  char *jobs_dir, *tmp_dir;
  int lock_fd;
  pthread_mutex_t mu;
  pthread_cond_t work_cv; /* a job was queued, or stopping */
  pthread_cond_t done_cv; /* a running job ended */
  job **v;                /* by seq, ascending */
  job **byid;             /* by id, for bsearch */
  size_t n, cap;
  unsigned long long next_seq;
  int stopping;
  pthread_t *threads;
  int nthreads;
  size_t loaded, requeued;
};

#define SERIES_FILE "series.json"
#define RESULT_FILE "result.h5"
#define XDMF_FILE "result.xmf"
#define CKPT_FILE "result.ckpt" /* sphsoil_checkpoint_default_path of RESULT_FILE */
#define CASE_FILE "case.json"
#define JOB_FILE "job.json"
/* case.json is read back with this limit (it was accepted under --max-body,
 * which may have been larger then). */
#define CASE_READ_MAX ((size_t)1 << 30)

/* ---- jobs and the store --------------------------------------------------- */

static job *job_new(void)
{
  job *jb = calloc(1, sizeof *jb);
  if (!jb)
    return NULL;
  if (pthread_mutex_init(&jb->file_mu, NULL)) {
    free(jb);
    return NULL;
  }
  jb->refs = 1;
  jb->fos = jb->fos_lo = jb->fos_hi = NAN;
  return jb;
}

static void job_free(job *jb)
{
  if (!jb)
    return;
  free(jb->error);
  free(jb->stop_reason);
  svc_series_free(&jb->snap);
  free(jb->snap_json);
  pthread_mutex_destroy(&jb->file_mu);
  free(jb);
}

/* J->mu held. */
static void job_unref(job *jb)
{
  if (jb && --jb->refs == 0)
    job_free(jb);
}

static void set_str(char **dst, const char *src)
{
  free(*dst);
  *dst = src && src[0] ? strdup(src) : NULL;
}

static int cmp_id(const void *key, const void *elem)
{
  return strcmp((const char *)key, (*(job *const *)elem)->id);
}

/* J->mu held.  Any job with this id, also one being created. */
static job *find_any_locked(const jobs *J, const char *id)
{
  if (!J->n)
    return NULL; /* J->byid may be NULL */
  job **p = bsearch(id, J->byid, J->n, sizeof *J->byid, cmp_id);
  return p ? *p : NULL;
}

/* J->mu held.  Creating jobs are invisible. */
static job *find_locked(jobs *J, const char *id)
{
  job *jb = svc_id_valid(id) ? find_any_locked(J, id) : NULL;
  return jb && !jb->creating ? jb : NULL;
}

static int store_reserve(jobs *J)
{
  if (J->n < J->cap)
    return 0;
  size_t cap = J->cap ? 2 * J->cap : 64;
  job **v = realloc(J->v, cap * sizeof *v);
  if (!v)
    return -1;
  J->v = v;
  job **b = realloc(J->byid, cap * sizeof *b);
  if (!b)
    return -1;
  J->byid = b;
  J->cap = cap;
  return 0;
}

/* J->mu held; jb->seq is the largest so far (or the store is re-sorted
 * afterwards by the loader). */
static int store_insert(jobs *J, job *jb)
{
  if (store_reserve(J))
    return -1;
  J->v[J->n] = jb;
  size_t lo = 0, hi = J->n;
  while (lo < hi) {
    size_t mid = (lo + hi) / 2;
    if (strcmp(J->byid[mid]->id, jb->id) < 0)
      lo = mid + 1;
    else
      hi = mid;
  }
  memmove(J->byid + lo + 1, J->byid + lo, (J->n - lo) * sizeof *J->byid);
  J->byid[lo] = jb;
  J->n++;
  return 0;
}

/* J->mu held. */
static void store_remove(jobs *J, job *jb)
{
  for (size_t i = 0; i < J->n; i++)
    if (J->v[i] == jb) {
      memmove(J->v + i, J->v + i + 1, (J->n - i - 1) * sizeof *J->v);
      break;
    }
  for (size_t i = 0; i < J->n; i++)
    if (J->byid[i] == jb) {
      memmove(J->byid + i, J->byid + i + 1, (J->n - i - 1) * sizeof *J->byid);
      break;
    }
  J->n--;
}

static char *job_path(const jobs *J, const job *jb, const char *file)
{
  return file ? svc_strfmt("%s/%s/%s", J->jobs_dir, jb->id, file)
              : svc_strfmt("%s/%s", J->jobs_dir, jb->id);
}

static void remove_results(const jobs *J, const job *jb)
{
  static const char *const files[] = {RESULT_FILE, XDMF_FILE,        SERIES_FILE,
                                      CKPT_FILE,   CKPT_FILE ".tmp", RESULT_FILE ".resume.tmp"};
  for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
    char *p = job_path(J, jb, files[i]);
    if (p)
      unlink(p);
    free(p);
  }
}

/* 1 when the job's folder holds a checkpoint to resume from. */
static int has_checkpoint(const jobs *J, const job *jb)
{
  char *p = job_path(J, jb, CKPT_FILE);
  const int yes = p && access(p, F_OK) == 0;
  free(p);
  return yes;
}

/* ---- JSON of a job ---------------------------------------------------------- */

static void add_time(cJSON *o, const char *key, const char *stamp)
{
  if (stamp[0])
    cJSON_AddStringToObject(o, key, stamp);
  else
    cJSON_AddNullToObject(o, key);
}

static void add_opt_str(cJSON *o, const char *key, const char *s)
{
  if (s)
    cJSON_AddStringToObject(o, key, s);
  else
    cJSON_AddNullToObject(o, key);
}

/* J->mu held.  for_disk: the job.json record (with seq, without live
 * values and links); else the description the API returns. */
static cJSON *job_json(const jobs *J, const job *jb, int for_disk)
{
  cJSON *o = cJSON_CreateObject();
  if (!o)
    return NULL;
  double progress = jb->progress, t = jb->sim_time, wall = -1;
  long step = jb->step;
  if (!for_disk && jb->status == ST_RUNNING && jb->sim) {
    sphsoil_progress pr;
    if (sphsoil_sim_progress(jb->sim, &pr) == SPHSOIL_OK) {
      progress = pr.fraction;
      t = pr.time;
      step = pr.step;
      wall = pr.wall_seconds;
    }
  }
  if (for_disk) {
    cJSON_AddStringToObject(o, "format", "sphsoil-job");
    cJSON_AddNumberToObject(o, "format_version", 1);
  }
  cJSON_AddStringToObject(o, "id", jb->id);
  if (for_disk)
    cJSON_AddNumberToObject(o, "seq", (double)jb->seq);
  cJSON_AddStringToObject(o, "name", jb->name);
  cJSON_AddStringToObject(o, "status", status_names[jb->status]);
  cJSON_AddNumberToObject(o, "progress", progress);
  cJSON_AddNumberToObject(o, "time", t);
  cJSON_AddNumberToObject(o, "end_time", jb->end_time);
  cJSON_AddNumberToObject(o, "step", (double)step);
  cJSON_AddNumberToObject(o, "estimated_steps", jb->estimated_steps);
  cJSON_AddNumberToObject(o, "particles", (double)jb->particles);
  add_time(o, "submitted", jb->submitted);
  add_time(o, "started", jb->started);
  add_time(o, "finished", jb->finished);
  add_opt_str(o, "error", jb->error);
  add_opt_str(o, "stop_reason", jb->stop_reason);
  if (isfinite(jb->fos)) {
    /* a search job (docs/service.md): the factor of safety and its bracket */
    cJSON_AddNumberToObject(o, "factor_of_safety", jb->fos);
    cJSON *br = cJSON_AddArrayToObject(o, "factor_of_safety_bracket");
    if (br) {
      cJSON_AddItemToArray(br, cJSON_CreateNumber(jb->fos_lo));
      cJSON_AddItemToArray(br, cJSON_CreateNumber(jb->fos_hi));
    }
    cJSON_AddNumberToObject(o, "trials", jb->trials);
  }
  cJSON_AddNumberToObject(o, "runs", jb->runs);
  cJSON_AddNumberToObject(o, "resumes", jb->resumes);
  if (jb->resumes > 0) {
    cJSON *r = cJSON_AddObjectToObject(o, "resumed_from");
    if (r) {
      cJSON_AddNumberToObject(r, "time", jb->resumed_t);
      cJSON_AddNumberToObject(r, "step", (double)jb->resumed_step);
      add_time(r, "at", jb->resumed_at);
    }
  }
  if (for_disk)
    return o;
  if (wall >= 0)
    cJSON_AddNumberToObject(o, "wall_seconds", wall);
  if (jb->status == ST_RUNNING)
    cJSON_AddBoolToObject(o, "cancel_requested", jb->cancel_requested);
  if (jb->status == ST_QUEUED) {
    int pos = 1;
    for (size_t i = 0; i < J->n && J->v[i] != jb; i++)
      pos += J->v[i]->status == ST_QUEUED && !J->v[i]->creating;
    cJSON_AddNumberToObject(o, "queue_position", pos);
  }
  cJSON *links = cJSON_AddObjectToObject(o, "links");
  if (links) {
    char buf[96];
    snprintf(buf, sizeof buf, "/jobs/%s", jb->id);
    cJSON_AddStringToObject(links, "self", buf);
    snprintf(buf, sizeof buf, "/jobs/%s/case", jb->id);
    cJSON_AddStringToObject(links, "case", buf);
    snprintf(buf, sizeof buf, "/jobs/%s/result", jb->id);
    cJSON_AddStringToObject(links, "result", buf);
    snprintf(buf, sizeof buf, "/jobs/%s/series", jb->id);
    cJSON_AddStringToObject(links, "series", buf);
  }
  return o;
}

static int write_record(const char *dir, const cJSON *rec)
{
  char *text = cJSON_Print(rec);
  if (!text) {
    errno = ENOMEM;
    return -1;
  }
  size_t n = strlen(text);
  text[n] = '\n'; /* replaces the NUL: the length is passed */
  int rc = svc_write_atomic(dir, JOB_FILE, text, n + 1);
  int e = errno;
  free(text);
  errno = e;
  return rc;
}

/* Write the job's current state to its job.json.  The caller holds a
 * reference.  0 or -1 (logged). */
static int job_persist(jobs *J, job *jb)
{
  pthread_mutex_lock(&jb->file_mu);
  pthread_mutex_lock(&J->mu);
  cJSON *rec = jb->deleted ? NULL : job_json(J, jb, 1);
  const int deleted = jb->deleted;
  pthread_mutex_unlock(&J->mu);
  int rc = 0;
  if (!deleted) {
    char *dir = job_path(J, jb, NULL);
    rc = rec && dir ? write_record(dir, rec) : -1;
    if (rc)
      svc_log("job %s: cannot write %s: %s", jb->id, JOB_FILE,
              rec && dir ? strerror(errno) : "out of memory");
    free(dir);
  }
  cJSON_Delete(rec);
  pthread_mutex_unlock(&jb->file_mu);
  return rc;
}

/* ---- loading ------------------------------------------------------------------ */

static const char *get_str(const cJSON *o, const char *key)
{
  const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
  return cJSON_IsString(v) ? v->valuestring : NULL;
}

static double get_num(const cJSON *o, const char *key, double def)
{
  const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
  return cJSON_IsNumber(v) ? v->valuedouble : def;
}

static void copy_stamp(char *dst, size_t n, const char *s)
{
  snprintf(dst, n, "%s", s ? s : "");
}

static job *load_job(const jobs *J, const char *id, char *why, size_t whylen)
{
  char *path = svc_strfmt("%s/%s/%s", J->jobs_dir, id, JOB_FILE);
  size_t len = 0;
  char *text = path ? svc_read_file(path, 1 << 20, &len) : NULL;
  free(path);
  if (!text) {
    snprintf(why, whylen, "%s: %s", JOB_FILE, strerror(errno));
    return NULL;
  }
  cJSON *o = cJSON_ParseWithLength(text, len);
  free(text);
  const char *sid = o ? get_str(o, "id") : NULL;
  const char *status = o ? get_str(o, "status") : NULL;
  int st = -1;
  for (int i = 0; status && i < ST_COUNT; i++)
    if (!strcmp(status, status_names[i]))
      st = i;
  if (!o || !sid || strcmp(sid, id) || st < 0 || get_num(o, "seq", -1) < 0) {
    snprintf(why, whylen, "%s is not a job record of this folder", JOB_FILE);
    cJSON_Delete(o);
    return NULL;
  }
  job *jb = job_new();
  if (!jb) {
    snprintf(why, whylen, "out of memory");
    cJSON_Delete(o);
    return NULL;
  }
  memcpy(jb->id, id, 32); /* id is valid: 32 characters */
  jb->id[32] = '\0';
  jb->seq = (unsigned long long)get_num(o, "seq", 0);
  snprintf(jb->name, sizeof jb->name, "%s", get_str(o, "name") ? get_str(o, "name") : "");
  jb->status = (job_status)st;
  copy_stamp(jb->submitted, sizeof jb->submitted, get_str(o, "submitted"));
  copy_stamp(jb->started, sizeof jb->started, get_str(o, "started"));
  copy_stamp(jb->finished, sizeof jb->finished, get_str(o, "finished"));
  set_str(&jb->error, get_str(o, "error"));
  set_str(&jb->stop_reason, get_str(o, "stop_reason"));
  jb->particles = (size_t)get_num(o, "particles", 0);
  jb->estimated_steps = get_num(o, "estimated_steps", 0);
  jb->end_time = get_num(o, "end_time", 0);
  jb->progress = get_num(o, "progress", 0);
  jb->sim_time = get_num(o, "time", 0);
  jb->step = (long)get_num(o, "step", 0);
  jb->runs = (int)get_num(o, "runs", 0);
  jb->fos = get_num(o, "factor_of_safety", NAN);
  {
    const cJSON *br = cJSON_GetObjectItemCaseSensitive(o, "factor_of_safety_bracket");
    const cJSON *b0 = cJSON_GetArrayItem(br, 0), *b1 = cJSON_GetArrayItem(br, 1);
    jb->fos_lo = cJSON_IsNumber(b0) ? b0->valuedouble : NAN;
    jb->fos_hi = cJSON_IsNumber(b1) ? b1->valuedouble : NAN;
  }
  jb->trials = (int)get_num(o, "trials", 0);
  jb->resumes = (int)get_num(o, "resumes", 0);
  {
    const cJSON *r = cJSON_GetObjectItemCaseSensitive(o, "resumed_from");
    jb->resumed_t = get_num(r, "time", 0);
    jb->resumed_step = (long)get_num(r, "step", 0);
    copy_stamp(jb->resumed_at, sizeof jb->resumed_at, get_str(r, "at"));
  }
  cJSON_Delete(o);
  return jb;
}

static int cmp_seq(const void *a, const void *b)
{
  const job *x = *(job *const *)a, *y = *(job *const *)b;
  return x->seq < y->seq ? -1 : x->seq > y->seq;
}

static int cmp_byid(const void *a, const void *b)
{
  return strcmp((*(job *const *)a)->id, (*(job *const *)b)->id);
}

/* mkdir -p; the last component gets mode (the parents 0755). */
static int mkdir_p(const char *path, mode_t mode)
{
  char *p = strdup(path);
  if (!p)
    return -1;
  for (char *s = p + 1; *s; s++) {
    if (*s != '/')
      continue;
    *s = '\0';
    if (mkdir(p, 0755) && errno != EEXIST) {
      free(p);
      return -1;
    }
    *s = '/';
  }
  int rc = mkdir(p, mode) && errno != EEXIST ? -1 : 0;
  free(p);
  return rc;
}

static int take_lock(jobs *J, char *err, size_t errlen)
{
  char *path = svc_strfmt("%s/lock", J->cfg->data_dir);
  if (!path)
    return -1;
  J->lock_fd = open(path, O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (J->lock_fd < 0) {
    snprintf(err, errlen, "%s: %s", path, strerror(errno));
    free(path);
    return -1;
  }
  struct flock fl;
  memset(&fl, 0, sizeof fl);
  fl.l_type = F_WRLCK;
  fl.l_whence = SEEK_SET;
  if (fcntl(J->lock_fd, F_SETLK, &fl)) {
    snprintf(err, errlen, "%s is in use by another sphsoil serve (%s)", J->cfg->data_dir, path);
    free(path);
    return -1;
  }
  char pid[32];
  int n = snprintf(pid, sizeof pid, "%ld\n", (long)getpid());
  if (ftruncate(J->lock_fd, 0) == 0 && write(J->lock_fd, pid, (size_t)n) < 0)
    (void)0; /* the pid is for people; the lock is what matters */
  free(path);
  return 0;
}

static int load_all(jobs *J, char *err, size_t errlen)
{
  DIR *d = opendir(J->jobs_dir);
  if (!d) {
    snprintf(err, errlen, "%s: %s", J->jobs_dir, strerror(errno));
    return -1;
  }
  struct dirent *de;
  while ((de = readdir(d))) {
    if (de->d_name[0] == '.')
      continue;
    if (!svc_id_valid(de->d_name)) {
      svc_log("ignoring %s/%s: not a job folder", J->jobs_dir, de->d_name);
      continue;
    }
    char why[256];
    job *jb = load_job(J, de->d_name, why, sizeof why);
    if (!jb) {
      svc_log("ignoring job %s: %s", de->d_name, why);
      continue;
    }
    if (store_reserve(J)) {
      job_free(jb);
      closedir(d);
      snprintf(err, errlen, "out of memory loading jobs");
      return -1;
    }
    J->v[J->n] = jb;
    J->byid[J->n] = jb;
    J->n++;
  }
  closedir(d);
  if (J->n) {
    qsort(J->v, J->n, sizeof *J->v, cmp_seq);
    qsort(J->byid, J->n, sizeof *J->byid, cmp_byid);
  }
  J->next_seq = J->n ? J->v[J->n - 1]->seq + 1 : 1;
  J->loaded = J->n;
  for (size_t i = 0; i < J->n; i++) {
    job *jb = J->v[i];
    if (jb->status != ST_QUEUED && jb->status != ST_RUNNING)
      continue;
    /* queued again: it resumes from its checkpoint when it has one
     * (start_sim), else what a stopped or crashed run left is not a
     * result and it runs from the start */
    const int was_running = jb->status == ST_RUNNING;
    jb->status = ST_QUEUED;
    jb->started[0] = '\0';
    jb->progress = jb->sim_time = 0;
    jb->step = 0;
    set_str(&jb->stop_reason, NULL);
    set_str(&jb->error, NULL);
    if (!has_checkpoint(J, jb))
      remove_results(J, jb);
    if (was_running)
      job_persist(J, jb);
    J->requeued++;
  }
  return 0;
}

int jobs_open(jobs **out, const svc_config *cfg, char *err, size_t errlen)
{
  *out = NULL;
  jobs *J = calloc(1, sizeof *J);
  if (!J) {
    snprintf(err, errlen, "out of memory");
    return -1;
  }
  J->cfg = cfg;
  J->lock_fd = -1;
  pthread_condattr_t ca;
  pthread_condattr_init(&ca);
  pthread_condattr_setclock(&ca, CLOCK_MONOTONIC);
  pthread_mutex_init(&J->mu, NULL);
  pthread_cond_init(&J->work_cv, &ca);
  pthread_cond_init(&J->done_cv, &ca);
  pthread_condattr_destroy(&ca);
  J->jobs_dir = svc_strfmt("%s/jobs", cfg->data_dir);
  J->tmp_dir = svc_strfmt("%s/tmp", cfg->data_dir);
  if (!J->jobs_dir || !J->tmp_dir) {
    snprintf(err, errlen, "out of memory");
    jobs_close(J);
    return -1;
  }
  /* Private: whoever can list DATA/jobs can read every job without the
   * token (the ids are the only secret). */
  if (mkdir_p(cfg->data_dir, 0700) || mkdir_p(J->jobs_dir, 0755)) {
    snprintf(err, errlen, "cannot create %s: %s", J->jobs_dir, strerror(errno));
    jobs_close(J);
    return -1;
  }
  if (take_lock(J, err, errlen)) {
    jobs_close(J);
    return -1;
  }
  /* half-created and half-deleted jobs of an earlier run */
  if (svc_remove_tree(J->tmp_dir) || mkdir_p(J->tmp_dir, 0755)) {
    snprintf(err, errlen, "cannot reset %s: %s", J->tmp_dir, strerror(errno));
    jobs_close(J);
    return -1;
  }
  if (load_all(J, err, errlen)) {
    jobs_close(J);
    return -1;
  }
  *out = J;
  return 0;
}

void jobs_counts(const jobs *J, size_t *loaded, size_t *requeued)
{
  *loaded = J->loaded;
  *requeued = J->requeued;
}

/* ---- running a job -------------------------------------------------------------- */

/* The case of a job, parsed and checked against the policy again: the
 * service may have been restarted with other options. */
static sphsoil_case *load_case(jobs *J, job *jb, char *err, size_t errlen)
{
  char *path = job_path(J, jb, CASE_FILE);
  size_t len = 0;
  char *text = path ? svc_read_file(path, CASE_READ_MAX, &len) : NULL;
  free(path);
  if (!text) {
    snprintf(err, errlen, "cannot read %s: %s", CASE_FILE, strerror(errno));
    return NULL;
  }
  cJSON *doc = cJSON_ParseWithLength(text, len);
  cJSON *errors = cJSON_CreateArray();
  int nbad = doc && errors ? svc_case_file_policy(doc, J->cfg->allow_files, errors) : 0;
  if (nbad > 0) {
    const cJSON *e0 = cJSON_GetArrayItem(errors, 0);
    snprintf(err, errlen, "%s: %s", get_str(e0, "path"), get_str(e0, "message"));
  }
  cJSON_Delete(doc);
  cJSON_Delete(errors);
  sphsoil_case *c = NULL;
  if (nbad == 0) {
    sphsoil_status st = sphsoil_case_from_json(text, len, J->cfg->allow_files, &c);
    if (st != SPHSOIL_OK) {
      snprintf(err, errlen, "the case is not valid: %s",
               c ? sphsoil_case_errmsg(c) : sphsoil_status_string(st));
      sphsoil_case_destroy(c);
      c = NULL;
    }
  }
  free(text);
  return c;
}

/* Copy the series of a running sim into the job's snapshot. */
static void take_snapshot(jobs *J, job *jb, const sphsoil_sim *sim)
{
  svc_series s;
  if (svc_series_from_sim(sim, &s))
    return; /* out of memory: keep the older snapshot */
  pthread_mutex_lock(&J->mu);
  svc_series_free(&jb->snap);
  jb->snap = s;
  free(jb->snap_json);
  jb->snap_json = NULL;
  jb->snap_gen++;
  pthread_mutex_unlock(&J->mu);
}

/* series.json from result.h5; jb->file_mu held.  0 or -1 with err. */
static int write_series_file(jobs *J, const job *jb, char *err, size_t errlen)
{
  char *h5 = job_path(J, jb, RESULT_FILE), *dir = job_path(J, jb, NULL);
  svc_series s;
  int rc = -1;
  if (!h5 || !dir) {
    snprintf(err, errlen, "out of memory");
  } else if (svc_series_from_result(h5, &s, err, errlen) == 0) {
    size_t len = 0;
    char *text = svc_series_to_json(&s, &len);
    if (!text)
      snprintf(err, errlen, "out of memory");
    else if (svc_write_atomic(dir, SERIES_FILE, text, len))
      snprintf(err, errlen, "cannot write %s: %s", SERIES_FILE, strerror(errno));
    else
      rc = 0;
    free(text);
    svc_series_free(&s);
  }
  free(h5);
  free(dir);
  return rc;
}

/* What a run ended with, for the job's record. */
typedef struct run_outcome {
  job_status final;
  char err[2048];
  char stop_reason[512];
  sphsoil_progress pr;
  int have_result; /* result.h5 was created */
} run_outcome;

/* The job's sim, writing result: NULL with out->err set when it cannot be
 * made (out->have_result says whether a file was left). */
/* Continue the job from its checkpoint into its result file: the sim, or
 * NULL (logged) when there is none or it cannot be used. */
static sphsoil_sim *resume_sim(jobs *J, job *jb, const sphsoil_case *c, const char *result)
{
  char *ckpt = job_path(J, jb, CKPT_FILE);
  char err[1024];
  sphsoil_sim *sim = NULL;
  if (!ckpt || access(ckpt, F_OK) != 0) {
    free(ckpt);
    return NULL;
  }
  if (sphsoil_sim_create_from_checkpoint(ckpt, c, &sim, err, sizeof err) != SPHSOIL_OK) {
    svc_log("job %s: cannot resume, runs from the start: %s", jb->id, err);
  } else if (sphsoil_sim_set_threads(sim, J->cfg->threads) != SPHSOIL_OK ||
             sphsoil_sim_resume_output(sim, result, result) != SPHSOIL_OK) {
    svc_log("job %s: cannot resume, runs from the start: %s", jb->id, sphsoil_sim_errmsg(sim));
    sphsoil_sim_destroy(sim);
    sim = NULL;
  } else {
    double t = 0;
    long step = 0;
    sphsoil_sim_resumed_from(sim, &t, &step);
    pthread_mutex_lock(&J->mu);
    jb->resumes++;
    jb->resumed_t = t;
    jb->resumed_step = step;
    svc_format_time(svc_wall_now(), jb->resumed_at, sizeof jb->resumed_at);
    pthread_mutex_unlock(&J->mu);
    svc_log("job %s resumed from its checkpoint at t = %.6g s (step %ld)", jb->id, t, step);
    job_persist(J, jb);
  }
  free(ckpt);
  return sim;
}

static sphsoil_sim *start_sim(jobs *J, job *jb, const char *result, run_outcome *out)
{
  sphsoil_case *c = result ? load_case(J, jb, out->err, sizeof out->err) : NULL;
  sphsoil_sim *sim = NULL;
  int resumed = 0;
  if (c) {
    sim = resume_sim(J, jb, c, result);
    resumed = sim != NULL;
    if (!sim && sphsoil_sim_create(c, &sim, out->err, sizeof out->err) != SPHSOIL_OK)
      sim = NULL;
    sphsoil_case_destroy(c);
  } else if (!result) {
    snprintf(out->err, sizeof out->err, "out of memory");
  }
  if (sim && !resumed &&
      (sphsoil_sim_set_threads(sim, J->cfg->threads) != SPHSOIL_OK ||
       sphsoil_sim_open_output(sim, result) != SPHSOIL_OK)) {
    snprintf(out->err, sizeof out->err, "%s", sphsoil_sim_errmsg(sim));
    sphsoil_sim_destroy(sim);
    sim = NULL;
    out->have_result = access(result, F_OK) == 0;
  }
  /* checkpoints next to result.h5 (CKPT_FILE), by wall time */
  if (sim && J->cfg->checkpoint_wall > 0.0 &&
      sphsoil_sim_set_checkpoint(sim, NULL, 0.0, J->cfg->checkpoint_wall) != SPHSOIL_OK)
    svc_log("job %s: no checkpoints: %s", jb->id, sphsoil_sim_errmsg(sim));
  return sim;
}

/* Advance to the end in chunks of steps sized to about 0.2 s: between
 * them the worker owns the sim and may copy its series. */
static sphsoil_status advance_sim(jobs *J, job *jb, sphsoil_sim *sim)
{
  long chunk = 16;
  double last_snap = svc_mono_now();
  sphsoil_status st;
  for (;;) {
    const double t0 = svc_mono_now();
    st = sphsoil_sim_advance(sim, HUGE_VAL, chunk);
    const double now = svc_mono_now(), el = now - t0;
    if (st != SPHSOIL_OK || sphsoil_sim_finished(sim))
      break;
    if (el < 0.1 && chunk < 1L << 24)
      chunk *= 2;
    else if (el > 0.4 && chunk > 1)
      chunk /= 2;
    if (now - last_snap >= 0.5) {
      take_snapshot(J, jb, sim);
      last_snap = now;
    }
  }
  return st;
}

/* Run the sim, close its output, destroy it; the outcome into out. */
static void run_sim(jobs *J, job *jb, sphsoil_sim *sim, run_outcome *out)
{
  out->have_result = 1;
  take_snapshot(J, jb, sim);
  pthread_mutex_lock(&J->mu);
  jb->sim = sim;
  jb->particles = sphsoil_sim_particle_count(sim);
  if (jb->cancel_requested || J->stopping)
    sphsoil_sim_request_stop(sim);
  pthread_mutex_unlock(&J->mu);

  const sphsoil_status st = advance_sim(J, jb, sim);
  sphsoil_sim_progress(sim, &out->pr);
  snprintf(out->stop_reason, sizeof out->stop_reason, "%s", sphsoil_sim_stop_reason(sim));
  pthread_mutex_lock(&J->mu);
  jb->sim = NULL; /* from here on the HTTP threads see the stored values */
  jb->progress = out->pr.fraction;
  jb->sim_time = out->pr.time;
  jb->step = out->pr.step;
  if (st == SPHSOIL_OK)
    out->final = ST_SUCCEEDED;
  else if (st == SPHSOIL_STOPPED)
    out->final = !jb->cancel_requested && J->stopping ? ST_QUEUED : ST_CANCELLED;
  pthread_mutex_unlock(&J->mu);
  if (out->final == ST_FAILED)
    snprintf(out->err, sizeof out->err, "%s",
             sphsoil_sim_errmsg(sim)[0] ? sphsoil_sim_errmsg(sim) : sphsoil_status_string(st));
  if (sphsoil_sim_close_output(sim) != SPHSOIL_OK && out->final != ST_QUEUED) {
    if (out->final != ST_FAILED)
      snprintf(out->err, sizeof out->err, "%s", sphsoil_sim_errmsg(sim));
    out->final = ST_FAILED;
  }
  if (!out->stop_reason[0])
    snprintf(out->stop_reason, sizeof out->stop_reason, "%s", sphsoil_sim_stop_reason(sim));
  sphsoil_sim_destroy(sim);
}

/* The job's files and record after the run: series.json (or, for a job
 * queued again, no files), the status, the log line. */
static void end_job(jobs *J, job *jb, const run_outcome *out)
{
  const job_status final = out->final;
  if (final == ST_QUEUED) {
    /* stopped for a shutdown: the next service resumes it from its
     * checkpoint, if it wrote one */
    if (!has_checkpoint(J, jb))
      remove_results(J, jb);
  } else if (out->have_result) {
    char serr[512], *ck = job_path(J, jb, CKPT_FILE);
    if (ck)
      unlink(ck); /* ended: nothing to resume (a finished run removed it already) */
    free(ck);
    pthread_mutex_lock(&jb->file_mu);
    if (write_series_file(J, jb, serr, sizeof serr))
      svc_log("job %s: no %s: %s", jb->id, SERIES_FILE, serr);
    pthread_mutex_unlock(&jb->file_mu);
  }

  const double wall = svc_mono_now() - jb->started_mono;
  pthread_mutex_lock(&J->mu);
  jb->status = final;
  svc_series_free(&jb->snap);
  free(jb->snap_json);
  jb->snap_json = NULL;
  set_str(&jb->stop_reason, out->stop_reason);
  set_str(&jb->error, final == ST_FAILED ? (out->err[0] ? out->err : "failed") : NULL);
  if (final == ST_QUEUED) {
    jb->started[0] = '\0';
    jb->progress = jb->sim_time = 0;
    jb->step = 0;
    set_str(&jb->stop_reason, NULL);
  } else {
    svc_format_time(svc_wall_now(), jb->finished, sizeof jb->finished);
  }
  pthread_cond_broadcast(&J->done_cv);
  pthread_mutex_unlock(&J->mu);
  job_persist(J, jb);
  if (final == ST_FAILED)
    svc_log("job %s %s after %.2f s: %s", jb->id, status_names[final], wall, out->err);
  else
    svc_log("job %s %s after %.2f s (step %ld, t = %.6g s)", jb->id,
            final == ST_QUEUED ? "stopped for shutdown, queued again" : status_names[final], wall,
            out->pr.step, out->pr.time);
}

/* A case with a strength_reduction stage: the factor-of-safety search
 * (docs/design.md section 2.20) and its run-out into result, the factor in
 * the job's record; the outcome into out. */
static void run_search(jobs *J, job *jb, const sphsoil_case *c, const char *result,
                       run_outcome *out)
{
  sphsoil_fos *f = NULL;
  out->final = ST_FAILED;
  if (sphsoil_fos_create(c, SPHSOIL_SEARCH_STRENGTH, &f, out->err, sizeof out->err) != SPHSOIL_OK)
    return;
  remove(result); /* a search starts again from its first trial */
  if (sphsoil_fos_set_threads(f, J->cfg->threads) != SPHSOIL_OK ||
      sphsoil_fos_set_output(f, result) != SPHSOIL_OK) {
    snprintf(out->err, sizeof out->err, "%s", sphsoil_fos_errmsg(f));
    sphsoil_fos_destroy(f);
    return;
  }
  pthread_mutex_lock(&J->mu);
  jb->search = f;
  if (jb->cancel_requested || J->stopping)
    sphsoil_fos_request_stop(f);
  pthread_mutex_unlock(&J->mu);
  sphsoil_status st = sphsoil_fos_run(f);
  double v = NAN, lo = NAN, hi = NAN;
  const sphsoil_status rs = st == SPHSOIL_OK ? sphsoil_fos_result(f, &v, &lo, &hi) : st;
  pthread_mutex_lock(&J->mu);
  jb->search = NULL;
  jb->fos = v;
  jb->fos_lo = lo;
  jb->fos_hi = hi;
  jb->trials = (int)sphsoil_fos_trial_count(f);
  if (rs == SPHSOIL_OK) {
    out->final = ST_SUCCEEDED;
    jb->progress = out->pr.fraction = 1.0;
    snprintf(out->stop_reason, sizeof out->stop_reason,
             "factor of safety %.6g (settles at %.6g, fails at %.6g; %d trials%s)", v, lo, hi,
             jb->trials, sphsoil_fos_has_run_out(f) ? ", then the run-out" : "");
  } else if (st == SPHSOIL_STOPPED) {
    out->final = !jb->cancel_requested && J->stopping ? ST_QUEUED : ST_CANCELLED;
    snprintf(out->stop_reason, sizeof out->stop_reason, "stopped");
  } else {
    snprintf(out->err, sizeof out->err, "%s", sphsoil_fos_errmsg(f));
  }
  pthread_mutex_unlock(&J->mu);
  out->have_result = access(result, F_OK) == 0;
  sphsoil_fos_destroy(f);
}

static void run_job(jobs *J, job *jb)
{
  run_outcome out;
  memset(&out, 0, sizeof out);
  out.final = ST_FAILED;
  char *result = job_path(J, jb, RESULT_FILE);
  sphsoil_case *c = result ? load_case(J, jb, out.err, sizeof out.err) : NULL;
  if (c && sphsoil_case_search_stage(c) >= 0) {
    run_search(J, jb, c, result, &out);
    sphsoil_case_destroy(c);
  } else {
    sphsoil_case_destroy(c);
    sphsoil_sim *sim = start_sim(J, jb, result, &out);
    if (sim)
      run_sim(J, jb, sim, &out);
  }
  end_job(J, jb, &out);
  free(result);
}

/* J->mu held: the oldest queued job. */
static job *next_queued(jobs *J)
{
  for (size_t i = 0; i < J->n; i++)
    if (J->v[i]->status == ST_QUEUED && !J->v[i]->creating)
      return J->v[i];
  return NULL;
}

static void *worker_main(void *arg)
{
  jobs *J = arg;
  pthread_mutex_lock(&J->mu);
  for (;;) {
    job *jb = NULL;
    while (!J->stopping && !(jb = next_queued(J)))
      pthread_cond_wait(&J->work_cv, &J->mu);
    if (J->stopping)
      break;
    jb->status = ST_RUNNING;
    jb->runs++;
    jb->cancel_requested = 0;
    jb->progress = jb->sim_time = 0;
    jb->step = 0;
    jb->finished[0] = '\0';
    jb->started_mono = svc_mono_now();
    svc_format_time(svc_wall_now(), jb->started, sizeof jb->started);
    jb->refs++;
    pthread_mutex_unlock(&J->mu);
    svc_log("job %s (%s) started: %zu particles, ~%.3g steps, run %d", jb->id, jb->name,
            jb->particles, jb->estimated_steps, jb->runs);
    job_persist(J, jb);
    run_job(J, jb);
    pthread_mutex_lock(&J->mu);
    job_unref(jb);
  }
  pthread_mutex_unlock(&J->mu);
  return NULL;
}

int jobs_start(jobs *J, char *err, size_t errlen)
{
  J->threads = calloc((size_t)J->cfg->workers, sizeof *J->threads);
  if (!J->threads) {
    snprintf(err, errlen, "out of memory");
    return -1;
  }
  for (int i = 0; i < J->cfg->workers; i++) {
    int e = pthread_create(&J->threads[i], NULL, worker_main, J);
    if (e) {
      snprintf(err, errlen, "cannot start worker thread: %s", strerror(e));
      return -1;
    }
    J->nthreads++;
  }
  return 0;
}

void jobs_shutdown(jobs *J)
{
  pthread_mutex_lock(&J->mu);
  J->stopping = 1;
  for (size_t i = 0; i < J->n; i++)
    if (J->v[i]->sim)
      sphsoil_sim_request_stop(J->v[i]->sim);
    else if (J->v[i]->search)
      sphsoil_fos_request_stop(J->v[i]->search);
  pthread_cond_broadcast(&J->work_cv);
  pthread_mutex_unlock(&J->mu);
  for (int i = 0; i < J->nthreads; i++)
    pthread_join(J->threads[i], NULL);
  J->nthreads = 0;
}

void jobs_close(jobs *J)
{
  if (!J)
    return;
  for (size_t i = 0; i < J->n; i++)
    job_unref(J->v[i]);
  free(J->v);
  free(J->byid);
  free(J->threads);
  free(J->jobs_dir);
  free(J->tmp_dir);
  if (J->lock_fd >= 0)
    close(J->lock_fd);
  pthread_cond_destroy(&J->work_cv);
  pthread_cond_destroy(&J->done_cv);
  pthread_mutex_destroy(&J->mu);
  free(J);
}

/* ---- the API's operations ----------------------------------------------------- */

/* J->mu held: seconds until a running job is likely to end. */
static int retry_after_locked(const jobs *J)
{
  double best = -1;
  for (size_t i = 0; i < J->n; i++) {
    sphsoil_progress pr;
    const job *jb = J->v[i];
    if (jb->status != ST_RUNNING || !jb->sim || sphsoil_sim_progress(jb->sim, &pr))
      continue;
    if (pr.fraction > 0.01 && pr.wall_seconds > 0) {
      double rem = pr.wall_seconds * (1.0 - pr.fraction) / pr.fraction;
      if (best < 0 || rem < best)
        best = rem;
    }
  }
  if (best < 0)
    best = 10;
  if (best < 1)
    best = 1;
  if (best > 86400)
    best = 86400;
  return (int)ceil(best);
}

jobs_rc jobs_submit(jobs *J, const char *case_json, size_t len, const jobs_case_info *info,
                    cJSON **desc, int *retry_after_s, char *err, size_t errlen)
{
  *desc = NULL;
  job *jb = job_new();
  if (!jb) {
    snprintf(err, errlen, "out of memory");
    return JOBS_NOMEM;
  }
  snprintf(jb->name, sizeof jb->name, "%s", info->name ? info->name : "");
  jb->particles = info->particles;
  jb->estimated_steps = info->estimated_steps;
  jb->end_time = info->end_time;
  jb->status = ST_QUEUED;
  jb->creating = 1;
  svc_format_time(svc_wall_now(), jb->submitted, sizeof jb->submitted);

  pthread_mutex_lock(&J->mu);
  size_t waiting = 0;
  for (size_t i = 0; i < J->n; i++)
    waiting += J->v[i]->status == ST_QUEUED;
  if (waiting >= (size_t)J->cfg->max_queue) {
    *retry_after_s = retry_after_locked(J);
    pthread_mutex_unlock(&J->mu);
    job_free(jb);
    snprintf(err, errlen, "%zu jobs are waiting, the most this service queues (--max-queue %d)",
             waiting, J->cfg->max_queue);
    return JOBS_FULL;
  }
  int unique = 0;
  for (int tries = 0; tries < 8 && !unique; tries++) {
    if (svc_random_id(jb->id))
      break;
    unique = !find_any_locked(J, jb->id);
  }
  if (!unique || store_insert(J, jb)) {
    pthread_mutex_unlock(&J->mu);
    job_free(jb);
    snprintf(err, errlen, unique ? "out of memory" : "cannot read /dev/urandom");
    return unique ? JOBS_NOMEM : JOBS_IO;
  }
  jb->seq = J->next_seq++;
  jb->refs = 2; /* the store's and ours */
  cJSON *rec = job_json(J, jb, 1);
  pthread_mutex_unlock(&J->mu);

  /* Outside the lock: the case and job.json are made durable in tmp/ and
   * the folder renamed into jobs/ in one step. */
  char *tdir = svc_strfmt("%s/%s", J->tmp_dir, jb->id);
  char *fdir = svc_strfmt("%s/%s", J->jobs_dir, jb->id);
  int ok = rec && tdir && fdir;
  const char *what = "out of memory";
  if (ok && mkdir(tdir, 0755)) {
    ok = 0;
    what = "mkdir";
  }
  if (ok && svc_write_atomic(tdir, CASE_FILE, case_json, len)) {
    ok = 0;
    what = CASE_FILE;
  }
  if (ok && write_record(tdir, rec)) {
    ok = 0;
    what = JOB_FILE;
  }
  if (ok && (rename(tdir, fdir) || svc_fsync_dir(J->jobs_dir))) {
    ok = 0;
    what = "rename";
  }
  const int e = errno;
  cJSON_Delete(rec);

  pthread_mutex_lock(&J->mu);
  jobs_rc rc = JOBS_OK;
  if (ok) {
    jb->creating = 0;
    *desc = job_json(J, jb, 0);
    pthread_cond_signal(&J->work_cv);
  } else {
    store_remove(J, jb);
    jb->refs--;
    rc = JOBS_IO;
  }
  job_unref(jb);
  pthread_mutex_unlock(&J->mu);
  if (!ok) {
    if (tdir)
      svc_remove_tree(tdir);
    snprintf(err, errlen, "cannot store the job (%s): %s", what, strerror(e));
    svc_log("%s", err);
  }
  free(tdir);
  free(fdir);
  return rc;
}

jobs_rc jobs_describe(jobs *J, const char *id, cJSON **desc)
{
  pthread_mutex_lock(&J->mu);
  job *jb = find_locked(J, id);
  *desc = jb ? job_json(J, jb, 0) : NULL;
  pthread_mutex_unlock(&J->mu);
  if (!jb)
    return JOBS_NOTFOUND;
  return *desc ? JOBS_OK : JOBS_NOMEM;
}

cJSON *jobs_list(jobs *J)
{
  cJSON *o = cJSON_CreateObject();
  cJSON *a = o ? cJSON_AddArrayToObject(o, "jobs") : NULL;
  if (!a) {
    cJSON_Delete(o);
    return NULL;
  }
  size_t count = 0;
  pthread_mutex_lock(&J->mu);
  for (size_t i = J->n; i-- > 0;) {
    if (J->v[i]->creating)
      continue;
    cJSON *d = job_json(J, J->v[i], 0);
    if (!d || !cJSON_AddItemToArray(a, d)) {
      cJSON_Delete(d);
      pthread_mutex_unlock(&J->mu);
      cJSON_Delete(o);
      return NULL;
    }
    count++;
  }
  pthread_mutex_unlock(&J->mu);
  cJSON_AddNumberToObject(o, "count", (double)count);
  return o;
}

static double mono_deadline(struct timespec *ts, double wait_s)
{
  clock_gettime(CLOCK_MONOTONIC, ts);
  double t = (double)ts->tv_sec + 1e-9 * (double)ts->tv_nsec + wait_s;
  ts->tv_sec = (time_t)t;
  ts->tv_nsec = (long)((t - (double)ts->tv_sec) * 1e9);
  return t;
}

jobs_rc jobs_delete(jobs *J, const char *id, double wait_s, cJSON **desc, int *deleted)
{
  *desc = NULL;
  *deleted = 0;
  pthread_mutex_lock(&J->mu);
  job *jb = find_locked(J, id);
  if (!jb) {
    pthread_mutex_unlock(&J->mu);
    return JOBS_NOTFOUND;
  }
  jb->refs++;
  jobs_rc rc = JOBS_OK;
  if (jb->status == ST_QUEUED) {
    jb->status = ST_CANCELLED;
    jb->cancel_requested = 1;
    set_str(&jb->stop_reason, "cancelled before it started");
    svc_format_time(svc_wall_now(), jb->finished, sizeof jb->finished);
    pthread_mutex_unlock(&J->mu);
    job_persist(J, jb);
    svc_log("job %s cancelled while queued", jb->id);
    pthread_mutex_lock(&J->mu);
    *desc = job_json(J, jb, 0);
  } else if (jb->status == ST_RUNNING) {
    jb->cancel_requested = 1;
    if (jb->sim)
      sphsoil_sim_request_stop(jb->sim);
    else if (jb->search)
      sphsoil_fos_request_stop(jb->search);
    struct timespec ts;
    mono_deadline(&ts, wait_s);
    while (jb->status == ST_RUNNING)
      if (pthread_cond_timedwait(&J->done_cv, &J->mu, &ts) == ETIMEDOUT)
        break;
    rc = jb->status == ST_RUNNING ? JOBS_PENDING : JOBS_OK;
    *desc = job_json(J, jb, 0);
  } else {
    store_remove(J, jb);
    jb->refs--; /* the store's */
    pthread_mutex_unlock(&J->mu);
    /* Under file_mu no write into the folder is in progress; renaming it
     * away first means a crash never leaves half a job in jobs/. */
    char *dir = svc_strfmt("%s/%s", J->jobs_dir, jb->id);
    char *gone = svc_strfmt("%s/%s.deleted", J->tmp_dir, jb->id);
    pthread_mutex_lock(&jb->file_mu);
    pthread_mutex_lock(&J->mu);
    jb->deleted = 1;
    pthread_mutex_unlock(&J->mu);
    int ok = dir && gone && rename(dir, gone) == 0;
    if (ok)
      svc_fsync_dir(J->jobs_dir);
    pthread_mutex_unlock(&jb->file_mu);
    if (dir && svc_remove_tree(ok ? gone : dir))
      svc_log("job %s: cannot remove its folder completely: %s", jb->id, strerror(errno));
    free(dir);
    free(gone);
    svc_log("job %s deleted", jb->id);
    *deleted = 1;
    pthread_mutex_lock(&J->mu);
  }
  job_unref(jb);
  pthread_mutex_unlock(&J->mu);
  if (!*deleted && !*desc)
    return JOBS_NOMEM;
  return rc;
}

/* A download name from the case name (which the schema already limits to
 * A-Z a-z 0-9 _ . -; job.json may have been edited by hand). */
static void offer_name(jobs_file *f, const char *name, const char *fallback, const char *id,
                       const char *ext)
{
  char clean[64];
  size_t n = 0;
  for (const char *p = name[0] ? name : fallback; *p && n + 1 < sizeof clean; p++) {
    const char ch = *p;
    const int ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') ||
                   (ch >= '0' && ch <= '9') || ch == '_' || ch == '.' || ch == '-';
    clean[n++] = ok ? ch : '_';
  }
  clean[n] = '\0';
  if (id)
    snprintf(f->filename, sizeof f->filename, "%s-%.8s%s", clean, id, ext);
  else
    snprintf(f->filename, sizeof f->filename, "%s%s", clean, ext);
}

static jobs_rc open_file(const char *path, jobs_file *f)
{
  f->fd = open(path, O_RDONLY | O_CLOEXEC);
  if (f->fd < 0)
    return errno == ENOENT ? JOBS_NORESULT : JOBS_IO;
  struct stat st;
  if (fstat(f->fd, &st)) {
    close(f->fd);
    f->fd = -1;
    return JOBS_IO;
  }
  f->size = (uint64_t)st.st_size;
  return JOBS_OK;
}

/* Look a job up and take a reference; *status gets its state. */
static job *get_job(jobs *J, const char *id, job_status *status)
{
  pthread_mutex_lock(&J->mu);
  job *jb = find_locked(J, id);
  if (jb) {
    jb->refs++;
    *status = jb->status;
  }
  pthread_mutex_unlock(&J->mu);
  return jb;
}

static void put_job(jobs *J, job *jb)
{
  pthread_mutex_lock(&J->mu);
  job_unref(jb);
  pthread_mutex_unlock(&J->mu);
}

jobs_rc jobs_open_result(jobs *J, const char *id, jobs_file *f)
{
  f->fd = -1;
  job_status st;
  job *jb = get_job(J, id, &st);
  if (!jb)
    return JOBS_NOTFOUND;
  jobs_rc rc = JOBS_CONFLICT;
  if (st != ST_QUEUED && st != ST_RUNNING) {
    char *path = job_path(J, jb, RESULT_FILE);
    rc = path ? open_file(path, f) : JOBS_NOMEM;
    free(path);
    offer_name(f, jb->name, "result", jb->id, ".h5");
  }
  put_job(J, jb);
  return rc;
}

jobs_rc jobs_open_case(jobs *J, const char *id, jobs_file *f)
{
  f->fd = -1;
  job_status st;
  job *jb = get_job(J, id, &st);
  if (!jb)
    return JOBS_NOTFOUND;
  char *path = job_path(J, jb, CASE_FILE);
  jobs_rc rc = path ? open_file(path, f) : JOBS_NOMEM;
  if (rc == JOBS_NORESULT)
    rc = JOBS_NOTFOUND; /* deleted meanwhile */
  free(path);
  offer_name(f, jb->name, "case", NULL, ".json");
  put_job(J, jb);
  return rc;
}

jobs_rc jobs_open_result_handle(jobs *J, const char *id, sphsoil_result **res, char *err,
                                size_t errlen)
{
  *res = NULL;
  job_status st;
  job *jb = get_job(J, id, &st);
  if (!jb)
    return JOBS_NOTFOUND;
  jobs_rc rc = JOBS_CONFLICT;
  if (st != ST_QUEUED && st != ST_RUNNING) {
    char *path = job_path(J, jb, RESULT_FILE);
    rc = JOBS_NOMEM;
    if (path) {
      /* Under file_mu the folder is not being removed; once open, the
       * handle reads the file even if the job is deleted. */
      pthread_mutex_lock(&jb->file_mu);
      if (jb->deleted) {
        rc = JOBS_NOTFOUND;
      } else if (access(path, F_OK)) {
        rc = errno == ENOENT ? JOBS_NORESULT : JOBS_IO;
        snprintf(err, errlen, "%s: %s", RESULT_FILE, strerror(errno));
      } else {
        const sphsoil_status s = sphsoil_result_open(path, res, err, errlen);
        rc = s == SPHSOIL_OK ? JOBS_OK : s == SPHSOIL_ERR_NOMEM ? JOBS_NOMEM : JOBS_IO;
        if (s != SPHSOIL_OK) { /* a file cut short: refused, the message says so */
          sphsoil_result_close(*res);
          *res = NULL;
        }
      }
      pthread_mutex_unlock(&jb->file_mu);
    }
    free(path);
  }
  put_job(J, jb);
  return rc;
}

/* Find a job whose series can be given: JOBS_OK with J->mu held and *jb
 * set, JOBS_NOTFOUND, or JOBS_CONFLICT while it is queued or has recorded
 * nothing yet (then the lock is released). */
static jobs_rc lock_series_job(jobs *J, const char *id, job **jb)
{
  pthread_mutex_lock(&J->mu);
  *jb = find_locked(J, id);
  const jobs_rc rc =
      !*jb ? JOBS_NOTFOUND
      : (*jb)->status == ST_QUEUED || ((*jb)->status == ST_RUNNING && !(*jb)->snap.ncols)
          ? JOBS_CONFLICT
          : JOBS_OK;
  if (rc != JOBS_OK)
    pthread_mutex_unlock(&J->mu);
  return rc;
}

jobs_rc jobs_series(jobs *J, const char *id, jobs_file *f, char **json, size_t *json_len,
                    int *partial)
{
  f->fd = -1;
  *json = NULL;
  *partial = 0;
  job *jb;
  const jobs_rc rc0 = lock_series_job(J, id, &jb);
  if (rc0 != JOBS_OK)
    return rc0;
  if (jb->status == ST_RUNNING) {
    *partial = 1;
    if (jb->snap_json) {
      *json = malloc(jb->snap_json_len + 1);
      if (*json) {
        memcpy(*json, jb->snap_json, jb->snap_json_len + 1);
        *json_len = jb->snap_json_len;
      }
      pthread_mutex_unlock(&J->mu);
      return *json ? JOBS_OK : JOBS_NOMEM;
    }
    /* copy under the lock, format outside it, keep the text for the next
     * requests (50 clients polling would otherwise format it 50 times) */
    svc_series s;
    const unsigned long gen = jb->snap_gen;
    const int ok = svc_series_copy(&s, &jb->snap) == 0;
    jb->refs++;
    pthread_mutex_unlock(&J->mu);
    if (ok)
      *json = svc_series_to_json(&s, json_len);
    svc_series_free(&s);
    char *keep = *json ? malloc(*json_len + 1) : NULL;
    if (keep)
      memcpy(keep, *json, *json_len + 1);
    pthread_mutex_lock(&J->mu);
    if (keep && jb->status == ST_RUNNING && jb->snap_gen == gen && !jb->snap_json) {
      jb->snap_json = keep;
      jb->snap_json_len = *json_len;
      keep = NULL;
    }
    job_unref(jb);
    pthread_mutex_unlock(&J->mu);
    free(keep);
    return *json ? JOBS_OK : JOBS_NOMEM;
  }
  jb->refs++;
  pthread_mutex_unlock(&J->mu);

  char *path = job_path(J, jb, SERIES_FILE), *h5 = job_path(J, jb, RESULT_FILE);
  jobs_rc rc = JOBS_NOMEM;
  if (path && h5) {
    pthread_mutex_lock(&jb->file_mu);
    rc = jb->deleted ? JOBS_NOTFOUND : open_file(path, f);
    if (rc == JOBS_NORESULT && access(h5, F_OK) == 0) {
      /* made when the job ended; make it now if that failed */
      char err[512];
      if (write_series_file(J, jb, err, sizeof err)) {
        svc_log("job %s: no %s: %s", jb->id, SERIES_FILE, err);
        rc = JOBS_IO;
      } else {
        rc = open_file(path, f);
      }
    }
    pthread_mutex_unlock(&jb->file_mu);
  }
  free(path);
  free(h5);
  put_job(J, jb);
  return rc;
}

jobs_rc jobs_series_list(jobs *J, const char *id, cJSON **list, int *partial, char *err,
                         size_t errlen)
{
  *list = NULL;
  *partial = 0;
  job *jb;
  const jobs_rc rc0 = lock_series_job(J, id, &jb);
  if (rc0 != JOBS_OK)
    return rc0;
  if (jb->status == ST_RUNNING) {
    *partial = 1;
    *list = svc_series_list(&jb->snap); /* a few hundred bytes: under the lock */
    pthread_mutex_unlock(&J->mu);
    return *list ? JOBS_OK : JOBS_NOMEM;
  }
  pthread_mutex_unlock(&J->mu);
  sphsoil_result *res = NULL;
  jobs_rc rc = jobs_open_result_handle(J, id, &res, err, errlen);
  if (rc != JOBS_OK)
    return rc;
  *list = svc_series_list_result(res);
  sphsoil_result_close(res);
  return *list ? JOBS_OK : JOBS_NOMEM;
}
