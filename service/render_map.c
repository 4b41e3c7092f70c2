/*
 * render_map.c -- a frame of a result as a picture: the particles at their
 * (optionally magnified) positions, each a square of the lattice spacing so
 * that the soil reads as a continuum, coloured by a field (the paper's
 * Fig. 4: shear strain on the deformed specimen, deformation x30; Fig. 9:
 * the collapsed embankment), with a colour bar in the field's units, axes
 * in metres and a title with the case name and the time.
 *
 * Layout: title on top; the axes box keeps the world's proportions (one
 * scale in x and y) and is centred with the colour bar on its right; fixed
 * and prescribed particles are drawn first, in grey, so soil covers them.
 */
#include "render_int.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { OP_MAG = -1, OP_MEAN = -2, OP_CAT = -3 };

static const struct field_def {
  const char *name;    /* as in --field */
  const char *dataset; /* frame dataset it comes from */
  int comps;           /* components of the dataset */
  int op;              /* >= 0: that component; OP_*: derived */
  const char *label;   /* colour bar label */
  const char *units;   /* "-": dimensionless */
} fields[] = {
    {"shear_strain", "shear_strain", 1, 0, "max shear strain", "-"},
    {"plastic_strain", "plastic_strain", 1, 0, "plastic strain \u03ba", "-"},
    {"stress_xx", "stress", 4, 0, "\u03c3xx (tension +)", "Pa"},
    {"stress_yy", "stress", 4, 1, "\u03c3yy (tension +)", "Pa"},
    {"stress_zz", "stress", 4, 2, "\u03c3zz (tension +)", "Pa"},
    {"stress_xy", "stress", 4, 3, "\u03c3xy", "Pa"},
    {"mean_stress", "stress", 4, OP_MEAN, "mean stress (\u03c3xx+\u03c3yy+\u03c3zz)/3", "Pa"},
    {"displacement", "displacement", 2, OP_MAG, "displacement |u|", "m"},
    {"velocity", "velocity", 2, OP_MAG, "velocity |v|", "m/s"},
    {"material", "material", 1, OP_CAT, "material", ""},
    {"density", "density", 1, 0, "density", "kg/m\u00b3"},
};
#define NFIELDS (sizeof fields / sizeof fields[0])

size_t render_field_count(void)
{
  return NFIELDS;
}

const char *render_field_name(size_t i)
{
  return i < NFIELDS ? fields[i].name : NULL;
}

static const struct field_def *field_find(const char *name)
{
  for (size_t i = 0; name && i < NFIELDS; i++)
    if (!strcmp(fields[i].name, name))
      return &fields[i];
  return NULL;
}

int render_field_known(const char *name)
{
  return field_find(name) != NULL;
}

const char *render_field_units(const char *name)
{
  const struct field_def *f = field_find(name);
  return f && strcmp(f->units, "-") ? f->units : "";
}

void render_map_opts_init(render_map_opts *o)
{
  memset(o, 0, sizeof *o);
  o->field = "shear_strain";
  o->frame = -1;
  o->magnify = 1.0;
  o->width = RENDER_DEFAULT_WIDTH;
  o->height = RENDER_DEFAULT_HEIGHT;
  o->kind = RENDER_KIND_ALL;
}

static void field_list(char *buf, size_t n)
{
  size_t len = 0;
  buf[0] = '\0';
  for (size_t i = 0; i < NFIELDS && len + 1 < n; i++)
    len += (size_t)snprintf(buf + len, n - len, "%s%s", i ? ", " : "", fields[i].name);
}

/* What the drawing needs, read from the file. */
typedef struct map_data {
  size_t n;
  double *pos, *disp, *raw, *kind;
  double *value;       /* the field per particle */
  double *q;           /* drawn position (magnified), 2 per particle */
  unsigned char *draw; /* 0 not drawn, 1 grey (fixed / prescribed), 2 coloured */
} map_data;

