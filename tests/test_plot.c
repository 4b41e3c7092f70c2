/*
 * test_plot.c -- the renderer (service/render*.c) and `sphsoil plot`.
 *
 * A small result file is written with the public API before the tests fork
 * (main): an elastic block of two materials ("clay" below, "silt" above)
 * in free fall, spinning as a rigid body (v = omega x r, so the corrected
 * velocity gradient gives no strain and the displacement magnitude differs
 * from particle to particle), above a fixed base far enough away not to
 * touch it.  The pictures are decoded again with cairo and checked pixel by
 * pixel against the renderer's own transform and colour map:
 *  - PNG signature, size, not one colour; file and memory buffer identical;
 *  - the pixel at a particle's centre has the colour map's colour at the
 *    particle's value (automatic and explicit --range), grey for fixed
 *    particles, background with --kind soil, the material palette;
 *  - the colour bar runs from the map's colour at 0 (bottom) to 1 (top) and
 *    its ticks lie in the range on a 1-2-5 grid;
 *  - --magnify K draws particle i at initial + K * displacement;
 *  - series plots: curve colours present, zero line, several files;
 *  - threads drawing at once draw the same bytes as one alone;
 *  - every error: unknown field / series, frame out of range, bad options,
 *    an unwritable PNG; and the program's exit codes.
 * Files go to a fresh directory under $TMPDIR, removed at the end;
 * SPHSOIL_TEST_KEEP=DIR writes them to DIR and keeps them (to look at).
 */
#define _GNU_SOURCE
#include <cairo.h>
#include <check.h>
#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "../service/render.h"
#include "sphsoil.h"
#include "testutil.h"

static char g_dir[512];
static char g_h5[600];
static size_t g_np;

/* ------------------------------------------------------------------ */
/* The probe result (written in main, before the forks). */

static const char probe_case[] =
    "{\"schema_version\": 1, \"name\": \"plot_probe\", \"lattice\": {\"dx\": 0.02},"
    " \"materials\": ["
    "  {\"name\": \"clay\", \"model\": \"elastic\", \"density\": 1000, \"young\": 1.0e6,"
    "   \"poisson\": 0.3},"
    "  {\"name\": \"silt\", \"model\": \"elastic\", \"density\": 1000, \"young\": 1.0e6,"
    "   \"poisson\": 0.3}],"
    " \"bodies\": ["
    "  {\"name\": \"base\", \"material\": \"clay\", \"kind\": \"fixed\","
    "   \"shape\": {\"type\": \"rectangle\", \"min\": [-0.01, -0.01], \"max\": [0.19, 0.05]}},"
    "  {\"name\": \"lower\", \"material\": \"clay\","
    "   \"shape\": {\"type\": \"rectangle\", \"min\": [-0.01, 0.19], \"max\": [0.19, 0.27]}},"
    "  {\"name\": \"upper\", \"material\": \"silt\","
    "   \"shape\": {\"type\": \"rectangle\", \"min\": [-0.01, 0.27], \"max\": [0.19, 0.35]}}],"
    " \"stages\": [{\"name\": \"spin\", \"duration\": 0.02, \"gravity\": [0, -9.81],"
    "   \"output\": {\"frame_interval\": 0.005}}]}";

#define PROBE_OMEGA 2.0 /* rad/s */

static int make_probe(char *msg, size_t n)
{
  sphsoil_case *c = NULL;
  sphsoil_sim *s = NULL;
  char err[1024] = "";
  int rc = 1;
  if (sphsoil_case_from_json(probe_case, strlen(probe_case), NULL, &c) != SPHSOIL_OK) {
    snprintf(msg, n, "probe case: %s", c ? sphsoil_case_errmsg(c) : "out of memory");
    goto out;
  }
  if (sphsoil_sim_create(c, &s, err, sizeof err) != SPHSOIL_OK) {
    snprintf(msg, n, "sim_create: %s", err);
    goto out;
  }
  g_np = sphsoil_sim_particle_count(s);
  double *pos = malloc(2 * g_np * sizeof *pos), *kind = malloc(g_np * sizeof *kind);
  double *vel = calloc(2 * g_np, sizeof *vel);
  if (!pos || !kind || !vel) {
    snprintf(msg, n, "out of memory");
    free(pos);
    free(kind);
    free(vel);
    goto out;
  }
  sphsoil_sim_get_field(s, "position", pos, 2 * g_np);
  sphsoil_sim_get_field(s, "kind", kind, g_np);
  double cx = 0, cy = 0;
  size_t ns = 0;
  for (size_t i = 0; i < g_np; i++)
    if (kind[i] == 0) {
      cx += pos[2 * i];
      cy += pos[2 * i + 1];
      ns++;
    }
  cx /= ns;
  cy /= ns;
  for (size_t i = 0; i < g_np; i++)
    if (kind[i] == 0) {
      vel[2 * i] = -PROBE_OMEGA * (pos[2 * i + 1] - cy);
      vel[2 * i + 1] = PROBE_OMEGA * (pos[2 * i] - cx);
    }
  sphsoil_status st = sphsoil_sim_set_field(s, "velocity", vel, 2 * g_np);
  free(pos);
  free(kind);
  free(vel);
  if (st != SPHSOIL_OK || sphsoil_sim_open_output(s, g_h5) != SPHSOIL_OK ||
      sphsoil_sim_run(s) != SPHSOIL_OK || sphsoil_sim_close_output(s) != SPHSOIL_OK) {
    snprintf(msg, n, "probe run: %s", sphsoil_sim_errmsg(s));
    goto out;
  }
  rc = 0;
out:
  sphsoil_sim_destroy(s);
  sphsoil_case_destroy(c);
  return rc;
}

static sphsoil_result *open_probe(void)
{
  sphsoil_result *r = NULL;
  char err[1024];
  ck_assert_msg(sphsoil_result_open(g_h5, &r, err, sizeof err) == SPHSOIL_OK, "%s", err);
  return r;
}

