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

enum { OP_MAG = -1, OP_MEAN = -2, OP_CAT = -3, OP_NONE = -4 };

/* The map views with a name or a label of their own (the paper's symbols),
 * in the order they are listed.  Every other field that a frame stores
 * (sphsoil_field_stored) is a view too, after these: its value when it has
 * one component, its magnitude when two, labelled by its name.  A field
 * with more components shows only through views listed here. */
static const struct view_def {
  const char *name;  /* as in --field */
  const char *field; /* frame field it comes from */
  int op;            /* >= 0: that component; OP_*: derived; OP_NONE: not a view */
  const char *label; /* colour bar label */
} named_views[] = {
    {"shear_strain", "shear_strain", 0, "max shear strain"},
    {"plastic_strain", "plastic_strain", 0, "plastic strain \u03ba"},
    {"stress_xx", "stress", 0, "\u03c3xx (tension +)"},
    {"stress_yy", "stress", 1, "\u03c3yy (tension +)"},
    {"stress_zz", "stress", 2, "\u03c3zz (tension +)"},
    {"stress_xy", "stress", 3, "\u03c3xy"},
    {"mean_stress", "stress", OP_MEAN, "mean stress (\u03c3xx+\u03c3yy+\u03c3zz)/3"},
    {"displacement", "displacement", OP_MAG, "displacement |u|"},
    {"velocity", "velocity", OP_MAG, "velocity |v|"},
    {"material", "material", OP_CAT, "material"},
    {"density", "density", 0, "density"},
    {"position", "position", OP_NONE, NULL}, /* where the particles are drawn */
    {"kind", "kind", OP_NONE, NULL},         /* grey for fixed and prescribed */
};
#define NNAMED (sizeof named_views / sizeof named_views[0])

/* A view resolved against the field table. */
typedef struct field_view {
  const char *name, *field;
  int comps, op;
  char label[128];
  char units[32]; /* as the colour bar shows them ("-": a pure number) */
} field_view;

static int view_complete(field_view *v, const char *label)
{
  v->comps = sphsoil_field_components(v->field);
  if (v->comps < 1 || !sphsoil_field_stored(v->field))
    return 0;
  if (label) {
    snprintf(v->label, sizeof v->label, "%s", label);
  } else {
    char pretty[96];
    rd_pretty_name(v->field, pretty, sizeof pretty);
    snprintf(v->label, sizeof v->label, "%s%s", pretty, v->comps == 2 ? " magnitude" : "");
  }
  render_units_label(sphsoil_field_units(v->field), v->units, sizeof v->units);
  if (!v->units[0] && v->op != OP_CAT)
    snprintf(v->units, sizeof v->units, "-");
  return 1;
}

/* 1 when a named view takes its values from field. */
static int field_named(const char *field)
{
  for (size_t k = 0; k < NNAMED; k++)
    if (!strcmp(named_views[k].field, field))
      return 1;
  return 0;
}

/* View i of the list (named ones first, then the other stored fields of
 * one or two components).  0 past the end. */
static int view_at(size_t i, field_view *v)
{
  memset(v, 0, sizeof *v);
  for (size_t k = 0; k < NNAMED; k++) {
    const struct view_def *d = &named_views[k];
    if (d->op == OP_NONE)
      continue;
    if (i-- == 0) {
      v->name = d->name;
      v->field = d->field;
      v->op = d->op;
      return view_complete(v, d->label);
    }
  }
  const char *f;
  for (size_t k = 0; (f = sphsoil_field_name(k)) != NULL; k++) {
    const int comps = sphsoil_field_components(f);
    if (!sphsoil_field_stored(f) || field_named(f) || comps > 2)
      continue;
    if (i-- == 0) {
      v->name = v->field = f;
      v->op = comps == 2 ? OP_MAG : 0;
      return view_complete(v, NULL);
    }
  }
  return 0;
}

size_t render_field_count(void)
{
  field_view v;
  size_t n = 0;
  while (view_at(n, &v))
    n++;
  return n;
}

const char *render_field_name(size_t i)
{
  field_view v;
  return view_at(i, &v) ? v.name : NULL;
}

