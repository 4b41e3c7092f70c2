/*
 * plot.c -- `sphsoil plot`: pictures of result files (issue 7) through the
 * renderer in render.h.
 *
 *   sphsoil plot OUT.h5 [-o FILE.png] [--field NAME] [--frame N] ...
 *   sphsoil plot A.h5 B.h5 --series X:Y [-o FILE.png] ...
 *
 * Exit codes as the other commands (main.c): 0 ok, 1 usage (bad option,
 * unknown field or series, frame out of range), 4 input/output (a result
 * that cannot be read, a PNG that cannot be written), 6 out of memory.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "render.h"
#include "sphsoil.h"

enum { EXIT_USAGE = 1, EXIT_IO = 4, EXIT_INTERNAL = 6 };
enum { MAX_FILES = 16 };

static const char usage_head[] =
    "usage: sphsoil plot OUT.h5 [-o FILE.png] [map options]\n"
    "       sphsoil plot OUT.h5 [MORE.h5 ...] --series X:Y [-o FILE.png] [series options]\n"
    "\n"
    "Field map of one frame (the particles as squares of the lattice spacing):\n"
    "  --field NAME     colour by NAME (default shear_strain):\n";
static const char usage_tail[] =
    "  --frame N        frame index (default -1: the last; negative counts from the end)\n"
    "  --magnify K      draw particles at initial + K * displacement (default 1;\n"
    "                   the paper's compression figure uses 30)\n"
    "  --range MIN:MAX  colour scale in the field's SI units (default: the range of\n"
    "                   the coloured particles)\n"
    "  --kind soil|all  all (default): fixed and prescribed particles drawn grey;\n"
    "                   soil: soil particles only\n"
    "\n"
    "Series plot (several files overlaid, labelled with their case names):\n"
    "  --series X:Y     series Y against series X, e.g. axial_displacement:volume_change\n"
    "                   or time:kinetic_energy; Y may be a comma list (time:a,b)\n"
    "  --range MIN:MAX  y axis range (default: the data)\n"
    "  --label TEXT     legend label of the next file in order (repeatable)\n"
    "\n"
    "Both:\n"
    "  -o FILE.png      output (default: OUT_<field>.png or OUT_<Y>_vs_<X>.png)\n"
    "  --size WxH       picture size in pixels (default 900x700)\n"
    "  --list           print each file's frames, fields and series (with units),\n"
    "                   draw nothing\n"
    "\n"
    "exit codes: 0 ok, 1 usage (bad option, unknown field or series, frame out of\n"
    "range), 4 a result that cannot be read or a PNG that cannot be written,\n"
    "6 out of memory or internal error\n";

/* The usage, with the renderer's fields and their labels. */
static void print_usage(FILE *fp)
{
  const char *nm;
  fputs(usage_head, fp);
  for (size_t i = 0; (nm = render_field_name(i)) != NULL; i++) {
    char label[128];
    render_field_label(nm, label, sizeof label);
    fprintf(fp, "                     %-16s %s\n", nm, label);
  }
  fputs(usage_tail, fp);
}

static int usage_error(const char *fmt, const char *arg)
{
  fputs("sphsoil plot: ", stderr);
  fprintf(stderr, fmt, arg);
  fputs("\n(sphsoil plot --help for the options)\n", stderr);
  return EXIT_USAGE;
}

static int exit_for(sphsoil_status st)
{
  switch (st) {
  case SPHSOIL_OK: return 0;
  case SPHSOIL_ERR_ARG:
  case SPHSOIL_ERR_NOTFOUND:
  case SPHSOIL_ERR_RANGE: return EXIT_USAGE;
  case SPHSOIL_ERR_IO:
  case SPHSOIL_ERR_HDF5: return EXIT_IO;
  default: return EXIT_INTERNAL;
  }
}

static int parse_double(const char *s, double *out)
{
  char *end;
  errno = 0;
  *out = strtod(s, &end);
  return end != s && *end == '\0' && errno == 0 && isfinite(*out);
}

/* "MIN:MAX" (either may be negative or in e-notation). */
static int parse_range(const char *s, double *lo, double *hi)
{
  char *end;
  errno = 0;
  *lo = strtod(s, &end);
  if (end == s || *end != ':' || errno)
    return 0;
  return parse_double(end + 1, hi) && isfinite(*lo) && *lo < *hi;
}

