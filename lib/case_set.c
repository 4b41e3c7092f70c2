/*
 * case_set.c -- sphsoil_case_set_*: edit the document of a case by path
 * ("materials[0].cohesion", "stages[1].gravity"); missing objects and
 * arrays on the way are created, an index may be at most one past the end.
 * The case is then invalid until sphsoil_case_validate.
 */
#include <ctype.h>
#include <stdlib.h>
#include <string.h>

#include "case_int.h"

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
static cJSON *token_child(const cJSON *node, const path_token *t)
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

/* Can the tokens t be set in doc (may be NULL)?  Every index must exist
 * or be the next one; below a missing or replaced container only index 0
 * can be created. */
static int path_settable(const cJSON *doc, const path_token *t, size_t nt)
{
  const cJSON *node = doc;
  size_t i;
  int virt = 0;
  for (i = 0; i < nt; i++) {
    const cJSON *ch;
    if (virt || !node) {
      if (t[i].is_index && t[i].index != 0)
        return 0;
      continue;
    }
    if (t[i].is_index) {
      size_t size = cJSON_IsArray(node) ? (size_t)cJSON_GetArraySize(node) : 0;
      if (t[i].index > size)
        return 0;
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
  return 1;
}

/* The container the last token goes into, created on the way (objects,
 * or arrays before an index); NULL when out of memory. */
static cJSON *path_parent(cJSON *doc, const path_token *t, size_t nt)
{
  cJSON *node = doc;
  size_t i;
  for (i = 0; i + 1 < nt; i++) {
    int need_array = t[i + 1].is_index;
    cJSON *ch = token_child(node, &t[i]);
    if (!ch || (need_array ? !cJSON_IsArray(ch) : !cJSON_IsObject(ch))) {
      ch = need_array ? cJSON_CreateArray() : cJSON_CreateObject();
      if (!ch || token_put(node, &t[i], ch) != 0) {
        cJSON_Delete(ch);
        return NULL;
      }
    }
    node = ch;
  }
  return node;
}

/* Set value (owned; freed on failure) at path. */
static sphsoil_status set_value(sphsoil_case *c, const char *path, cJSON *value)
{
  path_token t[MAX_TOKENS];
  size_t nt = 0, i;
  cJSON *node;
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
  if (!path_settable(c->doc, t, nt)) {
    cJSON_Delete(value);
    return SPHSOIL_ERR_ARG;
  }
  if (!c->doc && !(c->doc = cJSON_CreateObject())) {
    cJSON_Delete(value);
    return SPHSOIL_ERR_NOMEM;
  }
  node = path_parent(c->doc, t, nt);
  if (!node || token_put(node, &t[nt - 1], value) != 0) {
    cJSON_Delete(value);
    return SPHSOIL_ERR_NOMEM;
  }
  /* Invalidate until the next validation. */
  if (case_set_single_error(c, "the case was changed: call sphsoil_case_validate") != SPHSOIL_OK)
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