static double *read_field(const sphsoil_result *r, size_t frame, const char *name, int comps)
{
  double *v = malloc((size_t)comps * g_np * sizeof *v);
  ck_assert_ptr_nonnull(v);
  ck_assert_msg(sphsoil_result_read_field(r, frame, name, v, (size_t)comps * g_np) == SPHSOIL_OK,
                "%s", sphsoil_result_errmsg(r));
  return v;
}

/* ------------------------------------------------------------------ */
/* Decoding pictures. */

typedef struct image {
  cairo_surface_t *s;
  const unsigned char *data;
  int w, h, stride;
} image;

typedef struct mem_reader {
  const unsigned char *p;
  size_t len, pos;
} mem_reader;

static cairo_status_t read_mem(void *closure, unsigned char *data, unsigned int length)
{
  mem_reader *m = closure;
  if (m->pos + length > m->len)
    return CAIRO_STATUS_READ_ERROR;
  memcpy(data, m->p + m->pos, length);
  m->pos += length;
  return CAIRO_STATUS_SUCCESS;
}

static const unsigned char png_signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};

static image decode(const unsigned char *png, size_t len)
{
  image im;
  mem_reader m = {png, len, 0};
  ck_assert_uint_ge(len, 8);
  ck_assert_msg(memcmp(png, png_signature, 8) == 0, "no PNG signature");
  im.s = cairo_image_surface_create_from_png_stream(read_mem, &m);
  ck_assert_msg(cairo_surface_status(im.s) == CAIRO_STATUS_SUCCESS, "PNG does not decode: %s",
                cairo_status_to_string(cairo_surface_status(im.s)));
  im.data = cairo_image_surface_get_data(im.s);
  im.w = cairo_image_surface_get_width(im.s);
  im.h = cairo_image_surface_get_height(im.s);
  im.stride = cairo_image_surface_get_stride(im.s);
  return im;
}

static void pixel(const image *im, double x, double y, double rgb[3])
{
  const int ix = (int)floor(x), iy = (int)floor(y);
  ck_assert_msg(ix >= 0 && iy >= 0 && ix < im->w && iy < im->h, "pixel (%d, %d) outside", ix, iy);
  uint32_t v;
  memcpy(&v, im->data + (size_t)iy * im->stride + 4 * (size_t)ix, 4);
  const double a = (v >> 24) & 255;
  ck_assert_msg(a == 255, "pixel (%d, %d) not opaque", ix, iy);
  rgb[0] = ((v >> 16) & 255) / 255.0;
  rgb[1] = ((v >> 8) & 255) / 255.0;
  rgb[2] = (v & 255) / 255.0;
}

static double color_distance(const double a[3], const double b[3])
{
  return fmax(fabs(a[0] - b[0]), fmax(fabs(a[1] - b[1]), fabs(a[2] - b[2])));
}

#define TOL (2.5 / 255.0)

static size_t distinct_colors(const image *im)
{
  /* Enough to tell "one colour" from "a picture": count up to 64. */
  uint32_t seen[64];
  size_t n = 0;
  for (int y = 0; y < im->h && n < 64; y += 3)
    for (int x = 0; x < im->w && n < 64; x += 3) {
      uint32_t v;
      memcpy(&v, im->data + (size_t)y * im->stride + 4 * (size_t)x, 4);
      size_t k = 0;
      while (k < n && seen[k] != v)
        k++;
      if (k == n)
        seen[n++] = v;
    }
  return n;
}

/* Count pixels within tol of rgb inside rect. */
static size_t count_color(const image *im, const render_rect *r, const double rgb[3], double tol)
{
  size_t n = 0;
  for (int y = (int)r->y + 1; y < (int)(r->y + r->h) - 1; y++)
    for (int x = (int)r->x + 1; x < (int)(r->x + r->w) - 1; x++) {
      double c[3];
      pixel(im, x, y, c);
      n += color_distance(c, rgb) <= tol;
    }
  return n;
}

static unsigned char *read_file(const char *path, size_t *len)
{
  FILE *fp = fopen(path, "rb");
  ck_assert_msg(fp != NULL, "cannot open %s: %s", path, strerror(errno));
  fseek(fp, 0, SEEK_END);
  long n = ftell(fp);
  fseek(fp, 0, SEEK_SET);
  unsigned char *b = malloc((size_t)n + 1);
  ck_assert_ptr_nonnull(b);
  ck_assert_uint_eq(fread(b, 1, (size_t)n, fp), (size_t)n);
  fclose(fp);
  *len = (size_t)n;
  return b;
}

static void path_in_dir(char *buf, size_t n, const char *name)
{
  snprintf(buf, n, "%s/%s", g_dir, name);
}

/* ------------------------------------------------------------------ */

