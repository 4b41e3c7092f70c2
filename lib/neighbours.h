/*
 * neighbours.h -- Verlet neighbour list on a cell-linked list (internal).
 *
 * The list holds, for each particle, every other particle closer than
 * radius = support (2h) + skin at the last build (Verlet 1967), found in the
 * particle's own and the 8 adjacent cells of side >= radius, so a build is
 * O(N).  It stays complete until some particle has moved more than skin/2
 * since the build (nbr_prepare says when).  It is full (both directions)
 * in compressed rows, so every interaction loop is a gather over a
 * particle's own row (no atomics).  Periodicity in x uses minimum-image
 * distances; the period must hold at least 3 cells (the skin is shortened
 * when a narrow period needs it), so no pair is seen through two images.
 *
 * Summation order.  Each step, the pairs with r < support are summed in
 * the order in which a search on cells of side = support would visit them
 * (the order of the solver before the Verlet list, kept so that results are
 * bitwise the same): cells row-major over the 3 x 3 block of b around a,
 * then solver index b.  Those "order cells" float with the bounding box of
 * the step (x0 = xmin - cell/2); each particle's order cell is computed
 * every step (nbr_prepare, O(N)) and each row kept sorted by
 * nbr_key(a, b) = (dy, dx, b).  When a particle's order cell changes, its
 * row and the rows it is in are marked dirty (nbr_prepare); a dirty row is
 * checked and re-sorted if needed (nbr_fix_row) before it is summed, so the
 * pair passes themselves do no ordering work.
 * Every pair is listed once per row, so a key's cell part only ties for
 * pairs in one cell, which b then orders.
 */
#ifndef SPHSOIL_NEIGHBOURS_H
#define SPHSOIL_NEIGHBOURS_H

#include <stddef.h>
#include <stdint.h>

/* Cell geometry: ix = (long)((x - x0) inv_cx) clamped to [0, nx). */
typedef struct nbr_geom {
  double x0, y0;         /* lower-left corner of cell (0, 0), m */
  double inv_cx, inv_cy; /* 1 / cell sides, 1/m */
  long nx, ny;
} nbr_geom;

typedef struct nbr_grid {
  nbr_geom g;
  size_t ncells_cap;
  uint32_t *cell_start; /* ncells + 1 */
  uint32_t *cell_part;  /* n: particles sorted by cell */
  uint32_t *part_cell;  /* n: cell of each particle */
  size_t cap_n;
} nbr_grid;

typedef struct nbr_periodic {
  int on;
  double xmin, xmax; /* period = xmax - xmin */
} nbr_periodic;

typedef struct nbr_list {
  size_t n;       /* particles of the last build */
  double support; /* m, interaction radius (2h) */
  double radius;  /* m, list radius of the last build: support + skin (shortened) */
  int valid;      /* 0: the list must be rebuilt whatever the positions */
  int periodic;
  int keep_w; /* also store W of the interacting pairs (aw) */
  /* When sep_tag is set: no entry between two particles whose tags are
   * both nonzero and whose groups differ (the particles of two wall
   * bodies, lib/walls.c); the arrays are the caller's, n long. */
  const uint8_t *sep_tag;
  const int32_t *sep_group;
  /* When sep_pair is set instead (sep_tag ignored): no entry between a
   * particle of group i and one of group j where sep_pair[i sep_ngroups +
   * j] (the bodies of a friction interface, lib/contact.c). */
  const uint8_t *sep_pair;
  size_t sep_ngroups;
  size_t omp_min; /* loops over fewer particles run on one thread */
  size_t cap_n, cap_pairs;
  uint64_t *start; /* n + 1 row offsets */
  uint32_t *j;     /* list entries (self excluded), each row sorted by nbr_key */
  double *xb;      /* 2n, positions at the last build */
  nbr_geom order;  /* order cells of this step (side = support) */
  int32_t *cxy;    /* 2n, order cell (ix, iy) of each particle this step */
  uint8_t *moved;  /* n, 1: the order cell changed at this step */
  uint8_t *dirty;  /* n, 1: row a may be out of order (a or a neighbour moved) */
  double bb[4];    /* bounding box of this step: xmin ymin xmax ymax */
  int bb_given;    /* 1: the caller has put the box of pos into bb (the drift
                        forms it as it moves the particles), -1: a position
                        there was not finite; nbr_prepare uses it once */
  /* Kernel values of the current positions, per list entry (slot q of
   * row a is the pair (a, j[q])); exactly 0 for entries at r >= support,
   * which therefore add exact zeros to every sum. */
  uint32_t *cnt; /* n, interacting pairs (r < support) in row a */
  double *af;    /* F_ab = (dW/dr)/r: grad_a W_ab = F_ab (x_a - x_b); lw = 0 only.
                      * The solver's pair passes keep m_b F_ab there (and in gf). */
  double *aw;    /* W_ab (only when keep_w) */
  size_t cap_af;
  /* Lane-major rows for the SIMD pair passes (lib/pairs.h), lw > 0
   * (nbr_lanes_layout): the rows of each group of lw particles g lw ..
   * g lw + lw - 1 interleaved, entry q of particle g lw + i in slot
   * goff[g] + q lw + i, every row padded to the group's longest with the
   * particle's own index, so that one SIMD load takes entry q of lw rows
   * (no index gather, no scatter of F).  gj mirrors j (nbr_lanes_copy
   * after a row of the group was re-sorted); gf holds F in place of af,
   * gw W in place of aw (when keep_w).
   * Same entries in the same order: the sums keep their bits. */
  int lw;                     /* 0: no lane layout (F in af) */
  uint64_t builds, lanes_for; /* nbr_build count; the build the layout is for */
  size_t ngroups, cap_groups, cap_slots;
  uint64_t *goff;  /* ngroups + 1 slot offsets */
  uint32_t *gj;    /* slots: b */
  double *gf;      /* slots: F_ab, m_b F_ab in the solver (0 in the padding) */
  double *gw;      /* slots: W_ab (only when keep_w) */
  uint8_t *gstale; /* ngroups: 1, copy the rows before use */
  nbr_grid grid;   /* list cells (side >= radius), used by builds */
} nbr_list;

