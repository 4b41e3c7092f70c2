/*
 * particles.c -- allocation and reordering of the particle arrays.
 * (artR, the artificial stress, only exists when the case uses it.)
 */
#include <stdlib.h>
#include <string.h>

#include "bigmem.h"
#include "particles.h"

/* clang-format off */
#define FIELDS(X)                                                                          \
  X(pos, double, 2) X(vel, double, 2) X(rho, double, 1) X(mass, double, 1)                 \
  X(sig, double, 4) X(cs, double, 1) X(sr, double, 3) X(acc, double, 2)                    \
  X(acc_int, double, 2) X(L, double, 4) X(hd, double, 3) X(drho, double, 1)                \
  X(st, double, 4) X(mi, double, 4) X(mq, double, 6) X(sq, double, 6)                      \
  X(vol, double, 1) X(disp, double, 2) X(eps, double, 3) X(kappa, double, 1)               \
  X(flags, uint32_t, 1) X(mat, int32_t, 1)                                                 \
  X(body, int32_t, 1) X(kind, uint8_t, 1) X(constraint, uint8_t, 1) X(id, uint32_t, 1)    \
  X(wall, uint8_t, 1) X(wvel, double, 2) X(absorb, double, 2)                   \
  X(contact, double, 5) X(wsn, double, 1)
/* clang-format on */

int particles_alloc(particles *p, size_t n, int art_stress)
{
  memset(p, 0, sizeof *p);
  p->n = n;
  const size_t m = n ? n : 1;
#define ALLOC(name, type, k)                                                                       \
  p->name = bigmem_calloc(m * (k), sizeof(type));                                                  \
  if (!p->name) {                                                                                  \
    particles_free(p);                                                                             \
    return -1;                                                                                     \
  }
  FIELDS(ALLOC)
#undef ALLOC
  if (art_stress) {
    p->artR = calloc(3 * m, sizeof *p->artR);
    if (!p->artR) {
      particles_free(p);
      return -1;
    }
  }
  return 0;
}

void particles_free(particles *p)
{
  if (!p)
    return;
#define FREE(name, type, k) free(p->name);
  FIELDS(FREE)
#undef FREE
  free(p->artR);
  memset(p, 0, sizeof *p);
}

int particles_permute(particles *p, const uint32_t *perm)
{
  const size_t n = p->n;
  size_t big = 0; /* the largest field's bytes per particle */
#define BIG(name, type, k) big = (k) * sizeof(type) > big ? (k) * sizeof(type) : big;
  FIELDS(BIG)
#undef BIG
  void *tmp = malloc((n ? n : 1) * big);
  if (!tmp)
    return -1;
#define PERM(name, type, k)                                                                        \
  {                                                                                                \
    type *src = p->name, *dst = tmp;                                                               \
    for (size_t a = 0; a < n; a++)                                                                 \
      memcpy(dst + (k)*a, src + (k) * (size_t)perm[a], (k) * sizeof(type));                        \
    memcpy(src, dst, n *(k) * sizeof(type));                                                       \
  }
  FIELDS(PERM)
  if (p->artR)
    PERM(artR, double, 3)
#undef PERM
  free(tmp);
  return 0;
}

/* The per-particle state as a table, from FIELDS (so that a field added
 * there is in it), then artR; the checkpoint (lib/checkpoint.c) writes and
 * reads every entry. */
#define ENTRY(name, type, k) {#name, sizeof(type), (k), offsetof(particles, name)},
const particles_field particles_fields[] = {
    FIELDS(ENTRY){"artR", sizeof(double), 3, offsetof(particles, artR)}};
#undef ENTRY
const size_t particles_nfields = sizeof particles_fields / sizeof particles_fields[0];