START_TEST(colormap_and_ticks)
{
  /* Lightness rises monotonically along the map (perceptual order), from a
   * dark to a light end. */
  double prev = -1.0, rgb[3];
  for (int i = 0; i <= 100; i++) {
    render_colormap(i / 100.0, rgb);
    const double lum = 0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2];
    ck_assert_msg(lum > prev, "lightness falls at t = %g", i / 100.0);
    prev = lum;
  }
  render_colormap(0.0, rgb);
  ck_assert_double_lt(0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2], 0.1);
  ck_assert_double_gt(prev, 0.8);
  double lo[3], hi[3];
  render_colormap(-3.0, lo);
  render_colormap(0.0, rgb);
  ck_assert_double_le(color_distance(lo, rgb), 0.0);
  render_colormap(7.0, hi);
  render_colormap(1.0, rgb);
  ck_assert_double_le(color_distance(hi, rgb), 0.0);

  /* Nice ticks: 1-2-5 steps, inside the range, no -0. */
  double t[RENDER_MAX_TICKS], step;
  size_t n = render_nice_ticks(0.0, 1.0, 5, t, RENDER_MAX_TICKS, &step);
  ck_assert_uint_eq(n, 6);
  ck_assert_double_eq_tol(step, 0.2, 1e-15);
  ck_assert_double_eq(t[0], 0.0);
  ck_assert_double_eq_tol(t[5], 1.0, 1e-12);
  unsigned long long state = 77;
  for (int k = 0; k < 500; k++) {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    const double a = ((double)(state >> 11) / 9007199254740992.0 - 0.5) * pow(10, k % 9 - 4);
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    const double b = a + (double)(state >> 11) / 9007199254740992.0 * pow(10, k % 7 - 3) + 1e-9;
    n = render_nice_ticks(a, b, 6, t, RENDER_MAX_TICKS, &step);
    ck_assert_uint_ge(n, 2);
    ck_assert_uint_le(n, 15);
    const double m = step / pow(10, floor(log10(step) + 1e-9));
    ck_assert_msg(fabs(m - 1) < 1e-9 || fabs(m - 2) < 1e-9 || fabs(m - 5) < 1e-9,
                  "step %g is not 1, 2 or 5 x 10^k", step);
    for (size_t i = 0; i < n; i++) {
      ck_assert(t[i] >= a - 1e-9 * step && t[i] <= b + 1e-9 * step);
      ck_assert(!(t[i] == 0.0 && signbit(t[i])));
    }
  }
  ck_assert_uint_eq(render_nice_ticks(1.0, 1.0, 5, t, RENDER_MAX_TICKS, &step), 0);
  ck_assert_uint_eq(render_nice_ticks(NAN, 1.0, 5, t, RENDER_MAX_TICKS, &step), 0);
}
END_TEST

START_TEST(map_buffer_and_file)
{
  sphsoil_result *r = open_probe();
  render_map_opts o;
  render_map_info info;
  char err[1024], path[700];
  unsigned char *png = NULL;
  size_t len = 0, flen = 0;
  render_map_opts_init(&o);
  o.field = "displacement";
  o.width = 640;
  o.height = 480;
  ck_assert_msg(render_map_to_buffer(r, &o, &png, &len, &info, err, sizeof err) == SPHSOIL_OK, "%s",
                err);
  image im = decode(png, len);
  ck_assert_int_eq(im.w, 640);
  ck_assert_int_eq(im.h, 480);
  ck_assert_uint_gt(distinct_colors(&im), 20);
  ck_assert_uint_eq(info.frame, sphsoil_result_frame_count(r) - 1);
  ck_assert_uint_eq(info.nframes, sphsoil_result_frame_count(r));
  ck_assert_uint_eq(info.drawn, g_np);
  ck_assert_uint_eq(info.skipped, 0);
  ck_assert_double_gt(info.particle_px, 8.0);

  /* The same picture to a file: the same bytes. */
  path_in_dir(path, sizeof path, "map.png");
  ck_assert_msg(render_map_to_file(r, &o, path, NULL, err, sizeof err) == SPHSOIL_OK, "%s", err);
  unsigned char *fb = read_file(path, &flen);
  ck_assert_uint_eq(flen, len);
  ck_assert(memcmp(fb, png, len) == 0);
  free(fb);
  cairo_surface_destroy(im.s);
  free(png);
  sphsoil_result_close(r);
}
END_TEST

/* The pixel at each soil particle's centre is the colour map at its value;
 * fixed particles are grey. */
START_TEST(map_pixels_match_values)
{
  sphsoil_result *r = open_probe();
  const size_t last = sphsoil_result_frame_count(r) - 1;
  double *pos = read_field(r, last, "position", 2);
  double *disp = read_field(r, last, "displacement", 2);
  double *kind = read_field(r, last, "kind", 1);
  double vmin = INFINITY, vmax = -INFINITY;
  for (size_t i = 0; i < g_np; i++)
    if (kind[i] == 0) {
      const double v = hypot(disp[2 * i], disp[2 * i + 1]);
      vmin = fmin(vmin, v);
      vmax = fmax(vmax, v);
    }
  ck_assert_double_gt(vmax, 2.0 * vmin); /* the spin makes a real range */

  for (int explicit_range = 0; explicit_range < 2; explicit_range++) {
    render_map_opts o;
    render_map_info info;
    char err[1024];
    unsigned char *png = NULL;
    size_t len = 0;
    render_map_opts_init(&o);
    o.field = "displacement";
    o.width = 640;
    o.height = 480;
    const double lo = explicit_range ? 0.5 * (vmin + vmax) : vmin;
    const double hi = explicit_range ? 1.5 * vmax : vmax;
    if (explicit_range) {
      o.have_range = 1;
      o.range_min = lo;
      o.range_max = hi;
    }
    ck_assert_msg(render_map_to_buffer(r, &o, &png, &len, &info, err, sizeof err) == SPHSOIL_OK,
                  "%s", err);
    ck_assert_double_eq_tol(info.vmin, lo, 1e-15);
    ck_assert_double_eq_tol(info.vmax, hi, 1e-15);
    image im = decode(png, len);
    size_t checked = 0;
    for (size_t i = 0; i < g_np; i++) {
      double px, py, got[3], want[3];
      render_world_to_pixel(&info.xf, pos[2 * i], pos[2 * i + 1], &px, &py);
      ck_assert(px > info.axes.x && px < info.axes.x + info.axes.w);
      ck_assert(py > info.axes.y && py < info.axes.y + info.axes.h);
      pixel(&im, px, py, got);
      if (kind[i] == 0)
        render_colormap((hypot(disp[2 * i], disp[2 * i + 1]) - lo) / (hi - lo), want);
      else
        want[0] = want[1] = want[2] = 0.62;
      ck_assert_msg(color_distance(got, want) <= TOL,
                    "particle %zu (kind %g) at pixel (%.1f, %.1f): rgb %.3f %.3f %.3f, "
                    "expected %.3f %.3f %.3f",
                    i, kind[i], px, py, got[0], got[1], got[2], want[0], want[1], want[2]);
      checked++;
    }
    ck_assert_uint_eq(checked, g_np);
    cairo_surface_destroy(im.s);
    free(png);
  }
  free(pos);
  free(disp);
  free(kind);
  sphsoil_result_close(r);
}
END_TEST

