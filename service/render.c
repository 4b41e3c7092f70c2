/*
 * render.c -- what the field maps and series plots share: the colour map,
 * nice ticks, units as labels show them and their display scale, text,
 * the stored case (name, spacing, material names), the
 * cairo surface and the PNG encoder (to a file or a memory buffer).
 *
 * No static mutable state: every table here is const, every buffer belongs
 * to the call (render.h, "Thread safety").
 */
#include "render_int.h"

#include <fontconfig/fontconfig.h>

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

sphsoil_status rd_err(sphsoil_status st, char *err, size_t n, const char *fmt, ...)
{
  if (err && n) {
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err, n, fmt, ap);
    va_end(ap);
  }
  return st;
}

void rd_begin(char *err, size_t n, unsigned char **png, size_t *png_size)
{
  if (err && n)
    err[0] = '\0';
  if (png) {
    *png = NULL;
    if (png_size)
      *png_size = 0;
  }
}

/* ---- geometry ---------------------------------------------------------- */

void render_world_to_pixel(const render_transform *t, double x, double y, double *px, double *py)
{
  *px = t->px0 + t->scale * (x - t->x0);
  *py = t->py0 - t->scale * (y - t->y0);
}

void render_pixel_to_world(const render_transform *t, double px, double py, double *x, double *y)
{
  *x = t->x0 + (px - t->px0) / t->scale;
  *y = t->y0 - (py - t->py0) / t->scale;
}

void render_magnified_position(const double position[2], const double displacement[2],
                               double magnify, double out[2])
{
  for (int k = 0; k < 2; k++) {
    const double initial = position[k] - displacement[k];
    out[k] = initial + magnify * displacement[k];
  }
}

/* ---- colour ------------------------------------------------------------ */

/* Control points at t = 0, 0.1, ..., 1 of a dark-violet-blue-green-yellow
 * ramp with monotone lightness (the viridis design: uniform steps in
 * perceived lightness, readable in grey and by colour-blind readers), sRGB
 * 0..255, interpolated linearly between the points. */
static const unsigned char ramp[11][3] = {
    {68, 1, 84},    {72, 36, 117},  {65, 68, 135},  {53, 95, 141},  {42, 120, 142}, {33, 145, 140},
    {34, 168, 132}, {68, 191, 112}, {122, 209, 81}, {189, 223, 38}, {253, 231, 37}};

void render_colormap(double t, double rgb[3])
{
  if (isnan(t)) {
    rgb[0] = rgb[1] = rgb[2] = 0.5;
    return;
  }
  if (t < 0.0)
    t = 0.0;
  if (t > 1.0)
    t = 1.0;
  const double u = t * 10.0;
  int i = (int)floor(u);
  if (i > 9)
    i = 9;
  const double f = u - i;
  for (int k = 0; k < 3; k++)
    rgb[k] = ((1.0 - f) * ramp[i][k] + f * ramp[i + 1][k]) / 255.0;
}

/* Okabe & Ito's palette (distinct for colour-blind readers), black last. */
static const unsigned char categories[8][3] = {{0, 114, 178},   {213, 94, 0},  {0, 158, 115},
                                               {204, 121, 167}, {230, 159, 0}, {86, 180, 233},
                                               {240, 228, 66},  {0, 0, 0}};

void render_category_color(size_t i, double rgb[3])
{
  const unsigned char *c = categories[i % 8];
  for (int k = 0; k < 3; k++)
    rgb[k] = c[k] / 255.0;
}

/* ---- ticks and numbers ------------------------------------------------- */

size_t render_nice_ticks(double lo, double hi, int target, double *ticks, size_t max, double *step)
{
  if (step)
    *step = 0.0;
  if (!isfinite(lo) || !isfinite(hi) || !(hi > lo) || target < 1 || max == 0)
    return 0;
  const double raw = (hi - lo) / target;
  const double p = pow(10.0, floor(log10(raw)));
  const double m = raw / p;
  const double s = (m < 1.5 ? 1.0 : m < 3.5 ? 2.0 : m < 7.5 ? 5.0 : 10.0) * p;
  const double k0 = ceil(lo / s - 1e-9), k1 = floor(hi / s + 1e-9);
  size_t n = 0;
  for (double k = k0; k <= k1 && n < max; k += 1.0) {
    double v = k * s;
    if (fabs(v) < 1e-9 * s)
      v = 0.0; /* no "-0" and no 1e-17 from k0 * s */
    ticks[n++] = v;
  }
  if (step)
    *step = s;
  return n;
}