/* "WxH". */
static int parse_size(const char *s, int *w, int *h)
{
  char *end;
  long a, b;
  errno = 0;
  a = strtol(s, &end, 10);
  if (end == s || (*end != 'x' && *end != 'X') || errno)
    return 0;
  const char *p = end + 1;
  b = strtol(p, &end, 10);
  if (end == p || *end || errno || a < RENDER_MIN_SIDE || b < RENDER_MIN_SIDE ||
      a > RENDER_MAX_SIDE || b > RENDER_MAX_SIDE)
    return 0;
  *w = (int)a;
  *h = (int)b;
  return 1;
}

/* OUT.h5 -> OUT_<what>.png */
static char *default_png(const char *h5, const char *what)
{
  size_t len = strlen(h5);
  if (len > 3 && !strcmp(h5 + len - 3, ".h5"))
    len -= 3;
  char *out = malloc(len + strlen(what) + 6);
  if (!out)
    return NULL;
  memcpy(out, h5, len);
  sprintf(out + len, "_%s.png", what);
  for (char *p = out + len; *p; p++)
    if (*p == ',' || *p == ':' || *p == '/')
      *p = '+';
  return out;
}

static void list_file(const char *path, const sphsoil_result *r)
{
  const size_t nf = sphsoil_result_frame_count(r), ns = sphsoil_result_series_count(r);
  const size_t len = sphsoil_result_series_length(r);
  double t0 = 0, t1 = 0;
  printf("%s: %zu particles, %zu frame%s, stop reason \"%s\"\n", path,
         sphsoil_result_particle_count(r), nf, nf == 1 ? "" : "s", sphsoil_result_stop_reason(r));
  if (nf) {
    sphsoil_result_frame_time(r, 0, &t0, NULL);
    sphsoil_result_frame_time(r, nf - 1, &t1, NULL);
    printf("  frames: 0 (t = %g s) to %zu (t = %g s)\n", t0, nf - 1, t1);
  }
  printf("  fields:");
  for (size_t i = 0; i < render_field_count(); i++)
    printf(" %s", render_field_name(i));
  printf("\n  series (%zu rows):", len);
  for (size_t i = 0; i < ns; i++) {
    const char *nm = sphsoil_result_series_name(r, i);
    char u[64];
    render_units_label(render_series_units(r, nm), u, sizeof u);
    printf(" %s%s%s%s", nm, u[0] ? " (" : "", u, u[0] ? ")" : "");
  }
  printf("\n");
}

/* What the command line asked for. */
typedef struct plot_args {
  const char *files[MAX_FILES], *labels[MAX_FILES];
  size_t nfiles, nlabels;
  const char *out, *series, *field, *kind;
  int list, have_frame, have_magnify, have_range, w, h;
  long frame;
  double magnify, rmin, rmax;
} plot_args;

/* "unknown field" with the renderer's list.  Returns the exit code. */
static int unknown_field(const char *v)
{
  char names[512];
  size_t len = 0;
  for (size_t k = 0; k < render_field_count() && len + 1 < sizeof names; k++)
    len += (size_t)snprintf(names + len, sizeof names - len, "%s%s", k ? ", " : "",
                            render_field_name(k));
  fprintf(stderr, "sphsoil plot: unknown field \"%s\" (fields: %s)\n", v, names);
  return EXIT_USAGE;
}