/* The colour bar runs from colormap(0) at its bottom to colormap(1) at its
 * top; its ticks lie in the range on a 1-2-5 grid. */
START_TEST(colorbar_spans_range)
{
  sphsoil_result *r = open_probe();
  render_map_opts o;
  render_map_info info;
  char err[1024];
  unsigned char *png = NULL;
  size_t len = 0;
  render_map_opts_init(&o);
  o.field = "stress_yy";
  o.have_range = 1;
  o.range_min = -2.385e3;
  o.range_max = 4.19e3;
  ck_assert_msg(render_map_to_buffer(r, &o, &png, &len, &info, err, sizeof err) == SPHSOIL_OK, "%s",
                err);
  image im = decode(png, len);
  ck_assert_int_eq(im.w, RENDER_DEFAULT_WIDTH);
  ck_assert_int_eq(im.h, RENDER_DEFAULT_HEIGHT);
  const render_rect *cb = &info.colorbar;
  ck_assert_double_gt(cb->h, 100.0);
  ck_assert_double_gt(cb->x, info.axes.x + info.axes.w);
  const double xm = cb->x + 0.5 * cb->w;
  double got[3], want[3];
  const double rows[3] = {0.5, 0.5 * cb->h, cb->h - 0.5}; /* from the bottom */
  for (int k = 0; k < 3; k++) {
    pixel(&im, xm, cb->y + cb->h - rows[k], got);
    render_colormap(rows[k] / cb->h, want);
    ck_assert_msg(color_distance(got, want) <= TOL, "colour bar %.1f px from the bottom", rows[k]);
  }
  render_colormap(0.0, want);
  pixel(&im, xm, cb->y + cb->h - 0.5, got);
  ck_assert(color_distance(got, want) <= TOL);
  render_colormap(1.0, want);
  pixel(&im, xm, cb->y + 0.5, got);
  ck_assert(color_distance(got, want) <= TOL);
  /* Just outside the bar: not the ramp. */
  pixel(&im, xm, cb->y - 3.0, got);
  ck_assert(color_distance(got, want) > 0.1);
  ck_assert_double_eq(info.vmin, o.range_min);
  ck_assert_double_eq(info.vmax, o.range_max);
  ck_assert_uint_ge(info.nticks, 3);
  for (size_t i = 0; i < info.nticks; i++) {
    ck_assert(info.ticks[i] >= o.range_min && info.ticks[i] <= o.range_max);
    ck_assert_double_eq_tol(fmod(fabs(info.ticks[i]), 1000.0), 0.0, 1e-9); /* 1e3 steps */
  }
  cairo_surface_destroy(im.s);
  free(png);
  sphsoil_result_close(r);
}
END_TEST

/* --kind soil leaves the fixed base out; material colours the bodies. */
START_TEST(map_kind_and_material)
{
  sphsoil_result *r = open_probe();
  const size_t last = sphsoil_result_frame_count(r) - 1;
  double *pos = read_field(r, last, "position", 2);
  double *kind = read_field(r, last, "kind", 1);
  double *mat = read_field(r, last, "material", 1);
  render_map_opts o;
  render_map_info info;
  char err[1024];
  unsigned char *png = NULL;
  size_t len = 0;
  render_map_opts_init(&o);
  o.field = "material";
  o.frame = 0;
  o.kind = RENDER_KIND_SOIL;
  ck_assert_msg(render_map_to_buffer(r, &o, &png, &len, &info, err, sizeof err) == SPHSOIL_OK, "%s",
                err);
  ck_assert(info.categorical);
  image im = decode(png, len);
  size_t nsoil = 0, nbase = 0;
  for (size_t i = 0; i < g_np; i++) {
    double px, py, got[3], want[3];
    nsoil += kind[i] == 0;
    render_world_to_pixel(&info.xf, pos[2 * i], pos[2 * i + 1], &px, &py);
    if (kind[i] != 0) {
      /* The view frames the soil only; the base may be outside it. */
      if (px < info.axes.x + 1 || px > info.axes.x + info.axes.w - 1 || py < info.axes.y + 1 ||
          py > info.axes.y + info.axes.h - 1)
        continue;
      want[0] = want[1] = want[2] = 1.0;
      nbase++;
    } else {
      render_category_color((size_t)mat[i], want); /* clay 0, silt 1: both present */
    }
    pixel(&im, px, py, got);
    ck_assert_msg(color_distance(got, want) <= TOL, "particle %zu (kind %g, material %g)", i,
                  kind[i], mat[i]);
  }
  ck_assert_uint_eq(info.drawn, nsoil);
  (void)nbase;
  cairo_surface_destroy(im.s);
  free(png);
  free(pos);
  free(kind);
  free(mat);
  sphsoil_result_close(r);
}
END_TEST

