/*
 * case.c -- JSON cases: parsing, validation against the schema table
 * (lib/schema.c), defaults, the effective JSON, and compilation into a
 * cfg_case (lib/config.h).
 *
 * Validation runs in three passes, each collecting every error it finds:
 *  1. the schema walk: unknown and duplicate keys, types, ranges, missing
 *     required keys, keys not allowed by a sibling's value; it builds the
 *     effective document (validated values plus defaults, in table order);
 *  2. compilation of the effective document into a cfg_case with the rules
 *     that involve several keys (unique names, references, psi <= phi,
 *     c_r <= c, simple polygons, increasing record times, ...);
 *  3. geometry and time step: empty bodies, overlapping bodies, the
 *     periodic domain and the stable time step, for the parts of the case
 *     that passed 1 and 2 (an error in a body's shape skips the geometric
 *     checks that would only repeat it).
 * Every error is a (path, rule) pair; the path is that of the user's
 * document ("materials[1].poisson", "" for the document itself).
 */
#include "case.h"

#include <cjson/cJSON.h>
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "geometry.h"
#include "records.h"
#include "schema.h"

#define PATH_LEN 512
#define MSG_LEN 512
#define MAX_DEPTH 16
#define DEG2RAD (3.14159265358979323846 / 180.0)

/* ---------------------------------------------------------------- text */

typedef struct sbuf {
  char *s;
  size_t len, cap;
  int nomem;
} sbuf;

#ifdef __GNUC__
__attribute__((format(printf, 2, 3)))
#endif
static void
sb_printf(sbuf *b, const char *fmt, ...)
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

static char *dup_str(const char *s)
{
  char *d = malloc(strlen(s) + 1);
  if (d)
    strcpy(d, s);
  return d;
}

static void copy_name(char dst[CFG_NAME_MAX], const char *src)
{
  size_t n = src ? strlen(src) : 0;
  if (n >= CFG_NAME_MAX)
    n = CFG_NAME_MAX - 1;
  if (n)
    memcpy(dst, src, n);
  dst[n] = '\0';
}

/* snprintf into a PATH_LEN buffer; paths longer than that are cut. */
#ifdef __GNUC__
__attribute__((format(printf, 2, 3)))
#endif
static void
pathf(char *out, const char *fmt, ...)
{
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(out, PATH_LEN, fmt, ap);
  va_end(ap);
}

static void join_key(char *out, const char *parent, const char *key)
{
  if (parent[0])
    pathf(out, "%s.%s", parent, key);
  else
    pathf(out, "%s", key);
}

static void join_index(char *out, const char *parent, size_t i)
{
  pathf(out, "%s[%zu]", parent, i);
}

static const char *json_type_name(const cJSON *j)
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

/* Levenshtein distance, capped (the names compared are short). */
static size_t edit_distance(const char *a, const char *b)
{
  size_t la = strlen(a), lb = strlen(b), i, j;
  size_t row[64], prev;
  if (la >= 63 || lb >= 63)
    return 99;
  for (j = 0; j <= lb; j++)
    row[j] = j;
  for (i = 1; i <= la; i++) {
    prev = row[0];
    row[0] = i;
    for (j = 1; j <= lb; j++) {
      size_t cur = row[j];
      size_t best = prev + (a[i - 1] != b[j - 1]);
      if (row[j] + 1 < best)
        best = row[j] + 1;
      if (row[j - 1] + 1 < best)
        best = row[j - 1] + 1;
      row[j] = best;
      prev = cur;
    }
  }
  return row[lb];
}

/* ------------------------------------------------------------ errors */

typedef struct vctx {
  sphsoil_case *c;
  int nomem;
  const char *base_dir;
  int material_only;       /* case_material_from_json: the name is optional */
  cJSON *stack[MAX_DEPTH]; /* effective objects from the root down */
} vctx;

static void add_error_str(vctx *v, const char *path, const char *msg)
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
  p = dup_str(path);
  m = dup_str(msg);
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

#ifdef __GNUC__
__attribute__((format(printf, 3, 4)))
#endif
static void
add_error(vctx *v, const char *path, const char *fmt, ...)
{
  char msg[MSG_LEN];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  add_error_str(v, path, msg);
}

/* Is there an error at prefix or below it? */
static int has_error_under(const sphsoil_case *c, const char *prefix)
{
  size_t i, lp = strlen(prefix);
  for (i = 0; i < c->nerrors; i++) {
    const char *p = c->err_path[i];
    if (strncmp(p, prefix, lp) == 0 && (p[lp] == '\0' || p[lp] == '.' || p[lp] == '['))
      return 1;
  }
  return 0;
}

static void clear_errors(sphsoil_case *c)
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

/* ------------------------------------------------------- schema walk */

/* 1 true, 0 false, -1 unknown (the sibling it depends on is invalid). */
static int eval_when(const char *when, const cJSON *user, const cJSON *eff)
{
  const char *eq;
  char key[64];
  const cJSON *sib;
  if (!when)
    return 1;
  if (when[0] == '!')
    return cJSON_GetObjectItemCaseSensitive(user, when + 1) == NULL;
  eq = strchr(when, '=');
  if (!eq)
    return cJSON_GetObjectItemCaseSensitive(user, when) != NULL;
  snprintf(key, sizeof key, "%.*s", (int)(eq - when), when);
  sib = cJSON_GetObjectItemCaseSensitive(eff, key);
  if (!cJSON_IsString(sib))
    return -1;
  return schema_enum_index(eq + 1, sib->valuestring) >= 0;
}

static void not_used_message(char *msg, size_t len, const char *when, const cJSON *eff)
{
  const char *eq = strchr(when, '=');
  if (when[0] == '!')
    snprintf(msg, len, "not allowed together with '%s'", when + 1);
  else if (!eq)
    snprintf(msg, len, "only allowed together with '%s'", when);
  else {
    char key[64];
    const cJSON *sib;
    snprintf(key, sizeof key, "%.*s", (int)(eq - when), when);
    sib = cJSON_GetObjectItemCaseSensitive(eff, key);
    snprintf(msg, len, "not used by %s '%s'", key, cJSON_IsString(sib) ? sib->valuestring : "?");
  }
}

static void range_message(const schema_key *k, double x, char *msg, size_t len)
{
  char range[64];
  schema_range_text(k, range, sizeof range);
  if (k->lo_kind != SCHEMA_UNBOUNDED && k->hi_kind != SCHEMA_UNBOUNDED && k->lo == k->hi)
    snprintf(msg, len, "must be %s, got %.10g", range, x);
  else if (k->lo_kind != SCHEMA_UNBOUNDED && k->hi_kind != SCHEMA_UNBOUNDED)
    snprintf(msg, len, "must be in %s, got %.10g", range, x);
  else
    snprintf(msg, len, "must be %s, got %.10g", range, x);
}

static int in_range(const schema_key *k, double x)
{
  if (k->lo_kind == SCHEMA_CLOSED && !(x >= k->lo))
    return 0;
  if (k->lo_kind == SCHEMA_OPEN && !(x > k->lo))
    return 0;
  if (k->hi_kind == SCHEMA_CLOSED && !(x <= k->hi))
    return 0;
  if (k->hi_kind == SCHEMA_OPEN && !(x < k->hi))
    return 0;
  return 1;
}

static void add_item(vctx *v, cJSON *obj, const char *key, cJSON *item)
{
  if (!item || !cJSON_AddItemToObject(obj, key, item)) {
    cJSON_Delete(item);
    v->nomem = 1;
  }
}

static int is_name(const char *s)
{
  size_t n = strlen(s), i;
  if (n == 0 || n >= CFG_NAME_MAX)
    return 0;
  for (i = 0; i < n; i++)
    if (!isalnum((unsigned char)s[i]) && s[i] != '_' && s[i] != '.' && s[i] != '-')
      return 0;
  return 1;
}

/* A [x, y]-style array of n finite numbers; element errors name path[i]. */
static int check_numbers(vctx *v, const cJSON *a, size_t n, const char *path, int report)
{
  size_t i = 0;
  const cJSON *e;
  int ok = 1;
  if (!cJSON_IsArray(a) || (size_t)cJSON_GetArraySize(a) != n) {
    if (report) {
      if (cJSON_IsArray(a))
        add_error(v, path, "must be an array of %zu numbers, got %d", n, cJSON_GetArraySize(a));
      else
        add_error(v, path, "must be an array of %zu numbers, got %s", n, json_type_name(a));
    }
    return 0;
  }
  cJSON_ArrayForEach(e, a)
  {
    if (!cJSON_IsNumber(e) || !isfinite(e->valuedouble)) {
      if (report) {
        char p[PATH_LEN];
        join_index(p, path, i);
        if (cJSON_IsNumber(e))
          add_error(v, p, "must be a finite number");
        else
          add_error(v, p, "must be a number, got %s", json_type_name(e));
      }
      ok = 0;
    }
    i++;
  }
  return ok;
}

static void walk_object(vctx *v, const cJSON *user, cJSON *eff, const char *pat, const char *path,
                        int depth, long index);

