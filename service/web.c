/*
 * web.c -- what the web page of `sphsoil serve` needs besides the job API
 * (issue 7): the page itself, the shipped example cases of --cases DIR, and
 * PNG pictures of a job's result drawn by the renderer (render.h).
 *
 * The page is three files in service/web/ (index.html, app.js, app.css),
 * compiled in: the Makefile writes them as byte arrays into
 * $(BUILD)/gen/web_files.h.  The script and the style sheet are separate
 * files so that the Content-Security-Policy can forbid every inline script
 * and style (svc_web_csp).
 *
 * Nothing here speaks HTTP: every failure is a svc_problem that http.c
 * sends as problem+json.  Query parameters are checked strictly: an
 * unknown or repeated parameter, an unknown field or series and a number
 * out of range are all "invalid-parameter", which names the parameter and
 * what it may be ("choices", or "minimum" and "maximum").
 */
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "render.h"
#include "sphsoil.h"
#include "svc.h"
#include "web_files.h" /* generated: web_index_html, web_app_js, web_app_css */

/* ---- the page -------------------------------------------------------------- */

/* No inline script or style, no other origin; pictures are fetched with
 * the token and shown from blob: URLs. */
const char svc_web_csp[] = "default-src 'none'; script-src 'self'; style-src 'self'; "
                           "img-src 'self' blob:; connect-src 'self'; base-uri 'none'; "
                           "form-action 'none'; frame-ancestors 'none'";

static const svc_web_file web_files[] = {
    {"/", "text/html; charset=utf-8", web_index_html, sizeof web_index_html},
    {"/app.js", "text/javascript; charset=utf-8", web_app_js, sizeof web_app_js},
    {"/app.css", "text/css; charset=utf-8", web_app_css, sizeof web_app_css},
};

const svc_web_file *svc_web_find(const char *path)
{
  for (size_t i = 0; i < sizeof web_files / sizeof web_files[0]; i++)
    if (!strcmp(web_files[i].path, path))
      return &web_files[i];
  return NULL;
}

/* ---- examples ---------------------------------------------------------------- */

#define EXAMPLE_NAME_MAX 64
#define EXAMPLE_READ_MAX ((size_t)1 << 20) /* for the description in the list */