/* --magnify K: particle i is drawn at initial + K * displacement. */
START_TEST(magnify_geometry)
{
  sphsoil_result *r = open_probe();
  const size_t last = sphsoil_result_frame_count(r) - 1;
  double *pos = read_field(r, last, "position", 2);
  double *disp = read_field(r, last, "displacement", 2);
  double *kind = read_field(r, last, "kind", 1);
  double *p0 = read_field(r, 0, "position", 2);
  const double K = 17.5;

  /* The transform itself, against the frame-0 positions as "initial". */
  for (size_t i = 0; i < g_np; i++) {
    double q[2];
    ck_assert_double_eq_tol(pos[2 * i] - disp[2 * i], p0[2 * i], 1e-12);
    render_magnified_position(pos + 2 * i, disp + 2 * i, K, q);
    ck_assert_double_eq_tol(q[0], p0[2 * i] + K * disp[2 * i], 1e-12);
    ck_assert_double_eq_tol(q[1], p0[2 * i + 1] + K * disp[2 * i + 1], 1e-12);
    render_magnified_position(pos + 2 * i, disp + 2 * i, 1.0, q);
    ck_assert_double_eq_tol(q[0], pos[2 * i], 1e-15);
    render_magnified_position(pos + 2 * i, disp + 2 * i, 0.0, q);
    ck_assert_double_eq_tol(q[1], p0[2 * i + 1], 1e-12);
  }

  /* The picture: the magnified spin spreads the block, so no square hides
   * another's centre; each centre has its particle's colour. */
  render_map_opts o;
  render_map_info info;
  char err[1024];
  unsigned char *png = NULL;
  size_t len = 0;
  render_map_opts_init(&o);
  o.field = "displacement";
  o.magnify = K;
  o.kind = RENDER_KIND_SOIL;
  ck_assert_msg(render_map_to_buffer(r, &o, &png, &len, &info, err, sizeof err) == SPHSOIL_OK, "%s",
                err);
  image im = decode(png, len);
  double wx0 = INFINITY, wx1 = -INFINITY, wy1 = -INFINITY;
  for (size_t i = 0; i < g_np; i++) {
    if (kind[i] != 0)
      continue;
    const double qx = p0[2 * i] + K * disp[2 * i], qy = p0[2 * i + 1] + K * disp[2 * i + 1];
    double px, py, got[3], want[3];
    wx0 = fmin(wx0, qx);
    wx1 = fmax(wx1, qx);
    wy1 = fmax(wy1, qy);
    render_world_to_pixel(&info.xf, qx, qy, &px, &py);
    ck_assert(px > info.axes.x && px < info.axes.x + info.axes.w);
    ck_assert(py > info.axes.y && py < info.axes.y + info.axes.h);
    pixel(&im, px, py, got);
    render_colormap((hypot(disp[2 * i], disp[2 * i + 1]) - info.vmin) / (info.vmax - info.vmin),
                    want);
    ck_assert_msg(color_distance(got, want) <= TOL, "particle %zu at (%.1f, %.1f)", i, px, py);
  }
  /* The magnified block is wider than the true one (it spreads). */
  ck_assert_double_gt(wx1 - wx0, 0.18 + 0.05);
  /* Pixel and world transforms invert each other. */
  double x, y, px, py;
  render_world_to_pixel(&info.xf, 0.123, 0.0456, &px, &py);
  render_pixel_to_world(&info.xf, px, py, &x, &y);
  ck_assert_double_eq_tol(x, 0.123, 1e-12);
  ck_assert_double_eq_tol(y, 0.0456, 1e-12);
  cairo_surface_destroy(im.s);
  free(png);
  free(pos);
  free(disp);
  free(kind);
  free(p0);
  sphsoil_result_close(r);
}
END_TEST

/* The map's fields and the units labels come from the library's tables:
 * the named views in their order, then any other stored field of one or
 * two components; units as the file records them, shown with powers as
 * superscripts and nothing for a pure number. */
START_TEST(fields_and_units)
{
  static const char *const named[] = {
      "shear_strain", "plastic_strain", "stress_xx", "stress_yy", "stress_zz", "stress_xy",
      "mean_stress",  "displacement",   "velocity",  "material",  "density"};
  const size_t nv = render_field_count();
  ck_assert_uint_ge(nv, sizeof named / sizeof named[0]);
  for (size_t i = 0; i < sizeof named / sizeof named[0]; i++)
    ck_assert_str_eq(render_field_name(i), named[i]);
  ck_assert_ptr_null(render_field_name(nv));
  for (size_t i = 0; i < nv; i++)
    ck_assert(render_field_known(render_field_name(i)));
  ck_assert(!render_field_known("position") && !render_field_known("kind"));
  ck_assert(!render_field_known("strain")); /* not in the frames */
  ck_assert_str_eq(render_field_units("stress_xy"), "Pa");
  ck_assert_str_eq(render_field_units("mean_stress"), "Pa");
  ck_assert_str_eq(render_field_units("shear_strain"), "1");
  ck_assert_str_eq(render_field_units("density"), sphsoil_field_units("density"));
  ck_assert_str_eq(render_field_units("nope"), "");

  static const char *const labels[][2] = {{"kg/m^3", "kg/m\u00b3"},
                                          {"m^3/m", "m\u00b3/m"},
                                          {"m/s^2", "m/s\u00b2"},
                                          {"1", ""},
                                          {"", ""},
                                          {"1/s", "1/s"},
                                          {"m^-1", "m\u207b\u00b9"},
                                          {"J/m", "J/m"},
                                          {"x^", "x^"}};
  char buf[64];
  for (size_t i = 0; i < sizeof labels / sizeof labels[0]; i++) {
    render_units_label(labels[i][0], buf, sizeof buf);
    ck_assert_str_eq(buf, labels[i][1]);
  }
  render_units_label(NULL, buf, sizeof buf);
  ck_assert_str_eq(buf, "");
  render_units_label("kg/m^3", buf, 5); /* truncated, terminated */
  ck_assert_uint_lt(strlen(buf), 5);
}
END_TEST

