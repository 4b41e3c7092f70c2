/*
 * http_client.h -- a small HTTP/1.1 client for the service tests (no
 * libcurl): connect to a loopback port, send one request, read the status
 * line, the headers and a body framed by Content-Length, chunked
 * transfer coding, or the end of the connection.  A connection may carry
 * several requests (keep-alive).  Not for production: one request at a
 * time per connection, no TLS, no redirects.
 */
#ifndef SPHSOIL_TEST_HTTP_CLIENT_H
#define SPHSOIL_TEST_HTTP_CLIENT_H

#include <stddef.h>

typedef struct http_header {
  char *name;
  char *value;
} http_header;

typedef struct http_response {
  int status;   /* e.g. 200 */
  char *reason; /* "OK" */
  size_t nheaders;
  http_header *headers;
  char *body; /* NUL-terminated (body_len excludes the NUL) */
  size_t body_len;
  int closed; /* the server closes the connection after it */
} http_response;

typedef struct http_conn http_conn;

/* How the body is sent. */
enum {
  HTTP_BODY_LENGTH = 0,  /* Content-Length */
  HTTP_BODY_CHUNKED = 1, /* Transfer-Encoding: chunked, in 64 KiB chunks */
  HTTP_BODY_EXPECT = 2   /* Content-Length and Expect: 100-continue: the body
                            is sent only after "100 Continue" */
};

/* Connect to host:port (numeric IPv4), with a timeout for every read and
 * write.  NULL with a message in err on failure. */
http_conn *http_connect(const char *host, int port, int timeout_ms, char *err, size_t errlen);
void http_close(http_conn *c);

/*
 * Send one request and read the answer.  headers: extra "Name: value"
 * lines, NULL-terminated (may be NULL).  body may be NULL.  Returns 0, or
 * -1 with a message in err (connection refused or reset, timeout,
 * malformed answer).  A body send that fails because the server answered
 * early and closed is not an error if the answer can still be read.
 */
int http_send(http_conn *c, const char *method, const char *path, const char *const *headers,
              const void *body, size_t body_len, int body_mode, http_response *out, char *err,
              size_t errlen);

/* One request on a fresh connection. */
int http_request(const char *host, int port, const char *method, const char *path,
                 const char *const *headers, const void *body, size_t body_len, http_response *out,
                 char *err, size_t errlen);

/* A header's value (case-insensitive name), NULL if absent. */
const char *http_header_get(const http_response *r, const char *name);
void http_response_free(http_response *r);

#endif