int svc_example_name_valid(const char *name)
{
  size_t n = 0;
  for (; name[n]; n++) {
    const char ch = name[n];
    if (!((ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') ||
          ch == '_' || ch == '-'))
      return 0;
  }
  return n >= 1 && n <= EXAMPLE_NAME_MAX;
}

/* dir/<name>.json opened without following a symbolic link; a regular file.
 * -1 with errno (ENOENT for a name that is not an example). */
static int open_example(const char *dir, const char *name, struct stat *st)
{
  if (!dir || !svc_example_name_valid(name)) {
    errno = ENOENT;
    return -1;
  }
  char *path = svc_strfmt("%s/%s.json", dir, name);
  if (!path) {
    errno = ENOMEM;
    return -1;
  }
  int fd = open(path, O_RDONLY | O_NOFOLLOW | O_CLOEXEC | O_NONBLOCK);
  free(path);
  if (fd < 0) {
    if (errno == ELOOP)
      errno = ENOENT;
    return -1;
  }
  if (fstat(fd, st) || !S_ISREG(st->st_mode)) {
    close(fd);
    errno = ENOENT;
    return -1;
  }
  return fd;
}

jobs_rc svc_example_open(const char *dir, const char *name, jobs_file *f)
{
  struct stat st;
  f->fd = open_example(dir, name, &st);
  if (f->fd < 0)
    return errno == ENOENT || errno == ENOTDIR || errno == EACCES ? JOBS_NOTFOUND : JOBS_IO;
  f->size = (uint64_t)st.st_size;
  snprintf(f->filename, sizeof f->filename, "%s.json", name);
  return JOBS_OK;
}

static int cmp_str(const void *a, const void *b)
{
  return strcmp(*(char *const *)a, *(char *const *)b);
}

/* The example's "description" (NULL if it has none or is not JSON). */
static cJSON *example_entry(const char *dir, const char *name)
{
  struct stat st;
  int fd = open_example(dir, name, &st);
  if (fd < 0)
    return NULL; /* gone or not a regular file: not listed */
  char *text = NULL;
  size_t len = 0;
  if ((size_t)st.st_size <= EXAMPLE_READ_MAX && (text = malloc((size_t)st.st_size + 1))) {
    ssize_t k;
    while (len < (size_t)st.st_size && (k = read(fd, text + len, (size_t)st.st_size - len)) > 0)
      len += (size_t)k;
    text[len] = '\0';
  }
  close(fd);
  cJSON *doc = text ? cJSON_ParseWithLength(text, len) : NULL;
  free(text);
  const cJSON *d = cJSON_GetObjectItemCaseSensitive(doc, "description");
  cJSON *e = cJSON_CreateObject();
  if (e) {
    char link[96];
    snprintf(link, sizeof link, "/examples/%s", name);
    cJSON_AddStringToObject(e, "name", name);
    if (cJSON_IsString(d))
      cJSON_AddStringToObject(e, "description", d->valuestring);
    else
      cJSON_AddNullToObject(e, "description");
    cJSON_AddNumberToObject(e, "bytes", (double)st.st_size);
    cJSON *links = cJSON_AddObjectToObject(e, "links");
    if (links)
      cJSON_AddStringToObject(links, "self", link);
  }
  cJSON_Delete(doc);
  return e;
}

cJSON *svc_examples_list(const char *dir)
{
  cJSON *o = cJSON_CreateObject();
  cJSON *a = o ? cJSON_AddArrayToObject(o, "examples") : NULL;
  if (!a) {
    cJSON_Delete(o);
    return NULL;
  }
  char **names = NULL;
  size_t n = 0, cap = 0;
  DIR *d = dir ? opendir(dir) : NULL;
  struct dirent *de;
  while (d && (de = readdir(d))) {
    const size_t len = strlen(de->d_name);
    if (len <= 5 || strcmp(de->d_name + len - 5, ".json"))
      continue;
    char name[EXAMPLE_NAME_MAX + 2];
    if (len - 5 > EXAMPLE_NAME_MAX)
      continue;
    memcpy(name, de->d_name, len - 5);
    name[len - 5] = '\0';
    if (!svc_example_name_valid(name))
      continue;
    if (n == cap) {
      cap = cap ? 2 * cap : 32;
      char **nn = realloc(names, cap * sizeof *nn);
      if (!nn)
        break;
      names = nn;
    }
    if (!(names[n] = strdup(name)))
      break;
    n++;
  }
  if (d)
    closedir(d);
  if (n)
    qsort(names, n, sizeof *names, cmp_str);
  size_t count = 0;
  for (size_t i = 0; i < n; i++) {
    cJSON *e = example_entry(dir, names[i]);
    if (e && cJSON_AddItemToArray(a, e))
      count++;
    else
      cJSON_Delete(e);
    free(names[i]);
  }
  free(names);
  cJSON_AddNumberToObject(o, "count", (double)count);
  return o;
}

cJSON *svc_fields_list(void)
{
  cJSON *o = cJSON_CreateObject();
  cJSON *a = o ? cJSON_AddArrayToObject(o, "fields") : NULL;
  for (size_t i = 0; a && i < render_field_count(); i++) {
    cJSON *e = cJSON_CreateObject();
    if (!e || !cJSON_AddItemToArray(a, e)) {
      cJSON_Delete(e);
      break;
    }
    char units[64];
    render_units_label(render_field_units(render_field_name(i)), units, sizeof units);
    cJSON_AddStringToObject(e, "name", render_field_name(i));
    cJSON_AddStringToObject(e, "units", units);
  }
  return o;
}

/* ---- pictures ------------------------------------------------------------------ */

/* The service draws at most this many pixels a side (the renderer allows
 * RENDER_MAX_SIDE; a 4096 x 4096 surface is 64 MiB). */
#define WEB_MAX_SIDE 4096
#define WEB_MAX_MAGNIFY 1e4
#define WEB_MAX_CURVES 8
#define VALUE_ECHO 64 /* characters of a bad value repeated in the detail */

struct svc_plot {
  svc_plot_kind kind;
  render_map_opts map;
  render_series_opts series;
  int have_frame;
  char field[32];
  char x[128], y[512];
};

static const char *const map_params[] = {"field",  "frame", "magnify", "width",
                                         "height", "kind",  NULL};
static const char *const series_params[] = {"x", "y", "width", "height", NULL};

/* An invalid-parameter problem.  The value is repeated in the detail cut
 * to VALUE_ECHO printable characters. */
static void bad_param(svc_problem *pb, const char *param, const char *value, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

static void bad_param(svc_problem *pb, const char *param, const char *value, const char *fmt, ...)
{
  char echo[VALUE_ECHO + 4];
  size_t n = 0;
  for (const char *p = value ? value : ""; *p && n < VALUE_ECHO; p++) {
    const unsigned char ch = (unsigned char)*p;
    echo[n++] = ch >= 0x20 && ch < 0x7f ? (char)ch : '?';
  }
  if (value && strlen(value) > VALUE_ECHO) {
    memcpy(echo + n, "...", 3);
    n += 3;
  }
  echo[n] = '\0';
  char why[512];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(why, sizeof why, fmt, ap);
  va_end(ap);
  pb->name = "invalid-parameter";
  if (value)
    snprintf(pb->detail, sizeof pb->detail, "%s=\"%s\": %s", param, echo, why);
  else
    snprintf(pb->detail, sizeof pb->detail, "%s: %s", param, why);
  cJSON_Delete(pb->extra);
  pb->extra = cJSON_CreateObject();
  if (!pb->extra) {
    pb->name = NULL; /* out of memory */
    return;
  }
  cJSON_AddStringToObject(pb->extra, "parameter", param);
  if (value)
    cJSON_AddStringToObject(pb->extra, "value", echo);
}

static void add_choices(svc_problem *pb, const char *const *names, size_t n)
{
  cJSON *a = pb->extra ? cJSON_AddArrayToObject(pb->extra, "choices") : NULL;
  for (size_t i = 0; a && i < n; i++)
    cJSON_AddItemToArray(a, cJSON_CreateString(names[i]));
}

static void add_range(svc_problem *pb, double lo, double hi)
{
  if (pb->extra) {
    cJSON_AddNumberToObject(pb->extra, "minimum", lo);
    cJSON_AddNumberToObject(pb->extra, "maximum", hi);
  }
}

/* "a, b, c" into buf. */
static void join(char *buf, size_t cap, const char *const *names, size_t n)
{
  size_t len = 0;
  buf[0] = '\0';
  for (size_t i = 0; i < n && len + 1 < cap; i++)
    len += (size_t)snprintf(buf + len, cap - len, "%s%s", i ? ", " : "", names[i]);
}

static int parse_long_strict(const char *s, long *out)
{
  char *end;
  errno = 0;
  long v = strtol(s, &end, 10);
  if (!s[0] || end == s || *end || errno || s[0] == ' ' || s[0] == '+')
    return -1;
  *out = v;
  return 0;
}

static int parse_double_strict(const char *s, double *out)
{
  char *end;
  errno = 0;
  double v = strtod(s, &end);
  if (!s[0] || end == s || *end || errno || !isfinite(v) || s[0] == ' ')
    return -1;
  *out = v;
  return 0;
}

static int parse_side(const svc_param *p, int *out, svc_problem *pb)
{
  long v;
  if (!p->value || parse_long_strict(p->value, &v) || v < RENDER_MIN_SIDE || v > WEB_MAX_SIDE) {
    bad_param(pb, p->key, p->value, "must be an integer from %d to %d (pixels)", RENDER_MIN_SIDE,
              WEB_MAX_SIDE);
    add_range(pb, RENDER_MIN_SIDE, WEB_MAX_SIDE);
    return -1;
  }
  *out = (int)v;
  return 0;
}

/* Every key is a parameter of this picture and none is given twice.  0,
 * or -1 with the problem in pb. */
static int check_param_names(const char *const *allowed, const svc_param *params, size_t n,
                             svc_problem *pb)
{
  size_t nallowed = 0;
  while (allowed[nallowed])
    nallowed++;
  /* names first, so that "?field=a&field=b" is reported as repeated */
  for (size_t i = 0; i < n; i++) {
    const svc_param *p = &params[i];
    size_t k = 0;
    while (k < nallowed && strcmp(allowed[k], p->key))
      k++;
    if (k == nallowed) {
      char list[256];
      join(list, sizeof list, allowed, nallowed);
      bad_param(pb, p->key, NULL, "unknown parameter; the parameters are %s", list);
      add_choices(pb, allowed, nallowed);
      return -1;
    }
    for (size_t j = 0; j < i; j++)
      if (!strcmp(params[j].key, p->key)) {
        bad_param(pb, p->key, NULL, "given more than once");
        return -1;
      }
  }
  return 0;
}

static int take_field(svc_plot *q, const char *v, svc_problem *pb)
{
  if (!v || !render_field_known(v)) {
    const char *names[64];
    size_t nf = render_field_count() < 64 ? render_field_count() : 64;
    for (size_t f = 0; f < nf; f++)
      names[f] = render_field_name(f);
    char list[512];
    join(list, sizeof list, names, nf);
    bad_param(pb, "field", v, "unknown field; the fields are %s", list);
    add_choices(pb, names, nf);
    return -1;
  }
  snprintf(q->field, sizeof q->field, "%s", v);
  return 0;
}

static int take_frame(svc_plot *q, const char *v, svc_problem *pb)
{
  long fr;
  if (!v || parse_long_strict(v, &fr)) {
    bad_param(pb, "frame", v,
              "must be an integer frame index (negative counts from the end, -1 is the "
              "last)");
    return -1;
  }
  q->map.frame = fr;
  q->have_frame = 1;
  return 0;
}

static int take_magnify(svc_plot *q, const char *v, svc_problem *pb)
{
  double m;
  if (!v || parse_double_strict(v, &m) || m < 0 || m > WEB_MAX_MAGNIFY) {
    bad_param(pb, "magnify", v, "must be a number from 0 to %g (1: true positions)",
              WEB_MAX_MAGNIFY);
    add_range(pb, 0, WEB_MAX_MAGNIFY);
    return -1;
  }
  q->map.magnify = m;
  return 0;
}

static int take_kind(svc_plot *q, const char *v, svc_problem *pb)
{
  static const char *const kinds[] = {"all", "soil"};
  if (!v || (strcmp(v, "all") && strcmp(v, "soil"))) {
    bad_param(pb, "kind", v, "must be all (fixed and prescribed particles grey) or soil");
    add_choices(pb, kinds, 2);
    return -1;
  }
  q->map.kind = v[0] == 's' ? RENDER_KIND_SOIL : RENDER_KIND_ALL;
  return 0;
}

/* x or y: the names are checked against the result in svc_plot_draw. */
static int take_series(svc_plot *q, const svc_param *p, svc_problem *pb)
{
  const char *v = p->value;
  char *dst = p->key[0] == 'x' ? q->x : q->y;
  const size_t cap = p->key[0] == 'x' ? sizeof q->x : sizeof q->y;
  if (!v || !v[0] || strlen(v) >= cap) {
    bad_param(pb, p->key, v, "must name %s",
              p->key[0] == 'x' ? "a series" : "series, separated by commas");
    return -1;
  }
  snprintf(dst, cap, "%s", v);
  return 0;
}

/* One parameter (its name already checked).  0 or -1 with pb set. */
static int take_param(svc_plot *q, const svc_param *p, svc_problem *pb)
{
  if (!strcmp(p->key, "width") || !strcmp(p->key, "height")) {
    int side;
    if (parse_side(p, &side, pb))
      return -1;
    if (p->key[0] == 'w')
      q->map.width = q->series.width = side;
    else
      q->map.height = q->series.height = side;
    return 0;
  }
  if (!strcmp(p->key, "field"))
    return take_field(q, p->value, pb);
  if (!strcmp(p->key, "frame"))
    return take_frame(q, p->value, pb);
  if (!strcmp(p->key, "magnify"))
    return take_magnify(q, p->value, pb);
  if (!strcmp(p->key, "kind"))
    return take_kind(q, p->value, pb);
  return take_series(q, p, pb);
}

svc_plot *svc_plot_parse(svc_plot_kind kind, const svc_param *params, size_t n, svc_problem *pb)
{
  pb->name = NULL;
  pb->detail[0] = '\0';
  pb->extra = NULL;
  svc_plot *q = calloc(1, sizeof *q);
  if (!q)
    return NULL;
  q->kind = kind;
  render_map_opts_init(&q->map);
  render_series_opts_init(&q->series);
  snprintf(q->field, sizeof q->field, "%s", q->map.field ? q->map.field : "shear_strain");
  snprintf(q->x, sizeof q->x, "%s", q->series.x);
  snprintf(q->y, sizeof q->y, "%s", q->series.y);
  if (check_param_names(kind == SVC_PLOT_MAP ? map_params : series_params, params, n, pb)) {
    free(q);
    return NULL;
  }
  for (size_t i = 0; i < n; i++)
    if (take_param(q, &params[i], pb)) {
      free(q);
      return NULL;
    }
  q->map.field = q->field;
  q->series.x = q->x;
  q->series.y = q->y;
  return q;
}

void svc_plot_free(svc_plot *q)
{
  free(q);
}

/* Whether name is one of r's series; if not, the problem lists them. */
static int check_series(const sphsoil_result *r, const char *param, const char *name,
                        svc_problem *pb)
{
  const size_t ns = sphsoil_result_series_count(r);
  for (size_t i = 0; i < ns; i++)
    if (!strcmp(sphsoil_result_series_name(r, i), name))
      return 0;
  const char **names = malloc((ns ? ns : 1) * sizeof *names);
  if (!names) {
    pb->name = NULL;
    return -1;
  }
  for (size_t i = 0; i < ns; i++)
    names[i] = sphsoil_result_series_name(r, i);
  char list[600];
  join(list, sizeof list, names, ns);
  bad_param(pb, param, name, "unknown series; this result has %s", list);
  add_choices(pb, names, ns);
  free(names);
  return -1;
}

/* The renderer's failure as a problem. */
static void render_problem(sphsoil_status st, const char *err, svc_problem *pb)
{
  pb->extra = NULL;
  switch (st) {
  case SPHSOIL_ERR_NOMEM: pb->name = NULL; return;
  case SPHSOIL_ERR_NOTFOUND:
  case SPHSOIL_ERR_RANGE:
  case SPHSOIL_ERR_ARG: pb->name = "cannot-draw"; break;
  default:
    /* the reader's message names files on the server: logged, not sent */
    svc_log("drawing a result: %s", err[0] ? err : sphsoil_status_string(st));
    pb->name = "storage-error";
    snprintf(pb->detail, sizeof pb->detail, "cannot read the job's result");
    return;
  }
  snprintf(pb->detail, sizeof pb->detail, "%.760s", err[0] ? err : sphsoil_status_string(st));
}

int svc_plot_draw(const svc_plot *q, const sphsoil_result *r, unsigned char **png, size_t *png_len,
                  svc_problem *pb)
{
  pb->name = NULL;
  pb->detail[0] = '\0';
  pb->extra = NULL;
  *png = NULL;
  *png_len = 0;
  char err[1024] = "";
  sphsoil_status st;
  if (q->kind == SVC_PLOT_MAP) {
    const size_t nf = sphsoil_result_frame_count(r);
    if (nf == 0) {
      pb->name = "cannot-draw";
      snprintf(pb->detail, sizeof pb->detail, "the result has no frames to draw");
      return -1;
    }
    const long lo = -(long)nf, hi = (long)nf - 1;
    if (q->have_frame && (q->map.frame < lo || q->map.frame > hi)) {
      char v[32];
      snprintf(v, sizeof v, "%ld", q->map.frame);
      bad_param(pb, "frame", v, "this result has %zu frames: 0 to %ld (or -%zu to -1 from the end)",
                nf, hi, nf);
      add_range(pb, (double)lo, (double)hi);
      return -1;
    }
    st = render_map_to_buffer(r, &q->map, png, png_len, NULL, err, sizeof err);
  } else {
    if (check_series(r, "x", q->x, pb))
      return -1;
    char ys[sizeof q->y];
    snprintf(ys, sizeof ys, "%s", q->y);
    size_t curves = 0;
    for (char *s = ys, *next; s; s = next) {
      next = strchr(s, ',');
      if (next)
        *next++ = '\0';
      if (++curves > WEB_MAX_CURVES) {
        bad_param(pb, "y", q->y, "at most %d series", WEB_MAX_CURVES);
        return -1;
      }
      if (check_series(r, "y", s, pb))
        return -1;
    }
    const sphsoil_result *const one[1] = {r};
    st = render_series_to_buffer(one, 1, &q->series, png, png_len, NULL, err, sizeof err);
  }
  if (st != SPHSOIL_OK) {
    free(*png);
    *png = NULL;
    render_problem(st, err, pb);
    return -1;
  }
  return 0;
}