START_TEST(series_plots)
{
  sphsoil_result *r = open_probe();
  sphsoil_result *r2 = open_probe();
  const sphsoil_result *both[2] = {r, r2};
  render_series_opts o;
  render_series_info info;
  char err[1024], path[700];
  unsigned char *png = NULL;
  size_t len = 0;
  ck_assert_str_eq(render_series_units(r, "time"), "s");
  ck_assert_str_eq(render_series_units(r, "kinetic_energy"), "J/m");
  ck_assert_str_eq(render_series_units(r, "no_such_series"), "");

  render_series_opts_init(&o);
  o.x = "time";
  o.y = "kinetic_energy";
  o.width = 700;
  o.height = 500;
  ck_assert_msg(render_series_to_buffer(both, 1, &o, &png, &len, &info, err, sizeof err) ==
                    SPHSOIL_OK,
                "%s", err);
  image im = decode(png, len);
  ck_assert_int_eq(im.w, 700);
  ck_assert_int_eq(im.h, 500);
  ck_assert_uint_gt(distinct_colors(&im), 10);
  ck_assert_uint_eq(info.curves, 1);
  ck_assert_double_le(info.xmin, 0.0);
  ck_assert_double_ge(info.xmax, 0.02);
  ck_assert_double_gt(info.ymin, 0.0); /* the block spins: KE > 0 throughout */
  cairo_surface_destroy(im.s);
  free(png);

  /* A y range across zero gets a zero line. */
  o.have_yrange = 1;
  o.ymin = -0.2385;
  o.ymax = 1.5 * info.ymax;
  ck_assert_msg(render_series_to_buffer(both, 1, &o, &png, &len, &info, err, sizeof err) ==
                    SPHSOIL_OK,
                "%s", err);
  im = decode(png, len);
  ck_assert_double_eq(info.ymin, -0.2385);
  ck_assert_uint_ge(info.nxticks, 2);
  ck_assert_uint_ge(info.nyticks, 2);
  double rgb[3], zero[3] = {0.35, 0.35, 0.35};
  render_category_color(0, rgb);
  ck_assert_uint_gt(count_color(&im, &info.axes, rgb, 0.05), 100);
  const double pyz =
      info.axes.y + info.axes.h - (0.0 - info.ymin) / (info.ymax - info.ymin) * info.axes.h;
  render_rect zrow = {info.axes.x, floor(pyz) - 1.0, info.axes.w, 3.0};
  ck_assert_uint_gt(count_color(&im, &zrow, zero, 0.08), (size_t)(0.3 * info.axes.w));
  cairo_surface_destroy(im.s);
  free(png);

  /* Two files and two y series to a file: four curves in four colours (the
   * same file twice: the second's curves cover the first's, whose colours show
   * in the legend). */
  const char *labels[2] = {"first run", "second run"};
  o.y = "kinetic_energy,strain_energy";
  o.labels = labels;
  path_in_dir(path, sizeof path, "series.png");
  ck_assert_msg(render_series_to_file(both, 2, &o, path, &info, err, sizeof err) == SPHSOIL_OK,
                "%s", err);
  ck_assert_uint_eq(info.curves, 4);
  unsigned char *fb = read_file(path, &len);
  im = decode(fb, len);
  ck_assert_int_eq(im.w, 700);
  for (size_t c = 0; c < 4; c++) {
    render_category_color(c, rgb);
    ck_assert_msg(count_color(&im, &info.axes, rgb, 0.05) > 10, "no pixels of curve %zu", c);
  }
  cairo_surface_destroy(im.s);
  free(fb);
  sphsoil_result_close(r);
  sphsoil_result_close(r2);
}
END_TEST

START_TEST(errors_name_the_problem)
{
  sphsoil_result *r = open_probe();
  render_map_opts o;
  render_series_opts so;
  char err[1024], path[700];
  unsigned char *png = (unsigned char *)"x";
  size_t len = 99;
  const size_t nf = sphsoil_result_frame_count(r);
  char want[64];

  render_map_opts_init(&o);
  o.field = "shear_stress";
  ck_assert_int_eq(render_map_to_buffer(r, &o, &png, &len, NULL, err, sizeof err),
                   SPHSOIL_ERR_NOTFOUND);
  ck_assert_ptr_null(png);
  ck_assert_uint_eq(len, 0);
  ck_assert_ptr_nonnull(strstr(err, "\"shear_stress\""));
  ck_assert_ptr_nonnull(strstr(err, "shear_strain"));
  ck_assert_ptr_nonnull(strstr(err, "mean_stress"));

  render_map_opts_init(&o);
  o.frame = (long)nf;
  ck_assert_int_eq(render_map_to_buffer(r, &o, &png, &len, NULL, err, sizeof err),
                   SPHSOIL_ERR_RANGE);
  snprintf(want, sizeof want, "frame %zu out of range", nf);
  ck_assert_msg(strstr(err, want) != NULL, "%s", err);
  snprintf(want, sizeof want, "0 to %zu", nf - 1);
  ck_assert_msg(strstr(err, want) != NULL, "%s", err);
  o.frame = -(long)nf - 1;
  ck_assert_int_eq(render_map_to_buffer(r, &o, &png, &len, NULL, err, sizeof err),
                   SPHSOIL_ERR_RANGE);
  o.frame = -(long)nf; /* counts from the end: frame 0 */
  ck_assert_int_eq(render_map_to_buffer(r, &o, &png, &len, NULL, err, sizeof err), SPHSOIL_OK);
  free(png);

  render_map_opts_init(&o);
  o.magnify = -1.0;
  ck_assert_int_eq(render_map_to_buffer(r, &o, &png, &len, NULL, err, sizeof err), SPHSOIL_ERR_ARG);
  ck_assert_ptr_nonnull(strstr(err, "magnification"));
  render_map_opts_init(&o);
  o.have_range = 1;
  o.range_min = 2.0;
  o.range_max = 1.0;
  ck_assert_int_eq(render_map_to_buffer(r, &o, &png, &len, NULL, err, sizeof err), SPHSOIL_ERR_ARG);
  ck_assert_ptr_nonnull(strstr(err, "MIN < MAX"));
  render_map_opts_init(&o);
  o.width = 10;
  ck_assert_int_eq(render_map_to_buffer(r, &o, &png, &len, NULL, err, sizeof err), SPHSOIL_ERR_ARG);
  ck_assert_ptr_nonnull(strstr(err, "10 x 700"));
  render_map_opts_init(&o);
  ck_assert_int_eq(render_map_to_file(r, &o, "/nonexistent-dir/x.png", NULL, err, sizeof err),
                   SPHSOIL_ERR_IO);
  ck_assert_ptr_nonnull(strstr(err, "/nonexistent-dir/x.png"));
  ck_assert_int_eq(render_map_to_buffer(NULL, &o, &png, &len, NULL, err, sizeof err),
                   SPHSOIL_ERR_ARG);
  ck_assert_int_eq(render_map_to_buffer(r, &o, NULL, NULL, NULL, NULL, 0), SPHSOIL_ERR_ARG);

  const sphsoil_result *one[1] = {r};
  render_series_opts_init(&so);
  so.x = "time";
  so.y = "crest_settlement";
  ck_assert_int_eq(render_series_to_buffer(one, 1, &so, &png, &len, NULL, err, sizeof err),
                   SPHSOIL_ERR_NOTFOUND);
  ck_assert_ptr_null(png);
  ck_assert_ptr_nonnull(strstr(err, "\"crest_settlement\""));
  ck_assert_ptr_nonnull(strstr(err, "plot_probe"));
  ck_assert_ptr_nonnull(strstr(err, "kinetic_energy")); /* the valid choices */
  so.x = "tim";
  so.y = "dt";
  ck_assert_int_eq(render_series_to_buffer(one, 1, &so, &png, &len, NULL, err, sizeof err),
                   SPHSOIL_ERR_NOTFOUND);
  ck_assert_ptr_nonnull(strstr(err, "\"tim\""));
  so.x = "time";
  so.y = "dt,";
  ck_assert_int_eq(render_series_to_buffer(one, 1, &so, &png, &len, NULL, err, sizeof err),
                   SPHSOIL_ERR_ARG);
  so.y = "dt";
  so.height = 100000;
  ck_assert_int_eq(render_series_to_buffer(one, 1, &so, &png, &len, NULL, err, sizeof err),
                   SPHSOIL_ERR_ARG);
  so.height = 400;
  ck_assert_int_eq(render_series_to_buffer(one, 0, &so, &png, &len, NULL, err, sizeof err),
                   SPHSOIL_ERR_ARG);
  path_in_dir(path, sizeof path, "no/such/dir.png");
  ck_assert_int_eq(render_series_to_file(one, 1, &so, path, NULL, err, sizeof err), SPHSOIL_ERR_IO);
  ck_assert_ptr_nonnull(strstr(err, "No such file or directory"));
  sphsoil_result_close(r);
}
END_TEST

