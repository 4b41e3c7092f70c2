/*
 * render_int.h -- helpers shared by the renderer's files (render.c,
 * render_map.c, render_series.c); not used outside them.
 */
#ifndef SPHSOIL_RENDER_INT_H
#define SPHSOIL_RENDER_INT_H

#include <cairo.h>
#include <cjson/cJSON.h>
#include <stddef.h>

#include "render.h"

/* printf-like message into err (size n; err may be NULL); returns st. */
sphsoil_status rd_err(sphsoil_status st, char *err, size_t n, const char *fmt, ...)
#ifdef __GNUC__
    __attribute__((format(printf, 4, 5)))
#endif
    ;

/* At the start of a drawing: err empty, *png NULL and *png_size 0 (each
 * pointer may be NULL). */
void rd_begin(char *err, size_t n, unsigned char **png, size_t *png_size);

/* The case stored in a result file, parsed. */
typedef struct rd_case {
  cJSON *root;      /* NULL when the JSON did not parse */
  const char *name; /* "" when unnamed */
  double dx;        /* lattice.dx, m; 0 when absent */
} rd_case;

/* Parse r's case JSON.  SPHSOIL_OK (possibly with root NULL: the file's
 * case is unreadable, which the callers survive) or SPHSOIL_ERR_NOMEM. */
sphsoil_status rd_case_load(const sphsoil_result *r, rd_case *c, char *err, size_t n);
void rd_case_free(rd_case *c);
/* Name of material i (NULL when the case does not say). */
const char *rd_case_material(const rd_case *c, size_t i);

/* Display scale of a quantity: values are divided by factor and the axis
 * or bar is labelled with label ("kPa", "x10^-3 J/m" in UTF-8, ...). */
typedef struct rd_scale {
  double factor;
  char label[64];
} rd_scale;
void rd_choose_scale(const char *units, double maxabs, rd_scale *s);
/* A tick value v on a grid of step step, in as few decimals as the step
 * needs; UTF-8 minus sign. */
void rd_format_tick(double v, double step, char *buf, size_t n);
/* "axial_displacement" -> "axial displacement". */
void rd_pretty_name(const char *name, char *buf, size_t n);

/* Text with the toy font API.  (x, y) is the anchor point; ax, ay in
 * [0, 1] place it on the text's box (0 left / top, 1 right / bottom; the
 * box runs from the cap height to the baseline); angle in radians,
 * counter-clockwise (pi/2 for a y-axis label). */
void rd_font(cairo_t *cr, double size, int bold);
void rd_text(cairo_t *cr, const char *s, double x, double y, double ax, double ay, double angle);
double rd_text_width(cairo_t *cr, const char *s);
/* The widest of the nt tick labels t[i] / fac on a grid of step / fac
 * (rd_format_tick), for the axis margin. */
double rd_ticks_width(cairo_t *cr, const double *t, size_t nt, double step, double fac);
/* Shorten s with an ellipsis into buf so it fits in width pixels. */
void rd_fit_text(cairo_t *cr, const char *s, double width, char *buf, size_t n);

/* A white ARGB surface of w x h with its context. */
sphsoil_status rd_surface_new(int w, int h, cairo_surface_t **s, cairo_t **cr, char *err, size_t n);
/* Encode the picture drawn on cr as PNG into the file path (when path) or
 * a malloc'd buffer; a drawing error of cr is reported instead. */
sphsoil_status rd_png_out(cairo_t *cr, const char *path, unsigned char **png, size_t *png_size,
                          char *err, size_t n);
/* Check a requested picture size. */
sphsoil_status rd_check_size(int w, int h, char *err, size_t n);
/* Base font size for a picture of w x h pixels. */
double rd_base_font(int w, int h);

#endif
