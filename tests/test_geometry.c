/*
 * test_geometry.c -- lattice fill, the half-open boundary rule, polygons
 * and the overlap finder (lib/geometry.c).
 */
#include <check.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "config.h"
#include "geometry.h"
#include "testutil.h"

/* A case with nb rectangle bodies (all fields zero otherwise). */
static cfg_case *make_case(double dx, double ox, double oy, size_t nb)
{
  cfg_case *c = calloc(1, sizeof *c);
  ck_assert_ptr_nonnull(c);
  c->dx = dx;
  c->offset[0] = ox;
  c->offset[1] = oy;
  c->h_over_dx = 1.5;
  c->nbodies = nb;
  c->bodies = calloc(nb, sizeof *c->bodies);
  ck_assert_ptr_nonnull(c->bodies);
  return c;
}

static void set_rect(cfg_case *c, size_t i, double x0, double y0, double x1, double y1)
{
  cfg_body *b = &c->bodies[i];
  b->shape = SHAPE_RECTANGLE;
  b->rect[0] = x0;
  b->rect[1] = y0;
  b->rect[2] = x1;
  b->rect[3] = y1;
  b->name[0] = (char)('A' + i);
}

static void set_poly(cfg_case *c, size_t i, const double *v, size_t n)
{
  cfg_body *b = &c->bodies[i];
  b->shape = SHAPE_POLYGON;
  b->nvert = n;
  b->vert = malloc(2 * n * sizeof(double));
  ck_assert_ptr_nonnull(b->vert);
  memcpy(b->vert, v, 2 * n * sizeof(double));
}

/* Two rectangles sharing a vertical edge through a column of nodes, and a
 * third sharing a horizontal edge through a row: each node goes to exactly
 * one body (lower/left edges belong to a body, upper/right ones do not). */
START_TEST(half_open_shared_edges)
{
  cfg_case *c = make_case(0.25, 0.0, 0.0, 3);
  geom_particles g;
  size_t a, b;
  char err[128];
  set_rect(c, 0, 0.0, 0.0, 0.5, 0.5);  /* nodes x = 0, 0.25; y = 0, 0.25 */
  set_rect(c, 1, 0.5, 0.0, 1.0, 0.5);  /* x = 0.5, 0.75 */
  set_rect(c, 2, 0.0, 0.5, 1.0, 0.75); /* y = 0.5 */
  ck_assert_uint_eq(geom_count_body(c, 0), 4);
  ck_assert_uint_eq(geom_count_body(c, 1), 4);
  ck_assert_uint_eq(geom_count_body(c, 2), 4);
  ck_assert_int_eq(geom_fill(c, 0, &g, err, sizeof err), 0);
  ck_assert_uint_eq(g.n, 12);
  ck_assert_int_eq(geom_find_overlap(c, &g, &a, &b), 0);
  /* case order: body by body, rows from the bottom, x ascending */
  ck_assert_double_eq(g.pos[0], 0.0);
  ck_assert_double_eq(g.pos[1], 0.0);
  ck_assert_double_eq(g.pos[2], 0.25);
  ck_assert_double_eq(g.pos[3], 0.0);
  ck_assert_double_eq(g.pos[4], 0.0);
  ck_assert_double_eq(g.pos[5], 0.25);
  ck_assert_int_eq(g.body[4], 1);
  ck_assert_double_eq(g.pos[8], 0.5);
  ck_assert_double_eq_tol(g.volume[0], 0.0625, 1e-15);
  geom_free(&g);
  cfg_free(c);
}
END_TEST

/* The same with edges that are not exactly representable (0.1 steps):
 * the 1e-9 dx tolerance keeps the rule. */
START_TEST(half_open_inexact)
{
  cfg_case *c = make_case(0.1, 0.0, 0.0, 2);
  geom_particles g;
  size_t a, b;
  char err[128];
  set_rect(c, 0, 0.0, 0.0, 0.7, 0.3);
  set_rect(c, 1, 0.7, 0.0, 1.3, 0.3);
  ck_assert_uint_eq(geom_count_body(c, 0), 7 * 3);
  ck_assert_uint_eq(geom_count_body(c, 1), 6 * 3);
  ck_assert_int_eq(geom_fill(c, 0, &g, err, sizeof err), 0);
  ck_assert_int_eq(geom_find_overlap(c, &g, &a, &b), 0);
  geom_free(&g);
  cfg_free(c);
}
END_TEST

