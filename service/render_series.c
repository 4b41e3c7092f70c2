/*
 * render_series.c -- one recorded series against another (the paper's
 * Fig. 6: volume change against axial displacement, case 1 and case 2 in
 * one figure), several result files and several y series overlaid, with
 * nice 1-2-5 ticks, a light grid, a zero line where a range crosses zero,
 * axis labels with units and a legend in the emptiest corner.
 */
#include "render_int.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_Y 16

void render_series_opts_init(render_series_opts *o)
{
  memset(o, 0, sizeof *o);
  o->x = "time";
  o->y = "kinetic_energy";
  o->width = RENDER_DEFAULT_WIDTH;
  o->height = RENDER_DEFAULT_HEIGHT;
}

typedef struct curve {
  const double *x, *y;
  size_t len;
  char label[160];
} curve;

/* 1 when result r records series name. */
static int has_series(const sphsoil_result *r, const char *name)
{
  const size_t ns = sphsoil_result_series_count(r);
  for (size_t i = 0; i < ns; i++)
    if (!strcmp(sphsoil_result_series_name(r, i), name))
      return 1;
  return 0;
}

static sphsoil_status missing_series(const sphsoil_result *r, const char *file_label,
                                     const char *name, char *err, size_t n)
{
  char list[1024];
  size_t len = 0;
  const size_t ns = sphsoil_result_series_count(r);
  list[0] = '\0';
  for (size_t i = 0; i < ns && len + 1 < sizeof list; i++)
    len += (size_t)snprintf(list + len, sizeof list - len, "%s%s", i ? ", " : "",
                            sphsoil_result_series_name(r, i));
  return rd_err(SPHSOIL_ERR_NOTFOUND, err, n, "no series \"%s\" in %s (its series: %s)", name,
                file_label, ns ? list : "none");
}

/* Split a comma-separated list into at most MAX_Y names in buf. */
static size_t split_names(const char *s, char *buf, size_t bufsize, const char **names)
{
  size_t k = 0;
  snprintf(buf, bufsize, "%s", s);
  for (char *p = buf; k < MAX_Y;) {
    char *c = strchr(p, ',');
    if (c)
      *c = '\0';
    names[k++] = p;
    if (!c)
      break;
    p = c + 1;
  }
  return k;
}

static void axis_range(double lo, double hi, double *a, double *b)
{
  if (!(isfinite(lo) && isfinite(hi))) {
    *a = 0.0;
    *b = 1.0;
    return;
  }
  if (hi > lo) {
    const double pad = 0.04 * (hi - lo);
    *a = lo - pad;
    *b = hi + pad;
    return;
  }
  const double d = lo == 0.0 ? 1.0 : 0.5 * fabs(lo);
  *a = lo - d;
  *b = hi + d;
}

/* The units of series name of r as a label shows them ("" for none). */
static void units_label(const sphsoil_result *r, const char *name, char *buf, size_t n)
{
  render_units_label(render_series_units(r, name), buf, n);
}

/* "volume change (m³/m)" or several names sharing or not sharing units
 * (the units of the first result's series). */
static void axis_label(const sphsoil_result *r, const char *const *names, size_t k,
                       const rd_scale *s, char *buf, size_t n)
{
  size_t len = 0;
  int same = 1;
  char u0[64], u[64];
  units_label(r, names[0], u0, sizeof u0);
  for (size_t i = 1; i < k; i++) {
    units_label(r, names[i], u, sizeof u);
    same &= !strcmp(u, u0);
  }
  buf[0] = '\0';
  for (size_t i = 0; i < k && len + 1 < n; i++) {
    char pretty[128];
    rd_pretty_name(names[i], pretty, sizeof pretty);
    len += (size_t)snprintf(buf + len, n - len, "%s%s", i ? ", " : "", pretty);
    if (!same && len + 1 < n) {
      units_label(r, names[i], u, sizeof u);
      if (u[0])
        len += (size_t)snprintf(buf + len, n - len, " (%s)", u);
    }
  }
  if (same && s->label[0] && len + 1 < n)
    snprintf(buf + len, n - len, " (%s)", s->label);
}

