/*
 * neighbours.c -- Verlet neighbour list on a cell-linked list (Hockney &
 * Eastwood 1988; Verlet 1967; Monaghan 1992 section 6).  See neighbours.h.
 *
 * The paper (Ono et al. 2006, section 4.1) names its O(N^2) search as the
 * bottleneck; this one is O(N): a counting sort into cells of side >=
 * 2h + skin, then each particle scans its 3 x 3 block of cells and sorts
 * the row into summation order (keys formed once per entry: re-forming
 * them in every comparison cost 7 % of a step at 1 m/s in the bench; a
 * 5 x 5 scan of the order cells, which yields sorted rows, tests 2.5 times
 * more candidates and was slower still).  Rows are built in two passes
 * (count, then fill) so that the list is one contiguous block and every
 * row is written by exactly one thread.
 *
 * Why a Verlet list (measured with bench/bench.c):
 * the cell search visits 9 cells of side 2h, 9 / pi = 2.9 candidates per
 * neighbour, and it ran twice per step (count, fill): 48 % of the step on
 * 1e3 particles.  With the skin the search runs once every many steps, and
 * a step tests only the ~30 entries of each row.
 */
#include "neighbours.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "bigmem.h"
#include "kernel.h"

void nbr_init(nbr_list *l)
{
  memset(l, 0, sizeof *l);
}

static void grid_free(nbr_grid *g)
{
  free(g->cell_start);
  free(g->cell_part);
  free(g->part_cell);
  memset(g, 0, sizeof *g);
}

void nbr_free(nbr_list *l)
{
  if (!l)
    return;
  free(l->start);
  free(l->j);
  free(l->xb);
  free(l->cxy);
  free(l->moved);
  free(l->dirty);
  free(l->cnt);
  free(l->af);
  free(l->aw);
  free(l->goff);
  free(l->gj);
  free(l->gf);
  free(l->gw);
  free(l->gstale);
  grid_free(&l->grid);
  memset(l, 0, sizeof *l);
}

/* Replace *p by a block of n elements, contents not kept (so that the old
 * and the new block are never both resident). */
static int renew(void **p, size_t n, size_t elem)
{
  free(*p);
  *p = bigmem_malloc(n ? n : 1, elem);
  return *p ? 0 : -1;
}

/* Bounding box (xmin ymin xmax ymax); -2 if a position is not finite. */
static int bounds(const double *pos, size_t n, double bb[4], int nthreads, size_t omp_min)
{
  double x0 = pos[0], y0 = pos[1], x1 = pos[0], y1 = pos[1];
  int bad = 0;
#pragma omp parallel for num_threads(nthreads) schedule(static) if (n > omp_min)                   \
    reduction(min                                                                                  \
              : x0, y0) reduction(max                                                              \
                                  : x1, y1) reduction(|                                            \
                                                      : bad)
  for (size_t a = 0; a < n; a++) {
    const double x = pos[2 * a], y = pos[2 * a + 1];
    bad |= !isfinite(x) || !isfinite(y);
    x0 = x < x0 ? x : x0;
    x1 = x > x1 ? x : x1;
    y0 = y < y0 ? y : y0;
    y1 = y > y1 ? y : y1;
  }
  if (bad || !isfinite(x0) || !isfinite(x1) || !isfinite(y0) || !isfinite(y1))
    return -2;
  bb[0] = x0;
  bb[1] = y0;
  bb[2] = x1;
  bb[3] = y1;
  return 0;
}

/* When the box would need more than max_cells cells of side cell (debris
 * flying far from the bulk), shrink it to a window of that many cells
 * around the mean position.  Particles outside are binned into the edge
 * cells (cell_of clamps): clamping is monotone and moves two cells no
 * further apart, so every pair within the radius is still in adjacent
 * cells and the search stays exact; only its cost grows with the number of
 * particles outside.  The mean is summed serially, so the window (and the
 * order of the neighbour rows) does not depend on the thread count. */
static void fit_window(double bb[4], const double *pos, size_t n, double cell, size_t max_cells)
{
  const double nx = (bb[2] - bb[0]) / cell + 3.0, ny = (bb[3] - bb[1]) / cell + 3.0;
  if (nx * ny <= 0.5 * (double)max_cells)
    return;
  double mx = 0.0, my = 0.0;
  for (size_t a = 0; a < n; a++) {
    mx += pos[2 * a];
    my += pos[2 * a + 1];
  }
  mx /= (double)n;
  my /= (double)n;
  const double half = 0.5 * cell * (sqrt(0.5 * (double)max_cells) - 3.0);
  bb[0] = fmax(bb[0], mx - half);
  bb[2] = fmin(bb[2], mx + half);
  bb[1] = fmax(bb[1], my - half);
  bb[3] = fmin(bb[3], my + half);
  if (bb[2] < bb[0])
    bb[2] = bb[0];
  if (bb[3] < bb[1])
    bb[3] = bb[1];
}

