/*
 * records.c -- reading ground-motion records (formats in records.h).
 */
#include "records.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define REC_MAX_FILE (256u * 1024u * 1024u) /* refuse absurd files */

void rec_free(cfg_record *r)
{
  if (!r)
    return;
  free(r->t);
  free(r->v);
  r->t = r->v = NULL;
  r->n = 0;
}

size_t rec_first_nonincreasing(const cfg_record *r)
{
  size_t i;
  for (i = 1; i < r->n; i++)
    if (!(r->t[i] > r->t[i - 1]))
      return i;
  return 0;
}

static int rec_push(cfg_record *r, size_t *cap, double t, double v)
{
  if (r->n == *cap) {
    size_t nc = *cap ? 2 * *cap : 256;
    double *nt = realloc(r->t, nc * sizeof *nt), *nv;
    if (!nt)
      return -1;
    r->t = nt;
    nv = realloc(r->v, nc * sizeof *nv);
    if (!nv)
      return -1;
    r->v = nv;
    *cap = nc;
  }
  r->t[r->n] = t;
  r->v[r->n] = v;
  r->n++;
  return 0;
}

/* Next token of a line (separators: whitespace, ','); returns its start or
 * NULL at the end; *end gets the character after it. */
static const char *next_token(const char *p, const char *eol, const char **end)
{
  while (p < eol && (isspace((unsigned char)*p) || *p == ','))
    p++;
  if (p >= eol)
    return NULL;
  *end = p;
  while (*end < eol && !isspace((unsigned char)**end) && **end != ',')
    (*end)++;
  return p;
}

/* Parse the token [s, e) as a finite number. */
static int parse_number(const char *s, const char *e, double *v)
{
  char buf[64];
  char *stop;
  size_t len = (size_t)(e - s);
  if (len == 0 || len >= sizeof buf)
    return -1;
  memcpy(buf, s, len);
  buf[len] = '\0';
  errno = 0;
  *v = strtod(buf, &stop);
  if (*stop != '\0' || !isfinite(*v))
    return -1;
  return 0;
}

static void set_err(char *err, size_t errlen, size_t line, const char *what, const char *s,
                    const char *e)
{
  if (!err || !errlen)
    return;
  if (s)
    snprintf(err, errlen, "line %zu: %s '%.*s'", line, what, (int)(e - s > 40 ? 40 : e - s), s);
  else
    snprintf(err, errlen, "line %zu: %s", line, what);
}

int rec_parse_two_column(const char *text, double factor, cfg_record *out, char *err, size_t errlen)
{
  const char *p = text;
  size_t line = 0, cap = 0;
  memset(out, 0, sizeof *out);
  while (*p) {
    const char *eol = strchr(p, '\n'), *hash, *tok, *end = NULL;
    double vals[2];
    int nv = 0;
    if (!eol)
      eol = p + strlen(p);
    line++;
    hash = memchr(p, '#', (size_t)(eol - p));
    if (hash)
      eol = hash;
    while ((tok = next_token(p, eol, &end)) != NULL) {
      double v;
      if (parse_number(tok, end, &v) != 0) {
        set_err(err, errlen, line, "not a finite number:", tok, end);
        goto fail;
      }
      if (nv == 2) {
        set_err(err, errlen, line, "more than 2 numbers (expected time and acceleration)", NULL,
                NULL);
        goto fail;
      }
      vals[nv++] = v;
      p = end;
    }
    if (nv == 1) {
      set_err(err, errlen, line, "1 number (expected time and acceleration)", NULL, NULL);
      goto fail;
    }
    if (nv == 2) {
      if (out->n > 0 && !(vals[0] > out->t[out->n - 1])) {
        if (err)
          snprintf(err, errlen, "line %zu: time %.10g does not increase (previous %.10g)", line,
                   vals[0], out->t[out->n - 1]);
        goto fail;
      }
      if (rec_push(out, &cap, vals[0], factor * vals[1]) != 0) {
        set_err(err, errlen, line, "out of memory", NULL, NULL);
        goto fail;
      }
    }
    p = strchr(p, '\n');
    if (!p)
      break;
    p++;
  }
  if (out->n < 2) {
    if (err)
      snprintf(err, errlen, "%zu data lines: a record needs at least 2 points", out->n);
    goto fail;
  }
  return 0;
fail:
  rec_free(out);
  return -1;
}

/* Case-insensitive search of needle in [s, e). */
static const char *find_ci(const char *s, const char *e, const char *needle)
{
  size_t ln = strlen(needle);
  for (; s + ln <= e; s++) {
    size_t k;
    for (k = 0; k < ln; k++)
      if (toupper((unsigned char)s[k]) != toupper((unsigned char)needle[k]))
        break;
    if (k == ln)
      return s;
  }
  return NULL;
}

/* After "KEY" in [s, e): skip blanks and '=', parse a number. */
static int value_after(const char *key, const char *e, size_t klen, double *v)
{
  const char *p = key + klen, *tok, *end;
  while (p < e && (isspace((unsigned char)*p) || *p == '='))
    p++;
  tok = p;
  while (p < e && !isspace((unsigned char)*p) && *p != ',')
    p++;
  end = p;
  return parse_number(tok, end, v);
}

