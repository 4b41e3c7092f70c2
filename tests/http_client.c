/*
 * http_client.c -- see http_client.h.
 */
#include "http_client.h"

#include <arpa/inet.h>
#include <errno.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#ifndef MSG_NOSIGNAL
#define MSG_NOSIGNAL 0
#endif

struct http_conn {
  int fd;
  char buf[16384]; /* bytes received but not yet consumed */
  size_t len, pos;
};

static void seterr(char *err, size_t errlen, const char *fmt, ...)
{
  if (!err || !errlen)
    return;
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(err, errlen, fmt, ap);
  va_end(ap);
}

http_conn *http_connect(const char *host, int port, int timeout_ms, char *err, size_t errlen)
{
  struct sockaddr_in sa;
  memset(&sa, 0, sizeof sa);
  sa.sin_family = AF_INET;
  sa.sin_port = htons((unsigned short)port);
  if (inet_pton(AF_INET, host, &sa.sin_addr) != 1) {
    seterr(err, errlen, "bad address %s", host);
    return NULL;
  }
  http_conn *c = calloc(1, sizeof *c);
  if (!c) {
    seterr(err, errlen, "out of memory");
    return NULL;
  }
  c->fd = socket(AF_INET, SOCK_STREAM, 0);
  if (c->fd < 0) {
    seterr(err, errlen, "socket: %s", strerror(errno));
    free(c);
    return NULL;
  }
  struct timeval tv = {timeout_ms / 1000, (timeout_ms % 1000) * 1000};
  setsockopt(c->fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  setsockopt(c->fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
  int one = 1;
  setsockopt(c->fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  if (connect(c->fd, (struct sockaddr *)&sa, sizeof sa)) {
    seterr(err, errlen, "connect %s:%d: %s", host, port, strerror(errno));
    close(c->fd);
    free(c);
    return NULL;
  }
  return c;
}

void http_close(http_conn *c)
{
  if (!c)
    return;
  close(c->fd);
  free(c);
}

static int send_all(http_conn *c, const void *data, size_t len)
{
  const char *p = data;
  while (len) {
    ssize_t n = send(c->fd, p, len, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR)
      continue;
    if (n <= 0)
      return -1;
    p += n;
    len -= (size_t)n;
  }
  return 0;
}

/* Fill the buffer if it is empty.  1 data, 0 end of stream, -1 error. */
static int fill(http_conn *c)
{
  if (c->pos < c->len)
    return 1;
  c->pos = c->len = 0;
  for (;;) {
    ssize_t n = recv(c->fd, c->buf, sizeof c->buf, 0);
    if (n < 0 && errno == EINTR)
      continue;
    if (n < 0)
      return -1;
    c->len = (size_t)n;
    return n > 0;
  }
}

/* A line without its CRLF into a malloc'd string; NULL at end or error. */
static char *read_line(http_conn *c)
{
  size_t cap = 128, n = 0;
  char *s = malloc(cap);
  if (!s)
    return NULL;
  for (;;) {
    if (fill(c) <= 0) {
      free(s);
      return NULL;
    }
    char ch = c->buf[c->pos++];
    if (ch == '\n')
      break;
    if (n + 2 > cap) {
      char *t = realloc(s, cap *= 2);
      if (!t) {
        free(s);
        return NULL;
      }
      s = t;
    }
    s[n++] = ch;
  }
  if (n && s[n - 1] == '\r')
    n--;
  s[n] = '\0';
  return s;
}

static int read_exact(http_conn *c, char *dst, size_t n)
{
  while (n) {
    int f = fill(c);
    if (f <= 0)
      return -1;
    size_t k = c->len - c->pos < n ? c->len - c->pos : n;
    memcpy(dst, c->buf + c->pos, k);
    c->pos += k;
    dst += k;
    n -= k;
  }
  return 0;
}

static int body_append(http_response *r, size_t *cap, const char *src, size_t n)
{
  if (r->body_len + n + 1 > *cap) {
    size_t nc = *cap ? *cap : 4096;
    while (nc < r->body_len + n + 1)
      nc *= 2;
    char *b = realloc(r->body, nc);
    if (!b)
      return -1;
    r->body = b;
    *cap = nc;
  }
  memcpy(r->body + r->body_len, src, n);
  r->body_len += n;
  r->body[r->body_len] = '\0';
  return 0;
}

/* Status line and headers. */
static int read_head(http_conn *c, http_response *r, char *err, size_t errlen)
{
  char *line = read_line(c);
  if (!line) {
    seterr(err, errlen, "no answer: %s", errno ? strerror(errno) : "connection closed");
    return -1;
  }
  int maj, min, status, off = 0;
  if (sscanf(line, "HTTP/%d.%d %d %n", &maj, &min, &status, &off) < 3) {
    seterr(err, errlen, "malformed status line '%s'", line);
    free(line);
    return -1;
  }
  r->status = status;
  free(r->reason);
  r->reason = strdup(off ? line + off : "");
  free(line);
  for (;;) {
    line = read_line(c);
    if (!line) {
      seterr(err, errlen, "connection closed inside the headers");
      return -1;
    }
    if (!line[0]) {
      free(line);
      return 0;
    }
    char *colon = strchr(line, ':');
    if (!colon) {
      seterr(err, errlen, "malformed header '%s'", line);
      free(line);
      return -1;
    }
    *colon = '\0';
    const char *v = colon + 1;
    while (*v == ' ' || *v == '\t')
      v++;
    http_header *h = realloc(r->headers, (r->nheaders + 1) * sizeof *h);
    if (!h) {
      free(line);
      return -1;
    }
    r->headers = h;
    h[r->nheaders].name = strdup(line);
    h[r->nheaders].value = strdup(v);
    r->nheaders++;
    free(line);
  }
}

static void clear_head(http_response *r)
{
  for (size_t i = 0; i < r->nheaders; i++) {
    free(r->headers[i].name);
    free(r->headers[i].value);
  }
  free(r->headers);
  r->headers = NULL;
  r->nheaders = 0;
}

static int read_body(http_conn *c, const char *method, http_response *r, char *err, size_t errlen)
{
  size_t cap = 0;
  if (body_append(r, &cap, "", 0))
    return -1;
  const char *conn = http_header_get(r, "Connection");
  r->closed = conn && !strcasecmp(conn, "close");
  if (!strcmp(method, "HEAD") || r->status == 204 || r->status == 304 || r->status / 100 == 1)
    return 0;
  const char *te = http_header_get(r, "Transfer-Encoding");
  const char *cl = http_header_get(r, "Content-Length");
  if (te && strstr(te, "chunked")) {
    for (;;) {
      char *line = read_line(c);
      if (!line) {
        seterr(err, errlen, "connection closed inside a chunked body");
        return -1;
      }
      char *end;
      unsigned long n = strtoul(line, &end, 16);
      const int bad = end == line;
      free(line);
      if (bad) {
        seterr(err, errlen, "malformed chunk size");
        return -1;
      }
      if (n == 0) {
        /* trailers up to the empty line */
        for (;;) {
          char *t = read_line(c);
          if (!t) {
            seterr(err, errlen, "connection closed in the trailers");
            return -1;
          }
          const int empty = !t[0];
          free(t);
          if (empty)
            return 0;
        }
      }
      char *tmp = malloc(n);
      if (!tmp || read_exact(c, tmp, n) || body_append(r, &cap, tmp, n)) {
        free(tmp);
        seterr(err, errlen, "truncated chunk");
        return -1;
      }
      free(tmp);
      char *crlf = read_line(c);
      if (!crlf || crlf[0]) {
        free(crlf);
        seterr(err, errlen, "chunk not followed by CRLF");
        return -1;
      }
      free(crlf);
    }
  }
  if (cl) {
    char *end;
    unsigned long long n = strtoull(cl, &end, 10);
    if (end == cl || *end) {
      seterr(err, errlen, "malformed Content-Length '%s'", cl);
      return -1;
    }
    char *tmp = malloc(n ? n : 1);
    if (!tmp || read_exact(c, tmp, n) || body_append(r, &cap, tmp, n)) {
      free(tmp);
      seterr(err, errlen, "body shorter than Content-Length %llu (got %zu)", n, r->body_len);
      return -1;
    }
    free(tmp);
    return 0;
  }
  /* until the connection closes */
  r->closed = 1;
  for (;;) {
    int f = fill(c);
    if (f < 0) {
      seterr(err, errlen, "read: %s", strerror(errno));
      return -1;
    }
    if (f == 0)
      return 0;
    if (body_append(r, &cap, c->buf + c->pos, c->len - c->pos))
      return -1;
    c->pos = c->len;
  }
}

int http_send(http_conn *c, const char *method, const char *path, const char *const *headers,
              const void *body, size_t body_len, int body_mode, http_response *out, char *err,
              size_t errlen)
{
  memset(out, 0, sizeof *out);
  size_t cap = 1024 + strlen(path);
  for (const char *const *h = headers; h && *h; h++)
    cap += strlen(*h) + 2;
  char *head = malloc(cap);
  if (!head) {
    seterr(err, errlen, "out of memory");
    return -1;
  }
  int n = snprintf(head, cap, "%s %s HTTP/1.1\r\nHost: 127.0.0.1\r\nUser-Agent: sphsoil-test\r\n",
                   method, path);
  for (const char *const *h = headers; h && *h; h++)
    n += snprintf(head + n, cap - (size_t)n, "%s\r\n", *h);
  if (body && body_mode == HTTP_BODY_CHUNKED)
    n += snprintf(head + n, cap - (size_t)n, "Transfer-Encoding: chunked\r\n");
  else if (body)
    n += snprintf(head + n, cap - (size_t)n, "Content-Length: %zu\r\n", body_len);
  if (body && body_mode == HTTP_BODY_EXPECT)
    n += snprintf(head + n, cap - (size_t)n, "Expect: 100-continue\r\n");
  n += snprintf(head + n, cap - (size_t)n, "\r\n");
  int rc = send_all(c, head, (size_t)n);
  free(head);
  if (rc) {
    seterr(err, errlen, "send: %s", strerror(errno));
    return -1;
  }
  int answered = 0;
  if (body && body_mode == HTTP_BODY_EXPECT) {
    /* either "100 Continue" or the final answer */
    if (read_head(c, out, err, errlen))
      return -1;
    if (out->status != 100)
      answered = 1;
    else
      clear_head(out);
  }
  if (body && !answered) {
    int send_failed = 0;
    if (body_mode == HTTP_BODY_CHUNKED) {
      const char *p = body;
      size_t left = body_len;
      while (left && !send_failed) {
        size_t k = left < 65536 ? left : 65536;
        char sz[32];
        int m = snprintf(sz, sizeof sz, "%zx\r\n", k);
        send_failed = send_all(c, sz, (size_t)m) || send_all(c, p, k) || send_all(c, "\r\n", 2);
        p += k;
        left -= k;
      }
      if (!send_failed)
        send_failed = send_all(c, "0\r\n\r\n", 5);
    } else {
      send_failed = send_all(c, body, body_len);
    }
    (void)send_failed; /* the server may have answered early: read what it said */
  }
  if (!answered && read_head(c, out, err, errlen))
    return -1;
  while (out->status == 100) { /* an interim answer nobody asked for */
    clear_head(out);
    if (read_head(c, out, err, errlen))
      return -1;
  }
  return read_body(c, method, out, err, errlen);
}

int http_request(const char *host, int port, const char *method, const char *path,
                 const char *const *headers, const void *body, size_t body_len, http_response *out,
                 char *err, size_t errlen)
{
  memset(out, 0, sizeof *out);
  http_conn *c = http_connect(host, port, 30000, err, errlen);
  if (!c)
    return -1;
  int rc = http_send(c, method, path, headers, body, body_len, HTTP_BODY_LENGTH, out, err, errlen);
  http_close(c);
  return rc;
}

const char *http_header_get(const http_response *r, const char *name)
{
  for (size_t i = 0; i < r->nheaders; i++)
    if (!strcasecmp(r->headers[i].name, name))
      return r->headers[i].value;
  return NULL;
}

void http_response_free(http_response *r)
{
  if (!r)
    return;
  clear_head(r);
  free(r->reason);
  free(r->body);
  memset(r, 0, sizeof *r);
}
