/*
 * case_util.c -- the pieces every phase of a case uses (lib/case_int.h):
 * a growing text buffer, JSON paths, the error list of a case handle.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "case_int.h"

/* ----------------------------------------------------------------- text */

void case_bprintf(case_buf *b, const char *fmt, ...)
{
  va_list ap;
  int r;
  if (b->nomem)
    return;
  for (;;) {
    size_t avail = b->cap - b->len;
    va_start(ap, fmt);
    r = vsnprintf(b->s ? b->s + b->len : NULL, avail, fmt, ap);
    va_end(ap);
    if (r < 0) {
      b->nomem = 1;
      return;
    }
    if ((size_t)r < avail) {
      b->len += (size_t)r;
      return;
    }
    {
      size_t nc = b->cap ? 2 * b->cap : 256;
      char *ns;
      while (nc < b->len + (size_t)r + 1)
        nc *= 2;
      ns = realloc(b->s, nc);
      if (!ns) {
        b->nomem = 1;
        return;
      }
      b->s = ns;
      b->cap = nc;
    }
  }
}

char *case_strdup(const char *s)
{
  char *d = malloc(strlen(s) + 1);
  if (d)
    strcpy(d, s);
  return d;
}

void case_copy_name(char dst[CFG_NAME_MAX], const char *src)
{
  size_t n = src ? strlen(src) : 0;
  if (n >= CFG_NAME_MAX)
    n = CFG_NAME_MAX - 1;
  if (n)
    memcpy(dst, src, n);
  dst[n] = '\0';
}

/* ---------------------------------------------------------------- paths */

void case_pathf(char *out, const char *fmt, ...)
{
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(out, CASE_PATH_LEN, fmt, ap);
  va_end(ap);
}

void case_join_key(char *out, const char *parent, const char *key)
{
  if (parent[0])
    case_pathf(out, "%s.%s", parent, key);
  else
    case_pathf(out, "%s", key);
}

void case_join_index(char *out, const char *parent, size_t i)
{
  case_pathf(out, "%s[%zu]", parent, i);
}

const char *case_json_type(const cJSON *j)
{
  if (!j)
    return "nothing";
  if (cJSON_IsNull(j))
    return "null";
  if (cJSON_IsBool(j))
    return "a boolean";
  if (cJSON_IsNumber(j))
    return "a number";
  if (cJSON_IsString(j))
    return "a string";
  if (cJSON_IsArray(j))
    return "an array";
  if (cJSON_IsObject(j))
    return "an object";
  return "an invalid value";
}

/* --------------------------------------------------------------- errors */

void case_add_error_str(case_vctx *v, const char *path, const char *msg)
{
  sphsoil_case *c = v->c;
  char *p, *m;
  if (c->nerrors == c->caperrors) {
    size_t nc = c->caperrors ? 2 * c->caperrors : 16;
    char **np = realloc(c->err_path, nc * sizeof *np), **nm;
    if (!np) {
      v->nomem = 1;
      return;
    }
    c->err_path = np;
    nm = realloc(c->err_msg, nc * sizeof *nm);
    if (!nm) {
      v->nomem = 1;
      return;
    }
    c->err_msg = nm;
    c->caperrors = nc;
  }
  p = case_strdup(path);
  m = case_strdup(msg);
  if (!p || !m) {
    free(p);
    free(m);
    v->nomem = 1;
    return;
  }
  c->err_path[c->nerrors] = p;
  c->err_msg[c->nerrors] = m;
  c->nerrors++;
}

void case_add_error(case_vctx *v, const char *path, const char *fmt, ...)
{
  char msg[CASE_MSG_LEN];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  case_add_error_str(v, path, msg);
}

int case_has_error_under(const sphsoil_case *c, const char *prefix)
{
  size_t i, lp = strlen(prefix);
  for (i = 0; i < c->nerrors; i++) {
    const char *p = c->err_path[i];
    if (strncmp(p, prefix, lp) == 0 && (p[lp] == '\0' || p[lp] == '.' || p[lp] == '['))
      return 1;
  }
  return 0;
}

void case_clear_errors(sphsoil_case *c)
{
  size_t i;
  for (i = 0; i < c->nerrors; i++) {
    free(c->err_path[i]);
    free(c->err_msg[i]);
  }
  free(c->err_path);
  free(c->err_msg);
  c->err_path = c->err_msg = NULL;
  c->nerrors = c->caperrors = 0;
}

void case_clear_results(sphsoil_case *c)
{
  case_clear_errors(c);
  free(c->errmsg_all);
  free(c->summary);
  cfg_free(c->cfg);
  c->errmsg_all = c->summary = NULL;
  c->cfg = NULL;
  c->valid = 0;
  c->nparticles = 0;
  c->est_steps = 0.0;
  c->name[0] = '\0';
}

int case_build_errmsg(sphsoil_case *c)
{
  case_buf b = {0};
  size_t i;
  for (i = 0; i < c->nerrors; i++) {
    if (c->err_path[i][0])
      case_bprintf(&b, "%s: %s\n", c->err_path[i], c->err_msg[i]);
    else
      case_bprintf(&b, "%s\n", c->err_msg[i]);
  }
  if (b.nomem) {
    free(b.s);
    return -1;
  }
  free(c->errmsg_all);
  c->errmsg_all = b.s ? b.s : case_strdup("");
  return c->errmsg_all ? 0 : -1;
}

/* A single error on a handle without a document (parse or I/O failure). */
sphsoil_status case_set_single_error(sphsoil_case *c, const char *msg)
{
  case_vctx v;
  case_clear_results(c);
  memset(&v, 0, sizeof v);
  v.c = c;
  case_add_error_str(&v, "", msg);
  if (v.nomem || case_build_errmsg(c) != 0)
    return SPHSOIL_ERR_NOMEM;
  return SPHSOIL_OK;
}