static const cJSON *resolve_ref(vctx *v, const cJSON *eff, const char *ref, int depth)
{
  if (ref[0] == '/') {
    const cJSON *node = v->stack[0];
    char part[64];
    const char *p = ref + 1;
    while (node && *p) {
      const char *dot = strchr(p, '.');
      size_t l = dot ? (size_t)(dot - p) : strlen(p);
      snprintf(part, sizeof part, "%.*s", (int)l, p);
      node = cJSON_GetObjectItemCaseSensitive(node, part);
      p += l + (dot ? 1 : 0);
    }
    return node;
  }
  if (strncmp(ref, "../", 3) == 0)
    return depth >= 1 ? cJSON_GetObjectItemCaseSensitive(v->stack[depth - 1], ref + 3) : NULL;
  return cJSON_GetObjectItemCaseSensitive(eff, ref);
}

static void fill_default(vctx *v, const schema_key *k, cJSON *eff, const char *key, const char *pat,
                         const char *path, int depth, long index)
{
  if (k->presence == SCHEMA_DEFAULT) {
    if (k->type == SCHEMA_OBJECT) {
      cJSON *child = cJSON_CreateObject();
      add_item(v, eff, key, child);
      if (!v->nomem && depth + 1 < MAX_DEPTH) {
        v->stack[depth + 1] = child;
        walk_object(v, NULL, child, pat, path, depth + 1, -1);
      }
    } else {
      add_item(v, eff, key, cJSON_Parse(k->def));
    }
  } else if (k->presence == SCHEMA_COMPUTED) {
    if (k->op == SCHEMA_OP_INDEX_NAME) {
      char name[CFG_NAME_MAX];
      snprintf(name, sizeof name, "%s%ld", k->def, index);
      add_item(v, eff, key, cJSON_CreateString(name));
    } else {
      const cJSON *ref = resolve_ref(v, eff, k->def, depth);
      double x;
      if (!cJSON_IsNumber(ref))
        return; /* the key it derives from is invalid: already reported */
      x = ref->valuedouble;
      if (k->op == SCHEMA_OP_MUL)
        x *= k->factor;
      else if (k->op == SCHEMA_OP_DIV)
        x = k->factor / x;
      else if (k->op == SCHEMA_OP_SQUARE)
        x = x * x;
      add_item(v, eff, key, cJSON_CreateNumber(x));
    }
  }
}

/* Validate the user's value uv of key k; add what is valid to eff. */
static void check_value(vctx *v, const schema_key *k, const cJSON *uv, cJSON *eff, const char *key,
                        const char *pat, const char *path, int depth)
{
  char msg[MSG_LEN];
  switch (k->type) {
  case SCHEMA_NUMBER:
  case SCHEMA_INTEGER:
    if (!cJSON_IsNumber(uv)) {
      add_error(v, path, "must be %s, got %s",
                k->type == SCHEMA_INTEGER ? "an integer" : "a number", json_type_name(uv));
      return;
    }
    if (!isfinite(uv->valuedouble)) {
      add_error(v, path, "must be a finite number");
      return;
    }
    if (k->type == SCHEMA_INTEGER && uv->valuedouble != floor(uv->valuedouble)) {
      add_error(v, path, "must be an integer, got %.10g", uv->valuedouble);
      return;
    }
    if (!in_range(k, uv->valuedouble)) {
      range_message(k, uv->valuedouble, msg, sizeof msg);
      add_error_str(v, path, msg);
      return;
    }
    add_item(v, eff, key, cJSON_CreateNumber(uv->valuedouble));
    return;
  case SCHEMA_STRING:
    if (!cJSON_IsString(uv)) {
      add_error(v, path, "must be a string, got %s", json_type_name(uv));
      return;
    }
    if (k->len && strlen(uv->valuestring) > k->len) {
      add_error(v, path, "must be at most %zu characters, got %zu", k->len,
                strlen(uv->valuestring));
      return;
    }
    add_item(v, eff, key, cJSON_CreateString(uv->valuestring));
    return;
  case SCHEMA_NAME:
    if (!cJSON_IsString(uv)) {
      add_error(v, path, "must be a string, got %s", json_type_name(uv));
      return;
    }
    if (!is_name(uv->valuestring)) {
      add_error(v, path, "must be 1 to %d characters from A-Z a-z 0-9 _ . -, got '%.80s'",
                CFG_NAME_MAX - 1, uv->valuestring);
      return;
    }
    add_item(v, eff, key, cJSON_CreateString(uv->valuestring));
    return;
  case SCHEMA_BOOL:
    if (!cJSON_IsBool(uv)) {
      add_error(v, path, "must be true or false, got %s", json_type_name(uv));
      return;
    }
    add_item(v, eff, key, cJSON_CreateBool(cJSON_IsTrue(uv)));
    return;
  case SCHEMA_ENUM: {
    sbuf b = {0};
    const char *p = k->values;
    const char *best = NULL;
    size_t bestd = 3, bestl = 0;
    if (cJSON_IsString(uv) && schema_enum_index(k->values, uv->valuestring) >= 0) {
      add_item(v, eff, key, cJSON_CreateString(uv->valuestring));
      return;
    }
    sb_printf(&b, "must be one of");
    while (p) {
      const char *bar = strchr(p, '|');
      size_t lv = bar ? (size_t)(bar - p) : strlen(p);
      sb_printf(&b, "%s '%.*s'", p == k->values ? "" : ",", (int)lv, p);
      if (cJSON_IsString(uv)) {
        char cand[64];
        size_t d;
        snprintf(cand, sizeof cand, "%.*s", (int)lv, p);
        d = edit_distance(cand, uv->valuestring);
        if (d < bestd) {
          bestd = d;
          best = p;
          bestl = lv;
        }
      }
      p = bar ? bar + 1 : NULL;
    }
    if (cJSON_IsString(uv))
      sb_printf(&b, ", got '%.80s'", uv->valuestring);
    else
      sb_printf(&b, ", got %s", json_type_name(uv));
    if (best)
      sb_printf(&b, " (did you mean '%.*s'?)", (int)bestl, best);
    if (b.nomem)
      v->nomem = 1;
    else
      add_error_str(v, path, b.s);
    free(b.s);
    return;
  }
  case SCHEMA_VECTOR:
    if (check_numbers(v, uv, k->len, path, 1))
      add_item(v, eff, key, cJSON_Duplicate(uv, 1));
    return;
  case SCHEMA_POINTS: {
    const cJSON *e;
    size_t i = 0;
    int ok = 1;
    if (!cJSON_IsArray(uv)) {
      add_error(v, path, "must be an array of [x, y] pairs, got %s", json_type_name(uv));
      return;
    }
    if ((size_t)cJSON_GetArraySize(uv) < k->len) {
      add_error(v, path, "needs at least %zu points, got %d", k->len, cJSON_GetArraySize(uv));
      ok = 0;
    }
    cJSON_ArrayForEach(e, uv)
    {
      char p[PATH_LEN];
      join_index(p, path, i);
      if (!check_numbers(v, e, 2, p, 0)) {
        add_error(v, p, "must be a pair [x, y] of finite numbers, got %s",
                  cJSON_IsArray(e) ? "another array" : json_type_name(e));
        ok = 0;
      }
      i++;
    }
    if (ok)
      add_item(v, eff, key, cJSON_Duplicate(uv, 1));
    return;
  }
  case SCHEMA_OBJECT: {
    cJSON *child;
    if (!cJSON_IsObject(uv)) {
      add_error(v, path, "must be an object, got %s", json_type_name(uv));
      return;
    }
    child = cJSON_CreateObject();
    add_item(v, eff, key, child);
    if (v->nomem || depth + 1 >= MAX_DEPTH)
      return;
    v->stack[depth + 1] = child;
    walk_object(v, uv, child, pat, path, depth + 1, -1);
    return;
  }
  case SCHEMA_ARRAY: {
    cJSON *arr;
    const cJSON *e;
    size_t i = 0;
    char epat[PATH_LEN];
    if (!cJSON_IsArray(uv)) {
      add_error(v, path, "must be an array of objects, got %s", json_type_name(uv));
      return;
    }
    if ((size_t)cJSON_GetArraySize(uv) < k->len)
      add_error(v, path, "needs at least %zu entr%s, got %d", k->len, k->len == 1 ? "y" : "ies",
                cJSON_GetArraySize(uv));
    arr = cJSON_CreateArray();
    add_item(v, eff, key, arr);
    if (v->nomem || depth + 1 >= MAX_DEPTH)
      return;
    pathf(epat, "%s[]", pat);
    cJSON_ArrayForEach(e, uv)
    {
      char p[PATH_LEN];
      cJSON *child;
      join_index(p, path, i);
      if (!cJSON_IsObject(e)) {
        add_error(v, p, "must be an object, got %s", json_type_name(e));
        /* a placeholder keeps the indices of the effective array aligned */
        if (!cJSON_AddItemToArray(arr, cJSON_CreateNull()))
          v->nomem = 1;
      } else {
        child = cJSON_CreateObject();
        if (!child || !cJSON_AddItemToArray(arr, child)) {
          cJSON_Delete(child);
          v->nomem = 1;
          return;
        }
        v->stack[depth + 1] = child;
        walk_object(v, e, child, epat, p, depth + 1, (long)i);
      }
      i++;
    }
    return;
  }
  }
}

