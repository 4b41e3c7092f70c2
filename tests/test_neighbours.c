/*
 * test_neighbours.c -- the Verlet list returns exactly the pairs of a
 * brute-force O(N^2) search, on random and lattice clouds, with and
 * without periodicity in x, also after the particles moved by less than
 * half the skin; kernel values stored with the pairs match; rows are in
 * the summation order of a fresh cell search; the list goes stale after
 * half a skin; the lane-major copy for the SIMD passes mirrors the rows.
 */
#include <check.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "kernel.h"
#include "neighbours.h"
#include "testutil.h"

static double urand(unsigned *state)
{
  *state = *state * 1103515245u + 12345u;
  return (double)((*state >> 8) & 0xFFFFFF) / (double)0x1000000;
}

typedef struct pair {
  uint32_t a, b;
} pair;

static int pair_cmp(const void *x, const void *y)
{
  const pair *p = x, *q = y;
  if (p->a != q->a)
    return p->a < q->a ? -1 : 1;
  return p->b < q->b ? -1 : (p->b > q->b);
}

static int skip_order_check; /* far_debris: the window changes the cells */

/* The summation order the list must reproduce: the order of a cell search
 * on cells of side = support laid over the bounding box (x0 = xmin -
 * support / 2; periodic: the period cut into floor(L / support) cells),
 * 3 x 3 block row-major, then index. */
static uint64_t ref_key(const double *pos, size_t n, const nbr_periodic *per, double support,
                        size_t a, size_t b)
{
  double xmin = pos[0], ymin = pos[1];
  for (size_t i = 0; i < n; i++) {
    xmin = fmin(xmin, pos[2 * i]);
    ymin = fmin(ymin, pos[2 * i + 1]);
  }
  double x0 = xmin - 0.5 * support, cx = support;
  long nx = 0;
  if (per->on) {
    const double L = per->xmax - per->xmin;
    nx = (long)floor(L / support);
    cx = L / (double)nx;
    x0 = per->xmin;
  }
  const double y0 = ymin - 0.5 * support;
  long dx = (long)((pos[2 * b] - x0) / cx) - (long)((pos[2 * a] - x0) / cx);
  const long dy = (long)((pos[2 * b + 1] - y0) / support) - (long)((pos[2 * a + 1] - y0) / support);
  if (per->on) {
    if (dx > nx / 2)
      dx -= nx;
    if (dx < -(nx / 2))
      dx += nx;
  }
  ck_assert(labs(dx) <= 1 && labs(dy) <= 1);
  return ((uint64_t)((dy + 1) * 3 + (dx + 1)) << 32) | b;
}

/* Compare the selected pairs with brute force at pos; returns the number
 * of pairs.  The list must have been prepared for pos. */
static size_t compare_with_brute(nbr_list *l, const double *pos, size_t n, const kernel *k,
                                 const nbr_periodic *per, int nthreads)
{
  const size_t np = (size_t)nbr_select(l, pos, k, per, nthreads);
  pair *got = malloc((np + 1) * sizeof *got);
  ck_assert_ptr_nonnull(got);
  size_t m = 0;
  const double s2 = k->support * k->support;
  for (size_t a = 0; a < n; a++) {
    uint64_t prev = 0;
    size_t in_row = 0;
    for (uint64_t q = l->start[a]; q < l->start[a + 1]; q++) {
      const uint32_t b = l->j[q];
      /* stored kernel values are those of the minimum-image distance, 0
       * beyond the support */
      const double rx = nbr_dx(per, pos[2 * a], pos[2 * b]);
      const double ry = pos[2 * a + 1] - pos[2 * b + 1];
      if (rx * rx + ry * ry >= s2) {
        ck_assert(l->af[q] == 0.0);
        if (l->aw)
          ck_assert(l->aw[q] == 0.0);
        continue;
      }
      ck_assert_uint_lt(m, np);
      got[m].a = (uint32_t)a;
      got[m].b = b;
      m++;
      in_row++;
      double w, f;
      kernel_wf(k, sqrt(rx * rx + ry * ry), &w, &f);
      ck_assert(l->af[q] == f);
      if (l->aw)
        ck_assert(l->aw[q] == w);
      /* summation order: that of a fresh cell search (whose cells the
       * reference computes over the whole box: not with a debris window) */
      if (!skip_order_check) {
        const uint64_t key = ref_key(pos, n, per, k->support, a, b);
        ck_assert_msg(in_row == 1 || key > prev, "row %zu out of order at entry %llu", a,
                      (unsigned long long)(q - l->start[a]));
        prev = key;
      }
    }
    ck_assert_uint_eq(l->cnt[a], in_row);
  }
  ck_assert_uint_eq(m, np);
  qsort(got, np, sizeof *got, pair_cmp);
  size_t nb = 0;
  pair *want = malloc((n * n + 1) * sizeof *want);
  ck_assert_ptr_nonnull(want);
  for (size_t a = 0; a < n; a++)
    for (size_t b = 0; b < n; b++) {
      if (a == b)
        continue;
      double rx = pos[2 * a] - pos[2 * b];
      if (per->on) {
        const double L = per->xmax - per->xmin;
        /* all images, not just the nearest: no pair may be seen twice */
        double best = HUGE_VAL;
        for (int im = -1; im <= 1; im++)
          if (fabs(rx + im * L) < fabs(best))
            best = rx + im * L;
        rx = best;
      }
      const double ry = pos[2 * a + 1] - pos[2 * b + 1];
      if (rx * rx + ry * ry < s2) {
        want[nb].a = (uint32_t)a;
        want[nb].b = (uint32_t)b;
        nb++;
      }
    }
  ck_assert_uint_eq(np, nb);
  for (size_t i = 0; i < nb; i++) {
    ck_assert_uint_eq(got[i].a, want[i].a);
    ck_assert_uint_eq(got[i].b, want[i].b);
  }
  free(got);
  free(want);
  return nb;
}

