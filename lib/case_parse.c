/*
 * case_parse.c -- a case from text or a file: the JSON document, or one
 * error that locates the syntax error (byte, line, column and the text
 * there); then the validation (case_run_validation).  Also the material
 * object of the material point driver (case_material_from_json).
 */
#include <ctype.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "case.h"
#include "case_int.h"

static void offset_position(const char *text, size_t off, size_t *line, size_t *col)
{
  size_t i;
  *line = 1;
  *col = 1;
  for (i = 0; i < off; i++) {
    if (text[i] == '\n') {
      (*line)++;
      *col = 1;
    } else {
      (*col)++;
    }
  }
}

static void near_text(const char *text, size_t len, size_t off, char *out, size_t outlen)
{
  size_t i, k = 0;
  for (i = off; i < len && k + 1 < outlen && k < 24; i++) {
    char ch = text[i];
    out[k++] =
        (ch == '\n' || ch == '\r' || ch == '\t') ? ' ' : (isprint((unsigned char)ch) ? ch : '?');
  }
  out[k] = '\0';
}

static sphsoil_case *case_alloc(void)
{
  return calloc(1, sizeof(sphsoil_case));
}

/* Parse json into c->doc or record the syntax error. */
static sphsoil_status parse_into(sphsoil_case *c, const char *json, size_t len)
{
  const char *end = NULL;
  cJSON *doc;
  size_t i;
  char msg[CASE_MSG_LEN];

  for (i = 0; i < len && (isspace((unsigned char)json[i]) || json[i] == '\0'); i++)
    ;
  if (i == len)
    return case_set_single_error(c, "malformed JSON: the text is empty");
  doc = cJSON_ParseWithLengthOpts(json, len, &end, 0);
  if (!doc) {
    size_t off = end && end >= json && end <= json + len ? (size_t)(end - json) : 0, line, col;
    char near[32];
    offset_position(json, off, &line, &col);
    near_text(json, len, off, near, sizeof near);
    if (!near[0])
      snprintf(msg, sizeof msg,
               "malformed JSON at byte %zu (line %zu, column %zu): unexpected end of the text", off,
               line, col);
    else
      snprintf(msg, sizeof msg, "malformed JSON at byte %zu (line %zu, column %zu), near '%s'", off,
               line, col, near);
    return case_set_single_error(c, msg);
  }
  {
    size_t off = (size_t)(end - json);
    for (i = off; i < len && (isspace((unsigned char)json[i]) || json[i] == '\0'); i++)
      ;
    if (i < len) {
      size_t line, col;
      char near[32];
      cJSON_Delete(doc);
      offset_position(json, i, &line, &col);
      near_text(json, len, i, near, sizeof near);
      snprintf(msg, sizeof msg,
               "malformed JSON at byte %zu (line %zu, column %zu): text after the end of the "
               "document, near '%s'",
               i, line, col, near);
      return case_set_single_error(c, msg);
    }
  }
  if (!cJSON_IsObject(doc)) {
    snprintf(msg, sizeof msg, "the case must be a JSON object, got %s", case_json_type(doc));
    cJSON_Delete(doc);
    return case_set_single_error(c, msg);
  }
  c->doc = doc;
  return SPHSOIL_OK;
}

/* Read a whole file.  Returns 0, or -1 with a message in msg ("" when out
 * of memory). */
static int read_text_file(const char *path, char **text, size_t *len, char *msg, size_t msglen)
{
  FILE *f = fopen(path, "rb");
  char *buf = NULL;
  size_t n = 0, cap = 0;
  msg[0] = '\0';
  *text = NULL;
  *len = 0;
  if (!f) {
    char eb[128] = "";
    int e = errno;
    if (strerror_r(e, eb, sizeof eb) != 0)
      snprintf(eb, sizeof eb, "error %d", e);
    snprintf(msg, msglen, "cannot read '%s': %s", path, eb);
    return -1;
  }
  for (;;) {
    size_t got;
    if (cap - n < 4096) {
      size_t nc = cap ? 2 * cap : 16384;
      char *nb = realloc(buf, nc);
      if (!nb) {
        free(buf);
        fclose(f);
        return -1;
      }
      buf = nb;
      cap = nc;
    }
    got = fread(buf + n, 1, cap - n - 1, f);
    n += got;
    if (got == 0)
      break;
  }
  if (ferror(f)) {
    snprintf(msg, msglen, "cannot read '%s': read error", path);
    free(buf);
    fclose(f);
    return -1;
  }
  fclose(f);
  buf[n] = '\0';
  *text = buf;
  *len = n;
  return 0;
}

sphsoil_status sphsoil_case_from_json(const char *json, size_t len, const char *base_dir,
                                      sphsoil_case **out)
{
  sphsoil_case *c;
  sphsoil_status st;
  if (!out)
    return SPHSOIL_ERR_ARG;
  *out = NULL;
  if (!json)
    return SPHSOIL_ERR_ARG;
  c = case_alloc();
  if (!c)
    return SPHSOIL_ERR_NOMEM;
  if (base_dir && !(c->base_dir = case_strdup(base_dir))) {
    sphsoil_case_destroy(c);
    return SPHSOIL_ERR_NOMEM;
  }
  st = parse_into(c, json, len);
  if (st == SPHSOIL_OK)
    st = c->doc ? case_run_validation(c) : SPHSOIL_ERR_CASE;
  if (st == SPHSOIL_ERR_NOMEM) {
    sphsoil_case_destroy(c);
    return st;
  }
  *out = c;
  return st;
}