/* Everything one plot needs, shared by its phases. */
typedef struct series_ctx {
  const sphsoil_result *const *r;
  size_t nr;
  render_series_opts o;
  render_series_info info;
  char ybuf[1024];
  const char *ys[MAX_Y]; /* the y series, in ybuf */
  size_t ny;
  rd_case *cs;   /* per result */
  double **data; /* per result: x then the ys, len each */
  curve *cv;
  size_t ncv;
  size_t npts; /* finite points over all curves */
  /* layout */
  double W, H, f, tick;
  rd_scale xs, ysc;
  double xstep, ystep;
} series_ctx;

/* The options, checked; the y list split. */
static sphsoil_status series_options(series_ctx *c, const render_series_opts *oin, char *err,
                                     size_t n)
{
  sphsoil_status st;
  if (oin)
    c->o = *oin;
  else
    render_series_opts_init(&c->o);
  const render_series_opts *o = &c->o;
  if (!o->x || !o->x[0] || !o->y || !o->y[0])
    return rd_err(SPHSOIL_ERR_ARG, err, n, "a series plot needs an x and a y series (X:Y)");
  if (o->have_yrange && !(isfinite(o->ymin) && isfinite(o->ymax) && o->ymin < o->ymax))
    return rd_err(SPHSOIL_ERR_ARG, err, n, "y range %g:%g: needs finite MIN < MAX", o->ymin,
                  o->ymax);
  if ((st = rd_check_size(o->width, o->height, err, n)) != SPHSOIL_OK)
    return st;
  c->ny = split_names(o->y, c->ybuf, sizeof c->ybuf, c->ys);
  for (size_t k = 0; k < c->ny; k++)
    if (!c->ys[k][0])
      return rd_err(SPHSOIL_ERR_ARG, err, n, "empty series name in the y list \"%s\"", o->y);
  return SPHSOIL_OK;
}

/* Every named series in every file, before reading any. */
static sphsoil_status series_check_names(const series_ctx *c, char *err, size_t n)
{
  for (size_t i = 0; i < c->nr; i++) {
    char file_label[200];
    const rd_case *cs = &c->cs[i];
    if (c->nr == 1)
      snprintf(file_label, sizeof file_label, "%s", cs->name[0] ? cs->name : "the result");
    else if (cs->name[0])
      snprintf(file_label, sizeof file_label, "result %zu (%s)", i + 1, cs->name);
    else
      snprintf(file_label, sizeof file_label, "result %zu", i + 1);
    if (!has_series(c->r[i], c->o.x))
      return missing_series(c->r[i], file_label, c->o.x, err, n);
    for (size_t k = 0; k < c->ny; k++)
      if (!has_series(c->r[i], c->ys[k]))
        return missing_series(c->r[i], file_label, c->ys[k], err, n);
  }
  return SPHSOIL_OK;
}

/* The legend text of curve k of result i. */
static void curve_label(const series_ctx *c, size_t i, size_t k, char *buf, size_t n)
{
  char pretty[128];
  rd_pretty_name(c->ys[k], pretty, sizeof pretty);
  const char *lab = c->o.labels && c->o.labels[i] ? c->o.labels[i]
                    : c->cs[i].name[0]            ? c->cs[i].name
                                                  : NULL;
  char fallback[32];
  if (!lab) {
    snprintf(fallback, sizeof fallback, "result %zu", i + 1);
    lab = fallback;
  }
  if (c->ny == 1)
    snprintf(buf, n, "%s", lab);
  else if (c->nr == 1)
    snprintf(buf, n, "%s", pretty);
  else
    snprintf(buf, n, "%.80s: %.70s", lab, pretty);
}

