/*
 * render.h -- pictures of result files with cairo: field maps of a frame
 * (the paper's Fig. 4 and 9) and series plots of one recorded series against
 * another, several result files overlaid (Fig. 6).  Used by `sphsoil plot`
 * (service/plot.c) and callable from the job service.
 *
 * Output is a PNG file or a PNG in a malloc'd memory buffer.
 *
 * Errors: every function that can fail returns a sphsoil_status and writes
 * a message naming the thing that is wrong and the valid choices into the
 * caller's err buffer (may be NULL):
 *   SPHSOIL_ERR_NOTFOUND  unknown field or series (a series missing in one
 *                         of several files names that file)
 *   SPHSOIL_ERR_RANGE     frame out of range, a file without frames
 *   SPHSOIL_ERR_ARG       bad options (size, colour range, magnification)
 *   SPHSOIL_ERR_IO        the PNG could not be written (errno's words)
 *   SPHSOIL_ERR_HDF5 ...  reading the result failed (the reader's message)
 *   SPHSOIL_ERR_NOMEM     out of memory, or cairo could not make the surface
 *
 * Thread safety: there is no global or static mutable state here, and cairo
 * is thread-safe for distinct surfaces, so distinct calls may run in
 * parallel.  A sphsoil_result handle is used by one thread at a time
 * (sphsoil.h); the functions read from it but do not keep it.
 */
#ifndef SPHSOIL_RENDER_H
#define SPHSOIL_RENDER_H

#include <stddef.h>

#include "sphsoil.h"

#define RENDER_DEFAULT_WIDTH 900
#define RENDER_DEFAULT_HEIGHT 700
#define RENDER_MIN_SIDE 200  /* pixels */
#define RENDER_MAX_SIDE 8192 /* pixels */
#define RENDER_MAX_TICKS 32

/* ---- geometry --------------------------------------------------------- */

/** A rectangle in pixels, (x, y) its top-left corner, y downward. */
typedef struct render_rect {
  double x, y, w, h;
} render_rect;

/**
 * World (m) to pixel map of a field map: one scale in x and y (the picture
 * keeps the specimen's proportions), y up in the world and down in pixels:
 *   px = px0 + scale (x - x0),   py = py0 - scale (y - y0).
 */
typedef struct render_transform {
  double scale;    /**< pixels per metre */
  double x0, y0;   /**< world point (m) ... */
  double px0, py0; /**< ... drawn at this pixel */
} render_transform;

void render_world_to_pixel(const render_transform *t, double x, double y, double *px, double *py);
void render_pixel_to_world(const render_transform *t, double px, double py, double *x, double *y);

/**
 * Where a particle is drawn with displacements magnified magnify times (the
 * paper's Fig. 4 shows x30): initial + magnify * displacement, with
 * initial = position - displacement.  magnify = 1 is the position itself,
 * magnify = 0 the initial configuration.
 */
void render_magnified_position(const double position[2], const double displacement[2],
                               double magnify, double out[2]);

/* ---- colour ----------------------------------------------------------- */

/** The colour map (perceptually uniform, dark blue-violet to yellow, like
 *  viridis) at t in [0, 1] (clamped; NaN gives mid grey), rgb in [0, 1]. */
void render_colormap(double t, double rgb[3]);
/** Categorical colour i (materials, curves), rgb in [0, 1]; cycles. */
void render_category_color(size_t i, double rgb[3]);

/**
 * "Nice" ticks: multiples of a 1, 2 or 5 x 10^k step inside [lo, hi], about
 * target of them (at most max).  *step gets the step.  Returns the count
 * (0 when lo >= hi or either is not finite).
 */
size_t render_nice_ticks(double lo, double hi, int target, double *ticks, size_t max, double *step);

/* ---- field maps ------------------------------------------------------- */

/** Fields a map can be coloured by (shear_strain, plastic_strain,
 *  stress_xx ... stress_xy, mean_stress, displacement, velocity, material,
 *  density). */
size_t render_field_count(void);
const char *render_field_name(size_t i);
/** 1 when name is a field of render_field_name. */
int render_field_known(const char *name);
/** The colour bar label of a field ("\u03c3xx (tension +)", "displacement
 *  |u|") into buf (n bytes).  0, or -1 for an unknown name (buf ""). */
int render_field_label(const char *name, char *buf, size_t n);
/** The SI units of the field a map shows (sphsoil_field_units of the
 *  frame field it comes from: "Pa", "m", "1", ...); "" for an unknown
 *  name. */
const char *render_field_units(const char *name);
/** Units as a label shows them: powers as superscripts ("kg/m^3" ->
 *  "kg/m\u00b3", UTF-8), nothing for "1" (a pure number or a count), the
 *  rest as given.  Into buf (n bytes, always terminated). */
void render_units_label(const char *units, char *buf, size_t n);