/* Build with a skin, then move every particle by less than skin/2 in a
 * few steps (some across order-cell boundaries): the list stays valid,
 * gives exactly the brute-force pairs, in the order of a fresh search. */
static size_t check_against_brute(const double *pos0, size_t n, const kernel *k,
                                  const nbr_periodic *per, int nthreads, double skin)
{
  nbr_list l;
  nbr_init(&l);
  l.keep_w = 1;
  double *pos = malloc(2 * n * sizeof *pos);
  memcpy(pos, pos0, 2 * n * sizeof *pos);
  ck_assert_int_eq(nbr_build(&l, pos, n, k->support, skin, per, 16 * n + 4096, nthreads), 0);
  size_t np = compare_with_brute(&l, pos, n, k, per, nthreads);
  unsigned st = 4242u;
  for (int step = 0; step < 4 && skin > 0; step++) {
    for (size_t a = 0; a < 2 * n; a++) {
      /* 4 steps of at most 0.085 skin per axis: at most 0.34 sqrt(2) = 0.48
       * skin in all, below skin / 2 */
      pos[a] += (urand(&st) - 0.5) * 0.17 * skin;
    }
    if (per->on)
      for (size_t a = 0; a < n; a++) {
        const double L = per->xmax - per->xmin;
        if (pos[2 * a] >= per->xmax)
          pos[2 * a] -= L;
        else if (pos[2 * a] < per->xmin)
          pos[2 * a] += L;
      }
    ck_assert_int_eq(nbr_prepare(&l, pos, n, k->support, per, 16 * n + 4096, nthreads), 0);
    compare_with_brute(&l, pos, n, k, per, nthreads);
  }
  free(pos);
  nbr_free(&l);
  return np;
}

/* Debris far from the bulk (up to 1e6 m away) does not make the grid
 * huge: the grid covers a window and the search is still exact. */
START_TEST(far_debris)
{
  unsigned st = 999u;
  const size_t nb = 1500, nd = 40, n = nb + nd;
  double *pos = malloc(2 * n * sizeof *pos);
  for (size_t a = 0; a < nb; a++) {
    pos[2 * a] = 1.3 * urand(&st);
    pos[2 * a + 1] = 0.9 * urand(&st);
  }
  for (size_t d = 0; d < nd; d += 2) { /* pairs of debris 0.01 m apart */
    const double x = (urand(&st) - 0.5) * 2e6, y = (urand(&st) - 0.5) * 2e6;
    pos[2 * (nb + d)] = x;
    pos[2 * (nb + d) + 1] = y;
    pos[2 * (nb + d + 1)] = x + 0.01;
    pos[2 * (nb + d + 1) + 1] = y;
  }
  kernel k;
  kernel_init(&k, KERNEL_CUBIC_SPLINE, 0.0213);
  nbr_periodic per = {0, 0, 0};
  nbr_list l;
  nbr_init(&l);
  l.keep_w = 1;
  ck_assert_int_eq(nbr_build(&l, pos, n, k.support, 0.1 * k.support, &per, 16 * n + 4096, 1), 0);
  ck_assert_uint_lt((size_t)l.grid.g.nx * (size_t)l.grid.g.ny, 16 * n + 4096);
  skip_order_check = 1;
  compare_with_brute(&l, pos, n, &k, &per, 1);
  skip_order_check = 0;
  for (size_t d = 0; d < nd; d++) /* each debris particle found its partner */
    ck_assert_uint_eq(l.start[nb + d + 1] - l.start[nb + d], 1);
  nbr_free(&l);
  free(pos);
}
END_TEST