static void report_unknown(vctx *v, const char *pat, const char *key, const char *path)
{
  size_t n, i, bestd = 3, lp = strlen(pat);
  const schema_key *keys = schema_keys(&n);
  const char *best = NULL;
  for (i = 0; i < n; i++) {
    const char *kp = keys[i].path;
    if (schema_parent_len(kp) == lp && strncmp(kp, pat, lp) == 0) {
      size_t d = edit_distance(schema_last(kp), key);
      if (d < bestd) {
        bestd = d;
        best = schema_last(kp);
      }
    }
  }
  if (best)
    add_error(v, path, "unknown key '%.80s' (did you mean '%s'?)", key, best);
  else
    add_error(v, path, "unknown key '%.80s'", key);
}

static void walk_object(vctx *v, const cJSON *user, cJSON *eff, const char *pat, const char *path,
                        int depth, long index)
{
  size_t n, i, lp = strlen(pat);
  const schema_key *keys = schema_keys(&n);
  const cJSON *m;

  if (user) {
    for (m = user->child; m && !v->nomem; m = m->next) {
      char cpat[PATH_LEN], cpath[PATH_LEN];
      const cJSON *o;
      const char *key = m->string ? m->string : "";
      join_key(cpath, path, key);
      for (o = user->child; o != m; o = o->next)
        if (o->string && strcmp(o->string, key) == 0)
          break;
      if (o != m) {
        add_error(v, cpath, "duplicate key '%.80s'", key);
        continue;
      }
      join_key(cpat, pat, key);
      if (strpbrk(key, ".[]") || key[0] == '\0' || schema_find(cpat) < 0)
        report_unknown(v, pat, key, cpath);
    }
  }

  for (i = 0; i < n && !v->nomem; i++) {
    const schema_key *k = &keys[i], *app = NULL, *first_false = NULL;
    const char *key;
    const cJSON *uv;
    char cpat[PATH_LEN], cpath[PATH_LEN];
    size_t j;
    int unknown = 0;

    if (schema_parent_len(k->path) != lp || strncmp(k->path, pat, lp) != 0 ||
        (lp == 0 && (strchr(k->path, '.') || strchr(k->path, '['))))
      continue;
    if (schema_find(k->path) != (int)i)
      continue; /* an alternative of a key already processed */
    key = schema_last(k->path);
    uv = user ? cJSON_GetObjectItemCaseSensitive(user, key) : NULL;
    join_key(cpath, path, key);
    pathf(cpat, "%s", k->path);

    for (j = i; j < n; j++) {
      int r;
      if (strcmp(keys[j].path, k->path) != 0)
        continue;
      r = eval_when(keys[j].when, user, eff);
      if (r == 1) {
        app = &keys[j];
        break;
      }
      if (r < 0)
        unknown = 1;
      else if (!first_false)
        first_false = &keys[j];
    }
    if (!app) {
      if (uv && !unknown && first_false) {
        char msg[MSG_LEN];
        not_used_message(msg, sizeof msg, first_false->when, eff);
        add_error_str(v, cpath, msg);
      }
      continue;
    }
    if (!uv) {
      if (app->presence == SCHEMA_REQUIRED) {
        if (!(v->material_only && strcmp(app->path, "materials[].name") == 0))
          add_error(v, cpath, "missing required key '%s'", key);
      } else {
        fill_default(v, app, eff, key, cpat, cpath, depth, index);
      }
      continue;
    }
    check_value(v, app, uv, eff, key, cpat, cpath, depth);
  }
}

/* ------------------------------------------------- effective access */

static const cJSON *get(const cJSON *o, const char *key)
{
  return o ? cJSON_GetObjectItemCaseSensitive(o, key) : NULL;
}

static double num(const cJSON *o, const char *key, double dflt)
{
  const cJSON *j = get(o, key);
  return cJSON_IsNumber(j) ? j->valuedouble : dflt;
}

static int has_num(const cJSON *o, const char *key)
{
  return cJSON_IsNumber(get(o, key));
}

static const char *str(const cJSON *o, const char *key)
{
  const cJSON *j = get(o, key);
  return cJSON_IsString(j) ? j->valuestring : NULL;
}

static int boolean(const cJSON *o, const char *key, int dflt)
{
  const cJSON *j = get(o, key);
  return cJSON_IsBool(j) ? cJSON_IsTrue(j) : dflt;
}

static void vec(const cJSON *o, const char *key, double *out, size_t n)
{
  const cJSON *a = get(o, key);
  size_t i;
  for (i = 0; i < n; i++) {
    const cJSON *e = cJSON_IsArray(a) ? cJSON_GetArrayItem(a, (int)i) : NULL;
    out[i] = cJSON_IsNumber(e) ? e->valuedouble : 0.0;
  }
}

/* Enum value by its position in the schema's value list of that path. */
static int enum_of(const cJSON *o, const char *key, const char *pattern, int dflt)
{
  const char *s = str(o, key);
  int idx = schema_find(pattern), r;
  if (!s || idx < 0)
    return dflt;
  r = schema_enum_index(schema_keys(NULL)[idx].values, s);
  return r >= 0 ? r : dflt;
}

/* Points array [[x, y], ...] into a malloc'd 2n array (NULL if empty). */
static double *points_of(vctx *v, const cJSON *o, const char *key, size_t *n)
{
  const cJSON *a = get(o, key), *e;
  double *p;
  size_t i = 0;
  *n = 0;
  if (!cJSON_IsArray(a) || cJSON_GetArraySize(a) == 0)
    return NULL;
  p = malloc(2 * (size_t)cJSON_GetArraySize(a) * sizeof *p);
  if (!p) {
    v->nomem = 1;
    return NULL;
  }
  cJSON_ArrayForEach(e, a)
  {
    const cJSON *x = cJSON_GetArrayItem(e, 0), *y = cJSON_GetArrayItem(e, 1);
    p[2 * i] = cJSON_IsNumber(x) ? x->valuedouble : 0.0;
    p[2 * i + 1] = cJSON_IsNumber(y) ? y->valuedouble : 0.0;
    i++;
  }
  *n = i;
  return p;
}

static const cJSON *array_item(const cJSON *arr, size_t i)
{
  const cJSON *e = cJSON_GetArrayItem(arr, (int)i);
  return cJSON_IsObject(e) ? e : NULL;
}

/* ---------------------------------------------------------- compile */

static void sub_path(char *out, const char *base, const char *key)
{
  join_key(out, base, key);
}

static void compile_material(vctx *v, const cJSON *m, const char *path, cfg_material *out)
{
  char p[PATH_LEN];
  memset(out, 0, sizeof *out);
  copy_name(out->name, str(m, "name"));
  out->model = (cfg_model)enum_of(m, "model", "materials[].model", MODEL_ELASTIC);
  out->density = num(m, "density", 0.0);
  out->young = num(m, "young", 0.0);
  out->poisson = num(m, "poisson", 0.0);
  out->k0 = num(m, "k0", -1.0);
  out->tensile_strength = -1.0;
  out->integration = INTEGRATION_RETURN_MAPPING;
  if (out->model == MODEL_ELASTIC)
    return;
  out->cohesion = num(m, "cohesion", 0.0);
  out->friction_angle = num(m, "friction_angle", 0.0);
  out->dilatancy_angle = num(m, "dilatancy_angle", 0.0);
  out->residual_cohesion = num(m, "residual_cohesion", out->cohesion);
  out->softening_strain = num(m, "softening_strain", 0.0);
  out->softening_reference_dx = num(m, "softening_reference_dx", 0.0);
  out->tensile_strength = num(m, "tensile_strength", -1.0);
  out->integration = (cfg_integration)enum_of(m, "integration", "materials[].integration", 0);

  if (has_num(m, "dilatancy_angle") && has_num(m, "friction_angle") &&
      out->dilatancy_angle > out->friction_angle) {
    sub_path(p, path, "dilatancy_angle");
    add_error(v, p, "must be <= friction_angle (psi > phi: %.10g > %.10g deg)",
              out->dilatancy_angle, out->friction_angle);
  }
  if (has_num(m, "residual_cohesion") && has_num(m, "cohesion") &&
      out->residual_cohesion > out->cohesion) {
    sub_path(p, path, "residual_cohesion");
    add_error(v, p, "must be <= cohesion (%.10g Pa), got %.10g", out->cohesion,
              out->residual_cohesion);
  }
  if (has_num(m, "cohesion") && has_num(m, "friction_angle") && out->cohesion == 0.0 &&
      out->friction_angle == 0.0) {
    sub_path(p, path, "cohesion");
    add_error(v, p, "cohesion and friction_angle are both 0: the material has no strength");
  }
}

static void compile_lattice(const cJSON *root, cfg_case *cfg)
{
  const cJSON *lat = get(root, "lattice"), *nm = get(root, "numerics");
  const cJSON *dom = get(root, "domain"), *is = get(root, "initial_stress");
  const cJSON *visc = get(nm, "viscosity"), *as = get(nm, "artificial_stress");
  cfg->schema_version = (int)num(root, "schema_version", 0);
  copy_name(cfg->name, str(root, "name"));
  cfg->dx = num(lat, "dx", 0.0);
  vec(lat, "offset", cfg->offset, 2);
  cfg->h_over_dx = num(lat, "h_over_dx", 1.5);
  cfg->kernel = (cfg_kernel)enum_of(root, "kernel", "kernel", 0);
  cfg->density = (cfg_density)enum_of(nm, "density", "numerics.density", 0);
  cfg->visc_zeta = num(visc, "zeta", 1.0);
  cfg->visc_eta = num(visc, "eta", 1.0);
  cfg->visc_theta = num(visc, "theta", 10.0);
  cfg->art_stress = num(as, "epsilon", 0.0);
  cfg->art_stress_n = num(as, "n", 4.0);
  cfg->gradient_correction = boolean(nm, "gradient_correction", 1);
  cfg->hourglass = num(nm, "hourglass", 1.0);
  cfg->cfl = num(nm, "cfl", 0.2);
  cfg->dt = num(nm, "dt", 0.0);
  cfg->max_speed_factor = num(nm, "max_speed_factor", 1.0);
  cfg->periodic_x = cJSON_IsArray(get(dom, "periodic_x"));
  vec(dom, "periodic_x", cfg->period, 2);
  cfg->has_bounds = cJSON_IsArray(get(dom, "bounds"));
  vec(dom, "bounds", cfg->bounds, 4);
  cfg->initial_stress = (cfg_initial_stress)enum_of(is, "type", "initial_stress.type", 0);
  vec(is, "gravity", cfg->initial_stress_gravity, 2);
  cfg->frames_float32 = boolean(get(root, "output"), "float32", 0);
}

