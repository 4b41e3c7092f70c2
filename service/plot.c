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

static const char plot_usage[] =
    "usage: sphsoil plot OUT.h5 [-o FILE.png] [map options]\n"
    "       sphsoil plot OUT.h5 [MORE.h5 ...] --series X:Y [-o FILE.png] [series options]\n"
    "\n"
    "Field map of one frame (the particles as squares of the lattice spacing):\n"
    "  --field NAME     colour by NAME (default shear_strain): shear_strain,\n"
    "                   plastic_strain, stress_xx, stress_yy, stress_zz, stress_xy,\n"
    "                   mean_stress ((xx+yy+zz)/3), displacement (magnitude), velocity\n"
    "                   (magnitude), material, density\n"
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
    "  --list           print each file's frames, fields and series, draw nothing\n"
    "\n"
    "exit codes: 0 ok, 1 usage (bad option, unknown field or series, frame out of\n"
    "range), 4 a result that cannot be read or a PNG that cannot be written,\n"
    "6 out of memory or internal error\n";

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

int plot_main(int argc, char **argv)
{
  const char *files[MAX_FILES], *labels[MAX_FILES];
  size_t nfiles = 0, nlabels = 0;
  const char *out = NULL, *series = NULL, *field = NULL, *kind = NULL;
  int list = 0, have_frame = 0, have_magnify = 0, have_range = 0, w = RENDER_DEFAULT_WIDTH,
      h = RENDER_DEFAULT_HEIGHT;
  long frame = -1;
  double magnify = 1.0, rmin = 0.0, rmax = 0.0;

  for (int i = 0; i < argc; i++) {
    const char *a = argv[i];
    const int has_val = i + 1 < argc;
    if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
      fputs(plot_usage, stdout);
      return 0;
    } else if (!strcmp(a, "--list")) {
      list = 1;
    } else if (!strcmp(a, "-o") || !strcmp(a, "--field") || !strcmp(a, "--frame") ||
               !strcmp(a, "--magnify") || !strcmp(a, "--range") || !strcmp(a, "--kind") ||
               !strcmp(a, "--size") || !strcmp(a, "--series") || !strcmp(a, "--label")) {
      if (!has_val)
        return usage_error("%s needs a value", a);
      const char *v = argv[++i];
      if (!strcmp(a, "-o")) {
        out = v;
      } else if (!strcmp(a, "--field")) {
        if (!render_field_known(v)) {
          char names[512];
          size_t len = 0;
          for (size_t k = 0; k < render_field_count() && len + 1 < sizeof names; k++)
            len += (size_t)snprintf(names + len, sizeof names - len, "%s%s", k ? ", " : "",
                                    render_field_name(k));
          fprintf(stderr, "sphsoil plot: unknown field \"%s\" (fields: %s)\n", v, names);
          return EXIT_USAGE;
        }
        field = v;
      } else if (!strcmp(a, "--frame")) {
        char *end;
        errno = 0;
        frame = strtol(v, &end, 10);
        if (end == v || *end || errno)
          return usage_error("--frame needs an integer frame index, got \"%s\"", v);
        have_frame = 1;
      } else if (!strcmp(a, "--magnify")) {
        if (!parse_double(v, &magnify) || magnify < 0.0)
          return usage_error("--magnify needs a number >= 0, got \"%s\"", v);
        have_magnify = 1;
      } else if (!strcmp(a, "--range")) {
        if (!parse_range(v, &rmin, &rmax))
          return usage_error("--range needs MIN:MAX with MIN < MAX, got \"%s\"", v);
        have_range = 1;
      } else if (!strcmp(a, "--kind")) {
        if (strcmp(v, "soil") && strcmp(v, "all"))
          return usage_error("--kind is soil or all, got \"%s\"", v);
        kind = v;
      } else if (!strcmp(a, "--size")) {
        if (!parse_size(v, &w, &h)) {
          fprintf(stderr, "sphsoil plot: --size needs WxH in pixels, each %d to %d, got \"%s\"\n",
                  RENDER_MIN_SIDE, RENDER_MAX_SIDE, v);
          return EXIT_USAGE;
        }
      } else if (!strcmp(a, "--series")) {
        const char *colon = strchr(v, ':');
        if (!colon || colon == v || !colon[1])
          return usage_error("--series needs X:Y (e.g. axial_displacement:volume_change), "
                             "got \"%s\"",
                             v);
        series = v;
      } else {
        if (nlabels == MAX_FILES)
          return usage_error("at most 16 labels%s", "");
        labels[nlabels++] = v;
      }
    } else if (a[0] == '-' && a[1]) {
      return usage_error("unknown option \"%s\"", a);
    } else {
      if (nfiles == MAX_FILES)
        return usage_error("at most 16 result files, \"%s\" is one more", a);
      files[nfiles++] = a;
    }
  }
  if (nfiles == 0) {
    fputs(plot_usage, stderr);
    return EXIT_USAGE;
  }
  if (!series && !list) {
    if (nfiles > 1)
      return usage_error("a field map draws one file; several files need --series X:Y "
                         "(got %s and more)",
                         files[0]);
    if (nlabels)
      return usage_error("--label is for --series plots%s", "");
  }
  if (series) {
    if (field || have_frame || have_magnify || kind)
      return usage_error("--field, --frame, --magnify and --kind are for field maps, not "
                         "with --series %s",
                         series);
    if (nlabels > nfiles)
      return usage_error("more --label options than result files%s", "");
  }

  sphsoil_result *res[MAX_FILES];
  int rc = 0;
  size_t nopen = 0;
  for (size_t i = 0; i < nfiles; i++) {
    char errbuf[1024];
    sphsoil_status st = sphsoil_result_open(files[i], &res[i], errbuf, sizeof errbuf);
    if (st != SPHSOIL_OK) {
      fprintf(stderr, "sphsoil plot: %s\n", errbuf);
      rc = st == SPHSOIL_ERR_NOMEM ? EXIT_INTERNAL : EXIT_IO;
      goto done;
    }
    nopen++;
  }
  if (list) {
    for (size_t i = 0; i < nfiles; i++)
      list_file(files[i], res[i]);
    goto done;
  }

  char err[1024];
  char *def_out = NULL;
  sphsoil_status st;
  if (series) {
    render_series_opts so;
    render_series_info si;
    char spec[512];
    snprintf(spec, sizeof spec, "%s", series);
    char *colon = strchr(spec, ':');
    *colon = '\0';
    render_series_opts_init(&so);
    so.x = spec;
    so.y = colon + 1;
    so.width = w;
    so.height = h;
    so.have_yrange = have_range;
    so.ymin = rmin;
    so.ymax = rmax;
    const char *lab[MAX_FILES];
    for (size_t i = 0; i < nfiles; i++)
      lab[i] = i < nlabels ? labels[i] : NULL;
    so.labels = nlabels ? lab : NULL;
    if (!out) {
      char what[600];
      snprintf(what, sizeof what, "%s_vs_%s", so.y, so.x);
      out = def_out = default_png(files[0], what);
    }
    if (!out) {
      fputs("sphsoil plot: out of memory\n", stderr);
      rc = EXIT_INTERNAL;
      goto done;
    }
    st = render_series_to_file((const sphsoil_result *const *)res, nfiles, &so, out, &si, err,
                               sizeof err);
    if (st == SPHSOIL_OK)
      printf("%s: %d x %d, %s against %s, %zu curve%s\n", out, w, h, so.y, so.x, si.curves,
             si.curves == 1 ? "" : "s");
  } else {
    render_map_opts mo;
    render_map_info mi;
    render_map_opts_init(&mo);
    if (field)
      mo.field = field;
    mo.frame = frame;
    mo.magnify = magnify;
    mo.width = w;
    mo.height = h;
    mo.have_range = have_range;
    mo.range_min = rmin;
    mo.range_max = rmax;
    mo.kind = kind && !strcmp(kind, "soil") ? RENDER_KIND_SOIL : RENDER_KIND_ALL;
    if (!out)
      out = def_out = default_png(files[0], mo.field);
    if (!out) {
      fputs("sphsoil plot: out of memory\n", stderr);
      rc = EXIT_INTERNAL;
      goto done;
    }
    st = render_map_to_file(res[0], &mo, out, &mi, err, sizeof err);
    if (st == SPHSOIL_OK)
      printf("%s: %d x %d, frame %zu (t = %g s), %s %g to %g, %zu particles\n", out, w, h, mi.frame,
             mi.time, mo.field, mi.vmin, mi.vmax, mi.drawn);
  }
  if (st != SPHSOIL_OK) {
    fprintf(stderr, "sphsoil plot: %s%s%s\n", nfiles == 1 || !series ? files[0] : "",
            nfiles == 1 || !series ? ": " : "", err);
    rc = exit_for(st);
  }
  free(def_out);

done:
  for (size_t i = 0; i < nopen; i++)
    sphsoil_result_close(res[i]);
  render_release_caches(); /* a one-shot command: leave no caches behind */
  return rc;
}