static int view_find(const char *name, field_view *v)
{
  for (size_t i = 0; name && view_at(i, v); i++)
    if (!strcmp(v->name, name))
      return 1;
  return 0;
}

int render_field_known(const char *name)
{
  field_view v;
  return view_find(name, &v);
}

int render_field_label(const char *name, char *buf, size_t n)
{
  field_view v;
  if (!view_find(name, &v)) {
    if (buf && n)
      buf[0] = '\0';
    return -1;
  }
  if (buf && n)
    snprintf(buf, n, "%s", v.label);
  return 0;
}

const char *render_field_units(const char *name)
{
  field_view v;
  return view_find(name, &v) ? sphsoil_field_units(v.field) : "";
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
  const char *nm;
  buf[0] = '\0';
  for (size_t i = 0; (nm = render_field_name(i)) != NULL && len + 1 < n; i++)
    len += (size_t)snprintf(buf + len, n - len, "%s%s", i ? ", " : "", nm);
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

static sphsoil_status map_load(const sphsoil_result *r, size_t frame, const field_view *fd,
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
      (st = read_field(r, frame, fd->field, d->raw, (size_t)fd->comps * np, err, n)) != SPHSOIL_OK)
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

/* Everything one picture needs, shared by its phases. */
typedef struct map_ctx {
  render_map_opts o;
  field_view fv;
  render_map_info info;
  map_data d;
  rd_case cs;
  size_t ngrey;              /* grey (fixed, prescribed) particles drawn */
  size_t nmat;               /* materials among the coloured particles (categorical) */
  int mats[64];              /* their ids, in legend order */
  double dx;                 /* particle side, m */
  double wx0, wx1, wy0, wy1; /* world box of the drawn squares, padded */
  /* layout, pixels */
  double W, H, f, tick; /* picture, base font size, tick length */
  double T, B, R, L;    /* margins */
  double ah;            /* height available to the axes */
  rd_scale vs;          /* colour bar scale */
  double vstep;
  double xt[RENDER_MAX_TICKS], yt[RENDER_MAX_TICKS], xstep, ystep;
  size_t nxt, nyt;
} map_ctx;

/* The options, checked, and the view of the field.  On failure nothing
 * needs freeing. */
static sphsoil_status map_options(const render_map_opts *oin, map_ctx *m, char *err, size_t n)
{
  render_map_opts *o = &m->o;
  if (oin)
    *o = *oin;
  else
    render_map_opts_init(o);
  if (!o->field)
    o->field = "shear_strain";
  if (!view_find(o->field, &m->fv)) {
    char list[512];
    field_list(list, sizeof list);
    return rd_err(SPHSOIL_ERR_NOTFOUND, err, n, "unknown field \"%s\" (fields: %s)", o->field,
                  list);
  }
  if (!isfinite(o->magnify) || o->magnify < 0.0)
    return rd_err(SPHSOIL_ERR_ARG, err, n,
                  "magnification %g is not a number >= 0 (1: true positions)", o->magnify);
  if (o->have_range &&
      !(isfinite(o->range_min) && isfinite(o->range_max) && o->range_min < o->range_max))
    return rd_err(SPHSOIL_ERR_ARG, err, n, "colour range %g:%g: needs finite MIN < MAX",
                  o->range_min, o->range_max);
  if (o->kind != RENDER_KIND_ALL && o->kind != RENDER_KIND_SOIL)
    return rd_err(SPHSOIL_ERR_ARG, err, n, "particle kind filter %d: soil or all", (int)o->kind);
  return rd_check_size(o->width, o->height, err, n);
}

/* Which frame (negative counts from the end), and its time. */
static sphsoil_status map_frame(const sphsoil_result *r, map_ctx *m, char *err, size_t n)
{
  const size_t nframes = sphsoil_result_frame_count(r);
  if (nframes == 0)
    return rd_err(SPHSOIL_ERR_RANGE, err, n, "the result has no frames to draw");
  const long long fi = m->o.frame < 0 ? (long long)nframes + m->o.frame : m->o.frame;
  if (fi < 0 || fi >= (long long)nframes)
    return rd_err(SPHSOIL_ERR_RANGE, err, n,
                  "frame %ld out of range: the result has %zu frames, 0 to %zu (-1 is the "
                  "last)",
                  m->o.frame, nframes, nframes - 1);
  m->info.frame = (size_t)fi;
  m->info.nframes = nframes;
  m->info.categorical = m->fv.op == OP_CAT;
  if (sphsoil_result_frame_time(r, m->info.frame, &m->info.time, &m->info.step) != SPHSOIL_OK)
    return rd_err(SPHSOIL_ERR_HDF5, err, n, "%s", sphsoil_result_errmsg(r));
  return SPHSOIL_OK;
}

/* Colour range over the coloured particles (or the one asked for), and
 * how many particles are drawn. */
static sphsoil_status map_colour_range(map_ctx *m, char *err, size_t n)
{
  const map_data *d = &m->d;
  render_map_info *info = &m->info;
  double vmin = INFINITY, vmax = -INFINITY;
  size_t ncol = 0;
  for (size_t i = 0; i < d->n; i++) {
    if (d->draw[i] == 2) {
      vmin = fmin(vmin, d->value[i]);
      vmax = fmax(vmax, d->value[i]);
      ncol++;
    } else if (d->draw[i] == 1) {
      m->ngrey++;
    }
    info->skipped += d->draw[i] == 0 && !(m->o.kind == RENDER_KIND_SOIL && d->kind[i] != 0.0);
  }
  info->drawn = ncol + m->ngrey;
  if (m->o.have_range) {
    vmin = m->o.range_min;
    vmax = m->o.range_max;
  } else if (ncol == 0) {
    vmin = 0.0;
    vmax = 1.0;
  } else if (!(vmax > vmin)) {
    const double v = vmin;
    vmin = v == 0.0 ? 0.0 : v - 0.05 * fabs(v);
    vmax = v == 0.0 ? 1.0 : v + 0.05 * fabs(v);
  }
  info->vmin = vmin;
  info->vmax = vmax;
  if (info->drawn == 0)
    return rd_err(SPHSOIL_ERR_RANGE, err, n,
                  "frame %zu has no particles to draw (%zu in the file, %zu with non-finite "
                  "positions or values)",
                  info->frame, d->n, info->skipped);
  return SPHSOIL_OK;
}

/* Material ids present among the coloured particles, sorted (the legend). */
static void map_materials(map_ctx *m)
{
  const map_data *d = &m->d;
  m->nmat = 0;
  if (!m->info.categorical)
    return;
  for (size_t i = 0; i < d->n; i++) {
    if (d->draw[i] != 2)
      continue;
    const int id = (int)d->value[i];
    size_t j = 0;
    while (j < m->nmat && m->mats[j] != id)
      j++;
    if (j == m->nmat && m->nmat < sizeof m->mats / sizeof m->mats[0])
      m->mats[m->nmat++] = id;
  }
  for (size_t a = 1; a < m->nmat; a++) /* insertion sort, few entries */
    for (size_t b = a; b > 0 && m->mats[b - 1] > m->mats[b]; b--) {
      const int t = m->mats[b];
      m->mats[b] = m->mats[b - 1];
      m->mats[b - 1] = t;
    }
}

/* World box of the drawn squares, padded. */
static void map_world_box(map_ctx *m)
{
  const map_data *d = &m->d;
  m->dx = m->cs.dx > 0.0 ? m->cs.dx : estimate_dx(d);
  m->wx0 = m->wy0 = INFINITY;
  m->wx1 = m->wy1 = -INFINITY;
  for (size_t i = 0; i < d->n; i++) {
    if (!d->draw[i])
      continue;
    m->wx0 = fmin(m->wx0, d->q[2 * i]);
    m->wx1 = fmax(m->wx1, d->q[2 * i]);
    m->wy0 = fmin(m->wy0, d->q[2 * i + 1]);
    m->wy1 = fmax(m->wy1, d->q[2 * i + 1]);
  }
  const double pad = 0.5 * m->dx + 0.03 * fmax(m->wx1 - m->wx0, m->wy1 - m->wy0);
  m->wx0 -= pad;
  m->wx1 += pad;
  m->wy0 -= pad;
  m->wy1 += pad;
}

/* Legend text of material j. */
static void material_label(const map_ctx *m, size_t j, char *buf, size_t n)
{
  const char *mn = rd_case_material(&m->cs, (size_t)m->mats[j]);
  if (mn)
    snprintf(buf, n, "%s", mn);
  else
    snprintf(buf, n, "material %d", m->mats[j]);
}

/* Width of what goes right of the axes: the colour bar with its ticks and
 * label, or the material legend; the grey legend. */
static double right_width(cairo_t *cr, map_ctx *m)
{
  const double f = m->f;
  double right_w;
  char buf[512];
  rd_font(cr, 0.85 * f, 0);
  if (m->info.categorical) {
    right_w = 0.0;
    for (size_t j = 0; j < m->nmat; j++) {
      material_label(m, j, buf, sizeof buf);
      right_w = fmax(right_w, 1.6 * f + rd_text_width(cr, buf));
    }
  } else {
    right_w = 1.2 * f + m->tick + 0.3 * f +
              rd_ticks_width(cr, m->info.ticks, m->info.nticks, m->vstep, m->vs.factor) + 0.6 * f +
              f;
  }
  if (m->ngrey)
    right_w = fmax(right_w, 1.6 * f + rd_text_width(cr, "fixed / prescribed"));
  return right_w;
}

/* Margins, the axes box (the world's proportions, centred), the transform
 * and the ticks. */
static sphsoil_status map_layout(cairo_t *cr, map_ctx *m, char *err, size_t n)
{
  render_map_info *info = &m->info;
  const double f = m->f;
  /* Colour bar scale and ticks (known before the layout: the range is). */
  rd_choose_scale(m->fv.units, fmax(fabs(info->vmin), fabs(info->vmax)), &m->vs);
  m->vstep = 0.0;
  info->nticks = info->categorical ? 0
                                   : render_nice_ticks(info->vmin, info->vmax, 6, info->ticks,
                                                       RENDER_MAX_TICKS, &m->vstep);
  m->R = 1.2 * f + right_width(cr, m) + 0.8 * f;
  m->T = 4.4 * f;
  m->B = 3.4 * f;

  /* Axis ticks: the y labels' width sets the left margin. */
  m->nyt = render_nice_ticks(m->wy0, m->wy1, 6, m->yt, RENDER_MAX_TICKS, &m->ystep);
  rd_font(cr, 0.85 * f, 0);
  m->L =
      0.8 * f + f + 0.6 * f + rd_ticks_width(cr, m->yt, m->nyt, m->ystep, 1.0) + 0.3 * f + m->tick;
  const double aw = m->W - m->L - m->R;
  m->ah = m->H - m->T - m->B;
  if (aw < 20.0 || m->ah < 20.0)
    return rd_err(SPHSOIL_ERR_ARG, err, n, "picture size %d x %d leaves no room for the axes",
                  m->o.width, m->o.height);
  const double scale = fmin(aw / (m->wx1 - m->wx0), m->ah / (m->wy1 - m->wy0));
  const double axw = scale * (m->wx1 - m->wx0), axh = scale * (m->wy1 - m->wy0);
  info->axes.x = m->L + 0.5 * (aw - axw);
  info->axes.y = m->T + 0.5 * (m->ah - axh);
  info->axes.w = axw;
  info->axes.h = axh;
  info->xf.scale = scale;
  info->xf.x0 = m->wx0;
  info->xf.y0 = m->wy0;
  info->xf.px0 = info->axes.x;
  info->xf.py0 = info->axes.y + axh;
  info->particle_px = m->dx * scale;
  m->nxt = render_nice_ticks(m->wx0, m->wx1,
                             axw > 24 * f   ? 8
                             : axw > 12 * f ? 5
                                            : 3,
                             m->xt, RENDER_MAX_TICKS, &m->xstep);
  m->nyt = render_nice_ticks(m->wy0, m->wy1,
                             axh > 24 * f   ? 8
                             : axh > 12 * f ? 5
                                            : 3,
                             m->yt, RENDER_MAX_TICKS, &m->ystep);
  return SPHSOIL_OK;
}

/* Particles: grey ones first, clipped to the axes. */
static void draw_particles(cairo_t *cr, const map_ctx *m)
{
  const render_map_info *info = &m->info;
  const map_data *d = &m->d;
  cairo_save(cr);
  cairo_rectangle(cr, info->axes.x, info->axes.y, info->axes.w, info->axes.h);
  cairo_clip(cr);
  /* Squares of at least 1.5 pixels are drawn without antialiasing, so
   * every pixel has exactly one particle's colour, and a pixel wider than
   * the spacing: a lattice then tiles without seams even where particles
   * have moved apart by less than a pixel (a gap that cannot be drawn
   * anyway), while real cracks still show.  Smaller squares are
   * antialiased, at least a pixel wide, so that none vanishes. */
  const double side = info->particle_px >= 1.5 ? info->particle_px + 1.0 : 1.0;
  if (info->particle_px >= 1.5)
    cairo_set_antialias(cr, CAIRO_ANTIALIAS_NONE);
  for (int pass = 1; pass <= 2; pass++) {
    for (size_t i = 0; i < d->n; i++) {
      if (d->draw[i] != pass)
        continue;
      double px, py, rgb[3];
      render_world_to_pixel(&info->xf, d->q[2 * i], d->q[2 * i + 1], &px, &py);
      if (pass == 1) {
        rgb[0] = rgb[1] = rgb[2] = 0.62;
      } else if (info->categorical) {
        size_t j = 0;
        while (j < m->nmat && m->mats[j] != (int)d->value[i])
          j++;
        render_category_color(j, rgb);
      } else {
        render_colormap((d->value[i] - info->vmin) / (info->vmax - info->vmin), rgb);
      }
      cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
      cairo_rectangle(cr, px - 0.5 * side, py - 0.5 * side, side, side);
      cairo_fill(cr);
    }
  }
  cairo_restore(cr);
}

/* Axes frame, ticks, labels. */
static void draw_axes(cairo_t *cr, const map_ctx *m)
{
  const render_map_info *info = &m->info;
  const double f = m->f, tick = m->tick, axw = info->axes.w, axh = info->axes.h;
  char buf[64];
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 1.0);
  cairo_rectangle(cr, floor(info->axes.x) + 0.5, floor(info->axes.y) + 0.5, round(axw), round(axh));
  cairo_stroke(cr);
  rd_font(cr, 0.85 * f, 0);
  for (size_t i = 0; i < m->nxt; i++) {
    double px, py;
    render_world_to_pixel(&info->xf, m->xt[i], m->wy0, &px, &py);
    px = floor(px) + 0.5;
    cairo_move_to(cr, px, info->axes.y + axh);
    cairo_line_to(cr, px, info->axes.y + axh + tick);
    cairo_stroke(cr);
    rd_format_tick(m->xt[i], m->xstep, buf, sizeof buf);
    rd_text(cr, buf, px, info->axes.y + axh + tick + 0.35 * f, 0.5, 0.0, 0.0);
  }
  for (size_t i = 0; i < m->nyt; i++) {
    double px, py;
    render_world_to_pixel(&info->xf, m->wx0, m->yt[i], &px, &py);
    py = floor(py) + 0.5;
    cairo_move_to(cr, info->axes.x, py);
    cairo_line_to(cr, info->axes.x - tick, py);
    cairo_stroke(cr);
    rd_format_tick(m->yt[i], m->ystep, buf, sizeof buf);
    rd_text(cr, buf, info->axes.x - tick - 0.3 * f, py, 1.0, 0.5, 0.0);
  }
  rd_font(cr, 0.95 * f, 0);
  rd_text(cr, "x (m)", info->axes.x + 0.5 * axw, info->axes.y + axh + tick + 1.55 * f, 0.5, 0.0,
          0.0);
  rd_text(cr, "y (m)", info->axes.x - m->L + 0.8 * f, info->axes.y + 0.5 * axh, 0.5, 0.0, M_PI / 2);
}