static void check_domain(vctx *v, const cfg_case *cfg)
{
  if (cfg->periodic_x && !(cfg->period[1] > cfg->period[0]))
    add_error(v, "domain.periodic_x", "must be [xmin, xmax] with xmax > xmin, got [%.10g, %.10g]",
              cfg->period[0], cfg->period[1]);
  if (cfg->has_bounds && !(cfg->bounds[2] > cfg->bounds[0] && cfg->bounds[3] > cfg->bounds[1]))
    add_error(v, "domain.bounds",
              "must be [xmin, ymin, xmax, ymax] with xmax > xmin and ymax > ymin, got "
              "[%.10g, %.10g, %.10g, %.10g]",
              cfg->bounds[0], cfg->bounds[1], cfg->bounds[2], cfg->bounds[3]);
}

static double orient(const double *a, const double *b, const double *c)
{
  return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

static int on_segment(const double *a, const double *b, const double *p)
{
  return fmin(a[0], b[0]) <= p[0] && p[0] <= fmax(a[0], b[0]) && fmin(a[1], b[1]) <= p[1] &&
         p[1] <= fmax(a[1], b[1]);
}

static int segments_meet(const double *p1, const double *p2, const double *p3, const double *p4)
{
  double d1 = orient(p3, p4, p1), d2 = orient(p3, p4, p2);
  double d3 = orient(p1, p2, p3), d4 = orient(p1, p2, p4);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0)))
    return 1;
  if (d1 == 0 && on_segment(p3, p4, p1))
    return 1;
  if (d2 == 0 && on_segment(p3, p4, p2))
    return 1;
  if (d3 == 0 && on_segment(p1, p2, p3))
    return 1;
  if (d4 == 0 && on_segment(p1, p2, p4))
    return 1;
  return 0;
}

/* A simple polygon: no repeated consecutive vertex, no two edges meeting
 * except neighbours at their shared vertex, non-zero area. */
static void check_polygon(vctx *v, const double *vt, size_t n, const char *path)
{
  size_t i, j;
  double area = 0.0;
  char p[PATH_LEN];
  for (i = 0; i < n; i++) {
    size_t prev = (i + n - 1) % n;
    if (vt[2 * i] == vt[2 * prev] && vt[2 * i + 1] == vt[2 * prev + 1]) {
      join_index(p, path, i);
      if (i == 0)
        add_error(v, p, "the last vertex repeats the first (polygons close by themselves)");
      else
        add_error(v, p, "repeats the previous vertex");
      return;
    }
  }
  for (i = 0; i < n; i++) {
    const double *a = vt + 2 * i, *b = vt + 2 * ((i + 1) % n);
    area += a[0] * b[1] - b[0] * a[1];
    for (j = i + 1; j < n; j++) {
      const double *c = vt + 2 * j, *d = vt + 2 * ((j + 1) % n);
      int adjacent = (j == i + 1) || ((j + 1) % n == i);
      if (adjacent) {
        /* neighbours share one vertex; they must not fold back on each other */
        const double *shared = (j == i + 1) ? b : a;
        const double *u = (j == i + 1) ? a : b, *w = (j == i + 1) ? d : c;
        if (orient(shared, u, w) == 0.0 &&
            (u[0] - shared[0]) * (w[0] - shared[0]) + (u[1] - shared[1]) * (w[1] - shared[1]) >
                0.0) {
          add_error(v, path,
                    "edges vertices[%zu]-vertices[%zu] and vertices[%zu]-vertices[%zu] "
                    "overlap: the polygon must be simple",
                    i, (i + 1) % n, j, (j + 1) % n);
          return;
        }
        continue;
      }
      if (segments_meet(a, b, c, d)) {
        add_error(v, path,
                  "edges vertices[%zu]-vertices[%zu] and vertices[%zu]-vertices[%zu] intersect: "
                  "the polygon must be simple",
                  i, (i + 1) % n, j, (j + 1) % n);
        return;
      }
    }
  }
  if (area == 0.0)
    add_error(v, path, "the polygon has zero area");
}

static int find_name_in(const cJSON *arr, const char *name, size_t *idx)
{
  size_t i, n = (size_t)cJSON_GetArraySize(arr);
  for (i = 0; i < n; i++) {
    const char *s = str(array_item(arr, i), "name");
    if (s && strcmp(s, name) == 0) {
      *idx = i;
      return 1;
    }
  }
  return 0;
}

/* Names of arr[i] unique: report later duplicates. */
static void check_unique(vctx *v, const cJSON *arr, const char *what)
{
  size_t i, j, n = (size_t)cJSON_GetArraySize(arr);
  for (i = 0; i < n; i++) {
    const char *a = str(array_item(arr, i), "name");
    if (!a)
      continue;
    for (j = 0; j < i; j++) {
      const char *b = str(array_item(arr, j), "name");
      if (b && strcmp(a, b) == 0) {
        char p[PATH_LEN];
        pathf(p, "%s[%zu].name", what, i);
        add_error(v, p, "duplicate name '%s' (also %s[%zu].name): names must be unique", a, what,
                  j);
        break;
      }
    }
  }
}

static void list_names(sbuf *b, const cJSON *arr)
{
  size_t i, n = (size_t)cJSON_GetArraySize(arr);
  int first = 1;
  for (i = 0; i < n; i++) {
    const char *s = str(array_item(arr, i), "name");
    if (s) {
      sb_printf(b, "%s'%s'", first ? "" : ", ", s);
      first = 0;
    }
  }
  if (first)
    sb_printf(b, "none");
}

static void missing_reference(vctx *v, const char *path, const char *what, const char *name,
                              const cJSON *arr)
{
  sbuf b = {0};
  sb_printf(&b, "no %s named '%s' (%ss: ", what, name, what);
  list_names(&b, arr);
  sb_printf(&b, ")");
  if (b.nomem)
    v->nomem = 1;
  else
    add_error_str(v, path, b.s);
  free(b.s);
}

static void compile_body(vctx *v, const cJSON *root, const cJSON *b, size_t ib, cfg_body *out,
                         int *shape_ok)
{
  char path[PATH_LEN], p[PATH_LEN];
  const cJSON *shape = get(b, "shape"), *motion = get(b, "motion");
  const cJSON *prof = get(b, "initial_velocity_profile");
  const char *mat = str(b, "material");
  size_t im, k;
  double xmin = 0.0;

  pathf(path, "bodies[%zu]", ib);
  memset(out, 0, sizeof *out);
  out->material = -1;
  copy_name(out->name, str(b, "name"));
  if (mat) {
    if (find_name_in(get(root, "materials"), mat, &im))
      out->material = (int)im;
    else {
      sub_path(p, path, "material");
      missing_reference(v, p, "material", mat, get(root, "materials"));
    }
  }
  out->kind = (cfg_kind)enum_of(b, "kind", "bodies[].kind", KIND_SOIL);
  out->constraint = (cfg_constraint)enum_of(b, "constraint", "bodies[].constraint", 0);
  out->shape = (cfg_shape_type)enum_of(shape, "type", "bodies[].shape.type", 0);
  vec(b, "initial_velocity", out->initial_velocity, 2);

  pathf(p, "%s.shape", path);
  *shape_ok = cJSON_IsObject(shape) && str(shape, "type") && !has_error_under(v->c, p);
  switch (out->shape) {
  case SHAPE_RECTANGLE: {
    double lo[2], hi[2];
    vec(shape, "min", lo, 2);
    vec(shape, "max", hi, 2);
    out->rect[0] = lo[0];
    out->rect[1] = lo[1];
    out->rect[2] = hi[0];
    out->rect[3] = hi[1];
    xmin = lo[0];
    if (*shape_ok && !(hi[0] > lo[0] && hi[1] > lo[1])) {
      pathf(p, "%s.shape.max", path);
      add_error(v, p, "must be > min in x and y: got max [%.10g, %.10g], min [%.10g, %.10g]", hi[0],
                hi[1], lo[0], lo[1]);
      *shape_ok = 0;
    }
    break;
  }
  case SHAPE_POLYGON:
    out->vert = points_of(v, shape, "vertices", &out->nvert);
    for (k = 0; k < out->nvert; k++)
      xmin = k == 0 ? out->vert[0] : fmin(xmin, out->vert[2 * k]);
    if (*shape_ok) {
      size_t before = v->c->nerrors;
      pathf(p, "%s.shape.vertices", path);
      check_polygon(v, out->vert, out->nvert, p);
      if (v->c->nerrors != before)
        *shape_ok = 0;
    }
    break;
  case SHAPE_POINTS:
    out->points = points_of(v, shape, "points", &out->npoints);
    out->particle_volume = num(shape, "volume", 0.0);
    for (k = 0; k < out->npoints; k++)
      xmin = k == 0 ? out->points[0] : fmin(xmin, out->points[2 * k]);
    break;
  }

  if (cJSON_IsObject(prof)) {
    out->profile = 1;
    out->profile_length = num(prof, "length", 0.0);
    out->profile_k = num(prof, "k", 0.0);
    out->profile_amplitude = num(prof, "amplitude", 0.0);
    out->profile_x0 = xmin;
  }
  if (cJSON_IsObject(motion)) {
    out->motion = (cfg_motion_type)enum_of(motion, "type", "bodies[].motion.type", 0);
    vec(motion, "velocity", out->velocity, 2);
    vec(motion, "amplitude", out->amplitude, 2);
    out->frequency = num(motion, "frequency", 0.0);
    out->phase = num(motion, "phase", 0.0) * DEG2RAD;
    vec(motion, "center", out->center, 2);
    out->omega = num(motion, "omega", 0.0);
  }
}

