/*
 * series.c -- the series of a run as columns in memory and as JSON,
 * {"time": [...], "step": [...], ...}: from a running simulation (the
 * partial series of a running job), from a result file (series.json of a
 * finished one); and what the series are, {"series": [{"name", "units",
 * "description"}]}, units as the library gives them.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sphsoil.h"
#include "svc.h"

static void free_names(char **v, size_t n)
{
  for (size_t c = 0; v && c < n; c++)
    free(v[c]);
  free(v);
}

void svc_series_free(svc_series *s)
{
  free_names(s->names, s->ncols);
  free_names(s->units, s->ncols);
  free_names(s->descriptions, s->ncols);
  free(s->data);
  memset(s, 0, sizeof *s);
}

int svc_series_alloc(svc_series *s, size_t ncols, size_t len)
{
  memset(s, 0, sizeof *s);
  s->ncols = ncols;
  s->len = len;
  s->names = calloc(ncols ? ncols : 1, sizeof *s->names);
  s->units = calloc(ncols ? ncols : 1, sizeof *s->units);
  s->descriptions = calloc(ncols ? ncols : 1, sizeof *s->descriptions);
  const size_t nval = ncols * len;
  s->data = malloc((nval ? nval : 1) * sizeof *s->data);
  if (!s->names || !s->units || !s->descriptions || !s->data) {
    svc_series_free(s);
    return -1;
  }
  return 0;
}

/* Column c's name, units and description (NULL counts as ""). */
static int set_column(svc_series *s, size_t c, const char *name, const char *units,
                      const char *descr)
{
  s->names[c] = strdup(name ? name : "");
  s->units[c] = strdup(units ? units : "");
  s->descriptions[c] = strdup(descr ? descr : "");
  return s->names[c] && s->units[c] && s->descriptions[c] ? 0 : -1;
}

int svc_series_copy(svc_series *dst, const svc_series *src)
{
  if (svc_series_alloc(dst, src->ncols, src->len))
    return -1;
  for (size_t c = 0; c < src->ncols; c++)
    if (set_column(dst, c, src->names[c], src->units[c], src->descriptions[c])) {
      svc_series_free(dst);
      return -1;
    }
  memcpy(dst->data, src->data, src->ncols * src->len * sizeof *src->data);
  return 0;
}

int svc_series_from_sim(const sphsoil_sim *sim, svc_series *s)
{
  const size_t nc = sphsoil_sim_series_count(sim), len = sphsoil_sim_series_length(sim);
  if (svc_series_alloc(s, nc, len))
    return -1;
  for (size_t c = 0; c < nc; c++) {
    const char *nm = sphsoil_sim_series_name(sim, c);
    if (set_column(s, c, nm, sphsoil_sim_series_units(sim, c),
                   sphsoil_sim_series_description(sim, c)) ||
        (len && sphsoil_sim_get_series(sim, nm, s->data + c * len, len))) {
      svc_series_free(s);
      return -1;
    }
  }
  return 0;
}

int svc_series_from_result(const char *path, svc_series *s, char *err, size_t errlen)
{
  sphsoil_result *r = NULL;
  if (sphsoil_result_open(path, &r, err, errlen) != SPHSOIL_OK) {
    sphsoil_result_close(r); /* a file cut short: refused, saying so */
    return -1;
  }
  const size_t nc = sphsoil_result_series_count(r), len = sphsoil_result_series_length(r);
  int rc = 0;
  if (svc_series_alloc(s, nc, len)) {
    snprintf(err, errlen, "out of memory");
    rc = -1;
  }
  for (size_t c = 0; !rc && c < nc; c++) {
    const char *nm = sphsoil_result_series_name(r, c);
    if (set_column(s, c, nm, sphsoil_result_series_units(r, c),
                   sphsoil_result_series_description(r, c))) {
      snprintf(err, errlen, "out of memory");
      rc = -1;
    } else if (len && sphsoil_result_read_series(r, nm, s->data + c * len, len) != SPHSOIL_OK) {
      snprintf(err, errlen, "%s", sphsoil_result_errmsg(r));
      rc = -1;
    }
  }
  if (rc)
    svc_series_free(s);
  sphsoil_result_close(r);
  return rc;
}

