/*
 * case_validate.c -- the schema walk: a user's object against the entries
 * of lib/schema.c below one pattern.  It reports unknown and duplicate
 * keys, wrong types, values out of range, missing required keys and keys a
 * sibling's value does not allow, and builds the effective object (the
 * valid values, then the defaults, in table order).  Every error found is
 * reported, not only the first.
 */
#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "case_int.h"
#include "schema.h"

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

static void add_item(case_vctx *v, cJSON *obj, const char *key, cJSON *item)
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
static int check_numbers(case_vctx *v, const cJSON *a, size_t n, const char *path, int report)
{
  size_t i = 0;
  const cJSON *e;
  int ok = 1;
  if (!cJSON_IsArray(a) || (size_t)cJSON_GetArraySize(a) != n) {
    if (report) {
      if (cJSON_IsArray(a))
        case_add_error(v, path, "must be an array of %zu numbers, got %d", n,
                       cJSON_GetArraySize(a));
      else
        case_add_error(v, path, "must be an array of %zu numbers, got %s", n, case_json_type(a));
    }
    return 0;
  }
  cJSON_ArrayForEach(e, a)
  {
    if (!cJSON_IsNumber(e) || !isfinite(e->valuedouble)) {
      if (report) {
        char p[CASE_PATH_LEN];
        case_join_index(p, path, i);
        if (cJSON_IsNumber(e))
          case_add_error(v, p, "must be a finite number");
        else
          case_add_error(v, p, "must be a number, got %s", case_json_type(e));
      }
      ok = 0;
    }
    i++;
  }
  return ok;
}

/* Where a value goes: the effective parent object and the key there, the
 * value's schema pattern and user path, the depth of the parent in
 * v->stack, and for an element of an array its index (else -1). */
typedef struct slot {
  cJSON *eff;
  const char *key, *pat, *path;
  int depth;
  long index;
} slot;

static void walk_object(case_vctx *v, const cJSON *user, cJSON *eff, const char *pat,
                        const char *path, int depth, long index);

static const cJSON *resolve_ref(case_vctx *v, const cJSON *eff, const char *ref, int depth)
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

/* A child object of s->eff at s->key, walked with user's keys (user may be
 * NULL: defaults only). */
static void child_object(case_vctx *v, const cJSON *user, const slot *s)
{
  cJSON *child = cJSON_CreateObject();
  add_item(v, s->eff, s->key, child);
  if (v->nomem || s->depth + 1 >= CASE_MAX_DEPTH)
    return;
  v->stack[s->depth + 1] = child;
  walk_object(v, user, child, s->pat, s->path, s->depth + 1, -1);
}

/* The default of an absent key k. */
static void fill_default(case_vctx *v, const schema_key *k, const slot *s)
{
  if (k->presence == SCHEMA_DEFAULT) {
    if (k->type == SCHEMA_OBJECT)
      child_object(v, NULL, s);
    else
      add_item(v, s->eff, s->key, cJSON_Parse(k->def));
  } else if (k->presence == SCHEMA_COMPUTED) {
    if (k->op == SCHEMA_OP_INDEX_NAME) {
      char name[CFG_NAME_MAX];
      snprintf(name, sizeof name, "%s%ld", k->def, s->index);
      add_item(v, s->eff, s->key, cJSON_CreateString(name));
    } else {
      const cJSON *ref = resolve_ref(v, s->eff, k->def, s->depth);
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
      add_item(v, s->eff, s->key, cJSON_CreateNumber(x));
    }
  }
}

/* ---- the user's value uv of key k, one function per type; what is
 * valid goes into s->eff ---- */

static void check_number(case_vctx *v, const schema_key *k, const cJSON *uv, const slot *s)
{
  char msg[CASE_MSG_LEN];
  if (!cJSON_IsNumber(uv)) {
    case_add_error(v, s->path, "must be %s, got %s",
                   k->type == SCHEMA_INTEGER ? "an integer" : "a number", case_json_type(uv));
    return;
  }
  if (!isfinite(uv->valuedouble)) {
    case_add_error(v, s->path, "must be a finite number");
    return;
  }
  if (k->type == SCHEMA_INTEGER && uv->valuedouble != floor(uv->valuedouble)) {
    case_add_error(v, s->path, "must be an integer, got %.10g", uv->valuedouble);
    return;
  }
  if (!in_range(k, uv->valuedouble)) {
    range_message(k, uv->valuedouble, msg, sizeof msg);
    case_add_error_str(v, s->path, msg);
    return;
  }
  add_item(v, s->eff, s->key, cJSON_CreateNumber(uv->valuedouble));
}

static void check_string(case_vctx *v, const schema_key *k, const cJSON *uv, const slot *s)
{
  if (!cJSON_IsString(uv)) {
    case_add_error(v, s->path, "must be a string, got %s", case_json_type(uv));
    return;
  }
  if (k->type == SCHEMA_STRING && k->len && strlen(uv->valuestring) > k->len) {
    case_add_error(v, s->path, "must be at most %zu characters, got %zu", k->len,
                   strlen(uv->valuestring));
    return;
  }
  if (k->type == SCHEMA_NAME && !is_name(uv->valuestring)) {
    case_add_error(v, s->path, "must be 1 to %d characters from A-Z a-z 0-9 _ . -, got '%.80s'",
                   CFG_NAME_MAX - 1, uv->valuestring);
    return;
  }
  add_item(v, s->eff, s->key, cJSON_CreateString(uv->valuestring));
}

