/*
 * models.c -- the registry: one line per constitutive model (lib/models.h
 * says how to add one).  The order is that of the values of
 * materials[].model in the case reference.
 */
#include "models.h"

#include <string.h>

#define MODELS(X)                                                                                  \
  X(elastic_model)                                                                                 \
  X(mc_model)                                                                                      \
  X(dp_model)

#define MODELS_DECLARE(m) extern const mat_model m;
MODELS(MODELS_DECLARE)
#define MODELS_ENTRY(m) &m,
static const mat_model *const models[] = {MODELS(MODELS_ENTRY)};

size_t models_count(void)
{
  return sizeof models / sizeof models[0];
}

const mat_model *models_at(size_t i)
{
  return i < models_count() ? models[i] : NULL;
}

const mat_model *models_find(const char *name)
{
  size_t i;
  for (i = 0; name && i < models_count(); i++)
    if (strcmp(models[i]->name, name) == 0)
      return models[i];
  return NULL;
}