struct kernel;

void nbr_init(nbr_list *l);
void nbr_free(nbr_list *l);

/*
 * Bounding box, order cells and staleness of the list for positions pos
 * (2n) and interaction radius support.  Returns 0 (the list serves pos),
 * 1 (rebuild with nbr_build), -2 (a position is not finite, or the box
 * needs more than max_cells order cells) or -3 (the period holds fewer
 * than 3 cells of the support).
 */
int nbr_prepare(nbr_list *l, const double *pos, size_t n, double support, const nbr_periodic *per,
                size_t max_cells, int nthreads);

/*
 * Build the list for n particles at pos (2n), interaction radius support
 * and Verlet skin (m, >= 0; 0: the list serves these positions only).
 * Calls nbr_prepare itself.  Returns 0; -1 out of memory; -2 / -3 as
 * nbr_prepare.  max_cells bounds the grids (a particle flying far away
 * would otherwise ask for a huge grid).
 */
int nbr_build(nbr_list *l, const double *pos, size_t n, double support, double skin,
              const nbr_periodic *per, size_t max_cells, int nthreads);

/* Kernel values of the current positions (after nbr_prepare returned 0, or
 * nbr_build): af (and aw) per entry, cnt.  Returns the number of
 * interacting pairs.  The solver fuses this into its first pair pass
 * (lib/mechanics.c). */
uint64_t nbr_select(nbr_list *l, const double *pos, const struct kernel *k, const nbr_periodic *per,
                    int nthreads);

/* Summation-order key of entry b in row a: (dy + 2, dx + 2, b) of the
 * order cells, dx and dy clamped to [-2, 2] (pairs closer than the
 * support have |dx|, |dy| <= 1; the clamp only orders skin entries). */
static inline uint64_t nbr_key(const nbr_list *l, size_t a, uint32_t b)
{
  const int32_t *c = l->cxy;
  long dx = (long)c[2 * (size_t)b] - (long)c[2 * a];
  long dy = (long)c[2 * (size_t)b + 1] - (long)c[2 * a + 1];
  if (l->periodic) {
    const long half = l->order.nx / 2;
    if (dx > half)
      dx -= l->order.nx;
    else if (dx < -half)
      dx += l->order.nx;
  }
  dx = dx < -2 ? -2 : dx > 2 ? 2 : dx;
  dy = dy < -2 ? -2 : dy > 2 ? 2 : dy;
  return ((uint64_t)((dy + 2) * 5 + (dx + 2)) << 32) | b;
}

/* Sort row a by nbr_key (after some keys changed). */
void nbr_sort_row(nbr_list *l, size_t a);

/* Restore the summation order of row a if it is dirty (cheap otherwise).
 * Returns 1 if the row was re-sorted. */
static inline int nbr_fix_row(nbr_list *l, size_t a)
{
  if (!l->dirty[a])
    return 0;
  l->dirty[a] = 0;
  uint64_t prev = 0;
  for (uint64_t q = l->start[a]; q < l->start[a + 1]; q++) {
    const uint64_t key = nbr_key(l, a, l->j[q]);
    if (key < prev) {
      nbr_sort_row(l, a);
      return 1;
    }
    prev = key;
  }
  return 0;
}

/*
 * Pair-value storage for lane width lw: 0, F per list entry (af); > 0,
 * the lane-major layout of the current build (goff, gj, gf; af freed),
 * every group marked stale.  Cheap when nothing changed.  Returns 0 or -1
 * (out of memory).
 */
int nbr_lanes_layout(nbr_list *l, int lw);

/* Copy the rows of group g into gj (after a build or a re-sort). */
static inline void nbr_lanes_copy(nbr_list *l, size_t g)
{
  const size_t lw = (size_t)l->lw, a0 = g * lw, a1 = a0 + lw < l->n ? a0 + lw : l->n;
  const size_t len = (size_t)(l->goff[g + 1] - l->goff[g]) / lw;
  uint32_t *restrict dst = l->gj + l->goff[g];
  for (size_t a = a0; a < a1; a++) {
    const uint32_t *restrict row = l->j + l->start[a];
    const size_t m = (size_t)(l->start[a + 1] - l->start[a]), i = a - a0;
    for (size_t q = 0; q < m; q++)
      dst[q * lw + i] = row[q];
    for (size_t q = m; q < len; q++)
      dst[q * lw + i] = (uint32_t)a;
  }
  l->gstale[g] = 0;
}

/* x_a - x_b with the minimum image in x when periodic. */
static inline double nbr_dx(const nbr_periodic *per, double xa, double xb)
{
  double d = xa - xb;
  if (per->on) {
    const double L = per->xmax - per->xmin;
    if (d > 0.5 * L)
      d -= L;
    else if (d < -0.5 * L)
      d += L;
  }
  return d;
}

/* Bin particles by cell (counting sort) and return a permutation that
 * orders them by cell, row-major, for memory locality: perm[new] = old.
 * Returns 0 or -1 (out of memory / grid too large). */
int nbr_cell_order(const double *pos, size_t n, double cell, size_t max_cells, uint32_t *perm);

#endif