static char *resolve_file(vctx *v, const char *file)
{
  sbuf b = {0};
  if (file[0] == '/' || !v->base_dir || !v->base_dir[0])
    sb_printf(&b, "%s", file);
  else
    sb_printf(&b, "%s/%s", v->base_dir, file);
  if (b.nomem) {
    v->nomem = 1;
    free(b.s);
    return NULL;
  }
  return b.s;
}

static void compile_accel(vctx *v, const cJSON *a, const char *path, int is_base, cfg_accel *out)
{
  const char *pattern = is_base ? "stages[].base_acceleration.type" : "stages[].acceleration.type";
  const cJSON *rec = get(a, "record");
  double scale = num(a, "scale", 1.0);
  char p[PATH_LEN];

  memset(out, 0, sizeof *out);
  out->type = (cfg_accel_type)enum_of(a, "type", pattern, ACCEL_NONE);
  out->scale = 1.0;
  out->start = num(a, "start", 0.0);
  out->baseline_correct = is_base ? boolean(a, "baseline_correction", 1) : 0;
  /* The scale is folded into constant and sinusoid histories, so that the
   * cfg scale only ever multiplies records. */
  out->value = num(a, "value", 0.0) * scale;
  out->amplitude = num(a, "amplitude", 0.0) * scale;
  out->frequency = num(a, "frequency", 0.0);
  out->phase = num(a, "phase", 0.0) * DEG2RAD;
  if (out->type != ACCEL_RECORD || !cJSON_IsObject(rec))
    return;
  out->scale = scale;
  {
    const char *units = str(rec, "units");
    const double factor = (units && strcmp(units, "g") == 0) ? REC_G : 1.0;
    const char *file = str(rec, "file");
    pathf(p, "%s.record", path);
    if (has_error_under(v->c, p))
      return;
    if (file) {
      char err[MSG_LEN];
      char *full = resolve_file(v, file);
      const char *fmt = str(rec, "format");
      rec_format rf = (fmt && strcmp(fmt, "at2") == 0) ? REC_AT2 : REC_TWO_COLUMN;
      if (!full)
        return;
      pathf(p, "%s.record.file", path);
      if (rec_read_file(full, rf, factor, &out->record, err, sizeof err) != 0)
        add_error_str(v, p, err);
      free(full);
    } else {
      size_t n, i, bad;
      double *pts = points_of(v, rec, "points", &n);
      if (!pts)
        return;
      out->record.t = malloc(n * sizeof(double));
      out->record.v = malloc(n * sizeof(double));
      if (!out->record.t || !out->record.v) {
        free(pts);
        rec_free(&out->record);
        v->nomem = 1;
        return;
      }
      out->record.n = n;
      for (i = 0; i < n; i++) {
        out->record.t[i] = pts[2 * i];
        out->record.v[i] = factor * pts[2 * i + 1];
      }
      free(pts);
      bad = rec_first_nonincreasing(&out->record);
      if (bad) {
        pathf(p, "%s.record.points[%zu]", path, bad);
        add_error(v, p, "record times must increase: %.10g s after %.10g s", out->record.t[bad],
                  out->record.t[bad - 1]);
      }
    }
  }
}

static void compile_stage(vctx *v, const cJSON *s, size_t is, cfg_stage *out)
{
  char path[PATH_LEN], p[PATH_LEN];
  const cJSON *damp = get(s, "damping"), *until = get(s, "until"), *outp = get(s, "output");
  pathf(path, "stages[%zu]", is);
  memset(out, 0, sizeof *out);
  copy_name(out->name, str(s, "name"));
  out->duration = num(s, "duration", 0.0);
  vec(s, "gravity", out->gravity, 2);
  out->ramp = num(s, "ramp", 0.0);
  if (has_num(s, "ramp") && has_num(s, "duration") && out->ramp > out->duration) {
    pathf(p, "%s.ramp", path);
    add_error(v, p, "must be <= duration (%.10g s), got %.10g", out->duration, out->ramp);
  }
  pathf(p, "%s.acceleration", path);
  compile_accel(v, get(s, "acceleration"), p, 0, &out->body_accel);
  pathf(p, "%s.base_acceleration", path);
  compile_accel(v, get(s, "base_acceleration"), p, 1, &out->base_accel);
  out->damping = (cfg_damping)enum_of(damp, "type", "stages[].damping.type", 0);
  out->damping_coefficient = num(damp, "coefficient", 0.0);
  out->ke_tolerance = num(until, "kinetic_energy_ratio", 0.0);
  out->min_duration = num(until, "min_duration", 0.0);
  out->reset_displacement = boolean(s, "reset_displacement", 0);
  out->output_interval = num(outp, "frame_interval", 0.0);
  out->series_interval = num(outp, "series_interval", 0.0);

  if (has_num(until, "min_duration") && has_num(s, "duration") &&
      out->min_duration > out->duration) {
    pathf(p, "%s.until.min_duration", path);
    add_error(v, p, "must be <= duration (%.10g s), got %.10g", out->duration, out->min_duration);
  }
  if (has_num(outp, "frame_interval") && has_num(outp, "series_interval") &&
      out->series_interval > out->output_interval) {
    pathf(p, "%s.output.series_interval", path);
    add_error(v, p, "must be <= frame_interval (%.10g s), got %.10g", out->output_interval,
              out->series_interval);
  }
}

static const char *const builtin_series[] = {"time",
                                             "step",
                                             "dt",
                                             "stage",
                                             "kinetic_energy",
                                             "strain_energy",
                                             "external_work",
                                             "boundary_work",
                                             "viscous_dissipation",
                                             "plastic_dissipation",
                                             "damping_dissipation",
                                             "energy_error"};

static void compile_monitor(vctx *v, const cJSON *root, const cJSON *m, size_t imon,
                            cfg_monitor *out)
{
  char path[PATH_LEN], p[PATH_LEN];
  const char *body = str(m, "body"), *comp = str(m, "component");
  size_t ib, k;
  pathf(path, "monitors[%zu]", imon);
  memset(out, 0, sizeof *out);
  copy_name(out->name, str(m, "name"));
  for (k = 0; k < sizeof builtin_series / sizeof builtin_series[0]; k++)
    if (strcmp(out->name, builtin_series[k]) == 0) {
      sub_path(p, path, "name");
      add_error(v, p, "'%s' is a built-in series name; choose another", out->name);
    }
  out->type = (cfg_monitor_type)enum_of(m, "type", "monitors[].type", 0);
  out->body = -1;
  if (body) {
    if (find_name_in(get(root, "bodies"), body, &ib))
      out->body = (int)ib;
    else {
      sub_path(p, path, "body");
      missing_reference(v, p, "body", body, get(root, "bodies"));
    }
  }
  out->component = comp && strcmp(comp, "y") == 0 ? 1 : 0;
  vec(m, "point", out->point, 2);
  out->scale = num(m, "scale", 1.0);
  out->width = num(m, "width", 1.0);
}

/* Estimated initial time step: the fixed dt, or cfl h / c_max. */
static double estimate_dt(const cfg_case *cfg)
{
  double cmax = 0.0;
  size_t i;
  if (cfg->dt > 0.0)
    return cfg->dt;
  for (i = 0; i < cfg->nmaterials; i++)
    cmax = fmax(cmax, cfg_wave_speed(&cfg->materials[i]));
  if (!(cmax > 0.0))
    return 0.0;
  return cfg->cfl * cfg_smoothing_length(cfg) / cmax;
}

/* Geometry checks; sets *count to the particles when every body could be
 * filled. */
