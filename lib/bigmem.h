/*
 * bigmem.h -- allocation of the large per-particle and neighbour-list
 * arrays (internal).  Arrays of BIGMEM_MIN bytes or more start on a 2 MiB
 * boundary and are marked for transparent huge pages (madvise
 * MADV_HUGEPAGE, where the system has it): the pair passes' loads of the
 * neighbours' values touch many arrays at once, and at 1e5 particles and
 * more their 4 KiB pages overflow the TLB (docs/performance.md).  Smaller
 * arrays are plain malloc / calloc (a huge page would be mostly waste).
 * Free them with free().
 */
#ifndef SPHSOIL_BIGMEM_H
#define SPHSOIL_BIGMEM_H

#include <stddef.h>

#define BIGMEM_MIN ((size_t)2 << 20)

/* count x size bytes, zeroed (calloc), or NULL. */
void *bigmem_calloc(size_t count, size_t size);
/* count x size bytes, not zeroed (malloc), or NULL. */
void *bigmem_malloc(size_t count, size_t size);

#endif