static void check_bool(case_vctx *v, const cJSON *uv, const slot *s)
{
  if (!cJSON_IsBool(uv)) {
    case_add_error(v, s->path, "must be true or false, got %s", case_json_type(uv));
    return;
  }
  add_item(v, s->eff, s->key, cJSON_CreateBool(cJSON_IsTrue(uv)));
}

/* One of k->values; otherwise the list, and the closest value when one is
 * within 2 edits. */
static void check_enum(case_vctx *v, const schema_key *k, const cJSON *uv, const slot *s)
{
  case_buf b = {0};
  const char *p = k->values;
  const char *best = NULL;
  size_t bestd = 3, bestl = 0;
  if (cJSON_IsString(uv) && schema_enum_index(k->values, uv->valuestring) >= 0) {
    add_item(v, s->eff, s->key, cJSON_CreateString(uv->valuestring));
    return;
  }
  case_bprintf(&b, "must be one of");
  while (p) {
    const char *bar = strchr(p, '|');
    size_t lv = bar ? (size_t)(bar - p) : strlen(p);
    case_bprintf(&b, "%s '%.*s'", p == k->values ? "" : ",", (int)lv, p);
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
    case_bprintf(&b, ", got '%.80s'", uv->valuestring);
  else
    case_bprintf(&b, ", got %s", case_json_type(uv));
  if (best)
    case_bprintf(&b, " (did you mean '%.*s'?)", (int)bestl, best);
  if (b.nomem)
    v->nomem = 1;
  else
    case_add_error_str(v, s->path, b.s);
  free(b.s);
}

static void check_points(case_vctx *v, const schema_key *k, const cJSON *uv, const slot *s)
{
  const cJSON *e;
  size_t i = 0;
  int ok = 1;
  if (!cJSON_IsArray(uv)) {
    case_add_error(v, s->path, "must be an array of [x, y] pairs, got %s", case_json_type(uv));
    return;
  }
  if ((size_t)cJSON_GetArraySize(uv) < k->len) {
    case_add_error(v, s->path, "needs at least %zu points, got %d", k->len, cJSON_GetArraySize(uv));
    ok = 0;
  }
  cJSON_ArrayForEach(e, uv)
  {
    char p[CASE_PATH_LEN];
    case_join_index(p, s->path, i);
    if (!check_numbers(v, e, 2, p, 0)) {
      case_add_error(v, p, "must be a pair [x, y] of finite numbers, got %s",
                     cJSON_IsArray(e) ? "another array" : case_json_type(e));
      ok = 0;
    }
    i++;
  }
  if (ok)
    add_item(v, s->eff, s->key, cJSON_Duplicate(uv, 1));
}

/* An array of objects, each walked with the pattern "pat[]"; an element
 * that is not an object gets a null placeholder, so that the indices of
 * the effective array stay those of the user's. */
static void check_array(case_vctx *v, const schema_key *k, const cJSON *uv, const slot *s)
{
  cJSON *arr;
  const cJSON *e;
  size_t i = 0;
  char epat[CASE_PATH_LEN];
  if (!cJSON_IsArray(uv)) {
    case_add_error(v, s->path, "must be an array of objects, got %s", case_json_type(uv));
    return;
  }
  if ((size_t)cJSON_GetArraySize(uv) < k->len)
    case_add_error(v, s->path, "needs at least %zu entr%s, got %d", k->len,
                   k->len == 1 ? "y" : "ies", cJSON_GetArraySize(uv));
  arr = cJSON_CreateArray();
  add_item(v, s->eff, s->key, arr);
  if (v->nomem || s->depth + 1 >= CASE_MAX_DEPTH)
    return;
  case_pathf(epat, "%s[]", s->pat);
  cJSON_ArrayForEach(e, uv)
  {
    char p[CASE_PATH_LEN];
    cJSON *child;
    case_join_index(p, s->path, i);
    if (!cJSON_IsObject(e)) {
      case_add_error(v, p, "must be an object, got %s", case_json_type(e));
      if (!cJSON_AddItemToArray(arr, cJSON_CreateNull()))
        v->nomem = 1;
    } else {
      child = cJSON_CreateObject();
      if (!child || !cJSON_AddItemToArray(arr, child)) {
        cJSON_Delete(child);
        v->nomem = 1;
        return;
      }
      v->stack[s->depth + 1] = child;
      walk_object(v, e, child, epat, p, s->depth + 1, (long)i);
    }
    i++;
  }
}

static void check_value(case_vctx *v, const schema_key *k, const cJSON *uv, const slot *s)
{
  switch (k->type) {
  case SCHEMA_NUMBER:
  case SCHEMA_INTEGER: check_number(v, k, uv, s); return;
  case SCHEMA_STRING:
  case SCHEMA_NAME: check_string(v, k, uv, s); return;
  case SCHEMA_BOOL: check_bool(v, uv, s); return;
  case SCHEMA_ENUM: check_enum(v, k, uv, s); return;
  case SCHEMA_VECTOR:
    if (check_numbers(v, uv, k->len, s->path, 1))
      add_item(v, s->eff, s->key, cJSON_Duplicate(uv, 1));
    return;
  case SCHEMA_POINTS: check_points(v, k, uv, s); return;
  case SCHEMA_OBJECT:
    if (!cJSON_IsObject(uv))
      case_add_error(v, s->path, "must be an object, got %s", case_json_type(uv));
    else
      child_object(v, uv, s);
    return;
  case SCHEMA_ARRAY: check_array(v, k, uv, s); return;
  }
}

/* ---- the keys of one object ---- */

static void report_unknown(case_vctx *v, const char *pat, const char *key, const char *path)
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
    case_add_error(v, path, "unknown key '%.80s' (did you mean '%s'?)", key, best);
  else
    case_add_error(v, path, "unknown key '%.80s'", key);
}