/* The material legend at (bx, axes top); returns where the grey legend
 * goes. */
static double draw_material_legend(cairo_t *cr, map_ctx *m, double bx)
{
  render_map_info *info = &m->info;
  const double f = m->f;
  char buf[512];
  rd_font(cr, 0.85 * f, 0);
  double y = info->axes.y;
  for (size_t j = 0; j < m->nmat; j++) {
    double rgb[3];
    material_label(m, j, buf, sizeof buf);
    render_category_color(j, rgb);
    cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
    cairo_rectangle(cr, bx, y, f, f);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    rd_text(cr, buf, bx + 1.6 * f, y + 0.5 * f, 0.0, 0.5, 0.0);
    y += 1.6 * f;
  }
  info->colorbar.x = bx;
  info->colorbar.y = info->axes.y;
  info->colorbar.w = f;
  info->colorbar.h = y - info->axes.y;
  return y + 0.4 * f;
}

/* The colour ramp of bw x bh at (bx, by), its ticks and its label. */
static void draw_colour_bar(cairo_t *cr, map_ctx *m, double bx, double by, double bw, double bh)
{
  render_map_info *info = &m->info;
  const double f = m->f, tick = m->tick, vmin = info->vmin, vmax = info->vmax;
  char buf[64], label[512], fitted[512];
  info->colorbar.x = bx;
  info->colorbar.y = by;
  info->colorbar.w = bw;
  info->colorbar.h = bh;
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
  for (size_t i = 0; i < info->nticks; i++) {
    const double y = floor(by + bh - (info->ticks[i] - vmin) / (vmax - vmin) * bh) + 0.5;
    cairo_move_to(cr, bx + bw, y);
    cairo_line_to(cr, bx + bw + 0.6 * tick, y);
    cairo_stroke(cr);
    rd_format_tick(info->ticks[i] / m->vs.factor, m->vstep / m->vs.factor, buf, sizeof buf);
    rd_text(cr, buf, bx + bw + tick + 0.3 * f, y, 0.0, 0.5, 0.0);
    lw = fmax(lw, rd_text_width(cr, buf));
  }
  if (m->vs.label[0])
    snprintf(label, sizeof label, "%s (%s)", m->fv.label, m->vs.label);
  else
    snprintf(label, sizeof label, "%s", m->fv.label);
  rd_font(cr, 0.95 * f, 0);
  rd_fit_text(cr, label, m->H - 2.0 * f, fitted, sizeof fitted);
  rd_text(cr, fitted, bx + bw + tick + 0.3 * f + lw + 0.6 * f, by + 0.5 * bh, 0.5, 0.0, M_PI / 2);
}