/* Read x and the ys of every result; one curve per (result, y). */
static sphsoil_status series_read(series_ctx *c, char *err, size_t n)
{
  for (size_t i = 0; i < c->nr; i++) {
    const size_t len = sphsoil_result_series_length(c->r[i]);
    c->data[i] = malloc((len ? len : 1) * (c->ny + 1) * sizeof **c->data);
    if (!c->data[i])
      return rd_err(SPHSOIL_ERR_NOMEM, err, n, "out of memory for %zu rows", len);
    for (size_t k = 0; k <= c->ny; k++) {
      const char *nm = k ? c->ys[k - 1] : c->o.x;
      if (sphsoil_result_read_series(c->r[i], nm, c->data[i] + k * len, len) != SPHSOIL_OK)
        return rd_err(SPHSOIL_ERR_HDF5, err, n, "%s", sphsoil_result_errmsg(c->r[i]));
    }
    for (size_t k = 0; k < c->ny; k++) {
      curve *cv = &c->cv[c->ncv++];
      cv->x = c->data[i];
      cv->y = c->data[i] + (k + 1) * len;
      cv->len = len;
      curve_label(c, i, k, cv->label, sizeof cv->label);
    }
  }
  return SPHSOIL_OK;
}

/* Axis ranges from the finite points (or the y range asked for). */
static void series_ranges(series_ctx *c)
{
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  c->npts = 0;
  for (size_t k = 0; k < c->ncv; k++)
    for (size_t j = 0; j < c->cv[k].len; j++) {
      const double xv = c->cv[k].x[j], yv = c->cv[k].y[j];
      if (!isfinite(xv) || !isfinite(yv))
        continue;
      x0 = fmin(x0, xv);
      x1 = fmax(x1, xv);
      y0 = fmin(y0, yv);
      y1 = fmax(y1, yv);
      c->npts++;
    }
  memset(&c->info, 0, sizeof c->info);
  c->info.curves = c->ncv;
  axis_range(x0, x1, &c->info.xmin, &c->info.xmax);
  if (c->o.have_yrange) {
    c->info.ymin = c->o.ymin;
    c->info.ymax = c->o.ymax;
  } else {
    axis_range(y0, y1, &c->info.ymin, &c->info.ymax);
  }
}

/* Scales, margins, the axes box and the ticks. */
static sphsoil_status series_layout(cairo_t *cr, series_ctx *c, char *err, size_t n)
{
  render_series_info *info = &c->info;
  const double f = c->f;
  char u[64];
  units_label(c->r[0], c->o.x, u, sizeof u);
  rd_choose_scale(u, fmax(fabs(info->xmin), fabs(info->xmax)), &c->xs);
  units_label(c->r[0], c->ys[0], u, sizeof u);
  rd_choose_scale(u, fmax(fabs(info->ymin), fabs(info->ymax)), &c->ysc);
  const double T = 4.4 * f, B = 3.6 * f, Rm = 1.6 * f;
  info->nyticks = render_nice_ticks(info->ymin, info->ymax, c->H > 500 ? 8 : 5, info->yticks,
                                    RENDER_MAX_TICKS, &c->ystep);
  rd_font(cr, 0.85 * f, 0);
  const double L = 0.8 * f + f + 0.6 * f +
                   rd_ticks_width(cr, info->yticks, info->nyticks, c->ystep, c->ysc.factor) +
                   0.3 * f + c->tick;
  info->axes.x = round(L);
  info->axes.y = round(T);
  info->axes.w = round(c->W - L - Rm);
  info->axes.h = round(c->H - T - B);
  if (info->axes.w < 20.0 || info->axes.h < 20.0)
    return rd_err(SPHSOIL_ERR_ARG, err, n, "picture size %d x %d leaves no room for the axes",
                  c->o.width, c->o.height);
  /* x labels are wider than tall: fewer x ticks than the width allows. */
  double xlw = fmax(rd_text_width(cr, "\u22120.000"), 4.0 * f);
  int xtarget = (int)(info->axes.w / (1.8 * xlw));
  xtarget = xtarget < 2 ? 2 : xtarget > 10 ? 10 : xtarget;
  info->nxticks =
      render_nice_ticks(info->xmin, info->xmax, xtarget, info->xticks, RENDER_MAX_TICKS, &c->xstep);
  return SPHSOIL_OK;
}

