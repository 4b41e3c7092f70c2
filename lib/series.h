/*
 * series.h -- the table of recorded series (internal): the built-in series
 * every run records and, for the case's monitors, the units and meaning
 * that follow from a monitor's type and options.  The recorder
 * (monitors.c), the result writer (every /series dataset carries units and
 * description attributes), sphsoil_sim_series_units and, through the
 * result file, the plot program and the service read them here.
 *
 * Units are SI as the field table writes them ("m", "J/m", "m^3/m", "1"
 * for a pure number or a count).
 */
#ifndef SPHSOIL_SERIES_H
#define SPHSOIL_SERIES_H

#include <stddef.h>

struct cfg_case; /* config.h */

typedef struct series_def {
  const char *name;
  const char *units;
  const char *description;
} series_def;

/* The built-in series, in recording order (sim.h, SER_*). */
extern const series_def series_builtin[];
extern const size_t series_nbuiltin;

/* Units and description of column col of a case's series: the built-ins,
 * then one per monitor.  NULL past the end. */
const char *series_units(const struct cfg_case *c, size_t col);
const char *series_description(const struct cfg_case *c, size_t col);

#endif