/* Cells of side cell over the box bb (periodic: the period in x, cut into
 * a whole number of cells).  Returns 0, -2 (too many cells) or -3. */
static int geometry(nbr_geom *g, const double bb[4], double cell, const nbr_periodic *per,
                    size_t max_cells)
{
  double cx = cell;
  if (per && per->on) {
    const double L = per->xmax - per->xmin;
    const long nx = (long)floor(L / cell);
    if (nx < 3)
      return -3;
    g->nx = nx;
    cx = L / (double)nx;
    g->x0 = per->xmin;
  } else {
    g->x0 = bb[0] - 0.5 * cell;
    const double span = (bb[2] - g->x0) / cell + 1.0;
    if (span > (double)max_cells)
      return -2;
    g->nx = (long)span + 1;
  }
  g->y0 = bb[1] - 0.5 * cell;
  const double spany = (bb[3] - g->y0) / cell + 1.0;
  if (spany > (double)max_cells || (double)g->nx * (spany + 1.0) > (double)max_cells)
    return -2;
  g->ny = (long)spany + 1;
  g->inv_cx = 1.0 / cx;
  g->inv_cy = 1.0 / cell;
  return 0;
}

static inline void cell_of(const nbr_geom *g, double x, double y, long *ixo, long *iyo)
{
  long ix = (long)((x - g->x0) * g->inv_cx);
  long iy = (long)((y - g->y0) * g->inv_cy);
  ix = ix < 0 ? 0 : ix >= g->nx ? g->nx - 1 : ix;
  iy = iy < 0 ? 0 : iy >= g->ny ? g->ny - 1 : iy;
  *ixo = ix;
  *iyo = iy;
}

/* Counting sort of the particles into the cells of gm: cell_start,
 * cell_part (stable: a cell's particles in index order), part_cell. */
static int grid_fill(nbr_grid *g, const nbr_geom *gm, const double *pos, size_t n)
{
  g->g = *gm;
  const size_t ncells = (size_t)gm->nx * (size_t)gm->ny;
  if (g->ncells_cap < ncells + 1) {
    if (renew((void **)&g->cell_start, ncells + 1, sizeof *g->cell_start)) {
      g->ncells_cap = 0;
      return -1;
    }
    g->ncells_cap = ncells + 1;
  }
  if (g->cap_n < n) {
    if (renew((void **)&g->cell_part, n, sizeof *g->cell_part) ||
        renew((void **)&g->part_cell, n, sizeof *g->part_cell)) {
      g->cap_n = 0;
      return -1;
    }
    g->cap_n = n;
  }
  memset(g->cell_start, 0, (ncells + 1) * sizeof *g->cell_start);
  for (size_t a = 0; a < n; a++) {
    long ix, iy;
    cell_of(gm, pos[2 * a], pos[2 * a + 1], &ix, &iy);
    const uint32_t c = (uint32_t)(iy * gm->nx + ix);
    g->part_cell[a] = c;
    g->cell_start[c + 1]++;
  }
  for (size_t c = 0; c < ncells; c++)
    g->cell_start[c + 1] += g->cell_start[c];
  uint32_t *fill = malloc((ncells ? ncells : 1) * sizeof *fill);
  if (!fill)
    return -1;
  memcpy(fill, g->cell_start, ncells * sizeof *fill);
  for (size_t a = 0; a < n; a++)
    g->cell_part[fill[g->part_cell[a]]++] = (uint32_t)a;
  free(fill);
  return 0;
}