static void check_geometry(vctx *v, const cfg_case *cfg, const int *shape_ok, size_t *count)
{
  size_t ib;
  int all_ok = !has_error_under(v->c, "lattice") && cfg->nbodies > 0;
  const int domain_ok = !has_error_under(v->c, "domain");
  char p[PATH_LEN];
  geom_particles g;

  *count = 0;
  if (cfg->periodic_x && domain_ok && !has_error_under(v->c, "lattice")) {
    const double support = 2.0 * cfg_smoothing_length(cfg);
    const double period = cfg->period[1] - cfg->period[0];
    const double cells = period / cfg->dx;
    if (period < 3.0 * support)
      add_error(v, "domain.periodic_x",
                "the period %.10g m must be >= 3 support radii (3 x 2h = %.10g m)", period,
                3.0 * support);
    /* otherwise the lattice does not continue across the seam: a gap or
     * a squeeze of particles there */
    if (fabs(cells - floor(cells + 0.5)) > 1e-6 * fmax(1.0, cells))
      add_error(v, "domain.periodic_x",
                "the period %.10g m must be a whole number of lattice spacings (dx = %.10g m, "
                "period / dx = %.10g)",
                period, cfg->dx, cells);
  }
  for (ib = 0; ib < cfg->nbodies; ib++) {
    size_t n;
    if (!shape_ok[ib] || has_error_under(v->c, "lattice")) {
      all_ok = 0;
      continue;
    }
    n = geom_count_body(cfg, ib);
    pathf(p, "bodies[%zu].shape", ib);
    if (n == SIZE_MAX) {
      add_error(v, p, "body '%s' needs more than %d lattice nodes at dx = %.10g m",
                cfg->bodies[ib].name, GEOM_MAX_NODES, cfg->dx);
      all_ok = 0;
    } else if (n == 0) {
      add_error(v, p,
                "empty geometry: body '%s' holds no lattice node (dx = %.10g m, offset "
                "[%.10g, %.10g]); enlarge it or move the lattice offset",
                cfg->bodies[ib].name, cfg->dx, cfg->offset[0], cfg->offset[1]);
      all_ok = 0;
    }
  }
  if (!all_ok)
    return;
  if (geom_fill(cfg, 0, &g, NULL, 0) != 0) {
    v->nomem = 1;
    return;
  }
  *count = g.n;

  if (cfg->periodic_x && domain_ok) {
    size_t k;
    int reported_body = -1;
    for (k = 0; k < g.n; k++) {
      double x = g.pos[2 * k];
      if ((x < cfg->period[0] || x >= cfg->period[1]) && g.body[k] != reported_body) {
        reported_body = g.body[k];
        pathf(p, "bodies[%d]", g.body[k]);
        add_error(v, p,
                  "body '%s': particle at (%.10g, %.10g) lies outside the periodic domain "
                  "[%.10g, %.10g)",
                  cfg->bodies[g.body[k]].name, x, g.pos[2 * k + 1], cfg->period[0], cfg->period[1]);
      }
    }
  }
  if (cfg->has_bounds && domain_ok) {
    size_t k;
    int reported_body = -1;
    for (k = 0; k < g.n; k++) {
      double x = g.pos[2 * k], y = g.pos[2 * k + 1];
      if ((x < cfg->bounds[0] || x > cfg->bounds[2] || y < cfg->bounds[1] || y > cfg->bounds[3]) &&
          g.body[k] != reported_body) {
        reported_body = g.body[k];
        pathf(p, "bodies[%d]", g.body[k]);
        add_error(v, p, "body '%s': particle at (%.10g, %.10g) lies outside domain.bounds",
                  cfg->bodies[g.body[k]].name, x, y);
      }
    }
  }
  {
    size_t a = 0, b = 0;
    int r = geom_find_overlap(cfg, &g, &a, &b);
    if (r < 0)
      v->nomem = 1;
    else if (r == 1) {
      int ba = g.body[a], bb = g.body[b];
      pathf(p, "bodies[%d]", bb);
      add_error(v, p,
                "body '%s' overlaps body '%s' (bodies[%d]): particles at (%.10g, %.10g) and "
                "(%.10g, %.10g) are closer than dx / 2 = %.10g m",
                cfg->bodies[bb].name, cfg->bodies[ba].name, ba, g.pos[2 * b], g.pos[2 * b + 1],
                g.pos[2 * a], g.pos[2 * a + 1], 0.5 * cfg->dx);
    }
  }
  geom_free(&g);
}

static void check_dt(vctx *v, const cfg_case *cfg)
{
  double limit;
  if (!(cfg->dt > 0.0) || has_error_under(v->c, "materials") || has_error_under(v->c, "lattice") ||
      has_error_under(v->c, "numerics") || cfg->nmaterials == 0)
    return;
  limit = cfg_stable_dt(cfg);
  if (cfg->dt > limit) {
    double cmax = 0.0;
    size_t i;
    for (i = 0; i < cfg->nmaterials; i++)
      cmax = fmax(cmax, cfg_wave_speed(&cfg->materials[i]));
    add_error(v, "numerics.dt",
              "must be <= the stable limit %.6g s (%.2g h / c_max with h = %.6g m, c_max = "
              "%.6g m/s), got %.6g s",
              limit, CFG_CFL_MAX, cfg_smoothing_length(cfg), cmax, cfg->dt);
  }
}

/* Compile the effective document root into a new cfg (never NULL unless
 * out of memory); the cross-key rules report into v. */
static cfg_case *compile_case(vctx *v, const cJSON *root, size_t *count)
{
  cfg_case *cfg = calloc(1, sizeof *cfg);
  const cJSON *mats = get(root, "materials"), *bodies = get(root, "bodies");
  const cJSON *stages = get(root, "stages"), *mons = get(root, "monitors");
  int *shape_ok = NULL;
  size_t i, n;
  *count = 0;
  if (!cfg) {
    v->nomem = 1;
    return NULL;
  }
  compile_lattice(root, cfg);
  cfg->description = dup_str(str(root, "description") ? str(root, "description") : "");
  if (!cfg->description)
    v->nomem = 1;
  check_domain(v, cfg);

  n = cJSON_IsArray(mats) ? (size_t)cJSON_GetArraySize(mats) : 0;
  check_unique(v, mats, "materials");
  if (n) {
    cfg->materials = calloc(n, sizeof *cfg->materials);
    if (!cfg->materials)
      goto nomem;
    cfg->nmaterials = n;
    for (i = 0; i < n; i++) {
      char p[PATH_LEN];
      pathf(p, "materials[%zu]", i);
      compile_material(v, array_item(mats, i), p, &cfg->materials[i]);
    }
  }

  n = cJSON_IsArray(bodies) ? (size_t)cJSON_GetArraySize(bodies) : 0;
  check_unique(v, bodies, "bodies");
  if (n) {
    cfg->bodies = calloc(n, sizeof *cfg->bodies);
    shape_ok = calloc(n, sizeof *shape_ok);
    if (!cfg->bodies || !shape_ok)
      goto nomem;
    cfg->nbodies = n;
    for (i = 0; i < n; i++) {
      const cJSON *b = array_item(bodies, i);
      if (b)
        compile_body(v, root, b, i, &cfg->bodies[i], &shape_ok[i]);
      else
        cfg->bodies[i].material = -1;
    }
  }

  n = cJSON_IsArray(stages) ? (size_t)cJSON_GetArraySize(stages) : 0;
  check_unique(v, stages, "stages");
  if (n) {
    cfg->stages = calloc(n, sizeof *cfg->stages);
    if (!cfg->stages)
      goto nomem;
    cfg->nstages = n;
    for (i = 0; i < n; i++)
      compile_stage(v, array_item(stages, i), i, &cfg->stages[i]);
  }

  n = cJSON_IsArray(mons) ? (size_t)cJSON_GetArraySize(mons) : 0;
  check_unique(v, mons, "monitors");
  if (n) {
    cfg->monitors = calloc(n, sizeof *cfg->monitors);
    if (!cfg->monitors)
      goto nomem;
    cfg->nmonitors = n;
    for (i = 0; i < n; i++)
      compile_monitor(v, root, array_item(mons, i), i, &cfg->monitors[i]);
  }

  if (!v->nomem)
    check_geometry(v, cfg, shape_ok, count);
  check_dt(v, cfg);
  free(shape_ok);
  return cfg;
nomem:
  v->nomem = 1;
  free(shape_ok);
  return cfg;
}

/* ---------------------------------------------------------- summary */

static const char *enum_name(const char *pattern, int idx, char *buf, size_t len)
{
  int k = schema_find(pattern), i = 0;
  const char *p;
  buf[0] = '\0';
  if (k < 0)
    return buf;
  p = schema_keys(NULL)[k].values;
  while (p && i < idx) {
    p = strchr(p, '|');
    if (p)
      p++;
    i++;
  }
  if (p) {
    const char *bar = strchr(p, '|');
    snprintf(buf, len, "%.*s", (int)(bar ? (size_t)(bar - p) : strlen(p)), p);
  }
  return buf;
}

static void accel_text(sbuf *b, const cfg_accel *a)
{
  switch (a->type) {
  case ACCEL_NONE: sb_printf(b, "none"); break;
  case ACCEL_CONSTANT: sb_printf(b, "constant %.6g m/s^2", a->value); break;
  case ACCEL_SINUSOID:
    sb_printf(b, "sinusoid %.6g m/s^2 at %.6g Hz", a->amplitude, a->frequency);
    break;
  case ACCEL_RECORD:
    sb_printf(b, "record of %zu points (%.6g s), scale %.6g", a->record.n,
              a->record.n ? a->record.t[a->record.n - 1] - a->record.t[0] : 0.0, a->scale);
    break;
  }
  if (a->type != ACCEL_NONE && a->start > 0.0)
    sb_printf(b, " from %.6g s", a->start);
}

