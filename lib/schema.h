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
 *
 * The keys of a constitutive model are written in the model's own file
 * (mat_model.keys, paths relative to the material) and composed into the
 * table under materials[], each with the condition "model=" on the models
 * that have an identical entry (lib/schema.c, table_build).
 */
#ifndef SPHSOIL_SCHEMA_H
#define SPHSOIL_SCHEMA_H

#include <stddef.h>

#include "schema_key.h"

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