sphsoil_status sphsoil_case_from_file(const char *path, sphsoil_case **out)
{
  sphsoil_case *c;
  sphsoil_status st;
  char *text = NULL;
  size_t len = 0;
  const char *slash;
  char msg[CASE_MSG_LEN];
  if (!out)
    return SPHSOIL_ERR_ARG;
  *out = NULL;
  if (!path)
    return SPHSOIL_ERR_ARG;
  c = case_alloc();
  if (!c)
    return SPHSOIL_ERR_NOMEM;
  slash = strrchr(path, '/');
  if (slash) {
    size_t l = slash == path ? 1 : (size_t)(slash - path);
    c->base_dir = malloc(l + 1);
    if (!c->base_dir) {
      sphsoil_case_destroy(c);
      return SPHSOIL_ERR_NOMEM;
    }
    memcpy(c->base_dir, path, l);
    c->base_dir[l] = '\0';
  }
  if (read_text_file(path, &text, &len, msg, sizeof msg) != 0) {
    if (!msg[0]) {
      sphsoil_case_destroy(c);
      return SPHSOIL_ERR_NOMEM;
    }
    if (case_set_single_error(c, msg) != SPHSOIL_OK) {
      sphsoil_case_destroy(c);
      return SPHSOIL_ERR_NOMEM;
    }
    *out = c;
    return SPHSOIL_ERR_IO;
  }
  st = parse_into(c, text, len);
  free(text);
  if (st == SPHSOIL_OK)
    st = c->doc ? case_run_validation(c) : SPHSOIL_ERR_CASE;
  if (st == SPHSOIL_ERR_NOMEM) {
    sphsoil_case_destroy(c);
    return st;
  }
  *out = c;
  return st;
}

sphsoil_status sphsoil_case_new(sphsoil_case **out)
{
  sphsoil_case *c;
  sphsoil_status st;
  if (!out)
    return SPHSOIL_ERR_ARG;
  *out = NULL;
  c = case_alloc();
  if (!c)
    return SPHSOIL_ERR_NOMEM;
  c->doc = cJSON_CreateObject();
  if (!c->doc) {
    free(c);
    return SPHSOIL_ERR_NOMEM;
  }
  st = case_run_validation(c); /* lists what is required */
  if (st == SPHSOIL_ERR_NOMEM) {
    sphsoil_case_destroy(c);
    return st;
  }
  *out = c;
  return SPHSOIL_OK;
}

int case_material_from_json(const char *json, cfg_material *m, char *err, size_t errlen)
{
  sphsoil_case tmp;
  case_vctx v;
  cJSON *doc, *eff;
  const char *end = NULL;
  int rc = 0;

  if (err && errlen)
    err[0] = '\0';
  if (!json || !m)
    return -1;
  memset(m, 0, sizeof *m);
  memset(&tmp, 0, sizeof tmp);
  memset(&v, 0, sizeof v);
  v.c = &tmp;
  v.material_only = 1;
  doc = cJSON_ParseWithOpts(json, &end, 1);
  if (!cJSON_IsObject(doc)) {
    if (err) {
      if (!doc) {
        size_t off = end ? (size_t)(end - json) : 0, line, col;
        offset_position(json, off, &line, &col);
        snprintf(err, errlen, "malformed JSON at byte %zu (line %zu, column %zu)", off, line, col);
      } else {
        snprintf(err, errlen, "the material must be a JSON object, got %s", case_json_type(doc));
      }
    }
    cJSON_Delete(doc);
    return -1;
  }
  eff = cJSON_CreateObject();
  if (!eff) {
    cJSON_Delete(doc);
    if (err)
      snprintf(err, errlen, "out of memory");
    return -1;
  }
  v.stack[0] = eff;
  case_walk(&v, doc, eff, "materials[]");
  if (!v.nomem)
    case_compile_material(&v, eff, "", m);
  if (v.nomem || tmp.nerrors > 0) {
    rc = -1;
    cfg_material_clear(m);
    if (err) {
      if (v.nomem)
        snprintf(err, errlen, "out of memory");
      else if (case_build_errmsg(&tmp) == 0) {
        size_t l = strlen(tmp.errmsg_all);
        if (l && tmp.errmsg_all[l - 1] == '\n')
          tmp.errmsg_all[l - 1] = '\0';
        snprintf(err, errlen, "%s", tmp.errmsg_all);
      } else {
        snprintf(err, errlen, "out of memory");
      }
    }
  }
  case_clear_errors(&tmp);
  free(tmp.errmsg_all);
  cJSON_Delete(eff);
  cJSON_Delete(doc);
  return rc;
}