int rec_parse_at2(const char *text, double factor, cfg_record *out, char *err, size_t errlen)
{
  const char *p = text, *eol = NULL, *npts_key, *tok, *end;
  double npts_d = 0.0, dt = 0.0;
  size_t line, cap = 0, npts, i;
  memset(out, 0, sizeof *out);

  for (line = 1; line <= 4; line++) {
    eol = strchr(p, '\n');
    if (!eol && line < 4) {
      if (err)
        snprintf(err, errlen, "line %zu: the AT2 header has 4 lines, the file ends early", line);
      return -1;
    }
    if (!eol)
      eol = p + strlen(p);
    if (line < 4)
      p = eol + 1;
  }
  line = 4;
  npts_key = find_ci(p, eol, "NPTS");
  if (npts_key && (find_ci(npts_key, eol, "=") != NULL)) {
    /* "NPTS=  5590, DT= .0050 SEC" */
    const char *dt_key = find_ci(p, eol, "DT"); /* either order */
    if (value_after(npts_key, eol, 4, &npts_d) != 0 || !dt_key ||
        value_after(dt_key, eol, 2, &dt) != 0) {
      set_err(err, errlen, line, "expected \"NPTS= n, DT= dt SEC\", got", p, eol);
      return -1;
    }
  } else {
    /* "5590    0.0050    NPTS, DT" */
    const char *q = p;
    tok = next_token(q, eol, &end);
    if (!tok || parse_number(tok, end, &npts_d) != 0 || !(tok = next_token(end, eol, &end)) ||
        parse_number(tok, end, &dt) != 0) {
      set_err(err, errlen, line, "expected \"NPTS= n, DT= dt SEC\" or \"n dt NPTS, DT\", got", p,
              eol);
      return -1;
    }
  }
  if (!(npts_d >= 2.0) || npts_d != floor(npts_d) || npts_d > 1e9) {
    if (err)
      snprintf(err, errlen, "line 4: NPTS must be an integer >= 2, got %.10g", npts_d);
    return -1;
  }
  if (!(dt > 0.0)) {
    if (err)
      snprintf(err, errlen, "line 4: DT must be > 0, got %.10g", dt);
    return -1;
  }
  npts = (size_t)npts_d;

  p = *eol ? eol + 1 : eol;
  line = 5;
  i = 0;
  while (*p) {
    const char *le = strchr(p, '\n');
    if (!le)
      le = p + strlen(p);
    while ((tok = next_token(p, le, &end)) != NULL) {
      double v;
      if (parse_number(tok, end, &v) != 0) {
        set_err(err, errlen, line, "not a finite number:", tok, end);
        goto fail;
      }
      if (i >= npts) {
        if (err)
          snprintf(err, errlen, "line %zu: more values than NPTS = %zu", line, npts);
        goto fail;
      }
      if (rec_push(out, &cap, (double)i * dt, factor * v) != 0) {
        set_err(err, errlen, line, "out of memory", NULL, NULL);
        goto fail;
      }
      i++;
      p = end;
    }
    if (!*le)
      break;
    p = le + 1;
    line++;
  }
  if (i != npts) {
    if (err)
      snprintf(err, errlen, "%zu values, but the header says NPTS = %zu", i, npts);
    goto fail;
  }
  return 0;
fail:
  rec_free(out);
  return -1;
}

int rec_read_file(const char *path, rec_format format, double factor, cfg_record *out, char *err,
                  size_t errlen)
{
  FILE *f;
  char *buf = NULL;
  size_t len = 0, cap = 0;
  int rc;
  memset(out, 0, sizeof *out);
  f = fopen(path, "rb");
  if (!f) {
    char eb[128] = "";
    int e = errno;
    if (strerror_r(e, eb, sizeof eb) != 0)
      snprintf(eb, sizeof eb, "error %d", e);
    if (err)
      snprintf(err, errlen, "cannot read '%s': %s", path, eb);
    return -1;
  }
  for (;;) {
    size_t got;
    if (cap - len < 4096) {
      size_t nc = cap ? 2 * cap : 65536;
      char *nb;
      if (nc > REC_MAX_FILE) {
        if (err)
          snprintf(err, errlen, "cannot read '%s': larger than %u bytes", path, REC_MAX_FILE);
        free(buf);
        fclose(f);
        return -1;
      }
      nb = realloc(buf, nc);
      if (!nb) {
        if (err)
          snprintf(err, errlen, "cannot read '%s': out of memory", path);
        free(buf);
        fclose(f);
        return -1;
      }
      buf = nb;
      cap = nc;
    }
    got = fread(buf + len, 1, cap - len - 1, f);
    len += got;
    if (got == 0)
      break;
  }
  if (ferror(f)) {
    if (err)
      snprintf(err, errlen, "cannot read '%s': read error", path);
    free(buf);
    fclose(f);
    return -1;
  }
  fclose(f);
  buf[len] = '\0';
  if (strlen(buf) != len) {
    if (err)
      snprintf(err, errlen, "'%s' is not a text file (it contains NUL bytes)", path);
    free(buf);
    return -1;
  }
  {
    char inner[256];
    rc = format == REC_AT2 ? rec_parse_at2(buf, factor, out, inner, sizeof inner)
                           : rec_parse_two_column(buf, factor, out, inner, sizeof inner);
    if (rc != 0 && err)
      snprintf(err, errlen, "'%s' %s", path, inner);
  }
  free(buf);
  return rc;
}