typedef enum render_kind_filter {
  RENDER_KIND_ALL = 0, /**< soil coloured, fixed and prescribed particles grey */
  RENDER_KIND_SOIL = 1 /**< soil particles only */
} render_kind_filter;

typedef struct render_map_opts {
  const char *field; /**< NULL: "shear_strain" */
  long frame;        /**< frame index; negative counts from the end (-1: last) */
  double magnify;    /**< >= 0; 1: true positions */
  int width, height; /**< pixels, RENDER_MIN_SIDE .. RENDER_MAX_SIDE */
  int have_range;    /**< 1: use range_min .. range_max for the colours */
  double range_min, range_max;
  render_kind_filter kind; /**< which particles are drawn */
} render_map_opts;

/** Defaults: shear_strain, last frame, magnify 1, 900 x 700, automatic
 *  range (from the coloured particles), all kinds. */
void render_map_opts_init(render_map_opts *o);

/** What a map drew, for tests and for pages that point into the picture. */
typedef struct render_map_info {
  size_t frame, nframes;
  double time; /**< s */
  long step;
  double vmin, vmax;    /**< the colour scale (field units, unscaled) */
  int categorical;      /**< material: a legend of names instead of a bar */
  render_transform xf;  /**< world (m) to pixel */
  render_rect axes;     /**< the plotting area inside the axes frame */
  render_rect colorbar; /**< the colour ramp: vmin at its bottom edge, vmax at its top */
  size_t nticks;        /**< colour bar ticks, field units */
  double ticks[RENDER_MAX_TICKS];
  double particle_px; /**< side of a particle square, pixels (dx * scale) */
  size_t drawn;       /**< particles drawn */
  size_t skipped;     /**< particles not drawn: non-finite position or value */
} render_map_info;

/**
 * Draw frame o->frame of result r coloured by o->field: particles as
 * squares of the lattice spacing (lattice.dx of the case stored in the
 * file) at render_magnified_position, a colour bar with its units, axes in
 * metres, a title with the case name and the time.  info may be NULL.
 */
sphsoil_status render_map_to_file(const sphsoil_result *r, const render_map_opts *o,
                                  const char *png_path, render_map_info *info, char *err,
                                  size_t err_size);
/** As render_map_to_file, the PNG into *png (malloc'd, the caller frees;
 *  NULL on failure), its length in *png_size. */
sphsoil_status render_map_to_buffer(const sphsoil_result *r, const render_map_opts *o,
                                    unsigned char **png, size_t *png_size, render_map_info *info,
                                    char *err, size_t err_size);

/* ---- series plots ----------------------------------------------------- */

typedef struct render_series_opts {
  const char *x;             /**< series on the x axis, e.g. "axial_displacement" */
  const char *y;             /**< series on the y axis; a comma-separated list draws several */
  int width, height;         /**< pixels */
  const char *const *labels; /**< one per result for the legend; NULL: case names */
  int have_yrange;           /**< 1: y axis from ymin to ymax instead of the data */
  double ymin, ymax;
} render_series_opts;

/** Defaults: x = "time", y = "kinetic_energy", 900 x 700, case names. */
void render_series_opts_init(render_series_opts *o);

typedef struct render_series_info {
  render_rect axes;  /**< the plotting area */
  double xmin, xmax; /**< axis ranges, series units */
  double ymin, ymax;
  size_t curves;
  size_t nxticks, nyticks;
  double xticks[RENDER_MAX_TICKS], yticks[RENDER_MAX_TICKS];
} render_series_info;

/** Units of series name of result r, as the file records them
 *  (sphsoil_result_series_units: "s", "J/m", "m^3/m", "1", ...); "" for an
 *  unknown series or a file that does not record them.  Owned by r. */
const char *render_series_units(const sphsoil_result *r, const char *name);

/**
 * Plot series o->y against o->x of each of the nr results (curves overlaid,
 * one colour per curve, a legend), with nice ticks, axis labels with units
 * and a zero line where an axis range crosses zero.  info may be NULL.
 */
sphsoil_status render_series_to_file(const sphsoil_result *const *r, size_t nr,
                                     const render_series_opts *o, const char *png_path,
                                     render_series_info *info, char *err, size_t err_size);
sphsoil_status render_series_to_buffer(const sphsoil_result *const *r, size_t nr,
                                       const render_series_opts *o, unsigned char **png,
                                       size_t *png_size, render_series_info *info, char *err,
                                       size_t err_size);

/* ---- process exit ----------------------------------------------------- */

/**
 * Release the process-wide font caches of cairo and fontconfig
 * (cairo_debug_reset_static_data, FcFini), so that leak checkers see a clean
 * exit.  Only for the end of a process when no thread draws any more (the
 * tests, `sphsoil plot`); never needed for correctness, and a long-lived
 * service should simply not call it.
 */
void render_release_caches(void);

#endif /* SPHSOIL_RENDER_H */