/* UTF-8 superscript digits and minus. */
static void superscript_int(int e, char *buf, size_t n)
{
  static const char *const digits[10] = {"\u2070", "\u00b9", "\u00b2", "\u00b3", "\u2074",
                                         "\u2075", "\u2076", "\u2077", "\u2078", "\u2079"};
  char plain[16];
  size_t len = 0;
  snprintf(plain, sizeof plain, "%d", e);
  buf[0] = '\0';
  for (const char *p = plain; *p; p++) {
    const char *g = *p == '-' ? "\u207b" : digits[*p - '0'];
    const size_t gl = strlen(g);
    if (len + gl + 1 > n)
      break;
    memcpy(buf + len, g, gl + 1);
    len += gl;
  }
}

void rd_choose_scale(const char *units, double maxabs, rd_scale *s)
{
  const char *u = units ? units : "";
  s->factor = 1.0;
  snprintf(s->label, sizeof s->label, "%s", u);
  if (!isfinite(maxabs) || maxabs <= 0.0)
    return;
  if (!strcmp(u, "Pa")) {
    if (maxabs >= 1e9) {
      s->factor = 1e9;
      snprintf(s->label, sizeof s->label, "GPa");
    } else if (maxabs >= 1e6) {
      s->factor = 1e6;
      snprintf(s->label, sizeof s->label, "MPa");
    } else if (maxabs >= 1e3) {
      s->factor = 1e3;
      snprintf(s->label, sizeof s->label, "kPa");
    }
  } else if ((!strcmp(u, "m") || !strcmp(u, "m/s")) && maxabs < 0.01 && maxabs >= 1e-5) {
    s->factor = 1e-3;
    snprintf(s->label, sizeof s->label, "m%s", u);
  }
  const double v = maxabs / s->factor;
  if (v >= 1e4 || v < 1e-2) {
    const int e = (int)floor(log10(v));
    char sup[16];
    superscript_int(e, sup, sizeof sup);
    s->factor *= pow(10.0, e);
    if (!strcmp(s->label, "-") || !s->label[0])
      snprintf(s->label, sizeof s->label, "\u00d710%s", sup);
    else {
      char unit[sizeof s->label];
      memcpy(unit, s->label, sizeof unit);
      snprintf(s->label, sizeof s->label, "\u00d710%s %.40s", sup, unit);
    }
  }
}

void rd_format_tick(double v, double step, char *buf, size_t n)
{
  int dec = 0;
  if (step > 0.0 && step < 1.0) {
    dec = (int)ceil(-log10(step) - 1e-9);
    if (dec > 12)
      dec = 12;
  }
  if (step > 0.0 && fabs(v) < 1e-9 * step)
    v = 0.0;
  char plain[64];
  snprintf(plain, sizeof plain, "%.*f", dec, v);
  if (plain[0] == '-')
    snprintf(buf, n, "\u2212%s", plain + 1);
  else
    snprintf(buf, n, "%s", plain);
}

void rd_pretty_name(const char *name, char *buf, size_t n)
{
  snprintf(buf, n, "%s", name);
  for (char *p = buf; *p; p++)
    if (*p == '_')
      *p = ' ';
}

/* ---- the stored case --------------------------------------------------- */

sphsoil_status rd_case_load(const sphsoil_result *r, rd_case *c, char *err, size_t n)
{
  (void)err;
  (void)n;
  c->root = NULL;
  c->name = "";
  c->dx = 0.0;
  const char *json = sphsoil_result_case_json(r);
  if (!json || !json[0])
    return SPHSOIL_OK;
  c->root = cJSON_Parse(json);
  if (!c->root)
    return SPHSOIL_OK; /* cJSON does not tell malformed from out of memory */
  const cJSON *nm = cJSON_GetObjectItemCaseSensitive(c->root, "name");
  if (cJSON_IsString(nm) && nm->valuestring)
    c->name = nm->valuestring;
  const cJSON *lat = cJSON_GetObjectItemCaseSensitive(c->root, "lattice");
  const cJSON *dx = cJSON_GetObjectItemCaseSensitive(lat, "dx");
  if (cJSON_IsNumber(dx) && isfinite(dx->valuedouble) && dx->valuedouble > 0.0)
    c->dx = dx->valuedouble;
  return SPHSOIL_OK;
}

void rd_case_free(rd_case *c)
{
  if (c && c->root) {
    cJSON_Delete(c->root);
    c->root = NULL;
  }
}