int nbr_prepare(nbr_list *l, const double *pos, size_t n, double support, const nbr_periodic *per,
                size_t max_cells, int nthreads)
{
  l->support = support;
  l->periodic = per && per->on;
  if (n == 0) {
    l->bb_given = 0;
    l->order.nx = l->order.ny = 0;
    return l->valid && l->n == 0 ? 0 : 1;
  }
  const size_t omp_min = l->omp_min;
  int rc = l->bb_given ? (l->bb_given > 0 ? 0 : -2) : bounds(pos, n, l->bb, nthreads, omp_min);
  l->bb_given = 0;
  if (rc == 0) {
    /* the window for the list's larger radius (skin) also fits the order's */
    fit_window(l->bb, pos, n, support, max_cells);
    rc = geometry(&l->order, l->bb, support, per, max_cells);
  }
  if (rc)
    return rc;
  if (l->cap_n < n + 1) {
    /* a new size: the list goes too */
    const size_t nc = n + 1;
    l->valid = 0;
    l->cap_n = 0;
    if (renew((void **)&l->start, nc, sizeof *l->start) ||
        renew((void **)&l->xb, 2 * nc, sizeof *l->xb) ||
        renew((void **)&l->cxy, 2 * nc, sizeof *l->cxy) ||
        renew((void **)&l->moved, nc, sizeof *l->moved) ||
        renew((void **)&l->dirty, nc, sizeof *l->dirty) ||
        renew((void **)&l->cnt, nc, sizeof *l->cnt))
      return -1;
    memset(l->dirty, 0, nc * sizeof *l->dirty);
    l->cap_n = nc;
  }
  const int fresh = l->valid && l->n == n;
  const double half = 0.5 * (l->radius - l->support);
  const nbr_geom og = l->order;
  int32_t *restrict cxy = l->cxy;
  uint8_t *restrict moved = l->moved;
  const double *restrict xb = l->xb;
  double d2max = 0.0;
  long nmoved = 0;
#pragma omp parallel for num_threads(nthreads) schedule(static) if (n > omp_min) \
    reduction(max : d2max) reduction(+ : nmoved)
  for (size_t a = 0; a < n; a++) {
    long ix, iy;
    cell_of(&og, pos[2 * a], pos[2 * a + 1], &ix, &iy);
    if (fresh) {
      const int mv = cxy[2 * a] != (int32_t)ix || cxy[2 * a + 1] != (int32_t)iy;
      moved[a] = (uint8_t)mv;
      nmoved += mv;
      const double dx = nbr_dx(per, pos[2 * a], xb[2 * a]);
      const double dy = pos[2 * a + 1] - xb[2 * a + 1];
      const double d2 = dx * dx + dy * dy;
      d2max = d2 > d2max ? d2 : d2max;
    }
    cxy[2 * a] = (int32_t)ix;
    cxy[2 * a + 1] = (int32_t)iy;
  }
  const int stale = !(fresh && half > 0.0 && d2max <= half * half);
  if (!stale && nmoved > 0) {
    /* the keys of a's row and of every row holding a changed (the list is
     * symmetric: the rows holding a are those of a's entries) */
    for (size_t a = 0; a < n; a++) {
      if (!moved[a])
        continue;
      l->dirty[a] = 1;
      for (uint64_t q = l->start[a]; q < l->start[a + 1]; q++)
        l->dirty[l->j[q]] = 1;
    }
  }
  return stale;
}

/* Scan the (2 reach + 1)^2 block of cells around particle a for entries
 * closer than sqrt(r2max), row-major, each cell's particles in index
 * order, but for those l->sep_tag leaves out.  When out_j is NULL only
 * counts. */
static size_t scan(const nbr_list *l, const nbr_grid *g, const double *pos, size_t a, double r2max,
                   const nbr_periodic *per, long reach, uint32_t *out_j)
{
  /* the entries left out (nbr_list.sep_tag) */
  const uint8_t *tag = !l->sep_pair && l->sep_tag && l->sep_tag[a] ? l->sep_tag : NULL;
  const uint8_t *pr = l->sep_pair ? l->sep_pair + (size_t)l->sep_group[a] * l->sep_ngroups : NULL;
  const int32_t ga = tag ? l->sep_group[a] : 0;
  const double xa = pos[2 * a], ya = pos[2 * a + 1];
  const long c = (long)g->part_cell[a];
  const long nx = g->g.nx, ny = g->g.ny;
  const long ix = c % nx, iy = c / nx;
  const int periodic = per && per->on;
  size_t cnt = 0;
  for (long dy = -reach; dy <= reach; dy++) {
    const long jy = iy + dy;
    if (jy < 0 || jy >= ny)
      continue;
    for (long dxc = -reach; dxc <= reach; dxc++) {
      long jx = ix + dxc;
      if (periodic) {
        if (jx < 0)
          jx += nx;
        else if (jx >= nx)
          jx -= nx;
      } else if (jx < 0 || jx >= nx) {
        continue;
      }
      const size_t cc = (size_t)(jy * nx + jx);
      for (uint32_t q = g->cell_start[cc]; q < g->cell_start[cc + 1]; q++) {
        const uint32_t b = g->cell_part[q];
        if (b == a)
          continue;
        const double rx = periodic ? nbr_dx(per, xa, pos[2 * b]) : xa - pos[2 * b];
        const double ry = ya - pos[2 * b + 1];
        if (rx * rx + ry * ry >= r2max)
          continue;
        if (tag && tag[b] && l->sep_group[b] != ga)
          continue;
        if (pr && pr[l->sep_group[b]])
          continue;
        if (out_j)
          out_j[cnt] = b;
        cnt++;
      }
    }
  }
  return cnt;
}

