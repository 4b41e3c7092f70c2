/*
 * case.h -- JSON case parsing and validation (internal).
 *
 * One schema table (lib/schema.c) drives validation, defaults, the
 * effective JSON, `sphsoil check` output and the parameter reference in
 * docs/cases.md.  Every error names the JSON path and the rule; all errors
 * of a case are collected, not only the first.
 */
#ifndef SPHSOIL_CASE_H
#define SPHSOIL_CASE_H

#include <stddef.h>

#include "config.h"
#include "sphsoil.h"

/* The compiled configuration of a valid case (NULL when invalid). */
const cfg_case *case_config(const sphsoil_case *c);

/* The directory that relative file names of c resolve against (NULL: the
 * current directory). */
const char *case_base_dir(const sphsoil_case *c);

/* Parse one material object (case syntax) into m, for the material point
 * driver.  Returns 0 (m then owns its model's parameter block: release it
 * with cfg_material_clear), or -1 with every error ("path: rule" lines) in
 * err. */
int case_material_from_json(const char *json, cfg_material *m, char *err, size_t errlen);

#endif