/* Cell-centred regions: the canonical compression specimen of docs/design.md section 4. */
START_TEST(cell_centred_counts)
{
  cfg_case *c = make_case(0.05, 0.0, 0.0, 1);
  set_rect(c, 0, -0.275, -0.025, 0.275, 1.025);
  ck_assert_uint_eq(geom_count_body(c, 0), 11 * 21);
  cfg_free(c);
}
END_TEST

START_TEST(polygon_matches_rectangle)
{
  const double sq[8] = {0.0, 0.0, 2.0, 0.0, 2.0, 1.0, 0.0, 1.0};
  const double sq_cw[8] = {0.0, 0.0, 0.0, 1.0, 2.0, 1.0, 2.0, 0.0};
  cfg_case *c = make_case(0.25, 0.0, 0.0, 3);
  geom_particles g;
  char err[128];
  size_t i;
  set_rect(c, 0, 0.0, 0.0, 2.0, 1.0);
  set_poly(c, 1, sq, 4);
  set_poly(c, 2, sq_cw, 4);
  ck_assert_uint_eq(geom_count_body(c, 0), 32);
  ck_assert_uint_eq(geom_count_body(c, 1), 32);
  ck_assert_uint_eq(geom_count_body(c, 2), 32);
  ck_assert_int_eq(geom_fill(c, 0, &g, err, sizeof err), 0);
  for (i = 0; i < 32; i++) {
    ck_assert_double_eq(g.pos[2 * i], g.pos[2 * (32 + i)]);
    ck_assert_double_eq(g.pos[2 * i + 1], g.pos[2 * (32 + i) + 1]);
    ck_assert_double_eq(g.pos[2 * i], g.pos[2 * (64 + i)]);
  }
  geom_free(&g);
  cfg_free(c);
}
END_TEST

/* A square cut along its diagonal, nodes lying on the cut: the two
 * triangles share them out without overlap or loss. */
START_TEST(triangles_share_diagonal)
{
  const double lower[6] = {0.0, 0.0, 1.0, 0.0, 1.0, 1.0};
  const double upper[6] = {0.0, 0.0, 1.0, 1.0, 0.0, 1.0};
  cfg_case *c = make_case(0.125, 0.0, 0.0, 2);
  geom_particles g;
  size_t a, b;
  char err[128];
  set_poly(c, 0, lower, 3);
  set_poly(c, 1, upper, 3);
  ck_assert_uint_eq(geom_count_body(c, 0) + geom_count_body(c, 1), 64);
  ck_assert_int_eq(geom_fill(c, 0, &g, err, sizeof err), 0);
  ck_assert_int_eq(geom_find_overlap(c, &g, &a, &b), 0);
  geom_free(&g);
  cfg_free(c);
  {
    /* a 2 x 1 rectangle cut along y = x / 2 (slope 1:2, as a 1:2 slope
     * face), nodes on the cut every 0.25 m */
    const double lo2[6] = {0.0, 0.0, 2.0, 0.0, 2.0, 1.0};
    const double up2[6] = {0.0, 0.0, 2.0, 1.0, 0.0, 1.0};
    c = make_case(0.125, 0.0, 0.0, 2);
    set_poly(c, 0, lo2, 3);
    set_poly(c, 1, up2, 3);
    ck_assert_uint_eq(geom_count_body(c, 0) + geom_count_body(c, 1), 128);
    ck_assert_int_eq(geom_fill(c, 0, &g, err, sizeof err), 0);
    ck_assert_int_eq(geom_find_overlap(c, &g, &a, &b), 0);
    geom_free(&g);
    cfg_free(c);
  }
}
END_TEST