static void map_data_free(map_data *d)
{
  free(d->pos);
  free(d->disp);
  free(d->raw);
  free(d->kind);
  free(d->value);
  free(d->q);
  free(d->draw);
}

static sphsoil_status read_field(const sphsoil_result *r, size_t frame, const char *name,
                                 double *out, size_t nvalues, char *err, size_t n)
{
  sphsoil_status st = sphsoil_result_read_field(r, frame, name, out, nvalues);
  if (st != SPHSOIL_OK)
    return rd_err(st, err, n, "%s", sphsoil_result_errmsg(r));
  return SPHSOIL_OK;
}

static sphsoil_status map_load(const sphsoil_result *r, size_t frame, const struct field_def *fd,
                               const render_map_opts *o, map_data *d, char *err, size_t n)
{
  const size_t np = sphsoil_result_particle_count(r);
  sphsoil_status st;
  memset(d, 0, sizeof *d);
  d->n = np;
  const size_t m = np ? np : 1;
  d->pos = malloc(2 * m * sizeof *d->pos);
  d->disp = malloc(2 * m * sizeof *d->disp);
  d->raw = malloc((size_t)fd->comps * m * sizeof *d->raw);
  d->kind = malloc(m * sizeof *d->kind);
  d->value = malloc(m * sizeof *d->value);
  d->q = malloc(2 * m * sizeof *d->q);
  d->draw = malloc(m);
  if (!d->pos || !d->disp || !d->raw || !d->kind || !d->value || !d->q || !d->draw)
    return rd_err(SPHSOIL_ERR_NOMEM, err, n, "out of memory for %zu particles", np);
  if ((st = read_field(r, frame, "position", d->pos, 2 * np, err, n)) != SPHSOIL_OK ||
      (st = read_field(r, frame, "displacement", d->disp, 2 * np, err, n)) != SPHSOIL_OK ||
      (st = read_field(r, frame, "kind", d->kind, np, err, n)) != SPHSOIL_OK ||
      (st = read_field(r, frame, fd->dataset, d->raw, (size_t)fd->comps * np, err, n)) !=
          SPHSOIL_OK)
    return st;
  for (size_t i = 0; i < np; i++) {
    const double *v = d->raw + (size_t)fd->comps * i;
    double val;
    if (fd->op == OP_MAG)
      val = hypot(v[0], v[1]);
    else if (fd->op == OP_MEAN)
      val = (v[0] + v[1] + v[2]) / 3.0;
    else if (fd->op == OP_CAT)
      val = v[0];
    else
      val = v[fd->op];
    d->value[i] = val;
    render_magnified_position(d->pos + 2 * i, d->disp + 2 * i, o->magnify, d->q + 2 * i);
    const int soil = d->kind[i] == 0.0;
    const int finite_q = isfinite(d->q[2 * i]) && isfinite(d->q[2 * i + 1]);
    if (!finite_q || (soil && !isfinite(val)) || (!soil && o->kind == RENDER_KIND_SOIL))
      d->draw[i] = 0;
    else
      d->draw[i] = soil ? 2 : 1;
  }
  return SPHSOIL_OK;
}

/* Lattice spacing when the case does not give one: the side of the mean
 * area per particle of the bounding box. */
static double estimate_dx(const map_data *d)
{
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  size_t k = 0;
  for (size_t i = 0; i < d->n; i++) {
    if (!d->draw[i])
      continue;
    x0 = fmin(x0, d->q[2 * i]);
    x1 = fmax(x1, d->q[2 * i]);
    y0 = fmin(y0, d->q[2 * i + 1]);
    y1 = fmax(y1, d->q[2 * i + 1]);
    k++;
  }
  if (k < 2)
    return 1.0;
  const double a = (x1 - x0) * (y1 - y0);
  return a > 0.0 ? sqrt(a / k) : fmax(x1 - x0, y1 - y0) / k;
}

