/*
 * schema.h -- the one table that describes every key of a case (internal).
 *
 * Each entry names a key by its JSON path pattern, with "[]" standing for
 * any array index ("materials[].young"), and gives its type, whether it is
 * required or has a default, its range, units, help text and the condition
 * under which it is allowed at all.  lib/case_validate.c validates a document, fills
 * in defaults and writes the effective JSON by walking this table; the
 * Markdown reference (sphsoil_case_reference_markdown) is printed from it.
 *
 * A key may have several entries with the same path and disjoint
 * conditions (e.g. motion.velocity is required for "constant" motion and
 * defaults to [0, 0] for "sinusoid"); the first entry whose condition holds
 * applies.  A key whose entries all have a false condition is an error
 * ("not used by model 'elastic'").  Entries of one object are listed in the
 * order they appear in the effective JSON, and a key a condition refers to
 * comes before the keys that depend on it.
 */
#ifndef SPHSOIL_SCHEMA_H
#define SPHSOIL_SCHEMA_H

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

/* The table and its length. */
const schema_key *schema_keys(size_t *n);

/* Index of the first entry with exactly this pattern, or -1. */
int schema_find(const char *pattern);

/* Length of the parent pattern of an entry path ("materials[].young" -> 11,
 * "name" -> 0), and a pointer to its last component ("young"). */
size_t schema_parent_len(const char *path);
const char *schema_last(const char *path);

/* Position of s in a '|' separated list, or -1. */
int schema_enum_index(const char *values, const char *s);

/* Write the range of k as text ("(0, 0.5)", "> 0", ">= 0", "" if none). */
void schema_range_text(const schema_key *k, char *buf, size_t len);

/* The Markdown reference, built once (thread-safe) into static storage. */
const char *schema_markdown(void);

#endif