START_TEST(point_in_polygon)
{
  const double tri[6] = {0.0, 0.0, 4.0, 0.0, 0.0, 4.0};
  ck_assert_int_eq(geom_point_in_polygon(tri, 3, 1.0, 1.0, 0.0), 1);
  ck_assert_int_eq(geom_point_in_polygon(tri, 3, 3.0, 3.0, 0.0), 0);
  ck_assert_int_eq(geom_point_in_polygon(tri, 3, 2.0, 0.0, 1e-9), 1); /* lower edge */
  ck_assert_int_eq(geom_point_in_polygon(tri, 3, 0.0, 2.0, 1e-9), 1); /* left edge */
  ck_assert_int_eq(geom_point_in_polygon(tri, 3, 2.0, 2.0, 1e-9), 0); /* upper-right edge */
  ck_assert_int_eq(geom_point_in_polygon(tri, 3, -1.0, 1.0, 1e-9), 0);
  ck_assert_int_eq(geom_point_in_polygon(tri, 2, 0.1, 0.1, 0.0), 0); /* not a polygon */
}
END_TEST

/* The embankment polygon of cases/embankment.json on its lattice:
 * trapezoid area 62.5 m^2 at dx = 0.1 m. */
START_TEST(embankment_polygon)
{
  const double v[8] = {5, 2, 25, 2, 17.5, 7, 12.5, 7};
  cfg_case *c = make_case(0.1, 0.05, 0.05, 1);
  set_poly(c, 0, v, 4);
  ck_assert_uint_eq(geom_count_body(c, 0), 6250);
  cfg_free(c);
}
END_TEST

START_TEST(points_bodies)
{
  cfg_case *c = make_case(0.1, 0.0, 0.0, 2);
  static const double pts[6] = {0.5, 0.5, 0.3, 0.2, 0.31, 0.2};
  geom_particles g;
  size_t a = 0, b = 0;
  char err[128];
  set_rect(c, 0, 0.0, 0.0, 0.2, 0.2);
  c->bodies[1].shape = SHAPE_POINTS;
  c->bodies[1].npoints = 3;
  c->bodies[1].points = malloc(sizeof pts);
  memcpy(c->bodies[1].points, pts, sizeof pts);
  c->bodies[1].particle_volume = 0.0042;
  ck_assert_int_eq(geom_fill(c, 0, &g, err, sizeof err), 0);
  ck_assert_uint_eq(g.n, 7);
  ck_assert_double_eq(g.pos[8], 0.5); /* given order kept */
  ck_assert_double_eq(g.pos[10], 0.3);
  ck_assert_double_eq(g.volume[5], 0.0042);
  ck_assert_double_eq_tol(g.volume[0], 0.01, 1e-15);
  /* (0.3, 0.2) and (0.31, 0.2) belong to the same body: not an overlap */
  ck_assert_int_eq(geom_find_overlap(c, &g, &a, &b), 0);
  /* move the rectangle under the points: (0.3, 0.2) is now a node of it */
  set_rect(c, 0, 0.0, 0.0, 0.4, 0.4);
  geom_free(&g);
  ck_assert_int_eq(geom_fill(c, 0, &g, err, sizeof err), 0);
  ck_assert_int_eq(geom_find_overlap(c, &g, &a, &b), 1);
  ck_assert_int_eq(g.body[a], 0);
  ck_assert_int_eq(g.body[b], 1);
  ck_assert_double_eq_tol(g.pos[2 * a], 0.3, 1e-12);
  ck_assert_double_eq_tol(g.pos[2 * a + 1], 0.2, 1e-12);
  geom_free(&g);
  cfg_free(c);
}
END_TEST

START_TEST(overlap_found)
{
  cfg_case *c = make_case(0.1, 0.0, 0.0, 2);
  geom_particles g;
  size_t a = 0, b = 0;
  char err[128];
  set_rect(c, 0, 0.0, 0.0, 1.0, 1.0);
  set_rect(c, 1, 0.9, 0.9, 2.0, 2.0); /* shares the node (0.9, 0.9) */
  ck_assert_int_eq(geom_fill(c, 0, &g, err, sizeof err), 0);
  ck_assert_int_eq(geom_find_overlap(c, &g, &a, &b), 1);
  ck_assert_int_eq(g.body[a], 0);
  ck_assert_int_eq(g.body[b], 1);
  ck_assert_double_eq_tol(g.pos[2 * a], 0.9, 1e-12);
  ck_assert_double_eq_tol(g.pos[2 * b + 1], 0.9, 1e-12);
  geom_free(&g);
  cfg_free(c);
}
END_TEST

