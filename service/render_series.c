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

/* "volume change (m³/m)" or several names sharing or not sharing units. */
static void axis_label(const rd_case *c, const char *const *names, size_t k, const rd_scale *s,
                       char *buf, size_t n)
{
  size_t len = 0;
  int same = 1;
  for (size_t i = 1; i < k; i++)
    same &= !strcmp(rd_series_units(c, names[i]), rd_series_units(c, names[0]));
  buf[0] = '\0';
  for (size_t i = 0; i < k && len + 1 < n; i++) {
    char pretty[128];
    rd_pretty_name(names[i], pretty, sizeof pretty);
    len += (size_t)snprintf(buf + len, n - len, "%s%s", i ? ", " : "", pretty);
    if (!same && len + 1 < n) {
      const char *u = rd_series_units(c, names[i]);
      if (u[0])
        len += (size_t)snprintf(buf + len, n - len, " (%s)", u);
    }
  }
  if (same && s->label[0] && len + 1 < n)
    snprintf(buf + len, n - len, " (%s)", s->label);
}

static sphsoil_status series_render(const sphsoil_result *const *r, size_t nr,
                                    const render_series_opts *oin, const char *path,
                                    unsigned char **png, size_t *png_size,
                                    render_series_info *info_out, char *err, size_t n)
{
  render_series_opts o;
  render_series_info info;
  rd_case *cs = NULL;
  double **data = NULL; /* per result: x then the ys, len each */
  curve *cv = NULL;
  size_t ncv = 0;
  cairo_surface_t *surf = NULL;
  cairo_t *cr = NULL;
  sphsoil_status st = SPHSOIL_OK;
  char ybuf[1024], buf[1024], fitted[1024];
  const char *ys[MAX_Y];

  if (err && n)
    err[0] = '\0';
  if (png) {
    *png = NULL;
    if (png_size)
      *png_size = 0;
  }
  if (!r || nr == 0)
    return rd_err(SPHSOIL_ERR_ARG, err, n, "no result to plot");
  for (size_t i = 0; i < nr; i++)
    if (!r[i])
      return rd_err(SPHSOIL_ERR_ARG, err, n, "result %zu is NULL", i);
  if (!path && (!png || !png_size))
    return rd_err(SPHSOIL_ERR_ARG, err, n, "no PNG file or buffer to draw into");
  if (oin)
    o = *oin;
  else
    render_series_opts_init(&o);
  if (!o.x || !o.x[0] || !o.y || !o.y[0])
    return rd_err(SPHSOIL_ERR_ARG, err, n, "a series plot needs an x and a y series (X:Y)");
  if (o.have_yrange && !(isfinite(o.ymin) && isfinite(o.ymax) && o.ymin < o.ymax))
    return rd_err(SPHSOIL_ERR_ARG, err, n, "y range %g:%g: needs finite MIN < MAX", o.ymin, o.ymax);
  if ((st = rd_check_size(o.width, o.height, err, n)) != SPHSOIL_OK)
    return st;
  const size_t ny = split_names(o.y, ybuf, sizeof ybuf, ys);
  for (size_t k = 0; k < ny; k++)
    if (!ys[k][0])
      return rd_err(SPHSOIL_ERR_ARG, err, n, "empty series name in the y list \"%s\"", o.y);

  cs = calloc(nr, sizeof *cs);
  data = calloc(nr, sizeof *data);
  cv = calloc(nr * ny, sizeof *cv);
  if (!cs || !data || !cv) {
    st = rd_err(SPHSOIL_ERR_NOMEM, err, n, "out of memory");
    goto done;
  }
  for (size_t i = 0; i < nr; i++)
    if ((st = rd_case_load(r[i], &cs[i], err, n)) != SPHSOIL_OK)
      goto done;

  /* Every named series in every file, before reading any. */
  for (size_t i = 0; i < nr; i++) {
    char file_label[200];
    if (nr == 1)
      snprintf(file_label, sizeof file_label, "%s", cs[i].name[0] ? cs[i].name : "the result");
    else if (cs[i].name[0])
      snprintf(file_label, sizeof file_label, "result %zu (%s)", i + 1, cs[i].name);
    else
      snprintf(file_label, sizeof file_label, "result %zu", i + 1);
    if (!has_series(r[i], o.x)) {
      st = missing_series(r[i], file_label, o.x, err, n);
      goto done;
    }
    for (size_t k = 0; k < ny; k++)
      if (!has_series(r[i], ys[k])) {
        st = missing_series(r[i], file_label, ys[k], err, n);
        goto done;
      }
  }

  for (size_t i = 0; i < nr; i++) {
    const size_t len = sphsoil_result_series_length(r[i]);
    data[i] = malloc((len ? len : 1) * (ny + 1) * sizeof **data);
    if (!data[i]) {
      st = rd_err(SPHSOIL_ERR_NOMEM, err, n, "out of memory for %zu rows", len);
      goto done;
    }
    for (size_t k = 0; k <= ny; k++) {
      const char *nm = k ? ys[k - 1] : o.x;
      if (sphsoil_result_read_series(r[i], nm, data[i] + k * len, len) != SPHSOIL_OK) {
        st = rd_err(SPHSOIL_ERR_HDF5, err, n, "%s", sphsoil_result_errmsg(r[i]));
        goto done;
      }
    }
    for (size_t k = 0; k < ny; k++) {
      curve *c = &cv[ncv++];
      c->x = data[i];
      c->y = data[i] + (k + 1) * len;
      c->len = len;
      char pretty[128];
      rd_pretty_name(ys[k], pretty, sizeof pretty);
      const char *lab = o.labels && o.labels[i] ? o.labels[i] : cs[i].name[0] ? cs[i].name : NULL;
      char fallback[32];
      if (!lab) {
        snprintf(fallback, sizeof fallback, "result %zu", i + 1);
        lab = fallback;
      }
      if (ny == 1)
        snprintf(c->label, sizeof c->label, "%s", lab);
      else if (nr == 1)
        snprintf(c->label, sizeof c->label, "%s", pretty);
      else
        snprintf(c->label, sizeof c->label, "%.80s: %.70s", lab, pretty);
    }
  }

  /* Data ranges over the finite points. */
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  size_t npts = 0;
  for (size_t c = 0; c < ncv; c++)
    for (size_t j = 0; j < cv[c].len; j++) {
      const double xv = cv[c].x[j], yv = cv[c].y[j];
      if (!isfinite(xv) || !isfinite(yv))
        continue;
      x0 = fmin(x0, xv);
      x1 = fmax(x1, xv);
      y0 = fmin(y0, yv);
      y1 = fmax(y1, yv);
      npts++;
    }
  memset(&info, 0, sizeof info);
  info.curves = ncv;
  axis_range(x0, x1, &info.xmin, &info.xmax);
  if (o.have_yrange) {
    info.ymin = o.ymin;
    info.ymax = o.ymax;
  } else {
    axis_range(y0, y1, &info.ymin, &info.ymax);
  }

  if ((st = rd_surface_new(o.width, o.height, &surf, &cr, err, n)) != SPHSOIL_OK)
    goto done;
  const double W = o.width, H = o.height, f = rd_base_font(o.width, o.height);
  const double tick = 0.4 * f;
  rd_scale xs, ysc;
  rd_choose_scale(rd_series_units(&cs[0], o.x), fmax(fabs(info.xmin), fabs(info.xmax)), &xs);
  rd_choose_scale(rd_series_units(&cs[0], ys[0]), fmax(fabs(info.ymin), fabs(info.ymax)), &ysc);
  double xstep, ystep;
  const double T = 4.4 * f, B = 3.6 * f, Rm = 1.6 * f;
  info.nyticks = render_nice_ticks(info.ymin, info.ymax, H > 500 ? 8 : 5, info.yticks,
                                   RENDER_MAX_TICKS, &ystep);
  rd_font(cr, 0.85 * f, 0);
  const double L = 0.8 * f + f + 0.6 * f +
                   rd_ticks_width(cr, info.yticks, info.nyticks, ystep, ysc.factor) + 0.3 * f +
                   tick;
  info.axes.x = round(L);
  info.axes.y = round(T);
  info.axes.w = round(W - L - Rm);
  info.axes.h = round(H - T - B);
  if (info.axes.w < 20.0 || info.axes.h < 20.0) {
    st = rd_err(SPHSOIL_ERR_ARG, err, n, "picture size %d x %d leaves no room for the axes",
                o.width, o.height);
    goto done;
  }
  /* x labels are wider than tall: fewer x ticks than the width allows. */
  double xlw = fmax(rd_text_width(cr, "\u22120.000"), 4.0 * f);
  int xtarget = (int)(info.axes.w / (1.8 * xlw));
  xtarget = xtarget < 2 ? 2 : xtarget > 10 ? 10 : xtarget;
  info.nxticks =
      render_nice_ticks(info.xmin, info.xmax, xtarget, info.xticks, RENDER_MAX_TICKS, &xstep);
  const render_rect ax = info.axes;
#define PX(v) (ax.x + ((v)-info.xmin) / (info.xmax - info.xmin) * ax.w)
#define PY(v) (ax.y + ax.h - ((v)-info.ymin) / (info.ymax - info.ymin) * ax.h)

  /* Grid and zero lines. */
  cairo_set_line_width(cr, 1.0);
  cairo_set_source_rgb(cr, 0.9, 0.9, 0.9);
  for (size_t i = 0; i < info.nxticks; i++) {
    const double px = floor(PX(info.xticks[i])) + 0.5;
    cairo_move_to(cr, px, ax.y);
    cairo_line_to(cr, px, ax.y + ax.h);
  }
  for (size_t i = 0; i < info.nyticks; i++) {
    const double py = floor(PY(info.yticks[i])) + 0.5;
    cairo_move_to(cr, ax.x, py);
    cairo_line_to(cr, ax.x + ax.w, py);
  }
  cairo_stroke(cr);
  cairo_set_source_rgb(cr, 0.35, 0.35, 0.35);
  cairo_set_line_width(cr, 1.2);
  if (info.ymin < 0.0 && info.ymax > 0.0) {
    const double py = floor(PY(0.0)) + 0.5;
    cairo_move_to(cr, ax.x, py);
    cairo_line_to(cr, ax.x + ax.w, py);
  }
  if (info.xmin < 0.0 && info.xmax > 0.0) {
    const double px = floor(PX(0.0)) + 0.5;
    cairo_move_to(cr, px, ax.y);
    cairo_line_to(cr, px, ax.y + ax.h);
  }
  cairo_stroke(cr);

  /* Curves, clipped; NaN breaks a line; a lone point gets a dot. */
  cairo_save(cr);
  cairo_rectangle(cr, ax.x, ax.y, ax.w, ax.h);
  cairo_clip(cr);
  cairo_set_line_width(cr, fmax(1.5, 0.16 * f));
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  for (size_t c = 0; c < ncv; c++) {
    double rgb[3];
    render_category_color(c, rgb);
    cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
    int pen = 0;
    for (size_t j = 0; j < cv[c].len; j++) {
      const double xv = cv[c].x[j], yv = cv[c].y[j];
      if (!isfinite(xv) || !isfinite(yv)) {
        pen = 0;
        continue;
      }
      const int prev_ok = j > 0 && isfinite(cv[c].x[j - 1]) && isfinite(cv[c].y[j - 1]);
      const int next_ok = j + 1 < cv[c].len && isfinite(cv[c].x[j + 1]) && isfinite(cv[c].y[j + 1]);
      if (!prev_ok && !next_ok) {
        cairo_stroke(cr);
        cairo_arc(cr, PX(xv), PY(yv), 0.25 * f, 0, 2 * M_PI);
        cairo_fill(cr);
        pen = 0;
        continue;
      }
      if (pen)
        cairo_line_to(cr, PX(xv), PY(yv));
      else
        cairo_move_to(cr, PX(xv), PY(yv));
      pen = 1;
    }
    cairo_stroke(cr);
  }
  cairo_restore(cr);
  if (npts == 0) {
    rd_font(cr, f, 0);
    cairo_set_source_rgb(cr, 0.4, 0.4, 0.4);
    rd_text(cr, "no recorded values", ax.x + 0.5 * ax.w, ax.y + 0.5 * ax.h, 0.5, 0.5, 0.0);
  }

  /* Frame, ticks, tick labels, axis labels. */
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 1.0);
  cairo_rectangle(cr, ax.x + 0.5, ax.y + 0.5, ax.w, ax.h);
  cairo_stroke(cr);
  rd_font(cr, 0.85 * f, 0);
  for (size_t i = 0; i < info.nxticks; i++) {
    const double px = floor(PX(info.xticks[i])) + 0.5;
    cairo_move_to(cr, px, ax.y + ax.h);
    cairo_line_to(cr, px, ax.y + ax.h + tick);
    cairo_stroke(cr);
    rd_format_tick(info.xticks[i] / xs.factor, xstep / xs.factor, buf, sizeof buf);
    rd_text(cr, buf, px, ax.y + ax.h + tick + 0.35 * f, 0.5, 0.0, 0.0);
  }
  for (size_t i = 0; i < info.nyticks; i++) {
    const double py = floor(PY(info.yticks[i])) + 0.5;
    cairo_move_to(cr, ax.x, py);
    cairo_line_to(cr, ax.x - tick, py);
    cairo_stroke(cr);
    rd_format_tick(info.yticks[i] / ysc.factor, ystep / ysc.factor, buf, sizeof buf);
    rd_text(cr, buf, ax.x - tick - 0.3 * f, py, 1.0, 0.5, 0.0);
  }
  rd_font(cr, 0.95 * f, 0);
  {
    const char *xn[1] = {o.x};
    axis_label(&cs[0], xn, 1, &xs, buf, sizeof buf);
    rd_fit_text(cr, buf, ax.w, fitted, sizeof fitted);
    rd_text(cr, fitted, ax.x + 0.5 * ax.w, ax.y + ax.h + tick + 1.6 * f, 0.5, 0.0, 0.0);
    axis_label(&cs[0], ys, ny, &ysc, buf, sizeof buf);
    rd_fit_text(cr, buf, ax.h, fitted, sizeof fitted);
    rd_text(cr, fitted, 0.8 * f, ax.y + 0.5 * ax.h, 0.5, 0.0, M_PI / 2);
  }

  /* Legend in the corner that covers the fewest points. */
  {
    rd_font(cr, 0.85 * f, 0);
    double lw = 0.0;
    for (size_t c = 0; c < ncv; c++)
      lw = fmax(lw, rd_text_width(cr, cv[c].label));
    lw = fmin(lw, 0.6 * ax.w);
    const double row = 1.45 * f, sw = 2.2 * f;
    const double bw = 0.6 * f + sw + 0.5 * f + lw + 0.6 * f, bh = 0.5 * f + row * ncv + 0.2 * f;
    const double m = 0.6 * f;
    const double cx[4] = {ax.x + ax.w - m - bw, ax.x + m, ax.x + m, ax.x + ax.w - m - bw};
    const double cy[4] = {ax.y + m, ax.y + m, ax.y + ax.h - m - bh, ax.y + ax.h - m - bh};
    size_t best = 0, best_count = (size_t)-1;
    for (int k = 0; k < 4; k++) {
      size_t count = 0;
      for (size_t c = 0; c < ncv; c++)
        for (size_t j = 0; j < cv[c].len; j++) {
          const double px = PX(cv[c].x[j]), py = PY(cv[c].y[j]);
          count += px >= cx[k] && px <= cx[k] + bw && py >= cy[k] && py <= cy[k] + bh;
        }
      if (count < best_count) {
        best_count = count;
        best = (size_t)k;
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
    for (size_t c = 0; c < ncv; c++) {
      double rgb[3];
      const double yy = ly + 0.5 * f + row * c + 0.5 * row;
      render_category_color(c, rgb);
      cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
      cairo_rectangle(cr, round(lx + 0.6 * f), round(yy - 0.5 * sh), round(sw), sh);
      cairo_fill(cr);
      cairo_set_source_rgb(cr, 0, 0, 0);
      rd_fit_text(cr, cv[c].label, lw, fitted, sizeof fitted);
      rd_text(cr, fitted, lx + 0.6 * f + sw + 0.5 * f, yy, 0.0, 0.5, 0.0);
    }
  }

  /* Title. */
  {
    char xp[128];
    size_t len;
    rd_pretty_name(o.x, xp, sizeof xp);
    len = 0;
    buf[0] = '\0';
    for (size_t k = 0; k < ny && len + 1 < sizeof buf; k++) {
      char yp[128];
      rd_pretty_name(ys[k], yp, sizeof yp);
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
    for (size_t i = 0; i < nr && len + 1 < sizeof buf; i++) {
      const char *why = sphsoil_result_stop_reason(r[i]);
      len += (size_t)snprintf(buf + len, sizeof buf - len, "%s%s", i ? ", " : "",
                              cs[i].name[0] ? cs[i].name : "result");
      if (why && !strcmp(why, "running") && len + 1 < sizeof buf)
        len += (size_t)snprintf(buf + len, sizeof buf - len, " (run in progress)");
      else if (why && why[0] && strcmp(why, "finished") && len + 1 < sizeof buf)
        len += (size_t)snprintf(buf + len, sizeof buf - len, " (run ended: %s)", why);
    }
    rd_font(cr, 0.9 * f, 0);
    rd_fit_text(cr, buf, W - 1.6 * f, fitted, sizeof fitted);
    rd_text(cr, fitted, 0.5 * W, 2.6 * f, 0.5, 0.0, 0.0);
  }
#undef PX
#undef PY

  st = rd_png_out(cr, path, png, png_size, err, n);
  if (st == SPHSOIL_OK && info_out)
    *info_out = info;

done:
  if (cr)
    cairo_destroy(cr);
  if (surf)
    cairo_surface_destroy(surf);
  if (data)
    for (size_t i = 0; i < nr; i++)
      free(data[i]);
  free(data);
  free(cv);
  if (cs)
    for (size_t i = 0; i < nr; i++)
      rd_case_free(&cs[i]);
  free(cs);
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
