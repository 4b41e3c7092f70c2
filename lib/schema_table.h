/*
 * schema_table.h -- shorthand for writing schema entries (lib/schema_key.h):
 *   {"lattice.dx", T(NUMBER), REQ, GT(0), .units = "m", .help = "..."}
 * Include it only in a file that defines a table (lib/schema.c, a model's
 * keys); the names are short on purpose and would clash elsewhere.
 */
#ifndef SPHSOIL_SCHEMA_TABLE_H
#define SPHSOIL_SCHEMA_TABLE_H

#include "schema_key.h"

#define REQ .presence = SCHEMA_REQUIRED
#define OPT .presence = SCHEMA_OPTIONAL
#define DEF(s) .presence = SCHEMA_DEFAULT, .def = (s)
#define FROM(ref, o, f) .presence = SCHEMA_COMPUTED, .def = (ref), .op = (o), .factor = (f)
#define GT(a) .lo_kind = SCHEMA_OPEN, .lo = (a)
#define GE(a) .lo_kind = SCHEMA_CLOSED, .lo = (a)
#define LT(a) .hi_kind = SCHEMA_OPEN, .hi = (a)
#define LE(a) .hi_kind = SCHEMA_CLOSED, .hi = (a)
#define T(t) .type = SCHEMA_##t
#define VEC(n) .type = SCHEMA_VECTOR, .len = (n)

#endif