/* Rows come out of a scan or the previous step nearly sorted, so insertion
 * sort is close to linear; Shell's gaps (Ciura 2001) bound the cost of
 * long rows in clustered regions.  Keys are unique: any correct sort gives
 * the same row. */
void nbr_sort_row(nbr_list *l, size_t a)
{
  static const size_t gaps[] = {701, 301, 132, 57, 23, 10, 4, 1};
  uint32_t *j = l->j + l->start[a];
  const size_t m = (size_t)(l->start[a + 1] - l->start[a]);
  for (size_t gi = 0; gi < sizeof gaps / sizeof gaps[0]; gi++) {
    const size_t gap = gaps[gi];
    if (gap >= m || (gap > 1 && m <= 64))
      continue;
    for (size_t i = gap; i < m; i++) {
      const uint32_t v = j[i];
      const uint64_t kv = nbr_key(l, a, v);
      size_t t = i;
      while (t >= gap && nbr_key(l, a, j[t - gap]) > kv) {
        j[t] = j[t - gap];
        t -= gap;
      }
      j[t] = v;
    }
  }
}

/* A freshly scanned row into summation order: the keys are formed once
 * (key = order-cell offset << 32 | b, so sorting the keys sorts the row)
 * and insertion-sorted; the scan leaves them roughly bucketed. */
static void sort_new_row(nbr_list *l, size_t a, uint32_t *row, size_t m)
{
  uint64_t key[256];
  if (m > sizeof key / sizeof key[0]) {
    nbr_sort_row(l, a);
    return;
  }
  for (size_t i = 0; i < m; i++) {
    const uint64_t k = nbr_key(l, a, row[i]);
    size_t t = i;
    while (t > 0 && key[t - 1] > k) {
      key[t] = key[t - 1];
      t--;
    }
    key[t] = k;
  }
  for (size_t i = 0; i < m; i++)
    row[i] = (uint32_t)key[i];
}

int nbr_build(nbr_list *l, const double *pos, size_t n, double support, double skin,
              const nbr_periodic *per, size_t max_cells, int nthreads)
{
  l->valid = 0;
  int rc = nbr_prepare(l, pos, n, support, per, max_cells, nthreads);
  if (rc < 0)
    return rc;
  double radius = support + (skin > 0.0 ? skin : 0.0);
  if (per && per->on) {
    const double L = per->xmax - per->xmin;
    if (floor(L / radius) < 3.0) /* a narrow period: shorten the skin */
      radius = fmax(support, L / 3.0 * (1.0 - 1e-12));
  }
  l->n = n;
  l->radius = radius;
  if (n == 0) {
    l->valid = 1;
    return 0;
  }
  nbr_geom lg;
  rc = geometry(&lg, l->bb, radius, per, max_cells);
  if (rc)
    return rc;
  if (grid_fill(&l->grid, &lg, pos, n))
    return -1;
  const nbr_grid *g = &l->grid;
  const double r2max = radius * radius;
  const size_t omp_min = l->omp_min;
  l->start[0] = 0;
#pragma omp parallel for num_threads(nthreads) schedule(static) if (n > omp_min)
  for (size_t a = 0; a < n; a++)
    l->start[a + 1] = scan(l, g, pos, a, r2max, per, 1, NULL);
  for (size_t a = 0; a < n; a++)
    l->start[a + 1] += l->start[a];
  const size_t npairs = (size_t)l->start[n];
  if (npairs > l->cap_pairs || (l->keep_w && !l->aw)) {
    const size_t nc = npairs + npairs / 8 + 64;
    l->cap_pairs = 0;
    free(l->aw);
    l->aw = NULL;
    if (renew((void **)&l->j, nc, sizeof *l->j) ||
        (l->keep_w && renew((void **)&l->aw, nc, sizeof *l->aw)))
      return -1;
    l->cap_pairs = nc;
  }
  if (l->lw == 0 && l->cap_af < l->cap_pairs) { /* the lane layout has its own F */
    l->cap_af = 0;
    if (renew((void **)&l->af, l->cap_pairs, sizeof *l->af))
      return -1;
    l->cap_af = l->cap_pairs;
  }
  l->builds++;
#pragma omp parallel for num_threads(nthreads) schedule(static) if (n > omp_min)
  for (size_t a = 0; a < n; a++) {
    uint32_t *row = l->j + l->start[a];
    const size_t m = scan(l, g, pos, a, r2max, per, 1, row);
    sort_new_row(l, a, row, m);
    l->dirty[a] = 0;
    l->xb[2 * a] = pos[2 * a];
    l->xb[2 * a + 1] = pos[2 * a + 1];
  }
  l->valid = 1;
  return 0;
}