/* {"series": [], "count": n}, the array in *arr; NULL when out of memory. */
static cJSON *list_new(size_t n, cJSON **arr)
{
  cJSON *o = cJSON_CreateObject();
  *arr = o ? cJSON_AddArrayToObject(o, "series") : NULL;
  if (!*arr || !cJSON_AddNumberToObject(o, "count", (double)n)) {
    cJSON_Delete(o);
    return NULL;
  }
  return o;
}

/* Append {"name", "units", "description"} to a.  0 or -1. */
static int list_add(cJSON *a, const char *name, const char *units, const char *descr)
{
  cJSON *e = cJSON_CreateObject();
  if (!e)
    return -1;
  if (!cJSON_AddItemToArray(a, e)) {
    cJSON_Delete(e);
    return -1;
  }
  return cJSON_AddStringToObject(e, "name", name ? name : "") &&
                 cJSON_AddStringToObject(e, "units", units ? units : "") &&
                 cJSON_AddStringToObject(e, "description", descr ? descr : "")
             ? 0
             : -1;
}

cJSON *svc_series_list(const svc_series *s)
{
  cJSON *a, *o = list_new(s->ncols, &a);
  for (size_t i = 0; o && i < s->ncols; i++)
    if (list_add(a, s->names[i], s->units[i], s->descriptions[i])) {
      cJSON_Delete(o);
      o = NULL;
    }
  return o;
}

cJSON *svc_series_list_result(const sphsoil_result *r)
{
  const size_t n = sphsoil_result_series_count(r);
  cJSON *a, *o = list_new(n, &a);
  for (size_t i = 0; o && i < n; i++)
    if (list_add(a, sphsoil_result_series_name(r, i), sphsoil_result_series_units(r, i),
                 sphsoil_result_series_description(r, i))) {
      cJSON_Delete(o);
      o = NULL;
    }
  return o;
}

/* A growing text buffer. */
typedef struct text_buf {
  char *s;
  size_t len, cap;
  int oom;
} text_buf;

static void tb_add(text_buf *b, const char *src, size_t n)
{
  if (b->oom)
    return;
  if (b->len + n + 1 > b->cap) {
    size_t cap = b->cap ? b->cap : 4096;
    while (cap < b->len + n + 1)
      cap *= 2;
    char *t = realloc(b->s, cap);
    if (!t) {
      b->oom = 1;
      return;
    }
    b->s = t;
    b->cap = cap;
  }
  memcpy(b->s + b->len, src, n);
  b->len += n;
  b->s[b->len] = '\0';
}

static void tb_json_string(text_buf *b, const char *s)
{
  tb_add(b, "\"", 1);
  for (; *s; s++) {
    const unsigned char ch = (unsigned char)*s;
    char esc[8];
    if (ch == '"' || ch == '\\') {
      esc[0] = '\\';
      esc[1] = (char)ch;
      tb_add(b, esc, 2);
    } else if (ch < 0x20) {
      snprintf(esc, sizeof esc, "\\u%04x", ch);
      tb_add(b, esc, 6);
    } else {
      tb_add(b, s, 1);
    }
  }
  tb_add(b, "\"", 1);
}

/* The shortest decimal that reads back as exactly v (JSON has no NaN or
 * infinity: null).  cJSON's printer is not used for the series because
 * it accepts a round trip within an epsilon, and the series must equal
 * the file's bit for bit. */
static void tb_number(text_buf *b, double v)
{
  char num[32];
  if (!isfinite(v)) {
    tb_add(b, "null", 4);
    return;
  }
  int n = 0;
  for (int prec = 15; prec <= 17; prec++) {
    n = snprintf(num, sizeof num, "%.*g", prec, v);
    if (strtod(num, NULL) == v)
      break;
  }
  tb_add(b, num, (size_t)n);
}

/* {"time": [...], "step": [...], ...}; NULL when out of memory. */
char *svc_series_to_json(const svc_series *s, size_t *len)
{
  text_buf b = {NULL, 0, 0, 0};
  tb_add(&b, "{", 1);
  for (size_t c = 0; c < s->ncols; c++) {
    if (c)
      tb_add(&b, ",", 1);
    tb_json_string(&b, s->names[c]);
    tb_add(&b, ":[", 2);
    for (size_t r = 0; r < s->len; r++) {
      if (r)
        tb_add(&b, ",", 1);
      tb_number(&b, s->data[c * s->len + r]);
    }
    tb_add(&b, "]", 1);
  }
  tb_add(&b, "}\n", 2);
  if (b.oom) {
    free(b.s);
    return NULL;
  }
  if (len)
    *len = b.len;
  return b.s;
}