/* No global state: threads drawing with their own result handles at the
 * same time get the same bytes as one thread alone. */
typedef struct draw_job {
  int series; /* 0 map, 1 series plot */
  unsigned char *png;
  size_t len;
  sphsoil_status st;
} draw_job;

static void *draw_thread(void *arg)
{
  draw_job *j = arg;
  sphsoil_result *r = NULL;
  char err[1024];
  j->st = sphsoil_result_open(g_h5, &r, err, sizeof err);
  if (j->st != SPHSOIL_OK)
    return NULL;
  for (int rep = 0; rep < 3 && j->st == SPHSOIL_OK; rep++) {
    free(j->png);
    j->png = NULL;
    if (j->series) {
      render_series_opts o;
      const sphsoil_result *one[1] = {r};
      render_series_opts_init(&o);
      o.y = "kinetic_energy,strain_energy";
      j->st = render_series_to_buffer(one, 1, &o, &j->png, &j->len, NULL, err, sizeof err);
    } else {
      render_map_opts o;
      render_map_opts_init(&o);
      o.field = "velocity";
      o.magnify = 4.0;
      j->st = render_map_to_buffer(r, &o, &j->png, &j->len, NULL, err, sizeof err);
    }
  }
  sphsoil_result_close(r);
  return NULL;
}

START_TEST(threads_draw_alike)
{
  draw_job solo[2], jobs[4];
  pthread_t th[4];
  memset(solo, 0, sizeof solo);
  memset(jobs, 0, sizeof jobs);
  for (int k = 0; k < 2; k++) {
    solo[k].series = k;
    draw_thread(&solo[k]);
    ck_assert_int_eq(solo[k].st, SPHSOIL_OK);
  }
  for (int k = 0; k < 4; k++) {
    jobs[k].series = k % 2;
    ck_assert_int_eq(pthread_create(&th[k], NULL, draw_thread, &jobs[k]), 0);
  }
  for (int k = 0; k < 4; k++) {
    pthread_join(th[k], NULL);
    ck_assert_int_eq(jobs[k].st, SPHSOIL_OK);
    const draw_job *ref = &solo[k % 2];
    ck_assert_uint_eq(jobs[k].len, ref->len);
    ck_assert_msg(memcmp(jobs[k].png, ref->png, ref->len) == 0, "thread %d drew other bytes", k);
    free(jobs[k].png);
  }
  free(solo[0].png);
  free(solo[1].png);
}
END_TEST