/* Pixel of a data value, inside the axes. */
static double px_of(const render_series_info *info, double v)
{
  return info->axes.x + (v - info->xmin) / (info->xmax - info->xmin) * info->axes.w;
}

static double py_of(const render_series_info *info, double v)
{
  return info->axes.y + info->axes.h - (v - info->ymin) / (info->ymax - info->ymin) * info->axes.h;
}

/* Grid and zero lines. */
static void draw_grid(cairo_t *cr, const render_series_info *info)
{
  const render_rect ax = info->axes;
  cairo_set_line_width(cr, 1.0);
  cairo_set_source_rgb(cr, 0.9, 0.9, 0.9);
  for (size_t i = 0; i < info->nxticks; i++) {
    const double px = floor(px_of(info, info->xticks[i])) + 0.5;
    cairo_move_to(cr, px, ax.y);
    cairo_line_to(cr, px, ax.y + ax.h);
  }
  for (size_t i = 0; i < info->nyticks; i++) {
    const double py = floor(py_of(info, info->yticks[i])) + 0.5;
    cairo_move_to(cr, ax.x, py);
    cairo_line_to(cr, ax.x + ax.w, py);
  }
  cairo_stroke(cr);
  cairo_set_source_rgb(cr, 0.35, 0.35, 0.35);
  cairo_set_line_width(cr, 1.2);
  if (info->ymin < 0.0 && info->ymax > 0.0) {
    const double py = floor(py_of(info, 0.0)) + 0.5;
    cairo_move_to(cr, ax.x, py);
    cairo_line_to(cr, ax.x + ax.w, py);
  }
  if (info->xmin < 0.0 && info->xmax > 0.0) {
    const double px = floor(px_of(info, 0.0)) + 0.5;
    cairo_move_to(cr, px, ax.y);
    cairo_line_to(cr, px, ax.y + ax.h);
  }
  cairo_stroke(cr);
}

/* Curves, clipped; NaN breaks a line; a lone point gets a dot. */
static void draw_curves(cairo_t *cr, const series_ctx *c)
{
  const render_series_info *info = &c->info;
  const render_rect ax = info->axes;
  const double f = c->f;
  cairo_save(cr);
  cairo_rectangle(cr, ax.x, ax.y, ax.w, ax.h);
  cairo_clip(cr);
  cairo_set_line_width(cr, fmax(1.5, 0.16 * f));
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  for (size_t k = 0; k < c->ncv; k++) {
    const curve *cv = &c->cv[k];
    double rgb[3];
    render_category_color(k, rgb);
    cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
    int pen = 0;
    for (size_t j = 0; j < cv->len; j++) {
      const double xv = cv->x[j], yv = cv->y[j];
      if (!isfinite(xv) || !isfinite(yv)) {
        pen = 0;
        continue;
      }
      const int prev_ok = j > 0 && isfinite(cv->x[j - 1]) && isfinite(cv->y[j - 1]);
      const int next_ok = j + 1 < cv->len && isfinite(cv->x[j + 1]) && isfinite(cv->y[j + 1]);
      if (!prev_ok && !next_ok) {
        cairo_stroke(cr);
        cairo_arc(cr, px_of(info, xv), py_of(info, yv), 0.25 * f, 0, 2 * M_PI);
        cairo_fill(cr);
        pen = 0;
        continue;
      }
      if (pen)
        cairo_line_to(cr, px_of(info, xv), py_of(info, yv));
      else
        cairo_move_to(cr, px_of(info, xv), py_of(info, yv));
      pen = 1;
    }
    cairo_stroke(cr);
  }
  cairo_restore(cr);
  if (c->npts == 0) {
    rd_font(cr, f, 0);
    cairo_set_source_rgb(cr, 0.4, 0.4, 0.4);
    rd_text(cr, "no recorded values", ax.x + 0.5 * ax.w, ax.y + 0.5 * ax.h, 0.5, 0.5, 0.0);
  }
}