/* Duplicate and unknown keys of the user's object at pattern pat. */
static void check_user_keys(case_vctx *v, const cJSON *user, const char *pat, const char *path)
{
  const cJSON *m;
  for (m = user->child; m && !v->nomem; m = m->next) {
    char cpat[CASE_PATH_LEN], cpath[CASE_PATH_LEN];
    const cJSON *o;
    const char *key = m->string ? m->string : "";
    case_join_key(cpath, path, key);
    for (o = user->child; o != m; o = o->next)
      if (o->string && strcmp(o->string, key) == 0)
        break;
    if (o != m) {
      case_add_error(v, cpath, "duplicate key '%.80s'", key);
      continue;
    }
    case_join_key(cpat, pat, key);
    if (strpbrk(key, ".[]") || key[0] == '\0' || schema_find(cpat) < 0)
      report_unknown(v, pat, key, cpath);
  }
}

/* The entry of keys[i..n) with k's path whose condition holds (NULL if
 * none); *first_false gets the first whose condition is false, *unknown is
 * set when a condition could not be decided (its sibling is invalid). */
static const schema_key *applicable(const schema_key *keys, size_t i, size_t n, const cJSON *user,
                                    const cJSON *eff, const schema_key **first_false, int *unknown)
{
  size_t j;
  *first_false = NULL;
  *unknown = 0;
  for (j = i; j < n; j++) {
    int r;
    if (strcmp(keys[j].path, keys[i].path) != 0)
      continue;
    r = eval_when(keys[j].when, user, eff);
    if (r == 1)
      return &keys[j];
    if (r < 0)
      *unknown = 1;
    else if (!*first_false)
      *first_false = &keys[j];
  }
  return NULL;
}

/* Is entry k a direct child of the pattern pat (length lp)? */
static int is_child(const schema_key *k, const char *pat, size_t lp)
{
  return schema_parent_len(k->path) == lp && strncmp(k->path, pat, lp) == 0 &&
         !(lp == 0 && (strchr(k->path, '.') || strchr(k->path, '[')));
}

static void walk_object(case_vctx *v, const cJSON *user, cJSON *eff, const char *pat,
                        const char *path, int depth, long index)
{
  size_t n, i, lp = strlen(pat);
  const schema_key *keys = schema_keys(&n);

  if (user)
    check_user_keys(v, user, pat, path);
  for (i = 0; i < n && !v->nomem; i++) {
    const schema_key *k = &keys[i], *app, *first_false;
    const cJSON *uv;
    char cpat[CASE_PATH_LEN], cpath[CASE_PATH_LEN];
    int unknown;
    slot s;

    if (!is_child(k, pat, lp) || schema_find(k->path) != (int)i)
      continue; /* another object's key, or an alternative of one already done */
    s.key = schema_last(k->path);
    uv = user ? cJSON_GetObjectItemCaseSensitive(user, s.key) : NULL;
    case_join_key(cpath, path, s.key);
    case_pathf(cpat, "%s", k->path);
    s.eff = eff, s.pat = cpat, s.path = cpath, s.depth = depth, s.index = index;

    app = applicable(keys, i, n, user, eff, &first_false, &unknown);
    if (!app) {
      if (uv && !unknown && first_false) {
        char msg[CASE_MSG_LEN];
        not_used_message(msg, sizeof msg, first_false->when, eff);
        case_add_error_str(v, cpath, msg);
      }
    } else if (uv) {
      check_value(v, app, uv, &s);
    } else if (app->presence != SCHEMA_REQUIRED) {
      fill_default(v, app, &s);
    } else if (!(v->material_only && strcmp(app->path, "materials[].name") == 0)) {
      case_add_error(v, cpath, "missing required key '%s'", s.key);
    }
  }
}

void case_walk(case_vctx *v, const cJSON *user, cJSON *eff, const char *pattern)
{
  walk_object(v, user, eff, pattern, "", 0, -1);
}