/* Option opt with its value v.  -1 when taken, else the exit code. */
static int take_value(plot_args *a, const char *opt, const char *v)
{
  if (!strcmp(opt, "-o")) {
    a->out = v;
  } else if (!strcmp(opt, "--field")) {
    if (!render_field_known(v))
      return unknown_field(v);
    a->field = v;
  } else if (!strcmp(opt, "--frame")) {
    char *end;
    errno = 0;
    a->frame = strtol(v, &end, 10);
    if (end == v || *end || errno)
      return usage_error("--frame needs an integer frame index, got \"%s\"", v);
    a->have_frame = 1;
  } else if (!strcmp(opt, "--magnify")) {
    if (!parse_double(v, &a->magnify) || a->magnify < 0.0)
      return usage_error("--magnify needs a number >= 0, got \"%s\"", v);
    a->have_magnify = 1;
  } else if (!strcmp(opt, "--range")) {
    if (!parse_range(v, &a->rmin, &a->rmax))
      return usage_error("--range needs MIN:MAX with MIN < MAX, got \"%s\"", v);
    a->have_range = 1;
  } else if (!strcmp(opt, "--kind")) {
    if (strcmp(v, "soil") && strcmp(v, "all"))
      return usage_error("--kind is soil or all, got \"%s\"", v);
    a->kind = v;
  } else if (!strcmp(opt, "--size")) {
    if (!parse_size(v, &a->w, &a->h)) {
      fprintf(stderr, "sphsoil plot: --size needs WxH in pixels, each %d to %d, got \"%s\"\n",
              RENDER_MIN_SIDE, RENDER_MAX_SIDE, v);
      return EXIT_USAGE;
    }
  } else if (!strcmp(opt, "--series")) {
    const char *colon = strchr(v, ':');
    if (!colon || colon == v || !colon[1])
      return usage_error("--series needs X:Y (e.g. axial_displacement:volume_change), "
                         "got \"%s\"",
                         v);
    a->series = v;
  } else {
    if (a->nlabels == MAX_FILES)
      return usage_error("at most 16 labels%s", "");
    a->labels[a->nlabels++] = v;
  }
  return -1;
}

static int takes_value(const char *a)
{
  static const char *const opts[] = {"-o",     "--field", "--frame",  "--magnify", "--range",
                                     "--kind", "--size",  "--series", "--label"};
  for (size_t i = 0; i < sizeof opts / sizeof opts[0]; i++)
    if (!strcmp(a, opts[i]))
      return 1;
  return 0;
}

/* The command line into *a.  -1 to go on, else the exit code (0 after
 * --help). */
static int parse_args(int argc, char **argv, plot_args *a)
{
  memset(a, 0, sizeof *a);
  a->w = RENDER_DEFAULT_WIDTH;
  a->h = RENDER_DEFAULT_HEIGHT;
  a->frame = -1;
  a->magnify = 1.0;
  for (int i = 0; i < argc; i++) {
    const char *arg = argv[i];
    if (!strcmp(arg, "-h") || !strcmp(arg, "--help")) {
      print_usage(stdout);
      return 0;
    } else if (!strcmp(arg, "--list")) {
      a->list = 1;
    } else if (takes_value(arg)) {
      if (i + 1 >= argc)
        return usage_error("%s needs a value", arg);
      const int rc = take_value(a, arg, argv[++i]);
      if (rc >= 0)
        return rc;
    } else if (arg[0] == '-' && arg[1]) {
      return usage_error("unknown option \"%s\"", arg);
    } else {
      if (a->nfiles == MAX_FILES)
        return usage_error("at most 16 result files, \"%s\" is one more", arg);
      a->files[a->nfiles++] = arg;
    }
  }
  return -1;
}

/* Options that do not go together.  -1 when fine, else the exit code. */
static int check_args(const plot_args *a)
{
  if (a->nfiles == 0) {
    print_usage(stderr);
    return EXIT_USAGE;
  }
  if (!a->series && !a->list) {
    if (a->nfiles > 1)
      return usage_error("a field map draws one file; several files need --series X:Y "
                         "(got %s and more)",
                         a->files[0]);
    if (a->nlabels)
      return usage_error("--label is for --series plots%s", "");
  }
  if (a->series) {
    if (a->field || a->have_frame || a->have_magnify || a->kind)
      return usage_error("--field, --frame, --magnify and --kind are for field maps, not "
                         "with --series %s",
                         a->series);
    if (a->nlabels > a->nfiles)
      return usage_error("more --label options than result files%s", "");
  }
  return -1;
}

/* A series plot of every file.  *out is set to the PNG's path (*def_out
 * when it is the default, for the caller to free). */