const char *rd_case_material(const rd_case *c, size_t i)
{
  if (!c->root)
    return NULL;
  const cJSON *mats = cJSON_GetObjectItemCaseSensitive(c->root, "materials");
  if (!cJSON_IsArray(mats) || i >= (size_t)cJSON_GetArraySize(mats))
    return NULL;
  const cJSON *m = cJSON_GetArrayItem(mats, (int)i);
  const cJSON *nm = cJSON_GetObjectItemCaseSensitive(m, "name");
  return cJSON_IsString(nm) ? nm->valuestring : NULL;
}

/* ---- units -------------------------------------------------------------- */

void render_units_label(const char *units, char *buf, size_t n)
{
  size_t len = 0;
  if (!buf || n == 0)
    return;
  buf[0] = '\0';
  if (!units || !strcmp(units, "1"))
    return;
  for (const char *p = units; *p && len + 1 < n;) {
    if (p[0] == '^' &&
        (isdigit((unsigned char)p[1]) || (p[1] == '-' && isdigit((unsigned char)p[2])))) {
      char sup[32], *end;
      superscript_int((int)strtol(p + 1, &end, 10), sup, sizeof sup);
      if (len + strlen(sup) >= n)
        break; /* no half character */
      memcpy(buf + len, sup, strlen(sup) + 1);
      len += strlen(sup);
      p = end;
    } else {
      buf[len++] = *p++;
      buf[len] = '\0';
    }
  }
}

const char *render_series_units(const sphsoil_result *r, const char *name)
{
  const size_t ns = sphsoil_result_series_count(r);
  for (size_t i = 0; name && i < ns; i++)
    if (!strcmp(sphsoil_result_series_name(r, i), name))
      return sphsoil_result_series_units(r, i);
  return "";
}

/* ---- text -------------------------------------------------------------- */

void rd_font(cairo_t *cr, double size, int bold)
{
  cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
}

void rd_text(cairo_t *cr, const char *s, double x, double y, double ax, double ay, double angle)
{
  cairo_text_extents_t te;
  cairo_matrix_t fm;
  cairo_get_font_matrix(cr, &fm);
  const double cap = 0.73 * fm.yy; /* DejaVu's cap height is 0.73 em */
  cairo_text_extents(cr, s, &te);
  cairo_save(cr);
  cairo_translate(cr, x, y);
  cairo_rotate(cr, -angle);
  cairo_move_to(cr, -ax * te.x_advance, (1.0 - ay) * cap);
  cairo_show_text(cr, s);
  cairo_restore(cr);
}

double rd_text_width(cairo_t *cr, const char *s)
{
  cairo_text_extents_t te;
  cairo_text_extents(cr, s, &te);
  return te.x_advance;
}

double rd_ticks_width(cairo_t *cr, const double *t, size_t nt, double step, double fac)
{
  double w = 0.0;
  char buf[64];
  for (size_t i = 0; i < nt; i++) {
    rd_format_tick(t[i] / fac, step / fac, buf, sizeof buf);
    w = fmax(w, rd_text_width(cr, buf));
  }
  return w;
}

void rd_fit_text(cairo_t *cr, const char *s, double width, char *buf, size_t n)
{
  snprintf(buf, n, "%s", s);
  size_t len = strlen(buf);
  if (rd_text_width(cr, buf) <= width)
    return;
  /* Drop whole UTF-8 characters from the end until "text..." fits. */
  while (len > 0) {
    do
      len--;
    while (len > 0 && ((unsigned char)buf[len] & 0xC0) == 0x80);
    if (len + 4 > n)
      continue;
    memcpy(buf + len, "\u2026", 4);
    if (rd_text_width(cr, buf) <= width)
      return;
  }
  buf[0] = '\0';
}

double rd_base_font(int w, int h)
{
  double f = (w < h ? w : h) / 48.0;
  return f < 9.0 ? 9.0 : f > 40.0 ? 40.0 : f;
}

/* ---- surface and PNG --------------------------------------------------- */

sphsoil_status rd_check_size(int w, int h, char *err, size_t n)
{
  if (w < RENDER_MIN_SIDE || h < RENDER_MIN_SIDE || w > RENDER_MAX_SIDE || h > RENDER_MAX_SIDE)
    return rd_err(SPHSOIL_ERR_ARG, err, n,
                  "picture size %d x %d pixels is out of range (each side %d to %d)", w, h,
                  RENDER_MIN_SIDE, RENDER_MAX_SIDE);
  return SPHSOIL_OK;
}

