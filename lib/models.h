/*
 * models.h -- the registry of constitutive models (internal); the list is
 * lib/models.c, the interface a model implements lib/material.h.
 *
 * Adding a model, e.g. "cam_clay":
 *  1. Write lib/cam_clay.c.  It includes "material.h" (and "strength.h" if
 *     it uses the c-phi strength of Mohr-Coulomb) and "schema_table.h", and
 *     defines, all static but the last:
 *       - its parameter block, typedef struct { ... } cc_params: what it
 *         reads from the case and what prepare derives (plain data);
 *       - its keys, static const schema_key cc_keys[] = {{"lambda",
 *         T(NUMBER), REQ, GT(0), .help = "..."}, ...}: paths relative to the
 *         material, without conditions (schema.c allows them only when
 *         materials[].model names a model that has them);
 *       - cc_parse (read the keys through the mat_input, check the rules
 *         between them with mat_input_error), cc_prepare (derive what
 *         update needs from the block and the elastic constants),
 *         cc_update, cc_yield and cc_summary (the text after the elastic
 *         constants in `sphsoil check`);
 *       - its table: const mat_model cc_model = {.name = "cam_clay",
 *         .params_size = sizeof(cc_params), .keys = cc_keys, .nkeys = ...,
 *         .rules = "...", .parse = cc_parse, ...}.
 *  2. Add X(cc_model) to MODELS in lib/models.c.
 * Nothing else names a model: the schema, `sphsoil reference`, the case
 * compiler, the summary, the solver and the material point driver reach it
 * through the table.  (A header, like lib/mohr_coulomb.h, is needed only
 * when tests call the model's own functions.)  tests/test_material.c
 * checks every entry (keys in the reference, functions present).
 */
#ifndef SPHSOIL_MODELS_H
#define SPHSOIL_MODELS_H

#include <stddef.h>

#include "material.h"

/* The number of registered models. */
size_t models_count(void);
/* Model i (0 <= i < models_count()), in registry order: the order of the
 * values of materials[].model; NULL beyond. */
const mat_model *models_at(size_t i);
/* The model named name, or NULL. */
const mat_model *models_find(const char *name);

#endif