/* `sphsoil plot`: exit codes 0, 1 (usage), 4 (I/O), messages on stderr. */
static int run_cli(const char *args, char *stderr_text, size_t n)
{
  const char *bin = getenv("SPHSOIL_BIN");
  char cmd[2048], errpath[700];
  path_in_dir(errpath, sizeof errpath, "cli.err");
  snprintf(cmd, sizeof cmd, "'%s' plot %s >/dev/null 2>'%s'", bin ? bin : "build/sphsoil", args,
           errpath);
  int rc = system(cmd);
  stderr_text[0] = '\0';
  FILE *fp = fopen(errpath, "r");
  if (fp) {
    size_t k = fread(stderr_text, 1, n - 1, fp);
    stderr_text[k] = '\0';
    fclose(fp);
  }
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

START_TEST(cli_exit_codes)
{
  const char *bin = getenv("SPHSOIL_BIN");
  if (!bin && access("build/sphsoil", X_OK) != 0)
    return; /* run outside make check: nothing to test */
  char args[2048], msg[4096], png[700];
  struct stat stt;
  path_in_dir(png, sizeof png, "cli.png");
  snprintf(args, sizeof args, "'%s' --field velocity --magnify 3 --size 400x300 -o '%s'", g_h5,
           png);
  ck_assert_int_eq(run_cli(args, msg, sizeof msg), 0);
  ck_assert_int_eq(stat(png, &stt), 0);
  ck_assert_int_gt(stt.st_size, 1000);
  snprintf(args, sizeof args, "'%s' '%s' --series time:kinetic_energy -o '%s'", g_h5, g_h5, png);
  ck_assert_int_eq(run_cli(args, msg, sizeof msg), 0);

  snprintf(args, sizeof args, "'%s/missing.h5' -o '%s'", g_dir, png);
  ck_assert_int_eq(run_cli(args, msg, sizeof msg), 4);
  ck_assert_msg(strstr(msg, "missing.h5") != NULL, "%s", msg);
  snprintf(args, sizeof args, "'%s' --field pressure -o '%s'", g_h5, png);
  ck_assert_int_eq(run_cli(args, msg, sizeof msg), 1);
  ck_assert_msg(strstr(msg, "pressure") && strstr(msg, "mean_stress"), "%s", msg);
  snprintf(args, sizeof args, "'%s' --frame 1000 -o '%s'", g_h5, png);
  ck_assert_int_eq(run_cli(args, msg, sizeof msg), 1);
  ck_assert_msg(strstr(msg, "frame 1000 out of range"), "%s", msg);
  snprintf(args, sizeof args, "'%s' --series time:volume_change -o '%s'", g_h5, png);
  ck_assert_int_eq(run_cli(args, msg, sizeof msg), 1);
  ck_assert_msg(strstr(msg, "volume_change") && strstr(msg, "kinetic_energy"), "%s", msg);
  snprintf(args, sizeof args, "'%s' -o /nonexistent-dir/x.png", g_h5);
  ck_assert_int_eq(run_cli(args, msg, sizeof msg), 4);
  snprintf(args, sizeof args, "'%s' --size 12 -o '%s'", g_h5, png);
  ck_assert_int_eq(run_cli(args, msg, sizeof msg), 1);
  snprintf(args, sizeof args, "'%s' --range 3:1 -o '%s'", g_h5, png);
  ck_assert_int_eq(run_cli(args, msg, sizeof msg), 1);
  snprintf(args, sizeof args, "'%s' --kind rock -o '%s'", g_h5, png);
  ck_assert_int_eq(run_cli(args, msg, sizeof msg), 1);
  snprintf(args, sizeof args, "'%s' '%s' -o '%s'", g_h5, g_h5, png);
  ck_assert_int_eq(run_cli(args, msg, sizeof msg), 1);
  snprintf(args, sizeof args, "'%s' --bogus", g_h5);
  ck_assert_int_eq(run_cli(args, msg, sizeof msg), 1);
  ck_assert_int_eq(run_cli("", msg, sizeof msg), 1);
  /* the usage lists every field a map can show, with its label */
  for (size_t i = 0; i < render_field_count(); i++) {
    char label[128];
    ck_assert_int_eq(render_field_label(render_field_name(i), label, sizeof label), 0);
    ck_assert_msg(strstr(msg, render_field_name(i)) && strstr(msg, label), "%s", msg);
  }
  ck_assert_int_eq(render_field_label("nope", args, sizeof args), -1);
}
END_TEST

/* Each test runs in a forked child that exits after it: release the font
 * caches there, so that LeakSanitizer sees only what we leak. */
static void release_caches(void)
{
  render_release_caches();
}

static Suite *plot_suite(void)
{
  Suite *s = suite_create("plot");
  TCase *tc = tcase_create("core");
  tcase_set_timeout(tc, 60);
  tcase_add_checked_fixture(tc, NULL, release_caches);
  tcase_add_test(tc, colormap_and_ticks);
  tcase_add_test(tc, map_buffer_and_file);
  tcase_add_test(tc, map_pixels_match_values);
  tcase_add_test(tc, colorbar_spans_range);
  tcase_add_test(tc, map_kind_and_material);
  tcase_add_test(tc, magnify_geometry);
  tcase_add_test(tc, fields_and_units);
  tcase_add_test(tc, series_plots);
  tcase_add_test(tc, errors_name_the_problem);
  tcase_add_test(tc, threads_draw_alike);
  tcase_add_test(tc, cli_exit_codes);
  suite_add_tcase(s, tc);
  return s;
}

int main(void)
{
  char msg[2048];
  const char *tmp = getenv("TMPDIR"), *keep = getenv("SPHSOIL_TEST_KEEP");
  if (keep && keep[0]) {
    snprintf(g_dir, sizeof g_dir, "%s", keep);
    if (mkdir(g_dir, 0755) != 0 && errno != EEXIST) {
      fprintf(stderr, "cannot create %s: %s\n", g_dir, strerror(errno));
      return EXIT_FAILURE;
    }
  } else {
    snprintf(g_dir, sizeof g_dir, "%s/test_plot.XXXXXX", tmp && tmp[0] ? tmp : "/tmp");
    if (!mkdtemp(g_dir)) {
      fprintf(stderr, "mkdtemp: %s\n", strerror(errno));
      return EXIT_FAILURE;
    }
  }
  snprintf(g_h5, sizeof g_h5, "%s/probe.h5", g_dir);
  if (make_probe(msg, sizeof msg) != 0) {
    fprintf(stderr, "test_plot: cannot write the probe result: %s\n", msg);
    return EXIT_FAILURE;
  }
  const int failed = tu_run_suite(plot_suite());
  if (!(keep && keep[0])) {
    char cmd[700];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", g_dir); /* our own mkdtemp directory */
    if (system(cmd) != 0) {
      /* leave it */
    }
  }
  render_release_caches();
  return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
