/*
 * geometry.c -- lattice fill of bodies, point-in-polygon, overlap search.
 *
 * The half-open rule of geometry.h is implemented by testing each node
 * shifted by (tol, tol / pi), tol = 1e-9 dx, up and to the right: with the
 * crossing-number
 * test (Franklin's PNPOLY, a ray to +x, an edge counted when exactly one of
 * its end points lies above the ray) a point exactly on a lower or left edge
 * is inside and one on an upper or right edge is outside, so two regions
 * sharing an edge partition the nodes on it.  The shift must not be
 * parallel to an edge, or a node on that edge would stay on it and rounding
 * would decide: (1, 1) fails for 45 degree edges, hence the slope 1 / pi.
 * Rectangles use the same test written out, so a rectangle and the
 * equivalent polygon get the same nodes.
 *
 * Points bodies keep the order in which their points are given.
 */
#include "geometry.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define GEOM_TOL 1e-9                  /* boundary tolerance, in units of dx */
#define GEOM_SLOPE 0.31830988618379067 /* 1 / pi: y shift / x shift */

int geom_point_in_polygon(const double *vert, size_t nvert, double x, double y, double tol)
{
  const double px = x + tol, py = y + GEOM_SLOPE * tol;
  size_t i, j;
  int inside = 0;
  if (nvert < 3)
    return 0;
  for (i = 0, j = nvert - 1; i < nvert; j = i++) {
    const double xi = vert[2 * i], yi = vert[2 * i + 1];
    const double xj = vert[2 * j], yj = vert[2 * j + 1];
    if ((yi > py) != (yj > py)) {
      const double xint = (xj - xi) * (py - yi) / (yj - yi) + xi;
      if (px < xint)
        inside = !inside;
    }
  }
  return inside;
}

static int in_rect(const double r[4], double x, double y, double tol)
{
  const double px = x + tol, py = y + GEOM_SLOPE * tol;
  return px >= r[0] && px < r[2] && py >= r[1] && py < r[3];
}

/* Bounding box of a lattice body, and the node index range covering it
 * (one node of margin each side; the exact test decides). */
typedef struct node_range {
  long i0, i1, j0, j1; /* inclusive */
} node_range;

static void body_bbox(const cfg_body *b, double bb[4])
{
  size_t k;
  if (b->shape == SHAPE_RECTANGLE) {
    memcpy(bb, b->rect, 4 * sizeof(double));
    return;
  }
  bb[0] = bb[2] = b->nvert ? b->vert[0] : 0.0;
  bb[1] = bb[3] = b->nvert ? b->vert[1] : 0.0;
  for (k = 1; k < b->nvert; k++) {
    bb[0] = fmin(bb[0], b->vert[2 * k]);
    bb[2] = fmax(bb[2], b->vert[2 * k]);
    bb[1] = fmin(bb[1], b->vert[2 * k + 1]);
    bb[3] = fmax(bb[3], b->vert[2 * k + 1]);
  }
}

/* Returns 0, or -1 when the range holds more than GEOM_MAX_NODES nodes or
 * is not finite. */
static int body_range(const cfg_case *c, const cfg_body *b, node_range *r)
{
  double bb[4], fi0, fi1, fj0, fj1;
  body_bbox(b, bb);
  fi0 = floor((bb[0] - c->offset[0]) / c->dx) - 1.0;
  fi1 = ceil((bb[2] - c->offset[0]) / c->dx) + 1.0;
  fj0 = floor((bb[1] - c->offset[1]) / c->dx) - 1.0;
  fj1 = ceil((bb[3] - c->offset[1]) / c->dx) + 1.0;
  if (!(isfinite(fi0) && isfinite(fi1) && isfinite(fj0) && isfinite(fj1)) ||
      (fi1 - fi0 + 1.0) * (fj1 - fj0 + 1.0) > (double)GEOM_MAX_NODES || fabs(fi0) > 1e15 ||
      fabs(fi1) > 1e15 || fabs(fj0) > 1e15 || fabs(fj1) > 1e15)
    return -1;
  r->i0 = (long)fi0;
  r->i1 = (long)fi1;
  r->j0 = (long)fj0;
  r->j1 = (long)fj1;
  return 0;
}