/* Frame, ticks, tick labels, axis labels. */
static void draw_series_axes(cairo_t *cr, const series_ctx *c)
{
  const render_series_info *info = &c->info;
  const render_rect ax = info->axes;
  const double f = c->f, tick = c->tick;
  char buf[1024], fitted[1024];
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 1.0);
  cairo_rectangle(cr, ax.x + 0.5, ax.y + 0.5, ax.w, ax.h);
  cairo_stroke(cr);
  rd_font(cr, 0.85 * f, 0);
  for (size_t i = 0; i < info->nxticks; i++) {
    const double px = floor(px_of(info, info->xticks[i])) + 0.5;
    cairo_move_to(cr, px, ax.y + ax.h);
    cairo_line_to(cr, px, ax.y + ax.h + tick);
    cairo_stroke(cr);
    rd_format_tick(info->xticks[i] / c->xs.factor, c->xstep / c->xs.factor, buf, sizeof buf);
    rd_text(cr, buf, px, ax.y + ax.h + tick + 0.35 * f, 0.5, 0.0, 0.0);
  }
  for (size_t i = 0; i < info->nyticks; i++) {
    const double py = floor(py_of(info, info->yticks[i])) + 0.5;
    cairo_move_to(cr, ax.x, py);
    cairo_line_to(cr, ax.x - tick, py);
    cairo_stroke(cr);
    rd_format_tick(info->yticks[i] / c->ysc.factor, c->ystep / c->ysc.factor, buf, sizeof buf);
    rd_text(cr, buf, ax.x - tick - 0.3 * f, py, 1.0, 0.5, 0.0);
  }
  rd_font(cr, 0.95 * f, 0);
  const char *xn[1] = {c->o.x};
  axis_label(c->r[0], xn, 1, &c->xs, buf, sizeof buf);
  rd_fit_text(cr, buf, ax.w, fitted, sizeof fitted);
  rd_text(cr, fitted, ax.x + 0.5 * ax.w, ax.y + ax.h + tick + 1.6 * f, 0.5, 0.0, 0.0);
  axis_label(c->r[0], c->ys, c->ny, &c->ysc, buf, sizeof buf);
  rd_fit_text(cr, buf, ax.h, fitted, sizeof fitted);
  rd_text(cr, fitted, 0.8 * f, ax.y + 0.5 * ax.h, 0.5, 0.0, M_PI / 2);
}

