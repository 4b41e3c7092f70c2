/*
 * case_policy.c -- what the service refuses in a case before the library
 * sees it: references to files on the server.
 *
 * A case may name ground-motion records by "file".  The case parser reads
 * such files while it validates, so the check has to come first: without
 * --allow-files every "file" key is refused; with it, a name must be
 * relative, free of "..", and resolve (symbolic links followed) to a
 * regular file inside the allowed folder.  Every "file" key is checked,
 * wherever it sits, so that a future schema key cannot slip through.
 */
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "svc.h"

typedef struct path_buf {
  char *s;
  size_t len, cap;
} path_buf;

static int pb_push(path_buf *p, const char *fmt_key, const char *key, int index)
{
  char piece[160];
  if (key)
    snprintf(piece, sizeof piece, fmt_key, key);
  else
    snprintf(piece, sizeof piece, "[%d]", index);
  size_t add = strlen(piece);
  if (p->len + add + 1 > p->cap) {
    size_t cap = (p->cap ? 2 * p->cap : 128) + add;
    char *s = realloc(p->s, cap);
    if (!s)
      return -1;
    p->s = s;
    p->cap = cap;
  }
  memcpy(p->s + p->len, piece, add + 1);
  p->len += add;
  return 0;
}

static void add_error(cJSON *errors, const char *path, const char *message)
{
  cJSON *e = cJSON_CreateObject();
  if (!e)
    return;
  cJSON_AddStringToObject(e, "path", path);
  cJSON_AddStringToObject(e, "message", message);
  cJSON_AddItemToArray(errors, e);
}

static int has_dotdot(const char *s)
{
  const char *p = s;
  while (*p) {
    const char *slash = strchr(p, '/');
    size_t n = slash ? (size_t)(slash - p) : strlen(p);
    if (n == 2 && p[0] == '.' && p[1] == '.')
      return 1;
    if (!slash)
      break;
    p = slash + 1;
  }
  return 0;
}

static void check_file(const cJSON *v, const char *path, const char *allow_dir, cJSON *errors,
                       int *count)
{
  char msg[PATH_MAX + 128];
  if (!allow_dir) {
    add_error(errors, path,
              "file references are not accepted by this service (it runs without "
              "--allow-files); give the record inline as points");
    ++*count;
    return;
  }
  if (!cJSON_IsString(v) || !v->valuestring)
    return; /* a type error: the case validation reports it */
  const char *name = v->valuestring;
  if (!name[0]) {
    add_error(errors, path, "empty file name");
    ++*count;
    return;
  }
  if (name[0] == '/') {
    snprintf(msg, sizeof msg,
             "absolute path '%.200s' refused: give a name relative to the service's "
             "--allow-files folder",
             name);
    add_error(errors, path, msg);
    ++*count;
    return;
  }
  if (has_dotdot(name)) {
    snprintf(msg, sizeof msg, "'%.200s' refused: '..' is not allowed in file names", name);
    add_error(errors, path, msg);
    ++*count;
    return;
  }
  char *joined = svc_strfmt("%s/%s", allow_dir, name);
  char resolved[PATH_MAX];
  struct stat st;
  const size_t dl = strlen(allow_dir);
  if (!joined || !realpath(joined, resolved)) {
    snprintf(msg, sizeof msg, "'%.200s' not found in the service's --allow-files folder", name);
    add_error(errors, path, msg);
    ++*count;
  } else if (strncmp(resolved, allow_dir, dl) != 0 || resolved[dl] != '/') {
    snprintf(msg, sizeof msg,
             "'%.200s' refused: it resolves outside the --allow-files folder (symbolic link)",
             name);
    add_error(errors, path, msg);
    ++*count;
  } else if (stat(resolved, &st) || !S_ISREG(st.st_mode)) {
    snprintf(msg, sizeof msg, "'%.200s' is not a regular file", name);
    add_error(errors, path, msg);
    ++*count;
  }
  free(joined);
}

static int walk(const cJSON *node, path_buf *p, const char *allow_dir, cJSON *errors, int *count)
{
  const size_t mark = p->len;
  if (cJSON_IsObject(node)) {
    for (const cJSON *ch = node->child; ch; ch = ch->next) {
      const char *key = ch->string ? ch->string : "";
      if (pb_push(p, mark ? ".%s" : "%s", key, 0))
        return -1;
      if (!strcmp(key, "file"))
        check_file(ch, p->s, allow_dir, errors, count);
      if (walk(ch, p, allow_dir, errors, count))
        return -1;
      p->len = mark;
      p->s[mark] = '\0';
    }
  } else if (cJSON_IsArray(node)) {
    int i = 0;
    for (const cJSON *ch = node->child; ch; ch = ch->next, i++) {
      if (pb_push(p, NULL, NULL, i) || walk(ch, p, allow_dir, errors, count))
        return -1;
      p->len = mark;
      p->s[mark] = '\0';
    }
  }
  return 0;
}

int svc_case_file_policy(const cJSON *doc, const char *allow_dir, cJSON *errors)
{
  path_buf p = {NULL, 0, 0};
  int count = 0;
  if (pb_push(&p, "%s", "", 0) || walk(doc, &p, allow_dir, errors, &count))
    count = -1;
  free(p.s);
  return count;
}