static int node_in_body(const cfg_body *b, double x, double y, double tol)
{
  if (b->shape == SHAPE_RECTANGLE)
    return in_rect(b->rect, x, y, tol);
  return geom_point_in_polygon(b->vert, b->nvert, x, y, tol);
}

/* Visit the nodes of body ib in case order; pos (may be NULL) gets 2 per
 * node.  Returns the count, or SIZE_MAX when the body is too large. */
static size_t visit_body(const cfg_case *c, size_t ib, double *pos)
{
  const cfg_body *b = &c->bodies[ib];
  const double tol = GEOM_TOL * c->dx;
  node_range r;
  size_t n = 0;
  long i, j;

  if (b->shape == SHAPE_POINTS) {
    if (pos)
      memcpy(pos, b->points, 2 * b->npoints * sizeof(double));
    return b->npoints;
  }
  if (!(c->dx > 0.0) || body_range(c, b, &r) != 0)
    return SIZE_MAX;
  for (j = r.j0; j <= r.j1; j++) {
    const double y = c->offset[1] + (double)j * c->dx;
    for (i = r.i0; i <= r.i1; i++) {
      const double x = c->offset[0] + (double)i * c->dx;
      if (node_in_body(b, x, y, tol)) {
        if (pos) {
          pos[2 * n] = x;
          pos[2 * n + 1] = y;
        }
        n++;
      }
    }
  }
  return n;
}

size_t geom_count_body(const cfg_case *c, size_t ibody)
{
  if (!c || ibody >= c->nbodies)
    return 0;
  return visit_body(c, ibody, NULL);
}

void geom_free(geom_particles *g)
{
  if (!g)
    return;
  free(g->pos);
  free(g->volume);
  free(g->body);
  memset(g, 0, sizeof *g);
}

int geom_fill(const cfg_case *c, size_t max_particles, geom_particles *out, char *err,
              size_t errlen)
{
  size_t ib, total = 0, k;
  memset(out, 0, sizeof *out);
  if (err && errlen)
    err[0] = '\0';
  for (ib = 0; ib < c->nbodies; ib++) {
    size_t nb = geom_count_body(c, ib);
    if (nb == SIZE_MAX) {
      if (err)
        snprintf(err, errlen, "body '%s' needs more than %d lattice nodes", c->bodies[ib].name,
                 GEOM_MAX_NODES);
      return -1;
    }
    total += nb;
    if (max_particles > 0 && total > max_particles) {
      if (err)
        snprintf(err, errlen, "the case has more than %zu particles (the limit)", max_particles);
      return -1;
    }
  }
  out->pos = malloc((total ? total : 1) * 2 * sizeof(double));
  out->volume = malloc((total ? total : 1) * sizeof(double));
  out->body = malloc((total ? total : 1) * sizeof(int));
  if (!out->pos || !out->volume || !out->body) {
    geom_free(out);
    if (err)
      snprintf(err, errlen, "out of memory for %zu particles", total);
    return -1;
  }
  k = 0;
  for (ib = 0; ib < c->nbodies; ib++) {
    const cfg_body *b = &c->bodies[ib];
    size_t nb = visit_body(c, ib, out->pos + 2 * k), m;
    const double vol = b->shape == SHAPE_POINTS ? b->particle_volume : c->dx * c->dx;
    for (m = 0; m < nb; m++) {
      out->volume[k + m] = vol;
      out->body[k + m] = (int)ib;
    }
    k += nb;
  }
  out->n = k;
  return 0;
}

/* ---- overlap search: a hashed cell grid of cell size dx / 2 ---- */

static uint64_t cell_hash(int64_t ci, int64_t cj)
{
  uint64_t h = (uint64_t)ci * 0x9E3779B97F4A7C15ull;
  h ^= (uint64_t)cj + 0x632BE59BD9B4E019ull + (h << 6) + (h >> 2);
  h ^= h >> 29;
  return h * 0xBF58476D1CE4E5B9ull;
}

