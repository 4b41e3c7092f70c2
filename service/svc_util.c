/*
 * svc_util.c -- small helpers of the job service: clocks and RFC 3339 time
 * stamps, random job ids, a constant-time comparison, and durable file
 * writes (write a temporary file, fsync, rename, fsync the folder).
 */
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "svc.h"

double svc_wall_now(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

double svc_mono_now(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void svc_format_time(double epoch_s, char *out, size_t outlen)
{
  time_t sec = (time_t)epoch_s;
  int ms = (int)((epoch_s - (double)sec) * 1000.0);
  if (ms < 0)
    ms = 0;
  if (ms > 999)
    ms = 999;
  struct tm tm;
  gmtime_r(&sec, &tm);
  char base[24];
  strftime(base, sizeof base, "%Y-%m-%dT%H:%M:%S", &tm);
  snprintf(out, outlen, "%s.%03dZ", base, ms);
}

void svc_log(const char *fmt, ...)
{
  char stamp[32], line[1536];
  svc_format_time(svc_wall_now(), stamp, sizeof stamp);
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(line, sizeof line, fmt, ap);
  va_end(ap);
  /* one call: lines of different threads do not interleave */
  fprintf(stderr, "%s sphsoil serve: %s\n", stamp, line);
}

int svc_random_id(char out[33])
{
  static const char hex[] = "0123456789abcdef";
  unsigned char raw[16];
  int fd = open("/dev/urandom", O_RDONLY | O_CLOEXEC);
  if (fd < 0)
    return -1;
  size_t got = 0;
  while (got < sizeof raw) {
    ssize_t n = read(fd, raw + got, sizeof raw - got);
    if (n < 0 && errno == EINTR)
      continue;
    if (n <= 0) {
      close(fd);
      return -1;
    }
    got += (size_t)n;
  }
  close(fd);
  for (size_t i = 0; i < sizeof raw; i++) {
    out[2 * i] = hex[raw[i] >> 4];
    out[2 * i + 1] = hex[raw[i] & 15];
  }
  out[32] = '\0';
  return 0;
}

int svc_id_valid(const char *s)
{
  if (!s)
    return 0;
  size_t i;
  for (i = 0; s[i]; i++) {
    if (i >= 32)
      return 0;
    const char ch = s[i];
    if (!((ch >= '0' && ch <= '9') || (ch >= 'a' && ch <= 'f')))
      return 0;
  }
  return i == 32;
}

int svc_secret_equal(const char *given, size_t given_len, const char *expected, size_t expected_len)
{
  /* Every byte of the expected secret is looked at whatever the input, so
   * the time taken says nothing about how much of a guess was right. */
  volatile unsigned char diff = (unsigned char)(given_len != expected_len);
  for (size_t i = 0; i < expected_len; i++) {
    const unsigned char g = i < given_len ? (unsigned char)given[i] : 0;
    diff |= (unsigned char)(g ^ (unsigned char)expected[i]);
  }
  return diff == 0;
}

int svc_fsync_dir(const char *dir)
{
  int fd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0)
    return -1;
  int rc = fsync(fd);
  int e = errno;
  close(fd);
  errno = e;
  return rc;
}

static int write_all(int fd, const void *data, size_t len)
{
  const char *p = data;
  while (len > 0) {
    ssize_t n = write(fd, p, len);
    if (n < 0 && errno == EINTR)
      continue;
    if (n < 0)
      return -1;
    p += n;
    len -= (size_t)n;
  }
  return 0;
}

int svc_write_atomic(const char *dir, const char *name, const void *data, size_t len)
{
  char *tmp = svc_strfmt("%s/%s.tmp", dir, name);
  char *dst = svc_strfmt("%s/%s", dir, name);
  int rc = -1, e = ENOMEM;
  if (!tmp || !dst)
    goto done;
  int fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    e = errno;
    goto done;
  }
  if (write_all(fd, data, len) || fsync(fd)) {
    e = errno;
    close(fd);
    unlink(tmp);
    goto done;
  }
  if (close(fd)) {
    e = errno;
    unlink(tmp);
    goto done;
  }
  if (rename(tmp, dst)) {
    e = errno;
    unlink(tmp);
    goto done;
  }
  if (svc_fsync_dir(dir)) {
    e = errno;
    goto done;
  }
  rc = 0;
done:
  free(tmp);
  free(dst);
  if (rc)
    errno = e;
  return rc;
}

int svc_remove_tree(const char *path)
{
  struct stat st;
  if (lstat(path, &st))
    return errno == ENOENT ? 0 : -1;
  if (!S_ISDIR(st.st_mode))
    return unlink(path);
  DIR *d = opendir(path);
  if (!d)
    return -1;
  int rc = 0;
  struct dirent *de;
  while ((de = readdir(d))) {
    if (!strcmp(de->d_name, ".") || !strcmp(de->d_name, ".."))
      continue;
    char *sub = svc_strfmt("%s/%s", path, de->d_name);
    if (!sub || svc_remove_tree(sub))
      rc = -1;
    free(sub);
  }
  closedir(d);
  if (rmdir(path))
    rc = -1;
  return rc;
}

char *svc_read_file(const char *path, size_t max, size_t *len)
{
  int fd = open(path, O_RDONLY | O_CLOEXEC);
  if (fd < 0)
    return NULL;
  struct stat st;
  if (fstat(fd, &st)) {
    int e = errno;
    close(fd);
    errno = e;
    return NULL;
  }
  if (!S_ISREG(st.st_mode)) {
    close(fd);
    errno = EINVAL;
    return NULL;
  }
  if ((uint64_t)st.st_size > (uint64_t)max) {
    close(fd);
    errno = EFBIG;
    return NULL;
  }
  size_t n = (size_t)st.st_size, got = 0;
  char *buf = malloc(n + 1);
  if (!buf) {
    close(fd);
    errno = ENOMEM;
    return NULL;
  }
  while (got < n) {
    ssize_t r = read(fd, buf + got, n - got);
    if (r < 0 && errno == EINTR)
      continue;
    if (r <= 0)
      break;
    got += (size_t)r;
  }
  close(fd);
  if (got != n) {
    free(buf);
    errno = EIO;
    return NULL;
  }
  buf[n] = '\0';
  if (len)
    *len = n;
  return buf;
}

char *svc_strfmt(const char *fmt, ...)
{
  va_list ap;
  va_start(ap, fmt);
  int n = vsnprintf(NULL, 0, fmt, ap);
  va_end(ap);
  if (n < 0)
    return NULL;
  char *s = malloc((size_t)n + 1);
  if (!s)
    return NULL;
  va_start(ap, fmt);
  vsnprintf(s, (size_t)n + 1, fmt, ap);
  va_end(ap);
  return s;
}
