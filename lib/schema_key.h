/*
 * schema_key.h -- one entry of the case schema (internal): the type that
 * lib/schema.c's table and each constitutive model's own keys are written
 * in.  What an entry means: lib/schema.h.
 */
#ifndef SPHSOIL_SCHEMA_KEY_H
#define SPHSOIL_SCHEMA_KEY_H

#include <stddef.h>

typedef enum {
  SCHEMA_NUMBER,  /* finite JSON number */
  SCHEMA_INTEGER, /* integral JSON number */
  SCHEMA_STRING,  /* any string; len = maximum length (0 = unlimited) */
  SCHEMA_NAME,    /* 1..63 characters from [A-Za-z0-9_.-] */
  SCHEMA_BOOL,
  SCHEMA_ENUM,   /* one of values ("a|b|c"); the position is the cfg enum value */
  SCHEMA_VECTOR, /* array of exactly len numbers */
  SCHEMA_POINTS, /* array of at least len [x, y] pairs */
  SCHEMA_OBJECT,
  SCHEMA_ARRAY /* array of at least len objects; element pattern "path[]" */
} schema_type;

typedef enum {
  SCHEMA_OPTIONAL = 0, /* may be absent; no default (omitted from the effective JSON) */
  SCHEMA_REQUIRED = 1,
  SCHEMA_DEFAULT = 2, /* def is the default as JSON text */
  SCHEMA_COMPUTED = 3 /* default computed from another key: see schema_op */
} schema_presence;

typedef enum {
  SCHEMA_OP_NONE = 0,
  SCHEMA_OP_MUL,       /* factor * ref */
  SCHEMA_OP_DIV,       /* factor / ref */
  SCHEMA_OP_SQUARE,    /* ref * ref */
  SCHEMA_OP_INDEX_NAME /* def followed by the array index ("stage0") */
} schema_op;

typedef enum { SCHEMA_UNBOUNDED = 0, SCHEMA_CLOSED = 1, SCHEMA_OPEN = 2 } schema_bound;

typedef struct schema_key {
  const char *path; /* pattern, e.g. "bodies[].shape.vertices" */
  schema_type type;
  schema_presence presence;
  /* SCHEMA_DEFAULT: JSON text of the default.  SCHEMA_COMPUTED: the key it
   * is computed from: a sibling ("cohesion"), a sibling of the parent
   * ("../duration") or an absolute path ("/lattice.dx"); for
   * SCHEMA_OP_INDEX_NAME the name prefix. */
  const char *def;
  schema_op op;
  double factor;
  schema_bound lo_kind, hi_kind; /* numbers: the allowed range */
  double lo, hi;
  size_t len;         /* see schema_type */
  const char *values; /* SCHEMA_ENUM: allowed values, '|' separated */
  /* Condition on a sibling: "model=mohr_coulomb|drucker_prager" (the
   * sibling's effective value is one of these), "file" (the sibling is
   * given), "!file" (it is not).  NULL: always allowed. */
  const char *when;
  const char *units; /* NULL or "" when dimensionless */
  const char *help;
} schema_key;

#endif