int geom_find_overlap(const cfg_case *c, const geom_particles *g, size_t *a, size_t *b)
{
  const double rmin = 0.5 * c->dx, r2 = rmin * rmin;
  double x0 = 0.0, y0 = 0.0, cellx = rmin, period = 0.0;
  int64_t ncx = 0, *ci = NULL, *cj = NULL;
  size_t *start = NULL, *order = NULL, nbucket = 1, k, best_a = SIZE_MAX, best_b = SIZE_MAX;
  const int periodic = c->periodic_x && c->period[1] > c->period[0];
  int found = 0;

  if (g->n < 2)
    return 0;
  while (nbucket < 2 * g->n)
    nbucket <<= 1;
  ci = malloc(g->n * sizeof *ci);
  cj = malloc(g->n * sizeof *cj);
  start = calloc(nbucket + 1, sizeof *start);
  order = malloc(g->n * sizeof *order);
  if (!ci || !cj || !start || !order) {
    free(ci);
    free(cj);
    free(start);
    free(order);
    return -1;
  }

  x0 = g->pos[0];
  y0 = g->pos[1];
  for (k = 1; k < g->n; k++) {
    x0 = fmin(x0, g->pos[2 * k]);
    y0 = fmin(y0, g->pos[2 * k + 1]);
  }
  if (periodic) {
    period = c->period[1] - c->period[0];
    ncx = (int64_t)floor(period / rmin);
    if (ncx < 1)
      ncx = 1;
    cellx = period / (double)ncx; /* >= rmin */
    x0 = c->period[0];
  }
  for (k = 0; k < g->n; k++) {
    double fx = floor((g->pos[2 * k] - x0) / cellx), fy = floor((g->pos[2 * k + 1] - y0) / rmin);
    ci[k] = (int64_t)fmax(fmin(fx, 4e18), -4e18);
    cj[k] = (int64_t)fmax(fmin(fy, 4e18), -4e18);
    if (periodic)
      ci[k] = ((ci[k] % ncx) + ncx) % ncx;
    start[(cell_hash(ci[k], cj[k]) & (nbucket - 1)) + 1]++;
  }
  for (k = 0; k < nbucket; k++)
    start[k + 1] += start[k];
  {
    size_t *fill = malloc(nbucket * sizeof *fill);
    if (!fill) {
      free(ci);
      free(cj);
      free(start);
      free(order);
      return -1;
    }
    memcpy(fill, start, nbucket * sizeof *fill);
    for (k = 0; k < g->n; k++)
      order[fill[cell_hash(ci[k], cj[k]) & (nbucket - 1)]++] = k;
    free(fill);
  }

  for (k = 0; k < g->n && !found; k++) {
    int di, dj;
    for (dj = -1; dj <= 1; dj++) {
      for (di = -1; di <= 1; di++) {
        int64_t ni = ci[k] + di, nj = cj[k] + dj;
        size_t hb, m;
        if (periodic)
          ni = ((ni % ncx) + ncx) % ncx;
        hb = cell_hash(ni, nj) & (nbucket - 1);
        for (m = start[hb]; m < start[hb + 1]; m++) {
          size_t q = order[m];
          double ddx, ddy;
          if (q <= k || g->body[q] == g->body[k])
            continue;
          ddx = g->pos[2 * q] - g->pos[2 * k];
          ddy = g->pos[2 * q + 1] - g->pos[2 * k + 1];
          if (periodic)
            ddx -= period * floor(ddx / period + 0.5);
          if (ddx * ddx + ddy * ddy < r2 && q < best_b) {
            best_a = k;
            best_b = q;
            found = 1;
          }
        }
      }
    }
  }
  free(ci);
  free(cj);
  free(start);
  free(order);
  if (found) {
    if (a)
      *a = best_a;
    if (b)
      *b = best_b;
  }
  return found;
}