/* Colour bar (or the material legend) right of the axes, and the grey
 * particles' legend under it. */
static void draw_key(cairo_t *cr, map_ctx *m)
{
  const render_map_info *info = &m->info;
  const double f = m->f, axw = info->axes.w, axh = info->axes.h;
  const double bx = round(info->axes.x + axw + 1.2 * f), bw = round(1.2 * f);
  double bh = round(fmax(axh, fmin(m->ah, 12.0 * f)));
  double by = round(info->axes.y + 0.5 * axh - 0.5 * bh);
  if (by < m->T)
    by = round(m->T);
  if (m->ngrey && by + bh + 2.2 * f > m->H - 0.4 * f)
    bh = fmax(4.0 * f, round(m->H - 0.4 * f - 2.2 * f - by));
  double legend_y = by + bh + 1.2 * f;
  if (info->categorical)
    legend_y = draw_material_legend(cr, m, bx);
  else
    draw_colour_bar(cr, m, bx, by, bw, bh);
  if (m->ngrey) {
    rd_font(cr, 0.85 * f, 0);
    cairo_set_source_rgb(cr, 0.62, 0.62, 0.62);
    cairo_rectangle(cr, bx, legend_y, f, f);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    rd_text(cr, "fixed / prescribed", bx + 1.6 * f, legend_y + 0.5 * f, 0.0, 0.5, 0.0);
  }
}

