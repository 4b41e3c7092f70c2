/*
 * series.c -- the table of recorded series (see series.h).
 */
#include "series.h"

#include "sim.h"

/* Indexed by SER_* (sim.h), so the table cannot fall out of step with the
 * recorder's columns. */
const series_def series_builtin[SER_NBUILTIN] = {
    [SER_TIME] = {"time", "s", "simulated time"},
    [SER_STEP] = {"step", "1", "time steps taken"},
    [SER_DT] = {"dt", "s", "time step"},
    [SER_STAGE] = {"stage", "1", "index of the stage running (0 for the first)"},
    [SER_KINETIC] = {"kinetic_energy", "J/m", "kinetic energy of the soil particles"},
    [SER_STRAIN] = {"strain_energy", "J/m", "elastic strain energy of all particles"},
    [SER_EXTERNAL] = {"external_work", "J/m",
                      "work of gravity and body accelerations on the soil since the start"},
    [SER_BOUNDARY] = {"boundary_work", "J/m",
                      "work done on the material by the imposed particles since the start"},
    [SER_VISCOUS] = {"viscous_dissipation", "J/m", "dissipated by artificial viscosity"},
    [SER_PLASTIC] = {"plastic_dissipation", "J/m", "dissipated by plastic flow"},
    [SER_DAMPING] = {"damping_dissipation", "J/m", "removed by stage damping"},
    [SER_ENERGY_ERR] = {"energy_error", "J/m",
                        "kinetic + strain energy gained minus the net work done (0 when the "
                        "books balance)"},
};
const size_t series_nbuiltin = SER_NBUILTIN;

/* What a monitor of each type records (config.h, cfg_monitor_type). */
static const struct {
  const char *units, *description;
} monitor_kinds[] = {
    [MONITOR_DISPLACEMENT] = {"m", "mean displacement of a body, one component"},
    [MONITOR_POINT_DISPLACEMENT] = {"m",
                                    "displacement of the particle nearest a point, one component"},
    [MONITOR_REACTION] = {"N/m", "force of the rest of the material on a body, one component, "
                                 "per m of thickness"},
    [MONITOR_VOLUME_CHANGE] = {"m^3/m", "volume lost by a body, V0 - V with V = sum V0 det F "
                                        "(paper formulation: sum m / rho), per m of thickness"},
    [MONITOR_FAILED_COUNT] = {"1", "particles that have reached the failure criterion"},
    [MONITOR_MAX_DISPLACEMENT] = {"m", "largest displacement magnitude in a body"},
    [MONITOR_COM_DISPLACEMENT] = {"m", "displacement of a body's centre of mass, one "
                                       "component"},
    [MONITOR_COM_VELOCITY] = {"m/s", "velocity of a body's centre of mass, one component"},
    [MONITOR_FRONT] = {"m", "position of a body's front: the coordinate along the direction "
                            "that has the fraction of the mass at or behind it"},
    [MONITOR_SURFACE_HEIGHT] = {"m", "top of a body's column at the station x (highest "
                                     "particle + dx/2) above base, 0 when empty"},
    [MONITOR_BASE_INPUT] = {"m/s", "outcropping velocity of the compliant base's input (the "
                                   "stage's base_acceleration integrated)"},
    [MONITOR_BASE_FORCE] = {"N/m", "force of the compliant base (dashpots, input and static "
                                   "reaction) on the soil, one component, per m of thickness"},
};

/* A reaction divided by a width other than 1 m is a stress. */
static int reaction_is_stress(const cfg_monitor *m)
{
  return m->type == MONITOR_REACTION && m->width != 1.0;
}

/* The monitor behind column col, NULL past the end. */
static const cfg_monitor *monitor_of(const cfg_case *c, size_t col)
{
  return c && col - SER_NBUILTIN < c->nmonitors ? &c->monitors[col - SER_NBUILTIN] : NULL;
}

const char *series_units(const cfg_case *c, size_t col)
{
  if (col < SER_NBUILTIN)
    return series_builtin[col].units;
  const cfg_monitor *m = monitor_of(c, col);
  if (!m)
    return NULL;
  return reaction_is_stress(m) ? "Pa" : monitor_kinds[m->type].units;
}

const char *series_description(const cfg_case *c, size_t col)
{
  if (col < SER_NBUILTIN)
    return series_builtin[col].description;
  const cfg_monitor *m = monitor_of(c, col);
  if (!m)
    return NULL;
  return reaction_is_stress(m) ? "force of the rest of the material on a body, one component, "
                                 "per m of thickness, divided by the loaded width"
                               : monitor_kinds[m->type].description;
}