START_TEST(random_cloud)
{
  unsigned st = 12345u;
  const size_t n = 1500;
  double *pos = malloc(2 * n * sizeof *pos);
  for (size_t a = 0; a < n; a++) {
    pos[2 * a] = -0.37 + 1.3 * urand(&st);
    pos[2 * a + 1] = 0.21 + 0.9 * urand(&st);
  }
  kernel k;
  kernel_init(&k, KERNEL_CUBIC_SPLINE, 0.0213);
  nbr_periodic per = {0, 0, 0};
  size_t np = check_against_brute(pos, n, &k, &per, 1, 0.0);
  ck_assert_uint_gt(np, 5 * n); /* a meaningful number of pairs */
  ck_assert_uint_eq(check_against_brute(pos, n, &k, &per, 2, 0.0), np);
  ck_assert_uint_eq(check_against_brute(pos, n, &k, &per, 1, 0.3 * k.support), np);
  ck_assert_uint_eq(check_against_brute(pos, n, &k, &per, 2, 0.1 * k.support), np);
  free(pos);
}
END_TEST

START_TEST(lattice_cloud)
{
  const size_t nx = 37, ny = 29, n = nx * ny;
  double *pos = malloc(2 * n * sizeof *pos);
  const double dx = 0.05;
  for (size_t j = 0; j < ny; j++)
    for (size_t i = 0; i < nx; i++) {
      pos[2 * (j * nx + i)] = -0.25 + dx * (double)i;
      pos[2 * (j * nx + i) + 1] = dx * (double)j;
    }
  kernel k;
  kernel_init(&k, KERNEL_CUBIC_SPLINE, 1.5 * dx);
  nbr_periodic per = {0, 0, 0};
  check_against_brute(pos, n, &k, &per, 1, 0.0);
  check_against_brute(pos, n, &k, &per, 2, 0.1 * dx);
  /* interior particles of a lattice with h = 1.5 dx have 24 neighbours:
   * the nodes with r < 3 dx, self excluded (those at r = 3 dx have W = 0) */
  nbr_list l;
  nbr_init(&l);
  ck_assert_int_eq(nbr_build(&l, pos, n, k.support, 0.3 * dx, &per, 16 * n, 1), 0);
  nbr_select(&l, pos, &k, &per, 1);
  const size_t mid = (ny / 2) * nx + nx / 2;
  ck_assert_uint_eq(l.cnt[mid], 24);
  /* the skin adds the nodes at 3 dx (4) and sqrt(10) dx (8) */
  ck_assert_uint_eq(l.start[mid + 1] - l.start[mid], 36);
  nbr_free(&l);
  free(pos);
}
END_TEST

START_TEST(periodic_images)
{
  unsigned st = 777u;
  const size_t n = 900;
  double *pos = malloc(2 * n * sizeof *pos);
  const double xmin = -0.13, xmax = 0.41;
  for (size_t a = 0; a < n; a++) {
    pos[2 * a] = xmin + (xmax - xmin) * urand(&st) * 0.999999;
    pos[2 * a + 1] = 0.7 * urand(&st);
  }
  /* put particles right at both ends so that pairs cross the seam */
  pos[0] = xmin;
  pos[1] = 0.3;
  pos[2] = xmax - 1e-9;
  pos[3] = 0.3;
  kernel k;
  kernel_init(&k, KERNEL_WENDLAND_C2, 0.04);
  nbr_periodic per = {1, xmin, xmax};
  check_against_brute(pos, n, &k, &per, 1, 0.0);
  check_against_brute(pos, n, &k, &per, 2, 0.2 * k.support);
  nbr_list l;
  nbr_init(&l);
  ck_assert_int_eq(nbr_build(&l, pos, n, k.support, 0.0, &per, 16 * n, 1), 0);
  nbr_select(&l, pos, &k, &per, 1);
  int seam = 0;
  for (uint64_t q = l.start[0]; q < l.start[1]; q++)
    seam |= l.j[q] == 1 && l.af[q] != 0.0;
  ck_assert_msg(seam, "particles at both ends of the period must be neighbours");
  nbr_free(&l);
  free(pos);
}
END_TEST