/* Title: case and field; time, frame and how it is drawn. */
static void draw_map_title(cairo_t *cr, const sphsoil_result *r, const map_ctx *m)
{
  const render_map_info *info = &m->info;
  const double f = m->f, W = m->W;
  char fitted[512], line[512];
  rd_font(cr, 1.15 * f, 1);
  snprintf(line, sizeof line, "%s \u2014 %s", m->cs.name[0] ? m->cs.name : "result", m->fv.label);
  rd_fit_text(cr, line, W - 1.6 * f, fitted, sizeof fitted);
  rd_text(cr, fitted, 0.5 * W, 0.9 * f, 0.5, 0.0, 0.0);
  size_t len = (size_t)snprintf(line, sizeof line, "t = %.4g s, frame %zu of 0\u2013%zu",
                                info->time, info->frame, info->nframes - 1);
  if (m->o.magnify != 1.0 && len < sizeof line)
    len +=
        (size_t)snprintf(line + len, sizeof line - len, ", displacements \u00d7%g", m->o.magnify);
  if (m->o.kind == RENDER_KIND_SOIL && len < sizeof line)
    len += (size_t)snprintf(line + len, sizeof line - len, ", soil particles only");
  if (info->skipped && len < sizeof line)
    len += (size_t)snprintf(line + len, sizeof line - len, ", %zu not finite (not drawn)",
                            info->skipped);
  const char *why = sphsoil_result_stop_reason(r);
  if (why && !strcmp(why, "running") && len < sizeof line)
    snprintf(line + len, sizeof line - len, ", run in progress");
  else if (why && why[0] && strcmp(why, "finished") && len < sizeof line)
    snprintf(line + len, sizeof line - len, ", run ended: %s", why);
  rd_font(cr, 0.9 * f, 0);
  rd_fit_text(cr, line, W - 1.6 * f, fitted, sizeof fitted);
  rd_text(cr, fitted, 0.5 * W, 2.6 * f, 0.5, 0.0, 0.0);
}

