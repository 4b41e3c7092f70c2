/*
 * sim.h -- the simulation handle's internals for lib/sim.c and for the
 * library's own programs (bench/, tests/): the state (sim_state.h) and the
 * modules the handle drives.
 */
#ifndef SPHSOIL_SIM_H
#define SPHSOIL_SIM_H

#include "integrator.h"
#include "loads.h"
#include "mechanics.h"
#include "monitors.h"
#include "pairs.h"
#include "parallel.h"
#include "particles.h"
#include "sim_state.h"

#endif