static sphsoil_status draw_series(const plot_args *a, sphsoil_result **res, const char **out,
                                  char **def_out, char *err, size_t n)
{
  render_series_opts so;
  render_series_info si;
  char spec[512];
  snprintf(spec, sizeof spec, "%s", a->series);
  char *colon = strchr(spec, ':');
  *colon = '\0';
  render_series_opts_init(&so);
  so.x = spec;
  so.y = colon + 1;
  so.width = a->w;
  so.height = a->h;
  so.have_yrange = a->have_range;
  so.ymin = a->rmin;
  so.ymax = a->rmax;
  const char *lab[MAX_FILES];
  for (size_t i = 0; i < a->nfiles; i++)
    lab[i] = i < a->nlabels ? a->labels[i] : NULL;
  so.labels = a->nlabels ? lab : NULL;
  if (!*out) {
    char what[600];
    snprintf(what, sizeof what, "%s_vs_%s", so.y, so.x);
    *out = *def_out = default_png(a->files[0], what);
  }
  if (!*out) {
    snprintf(err, n, "out of memory");
    return SPHSOIL_ERR_NOMEM;
  }
  sphsoil_status st =
      render_series_to_file((const sphsoil_result *const *)res, a->nfiles, &so, *out, &si, err, n);
  if (st == SPHSOIL_OK)
    printf("%s: %d x %d, %s against %s, %zu curve%s\n", *out, a->w, a->h, so.y, so.x, si.curves,
           si.curves == 1 ? "" : "s");
  return st;
}

/* A field map of the first file; *out as for draw_series. */
static sphsoil_status draw_map(const plot_args *a, const sphsoil_result *res, const char **out,
                               char **def_out, char *err, size_t n)
{
  render_map_opts mo;
  render_map_info mi;
  render_map_opts_init(&mo);
  if (a->field)
    mo.field = a->field;
  mo.frame = a->frame;
  mo.magnify = a->magnify;
  mo.width = a->w;
  mo.height = a->h;
  mo.have_range = a->have_range;
  mo.range_min = a->rmin;
  mo.range_max = a->rmax;
  mo.kind = a->kind && !strcmp(a->kind, "soil") ? RENDER_KIND_SOIL : RENDER_KIND_ALL;
  if (!*out)
    *out = *def_out = default_png(a->files[0], mo.field);
  if (!*out) {
    snprintf(err, n, "out of memory");
    return SPHSOIL_ERR_NOMEM;
  }
  sphsoil_status st = render_map_to_file(res, &mo, *out, &mi, err, n);
  if (st == SPHSOIL_OK)
    printf("%s: %d x %d, frame %zu (t = %g s), %s %g to %g, %zu particles\n", *out, a->w, a->h,
           mi.frame, mi.time, mo.field, mi.vmin, mi.vmax, mi.drawn);
  return st;
}

/* Open every file, then list or draw.  Returns the exit code. */
static int plot_files(const plot_args *a)
{
  sphsoil_result *res[MAX_FILES];
  int rc = 0;
  size_t nopen = 0;
  for (size_t i = 0; i < a->nfiles; i++) {
    char errbuf[1024];
    sphsoil_status st = sphsoil_result_open(a->files[i], &res[i], errbuf, sizeof errbuf);
    if (st == SPHSOIL_ERR_CUT_SHORT && res[i]) {
      /* drawn, but never without saying what it is */
      fprintf(stderr, "sphsoil plot: warning: %s\n", errbuf);
      st = SPHSOIL_OK;
    }
    if (st != SPHSOIL_OK) {
      fprintf(stderr, "sphsoil plot: %s\n", errbuf);
      rc = st == SPHSOIL_ERR_NOMEM ? EXIT_INTERNAL : EXIT_IO;
      goto done;
    }
    nopen++;
  }
  if (a->list) {
    for (size_t i = 0; i < a->nfiles; i++)
      list_file(a->files[i], res[i]);
    goto done;
  }
  char err[1024];
  char *def_out = NULL;
  const char *out = a->out;
  const sphsoil_status st = a->series ? draw_series(a, res, &out, &def_out, err, sizeof err)
                                      : draw_map(a, res[0], &out, &def_out, err, sizeof err);
  if (st != SPHSOIL_OK) {
    const int one = a->nfiles == 1 || !a->series;
    fprintf(stderr, "sphsoil plot: %s%s%s\n", one ? a->files[0] : "", one ? ": " : "", err);
    rc = exit_for(st);
  }
  free(def_out);
done:
  for (size_t i = 0; i < nopen; i++)
    sphsoil_result_close(res[i]);
  return rc;
}

int plot_main(int argc, char **argv)
{
  plot_args a;
  int rc = parse_args(argc, argv, &a);
  if (rc < 0)
    rc = check_args(&a);
  if (rc >= 0)
    return rc;
  rc = plot_files(&a);
  render_release_caches(); /* a one-shot command: leave no caches behind */
  return rc;
}