/* Legend in the corner that covers the fewest points. */
static void draw_legend(cairo_t *cr, const series_ctx *c)
{
  const render_series_info *info = &c->info;
  const render_rect ax = info->axes;
  const double f = c->f;
  char fitted[1024];
  rd_font(cr, 0.85 * f, 0);
  double lw = 0.0;
  for (size_t k = 0; k < c->ncv; k++)
    lw = fmax(lw, rd_text_width(cr, c->cv[k].label));
  lw = fmin(lw, 0.6 * ax.w);
  const double row = 1.45 * f, sw = 2.2 * f;
  const double bw = 0.6 * f + sw + 0.5 * f + lw + 0.6 * f, bh = 0.5 * f + row * c->ncv + 0.2 * f;
  const double m = 0.6 * f;
  const double cx[4] = {ax.x + ax.w - m - bw, ax.x + m, ax.x + m, ax.x + ax.w - m - bw};
  const double cy[4] = {ax.y + m, ax.y + m, ax.y + ax.h - m - bh, ax.y + ax.h - m - bh};
  size_t best = 0, best_count = (size_t)-1;
  for (int q = 0; q < 4; q++) {
    size_t count = 0;
    for (size_t k = 0; k < c->ncv; k++)
      for (size_t j = 0; j < c->cv[k].len; j++) {
        const double px = px_of(info, c->cv[k].x[j]), py = py_of(info, c->cv[k].y[j]);
        count += px >= cx[q] && px <= cx[q] + bw && py >= cy[q] && py <= cy[q] + bh;
      }
    if (count < best_count) {
      best_count = count;
      best = (size_t)q;
    }
  }
  const double lx = cx[best], ly = cy[best];
  cairo_set_source_rgba(cr, 1, 1, 1, 0.85);
  cairo_rectangle(cr, lx, ly, bw, bh);
  cairo_fill_preserve(cr);
  cairo_set_source_rgb(cr, 0.6, 0.6, 0.6);
  cairo_set_line_width(cr, 1.0);
  cairo_stroke(cr);
  /* Swatches as whole-pixel bars: crisp, and exactly the curve's colour. */
  const double sh = fmax(2.0, round(fmax(1.5, 0.16 * f)));
  for (size_t k = 0; k < c->ncv; k++) {
    double rgb[3];
    const double yy = ly + 0.5 * f + row * k + 0.5 * row;
    render_category_color(k, rgb);
    cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
    cairo_rectangle(cr, round(lx + 0.6 * f), round(yy - 0.5 * sh), round(sw), sh);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    rd_fit_text(cr, c->cv[k].label, lw, fitted, sizeof fitted);
    rd_text(cr, fitted, lx + 0.6 * f + sw + 0.5 * f, yy, 0.0, 0.5, 0.0);
  }
}

/* Title: the series; the cases and how their runs ended. */
static void draw_series_title(cairo_t *cr, const series_ctx *c)
{
  const double f = c->f, W = c->W;
  char xp[128], buf[1024], fitted[1024];
  size_t len = 0;
  rd_pretty_name(c->o.x, xp, sizeof xp);
  buf[0] = '\0';
  for (size_t k = 0; k < c->ny && len + 1 < sizeof buf; k++) {
    char yp[128];
    rd_pretty_name(c->ys[k], yp, sizeof yp);
    len += (size_t)snprintf(buf + len, sizeof buf - len, "%s%s", k ? ", " : "", yp);
  }
  if (len + 1 < sizeof buf)
    snprintf(buf + len, sizeof buf - len, " against %s", xp);
  cairo_set_source_rgb(cr, 0, 0, 0);
  rd_font(cr, 1.15 * f, 1);
  rd_fit_text(cr, buf, W - 1.6 * f, fitted, sizeof fitted);
  rd_text(cr, fitted, 0.5 * W, 0.9 * f, 0.5, 0.0, 0.0);
  len = 0;
  buf[0] = '\0';
  for (size_t i = 0; i < c->nr && len + 1 < sizeof buf; i++) {
    const char *why = sphsoil_result_stop_reason(c->r[i]);
    len += (size_t)snprintf(buf + len, sizeof buf - len, "%s%s", i ? ", " : "",
                            c->cs[i].name[0] ? c->cs[i].name : "result");
    if (why && !strcmp(why, "running") && len + 1 < sizeof buf)
      len += (size_t)snprintf(buf + len, sizeof buf - len, " (run in progress)");
    else if (why && why[0] && strcmp(why, "finished") && len + 1 < sizeof buf)
      len += (size_t)snprintf(buf + len, sizeof buf - len, " (run ended: %s)", why);
  }
  rd_font(cr, 0.9 * f, 0);
  rd_fit_text(cr, buf, W - 1.6 * f, fitted, sizeof fitted);
  rd_text(cr, fitted, 0.5 * W, 2.6 * f, 0.5, 0.0, 0.0);
}

