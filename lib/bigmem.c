/*
 * bigmem.c -- large arrays on huge pages where the system offers them;
 * see bigmem.h.
 */
#define _DEFAULT_SOURCE /* madvise, MADV_HUGEPAGE */
#include "bigmem.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>

#define HUGE_PAGE ((size_t)2 << 20)

/* The block for bytes >= BIGMEM_MIN: aligned to a huge page and marked
 * before it is touched; NULL when it cannot be had that way. */
static void *big_block(size_t bytes)
{
  void *p = NULL;
  if (posix_memalign(&p, HUGE_PAGE, bytes) != 0)
    return NULL;
#ifdef MADV_HUGEPAGE
  /* the whole huge pages inside the block; a refusal only costs speed */
  const size_t whole = bytes / HUGE_PAGE * HUGE_PAGE;
  if (whole > 0)
    (void)madvise(p, whole, MADV_HUGEPAGE);
#endif
  return p;
}

void *bigmem_malloc(size_t count, size_t size)
{
  if (size && count > SIZE_MAX / size)
    return NULL;
  const size_t bytes = count * size;
  if (bytes < BIGMEM_MIN)
    return malloc(bytes ? bytes : 1);
  return big_block(bytes);
}

void *bigmem_calloc(size_t count, size_t size)
{
  if (size && count > SIZE_MAX / size)
    return NULL;
  const size_t bytes = count * size;
  if (bytes < BIGMEM_MIN)
    return calloc(count ? count : 1, size ? size : 1);
  void *p = big_block(bytes);
  if (p)
    memset(p, 0, bytes);
  return p;
}