static char *make_summary(const cfg_case *cfg, size_t nparticles, double est_steps)
{
  sbuf b = {0};
  size_t i;
  char e1[32], e2[32];
  double cmax = 0.0;
  sb_printf(&b, "case %s: %zu particles in %zu bodies\n", cfg->name, nparticles, cfg->nbodies);
  for (i = 0; i < cfg->nbodies; i++) {
    const cfg_body *bd = &cfg->bodies[i];
    sb_printf(&b, "  body %s: %s, material %s, %zu particles\n", bd->name,
              enum_name("bodies[].kind", bd->kind, e1, sizeof e1),
              bd->material >= 0 ? cfg->materials[bd->material].name : "?", geom_count_body(cfg, i));
  }
  for (i = 0; i < cfg->nmaterials; i++) {
    const cfg_material *m = &cfg->materials[i];
    cmax = fmax(cmax, cfg_wave_speed(m));
    sb_printf(&b, "  material %s: %s, E = %.6g Pa, nu = %.6g, rho = %.6g kg/m^3", m->name,
              enum_name("materials[].model", m->model, e1, sizeof e1), m->young, m->poisson,
              m->density);
    if (m->model != MODEL_ELASTIC)
      sb_printf(&b, ", c = %.6g Pa, phi = %.6g deg, psi = %.6g deg", m->cohesion, m->friction_angle,
                m->dilatancy_angle);
    sb_printf(&b, ", P-wave speed %.6g m/s\n", cfg_wave_speed(m));
  }
  sb_printf(&b, "  h = %.6g m (%.6g dx, dx = %.6g m), kernel %s, density %s\n",
            cfg_smoothing_length(cfg), cfg->h_over_dx, cfg->dx,
            enum_name("kernel", cfg->kernel, e1, sizeof e1),
            enum_name("numerics.density", cfg->density, e2, sizeof e2));
  if (cfg->dt > 0.0)
    sb_printf(&b, "  dt = %.6g s (fixed; stable limit %.6g s)\n", cfg->dt, cfg_stable_dt(cfg));
  else
    sb_printf(&b, "  dt = %.6g s (CFL estimate %.6g h / c_max, c_max = %.6g m/s)\n",
              estimate_dt(cfg), cfg->cfl, cmax);
  for (i = 0; i < cfg->nstages; i++) {
    const cfg_stage *s = &cfg->stages[i];
    sb_printf(&b, "  stage %s: %.6g s, gravity [%.6g, %.6g], acceleration ", s->name, s->duration,
              s->gravity[0], s->gravity[1]);
    accel_text(&b, &s->body_accel);
    sb_printf(&b, ", base ");
    accel_text(&b, &s->base_accel);
    sb_printf(&b, ", damping %s", enum_name("stages[].damping.type", s->damping, e1, sizeof e1));
    if (s->ke_tolerance > 0.0)
      sb_printf(&b, ", until KE < %.3g peak", s->ke_tolerance);
    sb_printf(&b, "\n");
  }
  sb_printf(&b, "  end time %.6g s, estimated steps %.0f\n", cfg_end_time(cfg), est_steps);
  if (b.nomem) {
    free(b.s);
    return NULL;
  }
  return b.s;
}

/* ------------------------------------------------------- validation */

static void clear_results(sphsoil_case *c)
{
  clear_errors(c);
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

static int build_errmsg(sphsoil_case *c)
{
  sbuf b = {0};
  size_t i;
  for (i = 0; i < c->nerrors; i++) {
    if (c->err_path[i][0])
      sb_printf(&b, "%s: %s\n", c->err_path[i], c->err_msg[i]);
    else
      sb_printf(&b, "%s\n", c->err_msg[i]);
  }
  if (b.nomem) {
    free(b.s);
    return -1;
  }
  free(c->errmsg_all);
  c->errmsg_all = b.s ? b.s : dup_str("");
  return c->errmsg_all ? 0 : -1;
}

/* Validate c->doc (not NULL). */
static sphsoil_status run_validation(sphsoil_case *c)
{
  vctx v;
  cJSON *eff;
  cfg_case *cfg = NULL;
  size_t count = 0;
  const cJSON *doc = c->doc;

  clear_results(c);
  memset(&v, 0, sizeof v);
  v.c = c;
  v.base_dir = c->base_dir;
  eff = cJSON_CreateObject();
  if (!eff)
    return SPHSOIL_ERR_NOMEM;
  v.stack[0] = eff;
  walk_object(&v, doc, eff, "", "", 0, -1);
  if (cJSON_IsString(cJSON_GetObjectItemCaseSensitive(eff, "name")))
    copy_name(c->name, cJSON_GetObjectItemCaseSensitive(eff, "name")->valuestring);
  if (!v.nomem)
    cfg = compile_case(&v, eff, &count);
  if (!v.nomem && c->nerrors == 0) {
    char *text = cJSON_Print(eff);
    if (!text || !(cfg->effective_json = dup_str(text)))
      v.nomem = 1;
    cJSON_free(text);
  }
  cJSON_Delete(eff);
  if (v.nomem) {
    cfg_free(cfg);
    clear_results(c);
    return SPHSOIL_ERR_NOMEM;
  }
  if (c->nerrors > 0) {
    cfg_free(cfg);
    return build_errmsg(c) == 0 ? SPHSOIL_ERR_CASE : SPHSOIL_ERR_NOMEM;
  }
  c->cfg = cfg;
  c->nparticles = count;
  {
    double dt = estimate_dt(cfg);
    c->est_steps = dt > 0.0 ? ceil(cfg_end_time(cfg) / dt) : 0.0;
  }
  c->summary = make_summary(cfg, count, c->est_steps);
  if (!c->summary || build_errmsg(c) != 0) {
    clear_results(c);
    return SPHSOIL_ERR_NOMEM;
  }
  c->valid = 1;
  return SPHSOIL_OK;
}

/* A single error on a handle without a document (parse or I/O failure). */
static sphsoil_status set_single_error(sphsoil_case *c, const char *msg)
{
  vctx v;
  clear_results(c);
  memset(&v, 0, sizeof v);
  v.c = c;
  add_error_str(&v, "", msg);
  if (v.nomem || build_errmsg(c) != 0)
    return SPHSOIL_ERR_NOMEM;
  return SPHSOIL_OK;
}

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
  char msg[MSG_LEN];

  for (i = 0; i < len && (isspace((unsigned char)json[i]) || json[i] == '\0'); i++)
    ;
  if (i == len)
    return set_single_error(c, "malformed JSON: the text is empty");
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
    return set_single_error(c, msg);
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
      return set_single_error(c, msg);
    }
  }
  if (!cJSON_IsObject(doc)) {
    snprintf(msg, sizeof msg, "the case must be a JSON object, got %s", json_type_name(doc));
    cJSON_Delete(doc);
    return set_single_error(c, msg);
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

/* ----------------------------------------------------------- public */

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
  if (base_dir && !(c->base_dir = dup_str(base_dir))) {
    sphsoil_case_destroy(c);
    return SPHSOIL_ERR_NOMEM;
  }
  st = parse_into(c, json, len);
  if (st == SPHSOIL_OK)
    st = c->doc ? run_validation(c) : SPHSOIL_ERR_CASE;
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
  char msg[MSG_LEN];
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
    if (set_single_error(c, msg) != SPHSOIL_OK) {
      sphsoil_case_destroy(c);
      return SPHSOIL_ERR_NOMEM;
    }
    *out = c;
    return SPHSOIL_ERR_IO;
  }
  st = parse_into(c, text, len);
  free(text);
  if (st == SPHSOIL_OK)
    st = c->doc ? run_validation(c) : SPHSOIL_ERR_CASE;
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
  st = run_validation(c); /* lists what is required */
  if (st == SPHSOIL_ERR_NOMEM) {
    sphsoil_case_destroy(c);
    return st;
  }
  *out = c;
  return SPHSOIL_OK;
}

void sphsoil_case_destroy(sphsoil_case *c)
{
  if (!c)
    return;
  clear_results(c);
  cJSON_Delete(c->doc);
  free(c->base_dir);
  free(c);
}

/* ---- setters ---- */

typedef struct path_token {
  int is_index;
  const char *name;
  size_t len;
  size_t index;
} path_token;

#define MAX_TOKENS 32

static int tokenize_path(const char *path, path_token *t, size_t *nt)
{
  const char *p = path;
  size_t n = 0;
  if (!*p)
    return -1;
  while (*p) {
    if (n == MAX_TOKENS)
      return -1;
    if (*p == '[') {
      size_t idx = 0;
      p++;
      if (!isdigit((unsigned char)*p) || n == 0)
        return -1;
      while (isdigit((unsigned char)*p)) {
        idx = idx * 10 + (size_t)(*p - '0');
        if (idx > 100000000)
          return -1;
        p++;
      }
      if (*p != ']')
        return -1;
      p++;
      t[n].is_index = 1;
      t[n].index = idx;
      t[n].name = NULL;
      t[n].len = 0;
      n++;
      if (*p == '.') {
        p++;
        if (!*p || *p == '.' || *p == '[')
          return -1;
      } else if (*p && *p != '[') {
        return -1;
      }
    } else {
      const char *s = p;
      while (*p && *p != '.' && *p != '[' && *p != ']')
        p++;
      if (p == s || *p == ']')
        return -1;
      t[n].is_index = 0;
      t[n].name = s;
      t[n].len = (size_t)(p - s);
      n++;
      if (*p == '.') {
        p++;
        if (!*p || *p == '.' || *p == '[')
          return -1;
      }
    }
  }
  *nt = n;
  return 0;
}