START_TEST(errors)
{
  double pos[6] = {0, 0, 0.1, 0, 1e9, 0};
  kernel k;
  kernel_init(&k, KERNEL_CUBIC_SPLINE, 0.05);
  nbr_periodic off = {0, 0, 0};
  nbr_list l;
  nbr_init(&l);
  /* a particle far away no longer needs a huge grid (see far_debris) */
  ck_assert_int_eq(nbr_build(&l, pos, 3, k.support, 0.01, &off, 10000, 1), 0);
  ck_assert_uint_eq(l.start[3] - l.start[0], 2); /* the pair 0-1 both ways */
  /* a period shorter than 3 cells */
  nbr_periodic narrow = {1, 0.0, 0.25};
  ck_assert_int_eq(nbr_build(&l, pos, 2, k.support, 0.01, &narrow, 10000, 1), -3);
  /* a period of 3 cells of the support but not of support + skin: shorter skin */
  nbr_periodic three = {1, 0.0, 0.31};
  ck_assert_int_eq(nbr_build(&l, pos, 2, k.support, 0.05, &three, 10000, 1), 0);
  ck_assert(l.radius >= k.support && l.radius <= 0.31 / 3.0);
  /* non-finite positions */
  double bad[4] = {0, 0, NAN, 0};
  ck_assert_int_eq(nbr_build(&l, bad, 2, k.support, 0.01, &off, 10000, 1), -2);
  /* empty cloud */
  ck_assert_int_eq(nbr_build(&l, pos, 0, k.support, 0.01, &off, 10000, 1), 0);
  nbr_free(&l);
}
END_TEST

/* The list goes stale exactly when a particle has moved more than skin/2. */
START_TEST(stale_after_half_skin)
{
  const size_t n = 100;
  double pos[200];
  for (size_t a = 0; a < n; a++) {
    pos[2 * a] = 0.05 * (double)(a % 10);
    pos[2 * a + 1] = 0.05 * (double)(a / 10);
  }
  kernel k;
  kernel_init(&k, KERNEL_CUBIC_SPLINE, 0.075);
  nbr_periodic off = {0, 0, 0};
  nbr_list l;
  nbr_init(&l);
  const double skin = 0.02;
  ck_assert_int_eq(nbr_build(&l, pos, n, k.support, skin, &off, 100000, 1), 0);
  ck_assert_int_eq(nbr_prepare(&l, pos, n, k.support, &off, 100000, 1), 0);
  pos[2 * 37] += 0.49 * skin;
  ck_assert_int_eq(nbr_prepare(&l, pos, n, k.support, &off, 100000, 1), 0);
  pos[2 * 37] += 0.02 * skin;
  ck_assert_int_eq(nbr_prepare(&l, pos, n, k.support, &off, 100000, 1), 1);
  ck_assert_int_eq(nbr_build(&l, pos, n, k.support, skin, &off, 100000, 1), 0);
  ck_assert_int_eq(nbr_prepare(&l, pos, n, k.support, &off, 100000, 1), 0);
  /* invalidated (e.g. after the particles were permuted) */
  l.valid = 0;
  ck_assert_int_eq(nbr_prepare(&l, pos, n, k.support, &off, 100000, 1), 1);
  /* no skin: every step rebuilds */
  ck_assert_int_eq(nbr_build(&l, pos, n, k.support, 0.0, &off, 100000, 1), 0);
  ck_assert_int_eq(nbr_prepare(&l, pos, n, k.support, &off, 100000, 1), 1);
  nbr_free(&l);
}
END_TEST

/* The lane-major layout holds every row of each group of lw particles
 * interleaved, in row order, padded with the particle's own index to the
 * group's longest row; a rebuild lays it out again; lw = 0 gives F per
 * entry back. */