/* Read, lay out, draw the phases above, encode. */
static sphsoil_status map_draw(const sphsoil_result *r, map_ctx *m, const char *path,
                               unsigned char **png, size_t *png_size, char *err, size_t n)
{
  cairo_surface_t *surf = NULL;
  cairo_t *cr = NULL;
  sphsoil_status st;
  if ((st = map_frame(r, m, err, n)) != SPHSOIL_OK ||
      (st = rd_case_load(r, &m->cs, err, n)) != SPHSOIL_OK)
    return st;
  if ((st = map_load(r, m->info.frame, &m->fv, &m->o, &m->d, err, n)) != SPHSOIL_OK ||
      (st = map_colour_range(m, err, n)) != SPHSOIL_OK)
    return st;
  map_materials(m);
  map_world_box(m);
  if ((st = rd_surface_new(m->o.width, m->o.height, &surf, &cr, err, n)) != SPHSOIL_OK)
    return st;
  m->W = m->o.width;
  m->H = m->o.height;
  m->f = rd_base_font(m->o.width, m->o.height);
  m->tick = 0.4 * m->f;
  if ((st = map_layout(cr, m, err, n)) == SPHSOIL_OK) {
    draw_particles(cr, m);
    draw_axes(cr, m);
    draw_key(cr, m);
    draw_map_title(cr, r, m);
    st = rd_png_out(cr, path, png, png_size, err, n);
  }
  cairo_destroy(cr);
  cairo_surface_destroy(surf);
  return st;
}

static sphsoil_status map_render(const sphsoil_result *r, const render_map_opts *oin,
                                 const char *path, unsigned char **png, size_t *png_size,
                                 render_map_info *info_out, char *err, size_t n)
{
  map_ctx *m;
  sphsoil_status st;
  rd_begin(err, n, png, png_size);
  if (!r)
    return rd_err(SPHSOIL_ERR_ARG, err, n, "no result to draw");
  if (!path && (!png || !png_size))
    return rd_err(SPHSOIL_ERR_ARG, err, n, "no PNG file or buffer to draw into");
  m = calloc(1, sizeof *m);
  if (!m)
    return rd_err(SPHSOIL_ERR_NOMEM, err, n, "out of memory");
  st = map_options(oin, m, err, n);
  if (st == SPHSOIL_OK)
    st = map_draw(r, m, path, png, png_size, err, n);
  if (st == SPHSOIL_OK && info_out)
    *info_out = m->info;
  map_data_free(&m->d);
  rd_case_free(&m->cs);
  free(m);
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