/* Periodic in x: particles at both ends of the period are neighbours. */
START_TEST(overlap_periodic)
{
  cfg_case *c = make_case(0.1, 0.0, 0.0, 2);
  geom_particles g;
  size_t a, b;
  char err[128];
  c->periodic_x = 1;
  c->period[0] = 0.0;
  c->period[1] = 1.02; /* not a multiple of dx: a seam of 0.02 m */
  set_rect(c, 0, 0.0, 0.0, 0.5, 0.5);
  set_rect(c, 1, 0.5, 0.0, 1.0, 0.5);
  ck_assert_int_eq(geom_fill(c, 0, &g, err, sizeof err), 0);
  ck_assert_int_eq(geom_find_overlap(c, &g, &a, &b), 0); /* 0.9 -> 0 + 1.02: 0.12 apart */
  c->period[1] = 0.94;                                   /* 0.9 and 0.0 now 0.04 apart */
  ck_assert_int_eq(geom_find_overlap(c, &g, &a, &b), 1);
  geom_free(&g);
  cfg_free(c);
}
END_TEST

/* O(N): 360 000 particles in two interleaved-free blocks in well under a
 * second; an O(N^2) search would take minutes. */
START_TEST(overlap_large)
{
  cfg_case *c = make_case(0.01, 0.005, 0.005, 2);
  geom_particles g;
  size_t a, b;
  char err[128];
  clock_t t0;
  double secs;
  set_rect(c, 0, 0.0, 0.0, 3.0, 3.0);
  set_rect(c, 1, 3.0, 0.0, 6.0, 3.0);
  ck_assert_int_eq(geom_fill(c, 0, &g, err, sizeof err), 0);
  ck_assert_uint_eq(g.n, 180000);
  t0 = clock();
  ck_assert_int_eq(geom_find_overlap(c, &g, &a, &b), 0);
  secs = (double)(clock() - t0) / CLOCKS_PER_SEC;
  ck_assert_msg(secs < 5.0, "overlap search took %.2f s", secs);
  geom_free(&g);
  cfg_free(c);
}
END_TEST

START_TEST(limits)
{
  cfg_case *c = make_case(1e-6, 0.0, 0.0, 1);
  geom_particles g;
  char err[128];
  set_rect(c, 0, 0.0, 0.0, 100.0, 100.0);
  ck_assert_uint_eq(geom_count_body(c, 0), SIZE_MAX);
  ck_assert_int_eq(geom_fill(c, 0, &g, err, sizeof err), -1);
  ck_assert_ptr_nonnull(strstr(err, "lattice nodes"));
  c->dx = 0.5;
  ck_assert_int_eq(geom_fill(c, 39999, &g, err, sizeof err), -1); /* 200 x 200 nodes */
  ck_assert_ptr_nonnull(strstr(err, "more than 39999 particles"));
  ck_assert_int_eq(geom_fill(c, 40000, &g, err, sizeof err), 0);
  ck_assert_uint_eq(g.n, 40000);
  geom_free(&g);
  ck_assert_uint_eq(geom_count_body(c, 7), 0); /* no such body */
  geom_free(NULL);
  cfg_free(c);
}
END_TEST

int main(void)
{
  Suite *s = suite_create("geometry");
  TCase *tc = tcase_create("geometry");
  tcase_set_timeout(tc, 60);
  tcase_add_test(tc, half_open_shared_edges);
  tcase_add_test(tc, half_open_inexact);
  tcase_add_test(tc, cell_centred_counts);
  tcase_add_test(tc, polygon_matches_rectangle);
  tcase_add_test(tc, triangles_share_diagonal);
  tcase_add_test(tc, point_in_polygon);
  tcase_add_test(tc, embankment_polygon);
  tcase_add_test(tc, points_bodies);
  tcase_add_test(tc, overlap_found);
  tcase_add_test(tc, overlap_periodic);
  tcase_add_test(tc, overlap_large);
  tcase_add_test(tc, limits);
  suite_add_tcase(s, tc);
  return tu_run_suite(s) ? EXIT_FAILURE : EXIT_SUCCESS;
}