static sphsoil_status map_render(const sphsoil_result *r, const render_map_opts *oin,
                                 const char *path, unsigned char **png, size_t *png_size,
                                 render_map_info *info_out, char *err, size_t n)
{
  render_map_opts o;
  render_map_info info;
  map_data d;
  rd_case cs;
  cairo_surface_t *surf = NULL;
  cairo_t *cr = NULL;
  sphsoil_status st;
  char buf[512], list[512];

  if (err && n)
    err[0] = '\0';
  if (png) {
    *png = NULL;
    if (png_size)
      *png_size = 0;
  }
  if (!r)
    return rd_err(SPHSOIL_ERR_ARG, err, n, "no result to draw");
  if (!path && (!png || !png_size))
    return rd_err(SPHSOIL_ERR_ARG, err, n, "no PNG file or buffer to draw into");
  if (oin)
    o = *oin;
  else
    render_map_opts_init(&o);
  if (!o.field)
    o.field = "shear_strain";
  const struct field_def *fd = field_find(o.field);
  if (!fd) {
    field_list(list, sizeof list);
    return rd_err(SPHSOIL_ERR_NOTFOUND, err, n, "unknown field \"%s\" (fields: %s)", o.field, list);
  }
  if (!isfinite(o.magnify) || o.magnify < 0.0)
    return rd_err(SPHSOIL_ERR_ARG, err, n,
                  "magnification %g is not a number >= 0 (1: true positions)", o.magnify);
  if (o.have_range &&
      !(isfinite(o.range_min) && isfinite(o.range_max) && o.range_min < o.range_max))
    return rd_err(SPHSOIL_ERR_ARG, err, n, "colour range %g:%g: needs finite MIN < MAX",
                  o.range_min, o.range_max);
  if (o.kind != RENDER_KIND_ALL && o.kind != RENDER_KIND_SOIL)
    return rd_err(SPHSOIL_ERR_ARG, err, n, "particle kind filter %d: soil or all", (int)o.kind);
  if ((st = rd_check_size(o.width, o.height, err, n)) != SPHSOIL_OK)
    return st;
  const size_t nframes = sphsoil_result_frame_count(r);
  if (nframes == 0)
    return rd_err(SPHSOIL_ERR_RANGE, err, n, "the result has no frames to draw");
  const long long fi = o.frame < 0 ? (long long)nframes + o.frame : o.frame;
  if (fi < 0 || fi >= (long long)nframes)
    return rd_err(SPHSOIL_ERR_RANGE, err, n,
                  "frame %ld out of range: the result has %zu frames, 0 to %zu (-1 is the "
                  "last)",
                  o.frame, nframes, nframes - 1);

  memset(&info, 0, sizeof info);
  info.frame = (size_t)fi;
  info.nframes = nframes;
  info.categorical = fd->op == OP_CAT;
  if (sphsoil_result_frame_time(r, info.frame, &info.time, &info.step) != SPHSOIL_OK)
    return rd_err(SPHSOIL_ERR_HDF5, err, n, "%s", sphsoil_result_errmsg(r));
  if ((st = rd_case_load(r, &cs, err, n)) != SPHSOIL_OK)
    return st;
  st = map_load(r, info.frame, fd, &o, &d, err, n);
  if (st != SPHSOIL_OK)
    goto done;

  /* Colour range over the coloured particles. */
  double vmin = INFINITY, vmax = -INFINITY;
  size_t ncol = 0, ngrey = 0;
  for (size_t i = 0; i < d.n; i++) {
    if (d.draw[i] == 2) {
      vmin = fmin(vmin, d.value[i]);
      vmax = fmax(vmax, d.value[i]);
      ncol++;
    } else if (d.draw[i] == 1) {
      ngrey++;
    }
    info.skipped += d.draw[i] == 0 && !(o.kind == RENDER_KIND_SOIL && d.kind[i] != 0.0);
  }
  info.drawn = ncol + ngrey;
  if (o.have_range) {
    vmin = o.range_min;
    vmax = o.range_max;
  } else if (ncol == 0) {
    vmin = 0.0;
    vmax = 1.0;
  } else if (!(vmax > vmin)) {
    const double v = vmin;
    vmin = v == 0.0 ? 0.0 : v - 0.05 * fabs(v);
    vmax = v == 0.0 ? 1.0 : v + 0.05 * fabs(v);
  }
  info.vmin = vmin;
  info.vmax = vmax;
  if (info.drawn == 0) {
    st = rd_err(SPHSOIL_ERR_RANGE, err, n,
                "frame %zu has no particles to draw (%zu in the file, %zu with non-finite "
                "positions or values)",
                info.frame, d.n, info.skipped);
    goto done;
  }

  /* Material ids present among the coloured particles (legend order). */
  size_t nmat = 0;
  int mats[64];
  if (info.categorical) {
    for (size_t i = 0; i < d.n; i++) {
      if (d.draw[i] != 2)
        continue;
      const int id = (int)d.value[i];
      size_t j = 0;
      while (j < nmat && mats[j] != id)
        j++;
      if (j == nmat && nmat < sizeof mats / sizeof mats[0])
        mats[nmat++] = id;
    }
    for (size_t a = 1; a < nmat; a++) /* insertion sort, few entries */
      for (size_t b = a; b > 0 && mats[b - 1] > mats[b]; b--) {
        const int t = mats[b];
        mats[b] = mats[b - 1];
        mats[b - 1] = t;
      }
  }

  /* World box of the drawn squares, padded. */
  const double dx = cs.dx > 0.0 ? cs.dx : estimate_dx(&d);
  double wx0 = INFINITY, wx1 = -INFINITY, wy0 = INFINITY, wy1 = -INFINITY;
  for (size_t i = 0; i < d.n; i++) {
    if (!d.draw[i])
      continue;
    wx0 = fmin(wx0, d.q[2 * i]);
    wx1 = fmax(wx1, d.q[2 * i]);
    wy0 = fmin(wy0, d.q[2 * i + 1]);
    wy1 = fmax(wy1, d.q[2 * i + 1]);
  }
  {
    const double pad = 0.5 * dx + 0.03 * fmax(wx1 - wx0, wy1 - wy0);
    wx0 -= pad;
    wx1 += pad;
    wy0 -= pad;
    wy1 += pad;
  }

  if ((st = rd_surface_new(o.width, o.height, &surf, &cr, err, n)) != SPHSOIL_OK)
    goto done;
  const double W = o.width, H = o.height, f = rd_base_font(o.width, o.height);
  const double tick = 0.4 * f;

  /* Colour bar scale and ticks (known before the layout: the range is). */
  rd_scale vs;
  rd_choose_scale(fd->units, fmax(fabs(vmin), fabs(vmax)), &vs);
  double vstep = 0.0;
  info.nticks =
      info.categorical ? 0 : render_nice_ticks(vmin, vmax, 6, info.ticks, RENDER_MAX_TICKS, &vstep);
  rd_font(cr, 0.85 * f, 0);
  double right_w;
  if (info.categorical) {
    right_w = 0.0;
    for (size_t j = 0; j < nmat; j++) {
      const char *mn = rd_case_material(&cs, (size_t)mats[j]);
      if (mn)
        snprintf(buf, sizeof buf, "%s", mn);
      else
        snprintf(buf, sizeof buf, "material %d", mats[j]);
      right_w = fmax(right_w, 1.6 * f + rd_text_width(cr, buf));
    }
  } else {
    right_w = 1.2 * f + tick + 0.3 * f +
              rd_ticks_width(cr, info.ticks, info.nticks, vstep, vs.factor) + 0.6 * f + f;
  }
  if (ngrey)
    right_w = fmax(right_w, 1.6 * f + rd_text_width(cr, "fixed / prescribed"));
  const double R = 1.2 * f + right_w + 0.8 * f;
  const double T = 4.4 * f, B = 3.4 * f;

  /* Axis ticks: the y labels' width sets the left margin. */
  double xt[RENDER_MAX_TICKS], yt[RENDER_MAX_TICKS], xstep, ystep;
  size_t nyt = render_nice_ticks(wy0, wy1, 6, yt, RENDER_MAX_TICKS, &ystep);
  rd_font(cr, 0.85 * f, 0);
  const double L = 0.8 * f + f + 0.6 * f + rd_ticks_width(cr, yt, nyt, ystep, 1.0) + 0.3 * f + tick;
  const double aw = W - L - R, ah = H - T - B;
  if (aw < 20.0 || ah < 20.0) {
    st = rd_err(SPHSOIL_ERR_ARG, err, n, "picture size %d x %d leaves no room for the axes",
                o.width, o.height);
    goto done;
  }
  const double scale = fmin(aw / (wx1 - wx0), ah / (wy1 - wy0));
  const double axw = scale * (wx1 - wx0), axh = scale * (wy1 - wy0);
  info.axes.x = L + 0.5 * (aw - axw);
  info.axes.y = T + 0.5 * (ah - axh);
  info.axes.w = axw;
  info.axes.h = axh;
  info.xf.scale = scale;
  info.xf.x0 = wx0;
  info.xf.y0 = wy0;
  info.xf.px0 = info.axes.x;
  info.xf.py0 = info.axes.y + axh;
  info.particle_px = dx * scale;
  size_t nxt = render_nice_ticks(wx0, wx1,
                                 axw > 24 * f   ? 8
                                 : axw > 12 * f ? 5
                                                : 3,
                                 xt, RENDER_MAX_TICKS, &xstep);
  nyt = render_nice_ticks(wy0, wy1,
                          axh > 24 * f   ? 8
                          : axh > 12 * f ? 5
                                         : 3,
                          yt, RENDER_MAX_TICKS, &ystep);

  /* Particles: grey ones first, clipped to the axes. */
  cairo_save(cr);
  cairo_rectangle(cr, info.axes.x, info.axes.y, axw, axh);
  cairo_clip(cr);
  {
    /* Squares of at least 1.5 pixels are drawn without antialiasing, so
     * every pixel has exactly one particle's colour, and a pixel wider than
     * the spacing: a lattice then tiles without seams even where particles
     * have moved apart by less than a pixel (a gap that cannot be drawn
     * anyway), while real cracks still show.  Smaller squares are
     * antialiased, at least a pixel wide, so that none vanishes. */
    const double side = info.particle_px >= 1.5 ? info.particle_px + 1.0 : 1.0;
    if (info.particle_px >= 1.5)
      cairo_set_antialias(cr, CAIRO_ANTIALIAS_NONE);
    for (int pass = 1; pass <= 2; pass++) {
      for (size_t i = 0; i < d.n; i++) {
        if (d.draw[i] != pass)
          continue;
        double px, py, rgb[3];
        render_world_to_pixel(&info.xf, d.q[2 * i], d.q[2 * i + 1], &px, &py);
        if (pass == 1) {
          rgb[0] = rgb[1] = rgb[2] = 0.62;
        } else if (info.categorical) {
          size_t j = 0;
          while (j < nmat && mats[j] != (int)d.value[i])
            j++;
          render_category_color(j, rgb);
        } else {
          render_colormap((d.value[i] - vmin) / (vmax - vmin), rgb);
        }
        cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
        cairo_rectangle(cr, px - 0.5 * side, py - 0.5 * side, side, side);
        cairo_fill(cr);
      }
    }
  }
  cairo_restore(cr);

  /* Axes frame, ticks, labels. */
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 1.0);
  cairo_rectangle(cr, floor(info.axes.x) + 0.5, floor(info.axes.y) + 0.5, round(axw), round(axh));
  cairo_stroke(cr);
  rd_font(cr, 0.85 * f, 0);
  for (size_t i = 0; i < nxt; i++) {
    double px, py;
    render_world_to_pixel(&info.xf, xt[i], wy0, &px, &py);
    px = floor(px) + 0.5;
    cairo_move_to(cr, px, info.axes.y + axh);
    cairo_line_to(cr, px, info.axes.y + axh + tick);
    cairo_stroke(cr);
    rd_format_tick(xt[i], xstep, buf, sizeof buf);
    rd_text(cr, buf, px, info.axes.y + axh + tick + 0.35 * f, 0.5, 0.0, 0.0);
  }
  for (size_t i = 0; i < nyt; i++) {
    double px, py;
    render_world_to_pixel(&info.xf, wx0, yt[i], &px, &py);
    py = floor(py) + 0.5;
    cairo_move_to(cr, info.axes.x, py);
    cairo_line_to(cr, info.axes.x - tick, py);
    cairo_stroke(cr);
    rd_format_tick(yt[i], ystep, buf, sizeof buf);
    rd_text(cr, buf, info.axes.x - tick - 0.3 * f, py, 1.0, 0.5, 0.0);
  }
  rd_font(cr, 0.95 * f, 0);
  rd_text(cr, "x (m)", info.axes.x + 0.5 * axw, info.axes.y + axh + tick + 1.55 * f, 0.5, 0.0, 0.0);
  rd_text(cr, "y (m)", info.axes.x - L + 0.8 * f, info.axes.y + 0.5 * axh, 0.5, 0.0, M_PI / 2);

  /* Colour bar (or the material legend) right of the axes. */
  const double bx = round(info.axes.x + axw + 1.2 * f), bw = round(1.2 * f);
  double bh = round(fmax(axh, fmin(ah, 12.0 * f)));
  double by = round(info.axes.y + 0.5 * axh - 0.5 * bh);
  if (by < T)
    by = round(T);
  if (ngrey && by + bh + 2.2 * f > H - 0.4 * f)
    bh = fmax(4.0 * f, round(H - 0.4 * f - 2.2 * f - by));
  double legend_y = by + bh + 1.2 * f;
  if (info.categorical) {
    rd_font(cr, 0.85 * f, 0);
    double y = info.axes.y;
    for (size_t j = 0; j < nmat; j++) {
      double rgb[3];
      const char *mn = rd_case_material(&cs, (size_t)mats[j]);
      if (mn)
        snprintf(buf, sizeof buf, "%s", mn);
      else
        snprintf(buf, sizeof buf, "material %d", mats[j]);
      render_category_color(j, rgb);
      cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
      cairo_rectangle(cr, bx, y, f, f);
      cairo_fill(cr);
      cairo_set_source_rgb(cr, 0, 0, 0);
      rd_text(cr, buf, bx + 1.6 * f, y + 0.5 * f, 0.0, 0.5, 0.0);
      y += 1.6 * f;
    }
    legend_y = y + 0.4 * f;
    info.colorbar.x = bx;
    info.colorbar.y = info.axes.y;
    info.colorbar.w = f;
    info.colorbar.h = y - info.axes.y;
  } else {
    info.colorbar.x = bx;
    info.colorbar.y = by;
    info.colorbar.w = bw;
    info.colorbar.h = bh;
    for (int j = 0; j < (int)bh; j++) {
      double rgb[3];
      render_colormap(((double)((int)bh - 1 - j) + 0.5) / bh, rgb);
      cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
      cairo_rectangle(cr, bx, by + j, bw, 1.0);
      cairo_fill(cr);
    }
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_rectangle(cr, bx - 0.5, by - 0.5, bw + 1.0, bh + 1.0);
    cairo_stroke(cr);
    rd_font(cr, 0.85 * f, 0);
    double lw = 0.0;
    for (size_t i = 0; i < info.nticks; i++) {
      const double y = floor(by + bh - (info.ticks[i] - vmin) / (vmax - vmin) * bh) + 0.5;
      cairo_move_to(cr, bx + bw, y);
      cairo_line_to(cr, bx + bw + 0.6 * tick, y);
      cairo_stroke(cr);
      rd_format_tick(info.ticks[i] / vs.factor, vstep / vs.factor, buf, sizeof buf);
      rd_text(cr, buf, bx + bw + tick + 0.3 * f, y, 0.0, 0.5, 0.0);
      lw = fmax(lw, rd_text_width(cr, buf));
    }
    if (vs.label[0])
      snprintf(list, sizeof list, "%s (%s)", fd->label, vs.label);
    else
      snprintf(list, sizeof list, "%s", fd->label);
    rd_font(cr, 0.95 * f, 0);
    char fitted[512];
    rd_fit_text(cr, list, H - 2.0 * f, fitted, sizeof fitted);
    rd_text(cr, fitted, bx + bw + tick + 0.3 * f + lw + 0.6 * f, by + 0.5 * bh, 0.5, 0.0, M_PI / 2);
  }
  if (ngrey) {
    rd_font(cr, 0.85 * f, 0);
    cairo_set_source_rgb(cr, 0.62, 0.62, 0.62);
    cairo_rectangle(cr, bx, legend_y, f, f);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    rd_text(cr, "fixed / prescribed", bx + 1.6 * f, legend_y + 0.5 * f, 0.0, 0.5, 0.0);
  }

  /* Title: case and field; time, frame and how it is drawn. */
  {
    char fitted[512], line[512];
    rd_font(cr, 1.15 * f, 1);
    snprintf(line, sizeof line, "%s \u2014 %s", cs.name[0] ? cs.name : "result", fd->label);
    rd_fit_text(cr, line, W - 1.6 * f, fitted, sizeof fitted);
    rd_text(cr, fitted, 0.5 * W, 0.9 * f, 0.5, 0.0, 0.0);
    size_t len = (size_t)snprintf(line, sizeof line, "t = %.4g s, frame %zu of 0\u2013%zu",
                                  info.time, info.frame, nframes - 1);
    if (o.magnify != 1.0 && len < sizeof line)
      len += (size_t)snprintf(line + len, sizeof line - len, ", displacements \u00d7%g", o.magnify);
    if (o.kind == RENDER_KIND_SOIL && len < sizeof line)
      len += (size_t)snprintf(line + len, sizeof line - len, ", soil particles only");
    if (info.skipped && len < sizeof line)
      len += (size_t)snprintf(line + len, sizeof line - len, ", %zu not finite (not drawn)",
                              info.skipped);
    const char *why = sphsoil_result_stop_reason(r);
    if (why && !strcmp(why, "running") && len < sizeof line)
      snprintf(line + len, sizeof line - len, ", run in progress");
    else if (why && why[0] && strcmp(why, "finished") && len < sizeof line)
      snprintf(line + len, sizeof line - len, ", run ended: %s", why);
    rd_font(cr, 0.9 * f, 0);
    rd_fit_text(cr, line, W - 1.6 * f, fitted, sizeof fitted);
    rd_text(cr, fitted, 0.5 * W, 2.6 * f, 0.5, 0.0, 0.0);
  }

  st = rd_png_out(cr, path, png, png_size, err, n);
  if (st == SPHSOIL_OK && info_out)
    *info_out = info;

done:
  if (cr)
    cairo_destroy(cr);
  if (surf)
    cairo_surface_destroy(surf);
  map_data_free(&d);
  rd_case_free(&cs);
  return st;
}

sphsoil_status render_map_to_file(const sphsoil_result *r, const render_map_opts *o,
                                  const char *png_path, render_map_info *info, char *err,
                                  size_t err_size)
{
  if (!png_path || !png_path[0])
    return rd_err(SPHSOIL_ERR_ARG, err, err_size, "no PNG file name");
  return map_render(r, o, png_path, NULL, NULL, info, err, err_size);
}

sphsoil_status render_map_to_buffer(const sphsoil_result *r, const render_map_opts *o,
                                    unsigned char **png, size_t *png_size, render_map_info *info,
                                    char *err, size_t err_size)
{
  return map_render(r, o, NULL, png, png_size, info, err, err_size);
}