static void check_lanes(const nbr_list *l, int lw)
{
  const size_t w = (size_t)lw, ng = (l->n + w - 1) / w;
  ck_assert_uint_eq(l->ngroups, ng);
  for (size_t g = 0; g < ng; g++) {
    ck_assert_int_eq(l->gstale[g], 0);
    const size_t a0 = g * w, a1 = a0 + w < l->n ? a0 + w : l->n;
    const size_t len = (size_t)(l->goff[g + 1] - l->goff[g]) / w;
    ck_assert_uint_eq((size_t)(l->goff[g + 1] - l->goff[g]), len * w);
    size_t longest = 0;
    for (size_t a = a0; a < a1; a++) {
      const size_t m = (size_t)(l->start[a + 1] - l->start[a]);
      longest = m > longest ? m : longest;
      for (size_t q = 0; q < len; q++) {
        const uint32_t want = q < m ? l->j[l->start[a] + q] : (uint32_t)a;
        ck_assert_uint_eq(l->gj[l->goff[g] + q * w + (a - a0)], want);
      }
    }
    ck_assert_uint_eq(len, longest);
  }
}

START_TEST(lane_layout)
{
  unsigned st = 777u;
  const size_t n = 1003; /* not a multiple of 4 or 8: a partial last group */
  double *pos = malloc(2 * n * sizeof *pos);
  for (size_t a = 0; a < n; a++) {
    pos[2 * a] = 1.1 * urand(&st);
    pos[2 * a + 1] = 0.7 * urand(&st);
  }
  kernel k;
  kernel_init(&k, KERNEL_CUBIC_SPLINE, 0.03);
  const nbr_periodic per = {0, 0, 0};
  nbr_list l;
  nbr_init(&l);
  ck_assert_int_eq(nbr_build(&l, pos, n, k.support, 0.1 * k.support, &per, 16 * n, 1), 0);
  ck_assert_ptr_nonnull(l.af);
  for (int lw = 4; lw <= 8; lw += 4) {
    ck_assert_int_eq(nbr_lanes_layout(&l, lw), 0);
    ck_assert_ptr_null(l.af); /* F lives in gf */
    for (size_t g = 0; g < l.ngroups; g++)
      ck_assert_int_eq(l.gstale[g], 1);
    for (size_t g = 0; g < l.ngroups; g++)
      nbr_lanes_copy(&l, g);
    check_lanes(&l, lw);
    ck_assert_int_eq(nbr_lanes_layout(&l, lw), 0); /* nothing changed: nothing to do */
    ck_assert_int_eq(l.gstale[0], 0);
  }
  /* a rebuild (different rows) is laid out again */
  for (size_t a = 0; a < n; a++)
    pos[2 * a] *= 0.9;
  ck_assert_int_eq(nbr_build(&l, pos, n, k.support, 0.2 * k.support, &per, 16 * n, 1), 0);
  ck_assert_int_eq(nbr_lanes_layout(&l, 8), 0);
  ck_assert_int_eq(l.gstale[l.ngroups - 1], 1);
  for (size_t g = 0; g < l.ngroups; g++)
    nbr_lanes_copy(&l, g);
  check_lanes(&l, 8);
  /* back to F per entry: nbr_select works again */
  ck_assert_int_eq(nbr_lanes_layout(&l, 0), 0);
  ck_assert_ptr_nonnull(l.af);
  ck_assert_uint_gt(nbr_select(&l, pos, &k, &per, 1), 5 * n);
  nbr_free(&l);
  free(pos);
}
END_TEST

START_TEST(cell_order_is_permutation)
{
  unsigned st = 99u;
  const size_t n = 500;
  double *pos = malloc(2 * n * sizeof *pos);
  for (size_t a = 0; a < 2 * n; a++)
    pos[a] = urand(&st);
  uint32_t *perm = malloc(n * sizeof *perm);
  ck_assert_int_eq(nbr_cell_order(pos, n, 0.1, 100000, perm), 0);
  char *seen = calloc(n, 1);
  for (size_t i = 0; i < n; i++) {
    ck_assert_uint_lt(perm[i], n);
    ck_assert_int_eq(seen[perm[i]], 0);
    seen[perm[i]] = 1;
  }
  free(seen);
  free(perm);
  free(pos);
}
END_TEST

int main(void)
{
  Suite *s = suite_create("neighbours");
  TCase *tc = tcase_create("search");
  tcase_set_timeout(tc, 60);
  tcase_add_test(tc, random_cloud);
  tcase_add_test(tc, far_debris);
  tcase_add_test(tc, lattice_cloud);
  tcase_add_test(tc, periodic_images);
  tcase_add_test(tc, errors);
  tcase_add_test(tc, stale_after_half_skin);
  tcase_add_test(tc, cell_order_is_permutation);
  tcase_add_test(tc, lane_layout);
  suite_add_tcase(s, tc);
  return tu_run_suite(s) ? EXIT_FAILURE : EXIT_SUCCESS;
}