/* Read, lay out, draw the phases above, encode. */
static sphsoil_status series_draw(series_ctx *c, const char *path, unsigned char **png,
                                  size_t *png_size, char *err, size_t n)
{
  cairo_surface_t *surf = NULL;
  cairo_t *cr = NULL;
  sphsoil_status st;
  c->cs = calloc(c->nr, sizeof *c->cs);
  c->data = calloc(c->nr, sizeof *c->data);
  c->cv = calloc(c->nr * c->ny, sizeof *c->cv);
  if (!c->cs || !c->data || !c->cv)
    return rd_err(SPHSOIL_ERR_NOMEM, err, n, "out of memory");
  for (size_t i = 0; i < c->nr; i++)
    if ((st = rd_case_load(c->r[i], &c->cs[i], err, n)) != SPHSOIL_OK)
      return st;
  if ((st = series_check_names(c, err, n)) != SPHSOIL_OK ||
      (st = series_read(c, err, n)) != SPHSOIL_OK)
    return st;
  series_ranges(c);
  if ((st = rd_surface_new(c->o.width, c->o.height, &surf, &cr, err, n)) != SPHSOIL_OK)
    return st;
  c->W = c->o.width;
  c->H = c->o.height;
  c->f = rd_base_font(c->o.width, c->o.height);
  c->tick = 0.4 * c->f;
  if ((st = series_layout(cr, c, err, n)) == SPHSOIL_OK) {
    draw_grid(cr, &c->info);
    draw_curves(cr, c);
    draw_series_axes(cr, c);
    draw_legend(cr, c);
    draw_series_title(cr, c);
    st = rd_png_out(cr, path, png, png_size, err, n);
  }
  cairo_destroy(cr);
  cairo_surface_destroy(surf);
  return st;
}

static sphsoil_status series_render(const sphsoil_result *const *r, size_t nr,
                                    const render_series_opts *oin, const char *path,
                                    unsigned char **png, size_t *png_size,
                                    render_series_info *info_out, char *err, size_t n)
{
  series_ctx *c;
  sphsoil_status st;
  rd_begin(err, n, png, png_size);
  if (!r || nr == 0)
    return rd_err(SPHSOIL_ERR_ARG, err, n, "no result to plot");
  for (size_t i = 0; i < nr; i++)
    if (!r[i])
      return rd_err(SPHSOIL_ERR_ARG, err, n, "result %zu is NULL", i);
  if (!path && (!png || !png_size))
    return rd_err(SPHSOIL_ERR_ARG, err, n, "no PNG file or buffer to draw into");
  c = calloc(1, sizeof *c);
  if (!c)
    return rd_err(SPHSOIL_ERR_NOMEM, err, n, "out of memory");
  c->r = r;
  c->nr = nr;
  st = series_options(c, oin, err, n);
  if (st == SPHSOIL_OK)
    st = series_draw(c, path, png, png_size, err, n);
  if (st == SPHSOIL_OK && info_out)
    *info_out = c->info;
  if (c->data)
    for (size_t i = 0; i < nr; i++)
      free(c->data[i]);
  free(c->data);
  free(c->cv);
  if (c->cs)
    for (size_t i = 0; i < nr; i++)
      rd_case_free(&c->cs[i]);
  free(c->cs);
  free(c);
  return st;
}

sphsoil_status render_series_to_file(const sphsoil_result *const *r, size_t nr,
                                     const render_series_opts *o, const char *png_path,
                                     render_series_info *info, char *err, size_t err_size)
{
  if (!png_path || !png_path[0])
    return rd_err(SPHSOIL_ERR_ARG, err, err_size, "no PNG file name");
  return series_render(r, nr, o, png_path, NULL, NULL, info, err, err_size);
}

sphsoil_status render_series_to_buffer(const sphsoil_result *const *r, size_t nr,
                                       const render_series_opts *o, unsigned char **png,
                                       size_t *png_size, render_series_info *info, char *err,
                                       size_t err_size)
{
  return series_render(r, nr, o, NULL, png, png_size, info, err, err_size);
}