sphsoil_status rd_surface_new(int w, int h, cairo_surface_t **s, cairo_t **cr, char *err, size_t n)
{
  *cr = NULL;
  *s = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, w, h);
  if (cairo_surface_status(*s) != CAIRO_STATUS_SUCCESS) {
    const char *why = cairo_status_to_string(cairo_surface_status(*s));
    cairo_surface_destroy(*s);
    *s = NULL;
    return rd_err(SPHSOIL_ERR_NOMEM, err, n, "cannot create a %d x %d picture: %s", w, h, why);
  }
  *cr = cairo_create(*s);
  if (cairo_status(*cr) != CAIRO_STATUS_SUCCESS) {
    const char *why = cairo_status_to_string(cairo_status(*cr));
    cairo_destroy(*cr);
    cairo_surface_destroy(*s);
    *cr = NULL;
    *s = NULL;
    return rd_err(SPHSOIL_ERR_NOMEM, err, n, "cannot draw a %d x %d picture: %s", w, h, why);
  }
  cairo_set_source_rgb(*cr, 1, 1, 1);
  cairo_paint(*cr);
  return SPHSOIL_OK;
}

typedef struct png_sink {
  FILE *fp;           /* to a file, or */
  unsigned char *buf; /* to memory */
  size_t len, cap;
  int err_no; /* errno of a failed fwrite */
  int nomem;
} png_sink;

static cairo_status_t png_write(void *closure, const unsigned char *data, unsigned int length)
{
  png_sink *k = closure;
  if (k->fp) {
    if (fwrite(data, 1, length, k->fp) != length) {
      k->err_no = errno ? errno : EIO;
      return CAIRO_STATUS_WRITE_ERROR;
    }
    return CAIRO_STATUS_SUCCESS;
  }
  if (k->len + length > k->cap) {
    size_t cap = k->cap ? k->cap : 65536;
    while (cap < k->len + length)
      cap *= 2;
    unsigned char *nb = realloc(k->buf, cap);
    if (!nb) {
      k->nomem = 1;
      return CAIRO_STATUS_NO_MEMORY;
    }
    k->buf = nb;
    k->cap = cap;
  }
  memcpy(k->buf + k->len, data, length);
  k->len += length;
  return CAIRO_STATUS_SUCCESS;
}

sphsoil_status rd_png_out(cairo_t *cr, const char *path, unsigned char **png, size_t *png_size,
                          char *err, size_t n)
{
  png_sink k;
  cairo_status_t cs = cairo_status(cr);
  if (cs != CAIRO_STATUS_SUCCESS)
    return rd_err(SPHSOIL_ERR_NOMEM, err, n, "drawing failed: %s", cairo_status_to_string(cs));
  cairo_surface_t *s = cairo_get_target(cr);
  memset(&k, 0, sizeof k);
  cairo_surface_flush(s);
  if (path) {
    errno = 0;
    k.fp = fopen(path, "wb");
    if (!k.fp)
      return rd_err(SPHSOIL_ERR_IO, err, n, "cannot write %s: %s", path, strerror(errno));
    cs = cairo_surface_write_to_png_stream(s, png_write, &k);
    if (fclose(k.fp) != 0 && cs == CAIRO_STATUS_SUCCESS) {
      k.err_no = errno;
      cs = CAIRO_STATUS_WRITE_ERROR;
    }
    if (cs != CAIRO_STATUS_SUCCESS) {
      remove(path);
      if (k.err_no)
        return rd_err(SPHSOIL_ERR_IO, err, n, "cannot write %s: %s", path, strerror(k.err_no));
      return rd_err(cs == CAIRO_STATUS_NO_MEMORY ? SPHSOIL_ERR_NOMEM : SPHSOIL_ERR_IO, err, n,
                    "cannot write %s: %s", path, cairo_status_to_string(cs));
    }
    return SPHSOIL_OK;
  }
  *png = NULL;
  *png_size = 0;
  cs = cairo_surface_write_to_png_stream(s, png_write, &k);
  if (cs != CAIRO_STATUS_SUCCESS) {
    free(k.buf);
    return rd_err(k.nomem || cs == CAIRO_STATUS_NO_MEMORY ? SPHSOIL_ERR_NOMEM
                                                          : SPHSOIL_ERR_INTERNAL,
                  err, n, "cannot encode the PNG: %s", cairo_status_to_string(cs));
  }
  *png = k.buf;
  *png_size = k.len;
  return SPHSOIL_OK;
}

void render_release_caches(void)
{
  cairo_debug_reset_static_data();
  FcFini();
}