/* The child of node named by token t, or NULL. */
static cJSON *token_child(cJSON *node, const path_token *t)
{
  if (t->is_index) {
    if (!cJSON_IsArray(node) || t->index >= (size_t)cJSON_GetArraySize(node))
      return NULL;
    return cJSON_GetArrayItem(node, (int)t->index);
  }
  if (!cJSON_IsObject(node))
    return NULL;
  {
    cJSON *ch;
    for (ch = node->child; ch; ch = ch->next)
      if (ch->string && strlen(ch->string) == t->len && strncmp(ch->string, t->name, t->len) == 0)
        return ch;
  }
  return NULL;
}

/* Put item under node at token t (replacing what is there). */
static int token_put(cJSON *node, const path_token *t, cJSON *item)
{
  if (t->is_index) {
    size_t size = (size_t)cJSON_GetArraySize(node);
    if (t->index == size)
      return cJSON_AddItemToArray(node, item) ? 0 : -1;
    return cJSON_ReplaceItemInArray(node, (int)t->index, item) ? 0 : -1;
  } else {
    char key[256];
    cJSON *old;
    if (t->len >= sizeof key)
      return -1;
    memcpy(key, t->name, t->len);
    key[t->len] = '\0';
    old = token_child(node, t);
    /* (cJSON_ReplaceItemViaPointer would drop the key of the new item) */
    if (old)
      return cJSON_ReplaceItemInObjectCaseSensitive(node, key, item) ? 0 : -1;
    return cJSON_AddItemToObject(node, key, item) ? 0 : -1;
  }
}

static sphsoil_status set_value(sphsoil_case *c, const char *path, cJSON *value)
{
  path_token t[MAX_TOKENS];
  size_t nt = 0, i;
  cJSON *node;
  int virt = 0;
  if (!value)
    return SPHSOIL_ERR_NOMEM; /* the cJSON constructor failed */
  if (tokenize_path(path, t, &nt) != 0 || t[0].is_index) {
    cJSON_Delete(value);
    return SPHSOIL_ERR_ARG;
  }
  for (i = 0; i < nt; i++)
    if (!t[i].is_index && t[i].len >= 256) {
      cJSON_Delete(value);
      return SPHSOIL_ERR_ARG;
    }
  /* Dry run: every index must exist or be the next one. */
  node = c->doc;
  for (i = 0; i < nt; i++) {
    cJSON *ch = NULL;
    if (virt || !node) {
      if (t[i].is_index && t[i].index != 0) {
        cJSON_Delete(value);
        return SPHSOIL_ERR_ARG;
      }
      continue;
    }
    if (t[i].is_index) {
      size_t size = cJSON_IsArray(node) ? (size_t)cJSON_GetArraySize(node) : 0;
      if (t[i].index > size) {
        cJSON_Delete(value);
        return SPHSOIL_ERR_ARG;
      }
    }
    ch = token_child(node, &t[i]);
    if (i + 1 < nt) {
      int need_array = t[i + 1].is_index;
      if (!ch || (need_array ? !cJSON_IsArray(ch) : !cJSON_IsObject(ch)))
        virt = 1;
      else
        node = ch;
    }
  }
  if (!c->doc) {
    c->doc = cJSON_CreateObject();
    if (!c->doc) {
      cJSON_Delete(value);
      return SPHSOIL_ERR_NOMEM;
    }
  }
  node = c->doc;
  for (i = 0; i + 1 < nt; i++) {
    int need_array = t[i + 1].is_index;
    cJSON *ch = token_child(node, &t[i]);
    if (!ch || (need_array ? !cJSON_IsArray(ch) : !cJSON_IsObject(ch))) {
      ch = need_array ? cJSON_CreateArray() : cJSON_CreateObject();
      if (!ch || token_put(node, &t[i], ch) != 0) {
        cJSON_Delete(ch);
        cJSON_Delete(value);
        return SPHSOIL_ERR_NOMEM;
      }
    }
    node = ch;
  }
  if (token_put(node, &t[nt - 1], value) != 0) {
    cJSON_Delete(value);
    return SPHSOIL_ERR_NOMEM;
  }
  /* Invalidate until the next validation. */
  if (set_single_error(c, "the case was changed: call sphsoil_case_validate") != SPHSOIL_OK)
    return SPHSOIL_ERR_NOMEM;
  return SPHSOIL_OK;
}

sphsoil_status sphsoil_case_set_number(sphsoil_case *c, const char *path, double value)
{
  if (!c || !path)
    return SPHSOIL_ERR_ARG;
  return set_value(c, path, cJSON_CreateNumber(value));
}

sphsoil_status sphsoil_case_set_string(sphsoil_case *c, const char *path, const char *value)
{
  if (!c || !path || !value)
    return SPHSOIL_ERR_ARG;
  return set_value(c, path, cJSON_CreateString(value));
}

sphsoil_status sphsoil_case_set_bool(sphsoil_case *c, const char *path, int value)
{
  if (!c || !path)
    return SPHSOIL_ERR_ARG;
  return set_value(c, path, cJSON_CreateBool(value != 0));
}

sphsoil_status sphsoil_case_set_array(sphsoil_case *c, const char *path, const double *values,
                                      size_t n)
{
  cJSON *a;
  size_t i;
  if (!c || !path || (n > 0 && !values) || n > 100000000)
    return SPHSOIL_ERR_ARG;
  a = cJSON_CreateArray();
  for (i = 0; a && i < n; i++) {
    cJSON *e = cJSON_CreateNumber(values[i]);
    if (!e || !cJSON_AddItemToArray(a, e)) {
      cJSON_Delete(e);
      cJSON_Delete(a);
      a = NULL;
    }
  }
  if (!a)
    return SPHSOIL_ERR_NOMEM;
  return set_value(c, path, a);
}

sphsoil_status sphsoil_case_validate(sphsoil_case *c)
{
  if (!c)
    return SPHSOIL_ERR_ARG;
  if (!c->doc)
    return SPHSOIL_ERR_CASE; /* the text did not parse: its error stays */
  return run_validation(c);
}

int sphsoil_case_is_valid(const sphsoil_case *c)
{
  return c && c->valid;
}

size_t sphsoil_case_error_count(const sphsoil_case *c)
{
  return c ? c->nerrors : 0;
}

sphsoil_status sphsoil_case_error(const sphsoil_case *c, size_t i, const char **path,
                                  const char **message)
{
  if (!c)
    return SPHSOIL_ERR_ARG;
  if (i >= c->nerrors)
    return SPHSOIL_ERR_RANGE;
  if (path)
    *path = c->err_path[i];
  if (message)
    *message = c->err_msg[i];
  return SPHSOIL_OK;
}

const char *sphsoil_case_errmsg(const sphsoil_case *c)
{
  return c && c->errmsg_all ? c->errmsg_all : "";
}

const char *sphsoil_case_effective_json(const sphsoil_case *c)
{
  return c && c->valid && c->cfg && c->cfg->effective_json ? c->cfg->effective_json : "";
}

const char *sphsoil_case_summary(const sphsoil_case *c)
{
  if (!c)
    return "";
  if (c->valid && c->summary)
    return c->summary;
  return c->errmsg_all ? c->errmsg_all : "";
}

const char *sphsoil_case_name(const sphsoil_case *c)
{
  return c ? c->name : "";
}

size_t sphsoil_case_particle_count(const sphsoil_case *c)
{
  return c && c->valid ? c->nparticles : 0;
}

double sphsoil_case_estimated_steps(const sphsoil_case *c)
{
  return c && c->valid ? c->est_steps : 0.0;
}

double sphsoil_case_end_time(const sphsoil_case *c)
{
  return c && c->valid ? cfg_end_time(c->cfg) : 0.0;
}

const char *sphsoil_case_reference_markdown(void)
{
  return schema_markdown();
}

const cfg_case *case_config(const sphsoil_case *c)
{
  return c && c->valid ? c->cfg : NULL;
}

int case_material_from_json(const char *json, cfg_material *m, char *err, size_t errlen)
{
  sphsoil_case tmp;
  vctx v;
  cJSON *doc, *eff;
  const char *end = NULL;
  int rc = 0;

  if (err && errlen)
    err[0] = '\0';
  if (!json || !m)
    return -1;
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
        snprintf(err, errlen, "the material must be a JSON object, got %s", json_type_name(doc));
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
  walk_object(&v, doc, eff, "materials[]", "", 0, -1);
  if (!v.nomem)
    compile_material(&v, eff, "", m);
  if (v.nomem || tmp.nerrors > 0) {
    rc = -1;
    if (err) {
      if (v.nomem)
        snprintf(err, errlen, "out of memory");
      else if (build_errmsg(&tmp) == 0) {
        size_t l = strlen(tmp.errmsg_all);
        if (l && tmp.errmsg_all[l - 1] == '\n')
          tmp.errmsg_all[l - 1] = '\0';
        snprintf(err, errlen, "%s", tmp.errmsg_all);
      } else {
        snprintf(err, errlen, "out of memory");
      }
    }
  }
  clear_errors(&tmp);
  free(tmp.errmsg_all);
  cJSON_Delete(eff);
  cJSON_Delete(doc);
  return rc;
}