int nbr_lanes_layout(nbr_list *l, int lw)
{
  if (lw < 0)
    lw = 0;
  if (lw == l->lw && (lw == 0 || l->lanes_for == l->builds))
    return 0;
  l->lw = lw;
  if (lw == 0) {
    if (l->cap_af < l->cap_pairs) {
      l->cap_af = 0;
      if (renew((void **)&l->af, l->cap_pairs, sizeof *l->af))
        return -1;
      l->cap_af = l->cap_pairs;
    }
    return 0;
  }
  free(l->af); /* F lives in gf now */
  l->af = NULL;
  l->cap_af = 0;
  const size_t n = l->n, w = (size_t)lw, ng = (n + w - 1) / w;
  if (ng + 1 > l->cap_groups) {
    const size_t nc = ng + ng / 8 + 8;
    l->cap_groups = 0;
    if (renew((void **)&l->goff, nc + 1, sizeof *l->goff) ||
        renew((void **)&l->gstale, nc, sizeof *l->gstale))
      return -1;
    l->cap_groups = nc;
  }
  l->goff[0] = 0;
  for (size_t g = 0; g < ng; g++) {
    const size_t a0 = g * w, a1 = a0 + w < n ? a0 + w : n;
    uint64_t len = 0;
    for (size_t a = a0; a < a1; a++) {
      const uint64_t m = l->start[a + 1] - l->start[a];
      len = m > len ? m : len;
    }
    l->goff[g + 1] = l->goff[g] + len * w;
  }
  const size_t slots = (size_t)l->goff[ng];
  if (slots > l->cap_slots || (l->keep_w && !l->gw)) {
    const size_t nc = slots + slots / 8 + 64;
    l->cap_slots = 0;
    free(l->gw);
    l->gw = NULL;
    if (renew((void **)&l->gj, nc, sizeof *l->gj) || renew((void **)&l->gf, nc, sizeof *l->gf) ||
        (l->keep_w && renew((void **)&l->gw, nc, sizeof *l->gw)))
      return -1;
    l->cap_slots = nc;
  }
  memset(l->gstale, 1, ng);
  l->ngroups = ng;
  l->lanes_for = l->builds;
  return 0;
}

uint64_t nbr_select(nbr_list *l, const double *pos, const kernel *k, const nbr_periodic *per,
                    int nthreads)
{
  const size_t n = l->n;
  const double s2 = l->support * l->support;
  const size_t omp_min = l->omp_min;
  uint64_t total = 0;
#pragma omp parallel for num_threads(nthreads) schedule(static) reduction(+ : total) \
    if (n > omp_min)
  for (size_t a = 0; a < n; a++) {
    const double xa = pos[2 * a], ya = pos[2 * a + 1];
    nbr_fix_row(l, a);
    uint32_t c = 0;
    for (uint64_t q = l->start[a]; q < l->start[a + 1]; q++) {
      const uint32_t b = l->j[q];
      const double rx = nbr_dx(per, xa, pos[2 * b]);
      const double ry = ya - pos[2 * b + 1];
      const double r2 = rx * rx + ry * ry;
      double w = 0.0, f = 0.0;
      if (r2 < s2) {
        kernel_wf(k, sqrt(r2), &w, &f);
        c++;
      }
      l->af[q] = f;
      if (l->aw)
        l->aw[q] = w;
    }
    l->cnt[a] = c;
    total += c;
  }
  return total;
}

int nbr_cell_order(const double *pos, size_t n, double cell, size_t max_cells, uint32_t *perm)
{
  if (n == 0)
    return 0;
  nbr_grid g;
  memset(&g, 0, sizeof g);
  double bb[4];
  nbr_geom gm;
  int rc = bounds(pos, n, bb, 1, 0);
  if (rc == 0) {
    fit_window(bb, pos, n, cell, max_cells);
    rc = geometry(&gm, bb, cell, NULL, max_cells);
  }
  if (rc == 0)
    rc = grid_fill(&g, &gm, pos, n);
  if (rc == 0)
    memcpy(perm, g.cell_part, n * sizeof *perm);
  grid_free(&g);
  return rc ? -1 : 0;
}
